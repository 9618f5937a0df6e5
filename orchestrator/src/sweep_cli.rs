//! `orchestrator sweep`: many runs of one system over parameter sets, one summary row per run.

use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};
use orchestrator::RecordOptions;
use orchestrator::interrupt::Interrupt;
use orchestrator::sweep::params::{self, ParameterSet};
use orchestrator::sweep::{Metric, SweepOptions, SweepSystem, run_to_summary};

use orchestrator::spec::SystemSpec;

use crate::cli_common::{
    Failure, TimingArgs, bad_input, check_output, open_system, stem, system_inputs,
};

#[derive(clap::Args)]
pub(crate) struct SweepArgs {
    /// The system: .ssp / .ssd / directory, or one .fmu.
    system: PathBuf,
    /// A grid axis `instance.variable=VALUES` (repeatable): a list `0,2.5,5`, a range
    /// `a:step:b` (b included when reached; a value within 1e-9 of a step of b is b), `a:lin:b:n` (n values, both ends included) or
    /// `a:log:b:n` (n values spaced evenly in the logarithm). Axes combine as a product unless
    /// zipped (`--zip`).
    #[arg(long = "grid", value_name = "INST.VAR=VALUES")]
    grid: Vec<String>,
    /// Zip these `--grid` axes (comma-separated, of the same length): their i-th values go
    /// together, as one axis in the product with the other axes (repeatable: one group each).
    /// Plain `--zip`, with no names: zip all the axes.
    #[arg(
        long,
        value_name = "INST.VAR,INST.VAR,...",
        num_args = 0..=1,
        default_missing_value = ""
    )]
    zip: Vec<String>,
    /// Number of random parameter sets drawn from the `--dist` distributions.
    #[arg(long, requires = "dist")]
    samples: Option<usize>,
    /// A distribution `instance.variable=uniform(a,b)`, `loguniform(a,b)` or
    /// `normal(mean,sd)` (repeatable; needs --samples).
    #[arg(long = "dist", value_name = "INST.VAR=DIST", requires = "samples")]
    dist: Vec<String>,
    /// Seed of the random samples (the same seed gives the same sets).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Latin hypercube sampling: each parameter's N samples fall one in each of N strata of
    /// equal probability.
    #[arg(long, requires = "samples")]
    lhs: bool,
    /// A CSV file of parameter sets: a header of `instance.variable` names, one set per row.
    /// Grid, samples and file combine as a product, of at most 10^7 sets.
    #[arg(long, value_name = "FILE.csv")]
    sets: Option<PathBuf>,
    /// A figure of merit `REDUCTION(instance.variable)` (repeatable); reductions: min, max,
    /// max_abs, mean, rms, final, integral (see the README's "Sweeps").
    #[arg(long = "metric", value_name = "REDUCTION(INST.VAR)")]
    metrics: Vec<String>,
    /// Parallel runs [default: the number of cores].
    #[arg(long, short, default_value_t = 0, hide_default_value = true)]
    jobs: usize,
    /// Instantiate the system anew for every run instead of running a worker's next set on
    /// the instances of its last run after fmi2Reset (for an FMU whose fmi2Reset does not
    /// restore everything).
    #[arg(long)]
    no_reuse: bool,
    /// The summary CSV, one row per run, written as each run ends [default:
    /// <system stem>_sweep.csv]. An existing file is refused unless --resume.
    #[arg(long, short)]
    output: Option<PathBuf>,
    /// Also write the summary as Parquet, with the metrics' units and the sweep's configuration
    /// in the file's key-value metadata.
    #[arg(long, value_name = "FILE.parquet")]
    parquet: Option<PathBuf>,
    /// Write every run's time series as `DIR/run_NNNNN.csv` (NNNNN = the `run` column).
    #[arg(long, value_name = "DIR")]
    series_dir: Option<PathBuf>,
    /// The variables of the series files (patterns as for `run --record`) [default: every
    /// output].
    #[arg(long = "record", value_name = "PATTERN", requires = "series_dir")]
    record: Vec<String>,
    /// Record every N-th step in the series files.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    record_every: u64,
    /// Continue the sweep in the existing summary: the sets that have a row are not run again.
    /// Refused if the summary was written with other settings (kept in
    /// `<summary>.sweep.json`); a last row cut off by a kill is dropped and run again.
    #[arg(long)]
    resume: bool,
    #[command(flatten)]
    timing: TimingArgs,
    /// The longest one FMU call of a component in a host process (a placement of the system)
    /// may take: the host is killed and that run is a `failed` row, and the sweep goes on.
    /// Calls in the sweep's own process cannot be cancelled and are not bounded
    /// [default: no limit].
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    call_timeout: Option<f64>,
    /// No progress bar and no closing report.
    #[arg(long, short)]
    quiet: bool,
}

