//! The binding of the variable table to the model: inputs, outputs and parameters by
//! [`Variable`], shared by both FMI versions (the value references are the same).

use crate::fmi::description::{Binding, IdentifierVar, InputVar, OutputVar, Variable};
use crate::model::{Config, Inputs, ParameterError, Simulation};

pub fn set_input(inputs: &mut Inputs, i: InputVar, x: f64) {
    match i {
        InputVar::X => inputs.x = x,
        InputVar::Xdot => inputs.xdot = x,
        InputVar::V => inputs.v = x,
        InputVar::FMeasured => inputs.f_measured = x,
        InputVar::FDesired => inputs.f_desired = x,
    }
}

pub fn get_input(inputs: &Inputs, i: InputVar) -> f64 {
    match i {
        InputVar::X => inputs.x,
        InputVar::Xdot => inputs.xdot,
        InputVar::V => inputs.v,
        InputVar::FMeasured => inputs.f_measured,
        InputVar::FDesired => inputs.f_desired,
    }
}

/// The value of output `v` of a run: only what is asked for is computed (F by Eq. 1c, the
/// rest are stored values).
#[inline(always)]
pub fn output_of(sim: &Simulation, v: OutputVar) -> f64 {
    let id = sim.identifier();
    match v {
        OutputVar::F => sim.force(),
        OutputVar::FHat => sim.f_hat(),
        OutputVar::FError => sim.f_error(),
        OutputVar::Theta(i) => id.theta[i],
        OutputVar::Sigma0 => id.recovered.sigma0,
        OutputVar::Sigma1 => id.recovered.sigma1,
        OutputVar::A0 => id.recovered.a0,
        OutputVar::A1 => id.recovered.a1,
        OutputVar::ZHat => id.z_hat,
        OutputVar::Z => sim.plant_state().z,
        OutputVar::Y => sim.plant_state().y,
        OutputVar::U => sim.plant_state().u,
        other => derived_output_of(sim, other),
    }
}

/// The outputs computed from several stored values (the bank's θ̂ in physical units, the
/// sliding values, the inverse model): out of line, so that the stored ones above stay a
/// short inlined match on the per-step path.
#[inline(never)]
fn derived_output_of(sim: &Simulation, v: OutputVar) -> f64 {
    match v {
        OutputVar::BankTheta(i) => sim.bank_theta_term(i),
        OutputVar::YieldForce => sim.recovered_sliding().yield_force,
        OutputVar::PostYieldDamping => sim.recovered_sliding().post_yield_damping,
        OutputVar::StiffnessHat => sim.recovered_sliding().stiffness,
        OutputVar::ForceOffset => sim.recovered_sliding().force_offset,
        OutputVar::FHatV0 => sim.steady_map().f_hat_v0,
        OutputVar::DFHatDv => sim.steady_map().df_hat_dv,
        OutputVar::D2FHatDv2 => sim.steady_map().d2f_hat_dv2,
        OutputVar::BwTheta(i) => sim.bw_theta_of(i),
        OutputVar::BwRho => sim.bw_rho(),
        OutputVar::BwSelected => f64::from(sim.bw_selected()),
        OutputVar::UHat => sim.u_hat(),
        OutputVar::VInverse => sim.v_inverse(),
        _ => unreachable!("a stored output: output_of answers it"),
    }
}

/// A Real parameter's value in `config`.
pub fn get_real_parameter(config: &Config, v: &Variable) -> Option<f64> {
    let id = &config.identifier;
    Some(match v.binding() {
        Binding::Plant => config.plant.get(v.name)?,
        Binding::Tolerance => config.tolerance,
        Binding::Identifier(p) => match p {
            IdentifierVar::Lambda => id.forgetting_factor,
            IdentifierVar::SamplePeriod => id.sample_period,
            IdentifierVar::Sigma2 => id.sigma2,
            IdentifierVar::ThetaStart(i) => id.theta_start[i],
            IdentifierVar::P0(i) => id.p0_diagonal[i],
            IdentifierVar::Sigma1Min => id.sigma1_min,
            IdentifierVar::KappaMin => id.kappa_min,
            IdentifierVar::CovarianceTraceMax => id.covariance_trace_max,
            IdentifierVar::ExcitationMin => id.excitation_min,
            IdentifierVar::BankRate(i) => config.bank.rates[i],
            IdentifierVar::BankP0 => config.bank.p0,
            IdentifierVar::BankCovarianceTraceMax => config.bank.covariance_trace_max,
            IdentifierVar::BankThetaStart(i) => config.bank.theta_start[i],
            IdentifierVar::BwRate(i) => config.bw.rates[i],
            IdentifierVar::BwRho(i) => config.bw.rhos[i],
            IdentifierVar::BwEta => config.bw.eta,
            IdentifierVar::BwSelectionTime => config.bw.selection_time,
            IdentifierVar::BwP0 => config.bw.p0,
            IdentifierVar::BwCovarianceTraceMax => config.bw.covariance_trace_max,
            IdentifierVar::BwThetaStart(i) => config.bw.theta_start[i],
            IdentifierVar::VMax => config.v_max,
            IdentifierVar::Enabled | IdentifierVar::Source | IdentifierVar::Model => return None,
        },
        Binding::Input(_) | Binding::Output(_) => return None,
    })
}

