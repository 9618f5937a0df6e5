//! `orchestrator`: run FMI 2.0 and 3.0 co-simulations (an SSP system or a single FMU) and inspect
//! FMUs.
//!
//! Exit codes: 0 success (also when an FMU terminated the simulation early), 1 other failure
//! (e.g. the result file cannot be written or is locked by another run), 2 bad input or usage, 3
//! an FMU failed (also a call timeout or an FMU calling `exit()`), 128 + signal when interrupted
//! (130 SIGINT, 143 SIGTERM, 129 SIGHUP). See the README's table of how runs end.
#![forbid(unsafe_code)]

/// `eprintln!` that cannot panic: with standard error closed (`2>&1 | head`), a finished run
/// must not end as a crash (exit 101) on its closing line; the message is lost, the results are
/// on disk.
macro_rules! note {
    ($($arg:tt)*) => {
        orchestrator::error::note(format_args!($($arg)*))
    };
}

mod cli_common;
mod coupling_cli;
mod host_cli;
mod sweep_cli;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use orchestrator::describe::{describe_fmu_file, describe_system};
use orchestrator::interrupt::Interrupt;
use orchestrator::spec::ExperimentSpec;
use orchestrator::{
    Algorithm, CsvRecorder, Fmu, LogLevel, NoRecorder, NonFinite, OrchestratorError, RecordOptions,
    Recorder, Simulation, StderrLog, SystemBuilder, ssp,
};

use cli_common::{Failure, TimingArgs, bad_input, check_output, is_fmu, stem, system_inputs};

#[derive(Parser)]
#[command(
    name = "orchestrator",
    version,
    about = "FMI 2.0 / 3.0 co-simulation master"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate a system (.ssp, .ssd, a directory with SystemStructure.ssd) or a single .fmu.
    Run(RunArgs),
    /// Show an FMU's model information, capabilities and variables (enumeration items, min and
    /// max), or a system's components, connections, parameters and experiment.
    Info {
        /// The .fmu file, or a system (.ssp / .ssd / directory with SystemStructure.ssd).
        fmu: PathBuf,
    },
    /// Run a system over many parameter sets (grids, random or Latin hypercube samples, a CSV
    /// file) in parallel: one summary row per run with its figures of merit.
    Sweep(sweep_cli::SweepArgs),
    /// Accept masters on a TCP port and run each one's FMU instance in a host process of its
    /// own (`run --remote NAME=HOST:PORT` connects here).
    Serve(orchestrator::remote::cli::ServeArgs),
    /// Serve one FMU instance to the master that started this process (internal).
    #[command(hide = true)]
    Host(orchestrator::remote::cli::HostArgs),
}

