//! Memory discipline of the C ABI, in both FMI versions: no heap allocation inside
//! `fmi2DoStep`/`fmi3DoStep` and the get/set calls of a communication step (`fmi2SetReal` +
//! `fmi2DoStep` + `fmi2GetReal`, `fmi3SetFloat64` + `fmi3DoStep` + `fmi3GetFloat64`, and the
//! other calls a master makes then), for both identifier models, with logging off and with
//! logging on for categories that the normal path does not trigger; and bounded memory over a
//! one-hour simulated run at 1 ms (no allocation at all after the first step, checked per
//! step; FMI 3.0 a tenth of it: the core is the same, the front-end's per-step path is what
//! differs, and the per-step tests cover it).
//!
//! A counting global allocator in this test binary sees every allocation of the FMU code (the
//! `mrdamper` rlib's exports, the same code as the cdylib), per thread.

#[path = "robustness_support/alloc.rs"]
mod alloc;
#[path = "robustness_support/api.rs"]
mod api;

use api::{instantiate, instantiate3, Api, Api3, Sink, OK, WARNING};
use fmi_sys::fmi2::*;
use mrdamper::fmi::description::{self, Causality, VarType, FMI3_VR_TIME, VARIABLES};
use std::f64::consts::PI;
use std::ffi::c_void;
use std::time::Instant;

#[global_allocator]
static ALLOCATOR: alloc::Counting = alloc::Counting;

