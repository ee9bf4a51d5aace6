//! Every numeric option of `mrdamper simulate` and `identify`, at values no one should type:
//! the CLI accepts them or refuses them in one line, and never aborts or hangs.

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_mrdamper");

/// Longest a single run may take: the sweep's input file is 0.2 s of data and a refused value
/// is refused before any work.
const RUN_LIMIT: Duration = Duration::from_secs(20);

/// Runs the CLI, killing it after [`RUN_LIMIT`] (a hang fails the test instead of the suite).
fn bounded(args: &[String]) -> Output {
    let mut child = Command::new(BIN)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the CLI starts");
    let start = Instant::now();
    loop {
        if child
            .try_wait()
            .expect("the CLI can be waited for")
            .is_some()
        {
            return child.wait_with_output().unwrap();
        }
        if start.elapsed() > RUN_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{args:?} still running after {RUN_LIMIT:?}");
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn text(args: &[&str]) -> String {
    let o = Command::new(BIN).args(args).output().unwrap();
    assert!(o.status.success(), "{args:?}");
    String::from_utf8(o.stdout).unwrap()
}

/// A numeric option of a command's help: its name and how many numbers it takes.
#[derive(Debug)]
struct NumericOption {
    name: String,
    count: usize,
}

/// The numeric options of `command`, read from its help: every `--name PLACEHOLDER` line
/// whose placeholder is not a file, a name or a choice. `--param` is swept separately.
fn numeric_options(command: &str) -> Vec<NumericOption> {
    text(&[command, "--help"])
        .lines()
        .filter_map(|line| {
            let rest = line.strip_prefix("  --")?;
            let mut words = rest.split_whitespace();
            let name = words.next()?;
            let placeholder = words.next()?;
            let numeric = placeholder.chars().next()?.is_ascii_uppercase()
                && !["NAME", "FILE.csv", "NAME=VALUE"].contains(&placeholder)
                && !placeholder.contains('|');
            numeric.then(|| NumericOption {
                name: format!("--{name}"),
                count: placeholder.split(',').count(),
            })
        })
        .collect()
}

/// The plant parameters `--param` takes: the keys of the first preset of `mrdamper presets`.
fn plant_parameters() -> Vec<String> {
    let json = text(&["presets"]);
    let first = json.split('{').nth(2).unwrap().split('}').next().unwrap();
    first
        .split(',')
        .map(|pair| {
            pair.split(':')
                .next()
                .unwrap()
                .trim()
                .trim_matches('"')
                .to_string()
        })
        .collect()
}

/// 0.2 s of a sine stroke at 1 V with a force, for `simulate --inputs` and `identify --data`.
fn short_data() -> PathBuf {
    let mut csv = String::from("time,x,xdot,v,F_measured,F\n");
    for k in 0..=200 {
        let t = k as f64 * 1e-3;
        let (x, xdot) = (0.01 * (27.0 * t).sin(), 0.27 * (27.0 * t).cos());
        let f = 1000.0 * xdot + 20.0 * x;
        csv.push_str(&format!("{t},{x},{xdot},1,{f},{f}\n"));
    }
    let path = std::env::temp_dir().join(format!("mrdamper-options-{}.csv", std::process::id()));
    std::fs::write(&path, csv).unwrap();
    path
}

const EXTREMES: [&str; 8] = ["0", "-1", "-1e300", "1e-300", "1e300", "NaN", "inf", "-inf"];

/// What is wrong with the outcome of one run, if anything.
fn complaint(o: &Output) -> Option<String> {
    let err = String::from_utf8_lossy(&o.stderr);
    let out = String::from_utf8_lossy(&o.stdout);
    let digits = |s: &str| {
        s.split(|c: char| !c.is_ascii_digit())
            .any(|run| run.len() >= 20)
    };
    let Some(code) = o.status.code() else {
        return Some(format!("killed by a signal ({:?}): {err}", o.status));
    };
    if err.contains("panicked") || err.contains("backtrace") || err.contains("memory allocation") {
        return Some(format!("panic: {err}"));
    }
    match code {
        0 if digits(&out) || out.contains("NaN %") || out.contains("inf %") => {
            Some(format!("a number the summary should not print: {out}"))
        }
        0 => None,
        1 | 2 if err.lines().count() != 1 || !err.starts_with("mrdamper: ") => {
            Some(format!("not a one-line message: {err:?}"))
        }
        1 | 2 if digits(&err) => Some(format!("a number in full: {err}")),
        1 | 2 => None,
        other => Some(format!("exit status {other}: {err}")),
    }
}

#[test]
fn no_option_value_aborts_the_cli() {
    let data = short_data();
    let data = data.to_str().unwrap().to_string();
    let parameters = plant_parameters();
    assert!(parameters.len() >= 14 && parameters.contains(&"c0a".to_string()));
    let mut runs: Vec<Vec<String>> = Vec::new();
    for command in ["simulate", "identify"] {
        let options = numeric_options(command);
        // the help lists them; a change of its layout must not empty the sweep
        assert!(options.len() >= 20, "{command}: {options:?}");
        assert!(options
            .iter()
            .any(|o| o.name == "--bw-rhos" && o.count == 6));
        assert_eq!(
            options.iter().any(|o| o.name == "--step"),
            command == "simulate"
        );
        let file = if command == "simulate" {
            "--inputs"
        } else {
            "--data"
        };
        // each option with the identifier that reads it; the shared ones with all three
        let identifiers = |name: &str| -> &[&str] {
            if name.starts_with("--bank") {
                &["bank"]
            } else if name.starts_with("--bw") {
                &["bw"]
            } else if [
                "--sigma2",
                "--theta-start",
                "--p0",
                "--sigma1-min",
                "--kappa-min",
            ]
            .contains(&name)
                || name == "--trace-max"
            {
                &["paper"]
            } else {
                &["paper", "bank", "bw"]
            }
        };
        let mut settings: Vec<(String, &[&str], Vec<String>)> = Vec::new();
        for o in &options {
            for value in EXTREMES {
                let list = vec![value; o.count].join(",");
                settings.push((
                    o.name.clone(),
                    identifiers(&o.name),
                    vec![format!("{}={list}", o.name)],
                ));
            }
        }
        for p in &parameters {
            for value in EXTREMES {
                settings.push((
                    "--param".into(),
                    &["paper", "bank", "bw"],
                    vec![format!("--param={p}={value}")],
                ));
            }
        }
        for (name, identifiers, setting) in settings {
            for identifier in identifiers {
                let mut args: Vec<String> = vec![command.into()];
                if name == "--step" {
                    // the one option of the scenarios alone: refused values fail before any work
                    args.extend(["--scenario".into(), "paper-exp1".into()]);
                } else {
                    args.extend([file.into(), data.clone()]);
                }
                if command == "simulate" && name != "--step" {
                    args.extend(["--source".into(), "measured".into()]);
                }
                args.extend(["--identifier".into(), identifier.to_string()]);
                args.extend(setting.iter().cloned());
                runs.push(args);
            }
        }
    }
    assert!(runs.len() > 500, "{}", runs.len());
    let start = Instant::now();
    // two workers: the runs are independent processes
    let failures: Vec<String> = std::thread::scope(|scope| {
        let halves: Vec<_> = runs
            .chunks(runs.len().div_ceil(2))
            .map(|chunk| {
                scope.spawn(move || {
                    chunk
                        .iter()
                        .filter_map(|args| {
                            complaint(&bounded(args)).map(|c| format!("{args:?}: {c}"))
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        halves.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    assert!(
        failures.is_empty(),
        "{} of {} runs:\n{}",
        failures.len(),
        runs.len(),
        failures.join("\n")
    );
    assert!(
        start.elapsed() < Duration::from_secs(60),
        "{:?}",
        start.elapsed()
    );
}

/// A step that would make a grid too large for memory is refused at once, and so is one longer
/// than the scenario (a run without a step).
#[test]
fn steps_without_a_sensible_grid_are_refused() {
    for (step, says) in [
        ("1e-9", "at most 1e7"),
        ("1e-300", "at most 1e7"),
        ("100", "longer than paper-exp1"),
        ("37", "longer than paper-exp1"),
    ] {
        let start = Instant::now();
        let o =
            bounded(&["simulate", "--scenario", "paper-exp1", "--step", step].map(String::from));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "--step {step}: {err}");
        assert!(err.contains(says), "--step {step}: {err}");
        assert!(o.stdout.is_empty(), "--step {step}");
        assert!(start.elapsed() < Duration::from_secs(5));
    }
    // experiment 2 runs experiment 1 first, on the same step: its grid is bounded too
    let o = bounded(&["simulate", "--scenario", "paper-exp2", "--step", "2e-6"].map(String::from));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("paper-exp1") && err.contains("at most 1e7"),
        "{err}"
    );
    // at the bound itself the grid is accepted (checked without running it: a refused sample
    // period stops the run before its first step)
    let o = bounded(
        &[
            "simulate",
            "--scenario",
            "broadband",
            "--step",
            "2e-6",
            "--sample-period",
            "1e-14",
        ]
        .map(String::from),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("identifier samples") && !err.contains("1e7 per run"),
        "{err}"
    );
}

/// An NRMSE over a window without a sample is no number: "n/a" and why, never "0.000 %".
#[test]
fn an_empty_error_window_is_not_a_perfect_fit() {
    let o = bounded(
        &[
            "simulate",
            "--scenario",
            "paper-exp1",
            "--step",
            "0.01",
            "--sample-period",
            "1000",
        ]
        .map(String::from),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(
        out.contains("force NRMSE over 6-36 s: n/a (no identifier sample"),
        "{out}"
    );
    // a file whose force is 0 throughout: nothing to normalise by
    let mut csv = String::from("time,x,xdot,v,F\n");
    for k in 0..=100 {
        csv.push_str(&format!("{},0.001,0.02,1,0\n", k as f64 * 1e-3));
    }
    let path = std::env::temp_dir().join(format!("mrdamper-zero-{}.csv", std::process::id()));
    std::fs::write(&path, csv).unwrap();
    let o = bounded(&[
        "identify".into(),
        "--data".into(),
        path.to_str().unwrap().into(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(
        out.contains(": n/a (the target force is 0 throughout)"),
        "{out}"
    );
    // identify from data that holds no sample identifies nothing: an error, no summary
    let o = bounded(&[
        "identify".into(),
        "--data".into(),
        path.to_str().unwrap().into(),
        "--sample-period".into(),
        "1e300".into(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("nothing identified") && o.stdout.is_empty(),
        "{err}"
    );
}

/// A sample period that would take hours (3.6e10 samples over experiment 1) is refused before
/// the run, naming --sample-period; the bound is per run, so the same period passes on a run
/// short enough.
#[test]
fn a_run_of_too_many_identifier_samples_is_refused() {
    for scenario in ["paper-exp1", "paper-exp2", "broadband"] {
        let o = bounded(
            &[
                "simulate",
                "--scenario",
                scenario,
                "--sample-period",
                "1e-9",
            ]
            .map(String::from),
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{scenario}: {err}");
        assert!(
            err.contains("--sample-period") && err.contains("at most 1e8 per run"),
            "{scenario}: {err}"
        );
        assert!(o.stdout.is_empty(), "{scenario}: nothing written");
    }
    // 2e-7 s over a 0.01 s file: 5e4 samples, accepted
    let mut csv = String::from("time,x,xdot,v\n");
    for k in 0..=10 {
        csv.push_str(&format!("{},0.001,0.02,1\n", k as f64 * 1e-3));
    }
    let path = std::env::temp_dir().join(format!("mrdamper-short-{}.csv", std::process::id()));
    std::fs::write(&path, csv).unwrap();
    let o = bounded(&[
        "simulate".into(),
        "--inputs".into(),
        path.to_str().unwrap().into(),
        "--sample-period".into(),
        "2e-7".into(),
        "--out".into(),
        "/dev/null".into(),
    ]);
    std::fs::remove_file(&path).ok();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
