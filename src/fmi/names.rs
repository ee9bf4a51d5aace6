//! The variables, log categories and capabilities the FMI layer implements: the code's side of
//! the contract with `modelDescription/modelDescription.xml`.
//!
//! This file is shared: the `modeldesc` crate (which `build.rs` calls) includes it (`#[path]`)
//! to check the model description against it, and the crate uses it to bind each variable to the model. It must therefore stay
//! self-contained (no `crate::` paths, no dependencies).

/// FMI 2.0 base type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `fmi2Real` (f64).
    Real,
    /// `fmi2Integer` (i32).
    Integer,
    /// `fmi2Boolean` (i32: 0 or 1).
    Boolean,
}

impl VarType {
    /// The XML element name (`Real`, `Integer`, `Boolean`).
    pub const fn xml_name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
        }
    }
}

/// FMI 2.0 causality (only those the FMU uses).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Causality {
    /// Set by the master at communication points.
    Input,
    /// Computed by the FMU.
    Output,
    /// Set by the master before (fixed) or also during (tunable) the run.
    Parameter,
}

impl Causality {
    /// The XML attribute value.
    pub const fn xml_name(self) -> &'static str {
        match self {
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Parameter => "parameter",
        }
    }
}

/// FMI 2.0 variability (only those the FMU uses).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variability {
    /// Set before the end of initialization only.
    Fixed,
    /// Can also be set at communication points (stepComplete).
    Tunable,
    /// Continuous in time.
    Continuous,
    /// Changes only at discrete instants (here: identifier samples).
    Discrete,
}

impl Variability {
    /// The XML attribute value.
    pub const fn xml_name(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Continuous => "continuous",
            Variability::Discrete => "discrete",
        }
    }
}

/// An input of `mrdamper::model::Inputs`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum InputVar {
    /// x, m.
    X,
    /// ẋ, m/s.
    Xdot,
    /// v, V.
    V,
    /// F_measured, N.
    FMeasured,
    /// F_desired, N (only `v_inverse` uses it).
    FDesired,
}

/// An output of `mrdamper::model::Outputs`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OutputVar {
    /// Plant force F.
    F,
    /// F̂.
    FHat,
    /// Target − F̂.
    FError,
    /// θ̂ component 0..=3.
    Theta(usize),
    /// σ0.
    Sigma0,
    /// σ1.
    Sigma1,
    /// a0.
    A0,
    /// a1.
    A1,
    /// ẑ.
    ZHat,
    /// z.
    Z,
    /// y.
    Y,
    /// u.
    U,
    /// θ̂ of the observer bank, term 0..=19 (docs/model.md §7 order).
    BankTheta(usize),
    /// Steady-sliding yield force F_y(v).
    YieldForce,
    /// Steady-sliding (post-yield) damping c(v).
    PostYieldDamping,
    /// Identified stiffness k.
    StiffnessHat,
    /// Identified force offset f0.
    ForceOffset,
    /// Inverse model: F̂ at v = 0.
    FHatV0,
    /// Inverse model: ∂F̂/∂v.
    DFHatDv,
    /// θ̂ of the Bouc-Wen bank's reported model, term 0..=22 (docs/model.md §8 order).
    BwTheta(usize),
    /// ρ of the reported model.
    BwRho,
    /// m* of the reported model (Integer).
    BwSelected,
    /// The voltage the identified model uses: û or v.
    UHat,
    /// Steady-voltage map: d²F̂/dv².
    D2FHatDv2,
    /// The inverse of the steady-voltage map at `F_desired`.
    VInverse,
}

