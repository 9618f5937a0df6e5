//! What each `fmi3*` symbol does, over the same [`Instance`] as the FMI 2.0 entry points.
//!
//! FMI 3.0 changes the C surface, not the model: instantiation takes a native resource path and
//! a plain log callback, EnterInitializationMode takes the experiment that FMI 2.0 passed to
//! SetupExperiment, get/set come per FMI 3.0 type with a separate value count, and DoStep reports
//! the last successful time and termination through out-parameters. The instance, its state
//! machine, value store, clock and FMU-state registry are the FMI 2.0 ones, so both views of one
//! model behave the same and compute the same numbers.
//!
//! Value references: FMI 3.0 numbers all variables together, so a variable's FMI 3.0 reference is
//! its position in the model's table ([`crate::ModelInfo::fmi3_variable`]); each call translates
//! the references it gets into the per-type FMI 2.0 references of the value store, and checks that
//! every one names a variable of the function's type. The translation uses a stack buffer for up
//! to [`STACK_REFS`] references, so a co-simulation step allocates nothing.
//!
//! What these FMUs do not have (arrays, clocks, event mode, configuration mode, Model Exchange,
//! Scheduled Execution, derivatives, the other numeric types) is refused with `fmi3Error` and a
//! logged reason.

use super::{null_argument, slice, slice_mut, string, with};
use crate::CoSimModel;
use crate::instance::{Fault, Instance};
use crate::logging::{Category, Logger};
use crate::machine::{Api, Func};
use crate::table::Fmi3Type;
use fmi2_sys::fmi2Status;
use fmi2_sys::fmi3::*;
use std::ffi::{CString, c_char, c_int};
use std::panic::catch_unwind;
use std::path::PathBuf;

/// Up to this many value references per call are translated on the stack.
pub const STACK_REFS: usize = 64;

/// `fmi3GetVersion`.
pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// `fmi3InstantiateCoSimulation`: returns NULL (after logging the reason, if a logger was given) on
/// failure.
///
/// # Safety
/// Arguments as in the FMI 3.0 standard: strings NULL or NUL-terminated; `log` NULL or a function
/// that stays callable with `env` for the instance's life.
#[allow(clippy::too_many_arguments, reason = "the FMI 3.0 prototype")]
pub unsafe fn instantiate_co_simulation<M: CoSimModel>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    _required_intermediate_variables: *const fmi3ValueReference,
    n_required_intermediate_variables: usize,
    env: fmi3InstanceEnvironment,
    log: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    let result = catch_unwind(|| {
        // SAFETY: NULL or NUL-terminated, per the standard.
        let name = unsafe { string(instance_name) };
        let name_c = CString::new(name.unwrap_or("")).unwrap_or_default();
        let logger = Logger::new_fmi3(env, log, name_c, logging_on != 0);
        let fail = |logger: &Logger, msg: String| {
            logger.log(
                fmi2Status::fmi2Error,
                Category::StatusError,
                &format!("fmi3InstantiateCoSimulation: {msg}"),
            );
            std::ptr::null_mut()
        };
        if name.is_none_or(|n| n.trim().is_empty()) {
            return fail(&logger, "instanceName is NULL, empty or not UTF-8".into());
        }
        if event_mode_used != 0 {
            return fail(
                &logger,
                format!(
                    "eventModeUsed requested, but {} declares hasEventMode=\"false\"",
                    M::INFO.model_identifier
                ),
            );
        }
        if n_required_intermediate_variables > 0 {
            return fail(
                &logger,
                format!(
                    "{n_required_intermediate_variables} intermediate variables requested, but {} \
                     declares providesIntermediateUpdate=\"false\"",
                    M::INFO.model_identifier
                ),
            );
        }
        // SAFETY: NULL or NUL-terminated, per the standard.
        let Some(token) = (unsafe { string(instantiation_token) }) else {
            return fail(&logger, "instantiationToken is NULL".into());
        };
        // SAFETY: NULL or NUL-terminated, per the standard.
        let resource_dir = match unsafe { string(resource_path) } {
            Some(p) if std::path::Path::new(p).is_dir() => Some(PathBuf::from(p)),
            Some(p) => {
                logger.event(&format!("resourcePath {p:?} not used: not a directory"));
                None
            }
            None => None,
        };
        // The instance takes `logger`; a refusal is logged through a second one, as in FMI 2.0
        // (and, as every FMI 3.0 message, only with loggingOn).
        let status_logger = Logger::new_fmi3(
            env,
            log,
            CString::new(name.unwrap_or("")).unwrap_or_default(),
            logging_on != 0,
        );
        match Instance::<M>::new(logger, token, resource_dir) {
            Ok(inst) => super::Slot::into_raw(inst.through(Api::Fmi3)),
            Err(msg) => fail(
                &status_logger,
                msg.replacen("wrong GUID", "wrong instantiationToken", 1),
            ),
        }
    });
    result.unwrap_or(std::ptr::null_mut())
}

