//! The exported FMI 2.0 C functions. Each one checks its pointers, converts them to Rust
//! values and calls [`Instance`] inside `catch_unwind`; every signature is checked at compile
//! time against the standard's typedefs (`fmi-sys`, generated from `fmi2FunctionTypes.h`).

#![allow(non_snake_case, non_upper_case_globals)]

use super::description::GUID;
use super::instance::{CallResult, Failure, FailureKind, Func, Instance, ModelData, State};
use super::logging::Logger;
use super::snapshot;
use fmi_sys::fmi2::*;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

const OK: fmi2Status = fmi2Status_fmi2OK;
const WARNING: fmi2Status = fmi2Status_fmi2Warning;
const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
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

/// The message of a caught panic.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_owned()
    }
}

/// Runs `body` on the instance behind `c`: null check, call trace, state-machine check,
/// `catch_unwind`, error logging, and the mapping to an `fmi2Status`.
///
/// # Safety
/// `c` must be null or a pointer returned by [`fmi2Instantiate`] and not yet freed, not used
/// concurrently by another thread (FMI 2.0 §2.1.4).
unsafe fn call(
    c: fmi2Component,
    func: Func,
    trace: impl FnOnce() -> String,
    body: impl FnOnce(&mut Instance) -> CallResult,
) -> fmi2Status {
    if c.is_null() {
        // no instance, so no logger to report to
        return ERROR;
    }
    // SAFETY: by this function's contract `c` came from `Box::into_raw` in fmi2Instantiate,
    // is still alive and is not aliased during the call.
    let inst = unsafe { &mut *c.cast::<Instance>() };
    let result = catch_unwind(AssertUnwindSafe(|| {
        inst.warned = false;
        inst.logger.call(|| format!("{}({})", func.name(), trace()));
        inst.check_state(func)?;
        body(inst)
    }));
    match result {
        Ok(Ok(())) if inst.warned => WARNING,
        Ok(Ok(())) => OK,
        Ok(Err(Failure { message, kind })) => {
            let message = format!("{}: {message}", func.name());
            match kind {
                FailureKind::Discard => {
                    inst.logger.discard(&message);
                    DISCARD
                }
                FailureKind::Rejected => {
                    inst.logger.error(&message);
                    ERROR
                }
                FailureKind::Failed => {
                    inst.data.state = State::Error;
                    inst.logger.error(&format!(
                        "{message} [the instance is now in the error state: restore an FMU state, or call fmi2Reset or fmi2FreeInstance]"
                    ));
                    ERROR
                }
            }
        }
        Err(payload) => {
            inst.data.state = State::Error;
            inst.logger.error(&format!(
                "{}: internal error (panic: {}); the instance is now in the error state",
                func.name(),
                panic_message(payload.as_ref())
            ));
            ERROR
        }
    }
}

/// The error for a NULL array of non-zero length.
#[cold]
#[inline(never)]
fn null_array(what: &str, n: usize) -> Failure {
    Failure::rejected(format!("{what} is NULL but its length is {n}"))
}

/// An input array of `n` elements.
///
/// # Safety
/// If `n > 0` and `p` is not null, `p` must point to `n` readable, initialized elements that
/// stay valid and unmodified for `'a`.
unsafe fn input_slice<'a, T>(p: *const T, n: usize, what: &str) -> CallResult<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(null_array(what, n));
    }
    // SAFETY: non-null, and the caller guarantees n valid elements (FMI 2.0 array contract).
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// An output array of `n` elements.
///
/// # Safety
/// If `n > 0` and `p` is not null, `p` must point to `n` writable elements, not aliased, valid
/// for `'a`.
unsafe fn output_slice<'a, T>(p: *mut T, n: usize, what: &str) -> CallResult<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(null_array(what, n));
    }
    // SAFETY: non-null, and the caller guarantees n writable elements (FMI 2.0 array
    // contract); the master does not access them during the call.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// A NUL-terminated string argument.
