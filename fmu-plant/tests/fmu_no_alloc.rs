//! A communication step of the plant FMU (set inputs, DoStep, get outputs) allocates nothing.
//!
//! `allocation_counter` installs a counting global allocator in this test binary and counts per thread, so the
//! test harness's own threads do not disturb the count.

use allocation_counter::measure;
use fmi2_export::fmi2_sys::fmi2Status;
use fmi2_export::{Instance, Logger};
use fmu_plant::fmu::{HydraulicRobotFmu, INFO, solver_item, vr};

#[test]
fn communication_steps_do_not_allocate() {
    for solver in [solver_item::DOPRI5, solver_item::RK4] {
        let mut inst =
            Instance::<HydraulicRobotFmu>::new(Logger::silent("plant"), &INFO.guid(), None)
                .expect("instance");
        assert_eq!(
            inst.set_integer(&[vr::SOLVER], &[solver]),
            fmi2Status::fmi2OK
        );
        assert_eq!(inst.setup_experiment(None, 0.0, None), fmi2Status::fmi2OK);
        assert_eq!(inst.enter_initialization_mode(), fmi2Status::fmi2OK);
        assert_eq!(inst.exit_initialization_mode(), fmi2Status::fmi2OK);
        let mut y = [0.0; 2];
        let h = 2e-3;
        let during = measure(|| {
            for k in 0..200 {
                let t = k as f64 * h;
                let u = [2.0 * (10.0 * t).sin(), -1.0];
                assert_eq!(inst.set_real(&vr::U, &u), fmi2Status::fmi2OK);
                assert_eq!(inst.do_step(t, h), fmi2Status::fmi2OK);
                assert_eq!(inst.get_real(&vr::Q, &mut y), fmi2Status::fmi2OK);
            }
        })
        .count_total;
        assert_eq!(
            during, 0,
            "solver {solver}: {during} allocations in 200 steps"
        );
        assert!(y[0].is_finite() && y[1].is_finite());
    }
    // The counter does count on this thread, so the zero above means something.
    let mut v = 0;
    let probe = measure(|| v = *std::hint::black_box(Box::new(3u8)));
    assert!(probe.count_total > 0 && v == 3);
}
