//! FMU states for both FMI versions: the handles an instance issued, and the Get/Set/Free/
//! Serialize/Deserialize operations on them. The front-ends pass the importer's pointers
//! through unchanged (`fmi2FMUstate` and `fmi3FMUState` are both `void*`); every handle is
//! checked against the registry before it is dereferenced.
//!
//! (The handles themselves, and the set of live ones, are [`super::handles`].)

use super::failure::{CallResult, Failure};
use super::handles::HELD_TAG;
pub(in crate::fmi) use super::handles::{held, Handle};
use super::instance::Instance;
use super::model_data::ModelData;
use super::snapshot;
use super::state::Op;
use std::ptr;

/// A new handle holding `data`, registered in `inst`.
fn issue(inst: &mut Instance, data: ModelData) -> Handle {
    inst.registry_mut().issue(data)
}

/// Unregisters and frees a handle of `inst`.
///
/// # Safety
/// `inst.registry().contains(state)`, and no reference to its data is live.
unsafe fn release(inst: &mut Instance, state: Handle) {
    // SAFETY: forwarded contract.
    unsafe { inst.registry_mut().release(state) }
}

/// Refuses a handle of this instance passed where the address of a handle is expected, in
/// GetFMUState and DeserializeFMUState: the FMU would otherwise read the state's first bytes as
/// a handle, and write a new handle into them. (FreeFMUState frees such a state instead, see
/// [`free`].)
fn check_not_a_state(inst: &Instance, slot: *mut Handle) -> CallResult {
    if inst.registry().contains(slot.cast()) {
        return Err(Failure::rejected(
            "got an FMU state where the address of one (FMU-state variable*) is expected; nothing done",
        ));
    }
    Ok(())
}

/// The value of the master's FMU-state variable at `slot`, which is neither NULL nor a handle
/// of `inst` (checked by the caller).
///
/// # Safety
/// FMI contract: `slot` points to a readable handle variable, or is a live handle of another
/// instance of this FMU (whose first word is the immutable tag).
unsafe fn read_variable(slot: *mut Handle) -> CallResult<Handle> {
    // SAFETY: by the contract, an initialized, readable word.
    let value = unsafe { slot.read() };
    if value as usize == HELD_TAG {
        return Err(Failure::rejected(format!(
            "FMUstate = {slot:p} points to an FMU state (of another instance?), not to an FMU-state variable; nothing done"
        )));
    }
    Ok(value)
}

fn unknown_state(state: Handle) -> Failure {
    Failure::rejected(format!(
        "FMU state {state:p} was not issued by this instance or was already freed"
    ))
}

/// Stores `data` for the handle variable at `slot` (neither NULL nor a handle of `inst`): into
/// a new handle written there if it holds NULL, else into the registered handle it holds
/// (overwritten in place). Returns the handle.
///
/// # Safety
/// FMI contract: `slot` points to the master's readable and writable handle variable, or is a
/// live handle of another instance (refused by [`read_variable`] before any write).
unsafe fn store(inst: &mut Instance, slot: *mut Handle, data: ModelData) -> CallResult<Handle> {
    // SAFETY: forwarded contract.
    let current = unsafe { read_variable(slot)? };
    if current.is_null() {
        let handle = issue(inst, data);
        // SAFETY: a variable of the master (read_variable refused a state), writable by the
        // FMI contract.
        unsafe { slot.write(handle) };
        Ok(handle)
    } else if inst.registry().contains(current) {
        // SAFETY: registered in this instance, which is not in another call; no reference to
        // its data is live.
        *unsafe { held(current) } = data;
        Ok(current)
    } else {
        Err(unknown_state(current))
    }
}

/// GetFMUState: copies the whole model data (parameters, inputs, run, state-machine state) into
/// an FMU state: a new one if `*slot` is NULL, else the given one (issued by this instance) is
/// overwritten.
///
/// # Safety
/// FMI contract: `slot` points to a writable handle variable (unless it is NULL or itself an
/// FMU state, which are refused before any write).
pub unsafe fn get(inst: &mut Instance, slot: *mut Handle) -> CallResult {
    if slot.is_null() {
        return Err(Failure::rejected("FMUstate is NULL"));
    }
    check_not_a_state(inst, slot)?;
    let data = inst.data().clone();
    // SAFETY: non-null and not one of our handles, so by the FMI contract it points to a
    // handle variable the master owns.
    let handle = unsafe { store(inst, slot, data)? };
    inst.logger().event(&format!(
        "FMU state {handle:p} taken at t = {}",
        inst.time()
    ));
    Ok(())
}

/// SetFMUState: restores an FMU state issued by this instance (including its state-machine
/// state, so that a run can be resumed after an error).
pub fn set(inst: &mut Instance, state: Handle) -> CallResult {
    if !inst.registry().contains(state) {
        return Err(unknown_state(state));
    }
    // SAFETY: registered in this instance; no other reference to it is live.
    let data = unsafe { held(state) }.clone();
    inst.restore(data);
    let api = inst.api();
    inst.logger().event(&format!(
        "FMU state {state:p} restored: t = {}, state {}",
        inst.time(),
        inst.state().name(api)
    ));
    Ok(())
}

