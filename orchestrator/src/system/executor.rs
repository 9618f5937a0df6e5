//! The executor: one loop for every master algorithm, and the propagation of initialization.
//!
//! A master algorithm is a [`Plan`]: the components that step, in order, each entry setting its
//! component's connected inputs from the published outputs, stepping it and, if the entry says
//! so, publishing its connected outputs right away; then the components that publish only after
//! all have stepped. Jacobi is "set and step each component, then publish each"; Gauss-Seidel
//! is "set, step and publish" per component in step order. Multi-rate needs no plan of its own:
//! with a decimated component in the system, an entry sets and steps its component only when it
//! is due and publishes only when its step ends, which the same loop tests (compiled out when
//! every decimation is 1).
//!
//! The loop does no allocation, lookup or dynamic dispatch: per entry one bounds-checked index
//! into the components, one flag test per action, the batched FMI calls through `fmi2-import`'s
//! ordinary `Result` API and one test of each result. Errors are built out of line.

use std::ops::Range;

use fmi2_import::{FmiError, StepOutcome};
use model_description::BaseType;

use super::exchange::{Exchange, InPort, Scalar, Span};
use super::{Component, System};
use crate::Clock;
use crate::algorithm::{DependencyGraph, strongly_connected};
use crate::error::StepError;
use crate::slave::Slave;
use crate::watchdog::{ALL, Call, CallTracker, NoTrack, Track};

/// What an [`Entry`] does; bits of [`Entry::actions`]. An action is only present if it has
/// something to exchange, so no FMI call of the loop is empty.
mod action {
    /// Real inputs that read a contiguous run of published outputs (the common case).
    pub(super) const SET_REAL: u8 = 1;
    pub(super) const GET_REAL: u8 = 2;
    /// Real inputs gathered from scattered outputs, or Integer or Boolean inputs or outputs:
    /// the entry runs out of line.
    pub(super) const OTHERS: u8 = 4;
    pub(super) const SET_GATHERED: u8 = 8;
    pub(super) const SET_OTHERS: u8 = 16;
    pub(super) const GET_OTHERS: u8 = 32;
    /// The component is hosted and its step only begins here: the plan collects its outcome
    /// after every component has begun (Jacobi), so that hosts step at once.
    pub(super) const OVERLAP: u8 = 64;
}

/// One component's share of a tick, at its position in the plan. The value references of its
/// Real exchanges are copied here, so that each of those calls costs one range check of the
/// published values and no other lookup.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Entry {
    component: u32,
    actions: u8,
    /// With [`action::SET_REAL`]: the value references of the Real inputs, whose values are
    /// the published outputs from `source` on.
    in_vrs: Box<[u32]>,
    source: u32,
    /// With [`action::GET_REAL`]: the value references of the Real outputs, published from
    /// `output` on.
    out_vrs: Box<[u32]>,
    output: u32,
}

impl Entry {
    #[inline(always)]
    fn has(&self, action: u8) -> bool {
        self.actions & action != 0
    }
}

/// A master algorithm's tick plan for one system (see the module documentation): the
/// components that step, in order, each setting its inputs right before its step and, if the
/// entry says so, publishing its outputs right after it; then the components whose outputs are
/// published only after all have stepped.
#[derive(Debug, Clone)]
pub(crate) struct Plan {
    steps: Vec<Entry>,
    publish: Vec<Entry>,
    /// The positions in `steps` of the entries with [`action::OVERLAP`], whose outcomes are
    /// collected after the last step began.
    overlapped: Vec<u32>,
    /// The call in flight, for the call timeout and an FMU's `exit()` (see `watchdog.rs`).
    pub(crate) calls: std::sync::Arc<CallTracker>,
    /// Whether the stepping path marks each call in `calls` (about 25 instructions per tick of
    /// a three-component system); without, `calls` holds the tick a run of ticks started at.
    pub(crate) track: bool,
}

