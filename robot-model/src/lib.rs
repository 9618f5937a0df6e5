//! Physics of the two-link hydraulic manipulator of the hydroarm project (MODEL.md §1–§3 and §6.3).
//!
//! This crate is shared by the plant FMU, which integrates the full 10-state model, and by the controller's
//! model-based ("complete") compensation, which inverts it. It is pure: plain data, closed-form functions, no I/O
//! and no heap allocation.
//!
//! - [`arm`]: rigid two-link arm, `D(q) q̈ + H(q, q̇) + G(q) = τ`.
//! - [`geometry`]: cylinder mounting, length, moment arm and axis angle.
//! - [`actuator`]: servovalve and cylinder data, orifice flow.
//! - [`coupling`]: piston force between cylinders and arm, forward and inverse dynamics.
//! - [`prepared`]: the forward dynamics and valve flow with the parameter-derived constants computed once, for
//!   the plant's right-hand side.
//! - [`split`]: the plant split along its power bond into the hydraulic drive and the arm (two FMUs).
#![forbid(unsafe_code)]

pub mod actuator;
pub mod arm;
pub mod coupling;
pub mod geometry;
pub mod prepared;
pub mod split;

pub use actuator::{ActuatorParams, ssqrt, valve_flow, valve_opening};
pub use arm::{ArmParams, ArmTerms};
pub use coupling::{
    forward_dynamics, forward_dynamics_with, holding_pressure, inverse_dynamics_pressure,
};
pub use geometry::{CylinderKinematics, CylinderMount, Geometry};
pub use prepared::{JointTrig, MountKinematics, PreparedModel};
pub use split::{N_ARM, N_DRIVE, PreparedArm, PreparedDrive};

/// Every physical parameter of the robot: arm, cylinder mounting and the (identical) actuators.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RobotParams {
    /// Links.
    pub arm: ArmParams,
    /// Cylinder mounting.
    pub geometry: Geometry,
    /// Valve and cylinder, the same for both joints.
    pub actuator: ActuatorParams,
}

impl RobotParams {
    /// See [`inverse_dynamics_pressure`].
    pub fn inverse_dynamics_pressure(
        &self,
        q: &[f64; 2],
        dq: &[f64; 2],
        ddq: &[f64; 2],
    ) -> [f64; 2] {
        inverse_dynamics_pressure(self, q, dq, ddq)
    }

    /// See [`forward_dynamics`].
    pub fn forward_dynamics(&self, q: &[f64; 2], dq: &[f64; 2], p_load: &[f64; 2]) -> [f64; 2] {
        forward_dynamics(self, q, dq, p_load)
    }
}
