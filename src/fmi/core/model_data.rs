//! What an FMU state holds: the whole model-side data of an instance, and its earlier format.

use super::binding::{check_single_parameter, get_real_parameter, set_input, set_real_parameter};
use super::state::State;
use crate::fmi::description::{self, Binding, Causality, IdentifierVar, Start, VarType, Variable};
use crate::model::simulation::{ConfigV1, ConfigV2, InputsV2, SimulationV1, SimulationV2};
use crate::model::{
    Config, ForceSource, IdentifierModel, InputDerivatives, Inputs, ParameterError, Simulation,
    SimulationError,
};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Everything an FMU state holds: the whole model-side data of an instance (not its name,
/// callbacks or logging settings, which belong to the instance).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelData {
    /// State-machine state.
    pub state: State,
    /// The parameters as set (tunable ones are mirrored into the simulation).
    pub config: Config,
    /// The inputs while there is no simulation yet (before ExitInitializationMode).
    pub inputs: Inputs,
    /// Input derivatives set before ExitInitializationMode, for the first step.
    pub derivatives: InputDerivatives,
    /// A derivative of `x` given for the next step: only checked against `xdot` (x follows
    /// xdot inside a step, docs/model.md §4).
    pub der_x: Option<f64>,
    /// `startTime` of fmi2SetupExperiment or fmi3EnterInitializationMode (default: the DefaultExperiment's).
    pub start_time: f64,
    /// `stopTime`, when the master defined it.
    pub stop_time: Option<f64>,
    /// The master's relative tolerance, when defined.
    pub master_tolerance: Option<f64>,
    /// The run, from ExitInitializationMode on.
    pub sim: Option<Simulation>,
}

/// The shape of [`ModelData`] in FMU-state format version 2 (FMI 3.0: 1), the release before
/// the Bouc-Wen bank: decoded, it is the same data with the Bouc-Wen bank's defaults and
/// F_desired = 0.
#[derive(Deserialize)]
pub(crate) struct ModelDataV2 {
    state: State,
    config: ConfigV2,
    inputs: InputsV2,
    derivatives: InputDerivatives,
    der_x: Option<f64>,
    start_time: f64,
    stop_time: Option<f64>,
    master_tolerance: Option<f64>,
    sim: Option<SimulationV2>,
}

impl From<ModelDataV2> for ModelData {
    fn from(d: ModelDataV2) -> Self {
        ModelData {
            state: d.state,
            config: d.config.into(),
            inputs: d.inputs.into(),
            derivatives: d.derivatives,
            der_x: d.der_x,
            start_time: d.start_time,
            stop_time: d.stop_time,
            master_tolerance: d.master_tolerance,
            sim: d.sim.map(Simulation::from),
        }
    }
}

/// The shape of [`ModelData`] in FMU-state format version 1 (the release before the observer
/// bank): decoded, it is the same data with the paper's identifier and the bank's defaults.
#[derive(Deserialize)]
pub(crate) struct ModelDataV1 {
    state: State,
    config: ConfigV1,
    inputs: InputsV2,
    derivatives: InputDerivatives,
    der_x: Option<f64>,
    start_time: f64,
    stop_time: Option<f64>,
    master_tolerance: Option<f64>,
    sim: Option<SimulationV1>,
}

impl From<ModelDataV1> for ModelData {
    fn from(d: ModelDataV1) -> Self {
        ModelData {
            state: d.state,
            config: d.config.into(),
            inputs: d.inputs.into(),
            derivatives: d.derivatives,
            der_x: d.der_x,
            start_time: d.start_time,
            stop_time: d.stop_time,
            master_tolerance: d.master_tolerance,
            sim: d.sim.map(Simulation::from),
        }
    }
}

impl ModelData {
    /// The just-instantiated data: every variable at its start value.
    pub fn new() -> Self {
        let mut data = ModelData {
            state: State::Instantiated,
            config: Config::default(),
            inputs: Inputs::default(),
            derivatives: InputDerivatives::default(),
            der_x: None,
            start_time: description::DEFAULT_START_TIME,
            stop_time: None,
            master_tolerance: None,
            sim: None,
        };
        // The model description's start values are authoritative for the FMU (a unit test
        // checks that they equal the Rust defaults).
        for v in &description::VARIABLES {
            if let Some(start) = v.start {
                data.write_start(v, start);
            }
        }
        data
    }