impl Plan {
    /// Jacobi: each component sets its inputs and steps, then every component publishes its
    /// outputs, so inputs only ever see the outputs of the last communication point. Setting a
    /// component's inputs right before its own step rather than all before the first step
    /// changes nothing (inputs are read only from the published outputs, which change only
    /// after all steps) and saves a pass.
    ///
    /// The steps of hosted components overlap: each is sent when its turn comes and collected
    /// after the last one was sent, so that their hosts compute at the same time (the outputs
    /// are read only after all steps anyway).
    pub(crate) fn jacobi(system: &System) -> Self {
        let n = system.len();
        let mut steps: Vec<Entry> = (0..n)
            .filter_map(|c| entry(system, c, true, false))
            .collect();
        let mut overlapped = Vec::new();
        for (position, entry) in steps.iter_mut().enumerate() {
            if system.components[entry.component as usize]
                .slave
                .is_hosted()
            {
                entry.actions |= action::OVERLAP;
                overlapped.push(position as u32);
            }
        }
        Self {
            steps,
            publish: (0..n)
                .filter_map(|c| entry(system, c, false, true))
                .filter(|e| e.actions != 0)
                .collect(),
            overlapped,
            calls: std::sync::Arc::default(),
            track: false,
        }
    }

    /// Gauss-Seidel in `order`: each component sets its inputs, steps and publishes its outputs
    /// right away.
    pub(crate) fn gauss_seidel(system: &System, order: &[usize]) -> Self {
        Self {
            steps: order
                .iter()
                .filter_map(|&c| entry(system, c, true, true))
                .collect(),
            publish: Vec::new(),
            overlapped: Vec::new(),
            calls: std::sync::Arc::default(),
            track: false,
        }
    }
}

/// The entry of component `c` that sets its inputs (if `set`) and publishes its outputs (if
/// `get`); `None` if there is no such component.
fn entry(system: &System, c: usize, set: bool, get: bool) -> Option<Entry> {
    let ports = system.components.get(c)?.ports;
    let real_in = set && !ports.real.input.inputs.is_empty();
    let set_real = real_in && !ports.real.input.gathered;
    let set_gathered = real_in && ports.real.input.gathered;
    let get_real = get && !ports.real.output.is_empty();
    let set_others =
        set && !(ports.integer.input.inputs.is_empty() && ports.boolean.input.inputs.is_empty());
    let get_others = get && !(ports.integer.output.is_empty() && ports.boolean.output.is_empty());
    let mut actions = 0;
    for (present, action) in [
        (set_real, action::SET_REAL),
        (get_real, action::GET_REAL),
        (set_gathered || set_others || get_others, action::OTHERS),
        (set_gathered, action::SET_GATHERED),
        (set_others, action::SET_OTHERS),
        (get_others, action::GET_OTHERS),
    ] {
        if present {
            actions |= action;
        }
    }
    let input = ports.real.input;
    Some(Entry {
        component: c as u32,
        actions,
        in_vrs: if set_real {
            system.real.in_vrs(input.inputs).into()
        } else {
            Box::default()
        },
        source: input.source,
        out_vrs: if get_real {
            system.real.out_vrs(ports.real.output).into()
        } else {
            Box::default()
        },
        output: ports.real.output.start,
    })
}

impl System {
    /// Runs ticks `*tick..end` of `plan`, advancing `*tick` after each; on an error `*tick` is
    /// the tick that failed.
    #[inline]
    pub(crate) fn run(&mut self, plan: &Plan, tick: &mut u64, end: u64) -> Result<(), StepError> {
        if !plan.track {
            plan.calls.enter(*tick, ALL, Call::Stepping);
        }
        if !plan.overlapped.is_empty() {
            // Hosted components: the microseconds of a round trip dwarf the loop's own cost,
            // so one general instance serves every such plan.
            return self.run_ticks::<true, true, _>(plan, tick, end, &*plan.calls);
        }
        match (self.decimated, plan.track) {
            (true, true) => self.run_ticks::<true, false, _>(plan, tick, end, &*plan.calls),
            (false, true) => self.run_ticks::<false, false, _>(plan, tick, end, &*plan.calls),
            (true, false) => self.run_ticks::<true, false, _>(plan, tick, end, &NoTrack),
            (false, false) => self.run_ticks::<false, false, _>(plan, tick, end, &NoTrack),
        }
    }

