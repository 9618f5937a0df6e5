//! The split plant, drive and arm coupled by hand (no orchestrator, no FMI), against the monolithic
//! `PlantSimulator` under the same valve voltages: the two halves exchange `τ_h` and `(q, q̇)` at every
//! communication point (Jacobi, inputs held), and the joint angles converge as the step shrinks (first
//! order); with the inputs interpolated (first derivatives from the other side's states) the error is far
//! smaller and shrinks with the square of the step.
//!
//! This test lives here and not in `fmu-drive`/`fmu-arm` because a model crate never depends on another,
//! not even in its tests (tidy rule `deps`). The halves are stepped as the FMUs step them: the same
//! `robot_model::split` right-hand sides, each input a polynomial in the time since the communication point,
//! Dopri5 with the tolerances of the FMUs.

use fmu_plant::{HydraulicRobot, PlantSimulator, SolverChoice, state};
use ode::{Dopri5, OdeSystem, Solver, Tolerances};
use robot_model::split::{arm_state, drive_state};
use robot_model::{
    N_ARM, N_DRIVE, PreparedArm, PreparedDrive, RobotParams, holding_pressure, valve_opening,
};

type Poly = [f64; 3];

fn eval(p: &Poly, s: f64) -> f64 {
    p[0] + s * (p[1] + s * (0.5 * p[2]))
}

#[derive(Debug, Clone, Copy, Default)]
struct DriveInputs {
    u: [Poly; 2],
    q: [Poly; 2],
    dq: [Poly; 2],
}

struct DriveStep<'a> {
    rhs: &'a PreparedDrive,
    t0: f64,
    inputs: &'a DriveInputs,
}

impl OdeSystem<N_DRIVE> for DriveStep<'_> {
    fn rhs(&self, t: f64, x: &[f64; N_DRIVE], dx: &mut [f64; N_DRIVE]) {
        let s = t - self.t0;
        let at = |p: &[Poly; 2]| [eval(&p[0], s), eval(&p[1], s)];
        let i = self.inputs;
        self.rhs
            .derivatives(x, &at(&i.u), &at(&i.q), &at(&i.dq), dx);
    }
}

struct ArmStep<'a> {
    rhs: &'a PreparedArm,
    t0: f64,
    tau: &'a [Poly; 2],
}

impl OdeSystem<N_ARM> for ArmStep<'_> {
    fn rhs(&self, t: f64, x: &[f64; N_ARM], dx: &mut [f64; N_ARM]) {
        let s = t - self.t0;
        let tau = [eval(&self.tau[0], s), eval(&self.tau[1], s)];
        self.rhs.derivatives(x, &tau, dx);
    }
}

/// The FMUs' tolerances (fmu-drive and fmu-arm `simulator::tolerances`) at `rtol`.
fn tolerances<const N: usize>(rtol: f64, at_1e9: [f64; N]) -> Tolerances<N> {
    Tolerances {
        rtol,
        atol: at_1e9.map(|a| a * rtol / 1e-9),
    }
}

struct DriveSimulator {
    prepared: PreparedDrive,
    x: [f64; N_DRIVE],
    t: f64,
    solver: Solver<N_DRIVE>,
}

impl DriveSimulator {
    fn new(params: RobotParams, rtol: f64, x: [f64; N_DRIVE]) -> Self {
        let tol = tolerances(rtol, [1e-3, 1e-3, 1e-13, 1e-13, 1e-10, 1e-10]);
        Self {
            prepared: PreparedDrive::new(&params),
            x,
            t: 0.0,
            solver: Solver::Dopri5(Dopri5::new(tol)),
        }
    }
    fn step(&mut self, h: f64, inputs: &DriveInputs) -> Result<(), ode::OdeError> {
        let sys = DriveStep {
            rhs: &self.prepared,
            t0: self.t,
            inputs,
        };
        self.solver
            .integrate(&sys, self.t, self.t + h, &mut self.x)?;
        self.t += h;
        Ok(())
    }
    fn torque(&self, q: &[f64; 2]) -> [f64; 2] {
        self.prepared.torque(&self.x, q)
    }
}

struct ArmSimulator {
    prepared: PreparedArm,
    x: [f64; N_ARM],
    t: f64,
    solver: Solver<N_ARM>,
}

impl ArmSimulator {
    fn new(params: RobotParams, rtol: f64, q0: [f64; 2]) -> Self {
        let tol = tolerances(rtol, [1e-10, 1e-10, 1e-9, 1e-9]);
        let mut x = [0.0; N_ARM];
        x[arm_state::Q..arm_state::Q + 2].copy_from_slice(&q0);
        Self {
            prepared: PreparedArm::new(&params),
            x,
            t: 0.0,
            solver: Solver::Dopri5(Dopri5::new(tol)),
        }
    }
    fn step(&mut self, h: f64, tau: &[Poly; 2]) -> Result<(), ode::OdeError> {
        let sys = ArmStep {
            rhs: &self.prepared,
            t0: self.t,
            tau,
        };
        self.solver
            .integrate(&sys, self.t, self.t + h, &mut self.x)?;
        self.t += h;
        Ok(())
    }
    fn q(&self) -> [f64; 2] {
        [self.x[arm_state::Q], self.x[arm_state::Q + 1]]
    }
    fn dq(&self) -> [f64; 2] {
        [self.x[arm_state::DQ], self.x[arm_state::DQ + 1]]
    }
}

