//! The observer-bank identifier (docs/model.md §7): exactness on data it can represent, the paper's
//! experiment 1 on both presets, the λ × P0 robustness grid, the recovered sliding values
//! against the Spencer plant, and the inverse model.

use mrdamper::model::bank::{BankIdentifier, BankSettings, TERMS};
use mrdamper::model::scenario::{self, paper_exp1};
use mrdamper::model::IdentifierModel;
use mrdamper::model::{Config, ForceSource, IdentifierSettings, Inputs, Preset, Simulation};

mod core_support;
use core_support::{exp1_nrmse, spencer_sliding};

fn bank_config(preset: Preset) -> Config {
    core_support::config(preset, IdentifierModel::Bank)
}

/// The docs/model.md §7 figures for the plant's sliding values: the derivation
/// above reproduces them (84/495/998 N, 1955/2257/2626 N·s/m).
#[test]
fn the_sliding_reference_matches_the_specification() {
    for (v, fy, c) in [
        (0.0, 84.0, 1955.0),
        (1.0, 495.0, 2257.0),
        (2.25, 998.0, 2626.0),
    ] {
        let (fy_ref, c_ref) = spencer_sliding(Preset::Spencer1997, v);
        assert!((fy_ref - fy).abs() < 1.0, "{v} V: {fy_ref}");
        assert!((c_ref - c).abs() < 1.0, "{v} V: {c_ref}");
    }
}

/// Experiment 1 (6-36 s): the bank reaches ≤ 0.9 % on `alvarez2002` and ≤ 1.6 % on
/// `spencer1997` (docs/model.md §7 quotes 0.83 % and 1.42 % for an independent implementation),
/// far below the paper identifier's 2.3 % and 12 %.
#[test]
fn experiment_1_nrmse() {
    for (preset, limit) in [(Preset::Alvarez2002, 0.009), (Preset::Spencer1997, 0.016)] {
        let (bank, sim) = exp1_nrmse(bank_config(preset));
        let (paper, _) = exp1_nrmse(Config {
            plant: preset.parameters(),
            ..Config::default()
        });
        println!(
            "{preset}: bank {:.3} %, paper {:.3} %",
            100.0 * bank,
            100.0 * paper
        );
        assert!(bank <= limit, "{preset}: {bank}");
        assert!(bank < 0.5 * paper, "{preset}: bank {bank}, paper {paper}");
        // the paper identifier does not run: its outputs stay at their start values
        let id = sim.identifier();
        assert_eq!(id.theta.as_slice(), &[0.0; 4]);
        assert_eq!(id.z_hat, 0.0);
    }
}

/// The robustness grid of docs/model.md §7: λ ∈ {0.995, 0.999, 0.9995} × P0 ∈ {1, 10, 100,
/// 1000}·I, all below 3 % on `spencer1997`.
#[test]
fn robustness_grid_on_spencer1997() {
    for lambda in [0.995, 0.999, 0.9995] {
        for p0 in [1.0, 10.0, 100.0, 1000.0] {
            let mut config = bank_config(Preset::Spencer1997);
            config.identifier.forgetting_factor = lambda;
            config.bank.p0 = p0;
            let (nrmse, _) = exp1_nrmse(config);
            println!("lambda {lambda}, P0 {p0}: {:.3} %", 100.0 * nrmse);
            assert!(nrmse < 0.03, "lambda {lambda}, P0 {p0}: {nrmse}");
        }
    }
}

/// Recovered on experiment 1 (`spencer1997`): F_y and c at 0 and 1 V within 10 % of the
/// plant's sliding values, f0 within 5 N of −k1·x0 (docs/model.md §7).
#[test]
fn recovered_sliding_values_on_spencer1997() {
    let (_, sim) = exp1_nrmse(bank_config(Preset::Spencer1997));
    let config = *sim.config();
    let bank = sim.bank().expect("the bank runs");
    for v in [0.0, 1.0] {
        let r = bank.recovered(&config.bank, v);
        let (fy, c) = spencer_sliding(Preset::Spencer1997, v);
        println!(
            "{v} V: F_y {:.1} N (plant {fy:.1}), c {:.1} N s/m (plant {c:.1})",
            r.yield_force, r.post_yield_damping
        );
        assert!((r.yield_force - fy).abs() <= 0.1 * fy, "F_y at {v} V");
        assert!((r.post_yield_damping - c).abs() <= 0.1 * c, "c at {v} V");
    }
    let p = config.plant;
    let r = bank.recovered(&config.bank, 0.0);
    println!("k {:.1} N/m, f0 {:.2} N", r.stiffness, r.force_offset);
    assert!(
        (r.force_offset + p.k1 * p.x0).abs() <= 5.0,
        "{}",
        r.force_offset
    );
    // the simulation reports them at the latest sample's voltage
    let v_last = sim.sample_voltage().unwrap();
    assert_eq!(
        sim.recovered_sliding(),
        bank.recovered(&config.bank, v_last)
    );
}