    /// The executor. With `DECIMATED`, an entry sets and steps its component only when it is due
    /// at tick `n` and publishes only when the component's step ends at `n + 1`; without (every
    /// decimation is 1), every component is due at every tick and those tests are compiled out,
    /// and the components' `local_tick` is not maintained ([`System::is_synchronized`] is true).
    #[inline(always)]
    fn run_ticks<const DECIMATED: bool, const OVERLAP: bool, T: Track>(
        &mut self,
        plan: &Plan,
        tick: &mut u64,
        end: u64,
        calls: &T,
    ) -> Result<(), StepError> {
        // A local counter, stored back at the end or on an error, not a store per tick.
        let mut n = *tick;
        while n < end {
            let t = self.clock.time(n);
            let result = self.run_tick::<DECIMATED, OVERLAP, T>(plan, n, t, calls);
            if let Err(error) = result {
                *tick = n;
                return Err(error);
            }
            // Tested here, not chained onto the tick's `Result` (a large value): the common case
            // is one predictable branch.
            if !self.tick_ended_clean()
                && let Err(error) = self.end_of_tick_slow(n)
            {
                // A termination here ends a completed tick (see `System::finishing`).
                *tick = if error.is_termination() { n + 1 } else { n };
                return Err(error);
            }
            n += 1;
        }
        *tick = n;
        Ok(())
    }

    /// One tick `n` (time `t`) of `plan`.
    #[inline(always)]
    fn run_tick<const DECIMATED: bool, const OVERLAP: bool, T: Track>(
        &mut self,
        plan: &Plan,
        n: u64,
        t: f64,
        calls: &T,
    ) -> Result<(), StepError> {
        for entry in &plan.steps {
            if entry.has(action::OTHERS) {
                self.step_entry_with_others::<DECIMATED, OVERLAP, T>(entry, n, t, calls)?;
            } else {
                self.step_entry::<DECIMATED, false, OVERLAP, T>(entry, n, t, calls)?;
            }
        }
        if OVERLAP {
            for &position in &plan.overlapped {
                let entry = &plan.steps[position as usize];
                calls.mark(n, entry.component as usize, Call::DoStep);
                self.end_overlapped(entry, n)?;
            }
        }
        for entry in &plan.publish {
            calls.mark(n, entry.component as usize, Call::GetOutputs);
            if entry.has(action::OTHERS) {
                self.publish_entry_with_others::<DECIMATED>(entry, n)?;
            } else {
                self.publish_entry::<DECIMATED, false>(entry, n)?;
            }
        }
        Ok(())
    }

    /// [`System::step_entry`] of an entry with Integer or Boolean exchanges, out of line so that
    /// their buffers do not compete for registers in the loop of Real-only entries.
    #[inline(never)]
    fn step_entry_with_others<const DECIMATED: bool, const OVERLAP: bool, T: Track>(
        &mut self,
        entry: &Entry,
        n: u64,
        t: f64,
        calls: &T,
    ) -> Result<(), StepError> {
        self.step_entry::<DECIMATED, true, OVERLAP, T>(entry, n, t, calls)
    }

    /// Collects the outcome of an overlapped step begun at tick `n` (if the component was due).
    #[inline(never)]
    fn end_overlapped(&mut self, entry: &Entry, n: u64) -> Result<(), StepError> {
        let c = entry.component as usize;
        let component = &mut self.components[c];
        if component.local_tick != n {
            return Ok(());
        }
        let ticks = u64::from(component.decimation).min(self.clock.steps - n);
        match component.slave.end_step() {
            Ok(StepOutcome::Ok) => {
                component.local_tick = n + ticks;
                Ok(())
            }
            Ok(StepOutcome::Discard {
                terminated: true,
                last_successful_time,
            }) => {
                if completed_step(&self.clock, n + ticks, last_successful_time) {
                    component.local_tick = n + ticks;
                    self.finishing.get_or_insert((c, last_successful_time));
                    self.slow_end = true;
                    return Ok(());
                }
                Err(self.termination(c, n, last_successful_time))
            }
            other => Err(self.step_error(c, n, other)),
        }
    }

