//! The coupling loop: input extrapolation, an error-controlled communication step with
//! rollback, the energy residual of power bonds, and algebraic loops solved at every
//! communication point (docs/COSIM.md).
//!
//! The tick executor (`executor.rs`) runs the fixed-step, zero-order-hold plans and is tuned to
//! the last instruction. Coupling two continuous subsystems well needs more per step than it
//! does: a history of outputs, polynomials per input, FMU states to roll back to, a step that
//! changes from one communication point to the next. That is this loop. Both run on the same
//! integer clock: every communication step here is a whole number of the clock's base steps
//! (`t0 + n h`, never accumulated), so that the recorder, the interrupt, decimated components
//! and the stop time work as with the tick executor, and the base step is the smallest step the
//! control may take.
//!
//! One macro step from tick `n` (time `t`):
//! 1. Decimated components (sampled controllers) due at `n` get their inputs from the published
//!    outputs and step over their own period; their outputs are published when the system
//!    reaches the end of that period, the tick executor's rule for decimated components. A macro step never crosses such an end, so a
//!    controller's sample instants stay communication points whatever the step control does.
//! 2. Every other ("continuous") component gets each connected Real input as the extrapolation
//!    polynomial of its source through the last accepted communication points (constant,
//!    linear or quadratic): value and derivatives through `fmi2SetRealInputDerivatives` if it
//!    declares `canInterpolateInputs`, else the polynomial's mean over the step (held). Outputs
//!    of decimated components and discrete outputs (a sampled controller's command) are held,
//!    never extrapolated: they are piecewise constant.
//! 3. All continuous components step from `t` over `H = k h`, from the same data: Jacobi among
//!    themselves whatever the algorithm (the extrapolation is what replaces the sequence).
//! 4. The error estimate is the mismatch between each extrapolated output's polynomial at
//!    `t + H` and its actual value there, scaled by `tolerance * max(|y|, nominal)`. With step
//!    control, a step whose estimate exceeds 1 is rolled back (`fmi2SetFMUstate` on every
//!    continuous component) and retried shorter, unless it is already one base step.
//! 5. The new outputs are published, algebraic loops solved, bonds' energy residuals summed,
//!    and the next `k` chosen from the estimate.

mod interface;
mod loops;
mod options;

pub use options::{
    Bond, BondReport, CouplingOptions, CouplingReport, Extrapolation, IterationMethod, LoopSolver,
    OutputEstimate, StepControl,
};

use fmi2_import::{FmiError, StepOutcome};
use model_description::{Variability, VariableValue};

use super::System;
use super::executor::completed_step;
use crate::error::{BuildError, StepError};
use crate::slave::SlaveState;
use crate::units::Conversion;
use interface::{InterfaceNewton, contracts_too_slowly};
use loops::{AlgebraicLoop, find_loops};

/// One Real input of a continuous component.
#[derive(Debug, Clone, Copy)]
struct Input {
    vr: u32,
    /// Position of its source among the published outputs.
    source: u32,
    conversion: Conversion,
}

/// A continuous component and its Real inputs, with the buffers of their calls.
#[derive(Debug)]
struct Consumer {
    component: usize,
    interpolate: bool,
    inputs: Vec<Input>,
    vrs: Vec<u32>,
    values: Vec<f64>,
    /// Orders 1 (and 2) for every input, for `fmi2SetRealInputDerivatives`.
    der_vrs: Vec<u32>,
    der_orders: Vec<i32>,
    der_values: Vec<f64>,
    /// Its published Real outputs.
    outputs: std::ops::Range<usize>,
    /// Whether it has Integer, Boolean or String exchanges (published through the general path).
    others: bool,
}

/// A resolved bond: published positions of effort and flow, and whether each consumer
/// interpolates.
#[derive(Debug, Clone, Copy)]
struct ResolvedBond {
    effort: usize,
    flow: usize,
    effort_interpolated: bool,
    flow_interpolated: bool,
}

/// The coupling loop's resolved system and state.
#[derive(Debug)]
pub(crate) struct Coupling {
    options: CouplingOptions,
    /// The run's interrupt: an iterated step stops repeating once it is requested, so that a
    /// step iterated many times still answers the first Ctrl-C (the run loop polls it only
    /// between communication steps).
    pub(crate) interrupt: Option<crate::interrupt::Interrupt>,
    consumers: Vec<Consumer>,
    /// Decimated components.
    sampled: Vec<usize>,
    /// Per published output: whether it is extrapolated (its owner is continuous).
    extrapolated: Vec<bool>,
    /// Per published output: its entry in the report's `outputs` (`usize::MAX` if none).
    estimate: Vec<usize>,
    scale: Vec<f64>,
    /// History of accepted communication points, newest first: times and published values.
    times: [f64; 3],
    history: Vec<f64>,
    depth: usize,
    /// Derivatives of each output's polynomial at the newest point.
    d1: Vec<f64>,
    d2: Vec<f64>,
    /// The extrapolated derivatives, kept while an iteration refits `d1` and `d2`.
    extrapolated_d: Vec<[f64; 2]>,
    /// Each output's extrapolation at the end of the step in progress.
    predicted: Vec<f64>,
    /// [`CouplingOptions::iterations`], 0 unless every continuous component can roll back.
    iterations: u32,
    states: Vec<Option<SlaveState>>,
    /// The interface Newton of iterated steps ([`IterationMethod::Newton`]); taken out while
    /// it works.
    newton: Option<InterfaceNewton>,
    rollback: bool,
    /// The step the controller asks for, in base steps.
    k: u64,
    /// After a step an FMU refused: the longest step to ask for, and for how many more
    /// accepted steps.
    ceiling: Option<(u64, u32)>,
    k_max: u64,
    loops: Vec<AlgebraicLoop>,
    bonds: Vec<ResolvedBond>,
    report: CouplingReport,
    started: bool,
}

