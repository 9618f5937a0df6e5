//! The 10-state plant: arm with piston masses, load pressures (continuity) and second-order servovalves.

use ode::{OdeSystem, Tolerances};
use robot_model::{
    JointTrig, PreparedModel, RobotParams, holding_pressure, valve_flow, valve_opening,
};

/// Number of continuous states.
pub const N_STATES: usize = 10;
/// Number of inputs (valve voltages).
pub const N_INPUTS: usize = 2;

/// Positions in the state vector `[q1, q2, q̇1, q̇2, P_L1, P_L2, x_v1, x_v2, v_v1, v_v2]`.
pub mod state {
    /// Joint angles (rad), two entries from here.
    pub const Q: usize = 0;
    /// Joint velocities (rad/s).
    pub const DQ: usize = 2;
    /// Load pressures (Pa), positive when pushing toward extension.
    pub const P_LOAD: usize = 4;
    /// Spool displacements (m).
    pub const SPOOL_X: usize = 6;
    /// Spool velocities (m/s).
    pub const SPOOL_V: usize = 8;
}

/// Failures of the plant model outside the integrator.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// The load pressure that holds joint `joint` (0-based; the message names it 1-based, as the variables do) reaches the supply pressure: the valve cannot supply
    /// even the leakage flow, so there is no static equilibrium at this pose.
    #[error(
        "no static equilibrium: holding pressure {p_load:.4e} Pa of joint {} (joint[{}]) exceeds the supply",
        joint + 1,
        joint + 1
    )]
    NoEquilibrium {
        /// Joint index, 0 or 1.
        joint: usize,
        /// Required load pressure (Pa).
        p_load: f64,
    },
    /// The integrator failed.
    #[error("integration failed: {0}")]
    Integration(#[from] ode::OdeError),
}

/// Measured quantities of the plant (the outputs `y` of MODEL.md §3, plus the valve flows).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantOutputs {
    /// Joint angles (rad).
    pub q: [f64; 2],
    /// Joint velocities (rad/s).
    pub dq: [f64; 2],
    /// Load pressures (Pa).
    pub p_load: [f64; 2],
    /// Piston positions from the centre of the stroke, `L − L_mid` (m).
    pub piston_x: [f64; 2],
    /// Piston velocities `r q̇` (m/s).
    pub piston_v: [f64; 2],
    /// Spool displacements (m).
    pub spool_x: [f64; 2],
    /// Valve load flows (m³/s).
    pub flow: [f64; 2],
}

/// The hydraulic two-link robot.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HydraulicRobot {
    /// Physical parameters.
    pub params: RobotParams,
}

impl HydraulicRobot {
    /// A robot with the given parameters.
    pub fn new(params: RobotParams) -> Self {
        Self { params }
    }

    /// Right-hand side `ẋ = f(x, u)` of MODEL.md §3. The input is saturated to `±u_max` here.
    ///
    /// This prepares the parameter-derived constants on every call; a loop over many evaluations with the same
    /// parameters should build a [`PreparedRobot`] once (as [`crate::PlantSimulator`] does).
    pub fn derivatives(&self, x: &[f64; N_STATES], u: &[f64; N_INPUTS], dx: &mut [f64; N_STATES]) {
        PreparedRobot::new(&self.params).derivatives(x, u, dx);
    }

    /// The right-hand side with its constants precomputed for the current parameters.
    pub fn prepare(&self) -> PreparedRobot {
        PreparedRobot::new(&self.params)
    }

    /// State at rest at `q0` in static equilibrium (MODEL.md §3, "Initial state"): the load pressures hold the arm
    /// including the piston weight, and each spool is opened just enough to replace the leakage flow `c_sl P_L`.
    pub fn static_equilibrium(&self, q0: [f64; 2]) -> Result<[f64; N_STATES], PlantError> {
        let act = &self.params.actuator;
        let p_load = holding_pressure(&self.params, &q0);
        let mut x = [0.0; N_STATES];
        for i in 0..2 {
            let xv = valve_opening(act, act.c_sl * p_load[i], p_load[i]).ok_or(
                PlantError::NoEquilibrium {
                    joint: i,
                    p_load: p_load[i],
                },
            )?;
            x[state::Q + i] = q0[i];
            x[state::P_LOAD + i] = p_load[i];
            x[state::SPOOL_X + i] = xv;
        }
        Ok(x)
    }

    /// The voltages that keep the spools at the positions of state `x` in steady state (`x_v = k_v u`), e.g. the
    /// leakage-holding input at a static equilibrium.
    pub fn holding_input(&self, x: &[f64; N_STATES]) -> [f64; N_INPUTS] {
        let k_v = self.params.actuator.k_v();
        [x[state::SPOOL_X] / k_v, x[state::SPOOL_X + 1] / k_v]
    }

    /// Outputs at state `x`.
    pub fn outputs(&self, x: &[f64; N_STATES]) -> PlantOutputs {
        let act = &self.params.actuator;
        let q = [x[state::Q], x[state::Q + 1]];
        let dq = [x[state::DQ], x[state::DQ + 1]];
        let p_load = [x[state::P_LOAD], x[state::P_LOAD + 1]];
        let spool_x = [x[state::SPOOL_X], x[state::SPOOL_X + 1]];
        let kin = self.params.geometry.kinematics(&q);
        PlantOutputs {
            q,
            dq,
            p_load,
            piston_x: [kin[0].x, kin[1].x],
            piston_v: [kin[0].r * dq[0], kin[1].r * dq[1]],
            spool_x,
            flow: [
                valve_flow(act, spool_x[0], p_load[0]),
                valve_flow(act, spool_x[1], p_load[1]),
            ],
        }
    }

