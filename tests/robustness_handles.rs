//! Defensive FMU-state handles: `fmi2SetFMUstate`, `fmi2FreeFMUstate` and the
//! serialization functions accept only handles that this instance issued and has not freed;
//! anything else — NULL, a freed handle, another instance's handle, a random or interior
//! pointer, a state of another instance passed where its address is expected, the state
//! passed where its address is expected to fmi2GetFMUstate or fmi2DeSerializeFMUstate — gives
//! `fmi2Error` with a logged message, touches nothing, and leaks nothing (counting allocator).
//! The one exception is the state passed itself to `fmi2FreeFMUstate` (the C `fmusim` of
//! Reference-FMUs v0.0.39 does that): it is freed, with `fmi2Warning`.

#[path = "robustness_support/alloc.rs"]
mod alloc;
#[path = "robustness_support/api.rs"]
mod api;

use api::{instantiate, Api, Sink, ERROR, OK, WARNING};
use fmi_sys::fmi2::*;
use mrdamper::fmi::description::{VR_F, VR_V, VR_X, VR_XDOT};
use std::ptr;

#[global_allocator]
static ALLOCATOR: alloc::Counting = alloc::Counting;

struct Fmu {
    api: Api,
    c: fmi2Component,
    sink: Box<Sink>,
}

impl Fmu {
    fn running(name: &str) -> Fmu {
        let api = Api::linked();
        let sink = Box::new(Sink::new(name));
        let c = instantiate(&api, name, &sink, false);
        // SAFETY: a live instance; three-element arrays.
        unsafe {
            assert_eq!(ffi!(api.enter_initialization_mode)(c), OK);
            assert_eq!(ffi!(api.exit_initialization_mode)(c), OK);
            let vr = [VR_X, VR_XDOT, VR_V];
            assert_eq!(
                ffi!(api.set_real)(c, vr.as_ptr(), 3, [0.002, 0.07, 1.0].as_ptr()),
                OK
            );
        }
        Fmu { api, c, sink }
    }

    fn steps(&self, n: usize) {
        let api = self.api;
        for _ in 0..n {
            let mut t = 0.0;
            // SAFETY: a live instance and a valid out-pointer.
            unsafe {
                assert_eq!(
                    ffi!(api.get_real_status)(
                        self.c,
                        fmi2StatusKind_fmi2LastSuccessfulTime,
                        &mut t
                    ),
                    OK
                );
                assert_eq!(ffi!(api.do_step)(self.c, t, 1e-3, 0), OK);
            }
        }
    }

    fn force(&self) -> f64 {
        let mut f = f64::NAN;
        let api = self.api;
        // SAFETY: one element each.
        assert_eq!(unsafe { ffi!(api.get_real)(self.c, &VR_F, 1, &mut f) }, OK);
        f
    }

    fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = ptr::null_mut();
        let api = self.api;
        // SAFETY: a handle variable.
        assert_eq!(unsafe { ffi!(api.get_fmu_state)(self.c, &mut s) }, OK);
        assert!(!s.is_null());
        s
    }

    fn blob(&self, s: fmi2FMUstate) -> Vec<u8> {
        let api = self.api;
        let mut size = 0;
        // SAFETY: a registered handle, a valid size pointer and a buffer of `size` bytes.
        unsafe {
            assert_eq!(
                ffi!(api.serialized_fmu_state_size)(self.c, s, &mut size),
                OK
            );
            let mut b = vec![0u8; size];
            assert_eq!(
                ffi!(api.serialize_fmu_state)(self.c, s, b.as_mut_ptr().cast(), size),
                OK
            );
            b
        }
    }

    /// Every function that takes a handle refuses `h`, each with one logged error, and does not
    /// change the variable passed by address.
    fn refuses(&self, h: fmi2FMUstate, what: &str) {
        let api = self.api;
        let c = self.c;
        let e0 = self.sink.errors.get();
        let mut size = 12345usize;
        let mut buf = [0x5au8; 64];
        let mut var = h;
        // SAFETY: any handle value may be passed (the FMU checks it against its registry
        // before any access); `var`, `size` and `buf` are valid local variables.
        unsafe {
            assert_eq!(
                ffi!(api.set_fmu_state)(c, h),
                ERROR,
                "fmi2SetFMUstate({what})"
            );
            assert_eq!(
                ffi!(api.serialized_fmu_state_size)(c, h, &mut size),
                ERROR,
                "fmi2SerializedFMUstateSize({what})"
            );
            assert_eq!(
                ffi!(api.serialize_fmu_state)(c, h, buf.as_mut_ptr().cast(), buf.len()),
                ERROR,
                "fmi2SerializeFMUstate({what})"
            );
            if !h.is_null() {
                // as the current value of the variable behind fmi2FMUstate*
                assert_eq!(
                    ffi!(api.free_fmu_state)(c, &mut var),
                    ERROR,
                    "fmi2FreeFMUstate(&{what})"
                );
                assert_eq!(var, h, "fmi2FreeFMUstate(&{what}) changed the variable");
                assert_eq!(
                    ffi!(api.get_fmu_state)(c, &mut var),
                    ERROR,
                    "fmi2GetFMUstate(&{what})"
                );
                assert_eq!(var, h, "fmi2GetFMUstate(&{what}) changed the variable");
            }
        }
        assert_eq!(size, 12345);
        assert!(buf.iter().all(|&b| b == 0x5a));
        let expected = if h.is_null() { 3 } else { 5 };
        assert_eq!(
            self.sink.errors.get() - e0,
            expected,
            "{what}: one logged error per refused call"
        );
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        let api = self.api;
        // SAFETY: a live instance, freed once.
        unsafe { ffi!(api.free_instance)(self.c) };
    }
}

#[test]
fn only_live_handles_of_this_instance_are_accepted() {
    let before = alloc::counts();
    {
        let a = Fmu::running("a");
        let b = Fmu::running("b");
        let s = a.get_state();
        let f0 = a.force();
        a.steps(20);
        let f1 = a.force();
        assert_ne!(f0, f1);

        // the good handle works
        // SAFETY: a registered handle.
        assert_eq!(unsafe { ffi!(a.api.set_fmu_state)(a.c, s) }, OK);
        assert_eq!(a.force(), f0);

        // NULL
        a.refuses(ptr::null_mut(), "NULL");
        // another instance's live handle (and ours is refused by the other one)
        let sb = b.get_state();
        a.refuses(sb, "b's handle");
        b.refuses(s, "a's handle");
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
            a.refuses(h as fmi2FMUstate, what);
        }
        // a freed handle
        let mut freed = a.get_state();
        let dangling = freed;
        // SAFETY: a registered handle, by address.
        assert_eq!(unsafe { ffi!(a.api.free_fmu_state)(a.c, &mut freed) }, OK);
        assert!(
            freed.is_null(),
            "fmi2FreeFMUstate sets the variable to NULL"
        );
        // SAFETY: a NULL handle variable: allowed, nothing happens.
        assert_eq!(unsafe { ffi!(a.api.free_fmu_state)(a.c, &mut freed) }, OK);
        a.refuses(dangling, "a freed handle");
        // an instance's handle stays unusable for it after it was freed, even after reset
        // SAFETY: a live instance.
        assert_eq!(unsafe { ffi!(a.api.reset)(a.c) }, OK);
        a.refuses(dangling, "a freed handle after fmi2Reset");
        // the good handle still works after all that (and after reset)
        // SAFETY: a registered handle.
        assert_eq!(unsafe { ffi!(a.api.set_fmu_state)(a.c, s) }, OK);
        assert_eq!(a.force(), f0);
        drop(heap);
    }
    assert_eq!(
        alloc::counts().live_bytes,
        before.live_bytes,
        "instances and their states are freed"
    );
}

