//! The FMU samples at `t_k = t_start + k Ts` inside DoStep and equals `AdaptiveController::sample` bit for bit,
//! for communication steps of `Ts` and `Ts/4`; steps that would skip a sample are errors.

mod fmu_common;

use fmu_common::*;
use fmu_controller::{AdaptiveController, ControllerInputs, RefSample, Scheme};

const TS: f64 = 2e-3;

fn scheme_item(name: &str) -> i32 {
    Scheme::ALL
        .iter()
        .position(|s| s.name() == name)
        .expect("scheme") as i32
        + 1
}

/// Runs `samples` samples with `m` communication steps per sample, starting at `t0`, and checks every output
/// after every step against the library (the outputs of sample k are held for all m steps).
fn run_against_library(scheme: &str, m: u32, samples: u64, t0: f64) {
    let mut host = Host::new();
    assert_eq!(host.set_integer("scheme", scheme_item(scheme)), OK);
    assert_eq!(host.init(t0), OK);
    let mut lib = AdaptiveController::from_scheme_name(scheme).expect("scheme");
    let h = TS / f64::from(m);
    for k in 0..samples {
        let r = lib.config.trajectory.sample(k as f64 * TS);
        let q = measured(r.q, k);
        host.set_q(q);
        let want = expected(&lib.sample(k, &ControllerInputs { q }));
        for j in 0..m {
            let t = host.fmu.time();
            assert_eq!(host.fmu.do_step(t, h), OK, "{scheme}: step at {t}");
            assert_bits(
                &format!("{scheme}, sample {k}, sub-step {j}, m = {m}"),
                &host.outputs(),
                &want,
            );
            // Inputs set between samples must not matter: the next sample reads what is set at t_{k+1}.
            host.set_q([9.0, -9.0]);
        }
    }
    let t_end = host.fmu.time();
    let expected_end = t0 + samples as f64 * TS;
    // The steps are added up, as many masters do: a few ulps of the time per step.
    assert!(
        (t_end - expected_end).abs() < 1e-12 * expected_end.abs().max(1.0),
        "{t_end} vs {expected_end}"
    );
}

#[test]
fn step_equal_to_ts_matches_the_library() {
    for scheme in ["modgeo_GMV", "PID_only", "complete_GMV"] {
        run_against_library(scheme, 1, 700, 0.0);
    }
}

#[test]
fn step_dividing_ts_holds_between_samples_and_matches_the_library() {
    run_against_library("modgeo_GMV", 4, 400, 0.0);
    run_against_library("modgeo_general_GMV", 3, 200, 0.0);
}

#[test]
fn sample_grid_and_trajectory_clock_start_at_the_start_time() {
    run_against_library("modgeo_GMV", 2, 300, 1.5);
    // At an epoch-scale start, where 1e-9 relative is 1.7 s, a point between samples is not
    // taken for one.
    run_against_library("modgeo_GMV", 4, 20, 1.7e9);
}

#[test]
fn outputs_before_the_first_sample_are_idle() {
    let mut host = Host::new();
    assert_eq!(host.init(0.0), OK);
    let lib = AdaptiveController::from_scheme_name("modgeo_GMV").expect("scheme");
    let q0 = lib.config.trajectory.q_start;
    for i in 1..=2 {
        assert_eq!(host.get(&format!("valve[{i}].u")), 0.0);
        assert_eq!(host.get(&format!("ff[{i}].u")), 0.0);
        assert_eq!(host.get(&format!("fb[{i}].du")), 0.0);
        assert_eq!(host.get(&format!("error[{i}]")), 0.0);
        assert_eq!(host.get(&format!("factor[{i}]")), 1.0);
        assert_eq!(host.get(&format!("ref[{i}].q")), q0[i - 1]);
        assert_eq!(
            host.get(&format!("joint[{i}].q")),
            q0[i - 1],
            "input start value"
        );
        assert_eq!(
            host.get(&format!("est[{i}].b0")),
            lib.config.joints[i - 1].theta0[2]
        );
    }
}

fn expect_skip_error(steps: &[f64], failing: f64) {
    let mut host = Host::new();
    assert_eq!(host.init(0.0), OK);
    for &h in steps {
        let t = host.fmu.time();
        assert_eq!(host.fmu.do_step(t, h), OK, "step {h} from {t}");
    }
    let t = host.fmu.time();
    assert_eq!(
        host.fmu.do_step(t, failing),
        ERROR,
        "step {failing} from {t}"
    );
    let msg = host.last_message();
    assert!(
        msg.contains("skips the sample at t_k =") && msg.contains("use a step that divides Ts"),
        "{msg}"
    );
}

#[test]
fn steps_that_skip_a_sample_are_errors() {
    // Longer than Ts is accepted only as a whole number of samples from a sample instant.
    expect_skip_error(&[], 1.5 * TS);
    expect_skip_error(&[], 2.5 * TS);
    expect_skip_error(&[TS, TS], 3.5 * TS);
    expect_skip_error(&[TS / 2.0], 2.0 * TS);
    // From between two samples, a step that reaches past the next one.
    expect_skip_error(&[TS / 2.0], TS);
    // Reaching the next sample exactly from between samples is fine, and so is a step that changes size.
    let mut host = Host::new();
    assert_eq!(host.init(0.0), OK);
    for h in [TS / 4.0, 3.0 * TS / 4.0, TS, TS / 2.0, TS / 2.0] {
        let t = host.fmu.time();
        assert_eq!(host.fmu.do_step(t, h), OK, "step {h} from {t}");
    }
    // Samples 0, 1 and 2 were taken (at 0, 2 ms and 4 ms); the time is now 6 ms.
    assert_eq!(host.fmu.model().next_sample(), 3);
}

