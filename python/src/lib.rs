//! `hydroarm._hydroarm`: the orchestrator inside Python (PyO3, abi3). The Python package
//! `hydroarm` (`python/hydroarm/__init__.py`) wraps it; this module only moves plain data across:
//! names and values as text in, columns as little-endian `f64` bytes out.
//!
//! - A run or a sweep executes on a Rust thread with the GIL released; the calling thread waits
//!   for it in slices of 50 ms and checks Python's signals between them. A `KeyboardInterrupt`
//!   (or any exception a signal handler raises) requests the run's [`Interrupt`], waits until the
//!   run has stopped and terminated its FMUs, then propagates.
//! - Errors become `BuildError`, `FmuError` or `StepError` (all `HydroarmError`) with the text the
//!   CLI prints after `error: ` and its exit code as `exit_code`.
#![forbid(unsafe_code)]
#![allow(
    clippy::result_large_err,
    reason = "the orchestrator's errors are large; they are built only on the cold failure path"
)]

mod describe;

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use ::model_description::VariableValue;
use orchestrator::interrupt::Interrupt;
use orchestrator::remote::{HostCommand, HostOptions, Placements};
use orchestrator::spec::{ComponentSpec, ConnectionSpec, ExperimentSpec, Origin, SystemSpec};
use orchestrator::ssp::SspArchive;
use orchestrator::sweep::{Metric, ParameterSet, RunOutcome, SweepOptions, SweepSystem, run_sets};
use orchestrator::{
    Algorithm, BuildError as OBuildError, ErrorKind, MemoryRecorder, OrchestratorError,
    RecordError, RecordOptions, Simulation, SimulationConfig, SystemBuilder,
};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyRuntimeError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

// Created in the module `hydroarm` (their `__module__`), where the package exports them: pickle
// finds a class by `__module__` and name, so an error raised in a multiprocessing or Dask worker
// arrives in the parent as the same class, not as a PicklingError or a look-alike class.
create_exception!(
    hydroarm,
    HydroarmError,
    PyException,
    "Base of every error of the hydroarm master."
);
create_exception!(
    hydroarm,
    BuildError,
    HydroarmError,
    "The system, a name, a value or an option is wrong (the CLI's exit code 2)."
);
create_exception!(
    hydroarm,
    FmuError,
    HydroarmError,
    "An FMU cannot be opened: archive, modelDescription.xml or binary (exit code 2)."
);
create_exception!(
    hydroarm,
    StepError,
    HydroarmError,
    "An FMU failed while the system was initialized or stepped (exit code 3)."
);

/// A failure on the Rust side, before it becomes a Python exception.
#[derive(Debug)]
pub(crate) enum Failure {
    /// From the orchestrator library.
    Orchestrator(OrchestratorError),
    /// Bad input found outside the library's error types (SSP reading, metrics, options).
    Build(String),
}

impl From<OrchestratorError> for Failure {
    fn from(error: OrchestratorError) -> Self {
        Failure::Orchestrator(error)
    }
}

impl From<OBuildError> for Failure {
    fn from(error: OBuildError) -> Self {
        Failure::Orchestrator(error.into())
    }
}

fn exception(py: Python<'_>, failure: Failure) -> PyErr {
    let (error, code) = match failure {
        Failure::Build(message) => (BuildError::new_err(message), 2),
        Failure::Orchestrator(error) => {
            let code = error.exit_code();
            let message = error.to_string();
            let error = match &error {
                // An FMU that cannot be opened is an FmuError however it was reached: alone,
                // through a sweep, or as a component the builder opens.
                OrchestratorError::Fmu(_) | OrchestratorError::Build(OBuildError::Fmu { .. }) => {
                    FmuError::new_err(message)
                }
                // A start value the FMU refuses (out of its range) is the user's to fix, as the
                // CLI's exit code 2 says.
                OrchestratorError::Build(_)
                | OrchestratorError::Config(_)
                | OrchestratorError::Record(RecordError::NoMatch(_)) => {
                    BuildError::new_err(message)
                }
                // Also a metric naming no variable and a refused output file: bad input, as
                // the CLI's exit code 2 says.
                OrchestratorError::Step(_) | OrchestratorError::Record(_)
                    if error.kind() == ErrorKind::BadInput =>
                {
                    BuildError::new_err(message)
                }
                OrchestratorError::Step(_) | OrchestratorError::Record(_) => {
                    StepError::new_err(message)
                }
                OrchestratorError::Interrupted { .. } => {
                    pyo3::exceptions::PyKeyboardInterrupt::new_err(message)
                }
            };
            (error, code)
        }
    };
    // Best effort: the exception is raised with or without the attribute.
    let _ = error.value(py).setattr("exit_code", code);
    error
}