/// For how many accepted steps after a refusal the step stays below the refused length.
const CEILING_STEPS: u32 = 20;

/// How far an iterated fixed step's end values may still move, relative to `max(|y|, nominal)`.
pub const ITERATION_TOLERANCE: f64 = 1e-6;

fn identity() -> Conversion {
    Conversion {
        factor: 1.0,
        offset: 0.0,
    }
}

impl Coupling {
    /// Resolves `options` against `system`.
    pub(crate) fn new(system: &System, options: CouplingOptions) -> Result<Self, BuildError> {
        let n_out = system.real.outputs();
        let clock = system.clock;
        let mut owner = vec![usize::MAX; n_out];
        for (c, component) in system.components.iter().enumerate() {
            for position in component.ports.real.output.range() {
                owner[position] = c;
            }
        }
        // A component steps with the coupling loop's variable step only if it is not decimated
        // and is not a sampled component in disguise: one whose outputs are all discrete (a
        // sampled controller's commands) changes them only at its own sample instants, which
        // the loop cannot see, and stepping it over several of them would hold its inputs
        // across them and change what it computes. It is stepped like a decimated component
        // instead, one period of its decimation at a time, so that its sample instants stay
        // communication points. (A discrete output beside continuous ones, a counter say, does
        // not make a component sampled.)
        let only_discrete_outputs = |c: usize| {
            let description = system.components[c].slave.fmu().description();
            let mut outputs = description
                .model_variables
                .iter()
                .filter(|v| v.causality == model_description::Causality::Output)
                .peekable();
            outputs.peek().is_some() && outputs.all(|v| v.variability == Variability::Discrete)
        };
        let continuous_by_component: Vec<bool> = (0..system.components.len())
            .map(|c| system.components[c].decimation == 1 && !only_discrete_outputs(c))
            .collect();
        let continuous = |c: usize| continuous_by_component[c];
        // Each published output's variable: its variability decides whether it is extrapolated
        // (a discrete output, a sampled controller's command, is piecewise constant: held), its
        // nominal value scales the error estimate.
        let variables: Vec<Option<&model_description::ScalarVariable>> = (0..n_out)
            .map(|p| {
                let vr = system.real.out_vr(p);
                system.components[owner[p]]
                    .slave
                    .fmu()
                    .description()
                    .model_variables
                    .iter()
                    .find(|v| {
                        v.value_reference == vr && matches!(v.value, VariableValue::Real { .. })
                    })
            })
            .collect();
        let extrapolated: Vec<bool> = (0..n_out)
            .map(|p| {
                continuous(owner[p])
                    && variables[p].is_some_and(|v| v.variability == Variability::Continuous)
            })
            .collect();
        let scale: Vec<f64> = variables
            .iter()
            .map(|v| {
                v.and_then(|v| match v.value {
                    VariableValue::Real { nominal, .. } => nominal,
                    _ => None,
                })
                .map_or(1.0, f64::abs)
            })
            .collect();

        let mut consumers = Vec::new();
        let mut sampled = Vec::new();
        for (c, component) in system.components.iter().enumerate() {
            if !continuous(c) {
                sampled.push(c);
                continue;
            }
            let interpolate = options.input_derivatives
                && options.extrapolation != Extrapolation::Constant
                && component.slave.can_interpolate_inputs();
            let port = component.ports.real.input;
            let inputs: Vec<Input> = port
                .inputs
                .range()
                .map(|slot| Input {
                    vr: system.real.in_vr(slot),
                    source: system.real.source_of(slot),
                    conversion: system.real.conversion_of(slot).unwrap_or_else(identity),
                })
                .collect();
            let orders = options.extrapolation.order();
            let der_vrs: Vec<u32> = inputs
                .iter()
                .flat_map(|i| std::iter::repeat_n(i.vr, orders))
                .collect();
            let der_orders: Vec<i32> = inputs
                .iter()
                .flat_map(|_| (1..=orders as i32).collect::<Vec<_>>())
                .collect();
            let ports = component.ports;
            consumers.push(Consumer {
                component: c,
                interpolate,
                vrs: inputs.iter().map(|i| i.vr).collect(),
                values: vec![0.0; inputs.len()],
                der_values: vec![0.0; der_vrs.len()],
                der_vrs,
                der_orders,
                inputs,
                outputs: ports.real.output.range(),
                others: !(ports.integer.input.inputs.is_empty()
                    && ports.integer.output.is_empty()
                    && ports.boolean.input.inputs.is_empty()
                    && ports.boolean.output.is_empty()
                    && ports.string.input.inputs.is_empty()
                    && ports.string.output.is_empty()),
            });
        }

        // The consumers whose FMU does not declare a Co-Simulation capability.
        let lacking = |capable: fn(&model_description::CoSimulation) -> bool| -> Vec<String> {
            consumers
                .iter()
                .map(|c| &system.components[c.component].slave)
                .filter(|slave| {
                    !slave
                        .fmu()
                        .description()
                        .co_simulation
                        .as_ref()
                        .is_some_and(capable)
                })
                .map(|slave| format!("`{}`", slave.name()))
                .collect()
        };
        let stateless = lacking(|cs| cs.can_get_and_set_fmu_state);
        let can_roll_back = stateless.is_empty();
        if options.iterations > 0 && !can_roll_back {
            return Err(BuildError::Coupling(format!(
                "iterated communication steps need every continuously stepped FMU to get and set \
                 its state (canGetAndSetFMUstate), which {} does not declare",
                stateless.join(", ")
            )));
        }
        if options.iterate_by == IterationMethod::Newton && options.iterations == 0 {
            return Err(BuildError::Coupling(
                "Newton on the interface moves the end values of iterated steps, and no step is \
                 iterated: give the number of iterations too"
                    .to_owned(),
            ));
        }
        let fixed_step = lacking(|cs| cs.can_handle_variable_communication_step_size);
        if options.step_control.is_some() && !fixed_step.is_empty() {
            return Err(BuildError::Coupling(format!(
                "the error-controlled step changes the communication step, and {} declares \
                 canHandleVariableCommunicationStepSize=\"false\"",
                fixed_step.join(", ")
            )));
        }
        let rollback = options.step_control.is_some_and(|s| s.rollback) && can_roll_back;
        let k_max = match options.step_control {
            Some(control) => {
                if !(control.tolerance.is_finite() && control.tolerance > 0.0) {
                    return Err(BuildError::Coupling(format!(
                        "the step control's tolerance must be a positive number, not {}",
                        crate::error::Num(control.tolerance)
                    )));
                }
                if !(control.max_step.is_finite() && control.max_step >= clock.step) {
                    return Err(BuildError::Coupling(format!(
                        "the largest step {} must be at least the base step {}",
                        crate::error::Num(control.max_step),
                        crate::error::Num(clock.step)
                    )));
                }
                ((control.max_step / clock.step) * (1.0 + 1e-12)).floor() as u64
            }
            None => 1,
        };
        let bonds = options
            .bonds
            .iter()
            .map(|bond| resolve_bond(system, &consumers, &owner, bond))
            .collect::<Result<Vec<_>, _>>()?;
        let loops = if options.loops.is_some() {
            find_loops(system)
        } else {
            Vec::new()
        };
        let report = CouplingReport {
            outputs: (0..n_out)
                .filter(|&p| extrapolated[p])
                .map(|p| OutputEstimate {
                    name: published_name(system, &owner, p),
                    max_mismatch: 0.0,
                })
                .collect(),
            bonds: options
                .bonds
                .iter()
                .map(|bond| BondReport {
                    bond: bond.clone(),
                    residual: 0.0,
                    transferred: 0.0,
                })
                .collect(),
            min_step: f64::INFINITY,
            ..CouplingReport::default()
        };
        let mut next = 0;
        let estimate = extrapolated
            .iter()
            .map(|&e| {
                if e {
                    next += 1;
                    next - 1
                } else {
                    usize::MAX
                }
            })
            .collect();
        let newton = (options.iterate_by == IterationMethod::Newton && can_roll_back)
            .then(|| InterfaceNewton::new(&consumers, &extrapolated));
        Ok(Self {
            interrupt: None,
            newton,
            estimate,
            states: consumers.iter().map(|_| None).collect(),
            consumers,
            sampled,
            extrapolated,
            scale,
            times: [clock.start; 3],
            history: vec![0.0; 3 * n_out],
            depth: 0,
            d1: vec![0.0; n_out],
            d2: vec![0.0; n_out],
            extrapolated_d: vec![[0.0; 2]; n_out],
            predicted: vec![0.0; n_out],
            iterations: if can_roll_back { options.iterations } else { 0 },
            rollback,
            k: 1,
            ceiling: None,
            k_max,
            loops,
            bonds,
            report,
            started: false,
            options,
        })
    }

