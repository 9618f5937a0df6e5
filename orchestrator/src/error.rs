//! Typed errors, grouped by who has to act: the user ([`ErrorKind::BadInput`]: a file, a name, a
//! number is wrong) or the FMU ([`ErrorKind::FmuFailure`]: a call returned Error/Fatal/Discard).
//! The CLI maps the kinds to exit codes.

use std::io;
use std::path::PathBuf;

use fmi2_import::{FmiError, ImportError};
use model_description::{BaseType, Causality, ParseError};

use crate::spec::Origin;

/// Who is to blame for an error; decides the CLI exit code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// A file, name, option or number given by the user is wrong (exit code 2).
    BadInput,
    /// An FMU returned a failing status or broke its contract (exit code 3).
    FmuFailure,
    /// Anything else, e.g. the result file cannot be written or is locked by another run (exit
    /// code 1).
    Other,
    /// The run was stopped by a signal or [`Interrupt::request`](crate::interrupt::Interrupt)
    /// (exit code 128 + signal: 130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP).
    Interrupted,
}

/// `"file:line: "` for errors that came from a system file, empty for programmatic systems.
pub(crate) fn at(origin: &Option<Origin>) -> String {
    match origin {
        Some(origin) if !origin.file.is_empty() => format!("{origin}: "),
        _ => String::new(),
    }
}

/// Opening an `.fmu`: unpacking, reading modelDescription.xml, checking it, loading the binary.
#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    /// The archive is unreadable or unsafe (corrupt zip, `..` entries, too large, ...).
    #[error(transparent)]
    Archive(#[from] ImportError),
    /// modelDescription.xml is malformed or of an unsupported FMI version.
    #[error("FMU {}: modelDescription.xml {source}", fmu.display())]
    ModelDescription {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// Where and why parsing failed.
        source: ParseError,
    },
    /// The FMU is well-formed but cannot be co-simulated here (Model Exchange only, ...).
    #[error("FMU {}: {reason}", fmu.display())]
    Unsupported {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// What is missing.
        reason: String,
    },
    /// The shared library is missing, for another platform, or not loadable.
    #[error(transparent)]
    Load(FmiError),
}

impl FmuError {
    /// The same error naming the FMU `shown` (see [`ComponentSpec::shown_as`](crate::spec::ComponentSpec))
    /// where it names the file.
    pub(crate) fn shown_as(self, shown: &std::path::Path) -> Self {
        match self {
            Self::ModelDescription { source, .. } => Self::ModelDescription {
                fmu: shown.to_path_buf(),
                source,
            },
            Self::Unsupported { reason, .. } => Self::Unsupported {
                fmu: shown.to_path_buf(),
                reason,
            },
            other => other,
        }
    }
}