///
/// # Safety
/// `p` must be null or point to a NUL-terminated string valid for `'a`.
unsafe fn c_str<'a>(p: *const c_char, what: &str) -> CallResult<&'a str> {
    if p.is_null() {
        return Err(Failure::rejected(format!("{what} is NULL")));
    }
    // SAFETY: non-null and NUL-terminated by the caller's contract.
    unsafe { CStr::from_ptr(p) }
        .to_str()
        .map_err(|_| Failure::rejected(format!("{what} is not valid UTF-8")))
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
            Func::SetDebugLogging,
            || format!("loggingOn = {on}, nCategories = {nCategories}"),
            |inst| {
                // `categories` holds nCategories NUL-terminated strings (FMI contract).
                let cats = input_slice(categories, nCategories, "categories")?;
                let names = cats
                    .iter()
                    .enumerate()
                    .map(|(i, &p)| c_str(p, &format!("categories[{i}]")))
                    .collect::<CallResult<Vec<&str>>>()?;
                inst.logger
                    .set_debug_logging(on, &names)
                    .map_err(Failure::rejected)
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
        let logger = Logger::new(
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
        let inst = Box::new(Instance::new(logger));
        inst.logger.event(&format!(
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
        inst.logger.call(|| "fmi2FreeInstance()".into());
        for address in &inst.states {
            // SAFETY: every address in the registry came from Box::into_raw of a Held in
            // `issue` for this instance and was removed from it when freed, so each is freed
            // once here.
            drop(unsafe { Box::from_raw(*address as *mut Held) });
        }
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
            Func::SetupExperiment,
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
        call(c, Func::EnterInitializationMode, String::new, |inst| {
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
        call(c, Func::ExitInitializationMode, String::new, |inst| {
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
    unsafe { call(c, Func::Terminate, String::new, |inst| inst.terminate()) }
}

/// Back to the just-instantiated state (start values); logging settings are kept.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`].
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded FMI contract of `c`.
    unsafe { call(c, Func::Reset, String::new, |inst| inst.reset()) }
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
            Func::GetReal,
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
            Func::GetInteger,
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
            Func::GetBoolean,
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
            Func::GetString,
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
            Func::SetReal,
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
            Func::SetInteger,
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
            Func::SetBoolean,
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
            Func::SetString,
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

/// What an FMU-state handle points to: a tag, then the model data. The tag comes first
/// (`repr(C)`) and is never written after the box is made, so that reading a handle's first
/// word, as happens when a master passes a state of *another* instance where the address of an
/// `fmi2FMUstate` variable is expected, reads this initialized value, which is neither NULL nor
/// any registered handle (it is odd; handles are aligned), and the call is refused without
/// touching the state. Without it those bytes were whatever `ModelData`'s layout put there; in
/// the release where the fmusim problem was reported they were 0, read as NULL:
/// fmi2FreeFMUstate returned fmi2OK doing nothing, and fmi2GetFMUstate wrote a new handle into
/// the other instance's state.
#[repr(C)]
struct Held {
    tag: usize,
    data: ModelData,
}

/// The tag of every [`Held`] ("MRDSTATE" on 64-bit targets).
const HELD_TAG: usize = 0x4D52_4453_5441_5445_u64 as usize;
const _: () = assert!(HELD_TAG % 2 == 1, "odd, so never an aligned handle");

/// Whether `state` is a handle this instance issued and has not freed.
fn registered(inst: &Instance, state: fmi2FMUstate) -> bool {
    !state.is_null() && inst.states.contains(&(state as usize))
}

/// The model data of a registered handle (only the `data` field is borrowed, never the tag).
///
/// # Safety
/// `state` is registered in a live instance (so it came from [`issue`] and is not freed), and
/// no other reference to its data exists for `'a`.
unsafe fn held<'a>(state: fmi2FMUstate) -> &'a mut ModelData {
    // SAFETY: by the contract, a live Held box that nobody else references.
    unsafe { &mut (*state.cast::<Held>()).data }
}

/// A new handle holding `data`, registered in `inst`.
fn issue(inst: &mut Instance, data: ModelData) -> fmi2FMUstate {
    let address = Box::into_raw(Box::new(Held {
        tag: HELD_TAG,
        data,
    }));
    inst.states.insert(address as usize);
    address.cast()
}

/// Unregisters and frees a handle of `inst`.
///
/// # Safety
/// `registered(inst, state)`, and no reference to its data is live.
unsafe fn release(inst: &mut Instance, state: fmi2FMUstate) {
    inst.states.remove(&(state as usize));
    // SAFETY: registered, so it came from Box::into_raw in `issue`; it has just been removed
    // from the registry, so it is freed once.
    drop(unsafe { Box::from_raw(state.cast::<Held>()) });
}

/// Refuses a handle of this instance passed where the address of a handle (`fmi2FMUstate*`) is
/// expected, in fmi2GetFMUstate and fmi2DeSerializeFMUstate: the FMU would otherwise read the
/// state's first bytes as a handle, and write a new handle into them. (fmi2FreeFMUstate frees
/// such a state instead, see there.)
fn check_not_a_state(inst: &Instance, slot: *mut fmi2FMUstate) -> CallResult {
    if registered(inst, slot.cast()) {
        return Err(Failure::rejected(
            "got an FMU state where the address of one (fmi2FMUstate*) is expected; nothing done",
        ));
    }
    Ok(())
}

/// The value of the master's `fmi2FMUstate` variable at `slot`, which is neither NULL nor a
/// handle of `inst` (checked by the caller).
///
/// # Safety
/// FMI contract: `slot` points to a readable `fmi2FMUstate`, or is a live handle of another
/// instance of this FMU (whose first word is the immutable tag).
unsafe fn read_variable(slot: *mut fmi2FMUstate) -> CallResult<fmi2FMUstate> {
    // SAFETY: by the contract, an initialized, readable word.
    let value = unsafe { slot.read() };
    if value as usize == HELD_TAG {
        return Err(Failure::rejected(format!(
            "FMUstate = {slot:p} points to an FMU state (of another instance?), not to an fmi2FMUstate variable; nothing done"
        )));
    }
    Ok(value)
}

fn unknown_state(state: fmi2FMUstate) -> Failure {
    Failure::rejected(format!(
        "FMU state {state:p} was not issued by this instance or was already freed"
    ))
}

/// Stores `data` for the handle variable at `slot` (neither NULL nor a handle of `inst`): into
/// a new handle written there if it holds NULL, else into the registered handle it holds
/// (overwritten in place). Returns the handle.
///
/// # Safety
/// FMI contract: `slot` points to the master's readable and writable `fmi2FMUstate` variable,
/// or is a live handle of another instance (refused by [`read_variable`] before any write).
unsafe fn store(
    inst: &mut Instance,
    slot: *mut fmi2FMUstate,
    data: ModelData,
) -> CallResult<fmi2FMUstate> {
    // SAFETY: forwarded contract.
    let current = unsafe { read_variable(slot)? };
    if current.is_null() {
        let handle = issue(inst, data);
        // SAFETY: a variable of the master (read_variable refused a state), writable by the
        // FMI contract.
        unsafe { slot.write(handle) };
        Ok(handle)
    } else if registered(inst, current) {
        // SAFETY: registered in this instance, which is not in another call; no reference to
        // its data is live.
        *unsafe { held(current) } = data;
        Ok(current)
    } else {
        Err(unknown_state(current))
    }
}

/// Copies the whole model data (parameters, inputs, run, state-machine state) into an FMU
/// state: a new one if `*FMUstate` is NULL, else the given one (issued by this instance) is
/// overwritten.
///
/// # Safety
/// FMI 2.0 contract: `c` from [`fmi2Instantiate`]; `FMUstate` points to a writable handle
/// (unless it is NULL or itself an FMU state, which are refused before any write).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: forwarded FMI contract of `c`; `FMUstate` is checked for NULL before use.
    unsafe {
        call(c, Func::GetFmuState, String::new, |inst| {
            if FMUstate.is_null() {
                return Err(Failure::rejected("FMUstate is NULL"));
            }
            check_not_a_state(inst, FMUstate)?;
            let data = inst.data.clone();
            // SAFETY: non-null and not one of our handles, so by the FMI contract it points
            // to a handle variable the master owns.
            let handle = store(inst, FMUstate, data)?;
            inst.logger.event(&format!(
                "FMU state {handle:p} taken at t = {}",
                inst.data.time()
            ));
            Ok(())
        })
    }
}

/// Restores an FMU state issued by this instance (including its state-machine state, so that
/// a run can be resumed after an error).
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
            Func::SetFmuState,
            || format!("FMUstate = {FMUstate:p}"),
            |inst| {
                if !registered(inst, FMUstate) {
                    return Err(unknown_state(FMUstate));
                }
                // SAFETY: registered in this instance; no other reference to it is live.
                let data = held(FMUstate).clone();
                inst.data = data;
                inst.logger.event(&format!(
                    "FMU state {FMUstate:p} restored: t = {}, state {}",
                    inst.data.time(),
                    inst.data.state.name()
                ));
                Ok(())
            },
        )
    }
}

/// Frees an FMU state issued by this instance and sets `*FMUstate` to NULL (`*FMUstate == NULL`
/// is accepted and ignored).
///
/// A live state of this instance passed *itself*, where its address is expected, is freed too,
/// with fmi2Warning: the C `fmusim` of Reference-FMUs v0.0.39 does exactly that, in
/// `fmusim/FMIUtil.c` (`FMIRestoreFMUStateFromFile`, line 630, and `FMISaveFMUStateToFile`,
/// line 703: `void* FMUState = NULL; ... CALL(FMI2FreeFMUstate(S, FMUState));`, where the
/// `fmi2FMUstate*` parameter of `FMI2FreeFMUstate` in `src/FMI2.c` takes the `void*` state
/// without a cast or an `&`). The case is unambiguous: the registry holds every handle this
/// instance issued, and no master variable can lie at the address of one of them, so the
/// pointer is compared with the registry *before* it is read as an address; whatever is not one
/// of this instance's live handles is then read as the master's variable, as before (and a
/// state of another instance is refused there by its tag).
///
/// fmusim v0.0.39 itself still stops at that warning: its `CALL` macro (`fmusim/FMIUtil.c`
/// line 11, `fmusim/FMI2CSSimulation.c` line 7) treats any status above fmi2OK as a failure.
/// `--final-fmu-state-file` writes the file and then exits with status 1; with
/// `--initial-fmu-state-file` the restore returns the warning and the run ends before its first
/// step (`FMI2CSSimulation.c` line 44). Only fmi2OK would let it through.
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
            Func::FreeFmuState,
            || format!("FMUstate = {FMUstate:p}"),
            |inst| {
                if FMUstate.is_null() {
                    return Err(Failure::rejected(
                        "FMUstate is NULL (expected the address of an FMU state)",
                    ));
                }
                let itself: fmi2FMUstate = FMUstate.cast();
                if registered(inst, itself) {
                    // SAFETY: registered (the pointer value itself, never read as an address);
                    // no reference to it is live.
                    release(inst, itself);
                    inst.warn(&format!(
                        "fmi2FreeFMUstate was given the FMU state {itself:p} itself instead of its address (an fmi2FMUstate*, as the C fmusim of Reference-FMUs v0.0.39 passes it); freed it anyway. The variable that held it could not be set to NULL: do not use its value again"
                    ));
                    return Ok(());
                }
                // SAFETY: non-null, and not one of our handles, so by the FMI contract it is the
                // master's fmi2FMUstate variable (or a state of another instance, refused by its
                // tag).
                let state = read_variable(FMUstate)?;
                if state.is_null() {
                    return Ok(());
                }
                if !registered(inst, state) {
                    return Err(unknown_state(state));
                }
                // SAFETY: registered; no reference to it is live.
                release(inst, state);
                // SAFETY: the master's variable (read_variable refused a state), writable by
                // the FMI contract.
                FMUstate.write(ptr::null_mut());
                Ok(())
            },
        )
    }
}

fn serialized(inst: &Instance, state: fmi2FMUstate) -> CallResult<Vec<u8>> {
    if !registered(inst, state) {
        return Err(unknown_state(state));
    }
    // SAFETY: registered in this instance; no other reference to it is live during the call.
    let data = unsafe { held(state) };
    snapshot::serialize(data).map_err(Failure::rejected)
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
            Func::SerializedFmuStateSize,
            || format!("FMUstate = {FMUstate:p}"),
            |inst| {
                if size.is_null() {
                    return Err(Failure::rejected("size is NULL"));
                }
                let blob = serialized(inst, FMUstate)?;
                // SAFETY: non-null and writable (FMI contract).
                *size = blob.len();
                Ok(())
            },
        )
    }
}