/// A field of `mrdamper::model::IdentifierSettings`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum IdentifierVar {
    /// `enabled` (Boolean, tunable).
    Enabled,
    /// `source` (Integer code 1/2).
    Source,
    /// `forgetting_factor` λ (tunable).
    Lambda,
    /// `sample_period` Ts.
    SamplePeriod,
    /// `sigma2`.
    Sigma2,
    /// `theta_start[i]`.
    ThetaStart(usize),
    /// `p0_diagonal[i]`.
    P0(usize),
    /// `sigma1_min`.
    Sigma1Min,
    /// `kappa_min`.
    KappaMin,
    /// `covariance_trace_max`.
    CovarianceTraceMax,
    /// `excitation_min`.
    ExcitationMin,
    /// `Config::identifier_model` (Integer code 1/2).
    Model,
    /// `BankSettings::rates[i]`.
    BankRate(usize),
    /// `BankSettings::p0`.
    BankP0,
    /// `BankSettings::covariance_trace_max`.
    BankCovarianceTraceMax,
    /// `BankSettings::theta_start[i]`.
    BankThetaStart(usize),
    /// `BwSettings::rates[i]`.
    BwRate(usize),
    /// `BwSettings::rhos[i]`.
    BwRho(usize),
    /// `BwSettings::eta`.
    BwEta,
    /// `BwSettings::selection_time`.
    BwSelectionTime,
    /// `BwSettings::p0`.
    BwP0,
    /// `BwSettings::covariance_trace_max`.
    BwCovarianceTraceMax,
    /// `BwSettings::theta_start[i]`.
    BwThetaStart(usize),
    /// `Config::v_max` (tunable).
    VMax,
}

/// What a model variable is bound to in the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Binding {
    /// An input.
    Input(InputVar),
    /// An output.
    Output(OutputVar),
    /// A plant parameter, addressed by its name (`PlantParameters::get/set`).
    Plant,
    /// An identifier setting.
    Identifier(IdentifierVar),
    /// `Config::tolerance`.
    Tolerance,
}

/// One variable the code implements.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Known {
    /// Interface name (docs/interface.md).
    pub name: &'static str,
    /// Base type.
    pub ty: VarType,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Where its value lives.
    pub binding: Binding,
}

const fn input(name: &'static str, v: InputVar) -> Known {
    Known {
        name,
        ty: VarType::Real,
        causality: Causality::Input,
        variability: Variability::Continuous,
        binding: Binding::Input(v),
    }
}

const fn output(name: &'static str, v: OutputVar) -> Known {
    Known {
        name,
        ty: VarType::Real,
        causality: Causality::Output,
        variability: Variability::Continuous,
        binding: Binding::Output(v),
    }
}

const fn plant(name: &'static str) -> Known {
    Known {
        name,
        ty: VarType::Real,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        binding: Binding::Plant,
    }
}

const fn param(name: &'static str, ty: VarType, variability: Variability, b: Binding) -> Known {
    Known {
        name,
        ty,
        causality: Causality::Parameter,
        variability,
        binding: b,
    }
}

const fn fixed(name: &'static str, v: IdentifierVar) -> Known {
    param(
        name,
        VarType::Real,
        Variability::Fixed,
        Binding::Identifier(v),
    )
}

