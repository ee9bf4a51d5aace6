//! Pure-Rust physics and identification: no FFI here (the FMI layer in [`crate::fmi`] is a thin
//! adapter around [`Simulation`]).
//!
//! Equation numbers are those of Alvarez & Jiménez (2002) as laid out in
//! `docs/model.md`.

pub mod identify;
pub mod integrator;
pub mod math;
pub mod params;
pub mod plant;
mod plant_ode;
pub mod rosenbrock;
pub mod scenario;
pub mod simulation;
mod step_control;

/// The observer bank of docs/model.md §7 (its earlier path).
pub use identify::bank;
/// The Bouc-Wen bank of docs/model.md §8.
pub use identify::bw;
/// The paper's identifier of docs/model.md §2-3 (its earlier path).
pub use identify::paper as identifier;

pub use identify::bank::{BankIdentifier, BankSettings};
pub use identify::bw::{BwIdentifier, BwSettings};
pub use identify::paper::{ForceSource, Identifier, IdentifierSettings, Recovered};
pub use identify::{BankRecovered, IdentifierModel, InverseModel, SlidingValues, SteadyMap};
pub use params::{ParameterError, PlantParameters, Preset};
pub use plant::PlantState;
pub use simulation::{
    Config, InputDerivatives, Inputs, Method, Outputs, Simulation, SimulationError, Warnings,
    DEFAULT_TOLERANCE, OUTPUT_COUNT,
};
