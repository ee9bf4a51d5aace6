//! The paper's experiments (docs/model.md §5) and a driver that runs any input sequence through a
//! [`Simulation`] with the same call order an FMI master uses.

use super::simulation::{Config, Inputs, Outputs, Simulation, SimulationError};
use std::f64::consts::PI;

/// Experiment 1 (identification): x = 1.15·sin(8.6πt) cm, v = |sin(1.2πt)| V, 36 s.
pub mod paper_exp1 {
    use super::*;
    /// Duration, s.
    pub const DURATION: f64 = 36.0;
    /// Displacement amplitude, m (1.15 cm).
    pub const AMPLITUDE: f64 = 0.0115;
    /// Displacement angular frequency, rad/s (8.6π).
    pub const OMEGA: f64 = 8.6 * PI;
    /// Voltage angular frequency, rad/s (1.2π).
    pub const VOLTAGE_OMEGA: f64 = 1.2 * PI;
    /// NRMSE window of docs/model.md §3, s.
    pub const NRMSE_WINDOW: (f64, f64) = (6.0, 36.0);

    /// The inputs at time t (F_measured unused: 0).
    pub fn inputs(t: f64) -> Inputs {
        Inputs {
            x: AMPLITUDE * (OMEGA * t).sin(),
            xdot: AMPLITUDE * OMEGA * (OMEGA * t).cos(),
            v: (VOLTAGE_OMEGA * t).sin().abs(),
            f_measured: 0.0,
            f_desired: 0.0,
        }
    }
}

/// Experiment 2 (validation): θ̂ frozen at the end of experiment 1, x = 1.5·sin(5πt) cm, the
/// constant voltages 0.75, 1.5 and 2.25 V one after the other, [`paper_exp2::SEGMENT`] s each,
/// in one continuous run.
pub mod paper_exp2 {
    use super::*;
    /// Displacement amplitude, m (1.5 cm).
    pub const AMPLITUDE: f64 = 0.015;
    /// Displacement angular frequency, rad/s (5π).
    pub const OMEGA: f64 = 5.0 * PI;
    /// The three voltages, V.
    pub const VOLTAGES: [f64; 3] = [0.75, 1.5, 2.25];
    /// Duration of each voltage, s (10 cycles of 2.5 Hz).
    pub const SEGMENT: f64 = 4.0;
    /// Duration, s.
    pub const DURATION: f64 = 3.0 * SEGMENT;
    /// Time within a segment after which the error is measured (transient of ẑ and u), s.
    pub const SETTLE: f64 = 1.0;

    /// Index of the voltage segment at time t.
    pub fn segment(t: f64) -> usize {
        ((t / SEGMENT + 1e-9).floor() as usize).min(2)
    }

    /// The inputs at time t.
    pub fn inputs(t: f64) -> Inputs {
        Inputs {
            x: AMPLITUDE * (OMEGA * t).sin(),
            xdot: AMPLITUDE * OMEGA * (OMEGA * t).cos(),
            v: VOLTAGES[segment(t)],
            f_measured: 0.0,
            f_desired: 0.0,
        }
    }
}

/// A broadband scenario beyond the paper (docs/results.md): five sines in the displacement at
/// incommensurate frequencies and voltage steps that do not follow the motion, so that an
/// identified model must fit the damper over a range of strokes, speeds and voltages at once,
/// not one periodic orbit.
///
/// - x(t) = Σ_k a·sin(2π·f_k·t + φ_k), a = 4 mm, f = 0.7, 1.9, 3.1, 4.3, 6.1 Hz,
///   φ = 0, 1.3, 2.9, 4.1, 5.3 rad (|x| ≤ 2 cm, |ẋ| ≤ 0.4 m/s); ẋ its derivative.
/// - v(t) = 2.25·frac(⌊t/0.5⌋·g) V, g = (√5 − 1)/2: a new level in [0, 2.25) V every 0.5 s,
///   equidistributed (the golden-ratio sequence), the same in any language.
/// - 20 s; the NRMSE window is 5-20 s.
pub mod broadband {
    use super::*;
    /// Duration, s.
    pub const DURATION: f64 = 20.0;
    /// NRMSE window, s.
    pub const NRMSE_WINDOW: (f64, f64) = (5.0, 20.0);
    /// Amplitude of each sine, m.
    pub const AMPLITUDE: f64 = 0.004;
    /// Frequencies, Hz.
    pub const FREQUENCIES: [f64; 5] = [0.7, 1.9, 3.1, 4.3, 6.1];
    /// Phases, rad.
    pub const PHASES: [f64; 5] = [0.0, 1.3, 2.9, 4.1, 5.3];
    /// Duration of each voltage level, s.
    pub const VOLTAGE_HOLD: f64 = 0.5;
    /// Largest voltage, V.
    pub const VOLTAGE_MAX: f64 = 2.25;

