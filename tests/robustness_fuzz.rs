//! Deterministic call-sequence fuzzing of the FMU's C ABI: thousands of
//! seeded random sequences of every `fmi2*` and every `fmi3*` function with hostile arguments,
//! each checked call by call against a model of the Co-Simulation state machine of its version
//! (see `robustness_support/interp.rs`, which the libFuzzer target in `fuzz/` shares): FMI 2.0
//! sequences, FMI 3.0 sequences, and sequences with instances of both versions side by side
//! (whose FMU states and serialized states cross between the versions), some of them driving
//! an FMI 2.0 and an FMI 3.0 twin alike and comparing them bit for bit.
//!
//! Two ways to reach the functions:
//! * the exports of the `mrdamper` rlib linked into this test binary: the same code as the
//!   cdylib, and the counting global allocator of this binary sees every allocation the FMU
//!   makes, so each sequence is checked to leave no byte allocated once its instances are freed;
//! * the cdylib itself (`target/<profile>/deps/libmrdamper.so`, built by `cargo test` together
//!   with the rlib) opened with `dlopen`, as an importer loads the FMU: the same invariants, with
//!   leaks left to the leak checkers of `scripts/sanitize` (AddressSanitizer's, or valgrind's).
//!
//! The number of sequences can be scaled with `MRDAMPER_FUZZ_SEQUENCES` (N, default 3000): the
//! rlib runs N FMI 2.0 sequences (the seeds of the FMI 2.0-only fuzzer), N/3 FMI 3.0 ones and
//! N/6 mixed ones; the cdylib N/3 FMI 2.0 ones and N/12 each of FMI 3.0 and mixed (an FMI 3.0
//! sequence costs about 1.3 FMI 2.0 ones: its twins); `scripts/sanitize` lowers N.

#[path = "robustness_support/alloc.rs"]
mod alloc;
#[path = "robustness_support/api.rs"]
mod api;
#[path = "robustness_support/interp.rs"]
mod interp;

use api::{Api, Api3};
use interp::{Apis, Plan, Rng, Stats};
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

