//! The co-simulation study of the split plant (`cargo xtask cosim`, docs/COSIM.md): the plant
//! split at its power bond into HydraulicDrive and Arm, run by every master scheme at several
//! communication steps, each run's error measured against the monolithic HydraulicRobot at a
//! tight integrator tolerance, next to its cost. Two benchmarks ([`Benchmark`]):
//!
//! - **open loop** (`systems/split.ssd` against `systems/openloop.ssd`): smooth valve voltages
//!   from a `VoltageSource`, nothing sampled, so the step is free to grow;
//! - **closed loop** (`systems/split_paper.ssd` against `systems/paper.ssd`): the paper's loop.
//!   Both systems share the controller and its sampling: it steps every 2 ms and its output is
//!   published at the end of its period (the tick executor's rule for a decimated component; the
//!   reference runs Jacobi at 2 ms, where the plant integrates each held sample exactly), and the
//!   sample instants are communication points of every scheme.
//!
//! So the only difference between a split run and its reference is the coupling of drive and arm.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use orchestrator::spec::{SystemSpec, Value};
use orchestrator::{
    Algorithm, Bond, CouplingOptions, CouplingReport, Extrapolation, IterationMethod,
    MemoryRecorder, RecordOptions, Simulation, SimulationConfig, StepControl, SystemBuilder,
};

use crate::PaperError;
use crate::plot::{Figure, Panel, Series};

/// The controller's sample period (s): every split run's communication grid divides it.
pub const SAMPLE: f64 = 0.002;
/// The integrator tolerance of every FMU in the study (plant, drive, arm), so that what is
/// measured is the coupling.
pub const RTOL: f64 = 1e-10;
/// The error the goal is stated at (rad).
pub const GOAL_ERROR: f64 = 1e-4;
/// A run whose angle error exceeds this (rad), or that fails, counts as unstable.
const UNSTABLE: f64 = 0.1;

/// What the study runs on and where it writes.
#[derive(Debug, Clone)]
pub struct CosimOptions {
    /// Where the packaged systems are (`target/fmu`).
    pub fmu_dir: PathBuf,
    /// Where COSIM.md and its figures go (`docs/`).
    pub docs: PathBuf,
    /// Where the per-run table goes (`out/cosim/`).
    pub out: PathBuf,
    /// Stop time (s); the paper's 2.6 s unless shortened.
    pub stop: f64,
    /// Worker threads.
    pub jobs: usize,
}

/// A master scheme of the study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scheme {
    /// The tick executor at a fixed step, inputs held.
    Fixed(Algorithm),
    /// The coupling loop at a fixed step with extrapolated inputs (derivatives handed to the
    /// FMUs, which interpolate).
    Extrapolated(Extrapolation),
    /// The coupling loop at a fixed step with quadratic extrapolation, each step iterated (up
    /// to [`ITERATIONS`] times, rolled back and refitted) until the end values settle.
    Iterated,
    /// The coupling loop with the error-controlled step (quadratic extrapolation, rollback) at
    /// a tolerance, on a grid of `step`.
    Controlled(f64),
    /// [`Scheme::Controlled`] with every step iterated as in [`Scheme::Iterated`], judged by
    /// the implicit step's error estimate.
    ControlledIterated(f64),
    /// [`Scheme::Iterated`] with the repetitions moved by Newton on the interface (a
    /// finite-difference Jacobian through rollback) instead of the fixed-point iteration.
    Newton,
    /// [`Scheme::ControlledIterated`] with Newton on the interface.
    ControlledNewton(f64),
}

/// The iterations of [`Scheme::Iterated`].
pub const ITERATIONS: u32 = 10;

impl Scheme {
    /// The family's label (one line per family in the figures).
    pub fn family(&self) -> String {
        match self {
            Scheme::Fixed(Algorithm::Jacobi) => "Jacobi, held".to_owned(),
            Scheme::Fixed(Algorithm::GaussSeidel) => "Gauss-Seidel, held".to_owned(),
            Scheme::Extrapolated(e) => format!("Jacobi, {} extrapolation", e.name()),
            Scheme::Iterated => format!("Jacobi, quadratic, iterated (up to {ITERATIONS})"),
            Scheme::Controlled(_) => "error-controlled (quadratic, rollback)".to_owned(),
            Scheme::ControlledIterated(_) => {
                format!("error-controlled (quadratic, iterated up to {ITERATIONS}, rollback)")
            }
            Scheme::Newton => format!("Jacobi, quadratic, Newton (up to {ITERATIONS})"),
            Scheme::ControlledNewton(_) => {
                format!("error-controlled (quadratic, Newton up to {ITERATIONS}, rollback)")
            }
        }
    }

