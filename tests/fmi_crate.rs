//! The packaged FMU (`target/fmu/MRDamper.fmu`) loaded with the `fmi` crate, as a Rust importer
//! would: the paper's experiment 1 through the C ABI must reproduce the Rust reference
//! (`scenario::run_paper_exp1`) to 1e-12, and the binary must export the FMI functions only.
//!
//! The FMU is (re)built with `packaging/build_fmu.py` when it is missing or older than the
//! sources.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::{FmiImport, FmiStatus};
use mrdamper::fmi::description::{self, Start, VarType, VR_V, VR_X, VR_XDOT};
use mrdamper::fmi::names::EXPORTED_FUNCTIONS;
use mrdamper::model::scenario::{self, paper_exp1};
use mrdamper::model::{Config, Outputs};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::SystemTime;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn newest_mtime(path: &Path, newest: &mut SystemTime) {
    let Ok(meta) = std::fs::metadata(path) else {
        return;
    };
    if meta.is_dir() {
        for entry in std::fs::read_dir(path).into_iter().flatten().flatten() {
            newest_mtime(&entry.path(), newest);
        }
    } else if let Ok(m) = meta.modified() {
        *newest = (*newest).max(m);
    }
}

/// The packaged FMU, built (once per test process) if missing or stale.
fn fmu() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| {
        let root = Path::new(ROOT);
        let target = std::env::var_os("CARGO_TARGET_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| root.join("target"));
        let fmu = target.join("fmu").join("MRDamper.fmu");
        let mut sources = SystemTime::UNIX_EPOCH;
        for p in [
            "src",
            "build.rs",
            "modeldesc",
            "Cargo.toml",
            "Cargo.lock",
            "modelDescription",
            "packaging",
        ] {
            newest_mtime(&root.join(p), &mut sources);
        }
        let fresh = std::fs::metadata(&fmu)
            .and_then(|m| m.modified())
            .is_ok_and(|built| built >= sources);
        if !fresh {
            let status = Command::new("python3")
                .arg(root.join("packaging").join("build_fmu.py"))
                .current_dir(root)
                .status()
                .expect("python3 runs packaging/build_fmu.py");
            assert!(status.success(), "packaging/build_fmu.py failed");
        }
        assert!(fmu.is_file(), "{} is missing", fmu.display());
        fmu
    })
}

/// The Real outputs (`bw_selected`, the one Integer output, is read with get_integer where a
/// test needs it).
fn all_outputs() -> Vec<(&'static str, u32)> {
    description::OUTPUTS
        .iter()
        .map(|u| &description::VARIABLES[u.position])
        .filter(|v| v.ty == description::VarType::Real)
        .map(|v| (v.name, v.vr))
        .collect()
}

fn reference_value(o: &Outputs, name: &str) -> f64 {
    o.get(name)
        .unwrap_or_else(|| panic!("unknown output {name}"))
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300)
}

/// The FMI 3.0 FMU, built with the FMI 2.0 one (same binary).
fn fmu3() -> PathBuf {
    let fmu3 = fmu().with_file_name("MRDamper-fmi3.fmu");
    assert!(fmu3.is_file(), "{} is missing", fmu3.display());
    fmu3
}

