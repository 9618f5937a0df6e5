//! Parameter sweeps: many runs of one system with different parameters, in parallel, each
//! reduced to a few figures of merit.
//!
//! - [`params`]: the parameter sets (grids, ranges, random and Latin hypercube samples, CSV
//!   files; product or zip);
//! - [`metrics`]: the reductions (`min`, `max`, `max_abs`, `mean`, `rms`, `final`, `integral`),
//!   computed while a run goes by a [`MetricsRecorder`] that keeps no series;
//! - [`SweepSystem`]: the system opened once per sweep (every distinct FMU unpacked and its
//!   library loaded once, shared through `Arc` by every run);
//! - [`parallel`]: the worker pool that schedules many runs, here and in the `paper` crate;
//! - [`run_sets`]: runs the sets on it; each worker instantiates the system on the shared FMUs
//!   for its first run and, after a run that finished, runs its next set on the same instances
//!   after `fmi2Reset` ([`SweepOptions::reuse`], [`run_reusing`]; the orchestrator README's
//!   "Sweeps" says when and why); a failed run is reported with its error without stopping the
//!   others;
//! - [`summary`]: the summary table (CSV, one row per run, written and flushed as each run
//!   ends, read back by `--resume`) and its Parquet copy with units and configuration.

pub mod metrics;
pub mod params;
pub mod parquet;
pub mod summary;

use std::collections::HashMap;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, mpsc};
use std::time::Instant;

use fmi2_import::LogSink;
use model_description::VariableValue;

use crate::error::{OrchestratorError, RecordError};
use crate::fmu::{Fmu, LogLevel, StderrLog};
use crate::interrupt::Interrupt;
use crate::record::{CsvRecorder, RecordOptions, Recorder};
use crate::run::{Simulation, SimulationConfig};
use crate::spec::{SystemSpec, Value};
use crate::system::{System, SystemBuilder};

pub use metrics::{Accumulator, Metric, MetricsRecorder, Reduction};
pub use params::{ParamError, ParameterSet};

/// A system ready to be run many times: its description and its FMUs, each opened once.
pub struct SweepSystem {
    spec: SystemSpec,
    /// One per component of `spec`, shared between components using the same file.
    fmus: Vec<Arc<Fmu>>,
    config: SimulationConfig,
    log: Arc<dyn LogSink>,
    /// How hosted components are started and reached (see [`SweepSystem::host_options`]).
    host_options: Option<crate::remote::HostOptions>,
    /// Where components run besides what `spec` says (see [`SweepSystem::placements`]).
    placements: crate::remote::Placements,
    /// What a process that must end without unwinding (an FMU's `exit()`) removes: the unpacked
    /// FMUs, and what [`SweepSystem::remove_on_abort`] adds.
    temporary: Vec<PathBuf>,
}

impl std::fmt::Debug for SweepSystem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SweepSystem")
            .field("spec", &self.spec.name)
            .field("fmus", &self.fmus)
            .finish_non_exhaustive()
    }
}

impl SweepSystem {
    /// Opens every distinct FMU of `spec` once; every run uses `config` for its timing and
    /// algorithm. FMU messages of level error go to stderr (see [`SweepSystem::log`]).
    pub fn open(spec: SystemSpec, config: SimulationConfig) -> Result<Self, OrchestratorError> {
        // A bad step, interval or tolerance is the sweep's error, not one per run.
        config.clock_for(&spec.experiment)?;
        let mut opened: HashMap<PathBuf, Arc<Fmu>> = HashMap::new();
        let mut fmus = Vec::with_capacity(spec.components.len());
        for component in &spec.components {
            let key = component
                .source
                .canonicalize()
                .unwrap_or_else(|_| component.source.clone());
            let fmu = match opened.get(&key) {
                Some(fmu) => Arc::clone(fmu),
                None => {
                    let fmu =
                        Fmu::open_unloaded_as(&component.source, component.shown_as.as_deref())?;
                    fmu.load()?;
                    opened.insert(key, Arc::clone(&fmu));
                    fmu
                }
            };
            fmus.push(fmu);
        }
        let mut temporary: Vec<PathBuf> = Vec::new();
        for fmu in &fmus {
            crate::system::add_once(&mut temporary, fmu.unpacked_dir());
        }
        Ok(Self {
            spec,
            fmus,
            config,
            log: Arc::new(StderrLog {
                level: LogLevel::Error,
            }),
            host_options: None,
            placements: crate::remote::Placements::default(),
            temporary,
        })
    }