    /// Whether the step is fixed.
    pub fn is_fixed(&self) -> bool {
        self.tolerance().is_none()
    }

    /// The tolerance of an error-controlled scheme.
    pub fn tolerance(&self) -> Option<f64> {
        match *self {
            Scheme::Controlled(tolerance)
            | Scheme::ControlledIterated(tolerance)
            | Scheme::ControlledNewton(tolerance) => Some(tolerance),
            _ => None,
        }
    }
}

/// One run of the study.
#[derive(Debug, Clone)]
pub struct Point {
    /// The scheme.
    pub scheme: Scheme,
    /// The fixed step, or the grid of the controlled one (s).
    pub step: f64,
    /// Completed without failing, with an angle error under 0.1 rad.
    pub stable: bool,
    /// What failed, if the run did.
    pub failure: Option<String>,
    /// Communication steps of the continuous subsystems.
    pub steps: u64,
    /// FMU calls of drive and arm (set, step, get, state saves and restores).
    pub calls: u64,
    /// Wall time of the run (s).
    pub wall: f64,
    /// Largest |q - q_ref| over both joints and every sample instant (rad).
    pub error_q: f64,
    /// Largest |dq - dq_ref| (rad/s).
    pub error_dq: f64,
    /// The coupling loop's own estimate: the largest extrapolation mismatch of the arm's angles
    /// (rad) and velocities (rad/s).
    pub believed_q: Option<f64>,
    /// See `believed_q`.
    pub believed_dq: Option<f64>,
    /// Energy residual summed over both joints' bonds (J), and the energy transferred (J).
    pub residual: Option<(f64, f64)>,
    /// Step sizes over time of the run (time, step), for the controlled runs.
    pub step_sizes: Vec<(f64, f64)>,
}

/// A benchmark of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Benchmark {
    /// `split.ssp` (voltage source, drive, arm) against `openloop.ssp` (source, plant).
    OpenLoop,
    /// `split_paper.ssp` (controller, drive, arm) against `paper.ssp` (controller, plant).
    ClosedLoop,
}

impl Benchmark {
    /// Both, in the order of COSIM.md.
    pub const ALL: [Self; 2] = [Self::OpenLoop, Self::ClosedLoop];

    /// Its title.
    pub fn title(self) -> &'static str {
        match self {
            Self::OpenLoop => "Open loop: smooth valve voltages (systems/split.ssd)",
            Self::ClosedLoop => "Closed loop: the paper's loop (systems/split_paper.ssd)",
        }
    }

    /// A short name for files.
    pub fn slug(self) -> &'static str {
        match self {
            Self::OpenLoop => "open",
            Self::ClosedLoop => "closed",
        }
    }

    /// The split system and its reference, in `dir` (`target/fmu`).
    pub fn systems(self, dir: &Path) -> (PathBuf, PathBuf) {
        match self {
            Self::OpenLoop => (dir.join("split.ssp"), dir.join("openloop.ssp")),
            Self::ClosedLoop => (dir.join("split_paper.ssp"), dir.join("paper.ssp")),
        }
    }

    /// The fixed steps tried.
    fn steps(self, quick: bool) -> Vec<f64> {
        match (self, quick) {
            (Self::OpenLoop, true) => vec![1e-2, 1e-3, 1e-4],
            (Self::OpenLoop, false) => vec![
                2e-2, 1e-2, 8e-3, 6.5e-3, 5e-3, 4e-3, 2.5e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4, 5e-5,
                2e-5, 1e-5,
            ],
            (Self::ClosedLoop, true) => vec![2e-3, 2e-4, 2e-5],
            (Self::ClosedLoop, false) => {
                vec![2e-3, 1e-3, 5e-4, 2.5e-4, 2e-4, 1e-4, 5e-5, 4e-5, 2e-5, 1e-5]
            }
        }
    }

    /// The longest step of the error-controlled master: the sample period with a controller,
    /// else 50 ms.
    fn max_step(self) -> f64 {
        match self {
            Self::OpenLoop => 0.05,
            Self::ClosedLoop => SAMPLE,
        }
    }
}

