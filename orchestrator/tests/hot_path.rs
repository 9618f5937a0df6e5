//! The stepping path allocates nothing: 1000 ticks under a counting global allocator, for both
//! algorithms, with Real, Integer and Boolean connections (the executor's out-of-line entries)
//! and with Real connections only, with a decimated component and without, through `step`,
//! `advance` and with CSV recording of every output; and a system with the FMI 3.0 test model
//! (scalar Float64, an array element, Int64 and Boolean routed through the scalar view).
//! The coupling loop's communication steps allocate nothing either: with step control and
//! rollback (saving every consumer's FMU state each step), iterated steps, a bond, a decimated
//! component and an algebraic loop solved by Newton.

mod support;

use std::alloc::System;

use std::sync::Mutex;

use orchestrator::{
    Algorithm, Bond, CouplingOptions, CouplingReport, CsvRecorder, Extrapolation, IterationMethod,
    LoopSolver, RecordOptions, Recorder, Simulation, SimulationConfig, StepControl, SystemBuilder,
    Value,
};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};
use support::*;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

// The counter is process-wide: the tests take turns, as parallel ones would disturb it.
static COUNTING: Mutex<()> = Mutex::new(());

/// Fails unless the counting allocator sees an allocation (else every test here would pass).
fn assert_counting() {
    let probe = Region::new(GLOBAL);
    drop(std::hint::black_box(Box::new(1u64)));
    assert!(
        probe.change().allocations > 0,
        "the counting allocator is not active"
    );
}

#[test]
fn ticks_do_not_allocate() {
    let _turn = COUNTING
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let dir = tempfile::tempdir().expect("dir");
    let src = write_fmu(dir.path(), Model::Source);
    let gain = write_fmu(dir.path(), Model::Gain);
    let int = write_fmu(dir.path(), Model::Integrator);
    let model3 = write_fmu3(dir.path());
    // Decimation 3 compiles the due tests into the executor; 1 leaves them out.
    for (algorithm, decimation, all_real, fmi3) in [
        (Algorithm::Jacobi, 3, false, false),
        (Algorithm::GaussSeidel, 3, false, false),
        (Algorithm::Jacobi, 1, false, false),
        (Algorithm::GaussSeidel, 1, false, false),
        (Algorithm::Jacobi, 1, true, false),
        (Algorithm::GaussSeidel, 1, true, false),
        (Algorithm::Jacobi, 1, false, true),
        (Algorithm::GaussSeidel, 1, false, true),
    ] {
        let mut builder = if fmi3 {
            SystemBuilder::new()
                .component("src", &src)
                .component("m3", &model3)
                .component("g1", &gain)
                .component("g2", &gain)
                .connect("src.y", "m3.u")
                .connect("m3.y", "g1.u")
                .connect("m3.v[2]", "g2.u")
                .connect("src.steps", "m3.big")
                .connect("src.positive", "m3.flag")
                .connect("m3.flag_out", "g2.hold")
        } else {
            SystemBuilder::new()
                .component("src", &src)
                .component("g1", &gain)
                .component("int", &int)
                .decimation(decimation)
                .component("g2", &gain)
                .connect("src.y", "g1.u")
                .connect("g1.y", "int.u")
                .connect("int.y", "g2.u")
        };
        if !all_real && !fmi3 {
            builder = builder
                .connect("src.steps", "g2.offset")
                .connect("src.positive", "g1.hold");
        }
        let system = builder.build().expect("build");
        let config = SimulationConfig {
            stop_time: Some(10.0),
            step_size: Some(1e-3),
            algorithm,
            ..SimulationConfig::default()
        };
        let mut simulation = Simulation::new(system, &config).expect("simulation");
        simulation.initialize().expect("init");
        let mut csv = CsvRecorder::create(&dir.path().join("out.csv"), RecordOptions::default())
            .expect("csv");
        csv.start(simulation.system_mut()).expect("start");

        assert_counting();

        let region = Region::new(GLOBAL);
        for _ in 0..1000 {
            assert!(simulation.step().expect("step"));
        }
        let stepping = region.change();
        assert_eq!(
            stepping.allocations, 0,
            "{algorithm:?} (FMI 3.0: {fmi3}): {stepping:?} in 1000 ticks"
        );
        assert_eq!(stepping.reallocations, 0, "{algorithm:?}");

        if fmi3 {
            // The FMI 3.0 model has a String output: the recorder's first read of it sizes that
            // column's buffer once (any String output would); later reads reuse it.
            let tick = simulation.tick();
            csv.record(simulation.system_mut(), tick).expect("record");
        }
        let region = Region::new(GLOBAL);
        for _ in 0..1000 {
            simulation.step().expect("step");
            let tick = simulation.tick();
            csv.record(simulation.system_mut(), tick).expect("record");
        }
        let recording = region.change();
        assert_eq!(
            recording.allocations, 0,
            "{algorithm:?} (FMI 3.0: {fmi3}) with CSV: {recording:?}"
        );
        let region = Region::new(GLOBAL);
        assert_eq!(simulation.advance(1000).expect("advance"), 1000);
        let advancing = region.change();
        assert_eq!(
            advancing.allocations, 0,
            "{algorithm:?} advance: {advancing:?}"
        );
        assert_eq!(simulation.tick(), 3000);
    }
}

