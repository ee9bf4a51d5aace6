//! Issue 5: the cost of one communication step, measured with criterion. (a) `rust_direct`:
//! the core's `Simulation::step` called from Rust; (b) `c_abi`: the same through the exported
//! FMI 2.0 C ABI of the cdylib (dlopen, fmi2SetReal + fmi2DoStep + fmi2GetReal). One benchmark
//! group per preset holds both functions for communication steps of 0.1, 1 and 10 ms, so one run
//! reports them side by side; (b)/(a) is the cost of the FMI layer.
//!
//! One iteration is one communication step of the paper's experiment 1: set x, ẋ, v; step;
//! read F and θ̂1..4. The inputs are computed before timing, and each case walks through the
//! 36 s scenario, starting it again (a new simulation or FMU instance, not timed) when it
//! reaches the end. Every sample has the same number of steps (flat sampling), enough to cover
//! a sizeable part of the scenario, whose steps differ in cost.
//!
//! `cargo bench --bench step` needs the FMU's binary `target/release/libmrdamper_fmu.so`
//! (`python3 packaging/build_fmu.py`; `scripts/bench` does both); `-- --test` runs each case once (CI). The results in
//! `target/criterion/<preset>/<function>/<step>/new/estimates.json` are what
//! `benches/step_report.rs` puts into docs/benchmarks.md, with the checks and tables that are not
//! criterion's (right-hand-side evaluations and accuracy per step, long runs, threads).

#[allow(dead_code)] // step_report.rs uses the rest of it
mod common;

use common::{Api, FmiRun, RustRun, Scenario, Stepper, C_ABI, DURATION, RUST_DIRECT, STEPS};
use criterion::{
    criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use mrdamper::model::{Config, Preset};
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
    for preset in Preset::ALL {
        let mut group = c.benchmark_group(preset.name());
        group
            .sampling_mode(SamplingMode::Flat)
            .throughput(Throughput::Elements(1));
        for (h, name) in STEPS {
            let scenario = Scenario::exp1(DURATION, h);
            let config = Config {
                plant: preset.parameters(),
                ..Config::default()
            };
            let mut rust = RustRun::new(config, &scenario);
            group.bench_function(BenchmarkId::new(RUST_DIRECT, name), |b| {
                b.iter_custom(|iters| timed(&mut rust, iters))
            });
            let mut fmi = FmiRun::new(&api, preset, &scenario);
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