fn vr(name: &str) -> u32 {
    description::by_name(name).unwrap().vr
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ver {
    Fmi2,
    Fmi3,
}

/// An instance of either version (`fmi2Component` and `fmi3Instance` are both `void*`).
#[derive(Clone, Copy)]
struct Fmu {
    ver: Ver,
    api: Api,
    api3: Api3,
    c: *mut c_void,
}

impl Fmu {
    fn free(self) {
        // SAFETY: a live instance, freed once (callers' duty).
        unsafe {
            match self.ver {
                Ver::Fmi2 => ffi!(self.api.free_instance)(self.c),
                Ver::Fmi3 => ffi!(self.api3.free_instance)(self.c),
            }
        }
    }
}

/// Everything a master does at a communication point, in fixed buffers.
struct Master {
    fmu: Fmu,
    in_vrs: [u32; 4],
    der_vrs: [u32; 2],
    der_order: [i32; 2],
    out_vrs: Vec<u32>,
    out: Vec<f64>,
    real_reads: Vec<u32>,
    real_values: Vec<f64>,
    int_vrs: [u32; 1],
    bool_vrs: [u32; 1],
    lambda: [u32; 1],
}

impl Master {
    fn new(fmu: Fmu) -> Self {
        let out_vrs: Vec<u32> = VARIABLES
            .iter()
            .filter(|v| v.ty == VarType::Real && v.causality == Causality::Output)
            .map(|v| v.vr)
            .collect();
        let mut real_reads: Vec<u32> = ["x", "xdot", "v", "F_measured", "lambda", "sample_period"]
            .iter()
            .map(|n| vr(n))
            .collect();
        if fmu.ver == Ver::Fmi3 {
            // FMI 3.0's independent variable (answered by the core's general path)
            real_reads.push(FMI3_VR_TIME);
        }
        Master {
            fmu,
            in_vrs: [vr("x"), vr("xdot"), vr("v"), vr("F_measured")],
            der_vrs: [vr("xdot"), vr("v")],
            der_order: [1, 1],
            out: vec![0.0; out_vrs.len()],
            out_vrs,
            real_values: vec![0.0; real_reads.len()],
            real_reads,
            int_vrs: [vr("identifier_source")],
            bool_vrs: [vr("identification_enabled")],
            lambda: [vr("lambda")],
        }
    }

    /// One communication point at `t` (experiment 1's inputs), then the step to `t + h`;
    /// returns the statuses that are not OK (and the results that are not as expected).
    fn step(&mut self, k: u64, t: f64, h: f64, all_calls: bool) -> u32 {
        match self.fmu.ver {
            Ver::Fmi2 => self.step2(k, t, h, all_calls),
            Ver::Fmi3 => self.step3(k, t, h, all_calls),
        }
    }

    fn step2(&mut self, k: u64, t: f64, h: f64, all_calls: bool) -> u32 {
        let api = self.fmu.api;
        let c = self.fmu.c;
        let w = 8.6 * PI;
        let x = 0.0115 * (w * t).sin();
        let xdot = 0.0115 * w * (w * t).cos();
        let v = (1.2 * PI * t).sin().abs();
        let inputs = [x, xdot, v, 0.8 * 1000.0 * xdot];
        let mut bad = 0;
        let mut check = |s: fmi2Status| {
            if s != OK {
                bad += 1;
            }
        };
        // SAFETY: a live instance; every array holds as many elements as passed.
        unsafe {
            check(ffi!(api.set_real)(
                c,
                self.in_vrs.as_ptr(),
                4,
                inputs.as_ptr(),
            ));
            if all_calls {
                let d = [-0.0115 * w * w * (w * t).sin(), 0.0];
                check(ffi!(api.set_real_input_derivatives)(
                    c,
                    self.der_vrs.as_ptr(),
                    2,
                    self.der_order.as_ptr(),
                    d.as_ptr(),
                ));
                // a tunable parameter, and a Boolean and an Integer read back
                let lambda = [if k % 2 == 0 { 0.999 } else { 0.9985 }];
                check(ffi!(api.set_real)(
                    c,
                    self.lambda.as_ptr(),
                    1,
                    lambda.as_ptr(),
                ));
                let on = [1];
                check(ffi!(api.set_boolean)(
                    c,
                    self.bool_vrs.as_ptr(),
                    1,
                    on.as_ptr(),
                ));
            }
            check(ffi!(api.do_step)(c, t, h, 1));
            check(ffi!(api.get_real)(
                c,
                self.out_vrs.as_ptr(),
                self.out_vrs.len(),
                self.out.as_mut_ptr(),
            ));
            if all_calls {
                check(ffi!(api.get_real)(
                    c,
                    self.real_reads.as_ptr(),
                    self.real_reads.len(),
                    self.real_values.as_mut_ptr(),
                ));
                let mut i = [0];
                check(ffi!(api.get_integer)(
                    c,
                    self.int_vrs.as_ptr(),
                    1,
                    i.as_mut_ptr(),
                ));
                let mut b = [0];
                check(ffi!(api.get_boolean)(
                    c,
                    self.bool_vrs.as_ptr(),
                    1,
                    b.as_mut_ptr(),
                ));
                let mut time = 0.0;
                check(ffi!(api.get_real_status)(
                    c,
                    fmi2StatusKind_fmi2LastSuccessfulTime,
                    &mut time,
                ));
                let mut terminated = 1;
                check(ffi!(api.get_boolean_status)(
                    c,
                    fmi2StatusKind_fmi2Terminated,
                    &mut terminated,
                ));
                if i[0] != 1
                    || b[0] != 1
                    || terminated != 0
                    || (time - (t + h)).abs() > 1e-9 * t.max(1.0)
                {
                    bad += 1;
                }
            }
        }
        bad
    }

    /// FMI 3.0: the same calls, but no input derivatives (none in FMI 3.0) and no status
    /// functions (time is read as value reference 999; fmi3DoStep reports lastSuccessfulTime).
    fn step3(&mut self, k: u64, t: f64, h: f64, all_calls: bool) -> u32 {
        let api = self.fmu.api3;
        let c = self.fmu.c;
        let w = 8.6 * PI;
        let x = 0.0115 * (w * t).sin();
        let xdot = 0.0115 * w * (w * t).cos();
        let v = (1.2 * PI * t).sin().abs();
        let inputs = [x, xdot, v, 0.8 * 1000.0 * xdot];
        let mut bad = 0;
        let mut check = |s: u32| {
            if s != OK {
                bad += 1;
            }
        };
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, 0.0);
        // SAFETY: a live instance; every array holds as many elements as passed.
        unsafe {
            check(ffi!(api.set_float64)(
                c,
                self.in_vrs.as_ptr(),
                4,
                inputs.as_ptr(),
                4,
            ));
            if all_calls {
                // a tunable parameter, and a Boolean and an Integer read back
                let lambda = [if k % 2 == 0 { 0.999 } else { 0.9985 }];
                check(ffi!(api.set_float64)(
                    c,
                    self.lambda.as_ptr(),
                    1,
                    lambda.as_ptr(),
                    1,
                ));
                let on = [true];
                check(ffi!(api.set_boolean)(
                    c,
                    self.bool_vrs.as_ptr(),
                    1,
                    on.as_ptr(),
                    1,
                ));
            }
            check(ffi!(api.do_step)(
                c,
                t,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            ));
            check(ffi!(api.get_float64)(
                c,
                self.out_vrs.as_ptr(),
                self.out_vrs.len(),
                self.out.as_mut_ptr(),
                self.out.len(),
            ));
            if all_calls {
                check(ffi!(api.get_float64)(
                    c,
                    self.real_reads.as_ptr(),
                    self.real_reads.len(),
                    self.real_values.as_mut_ptr(),
                    self.real_values.len(),
                ));
                let mut i = [0];
                check(ffi!(api.get_int32)(
                    c,
                    self.int_vrs.as_ptr(),
                    1,
                    i.as_mut_ptr(),
                    1,
                ));
                let mut b = [false];
                check(ffi!(api.get_boolean)(
                    c,
                    self.bool_vrs.as_ptr(),
                    1,
                    b.as_mut_ptr(),
                    1,
                ));
                let time = self.real_values[self.real_values.len() - 1];
                if i[0] != 1 || !b[0] || time != last {
                    bad += 1;
                }
            }
        }
        if event || terminate || early || (last - (t + h)).abs() > 1e-9 * t.max(1.0) {
            bad += 1;
        }
        bad
    }
}