/// The sweep's sets, and its zipped groups of grid axes (a plain `--zip`: one of all the axes).
fn parameter_sets(args: &SweepArgs) -> Result<(Vec<ParameterSet>, Vec<Vec<String>>), Failure> {
    let message = |e: params::ParamError| bad_input(e.0);
    let axes = args
        .grid
        .iter()
        .map(|a| params::parse_axis(a))
        .collect::<Result<Vec<_>, _>>()
        .map_err(message)?;
    let (grid, mut zipped) = match zip_groups(args)? {
        None => (
            params::grid(&axes, true),
            vec![axes.iter().map(|a| a.name.clone()).collect()],
        ),
        Some(zipped) => (params::grid_zipped(&axes, &zipped), zipped),
    };
    zipped.retain(|group| !group.is_empty());
    let mut groups = vec![grid.map_err(message)?];
    if let Some(n) = args.samples {
        if n == 0 {
            return Err(bad_input("--samples must be at least 1"));
        }
        let dists = args
            .dist
            .iter()
            .map(|d| params::parse_dist(d))
            .collect::<Result<Vec<_>, _>>()
            .map_err(message)?;
        groups.push(params::samples(&dists, n, args.seed, args.lhs).map_err(message)?);
    }
    if let Some(file) = &args.sets {
        groups.push(params::read_sets(file).map_err(message)?);
    }
    if groups.iter().all(Vec::is_empty) {
        return Err(bad_input(
            "no parameter sets: give --grid, --samples with --dist, or --sets FILE.csv",
        ));
    }
    Ok((params::product(groups).map_err(message)?, zipped))
}

/// The `--zip` groups, or `None` for a plain `--zip` (all axes zipped); no `--zip`, no groups.
fn zip_groups(args: &SweepArgs) -> Result<Option<Vec<Vec<String>>>, Failure> {
    let plain = args.zip.iter().any(String::is_empty);
    if plain && args.zip.len() > 1 {
        return Err(bad_input(
            "plain --zip zips all the --grid axes: give either it or --zip groups of axes",
        ));
    }
    if plain {
        return Ok(None);
    }
    let groups = args
        .zip
        .iter()
        .map(|group| params::parse_zip(group))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| bad_input(e.0))?;
    Ok(Some(groups))
}

/// What decides a sweep's rows, as JSON: the system, the sets, the metrics and the timing every
/// run used (the command line's, else the system's experiment, else start 0 / stop 1). The
/// Parquet metadata records it, and `--resume` refuses a summary written with other settings.
fn settings(args: &SweepArgs, system: &SweepSystem, zipped: &[Vec<String>]) -> serde_json::Value {
    let config = system.config();
    let experiment = &system.spec().experiment;
    serde_json::json!({
        "system": args.system.display().to_string(),
        "grid": args.grid,
        "zip": zipped,
        "samples": args.samples,
        "dist": args.dist,
        "seed": args.seed,
        "lhs": args.lhs,
        "sets": args.sets.as_ref().map(|p| p.display().to_string()),
        "metrics": args.metrics,
        "start_time": config.start_time.or(experiment.start_time).unwrap_or(0.0),
        "stop_time": config.stop_time.or(experiment.stop_time).unwrap_or(1.0),
        "step_size": config.step_size.or(experiment.step_size),
        "algorithm": format!("{:?}", config.algorithm),
        "tolerance": config.tolerance,
    })
}

/// The sweep's configuration as JSON, for the Parquet metadata: the [`settings`], the command
/// line, the number of runs and whether instances were reused.
fn configuration(
    args: &SweepArgs,
    system: &SweepSystem,
    runs: usize,
    zipped: &[Vec<String>],
) -> String {
    let command: Vec<String> = std::env::args().collect();
    let mut value = settings(args, system, zipped);
    if let Some(object) = value.as_object_mut() {
        object.insert("command".to_owned(), serde_json::json!(command));
        object.insert("reuse".to_owned(), serde_json::json!(!args.no_reuse));
        object.insert("runs".to_owned(), serde_json::json!(runs));
        object.insert(
            "orchestrator_version".to_owned(),
            serde_json::json!(env!("CARGO_PKG_VERSION")),
        );
    }
    value.to_string()
}