    /// Also removes `dir` (an unpacked system archive) if the process has to end without
    /// unwinding, as when an FMU calls `exit()` during a run (the unpacked FMUs are removed then
    /// anyway).
    pub fn remove_on_abort(mut self, dir: &Path) -> Self {
        self.temporary.push(dir.to_path_buf());
        self
    }

    /// How hosted components are started and reached. Its `call_timeout` is the longest one
    /// FMU call of a component in a host process may take: a call that takes longer kills its
    /// host and fails that run (a `failed` row), and the sweep goes on. A hung hosted FMU
    /// otherwise held the sweep for ever. (Calls in the sweep's own process cannot be
    /// cancelled, so they are not bounded.)
    pub fn host_options(mut self, options: crate::remote::HostOptions) -> Self {
        self.host_options = Some(options);
        self
    }

    /// Runs components in host processes (or on remote hosts) in every run, besides those the
    /// system places so itself, so that an FMU that crashes fails its run, not the sweep. A
    /// name that is not a component of the system is an error.
    pub fn placements(mut self, placements: crate::remote::Placements) -> Result<Self, String> {
        let names: Vec<&str> = self
            .spec
            .components
            .iter()
            .map(|c| c.name.as_str())
            .collect();
        if let Some(unknown) = placements.names().find(|n| !names.contains(n)) {
            return Err(format!(
                "no component `{unknown}` to place in a host process (the components: {})",
                names.join(", ")
            ));
        }
        self.placements = placements;
        Ok(self)
    }

    /// Where the FMUs' log messages go.
    pub fn log(mut self, sink: Arc<dyn LogSink>) -> Self {
        self.log = sink;
        self
    }

    /// The system description.
    pub fn spec(&self) -> &SystemSpec {
        &self.spec
    }

    /// The opened FMUs, one per component (shared ones repeated).
    pub fn fmus(&self) -> &[Arc<Fmu>] {
        &self.fmus
    }

    /// The timing and algorithm of every run.
    pub fn config(&self) -> &SimulationConfig {
        &self.config
    }

    /// The builder of one run: the description's components (on the shared FMUs), start values
    /// and connections, then the set's values (which override the description's).
    pub fn builder(&self, set: &ParameterSet) -> SystemBuilder {
        let mut builder = SystemBuilder::new()
            .name(&self.spec.name)
            .experiment(self.spec.experiment)
            .log(Arc::clone(&self.log));
        if let Some(options) = &self.host_options {
            builder = builder.host_options(options.clone());
        }
        for (component, fmu) in self.spec.components.iter().zip(&self.fmus) {
            builder = builder
                .component(&component.name, fmu)
                .decimation(component.decimation);
            // A component the system places in a host process runs there in every run, so that
            // one FMU that crashes fails its run, not the sweep. (In-process is no placement of
            // its own: `placements` may give every component a default.)
            if component.placement != crate::remote::Placement::InProcess {
                builder = builder.placement(&component.name, component.placement.clone());
            }
        }
        builder = self.placements.apply(builder);
        for component in &self.spec.components {
            for parameter in &component.parameters {
                builder = builder.parameter_spec(&component.name, parameter);
            }
        }
        for connection in &self.spec.connections {
            builder = builder.connect(
                &format!("{}.{}", connection.from.0, connection.from.1),
                &format!("{}.{}", connection.to.0, connection.to.1),
            );
        }
        for (name, value) in &set.values {
            builder = builder.parameter_text(name, value);
        }
        builder
    }

    /// Checks, before the first run, the names every run would resolve: each parameter of
    /// `set` and each metric's variable must name a variable of the system (a bare variable name
    /// in a system of one component), and each series `record` pattern must match one; the
    /// error is the one a run gives, with its "did you mean" suggestions.
    pub fn check_names(
        &self,
        set: Option<&ParameterSet>,
        metrics: &[Metric],
        record: &[String],
    ) -> Result<(), String> {
        for (name, _) in set.map_or(&[][..], |s| &s.values[..]) {
            let (c, info) = self
                .resolve(name)
                .map_err(|e| format!("parameter `{name}`: {e}"))?;
            // An output or the time would be refused by every run's build: refused once here.
            self.fmus[c]
                .settable(info.index)
                .map_err(|e| format!("parameter `{name}`: {e}"))?;
        }
        for metric in metrics {
            let (_, info) = self
                .resolve(&metric.variable)
                .map_err(|e| format!("metric `{}`: {e}", metric.label()))?;
            if info.base_type == model_description::BaseType::String {
                return Err(format!(
                    "metric `{}`: a String variable has no number to reduce",
                    metric.label()
                ));
            }
        }
        for pattern in record {
            let found = self.spec.components.iter().zip(&self.fmus).any(|(c, fmu)| {
                fmu.variables().any(|(v, _)| {
                    crate::record::matches(pattern, &format!("{}.{}", c.name, v.name))
                })
            });
            if !found {
                return Err(crate::error::RecordError::NoMatch(pattern.clone()).to_string());
            }
        }
        Ok(())
    }