#[test]
fn computation_delay_shows_the_previous_command() {
    let mut host = Host::new();
    assert_eq!(host.set_boolean("comp_delay", true), OK);
    assert_eq!(host.init(0.0), OK);
    let mut lib = AdaptiveController::from_scheme_name("modgeo_GMV").expect("scheme");
    let mut previous: Option<[f64; N_OUT]> = None;
    for k in 0..400 {
        let r = lib.config.trajectory.sample(k as f64 * TS);
        let q = measured(r.q, k);
        host.set_q(q);
        let want = expected(&lib.sample(k, &ControllerInputs { q }));
        let t = host.fmu.time();
        assert_eq!(host.fmu.do_step(t, TS), OK);
        let got = host.outputs();
        // valve, ff, fb, factor (indices 0,1 and 8..14) lag by one sample; the rest is current.
        for n in 0..N_OUT {
            let command = n < 2 || (8..14).contains(&n);
            let w = match (command, previous) {
                (false, _) => want[n],
                (true, Some(p)) => p[n],
                (true, None) => {
                    if (12..14).contains(&n) {
                        1.0
                    } else {
                        0.0
                    }
                }
            };
            assert_eq!(got[n].to_bits(), w.to_bits(), "sample {k}: {}", OUTPUTS[n]);
        }
        previous = Some(want);
    }
}

fn set_external(host: &mut Host, r: &RefSample) {
    for i in 0..2 {
        assert_eq!(host.set(&format!("ref_in[{}].q", i + 1), r.q[i]), OK);
        assert_eq!(host.set(&format!("ref_in[{}].dq", i + 1), r.dq[i]), OK);
        assert_eq!(host.set(&format!("ref_in[{}].ddq", i + 1), r.ddq[i]), OK);
    }
}

#[test]
fn external_reference_equal_to_the_trajectory_reproduces_the_internal_run() {
    for scheme in ["modgeo_GMV", "complete_GMV"] {
        let mut host = Host::new();
        assert_eq!(host.set_integer("scheme", scheme_item(scheme)), OK);
        assert_eq!(host.set_boolean("reference.external", true), OK);
        assert_eq!(host.init(0.0), OK);
        let mut internal = AdaptiveController::from_scheme_name(scheme).expect("scheme");
        let mut local = internal.clone();
        for k in 0..800 {
            let r = internal.config.trajectory.sample(k as f64 * TS);
            let q = measured(r.q, k);
            host.set_q(q);
            set_external(&mut host, &r);
            let inputs = ControllerInputs { q };
            let from_trajectory = expected(&internal.sample(k, &inputs));
            let without_jerk = RefSample {
                dddq: [0.0; 2],
                ..r
            };
            let from_inputs = expected(&local.sample_with_reference(k, &inputs, &without_jerk));
            let t = host.fmu.time();
            assert_eq!(host.fmu.do_step(t, TS), OK);
            let got = host.outputs();
            assert_bits(&format!("{scheme} sample {k}"), &got, &from_inputs);
            if scheme == "modgeo_GMV" {
                // The modified feedforward needs only q_d, dq_d and the phase: identical to the internal run.
                assert_bits(&format!("{scheme} sample {k}"), &got, &from_trajectory);
            } else {
                // The complete compensation lacks the jerk term of dP_d/dt: close, not equal.
                for n in 0..2 {
                    let d = (got[n] - from_trajectory[n]).abs();
                    assert!(d < 0.5, "{scheme} sample {k}: {} off by {d} V", OUTPUTS[n]);
                }
            }
        }
    }
}

#[test]
fn external_reference_is_tracked() {
    let mut host = Host::new();
    assert_eq!(host.set_boolean("reference.external", true), OK);
    assert_eq!(host.init(0.0), OK);
    let r = RefSample {
        q: [0.1, 0.9],
        dq: [0.2, -0.3],
        ddq: [0.0; 2],
        ..RefSample::default()
    };
    set_external(&mut host, &r);
    host.set_q([0.05, 0.95]);
    assert_eq!(host.fmu.do_step(0.0, TS), OK);
    assert_eq!(host.get("ref[1].q"), 0.1);
    assert_eq!(host.get("ref[2].dq"), -0.3);
    assert_eq!(host.get("error[1]"), 0.1 - 0.05);
    assert_eq!(host.get("error[2]"), 0.9 - 0.95);
}

/// A step spanning more samples than one `fmi2DoStep` computes is refused at once, not computed
/// for days; the largest count that is computed still is.
#[test]
fn a_step_of_too_many_samples_is_refused_at_once() {
    let mut host = Host::new();
    assert_eq!(host.init(0.0), OK);
    let started = std::time::Instant::now();
    assert_eq!(host.fmu.do_step(0.0, 1e9), ERROR);
    assert!(started.elapsed().as_secs() < 1);
    let msg = host.last_message();
    assert!(
        msg.contains("spans 500000000000 samples") && msg.contains("more than the 1000000"),
        "{msg}"
    );
    // Short numbers in the message: 1e9 s, not a thousand digits.
    assert!(msg.contains("h = 1000000000 s"), "{msg}");
    let mut host = Host::new();
    assert_eq!(host.init(0.0), OK);
    let most = fmu_controller::fmu::MAX_SAMPLES_PER_STEP as f64 * TS;
    assert_eq!(host.fmu.do_step(0.0, TS), OK);
    assert_eq!(host.fmu.do_step(TS, most), OK, "{}", host.last_message());
}
