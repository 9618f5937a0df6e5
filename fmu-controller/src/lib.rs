//! Controller of the two-link hydraulic manipulator: the adaptive geometrical compensation scheme of \[Z\] and the
//! variants of spec sec. 9, as pure allocation-free Rust (the FMI layer binds it elsewhere).
//!
//! - [`trajectory`]: quintic point-to-point reference (sec. 4).
//! - [`feedforward`]: geometric, modified (gravity factor) and complete compensation (sec. 6).
//! - [`history`], [`rgls`], [`gmv`]: ARAR model, recursive generalised least squares and the GMV law (sec. 7).
//! - [`baseline`]: P and PID (sec. 8).
//! - [`design`]: initial estimates, μ, covariances and gains from the plant parameters (sec. 8).
//! - [`scheme`], [`controller`]: the eleven schemes and one control sample for both joints (sec. 5, 9).
//!
//! Units inside the adaptive loop: `δq` in mrad, `δu` in V. Everything else is SI.
#![forbid(unsafe_code)]

pub mod baseline;
pub mod controller;
pub mod design;
pub mod error;
pub mod feedforward;
pub mod gmv;
pub mod history;
pub mod rgls;
pub mod scheme;
pub mod trajectory;

pub use controller::{
    AdaptiveController, ControllerConfig, ControllerInputs, ControllerOutputs, ControllerState,
    FeedbackKind, JointSettings, JointState,
};
pub use error::ControllerError;
pub use feedforward::{FactorRule, FeedforwardKind};
pub use scheme::Scheme;
pub use trajectory::{QuinticTrajectory, RefSample};