/// The C `fmusim` of Reference-FMUs v0.0.39 calls `fmi2FreeFMUstate(c, state)` where
/// `fmi2FreeFMUstate(c, &state)` is meant. fmi2FreeFMUstate frees such a state (fmi2Warning);
/// the same misuse in fmi2GetFMUstate and fmi2DeSerializeFMUstate, which would write into the
/// state, is refused: the state is not read as an address, nothing is written into it, and it
/// stays usable. Nothing leaks either way.
#[test]
fn a_state_passed_where_its_address_is_expected() {
    let before = alloc::counts();
    {
        let a = Fmu::running("a");
        let api = a.api;
        a.steps(10);
        let s = a.get_state();
        let f = a.force();
        let blob = a.blob(s);
        let e0 = a.sink.errors.get();
        // SAFETY: the misuse: a registered handle where an fmi2FMUstate* is expected; the
        // FMU recognizes it before any access.
        unsafe {
            assert_eq!(ffi!(api.get_fmu_state)(a.c, s.cast()), ERROR);
            assert_eq!(
                ffi!(api.de_serialize_fmu_state)(a.c, blob.as_ptr().cast(), blob.len(), s.cast()),
                ERROR
            );
        }
        assert_eq!(a.sink.errors.get() - e0, 2);
        assert!(
            a.sink.last.borrow().contains("where the address"),
            "{}",
            a.sink.last.borrow()
        );
        assert_eq!(a.blob(s), blob, "the state is untouched");
        a.steps(5);
        // SAFETY: a registered handle.
        assert_eq!(unsafe { ffi!(api.set_fmu_state)(a.c, s) }, OK);
        assert_eq!(a.force(), f);
        // fmusim's free: the state is freed, with a warning (logged only with logging on)
        // SAFETY: as above; the FMU frees the registered handle and reads nothing through it.
        assert_eq!(unsafe { ffi!(api.free_fmu_state)(a.c, s.cast()) }, WARNING);
        a.refuses(s, "a state freed by fmusim's call");
        // a second state, left for fmi2FreeInstance (Drop), as a master that never frees
        a.get_state();
    }
    assert_eq!(alloc::counts().live_bytes, before.live_bytes, "no leak");
}

/// A live state of another instance passed where an `fmi2FMUstate*` is expected (the fmusim
/// misuse against the wrong instance): not in this instance's registry, so the FMU reads it as
/// the master's variable and finds the state's tag, neither NULL nor a handle. All three
/// functions refuse it (before: the first word of the other state's data, 0, read as NULL:
/// fmi2FreeFMUstate returned fmi2OK and fmi2GetFMUstate wrote a new handle into it).
#[test]
fn a_state_of_another_instance_passed_where_an_address_is_expected_is_refused() {
    let before = alloc::counts();
    {
        let a = Fmu::running("a");
        let b = Fmu::running("b");
        b.steps(10);
        let sb = b.get_state();
        let blob = b.blob(sb);
        let (ea, eb) = (a.sink.errors.get(), b.sink.errors.get());
        // SAFETY: the misuse: a live handle of b where an fmi2FMUstate* is expected; a reads
        // only its first word (the tag).
        unsafe {
            assert_eq!(ffi!(a.api.free_fmu_state)(a.c, sb.cast()), ERROR);
            assert_eq!(ffi!(a.api.get_fmu_state)(a.c, sb.cast()), ERROR);
            assert_eq!(
                ffi!(a.api.de_serialize_fmu_state)(
                    a.c,
                    blob.as_ptr().cast(),
                    blob.len(),
                    sb.cast()
                ),
                ERROR
            );
        }
        assert_eq!(a.sink.errors.get() - ea, 3, "one logged error each");
        assert_eq!(b.sink.errors.get(), eb);
        assert!(
            a.sink.last.borrow().contains("points to an FMU state"),
            "{}",
            a.sink.last.borrow()
        );
        assert_eq!(b.blob(sb), blob, "b's state is untouched");
        // and it still restores in b
        let f = b.force();
        b.steps(5);
        // SAFETY: a registered handle of b.
        assert_eq!(unsafe { ffi!(b.api.set_fmu_state)(b.c, sb) }, OK);
        assert_eq!(b.force(), f);
    }
    assert_eq!(alloc::counts().live_bytes, before.live_bytes, "no leak");
}

