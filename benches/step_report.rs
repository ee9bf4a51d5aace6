//! The tables of docs/benchmarks.md about the cost of a step (`scripts/bench` prints them with
//! `cargo bench --bench step_report -- --markdown`, right after `cargo bench --bench step`).
//!
//! - Cost per communication step, (a) Rust direct and (b) C ABI, for every case of
//!   `common::CASES` (each preset with the paper's identifier and with the observer bank): the
//!   ns per step are criterion's, read from
//!   `target/criterion/<case>/<function>/<step>/new/estimates.json` (written by
//!   `benches/step.rs`): the **median** of the samples' ns per iteration (= per step), which
//!   the other process on a shared machine moves least, with its 95 % confidence interval, and
//!   the fastest sample (`sample.json`). This binary adds what criterion does not measure: the
//!   right-hand-side evaluations per step and the force error against DOPRI5 at rtol 1e-12, and
//!   it checks that both cases give the same outputs bit for bit.
//! - The observer bank against the paper's identifier (the bar: a bank step through the C ABI
//!   ≤ 3× a paper step): the ratio of criterion's medians (and fastest samples) of the same
//!   run; the same ratio timed here, paper and bank in turn segment by segment (less exposed
//!   to a load that changes between criterion's cases); and with `--instructions FILE`
//!   the ratio of the instructions per step that scripts/bench counted with callgrind
//!   (`--count` below) into FILE.
//! - Cost against simulated time (10/100/1000 s) for both identifier models, and instances
//!   stepped concurrently in threads (1/2/4): whole runs through the C ABI timed here, best of
//!   several.
//!
//! `-- --smoke` runs a few steps of each case and reads no criterion result (CI); without
//! `--markdown` a missing criterion result is shown as "–" instead of being an error;
//! `-- --cases` lists the cases' names (for `--count`).

#[allow(dead_code)] // the criterion bench (step.rs) uses the rest of it
mod common;

use common::{
    time_whole_run, Api, Case, FmiRun, RustRun, Scenario, Stepper, CASES, C_ABI, RUST_DIRECT,
};
use mrdamper::model::{Config, IdentifierModel, Method, Preset, Simulation};
use std::collections::HashMap;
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

