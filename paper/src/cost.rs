//! The controller's cost per control sample, measured through the FMU (FMI calls included), to be
//! set beside the paper's DSP32 figures.

use std::sync::Arc;
use std::time::Instant;

use orchestrator::{LogLevel, Slave, SlaveError, StderrLog, Value};

use crate::error::PaperError;
use crate::models::Models;

/// [Z]: complete compensation on the DSP32, 5547 machine states [s].
pub const PAPER_COMPLETE_S: f64 = 0.23e-3;
/// [Z]: the whole adaptive scheme on the DSP32, 36900 machine states [s].
pub const PAPER_WHOLE_S: f64 = 1.48e-3;

/// Samples per run (one trajectory) in the measurement.
const RUNS_PER_REPETITION: u32 = 20;
const REPETITIONS: u32 = 5;

/// The measured cost of one scheme.
#[derive(Debug, Clone, PartialEq)]
pub struct Cost {
    /// Scheme name.
    pub scheme: String,
    /// Best mean time per sample over the repetitions [s].
    pub per_sample_s: f64,
    /// Samples per repetition.
    pub samples: u64,
    /// The 1-minute load average when the measurement ended (Linux `/proc/loadavg`).
    pub load_average: Option<f64>,
}

fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// Times, for each of `schemes`, one controller instance alone stepped through whole trajectories
/// with `h = Ts`: per sample `fmi2SetReal` of the two joint angles, `fmi2DoStep`, `fmi2GetReal` of
/// the two reference angles (the next measurement is the reference one sample late plus a small
/// ripple, so the feedback and the estimator do real work). Nothing is subtracted: the figure
/// includes the FMI call overhead. Best of five repetitions of 20 runs.
pub fn measure(models: &Models, schemes: &[&str]) -> Result<Vec<Cost>, PaperError> {
    schemes
        .iter()
        .map(|name| measure_one(models, name))
        .collect()
}

fn measure_one(models: &Models, name: &str) -> Result<Cost, PaperError> {
    let scheme = models.scheme(name)?;
    let ts = models.scenario.ts;
    let steps = (models.scenario.stop_time / ts).round() as u64;
    let context = format!("controller cost of {name}");
    let mut best = f64::INFINITY;
    for _ in 0..REPETITIONS {
        let mut elapsed = 0.0;
        for _ in 0..RUNS_PER_REPETITION {
            let mut slave = Slave::instantiate(
                &models.controller,
                "controller",
                Arc::new(StderrLog {
                    level: LogLevel::Error,
                }),
                false,
            )
            .map_err(|e| PaperError::slave(context.clone())(SlaveError::from(e)))?;
            elapsed += time_run(&mut slave, scheme.value, ts, steps)
                .map_err(PaperError::slave(context.clone()))?;
        }
        best = best.min(elapsed / f64::from(RUNS_PER_REPETITION) / steps as f64);
    }
    Ok(Cost {
        scheme: name.to_owned(),
        per_sample_s: best,
        samples: steps * u64::from(RUNS_PER_REPETITION),
        load_average: load_average(),
    })
}

/// Seconds spent in the sample loop of one run.
fn time_run(slave: &mut Slave, scheme: i32, ts: f64, steps: u64) -> Result<f64, SlaveError> {
    slave.setup_experiment(None, 0.0, Some(steps as f64 * ts))?;
    slave.set("scheme", &Value::Integer(scheme))?;
    slave.enter_initialization_mode()?;
    slave.exit_initialization_mode()?;
    let q = [
        slave.variable("joint[1].q")?.vr,
        slave.variable("joint[2].q")?.vr,
    ];
    let reference = [
        slave.variable("ref[1].q")?.vr,
        slave.variable("ref[2].q")?.vr,
    ];
    let mut desired = [0.0; 2];
    slave.get_real(&reference, &mut desired)?;
    let started = Instant::now();
    for k in 0..steps {
        let t = k as f64 * ts;
        let measured = [
            desired[0] + 1e-3 * (31.0 * t).sin(),
            desired[1] - 1e-3 * (17.0 * t).cos(),
        ];
        slave.set_real(&q, &measured)?;
        slave.do_step(t, ts)?;
        slave.get_real(&reference, &mut desired)?;
    }
    let elapsed = started.elapsed().as_secs_f64();
    slave.terminate()?;
    Ok(elapsed)
}

/// The schemes whose cost is reported: the paper's whole scheme, the complete compensation (with
/// and without feedback) and the geometric compensation alone.
pub const SCHEMES: [&str; 4] = ["modgeo_GMV", "FF_complete", "complete_GMV", "FF_geo"];
