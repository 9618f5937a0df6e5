//! Sweeps on the test FMUs: metrics against a direct computation on a `MemoryRecorder` run,
//! failing runs recorded without stopping the others, `resume` skipping finished runs, an
//! interrupt keeping the finished rows; the scheduler `parallel` itself.

mod support;

use std::path::Path;

use orchestrator::interrupt::Interrupt;
use orchestrator::spec::{
    ComponentSpec, ConnectionSpec, ExperimentSpec, Origin, ParameterSpec, SystemSpec,
};
use orchestrator::sweep::params::{grid, parse_axis};
use orchestrator::sweep::{
    Metric, ParameterSet, RunStatus, SweepOptions, SweepSystem, parallel, run_sets, run_to_summary,
};
use orchestrator::{MemoryRecorder, RecordOptions, Simulation, SimulationConfig, Value};
use support::*;

/// src (y = k*sin(t) + y0) -> g (y = k*u), 100 steps of 0.01.
fn spec(dir: &Path) -> SystemSpec {
    let component = |name: &str, model: Model, parameters| ComponentSpec {
        name: name.to_owned(),
        source: write_fmu(dir, model),
        shown_as: None,
        parameters,
        decimation: 1,
        origin: Origin::default(),
        placement: orchestrator::remote::Placement::default(),
    };
    SystemSpec {
        name: "chain".to_owned(),
        components: vec![
            component(
                "src",
                Model::Source,
                vec![ParameterSpec::new(
                    "y0",
                    Value::Real(0.25),
                    Origin::default(),
                )],
            ),
            component("g", Model::Gain, Vec::new()),
        ],
        connections: vec![ConnectionSpec {
            from: ("src".to_owned(), "y".to_owned()),
            to: ("g".to_owned(), "u".to_owned()),
            origin: Origin::default(),
        }],
        experiment: ExperimentSpec {
            start_time: Some(0.0),
            stop_time: Some(1.0),
            step_size: Some(0.01),
            algorithm: None,
        },
        coupling: None,
    }
}

fn metrics() -> Vec<Metric> {
    [
        "min(g.y)",
        "max(g.y)",
        "max_abs(g.y)",
        "mean(g.y)",
        "rms(g.y)",
        "final(g.y)",
        "integral(g.y)",
        "final(g.steps)",
    ]
    .iter()
    .map(|m| Metric::parse(m).unwrap())
    .collect()
}

fn sets(axes: &[&str]) -> Vec<ParameterSet> {
    let axes: Vec<_> = axes.iter().map(|a| parse_axis(a).unwrap()).collect();
    grid(&axes, false).unwrap()
}