/// Runs `n` sequences of `plan` from seeds `first..first + n`; with `leaks`, checks that each
/// sequence leaves this thread's live heap bytes unchanged.
fn run_many(apis: Apis, plan: Plan, first: u64, n: u64, leaks: bool) -> Stats {
    let mut total = Stats::default();
    // one sequence first: lazily initialized runtime state (thread-locals, std's caches)
    // should not count as a leak of the FMU
    interp::run_plan(apis, plan, &mut Rng(u64::MAX), OPS);
    for seed in first..first + n {
        let before = alloc::counts();
        let stats = catch_unwind(AssertUnwindSafe(|| {
            interp::run_plan(apis, plan, &mut Rng(seed), OPS)
        }))
        .unwrap_or_else(|e| {
            eprintln!(
                "(the failing sequence is seed {seed} of plan {plan:?}, the {} functions)",
                apis.fmi2.origin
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
/// else the run proves little. What comes by chance a few times in a thousand sequences is
/// required of runs of 1000 sequences or more (the default; `scripts/sanitize`'s valgrind stage
/// runs 150): a failed computation (the error state), and steps of the two banks.
fn assert_coverage(stats: &Stats) {
    let large = stats.sequences >= 1000;
    assert!(stats.ok > 1000, "{stats:?}");
    assert!(stats.warning > 0, "{stats:?}");
    assert!(stats.discard > 0, "{stats:?}");
    assert!(stats.rejected > 1000, "{stats:?}");
    assert!(stats.failed > 0 || !large, "{stats:?}");
    assert!(stats.steps_ok > 1000, "{stats:?}");
    // 150 sequences gave 3 bank steps and none of the Bouc-Wen bank's
    assert_common(stats, large);
}

/// What both versions' runs must have: the banks' steps (of a large run only: identifier_model
/// = 2 or 3 is one Integer value of a few among many calls, about 0.4 % of the steps run the
/// bank; 3 is drawn as often as 2, but more of its runs end early in a refused parameter set),
/// FMU-state handles and accepted serialized states.
fn assert_common(stats: &Stats, large: bool) {
    assert!(
        stats.bank_steps_ok * 1000 > stats.steps_ok || !large,
        "{stats:?}"
    );
    assert!(
        stats.bw_steps_ok * 2000 > stats.steps_ok || !large,
        "{stats:?}"
    );
    assert!(stats.handles_issued > 100, "{stats:?}");
    assert!(stats.blobs_accepted > 10, "{stats:?}");
}

/// FMI 3.0: the same (the error state is reached on purpose, see `op_failing_run3`), without
/// fmi3's absent status functions (no Discard), plus what only FMI 3.0 has, in proportion to
/// the number of sequences (about half the rates of a run of 1000).
fn assert_coverage_fmi3(stats: &Stats) {
    let n = stats.sequences;
    assert!(stats.ok > 1000, "{stats:?}");
    // what comes by chance (a warning, the banks' steps): of runs of 300 sequences or more (the
    // default 1000; scripts/sanitize's valgrind stage runs 50, which had no warning and no bank step)
    let large = n >= 300;
    assert!(stats.warning > 0 || !large, "{stats:?}");
    assert_eq!(stats.discard, 0, "{stats:?}");
    assert!(stats.rejected > 1000, "{stats:?}");
    assert!(stats.failed > n / 20, "{stats:?}");
    assert!(stats.steps_ok > 1000, "{stats:?}");
    assert_common(stats, large);
    assert!(stats.unsupported > 3 * n, "{stats:?}");
    assert!(stats.time_reads > n / 2, "{stats:?}");
    assert!(
        stats.twin_steps > 5 * n && stats.twin_states > n / 5,
        "{stats:?}"
    );
}

#[test]
fn random_call_sequences_through_the_rlib_exports_leak_nothing() {
    let started = Instant::now();
    let stats = run_many(Apis::linked(), Plan::Fmi2, 0, sequences(), true);
    report("rlib, FMI 2.0", &stats, started);
    assert_coverage(&stats);
}

#[test]
fn random_fmi3_call_sequences_through_the_rlib_exports_leak_nothing() {
    let started = Instant::now();
    let stats = run_many(Apis::linked(), Plan::Fmi3, 1 << 33, sequences() / 3, true);
    report("rlib, FMI 3.0", &stats, started);
    assert_coverage_fmi3(&stats);
}

/// Instances of both versions side by side: FMU states and blobs of one version given to the
/// other are refused (and must not disturb anything).
#[test]
fn random_mixed_fmi2_fmi3_call_sequences_through_the_rlib_exports_leak_nothing() {
    let started = Instant::now();
    let stats = run_many(Apis::linked(), Plan::Mixed, 1 << 34, sequences() / 6, true);
    report("rlib, FMI 2.0 and 3.0", &stats, started);
    let n = stats.sequences;
    assert!(
        stats.steps_ok > 1000 && stats.handles_issued > n,
        "{stats:?}"
    );
    assert!(stats.discard > 0 && stats.failed > n / 50, "{stats:?}");
    assert!(stats.other_version_blobs_refused > n / 20, "{stats:?}");
    assert!(stats.twin_steps > 2 * n, "{stats:?}");
}

#[test]
fn random_call_sequences_through_the_dlopened_cdylib() {
    let path = api::cdylib_path();
    let apis = Apis::load(&path).unwrap_or_else(|e| panic!("{e} (built by cargo test?)"));
    let started = Instant::now();
    let n = sequences();
    let stats = run_many(apis, Plan::Fmi2, 1 << 32, n.div_ceil(3), false);
    report("cdylib, FMI 2.0", &stats, started);
    assert!(stats.calls > 0 && stats.steps_ok > 0, "{stats:?}");
    for (plan, first) in [(Plan::Fmi3, 3 << 32), (Plan::Mixed, 5 << 32)] {
        let started = Instant::now();
        let stats = run_many(apis, plan, first, n.div_ceil(12), false);
        report(&format!("cdylib, {plan:?}"), &stats, started);
        assert!(stats.calls > 0 && stats.steps_ok > 0, "{stats:?}");
    }
}

/// The libFuzzer corpus (`fuzz/corpus/call_sequence`, minimized) replayed through the same
/// interpreter as `cargo fuzz` runs it, under each plan as the fuzz target does: a regression
/// suite of the inputs that reach the most code, without the nightly toolchain; each input
/// must leave no byte allocated. (The corpus was minimized for FMI 2.0: the FMI 3.0 and mixed
/// replays are ordinary fixed sequences.)
#[test]
fn the_fuzz_corpus_replays_cleanly() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus/call_sequence");
    let mut inputs: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    inputs.sort();
    assert!(inputs.len() >= 100, "{} corpus inputs", inputs.len());
    let apis = Apis::linked();
    for plan in [Plan::Fmi2, Plan::Fmi3, Plan::Mixed] {
        let mut total = Stats::default();
        interp::run_plan(apis, plan, &mut Rng(u64::MAX), OPS);
        for path in &inputs {
            let before = alloc::counts();
            let data = std::fs::read(path).expect("corpus input");
            let stats = catch_unwind(AssertUnwindSafe(|| {
                interp::run_plan(apis, plan, &mut interp::Bytes(&data), FUZZ_OPS)
            }))
            .unwrap_or_else(|e| {
                eprintln!("(the failing input is {}, plan {plan:?})", path.display());
                std::panic::resume_unwind(e)
            });
            drop(data);
            let leaked = alloc::counts().live_bytes - before.live_bytes;
            assert_eq!(leaked, 0, "{} leaked {leaked} bytes", path.display());
            total.add(&stats);
        }
        println!(
            "corpus, {plan:?}: {} inputs, {} FMI calls; {total:?}",
            inputs.len(),
            total.calls
        );
        assert!(
            total.steps_ok > 1000 && total.handles_issued > 100,
            "{total:?}"
        );
    }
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

/// The same for FMI 3.0: an FMU whose fmi3SetFloat64 accepts the independent variable `time`,
/// whose fmi3EnterEventMode (not supported) answers fmi3OK, or whose fmi3DoStep reports an
/// event, is caught.
#[test]
fn the_fmi3_checker_catches_a_broken_fmu() {
    use fmi_sys::fmi3::{fmi3Boolean, fmi3Float64, fmi3Instance, fmi3Status};
    unsafe extern "C" fn set_float64_accepting_time(
        c: fmi3Instance,
        vr: *const u32,
        nvr: usize,
        values: *const f64,
        nv: usize,
    ) -> fmi3Status {
        // SAFETY: the interpreter's arrays hold nvr value references (or are NULL).
        if !vr.is_null() && unsafe { std::slice::from_raw_parts(vr, nvr) }.contains(&999) {
            return api::OK;
        }
        let real = Api3::linked();
        // SAFETY: forwarded arguments.
        unsafe { ffi!(real.set_float64)(c, vr, nvr, values, nv) }
    }
    unsafe extern "C" fn event_mode_ok(_c: fmi3Instance) -> fmi3Status {
        api::OK
    }
    #[allow(clippy::too_many_arguments)]
    unsafe extern "C" fn do_step_with_event(
        c: fmi3Instance,
        t: fmi3Float64,
        h: fmi3Float64,
        no_set_prior: fmi3Boolean,
        event: *mut fmi3Boolean,
        terminate: *mut fmi3Boolean,
        early: *mut fmi3Boolean,
        last: *mut fmi3Float64,
    ) -> fmi3Status {
        let real = Api3::linked();
        // SAFETY: forwarded arguments; `event` is written only where the FMU wrote it.
        unsafe {
            let s = ffi!(real.do_step)(c, t, h, no_set_prior, event, terminate, early, last);
            if s == api::OK {
                *event = true;
            }
            s
        }
    }
    let catches = |apis: Apis| {
        (0..200).any(|seed| {
            catch_unwind(AssertUnwindSafe(|| {
                interp::run_plan(apis, Plan::Fmi3, &mut Rng(seed), OPS);
            }))
            .is_err()
        })
    };
    let mut broken = Apis::linked();
    broken.fmi3.set_float64 = Some(set_float64_accepting_time);
    assert!(
        catches(broken),
        "fmi3SetFloat64 accepting time went unnoticed"
    );
    let mut broken = Apis::linked();
    broken.fmi3.enter_event_mode = Some(event_mode_ok);
    assert!(
        catches(broken),
        "fmi3EnterEventMode returning fmi3OK went unnoticed"
    );
    let mut broken = Apis::linked();
    broken.fmi3.do_step = Some(do_step_with_event);
    assert!(
        catches(broken),
        "fmi3DoStep reporting an event went unnoticed"
    );
}
