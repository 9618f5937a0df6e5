//! One FMU instance: the state machine, the value store, the clock, and the model. All safe code;
//! `ffi` (FMI 2.0) and `ffi::fmi3` (FMI 3.0) turn C arguments into calls of these methods.

use crate::codec::StateError;
use crate::logging::{Category, Logger};
use crate::machine::{Api, Func, State};
use crate::table::{BaseType, ModelInfo, VarType, Variable};
use crate::values::Values;
use crate::{CoSimModel, Context, ModelError};
use fmi2_sys::{fmi2FMUstate, fmi2Status};
use model_description::{Causality, Initial, Short, Variability};
use std::collections::HashMap;
use std::path::PathBuf;

/// Result of an instance operation: a status to return, or a failure to log and return.
pub type Outcome = Result<fmi2Status, Fault>;

/// A failed call: the status to return and the reason to log.
#[derive(Debug, Clone, PartialEq)]
pub struct Fault {
    /// `fmi2Discard`, `fmi2Error` or `fmi2Fatal`.
    pub status: fmi2Status,
    /// Why.
    pub message: String,
}

impl Fault {
    /// An `fmi2Error`.
    pub fn error(message: impl Into<String>) -> Self {
        Fault {
            status: fmi2Status::fmi2Error,
            message: message.into(),
        }
    }

    /// An `fmi2Discard`.
    pub fn discard(message: impl Into<String>) -> Self {
        Fault {
            status: fmi2Status::fmi2Discard,
            message: message.into(),
        }
    }
}

impl From<ModelError> for Fault {
    fn from(e: ModelError) -> Self {
        Fault {
            status: if e.discard {
                fmi2Status::fmi2Discard
            } else {
                fmi2Status::fmi2Error
            },
            message: e.message,
        }
    }
}

impl From<StateError> for Fault {
    fn from(e: StateError) -> Self {
        Fault::error(format!("invalid FMU state: {e}"))
    }
}

/// What `fmi2SetupExperiment` said.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setup {
    /// Relative tolerance, if the host defined one.
    pub tolerance: Option<f64>,
    /// Start time.
    pub start_time: f64,
    /// Stop time, if defined.
    pub stop_time: Option<f64>,
}

/// Communication time without drift: `anchor + n * h`, re-anchored when the step size changes, or
/// at the master's communication point when that has drifted a quarter step away
/// (`Instance::do_step`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    pub(crate) anchor: f64,
    pub(crate) h: f64,
    pub(crate) n: u64,
}

impl Clock {
    fn at(t: f64) -> Self {
        Clock {
            anchor: t,
            h: 0.0,
            n: 0,
        }
    }

    /// The current communication point.
    pub fn now(&self) -> f64 {
        self.anchor + self.n as f64 * self.h
    }

    fn advance(&mut self, h: f64) {
        if h.to_bits() != self.h.to_bits() {
            self.anchor = self.now();
            self.h = h;
            self.n = 0;
        }
        self.n += 1;
    }
}