/// Runs `job` on a thread of its own with the GIL released, checking Python's signals every
/// 50 ms. On a first exception from a signal handler (Ctrl-C), requests `interrupt` and keeps
/// waiting, still checking signals, for the job to stop after its current step and terminate
/// its FMUs, then raises that exception. On a second one while the job is still running (an FMU
/// call that hangs never reaches the end of its step), raises it at once and abandons the job's
/// thread, as the CLI's second Ctrl-C exits: the thread and its FMUs stay as they are until the
/// process ends.
fn run_detached<T: Send + 'static>(
    py: Python<'_>,
    interrupt: &Interrupt,
    job: impl FnOnce() -> T + Send + 'static,
) -> Result<T, Stopped<T>> {
    let (sender, receiver) = mpsc::channel();
    // Not a scoped thread: a scope would join it, and a hung FMU call would hang the caller.
    std::thread::Builder::new()
        .name("hydroarm-run".to_owned())
        .spawn(move || {
            // The receiver is gone only if the caller stopped waiting; nothing to report to.
            let _ = sender.send(job());
        })
        .map_err(|e| Stopped {
            error: PyRuntimeError::new_err(format!("cannot start the run's thread: {e}")),
            value: None,
        })?;
    let mut receiver = receiver;
    let mut first: Option<PyErr> = None;
    loop {
        let (back, received) = py.detach(move || {
            let r = receiver.recv_timeout(Duration::from_millis(50));
            (receiver, r)
        });
        receiver = back;
        match received {
            Ok(value) => {
                return match first {
                    Some(error) => Err(Stopped {
                        error,
                        value: Some(value),
                    }),
                    None => Ok(value),
                };
            }
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => {
                return Err(Stopped {
                    error: first.unwrap_or_else(|| {
                        PyRuntimeError::new_err("the run's thread ended without a result")
                    }),
                    value: None,
                });
            }
        }
        if let Err(error) = py.check_signals() {
            if first.is_some() {
                return Err(Stopped { error, value: None });
            }
            // The run stops after its current step and terminates its FMUs.
            interrupt.request();
            first = Some(error);
        }
    }
}

/// A job [`run_detached`] did not see through: the exception to raise (a signal handler's, or
/// the job's thread ending without a value) and, when the job still ended after a first
/// interrupt, what it gave: the rows it completed, which go with the exception.
struct Stopped<T> {
    error: PyErr,
    value: Option<T>,
}

impl<T> From<Stopped<T>> for PyErr {
    fn from(stopped: Stopped<T>) -> Self {
        stopped.error
    }
}

/// A system ready to run: its description (names only) and, for an `.ssp`, the unpacked
/// archive its component sources point into (kept as long as the object lives).
#[pyclass(module = "hydroarm._hydroarm", frozen)]
struct NativeSystem {
    spec: SystemSpec,
    _archive: Option<SspArchive>,
}

fn fmu_spec(path: &Path) -> Result<SystemSpec, Failure> {
    Ok(orchestrator::fmu::single_fmu_system(path).map_err(OrchestratorError::from)?)
}

fn component(name: &str, path: &Path) -> ComponentSpec {
    ComponentSpec {
        name: name.to_owned(),
        source: path.to_path_buf(),
        shown_as: None,
        parameters: Vec::new(),
        decimation: 1,
        origin: Origin::default(),
        placement: orchestrator::remote::Placement::default(),
    }
}

