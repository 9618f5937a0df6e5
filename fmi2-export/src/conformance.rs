//! The conformance kit: the FMI 2.0 abuse matrix as a library, run against any [`CoSimModel`]
//! through its C-ABI shims, in process, with one call from a model crate's test:
//!
//! ```ignore
//! #[test]
//! fn conformance() {
//!     fmi2_export::conformance::run::<my_crate::MyModel>();
//! }
//! ```
//!
//! (with `fmi2-export = { workspace = true, features = ["conformance"] }` as a dev-dependency).
//! [`run`] derives what it needs from the model's [`ModelInfo`] ([`Config::derive`]);
//! [`run_with`] takes a [`Config`] for what the table cannot say, e.g. how to make a step discard.
//!
//! Every case asserts three things: the returned status, the logged reason (text and category;
//! instances are built with a Rust log sink and handed to the shims as the `fmi2Component` that
//! `fmi2Instantiate` returns), and that the instance is afterwards usable, or usable again after
//! `fmi2Reset`. The allowed-call table is transcribed from the standard's state machine, not taken
//! from `machine.rs`, so the implementation is checked against the specification. A failing case
//! panics with its name; [`run_with`] returns the number of cases of each section.
//!
//! Sections: every function in every reachable state; NULL component; `fmi2Instantiate`
//! arguments; NULL arrays and slots; value rules; more than 64 Booleans in one call; DoStep
//! arguments; bad serialized states; FMU-state ownership (foreign, stale, freed and random
//! handles); FMU states freed with the instance (an allocation counter); logging switches; Reset
//! after Error; two instances on two threads.

use crate::ffi::Unsupported;
use crate::ffi::host::{CLog, Callbacks, Component};
use crate::fmi2_sys::*;
use crate::machine::State;
use crate::{
    BaseType, Causality, CoSimModel, Context, Experiment, Initial, Instance, Logger, ModelError,
    ModelInfo, StateError, StateReader, StateWriter, UnitDecl, Values, VarType, Variability,
    Variable,
};
use std::ffi::{CStr, CString, c_int};
use std::ptr::null_mut;
use std::sync::{Arc, Mutex};

const OK: c_int = fmi2Status::fmi2OK as c_int;
const DISCARD: c_int = fmi2Status::fmi2Discard as c_int;
const ERROR: c_int = fmi2Status::fmi2Error as c_int;
/// A value reference no model here declares.
const UNKNOWN_VR: u32 = 9999;

// ------------------------------------------------------------------------------------------ config

/// What the kit needs to know about a model. [`Config::derive`] fills it from the table; a model's
/// test may then change fields before calling [`run_with`].
pub struct Config<M: CoSimModel> {
    /// Name used in case labels.
    pub label: &'static str,
    /// Communication step used throughout (default: the default experiment's step size). Every
    /// instance is set up with stop time `10 * h`.
    pub h: f64,
    /// A Real input.
    pub input: u32,
    /// A Real output.
    pub output: u32,
    /// The independent variable, if the model declares one.
    pub time: Option<u32>,
    /// A fixed Real parameter and a legal value different from its start value.
    pub fixed: Option<(u32, f64)>,
    /// A fixed Integer parameter (preferably an enumeration) and a legal value.
    pub integer: Option<(u32, i32)>,
    /// A Boolean that may be set in stepComplete (a tunable parameter or an input).
    pub boolean: Option<u32>,
    /// A Boolean that may be set in instantiated, for the more-than-64-values checks.
    pub boolean_parameter: Option<u32>,
    /// Real parameters with values outside their declared min/max.
    pub out_of_range: Vec<(u32, f64)>,
    /// From stepComplete at time `h`, prepares the instance so that the next `fmi2DoStep` returns
    /// fmi2Discard (stepFailed); `None` if the model never discards a step.
    pub discard: Option<fn(&Component<M>)>,
    /// How many FMU states the leak check takes without freeing them.
    pub leaked_states: usize,
    /// `M::INFO.guid()`, computed once (it hashes the whole table).
    guid: String,
}

fn find(info: &ModelInfo, pred: impl Fn(&Variable) -> bool) -> Option<&'static Variable> {
    info.variables.iter().find(|v| pred(v))
}

fn settable_before_init(v: &Variable) -> bool {
    match v.causality {
        Causality::Input => true,
        Causality::Parameter => {
            v.variability != Variability::Constant
                && matches!(v.initial.unwrap_or(Initial::Exact), Initial::Exact)
        }
        _ => false,
    }
}

fn fixed_parameter(v: &Variable) -> bool {
    v.causality == Causality::Parameter
        && v.variability == Variability::Fixed
        && settable_before_init(v)
}

fn enum_items(info: &ModelInfo, v: &Variable) -> Option<usize> {
    match v.ty {
        VarType::Enumeration(t) => info
            .enum_types
            .iter()
            .find(|e| e.name == t)
            .map(|e| e.items.len()),
        _ => None,
    }
}

impl<M: CoSimModel> Config<M> {
    /// Everything the table says. Panics if the model has no Real input or no Real output.
    pub fn derive() -> Self {
        let info = &M::INFO;
        let real = |v: &Variable| v.ty.base() == BaseType::Real;
        let input = find(info, |v| real(v) && v.causality == Causality::Input)
            .expect("the conformance kit needs a Real input")
            .vr;
        let output = find(info, |v| real(v) && v.causality == Causality::Output)
            .expect("the conformance kit needs a Real output")
            .vr;
        let time = find(info, |v| v.causality == Causality::Independent).map(|v| v.vr);
        // A fixed Real parameter with both bounds: half-way between its start value and max.
        let fixed = find(info, |v| {
            real(v) && fixed_parameter(v) && v.min.is_some() && v.max.is_some()
        })
        .and_then(|v| {
            let start = v.start.unwrap_or(0.0);
            let x = 0.5 * (start + v.max.unwrap_or(start));
            (x != start).then_some((v.vr, x))
        });
        let integer = find(info, |v| {
            v.ty.base() == BaseType::Integer && fixed_parameter(v) && enum_items(info, v).is_some()
        })
        .or_else(|| {
            find(info, |v| {
                v.ty.base() == BaseType::Integer && fixed_parameter(v)
            })
        })
        .map(|v| {
            let start = v.start.unwrap_or(0.0) as i32;
            let legal = match enum_items(info, v) {
                Some(n) if n >= 2 => {
                    if start == 1 {
                        2
                    } else {
                        1
                    }
                }
                _ => start,
            };
            (v.vr, legal)
        });
        let boolean = find(info, |v| {
            v.ty.base() == BaseType::Boolean
                && (v.causality == Causality::Input
                    || (v.causality == Causality::Parameter
                        && v.variability == Variability::Tunable))
        })
        .map(|v| v.vr);
        let boolean_parameter = find(info, |v| {
            v.ty.base() == BaseType::Boolean && settable_before_init(v)
        })
        .map(|v| v.vr);
        let mut out_of_range = Vec::new();
        for v in info.variables {
            if !(real(v) && v.causality == Causality::Parameter && settable_before_init(v)) {
                continue;
            }
            if let Some(min) = v.min {
                out_of_range.push((v.vr, min - 1.0 - min.abs()));
            }
            if let Some(max) = v.max {
                out_of_range.push((v.vr, max + 1.0 + max.abs()));
            }
        }
        Config {
            label: info.model_name,
            h: info.default_experiment.step_size,
            input,
            output,
            time,
            fixed,
            integer,
            boolean,
            boolean_parameter,
            out_of_range,
            discard: None,
            leaked_states: if cfg!(miri) { 100 } else { 10_000 },
            guid: {
                // Once per run; every instance of the kit then skips both (`Instance::for_kit`),
                // except those of the `fmi2Instantiate` section, which go the host's way.
                info.check().expect("the model's table is inconsistent");
                info.guid()
            },
        }
    }

    fn stop(&self) -> f64 {
        10.0 * self.h
    }
}

impl<M: CoSimModel> Clone for Config<M> {
    fn clone(&self) -> Self {
        Config {
            out_of_range: self.out_of_range.clone(),
            guid: self.guid.clone(),
            ..*self
        }
    }
}

// ------------------------------------------------------------------------------------------ probe

/// One logged message.
#[derive(Debug, Clone)]
struct Entry {
    status: fmi2Status,
    category: String,
    message: String,
}

type Log = Arc<Mutex<Vec<Entry>>>;

/// One instance, created as fmi2Instantiate creates it but with a Rust log sink.
struct Probe<'a, M: CoSimModel> {
    c: Component<M>,
    log: Log,
    cfg: &'a Config<M>,
}

impl<'a, M: CoSimModel> Probe<'a, M> {
    fn new(cfg: &'a Config<M>) -> Self {
        let log: Log = Arc::default();
        let sink = log.clone();
        let logger = Logger::with_sink(
            "conformance",
            Box::new(move |status, category, message| {
                sink.lock().unwrap().push(Entry {
                    status,
                    category: category.into(),
                    message: message.into(),
                })
            }),
        );
        let inst = Instance::<M>::for_kit(logger, cfg.guid.clone());
        Probe {
            c: Component::from_instance(inst),
            log,
            cfg,
        }
    }

    fn state(&self) -> State {
        self.c.state()
    }

    fn time(&self) -> f64 {
        self.c.time()
    }

    fn take_log(&self) -> Vec<Entry> {
        std::mem::take(&mut *self.log.lock().unwrap())
    }

    fn setup(&self) -> c_int {
        self.c.setup_experiment(None, 0.0, Some(self.cfg.stop()))
    }
    fn enter(&self) -> c_int {
        self.c.enter_initialization_mode()
    }
    fn exit(&self) -> c_int {
        self.c.exit_initialization_mode()
    }
    fn terminate(&self) -> c_int {
        self.c.terminate()
    }
    fn reset(&self) -> c_int {
        self.c.reset()
    }
    fn step(&self, t: f64, h: f64) -> c_int {
        self.c.do_step(t, h)
    }
    fn set_real(&self, vr: u32, x: f64) -> c_int {
        self.c.set_real(Some(&[vr]), 1, Some(&[x]))
    }
    fn get_real(&self, vr: u32) -> (c_int, f64) {
        let mut x = [f64::NAN];
        let s = self.c.get_real(Some(&[vr]), 1, Some(&mut x));
        (s, x[0])
    }
    fn get_boolean(&self, vr: u32) -> (c_int, i32) {
        let mut x = [-1];
        let s = self.c.get_boolean(Some(&[vr]), 1, Some(&mut x));
        (s, x[0])
    }
    fn init(&self) {
        assert_eq!(self.setup(), OK);
        assert_eq!(self.enter(), OK);
        assert_eq!(self.exit(), OK);
    }

