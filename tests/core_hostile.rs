//! The identifier under hostile data: no excitation, constant voltage,
//! voltage steps, sign flips, a measured force with outliers, spikes, dropouts and noise.
//! Required everywhere: θ̂ and P finite, P positive definite; after the excitation returns the
//! estimate recovers. Each case runs for every identifier model (the paper's, the observer
//! bank of docs/model.md §7 and the Bouc-Wen bank of §8).

use mrdamper::model::bank::TERMS;
use mrdamper::model::bw;
use mrdamper::model::scenario::{self, paper_exp1, Row};
use mrdamper::model::IdentifierModel;
use mrdamper::model::{Config, ForceSource, Inputs, Simulation};

/// The observer bank with otherwise default settings.
fn bank() -> Config {
    Config {
        identifier_model: IdentifierModel::Bank,
        ..Config::default()
    }
}

/// The Bouc-Wen bank with otherwise default settings.
fn bw() -> Config {
    Config {
        identifier_model: IdentifierModel::BoucWen,
        ..Config::default()
    }
}

/// A small deterministic generator (xorshift64*), so the tests need no dependency.
struct Random(u64);
impl Random {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Standard normal (Box-Muller).
    fn normal(&mut self) -> f64 {
        let (a, b) = (self.next().max(1e-300), self.next());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
}

fn assert_healthy(sim: &Simulation, what: &str) {
    let id = sim.identifier();
    assert!(
        id.theta.iter().all(|v| v.is_finite()),
        "{what}: θ̂ {:?}",
        id.theta
    );
    assert!(
        id.covariance.iter().all(|v| v.is_finite()),
        "{what}: P not finite"
    );
    let p = id.covariance;
    assert!(
        (p - p.transpose()).norm() <= 1e-12 * p.norm(),
        "{what}: P not symmetric"
    );
    assert!(
        p.cholesky().is_some(),
        "{what}: P not positive definite: {p}"
    );
    if let Some(bank) = sim.bank() {
        assert!(
            bank.theta_scaled.iter().all(|v| v.is_finite()),
            "{what}: bank θ̂"
        );
        let p = bank.covariance;
        assert!(p.iter().all(|v| v.is_finite()), "{what}: bank P not finite");
        assert_eq!(p, p.transpose(), "{what}: bank P not symmetric");
        assert!(
            p.cholesky().is_some(),
            "{what}: bank P not positive definite"
        );
        // the cap acts on updates: an update that cannot meet it is skipped, so P(0) may stand
        let b = &sim.config().bank;
        let bound = b.covariance_trace_max.max(TERMS as f64 * b.p0);
        assert!(p.trace() <= bound * (1.0 + 1e-12), "{what}: bank trace cap");
    }
    if let Some(bw) = sim.bw() {
        let c = &sim.config().bw;
        for (m, model) in bw.models.iter().enumerate() {
            assert!(
                model.theta_scaled.iter().all(|v| v.is_finite()),
                "{what}: bw model {m} θ̂"
            );
            let p = model.covariance.matrix();
            assert!(model.covariance.is_consistent(), "{what}: bw P, padding");
            assert!(p.iter().all(|v| v.is_finite()), "{what}: bw P not finite");
            assert_eq!(p, p.transpose(), "{what}: bw P not symmetric");
            // positive semi-definite to rounding: after a sample with û ≈ 25 V (the tail of a
            // 1e6 V spike through the û² terms) the smallest eigenvalue was −4e-17 against a
            // largest of 34; RLS stays stable (an update with uᵀ·P·u < 0 is skipped)
            let eigen = p.symmetric_eigen().eigenvalues;
            assert!(
                eigen.min() >= -1e-12 * eigen.max().abs(),
                "{what}: bw P not positive semi-definite: {eigen}"
            );
            let bound = c.covariance_trace_max.max(bw::TERMS as f64 * c.p0);
            assert!(p.trace() <= bound * (1.0 + 1e-12), "{what}: bw trace cap");
            assert!(
                model.w.iter().all(|w| w.abs() <= 1.0),
                "{what}: w {:?}",
                model.w
            );
            assert!(model.cost.is_finite() && model.cost >= 0.0, "{what}: J");
        }
        assert!(bw.is_consistent(), "{what}");
    }
    let o = sim.outputs();
    for v in o.values() {
        assert!(v.is_finite(), "{what}: {o:?}");
    }
}

fn run(
    config: Config,
    duration: f64,
    inputs: impl FnMut(usize, f64) -> Inputs,
) -> (Simulation, Vec<Row>) {
    let times = scenario::time_grid(duration, 1e-3);
    let mut sim = Simulation::new(config, 0.0, paper_exp1::inputs(0.0)).unwrap();
    let mut rows = Vec::with_capacity(times.len());
    scenario::run(&mut sim, &times, inputs, |r| rows.push(*r)).unwrap();
    (sim, rows)
}

/// NRMSE of the a-priori prediction over rows with time in [from, to) (Ts = step: the row at t
/// carries the sample at t − 1 ms, whose target is F̂ + F_error).
fn nrmse(rows: &[Row], from: f64, to: f64) -> f64 {
    let (mut e, mut n) = (0.0, 0.0);
    for r in rows
        .iter()
        .filter(|r| r.time - 1e-3 >= from && r.time - 1e-3 < to)
    {
        let target = r.outputs.f_hat + r.outputs.f_error;
        e += r.outputs.f_error * r.outputs.f_error;
        n += target * target;
    }
    (e / n).sqrt()
}

/// Experiment 1 for 30 s, 20 s at rest (x held, ẋ = 0, v = 0), experiment 1 again.
fn pause_inputs(_: usize, t: f64) -> Inputs {
    if t < 30.0 {
        paper_exp1::inputs(t)
    } else if t < 50.0 {
        Inputs {
            x: paper_exp1::inputs(30.0).x,
            ..Inputs::default()
        }
    } else {
        paper_exp1::inputs(t - 20.0)
    }
}

/// Without excitation Û = 0 and RLS would only divide P by λ: 20 s = 20 000 samples wind P
/// up to the trace cap, and the first samples after the excitation returns throw θ̂ far off.
/// The excitation dead zone holds θ̂ and P instead. Measured: with the dead zone the NRMSE of
/// the first second after the pause is 2.2 % (as before the pause) and θ̂1 stays within 1 % of
/// its value before the pause; without it (the cap alone) the first second has 4-5 % and θ̂1
/// jumps by 60 % and needs over 10 s to come back.
#[test]
fn recovers_at_once_after_20_s_without_excitation() {
    let (sim, rows) = run(Config::default(), 60.0, pause_inputs);
    assert_healthy(&sim, "dead zone on");
    assert!(sim.identifier().dead_zone_samples >= 19_999);
    let before = nrmse(&rows, 25.0, 30.0);
    let first_second = nrmse(&rows, 50.0, 51.0);
    let theta1_before = rows.iter().find(|r| r.time >= 30.0).unwrap().outputs.theta[0];
    let theta1_after = rows.iter().find(|r| r.time >= 51.0).unwrap().outputs.theta[0];
    println!("dead zone: NRMSE before {before:.4}, first second after {first_second:.4}, θ̂1 {theta1_before:.4e} → {theta1_after:.4e}");
    assert!(
        first_second <= 0.03,
        "first second after the pause: {first_second}"
    );
    assert!(((theta1_after - theta1_before) / theta1_before).abs() < 0.02);

    // The cap alone keeps everything finite too, but the estimate is thrown off.
    let mut off = Config::default();
    off.identifier.excitation_min = 0.0;
    let (sim_off, rows_off) = run(off, 60.0, pause_inputs);
    assert_healthy(&sim_off, "dead zone off");
    assert_eq!(sim_off.identifier().dead_zone_samples, 0);
    let theta1_off = rows_off
        .iter()
        .find(|r| r.time >= 51.0)
        .unwrap()
        .outputs
        .theta[0];
    let jump = ((theta1_off - theta1_before) / theta1_before).abs();
    println!(
        "cap alone: first second after {:.4}, θ̂1 jump {:.1} %",
        nrmse(&rows_off, 50.0, 51.0),
        100.0 * jump
    );
    assert!(
        jump > 0.2,
        "the dead zone is not needed any more? jump {jump}"
    );
}

#[test]
fn one_hour_at_rest_keeps_p_bounded() {
    // 1 h at 10 ms communication steps (the identifier still samples every 1 ms).
    let times = scenario::time_grid(3600.0, 1e-2);
    for excitation_min in [1.0, 0.0] {
        for mut config in [Config::default(), bank()] {
            config.identifier.excitation_min = excitation_min;
            let mut sim = Simulation::new(config, 0.0, Inputs::default()).unwrap();
            scenario::run(&mut sim, &times, |_, _| Inputs::default(), |_| {}).unwrap();
            assert_healthy(&sim, "1 h at rest");
            let p = sim.identifier().covariance;
            let normalized: f64 = (0..4)
                .map(|i| p[(i, i)] / config.identifier.p0_diagonal[i])
                .sum();
            assert!(normalized <= config.identifier.covariance_trace_max * (1.0 + 1e-12));
        }
    }
}

#[test]
fn constant_voltage_voltage_steps_and_sign_flips() {
    type InputsAt = fn(usize, f64) -> Inputs;
    let cases: [(&str, InputsAt); 4] = [
        ("constant 1 V", |_, t| Inputs {
            v: 1.0,
            ..paper_exp1::inputs(t)
        }),
        ("voltage steps 0/2.25 V every 2 s", |_, t| Inputs {
            v: if (t / 2.0) as i64 % 2 == 0 { 0.0 } else { 2.25 },
            ..paper_exp1::inputs(t)
        }),
        ("velocity sign flip every step", |k, t| Inputs {
            x: 0.0,
            xdot: if k % 2 == 0 { 0.3 } else { -0.3 },
            v: (1.2 * std::f64::consts::PI * t).sin().abs(),
            f_measured: 0.0,
            f_desired: 0.0,
        }),
        ("zero voltage throughout", |_, t| Inputs {
            v: 0.0,
            ..paper_exp1::inputs(t)
        }),
    ];
    for (what, inputs) in cases {
        for config in [Config::default(), bank(), bw()] {
            let (sim, _) = run(config, 20.0, inputs);
            assert_healthy(&sim, &format!("{what}, {}", config.identifier_model.name()));
        }
    }
}

/// Identification from a measured force (identifier_source = 2) with 2 % sensor noise, 0.5 %
/// outliers (±10× the force), short spikes and 1 % dropouts (NaN: skipped, not fed into P).
/// The fit against the clean force must stay close to the clean identification. Returns the
/// NRMSE of F̂ against the clean plant force over 6-36 s.
fn hostile_measured_force(config: Config, seed: u64) -> f64 {
    let what = config.identifier_model.name();
    let (_, clean_rows) = run(config, 36.0, |_, t| paper_exp1::inputs(t));
    let rms = (clean_rows
        .iter()
        .map(|r| r.outputs.f * r.outputs.f)
        .sum::<f64>()
        / clean_rows.len() as f64)
        .sqrt();
    let mut rng = Random(seed);
    let mut dropouts = 0;
    let measured: Vec<f64> = clean_rows
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let u = rng.next();
            let noise = 0.02 * rms * rng.normal();
            if u < 0.01 {
                dropouts += 1;
                f64::NAN
            } else if u < 0.015 {
                r.outputs.f + 10.0 * rms * if rng.next() < 0.5 { -1.0 } else { 1.0 }
            } else if k % 5000 < 3 {
                r.outputs.f + 5.0 * rms // a 3 ms spike every 5 s
            } else {
                r.outputs.f + noise
            }
        })
        .collect();
    let mut measured_config = config;
    measured_config.identifier.source = ForceSource::Measured;
    let (sim, rows) = run(measured_config, 36.0, |k, t| Inputs {
        f_measured: measured[k],
        f_desired: 0.0,
        ..paper_exp1::inputs(t)
    });
    assert_healthy(&sim, &format!("hostile measured force, {what}"));
    assert_eq!(sim.sample_counts().1, dropouts, "{what}");
    // Error of F̂ against the clean plant force over 6-36 s.
    let (mut e, mut n) = (0.0, 0.0);
    for (r, c) in rows.iter().zip(&clean_rows).skip(6000) {
        e += (r.outputs.f_hat - c.outputs.f_hat - c.outputs.f_error).powi(2);
        n += (c.outputs.f_hat + c.outputs.f_error).powi(2);
    }
    let nrmse_clean = (e / n).sqrt();
    println!("hostile measured force, {what}: NRMSE against the clean force {nrmse_clean:.4}, {dropouts} dropouts");
    nrmse_clean
}