    /// What the loop did so far.
    pub(crate) fn report(&self) -> CouplingReport {
        let mut report = self.report.clone();
        if report.steps == 0 {
            report.min_step = 0.0;
        }
        report
    }

    /// The newest published values, history slot 0.
    fn push_history(&mut self, system: &System, t: f64) {
        let n = self.d1.len();
        self.history.copy_within(0..2 * n, n);
        for p in 0..n {
            self.history[p] = system.real.out_value(p);
        }
        self.times = [t, self.times[0], self.times[1]];
        self.depth = (self.depth + 1).min(3);
        let order = self.options.extrapolation.order().min(self.depth - 1);
        let (t0, t1, t2) = (self.times[0], self.times[1], self.times[2]);
        for p in 0..n {
            let (d1, d2) = if !self.extrapolated[p] || order == 0 {
                (0.0, 0.0)
            } else {
                let (y0, y1) = (self.history[p], self.history[n + p]);
                let f01 = (y0 - y1) / (t0 - t1);
                if order == 1 {
                    (f01, 0.0)
                } else {
                    let y2 = self.history[2 * n + p];
                    let f12 = (y1 - y2) / (t1 - t2);
                    let f012 = (f01 - f12) / (t0 - t2);
                    (f01 + f012 * (t0 - t1), 2.0 * f012)
                }
            };
            self.d1[p] = d1;
            self.d2[p] = d2;
            self.extrapolated_d[p] = [d1, d2];
        }
    }

