//! The arm with its integrator: advanced one communication step at a time under polynomial torques.

use ode::{Dopri5, OdeError, OdeSystem, Solver, Stats, Tolerances};
use robot_fmi::run_state::RunState;
use robot_model::split::arm_state;
use robot_model::{N_ARM, PreparedArm, RobotParams};

/// An input over one communication step: `c0 + c1 s + c2 s²/2` at `s` seconds into the step.
pub type Poly = [f64; 3];

/// The value of `p` at `s`.
#[inline]
pub fn eval(p: &Poly, s: f64) -> f64 {
    p[0] + s * (p[1] + s * (0.5 * p[2]))
}

#[derive(Debug, Clone, Copy)]
struct Step<'a> {
    rhs: &'a PreparedArm,
    t0: f64,
    tau: &'a [Poly; 2],
}

impl OdeSystem<N_ARM> for Step<'_> {
    fn rhs(&self, t: f64, x: &[f64; N_ARM], dx: &mut [f64; N_ARM]) {
        let s = t - self.t0;
        let tau = [eval(&self.tau[0], s), eval(&self.tau[1], s)];
        self.rhs.derivatives(x, &tau, dx);
    }
}

/// Tolerances of the arm's integration: the plant's (MODEL.md §3) for its joint states, scaled with `rtol`.
pub fn tolerances(rtol: f64) -> Tolerances<N_ARM> {
    const ATOL_AT_1E9: [f64; N_ARM] = [1e-10, 1e-10, 1e-9, 1e-9];
    let scale = rtol / 1e-9;
    Tolerances {
        rtol,
        atol: ATOL_AT_1E9.map(|a| a * scale),
    }
}

/// The arm's state at rest at `q0`.
pub fn at_rest(q0: [f64; 2]) -> [f64; N_ARM] {
    let mut x = [0.0; N_ARM];
    x[arm_state::Q] = q0[0];
    x[arm_state::Q + 1] = q0[1];
    x
}

/// The arm's state, time and Dopri5 integrator.
#[derive(Debug, Clone)]
pub struct ArmSimulator {
    /// Parameters (payload merged).
    pub params: RobotParams,
    /// The right-hand side's constants for `params`.
    pub prepared: PreparedArm,
    /// State `[q1, q2, q̇1, q̇2]`.
    pub x: [f64; N_ARM],
    /// Time of `x` (s).
    pub t: f64,
    /// Relative tolerance.
    pub rtol: f64,
    solver: Solver<N_ARM>,
    /// Work done so far.
    pub stats: Stats,
}

impl ArmSimulator {
    /// An arm in state `x0` at `t0`, integrated by Dopri5 at `rtol`.
    pub fn new(params: RobotParams, rtol: f64, t0: f64, x0: [f64; N_ARM]) -> Self {
        Self {
            params,
            prepared: PreparedArm::new(&params),
            x: x0,
            t: t0,
            rtol,
            solver: Solver::Dopri5(Dopri5::new(tolerances(rtol))),
            stats: Stats::default(),
        }
    }

    /// Integrates over `[t, t + h]` under the torques `tau` (polynomials in the time since `t`). On error `t`
    /// is the time the integrator reached.
    pub fn step(&mut self, h: f64, tau: &[Poly; 2]) -> Result<(), OdeError> {
        let sys = Step {
            rhs: &self.prepared,
            t0: self.t,
            tau,
        };
        self.solver
            .advance(&sys, &mut self.t, &mut self.x, h, &mut self.stats)
    }

    /// Joint angles (rad).
    pub fn q(&self) -> [f64; 2] {
        [self.x[arm_state::Q], self.x[arm_state::Q + 1]]
    }

    /// Joint velocities (rad/s).
    pub fn dq(&self) -> [f64; 2] {
        [self.x[arm_state::DQ], self.x[arm_state::DQ + 1]]
    }

    /// What an FMU state keeps of the simulator.
    pub fn run_state(&self) -> RunState<N_ARM> {
        RunState {
            rtol: self.rtol,
            params: self.params,
            x: self.x,
            t: self.t,
            solver: self.solver.state(),
            stats: self.stats,
        }
    }

    /// The simulator [`ArmSimulator::run_state`] saved.
    pub fn from_run_state(run: &RunState<N_ARM>) -> Self {
        let mut sim = Self::new(run.params, run.rtol, run.t, run.x);
        sim.solver.set_state(run.solver);
        sim.stats = run.stats;
        sim
    }
}
