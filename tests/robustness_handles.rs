//! Defensive FMU-state handles, in both FMI versions: `fmi2SetFMUstate`/`fmi3SetFMUState`,
//! the Free functions and the serialization functions accept only handles that this instance
//! issued and has not freed; anything else — NULL, a freed handle (a double free), another
//! instance's handle (of either version), a random or interior pointer, a state of another
//! instance passed where its address is expected, the state passed where its address is
//! expected to GetFMUstate or DeSerializeFMUstate — gives an error with a logged message,
//! touches nothing, and leaks nothing (counting allocator). The one exception is the state
//! passed itself to FreeFMUstate (the C `fmusim` of Reference-FMUs v0.0.39 does that): it is
//! freed, with a logged warning and OK (fmusim stops at any other status). A serialized state of the other FMI version is refused without
//! touching the handle it was to be stored in.
//!
//! Every case runs for an FMI 2.0 and for an FMI 3.0 instance ([`Ver`]); the FMU-state
//! functions have the same semantics in both.

#[path = "robustness_support/alloc.rs"]
mod alloc;
#[path = "robustness_support/api.rs"]
mod api;

use api::{instantiate, instantiate3, Api, Api3, Sink, ERROR, OK};
use fmi_sys::fmi2::*;
use mrdamper::fmi::description::{FMI3_VR_TIME, VR_F, VR_V, VR_X, VR_XDOT};
use std::ffi::c_void;
use std::ptr;

#[global_allocator]
static ALLOCATOR: alloc::Counting = alloc::Counting;

/// An FMU-state handle of either version (`fmi2FMUstate` and `fmi3FMUState` are both `void*`).
type Handle = *mut c_void;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ver {
    Fmi2,
    Fmi3,
}

const BOTH: [Ver; 2] = [Ver::Fmi2, Ver::Fmi3];

impl Ver {
    fn other(self) -> Ver {
        match self {
            Ver::Fmi2 => Ver::Fmi3,
            Ver::Fmi3 => Ver::Fmi2,
        }
    }

    fn magic(self) -> &'static [u8; 8] {
        match self {
            Ver::Fmi2 => b"MRDSTATE",
            Ver::Fmi3 => b"MRDSTAF3",
        }
    }
}

/// A running instance of either version, and its FMU-state functions.
struct Fmu {
    ver: Ver,
    api: Api,
    api3: Api3,
    c: *mut c_void,
    sink: Box<Sink>,
}

impl Fmu {
    fn running(ver: Ver, name: &str) -> Fmu {
        let (api, api3) = (Api::linked(), Api3::linked());
        let sink = Box::new(Sink::new(name));
        let vr = [VR_X, VR_XDOT, VR_V];
        let x = [0.002, 0.07, 1.0];
        // SAFETY: live instances; three-element arrays.
        let c = unsafe {
            match ver {
                Ver::Fmi2 => {
                    let c = instantiate(&api, name, &sink, false);
                    assert_eq!(ffi!(api.enter_initialization_mode)(c), OK);
                    assert_eq!(ffi!(api.exit_initialization_mode)(c), OK);
                    assert_eq!(ffi!(api.set_real)(c, vr.as_ptr(), 3, x.as_ptr()), OK);
                    c
                }
                Ver::Fmi3 => {
                    let c = instantiate3(&api3, name, &sink, false);
                    assert_eq!(
                        ffi!(api3.enter_initialization_mode)(c, false, 0.0, 0.0, false, 0.0),
                        OK
                    );
                    assert_eq!(ffi!(api3.exit_initialization_mode)(c), OK);
                    assert_eq!(ffi!(api3.set_float64)(c, vr.as_ptr(), 3, x.as_ptr(), 3), OK);
                    c
                }
            }
        };
        Fmu {
            ver,
            api,
            api3,
            c,
            sink,
        }
    }

