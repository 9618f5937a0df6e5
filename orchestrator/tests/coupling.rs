//! The coupling loop (docs/COSIM.md): with constant extrapolation it is the Jacobi tick plan bit
//! for bit; higher orders and the error-controlled step lower the coupling error of two
//! integrators coupled into an oscillator; decimated components keep their sample instants;
//! algebraic loops are solved by fixed-point iteration or, where that diverges, by Newton.

mod support;

use orchestrator::{
    Algorithm, Bond, CouplingOptions, CouplingReport, Extrapolation, IterationMethod, LoopSolver,
    MemoryRecorder, OrchestratorError, RecordOptions, Simulation, SimulationConfig, StepControl,
    StepError, SystemBuilder, Value,
};
use support::*;

fn config(stop: f64, step: f64) -> SimulationConfig {
    SimulationConfig {
        start_time: Some(0.0),
        stop_time: Some(stop),
        step_size: Some(step),
        algorithm: Algorithm::Jacobi,
        ..SimulationConfig::default()
    }
}

fn run(
    builder: SystemBuilder,
    config: &SimulationConfig,
    coupling: Option<CouplingOptions>,
) -> Result<(MemoryRecorder, Option<CouplingReport>), Box<OrchestratorError>> {
    let system = builder.build().expect("build");
    let mut recorder = MemoryRecorder::new(RecordOptions::default());
    let mut simulation = Simulation::new(system, config)?;
    if let Some(options) = coupling {
        simulation.set_coupling(options)?;
    }
    simulation.run(&mut recorder)?;
    let report = simulation.coupling_report();
    Ok((recorder, report))
}

/// x1' = u1 = x2, x2' = -u2 = -x1 from x1 = 1: x1 = cos t, x2 = -sin t. Each integrator is exact
/// for an input held constant over its step, so every error is the coupling's.
fn oscillator(dir: &std::path::Path) -> SystemBuilder {
    let fmu = write_fmu(dir, Model::Integrator);
    SystemBuilder::new()
        .component("x1", &fmu)
        .component("x2", &fmu)
        .parameter("x1.y0", Value::Real(1.0))
        .parameter("x2.k", Value::Real(-1.0))
        .connect("x2.y", "x1.u")
        .connect("x1.y", "x2.u")
}

/// The largest deviation of the oscillator's `x1` from `cos t`.
fn oscillator_error(recorder: &MemoryRecorder) -> f64 {
    let x1 = recorder.series("x1.y").expect("x1.y");
    recorder
        .times
        .iter()
        .zip(&x1)
        .map(|(t, x)| (x - t.cos()).abs())
        .fold(0.0, f64::max)
}

fn options(extrapolation: Extrapolation) -> CouplingOptions {
    CouplingOptions {
        extrapolation,
        ..CouplingOptions::default()
    }
}

#[test]
fn constant_extrapolation_is_the_jacobi_plan_bit_for_bit() {
    let dir = tempfile::tempdir().expect("dir");
    let config = config(2.0, 0.01);
    let (plain, none) = run(oscillator(dir.path()), &config, None).expect("jacobi");
    assert!(none.is_none());
    let (coupled, report) = run(
        oscillator(dir.path()),
        &config,
        Some(options(Extrapolation::Constant)),
    )
    .expect("coupled");
    assert_eq!(plain.times, coupled.times);
    assert_eq!(plain.rows, coupled.rows);
    let report = report.expect("report");
    assert_eq!(report.steps, 200);
    assert_eq!((report.rejected, report.forced), (0, 0));
}