/// Every variable of docs/interface.md with the type, causality and variability the code
/// implements.
/// A `static`, not a `const`: indexing a `const` array with a run-time index copies the whole
/// array to the stack first (it was a tenth of fmi2SetReal/fmi2GetReal).
pub static KNOWN: [Known; 173] = [
    input("x", InputVar::X),
    input("xdot", InputVar::Xdot),
    input("v", InputVar::V),
    input("F_measured", InputVar::FMeasured),
    output("F", OutputVar::F),
    output("F_hat", OutputVar::FHat),
    output("F_error", OutputVar::FError),
    output("theta1", OutputVar::Theta(0)),
    output("theta2", OutputVar::Theta(1)),
    output("theta3", OutputVar::Theta(2)),
    output("theta4", OutputVar::Theta(3)),
    output("sigma0", OutputVar::Sigma0),
    output("sigma1", OutputVar::Sigma1),
    output("a0", OutputVar::A0),
    output("a1", OutputVar::A1),
    output("z_hat", OutputVar::ZHat),
    output("z", OutputVar::Z),
    output("y", OutputVar::Y),
    output("u", OutputVar::U),
    plant("c0a"),
    plant("c0b"),
    plant("k0"),
    plant("c1a"),
    plant("c1b"),
    plant("k1"),
    plant("x0"),
    plant("alpha_a"),
    plant("alpha_b"),
    plant("gamma"),
    plant("beta"),
    plant("A"),
    plant("n"),
    plant("eta"),
    param(
        "identification_enabled",
        VarType::Boolean,
        Variability::Tunable,
        Binding::Identifier(IdentifierVar::Enabled),
    ),
    param(
        "identifier_source",
        VarType::Integer,
        Variability::Fixed,
        Binding::Identifier(IdentifierVar::Source),
    ),
    param(
        "lambda",
        VarType::Real,
        Variability::Tunable,
        Binding::Identifier(IdentifierVar::Lambda),
    ),
    fixed("sample_period", IdentifierVar::SamplePeriod),
    fixed("sigma2", IdentifierVar::Sigma2),
    fixed("theta1_start", IdentifierVar::ThetaStart(0)),
    fixed("theta2_start", IdentifierVar::ThetaStart(1)),
    fixed("theta3_start", IdentifierVar::ThetaStart(2)),
    fixed("theta4_start", IdentifierVar::ThetaStart(3)),
    fixed("P0_1", IdentifierVar::P0(0)),
    fixed("P0_2", IdentifierVar::P0(1)),
    fixed("P0_3", IdentifierVar::P0(2)),
    fixed("P0_4", IdentifierVar::P0(3)),
    fixed("sigma1_min", IdentifierVar::Sigma1Min),
    fixed("kappa_min", IdentifierVar::KappaMin),
    fixed("covariance_trace_max", IdentifierVar::CovarianceTraceMax),
    param(
        "tolerance",
        VarType::Real,
        Variability::Fixed,
        Binding::Tolerance,
    ),
    fixed("excitation_min", IdentifierVar::ExcitationMin),
    param(
        "identifier_model",
        VarType::Integer,
        Variability::Fixed,
        Binding::Identifier(IdentifierVar::Model),
    ),
    fixed("bank_rate_1", IdentifierVar::BankRate(0)),
    fixed("bank_rate_2", IdentifierVar::BankRate(1)),
    fixed("bank_rate_3", IdentifierVar::BankRate(2)),
    fixed("bank_rate_4", IdentifierVar::BankRate(3)),
    fixed("bank_P0", IdentifierVar::BankP0),
    fixed(
        "bank_covariance_trace_max",
        IdentifierVar::BankCovarianceTraceMax,
    ),
    fixed("bank_theta_start_1", IdentifierVar::BankThetaStart(0)),
    fixed("bank_theta_start_2", IdentifierVar::BankThetaStart(1)),
    fixed("bank_theta_start_3", IdentifierVar::BankThetaStart(2)),
    fixed("bank_theta_start_4", IdentifierVar::BankThetaStart(3)),
    fixed("bank_theta_start_5", IdentifierVar::BankThetaStart(4)),
    fixed("bank_theta_start_6", IdentifierVar::BankThetaStart(5)),
    fixed("bank_theta_start_7", IdentifierVar::BankThetaStart(6)),
    fixed("bank_theta_start_8", IdentifierVar::BankThetaStart(7)),
    fixed("bank_theta_start_9", IdentifierVar::BankThetaStart(8)),
    fixed("bank_theta_start_10", IdentifierVar::BankThetaStart(9)),
    fixed("bank_theta_start_11", IdentifierVar::BankThetaStart(10)),
    fixed("bank_theta_start_12", IdentifierVar::BankThetaStart(11)),
    fixed("bank_theta_start_13", IdentifierVar::BankThetaStart(12)),
    fixed("bank_theta_start_14", IdentifierVar::BankThetaStart(13)),
    fixed("bank_theta_start_15", IdentifierVar::BankThetaStart(14)),
    fixed("bank_theta_start_16", IdentifierVar::BankThetaStart(15)),
    fixed("bank_theta_start_17", IdentifierVar::BankThetaStart(16)),
    fixed("bank_theta_start_18", IdentifierVar::BankThetaStart(17)),
    fixed("bank_theta_start_19", IdentifierVar::BankThetaStart(18)),
    fixed("bank_theta_start_20", IdentifierVar::BankThetaStart(19)),
    output("bank_theta_1", OutputVar::BankTheta(0)),
    output("bank_theta_2", OutputVar::BankTheta(1)),
    output("bank_theta_3", OutputVar::BankTheta(2)),
    output("bank_theta_4", OutputVar::BankTheta(3)),
    output("bank_theta_5", OutputVar::BankTheta(4)),
    output("bank_theta_6", OutputVar::BankTheta(5)),
    output("bank_theta_7", OutputVar::BankTheta(6)),
    output("bank_theta_8", OutputVar::BankTheta(7)),
    output("bank_theta_9", OutputVar::BankTheta(8)),
    output("bank_theta_10", OutputVar::BankTheta(9)),
    output("bank_theta_11", OutputVar::BankTheta(10)),
    output("bank_theta_12", OutputVar::BankTheta(11)),
    output("bank_theta_13", OutputVar::BankTheta(12)),
    output("bank_theta_14", OutputVar::BankTheta(13)),
    output("bank_theta_15", OutputVar::BankTheta(14)),
    output("bank_theta_16", OutputVar::BankTheta(15)),
    output("bank_theta_17", OutputVar::BankTheta(16)),
    output("bank_theta_18", OutputVar::BankTheta(17)),
    output("bank_theta_19", OutputVar::BankTheta(18)),
    output("bank_theta_20", OutputVar::BankTheta(19)),
    output("yield_force", OutputVar::YieldForce),
    output("post_yield_damping", OutputVar::PostYieldDamping),
    output("stiffness_hat", OutputVar::StiffnessHat),
    output("force_offset", OutputVar::ForceOffset),
    output("F_hat_v0", OutputVar::FHatV0),
    output("dF_hat_dv", OutputVar::DFHatDv),
    input("F_desired", InputVar::FDesired),
    fixed("bw_rate_1", IdentifierVar::BwRate(0)),
    fixed("bw_rate_2", IdentifierVar::BwRate(1)),
    fixed("bw_rate_3", IdentifierVar::BwRate(2)),
    fixed("bw_rate_4", IdentifierVar::BwRate(3)),
    fixed("bw_rate_5", IdentifierVar::BwRate(4)),
    fixed("bw_rate_6", IdentifierVar::BwRate(5)),
    fixed("bw_rho_1", IdentifierVar::BwRho(0)),
    fixed("bw_rho_2", IdentifierVar::BwRho(1)),
    fixed("bw_rho_3", IdentifierVar::BwRho(2)),
    fixed("bw_rho_4", IdentifierVar::BwRho(3)),
    fixed("bw_rho_5", IdentifierVar::BwRho(4)),
    fixed("bw_rho_6", IdentifierVar::BwRho(5)),
    fixed("bw_eta", IdentifierVar::BwEta),
    fixed("bw_selection_time", IdentifierVar::BwSelectionTime),
    fixed("bw_P0", IdentifierVar::BwP0),
    fixed(
        "bw_covariance_trace_max",
        IdentifierVar::BwCovarianceTraceMax,
    ),
    fixed("bw_theta_start_1", IdentifierVar::BwThetaStart(0)),
    fixed("bw_theta_start_2", IdentifierVar::BwThetaStart(1)),
    fixed("bw_theta_start_3", IdentifierVar::BwThetaStart(2)),
    fixed("bw_theta_start_4", IdentifierVar::BwThetaStart(3)),
    fixed("bw_theta_start_5", IdentifierVar::BwThetaStart(4)),
    fixed("bw_theta_start_6", IdentifierVar::BwThetaStart(5)),
    fixed("bw_theta_start_7", IdentifierVar::BwThetaStart(6)),
    fixed("bw_theta_start_8", IdentifierVar::BwThetaStart(7)),
    fixed("bw_theta_start_9", IdentifierVar::BwThetaStart(8)),
    fixed("bw_theta_start_10", IdentifierVar::BwThetaStart(9)),
    fixed("bw_theta_start_11", IdentifierVar::BwThetaStart(10)),
    fixed("bw_theta_start_12", IdentifierVar::BwThetaStart(11)),
    fixed("bw_theta_start_13", IdentifierVar::BwThetaStart(12)),
    fixed("bw_theta_start_14", IdentifierVar::BwThetaStart(13)),
    fixed("bw_theta_start_15", IdentifierVar::BwThetaStart(14)),
    fixed("bw_theta_start_16", IdentifierVar::BwThetaStart(15)),
    fixed("bw_theta_start_17", IdentifierVar::BwThetaStart(16)),
    fixed("bw_theta_start_18", IdentifierVar::BwThetaStart(17)),
    fixed("bw_theta_start_19", IdentifierVar::BwThetaStart(18)),
    fixed("bw_theta_start_20", IdentifierVar::BwThetaStart(19)),
    fixed("bw_theta_start_21", IdentifierVar::BwThetaStart(20)),
    fixed("bw_theta_start_22", IdentifierVar::BwThetaStart(21)),
    fixed("bw_theta_start_23", IdentifierVar::BwThetaStart(22)),
    param(
        "v_max",
        VarType::Real,
        Variability::Tunable,
        Binding::Identifier(IdentifierVar::VMax),
    ),
    output("bw_theta_1", OutputVar::BwTheta(0)),
    output("bw_theta_2", OutputVar::BwTheta(1)),
    output("bw_theta_3", OutputVar::BwTheta(2)),
    output("bw_theta_4", OutputVar::BwTheta(3)),
    output("bw_theta_5", OutputVar::BwTheta(4)),
    output("bw_theta_6", OutputVar::BwTheta(5)),
    output("bw_theta_7", OutputVar::BwTheta(6)),
    output("bw_theta_8", OutputVar::BwTheta(7)),
    output("bw_theta_9", OutputVar::BwTheta(8)),
    output("bw_theta_10", OutputVar::BwTheta(9)),
    output("bw_theta_11", OutputVar::BwTheta(10)),
    output("bw_theta_12", OutputVar::BwTheta(11)),
    output("bw_theta_13", OutputVar::BwTheta(12)),
    output("bw_theta_14", OutputVar::BwTheta(13)),
    output("bw_theta_15", OutputVar::BwTheta(14)),
    output("bw_theta_16", OutputVar::BwTheta(15)),
    output("bw_theta_17", OutputVar::BwTheta(16)),
    output("bw_theta_18", OutputVar::BwTheta(17)),
    output("bw_theta_19", OutputVar::BwTheta(18)),
    output("bw_theta_20", OutputVar::BwTheta(19)),
    output("bw_theta_21", OutputVar::BwTheta(20)),
    output("bw_theta_22", OutputVar::BwTheta(21)),
    output("bw_theta_23", OutputVar::BwTheta(22)),
    output("bw_rho", OutputVar::BwRho),
    Known {
        name: "bw_selected",
        ty: VarType::Integer,
        causality: Causality::Output,
        variability: Variability::Discrete,
        binding: Binding::Output(OutputVar::BwSelected),
    },
    output("u_hat", OutputVar::UHat),
    output("d2F_hat_dv2", OutputVar::D2FHatDv2),
    output("v_inverse", OutputVar::VInverse),
];

