//! What `run` and `sweep` share: the exit-code failure, the timing options, and opening a system
//! (an SSP file or directory, or a single `.fmu` as a one-component system).

use std::path::Path;

use clap::ValueEnum;
use orchestrator::output::{Inputs, check_target};
pub(crate) use orchestrator::spec::instance_name as stem;
use orchestrator::spec::{ExperimentSpec, SystemSpec};
use orchestrator::{Algorithm, OrchestratorError, SimulationConfig, ssp};

/// A failure with its exit code.
pub(crate) struct Failure {
    pub(crate) code: u8,
    pub(crate) message: String,
}

impl From<OrchestratorError> for Failure {
    fn from(error: OrchestratorError) -> Self {
        Failure {
            code: error.exit_code(),
            message: error.to_string(),
        }
    }
}

/// `Err` if a termination signal arrived while the run was starting (unpacking, loading,
/// instantiating): the run stops there, and what was unpacked is removed as the caller's values
/// are dropped. `phase` says what was being done.
pub(crate) fn started_uninterrupted(
    interrupt: &orchestrator::interrupt::Interrupt,
    phase: &str,
) -> Result<(), Failure> {
    use orchestrator::interrupt::Interrupt;
    match interrupt.requested() {
        None => Ok(()),
        Some(signal) => Err(Failure {
            code: u8::try_from(Interrupt::exit_status(signal)).unwrap_or(130),
            message: format!(
                "interrupted by {} while {phase}; nothing was run",
                Interrupt::signal_name(signal)
            ),
        }),
    }
}

/// Bad input or usage: exit code 2.
pub(crate) fn bad_input(message: impl Into<String>) -> Failure {
    Failure {
        code: 2,
        message: message.into(),
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum AlgorithmArg {
    Jacobi,
    GaussSeidel,
}

/// The experiment's timing and master, as `run` and `sweep` take them. Numeric values may be
/// negative on the command line, so that the real check answers (`step size -0.002 must be
/// positive and finite`).
#[derive(clap::Args)]
pub(crate) struct TimingArgs {
    /// Start time [default: from the system, else 0].
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) start_time: Option<f64>,
    /// Stop time [default: from the system, else 1].
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) stop_time: Option<f64>,
    /// Base communication step [default: from the system / DefaultExperiment, else fmpy's
    /// automatic interval: a round step giving 500 to 1000 steps].
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) step: Option<f64>,
    /// Master algorithm [default: the one the system declares (SSP annotation
    /// `org.hydroarm.master`), else jacobi].
    #[arg(long, value_enum)]
    pub(crate) algorithm: Option<AlgorithmArg>,
    /// Tolerance passed to fmi2SetupExperiment.
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) tolerance: Option<f64>,
}

impl TimingArgs {
    /// The algorithm asked for, else the one `declared` by the system, else Jacobi.
    pub(crate) fn algorithm(&self, declared: Option<Algorithm>) -> Algorithm {
        match self.algorithm {
            Some(AlgorithmArg::Jacobi) => Algorithm::Jacobi,
            Some(AlgorithmArg::GaussSeidel) => Algorithm::GaussSeidel,
            None => declared.unwrap_or_default(),
        }
    }

    /// The simulation's configuration, with the system's `declared` algorithm as the default.
    pub(crate) fn config(&self, declared: Option<Algorithm>) -> SimulationConfig {
        SimulationConfig {
            start_time: self.start_time,
            stop_time: self.stop_time,
            step_size: self.step,
            algorithm: self.algorithm(declared),
            tolerance: self.tolerance,
        }
    }
}

/// Everything a run of `system` reads, which no output may be: the system file (and the
/// `SystemStructure.ssd` of a directory system, which `-o DIR/SystemStructure.ssd` would
/// otherwise overwrite), each component's FMU and each parameter file of the `spec`.
pub(crate) fn system_inputs(system: &Path, spec: Option<&SystemSpec>) -> Inputs {
    let mut inputs = Inputs::new();
    inputs.file(system, "the system file");
    if system.is_dir() {
        inputs.file(
            &system.join("SystemStructure.ssd"),
            "the system file (SystemStructure.ssd)",
        );
    }
    for component in spec.map_or(&[][..], |s| &s.components[..]) {
        inputs.file(
            &component.source,
            format!("the FMU of component `{}`", component.name),
        );
        for parameter in &component.parameters {
            let file = Path::new(&parameter.origin.file);
            if file.is_file() {
                inputs.file(
                    file,
                    format!(
                        "the parameter file of `{}.{}`",
                        component.name, parameter.variable
                    ),
                );
            }
        }
    }
    inputs
}

/// The up-front check of one output (see [`check_target`]), as a bad-input failure.
pub(crate) fn check_output(target: &Path, inputs: &Inputs) -> Result<(), Failure> {
    check_target(target, inputs).map_err(|e| bad_input(e.to_string()))
}

/// A timeout option in seconds (see [`orchestrator::remote::cli::timeout_seconds`]), as a
/// bad-input failure naming the option.
pub(crate) fn timeout_seconds(
    flag: &str,
    value: Option<f64>,
) -> Result<Option<std::time::Duration>, Failure> {
    orchestrator::remote::cli::timeout_seconds(flag, value).map_err(bad_input)
}

pub(crate) fn is_fmu(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("fmu"))
}

/// The system at `path` as a spec, with the archive its FMUs are unpacked from (keep it for
/// the run): an `.ssp`, `.ssd` or directory, or a single `.fmu` as a system of one component
/// named after the file stem, with the FMU's default experiment (its binary is not loaded here).
pub(crate) fn open_system(path: &Path) -> Result<(SystemSpec, Option<ssp::SspArchive>), Failure> {
    if !is_fmu(path) {
        return ssp::read_system(path).map_err(|e| bad_input(e.to_string()));
    }
    let spec = orchestrator::fmu::single_fmu_system(path).map_err(OrchestratorError::from)?;
    Ok((spec, None))
}

/// Prints on stderr what the model descriptions of `fmus` break without being refused, each
/// FMU once (several components may share one): `warning: FMU: modelDescription.xml line ...`.
pub(crate) fn note_fmu_warnings<'a>(fmus: impl IntoIterator<Item = &'a orchestrator::Fmu>) {
    let mut seen: Vec<&Path> = Vec::new();
    for fmu in fmus {
        if seen.contains(&fmu.shown()) {
            continue;
        }
        seen.push(fmu.shown());
        for warning in fmu.warnings() {
            orchestrator::error::note(format_args!(
                "warning: FMU {}: {}",
                fmu.shown().display(),
                orchestrator::describe::warning_text(warning)
            ));
        }
    }
}

/// Says on stderr that a run takes the default step, because it is given nowhere (an
/// unresolvable timing is left for the run to report).
pub(crate) fn note_default_step(config: &SimulationConfig, experiment: &ExperimentSpec) {
    if !config.step_is_default(experiment) {
        return;
    }
    // An empty interval takes no step: nothing to say.
    if let Ok(clock) = config.clock_for(experiment)
        && clock.steps > 0
    {
        eprintln!(
            "note: no step size given (--step, the system or the FMU's DefaultExperiment): \
             using {} s ({} steps), fmpy's automatic interval",
            clock.step, clock.steps
        );
    }
}