    /// A new FMU state of this instance.
    fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(self.c.get_fmu_state(Some(&mut s)), OK);
        assert!(!s.is_null());
        s
    }

    /// A new FMU state of this instance, deserialized from `bytes`.
    fn adopt(&self, bytes: &[u8]) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(
            self.c
                .deserialize_fmu_state(Some(bytes), bytes.len(), Some(&mut s)),
            OK
        );
        assert!(!s.is_null());
        s
    }

    fn free_state(&self, mut s: fmi2FMUstate) {
        assert_eq!(self.c.free_fmu_state(Some(&mut s)), OK);
        assert!(s.is_null());
    }

    fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut n = 0usize;
        assert_eq!(self.c.serialized_fmu_state_size(s, Some(&mut n)), OK);
        let mut buf = vec![0u8; n];
        assert_eq!(self.c.serialize_fmu_state(s, Some(&mut buf), n), OK);
        buf
    }

    /// Drives a fresh instance into `state`; false if the model cannot get there.
    fn drive(&self, state: State) -> bool {
        match state {
            State::Instantiated => {}
            State::InitializationMode => {
                assert_eq!(self.setup(), OK);
                assert_eq!(self.enter(), OK);
            }
            State::StepComplete | State::StepFailed | State::Terminated => {
                self.init();
                assert_eq!(self.set_real(self.cfg.input, 0.5), OK);
                assert_eq!(self.step(0.0, self.cfg.h), OK);
                if state == State::StepFailed {
                    let Some(discard) = self.cfg.discard else {
                        return false;
                    };
                    discard(&self.c);
                    assert_eq!(self.step(self.cfg.h, self.cfg.h), DISCARD);
                }
                if state == State::Terminated {
                    assert_eq!(self.terminate(), OK);
                }
            }
            State::Error => assert_eq!(self.exit(), ERROR),
            State::Fatal => return false,
        }
        assert_eq!(self.state(), state);
        self.take_log();
        true
    }

    /// The instance comes back with fmi2Reset and then runs normally.
    fn assert_usable(&self, case: &str) {
        assert_eq!(self.reset(), OK, "{case}: reset");
        assert_eq!(self.state(), State::Instantiated, "{case}: after reset");
        self.init();
        assert_eq!(self.step(0.0, self.cfg.h), OK, "{case}: step after reset");
        let (s, y) = self.get_real(self.cfg.output);
        assert!(s == OK && y.is_finite(), "{case}: output {y} after reset");
        self.take_log();
    }

    /// The call returned `status` and logged a message containing every fragment of `why` under
    /// the category that matches the status.
    fn assert_logged(&self, case: &str, got: c_int, status: fmi2Status, why: &[&str]) {
        assert_eq!(got, status as c_int, "{case}: status");
        let log = self.take_log();
        let category = match status {
            fmi2Status::fmi2Discard => "logStatusDiscard",
            _ => "logStatusError",
        };
        assert!(
            log.iter().any(|e| e.status == status
                && e.category == category
                && why.iter().all(|w| e.message.contains(w))),
            "{case}: no {category} message containing {why:?} in {log:?}"
        );
    }
}

/// The serialized state of a fresh instance after one step (stepComplete at time `h`).
fn donor_bytes<M: CoSimModel>(cfg: &Config<M>) -> Vec<u8> {
    let p = Probe::new(cfg);
    assert!(p.drive(State::StepComplete));
    let s = p.get_state();
    let bytes = p.serialize(s);
    p.free_state(s);
    bytes
}

// ------------------------------------------------------------------------------------------ foreign

/// A second, unrelated model: the source of "another FMU's" GUID, serialized state and state handle.
#[derive(Debug, Clone)]
struct Foreign {
    steps: u64,
}

const FOREIGN_VARIABLES: &[Variable] = &[
    Variable::time(0),
    Variable::real_input("u", 1, 0.0),
    Variable::real_output("y", 2),
];

impl CoSimModel for Foreign {
    const INFO: ModelInfo = ModelInfo {
        model_name: "ConformanceForeign",
        model_identifier: "ConformanceForeign",
        description: "Another FMU, for the conformance kit",
        author: "hydroarm",
        version: "0.1.0",
        default_experiment: Experiment {
            start_time: 0.0,
            stop_time: 1.0,
            step_size: 0.125,
            tolerance: None,
        },
        units: &[UnitDecl::si("s", [0, 0, 1, 0, 0, 0, 0, 0])],
        enum_types: &[],
        variables: FOREIGN_VARIABLES,
        max_input_derivative_order: 0,
    };

    fn new() -> Self {
        Foreign { steps: 0 }
    }

    fn initialize(&mut self, values: &mut Values, _: &Context<'_>) -> Result<(), ModelError> {
        self.steps = 0;
        values.set_real(2, 0.0);
        Ok(())
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        _: f64,
        _: f64,
        _: &Context<'_>,
    ) -> Result<(), ModelError> {
        self.steps += 1;
        values.set_real(2, values.real(1) * self.steps as f64);
        Ok(())
    }

    fn save_state(&self, w: &mut StateWriter) {
        w.u64(self.steps);
    }

    fn load_state(&mut self, r: &mut StateReader<'_>) -> Result<(), StateError> {
        self.steps = r.u64()?;
        Ok(())
    }
}

// ------------------------------------------------------------------------------------------ the table