/// x1' = k x2, x2' = -k x1 (two integrators coupled into an oscillator).
fn oscillator(dir: &std::path::Path, k: f64) -> SystemBuilder {
    let fmu = write_fmu(dir, Model::Integrator);
    SystemBuilder::new()
        .component("x1", &fmu)
        .component("x2", &fmu)
        .parameter("x1.y0", Value::Real(1.0))
        .parameter("x1.k", Value::Real(k))
        .parameter("x2.k", Value::Real(-k))
        .connect("x2.y", "x1.u")
        .connect("x1.y", "x2.u")
}

/// An initialized simulation of `builder` under the coupling loop, with a stop time far beyond
/// the steps the test takes.
fn coupled(builder: SystemBuilder, step: f64, options: CouplingOptions) -> Simulation {
    let system = builder.build().expect("build");
    let config = SimulationConfig {
        start_time: Some(0.0),
        stop_time: Some(1e5 * step),
        step_size: Some(step),
        algorithm: Algorithm::Jacobi,
        ..SimulationConfig::default()
    };
    let mut simulation = Simulation::new(system, &config).expect("simulation");
    simulation.set_coupling(options).expect("coupling");
    simulation.initialize().expect("init");
    simulation
}

/// Allocations (and reallocations) of `steps` communication steps.
fn allocations(simulation: &mut Simulation, steps: usize) -> (usize, usize) {
    let region = Region::new(GLOBAL);
    for _ in 0..steps {
        assert!(simulation.step().expect("step"));
    }
    let change = region.change();
    (change.allocations, change.reallocations)
}

/// Whether the counted steps took a case's path, from the reports before and after them.
type Exercised = fn(&CouplingReport, &CouplingReport) -> bool;