#[test]
fn metrics_equal_a_direct_computation_on_the_recorded_series() {
    let dir = tempfile::tempdir().unwrap();
    let system = SweepSystem::open(spec(dir.path()), SimulationConfig::default()).unwrap();
    let sets = sets(&["src.k=-1.5,2", "g.k=3"]);
    let options = SweepOptions {
        metrics: metrics(),
        jobs: 2,
        ..SweepOptions::default()
    };
    let indexed: Vec<_> = sets.iter().cloned().enumerate().collect();
    let mut outcomes = Vec::new();
    run_sets(&system, &indexed, &options, &mut |o| outcomes.push(o));
    assert_eq!(outcomes.len(), 2);
    outcomes.sort_by_key(|o| o.index);
    for (set, outcome) in sets.iter().zip(&outcomes) {
        assert_eq!(outcome.status, RunStatus::Ok);
        // The same system, recorded in full.
        let built = system.builder(set).build().unwrap();
        let mut memory = MemoryRecorder::new(RecordOptions {
            variables: vec!["g.y".to_owned(), "g.steps".to_owned()],
            ..RecordOptions::default()
        });
        Simulation::new(built, &SimulationConfig::default())
            .unwrap()
            .run(&mut memory)
            .unwrap();
        let y = memory.series("g.y").unwrap();
        let t = &memory.times;
        assert_eq!(y.len(), 101);
        let n = y.len() as f64;
        let integral: f64 = (1..y.len())
            .map(|i| 0.5 * (t[i] - t[i - 1]) * (y[i] + y[i - 1]))
            .sum();
        let expected = [
            y.iter().copied().fold(f64::INFINITY, f64::min),
            y.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            y.iter().map(|v| v.abs()).fold(0.0, f64::max),
            y.iter().sum::<f64>() / n,
            (y.iter().map(|v| v * v).sum::<f64>() / n).sqrt(),
            y[y.len() - 1],
            integral,
            memory.series("g.steps").unwrap()[100],
        ];
        for (k, (got, want)) in outcome.metrics.iter().zip(expected).enumerate() {
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                "metric {k} of {set:?}: {got} vs {want}"
            );
        }
        // The set's parameters were applied: at t = 1, Jacobi gives g the source's output of
        // the step before, y = g.k * (src.k * sin(0.99) + 0.25).
        let src_k: f64 = set.values[0].1.parse().unwrap();
        let want = 3.0 * (src_k * 0.99f64.sin() + 0.25);
        assert!(
            (outcome.metrics[5] - want).abs() < 1e-9,
            "{} vs {want}",
            outcome.metrics[5]
        );
        assert_eq!(outcome.metrics[7], 100.0);
    }
}

#[test]
fn a_failing_run_is_recorded_and_the_others_finish() {
    let dir = tempfile::tempdir().unwrap();
    let system = SweepSystem::open(spec(dir.path()), SimulationConfig::default()).unwrap();
    // fail_at = 0.5 makes g's fmi2DoStep fail at t = 0.5; -1 never fails; "x" is not a number.
    let sets = sets(&["g.fail_at=-1,0.5,x,-1"]);
    let summary = dir.path().join("summary.csv");
    let options = SweepOptions {
        metrics: metrics(),
        jobs: 2,
        ..SweepOptions::default()
    };
    let report = run_to_summary(&system, &sets, &options, &summary, false, &mut |_, _| {}).unwrap();
    assert_eq!((report.total, report.executed, report.failed), (4, 4, 2));
    let mut reader = csv::Reader::from_path(&summary).unwrap();
    let header: Vec<String> = reader
        .headers()
        .unwrap()
        .iter()
        .map(str::to_owned)
        .collect();
    assert_eq!(header[..3], ["run", "g.fail_at", "status"]);
    assert_eq!(header[header.len() - 2..], ["seconds", "error"]);
    let mut rows: Vec<Vec<String>> = reader
        .records()
        .map(|r| r.unwrap().iter().map(str::to_owned).collect())
        .collect();
    rows.sort_by_key(|r| r[0].parse::<usize>().unwrap());
    assert_eq!(rows.len(), 4);
    let status: Vec<&str> = rows.iter().map(|r| r[2].as_str()).collect();
    assert_eq!(status, ["ok", "failed", "failed", "ok"]);
    let error = |r: &Vec<String>| r[r.len() - 1].clone();
    assert!(
        error(&rows[1]).contains("t = 0.5") || error(&rows[1]).contains("0.5"),
        "{}",
        error(&rows[1])
    );
    assert!(
        error(&rows[2]).contains("`x` is not a Real number"),
        "{}",
        error(&rows[2])
    );
    assert_eq!(rows[1][3], "NaN");
    assert_ne!(rows[0][3], "NaN");
    assert!(error(&rows[0]).is_empty());
}