/// FreeFMUState: frees an FMU state issued by this instance and sets `*slot` to NULL (`*slot ==
/// NULL` is accepted and ignored).
///
/// A live state of this instance passed *itself*, where its address is expected, is freed too,
/// with a warning: the C `fmusim` of Reference-FMUs v0.0.39 does exactly that, in
/// `fmusim/FMIUtil.c` (`FMIRestoreFMUStateFromFile`, line 630, and `FMISaveFMUStateToFile`,
/// line 703: `void* FMUState = NULL; ... CALL(FMI2FreeFMUstate(S, FMUState));`, where the
/// `fmi2FMUstate*` parameter of `FMI2FreeFMUstate` in `src/FMI2.c` takes the `void*` state
/// without a cast or an `&`). The case is unambiguous: the registry holds every handle this
/// instance issued, and no master variable can lie at the address of one of them, so the
/// pointer is compared with the registry *before* it is read as an address; whatever is not one
/// of this instance's live handles is then read as the master's variable, as before (and a
/// state of another instance is refused there by its tag).
///
/// The call returns fmi2OK, with the warning logged under `logStatusWarning` (if enabled):
/// fmusim's `CALL` macro (`fmusim/FMIUtil.c` line 11, `fmusim/FMI2CSSimulation.c` line 7)
/// treats any status above fmi2OK as a failure, so with fmi2Warning `--final-fmu-state-file`
/// wrote the file and then exited with status 1, and `--initial-fmu-state-file` ended the run
/// before its first step (`FMI2CSSimulation.c` line 44). The state is freed exactly as asked;
/// what the master cannot get is its variable set to NULL, which the message says.
///
/// # Safety
/// FMI contract: `slot` points to a readable and writable handle variable (unless it is NULL or
/// itself an FMU state, which are recognized before any write).
pub unsafe fn free(inst: &mut Instance, slot: *mut Handle) -> CallResult {
    if slot.is_null() {
        return Err(Failure::rejected(
            "FMUstate is NULL (expected the address of an FMU state)",
        ));
    }
    let itself: Handle = slot.cast();
    if inst.registry().contains(itself) {
        // SAFETY: registered (the pointer value itself, never read as an address); no
        // reference to it is live.
        unsafe { release(inst, itself) };
        let function = Op::FreeFmuState.name(inst.api());
        inst.warn_repaired(&format!(
            "{function} was given the FMU state {itself:p} itself instead of its address (as the C fmusim of Reference-FMUs v0.0.39 passes it); freed it anyway. The variable that held it could not be set to NULL: do not use its value again"
        ));
        return Ok(());
    }
    // SAFETY: non-null, and not one of our handles, so by the FMI contract it is the master's
    // handle variable (or a state of another instance, refused by its tag).
    let state = unsafe { read_variable(slot)? };
    if state.is_null() {
        return Ok(());
    }
    if !inst.registry().contains(state) {
        return Err(unknown_state(state));
    }
    // SAFETY: registered; no reference to it is live.
    unsafe { release(inst, state) };
    // SAFETY: the master's variable (read_variable refused a state), writable by the FMI
    // contract.
    unsafe { slot.write(ptr::null_mut()) };
    Ok(())
}

/// The serialized form (see [`snapshot`]) of an FMU state issued by this instance.
pub fn serialize(inst: &Instance, state: Handle) -> CallResult<Vec<u8>> {
    if !inst.registry().contains(state) {
        return Err(unknown_state(state));
    }
    // SAFETY: registered in this instance; no other reference to it is live during the call.
    let data = unsafe { held(state) };
    snapshot::serialize(data, inst.api()).map_err(|e| Failure::rejected(e.to_string()))
}

/// SerializedFMUStateSize: the length of the serialized form of `state` into `*size`.
///
/// # Safety
/// FMI contract: `size` is NULL (refused) or points to a writable `size_t`.
pub unsafe fn serialized_size(inst: &Instance, state: Handle, size: *mut usize) -> CallResult {
    if size.is_null() {
        return Err(Failure::rejected("size is NULL"));
    }
    let blob = serialize(inst, state)?;
    // SAFETY: non-null and writable (FMI contract).
    unsafe { size.write(blob.len()) };
    Ok(())
}

/// SerializeFMUState: the serialized form of `state` into `buffer[0..size]`; `size` must be at
/// least SerializedFMUStateSize's.
///
/// # Safety
/// FMI contract: `buffer` holds `size` writable bytes.
pub unsafe fn serialize_into(
    inst: &Instance,
    state: Handle,
    buffer: *mut u8,
    size: usize,
) -> CallResult {
    let blob = serialize(inst, state)?;
    if size < blob.len() {
        return Err(Failure::rejected(format!(
            "size = {size} is too small: the serialized state has {} bytes ({})",
            blob.len(),
            Op::SerializedFmuStateSize.name(inst.api())
        )));
    }
    // SAFETY: at least blob.len() writable bytes (FMI contract, size checked above).
    unsafe { super::guard::output_slice(buffer, blob.len(), "serializedState") }?
        .copy_from_slice(&blob);
    Ok(())
}

/// DeserializeFMUState: decodes a serialized FMU state (checked: magic, version, GUID, lengths,
/// checksum, content) into a new handle (`*slot == NULL`) or into a handle this instance issued.
///
/// # Safety
/// FMI contract: `slot` points to a readable and writable handle variable (unless it is NULL or
/// itself an FMU state, which are refused before any write).
pub unsafe fn deserialize(inst: &mut Instance, blob: &[u8], slot: *mut Handle) -> CallResult {
    if slot.is_null() {
        return Err(Failure::rejected("FMUstate is NULL"));
    }
    check_not_a_state(inst, slot)?;
    let data =
        snapshot::deserialize(blob, inst.api()).map_err(|e| Failure::rejected(e.to_string()))?;
    // SAFETY: non-null and not one of our handles, so it points to the master's handle
    // variable (FMI contract).
    unsafe { store(inst, slot, data)? };
    Ok(())
}
