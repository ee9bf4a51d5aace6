//! Threads: many instances stepped concurrently give bit-identical results to
//! the same instances stepped one after the other, so instances share no hidden state. Eight
//! instances with different parameters, inputs and call patterns (input derivatives, a tuned
//! λ, the measured-force identifier source, an FMU-state rollback, a serialization round trip)
//! run experiment 1's kind of inputs for 5 s at 1 ms; every output of every step is compared bit
//! for bit with a sequential reference, under three schedules, four times: one thread per
//! instance started together; two threads interleaving four instances each step by step; and
//! instances created on the main thread, run half-way on some threads and finished on others.
//! `scripts/sanitize` runs this under ThreadSanitizer (`MRDAMPER_THREADS_SECONDS` shortens it).

#[path = "robustness_support/api.rs"]
mod api;

use api::{instantiate, Api, Sink, OK, WARNING};
use fmi_sys::fmi2::*;
use mrdamper::fmi::description::{self, Causality, VarType, VARIABLES};
use std::f64::consts::PI;
use std::ptr;
use std::sync::Barrier;

const INSTANCES: usize = 8;
const H: f64 = 1e-3;

fn vr(name: &str) -> u32 {
    description::by_name(name).unwrap().vr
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
    api: Api,
    c: fmi2Component,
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
    fn new(k: usize, n: usize) -> Runner {
        let api = Api::linked();
        let sink = Box::new(Sink::new("thread"));
        let c = instantiate(&api, "thread", &sink, k % 5 == 0);
        let out_vrs: Vec<u32> = VARIABLES
            .iter()
            .filter(|v| v.ty == VarType::Real && v.causality == Causality::Output)
            .map(|v| v.vr)
            .collect();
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
            assert_eq!(ffi!(api.exit_initialization_mode)(c), OK);
        }
        Runner {
            api,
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
        let (api, c, k, i) = (self.api, self.c, self.k, self.i);
        let t = i as f64 * H;
        let amplitude = 0.0115 * (1.0 + 0.1 * k as f64);
        let w = 8.6 * PI * (1.0 + 0.05 * k as f64);
        let x = amplitude * (w * t).sin();
        let xdot = amplitude * w * (w * t).cos();
        let v = (1.0 + 0.1 * k as f64) * (1.2 * PI * t).sin().abs();
        let f_measured = 900.0 * (w * t).cos() + 300.0 * v;
        let inputs = [x, xdot, v, f_measured];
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
        self.trajectory.extend(self.out.iter().map(|x| x.to_bits()));
        self.i += 1;
    }

    fn finish(self) -> Vec<u64> {
        let api = self.api;
        // SAFETY: a live instance, freed once.
        unsafe { ffi!(api.free_instance)(self.c) };
        self.trajectory
    }
}

fn sequential(n: usize) -> Vec<Vec<u64>> {
    (0..INSTANCES)
        .map(|k| {
            let mut r = Runner::new(k, n);
            while !r.done() {
                r.step();
            }
            r.finish()
        })
        .collect()
}

/// One thread per instance, all started together.
fn one_thread_each(n: usize) -> Vec<Vec<u64>> {
    let barrier = Barrier::new(INSTANCES);
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..INSTANCES)
            .map(|k| {
                let barrier = &barrier;
                scope.spawn(move || {
                    let mut r = Runner::new(k, n);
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
fn interleaved(n: usize) -> Vec<Vec<u64>> {
    let mut results: Vec<(usize, Vec<u64>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..2)
            .map(|t| {
                scope.spawn(move || {
                    let mut runners: Vec<Runner> = (t..INSTANCES)
                        .step_by(2)
                        .map(|k| Runner::new(k, n))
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
fn migrating(n: usize) -> Vec<Vec<u64>> {
    let runners: Vec<Runner> = (0..INSTANCES).map(|k| Runner::new(k, n)).collect();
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
            let per_step = a.len() / steps();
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

#[test]
fn concurrent_instances_are_bit_identical_to_sequential_ones() {
    let n = steps();
    let reference = sequential(n);
    // the instances really differ from each other (else identical results prove little)
    for k in 1..INSTANCES {
        assert_ne!(reference[0], reference[k], "instance {k} equals instance 0");
    }
    assert!(reference
        .iter()
        .flatten()
        .all(|&b| f64::from_bits(b).is_finite()));
    for round in 0..4 {
        compare("one thread each", round, &reference, &one_thread_each(n));
        compare("interleaved", round, &reference, &interleaved(n));
        compare("migrating", round, &reference, &migrating(n));
    }
}