#[test]
fn resume_skips_the_finished_runs() {
    let dir = tempfile::tempdir().unwrap();
    let system = SweepSystem::open(spec(dir.path()), SimulationConfig::default()).unwrap();
    let summary = dir.path().join("summary.csv");
    let options = SweepOptions {
        metrics: metrics(),
        jobs: 1,
        ..SweepOptions::default()
    };
    // A first sweep of 3 of the sets; the full sweep then has 6.
    let first = sets(&["src.k=1,2,3", "g.k=10"]);
    let report =
        run_to_summary(&system, &first, &options, &summary, false, &mut |_, _| {}).unwrap();
    assert_eq!(report.executed, 3);
    let all = sets(&["src.k=1,2,3,4,5,6", "g.k=10"]);
    let mut executed = Vec::new();
    let report = run_to_summary(&system, &all, &options, &summary, true, &mut |o, _| {
        executed.push(all[o.index].values[0].1.clone());
    })
    .unwrap();
    assert_eq!((report.total, report.skipped, report.executed), (6, 3, 3));
    executed.sort();
    assert_eq!(executed, ["4", "5", "6"]);
    let rows = csv::Reader::from_path(&summary).unwrap().records().count();
    assert_eq!(rows, 6);
    // Everything done: nothing runs.
    let report = run_to_summary(&system, &all, &options, &summary, true, &mut |_, _| {}).unwrap();
    assert_eq!((report.skipped, report.executed), (6, 0));
    // Other metrics: refused, the file untouched.
    let other = SweepOptions {
        metrics: vec![Metric::parse("max(g.y)").unwrap()],
        ..options.clone()
    };
    let error = run_to_summary(&system, &all, &other, &summary, true, &mut |_, _| {}).unwrap_err();
    assert!(
        error.to_string().contains("--resume needs the same"),
        "{error}"
    );
    assert_eq!(
        csv::Reader::from_path(&summary).unwrap().records().count(),
        6
    );
    // An edited row (a run number or a status no sweep writes): refused with its line, rather
    // than taken to stand for a set.
    let text = std::fs::read_to_string(&summary).unwrap();
    for (from, to, message) in [
        ("\n2,", "\nabc,", "line 4: run `abc` is not a run number"),
        (",ok,", ",done,", "status `done` is none this sweep writes"),
    ] {
        let edited = dir.path().join("edited.csv");
        assert!(text.contains(from), "{text}");
        std::fs::write(&edited, text.replacen(from, to, 1)).unwrap();
        let error =
            run_to_summary(&system, &all, &options, &edited, true, &mut |_, _| {}).unwrap_err();
        assert!(error.to_string().contains(message), "{error}");
    }
}

#[test]
fn an_interrupt_keeps_the_finished_rows_and_starts_no_new_run() {
    let dir = tempfile::tempdir().unwrap();
    // 10^5 steps a run, so that a run is in progress when the interrupt comes.
    let config = SimulationConfig {
        step_size: Some(1e-5),
        ..SimulationConfig::default()
    };
    let system = SweepSystem::open(spec(dir.path()), config).unwrap();
    let summary = dir.path().join("summary.csv");
    let interrupt = Interrupt::new();
    let options = SweepOptions {
        metrics: metrics(),
        jobs: 1,
        interrupt: Some(interrupt.clone()),
        ..SweepOptions::default()
    };
    let all = sets(&["src.k=1,2,3,4,5,6,7,8"]);
    let report = run_to_summary(
        &system,
        &all,
        &options,
        &summary,
        false,
        &mut |_, report| {
            if report.executed == 2 {
                interrupt.request();
            }
        },
    )
    .unwrap();
    // The worker may have finished one more run before the request was seen, or been stopped
    // in the middle of one (not a finished run, no row); it started no run after that.
    assert!((2..=3).contains(&report.executed), "{report:?}");
    assert!(report.executed + report.interrupted <= 3, "{report:?}");
    let rows = csv::Reader::from_path(&summary).unwrap().records().count();
    assert_eq!(rows, report.executed);
    let done = report.executed;
    // Resumed without the interrupt: the others run.
    let options = SweepOptions {
        interrupt: None,
        ..options
    };
    let report = run_to_summary(&system, &all, &options, &summary, true, &mut |_, _| {}).unwrap();
    assert_eq!((report.skipped, report.executed), (done, 8 - done));
}