#[derive(clap::Args)]
struct RunArgs {
    /// The system: .ssp / .ssd / directory, or one .fmu (a one-component system named after the
    /// file stem).
    system: PathBuf,
    #[command(flatten)]
    timing: TimingArgs,
    /// Result CSV file [default: <system stem>_out.csv].
    ///
    /// Rows go to `<output>.partial` (locked: a second run writing the same output is refused)
    /// as they are completed, and the file is renamed to OUTPUT only when the run ends normally;
    /// a failed or interrupted run leaves the `.partial` file. Refused before the run (exit 2)
    /// if it is the same file as an input (the system file, a directory system's
    /// SystemStructure.ssd, an FMU, a parameter file; also through links), inside an unpacked
    /// archive, an existing non-regular file (directory, device, FIFO: standard output
    /// included, as the file is renamed into place), or in a missing or read-only directory.
    #[arg(long, short)]
    output: Option<PathBuf>,
    /// Do not write a result file.
    #[arg(long, conflicts_with = "output")]
    no_output: bool,
    /// Start value `instance.variable=value` (repeatable).
    ///
    /// The value is parsed by the variable's type: Real `1.5`, Integer `3`, Boolean
    /// `true|false|1|0`, String any text; an Enumeration takes an item name of its declared type
    /// (`controller.scheme=FF_geo`) or an item's integer value.
    #[arg(long = "param", value_name = "INST.VAR=VALUE")]
    params: Vec<String>,
    /// Record only the variables matching PATTERN (repeatable) [default: every output].
    ///
    /// A pattern is matched against the whole `instance.variable` name, case-sensitively; `*`
    /// matches any text, dots included (`plant.*`, `*.y`, `plant.valve[*].u`), and nothing else
    /// is special (`[`, `]`, `?` are literal). Quote it for the shell: `--record 'plant.*'`.
    /// Patterns select variables of any causality (outputs, inputs, parameters, locals) and of
    /// every type (Strings are written quoted). Columns follow the system's component order, then each FMU's variable
    /// order, whatever the order of the patterns; a variable matched twice is recorded once. A
    /// pattern that matches nothing is an error (exit code 2).
    #[arg(long = "record", value_name = "PATTERN")]
    record: Vec<String>,
    /// Gauss-Seidel step order: every component exactly once, comma-separated (`--order
    /// controller,plant`) [default: computed, producers before consumers, ties broken by
    /// declaration order].
    ///
    /// Refused if it steps a component before the producer of a direct-feedthrough output
    /// connected to it, or if a name is unknown, repeated or missing. Only with
    /// `--algorithm gauss-seidel`.
    #[arg(long, value_name = "A,B,...", value_delimiter = ',')]
    order: Vec<String>,
    /// Record every N-th step (the last step is always recorded: the stop time, or where an FMU
    /// ended the simulation).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    record_every: u64,
    /// End the run if one FMU call takes longer than SECONDS: the component, the call and the
    /// time are reported, every completed row stays in `<output>.partial`, the unpacked
    /// archives are removed and the process exits with code 3 (the hung call itself cannot be
    /// cancelled) [default: no limit].
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    call_timeout: Option<f64>,
    /// What a NaN or infinite Real output (connected or recorded) does: `error` stops the run
    /// naming the variable and the time, `warn` logs once per variable and goes on, `ignore`
    /// goes on silently.
    #[arg(long, value_enum, default_value_t = NonFiniteArg::Error)]
    on_non_finite: NonFiniteArg,
    /// The libpython to load (with RTLD_GLOBAL) for FMUs that need the Python C API, as
    /// pythonfmu FMUs do [default: $HYDROARM_LIBPYTHON, else that of the python3 on PATH].
    #[arg(long, value_name = "PATH")]
    libpython: Option<PathBuf>,
    /// Which FMU log messages to print.
    #[arg(long, value_enum, default_value_t = LogArg::Warning)]
    log_level: LogArg,
    /// Pass loggingOn=true to fmi2Instantiate.
    #[arg(long)]
    fmu_logging: bool,
    /// No progress bar, no summary, FMU messages only at error level.
    #[arg(long, short)]
    quiet: bool,
    #[command(flatten)]
    placement: host_cli::PlacementArgs,
    #[command(flatten)]
    coupling: coupling_cli::CouplingArgs,
}

#[derive(Clone, Copy, ValueEnum)]
enum NonFiniteArg {
    Error,
    Warn,
    Ignore,
}

#[derive(Clone, Copy, ValueEnum)]
enum LogArg {
    All,
    Warning,
    Error,
    Off,
}

fn main() -> ExitCode {
    // A file-size limit (`ulimit -f`) would otherwise kill the process with SIGXFSZ in the
    // middle of a row, with no message; handled, the write fails with EFBIG instead and the
    // run reports it, keeping the file at its last whole row. (Python ignores it the same way.)
    let _ = signal_hook::flag::register(
        signal_hook::consts::signal::SIGXFSZ,
        Arc::new(std::sync::atomic::AtomicBool::new(false)),
    );
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run(&args),
        Command::Info { fmu } => info(&fmu),
        Command::Sweep(args) => sweep_cli::sweep(&args),
        Command::Serve(args) => host_cli::serve(&args),
        Command::Host(args) => host_cli::host(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            note!("error: {}", failure.message);
            ExitCode::from(failure.code)
        }
    }
}

