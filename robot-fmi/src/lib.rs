//! The robot's physical parameters as FMI 2.0 parameter variables, shared by the plant FMU and the controller FMU.
//!
//! The controller carries its own copy of the robot model for its model-based compensation. Both FMUs therefore
//! declare the same block of parameters (same names, units, start values), and a user can study model mismatch by
//! giving the two FMUs different values.
//!
//! - [`params`]: the parameter block ([`parameters`]), and the way back from the value store to
//!   [`RobotParams`](robot_model::RobotParams) ([`robot_params`]).
//! - [`units`]: the unit declarations both FMUs use ([`UNITS`]).
//! - [`run_state`]: the FMU-state record of a running simulator (the split plant's FMUs).
//! - [`solver`]: the integrator's relative tolerance, from the host or `solver.rtol`.
//!
//! An FMU's table is assembled from these blocks and its own with [`fmi2_export::concat()`] and numbered with
//! [`fmi2_export::table::numbered`]; [`first_vr`] finds the block in it.
#![forbid(unsafe_code)]

pub mod params;
pub mod run_state;
pub mod solver;
pub mod units;

pub use params::{
    Bound, InvalidParameter, N_PARAMS, NAMES, first_vr, from_array, parameters, read, robot_params,
    to_array, validate,
};
pub use units::UNITS;