/// A data set produced by a bank model itself with known θ (observers advanced exactly as
/// the identifier does) is identified to θ̂ → θ. The target is given as a measured force, so
/// the plant plays no part.
#[test]
fn a_bank_model_with_known_theta_is_identified_exactly() {
    let settings = BankSettings::default();
    let shared = IdentifierSettings {
        source: ForceSource::Measured,
        ..Default::default()
    };
    // Physically plausible coefficients of every kind of term (SI units of each term).
    let mut theta = [0.0; TERMS];
    for j in 0..4 {
        let k = settings.rates[j];
        theta[4 * j] = 30.0 * k * (j as f64 + 1.0);
        theta[4 * j + 1] = 150.0 * k / (j as f64 + 1.0);
        theta[4 * j + 2] = 400.0 * k;
        theta[4 * j + 3] = -80.0 * k * (j as f64 - 1.5);
    }
    theta[16..].copy_from_slice(&[1900.0, 350.0, 4300.0, -71.0]);
    // The "plant": the same observers, fed the inputs the identifier sees.
    let mut truth = BankIdentifier::new(&settings);
    let h = shared.sample_period;
    let times = scenario::time_grid(36.0, h);
    let mut samples: Vec<(Inputs, f64)> = Vec::with_capacity(times.len());
    for &t in &times {
        // broadband: two strokes and a voltage that is not a function of the motion
        let i = Inputs {
            x: 0.008 * (8.6 * std::f64::consts::PI * t).sin() + 0.004 * (2.3 * t).sin(),
            xdot: 0.008 * 8.6 * std::f64::consts::PI * (8.6 * std::f64::consts::PI * t).cos()
                + 0.004 * 2.3 * (2.3 * t).cos(),
            v: (1.2 * std::f64::consts::PI * t).sin().abs() + 0.5 * (0.7 * t).sin().abs(),
            f_measured: 0.0,
            f_desired: 0.0,
        };
        let u = truth.regressor(&settings, i.x, i.xdot, i.v);
        let s = settings.scales();
        let f: f64 = (0..TERMS).map(|k| u[k] * s[k] * theta[k]).sum();
        samples.push((Inputs { f_measured: f, ..i }, f));
        truth.advance_held(&settings, i.xdot, h);
    }
    let config = Config {
        identifier: shared,
        identifier_model: IdentifierModel::Bank,
        ..Config::default()
    };
    let mut sim = Simulation::new(config, 0.0, samples[0].0).unwrap();
    scenario::run(&mut sim, &times, |k, _| samples[k].0, |_| {}).unwrap();
    let estimate = sim.bank_theta().unwrap();
    let worst = (0..TERMS)
        .map(|k| ((estimate[k] - theta[k]) / theta[k]).abs())
        .fold(0.0, f64::max);
    println!("worst relative error of theta: {worst:e}");
    assert!(worst < 1e-8, "{estimate:?}");
}

/// The inverse model is the next sample's prediction: at a sample instant, F̂ after the step
/// equals F̂_0 + (∂F̂/∂v)·v for the v set there, for both identifier models.
#[test]
fn the_inverse_model_predicts_the_next_sample() {
    // the affine models; the Bouc-Wen bank's map is quadratic in its filtered voltage
    // (tests/core_bw.rs)
    for model in [IdentifierModel::Paper, IdentifierModel::Bank] {
        let config = Config {
            plant: Preset::Spencer1997.parameters(),
            identifier_model: model,
            ..Config::default()
        };
        let times = scenario::time_grid(3.0, 1e-3);
        let mut sim = Simulation::new(config, 0.0, paper_exp1::inputs(0.0)).unwrap();
        let mut worst: f64 = 0.0;
        for (k, &t) in times.iter().enumerate().take(times.len() - 1) {
            let mut inputs = paper_exp1::inputs(t);
            // a voltage that jumps at every step, so that a stale v would show
            inputs.v = 2.25 * ((k * 7919) % 13) as f64 / 12.0;
            sim.set_inputs(inputs).unwrap();
            let inverse = sim.inverse_model();
            sim.step(times[k + 1] - t).unwrap();
            let predicted = inverse.f_hat_v0 + inverse.df_hat_dv * inputs.v;
            let scale = inverse.f_hat_v0.abs() + (inverse.df_hat_dv * inputs.v).abs() + 1.0;
            worst = worst.max((sim.f_hat() - predicted).abs() / scale);
        }
        println!("{}: worst {worst:e}", model.name());
        assert!(worst < 1e-12, "{}: {worst}", model.name());
    }
}

/// The broadband scenario (several sines, voltage steps; `scenario::broadband`): the bank
/// fits the damper better than the paper's identifier on both presets (docs/model.md §7 quotes
/// 6.1 % and 11.6 % for an independent implementation on a broadband run of its own).
#[test]
fn broadband_scenario_bank_beats_the_paper_identifier() {
    for preset in Preset::ALL {
        let nrmse = |model| {
            let config = Config {
                plant: preset.parameters(),
                identifier_model: model,
                ..Config::default()
            };
            let (_, sim) = scenario::run_broadband(config, 1e-3).unwrap();
            sim.error_window().unwrap().nrmse()
        };
        let (paper, bank) = (nrmse(IdentifierModel::Paper), nrmse(IdentifierModel::Bank));
        println!(
            "{preset}: bank {:.2} %, paper {:.2} %",
            100.0 * bank,
            100.0 * paper
        );
        assert!(
            bank < 0.8 * paper && bank < 0.1,
            "{preset}: bank {bank}, paper {paper}"
        );
    }
}

/// The scenario is what its documentation says: 20 s, |x| ≤ 2 cm, voltage levels in
/// [0, 2.25) V held for 0.5 s each.
#[test]
fn broadband_scenario_is_as_documented() {
    use scenario::broadband;
    let times = scenario::time_grid(broadband::DURATION, 1e-3);
    let mut levels = std::collections::BTreeSet::new();
    for &t in &times {
        let i = broadband::inputs(t);
        assert!(i.x.abs() <= 0.02 && i.xdot.abs() <= 0.4, "{t}");
        assert!((0.0..2.25).contains(&i.v));
        assert_eq!(i.v, broadband::inputs((t / 0.5).floor() * 0.5).v);
        levels.insert(i.v.to_bits());
    }
    assert_eq!(levels.len(), 41);
}