/// Writes a Real parameter into `config` (no validation); `None` if `v` is not one.
pub fn set_real_parameter(config: &mut Config, v: &Variable, x: f64) -> Option<()> {
    let id = &mut config.identifier;
    match v.binding() {
        Binding::Plant => config.plant.set(v.name, x)?,
        Binding::Tolerance => config.tolerance = x,
        Binding::Identifier(p) => match p {
            IdentifierVar::Lambda => id.forgetting_factor = x,
            IdentifierVar::SamplePeriod => id.sample_period = x,
            IdentifierVar::Sigma2 => id.sigma2 = x,
            IdentifierVar::ThetaStart(i) => id.theta_start[i] = x,
            IdentifierVar::P0(i) => id.p0_diagonal[i] = x,
            IdentifierVar::Sigma1Min => id.sigma1_min = x,
            IdentifierVar::KappaMin => id.kappa_min = x,
            IdentifierVar::CovarianceTraceMax => id.covariance_trace_max = x,
            IdentifierVar::ExcitationMin => id.excitation_min = x,
            IdentifierVar::BankRate(i) => config.bank.rates[i] = x,
            IdentifierVar::BankP0 => config.bank.p0 = x,
            IdentifierVar::BankCovarianceTraceMax => config.bank.covariance_trace_max = x,
            IdentifierVar::BankThetaStart(i) => config.bank.theta_start[i] = x,
            IdentifierVar::BwRate(i) => config.bw.rates[i] = x,
            IdentifierVar::BwRho(i) => config.bw.rhos[i] = x,
            IdentifierVar::BwEta => config.bw.eta = x,
            IdentifierVar::BwSelectionTime => config.bw.selection_time = x,
            IdentifierVar::BwP0 => config.bw.p0 = x,
            IdentifierVar::BwCovarianceTraceMax => config.bw.covariance_trace_max = x,
            IdentifierVar::BwThetaStart(i) => config.bw.theta_start[i] = x,
            IdentifierVar::VMax => config.v_max = x,
            IdentifierVar::Enabled | IdentifierVar::Source | IdentifierVar::Model => return None,
        },
        Binding::Input(_) | Binding::Output(_) => return None,
    }
    Some(())
}

