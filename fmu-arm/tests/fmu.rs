//! The Arm FMU in process through the safe `Instance` of the export layer: committed XML, rest under the holding
//! torques, interpolated torques, FMU states, and no allocation in a communication step.

use std::path::Path;

use allocation_counter::measure;
use fmi2_export::description::check_committed_xml;
use fmi2_export::fmi2_sys::fmi2FMUstate;
use fmi2_export::fmi2_sys::fmi2Status::{fmi2Error, fmi2OK};
use fmi2_export::{Instance, Logger};
use fmu_arm::fmu::{ArmFmu, INFO, vr};
use fmu_arm::simulator::{ArmSimulator, at_rest};
use robot_model::{JointTrig, PreparedModel, RobotParams, holding_pressure};

type Fmu = Instance<ArmFmu>;

const Q0: [f64; 2] = [-0.2617993877991494, 1.2217304763960306];

fn started() -> Fmu {
    let mut inst = Fmu::new(Logger::silent("arm"), &INFO.guid(), None).expect("instance");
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

/// The torques of the drive at rest at `q`.
fn holding_torque(q: [f64; 2]) -> [f64; 2] {
    let params = RobotParams::default();
    let p = holding_pressure(&params, &q);
    let m = PreparedModel::new(&params);
    m.hydraulic_torque(&m.kinematics(&JointTrig::new(&q)), &p)
}

#[test]
fn the_committed_model_description_is_current() {
    let committed = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../modelDescription/generated/Arm.xml"
    ));
    if let Err(e) = check_committed_xml(&INFO, committed) {
        panic!("{e}");
    }
}

#[test]
fn the_holding_torques_keep_the_arm_at_rest() {
    let mut inst = started();
    assert_eq!(get(&mut inst, &vr::Q), Q0.to_vec());
    assert_eq!(inst.set_real(&vr::TAU, &holding_torque(Q0)), fmi2OK);
    for k in 0..100 {
        assert_eq!(inst.do_step(k as f64 * 1e-3, 1e-3), fmi2OK);
    }
    let q = get(&mut inst, &vr::Q);
    let dq = get(&mut inst, &vr::DQ);
    for i in 0..2 {
        assert!((q[i] - Q0[i]).abs() < 1e-9, "{q:?}");
        assert!(dq[i].abs() < 1e-8, "{dq:?}");
    }
}

/// A step with a linear torque equals the simulator under the same polynomial bit for bit, is close to many
/// short held sub-steps sampling the ramp at their midpoints, and differs from the zero-order hold.
#[test]
fn a_linear_torque_is_integrated_as_a_ramp() {
    let h = 0.02;
    let tau0 = holding_torque(Q0);
    let slope = [2e3, -1e3];
    let mut ramp = started();
    assert_eq!(ramp.set_real(&vr::TAU, &tau0), fmi2OK);
    assert_eq!(
        ramp.set_real_input_derivatives(&vr::TAU, &[1, 1], &slope),
        fmi2OK
    );
    assert_eq!(ramp.do_step(0.0, h), fmi2OK);
    let with_ramp = get(&mut ramp, &vr::Q);

    let mut sim = ArmSimulator::new(RobotParams::default(), 1e-9, 0.0, at_rest(Q0));
    sim.step(h, &[[tau0[0], slope[0], 0.0], [tau0[1], slope[1], 0.0]])
        .unwrap();
    assert_eq!(with_ramp, sim.q().to_vec());

    let mut held = started();
    assert_eq!(held.set_real(&vr::TAU, &tau0), fmi2OK);
    assert_eq!(held.do_step(0.0, h), fmi2OK);
    let zoh = get(&mut held, &vr::Q);

    let mut fine = started();
    let n = 200;
    for k in 0..n {
        let t = (k as f64 + 0.5) * h / n as f64;
        let tau = [tau0[0] + slope[0] * t, tau0[1] + slope[1] * t];
        assert_eq!(fine.set_real(&vr::TAU, &tau), fmi2OK);
        assert_eq!(fine.do_step(k as f64 * h / n as f64, h / n as f64), fmi2OK);
    }
    let sampled = get(&mut fine, &vr::Q);
    for i in 0..2 {
        let moved = (with_ramp[i] - Q0[i]).abs();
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
    assert_eq!(inst.set_real(&vr::TAU, &holding_torque(Q0)), fmi2OK);
    assert_eq!(
        inst.set_real_input_derivatives(&vr::TAU, &[1, 2], &[500.0, 1e4]),
        fmi2OK
    );
    let saved = inst.snapshot().unwrap();
    assert_eq!(inst.do_step(0.0, 0.01), fmi2OK);
    let want = get(&mut inst, &vr::Q);
    assert_eq!(inst.set_real(&vr::TAU, &[0.0, 0.0]), fmi2OK);
    assert_eq!(inst.restore(&saved), fmi2OK);
    assert_eq!(inst.do_step(0.0, 0.01), fmi2OK);
    assert_eq!(get(&mut inst, &vr::Q), want);
    assert_eq!(
        inst.set_real_input_derivatives(&[vr::Q[0]], &[1], &[1.0]),
        fmi2Error
    );
}

#[test]
fn communication_steps_do_not_allocate() {
    let mut inst = started();
    let tau = holding_torque(Q0);
    let mut y = [0.0; 2];
    let h = 1e-4;
    let during = measure(|| {
        for k in 0..200 {
            let t = k as f64 * h;
            assert_eq!(inst.set_real(&vr::TAU, &tau), fmi2OK);
            assert_eq!(
                inst.set_real_input_derivatives(&vr::TAU, &[1, 1], &[10.0, -10.0]),
                fmi2OK
            );
            assert_eq!(inst.do_step(t, h), fmi2OK);
            assert_eq!(inst.get_real(&vr::Q, &mut y), fmi2OK);
        }
    })
    .count_total;
    assert_eq!(during, 0, "{during} allocations in 200 steps");
    assert!(y[0].is_finite() && y[1].is_finite());
    let mut v = 0;
    let probe = measure(|| v = *std::hint::black_box(Box::new(3u8)));
    assert!(probe.count_total > 0 && v == 3);
}

/// `n` steps of `h` from step `k0` with torques off the holding ones; the bits of the joint
/// angles and velocities after each.
fn run(inst: &mut Fmu, k0: usize, n: usize, h: f64) -> Vec<[u64; 4]> {
    let tau = holding_torque(Q0);
    (k0..k0 + n)
        .map(|k| {
            let t = k as f64 * h;
            let s = 1.0 + 0.2 * (10.0 * t).sin();
            assert_eq!(inst.set_real(&vr::TAU, &[tau[0] * s, tau[1]]), fmi2OK);
            assert_eq!(inst.do_step(t, h), fmi2OK);
            let y = get(inst, &[vr::Q[0], vr::Q[1], vr::DQ[0], vr::DQ[1]]);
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
