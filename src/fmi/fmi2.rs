//! The FMI 2.0 front-end: the exported `fmi2*` C functions. Each one converts its pointers to
//! Rust values and calls the version-neutral core ([`super::core`]) through its call frame
//! ([`guard::call`]: null check, panic guard, state machine, error reporting); every signature
//! is checked at compile time against the standard's typedefs (`fmi-sys`, generated from
//! `fmi2FunctionTypes.h`).

#![allow(non_snake_case, non_upper_case_globals)]

use super::core::guard::{self, c_str, input_slice, output_slice};
use super::core::logging::Logger;
use super::core::{registry, Api, CallResult, Failure, Instance, Op};
use super::description::GUID;
use fmi_sys::fmi2::*;
use std::ffi::{c_char, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

#[cfg(test)]
const OK: fmi2Status = fmi2Status_fmi2OK;
#[cfg(test)]
const WARNING: fmi2Status = fmi2Status_fmi2Warning;
#[cfg(test)]
const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
#[cfg(test)]
const ERROR: fmi2Status = fmi2Status_fmi2Error;

// Every export has exactly the standard's type.
const _: fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
const _: fmi2GetVersionTYPE = Some(fmi2GetVersion);
const _: fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
const _: fmi2InstantiateTYPE = Some(fmi2Instantiate);
const _: fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
const _: fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
const _: fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
const _: fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
const _: fmi2TerminateTYPE = Some(fmi2Terminate);
const _: fmi2ResetTYPE = Some(fmi2Reset);
const _: fmi2GetRealTYPE = Some(fmi2GetReal);
const _: fmi2GetIntegerTYPE = Some(fmi2GetInteger);
const _: fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
const _: fmi2GetStringTYPE = Some(fmi2GetString);
const _: fmi2SetRealTYPE = Some(fmi2SetReal);
const _: fmi2SetIntegerTYPE = Some(fmi2SetInteger);
const _: fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
const _: fmi2SetStringTYPE = Some(fmi2SetString);
const _: fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
const _: fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
const _: fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
const _: fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
const _: fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
const _: fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
const _: fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
const _: fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
const _: fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
const _: fmi2DoStepTYPE = Some(fmi2DoStep);
const _: fmi2CancelStepTYPE = Some(fmi2CancelStep);
const _: fmi2GetStatusTYPE = Some(fmi2GetStatus);
const _: fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
const _: fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
const _: fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
const _: fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);

/// [`guard::call`] with the status as an `fmi2Status`.
///
/// # Safety
/// As [`guard::call`]: `c` is NULL or from [`fmi2Instantiate`], not freed, not used by
/// another thread during the call.
unsafe fn call(
    c: fmi2Component,
    op: Op,
    trace: impl FnOnce() -> String,
    body: impl FnOnce(&mut Instance) -> CallResult,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { guard::call(c, op, trace, body) }.fmi2()
}

// ---- common functions -----------------------------------------------------------------------

/// Returns `"default"`: the FMU uses the standard's default platform types.
///
/// # Safety
/// Always safe to call; `unsafe` only because it is an FMI C entry point.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// Returns `"2.0"`.
///
/// # Safety
/// Always safe to call; `unsafe` only because it is an FMI C entry point.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// Sets the debug logging (see [`Logger::set_debug_logging`]): `loggingOn = fmi2False`: none;
/// `fmi2True` with `nCategories = 0`: every category; with `nCategories > 0`: exactly the
/// listed ones (`logAll`: every category). Each call replaces the previous setting, including
/// the one of fmi2Instantiate's `loggingOn`. An unknown or NULL category name is an error and
/// changes nothing. Errors are reported whatever the setting.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `categories` holds `nCategories` strings.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    let on = loggingOn != 0;
    // SAFETY: forwarded FMI contract of `c`; the arrays are only read as the contract says.
    unsafe {
        call(
            c,
            Op::SetDebugLogging,
            || format!("loggingOn = {on}, nCategories = {nCategories}"),
            |inst| {
                // `categories` holds nCategories NUL-terminated strings (FMI contract).
                let cats = input_slice(categories, nCategories, "categories")?;
                let names = cats
                    .iter()
                    .enumerate()
                    .map(|(i, &p)| c_str(p, &format!("categories[{i}]")))
                    .collect::<CallResult<Vec<&str>>>()?;
                inst.set_debug_logging(on, &names)
            },
        )
    }
}

/// Creates an instance: checks `fmuType` (Co-Simulation only), the GUID and the callbacks,
/// copies the instance name and the callback functions. Returns NULL on error (logged through
/// `functions->logger` if there is one).
///
/// # Safety
/// FMI 2.0 contract: the strings are NUL-terminated (or NULL), `functions` is NULL or points
/// to a valid `fmi2CallbackFunctions` whose logger stays callable while the instance lives.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let _ = (fmuResourceLocation, visible);
    let result = catch_unwind(AssertUnwindSafe(|| -> fmi2Component {
        if functions.is_null() {
            return ptr::null_mut();
        }
        // SAFETY: non-null and points to a valid fmi2CallbackFunctions (FMI contract); it is
        // copied, so the master may free it after this call.
        let callbacks: fmi2CallbackFunctions = unsafe { *functions };
        // SAFETY: instanceName is NULL or NUL-terminated (FMI contract).
        let name = unsafe { c_str(instanceName, "instanceName") };
        let name_c = match name {
            Ok(n) if !n.is_empty() => CString::new(n).expect("from a C string: no NUL"),
            _ => c"?".into(),
        };
        let logger = Logger::fmi2(
            callbacks.logger,
            callbacks.componentEnvironment,
            name_c,
            loggingOn != 0,
        );
        let refuse = |message: String| -> fmi2Component {
            logger.error(&format!("fmi2Instantiate: {message}"));
            ptr::null_mut()
        };
        if let Err(e) = name {
            return refuse(e.message);
        }
        if name.is_ok_and(str::is_empty) {
            return refuse("instanceName is empty".into());
        }
        if fmuType != fmi2Type_fmi2CoSimulation {
            return refuse(format!(
                "fmuType = {fmuType}: this FMU implements Co-Simulation only (fmi2CoSimulation = {})",
                fmi2Type_fmi2CoSimulation
            ));
        }
        // SAFETY: fmuGUID is NULL or NUL-terminated (FMI contract).
        match unsafe { c_str(fmuGUID, "fmuGUID") } {
            Ok(g) if g == GUID => {}
            Ok(g) => {
                return refuse(format!(
                    "fmuGUID {g:?} does not match this binary's GUID {GUID:?} (modelDescription.xml of another build?)"
                ))
            }
            Err(e) => return refuse(e.message),
        }
        let inst = Box::new(Instance::new(Api::Fmi2, logger));
        inst.logger().event(&format!(
            "instantiated (GUID {GUID}, mrdamper {})",
            env!("CARGO_PKG_VERSION")
        ));
        Box::into_raw(inst).cast()
    }));
    result.unwrap_or(ptr::null_mut())
}

