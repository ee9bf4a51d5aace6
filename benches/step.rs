//! The cost of one communication step, measured with criterion. (a)
//! `rust_direct`: the core's `Simulation::step` called from Rust; (b) `c_abi`: the same through
//! the exported FMI 2.0 C ABI of the cdylib (dlopen, fmi2SetReal + fmi2DoStep + fmi2GetReal).
//! One benchmark group per case (`common::CASES`: each preset with the paper's identifier,
//! `alvarez2002`, `spencer1997`, and with the observer bank, `alvarez2002-bank`,
//! `spencer1997-bank`) holds both functions for communication steps of 0.1, 1 and 10 ms, so one
//! run reports them side by side; (b)/(a) is the cost of the FMI layer, and a `-bank` group's
//! (b) over its preset's is the cost of the bank (bar: ≤ 3×).
//!
//! One iteration is one communication step of the paper's experiment 1: set x, ẋ, v; step;
//! read F and the identifier's four estimates (`common::Case::outputs`). The inputs are
//! computed before timing, and each case walks through the 36 s scenario, starting it again (a
//! new simulation or FMU instance, not timed) when it reaches the end. Every sample has the
//! same number of steps (flat sampling), enough to cover a sizeable part of the scenario, whose
//! steps differ in cost.
//!
//! `cargo bench --bench step` needs the FMU's binary `target/release/libmrdamper_fmu.so`
//! (`python3 packaging/build_fmu.py`; `scripts/bench` does both); `-- --test` runs each case
//! once (CI); a criterion filter such as `-- spencer1997` runs some of them. The results in
//! `target/criterion/<case>/<function>/<step>/new/estimates.json` are what
//! `benches/step_report.rs` puts into docs/benchmarks.md, with the checks and tables that are not
//! criterion's (right-hand-side evaluations and accuracy per step, long runs, threads).

#[allow(dead_code)] // step_report.rs uses the rest of it
mod common;

use common::{Api, FmiRun, RustRun, Scenario, Stepper, C_ABI, DURATION, RUST_DIRECT, STEPS};
use criterion::{
    criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use std::time::{Duration, Instant};

/// `iters` communication steps of `run`, timed; the restarts at the end of the scenario are not.
fn timed(run: &mut impl Stepper, iters: u64) -> Duration {
    let mut left = usize::try_from(iters).unwrap();
    let mut elapsed = Duration::ZERO;
    while left > 0 {
        let start = Instant::now();
        let taken = run.steps(left);
        elapsed += start.elapsed();
        left -= taken;
        if left > 0 {
            run.restart();
        }
    }
    elapsed
}

fn step(c: &mut Criterion) {
    let api = Api::load(&common::library_path());
    for case in common::CASES {
        let mut group = c.benchmark_group(case.name());
        group
            .sampling_mode(SamplingMode::Flat)
            .throughput(Throughput::Elements(1));
        for (h, name) in STEPS {
            let scenario = Scenario::exp1(DURATION, h);
            let mut rust = RustRun::new(case.config(), &scenario);
            group.bench_function(BenchmarkId::new(RUST_DIRECT, name), |b| {
                b.iter_custom(|iters| timed(&mut rust, iters))
            });
            let mut fmi = FmiRun::new(&api, case, &scenario);
            group.bench_function(BenchmarkId::new(C_ABI, name), |b| {
                b.iter_custom(|iters| timed(&mut fmi, iters))
            });
        }
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(common::WARM_UP_SECONDS))
        .measurement_time(Duration::from_secs(common::MEASUREMENT_SECONDS))
        .sample_size(common::SAMPLES)
        .without_plots();
    targets = step
}
criterion_main!(benches);