/// `fmi3InstantiateModelExchange` and `fmi3InstantiateScheduledExecution`: these FMUs implement
/// Co-Simulation only, so the call logs why and returns NULL.
///
/// # Safety
/// `instance_name` NULL or NUL-terminated; `log` NULL or callable with `env` during the call.
/// Logged only with `logging_on`, as every FMI 3.0 message.
pub unsafe fn instantiate_other<M: CoSimModel>(
    interface: &str,
    instance_name: fmi3String,
    logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log: fmi3LogMessageCallback,
) -> fmi3Instance {
    let _ = catch_unwind(|| {
        // SAFETY: NULL or NUL-terminated, per the standard.
        let name = unsafe { string(instance_name) }.unwrap_or("");
        let logger = Logger::new_fmi3(
            env,
            log,
            CString::new(name).unwrap_or_default(),
            logging_on != 0,
        );
        logger.log(
            fmi2Status::fmi2Error,
            Category::StatusError,
            &format!(
                "fmi3Instantiate{interface}: {} implements Co-Simulation only",
                M::INFO.model_identifier
            ),
        );
    });
    std::ptr::null_mut()
}

/// `fmi3SetDebugLogging`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `categories` NULL or valid for `n` strings.
pub unsafe fn set_debug_logging<M: CoSimModel>(
    c: fmi3Instance,
    on: fmi3Boolean,
    n: usize,
    categories: *const fmi3String,
) -> c_int {
    // SAFETY: the FMI 2.0 shim has the same contract; only the boolean's width differs.
    unsafe { super::set_debug_logging::<M>(c, c_int::from(on != 0), n, categories) }
}

/// `fmi3EnterInitializationMode`: FMI 2.0's SetupExperiment and EnterInitializationMode in one.
///
/// # Safety
/// `c` is NULL or a live instance of `M`.
pub unsafe fn enter_initialization_mode<M: CoSimModel>(
    c: fmi3Instance,
    tolerance_defined: fmi3Boolean,
    tolerance: fmi3Float64,
    start: fmi3Float64,
    stop_defined: fmi3Boolean,
    stop: fmi3Float64,
) -> c_int {
    let tol = (tolerance_defined != 0).then_some(tolerance);
    let stop = (stop_defined != 0).then_some(stop);
    // SAFETY: instance contract forwarded.
    unsafe {
        with::<M>(c, "fmi3EnterInitializationMode", |inst| {
            match inst.setup_experiment(tol, start, stop) {
                fmi2Status::fmi2OK => inst.enter_initialization_mode(),
                failed => failed,
            }
        })
    }
}

/// A function of a capability these FMUs do not declare: `fmi3Error` with the reason logged.
///
/// # Safety
/// `c` is NULL or a live instance of `M`.
pub unsafe fn refuse<M: CoSimModel>(c: fmi3Instance, function: &str, what: &str) -> c_int {
    // SAFETY: instance contract forwarded.
    unsafe {
        with::<M>(c, function, |inst| {
            let fault = Fault::error(format!(
                "{what} is not supported by {}",
                M::INFO.model_identifier
            ));
            if inst.state() == crate::machine::State::Fatal {
                return fmi2Status::fmi2Fatal;
            }
            inst.fail(function, fault)
        })
    }
}

/// The FMI 2.0 reference of the variable `vr` names, if it is of type `want`.
fn resolve<M: CoSimModel>(vr: u32, want: Fmi3Type) -> Result<u32, Fault> {
    match M::INFO.fmi3_variable(vr) {
        Some(v) if v.ty.fmi3() == want => Ok(v.vr),
        Some(v) => Err(Fault::error(format!(
            "value reference {vr} is {} ({}), not a {} variable",
            v.name,
            v.ty.fmi3().element(),
            want.element()
        ))),
        None => Err(Fault::error(format!("unknown value reference {vr}"))),
    }
}

