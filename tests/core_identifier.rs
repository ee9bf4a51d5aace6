//! The identifier (docs/model.md §2-3), the paper's experiments (§5), step-split independence and
//! robustness (§4).

use mrdamper::model::scenario::{self, paper_exp1, Row};
use mrdamper::model::{
    Config, ForceSource, InputDerivatives, Inputs, Preset, Simulation, SimulationError,
    DEFAULT_TOLERANCE,
};

fn config(preset: Preset) -> Config {
    Config {
        plant: preset.parameters(),
        ..Config::default()
    }
}

/// True LuGre parameters of Eq. (5) for the exactness test. Persistent excitation needs the
/// LuGre state to stay out of saturation: with the rate σ0·a0 = 100 1/m and the 1.15 cm stroke,
/// κ·amplitude ≈ 1-2, so z sweeps its whole transient every half cycle. (With a rate of
/// 5000 1/m z saturates within a millisecond; then only v/(a0·(1 + a1·v)) is identifiable and
/// RLS settles on another θ with a small force error: the bimodality of docs/model.md §3.)
const SIGMA0: f64 = 1.0e5;
const SIGMA1: f64 = 3000.0;
const A0: f64 = 1.0e-3;
const A1: f64 = 0.5;
/// κ_min below the true rate (≥ 100 1/m), so the safeguard is inactive at the true θ.
const KAPPA_MIN: f64 = 50.0;

#[test]
fn identifier_recovers_the_lugre_parameters_exactly() {
    let settings = mrdamper::model::IdentifierSettings {
        source: ForceSource::Measured,
        kappa_min: KAPPA_MIN,
        ..Default::default()
    };
    let sigma2 = settings.sigma2;
    let theta_true = [
        SIGMA0,
        SIGMA0 * SIGMA1 * A0,
        SIGMA0 * SIGMA1 * A0 * A1,
        SIGMA1 + sigma2,
    ];
    let h = settings.sample_period;
    let times = scenario::time_grid(36.0, h);
    // The LuGre "plant", Eq. (5), sampled like the identifier: inputs held over each sample
    // period and z advanced with the exact solution of Eq. (5b) for held inputs.
    let mut z = 0.0;
    let mut measured = Vec::with_capacity(times.len());
    for &t in &times {
        let i = paper_exp1::inputs(t);
        let rate = SIGMA0 * A0 * (1.0 + A1 * i.v);
        let zdot = i.xdot - rate * i.xdot.abs() * z;
        measured.push(SIGMA0 * z * i.v + SIGMA1 * zdot + sigma2 * i.xdot);
        let c = rate * i.xdot.abs() * h;
        z = if c > 0.0 {
            z * (-c).exp() + i.xdot * h * (-(-c).exp_m1() / c)
        } else {
            z + i.xdot * h
        };
    }
    let c = Config {
        identifier: settings,
        ..Config::default()
    };
    let mut sim = Simulation::new(c, 0.0, paper_exp1::inputs(0.0)).unwrap();
    scenario::run(
        &mut sim,
        &times,
        |k, t| Inputs {
            f_measured: measured[k],
            f_desired: 0.0,
            ..paper_exp1::inputs(t)
        },
        |_| {},
    )
    .unwrap();
    let theta = sim.outputs().theta;
    for i in 0..4 {
        let rel = (theta[i] - theta_true[i]).abs() / theta_true[i].abs();
        assert!(
            rel <= 1e-6,
            "theta{}: {} vs {} (rel {rel:e})",
            i + 1,
            theta[i],
            theta_true[i]
        );
    }
    let o = sim.outputs();
    for (name, got, want) in [
        ("sigma0", o.sigma0, SIGMA0),
        ("sigma1", o.sigma1, SIGMA1),
        ("a0", o.a0, A0),
        ("a1", o.a1, A1),
    ] {
        let rel = (got - want).abs() / want;
        assert!(rel <= 1e-6, "{name}: {got} vs {want} (rel {rel:e})");
    }
    assert!(sim.identifier().recovered.a0_valid && sim.identifier().recovered.a1_valid);
}

#[test]
fn paper_experiment_1_alvarez2002_nrmse_below_4_percent() {
    let (_, sim) = scenario::run_paper_exp1(config(Preset::Alvarez2002), 1e-3).unwrap();
    let nrmse = sim.error_window().unwrap().nrmse();
    println!(
        "alvarez2002 exp1 NRMSE {:.4} %, theta {:?}",
        100.0 * nrmse,
        sim.outputs().theta
    );
    assert!(nrmse <= 0.04, "NRMSE {nrmse}");
    // The good basin of docs/model.md §3: θ̂2 and θ̂4 positive and of the physical order.
    let theta = sim.outputs().theta;
    assert!(
        theta[0] > 0.0 && theta[1] > 0.0 && theta[3] > 2060.0,
        "{theta:?}"
    );
}

