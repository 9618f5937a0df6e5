//! `AdaptiveController::sample` must not touch the heap: it runs in the FMU's `doStep` at 500 Hz.
//!
//! `allocation_counter` installs a counting global allocator in this test binary and records the allocations
//! made by the current thread; the test harness's own threads do not disturb the count.

use allocation_counter::measure;
use fmu_controller::{AdaptiveController, ControllerConfig, ControllerInputs, Scheme};

#[test]
fn counter_sees_heap_allocations() {
    let probe = measure(|| drop(std::hint::black_box(vec![1u8; 64])));
    assert!(probe.count_total > 0);
}

#[test]
fn control_sample_allocates_nothing_in_any_scheme() {
    for scheme in Scheme::ALL {
        let mut ctl = AdaptiveController::from_scheme_name(scheme.name()).expect("known scheme");
        let run = measure(|| {
            // A full run of 2.6 s with a lagging, wobbling measurement so every branch (adaptation, factors,
            // saturation checks) is exercised.
            for k in 0..1300u64 {
                let t = k as f64 * ctl.config.ts;
                let r = ctl.config.trajectory.sample(t - 0.02);
                let inputs = ControllerInputs {
                    q: [
                        r.q[0] + 1e-3 * (31.0 * t).sin(),
                        r.q[1] - 1e-3 * (17.0 * t).cos(),
                    ],
                };
                std::hint::black_box(ctl.sample(k, std::hint::black_box(&inputs)));
            }
            // Saving and restoring the FMU state and resetting are plain copies too.
            let saved = ctl.state;
            ctl.reset();
            ctl.state = saved;
        });
        assert_eq!(run.count_total, 0, "{scheme} allocated in sample()");
    }
}

#[test]
fn control_sample_allocates_nothing_with_the_safeguards_and_repeated_cycles() {
    for scheme in [Scheme::AffGmv, Scheme::ModgeoGmv] {
        let mut config = ControllerConfig::for_scheme(scheme);
        config.trajectory.cycles = 2;
        config.aff.enabled = true;
        for j in &mut config.joints {
            j.rgls.constant_trace = true;
            j.rgls.hold_b = true;
        }
        let mut ctl = AdaptiveController::new(config).expect("valid configuration");
        let run = measure(|| {
            for k in 0..2600u64 {
                let t = k as f64 * ctl.config.ts;
                let r = ctl.config.trajectory.sample(t - 0.02);
                let inputs = ControllerInputs {
                    q: [r.q[0] + 2e-3 * (23.0 * t).sin(), r.q[1] - 1e-3],
                };
                std::hint::black_box(ctl.sample(k, std::hint::black_box(&inputs)));
            }
        });
        assert_eq!(run.count_total, 0, "{scheme} allocated in sample()");
        // The factors did learn, so the update path ran.
        assert_ne!(ctl.state.joints[0].factors.gamma, [1.0, 1.0]);
    }
}
