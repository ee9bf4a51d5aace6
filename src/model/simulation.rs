//! The simulation: plant + identifier advanced by communication steps with the co-simulation
//! semantics of docs/model.md §4. This is the one code path of the CLI, the Rust API and the FMU.

use super::identify::bank::{BankIdentifier, BankSettings, TERMS};
use super::identify::bw::{self, BwIdentifier, BwSettings};
use super::identify::paper::{
    check_forgetting_factor, ForceSource, Identifier, IdentifierSettings,
};
use super::identify::{IdentifierModel, Running, Settings, SlidingValues, SteadyMap};
use super::integrator::{Dopri5, IntegrationError, IntegratorStats};
use super::params::{check, Number, ParameterError, PlantParameters};
use super::plant::{DecayMemo, PlantState, VoltageRamp};
use super::plant_ode::{PlantObserverSegment, PlantSegment};
use super::rosenbrock::{Rosenbrock4, StiffSystem};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Default relative tolerance of the plant integrator. With the default Rosenbrock method the
/// force then matches an independent tight-tolerance DOPRI5 run to a relative L2 error of
/// 5e-8 (exp1) and 1.5e-7 (exp2) for both presets, inside the ≤ 1e-6 of docs/model.md §4 with a
/// margin for other inputs (1e-5 would still give 4.3e-7). See `tests/core_physics.rs`.
pub const DEFAULT_TOLERANCE: f64 = 1e-6;

/// Input values at a communication point (docs/interface.md inputs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Inputs {
    /// x, m: relative displacement.
    pub x: f64,
    /// ẋ, m/s: relative velocity.
    pub xdot: f64,
    /// v, V: command voltage (negative values act as 0).
    pub v: f64,
    /// F_measured, N: the identifier's target when the source is [`ForceSource::Measured`].
    pub f_measured: f64,
    /// F_desired, N: the force a controller wants; only `v_inverse` uses it (docs/model.md §8).
    pub f_desired: f64,
}

/// The shape of [`Inputs`] in FMU-state formats 1 and 2 (before `F_desired`).
#[derive(Clone, Copy, Deserialize)]
pub(crate) struct InputsV2 {
    x: f64,
    xdot: f64,
    v: f64,
    f_measured: f64,
}

impl From<InputsV2> for Inputs {
    fn from(i: InputsV2) -> Self {
        Inputs {
            x: i.x,
            xdot: i.xdot,
            v: i.v,
            f_measured: i.f_measured,
            f_desired: 0.0,
        }
    }
}

/// First time derivatives of the inputs for the next step (`fmi2SetRealInputDerivatives`,
/// order 1). `x` has none of its own: it follows ẋ (docs/model.md §4).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InputDerivatives {
    /// d(ẋ)/dt = ẍ, m/s².
    pub xdot: f64,
    /// dv/dt, V/s.
    pub v: f64,
    /// dF_measured/dt, N/s.
    pub f_measured: f64,
}

impl InputDerivatives {
    fn is_zero(&self) -> bool {
        self.xdot == 0.0 && self.v == 0.0 && self.f_measured == 0.0
    }
}

/// Everything that configures a run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Config {
    /// Bouc-Wen plant, Eqs. (1)-(3).
    pub plant: PlantParameters,
    /// Identifier settings: the paper's LuGre identifier (docs/model.md §3), and what both
    /// identifier models share (λ, Ts, force source, freezing, dead zone).
    pub identifier: IdentifierSettings,
    /// Relative tolerance of the plant integrator.
    pub tolerance: f64,
    /// The plant integrator.
    pub method: Method,
    /// Which identified model runs.
    pub identifier_model: IdentifierModel,
    /// The observer bank's settings (docs/model.md §7), used when `identifier_model` is the bank.
    pub bank: BankSettings,
    /// The Bouc-Wen bank's settings (docs/model.md §8), used when `identifier_model` is it.
    pub bw: BwSettings,
    /// Upper end of `v_inverse`'s range, V (tunable).
    pub v_max: f64,
}

/// Default of [`Config::v_max`]: the highest voltage of the paper's experiments.
pub const V_MAX_DEFAULT: f64 = 2.25;

/// The shape of [`Config`] in FMU-state format version 2 (before the Bouc-Wen bank): such
/// states decode with the Bouc-Wen bank's defaults.
#[derive(Deserialize)]
pub(crate) struct ConfigV2 {
    plant: PlantParameters,
    identifier: IdentifierSettings,
    tolerance: f64,
    method: Method,
    identifier_model: IdentifierModel,
    bank: BankSettings,
}

impl From<ConfigV2> for Config {
    fn from(c: ConfigV2) -> Self {
        Config {
            plant: c.plant,
            identifier: c.identifier,
            tolerance: c.tolerance,
            method: c.method,
            identifier_model: c.identifier_model,
            bank: c.bank,
            ..Config::default()
        }
    }
}

/// The shape of [`Config`] in FMU-state format version 1 (before the observer bank): such
/// states decode into the paper's identifier with the bank's defaults.
#[derive(Deserialize)]
pub(crate) struct ConfigV1 {
    plant: PlantParameters,
    identifier: IdentifierSettings,
    tolerance: f64,
    method: Method,
}

impl From<ConfigV1> for Config {
    fn from(c: ConfigV1) -> Self {
        Config {
            plant: c.plant,
            identifier: c.identifier,
            tolerance: c.tolerance,
            method: c.method,
            ..Config::default()
        }
    }
}

/// Error-controlled integrators for the plant (both honour the tolerance of docs/model.md §4).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Method {
    /// Shampine's Rosenbrock 4(3), linearly implicit: the step is set by accuracy, not by
    /// the plant's stiffness (the default).
    #[default]
    Rosenbrock,
    /// Dormand-Prince 5(4), explicit: an independent method for cross-checks.
    DormandPrince,
}

impl Method {
    /// The method's name for the CLI.
    pub fn name(self) -> &'static str {
        match self {
            Method::Rosenbrock => "rosenbrock4",
            Method::DormandPrince => "dopri5",
        }
    }

    /// The method with this name.
    pub fn from_name(name: &str) -> Option<Self> {
        [Method::Rosenbrock, Method::DormandPrince]
            .into_iter()
            .find(|m| m.name() == name)
    }
}

impl Default for Config {
    fn default() -> Self {
        Config {
            plant: PlantParameters::default(),
            identifier: IdentifierSettings::default(),
            tolerance: DEFAULT_TOLERANCE,
            method: Method::default(),
            identifier_model: IdentifierModel::default(),
            bank: BankSettings::default(),
            bw: BwSettings::default(),
            v_max: V_MAX_DEFAULT,
        }
    }
}

/// v_max must be finite and ≥ 0 (also checked when it is tuned during a run).
pub(crate) fn check_v_max(v_max: f64) -> Result<(), ParameterError> {
    check("v_max", v_max, ">= 0 and finite", |v| {
        (0.0..=f64::MAX).contains(&v)
    })
}

impl Config {
    /// The settings of every identifier, for [`Running`]'s methods.
    #[inline(always)]
    pub(crate) fn identifiers(&self) -> Settings<'_> {
        Settings {
            shared: &self.identifier,
            bank: &self.bank,
            bw: &self.bw,
        }
    }

    /// Validates every parameter; the error names the first bad one and its valid range.
    pub fn validate(&self) -> Result<(), ParameterError> {
        self.plant.validate()?;
        self.identifier.validate()?;
        self.bank.validate()?;
        self.bw.validate()?;
        check_v_max(self.v_max)?;
        check("tolerance", self.tolerance, "in [1e-14, 1e-2]", |v| {
            (1e-14..=1e-2).contains(&v)
        })
    }
}