#[test]
fn series_files_are_written_per_run() {
    let dir = tempfile::tempdir().unwrap();
    let system = SweepSystem::open(spec(dir.path()), SimulationConfig::default()).unwrap();
    let series = dir.path().join("series");
    std::fs::create_dir(&series).unwrap();
    let options = SweepOptions {
        metrics: vec![Metric::parse("final(g.y)").unwrap()],
        jobs: 2,
        series_dir: Some(series.clone()),
        series: RecordOptions {
            variables: vec!["g.y".to_owned()],
            ..RecordOptions::default()
        },
        ..SweepOptions::default()
    };
    let sets = sets(&["src.k=1,2,3"]);
    let indexed: Vec<_> = sets.iter().cloned().enumerate().collect();
    let mut outcomes = Vec::new();
    run_sets(&system, &indexed, &options, &mut |o| outcomes.push(o));
    for outcome in &outcomes {
        let path = orchestrator::sweep::series_path(&series, outcome.index);
        assert_eq!(outcome.series.as_deref(), Some(path.as_path()));
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "time,g.y");
        assert_eq!(lines.len(), 102);
        let last: f64 = lines[101].split(',').nth(1).unwrap().parse().unwrap();
        assert_eq!(last, outcome.metrics[0]);
    }
}

#[test]
fn parallel_runs_every_item_once_and_reports_on_the_calling_thread() {
    let caller = std::thread::current().id();
    let items: Vec<u64> = (0..200).collect();
    for jobs in [1, 2, 3] {
        let mut seen = vec![0; items.len()];
        let mut order = Vec::new();
        let threads = std::sync::Mutex::new(std::collections::HashSet::new());
        parallel(
            jobs,
            &items,
            None,
            |k, x| {
                threads.lock().unwrap().insert(std::thread::current().id());
                // Enough work that the workers overlap.
                std::thread::sleep(std::time::Duration::from_micros(200));
                (k, x * x)
            },
            |k, (kk, square)| {
                assert_eq!(std::thread::current().id(), caller);
                assert_eq!((k, square), (kk, items[k] * items[k]));
                seen[k] += 1;
                order.push(k);
            },
        );
        assert!(seen.iter().all(|&n| n == 1), "jobs {jobs}: {seen:?}");
        let threads = threads.into_inner().unwrap();
        if jobs == 1 {
            // One worker: the calling thread, in order.
            assert_eq!(threads.len(), 1);
            assert!(threads.contains(&caller));
            assert!(order.windows(2).all(|w| w[0] < w[1]));
        } else {
            assert!(!threads.contains(&caller));
            assert!(
                threads.len() <= jobs,
                "jobs {jobs}: {} threads",
                threads.len()
            );
        }
    }
    // No items: nothing is called.
    parallel(
        2,
        &[] as &[u8],
        None,
        |_, _| unreachable!(),
        |_, ()| unreachable!(),
    );
}

#[test]
fn parallel_starts_no_item_after_an_interrupt() {
    let items: Vec<usize> = (0..100).collect();
    for jobs in [1, 2] {
        let stop = Interrupt::new();
        let started = std::sync::atomic::AtomicUsize::new(0);
        let mut done = 0;
        parallel(
            jobs,
            &items,
            Some(&stop),
            |_, _| {
                started.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                std::thread::sleep(std::time::Duration::from_millis(1));
            },
            |k, ()| {
                done += 1;
                if k == 10 || done == 10 {
                    stop.request();
                }
            },
        );
        let started = started.into_inner();
        // Every item started was finished and reported; after the stop only the items already
        // taken (one per worker, more only if this thread lagged behind the workers).
        assert_eq!(started, done, "jobs {jobs}");
        assert!(
            (10..50).contains(&done),
            "jobs {jobs}: {done} items after a stop at the 10th"
        );
    }
}