/// Turning a system description into a runnable [`System`](crate::System).
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// The system has no component.
    #[error("the system has no components")]
    Empty,
    /// The coupling loop's options do not fit the system.
    #[error("coupling: {0}")]
    Coupling(String),
    /// Two components share a name.
    #[error("{}component name `{component}` is used twice", at(origin))]
    DuplicateComponent {
        /// The name.
        component: String,
        /// Where the second one was declared.
        origin: Option<Origin>,
    },
    /// A component's FMU could not be opened.
    #[error("{}component `{component}`: {source}", at(origin))]
    Fmu {
        /// The component.
        component: String,
        /// Where it was declared.
        origin: Option<Origin>,
        /// Why.
        source: FmuError,
    },
    /// `fmi2Instantiate` failed (for example a GUID mismatch).
    #[error("{}component `{component}` of {}: {source}", at(origin), .fmu.display())]
    Instantiate {
        /// The component.
        component: String,
        /// Its FMU file.
        fmu: PathBuf,
        /// Where the component was declared.
        origin: Option<Origin>,
        /// The importer's error.
        source: FmiError,
    },
    /// A decimation factor of 0.
    #[error("{}component `{component}`: decimation must be at least 1", at(origin))]
    InvalidDecimation {
        /// The component.
        component: String,
        /// Where it was declared.
        origin: Option<Origin>,
    },
    /// `instance.variable` names no component.
    #[error("{}`{reference}` names no component of the system{hint}", at(origin))]
    UnknownComponent {
        /// The reference as written.
        reference: String,
        /// `; did you mean ...?` with the closest names, or empty.
        hint: String,
        /// Where it was written.
        origin: Option<Origin>,
    },
    /// The component has no variable of that name.
    #[error(
        "{}component `{component}` has no variable `{variable}`{hint}",
        at(origin)
    )]
    UnknownVariable {
        /// The component.
        component: String,
        /// The variable name.
        variable: String,
        /// `; did you mean ...?` with the closest names, or empty.
        hint: String,
        /// Where it was referenced.
        origin: Option<Origin>,
    },
    /// A connection starts at something that is not an output, or ends at something that is not
    /// an input.
    #[error(
        "{}connection {role} `{component}.{variable}` has causality {causality}, expected {expected}",
        at(origin)
    )]
    WrongCausality {
        /// `"source"` or `"destination"`.
        role: &'static str,
        /// The component.
        component: String,
        /// The variable.
        variable: String,
        /// Its causality.
        causality: Causality,
        /// What the role requires.
        expected: &'static str,
        /// Where the connection was declared.
        origin: Option<Origin>,
    },
    /// Source and destination have different base types.
    #[error(
        "{}cannot connect {from} ({from_type:?}) to {to} ({to_type:?}): types differ",
        at(origin)
    )]
    TypeMismatch {
        /// `component.variable` of the source.
        from: String,
        /// Its type.
        from_type: BaseType,
        /// `component.variable` of the destination.
        to: String,
        /// Its type.
        to_type: BaseType,
        /// Where the connection was declared.
        origin: Option<Origin>,
    },
    /// String connections are not exchanged by this master (they would allocate every step).
    #[error(
        "{}cannot connect {from} to {to}: String connections are not supported",
        at(origin)
    )]
    StringConnection {
        /// `component.variable` of the source.
        from: String,
        /// `component.variable` of the destination.
        to: String,
        /// Where the connection was declared.
        origin: Option<Origin>,
    },
    /// The units of a Real connection measure different quantities.
    #[error(
        "{}cannot connect {from} [{from_unit}] to {to} [{to_unit}]: {detail}",
        at(origin)
    )]
    UnitMismatch {
        /// `component.variable` of the source.
        from: String,
        /// Its unit.
        from_unit: String,
        /// `component.variable` of the destination.
        to: String,
        /// Its unit.
        to_unit: String,
        /// Why they cannot be converted.
        detail: String,
        /// Where the connection was declared.
        origin: Option<Origin>,
    },
    /// An input is the destination of two connections.
    #[error("{}input {input} is connected twice", at(origin))]
    DuplicateInput {
        /// `component.variable`.
        input: String,
        /// Where the second connection was declared.
        origin: Option<Origin>,
    },
    /// A parameter value does not fit its variable.
    #[error("{}parameter {reference}: {detail}", at(origin))]
    InvalidParameter {
        /// `component.variable`.
        reference: String,
        /// What is wrong.
        detail: String,
        /// Where it was given.
        origin: Option<Origin>,
    },
    /// An explicit step order does not name every component exactly once.
    #[error("step order {order:?}: {detail}")]
    InvalidOrder {
        /// The order as given.
        order: Vec<String>,
        /// What is wrong (unknown, repeated or missing components).
        detail: String,
    },
    /// An explicit Gauss-Seidel order steps a consumer before the producer of a
    /// direct-feedthrough output it reads.
    #[error(
        "step order {order:?} steps `{consumer}` before `{producer}`, but {output} depends \
         directly on inputs of `{producer}` (direct feedthrough) and is connected to {input}; \
         `{producer}` must come first"
    )]
    OrderAgainstFeedthrough {
        /// The order as given.
        order: Vec<String>,
        /// The component that must step first.
        producer: String,
        /// The component stepped too early.
        consumer: String,
        /// `producer.variable`, the direct-feedthrough output.
        output: String,
        /// `consumer.variable`, the input it feeds.
        input: String,
    },
    /// Gauss-Seidel cannot order a cycle of direct-feedthrough dependencies.
    #[error("algebraic loop (direct feedthrough cycle): {}", cycle.join(" -> "))]
    AlgebraicLoop {
        /// The variables of the cycle, `component.variable`, first repeated at the end.
        cycle: Vec<String>,
    },
}