    /// Checks every value of every set as a run's build would read it (a number of the
    /// variable's type, a Boolean, an enumeration item, finite): `Err((position, message))` at
    /// the first that no run could take, `position` the set's place in `sets`. A value the FMU
    /// itself refuses (out of its range) is still a failed run of its own.
    pub fn check_values<'a>(
        &self,
        sets: impl IntoIterator<Item = &'a ParameterSet>,
    ) -> Result<(), (usize, String)> {
        let mut resolved: HashMap<&str, (usize, crate::fmu::VariableInfo)> = HashMap::new();
        for (position, set) in sets.into_iter().enumerate() {
            for (name, text) in &set.values {
                let (c, info) = match resolved.get(name.as_str()) {
                    Some(found) => *found,
                    None => {
                        let found = self
                            .resolve(name)
                            .map_err(|e| (position, format!("parameter `{name}`: {e}")))?;
                        resolved.insert(name, found);
                        found
                    }
                };
                crate::system::builder::check_text_value(
                    self.fmus[c].description(),
                    info.index,
                    info.base_type,
                    text,
                )
                .map_err(|e| (position, format!("parameter `{name}`: {e}")))?;
            }
        }
        Ok(())
    }

    /// `instance.variable` (every dot tried as the separator; the variable alone in a system
    /// of one component) to its variable, or the builder's error with its suggestions.
    fn resolve(&self, reference: &str) -> Result<(usize, crate::fmu::VariableInfo), String> {
        use crate::system::builder::hint;
        let components = &self.spec.components;
        let mut first_known: Option<(usize, &str)> = None;
        for (dot, _) in reference.match_indices('.') {
            let (component, variable) = (&reference[..dot], &reference[dot + 1..]);
            if let Some(c) = components.iter().position(|c| c.name == component) {
                match self.fmus[c].variable(variable) {
                    Some(info) => return Ok((c, info)),
                    None if first_known.is_none() => first_known = Some((c, variable)),
                    None => {}
                }
            }
        }
        if components.len() == 1 && first_known.is_none() {
            return self.fmus[0]
                .variable(reference)
                .map(|info| (0, info))
                .ok_or_else(|| {
                    crate::BuildError::UnknownVariable {
                        component: components[0].name.clone(),
                        variable: reference.to_owned(),
                        hint: self.fmus[0].missing_variable_hint(reference),
                        origin: None,
                    }
                    .to_string()
                });
        }
        Err(match first_known {
            Some((c, variable)) => crate::BuildError::UnknownVariable {
                component: components[c].name.clone(),
                variable: variable.to_owned(),
                hint: self.fmus[c].missing_variable_hint(variable),
                origin: None,
            },
            None => crate::BuildError::UnknownComponent {
                reference: reference.to_owned(),
                hint: hint(
                    reference,
                    components.iter().zip(&self.fmus).flat_map(|(c, fmu)| {
                        fmu.variables()
                            .map(|(v, _)| format!("{}.{}", c.name, v.name))
                            .collect::<Vec<_>>()
                    }),
                ),
                origin: None,
            },
        }
        .to_string())
    }

    /// The unit of `instance.variable` from its FMU's model description (its own `unit`, else
    /// its declared type's), if it has one.
    pub fn unit(&self, reference: &str) -> Option<String> {
        for (at, _) in reference.match_indices('.') {
            let (component, variable) = (&reference[..at], &reference[at + 1..]);
            let Some(c) = self
                .spec
                .components
                .iter()
                .position(|c| c.name == component)
            else {
                continue;
            };
            let description = self.fmus[c].description();
            if let Some(v) = description
                .model_variables
                .iter()
                .find(|v| v.name == variable)
            {
                return crate::units::unit_of(description, v).map(str::to_owned);
            }
        }
        None
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunStatus {
    /// It reached the stop time.
    Ok,
    /// An FMU terminated the simulation early (`fmi2Discard` with `fmi2Terminated`); the metrics
    /// cover the run up to there.
    Terminated {
        /// The component.
        component: String,
        /// The time reached.
        time: f64,
    },
    /// Building, initializing, stepping or recording failed: the error.
    Failed(String),
    /// The sweep was interrupted during this run (it is not a finished run).
    Interrupted,
}

impl RunStatus {
    /// `ok`, `terminated`, `failed` or `interrupted`, as in the summary's `status` column.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::Terminated { .. } => "terminated",
            Self::Failed(_) => "failed",
            Self::Interrupted => "interrupted",
        }
    }

    /// The error or termination message (empty for `ok`).
    pub fn message(&self) -> String {
        match self {
            Self::Ok | Self::Interrupted => String::new(),
            Self::Terminated { component, time } => {
                format!("component `{component}` terminated the simulation at t = {time}")
            }
            Self::Failed(error) => error.clone(),
        }
    }

    /// Whether the run finished (one that `--resume` need not repeat).
    pub fn is_finished(&self) -> bool {
        !matches!(self, Self::Interrupted)
    }
}

