//! The version-neutral FMI core: everything of an FMU instance but the C ABI, shared by the
//! FMI 2.0 and FMI 3.0 front-ends (`super::fmi2`, `super::fmi3`).
//!
//! * [`state`]: the state machine, keyed by abstract operations ([`Op`]); [`Api`] names them.
//! * [`instance`]: one instance ([`Instance`], private fields): argument checks, the calls'
//!   semantics, warnings.
//! * [`binding`]: value references → inputs, outputs and parameters of the model.
//! * [`model_data`]: what an FMU state holds; [`registry`]: the FMU-state handles and their
//!   operations; [`snapshot`]: the serialized form.
//! * [`failure`]: why a call did not succeed; [`logging`]: the importer's logger.
//! * [`guard`]: the frame of every exported call (null check, panic guard, state machine,
//!   error reporting), so that a front-end's function is a translation of its arguments only.

pub mod binding;
pub mod failure;
pub mod guard;
pub mod handles;
pub mod instance;
pub mod logging;
pub mod model_data;
pub mod registry;
pub mod snapshot;
pub mod state;

pub use failure::{CallResult, Failure};
pub use instance::Instance;
#[cfg(test)]
pub use state::State;
pub use state::{Api, Op};

/// The status of a call, as both versions define it (the values of `fmi2Status` and
/// `fmi3Status` for these four are the same, 0-3; Fatal and Pending are never returned).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
}

impl Status {
    /// As an `fmi2Status`.
    pub const fn fmi2(self) -> fmi_sys::fmi2::fmi2Status {
        use fmi_sys::fmi2 as f;
        match self {
            Status::Ok => f::fmi2Status_fmi2OK,
            Status::Warning => f::fmi2Status_fmi2Warning,
            Status::Discard => f::fmi2Status_fmi2Discard,
            Status::Error => f::fmi2Status_fmi2Error,
        }
    }

    /// As an `fmi3Status`.
    pub const fn fmi3(self) -> fmi_sys::fmi3::fmi3Status {
        use fmi_sys::fmi3 as f;
        match self {
            Status::Ok => f::fmi3Status_fmi3OK,
            Status::Warning => f::fmi3Status_fmi3Warning,
            Status::Discard => f::fmi3Status_fmi3Discard,
            Status::Error => f::fmi3Status_fmi3Error,
        }
    }
}