    /// Refits output `p`'s polynomial through its value `y` at the step's end `h`: the line
    /// from the newest point, or (with a quadratic extrapolation and history) the parabola
    /// through the point before it, the newest and `(h, y)`.
    fn fit(&mut self, p: usize, h: f64, y: f64) {
        let n = self.d1.len();
        let y0 = self.history[p];
        let f0h = (y - y0) / h;
        if self.options.extrapolation == Extrapolation::Quadratic && self.depth >= 2 {
            let h1 = self.times[0] - self.times[1];
            let f10 = (y0 - self.history[n + p]) / h1;
            let f = (f0h - f10) / (h + h1);
            self.d1[p] = f0h - f * h;
            self.d2[p] = 2.0 * f;
        } else {
            self.d1[p] = f0h;
            self.d2[p] = 0.0;
        }
    }

    /// Puts the extrapolated polynomials back after a refit (a rolled-back step).
    fn unfit(&mut self) {
        for (p, [d1, d2]) in self.extrapolated_d.iter().enumerate() {
            self.d1[p] = *d1;
            self.d2[p] = *d2;
        }
    }

    /// The polynomial of output `p` at `s` after the newest point.
    #[inline]
    fn at(&self, p: usize, s: f64) -> f64 {
        self.history[p] + self.d1[p] * s + 0.5 * self.d2[p] * s * s
    }

    /// Its mean over `[0, h]`.
    #[inline]
    fn mean(&self, p: usize, h: f64) -> f64 {
        self.history[p] + 0.5 * self.d1[p] * h + self.d2[p] * h * h / 6.0
    }
}

fn published_name(system: &System, owner: &[usize], p: usize) -> String {
    let c = owner[p];
    let slave = &system.components[c].slave;
    let vr = system.real.out_vr(p);
    let name = slave
        .fmu()
        .description()
        .model_variables
        .iter()
        .find(|v| v.value_reference == vr && matches!(v.value, VariableValue::Real { .. }))
        .map_or("?", |v| v.name.as_str());
    format!("{}.{name}", slave.name())
}

fn resolve_bond(
    system: &System,
    consumers: &[Consumer],
    owner: &[usize],
    bond: &Bond,
) -> Result<ResolvedBond, BuildError> {
    let find = |name: &str| -> Result<usize, BuildError> {
        (0..owner.len())
            .find(|&p| published_name(system, owner, p) == name)
            .ok_or_else(|| {
                BuildError::Coupling(format!(
                    "bond {} / {}: `{name}` is not a connected Real output",
                    bond.effort, bond.flow
                ))
            })
    };
    let (effort, flow) = (find(&bond.effort)?, find(&bond.flow)?);
    // Each side must feed the other's owner.
    let feeds = |source: usize, component: usize| {
        consumers
            .iter()
            .find(|c| c.component == component)
            .map(|c| {
                (
                    c.inputs.iter().any(|i| i.source as usize == source),
                    c.interpolate,
                )
            })
    };
    let (Some((true, effort_interpolated)), Some((true, flow_interpolated))) =
        (feeds(effort, owner[flow]), feeds(flow, owner[effort]))
    else {
        return Err(BuildError::Coupling(format!(
            "bond {} / {}: each output must be connected to an input of the other's component, \
             and both components must step continuously (decimation 1)",
            bond.effort, bond.flow
        )));
    };
    Ok(ResolvedBond {
        effort,
        flow,
        effort_interpolated,
        flow_interpolated,
    })
}

impl System {
    /// Runs macro steps of `coupling` from `*tick` until `end` or `max_steps` steps, advancing
    /// `*tick`; on an error `*tick` is the communication point the failed step started from.
    pub(crate) fn run_coupled(
        &mut self,
        coupling: &mut Coupling,
        tick: &mut u64,
        end: u64,
        max_steps: u64,
    ) -> Result<(), StepError> {
        if !coupling.started {
            self.start_coupling(coupling, *tick)?;
        }
        let mut taken = 0;
        while *tick < end && taken < max_steps {
            let n = *tick;
            let k = self.macro_step(coupling, n, end)?;
            *tick = n + k;
            taken += 1;
            if let Some((c, last_successful_time)) = self.finishing {
                return Err(StepError::Terminated {
                    component: self.components[c].slave.name().to_owned(),
                    time: self.clock.time(*tick),
                    last_successful_time,
                });
            }
        }
        Ok(())
    }

    /// Solves the algebraic loops at tick `n` (after initialization) and begins the history
    /// of communication points there.
    pub(crate) fn start_coupling(
        &mut self,
        coupling: &mut Coupling,
        n: u64,
    ) -> Result<(), StepError> {
        coupling.started = true;
        self.solve_loops(coupling, n)?;
        coupling.push_history(self, self.clock.time(n));
        Ok(())
    }