fn read_estimate(case: Case, function: &str, step: &str) -> Result<Estimate, String> {
    let path = criterion_home()
        .join(case.name())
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

/// Rounds of the bank/paper table's alternating measurement, and the segments of a run.
const ALTERNATING_ROUNDS: usize = 5;
const SEGMENTS: usize = 100;

/// `b`'s ns per step over `a`'s through the C ABI, the two timed in turn: each of `rounds` runs
/// of `scenario` with either case is cut into [`SEGMENTS`] equal segments of steps, and `a` and
/// `b` take the same segment one right after the other (so both see the load of a shared
/// machine of that moment); per segment the fastest of the rounds counts, the sum over the
/// segments is the run's undisturbed time.
fn alternating_ratio(api: &Api, a: Case, b: Case, scenario: &Scenario, rounds: usize) -> f64 {
    let (mut run_a, mut run_b) = (FmiRun::new(api, a, scenario), FmiRun::new(api, b, scenario));
    let segment = scenario.steps().div_ceil(SEGMENTS);
    let (mut best_a, mut best_b) = (vec![f64::INFINITY; SEGMENTS], vec![f64::INFINITY; SEGMENTS]);
    let timed = |run: &mut FmiRun, best: &mut f64| {
        let start = std::time::Instant::now();
        run.steps(segment);
        *best = best.min(start.elapsed().as_secs_f64());
    };
    for round in 0..rounds {
        run_a.restart();
        run_b.restart();
        for k in 0..SEGMENTS {
            // in turn, which of the two goes first
            if round % 2 == 0 {
                timed(&mut run_a, &mut best_a[k]);
                timed(&mut run_b, &mut best_b[k]);
            } else {
                timed(&mut run_b, &mut best_b[k]);
                timed(&mut run_a, &mut best_a[k]);
            }
        }
        assert_eq!(
            run_a.steps(usize::MAX),
            0,
            "the segments cover the scenario"
        );
    }
    best_b.iter().sum::<f64>() / best_a.iter().sum::<f64>()
}

/// The steps whose instructions `-- --count` has callgrind count (`--toggle-collect`): never
/// inlined, so that its name is in the profile.
#[inline(never)]
fn measured_steps(run: &mut impl Stepper) -> usize {
    run.steps(usize::MAX)
}

/// `-- --count FUNCTION CASE STEP`: one run of 2 000 steps of experiment 1 as FUNCTION
/// (`rust_direct` or `c_abi`) does them for CASE (`spencer1997`, `spencer1997-bank`, …), inside
/// [`measured_steps`]; scripts/bench runs it under callgrind, which counts the instructions
/// (repeatable, unlike wall time on a shared machine).
fn count(args: &[String]) {
    let [function, case, step, ..] = args else {
        panic!("usage: --count rust_direct|c_abi CASE 0.1ms|1ms|10ms");
    };
    let case = Case::from_name(case).expect("a case name (common::CASES)");
    let (h, _) = common::STEPS
        .into_iter()
        .find(|(_, name)| name == step)
        .expect("a step of common::STEPS");
    let scenario = Scenario::exp1(2000.0 * h, h);
    let steps = match function.as_str() {
        RUST_DIRECT => measured_steps(&mut RustRun::new(case.config(), &scenario)),
        C_ABI => {
            let api = Api::load(&common::library_path());
            let mut run = FmiRun::new(&api, case, &scenario);
            measured_steps(&mut run)
        }
        other => panic!("unknown function {other}"),
    };
    println!("{steps}");
}

/// Instructions per step as scripts/bench writes them: one line `CASE FUNCTION STEP
/// INSTRUCTIONS` per count (whitespace-separated; instructions per step).
fn read_instructions(path: &str) -> HashMap<(String, String, String), f64> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|line| {
            let f: Vec<&str> = line.split_whitespace().collect();
            let [case, function, step, n] = f[..] else {
                panic!("{path}: bad line {line:?}");
            };
            let n: f64 = n
                .parse()
                .unwrap_or_else(|_| panic!("{path}: bad line {line:?}"));
            ((case.into(), function.into(), step.into()), n)
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some(i) = args.iter().position(|a| a == "--count") {
        return count(&args[i + 1..]);
    }
    if args.iter().any(|a| a == "--cases") {
        // the names `--count` takes, for scripts/bench
        return CASES.iter().for_each(|case| println!("{case}"));
    }
    let smoke = args.iter().any(|a| a == "--smoke");
    let markdown = args.iter().any(|a| a == "--markdown");
    let instructions = args
        .iter()
        .position(|a| a == "--instructions")
        .map(|i| read_instructions(args.get(i + 1).expect("--instructions FILE")));
    let duration = if smoke { 0.05 } else { common::DURATION };
    let api = Api::load(&common::library_path());

    println!("## Cost per communication step, experiment 1 ({duration} s)\n");
    println!(
        "ns/step: criterion (`benches/step.rs`), the median of {} equal samples over {} s after\n\
         {} s of warm-up, with its 95 % confidence interval in parentheses and, after the bar,\n\
         the fastest sample (the least disturbed by other processes on a shared machine).\n\
         C ABI / Rust: the ratio of the medians, and of the fastest samples. RHS/step\n\
         (right-hand-side evaluations) and the force error are of a whole run. A case is a\n\
         preset with the paper's identifier (`identifier_model` = 1), or with the observer bank\n\
         (`-bank`, `identifier_model` = 2); a step reads F and θ̂1..4, or the bank's recovered\n\
         yield force, post-yield damping, stiffness and force offset.\n",
        common::SAMPLES,
        common::MEASUREMENT_SECONDS,
        common::WARM_UP_SECONDS
    );
    println!("| case | step | Rust direct ns/step | C ABI ns/step | C ABI / Rust: medians, fastest | RHS/step | force error vs DOPRI5 1e-12 |");
    println!("|---|---|---|---|---|---|---|");
    let mut missing = Vec::new();
    // criterion's C-ABI estimates, for the bank/paper table below
    let mut c_abi: HashMap<(String, &str), Estimate> = HashMap::new();
    // the reference forces of a preset and step (the plant does not depend on the identifier)
    let mut references: HashMap<(&str, &str), Vec<f64>> = HashMap::new();
    for case in CASES {
        for (h, name) in common::STEPS {
            let scenario = Scenario::exp1(duration, h);
            let config = case.config();
            let mut rust = RustRun::new(config, &scenario);
            let mut fmi = FmiRun::new(&api, case, &scenario);
            assert_eq!(rust.steps(usize::MAX), scenario.steps());
            assert_eq!(fmi.steps(usize::MAX), scenario.steps());
            assert_eq!(
                rust.checksum().to_bits(),
                fmi.checksum().to_bits(),
                "{case} {name}: the C ABI must give the core's numbers"
            );
            let rhs_per_step =
                rust.sim.integrator_stats().rhs_evaluations as f64 / scenario.steps() as f64;
            let reference = references
                .entry((case.preset.name(), name))
                .or_insert_with(|| {
                    let reference = Config {
                        tolerance: 1e-12,
                        method: Method::DormandPrince,
                        identifier_model: IdentifierModel::Paper,
                        ..config
                    };
                    forces(reference, &scenario)
                });
            let error = relative_l2(&forces(config, &scenario), reference);

            let mut estimate = |function: &str| {
                if smoke {
                    return None;
                }
                read_estimate(case, function, name)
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
                "| {case} | {} ms | {} | {} | {ratio} | {rhs_per_step:.2} | {error:.1e} |",
                h * 1e3,
                show(&a),
                show(&b)
            );
            if let Some(b) = b {
                c_abi.insert((case.name(), name), b);
            }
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

    println!("\n## The observer bank against the paper's identifier (C ABI)\n");
    let rounds = if smoke { 1 } else { ALTERNATING_ROUNDS };
    println!(
        "The bar: a communication step with `identifier_model` = 2 (the bank: four observers,\n\
         20-term RLS) through the C ABI at most 3× one with the paper's identifier, in the same\n\
         run. ns/step: criterion's medians of the table above; bank / paper: the ratio of those\n\
         medians, and of the fastest samples after the comma; alternating: {rounds} runs ({duration} s)\n\
         of each, cut into {SEGMENTS} segments that paper and bank take in turn, so that both see\n\
         the same load of a shared machine (criterion's cases run one after the other), the\n\
         fastest of the rounds per segment, summed. instructions/step: callgrind, 2 000 steps of\n\
         experiment 1 (`step_report --count`, the table \"The same as instructions per step\"\n\
         below), repeatable.\n"
    );
    println!("| preset | step | paper ns/step | bank ns/step | bank / paper: medians, fastest | bank / paper: alternating | paper instructions/step | bank instructions/step | bank / paper instructions |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for preset in Preset::ALL {
        let paper = Case::new(preset, IdentifierModel::Paper);
        let bank = paper.with_model(IdentifierModel::Bank);
        if !CASES.contains(&bank) {
            continue;
        }
        for (h, name) in common::STEPS {
            let (p, b) = (
                c_abi.get(&(paper.name(), name)),
                c_abi.get(&(bank.name(), name)),
            );
            let ns =
                |e: Option<&Estimate>| e.map_or("–".to_string(), |e| format!("{:.0}", e.median));
            let ratio = match (p, b) {
                (Some(p), Some(b)) => {
                    format!("{:.2}, {:.2}", b.median / p.median, b.fastest / p.fastest)
                }
                _ => "–".to_string(),
            };
            let counted = |case: Case| {
                instructions.as_ref().and_then(|counts| {
                    counts
                        .get(&(case.name(), C_ABI.to_string(), name.to_string()))
                        .copied()
                })
            };
            let scenario = Scenario::exp1(duration, h);
            let alternating = alternating_ratio(&api, paper, bank, &scenario, rounds);
            let (pi, bi) = (counted(paper), counted(bank));
            let show = |n: Option<f64>| n.map_or("–".to_string(), |n| format!("{n:.0}"));
            let instruction_ratio = match (pi, bi) {
                (Some(p), Some(b)) => format!("{:.2}", b / p),
                _ => "–".to_string(),
            };
            println!(
                "| {preset} | {} ms | {} | {} | {ratio} | {alternating:.2} | {} | {} | {instruction_ratio} |",
                h * 1e3,
                ns(p),
                ns(b),
                show(pi),
                show(bi)
            );
        }
    }

    println!("\n## Cost against simulated time (spencer1997, 1 ms, C ABI)\n");
    println!("| simulated time | paper ns/step | paper total ms | bank ns/step | bank total ms |");
    println!("|---|---|---|---|---|");
    let lengths: &[f64] = if smoke {
        &[0.01, 0.1]
    } else {
        &[10.0, 100.0, 1000.0]
    };
    for &length in lengths {
        let scenario = Scenario::exp1(length, 1e-3);
        let mut row = format!("| {length} s |");
        for model in IdentifierModel::ALL {
            let case = Case::new(Preset::Spencer1997, model);
            let mut run = FmiRun::new(&api, case, &scenario);
            let ns = best(if smoke { 1 } else { 3 }, || {
                time_whole_run(&mut run, &scenario)
            });
            row += &format!(" {ns:.0} | {:.1} |", ns * scenario.steps() as f64 * 1e-6);
        }
        println!("{row}");
    }

    println!("\n## Instances stepped concurrently (spencer1997, 1 ms, C ABI, one thread each)\n");
    println!("| instances | ns/step per instance | steps/s in total |");
    println!("|---|---|---|");
    let scenario = Scenario::exp1(if smoke { 0.05 } else { 20.0 }, 1e-3);
    let case = Case::new(Preset::Spencer1997, IdentifierModel::Paper);
    for instances in [1usize, 2, 4] {
        let start = std::time::Instant::now();
        let per_instance: Vec<f64> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..instances)
                .map(|_| {
                    s.spawn(|| {
                        let mut run = FmiRun::new(&api, case, &scenario);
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
