//! FMU state: get/set and serialize/deserialize restore the controller bit for bit, including the parameters
//! it was built from.

mod fmu_common;

use fmi2_export::snapshot;
use fmu_common::*;
use fmu_controller::fmu::INFO;
use fmu_controller::trajectory::QuinticTrajectory;

const TS: f64 = 2e-3;

/// Steps `n` samples of `TS/2` sub-steps from the current time, feeding a measured angle near the default
/// trajectory, and returns the outputs after every step.
fn run(host: &mut Host, n: u64) -> Vec<[f64; N_OUT]> {
    let traj = QuinticTrajectory::default();
    let mut rows = Vec::new();
    for _ in 0..2 * n {
        let t = host.fmu.time();
        let k = (t / TS).round() as u64;
        host.set_q(measured(traj.sample(k as f64 * TS).q, k));
        assert_eq!(host.fmu.do_step(t, TS / 2.0), OK, "step at {t}");
        rows.push(host.outputs());
    }
    rows
}

fn configured_host() -> Host {
    let mut host = Host::new();
    // Non-default parameters, so that a restore that fell back to the defaults would show; aff_GMV, so that the
    // state holds both the RGLS estimator and the learned factors.
    assert_eq!(host.set_integer("scheme", 13), OK);
    assert_eq!(host.set("aff.lambda", 0.99), OK);
    assert_eq!(host.set("mu[1]", 2.0), OK);
    assert_eq!(host.set("lambda", 0.98), OK);
    assert_eq!(host.set_boolean("comp_delay", true), OK);
    assert_eq!(host.init(0.0), OK);
    host
}

fn assert_same_rows(a: &[[f64; N_OUT]], b: &[[f64; N_OUT]]) {
    assert_eq!(a.len(), b.len());
    for (n, (x, y)) in a.iter().zip(b).enumerate() {
        assert_bits(&format!("row {n}"), x, y);
    }
}

#[test]
fn restore_mid_run_repeats_the_run_bit_for_bit() {
    let mut host = configured_host();
    run(&mut host, 300);
    let saved = host.fmu.snapshot().expect("get state");
    let first = run(&mut host, 300);
    assert_eq!(host.fmu.restore(&saved), OK);
    let second = run(&mut host, 300);
    assert_same_rows(&first, &second);
    // The estimates and the learned factors moved during the run, so the comparison is not between two idle
    // states (index 16 is est[1].b0, 27 aff[1].up, 28 aff[2].down).
    assert_eq!(OUTPUTS[16], "est[1].b0");
    assert_ne!(first[0][16], first[599][16]);
    assert_eq!(OUTPUTS[27], "aff[1].up");
    assert_ne!(first[0][27], first[599][27]);
    assert_ne!(first[0][28], first[599][28]);
}

#[test]
fn serialized_state_restores_into_another_instance() {
    let mut host = configured_host();
    run(&mut host, 250);
    let bytes = snapshot::serialize(&host.fmu.snapshot().expect("get state"), &INFO.guid());
    let first = run(&mut host, 250);

    // A second instance with other parameters and another history takes over from the bytes.
    let mut other = Host::new();
    assert_eq!(other.set_integer("scheme", 4), OK);
    assert_eq!(other.init(0.0), OK);
    run(&mut other, 10);
    let core = snapshot::deserialize(&bytes, &INFO.guid()).expect("deserialize");
    assert_eq!(other.fmu.restore(&core), OK);
    let second = run(&mut other, 250);
    assert_same_rows(&first, &second);
    assert_eq!(other.fmu.model().controller().config.joints[0].mu, 2.0);
    assert_eq!(other.fmu.model().controller().config.aff.lambda, 0.99);
    assert!(other.fmu.model().options().comp_delay);
}

#[test]
fn damaged_state_is_rejected() {
    let mut host = configured_host();
    run(&mut host, 20);
    let bytes = snapshot::serialize(&host.fmu.snapshot().expect("get state"), &INFO.guid());
    assert!(
        snapshot::deserialize::<fmu_controller::fmu::AdaptiveControllerFmu>(
            &bytes[..bytes.len() - 9],
            &INFO.guid()
        )
        .is_err()
    );
}
