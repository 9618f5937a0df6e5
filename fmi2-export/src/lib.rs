//! One generic FMI 2.0 Co-Simulation export layer.
//!
//! A model crate describes its interface once as a [`ModelInfo`] table, implements the safe
//! [`CoSimModel`] trait, and invokes [`export_fmu!`]. This crate supplies everything else: the 34
//! `fmi2*` entry points, the state machine, value storage and get/set with per-variable rules,
//! logging, the clock of communication points, FMU state and its serialization, the GUID and the
//! modelDescription.xml.
//!
//! Layers, from the C ABI inwards:
//! 1. `export_fmu!` emits one `#[no_mangle] extern "C"` function per entry point that forwards to
//!    the generic function of the same name in [`ffi`] (the only module with `unsafe`).
//! 2. [`ffi`] checks pointers and lengths, wraps the call in `catch_unwind`, and calls a safe
//!    method of [`Instance`].
//! 3. [`Instance`] checks the state machine, applies the FMI rules, and calls the model.
//! 4. The model ([`CoSimModel`]) is plain Rust over its own data and the [`Values`] store.
#![deny(unsafe_code)]
#![deny(missing_docs)]

pub mod codec;
#[cfg(feature = "conformance")]
pub mod conformance;
pub mod description;
mod export3;
#[allow(unsafe_code, reason = "the FFI boundary: raw pointers from the host")]
pub mod ffi;
pub mod instance;
pub mod logging;
pub mod machine;
pub mod snapshot;
pub mod table;
pub mod uri;
pub mod values;

pub use codec::{StateError, StateReader, StateWriter};
pub use fmi2_sys;
pub use instance::Instance;
pub use logging::Logger;
/// Numbers in messages (`1e-300`, not three hundred digits), for the models' own messages too.
pub use model_description::Short;
pub use table::{
    BaseType, Causality, Dependencies, EnumTypeDecl, Experiment, Initial, ModelInfo, TableRow,
    UnitDecl, VarType, Variability, Variable, concat,
};
pub use values::Values;

use std::path::Path;

/// What the model may know about its run: the experiment setup and a way to log.
#[derive(Debug)]
pub struct Context<'a> {
    /// Relative tolerance from `fmi2SetupExperiment`, if the host defined one.
    pub tolerance: Option<f64>,
    /// Start time.
    pub start_time: f64,
    /// Stop time, if defined.
    pub stop_time: Option<f64>,
    /// The unzipped `resources/` directory, if the host passed a usable `file:` URI.
    pub resource_dir: Option<&'a Path>,
    /// The instance's logger.
    pub logger: &'a Logger,
}

/// A failure reported by the model: `fmi2Error` by default, `fmi2Discard` where the step could not
/// be completed but the instance is still sound.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    /// The reason, logged under `logStatusError` / `logStatusDiscard`.
    pub message: String,
    /// Return `fmi2Discard` instead of `fmi2Error`.
    pub discard: bool,
}

impl ModelError {
    /// An error: the instance must be reset or restored.
    pub fn error(message: impl Into<String>) -> Self {
        ModelError {
            message: message.into(),
            discard: false,
        }
    }

    /// A discard: the step was not completed.
    pub fn discard(message: impl Into<String>) -> Self {
        ModelError {
            message: message.into(),
            discard: true,
        }
    }
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// The contract between a model and the export layer (the Reference-FMUs split between `model.c`
/// and `fmi2Functions.c`, as a trait).
///
/// The layer owns the [`Values`] store: it applies start values, enforces who may set what and
/// when, and serves every get. The model reads its parameters and inputs from the store and writes
/// its outputs into it.
pub trait CoSimModel: Clone + Sized + 'static {
    /// The interface table.
    const INFO: ModelInfo;

    /// A fresh model, as right after instantiation (parameters come later, through the store).
    fn new() -> Self;

