//! Threads: many instances stepped concurrently give bit-identical results to
//! the same instances stepped one after the other, so instances share no hidden state. Eight
//! instances with different parameters, inputs and call patterns (input derivatives, a tuned
//! λ, the measured-force identifier source, an FMU-state rollback, a serialization round trip)
//! run experiment 1's kind of inputs for 5 s at 1 ms; every output of every step is compared bit
//! for bit with a sequential reference, under three schedules, four times: one thread per
//! instance started together; two threads interleaving four instances each step by step; and
//! instances created on the main thread, run half-way on some threads and finished on others.
//! The same with eight FMI 3.0 instances, and with FMI 2.0 and FMI 3.0 instances side by side
//! (two rounds each, of half the simulated time); and the FMI 3.0 instances whose scenario sets
//! no input derivatives (FMI 3.0 has none) give bit for bit the outputs of the FMI 2.0 ones.
//! `scripts/sanitize` runs this under ThreadSanitizer (`MRDAMPER_THREADS_SECONDS` shortens it).

#[path = "robustness_support/api.rs"]
mod api;

use api::{instantiate, instantiate3, Api, Api3, Sink, OK, WARNING};
use fmi_sys::fmi2::*;
use mrdamper::fmi::description::{self, Causality, VarType, VARIABLES};
use std::f64::consts::PI;
use std::ffi::c_void;
use std::ptr;
use std::sync::Barrier;

const INSTANCES: usize = 8;
const H: f64 = 1e-3;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ver {
    Fmi2,
    Fmi3,
}

/// The versions of the eight instances.
type Population = [Ver; INSTANCES];
const ALL_FMI2: Population = [Ver::Fmi2; INSTANCES];
const ALL_FMI3: Population = [Ver::Fmi3; INSTANCES];
/// Even instances FMI 2.0, odd ones FMI 3.0 (every scenario feature is in both halves).
const MIXED: Population = [
    Ver::Fmi2,
    Ver::Fmi3,
    Ver::Fmi2,
    Ver::Fmi3,
    Ver::Fmi2,
    Ver::Fmi3,
    Ver::Fmi2,
    Ver::Fmi3,
];

fn vr(name: &str) -> u32 {
    description::by_name(name).unwrap().vr
}

/// The identifier model of instance k, where it is not the paper's: the observer bank on
/// instance 5 and the Bouc-Wen bank on instance 7 (odd: compared across FMI versions too; 7 also
/// fits the measured force).
fn identifier_model(k: usize) -> Option<i32> {
    match k {
        5 => Some(2),
        7 => Some(3),
        _ => None,
    }
}