fn parse_algorithm(name: Option<&str>) -> Result<Option<Algorithm>, Failure> {
    match name {
        None => Ok(None),
        Some("jacobi") => Ok(Some(Algorithm::Jacobi)),
        Some("gauss-seidel" | "gauss_seidel" | "gaussseidel") => Ok(Some(Algorithm::GaussSeidel)),
        Some(other) => Err(Failure::Build(format!(
            "unknown algorithm `{other}`: expected `jacobi` or `gauss-seidel`"
        ))),
    }
}

/// Where a run's components go and how their hosts are reached, from the Python options:
/// `isolate` (names, or `all`), `remote` (`(name, HOST:PORT)`), `call_timeout` (seconds, for
/// hosted components: one in this process cannot be timed without ending the interpreter) and
/// `token` (else `$HYDROARM_TOKEN`).
struct Hosting {
    placements: Placements,
    options: HostOptions,
}

impl Hosting {
    fn new(
        isolate: &[String],
        remote: &[(String, String)],
        call_timeout: Option<f64>,
        token: Option<Vec<u8>>,
    ) -> Result<Self, Failure> {
        use orchestrator::remote::cli;
        let placements = Placements::from_options(isolate, remote).map_err(Failure::Build)?;
        let call_timeout =
            cli::timeout_seconds("call_timeout", call_timeout).map_err(Failure::Build)?;
        let token = match token {
            Some(token) if !token.is_empty() => Some(token),
            _ => cli::read_token(None).map_err(Failure::Build)?,
        };
        Ok(Self {
            placements,
            options: HostOptions {
                call_timeout,
                token,
                ..HostOptions::default()
            },
        })
    }

    /// `builder` with these placements and host options.
    fn apply(&self, builder: SystemBuilder) -> SystemBuilder {
        self.placements
            .apply(builder)
            .host_options(self.options.clone())
    }
}

#[pymethods]
impl NativeSystem {
    /// The system's name.
    #[getter]
    fn name(&self) -> String {
        self.spec.name.clone()
    }

    /// Component names, in declaration order.
    #[getter]
    fn components(&self) -> Vec<String> {
        self.spec
            .components
            .iter()
            .map(|c| c.name.clone())
            .collect()
    }

    /// Component FMU files (paths), in declaration order.
    #[getter]
    fn sources(&self) -> Vec<PathBuf> {
        self.spec
            .components
            .iter()
            .map(|c| c.source.clone())
            .collect()
    }

    /// Connections as `(from, to)`, `instance.variable` each.
    #[getter]
    fn connections(&self) -> Vec<(String, String)> {
        self.spec
            .connections
            .iter()
            .map(|c| {
                (
                    format!("{}.{}", c.from.0, c.from.1),
                    format!("{}.{}", c.to.0, c.to.1),
                )
            })
            .collect()
    }

    /// The default experiment: `(start, stop, step, algorithm)`.
    #[getter]
    fn experiment(&self) -> (Option<f64>, Option<f64>, Option<f64>, Option<&'static str>) {
        let e = &self.spec.experiment;
        (
            e.start_time,
            e.stop_time,
            e.step_size,
            e.algorithm.map(Algorithm::name),
        )
    }
}

/// Reads a system from an `.ssp`, `.ssd` or unpacked directory, or a one-component system from
/// an `.fmu` (named like the CLI names it).
#[pyfunction]
fn load(py: Python<'_>, path: PathBuf) -> PyResult<NativeSystem> {
    let result = off_the_gil(py, move || {
        if describe::is_fmu(&path) {
            fmu_spec(&path).map(|spec| (spec, None))
        } else {
            orchestrator::ssp::read_system(&path).map_err(|e| Failure::Build(e.to_string()))
        }
    })?;
    let (spec, archive) = result.map_err(|f| exception(py, f))?;
    Ok(NativeSystem {
        spec,
        _archive: archive,
    })
}