    /// Computes the initial state and the initial outputs from the current parameters and inputs.
    /// Called when initialization mode is left, and for getters in initialization mode after a
    /// change; it must therefore be repeatable.
    fn initialize(&mut self, values: &mut Values, ctx: &Context<'_>) -> Result<(), ModelError>;

    /// Advances from `t` to `t + h`, then writes the outputs at `t + h`. The inputs in `values` are
    /// held constant over the step, unless the FMU declares `max_input_derivative_order > 0`: then
    /// each continuous Real input is the polynomial [`Values::input_at`] of the derivatives the host
    /// set for this step (all zero, i.e. held, if it set none).
    fn do_step(
        &mut self,
        values: &mut Values,
        t: f64,
        h: f64,
        ctx: &Context<'_>,
    ) -> Result<(), ModelError>;

    /// Recomputes the outputs that depend directly on inputs (declared in their `dependencies`)
    /// after the host set inputs at a communication point, before it reads any output. Called by
    /// the layer only in *step complete*, once per batch of sets, and never for a model that keeps
    /// the default (which does nothing: every output is computed by `do_step`).
    fn update_outputs(&mut self, values: &mut Values) -> Result<(), ModelError> {
        let _ = values;
        Ok(())
    }

    /// Writes the model's own state (everything not in the store) for FMU-state serialization.
    fn save_state(&self, w: &mut StateWriter);

    /// Reads what [`CoSimModel::save_state`] wrote.
    fn load_state(&mut self, r: &mut StateReader<'_>) -> Result<(), StateError>;
}

/// Exports a [`CoSimModel`] as the 34 `fmi2*` C symbols of an FMI 2.0 Co-Simulation FMU.
///
/// Invoke it once, in the crate that is built as the `cdylib`:
/// `fmi2_export::export_fmu!(my_crate::MyModel);`
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        mod fmi2_exports {
            use super::*;
            use ::std::ffi::{c_char, c_int};
            use $crate::ffi;
            use $crate::fmi2_sys::*;
            type M = $model;

            // SAFETY (for every function below): the host calls these with the arguments the FMI 2.0
            // standard prescribes; `ffi` checks what can be checked (NULL, lengths) and documents the
            // rest at each dereference.
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                ffi::get_types_platform()
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                ffi::get_version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                on: fmi2Boolean,
                n: usize,
                cats: *const fmi2String,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::set_debug_logging::<M>(c, on, n, cats) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: fmi2String,
                ty: c_int,
                guid: fmi2String,
                res: fmi2String,
                f: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::instantiate::<M>(name, ty, guid, res, f, visible, logging_on) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                tol_def: fmi2Boolean,
                tol: fmi2Real,
                start: fmi2Real,
                stop_def: fmi2Boolean,
                stop: fmi2Real,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::setup_experiment::<M>(c, tol_def, tol, start, stop_def, stop) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::enter_initialization_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::exit_initialization_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::terminate::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::reset::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Real,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::get_real::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Integer,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::get_integer::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Boolean,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::get_boolean::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2String,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::get_string::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Real,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::set_real::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Integer,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::set_integer::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Boolean,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::set_boolean::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2String,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::set_string::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::get_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, s: fmi2FMUstate) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::set_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::free_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                s: fmi2FMUstate,
                size: *mut usize,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
                buf: *mut fmi2Byte,
                size: usize,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::serialize_fmu_state::<M>(c, s, buf, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                buf: *const fmi2Byte,
                size: usize,
                s: *mut fmi2FMUstate,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::deserialize_fmu_state::<M>(c, buf, size, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                _u: *const fmi2ValueReference,
                _nu: usize,
                _k: *const fmi2ValueReference,
                _nk: usize,
                _dk: *const fmi2Real,
                _du: *mut fmi2Real,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::unsupported::<M>(c, ffi::Unsupported::DirectionalDerivative) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                o: *const fmi2Integer,
                v: *const fmi2Real,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::set_real_input_derivatives::<M>(c, vr, n, o, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _o: *const fmi2Integer,
                _v: *mut fmi2Real,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::unsupported::<M>(c, ffi::Unsupported::OutputDerivatives) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                t: fmi2Real,
                h: fmi2Real,
                no_prior: fmi2Boolean,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::do_step::<M>(c, t, h, no_prior) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::unsupported::<M>(c, ffi::Unsupported::CancelStep) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                k: c_int,
                v: *mut c_int,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::get_status::<M>(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                k: c_int,
                v: *mut fmi2Real,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::get_real_status::<M>(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                k: c_int,
                v: *mut fmi2Integer,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::get_integer_status::<M>(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                k: c_int,
                v: *mut fmi2Boolean,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::get_boolean_status::<M>(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                k: c_int,
                v: *mut fmi2String,
            ) -> c_int {
                // SAFETY: the host's arguments are forwarded unchanged; `ffi` checks them.
                unsafe { ffi::get_string_status::<M>(c, k, v) }
            }
        }
    };
}