/// Writes one line to standard error, ignoring a failure: with stderr closed (`2>&1 | head`), a
/// message must not turn into a panic of the process that writes it (a finished run into exit
/// 101, a `serve` connection into a thread that never tells its master how the host ended).
/// The CLI's messages and the library's own go through here.
pub fn note(line: std::fmt::Arguments<'_>) {
    use std::io::Write as _;
    let line = line.to_string();
    let _ = writeln!(std::io::stderr().lock(), "{}", printable(&line));
}

/// `text` as a terminal may show it: every control character but newline and tab written as
/// its escape (`\u{1b}`, `\r`). Messages and `info` quote names, descriptions and log text
/// from the files they read; an escape sequence in a model description must not be able to
/// rewrite the screen, retitle the window or hide the lines above it.
pub fn printable(text: &str) -> std::borrow::Cow<'_, str> {
    let escaped = |c: char| c.is_control() && c != '\n' && c != '\t';
    if !text.contains(escaped) {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        if escaped(c) {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    std::borrow::Cow::Owned(out)
}

/// An FMU's reported last successful time, as messages show it.
struct LastTime(Option<f64>);

impl std::fmt::Display for LastTime {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            Some(t) => write!(f, "last successful time {}", Num(t)),
            None => f.write_str("no last successful time reported"),
        }
    }
}

/// A number as messages show it (`0.002`, `1e-300`): the model-description crate's `Short`,
/// shared with the export layer.
pub use model_description::Short as Num;

/// The most base steps one run may take: 2^53, beyond which the step index no longer converts
/// to an `f64` exactly (and no run of that length ends).
pub const MAX_STEPS: u64 = 1 << 53;

/// Timing that cannot be run.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// Step size not positive or not finite.
    #[error("step size {} must be positive and finite", Num(*.0))]
    InvalidStep(f64),
    /// A start or stop time that is NaN or infinite.
    #[error("{what} {} must be finite", Num(*value))]
    NonFiniteTime {
        /// "start time" or "stop time".
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// Stop time before start time.
    #[error("stop time {} must not be before start time {}", Num(*stop), Num(*start))]
    InvalidInterval {
        /// Start time.
        start: f64,
        /// Stop time.
        stop: f64,
    },
    /// The step is too small for `f64` to tell the time stamps apart at the times of the run.
    #[error(
        "step size {} is below the resolution of time stamps at t = {} (there `t + step - t` \
         is {}): use a larger step or a start time nearer 0",
        Num(*step), Num(*time), Num(*resolved)
    )]
    StepBelowResolution {
        /// Base step.
        step: f64,
        /// The largest time magnitude of the run.
        time: f64,
        /// What `(time + step) - time` comes out as.
        resolved: f64,
    },
    /// More base steps than [`MAX_STEPS`].
    #[error(
        "(stop - start) / step = ({} - {}) / {} = {} steps, more than the limit of 2^53",
        Num(*stop), Num(*start), Num(*step), Num(*steps)
    )]
    TooManySteps {
        /// Start time.
        start: f64,
        /// Stop time.
        stop: f64,
        /// Base step.
        step: f64,
        /// The step count.
        steps: f64,
    },
    /// `(stop - start) / step` is not an integer.
    #[error(
        "(stop - start) / step = ({} - {}) / {} = {} is not an integer number of steps",
        Num(*stop), Num(*start), Num(*step), Num(*ratio)
    )]
    NonIntegralSteps {
        /// Start time.
        start: f64,
        /// Stop time.
        stop: f64,
        /// Base step.
        step: f64,
        /// The ratio found.
        ratio: f64,
    },
    /// Tolerance not positive or not finite.
    #[error("tolerance {} must be positive and finite", Num(*.0))]
    InvalidTolerance(f64),
}

