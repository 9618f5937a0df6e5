//! Time per control sample (both joints) of the controller variants, `cargo bench -p fmu-controller`.
//!
//! Plain `Instant` timing over whole 2.6 s runs (1300 samples) with a lagging measurement, so that the adaptive
//! loop does real work. Compare with \[Z\]: 0.23 ms (complete compensation) and 1.48 ms (whole scheme) per sample
//! on the DSP32.

use std::hint::black_box;
use std::time::Instant;

use fmu_controller::feedforward::{self, PRESSURE_RATE_STEP};
use fmu_controller::{AdaptiveController, ControllerInputs, QuinticTrajectory};
use robot_model::RobotParams;

const SAMPLES_PER_RUN: u64 = 1300;
const RUNS: u32 = 200;

fn measurements(ctl: &AdaptiveController) -> Vec<ControllerInputs> {
    (0..SAMPLES_PER_RUN)
        .map(|k| {
            let t = k as f64 * ctl.config.ts;
            let r = ctl.config.trajectory.sample(t - 0.02);
            ControllerInputs {
                q: [
                    r.q[0] + 1e-3 * (31.0 * t).sin(),
                    r.q[1] - 1e-3 * (17.0 * t).cos(),
                ],
            }
        })
        .collect()
}

/// Mean ns per `sample()` of scheme `name`, best of three repetitions.
fn bench_scheme(name: &str) -> Option<f64> {
    let mut ctl = AdaptiveController::from_scheme_name(name).ok()?;
    let inputs = measurements(&ctl);
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let start = Instant::now();
        for _ in 0..RUNS {
            ctl.reset();
            for (k, input) in (0u64..).zip(&inputs) {
                black_box(ctl.sample(black_box(k), black_box(input)));
            }
        }
        let ns = start.elapsed().as_nanos() as f64 / f64::from(RUNS) / SAMPLES_PER_RUN as f64;
        best = best.min(ns);
    }
    Some(best)
}

/// Mean ns per call of `f(t)` over the sample instants of one run, best of three repetitions.
fn bench_fn<T>(mut f: impl FnMut(f64) -> T) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let start = Instant::now();
        for _ in 0..RUNS {
            for k in 0..SAMPLES_PER_RUN {
                black_box(f(black_box(k as f64 * 2e-3)));
            }
        }
        let ns = start.elapsed().as_nanos() as f64 / f64::from(RUNS) / SAMPLES_PER_RUN as f64;
        best = best.min(ns);
    }
    best
}

fn main() {
    let params = RobotParams::default();
    let traj = QuinticTrajectory::default();
    let geo = bench_fn(|t| feedforward::geometric(&params, &traj.sample(t)));
    let complete =
        bench_fn(|t| feedforward::complete(&params, &traj, &traj.sample(t), t, PRESSURE_RATE_STEP));
    println!("feedforward only (reference + compensation, both joints):");
    println!("  geometric                 {geo:8.1} ns/sample");
    println!("  complete                  {complete:8.1} ns/sample");
    println!("controller sample() (reference + feedforward + feedback + saturation, both joints):");
    for name in [
        "FF_geo",
        "FF_complete",
        "modgeo_P",
        "modgeo_GMVfixed",
        "modgeo_GMV",
        "complete_GMV",
        "aff_GMVfixed",
        "aff_GMV",
    ] {
        match bench_scheme(name) {
            Some(ns) => println!("  {name:<25} {ns:8.1} ns/sample"),
            None => println!("  {name:<25} (scheme not constructible)"),
        }
    }
}