/// Writes the serialized form (see [`snapshot`]) into `serializedState[0..size]`; `size` must
/// be at least [`fmi2SerializedFMUstateSize`].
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
            Func::SerializeFmuState,
            || format!("FMUstate = {FMUstate:p}, size = {size}"),
            |inst| {
                let blob = serialized(inst, FMUstate)?;
                if size < blob.len() {
                    return Err(Failure::rejected(format!(
                    "size = {size} is too small: the serialized state has {} bytes (fmi2SerializedFMUstateSize)",
                    blob.len()
                )));
                }
                let out =
                    output_slice(serializedState.cast::<u8>(), blob.len(), "serializedState")?;
                out.copy_from_slice(&blob);
                Ok(())
            },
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
            Func::DeSerializeFmuState,
            || format!("size = {size}"),
            |inst| {
                if FMUstate.is_null() {
                    return Err(Failure::rejected("FMUstate is NULL"));
                }
                check_not_a_state(inst, FMUstate)?;
                let blob = input_slice(serializedState.cast::<u8>(), size, "serializedState")?;
                let data = snapshot::deserialize(blob).map_err(Failure::rejected)?;
                // SAFETY: non-null and not one of our handles, so it points to the master's
                // handle variable (FMI contract).
                store(inst, FMUstate, data)?;
                Ok(())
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
            Func::GetDirectionalDerivative,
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
            Func::SetRealInputDerivatives,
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
            Func::GetRealOutputDerivatives,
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
            Func::DoStep,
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
    unsafe { call(c, Func::CancelStep, String::new, |_| Ok(())) }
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
            Func::GetStatus,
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
            Func::GetRealStatus,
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
            Func::GetIntegerStatus,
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
            Func::GetBooleanStatus,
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
            Func::GetStringStatus,
            || format!("s = {s}"),
            |_| not_available(s, "fmi2GetStringStatus"),
        )
    }
}