#[test]
fn each_extrapolation_order_lowers_the_coupling_error_by_an_order_of_the_step() {
    let dir = tempfile::tempdir().expect("dir");
    let mut errors = Vec::new();
    for extrapolation in Extrapolation::ALL {
        let error_at = |step: f64| {
            let (recorder, _) = run(
                oscillator(dir.path()),
                &config(4.0, step),
                Some(options(extrapolation)),
            )
            .expect("run");
            oscillator_error(&recorder)
        };
        let (coarse, fine) = (error_at(0.02), error_at(0.01));
        // Halving the step divides the global error by 2^(order + 1), up to the first steps,
        // which have too short a history for their order: the first one is held (local error
        // O(h^2) once), so no order shows more than 2 at a fixed step.
        let order = (coarse / fine).log2();
        let expected = (extrapolation.order() as f64 + 1.0).min(2.0);
        assert!(
            (order - expected).abs() < 0.35,
            "{}: observed order {order}, errors {coarse:e} / {fine:e}",
            extrapolation.name()
        );
        errors.push(fine);
    }
    assert!(
        errors[1] < errors[0] / 20.0 && errors[2] < errors[1],
        "{errors:?}"
    );
}

#[test]
fn step_control_meets_its_tolerance_with_fewer_steps_and_rolls_back() {
    let dir = tempfile::tempdir().expect("dir");
    let base = 1e-4;
    let control = |tolerance: f64| CouplingOptions {
        extrapolation: Extrapolation::Quadratic,
        step_control: Some(StepControl {
            tolerance,
            max_step: 0.2,
            rollback: true,
        }),
        ..CouplingOptions::default()
    };
    let (loose, loose_report) = run(
        oscillator(dir.path()),
        &config(4.0, base),
        Some(control(1e-4)),
    )
    .expect("loose");
    let (tight, tight_report) = run(
        oscillator(dir.path()),
        &config(4.0, base),
        Some(control(1e-7)),
    )
    .expect("tight");
    let (loose_report, tight_report) = (loose_report.unwrap(), tight_report.unwrap());
    let (loose_error, tight_error) = (oscillator_error(&loose), oscillator_error(&tight));
    assert!(
        tight_error < loose_error / 10.0,
        "{loose_error:e} {tight_error:e}"
    );
    assert!(tight_error < 1e-4, "{tight_error:e}");
    // Far fewer steps than the 40,000 base steps, and more for the tighter tolerance.
    assert!(loose_report.steps < tight_report.steps, "{loose_report:?}");
    assert!(tight_report.steps < 2_000, "{tight_report:?}");
    // The controller starts at one base step and grows by at most 4x a step: no rejection is
    // needed to start, but the estimate was used; the report's mismatch is within tolerance
    // of the outputs' scale (1).
    assert_eq!(loose_report.forced, 0);
    for output in &loose_report.outputs {
        assert!(output.max_mismatch <= 1e-4 * 1.0001, "{output:?}");
    }
    assert_eq!(loose.times.len() as u64, loose_report.steps + 1);
    assert!(loose.times.windows(2).any(|w| w[1] - w[0] > 10.0 * base));

    // A jump in the allowed step: the first long step misses and is rolled back.
    let (_, report) = run(
        oscillator(dir.path()),
        &config(4.0, 0.05),
        Some(CouplingOptions {
            extrapolation: Extrapolation::Constant,
            step_control: Some(StepControl {
                tolerance: 1e-3,
                max_step: 1.0,
                rollback: true,
            }),
            ..CouplingOptions::default()
        }),
    )
    .expect("coarse grid");
    let report = report.unwrap();
    // Every step of 0.05 already misses 1e-3 (the change per step is about 0.05): all are kept
    // as forced, none can be shortened below the grid.
    assert!(report.forced > 0, "{report:?}");
}

