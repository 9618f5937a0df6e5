//! The HydraulicDrive FMU in process through the safe `Instance` of the export layer: committed XML, the start at
//! rest, interpolated inputs, the torque's feedthrough from the joint angle, FMU states, and no allocation in a
//! communication step.

use std::path::Path;

use allocation_counter::measure;
use fmi2_export::description::check_committed_xml;
use fmi2_export::fmi2_sys::fmi2FMUstate;
use fmi2_export::fmi2_sys::fmi2Status::{self, fmi2Error, fmi2OK};
use fmi2_export::{Instance, Logger};
use fmu_drive::fmu::{HydraulicDriveFmu, INFO, vr};
use fmu_drive::simulator::{DriveInputs, DriveSimulator, static_equilibrium};
use robot_model::RobotParams;

type Fmu = Instance<HydraulicDriveFmu>;

fn started() -> Fmu {
    let mut inst = Fmu::new(Logger::silent("drive"), &INFO.guid(), None).expect("instance");
    assert_eq!(inst.setup_experiment(None, 0.0, None), fmi2OK);
    assert_eq!(inst.enter_initialization_mode(), fmi2OK);
    assert_eq!(inst.exit_initialization_mode(), fmi2OK);
    inst
}

fn get(inst: &mut Fmu, vrs: &[u32]) -> Vec<f64> {
    let mut out = vec![0.0; vrs.len()];
    assert_eq!(inst.get_real(vrs, &mut out), fmi2OK);
    out
}

const Q0: [f64; 2] = [-0.2617993877991494, 1.2217304763960306];

#[test]
fn the_committed_model_description_is_current() {
    let committed = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../modelDescription/generated/HydraulicDrive.xml"
    ));
    if let Err(e) = check_committed_xml(&INFO, committed) {
        panic!("{e}");
    }
    let xml = fmi2_export::description::model_description_xml(&INFO);
    assert!(xml.contains("canInterpolateInputs=\"true\""));
    assert!(!fmi2_export::description::has_fmi3(&INFO));
}

#[test]
fn starts_holding_the_arm_at_q0() {
    let mut inst = started();
    let params = RobotParams::default();
    let x0 = static_equilibrium(&params, Q0).unwrap();
    let p = get(&mut inst, &vr::P_LOAD);
    assert_eq!(p, vec![x0[0], x0[1]]);
    let sim = DriveSimulator::new(params, 1e-9, 0.0, x0);
    let tau = sim.torque(&Q0);
    assert_eq!(get(&mut inst, &vr::TAU), tau.to_vec());
    // Held by the leakage opening: with the matching voltage and the arm at rest, nothing moves.
    let k_v = params.actuator.k_v();
    let u = [x0[2] / k_v, x0[3] / k_v];
    assert_eq!(inst.set_real(&vr::U, &u), fmi2OK);
    for k in 0..10 {
        assert_eq!(inst.do_step(k as f64 * 1e-3, 1e-3), fmi2OK);
    }
    let p1 = get(&mut inst, &vr::P_LOAD);
    for i in 0..2 {
        assert!((p1[i] - p[i]).abs() < 1e-6 * p[i].abs(), "{p1:?} vs {p:?}");
    }
}

/// The torque depends directly on the input joint angle: a get after a set of `joint[i].q` sees the new angle.
#[test]
fn the_torque_follows_a_new_joint_angle_at_once() {
    let mut inst = started();
    assert_eq!(inst.do_step(0.0, 1e-3), fmi2OK);
    let before = get(&mut inst, &vr::TAU);
    let q = [Q0[0] + 0.1, Q0[1] - 0.2];
    assert_eq!(inst.set_real(&vr::Q, &q), fmi2OK);
    let after = get(&mut inst, &vr::TAU);
    let sim = inst.model().simulator().unwrap();
    assert_eq!(after, sim.torque(&q).to_vec());
    assert_ne!(after, before);
}