#[cfg(test)]
mod tests {
    //! The C ABI driven from Rust, as an importer would.

    use super::*;
    use crate::fmi::description::{self, VR_F, VR_LAMBDA, VR_V, VR_X, VR_XDOT};
    use std::cell::RefCell;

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
            assert_eq!(inst(c).data, ModelData::new());
            fmi2FreeInstance(c);
        }
    }

    #[test]
    fn a_panic_becomes_an_error() {
        let log = Log::default();
        let c = running(&log);
        // SAFETY: valid instance.
        let status = unsafe { call(c, Func::GetReal, String::new, |_| panic!("boom 50%")) };
        assert_eq!(status, ERROR);
        let errors = log.errors();
        assert!(errors[0].contains("panic: boom 50%%"), "{errors:?}");
        assert_eq!(inst(c).data.state, State::Error);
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
            assert_eq!(inst(c).states.len(), 2);
            // free: sets NULL; NULL again is ignored; a freed handle is unknown
            let freed = s;
            assert_eq!(fmi2FreeFMUstate(c, &mut s), OK);
            assert!(s.is_null());
            assert_eq!(fmi2FreeFMUstate(c, &mut s), OK);
            assert_eq!(fmi2SetFMUstate(c, freed), ERROR);
            assert_eq!(fmi2FreeFMUstate(c, ptr::null_mut()), ERROR);
            // d is still registered: fmi2FreeInstance frees it
            assert_eq!(inst(c).states.len(), 1);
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
            assert_eq!(inst(c).states.len(), 1, "no handle was issued");
            assert_eq!(fmi2SetFMUstate(c, s), OK);
            assert_eq!(fmi2FreeFMUstate(c, &mut s), OK);
            fmi2FreeInstance(c);
        }
    }

    /// Interoperability (reported by a user): the C fmusim of Reference-FMUs v0.0.39 calls
    /// fmi2FreeFMUstate(c, state) instead of fmi2FreeFMUstate(c, &state). A live state of this
    /// instance passed so is freed, with fmi2Warning and a message; anything else that is not the
    /// address of a variable holding one of this instance's handles is still refused.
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
            assert_eq!(fmi2FreeFMUstate(c, s.cast()), WARNING);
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
            assert_eq!(inst(c).states.len(), 1, "s is freed, t is not");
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
            assert_eq!(inst(c).states.len(), 1);
            assert_eq!(inst(b).states.len(), 1, "b's state is still there");
            assert_eq!(fmi2SetFMUstate(b, sb), OK);
            // the state passed itself while logging is off: freed, fmi2Warning, no message
            assert_eq!(fmi2SetDebugLogging(c, 0, 0, ptr::null()), OK);
            assert_eq!(fmi2FreeFMUstate(c, t.cast()), WARNING);
            assert!(log.take().is_empty());
            assert!(inst(c).states.is_empty());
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
            assert!(inst(a).states.is_empty(), "a issued nothing");
            assert_eq!(inst(b).states.len(), 1);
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
            assert_eq!(inst(c).data.state, State::Error);
            assert!(log.errors().iter().any(|m| m.contains("error state")));
            assert_eq!(fmi2DoStep(c, 0.0, 1.0, 1), ERROR);
            let _ = get_real(c, VR_F);
            let lambda = [VR_LAMBDA];
            assert_eq!(fmi2SetReal(c, lambda.as_ptr(), 1, [0.99].as_ptr()), ERROR);
            assert_eq!(fmi2SetFMUstate(c, s), OK);
            assert_eq!(inst(c).data.state, State::StepComplete);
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
            assert_eq!(inst(a).data, inst(b).data);
            assert_eq!(fmi2DoStep(a, 0.05, 0.01, 1), OK);
            assert_ne!(inst(a).data, inst(b).data);
            let mut s: fmi2FMUstate = ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(a, &mut s), OK);
            assert_eq!(fmi2SetFMUstate(b, s), ERROR, "a state of another instance");
            fmi2FreeInstance(a);
            fmi2FreeInstance(b);
        }
    }
}