/// The FMI 3.0 FMU through the `fmi` crate's FMI 3.0 importer: experiment 1 gives the FMI 2.0
/// FMU's numbers bit for bit (both through the C ABI, every output every 500 steps and at the
/// end), and `time` is the independent variable.
#[test]
fn paper_experiment_1_through_the_fmi3_fmu_equals_the_fmi2_fmu() {
    use fmi::fmi3::import::Fmi3Import;
    use fmi::fmi3::{CoSimulation as _, Common as _, Fmi3Model as _, GetSet as _};
    let step = 1e-3;
    let times = scenario::time_grid(paper_exp1::DURATION, step);
    let outputs = all_outputs();
    let vrs: Vec<u32> = outputs.iter().map(|(_, vr)| *vr).collect();
    let input_vrs = [VR_X, VR_XDOT, VR_V];

    let import2: Fmi2Import = fmi::import::from_path(fmu()).expect("the FMI 2.0 FMU loads");
    let mut two = import2.instantiate_cs("exp1-fmi2", false, false).unwrap();
    two.setup_experiment(None, times[0], None).unwrap();
    two.enter_initialization_mode().unwrap();

    // fmi-schema 0.8 (the fmi crate's parser) refuses two things of the FMI 3.0 XSD that our
    // (XSD-valid, fmpy-validated) description uses: BaseUnit's exponents of ampere and kelvin,
    // which it spells `a` and `k` (the XSD: `A`, `K`), and the `unit` and `displayUnit`
    // attributes of Float64, which it does not know. The test loads a copy whose model
    // description is reduced to what it reads; the binary is the packaged one, byte for byte.
    let dir = std::env::temp_dir().join(format!("mrdamper-fmi3-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let patched = dir.join("MRDamper-fmi3.fmu");
    let status = Command::new("python3")
        .arg("-c")
        .arg(
            "import re, sys, zipfile\n\
             src, dst = sys.argv[1], sys.argv[2]\n\
             with zipfile.ZipFile(src) as a, zipfile.ZipFile(dst, 'w') as b:\n\
             \x20   for i in a.infolist():\n\
             \x20       d = a.read(i)\n\
             \x20       if i.filename == 'modelDescription.xml':\n\
             \x20           d = d.replace(b' A=\"', b' a=\"').replace(b' K=\"', b' k=\"')\n\
             \x20           d = re.sub(rb' (display)?[uU]nit=\"[^\"]*\"', b'', d)\n\
             \x20       b.writestr(i, d)\n",
        )
        .arg(fmu3())
        .arg(&patched)
        .status()
        .expect("python3 runs");
    assert!(status.success());
    let import3: Fmi3Import = fmi::import::from_path(&patched).expect("the FMI 3.0 FMU loads");
    assert_eq!(
        import3.model_description().instantiation_token,
        description::GUID
    );
    let mut three = import3
        .instantiate_cs("exp1-fmi3", false, false, false, false, &[])
        .expect("fmi3InstantiateCoSimulation");
    three
        .enter_initialization_mode(None, times[0], None)
        .unwrap();

    let inputs = |t: f64| {
        let i = paper_exp1::inputs(t);
        [i.x, i.xdot, i.v]
    };
    two.set_real(&input_vrs, &inputs(times[0])).unwrap();
    three.set_float64(&input_vrs, &inputs(times[0])).unwrap();
    two.exit_initialization_mode().unwrap();
    three.exit_initialization_mode().unwrap();

    let mut values2 = vec![0.0_f64; vrs.len()];
    let mut values3 = vec![0.0_f64; vrs.len()];
    let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
    for (i, &t) in times.iter().enumerate() {
        two.set_real(&input_vrs, &inputs(t)).unwrap();
        three.set_float64(&input_vrs, &inputs(t)).unwrap();
        if i % 500 == 0 || i + 1 == times.len() {
            two.get_real(&vrs, &mut values2).unwrap();
            three.get_float64(&vrs, &mut values3).unwrap();
            for (((name, _), a), b) in outputs.iter().zip(&values2).zip(&values3) {
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "t = {t}: {name} = {a} (FMI 2.0), {b} (FMI 3.0)"
                );
            }
            let mut time = [f64::NAN];
            three
                .get_float64(&[description::FMI3_VR_TIME], &mut time)
                .unwrap();
            assert_eq!(time[0], t, "time");
        }
        if let Some(&next) = times.get(i + 1) {
            two.do_step(t, next - t, true).unwrap();
            three
                .do_step(
                    t,
                    next - t,
                    true,
                    &mut event,
                    &mut terminate,
                    &mut early,
                    &mut last,
                )
                .unwrap();
            assert!(!event && !terminate && !early, "no events, no early return");
            assert_eq!(last, next, "lastSuccessfulTime");
        }
    }
    assert!(values3.iter().any(|x| *x != 0.0));
    three.terminate().unwrap();
    two.terminate().unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn paper_experiment_1_through_the_fmu_equals_the_rust_reference() {
    let step = 1e-3;
    // The FMU's parameters start at the Rust defaults (checked by the unit test
    // `start_values_equal_rust_defaults`); the tolerance is taken from the model description
    // so that this test measures the FMI layer alone.
    let mut config = Config::default();
    if let Some(Start::Real(t)) = description::by_name("tolerance").and_then(|v| v.start) {
        config.tolerance = t;
    }
    let (rows, reference) = scenario::run_paper_exp1(config, step).unwrap();
    let times = scenario::time_grid(paper_exp1::DURATION, step);
    assert_eq!(rows.len(), times.len());

    let import: Fmi2Import = fmi::import::from_path(fmu()).expect("the FMU loads");
    assert_eq!(import.model_description().guid, description::GUID);
    let mut inst = import
        .instantiate_cs("exp1", false, false)
        .expect("fmi2Instantiate");
    inst.setup_experiment(None, times[0], None).unwrap();
    inst.enter_initialization_mode().unwrap();
    let input_vrs = [VR_X, VR_XDOT, VR_V];
    let set = |inst: &mut fmi::fmi2::instance::InstanceCS, t: f64| {
        let i = paper_exp1::inputs(t);
        inst.set_real(&input_vrs, &[i.x, i.xdot, i.v]).unwrap();
    };
    set(&mut inst, times[0]);
    inst.exit_initialization_mode().unwrap();

    let outputs = all_outputs();
    let vrs: Vec<u32> = outputs.iter().map(|(_, vr)| *vr).collect();
    let mut values = vec![0.0; vrs.len()];
    for (i, &t) in times.iter().enumerate() {
        // same call order as scenario::run: set the inputs, read the outputs, step
        set(&mut inst, t);
        inst.get_real(&vrs, &mut values).unwrap();
        if i % 1000 == 0 || i + 1 == times.len() {
            for ((name, _), &x) in outputs.iter().zip(&values) {
                let r = reference_value(&rows[i].outputs, name);
                assert!(
                    close(x, r),
                    "t = {t}: {name} = {x} through the FMU, {r} in Rust"
                );
            }
        }
        if let Some(&next) = times.get(i + 1) {
            inst.do_step(t, next - t, true).unwrap();
        }
    }
    // the final θ̂ and force
    let last = reference.outputs();
    for ((name, _), &x) in outputs.iter().zip(&values) {
        assert!(close(x, reference_value(&last, name)), "{name} at the end");
    }
    assert!(last.theta.iter().all(|t| *t != 0.0), "the identifier ran");
    assert_eq!(inst.last_successful_time().unwrap(), paper_exp1::DURATION);
    inst.terminate().unwrap();
}

#[test]
fn fmu_state_round_trip_through_the_fmi_crate() {
    let import: Fmi2Import = fmi::import::from_path(fmu()).unwrap();
    let mut inst = import.instantiate_cs("state", false, false).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    let h = 1e-3;
    let drive = |inst: &mut fmi::fmi2::instance::InstanceCS, k: usize| {
        let t = k as f64 * h;
        let i = paper_exp1::inputs(t);
        inst.set_real(&[VR_X, VR_XDOT, VR_V], &[i.x, i.xdot, i.v])
            .unwrap();
        inst.do_step(t, h, false).unwrap();
    };
    for k in 0..200 {
        drive(&mut inst, k);
    }
    let state = inst.get_fmu_state().unwrap();
    let blob = inst.serialize_fmu_state(&state).unwrap();
    let outputs = all_outputs();
    let vrs: Vec<u32> = outputs.iter().map(|(_, vr)| *vr).collect();
    let run_on = |inst: &mut fmi::fmi2::instance::InstanceCS| {
        for k in 200..400 {
            drive(inst, k);
        }
        let mut v = vec![0.0; vrs.len()];
        inst.get_real(&vrs, &mut v).unwrap();
        v
    };
    let first = run_on(&mut inst);
    assert!(inst.set_fmu_state(&state).ok().is_ok());
    assert_eq!(
        run_on(&mut inst),
        first,
        "rollback reproduces the continuation"
    );
    // a fresh instance from the serialized state
    let mut other = import.instantiate_cs("restored", false, false).unwrap();
    let restored = other.deserialize_fmu_state(&blob).unwrap();
    assert!(other.set_fmu_state(&restored).ok().is_ok());
    assert_eq!(
        run_on(&mut other),
        first,
        "deserialized state continues bit for bit"
    );
    let mut corrupted = blob.clone();
    corrupted[blob.len() / 3] ^= 0x10;
    assert!(other.deserialize_fmu_state(&corrupted).is_err());
    assert!(other
        .deserialize_fmu_state(&blob[..blob.len() - 1])
        .is_err());
}

#[test]
fn the_binary_exports_exactly_the_fmi_functions() {
    if !cfg!(target_os = "linux") {
        return;
    }
    let dir = std::env::temp_dir().join(format!("mrdamper-nm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let so = dir.join("MRDamper.so");
    let status = Command::new("python3")
        .args([
            "-c",
            "import sys, zipfile; open(sys.argv[2], 'wb').write(zipfile.ZipFile(sys.argv[1]).read('binaries/linux64/MRDamper.so'))",
        ])
        .arg(fmu())
        .arg(&so)
        .status()
        .unwrap();
    assert!(status.success());
    let Ok(out) = Command::new("nm")
        .args(["-D", "--defined-only", "--format=posix"])
        .arg(&so)
        .output()
    else {
        eprintln!("nm not available: export check skipped");
        return;
    };
    let _ = std::fs::remove_dir_all(&dir);
    assert!(out.status.success());
    let exported: BTreeSet<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(str::to_owned))
        .collect();
    let expected: BTreeSet<String> = EXPORTED_FUNCTIONS.iter().map(|s| s.to_string()).collect();
    assert_eq!(exported, expected);
    // 34 FMI 2.0 functions and the 75 of fmi3Functions.h
    assert_eq!(expected.len(), 34 + 75);
    // every value reference used above is a Real
    assert!(description::variable(VarType::Real, VR_X).is_some());
}

/// The export lists of the other platforms come from the same 109 names as the Linux version
/// script (built by the release workflow, which checks the exports there; not run here).
#[test]
fn windows_and_macos_export_lists_hold_exactly_the_fmi_functions() {
    use mrdamper::fmi::names::{
        macos_exported_symbols, windows_module_definition, EXPORTED_FUNCTIONS,
    };
    let def = windows_module_definition("mrdamper_fmu");
    let mut lines = def.lines();
    assert_eq!(lines.next(), Some("LIBRARY mrdamper_fmu"));
    assert_eq!(lines.next(), Some("EXPORTS"));
    let listed: Vec<&str> = lines.map(str::trim).collect();
    assert_eq!(listed, EXPORTED_FUNCTIONS);
    let mac: Vec<String> = macos_exported_symbols().lines().map(String::from).collect();
    let expected: Vec<String> = EXPORTED_FUNCTIONS.iter().map(|f| format!("_{f}")).collect();
    assert_eq!(mac, expected);
    let dir = std::env::temp_dir().join(format!("mrdamper-exports-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (os, env, needle) in [
        ("linux", "gnu", "--version-script="),
        ("macos", "", "-exported_symbols_list,"),
        ("windows", "msvc", "/DEF:"),
        ("windows", "gnu", "exports.def"),
    ] {
        let arg = mrdamper::fmi::names::export_link_args(os, env, &dir, "mrdamper_fmu")
            .unwrap()
            .unwrap();
        assert!(arg.contains(needle), "{os}/{env}: {arg}");
    }
    assert!(
        mrdamper::fmi::names::export_link_args("plan9", "", &dir, "x")
            .unwrap()
            .is_none()
    );
}