/// Calls `use_it` with the paper's system `target/fmu/paper.ssp`, packaged by `cargo xtask fmu`
/// if it is not there. The packaging and `use_it` hold the lock `target/fmu-package.lock`, which
/// the `paper` crate's tests take too, so that no test reads an archive another one rewrites.
fn with_paper_ssp<T>(use_it: impl FnOnce(&Path) -> T) -> T {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf();
    let target = root.join("target");
    std::fs::create_dir_all(&target).unwrap();
    let lock = std::fs::File::create(target.join("fmu-package.lock")).unwrap();
    lock.lock().unwrap();
    let ssp = target.join("fmu/paper.ssp");
    if !ssp.exists() {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let status = std::process::Command::new(cargo)
            .args(["run", "--release", "--quiet", "-p", "xtask", "--", "fmu"])
            .current_dir(&root)
            .status()
            .unwrap();
        assert!(status.success(), "cargo xtask fmu: {status}");
    }
    let value = use_it(&ssp);
    drop(lock);
    value
}

/// The paper's system, its description edited by `edit`, opened for a sweep with `config`; the
/// archive is kept alongside (the FMUs are read from it).
fn paper_system(
    edit: impl FnOnce(&mut SystemSpec),
    config: SimulationConfig,
) -> (SweepSystem, Option<orchestrator::ssp::SspArchive>) {
    with_paper_ssp(|ssp| {
        let (mut spec, archive) = orchestrator::ssp::read_system(ssp).unwrap();
        edit(&mut spec);
        (SweepSystem::open(spec, config).unwrap(), archive)
    })
}

/// Every metric of the paper system's runs that say something about a leftover: the errors,
/// the plant's final state and the controller's adaptation.
fn paper_metrics() -> Vec<Metric> {
    [
        "max_abs(controller.error[1])",
        "max_abs(controller.error[2])",
        "rms(controller.error[1])",
        "integral(controller.error[2])",
        "final(plant.joint[1].q)",
        "final(plant.joint[2].q)",
        "mean(controller.valve[1].u)",
        "final(controller.valve[2].u)",
    ]
    .iter()
    .map(|m| Metric::parse(m).unwrap())
    .collect()
}

/// `(index, status, metric bits, reused)` of every run of `sets`, in set order.
fn outcomes(
    system: &SweepSystem,
    sets: &[ParameterSet],
    options: &SweepOptions,
) -> Vec<(usize, RunStatus, Vec<u64>, bool)> {
    let indexed: Vec<_> = sets.iter().cloned().enumerate().collect();
    let mut all = Vec::new();
    run_sets(system, &indexed, options, &mut |o| {
        let bits = o.metrics.iter().map(|m| m.to_bits()).collect();
        all.push((o.index, o.status, bits, o.reused));
    });
    all.sort_by_key(|o| o.0);
    all
}

/// Sets of `plant.payload.m` and `controller.mu[2]` from `(m, mu2)` texts.
fn paper_sets(values: &[(&str, &str)]) -> Vec<ParameterSet> {
    values
        .iter()
        .map(|(m, mu)| ParameterSet {
            values: vec![
                ("plant.payload.m".to_owned(), (*m).to_owned()),
                ("controller.mu[2]".to_owned(), (*mu).to_owned()),
            ],
        })
        .collect()
}

