//! The `mrdamper` reference CLI: scenarios, input files, identification, and its refusals.

use std::path::PathBuf;
use std::process::{Command, Output};

fn mrdamper(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mrdamper"))
        .args(args)
        .output()
        .expect("the CLI runs")
}

fn temp(name: &str, content: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mrdamper-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, content).unwrap();
    path
}

fn read_csv(path: &PathBuf) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn paper_exp1_writes_the_reference_csv_and_a_summary() {
    let out = std::env::temp_dir().join(format!("mrdamper-exp1-{}.csv", std::process::id()));
    let o = mrdamper(&[
        "simulate",
        "--scenario",
        "paper-exp1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = String::from_utf8(o.stdout).unwrap();
    assert!(
        summary.contains("theta_hat") && summary.contains("NRMSE over 6-36 s"),
        "{summary}"
    );
    let (header, rows) = read_csv(&out);
    // time, then the FMU's inputs and outputs in the model description's order
    use mrdamper::fmi::description::VARIABLES;
    use mrdamper::fmi::names::Causality;
    let expected: Vec<&str> = std::iter::once("time")
        .chain(
            [Causality::Input, Causality::Output]
                .iter()
                .flat_map(|c| VARIABLES.iter().filter(move |v| v.causality == *c))
                .map(|v| v.name),
        )
        .collect();
    assert_eq!(header, expected);
    assert_eq!(rows.len(), 36001);
    // The CSV is the library's run, number for number (shortest round-trip formatting).
    let (lib_rows, _) =
        mrdamper::model::scenario::run_paper_exp1(Default::default(), 1e-3).unwrap();
    let last = rows.last().unwrap();
    let lib_last = lib_rows.last().unwrap();
    assert_eq!(last[0], lib_last.time);
    assert_eq!(last[6], lib_last.outputs.f);
    assert_eq!(&last[9..13], &lib_last.outputs.theta);
}

#[test]
fn inputs_file_and_identify_agree_with_the_plant_run() {
    // A short irregular-step input file; identify from the plant's own force must reproduce
    // the θ̂ of the plant-sourced run (the targets are the same numbers at the same samples).
    let mut inputs = String::from("time,x,xdot,v\n");
    let mut data = String::from("time,x,xdot,v,F\n");
    let times: Vec<f64> = (0..=3000).map(|i| i as f64 * 1e-3).collect();
    for &t in &times {
        let i = mrdamper::model::scenario::paper_exp1::inputs(t);
        inputs += &format!("{t:?},{:?},{:?},{:?}\n", i.x, i.xdot, i.v);
    }
    let input_path = temp("inputs.csv", &inputs);
    let out = temp("out.csv", "");
    let o = mrdamper(&[
        "simulate",
        "--inputs",
        input_path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, rows) = read_csv(&out);
    for r in &rows {
        data += &format!("{:?},{:?},{:?},{:?},{:?}\n", r[0], r[1], r[2], r[3], r[6]);
    }
    let data_path = temp("data.csv", &data);
    let out2 = temp("out2.csv", "");
    let o = mrdamper(&[
        "identify",
        "--data",
        data_path.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, rows2) = read_csv(&out2);
    assert_eq!(rows.last().unwrap()[9..13], rows2.last().unwrap()[9..13]);
    assert_ne!(rows.last().unwrap()[9], 0.0);
}

#[test]
fn malformed_csv_is_refused_with_the_line_number() {
    let cases = [
        (
            "time,x,xdot\n0,0,0\n0.001,0,0\n",
            "line 1",
            "missing column `v`",
        ),
        (
            "time,x,xdot,v\n0,0,0,0\n0.001,zero,0,0\n",
            "line 3",
            "not a number",
        ),
        (
            "time,x,xdot,v\n0,0,0,0\n0.001,0,0,0\n0.001,0,0,0\n",
            "line 4",
            "does not increase",
        ),
        (
            "time,x,xdot,v\n0,0,0,0\n0.002,0,0,0\n0.001,0,0,0\n",
            "line 4",
            "does not increase",
        ),
    ];
    for (k, (content, line, what)) in cases.iter().enumerate() {
        let path = temp(&format!("bad{k}.csv"), content);
        let o = mrdamper(&["simulate", "--inputs", path.to_str().unwrap()]);
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(line) && err.contains(what), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn bad_options_are_refused_with_a_message() {
    for (args, what) in [
        (
            &["simulate", "--scenario", "paper-exp9"][..],
            "unknown scenario",
        ),
        (
            &["simulate", "--scenario", "paper-exp1", "--preset", "x"][..],
            "unknown preset",
        ),
        (
            &["simulate", "--scenario", "paper-exp1", "--lambda", "1.5"][..],
            "lambda",
        ),
        (
            &["simulate", "--scenario", "paper-exp1", "--param", "n=0.5"][..],
            "parameter n",
        ),
        (
            &["simulate", "--scenario", "paper-exp1", "--param", "q=1"][..],
            "unknown plant",
        ),
        (
            &["simulate", "--scenario", "paper-exp1", "--step", "0"][..],
            "--step",
        ),
        (&["frobnicate"][..], "unknown command"),
        // an input file has its own times: a step would be silently ignored
        (
            &["simulate", "--inputs", "x.csv", "--step", "0.01"][..],
            "--scenario only",
        ),
    ] {
        let o = mrdamper(args);
        assert!(!o.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(what), "{args:?}: {err}");
    }
}

/// Each command has its own help; an unknown command lists all three.
#[test]
fn help_per_command_and_unknown_commands() {
    for (command, says, not) in [
        ("simulate", "--scenario", "--data FILE"),
        ("identify", "--data", "--scenario NAME"),
        ("presets", "JSON", "--preset NAME"),
    ] {
        let o = mrdamper(&[command, "--help"]);
        assert!(o.status.success(), "{command}");
        let text = String::from_utf8(o.stdout).unwrap();
        assert!(text.starts_with(&format!("mrdamper {command}")), "{text}");
        assert!(
            text.contains(says) && !text.contains(not),
            "{command}: {text}"
        );
    }
    let o = mrdamper(&["simulat"]);
    assert!(!o.status.success());
    let e = String::from_utf8(o.stderr).unwrap();
    assert!(
        e.contains("simulate") && e.contains("identify") && e.contains("presets"),
        "{e}"
    );
}

/// A reader of stdout that goes away (`--out - | head`) ends the run quietly with status 0.
#[test]
fn a_closed_pipe_ends_the_run_quietly() {
    use std::io::Read;
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_mrdamper"))
        .args(["simulate", "--scenario", "paper-exp1", "--out", "-"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let mut first = [0u8; 64];
    stdout.read_exact(&mut first).unwrap();
    drop(stdout);
    let o = child.wait_with_output().unwrap();
    let e = String::from_utf8(o.stderr).unwrap();
    assert!(o.status.success(), "{:?}: {e}", o.status);
    assert!(!e.contains("Broken pipe") && !e.contains("error"), "{e}");
    assert!(first.starts_with(b"time,x,xdot,v"));
}

/// A negative voltage in an input file is taken as 0 with one warning (as the FMU does); a
/// semicolon-separated file is refused with a hint at the delimiter.
#[test]
fn negative_voltage_warns_once_and_semicolons_get_a_hint() {
    let mut csv = String::from("time,x,xdot,v\n");
    for k in 0..200 {
        let t = k as f64 * 1e-3;
        csv.push_str(&format!("{t},{},{},{}\n", 0.01 * t, 0.01, -0.5));
    }
    let path = temp("negative.csv", &csv);
    let o = mrdamper(&["simulate", "--inputs", path.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success());
    let e = String::from_utf8(o.stderr).unwrap();
    assert_eq!(e.matches("negative voltage").count(), 1, "{e}");
    assert!(e.contains("treated as 0"), "{e}");
    let path = temp("semicolon.csv", "time;x;xdot;v\n0;0;0;0\n0.001;0;0;0\n");
    let o = mrdamper(&["simulate", "--inputs", path.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = String::from_utf8(o.stderr).unwrap();
    assert!(e.contains("semicolon") && e.contains("line 1"), "{e}");
}

/// The directory of `temp`, for the tests that look for leftovers in it.
fn temp_dir() -> PathBuf {
    temp("anchor", "").parent().unwrap().to_path_buf()
}

fn leftovers(name: &str) -> Vec<String> {
    std::fs::read_dir(temp_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&format!("{name}.tmp")))
        .collect()
}

/// 0.1 s of a slow stroke at 1 V with a force column `force`, then `last` as the final line.
fn small_csv(force: &str, last: &str) -> String {
    let mut csv = format!("time,x,xdot,v,{force}\n");
    for k in 0..100 {
        let t = k as f64 * 1e-3;
        csv.push_str(&format!("{t},{},0.01,1,{}\n", 0.01 * t, 100.0 * t));
    }
    csv + last
}

/// A run that fails leaves an existing --out file as it was and no temporary beside it, whether
/// it fails before the run (a bad cell) or after it (nothing identified); a run that succeeds
/// replaces it. With --out -, a bad value on the last line is found before the first CSV line.
#[test]
fn a_failed_run_keeps_the_old_out_file() {
    let keep = temp("keep.csv", "the previous run\n");
    let bad_cell = temp("bad-cell.csv", &small_csv("F", "0.1,oops,0.01,1,10\n"));
    let mut dropouts = String::from("time,x,xdot,v,F\n");
    for k in 0..100 {
        dropouts.push_str(&format!("{},0.001,0.01,1,NaN\n", k as f64 * 1e-3));
    }
    let dropouts = temp("dropouts.csv", &dropouts);
    for (data, says) in [(&bad_cell, "line 102"), (&dropouts, "nothing identified")] {
        let o = mrdamper(&[
            "identify",
            "--data",
            data.to_str().unwrap(),
            "--out",
            keep.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains(says), "{err}");
        assert_eq!(
            std::fs::read_to_string(&keep).unwrap(),
            "the previous run\n"
        );
        assert!(
            leftovers("keep.csv").is_empty(),
            "{:?}",
            leftovers("keep.csv")
        );
    }
    let good = temp("good.csv", &small_csv("F", ""));
    let o = mrdamper(&[
        "identify",
        "--data",
        good.to_str().unwrap(),
        "--out",
        keep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = read_csv(&keep);
    assert_eq!(header[0], "time");
    assert_eq!(rows.len(), 100);
    assert!(leftovers("keep.csv").is_empty());
    // the model's range (±1e12) is checked for every row before stdout gets a byte
    let far = temp("far.csv", &small_csv("F_measured", "0.1,2e12,0.01,1,10\n"));
    let o = mrdamper(&["simulate", "--inputs", far.to_str().unwrap(), "--out", "-"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("line 102") && err.contains("2e12"), "{err}");
    assert!(
        o.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
}

/// Excel's "CSV UTF-8" starts with a byte-order mark: the file reads as without one.
#[test]
fn a_byte_order_mark_is_accepted() {
    let plain = small_csv("F_measured", "");
    let with_bom = temp("bom.csv", &format!("\u{feff}{plain}"));
    let plain = temp("plain.csv", &plain);
    let (out_bom, out_plain) = (temp("bom-out.csv", ""), temp("plain-out.csv", ""));
    for (input, out) in [(&with_bom, &out_bom), (&plain, &out_plain)] {
        let o = mrdamper(&[
            "simulate",
            "--inputs",
            input.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(read_csv(&out_bom).1, read_csv(&out_plain).1);
}

/// identify reports the fit, not the plant it does not need; --freeze says that the estimate
/// is its start value (θ̂ = --theta-start, σ1 = θ4 − σ2 by Eq. 17a) and an undefined ratio of
/// Eq. (17) is no number.
#[test]
fn summaries_say_only_what_belongs_to_the_command() {
    let data = temp("fit.csv", &small_csv("F", ""));
    let o = mrdamper(&["identify", "--data", data.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(out.contains("force NRMSE over 0-0.099 s:"), "{out}");
    assert!(!out.contains("plant integrator"), "{out}");
    assert!(!out.contains("identification off"), "{out}");
    let inputs = temp("fit-inputs.csv", &small_csv("F_measured", ""));
    let o = mrdamper(&["simulate", "--inputs", inputs.to_str().unwrap()]);
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(out.contains("plant integrator (rosenbrock4)"), "{out}");

    let o = mrdamper(&[
        "identify",
        "--data",
        data.to_str().unwrap(),
        "--freeze",
        "--theta-start",
        "1,2,3,4",
    ]);
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(
        out.contains("identification off") && out.contains("start value"),
        "{out}"
    );
    assert!(
        out.contains("theta_hat = [1.000000e0, 2.000000e0, 3.000000e0, 4.000000e0]"),
        "{out}"
    );
    assert!(out.contains("sigma1 = -2.056000e3 N s/m"), "{out}");
    // a0 = θ2/(θ1·σ1), a1 = θ3/θ2: both defined here
    assert!(
        out.contains(&format!("a0 = {:.6e} V/N", 2.0 / (1.0 * -2056.0))),
        "{out}"
    );
    let o = mrdamper(&["identify", "--data", data.to_str().unwrap(), "--freeze"]);
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(
        out.contains("a0 = n/a") && out.contains("a1 = n/a"),
        "{out}"
    );
}

/// Values far out of range are named in exponent form, with the line or the option they came
/// from; an infinite force is a dropout, as the help says of any non-finite F.
#[test]
fn errors_name_extreme_values_in_exponent_form() {
    let far = temp("huge.csv", &small_csv("F", "0.1,1e300,0.01,1,10\n"));
    let o = mrdamper(&["identify", "--data", far.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        err.contains("line 102") && err.contains("x = 1e300"),
        "{err}"
    );
    assert!(err.len() < 300, "{err}");
    let o = mrdamper(&["simulate", "--scenario", "paper-exp1", "--sigma2", "-1e300"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("sigma2 = -1e300") && err.contains("--sigma2"),
        "{err}"
    );
    assert!(err.len() < 200, "{err}");
    let mut lines: Vec<String> = small_csv("F", "").lines().map(String::from).collect();
    lines[50] = "0.049,0.00049,0.01,1,inf".into();
    let dropout = temp("inf.csv", &(lines.join("\n") + "\n"));
    let o = mrdamper(&["identify", "--data", dropout.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8(o.stdout)
        .unwrap()
        .contains("1 samples skipped"));
}

/// The per-voltage NRMSE of experiment 2 is the library's `paper_exp2_nrmse` of the same run.
#[test]
fn paper_exp2_nrmse_is_the_librarys() {
    use mrdamper::model::scenario;
    let o = mrdamper(&["simulate", "--scenario", "paper-exp2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8(o.stdout).unwrap();
    let config = mrdamper::model::Config::default();
    let (exp1, _) = scenario::run_paper_exp1(config, 1e-3).unwrap();
    let theta = exp1.last().unwrap().outputs.theta;
    let (rows, _) = scenario::run_paper_exp2(config, theta, 1e-3).unwrap();
    let nrmse = scenario::paper_exp2_nrmse(&rows, config.identifier.sample_period);
    for (v, e) in scenario::paper_exp2::VOLTAGES.iter().zip(nrmse) {
        let line = format!("force NRMSE at {v} V: {:.3} %", 100.0 * e);
        assert!(out.contains(&line), "{line}\n{out}");
    }
    assert!(out.contains("paper-exp2 holds the estimate"), "{out}");
}

fn repository() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The README's `--inputs` and `identify --data` lines run as written, from the repository's
/// root, with the sample files of examples/data.
#[test]
fn readme_input_file_lines_run_as_written() {
    let readme = std::fs::read_to_string(repository().join("README.md")).unwrap();
    let lines: Vec<&str> = readme
        .lines()
        .filter(|l| l.starts_with("target/release/mrdamper "))
        .filter(|l| l.contains(" --inputs ") || l.contains("identify --data "))
        .collect();
    assert!(lines.iter().any(|l| l.contains(" --inputs ")), "{lines:?}");
    assert!(
        lines.iter().any(|l| l.contains("identify --data ")),
        "{lines:?}"
    );
    for line in lines {
        let command = line.split(" #").next().unwrap();
        let args: Vec<&str> = command.split_whitespace().skip(1).collect();
        let o = Command::new(env!("CARGO_BIN_EXE_mrdamper"))
            .args(&args)
            .current_dir(repository())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "README: {line}\n{err}");
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(out.contains("force NRMSE over "), "README: {line}\n{out}");
    }
}

/// examples/data/README.md's commands make the sample files, byte for byte.
#[test]
fn sample_files_are_what_their_readme_makes() {
    let data = repository().join("examples/data");
    let readme = std::fs::read_to_string(data.join("README.md")).unwrap();
    let dir = temp_dir().join("sample-data");
    std::fs::create_dir_all(&dir).unwrap();
    let commands: Vec<&str> = readme
        .lines()
        .filter(|l| l.starts_with("target/release/mrdamper "))
        .collect();
    assert_eq!(commands.len(), 2, "{readme}");
    for line in commands {
        let line = line
            .replacen("target/release/mrdamper", env!("CARGO_BIN_EXE_mrdamper"), 1)
            .replace("> examples/data/", &format!("> {}/", dir.display()));
        let o = Command::new("sh").args(["-c", &line]).output().unwrap();
        assert!(
            o.status.success(),
            "{line}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    for name in ["run.csv", "lab.csv"] {
        let shipped = std::fs::read(data.join(name)).unwrap();
        assert!(shipped.len() < 200_000, "{name}: {} bytes", shipped.len());
        assert!(
            shipped == std::fs::read(dir.join(name)).unwrap(),
            "{name} is not what examples/data/README.md makes"
        );
    }
}
