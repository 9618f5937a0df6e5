//! Running a system: timing, initialization, the tick loop, recording and termination.

use std::sync::Arc;
use std::time::Duration;

use crate::algorithm::Algorithm;
use crate::error::{ConfigError, MAX_STEPS, OrchestratorError, StepError};
use crate::interrupt::Interrupt;
use crate::record::Recorder;
use crate::spec::ExperimentSpec;
use crate::spec::Value;
use crate::system::{Clock, Coupling, CouplingOptions, CouplingReport, InitPlan, Plan, System};
use crate::watchdog::{self, AbortHook, Call, ExitGuard, InterruptWatch, Watchdog};

/// Ticks per loop between two polls of the interrupt when nothing is recorded: small enough
/// that a stop request is seen within milliseconds even with slow FMUs, large enough that the
/// poll costs nothing measurable.
const POLL_TICKS: u64 = 64;

/// The step of a run of `interval` seconds whose step is given nowhere: fmpy's automatic output
/// interval (its co-simulation step when an FMU gives none), so that an FMU without
/// `DefaultExperiment stepSize` runs here on fmpy's grid. That is a round step, 1, 2, 2.5, 4 or
/// 5 times a power of ten, that divides the interval into 500 to 1000 steps (0.002 s for 1 s,
/// 0.005 s for 3 s). Where it divides the interval into no whole number of steps, which fmpy
/// ends with a shorter one, the interval is divided into that many steps rounded instead.
pub fn default_step(interval: f64) -> f64 {
    // `powf`, not `powi`: the same power of ten as fmpy's (libm's `pow`).
    let mut step = 10f64.powf(interval.log10().round() - 3.0);
    let steps = interval / step;
    if steps >= 2500.0 {
        step *= 5.0;
    } else if steps >= 2000.0 {
        step *= 4.0;
    } else if steps >= 1000.0 {
        step *= 2.0;
    } else if steps <= 200.0 {
        step /= 5.0;
    } else if steps <= 250.0 {
        step /= 4.0;
    } else if steps <= 500.0 {
        step /= 2.0;
    }
    let steps = interval / step;
    if (steps - steps.round()).abs() <= 1e-9 * steps {
        step
    } else {
        interval / steps.round().max(1.0)
    }
}

/// How to run a system. `None` fields fall back to the system's experiment, then to the
/// defaults (start 0, stop 1, the step [`default_step`] of the interval).
#[derive(Debug, Clone, Copy, Default)]
pub struct SimulationConfig {
    /// Start time `t0`.
    pub start_time: Option<f64>,
    /// Stop time; `(stop - t0) / step` must be an integer (within 1e-9 relative).
    pub stop_time: Option<f64>,
    /// Base communication step `h`.
    pub step_size: Option<f64>,
    /// Master algorithm.
    pub algorithm: Algorithm,
    /// Tolerance passed to `fmi2SetupExperiment` (none by default).
    pub tolerance: Option<f64>,
}

impl SimulationConfig {
    /// Whether a run against `experiment` takes the default step (given neither here nor by
    /// the experiment), which a front end should say.
    pub fn step_is_default(&self, experiment: &ExperimentSpec) -> bool {
        self.step_size.or(experiment.step_size).is_none()
    }

    /// Resolves the timing against the system's experiment into an integer-tick clock.
    pub fn clock(&self, system: &System) -> Result<Clock, ConfigError> {
        self.clock_for(system.experiment())
    }