    /// `n` steps of 1 ms from the FMU's own time.
    fn steps(&self, n: usize) {
        let (api, api3, c) = (self.api, self.api3, self.c);
        for _ in 0..n {
            let mut t = 0.0;
            // SAFETY: a live instance and valid out-pointers.
            unsafe {
                match self.ver {
                    Ver::Fmi2 => {
                        assert_eq!(
                            ffi!(api.get_real_status)(
                                c,
                                fmi2StatusKind_fmi2LastSuccessfulTime,
                                &mut t
                            ),
                            OK
                        );
                        assert_eq!(ffi!(api.do_step)(c, t, 1e-3, 0), OK);
                    }
                    Ver::Fmi3 => {
                        assert_eq!(ffi!(api3.get_float64)(c, &FMI3_VR_TIME, 1, &mut t, 1), OK);
                        let (mut event, mut terminate, mut early, mut last) =
                            (true, true, true, 0.0);
                        assert_eq!(
                            ffi!(api3.do_step)(
                                c,
                                t,
                                1e-3,
                                false,
                                &mut event,
                                &mut terminate,
                                &mut early,
                                &mut last
                            ),
                            OK
                        );
                        assert!(!event && !terminate && !early && last == t + 1e-3);
                    }
                }
            }
        }
    }

    fn force(&self) -> f64 {
        let mut f = f64::NAN;
        // SAFETY: one element each.
        let s = unsafe {
            match self.ver {
                Ver::Fmi2 => ffi!(self.api.get_real)(self.c, &VR_F, 1, &mut f),
                Ver::Fmi3 => ffi!(self.api3.get_float64)(self.c, &VR_F, 1, &mut f, 1),
            }
        };
        assert_eq!(s, OK);
        f
    }

    /// GetFMUstate into the handle variable at `p` (any pointer: see the callers).
    ///
    /// # Safety
    /// `p` is NULL, a handle variable, or a live FMU state of this FMU (which it must
    /// recognize before any access).
    unsafe fn get_into(&self, p: *mut Handle) -> u32 {
        // SAFETY: forwarded contract.
        unsafe {
            match self.ver {
                Ver::Fmi2 => ffi!(self.api.get_fmu_state)(self.c, p),
                Ver::Fmi3 => ffi!(self.api3.get_fmu_state)(self.c, p),
            }
        }
    }

    fn get_state(&self) -> Handle {
        let mut s: Handle = ptr::null_mut();
        // SAFETY: a handle variable.
        assert_eq!(unsafe { self.get_into(&mut s) }, OK);
        assert!(!s.is_null());
        s
    }

    /// SetFMUstate (any value may be passed: the FMU checks it against its registry).
    fn set_state(&self, h: Handle) -> u32 {
        // SAFETY: as above.
        unsafe {
            match self.ver {
                Ver::Fmi2 => ffi!(self.api.set_fmu_state)(self.c, h),
                Ver::Fmi3 => ffi!(self.api3.set_fmu_state)(self.c, h),
            }
        }
    }

    /// FreeFMUstate of the handle variable at `p`.
    ///
    /// # Safety
    /// As [`Fmu::get_into`].
    unsafe fn free_at(&self, p: *mut Handle) -> u32 {
        // SAFETY: forwarded contract.
        unsafe {
            match self.ver {
                Ver::Fmi2 => ffi!(self.api.free_fmu_state)(self.c, p),
                Ver::Fmi3 => ffi!(self.api3.free_fmu_state)(self.c, p),
            }
        }
    }

    /// SerializedFMUstateSize.
    ///
    /// # Safety
    /// `size` is NULL or writable.
    unsafe fn size_of(&self, h: Handle, size: *mut usize) -> u32 {
        // SAFETY: any handle value is checked by the FMU; forwarded contract for `size`.
        unsafe {
            match self.ver {
                Ver::Fmi2 => ffi!(self.api.serialized_fmu_state_size)(self.c, h, size),
                Ver::Fmi3 => ffi!(self.api3.serialized_fmu_state_size)(self.c, h, size),
            }
        }
    }

    /// SerializeFMUstate into `buf[..n]`.
    ///
    /// # Safety
    /// `buf` is NULL or holds `n` writable bytes.
    unsafe fn serialize_into(&self, h: Handle, buf: *mut u8, n: usize) -> u32 {
        // SAFETY: forwarded contract.
        unsafe {
            match self.ver {
                Ver::Fmi2 => ffi!(self.api.serialize_fmu_state)(self.c, h, buf.cast(), n),
                Ver::Fmi3 => ffi!(self.api3.serialize_fmu_state)(self.c, h, buf, n),
            }
        }
    }