/// docs/model.md §3: LuGre has no spring or offset term to fit k1·(x − x0), so the Spencer set is
/// fitted worse (11-13 % on an independent implementation). Measured here: 12.08 %.
#[test]
fn paper_experiment_1_spencer1997_nrmse_as_specified() {
    let (_, sim) = scenario::run_paper_exp1(config(Preset::Spencer1997), 1e-3).unwrap();
    let nrmse = sim.error_window().unwrap().nrmse();
    assert!((0.10..=0.14).contains(&nrmse), "NRMSE {nrmse}");
}

/// Experiment 2 with θ̂ frozen at the end of experiment 1. Measured (1 ms, default tolerance):
/// alvarez2002 2.38 %, 5.84 %, 8.84 % and spencer1997 14.2 %, 16.9 %, 19.7 % at 0.75, 1.5 and
/// 2.25 V. The error grows with the voltage because exp1 spends most of its time below 1 V
/// (v = |sin|), so the fit is extrapolated at 2.25 V. Bounds: the measured values plus ~15 %.
#[test]
fn paper_experiment_2_per_voltage() {
    for (preset, bounds) in [
        (Preset::Alvarez2002, [0.028, 0.067, 0.102]),
        (Preset::Spencer1997, [0.163, 0.195, 0.227]),
    ] {
        let (_, exp1) = scenario::run_paper_exp1(config(preset), 1e-3).unwrap();
        let theta = exp1.outputs().theta;
        let (rows, sim) = scenario::run_paper_exp2(config(preset), theta, 1e-3).unwrap();
        // Frozen: θ̂ never moves.
        assert!(rows.iter().all(|r| r.outputs.theta == theta));
        assert_eq!(sim.outputs().theta, theta);
        let nrmse = scenario::paper_exp2_nrmse(&rows, 1e-3);
        println!("{preset} exp2 NRMSE {nrmse:?}");
        for k in 0..3 {
            assert!(
                nrmse[k] <= bounds[k],
                "{preset} at {} V: {}",
                [0.75, 1.5, 2.25][k],
                nrmse[k]
            );
            assert!(nrmse[k] > 0.0);
        }
    }
}

/// θ̂ at every millisecond for inputs that held inputs represent exactly at any split: ẋ and v
/// piecewise constant on a 1 ms grid, x the integral of ẋ. Splitting a 1 ms step into pieces
/// then changes nothing but the integrator's step sequence.
fn theta_at_ms(times: &[f64], tolerance: f64, duration_ms: usize) -> Vec<[f64; 4]> {
    let c = Config {
        tolerance,
        ..Config::default()
    };
    let mut sim = Simulation::new(c, 0.0, paper_exp1::inputs(0.0)).unwrap();
    let mut out = Vec::new();
    let inputs: Vec<Inputs> = {
        let mut x_grid = vec![0.0; duration_ms + 1];
        for k in 0..duration_ms {
            x_grid[k + 1] = x_grid[k] + paper_exp1::inputs(k as f64 * 1e-3).xdot * 1e-3;
        }
        times
            .iter()
            .map(|&t| {
                let j = ((t / 1e-3 + 1e-9).floor() as usize).min(duration_ms);
                let a = paper_exp1::inputs(j as f64 * 1e-3);
                Inputs {
                    x: x_grid[j] + a.xdot * (t - j as f64 * 1e-3),
                    ..a
                }
            })
            .collect()
    };
    scenario::run(
        &mut sim,
        times,
        |i, _| inputs[i],
        |r: &Row| {
            let ms = r.time / 1e-3;
            if (ms - ms.round()).abs() < 1e-6 {
                out.push(r.outputs.theta);
            }
        },
    )
    .unwrap();
    out
}

fn split_grid(duration_ms: usize, pattern: &[&[f64]]) -> Vec<f64> {
    let mut times = vec![0.0];
    for j in 0..duration_ms {
        let start = j as f64 * 1e-3;
        let mut offset = 0.0;
        for &piece in pattern[j % pattern.len()] {
            offset += piece;
            times.push(start + offset * 1e-3);
        }
        *times.last_mut().unwrap() = (j + 1) as f64 * 1e-3;
    }
    times
}

fn max_relative_difference(a: &[[f64; 4]], b: &[[f64; 4]]) -> f64 {
    assert_eq!(a.len(), b.len());
    let mut scale = [0.0f64; 4];
    for t in a {
        for i in 0..4 {
            scale[i] = scale[i].max(t[i].abs());
        }
    }
    let mut worst = 0.0f64;
    for (x, y) in a.iter().zip(b) {
        for i in 0..4 {
            worst = worst.max((x[i] - y[i]).abs() / scale[i]);
        }
    }
    worst
}

