//! The FMU-state record of a model crate's running simulator: the tolerance, the parameters,
//! the state vector and its time, the integrator's memory and its work counters. The split
//! plant's two FMUs save and restore their simulators through it.

use fmi2_export::{StateError, StateReader, StateWriter};
use ode::{DOPRI5_STATE_LEN, Stats};
use robot_model::RobotParams;

use crate::{N_PARAMS, from_array, to_array};

/// A simulator of `N` states, as saved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunState<const N: usize> {
    /// Relative tolerance of the integration.
    pub rtol: f64,
    /// Parameters.
    pub params: RobotParams,
    /// State vector.
    pub x: [f64; N],
    /// Time of `x` (s).
    pub t: f64,
    /// The integrator's memory ([`ode::Solver::state`]).
    pub solver: [f64; DOPRI5_STATE_LEN],
    /// Work done so far.
    pub stats: Stats,
}

/// Writes `run`, or that the model has not been initialized (`None`).
pub fn write<const N: usize>(w: &mut StateWriter, run: Option<&RunState<N>>) {
    let Some(run) = run else {
        w.bool(false);
        return;
    };
    w.bool(true);
    w.f64(run.rtol);
    w.f64s(&to_array(&run.params));
    w.f64s(&run.x);
    w.f64(run.t);
    w.f64s(&run.solver);
    w.u64(run.stats.steps);
    w.u64(run.stats.rejected);
    w.u64(run.stats.rhs_evals);
}

/// Reads what [`write()`] wrote.
pub fn read<const N: usize>(r: &mut StateReader<'_>) -> Result<Option<RunState<N>>, StateError> {
    if !r.bool()? {
        return Ok(None);
    }
    let rtol = r.f64()?;
    let mut params = [0.0; N_PARAMS];
    r.f64s_into(&mut params)?;
    let mut x = [0.0; N];
    r.f64s_into(&mut x)?;
    let t = r.f64()?;
    let mut solver = [0.0; DOPRI5_STATE_LEN];
    r.f64s_into(&mut solver)?;
    let stats = Stats {
        steps: r.u64()?,
        rejected: r.u64()?,
        rhs_evals: r.u64()?,
    };
    Ok(Some(RunState {
        rtol,
        params: from_array(&params),
        x,
        t,
        solver,
        stats,
    }))
}