/// All outputs of docs/interface.md at the current time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outputs {
    /// F, N: plant force, Eq. (1c), with the current inputs.
    pub f: f64,
    /// F̂, N: a-priori prediction at the latest sample.
    pub f_hat: f64,
    /// Target minus F̂ at the latest sample, N.
    pub f_error: f64,
    /// θ̂, Eq. (7).
    pub theta: [f64; 4],
    /// σ0, N/(m·V), Eq. (17).
    pub sigma0: f64,
    /// σ1, N·s/m, Eq. (17a).
    pub sigma1: f64,
    /// a0, V/N, Eq. (17b).
    pub a0: f64,
    /// a1, 1/V, Eq. (17c).
    pub a1: f64,
    /// ẑ, m.
    pub z_hat: f64,
    /// z, m.
    pub z: f64,
    /// y, m.
    pub y: f64,
    /// u, V.
    pub u: f64,
    /// The bank's θ̂ in physical units, docs/model.md §7 order (0 for the paper's model).
    pub bank_theta: [f64; TERMS],
    /// Steady-sliding yield force at the latest sample's v, N.
    pub yield_force: f64,
    /// Steady-sliding (post-yield) damping at the latest sample's v, N·s/m.
    pub post_yield_damping: f64,
    /// Identified stiffness k, N/m (0 for the paper's model).
    pub stiffness_hat: f64,
    /// Identified force offset f0, N (0 for the paper's model).
    pub force_offset: f64,
    /// F̂ at v = 0 for the current inputs and observer state(s), N.
    pub f_hat_v0: f64,
    /// ∂F̂/∂v at the same point, N/V.
    pub df_hat_dv: f64,
    /// The Bouc-Wen bank's θ̂ of the reported model in physical units, docs/model.md §8 order
    /// (0 for the other models).
    pub bw_theta: [f64; bw::TERMS],
    /// ρ of the reported model, m/(N·s) (0 for the other models).
    pub bw_rho: f64,
    /// Index m* of the reported model, 1-based (0 for the other models).
    pub bw_selected: i32,
    /// The voltage the identified model uses at the next sample, V: û (Bouc-Wen bank) or v.
    pub u_hat: f64,
    /// d²F̂_ss/dv², N/V² (0 for models 1 and 2).
    pub d2f_hat_dv2: f64,
    /// The voltage in [0, v_max] whose steady force is nearest `F_desired` (docs/model.md §8).
    pub v_inverse: f64,
}

/// Number of outputs of docs/interface.md.
pub const OUTPUT_COUNT: usize = 15 + TERMS + 6 + bw::TERMS + 5;

/// Where the outputs after the observer bank's start in [`Outputs::values`].
const BW_OUTPUTS: usize = 15 + TERMS + 6;

impl Outputs {
    /// The interface names of the outputs, in the order of [`Outputs::values`] (the order of
    /// the model description).
    pub const NAMES: [&'static str; OUTPUT_COUNT] = [
        "F",
        "F_hat",
        "F_error",
        "theta1",
        "theta2",
        "theta3",
        "theta4",
        "sigma0",
        "sigma1",
        "a0",
        "a1",
        "z_hat",
        "z",
        "y",
        "u",
        "bank_theta_1",
        "bank_theta_2",
        "bank_theta_3",
        "bank_theta_4",
        "bank_theta_5",
        "bank_theta_6",
        "bank_theta_7",
        "bank_theta_8",
        "bank_theta_9",
        "bank_theta_10",
        "bank_theta_11",
        "bank_theta_12",
        "bank_theta_13",
        "bank_theta_14",
        "bank_theta_15",
        "bank_theta_16",
        "bank_theta_17",
        "bank_theta_18",
        "bank_theta_19",
        "bank_theta_20",
        "yield_force",
        "post_yield_damping",
        "stiffness_hat",
        "force_offset",
        "F_hat_v0",
        "dF_hat_dv",
        "bw_theta_1",
        "bw_theta_2",
        "bw_theta_3",
        "bw_theta_4",
        "bw_theta_5",
        "bw_theta_6",
        "bw_theta_7",
        "bw_theta_8",
        "bw_theta_9",
        "bw_theta_10",
        "bw_theta_11",
        "bw_theta_12",
        "bw_theta_13",
        "bw_theta_14",
        "bw_theta_15",
        "bw_theta_16",
        "bw_theta_17",
        "bw_theta_18",
        "bw_theta_19",
        "bw_theta_20",
        "bw_theta_21",
        "bw_theta_22",
        "bw_theta_23",
        "bw_rho",
        "bw_selected",
        "u_hat",
        "d2F_hat_dv2",
        "v_inverse",
    ];

    /// Every output, in the order of [`Outputs::NAMES`].
    pub fn values(&self) -> [f64; OUTPUT_COUNT] {
        let mut v = [0.0; OUTPUT_COUNT];
        v[..15].copy_from_slice(&[
            self.f,
            self.f_hat,
            self.f_error,
            self.theta[0],
            self.theta[1],
            self.theta[2],
            self.theta[3],
            self.sigma0,
            self.sigma1,
            self.a0,
            self.a1,
            self.z_hat,
            self.z,
            self.y,
            self.u,
        ]);
        v[15..15 + TERMS].copy_from_slice(&self.bank_theta);
        v[15 + TERMS..BW_OUTPUTS].copy_from_slice(&[
            self.yield_force,
            self.post_yield_damping,
            self.stiffness_hat,
            self.force_offset,
            self.f_hat_v0,
            self.df_hat_dv,
        ]);
        v[BW_OUTPUTS..BW_OUTPUTS + bw::TERMS].copy_from_slice(&self.bw_theta);
        v[BW_OUTPUTS + bw::TERMS..].copy_from_slice(&[
            self.bw_rho,
            f64::from(self.bw_selected),
            self.u_hat,
            self.d2f_hat_dv2,
            self.v_inverse,
        ]);
        v
    }

    /// The output with this interface name.
    pub fn get(&self, name: &str) -> Option<f64> {
        let k = Self::NAMES.iter().position(|n| *n == name)?;
        Some(self.values()[k])
    }
}

impl Default for Outputs {
    fn default() -> Self {
        Outputs {
            f: 0.0,
            f_hat: 0.0,
            f_error: 0.0,
            theta: [0.0; 4],
            sigma0: 0.0,
            sigma1: 0.0,
            a0: 0.0,
            a1: 0.0,
            z_hat: 0.0,
            z: 0.0,
            y: 0.0,
            u: 0.0,
            bank_theta: [0.0; TERMS],
            yield_force: 0.0,
            post_yield_damping: 0.0,
            stiffness_hat: 0.0,
            force_offset: 0.0,
            f_hat_v0: 0.0,
            df_hat_dv: 0.0,
            bw_theta: [0.0; bw::TERMS],
            bw_rho: 0.0,
            bw_selected: 0,
            u_hat: 0.0,
            d2f_hat_dv2: 0.0,
            v_inverse: 0.0,
        }
    }
}

