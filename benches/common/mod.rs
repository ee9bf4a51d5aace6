//! What both benchmarks share: experiment 1 on a time grid, the cases (a preset with one of the
//! two identifier models, [`Case`]), and the two ways of stepping it that are compared. (a)
//! [`RustRun`] calls the core's `Simulation::step` directly; (b) [`FmiRun`] does the same
//! through the exported FMI 2.0 C ABI of the cdylib (dlopen, fmi2SetReal + fmi2DoStep +
//! fmi2GetReal). One step of either = set x, ẋ, v; step; read F and the identifier's four
//! estimates ([`Case::outputs`]: θ̂1..4 of the paper's identifier, or the observer bank's
//! recovered yield force, post-yield damping, stiffness and force offset), and add them to a
//! checksum (which keeps the optimiser honest and lets `benches/step_report.rs` check that both
//! give the same numbers, bit for bit).
//!
//! `steps` is the part that is timed; `restart`, which starts the scenario again once it has
//! reached its end, is not.

use mrdamper::model::scenario::{paper_exp1, time_grid};
use mrdamper::model::{Config, IdentifierModel, Inputs, Preset, Simulation};
use std::ffi::{c_void, CString};

use fmi_sys::fmi2::*;

/// Simulated time of experiment 1, s: the whole scenario of the paper.
pub const DURATION: f64 = 36.0;

/// The communication steps, s, with the names criterion files them under
/// (`target/criterion/<case>/<function>/<name>/`).
pub const STEPS: [(f64, &str); 3] = [(1e-4, "0.1ms"), (1e-3, "1ms"), (1e-2, "10ms")];

/// One preset with one identifier model: a criterion group of benches/step.rs, a row of the
/// tables of docs/benchmarks.md.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Case {
    pub preset: Preset,
    pub model: IdentifierModel,
}

/// Every case: each preset with the paper's identifier and then with the observer bank, which
/// the bank/paper tables compare (so criterion measures the two of a preset one right after the
/// other).
pub const CASES: [Case; 4] = [
    Case::new(Preset::Alvarez2002, IdentifierModel::Paper),
    Case::new(Preset::Alvarez2002, IdentifierModel::Bank),
    Case::new(Preset::Spencer1997, IdentifierModel::Paper),
    Case::new(Preset::Spencer1997, IdentifierModel::Bank),
];

impl Case {
    pub const fn new(preset: Preset, model: IdentifierModel) -> Case {
        Case { preset, model }
    }

    /// The name of its criterion group and of its rows: the preset's name, with `-bank` for
    /// the observer bank (`spencer1997`, `spencer1997-bank`).
    pub fn name(self) -> String {
        match self.model {
            IdentifierModel::Paper => self.preset.name().to_string(),
            IdentifierModel::Bank | IdentifierModel::BoucWen => {
                format!("{}-{}", self.preset.name(), self.model.name())
            }
        }
    }

    /// The case of a name of [`Case::name`].
    pub fn from_name(name: &str) -> Option<Case> {
        CASES.into_iter().find(|c| c.name() == name)
    }

    /// The same preset with `model`.
    pub fn with_model(self, model: IdentifierModel) -> Case {
        Case { model, ..self }
    }

    /// The core's configuration: the preset's plant, the model, everything else the defaults.
    pub fn config(self) -> Config {
        Config {
            plant: self.preset.parameters(),
            identifier_model: self.model,
            ..Config::default()
        }
    }

    /// The outputs a step reads after F: the model's four estimates. The paper's identifier:
    /// θ̂1..4 (Eq. 7). The bank: its recovered quantities (docs/model.md §7; its θ̂1..20 "have no
    /// physical meaning", and its θ̂1..4 outputs stay at their start values), computed on
    /// demand by fmi2GetReal, as the Rust case computes them.
    pub fn outputs(self) -> [&'static str; 5] {
        match self.model {
            IdentifierModel::Paper => ["F", "theta1", "theta2", "theta3", "theta4"],
            IdentifierModel::Bank | IdentifierModel::BoucWen => [
                "F",
                "yield_force",
                "post_yield_damping",
                "stiffness_hat",
                "force_offset",
            ],
        }
    }
}

