//! The Bouc-Wen bank with online model selection (docs/model.md §8, identifier_model = 3):
//! exactness on data it can represent, the paper's experiment 1 and the broadband scenario on
//! both presets, the λ × P0 grid, the recovered sliding values against the Spencer plant, the
//! steady-voltage map, and independence of the communication step.

use mrdamper::model::bw::{BwIdentifier, BwSettings, MODELS, TERMS};
use mrdamper::model::scenario::{self, broadband, paper_exp1};
use mrdamper::model::{
    Config, ForceSource, IdentifierModel, IdentifierSettings, Inputs, Preset, Simulation,
};

mod core_support;
use core_support::{exp1_nrmse as exp1, spencer_sliding};

fn bw_config(preset: Preset) -> Config {
    core_support::config(preset, IdentifierModel::BoucWen)
}

/// Experiment 1 (6-36 s): ≤ 0.35 % on `alvarez2002` and ≤ 0.65 % on `spencer1997` (an
/// independent implementation of §8: 0.29 % and 0.54 %), well below the §7 bank.
#[test]
fn experiment_1_nrmse() {
    for (preset, limit) in [(Preset::Alvarez2002, 0.0035), (Preset::Spencer1997, 0.0065)] {
        let (bw, sim) = exp1(bw_config(preset));
        let (bank, _) = exp1(Config {
            identifier_model: IdentifierModel::Bank,
            ..bw_config(preset)
        });
        println!(
            "{preset}: bw {:.3} %, bank {:.3} %",
            100.0 * bw,
            100.0 * bank
        );
        assert!(bw <= limit, "{preset}: {bw}");
        assert!(bw < 0.5 * bank, "{preset}: bw {bw}, bank {bank}");
        // the other identifiers do not run: their outputs stay at their start values
        let o = sim.outputs();
        assert_eq!(o.theta, [0.0; 4]);
        assert_eq!(o.bank_theta, [0.0; 20]);
        assert!((1..=MODELS as i32).contains(&o.bw_selected));
    }
}

/// The dead zone (`excitation_min`, default 1: |ẋ| < 2e-5 m/s at û = 0) does not act on the
/// laboratory experiments, whose strokes are centimetres: experiment 1 without it gives the same
/// NRMSE to the digits docs/results.md prints, on both presets. (docs/building.md switches it off
/// for model 3 in the building, where it does act: at the velocity reversals of sub-millimetre
/// strokes.)
#[test]
fn the_dead_zone_does_not_act_on_experiment_1() {
    for preset in [Preset::Alvarez2002, Preset::Spencer1997] {
        let (with, _) = exp1(bw_config(preset));
        let mut config = bw_config(preset);
        assert_eq!(config.identifier.excitation_min, 1.0);
        config.identifier.excitation_min = 0.0;
        let (without, _) = exp1(config);
        println!(
            "{preset}: {:.4} % with the dead zone, {:.4} % without",
            100.0 * with,
            100.0 * without
        );
        assert!(
            (with - without).abs() < 5e-6,
            "{preset}: {with} vs {without}"
        );
    }
}

/// The broadband scenario (5-20 s): ≤ 1.0 % / ≤ 1.5 % (§8: 0.86 % / 1.35 %).
#[test]
fn broadband_nrmse() {
    for (preset, limit) in [(Preset::Alvarez2002, 0.010), (Preset::Spencer1997, 0.015)] {
        let (_, sim) = scenario::run_broadband(bw_config(preset), 1e-3).unwrap();
        let nrmse = sim.error_window().unwrap().nrmse();
        println!("{preset}: broadband {:.3} %", 100.0 * nrmse);
        assert!(nrmse <= limit, "{preset}: {nrmse}");
        let (from, to) = broadband::NRMSE_WINDOW;
        assert_eq!(sim.error_window().unwrap().from, from);
        assert_eq!(sim.error_window().unwrap().to, to);
    }
}

/// λ ∈ {0.995, 0.999} × P0 ∈ {10, 100, 1000} on `spencer1997` experiment 1: all ≤ 0.7 %.
#[test]
fn forgetting_factor_and_p0_grid() {
    for lambda in [0.995, 0.999] {
        for p0 in [10.0, 100.0, 1000.0] {
            let mut config = bw_config(Preset::Spencer1997);
            config.identifier.forgetting_factor = lambda;
            config.bw.p0 = p0;
            let (nrmse, _) = exp1(config);
            println!("λ = {lambda}, P0 = {p0}: {:.3} %", 100.0 * nrmse);
            assert!(nrmse <= 0.007, "λ = {lambda}, P0 = {p0}: {nrmse}");
        }
    }
}