/// Log category: mode changes, effective settings, FMU-state operations.
pub const LOG_EVENTS: &str = "logEvents";
/// Log category: warnings.
pub const LOG_STATUS_WARNING: &str = "logStatusWarning";
/// Log category: errors.
pub const LOG_STATUS_ERROR: &str = "logStatusError";
/// Log category: every call.
pub const LOG_CALLS: &str = "logCalls";
/// Log category: switches all the others.
pub const LOG_ALL: &str = "logAll";

/// The log categories the code emits or honours, in the order of the model description.
pub const LOG_CATEGORIES: [&str; 5] = [
    LOG_EVENTS,
    LOG_STATUS_WARNING,
    LOG_STATUS_ERROR,
    LOG_CALLS,
    LOG_ALL,
];

/// The `<CoSimulation>` capability attributes the code implements, with their required values
/// (an absent attribute stands for the standard's default, given last).
pub const CAPABILITIES: [(&str, &str, &str); 11] = [
    ("needsExecutionTool", "false", "false"),
    ("canHandleVariableCommunicationStepSize", "true", "false"),
    ("canInterpolateInputs", "true", "false"),
    ("maxOutputDerivativeOrder", "0", "0"),
    ("canRunAsynchronuously", "false", "false"),
    ("canBeInstantiatedOnlyOncePerProcess", "false", "false"),
    ("canNotUseMemoryManagementFunctions", "true", "false"),
    ("canGetAndSetFMUstate", "true", "false"),
    ("canSerializeFMUstate", "true", "false"),
    ("providesDirectionalDerivative", "false", "false"),
    ("modelIdentifier", "MRDamper", ""),
];