    /// Stored energy `½ q̇ᵀ D q̇ + V(q) + Σ V_t P_L² / (8β)` (the energy check of MODEL.md §3). It is conserved when piston
    /// mass, friction and leakage are zero and the spools stay at null.
    pub fn energy(&self, x: &[f64; N_STATES]) -> f64 {
        let arm = &self.params.arm;
        let act = &self.params.actuator;
        let q = [x[state::Q], x[state::Q + 1]];
        let dq = [x[state::DQ], x[state::DQ + 1]];
        let oil: f64 = (0..2)
            .map(|i| act.v_t * x[state::P_LOAD + i].powi(2) / (8.0 * act.beta))
            .sum();
        arm.kinetic_energy(&q, &dq) + arm.potential_energy(&q) + oil
    }

    /// Tolerances of the reference integration (MODEL.md §3, given for `rtol = 1e-9`), with the absolute
    /// tolerances scaled along with `rtol`.
    pub fn tolerances(rtol: f64) -> Tolerances<N_STATES> {
        const ATOL_AT_1E9: [f64; N_STATES] = [
            1e-10, 1e-10, 1e-9, 1e-9, 1e-3, 1e-3, 1e-13, 1e-13, 1e-10, 1e-10,
        ];
        let scale = rtol / 1e-9;
        Tolerances {
            rtol,
            atol: ATOL_AT_1E9.map(|a| a * scale),
        }
    }
}

/// The right-hand side of MODEL.md §3 for one parameter set, with everything that depends only on the parameters
/// computed once: the mounting and arm constants of [`PreparedModel`], the valve and servo gains. Per evaluation
/// it calls `sin_cos` twice (once per joint angle) and no other libm function except square roots.
///
/// It agrees with the general formulas ([`robot_model::forward_dynamics_with`], [`robot_model::valve_flow`]) up
/// to rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedRobot {
    params: RobotParams,
    model: PreparedModel,
    stiffness: f64,
    omega2: f64,
    damping: f64,
    k_v: f64,
    u_limit: f64,
    c_sl: f64,
}

impl PreparedRobot {
    /// Precomputes the constants of `params`.
    pub fn new(params: &RobotParams) -> Self {
        let act = &params.actuator;
        Self {
            params: *params,
            model: PreparedModel::new(params),
            stiffness: act.stiffness(),
            omega2: act.omega_s * act.omega_s,
            damping: 2.0 * act.xi_s * act.omega_s,
            k_v: act.k_v(),
            u_limit: act.u_max.abs(),
            c_sl: act.c_sl,
        }
    }

    /// The parameters the constants were computed from.
    pub fn params(&self) -> &RobotParams {
        &self.params
    }

    /// Input clipped to `±|u_max|`, NaN kept, as [`robot_model::ActuatorParams::saturate`].
    fn saturate(&self, u: f64) -> f64 {
        if u > self.u_limit {
            self.u_limit
        } else if u < -self.u_limit {
            -self.u_limit
        } else {
            u
        }
    }

    /// Right-hand side `ẋ = f(x, u)`; see [`HydraulicRobot::derivatives`].
    pub fn derivatives(&self, x: &[f64; N_STATES], u: &[f64; N_INPUTS], dx: &mut [f64; N_STATES]) {
        let q = [x[state::Q], x[state::Q + 1]];
        let dq = [x[state::DQ], x[state::DQ + 1]];
        let p_load = [x[state::P_LOAD], x[state::P_LOAD + 1]];

        let trig = JointTrig::new(&q);
        let kin = self.model.kinematics(&trig);
        let ddq = self.model.forward_dynamics(&trig, &kin, &dq, &p_load);
        let area = self.model.area();

        for i in 0..2 {
            let xv = x[state::SPOOL_X + i];
            let vv = x[state::SPOOL_V + i];
            let flow = self.model.valve_flow(xv, p_load[i]);
            dx[state::Q + i] = dq[i];
            dx[state::DQ + i] = ddq[i];
            dx[state::P_LOAD + i] =
                self.stiffness * (flow - area * kin[i].r * dq[i] - self.c_sl * p_load[i]);
            dx[state::SPOOL_X + i] = vv;
            dx[state::SPOOL_V + i] =
                self.omega2 * (self.k_v * self.saturate(u[i]) - xv) - self.damping * vv;
        }
    }
}

/// A [`PreparedRobot`] with its input held constant over an integration interval: the system the simulator
/// integrates.
#[derive(Debug, Clone, Copy)]
pub struct PreparedInput<'a> {
    /// The prepared right-hand side.
    pub rhs: &'a PreparedRobot,
    /// Valve voltages (V), saturated inside the model.
    pub u: [f64; N_INPUTS],
}

impl OdeSystem<N_STATES> for PreparedInput<'_> {
    fn rhs(&self, _t: f64, x: &[f64; N_STATES], dx: &mut [f64; N_STATES]) {
        self.rhs.derivatives(x, &self.u, dx);
    }
}

/// The plant with its input held constant over an integration interval (zero-order hold).
///
/// Each evaluation prepares the constants afresh ([`HydraulicRobot::derivatives`]); [`PreparedInput`] is the
/// faster equivalent for long integrations.
#[derive(Debug, Clone, Copy)]
pub struct HeldInput<'a> {
    /// The plant.
    pub robot: &'a HydraulicRobot,
    /// Valve voltages (V), saturated inside the model.
    pub u: [f64; N_INPUTS],
}

impl OdeSystem<N_STATES> for HeldInput<'_> {
    fn rhs(&self, _t: f64, x: &[f64; N_STATES], dx: &mut [f64; N_STATES]) {
        self.robot.derivatives(x, &self.u, dx);
    }
}