    /// The voltage level at time t.
    pub fn voltage(t: f64) -> f64 {
        let golden = (5.0_f64.sqrt() - 1.0) / 2.0;
        let k = (t / VOLTAGE_HOLD).floor();
        let q = k * golden;
        VOLTAGE_MAX * (q - q.floor())
    }

    /// The inputs at time t.
    pub fn inputs(t: f64) -> Inputs {
        let mut x = 0.0;
        let mut xdot = 0.0;
        for (f, phase) in FREQUENCIES.iter().zip(PHASES) {
            let omega = 2.0 * PI * f;
            x += AMPLITUDE * (omega * t + phase).sin();
            xdot += AMPLITUDE * omega * (omega * t + phase).cos();
        }
        Inputs {
            x,
            xdot,
            v: voltage(t),
            f_measured: 0.0,
            f_desired: 0.0,
        }
    }
}

/// One row of a run: the time, the inputs set at that time and the outputs read right after.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// Communication point, s.
    pub time: f64,
    /// Inputs set at `time`.
    pub inputs: Inputs,
    /// Outputs read after setting them (before the step from `time`).
    pub outputs: Outputs,
}

/// The communication points 0, h, 2h, … up to `duration` (computed as i·h, not accumulated).
/// Where h does not divide the duration (to rounding), the last step is shorter and ends at
/// `duration`: the grid never runs past it (h = 20 s over 36 s is 0, 20, 36, not 0, 20, 40).
pub fn time_grid(duration: f64, step: f64) -> Vec<f64> {
    let ratio = duration / step;
    let whole = ratio.round();
    if (ratio - whole).abs() <= 1e-9 * whole.max(1.0) {
        return (0..=whole as usize).map(|i| i as f64 * step).collect();
    }
    let mut times: Vec<f64> = (0..=ratio.floor() as usize)
        .map(|i| i as f64 * step)
        .collect();
    times.push(duration);
    times
}

/// Runs `sim` over the communication points `times` (the first is the simulation's current
/// time): at each point it sets the inputs, reads the outputs (one [`Row`]), then steps to the
/// next point. `on_row` receives every row, `on_progress` the fraction done.
pub fn run(
    sim: &mut Simulation,
    times: &[f64],
    mut inputs_at: impl FnMut(usize, f64) -> Inputs,
    mut on_row: impl FnMut(&Row),
) -> Result<(), SimulationError> {
    for (i, &time) in times.iter().enumerate() {
        let inputs = inputs_at(i, time);
        sim.set_inputs(inputs)?;
        on_row(&Row {
            time,
            inputs,
            outputs: sim.outputs(),
        });
        if let Some(&next) = times.get(i + 1) {
            sim.step(next - time)?;
        }
    }
    Ok(())
}

/// Runs experiment 1 on a grid of step `step` and returns the rows and the final simulation
/// (which tracked the NRMSE window of docs/model.md §3).
pub fn run_paper_exp1(
    config: Config,
    step: f64,
) -> Result<(Vec<Row>, Simulation), SimulationError> {
    let times = time_grid(paper_exp1::DURATION, step);
    let mut sim = Simulation::new(config, times[0], paper_exp1::inputs(times[0]))?;
    let (from, to) = paper_exp1::NRMSE_WINDOW;
    sim.track_error(from, to);
    let mut rows = Vec::with_capacity(times.len());
    run(
        &mut sim,
        &times,
        |_, t| paper_exp1::inputs(t),
        |r| rows.push(*r),
    )?;
    Ok((rows, sim))
}

