//! One FMU instance in safe Rust, for both FMI versions: the state machine ([`super::state`]),
//! the binding of value references to the model ([`super::binding`]), argument checks and the
//! model data that FMU states copy ([`super::model_data`]). The front-ends (`fmi2`, `fmi3`)
//! only convert pointers to slices, call these methods and map the result to status codes.
//! Doc comments name the FMI 2.0 functions; the FMI 3.0 ones do the same (`fmi3GetFloat64` for
//! `fmi2GetReal`, `fmi3EnterInitializationMode` for SetupExperiment + EnterInitializationMode).

use super::binding::{
    check_single_parameter, get_input, get_real_parameter, output_of, set_input, set_real_parameter,
};
use super::failure::{CallResult, Failure};
use super::handles::Registry;
use super::logging::Logger;
use super::model_data::ModelData;
use super::state::{Api, Op, State};
use crate::fmi::description::{
    self, Binding, Causality, IdentifierVar, InputVar, OutputVar, VarType, Variability, Variable,
};
use crate::model::integrator::IntegrationError;
use crate::model::simulation::INPUT_LIMIT;
use crate::model::{
    ForceSource, IdentifierModel, InputDerivatives, Inputs, Simulation, SimulationError, Warnings,
};

/// One FMU instance, of either FMI version: everything but the C ABI.
pub struct Instance {
    /// The FMI version of the front-end that created it (names in messages).
    api: Api,
    /// Logging: callback, instance name, enabled categories.
    logger: Logger,
    /// The model side (what FMU states copy).
    data: ModelData,
    /// The FMU states this instance issued and has not freed.
    registry: Registry,
    /// Whether a warning was reported during the current call.
    warned: bool,
}

impl Instance {
    /// A just-instantiated instance.
    pub fn new(api: Api, logger: Logger) -> Self {
        Instance {
            api,
            logger,
            data: ModelData::new(),
            registry: Registry::default(),
            warned: false,
        }
    }

    /// The FMI version this instance serves.
    pub fn api(&self) -> Api {
        self.api
    }

    /// The logger (front-ends log through it).
    pub fn logger(&self) -> &Logger {
        &self.logger
    }