/// The result of one run.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The run's index in the sweep's list of sets.
    pub index: usize,
    /// How it ended.
    pub status: RunStatus,
    /// The metrics' values in the order asked (NaN where the run failed before computing them).
    pub metrics: Vec<f64>,
    /// Wall-clock seconds of the run itself: building its instances, initializing, stepping,
    /// terminating (and writing its series, if asked).
    pub seconds: f64,
    /// Where its series is, if recorded (the `.partial` file if the run did not finish).
    pub series: Option<PathBuf>,
    /// Whether it ran on instances of an earlier run, after `fmi2Reset` (else on instances
    /// made for it by `fmi2Instantiate`).
    pub reused: bool,
}

/// What to do with each run.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// The figures of merit.
    pub metrics: Vec<Metric>,
    /// Worker threads (0 = the available parallelism).
    pub jobs: usize,
    /// Stops the sweep: no new run starts, the runs in progress stop after their current step
    /// and are reported as [`RunStatus::Interrupted`].
    pub interrupt: Option<Interrupt>,
    /// Write every run's series as CSV into this directory (`run_NNNNN.csv`, streamed).
    pub series_dir: Option<PathBuf>,
    /// Which variables the series files hold (default: every output).
    pub series: RecordOptions,
    /// Whether a worker runs its next set on the instances of its last run, after `fmi2Reset`,
    /// instead of instantiating the system again (default: true). Only after a run that
    /// finished (`ok` or `terminated`); a run on reset instances that fails is run again on
    /// fresh ones, so that its row is the one a fresh run gives. Off, every run instantiates
    /// its components and frees them at its end, for an FMU whose `fmi2Reset` does not restore
    /// all it should (see [`run_reusing`]).
    pub reuse: bool,
}

impl Default for SweepOptions {
    fn default() -> Self {
        Self {
            metrics: Vec::new(),
            jobs: 0,
            interrupt: None,
            series_dir: None,
            series: RecordOptions::default(),
            reuse: true,
        }
    }
}

/// The series file of run `index` in `dir`.
pub fn series_path(dir: &Path, index: usize) -> PathBuf {
    dir.join(format!("run_{index:05}.csv"))
}

/// The metrics plus, optionally, a CSV series: one recorder for the run.
struct RunRecorder {
    metrics: MetricsRecorder,
    series: Option<CsvRecorder>,
}

impl Recorder for RunRecorder {
    // The series file's rows, written out at an interrupt like a run's.
    fn flusher(&self) -> Option<crate::record::RowFlusher> {
        self.series.as_ref().map(CsvRecorder::flusher)
    }

    fn start(&mut self, system: &mut System) -> Result<(), RecordError> {
        self.metrics.start(system)?;
        if let Some(series) = &mut self.series {
            series.start(system)?;
        }
        Ok(())
    }

    fn record(&mut self, system: &mut System, tick: u64) -> Result<(), RecordError> {
        self.metrics.record(system, tick)?;
        if let Some(series) = &mut self.series {
            series.record(system, tick)?;
        }
        Ok(())
    }

    fn end_early(&mut self, system: &mut System, tick: u64) -> Result<(), RecordError> {
        // The metrics took every tick already.
        match &mut self.series {
            Some(series) => series.end_early(system, tick),
            None => Ok(()),
        }
    }

