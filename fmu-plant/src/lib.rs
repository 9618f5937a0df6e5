//! Plant model of the hydroarm co-simulation: the two-link hydraulic manipulator (spec `model.md`, sec. 3).
//!
//! - [`robot`]: the 10-state model, its right-hand side, static equilibrium, outputs and energy.
//! - [`simulator`]: the model together with an integrator and a held input, stepped from one communication
//!   point to the next; this is what the FMI layer drives.
//!
//! Pure Rust without FFI: the FMI 2.0 export is layered on top of this crate.
#![forbid(unsafe_code)]

pub mod robot;
pub mod simulator;

pub use robot::{HeldInput, HydraulicRobot, N_INPUTS, N_STATES, PlantError, PlantOutputs, state};
pub use simulator::{PlantSimulator, SolverChoice};