#[test]
fn iterated_steps_stay_stable_where_explicit_coupling_diverges() {
    let dir = tempfile::tempdir().expect("dir");
    // x1' = 10 x2, x2' = -10 x1: a 10 rad/s oscillator. At a step of 0.15 s (omega h = 1.5) the
    // explicit linear extrapolation diverges; the iterated step converges (its Jacobi iteration
    // contracts by (omega h / 2)^2 = 0.56) and is implicit, so it does not.
    let builder = || {
        oscillator(dir.path())
            .parameter("x1.k", Value::Real(10.0))
            .parameter("x2.k", Value::Real(-10.0))
    };
    let options = |iterations: u32| CouplingOptions {
        extrapolation: Extrapolation::Linear,
        iterations,
        ..CouplingOptions::default()
    };
    let amplitude = |recorder: &MemoryRecorder| {
        recorder
            .series("x1.y")
            .expect("x1.y")
            .iter()
            .fold(0.0_f64, |m, x| m.max(x.abs()))
    };
    let (explicit, _) = run(builder(), &config(6.0, 0.15), Some(options(0))).expect("explicit run");
    assert!(amplitude(&explicit) > 10.0, "{}", amplitude(&explicit));
    let (iterated, report) =
        run(builder(), &config(6.0, 0.15), Some(options(60))).expect("iterated run");
    let report = report.unwrap();
    // The implicit trapezoidal-like coupling keeps the amplitude (1) within a few percent.
    assert!(amplitude(&iterated) < 1.2, "{}", amplitude(&iterated));
    assert!(report.iterations > report.steps, "{report:?}");
    // An FMU that cannot roll back cannot iterate.
    let system = SystemBuilder::new()
        .component("s", fmu_without_state(dir.path()))
        .build()
        .expect("build");
    let mut simulation = Simulation::new(system, &config(1.0, 0.1)).expect("simulation");
    let error = simulation
        .set_coupling(options(3))
        .expect_err("no FMU state");
    assert!(
        error.to_string().contains("canGetAndSetFMUstate"),
        "{error}"
    );
}

/// Past the step where the fixed-point iteration of an iterated step diverges, Newton on the
/// interface still settles it: the oscillator's coupling is linear, so one Jacobian serves every
/// step and each step settles in a repetition or two.
#[test]
fn newton_on_the_interface_settles_steps_the_fixed_point_iteration_cannot() {
    let dir = tempfile::tempdir().expect("dir");
    // omega h = 4, lines through the step's end (the trapezoidal-like implicit coupling, stable
    // at any step): the Jacobi iteration's loop gain is (omega h / 2)^2 = 4.
    let builder = || {
        oscillator(dir.path())
            .parameter("x1.k", Value::Real(10.0))
            .parameter("x2.k", Value::Real(-10.0))
    };
    let options = |iterate_by: IterationMethod| CouplingOptions {
        extrapolation: Extrapolation::Linear,
        iterations: 10,
        iterate_by,
        ..CouplingOptions::default()
    };
    let config = config(4.0, 0.4);
    let largest = |recorder: &MemoryRecorder| {
        recorder
            .series("x1.y")
            .expect("x1.y")
            .iter()
            .fold(0.0_f64, |m, x| {
                if x.is_finite() {
                    m.max(x.abs())
                } else {
                    f64::INFINITY
                }
            })
    };
    let (fixed_point, report) = run(
        builder(),
        &config,
        Some(options(IterationMethod::FixedPoint)),
    )
    .expect("fixed-point run");
    let report = report.unwrap();
    // Every step used all its repetitions without settling.
    assert_eq!(report.iterations, 10 * report.steps, "{report:?}");
    assert_eq!(report.jacobians, 0, "{report:?}");
    assert!(largest(&fixed_point) > 10.0, "{}", largest(&fixed_point));

    let (newton, report) =
        run(builder(), &config, Some(options(IterationMethod::Newton))).expect("newton run");
    let report = report.unwrap();
    assert_eq!(report.steps, 10, "{report:?}");
    assert!(report.iterations <= 2 * report.steps, "{report:?}");
    assert!(
        report.jacobians == 1,
        "one Jacobian serves every step: {report:?}"
    );
    // Implicit and settled: the amplitude (1) is kept, not amplified.
    assert!(largest(&newton) < 1.2, "{}", largest(&newton));

    // Newton moves the repetitions of iterated steps; without any it is refused.
    let system = builder().build().expect("build");
    let mut simulation = Simulation::new(system, &config).expect("simulation");
    let error = simulation
        .set_coupling(CouplingOptions {
            iterations: 0,
            ..options(IterationMethod::Newton)
        })
        .expect_err("Newton without iterations");
    assert!(
        error.to_string().contains("number of iterations"),
        "{error}"
    );
}