/// The FMI 2.0 functions the binary exports: the 25 common functions and the
/// 9 Co-Simulation functions of `fmi2Functions.h` (34 in all).
pub const FMI2_FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// The FMI 3.0 functions the cdylib exports: every function of `fmi3Functions.h` (75), in the
/// order of its typedefs in `fmi3FunctionTypes.h`; those not supported answer fmi3Error.
pub const FMI3_FUNCTIONS: [&str; 75] = [
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];

/// Every function the cdylib exports, and nothing else: [`FMI2_FUNCTIONS`] then
/// [`FMI3_FUNCTIONS`] (one binary serves both FMUs).
pub const EXPORTED_FUNCTIONS: [&str; 109] = concat(FMI2_FUNCTIONS, FMI3_FUNCTIONS);

const fn concat<const A: usize, const B: usize, const C: usize>(
    a: [&'static str; A],
    b: [&'static str; B],
) -> [&'static str; C] {
    assert!(A + B == C, "the lengths add up");
    let mut out = [""; C];
    let mut i = 0;
    while i < A {
        out[i] = a[i];
        i += 1;
    }
    let mut j = 0;
    while j < B {
        out[A + j] = b[j];
        j += 1;
    }
    out
}

/// `#[no_mangle]` functions of dependencies that must not be exported from the FMU's binary
/// (fmi-sys's logger shim; `tests/fmi_crate.rs` checks the exported set with `nm`).
pub const FOREIGN_NO_MANGLE: [&str; 1] = ["callback_log"];

/// A module-definition (`.def`) file for the MSVC and MinGW linkers that exports
/// [`EXPORTED_FUNCTIONS`] (Windows DLLs export only what is listed or marked `dllexport`; rustc
/// marks every `#[no_mangle]` symbol, so the list is given explicitly, as on the other
/// platforms).
pub fn windows_module_definition(library: &str) -> String {
    let mut def = format!("LIBRARY {library}\nEXPORTS\n");
    for f in EXPORTED_FUNCTIONS {
        def.push_str(&format!("    {f}\n"));
    }
    def
}

/// The list for Apple's linker (`-exported_symbols_list`): [`EXPORTED_FUNCTIONS`] with the
/// leading underscore of Mach-O C symbols; everything else is hidden.
pub fn macos_exported_symbols() -> String {
    EXPORTED_FUNCTIONS
        .iter()
        .map(|f| format!("_{f}\n"))
        .collect()
}

/// The linker arguments of a cdylib that exports [`EXPORTED_FUNCTIONS`] and nothing else on
/// `target_os`/`target_env`, with the list written into `out_dir` (for the build scripts of
/// both cdylibs). `None` for a platform without a known mechanism.
pub fn export_link_args(
    target_os: &str,
    target_env: &str,
    out_dir: &std::path::Path,
    library: &str,
) -> std::io::Result<Option<String>> {
    Ok(Some(match (target_os, target_env) {
        ("linux", _) | ("android", _) | ("freebsd", _) => {
            let script = out_dir.join("exports.map");
            std::fs::write(&script, linker_version_script())?;
            format!("-Wl,--version-script={}", script.display())
        }
        ("macos", _) | ("ios", _) => {
            let list = out_dir.join("exports.txt");
            std::fs::write(&list, macos_exported_symbols())?;
            format!("-Wl,-exported_symbols_list,{}", list.display())
        }
        ("windows", "msvc") => {
            let def = out_dir.join("exports.def");
            std::fs::write(&def, windows_module_definition(library))?;
            format!("/DEF:{}", def.display())
        }
        ("windows", _) => {
            // MinGW's ld takes a .def file among its inputs
            let def = out_dir.join("exports.def");
            std::fs::write(&def, windows_module_definition(library))?;
            def.display().to_string()
        }
        _ => return Ok(None),
    }))
}

/// The GNU linker version script that exports [`EXPORTED_FUNCTIONS`] and nothing else (rustc's
/// own script lists every `#[no_mangle]` symbol of every crate as global; the explicit
/// `local:` entries override that). Written by the build scripts of both cdylibs.
pub fn linker_version_script() -> String {
    let mut map = String::from("{\n  global:\n");
    for f in EXPORTED_FUNCTIONS {
        map.push_str(&format!("    {f};\n"));
    }
    map.push_str("  local:\n");
    for symbol in FOREIGN_NO_MANGLE {
        map.push_str(&format!("    {symbol};\n"));
    }
    map.push_str("    *;\n};\n");
    map
}