impl std::fmt::Display for Case {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

/// Criterion's settings in benches/step.rs (modest, so that scripts/bench stays within a few
/// minutes: 24 cases of about 4 s each), which benches/step_report.rs quotes.
pub const WARM_UP_SECONDS: u64 = 1;
pub const MEASUREMENT_SECONDS: u64 = 3;
pub const SAMPLES: usize = 25;

/// Criterion's function names of the two cases, (a) and (b).
pub const RUST_DIRECT: &str = "rust_direct";
pub const C_ABI: &str = "c_abi";

/// The paper's experiment 1 on a grid of communication points, inputs computed before timing.
pub struct Scenario {
    pub times: Vec<f64>,
    pub inputs: Vec<Inputs>,
}

impl Scenario {
    /// `duration` seconds (at least two steps) of experiment 1 with communication step `h`.
    pub fn exp1(duration: f64, h: f64) -> Scenario {
        let times = time_grid(duration.max(h * 2.0), h);
        let inputs = times.iter().map(|&t| paper_exp1::inputs(t)).collect();
        Scenario { times, inputs }
    }

    /// Communication steps from the first to the last point.
    pub fn steps(&self) -> usize {
        self.times.len() - 1
    }
}

/// Something that steps through a [`Scenario`]: the two cases of the benchmark.
pub trait Stepper {
    /// Takes up to `n` communication steps and stops early at the end of the scenario; returns
    /// how many it took (0 once it is at the end: call [`Stepper::restart`]).
    fn steps(&mut self, n: usize) -> usize;
    /// Back to the start of the scenario (a new simulation or FMU instance).
    fn restart(&mut self);
    /// The sum of F and the four estimates ([`Case::outputs`]) over every step taken since the
    /// last restart.
    fn checksum(&self) -> f64;
}

/// Steps the whole scenario from its start; returns the wall time per step in ns.
pub fn time_whole_run(run: &mut impl Stepper, scenario: &Scenario) -> f64 {
    run.restart();
    let start = std::time::Instant::now();
    let taken = run.steps(usize::MAX);
    let elapsed = start.elapsed().as_nanos() as f64;
    assert_eq!(taken, scenario.steps());
    elapsed / taken as f64
}

/// (a) The core, called directly from Rust.
pub struct RustRun<'s> {
    scenario: &'s Scenario,
    config: Config,
    pub sim: Simulation,
    k: usize,
    checksum: f64,
}

impl<'s> RustRun<'s> {
    pub fn new(config: Config, scenario: &'s Scenario) -> RustRun<'s> {
        RustRun {
            scenario,
            config,
            sim: Simulation::new(config, scenario.times[0], scenario.inputs[0]).unwrap(),
            k: 0,
            checksum: 0.0,
        }
    }
}

impl Stepper for RustRun<'_> {
    fn steps(&mut self, n: usize) -> usize {
        let (times, inputs) = (&self.scenario.times, &self.scenario.inputs);
        let start = self.k;
        let end = start.saturating_add(n).min(times.len() - 1);
        let mut checksum = self.checksum;
        let bank = self.config.identifier_model == IdentifierModel::Bank;
        for k in start..end {
            self.sim.set_inputs(inputs[k]).unwrap();
            self.sim.step(times[k + 1] - times[k]).unwrap();
            // What fmi2GetReal computes for these outputs, and nothing else (`outputs()` would
            // compute all of them), summed in the C-ABI case's order.
            let sim = &self.sim;
            let f = sim.force();
            checksum += if bank {
                let r = sim.recovered_sliding();
                f + r.yield_force + r.post_yield_damping + r.stiffness + r.force_offset
            } else {
                let theta = &sim.identifier().theta;
                f + theta[0] + theta[1] + theta[2] + theta[3]
            };
        }
        self.checksum = std::hint::black_box(checksum);
        self.k = end;
        end - start
    }

    fn restart(&mut self) {
        *self = RustRun::new(self.config, self.scenario);
    }

    fn checksum(&self) -> f64 {
        self.checksum
    }
}