    fn finish(&mut self) -> Result<(), RecordError> {
        match &mut self.series {
            Some(series) => series.finish(),
            None => Ok(()),
        }
    }

    fn complete(&mut self) -> Result<(), RecordError> {
        match &mut self.series {
            Some(series) => series.complete(),
            None => Ok(()),
        }
    }
}

/// Runs one set on instances made for it: builds the system on the shared FMUs, runs it,
/// reduces it.
pub fn run_one(
    system: &SweepSystem,
    index: usize,
    set: &ParameterSet,
    options: &SweepOptions,
) -> RunOutcome {
    let started = Instant::now();
    let (mut outcome, built) = attempt(system, None, index, set, options, started);
    // Freeing the instances is part of the run.
    drop(built);
    outcome.seconds = started.elapsed().as_secs_f64();
    outcome
}

/// The instances a worker keeps from one run to the next (see [`run_reusing`]); none at first.
#[derive(Debug, Default)]
pub struct Instances {
    kept: Option<Kept>,
}

/// A system that finished a run, with what its next set needs to replace the last one's values.
#[derive(Debug)]
struct Kept {
    system: System,
    /// The parameter names of the set it last ran, in order.
    names: Vec<String>,
    /// How the builder parsed each of those values (by the variable's type).
    kinds: Vec<Kind>,
    /// Where that set's values start among the system's start values: the builder resolved the
    /// description's parameters first, then the set's, in order (see [`SweepSystem::builder`]).
    base: usize,
}

/// The type a set's text is parsed as, as the builder's `parameter_text` does for a variable
/// that is not an Enumeration.
#[derive(Debug, Clone, Copy)]
enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

impl Kind {
    /// `text` as the builder reads it for a variable of this kind (its `typed_value`); `None`
    /// where the builder reports an error, which a fresh build then reports in its words.
    fn parse(self, text: &str) -> Option<Value> {
        let text = text.trim();
        match self {
            Self::Real => text.parse::<f64>().ok().map(Value::Real),
            Self::Integer => text.parse::<i32>().ok().map(Value::Integer),
            Self::Boolean => match text {
                "true" | "1" => Some(Value::Boolean(true)),
                "false" | "0" => Some(Value::Boolean(false)),
                _ => None,
            },
            Self::String => Some(Value::String(text.to_owned())),
        }
    }
}

impl Kept {
    /// `system`, which ran `set`, kept for the next set; `None` if a set's values could not be
    /// put in without the builder: an Enumeration parameter (item names are resolved by the
    /// builder only), or start values not laid out as the builder does.
    fn new(system: System, set: &ParameterSet) -> Option<Self> {
        let base = system.parameters.len().checked_sub(set.values.len())?;
        let mut kinds = Vec::with_capacity(set.values.len());
        for parameter in &system.parameters[base..] {
            kinds.push(match parameter.value {
                Value::Real(_) => Kind::Real,
                Value::Boolean(_) => Kind::Boolean,
                Value::String(_) => Kind::String,
                Value::Integer(_) => {
                    let slave = &system.components[parameter.component].slave;
                    let variable = parameter
                        .reference
                        .strip_prefix(slave.name())?
                        .strip_prefix('.')?;
                    let info = slave.fmu().variable(variable)?;
                    let declared = &slave.fmu().description().model_variables.get(info.index)?;
                    if matches!(declared.value, VariableValue::Enumeration { .. }) {
                        return None;
                    }
                    Kind::Integer
                }
            });
        }
        Some(Self {
            system,
            names: set.values.iter().map(|(name, _)| name.clone()).collect(),
            kinds,
            base,
        })
    }

    /// The system reset for `set`, or `None` (and the instances freed) if it cannot be: other
    /// parameter names, a value the builder would refuse, an `fmi2Reset` that failed.
    fn reset_for(mut self, set: &ParameterSet) -> Option<System> {
        if self.names.len() != set.values.len()
            || self.names.iter().zip(&set.values).any(|(a, (b, _))| a != b)
        {
            return None;
        }
        let mut values = Vec::with_capacity(set.values.len());
        for (i, ((_, text), kind)) in set.values.iter().zip(&self.kinds).enumerate() {
            values.push((self.base + i, kind.parse(text)?));
        }
        self.system.reset_with(values).ok()?;
        Some(self.system)
    }
}