/// The range check of one parameter value on its own, with the core's own rules: the value is
/// put into the default configuration (made permissive for the one cross-parameter rule,
/// −γ < β ≤ γ) and validated; only an error that names this parameter counts. The rules that
/// relate several parameters are checked by ExitInitializationMode.
pub fn check_single_parameter(v: &Variable, x: f64) -> Result<(), ParameterError> {
    let mut config = Config::default();
    if v.name == "beta" {
        config.plant.gamma = f64::MAX;
    }
    if set_real_parameter(&mut config, v, x).is_none() {
        return Ok(());
    }
    match config.validate() {
        Err(e) if e.name == v.name => Err(e),
        _ if !x.is_finite() => Err(ParameterError {
            name: v.name,
            value: x,
            valid: "a finite number",
        }),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::description::{Causality, VarType, OUTPUT_PARAMETERS, VARIABLES};
    use crate::model::{ForceSource, IdentifierModel, Preset};
    use std::collections::{BTreeMap, BTreeSet};

    /// Runs at several communication points: both presets, both identifier models, measured
    /// and plant force, a broadband excitation with the voltage switching.
    fn communication_points() -> Vec<Simulation> {
        let mut points = Vec::new();
        for preset in Preset::ALL {
            for model in IdentifierModel::ALL {
                for source in [ForceSource::Plant, ForceSource::Measured] {
                    let mut config = Config {
                        plant: preset.parameters(),
                        identifier_model: model,
                        ..Config::default()
                    };
                    config.identifier.source = source;
                    let inputs = |t: f64| Inputs {
                        x: 0.01 * (7.0 * t).sin() + 0.004 * (23.0 * t).sin(),
                        xdot: 0.07 * (7.0 * t).cos() + 0.092 * (23.0 * t).cos(),
                        v: if (t * 3.0).fract() < 0.5 { 1.5 } else { 0.25 },
                        f_measured: 400.0 * (11.0 * t).sin(),
                        f_desired: 300.0 * (5.0 * t).cos(),
                    };
                    let mut sim = Simulation::new(config, 0.0, inputs(0.0)).unwrap();
                    points.push(sim.clone()); // before the first sample
                    let h = 1e-3;
                    for k in 1..=2500 {
                        sim.set_inputs(inputs((k - 1) as f64 * h)).unwrap();
                        sim.step(h).unwrap();
                        if k % 500 == 0 {
                            // new inputs at the communication point, as a master sets them
                            sim.set_inputs(inputs(k as f64 * h + 0.37)).unwrap();
                            points.push(sim.clone());
                        }
                    }
                }
            }
        }
        points
    }

    /// The parameters each output depends on at a communication point, as the code computes
    /// it: each parameter changed (a Real by 10 %, a Boolean or Integer to its other value)
    /// with the run's state and inputs kept, at every point of [`communication_points`]; an
    /// output depends on it if its value changes at one of them (bit for bit). Must equal
    /// `OUTPUT_PARAMETERS`, the `<VendorAnnotations>` of the FMI 2.0 description that the FMI
    /// 3.0 `<Output>` dependencies list (FMI 3.0 §2.4.8: an unlisted real known has a partial
    /// derivative that is identically zero).
    #[test]
    fn output_parameter_dependencies_are_those_of_the_code() {
        let outputs: Vec<(usize, OutputVar)> = VARIABLES
            .iter()
            .enumerate()
            .filter_map(|(p, v)| match v.binding() {
                Binding::Output(o) => Some((p, o)),
                _ => None,
            })
            .collect();
        let mut measured: BTreeMap<usize, BTreeSet<usize>> = BTreeMap::new();
        for sim in communication_points() {
            for (q, p) in VARIABLES
                .iter()
                .enumerate()
                .filter(|(_, v)| v.causality == Causality::Parameter)
            {
                let mut changed = sim.clone();
                let config = changed.config_mut_for_tests();
                match p.ty {
                    VarType::Real => {
                        let x = get_real_parameter(config, p).unwrap();
                        let x2 = if x == 0.0 { 0.1 } else { 0.9 * x };
                        set_real_parameter(config, p, x2).unwrap();
                    }
                    _ => match p.binding() {
                        Binding::Identifier(IdentifierVar::Enabled) => {
                            config.identifier.enabled = !config.identifier.enabled
                        }
                        Binding::Identifier(IdentifierVar::Source) => {
                            config.identifier.source = match config.identifier.source {
                                ForceSource::Plant => ForceSource::Measured,
                                ForceSource::Measured => ForceSource::Plant,
                            }
                        }
                        Binding::Identifier(IdentifierVar::Model) => {
                            config.identifier_model = match config.identifier_model {
                                IdentifierModel::Paper => IdentifierModel::Bank,
                                IdentifierModel::Bank => IdentifierModel::BoucWen,
                                IdentifierModel::BoucWen => IdentifierModel::Paper,
                            }
                        }
                        _ => unreachable!("{}", p.name),
                    },
                }
                for &(position, o) in &outputs {
                    if output_of(&changed, o).to_bits() != output_of(&sim, o).to_bits() {
                        measured.entry(position).or_default().insert(q);
                    }
                }
            }
        }
        let mut declared: BTreeMap<usize, BTreeSet<usize>> = OUTPUT_PARAMETERS
            .iter()
            .map(|(o, ps)| (*o, ps.iter().copied().collect()))
            .collect();
        // v_inverse's fallback switches on the sign of (F_desired − F)·F: it depends on F's
        // parameters, but a 10 % change shows only where the switch flips. There the
        // declaration must cover what is measured, and add F's parameters and nothing else.
        let v_inverse = VARIABLES
            .iter()
            .position(|v| v.name == "v_inverse")
            .unwrap();
        let f_position = VARIABLES.iter().position(|v| v.name == "F").unwrap();
        let seen = measured.remove(&v_inverse).unwrap_or_default();
        let stated = declared.remove(&v_inverse).unwrap_or_default();
        assert!(
            seen.is_subset(&stated),
            "v_inverse: measured {seen:?} not within the declared {stated:?}"
        );
        let extra: BTreeSet<usize> = stated.difference(&seen).copied().collect();
        assert!(
            extra.is_subset(&declared[&f_position]),
            "v_inverse declares more than F's parameters beyond what is measured: {extra:?}"
        );
        let names = |m: &BTreeMap<usize, BTreeSet<usize>>| -> Vec<String> {
            m.iter()
                .map(|(o, ps)| {
                    let ps: Vec<&str> = ps.iter().map(|&p| VARIABLES[p].name).collect();
                    format!("{}: {}", VARIABLES[*o].name, ps.join(" "))
                })
                .collect()
        };
        assert_eq!(
            names(&measured),
            names(&declared),
            "the code (left) against <VendorAnnotations> of the model description (right)"
        );
        // the check can fail: F depends on the plant's parameters of Eq. (1)
        let f = VARIABLES.iter().position(|v| v.name == "F").unwrap();
        assert!(measured[&f].len() >= 9, "{:?}", names(&measured));
    }
}