/// Why a call into the simulation was refused. The state is unchanged after an error.
#[derive(Clone, Debug, PartialEq)]
pub enum SimulationError {
    /// An input that must be finite is not.
    NonFiniteInput {
        /// The input's interface name.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// An input beyond ±[`INPUT_LIMIT`]: the forces would overflow.
    InputOutOfRange {
        /// The input's interface name.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A step that would carry an input beyond ±[`INPUT_LIMIT`] by its end (x by ẋ, the
    /// others by their derivatives).
    ExtrapolatedOutOfRange {
        /// The input's interface name.
        name: &'static str,
        /// Its value extrapolated to the end of the step.
        value: f64,
        /// The step size, s.
        h: f64,
    },
    /// A communication step size that is not finite and positive.
    InvalidStepSize(f64),
    /// A step that would take more than [`MAX_SAMPLES_PER_STEP`] identifier samples.
    StepTooLong {
        /// The step size, s.
        h: f64,
        /// The identifier's sample period, s.
        sample_period: f64,
    },
    /// A step from a communication point that is not the current time.
    NotTheCurrentTime {
        /// The master's communication point, s.
        t: f64,
        /// The simulation's time, s.
        time: f64,
    },
    /// A restored state that no run can reach (e.g. a forged snapshot).
    InconsistentState(&'static str),
    /// A parameter outside its range.
    Parameter(ParameterError),
    /// The plant integrator failed (inputs far outside the device's range).
    Integration(IntegrationError),
}

impl fmt::Display for SimulationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimulationError::NonFiniteInput { name, value } => {
                write!(f, "input {name} = {} is not finite", Number(*value))
            }
            SimulationError::InputOutOfRange { name, value } => write!(
                f,
                "input {name} = {} is beyond ±{INPUT_LIMIT:e}, where the model's forces \
                 would overflow (SI units: m, m/s, V, N)",
                Number(*value)
            ),
            SimulationError::ExtrapolatedOutOfRange { name, value, h } => write!(
                f,
                "input {name}, extrapolated over the step (x by xdot, the others by their \
                 derivatives), reaches {} at the end of a step of {} s, beyond \
                 ±{INPUT_LIMIT:e}, where the model's forces would overflow (SI units: m, m/s, \
                 V, N)",
                Number(*value),
                Number(*h)
            ),
            SimulationError::InconsistentState(what) => write!(f, "inconsistent state: {what}"),
            SimulationError::NotTheCurrentTime { t, time } => write!(
                f,
                "currentCommunicationPoint = {} is not the FMU's time {} (steps must follow \
                 each other; to go back, use fmi2SetFMUstate)",
                Number(*t),
                Number(*time)
            ),
            SimulationError::StepTooLong { h, sample_period } => write!(
                f,
                "a step of {} s would take {:.3e} identifier samples of {} s \
                 (at most {MAX_SAMPLES_PER_STEP:e} per step): split it",
                Number(*h),
                h / sample_period,
                Number(*sample_period)
            ),
            SimulationError::InvalidStepSize(h) => {
                write!(
                    f,
                    "communication step size {} must be finite and > 0",
                    Number(*h)
                )
            }
            SimulationError::Parameter(e) => e.fmt(f),
            SimulationError::Integration(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for SimulationError {}

impl From<ParameterError> for SimulationError {
    fn from(e: ParameterError) -> Self {
        SimulationError::Parameter(e)
    }
}

/// Conditions worth one log line each; [`Simulation::take_warnings`] hands them out once.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Warnings {
    /// A negative voltage was set and treated as 0 (reported once per run).
    pub negative_voltage: bool,
    /// Samples skipped since the last report because the target force was not finite.
    pub skipped_samples: u64,
}

impl Warnings {
    /// Whether there is anything to report.
    #[inline]
    pub fn any(&self) -> bool {
        self.negative_voltage || self.skipped_samples > 0
    }
}

/// Accumulates the identifier's a-priori error over a time window (for the force NRMSE).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ErrorWindow {
    /// Window start, s (inclusive).
    pub from: f64,
    /// Window end, s (inclusive).
    pub to: f64,
    /// Σ (F − F̂)² over samples in the window.
    pub sum_squared_error: f64,
    /// Σ F² over samples in the window.
    pub sum_squared_target: f64,
    /// Number of samples in the window.
    pub count: u64,
}

impl ErrorWindow {
    /// An empty window over [from, to].
    pub fn new(from: f64, to: f64) -> Self {
        ErrorWindow {
            from,
            to,
            ..Default::default()
        }
    }

    /// RMS(F − F̂)/RMS(F) over the window (0 when empty).
    pub fn nrmse(&self) -> f64 {
        if self.count == 0 || self.sum_squared_target == 0.0 {
            0.0
        } else {
            (self.sum_squared_error / self.sum_squared_target).sqrt()
        }
    }
}

/// Plant + identifier + time: the whole state of a run. `Clone` and serde give FMU snapshots.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Simulation {
    config: Config,
    run: Run,
    /// The running identifier's state beyond the paper's (the banks'), exactly the variant of
    /// the configuration's model. Kept apart from [`Run`] so that the per-step rollback copy
    /// of a paper-identifier run stays small (the bank's covariance alone is 3.2 kB, the
    /// Bouc-Wen bank's 25 kB).
    model: Running,
    /// The Bouc-Wen bank's samples of the current step, and room for its rollback copy.
    #[serde(skip)]
    pending: Pending,
    /// The voltage filter's e^(−η·τ) of the latest segments.
    #[serde(skip)]
    decay: DecayMemo,
}

/// What a step changes, but the banks' states: the per-step rollback copy. Serialized as if its
/// fields were [`Simulation`]'s (postcard writes a nested struct's fields in line).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Run {
    t_start: f64,
    time: f64,
    inputs: Inputs,
    derivatives: InputDerivatives,
    plant: PlantState,
    identifier: Identifier,
    /// k of the next identifier sample t_start + k·Ts.
    next_sample: u64,
    integrator: PlantIntegrator,
    stats: IntegratorStats,
    warnings: Warnings,
    negative_voltage_reported: bool,
    error_window: Option<ErrorWindow>,
    /// The (non-negative) voltage of the latest identifier sample, `None` before the first.
    sample_voltage: Option<f64>,
}

/// The Bouc-Wen bank's samples wait for the step's plant integration to succeed (its
/// identifier does not feed back into the plant): on a failed step nothing was changed, without
/// copying 25 kB of state per step. This many fit; a step with more (a step longer than 16
/// sample periods) copies the bank first.
pub const PENDING_SAMPLES: usize = 16;

/// One sample of the Bouc-Wen bank, waiting for the end of the step's plant integration.
#[derive(Clone, Copy, Debug, Default)]
struct PendingSample {
    t_sample: f64,
    x: f64,
    xdot: f64,
    v: f64,
    target: f64,
}

/// The samples of the current step that wait (see [`PENDING_SAMPLES`]), and a copy of the bank
/// for a step whose samples cannot all wait (allocated the first time one is needed). Between
/// steps it holds nothing: not part of the state, equal to any other, and cloned empty. It
/// lives in the simulation so that a step initializes none of it.
#[derive(Debug, Default)]
struct Pending {
    samples: [PendingSample; PENDING_SAMPLES],
    count: usize,
    /// Whether `rollback` holds the bank as it was before this step's first applied sample.
    copied: bool,
    rollback: Option<Box<BwIdentifier>>,
}

impl Clone for Pending {
    fn clone(&self) -> Self {
        Pending::default()
    }
}