    /// Resolves the timing against `experiment` (a system's default experiment) into an
    /// integer-tick clock, before any system is built: a sweep checks it once, up front.
    pub fn clock_for(&self, experiment: &ExperimentSpec) -> Result<Clock, ConfigError> {
        let start = self.start_time.or(experiment.start_time).unwrap_or(0.0);
        let stop = self.stop_time.or(experiment.stop_time).unwrap_or(1.0);
        let given = self.step_size.or(experiment.step_size);
        if let Some(step) = given
            && !(step.is_finite() && step > 0.0)
        {
            return Err(ConfigError::InvalidStep(step));
        }
        if let Some(tolerance) = self.tolerance
            && !(tolerance.is_finite() && tolerance > 0.0)
        {
            return Err(ConfigError::InvalidTolerance(tolerance));
        }
        for (what, value) in [("start time", start), ("stop time", stop)] {
            if !value.is_finite() {
                return Err(ConfigError::NonFiniteTime { what, value });
            }
        }
        if stop < start {
            return Err(ConfigError::InvalidInterval { start, stop });
        }
        // Derived once the interval is known to be finite and in order; an empty interval has
        // no step to derive, and any positive step runs it (no step).
        let step = match given {
            Some(step) => step,
            None if stop > start => default_step(stop - start),
            None => 1.0,
        };
        // Counted first: a count above 2^53 also fails the resolution check below, but the
        // count says more.
        let ratio = (stop - start) / step;
        let steps = ratio.round();
        if steps > MAX_STEPS as f64 {
            return Err(ConfigError::TooManySteps {
                start,
                stop,
                step,
                steps,
            });
        }
        // At t = 1e15 doubles are 0.125 apart: a 2 ms step gave 63 equal time stamps per value.
        // The relative bound 1e-6 refuses that (and a 1 us step at t = 1e9) while keeping runs
        // of 1e8 and more steps near t = 0, whose time stamps are computed as t0 + i * h.
        let time = start.abs().max(stop.abs());
        let resolved = (time + step) - time;
        if (resolved - step).abs() > 1e-6 * step {
            return Err(ConfigError::StepBelowResolution {
                step,
                time,
                resolved,
            });
        }
        // A step longer than a non-empty interval is no whole number of steps either (it
        // rounded to 0 steps and ran nothing).
        if (ratio - steps).abs() > 1e-9 * ratio.max(1.0) || (steps == 0.0 && stop > start) {
            return Err(ConfigError::NonIntegralSteps {
                start,
                stop,
                step,
                ratio,
            });
        }
        Ok(Clock {
            start,
            step,
            steps: steps as u64,
            stop,
        })
    }
}

/// What a finished run did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// Base steps taken.
    pub steps: u64,
    /// Final time, `t0 + N * h` (earlier if an FMU terminated the simulation).
    pub stop_time: f64,
    /// The component that ended the simulation before the stop time (`fmi2DoStep` returned
    /// `fmi2Discard` with `fmi2Terminated = true`), if one did.
    pub terminated_by: Option<String>,
}

/// A system together with its clock and master algorithm.
pub struct Simulation {
    system: System,
    algorithm: Algorithm,
    /// The master algorithm's tick plan, run by the system's executor.
    plan: Plan,
    /// The propagation order of initialization.
    init: InitPlan,
    /// The coupling loop, when installed: it runs instead of the tick plan.
    coupling: Option<Box<Coupling>>,
    tolerance: Option<f64>,
    tick: u64,
    initialized: bool,
    interrupt: Option<Interrupt>,
    call_timeout: Option<Duration>,
    on_abort: Option<AbortHook>,
}

impl Drop for Simulation {
    fn drop(&mut self) {
        // The coupling loop's saved FMU states keep their instances alive; they go first, so
        // that each instance is freed with its component (whose claim on a once-per-process
        // library is released right after).
        self.coupling = None;
    }
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("system", &self.system.name())
            .field("algorithm", &self.algorithm.name())
            .field("clock", &self.system.clock())
            .field("tick", &self.tick)
            .finish_non_exhaustive()
    }
}

/// The component whose FMU call `error` is (a step, or the recorder's read of a value).
fn failed_component(error: &OrchestratorError) -> Option<&str> {
    match error {
        OrchestratorError::Step(StepError::Fmi { component, .. })
        | OrchestratorError::Record(crate::error::RecordError::Step(StepError::Fmi {
            component,
            ..
        })) => Some(component),
        _ => None,
    }
}

impl Simulation {
    /// Checks the timing and prepares the algorithm's tick plan and the propagation order of
    /// initialization (Gauss-Seidel may report an algebraic loop).
    pub fn new(mut system: System, config: &SimulationConfig) -> Result<Self, OrchestratorError> {
        system.clock = config.clock(&system)?;
        let plan = config.algorithm.plan(&system)?;
        let init = InitPlan::new(&system);
        Ok(Self {
            system,
            algorithm: config.algorithm,
            plan,
            init,
            coupling: None,
            tolerance: config.tolerance,
            tick: 0,
            initialized: false,
            interrupt: None,
            call_timeout: None,
            on_abort: None,
        })
    }