/// Whether two communication points are the same instant: relative 1e-9 (absolute near 0), loose
/// enough for masters that accumulate time in doubles, tight enough to catch a missed step.
pub fn same_instant(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

/// Whether `a` and `b` are one instant for a step of `h`: a few ulps apart (the rounding of a
/// master that adds up its steps, or computes `t0 + n h`), or [`same_instant`] and less than
/// half the step apart, so that at large times (an epoch start of 1.7e9 s, where 1e-9 relative
/// is 1.7 s) a skipped or repeated step, or a step past the stop time, is still caught.
pub fn same_point(a: f64, b: f64, h: f64) -> bool {
    let apart = (a - b).abs();
    apart <= 8.0 * f64::EPSILON * a.abs().max(b.abs()) || (same_instant(a, b) && apart <= 0.5 * h)
}

/// The mutable part of an instance that an FMU state captures.
#[derive(Debug)]
pub struct Core<M> {
    pub(crate) state: State,
    pub(crate) model: M,
    pub(crate) values: Values,
    pub(crate) setup: Setup,
    pub(crate) clock: Clock,
    /// Parameters or inputs changed since the model last computed its initial outputs.
    pub(crate) dirty: bool,
    pub(crate) terminated: bool,
    pub(crate) last_successful_time: f64,
    /// An input was set since the last step or output update ([`CoSimModel::update_outputs`]).
    /// Not serialized: a deserialized state starts with it clear.
    pub(crate) inputs_changed: bool,
}

impl<M: Clone> Clone for Core<M> {
    fn clone(&self) -> Self {
        Core {
            state: self.state,
            model: self.model.clone(),
            values: self.values.clone(),
            setup: self.setup,
            clock: self.clock,
            dirty: self.dirty,
            terminated: self.terminated,
            last_successful_time: self.last_successful_time,
            inputs_changed: self.inputs_changed,
        }
    }

    /// Field by field, so that `fmi2GetFMUstate` into an existing state and `fmi2SetFMUstate`
    /// reuse the value store's buffers (and the model's, if its `clone_from` does) instead of
    /// allocating a copy and dropping the old one.
    fn clone_from(&mut self, source: &Self) {
        self.state = source.state;
        self.model.clone_from(&source.model);
        self.values.clone_from(&source.values);
        self.setup = source.setup;
        self.clock = source.clock;
        self.dirty = source.dirty;
        self.terminated = source.terminated;
        self.last_successful_time = source.last_successful_time;
        self.inputs_changed = source.inputs_changed;
    }
}

impl<M: CoSimModel> Core<M> {
    fn fresh(info: &ModelInfo) -> Self {
        let values = Values::from_start_values(info);
        let start = info.default_experiment.start_time;
        Core {
            state: State::Instantiated,
            model: M::new(),
            values,
            setup: Setup {
                tolerance: None,
                start_time: start,
                stop_time: None,
            },
            clock: Clock::at(start),
            dirty: true,
            terminated: false,
            last_successful_time: start,
            inputs_changed: false,
        }
    }
}

fn context<'a>(
    setup: &Setup,
    resource_dir: &'a Option<PathBuf>,
    logger: &'a Logger,
) -> Context<'a> {
    Context {
        tolerance: setup.tolerance,
        start_time: setup.start_time,
        stop_time: setup.stop_time,
        resource_dir: resource_dir.as_deref(),
        logger,
    }
}

/// The FMU states an instance has handed out, owned by the instance.
///
/// The `fmi2FMUstate` a host holds is a token, not an address: a 64-bit number that starts at a
/// random value per instance and counts up, so it is never reused while the instance lives, and a
/// token of another instance matches with negligible probability. It is only ever looked up in
/// this registry, never dereferenced, so a NULL, freed, foreign or random pointer is recognised as
/// "not a state of this instance" without touching the memory it points to. Whatever the host has
/// not freed is dropped with the instance (`fmi2FreeInstance` frees all memory the FMU allocated).
#[derive(Debug)]
pub struct SavedStates<M> {
    // Boxed, so that growing the table moves pointers, not whole states.
    by_token: HashMap<usize, Box<Core<M>>>,
    next: usize,
}

impl<M> SavedStates<M> {
    fn new() -> Self {
        use std::hash::BuildHasher;
        let seed = std::collections::hash_map::RandomState::new().hash_one(0x5eed_u32);
        SavedStates {
            by_token: HashMap::new(),
            next: seed as usize,
        }
    }

    /// Takes ownership of `core` and returns the handle for the host (never NULL).
    fn insert(&mut self, core: Core<M>) -> fmi2FMUstate {
        let token = loop {
            self.next = self.next.wrapping_add(1);
            if self.next != 0 && !self.by_token.contains_key(&self.next) {
                break self.next;
            }
        };
        self.by_token.insert(token, Box::new(core));
        std::ptr::without_provenance_mut(token)
    }

    fn get(&self, handle: fmi2FMUstate) -> Option<&Core<M>> {
        self.by_token.get(&handle.addr()).map(|b| &**b)
    }

    fn get_mut(&mut self, handle: fmi2FMUstate) -> Option<&mut Core<M>> {
        self.by_token.get_mut(&handle.addr()).map(|b| &mut **b)
    }

    fn remove(&mut self, handle: fmi2FMUstate) -> Option<Box<Core<M>>> {
        self.by_token.remove(&handle.addr())
    }

    /// How many states are live.
    pub fn len(&self) -> usize {
        self.by_token.len()
    }

    /// Whether no state is live.
    pub fn is_empty(&self) -> bool {
        self.by_token.is_empty()
    }
}

fn not_ours(what: &str) -> Fault {
    Fault::error(format!(
        "{what} is NULL or not a state of this FMU instance"
    ))
}

