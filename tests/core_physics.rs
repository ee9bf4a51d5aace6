//! Physics of the Spencer Bouc-Wen plant (docs/model.md §1) and the integrator's accuracy (§4).

use mrdamper::model::integrator::{Dopri5, IntegratorStats, OdeSystem};
use mrdamper::model::scenario::{self, paper_exp1, paper_exp2, Row};
use mrdamper::model::{Config, Method, PlantParameters, PlantState, Preset, DEFAULT_TOLERANCE};

fn config_with(preset: Preset, tolerance: f64, method: Method) -> Config {
    Config {
        plant: preset.parameters(),
        tolerance,
        method,
        ..Config::default()
    }
}

fn exp1_with(preset: Preset, tolerance: f64, method: Method) -> Vec<Row> {
    scenario::run_paper_exp1(config_with(preset, tolerance, method), 1e-3)
        .unwrap()
        .0
}

fn exp2_with(preset: Preset, tolerance: f64, method: Method) -> Vec<Row> {
    // θ̂ only shapes F_hat; the plant force does not depend on it.
    scenario::run_paper_exp2(config_with(preset, tolerance, method), [0.0; 4], 1e-3)
        .unwrap()
        .0
}

/// The default method.
fn exp1(preset: Preset, tolerance: f64) -> Vec<Row> {
    exp1_with(preset, tolerance, Method::default())
}

fn exp2(preset: Preset, tolerance: f64) -> Vec<Row> {
    exp2_with(preset, tolerance, Method::default())
}

/// The tight-tolerance reference: the other, explicit method (Dormand-Prince 5(4)) at 1e-12,
/// so that the default method is checked against an independent integration.
fn exp1_reference(preset: Preset) -> Vec<Row> {
    exp1_with(preset, 1e-12, Method::DormandPrince)
}

fn exp2_reference(preset: Preset) -> Vec<Row> {
    exp2_with(preset, 1e-12, Method::DormandPrince)
}

fn relative_l2(a: &[Row], reference: &[Row]) -> f64 {
    assert_eq!(a.len(), reference.len());
    let (mut e, mut n) = (0.0, 0.0);
    for (x, r) in a.iter().zip(reference) {
        e += (x.outputs.f - r.outputs.f).powi(2);
        n += r.outputs.f.powi(2);
    }
    (e / n).sqrt()
}