    /// DeSerializeFMUstate of `blob[..n]` into the handle variable at `p`.
    ///
    /// # Safety
    /// `blob` is NULL or holds `n` bytes; `p` as in [`Fmu::get_into`].
    unsafe fn deserialize_into(&self, blob: *const u8, n: usize, p: *mut Handle) -> u32 {
        // SAFETY: forwarded contract.
        unsafe {
            match self.ver {
                Ver::Fmi2 => ffi!(self.api.de_serialize_fmu_state)(self.c, blob.cast(), n, p),
                Ver::Fmi3 => ffi!(self.api3.deserialize_fmu_state)(self.c, blob, n, p),
            }
        }
    }

    fn reset(&self) -> u32 {
        // SAFETY: a live instance.
        unsafe {
            match self.ver {
                Ver::Fmi2 => ffi!(self.api.reset)(self.c),
                Ver::Fmi3 => ffi!(self.api3.reset)(self.c),
            }
        }
    }

    fn blob(&self, s: Handle) -> Vec<u8> {
        let mut size = 0;
        // SAFETY: a registered handle, a valid size pointer and a buffer of `size` bytes.
        unsafe {
            assert_eq!(self.size_of(s, &mut size), OK);
            let mut b = vec![0u8; size];
            assert_eq!(self.serialize_into(s, b.as_mut_ptr(), size), OK);
            assert_eq!(&b[..8], self.ver.magic(), "{:?} magic bytes", self.ver);
            b
        }
    }

    /// Every function that takes a handle refuses `h`, each with one logged error, and does not
    /// change the variable passed by address.
    fn refuses(&self, h: Handle, what: &str) {
        let ver = self.ver;
        let e0 = self.sink.errors.get();
        let mut size = 12345usize;
        let mut buf = [0x5au8; 64];
        let mut var = h;
        // SAFETY: any handle value may be passed (the FMU checks it against its registry
        // before any access); `var`, `size` and `buf` are valid local variables.
        unsafe {
            assert_eq!(self.set_state(h), ERROR, "{ver:?} SetFMUstate({what})");
            assert_eq!(
                self.size_of(h, &mut size),
                ERROR,
                "{ver:?} SerializedFMUstateSize({what})"
            );
            assert_eq!(
                self.serialize_into(h, buf.as_mut_ptr(), buf.len()),
                ERROR,
                "{ver:?} SerializeFMUstate({what})"
            );
            if !h.is_null() {
                // as the current value of the variable behind an FMU-state pointer
                assert_eq!(
                    self.free_at(&mut var),
                    ERROR,
                    "{ver:?} FreeFMUstate(&{what})"
                );
                assert_eq!(var, h, "{ver:?} FreeFMUstate(&{what}) changed the variable");
                assert_eq!(
                    self.get_into(&mut var),
                    ERROR,
                    "{ver:?} GetFMUstate(&{what})"
                );
                assert_eq!(var, h, "{ver:?} GetFMUstate(&{what}) changed the variable");
            }
        }
        assert_eq!(size, 12345);
        assert!(buf.iter().all(|&b| b == 0x5a));
        let expected = if h.is_null() { 3 } else { 5 };
        assert_eq!(
            self.sink.errors.get() - e0,
            expected,
            "{ver:?} {what}: one logged error per refused call"
        );
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: a live instance, freed once.
        unsafe {
            match self.ver {
                Ver::Fmi2 => ffi!(self.api.free_instance)(self.c),
                Ver::Fmi3 => ffi!(self.api3.free_instance)(self.c),
            }
        }
    }
}

#[test]
fn only_live_handles_of_this_instance_are_accepted() {
    for ver in BOTH {
        only_live_handles_of_this_instance_are_accepted_in(ver);
    }
}