    /// [`System::publish_entry`] of an entry with Integer or Boolean outputs (see
    /// [`System::step_entry_with_others`]).
    #[inline(never)]
    fn publish_entry_with_others<const DECIMATED: bool>(
        &mut self,
        entry: &Entry,
        n: u64,
    ) -> Result<(), StepError> {
        self.publish_entry::<DECIMATED, true>(entry, n)
    }

    /// Sets the inputs of the entry's component and steps it from tick `n` (if it is due), then
    /// publishes its outputs if the entry says so (and its step ended). `OTHERS`: whether the
    /// entry has Integer or Boolean exchanges.
    #[inline(always)]
    fn step_entry<const DECIMATED: bool, const OTHERS: bool, const OVERLAP: bool, T: Track>(
        &mut self,
        entry: &Entry,
        n: u64,
        t: f64,
        calls: &T,
    ) -> Result<(), StepError> {
        let c = entry.component as usize;
        let component = &mut self.components[c];
        if !DECIMATED || component.local_tick == n {
            calls.mark(n, c, Call::SetInputs);
            if entry.has(action::SET_REAL)
                && let Err(source) =
                    self.real
                        .set_from(&mut component.slave, &entry.in_vrs, entry.source as usize)
            {
                return Err(self.fmi_error(c, n, source));
            }
            let ports = component.ports;
            if OTHERS
                && entry.has(action::SET_GATHERED)
                && let Err(source) = self.real.apply(&mut component.slave, ports.real.input)
            {
                return Err(self.fmi_error(c, n, source));
            }
            if OTHERS && entry.has(action::SET_OTHERS) {
                let slave = &mut component.slave;
                let result = apply_nonempty(&mut self.integer, slave, ports.integer.input)
                    .and_then(|()| apply_nonempty(&mut self.boolean, slave, ports.boolean.input));
                if let Err(source) = result {
                    return Err(self.fmi_error(c, n, source));
                }
            }
            let (ticks, h) = if DECIMATED {
                let ticks = u64::from(component.decimation).min(self.clock.steps - n);
                (ticks, ticks as f64 * self.clock.step)
            } else {
                (1, self.clock.step)
            };
            calls.mark(n, c, Call::DoStep);
            if OVERLAP && entry.has(action::OVERLAP) {
                // Collected by `end_overlapped` after every step began; the tick counter moves
                // on there.
                let _ = ticks;
                return match component.slave.begin_step(t, h) {
                    Ok(()) => Ok(()),
                    Err(source) => Err(self.fmi_error(c, n, source)),
                };
            }
            match component.slave.do_step(t, h) {
                Ok(StepOutcome::Ok) => {
                    if DECIMATED {
                        component.local_tick = n + ticks;
                    }
                }
                Ok(StepOutcome::Discard {
                    terminated: true,
                    last_successful_time,
                }) => {
                    if !completed_step(&self.clock, n + ticks, last_successful_time) {
                        return Err(self.termination(c, n, last_successful_time));
                    }
                    if DECIMATED {
                        component.local_tick = n + ticks;
                    }
                    // The first component of the tick to ask is the one reported.
                    self.finishing.get_or_insert((c, last_successful_time));
                    self.slow_end = true;
                }
                other => return Err(self.step_error(c, n, other)),
            }
        }
        if entry.has(action::GET_REAL | action::GET_OTHERS)
            && (!DECIMATED || component.local_tick == n + 1)
        {
            // Only where outputs are read here (Gauss-Seidel); under Jacobi the publish loop
            // marks its own reads.
            calls.mark(n, c, Call::GetOutputs);
            if let Err(source) = publish::<OTHERS>(
                &mut self.real,
                &mut self.integer,
                &mut self.boolean,
                component,
                entry,
            ) {
                return Err(self.fmi_error(c, n + 1, source));
            }
        }
        Ok(())
    }