/// The file beside a summary that holds its sweep's [`settings`]: `s.csv` -> `s.csv.sweep.json`.
fn settings_path(summary: &Path) -> PathBuf {
    let mut name = summary.file_name().unwrap_or_default().to_os_string();
    name.push(".sweep.json");
    summary.with_file_name(name)
}

/// The settings as compared: the system and --sets files by their canonical paths, so that
/// another spelling of the same file is the same sweep.
fn comparable(mut settings: serde_json::Value) -> serde_json::Value {
    for key in ["system", "sets"] {
        if let Some(serde_json::Value::String(path)) = settings.get(key)
            && let Ok(canonical) = Path::new(path).canonicalize()
        {
            settings[key] = serde_json::json!(canonical.display().to_string());
        }
    }
    settings
}

/// For `--resume` of an existing summary: refuses one whose sweep had other settings (rows of
/// another stop time or grid would be mixed in), naming each difference. A summary without a
/// settings file (written before they were kept) is resumed with a warning.
fn check_resume(summary: &Path, settings: &serde_json::Value) -> Result<(), Failure> {
    let path = settings_path(summary);
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            note!(
                "warning: {} has no settings file {}: cannot check that it was written with \
                 these settings",
                summary.display(),
                path.display()
            );
            return Ok(());
        }
        Err(e) => return Err(bad_input(format!("{}: {e}", path.display()))),
    };
    let old: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad_input(format!("{}: {e}", path.display())))?;
    let (old, new) = (comparable(old), comparable(settings.clone()));
    let mut differences = Vec::new();
    if let Some(keys) = new.as_object() {
        for (key, value) in keys {
            let before = old.get(key).unwrap_or(&serde_json::Value::Null);
            if before != value {
                differences.push(format!("{key}: {before} in the summary, {value} now"));
            }
        }
    }
    if differences.is_empty() {
        return Ok(());
    }
    Err(bad_input(format!(
        "--resume: {} was written with other settings ({}); resume with the same settings, or \
         write a new summary",
        summary.display(),
        differences.join("; ")
    )))
}

fn metrics_of(args: &SweepArgs) -> Result<Vec<Metric>, Failure> {
    args.metrics
        .iter()
        .map(|m| Metric::parse(m))
        .collect::<Result<Vec<_>, _>>()
        .map_err(bad_input)
}