/// The reference: (q1, q2, dq1, dq2) by tick of the [`GRID`].
type Reference = std::collections::HashMap<u64, [f64; 4]>;

/// The grid every run's communication points lie on (s): the error-controlled runs' base step,
/// and a divisor of every fixed step.
pub const GRID: f64 = 1e-5;

fn tick_of(t: f64) -> u64 {
    (t / GRID).round() as u64
}

/// One row per recorded time: (time, q1, q2, dq1, dq2).
fn rows(recorder: &MemoryRecorder, names: &[[String; 2]; 2]) -> Vec<[f64; 5]> {
    let column = |name: &String| recorder.series(name).unwrap_or_default();
    let [q1, q2] = names[0].each_ref().map(column);
    let [dq1, dq2] = names[1].each_ref().map(column);
    recorder
        .times
        .iter()
        .enumerate()
        .map(|(i, &t)| [t, q1[i], q2[i], dq1[i], dq2[i]])
        .collect()
}

fn recorder(names: &[[String; 2]; 2]) -> MemoryRecorder {
    MemoryRecorder::new(RecordOptions {
        variables: names.iter().flatten().cloned().collect(),
        ..RecordOptions::default()
    })
}

fn orchestrator_error(context: &str, source: orchestrator::OrchestratorError) -> PaperError {
    PaperError::Orchestrator {
        context: context.to_owned(),
        source: Box::new(source),
    }
}

/// The monolithic reference of `benchmark`, every FMU at [`RTOL`]: the closed loop under Jacobi
/// at the sample period (exact for the held samples; compared at the sample instants); the open
/// loop on the [`GRID`] with the voltages extrapolated linearly and handed to the plant as
/// their mean over each 10 µs step (compared at every communication point of a run).
pub fn reference(benchmark: Benchmark, path: &Path, stop: f64) -> Result<Reference, PaperError> {
    let (spec, _archive) = orchestrator::ssp::read_system(path)?;
    let builder = SystemBuilder::from_spec(&spec).parameter("plant.solver.rtol", Value::Real(RTOL));
    let (step, coupling) = match benchmark {
        Benchmark::ClosedLoop => (SAMPLE, None),
        Benchmark::OpenLoop => (
            GRID,
            Some(CouplingOptions {
                extrapolation: Extrapolation::Linear,
                ..CouplingOptions::default()
            }),
        ),
    };
    let config = SimulationConfig {
        start_time: Some(0.0),
        stop_time: Some(stop),
        step_size: Some(step),
        algorithm: Algorithm::Jacobi,
        ..SimulationConfig::default()
    };
    let names = ["q", "dq"].map(|v| ["1", "2"].map(|j| format!("plant.joint[{j}].{v}")));
    let context = format!("reference of the {}", benchmark.slug());
    let system = builder
        .build()
        .map_err(|e| orchestrator_error(&context, e.into()))?;
    let mut simulation =
        Simulation::new(system, &config).map_err(|e| orchestrator_error(&context, e))?;
    if let Some(options) = coupling {
        simulation
            .set_coupling(options)
            .map_err(|e| orchestrator_error(&context, e))?;
    }
    let mut recorder = recorder(&names);
    simulation
        .run(&mut recorder)
        .map_err(|e| orchestrator_error(&context, e))?;
    Ok(rows(&recorder, &names)
        .into_iter()
        .map(|[t, q1, q2, dq1, dq2]| (tick_of(t), [q1, q2, dq1, dq2]))
        .collect())
}