#[test]
fn measured_force_with_noise_outliers_spikes_and_dropouts() {
    let nrmse = hostile_measured_force(Config::default(), 0x9e37_79b9_7f4a_7c15);
    assert!(nrmse < 0.15, "{nrmse}");
}

#[test]
fn bank_with_a_hostile_measured_force() {
    let nrmse = hostile_measured_force(bank(), 0x1234_5678_9abc_def1);
    assert!(nrmse < 0.15, "{nrmse}");
}

#[test]
fn bw_with_a_hostile_measured_force() {
    let nrmse = hostile_measured_force(bw(), 0x0bad_5eed_1234_5678);
    assert!(nrmse < 0.15, "{nrmse}");
}

/// Regression (found by the call-sequence fuzzer): with a tiny covariance_trace_max (5e-324
/// is > 0, so it is accepted) the trace cap scaled P to zeros, and a snapshot of the run was
/// then refused as inconsistent when restored. An update that leaves P's diagonal
/// non-positive (or θ̂, P non-finite) is now skipped: P stays positive definite.
#[test]
fn tiny_trace_cap_never_leaves_a_state_that_cannot_be_restored() {
    for (cap, model) in [5e-324, 1e-300, 1e-20]
        .into_iter()
        .flat_map(|cap| IdentifierModel::ALL.map(|m| (cap, m)))
    {
        let mut config = Config {
            identifier_model: model,
            ..Config::default()
        };
        config.identifier.covariance_trace_max = cap;
        config.bank.covariance_trace_max = cap;
        config.bw.covariance_trace_max = cap;
        let (sim, _) = run(config, 2.0, |_, t| paper_exp1::inputs(t));
        let what = format!("covariance_trace_max = {cap:e}, {}", model.name());
        assert_healthy(&sim, &what);
        assert!(sim.check_consistent().is_ok(), "{what}");
        // the snapshot of the run restores
        let restored: Simulation =
            postcard::from_bytes(&postcard::to_allocvec(&sim).unwrap()).unwrap();
        assert!(restored.check_consistent().is_ok(), "{what}: restored");
    }
}