/// Frees the instance and every FMU state it issued that was not freed. NULL is ignored.
///
/// # Safety
/// FMI 2.0 contract: `c` is NULL or from [`fmi2Instantiate`], and is not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `c` came from Box::into_raw in fmi2Instantiate and is freed exactly once
        // (the master must not use it afterwards).
        let inst = unsafe { Box::from_raw(c.cast::<Instance>()) };
        inst.logger().call(|| "fmi2FreeInstance()".into());
        // dropping it frees the FMU states still registered
    }));
}

/// Records startTime, stopTime (steps beyond it are refused) and the master's tolerance (used
/// when tighter than the `tolerance` parameter).
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`].
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    let tol = (toleranceDefined != 0).then_some(tolerance);
    let stop = (stopTimeDefined != 0).then_some(stopTime);
    // SAFETY: forwarded FMI contract of `c`.
    unsafe {
        call(
            c,
            Op::SetupExperiment,
            || format!("tolerance = {tol:?}, startTime = {startTime}, stopTime = {stop:?}"),
            |inst| inst.setup_experiment(tol, startTime, stop),
        )
    }
}

/// instantiated → initializationMode.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`].
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded FMI contract of `c`.
    unsafe {
        call(c, Op::EnterInitializationMode, String::new, |inst| {
            inst.enter_initialization_mode()
        })
    }
}

/// Validates all parameters and starts the run (initializationMode → stepComplete). An invalid
/// configuration returns fmi2Error and leaves the instance in initializationMode.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`].
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded FMI contract of `c`.
    unsafe {
        call(c, Op::ExitInitializationMode, String::new, |inst| {
            inst.exit_initialization_mode()
        })
    }
}

/// stepComplete → terminated.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`].
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded FMI contract of `c`.
    unsafe { call(c, Op::Terminate, String::new, |inst| inst.terminate()) }
}

/// Back to the just-instantiated state (start values); logging settings are kept.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`].
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded FMI contract of `c`.
    unsafe { call(c, Op::Reset, String::new, |inst| inst.reset()) }
}

// ---- getters and setters --------------------------------------------------------------------

fn vrs(vr: &[u32]) -> String {
    format!("vr = {vr:?}")
}

/// Reads Real variables (inputs, outputs, parameters).
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded FMI contract; the arrays are used with their given length only.
    unsafe {
        call(
            c,
            Op::GetReal,
            || format!("nvr = {nvr}"),
            |inst| {
                let vr = input_slice(vr, nvr, "vr")?;
                let value = output_slice(value, nvr, "value")?;
                inst.get_real(vr, value)
            },
        )
    }
}

/// Reads Integer variables (`identifier_source`).
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: forwarded FMI contract; the arrays are used with their given length only.
    unsafe {
        call(
            c,
            Op::GetInteger,
            || format!("nvr = {nvr}"),
            |inst| {
                let vr = input_slice(vr, nvr, "vr")?;
                let value = output_slice(value, nvr, "value")?;
                inst.get_integer(vr, value)
            },
        )
    }
}

/// Booleans converted from or to `fmi2Boolean` on the stack when there are at most this many
/// (the model has one Boolean variable), so that the get/set calls of a communication step do
/// not allocate; longer arrays use the heap.
const STACK_BOOLEANS: usize = 64;

/// `n` Booleans: in `stack` if they fit, else in `heap`.
fn booleans<'a>(
    stack: &'a mut [bool; STACK_BOOLEANS],
    heap: &'a mut Vec<bool>,
    n: usize,
) -> &'a mut [bool] {
    if n <= STACK_BOOLEANS {
        &mut stack[..n]
    } else {
        heap.resize(n, false);
        heap
    }
}

/// Reads Boolean variables (`identification_enabled`).
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: forwarded FMI contract; the arrays are used with their given length only.
    unsafe {
        call(
            c,
            Op::GetBoolean,
            || format!("nvr = {nvr}"),
            |inst| {
                let vr = input_slice(vr, nvr, "vr")?;
                let value = output_slice(value, nvr, "value")?;
                let mut stack = [false; STACK_BOOLEANS];
                let mut heap = Vec::new();
                let b = booleans(&mut stack, &mut heap, nvr);
                inst.get_boolean(vr, b)?;
                for (slot, &x) in value.iter_mut().zip(b.iter()) {
                    *slot = fmi2Boolean::from(x);
                }
                Ok(())
            },
        )
    }
}

/// The model has no String variables: any value reference is unknown.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: forwarded FMI contract; the arrays are used with their given length only.
    unsafe {
        call(
            c,
            Op::GetString,
            || format!("nvr = {nvr}"),
            |_| {
                let vr = input_slice(vr, nvr, "vr")?;
                let _ = output_slice(value, nvr, "value")?;
                no_strings(vr)
            },
        )
    }
}

fn no_strings(vr: &[u32]) -> CallResult {
    match vr.first() {
        None => Ok(()),
        Some(r) => Err(Failure::rejected(format!(
            "unknown value reference {r} of type String (the model has no String variables)"
        ))),
    }
}

/// Sets Real inputs and parameters; every value is checked before any is set (non-finite x,
/// xdot, v; parameters out of range; outputs; fixed parameters after initialization).
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded FMI contract; the arrays are used with their given length only.
    unsafe {
        call(
            c,
            Op::SetReal,
            || {
                let r = input_slice(vr, nvr, "vr").unwrap_or_default();
                let v = input_slice(value, nvr, "value").unwrap_or_default();
                format!("{}, value = {v:?}", vrs(r))
            },
            |inst| {
                inst.set_real(
                    input_slice(vr, nvr, "vr")?,
                    input_slice(value, nvr, "value")?,
                )
            },
        )
    }
}

/// Sets Integer parameters (`identifier_source`: 1 or 2, before the end of initialization).
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    // SAFETY: forwarded FMI contract; the arrays are used with their given length only.
    unsafe {
        call(
            c,
            Op::SetInteger,
            || format!("nvr = {nvr}"),
            |inst| {
                inst.set_integer(
                    input_slice(vr, nvr, "vr")?,
                    input_slice(value, nvr, "value")?,
                )
            },
        )
    }
}

/// Sets Boolean parameters (`identification_enabled`, tunable).
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    // SAFETY: forwarded FMI contract; the arrays are used with their given length only.
    unsafe {
        call(
            c,
            Op::SetBoolean,
            || format!("nvr = {nvr}"),
            |inst| {
                let vr = input_slice(vr, nvr, "vr")?;
                let value = input_slice(value, nvr, "value")?;
                let mut stack = [false; STACK_BOOLEANS];
                let mut heap = Vec::new();
                let b = booleans(&mut stack, &mut heap, nvr);
                for (slot, &x) in b.iter_mut().zip(value) {
                    *slot = x != 0;
                }
                inst.set_boolean(vr, b)
            },
        )
    }
}