/// The runs of `benchmark`: every fixed scheme at every step, the controlled one at every
/// tolerance.
pub fn plan(benchmark: Benchmark, quick: bool) -> Vec<(Scheme, f64)> {
    let tolerances: &[f64] = if quick {
        &[1e-3, 1e-5]
    } else {
        &[1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6]
    };
    let steps = benchmark.steps(quick);
    let mut plan = Vec::new();
    for scheme in [
        Scheme::Fixed(Algorithm::Jacobi),
        Scheme::Fixed(Algorithm::GaussSeidel),
        Scheme::Extrapolated(Extrapolation::Linear),
        Scheme::Extrapolated(Extrapolation::Quadratic),
        Scheme::Iterated,
        Scheme::Newton,
    ] {
        // Iterating pays off at long steps only; at short ones it is the quadratic scheme
        // with an FMU state saved per step.
        let shortest = if matches!(scheme, Scheme::Iterated | Scheme::Newton) {
            2e-4
        } else {
            0.0
        };
        plan.extend(
            steps
                .iter()
                .filter(|&&h| h >= shortest)
                .map(|&h| (scheme, h)),
        );
    }
    plan.extend(
        tolerances
            .iter()
            .map(|&tol| (Scheme::Controlled(tol), GRID)),
    );
    plan.extend(
        tolerances
            .iter()
            .map(|&tol| (Scheme::ControlledIterated(tol), GRID)),
    );
    plan.extend(
        tolerances
            .iter()
            .map(|&tol| (Scheme::ControlledNewton(tol), GRID)),
    );
    plan
}

fn bonds() -> Vec<Bond> {
    ["1", "2"]
        .map(|j| Bond {
            effort: format!("drive.joint[{j}].tau"),
            flow: format!("arm.joint[{j}].dq"),
        })
        .to_vec()
}

/// One run of the split system of `benchmark`.
pub fn run_one(
    benchmark: Benchmark,
    spec: &SystemSpec,
    scheme: Scheme,
    step: f64,
    stop: f64,
    reference: &Reference,
) -> Point {
    let mut point = Point {
        scheme,
        step,
        stable: false,
        failure: None,
        steps: 0,
        calls: 0,
        wall: 0.0,
        error_q: f64::INFINITY,
        error_dq: f64::INFINITY,
        believed_q: None,
        believed_dq: None,
        residual: None,
        step_sizes: Vec::new(),
    };
    let names = ["q", "dq"].map(|v| ["1", "2"].map(|j| format!("arm.joint[{j}].{v}")));
    let started = Instant::now();
    let outcome = simulate(benchmark, spec, scheme, step, stop, &names);
    point.wall = started.elapsed().as_secs_f64();
    let (recorder, report) = match outcome {
        Ok(done) => done,
        Err(message) => {
            point.failure = Some(message);
            return point;
        }
    };
    let (mut error_q, mut error_dq, mut compared) = (0.0_f64, 0.0_f64, 0usize);
    let worse = |e: f64, d: f64| {
        if d.is_nan() {
            f64::INFINITY
        } else {
            e.max(d.abs())
        }
    };
    for row in rows(&recorder, &names) {
        let Some(expected) = reference.get(&tick_of(row[0])) else {
            continue;
        };
        compared += 1;
        for j in 0..2 {
            error_q = worse(error_q, row[1 + j] - expected[j]);
            error_dq = worse(error_dq, row[3 + j] - expected[2 + j]);
        }
    }
    let samples = match benchmark {
        Benchmark::ClosedLoop => (stop / SAMPLE).round() as usize + 1,
        Benchmark::OpenLoop => recorder.times.len(),
    };
    if compared < samples {
        point.failure = Some(format!(
            "{compared} points compared with the reference, {samples} expected"
        ));
        return point;
    }
    point.error_q = error_q;
    point.error_dq = error_dq;
    point.stable = error_q < UNSTABLE;
    let continuous_ticks = (stop / step).round() as u64;
    match report {
        Some(report) => {
            point.steps = report.steps;
            // A controller's own calls are counted apart: they are the same in every run.
            point.calls = match benchmark {
                Benchmark::ClosedLoop => report.calls - controller_calls(stop),
                Benchmark::OpenLoop => report.calls,
            };
            let largest = |suffix: &str| {
                report
                    .outputs
                    .iter()
                    .filter(|o| o.name.starts_with("arm.") && o.name.ends_with(suffix))
                    .map(|o| o.max_mismatch)
                    .fold(0.0, f64::max)
            };
            point.believed_q = Some(largest(".q"));
            point.believed_dq = Some(largest(".dq"));
            point.residual = Some(
                report
                    .bonds
                    .iter()
                    .fold((0.0, 0.0), |(r, e), b| (r + b.residual, e + b.transferred)),
            );
            if !scheme.is_fixed() {
                point.step_sizes = recorder
                    .times
                    .windows(2)
                    .map(|w| (w[0], w[1] - w[0]))
                    .collect();
            }
        }
        None => {
            point.steps = continuous_ticks;
            // The tick executor makes, per step, one set, one step and one get on each of
            // drive and arm.
            point.calls = 6 * continuous_ticks;
        }
    }
    point
}