    fn write_start(&mut self, v: &Variable, start: Start) {
        match (v.binding(), start) {
            (Binding::Input(i), Start::Real(x)) => set_input(&mut self.inputs, i, x),
            (Binding::Identifier(IdentifierVar::Source), Start::Integer(code)) => {
                if let Some(source) = ForceSource::from_code(code) {
                    self.config.identifier.source = source;
                }
            }
            (Binding::Identifier(IdentifierVar::Model), Start::Integer(code)) => {
                if let Some(model) = IdentifierModel::from_code(code) {
                    self.config.identifier_model = model;
                }
            }
            (Binding::Identifier(IdentifierVar::Enabled), Start::Boolean(b)) => {
                self.config.identifier.enabled = b;
            }
            (_, Start::Real(x)) => {
                let _ = set_real_parameter(&mut self.config, v, x);
            }
            _ => {}
        }
    }

    /// The current time: the start time until the simulation exists.
    pub fn time(&self) -> f64 {
        self.sim.as_ref().map_or(self.start_time, Simulation::time)
    }

    /// The configuration the simulation runs with: the parameters, with the master's tolerance
    /// from SetupExperiment when it is tighter than the `tolerance` parameter.
    pub fn effective_config(&self) -> Config {
        let mut config = self.config;
        if let Some(t) = self.master_tolerance {
            config.tolerance = config.tolerance.min(t.max(MIN_TOLERANCE));
        }
        config
    }

    /// Checks the invariants a deserialized FMU state must satisfy before it is used.
    pub fn check_consistent(&self) -> Result<(), Inconsistency> {
        if self.sim.is_some() {
            self.config.validate().map_err(Inconsistency::Parameter)?;
        } else {
            // Before ExitInitializationMode the rules relating several parameters need not
            // hold yet (−γ < β ≤ γ, c0a + c1a > 0: Set* checks each value on its own), so
            // a state taken then must be accepted back: each Real parameter in its own range,
            // and everything else as validate() sees it with the related ones at defaults.
            let mut related = Config::default();
            for v in description::VARIABLES.iter() {
                if v.causality == Causality::Parameter && v.ty == VarType::Real {
                    let x = get_real_parameter(&self.config, v).expect("a Real parameter");
                    check_single_parameter(v, x).map_err(Inconsistency::Parameter)?;
                    if !matches!(v.name, "beta" | "gamma" | "c0a" | "c1a") {
                        set_real_parameter(&mut related, v, x).expect("a Real parameter");
                    }
                }
            }
            related.identifier.enabled = self.config.identifier.enabled;
            related.identifier.source = self.config.identifier.source;
            related.method = self.config.method;
            related.validate().map_err(Inconsistency::Parameter)?;
        }
        match (self.state, &self.sim) {
            (State::Instantiated | State::InitializationMode, Some(_)) => {
                return Err(Inconsistency::SimulationBeforeInitialization)
            }
            (State::StepMode | State::Terminated, None) => {
                return Err(Inconsistency::NoSimulationAfterInitialization)
            }
            _ => {}
        }
        if let Some(sim) = &self.sim {
            sim.check_consistent().map_err(Inconsistency::Run)?;
        }
        if !self.start_time.is_finite() {
            return Err(Inconsistency::StartTime);
        }
        Ok(())
    }
}

/// Smallest integrator tolerance the core accepts (`Config::validate`).
const MIN_TOLERANCE: f64 = 1e-14;

/// Why model data (a deserialized FMU state) cannot be used.
#[derive(Clone, Debug, PartialEq)]
pub enum Inconsistency {
    /// A parameter out of its range, or parameters that contradict each other.
    Parameter(ParameterError),
    /// A run exists in Instantiated or Initialization Mode.
    SimulationBeforeInitialization,
    /// No run in Step Mode or Terminated.
    NoSimulationAfterInitialization,
    /// The run breaks one of its invariants.
    Run(SimulationError),
    /// The start time is not finite.
    StartTime,
}

impl fmt::Display for Inconsistency {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Inconsistency::Parameter(e) => write!(f, "{e}"),
            Inconsistency::SimulationBeforeInitialization => {
                write!(f, "a simulation exists before initialization")
            }
            Inconsistency::NoSimulationAfterInitialization => {
                write!(f, "no simulation after initialization")
            }
            Inconsistency::Run(e) => write!(f, "{e}"),
            Inconsistency::StartTime => write!(f, "non-finite start time"),
        }
    }
}

impl Default for ModelData {
    fn default() -> Self {
        ModelData::new()
    }
}