/// Recovered on `spencer1997` experiment 1: F_y and c at 0, 1 and 2.25 V within 5 % of the
/// plant's sliding values, f0 within 1 N of the plant's −k1·x0 = −71.5 N, and the selected ρ
/// next to the plant's 1/c1 (3.45-3.53e-5 m/(N·s)).
#[test]
fn recovered_sliding_values() {
    let (_, sim) = exp1(bw_config(Preset::Spencer1997));
    let p = Preset::Spencer1997.parameters();
    for v in [0.0, 1.0, 2.25] {
        let r = sim.sliding_at(v);
        let (fy, c) = spencer_sliding(Preset::Spencer1997, v);
        println!(
            "{v} V: F_y {:.1} N ({fy:.1}), c {:.1} N s/m ({c:.1})",
            r.yield_force, r.post_yield_damping
        );
        assert!((r.yield_force - fy).abs() <= 0.05 * fy, "{v} V: F_y");
        assert!((r.post_yield_damping - c).abs() <= 0.05 * c, "{v} V: c");
    }
    let f0 = sim.sliding_at(0.0).force_offset;
    assert!((f0 + p.k1 * p.x0).abs() <= 1.0, "f0 = {f0}");
    let rho = sim.bw_rho();
    assert!((3.0e-5..=3.5e-5).contains(&rho), "ρ = {rho}");
}

/// The inputs of experiment 1 at sample k (1 ms).
fn exp1_sample(k: usize) -> Inputs {
    paper_exp1::inputs(k as f64 * 1e-3)
}

/// A force generated by one model of §8 (ρ = 3e-5, θ = the one identified on `spencer1997`
/// experiment 1, its own drive, identification frozen) on the experiment 1 inputs is
/// identified from θ̂ = 0 by one model with the same ρ: θ̂ → θ (§8: to 2e-10 relative).
#[test]
fn a_model_of_its_own_class_is_identified_exactly() {
    let (_, identified) = exp1(bw_config(Preset::Spencer1997));
    let theta = identified.bw_theta().unwrap();
    let one_rho = BwSettings {
        rhos: [3e-5; MODELS],
        ..BwSettings::default()
    };
    let frozen = IdentifierSettings {
        enabled: false,
        ..IdentifierSettings::default()
    };
    let generator_settings = BwSettings {
        theta_start: theta,
        ..one_rho
    };
    let mut generator = BwIdentifier::new(&generator_settings);
    let mut learner = BwIdentifier::new(&one_rho);
    let shared = IdentifierSettings::default();
    for k in 0..36_000 {
        let i = exp1_sample(k);
        generator.sample(&frozen, &generator_settings, i.x, i.xdot, i.v, 0.0);
        learner.sample(&shared, &one_rho, i.x, i.xdot, i.v, generator.f_hat);
    }
    let learned = learner.theta(learner.reported);
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let difference: Vec<f64> = learned.iter().zip(&theta).map(|(a, b)| a - b).collect();
    let relative = norm(&difference) / norm(&theta);
    println!("relative θ error {relative:.2e}");
    assert!(relative < 1e-8, "{relative:e}");
    // and the generator really is a damper: its force is of the plant's size
    assert!(generator.f_hat.abs() < 2000.0);
}