/// An instance of model `M`.
#[derive(Debug)]
pub struct Instance<M: CoSimModel> {
    pub(crate) logger: Logger,
    pub(crate) guid: String,
    pub(crate) resource_dir: Option<PathBuf>,
    pub(crate) core: Core<M>,
    states: SavedStates<M>,
    time_vr: Option<u32>,
    api: Api,
}

impl<M: CoSimModel> Instance<M> {
    /// Creates an instance in state *instantiated* with every start value applied. Errors are
    /// reported by the caller (it returns NULL).
    pub fn new(logger: Logger, guid: &str, resource_dir: Option<PathBuf>) -> Result<Self, String> {
        let info = &M::INFO;
        info.check()
            .map_err(|e| format!("inconsistent variable table: {e}"))?;
        let own = info.guid();
        if guid != own {
            return Err(format!(
                "wrong GUID {guid}: this binary implements {own} ({})",
                info.model_name
            ));
        }
        let time_vr = info
            .variables
            .iter()
            .find(|v| v.causality == Causality::Independent)
            .map(|v| v.vr);
        Ok(Instance {
            logger,
            guid: own,
            resource_dir,
            core: Core::fresh(info),
            states: SavedStates::new(),
            time_vr,
            api: Api::Fmi2,
        })
    }

    /// The same instance, reached through the FMI 3.0 entry points (which name the functions in
    /// its log messages).
    pub fn through(mut self, api: Api) -> Self {
        self.api = api;
        self
    }

    /// The API the instance was created through.
    pub fn api(&self) -> Api {
        self.api
    }

    /// An instance for the conformance kit, which checked the table and computed the GUID once
    /// per run ([`Instance::new`] does both for every instance, which under Miri costs seconds).
    #[cfg(feature = "conformance")]
    pub(crate) fn for_kit(logger: Logger, guid: String) -> Self {
        let time_vr = M::INFO
            .variables
            .iter()
            .find(|v| v.causality == Causality::Independent)
            .map(|v| v.vr);
        Instance {
            logger,
            guid,
            resource_dir: None,
            core: Core::fresh(&M::INFO),
            states: SavedStates::new(),
            time_vr,
            api: Api::Fmi2,
        }
    }

    /// The logger (for the FFI layer's own messages).
    pub fn logger(&self) -> &Logger {
        &self.logger
    }

    /// The current machine state.
    pub fn state(&self) -> State {
        self.core.state
    }

    /// The model (for tests and inspection).
    pub fn model(&self) -> &M {
        &self.core.model
    }

    /// The value store (for tests and inspection).
    pub fn values(&self) -> &Values {
        &self.core.values
    }

    /// Runs `f` if `func` is legal in the current state, then logs a failure and moves to the error
    /// state when the result says so. Every public FMI operation goes through here.
    pub fn call(&mut self, func: Func, f: impl FnOnce(&mut Self) -> Outcome) -> fmi2Status {
        if !func.mask_in(self.api).allows(self.core.state) {
            if self.core.state == State::Fatal {
                return fmi2Status::fmi2Fatal;
            }
            let msg = format!(
                "{}: illegal call in state {}",
                func.name_in(self.api),
                self.core.state.name()
            );
            self.logger
                .log(fmi2Status::fmi2Error, Category::StatusError, &msg);
            self.core.state = State::Error;
            return fmi2Status::fmi2Error;
        }
        match f(self) {
            Ok(s) => s,
            Err(fault) => self.fail(func.name_in(self.api), fault),
        }
    }

    /// Logs a fault and applies its state transition.
    pub fn fail(&mut self, func: &str, fault: Fault) -> fmi2Status {
        let msg = format!("{func}: {}", fault.message);
        self.logger
            .log(fault.status, Category::for_status(fault.status), &msg);
        match fault.status {
            fmi2Status::fmi2Error => self.core.state = State::Error,
            fmi2Status::fmi2Fatal => self.core.state = State::Fatal,
            _ => {}
        }
        fault.status
    }

    fn ensure_initialized(&mut self) -> Result<(), Fault> {
        if self.core.dirty {
            let ctx = context(&self.core.setup, &self.resource_dir, &self.logger);
            self.core.model.initialize(&mut self.core.values, &ctx)?;
            self.core.dirty = false;
        }
        Ok(())
    }

