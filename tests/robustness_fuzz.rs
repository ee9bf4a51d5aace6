//! Deterministic call-sequence fuzzing of the FMU's C ABI: thousands of
//! seeded random sequences of every `fmi2*` function with hostile arguments, each checked call
//! by call against a model of the FMI 2.0 Co-Simulation state machine (see
//! `robustness_support/interp.rs`, which the libFuzzer target in `fuzz/` shares).
//!
//! Two ways to reach the functions:
//! * the exports of the `mrdamper` rlib linked into this test binary: the same code as the
//!   cdylib, and the counting global allocator of this binary sees every allocation the FMU
//!   makes, so each sequence is checked to leave no byte allocated once its instances are freed;
//! * the cdylib itself (`target/<profile>/deps/libmrdamper.so`, built by `cargo test` together
//!   with the rlib) opened with `dlopen`, as an importer loads the FMU: the same invariants, with
//!   leaks left to the leak checkers of `scripts/sanitize` (AddressSanitizer's, or valgrind's).
//!
//! The number of sequences can be scaled with `MRDAMPER_FUZZ_SEQUENCES` (a count for the rlib
//! run; the cdylib run does a third of it); `scripts/sanitize` lowers it.

#[path = "robustness_support/alloc.rs"]
mod alloc;
#[path = "robustness_support/api.rs"]
mod api;
#[path = "robustness_support/interp.rs"]
mod interp;

use api::Api;
use interp::{Rng, Stats};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Instant;

#[global_allocator]
static ALLOCATOR: alloc::Counting = alloc::Counting;

/// Operations per sequence.
const OPS: usize = 120;
/// Operations per input of the libFuzzer target (fuzz/fuzz_targets/call_sequence.rs).
const FUZZ_OPS: usize = 400;

fn sequences() -> u64 {
    std::env::var("MRDAMPER_FUZZ_SEQUENCES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3000)
}

/// Runs `n` sequences from seeds `first..first + n`; with `leaks`, checks that each sequence
/// leaves this thread's live heap bytes unchanged.
fn run_many(api: Api, first: u64, n: u64, leaks: bool) -> Stats {
    let mut total = Stats::default();
    // one sequence first: lazily initialized runtime state (thread-locals, std's caches)
    // should not count as a leak of the FMU
    interp::run(api, &mut Rng(u64::MAX), OPS);
    for seed in first..first + n {
        let before = alloc::counts();
        let stats = catch_unwind(AssertUnwindSafe(|| interp::run(api, &mut Rng(seed), OPS)))
            .unwrap_or_else(|e| {
                eprintln!(
                    "(the failing sequence is seed {seed} of the {} functions)",
                    api.origin
                );
                std::panic::resume_unwind(e)
            });
        let after = alloc::counts();
        if leaks {
            assert_eq!(
                after.live_bytes - before.live_bytes,
                0,
                "sequence {seed} leaked {} bytes ({} allocations, {} frees)",
                after.live_bytes - before.live_bytes,
                after.allocations - before.allocations,
                after.frees - before.frees
            );
        }
        total.add(&stats);
    }
    total
}

fn report(what: &str, stats: &Stats, started: Instant) {
    println!(
        "{what}: {} sequences, {} FMI calls in {:.1} s; {stats:?}",
        stats.sequences,
        stats.calls,
        started.elapsed().as_secs_f64()
    );
}

/// Every status class, both kinds of error and the FMU-state machinery must be exercised,
/// else the run proves little.
fn assert_coverage(stats: &Stats) {
    assert!(stats.ok > 1000, "{stats:?}");
    assert!(stats.warning > 0, "{stats:?}");
    assert!(stats.discard > 0, "{stats:?}");
    assert!(stats.rejected > 1000, "{stats:?}");
    assert!(stats.failed > 0, "{stats:?}");
    assert!(stats.steps_ok > 1000, "{stats:?}");
    // identifier_model = 2 is one Integer value of a few among many calls: about 0.4 % of
    // the steps run the bank
    assert!(stats.bank_steps_ok * 1000 > stats.steps_ok, "{stats:?}");
    assert!(stats.handles_issued > 100, "{stats:?}");
    assert!(stats.blobs_accepted > 10, "{stats:?}");
}

#[test]
fn random_call_sequences_through_the_rlib_exports_leak_nothing() {
    let started = Instant::now();
    let stats = run_many(Api::linked(), 0, sequences(), true);
    report("rlib", &stats, started);
    assert_coverage(&stats);
}

#[test]
fn random_call_sequences_through_the_dlopened_cdylib() {
    let path = api::cdylib_path();
    let api = Api::load(&path).unwrap_or_else(|e| panic!("{e} (built by cargo test?)"));
    let started = Instant::now();
    let stats = run_many(api, 1 << 32, sequences().div_ceil(3), false);
    report("cdylib", &stats, started);
    assert!(stats.calls > 0 && stats.steps_ok > 0, "{stats:?}");
}

/// The libFuzzer corpus (`fuzz/corpus/call_sequence`, minimized) replayed through the same
/// interpreter as `cargo fuzz` runs it: a regression suite of the inputs that reach the most
/// code, without the nightly toolchain; each input must leave no byte allocated.
#[test]
fn the_fuzz_corpus_replays_cleanly() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus/call_sequence");
    let mut inputs: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    inputs.sort();
    assert!(inputs.len() >= 100, "{} corpus inputs", inputs.len());
    let api = Api::linked();
    let mut total = Stats::default();
    interp::run(api, &mut Rng(u64::MAX), OPS);
    for path in &inputs {
        let before = alloc::counts();
        let data = std::fs::read(path).expect("corpus input");
        let stats = catch_unwind(AssertUnwindSafe(|| {
            interp::run(api, &mut interp::Bytes(&data), FUZZ_OPS)
        }))
        .unwrap_or_else(|e| {
            eprintln!("(the failing input is {})", path.display());
            std::panic::resume_unwind(e)
        });
        drop(data);
        let leaked = alloc::counts().live_bytes - before.live_bytes;
        assert_eq!(leaked, 0, "{} leaked {leaked} bytes", path.display());
        total.add(&stats);
    }
    println!(
        "corpus: {} inputs, {} FMI calls; {total:?}",
        inputs.len(),
        total.calls
    );
    assert!(
        total.steps_ok > 1000 && total.handles_issued > 100,
        "{total:?}"
    );
}

