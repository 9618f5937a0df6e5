//! The C boundary: every function here is what one `fmi2*` symbol does.
//!
//! Each function is a shim of the same shape: check pointers and lengths (`n == 0` first, since a
//! NULL array with no elements is legal), turn C values into Rust ones, call a safe method of
//! [`Instance`] inside `catch_unwind`, and return the status as a C int. A panic becomes `fmi2Error`
//! with a logged reason; nothing unwinds into the host.

use crate::CoSimModel;
use crate::instance::{Core, Fault, Instance};
use crate::logging::Logger;
use crate::machine::Func;
use crate::snapshot;
use fmi2_sys::*;
use std::ffi::{CStr, CString, c_char, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};

const ERROR: c_int = fmi2Status::fmi2Error as c_int;

/// Calls the host's logger. `text` is already printf-escaped.
pub(crate) fn call_logger(logger: &Logger, status: fmi2Status, category: &CStr, text: &CStr) {
    if let Some(log) = logger.callbacks.logger {
        // SAFETY: `log` is the host's logger from the callback struct it gave to fmi2Instantiate, which
        // must stay valid for the instance's life; every string is a live NUL-terminated CString, and
        // `text` has no unescaped `%`, so the variadic part is never read.
        unsafe {
            log(
                logger.callbacks.component_environment,
                logger.instance_name.as_ptr(),
                status as c_int,
                category.as_ptr(),
                text.as_ptr(),
            )
        }
    }
}

/// Borrows the instance behind `c`, or `None` for NULL.
///
/// # Safety
/// `c` is NULL or a pointer returned by [`instantiate`] for the same `M` and not yet freed, and no
/// other call on the same instance runs concurrently (FMI 2.0 requires that of the host).
unsafe fn instance<'a, M: CoSimModel>(c: fmi2Component) -> Option<&'a mut Instance<M>> {
    // SAFETY: guaranteed by the caller, see above.
    unsafe { c.cast::<Instance<M>>().as_mut() }
}

/// Runs `f` on the instance behind `c` with panics caught.
///
/// # Safety
/// As for [`instance`].
unsafe fn with<M: CoSimModel>(
    c: fmi2Component,
    f: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> c_int {
    // SAFETY: forwarded contract of this function.
    let Some(inst) = (unsafe { instance::<M>(c) }) else {
        return ERROR;
    };
    let inst_ptr: *mut Instance<M> = inst;
    match catch_unwind(AssertUnwindSafe(|| f(inst))) {
        Ok(status) => status as c_int,
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            // SAFETY: the closure that held the unique borrow has been dropped with the panic, so
            // this is again the only reference to the instance.
            let inst = unsafe { &mut *inst_ptr };
            inst.fail(
                "internal error",
                Fault::error(format!("a panic was caught: {what}")),
            ) as c_int
        }
    }
}

/// Views a C array as a slice; `None` if it is NULL with `n > 0`.
///
/// # Safety
/// If non-NULL, `p` points to `n` initialized values that stay valid and unaliased for `'a`.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: non-NULL and, by the caller's contract, valid for n elements.
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

/// Views a C output array as a mutable slice; `None` if it is NULL with `n > 0`.
///
/// # Safety
/// If non-NULL, `p` points to `n` writable values that stay valid and unaliased for `'a`.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: non-NULL and, by the caller's contract, valid and exclusive for n elements.
    Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// Reads a C string; `None` for NULL or invalid UTF-8.
///
/// # Safety
/// `p` is NULL or a NUL-terminated string valid for the duration of the call.
unsafe fn string<'a>(p: fmi2String) -> Option<&'a str> {
    if p.is_null() {
        return None;
    }
    // SAFETY: non-NULL and NUL-terminated by the caller's contract.
    unsafe { CStr::from_ptr(p) }.to_str().ok()
}

fn null_argument<M: CoSimModel>(inst: &mut Instance<M>, func: &str, what: &str) -> fmi2Status {
    inst.fail(func, Fault::error(format!("{what} is NULL")))
}

