//! The right-hand side and a full integration step allocate nothing.
//!
//! `allocation_counter` installs a counting global allocator in this test binary and counts per thread, so the
//! test harness's own threads do not disturb the count.

use allocation_counter::measure;

use fmu_plant::{HeldInput, HydraulicRobot, N_STATES, PlantSimulator, SolverChoice};
use ode::Dopri5;

#[test]
fn derivatives_and_steps_do_not_allocate() {
    let robot = HydraulicRobot::default();
    let x0 = robot
        .static_equilibrium([-0.26, 1.22])
        .expect("equilibrium");
    let mut dx = [0.0; N_STATES];
    let mut solver = Dopri5::new(HydraulicRobot::tolerances(1e-9));
    let mut x = x0;
    let mut sim = PlantSimulator::new(robot, SolverChoice::default(), 0.0, x0);
    let mut rk = PlantSimulator::new(robot, SolverChoice::Rk4 { h_max: 5e-4 }, 0.0, x0);

    // The counter is checked against itself, so it must count something when allocation does happen.
    let probe = measure(|| drop(std::hint::black_box(vec![1u8; 16])));
    assert!(probe.count_total > 0);

    let hot_path = measure(|| {
        for k in 0..200 {
            let u = [2.0 * (k as f64 * 0.1).sin(), -1.0];
            robot.derivatives(&x, &u, &mut dx);
            let sys = HeldInput { robot: &robot, u };
            solver
                .integrate(&sys, k as f64 * 2e-3, (k + 1) as f64 * 2e-3, &mut x)
                .expect("integrates");
            sim.u = u;
            sim.step(2e-3).expect("integrates");
            rk.u = u;
            rk.step(2e-3).expect("integrates");
            std::hint::black_box(sim.outputs());
        }
    });
    assert_eq!(hot_path.count_total, 0, "the hot path allocated");
}
