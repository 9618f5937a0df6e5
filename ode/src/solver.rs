//! Run-time choice of integrator.

use crate::dopri5::DOPRI5_STATE_LEN;
use crate::{Dopri5, OdeError, OdeSystem, Rk4, Stats};

/// One of the integrators, chosen at run time (for instance from an FMU parameter).
#[derive(Debug, Clone)]
pub enum Solver<const N: usize> {
    /// Error-controlled Dormand–Prince 5(4).
    Dopri5(Dopri5<N>),
    /// Fixed-step classic RK4.
    Rk4(Rk4<N>),
}

impl<const N: usize> Solver<N> {
    /// Number of `f64`s in [`Solver::state`].
    pub const STATE_LEN: usize = DOPRI5_STATE_LEN;

    /// Integrates `x` from `t0` to exactly `t1`; see [`Dopri5::integrate`] and [`Rk4::integrate`].
    pub fn integrate<S: OdeSystem<N> + ?Sized>(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        x: &mut [f64; N],
    ) -> Result<Stats, OdeError> {
        match self {
            Solver::Dopri5(s) => s.integrate(sys, t0, t1, x),
            Solver::Rk4(s) => s.integrate(sys, t0, t1, x),
        }
    }

    /// Advances a model's state `x` at time `*t` over one interval of `h` (a co-simulation step),
    /// adding the work to `total`. On success `*t` is `*t + h`; on an error that says where the
    /// integration stopped, `*t` is that time and `x` its last accepted state, so that a model can
    /// report how far it got.
    pub fn advance<S: OdeSystem<N> + ?Sized>(
        &mut self,
        sys: &S,
        t: &mut f64,
        x: &mut [f64; N],
        h: f64,
        total: &mut Stats,
    ) -> Result<(), OdeError> {
        let t1 = *t + h;
        match self.integrate(sys, *t, t1, x) {
            Ok(stats) => {
                *t = t1;
                total.accumulate(&stats);
                Ok(())
            }
            Err(err) => {
                if let OdeError::StepSizeUnderflow { t: reached }
                | OdeError::NonFinite { t: reached }
                | OdeError::TooManySteps { t: reached, .. } = err
                {
                    *t = reached;
                }
                Err(err)
            }
        }
    }

    /// The integrator's memory between calls (all zeros for RK4, which has none).
    pub fn state(&self) -> [f64; DOPRI5_STATE_LEN] {
        match self {
            Solver::Dopri5(s) => s.state(),
            Solver::Rk4(_) => [0.0; DOPRI5_STATE_LEN],
        }
    }

    /// Restores a value returned by [`Solver::state`].
    pub fn set_state(&mut self, state: [f64; DOPRI5_STATE_LEN]) {
        if let Solver::Dopri5(s) = self {
            s.set_state(state);
        }
    }

    /// Forgets the step size history.
    pub fn reset(&mut self) {
        if let Solver::Dopri5(s) = self {
            s.reset();
        }
    }
}