fn only_live_handles_of_this_instance_are_accepted_in(ver: Ver) {
    let before = alloc::counts();
    {
        let a = Fmu::running(ver, "a");
        let b = Fmu::running(ver, "b");
        let other = Fmu::running(ver.other(), "other");
        let s = a.get_state();
        let f0 = a.force();
        a.steps(20);
        let f1 = a.force();
        assert_ne!(f0, f1);

        // the good handle works
        assert_eq!(a.set_state(s), OK);
        assert_eq!(a.force(), f0);

        // NULL
        a.refuses(ptr::null_mut(), "NULL");
        // another instance's live handle (and ours is refused by the other one)
        let sb = b.get_state();
        a.refuses(sb, "b's handle");
        b.refuses(s, "a's handle");
        // a live handle of an instance of the other FMI version, both ways
        let so = other.get_state();
        a.refuses(so, "a handle of the other FMI version");
        other.refuses(s, "a handle of the other FMI version");
        // random pointers: small integers, all ones, a stack address, a heap address,
        // pointers into a live state
        let mut local = [0u64; 8];
        let heap = Box::new([0u64; 8]);
        for (h, what) in [
            (1usize, "0x1"),
            (0xdead_beef, "0xdeadbeef"),
            (usize::MAX & !7, "all ones"),
            (local.as_mut_ptr() as usize, "a stack address"),
            (heap.as_ptr() as usize, "a heap address"),
            (s as usize + 8, "8 bytes into a live state"),
            (s as usize + 64, "64 bytes into a live state"),
        ] {
            a.refuses(h as Handle, what);
        }
        // a freed handle
        let mut freed = a.get_state();
        let dangling = freed;
        // SAFETY: a registered handle, by address.
        assert_eq!(unsafe { a.free_at(&mut freed) }, OK);
        assert!(freed.is_null(), "FreeFMUstate sets the variable to NULL");
        // SAFETY: a NULL handle variable: allowed, nothing happens.
        assert_eq!(unsafe { a.free_at(&mut freed) }, OK);
        a.refuses(dangling, "a freed handle");
        // an instance's handle stays unusable for it after it was freed, even after reset
        assert_eq!(a.reset(), OK);
        a.refuses(dangling, "a freed handle after Reset");
        // the good handle still works after all that (and after reset)
        assert_eq!(a.set_state(s), OK);
        assert_eq!(a.force(), f0);
        drop(heap);
    }
    assert_eq!(
        alloc::counts().live_bytes,
        before.live_bytes,
        "{ver:?}: instances and their states are freed"
    );
}

/// A double free (the second through a copy of the handle), FreeFMUstate(NULL) and
/// FreeFMUstate(&NULL): the first frees and sets the variable to NULL; a second free of the
/// same handle is refused (the copy is left as it was), NULL is refused, a variable holding
/// NULL is fine; the instance and its other states are unaffected, and nothing leaks.
#[test]
fn double_free_null_and_a_null_variable() {
    for ver in BOTH {
        let before = alloc::counts();
        {
            let a = Fmu::running(ver, "a");
            a.steps(5);
            let keep = a.get_state();
            let f = a.force();
            let mut s = a.get_state();
            let copy = s;
            let e0 = a.sink.errors.get();
            // SAFETY: a registered handle by address, then (refused before any access) a
            // freed one, NULL, and a variable holding NULL.
            unsafe {
                assert_eq!(a.free_at(&mut s), OK, "{ver:?}");
                assert!(s.is_null());
                let mut again = copy;
                assert_eq!(a.free_at(&mut again), ERROR, "{ver:?}: a double free");
                assert_eq!(again, copy, "{ver:?}: a refused free changed the variable");
                assert_eq!(
                    a.free_at(ptr::null_mut()),
                    ERROR,
                    "{ver:?}: FreeFMUstate(NULL)"
                );
                assert_eq!(a.free_at(&mut s), OK, "{ver:?}: FreeFMUstate(&NULL)");
                assert!(s.is_null());
            }
            assert_eq!(
                a.sink.errors.get() - e0,
                2,
                "{ver:?}: one logged error each"
            );
            a.refuses(copy, "a doubly freed handle");
            a.steps(3);
            assert_eq!(a.set_state(keep), OK);
            assert_eq!(a.force(), f, "{ver:?}: the other state is intact");
        }
        assert_eq!(
            alloc::counts().live_bytes,
            before.live_bytes,
            "{ver:?}: no leak"
        );
    }
}

