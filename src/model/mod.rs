//! Pure-Rust physics and identification: no FFI here (the FMI layer in [`crate::fmi`] is a thin
//! adapter around [`Simulation`]).
//!
//! Equation numbers are those of Alvarez & Jiménez (2002) as laid out in
//! `docs/model.md`.

pub mod bank;
pub mod identifier;
pub mod integrator;
pub mod params;
pub mod plant;
mod plant_ode;
pub mod rosenbrock;
pub mod scenario;
pub mod simulation;
mod step_control;

pub use bank::{BankIdentifier, BankRecovered, BankSettings, IdentifierModel, InverseModel};
pub use identifier::{ForceSource, Identifier, IdentifierSettings, Recovered};
pub use params::{ParameterError, PlantParameters, Preset};
pub use plant::PlantState;
pub use simulation::{
    Config, InputDerivatives, Inputs, Method, Outputs, Simulation, SimulationError, Warnings,
    DEFAULT_TOLERANCE, OUTPUT_COUNT,
};
