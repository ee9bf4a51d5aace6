//! The tables of docs/benchmarks.md about the cost of a step (`scripts/bench` prints them with
//! `cargo bench --bench step_report -- --markdown`, right after `cargo bench --bench step`).
//!
//! - Cost per communication step, (a) Rust direct and (b) C ABI: the ns per step are
//!   criterion's, read from `target/criterion/<preset>/<function>/<step>/new/estimates.json`
//!   (written by `benches/step.rs`): the **median** of the samples' ns per iteration (= per
//!   step), which the other process on a shared machine moves least, with its 95 % confidence
//!   interval, and the fastest sample (`sample.json`). This binary adds what criterion does not measure: the right-hand-side
//!   evaluations per step and the force error against DOPRI5 at rtol 1e-12, and it checks that
//!   both cases give the same outputs bit for bit.
//! - Cost against simulated time (10/100/1000 s) and instances stepped concurrently in threads
//!   (1/2/4): whole runs through the C ABI timed here, best of several.
//!
//! `-- --smoke` runs a few steps of each case and reads no criterion result (CI); without
//! `--markdown` a missing criterion result is shown as "–" instead of being an error.

#[allow(dead_code)] // the criterion bench (step.rs) uses the rest of it
mod common;

use common::{time_whole_run, Api, FmiRun, RustRun, Scenario, Stepper, C_ABI, RUST_DIRECT};
use mrdamper::model::{Config, Method, Preset, Simulation};
use std::path::{Path, PathBuf};

/// Where criterion writes its results: as criterion decides it, less its `cargo metadata` call.
fn criterion_home() -> PathBuf {
    if let Some(home) = std::env::var_os("CRITERION_HOME") {
        PathBuf::from(home)
    } else if let Some(target) = std::env::var_os("CARGO_TARGET_DIR") {
        Path::new(&target).join("criterion")
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("target/criterion")
    }
}

/// Criterion's median ns per step of one case with its 95 % confidence interval, and the
/// fastest of its samples (each a whole number of scenarios): the least disturbed by the other
/// process on a shared machine.
struct Estimate {
    median: f64,
    lower: f64,
    upper: f64,
    fastest: f64,
}

fn read_estimate(preset: Preset, function: &str, step: &str) -> Result<Estimate, String> {
    let path = criterion_home()
        .join(preset.name())
        .join(function)
        .join(step)
        .join("new/estimates.json");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!(
            "{}: {e} (run `cargo bench --bench step` first)",
            path.display()
        )
    })?;
    // The results must be of the library being benchmarked, not of an older build.
    let library = std::fs::metadata(common::library_path()).and_then(|m| m.modified());
    let written = std::fs::metadata(&path).and_then(|m| m.modified());
    if let (Ok(library), Ok(written)) = (library, written) {
        if written < library {
            return Err(format!(
                "{} is older than {} (run `cargo bench --bench step` again)",
                path.display(),
                common::library_path()
            ));
        }
    }
    let json: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let median = &json["median"];
    let number = |v: &serde_json::Value| {
        v.as_f64()
            .ok_or_else(|| format!("{}: no median estimate", path.display()))
    };
    let samples_path = path.with_file_name("sample.json");
    let samples: serde_json::Value = std::fs::read_to_string(&samples_path)
        .map_err(|e| format!("{}: {e}", samples_path.display()))
        .and_then(|t| {
            serde_json::from_str(&t).map_err(|e| format!("{}: {e}", samples_path.display()))
        })?;
    let column = |key: &str| -> Result<Vec<f64>, String> {
        samples[key]
            .as_array()
            .and_then(|a| a.iter().map(|v| v.as_f64()).collect())
            .ok_or_else(|| format!("{}: no {key}", samples_path.display()))
    };
    let (iterations, times) = (column("iters")?, column("times")?);
    let fastest = times
        .iter()
        .zip(&iterations)
        .map(|(t, n)| t / n)
        .fold(f64::INFINITY, f64::min);
    if !fastest.is_finite() {
        return Err(format!("{}: no samples", samples_path.display()));
    }
    Ok(Estimate {
        median: number(&median["point_estimate"])?,
        lower: number(&median["confidence_interval"]["lower_bound"])?,
        upper: number(&median["confidence_interval"]["upper_bound"])?,
        fastest,
    })
}