/// A step with a linear valve voltage (value and slope set) integrates the ramp: it equals the simulator driven
/// by the same polynomial bit for bit, agrees with many short held sub-steps sampling the ramp at their
/// midpoints, and differs from the zero-order hold by much more than that.
#[test]
fn a_linear_input_is_integrated_as_a_ramp() {
    let h = 0.01;
    let (u0, slope) = (1.0, 200.0);
    let mut ramp = started();
    assert_eq!(ramp.set_real(&vr::U, &[u0, -u0]), fmi2OK);
    assert_eq!(
        ramp.set_real_input_derivatives(&vr::U, &[1, 1], &[slope, -slope]),
        fmi2OK
    );
    assert_eq!(ramp.do_step(0.0, h), fmi2OK);
    let with_ramp = get(&mut ramp, &vr::P_LOAD);

    let params = RobotParams::default();
    let mut sim = DriveSimulator::new(params, 1e-9, 0.0, static_equilibrium(&params, Q0).unwrap());
    let inputs = DriveInputs {
        u: [[u0, slope, 0.0], [-u0, -slope, 0.0]],
        q: [[Q0[0], 0.0, 0.0], [Q0[1], 0.0, 0.0]],
        dq: [[0.0; 3]; 2],
    };
    sim.step(h, &inputs).unwrap();
    assert_eq!(with_ramp, vec![sim.x[0], sim.x[1]]);

    let mut held = started();
    assert_eq!(held.set_real(&vr::U, &[u0, -u0]), fmi2OK);
    assert_eq!(held.do_step(0.0, h), fmi2OK);
    let zoh = get(&mut held, &vr::P_LOAD);

    let mut fine = started();
    let n = 200;
    for k in 0..n {
        let t = (k as f64 + 0.5) * h / n as f64;
        let u = u0 + slope * t;
        assert_eq!(fine.set_real(&vr::U, &[u, -u]), fmi2OK);
        assert_eq!(fine.do_step(k as f64 * h / n as f64, h / n as f64), fmi2OK);
    }
    let sampled = get(&mut fine, &vr::P_LOAD);
    let p0 = static_equilibrium(&params, Q0).unwrap();
    for i in 0..2 {
        let moved = (with_ramp[i] - p0[i]).abs();
        let close = (with_ramp[i] - sampled[i]).abs();
        let far = (with_ramp[i] - zoh[i]).abs();
        assert!(
            close < 1e-3 * moved,
            "joint {i}: {close:e} against a change of {moved:e}"
        );
        assert!(
            far > 100.0 * close,
            "joint {i}: ZOH differs by {far:e}, sampled by {close:e}"
        );
    }
}

#[test]
fn fmu_states_keep_the_input_derivatives() {
    let mut inst = started();
    assert_eq!(inst.set_real(&vr::U, &[1.0, -1.0]), fmi2OK);
    assert_eq!(
        inst.set_real_input_derivatives(&vr::U, &[1, 2], &[50.0, 1e3]),
        fmi2OK
    );
    let saved = inst.snapshot().unwrap();
    assert_eq!(inst.do_step(0.0, 0.01), fmi2OK);
    let want = get(&mut inst, &vr::P_LOAD);
    assert_eq!(inst.set_real(&vr::U, &[0.0, 0.0]), fmi2OK);
    assert_eq!(inst.restore(&saved), fmi2OK);
    assert_eq!(inst.do_step(0.0, 0.01), fmi2OK);
    assert_eq!(get(&mut inst, &vr::P_LOAD), want);
}

#[test]
fn refuses_derivatives_of_outputs_and_parameters() {
    let mut inst = started();
    assert_eq!(
        inst.set_real_input_derivatives(&[vr::TAU[0]], &[1], &[1.0]),
        fmi2Error
    );
    let mut inst = started();
    assert_eq!(
        inst.set_real_input_derivatives(&[vr::RTOL], &[1], &[1.0]),
        fmi2Error
    );
    let mut inst = started();
    assert_eq!(
        inst.set_real_input_derivatives(&[vr::Q[0]], &[3], &[1.0]),
        fmi2Error
    );
}