/// An FMU failed while the system was initialised or stepped.
#[derive(Debug, thiserror::Error)]
pub enum StepError {
    /// A call returned Error/Fatal (or was refused); the importer's error names instance,
    /// function, status and the message the FMU logged.
    #[error("t = {time}: {source} [FMU {}]", fmu.display())]
    Fmi {
        /// The component (instance) name.
        component: String,
        /// Its `.fmu` file.
        fmu: PathBuf,
        /// Communication point at which the call was made.
        time: f64,
        /// The importer's error.
        source: FmiError,
    },
    /// An algebraic loop had no solution the coupling loop's solver could find.
    #[error(
        "t = {time}: the algebraic loop through {} did not converge (largest relative change {residual:e}); loosen the loop tolerance, or check that the loop has a solution",
        inputs.join(", ")
    )]
    AlgebraicLoop {
        /// The loop's inputs, `instance.variable`.
        inputs: Vec<String>,
        /// Communication point.
        time: f64,
        /// The last relative change of the inputs.
        residual: f64,
    },
    /// `fmi2DoStep` returned `fmi2Discard` (FMI 3.0: `fmi3Discard`, or an early return) where the
    /// step cannot be retried shorter: under a fixed-step master, or the error-controlled step
    /// without rollback or at its base step.
    #[error(
        "t = {time}: {} of instance `{component}` ({}) {} ({}); the step cannot be retried shorter (a fixed-step master, the error-controlled step without rollback, or a step of one base step already)",
        if *.fmi3 { "fmi3DoStep" } else { "fmi2DoStep" },
        .fmu.display(),
        if *.fmi3 { "returned fmi3Discard or returned early" } else { "returned fmi2Discard" },
        LastTime(*.last_successful_time)
    )]
    Discard {
        /// The component.
        component: String,
        /// Its FMU file.
        fmu: std::path::PathBuf,
        /// Whether it is an FMI 3.0 FMU.
        fmi3: bool,
        /// Communication point at which the step started.
        time: f64,
        /// What the FMU reported.
        last_successful_time: Option<f64>,
    },
    /// `fmi2DoStep` returned `fmi2Discard` and `fmi2GetBooleanStatus(fmi2Terminated)` is true
    /// (FMI 3.0: `fmi3DoStep` set `terminateSimulation`): the FMU ended the simulation.
    /// [`Simulation::run`](crate::Simulation::run) ends normally at `time`, the last
    /// communication point every component completed: the start of the refused step, or, when
    /// the FMU's last successful time is the end of its step, the end of that tick (the tick is
    /// finished and recorded first). Only a caller of
    /// [`Simulation::step`](crate::Simulation::step) sees this error.
    #[error(
        "t = {time}: component `{component}` terminated the simulation (its step asked to end \
         it: fmi2Terminated, or FMI 3.0 terminateSimulation; {})",
        LastTime(*.last_successful_time)
    )]
    Terminated {
        /// The component.
        component: String,
        /// The end of the run: where the refused step started, or the end of a completed one.
        time: f64,
        /// What the FMU reported.
        last_successful_time: Option<f64>,
    },
    /// The FMU refused a start value; the importer's error carries the reason the FMU logged.
    /// With `fmi2Discard` or `fmi2Error` (the value is out of the FMU's range) this is bad
    /// input, with `fmi2Fatal` an FMU failure.
    #[error("start value {reference} = {value} refused: {source}")]
    Parameter {
        /// `component.variable`.
        reference: String,
        /// The value given.
        value: String,
        /// The importer's error.
        source: FmiError,
    },
    /// A component published a NaN or infinite output (see
    /// [`NonFinite`](crate::system::NonFinite)).
    #[error(
        "t = {time}: output `{component}.{variable}` is {value}; stopped (use --on-non-finite \
         warn or ignore to go on)"
    )]
    NonFinite {
        /// The component.
        component: String,
        /// The variable.
        variable: String,
        /// Communication point at which the value was published.
        time: f64,
        /// The value (NaN, inf or -inf).
        value: f64,
    },
}