impl PartialEq for Pending {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The shape of [`Run`] in FMU-state formats 1 and 2 (`Inputs` without `F_desired`).
#[derive(Deserialize)]
pub(crate) struct RunV2 {
    t_start: f64,
    time: f64,
    inputs: InputsV2,
    derivatives: InputDerivatives,
    plant: PlantState,
    identifier: Identifier,
    next_sample: u64,
    integrator: PlantIntegrator,
    stats: IntegratorStats,
    warnings: Warnings,
    negative_voltage_reported: bool,
    error_window: Option<ErrorWindow>,
    sample_voltage: Option<f64>,
}

impl From<RunV2> for Run {
    fn from(r: RunV2) -> Self {
        Run {
            t_start: r.t_start,
            time: r.time,
            inputs: r.inputs.into(),
            derivatives: r.derivatives,
            plant: r.plant,
            identifier: r.identifier,
            next_sample: r.next_sample,
            integrator: r.integrator,
            stats: r.stats,
            warnings: r.warnings,
            negative_voltage_reported: r.negative_voltage_reported,
            error_window: r.error_window,
            sample_voltage: r.sample_voltage,
        }
    }
}

/// The shape of [`Simulation`] in FMU-state format version 2 (before the Bouc-Wen bank).
#[derive(Deserialize)]
pub(crate) struct SimulationV2 {
    config: ConfigV2,
    run: RunV2,
    bank: Option<BankIdentifier>,
}

impl From<SimulationV2> for Simulation {
    fn from(s: SimulationV2) -> Self {
        Simulation {
            config: s.config.into(),
            run: s.run.into(),
            model: match s.bank {
                Some(bank) => Running::Bank(bank),
                None => Running::Paper,
            },
            pending: Pending::default(),
            decay: DecayMemo::default(),
        }
    }
}

/// The shape of [`Simulation`] in FMU-state format version 1 (before the observer bank).
#[derive(Deserialize)]
pub(crate) struct SimulationV1 {
    config: ConfigV1,
    t_start: f64,
    time: f64,
    inputs: InputsV2,
    derivatives: InputDerivatives,
    plant: PlantState,
    identifier: Identifier,
    next_sample: u64,
    integrator: PlantIntegrator,
    stats: IntegratorStats,
    warnings: Warnings,
    negative_voltage_reported: bool,
    error_window: Option<ErrorWindow>,
}

impl From<SimulationV1> for Simulation {
    fn from(s: SimulationV1) -> Self {
        // Format 1 did not keep the latest sample's voltage: it is that of the sample before
        // the current time, with the inputs of this step's start (exact when the
        // communication points are sample instants, as they are with the default step).
        let sample_voltage = (s.next_sample > 0).then(|| s.inputs.v.max(0.0));
        let run = Run {
            t_start: s.t_start,
            time: s.time,
            inputs: s.inputs.into(),
            derivatives: s.derivatives,
            plant: s.plant,
            identifier: s.identifier,
            next_sample: s.next_sample,
            integrator: s.integrator,
            stats: s.stats,
            warnings: s.warnings,
            negative_voltage_reported: s.negative_voltage_reported,
            error_window: s.error_window,
            sample_voltage,
        };
        Simulation {
            config: s.config.into(),
            run,
            model: Running::Paper,
            pending: Pending::default(),
            decay: DecayMemo::default(),
        }
    }
}

/// The configured method with its step-size memory.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct PlantIntegrator {
    dopri5: Dopri5,
    rosenbrock: Rosenbrock4,
}

impl PlantIntegrator {
    fn new(config: &Config) -> Self {
        PlantIntegrator {
            dopri5: Dopri5::new(config.tolerance),
            rosenbrock: Rosenbrock4::new(config.tolerance),
        }
    }

    fn integrate<S: StiffSystem<N>, const N: usize>(
        &mut self,
        method: Method,
        system: &S,
        duration: f64,
        y: &mut [f64; N],
        scale: &[f64; N],
        stats: &mut IntegratorStats,
    ) -> Result<(), IntegrationError> {
        if duration < EULER_SEGMENT {
            let f = system.rhs(0.0, y);
            stats.rhs_evaluations += 1;
            for (yi, fi) in y.iter_mut().zip(f) {
                *yi += duration * fi;
            }
            return if y.iter().all(|v| v.is_finite()) {
                Ok(())
            } else {
                Err(IntegrationError::NonFinite)
            };
        }
        match method {
            Method::Rosenbrock => self.rosenbrock.integrate(system, duration, y, scale, stats),
            Method::DormandPrince => self.dopri5.integrate(system, duration, y, scale, stats),
        }
    }
}

/// Most identifier samples one step may take (≈ 10 s of computing): a longer step is refused
/// instead of keeping the importer waiting for hours.
pub const MAX_SAMPLES_PER_STEP: f64 = 1e7;

/// Largest |input| accepted (m, m/s, V, N): twelve orders of magnitude beyond any MR damper,
/// and far enough below f64's range that the forces (products of inputs and coefficients up to
/// ~1e7) stay finite.
pub const INPUT_LIMIT: f64 = 1e12;

/// Segments shorter than this (s) are advanced by one explicit Euler step: far below the
/// plant's fastest time constant even for extreme inputs, and the implicit method's 1/(γ·h)
/// would overflow for subnormal h.
const EULER_SEGMENT: f64 = 1e-12;

/// Relative distance (to max(1, |t|)) within which a master's communication point counts as the
/// current time ([`Simulation::step_from`]; masters that accumulate t += h drift by rounding).
pub const COMMUNICATION_POINT_TOLERANCE: f64 = 1e-9;

/// Samples within this fraction of Ts of a step's end belong to the next step (docs/model.md §4).
const SAMPLE_TIME_TOLERANCE: f64 = 1e-9;

impl Simulation {
    /// A run starting at `t_start` with the inputs at `t_start` (so that y(0) = x(0),
    /// docs/model.md §1).
    pub fn new(config: Config, t_start: f64, inputs: Inputs) -> Result<Self, SimulationError> {
        config.validate()?;
        check("startTime", t_start, "a finite time", |_| true)?;
        let run = Run {
            integrator: PlantIntegrator::new(&config),
            identifier: Identifier::new(&config.identifier),
            t_start,
            time: t_start,
            inputs: Inputs::default(),
            derivatives: InputDerivatives::default(),
            plant: PlantState::initial(0.0),
            next_sample: 0,
            stats: IntegratorStats::default(),
            warnings: Warnings::default(),
            negative_voltage_reported: false,
            error_window: None,
            sample_voltage: None,
        };
        let model = Running::new(config.identifier_model, config.identifiers());
        let pending = Pending {
            rollback: match &model {
                Running::BoucWen(bw) => Some(bw.clone()),
                _ => None,
            },
            ..Pending::default()
        };
        let mut sim = Simulation {
            config,
            run,
            model,
            pending,
            decay: DecayMemo::default(),
        };
        sim.set_inputs(inputs)?;
        sim.run.plant = PlantState::initial(inputs.x);
        Ok(sim)
    }

    /// The configuration of this run.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The configuration, writable: for tests that forge inconsistent states.
    #[cfg(test)]
    pub(crate) fn config_mut_for_tests(&mut self) -> &mut Config {
        &mut self.config
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.run.time
    }

    /// The inputs as they stand now (as set, or extended to the end of the last step).
    pub fn inputs(&self) -> Inputs {
        self.run.inputs
    }

    /// Plant state.
    pub fn plant_state(&self) -> PlantState {
        self.run.plant
    }