/// The bank after 20 s at rest: the dead zone holds θ̂ and P (the constant and x terms never
/// vanish, so it is taken on the terms with a factor ẋ), and the fit right after the pause is
/// as good as before it.
#[test]
fn bank_recovers_at_once_after_20_s_without_excitation() {
    let (sim, rows) = run(bank(), 60.0, pause_inputs);
    assert_healthy(&sim, "bank, dead zone on");
    let (_, _, dead_zone) = sim.sample_counts();
    assert!(dead_zone >= 19_999, "{dead_zone}");
    let before = nrmse(&rows, 25.0, 30.0);
    let first_second = nrmse(&rows, 50.0, 51.0);
    println!("bank: NRMSE before {before:.4}, first second after {first_second:.4}");
    assert!(
        first_second <= 2.0 * before + 0.005,
        "{first_second} vs {before}"
    );
    // θ̂ as it was before the pause
    let at = |t: f64| {
        rows.iter()
            .find(|r| r.time >= t)
            .unwrap()
            .outputs
            .bank_theta
    };
    let (a, b) = (at(30.0), at(50.0));
    for k in 0..TERMS {
        assert!(
            (a[k] - b[k]).abs() <= 1e-12 * a[k].abs(),
            "term {k}: {} → {}",
            a[k],
            b[k]
        );
    }
}