    /// Runs the system with the coupling loop instead of the algorithm's tick plan: input
    /// extrapolation, the error-controlled step with rollback, power-bond energy residuals and
    /// algebraic loops solved at every communication point (see docs/COSIM.md). The clock's
    /// base step is then the grid of communication points and the shortest step. Call before
    /// the first step.
    pub fn set_coupling(&mut self, options: CouplingOptions) -> Result<(), OrchestratorError> {
        let mut coupling = Box::new(Coupling::new(&self.system, options)?);
        coupling.interrupt = self.interrupt.clone();
        if self.initialized {
            self.system.start_coupling(&mut coupling, self.tick)?;
        }
        self.coupling = Some(coupling);
        Ok(())
    }

    /// What the coupling loop did and believed (`None` without one).
    pub fn coupling_report(&self) -> Option<CouplingReport> {
        self.coupling.as_ref().map(|c| c.report())
    }

    /// Polls `interrupt` once per tick of [`Simulation::run`] (a relaxed load): once it is
    /// requested, the run stops after the step in progress, with every completed row recorded
    /// and the FMUs terminated, and returns [`OrchestratorError::Interrupted`].
    pub fn set_interrupt(&mut self, interrupt: Interrupt) {
        if let Some(coupling) = self.coupling.as_mut() {
            coupling.interrupt = Some(interrupt.clone());
        }
        self.interrupt = Some(interrupt);
    }

    /// A time limit for every FMU call of [`Simulation::run`]. A call that exceeds it cannot
    /// be cancelled in-process: the run's watchdog thread reports the component, the call and
    /// the time on standard error, runs the abort hook (see [`Simulation::set_abort_hook`]) and
    /// **ends the process** with status 3. Rows a [`CsvRecorder`](crate::CsvRecorder) wrote are
    /// on disk (in its `.partial` file). A component in a host process (see [`crate::remote`])
    /// is timed by its own connection instead: its host is killed and the run ends with an
    /// error, as for any failed call, with the process intact.
    pub fn set_call_timeout(&mut self, timeout: Duration) {
        self.call_timeout = Some(timeout);
        for component in &mut self.system.components {
            component.slave.set_call_timeout(Some(timeout));
        }
        // The watchdog sees progress only through the tracked calls.
        self.plan.track = true;
    }

    /// Whether the stepping path marks every set, step and get call (default: off; always on
    /// with a call timeout). It costs about 8 instructions per component and tick; what it buys
    /// is the name of the component and of the call when an FMU calls `exit()` (without it the
    /// report says only from which tick on the stepping was running). The CLI turns it on.
    pub fn set_call_tracking(&mut self, on: bool) {
        self.plan.track = on || self.call_timeout.is_some();
    }

    /// Called with the message right before the process ends because a call exceeded the call
    /// timeout or an FMU called `exit()` during [`Simulation::run`]: say where the partial
    /// results are, remove temporary directories. It runs on another thread (the timeout) or
    /// inside `exit()` while the run's thread is stuck in an FMU, so it must not wait for
    /// anything the run holds.
    pub fn set_abort_hook(&mut self, hook: AbortHook) {
        self.on_abort = Some(hook);
    }

    /// The master algorithm.
    pub fn algorithm(&self) -> Algorithm {
        self.algorithm
    }

    /// The system.
    pub fn system(&self) -> &System {
        &self.system
    }

    /// The system, mutably (calls by name between steps).
    pub fn system_mut(&mut self) -> &mut System {
        &mut self.system
    }

    /// The time base.
    pub fn clock(&self) -> Clock {
        self.system.clock()
    }

    /// The current tick (0 before the first step, `N` at the end).
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// The current time `t0 + tick * h`.
    pub fn time(&self) -> f64 {
        self.system.clock().time(self.tick)
    }