    /// Publishes the outputs of the entry's component at the end of tick `n`, if its step ended
    /// there.
    #[inline(always)]
    fn publish_entry<const DECIMATED: bool, const OTHERS: bool>(
        &mut self,
        entry: &Entry,
        n: u64,
    ) -> Result<(), StepError> {
        let c = entry.component as usize;
        let component = &mut self.components[c];
        if DECIMATED && component.local_tick != n + 1 {
            return Ok(());
        }
        if let Err(source) = publish::<OTHERS>(
            &mut self.real,
            &mut self.integer,
            &mut self.boolean,
            component,
            entry,
        ) {
            return Err(self.fmi_error(c, n + 1, source));
        }
        Ok(())
    }

    /// The component `c` ended the simulation in the step from tick `n`.
    #[cold]
    #[inline(never)]
    fn termination(&self, c: usize, n: u64, last_successful_time: Option<f64>) -> StepError {
        StepError::Terminated {
            component: self.components[c].slave.name().to_owned(),
            time: self.clock.time(n),
            last_successful_time,
        }
    }

    /// Reads every connected output of component `c` into the published values (after
    /// initialization).
    pub(crate) fn publish_outputs(&mut self, c: usize, tick: u64) -> Result<(), StepError> {
        let component = &mut self.components[c];
        let ports = component.ports;
        let slave = &mut component.slave;
        let result = publish_nonempty(&mut self.real, slave, ports.real.output)
            .and_then(|()| publish_nonempty(&mut self.integer, slave, ports.integer.output))
            .and_then(|()| publish_nonempty(&mut self.boolean, slave, ports.boolean.output))
            .and_then(|()| publish_nonempty(&mut self.string, slave, ports.string.output));
        result.map_err(|source| self.fmi_error(c, tick, source))?;
        // Only this component's values: initialization publishes every component once, and
        // checking all of them each time would make it quadratic in the number of components.
        if self.non_finite == super::NonFinite::Ignore
            || self.real.all_finite_in(ports.real.output.range())
        {
            return Ok(());
        }
        self.non_finite_outputs(tick)
    }

    /// Runs the propagation of initialization (see [`InitPlan`]).
    pub(crate) fn propagate(&mut self, plan: &InitPlan) -> Result<(), StepError> {
        for block in &plan.blocks {
            for _ in 0..block.rounds {
                for &op in &plan.ops[block.ops.clone()] {
                    self.init_op(op)?;
                }
            }
        }
        Ok(())
    }

    /// One get or set of initialization.
    fn init_op(&mut self, op: InitOp) -> Result<(), StepError> {
        let connection = self.connections()[op.connection as usize];
        let slot = self.slots[op.connection as usize];
        let c = if op.get {
            connection.src
        } else {
            connection.dst
        };
        let slave = &mut self.components[c].slave;
        let result = match (connection.ty, op.get) {
            (BaseType::Real, true) => self.real.get_source(slave, slot),
            (BaseType::Real, false) => self.real.set_input(slave, slot),
            (BaseType::Integer, true) => self.integer.get_source(slave, slot),
            (BaseType::Integer, false) => self.integer.set_input(slave, slot),
            (BaseType::Boolean, true) => self.boolean.get_source(slave, slot),
            (BaseType::Boolean, false) => self.boolean.set_input(slave, slot),
            (BaseType::String, true) => self.string.get_source(slave, slot),
            (BaseType::String, false) => self.string.set_input(slave, slot),
        };
        result.map_err(|source| self.fmi_error(c, 0, source))
    }
}