/// The drive's start (fmu-drive `simulator::static_equilibrium`): holding pressures, leakage opening.
fn drive_at_rest(params: &RobotParams, q0: [f64; 2]) -> [f64; N_DRIVE] {
    let act = &params.actuator;
    let p = holding_pressure(params, &q0);
    let mut x = [0.0; N_DRIVE];
    for i in 0..2 {
        x[drive_state::P_LOAD + i] = p[i];
        x[drive_state::SPOOL_X + i] = valve_opening(act, act.c_sl * p[i], p[i]).unwrap();
    }
    x
}

const Q0: [f64; 2] = [-0.2617993877991494, 1.2217304763960306];
const T_END: f64 = 0.5;

fn voltage(t: f64) -> [f64; 2] {
    let pi = core::f64::consts::PI;
    [2.0 * (2.0 * pi * t).sin(), -1.5 * (3.0 * pi * t).sin()]
}

/// The monolithic plant's joint angles at every multiple of `h`, with the voltage held over each step.
fn monolithic(h: f64, n: usize) -> Vec<[f64; 2]> {
    let robot = HydraulicRobot::new(RobotParams::default());
    let x0 = robot.static_equilibrium(Q0).unwrap();
    let hold = robot.holding_input(&x0);
    let mut sim = PlantSimulator::new(robot, SolverChoice::Dopri5 { rtol: 1e-10 }, 0.0, x0);
    let mut out = vec![Q0];
    for k in 0..n {
        let v = voltage(k as f64 * h);
        sim.u = [hold[0] + v[0], hold[1] + v[1]];
        sim.step(h).unwrap();
        out.push([sim.x[state::Q], sim.x[state::Q + 1]]);
    }
    out
}

/// Drive and arm coupled by Jacobi at step `h`; `interpolate` passes first derivatives of the exchanged
/// signals (from the sender's right-hand side at the communication point).
fn split(h: f64, n: usize, interpolate: bool) -> Vec<[f64; 2]> {
    let params = RobotParams::default();
    let x_drive = drive_at_rest(&params, Q0);
    let hold = HydraulicRobot::new(params).holding_input(&{
        let mut x = [0.0; fmu_plant::N_STATES];
        x[state::SPOOL_X] = x_drive[drive_state::SPOOL_X];
        x[state::SPOOL_X + 1] = x_drive[drive_state::SPOOL_X + 1];
        x
    });
    let mut drive = DriveSimulator::new(params, 1e-10, x_drive);
    let mut arm = ArmSimulator::new(params, 1e-10, Q0);
    let arm_rhs = PreparedArm::new(&params);
    let mut out = vec![Q0];
    for k in 0..n {
        let t = k as f64 * h;
        let (q, dq) = (arm.q(), arm.dq());
        let tau = drive.torque(&q);
        let v = voltage(t);
        let u = [hold[0] + v[0], hold[1] + v[1]];
        let mut inputs = DriveInputs {
            u: [[u[0], 0.0, 0.0], [u[1], 0.0, 0.0]],
            q: [[q[0], 0.0, 0.0], [q[1], 0.0, 0.0]],
            dq: [[dq[0], 0.0, 0.0], [dq[1], 0.0, 0.0]],
        };
        let mut tau_poly = [[tau[0], 0.0, 0.0], [tau[1], 0.0, 0.0]];
        if interpolate {
            let mut dxa = [0.0; N_ARM];
            arm_rhs.derivatives(&arm.x, &tau, &mut dxa);
            for i in 0..2 {
                inputs.q[i][1] = dq[i];
                inputs.dq[i][1] = dxa[2 + i];
            }
            // dτ/dt = r A Ṗ + r' q̇ A P, by a difference of the torque along the drive's own rate.
            let eps = 1e-7;
            let mut dxd = [0.0; 6];
            drive.prepared.derivatives(&drive.x, &u, &q, &dq, &mut dxd);
            let mut xp = drive.x;
            for j in 0..6 {
                xp[j] += eps * dxd[j];
            }
            let qp = [q[0] + eps * dq[0], q[1] + eps * dq[1]];
            let tp = drive.prepared.torque(&xp, &qp);
            for i in 0..2 {
                tau_poly[i][1] = (tp[i] - tau[i]) / eps;
            }
        }
        drive.step(h, &inputs).unwrap();
        arm.step(h, &tau_poly).unwrap();
        out.push(arm.q());
    }
    out
}

fn max_error(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| [(x[0] - y[0]).abs(), (x[1] - y[1]).abs()])
        .fold(0.0, f64::max)
}

#[test]
fn split_converges_to_the_monolithic_plant() {
    let mut last = f64::INFINITY;
    let mut errors = vec![];
    for h in [4e-4, 2e-4, 1e-4] {
        let n = (T_END / h).round() as usize;
        let mono = monolithic(h, n);
        let held = max_error(&split(h, n, false), &mono);
        let interp = max_error(&split(h, n, true), &mono);
        errors.push((h, held, interp));
        assert!(
            held < last * 0.8,
            "error {held:e} at h = {h} did not shrink from {last:e}"
        );
        assert!(
            interp < held,
            "interpolation did not help at h = {h}: {interp:e} vs {held:e}"
        );
        last = held;
    }
    eprintln!("(h, max |Δq| held, max |Δq| interpolated): {errors:?}");
    assert!(last < 1e-3, "{errors:?}");
}