/// The C `fmusim` of Reference-FMUs v0.0.39 calls `fmi2FreeFMUstate(c, state)` where
/// `fmi2FreeFMUstate(c, &state)` is meant. FreeFMUstate frees such a state (a warning);
/// the same misuse in GetFMUstate and DeSerializeFMUstate, which would write into the
/// state, is refused: the state is not read as an address, nothing is written into it, and it
/// stays usable. Nothing leaks either way. (The same in FMI 3.0.)
#[test]
fn a_state_passed_where_its_address_is_expected() {
    for ver in BOTH {
        let before = alloc::counts();
        {
            let a = Fmu::running(ver, "a");
            a.steps(10);
            let s = a.get_state();
            let f = a.force();
            let blob = a.blob(s);
            let e0 = a.sink.errors.get();
            // SAFETY: the misuse: a registered handle where an FMU-state pointer is expected;
            // the FMU recognizes it before any access.
            unsafe {
                assert_eq!(a.get_into(s.cast()), ERROR, "{ver:?}");
                assert_eq!(
                    a.deserialize_into(blob.as_ptr(), blob.len(), s.cast()),
                    ERROR,
                    "{ver:?}"
                );
            }
            assert_eq!(a.sink.errors.get() - e0, 2);
            assert!(
                a.sink.last.borrow().contains("where the address"),
                "{}",
                a.sink.last.borrow()
            );
            assert_eq!(a.blob(s), blob, "{ver:?}: the state is untouched");
            a.steps(5);
            assert_eq!(a.set_state(s), OK);
            assert_eq!(a.force(), f);
            // fmusim's free: the state is freed, OK, with a warning logged (only with logging
            // on)
            // SAFETY: as above; the FMU frees the registered handle and reads nothing through
            // it.
            assert_eq!(unsafe { a.free_at(s.cast()) }, OK, "{ver:?}");
            a.refuses(s, "a state freed by fmusim's call");
            // a second state, left for FreeInstance (Drop), as a master that never frees
            a.get_state();
        }
        assert_eq!(
            alloc::counts().live_bytes,
            before.live_bytes,
            "{ver:?}: no leak"
        );
    }
}

/// A live state of another instance passed where an FMU-state pointer is expected (the
/// fmusim misuse against the wrong instance): not in this instance's registry, so the FMU
/// reads it as the master's variable and finds the state's tag, neither NULL nor a handle. All
/// three functions refuse it (before: the first word of the other state's data, 0, read as
/// NULL: fmi2FreeFMUstate returned fmi2OK and fmi2GetFMUstate wrote a new handle into it).
/// Also across versions: a state of an FMI 2.0 instance given to an FMI 3.0 one and vice versa.
#[test]
fn a_state_of_another_instance_passed_where_an_address_is_expected_is_refused() {
    for (va, vb) in [
        (Ver::Fmi2, Ver::Fmi2),
        (Ver::Fmi3, Ver::Fmi3),
        (Ver::Fmi2, Ver::Fmi3),
        (Ver::Fmi3, Ver::Fmi2),
    ] {
        let before = alloc::counts();
        {
            let a = Fmu::running(va, "a");
            let b = Fmu::running(vb, "b");
            b.steps(10);
            let sb = b.get_state();
            let blob = b.blob(sb);
            let a_blob = a.blob(a.get_state());
            let (ea, eb) = (a.sink.errors.get(), b.sink.errors.get());
            // SAFETY: the misuse: a live handle of b where an FMU-state pointer is expected; a
            // reads only its first word (the tag).
            unsafe {
                assert_eq!(a.free_at(sb.cast()), ERROR, "{va:?} <- {vb:?}");
                assert_eq!(a.get_into(sb.cast()), ERROR, "{va:?} <- {vb:?}");
                assert_eq!(
                    a.deserialize_into(a_blob.as_ptr(), a_blob.len(), sb.cast()),
                    ERROR,
                    "{va:?} <- {vb:?}"
                );
            }
            assert_eq!(a.sink.errors.get() - ea, 3, "one logged error each");
            assert_eq!(b.sink.errors.get(), eb);
            assert!(
                a.sink.last.borrow().contains("points to an FMU state"),
                "{}",
                a.sink.last.borrow()
            );
            assert_eq!(b.blob(sb), blob, "{va:?} <- {vb:?}: b's state is untouched");
            // and it still restores in b
            let f = b.force();
            b.steps(5);
            assert_eq!(b.set_state(sb), OK);
            assert_eq!(b.force(), f);
        }
        assert_eq!(alloc::counts().live_bytes, before.live_bytes, "no leak");
    }
}