/// What a call that the table allows must return.
#[derive(Debug, Clone, Copy)]
enum Expect {
    Ok,
    /// fmi2Discard with a reason containing this text.
    Discard(&'static str),
    /// fmi2Error with a reason containing this text (a capability we do not have, a variable rule).
    Error(&'static str),
}

/// A call on a probe; `bytes` is [`donor_bytes`].
type Call<M> = fn(&Probe<'_, M>, &[u8]) -> c_int;

/// One state-dependent entry point.
struct Api<M: CoSimModel> {
    name: &'static str,
    /// How the layer names the function in "illegal call" messages.
    reported: &'static str,
    /// Allowed states, from the standard's table (our FMUs never reach stepInProgress/stepCanceled).
    allowed: &'static [State],
    /// The result when allowed.
    when_allowed: fn(State) -> Expect,
    call: Call<M>,
}

use State::{Error as Err_, InitializationMode as Init, Instantiated as Inst};
use State::{StepComplete as Sc, StepFailed as Sf, Terminated as Term};

const ALL: &[State] = &[Inst, Init, Sc, Sf, Term, Err_];
const ONLY_INST: &[State] = &[Inst];
const GETX: &[State] = &[Init, Sc, Sf, Term, Err_];
const SETX: &[State] = &[Inst, Init, Sc];
const OUTPUT_DERIVATIVES: &[State] = &[Sc, Sf, Term, Err_];
const STATUS: &[State] = &[Sc, Sf, Term];

fn ok(_: State) -> Expect {
    Expect::Ok
}
fn not_supported(_: State) -> Expect {
    Expect::Error("is not supported")
}
fn not_available(_: State) -> Expect {
    Expect::Discard("is not available")
}
/// After initialization only inputs and tunable parameters may be set; `integer` is a fixed
/// parameter.
fn fixed_integer(s: State) -> Expect {
    match s {
        Sc => Expect::Error("cannot be set in state stepComplete"),
        _ => Expect::Ok,
    }
}

/// Converts a pass/fail check into a status for the table.
fn check(ok: bool) -> c_int {
    if ok { OK } else { -1 }
}

fn table<M: CoSimModel>() -> Vec<Api<M>> {
    vec![
        Api {
            name: "fmi2GetTypesPlatform",
            reported: "",
            allowed: ALL,
            when_allowed: ok,
            call: |_, _| check(crate::ffi::host::types_platform() == c"default"),
        },
        Api {
            name: "fmi2GetVersion",
            reported: "",
            allowed: ALL,
            when_allowed: ok,
            call: |_, _| check(crate::ffi::host::version() == c"2.0"),
        },
        Api {
            name: "fmi2SetDebugLogging",
            reported: "fmi2SetDebugLogging",
            allowed: ALL,
            when_allowed: ok,
            call: |p, _| {
                let cats = [Some(c"logStatusError"), Some(c"logEvents")];
                p.c.set_debug_logging(true, 2, Some(&cats))
            },
        },
        Api {
            name: "fmi2Reset",
            reported: "fmi2Reset",
            allowed: ALL,
            when_allowed: ok,
            call: |p, _| p.reset(),
        },
        Api {
            name: "fmi2SetupExperiment",
            reported: "fmi2SetupExperiment",
            allowed: ONLY_INST,
            when_allowed: ok,
            call: |p, _| p.c.setup_experiment(Some(1e-6), 0.0, Some(p.cfg.stop())),
        },
        Api {
            name: "fmi2EnterInitializationMode",
            reported: "fmi2EnterInitializationMode",
            allowed: ONLY_INST,
            when_allowed: ok,
            call: |p, _| p.enter(),
        },
        Api {
            name: "fmi2ExitInitializationMode",
            reported: "fmi2ExitInitializationMode",
            allowed: &[Init],
            when_allowed: ok,
            call: |p, _| p.exit(),
        },
        Api {
            name: "fmi2Terminate",
            reported: "fmi2Terminate",
            allowed: &[Sc, Sf],
            when_allowed: ok,
            call: |p, _| p.terminate(),
        },
        Api {
            name: "fmi2GetReal",
            reported: "fmi2Get",
            allowed: GETX,
            when_allowed: ok,
            call: |p, _| {
                let (s, x) = p.get_real(p.cfg.output);
                if s == OK && !x.is_finite() { -1 } else { s }
            },
        },
        Api {
            name: "fmi2GetInteger",
            reported: "fmi2Get",
            allowed: GETX,
            when_allowed: ok,
            call: |p, _| {
                let (vr, n) = p.cfg.integer.map_or((0, 0), |(vr, _)| (vr, 1));
                p.c.get_integer(Some(&[vr]), n, Some(&mut [0]))
            },
        },
        Api {
            name: "fmi2GetBoolean",
            reported: "fmi2Get",
            allowed: GETX,
            when_allowed: ok,
            call: |p, _| {
                let (vr, n) = p.cfg.boolean.map_or((0, 0), |vr| (vr, 1));
                p.c.get_boolean(Some(&[vr]), n, Some(&mut [0]))
            },
        },
        Api {
            name: "fmi2GetString",
            reported: "fmi2Get",
            allowed: GETX,
            when_allowed: ok,
            // nvr = 0 (no String variables), so no array is read.
            call: |p, _| p.c.get_string(None, 0, None),
        },
        Api {
            name: "fmi2SetReal",
            reported: "fmi2Set",
            allowed: SETX,
            when_allowed: ok,
            call: |p, _| p.set_real(p.cfg.input, 0.25),
        },
        Api {
            name: "fmi2SetInteger",
            reported: "fmi2Set",
            allowed: SETX,
            // With no Integer parameter configured the call has nvr = 0 and is OK (see below).
            when_allowed: fixed_integer,
            call: |p, _| match p.cfg.integer {
                Some((vr, x)) => p.c.set_integer(Some(&[vr]), 1, Some(&[x])),
                None => p.c.set_integer(None, 0, None),
            },
        },
        Api {
            name: "fmi2SetBoolean",
            reported: "fmi2Set",
            allowed: SETX,
            when_allowed: ok,
            call: |p, _| {
                let (vr, n) = p.cfg.boolean.map_or((0, 0), |vr| (vr, 1));
                let start = start_value::<M>(BaseType::Boolean, vr) as i32;
                p.c.set_boolean(Some(&[vr]), n, Some(&[start]))
            },
        },
        Api {
            name: "fmi2SetString",
            reported: "fmi2Set",
            allowed: SETX,
            when_allowed: ok,
            call: |p, _| p.c.set_string(None, 0, None),
        },
        Api {
            name: "fmi2GetFMUstate",
            reported: "fmi2GetFMUstate",
            allowed: ALL,
            when_allowed: ok,
            call: |p, _| {
                let mut s: fmi2FMUstate = null_mut();
                let before = p.c.saved_state_count();
                let st = p.c.get_fmu_state(Some(&mut s));
                if st == OK {
                    if s.is_null() || p.c.saved_state_count() != before + 1 {
                        return -1;
                    }
                    p.free_state(s);
                }
                st
            },
        },
        Api {
            name: "fmi2SetFMUstate",
            reported: "fmi2SetFMUstate",
            allowed: ALL,
            when_allowed: ok,
            call: |p, bytes| {
                let s = p.adopt(bytes);
                let st = p.c.set_fmu_state(s);
                // The restored state is the donor's: stepComplete at time h.
                let restored = p.state() == Sc && p.time() == p.cfg.h;
                p.free_state(s);
                if st == OK && !restored { -1 } else { st }
            },
        },
        Api {
            name: "fmi2FreeFMUstate",
            reported: "fmi2FreeFMUstate",
            allowed: ALL,
            when_allowed: ok,
            call: |p, _| {
                let mut s = p.get_state();
                let before = p.c.saved_state_count();
                let st = p.c.free_fmu_state(Some(&mut s));
                if st == OK {
                    return check(s.is_null() && p.c.saved_state_count() + 1 == before);
                }
                st
            },
        },
        Api {
            name: "fmi2SerializedFMUstateSize",
            reported: "fmi2SerializedFMUstateSize",
            allowed: ALL,
            when_allowed: ok,
            call: |p, bytes| {
                let s = p.adopt(bytes);
                let mut n = 0usize;
                let st = p.c.serialized_fmu_state_size(s, Some(&mut n));
                p.free_state(s);
                if st == OK && n != bytes.len() { -1 } else { st }
            },
        },
        Api {
            name: "fmi2SerializeFMUstate",
            reported: "fmi2SerializeFMUstate",
            allowed: ALL,
            when_allowed: ok,
            call: |p, bytes| {
                let s = p.adopt(bytes);
                let mut buf = vec![0u8; bytes.len()];
                let st = p.c.serialize_fmu_state(s, Some(&mut buf), bytes.len());
                p.free_state(s);
                // Deserialize then serialize is the identity.
                if st == OK && buf != bytes { -1 } else { st }
            },
        },
        Api {
            name: "fmi2DeSerializeFMUstate",
            reported: "fmi2DeSerializeFMUstate",
            allowed: ALL,
            when_allowed: ok,
            call: |p, bytes| {
                let mut s: fmi2FMUstate = null_mut();
                let st =
                    p.c.deserialize_fmu_state(Some(bytes), bytes.len(), Some(&mut s));
                if st == OK {
                    p.free_state(s);
                }
                st
            },
        },
        Api {
            name: "fmi2GetDirectionalDerivative",
            reported: "fmi2GetDirectionalDerivative",
            allowed: GETX,
            when_allowed: not_supported,
            call: |p, _| p.c.unsupported(Unsupported::DirectionalDerivative),
        },
        Api {
            name: "fmi2SetRealInputDerivatives",
            reported: "fmi2SetRealInputDerivatives",
            allowed: SETX,
            when_allowed: not_supported,
            call: |p, _| p.c.unsupported(Unsupported::InputDerivatives),
        },
        Api {
            name: "fmi2GetRealOutputDerivatives",
            reported: "fmi2GetRealOutputDerivatives",
            allowed: OUTPUT_DERIVATIVES,
            when_allowed: not_supported,
            call: |p, _| p.c.unsupported(Unsupported::OutputDerivatives),
        },
        Api {
            name: "fmi2DoStep",
            reported: "fmi2DoStep",
            allowed: &[Sc],
            when_allowed: ok,
            call: |p, _| p.step(p.time(), p.cfg.h),
        },
        Api {
            name: "fmi2CancelStep",
            reported: "fmi2CancelStep",
            // Only in stepInProgress, which a synchronous FMU never enters.
            allowed: &[],
            when_allowed: ok,
            call: |p, _| p.c.unsupported(Unsupported::CancelStep),
        },
        Api {
            name: "fmi2GetStatus",
            reported: "fmi2GetStatus",
            allowed: STATUS,
            when_allowed: not_available,
            call: |p, _| p.c.get_status(FMI2_DO_STEP_STATUS, Some(&mut 0)),
        },
        Api {
            name: "fmi2GetRealStatus",
            reported: "fmi2GetStatus",
            allowed: STATUS,
            when_allowed: ok,
            call: |p, _| {
                let mut t = f64::NAN;
                let st = p.c.get_real_status(FMI2_LAST_SUCCESSFUL_TIME, Some(&mut t));
                if st == OK && t != p.cfg.h { -1 } else { st }
            },
        },
        Api {
            name: "fmi2GetIntegerStatus",
            reported: "fmi2GetStatus",
            allowed: STATUS,
            when_allowed: not_available,
            call: |p, _| p.c.get_integer_status(FMI2_DO_STEP_STATUS, Some(&mut 0)),
        },
        Api {
            name: "fmi2GetBooleanStatus",
            reported: "fmi2GetStatus",
            allowed: STATUS,
            when_allowed: ok,
            call: |p, _| {
                let mut v = -1;
                let st = p.c.get_boolean_status(FMI2_TERMINATED, Some(&mut v));
                // Only a discarded step sets fmi2Terminated.
                let expected = c_int::from(p.state() == Sf);
                if st == OK && v != expected { -1 } else { st }
            },
        },
        Api {
            name: "fmi2GetStringStatus",
            reported: "fmi2GetStatus",
            allowed: STATUS,
            when_allowed: not_available,
            call: |p, _| {
                p.c.get_string_status(FMI2_DO_STEP_STATUS, Some(&mut std::ptr::null()))
            },
        },
    ]
}

/// The start value of a variable of model `M`, as f64.
fn start_value<M: CoSimModel>(base: BaseType, vr: u32) -> f64 {
    M::INFO
        .variable(base, vr)
        .and_then(|v| v.start)
        .unwrap_or(0.0)
}

/// Every state-dependent function in every reachable state; returns the number of cases.
pub fn state_matrix<M: CoSimModel>(cfg: &Config<M>) -> usize {
    let apis = table::<M>();
    // 34 = these + fmi2Instantiate (a section of its own) + fmi2FreeInstance (here too).
    assert_eq!(apis.len(), 32);
    let bytes = donor_bytes(cfg);
    let mut cases = 0;
    let (mut illegal, mut legal) = (0, 0);
    for &state in ALL {
        for api in &apis {
            let p = Probe::new(cfg);
            if !p.drive(state) {
                continue;
            }
            let case = format!("{} {} in {}", cfg.label, api.name, state.name());
            let got = (api.call)(&p, &bytes);
            if api.allowed.contains(&state) {
                legal += 1;
                let expect = if api.name == "fmi2SetInteger" && cfg.integer.is_none() {
                    Expect::Ok
                } else {
                    (api.when_allowed)(state)
                };
                match expect {
                    Expect::Ok => {
                        assert_eq!(got, OK, "{case}");
                        let log = p.take_log();
                        assert!(
                            log.iter().all(|e| e.status < fmi2Status::fmi2Discard),
                            "{case}: {log:?}"
                        );
                    }
                    Expect::Discard(why) => {
                        p.assert_logged(&case, got, fmi2Status::fmi2Discard, &[why]);
                        assert_eq!(p.state(), state, "{case}: a Discard keeps the state");
                    }
                    Expect::Error(why) => {
                        p.assert_logged(&case, got, fmi2Status::fmi2Error, &[why]);
                        assert_eq!(p.state(), State::Error, "{case}");
                    }
                }
            } else {
                illegal += 1;
                let why = format!("illegal call in state {}", state.name());
                p.assert_logged(&case, got, fmi2Status::fmi2Error, &[api.reported, &why]);
                assert_eq!(
                    p.state(),
                    State::Error,
                    "{case}: an illegal call means error"
                );
            }
            p.assert_usable(&case);
            cases += 1;
        }
        // fmi2FreeInstance is allowed in every state, with FMU states still held.
        let p = Probe::new(cfg);
        if p.drive(state) {
            p.get_state();
            drop(p);
            cases += 1;
        }
    }
    println!(
        "{}: state matrix {cases} cases ({legal} allowed calls, {illegal} illegal calls, {} fmi2FreeInstance)",
        cfg.label,
        cases - legal - illegal
    );
    cases
}

/// Every function that takes an instance, called with NULL: fmi2Error (fmi2FreeInstance: no-op).
pub fn not_an_instance<M: CoSimModel>(cfg: &Config<M>) -> usize {
    let mut cases = refused_everywhere(cfg, "a NULL instance", Component::<M>::null());
    // The pointer of an instance freed already: a call after fmi2FreeInstance, and (dropping the
    // component) a second fmi2FreeInstance, must neither read nor free it again.
    let freed = Probe::new(cfg).c.address();
    cases += refused_everywhere(
        cfg,
        "a freed instance",
        Component::<M>::not_an_instance(freed),
    );
    // A live instance of another model, and an address that was never an instance.
    let foreign = foreign_config();
    let other = Probe::new(&foreign);
    cases += refused_everywhere(
        cfg,
        "another model's instance",
        Component::<M>::not_an_instance(other.c.address()),
    );
    other.init();
    other.assert_usable("the other model's instance, after calls of this model on it");
    let junk = vec![0xA5u8; 256];
    cases += refused_everywhere(
        cfg,
        "a pointer to other memory",
        Component::<M>::not_an_instance(junk.as_ptr() as usize),
    );
    assert!(
        junk.iter().all(|&b| b == 0xA5),
        "nothing was written through it"
    );
    cases
}

/// Every function that takes an instance, called on `c`, which is not one: each returns
/// `fmi2Error` and creates nothing; then `c` is dropped (`fmi2FreeInstance`, a no-op).
fn refused_everywhere<M: CoSimModel>(cfg: &Config<M>, what: &str, c: Component<M>) -> usize {
    let vr = [0u32];
    let mut s: fmi2FMUstate = null_mut();
    let buf = [0u8; 8];
    let mut out = [0u8; 8];
    let statuses = [
        c.set_debug_logging(true, 0, None),
        c.setup_experiment(None, 0.0, None),
        c.enter_initialization_mode(),
        c.exit_initialization_mode(),
        c.terminate(),
        c.reset(),
        c.get_real(Some(&vr), 1, Some(&mut [0.0])),
        c.get_integer(Some(&vr), 1, Some(&mut [0])),
        c.get_boolean(Some(&vr), 1, Some(&mut [0])),
        c.get_string(Some(&vr), 1, Some(&mut [std::ptr::null()])),
        c.set_real(Some(&vr), 1, Some(&[0.0])),
        c.set_integer(Some(&vr), 1, Some(&[0])),
        c.set_boolean(Some(&vr), 1, Some(&[0])),
        c.set_string(Some(&vr), 1, Some(&[c"x"])),
        c.get_fmu_state(Some(&mut s)),
        c.set_fmu_state(s),
        c.free_fmu_state(Some(&mut s)),
        c.serialized_fmu_state_size(s, Some(&mut 0)),
        c.serialize_fmu_state(s, Some(&mut out), 8),
        c.deserialize_fmu_state(Some(&buf), 8, Some(&mut s)),
        c.unsupported(Unsupported::DirectionalDerivative),
        c.unsupported(Unsupported::InputDerivatives),
        c.unsupported(Unsupported::OutputDerivatives),
        c.do_step(0.0, 0.1),
        c.unsupported(Unsupported::CancelStep),
        c.get_status(FMI2_DO_STEP_STATUS, Some(&mut 0)),
        c.get_real_status(FMI2_LAST_SUCCESSFUL_TIME, Some(&mut 0.0)),
        c.get_integer_status(FMI2_DO_STEP_STATUS, Some(&mut 0)),
        c.get_boolean_status(FMI2_TERMINATED, Some(&mut 0)),
        c.get_string_status(FMI2_DO_STEP_STATUS, Some(&mut std::ptr::null())),
    ];
    for (k, st) in statuses.iter().enumerate() {
        assert_eq!(*st, ERROR, "{}: function #{k} with {what}", cfg.label);
    }
    assert!(s.is_null(), "no state was created");
    drop(c); // fmi2FreeInstance
    // 30 with a status + fmi2FreeInstance; GetTypesPlatform/GetVersion take no instance.
    println!("{}: {what}: {} cases", cfg.label, statuses.len() + 1);
    statuses.len() + 1
}

/// `fmi2Instantiate` with bad arguments: NULL with the reason logged through the host's C logger
/// (where one can be installed, see [`CLog::available`]); good calls copy the instance name.
pub fn instantiate_abuse<M: CoSimModel>(cfg: &Config<M>) -> usize {
    let own = CString::new(cfg.guid.as_str()).unwrap();
    let other = CString::new(Foreign::INFO.guid()).unwrap();
    let suffixed = CString::new(format!("{}x", cfg.guid)).unwrap();
    let other_text = Foreign::INFO.guid();
    let res = Some(c"file:///tmp/no%20such/resources");
    type Case<'a> = (
        &'a str,
        Option<&'a CStr>,
        c_int,
        Option<&'a CStr>,
        Vec<&'a str>,
    );
    let cases: [Case; 9] = [
        (
            "NULL name",
            None,
            FMI2_CO_SIMULATION,
            Some(&own),
            vec!["instanceName"],
        ),
        (
            "empty name",
            Some(c""),
            FMI2_CO_SIMULATION,
            Some(&own),
            vec!["instanceName"],
        ),
        (
            "blank name",
            Some(c" \t "),
            FMI2_CO_SIMULATION,
            Some(&own),
            vec!["instanceName"],
        ),
        (
            "NULL GUID",
            Some(c"i"),
            FMI2_CO_SIMULATION,
            None,
            vec!["fmuGUID is NULL"],
        ),
        (
            "wrong GUID",
            Some(c"i"),
            FMI2_CO_SIMULATION,
            Some(c"{00000000-0000-0000-0000-000000000000}"),
            vec!["wrong GUID"],
        ),
        (
            "another FMU's GUID",
            Some(c"i"),
            FMI2_CO_SIMULATION,
            Some(&other),
            vec!["wrong GUID", &other_text],
        ),
        (
            "GUID with a suffix",
            Some(c"i"),
            FMI2_CO_SIMULATION,
            Some(&suffixed),
            vec!["wrong GUID"],
        ),
        (
            "ModelExchange",
            Some(c"i"),
            FMI2_MODEL_EXCHANGE,
            Some(&own),
            vec!["fmuType 0", "Co-Simulation"],
        ),
        ("fmuType 7", Some(c"i"), 7, Some(&own), vec!["fmuType 7"]),
    ];
    let mut n = 0;
    for (what, name, ty, guid, why) in &cases {
        let log = Arc::new(CLog::default());
        let c = Component::<M>::instantiate(*name, *ty, *guid, res, Callbacks::Log(&log));
        assert!(c.is_none(), "{} {what}: instantiated", cfg.label);
        if CLog::available() {
            let entries = log.entries.lock().unwrap();
            assert!(
                entries.iter().any(|e| e.status == ERROR
                    && e.category == "logStatusError"
                    && e.message.starts_with("fmi2Instantiate")
                    && why.iter().all(|w| e.message.contains(w))),
                "{} {what}: {entries:?}",
                cfg.label
            );
        }
        n += 1;
    }
    // NULL callbacks: nowhere to log, but NULL and no crash.
    assert!(
        Component::<M>::instantiate(
            Some(c"i"),
            FMI2_CO_SIMULATION,
            Some(&own),
            res,
            Callbacks::Null
        )
        .is_none()
    );
    n += 1;

    // A good call: NULL resource location and an unusable one are accepted; the logger then gets
    // the instance name as a copy (a different pointer) and our componentEnvironment.
    for resources in [None, Some(c"http://example.com/r"), res] {
        let log = Arc::new(CLog::default());
        let name = CString::new("good").unwrap();
        let c = Component::<M>::instantiate(
            Some(&name),
            FMI2_CO_SIMULATION,
            Some(&own),
            resources,
            Callbacks::Log(&log),
        )
        .unwrap_or_else(|| panic!("{} resources {resources:?}", cfg.label));
        assert_eq!(c.do_step(0.0, 0.1), ERROR);
        assert_eq!(c.reset(), OK);
        if CLog::available() {
            let entries = log.entries.lock().unwrap();
            let last = entries.last().expect("a message");
            assert_eq!(last.instance_name, "good");
            assert_ne!(
                last.instance_name_ptr,
                name.as_ptr() as usize,
                "the name must be copied"
            );
            assert!(
                last.message.contains("illegal call in state instantiated"),
                "{last:?}"
            );
        }
        drop(name);
        // The name given at instantiation is gone, the copy must be used.
        assert_eq!(c.exit_initialization_mode(), ERROR);
        drop(c);
        if CLog::available() {
            assert_eq!(
                log.entries.lock().unwrap().last().unwrap().instance_name,
                "good"
            );
        }
        n += 1;
    }
    println!("{}: fmi2Instantiate {n} cases", cfg.label);
    n
}

// ------------------------------------------------------------------------------------------ arguments

/// A case: a call on an instance in `from`, its expected status and reason fragments.
struct ArgCase<M: CoSimModel> {
    what: &'static str,
    from: State,
    status: fmi2Status,
    why: &'static [&'static str],
    call: Call<M>,
}

fn run_cases<M: CoSimModel>(cfg: &Config<M>, section: &str, cases: &[ArgCase<M>]) -> usize {
    let bytes = donor_bytes(cfg);
    for c in cases {
        let p = Probe::new(cfg);
        assert!(p.drive(c.from));
        let case = format!("{} {section}: {}", cfg.label, c.what);
        let got = (c.call)(&p, &bytes);
        p.assert_logged(&case, got, c.status, c.why);
        let expected_state = match c.status {
            fmi2Status::fmi2Error => State::Error,
            _ => c.from,
        };
        assert_eq!(p.state(), expected_state, "{case}");
        p.assert_usable(&case);
    }
    println!("{} {section}: {} cases", cfg.label, cases.len());
    cases.len()
}

macro_rules! case {
    ($what:literal, $from:expr, $status:ident, [$($why:literal),*], $call:expr) => {
        ArgCase { what: $what, from: $from, status: fmi2Status::$status, why: &[$($why),*], call: $call }
    };
}

fn integer_vr<M: CoSimModel>(p: &Probe<'_, M>) -> u32 {
    p.cfg.integer.map_or(0, |(vr, _)| vr)
}

/// NULL arrays with nvr > 0, NULL slots and buffers, a short serialization buffer.
pub fn null_arrays<M: CoSimModel>(cfg: &Config<M>) -> usize {
    let cases: Vec<ArgCase<M>> = vec![
        case!(
            "GetReal vr",
            Sc,
            fmi2Error,
            ["fmi2GetReal", "is NULL"],
            |p, _| p.c.get_real(None, 1, Some(&mut [0.0]))
        ),
        case!(
            "GetReal value",
            Sc,
            fmi2Error,
            ["fmi2GetReal", "is NULL"],
            |p, _| p.c.get_real(Some(&[p.cfg.output]), 1, None)
        ),
        case!(
            "GetInteger vr",
            Sc,
            fmi2Error,
            ["fmi2GetInteger", "is NULL"],
            |p, _| p.c.get_integer(None, 1, Some(&mut [0]))
        ),
        case!(
            "GetInteger value",
            Sc,
            fmi2Error,
            ["fmi2GetInteger", "is NULL"],
            |p, _| p.c.get_integer(Some(&[integer_vr(p)]), 1, None)
        ),
        case!(
            "GetBoolean vr",
            Sc,
            fmi2Error,
            ["fmi2GetBoolean", "is NULL"],
            |p, _| p.c.get_boolean(None, 1, Some(&mut [0]))
        ),
        case!(
            "GetBoolean value",
            Sc,
            fmi2Error,
            ["fmi2GetBoolean", "is NULL"],
            |p, _| p.c.get_boolean(Some(&[0]), 1, None)
        ),
        case!(
            "GetString vr",
            Sc,
            fmi2Error,
            ["fmi2GetString", "is NULL"],
            |p, _| p.c.get_string(None, 1, Some(&mut [std::ptr::null()]))
        ),
        case!(
            "GetString value",
            Sc,
            fmi2Error,
            ["fmi2GetString", "is NULL"],
            |p, _| p.c.get_string(Some(&[0]), 1, None)
        ),
        case!(
            "SetReal vr",
            Sc,
            fmi2Error,
            ["fmi2SetReal", "is NULL"],
            |p, _| p.c.set_real(None, 1, Some(&[0.0]))
        ),
        case!(
            "SetReal value",
            Sc,
            fmi2Error,
            ["fmi2SetReal", "is NULL"],
            |p, _| p.c.set_real(Some(&[p.cfg.input]), 1, None)
        ),
        case!(
            "SetInteger vr",
            Inst,
            fmi2Error,
            ["fmi2SetInteger", "is NULL"],
            |p, _| p.c.set_integer(None, 1, Some(&[1]))
        ),
        case!(
            "SetInteger value",
            Inst,
            fmi2Error,
            ["fmi2SetInteger", "is NULL"],
            |p, _| p.c.set_integer(Some(&[integer_vr(p)]), 1, None)
        ),
        case!(
            "SetBoolean vr",
            Sc,
            fmi2Error,
            ["fmi2SetBoolean", "is NULL"],
            |p, _| p.c.set_boolean(None, 1, Some(&[0]))
        ),
        case!(
            "SetBoolean value",
            Sc,
            fmi2Error,
            ["fmi2SetBoolean", "is NULL"],
            |p, _| p.c.set_boolean(Some(&[0]), 1, None)
        ),
        case!(
            "SetString vr",
            Sc,
            fmi2Error,
            ["fmi2SetString", "is NULL"],
            |p, _| p.c.set_string(None, 1, Some(&[c"x"]))
        ),
        case!(
            "SetString value",
            Sc,
            fmi2Error,
            ["fmi2SetString", "is NULL"],
            |p, _| p.c.set_string(Some(&[0]), 1, None)
        ),
        case!(
            "SetDebugLogging categories",
            Sc,
            fmi2Error,
            ["categories is NULL"],
            |p, _| p.c.set_debug_logging(true, 2, None)
        ),
        case!(
            "SetDebugLogging a NULL name",
            Sc,
            fmi2Error,
            ["category name is NULL"],
            |p, _| p
                .c
                .set_debug_logging(true, 2, Some(&[Some(c"logEvents"), None]))
        ),
        case!(
            "SetDebugLogging a name not UTF-8",
            Sc,
            fmi2Error,
            ["category name 2 is not UTF-8"],
            |p, _| p
                .c
                .set_debug_logging(true, 2, Some(&[Some(c"logEvents"), Some(c"\xff\xfe")]))
        ),
        case!(
            "GetFMUstate slot",
            Sc,
            fmi2Error,
            ["FMUstate is NULL"],
            |p, _| p.c.get_fmu_state(None)
        ),
        case!(
            "SetFMUstate NULL",
            Sc,
            fmi2Error,
            ["fmi2SetFMUstate", "NULL or not a state"],
            |p, _| p.c.set_fmu_state(null_mut())
        ),
        case!(
            "SerializedFMUstateSize state",
            Sc,
            fmi2Error,
            ["fmi2SerializedFMUstateSize", "NULL"],
            |p, _| p.c.serialized_fmu_state_size(null_mut(), Some(&mut 0))
        ),
        case!(
            "SerializedFMUstateSize size",
            Sc,
            fmi2Error,
            ["fmi2SerializedFMUstateSize", "NULL"],
            |p, _| {
                let s = p.get_state();
                p.c.serialized_fmu_state_size(s, None)
            }
        ),
        case!(
            "SerializeFMUstate state",
            Sc,
            fmi2Error,
            ["fmi2SerializeFMUstate", "NULL"],
            |p, _| p
                .c
                .serialize_fmu_state(null_mut(), Some(&mut [0u8; 16]), 16)
        ),
        case!(
            "SerializeFMUstate buffer",
            Sc,
            fmi2Error,
            ["fmi2SerializeFMUstate", "NULL"],
            |p, b| {
                let s = p.get_state();
                p.c.serialize_fmu_state(s, None, b.len())
            }
        ),
        case!(
            "SerializeFMUstate short buffer",
            Sc,
            fmi2Error,
            ["needs"],
            |p, b| {
                let s = p.get_state();
                let mut buf = vec![0u8; b.len() - 1];
                p.c.serialize_fmu_state(s, Some(&mut buf), b.len() - 1)
            }
        ),
        case!(
            "SerializeFMUstate long buffer",
            Sc,
            fmi2Error,
            ["needs"],
            |p, b| {
                let s = p.get_state();
                let mut buf = vec![0u8; b.len() + 1];
                p.c.serialize_fmu_state(s, Some(&mut buf), b.len() + 1)
            }
        ),
        case!(
            "DeSerializeFMUstate buffer",
            Sc,
            fmi2Error,
            ["fmi2DeSerializeFMUstate", "NULL"],
            |p, _| p.c.deserialize_fmu_state(None, 64, Some(&mut null_mut()))
        ),
        case!(
            "DeSerializeFMUstate slot",
            Sc,
            fmi2Error,
            ["fmi2DeSerializeFMUstate", "NULL"],
            |p, b| p.c.deserialize_fmu_state(Some(b), b.len(), None)
        ),
        case!(
            "GetRealStatus value",
            Sc,
            fmi2Error,
            ["fmi2GetRealStatus", "NULL"],
            |p, _| p.c.get_real_status(FMI2_LAST_SUCCESSFUL_TIME, None)
        ),
        case!(
            "GetBooleanStatus value",
            Sc,
            fmi2Error,
            ["fmi2GetBooleanStatus", "NULL"],
            |p, _| p.c.get_boolean_status(FMI2_TERMINATED, None)
        ),
    ];
    let n = run_cases(cfg, "NULL arrays and slots", &cases);
    // Freeing NULL or a NULL slot is a no-op, with nvr = 0 NULL arrays are fine.
    let p = Probe::new(cfg);
    assert!(p.drive(Sc));
    assert_eq!(p.c.free_fmu_state(None), OK);
    assert_eq!(p.c.free_fmu_state(Some(&mut null_mut())), OK);
    assert_eq!(p.c.get_real(None, 0, None), OK);
    assert_eq!(p.c.set_real(None, 0, None), OK);
    assert_eq!(p.c.set_debug_logging(true, 0, None), OK);
    assert_eq!(p.state(), Sc);
    n + 5
}

fn fixed_vr<M: CoSimModel>(p: &Probe<'_, M>) -> u32 {
    p.cfg.fixed.expect("a fixed parameter").0
}

fn time_vr<M: CoSimModel>(p: &Probe<'_, M>) -> u32 {
    p.cfg.time.expect("time")
}

/// Unknown value references, variables that may not be set, non-finite and out-of-range values.
pub fn value_rules<M: CoSimModel>(cfg: &Config<M>) -> usize {
    let mut cases: Vec<ArgCase<M>> = vec![
        case!(
            "GetReal unknown vr",
            Sc,
            fmi2Error,
            ["unknown value reference 9999"],
            |p, _| p.get_real(UNKNOWN_VR).0
        ),
        case!(
            "GetReal vr u32::MAX",
            Sc,
            fmi2Error,
            ["unknown value reference"],
            |p, _| p.get_real(u32::MAX).0
        ),
        case!(
            "GetInteger unknown vr",
            Sc,
            fmi2Error,
            ["unknown value reference 9999"],
            |p, _| p.c.get_integer(Some(&[UNKNOWN_VR]), 1, Some(&mut [0]))
        ),
        case!(
            "GetBoolean unknown vr",
            Sc,
            fmi2Error,
            ["unknown value reference 9999"],
            |p, _| p.get_boolean(UNKNOWN_VR).0
        ),
        case!(
            "GetString any vr",
            Sc,
            fmi2Error,
            ["unknown value reference 0"],
            |p, _| p.c.get_string(Some(&[0]), 1, Some(&mut [std::ptr::null()]))
        ),
        case!(
            "SetReal unknown vr",
            Sc,
            fmi2Error,
            ["unknown value reference 9999"],
            |p, _| p.set_real(UNKNOWN_VR, 1.0)
        ),
        case!(
            "SetInteger unknown vr",
            Inst,
            fmi2Error,
            ["unknown value reference 9999"],
            |p, _| p.c.set_integer(Some(&[UNKNOWN_VR]), 1, Some(&[1]))
        ),
        case!(
            "SetBoolean unknown vr",
            Sc,
            fmi2Error,
            ["unknown value reference 9999"],
            |p, _| p.c.set_boolean(Some(&[UNKNOWN_VR]), 1, Some(&[1]))
        ),
        case!(
            "SetString any vr",
            Sc,
            fmi2Error,
            ["unknown value reference 0"],
            |p, _| p.c.set_string(Some(&[0]), 1, Some(&[c"x"]))
        ),
        case!(
            "a good vr followed by an unknown one",
            Sc,
            fmi2Error,
            ["unknown value reference 9999"],
            |p, _| p
                .c
                .set_real(Some(&[p.cfg.input, UNKNOWN_VR]), 2, Some(&[0.75, 1.0]))
        ),
        case!(
            "set an output after init",
            Sc,
            fmi2Error,
            ["cannot be set", "output"],
            |p, _| p.set_real(p.cfg.output, 1.0)
        ),
        case!(
            "set an output before init",
            Inst,
            fmi2Error,
            ["cannot be set", "output"],
            |p, _| p.set_real(p.cfg.output, 1.0)
        ),
        case!(
            "an input of NaN",
            Sc,
            fmi2Error,
            ["NaN", "not finite"],
            |p, _| p.set_real(p.cfg.input, f64::NAN)
        ),
        case!(
            "an input of +inf",
            Sc,
            fmi2Error,
            ["inf", "not finite"],
            |p, _| p.set_real(p.cfg.input, f64::INFINITY)
        ),
        case!(
            "an input of -inf",
            Sc,
            fmi2Error,
            ["-inf", "not finite"],
            |p, _| p.set_real(p.cfg.input, f64::NEG_INFINITY)
        ),
        case!(
            "an input of NaN before init",
            Inst,
            fmi2Error,
            ["not finite"],
            |p, _| p.set_real(p.cfg.input, f64::NAN)
        ),
        case!(
            "an unknown log category",
            Sc,
            fmi2Error,
            ["unknown log category"],
            |p, _| p.c.set_debug_logging(true, 1, Some(&[Some(c"logNope")]))
        ),
        case!(
            "an invalid status kind",
            Sc,
            fmi2Discard,
            ["invalid status kind"],
            |p, _| p.c.get_real_status(99, Some(&mut 0.0))
        ),
    ];
    if cfg.fixed.is_some() {
        cases.push(case!(
            "set a fixed parameter after init",
            Sc,
            fmi2Error,
            ["cannot be set", "fixed", "stepComplete"],
            |p, _| p.set_real(fixed_vr(p), p.cfg.fixed.unwrap().1)
        ));
        cases.push(case!(
            "a parameter of NaN",
            Inst,
            fmi2Error,
            ["not finite"],
            |p, _| p.set_real(fixed_vr(p), f64::NAN)
        ));
        cases.push(case!(
            "a parameter of +inf",
            Inst,
            fmi2Error,
            ["not finite"],
            |p, _| p.set_real(fixed_vr(p), f64::INFINITY)
        ));
    }
    if cfg.time.is_some() {
        cases.push(case!(
            "set time before init",
            Inst,
            fmi2Error,
            ["cannot be set", "independent"],
            |p, _| p.set_real(time_vr(p), 1.0)
        ));
        cases.push(case!(
            "set time after init",
            Sc,
            fmi2Error,
            ["cannot be set", "independent"],
            |p, _| p.set_real(time_vr(p), 1.0)
        ));
    }
    if let Some((vr, _)) = cfg.integer
        && M::INFO
            .variable(BaseType::Integer, vr)
            .and_then(|v| enum_items(&M::INFO, v))
            .is_some()
    {
        cases.push(case!(
            "an enumeration value 0",
            Inst,
            fmi2Error,
            ["is not an item"],
            |p, _| p.c.set_integer(Some(&[integer_vr(p)]), 1, Some(&[0]))
        ));
        cases.push(case!(
            "an enumeration value one past the last item",
            Inst,
            fmi2Error,
            ["is not an item"],
            |p, _| {
                let vr = integer_vr(p);
                let n = M::INFO
                    .variable(BaseType::Integer, vr)
                    .and_then(|v| enum_items(&M::INFO, v))
                    .unwrap() as i32;
                p.c.set_integer(Some(&[vr]), 1, Some(&[n + 1]))
            }
        ));
    }
    let mut n = run_cases(cfg, "value rules", &cases);

    // A rejected non-finite input is not applied: the input keeps its last good value, and the
    // next step integrates that, not garbage.
    let p = Probe::new(cfg);
    assert!(p.drive(Sc));
    assert_eq!(p.set_real(cfg.input, 0.75), OK);
    assert_eq!(p.set_real(cfg.input, f64::NAN), ERROR);
    assert_eq!(p.get_real(cfg.input), (OK, 0.75), "NaN was applied");
    n += 1;

    // Out-of-range parameters: Discard with the reason, value not applied, instance usable.
    for &(vr, x) in &cfg.out_of_range {
        let p = Probe::new(cfg);
        let case = format!("{} parameter vr {vr} = {x}", cfg.label);
        let got = p.set_real(vr, x);
        p.assert_logged(
            &case,
            got,
            fmi2Status::fmi2Discard,
            &["outside", "not applied"],
        );
        assert_eq!(p.state(), Inst, "{case}");
        p.init();
        let start = start_value::<M>(BaseType::Real, vr);
        assert_eq!(p.get_real(vr), (OK, start), "{case}: applied anyway");
        assert_eq!(p.step(0.0, cfg.h), OK, "{case}");
        n += 1;
    }
    println!(
        "{} out-of-range and not-applied checks: {}",
        cfg.label,
        cfg.out_of_range.len() + 1
    );
    n
}

/// Booleans in calls of more than 64 values (the shims once handled them in chunks of 64): a call
/// rejected because of its last value changes nothing, a good one applies every value.
pub fn many_booleans<M: CoSimModel>(cfg: &Config<M>) -> usize {
    let Some(b) = cfg.boolean_parameter else {
        println!(
            "{}: no Boolean settable before initialization, 0 cases",
            cfg.label
        );
        return 0;
    };
    let start = c_int::from(start_value::<M>(BaseType::Boolean, b) != 0.0);
    let flipped = 1 - start;
    for n in [65usize, 64 * 3 + 1] {
        let p = Probe::new(cfg);
        let mut vrs = vec![b; n];
        vrs[n - 1] = UNKNOWN_VR;
        let vals = vec![flipped; n];
        let case = format!("{} SetBoolean of {n} values, the last unknown", cfg.label);
        let got = p.c.set_boolean(Some(&vrs), n, Some(&vals));
        p.assert_logged(
            &case,
            got,
            fmi2Status::fmi2Error,
            &["unknown value reference 9999"],
        );
        // Values may be read in the error state: nothing of the rejected call was applied.
        assert_eq!(p.get_boolean(b), (OK, start), "{case}: partly applied");
        p.assert_usable(&case);
    }
    // 100 good values are all applied (the last one wins), and read back in one call.
    let p = Probe::new(cfg);
    let vals: Vec<c_int> = (0..100)
        .map(|i| if i == 99 { flipped } else { 7 * (i % 2) })
        .collect();
    assert_eq!(p.c.set_boolean(Some(&[b; 100]), 100, Some(&vals)), OK);
    let mut out = [-1; 100];
    p.setup();
    p.enter();
    assert_eq!(p.c.get_boolean(Some(&[b; 100]), 100, Some(&mut out)), OK);
    assert!(out.iter().all(|&x| x == flipped), "{}: {out:?}", cfg.label);
    // A get of 100 values whose last is unknown is an error.
    let mut vrs = [b; 100];
    vrs[99] = UNKNOWN_VR;
    let got = p.c.get_boolean(Some(&vrs), 100, Some(&mut out));
    p.assert_logged(
        "GetBoolean of 100",
        got,
        fmi2Status::fmi2Error,
        &["unknown value reference 9999"],
    );
    p.assert_usable("GetBoolean of 100");
    println!("{}: more than 64 Booleans, 4 cases", cfg.label);
    4
}

/// DoStep with bad step sizes, communication points and stop times.
pub fn stepping<M: CoSimModel>(cfg: &Config<M>) -> usize {
    // Every case starts in stepComplete at time h.
    let cases: Vec<ArgCase<M>> = vec![
        case!(
            "h = 0",
            Sc,
            fmi2Error,
            ["communicationStepSize 0", "positive"],
            |p, _| p.step(p.cfg.h, 0.0)
        ),
        case!(
            "h < 0",
            Sc,
            fmi2Error,
            ["communicationStepSize -", "positive"],
            |p, _| p.step(p.cfg.h, -p.cfg.h)
        ),
        case!(
            "h = -0",
            Sc,
            fmi2Error,
            ["communicationStepSize", "positive"],
            |p, _| p.step(p.cfg.h, -0.0)
        ),
        case!(
            "h = NaN",
            Sc,
            fmi2Error,
            ["communicationStepSize NaN"],
            |p, _| p.step(p.cfg.h, f64::NAN)
        ),
        case!(
            "h = +inf",
            Sc,
            fmi2Error,
            ["communicationStepSize inf"],
            |p, _| p.step(p.cfg.h, f64::INFINITY)
        ),
        case!(
            "h = -inf",
            Sc,
            fmi2Error,
            ["communicationStepSize -inf"],
            |p, _| p.step(p.cfg.h, f64::NEG_INFINITY)
        ),
        case!(
            "a future communication point",
            Sc,
            fmi2Error,
            ["currentCommunicationPoint", "does not match"],
            |p, _| p.step(p.cfg.h * 3.0, p.cfg.h)
        ),
        case!(
            "a past communication point",
            Sc,
            fmi2Error,
            ["currentCommunicationPoint 0", "does not match"],
            |p, _| p.step(0.0, p.cfg.h)
        ),
        case!(
            "communication point NaN",
            Sc,
            fmi2Error,
            ["currentCommunicationPoint NaN"],
            |p, _| p.step(f64::NAN, p.cfg.h)
        ),
        case!(
            "communication point -inf",
            Sc,
            fmi2Error,
            ["currentCommunicationPoint -inf"],
            |p, _| p.step(f64::NEG_INFINITY, p.cfg.h)
        ),
        case!(
            "past the stop time",
            Sc,
            fmi2Error,
            ["would pass the stop time"],
            |p, _| p.step(p.cfg.h, p.cfg.stop())
        ),
        case!(
            "far past the stop time",
            Sc,
            fmi2Error,
            ["would pass the stop time"],
            |p, _| p.step(p.cfg.h, 1e300)
        ),
        case!(
            "a step below the time resolution",
            Sc,
            fmi2Error,
            ["below the time resolution"],
            |p, _| p.step(p.cfg.h, p.cfg.h * 1e-17)
        ),
    ];
    let mut n = run_cases(cfg, "DoStep arguments", &cases);

    // At an epoch-scale start time 1e-9 relative is 1.7 s: a communication point half a step or
    // more from the FMU's time is still refused (by the layer, before the model runs).
    let t0 = 1.7e9;
    for (tc, what) in [
        (t0 + 1.5, "a gap at t0 = 1.7e9"),
        (t0 - 1.0, "a step back at t0 = 1.7e9"),
        (t0 + cfg.h, "a skipped step at t0 = 1.7e9"),
    ] {
        let p = Probe::new(cfg);
        assert_eq!(
            p.c.setup_experiment(None, t0, None),
            OK,
            "{}: {what}",
            cfg.label
        );
        assert_eq!((p.enter(), p.exit()), (OK, OK), "{}: {what}", cfg.label);
        let got = p.step(tc, cfg.h);
        p.assert_logged(what, got, fmi2Status::fmi2Error, &["does not match"]);
        n += 1;
    }

    // Steps that land exactly on the stop time are fine, the next one is not.
    let p = Probe::new(cfg);
    assert!(p.drive(Sc));
    for k in 1..10 {
        assert_eq!(
            p.step(k as f64 * cfg.h, cfg.h),
            OK,
            "{}: step {k}",
            cfg.label
        );
    }
    let got = p.step(cfg.stop(), cfg.h);
    p.assert_logged(
        "step after the stop time",
        got,
        fmi2Status::fmi2Error,
        &["stop time"],
    );
    p.assert_usable("after the stop time");
    n += 2;
    println!("{} stop time: 2 cases", cfg.label);
    n
}

/// Bytes of a serialized state with its checksum recomputed after `edit` changed the payload.
fn reseal(bytes: &[u8], edit: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    // Envelope: magic 8, version 4, GUID (u64 length + bytes), payload (u64 length + bytes), u64 sum.
    let glen = u64::from_le_bytes(bytes[12..20].try_into().unwrap()) as usize;
    let at = 20 + glen;
    let plen = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
    let mut payload = bytes[at + 8..at + 8 + plen].to_vec();
    edit(&mut payload);
    let mut out = bytes[..at].to_vec();
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    out.extend_from_slice(&crate::codec::fnv1a64(&payload).to_le_bytes());
    out
}

fn foreign_config() -> Config<Foreign> {
    Config::<Foreign>::derive()
}

/// Deserializing damaged, foreign and hand-made buffers: fmi2Error with the reason, no state.
pub fn bad_states<M: CoSimModel>(cfg: &Config<M>) -> usize {
    let good = donor_bytes(cfg);
    let mut flipped = good.clone();
    let mid = flipped.len() / 2;
    flipped[mid] ^= 0x10;
    let mut random = vec![0u8; good.len()];
    let mut seed = 0x9e37_79b9u32;
    for b in random.iter_mut() {
        seed ^= seed << 13;
        seed ^= seed >> 17;
        seed ^= seed << 5;
        *b = seed as u8;
    }
    let mut random_with_magic = random.clone();
    random_with_magic[..8].copy_from_slice(b"HYDROARM");
    let mut version = good.clone();
    version[8] = 2;
    let mut trailing = good.clone();
    trailing.push(0);
    let huge_length = {
        let mut b = good.clone();
        b[12..20].copy_from_slice(&u64::MAX.to_le_bytes());
        b
    };
    let bad_machine_state = reseal(&good, |p| p[..4].copy_from_slice(&3u32.to_le_bytes()));
    let bad_bool = reseal(&good, |p| {
        // The `dirty` flag: after state(4) tolerance(1+8) start(8) stop(1+8) clock(8+8+8).
        p[4 + 9 + 8 + 9 + 24] = 7
    });
    let short_payload = reseal(&good, |p| {
        p.pop();
    });
    let foreign = donor_bytes(&foreign_config());
    let cases: Vec<(&str, Vec<u8>, &[&str])> = vec![
        ("empty", vec![], &["truncated"]),
        ("one byte", good[..1].to_vec(), &["truncated"]),
        ("magic only", good[..8].to_vec(), &["truncated"]),
        ("header only", good[..20].to_vec(), &["truncated"]),
        ("half", good[..good.len() / 2].to_vec(), &["truncated"]),
        (
            "all but one byte",
            good[..good.len() - 1].to_vec(),
            &["truncated"],
        ),
        ("a trailing byte", trailing, &["trailing"]),
        ("one bit flipped", flipped, &["checksum"]),
        ("random bytes", random, &["bad magic"]),
        (
            "random bytes after the magic",
            random_with_magic,
            &["version"],
        ),
        ("a future format version", version, &["format version 2"]),
        ("a GUID length of 2^64-1", huge_length, &["truncated"]),
        ("another FMU's state", foreign, &["another FMU"]),
        (
            "a resealed invalid machine state",
            bad_machine_state,
            &["invalid machine state 3"],
        ),
        (
            "a resealed invalid boolean",
            bad_bool,
            &["invalid boolean byte 7"],
        ),
        ("a resealed short payload", short_payload, &["truncated"]),
    ];
    let mut n = 0;
    for (what, bytes, why) in &cases {
        let p = Probe::new(cfg);
        assert!(p.drive(Sc));
        let mut s: fmi2FMUstate = null_mut();
        let got =
            p.c.deserialize_fmu_state(Some(bytes), bytes.len(), Some(&mut s));
        let case = format!("{} deserialize {what}", cfg.label);
        let mut why = why.to_vec();
        why.push("invalid FMU state");
        p.assert_logged(&case, got, fmi2Status::fmi2Error, &why);
        assert!(s.is_null(), "{case}: a state was created");
        assert_eq!(p.c.saved_state_count(), 0, "{case}: a state was registered");
        p.assert_usable(&case);
        n += 1;
    }
    println!("{} bad serialized states: {n} cases", cfg.label);
    n
}

/// FMU-state handles that are not this instance's: another model's, another instance's, a freed
/// one, and pointers to memory that is no state at all. Each is rejected with fmi2Error by every
/// state function, without the memory behind it being read (Miri checks that part).
pub fn state_ownership<M: CoSimModel>(cfg: &Config<M>) -> usize {
    let fcfg = foreign_config();
    let other_model = Probe::new(&fcfg);
    assert!(other_model.drive(Sc));
    let foreign_state = other_model.get_state();
    let other_instance = Probe::new(cfg);
    assert!(other_instance.drive(Sc));
    let sibling_state = other_instance.get_state();
    let freed = {
        let p = Probe::new(cfg);
        let s = p.get_state();
        p.free_state(s);
        s // dangling now; the instance is gone too
    };
    let mut small = [0xA5u8; 3];
    let random: fmi2FMUstate = small.as_mut_ptr().cast();
    let odd: fmi2FMUstate = std::ptr::without_provenance_mut(0x51);
    let handles: [(&str, fmi2FMUstate); 5] = [
        ("another model's state", foreign_state),
        ("another instance's state", sibling_state),
        ("a freed state", freed),
        ("a pointer to 3 bytes", random),
        ("an unaligned address", odd),
    ];
    type Use<M> = fn(&Probe<'_, M>, fmi2FMUstate) -> c_int;
    let uses: [(&str, &str, Use<M>); 5] = [
        (
            "fmi2SetFMUstate",
            "FMUstate is NULL or not a state",
            |p, s| p.c.set_fmu_state(s),
        ),
        (
            "fmi2FreeFMUstate",
            "not a state of this FMU instance",
            |p, s| {
                let mut slot = s;
                let st = p.c.free_fmu_state(Some(&mut slot));
                // A rejected free leaves the host's pointer alone.
                if slot != s { -1 } else { st }
            },
        ),
        (
            "fmi2GetFMUstate",
            "*FMUstate is NULL or not a state",
            |p, s| {
                let mut slot = s;
                let st = p.c.get_fmu_state(Some(&mut slot));
                if slot != s { -1 } else { st }
            },
        ),
        (
            "fmi2SerializedFMUstateSize",
            "not a state of this FMU instance",
            |p, s| p.c.serialized_fmu_state_size(s, Some(&mut 0)),
        ),
        (
            "fmi2SerializeFMUstate",
            "not a state of this FMU instance",
            |p, s| {
                let mut buf = [0u8; 64];
                p.c.serialize_fmu_state(s, Some(&mut buf), 64)
            },
        ),
    ];
    let mut n = 0;
    for (what, handle) in handles {
        for (func, why, call) in uses {
            let p = Probe::new(cfg);
            assert!(p.drive(Sc));
            let own = p.get_state();
            let case = format!("{} {func} with {what}", cfg.label);
            let got = call(&p, handle);
            p.assert_logged(&case, got, fmi2Status::fmi2Error, &[func, why]);
            assert_eq!(p.c.saved_state_count(), 1, "{case}: the registry changed");
            // The instance's own state is untouched and still restores.
            assert_eq!(p.reset(), OK, "{case}");
            assert_eq!(
                p.c.set_fmu_state(own),
                OK,
                "{case}: own state after the rejection"
            );
            assert_eq!((p.state(), p.time()), (Sc, cfg.h), "{case}");
            p.free_state(own);
            p.assert_usable(&case);
            n += 1;
        }
    }
    // A double free: the first succeeds and clears the slot, the copy of the old pointer fails.
    let p = Probe::new(cfg);
    assert!(p.drive(Sc));
    let s = p.get_state();
    let mut slot = s;
    assert_eq!(p.c.free_fmu_state(Some(&mut slot)), OK);
    assert!(slot.is_null());
    let mut again = s;
    let got = p.c.free_fmu_state(Some(&mut again));
    p.assert_logged(
        "double free",
        got,
        fmi2Status::fmi2Error,
        &["not a state of this FMU instance"],
    );
    p.assert_usable("double free");
    n += 1;
    // GetFMUstate into an existing slot overwrites that state in place.
    let p = Probe::new(cfg);
    assert!(p.drive(Sc));
    let s = p.get_state();
    assert_eq!(p.step(cfg.h, cfg.h), OK);
    let mut slot = s;
    assert_eq!(p.c.get_fmu_state(Some(&mut slot)), OK);
    assert_eq!(slot, s, "an existing state is overwritten, not replaced");
    assert_eq!(p.c.saved_state_count(), 1);
    assert_eq!(p.step(2.0 * cfg.h, cfg.h), OK);
    assert_eq!(p.c.set_fmu_state(s), OK);
    assert_eq!(
        p.time(),
        2.0 * cfg.h,
        "the overwritten state is the newer one"
    );
    n += 1;
    drop(other_model);
    drop(other_instance);
    let _ = small;
    println!("{}: FMU-state ownership {n} cases", cfg.label);
    n
}

/// `fmi2FreeInstance` frees every FMU state the host did not free, measured with an allocation
/// counter: after instantiate, `leaked_states` GetFMUstate calls, one DeSerializeFMUstate and
/// free, nothing of it is still allocated.
pub fn states_freed_with_the_instance<M: CoSimModel>(cfg: &Config<M>) -> usize {
    let n = cfg.leaked_states;
    let bytes = donor_bytes(cfg);
    let mut held = 0;
    let info = allocation_counter::measure(|| {
        let p = Probe::new(cfg);
        assert!(p.drive(Sc));
        for _ in 0..n {
            p.get_state();
        }
        p.adopt(&bytes);
        held = p.c.saved_state_count();
        drop(p); // fmi2FreeInstance
    });
    assert_eq!(held, n + 1, "{}: states held before free", cfg.label);
    assert!(
        info.bytes_max > 0 && info.count_total > n as u64,
        "{}: the states were not allocated? {info:?}",
        cfg.label
    );
    assert_eq!(
        (info.count_current, info.bytes_current),
        (0, 0),
        "{}: {} bytes in {} blocks still allocated after fmi2FreeInstance with {} unfreed FMU states (peak {} bytes)",
        cfg.label,
        info.bytes_current,
        info.count_current,
        n + 1,
        info.bytes_max
    );
    println!(
        "{}: {} unfreed FMU states, peak {} bytes, 0 bytes left after fmi2FreeInstance",
        cfg.label,
        n + 1,
        info.bytes_max
    );
    1
}

/// fmi2SetDebugLogging switches what reaches the host.
pub fn logging<M: CoSimModel>(cfg: &Config<M>) -> usize {
    let p = Probe::new(cfg);
    // Everything off: an illegal call is still an error, but nothing is logged.
    assert_eq!(p.c.set_debug_logging(false, 0, None), OK);
    assert_eq!(p.step(0.0, cfg.h), ERROR);
    let log = p.take_log();
    assert!(log.is_empty(), "{}: logged while off: {log:?}", cfg.label);
    assert_eq!(p.reset(), OK);
    // One category back on.
    assert_eq!(
        p.c.set_debug_logging(true, 1, Some(&[Some(c"logStatusError")])),
        OK
    );
    let got = p.step(0.0, cfg.h);
    p.assert_logged(
        "logStatusError on",
        got,
        fmi2Status::fmi2Error,
        &["illegal call"],
    );
    assert_eq!(p.reset(), OK);
    // Every declared category and logAll are accepted, by name.
    let names = [
        c"logEvents",
        c"logStatusWarning",
        c"logStatusDiscard",
        c"logStatusError",
        c"logStatusFatal",
        c"logAll",
    ];
    for name in names {
        assert_eq!(
            p.c.set_debug_logging(true, 1, Some(&[Some(name)])),
            OK,
            "{name:?}"
        );
    }
    // Off for one category only: errors are silent, the instance still reports them by status.
    assert_eq!(
        p.c.set_debug_logging(false, 1, Some(&[Some(c"logStatusError")])),
        OK
    );
    assert_eq!(p.exit(), ERROR);
    assert!(p.take_log().iter().all(|e| e.category != "logStatusError"));
    p.assert_usable("logging");
    println!("{}: logging 4 cases", cfg.label);
    4
}

/// Whether two runs agree: bit for bit natively; under Miri, which deliberately perturbs the
/// last bits of `exp`, `sin` and the like on every call, to a relative 1e-12 (what is checked
/// there is the FFI, not the numerics).
fn same_run(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            if cfg!(miri) {
                (x - y).abs() <= 1e-12 * x.abs().max(y.abs()).max(1e-300)
            } else {
                x.to_bits() == y.to_bits()
            }
        })
}