impl StepError {
    /// Whether this is an FMU ending the simulation early (`fmi2Discard` with
    /// `fmi2Terminated = true`), which a run treats as a normal end.
    pub fn is_termination(&self) -> bool {
        matches!(self, Self::Terminated { .. })
    }

    /// Whether an FMU refused a step it may be asked again from a saved state: `fmi2DoStep`
    /// (or `fmi3DoStep`) returned Discard without ending the simulation, or Error. FMI 2.0 lets
    /// a master restore an FMU state after either and try again (a Fatal status, a crashed host
    /// or a timed-out call is never retried).
    pub fn is_refused_step(&self) -> bool {
        match self {
            Self::Discard { .. } => true,
            Self::Fmi {
                source:
                    FmiError::Status {
                        function, status, ..
                    },
                ..
            } => {
                matches!(*function, "fmi2DoStep" | "fmi3DoStep")
                    && *status == fmi2_import::fmi2Status::fmi2Error
            }
            _ => false,
        }
    }
}

/// Calls by name on a [`Slave`](crate::Slave).
#[derive(Debug, thiserror::Error)]
pub enum SlaveError {
    /// No such variable.
    #[error("instance `{instance}` has no variable `{variable}`")]
    UnknownVariable {
        /// The instance.
        instance: String,
        /// The name asked for.
        variable: String,
    },
    /// The value's type does not fit the variable.
    #[error("instance `{instance}`: variable `{variable}` is {expected:?}, got a {given} value")]
    TypeMismatch {
        /// The instance.
        instance: String,
        /// The variable.
        variable: String,
        /// Its base type.
        expected: BaseType,
        /// The type of the value given.
        given: &'static str,
    },
    /// The FMU call failed.
    #[error(transparent)]
    Fmi(#[from] FmiError),
}

/// Recording results.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The result file cannot be created or written.
    #[error("result file {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// A variable pattern matched nothing.
    #[error("record pattern `{0}` matches no variable of the system")]
    NoMatch(String),
    /// A metric's variable is not a variable of the system (or one without a number).
    #[error("metric `{metric}`: {detail}")]
    Metric {
        /// The metric as labelled, `max(plant.x)`.
        metric: String,
        /// What is wrong with its variable.
        detail: String,
    },
    /// Reading a recorded value from an FMU failed.
    #[error(transparent)]
    Step(#[from] StepError),
    /// The result file is refused (an input of the run) or locked by another run.
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// Results kept in memory would not fit: known before the run from its number of points.
    #[error(
        "the run would keep {rows} rows of {columns} values in memory, about {}, more than the \
         {} this machine has available: record every n-th point, fewer variables or a shorter \
         run (or write a CSV file)",
        Bytes(*needed),
        Bytes(*available)
    )]
    TooLarge {
        /// Rows the run would record.
        rows: u64,
        /// Values per row.
        columns: usize,
        /// Their estimated memory, bytes.
        needed: u64,
        /// `MemAvailable` of the machine, bytes.
        available: u64,
    },
    /// Memory for the next row could not be had (a memory limit of the process).
    #[error("out of memory for the results after {rows} rows of {columns} values")]
    OutOfMemory {
        /// Rows kept.
        rows: usize,
        /// Values per row.
        columns: usize,
    },
}

/// A number of bytes in binary units (`3.2 GiB`).
pub(crate) struct Bytes(pub(crate) u64);

impl std::fmt::Display for Bytes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        const UNITS: [&str; 6] = ["bytes", "KiB", "MiB", "GiB", "TiB", "PiB"];
        let mut value = self.0 as f64;
        let mut unit = 0;
        while value >= 1024.0 && unit + 1 < UNITS.len() {
            value /= 1024.0;
            unit += 1;
        }
        if unit == 0 {
            write!(f, "{} bytes", self.0)
        } else {
            write!(f, "{value:.1} {}", UNITS[unit])
        }
    }
}

