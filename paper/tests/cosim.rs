//! The co-simulation study of the split plant on the packaged FMUs, over a short run: the split
//! plant converges to the monolithic one, extrapolation (input derivatives through
//! HydraulicDrive's and Arm's fmi2SetRealInputDerivatives) beats holding, the error-controlled
//! master meets its error with fewer steps, and COSIM.md and its figures come out.

mod common;

use orchestrator::{
    Algorithm, CouplingOptions, Extrapolation, MemoryRecorder, RecordOptions, Simulation,
    SimulationConfig, SystemBuilder,
};
use paper::cosim::{self, Benchmark, CosimOptions, GRID, Scheme, Section};

fn options(dir: &std::path::Path) -> CosimOptions {
    common::with_packaged_system(|_, _| ());
    CosimOptions {
        fmu_dir: common::root().join("target").join("fmu"),
        docs: dir.join("docs"),
        out: dir.join("out"),
        stop: 0.4,
        jobs: 2,
    }
}

#[test]
fn the_study_measures_convergence_extrapolation_and_step_control() {
    let dir = tempfile::tempdir().expect("dir");
    let options = options(dir.path());
    let plan = [
        (Scheme::Fixed(Algorithm::Jacobi), 1e-3),
        (Scheme::Fixed(Algorithm::Jacobi), 1e-4),
        (Scheme::Extrapolated(Extrapolation::Quadratic), 1e-3),
        (Scheme::Controlled(1e-4), GRID),
        (Scheme::Controlled(1e-3), GRID),
        (Scheme::ControlledIterated(1e-3), GRID),
    ];
    let open = cosim::run_all(&options, Benchmark::OpenLoop, &plan, &|_| {}).expect("open loop");
    for p in &open {
        assert!(p.stable && p.failure.is_none(), "{p:?}");
    }
    let [coarse, fine, extrapolated, controlled] = [&open[0], &open[1], &open[2], &open[3]];
    // Iterated steps are judged by the implicit step's estimate: at the same tolerance they
    // are much longer than the explicit ones (79 against 170 steps here), and the error stays
    // within the goal.
    let (explicit, iterated) = (&open[4], &open[5]);
    // (Judged by the predictor's mismatch alone, as before, they took 169 steps against 170.)
    assert!(
        iterated.steps * 3 < explicit.steps * 2,
        "{explicit:?} {iterated:?}"
    );
    assert!(iterated.error_q < cosim::GOAL_ERROR, "{iterated:?}");
    // Held inputs: first order in the step.
    assert!(
        fine.error_q < coarse.error_q / 5.0,
        "{} {}",
        coarse.error_q,
        fine.error_q
    );
    assert!(fine.error_q < 1e-4, "{}", fine.error_q);
    // Extrapolated and interpolated inside the FMUs: far better at the same step.
    assert!(
        extrapolated.error_q < coarse.error_q / 10.0,
        "{} {}",
        coarse.error_q,
        extrapolated.error_q
    );
    // The error-controlled master: within the goal's error, with fewer steps than the fine
    // fixed step, and with its estimate and the bonds' residual reported.
    assert!(controlled.error_q < cosim::GOAL_ERROR, "{controlled:?}");
    assert!(controlled.steps < fine.steps / 3, "{controlled:?}");
    assert!(
        controlled.believed_q.is_some_and(|b| b > 0.0),
        "{controlled:?}"
    );
    let (residual, transferred) = controlled.residual.expect("bond residual");
    assert!(
        transferred > 0.0 && residual.abs() < transferred,
        "{residual} {transferred}"
    );
    assert!(controlled.step_sizes.iter().any(|&(_, h)| h > 10.0 * GRID));

    // The closed loop: the controller's 2 ms samples are compared at every instant (a run that
    // missed one would fail), under both executors.
    let plan = [
        (Scheme::Fixed(Algorithm::GaussSeidel), 2e-4),
        (Scheme::Controlled(1e-3), GRID),
    ];
    let closed =
        cosim::run_all(&options, Benchmark::ClosedLoop, &plan, &|_| {}).expect("closed loop");
    for p in &closed {
        assert!(p.stable && p.failure.is_none(), "{p:?}");
        assert!(p.error_q < 1e-3, "{p:?}");
    }

    let mut sections = Vec::new();
    for (benchmark, points) in [(Benchmark::OpenLoop, open), (Benchmark::ClosedLoop, closed)] {
        let figures =
            cosim::figures(benchmark, &points, &options.docs.join("figures")).expect("figures");
        for figure in &figures {
            let png = options.docs.join("figures").join(figure);
            assert!(
                std::fs::metadata(&png).is_ok_and(|m| m.len() > 1000),
                "{png:?}"
            );
        }
        sections.push(Section {
            benchmark,
            points,
            figures,
        });
    }
    let md = cosim::markdown(&sections, options.stop);
    for text in [
        "Open loop",
        "Closed loop",
        "Largest stable fixed step",
        "error-controlled",
        "cosim_open_cost.png",
    ] {
        assert!(md.contains(text), "{text} missing");
    }
}