#[test]
fn reused_instances_give_the_runs_of_fresh_ones_bit_for_bit() {
    // A start value of the description (re-applied to every reset instance) besides the sets'.
    let (system, _archive) = paper_system(
        |spec| {
            let controller = spec
                .components
                .iter_mut()
                .find(|c| c.name == "controller")
                .unwrap();
            controller.parameters.push(ParameterSpec::new(
                "mu[1]",
                Value::Real(1.5),
                Origin::default(),
            ));
        },
        SimulationConfig {
            stop_time: Some(0.8),
            ..SimulationConfig::default()
        },
    );
    // The payload changed from the first run to the second, then not from the second to the
    // third (which changes mu[2] only), then back: anything a run leaves in an instance (a
    // state, an adapted estimate, a start value) would show in the next one.
    let sets = paper_sets(&[
        ("0", "16.91308817301156"),
        ("5", "16.91308817301156"),
        ("5", "135.30470538409248"),
        ("0", "135.30470538409248"),
        ("0", "16.91308817301156"),
        ("2.5", "40"),
    ]);
    let metrics = paper_metrics();
    for jobs in [1, 2] {
        let reusing = SweepOptions {
            metrics: metrics.clone(),
            jobs,
            ..SweepOptions::default()
        };
        assert!(reusing.reuse, "reuse is the default");
        let fresh = SweepOptions {
            reuse: false,
            ..reusing.clone()
        };
        let with = outcomes(&system, &sets, &reusing);
        let without = outcomes(&system, &sets, &fresh);
        assert_eq!(with.len(), sets.len());
        for ((i, status, bits, _), (j, status_fresh, bits_fresh, reused)) in
            with.iter().zip(&without)
        {
            assert_eq!((i, status), (j, &RunStatus::Ok));
            assert_eq!(status, status_fresh);
            assert_eq!(
                bits, bits_fresh,
                "run {i} ({:?}) with reuse",
                sets[*i].values
            );
            assert!(!reused, "run {i} without reuse reused its instances");
        }
        // The runs were different runs (a leftover could not hide behind equal sets), and the
        // ones after each worker's first ran on reset instances.
        assert_ne!(with[0].2, with[1].2);
        assert_ne!(with[1].2, with[2].2);
        assert_eq!(with[0].2, with[4].2, "the same set gives the same run");
        let reused = with.iter().filter(|o| o.3).count();
        assert!(
            reused >= sets.len() - jobs,
            "jobs {jobs}: {reused} of {} runs on reset instances",
            sets.len()
        );
        // The sweep's report counts the runs on reset instances.
        let dir = tempfile::tempdir().unwrap();
        let summary = dir.path().join("summary.csv");
        let report = run_to_summary(
            &system,
            &sets[..2],
            &reusing,
            &summary,
            false,
            &mut |_, _| {},
        )
        .unwrap();
        assert_eq!(report.executed, 2);
        // One worker runs the second set on reset instances; with two, the second set runs on
        // reset ones only if the first worker took it before the second one started (it did
        // under load, which made an exact count flaky).
        if report.workers == 1 {
            assert_eq!(report.reused, 1);
        } else {
            assert!(
                report.reused <= 1,
                "{} runs on reset instances",
                report.reused
            );
        }
    }
}

#[test]
fn a_failed_run_on_reset_instances_is_the_fresh_run_and_the_next_one_is_clean() {
    let (system, _archive) = paper_system(
        |_| {},
        SimulationConfig {
            stop_time: Some(0.4),
            ..SimulationConfig::default()
        },
    );
    // mu[2] = -1 is refused by the controller (fmi2Discard on fmi2SetReal): the run fails on
    // the reset instances of the first, is run again on fresh ones, fails the same way; the
    // third starts on fresh instances (a failed run's are never kept), the fourth on the
    // third's. "x" fails before any FMU call (not a Real number).
    let sets = paper_sets(&[
        ("0", "16.91308817301156"),
        ("0", "-1"),
        ("5", "16.91308817301156"),
        ("x", "16.91308817301156"),
        ("5", "40"),
        ("5", "16.91308817301156"),
    ]);
    let options = SweepOptions {
        metrics: paper_metrics(),
        jobs: 1,
        ..SweepOptions::default()
    };
    let with = outcomes(&system, &sets, &options);
    let without = outcomes(
        &system,
        &sets,
        &SweepOptions {
            reuse: false,
            ..options.clone()
        },
    );
    let names: Vec<&str> = with.iter().map(|o| o.1.name()).collect();
    assert_eq!(names, ["ok", "failed", "ok", "failed", "ok", "ok"]);
    for (a, b) in with.iter().zip(&without) {
        assert_eq!(a.1, b.1, "run {}: the same status and error text", a.0);
        // NaN metrics of failed runs are the same NaN.
        assert_eq!(a.2, b.2, "run {}", a.0);
    }
    assert!(
        with[1].1.message().contains("mu[2]"),
        "{}",
        with[1].1.message()
    );
    assert!(
        with[3].1.message().contains("`x` is not a Real number"),
        "{}",
        with[3].1.message()
    );
    let reused: Vec<bool> = with.iter().map(|o| o.3).collect();
    assert_eq!(reused, [false, false, false, false, false, true]);
    assert_eq!(with[2].2, with[5].2);
}