/// The checker has teeth: an FMU that answers one illegal call with fmi2OK, or that leaks an
/// instance, is caught.
#[test]
fn the_checker_catches_a_broken_fmu() {
    use fmi_sys::fmi2::fmi2Component;
    unsafe extern "C" fn cancel_ok(_c: fmi2Component) -> u32 {
        api::OK
    }
    thread_local! {
        static LEAKED: std::cell::RefCell<Vec<usize>> = const { std::cell::RefCell::new(Vec::new()) };
    }
    unsafe extern "C" fn free_nothing(c: fmi2Component) {
        if !c.is_null() {
            // freed for real at the end of the test, after the interpreter's log sinks are
            // gone: switch every log category off so that the FMU never calls the logger again
            let real = Api::linked();
            // SAFETY: a live instance (never freed by this fmi2FreeInstance).
            unsafe { ffi!(real.set_debug_logging)(c, 0, 0, std::ptr::null()) };
        }
        LEAKED.with(|l| l.borrow_mut().push(c as usize));
    }
    let mut broken = Api::linked();
    broken.cancel_step = Some(cancel_ok);
    let caught = (0..200).any(|seed| {
        catch_unwind(AssertUnwindSafe(|| {
            interp::run(broken, &mut Rng(seed), OPS);
        }))
        .is_err()
    });
    assert!(caught, "fmi2CancelStep returning fmi2OK went unnoticed");

    let mut leaky = Api::linked();
    leaky.free_instance = Some(free_nothing);
    let before = alloc::counts();
    interp::run(leaky, &mut Rng(7), OPS);
    let leaked = alloc::counts().live_bytes - before.live_bytes;
    assert!(leaked > 0, "a leaked instance went unnoticed");
    // free them after all, for the leak checkers of scripts/sanitize
    let real = Api::linked();
    for c in LEAKED.with(|l| std::mem::take(&mut *l.borrow_mut())) {
        // SAFETY: instances the broken fmi2FreeInstance left alive, freed once.
        unsafe { ffi!(real.free_instance)(c as fmi2Component) };
    }
    assert_eq!(alloc::counts().live_bytes, before.live_bytes);
}