/// `fmi2GetTypesPlatform`.
pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate`: returns NULL (after logging the reason, if a logger was given) on failure.
///
/// # Safety
/// Arguments as in the FMI 2.0 standard: strings NULL or NUL-terminated, `functions` NULL or a
/// valid callback struct.
pub unsafe fn instantiate<M: CoSimModel>(
    instance_name: fmi2String,
    fmu_type: c_int,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let result = catch_unwind(|| {
        // SAFETY: `functions` is NULL or valid for reading during this call; the struct is copied.
        let callbacks = unsafe { functions.as_ref() }.copied();
        // SAFETY: NULL or NUL-terminated, per the standard.
        let name = unsafe { string(instance_name) };
        let name_c = CString::new(name.unwrap_or("")).unwrap_or_default();
        let Some(callbacks) = callbacks else {
            return std::ptr::null_mut();
        };
        let logger = Logger::new(callbacks, name_c, logging_on != 0);
        let fail = |msg: String| {
            logger.log(
                fmi2Status::fmi2Error,
                crate::logging::Category::StatusError,
                &format!("fmi2Instantiate: {msg}"),
            );
            std::ptr::null_mut()
        };
        let Some(name) = name.filter(|n| !n.trim().is_empty()) else {
            return fail("instanceName is NULL, empty or not UTF-8".into());
        };
        let _ = name;
        if fmu_type != FMI2_CO_SIMULATION {
            return fail(format!(
                "fmuType {fmu_type} requested, but {} supports Co-Simulation (1) only",
                M::INFO.model_identifier
            ));
        }
        // SAFETY: NULL or NUL-terminated, per the standard.
        let Some(guid) = (unsafe { string(guid) }) else {
            return fail("fmuGUID is NULL".into());
        };
        // SAFETY: NULL or NUL-terminated, per the standard.
        let resources = unsafe { string(resource_location) };
        let resource_dir = match resources.map(crate::uri::resource_dir) {
            Some(Ok(dir)) => Some(dir),
            Some(Err(e)) => {
                logger.event(&format!("fmuResourceLocation not used: {e}"));
                None
            }
            None => None,
        };
        match Instance::<M>::new(logger, guid, resource_dir) {
            Ok(inst) => Box::into_raw(Box::new(inst)).cast(),
            Err(msg) => {
                let logger = Logger::new(callbacks, CString::new(name).unwrap_or_default(), true);
                logger.log(
                    fmi2Status::fmi2Error,
                    crate::logging::Category::StatusError,
                    &format!("fmi2Instantiate: {msg}"),
                );
                std::ptr::null_mut()
            }
        }
    });
    result.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`; NULL is a no-op.