/// F after every step of a whole run of the core with `config`.
fn forces(config: Config, scenario: &Scenario) -> Vec<f64> {
    let (times, inputs) = (&scenario.times, &scenario.inputs);
    let mut sim = Simulation::new(config, times[0], inputs[0]).unwrap();
    (0..scenario.steps())
        .map(|k| {
            sim.set_inputs(inputs[k]).unwrap();
            sim.step(times[k + 1] - times[k]).unwrap();
            sim.outputs().f
        })
        .collect()
}

fn relative_l2(a: &[f64], b: &[f64]) -> f64 {
    let (mut e, mut n) = (0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        e += (x - y) * (x - y);
        n += y * y;
    }
    (e / n).sqrt()
}

fn best(repeats: usize, mut f: impl FnMut() -> f64) -> f64 {
    (0..repeats).map(|_| f()).fold(f64::INFINITY, f64::min)
}

/// The steps whose instructions `-- --count` has callgrind count (`--toggle-collect`): never
/// inlined, so that its name is in the profile.
#[inline(never)]
fn measured_steps(run: &mut impl Stepper) -> usize {
    run.steps(usize::MAX)
}

/// `-- --count FUNCTION PRESET STEP`: one run of 2 000 steps of experiment 1 as FUNCTION
/// (`rust_direct` or `c_abi`) does them, inside [`measured_steps`]; scripts/bench runs it under
/// callgrind, which counts the instructions (repeatable, unlike wall time on a shared machine).
fn count(args: &[String]) {
    let [function, preset, step, ..] = args else {
        panic!("usage: --count rust_direct|c_abi PRESET 0.1ms|1ms|10ms");
    };
    let preset = Preset::from_name(preset).expect("a preset name");
    let (h, _) = common::STEPS
        .into_iter()
        .find(|(_, name)| name == step)
        .expect("a step of common::STEPS");
    let scenario = Scenario::exp1(2000.0 * h, h);
    let steps = match function.as_str() {
        RUST_DIRECT => {
            let config = Config {
                plant: preset.parameters(),
                ..Config::default()
            };
            measured_steps(&mut RustRun::new(config, &scenario))
        }
        C_ABI => {
            let api = Api::load(&common::library_path());
            let mut run = FmiRun::new(&api, preset, &scenario);
            measured_steps(&mut run)
        }
        other => panic!("unknown function {other}"),
    };
    println!("{steps}");
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some(i) = args.iter().position(|a| a == "--count") {
        return count(&args[i + 1..]);
    }
    let smoke = args.iter().any(|a| a == "--smoke");
    let markdown = args.iter().any(|a| a == "--markdown");
    let duration = if smoke { 0.05 } else { common::DURATION };
    let api = Api::load(&common::library_path());

    println!("## Cost per communication step, experiment 1 ({duration} s)\n");
    println!(
        "ns/step: criterion (`benches/step.rs`), the median of {} equal samples over {} s after\n\
         {} s of warm-up, with its 95 % confidence interval in parentheses and, after the bar,\n\
         the fastest sample (the least disturbed by other processes on a shared machine).\n\
         C ABI / Rust: the ratio of the medians, and of the fastest samples. RHS/step\n\
         (right-hand-side evaluations) and the force error are of a whole run.\n",
        common::SAMPLES,
        common::MEASUREMENT_SECONDS,
        common::WARM_UP_SECONDS
    );
    println!("| preset | step | Rust direct ns/step | C ABI ns/step | C ABI / Rust: medians, fastest | RHS/step | force error vs DOPRI5 1e-12 |");
    println!("|---|---|---|---|---|---|---|");
    let mut missing = Vec::new();
    for preset in Preset::ALL {
        for (h, name) in common::STEPS {
            let scenario = Scenario::exp1(duration, h);
            let config = Config {
                plant: preset.parameters(),
                ..Config::default()
            };
            let mut rust = RustRun::new(config, &scenario);
            let mut fmi = FmiRun::new(&api, preset, &scenario);
            assert_eq!(rust.steps(usize::MAX), scenario.steps());
            assert_eq!(fmi.steps(usize::MAX), scenario.steps());
            assert_eq!(
                rust.checksum().to_bits(),
                fmi.checksum().to_bits(),
                "{preset} {name}: the C ABI must give the core's numbers"
            );
            let rhs_per_step =
                rust.sim.integrator_stats().rhs_evaluations as f64 / scenario.steps() as f64;
            let reference = Config {
                tolerance: 1e-12,
                method: Method::DormandPrince,
                ..config
            };
            let error = relative_l2(&forces(config, &scenario), &forces(reference, &scenario));

            let mut estimate = |function: &str| {
                if smoke {
                    return None;
                }
                read_estimate(preset, function, name)
                    .map_err(|message| missing.push(message))
                    .ok()
            };
            let (a, b) = (estimate(RUST_DIRECT), estimate(C_ABI));
            let show = |e: &Option<Estimate>| {
                e.as_ref().map_or("–".to_string(), |e| {
                    format!(
                        "{:.0} ({:.0}–{:.0}) \\| {:.0}",
                        e.median, e.lower, e.upper, e.fastest
                    )
                })
            };
            let ratio = match (&a, &b) {
                (Some(a), Some(b)) => {
                    format!("{:.3}, {:.3}", b.median / a.median, b.fastest / a.fastest)
                }
                _ => "–".to_string(),
            };
            println!(
                "| {preset} | {} ms | {} | {} | {ratio} | {rhs_per_step:.2} | {error:.1e} |",
                h * 1e3,
                show(&a),
                show(&b)
            );
        }
    }
    if !missing.is_empty() {
        for message in &missing {
            eprintln!("no criterion result: {message}");
        }
        if markdown {
            std::process::exit(1);
        }
    }

    println!("\n## Cost against simulated time (spencer1997, 1 ms, C ABI)\n");
    println!("| simulated time | ns/step | total ms |");
    println!("|---|---|---|");
    let lengths: &[f64] = if smoke {
        &[0.01, 0.1]
    } else {
        &[10.0, 100.0, 1000.0]
    };
    for &length in lengths {
        let scenario = Scenario::exp1(length, 1e-3);
        let mut run = FmiRun::new(&api, Preset::Spencer1997, &scenario);
        let ns = best(if smoke { 1 } else { 3 }, || {
            time_whole_run(&mut run, &scenario)
        });
        println!(
            "| {length} s | {ns:.0} | {:.1} |",
            ns * scenario.steps() as f64 * 1e-6
        );
    }

    println!("\n## Instances stepped concurrently (spencer1997, 1 ms, C ABI, one thread each)\n");
    println!("| instances | ns/step per instance | steps/s in total |");
    println!("|---|---|---|");
    let scenario = Scenario::exp1(if smoke { 0.05 } else { 20.0 }, 1e-3);
    for instances in [1usize, 2, 4] {
        let start = std::time::Instant::now();
        let per_instance: Vec<f64> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..instances)
                .map(|_| {
                    s.spawn(|| {
                        let mut run = FmiRun::new(&api, Preset::Spencer1997, &scenario);
                        time_whole_run(&mut run, &scenario)
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        let wall = start.elapsed().as_secs_f64();
        let mean = per_instance.iter().sum::<f64>() / instances as f64;
        println!(
            "| {instances} | {mean:.0} | {:.3e} |",
            (instances * scenario.steps()) as f64 / wall
        );
    }
}