/// Runs one set, on `instances`' system when there is one and `options.reuse` is on, and
/// keeps the system there for the next set if the run finished (`ok` or `terminated`).
///
/// A reused system is made the one a fresh build gives (see `System::reset_with`): every
/// component `fmi2Reset`, the set's values in place of the last set's, the exchange buffers
/// laid out anew; initialization then sets every start value as on a fresh build. The run is
/// then the run of fresh instances if the FMUs' `fmi2Reset` restores what `fmi2Instantiate`
/// gives, as FMI 2.0 requires. Where the reuse cannot be (the reset fails, a value the builder
/// would refuse, other parameter names, an Enumeration parameter), the instances are freed and
/// the set runs on new ones; a run on reset instances that fails is run again on new ones, so
/// a failure in a row is never one of reuse. A failed or interrupted run's instances are never
/// kept (after `fmi2Fatal` an instance may not even be reset).
pub fn run_reusing(
    system: &SweepSystem,
    instances: &mut Instances,
    index: usize,
    set: &ParameterSet,
    options: &SweepOptions,
) -> RunOutcome {
    let started = Instant::now();
    let reset = match instances.kept.take() {
        Some(kept) if options.reuse => kept.reset_for(set),
        _ => None,
    };
    let (mut outcome, mut back) = match reset {
        Some(reset) => {
            let (outcome, back) = attempt(system, Some(reset), index, set, options, started);
            if matches!(outcome.status, RunStatus::Failed(_)) {
                drop(back);
                attempt(system, None, index, set, options, started)
            } else {
                (outcome, back)
            }
        }
        None => attempt(system, None, index, set, options, started),
    };
    if options.reuse && matches!(outcome.status, RunStatus::Ok | RunStatus::Terminated { .. }) {
        instances.kept = back.take().and_then(|system| Kept::new(system, set));
    }
    // The instances not kept are freed within the run's time, as a fresh run's are.
    drop(back);
    outcome.seconds = started.elapsed().as_secs_f64();
    outcome
}

/// One run of `set` on `reset` (a system [`Kept::reset_for`] it) or, if `None`, on a system
/// built for it; the outcome (its time counted from `started`) and the system after the run
/// (`None` if it could not be built or the run panicked).
fn attempt(
    system: &SweepSystem,
    reset: Option<System>,
    index: usize,
    set: &ParameterSet,
    options: &SweepOptions,
    started: Instant,
) -> (RunOutcome, Option<System>) {
    let reused = reset.is_some();
    let series = match &options.series_dir {
        Some(dir) => match CsvRecorder::create(&series_path(dir, index), options.series.clone()) {
            Ok(recorder) => Some(recorder),
            Err(error) => {
                let outcome = RunOutcome {
                    index,
                    status: RunStatus::Failed(error.to_string()),
                    metrics: vec![f64::NAN; options.metrics.len()],
                    seconds: started.elapsed().as_secs_f64(),
                    series: None,
                    reused,
                };
                return (outcome, reset);
            }
        },
        None => None,
    };
    let mut recorder = RunRecorder {
        metrics: MetricsRecorder::new(options.metrics.clone()),
        series,
    };
    let result = std::panic::catch_unwind(AssertUnwindSafe(
        || -> (Result<crate::run::RunSummary, OrchestratorError>, Option<System>) {
            let built = match reset {
                Some(reset) => reset,
                None => match system.builder(set).build() {
                    Ok(built) => built,
                    Err(error) => return (Err(error.into()), None),
                },
            };
            let mut simulation = match Simulation::new(built, &system.config) {
                Ok(simulation) => simulation,
                Err(error) => return (Err(error), None),
            };
            // The coupling loop the system declares, as `orchestrator run` uses it: a sweep
            // computes what a run of each set computes.
            if let Some(coupling) = &system.spec.coupling
                && let Err(error) = simulation.set_coupling(coupling.clone())
            {
                return (Err(error), Some(simulation.system_mut().take()));
            }
            if let Some(interrupt) = &options.interrupt {
                simulation.set_interrupt(interrupt.clone());
            }
            // An FMU's exit() is reported with its component and call, and the process then
            // ends (status 3) without unwinding: the hook removes what the sweep unpacked.
            simulation.set_call_tracking(true);
            // The run's own FMUs too: a once-per-process FMU runs from a copy of its own.
            let mut temporary = system.temporary.clone();
            for dir in simulation.system().unpacked_dirs() {
                crate::system::add_once(&mut temporary, &dir);
            }
            simulation.set_abort_hook(Arc::new(move |_message: &str| {
                for dir in &temporary {
                    // Best effort: the process is ending.
                    let _ = std::fs::remove_dir_all(dir);
                }
            }));
            let result = simulation.run(&mut recorder);
            (result, Some(simulation.system_mut().take()))
        },
    ));
    let (result, back) = match result {
        Ok((result, back)) => (Ok(result), back),
        Err(panic) => (Err(panic), None),
    };
    let status = match result {
        Ok(Ok(summary)) => match summary.terminated_by {
            None => RunStatus::Ok,
            Some(component) => RunStatus::Terminated {
                component,
                time: summary.stop_time,
            },
        },
        Ok(Err(OrchestratorError::Interrupted { .. })) => RunStatus::Interrupted,
        Ok(Err(error)) => RunStatus::Failed(error.to_string()),
        Err(panic) => RunStatus::Failed(format!(
            "the run panicked: {}",
            panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("(no message)")
        )),
    };
    let metrics = match status {
        RunStatus::Ok | RunStatus::Terminated { .. } => recorder.metrics.values(),
        _ => vec![f64::NAN; options.metrics.len()],
    };
    let outcome = RunOutcome {
        index,
        status,
        metrics,
        seconds: started.elapsed().as_secs_f64(),
        series: recorder
            .series
            .as_ref()
            .map(|s| s.current_path().to_path_buf()),
        reused,
    };
    (outcome, back)
}

