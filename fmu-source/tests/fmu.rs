//! The VoltageSource FMU in process: committed XML, the default voltages at every step size,
//! parameters, FMU states and a refused non-finite parameter.

use std::path::Path;

use fmi2_export::description::check_committed_xml;
use fmi2_export::fmi2_sys::fmi2Status::{fmi2Error, fmi2OK};
use fmi2_export::{Instance, Logger};
use fmu_source::{INFO, VoltageSource, vr};

type Fmu = Instance<VoltageSource>;

fn started(parameters: &[(u32, f64)]) -> Fmu {
    let mut inst = Fmu::new(Logger::silent("source"), &INFO.guid(), None).expect("instance");
    assert_eq!(inst.setup_experiment(None, 0.0, None), fmi2OK);
    for &(vr, value) in parameters {
        assert_eq!(inst.set_real(&[vr], &[value]), fmi2OK);
    }
    assert_eq!(inst.enter_initialization_mode(), fmi2OK);
    assert_eq!(inst.exit_initialization_mode(), fmi2OK);
    inst
}

fn voltages(inst: &mut Fmu) -> [f64; 2] {
    let mut out = [0.0; 2];
    assert_eq!(inst.get_real(&vr::U, &mut out), fmi2OK);
    out
}

#[test]
fn the_committed_model_description_is_current() {
    let committed = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../modelDescription/generated/VoltageSource.xml"
    ));
    if let Err(e) = check_committed_xml(&INFO, committed) {
        panic!("{e}");
    }
}

#[test]
fn default_voltages_are_the_open_loop_check_at_any_step() {
    use std::f64::consts::PI;
    for h in [1e-3, 0.013, 0.1] {
        let mut inst = started(&[]);
        assert_eq!(voltages(&mut inst), [0.0, 0.0]);
        for n in 0..20 {
            assert_eq!(inst.do_step(n as f64 * h, h), fmi2OK);
            let t = (n + 1) as f64 * h;
            let u = voltages(&mut inst);
            assert!(
                (u[0] - 2.0 * (2.0 * PI * t).sin()).abs() < 1e-12,
                "{t} {u:?}"
            );
            assert!(
                (u[1] + 1.5 * (3.0 * PI * t).sin()).abs() < 1e-12,
                "{t} {u:?}"
            );
        }
    }
}

#[test]
fn parameters_shape_the_voltages_and_states_restore_them() {
    let mut inst = started(&[
        (vr::AMPLITUDE[0], 1.0),
        (vr::FREQUENCY[0], 0.25),
        (vr::PHASE[0], 0.5),
        (vr::OFFSET[1], 3.0),
        (vr::AMPLITUDE[1], 0.0),
    ]);
    assert_eq!(inst.do_step(0.0, 1.0), fmi2OK);
    let saved = inst
        .get_fmu_state(std::ptr::null_mut())
        .expect("a new FMU state");
    let at_one = voltages(&mut inst);
    assert!((at_one[0] - (0.5 * std::f64::consts::PI + 0.5).sin()).abs() < 1e-12);
    assert_eq!(at_one[1], 3.0);
    assert_eq!(inst.do_step(1.0, 1.0), fmi2OK);
    assert_ne!(voltages(&mut inst), at_one);
    assert_eq!(inst.set_fmu_state(saved), fmi2OK);
    assert_eq!(voltages(&mut inst), at_one);
    assert_eq!(inst.free_fmu_state(saved), fmi2OK);
}

#[test]
fn a_non_finite_parameter_is_refused() {
    let mut inst = Fmu::new(Logger::silent("source"), &INFO.guid(), None).expect("instance");
    assert_eq!(inst.setup_experiment(None, 0.0, None), fmi2OK);
    // The layer refuses any non-finite Real before the model sees it.
    for bad in [f64::NAN, f64::INFINITY] {
        assert_eq!(inst.set_real(&[vr::AMPLITUDE[0]], &[bad]), fmi2Error);
    }
}