    /// One macro step from tick `n`; returns its length in base steps.
    fn macro_step(&mut self, coupling: &mut Coupling, n: u64, end: u64) -> Result<u64, StepError> {
        let clock = self.clock;
        let t = clock.time(n);
        for i in 0..coupling.sampled.len() {
            let c = coupling.sampled[i];
            if self.components[c].local_tick != n {
                continue;
            }
            let ticks = u64::from(self.components[c].decimation).min(clock.steps - n);
            // One set (counted even when it has nothing to set, as the tick executor's is not)
            // and the step.
            coupling.report.calls += 1;
            self.apply_all_inputs(c, n)?;
            let h = ticks as f64 * clock.step;
            coupling.report.calls += 1;
            self.step_component(c, n, t, h, ticks)?;
            self.components[c].local_tick = n + ticks;
        }
        let boundary = coupling
            .sampled
            .iter()
            .map(|&c| self.components[c].local_tick)
            .filter(|&end_tick| end_tick > n)
            .min()
            .unwrap_or(end)
            .min(end);
        let wanted = coupling.k;
        let mut k = wanted.min(boundary - n).max(1);
        // Whether a sample instant or the end shortened the step, and whether it was rolled
        // back: both change what the next step may be.
        let clipped = k < wanted;
        let mut retried = false;
        let order = coupling.options.extrapolation.order();
        // The share of the predictor's mismatch that is the step's error estimate.
        let share = if coupling.iterations > 0 {
            implicit_share(order)
        } else {
            1.0
        };
        let n_out = coupling.d1.len();
        // A termination reported by an attempt that is rolled back did not happen.
        let finishing = self.finishing;
        let error = loop {
            if coupling.rollback || coupling.iterations > 0 {
                self.save_states(coupling, n)?;
            }
            let h = k as f64 * clock.step;
            // The extrapolation at the step's end, before any iteration refits it.
            for p in 0..n_out {
                coupling.predicted[p] = coupling.at(p, h);
            }
            let attempt = self
                .step_consumers(coupling, n, t, k)
                .and_then(|()| self.iterate(coupling, n, t, k, finishing));
            // The refusal being recovered from: the error of the run if the rollback fails.
            let mut refusal = None;
            let converged = match attempt {
                Ok(converged) => converged,
                // An FMU refused the step (Discard, or Error, after which FMI 2.0 allows
                // restoring a saved state): with rollback it is retried shorter, as a step
                // whose error is too large would be, and the next steps stay below its length
                // for a while.
                Err(error) if coupling.rollback && k > 1 && error.is_refused_step() => {
                    coupling.report.refused += 1;
                    coupling.ceiling = Some((k - 1, CEILING_STEPS));
                    refusal = Some(error);
                    false
                }
                Err(error) => return Err(error),
            };
            let mut error: f64 = 0.0;
            if let Some(control) = coupling.options.step_control {
                for p in 0..n_out {
                    if coupling.extrapolated[p] {
                        let y = self.real.out_value(p);
                        let scale = control.tolerance * y.abs().max(coupling.scale[p]);
                        error = worst(error, share * (y - coupling.predicted[p]).abs() / scale);
                    }
                }
                // A diverging step (NaN or infinite outputs, see `worst`) and an iteration that
                // did not settle count as too large.
                if !converged {
                    error = f64::INFINITY;
                }
                if error > 1.0 && k > 1 && coupling.rollback {
                    coupling.report.rejected += 1;
                    if let Err(failed) = self.restore_states(coupling, n) {
                        return Err(refusal.unwrap_or(failed));
                    }
                    self.finishing = finishing;
                    coupling.unfit();
                    for p in 0..n_out {
                        if coupling.extrapolated[p] {
                            self.real.set_out_value(p, coupling.history[p]);
                        }
                    }
                    k = ((k as f64 * shrink(error, order)) as u64).clamp(1, k - 1);
                    retried = true;
                    continue;
                }
                if error > 1.0 {
                    coupling.report.forced += 1;
                }
            }
            break error;
        };
        let h = k as f64 * clock.step;
        for p in 0..n_out {
            if coupling.extrapolated[p] {
                let mismatch = share * (self.real.out_value(p) - coupling.predicted[p]).abs();
                if let Some(estimate) = coupling.report.outputs.get_mut(coupling.estimate[p])
                    && (mismatch > estimate.max_mismatch || mismatch.is_nan())
                {
                    estimate.max_mismatch = mismatch;
                }
            }
        }
        for b in 0..coupling.bonds.len() {
            let bond = coupling.bonds[b];
            let (e, f) = (bond.effort, bond.flow);
            let seen = |p: usize, interpolated: bool, s: f64| {
                if interpolated {
                    coupling.at(p, s)
                } else {
                    coupling.mean(p, h)
                }
            };
            let (e0, f0) = (coupling.history[e], coupling.history[f]);
            let (e1, f1) = (self.real.out_value(e), self.real.out_value(f));
            let term = |s: f64, ye: f64, yf: f64| {
                seen(e, bond.effort_interpolated, s) * yf - ye * seen(f, bond.flow_interpolated, s)
            };
            let residual = 0.5 * h * (term(0.0, e0, f0) + term(h, e1, f1));
            let transferred = 0.5 * h * ((e0 * f0).abs() + (e1 * f1).abs());
            let report = &mut coupling.report.bonds[b];
            report.residual += residual;
            report.transferred += transferred;
        }
        for i in 0..coupling.consumers.len() {
            // The recorder reads a component whose own time is the system's.
            self.components[coupling.consumers[i].component].local_tick = n + k;
            if coupling.consumers[i].others {
                let c = coupling.consumers[i].component;
                self.publish_outputs(c, n + k)?;
            }
        }
        for i in 0..coupling.sampled.len() {
            let c = coupling.sampled[i];
            if self.components[c].local_tick == n + k {
                coupling.report.calls += 1;
                self.publish_outputs(c, n + k)?;
            }
        }
        if !self.outputs_ok() {
            self.non_finite_outputs(n + k)?;
        }
        self.solve_loops(coupling, n + k)?;
        coupling.push_history(self, clock.time(n + k));
        let report = &mut coupling.report;
        report.steps += 1;
        report.min_step = report.min_step.min(h);
        report.max_step = report.max_step.max(h);
        if coupling.options.step_control.is_some() {
            let next = (k as f64 * shrink(error, order)).floor() as u64;
            coupling.k = if retried {
                // Right after a rollback the estimate has just failed at a longer step: do not
                // grow again at once.
                next.min(k)
            } else if clipped && error <= 1.0 {
                // A step shortened only to meet a sample instant says nothing about the step
                // the error allows: keep asking for the longer one.
                wanted.max(next)
            } else {
                next
            }
            .clamp(1, coupling.k_max);
            if let Some((limit, left)) = coupling.ceiling {
                coupling.k = coupling.k.min(limit.max(1));
                coupling.ceiling = (left > 1).then_some((limit, left - 1));
            }
        }
        Ok(k)
    }

