//! The model description of the mrdamper FMU, checked and translated.
//!
//! [`check()`] checks the text of `modelDescription/modelDescription.xml` (FMI 2.0, written by
//! hand) against the FMI 2.0 rules and against what the code implements ([`Code`], from
//! [`names`]); [`generate_rust`] turns the checked description into the Rust source that
//! `src/fmi/description.rs` includes (GUID, model identifier, one const per value reference,
//! the variable table with start values and the model structure); [`generate_fmi3`] turns it
//! into the FMI 3.0 description, which must equal the committed
//! `modelDescription/fmi3/modelDescription.xml`.
//!
//! Nothing here touches the file system or the environment: the main package's `build.rs` reads
//! the inputs, calls these functions and writes their results, so that every rule can be unit
//! tested on small descriptions.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod check;
mod fmi3;
mod generate;

#[cfg(test)]
mod fixture;

// The code's side of the contract, included rather than copied: the main crate compiles the
// same file as `mrdamper::fmi::names`, so what is checked here is what the code binds.
#[path = "../../src/fmi/names.rs"]
pub mod names;

pub use check::{check, Code, ModelDescription};
pub use fmi3::{first_difference, generate_fmi3};
pub use generate::generate_rust;

/// The hand-written FMI 2.0 description, relative to the main package's root.
pub const MODEL_DESCRIPTION: &str = "modelDescription/modelDescription.xml";

/// The committed FMI 3.0 description, relative to the main package's root
/// (packaging/build_fmu.py puts it in MRDamper-fmi3.fmu).
pub const FMI3_MODEL_DESCRIPTION: &str = "modelDescription/fmi3/modelDescription.xml";

/// `heading` and the problems found, one per line: the message a failed build shows.
pub fn problems(heading: &str, problems: &[String]) -> String {
    let mut message = format!("{heading} ({} problem(s)):", problems.len());
    for p in problems {
        message.push_str("\n  - ");
        message.push_str(p);
    }
    message
}