fn running(ver: Ver, sink: &Sink, logging_on: bool) -> Fmu {
    running_with(ver, sink, logging_on, 1)
}

/// A running instance with `identifier_model` = `model` (1 = paper, 2 = the observer bank).
fn running_with(ver: Ver, sink: &Sink, logging_on: bool, model: i32) -> Fmu {
    let (api, api3) = (Api::linked(), Api3::linked());
    let model_vr = [vr("identifier_model")];
    // SAFETY: a live instance, one-element arrays.
    let c = unsafe {
        match ver {
            Ver::Fmi2 => {
                let c = instantiate(&api, "memory", sink, logging_on);
                assert_eq!(
                    ffi!(api.set_integer)(c, model_vr.as_ptr(), 1, [model].as_ptr()),
                    OK
                );
                assert_eq!(ffi!(api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), OK);
                assert_eq!(ffi!(api.enter_initialization_mode)(c), OK);
                assert_eq!(ffi!(api.exit_initialization_mode)(c), OK);
                c
            }
            Ver::Fmi3 => {
                let c = instantiate3(&api3, "memory", sink, logging_on);
                assert_eq!(
                    ffi!(api3.set_int32)(c, model_vr.as_ptr(), 1, [model].as_ptr(), 1),
                    OK
                );
                assert_eq!(
                    ffi!(api3.enter_initialization_mode)(c, false, 0.0, 0.0, false, 0.0),
                    OK
                );
                assert_eq!(ffi!(api3.exit_initialization_mode)(c), OK);
                c
            }
        }
    };
    Fmu { ver, api, api3, c }
}

