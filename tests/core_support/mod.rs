//! What the identifier tests share: a configuration per preset and model, experiment 1's NRMSE,
//! and the Spencer plant's steady-sliding values derived independently of the code.

use mrdamper::model::scenario;
use mrdamper::model::{Config, IdentifierModel, Preset, Simulation};

/// `preset`'s plant with identifier `model`, everything else the defaults.
pub fn config(preset: Preset, model: IdentifierModel) -> Config {
    Config {
        plant: preset.parameters(),
        identifier_model: model,
        ..Config::default()
    }
}

/// Experiment 1 at 1 ms: its NRMSE over 6-36 s and the run.
pub fn exp1_nrmse(config: Config) -> (f64, Simulation) {
    let (_, sim) = scenario::run_paper_exp1(config, 1e-3).unwrap();
    (sim.error_window().unwrap().nrmse(), sim)
}

/// The steady-sliding force of the Spencer plant, derived independently of the code from
/// Eqs. (1a)-(1c): z sits at ±z_b = (A/(γ+β))^(1/n), and over one stroke y relaxes far more
/// slowly than x moves ((c0 + c1)/k0 ≈ 6.5 s for `spencer1997`), so ẏ ≈ (α·z + c0·ẋ)/(c0 + c1)
/// and F = c1·ẏ + k1·(x − x0): a yield force r·α·z_b and a slope c0·c1/(c0 + c1), with
/// r = c1/(c0 + c1).
pub fn spencer_sliding(preset: Preset, v: f64) -> (f64, f64) {
    let p = preset.parameters();
    let (alpha, c0, c1) = (
        p.alpha_a + p.alpha_b * v,
        p.c0a + p.c0b * v,
        p.c1a + p.c1b * v,
    );
    let z_bound = (p.a / (p.gamma + p.beta)).powf(1.0 / p.n);
    (c1 / (c0 + c1) * alpha * z_bound, c0 * c1 / (c0 + c1))
}
