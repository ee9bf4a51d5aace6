//! The handles of the FMU states an instance issued: what a handle points to and the set of
//! live ones. The instance owns its [`Registry`]; the operations on FMU states are in
//! [`super::registry`], above both.
//!
//! What a handle points to: a tag, then the model data. The tag comes first (`repr(C)`) and is
//! never written after the box is made, so that reading a handle's first word, as happens when
//! a master passes a state of *another* instance where the address of an FMU-state variable is
//! expected, reads this initialized value, which is neither NULL nor any registered handle (it
//! is odd; handles are aligned), and the call is refused without touching the state. Without it
//! those bytes were whatever `ModelData`'s layout put there; in the release where the fmusim
//! problem was reported they were 0, read as NULL: fmi2FreeFMUstate returned fmi2OK doing
//! nothing, and fmi2GetFMUstate wrote a new handle into the other instance's state.

use super::model_data::ModelData;
use std::collections::HashSet;
use std::ffi::c_void;

/// An FMU-state handle as the importer holds it.
pub type Handle = *mut c_void;

/// The addresses of the FMU states an instance issued and has not freed.
#[derive(Debug, Default)]
pub struct Registry {
    live: HashSet<usize>,
}

impl Registry {
    /// Whether `state` is a handle of this registry.
    pub(super) fn contains(&self, state: Handle) -> bool {
        !state.is_null() && self.live.contains(&(state as usize))
    }

    /// How many handles are live.
    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.live.len()
    }

    /// A new handle holding `data`, registered here.
    pub(super) fn issue(&mut self, data: ModelData) -> Handle {
        let address = Box::into_raw(Box::new(Held {
            tag: HELD_TAG,
            data,
        }));
        self.live.insert(address as usize);
        address.cast()
    }

    /// Unregisters and frees a handle.
    ///
    /// # Safety
    /// `self.contains(state)`, and no reference to its data is live.
    pub(super) unsafe fn release(&mut self, state: Handle) {
        self.live.remove(&(state as usize));
        // SAFETY: registered, so it came from Box::into_raw in `issue`; it has just been
        // removed from the registry, so it is freed once.
        drop(unsafe { Box::from_raw(state.cast::<Held>()) });
    }
}

impl Drop for Registry {
    /// Frees the handles still registered (FreeInstance).
    fn drop(&mut self) {
        for address in self.live.drain() {
            // SAFETY: every registered address came from Box::into_raw in `issue` and is freed
            // only here or in `release`, which unregisters it first.
            drop(unsafe { Box::from_raw(address as *mut Held) });
        }
    }
}

#[repr(C)]
struct Held {
    tag: usize,
    data: ModelData,
}

/// The tag of every [`Held`] ("MRDSTATE" on 64-bit targets).
pub(super) const HELD_TAG: usize = 0x4D52_4453_5441_5445_u64 as usize;
const _: () = assert!(HELD_TAG % 2 == 1, "odd, so never an aligned handle");

/// The model data of a registered handle (only the `data` field is borrowed, never the tag).
///
/// # Safety
/// `state` is registered in a live instance (so it came from [`Registry::issue`] and is not
/// freed), and no other reference to its data exists for `'a`.
pub(in crate::fmi) unsafe fn held<'a>(state: Handle) -> &'a mut ModelData {
    // SAFETY: by the contract, a live Held box that nobody else references.
    unsafe { &mut (*state.cast::<Held>()).data }
}