    // ---------------------------------------------------------------- lifecycle

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> fmi2Status {
        self.call(Func::SetupExperiment, |s| {
            if !start.is_finite() {
                return Err(Fault::error(format!(
                    "startTime {} is not finite",
                    Short(start)
                )));
            }
            if let Some(tol) = tolerance
                && !(tol.is_finite() && tol > 0.0)
            {
                return Err(Fault::error(format!(
                    "tolerance {} must be positive and finite",
                    Short(tol)
                )));
            }
            if let Some(stop) = stop
                && !(stop.is_finite() && stop >= start)
            {
                return Err(Fault::error(format!(
                    "stopTime {} must be finite and not before startTime {}",
                    Short(stop),
                    Short(start)
                )));
            }
            s.core.setup = Setup {
                tolerance,
                start_time: start,
                stop_time: stop,
            };
            s.core.clock = Clock::at(start);
            s.core.last_successful_time = start;
            s.core.dirty = true;
            Ok(fmi2Status::fmi2OK)
        })
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> fmi2Status {
        self.call(Func::EnterInitializationMode, |s| {
            s.core.state = State::InitializationMode;
            s.core.dirty = true;
            Ok(fmi2Status::fmi2OK)
        })
    }

    /// `fmi2ExitInitializationMode`: the model computes its initial state from the final parameters.
    pub fn exit_initialization_mode(&mut self) -> fmi2Status {
        self.call(Func::ExitInitializationMode, |s| {
            s.ensure_initialized()?;
            s.core.clock = Clock::at(s.core.setup.start_time);
            s.write_time();
            s.core.state = State::StepComplete;
            Ok(fmi2Status::fmi2OK)
        })
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> fmi2Status {
        self.call(Func::Terminate, |s| {
            s.core.state = State::Terminated;
            Ok(fmi2Status::fmi2OK)
        })
    }

    /// `fmi2Reset`: back to the state right after `fmi2Instantiate`, also from *error*.
    pub fn reset(&mut self) -> fmi2Status {
        self.call(Func::Reset, |s| {
            s.core = Core::fresh(&M::INFO);
            Ok(fmi2Status::fmi2OK)
        })
    }

    /// `fmi2SetDebugLogging`.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> fmi2Status {
        self.call(Func::SetDebugLogging, |s| {
            if categories.is_empty() {
                s.logger.set_all(on);
                return Ok(fmi2Status::fmi2OK);
            }
            for name in categories {
                if *name == "logAll" {
                    s.logger.set_all(on);
                } else if let Some(c) = Category::from_name(name) {
                    s.logger.set(c, on);
                } else {
                    return Err(Fault::error(format!("unknown log category {name:?}")));
                }
            }
            Ok(fmi2Status::fmi2OK)
        })
    }

    // ---------------------------------------------------------------- values

    fn lookup(&self, base: BaseType, vr: u32) -> Result<&'static Variable, Fault> {
        M::INFO
            .variable(base, vr)
            .ok_or_else(|| Fault::error(format!("unknown value reference {vr} for type {base:?}")))
    }

    fn may_set(&self, v: &Variable) -> Result<(), Fault> {
        let st = self.core.state;
        let ok = match (v.causality, st) {
            (Causality::Independent, _) => false,
            // Inputs set before initialization are accepted as start values (fmusim and FMUChecker
            // do this although FMI 2.0.1 forbids it).
            (
                Causality::Input,
                State::Instantiated | State::InitializationMode | State::StepComplete,
            ) => true,
            (Causality::Parameter, State::Instantiated | State::InitializationMode) => {
                v.variability != Variability::Constant
                    && matches!(v.initial.unwrap_or(Initial::Exact), Initial::Exact)
            }
            (Causality::Parameter, State::StepComplete) => v.variability == Variability::Tunable,
            _ => false,
        };
        if ok {
            Ok(())
        } else {
            Err(Fault::error(format!(
                "variable {} ({}, {}) cannot be set in state {}",
                v.name,
                v.causality.as_str(),
                v.variability.as_str(),
                st.name()
            )))
        }
    }

    fn check_range(v: &Variable, x: f64) -> Result<(), Fault> {
        if v.min.is_some_and(|m| x < m) || v.max.is_some_and(|m| x > m) {
            return Err(Fault::discard(format!(
                "value {} for {} is outside [{}, {}]; not applied",
                Short(x),
                v.name,
                v.min.map_or("-inf".to_string(), |m| Short(m).to_string()),
                v.max.map_or("inf".to_string(), |m| Short(m).to_string())
            )));
        }
        Ok(())
    }