/// θ̂ at the sample instants must not depend on how the master splits time. The only source of
/// difference is the integrator's step sequence, so the difference must be of the order of the
/// integration error and shrink with the tolerance: ≤ 1e-4 of each θ̂'s range at the default
/// tolerance, ≤ 1e-8 at 1e-12.
#[test]
fn theta_trajectory_is_independent_of_the_step_split() {
    let duration_ms = 8000;
    let one_ms = split_grid(duration_ms, &[&[1.0]]);
    let quarter = split_grid(duration_ms, &[&[0.25, 0.25, 0.25, 0.25]]);
    let varying = split_grid(
        duration_ms,
        &[&[1.0], &[0.3, 0.7], &[0.1, 0.5, 0.4], &[0.5, 0.5]],
    );
    for (tolerance, bound) in [(DEFAULT_TOLERANCE, 1e-4), (1e-12, 1e-8)] {
        let reference = theta_at_ms(&one_ms, tolerance, duration_ms);
        assert_eq!(reference.len(), duration_ms + 1);
        for (name, grid) in [("0.25 ms", &quarter), ("varying", &varying)] {
            let other = theta_at_ms(grid, tolerance, duration_ms);
            let d = max_relative_difference(&reference, &other);
            println!("tolerance {tolerance:e}, {name}: max relative θ̂ difference {d:e}");
            assert!(d <= bound, "{name} at tolerance {tolerance:e}: {d:e}");
        }
    }
}

fn all_finite(sim: &Simulation) -> bool {
    let o = sim.outputs();
    let p = sim.identifier().covariance;
    [
        o.f, o.f_hat, o.f_error, o.sigma0, o.sigma1, o.a0, o.a1, o.z_hat, o.z, o.y, o.u,
    ]
    .iter()
    .chain(o.theta.iter())
    .chain(p.iter())
    .all(|v| v.is_finite())
}

/// 20 s without excitation (P grows as λ⁻ᵏ without the cap), then excitation again.
#[test]
fn no_excitation_then_excitation_stays_finite_and_positive_definite() {
    for preset in Preset::ALL {
        let times = scenario::time_grid(40.0, 1e-3);
        let mut sim = Simulation::new(config(preset), 0.0, Inputs::default()).unwrap();
        scenario::run(
            &mut sim,
            &times,
            |_, t| {
                if t < 20.0 {
                    Inputs::default()
                } else {
                    paper_exp1::inputs(t - 20.0)
                }
            },
            |_| {},
        )
        .unwrap();
        assert!(all_finite(&sim), "{preset}");
        let p = sim.identifier().covariance;
        assert!(
            p.cholesky().is_some(),
            "{preset}: P not positive definite: {p}"
        );
    }
}

#[test]
fn extreme_inputs_give_finite_outputs_or_a_clear_error() {
    let values = [0.0, 5e-324, -5e-324, 1e-300, 1.0, -1.0, 1e6, -1e6];
    let mut errors = 0;
    for &x in &values {
        for &xdot in &values {
            for &v in &values {
                let inputs = Inputs {
                    x,
                    xdot,
                    v,
                    f_measured: 0.0,
                    f_desired: 0.0,
                };
                let mut sim = Simulation::new(Config::default(), 0.0, inputs).unwrap();
                for _ in 0..3 {
                    let before = sim.clone();
                    match sim.step(1e-3) {
                        Ok(()) => assert!(all_finite(&sim), "{inputs:?}: {:?}", sim.outputs()),
                        Err(e) => {
                            errors += 1;
                            assert!(matches!(e, SimulationError::Integration(_)), "{e}");
                            assert!(!e.to_string().is_empty());
                            // A failed step changes nothing.
                            assert_eq!(sim, before);
                            assert!(all_finite(&sim));
                            break;
                        }
                    }
                }
            }
        }
    }
    println!("{errors} extreme combinations refused with an error");
}