/// Each case runs `WARM_UP` communication steps (the first save creates the FMU states the
/// later ones overwrite), then is counted over `STEPS` and over `2 * STEPS` more: zero in both,
/// so nothing allocates per step. What the counted steps did (rollbacks, iterations, Newton
/// solves) is asserted from the report, so that each case exercises its path.
#[test]
fn coupling_steps_do_not_allocate() {
    const WARM_UP: usize = 20;
    const STEPS: usize = 300;
    let _turn = COUNTING
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let dir = tempfile::tempdir().expect("dir");
    let gain = write_fmu(dir.path(), Model::Gain);
    let source = write_fmu(dir.path(), Model::Source);
    let cases: Vec<(&str, Simulation, Exercised)> = vec![
        (
            "step control with rollback, a bond and a sampled component",
            coupled(
                oscillator(dir.path(), 1.0)
                    .component("sampler", &gain)
                    .decimation(50)
                    .connect("x1.y", "sampler.u"),
                1e-3,
                CouplingOptions {
                    extrapolation: Extrapolation::Quadratic,
                    step_control: Some(StepControl {
                        tolerance: 1e-6,
                        max_step: 0.2,
                        rollback: true,
                    }),
                    bonds: vec![Bond {
                        effort: "x1.y".to_owned(),
                        flow: "x2.y".to_owned(),
                    }],
                    ..CouplingOptions::default()
                },
            ),
            |before, after| after.rejected > before.rejected,
        ),
        (
            "iterated steps",
            coupled(
                oscillator(dir.path(), 10.0),
                0.15,
                CouplingOptions {
                    extrapolation: Extrapolation::Linear,
                    iterations: 60,
                    ..CouplingOptions::default()
                },
            ),
            |before, after| after.iterations > before.iterations + (after.steps - before.steps),
        ),
        (
            "Newton-iterated steps under step control (Jacobians renewed as the step changes)",
            // The sampler's instants every 50 base steps cut the 34 the control settles at
            // into 34 and 16: the step keeps changing, and with it the Jacobian.
            coupled(
                oscillator(dir.path(), 10.0)
                    .component("sampler", &gain)
                    .decimation(50)
                    .connect("x1.y", "sampler.u"),
                0.001,
                CouplingOptions {
                    extrapolation: Extrapolation::Quadratic,
                    iterations: 10,
                    iterate_by: IterationMethod::Newton,
                    step_control: Some(StepControl {
                        tolerance: 1e-3,
                        max_step: 0.2,
                        rollback: true,
                    }),
                    ..CouplingOptions::default()
                },
            ),
            |before, after| after.jacobians > before.jacobians,
        ),
        (
            "an algebraic loop solved by Newton at every point",
            // a.y = -3 a.u + steps, b.y = a.y, a.u = b.y: x = -3 x + steps, whose fixed-point
            // iteration diverges, and whose solution moves with the source's step count.
            coupled(
                SystemBuilder::new()
                    .component("src", &source)
                    .component("a", &gain)
                    .component("b", &gain)
                    .parameter("a.k", Value::Real(-3.0))
                    .connect("a.y", "b.u")
                    .connect("b.y", "a.u")
                    .connect("src.steps", "a.offset"),
                0.01,
                CouplingOptions {
                    loops: Some(LoopSolver::default()),
                    ..CouplingOptions::default()
                },
            ),
            |before, after| {
                after.newton_solves >= before.newton_solves + (after.steps - before.steps)
            },
        ),
    ];
    let mut measured = Vec::new();
    for (name, mut simulation, exercised) in cases {
        for _ in 0..WARM_UP {
            assert!(simulation.step().expect("warm-up step"), "{name}");
        }
        let before = simulation.coupling_report().expect("report");
        assert_counting();
        let once = allocations(&mut simulation, STEPS);
        let twice = allocations(&mut simulation, 2 * STEPS);
        let after = simulation.coupling_report().expect("report");
        let path = exercised(&before, &after);
        measured.push((name, once, twice, path, before, after));
    }
    // All cases measured before any assertion, so that a failure shows every count.
    let counts: Vec<_> = measured
        .iter()
        .map(|(name, once, twice, ..)| (name, once, twice))
        .collect();
    for (name, once, twice, path, before, after) in &measured {
        assert!(
            path,
            "{name}: the counted steps did not take the path under test: {before:?} {after:?}"
        );
        assert_eq!(
            (*once, *twice),
            ((0, 0), (0, 0)),
            "{name}: (allocations, reallocations) in {STEPS} and {} steps; all: {counts:?}",
            2 * STEPS
        );
    }
}