#[test]
fn communication_steps_do_not_allocate() {
    let mut inst = started();
    let mut y = [0.0; 2];
    let h = 1e-4;
    let during = measure(|| {
        for k in 0..200 {
            let t = k as f64 * h;
            let u = [2.0 * (10.0 * t).sin(), -1.0];
            assert_eq!(inst.set_real(&vr::U, &u), fmi2Status::fmi2OK);
            assert_eq!(
                inst.set_real_input_derivatives(&vr::U, &[1, 1], &[20.0, 0.0]),
                fmi2OK
            );
            assert_eq!(inst.set_real(&vr::Q, &Q0), fmi2OK);
            assert_eq!(inst.do_step(t, h), fmi2OK);
            assert_eq!(inst.get_real(&vr::TAU, &mut y), fmi2OK);
        }
    })
    .count_total;
    assert_eq!(during, 0, "{during} allocations in 200 steps");
    assert!(y[0].is_finite() && y[1].is_finite());
    let mut v = 0;
    let probe = measure(|| v = *std::hint::black_box(Box::new(3u8)));
    assert!(probe.count_total > 0 && v == 3);
}

/// `n` steps of `h` from step `k0` with a moving valve command and joint; the bits of the
/// torques and pressures after each.
fn run(inst: &mut Fmu, k0: usize, n: usize, h: f64) -> Vec<[u64; 4]> {
    (k0..k0 + n)
        .map(|k| {
            let t = k as f64 * h;
            let u = [2.0 * (10.0 * t).sin(), -1.0];
            assert_eq!(inst.set_real(&vr::U, &u), fmi2OK);
            assert_eq!(
                inst.set_real(&vr::Q, &[Q0[0] + 0.1 * t, Q0[1] - 0.1 * t]),
                fmi2OK
            );
            assert_eq!(inst.do_step(t, h), fmi2OK);
            let y = get(
                inst,
                &[vr::TAU[0], vr::TAU[1], vr::P_LOAD[0], vr::P_LOAD[1]],
            );
            [
                y[0].to_bits(),
                y[1].to_bits(),
                y[2].to_bits(),
                y[3].to_bits(),
            ]
        })
        .collect()
}

/// The bytes of FMU state `handle`.
fn serialized(inst: &mut Fmu, handle: fmi2FMUstate) -> Vec<u8> {
    let size = inst.serialized_fmu_state_size(handle).expect("size");
    let mut bytes = vec![0; size];
    assert_eq!(inst.serialize_fmu_state(handle, &mut bytes), fmi2OK);
    bytes
}

/// A state saved into an existing one (FMI 2.0's `fmi2GetFMUstate` with `*FMUstate` non-NULL,
/// what the coupling loop does every step) keeps its handle, holds the newest point however
/// often it is overwritten, restores bit for bit and serializes as a state taken afresh there;
/// saving in place and restoring allocate nothing.
#[test]
fn fmu_states_saved_in_place_restore_bit_for_bit() {
    let mut inst = started();
    let h = 1e-4;
    let state = inst.get_fmu_state(std::ptr::null_mut()).expect("new state");
    let start = run(&mut inst, 0, 100, h);
    for from in [100, 200] {
        assert_eq!(inst.get_fmu_state(state).expect("in place"), state);
        run(&mut inst, from, 100, h);
    }
    // Saving in place and restoring copy into the state's buffers: no allocation either.
    let copies = measure(|| {
        assert_eq!(inst.get_fmu_state(state).expect("in place"), state);
        assert_eq!(inst.set_fmu_state(state), fmi2OK);
        assert_eq!(inst.get_fmu_state(state).expect("in place"), state);
    })
    .count_total;
    assert_eq!(
        copies, 0,
        "{copies} allocations to save in place and restore"
    );
    let first = run(&mut inst, 300, 100, h);
    assert_ne!(first, start);
    assert_eq!(inst.set_fmu_state(state), fmi2OK);
    let again = run(&mut inst, 300, 100, h);
    assert_eq!(again, first);
    assert_eq!(inst.set_fmu_state(state), fmi2OK);
    let fresh = inst.get_fmu_state(std::ptr::null_mut()).expect("new state");
    assert_ne!(fresh, state);
    assert_eq!(serialized(&mut inst, state), serialized(&mut inst, fresh));
    assert_eq!(inst.free_fmu_state(fresh), fmi2OK);
    assert_eq!(inst.free_fmu_state(state), fmi2OK);
}