/// Everything the orchestrator library can fail with.
#[derive(Debug, thiserror::Error)]
pub enum OrchestratorError {
    /// Opening an FMU.
    #[error(transparent)]
    Fmu(#[from] FmuError),
    /// Building a system.
    #[error(transparent)]
    Build(#[from] BuildError),
    /// Timing.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// An FMU failed during the run.
    #[error(transparent)]
    Step(#[from] StepError),
    /// Recording.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// The run was stopped from outside after completing tick `tick` (time `time`); every
    /// completed row was recorded and the FMUs terminated.
    #[error("interrupted by {} at t = {time} (after {tick} steps)", crate::interrupt::Interrupt::signal_name(*signal))]
    Interrupted {
        /// The signal ([`Interrupt::REQUESTED`](crate::interrupt::Interrupt::REQUESTED) for a
        /// request without one).
        signal: i32,
        /// Steps completed.
        tick: u64,
        /// Time reached, `t0 + tick * h`.
        time: f64,
    },
}

impl OrchestratorError {
    /// Who is to blame; see [`ErrorKind`].
    pub fn kind(&self) -> ErrorKind {
        match self {
            // A full disk or a file-size limit while an FMU is unpacked is the machine's, not
            // the input's (as for the result file).
            Self::Fmu(FmuError::Archive(ImportError::Extract { source, .. }))
            | Self::Build(BuildError::Fmu {
                source: FmuError::Archive(ImportError::Extract { source, .. }),
                ..
            }) if no_room(source) => ErrorKind::Other,
            Self::Fmu(_) | Self::Config(_) => ErrorKind::BadInput,
            Self::Build(BuildError::Instantiate { .. }) => ErrorKind::FmuFailure,
            Self::Build(_) => ErrorKind::BadInput,
            // A start value the FMU refuses (Discard or Error: out of its range, not finite), or
            // the importer before it (out of the range of an FMI 3.0 variable's type), is the
            // user's to fix, as the README says; only fmi2Fatal stays the FMU's.
            Self::Step(StepError::Parameter {
                source:
                    FmiError::Status {
                        status:
                            fmi2_import::fmi2Status::fmi2Discard | fmi2_import::fmi2Status::fmi2Error,
                        ..
                    }
                    | FmiError::Argument { .. },
                ..
            }) => ErrorKind::BadInput,
            Self::Step(_) | Self::Record(RecordError::Step(_)) => ErrorKind::FmuFailure,
            Self::Record(
                RecordError::NoMatch(_) | RecordError::Metric { .. } | RecordError::TooLarge { .. },
            ) => ErrorKind::BadInput,
            Self::Record(RecordError::OutOfMemory { .. }) => ErrorKind::Other,
            Self::Record(RecordError::Io { .. }) => ErrorKind::Other,
            // A bad output (an input, a device, a missing directory) is found before the run.
            Self::Record(RecordError::Output(
                crate::output::OutputError::IsInput { .. }
                | crate::output::OutputError::NotRegular { .. }
                | crate::output::OutputError::NotOwn { .. }
                | crate::output::OutputError::Location { .. },
            )) => ErrorKind::BadInput,
            Self::Record(RecordError::Output(_)) => ErrorKind::Other,
            Self::Interrupted { .. } => ErrorKind::Interrupted,
        }
    }

    /// The CLI's exit status: 2 bad input, 3 FMU failure, 1 other, 128 + signal when
    /// interrupted.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Interrupted { signal, .. } => {
                u8::try_from(crate::interrupt::Interrupt::exit_status(*signal)).unwrap_or(130)
            }
            _ => match self.kind() {
                ErrorKind::BadInput => 2,
                ErrorKind::FmuFailure => 3,
                ErrorKind::Other => 1,
                ErrorKind::Interrupted => 130,
            },
        }
    }
}

/// Whether a write failed for want of room: a full disk, a file-size limit or a quota.
fn no_room(error: &std::io::Error) -> bool {
    matches!(
        error.kind(),
        std::io::ErrorKind::StorageFull
            | std::io::ErrorKind::FileTooLarge
            | std::io::ErrorKind::QuotaExceeded
    )
}