    fn before_get(&mut self) -> Result<(), Fault> {
        match self.core.state {
            State::InitializationMode => self.ensure_initialized()?,
            State::StepComplete if self.core.inputs_changed => {
                self.core.model.update_outputs(&mut self.core.values)?;
                self.core.inputs_changed = false;
            }
            _ => {}
        }
        Ok(())
    }

    /// `fmi2GetReal`.
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> fmi2Status {
        self.call(Func::Get, |s| {
            s.before_get()?;
            for (vr, o) in vrs.iter().zip(out.iter_mut()) {
                *o = *s.core.values.reals.get(*vr as usize).ok_or_else(|| {
                    Fault::error(format!("unknown value reference {vr} for type Real"))
                })?;
            }
            Ok(fmi2Status::fmi2OK)
        })
    }

    /// `fmi2GetInteger` (also enumerations).
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> fmi2Status {
        self.call(Func::Get, |s| {
            s.before_get()?;
            for (vr, o) in vrs.iter().zip(out.iter_mut()) {
                *o = *s.core.values.integers.get(*vr as usize).ok_or_else(|| {
                    Fault::error(format!("unknown value reference {vr} for type Integer"))
                })?;
            }
            Ok(fmi2Status::fmi2OK)
        })
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> fmi2Status {
        self.get_booleans(vrs, |i, b| out[i] = b)
    }

    /// `fmi2GetBoolean` (or `fmi3GetBoolean`) into the C representation (0 or 1), without an
    /// intermediate buffer.
    pub fn get_boolean_c<B: From<bool>>(&mut self, vrs: &[u32], out: &mut [B]) -> fmi2Status {
        self.get_booleans(vrs, |i, b| out[i] = B::from(b))
    }

    fn get_booleans(&mut self, vrs: &[u32], mut put: impl FnMut(usize, bool)) -> fmi2Status {
        self.call(Func::Get, |s| {
            s.before_get()?;
            for (i, vr) in vrs.iter().enumerate() {
                put(
                    i,
                    *s.core.values.booleans.get(*vr as usize).ok_or_else(|| {
                        Fault::error(format!("unknown value reference {vr} for type Boolean"))
                    })?,
                );
            }
            Ok(fmi2Status::fmi2OK)
        })
    }

    /// `fmi2GetString`: these models declare no String variables, so any reference is unknown.
    pub fn get_string(&mut self, vrs: &[u32]) -> fmi2Status {
        self.call(Func::Get, |_| match vrs.first() {
            None => Ok(fmi2Status::fmi2OK),
            Some(vr) => Err(Fault::error(format!(
                "unknown value reference {vr} for type String"
            ))),
        })
    }

    /// `fmi2SetString`: as [`Self::get_string`].
    pub fn set_string(&mut self, vrs: &[u32]) -> fmi2Status {
        self.call(Func::Set, |_| match vrs.first() {
            None => Ok(fmi2Status::fmi2OK),
            Some(vr) => Err(Fault::error(format!(
                "unknown value reference {vr} for type String"
            ))),
        })
    }

    /// `fmi2SetReal`. All values are checked before any is applied, so a rejected call changes nothing.
    pub fn set_real(&mut self, vrs: &[u32], vals: &[f64]) -> fmi2Status {
        self.call(Func::Set, |s| {
            for (vr, x) in vrs.iter().zip(vals) {
                let v = s.lookup(BaseType::Real, *vr)?;
                s.may_set(v)?;
                if !x.is_finite() {
                    return Err(Fault::error(format!(
                        "value {x} for {} is not finite",
                        v.name
                    )));
                }
                Self::check_range(v, *x)?;
            }
            for (vr, x) in vrs.iter().zip(vals) {
                s.core.values.reals[*vr as usize] = *x;
                // A new input value starts a new polynomial: its derivatives from before no longer
                // describe it (FMI 2.0 leaves this open; fmi2SetRealInputDerivatives after
                // fmi2SetReal, the usual order, is unaffected).
                s.core.values.clear_input_derivatives(*vr);
            }
            s.core.dirty |= !vrs.is_empty();
            s.core.inputs_changed |= !vrs.is_empty();
            Ok(fmi2Status::fmi2OK)
        })
    }

    /// `fmi2SetRealInputDerivatives`: the `orders[k]`-th time derivative of the continuous Real
    /// input `vrs[k]` at the current communication point, for the next `fmi2DoStep`. Every entry is
    /// checked (a continuous Real input, order in `1..=max_input_derivative_order`, a finite value)
    /// before any is applied. An FMU with `max_input_derivative_order = 0` refuses every call.
    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        vals: &[f64],
    ) -> fmi2Status {
        self.call(Func::SetRealInputDerivatives, |s| {
            let max = M::INFO.max_input_derivative_order;
            if max == 0 {
                return Err(Fault::error(
                    "fmi2SetRealInputDerivatives is not supported by this FMU (canInterpolateInputs = false)",
                ));
            }
            for ((vr, order), x) in vrs.iter().zip(orders).zip(vals) {
                let v = s.lookup(BaseType::Real, *vr)?;
                if v.causality != Causality::Input || v.variability != Variability::Continuous {
                    return Err(Fault::error(format!(
                        "variable {} ({}, {}) is not a continuous Real input: it has no input derivatives",
                        v.name,
                        v.causality.as_str(),
                        v.variability.as_str()
                    )));
                }
                if *order < 1 || *order > i32::from(max) {
                    return Err(Fault::error(format!(
                        "derivative order {order} for {} is outside 1..={max}",
                        v.name
                    )));
                }
                if !x.is_finite() {
                    return Err(Fault::error(format!(
                        "derivative of order {order} for {} is {x}, not finite",
                        v.name
                    )));
                }
            }
            for ((vr, order), x) in vrs.iter().zip(orders).zip(vals) {
                s.core
                    .values
                    .set_input_derivative(*vr, *order as usize, *x);
            }
            Ok(fmi2Status::fmi2OK)
        })
    }

