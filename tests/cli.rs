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