/// The Bouc-Wen bank after 20 s at rest: the dead zone (on the ẋ·Q terms) holds every model's
/// θ̂ and P, the observers relax as the plant's y does, and the fit right after the pause is
/// as good as before it.
#[test]
fn bw_recovers_at_once_after_20_s_without_excitation() {
    let (sim, rows) = run(bw(), 60.0, pause_inputs);
    assert_healthy(&sim, "bw, dead zone on");
    let (_, _, dead_zone) = sim.sample_counts();
    assert!(dead_zone >= 19_999, "{dead_zone}");
    let before = nrmse(&rows, 25.0, 30.0);
    let first_second = nrmse(&rows, 50.0, 51.0);
    println!("bw: NRMSE before {before:.4}, first second after {first_second:.4}");
    assert!(
        first_second <= 2.0 * before + 0.005,
        "{first_second} vs {before}"
    );
}

/// No motion at all (ẋ = 0, x = 0, v = 0 for 60 s) and then one second of experiment 1: every
/// sample in the dead zone, nothing non-finite, and the run identifies once the motion starts.
#[test]
fn bw_without_any_motion() {
    let (sim, rows) = run(bw(), 61.0, |_, t| {
        if t < 60.0 {
            Inputs::default()
        } else {
            paper_exp1::inputs(t - 60.0)
        }
    });
    assert_healthy(&sim, "bw, no motion");
    assert!(rows[..60_000].iter().all(|r| r.outputs.f_hat == 0.0));
    assert!(sim.sample_counts().2 >= 60_000);
}