    /// `fmi2SetupExperiment(tolerance, t0, stop)` on all components, the start values, enter
    /// initialization mode, one propagation of the connected outputs to the inputs in
    /// dependency order (see the README's Coupling semantics), exit initialization mode and a
    /// final publication of all outputs at `t0`. Linear in the number of components and
    /// connections.
    pub fn initialize(&mut self) -> Result<(), StepError> {
        let clock = self.system.clock();
        let stop = clock.stop;
        let n = self.system.len();
        // Each call is marked with its component, so that a hosted one's own timeout (not the
        // watchdog) handles it.
        for c in 0..n {
            self.plan.calls.enter(0, c, Call::Initialize);
            let slave = &mut self.system.components[c].slave;
            slave
                .setup_experiment(self.tolerance, clock.start, Some(stop))
                .map_err(|e| self.system.fmi_error(c, 0, e))?;
        }
        // Start values go in before initialization mode, where every FMU accepts them.
        for p in 0..self.system.parameters.len() {
            let parameter = &self.system.parameters[p];
            let (c, vr) = (parameter.component, [parameter.vr]);
            self.plan.calls.enter(0, c, Call::Initialize);
            let value = parameter.value.clone();
            let slave = &mut self.system.components[c].slave;
            let result = match &value {
                Value::Real(x) => slave.set_real(&vr, &[*x]),
                Value::Integer(i) => slave.set_integer(&vr, &[*i]),
                Value::Boolean(b) => slave.set_boolean(&vr, &[*b]),
                Value::String(s) => slave.set_string(&vr, &[s.as_str()]),
            };
            result.map_err(|e| self.system.parameter_error(p, e))?;
        }
        for c in 0..n {
            self.plan.calls.enter(0, c, Call::Initialize);
            let slave = &mut self.system.components[c].slave;
            slave
                .enter_initialization_mode()
                .map_err(|e| self.system.fmi_error(c, 0, e))?;
        }
        self.plan.calls.enter(0, watchdog::ALL, Call::Initialize);
        self.system.propagate(&self.init)?;
        for c in 0..n {
            self.plan.calls.enter(0, c, Call::Initialize);
            let slave = &mut self.system.components[c].slave;
            slave
                .exit_initialization_mode()
                .map_err(|e| self.system.fmi_error(c, 0, e))?;
        }
        for c in 0..n {
            self.system.components[c].local_tick = 0;
            self.system.publish_outputs(c, 0)?;
        }
        self.tick = 0;
        self.initialized = true;
        if let Some(coupling) = self.coupling.as_mut() {
            // Loops solved and the history begun before tick 0 is recorded.
            self.system.start_coupling(coupling, 0)?;
        }
        Ok(())
    }

    /// One base step; `Ok(false)` once the stop time is reached (nothing is done then).
    #[inline]
    pub fn step(&mut self) -> Result<bool, StepError> {
        let steps = self.system.clock().steps;
        if self.tick >= steps {
            return Ok(false);
        }
        if let Some(coupling) = self.coupling.as_mut() {
            // One communication step of the coupling loop, however many base steps it spans.
            self.system
                .run_coupled(coupling, &mut self.tick, steps, 1)?;
            return Ok(true);
        }
        Ok(self.advance(1)? == 1)
    }

    /// Up to `ticks` base steps in one loop (fewer at the stop time); returns the number taken.
    /// The same as as many [`Simulation::step`] calls, without the per-call overhead; on an
    /// error, [`Simulation::tick`] is the tick that failed.
    #[inline]
    pub fn advance(&mut self, ticks: u64) -> Result<u64, StepError> {
        let start = self.tick;
        let end = start.saturating_add(ticks).min(self.system.clock().steps);
        match self.coupling.as_mut() {
            Some(coupling) => self
                .system
                .run_coupled(coupling, &mut self.tick, end, u64::MAX)?,
            None => self.system.run(&self.plan, &mut self.tick, end)?,
        }
        Ok(self.tick - start)
    }

    /// `fmi2Terminate` on all components.
    pub fn terminate(&mut self) -> Result<(), StepError> {
        let tick = self.tick;
        for c in 0..self.system.len() {
            self.plan.calls.enter(tick, c, Call::Terminate);
            let slave = &mut self.system.components[c].slave;
            slave
                .terminate()
                .map_err(|e| self.system.fmi_error(c, tick, e))?;
        }
        Ok(())
    }

    /// Initializes (if not done yet), runs to the stop time recording every tick, terminates.
    pub fn run(&mut self, recorder: &mut dyn Recorder) -> Result<RunSummary, OrchestratorError> {
        self.run_with_progress(recorder, &mut |_, _| {})
    }