fn run(args: &RunArgs) -> Result<(), Failure> {
    let level = if args.quiet {
        LogLevel::Error
    } else {
        match args.log_level {
            LogArg::All => LogLevel::All,
            LogArg::Warning => LogLevel::Warning,
            LogArg::Error => LogLevel::Error,
            LogArg::Off => LogLevel::Off,
        }
    };
    let log = Arc::new(StderrLog { level });
    if let Some(libpython) = &args.libpython {
        fmi2_import::set_default_libpython(libpython);
    }
    // First, so that a signal during unpacking and loading (seconds for a large FMU) is not
    // the default action, which would leave the unpacked directories behind.
    let interrupt = Interrupt::on_termination_signals()
        .map_err(|e| bad_input(format!("cannot install the signal handlers: {e}")))?;

    // The SSP archive (if any) holds the unpacked FMUs; it lives until the end of the run.
    let (mut builder, _archive, declared, declared_coupling, mut inputs) = if is_fmu(&args.system) {
        // Loaded by the builder only if the component runs in this process.
        let fmu = Fmu::open_unloaded(&args.system).map_err(OrchestratorError::from)?;
        let experiment = fmu
            .description()
            .default_experiment
            .map(|d| ExperimentSpec {
                start_time: d.start_time,
                stop_time: d.stop_time,
                step_size: d.step_size,
                algorithm: None,
            })
            .unwrap_or_default();
        let name = stem(&args.system);
        let builder = SystemBuilder::new()
            .name(&name)
            .component(&name, fmu)
            .experiment(experiment);
        (builder, None, None, None, system_inputs(&args.system, None))
    } else {
        let (mut spec, archive) =
            ssp::read_system(&args.system).map_err(|e| bad_input(e.to_string()))?;
        if let Some(step) = args.timing.step {
            spec.rebase_step(step)
                .map_err(|e| bad_input(format!("{}: --step {step}: {e}", args.system.display())))?;
        }
        let declared = spec.experiment.algorithm;
        let coupling = spec.coupling.clone();
        let inputs = system_inputs(&args.system, Some(&spec));
        (
            SystemBuilder::from_spec(&spec),
            archive,
            declared,
            coupling,
            inputs,
        )
    };
    let output = if args.no_output {
        None
    } else {
        Some(
            args.output
                .clone()
                .unwrap_or_else(|| PathBuf::from(format!("{}_out.csv", stem(&args.system)))),
        )
    };
    // Before anything is loaded: a bad output is refused at once, not after the run.
    if let Some(path) = &output {
        check_output(path, &inputs)?;
    }
    let config = args.timing.config(declared);
    let algorithm = config.algorithm;
    if !args.order.is_empty() {
        if algorithm != Algorithm::GaussSeidel {
            return Err(bad_input(
                "--order sets the Gauss-Seidel step order; add --algorithm gauss-seidel".to_owned(),
            ));
        }
        let names: Vec<&str> = args.order.iter().map(|name| name.trim()).collect();
        builder = builder.order(&names);
    }
    let mut given: Vec<(&str, &str)> = Vec::with_capacity(args.params.len());
    for param in &args.params {
        let Some((reference, value)) = param.split_once('=') else {
            return Err(bad_input(format!(
                "--param `{param}`: expected instance.variable=value"
            )));
        };
        let reference = reference.trim();
        // Twice is a slip (a sweep refuses it too), not an override: the first value would be
        // silently lost.
        if let Some((_, first)) = given.iter().find(|(r, _)| *r == reference) {
            return Err(bad_input(format!(
                "--param {reference} is given twice (`{first}` and `{value}`)"
            )));
        }
        given.push((reference, value));
        builder = builder.parameter_text(reference, value);
    }
    let call_timeout = cli_common::timeout_seconds("--call-timeout", args.call_timeout)?;
    let builder = args.placement.apply(builder, call_timeout)?;
    let system = builder
        .log(log)
        .fmu_logging(args.fmu_logging)
        .on_non_finite(match args.on_non_finite {
            NonFiniteArg::Error => NonFinite::Error,
            NonFiniteArg::Warn => NonFinite::Warn,
            NonFiniteArg::Ignore => NonFinite::Ignore,
        })
        .build()
        .map_err(OrchestratorError::from)?;

    // What the results must not overwrite, and what is removed if the process has to end
    // without unwinding (call timeout, an FMU's exit()).
    let mut temporary: Vec<PathBuf> = Vec::new();
    if let Some(archive) = &_archive {
        inputs.tree(archive.dir(), "inside the unpacked system archive");
        temporary.push(archive.dir().to_path_buf());
    }
    for c in 0..system.len() {
        if let Some(slave) = system.slave(c) {
            let fmu = slave.fmu();
            inputs.file(
                fmu.path(),
                format!("the FMU of component `{}`", slave.name()),
            );
            inputs.tree(
                fmu.unpacked_dir(),
                format!("inside the unpacked FMU of component `{}`", slave.name()),
            );
        }
    }
    for dir in system.unpacked_dirs() {
        if !temporary.contains(&dir) {
            temporary.push(dir);
        }
    }

    if !args.quiet {
        cli_common::note_fmu_warnings(
            (0..system.len()).filter_map(|c| system.slave(c).map(|s| &**s.fmu())),
        );
        cli_common::note_default_step(&config, system.experiment());
    }
    let mut simulation = Simulation::new(system, &config)?;
    let steps = simulation.clock().steps;
    if let Some(options) = args
        .coupling
        .options(simulation.clock().step, declared_coupling)?
    {
        simulation.set_coupling(options)?;
    }

    // Before the output exists, so that nothing is left of a run that never started.
    cli_common::started_uninterrupted(&interrupt, "loading and instantiating the FMUs")?;
    let mut csv = match &output {
        Some(path) => {
            let options = RecordOptions {
                variables: args.record.clone(),
                every: args.record_every,
            };
            Some(
                CsvRecorder::create_protecting(path, options, &inputs)
                    .map_err(OrchestratorError::from)?,
            )
        }
        None => None,
    };
    let partial = csv.as_ref().map(|csv| csv.partial().to_path_buf());

    simulation.set_interrupt(interrupt);
    // An FMU's exit() is then reported with its component and call.
    simulation.set_call_tracking(true);
    if let Some(timeout) = call_timeout {
        simulation.set_call_timeout(timeout);
    }
    let where_rows = partial.clone();
    let flusher = csv.as_ref().map(CsvRecorder::flusher);
    simulation.set_abort_hook(Arc::new(move |_message: &str| {
        match (&where_rows, &flusher) {
            (Some(path), Some(flusher)) => match flusher.flush() {
                Ok(rows) => note!("every completed row ({rows}) is in {}", path.display()),
                Err(e) => note!(
                    "the last rows could not be written to {}: {e}",
                    path.display()
                ),
            },
            _ => note!("no result file was written (--no-output)"),
        }
        for dir in &temporary {
            // Best effort: the process is ending.
            let _ = std::fs::remove_dir_all(dir);
        }
    }));

    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let bar = ProgressBar::new(steps);
        if let Ok(style) =
            ProgressStyle::with_template("{bar:40} {pos}/{len} steps {elapsed_precise} eta {eta}")
        {
            bar.set_style(style);
        }
        bar
    };
    let started = std::time::Instant::now();
    let mut none = NoRecorder;
    let recorder: &mut dyn Recorder = match &mut csv {
        Some(csv) => csv,
        None => &mut none,
    };
    let result = simulation.run_with_progress(recorder, &mut |tick, _| bar.set_position(tick));
    bar.finish_and_clear();
    let rows = csv.as_ref().map_or(0, CsvRecorder::rows);
    let on_disk = csv.as_ref().map_or(0, CsvRecorder::rows_on_disk);
    let summary = match result {
        Ok(summary) => summary,
        Err(error) => {
            // The run finished but its result could not be put in place: not "did not finish".
            let refused_commit = match &error {
                OrchestratorError::Record(orchestrator::RecordError::Output(
                    orchestrator::output::OutputError::TargetLocked { .. },
                )) => Some(true),
                OrchestratorError::Record(orchestrator::RecordError::Output(
                    orchestrator::output::OutputError::PartialReplaced { .. },
                )) => Some(false),
                _ => None,
            };
            let mut failure = Failure::from(error);
            if let (Some(kept), Some(path)) = (refused_commit, &partial) {
                failure.message = if kept {
                    format!(
                        "{}\nthe run finished: its complete result ({rows} rows) is in {}, not \
                         renamed",
                        failure.message,
                        path.display()
                    )
                } else {
                    format!(
                        "{}\nthe run finished, but its {rows} rows went with the replaced file",
                        failure.message
                    )
                };
                return Err(failure);
            }
            if rows == 0
                && let Some(csv) = csv
            {
                // The run never started (a refused start value, a --record pattern matching
                // nothing, a failed initialization): a header-only or empty `.partial` file
                // holds no result, only clutter.
                csv.discard();
                return Err(failure);
            }
            if let Some(path) = &partial {
                if failure.code >= 128 {
                    failure.message =
                        format!("{}; {on_disk} rows in {}", failure.message, path.display());
                } else if path.exists() && on_disk == rows {
                    failure.message = format!(
                        "{}\nevery completed row ({rows}) is in {} (the run did not finish)",
                        failure.message,
                        path.display()
                    );
                } else if path.exists() {
                    failure.message = format!(
                        "{}\n{on_disk} of the {rows} completed rows are in {}, which ends at the \
                         last whole row (the run did not finish)",
                        failure.message,
                        path.display()
                    );
                }
            }
            return Err(failure);
        }
    };
    if let Some(component) = &summary.terminated_by {
        // Said even with --quiet: the run ended before the stop time.
        note!(
            "component `{component}` terminated the simulation at t = {} (stop time {})",
            summary.stop_time,
            simulation.clock().stop
        );
    }
    if !args.quiet {
        let elapsed = started.elapsed().as_secs_f64();
        note!(
            "{} steps to t = {} in {:.3} s ({:.3} us/step){}",
            summary.steps,
            summary.stop_time,
            elapsed,
            elapsed * 1e6 / (summary.steps.max(1) as f64),
            output
                .map(|p| format!(", {rows} rows in {}", p.display()))
                .unwrap_or_default()
        );
        if let Some(report) = simulation.coupling_report() {
            note!("{}", coupling_cli::report_text(&report));
        }
    }
    Ok(())
}

fn info(path: &Path) -> Result<(), Failure> {
    // A termination signal while an archive is unpacked would leave its directory behind: it
    // is noted, the work finishes and cleans up, and then the command stops.
    let interrupt = Interrupt::on_termination_signals()
        .map_err(|e| bad_input(format!("cannot install the signal handlers: {e}")))?;
    let text = if is_fmu(path) {
        describe_fmu_file(path).map_err(OrchestratorError::from)?
    } else {
        let (spec, archive) = ssp::read_system(path).map_err(|e| bad_input(e.to_string()))?;
        let text = describe_system(&spec).map_err(|e| bad_input(e.to_string()))?;
        drop(archive);
        text
    };
    cli_common::started_uninterrupted(&interrupt, "reading the file")?;
    // A closed standard output (`| head`) took what it wanted; that is not an error.
    use std::io::Write as _;
    let text = orchestrator::error::printable(&text);
    let _ = std::io::stdout().write_all(text.as_bytes());
    Ok(())
}