/// A serialized state can be deserialized into any instance of the model of the same FMI
/// version (a new handle of that instance), but a handle stays bound to the instance that
/// issued it; overwriting a handle in place keeps its address; every handle is freed with its
/// instance.
#[test]
fn serialized_states_move_between_instances_handles_do_not() {
    for ver in BOTH {
        let before = alloc::counts();
        {
            let a = Fmu::running(ver, "a");
            let b = Fmu::running(ver, "b");
            a.steps(30);
            let sa = a.get_state();
            let fa = a.force();
            let blob = a.blob(sa);
            let mut sb: Handle = ptr::null_mut();
            // SAFETY: a blob of `blob.len()` bytes and a handle variable.
            unsafe {
                assert_eq!(b.deserialize_into(blob.as_ptr(), blob.len(), &mut sb), OK);
            }
            assert!(!sb.is_null() && sb != sa);
            assert_eq!(b.set_state(sb), OK);
            assert_eq!(b.force(), fa, "{ver:?}: b continues a's run");
            b.refuses(sa, "a's handle");
            a.refuses(sb, "b's handle");
            // in place: the same handle, the new content
            b.steps(3);
            let fb = b.force();
            let mut same = sb;
            // SAFETY: a registered handle by address (overwritten in place).
            unsafe {
                assert_eq!(b.get_into(&mut same), OK);
            }
            assert_eq!(same, sb);
            assert_eq!(b.reset(), OK);
            assert_eq!(b.set_state(sb), OK);
            assert_eq!(b.force(), fb);
            // many states, never freed by the master: FreeInstance frees them
            for _ in 0..50 {
                a.get_state();
                b.get_state();
            }
        }
        assert_eq!(
            alloc::counts().live_bytes,
            before.live_bytes,
            "{ver:?}: no leak"
        );
    }
}

/// A serialized FMI 2.0 state given to an FMI 3.0 instance, and vice versa, is refused with a
/// message that says so, into a new handle or into an existing one: no handle is issued, the
/// existing one keeps its content, the instance its state, and nothing leaks. The same blob with
/// the magic bytes of the instance's version (re-checksummed) is refused too, by its format
/// version: FMI 3.0 reads format 1 only, and FMI 2.0's format 1 is that of the release before
/// the observer bank, with another GUID. The model data in both blobs is the same for the same
/// run (they differ only in their header).
#[test]
fn a_serialized_state_of_the_other_fmi_version_is_refused_without_touching_anything() {
    let before = alloc::counts();
    {
        let fmus = [
            Fmu::running(Ver::Fmi2, "two"),
            Fmu::running(Ver::Fmi3, "three"),
        ];
        for f in &fmus {
            f.steps(12);
        }
        let states = [fmus[0].get_state(), fmus[1].get_state()];
        let blobs = [fmus[0].blob(states[0]), fmus[1].blob(states[1])];
        // magic (8), format version (4), GUID length, GUID, payload length, payload, checksum
        let n = blobs[0].len();
        assert_eq!(n, blobs[1].len());
        assert_eq!(
            blobs[0][12..n - 8],
            blobs[1][12..n - 8],
            "the same model data in both versions' blobs"
        );
        for (i, f) in fmus.iter().enumerate() {
            let foreign = &blobs[1 - i];
            let own = states[i];
            let force = f.force();
            let e0 = f.sink.errors.get();
            let mut fresh: Handle = ptr::null_mut();
            let mut existing = own;
            // relabelled: the other version's blob with this version's magic, re-sealed
            let mut relabelled = foreign.clone();
            relabelled[..8].copy_from_slice(f.ver.magic());
            let sum = mrdamper_fnv1a(&relabelled[..n - 8]);
            relabelled[n - 8..].copy_from_slice(&sum.to_le_bytes());
            // SAFETY: blobs of their lengths, handle variables.
            unsafe {
                assert_eq!(
                    f.deserialize_into(foreign.as_ptr(), foreign.len(), &mut fresh),
                    ERROR,
                    "{:?} took the other version's state",
                    f.ver
                );
                let message = f.sink.last.borrow().clone();
                let other = match f.ver {
                    Ver::Fmi2 => "a serialized FMI 3.0 FMU state",
                    Ver::Fmi3 => "a serialized FMI 2.0 FMU state",
                };
                assert!(message.contains(other), "{message}");
                assert_eq!(
                    f.deserialize_into(foreign.as_ptr(), foreign.len(), &mut existing),
                    ERROR
                );
                assert_eq!(
                    f.deserialize_into(relabelled.as_ptr(), n, &mut fresh),
                    ERROR,
                    "{:?} took a relabelled state of the other version",
                    f.ver
                );
                assert!(
                    f.sink.last.borrow().contains("format version"),
                    "{}",
                    f.sink.last.borrow()
                );
            }
            assert_eq!(f.sink.errors.get() - e0, 3, "one logged error each");
            assert!(fresh.is_null(), "{:?}: a handle was issued", f.ver);
            assert_eq!(existing, own, "{:?}: the handle variable changed", f.ver);
            assert_eq!(
                f.blob(own),
                blobs[i],
                "{:?}: the existing state changed",
                f.ver
            );
            assert_eq!(f.force(), force, "{:?}: the instance changed", f.ver);
            // and its own blob is still accepted
            // SAFETY: as above.
            unsafe {
                assert_eq!(
                    f.deserialize_into(blobs[i].as_ptr(), n, &mut fresh),
                    OK,
                    "{:?}",
                    f.ver
                );
            }
            assert!(!fresh.is_null());
        }
    }
    assert_eq!(alloc::counts().live_bytes, before.live_bytes, "no leak");
}