    /// As [`Simulation::run`], calling `progress(tick, N)` about 200 times over the run.
    ///
    /// How a run ends:
    /// - at the stop time: the FMUs are terminated, then the recorder is finished and completed
    ///   (a CSV file is moved into place);
    /// - an FMU terminates the simulation (`fmi2Discard` with `fmi2Terminated = true`): the
    ///   same, at the last communication point every component completed, and
    ///   [`RunSummary::terminated_by`] names the component;
    /// - an FMU fails, or the interrupt (see [`Simulation::set_interrupt`]) is requested: the
    ///   recorder is finished but not completed (its rows so far stay on disk, a CSV file as
    ///   `<target>.partial`), the FMUs are terminated after an interrupt, and the error is
    ///   returned.
    pub fn run_with_progress(
        &mut self,
        recorder: &mut dyn Recorder,
        progress: &mut dyn FnMut(u64, u64),
    ) -> Result<RunSummary, OrchestratorError> {
        let context = watchdog::Context {
            calls: Arc::clone(&self.plan.calls),
            components: self
                .system
                .components
                .iter()
                .map(|c| c.slave.name().to_owned())
                .collect(),
            hosted: self
                .system
                .components
                .iter()
                .map(|c| c.slave.is_hosted())
                .collect(),
            clock: self.system.clock(),
            on_abort: self.on_abort.clone(),
        };
        let _exit_guard = ExitGuard::arm(context.clone());
        let thread_error = |path: &str, source| crate::error::RecordError::Io {
            path: path.into(),
            source,
        };
        let hosts: Vec<_> = self
            .system
            .components
            .iter()
            .enumerate()
            .filter_map(|(c, component)| {
                let canceller = component.slave.canceller()?;
                Some((c, component.slave.name().to_owned(), canceller))
            })
            .collect();
        // With hosts, to end a hosted call the interrupt cannot get through; in process, to
        // write out the rows a file recorder holds back and say which call the run waits for
        // (with call tracking, which names the call). Not for a run without either: a sweep's
        // runs would each start a thread for nothing.
        let flusher = recorder.flusher();
        let interrupt_watch = match &self.interrupt {
            Some(interrupt) if !hosts.is_empty() || (self.plan.track && flusher.is_some()) => Some(
                InterruptWatch::start(interrupt.clone(), context.clone(), hosts, flusher)
                    .map_err(|source| thread_error("interrupt-watch thread", source))?,
            ),
            _ => None,
        };
        let _watchdog = match self.call_timeout {
            Some(timeout) => Some(
                Watchdog::start(context, timeout)
                    .map_err(|source| thread_error("call-watchdog thread", source))?,
            ),
            None => None,
        };
        let mut outcome = self.run_to_end(recorder, progress);
        let killed = interrupt_watch
            .map(InterruptWatch::disarm)
            .unwrap_or_default();
        if let Err(error) = &outcome
            && failed_component(error).is_some_and(|c| killed.iter().any(|k| k == c))
            && let Some(signal) = self.interrupt.as_ref().and_then(Interrupt::requested)
        {
            // The call failed because the interrupt killed its host: the run was interrupted.
            crate::error::note(format_args!(
                "note: the host of {} was killed: its call had not returned {} s after {}",
                killed
                    .iter()
                    .map(|name| format!("`{name}`"))
                    .collect::<Vec<_>>()
                    .join(", "),
                watchdog::INTERRUPT_GRACE.as_secs(),
                Interrupt::signal_name(signal)
            ));
            outcome = Err(self.interrupted(signal));
        }
        let finished = recorder.finish();
        let summary = match outcome {
            Ok(summary) => summary,
            Err(error) => {
                if matches!(error, OrchestratorError::Interrupted { .. }) {
                    // An interrupt leaves the FMUs in a state they can be terminated from;
                    // a failed one may not be.
                    let _ = self.terminate();
                }
                return Err(error);
            }
        };
        finished?;
        self.terminate()?;
        recorder.complete()?;
        Ok(summary)
    }

