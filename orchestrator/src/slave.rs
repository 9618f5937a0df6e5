//! A safe handle on one instance of an [`Fmu`]: calls by value reference (the stepping path)
//! and by name (setup, tests, sweeps). An FMI 3.0 instance is driven through the same calls, by
//! the value references of its scalar view (`fmi2_import::fmi3`).

use std::sync::Arc;

use fmi2_import::fmi3::{Fmi3FmuState, Fmi3Instance};
use fmi2_import::{FmiError, FmuState, Instance, LogSink, StepOutcome};
use model_description::BaseType;

use crate::error::SlaveError;
use crate::fmu::{Fmu, VariableInfo};
use crate::remote::client::{FmuInfo, HostedInstance};
use crate::remote::{HostOptions, Placement};
use crate::spec::Value;

/// One instantiated component. Dropping it frees the instance (`fmi2FreeInstance`, or the end
/// of its host process).
pub struct Slave {
    backend: Backend,
    fmu: Arc<Fmu>,
    /// Where its FMU's messages go; the master's own messages about it go there too.
    log: Arc<dyn LogSink>,
}

/// Where the instance lives; every call dispatches on it. The FMI 2.0 in-process instance is
/// kept inline and is the one variant the stepping path tests for; the others (an FMI 3.0
/// instance, a hosted one) are boxed behind the second variant, so that adding a kind of backend
/// costs the FMI 2.0 path nothing.
#[allow(
    clippy::large_enum_variant,
    reason = "the in-process instance is the stepping path: kept inline, no indirection per call"
)]
enum Backend {
    Local(Instance),
    Other(Box<Other>),
}

/// The backends off the FMI 2.0 in-process path.
#[allow(
    clippy::large_enum_variant,
    reason = "boxed as a whole behind Backend::Other"
)]
enum Other {
    /// An FMI 3.0 instance in this process, addressed by scalar-view value references.
    Local3(Fmi3Instance),
    Hosted(HostedInstance),
}

