//! The plant with an integrator and a held input: the stepping core that the FMI co-simulation layer drives.

use ode::{Dopri5, Rk4, Solver, Stats};

use crate::robot::{
    HydraulicRobot, N_INPUTS, N_STATES, PlantError, PlantOutputs, PreparedInput, PreparedRobot,
};

/// Integrator settings of a [`PlantSimulator`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SolverChoice {
    /// Dormand–Prince 5(4) at relative tolerance `rtol`, absolute tolerances from [`HydraulicRobot::tolerances`].
    Dopri5 {
        /// Relative tolerance.
        rtol: f64,
    },
    /// Fixed-step RK4 with sub-steps of at most `h_max` seconds.
    Rk4 {
        /// Largest sub-step (s).
        h_max: f64,
    },
}

impl Default for SolverChoice {
    /// The tolerance of the reference integration (MODEL.md §3).
    fn default() -> Self {
        SolverChoice::Dopri5 { rtol: 1e-9 }
    }
}

impl SolverChoice {
    fn build(self) -> Solver<N_STATES> {
        match self {
            SolverChoice::Dopri5 { rtol } => {
                Solver::Dopri5(Dopri5::new(HydraulicRobot::tolerances(rtol)))
            }
            SolverChoice::Rk4 { h_max } => Solver::Rk4(Rk4::new(h_max)),
        }
    }
}

/// Plant state, time, held input and integrator, advanced one communication step at a time.
#[derive(Debug, Clone)]
pub struct PlantSimulator {
    /// The model.
    pub robot: HydraulicRobot,
    /// Continuous state.
    pub x: [f64; N_STATES],
    /// Time of `x` (s).
    pub t: f64,
    /// Input applied during the next step (V).
    pub u: [f64; N_INPUTS],
    solver: Solver<N_STATES>,
    /// The right-hand side's constants for `robot.params`, rebuilt by `step` when the parameters changed.
    prepared: PreparedRobot,
    /// Work done so far.
    pub stats: Stats,
}

impl PlantSimulator {
    /// A simulator starting at time `t0` in state `x0` with zero input.
    pub fn new(robot: HydraulicRobot, solver: SolverChoice, t0: f64, x0: [f64; N_STATES]) -> Self {
        Self {
            robot,
            x: x0,
            t: t0,
            u: [0.0; N_INPUTS],
            solver: solver.build(),
            prepared: robot.prepare(),
            stats: Stats::default(),
        }
    }

    /// Replaces the integrator (its step size memory starts afresh).
    pub fn set_solver(&mut self, solver: SolverChoice) {
        self.solver = solver.build();
    }

    /// Integrates over `[t, t + h]` with the current input held. On error the state is the last accepted one and
    /// `t` its time is not advanced past it.
    pub fn step(&mut self, h: f64) -> Result<Stats, PlantError> {
        let t1 = self.t + h;
        if self.prepared.params() != &self.robot.params {
            self.prepared = self.robot.prepare();
        }
        let sys = PreparedInput {
            rhs: &self.prepared,
            u: self.u,
        };
        match self.solver.integrate(&sys, self.t, t1, &mut self.x) {
            Ok(stats) => {
                self.t = t1;
                self.stats.accumulate(&stats);
                Ok(stats)
            }
            Err(err) => {
                if let ode::OdeError::StepSizeUnderflow { t }
                | ode::OdeError::NonFinite { t }
                | ode::OdeError::TooManySteps { t, .. } = err
                {
                    self.t = t;
                }
                Err(err.into())
            }
        }
    }

    /// Outputs at the current state.
    pub fn outputs(&self) -> PlantOutputs {
        self.robot.outputs(&self.x)
    }

    /// Integrator memory for FMU state save; see [`Solver::state`].
    pub fn solver_state(&self) -> [f64; Solver::<N_STATES>::STATE_LEN] {
        self.solver.state()
    }

    /// Restores integrator memory saved with [`PlantSimulator::solver_state`].
    pub fn set_solver_state(&mut self, state: [f64; Solver::<N_STATES>::STATE_LEN]) {
        self.solver.set_state(state);
    }

    /// Forgets the integrator's step size history (after the state was set from outside).
    pub fn reset_solver(&mut self) {
        self.solver.reset();
    }
}