/// A system built in code: components `(name, fmu path)`, connections `(from, to)`, the
/// default experiment and algorithm.
#[pyfunction]
#[pyo3(signature = (name, components, connections, start_time=None, stop_time=None, step_size=None, algorithm=None, decimations=None))]
#[allow(clippy::too_many_arguments, reason = "Python keyword arguments")]
fn compose(
    py: Python<'_>,
    name: String,
    components: Vec<(String, PathBuf)>,
    connections: Vec<(String, String)>,
    start_time: Option<f64>,
    stop_time: Option<f64>,
    step_size: Option<f64>,
    algorithm: Option<String>,
    decimations: Option<Vec<u32>>,
) -> PyResult<NativeSystem> {
    let algorithm = parse_algorithm(algorithm.as_deref()).map_err(|f| exception(py, f))?;
    let mut spec = SystemSpec {
        name,
        components: components
            .iter()
            .map(|(name, path)| component(name, path))
            .collect(),
        connections: Vec::with_capacity(connections.len()),
        experiment: ExperimentSpec {
            start_time,
            stop_time,
            step_size,
            algorithm,
        },
        coupling: None,
    };
    if let Some(decimations) = decimations {
        for (component, d) in spec.components.iter_mut().zip(decimations) {
            component.decimation = d;
        }
    }
    let names: Vec<String> = spec.components.iter().map(|c| c.name.clone()).collect();
    for (from, to) in connections {
        let split = |text: &str| -> PyResult<(String, String)> {
            // The longest component name followed by a dot, so that a component named `a.b`
            // connects as it is set and recorded; else at the first dot (an unknown component,
            // which the build names).
            let known = names
                .iter()
                .filter(|n| {
                    text.len() > n.len()
                        && text.starts_with(n.as_str())
                        && text.as_bytes()[n.len()] == b'.'
                })
                .max_by_key(|n| n.len())
                .map(|n| (n.clone(), text[n.len() + 1..].to_owned()));
            known
                .or_else(|| {
                    text.split_once('.')
                        .map(|(a, b)| (a.to_owned(), b.to_owned()))
                })
                .ok_or_else(|| {
                    // Through `exception`, so that it carries `exit_code` like every other.
                    exception(
                        py,
                        Failure::Build(format!(
                            "connection `{from} -> {to}`: `{text}` is not instance.variable"
                        )),
                    )
                })
        };
        spec.connections.push(ConnectionSpec {
            from: split(&from)?,
            to: split(&to)?,
            origin: Origin::default(),
        });
    }
    Ok(NativeSystem {
        spec,
        _archive: None,
    })
}

fn config(
    system: &NativeSystem,
    start_time: Option<f64>,
    stop_time: Option<f64>,
    step_size: Option<f64>,
    algorithm: Option<&str>,
    tolerance: Option<f64>,
) -> Result<SimulationConfig, Failure> {
    let algorithm = parse_algorithm(algorithm)?
        .or(system.spec.experiment.algorithm)
        .unwrap_or_default();
    Ok(SimulationConfig {
        start_time,
        stop_time,
        step_size,
        algorithm,
        tolerance,
    })
}

fn bytes_of(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// What [`simulate`] returns: columns, times, values and the String columns' text.
type SimulateResult<'py> = (
    Vec<String>,
    Bound<'py, PyBytes>,
    Bound<'py, PyBytes>,
    Vec<(usize, Vec<String>)>,
);

/// The recorded series of a run, as plain data (built on the run's thread).
type Recorded = (Vec<String>, Vec<u8>, Vec<u8>, Vec<(usize, Vec<String>)>);

fn recorded(recorder: &MemoryRecorder) -> Recorded {
    let values: Vec<f64> = recorder.rows.iter().flatten().copied().collect();
    let texts: Vec<(usize, Vec<String>)> = recorder
        .text_columns()
        .into_iter()
        .enumerate()
        .map(|(k, column)| {
            let series = recorder.texts.iter().map(|row| row[k].clone()).collect();
            (column, series)
        })
        .collect();
    (
        recorder.columns().to_vec(),
        bytes_of(&recorder.times),
        bytes_of(&values),
        texts,
    )
}