/// The model has no String variables: any value reference is unknown.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: forwarded FMI contract; the arrays are used with their given length only.
    unsafe {
        call(
            c,
            Op::SetString,
            || format!("nvr = {nvr}"),
            |_| {
                let vr = input_slice(vr, nvr, "vr")?;
                let _ = input_slice(value, nvr, "value")?;
                no_strings(vr)
            },
        )
    }
}

// ---- FMU states -----------------------------------------------------------------------------

/// Copies the whole model data (parameters, inputs, run, state-machine state) into an FMU
/// state: a new one if `*FMUstate` is NULL, else the given one (issued by this instance) is
/// overwritten ([`registry::get`]).
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `FMUstate` points to a writable handle
/// (unless it is NULL or itself an FMU state, which are refused before any write).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: forwarded FMI contract of `c` and of `FMUstate` (checked before use).
    unsafe {
        call(c, Op::GetFmuState, String::new, |inst| {
            registry::get(inst, FMUstate)
        })
    }
}

/// Restores an FMU state issued by this instance, including its state-machine state, so that
/// a run can be resumed after an error ([`registry::set`]).
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `FMUstate` is any value (checked against
/// this instance's registry before use).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    // SAFETY: forwarded FMI contract of `c`; the handle is dereferenced only if registered.
    unsafe {
        call(
            c,
            Op::SetFmuState,
            || format!("FMUstate = {FMUstate:p}"),
            |inst| registry::set(inst, FMUstate),
        )
    }
}

/// Frees an FMU state issued by this instance and sets `*FMUstate` to NULL (`*FMUstate == NULL`
/// is accepted and ignored); a live state of this instance passed itself instead of its
/// address (as the C fmusim of Reference-FMUs v0.0.39 does) is freed with a logged warning and
/// fmi2OK ([`registry::free`]).
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `FMUstate` points to a readable and
/// writable handle (unless it is NULL or itself an FMU state, which are recognized before any
/// write).
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: forwarded FMI contract of `c`; `FMUstate` is dereferenced only after the checks.
    unsafe {
        call(
            c,
            Op::FreeFmuState,
            || format!("FMUstate = {FMUstate:p}"),
            |inst| registry::free(inst, FMUstate),
        )
    }
}

/// The size of the serialized form of an FMU state issued by this instance.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `size` points to a writable `size_t`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: forwarded FMI contract of `c`; `size` is checked for NULL before use.
    unsafe {
        call(
            c,
            Op::SerializedFmuStateSize,
            || format!("FMUstate = {FMUstate:p}"),
            |inst| registry::serialized_size(inst, FMUstate, size),
        )
    }
}

/// Writes the serialized form (see [`super::core::snapshot`]) into
/// `serializedState[0..size]`; `size` must be at least [`fmi2SerializedFMUstateSize`].
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `serializedState` holds `size` writable
/// bytes.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: forwarded FMI contract of `c`; the buffer is used with its given length only.
    unsafe {
        call(
            c,
            Op::SerializeFmuState,
            || format!("FMUstate = {FMUstate:p}, size = {size}"),
            |inst| registry::serialize_into(inst, FMUstate, serializedState.cast(), size),
        )
    }
}

/// Decodes a serialized FMU state (checked: magic, version, GUID, lengths, checksum, content)
/// into a new handle (`*FMUstate == NULL`) or into a handle this instance issued.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `serializedState` holds `size` readable
/// bytes; `FMUstate` points to a readable and writable handle (unless it is NULL or itself an
/// FMU state, which are refused before any write).
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: forwarded FMI contract of `c`; pointers are checked for NULL before use.
    unsafe {
        call(
            c,
            Op::DeserializeFmuState,
            || format!("size = {size}"),
            |inst| {
                let blob = input_slice(serializedState.cast::<u8>(), size, "serializedState")?;
                registry::deserialize(inst, blob, FMUstate)
            },
        )
    }
}

/// Not provided (`providesDirectionalDerivative = false`): fmi2Error.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`].
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: usize,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    let _ = (vUnknown_ref, vKnown_ref, dvKnown, dvUnknown);
    // SAFETY: forwarded FMI contract of `c`; the arrays are not accessed.
    unsafe {
        call(
            c,
            Op::GetDirectionalDerivative,
            || format!("nUnknown = {nUnknown}, nKnown = {nKnown}"),
            |_| {
                Err(Failure::rejected(
                    "directional derivatives are not provided (providesDirectionalDerivative = false)",
                ))
            },
        )
    }
}

// ---- Co-Simulation --------------------------------------------------------------------------

/// First-order derivatives of the inputs `xdot`, `v`, `F_measured` for the next step (order
/// other than 1 → fmi2Error). A derivative of `x` is accepted and not used (x follows xdot);
/// fmi2DoStep warns if it differs from xdot.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `vr`, `order`, `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded FMI contract; the arrays are used with their given length only.
    unsafe {
        call(
            c,
            Op::SetRealInputDerivatives,
            || format!("nvr = {nvr}"),
            |inst| {
                inst.set_real_input_derivatives(
                    input_slice(vr, nvr, "vr")?,
                    input_slice(order, nvr, "order")?,
                    input_slice(value, nvr, "value")?,
                )
            },
        )
    }
}

/// Not provided (`maxOutputDerivativeOrder = 0`): fmi2Error.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`].
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    let _ = (vr, order, value);
    // SAFETY: forwarded FMI contract of `c`; the arrays are not accessed.
    unsafe {
        call(
            c,
            Op::GetRealOutputDerivatives,
            || format!("nvr = {nvr}"),
            |_| {
                Err(Failure::rejected(
                    "output derivatives are not provided (maxOutputDerivativeOrder = 0)",
                ))
            },
        )
    }
}

/// One communication step of `communicationStepSize` from `currentCommunicationPoint`, which
/// must be the FMU's time (to within 1e-9·max(1, |t|), at most h/2). Synchronous; a failed
/// step leaves the run at the step's start.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`].
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    let _ = noSetFMUStatePriorToCurrentPoint;
    // SAFETY: forwarded FMI contract of `c`.
    unsafe {
        call(
            c,
            Op::DoStep,
            || format!("t = {currentCommunicationPoint}, h = {communicationStepSize}"),
            |inst| inst.do_step(currentCommunicationPoint, communicationStepSize),
        )
    }
}

/// There is never a step in progress (fmi2DoStep is synchronous): fmi2Error.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`].
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded FMI contract of `c`.
    unsafe { call(c, Op::CancelStep, String::new, |_| Ok(())) }
}

