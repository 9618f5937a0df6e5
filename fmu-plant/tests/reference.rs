//! The plant against the independent reference simulation (`data/reference`).

use fmu_plant::{HeldInput, HydraulicRobot, N_STATES};
use ode::{Dopri5, OdeSystem};
use serde_json::Value;

const VECTORS: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../data/reference/test_vectors.json"
));
const OPEN_LOOP: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../data/reference/openloop_check.csv"
));

fn vectors() -> Value {
    serde_json::from_str(VECTORS).expect("test_vectors.json parses")
}

fn array<const M: usize>(v: &Value) -> [f64; M] {
    let a = v.as_array().expect("array");
    assert_eq!(a.len(), M);
    core::array::from_fn(|i| a[i].as_f64().expect("number"))
}

#[test]
fn rhs_matches_reference() {
    let robot = HydraulicRobot::default();
    let cases = vectors()["rhs"].as_array().expect("array").clone();
    assert!(!cases.is_empty());
    for case in &cases {
        let x: [f64; N_STATES] = array(&case["x"]);
        let u: [f64; 2] = array(&case["u"]);
        let want: [f64; N_STATES] = array(&case["xdot"]);
        let mut dx = [f64::NAN; N_STATES];
        robot.derivatives(&x, &u, &mut dx);
        for i in 0..N_STATES {
            let err = (dx[i] - want[i]).abs();
            assert!(
                err <= 1e-10 * want[i].abs() || err == 0.0,
                "xdot[{i}]: got {:e}, want {:e}",
                dx[i],
                want[i]
            );
        }
    }
}

#[test]
fn input_is_saturated() {
    let robot = HydraulicRobot::default();
    let x = robot.static_equilibrium([0.1, 0.5]).expect("equilibrium");
    let (mut at_limit, mut beyond) = ([0.0; N_STATES], [0.0; N_STATES]);
    robot.derivatives(&x, &[10.0, -10.0], &mut at_limit);
    robot.derivatives(&x, &[25.0, -1e6], &mut beyond);
    assert_eq!(at_limit, beyond);
}

#[test]
fn static_equilibrium_at_start_matches_reference() {
    let robot = HydraulicRobot::default();
    let v = vectors();
    let q0: [f64; 2] = array(&v["traj"][0]["qd"]);
    let want: [f64; 4] = array(&v["static_equilibrium_at_start"]);
    let x = robot.static_equilibrium(q0).expect("equilibrium");
    assert_eq!(&x[0..2], &q0);
    assert_eq!(&x[2..4], &[0.0, 0.0]);
    assert_eq!(&x[8..10], &[0.0, 0.0]);
    for i in 0..4 {
        let err = (x[4 + i] - want[i]).abs() / want[i].abs();
        assert!(
            err < 1e-11,
            "x[{}]: got {:e}, want {:e}",
            4 + i,
            x[4 + i],
            want[i]
        );
    }
    // It is an equilibrium under the leakage-holding input: every derivative vanishes (relative to its scale).
    let mut dx = [0.0; N_STATES];
    robot.derivatives(&x, &robot.holding_input(&x), &mut dx);
    let scales = [1.0, 1.0, 1.0, 1.0, 1e7, 1e7, 1e-3, 1e-3, 1.0, 1.0];
    for i in 0..N_STATES {
        assert!(dx[i].abs() < 1e-12 * scales[i], "dx[{i}] = {:e}", dx[i]);
    }
}

/// The plant under the reference's continuous open-loop input u1 = 2 sin 2πt, u2 = −1.5 sin 3πt.
struct OpenLoop<'a> {
    robot: &'a HydraulicRobot,
}

impl OdeSystem<N_STATES> for OpenLoop<'_> {
    fn rhs(&self, t: f64, x: &[f64; N_STATES], dx: &mut [f64; N_STATES]) {
        let pi = core::f64::consts::PI;
        let u = [2.0 * (2.0 * pi * t).sin(), -1.5 * (3.0 * pi * t).sin()];
        HeldInput {
            robot: self.robot,
            u,
        }
        .robot
        .derivatives(x, &u, dx);
    }
}

#[test]
fn open_loop_response_matches_reference() {
    let robot = HydraulicRobot::default();
    let rows: Vec<[f64; 11]> = OPEN_LOOP
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l
                .split(',')
                .map(|s| s.trim().parse().expect("number"))
                .collect();
            core::array::from_fn(|i| v[i])
        })
        .collect();
    assert!(rows.len() > 40);

    let mut x = robot
        .static_equilibrium([rows[0][1], rows[0][2]])
        .expect("equilibrium");
    for i in 0..N_STATES {
        assert!(
            (x[i] - rows[0][1 + i]).abs() <= 1e-11 * rows[0][1 + i].abs(),
            "initial state {i}"
        );
    }
    let mut solver = Dopri5::new(HydraulicRobot::tolerances(1e-12));
    let sys = OpenLoop { robot: &robot };
    // Component scales for errors of quantities that pass through zero: the peak magnitude in the reference.
    let peak: [f64; N_STATES] =
        core::array::from_fn(|i| rows.iter().map(|r| r[1 + i].abs()).fold(0.0, f64::max));
    let (mut worst_q, mut worst_all) = (0.0f64, 0.0f64);
    let mut worst_each = [0.0f64; N_STATES];
    for w in rows.windows(2) {
        solver
            .integrate(&sys, w[0][0], w[1][0], &mut x)
            .expect("integrates");
        for i in 0..N_STATES {
            let want = w[1][1 + i];
            let rel_peak = (x[i] - want).abs() / peak[i];
            worst_all = worst_all.max(rel_peak);
            worst_each[i] = worst_each[i].max(rel_peak);
            if i < 2 {
                worst_q = worst_q.max((x[i] - want).abs() / want.abs());
            }
        }
    }
    println!(
        "open loop: max relative error on q {worst_q:.2e}, on all states (relative to peak) {worst_all:.2e}"
    );
    println!(
        "per state (relative to peak): {}",
        worst_each.map(|e| format!("{e:.1e}")).join(" ")
    );
    assert!(worst_q < 1e-9, "q relative error {worst_q:e}");
    assert!(
        worst_all < 1e-8,
        "state error relative to peak {worst_all:e}"
    );
}