#[test]
fn input_derivatives_reach_the_split_fmus() {
    let dir = tempfile::tempdir().expect("dir");
    let options = options(dir.path());
    let (spec, _archive) =
        orchestrator::ssp::read_system(&options.fmu_dir.join("split.ssp")).expect("split.ssp");
    let run = |input_derivatives: bool| {
        let mut spec = spec.clone();
        spec.coupling = None;
        let system = SystemBuilder::from_spec(&spec).build().expect("build");
        let config = SimulationConfig {
            stop_time: Some(0.2),
            step_size: Some(1e-3),
            ..SimulationConfig::default()
        };
        let mut simulation = Simulation::new(system, &config).expect("simulation");
        simulation
            .set_coupling(CouplingOptions {
                extrapolation: Extrapolation::Linear,
                input_derivatives,
                ..CouplingOptions::default()
            })
            .expect("coupling");
        let mut recorder = MemoryRecorder::new(RecordOptions {
            variables: vec!["arm.joint[1].q".to_owned()],
            ..RecordOptions::default()
        });
        simulation.run(&mut recorder).expect("run");
        recorder.series("arm.joint[1].q").expect("q")
    };
    let (interpolated, held_mean) = (run(true), run(false));
    assert_eq!(interpolated.len(), held_mean.len());
    // The same extrapolation, once as derivatives the FMUs integrate against, once as the
    // polynomial's mean held over the step: the trajectories differ.
    let largest = interpolated
        .iter()
        .zip(&held_mean)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(largest > 1e-9, "{largest:e}");
}

/// An iterated step that never settles (a tolerance of 1e-300 and 10^8 repetitions allowed)
/// still answers an interrupt: the repetitions stop, and the run ends after that step. The run
/// loop polls the interrupt only between communication steps, so such a run once went on for
/// good after the first Ctrl-C.
#[test]
fn an_interrupt_ends_a_step_that_is_iterated_without_end() {
    let dir = tempfile::tempdir().expect("dir");
    let options = options(dir.path());
    let (mut spec, _archive) =
        orchestrator::ssp::read_system(&options.fmu_dir.join("split.ssp")).expect("split.ssp");
    spec.coupling = None;
    let system = SystemBuilder::from_spec(&spec).build().expect("build");
    let config = SimulationConfig {
        stop_time: Some(2.0),
        step_size: Some(1e-4),
        ..SimulationConfig::default()
    };
    let mut simulation = Simulation::new(system, &config).expect("simulation");
    simulation
        .set_coupling(CouplingOptions {
            extrapolation: Extrapolation::Quadratic,
            iterations: 100_000_000,
            step_control: Some(orchestrator::StepControl {
                tolerance: 1e-300,
                max_step: 0.05,
                rollback: true,
            }),
            ..CouplingOptions::default()
        })
        .expect("coupling");
    let interrupt = orchestrator::interrupt::Interrupt::new();
    simulation.set_interrupt(interrupt.clone());
    let started = std::time::Instant::now();
    let requester = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(300));
        interrupt.request();
    });
    let result = simulation.run(&mut MemoryRecorder::new(RecordOptions::default()));
    requester.join().expect("requester");
    assert!(
        matches!(
            result,
            Err(orchestrator::OrchestratorError::Interrupted { .. })
        ),
        "{result:?}"
    );
    assert!(
        started.elapsed() < std::time::Duration::from_secs(30),
        "{:?}",
        started.elapsed()
    );
}