    /// SetDebugLogging (see [`Logger::set_debug_logging`]).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> CallResult {
        self.logger
            .set_debug_logging(on, categories)
            .map_err(|e| Failure::rejected(e.to_string()))
    }

    /// The model data (what an FMU state copies).
    pub fn data(&self) -> &ModelData {
        &self.data
    }

    /// The state-machine state.
    pub fn state(&self) -> State {
        self.data.state
    }

    /// The current time.
    pub fn time(&self) -> f64 {
        self.data.time()
    }

    /// Starts a call: clears the warning flag, traces the call under `logCalls` (as the
    /// function `name_in` names) and checks the state machine for `op`.
    // always: the per-step calls of both front-ends (measured: +80 instructions per step
    // through fmi2 when LLVM kept them out of line for their two callers)
    #[inline(always)]
    pub fn begin_call(
        &mut self,
        op: Op,
        name_in: impl FnOnce(Api) -> &'static str,
        trace: impl FnOnce() -> String,
    ) -> CallResult {
        self.warned = false;
        let api = self.api;
        self.logger
            .call(|| format!("{}({})", name_in(api), trace()));
        self.check_state(op)
    }

    /// Whether a warning was reported during the current call.
    pub fn warned(&self) -> bool {
        self.warned
    }

    /// Enters the error state (a failed computation, an internal error).
    pub fn enter_error_state(&mut self) {
        self.data.state = State::Error;
    }

    /// The FMU states issued by this instance.
    pub(in crate::fmi) fn registry(&self) -> &Registry {
        &self.registry
    }

    /// The FMU states issued by this instance, to issue or release one.
    pub(super) fn registry_mut(&mut self) -> &mut Registry {
        &mut self.registry
    }

    /// Replaces the model data by that of an FMU state (including its state-machine state,
    /// so that a run can resume after an error).
    pub(super) fn restore(&mut self, data: ModelData) {
        self.data = data;
    }

    /// Reports a warning (logged under `logStatusWarning` if enabled; the call returns a
    /// warning status).
    pub fn warn(&mut self, message: &str) {
        self.warned = true;
        self.logger.warning(message);
    }

    /// Logs a warning under `logStatusWarning` (if enabled) for a misuse the call has
    /// repaired, and lets the call return fmi2OK: for a master that stops at any status above
    /// fmi2OK (see `registry::free`).
    pub fn warn_repaired(&mut self, message: &str) {
        self.logger.warning(message);
    }

    #[inline]
    fn report(&mut self, w: Warnings) {
        if w.any() {
            self.report_now(w);
        }
    }

    #[cold]
    #[inline(never)]
    fn report_now(&mut self, w: Warnings) {
        if w.negative_voltage {
            self.warn("a negative voltage v was set: it is treated as 0 V (reported once per run)");
        }
        if w.skipped_samples > 0 {
            let n = w.skipped_samples;
            self.warn(&format!(
                "{n} identifier sample(s) skipped: the target force (F_measured) is not finite (dropout), or the RLS update left the range of floating point (e.g. a tiny covariance_trace_max); theta and P were held"
            ));
        }
    }

    /// Checks the state machine for `op`.
    // always: the per-step calls of both front-ends (measured: +80 instructions per step
    // through fmi2 when LLVM kept them out of line for their two callers)
    #[inline(always)]
    pub fn check_state(&self, op: Op) -> CallResult {
        if op.allowed_in(self.data.state) {
            Ok(())
        } else if op == Op::CancelStep {
            Err(Failure::rejected(
                "no asynchronous step to cancel: fmi2DoStep is synchronous (canRunAsynchronuously = false)",
            ))
        } else {
            let after_error = match self.api {
                Api::Fmi2 => " (after an error only fmi2Get*, fmi2SetDebugLogging, the FMU-state functions, fmi2Reset and fmi2FreeInstance are allowed)",
                Api::Fmi3 => " (after an error only fmi3Get*, fmi3SetDebugLogging, the FMU-state functions, fmi3Reset and fmi3FreeInstance are allowed)",
            };
            Err(Failure::rejected(format!(
                "illegal call in state {}{}",
                self.data.state.name(self.api),
                if self.data.state == State::Error {
                    after_error
                } else {
                    ""
                }
            )))
        }
    }

    // ---- mode changes ---------------------------------------------------------------------

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> CallResult {
        if !start_time.is_finite() {
            return Err(Failure::rejected(format!(
                "startTime = {start_time} is not finite"
            )));
        }
        if let Some(stop) = stop_time {
            if !(stop.is_finite() && stop >= start_time) {
                return Err(Failure::rejected(format!(
                    "stopTime = {stop} must be finite and >= startTime = {start_time}"
                )));
            }
        }
        if let Some(t) = tolerance {
            if !(t.is_finite() && t > 0.0) {
                return Err(Failure::rejected(format!(
                    "tolerance = {t} must be finite and > 0"
                )));
            }
        }
        self.data.start_time = start_time;
        self.data.stop_time = stop_time;
        self.data.master_tolerance = tolerance;
        self.logger.event(&format!(
            "startTime = {start_time}, stopTime = {}, tolerance = {}",
            stop_time.map_or("undefined".into(), |s| s.to_string()),
            tolerance.map_or("undefined".into(), |s| s.to_string()),
        ));
        Ok(())
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> CallResult {
        self.data.state = State::InitializationMode;
        self.logger.event("entered initialization mode");
        Ok(())
    }

    /// `fmi2ExitInitializationMode`: validates the whole configuration and creates the run at
    /// `startTime` with the current inputs (y(0) = x(0)). An invalid configuration is rejected
    /// and the instance stays in initialization mode, so that the parameter can be corrected.
    pub fn exit_initialization_mode(&mut self) -> CallResult {
        let config = self.data.effective_config();
        let mut sim =
            Simulation::new(config, self.data.start_time, self.data.inputs).map_err(|e| {
                Failure::rejected(format!("{e}; the instance stays in initialization mode"))
            })?;
        sim.set_input_derivatives(self.data.derivatives)
            .map_err(|e| Failure::rejected(e.to_string()))?;
        let warnings = sim.take_warnings();
        self.data.sim = Some(sim);
        self.data.derivatives = InputDerivatives::default();
        self.data.state = State::StepMode;
        self.logger.event(&format!(
            "initialized at t = {} with tolerance {} (parameter tolerance = {}), identifier source {}",
            self.data.start_time,
            config.tolerance,
            self.data.config.tolerance,
            config.identifier.source.code()
        ));
        self.report(warnings);
        Ok(())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> CallResult {
        self.data.state = State::Terminated;
        self.logger
            .event(&format!("terminated at t = {}", self.data.time()));
        Ok(())
    }

    /// `fmi2Reset`: back to the just-instantiated state (start values, time, no run); the
    /// logging settings and the FMU states issued so far are kept.
    pub fn reset(&mut self) -> CallResult {
        self.data = ModelData::new();
        self.logger.event("reset to the instantiated state");
        Ok(())
    }

    // ---- getters ----------------------------------------------------------------------------

    /// Before initialization there is no run: the outputs are those of a run created from
    /// the current parameters and inputs.
    fn provisional_run(&self) -> CallResult<Simulation> {
        Simulation::new(
            self.data.effective_config(),
            self.data.start_time,
            self.data.inputs,
        )
        .map_err(|e| Failure::rejected(format!("outputs cannot be computed: {e}")))
    }

    fn current_inputs(&self) -> Inputs {
        self.data
            .sim
            .as_ref()
            .map_or(self.data.inputs, Simulation::inputs)
    }

    fn lookup(ty: VarType, vr: u32) -> CallResult<&'static Variable> {
        description::variable(ty, vr).ok_or_else(|| {
            Failure::rejected(format!(
                "unknown value reference {vr} of type {}",
                ty.xml_name()
            ))
        })
    }

    /// `fmi2GetReal`. One pass, no allocation: each output is computed when asked for. On
    /// error the values already written are unspecified (FMI 2.0 §2.1.7).
    // always: the per-step calls of both front-ends (measured: +80 instructions per step
    // through fmi2 when LLVM kept them out of line for their two callers)
    #[inline(always)]
    pub fn get_real(&mut self, vr: &[u32], value: &mut [f64]) -> CallResult {
        if self.get_real_of_run(vr, value) {
            Ok(())
        } else {
            self.get_real_general(vr, value)
        }
    }

    /// `fmi2GetReal` for any value reference in any state, with the messages; kept out of
    /// line so the per-step path stays small.
    #[cold]
    #[inline(never)]
    fn get_real_general(&mut self, vr: &[u32], value: &mut [f64]) -> CallResult {
        let mut provisional: Option<Simulation> = None;
        let inputs = self.current_inputs();
        for (slot, &r) in value.iter_mut().zip(vr) {
            if self.api == Api::Fmi3 && r == description::FMI3_VR_TIME {
                // FMI 3.0's independent variable (FMI 2.0 has none)
                *slot = self.data.time();
                continue;
            }
            let v = Self::lookup(VarType::Real, r)?;
            let binding = v.binding();
            let x = match binding {
                Binding::Input(i) => get_input(&inputs, i),
                Binding::Output(o) => match &self.data.sim {
                    Some(sim) => output_of(sim, o),
                    None => {
                        if provisional.is_none() {
                            provisional = Some(self.provisional_run()?);
                        }
                        output_of(provisional.as_ref().expect("created above"), o)
                    }
                },
                _ => get_real_parameter(&self.data.config, v).expect("a Real parameter"),
            };
            // An input is echoed as set (a NaN F_measured is a dropout the master chose);
            // everything the FMU computes or stores is finite.
            if !x.is_finite() && !matches!(binding, Binding::Input(_)) {
                return Err(Failure::failed(format!(
                    "{} = {x} is not finite: the model left the range it can represent",
                    v.name
                )));
            }
            *slot = x;
        }
        Ok(())
    }

    /// The per-step case of `fmi2GetReal`: a run exists and every value reference is an
    /// input or an output with a finite value. Fills `value` and returns true; returns false
    /// (anything written is then overwritten) for everything else, which the general path
    /// answers, with its messages.
    #[inline(always)]
    fn get_real_of_run(&self, vr: &[u32], value: &mut [f64]) -> bool {
        let Some(sim) = &self.data.sim else {
            return false;
        };
        for (slot, &r) in value.iter_mut().zip(vr) {
            *slot = match description::real_binding(r) {
                Some(Binding::Output(o)) => {
                    let x = output_of(sim, o);
                    if !x.is_finite() {
                        return false;
                    }
                    x
                }
                Some(Binding::Input(i)) => get_input(&sim.inputs(), i),
                _ => return false,
            };
        }
        true
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&mut self, vr: &[u32], value: &mut [i32]) -> CallResult {
        // all references checked first, without a Vec (no allocation on the per-step path)
        for &r in vr {
            Self::lookup(VarType::Integer, r)?;
        }
        let mut provisional: Option<Simulation> = None;
        for (slot, &r) in value.iter_mut().zip(vr) {
            let v = Self::lookup(VarType::Integer, r)?;
            *slot = match v.binding() {
                Binding::Identifier(IdentifierVar::Source) => {
                    self.data.config.identifier.source.code()
                }
                Binding::Identifier(IdentifierVar::Model) => {
                    self.data.config.identifier_model.code()
                }
                Binding::Output(OutputVar::BwSelected) => match &self.data.sim {
                    Some(sim) => sim.bw_selected(),
                    None => {
                        if provisional.is_none() {
                            provisional = Some(self.provisional_run()?);
                        }
                        provisional.as_ref().expect("created above").bw_selected()
                    }
                },
                _ => unreachable!(
                    "the Integers are identifier_source, identifier_model and bw_selected"
                ),
            };
        }
        Ok(())
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vr: &[u32], value: &mut [bool]) -> CallResult {
        // all references checked first, without a Vec (no allocation on the per-step path)
        for &r in vr {
            Self::lookup(VarType::Boolean, r)?;
        }
        for (slot, &r) in value.iter_mut().zip(vr) {
            let v = Self::lookup(VarType::Boolean, r)?;
            *slot = match v.binding() {
                Binding::Identifier(IdentifierVar::Enabled) => self.data.config.identifier.enabled,
                _ => unreachable!("the only Boolean is identification_enabled"),
            };
        }
        Ok(())
    }

    // ---- setters ----------------------------------------------------------------------------

    /// Whether `v` may be set in the current state (FMI 2.0 table, footnotes: inputs and
    /// parameters before the end of initialization; afterwards inputs and tunable parameters).
    fn check_settable(&self, v: &Variable) -> CallResult {
        match (v.causality, self.data.state) {
            (Causality::Output, _) => Err(Failure::rejected(format!(
                "{} is an output: it cannot be set",
                v.name
            ))),
            (Causality::Parameter, State::StepMode) if v.variability != Variability::Tunable => {
                Err(Failure::rejected(format!(
                    "{} is a fixed parameter: it can be set only before {}",
                    v.name,
                    Op::ExitInitializationMode.name(self.api)
                )))
            }
            _ => Ok(()),
        }
    }

    /// `fmi2SetReal`: all values are checked first; on any error nothing is set.
    // always: the per-step calls of both front-ends (measured: +80 instructions per step
    // through fmi2 when LLVM kept them out of line for their two callers)
    #[inline(always)]
    pub fn set_real(&mut self, vr: &[u32], value: &[f64]) -> CallResult {
        if self.set_real_inputs_of_run(vr, value) {
            Ok(())
        } else {
            self.set_real_general(vr, value)
        }
    }

    /// `fmi2SetReal` for any value reference in any state, with the messages; kept out of
    /// line so the per-step path stays small.
    #[cold]
    #[inline(never)]
    fn set_real_general(&mut self, vr: &[u32], value: &[f64]) -> CallResult {
        // Pass 1: check everything. The per-step call sets inputs only, so the configuration
        // is copied only when a parameter is among the values.
        let mut any_parameter = false;
        for (&r, &x) in vr.iter().zip(value) {
            if self.api == Api::Fmi3 && r == description::FMI3_VR_TIME {
                return Err(Failure::rejected(
                    "time (the independent variable) cannot be set",
                ));
            }
            let v = Self::lookup(VarType::Real, r)?;
            self.check_settable(v)?;
            match v.binding() {
                Binding::Input(i) => {
                    if !x.is_finite() && i != InputVar::FMeasured {
                        return Err(Failure::rejected(format!(
                            "input {} = {x} is not finite (only F_measured may be, as a dropout)",
                            v.name
                        )));
                    }
                    if x.abs() > INPUT_LIMIT {
                        return Err(Failure::rejected(format!(
                            "input {} = {x} is beyond ±{INPUT_LIMIT:e}, where the model's forces would overflow",
                            v.name
                        )));
                    }
                }
                Binding::Output(_) => unreachable!("rejected by check_settable"),
                _ => {
                    check_single_parameter(v, x)?;
                    any_parameter = true;
                }
            }
        }
        // Pass 2: apply (into copies, committed below).
        let mut config = any_parameter.then_some(self.data.config);
        let mut inputs = self.current_inputs();
        let mut inputs_changed = false;
        for (&r, &x) in vr.iter().zip(value) {
            let v = Self::lookup(VarType::Real, r)?;
            match (v.binding(), config.as_mut()) {
                (Binding::Input(i), _) => {
                    set_input(&mut inputs, i, x);
                    inputs_changed = true;
                }
                (_, Some(config)) => set_real_parameter(config, v, x).expect("a Real parameter"),
                (_, None) => unreachable!("a parameter sets any_parameter in pass 1"),
            }
        }
        match &mut self.data.sim {
            Some(sim) => {
                if let Some(config) = &config {
                    let lambda = config.identifier.forgetting_factor;
                    if lambda != self.data.config.identifier.forgetting_factor {
                        sim.set_forgetting_factor(lambda)
                            .map_err(|e| Failure::rejected(e.to_string()))?;
                    }
                    if config.v_max != self.data.config.v_max {
                        sim.set_v_max(config.v_max)
                            .map_err(|e| Failure::rejected(e.to_string()))?;
                    }
                }
                if inputs_changed {
                    sim.set_inputs(inputs)
                        .map_err(|e| Failure::rejected(e.to_string()))?;
                }
                if let Some(config) = config {
                    self.data.config = config;
                }
                let w = sim.take_warnings();
                if w.any() {
                    self.report(w);
                }
            }
            None => {
                // a negative voltage is reported by fmi2ExitInitializationMode (once per run)
                self.data.inputs = inputs;
                if let Some(config) = config {
                    self.data.config = config;
                }
            }
        }
        Ok(())
    }

    /// The per-step case of `fmi2SetReal`: in stepComplete, every value reference an input
    /// and every value acceptable (finite, or a NaN F_measured, within ±INPUT_LIMIT, as
    /// [`Simulation::set_inputs`] requires). Sets them all and returns true; returns false with
    /// nothing changed otherwise, and the general path answers (and explains) the call.
    #[inline(always)]
    fn set_real_inputs_of_run(&mut self, vr: &[u32], value: &[f64]) -> bool {
        if self.data.state != State::StepMode {
            return false;
        }
        let Some(sim) = &mut self.data.sim else {
            return false;
        };
        let mut inputs = sim.inputs();
        for (&r, &x) in vr.iter().zip(value) {
            let Some(Binding::Input(i)) = description::real_binding(r) else {
                return false;
            };
            // Every value on its own: a value reference may come twice, and a later value
            // must not hide a bad earlier one (the general path rejects the call then).
            if !(x.abs() <= INPUT_LIMIT || (i == InputVar::FMeasured && x.is_nan())) {
                return false;
            }
            set_input(&mut inputs, i, x);
        }
        if sim.set_inputs(inputs).is_err() {
            return false;
        }
        if sim.has_warnings() {
            let w = sim.take_warnings();
            self.report(w);
        }
        true
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(&mut self, vr: &[u32], value: &[i32]) -> CallResult {
        let mut config = self.data.config;
        for (&r, &x) in vr.iter().zip(value) {
            let v = Self::lookup(VarType::Integer, r)?;
            self.check_settable(v)?;
            match v.binding() {
                Binding::Identifier(IdentifierVar::Source) => {
                    config.identifier.source = ForceSource::from_code(x).ok_or_else(|| {
                        Failure::rejected(format!(
                            "invalid parameter identifier_source = {x}: must be 1 (plant model force) or 2 (F_measured)"
                        ))
                    })?;
                }
                Binding::Identifier(IdentifierVar::Model) => {
                    config.identifier_model = IdentifierModel::from_code(x).ok_or_else(|| {
                        Failure::rejected(format!(
                            "invalid parameter identifier_model = {x}: must be 1 (the paper's LuGre identifier), 2 (the observer bank) or 3 (the Bouc-Wen bank with model selection)"
                        ))
                    })?;
                }
                Binding::Output(_) => unreachable!("rejected by check_settable"),
                _ => unreachable!(
                    "the Integers are identifier_source, identifier_model and bw_selected"
                ),
            }
        }
        self.data.config = config;
        Ok(())
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(&mut self, vr: &[u32], value: &[bool]) -> CallResult {
        let mut config = self.data.config;
        for (&r, &x) in vr.iter().zip(value) {
            let v = Self::lookup(VarType::Boolean, r)?;
            self.check_settable(v)?;
            match v.binding() {
                Binding::Identifier(IdentifierVar::Enabled) => config.identifier.enabled = x,
                _ => unreachable!("the only Boolean is identification_enabled"),
            }
        }
        if let Some(sim) = &mut self.data.sim {
            if config.identifier.enabled != self.data.config.identifier.enabled {
                sim.set_identification_enabled(config.identifier.enabled);
                self.logger.event(&format!(
                    "identification {} at t = {}",
                    if config.identifier.enabled {
                        "resumed"
                    } else {
                        "frozen"
                    },
                    sim.time()
                ));
            }
        }
        self.data.config = config;
        Ok(())
    }

    /// `fmi2SetRealInputDerivatives`: first-order derivatives of `xdot`, `v` and `F_measured`
    /// for the next step. A derivative of `x` is accepted but not used: x follows xdot inside a
    /// step (docs/model.md §4); `fmi2DoStep` warns if it differs from `xdot`.
    pub fn set_real_input_derivatives(
        &mut self,
        vr: &[u32],
        order: &[i32],
        value: &[f64],
    ) -> CallResult {
        let mut d = match &self.data.sim {
            Some(sim) => sim.input_derivatives(),
            None => self.data.derivatives,
        };
        let mut der_x = self.data.der_x;
        for ((&r, &k), &x) in vr.iter().zip(order).zip(value) {
            let v = Self::lookup(VarType::Real, r)?;
            let Binding::Input(i) = v.binding() else {
                return Err(Failure::rejected(format!(
                    "{} is not an input: input derivatives apply to x, xdot, v, F_measured and F_desired",
                    v.name
                )));
            };
            if k != 1 {
                return Err(Failure::rejected(format!(
                    "derivative order {k} of {}: only order 1 is supported (canInterpolateInputs, first-order extrapolation)",
                    v.name
                )));
            }
            if !x.is_finite() {
                return Err(Failure::rejected(format!(
                    "derivative of {} = {x} is not finite",
                    v.name
                )));
            }
            match i {
                InputVar::X => der_x = Some(x),
                InputVar::Xdot => d.xdot = x,
                InputVar::V => d.v = x,
                InputVar::FMeasured => d.f_measured = x,
                // accepted and not used: only v_inverse reads F_desired, at the
                // communication point
                InputVar::FDesired => {}
            }
        }
        match &mut self.data.sim {
            Some(sim) => sim
                .set_input_derivatives(d)
                .map_err(|e| Failure::rejected(e.to_string()))?,
            None => self.data.derivatives = d,
        }
        self.data.der_x = der_x;
        Ok(())
    }

    // ---- stepping ---------------------------------------------------------------------------

    /// `fmi2DoStep` from `t` (must be the instance's time) by `h`.
    // always: the per-step calls of both front-ends (measured: +80 instructions per step
    // through fmi2 when LLVM kept them out of line for their two callers)
    #[inline(always)]
    pub fn do_step(&mut self, t: f64, h: f64) -> CallResult {
        // finite and > 0 (false for NaN), in two comparisons
        if !(h > 0.0 && h <= f64::MAX) {
            return Err(Failure::rejected(format!(
                "communicationStepSize = {h} must be finite and > 0"
            )));
        }
        // The communication point is checked against the FMU's time by the core
        // (Simulation::step_from: within 1e-9·max(1, |t|) and h/2).
        let time = self.data.time();
        if let Some(stop) = self.data.stop_time {
            if time + h > stop + 1e-9 * stop.abs().max(1.0) {
                return Err(Failure::rejected(format!(
                    "a step to t = {} goes beyond stopTime = {stop} of {}",
                    time + h,
                    Op::SetupExperiment.name(self.api)
                )));
            }
        }
        let sim = self
            .data
            .sim
            .as_mut()
            .expect("a simulation exists in Step Mode");
        let xdot = sim.inputs().xdot;
        sim.step_from(t, h).map_err(|e| match e {
            SimulationError::Integration(cause) => {
                // the step-size messages already give the likely cause
                let hint = match cause {
                    IntegrationError::NonFinite => " (inputs far outside the device's range?)",
                    IntegrationError::StepSizeUnderflow { .. } | IntegrationError::TooManySteps => "",
                };
                Failure::failed(format!(
                    "the step from t = {time} by h = {h} failed: {e}{hint}; the state is that of t = {time}"
                ))
            }
            other => Failure::rejected(other.to_string()),
        })?;
        let warnings = if sim.has_warnings() {
            sim.take_warnings()
        } else {
            Warnings::default()
        };
        if let Some(dx) = self.data.der_x.take() {
            if (dx - xdot).abs() > 1e-9 * dx.abs().max(xdot.abs()).max(1e-12) {
                self.warn(&format!(
                    "the derivative of x given for this step ({dx}) differs from xdot = {xdot}: x follows xdot inside a step (docs/model.md §4), the derivative of x was ignored"
                ));
            }
        }
        self.report(warnings);
        Ok(())
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    pub fn last_successful_time(&self) -> f64 {
        self.data.time()
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`: true only after `fmi2Terminate` (the FMU never
    /// asks to stop early).
    pub fn terminated(&self) -> bool {
        self.data.state == State::Terminated
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::core::failure::FailureKind;
    use crate::fmi::description::Start;
    use crate::model::Config;
    use crate::model::{IdentifierSettings, PlantParameters, DEFAULT_TOLERANCE};
    use std::collections::HashSet;

    fn instance() -> Instance {
        Instance::new(Api::Fmi2, Logger::silent())
    }

    fn vr(name: &str) -> u32 {
        description::by_name(name).unwrap().vr
    }

    fn running() -> Instance {
        let mut inst = instance();
        inst.setup_experiment(None, 0.0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        inst
    }

    fn get(inst: &mut Instance, name: &str) -> f64 {
        let mut x = [0.0];
        inst.get_real(&[vr(name)], &mut x).unwrap();
        x[0]
    }

    /// The model description's start values are the Rust defaults.
    #[test]
    fn start_values_equal_rust_defaults() {
        let config = Config::default();
        assert_eq!(config.plant, PlantParameters::default());
        assert_eq!(config.identifier, IdentifierSettings::default());
        assert_eq!(config.tolerance, DEFAULT_TOLERANCE);
        let data = ModelData::new();
        assert_eq!(
            data.config, config,
            "start values in the XML differ from the defaults"
        );
        assert_eq!(data.inputs, Inputs::default());
        // and each start value individually, so that a mismatch names the variable
        for v in &description::VARIABLES {
            match (v.start, v.binding()) {
                (None, _) => assert_eq!(v.causality, Causality::Output, "{}", v.name),
                (Some(Start::Real(x)), Binding::Input(i)) => {
                    assert_eq!(x, get_input(&Inputs::default(), i), "{}", v.name)
                }
                (Some(Start::Real(x)), _) => {
                    assert_eq!(Some(x), get_real_parameter(&config, v), "{}", v.name)
                }
                (Some(Start::Integer(x)), _) => {
                    assert_eq!(x, config.identifier.source.code(), "{}", v.name)
                }
                (Some(Start::Boolean(b)), _) => {
                    assert_eq!(b, config.identifier.enabled, "{}", v.name)
                }
            }
        }
    }

    #[test]
    fn plant_parameter_names_match_the_core() {
        let declared: Vec<&str> = description::VARIABLES
            .iter()
            .filter(|v| v.binding() == Binding::Plant)
            .map(|v| v.name)
            .collect();
        assert_eq!(declared, PlantParameters::NAMES);
        for name in PlantParameters::NAMES {
            assert!(PlantParameters::default().get(name).is_some());
        }
    }

    #[test]
    fn value_references_are_unique_per_type_and_consts_match() {
        let mut seen = HashSet::new();
        for (p, v) in description::VARIABLES.iter().enumerate() {
            assert!(seen.insert((v.ty, v.vr)), "{}", v.name);
            assert_eq!(description::position(v.ty, v.vr), Some(p));
            assert_eq!(v.index, p + 1);
        }
        assert_eq!(description::VR_X, vr("x"));
        assert_eq!(description::VR_F, vr("F"));
        assert_eq!(description::VR_IDENTIFIER_SOURCE, vr("identifier_source"));
        assert_eq!(description::VARIABLES.len(), description::VARIABLE_COUNT);
        assert!(description::GUID.starts_with('{'));
        assert_eq!(description::MODEL_IDENTIFIER, "MRDamper");
    }

    #[test]
    fn state_machine_follows_the_standard() {
        use Op::*;
        let mut inst = instance();
        assert!(inst.check_state(DoStep).is_err());
        assert!(
            inst.check_state(GetReal).is_err(),
            "no fmi2GetReal before init mode"
        );
        assert!(inst.check_state(SetReal).is_ok());
        assert!(inst.check_state(ExitInitializationMode).is_err());
        inst.enter_initialization_mode().unwrap();
        assert!(inst.check_state(SetupExperiment).is_err());
        assert!(inst.check_state(GetReal).is_ok());
        assert!(inst.check_state(DoStep).is_err());
        inst.exit_initialization_mode().unwrap();
        assert_eq!(inst.state(), State::StepMode);
        for f in [DoStep, GetReal, SetReal, Terminate, GetStatus, GetFmuState] {
            assert!(inst.check_state(f).is_ok(), "{f:?}");
        }
        assert!(inst.check_state(CancelStep).is_err());
        assert!(inst.check_state(EnterInitializationMode).is_err());
        inst.terminate().unwrap();
        assert!(inst.check_state(DoStep).is_err());
        assert!(inst.check_state(SetReal).is_err());
        assert!(inst.check_state(GetReal).is_ok());
        inst.enter_error_state();
        for f in [GetReal, Reset, SetFmuState, GetFmuState, SetDebugLogging] {
            assert!(inst.check_state(f).is_ok(), "{f:?}");
        }
        for f in [
            DoStep,
            SetReal,
            Terminate,
            GetStatus,
            ExitInitializationMode,
        ] {
            assert!(inst.check_state(f).is_err(), "{f:?}");
        }
        inst.reset().unwrap();
        assert_eq!(inst.data, ModelData::new());
    }

    #[test]
    fn bad_arguments_change_nothing() {
        let mut inst = running();
        inst.set_real(&[vr("x"), vr("xdot")], &[0.01, 0.1]).unwrap();
        inst.do_step(0.0, 1e-3).unwrap();
        let before = inst.data.clone();
        for (names, values) in [
            (vec!["x", "xdot"], vec![0.5, f64::NAN]),
            // a repeated reference: the good later value must not hide the bad first one
            (vec!["xdot", "v", "xdot"], vec![f64::NAN, 1.0, 0.1]),
            (vec!["v", "v"], vec![2e12, 1.0]),
            (vec!["F_measured", "F_measured"], vec![f64::INFINITY, 1.0]),
            (vec!["v"], vec![f64::INFINITY]),
            (vec!["lambda"], vec![1.5]),
            (vec!["lambda"], vec![0.0]),
            (vec!["F"], vec![1.0]),
            (vec!["c0a"], vec![1.0]),
        ] {
            let vrs: Vec<u32> = names.iter().map(|n| vr(n)).collect();
            assert!(inst.set_real(&vrs, &values).is_err(), "{names:?}");
            assert_eq!(inst.data, before);
        }
        assert!(inst.set_real(&[9999], &[1.0]).is_err());
        assert!(inst.do_step(1e-3, 0.0).is_err());
        assert!(inst.do_step(1e-3, -1.0).is_err());
        assert!(inst.do_step(1e-3, f64::NAN).is_err());
        assert!(
            inst.do_step(0.5, 1e-3).is_err(),
            "wrong communication point"
        );
        assert!(
            inst.set_integer(&[vr("identifier_source")], &[2]).is_err(),
            "fixed"
        );
        assert!(inst
            .set_real_input_derivatives(&[vr("v")], &[2], &[1.0])
            .is_err());
        assert!(inst
            .set_real_input_derivatives(&[vr("F")], &[1], &[1.0])
            .is_err());
        assert_eq!(inst.data, before);
        // the run goes on
        inst.do_step(1e-3 + 1e-15, 1e-3).unwrap();
        inst.set_real(&[vr("lambda")], &[0.995]).unwrap();
        assert_eq!(
            inst.data
                .sim
                .as_ref()
                .unwrap()
                .config()
                .identifier
                .forgetting_factor,
            0.995
        );
    }

    /// Regression (found in the robustness work): the message of a failed step said "(inputs far
    /// outside the device's range?)" twice when the core's message already did.
    #[test]
    fn a_failed_step_says_why_once() {
        // The Rosenbrock integrator copes with ẋ = 1e12 at the default tolerance; at the
        // tightest master tolerance its step size underflows.
        let mut inst = instance();
        inst.setup_experiment(Some(1e-14), 0.0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        inst.set_real(&[vr("xdot")], &[1e12]).unwrap();
        let e = inst.do_step(0.0, 1.0).unwrap_err();
        assert_eq!(e.kind, FailureKind::Failed);
        assert_eq!(
            e.message.matches("outside the device's range").count(),
            1,
            "{}",
            e.message
        );
    }

    #[test]
    fn single_parameter_checks_use_the_core_ranges() {
        let check =
            |name: &str, x: f64| check_single_parameter(description::by_name(name).unwrap(), x);
        assert!(check("c0a", -1.0).is_err());
        assert!(check("c0a", 0.0).is_ok());
        assert!(check("n", 0.5).is_err());
        assert!(check("n", 21.0).is_err());
        assert!(check("n", 1.0).is_ok());
        assert!(
            check("beta", 3.63e6).is_ok(),
            "beta vs gamma is checked at exit"
        );
        assert!(check("beta", f64::NAN).is_err());
        assert!(check("gamma", 0.0).is_err());
        assert!(check("lambda", 1.0).is_ok());
        assert!(check("lambda", 1.0 + 1e-12).is_err());
        assert!(check("sample_period", 0.0).is_err());
        assert!(check("P0_3", -1.0).is_err());
        assert!(check("tolerance", 1e-20).is_err());
        assert!(check("x0", f64::INFINITY).is_err());
        assert!(check("theta2_start", f64::NAN).is_err());
        let e = check("lambda", 2.0).unwrap_err().to_string();
        assert!(e.contains("lambda") && e.contains("(0, 1]"), "{e}");
    }

    #[test]
    fn cross_parameter_rules_are_checked_at_exit_and_can_be_fixed() {
        let mut inst = instance();
        inst.enter_initialization_mode().unwrap();
        // switching to the spencer1997 set one parameter at a time passes through beta > gamma
        inst.set_real(&[vr("beta")], &[3.63e6]).unwrap();
        let e = inst.exit_initialization_mode().unwrap_err();
        assert_eq!(e.kind, FailureKind::Rejected);
        assert!(e.message.contains("beta"), "{}", e.message);
        assert_eq!(inst.state(), State::InitializationMode);
        assert!(inst.get_real(&[vr("F")], &mut [0.0]).is_err());
        inst.set_real(&[vr("gamma")], &[3.63e6]).unwrap();
        inst.exit_initialization_mode().unwrap();
    }

    #[test]
    fn tunable_and_fixed_parameters() {
        let mut inst = running();
        inst.set_boolean(&[vr("identification_enabled")], &[false])
            .unwrap();
        assert!(!inst.data.sim.as_ref().unwrap().config().identifier.enabled);
        let mut b = [true];
        inst.get_boolean(&[vr("identification_enabled")], &mut b)
            .unwrap();
        assert!(!b[0]);
        assert!(inst.set_real(&[vr("sigma2")], &[1.0]).is_err());
        let mut i = [0];
        inst.get_integer(&[vr("identifier_source")], &mut i)
            .unwrap();
        assert_eq!(i[0], 1);
    }

    #[test]
    fn initialization_outputs_and_master_tolerance() {
        let mut inst = instance();
        inst.setup_experiment(Some(1e-9), 2.0, Some(3.0)).unwrap();
        inst.set_real(&[vr("x"), vr("xdot")], &[0.01, 0.2]).unwrap();
        inst.enter_initialization_mode().unwrap();
        assert_eq!(get(&mut inst, "y"), 0.01);
        let f0 = get(&mut inst, "F");
        let p = PlantParameters::default();
        let expected = p.c1a * p.c0a * 0.2 / (p.c0a + p.c1a);
        assert!(
            (f0 - expected).abs() < 1e-9 * expected.abs(),
            "{f0} vs {expected}"
        );
        inst.exit_initialization_mode().unwrap();
        assert_eq!(inst.data.sim.as_ref().unwrap().config().tolerance, 1e-9);
        assert_eq!(get(&mut inst, "tolerance"), DEFAULT_TOLERANCE);
        assert_eq!(get(&mut inst, "F"), f0);
        assert_eq!(inst.last_successful_time(), 2.0);
        inst.do_step(2.0, 0.5).unwrap();
        assert!(inst.do_step(2.5, 0.6).is_err(), "beyond stopTime");
        inst.do_step(2.5, 0.5).unwrap();
        assert_eq!(inst.last_successful_time(), 3.0);
    }

    #[test]
    fn warnings_for_negative_voltage_dropouts_and_der_x() {
        let mut inst = running();
        inst.set_real(&[vr("v")], &[-1.0]).unwrap();
        assert!(inst.warned);
        inst.warned = false;
        inst.set_integer(&[], &[]).unwrap();
        let mut inst = instance();
        inst.set_integer(&[vr("identifier_source")], &[2]).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        inst.set_real(&[vr("F_measured"), vr("xdot")], &[f64::NAN, 0.1])
            .unwrap();
        assert!(get(&mut inst, "F_measured").is_nan());
        inst.do_step(0.0, 0.01).unwrap();
        assert!(inst.warned, "skipped samples are reported");
        inst.warned = false;
        let xdot = get(&mut inst, "xdot");
        inst.set_real_input_derivatives(&[vr("x")], &[1], &[xdot])
            .unwrap();
        inst.do_step(0.01, 0.01).unwrap();
        inst.set_real(&[vr("F_measured")], &[10.0]).unwrap();
        inst.warned = false;
        inst.set_real_input_derivatives(&[vr("x")], &[1], &[xdot + 1.0])
            .unwrap();
        inst.do_step(0.02, 0.01).unwrap();
        assert!(inst.warned, "an inconsistent der(x) is reported");
    }

    /// Input derivatives set in initialization mode apply to the first step, like those set
    /// at a communication point (and equal the core's semantics).
    #[test]
    fn input_derivatives_match_the_core() {
        let d = InputDerivatives {
            xdot: -3.0,
            v: 2.0,
            f_measured: 0.0,
        };
        let inputs = Inputs {
            x: 0.001,
            xdot: 0.1,
            v: 0.5,
            f_measured: 0.0,
            f_desired: 0.0,
        };
        let mut reference = Simulation::new(Config::default(), 0.0, inputs).unwrap();
        reference.set_input_derivatives(d).unwrap();
        reference.step(0.01).unwrap();
        let mut inst = instance();
        inst.set_real(&[vr("x"), vr("xdot"), vr("v")], &[0.001, 0.1, 0.5])
            .unwrap();
        inst.set_real_input_derivatives(&[vr("xdot"), vr("v")], &[1, 1], &[-3.0, 2.0])
            .unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        inst.do_step(0.0, 0.01).unwrap();
        assert_eq!(inst.data.sim.as_ref().unwrap(), &reference);
    }

    /// The master's communication points place the steps among the identifier samples, not the
    /// sum of the step sizes: with t_i = i·h passed as the points and h = 0.25 ms, the sample
    /// at k·Ts is processed in the step that starts at it, on every step of 10 s. (Regression:
    /// the FMU summed h itself, drifted from i·h by more than the samples' tolerance after
    /// 5.5 s, and took each sample one step early from then on; found in the building example.)
    #[test]
    fn samples_follow_the_masters_communication_points() {
        let mut inst = running();
        let h = 2.5e-4;
        for i in 0..40_000u64 {
            inst.do_step(i as f64 * h, h).unwrap();
            // samples k·1 ms with k·Ts < (i + 1)·h: ⌈(i + 1)/4⌉ of them
            let expected = (i + 1).div_ceil(4);
            let sim = inst.data.sim.as_ref().unwrap();
            assert_eq!(
                sim.sample_counts().0,
                expected,
                "after the step from t = {}",
                i as f64 * h
            );
        }
    }

    /// The dependencies declared in ModelStructure are the true ones: perturbing a known
    /// changes exactly the unknowns that declare it, for one identifier model or the other
    /// (the declaration covers both).
    #[test]
    fn model_structure_dependencies_are_exact() {
        let outputs_of = |inst: &mut Instance| -> Vec<f64> {
            description::OUTPUTS
                .iter()
                .map(|u| {
                    let v = &description::VARIABLES[u.position];
                    match v.ty {
                        VarType::Integer => {
                            let mut x = [0];
                            inst.get_integer(&[v.vr], &mut x).unwrap();
                            f64::from(x[0])
                        }
                        _ => get(inst, v.name),
                    }
                })
                .collect()
        };
        let base_inputs = [
            ("x", 0.004),
            ("xdot", 0.05),
            ("v", 0.8),
            ("F_measured", 3.0),
        ];
        let bank_theta_start: Vec<(String, f64)> = (1..=20)
            .map(|i| (format!("bank_theta_start_{i}"), 10.0 * i as f64 + 3.0))
            .chain((1..=23).map(|i| (format!("bw_theta_start_{i}"), 7.0 * i as f64 - 2.0)))
            .collect();
        let nonzero: Vec<(&str, f64)> = [
            ("k1", 500.0),
            ("theta1_start", 2e5),
            ("theta2_start", 3e7),
            ("theta3_start", 1e7),
            ("theta4_start", 4000.0),
        ]
        .into_iter()
        .chain(bank_theta_start.iter().map(|(n, x)| (n.as_str(), *x)))
        .collect();
        let n_initial = description::INITIAL_UNKNOWNS.len();
        let n_outputs = description::OUTPUTS.len();
        let n = description::VARIABLES.len();
        let mut observed_initial = vec![vec![false; n]; n_initial];
        let mut observed_outputs = vec![vec![false; n]; n_outputs];
        for model in [1, 2, 3] {
            let configured = |inst: &mut Instance| {
                for (n, x) in base_inputs.iter().chain(&nonzero) {
                    inst.set_real(&[vr(n)], &[*x]).unwrap();
                }
                inst.set_integer(&[vr("identifier_model")], &[model])
                    .unwrap();
            };
            // Initial unknowns: perturb each input and parameter in initialization mode.
            let init = |perturb: Option<(&str, f64)>| -> Vec<f64> {
                let mut inst = instance();
                configured(&mut inst);
                inst.enter_initialization_mode().unwrap();
                if let Some((n, x)) = perturb {
                    let v = description::by_name(n).unwrap();
                    match v.ty {
                        VarType::Real => inst.set_real(&[v.vr], &[x]).unwrap(),
                        VarType::Integer => inst.set_integer(&[v.vr], &[x as i32]).unwrap(),
                        VarType::Boolean => inst.set_boolean(&[v.vr], &[x == 0.0]).unwrap(),
                    }
                }
                outputs_of(&mut inst)
            };
            let base = init(None);
            for (p, known) in description::VARIABLES.iter().enumerate() {
                if known.causality == Causality::Output {
                    continue;
                }
                let current = match known.ty {
                    VarType::Real => {
                        let mut inst = instance();
                        inst.enter_initialization_mode().unwrap();
                        base_inputs
                            .iter()
                            .chain(&nonzero)
                            .find(|(n, _)| *n == known.name)
                            .map_or_else(|| get(&mut inst, known.name), |(_, x)| *x)
                    }
                    VarType::Integer => 1.0,
                    VarType::Boolean => 1.0,
                };
                let perturbed = match known.ty {
                    VarType::Integer => 2.0,
                    _ if known.name == "lambda" => 0.99,
                    // keeps beta <= gamma
                    _ if known.name == "gamma" => current * 1.1,
                    _ if current == 0.0 => 0.01,
                    _ => current * 0.9,
                };
                let changed = init(Some((known.name, perturbed)));
                for k in 0..n_initial {
                    observed_initial[k][p] |= changed[k] != base[k];
                }
            }
            // Outputs at a communication point: perturb each input after some steps.
            let mut inst = instance();
            configured(&mut inst);
            inst.enter_initialization_mode().unwrap();
            inst.exit_initialization_mode().unwrap();
            for k in 0..50 {
                inst.do_step(k as f64 * 1e-3, 1e-3).unwrap();
            }
            let base = outputs_of(&mut inst);
            for (p, known) in description::VARIABLES.iter().enumerate() {
                if known.causality != Causality::Input {
                    continue;
                }
                let mut probe = Instance::new(Api::Fmi2, Logger::silent());
                probe.data = inst.data.clone();
                let x = get(&mut probe, known.name);
                probe.set_real(&[known.vr], &[x * 1.1 + 0.01]).unwrap();
                let changed = outputs_of(&mut probe);
                for k in 0..n_outputs {
                    observed_outputs[k][p] |= changed[k] != base[k];
                }
            }
        }
        for (what, unknowns, observed) in [
            (
                "InitialUnknowns",
                &description::INITIAL_UNKNOWNS[..],
                &observed_initial,
            ),
            ("Outputs", &description::OUTPUTS[..], &observed_outputs),
        ] {
            for (u, seen) in unknowns.iter().zip(observed) {
                for (p, known) in description::VARIABLES.iter().enumerate() {
                    let declared = u.dependencies.contains(&p);
                    // v_inverse's fallback (a flat map) is a switch on the sign of
                    // (F_desired − F_fit)·F_fit: F_fit's inputs and parameters are declared,
                    // and change it only where the switch flips (see
                    // v_inverse_falls_back_on_the_fitted_force). Declared ⊇ observed there.
                    if description::VARIABLES[u.position].name == "v_inverse" && declared {
                        continue;
                    }
                    assert_eq!(
                        declared,
                        seen[p],
                        "{what}: {} vs {} (declared {declared}, observed {})",
                        description::VARIABLES[u.position].name,
                        known.name,
                        seen[p]
                    );
                }
            }
        }
    }

    /// Without voltage sensitivity (θ̂ = 0) v_inverse is the clipped-optimal rule on the force
    /// the identifier fits: F_measured with identifier_source = 2, the plant's F otherwise.
    #[test]
    fn v_inverse_falls_back_on_the_fitted_force() {
        for model in [1, 2, 3] {
            let mut inst = instance();
            inst.set_integer(
                &[vr("identifier_model"), vr("identifier_source")],
                &[model, 2],
            )
            .unwrap();
            inst.enter_initialization_mode().unwrap();
            inst.exit_initialization_mode().unwrap();
            let at = |inst: &mut Instance, f_measured: f64, f_desired: f64| {
                inst.set_real(
                    &[vr("xdot"), vr("F_measured"), vr("F_desired")],
                    &[0.05, f_measured, f_desired],
                )
                .unwrap();
                get(inst, "v_inverse")
            };
            assert_eq!(at(&mut inst, 100.0, 200.0), 2.25, "model {model}");
            assert_eq!(at(&mut inst, 300.0, 200.0), 0.0, "model {model}");
            assert_eq!(at(&mut inst, -100.0, -200.0), 2.25, "model {model}");
            inst.set_real(&[vr("v_max")], &[1.5]).unwrap();
            assert_eq!(at(&mut inst, 100.0, 200.0), 1.5, "model {model}");
        }
    }
}
