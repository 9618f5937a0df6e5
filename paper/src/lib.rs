//! Reproduces the paper's simulation study end to end: every controller scheme of MODEL.md §9
//! co-simulated with the plant through the orchestrator (the system of `systems/paper.ssd`, FMI 2.0
//! CS, Gauss-Seidel, controller first, one communication step per sample), the results table, the
//! figures (analogues of [Z] Figs. 5-9 and four more), the payload and μ studies, the repeated-cycle
//! study on off-nominal plants (learned feedforward factors against the paper's hand-tuned ones,
//! [`cycles`]), the controller's cost per sample, and `docs/RESULTS.md`.
//!
//! [Z] is the paper, "An adaptive geometrical compensation control scheme for hydraulic
//! manipulators".
//!
//! Everything written to `docs/` is a function of the runs alone, so a second run on the same
//! commit leaves it byte for byte unchanged; what depends on the machine (wall-clock times, the
//! controller's cost per sample) goes to `out/timings.md` only.
//!
//! ```no_run
//! let options = paper::Options::new(std::path::Path::new("."), "out".into());
//! let outcome = paper::reproduce(&options, &|_| {})?;
//! println!("{}", paper::report::table_text(&outcome.results));
//! # Ok::<(), paper::PaperError>(())
//! ```
#![forbid(unsafe_code)]
#![allow(
    rustdoc::broken_intra_doc_links,
    reason = "the docs write units in brackets ([s], [kg], [Pa]) and cite the paper as [Z]"
)]

pub mod cosim;
pub mod cost;
pub mod cycles;
pub mod error;
pub mod figures;
pub mod metrics;
pub mod models;
pub mod plan;
pub mod plot;
pub mod report;
pub mod run;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

pub use error::PaperError;
pub use metrics::Metrics;
pub use models::{Models, Scenario, Scheme};
pub use run::{RunResult, RunSpec, Study, Trace};

/// What to run and where to write.
#[derive(Debug, Clone)]
pub struct Options {
    /// The packaged system `paper.ssp` (`cargo xtask fmu` writes it to `target/fmu/`).
    pub system: PathBuf,
    /// The committed `systems/paper.ssd` the package must have been made from.
    pub ssd: PathBuf,
    /// Output directory (`results.*`, `runs/`, `figures/`).
    pub out: PathBuf,
    /// If set, `RESULTS.md` and `figures/` are written here too (the committed `docs/`).
    pub docs: Option<PathBuf>,
    /// Worker threads (default: one per core).
    pub jobs: Option<usize>,
    /// Only the main scheme and the two feedforward-only references.
    pub quick: bool,
    /// Measure the controller's cost per sample through the FMU.
    pub measure_cost: bool,
}

impl Options {
    /// The full reproduction of the repository at `root` (its packaged and its committed system)
    /// into `out`, without `docs/`.
    pub fn new(root: &Path, out: PathBuf) -> Self {
        Self {
            system: models::default_system(root),
            ssd: models::committed_ssd(root),
            out,
            docs: None,
            jobs: None,
            quick: false,
            measure_cost: true,
        }
    }
}

/// Progress of [`reproduce`], for a progress bar.
#[derive(Debug)]
pub enum Event<'a> {
    /// This many runs are about to start.
    Planned(usize),
    /// A run finished.
    Finished(&'a RunResult),
    /// A phase after the runs started.
    Phase(&'static str),
}

/// What [`reproduce`] produced.
#[derive(Debug)]
pub struct Outcome {
    /// Every run, in plan order.
    pub results: Vec<RunResult>,
    /// The scenario's numbers.
    pub scenario: Scenario,
    /// PNG files written to `out/figures`.
    pub figures: Vec<PathBuf>,
    /// Controller cost per sample (empty unless measured).
    pub costs: Vec<cost::Cost>,
    /// Wall-clock time of the parallel runs.
    pub runs_wall: Duration,
    /// Worker threads used.
    pub jobs: usize,
}

/// Runs the plan and writes every result file.
pub fn reproduce(
    options: &Options,
    progress: &(dyn Fn(Event<'_>) + Sync),
) -> Result<Outcome, PaperError> {
    let models = Models::open(&options.system, &options.ssd)?;
    let runs = plan::plan(&models, options.quick)?;
    progress(Event::Planned(runs.len()));
    let started = Instant::now();
    let results = plan::run_all(&models, &runs, options.jobs, &|r| {
        progress(Event::Finished(r))
    })?;
    let runs_wall = started.elapsed();
    let jobs = orchestrator::sweep::workers(options.jobs.unwrap_or(0), runs.len());

    progress(Event::Phase("writing time series"));
    for r in &results {
        let dir = options.out.join("runs").join(r.spec.study.dir());
        create_dir(&dir)?;
        r.trace
            .write_csv(&dir.join(format!("{}.csv", r.spec.stem())))?;
    }
    progress(Event::Phase("drawing figures"));
    let figures = figures::draw_all(&results, &models.scenario, &options.out.join("figures"))?;
    let costs = if options.measure_cost {
        progress(Event::Phase("measuring the controller's cost per sample"));
        cost::measure(&models, &cost::SCHEMES)?
    } else {
        Vec::new()
    };
    let outcome = Outcome {
        results,
        scenario: models.scenario,
        figures,
        costs,
        runs_wall,
        jobs,
    };
    progress(Event::Phase("writing tables"));
    write(
        &options.out.join("results.csv"),
        &report::table_csv(&outcome.results),
    )?;
    write(
        &options.out.join("cycles.csv"),
        &cycles::cycles_csv(&outcome.results),
    )?;
    write(
        &options.out.join("results.md"),
        &report::table_markdown(&outcome.results),
    )?;
    write(
        &options.out.join("timings.md"),
        &report::timings_document(&outcome),
    )?;
    if let Some(docs) = &options.docs {
        let figure_dir = docs.join("figures");
        create_dir(&figure_dir)?;
        for png in &outcome.figures {
            if let Some(name) = png.file_name() {
                let to = figure_dir.join(name);
                std::fs::copy(png, &to).map_err(PaperError::io(&to))?;
            }
        }
        write(
            &docs.join("RESULTS.md"),
            &report::results_document(&outcome),
        )?;
    }
    Ok(outcome)
}

fn create_dir(dir: &Path) -> Result<(), PaperError> {
    std::fs::create_dir_all(dir).map_err(PaperError::io(dir))
}

fn write(path: &Path, text: &str) -> Result<(), PaperError> {
    if let Some(dir) = path.parent() {
        create_dir(dir)?;
    }
    std::fs::write(path, text).map_err(PaperError::io(path))
}