/// The controller's calls in a coupling loop's count: one set, one step and one get per sample.
fn controller_calls(stop: f64) -> u64 {
    3 * (stop / SAMPLE).round() as u64
}

fn simulate(
    benchmark: Benchmark,
    spec: &SystemSpec,
    scheme: Scheme,
    step: f64,
    stop: f64,
    names: &[[String; 2]; 2],
) -> Result<(MemoryRecorder, Option<CouplingReport>), String> {
    let mut spec = spec.clone();
    if benchmark == Benchmark::ClosedLoop {
        let decimation = (SAMPLE / step).round() as u32;
        for component in &mut spec.components {
            if component.name == "controller" {
                component.decimation = decimation;
            }
        }
    }
    spec.coupling = None;
    let mut builder = SystemBuilder::from_spec(&spec);
    for name in ["drive", "arm"] {
        builder = builder.parameter(&format!("{name}.solver.rtol"), Value::Real(RTOL));
    }
    let algorithm = match scheme {
        Scheme::Fixed(algorithm) => algorithm,
        _ => Algorithm::Jacobi,
    };
    let config = SimulationConfig {
        start_time: Some(0.0),
        stop_time: Some(stop),
        step_size: Some(step),
        algorithm,
        ..SimulationConfig::default()
    };
    let method = if matches!(scheme, Scheme::Newton | Scheme::ControlledNewton(_)) {
        IterationMethod::Newton
    } else {
        IterationMethod::FixedPoint
    };
    let coupling = match scheme {
        Scheme::Fixed(_) => None,
        Scheme::Extrapolated(extrapolation) => Some(CouplingOptions {
            extrapolation,
            bonds: bonds(),
            ..CouplingOptions::default()
        }),
        Scheme::Iterated | Scheme::Newton => Some(CouplingOptions {
            extrapolation: Extrapolation::Quadratic,
            iterations: ITERATIONS,
            iterate_by: method,
            bonds: bonds(),
            ..CouplingOptions::default()
        }),
        Scheme::Controlled(tolerance)
        | Scheme::ControlledIterated(tolerance)
        | Scheme::ControlledNewton(tolerance) => Some(CouplingOptions {
            extrapolation: Extrapolation::Quadratic,
            step_control: Some(StepControl {
                tolerance,
                max_step: benchmark.max_step(),
                rollback: true,
            }),
            iterations: if matches!(scheme, Scheme::Controlled(_)) {
                0
            } else {
                ITERATIONS
            },
            iterate_by: method,
            bonds: bonds(),
            ..CouplingOptions::default()
        }),
    };
    let system = builder.build().map_err(|e| e.to_string())?;
    let mut simulation = Simulation::new(system, &config).map_err(|e| e.to_string())?;
    if let Some(options) = coupling {
        simulation
            .set_coupling(options)
            .map_err(|e| e.to_string())?;
    }
    let mut recorder = recorder(names);
    simulation.run(&mut recorder).map_err(|e| e.to_string())?;
    Ok((recorder, simulation.coupling_report()))
}

/// Runs `plan` of `benchmark` on `jobs` threads; the points come back in plan order.
pub fn run_all(
    options: &CosimOptions,
    benchmark: Benchmark,
    plan: &[(Scheme, f64)],
    progress: &(dyn Fn(&Point) + Sync),
) -> Result<Vec<Point>, PaperError> {
    let (split, reference_path) = benchmark.systems(&options.fmu_dir);
    let reference = reference(benchmark, &reference_path, options.stop)?;
    let (spec, _archive) = orchestrator::ssp::read_system(&split)?;
    let next = Mutex::new(0usize);
    let points: Mutex<Vec<Option<Point>>> = Mutex::new(vec![None; plan.len()]);
    std::thread::scope(|scope| {
        for _ in 0..options.jobs.max(1) {
            scope.spawn(|| {
                loop {
                    let i = {
                        let mut next = next.lock().unwrap_or_else(|e| e.into_inner());
                        let i = *next;
                        *next += 1;
                        i
                    };
                    let Some(&(scheme, step)) = plan.get(i) else {
                        return;
                    };
                    let point = run_one(benchmark, &spec, scheme, step, options.stop, &reference);
                    progress(&point);
                    points.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(point);
                }
            });
        }
    });
    Ok(points
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .flatten()
        .collect())
}