/// The backend by kind, for one match over all three (built inline, costs nothing).
enum Part<'a> {
    Local(&'a mut Instance),
    Local3(&'a mut Fmi3Instance),
    Hosted(&'a mut HostedInstance),
}

/// [`Part`] by shared reference.
enum PartRef<'a> {
    Local(&'a Instance),
    Local3(&'a Fmi3Instance),
    Hosted(&'a HostedInstance),
}

/// A saved FMU state of a [`Slave`] (`fmi2GetFMUstate`), in whichever process holds it.
#[derive(Debug)]
pub struct SlaveState(StateRepr);

#[derive(Debug)]
enum StateRepr {
    Local(FmuState),
    Local3(Fmi3FmuState),
    /// A state kept by the host process, by number.
    Hosted(u64),
}

impl std::fmt::Debug for Slave {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut s = f.debug_struct("Slave");
        match self.part_ref() {
            PartRef::Local(instance) => s.field("instance", instance),
            PartRef::Local3(instance) => s.field("instance", instance),
            PartRef::Hosted(hosted) => s.field("hosted", hosted),
        };
        s.field("fmu", &self.fmu).finish_non_exhaustive()
    }
}

/// Calls the same method on either backend.
macro_rules! dispatch {
    ($self:ident, $b:ident => $call:expr) => {
        match $self.part() {
            Part::Local($b) => $call,
            Part::Local3($b) => $call,
            Part::Hosted($b) => $call,
        }
    };
}

impl Slave {
    /// The backend by kind; the FMI 2.0 in-process test comes first.
    #[inline(always)]
    fn part(&mut self) -> Part<'_> {
        match &mut self.backend {
            Backend::Local(instance) => Part::Local(instance),
            Backend::Other(other) => match other.as_mut() {
                Other::Local3(instance) => Part::Local3(instance),
                Other::Hosted(hosted) => Part::Hosted(hosted),
            },
        }
    }

    /// [`Self::part`] by shared reference.
    #[inline(always)]
    fn part_ref(&self) -> PartRef<'_> {
        match &self.backend {
            Backend::Local(instance) => PartRef::Local(instance),
            Backend::Other(other) => match other.as_ref() {
                Other::Local3(instance) => PartRef::Local3(instance),
                Other::Hosted(hosted) => PartRef::Hosted(hosted),
            },
        }
    }

    /// `fmi2Instantiate` of `fmu` as Co-Simulation under `name`, with the model description's
    /// GUID and the unpacked resources URI; FMU messages go to `log`.
    pub fn instantiate(
        fmu: &Arc<Fmu>,
        name: &str,
        log: Arc<dyn LogSink>,
        logging_on: bool,
    ) -> Result<Slave, FmiError> {
        if let Some(routes) = fmu.fmi3_routes() {
            let library = fmu.fmi3_library().map_err(|error| FmiError::Host {
                instance: name.to_owned(),
                function: "fmi3InstantiateCoSimulation",
                detail: error.to_string(),
            })?;
            let instance = Fmi3Instance::instantiate(
                Arc::clone(library),
                name,
                &fmu.description().guid,
                &fmu.resources_path(),
                false,
                logging_on,
                Arc::clone(&log),
                Arc::clone(routes),
            )?;
            return Ok(Slave {
                backend: Backend::Other(Box::new(Other::Local3(instance))),
                fmu: Arc::clone(fmu),
                log,
            });
        }
        let library = fmu.library().map_err(|error| FmiError::Host {
            instance: name.to_owned(),
            function: "fmi2Instantiate",
            detail: error.to_string(),
        })?;
        let instance = Instance::instantiate(
            Arc::clone(library),
            name,
            &fmu.description().guid,
            &fmu.resources_uri(),
            false,
            logging_on,
            Arc::clone(&log),
        )?;
        Ok(Slave {
            backend: Backend::Local(instance),
            fmu: Arc::clone(fmu),
            log,
        })
    }

    /// Instantiates `fmu` where `placement` says: in this process, or in a host process (local
    /// or remote, see [`crate::remote`]) behind the same calls.
    pub fn instantiate_at(
        fmu: &Arc<Fmu>,
        name: &str,
        log: Arc<dyn LogSink>,
        logging_on: bool,
        placement: &Placement,
        options: &HostOptions,
    ) -> Result<Slave, FmiError> {
        if *placement == Placement::InProcess {
            return Self::instantiate(fmu, name, log, logging_on);
        }
        let uri = fmu.resources_uri();
        let info = FmuInfo {
            archive: fmu.path(),
            unpacked: fmu.unpacked_dir(),
            resources_uri: &uri,
            model_identifier: fmu.model_identifier(),
            guid: &fmu.description().guid,
        };
        let hosted =
            HostedInstance::start(placement, info, name, Arc::clone(&log), logging_on, options)?;
        Ok(Slave {
            backend: Backend::Other(Box::new(Other::Hosted(hosted))),
            fmu: Arc::clone(fmu),
            log,
        })
    }

    /// Where the instance runs.
    pub fn placement(&self) -> Placement {
        match self.part_ref() {
            PartRef::Local(_) | PartRef::Local3(_) => Placement::InProcess,
            PartRef::Hosted(hosted) => hosted.placement().clone(),
        }
    }

    /// Whether the instance runs in a host process (its calls time out there, not in the
    /// master's watchdog).
    pub fn is_hosted(&self) -> bool {
        matches!(self.part_ref(), PartRef::Hosted(_))
    }

    /// What ends a hosted instance's call from another thread (see
    /// [`watchdog::InterruptWatch`](crate::watchdog)); `None` in process, where nothing can.
    pub(crate) fn canceller(&self) -> Option<crate::remote::client::Canceller> {
        match self.part_ref() {
            PartRef::Hosted(hosted) => hosted.canceller(),
            PartRef::Local(_) | PartRef::Local3(_) => None,
        }
    }

    /// The call timeout of a hosted instance (none for an in-process one: see
    /// [`Simulation::set_call_timeout`](crate::Simulation::set_call_timeout)).
    pub fn set_call_timeout(&mut self, timeout: Option<std::time::Duration>) {
        if let Part::Hosted(hosted) = self.part() {
            hosted.set_call_timeout(timeout);
        }
    }

    /// Where the messages of this instance go.
    pub fn log_sink(&self) -> &Arc<dyn LogSink> {
        &self.log
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        match self.part_ref() {
            PartRef::Local(instance) => instance.name(),
            PartRef::Local3(instance) => instance.name(),
            PartRef::Hosted(hosted) => hosted.name(),
        }
    }

    /// The FMU this is an instance of.
    pub fn fmu(&self) -> &Arc<Fmu> {
        &self.fmu
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), FmiError> {
        dispatch!(self, b => b.setup_experiment(tolerance, start, stop))
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<(), FmiError> {
        dispatch!(self, b => b.enter_initialization_mode())
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<(), FmiError> {
        dispatch!(self, b => b.exit_initialization_mode())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), FmiError> {
        dispatch!(self, b => b.terminate())
    }

    /// `fmi2Reset`: back to the state right after instantiation (start values as declared).
    pub fn reset(&mut self) -> Result<(), FmiError> {
        dispatch!(self, b => b.reset())
    }

    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = true)`.
    #[inline(always)]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, FmiError> {
        dispatch!(self, b => b.do_step(t, h, true))
    }

    /// Starts `fmi2DoStep` of a hosted instance without waiting for it (other hosts step
    /// meanwhile); [`end_step`](Self::end_step) collects the outcome. An in-process instance
    /// steps at once and `end_step` returns its outcome.
    pub(crate) fn begin_step(&mut self, t: f64, h: f64) -> Result<(), FmiError> {
        match self.part() {
            Part::Hosted(hosted) => hosted.begin_step(t, h, true),
            Part::Local(_) | Part::Local3(_) => Err(FmiError::Argument {
                instance: self.name().to_owned(),
                function: "fmi2DoStep",
                detail: "begin_step is for hosted instances; step an in-process one with do_step"
                    .to_owned(),
            }),
        }
    }

    /// The outcome of the step [`begin_step`](Self::begin_step) started.
    pub(crate) fn end_step(&mut self) -> Result<StepOutcome, FmiError> {
        match self.part() {
            Part::Hosted(hosted) => hosted.end_step(),
            Part::Local(_) | Part::Local3(_) => Err(FmiError::Argument {
                instance: self.name().to_owned(),
                function: "fmi2DoStep",
                detail: "end_step is for hosted instances".to_owned(),
            }),
        }
    }

    /// `fmi2GetReal` by value reference.
    #[inline(always)]
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), FmiError> {
        dispatch!(self, b => b.get_real(vrs, out))
    }

    /// `fmi2SetReal` by value reference.
    #[inline(always)]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        dispatch!(self, b => b.set_real(vrs, values))
    }

    /// Whether [`Slave::set_real_input_derivatives`] reaches the FMU: it is FMI 2.0 and declares
    /// `canInterpolateInputs`, wherever it runs (the host protocol carries the derivatives, so a
    /// hosted FMU is stepped with the same inputs as an in-process one). FMI 3.0 Co-Simulation
    /// has no input derivatives.
    pub fn can_interpolate_inputs(&self) -> bool {
        let fmi2 = match self.part_ref() {
            PartRef::Local(_) => true,
            PartRef::Local3(_) => false,
            // The host runs the FMU the master opened, of the same FMI version.
            PartRef::Hosted(_) => !self.fmu.is_fmi3(),
        };
        fmi2 && self
            .fmu
            .description()
            .co_simulation
            .as_ref()
            .is_some_and(|cs| cs.can_interpolate_inputs)
    }

    /// `fmi2SetRealInputDerivatives` (see [`Slave::can_interpolate_inputs`]), answered now.
    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), FmiError> {
        self.input_derivatives(vrs, orders, values, false)
    }

    /// `fmi2SetRealInputDerivatives` of connected inputs (see [`stage_real`](Self::stage_real)):
    /// a hosted instance's travel with its step, which stays one round trip.
    #[inline(always)]
    pub(crate) fn stage_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), FmiError> {
        self.input_derivatives(vrs, orders, values, true)
    }

    /// `fmi2SetRealInputDerivatives`, for a hosted instance sent now or (`staged`) with its next
    /// call that needs an answer.
    #[inline(always)]
    fn input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
        staged: bool,
    ) -> Result<(), FmiError> {
        match self.part() {
            Part::Local(instance) => instance.set_real_input_derivatives(vrs, orders, values),
            Part::Local3(instance) => Err(no_input_derivatives(instance.name())),
            Part::Hosted(hosted) => hosted.set_real_input_derivatives(vrs, orders, values, staged),
        }
    }

    /// `fmi2SetReal` of connected inputs: made now in-process; for a hosted instance sent with
    /// its next call that needs an answer (the step), whose error it then is.
    #[inline(always)]
    pub(crate) fn stage_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        match self.part() {
            Part::Local(instance) => instance.set_real(vrs, values),
            Part::Local3(instance) => instance.set_real(vrs, values),
            Part::Hosted(hosted) => hosted.stage_real(vrs, values),
        }
    }

    /// `fmi2GetInteger` by value reference.
    #[inline(always)]
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), FmiError> {
        dispatch!(self, b => b.get_integer(vrs, out))
    }

    /// `fmi2SetInteger` by value reference.
    #[inline(always)]
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmiError> {
        match self.part() {
            Part::Local(instance) => instance.set_integer(vrs, values),
            Part::Local3(instance) => instance.set_integer(vrs, values),
            Part::Hosted(hosted) => hosted.set_integer(vrs, values, false),
        }
    }

    /// `fmi2SetInteger` of connected inputs (see [`stage_real`](Self::stage_real)).
    #[inline(always)]
    pub(crate) fn stage_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmiError> {
        match self.part() {
            Part::Local(instance) => instance.set_integer(vrs, values),
            Part::Local3(instance) => instance.set_integer(vrs, values),
            Part::Hosted(hosted) => hosted.set_integer(vrs, values, true),
        }
    }

    /// `fmi2GetBoolean` by value reference.
    #[inline(always)]
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), FmiError> {
        dispatch!(self, b => b.get_boolean(vrs, out))
    }

    /// `fmi2SetBoolean` by value reference.
    #[inline(always)]
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmiError> {
        match self.part() {
            Part::Local(instance) => instance.set_boolean(vrs, values),
            Part::Local3(instance) => instance.set_boolean(vrs, values),
            Part::Hosted(hosted) => hosted.set_boolean(vrs, values, false),
        }
    }

    /// `fmi2SetBoolean` of connected inputs (see [`stage_real`](Self::stage_real)).
    #[inline(always)]
    pub(crate) fn stage_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmiError> {
        match self.part() {
            Part::Local(instance) => instance.set_boolean(vrs, values),
            Part::Local3(instance) => instance.set_boolean(vrs, values),
            Part::Hosted(hosted) => hosted.set_boolean(vrs, values, true),
        }
    }

    /// `fmi2GetString` by value reference.
    pub fn get_string(&mut self, vrs: &[u32], out: &mut [String]) -> Result<(), FmiError> {
        dispatch!(self, b => b.get_string(vrs, out))
    }

    /// `fmi2SetString` by value reference.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmiError> {
        dispatch!(self, b => b.set_string(vrs, values))
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Result<VariableInfo, SlaveError> {
        self.fmu
            .variable(name)
            .ok_or_else(|| SlaveError::UnknownVariable {
                instance: self.name().to_owned(),
                variable: name.to_owned(),
            })
    }

    /// Reads the variable called `name` (name lookup: not for the stepping path).
    pub fn get(&mut self, name: &str) -> Result<Value, SlaveError> {
        let variable = self.variable(name)?;
        let vr = [variable.vr];
        Ok(match variable.base_type {
            BaseType::Real => {
                let mut out = [0.0];
                self.get_real(&vr, &mut out)?;
                Value::Real(out[0])
            }
            BaseType::Integer => {
                let mut out = [0];
                self.get_integer(&vr, &mut out)?;
                Value::Integer(out[0])
            }
            BaseType::Boolean => {
                let mut out = [false];
                self.get_boolean(&vr, &mut out)?;
                Value::Boolean(out[0])
            }
            BaseType::String => {
                let mut out = [String::new()];
                self.get_string(&vr, &mut out)?;
                let [text] = out;
                Value::String(text)
            }
        })
    }

    /// Writes the variable called `name`. An Integer value is accepted for a Real variable.
    pub fn set(&mut self, name: &str, value: &Value) -> Result<(), SlaveError> {
        let variable = self.variable(name)?;
        let vr = [variable.vr];
        match (variable.base_type, value) {
            (BaseType::Real, Value::Real(x)) => self.set_real(&vr, &[*x])?,
            (BaseType::Real, Value::Integer(i)) => self.set_real(&vr, &[f64::from(*i)])?,
            (BaseType::Integer, Value::Integer(i)) => self.set_integer(&vr, &[*i])?,
            (BaseType::Boolean, Value::Boolean(b)) => self.set_boolean(&vr, &[*b])?,
            (BaseType::String, Value::String(s)) => self.set_string(&vr, &[s.as_str()])?,
            (expected, given) => {
                return Err(SlaveError::TypeMismatch {
                    instance: self.name().to_owned(),
                    variable: name.to_owned(),
                    expected,
                    given: value_type_name(given),
                });
            }
        }
        Ok(())
    }

    /// `fmi2GetFMUstate`.
    pub fn get_state(&mut self) -> Result<SlaveState, FmiError> {
        Ok(SlaveState(match self.part() {
            Part::Local(instance) => StateRepr::Local(instance.get_fmu_state()?),
            Part::Local3(instance) => StateRepr::Local3(instance.get_fmu_state()?),
            Part::Hosted(hosted) => StateRepr::Hosted(hosted.get_fmu_state()?),
        }))
    }

    /// `fmi2GetFMUstate` into `state`, a state this slave saved before, overwriting it: the
    /// coupling loop saves every consumer's state every step, and an in-process FMU overwrites
    /// its state in place (FMI 2.0 and 3.0 allow it) instead of one being freed and allocated.
    ///
    /// A hosted instance frees the old state in its host and saves a new one, whose number
    /// `state` then holds: the host protocol has no in-place save, and each call is a round
    /// trip to another process anyway. If the save fails, `state` may be unusable (restoring
    /// it is an error), as after any failed `fmi2GetFMUstate`.
    pub fn save_state_into(&mut self, state: &mut SlaveState) -> Result<(), FmiError> {
        match (self.part(), &mut state.0) {
            (Part::Local(instance), StateRepr::Local(state)) => instance.get_fmu_state_into(state),
            (Part::Local3(instance), StateRepr::Local3(state)) => {
                instance.get_fmu_state_into(state)
            }
            (Part::Hosted(hosted), StateRepr::Hosted(id)) => {
                hosted.free_fmu_state(*id)?;
                *id = hosted.get_fmu_state()?;
                Ok(())
            }
            _ => Err(self.foreign_state("fmi2GetFMUstate")),
        }
    }

    /// `fmi2SetFMUstate`.
    pub fn set_state(&mut self, state: &SlaveState) -> Result<(), FmiError> {
        match (self.part(), &state.0) {
            (Part::Local(instance), StateRepr::Local(state)) => instance.set_fmu_state(state),
            (Part::Local3(instance), StateRepr::Local3(state)) => instance.set_fmu_state(state),
            (Part::Hosted(hosted), StateRepr::Hosted(id)) => hosted.set_fmu_state(*id),
            _ => Err(self.foreign_state("fmi2SetFMUstate")),
        }
    }

    /// `fmi2FreeFMUstate`.
    pub fn free_state(&mut self, state: SlaveState) -> Result<(), FmiError> {
        match (self.part(), state.0) {
            (Part::Local(instance), StateRepr::Local(state)) => instance.free_fmu_state(state),
            (Part::Local3(instance), StateRepr::Local3(state)) => instance.free_fmu_state(state),
            (Part::Hosted(hosted), StateRepr::Hosted(id)) => hosted.free_fmu_state(id),
            _ => Err(self.foreign_state("fmi2FreeFMUstate")),
        }
    }

    /// `fmi2SerializeFMUstate`.
    pub fn serialize_state(&mut self, state: &SlaveState) -> Result<Vec<u8>, FmiError> {
        match (self.part(), &state.0) {
            (Part::Local(instance), StateRepr::Local(state)) => instance.serialize_fmu_state(state),
            (Part::Local3(instance), StateRepr::Local3(state)) => {
                instance.serialize_fmu_state(state)
            }
            (Part::Hosted(hosted), StateRepr::Hosted(id)) => hosted.serialize_fmu_state(*id),
            _ => Err(self.foreign_state("fmi2SerializeFMUstate")),
        }
    }

    /// `fmi2DeSerializeFMUstate`.
    pub fn deserialize_state(&mut self, bytes: &[u8]) -> Result<SlaveState, FmiError> {
        Ok(SlaveState(match self.part() {
            Part::Local(instance) => StateRepr::Local(instance.deserialize_fmu_state(bytes)?),
            Part::Local3(instance) => StateRepr::Local3(instance.deserialize_fmu_state(bytes)?),
            Part::Hosted(hosted) => StateRepr::Hosted(hosted.deserialize_fmu_state(bytes)?),
        }))
    }

    fn foreign_state(&self, function: &'static str) -> FmiError {
        FmiError::Argument {
            instance: self.name().to_owned(),
            function,
            detail: "the state was saved by an instance in another process or of another FMI \
                     version"
                .to_owned(),
        }
    }
}

/// The refusal of `fmi2SetRealInputDerivatives` by an FMI 3.0 instance, in the master's process
/// or in a host (so that both give the same error).
pub(crate) fn no_input_derivatives(instance: &str) -> FmiError {
    FmiError::Argument {
        instance: instance.to_owned(),
        function: "fmi2SetRealInputDerivatives",
        detail: "an FMI 3.0 instance has no input derivatives (FMI 3.0 Co-Simulation defines none)"
            .to_owned(),
    }
}

/// `"Real"`, `"Integer"`, `"Boolean"` or `"String"`.
pub(crate) fn value_type_name(value: &Value) -> &'static str {
    match value {
        Value::Real(_) => "Real",
        Value::Integer(_) => "Integer",
        Value::Boolean(_) => "Boolean",
        Value::String(_) => "String",
    }
}