/// Allocations made by this thread while `f` runs.
fn allocations_during(f: impl FnOnce()) -> u64 {
    let before = alloc::counts();
    f();
    alloc::counts().allocations - before.allocations
}

fn per_step_path_allocates_nothing(ver: Ver, logging_on: bool, untriggered_only: bool) {
    for model in [1, 2, 3] {
        per_step_path_allocates_nothing_with(ver, logging_on, untriggered_only, model, 1e-3);
    }
    // the Bouc-Wen bank in steps of 20 samples: more than wait for the plant, so the bank is
    // copied for the step's rollback (into room allocated when the run started)
    per_step_path_allocates_nothing_with(ver, logging_on, untriggered_only, 3, 0.02);
}

fn per_step_path_allocates_nothing_with(
    ver: Ver,
    logging_on: bool,
    untriggered_only: bool,
    model: i32,
    h: f64,
) {
    let sink = Sink::new("memory");
    let fmu = running_with(ver, &sink, logging_on, model);
    if untriggered_only {
        // logging on, but only for warnings and errors, which the normal path does not trigger
        let cats = [c"logEvents".as_ptr(), c"logCalls".as_ptr()];
        // SAFETY: a live instance and two NUL-terminated strings.
        let s = unsafe {
            match ver {
                Ver::Fmi2 => ffi!(fmu.api.set_debug_logging)(fmu.c, 0, 2, cats.as_ptr()),
                Ver::Fmi3 => ffi!(fmu.api3.set_debug_logging)(fmu.c, false, 2, cats.as_ptr()),
            }
        };
        assert_eq!(s, OK);
    }
    let mut master = Master::new(fmu);
    // the first step, outside the count: whatever the first call of a path may set up
    assert_eq!(master.step(0, 0.0, h, true), 0);
    let mut bad = 0;
    let n = if h > 1e-3 { 200 } else { 2000 };
    let allocations = allocations_during(|| {
        for k in 1..n {
            bad += master.step(k, k as f64 * h, h, true);
        }
    });
    assert_eq!(bad, 0, "{ver:?}: calls that did not return OK");
    assert_eq!(sink.errors.get(), 0);
    assert_eq!(
        allocations, 0,
        "{ver:?}: {allocations} heap allocations in {n} communication steps (logging on: \
         {logging_on}, identifier_model {model}, h = {h} s)"
    );
    fmu.free();
}

#[test]
fn no_allocation_in_a_communication_step_with_logging_off() {
    per_step_path_allocates_nothing(Ver::Fmi2, false, false);
}

#[test]
fn no_allocation_in_a_communication_step_with_untriggered_log_categories_on() {
    per_step_path_allocates_nothing(Ver::Fmi2, true, true);
}

#[test]
fn no_allocation_in_an_fmi3_communication_step_with_logging_off() {
    per_step_path_allocates_nothing(Ver::Fmi3, false, false);
}

#[test]
fn no_allocation_in_an_fmi3_communication_step_with_untriggered_log_categories_on() {
    per_step_path_allocates_nothing(Ver::Fmi3, true, true);
}

/// The counter sees the FMU's allocations through both front-ends (else the tests above would
/// prove nothing): a warning is formatted on the heap, and so is a new FMU state.
#[test]
fn the_counter_sees_the_fmus_allocations() {
    for ver in [Ver::Fmi2, Ver::Fmi3] {
        let sink = Sink::new("memory");
        let fmu = running(ver, &sink, true);
        let (api, api3, c) = (fmu.api, fmu.api3, fmu.c);
        let v = [vr("v")];
        let mut state: *mut c_void = std::ptr::null_mut();
        // SAFETY: a live instance, one-element arrays, a handle variable.
        unsafe {
            let n = allocations_during(|| {
                let s = match ver {
                    Ver::Fmi2 => ffi!(api.set_real)(c, v.as_ptr(), 1, [-1.0].as_ptr()),
                    Ver::Fmi3 => ffi!(api3.set_float64)(c, v.as_ptr(), 1, [-1.0].as_ptr(), 1),
                };
                assert_eq!(s, WARNING);
            });
            assert!(n > 0, "{ver:?}: a logged warning allocates its message");
            let n = allocations_during(|| {
                let s = match ver {
                    Ver::Fmi2 => ffi!(api.get_fmu_state)(c, &mut state),
                    Ver::Fmi3 => ffi!(api3.get_fmu_state)(c, &mut state),
                };
                assert_eq!(s, OK);
            });
            assert!(n > 0, "{ver:?}: an FMU state lives on the heap");
        }
        fmu.free();
    }
}