/// The goal of issue 19, as found: the controlled run with the fewest steps reaching
/// [`GOAL_ERROR`], the fixed-step run likewise (of all, and of those with held inputs), and the
/// ratio to the first.
#[derive(Debug, Clone)]
pub struct Verdict {
    /// Index into the points of the best controlled run (fewest steps) meeting the error.
    pub controlled: Option<usize>,
    /// Likewise for every fixed-step scheme.
    pub fixed: Option<usize>,
    /// Likewise for the explicit fixed-step schemes (held or extrapolated, not iterated).
    pub explicit: Option<usize>,
    /// Likewise for the fixed-step schemes with held inputs (Jacobi, Gauss-Seidel).
    pub held: Option<usize>,
    /// fixed steps / controlled steps.
    pub ratio: Option<f64>,
}

/// See [`Verdict`].
pub fn verdict(points: &[Point]) -> Verdict {
    let best = |keep: &dyn Fn(&Scheme) -> bool| {
        points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.stable && keep(&p.scheme) && p.error_q <= GOAL_ERROR)
            .min_by_key(|(_, p)| p.steps)
            .map(|(i, _)| i)
    };
    let controlled = best(&|s| !s.is_fixed());
    let fixed = best(&|s| s.is_fixed());
    let explicit = best(&|s| matches!(s, Scheme::Fixed(_) | Scheme::Extrapolated(_)));
    let held = best(&|s| matches!(s, Scheme::Fixed(_)));
    let ratio = match (controlled, fixed) {
        (Some(c), Some(f)) => Some(points[f].steps as f64 / points[c].steps.max(1) as f64),
        _ => None,
    };
    Verdict {
        controlled,
        fixed,
        explicit,
        held,
        ratio,
    }
}

/// The largest stable step of each fixed-step family.
pub fn largest_stable(points: &[Point]) -> Vec<(String, Option<f64>)> {
    let mut families: Vec<String> = Vec::new();
    for p in points.iter().filter(|p| p.scheme.is_fixed()) {
        if !families.contains(&p.scheme.family()) {
            families.push(p.scheme.family());
        }
    }
    families
        .into_iter()
        .map(|family| {
            let step = points
                .iter()
                .filter(|p| p.scheme.family() == family && p.stable)
                .map(|p| p.step)
                .fold(None, |best: Option<f64>, h| {
                    Some(best.map_or(h, |b| b.max(h)))
                });
            (family, step)
        })
        .collect()
}

fn sci(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.2e}")
    } else {
        "-".to_owned()
    }
}

/// One benchmark's results for COSIM.md.
#[derive(Debug, Clone)]
pub struct Section {
    /// Which.
    pub benchmark: Benchmark,
    /// Its runs, in plan order.
    pub points: Vec<Point>,
    /// Its figures' file names (in `figures/`).
    pub figures: Vec<String>,
}