pub(crate) fn sweep(args: &SweepArgs) -> Result<(), Failure> {
    let metrics = metrics_of(args)?;
    let (sets, zipped) = parameter_sets(args)?;
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}_sweep.csv", stem(&args.system))));
    // An empty summary is what a sweep that failed before its first row leaves (the lock below
    // creates the file): nothing to resume or to protect.
    let written = |path: &Path| std::fs::metadata(path).is_ok_and(|m| m.len() > 0);
    if written(&output) && !args.resume {
        return Err(bad_input(format!(
            "{} exists: add --resume to continue that sweep, or remove it",
            output.display()
        )));
    }
    // First, as for `run`: a signal while the system is unpacked and opened must not leave the
    // unpacked directories behind.
    let interrupt = Interrupt::on_termination_signals()
        .map_err(|e| bad_input(format!("cannot install the signal handlers: {e}")))?;
    let (mut spec, _archive) = open_system(&args.system)?;
    if let Some(step) = args.timing.step {
        // Every decimated component keeps its sampling period on another base step.
        spec.rebase_step(step)
            .map_err(|e| bad_input(format!("{}: --step {step}: {e}", args.system.display())))?;
    }
    check_outputs(args, &output, &spec)?;
    let _series_lock = match &args.series_dir {
        Some(dir) => {
            std::fs::create_dir_all(dir)
                .map_err(|e| bad_input(format!("--series-dir {}: {e}", dir.display())))?;
            // The series already there are the resumed sweep's only if there is a summary
            // with rows to resume.
            let resuming = args.resume && std::fs::metadata(&output).is_ok_and(|m| m.len() > 0);
            Some(lock_series_dir(dir, resuming)?)
        }
        None => None,
    };
    let config = args.timing.config(spec.experiment.algorithm);
    if !args.quiet {
        crate::cli_common::note_default_step(&config, &spec.experiment);
    }
    let call_timeout = crate::cli_common::timeout_seconds("--call-timeout", args.call_timeout)?;
    let mut system = SweepSystem::open(spec, config)
        .map_err(Failure::from)?
        .host_options(orchestrator::remote::HostOptions {
            call_timeout,
            ..orchestrator::remote::HostOptions::default()
        });
    if !args.quiet {
        crate::cli_common::note_fmu_warnings(system.fmus().iter().map(|fmu| &**fmu));
    }
    if let Some(archive) = &_archive {
        system = system.remove_on_abort(archive.dir());
    }
    // A misspelt name would fail every run (exit 3): refused once, before the first.
    system
        .check_names(sets.first(), &metrics, &args.record)
        .map_err(bad_input)?;
    // A value no run could read (`abc` for a Real, a non-item) is the sweep's bad input, found
    // before the first run, not one failed run per set with the exit code of an FMU failure.
    system.check_values(&sets).map_err(|(k, message)| {
        let place = match &args.sets {
            // Only the file's sets: run k is its k-th record.
            Some(file) if args.grid.is_empty() && args.samples.is_none() => {
                match orchestrator::sweep::params::line_of_set(file, k) {
                    Some(line) => format!("{} line {line}", file.display()),
                    None => format!("{} set {}", file.display(), k + 1),
                }
            }
            _ => format!("the set of run {k}"),
        };
        bad_input(format!("{place}: {message}"))
    })?;
    crate::cli_common::started_uninterrupted(&interrupt, "opening the system")?;
    // Held for the whole sweep: a second sweep (or a --resume of this one) writing the same
    // summary interleaved its rows with this one's, and both exited 0. Taken once the sweep is
    // known to start, since it creates the file.
    let _summary_lock = lock_summary(&output, args.resume)?;
    let sweep_settings = settings(args, &system, &zipped);
    let resuming = args.resume && written(&output);
    if resuming {
        check_resume(&output, &sweep_settings)?;
        match orchestrator::sweep::summary::drop_incomplete_line(&output) {
            Ok(None) => {}
            Ok(Some(line)) => note!(
                "{}: dropped its incomplete last line (the sweep writing it was killed, or the \
                 disk filled, in the middle of a row), `{line}`; that set is run again",
                output.display()
            ),
            Err(e) => return Err(bad_input(e.to_string())),
        }
    } else {
        let path = settings_path(&output);
        std::fs::write(&path, format!("{sweep_settings:#}\n"))
            .map_err(|e| bad_input(format!("cannot write {}: {e}", path.display())))?;
    }
    let options = SweepOptions {
        metrics,
        jobs: args.jobs,
        interrupt: Some(interrupt.clone()),
        series_dir: args.series_dir.clone(),
        series: RecordOptions {
            variables: args.record.clone(),
            every: args.record_every,
        },
        reuse: !args.no_reuse,
    };

    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let bar = ProgressBar::new(sets.len() as u64);
        if let Ok(style) = ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs {elapsed_precise} eta {eta} {msg}",
        ) {
            bar.set_style(style);
        }
        bar
    };
    let mut shown_skipped = false;
    let report = run_to_summary(
        &system,
        &sets,
        &options,
        &output,
        args.resume,
        &mut |_, r| {
            if !shown_skipped {
                bar.set_position(r.skipped as u64);
                bar.reset_eta();
                shown_skipped = true;
            }
            bar.inc(1);
            if r.failed > 0 {
                bar.set_message(format!("{} failed", r.failed));
            }
        },
    )
    .map_err(|e| Failure {
        code: 1,
        message: e.to_string(),
    })?;
    bar.finish_and_clear();

    // Only a finished sweep has a Parquet table: an interrupted one's would look complete (its
    // metadata names every run), and `--resume` writes it once the summary is whole.
    let interrupted = interrupt.requested();
    if let Some(parquet) = args.parquet.as_ref().filter(|_| interrupted.is_none()) {
        let mut units = std::collections::HashMap::new();
        for metric in &options.metrics {
            if let Some(unit) = metric_unit(metric, &system) {
                units.insert(metric.label(), unit);
            }
        }
        if let Some(first) = sets.first() {
            for (name, _) in &first.values {
                if let Some(unit) = system.unit(name) {
                    units.insert(name.clone(), unit);
                }
            }
        }
        units.insert("seconds".to_owned(), "s".to_owned());
        orchestrator::sweep::parquet::summary_to_parquet(
            &output,
            parquet,
            &units,
            &configuration(args, &system, sets.len(), &zipped),
        )
        .map_err(|e| Failure {
            code: 1,
            message: e.to_string(),
        })?;
    }
    if !args.quiet {
        let busy = report.wall_seconds * report.workers as f64;
        let overhead = if busy > 0.0 {
            100.0 * (1.0 - report.run_seconds / busy)
        } else {
            0.0
        };
        note!(
            "{} runs ({} skipped as already in the summary, {} failed, {} on reset instances) \
             in {:.3} s on {} workers; runs {:.3} s, overhead {:.1} %; summary in {}",
            report.executed,
            report.skipped,
            report.failed,
            report.reused,
            report.wall_seconds,
            report.workers,
            report.run_seconds,
            overhead,
            output.display()
        );
    }
    if let Some(signal) = interrupted {
        let parquet = args
            .parquet
            .as_ref()
            .map_or(String::new(), |p| format!(" and writes {}", p.display()));
        // The series of the runs the interrupt stopped: their rows so far, which `--resume`
        // replaces when it runs those sets again.
        let stopped = args.series_dir.as_ref().map_or(0, |dir| {
            series_files(dir).map_or(0, |names| {
                names.iter().filter(|n| n.ends_with(".partial")).count()
            })
        });
        let series = match (&args.series_dir, stopped) {
            (Some(dir), 1..) => format!(
                "; what the stopped runs recorded is in {}/run_*.csv.partial ({stopped} {})",
                dir.display(),
                if stopped == 1 { "file" } else { "files" }
            ),
            _ => String::new(),
        };
        return Err(Failure {
            code: Interrupt::exit_status(signal) as u8,
            message: format!(
                "interrupted by {}: {} finished runs are in {} ({} left); --resume continues{parquet}{series}",
                Interrupt::signal_name(signal),
                report.executed + report.skipped,
                output.display(),
                report.total - report.executed - report.skipped
            ),
        });
    }
    if report.failed > 0 {
        return Err(Failure {
            code: 3,
            message: format!(
                "{} of {} runs failed (status `failed`, the error in the `error` column of {})",
                report.failed,
                report.executed,
                output.display()
            ),
        });
    }
    Ok(())
}