/// The FMI functions the benchmark calls, resolved from the cdylib with dlsym.
pub struct Api {
    _handle: *mut c_void,
    instantiate: fmi2InstantiateTYPE,
    free_instance: fmi2FreeInstanceTYPE,
    setup_experiment: fmi2SetupExperimentTYPE,
    enter_initialization: fmi2EnterInitializationModeTYPE,
    exit_initialization: fmi2ExitInitializationModeTYPE,
    set_real: fmi2SetRealTYPE,
    set_integer: fmi2SetIntegerTYPE,
    get_real: fmi2GetRealTYPE,
    do_step: fmi2DoStepTYPE,
}

// SAFETY: the function pointers are plain code addresses of a library that stays loaded for
// the whole process (it is never dlclose'd); instances are never shared between threads.
unsafe impl Send for Api {}
unsafe impl Sync for Api {}

/// The FMU's binary as `packaging/build_fmu.py` builds it (the cdylib of packaging/cdylib, with
/// LTO), or `$MRDAMPER_FMU_BINARY`.
pub fn library_path() -> String {
    std::env::var("MRDAMPER_FMU_BINARY").unwrap_or_else(|_| {
        format!(
            "{}/target/release/libmrdamper_fmu.so",
            env!("CARGO_MANIFEST_DIR")
        )
    })
}

impl Api {
    pub fn load(path: &str) -> Api {
        let c_path = CString::new(path).unwrap();
        // SAFETY: dlopen with a NUL-terminated path; the result is checked for NULL.
        let handle = unsafe { libc::dlopen(c_path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        assert!(
            !handle.is_null(),
            "cannot dlopen {path} (build it: python3 packaging/build_fmu.py)"
        );
        macro_rules! sym {
            ($name:literal, $ty:ty) => {{
                let name = CString::new($name).unwrap();
                // SAFETY: dlsym on a live handle; a NULL result panics below. The symbol's
                // type is the standard's typedef, which the cdylib checks at compile time.
                let p = unsafe { libc::dlsym(handle, name.as_ptr()) };
                assert!(!p.is_null(), "{} not exported", $name);
                // SAFETY: a non-NULL code pointer of exactly this signature (see above).
                unsafe { std::mem::transmute::<*mut c_void, $ty>(p) }
            }};
        }
        Api {
            _handle: handle,
            instantiate: sym!("fmi2Instantiate", fmi2InstantiateTYPE),
            free_instance: sym!("fmi2FreeInstance", fmi2FreeInstanceTYPE),
            setup_experiment: sym!("fmi2SetupExperiment", fmi2SetupExperimentTYPE),
            enter_initialization: sym!(
                "fmi2EnterInitializationMode",
                fmi2EnterInitializationModeTYPE
            ),
            exit_initialization: sym!("fmi2ExitInitializationMode", fmi2ExitInitializationModeTYPE),
            set_real: sym!("fmi2SetReal", fmi2SetRealTYPE),
            set_integer: sym!("fmi2SetInteger", fmi2SetIntegerTYPE),
            get_real: sym!("fmi2GetReal", fmi2GetRealTYPE),
            do_step: sym!("fmi2DoStep", fmi2DoStepTYPE),
        }
    }
}

fn vr(name: &str) -> u32 {
    mrdamper::fmi::description::by_name(name)
        .unwrap_or_else(|| panic!("{name} is not in the model description"))
        .vr
}

/// (b) The same through the C ABI: an FMU instance of a case (its preset's parameters with
/// fmi2SetReal, `identifier_model` with fmi2SetInteger, before initialisation), initialised at
/// the scenario's start. One step = fmi2SetReal(x, ẋ, v) + fmi2DoStep + fmi2GetReal(F and the
/// four estimates of [`Case::outputs`]).
pub struct FmiRun<'a> {
    api: &'a Api,
    case: Case,
    scenario: &'a Scenario,
    component: fmi2Component,
    input_vrs: [u32; 3],
    output_vrs: [u32; 5],
    k: usize,
    checksum: f64,
}

impl<'a> FmiRun<'a> {
    pub fn new(api: &'a Api, case: Case, scenario: &'a Scenario) -> FmiRun<'a> {
        let mut run = FmiRun {
            api,
            case,
            scenario,
            component: std::ptr::null_mut(),
            input_vrs: [vr("x"), vr("xdot"), vr("v")],
            output_vrs: case.outputs().map(vr),
            k: 0,
            checksum: 0.0,
        };
        run.instantiate();
        run
    }