/// docs/COSIM.md: the benchmark, the physics of the bond, per benchmark the results table, the
/// largest stable steps, the goal and the figures.
pub fn markdown(sections: &[Section], stop: f64) -> String {
    let mut md = String::new();
    md.push_str(include_str!("cosim_intro.md"));
    md.push_str(&format!(
        "\n## How the runs are measured\n\nEvery run goes from 0 to {stop} s. Error: the largest \
         deviation of the arm's joint angles (rad) and velocities (rad/s) from the monolithic \
         HydraulicRobot, at every 2 ms sample instant (closed loop) or every communication point \
         (open loop); every FMU integrates at rtol {RTOL:e}, so the error is the coupling's. \
         Steps: communication steps of drive and arm. FMU calls: those on drive and arm (sets, \
         steps, gets, input derivatives, state saves and restores). Wall: the run's wall time on \
         the machine that generated this page (2 cores, two runs at a time), so only its ratios \
         mean anything. Believed: the largest extrapolation mismatch of the arm's angles that the \
         master measured, its own estimate of the coupling error. Energy residual: both joints' \
         bonds, against the energy transferred. A run that failed, or whose angle error exceeded \
         {UNSTABLE} rad, is unstable.\n"
    ));
    for section in sections {
        let points = &section.points;
        md.push_str(&format!("\n## {}\n\n", section.benchmark.title()));
        md.push_str("| scheme | step / grid (s) | tolerance | steps | FMU calls | wall (s) | max abs q error (rad) | max abs dq error (rad/s) | believed q (rad) | energy residual (J) | |\n");
        md.push_str("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|\n");
        for p in points {
            let tolerance = p
                .scheme
                .tolerance()
                .map_or("-".to_owned(), |tol| format!("{tol:e}"));
            let residual = p
                .residual
                .map_or("-".to_owned(), |(r, e)| format!("{} of {}", sci(r), sci(e)));
            let status = match (&p.failure, p.stable) {
                (Some(f), _) => format!(
                    "failed: {}",
                    f.lines().next().unwrap_or("").replace('|', "/")
                ),
                (None, false) => "unstable".to_owned(),
                (None, true) => String::new(),
            };
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} | {:.3} | {} | {} | {} | {} | {} |\n",
                p.scheme.family(),
                p.step,
                tolerance,
                p.steps,
                p.calls,
                p.wall,
                sci(p.error_q),
                sci(p.error_dq),
                p.believed_q.map_or("-".to_owned(), sci),
                residual,
                status
            ));
        }
        md.push_str("\n**Largest stable fixed step**\n\n| scheme | largest stable step tried (s) |\n|---|---:|\n");
        for (family, step) in largest_stable(points) {
            md.push_str(&format!(
                "| {family} | {} |\n",
                step.map_or("none of those tried".to_owned(), |h| h.to_string())
            ));
        }
        md.push_str(&format!(
            "\n**The goal: {GOAL_ERROR:e} rad with 5x fewer steps**\n\n"
        ));
        md.push_str(&goal_text(points));
        md.push('\n');
        for figure in &section.figures {
            md.push_str(&format!("![{figure}](figures/{figure})\n\n"));
        }
    }
    md.push_str("Generated by `cargo xtask cosim`.\n");
    md
}

/// The goal's sentence: against the best fixed-step scheme of all, and against the best with
/// held inputs (the classic masters).
fn goal_text(points: &[Point]) -> String {
    let v = verdict(points);
    let Some(c) = v.controlled.map(|i| &points[i]) else {
        return format!("No error-controlled run reached {GOAL_ERROR:e} rad.\n");
    };
    let tolerance = c
        .scheme
        .tolerance()
        .map_or(String::new(), |t| format!("{t:e}"));
    let mut text = format!(
        "The error-controlled master reaches {} rad (tolerance {tolerance}) in {} communication \
         steps.",
        sci(c.error_q),
        c.steps
    );
    let compare = |label: &str, f: Option<usize>| match f.map(|i| &points[i]) {
        Some(f) => {
            let ratio = f.steps as f64 / c.steps.max(1) as f64;
            format!(
                " The cheapest {label} reaching {GOAL_ERROR:e} rad is {} at {} s with {} steps \
                 ({} rad): **{ratio:.1}x** as many ({}).",
                f.scheme.family(),
                f.step,
                f.steps,
                sci(f.error_q),
                if ratio >= 5.0 {
                    "goal met"
                } else {
                    "goal not met"
                }
            )
        }
        None => format!(" No {label} reached {GOAL_ERROR:e} rad."),
    };
    text += &compare("fixed-step scheme of all", v.fixed);
    text += &compare("explicit fixed-step scheme (not iterated)", v.explicit);
    text += &compare("fixed-step scheme with held inputs", v.held);
    text.push('\n');
    text
}

/// The per-run table of one benchmark, for the terminal.
pub fn timings(points: &[Point]) -> String {
    let mut md = String::from(
        "| scheme | step (s) | tolerance | steps | FMU calls | wall (s) | max abs q error (rad) |\n|---|---|---|---:|---:|---:|---:|\n",
    );
    for p in points {
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.3} | {} |\n",
            p.scheme.family(),
            p.step,
            p.scheme
                .tolerance()
                .map_or("-".to_owned(), |t| format!("{t:e}")),
            p.steps,
            p.calls,
            p.wall,
            sci(p.error_q)
        ));
    }
    md
}