/// Refuses, before the first run, outputs that would overwrite an input (the system, its FMUs
/// and parameter files, the --sets file) or each other, or that cannot be written (see
/// [`orchestrator::output::check_target`]).
/// Locks the summary `path` (creating it empty if missing) for this sweep; refused while another
/// sweep holds it, and, without `resume`, if another sweep wrote it since the check for it.
fn lock_summary(path: &Path, resume: bool) -> Result<std::fs::File, Failure> {
    // A run writing its result to the same name: its rename at the end would replace the
    // summary.
    let partial = orchestrator::output::partial_path(path);
    if let Err(orchestrator::output::OutputError::TargetLocked { .. }) =
        orchestrator::output::refuse_locked_target(&partial)
    {
        return Err(Failure {
            code: 1,
            message: format!(
                "{} is being written by another run (its {} is locked); wait for it or choose \
                 another --output",
                path.display(),
                partial.display()
            ),
        });
    }
    let file = match orchestrator::output::open_locked(path) {
        Ok(file) => file,
        Err(orchestrator::output::LockError::Held) => {
            return Err(Failure {
                code: 1,
                message: format!(
                    "{} is being written by another sweep (it is locked); wait for it or \
                     choose another --output",
                    path.display()
                ),
            });
        }
        Err(orchestrator::output::LockError::NotOwn(what)) => {
            return Err(bad_input(format!(
                "refusing to write the summary {}: it is {what}; remove it or choose another \
                 --output",
                path.display()
            )));
        }
        Err(orchestrator::output::LockError::Io(e)) => {
            return Err(bad_input(format!(
                "cannot open or lock {}: {e}",
                path.display()
            )));
        }
    };
    let written = file.metadata().map(|m| m.len() > 0).unwrap_or(false);
    if written && !resume {
        return Err(bad_input(format!(
            "{} exists: add --resume to continue that sweep, or remove it",
            path.display()
        )));
    }
    Ok(file)
}