#[test]
fn an_fmu_whose_reset_fails_is_instantiated_for_every_run() {
    // The test models' fmi2Reset returns fmi2Error: every run instantiates, nothing fails.
    let dir = tempfile::tempdir().unwrap();
    let system = SweepSystem::open(spec(dir.path()), SimulationConfig::default()).unwrap();
    let sets = sets(&["src.k=1,2,3", "g.k=1,-2"]);
    let options = SweepOptions {
        metrics: metrics(),
        jobs: 1,
        ..SweepOptions::default()
    };
    let with = outcomes(&system, &sets, &options);
    let without = outcomes(
        &system,
        &sets,
        &SweepOptions {
            reuse: false,
            ..options.clone()
        },
    );
    assert_eq!(with.len(), 6);
    for (a, b) in with.iter().zip(&without) {
        assert_eq!((&a.1, &a.2), (&RunStatus::Ok, &b.2));
        assert!(!a.3);
    }
}

#[test]
fn the_cli_reuses_instances_unless_told_not_to_and_the_summary_is_the_same() {
    let dir = tempfile::tempdir().unwrap();
    // The closing report and the summary's rows by run, without the `seconds` column.
    let sweep = |ssp: &Path, extra: &[&str], output: &str| -> (String, Vec<Vec<String>>) {
        let run = std::process::Command::new(env!("CARGO_BIN_EXE_orchestrator"))
            .arg("sweep")
            .arg(ssp)
            .args([
                "--grid",
                "plant.payload.m=0,5",
                "--grid",
                "controller.mu[2]=16.91308817301156,135.30470538409248",
                "--metric",
                "max_abs(controller.error[2])",
                "--metric",
                "final(plant.joint[1].q)",
                "--stop-time",
                "0.4",
                "--jobs",
                "1",
                "--output",
                output,
            ])
            .args(extra)
            .current_dir(dir.path())
            .output()
            .unwrap();
        let report = String::from_utf8_lossy(&run.stderr).into_owned();
        assert!(run.status.success(), "{report}");
        let mut reader = csv::Reader::from_path(dir.path().join(output)).unwrap();
        let seconds = reader
            .headers()
            .unwrap()
            .iter()
            .position(|h| h == "seconds")
            .unwrap();
        let mut rows: Vec<Vec<String>> = reader
            .records()
            .map(|r| {
                let row = r.unwrap();
                row.iter()
                    .enumerate()
                    .filter(|&(i, _)| i != seconds)
                    .map(|(_, v)| v.to_owned())
                    .collect()
            })
            .collect();
        rows.sort_by_key(|r| r[0].parse::<usize>().unwrap());
        (report, rows)
    };
    let ((reusing, with), (fresh, without)) = with_paper_ssp(|ssp| {
        (
            sweep(ssp, &[], "reuse.csv"),
            sweep(ssp, &["--no-reuse"], "fresh.csv"),
        )
    });
    assert_eq!(with.len(), 4);
    // The values as text: the shortest form of each f64, so equal text is equal bits.
    assert_eq!(with, without);
    assert!(reusing.contains("3 on reset instances"), "{reusing}");
    assert!(fresh.contains("0 on reset instances"), "{fresh}");
}