///
/// # Safety
/// `c` is NULL or a live instance of `M`, not used again afterwards.
pub unsafe fn free_instance<M: CoSimModel>(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: created by Box::into_raw in `instantiate`; the host gives up the pointer here.
    let boxed = unsafe { Box::from_raw(c.cast::<Instance<M>>()) };
    // A panic in a model's Drop must not unwind into the host; the memory is released either way.
    let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// `c` as in [`free_instance`] but still live; `categories` NULL or `n` valid strings.
pub unsafe fn set_debug_logging<M: CoSimModel>(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> c_int {
    // SAFETY: instance contract forwarded; `categories` valid for n elements by the standard.
    unsafe {
        with::<M>(c, |inst| {
            let Some(cats) = slice(categories, n) else {
                return null_argument(inst, "fmi2SetDebugLogging", "categories");
            };
            let mut names = Vec::with_capacity(n);
            for &p in cats {
                match string(p) {
                    Some(s) => names.push(s),
                    None => return null_argument(inst, "fmi2SetDebugLogging", "a category name"),
                }
            }
            inst.set_debug_logging(on != 0, &names)
        })
    }
}

/// `fmi2SetupExperiment`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`.
pub unsafe fn setup_experiment<M: CoSimModel>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start: fmi2Real,
    stop_defined: fmi2Boolean,
    stop: fmi2Real,
) -> c_int {
    let tol = (tolerance_defined != 0).then_some(tolerance);
    let stop = (stop_defined != 0).then_some(stop);
    // SAFETY: instance contract forwarded.
    unsafe { with::<M>(c, |inst| inst.setup_experiment(tol, start, stop)) }
}

/// `fmi2EnterInitializationMode`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`.
pub unsafe fn enter_initialization_mode<M: CoSimModel>(c: fmi2Component) -> c_int {
    // SAFETY: instance contract forwarded.
    unsafe { with::<M>(c, |inst| inst.enter_initialization_mode()) }
}

/// `fmi2ExitInitializationMode`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`.
pub unsafe fn exit_initialization_mode<M: CoSimModel>(c: fmi2Component) -> c_int {
    // SAFETY: instance contract forwarded.
    unsafe { with::<M>(c, |inst| inst.exit_initialization_mode()) }
}

/// `fmi2Terminate`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`.
pub unsafe fn terminate<M: CoSimModel>(c: fmi2Component) -> c_int {
    // SAFETY: instance contract forwarded.
    unsafe { with::<M>(c, |inst| inst.terminate()) }
}

/// `fmi2Reset`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`.
pub unsafe fn reset<M: CoSimModel>(c: fmi2Component) -> c_int {
    // SAFETY: instance contract forwarded.
    unsafe { with::<M>(c, |inst| inst.reset()) }
}

macro_rules! getter {
    ($(#[$doc:meta])* $name:ident, $cty:ty, $method:ident, $conv:ident, $rty:ty, $fname:literal) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// `c` is NULL or a live instance of `M`; `vr` and `value` NULL or valid for `n` elements.
        pub unsafe fn $name<M: CoSimModel>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *mut $cty) -> c_int {
            // SAFETY: instance and array contracts forwarded from the host.
            unsafe {
                with::<M>(c, |inst| {
                    let (Some(vrs), Some(out)) = (slice(vr, n), slice_mut(value, n)) else {
                        return null_argument(inst, $fname, "vr or value (with nvr > 0)");
                    };
                    getter!(@call inst, $method, vrs, out, $conv, $rty)
                })
            }
        }
    };
    (@call $inst:ident, $method:ident, $vrs:ident, $out:ident, direct, $rty:ty) => {
        $inst.$method($vrs, $out)
    };
    (@call $inst:ident, $method:ident, $vrs:ident, $out:ident, bool, $rty:ty) => {{
        // Booleans are read in chunks so that no heap buffer is needed on this path. With nvr = 0
        // there is no chunk, but the call must still pass the state machine.
        if $vrs.is_empty() {
            return $inst.$method(&[], &mut []);
        }
        let mut status = fmi2Status::fmi2OK;
        for (vchunk, ochunk) in $vrs.chunks(64).zip($out.chunks_mut(64)) {
            let mut tmp = [false; 64];
            status = status.max($inst.$method(vchunk, &mut tmp[..vchunk.len()]));
            if status > fmi2Status::fmi2Warning {
                return status;
            }
            for (o, b) in ochunk.iter_mut().zip(tmp) {
                *o = <$rty>::from(b);
            }
        }
        status
    }};
}

getter!(
    /// `fmi2GetReal`.
    get_real, fmi2Real, get_real, direct, f64, "fmi2GetReal"
);
getter!(
    /// `fmi2GetInteger`.
    get_integer, fmi2Integer, get_integer, direct, i32, "fmi2GetInteger"
);
getter!(
    /// `fmi2GetBoolean`.
    get_boolean, fmi2Boolean, get_boolean, bool, fmi2Boolean, "fmi2GetBoolean"
);

/// `fmi2GetString`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `vr` NULL or valid for `n` elements.
pub unsafe fn get_string<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2String,
) -> c_int {
    // SAFETY: instance and array contracts forwarded.
    unsafe {
        with::<M>(c, |inst| {
            let (Some(vrs), false) = (slice(vr, n), value.is_null() && n > 0) else {
                return null_argument(inst, "fmi2GetString", "vr or value (with nvr > 0)");
            };
            inst.get_string(vrs)
        })
    }
}

/// `fmi2SetReal`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `vr` and `value` NULL or valid for `n` elements.
pub unsafe fn set_real<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2Real,
) -> c_int {
    // SAFETY: instance and array contracts forwarded.
    unsafe {
        with::<M>(c, |inst| {
            let (Some(vrs), Some(vals)) = (slice(vr, n), slice(value, n)) else {
                return null_argument(inst, "fmi2SetReal", "vr or value (with nvr > 0)");
            };
            inst.set_real(vrs, vals)
        })
    }
}

/// `fmi2SetInteger`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `vr` and `value` NULL or valid for `n` elements.
pub unsafe fn set_integer<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2Integer,
) -> c_int {
    // SAFETY: instance and array contracts forwarded.
    unsafe {
        with::<M>(c, |inst| {
            let (Some(vrs), Some(vals)) = (slice(vr, n), slice(value, n)) else {
                return null_argument(inst, "fmi2SetInteger", "vr or value (with nvr > 0)");
            };
            inst.set_integer(vrs, vals)
        })
    }
}

