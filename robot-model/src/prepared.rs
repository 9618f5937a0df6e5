//! The plant's forward dynamics and valve flow with every parameter-derived constant computed once
//! (MODEL.md §2 and §3), for the integrator's inner loop.
//!
//! [`Geometry::kinematics`](crate::Geometry::kinematics), [`ArmParams::terms`](crate::ArmParams::terms) and
//! [`forward_dynamics_with`](crate::forward_dynamics_with) evaluate about fifteen libm functions per call (a sine
//! and cosine of each mounting angle, `atan2` for the cylinder axis, `sin ψ` for the piston weight, `cos` of the
//! centring angle, `cos(q1 + q2)`). Here the only transcendental calls are one `sin_cos` per joint angle:
//!
//! - the angles `q + α − β` and `q + α` of the mounts follow from `(sin q, cos q)` by the addition theorem with the
//!   constant `sin`/`cos` of `α − β` and `α`, and `cos(q1 + q2)` likewise;
//! - `sin ψ` needs no `atan2`: the base → rod-end vector `(X, Y) = d e(q + α) − c e(β)` has length `L` (it is the
//!   law-of-cosines side), so the axis direction in the mount's frame is `(X, Y) / L`, and the frame angle `q1` of
//!   cylinder 2 enters by the addition theorem again.
//!
//! The results equal those of the general functions up to rounding (the tests compare them at many states);
//! the valve flow and the arm's inertia, Coriolis and gravity coefficients are evaluated with the same operations
//! in the same order, so they differ from the general code only through the trigonometry.

use crate::{ActuatorParams, ArmParams, CylinderMount, RobotParams};

/// Sines and cosines of the joint angles, computed once per right-hand side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointTrig {
    /// `sin q1`.
    pub s1: f64,
    /// `cos q1`.
    pub c1: f64,
    /// `sin q2`.
    pub s2: f64,
    /// `cos q2`.
    pub c2: f64,
}

impl JointTrig {
    /// The sines and cosines of `q`.
    pub fn new(q: &[f64; 2]) -> Self {
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        Self { s1, c1, s2, c2 }
    }

    /// `cos(q1 + q2)` by the addition theorem.
    pub fn c12(&self) -> f64 {
        self.c1 * self.c2 - self.s1 * self.s2
    }
}

/// One cylinder's mounting constants.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Mount {
    /// `c² + d²`.
    c2_d2: f64,
    /// `c d` and `2 c d`.
    cd: f64,
    two_cd: f64,
    /// `sin`/`cos` of `α − β`, the offset of the included angle from `q`.
    sin_ab: f64,
    cos_ab: f64,
    /// `sin`/`cos` of `α`, the offset of the rod-end pivot from the link axis.
    sin_a: f64,
    cos_a: f64,
    /// `d`, `c sin β`, `c cos β`.
    d: f64,
    c_sin_b: f64,
    c_cos_b: f64,
}

/// What the dynamics need from one cylinder at one joint angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MountKinematics {
    /// Pivot-to-pivot length `L` (m).
    pub length: f64,
    /// Moment arm `r = dL/dq` (m/rad).
    pub r: f64,
    /// Its derivative `r'` (m/rad²).
    pub dr: f64,
    /// `cos` and `sin` of the cylinder axis angle in the mount's own frame.
    pub axis_cos: f64,
    /// See `axis_cos`.
    pub axis_sin: f64,
}

impl Mount {
    fn new(m: &CylinderMount) -> Self {
        let cd = m.c * m.d;
        let (sin_ab, cos_ab) = (m.alpha - m.beta).sin_cos();
        let (sin_a, cos_a) = m.alpha.sin_cos();
        let (sin_b, cos_b) = m.beta.sin_cos();
        Self {
            c2_d2: m.c * m.c + m.d * m.d,
            cd,
            two_cd: 2.0 * cd,
            sin_ab,
            cos_ab,
            sin_a,
            cos_a,
            d: m.d,
            c_sin_b: m.c * sin_b,
            c_cos_b: m.c * cos_b,
        }
    }

    /// Kinematics at the joint angle whose sine and cosine are `(s, c)`.
    fn kinematics(&self, s: f64, c: f64) -> MountKinematics {
        let s_phi = s * self.cos_ab + c * self.sin_ab;
        let c_phi = c * self.cos_ab - s * self.sin_ab;
        let length = (self.c2_d2 - self.two_cd * c_phi).sqrt();
        let inv_l = 1.0 / length;
        let r = self.cd * s_phi * inv_l;
        let dr = (self.cd * c_phi - r * r) * inv_l;
        let s_rod = s * self.cos_a + c * self.sin_a;
        let c_rod = c * self.cos_a - s * self.sin_a;
        MountKinematics {
            length,
            r,
            dr,
            axis_cos: (self.d * c_rod - self.c_cos_b) * inv_l,
            axis_sin: (self.d * s_rod - self.c_sin_b) * inv_l,
        }
    }
}