fn to_python(py: Python<'_>, (columns, times, values, texts): Recorded) -> SimulateResult<'_> {
    (
        columns,
        PyBytes::new(py, &times),
        PyBytes::new(py, &values),
        texts,
    )
}

/// One run: `(columns, times, values, texts)`, the values row-major (`len(times) x
/// len(columns)`), both as little-endian `f64` bytes (String columns NaN there), and for each
/// String column its position and its text per row.
#[pyfunction]
#[pyo3(signature = (system, start_values, start_time=None, stop_time=None, step_size=None, algorithm=None, output=None, record_every=1, tolerance=None, isolate=Vec::new(), remote=Vec::new(), call_timeout=None, token=None))]
#[allow(clippy::too_many_arguments, reason = "Python keyword arguments")]
fn simulate<'py>(
    py: Python<'py>,
    system: &NativeSystem,
    start_values: Vec<(String, String)>,
    start_time: Option<f64>,
    stop_time: Option<f64>,
    step_size: Option<f64>,
    algorithm: Option<String>,
    output: Option<Vec<String>>,
    record_every: u64,
    tolerance: Option<f64>,
    isolate: Vec<String>,
    remote: Vec<(String, String)>,
    call_timeout: Option<f64>,
    token: Option<Vec<u8>>,
) -> PyResult<SimulateResult<'py>> {
    let (config, hosting) = config(
        system,
        start_time,
        stop_time,
        step_size,
        algorithm.as_deref(),
        tolerance,
    )
    .and_then(|config| {
        Ok((
            config,
            Hosting::new(&isolate, &remote, call_timeout, token)?,
        ))
    })
    .map_err(|f| exception(py, f))?;
    let interrupt = Interrupt::new();
    let options = RecordOptions {
        variables: output.unwrap_or_default(),
        every: record_every.max(1),
    };
    // Owned by the run's thread, which may outlive this call (a second Ctrl-C abandons it).
    let spec = system.spec.clone();
    let token = interrupt.clone();
    let run = run_detached(py, &interrupt, move || {
        let prepared = (|| -> Result<Simulation, Failure> {
            let mut builder = hosting.apply(SystemBuilder::from_spec(&spec));
            for (reference, value) in &start_values {
                builder = builder.parameter_text(reference, value);
            }
            let built = builder.build()?;
            let mut simulation = Simulation::new(built, &config)?;
            // The coupling loop the system declares, as `orchestrator run` uses it.
            if let Some(coupling) = &spec.coupling {
                simulation.set_coupling(coupling.clone())?;
            }
            simulation.set_interrupt(token);
            Ok(simulation)
        })();
        let mut simulation = prepared.map_err(|failure| (failure, None))?;
        let mut recorder = MemoryRecorder::new(options);
        match simulation.run(&mut recorder) {
            Ok(_) => Ok(recorded(&recorder)),
            // The rows completed before the failure go with the error (`error.result`), as the
            // CLI keeps them on disk.
            Err(error) => Err((Failure::from(error), Some(recorded(&recorder)))),
        }
    });
    // The rows completed before an error or an interrupt (Ctrl-C: the run stopped after its
    // current step) go with its exception (`error.result`), as the CLI keeps them on disk.
    let (error, partial) = match run {
        Ok(Ok(recorded)) => return Ok(to_python(py, recorded)),
        Ok(Err((failure, partial))) => (exception(py, failure), partial),
        Err(Stopped { error, value }) => match value {
            Some(Ok(partial) | Err((_, Some(partial)))) => (error, Some(partial)),
            _ => (error, None),
        },
    };
    if let Some(partial) = partial {
        // Best effort, as `exit_code`: the exception is raised with or without it.
        let _ = error.value(py).setattr("_partial", to_python(py, partial));
    }
    Err(error)
}