/// A serialized state can be deserialized into any instance of the model (a new handle of
/// that instance), but a handle stays bound to the instance that issued it; overwriting a
/// handle in place keeps its address; every handle is freed with its instance.
#[test]
fn serialized_states_move_between_instances_handles_do_not() {
    let before = alloc::counts();
    {
        let a = Fmu::running("a");
        let b = Fmu::running("b");
        a.steps(30);
        let sa = a.get_state();
        let fa = a.force();
        let blob = a.blob(sa);
        let mut sb: fmi2FMUstate = ptr::null_mut();
        // SAFETY: a blob of `blob.len()` bytes and a handle variable.
        unsafe {
            assert_eq!(
                ffi!(b.api.de_serialize_fmu_state)(b.c, blob.as_ptr().cast(), blob.len(), &mut sb),
                OK
            );
            assert!(!sb.is_null() && sb != sa);
            assert_eq!(ffi!(b.api.set_fmu_state)(b.c, sb), OK);
        }
        assert_eq!(b.force(), fa, "b continues a's run");
        b.refuses(sa, "a's handle");
        a.refuses(sb, "b's handle");
        // in place: the same handle, the new content
        b.steps(3);
        let fb = b.force();
        let mut same = sb;
        // SAFETY: a registered handle by address (overwritten in place).
        unsafe {
            assert_eq!(ffi!(b.api.get_fmu_state)(b.c, &mut same), OK);
            assert_eq!(same, sb);
            assert_eq!(ffi!(b.api.reset)(b.c), OK);
            assert_eq!(ffi!(b.api.set_fmu_state)(b.c, sb), OK);
        }
        assert_eq!(b.force(), fb);
        // many states, never freed by the master: fmi2FreeInstance frees them
        for _ in 0..50 {
            a.get_state();
            b.get_state();
        }
    }
    assert_eq!(alloc::counts().live_bytes, before.live_bytes, "no leak");
}

/// Corrupted blobs never become handles; a valid one does; NULL arguments are refused.
#[test]
fn corrupted_blobs_and_null_arguments_are_refused() {
    let a = Fmu::running("a");
    let api = a.api;
    let s = a.get_state();
    let blob = a.blob(s);
    let try_blob = |bytes: &[u8]| -> (fmi2Status, fmi2FMUstate) {
        let mut h: fmi2FMUstate = ptr::null_mut();
        // SAFETY: `bytes` holds `bytes.len()` bytes; `h` is a handle variable.
        let st = unsafe {
            ffi!(api.de_serialize_fmu_state)(a.c, bytes.as_ptr().cast(), bytes.len(), &mut h)
        };
        (st, h)
    };
    let mut refused = 0;
    for n in (0..blob.len()).step_by(7) {
        assert_eq!(
            try_blob(&blob[..n]),
            (ERROR, ptr::null_mut()),
            "truncated to {n}"
        );
        refused += 1;
    }
    for i in (0..blob.len()).step_by(3) {
        let mut bad = blob.clone();
        bad[i] ^= 0x10;
        assert_eq!(try_blob(&bad), (ERROR, ptr::null_mut()), "byte {i} flipped");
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
            ffi!(api.de_serialize_fmu_state)(a.c, ptr::null(), 10, &mut ptr::null_mut()),
            ERROR
        );
        assert_eq!(
            ffi!(api.de_serialize_fmu_state)(
                a.c,
                blob.as_ptr().cast(),
                blob.len(),
                ptr::null_mut()
            ),
            ERROR
        );
        assert_eq!(ffi!(api.get_fmu_state)(a.c, ptr::null_mut()), ERROR);
        assert_eq!(ffi!(api.free_fmu_state)(a.c, ptr::null_mut()), ERROR);
        assert_eq!(
            ffi!(api.serialized_fmu_state_size)(a.c, s, ptr::null_mut()),
            ERROR
        );
        assert_eq!(ffi!(api.serialized_fmu_state_size)(a.c, s, &mut size), OK);
        assert_eq!(
            ffi!(api.serialize_fmu_state)(a.c, s, ptr::null_mut(), size),
            ERROR
        );
        let mut small = vec![0u8; size - 1];
        assert_eq!(
            ffi!(api.serialize_fmu_state)(a.c, s, small.as_mut_ptr().cast(), size - 1),
            ERROR
        );
    }
    assert!(refused > 100);
}
