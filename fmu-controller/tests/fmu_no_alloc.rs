//! `fmi2DoStep` of the FMU must not touch the heap, in any scheme, with and without the external reference and
//! the computation delay. Same per-thread counting allocator (`allocation_counter`) as `no_alloc.rs`.

mod fmu_common;

use fmu_common::*;
use fmu_controller::Scheme;
use fmu_controller::trajectory::QuinticTrajectory;

use allocation_counter::measure;

#[test]
fn do_step_allocates_nothing() {
    let traj = QuinticTrajectory::default();
    let ts = 2e-3;
    for (n, scheme) in Scheme::ALL.iter().enumerate() {
        for (external, delay) in [(false, false), (true, true)] {
            let mut created = None;
            let creation = measure(|| created = Some(Host::new()));
            assert!(
                creation.count_total > 0,
                "the counter sees the instance being created"
            );
            let mut host = created.expect("measure runs its closure");
            assert_eq!(host.set_integer("scheme", n as i32 + 1), OK);
            assert_eq!(host.set_boolean("reference.external", external), OK);
            assert_eq!(host.set_boolean("comp_delay", delay), OK);
            assert_eq!(host.init(0.0), OK);
            let q_vrs = [real_vr("joint[1].q"), real_vr("joint[2].q")];
            let ref_vrs = [real_vr("ref_in[1].q"), real_vr("ref_in[2].q")];
            let u_vrs = [real_vr("valve[1].u"), real_vr("valve[2].u")];
            let mut u = [0.0; 2];
            let run = measure(|| {
                for step in 0..1300u32 {
                    let t = host.fmu.time();
                    let r = traj.sample(t);
                    let q = [
                        r.q[0] + 1e-3 * (31.0 * t).sin(),
                        r.q[1] - 1e-3 * (17.0 * t).cos(),
                    ];
                    assert_eq!(host.fmu.set_real(&q_vrs, &q), OK);
                    assert_eq!(host.fmu.set_real(&ref_vrs, &r.q), OK);
                    // Ts, Ts/2, Ts/2, …: a sample in every full step and every other half step.
                    let h = if step % 3 == 0 { ts } else { ts / 2.0 };
                    let status = host.fmu.do_step(t, h);
                    assert_eq!(host.fmu.get_real(&u_vrs, &mut u), OK);
                    assert_eq!(status, OK);
                }
            });
            assert_eq!(
                run.count_total, 0,
                "{scheme} (external {external}, delay {delay}) allocated"
            );
            std::hint::black_box(u);
        }
    }
}