/// `fmi2SetBoolean`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `vr` and `value` NULL or valid for `n` elements.
pub unsafe fn set_boolean<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2Boolean,
) -> c_int {
    // SAFETY: instance and array contracts forwarded.
    unsafe {
        with::<M>(c, |inst| {
            let (Some(vrs), Some(vals)) = (slice(vr, n), slice(value, n)) else {
                return null_argument(inst, "fmi2SetBoolean", "vr or value (with nvr > 0)");
            };
            // With nvr = 0 there is no chunk, but the call must still pass the state machine.
            if vrs.is_empty() {
                return inst.set_boolean(&[], &[]);
            }
            let mut status = fmi2Status::fmi2OK;
            for (vchunk, xchunk) in vrs.chunks(64).zip(vals.chunks(64)) {
                let mut tmp = [false; 64];
                for (t, x) in tmp.iter_mut().zip(xchunk) {
                    *t = *x != 0;
                }
                status = status.max(inst.set_boolean(vchunk, &tmp[..vchunk.len()]));
                if status > fmi2Status::fmi2Warning {
                    return status;
                }
            }
            status
        })
    }
}

/// `fmi2SetString`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `vr` NULL or valid for `n` elements.
pub unsafe fn set_string<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2String,
) -> c_int {
    // SAFETY: instance and array contracts forwarded.
    unsafe {
        with::<M>(c, |inst| {
            let (Some(vrs), false) = (slice(vr, n), value.is_null() && n > 0) else {
                return null_argument(inst, "fmi2SetString", "vr or value (with nvr > 0)");
            };
            inst.set_string(vrs)
        })
    }
}

/// A saved FMU state as handed to the host: a tag that identifies the model type, then the state.
#[repr(C)]
struct SavedState<M> {
    tag: u64,
    core: Core<M>,
}

fn tag_of<M: CoSimModel>() -> u64 {
    crate::codec::fnv1a64(M::INFO.model_identifier.as_bytes()) ^ 0x5a5a_5a5a_5a5a_5a5a
}

/// Borrows a saved state given back by the host, checking its tag.
///
/// # Safety
/// `s` is NULL or a pointer this library returned from [`get_fmu_state`] or
/// [`deserialize_fmu_state`] and has not yet freed.
unsafe fn saved<'a, M: CoSimModel>(s: fmi2FMUstate) -> Option<&'a mut SavedState<M>> {
    // SAFETY: guaranteed by the caller.
    let st = unsafe { s.cast::<SavedState<M>>().as_mut() }?;
    (st.tag == tag_of::<M>()).then_some(st)
}

/// `fmi2GetFMUstate`: allocates a new state, or overwrites the one `*s` points to.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `s` NULL or valid, `*s` NULL or a live state of this FMU.
pub unsafe fn get_fmu_state<M: CoSimModel>(c: fmi2Component, s: *mut fmi2FMUstate) -> c_int {
    // SAFETY: instance and state contracts forwarded.
    unsafe {
        with::<M>(c, |inst| {
            let Some(slot) = s.as_mut() else {
                return null_argument(inst, "fmi2GetFMUstate", "FMUstate");
            };
            let core = match inst.snapshot() {
                Ok(core) => core,
                Err(status) => return status,
            };
            if slot.is_null() {
                *slot = Box::into_raw(Box::new(SavedState {
                    tag: tag_of::<M>(),
                    core,
                }))
                .cast();
            } else if let Some(existing) = saved::<M>(*slot) {
                existing.core = core;
            } else {
                return inst.fail(
                    "fmi2GetFMUstate",
                    Fault::error("*FMUstate is not a state of this FMU"),
                );
            }
            fmi2Status::fmi2OK
        })
    }
}

/// `fmi2SetFMUstate`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `s` NULL or a live state of this FMU.
pub unsafe fn set_fmu_state<M: CoSimModel>(c: fmi2Component, s: fmi2FMUstate) -> c_int {
    // SAFETY: instance and state contracts forwarded.
    unsafe {
        with::<M>(c, |inst| match saved::<M>(s) {
            Some(st) => inst.restore(&st.core),
            None => inst.fail(
                "fmi2SetFMUstate",
                Fault::error("FMUstate is NULL or not a state of this FMU"),
            ),
        })
    }
}

