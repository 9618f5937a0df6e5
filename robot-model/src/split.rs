//! The plant split along its power bond (MODEL.md §3.1): the hydraulic drive (valves and cylinders, 6 states)
//! and the arm with the piston masses (4 states), exchanging the hydraulic joint torques `τ_h` and the joint
//! motion `(q, q̇)`.
//!
//! Together the two right-hand sides are the plant's 10-state right-hand side up to rounding: the only
//! difference is that the arm adds `τ_h,i = r_i A P_L,i` and the piston's own load `r_i (B_p r_i q̇_i + …)`
//! separately instead of multiplying their difference by `r_i`. The monolithic functions are untouched.

use crate::{JointTrig, PreparedModel, RobotParams};

/// Number of drive states `[P_L1, P_L2, x_v1, x_v2, v_v1, v_v2]`.
pub const N_DRIVE: usize = 6;
/// Number of arm states `[q1, q2, q̇1, q̇2]`.
pub const N_ARM: usize = 4;

/// Positions in the drive's state vector.
pub mod drive_state {
    /// Load pressures (Pa), two entries from here.
    pub const P_LOAD: usize = 0;
    /// Spool displacements (m).
    pub const SPOOL_X: usize = 2;
    /// Spool velocities (m/s).
    pub const SPOOL_V: usize = 4;
}

/// Positions in the arm's state vector.
pub mod arm_state {
    /// Joint angles (rad), two entries from here.
    pub const Q: usize = 0;
    /// Joint velocities (rad/s).
    pub const DQ: usize = 2;
}

/// The hydraulic drive's right-hand side with its constants precomputed: continuity
/// `Ṗ_L = 4β/V_t (Q_L − A r q̇ − c_sl P_L)` and the second-order spool, with the joint motion an input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedDrive {
    model: PreparedModel,
    stiffness: f64,
    omega2: f64,
    damping: f64,
    k_v: f64,
    u_limit: f64,
    c_sl: f64,
}

impl PreparedDrive {
    /// Precomputes the constants of `params`.
    pub fn new(params: &RobotParams) -> Self {
        let act = &params.actuator;
        Self {
            model: PreparedModel::new(params),
            stiffness: act.stiffness(),
            omega2: act.omega_s * act.omega_s,
            damping: 2.0 * act.xi_s * act.omega_s,
            k_v: act.k_v(),
            u_limit: act.u_max.abs(),
            c_sl: act.c_sl,
        }
    }

    /// Input clipped to `±|u_max|`, NaN kept, as [`crate::ActuatorParams::saturate`].
    fn saturate(&self, u: f64) -> f64 {
        if u > self.u_limit {
            self.u_limit
        } else if u < -self.u_limit {
            -self.u_limit
        } else {
            u
        }
    }

    /// Right-hand side of the 6 drive states under valve voltages `u` and joint motion `(q, dq)`.
    pub fn derivatives(
        &self,
        x: &[f64; N_DRIVE],
        u: &[f64; 2],
        q: &[f64; 2],
        dq: &[f64; 2],
        dx: &mut [f64; N_DRIVE],
    ) {
        use drive_state::{P_LOAD, SPOOL_V, SPOOL_X};
        let kin = self.model.kinematics(&JointTrig::new(q));
        let area = self.model.area();
        for i in 0..2 {
            let p = x[P_LOAD + i];
            let xv = x[SPOOL_X + i];
            let vv = x[SPOOL_V + i];
            let flow = self.model.valve_flow(xv, p);
            dx[P_LOAD + i] = self.stiffness * (flow - area * kin[i].r * dq[i] - self.c_sl * p);
            dx[SPOOL_X + i] = vv;
            dx[SPOOL_V + i] =
                self.omega2 * (self.k_v * self.saturate(u[i]) - xv) - self.damping * vv;
        }
    }

    /// The drive's output torques `τ_h,i = r_i(q_i) A P_L,i` at joint angles `q`.
    pub fn torque(&self, x: &[f64; N_DRIVE], q: &[f64; 2]) -> [f64; 2] {
        let kin = self.model.kinematics(&JointTrig::new(q));
        self.model
            .hydraulic_torque(&kin, &[x[drive_state::P_LOAD], x[drive_state::P_LOAD + 1]])
    }
}

/// The arm's right-hand side (rigid links plus piston masses, friction and weight) with its constants
/// precomputed, under the hydraulic torques as input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedArm {
    model: PreparedModel,
}

impl PreparedArm {
    /// Precomputes the constants of `params`.
    pub fn new(params: &RobotParams) -> Self {
        Self {
            model: PreparedModel::new(params),
        }
    }

    /// Right-hand side of the 4 arm states under the hydraulic torques `tau_h`.
    pub fn derivatives(&self, x: &[f64; N_ARM], tau_h: &[f64; 2], dx: &mut [f64; N_ARM]) {
        use arm_state::{DQ, Q};
        let q = [x[Q], x[Q + 1]];
        let dq = [x[DQ], x[DQ + 1]];
        let trig = JointTrig::new(&q);
        let kin = self.model.kinematics(&trig);
        let ddq = self.model.arm_dynamics(&trig, &kin, &dq, tau_h);
        dx[Q..Q + 2].copy_from_slice(&dq);
        dx[DQ..DQ + 2].copy_from_slice(&ddq);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The arm under `τ_h = r A P_L` accelerates as the monolithic forward dynamics under `P_L`, to rounding.
    #[test]
    fn arm_dynamics_under_the_hydraulic_torque_is_the_forward_dynamics() {
        let params = RobotParams::default();
        let model = PreparedModel::new(&params);
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = |lo: f64, hi: f64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
        };
        for _ in 0..10_000 {
            let q = [next(-0.7, 0.95), next(-0.35, 1.65)];
            let dq = [next(-4.0, 4.0), next(-4.0, 4.0)];
            let p = [
                next(-1.3, 1.3) * params.actuator.p_s,
                next(-1.3, 1.3) * params.actuator.p_s,
            ];
            let trig = JointTrig::new(&q);
            let kin = model.kinematics(&trig);
            let want = model.forward_dynamics(&trig, &kin, &dq, &p);
            let tau = model.hydraulic_torque(&kin, &p);
            let got = model.arm_dynamics(&trig, &kin, &dq, &tau);
            for i in 0..2 {
                let scale = want[i].abs().max(1.0);
                assert!(
                    (got[i] - want[i]).abs() <= 1e-12 * scale,
                    "{got:?} vs {want:?} at q = {q:?}"
                );
            }
        }
    }
}