/// Reset after Error gives exactly the run of a fresh instance.
pub fn reset_after_error_is_a_fresh_start<M: CoSimModel>(cfg: &Config<M>) -> usize {
    let run = |p: &Probe<'_, M>| -> Vec<f64> {
        p.init();
        (0..10)
            .map(|k| {
                assert_eq!(p.set_real(cfg.input, 0.3 * (k as f64 * 0.7).sin()), OK);
                assert_eq!(p.step(k as f64 * cfg.h, cfg.h), OK);
                p.get_real(cfg.output).1
            })
            .collect()
    };
    let fresh = run(&Probe::new(cfg));
    let p = Probe::new(cfg);
    if let Some((vr, x)) = cfg.fixed {
        assert_eq!(p.set_real(vr, x), OK);
    }
    run(&p);
    assert_eq!(p.set_real(cfg.input, f64::NAN), ERROR);
    assert_eq!(p.state(), State::Error);
    assert_eq!(p.reset(), OK);
    let again = run(&p);
    assert!(
        same_run(&again, &fresh),
        "{}: Reset after Error is not a fresh start: {again:?} vs {fresh:?}",
        cfg.label
    );
    1
}

/// Two instances stepped at the same time on two threads give results bit-identical to
/// sequential runs.
pub fn two_threads<M: CoSimModel>(cfg: &Config<M>) -> usize {
    fn run<M: CoSimModel>(cfg: &Config<M>, u: f64) -> Vec<f64> {
        let p = Probe::new(cfg);
        p.init();
        (0..10)
            .map(|k| {
                assert_eq!(p.set_real(cfg.input, u), OK);
                assert_eq!(p.step(k as f64 * cfg.h, cfg.h), OK);
                p.get_real(cfg.output).1
            })
            .collect()
    }
    let sequential = [run(cfg, 1.0), run(cfg, -2.0)];
    let threaded = std::thread::scope(|s| {
        let a = s.spawn(|| run(cfg, 1.0));
        let b = s.spawn(|| run(cfg, -2.0));
        [a.join().unwrap(), b.join().unwrap()]
    });
    assert!(
        same_run(&threaded[0], &sequential[0]) && same_run(&threaded[1], &sequential[1]),
        "{}: threads differ from sequential runs: {threaded:?} vs {sequential:?}",
        cfg.label
    );
    1
}