#[test]
fn both_forms_of_eq_1c_agree_to_rounding() {
    for preset in Preset::ALL {
        let p = preset.parameters();
        let rows = exp1(preset, DEFAULT_TOLERANCE);
        let scale = rows.iter().map(|r| r.outputs.f.abs()).fold(0.0, f64::max);
        for r in rows.iter().step_by(97) {
            let s = PlantState {
                y: r.outputs.y,
                z: r.outputs.z,
                u: r.outputs.u,
            };
            let a = p.force(&s, r.inputs.x, r.inputs.xdot);
            let b = p.force_expanded(&s, r.inputs.x, r.inputs.xdot);
            assert_eq!(a, r.outputs.f);
            // The forms differ only by rounding of terms of size ≤ the peak force.
            assert!(
                (a - b).abs() <= 64.0 * f64::EPSILON * scale,
                "{preset}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn default_tolerance_meets_1e_minus_6_for_both_presets_and_experiments() {
    for preset in Preset::ALL {
        let e1 = relative_l2(&exp1(preset, DEFAULT_TOLERANCE), &exp1_reference(preset));
        let e2 = relative_l2(&exp2(preset, DEFAULT_TOLERANCE), &exp2_reference(preset));
        println!("{preset}: relative L2 of F, exp1 {e1:.3e}, exp2 {e2:.3e}");
        assert!(e1 <= 1e-6, "{preset} exp1: {e1:e}");
        assert!(e2 <= 1e-6, "{preset} exp2: {e2:e}");
    }
}

/// With error-per-step control the global error is proportional to the tolerance: over four
/// decades the log-log slope of error against tolerance must be close to 1, for both methods.
#[test]
fn plant_error_shrinks_in_proportion_to_the_tolerance() {
    for (preset, method) in Preset::ALL
        .into_iter()
        .flat_map(|p| [(p, Method::Rosenbrock), (p, Method::DormandPrince)])
    {
        let reference = exp1_with(preset, 1e-13, Method::DormandPrince);
        let tolerances = [1e-5, 1e-7, 1e-9];
        let errors: Vec<f64> = tolerances
            .iter()
            .map(|&t| relative_l2(&exp1_with(preset, t, method), &reference))
            .collect();
        println!("{preset} {method:?}: errors {errors:?}");
        for w in errors.windows(2) {
            assert!(
                w[1] < w[0],
                "{preset} {method:?}: error did not shrink: {errors:?}"
            );
        }
        let slope = (errors[0] / errors[2]).log10() / 4.0;
        assert!(
            (0.7..=1.3).contains(&slope),
            "{preset} {method:?}: slope {slope} (errors {errors:?})"
        );
    }
}

/// The point of the Rosenbrock method: on the stiff `spencer1997` plant its step is set by
/// accuracy, while DOPRI5's is capped by stability near the stiffness peaks (fastest
/// eigenvalue −2.7e4 1/s: ~0.12 ms steps there). Both meet the accuracy requirement.
#[test]
fn rosenbrock_steps_are_not_limited_by_stiffness() {
    let steps_per_ms = |method| {
        let (_, sim) = scenario::run_paper_exp1(
            config_with(Preset::Spencer1997, DEFAULT_TOLERANCE, method),
            1e-3,
        )
        .unwrap();
        let s = sim.integrator_stats();
        (s.accepted_steps + s.rejected_steps) as f64 / 36000.0
    };
    let rosenbrock = steps_per_ms(Method::Rosenbrock);
    let explicit = steps_per_ms(Method::DormandPrince);
    println!("steps per 1 ms: Rosenbrock {rosenbrock:.2}, DOPRI5 {explicit:.2}");
    assert!(rosenbrock < 2.5, "{rosenbrock}");
    assert!(explicit > 5.0, "{explicit}");
}

/// The harmonic oscillator y'' = −y, exact solution (cos t, −sin t).
struct Oscillator;
impl OdeSystem<2> for Oscillator {
    fn rhs(&self, _t: f64, y: &[f64; 2]) -> [f64; 2] {
        [y[1], -y[0]]
    }
}

/// The tableau is of order 5: on a smooth problem the error falls as N⁻⁵ with the number of
/// steps N (a wrong coefficient drops the observed order to ≤ 4).
#[test]
fn integrator_converges_at_fifth_order() {
    let mut points = Vec::new();
    for rtol in [1e-5, 1e-7, 1e-9, 1e-11] {
        let mut integrator = Dopri5::new(rtol);
        let mut stats = IntegratorStats::default();
        let mut y = [1.0, 0.0];
        let t = 20.0;
        integrator
            .integrate(&Oscillator, t, &mut y, &[1.0, 1.0], &mut stats)
            .unwrap();
        let error = ((y[0] - t.cos()).powi(2) + (y[1] + t.sin()).powi(2)).sqrt();
        points.push(((stats.accepted_steps + stats.rejected_steps) as f64, error));
    }
    let (n0, e0) = points[0];
    let (n1, e1) = points[points.len() - 1];
    let order = -(e1 / e0).ln() / (n1 / n0).ln();
    println!("steps/error {points:?}, observed order {order}");
    assert!((4.5..=6.0).contains(&order), "observed order {order}");
}

#[test]
fn z_stays_within_its_saturation_bound() {
    for preset in Preset::ALL {
        let bound = preset.parameters().z_bound();
        for rows in [
            exp1(preset, DEFAULT_TOLERANCE),
            exp2(preset, DEFAULT_TOLERANCE),
        ] {
            let peak = rows.iter().map(|r| r.outputs.z.abs()).fold(0.0, f64::max);
            assert!(peak <= bound * (1.0 + 1e-6), "{preset}: {peak} > {bound}");
            // and it does saturate: the bound is reached, so the check is not vacuous
            assert!(peak >= 0.99 * bound, "{preset}: peak {peak}, bound {bound}");
        }
    }
}

/// ∮F dx > 0 over every displacement cycle: the damper only dissipates.
#[test]
fn every_cycle_dissipates_energy() {
    for preset in Preset::ALL {
        for (rows, frequency) in [
            (exp1(preset, DEFAULT_TOLERANCE), paper_exp1::OMEGA),
            (exp2(preset, DEFAULT_TOLERANCE), paper_exp2::OMEGA),
        ] {
            let period = 2.0 * std::f64::consts::PI / frequency;
            let mut work = 0.0;
            let mut cycle = 0;
            let mut cycles = 0;
            for w in rows.windows(2) {
                let c = (w[1].time / period).floor() as usize;
                if c != cycle {
                    assert!(work > 0.0, "{preset}: cycle {cycle} work {work} J");
                    cycles += 1;
                    work = 0.0;
                    cycle = c;
                }
                work += 0.5 * (w[0].outputs.f + w[1].outputs.f) * (w[1].inputs.x - w[0].inputs.x);
            }
            assert!(cycles > 20, "only {cycles} cycles checked");
        }
    }
}

/// At v = 0 the filtered voltage stays 0, so the voltage slopes αb, c0b, c1b cannot matter:
/// the force must be bitwise the same with them set to anything.
#[test]
fn at_zero_voltage_no_voltage_dependent_term_acts() {
    let run = |plant: PlantParameters| {
        let c = Config {
            plant,
            ..Config::default()
        };
        let times = scenario::time_grid(3.0, 1e-3);
        let mut sim = mrdamper::model::Simulation::new(c, 0.0, paper_exp1::inputs(0.0)).unwrap();
        let mut forces = Vec::new();
        scenario::run(
            &mut sim,
            &times,
            |_, t| mrdamper::model::Inputs {
                v: 0.0,
                ..paper_exp1::inputs(t)
            },
            |r| {
                assert_eq!(r.outputs.u, 0.0);
                forces.push(r.outputs.f)
            },
        )
        .unwrap();
        forces
    };
    for preset in Preset::ALL {
        let base = preset.parameters();
        let altered = PlantParameters {
            alpha_b: base.alpha_b * 7.0 + 1.0,
            c0b: base.c0b * 3.0 + 1.0,
            c1b: base.c1b * 5.0 + 1.0,
            ..base
        };
        assert_eq!(run(base), run(altered), "{preset}");
    }
}

#[test]
fn presets_by_name_and_validation_names_the_parameter() {
    assert_eq!(Preset::from_name("alvarez2002"), Some(Preset::Alvarez2002));
    assert_eq!(Preset::from_name("spencer1997"), Some(Preset::Spencer1997));
    assert_eq!(Preset::from_name("nope"), None);
    assert_eq!(PlantParameters::default(), Preset::Alvarez2002.parameters());
    for p in Preset::ALL {
        p.parameters().validate().unwrap();
    }
    let bad: [(&str, f64); 12] = [
        ("c0a", -1.0),
        ("c1b", -0.1),
        ("k0", -5.0),
        ("k1", f64::NAN),
        ("alpha_a", -1.0),
        ("gamma", 0.0),
        ("beta", -4e5),
        ("A", 0.0),
        ("n", 0.5),
        ("n", 25.0),
        ("eta", 0.0),
        ("x0", f64::INFINITY),
    ];
    for (name, value) in bad {
        let mut p = PlantParameters::default();
        p.set(name, value).unwrap();
        let e = p.validate().unwrap_err();
        assert_eq!(e.name, name, "{e}");
        let message = e.to_string();
        assert!(
            message.contains(name) && message.contains("must be"),
            "{message}"
        );
    }
    let mut p = PlantParameters::default();
    assert!(p.set("nonexistent", 1.0).is_none());
    for name in PlantParameters::NAMES {
        p.set(name, 1.5).unwrap();
        assert_eq!(p.get(name), Some(1.5));
    }
}