/// A buffer of `n` values: on the stack up to [`STACK_REFS`], else on the heap. A heap buffer
/// that cannot be had is a fault, not an abort of the host (a count of 2^31 would otherwise end
/// the process in the allocator, where no `catch_unwind` reaches).
fn scratch<T: Copy + Default, R>(n: usize, f: impl FnOnce(&mut [T]) -> R) -> Result<R, Fault> {
    if n <= STACK_REFS {
        let mut stack = [T::default(); STACK_REFS];
        return Ok(f(&mut stack[..n]));
    }
    let mut heap = Vec::new();
    heap.try_reserve_exact(n).map_err(|_| {
        Fault::error(format!(
            "cannot allocate a buffer of {n} values ({} bytes)",
            n.saturating_mul(std::mem::size_of::<T>())
        ))
    })?;
    heap.resize(n, T::default());
    Ok(f(&mut heap))
}

/// Translates `vrs` (all of type `want`) into FMI 2.0 references and runs `f` on them; a reference
/// of another type is an error of the `kind` call (checked against the state machine first).
fn translated<M: CoSimModel>(
    inst: &mut Instance<M>,
    kind: Func,
    vrs: &[u32],
    want: Fmi3Type,
    f: impl FnOnce(&mut Instance<M>, &[u32]) -> fmi2Status,
) -> fmi2Status {
    if vrs.len() > STACK_REFS {
        // Every reference is checked before a buffer the size of the call is taken, so that a
        // bad count is refused at its first bad reference, not in the allocator.
        if let Some(fault) = vrs.iter().find_map(|vr| resolve::<M>(*vr, want).err()) {
            return inst.call(kind, |_| Err(fault));
        }
    }
    let done = scratch(vrs.len(), |refs: &mut [u32]| {
        for (r, vr) in refs.iter_mut().zip(vrs) {
            match resolve::<M>(*vr, want) {
                Ok(v) => *r = v,
                Err(fault) => return inst.call(kind, |_| Err(fault)),
            }
        }
        f(inst, refs)
    });
    done.unwrap_or_else(|fault| inst.call(kind, |_| Err(fault)))
}

/// The array arguments of an `fmi3Get*`/`fmi3Set*` call: these FMUs have scalars only, so the number
/// of values must equal the number of references.
fn scalar_count<M: CoSimModel>(
    inst: &mut Instance<M>,
    kind: Func,
    n_refs: usize,
    n_values: usize,
) -> Result<(), fmi2Status> {
    if n_refs == n_values {
        return Ok(());
    }
    Err(inst.call(kind, |_| {
        Err(Fault::error(format!(
            "nValues = {n_values} but nValueReferences = {n_refs}: every variable of {} is a \
             scalar",
            M::INFO.model_identifier
        )))
    }))
}

