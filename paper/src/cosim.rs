//! The co-simulation study of the split plant (`cargo xtask cosim`, docs/COSIM.md): the paper's
//! closed loop with the plant split at its power bond into HydraulicDrive and Arm
//! (`systems/split_paper.ssd`), run by every master scheme at several communication steps, each
//! run's error measured against the monolithic HydraulicRobot (`systems/paper.ssd`) at a tight
//! integrator tolerance, next to its cost.
//!
//! Both systems share the controller and its sampling: it steps every 2 ms and its output is
//! published at the end of its period (the tick executor's rule for a decimated component; the
//! reference runs Jacobi at 2 ms, where the plant integrates each held sample exactly). So the
//! only difference between a split run and the reference is the coupling of drive and arm.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use orchestrator::spec::{SystemSpec, Value};
use orchestrator::{
    Algorithm, Bond, CouplingOptions, CouplingReport, Extrapolation, MemoryRecorder, RecordOptions,
    Simulation, SimulationConfig, StepControl, SystemBuilder,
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
    /// `target/fmu/split_paper.ssp`.
    pub split: PathBuf,
    /// `target/fmu/paper.ssp`.
    pub reference: PathBuf,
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
    /// The coupling loop with the error-controlled step (quadratic extrapolation, rollback) at
    /// a tolerance, on a grid of `step`.
    Controlled(f64),
}

impl Scheme {
    /// The family's label (one line per family in the figures).
    pub fn family(&self) -> String {
        match self {
            Scheme::Fixed(Algorithm::Jacobi) => "Jacobi, held".to_owned(),
            Scheme::Fixed(Algorithm::GaussSeidel) => "Gauss-Seidel, held".to_owned(),
            Scheme::Extrapolated(e) => format!("Jacobi, {} extrapolation", e.name()),
            Scheme::Controlled(_) => "error-controlled (quadratic, rollback)".to_owned(),
        }
    }