/// FMI 2.0 lets a master restore a saved state after `fmi2DoStep` returned Discard or Error and
/// try again: the error-controlled step with rollback retries such a step shorter, where a
/// fixed-step master has to stop.
#[test]
fn a_step_an_fmu_refuses_is_rolled_back_and_retried_shorter() {
    let dir = tempfile::tempdir().expect("dir");
    for (max_h, status) in [(0.05, "Discard"), (-0.05, "Error")] {
        let builder = || oscillator(dir.path()).parameter("x2.max_h", Value::Real(max_h));
        // A loose tolerance: the error alone would let the steps grow to 0.2.
        let (recorder, report) = run(builder(), &config(2.0, 0.01), Some(step_control(0.5, 0.2)))
            .unwrap_or_else(|e| panic!("{status}: {e}"));
        let report = report.unwrap();
        assert!(report.refused > 0, "{status}: {report:?}");
        // After a refusal the step stays below the refused length for a while, so that it is
        // not refused again as soon as the control lets it grow.
        assert!(report.refused * 5 < report.steps, "{status}: {report:?}");
        assert!(report.rejected >= report.refused, "{status}: {report:?}");
        assert!(report.max_step <= 0.05 + 1e-12, "{status}: {report:?}");
        assert_eq!(recorder.times.last().copied(), Some(2.0), "{status}");
        // Without rollback the refusal ends the run, as under a fixed-step master.
        let mut options = step_control(0.5, 0.2);
        if let Some(control) = options.step_control.as_mut() {
            control.rollback = false;
        }
        let error = run(builder(), &config(2.0, 0.01), Some(options))
            .map(|_| ())
            .expect_err("no rollback");
        assert!(
            error
                .to_string()
                .contains(&format!("returned fmi2{status}")),
            "{status}: {error}"
        );
        // A step of one base step cannot be shortened: the refusal ends the run, saying why.
        let error = run(builder(), &config(2.0, 0.1), Some(step_control(0.5, 0.2)))
            .map(|_| ())
            .expect_err("refused at the base step");
        let text = error.to_string();
        assert!(
            text.contains(&format!("returned fmi2{status}")),
            "{status}: {text}"
        );
        if status == "Discard" {
            assert!(text.contains("cannot be retried shorter"), "{text}");
        }
    }
}