/// Runs the [`broadband`] scenario on a grid of step `step` (tracking its NRMSE window).
pub fn run_broadband(config: Config, step: f64) -> Result<(Vec<Row>, Simulation), SimulationError> {
    let times = time_grid(broadband::DURATION, step);
    let mut sim = Simulation::new(config, times[0], broadband::inputs(times[0]))?;
    let (from, to) = broadband::NRMSE_WINDOW;
    sim.track_error(from, to);
    let mut rows = Vec::with_capacity(times.len());
    run(
        &mut sim,
        &times,
        |_, t| broadband::inputs(t),
        |r| rows.push(*r),
    )?;
    Ok((rows, sim))
}

/// The configuration of experiment 2: `config` with θ̂(0) = `theta` and identification off.
pub fn paper_exp2_config(config: Config, theta: [f64; 4]) -> Config {
    let mut c = config;
    c.identifier.theta_start = theta;
    c.identifier.enabled = false;
    c
}

/// The configuration of experiment 2 for any identifier model: `config` with the θ̂ of
/// `identified` (the outputs at the end of experiment 1: θ̂ of the paper's model, the bank's
/// and the Bouc-Wen bank's reported model) as start values and identification off. The
/// Bouc-Wen bank's θ̂(0) is the same for all its models and a frozen bank keeps its selection
/// (model 1), so every model gets the reported model's ρ: the frozen bank is that model.
pub fn frozen_config(config: Config, identified: &Outputs) -> Config {
    let mut c = paper_exp2_config(config, identified.theta);
    c.bank.theta_start = identified.bank_theta;
    c.bw.theta_start = identified.bw_theta;
    if identified.bw_rho > 0.0 {
        c.bw.rhos = [identified.bw_rho; crate::model::bw::MODELS];
    }
    c
}

/// Runs experiment 2 with θ̂ frozen at `theta`.
pub fn run_paper_exp2(
    config: Config,
    theta: [f64; 4],
    step: f64,
) -> Result<(Vec<Row>, Simulation), SimulationError> {
    let times = time_grid(paper_exp2::DURATION, step);
    let mut sim = Simulation::new(
        paper_exp2_config(config, theta),
        times[0],
        paper_exp2::inputs(times[0]),
    )?;
    let mut rows = Vec::with_capacity(times.len());
    run(
        &mut sim,
        &times,
        |_, t| paper_exp2::inputs(t),
        |r| rows.push(*r),
    )?;
    Ok((rows, sim))
}

/// NRMSE of the a-priori prediction per voltage of experiment 2, from its rows: the row at t
/// carries the sample at t − Ts (its target is F̂ + F_error); samples in the first
/// [`paper_exp2::SETTLE`] s of each segment are left out.
pub fn paper_exp2_nrmse(rows: &[Row], sample_period: f64) -> [f64; 3] {
    let mut err = [0.0; 3];
    let mut tgt = [0.0; 3];
    for r in rows.iter().skip(1) {
        let t_sample = r.time - sample_period;
        let s = paper_exp2::segment(t_sample);
        if t_sample - s as f64 * paper_exp2::SEGMENT >= paper_exp2::SETTLE {
            let target = r.outputs.f_hat + r.outputs.f_error;
            err[s] += r.outputs.f_error * r.outputs.f_error;
            tgt[s] += target * target;
        }
    }
    [0, 1, 2].map(|i| (err[i] / tgt[i]).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_time_grid_ends_at_the_duration() {
        assert_eq!(time_grid(36.0, 20.0), vec![0.0, 20.0, 36.0]);
        assert_eq!(time_grid(1.0, 0.25), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        let fine = time_grid(36.0, 1e-3);
        assert_eq!(fine.len(), 36_001);
        assert_eq!(fine[36_000], 36_000.0 * 1e-3, "i·h, as before");
        let odd = time_grid(1.0, 0.3);
        assert_eq!(odd.len(), 5);
        assert_eq!(*odd.last().unwrap(), 1.0);
    }
}