/// Defines `fmi3Get<T>` for a type the tables have: check the arrays, translate, get.
macro_rules! getter {
    ($(#[$doc:meta])* $name:ident, $cty:ty, $ty:expr, $fname:literal, |$inst:ident, $refs:ident, $out:ident| $get:expr) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// `c` is NULL or a live instance of `M`; `vr` NULL or valid for `n` references, `value`
        /// NULL or valid for `n_values` values.
        pub unsafe fn $name<M: CoSimModel>(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            n: usize,
            value: *mut $cty,
            n_values: usize,
        ) -> c_int {
            // SAFETY: instance and array contracts forwarded from the host.
            unsafe {
                with::<M>(c, $fname, |inst| {
                    let (Some(vrs), Some($out)) = (slice(vr, n), slice_mut(value, n_values)) else {
                        return null_argument(inst, $fname, "valueReferences or values");
                    };
                    if let Err(status) = scalar_count(inst, Func::Get, n, n_values) {
                        return status;
                    }
                    translated(inst, Func::Get, vrs, $ty, |$inst, $refs| $get)
                })
            }
        }
    };
}

/// Defines `fmi3Set<T>` for a type the tables have: check the arrays, translate, set.
macro_rules! setter {
    ($(#[$doc:meta])* $name:ident, $cty:ty, $ty:expr, $fname:literal, |$inst:ident, $refs:ident, $vals:ident| $set:expr) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// `c` is NULL or a live instance of `M`; `vr` NULL or valid for `n` references, `value`
        /// NULL or valid for `n_values` values.
        pub unsafe fn $name<M: CoSimModel>(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            n: usize,
            value: *const $cty,
            n_values: usize,
        ) -> c_int {
            // SAFETY: instance and array contracts forwarded from the host.
            unsafe {
                with::<M>(c, $fname, |inst| {
                    let (Some(vrs), Some($vals)) = (slice(vr, n), slice(value, n_values)) else {
                        return null_argument(inst, $fname, "valueReferences or values");
                    };
                    if let Err(status) = scalar_count(inst, Func::Set, n, n_values) {
                        return status;
                    }
                    translated(inst, Func::Set, vrs, $ty, |$inst, $refs| $set)
                })
            }
        }
    };
}

getter!(
    /// `fmi3GetFloat64`.
    get_float64, fmi3Float64, Fmi3Type::Float64, "fmi3GetFloat64",
    |inst, refs, out| inst.get_real(refs, out)
);
getter!(
    /// `fmi3GetInt32`.
    get_int32, fmi3Int32, Fmi3Type::Int32, "fmi3GetInt32",
    |inst, refs, out| inst.get_integer(refs, out)
);
getter!(
    /// `fmi3GetInt64`: the enumerations (FMI 3.0 gives them 64-bit values).
    get_int64, fmi3Int64, Fmi3Type::Enumeration, "fmi3GetInt64",
    |inst, refs, out| scratch(refs.len(), |items: &mut [i32]| {
        let status = inst.get_integer(refs, items);
        if status == fmi2Status::fmi2OK {
            for (o, item) in out.iter_mut().zip(items.iter()) {
                *o = i64::from(*item);
            }
        }
        status
    })
    .unwrap_or_else(|fault| inst.call(Func::Get, |_| Err(fault)))
);
getter!(
    /// `fmi3GetBoolean`: writes 0 or 1 into each byte.
    get_boolean, fmi3Boolean, Fmi3Type::Boolean, "fmi3GetBoolean",
    |inst, refs, out| inst.get_boolean_c(refs, out)
);
setter!(
    /// `fmi3SetFloat64`.
    set_float64, fmi3Float64, Fmi3Type::Float64, "fmi3SetFloat64",
    |inst, refs, vals| inst.set_real(refs, vals)
);
setter!(
    /// `fmi3SetInt32`.
    set_int32, fmi3Int32, Fmi3Type::Int32, "fmi3SetInt32",
    |inst, refs, vals| inst.set_integer(refs, vals)
);
setter!(
    /// `fmi3SetInt64`: the enumerations; a value outside the item range is refused with the
    /// others, before any is applied.
    set_int64, fmi3Int64, Fmi3Type::Enumeration, "fmi3SetInt64",
    |inst, refs, vals| scratch(refs.len(), |items: &mut [i32]| {
        for (item, v) in items.iter_mut().zip(vals) {
            let Ok(narrow) = i32::try_from(*v) else {
                return inst.call(Func::Set, |_| {
                    Err(Fault::error(format!("{v} is not an item of any enumeration of {}", M::INFO.model_identifier)))
                });
            };
            *item = narrow;
        }
        inst.set_integer(refs, items)
    })
    .unwrap_or_else(|fault| inst.call(Func::Set, |_| Err(fault)))
);
setter!(
    /// `fmi3SetBoolean`: any non-zero byte is true.
    set_boolean, fmi3Boolean, Fmi3Type::Boolean, "fmi3SetBoolean",
    |inst, refs, vals| inst.set_boolean_c(refs, vals)
);

/// `fmi3Get*`/`fmi3Set*` of a type these FMUs have no variables of (String, Float32, the other
/// integer types, Binary, Clock): no references is a no-op, any reference is an error naming it.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `vr` NULL or valid for `n` references.
pub unsafe fn no_such_type<M: CoSimModel>(
    c: fmi3Instance,
    set: bool,
    vr: *const fmi3ValueReference,
    n: usize,
    type_name: &str,
) -> c_int {
    let kind = if set { Func::Set } else { Func::Get };
    // SAFETY: instance and array contracts forwarded.
    unsafe {
        with::<M>(c, kind.name_in(Api::Fmi3), |inst| {
            let Some(vrs) = slice(vr, n) else {
                return null_argument(inst, kind.name_in(Api::Fmi3), "valueReferences");
            };
            inst.call(kind, |_| match vrs.first() {
                None => Ok(fmi2Status::fmi2OK),
                Some(vr) => Err(match M::INFO.fmi3_variable(*vr) {
                    Some(v) => Fault::error(format!(
                        "value reference {vr} is {} ({}), not a {type_name} variable",
                        v.name,
                        v.ty.fmi3().element()
                    )),
                    None => Fault::error(format!("unknown value reference {vr}")),
                }),
            })
        })
    }
}

/// `fmi3DoStep`: the step of FMI 2.0, and what FMI 2.0 reports through GetStatus written to the
/// out-parameters (these FMUs never need event handling or return early).
///
/// # Safety
/// `c` is NULL or a live instance of `M`; each out-pointer NULL or writable.
#[allow(clippy::too_many_arguments, reason = "the FMI 3.0 prototype")]
pub unsafe fn do_step<M: CoSimModel>(
    c: fmi3Instance,
    t: fmi3Float64,
    h: fmi3Float64,
    _no_set_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> c_int {
    // SAFETY: instance and out-pointer contracts forwarded.
    unsafe {
        with::<M>(c, "fmi3DoStep", |inst| {
            let (Some(event), Some(terminate), Some(early), Some(last)) = (
                event_handling_needed.as_mut(),
                terminate_simulation.as_mut(),
                early_return.as_mut(),
                last_successful_time.as_mut(),
            ) else {
                return null_argument(inst, "fmi3DoStep", "an out-parameter");
            };
            let status = inst.do_step(t, h);
            let (reached, terminated) = inst.step_report();
            *event = FMI3_FALSE;
            *early = FMI3_FALSE;
            *terminate = if terminated { FMI3_TRUE } else { FMI3_FALSE };
            *last = reached;
            status
        })
    }
}

/// `fmi3GetFMUState`.
///
/// # Safety
/// As [`super::get_fmu_state`].
pub unsafe fn get_fmu_state<M: CoSimModel>(c: fmi3Instance, s: *mut fmi3FMUState) -> c_int {
    // SAFETY: the same contract; fmi3FMUState and fmi2FMUstate are both `void*`.
    unsafe { super::get_fmu_state::<M>(c, s) }
}

/// `fmi3SetFMUState`.
///
/// # Safety
/// As [`super::set_fmu_state`].
pub unsafe fn set_fmu_state<M: CoSimModel>(c: fmi3Instance, s: fmi3FMUState) -> c_int {
    // SAFETY: the same contract.
    unsafe { super::set_fmu_state::<M>(c, s) }
}

/// `fmi3FreeFMUState`.
///
/// # Safety
/// As [`super::free_fmu_state`].
pub unsafe fn free_fmu_state<M: CoSimModel>(c: fmi3Instance, s: *mut fmi3FMUState) -> c_int {
    // SAFETY: the same contract.
    unsafe { super::free_fmu_state::<M>(c, s) }
}

/// `fmi3SerializedFMUStateSize`.
///
/// # Safety
/// As [`super::serialized_fmu_state_size`].
pub unsafe fn serialized_fmu_state_size<M: CoSimModel>(
    c: fmi3Instance,
    s: fmi3FMUState,
    size: *mut usize,
) -> c_int {
    // SAFETY: the same contract.
    unsafe { super::serialized_fmu_state_size::<M>(c, s, size) }
}

/// `fmi3SerializeFMUState`.
///
/// # Safety
/// As [`super::serialize_fmu_state`]; `buf` NULL or valid for `size` bytes.
pub unsafe fn serialize_fmu_state<M: CoSimModel>(
    c: fmi3Instance,
    s: fmi3FMUState,
    buf: *mut fmi3Byte,
    size: usize,
) -> c_int {
    // SAFETY: the same contract; fmi3Byte and fmi2Byte are both one byte.
    unsafe { super::serialize_fmu_state::<M>(c, s, buf.cast(), size) }
}

/// `fmi3DeserializeFMUState`.
///
/// # Safety
/// As [`super::deserialize_fmu_state`]; `buf` NULL or valid for `size` bytes.
pub unsafe fn deserialize_fmu_state<M: CoSimModel>(
    c: fmi3Instance,
    buf: *const fmi3Byte,
    size: usize,
    s: *mut fmi3FMUState,
) -> c_int {
    // SAFETY: the same contract; fmi3Byte and fmi2Byte are both one byte.
    unsafe { super::deserialize_fmu_state::<M>(c, buf.cast(), size, s) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scratch_buffer_that_cannot_be_had_is_a_fault_not_an_abort() {
        // More bytes than an address space holds: the reservation fails at once.
        let refused = scratch::<u64, ()>(usize::MAX / 4, |_| unreachable!()).unwrap_err();
        assert_eq!(refused.status, fmi2Status::fmi2Error);
        assert!(
            refused.message.starts_with("cannot allocate a buffer of"),
            "{}",
            refused.message
        );
        assert_eq!(scratch::<u32, usize>(3, |b| b.len()).unwrap(), 3);
        assert_eq!(
            scratch::<u32, usize>(STACK_REFS + 1, |b| b.len()).unwrap(),
            STACK_REFS + 1
        );
    }
}