/// The source model in an FMU whose description does not declare canGetAndSetFMUstate.
fn fmu_without_state(dir: &std::path::Path) -> std::path::PathBuf {
    edited_fmu(dir, Model::Source, "stateless.fmu", |xml| {
        xml.replace(r#" canGetAndSetFMUstate="true""#, "")
    })
}

/// `model`'s FMU with its model description edited by `edit`, as `file` in `dir`.
fn edited_fmu(
    dir: &std::path::Path,
    model: Model,
    file: &str,
    edit: impl Fn(String) -> String,
) -> std::path::PathBuf {
    let description = edit(model_description(model));
    let binary = std::fs::read(library(model)).expect("library");
    let path = dir.join(file);
    let entry = format!("binaries/linux64/{}.so", model.identifier());
    write_zip(
        &path,
        &[
            ("modelDescription.xml", description.as_bytes()),
            (&entry, &binary),
        ],
    );
    path
}

fn step_control(tolerance: f64, max_step: f64) -> CouplingOptions {
    CouplingOptions {
        extrapolation: Extrapolation::Linear,
        step_control: Some(StepControl {
            tolerance,
            max_step,
            rollback: true,
        }),
        ..CouplingOptions::default()
    }
}

/// A component whose outputs are all discrete (a sampled controller at the base step, like the
/// paper's at 2 ms) is stepped one period of its decimation at a time, so that its sample
/// instants stay communication points: the error-controlled step once took 10 ms steps over
/// such a controller at a 2 ms base step, holding its inputs over five samples.
#[test]
fn a_component_with_only_discrete_outputs_keeps_its_samples_under_step_control() {
    let dir = tempfile::tempdir().expect("dir");
    let sampler = edited_fmu(dir.path(), Model::Gain, "sampler.fmu", |xml| {
        xml.replace(
            r#"name="y" valueReference="1" causality="output" variability="continuous""#,
            r#"name="y" valueReference="1" causality="output" variability="discrete""#,
        )
    });
    let builder = oscillator(dir.path())
        .component("sampler", &sampler)
        .connect("x1.y", "sampler.u");
    let (recorder, report) =
        run(builder, &config(1.0, 0.001), Some(step_control(1e-3, 0.1))).expect("run");
    let last_h = recorder.series("sampler.last_h").expect("last_h");
    assert!(
        last_h[1..].iter().all(|h| (h - 0.001).abs() < 1e-15),
        "{last_h:?}"
    );
    let report = report.expect("report");
    assert_eq!(report.steps, 1000, "{report:?}");
    // The same FMU with its y continuous steps with the loop: far fewer points.
    let gain = write_fmu(dir.path(), Model::Gain);
    let builder = oscillator(dir.path())
        .component("sampler", &gain)
        .connect("x1.y", "sampler.u");
    let (_, report) =
        run(builder, &config(1.0, 0.001), Some(step_control(1e-3, 0.1))).expect("run");
    assert!(report.expect("report").steps < 500);
}

#[test]
fn step_control_refuses_an_fmu_that_cannot_vary_its_step() {
    let dir = tempfile::tempdir().expect("dir");
    let fixed = edited_fmu(dir.path(), Model::Gain, "fixed.fmu", |xml| {
        xml.replace(
            r#"canHandleVariableCommunicationStepSize="true""#,
            r#"canHandleVariableCommunicationStepSize="false""#,
        )
    });
    let builder = || {
        oscillator(dir.path())
            .component("fixed", &fixed)
            .connect("x1.y", "fixed.u")
    };
    let error = run(
        builder(),
        &config(0.1, 0.001),
        Some(step_control(1e-3, 0.1)),
    )
    .expect_err("refused");
    let text = error.to_string();
    assert!(
        text.contains("`fixed`") && text.contains("canHandleVariableCommunicationStepSize"),
        "{text}"
    );
    // A fixed step with extrapolation is fine.
    run(
        builder(),
        &config(0.1, 0.001),
        Some(options(Extrapolation::Quadratic)),
    )
    .expect("fixed-step extrapolation");
}

#[test]
fn steps_do_not_depend_on_whether_anything_is_recorded() {
    let dir = tempfile::tempdir().expect("dir");
    let options = || CouplingOptions {
        extrapolation: Extrapolation::Quadratic,
        step_control: Some(StepControl {
            tolerance: 1e-5,
            max_step: 0.5,
            rollback: true,
        }),
        ..CouplingOptions::default()
    };
    let (_, recorded) =
        run(oscillator(dir.path()), &config(4.0, 1e-4), Some(options())).expect("recorded");
    let system = oscillator(dir.path()).build().expect("build");
    let mut simulation = Simulation::new(system, &config(4.0, 1e-4)).expect("simulation");
    simulation.set_coupling(options()).expect("coupling");
    simulation
        .run(&mut orchestrator::NoRecorder)
        .expect("unrecorded");
    let unrecorded = simulation.coupling_report().expect("report");
    let recorded = recorded.expect("report");
    // The unrecorded run once cut its steps at every 64 base steps (the poll of the interrupt).
    assert!(recorded.max_step > 64.0 * 1e-4, "{recorded:?}");
    assert_eq!(unrecorded, recorded);
}

#[test]
fn decimated_components_keep_their_sample_instants_under_step_control() {
    let dir = tempfile::tempdir().expect("dir");
    let gain = write_fmu(dir.path(), Model::Gain);
    let builder = oscillator(dir.path())
        .component("sampler", &gain)
        .decimation(25)
        .connect("x1.y", "sampler.u")
        // A discrete output of a continuously stepped component: held, never extrapolated.
        .component("watch", &gain)
        .connect("x2.last_h", "watch.u");
    let (recorder, report) = run(
        builder,
        &config(2.0, 0.001),
        Some(CouplingOptions {
            extrapolation: Extrapolation::Linear,
            step_control: Some(StepControl {
                tolerance: 1e-3,
                max_step: 0.1,
                rollback: true,
            }),
            ..CouplingOptions::default()
        }),
    )
    .expect("run");
    let report = report.unwrap();
    let ticks: Vec<u64> = recorder
        .times
        .iter()
        .map(|t| (t / 0.001).round() as u64)
        .collect();
    for sample in (0..=2000).step_by(25) {
        assert!(
            ticks.contains(&sample),
            "sample tick {sample} is not a communication point"
        );
    }
    // The sampler saw only whole periods.
    let last_h = recorder.series("sampler.last_h").expect("last_h");
    let sampled = recorder
        .times
        .iter()
        .zip(&last_h)
        .filter(|(t, _)| **t >= 0.025 - 1e-12);
    assert!(sampled.clone().count() > 70);
    assert!(
        sampled.into_iter().all(|(_, h)| (h - 0.025).abs() < 1e-12),
        "{last_h:?}"
    );
    let extrapolated: Vec<&str> = report.outputs.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(
        extrapolated,
        ["x1.y", "x2.y"],
        "only continuous outputs of continuous components"
    );
    // And the steps between instants were not all one base step.
    assert!(report.steps < 2000 / 2, "{report:?}");
}

#[test]
fn bond_energy_residual_shrinks_with_the_extrapolation_order() {
    let dir = tempfile::tempdir().expect("dir");
    let residual = |extrapolation: Extrapolation| {
        let (_, report) = run(
            oscillator(dir.path()),
            &config(4.0, 0.01),
            Some(CouplingOptions {
                extrapolation,
                bonds: vec![Bond {
                    effort: "x1.y".to_owned(),
                    flow: "x2.y".to_owned(),
                }],
                ..CouplingOptions::default()
            }),
        )
        .expect("run");
        let bond = report.unwrap().bonds[0].clone();
        assert!(bond.transferred > 0.5, "{bond:?}");
        bond.residual.abs()
    };
    let (constant, linear, quadratic) = (
        residual(Extrapolation::Constant),
        residual(Extrapolation::Linear),
        residual(Extrapolation::Quadratic),
    );
    assert!(constant > 1e-4, "{constant:e}");
    assert!(linear < constant / 10.0, "{constant:e} {linear:e}");
    assert!(quadratic < linear, "{linear:e} {quadratic:e}");

    let error = run(
        oscillator(dir.path()),
        &config(1.0, 0.01),
        Some(CouplingOptions {
            bonds: vec![Bond {
                effort: "x1.y".to_owned(),
                flow: "x9.y".to_owned(),
            }],
            ..CouplingOptions::default()
        }),
    )
    .expect_err("unknown bond output");
    assert!(error.to_string().contains("x9.y"), "{error}");
}

/// a.y = ka a.u + offset, b.y = kb b.u, a.u = b.y, b.u = a.y: x = a.y solves x = ka kb x + 1.
fn gain_loop(dir: &std::path::Path, ka: f64, kb: f64) -> SystemBuilder {
    let fmu = write_fmu(dir, Model::Gain);
    SystemBuilder::new()
        .component("a", &fmu)
        .component("b", &fmu)
        .parameter("a.k", Value::Real(ka))
        .parameter("b.k", Value::Real(kb))
        .parameter("a.offset", Value::Integer(1))
        .connect("a.y", "b.u")
        .connect("b.y", "a.u")
}

fn solving() -> Option<CouplingOptions> {
    Some(CouplingOptions {
        loops: Some(LoopSolver::default()),
        ..CouplingOptions::default()
    })
}

#[test]
fn algebraic_loop_converging_by_fixed_point_is_solved_at_every_point() {
    let dir = tempfile::tempdir().expect("dir");
    let config = config(1.0, 0.1);
    // x = 0.01 x + 1, solution 100/99. The iteration updates both inputs from the same
    // outputs (Jacobi), so it contracts by sqrt(0.01) = 0.1 per iteration.
    let solution = 100.0 / 99.0;
    let (recorder, report) =
        run(gain_loop(dir.path(), 0.01, 1.0), &config, solving()).expect("run");
    let report = report.unwrap();
    let a = recorder.series("a.y").unwrap();
    assert!(a.iter().all(|y| (y - solution).abs() < 1e-9), "{a:?}");
    assert_eq!(report.newton_solves, 0, "{report:?}");
    assert!(report.loop_evaluations > 0);
    // Without solving, Jacobi runs the loop one step lagged: not yet at the solution at t = 0.
    let (lagged, _) = run(gain_loop(dir.path(), 0.01, 1.0), &config, None).expect("lagged");
    let first = lagged.series("a.y").unwrap()[0];
    assert!((first - solution).abs() > 1e-5, "{first}");
}

#[test]
fn algebraic_loop_diverging_by_fixed_point_is_solved_by_newton() {
    let dir = tempfile::tempdir().expect("dir");
    // x = -3 x + 1: the fixed-point map has slope -3 and diverges; the solution is 1/4.
    let (recorder, report) = run(
        gain_loop(dir.path(), -3.0, 1.0),
        &config(1.0, 0.1),
        solving(),
    )
    .expect("run");
    let report = report.unwrap();
    let a = recorder.series("a.y").unwrap();
    assert!(a.iter().all(|y| (y - 0.25).abs() < 1e-9), "{a:?}");
    assert!(report.newton_solves > 0, "{report:?}");
}

#[test]
fn algebraic_loop_without_solution_is_an_error_naming_its_inputs() {
    let dir = tempfile::tempdir().expect("dir");
    // x = x + 1 has no solution.
    let error = run(
        gain_loop(dir.path(), 1.0, 1.0),
        &config(1.0, 0.1),
        solving(),
    )
    .expect_err("no solution");
    let OrchestratorError::Step(StepError::AlgebraicLoop { inputs, .. }) = error.as_ref() else {
        panic!("unexpected error {error}");
    };
    assert!(
        inputs.iter().any(|i| i == "a.u") && inputs.iter().any(|i| i == "b.u"),
        "{inputs:?}"
    );
    assert!(error.to_string().contains("did not converge"), "{error}");
}

#[test]
fn a_loop_through_a_sampled_component_runs_lagged() {
    let dir = tempfile::tempdir().expect("dir");
    // The same loop as above with `b` sampled every 2 base steps: its outputs are published at
    // the end of its period only, so the loop is not solved at the points in between.
    let fmu = write_fmu(dir.path(), Model::Gain);
    let builder = SystemBuilder::new()
        .component("a", &fmu)
        .component("b", &fmu)
        .decimation(2)
        .parameter("a.k", Value::Real(0.01))
        .parameter("a.offset", Value::Integer(1))
        .connect("a.y", "b.u")
        .connect("b.y", "a.u");
    let (recorder, report) = run(builder, &config(1.0, 0.1), solving()).expect("run");
    assert_eq!(report.unwrap().loop_evaluations, 0);
    let a = recorder.series("a.y").unwrap();
    assert!((a[0] - 100.0 / 99.0).abs() > 1e-5, "{a:?}");
}