#[test]
fn non_finite_inputs_and_steps_are_refused() {
    let mut sim = Simulation::new(Config::default(), 0.0, Inputs::default()).unwrap();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for k in 0..3 {
            let mut i = Inputs::default();
            [&mut i.x, &mut i.xdot, &mut i.v][k].clone_from(&bad);
            let e = sim.set_inputs(i).unwrap_err();
            assert!(matches!(e, SimulationError::NonFiniteInput { .. }), "{e}");
        }
        assert!(matches!(
            sim.step(bad),
            Err(SimulationError::InvalidStepSize(_))
        ));
    }
    assert!(sim.step(0.0).is_err());
    assert!(sim.step(-1e-3).is_err());
    // A NaN measured force is a dropout: accepted, the sample is skipped.
    let c = Config {
        identifier: mrdamper::model::IdentifierSettings {
            source: ForceSource::Measured,
            ..Default::default()
        },
        ..Config::default()
    };
    let mut sim = Simulation::new(c, 0.0, paper_exp1::inputs(0.0)).unwrap();
    sim.set_inputs(Inputs {
        f_measured: f64::NAN,
        f_desired: 0.0,
        ..paper_exp1::inputs(0.0)
    })
    .unwrap();
    sim.step(1e-3).unwrap();
    assert_eq!(sim.identifier().skipped_samples, 1);
    assert_eq!(sim.take_warnings().skipped_samples, 1);
    assert!(all_finite(&sim));

    // Regression (found by the call-sequence fuzzer): a huge input derivative carried
    // F_measured beyond the input limit at the step's end, and every later fmi2SetReal was
    // refused for an input it did not set. The step is refused instead, state unchanged.
    sim.set_inputs(paper_exp1::inputs(sim.time())).unwrap();
    let before = sim.clone();
    sim.set_input_derivatives(InputDerivatives {
        f_measured: 1e300,
        ..InputDerivatives::default()
    })
    .unwrap();
    let e = sim.step(0.1).unwrap_err();
    assert!(
        matches!(
            e,
            SimulationError::ExtrapolatedOutOfRange {
                name: "F_measured",
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(sim.time(), before.time());
    assert_eq!(sim.plant_state(), before.plant_state());
    // x follows xdot: 1e12 m/s over 1 s from x = 0.5e12 m
    let mut fast = Simulation::new(Config::default(), 0.0, Inputs::default()).unwrap();
    fast.set_inputs(Inputs {
        x: 0.5e12,
        xdot: 1e12,
        ..Inputs::default()
    })
    .unwrap();
    let e = fast.step(1.0).unwrap_err();
    assert!(
        matches!(e, SimulationError::ExtrapolatedOutOfRange { name: "x", .. }),
        "{e}"
    );
}

#[test]
fn negative_voltage_acts_as_zero_and_is_reported_once() {
    let run = |v: f64| {
        let mut sim = Simulation::new(Config::default(), 0.0, Inputs::default()).unwrap();
        let times = scenario::time_grid(0.5, 1e-3);
        scenario::run(
            &mut sim,
            &times,
            |_, t| Inputs {
                v,
                ..paper_exp1::inputs(t)
            },
            |_| {},
        )
        .unwrap();
        sim
    };
    let mut negative = run(-2.0);
    let zero = run(0.0);
    assert_eq!(negative.outputs(), zero.outputs());
    assert!(negative.take_warnings().negative_voltage);
    assert!(!negative.take_warnings().negative_voltage);
}

#[test]
fn invalid_identifier_settings_name_the_parameter() {
    type Mutation = fn(&mut Config);
    let cases: [(&str, Mutation); 9] = [
        ("excitation_min", |c| c.identifier.excitation_min = -1.0),
        ("lambda", |c| c.identifier.forgetting_factor = 0.0),
        ("lambda", |c| c.identifier.forgetting_factor = 1.5),
        ("sample_period", |c| c.identifier.sample_period = 0.0),
        ("P0_1", |c| c.identifier.p0_diagonal[0] = -1.0),
        ("P0_4", |c| c.identifier.p0_diagonal[3] = f64::NAN),
        ("kappa_min", |c| c.identifier.kappa_min = -1.0),
        ("theta2_start", |c| {
            c.identifier.theta_start[1] = f64::INFINITY
        }),
        ("tolerance", |c| c.tolerance = 0.5),
    ];
    for (name, mutate) in cases {
        let mut c = Config::default();
        mutate(&mut c);
        match Simulation::new(c, 0.0, Inputs::default()) {
            Err(SimulationError::Parameter(e)) => assert_eq!(e.name, name, "{e}"),
            other => panic!("{name}: expected a parameter error, got {other:?}"),
        }
    }
}

#[test]
fn frozen_identification_holds_theta_but_runs_observer_and_prediction() {
    let mut c = Config::default();
    c.identifier.enabled = false;
    c.identifier.theta_start = [2.5e6, 2.1e6, 1.0e4, 2500.0];
    let mut sim = Simulation::new(c, 0.0, paper_exp1::inputs(0.0)).unwrap();
    let times = scenario::time_grid(1.0, 1e-3);
    let mut f_hats = Vec::new();
    let mut z_hats = Vec::new();
    scenario::run(
        &mut sim,
        &times,
        |_, t| paper_exp1::inputs(t),
        |r| {
            assert_eq!(r.outputs.theta, c.identifier.theta_start);
            f_hats.push(r.outputs.f_hat);
            z_hats.push(r.outputs.z_hat);
        },
    )
    .unwrap();
    f_hats.dedup();
    z_hats.dedup();
    assert!(f_hats.len() > 900 && z_hats.len() > 900);
}