    /// Feeds and steps every continuous component from tick `n` over `k` base steps, then
    /// publishes their Real outputs.
    fn step_consumers(
        &mut self,
        coupling: &mut Coupling,
        n: u64,
        t: f64,
        k: u64,
    ) -> Result<(), StepError> {
        let h = k as f64 * self.clock.step;
        for i in 0..coupling.consumers.len() {
            self.feed(coupling, i, n, h)?;
            let c = coupling.consumers[i].component;
            coupling.report.calls += 1;
            self.step_component(c, n, t, h, k)?;
        }
        for i in 0..coupling.consumers.len() {
            self.publish_consumer(coupling, i, n + k)?;
        }
        Ok(())
    }

    /// Fits every extrapolated output's polynomial over a step of `h` through its published
    /// value: the next repetition of an iterated step, by the fixed-point rule.
    fn refit_to_outputs(&self, coupling: &mut Coupling, h: f64) {
        for p in 0..coupling.d1.len() {
            if coupling.extrapolated[p] {
                coupling.fit(p, h, self.real.out_value(p));
            }
        }
    }

    /// Steps continuous consumer `i` again from its saved state at tick `n` over `k` base steps
    /// with the polynomials as they are now, and publishes its outputs.
    fn restep_consumer(
        &mut self,
        coupling: &mut Coupling,
        i: usize,
        n: u64,
        t: f64,
        k: u64,
    ) -> Result<(), StepError> {
        let h = k as f64 * self.clock.step;
        self.restore_state(coupling, i, n)?;
        self.feed(coupling, i, n, h)?;
        coupling.report.calls += 1;
        self.step_component(coupling.consumers[i].component, n, t, h, k)?;
        self.publish_consumer(coupling, i, n + k)
    }

    /// Reads continuous consumer `i`'s Real outputs into the published values (at tick `n`).
    fn publish_consumer(
        &mut self,
        coupling: &mut Coupling,
        i: usize,
        n: u64,
    ) -> Result<(), StepError> {
        if coupling.consumers[i].outputs.is_empty() {
            return Ok(());
        }
        let c = coupling.consumers[i].component;
        let span = self.components[c].ports.real.output;
        coupling.report.calls += 1;
        let slave = &mut self.components[c].slave;
        self.real
            .publish(slave, span)
            .map_err(|source| self.fmi_error(c, n, source))
    }

    /// The iterated (implicit) coupling step: while the outputs at the step's end differ from
    /// the inputs' polynomials there by more than the tolerance, roll back, refit each
    /// polynomial through the new end values and step again, at most
    /// [`CouplingOptions::iterations`] times. Returns whether it settled (always with no
    /// iterations).
    fn iterate(
        &mut self,
        coupling: &mut Coupling,
        n: u64,
        t: f64,
        k: u64,
        finishing: Option<(usize, Option<f64>)>,
    ) -> Result<bool, StepError> {
        if coupling.iterations == 0 {
            return Ok(true);
        }
        let h = k as f64 * self.clock.step;
        // The step control's tolerance, else one tight enough for a fixed step to be settled.
        let tolerance = coupling
            .options
            .step_control
            .map_or(ITERATION_TOLERANCE, |c| c.tolerance);
        // The change of the repetition before, to judge a reused Jacobian by.
        let mut previous = f64::INFINITY;
        // Up to `iterations` repetitions, each judged after it runs: iterations + 1 checks.
        for repetition in 0..=coupling.iterations {
            let mut change: f64 = 0.0;
            for p in 0..coupling.d1.len() {
                if coupling.extrapolated[p] {
                    let y = self.real.out_value(p);
                    let scale = tolerance * y.abs().max(coupling.scale[p]);
                    change = worst(change, (y - coupling.at(p, h)).abs() / scale);
                }
            }
            if change <= 1.0 {
                return Ok(true);
            }
            // Interrupted: the step counts as unsettled, is rolled back and retried shorter
            // without repetitions, and the run loop stops after it.
            let interrupted = coupling
                .interrupt
                .as_ref()
                .is_some_and(|i| i.requested().is_some());
            if !change.is_finite() || repetition == coupling.iterations || interrupted {
                return Ok(false);
            }
            coupling.report.iterations += 1;
            if coupling.newton.is_some() {
                let stale = repetition > 0 && contracts_too_slowly(change, previous);
                self.newton_refit(coupling, n, t, k, stale, finishing)?;
                self.restore_states(coupling, n)?;
            } else {
                self.restore_states(coupling, n)?;
                self.refit_to_outputs(coupling, h);
            }
            self.finishing = finishing;
            previous = change;
            self.step_consumers(coupling, n, t, k)?;
        }
        Ok(false)
    }