/// Runs parameter sets on the sweep's worker pool (the machinery of `orchestrator sweep`):
/// returns the metric labels and one `(run, status, metrics, seconds, error)` per set, in the
/// sets' order. `base` values apply to every run before the set's own. With `check_only`, opens
/// the system and checks the names of the first set and the metrics, as before a sweep, and runs
/// nothing (no rows): a Dask sweep checks so on the client before it ships the sets.
#[pyfunction]
#[pyo3(signature = (system, base, sets, metrics, jobs=0, reuse=true, start_time=None, stop_time=None, step_size=None, algorithm=None, tolerance=None, indices=None, check_only=false, isolate=Vec::new(), remote=Vec::new(), call_timeout=None, token=None))]
#[allow(clippy::too_many_arguments, reason = "Python keyword arguments")]
#[allow(clippy::type_complexity, reason = "a plain tuple for Python")]
fn sweep(
    py: Python<'_>,
    system: &NativeSystem,
    base: Vec<(String, String)>,
    sets: Vec<Vec<(String, String)>>,
    metrics: Vec<String>,
    jobs: usize,
    reuse: bool,
    start_time: Option<f64>,
    stop_time: Option<f64>,
    step_size: Option<f64>,
    algorithm: Option<String>,
    tolerance: Option<f64>,
    indices: Option<Vec<usize>>,
    check_only: bool,
    isolate: Vec<String>,
    remote: Vec<(String, String)>,
    call_timeout: Option<f64>,
    token: Option<Vec<u8>>,
) -> PyResult<(Vec<String>, Vec<(usize, String, Vec<f64>, f64, String)>)> {
    let prepared = (|| {
        let config = config(
            system,
            start_time,
            stop_time,
            step_size,
            algorithm.as_deref(),
            tolerance,
        )?;
        let metrics = metrics
            .iter()
            .map(|m| Metric::parse(m))
            .collect::<Result<Vec<_>, _>>()
            .map_err(Failure::Build)?;
        if let Some(indices) = &indices
            && indices.len() != sets.len()
        {
            return Err(Failure::Build(format!(
                "{} indices for {} parameter sets",
                indices.len(),
                sets.len()
            )));
        }
        let hosting = Hosting::new(&isolate, &remote, call_timeout, token)?;
        Ok((config, metrics, hosting))
    })();
    let (config, metrics, hosting) = prepared.map_err(|f| exception(py, f))?;
    let labels: Vec<String> = metrics.iter().map(Metric::label).collect();
    let interrupt = Interrupt::new();
    let options = SweepOptions {
        metrics,
        jobs,
        interrupt: Some(interrupt.clone()),
        reuse,
        ..SweepOptions::default()
    };
    let indexed: Vec<(usize, ParameterSet)> = sets
        .into_iter()
        .enumerate()
        .map(|(k, values)| {
            let index = indices.as_ref().map_or(k, |i| i[k]);
            let mut all = base.clone();
            all.extend(values);
            (index, ParameterSet { values: all })
        })
        .collect();
    let spec = system.spec.clone();
    let outcomes = run_detached(py, &interrupt, move || {
        let opened = SweepSystem::open(spec, config)?
            .host_options(hosting.options)
            .placements(hosting.placements)
            .map_err(Failure::Build)?;
        // As `orchestrator sweep` does: a misspelt name would fail every run.
        opened
            .check_names(indexed.first().map(|(_, set)| set), &options.metrics, &[])
            .map_err(Failure::Build)?;
        // As `orchestrator sweep`: a value no run could read is the sweep's error, not a row.
        opened
            .check_values(indexed.iter().map(|(_, set)| set))
            .map_err(|(k, message)| {
                Failure::Build(format!("the set of run {}: {message}", indexed[k].0))
            })?;
        if check_only {
            return Ok(Vec::new());
        }
        let mut outcomes = Vec::with_capacity(indexed.len());
        run_sets(&opened, &indexed, &options, &mut |outcome| {
            outcomes.push(outcome)
        });
        Ok::<_, Failure>(outcomes)
    });
    let outcomes = match outcomes {
        Ok(outcomes) => outcomes,
        // Interrupted (Ctrl-C): no run started after it and the ones under way stopped; the rows
        // of the runs that finished go with the `KeyboardInterrupt` (`error.result` in Python),
        // as the CLI's summary keeps them for `--resume`.
        Err(Stopped { error, value }) => {
            if let Some(Ok(outcomes)) = value {
                let finished = outcomes
                    .into_iter()
                    .filter(|o| o.status.is_finished())
                    .collect();
                let _ = error
                    .value(py)
                    .setattr("_partial", (labels.clone(), sweep_rows(finished)));
            }
            return Err(error);
        }
    };
    let outcomes = outcomes.map_err(|f| exception(py, f))?;
    Ok((labels, sweep_rows(outcomes)))
}

/// The rows of a sweep's outcomes for Python, in the sets' order.
fn sweep_rows(mut outcomes: Vec<RunOutcome>) -> Vec<(usize, String, Vec<f64>, f64, String)> {
    outcomes.sort_by_key(|o| o.index);
    outcomes
        .into_iter()
        .map(|o| {
            (
                o.index,
                o.status.name().to_owned(),
                o.metrics,
                o.seconds,
                o.status.message(),
            )
        })
        .collect()
}