/// Constants of the arm's `D`, `H`, `G` (the same products, in the same order, as [`ArmParams::terms`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Arm {
    m1_lc1_lc1: f64,
    m2: f64,
    l1_l1_lc2_lc2: f64,
    two_l1_lc2: f64,
    i1: f64,
    m2_lc2_lc2: f64,
    m2_l1_lc2: f64,
    i2: f64,
    d22: f64,
    g2_coeff: f64,
    g1_coeff: f64,
}

impl Arm {
    fn new(a: &ArmParams) -> Self {
        let m2_lc2_lc2 = a.m2 * a.lc2 * a.lc2;
        Self {
            m1_lc1_lc1: a.m1 * a.lc1 * a.lc1,
            m2: a.m2,
            l1_l1_lc2_lc2: a.l1 * a.l1 + a.lc2 * a.lc2,
            two_l1_lc2: 2.0 * a.l1 * a.lc2,
            i1: a.i1,
            m2_lc2_lc2,
            m2_l1_lc2: a.m2 * a.l1 * a.lc2,
            i2: a.i2,
            d22: m2_lc2_lc2 + a.i2,
            g2_coeff: a.m2 * a.lc2 * a.g,
            g1_coeff: (a.m1 * a.lc1 + a.m2 * a.l1) * a.g,
        }
    }
}

/// Constants of the valve and the cylinder (the same values as the [`ActuatorParams`] methods give).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Valve {
    k_x: f64,
    p_s: f64,
    delta2: f64,
    area: f64,
    m_p: f64,
    b_p: f64,
    m_p_g: f64,
}

/// The forward dynamics and valve flow of [`RobotParams`] prepared for repeated evaluation.
///
/// Build it once per parameter set ([`PreparedModel::new`] evaluates a few `sin_cos` of mounting angles); it is
/// plain `Copy` data and evaluating it allocates nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedModel {
    mounts: [Mount; 2],
    arm: Arm,
    valve: Valve,
}

impl PreparedModel {
    /// Precomputes the constants of `params`.
    pub fn new(params: &RobotParams) -> Self {
        let act: &ActuatorParams = &params.actuator;
        Self {
            mounts: [
                Mount::new(&params.geometry.cylinders[0]),
                Mount::new(&params.geometry.cylinders[1]),
            ],
            arm: Arm::new(&params.arm),
            valve: Valve {
                k_x: act.k_x(),
                p_s: act.p_s,
                delta2: act.delta_reg * act.delta_reg,
                area: act.area,
                m_p: act.m_p,
                b_p: act.b_p,
                m_p_g: act.m_p * params.arm.g,
            },
        }
    }

    /// Kinematics of both cylinders. Cylinder 2 is mounted on link 1; its axis angle stays in the link-1 frame
    /// here (see [`PreparedModel::forward_dynamics`] for the world angle).
    pub fn kinematics(&self, trig: &JointTrig) -> [MountKinematics; 2] {
        [
            self.mounts[0].kinematics(trig.s1, trig.c1),
            self.mounts[1].kinematics(trig.s2, trig.c2),
        ]
    }

    /// Joint accelerations produced by the load pressures `p_load`, as [`crate::forward_dynamics_with`], with the
    /// cylinder kinematics `kin` from [`PreparedModel::kinematics`] at the same angles.
    pub fn forward_dynamics(
        &self,
        trig: &JointTrig,
        kin: &[MountKinematics; 2],
        dq: &[f64; 2],
        p_load: &[f64; 2],
    ) -> [f64; 2] {
        let a = &self.arm;
        let v = &self.valve;
        let c2 = trig.c2;
        let d11 = a.m1_lc1_lc1 + a.m2 * (a.l1_l1_lc2_lc2 + a.two_l1_lc2 * c2) + a.i1 + a.i2;
        let d12 = a.m2_lc2_lc2 + a.m2_l1_lc2 * c2 + a.i2;
        let h = -a.m2_l1_lc2 * trig.s2;
        let h1 = h * (2.0 * dq[0] * dq[1] + dq[1] * dq[1]);
        let h2 = -h * dq[0] * dq[0];
        let g2 = a.g2_coeff * trig.c12();
        let g1 = a.g1_coeff * trig.c1 + g2;

        // World sine of the axes: cylinder 1 is described in the world frame, cylinder 2 in link 1's (angle q1).
        let sin_psi = [
            kin[0].axis_sin,
            trig.s1 * kin[1].axis_cos + trig.c1 * kin[1].axis_sin,
        ];
        let force = |i: usize| {
            let k = &kin[i];
            v.area * p_load[i]
                - v.b_p * k.r * dq[i]
                - v.m_p * k.dr * dq[i] * dq[i]
                - v.m_p_g * sin_psi[i]
        };
        let b0 = kin[0].r * force(0) - h1 - g1;
        let b1 = kin[1].r * force(1) - h2 - g2;
        let m00 = d11 + v.m_p * kin[0].r * kin[0].r;
        let m11 = a.d22 + v.m_p * kin[1].r * kin[1].r;
        let inv_det = 1.0 / (m00 * m11 - d12 * d12);
        [
            (m11 * b0 - d12 * b1) * inv_det,
            (m00 * b1 - d12 * b0) * inv_det,
        ]
    }