/// The steady-voltage map read before a sample, at its inputs, gives that sample's prediction
/// at û: F̂ = F̂_0 + F̂'·û + ½·F̂''·û² (docs/model.md §8's identity), to rounding.
#[test]
fn the_steady_map_is_the_next_prediction() {
    let mut config = bw_config(Preset::Spencer1997);
    config.identifier.source = ForceSource::Measured;
    let mut sim = Simulation::new(config, 0.0, exp1_sample(0)).unwrap();
    let mut worst: f64 = 0.0;
    let mut curved = 0;
    for k in 0..5000 {
        let inputs = Inputs {
            f_measured: 800.0 * (7.0 * k as f64 * 1e-3).sin(),
            ..exp1_sample(k)
        };
        sim.set_inputs(inputs).unwrap();
        let map = sim.steady_map();
        let u_hat = sim.u_hat();
        let predicted = map.at(u_hat);
        // the scale of the rounding: the sum of the magnitudes of the prediction's terms
        // |U_i·θ_i| (the force itself crosses zero)
        let bw = sim.bw().unwrap();
        let theta = bw.theta(bw.selected);
        let model = &bw.models[bw.selected];
        let q = [1.0, u_hat, u_hat * u_hat];
        let mut scale = (inputs.x * theta[TERMS - 2]).abs() + theta[TERMS - 1].abs();
        for p in 0..3 {
            for (j, w) in model.w.iter().enumerate() {
                scale += (w * q[p] * theta[3 * j + p]).abs();
            }
            scale += (inputs.xdot * q[p] * theta[TERMS - 5 + p]).abs();
        }
        sim.step(1e-3).unwrap();
        let f_hat = sim.f_hat();
        worst = worst.max((predicted - f_hat).abs() / scale.max(1e-300));
        curved += usize::from(map.d2f_hat_dv2 != 0.0);
    }
    println!("worst relative residual {worst:e}");
    assert!(worst <= 1e-12, "{worst:e}");
    assert!(curved > 4000, "{curved}");
}

/// A discrete-time identifier: fed the same samples (a measured force; inputs piecewise
/// linear over 20 ms, x following ẋ as docs/model.md §4 extends it inside a step), it gives the
/// same numbers whatever the communication step (to the rounding of the extension), also when
/// a step holds more samples than wait for the plant (20 ms: 20 samples, the rollback copy).
#[test]
fn independent_of_the_communication_step() {
    let mut config = bw_config(Preset::Alvarez2002);
    config.identifier.source = ForceSource::Measured;
    let force = |t: f64| 500.0 * (27.0 * t).cos() + 80.0 * (3.1 * t).sin();
    let run = |h: f64| -> Vec<(f64, f64, i32)> {
        let n = (2.0 / h).round() as usize;
        let per_segment = (0.02 / h).round() as usize;
        let mut sim = Simulation::new(config, 0.0, paper_exp1::inputs(0.0)).unwrap();
        let mut out = Vec::new();
        for k in 0..n {
            let t = k as f64 * h;
            let segment = (k / per_segment) as f64 * 0.02;
            let at = paper_exp1::inputs(segment);
            sim.set_inputs(Inputs {
                x: at.x + at.xdot * (t - segment),
                f_measured: force(segment),
                ..at
            })
            .unwrap();
            sim.step_from(t, h).unwrap();
            if (k + 1) % per_segment == 0 {
                out.push((sim.f_hat(), sim.bw_theta_of(TERMS - 1), sim.bw_selected()));
            }
        }
        out
    };
    let reference = run(0.02);
    assert_eq!(reference.len(), 100);
    for h in [1e-3, 5e-3, 0.01] {
        let other = run(h);
        assert_eq!(other.len(), reference.len(), "h = {h}");
        for (a, b) in other.iter().zip(&reference) {
            assert!(
                (a.0 - b.0).abs() <= 1e-9 * b.0.abs().max(1.0),
                "h = {h}: {a:?} {b:?}"
            );
            assert!(
                (a.1 - b.1).abs() <= 1e-9 * b.1.abs().max(1.0),
                "h = {h}: {a:?} {b:?}"
            );
            assert_eq!(a.2, b.2, "h = {h}");
        }
    }
}

/// Frozen (identification_enabled = false): no RLS update and no selection update; the voltage
/// filter and the observers go on (F̂ keeps changing).
#[test]
fn frozen_keeps_theta_and_the_selection() {
    let (_, identified) = exp1(bw_config(Preset::Spencer1997));
    let mut config = scenario::frozen_config(bw_config(Preset::Spencer1997), &identified.outputs());
    assert!(!config.identifier.enabled);
    config.identifier.source = ForceSource::Plant;
    let (rows, sim) = scenario::run_paper_exp2(config, [0.0; 4], 1e-3).unwrap();
    let start = identified.bw_theta().unwrap();
    assert_eq!(sim.bw_theta().unwrap(), start);
    assert_eq!(sim.bw_selected(), 1);
    assert_eq!(sim.bw_rho(), identified.bw_rho());
    let nrmse = scenario::paper_exp2_nrmse(&rows, 1e-3);
    println!("experiment 2, frozen: {nrmse:?}");
    // §7's bank frozen predicts experiment 2 of spencer1997 to only 8-12 %
    assert!(nrmse.iter().all(|&e| e < 0.05), "{nrmse:?}");
}