/// `x` as the text the orchestrator writes numbers in (the shortest digits that read back to
/// `x`, in exponent form outside 1e-5..1e16), the text a sweep's ranges are given to runs in.
#[pyfunction]
fn number_text(x: f64) -> String {
    orchestrator::sweep::params::number_text(x)
}

/// The labels of `metrics` (`max_abs(controller.error[1])`), or the CLI's `BuildError` for one
/// that does not parse.
#[pyfunction]
fn metric_labels(py: Python<'_>, metrics: Vec<String>) -> PyResult<Vec<String>> {
    metrics
        .iter()
        .map(|m| Metric::parse(m).map(|m| m.label()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| exception(py, Failure::Build(e)))
}

/// The text `orchestrator info PATH` prints, for an `.fmu` or a system.
#[pyfunction(name = "info")]
fn info_text(py: Python<'_>, path: PathBuf) -> PyResult<String> {
    off_the_gil(py, move || describe::info(&path))?.map_err(|f| exception(py, f))
}

/// Runs `job` (reading an archive and its XML, which takes seconds for a large model
/// description) on a thread of its own with the GIL released, as a run does: other Python
/// threads go on, and a second Ctrl-C raises at once (the job cannot be stopped half-way; its
/// thread finishes on its own).
fn off_the_gil<T: Send + 'static>(
    py: Python<'_>,
    job: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    Ok(run_detached(py, &Interrupt::new(), job)?)
}

fn opt<T>(py: Python<'_>, value: Option<T>) -> PyResult<Py<PyAny>>
where
    T: for<'a> IntoPyObject<'a>,
{
    use pyo3::IntoPyObjectExt;
    match value {
        Some(v) => v.into_py_any(py),
        None => Ok(py.None()),
    }
}

/// `(start, min, max, unit, declared type)` of a variable.
type Bounds = (
    Py<PyAny>,
    Py<PyAny>,
    Py<PyAny>,
    Option<String>,
    Option<String>,
);

/// modelDescription.xml of an `.fmu` as nested dicts (fmpy's attribute names).
#[pyfunction(name = "model_description")]
fn read_model_description<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let md = off_the_gil(py, move || orchestrator::fmu::read_model_description(&path))?
        .map_err(|e| exception(py, Failure::Orchestrator(e.into())))?;
    let d = PyDict::new(py);
    d.set_item("fmiVersion", &md.fmi_version)?;
    d.set_item("modelName", &md.model_name)?;
    d.set_item("guid", &md.guid)?;
    d.set_item("description", opt(py, md.description.clone())?)?;
    d.set_item("author", opt(py, md.author.clone())?)?;
    d.set_item("version", opt(py, md.version.clone())?)?;
    d.set_item("generationTool", opt(py, md.generation_tool.clone())?)?;
    d.set_item(
        "generationDateAndTime",
        opt(py, md.generation_date_and_time.clone())?,
    )?;
    d.set_item(
        "variableNamingConvention",
        opt(py, md.variable_naming_convention.clone())?,
    )?;
    match &md.co_simulation {
        Some(cs) => {
            let c = PyDict::new(py);
            c.set_item("modelIdentifier", &cs.model_identifier)?;
            c.set_item("needsExecutionTool", cs.needs_execution_tool)?;
            c.set_item(
                "canHandleVariableCommunicationStepSize",
                cs.can_handle_variable_communication_step_size,
            )?;
            c.set_item("canInterpolateInputs", cs.can_interpolate_inputs)?;
            c.set_item("maxOutputDerivativeOrder", cs.max_output_derivative_order)?;
            c.set_item(
                "canBeInstantiatedOnlyOncePerProcess",
                cs.can_be_instantiated_only_once_per_process,
            )?;
            c.set_item("canGetAndSetFMUstate", cs.can_get_and_set_fmu_state)?;
            c.set_item("canSerializeFMUstate", cs.can_serialize_fmu_state)?;
            c.set_item(
                "providesDirectionalDerivative",
                cs.provides_directional_derivative,
            )?;
            d.set_item("coSimulation", c)?;
        }
        None => d.set_item("coSimulation", py.None())?,
    }
    d.set_item(
        "modelExchange",
        opt(
            py,
            md.model_exchange
                .as_ref()
                .map(|m| m.model_identifier.clone()),
        )?,
    )?;
    match &md.default_experiment {
        Some(de) => {
            let e = PyDict::new(py);
            e.set_item("startTime", de.start_time)?;
            e.set_item("stopTime", de.stop_time)?;
            e.set_item("tolerance", de.tolerance)?;
            e.set_item("stepSize", de.step_size)?;
            d.set_item("defaultExperiment", e)?;
        }
        None => d.set_item("defaultExperiment", py.None())?,
    }
    let variables = PyList::empty(py);
    for v in &md.model_variables {
        let x = PyDict::new(py);
        x.set_item("name", &v.name)?;
        x.set_item("valueReference", v.value_reference)?;
        x.set_item("description", opt(py, v.description.clone())?)?;
        x.set_item("causality", v.causality.as_str())?;
        x.set_item("variability", v.variability.as_str())?;
        x.set_item("type", v.value.type_name())?;
        let (start, min, max, unit, declared): Bounds = match &v.value {
            VariableValue::Real {
                start,
                min,
                max,
                unit,
                declared_type,
                ..
            } => (
                opt(py, *start)?,
                opt(py, *min)?,
                opt(py, *max)?,
                unit.clone(),
                declared_type.clone(),
            ),
            VariableValue::Integer {
                start,
                min,
                max,
                declared_type,
            } => (
                opt(py, *start)?,
                opt(py, *min)?,
                opt(py, *max)?,
                None,
                declared_type.clone(),
            ),
            VariableValue::Enumeration {
                start,
                min,
                max,
                declared_type,
            } => (
                opt(py, *start)?,
                opt(py, *min)?,
                opt(py, *max)?,
                None,
                Some(declared_type.clone()),
            ),
            VariableValue::Boolean {
                start,
                declared_type,
            } => (
                opt(py, *start)?,
                py.None(),
                py.None(),
                None,
                declared_type.clone(),
            ),
            VariableValue::String {
                start,
                declared_type,
            } => (
                opt(py, start.clone())?,
                py.None(),
                py.None(),
                None,
                declared_type.clone(),
            ),
        };
        x.set_item("start", start)?;
        x.set_item("min", min)?;
        x.set_item("max", max)?;
        x.set_item("unit", opt(py, unit)?)?;
        x.set_item("declaredType", opt(py, declared)?)?;
        variables.append(x)?;
    }
    d.set_item("modelVariables", variables)?;
    Ok(d)
}