/// `fmi2FreeFMUstate`: frees `*s` and sets it to NULL; NULL is ignored.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `s` NULL or valid, `*s` NULL or a live state of this FMU.
pub unsafe fn free_fmu_state<M: CoSimModel>(c: fmi2Component, s: *mut fmi2FMUstate) -> c_int {
    // SAFETY: instance and state contracts forwarded.
    unsafe {
        with::<M>(c, |inst| {
            let Some(slot) = s.as_mut() else {
                return fmi2Status::fmi2OK;
            };
            if slot.is_null() {
                return fmi2Status::fmi2OK;
            }
            if saved::<M>(*slot).is_none() {
                return inst.fail(
                    "fmi2FreeFMUstate",
                    Fault::error("FMUstate is not a state of this FMU"),
                );
            }
            drop(Box::from_raw(slot.cast::<SavedState<M>>()));
            *slot = std::ptr::null_mut();
            fmi2Status::fmi2OK
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `s` a live state of this FMU; `size` NULL or writable.
pub unsafe fn serialized_fmu_state_size<M: CoSimModel>(
    c: fmi2Component,
    s: fmi2FMUstate,
    size: *mut usize,
) -> c_int {
    // SAFETY: instance and state contracts forwarded.
    unsafe {
        with::<M>(c, |inst| {
            let (Some(st), Some(size)) = (saved::<M>(s), size.as_mut()) else {
                return null_argument(
                    inst,
                    "fmi2SerializedFMUstateSize",
                    "FMUstate (or not ours) or size",
                );
            };
            let guid = inst.guid.clone();
            inst.state_op(|_| {
                *size = snapshot::serialize(&st.core, &guid).len();
                Ok(fmi2Status::fmi2OK)
            })
        })
    }
}

/// `fmi2SerializeFMUstate`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `s` a live state of this FMU; `buf` NULL or writable for `size` bytes.
pub unsafe fn serialize_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    s: fmi2FMUstate,
    buf: *mut fmi2Byte,
    size: usize,
) -> c_int {
    // SAFETY: instance, state and buffer contracts forwarded.
    unsafe {
        with::<M>(c, |inst| {
            let (Some(st), Some(out)) = (saved::<M>(s), slice_mut(buf.cast::<u8>(), size)) else {
                return null_argument(
                    inst,
                    "fmi2SerializeFMUstate",
                    "FMUstate (or not ours) or buffer",
                );
            };
            let bytes = snapshot::serialize(&st.core, &inst.guid);
            inst.state_op(|_| {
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
        })
    }
}

/// `fmi2DeSerializeFMUstate`: validates the buffer completely before creating a state.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `buf` NULL or readable for `size` bytes; `s` NULL or writable.
pub unsafe fn deserialize_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    buf: *const fmi2Byte,
    size: usize,
    s: *mut fmi2FMUstate,
) -> c_int {
    // SAFETY: instance, buffer and state contracts forwarded.
    unsafe {
        with::<M>(c, |inst| {
            let (Some(bytes), Some(slot)) = (slice(buf.cast::<u8>(), size), s.as_mut()) else {
                return null_argument(inst, "fmi2DeSerializeFMUstate", "buffer or FMUstate");
            };
            let guid = inst.guid.clone();
            inst.state_op(|_| {
                let core = snapshot::deserialize::<M>(bytes, &guid)?;
                *slot = Box::into_raw(Box::new(SavedState {
                    tag: tag_of::<M>(),
                    core,
                }))
                .cast();
                Ok(fmi2Status::fmi2OK)
            })
        })
    }
}

/// Capabilities these FMUs do not declare.
#[derive(Debug, Clone, Copy)]
pub enum Unsupported {
    /// `fmi2GetDirectionalDerivative` (providesDirectionalDerivative = false).
    DirectionalDerivative,
    /// `fmi2SetRealInputDerivatives` (canInterpolateInputs = false).
    InputDerivatives,
    /// `fmi2GetRealOutputDerivatives` (maxOutputDerivativeOrder = 0).
    OutputDerivatives,
    /// `fmi2CancelStep` (canRunAsynchronuously = false).
    CancelStep,
}

/// An entry point of a capability the FMU does not have: `fmi2Error` with a reason.
///
/// # Safety
/// `c` is NULL or a live instance of `M`.
pub unsafe fn unsupported<M: CoSimModel>(c: fmi2Component, what: Unsupported) -> c_int {
    let (func, text) = match what {
        Unsupported::DirectionalDerivative => (
            Func::GetDirectionalDerivative,
            "fmi2GetDirectionalDerivative",
        ),
        Unsupported::InputDerivatives => {
            (Func::SetRealInputDerivatives, "fmi2SetRealInputDerivatives")
        }
        Unsupported::OutputDerivatives => (
            Func::GetRealOutputDerivatives,
            "fmi2GetRealOutputDerivatives",
        ),
        Unsupported::CancelStep => (Func::CancelStep, "fmi2CancelStep"),
    };
    // SAFETY: instance contract forwarded.
    unsafe { with::<M>(c, |inst| inst.unsupported(func, text)) }
}

/// `fmi2DoStep`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`.
pub unsafe fn do_step<M: CoSimModel>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> c_int {
    // SAFETY: instance contract forwarded.
    unsafe { with::<M>(c, |inst| inst.do_step(t, h)) }
}

fn status_kind_name(kind: c_int) -> &'static str {
    match kind {
        FMI2_DO_STEP_STATUS => "fmi2DoStepStatus",
        FMI2_PENDING_STATUS => "fmi2PendingStatus",
        FMI2_LAST_SUCCESSFUL_TIME => "fmi2LastSuccessfulTime",
        FMI2_TERMINATED => "fmi2Terminated",
        _ => "(invalid status kind)",
    }
}

/// `fmi2GetStatus`: no asynchronous steps, so nothing to report.
///
/// # Safety
/// `c` is NULL or a live instance of `M`.
pub unsafe fn get_status<M: CoSimModel>(
    c: fmi2Component,
    kind: c_int,
    _value: *mut c_int,
) -> c_int {
    // SAFETY: instance contract forwarded.
    unsafe { with::<M>(c, |inst| inst.status_not_available(status_kind_name(kind))) }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` is supported.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `value` NULL or writable.
pub unsafe fn get_real_status<M: CoSimModel>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Real,
) -> c_int {
    // SAFETY: instance and output contracts forwarded.
    unsafe {
        with::<M>(c, |inst| {
            if kind != FMI2_LAST_SUCCESSFUL_TIME {
                return inst.status_not_available(status_kind_name(kind));
            }
            let Some(out) = value.as_mut() else {
                return null_argument(inst, "fmi2GetRealStatus", "value");
            };
            match inst.last_successful_time() {
                Ok(t) => {
                    *out = t;
                    fmi2Status::fmi2OK
                }
                Err(status) => status,
            }
        })
    }
}

/// `fmi2GetIntegerStatus`: nothing to report.
///
/// # Safety
/// `c` is NULL or a live instance of `M`.
pub unsafe fn get_integer_status<M: CoSimModel>(
    c: fmi2Component,
    kind: c_int,
    _value: *mut fmi2Integer,
) -> c_int {
    // SAFETY: instance contract forwarded.
    unsafe { with::<M>(c, |inst| inst.status_not_available(status_kind_name(kind))) }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` is supported.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `value` NULL or writable.
pub unsafe fn get_boolean_status<M: CoSimModel>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Boolean,
) -> c_int {
    // SAFETY: instance and output contracts forwarded.
    unsafe {
        with::<M>(c, |inst| {
            if kind != FMI2_TERMINATED {
                return inst.status_not_available(status_kind_name(kind));
            }
            let Some(out) = value.as_mut() else {
                return null_argument(inst, "fmi2GetBooleanStatus", "value");
            };
            match inst.terminated() {
                Ok(t) => {
                    *out = fmi2Boolean::from(t);
                    fmi2Status::fmi2OK
                }
                Err(status) => status,
            }
        })
    }
}

/// `fmi2GetStringStatus`: nothing to report.
///
/// # Safety
/// `c` is NULL or a live instance of `M`.
pub unsafe fn get_string_status<M: CoSimModel>(
    c: fmi2Component,
    kind: c_int,
    _value: *mut fmi2String,
) -> c_int {
    // SAFETY: instance contract forwarded.
    unsafe { with::<M>(c, |inst| inst.status_not_available(status_kind_name(kind))) }
}
