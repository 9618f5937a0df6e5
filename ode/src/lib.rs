//! Allocation-free explicit Runge–Kutta integrators for small fixed-size ODE systems.
//!
//! Built for the plant FMU of hydroarm: the FMU integrates its 10 states from one communication point to the next
//! while the input is held constant (zero-order hold). Hence the shape of the API:
//!
//! - [`Dopri5::integrate`] runs from `t0` exactly to `t1` and can be called again for the next interval. It keeps
//!   the step size (and the step controller's memory) between calls, but it re-evaluates the first stage at every
//!   call, because the input, and with it the derivative, changes at the interval boundary.
//! - [`Rk4`] is the fixed-step alternative, with equal sub-steps and time computed as `t0 + k h`.
//! - [`Solver`] selects one of them at run time.
//! - The whole integrator state that influences future results is a few `f64`s ([`Dopri5::state`]), so an FMU can
//!   save and restore it bit for bit.
//!
//! State vectors are `[f64; N]` and every stage buffer lives inside the solver, so stepping never allocates.
#![forbid(unsafe_code)]

mod dopri5;
mod error;
mod rk4;
mod solver;

pub use dopri5::{DOPRI5_STATE_LEN, Dopri5, Tolerances};
pub use error::{OdeError, Short};
pub use rk4::Rk4;
pub use solver::Solver;

/// A system of ordinary differential equations `ẋ = f(t, x)` of fixed dimension `N`.
pub trait OdeSystem<const N: usize> {
    /// Writes `f(t, x)` into `dx`. Must not allocate if the caller wants an allocation-free integration.
    fn rhs(&self, t: f64, x: &[f64; N], dx: &mut [f64; N]);
}

/// Work counters of one `integrate` call.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps (error too large, or a non-finite trial state).
    pub rejected: u64,
    /// Evaluations of the right-hand side.
    pub rhs_evals: u64,
}

impl Stats {
    /// Adds the counters of `other` to `self` (for totals over many calls).
    pub fn accumulate(&mut self, other: &Stats) {
        self.steps += other.steps;
        self.rejected += other.rejected;
        self.rhs_evals += other.rhs_evals;
    }
}