fn status_kind_name(s: fmi2StatusKind) -> CallResult<&'static str> {
    Ok(match s {
        fmi2StatusKind_fmi2DoStepStatus => "fmi2DoStepStatus",
        fmi2StatusKind_fmi2PendingStatus => "fmi2PendingStatus",
        fmi2StatusKind_fmi2LastSuccessfulTime => "fmi2LastSuccessfulTime",
        fmi2StatusKind_fmi2Terminated => "fmi2Terminated",
        other => return Err(Failure::rejected(format!("invalid fmi2StatusKind {other}"))),
    })
}

fn not_available(s: fmi2StatusKind, func: &str) -> CallResult {
    let name = status_kind_name(s)?;
    Err(Failure::discard(match s {
        fmi2StatusKind_fmi2DoStepStatus | fmi2StatusKind_fmi2PendingStatus => format!(
            "{name} is not available: fmi2DoStep is synchronous and never returns fmi2Pending"
        ),
        _ => format!("{name} is not a status that {func} returns"),
    }))
}

/// `fmi2DoStepStatus` and the other kinds are not available (fmi2DoStep never returns
/// fmi2Pending): fmi2Discard.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `value` points to a writable fmi2Status.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    let _ = value;
    // SAFETY: forwarded FMI contract of `c`; `value` is not accessed.
    unsafe {
        call(
            c,
            Op::GetStatus,
            || format!("s = {s}"),
            |_| not_available(s, "fmi2GetStatus"),
        )
    }
}

/// `fmi2LastSuccessfulTime`: the FMU's time. Other kinds: fmi2Discard.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `value` points to a writable fmi2Real.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded FMI contract of `c`; `value` is checked for NULL before use.
    unsafe {
        call(
            c,
            Op::GetRealStatus,
            || format!("s = {s}"),
            |inst| {
                if s != fmi2StatusKind_fmi2LastSuccessfulTime {
                    return not_available(s, "fmi2GetRealStatus");
                }
                let out = output_slice(value, 1, "value")?;
                out[0] = inst.last_successful_time();
                Ok(())
            },
        )
    }
}

/// No Integer status exists: fmi2Discard.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `value` points to a writable fmi2Integer.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let _ = value;
    // SAFETY: forwarded FMI contract of `c`; `value` is not accessed.
    unsafe {
        call(
            c,
            Op::GetIntegerStatus,
            || format!("s = {s}"),
            |_| not_available(s, "fmi2GetIntegerStatus"),
        )
    }
}

/// `fmi2Terminated`: true only after fmi2Terminate (the FMU never asks to end early). Other
/// kinds: fmi2Discard.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `value` points to a writable fmi2Boolean.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: forwarded FMI contract of `c`; `value` is checked for NULL before use.
    unsafe {
        call(
            c,
            Op::GetBooleanStatus,
            || format!("s = {s}"),
            |inst| {
                if s != fmi2StatusKind_fmi2Terminated {
                    return not_available(s, "fmi2GetBooleanStatus");
                }
                let out = output_slice(value, 1, "value")?;
                out[0] = fmi2Boolean::from(inst.terminated());
                Ok(())
            },
        )
    }
}

/// `fmi2PendingStatus` is not available (no asynchronous steps): fmi2Discard.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `value` points to a writable fmi2String.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    let _ = value;
    // SAFETY: forwarded FMI contract of `c`; `value` is not accessed.
    unsafe {
        call(
            c,
            Op::GetStringStatus,
            || format!("s = {s}"),
            |_| not_available(s, "fmi2GetStringStatus"),
        )
    }
}

#[cfg(test)]
mod tests {
    //! The C ABI driven from Rust, as an importer would.

    use super::*;
    use crate::fmi::core::registry::held;
    use crate::fmi::core::State;
    use crate::fmi::description::{self, VR_F, VR_LAMBDA, VR_V, VR_X, VR_XDOT};
    use std::cell::RefCell;
    use std::ffi::CStr;

    /// Messages received by the test logger: (status, category, message as delivered).
    #[derive(Default)]
    struct Log(RefCell<Vec<(fmi2Status, String, String)>>);

    impl Log {
        fn take(&self) -> Vec<(fmi2Status, String, String)> {
            std::mem::take(&mut *self.0.borrow_mut())
        }
        fn errors(&self) -> Vec<String> {
            self.take()
                .into_iter()
                .filter(|(s, c, _)| *s == ERROR && c == "logStatusError")
                .map(|(_, _, m)| m)
                .collect()
        }
    }

    /// The logger, without its variadic tail.
    ///
    /// # Safety
    /// `env` is a `&Log`; the strings are NUL-terminated.
    unsafe extern "C" fn capture(
        env: fmi2ComponentEnvironment,
        name: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
    ) {
        // SAFETY: the test passes a live `Log` as componentEnvironment; the FMU passes
        // NUL-terminated strings.
        unsafe {
            assert_eq!(CStr::from_ptr(name).to_str().unwrap(), "test instance");
            let log = &*env.cast::<Log>();
            log.0.borrow_mut().push((
                status,
                CStr::from_ptr(category).to_string_lossy().into_owned(),
                CStr::from_ptr(message).to_string_lossy().into_owned(),
            ));
        }
    }