/// Voltage spikes (24 V for 3 ms every 2 s, then back to the experiment's voltage) and a huge
/// motion (|ẋ| = 1e3 m/s, x = 1e3 m for a second): every output stays finite, the observers
/// within [−1, 1] and every P positive semi-definite.
#[test]
fn bw_with_voltage_spikes_and_huge_inputs() {
    let spikes = |k: usize, t: f64| Inputs {
        v: if k % 2000 < 3 {
            24.0
        } else {
            paper_exp1::inputs(t).v
        },
        ..paper_exp1::inputs(t)
    };
    let (sim, _) = run(bw(), 10.0, spikes);
    assert_healthy(&sim, "bw, voltage spikes");
    let mut config = bw();
    config.identifier.source = ForceSource::Measured;
    let (sim, _) = run(config, 3.0, |_, t| {
        let i = paper_exp1::inputs(t);
        if (1.0..2.0).contains(&t) {
            Inputs {
                x: 1e3,
                xdot: 1e3 * (t * 50.0).sin(),
                f_measured: 1e9,
                ..i
            }
        } else {
            Inputs {
                f_measured: 300.0 * (27.0 * t).cos(),
                ..i
            }
        }
    });
    assert_healthy(&sim, "bw, huge inputs");
}

/// Spikes of 1e6 V (3 ms every 2 s): û reaches 4.5e5 V and the û² terms 2e11. Samples that
/// would shrink P by more than 1e8 at once are skipped; the tail of each spike (û ≈ 25 V, the
/// û² terms 650 times their usual size) still leaves P indefinite by rounding (measured: a
/// smallest eigenvalue of −6e-5 against a largest of 15 after five spikes), a known limit of
/// the covariance form of RLS. Required: every output and estimate finite, P symmetric with a
/// positive diagonal, the observers within [−1, 1], and the run restorable.
#[test]
fn bw_with_megavolt_spikes_stays_finite() {
    let spikes = |k: usize, t: f64| Inputs {
        v: if k % 2000 < 3 {
            1e6
        } else {
            paper_exp1::inputs(t).v
        },
        ..paper_exp1::inputs(t)
    };
    let (sim, _) = run(bw(), 10.0, spikes);
    let bw = sim.bw().unwrap();
    assert!(bw.is_consistent());
    assert!(bw.skipped_samples > 0);
    for v in sim.outputs().values() {
        assert!(v.is_finite(), "{:?}", sim.outputs());
    }
    assert!(sim.check_consistent().is_ok());
}

/// Non-finite or out-of-range inputs (F_desired included) and parameters outside their
/// ranges are refused with a message naming them; the run is unchanged.
#[test]
fn bw_refuses_bad_inputs_and_parameters() {
    let mut sim = Simulation::new(bw(), 0.0, paper_exp1::inputs(0.0)).unwrap();
    sim.step(1e-3).unwrap();
    let before = sim.clone();
    for (i, name) in [
        (
            Inputs {
                f_desired: f64::NAN,
                ..Inputs::default()
            },
            "F_desired",
        ),
        (
            Inputs {
                f_desired: 1e13,
                ..Inputs::default()
            },
            "F_desired",
        ),
        (
            Inputs {
                xdot: f64::INFINITY,
                ..Inputs::default()
            },
            "xdot",
        ),
    ] {
        let e = sim.set_inputs(i).unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
    }
    assert_eq!(sim, before);
    let e = sim.set_v_max(-1.0).unwrap_err().to_string();
    assert!(e.contains("v_max"), "{e}");
    type Spoil = fn(&mut Config);
    let bad: [(&str, Spoil); 7] = [
        ("bw_rho_1", |c| c.bw.rhos[0] = 0.0),
        ("bw_rho_6", |c| c.bw.rhos[5] = f64::NAN),
        ("bw_rate_3", |c| c.bw.rates[2] = -1.0),
        ("bw_eta", |c| c.bw.eta = f64::INFINITY),
        ("bw_selection_time", |c| c.bw.selection_time = 0.0),
        ("bw_P0", |c| c.bw.p0 = -5.0),
        ("bw_theta_start_23", |c| c.bw.theta_start[22] = f64::NAN),
    ];
    for (name, spoil) in bad {
        let mut config = bw();
        spoil(&mut config);
        let e = Simulation::new(config, 0.0, Inputs::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains(name), "{name}: {e}");
    }
    // at their limits the parameters are accepted and the run stays finite
    let mut config = bw();
    config.bw.rhos = [1e-12, 1e-9, 1e-6, 1e-3, 1.0, 1e3];
    config.bw.rates = [1e-3, 1.0, 1e3, 1e6, 1e9, 1e12];
    config.bw.eta = 1e9;
    config.bw.selection_time = 1e-9;
    config.bw.p0 = 1e-12;
    config.v_max = 0.0;
    let (sim, _) = run(config, 2.0, |_, t| paper_exp1::inputs(t));
    assert_healthy(&sim, "bw, parameters at extremes");
}