    fn run_to_end(
        &mut self,
        recorder: &mut dyn Recorder,
        progress: &mut dyn FnMut(u64, u64),
    ) -> Result<RunSummary, OrchestratorError> {
        if !self.initialized {
            self.initialize()?;
        }
        recorder.start(&mut self.system)?;
        let steps = self.system.clock().steps;
        let report_every = (steps / 200).max(1);
        match self.loop_ticks(recorder, progress, steps, report_every) {
            Ok(()) => Ok(RunSummary {
                steps,
                stop_time: self.time(),
                terminated_by: None,
            }),
            Err(OrchestratorError::Step(StepError::Terminated {
                component, time, ..
            })) => Ok(RunSummary {
                steps: self.tick,
                stop_time: time,
                terminated_by: Some(component),
            }),
            Err(error) => Err(error),
        }
    }

    #[cold]
    fn interrupted(&self, signal: i32) -> OrchestratorError {
        OrchestratorError::Interrupted {
            signal,
            tick: self.tick,
            time: self.time(),
        }
    }

    fn loop_ticks(
        &mut self,
        recorder: &mut dyn Recorder,
        progress: &mut dyn FnMut(u64, u64),
        steps: u64,
        report_every: u64,
    ) -> Result<(), OrchestratorError> {
        let interrupt = self.interrupt.clone().unwrap_or_default();
        if !recorder.records() && self.coupling.is_none() {
            // Nothing to record between ticks: whole chunks of ticks in one loop each, the
            // interrupt polled between chunks. (Not with the coupling loop: a chunk's end would
            // cut its communication steps short.)
            let chunk = report_every.min(POLL_TICKS);
            loop {
                if let Some(signal) = interrupt.requested() {
                    return Err(self.interrupted(signal));
                }
                let until_report = report_every - self.tick % report_every;
                if self.advance(chunk.min(until_report))? == 0 {
                    return Ok(());
                }
                if self.tick.is_multiple_of(report_every) {
                    progress(self.tick, steps);
                }
            }
        }
        if self.tick == 0 {
            self.plan.calls.enter(0, watchdog::ALL, Call::Record);
            recorder.record(&mut self.system, 0)?;
        }
        loop {
            if let Some(signal) = interrupt.requested() {
                return Err(self.interrupted(signal));
            }
            let before = self.tick;
            match self.step() {
                Ok(true) => {}
                Ok(false) => return Ok(()),
                // A component asked to end: the run ends at the last tick every component
                // completed, `self.tick`. Either the tick that was stepping, which the component
                // completed first: its values are valid, and a recorder keeps that last row
                // whatever its decimation. Or the one before, already offered to the recorder:
                // it can still be taken if the system is that one component (the others of a
                // system may have stepped on, so their values are no longer those of the tick).
                Err(error) if error.is_termination() => {
                    self.plan
                        .calls
                        .enter(self.tick, watchdog::ALL, Call::Record);
                    let completed = self.tick > before;
                    if completed {
                        recorder.record(&mut self.system, self.tick)?;
                    }
                    if completed || self.system.len() == 1 {
                        recorder.end_early(&mut self.system, self.tick)?;
                    }
                    return Err(error.into());
                }
                Err(error) => return Err(error.into()),
            }
            self.plan
                .calls
                .enter(self.tick, watchdog::ALL, Call::Record);
            recorder.record(&mut self.system, self.tick)?;
            // A communication step of the coupling loop may pass over a multiple.
            if self.tick / report_every != before / report_every {
                progress(self.tick, steps);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::default_step;

    /// fmpy's automatic interval (`fmpy.util.auto_interval`) for the intervals of the Reference
    /// FMUs and a few more, and the whole-number fallback.
    #[test]
    fn the_default_step_is_fmpys_automatic_interval() {
        for (interval, step) in [
            (1.0, 0.002),
            (2.0, 0.004),
            (3.0, 0.005),
            (10.0, 0.02),
            (20.0, 0.04),
            (0.7, 0.001),
            (100.0, 0.2),
            (0.05, 0.00005),
        ] {
            // The same double as fmpy's (printed by `fmpy.util.auto_interval`).
            let got = default_step(interval);
            assert_eq!(got, step, "{interval}");
            let steps = interval / got;
            assert!(
                (500.0..=1000.0).contains(&steps.round()),
                "{interval}: {steps} steps"
            );
        }
        // 1.2345 s in steps of 2 ms is no whole number: 617 equal steps instead.
        let step = default_step(1.2345);
        assert_eq!((1.2345 / step).round(), 617.0);
        assert!(((1.2345 / step) - 617.0).abs() < 1e-9);
    }
}