    /// Sets continuous consumer `i`'s Real inputs for a step of `h` from tick `n`, and its
    /// other inputs from the published values.
    fn feed(&mut self, coupling: &mut Coupling, i: usize, n: u64, h: f64) -> Result<(), StepError> {
        let consumer = &coupling.consumers[i];
        let c = consumer.component;
        let order = coupling.options.extrapolation.order();
        let mut values = std::mem::take(&mut coupling.consumers[i].values);
        let mut der_values = std::mem::take(&mut coupling.consumers[i].der_values);
        let consumer = &coupling.consumers[i];
        for (j, input) in consumer.inputs.iter().enumerate() {
            let p = input.source as usize;
            let factor = input.conversion.factor;
            if consumer.interpolate {
                values[j] = input.conversion.apply(coupling.history[p]);
                der_values[j * order] = factor * coupling.d1[p];
                if order == 2 {
                    der_values[j * order + 1] = factor * coupling.d2[p];
                }
            } else {
                values[j] = input.conversion.apply(coupling.mean(p, h));
            }
        }
        // Staged: made now in-process; a hosted consumer's travel with its step (one round
        // trip), and a failure is that step's.
        let slave = &mut self.components[c].slave;
        let mut result = Ok(());
        if !consumer.vrs.is_empty() {
            coupling.report.calls += 1;
            result = slave.stage_real(&consumer.vrs, &values);
        }
        if result.is_ok() && consumer.interpolate && !consumer.der_vrs.is_empty() {
            coupling.report.calls += 1;
            result = slave.stage_real_input_derivatives(
                &consumer.der_vrs,
                &consumer.der_orders,
                &der_values,
            );
        }
        let others = consumer.others;
        coupling.consumers[i].values = values;
        coupling.consumers[i].der_values = der_values;
        result.map_err(|source| self.fmi_error(c, n, source))?;
        if others {
            self.apply_other_inputs(c, n)?;
        }
        Ok(())
    }

    /// Sets every connected input of component `c` from the published values.
    fn apply_all_inputs(&mut self, c: usize, n: u64) -> Result<(), StepError> {
        let ports = self.components[c].ports;
        if !ports.real.input.inputs.is_empty() {
            let slave = &mut self.components[c].slave;
            if let Err(source) = self.real.apply(slave, ports.real.input) {
                return Err(self.fmi_error(c, n, source));
            }
        }
        self.apply_other_inputs(c, n)
    }

    /// Sets component `c`'s Integer, Boolean and String inputs from the published values.
    fn apply_other_inputs(&mut self, c: usize, n: u64) -> Result<(), StepError> {
        let ports = self.components[c].ports;
        let slave = &mut self.components[c].slave;
        let mut result: Result<(), FmiError> = Ok(());
        if !ports.integer.input.inputs.is_empty() {
            result = self.integer.apply(slave, ports.integer.input);
        }
        if result.is_ok() && !ports.boolean.input.inputs.is_empty() {
            result = self.boolean.apply(slave, ports.boolean.input);
        }
        if result.is_ok() && !ports.string.input.inputs.is_empty() {
            result = self.string.apply(slave, ports.string.input);
        }
        result.map_err(|source| self.fmi_error(c, n, source))
    }

    /// `fmi2DoStep` of component `c` from tick `n` over `ticks` base steps (`h` seconds).
    fn step_component(
        &mut self,
        c: usize,
        n: u64,
        t: f64,
        h: f64,
        ticks: u64,
    ) -> Result<(), StepError> {
        match self.components[c].slave.do_step(t, h) {
            Ok(StepOutcome::Ok) => Ok(()),
            Ok(StepOutcome::Discard {
                terminated: true,
                last_successful_time,
            }) => {
                if completed_step(&self.clock, n + ticks, last_successful_time) {
                    self.finishing.get_or_insert((c, last_successful_time));
                    return Ok(());
                }
                Err(StepError::Terminated {
                    component: self.components[c].slave.name().to_owned(),
                    time: t,
                    last_successful_time,
                })
            }
            other => Err(self.step_error(c, n, other)),
        }
    }