/// FNV-1a 64, the serialized form's checksum (docs: `src/fmi/core/snapshot.rs`).
fn mrdamper_fnv1a(bytes: &[u8]) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash
}

/// Corrupted blobs never become handles; a valid one does; NULL arguments are refused.
#[test]
fn corrupted_blobs_and_null_arguments_are_refused() {
    for ver in BOTH {
        corrupted_blobs_and_null_arguments_are_refused_in(ver);
    }
}

fn corrupted_blobs_and_null_arguments_are_refused_in(ver: Ver) {
    let a = Fmu::running(ver, "a");
    let s = a.get_state();
    let blob = a.blob(s);
    let try_blob = |bytes: &[u8]| -> (u32, Handle) {
        let mut h: Handle = ptr::null_mut();
        // SAFETY: `bytes` holds `bytes.len()` bytes; `h` is a handle variable.
        let st = unsafe { a.deserialize_into(bytes.as_ptr(), bytes.len(), &mut h) };
        (st, h)
    };
    let mut refused = 0;
    for n in (0..blob.len()).step_by(7) {
        assert_eq!(
            try_blob(&blob[..n]),
            (ERROR, ptr::null_mut()),
            "{ver:?}: truncated to {n}"
        );
        refused += 1;
    }
    for i in (0..blob.len()).step_by(3) {
        let mut bad = blob.clone();
        bad[i] ^= 0x10;
        assert_eq!(
            try_blob(&bad),
            (ERROR, ptr::null_mut()),
            "{ver:?}: byte {i} flipped"
        );
        refused += 1;
    }
    let mut padded = blob.clone();
    padded.push(0);
    assert_eq!(try_blob(&padded).0, ERROR);
    let (st, h) = try_blob(&blob);
    assert_eq!(st, OK);
    assert!(!h.is_null());
    // SAFETY: NULL pointers where the FMU must refuse them before use.
    unsafe {
        let mut size = 0;
        assert_eq!(
            a.deserialize_into(ptr::null(), 10, &mut ptr::null_mut()),
            ERROR
        );
        assert_eq!(
            a.deserialize_into(blob.as_ptr(), blob.len(), ptr::null_mut()),
            ERROR
        );
        assert_eq!(a.get_into(ptr::null_mut()), ERROR);
        assert_eq!(a.free_at(ptr::null_mut()), ERROR);
        assert_eq!(a.size_of(s, ptr::null_mut()), ERROR);
        assert_eq!(a.size_of(s, &mut size), OK);
        assert_eq!(a.serialize_into(s, ptr::null_mut(), size), ERROR);
        let mut small = vec![0u8; size - 1];
        assert_eq!(a.serialize_into(s, small.as_mut_ptr(), size - 1), ERROR);
    }
    assert!(refused > 100);
}