    /// The paper identifier's state (θ̂, P, ẑ, …); at its start values when another model runs.
    pub fn identifier(&self) -> &Identifier {
        &self.run.identifier
    }

    /// The observer bank's state, when the configuration selects it (docs/model.md §7).
    pub fn bank(&self) -> Option<&BankIdentifier> {
        match &self.model {
            Running::Bank(b) => Some(b),
            _ => None,
        }
    }

    /// The Bouc-Wen bank's state, when the configuration selects it (docs/model.md §8).
    pub fn bw(&self) -> Option<&BwIdentifier> {
        match &self.model {
            Running::BoucWen(b) => Some(b),
            _ => None,
        }
    }

    /// F̂ of the running identifier at the latest sample (a-priori prediction), N.
    #[inline]
    pub fn f_hat(&self) -> f64 {
        self.model.f_hat(&self.run.identifier)
    }

    /// Target minus F̂ of the running identifier at the latest sample, N.
    #[inline]
    pub fn f_error(&self) -> f64 {
        self.model.f_error(&self.run.identifier)
    }

    /// The running identifier's samples: (processed, skipped, in the dead zone).
    pub fn sample_counts(&self) -> (u64, u64, u64) {
        self.model.sample_counts(&self.run.identifier)
    }

    /// The bank's θ̂ in physical units (docs/model.md §7 order; θ̂(0) before the first sample),
    /// `None` with the other identifiers.
    pub fn bank_theta(&self) -> Option<[f64; TERMS]> {
        let bank = self.bank()?;
        Some(if bank.samples == 0 {
            self.config.bank.theta_start
        } else {
            bank.theta(&self.config.bank)
        })
    }

    /// Term `i` of [`Simulation::bank_theta`] alone (0 with the other identifiers).
    #[inline]
    pub fn bank_theta_term(&self, i: usize) -> f64 {
        match &self.model {
            Running::Bank(bank) if bank.samples == 0 => self.config.bank.theta_start[i],
            Running::Bank(bank) => bank.theta_term(&self.config.bank, i),
            _ => 0.0,
        }
    }

    /// The Bouc-Wen bank's θ̂ of the reported model in physical units (docs/model.md §8 order;
    /// θ̂(0) before the first sample), `None` with the other identifiers.
    pub fn bw_theta(&self) -> Option<[f64; bw::TERMS]> {
        let b = self.bw()?;
        Some(std::array::from_fn(|i| self.bw_theta_term(b, i)))
    }

    /// Term `i` of [`Simulation::bw_theta`] alone (0 with the other identifiers).
    #[inline]
    pub fn bw_theta_of(&self, i: usize) -> f64 {
        self.bw().map_or(0.0, |b| self.bw_theta_term(b, i))
    }

    fn bw_theta_term(&self, b: &BwIdentifier, i: usize) -> f64 {
        if b.samples == 0 {
            self.config.bw.theta_start[i]
        } else {
            b.theta_term(b.reported, i)
        }
    }

    /// ρ of the Bouc-Wen bank's reported model, m/(N·s) (0 with the other identifiers).
    pub fn bw_rho(&self) -> f64 {
        self.bw().map_or(0.0, |b| self.config.bw.rhos[b.reported])
    }

    /// The Bouc-Wen bank's reported model m*, 1-based (0 with the other identifiers).
    pub fn bw_selected(&self) -> i32 {
        self.bw().map_or(0, |b| b.reported as i32 + 1)
    }

    /// The voltage of the latest identifier sample (non-negative), `None` before the first.
    pub fn sample_voltage(&self) -> Option<f64> {
        self.run.sample_voltage
    }

    /// The steady-voltage map (docs/model.md §8) at the current inputs x, ẋ, the observer
    /// state(s) at the current time and the latest θ̂: F̂_ss([`Simulation::u_hat`]) is the
    /// prediction the next sample makes when it falls at the current time.
    #[inline]
    pub fn steady_map(&self) -> SteadyMap {
        let i = &self.run.inputs;
        self.model
            .steady_map(&self.run.identifier, self.config.identifiers(), i.x, i.xdot)
    }

    /// The earlier name of [`Simulation::steady_map`] (models 1 and 2: F̂ affine in v).
    #[inline]
    pub fn inverse_model(&self) -> SteadyMap {
        self.steady_map()
    }

    /// The voltage the identified model uses at the next sample: û for the Bouc-Wen bank, the
    /// current input v (non-negative) for the others.
    #[inline]
    pub fn u_hat(&self) -> f64 {
        self.model.u_hat(self.run.inputs.v)
    }

    /// The force the identifier fits at the current point: the plant's F (Eq. 1c) or the
    /// `F_measured` input.
    pub fn fitted_force(&self) -> f64 {
        match self.config.identifier.source {
            ForceSource::Plant => self.force(),
            ForceSource::Measured => self.run.inputs.f_measured,
        }
    }

    /// `v_inverse` (docs/model.md §8): the voltage in [0, v_max] whose steady force is nearest
    /// the `F_desired` input, with the clipped-optimal fallback where the map is flat.
    pub fn v_inverse(&self) -> f64 {
        self.steady_map().v_inverse(
            self.run.inputs.f_desired,
            self.config.v_max,
            self.fitted_force(),
        )
    }

    /// Steady-sliding yield force, post-yield damping, stiffness and offset of the running
    /// identifier's model at the latest sample's voltage as the model used it (v, or û for the
    /// Bouc-Wen bank; all 0 before the first sample).
    #[inline(always)]
    pub fn recovered_sliding(&self) -> SlidingValues {
        let Some(v) = self.run.sample_voltage else {
            return SlidingValues::default();
        };
        self.model.sliding(
            &self.run.identifier,
            self.config.identifiers(),
            self.model.model_voltage(v),
        )
    }

    /// The sliding quantities of the running model at a voltage of the caller's (the recovered
    /// F_y(v) and c(v) of docs/model.md §7-8 as curves).
    pub fn sliding_at(&self, v: f64) -> SlidingValues {
        self.model
            .sliding(&self.run.identifier, self.config.identifiers(), v)
    }

    /// Work done by the plant integrator so far.
    pub fn integrator_stats(&self) -> IntegratorStats {
        self.run.stats
    }

    /// Every input within ±[`INPUT_LIMIT`], and finite except a NaN F_measured (a dropout).
    /// One expression: `|value| <= limit` is false for NaN and ±∞.
    #[inline]
    fn inputs_acceptable(inputs: &Inputs) -> bool {
        Self::moving_inputs_acceptable(inputs) && inputs.f_desired.abs() <= INPUT_LIMIT
    }

    /// [`Simulation::inputs_acceptable`] for the inputs a step extends (F_desired is held: it
    /// was checked when it was set).
    #[inline]
    fn moving_inputs_acceptable(inputs: &Inputs) -> bool {
        inputs.x.abs() <= INPUT_LIMIT
            && inputs.xdot.abs() <= INPUT_LIMIT
            && inputs.v.abs() <= INPUT_LIMIT
            && (inputs.f_measured.abs() <= INPUT_LIMIT || inputs.f_measured.is_nan())
    }

    /// Which input a step would carry out of range: the one [`Simulation::input_error`]
    /// names, as the end of an extrapolation.
    #[cold]
    fn extrapolation_error(end: Inputs, h: f64) -> SimulationError {
        match Self::input_error(end) {
            SimulationError::NonFiniteInput { name, value }
            | SimulationError::InputOutOfRange { name, value } => {
                SimulationError::ExtrapolatedOutOfRange { name, value, h }
            }
            other => other,
        }
    }