    /// `fmi2SetInteger` (also enumerations, which must name a declared item).
    pub fn set_integer(&mut self, vrs: &[u32], vals: &[i32]) -> fmi2Status {
        self.call(Func::Set, |s| {
            for (vr, x) in vrs.iter().zip(vals) {
                let v = s.lookup(BaseType::Integer, *vr)?;
                s.may_set(v)?;
                if let VarType::Enumeration(t) = v.ty {
                    let n = M::INFO
                        .enum_types
                        .iter()
                        .find(|e| e.name == t)
                        .map_or(0, |e| e.items.len());
                    if *x < 1 || *x as usize > n {
                        return Err(Fault::error(format!(
                            "{x} is not an item of enumeration {t} (1..={n}) for {}",
                            v.name
                        )));
                    }
                }
                Self::check_range(v, f64::from(*x))?;
            }
            for (vr, x) in vrs.iter().zip(vals) {
                s.core.values.integers[*vr as usize] = *x;
            }
            s.core.dirty |= !vrs.is_empty();
            s.core.inputs_changed |= !vrs.is_empty();
            Ok(fmi2Status::fmi2OK)
        })
    }

    /// `fmi2SetBoolean`. As every setter, it checks all values before it applies any.
    pub fn set_boolean(&mut self, vrs: &[u32], vals: &[bool]) -> fmi2Status {
        self.set_booleans(vrs, |i| vals[i])
    }

    /// `fmi2SetBoolean` from the C representation (any non-zero value is true), however many
    /// values there are: one check pass over all of them, then one apply pass.
    pub fn set_boolean_c<B: Copy + Default + PartialEq>(
        &mut self,
        vrs: &[u32],
        vals: &[B],
    ) -> fmi2Status {
        self.set_booleans(vrs, |i| vals[i] != B::default())
    }

    fn set_booleans(&mut self, vrs: &[u32], value: impl Fn(usize) -> bool) -> fmi2Status {
        self.call(Func::Set, |s| {
            for vr in vrs {
                let v = s.lookup(BaseType::Boolean, *vr)?;
                s.may_set(v)?;
            }
            for (i, vr) in vrs.iter().enumerate() {
                s.core.values.booleans[*vr as usize] = value(i);
            }
            s.core.dirty |= !vrs.is_empty();
            s.core.inputs_changed |= !vrs.is_empty();
            Ok(fmi2Status::fmi2OK)
        })
    }

    // ---------------------------------------------------------------- stepping

    fn write_time(&mut self) {
        if let Some(vr) = self.time_vr {
            self.core.values.reals[vr as usize] = self.core.clock.now();
        }
    }