    fn save_states(&mut self, coupling: &mut Coupling, n: u64) -> Result<(), StepError> {
        for i in 0..coupling.consumers.len() {
            let c = coupling.consumers[i].component;
            let slave = &mut self.components[c].slave;
            coupling.report.calls += 1;
            // The first save creates each consumer's state; every later one overwrites it in
            // place, so that a step allocates no FMU state (hot_path.rs counts).
            let result = match &mut coupling.states[i] {
                Some(state) => slave.save_state_into(state),
                None => slave
                    .get_state()
                    .map(|state| coupling.states[i] = Some(state)),
            };
            if let Err(source) = result {
                return Err(self.fmi_error(c, n, source));
            }
        }
        Ok(())
    }

    fn restore_states(&mut self, coupling: &mut Coupling, n: u64) -> Result<(), StepError> {
        for i in 0..coupling.consumers.len() {
            self.restore_state(coupling, i, n)?;
        }
        Ok(())
    }

    /// Puts continuous consumer `i` back to its saved state, if it has one.
    fn restore_state(
        &mut self,
        coupling: &mut Coupling,
        i: usize,
        n: u64,
    ) -> Result<(), StepError> {
        let c = coupling.consumers[i].component;
        let Some(state) = coupling.states[i].as_ref() else {
            return Ok(());
        };
        coupling.report.calls += 1;
        self.components[c]
            .slave
            .set_state(state)
            .map_err(|source| self.fmi_error(c, n, source))
    }
}

/// The step factor for an error estimate `error` (1 = at the tolerance) of an extrapolation of
/// degree `order`: the mismatch grows as `H^(order + 1)`. Between 0.2 and 4, with a safety
/// factor of 0.9.
fn shrink(error: f64, order: usize) -> f64 {
    if error <= 0.0 {
        return 4.0;
    }
    if !error.is_finite() {
        return 0.2;
    }
    (0.9 * error.powf(-1.0 / (order as f64 + 1.0))).clamp(0.2, 4.0)
}

/// The share of the explicit predictor's mismatch that estimates the coupling error of an
/// iterated (implicit) step with polynomials of degree `order`.
///
/// An explicit step feeds each input the polynomial through the last `order + 1` communication
/// points, extrapolated over the step: its error at the step's end, `s = H`, is
/// `prod_{j=0..order} (s + jH) y^(order+1) / (order+1)!` (equal spacing), and the mismatch
/// between that prediction and the actual end value measures it. An iterated step refits the
/// polynomial through the settled end value, so the input is interpolated, not extrapolated: its
/// error inside the step is `(s - H) prod_{j=0..order-1} (s + jH) y^(order+1) / (order+1)!`,
/// whose largest magnitude over `0 <= s <= H` is this share of the former (0.125 for lines,
/// 0.064 for parabolas; 1 for held inputs, which interpolation does not improve). Judging
/// iterated steps by the predictor's mismatch alone would hold them to the explicit scheme's
/// accuracy and throw away what the iteration bought.
fn implicit_share(order: usize) -> f64 {
    match order {
        0 => 1.0,
        1 => 0.125,
        // max |s (s - 1) (s + 1)| on [0, 1] is 2 / (3 sqrt 3), at s = 1/sqrt 3; at the end of
        // the explicit step the product is 1 * 2 * 3 = 6.
        _ => 2.0 / (3.0 * 3f64.sqrt()) / 6.0,
    }
}

/// The larger of `worst` and `value`, where NaN and infinity (a diverging output) are the
/// largest of all: `f64::max` would drop a NaN.
fn worst(worst: f64, value: f64) -> f64 {
    if value.is_finite() {
        worst.max(value)
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::{implicit_share, shrink, worst};

    /// The shares are the ratio of the largest interpolation error inside a step to the
    /// extrapolation error at its end, checked here by sampling the two error polynomials.
    #[test]
    fn the_implicit_share_is_the_ratio_of_the_error_polynomials() {
        let largest = |f: &dyn Fn(f64) -> f64| {
            (0..=10_000)
                .map(|i| f(i as f64 / 10_000.0).abs())
                .fold(0.0, f64::max)
        };
        let line = largest(&|s| (s - 1.0) * s) / (1.0 * 2.0);
        let parabola = largest(&|s| (s - 1.0) * s * (s + 1.0)) / (1.0 * 2.0 * 3.0);
        assert!((implicit_share(1) - line).abs() < 1e-6, "{line}");
        assert!((implicit_share(2) - parabola).abs() < 1e-6, "{parabola}");
        assert_eq!(implicit_share(0), 1.0);
    }

    #[test]
    fn a_diverging_output_is_the_worst_error() {
        assert_eq!(worst(0.3, 0.5), 0.5);
        assert_eq!(worst(0.3, 0.1), 0.3);
        assert_eq!(worst(0.3, f64::NAN), f64::INFINITY);
        assert_eq!(worst(0.3, f64::INFINITY), f64::INFINITY);
        // Once infinite, it stays so.
        assert_eq!(worst(f64::INFINITY, 0.1), f64::INFINITY);
    }

    #[test]
    fn the_step_factor_follows_the_order_within_its_bounds() {
        // err = 1/8 with a quadratic (order 2): (1/err)^(1/3) = 2, times 0.9.
        assert!((shrink(0.125, 2) - 1.8).abs() < 1e-12);
        assert_eq!(shrink(0.0, 1), 4.0);
        assert_eq!(shrink(f64::INFINITY, 1), 0.2);
        assert_eq!(shrink(1e-12, 0), 4.0);
        assert_eq!(shrink(1e6, 0), 0.2);
    }
}