fn check_outputs(args: &SweepArgs, summary: &Path, spec: &SystemSpec) -> Result<(), Failure> {
    let mut inputs = system_inputs(&args.system, Some(spec));
    if let Some(sets) = &args.sets {
        inputs.file(sets, "the --sets file");
    }
    let mut with_summary = inputs.clone();
    with_summary.file(summary, "the summary (--output)");
    if let Some(parquet) = &args.parquet {
        check_output(parquet, &with_summary)?;
        inputs.file(parquet, "the --parquet file");
    }
    check_output(summary, &inputs)?;
    if let Some(dir) = &args.series_dir {
        if dir.exists() && !dir.is_dir() {
            return Err(bad_input(format!(
                "--series-dir {}: exists and is not a directory",
                dir.display()
            )));
        }
        // A series file `run_NNNNN.csv` must not be an input or another output either.
        let mut protected = vec![(args.system.clone(), "the system file")];
        protected.extend(spec.components.iter().map(|c| (c.source.clone(), "an FMU")));
        protected.extend(args.sets.iter().map(|p| (p.clone(), "the --sets file")));
        protected.push((summary.to_path_buf(), "the summary (--output)"));
        protected.extend(
            args.parquet
                .iter()
                .map(|p| (p.clone(), "the --parquet file")),
        );
        let in_dir = |path: &Path| {
            let parent = path.parent().filter(|p| !p.as_os_str().is_empty());
            let parent = parent.unwrap_or(Path::new("."));
            match (parent.canonicalize(), dir.canonicalize()) {
                (Ok(a), Ok(b)) => a == b,
                _ => false,
            }
        };
        for (path, what) in &protected {
            let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if is_series_file(name, false) && in_dir(path) {
                return Err(bad_input(format!(
                    "refusing to write series files into {}: {} is {what}",
                    dir.display(),
                    path.display()
                )));
            }
        }
    }
    Ok(())
}

/// Whether `name` is a series file's, `run_NNNNN.csv` (or, with `partial`, its `.partial`).
fn is_series_file(name: &str, partial: bool) -> bool {
    let stem = name
        .strip_suffix(".csv.partial")
        .filter(|_| partial)
        .or_else(|| name.strip_suffix(".csv"));
    stem.and_then(|s| s.strip_prefix("run_"))
        .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
}

/// The names of the series files in `dir`, `run_NNNNN.csv` and their `.partial` files.
fn series_files(dir: &Path) -> std::io::Result<Vec<String>> {
    Ok(std::fs::read_dir(dir)?
        .filter_map(|entry| entry.ok()?.file_name().into_string().ok())
        .filter(|name| is_series_file(name, true))
        .collect())
}

/// Locks the series directory for this sweep (held until it ends) and, without `--resume`,
/// refuses one that already holds series files: a second sweep on the same directory replaced
/// the first one's `run_NNNNN.csv` (silently, even while the first was writing them), so that
/// the first summary no longer matched its series.
fn lock_series_dir(dir: &Path, resume: bool) -> Result<std::fs::File, Failure> {
    let handle = std::fs::File::open(dir)
        .map_err(|e| bad_input(format!("--series-dir {}: {e}", dir.display())))?;
    match handle.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            return Err(Failure {
                code: 1,
                message: format!(
                    "--series-dir {} is being written by another sweep (it is locked); wait for \
                     it or choose another --series-dir",
                    dir.display()
                ),
            });
        }
        Err(std::fs::TryLockError::Error(e)) => {
            return Err(bad_input(format!(
                "--series-dir {}: cannot lock it: {e}",
                dir.display()
            )));
        }
    }
    if resume {
        return Ok(handle);
    }
    let mut series =
        series_files(dir).map_err(|e| bad_input(format!("--series-dir {}: {e}", dir.display())))?;
    if series.is_empty() {
        return Ok(handle);
    }
    series.sort();
    let more = if series.len() > 1 {
        format!(" and {} more", series.len() - 1)
    } else {
        String::new()
    };
    Err(bad_input(format!(
        "--series-dir {} already holds series files ({}{more}), of another sweep or of an \
         earlier start of this one: remove them, choose another --series-dir, or add --resume \
         to continue the sweep whose summary they belong to",
        dir.display(),
        series[0]
    )))
}

/// The unit of a metric's value: the variable's unit, times seconds for `integral`.
fn metric_unit(metric: &Metric, system: &SweepSystem) -> Option<String> {
    let unit = system.unit(&metric.variable)?;
    Some(match metric.reduction {
        orchestrator::sweep::Reduction::Integral => format!("{unit}.s"),
        _ => unit,
    })
}
