//! The drive with its integrator: advanced one communication step at a time under polynomial inputs.

use ode::{Dopri5, OdeError, OdeSystem, Solver, Stats, Tolerances};
use robot_fmi::run_state::RunState;
use robot_model::split::drive_state;
use robot_model::{N_DRIVE, PreparedDrive, RobotParams, holding_pressure, valve_opening};

/// An input over one communication step: `c0 + c1 s + c2 s²/2` at `s` seconds into the step (value, first and
/// second derivative at the step's start; zero derivatives are the zero-order hold).
pub type Poly = [f64; 3];

/// The value of `p` at `s`.
#[inline]
pub fn eval(p: &Poly, s: f64) -> f64 {
    p[0] + s * (p[1] + s * (0.5 * p[2]))
}

/// The inputs of one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DriveInputs {
    /// Valve voltages (V), saturated inside the model.
    pub u: [Poly; 2],
    /// Joint angles (rad).
    pub q: [Poly; 2],
    /// Joint velocities (rad/s).
    pub dq: [Poly; 2],
}

/// The drive under the inputs of one step starting at `t0`: the system the integrator sees.
#[derive(Debug, Clone, Copy)]
struct Step<'a> {
    rhs: &'a PreparedDrive,
    t0: f64,
    inputs: &'a DriveInputs,
}

impl OdeSystem<N_DRIVE> for Step<'_> {
    fn rhs(&self, t: f64, x: &[f64; N_DRIVE], dx: &mut [f64; N_DRIVE]) {
        let s = t - self.t0;
        let i = self.inputs;
        let at = |p: &[Poly; 2]| [eval(&p[0], s), eval(&p[1], s)];
        self.rhs
            .derivatives(x, &at(&i.u), &at(&i.q), &at(&i.dq), dx);
    }
}

/// Tolerances of the drive's integration: the plant's (MODEL.md §3) for its pressure and spool states, scaled
/// with `rtol`.
pub fn tolerances(rtol: f64) -> Tolerances<N_DRIVE> {
    const ATOL_AT_1E9: [f64; N_DRIVE] = [1e-3, 1e-3, 1e-13, 1e-13, 1e-10, 1e-10];
    let scale = rtol / 1e-9;
    Tolerances {
        rtol,
        atol: ATOL_AT_1E9.map(|a| a * scale),
    }
}

/// The drive's state at rest holding the arm at `q0` (the plant's static equilibrium, MODEL.md §3): the
/// holding pressures, each spool open just enough to replace the leakage, spools at rest. `Err(joint)` when
/// the holding pressure of that joint (0-based) cannot be supplied.
pub fn static_equilibrium(
    params: &RobotParams,
    q0: [f64; 2],
) -> Result<[f64; N_DRIVE], (usize, f64)> {
    let act = &params.actuator;
    let p_load = holding_pressure(params, &q0);
    let mut x = [0.0; N_DRIVE];
    for i in 0..2 {
        let xv = valve_opening(act, act.c_sl * p_load[i], p_load[i]).ok_or((i, p_load[i]))?;
        x[drive_state::P_LOAD + i] = p_load[i];
        x[drive_state::SPOOL_X + i] = xv;
    }
    Ok(x)
}

/// The drive's state, time and Dopri5 integrator.
#[derive(Debug, Clone)]
pub struct DriveSimulator {
    /// Parameters (payload merged).
    pub params: RobotParams,
    /// The right-hand side's constants for `params`.
    pub prepared: PreparedDrive,
    /// State `[P_L1, P_L2, x_v1, x_v2, v_v1, v_v2]`.
    pub x: [f64; N_DRIVE],
    /// Time of `x` (s).
    pub t: f64,
    /// Relative tolerance.
    pub rtol: f64,
    solver: Solver<N_DRIVE>,
    /// Work done so far.
    pub stats: Stats,
}

impl DriveSimulator {
    /// A drive in state `x0` at `t0`, integrated by Dopri5 at `rtol`.
    pub fn new(params: RobotParams, rtol: f64, t0: f64, x0: [f64; N_DRIVE]) -> Self {
        Self {
            params,
            prepared: PreparedDrive::new(&params),
            x: x0,
            t: t0,
            rtol,
            solver: Solver::Dopri5(Dopri5::new(tolerances(rtol))),
            stats: Stats::default(),
        }
    }

    /// Integrates over `[t, t + h]` under `inputs` (polynomials in the time since `t`). On error `t` is the
    /// time the integrator reached.
    pub fn step(&mut self, h: f64, inputs: &DriveInputs) -> Result<(), OdeError> {
        let sys = Step {
            rhs: &self.prepared,
            t0: self.t,
            inputs,
        };
        self.solver
            .advance(&sys, &mut self.t, &mut self.x, h, &mut self.stats)
    }

    /// The hydraulic joint torques `r(q) A P_L` at joint angles `q` (N·m).
    pub fn torque(&self, q: &[f64; 2]) -> [f64; 2] {
        self.prepared.torque(&self.x, q)
    }

    /// What an FMU state keeps of the simulator.
    pub fn run_state(&self) -> RunState<N_DRIVE> {
        RunState {
            rtol: self.rtol,
            params: self.params,
            x: self.x,
            t: self.t,
            solver: self.solver.state(),
            stats: self.stats,
        }
    }

    /// The simulator [`DriveSimulator::run_state`] saved.
    pub fn from_run_state(run: &RunState<N_DRIVE>) -> Self {
        let mut sim = Self::new(run.params, run.rtol, run.t, run.x);
        sim.solver.set_state(run.solver);
        sim.stats = run.stats;
        sim
    }
}