/// One hour of simulated time at 1 ms (3.6 million steps, experiment 1's inputs repeated; six
/// minutes with the observer bank and with the Bouc-Wen bank):
/// after the first step nothing is allocated, so the memory is bounded by what the instance
/// held after one step; the outputs stay finite. `MRDAMPER_LONG_RUN_SECONDS` shortens the
/// simulated time (scripts/sanitize does).
#[test]
fn one_simulated_hour_at_1_ms_allocates_nothing_after_the_first_step() {
    for model in [1, 2, 3] {
        long_run_allocates_nothing(Ver::Fmi2, model);
    }
}

/// The same through FMI 3.0, for a tenth of the time (six simulated minutes; 36 s with the
/// bank).
#[test]
fn six_simulated_minutes_through_fmi3_allocate_nothing_after_the_first_step() {
    for model in [1, 2, 3] {
        long_run_allocates_nothing(Ver::Fmi3, model);
    }
}

fn long_run_allocates_nothing(ver: Ver, model: i32) {
    let seconds: f64 = std::env::var("MRDAMPER_LONG_RUN_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3600.0);
    // the bank's step costs about 3 paper steps: a tenth of the time shows the same (nothing
    // allocated after the first step) in less than that
    let seconds = if model >= 2 { seconds / 10.0 } else { seconds };
    let seconds = if ver == Ver::Fmi3 {
        seconds / 10.0
    } else {
        seconds
    };
    let sink = Sink::new("memory");
    let before_instance = alloc::counts();
    let fmu = running_with(ver, &sink, false, model);
    let mut master = Master::new(fmu);
    let h = 1e-3;
    let steps = (seconds / h).round() as u64;
    assert_eq!(master.step(0, 0.0, h, false), 0);
    let held = alloc::counts().live_bytes - before_instance.live_bytes;
    let started = Instant::now();
    let mut bad = 0;
    let mut max_abs_f = 0.0f64;
    let allocations = allocations_during(|| {
        for k in 1..steps {
            // times as i·h, not accumulated, as a master does
            bad += master.step(k, k as f64 * h, h, k % 1000 == 0);
            max_abs_f = max_abs_f.max(master.out[0].abs());
            if !master.out.iter().all(|x| x.is_finite()) {
                bad += 1;
            }
        }
    });
    let elapsed = started.elapsed().as_secs_f64();
    fmu.free();
    drop(master);
    // before printing: the captured output is heap memory of this thread too
    let after_free = alloc::counts().live_bytes;
    println!(
        "{ver:?}, identifier_model {model}: {steps} steps ({seconds} s simulated) in {elapsed:.1} s, \
         {:.2} µs per communication step; instance + its master's buffers hold {held} bytes; \
         max |F| = {max_abs_f:.1} N",
        elapsed / steps as f64 * 1e6
    );
    assert_eq!(bad, 0);
    assert_eq!(
        allocations, 0,
        "allocations during the run: memory may grow"
    );
    assert!(max_abs_f > 100.0 && max_abs_f < 1e4, "{max_abs_f}");
    assert_eq!(
        after_free, before_instance.live_bytes,
        "{ver:?}: FreeInstance frees everything"
    );
}