    /// What is wrong with inputs that [`Simulation::set_inputs`] refuses.
    #[cold]
    fn input_error(inputs: Inputs) -> SimulationError {
        for (name, value) in [
            ("x", inputs.x),
            ("xdot", inputs.xdot),
            ("v", inputs.v),
            ("F_desired", inputs.f_desired),
        ] {
            if !value.is_finite() {
                return SimulationError::NonFiniteInput { name, value };
            }
        }
        for (name, value) in [
            ("x", inputs.x),
            ("xdot", inputs.xdot),
            ("v", inputs.v),
            ("F_measured", inputs.f_measured),
            ("F_desired", inputs.f_desired),
        ] {
            if value.abs() > INPUT_LIMIT {
                return SimulationError::InputOutOfRange { name, value };
            }
        }
        unreachable!("input_error is called for unacceptable inputs only")
    }

    /// Sets the inputs for the current communication point. x, ẋ, v and F_desired must be finite; a
    /// non-finite `F_measured` is a dropout: those samples are skipped (and reported). Every
    /// input must lie within ±[`INPUT_LIMIT`].
    pub fn set_inputs(&mut self, inputs: Inputs) -> Result<(), SimulationError> {
        if !Self::inputs_acceptable(&inputs) {
            return Err(Self::input_error(inputs));
        }
        if inputs.v < 0.0 && !self.run.negative_voltage_reported {
            self.run.negative_voltage_reported = true;
            self.run.warnings.negative_voltage = true;
        }
        self.run.inputs = inputs;
        Ok(())
    }

    /// Sets the input derivatives for the next step only (`fmi2SetRealInputDerivatives`).
    pub fn set_input_derivatives(
        &mut self,
        derivatives: InputDerivatives,
    ) -> Result<(), SimulationError> {
        for (name, value) in [
            ("der(xdot)", derivatives.xdot),
            ("der(v)", derivatives.v),
            ("der(F_measured)", derivatives.f_measured),
        ] {
            if !value.is_finite() {
                return Err(SimulationError::NonFiniteInput { name, value });
            }
        }
        self.run.derivatives = derivatives;
        Ok(())
    }

    /// The input derivatives that the next step will use.
    pub fn input_derivatives(&self) -> InputDerivatives {
        self.run.derivatives
    }

    /// Tunable: freezes (false) or resumes (true) the RLS update.
    pub fn set_identification_enabled(&mut self, enabled: bool) {
        self.config.identifier.enabled = enabled;
    }

    /// Tunable: the forgetting factor λ, in (0, 1].
    pub fn set_forgetting_factor(&mut self, lambda: f64) -> Result<(), SimulationError> {
        check_forgetting_factor(lambda)?;
        self.config.identifier.forgetting_factor = lambda;
        Ok(())
    }

    /// Tunable: the upper end of `v_inverse`'s range, V (≥ 0).
    pub fn set_v_max(&mut self, v_max: f64) -> Result<(), SimulationError> {
        check_v_max(v_max)?;
        self.config.v_max = v_max;
        Ok(())
    }

    /// Starts accumulating the a-priori force error of samples with time in [from, to].
    pub fn track_error(&mut self, from: f64, to: f64) {
        self.run.error_window = Some(ErrorWindow::new(from, to));
    }

    /// The accumulated error window, if tracking.
    pub fn error_window(&self) -> Option<&ErrorWindow> {
        self.run.error_window.as_ref()
    }

    /// Checks that a restored state (e.g. a deserialized FMU state) is one a run can reach:
    /// valid configuration, finite time and states, the next sample the first at or after the
    /// current time, a finite symmetric covariance with a positive diagonal.
    pub fn check_consistent(&self) -> Result<(), SimulationError> {
        self.config.validate()?;
        let bad = |what| Err(SimulationError::InconsistentState(what));
        if !(self.run.time.is_finite()
            && self.run.t_start.is_finite()
            && self.run.time >= self.run.t_start)
        {
            return bad("time");
        }
        let ts = self.config.identifier.sample_period;
        let next = self.run.t_start + self.run.next_sample as f64 * ts;
        let slack = SAMPLE_TIME_TOLERANCE * ts + 4.0 * f64::EPSILON * self.run.time.abs();
        if !(next >= self.run.time - slack && next < self.run.time + ts + slack) {
            return bad("the next identifier sample is not the first at or after the time");
        }
        if self.model.model() != self.config.identifier_model {
            return bad("the identifier's state does not match identifier_model");
        }
        if !self.model.is_consistent() {
            return bad("the observer bank's state is not finite, or its covariance not symmetric with a positive diagonal");
        }
        if !self
            .run
            .sample_voltage
            .map_or(true, |v| v.is_finite() && v >= 0.0)
        {
            return bad("the latest sample's voltage");
        }
        let p = &self.run.plant;
        let id = &self.run.identifier;
        let finite = [p.y, p.z, p.u, id.z_hat, id.f_hat, id.f_error]
            .iter()
            .chain(id.theta.iter())
            .chain(id.covariance.iter())
            .all(|v| v.is_finite());
        if !finite {
            return bad("a non-finite state");
        }
        let cov = id.covariance;
        if (0..4).any(|i| cov[(i, i)] <= 0.0) || cov != cov.transpose() {
            return bad("the covariance is not symmetric with a positive diagonal");
        }
        Ok(())
    }

    /// Whether [`Simulation::take_warnings`] has anything to report.
    #[inline]
    pub fn has_warnings(&self) -> bool {
        self.run.warnings.any()
    }

    /// Warnings since the last call (each reported once).
    pub fn take_warnings(&mut self) -> Warnings {
        std::mem::take(&mut self.run.warnings)
    }

    /// The plant force F at the current time (Eq. 1c).
    #[inline]
    pub fn force(&self) -> f64 {
        self.config
            .plant
            .force(&self.run.plant, self.run.inputs.x, self.run.inputs.xdot)
    }

    /// All outputs now. `F` uses the current inputs (it depends on x and ẋ through ẏ,
    /// docs/model.md §4); the identifier outputs are those of the latest sample.
    pub fn outputs(&self) -> Outputs {
        let id = &self.run.identifier;
        let r = &id.recovered;
        let sliding = self.recovered_sliding();
        let inverse = self.steady_map();
        Outputs {
            f: self.force(),
            f_hat: self.f_hat(),
            f_error: self.f_error(),
            theta: [id.theta[0], id.theta[1], id.theta[2], id.theta[3]],
            sigma0: r.sigma0,
            sigma1: r.sigma1,
            a0: r.a0,
            a1: r.a1,
            z_hat: id.z_hat,
            z: self.run.plant.z,
            y: self.run.plant.y,
            u: self.run.plant.u,
            bank_theta: self.bank_theta().unwrap_or([0.0; TERMS]),
            yield_force: sliding.yield_force,
            post_yield_damping: sliding.post_yield_damping,
            stiffness_hat: sliding.stiffness,
            force_offset: sliding.force_offset,
            f_hat_v0: inverse.f_hat_v0,
            df_hat_dv: inverse.df_hat_dv,
            bw_theta: self.bw_theta().unwrap_or([0.0; bw::TERMS]),
            bw_rho: self.bw_rho(),
            bw_selected: self.bw_selected(),
            u_hat: self.u_hat(),
            d2f_hat_dv2: inverse.d2f_hat_dv2,
            v_inverse: self.v_inverse(),
        }
    }