/// `host ...` or `serve ...` (`args[0]` is the program's name): the hosting commands of the
/// `orchestrator` binary, run by `hydroarm/_host.py` (a component's host process) and
/// `python -m hydroarm serve`. Returns the exit code, having printed any failure.
#[pyfunction]
fn host_main(py: Python<'_>, args: Vec<OsString>) -> u8 {
    py.detach(move || orchestrator::remote::cli::main(args, orchestrator::remote::host_program))
}

/// Names what this process runs to host a component: `program` with `args` before `host`
/// (the package sets the interpreter and its `_host.py` at import; `$HYDROARM_HOST` wins).
#[pyfunction]
fn set_default_host(program: PathBuf, args: Vec<OsString>) {
    orchestrator::remote::set_default_host(HostCommand { program, args });
}

/// The native module.
#[pymodule]
fn _hydroarm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("HydroarmError", py.get_type::<HydroarmError>())?;
    m.add("BuildError", py.get_type::<BuildError>())?;
    m.add("FmuError", py.get_type::<FmuError>())?;
    m.add("StepError", py.get_type::<StepError>())?;
    m.add_class::<NativeSystem>()?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(compose, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(info_text, m)?)?;
    m.add_function(wrap_pyfunction!(number_text, m)?)?;
    m.add_function(wrap_pyfunction!(metric_labels, m)?)?;
    m.add_function(wrap_pyfunction!(read_model_description, m)?)?;
    m.add_function(wrap_pyfunction!(host_main, m)?)?;
    m.add_function(wrap_pyfunction!(set_default_host, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