    /// Whether the step is fixed.
    pub fn is_fixed(&self) -> bool {
        !matches!(self, Scheme::Controlled(_))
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

/// The reference trajectory at the sample instants: (time, q1, q2, dq1, dq2).
type Trajectory = Vec<[f64; 5]>;

fn orchestrator_error(context: &str, source: orchestrator::OrchestratorError) -> PaperError {
    PaperError::Orchestrator {
        context: context.to_owned(),
        source: Box::new(source),
    }
}

/// The monolithic reference: the paper's loop under Jacobi at the sample period.
pub fn reference(path: &Path, stop: f64) -> Result<Trajectory, PaperError> {
    let (spec, _archive) = orchestrator::ssp::read_system(path)?;
    let builder = SystemBuilder::from_spec(&spec).parameter("plant.solver.rtol", Value::Real(RTOL));
    let config = SimulationConfig {
        start_time: Some(0.0),
        stop_time: Some(stop),
        step_size: Some(SAMPLE),
        algorithm: Algorithm::Jacobi,
        ..SimulationConfig::default()
    };
    let names = ["q", "dq"].map(|v| ["1", "2"].map(|j| format!("plant.joint[{j}].{v}")));
    let system = builder
        .build()
        .map_err(|e| orchestrator_error("reference", e.into()))?;
    let mut recorder = recorder(&names);
    let mut simulation =
        Simulation::new(system, &config).map_err(|e| orchestrator_error("reference", e))?;
    simulation
        .run(&mut recorder)
        .map_err(|e| orchestrator_error("reference", e))?;
    Ok(trajectory(&recorder, &names))
}

fn recorder(names: &[[String; 2]; 2]) -> MemoryRecorder {
    MemoryRecorder::new(RecordOptions {
        variables: names.iter().flatten().cloned().collect(),
        ..RecordOptions::default()
    })
}

/// The recorded rows at the sample instants.
fn trajectory(recorder: &MemoryRecorder, names: &[[String; 2]; 2]) -> Trajectory {
    let column = |name: &String| recorder.series(name).unwrap_or_default();
    let [q1, q2] = names[0].each_ref().map(column);
    let [dq1, dq2] = names[1].each_ref().map(column);
    recorder
        .times
        .iter()
        .enumerate()
        .filter(|(_, t)| ((*t / SAMPLE) - (*t / SAMPLE).round()).abs() < 1e-6)
        .map(|(i, &t)| [t, q1[i], q2[i], dq1[i], dq2[i]])
        .collect()
}

/// The runs of the study: every fixed scheme at every step, the controlled one at every
/// tolerance.
pub fn plan(quick: bool) -> Vec<(Scheme, f64)> {
    let steps: &[f64] = if quick {
        &[2e-3, 2e-4, 2e-5]
    } else {
        &[2e-3, 1e-3, 5e-4, 2.5e-4, 2e-4, 1e-4, 5e-5, 4e-5, 2e-5, 1e-5]
    };
    let tolerances: &[f64] = if quick {
        &[1e-3, 1e-5]
    } else {
        &[1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6]
    };
    let mut plan = Vec::new();
    for scheme in [
        Scheme::Fixed(Algorithm::Jacobi),
        Scheme::Fixed(Algorithm::GaussSeidel),
        Scheme::Extrapolated(Extrapolation::Linear),
        Scheme::Extrapolated(Extrapolation::Quadratic),
    ] {
        plan.extend(steps.iter().map(|&h| (scheme, h)));
    }
    plan.extend(
        tolerances
            .iter()
            .map(|&tol| (Scheme::Controlled(tol), 1e-5)),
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

/// One run of the split system.
pub fn run_one(
    spec: &SystemSpec,
    scheme: Scheme,
    step: f64,
    stop: f64,
    reference: &Trajectory,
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
    let outcome = simulate(spec, scheme, step, stop, &names);
    point.wall = started.elapsed().as_secs_f64();
    let (recorder, report) = match outcome {
        Ok(done) => done,
        Err(message) => {
            point.failure = Some(message);
            return point;
        }
    };
    let run = trajectory(&recorder, &names);
    let (mut error_q, mut error_dq) = (0.0_f64, 0.0_f64);
    for (row, reference) in run.iter().zip(reference) {
        for j in 0..2 {
            let (dq, ddq) = (row[1 + j] - reference[1 + j], row[3 + j] - reference[3 + j]);
            error_q = if dq.is_nan() {
                f64::INFINITY
            } else {
                error_q.max(dq.abs())
            };
            error_dq = if ddq.is_nan() {
                f64::INFINITY
            } else {
                error_dq.max(ddq.abs())
            };
        }
    }
    if run.len() != reference.len() {
        point.failure = Some(format!(
            "{} sample instants recorded, the reference has {}",
            run.len(),
            reference.len()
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
            // The controller's own steps are counted apart: they are the same in every run.
            point.calls = report.calls - controller_calls(stop);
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
            if matches!(scheme, Scheme::Controlled(_)) {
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
    2 * (stop / SAMPLE).round() as u64
}

fn simulate(
    spec: &SystemSpec,
    scheme: Scheme,
    step: f64,
    stop: f64,
    names: &[[String; 2]; 2],
) -> Result<(MemoryRecorder, Option<CouplingReport>), String> {
    let mut spec = spec.clone();
    let decimation = (SAMPLE / step).round() as u32;
    for component in &mut spec.components {
        if component.name == "controller" {
            component.decimation = decimation;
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
    let coupling = match scheme {
        Scheme::Fixed(_) => None,
        Scheme::Extrapolated(extrapolation) => Some(CouplingOptions {
            extrapolation,
            bonds: bonds(),
            ..CouplingOptions::default()
        }),
        Scheme::Controlled(tolerance) => Some(CouplingOptions {
            extrapolation: Extrapolation::Quadratic,
            step_control: Some(StepControl {
                tolerance,
                max_step: SAMPLE,
                rollback: true,
            }),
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

/// Runs the whole study on `jobs` threads, in plan order.
pub fn run_all(
    options: &CosimOptions,
    plan: &[(Scheme, f64)],
    progress: &(dyn Fn(&Point) + Sync),
) -> Result<(Trajectory, Vec<Point>), PaperError> {
    let reference = reference(&options.reference, options.stop)?;
    let (spec, _archive) = orchestrator::ssp::read_system(&options.split)?;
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
                    let point = run_one(&spec, scheme, step, options.stop, &reference);
                    progress(&point);
                    points.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(point);
                }
            });
        }
    });
    let points = points
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .flatten()
        .collect();
    Ok((reference, points))
}

/// The goal of issue 19, as found: the controlled run with the fewest steps reaching
/// [`GOAL_ERROR`], the fixed-step run likewise, and their ratio.
#[derive(Debug, Clone)]
pub struct Verdict {
    /// Index into the points of the best controlled run (fewest steps) meeting the error.
    pub controlled: Option<usize>,
    /// Likewise for every fixed-step scheme.
    pub fixed: Option<usize>,
    /// fixed steps / controlled steps.
    pub ratio: Option<f64>,
}

/// See [`Verdict`].
pub fn verdict(points: &[Point]) -> Verdict {
    let best = |fixed: bool| {
        points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.stable && p.scheme.is_fixed() == fixed && p.error_q <= GOAL_ERROR)
            .min_by_key(|(_, p)| p.steps)
            .map(|(i, _)| i)
    };
    let (controlled, fixed) = (best(false), best(true));
    let ratio = match (controlled, fixed) {
        (Some(c), Some(f)) => Some(points[f].steps as f64 / points[c].steps.max(1) as f64),
        _ => None,
    };
    Verdict {
        controlled,
        fixed,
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

/// docs/COSIM.md: the benchmark, the physics of the bond, the results table, the figures and the
/// verdict. Wall times are not in it (they depend on the machine): they go to `out/`.
pub fn markdown(points: &[Point], stop: f64, figures: &[&str]) -> String {
    let mut md = String::new();
    md.push_str(include_str!("cosim_intro.md"));
    md.push_str(&format!(
        "\n## Results\n\nThe paper's closed loop (`systems/split_paper.ssd`, scheme modgeo_GMV) over 0 to {stop} s. \
         Error: the largest deviation of the arm's joint angles (rad) and velocities (rad/s) \
         from the monolithic HydraulicRobot at every 2 ms sample instant; every FMU integrates \
         at rtol {RTOL:e}, so the error is the coupling's. Steps: communication steps of drive \
         and arm. FMU calls: those on drive and arm (sets, steps, gets, input derivatives, state \
         saves and restores). Believed: the largest extrapolation mismatch of the arm's \
         angles the master measured, its own error estimate. Energy residual: both joints' \
         bonds, against the energy transferred. Runs that failed or whose angle error exceeded \
         {UNSTABLE} rad are marked unstable.\n\n"
    ));
    md.push_str("| scheme | step / grid (s) | tolerance | steps | FMU calls | max abs q error (rad) | max abs dq error (rad/s) | believed q (rad) | energy residual (J) | |\n");
    md.push_str("|---|---|---|---:|---:|---:|---:|---:|---:|---|\n");
    for p in points {
        let tolerance = match p.scheme {
            Scheme::Controlled(tol) => format!("{tol:e}"),
            _ => "-".to_owned(),
        };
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
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            p.scheme.family(),
            p.step,
            tolerance,
            p.steps,
            p.calls,
            sci(p.error_q),
            sci(p.error_dq),
            p.believed_q.map_or("-".to_owned(), sci),
            residual,
            status
        ));
    }
    md.push_str(
        "\n### Largest stable fixed step\n\n| scheme | largest stable step (s) |\n|---|---:|\n",
    );
    for (family, step) in largest_stable(points) {
        md.push_str(&format!(
            "| {family} | {} |\n",
            step.map_or("none of those tried".to_owned(), |h| h.to_string())
        ));
    }
    let v = verdict(points);
    md.push_str(&format!(
        "\n### The goal: {GOAL_ERROR:e} rad with 5x fewer steps\n\n"
    ));
    match (v.controlled, v.fixed, v.ratio) {
        (Some(c), Some(f), Some(ratio)) => {
            let (c, f) = (&points[c], &points[f]);
            md.push_str(&format!(
                "The error-controlled master reaches {} rad (tolerance {}) in {} communication \
                 steps; the cheapest fixed-step scheme reaching {GOAL_ERROR:e} rad is {} at {} s \
                 with {} steps ({} rad): **{ratio:.1}x fewer steps** ({}).\n",
                sci(c.error_q),
                match c.scheme {
                    Scheme::Controlled(t) => format!("{t:e}"),
                    _ => String::new(),
                },
                c.steps,
                f.scheme.family(),
                f.step,
                f.steps,
                sci(f.error_q),
                if ratio >= 5.0 { "goal met" } else { "goal not met" }
            ));
        }
        _ => md.push_str(
            "No pair of runs reached the goal's error, so the ratio is not defined (see the table).\n",
        ),
    }
    md.push_str("\n## Figures\n\n");
    for figure in figures {
        md.push_str(&format!("![{figure}](figures/{figure})\n\n"));
    }
    md.push_str(
        "Generated by `cargo xtask cosim`; wall times per run are in `out/cosim/runs.md`.\n",
    );
    md
}

/// The per-run table with wall times (machine-dependent, kept out of docs/).
pub fn timings(points: &[Point]) -> String {
    let mut md = String::from(
        "| scheme | step (s) | tolerance | steps | FMU calls | wall (s) | max abs q error (rad) |\n|---|---|---|---:|---:|---:|---:|\n",
    );
    for p in points {
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.3} | {} |\n",
            p.scheme.family(),
            p.step,
            match p.scheme {
                Scheme::Controlled(t) => format!("{t:e}"),
                _ => "-".to_owned(),
            },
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
pub fn figures(points: &[Point], dir: &Path) -> Result<Vec<&'static str>, PaperError> {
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
        title: "Split plant, paper loop: coupling error against cost".to_owned(),
        cols: 2,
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
        ],
    };
    let controlled: Vec<&Point> = points
        .iter()
        .filter(|p| matches!(p.scheme, Scheme::Controlled(_)) && p.stable)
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
        let label = match run.scheme {
            Scheme::Controlled(tol) => format!("tolerance {tol:e}"),
            _ => String::new(),
        };
        step_series.push(Series::new(label, &t, &h));
    }
    let estimate_figure = Figure {
        title: "Error-controlled master: what it believed, and its steps".to_owned(),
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
    let files = ["cosim_cost.png", "cosim_estimate.png"];
    cost_figure.save_png(&dir.join(files[0]))?;
    estimate_figure.save_png(&dir.join(files[1]))?;
    Ok(files.to_vec())
}