    /// The current communication point.
    pub fn time(&self) -> f64 {
        self.core.clock.now()
    }

    /// `fmi2DoStep`: advances from `tc` to `tc + h` with the inputs held.
    pub fn do_step(&mut self, tc: f64, h: f64) -> fmi2Status {
        self.call(Func::DoStep, |s| {
            if !(h.is_finite() && h > 0.0) {
                return Err(Fault::error(format!(
                    "communicationStepSize {} must be positive and finite",
                    Short(h)
                )));
            }
            let now = s.core.clock.now();
            // Judged against the longer of this step and the one before: a short step after
            // long ones (a remainder to the stop time) comes from a time added up over those.
            let span = h.max(s.core.clock.h);
            if !tc.is_finite() || !same_point(tc, now, span) {
                return Err(Fault::error(format!(
                    "currentCommunicationPoint {} does not match the FMU time {}",
                    Short(tc),
                    Short(now)
                )));
            }
            // The clock stays `anchor + n h`, so that masters that add up their steps and masters
            // that compute `t0 + n h` give the FMU the same times (results equal bit for bit);
            // only a master whose sum has drifted a quarter step away (at epoch-scale times) is
            // followed, before its drift could reach the half step the check allows.
            let now = if (tc - now).abs() > 0.25 * span {
                s.core.clock = Clock::at(tc);
                tc
            } else {
                now
            };
            if now + h == now {
                return Err(Fault::error(format!(
                    "communicationStepSize {} is below the time resolution at t = {}: the step \
                     would not advance time",
                    Short(h),
                    Short(now)
                )));
            }
            // The master's own end of the step: a remainder step ends exactly at the stop time in
            // its arithmetic, whatever the FMU's clock says.
            if let Some(stop) = s.core.setup.stop_time
                && tc + h > stop
                && !same_point(tc + h, stop, span)
            {
                return Err(Fault::error(format!(
                    "step to {} would pass the stop time {}",
                    Short(tc + h),
                    Short(stop)
                )));
            }
            let ctx = context(&s.core.setup, &s.resource_dir, &s.logger);
            let result = s.core.model.do_step(&mut s.core.values, now, h, &ctx);
            s.core.inputs_changed = false;
            match result {
                Ok(()) => {
                    s.core.clock.advance(h);
                    s.core.last_successful_time = s.core.clock.now();
                    s.write_time();
                    Ok(fmi2Status::fmi2OK)
                }
                Err(e) => {
                    let fault = Fault::from(e);
                    if fault.status == fmi2Status::fmi2Discard {
                        s.core.state = State::StepFailed;
                        s.core.terminated = true;
                        s.core.last_successful_time = now;
                    }
                    Err(fault)
                }
            }
        })
    }

    /// What FMI 3.0's `fmi3DoStep` reports beside its status: the last successful time and
    /// whether the simulation must end (both as after the last step, in any state).
    pub fn step_report(&self) -> (f64, bool) {
        (self.core.last_successful_time, self.core.terminated)
    }