/// The number of workers for `jobs` (0 = available parallelism) and `runs` runs.
pub fn workers(jobs: usize, runs: usize) -> usize {
    let jobs = if jobs == 0 {
        std::thread::available_parallelism().map_or(1, usize::from)
    } else {
        jobs
    };
    jobs.min(runs).max(1)
}

/// The one scheduler of many runs (the sweep's and the `paper` crate's): calls `work(k,
/// &items[k])` for every item on [`workers`]`(jobs, items.len())` threads and `done(k, result)`
/// on the calling thread as each ends, in completion order.
///
/// The workers take the next item from a shared counter, so a slow item holds up only its own
/// worker. With one worker the items run on the calling thread, in order, no thread started.
/// Once `interrupt` is requested no item starts (the ones in progress finish and are passed to
/// `done`; an item that polls the same token can stop early). A panic in `work` ends its worker
/// and is raised again here after the other workers are done.
pub fn parallel<T, R>(
    jobs: usize,
    items: &[T],
    interrupt: Option<&Interrupt>,
    work: impl Fn(usize, &T) -> R + Sync,
    done: impl FnMut(usize, R),
) where
    T: Sync,
    R: Send,
{
    parallel_with(
        jobs,
        items,
        interrupt,
        || (),
        |(), k, item| work(k, item),
        done,
    );
}

/// [`parallel`] with a state per worker: `state()` makes it on the worker's thread before its
/// first item, `work` gets it with every item the worker runs, and it is dropped on that thread
/// when the worker ends (a sweep keeps its worker's instances there between runs, and an FMU
/// instance is freed on the thread that made it).
pub fn parallel_with<T, R, S>(
    jobs: usize,
    items: &[T],
    interrupt: Option<&Interrupt>,
    state: impl Fn() -> S + Sync,
    work: impl Fn(&mut S, usize, &T) -> R + Sync,
    mut done: impl FnMut(usize, R),
) where
    T: Sync,
    R: Send,
{
    let stopped = || interrupt.is_some_and(|i| i.requested().is_some());
    let workers = workers(jobs, items.len());
    if workers == 1 {
        let mut state = state();
        for (k, item) in items.iter().enumerate() {
            if stopped() {
                return;
            }
            done(k, work(&mut state, k, item));
        }
        return;
    }
    let next = AtomicUsize::new(0);
    let (sender, receiver) = mpsc::channel::<(usize, R)>();
    std::thread::scope(|scope| {
        for _ in 0..workers {
            let sender = sender.clone();
            let (next, state, work) = (&next, &state, &work);
            scope.spawn(move || {
                let mut state = state();
                while !stopped() {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(item) = items.get(k) else {
                        return;
                    };
                    if sender.send((k, work(&mut state, k, item))).is_err() {
                        return;
                    }
                }
            });
        }
        drop(sender);
        for (k, result) in receiver {
            done(k, result);
        }
    });
}