/// The outputs of `entry`'s component into the published values. `OTHERS`: whether the entry
/// may have Integer or Boolean outputs.
#[inline(always)]
fn publish<const OTHERS: bool>(
    real: &mut Exchange<f64>,
    integer: &mut Exchange<i32>,
    boolean: &mut Exchange<bool>,
    component: &mut Component,
    entry: &Entry,
) -> Result<(), FmiError> {
    if entry.has(action::GET_REAL) {
        real.get_into(&mut component.slave, &entry.out_vrs, entry.output as usize)?;
    }
    if OTHERS && entry.has(action::GET_OTHERS) {
        let ports = component.ports;
        publish_nonempty(integer, &mut component.slave, ports.integer.output)?;
        publish_nonempty(boolean, &mut component.slave, ports.boolean.output)?;
    }
    Ok(())
}

fn apply_nonempty<T: Scalar>(
    exchange: &mut Exchange<T>,
    slave: &mut Slave,
    port: InPort,
) -> Result<(), FmiError> {
    if port.inputs.is_empty() {
        return Ok(());
    }
    exchange.apply(slave, port)
}

fn publish_nonempty<T: Scalar>(
    exchange: &mut Exchange<T>,
    slave: &mut Slave,
    span: Span,
) -> Result<(), FmiError> {
    if span.is_empty() {
        return Ok(());
    }
    exchange.publish(slave, span)
}

/// One call of initialization: read the source output of connection `connection` (`get`), or set
/// its input from the published value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct InitOp {
    connection: u32,
    get: bool,
}

/// Ops run `rounds` times in a row.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Block {
    ops: Range<usize>,
    rounds: usize,
}

/// The propagation of connected outputs to inputs in initialization mode: every connected
/// output is read once and every connected input set once, in a topological order of the
/// dependency graph (connections, and direct feedthrough inside components), so that each input
/// gets the value its source has once that source's own inputs are set. Linear in the number of
/// connections.
///
/// An algebraic loop (a cycle of connections and direct feedthrough; only Jacobi runs one) has no
/// such order: its outputs are read and then its inputs set as many times in a row as the loop
/// has components, and the rest of the system is propagated once around it.
#[derive(Debug, Clone, Default)]
pub(crate) struct InitPlan {
    ops: Vec<InitOp>,
    blocks: Vec<Block>,
}

impl InitPlan {
    /// The propagation order of `system`.
    pub(crate) fn new(system: &System) -> Self {
        let graph = DependencyGraph::of(system);
        let mut plan = Self::default();
        let op = |node: usize| InitOp {
            connection: graph.connection[node] as u32,
            get: graph.is_output[node],
        };
        // Tarjan's order is reverse topological.
        for mut scc in strongly_connected(&graph.adjacency).into_iter().rev() {
            let start = plan.ops.len();
            let rounds = if let [node] = scc[..] {
                plan.ops.push(op(node));
                1
            } else {
                scc.sort_unstable();
                plan.ops
                    .extend(scc.iter().filter(|&&v| graph.is_output[v]).map(|&v| op(v)));
                plan.ops
                    .extend(scc.iter().filter(|&&v| !graph.is_output[v]).map(|&v| op(v)));
                let mut members: Vec<usize> = scc.iter().map(|&v| graph.nodes[v].0).collect();
                members.sort_unstable();
                members.dedup();
                members.len()
            };
            match plan.blocks.last_mut() {
                Some(last) if rounds == 1 && last.rounds == 1 => last.ops.end = plan.ops.len(),
                _ => plan.blocks.push(Block {
                    ops: start..plan.ops.len(),
                    rounds,
                }),
            }
        }
        plan
    }
}

/// Whether a terminating component's last successful time is the end of its step, tick `end`:
/// it completed the step (its outputs there are valid) before asking to end.
#[cold]
#[inline(never)]
pub(super) fn completed_step(clock: &Clock, end: u64, last_successful_time: Option<f64>) -> bool {
    let t_end = clock.time(end);
    last_successful_time.is_some_and(|t| (t - t_end).abs() <= 1e-9 * t_end.abs().max(1.0))
}