    /// `fmi2GetRealStatus`.
    pub fn last_successful_time(&mut self) -> Result<f64, fmi2Status> {
        let mut t = 0.0;
        let st = self.call(Func::GetStatus, |s| {
            t = s.core.last_successful_time;
            Ok(fmi2Status::fmi2OK)
        });
        if st == fmi2Status::fmi2OK {
            Ok(t)
        } else {
            Err(st)
        }
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`.
    pub fn terminated(&mut self) -> Result<bool, fmi2Status> {
        let mut t = false;
        let st = self.call(Func::GetStatus, |s| {
            t = s.core.terminated;
            Ok(fmi2Status::fmi2OK)
        });
        if st == fmi2Status::fmi2OK {
            Ok(t)
        } else {
            Err(st)
        }
    }

    /// A status kind that this synchronous FMU cannot report: `fmi2Discard` with a reason.
    pub fn status_not_available(&mut self, what: &str) -> fmi2Status {
        self.call(Func::GetStatus, |_| {
            Err(Fault::discard(format!("status {what} is not available")))
        })
    }

    /// A capability the FMU does not declare: `fmi2Error` with a reason.
    pub fn unsupported(&mut self, func: Func, what: &str) -> fmi2Status {
        self.call(func, |_| {
            Err(Fault::error(format!("{what} is not supported by this FMU")))
        })
    }

    // ---------------------------------------------------------------- FMU state

    /// A copy of everything needed to continue from here.
    pub fn snapshot(&mut self) -> Result<Core<M>, fmi2Status> {
        let mut out = None;
        let st = self.call(Func::GetFmuState, |s| {
            out = Some(s.core.clone());
            Ok(fmi2Status::fmi2OK)
        });
        out.ok_or(st)
    }

    /// Restores a copy made by [`Self::snapshot`] (or deserialized).
    pub fn restore(&mut self, core: &Core<M>) -> fmi2Status {
        self.call(Func::SetFmuState, |s| {
            s.core = core.clone();
            Ok(fmi2Status::fmi2OK)
        })
    }

    /// The FMU states this instance holds for the host.
    pub fn saved_states(&self) -> &SavedStates<M> {
        &self.states
    }

    /// `fmi2GetFMUstate`: a new state if `slot` is NULL, else overwrites the state `slot` names
    /// (which must be one of this instance's).
    pub fn get_fmu_state(&mut self, slot: fmi2FMUstate) -> Result<fmi2FMUstate, fmi2Status> {
        let mut handle = slot;
        let st = self.call(Func::GetFmuState, |s| {
            if slot.is_null() {
                handle = s.states.insert(s.core.clone());
            } else {
                let existing = s
                    .states
                    .get_mut(slot)
                    .ok_or_else(|| not_ours("*FMUstate"))?;
                existing.clone_from(&s.core);
            }
            Ok(fmi2Status::fmi2OK)
        });
        if st == fmi2Status::fmi2OK {
            Ok(handle)
        } else {
            Err(st)
        }
    }

    /// `fmi2SetFMUstate`.
    pub fn set_fmu_state(&mut self, handle: fmi2FMUstate) -> fmi2Status {
        self.call(Func::SetFmuState, |s| {
            let saved = s.states.get(handle).ok_or_else(|| not_ours("FMUstate"))?;
            s.core.clone_from(saved);
            Ok(fmi2Status::fmi2OK)
        })
    }

    /// `fmi2FreeFMUstate` of a non-NULL handle.
    pub fn free_fmu_state(&mut self, handle: fmi2FMUstate) -> fmi2Status {
        self.call(Func::FreeFmuState, |s| {
            s.states
                .remove(handle)
                .ok_or_else(|| not_ours("*FMUstate"))?;
            Ok(fmi2Status::fmi2OK)
        })
    }

    /// `fmi2SerializedFMUstateSize`.
    pub fn serialized_fmu_state_size(&mut self, handle: fmi2FMUstate) -> Result<usize, fmi2Status> {
        let mut size = 0;
        let st = self.call(Func::SerializedFmuStateSize, |s| {
            let saved = s.states.get(handle).ok_or_else(|| not_ours("FMUstate"))?;
            size = crate::snapshot::serialize(saved, &s.guid).len();
            Ok(fmi2Status::fmi2OK)
        });
        if st == fmi2Status::fmi2OK {
            Ok(size)
        } else {
            Err(st)
        }
    }

    /// `fmi2SerializeFMUstate` into a buffer of exactly the serialized size.
    pub fn serialize_fmu_state(&mut self, handle: fmi2FMUstate, out: &mut [u8]) -> fmi2Status {
        self.call(Func::SerializeFmuState, |s| {
            let saved = s.states.get(handle).ok_or_else(|| not_ours("FMUstate"))?;
            let bytes = crate::snapshot::serialize(saved, &s.guid);
            if out.len() != bytes.len() {
                return Err(Fault::error(format!(
                    "buffer has {} bytes, the state needs {} (ask fmi2SerializedFMUstateSize)",
                    out.len(),
                    bytes.len()
                )));
            }
            out.copy_from_slice(&bytes);
            Ok(fmi2Status::fmi2OK)
        })
    }

    /// `fmi2DeSerializeFMUstate`: validates the buffer completely, then registers a new state.
    pub fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<fmi2FMUstate, fmi2Status> {
        let mut handle: fmi2FMUstate = std::ptr::null_mut();
        let st = self.call(Func::DeSerializeFmuState, |s| {
            let core = crate::snapshot::deserialize::<M>(bytes, &s.guid)?;
            handle = s.states.insert(core);
            Ok(fmi2Status::fmi2OK)
        });
        if st == fmi2Status::fmi2OK {
            Ok(handle)
        } else {
            Err(st)
        }
    }
}