    type Fixed = unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
    );
    type Variadic = unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        ...
    );

    fn callbacks(log: &Log) -> fmi2CallbackFunctions {
        // SAFETY (test only): the FMU calls the logger with the five fixed arguments and no
        // variadic ones, which on the supported targets is passed exactly like a call of the
        // non-variadic `capture` (this is how ctypes-based importers such as fmpy install
        // their loggers).
        let logger = unsafe { std::mem::transmute::<Fixed, Variadic>(capture) };
        fmi2CallbackFunctions {
            logger: Some(logger),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: (log as *const Log).cast_mut().cast(),
        }
    }

    fn guid() -> CString {
        CString::new(GUID).unwrap()
    }

    fn instantiate(log: &Log, logging_on: bool) -> fmi2Component {
        let cb = callbacks(log);
        // SAFETY: valid strings and callbacks.
        let c = unsafe {
            fmi2Instantiate(
                c"test instance".as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid().as_ptr(),
                ptr::null(),
                &cb,
                0,
                fmi2Boolean::from(logging_on),
            )
        };
        assert!(!c.is_null());
        c
    }

    fn running(log: &Log) -> fmi2Component {
        let c = instantiate(log, false);
        // SAFETY: `c` is a live instance.
        unsafe {
            assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(fmi2EnterInitializationMode(c), OK);
            assert_eq!(fmi2ExitInitializationMode(c), OK);
        }
        c
    }

    fn inst<'a>(c: fmi2Component) -> &'a mut Instance {
        // SAFETY: tests pass live instances only.
        unsafe { &mut *c.cast::<Instance>() }
    }

    fn get_real(c: fmi2Component, vr: u32) -> f64 {
        let mut x = f64::NAN;
        // SAFETY: one element each.
        assert_eq!(unsafe { fmi2GetReal(c, &vr, 1, &mut x) }, OK);
        x
    }

    #[test]
    fn platform_and_version() {
        // SAFETY: static strings.
        unsafe {
            assert_eq!(CStr::from_ptr(fmi2GetTypesPlatform()), c"default");
            assert_eq!(CStr::from_ptr(fmi2GetVersion()), c"2.0");
        }
    }

    #[test]
    fn instantiate_checks_its_arguments() {
        let log = Log::default();
        let cb = callbacks(&log);
        let bad_guid = c"{00000000-0000-0000-0000-000000000000}";
        // SAFETY: valid or NULL pointers, as each case says.
        unsafe {
            let c = fmi2Instantiate(
                c"test instance".as_ptr(),
                fmi2Type_fmi2CoSimulation,
                bad_guid.as_ptr(),
                ptr::null(),
                &cb,
                0,
                0,
            );
            assert!(c.is_null());
            assert!(log.errors()[0].contains("does not match"));
            let c = fmi2Instantiate(
                c"test instance".as_ptr(),
                fmi2Type_fmi2ModelExchange,
                guid().as_ptr(),
                ptr::null(),
                &cb,
                0,
                0,
            );
            assert!(c.is_null());
            assert!(log.errors()[0].contains("Co-Simulation only"));
            let c = fmi2Instantiate(
                c"test instance".as_ptr(),
                fmi2Type_fmi2CoSimulation,
                ptr::null(),
                ptr::null(),
                &cb,
                0,
                0,
            );
            assert!(c.is_null());
            assert_eq!(log.errors().len(), 1);
            let c = fmi2Instantiate(
                c"x".as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid().as_ptr(),
                ptr::null(),
                ptr::null(),
                0,
                0,
            );
            assert!(c.is_null());
            // a NULL logger is allowed: nothing is logged
            let quiet = fmi2CallbackFunctions { logger: None, ..cb };
            let c = fmi2Instantiate(
                c"q".as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid().as_ptr(),
                ptr::null(),
                &quiet,
                0,
                1,
            );
            assert!(!c.is_null());
            assert_eq!(fmi2DoStep(c, 0.0, 1.0, 1), ERROR);
            fmi2FreeInstance(c);
            fmi2FreeInstance(ptr::null_mut());
            assert_eq!(fmi2DoStep(ptr::null_mut(), 0.0, 1.0, 1), ERROR);
        }
    }

    #[test]
    fn arrays_null_and_length_checks() {
        let log = Log::default();
        let c = running(&log);
        // SAFETY: the pointers are valid for the lengths given, or NULL with length 0.
        unsafe {
            assert_eq!(fmi2SetReal(c, ptr::null(), 0, ptr::null()), OK);
            assert_eq!(fmi2GetReal(c, ptr::null(), 0, ptr::null_mut()), OK);
            assert_eq!(fmi2GetString(c, ptr::null(), 0, ptr::null_mut()), OK);
            assert_eq!(fmi2SetString(c, ptr::null(), 0, ptr::null()), OK);
            let vr = VR_X;
            assert_eq!(fmi2SetReal(c, &vr, 1, ptr::null()), ERROR);
            assert_eq!(fmi2GetReal(c, ptr::null(), 1, &mut 0.0), ERROR);
            assert_eq!(fmi2SetString(c, &vr, 1, &c"a".as_ptr()), ERROR);
            let errors = log.errors();
            assert!(
                errors[0].starts_with("fmi2SetReal: value is NULL"),
                "{errors:?}"
            );
            assert!(errors[2].contains("no String"), "{errors:?}");
            // Booleans are 0/1
            let b = description::VR_IDENTIFICATION_ENABLED;
            let mut out = 7;
            assert_eq!(fmi2GetBoolean(c, &b, 1, &mut out), OK);
            assert_eq!(out, 1);
            fmi2FreeInstance(c);
        }
    }

    #[test]
    fn messages_are_escaped_and_categories_honoured() {
        let log = Log::default();
        let c = instantiate(&log, true);
        // SAFETY: valid instance and arrays.
        unsafe {
            let cats = [c"100%d".as_ptr()];
            assert_eq!(fmi2SetDebugLogging(c, 1, 1, cats.as_ptr()), ERROR);
            let all = log.take();
            let (_, cat, msg) = all.last().unwrap();
            assert_eq!(cat, "logStatusError");
            assert!(msg.contains("\"100%%d\""), "{msg}");
            assert!(
                all.iter().any(|(_, c, _)| c == "logCalls"),
                "loggingOn enables all"
            );
            // switch everything off: errors are still reported, nothing else
            assert_eq!(fmi2SetDebugLogging(c, 0, 0, ptr::null()), OK);
            log.take();
            assert_eq!(fmi2EnterInitializationMode(c), OK);
            assert!(log.take().is_empty());
            assert_eq!(fmi2DoStep(c, 0.0, 1.0, 1), ERROR);
            let all = log.take();
            assert_eq!(all.len(), 1);
            assert!(all[0]
                .2
                .contains("illegal call in state initializationMode"));
            let cats = [c"logEvents".as_ptr()];
            assert_eq!(fmi2SetDebugLogging(c, 1, 1, cats.as_ptr()), OK);
            assert_eq!(fmi2ExitInitializationMode(c), OK);
            let all = log.take();
            assert!(all.iter().all(|(_, c, _)| c == "logEvents") && !all.is_empty());
            fmi2FreeInstance(c);
        }
    }

    /// Regression (a reported bug): after fmi2Instantiate(loggingOn = fmi2True),
    /// fmi2SetDebugLogging(fmi2True, 1, {"logStatusWarning"}) returned fmi2OK but logCalls and
    /// logEvents kept coming. Now only warnings (and errors, always) arrive.
    #[test]
    fn a_category_list_narrows_the_logging_of_instantiate() {
        let log = Log::default();
        let c = instantiate(&log, true);
        let categories = |all: &[(fmi2Status, String, String)]| {
            let mut v: Vec<String> = all.iter().map(|(_, c, _)| c.clone()).collect();
            v.dedup();
            v
        };
        // SAFETY: valid instance and arrays.
        unsafe {
            assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert!(categories(&log.take()).contains(&"logCalls".to_string()));
            let cats = [c"logStatusWarning".as_ptr()];
            assert_eq!(fmi2SetDebugLogging(c, 1, 1, cats.as_ptr()), OK);
            log.take();
            assert_eq!(fmi2EnterInitializationMode(c), OK);
            assert_eq!(fmi2SetReal(c, &VR_V, 1, &-1.0), OK);
            assert_eq!(fmi2ExitInitializationMode(c), WARNING, "negative voltage");
            assert_eq!(
                fmi2DoStep(c, 5.0, 1e-3, 1),
                ERROR,
                "wrong communication point"
            );
            let all = log.take();
            assert_eq!(
                categories(&all),
                ["logStatusWarning", "logStatusError"],
                "{all:?}"
            );
            // a NULL entry is refused by index and changes nothing
            let cats = [c"logEvents".as_ptr(), ptr::null()];
            assert_eq!(fmi2SetDebugLogging(c, 1, 2, cats.as_ptr()), ERROR);
            let errors = log.errors();
            assert_eq!(errors.len(), 1);
            assert!(errors[0].contains("categories[1] is NULL"), "{errors:?}");
            assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 1), OK);
            assert!(log.take().is_empty(), "still only warnings and errors");
            // off with a list: off entirely, errors still reported
            let cats = [c"logEvents".as_ptr()];
            assert_eq!(fmi2SetDebugLogging(c, 0, 1, cats.as_ptr()), OK);
            assert_eq!(fmi2SetReal(c, &VR_V, 1, &-2.0), OK);
            assert_eq!(fmi2DoStep(c, 1e-3, 1e-3, 1), OK);
            assert_eq!(fmi2Terminate(c), OK);
            assert!(log.take().is_empty());
            assert_eq!(fmi2DoStep(c, 2e-3, 1e-3, 1), ERROR);
            assert_eq!(categories(&log.take()), ["logStatusError"]);
            // on again without a list: every category, not the earlier one
            assert_eq!(fmi2SetDebugLogging(c, 1, 0, ptr::null()), OK);
            assert_eq!(fmi2Reset(c), OK);
            let got = categories(&log.take());
            assert!(
                got.contains(&"logCalls".to_string()) && got.contains(&"logEvents".to_string()),
                "{got:?}"
            );
            fmi2FreeInstance(c);
        }
    }

    #[test]
    fn statuses() {
        let log = Log::default();
        let c = instantiate(&log, false);
        // SAFETY: valid instance and out-pointers.
        unsafe {
            let mut t = -1.0;
            assert_eq!(
                fmi2GetRealStatus(c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t),
                ERROR,
                "not before init"
            );
            assert_eq!(fmi2EnterInitializationMode(c), OK);
            assert_eq!(fmi2ExitInitializationMode(c), OK);
            assert_eq!(fmi2DoStep(c, 0.0, 0.25, 1), OK);
            assert_eq!(
                fmi2GetRealStatus(c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t),
                OK
            );
            assert_eq!(t, 0.25);
            let mut b = 1;
            assert_eq!(
                fmi2GetBooleanStatus(c, fmi2StatusKind_fmi2Terminated, &mut b),
                OK
            );
            assert_eq!(b, 0);
            let mut s = OK;
            assert_eq!(
                fmi2GetStatus(c, fmi2StatusKind_fmi2DoStepStatus, &mut s),
                DISCARD
            );
            let mut p: fmi2String = ptr::null();
            assert_eq!(
                fmi2GetStringStatus(c, fmi2StatusKind_fmi2PendingStatus, &mut p),
                DISCARD
            );
            let mut i = 0;
            assert_eq!(
                fmi2GetIntegerStatus(c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut i),
                DISCARD
            );
            assert_eq!(fmi2GetRealStatus(c, 99, &mut t), ERROR);
            assert_eq!(
                fmi2GetRealStatus(c, fmi2StatusKind_fmi2LastSuccessfulTime, ptr::null_mut()),
                ERROR
            );
            assert_eq!(fmi2CancelStep(c), ERROR);
            assert_eq!(
                fmi2GetDirectionalDerivative(
                    c,
                    ptr::null(),
                    0,
                    ptr::null(),
                    0,
                    ptr::null(),
                    ptr::null_mut()
                ),
                ERROR
            );
            assert_eq!(
                fmi2GetRealOutputDerivatives(c, ptr::null(), 0, ptr::null(), ptr::null_mut()),
                ERROR
            );
            assert_eq!(fmi2Terminate(c), OK);
            assert_eq!(
                fmi2GetBooleanStatus(c, fmi2StatusKind_fmi2Terminated, &mut b),
                OK
            );
            assert_eq!(b, 1);
            assert_eq!(fmi2DoStep(c, 0.25, 0.25, 1), ERROR);
            assert_eq!(fmi2Reset(c), OK);
            assert_eq!(
                *inst(c).data(),
                crate::fmi::core::model_data::ModelData::new()
            );
            fmi2FreeInstance(c);
        }
    }

    #[test]
    fn a_panic_becomes_an_error() {
        let log = Log::default();
        let c = running(&log);
        // SAFETY: valid instance.
        let status = unsafe { call(c, Op::GetReal, String::new, |_| panic!("boom 50%")) };
        assert_eq!(status, ERROR);
        let errors = log.errors();
        assert!(errors[0].contains("panic: boom 50%%"), "{errors:?}");
        assert_eq!(inst(c).state(), State::Error);
        // SAFETY: valid instance.
        unsafe {
            assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), ERROR);
            assert_eq!(fmi2Reset(c), OK);
            fmi2FreeInstance(c);
        }
    }

    #[test]
    fn fmu_state_handles_are_checked() {
        let log = Log::default();
        let c = running(&log);
        // SAFETY: valid instance; the FMU-state pointers are either ours or checked garbage.
        unsafe {
            let vr = [VR_X, VR_XDOT, VR_V];
            assert_eq!(
                fmi2SetReal(c, vr.as_ptr(), 3, [0.002, 0.07, 1.0].as_ptr()),
                OK
            );
            let mut s: fmi2FMUstate = ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(c, &mut s), OK);
            assert!(!s.is_null());
            let saved = s;
            for k in 0..10 {
                assert_eq!(fmi2DoStep(c, k as f64 * 0.01, 0.01, 0), OK);
            }
            let f_after = get_real(c, VR_F);
            // overwrite in place: same handle
            let mut s2 = s;
            assert_eq!(fmi2GetFMUstate(c, &mut s2), OK);
            assert_eq!(s2, saved);
            assert_eq!(fmi2SetFMUstate(c, s), OK);
            assert_eq!(get_real(c, VR_F), f_after);
            // foreign and garbage handles
            let mut local = 0u64;
            let garbage: fmi2FMUstate = (&mut local as *mut u64).cast();
            assert_eq!(fmi2SetFMUstate(c, garbage), ERROR);
            assert_eq!(fmi2SetFMUstate(c, ptr::null_mut()), ERROR);
            let mut g = garbage;
            assert_eq!(fmi2GetFMUstate(c, &mut g), ERROR, "non-NULL and not ours");
            // the state itself where its address is expected
            assert_eq!(fmi2GetFMUstate(c, s.cast()), ERROR);
            assert!(log.errors().iter().any(|m| m.contains("where the address")));
            // serialization: size, too small a buffer, exact round trip
            let mut size = 0;
            assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut size), OK);
            let mut buf = vec![0 as fmi2Byte; size];
            assert_eq!(
                fmi2SerializeFMUstate(c, s, buf.as_mut_ptr(), size - 1),
                ERROR
            );
            assert_eq!(fmi2SerializeFMUstate(c, s, buf.as_mut_ptr(), size), OK);
            let mut d: fmi2FMUstate = ptr::null_mut();
            assert_eq!(
                fmi2DeSerializeFMUstate(c, buf.as_ptr(), size - 3, &mut d),
                ERROR
            );
            assert!(d.is_null());
            buf[size / 2] ^= 4;
            assert_eq!(
                fmi2DeSerializeFMUstate(c, buf.as_ptr(), size, &mut d),
                ERROR
            );
            buf[size / 2] ^= 4;
            assert_eq!(fmi2DeSerializeFMUstate(c, buf.as_ptr(), size, &mut d), OK);
            assert!(!d.is_null() && d != s);
            assert_eq!(*held(d), *held(s));
            assert_eq!(inst(c).registry().len(), 2);
            // free: sets NULL; NULL again is ignored; a freed handle is unknown
            let freed = s;
            assert_eq!(fmi2FreeFMUstate(c, &mut s), OK);
            assert!(s.is_null());
            assert_eq!(fmi2FreeFMUstate(c, &mut s), OK);
            assert_eq!(fmi2SetFMUstate(c, freed), ERROR);
            assert_eq!(fmi2FreeFMUstate(c, ptr::null_mut()), ERROR);
            // d is still registered: fmi2FreeInstance frees it
            assert_eq!(inst(c).registry().len(), 1);
            fmi2FreeInstance(c);
        }
    }

    /// Regression (found in the robustness work): fmi2GetFMUstate and fmi2DeSerializeFMUstate
    /// given a handle where the address of one is expected returned fmi2OK and wrote a new handle
    /// into the state's first bytes (when they happened to be zero), corrupting it. Both now
    /// refuse it and touch nothing (fmi2FreeFMUstate frees it: see the next test).
    #[test]
    fn a_state_passed_as_its_own_address_is_refused_where_it_would_be_written() {
        let log = Log::default();
        let c = running(&log);
        // SAFETY: valid instance; the misused pointer is a live handle, refused before use.
        unsafe {
            let mut s: fmi2FMUstate = ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(c, &mut s), OK);
            let before = held(s).clone();
            let mut size = 0;
            assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut size), OK);
            let mut blob = vec![0 as fmi2Byte; size];
            assert_eq!(fmi2SerializeFMUstate(c, s, blob.as_mut_ptr(), size), OK);
            log.take();
            assert_eq!(fmi2GetFMUstate(c, s.cast()), ERROR);
            assert_eq!(
                fmi2DeSerializeFMUstate(c, blob.as_ptr(), size, s.cast()),
                ERROR
            );
            let errors = log.errors();
            assert_eq!(errors.len(), 2, "{errors:?}");
            assert!(errors.iter().all(|m| m.contains("where the address")));
            assert_eq!(*held(s), before, "the state is untouched");
            assert_eq!(inst(c).registry().len(), 1, "no handle was issued");
            assert_eq!(fmi2SetFMUstate(c, s), OK);
            assert_eq!(fmi2FreeFMUstate(c, &mut s), OK);
            fmi2FreeInstance(c);
        }
    }

    /// Interoperability (reported by a user): the C fmusim of Reference-FMUs v0.0.39 calls
    /// fmi2FreeFMUstate(c, state) instead of fmi2FreeFMUstate(c, &state). A live state of this
    /// instance passed so is freed, with a logged warning and fmi2OK (fmusim stops at any status
    /// above fmi2OK); anything else that is not the address of a variable holding one of this
    /// instance's handles is still refused.
    #[test]
    fn fmusim_frees_a_state_passed_as_itself() {
        let (log, log_b) = (Log::default(), Log::default());
        let (c, b) = (running(&log), running(&log_b));
        // SAFETY: valid instances; the pointers passed are NULL, locals, or live handles of
        // either instance, recognized before any write.
        unsafe {
            let mut s: fmi2FMUstate = ptr::null_mut();
            let mut t: fmi2FMUstate = ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(c, &mut s), OK);
            assert_eq!(fmi2GetFMUstate(c, &mut t), OK);
            let mut sb: fmi2FMUstate = ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(b, &mut sb), OK);
            let warnings = [c"logStatusWarning".as_ptr()];
            assert_eq!(fmi2SetDebugLogging(c, 1, 1, warnings.as_ptr()), OK);
            log.take();
            // the fmusim call
            assert_eq!(fmi2FreeFMUstate(c, s.cast()), OK);
            let all = log.take();
            assert_eq!(all.len(), 1, "{all:?}");
            let (status, category, message) = &all[0];
            assert_eq!((*status, category.as_str()), (WARNING, "logStatusWarning"));
            assert!(
                message.contains("was given the FMU state")
                    && message.contains("itself instead of its address")
                    && message.contains("freed it anyway"),
                "{message}"
            );
            assert!(
                message.contains(&format!("{s:p}")),
                "names the state: {message}"
            );
            assert_eq!(inst(c).registry().len(), 1, "s is freed, t is not");
            // s is gone: neither form of a second free, nor any other use, accepts it
            assert_eq!(fmi2SetFMUstate(c, s), ERROR);
            let mut var = s;
            assert_eq!(fmi2FreeFMUstate(c, &mut var), ERROR);
            assert_eq!(var, s, "a refused free leaves the variable");
            let errors = log.errors();
            assert_eq!(errors.len(), 2, "{errors:?}");
            assert!(errors
                .iter()
                .all(|m| m.contains("was not issued by this instance")));
            // still refused: a handle of another instance, as the value of the variable or
            // passed itself; a garbage value in the variable; NULL
            let mut foreign = sb;
            assert_eq!(fmi2FreeFMUstate(c, &mut foreign), ERROR);
            assert_eq!(fmi2FreeFMUstate(c, sb.cast()), ERROR);
            let mut local = [0x5a5a_5a5a_5a5a_5a5a_u64; 4];
            let mut garbage: fmi2FMUstate = local.as_mut_ptr().cast();
            assert_eq!(fmi2FreeFMUstate(c, &mut garbage), ERROR);
            assert_eq!(fmi2FreeFMUstate(c, ptr::null_mut()), ERROR);
            assert_eq!(log.errors().len(), 4);
            assert_eq!(local, [0x5a5a_5a5a_5a5a_5a5a_u64; 4]);
            assert_eq!(inst(c).registry().len(), 1);
            assert_eq!(inst(b).registry().len(), 1, "b's state is still there");
            assert_eq!(fmi2SetFMUstate(b, sb), OK);
            // the state passed itself while logging is off: freed, fmi2OK, no message
            assert_eq!(fmi2SetDebugLogging(c, 0, 0, ptr::null()), OK);
            assert_eq!(fmi2FreeFMUstate(c, t.cast()), OK);
            assert!(log.take().is_empty());
            assert!((inst(c).registry().len() == 0));
            fmi2FreeInstance(c);
            fmi2FreeInstance(b);
        }
    }

    /// A state of another instance passed where the address of a handle is expected: it is
    /// not in this instance's registry, so it is read as the master's variable, which gives the
    /// state's tag (never NULL, never a handle): all three functions refuse it and touch
    /// nothing, in either instance.
    #[test]
    fn a_state_of_another_instance_passed_as_an_address_is_refused_everywhere() {
        let (log_a, log_b) = (Log::default(), Log::default());
        let (a, b) = (running(&log_a), running(&log_b));
        // SAFETY: valid instances; the misused pointer is a live handle of b, of which a reads
        // only the tag.
        unsafe {
            let mut sb: fmi2FMUstate = ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(b, &mut sb), OK);
            let before = held(sb).clone();
            let mut size = 0;
            assert_eq!(fmi2SerializedFMUstateSize(b, sb, &mut size), OK);
            let mut blob = vec![0 as fmi2Byte; size];
            assert_eq!(fmi2SerializeFMUstate(b, sb, blob.as_mut_ptr(), size), OK);
            log_a.take();
            assert_eq!(fmi2GetFMUstate(a, sb.cast()), ERROR);
            assert_eq!(
                fmi2DeSerializeFMUstate(a, blob.as_ptr(), size, sb.cast()),
                ERROR
            );
            assert_eq!(fmi2FreeFMUstate(a, sb.cast()), ERROR);
            let errors = log_a.errors();
            assert_eq!(errors.len(), 3, "{errors:?}");
            assert!(
                errors
                    .iter()
                    .all(|m| m.contains("points to an FMU state (of another instance?)")),
                "{errors:?}"
            );
            assert_eq!(*held(sb), before, "b's state is untouched");
            assert!((inst(a).registry().len() == 0), "a issued nothing");
            assert_eq!(inst(b).registry().len(), 1);
            assert!(log_b.errors().is_empty());
            assert_eq!(fmi2SetFMUstate(b, sb), OK);
            assert_eq!(fmi2FreeFMUstate(b, &mut sb), OK);
            fmi2FreeInstance(a);
            fmi2FreeInstance(b);
        }
    }

    /// fmi2GetBoolean/fmi2SetBoolean convert on the stack up to STACK_BOOLEANS values (no
    /// allocation per step, tests/robustness_memory.rs) and on the heap beyond.
    #[test]
    fn boolean_arrays_of_any_length() {
        let log = Log::default();
        let c = running(&log);
        let b = description::VR_IDENTIFICATION_ENABLED;
        for n in [1, STACK_BOOLEANS, STACK_BOOLEANS + 1, 3 * STACK_BOOLEANS] {
            let vrs = vec![b; n];
            let mut values: Vec<fmi2Boolean> = (0..n).map(|i| i32::from(i % 2 == 0)).collect();
            // SAFETY: valid instance; both arrays hold n elements.
            unsafe {
                assert_eq!(fmi2SetBoolean(c, vrs.as_ptr(), n, values.as_ptr()), OK);
                let last = values[n - 1];
                values.fill(7);
                assert_eq!(fmi2GetBoolean(c, vrs.as_ptr(), n, values.as_mut_ptr()), OK);
                assert!(values.iter().all(|&v| v == last), "n = {n}: {values:?}");
            }
            let mut bad = vrs.clone();
            bad[n - 1] = 9999;
            let mut out = vec![0; n];
            // SAFETY: valid instance; both arrays hold n elements.
            unsafe {
                assert_eq!(fmi2SetBoolean(c, bad.as_ptr(), n, out.as_ptr()), ERROR);
                assert_eq!(fmi2GetBoolean(c, bad.as_ptr(), n, out.as_mut_ptr()), ERROR);
            }
        }
        // SAFETY: valid instance, freed once.
        unsafe { fmi2FreeInstance(c) };
    }

    /// After a failed step the instance is in the error state; a state saved before restores
    /// the run, state machine included.
    #[test]
    fn recovery_from_a_failed_step() {
        let log = Log::default();
        // ẋ = 1e12 at the tightest tolerance makes the integrator's step size underflow.
        let c = instantiate(&log, false);
        // SAFETY: `c` is a live instance.
        unsafe {
            assert_eq!(fmi2SetupExperiment(c, 1, 1e-14, 0.0, 0, 0.0), OK);
            assert_eq!(fmi2EnterInitializationMode(c), OK);
            assert_eq!(fmi2ExitInitializationMode(c), OK);
        }
        // SAFETY: valid instance and arrays.
        unsafe {
            let mut s: fmi2FMUstate = ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(c, &mut s), OK);
            let vr = [VR_XDOT];
            assert_eq!(fmi2SetReal(c, vr.as_ptr(), 1, [1e12].as_ptr()), OK);
            let status = fmi2DoStep(c, 0.0, 1.0, 1);
            assert_eq!(status, ERROR);
            assert_eq!(inst(c).state(), State::Error);
            assert!(log.errors().iter().any(|m| m.contains("error state")));
            assert_eq!(fmi2DoStep(c, 0.0, 1.0, 1), ERROR);
            let _ = get_real(c, VR_F);
            let lambda = [VR_LAMBDA];
            assert_eq!(fmi2SetReal(c, lambda.as_ptr(), 1, [0.99].as_ptr()), ERROR);
            assert_eq!(fmi2SetFMUstate(c, s), OK);
            assert_eq!(inst(c).state(), State::StepMode);
            assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), OK);
            fmi2FreeInstance(c);
        }
    }

    #[test]
    fn independent_instances() {
        let (la, lb) = (Log::default(), Log::default());
        let (a, b) = (running(&la), running(&lb));
        // SAFETY: valid instances and arrays.
        unsafe {
            let vr = [VR_X, VR_XDOT, VR_V];
            assert_eq!(
                fmi2SetReal(a, vr.as_ptr(), 3, [0.001, 0.05, 1.0].as_ptr()),
                OK
            );
            assert_eq!(
                fmi2SetReal(b, vr.as_ptr(), 3, [0.001, 0.05, 1.0].as_ptr()),
                OK
            );
            for k in 0..5 {
                assert_eq!(fmi2DoStep(a, k as f64 * 0.01, 0.01, 1), OK);
                assert_eq!(fmi2DoStep(b, k as f64 * 0.01, 0.01, 1), OK);
            }
            assert_eq!(inst(a).data(), inst(b).data());
            assert_eq!(fmi2DoStep(a, 0.05, 0.01, 1), OK);
            assert_ne!(inst(a).data(), inst(b).data());
            let mut s: fmi2FMUstate = ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(a, &mut s), OK);
            assert_eq!(fmi2SetFMUstate(b, s), ERROR, "a state of another instance");
            fmi2FreeInstance(a);
            fmi2FreeInstance(b);
        }
    }
}
