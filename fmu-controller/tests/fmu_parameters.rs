//! Parameters: every scheme equals the library's scheme at one sample, fine-grained choices override the
//! scheme, and invalid values fail initialization with the parameter named.

mod fmu_common;

use fmu_common::*;
use fmu_controller::{AdaptiveController, ControllerInputs, Scheme};

const TS: f64 = 2e-3;

/// Outputs of sample `k` after running samples `0..=k` in the FMU (h = Ts) and in `lib`.
fn sample_both(
    host: &mut Host,
    lib: &mut AdaptiveController,
    k_end: u64,
) -> ([f64; N_OUT], [f64; N_OUT]) {
    let mut want = [0.0; N_OUT];
    for k in 0..=k_end {
        let r = lib.config.trajectory.sample(k as f64 * TS);
        let q = measured(r.q, k);
        host.set_q(q);
        want = expected(&lib.sample(k, &ControllerInputs { q }));
        let t = host.fmu.time();
        assert_eq!(host.fmu.do_step(t, TS), OK);
    }
    (host.outputs(), want)
}

#[test]
fn every_scheme_equals_the_library_scheme() {
    for (n, s) in Scheme::ALL.iter().enumerate() {
        let mut host = Host::new();
        assert_eq!(host.set_integer("scheme", n as i32 + 1), OK);
        assert_eq!(host.init(0.0), OK);
        let mut lib = AdaptiveController::from_scheme_name(s.name()).expect("scheme");
        // Sample 350 (t = 0.7 s) lies in segment 1, where every feedforward and the estimator are active.
        let (got, want) = sample_both(&mut host, &mut lib, 350);
        assert_bits(s.name(), &got, &want);
    }
}

#[test]
fn fine_grained_parameters_override_the_scheme() {
    // modgeo_GMV with feedback = none is FF_modgeo; with feedforward = none and feedback = P it is P_only.
    for (feedforward, feedback, equivalent) in [
        (1, 2, "FF_modgeo"),
        (2, 3, "P_only"),
        (5, 5, "complete_GMV"),
    ] {
        let mut host = Host::new();
        assert_eq!(host.set_integer("feedforward", feedforward), OK);
        assert_eq!(host.set_integer("feedback", feedback), OK);
        assert_eq!(host.init(0.0), OK);
        let mut lib = AdaptiveController::from_scheme_name(equivalent).expect("scheme");
        let (got, want) = sample_both(&mut host, &mut lib, 350);
        assert_bits(equivalent, &got, &want);
    }
}

#[test]
fn invalid_parameters_fail_initialization_with_their_name() {
    let cases: [(&str, f64); 5] = [
        ("Ts", 0.0),
        ("lambda", 0.0),
        ("traj.T[2]", 0.0),
        ("trace_factor", 0.5),
        ("supply.p", 0.0),
    ];
    for (name, x) in cases {
        let mut host = Host::new();
        assert_eq!(
            host.set(name, x),
            OK,
            "{name} = {x} is inside the declared range"
        );
        assert_eq!(host.init(0.0), ERROR, "{name} = {x} accepted");
        let msg = host.last_message();
        assert!(msg.contains(name), "{name}: {msg}");
    }
}

#[test]
fn values_outside_the_declared_range_are_refused_when_set() {
    let mut host = Host::new();
    assert_eq!(
        host.set("mu[2]", -1.0),
        fmi2_export::fmi2_sys::fmi2Status::fmi2Discard
    );
    assert!(
        host.last_message().contains("mu[2]"),
        "{}",
        host.last_message()
    );
    assert_eq!(host.init(0.0), OK, "the refused value was not applied");
}

#[test]
fn learned_factor_safeguard_and_cycle_parameters_reach_the_controller() {
    let mut host = Host::new();
    // modgeo_GMV with aff.enabled = on: the learned factors on top of the paper's factors.
    assert_eq!(host.set_integer("aff.enabled", 3), OK);
    assert_eq!(host.set_integer("traj.cycles", 3), OK);
    assert_eq!(host.set_boolean("rgls.constant_trace", true), OK);
    assert_eq!(host.set_boolean("rgls.hold_b", true), OK);
    assert_eq!(host.set("aff.threshold", 0.5), OK);
    assert_eq!(host.set("aff.lambda", 0.99), OK);
    assert_eq!(host.set("aff.p0", 0.02), OK);
    assert_eq!(host.set("aff.gamma_min", 0.5), OK);
    assert_eq!(host.set("aff.gamma_max", 1.5), OK);
    assert_eq!(host.init(0.0), OK);
    let mut config = fmu_controller::ControllerConfig::for_scheme(Scheme::ModgeoGmv);
    config.trajectory.cycles = 3;
    config.aff = fmu_controller::AffConfig {
        enabled: true,
        threshold: 0.5,
        lambda: 0.99,
        p0: 0.02,
        gamma_min: 0.5,
        gamma_max: 1.5,
    };
    for j in &mut config.joints {
        j.rgls.constant_trace = true;
        j.rgls.hold_b = true;
    }
    assert_eq!(host.fmu.model().controller().config, config);
    let mut lib = AdaptiveController::new(config).expect("valid");
    // Into the second cycle (t = 3.3 s, segment 1 again).
    let (got, want) = sample_both(&mut host, &mut lib, 1650);
    assert_bits("modgeo_GMV + aff + safeguards, 3 cycles", &got, &want);
    assert_eq!(
        lib.state.last.phase,
        fmu_controller::trajectory::phase::SEGMENT_1
    );
    assert_ne!(lib.state.last.aff, [[1.0; 2]; 2]);

    // aff.enabled = off turns the learned factors off for an aff_* scheme.
    let mut host = Host::new();
    assert_eq!(host.set_integer("scheme", 12), OK);
    assert_eq!(host.set_integer("aff.enabled", 2), OK);
    assert_eq!(host.init(0.0), OK);
    let c = host.fmu.model().controller().config;
    assert!(!c.aff.enabled);
    assert_eq!(c.feedback, fmu_controller::FeedbackKind::GmvFrozen);
}

#[test]
fn invalid_learned_factor_parameters_are_named() {
    for (name, x) in [
        ("aff.gamma_min", 1.2),
        ("aff.gamma_max", 0.9),
        ("aff.p0", 0.0),
    ] {
        let mut host = Host::new();
        assert_eq!(
            host.set(name, x),
            OK,
            "{name} = {x} is inside the declared range"
        );
        assert_eq!(host.init(0.0), ERROR, "{name} = {x} accepted");
        let msg = host.last_message();
        assert!(msg.contains(name), "{name}: {msg}");
    }
    let mut host = Host::new();
    assert_eq!(
        host.set_integer("traj.cycles", 0),
        fmi2_export::fmi2_sys::fmi2Status::fmi2Discard
    );
}