/// Runs `sets` (`(index, set)`) through [`parallel_with`], each worker with its own
/// [`Instances`] (see [`run_reusing`]), calling `done` on the calling thread as each run ends
/// (in completion order). A run that fails is reported like any other; after an interrupt no
/// new run starts and the runs in progress report [`RunStatus::Interrupted`].
pub fn run_sets(
    system: &SweepSystem,
    sets: &[(usize, ParameterSet)],
    options: &SweepOptions,
    done: &mut dyn FnMut(RunOutcome),
) {
    parallel_with(
        options.jobs,
        sets,
        options.interrupt.as_ref(),
        Instances::default,
        |instances, _, (index, set)| run_reusing(system, instances, *index, set, options),
        |_, outcome| done(outcome),
    );
}

/// What a sweep did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SweepReport {
    /// Sets in the sweep.
    pub total: usize,
    /// Sets skipped because the summary already had them (`resume`).
    pub skipped: usize,
    /// Runs executed and finished now (any status but interrupted).
    pub executed: usize,
    /// Of those, failed ones.
    pub failed: usize,
    /// Of those, the ones run on the instances of an earlier run after `fmi2Reset` (the others
    /// instantiated their components).
    pub reused: usize,
    /// Runs stopped by an interrupt (not in the summary).
    pub interrupted: usize,
    /// Sum of the runs' own times ([`RunOutcome::seconds`]).
    pub run_seconds: f64,
    /// Wall-clock time of the whole sweep, from before the summary is opened to after the last
    /// row is written.
    pub wall_seconds: f64,
    /// Worker threads used.
    pub workers: usize,
}

/// Runs `sets` and writes the summary at `path`, a row per finished run as it ends.
///
/// With `resume`, an existing summary at `path` (same columns) is continued: the sets that have
/// a row there are not run again. Without it, `path` is created anew. `progress` is called on
/// the calling thread after each run with the outcome and the report so far.
pub fn run_to_summary(
    system: &SweepSystem,
    sets: &[ParameterSet],
    options: &SweepOptions,
    path: &Path,
    resume: bool,
    progress: &mut dyn FnMut(&RunOutcome, &SweepReport),
) -> Result<SweepReport, summary::SummaryError> {
    let started = Instant::now();
    let parameters: Vec<String> = sets
        .first()
        .map(|s| s.values.iter().map(|(n, _)| n.clone()).collect())
        .unwrap_or_default();
    let labels: Vec<String> = options.metrics.iter().map(Metric::label).collect();
    let mut done = if resume && path.exists() {
        summary::finished(path, &parameters)?
    } else {
        Default::default()
    };
    let mut writer = summary::SummaryWriter::open(path, &parameters, &labels, resume)?;
    let pending: Vec<(usize, ParameterSet)> = sets
        .iter()
        .enumerate()
        .filter(|(_, set)| match done.get_mut(&summary::key(set)) {
            // One finished row stands for one of the sets with these values.
            Some(count) if *count > 0 => {
                *count -= 1;
                false
            }
            _ => true,
        })
        .map(|(i, set)| (i, set.clone()))
        .collect();
    let mut report = SweepReport {
        total: sets.len(),
        skipped: sets.len() - pending.len(),
        workers: workers(options.jobs, pending.len()),
        ..SweepReport::default()
    };
    let mut write_error = None;
    let mut written = report.skipped;
    run_sets(system, &pending, options, &mut |outcome| {
        if !outcome.status.is_finished() {
            report.interrupted += 1;
        } else {
            report.executed += 1;
            report.run_seconds += outcome.seconds;
            if matches!(outcome.status, RunStatus::Failed(_)) {
                report.failed += 1;
            }
            if outcome.reused {
                report.reused += 1;
            }
            if write_error.is_none() {
                match writer.write(&sets[outcome.index], &outcome) {
                    Ok(()) => written += 1,
                    Err(error) => {
                        // A full disk: no row could be kept, so no more runs start.
                        if let Some(interrupt) = &options.interrupt {
                            interrupt.request();
                        }
                        write_error = Some(error);
                    }
                }
            }
        }
        progress(&outcome, &report);
    });
    if let Some(mut error) = write_error {
        error.message = format!(
            "{}; the {written} runs written before it are in the summary, and --resume runs the \
             others once it can be written",
            error.message
        );
        return Err(error);
    }
    report.wall_seconds = started.elapsed().as_secs_f64();
    Ok(report)
}