fn steps() -> usize {
    let seconds: f64 = std::env::var("MRDAMPER_THREADS_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5.0);
    (seconds / H).round() as usize
}

/// One instance and its scenario; records every output of every step.
struct Runner {
    ver: Ver,
    api: Api,
    api3: Api3,
    /// `fmi2Component` or `fmi3Instance` (both `void*`).
    c: *mut c_void,
    _sink: Box<Sink>,
    k: usize,
    i: usize,
    n: usize,
    out_vrs: Vec<u32>,
    out: Vec<f64>,
    trajectory: Vec<u64>,
}

// SAFETY: an FMI instance may be used from any thread as long as no two threads use it at the
// same time (FMI 2.0 §2.1.4); a Runner is owned by exactly one thread at a time, and its sink
// is only touched by the FMU during calls made by that thread.
unsafe impl Send for Runner {}

impl Runner {
    fn new(k: usize, n: usize, ver: Ver) -> Runner {
        match ver {
            Ver::Fmi2 => Self::new2(k, n),
            Ver::Fmi3 => Self::new3(k, n),
        }
    }

    fn out_vrs() -> Vec<u32> {
        VARIABLES
            .iter()
            .filter(|v| v.ty == VarType::Real && v.causality == Causality::Output)
            .map(|v| v.vr)
            .collect()
    }

    fn new2(k: usize, n: usize) -> Runner {
        let api = Api::linked();
        let sink = Box::new(Sink::new("thread"));
        let c = instantiate(&api, "thread", &sink, k % 5 == 0);
        let out_vrs = Self::out_vrs();
        // SAFETY: a live instance; one-element arrays.
        unsafe {
            let c0a = [vr("c0a")];
            let scale = 1.0 + 0.02 * k as f64;
            let mut x = 0.0;
            assert_eq!(ffi!(api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(ffi!(api.enter_initialization_mode)(c), OK);
            assert_eq!(ffi!(api.get_real)(c, c0a.as_ptr(), 1, &mut x), OK);
            assert_eq!(ffi!(api.set_real)(c, c0a.as_ptr(), 1, &(x * scale)), OK);
            if k % 4 == 3 {
                let source = [vr("identifier_source")];
                assert_eq!(
                    ffi!(api.set_integer)(c, source.as_ptr(), 1, [2].as_ptr()),
                    OK
                );
            }
            if let Some(model) = identifier_model(k) {
                let m = [vr("identifier_model")];
                assert_eq!(
                    ffi!(api.set_integer)(c, m.as_ptr(), 1, [model].as_ptr()),
                    OK
                );
            }
            assert_eq!(ffi!(api.exit_initialization_mode)(c), OK);
        }
        Runner {
            ver: Ver::Fmi2,
            api,
            api3: Api3::linked(),
            c,
            _sink: sink,
            k,
            i: 0,
            n,
            out: vec![0.0; out_vrs.len()],
            trajectory: Vec::with_capacity(n * out_vrs.len()),
            out_vrs,
        }
    }

    /// The same set-up through FMI 3.0.
    fn new3(k: usize, n: usize) -> Runner {
        let api3 = Api3::linked();
        let sink = Box::new(Sink::new("thread"));
        let c = instantiate3(&api3, "thread", &sink, k % 5 == 0);
        let out_vrs = Self::out_vrs();
        // SAFETY: a live instance; one-element arrays.
        unsafe {
            let c0a = [vr("c0a")];
            let scale = 1.0 + 0.02 * k as f64;
            let mut x = 0.0;
            assert_eq!(
                ffi!(api3.enter_initialization_mode)(c, false, 0.0, 0.0, false, 0.0),
                OK
            );
            assert_eq!(ffi!(api3.get_float64)(c, c0a.as_ptr(), 1, &mut x, 1), OK);
            assert_eq!(
                ffi!(api3.set_float64)(c, c0a.as_ptr(), 1, &(x * scale), 1),
                OK
            );
            if k % 4 == 3 {
                let source = [vr("identifier_source")];
                assert_eq!(
                    ffi!(api3.set_int32)(c, source.as_ptr(), 1, [2].as_ptr(), 1),
                    OK
                );
            }
            if let Some(model) = identifier_model(k) {
                let m = [vr("identifier_model")];
                assert_eq!(
                    ffi!(api3.set_int32)(c, m.as_ptr(), 1, [model].as_ptr(), 1),
                    OK
                );
            }
            assert_eq!(ffi!(api3.exit_initialization_mode)(c), OK);
        }
        Runner {
            ver: Ver::Fmi3,
            api: Api::linked(),
            api3,
            c,
            _sink: sink,
            k,
            i: 0,
            n,
            out: vec![0.0; out_vrs.len()],
            trajectory: Vec::with_capacity(n * out_vrs.len()),
            out_vrs,
        }
    }

    fn done(&self) -> bool {
        self.i >= self.n
    }

    fn ok(s: fmi2Status) {
        assert!(s == OK || s == WARNING, "status {s}");
    }

    /// One communication step.
    fn step(&mut self) {
        match self.ver {
            Ver::Fmi2 => self.step2(),
            Ver::Fmi3 => self.step3(),
        }
        self.trajectory.extend(self.out.iter().map(|x| x.to_bits()));
        self.i += 1;
    }

    /// The inputs of instance `k` at step `i`.
    fn inputs(k: usize, i: usize) -> ([f64; 4], f64, f64) {
        let t = i as f64 * H;
        let amplitude = 0.0115 * (1.0 + 0.1 * k as f64);
        let w = 8.6 * PI * (1.0 + 0.05 * k as f64);
        let x = amplitude * (w * t).sin();
        let xdot = amplitude * w * (w * t).cos();
        let v = (1.0 + 0.1 * k as f64) * (1.2 * PI * t).sin().abs();
        let f_measured = 900.0 * (w * t).cos() + 300.0 * v;
        ([x, xdot, v, f_measured], amplitude, w)
    }

    fn step2(&mut self) {
        let (api, c, k, i) = (self.api, self.c, self.k, self.i);
        let t = i as f64 * H;
        let (inputs, amplitude, w) = Self::inputs(k, i);
        let in_vrs = [vr("x"), vr("xdot"), vr("v"), vr("F_measured")];
        // SAFETY: a live instance, used by this thread only; arrays hold what is passed.
        unsafe {
            Self::ok(ffi!(api.set_real)(c, in_vrs.as_ptr(), 4, inputs.as_ptr()));
            if k % 2 == 0 {
                let d = [-amplitude * w * w * (w * t).sin(), 0.0];
                let dv = [vr("xdot"), vr("v")];
                Self::ok(ffi!(api.set_real_input_derivatives)(
                    c,
                    dv.as_ptr(),
                    2,
                    [1, 1].as_ptr(),
                    d.as_ptr(),
                ));
            }
            if i == self.n / 2 && k % 3 == 1 {
                Self::ok(ffi!(api.set_real)(c, &vr("lambda"), 1, &0.995));
            }
            if i == self.n / 4 && k % 4 == 0 {
                // a rollback: a long probe step, then back to the saved state
                let mut s: fmi2FMUstate = ptr::null_mut();
                Self::ok(ffi!(api.get_fmu_state)(c, &mut s));
                Self::ok(ffi!(api.do_step)(c, t, 0.25, 0));
                Self::ok(ffi!(api.set_fmu_state)(c, s));
                Self::ok(ffi!(api.free_fmu_state)(c, &mut s));
            }
            if i == self.n / 3 && k % 2 == 1 {
                // a serialization round trip into a new handle, restored
                let mut s: fmi2FMUstate = ptr::null_mut();
                Self::ok(ffi!(api.get_fmu_state)(c, &mut s));
                let mut size = 0;
                Self::ok(ffi!(api.serialized_fmu_state_size)(c, s, &mut size));
                let mut blob = vec![0u8; size];
                Self::ok(ffi!(api.serialize_fmu_state)(
                    c,
                    s,
                    blob.as_mut_ptr().cast(),
                    size,
                ));
                Self::ok(ffi!(api.free_fmu_state)(c, &mut s));
                let mut s2: fmi2FMUstate = ptr::null_mut();
                Self::ok(ffi!(api.de_serialize_fmu_state)(
                    c,
                    blob.as_ptr().cast(),
                    size,
                    &mut s2,
                ));
                Self::ok(ffi!(api.set_fmu_state)(c, s2));
                Self::ok(ffi!(api.free_fmu_state)(c, &mut s2));
            }
            Self::ok(ffi!(api.do_step)(c, t, H, 1));
            Self::ok(ffi!(api.get_real)(
                c,
                self.out_vrs.as_ptr(),
                self.out_vrs.len(),
                self.out.as_mut_ptr(),
            ));
        }
    }

    /// The same scenario through FMI 3.0, without the input derivatives (FMI 3.0 has none:
    /// inputs are held over a step).
    fn step3(&mut self) {
        let (api, c, k, i) = (self.api3, self.c, self.k, self.i);
        let t = i as f64 * H;
        let (inputs, _, _) = Self::inputs(k, i);
        let in_vrs = [vr("x"), vr("xdot"), vr("v"), vr("F_measured")];
        let step = |t: f64, h: f64, no_set_prior: bool| {
            let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
            // SAFETY: a live instance, used by this thread only; valid output pointers.
            let s = unsafe {
                ffi!(api.do_step)(
                    c,
                    t,
                    h,
                    no_set_prior,
                    &mut event,
                    &mut terminate,
                    &mut early,
                    &mut last,
                )
            };
            Self::ok(s);
            assert!(!event && !terminate && !early && last == t + h);
        };
        // SAFETY: a live instance, used by this thread only; arrays hold what is passed.
        unsafe {
            Self::ok(ffi!(api.set_float64)(
                c,
                in_vrs.as_ptr(),
                4,
                inputs.as_ptr(),
                4,
            ));
            if i == self.n / 2 && k % 3 == 1 {
                Self::ok(ffi!(api.set_float64)(c, &vr("lambda"), 1, &0.995, 1));
            }
            if i == self.n / 4 && k % 4 == 0 {
                // a rollback: a long probe step, then back to the saved state
                let mut s: *mut c_void = ptr::null_mut();
                Self::ok(ffi!(api.get_fmu_state)(c, &mut s));
                step(t, 0.25, false);
                Self::ok(ffi!(api.set_fmu_state)(c, s));
                Self::ok(ffi!(api.free_fmu_state)(c, &mut s));
            }
            if i == self.n / 3 && k % 2 == 1 {
                // a serialization round trip into a new handle, restored
                let mut s: *mut c_void = ptr::null_mut();
                Self::ok(ffi!(api.get_fmu_state)(c, &mut s));
                let mut size = 0;
                Self::ok(ffi!(api.serialized_fmu_state_size)(c, s, &mut size));
                let mut blob = vec![0u8; size];
                Self::ok(ffi!(api.serialize_fmu_state)(c, s, blob.as_mut_ptr(), size));
                Self::ok(ffi!(api.free_fmu_state)(c, &mut s));
                let mut s2: *mut c_void = ptr::null_mut();
                Self::ok(ffi!(api.deserialize_fmu_state)(
                    c,
                    blob.as_ptr(),
                    size,
                    &mut s2,
                ));
                Self::ok(ffi!(api.set_fmu_state)(c, s2));
                Self::ok(ffi!(api.free_fmu_state)(c, &mut s2));
            }
            step(t, H, true);
            Self::ok(ffi!(api.get_float64)(
                c,
                self.out_vrs.as_ptr(),
                self.out_vrs.len(),
                self.out.as_mut_ptr(),
                self.out.len(),
            ));
        }
    }

    fn finish(self) -> Vec<u64> {
        // SAFETY: a live instance, freed once.
        unsafe {
            match self.ver {
                Ver::Fmi2 => ffi!(self.api.free_instance)(self.c),
                Ver::Fmi3 => ffi!(self.api3.free_instance)(self.c),
            }
        }
        self.trajectory
    }
}

fn sequential(n: usize, vers: Population) -> Vec<Vec<u64>> {
    (0..INSTANCES)
        .map(|k| {
            let mut r = Runner::new(k, n, vers[k]);
            while !r.done() {
                r.step();
            }
            r.finish()
        })
        .collect()
}

/// One thread per instance, all started together.
fn one_thread_each(n: usize, vers: Population) -> Vec<Vec<u64>> {
    let barrier = Barrier::new(INSTANCES);
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..INSTANCES)
            .map(|k| {
                let barrier = &barrier;
                scope.spawn(move || {
                    let mut r = Runner::new(k, n, vers[k]);
                    barrier.wait();
                    while !r.done() {
                        r.step();
                    }
                    r.finish()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

/// Two threads, each stepping four instances in turn.
fn interleaved(n: usize, vers: Population) -> Vec<Vec<u64>> {
    let mut results: Vec<(usize, Vec<u64>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..2)
            .map(|t| {
                scope.spawn(move || {
                    let mut runners: Vec<Runner> = (t..INSTANCES)
                        .step_by(2)
                        .map(|k| Runner::new(k, n, vers[k]))
                        .collect();
                    while runners.iter().any(|r| !r.done()) {
                        for r in runners.iter_mut().filter(|r| !r.done()) {
                            r.step();
                        }
                    }
                    runners
                        .into_iter()
                        .map(|r| (r.k, r.finish()))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    results.sort_by_key(|(k, _)| *k);
    results.into_iter().map(|(_, t)| t).collect()
}

/// Instances created on this thread, run half-way on four threads (two each), finished on
/// eight new ones.
fn migrating(n: usize, vers: Population) -> Vec<Vec<u64>> {
    let runners: Vec<Runner> = (0..INSTANCES).map(|k| Runner::new(k, n, vers[k])).collect();
    let mut halfway: Vec<Runner> = std::thread::scope(|scope| {
        let mut rest = runners;
        let mut handles = Vec::new();
        while !rest.is_empty() {
            let pair: Vec<Runner> = rest.drain(..2.min(rest.len())).collect();
            handles.push(scope.spawn(move || {
                let mut pair = pair;
                for _ in 0..n / 2 {
                    for r in &mut pair {
                        r.step();
                    }
                }
                pair
            }));
        }
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    halfway.sort_by_key(|r| r.k);
    std::thread::scope(|scope| {
        let handles: Vec<_> = halfway
            .into_iter()
            .map(|mut r| {
                scope.spawn(move || {
                    while !r.done() {
                        r.step();
                    }
                    r.finish()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

fn compare(schedule: &str, round: usize, reference: &[Vec<u64>], got: &[Vec<u64>]) {
    assert_eq!(got.len(), reference.len());
    for (k, (a, b)) in reference.iter().zip(got).enumerate() {
        assert_eq!(a.len(), b.len(), "{schedule}, round {round}, instance {k}");
        if let Some(p) = a.iter().zip(b).position(|(x, y)| x != y) {
            let per_step = Runner::out_vrs().len();
            panic!(
                "{schedule}, round {round}: instance {k} differs from the sequential run at step \
                 {}, output #{}: {:e} vs {:e}",
                p / per_step,
                p % per_step,
                f64::from_bits(a[p]),
                f64::from_bits(b[p])
            );
        }
    }
}

/// The population's sequential reference, checked to be worth comparing against, then
/// `rounds` rounds of the three schedules.
fn schedules_match_the_sequential_run(vers: Population, n: usize, rounds: usize) -> Vec<Vec<u64>> {
    let reference = sequential(n, vers);
    // the instances really differ from each other (else identical results prove little)
    for k in 1..INSTANCES {
        assert_ne!(reference[0], reference[k], "instance {k} equals instance 0");
    }
    assert!(reference
        .iter()
        .flatten()
        .all(|&b| f64::from_bits(b).is_finite()));
    for round in 0..rounds {
        compare(
            "one thread each",
            round,
            &reference,
            &one_thread_each(n, vers),
        );
        compare("interleaved", round, &reference, &interleaved(n, vers));
        compare("migrating", round, &reference, &migrating(n, vers));
    }
    reference
}

#[test]
fn concurrent_instances_are_bit_identical_to_sequential_ones() {
    schedules_match_the_sequential_run(ALL_FMI2, steps(), 4);
}

/// Eight FMI 3.0 instances, two rounds; and against FMI 2.0: the scenarios without input
/// derivatives (the odd instances) give the same outputs bit for bit through either version,
/// those with (the even ones) do not (else the comparison would prove nothing).
#[test]
fn concurrent_fmi3_instances_are_bit_identical_to_sequential_ones_and_to_fmi2() {
    let n = steps() / 2;
    let fmi3 = schedules_match_the_sequential_run(ALL_FMI3, n, 2);
    let fmi2 = sequential(n, ALL_FMI2);
    for k in 0..INSTANCES {
        if k % 2 == 1 {
            compare("FMI 3.0 vs FMI 2.0", 0, &fmi2[k..=k], &fmi3[k..=k]);
        } else {
            assert_ne!(
                fmi2[k], fmi3[k],
                "instance {k}: input derivatives change nothing?"
            );
        }
    }
}

/// FMI 2.0 and FMI 3.0 instances side by side in the same threads, two rounds.
#[test]
fn concurrent_mixed_fmi2_fmi3_instances_are_bit_identical_to_sequential_ones() {
    schedules_match_the_sequential_run(MIXED, steps() / 2, 2);
}