/// The figures: error against steps, calls and wall time per family, the believed estimate
/// against the true error, and the step sizes of one controlled run. Returns the file names.
pub fn figures(
    benchmark: Benchmark,
    points: &[Point],
    dir: &Path,
) -> Result<Vec<String>, PaperError> {
    std::fs::create_dir_all(dir).map_err(|source| PaperError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut families: Vec<String> = Vec::new();
    for p in points {
        if !families.contains(&p.scheme.family()) {
            families.push(p.scheme.family());
        }
    }
    let log = |x: f64| x.max(1e-12).log10();
    let by_family = |cost: &dyn Fn(&Point) -> f64| -> Vec<Series> {
        families
            .iter()
            .map(|family| {
                let mut members: Vec<&Point> = points
                    .iter()
                    .filter(|p| &p.scheme.family() == family && p.stable)
                    .collect();
                members.sort_by(|a, b| cost(a).total_cmp(&cost(b)));
                let x: Vec<f64> = members.iter().map(|p| log(cost(p))).collect();
                let y: Vec<f64> = members.iter().map(|p| log(p.error_q)).collect();
                Series::with_points(family.clone(), &x, &y)
            })
            .collect()
    };
    let error_label = "log10 max abs q error (rad)";
    let cost_figure = Figure {
        title: format!("{}: coupling error against cost", benchmark.title()),
        cols: 3,
        panels: vec![
            Panel::new(
                "Error against communication steps",
                "log10 communication steps",
                error_label,
                by_family(&|p| p.steps as f64),
            ),
            Panel::new(
                "Error against FMU calls",
                "log10 FMU calls (drive and arm)",
                error_label,
                by_family(&|p| p.calls as f64),
            ),
            Panel::new(
                "Error against wall time",
                "log10 wall time (s)",
                error_label,
                by_family(&|p| p.wall),
            ),
        ],
    };
    let controlled: Vec<&Point> = points
        .iter()
        .filter(|p| !p.scheme.is_fixed() && p.stable)
        .collect();
    let believed_x: Vec<f64> = controlled
        .iter()
        .map(|p| log(p.believed_q.unwrap_or(0.0)))
        .collect();
    let true_y: Vec<f64> = controlled.iter().map(|p| log(p.error_q)).collect();
    let span = believed_x
        .iter()
        .chain(&true_y)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    let mut estimate_series = vec![Series::with_points(
        "error-controlled runs",
        &believed_x,
        &true_y,
    )];
    if span.0.is_finite() {
        estimate_series.push(Series::reference(
            "true = believed",
            &[span.0, span.1],
            &[span.0, span.1],
        ));
    }
    // The controlled run that met the goal with the fewest steps, else the tightest one.
    let v = verdict(points);
    let shown = v
        .controlled
        .map(|i| &points[i])
        .or_else(|| controlled.last().copied());
    let mut step_series = Vec::new();
    if let Some(run) = shown {
        let t: Vec<f64> = run.step_sizes.iter().map(|(t, _)| *t).collect();
        let h: Vec<f64> = run.step_sizes.iter().map(|(_, h)| h * 1e3).collect();
        let label = run.scheme.tolerance().map_or(String::new(), |tol| {
            format!("{}, tolerance {tol:e}", run.scheme.family())
        });
        step_series.push(Series::new(label, &t, &h));
    }
    let estimate_figure = Figure {
        title: format!(
            "{}: what the error-controlled master believed, and its steps",
            benchmark.title()
        ),
        cols: 2,
        panels: vec![
            Panel::new(
                "True angle error against the master's estimate",
                "log10 largest extrapolation mismatch of q (rad)",
                error_label,
                estimate_series,
            ),
            Panel::new(
                "Communication step over the run",
                "t (s)",
                "step (ms)",
                step_series,
            ),
        ],
    };
    let files = [
        format!("cosim_{}_cost.png", benchmark.slug()),
        format!("cosim_{}_estimate.png", benchmark.slug()),
    ];
    cost_figure.save_png(&dir.join(&files[0]))?;
    estimate_figure.save_png(&dir.join(&files[1]))?;
    Ok(files.to_vec())
}