    fn instantiate(&mut self) {
        let api = self.api;
        let name = CString::new("bench").unwrap();
        let guid = CString::new(mrdamper::fmi::description::GUID).unwrap();
        let callbacks = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let parameters = self.case.preset.parameters();
        let parameter_vrs: Vec<u32> = mrdamper::PlantParameters::NAMES
            .iter()
            .map(|n| vr(n))
            .collect();
        let parameter_values: Vec<f64> = mrdamper::PlantParameters::NAMES
            .iter()
            .map(|n| parameters.get(n).unwrap())
            .collect();
        let first = self.scenario.inputs[0];
        let first = [first.x, first.xdot, first.v];
        // SAFETY: the calls follow the FMI 2.0 sequence with valid pointers and lengths; every
        // status is checked.
        unsafe {
            let c = (api.instantiate.unwrap())(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &callbacks,
                0,
                0,
            );
            assert!(!c.is_null(), "fmi2Instantiate failed");
            let ok =
                |status: fmi2Status, what: &str| assert_eq!(status, fmi2Status_fmi2OK, "{what}");
            ok(
                (api.setup_experiment.unwrap())(c, 0, 0.0, self.scenario.times[0], 0, 0.0),
                "setup",
            );
            ok(
                (api.set_real.unwrap())(
                    c,
                    parameter_vrs.as_ptr(),
                    parameter_vrs.len(),
                    parameter_values.as_ptr(),
                ),
                "parameters",
            );
            ok(
                (api.set_integer.unwrap())(
                    c,
                    [vr("identifier_model")].as_ptr(),
                    1,
                    [self.case.model.code()].as_ptr(),
                ),
                "identifier_model",
            );
            ok((api.enter_initialization.unwrap())(c), "enter init");
            ok(
                (api.set_real.unwrap())(c, self.input_vrs.as_ptr(), 3, first.as_ptr()),
                "inputs",
            );
            ok((api.exit_initialization.unwrap())(c), "exit init");
            self.component = c;
        }
    }

    fn free(&mut self) {
        if !self.component.is_null() {
            // SAFETY: a live instance of this library, freed once (the pointer is cleared).
            unsafe { (self.api.free_instance.unwrap())(self.component) };
            self.component = std::ptr::null_mut();
        }
    }
}

impl Drop for FmiRun<'_> {
    fn drop(&mut self) {
        self.free();
    }
}

impl Stepper for FmiRun<'_> {
    fn steps(&mut self, n: usize) -> usize {
        let (times, inputs) = (&self.scenario.times, &self.scenario.inputs);
        let start = self.k;
        let end = start.saturating_add(n).min(times.len() - 1);
        let c = self.component;
        let set_real = self.api.set_real.unwrap();
        let do_step = self.api.do_step.unwrap();
        let get_real = self.api.get_real.unwrap();
        let mut out = [0.0; 5];
        let mut checksum = self.checksum;
        for k in start..end {
            let values = [inputs[k].x, inputs[k].xdot, inputs[k].v];
            // SAFETY: a live, initialised instance; the value-reference and value arrays have
            // the lengths passed.
            let (s1, s2, s3) = unsafe {
                let s1 = set_real(c, self.input_vrs.as_ptr(), 3, values.as_ptr());
                let s2 = do_step(c, times[k], times[k + 1] - times[k], 1);
                let s3 = get_real(c, self.output_vrs.as_ptr(), 5, out.as_mut_ptr());
                (s1, s2, s3)
            };
            if s1 | s2 | s3 != fmi2Status_fmi2OK {
                panic!("step {k}: statuses {s1} {s2} {s3}");
            }
            checksum += out.iter().sum::<f64>();
        }
        self.checksum = std::hint::black_box(checksum);
        self.k = end;
        end - start
    }

    fn restart(&mut self) {
        self.free();
        self.instantiate();
        self.k = 0;
        self.checksum = 0.0;
    }

    fn checksum(&self) -> f64 {
        self.checksum
    }
}