    /// Hydraulic joint torques `τ_h,i = r_i A P_L,i` of the load pressures `p_load` (the power bond of the split
    /// plant, MODEL.md §3.1): what the drive hands to the arm.
    pub fn hydraulic_torque(&self, kin: &[MountKinematics; 2], p_load: &[f64; 2]) -> [f64; 2] {
        let a = self.valve.area;
        [kin[0].r * (a * p_load[0]), kin[1].r * (a * p_load[1])]
    }

    /// Joint accelerations of the arm with the piston masses, friction and weight under the hydraulic torques
    /// `tau_h` (MODEL.md §3.1): [`PreparedModel::forward_dynamics`] with `r_i A P_L,i` replaced by `tau_h[i]`,
    /// `b_i = τ_h,i − r_i (B_p r_i q̇_i + m_p r'_i q̇_i² + m_p g sin ψ_i) − H_i − G_i`. With
    /// `tau_h = hydraulic_torque(kin, p_load)` it equals `forward_dynamics` up to rounding.
    pub fn arm_dynamics(
        &self,
        trig: &JointTrig,
        kin: &[MountKinematics; 2],
        dq: &[f64; 2],
        tau_h: &[f64; 2],
    ) -> [f64; 2] {
        let a = &self.arm;
        let v = &self.valve;
        let c2 = trig.c2;
        let d11 = a.m1_lc1_lc1 + a.m2 * (a.l1_l1_lc2_lc2 + a.two_l1_lc2 * c2) + a.i1 + a.i2;
        let d12 = a.m2_lc2_lc2 + a.m2_l1_lc2 * c2 + a.i2;
        let h = -a.m2_l1_lc2 * trig.s2;
        let h1 = h * (2.0 * dq[0] * dq[1] + dq[1] * dq[1]);
        let h2 = -h * dq[0] * dq[0];
        let g2 = a.g2_coeff * trig.c12();
        let g1 = a.g1_coeff * trig.c1 + g2;
        let sin_psi = [
            kin[0].axis_sin,
            trig.s1 * kin[1].axis_cos + trig.c1 * kin[1].axis_sin,
        ];
        // The piston's own load on the link: friction, the centripetal term of its mass and its weight.
        let piston = |i: usize| {
            let k = &kin[i];
            v.b_p * k.r * dq[i] + v.m_p * k.dr * dq[i] * dq[i] + v.m_p_g * sin_psi[i]
        };
        let b0 = tau_h[0] - kin[0].r * piston(0) - h1 - g1;
        let b1 = tau_h[1] - kin[1].r * piston(1) - h2 - g2;
        let m00 = d11 + v.m_p * kin[0].r * kin[0].r;
        let m11 = a.d22 + v.m_p * kin[1].r * kin[1].r;
        let inv_det = 1.0 / (m00 * m11 - d12 * d12);
        [
            (m11 * b0 - d12 * b1) * inv_det,
            (m00 * b1 - d12 * b0) * inv_det,
        ]
    }

    /// Valve load flow, the same operations as [`crate::valve_flow`] with the orifice coefficient precomputed.
    pub fn valve_flow(&self, xv: f64, p_l: f64) -> f64 {
        let v = &self.valve;
        let sgn = if xv < 0.0 { -1.0 } else { 1.0 };
        let z = v.p_s - sgn * p_l;
        v.k_x * xv * (z / (z * z + v.delta2).sqrt().sqrt())
    }

    /// Piston area `A` (m²).
    pub fn area(&self) -> f64 {
        self.valve.area
    }
}
