//! The plant split along its power bond (`robot_model::split`, the HydraulicDrive and Arm FMUs): the drive's and
//! the arm's right-hand sides, coupled through `τ_h = r A P_L` and `(q, q̇)`, equal the monolithic
//! `PreparedRobot::derivatives` to about 1e-12 relative at many pseudo-random states, inputs and payloads.

use fmu_plant::robot::PreparedRobot;
use fmu_plant::{N_STATES, state};
use robot_model::split::{arm_state, drive_state};
use robot_model::{N_ARM, N_DRIVE, PreparedArm, PreparedDrive, RobotParams};

/// Xorshift64*: a fixed sequence of uniform numbers in [0, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

#[test]
fn drive_plus_arm_equals_the_monolithic_right_hand_side() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for payload in [0.0, 5.0, 20.0] {
        let mut params = RobotParams::default();
        params.arm = params.arm.with_payload(payload);
        let act = params.actuator;
        let mono = PreparedRobot::new(&params);
        let drive = PreparedDrive::new(&params);
        let arm = PreparedArm::new(&params);
        // Scale of each component, for the components whose terms cancel to near zero.
        let mut worst = [0.0f64; N_STATES];
        for _ in 0..20_000 {
            let mut x = [0.0; N_STATES];
            x[state::Q] = rng.uniform(-40f64.to_radians(), 55f64.to_radians());
            x[state::Q + 1] = rng.uniform(-20f64.to_radians(), 95f64.to_radians());
            for i in 0..2 {
                x[state::DQ + i] = rng.uniform(-4.0, 4.0);
                x[state::P_LOAD + i] = rng.uniform(-1.3, 1.3) * act.p_s;
                x[state::SPOOL_X + i] = rng.uniform(-1.2, 1.2) * act.x_vmax;
                x[state::SPOOL_V + i] = rng.uniform(-1.0, 1.0);
            }
            let u = [rng.uniform(-15.0, 15.0), rng.uniform(-15.0, 15.0)];
            let mut want = [0.0; N_STATES];
            mono.derivatives(&x, &u, &mut want);

            let q = [x[state::Q], x[state::Q + 1]];
            let dq = [x[state::DQ], x[state::DQ + 1]];
            let mut xd = [0.0; N_DRIVE];
            xd[drive_state::P_LOAD..drive_state::P_LOAD + 2]
                .copy_from_slice(&x[state::P_LOAD..state::P_LOAD + 2]);
            xd[drive_state::SPOOL_X..drive_state::SPOOL_X + 2]
                .copy_from_slice(&x[state::SPOOL_X..state::SPOOL_X + 2]);
            xd[drive_state::SPOOL_V..drive_state::SPOOL_V + 2]
                .copy_from_slice(&x[state::SPOOL_V..state::SPOOL_V + 2]);
            let mut xa = [0.0; N_ARM];
            xa[arm_state::Q..arm_state::Q + 2].copy_from_slice(&q);
            xa[arm_state::DQ..arm_state::DQ + 2].copy_from_slice(&dq);
            let tau = drive.torque(&xd, &q);
            let mut dxd = [0.0; N_DRIVE];
            drive.derivatives(&xd, &u, &q, &dq, &mut dxd);
            let mut dxa = [0.0; N_ARM];
            arm.derivatives(&xa, &tau, &mut dxa);

            let mut got = [0.0; N_STATES];
            got[state::Q..state::Q + 2].copy_from_slice(&dxa[arm_state::Q..arm_state::Q + 2]);
            got[state::DQ..state::DQ + 2].copy_from_slice(&dxa[arm_state::DQ..arm_state::DQ + 2]);
            got[state::P_LOAD..state::P_LOAD + 2]
                .copy_from_slice(&dxd[drive_state::P_LOAD..drive_state::P_LOAD + 2]);
            got[state::SPOOL_X..state::SPOOL_X + 2]
                .copy_from_slice(&dxd[drive_state::SPOOL_X..drive_state::SPOOL_X + 2]);
            got[state::SPOOL_V..state::SPOOL_V + 2]
                .copy_from_slice(&dxd[drive_state::SPOOL_V..drive_state::SPOOL_V + 2]);

            // The hydraulic torque r A P_L, by which the accelerations scale, bounds their rounding.
            let scale_ddq = (act.area * act.p_s * 0.1).max(1.0);
            for k in 0..N_STATES {
                let floor = if (state::DQ..state::DQ + 2).contains(&k) {
                    want[k].abs().max(scale_ddq * 1e-3)
                } else {
                    want[k].abs().max(1e-300)
                };
                worst[k] = worst[k].max((got[k] - want[k]).abs() / floor);
            }
            // Everything but the accelerations is the same arithmetic: bit for bit.
            for k in [state::Q, state::Q + 1, state::P_LOAD, state::P_LOAD + 1] {
                assert_eq!(
                    got[k].to_bits(),
                    want[k].to_bits(),
                    "component {k} at {x:?}"
                );
            }
            for k in state::SPOOL_X..N_STATES {
                assert_eq!(
                    got[k].to_bits(),
                    want[k].to_bits(),
                    "component {k} at {x:?}"
                );
            }
        }
        for (k, w) in worst.iter().enumerate() {
            assert!(
                *w < 1e-12,
                "payload {payload}: component {k} differs by {w:e} relative"
            );
        }
    }
}