/// The number of cases of each section of one run.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// (section, cases).
    pub sections: Vec<(&'static str, usize)>,
}

impl Report {
    /// All cases.
    pub fn total(&self) -> usize {
        self.sections.iter().map(|s| s.1).sum()
    }
}

/// Runs every section with [`Config::derive`]; panics at the first failing case.
pub fn run<M: CoSimModel>() -> Report {
    run_with(&Config::<M>::derive())
}

/// Runs every section with this configuration; panics at the first failing case.
pub fn run_with<M: CoSimModel>(cfg: &Config<M>) -> Report {
    type Section<M> = fn(&Config<M>) -> usize;
    let sections: [(&'static str, Section<M>); 13] = [
        ("every function in every state", state_matrix::<M>),
        (
            "not an instance: NULL, freed, foreign",
            not_an_instance::<M>,
        ),
        ("fmi2Instantiate arguments", instantiate_abuse::<M>),
        ("NULL arrays and slots", null_arrays::<M>),
        ("value rules", value_rules::<M>),
        ("more than 64 Booleans", many_booleans::<M>),
        ("DoStep arguments", stepping::<M>),
        ("bad serialized states", bad_states::<M>),
        ("FMU-state ownership", state_ownership::<M>),
        (
            "FMU states freed with the instance",
            states_freed_with_the_instance::<M>,
        ),
        ("logging", logging::<M>),
        ("Reset after Error", reset_after_error_is_a_fresh_start::<M>),
        ("two instances on two threads", two_threads::<M>),
    ];
    let mut report = Report::default();
    for (name, section) in sections {
        report.sections.push((name, section(cfg)));
    }
    println!("{}: {} conformance cases", cfg.label, report.total());
    report
}