    /// Advances by one communication step of `h` seconds from the current time with the
    /// within-step input semantics of docs/model.md §4, processing the identifier samples in
    /// [t, t + h). Afterwards the inputs stand extended to t + h and the derivatives are 0.
    /// On error nothing changes.
    #[inline(always)]
    pub fn step(&mut self, h: f64) -> Result<(), SimulationError> {
        // finite and > 0 (false for NaN), in two comparisons
        if !(h > 0.0 && h <= f64::MAX) {
            return Err(SimulationError::InvalidStepSize(h));
        }
        let sample_period = self.config.identifier.sample_period;
        if h / sample_period > MAX_SAMPLES_PER_STEP {
            return Err(SimulationError::StepTooLong { h, sample_period });
        }
        // Inputs stay within ±INPUT_LIMIT throughout the step and as the next step's
        // starting inputs (x follows ẋ, the others their derivatives). The linear ones are
        // largest at an end; x, quadratic, moves at most |ẋ|·h from its ends. NaN only as a
        // dropout of F_measured.
        let end = self.inputs_at(h);
        if !Self::moving_inputs_acceptable(&end) {
            return Err(Self::extrapolation_error(end, h));
        }
        // On error nothing changes: the run is restored from a copy, and the bank (3.2 kB of
        // covariance) is copied only when it runs (`Copy`: one memcpy). The Bouc-Wen bank's
        // samples wait for the plant instead (`Pending`), and it is copied only in a step with
        // more samples than fit.
        let before = self.run.clone();
        let bank_before = match &self.model {
            Running::Bank(b) => Some(*b),
            _ => None,
        };
        match self.step_unchecked(h, end) {
            Ok(()) => {
                if self.pending.count > 0 || self.pending.copied {
                    self.apply_pending();
                    self.pending.copied = false;
                }
                Ok(())
            }
            Err(e) => {
                self.run = before;
                let p = &mut self.pending;
                match (&mut self.model, bank_before, &p.rollback) {
                    (Running::Bank(b), Some(saved), _) => *b = saved,
                    (Running::BoucWen(b), _, Some(saved)) if p.copied => **b = **saved,
                    _ => {}
                }
                p.count = 0;
                p.copied = false;
                Err(e)
            }
        }
    }

    /// [`Simulation::step`] from the communication point `t` of a master: the time is set to
    /// `t` first, so that the master's communication points, not the running sum of the step
    /// sizes, place the step among the identifier samples. (Summing a constant h drifts from
    /// i·h by far more than the samples' tolerance: at h = 0.25 ms by 1e-12 s after 5.5 s, and
    /// a sample then fell into the step before its own.) `t` must be within
    /// [`COMMUNICATION_POINT_TOLERANCE`]·max(1, |t|) of the current time (and within h/2); on
    /// error nothing changes.
    #[inline(always)]
    pub fn step_from(&mut self, t: f64, h: f64) -> Result<(), SimulationError> {
        let time = self.run.time;
        let scale = t.abs().max(1.0);
        if !((t - time).abs() <= COMMUNICATION_POINT_TOLERANCE * scale
            && (t - time).abs() <= 0.5 * h)
        {
            return Err(SimulationError::NotTheCurrentTime { t, time });
        }
        self.run.time = t;
        let result = self.step(h);
        if result.is_err() {
            self.run.time = time;
        }
        result
    }

    /// [`Simulation::step`] after its checks; `end` are the inputs extended to t + h.
    #[inline(always)]
    fn step_unchecked(&mut self, h: f64, end: Inputs) -> Result<(), SimulationError> {
        let t0 = self.run.time;
        let t_end = t0 + h;
        let ts = self.config.identifier.sample_period;
        let tolerance = SAMPLE_TIME_TOLERANCE * ts;
        let mut tau = 0.0;
        // A consistent state has at most ⌈h/Ts⌉ + 1 samples in a step; more means a state no run
        // can reach (a forged snapshot), which must not loop for ages.
        let max_samples = (h / ts).ceil() + 2.0;
        let mut samples = 0.0;
        loop {
            let t_sample = self.run.t_start + self.run.next_sample as f64 * ts;
            if t_sample >= t_end - tolerance {
                break;
            }
            samples += 1.0;
            if samples > max_samples {
                return Err(SimulationError::InconsistentState(
                    "the identifier's sample index lags the time",
                ));
            }
            let tau_sample = (t_sample - t0).clamp(tau, h);
            self.advance(tau, tau_sample)?;
            tau = tau_sample;
            self.sample(tau, t_sample);
            self.run.next_sample += 1;
        }
        self.advance(tau, h)?;
        self.run.inputs = end;
        self.run.derivatives = InputDerivatives::default();
        self.run.time = t_end;
        Ok(())
    }

    /// The inputs extended to τ seconds into the current step (docs/model.md §4).
    fn inputs_at(&self, tau: f64) -> Inputs {
        let i = &self.run.inputs;
        let d = &self.run.derivatives;
        Inputs {
            x: i.x + i.xdot * tau + 0.5 * d.xdot * tau * tau,
            xdot: i.xdot + d.xdot * tau,
            v: i.v + d.v * tau,
            f_measured: i.f_measured + d.f_measured * tau,
            f_desired: i.f_desired,
        }
    }

    /// One identifier sample at τ into the step (docs/model.md §3): its inputs and the force it
    /// fits. The Bouc-Wen bank's waits in `pending` for the end of the step's plant
    /// integration (see [`PENDING_SAMPLES`]); the others are applied at once.
    fn sample(&mut self, tau: f64, t_sample: f64) {
        let inputs = self.inputs_at(tau);
        let v = inputs.v.max(0.0);
        let target = match self.config.identifier.source {
            ForceSource::Plant => self
                .config
                .plant
                .force(&self.run.plant, inputs.x, inputs.xdot),
            ForceSource::Measured => inputs.f_measured,
        };
        self.run.sample_voltage = Some(v);
        if matches!(self.model, Running::BoucWen(_)) {
            self.queue_sample(PendingSample {
                t_sample,
                x: inputs.x,
                xdot: inputs.xdot,
                v,
                target,
            });
            return;
        }
        self.identify(t_sample, inputs.x, inputs.xdot, v, target);
    }

    /// The Bouc-Wen bank's sample, queued in `pending` (see [`PENDING_SAMPLES`]). Out of line:
    /// the other identifiers' per-sample path stays as short as it was before this one.
    #[inline(never)]
    fn queue_sample(&mut self, sample: PendingSample) {
        if let Running::BoucWen(bw) = &self.model {
            let pending = &mut self.pending;
            if pending.count == PENDING_SAMPLES {
                // Full: the waiting samples are applied now, the bank copied first (once per
                // step) so that a later failure in this step can still undo them.
                if !pending.copied {
                    match &mut pending.rollback {
                        Some(saved) => **saved = **bw,
                        None => pending.rollback = Some(bw.clone()),
                    }
                    pending.copied = true;
                }
                self.apply_pending();
            }
            let pending = &mut self.pending;
            pending.samples[pending.count] = sample;
            pending.count += 1;
        }
    }

    /// Applies the Bouc-Wen bank's waiting samples in order.
    fn apply_pending(&mut self) {
        for k in 0..self.pending.count {
            let s = self.pending.samples[k];
            self.identify(s.t_sample, s.x, s.xdot, s.v, s.target);
        }
        self.pending.count = 0;
    }

    /// The running identifier's sample with these inputs and target, and its bookkeeping
    /// (skipped samples, the NRMSE window).
    #[inline(always)]
    fn identify(&mut self, t_sample: f64, x: f64, xdot: f64, v: f64, target: f64) {
        let (error, skipped) = self.model.sample(
            &mut self.run.identifier,
            self.config.identifiers(),
            x,
            xdot,
            v,
            target,
        );
        self.run.warnings.skipped_samples += skipped;
        if let Some(w) = &mut self.run.error_window {
            if t_sample >= w.from && t_sample <= w.to && target.is_finite() {
                w.sum_squared_error += error * error;
                w.sum_squared_target += target * target;
                w.count += 1;
            }
        }
    }

    /// Integrates plant and observer from τa to τb within the current step.
    #[inline]
    fn advance(&mut self, tau_a: f64, tau_b: f64) -> Result<(), SimulationError> {
        let duration = tau_b - tau_a;
        if duration <= 0.0 {
            return Ok(());
        }
        self.advance_segment(tau_a, duration)
    }

    /// [`Simulation::advance`] over a segment of `duration` > 0 from τa. A function of its own
    /// so that an empty segment (one in every step at the default sample period) returns
    /// before this large function's prologue, whatever the register allocation of its body.
    fn advance_segment(&mut self, tau_a: f64, duration: f64) -> Result<(), SimulationError> {
        let start = self.inputs_at(tau_a);
        let p = &self.config.plant;
        let ramp = VoltageRamp {
            v0: if self.run.derivatives.v == 0.0 {
                start.v.max(0.0)
            } else {
                start.v
            },
            slope: self.run.derivatives.v,
        };
        // Nominal sizes in the error norm: lengths by the Bouc-Wen bound. u gets an infinite
        // scale, i.e. no say in the step size: it is replaced by its exact solution at the
        // segment's end (below), so its own local error never accumulates, and its effect on
        // y and z within the segment shows in their error estimates.
        let z_scale = p.z_bound();
        let u_scale = f64::INFINITY;
        let plant = PlantSegment {
            plant: p,
            x0: start.x,
            xdot0: start.xdot,
            xddot: self.run.derivatives.xdot,
            ramp,
        };
        let stats = &mut self.run.stats;
        let method = self.config.method;
        let paper = matches!(self.model, Running::Paper);
        if !paper || self.run.derivatives.is_zero() {
            let mut state = [self.run.plant.y, self.run.plant.z, self.run.plant.u];
            self.run
                .integrator
                .integrate(
                    method,
                    &plant,
                    duration,
                    &mut state,
                    &[z_scale, z_scale, u_scale],
                    stats,
                )
                .map_err(SimulationError::Integration)?;
            [self.run.plant.y, self.run.plant.z] = [state[0], state[1]];
            match &mut self.model {
                Running::Paper => self.run.identifier.advance_observer_held(
                    &self.config.identifier,
                    start.xdot,
                    ramp.v0,
                    duration,
                ),
                // The bank's rates are fixed: its observers have an exact solution for any
                // motion and are not integrated with the plant.
                Running::Bank(bank) if self.run.derivatives.xdot == 0.0 => {
                    bank.advance_held(&self.config.bank, start.xdot, duration)
                }
                Running::Bank(bank) => bank.advance_ramp(
                    &self.config.bank,
                    start.xdot,
                    self.run.derivatives.xdot,
                    duration,
                ),
                // A discrete-time identifier: its observers move at samples only (§8).
                Running::BoucWen(_) => {}
            }
        } else {
            // With input derivatives the observer's coefficients vary within the segment:
            // integrate ẑ with the plant, under the same error control.
            let system = PlantObserverSegment {
                plant,
                identifier: &self.run.identifier,
                settings: &self.config.identifier,
            };
            let mut state = [
                self.run.plant.y,
                self.run.plant.z,
                self.run.plant.u,
                self.run.identifier.z_hat,
            ];
            let scale = [z_scale, z_scale, u_scale, z_scale];
            self.run
                .integrator
                .integrate(method, &system, duration, &mut state, &scale, stats)
                .map_err(SimulationError::Integration)?;
            [self.run.plant.y, self.run.plant.z] = [state[0], state[1]];
            self.run.identifier.z_hat = state[3];
        }
        // u is integrated with y and z inside the segment (an `exp` per stage cost a quarter
        // of a step), and replaced by the exact solution of Eq. (3) at the segment's end, so
        // its tolerance-sized error never accumulates.
        self.run.plant.u = ramp.filtered_with(p.eta, self.run.plant.u, duration, &mut self.decay);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A state no run can reach (a forged FMU snapshot: the time far ahead of the sample
    /// index) is refused by the consistency check, and a step from it returns at once instead
    /// of processing ~1e147 samples.
    #[test]
    fn a_forged_sample_index_is_refused_and_cannot_hang_a_step() {
        let mut sim = Simulation::new(Config::default(), 0.0, Inputs::default()).unwrap();
        sim.step(1e-3).unwrap();
        sim.check_consistent().unwrap();
        let mut forged = sim.clone();
        forged.run.time = 1e150;
        assert!(matches!(
            forged.check_consistent(),
            Err(SimulationError::InconsistentState(_))
        ));
        assert!(matches!(
            forged.step(1e-3),
            Err(SimulationError::InconsistentState(_))
        ));
        let mut forged = sim.clone();
        forged.run.identifier.covariance[(0, 1)] += 1.0;
        assert!(forged.check_consistent().is_err());
        let mut forged = sim;
        forged.run.plant.z = f64::NAN;
        assert!(forged.check_consistent().is_err());
    }

    /// Subnormal and tiny steps succeed, and do not spoil the step-size hint of the next one.
    #[test]
    fn tiny_and_subnormal_steps_then_an_ordinary_one() {
        for h in [5e-324, 1e-300, 1e-20, 1e-13] {
            let mut sim = Simulation::new(Config::default(), 0.0, Inputs::default()).unwrap();
            sim.set_inputs(Inputs {
                xdot: 0.3,
                v: 1.0,
                ..Inputs::default()
            })
            .unwrap();
            sim.step(h).unwrap();
            sim.step(1e-3).unwrap();
            assert!(sim.outputs().f.is_finite(), "h = {h:e}");
        }
    }

    #[test]
    fn a_step_of_too_many_samples_is_refused_at_once() {
        let mut sim = Simulation::new(Config::default(), 0.0, Inputs::default()).unwrap();
        let e = sim.step(1e300).unwrap_err();
        assert!(matches!(e, SimulationError::StepTooLong { .. }), "{e}");
        assert_eq!(sim.time(), 0.0);
        sim.step(1e-3).unwrap();
    }

    #[test]
    fn inputs_beyond_the_limit_are_refused() {
        let mut sim = Simulation::new(Config::default(), 0.0, Inputs::default()).unwrap();
        for i in [
            Inputs {
                x: 1e300,
                ..Inputs::default()
            },
            Inputs {
                xdot: -2e12,
                ..Inputs::default()
            },
            Inputs {
                f_measured: 1e13,
                ..Inputs::default()
            },
        ] {
            assert!(matches!(
                sim.set_inputs(i),
                Err(SimulationError::InputOutOfRange { .. })
            ));
        }
        sim.set_inputs(Inputs {
            x: 1e12,
            ..Inputs::default()
        })
        .unwrap();
        sim.step(1e-3).unwrap();
        assert!(sim.outputs().f.is_finite());
    }
}
