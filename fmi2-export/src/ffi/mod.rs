//! The C boundary: every function here is what one `fmi2*` symbol does; [`fmi3`] does the same for
//! the `fmi3*` symbols, over the same [`Instance`].
//!
//! Each function is a shim of the same shape: check pointers and lengths (`n == 0` first, since a
//! NULL array with no elements is legal), turn C values into Rust ones, call a safe method of
//! [`Instance`] inside `catch_unwind`, and return the status as a C int. A panic becomes `fmi2Error`
//! with a logged reason; nothing unwinds into the host.

use crate::CoSimModel;
use crate::instance::{Fault, Instance};
use crate::logging::{HostLogger, Logger};
use crate::machine::Func;
use fmi2_sys::*;
use std::any::TypeId;
use std::cell::UnsafeCell;
use std::collections::BTreeSet;
use std::ffi::{CStr, CString, c_char, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{PoisonError, RwLock, RwLockReadGuard, RwLockWriteGuard};

pub mod fmi3;

const ERROR: c_int = fmi2Status::fmi2Error as c_int;

/// Calls the host's logger. `text` is already printf-escaped for an FMI 2.0 host.
pub(crate) fn call_logger(logger: &Logger, status: fmi2Status, category: &CStr, text: &CStr) {
    match logger.host {
        HostLogger::Fmi2(callbacks) => {
            if let Some(log) = callbacks.logger {
                // SAFETY: `log` is the host's logger from the callback struct it gave to
                // fmi2Instantiate, which must stay valid for the instance's life; every string is a
                // live NUL-terminated CString, and `text` has no unescaped `%`, so the variadic part
                // is never read.
                unsafe {
                    log(
                        callbacks.component_environment,
                        logger.instance_name.as_ptr(),
                        status as c_int,
                        category.as_ptr(),
                        text.as_ptr(),
                    )
                }
            }
        }
        HostLogger::Fmi3 { env, log } => {
            if let Some(log) = log {
                // SAFETY: `log` and `env` are what the host gave to fmi3InstantiateCoSimulation,
                // valid for the instance's life; both strings are live and NUL-terminated.
                unsafe { log(env, status as c_int, category.as_ptr(), text.as_ptr()) }
            }
        }
    }
}

/// What an `fmi2Component` (and an `fmi3Instance`) points to: the instance, and whether a call is
/// running on it.
///
/// FMI allows one call at a time per instance. A host that makes a second one anyway, from another
/// thread or from inside a callback of the first (its logger calling `fmi2Reset`), would otherwise
/// get a second `&mut` to the instance: undefined behaviour, in practice a corrupted model. With
/// the flag the second call is refused with `fmi2Error` and never touches the instance, so the
/// flag and the refusal's logger live beside it, and the instance sits in an `UnsafeCell`: a
/// shared borrow of the slot is then sound while a call holds the instance.
pub(crate) struct Slot<M: CoSimModel> {
    busy: AtomicBool,
    /// Whether a refused call has been logged: once per instance, since the host's logger may
    /// itself be what calls again (each refusal would log, re-enter and recurse).
    refusal_logged: AtomicBool,
    /// A copy of the instance's logger at instantiation, without a Rust sink.
    logger: Logger,
    /// Whether the host is an FMI 3.0 one (the refusal then names the `fmi3` function).
    fmi3: bool,
    instance: UnsafeCell<Instance<M>>,
}

/// The instances handed out and not yet freed, by address and model, in shards (an instance's
/// address picks its shard, so calls on different instances from different threads do not
/// contend for one lock). A call with any other pointer, an instance freed already (a double
/// `fmi2FreeInstance`, a call after it) or a foreign or random pointer, is refused without the
/// pointer being read. A call looks its instance up and marks it busy under the shard's read
/// lock; `fmi2FreeInstance` removes it under the write lock, so no call can enter an instance
/// that is being freed. (An address the allocator hands out again names the new instance: a
/// stale pointer then reaches that one, which is no crash.)
struct Live {
    shards: [Shard; SHARDS],
}

const SHARDS: usize = 64;

/// One lock per cache line pair, so that neighbouring shards do not share a line.
#[repr(align(128))]
struct Shard(RwLock<BTreeSet<(usize, TypeId)>>);

static LIVE: Live = Live {
    shards: [const { Shard(RwLock::new(BTreeSet::new())) }; SHARDS],
};

impl Live {
    fn shard(&self, address: usize) -> &RwLock<BTreeSet<(usize, TypeId)>> {
        // Instances are large boxes: bits above the allocator's alignment tell them apart.
        &self.shards[(address >> 7) % SHARDS].0
    }
}

/// A shard's set, whether or not a thread panicked while holding it: every change to it is one
/// insert or remove, which leaves the set whole.
fn read_live(address: usize) -> RwLockReadGuard<'static, BTreeSet<(usize, TypeId)>> {
    LIVE.shard(address)
        .read()
        .unwrap_or_else(PoisonError::into_inner)
}

fn write_live(address: usize) -> RwLockWriteGuard<'static, BTreeSet<(usize, TypeId)>> {
    LIVE.shard(address)
        .write()
        .unwrap_or_else(PoisonError::into_inner)
}

impl<M: CoSimModel> Slot<M> {
    /// Boxes `instance` into the pointer handed to the host, and registers it as live.
    pub(crate) fn into_raw(instance: Instance<M>) -> fmi2Component {
        let logger = instance.logger().detached();
        let fmi3 = instance.api() == crate::machine::Api::Fmi3;
        let ptr = Box::into_raw(Box::new(Slot {
            busy: AtomicBool::new(false),
            refusal_logged: AtomicBool::new(false),
            logger,
            fmi3,
            instance: UnsafeCell::new(instance),
        }));
        let address = ptr as usize;
        write_live(address).insert((address, TypeId::of::<M>()));
        ptr.cast()
    }

    /// The live slot of `M` at `c`, marked busy for this call, or why there is none. The shard's
    /// read lock is held only for the look-up and the mark: a refusal logs after it is released,
    /// since the host's logger may call into the FMU again.
    fn enter<'a>(c: fmi2Component, function: &str) -> Result<&'a Self, Refused> {
        let ptr = c.cast::<Slot<M>>();
        if ptr.is_null() {
            return Err(Refused::Unknown);
        }
        let address = ptr as usize;
        let live = read_live(address);
        if !live.contains(&(address, TypeId::of::<M>())) {
            return Err(Refused::Unknown);
        }
        // SAFETY: registered, so a live slot of `M` (it leaves the registry, under the write
        // lock, before it is freed); only shared access is taken to it (the flag is atomic, the
        // instance behind an `UnsafeCell`). The reference is used until the call's `Leave`
        // drops, and the slot cannot be freed before: `fmi2FreeInstance` must mark it busy first.
        let slot: &'a Self = unsafe { &*ptr };
        let entered = slot
            .busy
            .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
            .is_ok();
        if entered {
            drop(live);
            return Ok(slot);
        }
        // Refused: another call holds the slot, which may be freed as soon as the lock is let
        // go (that call ends, then a free runs). What the refusal needs is taken now.
        let refusal = slot.refusal();
        drop(live);
        if let Some(refusal) = refusal {
            refusal.log(function);
        }
        Err(Refused::Busy)
    }

    /// What logs a refusal, the first time one happens (`None` after): taken while the slot is
    /// certainly alive (under the registry's lock), logged after the lock is let go, since the
    /// host's logger may call into the FMU again.
    fn refusal(&self) -> Option<Refusal> {
        (!self.refusal_logged.swap(true, Ordering::Relaxed)).then(|| Refusal {
            logger: self.logger.detached(),
            fmi3: self.fmi3,
        })
    }
}

/// The first refusal of a call on a busy instance, with a copy of the instance's logger.
struct Refusal {
    logger: Logger,
    fmi3: bool,
}

impl Refusal {
    fn log(&self, function: &str) {
        // The shims FMI 3.0 shares with FMI 2.0 pass the FMI 2.0 name.
        let function = match function.strip_prefix("fmi2") {
            Some(rest) if self.fmi3 => format!("fmi3{rest}")
                .replace("FMUstate", "FMUState")
                .replace("DeSerialize", "Deserialize"),
            _ => function.to_owned(),
        };
        self.logger.log(
            fmi2Status::fmi2Error,
            crate::logging::Category::StatusError,
            &format!(
                "{function}: refused, another call on this instance is still running (from \
                 another thread, or from inside one of its callbacks); FMI allows one call at \
                 a time per instance (logged once)"
            ),
        );
    }
}

/// Why a call did not reach its instance.
enum Refused {
    /// NULL, freed, foreign or random: not a live instance of this model.
    Unknown,
    /// Another call runs on it (logged, the first time, by [`Refusal::log`]).
    Busy,
}

/// Marks the slot free again when dropped, however the call ends (a panic in a Rust log sink of
/// the conformance host unwinds through the shim: a flag left set refused every later call).
struct Leave<'a>(&'a AtomicBool);

impl Drop for Leave<'_> {
    fn drop(&mut self) {
        self.0.store(false, Ordering::Release);
    }
}

/// Runs `f` on the instance behind `c` with panics caught; NULL, and a call while another runs on
/// the same instance (see [`Slot`]), are `fmi2Error`.
///
/// Every borrow of the instance is created from the raw pointer `c` itself: one for `f`, and, if
/// `f` panicked, a fresh one to record the fault. The second is never derived from the first (the
/// first may have been handed on to the model and used there), so each is, while it lives, the
/// only reference to the instance.
///
/// # Safety
/// `c` is NULL or a pointer returned by [`instantiate`] or [`fmi3::instantiate_co_simulation`]
/// for the same `M` and not yet freed.
pub(crate) unsafe fn with<M: CoSimModel>(
    c: fmi2Component,
    function: &str,
    f: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> c_int {
    let Ok(slot) = Slot::<M>::enter(c, function) else {
        return ERROR;
    };
    let _leave = Leave(&slot.busy);
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `enter` made this call the only one holding the instance until `_leave` drops.
        f(unsafe { &mut *slot.instance.get() })
    }));
    match result {
        Ok(status) => status as c_int,
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            // SAFETY: still this call's alone; the borrow given to `f` ended when the closure
            // unwound, and this one is derived from the cell, not from it.
            let inst = unsafe { &mut *slot.instance.get() };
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
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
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
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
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
pub(crate) unsafe fn string<'a>(p: fmi2String) -> Option<&'a str> {
    if p.is_null() {
        return None;
    }
    // SAFETY: non-NULL and NUL-terminated by the caller's contract.
    unsafe { CStr::from_ptr(p) }.to_str().ok()
}

pub(crate) fn null_argument<M: CoSimModel>(
    inst: &mut Instance<M>,
    func: &str,
    what: &str,
) -> fmi2Status {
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
            Ok(inst) => Slot::into_raw(inst),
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

/// `fmi2FreeInstance` (and `fmi3FreeInstance`); NULL is a no-op. While another call runs on the
/// instance (from inside its callback, or another thread) the instance is not freed but left
/// alone: freeing it would pull it from under that call.
///
/// # Safety
/// `c` is NULL or a live instance of `M`, not used again afterwards.
pub unsafe fn free_instance<M: CoSimModel>(c: fmi2Component) {
    let ptr = c.cast::<Slot<M>>();
    let address = ptr as usize;
    let key = (address, TypeId::of::<M>());
    let mut live = write_live(address);
    // NULL, freed already, foreign: nothing to free (FMI 2.0 gives this call no status).
    if ptr.is_null() || !live.contains(&key) {
        return;
    }
    // SAFETY: registered, so a live slot of `M`; shared access only, as in `with`.
    let slot = unsafe { &*ptr };
    if slot
        .busy
        .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
        .is_err()
    {
        let refusal = slot.refusal();
        drop(live);
        if let Some(refusal) = refusal {
            refusal.log("fmi2FreeInstance");
        }
        return;
    }
    live.remove(&key);
    drop(live);
    // SAFETY: created by Box::into_raw in `Slot::into_raw`; no longer registered, so no call can
    // reach it any more, and the busy mark made this the only call holding it.
    let boxed = unsafe { Box::from_raw(ptr) };
    // A panic in a model's Drop must not unwind into the host; the memory is released either way.
    let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
}

/// The most categories one `fmi2SetDebugLogging` call may name (repeats included).
const MAX_CATEGORIES: usize = 1 << 12;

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
        with::<M>(c, "fmi2SetDebugLogging", |inst| {
            if n > MAX_CATEGORIES {
                // Refused before the array is touched: no FMU has that many categories, and a
                // count this large is a caller's mistake whose array is far shorter.
                let func = Func::SetDebugLogging.name_in(inst.api());
                return inst.fail(
                    func,
                    Fault::error(format!(
                        "nCategories = {n}: more than {MAX_CATEGORIES} categories (this FMU \
                         declares {})",
                        crate::logging::CATEGORIES.len()
                    )),
                );
            }
            let Some(cats) = slice(categories, n) else {
                return null_argument(
                    inst,
                    Func::SetDebugLogging.name_in(inst.api()),
                    "categories",
                );
            };
            let mut names = Vec::with_capacity(n);
            for (i, &p) in cats.iter().enumerate() {
                match string(p) {
                    Some(s) => names.push(s),
                    None if p.is_null() => {
                        return null_argument(
                            inst,
                            Func::SetDebugLogging.name_in(inst.api()),
                            "a category name",
                        );
                    }
                    None => {
                        let func = Func::SetDebugLogging.name_in(inst.api());
                        return inst.fail(
                            func,
                            Fault::error(format!("category name {} is not UTF-8", i + 1)),
                        );
                    }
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
    unsafe {
        with::<M>(c, "fmi2SetupExperiment", |inst| {
            inst.setup_experiment(tol, start, stop)
        })
    }
}

/// `fmi2EnterInitializationMode`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`.
pub unsafe fn enter_initialization_mode<M: CoSimModel>(c: fmi2Component) -> c_int {
    // SAFETY: instance contract forwarded.
    unsafe {
        with::<M>(c, "fmi2EnterInitializationMode", |inst| {
            inst.enter_initialization_mode()
        })
    }
}

/// `fmi2ExitInitializationMode`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`.
pub unsafe fn exit_initialization_mode<M: CoSimModel>(c: fmi2Component) -> c_int {
    // SAFETY: instance contract forwarded.
    unsafe {
        with::<M>(c, "fmi2ExitInitializationMode", |inst| {
            inst.exit_initialization_mode()
        })
    }
}

/// `fmi2Terminate`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`.
pub unsafe fn terminate<M: CoSimModel>(c: fmi2Component) -> c_int {
    // SAFETY: instance contract forwarded.
    unsafe { with::<M>(c, "fmi2Terminate", |inst| inst.terminate()) }
}

/// `fmi2Reset`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`.
pub unsafe fn reset<M: CoSimModel>(c: fmi2Component) -> c_int {
    // SAFETY: instance contract forwarded.
    unsafe { with::<M>(c, "fmi2Reset", |inst| inst.reset()) }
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
                with::<M>(c, $fname, |inst| {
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
    (@call $inst:ident, $method:ident, $vrs:ident, $out:ident, bool, $rty:ty) => {
        // One call for all values, converted on the way out: no buffer, no chunks.
        $inst.get_boolean_c($vrs, $out)
    };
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
        with::<M>(c, "fmi2GetString", |inst| {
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
        with::<M>(c, "fmi2SetReal", |inst| {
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
        with::<M>(c, "fmi2SetInteger", |inst| {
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
        with::<M>(c, "fmi2SetBoolean", |inst| {
            let (Some(vrs), Some(vals)) = (slice(vr, n), slice(value, n)) else {
                return null_argument(inst, "fmi2SetBoolean", "vr or value (with nvr > 0)");
            };
            // One call for all values, so that every value is checked before any is applied.
            inst.set_boolean_c(vrs, vals)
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
        with::<M>(c, "fmi2SetString", |inst| {
            let (Some(vrs), false) = (slice(vr, n), value.is_null() && n > 0) else {
                return null_argument(inst, "fmi2SetString", "vr or value (with nvr > 0)");
            };
            inst.set_string(vrs)
        })
    }
}

// FMU states. The instance owns every state it hands out (see `instance::SavedStates`): an
// `fmi2FMUstate` is a token looked up in the instance's registry and never dereferenced, so
// a NULL, freed, foreign or random pointer is an fmi2Error with a reason, and whatever the host
// does not free is freed by fmi2FreeInstance.

/// `fmi2GetFMUstate`: allocates a new state, or overwrites the one `*s` points to.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `s` NULL or valid for reading and writing one pointer.
pub unsafe fn get_fmu_state<M: CoSimModel>(c: fmi2Component, s: *mut fmi2FMUstate) -> c_int {
    // SAFETY: instance and slot contracts forwarded.
    unsafe {
        with::<M>(c, "fmi2GetFMUstate", |inst| {
            let Some(slot) = s.as_mut() else {
                return null_argument(inst, Func::GetFmuState.name_in(inst.api()), "FMUstate");
            };
            match inst.get_fmu_state(*slot) {
                Ok(handle) => {
                    *slot = handle;
                    fmi2Status::fmi2OK
                }
                Err(status) => status,
            }
        })
    }
}

/// `fmi2SetFMUstate`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `s` is only compared, never dereferenced.
pub unsafe fn set_fmu_state<M: CoSimModel>(c: fmi2Component, s: fmi2FMUstate) -> c_int {
    // SAFETY: instance contract forwarded.
    unsafe { with::<M>(c, "fmi2SetFMUstate", |inst| inst.set_fmu_state(s)) }
}

/// `fmi2FreeFMUstate`: frees `*s` and sets it to NULL; a NULL `s` or `*s` is ignored.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `s` NULL or valid for reading and writing one pointer.
pub unsafe fn free_fmu_state<M: CoSimModel>(c: fmi2Component, s: *mut fmi2FMUstate) -> c_int {
    // SAFETY: instance and slot contracts forwarded.
    unsafe {
        with::<M>(c, "fmi2FreeFMUstate", |inst| {
            let Some(slot) = s.as_mut() else {
                return fmi2Status::fmi2OK;
            };
            if slot.is_null() {
                return fmi2Status::fmi2OK;
            }
            let status = inst.free_fmu_state(*slot);
            if status == fmi2Status::fmi2OK {
                *slot = std::ptr::null_mut();
            }
            status
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `size` NULL or writable; `s` is only compared.
pub unsafe fn serialized_fmu_state_size<M: CoSimModel>(
    c: fmi2Component,
    s: fmi2FMUstate,
    size: *mut usize,
) -> c_int {
    // SAFETY: instance and output contracts forwarded.
    unsafe {
        with::<M>(c, "fmi2SerializedFMUstateSize", |inst| {
            let Some(size) = size.as_mut() else {
                return null_argument(
                    inst,
                    Func::SerializedFmuStateSize.name_in(inst.api()),
                    "size",
                );
            };
            match inst.serialized_fmu_state_size(s) {
                Ok(n) => {
                    *size = n;
                    fmi2Status::fmi2OK
                }
                Err(status) => status,
            }
        })
    }
}

/// `fmi2SerializeFMUstate`.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `buf` NULL or writable for `size` bytes; `s` is only
/// compared.
pub unsafe fn serialize_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    s: fmi2FMUstate,
    buf: *mut fmi2Byte,
    size: usize,
) -> c_int {
    // SAFETY: instance and buffer contracts forwarded.
    unsafe {
        with::<M>(c, "fmi2SerializeFMUstate", |inst| {
            let Some(out) = slice_mut(buf.cast::<u8>(), size) else {
                return null_argument(inst, Func::SerializeFmuState.name_in(inst.api()), "buffer");
            };
            inst.serialize_fmu_state(s, out)
        })
    }
}

/// `fmi2DeSerializeFMUstate`: validates the buffer completely before creating a state.
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `buf` NULL or readable for `size` bytes; `s` NULL or
/// writable.
pub unsafe fn deserialize_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    buf: *const fmi2Byte,
    size: usize,
    s: *mut fmi2FMUstate,
) -> c_int {
    // SAFETY: instance, buffer and slot contracts forwarded.
    unsafe {
        with::<M>(c, "fmi2DeSerializeFMUstate", |inst| {
            let (Some(bytes), Some(slot)) = (slice(buf.cast::<u8>(), size), s.as_mut()) else {
                return null_argument(
                    inst,
                    Func::DeSerializeFmuState.name_in(inst.api()),
                    "buffer or FMUstate",
                );
            };
            match inst.deserialize_fmu_state(bytes) {
                Ok(handle) => {
                    *slot = handle;
                    fmi2Status::fmi2OK
                }
                Err(status) => status,
            }
        })
    }
}

/// `fmi2SetRealInputDerivatives`: an FMU with `max_input_derivative_order = 0` answers as every
/// unsupported capability ([`unsupported`]), any other stores the derivatives
/// ([`Instance::set_real_input_derivatives`]).
///
/// # Safety
/// `c` is NULL or a live instance of `M`; `vr`, `order` and `value` NULL or valid for `n` elements.
pub unsafe fn set_real_input_derivatives<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> c_int {
    if M::INFO.max_input_derivative_order == 0 {
        // SAFETY: instance contract forwarded.
        return unsafe { unsupported::<M>(c, Unsupported::InputDerivatives) };
    }
    // SAFETY: instance and array contracts forwarded.
    unsafe {
        with::<M>(c, "fmi2SetRealInputDerivatives", |inst| {
            let (Some(vrs), Some(orders), Some(vals)) =
                (slice(vr, n), slice(order, n), slice(value, n))
            else {
                return null_argument(
                    inst,
                    "fmi2SetRealInputDerivatives",
                    "vr, order or value (with nvr > 0)",
                );
            };
            inst.set_real_input_derivatives(vrs, orders, vals)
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
    unsafe { with::<M>(c, text, |inst| inst.unsupported(func, text)) }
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
    unsafe { with::<M>(c, "fmi2DoStep", |inst| inst.do_step(t, h)) }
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
    unsafe {
        with::<M>(c, "fmi2GetStatus", |inst| {
            inst.status_not_available(status_kind_name(kind))
        })
    }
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
        with::<M>(c, "fmi2GetRealStatus", |inst| {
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
    unsafe {
        with::<M>(c, "fmi2GetIntegerStatus", |inst| {
            inst.status_not_available(status_kind_name(kind))
        })
    }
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
        with::<M>(c, "fmi2GetBooleanStatus", |inst| {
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
    unsafe {
        with::<M>(c, "fmi2GetStringStatus", |inst| {
            inst.status_not_available(status_kind_name(kind))
        })
    }
}

/// A safe in-process host for the shims above, for the conformance kit and tests.
///
/// A [`host::Component`] owns one instance and calls the shims of this module with pointers made
/// from Rust slices and options: `None` is NULL, and a slice must hold at least the `n` elements
/// the call announces (checked with an assertion). The few raw values that remain are FMU-state
/// handles, which the shims only compare and never dereference, so any value is sound there.
#[cfg(feature = "conformance")]
pub mod host {
    use super::*;
    use std::marker::PhantomData;
    use std::sync::{Arc, Mutex};

    fn arr<T>(a: Option<&[T]>, n: usize) -> *const T {
        match a {
            Some(s) => {
                assert!(s.len() >= n, "array of {} elements for n = {n}", s.len());
                s.as_ptr()
            }
            None => std::ptr::null(),
        }
    }

    fn arr_mut<T>(a: Option<&mut [T]>, n: usize) -> *mut T {
        match a {
            Some(s) => {
                assert!(s.len() >= n, "array of {} elements for n = {n}", s.len());
                s.as_mut_ptr()
            }
            None => std::ptr::null_mut(),
        }
    }

    fn one<T>(p: Option<&mut T>) -> *mut T {
        p.map_or(std::ptr::null_mut(), |r| r as *mut T)
    }

    fn strings(a: Option<&[Option<&CStr>]>) -> Option<Vec<fmi2String>> {
        a.map(|s| {
            s.iter()
                .map(|c| c.map_or(std::ptr::null(), |c| c.as_ptr()))
                .collect()
        })
    }

    /// `fmi2GetTypesPlatform` as a string.
    pub fn types_platform() -> &'static CStr {
        // SAFETY: the shim returns a pointer to a static NUL-terminated literal.
        unsafe { CStr::from_ptr(get_types_platform()) }
    }

    /// `fmi2GetVersion` as a string.
    pub fn version() -> &'static CStr {
        // SAFETY: the shim returns a pointer to a static NUL-terminated literal.
        unsafe { CStr::from_ptr(get_version()) }
    }

    /// One message the host's C logger received.
    #[derive(Debug, Clone, PartialEq)]
    pub struct CLogEntry {
        /// The status argument.
        pub status: c_int,
        /// The instance name argument.
        pub instance_name: String,
        /// The address of the instance-name argument (the FMU must pass its own copy).
        pub instance_name_ptr: usize,
        /// The category argument.
        pub category: String,
        /// The message argument.
        pub message: String,
    }

    /// What a C logger callback received, through `componentEnvironment`.
    #[derive(Debug, Default)]
    pub struct CLog {
        /// Every message, in order.
        pub entries: Mutex<Vec<CLogEntry>>,
    }

    impl CLog {
        /// Whether a C logger can be installed here. The callback is a 5-argument function
        /// called through the variadic `fmi2CallbackLogger` type, as ctypes hosts do: that is
        /// what the x86-64 System V ABI makes work, but it is not Rust-sound, so it is never done
        /// under Miri.
        pub fn available() -> bool {
            cfg!(all(target_arch = "x86_64", not(miri)))
        }
    }

    /// The callbacks a [`Component::instantiate`] call passes.
    #[derive(Debug, Clone, Copy)]
    pub enum Callbacks<'a> {
        /// A NULL `functions` pointer.
        Null,
        /// A callback struct without a logger.
        NoLogger,
        /// A C logger writing into the log, where [`CLog::available`] (else no logger).
        Log(&'a Arc<CLog>),
    }

    /// The host logger [`Callbacks::Log`] installs.
    ///
    /// # Safety
    /// `env` is the `CLog` given as componentEnvironment, alive for the call, and every string
    /// argument is NULL or NUL-terminated and alive for the call (what an FMU guarantees).
    #[cfg(all(target_arch = "x86_64", not(miri)))]
    unsafe extern "C" fn c_logger(
        env: fmi2ComponentEnvironment,
        name: fmi2String,
        status: c_int,
        category: fmi2String,
        message: fmi2String,
    ) {
        let text = |p: fmi2String| {
            if p.is_null() {
                String::new()
            } else {
                // SAFETY: the FMU passes NUL-terminated strings that live for the call.
                unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
            }
        };
        // SAFETY: `env` is the `CLog` that `Component::instantiate` passed as componentEnvironment,
        // kept alive by the component until after fmi2FreeInstance.
        let log = unsafe { &*env.cast::<CLog>() };
        let entry = CLogEntry {
            status,
            instance_name: text(name),
            instance_name_ptr: name as usize,
            category: text(category),
            message: text(message),
        };
        log.entries
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(entry);
    }

    fn callbacks(cb: Callbacks<'_>) -> Option<fmi2CallbackFunctions> {
        let mut f = fmi2CallbackFunctions {
            logger: None,
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: std::ptr::null_mut(),
        };
        match cb {
            Callbacks::Null => return None,
            Callbacks::NoLogger => {}
            #[cfg(all(target_arch = "x86_64", not(miri)))]
            Callbacks::Log(log) => {
                type Fixed = unsafe extern "C" fn(
                    fmi2ComponentEnvironment,
                    fmi2String,
                    c_int,
                    fmi2String,
                    fmi2String,
                );
                // SAFETY: on x86-64 System V a variadic call passes the fixed arguments exactly as
                // a non-variadic call does (plus %al, which a non-variadic callee ignores), and the
                // FMU passes no variadic arguments; a callee that reads the five fixed arguments
                // is therefore called correctly. This is what ctypes hosts rely on.
                let logger = unsafe {
                    std::mem::transmute::<
                        Fixed,
                        unsafe extern "C" fn(
                            fmi2ComponentEnvironment,
                            fmi2String,
                            c_int,
                            fmi2String,
                            fmi2String,
                            ...
                        ),
                    >(c_logger)
                };
                f.logger = Some(logger);
                f.component_environment = Arc::as_ptr(log).cast_mut().cast();
            }
            #[cfg(not(all(target_arch = "x86_64", not(miri))))]
            Callbacks::Log(_) => {}
        }
        Some(f)
    }

    /// One instance of `M` (or NULL), driven through the shims; freed on drop.
    #[derive(Debug)]
    pub struct Component<M: CoSimModel> {
        c: fmi2Component,
        _log: Option<Arc<CLog>>,
        _m: PhantomData<M>,
    }

    impl<M: CoSimModel> Drop for Component<M> {
        fn drop(&mut self) {
            // SAFETY: `c` is NULL or the live instance this component owns; it is not used again.
            unsafe { free_instance::<M>(self.c) }
        }
    }

    impl<M: CoSimModel> Component<M> {
        /// The NULL component: every call on it must be an error.
        pub fn null() -> Self {
            Component {
                c: std::ptr::null_mut(),
                _log: None,
                _m: PhantomData,
            }
        }

        /// A component that holds `address`, which is no instance of `M` (freed, of another
        /// model, or no instance at all): every call on it must be an error, without the address
        /// being read, and dropping it (`fmi2FreeInstance`) must do nothing.
        pub fn not_an_instance(address: usize) -> Self {
            Component {
                c: address as fmi2Component,
                _log: None,
                _m: PhantomData,
            }
        }

        /// The address `fmi2Instantiate` returned (to make [`Self::not_an_instance`] of it).
        pub fn address(&self) -> usize {
            self.c as usize
        }

        /// The component that `fmi2Instantiate` would return for this instance (built, e.g., with
        /// a Rust log sink).
        pub fn from_instance(inst: Instance<M>) -> Self {
            Component {
                c: Slot::into_raw(inst),
                _log: None,
                _m: PhantomData,
            }
        }

        /// `fmi2Instantiate` with these arguments (visible = false, loggingOn = true); `None` where
        /// it returned NULL.
        pub fn instantiate(
            name: Option<&CStr>,
            fmu_type: c_int,
            guid: Option<&CStr>,
            resources: Option<&CStr>,
            cb: Callbacks<'_>,
        ) -> Option<Self> {
            let functions = callbacks(cb);
            let log = match cb {
                Callbacks::Log(log) => Some(log.clone()),
                _ => None,
            };
            let opt = |s: Option<&CStr>| s.map_or(std::ptr::null(), CStr::as_ptr);
            // SAFETY: every string is NULL or NUL-terminated and lives for the call; the callback
            // struct is NULL or valid for the call (the FMU copies it), and its environment, the
            // `CLog`, is kept alive by the component until after fmi2FreeInstance.
            let c = unsafe {
                instantiate::<M>(
                    opt(name),
                    fmu_type,
                    opt(guid),
                    opt(resources),
                    functions
                        .as_ref()
                        .map_or(std::ptr::null(), |f| f as *const _),
                    0,
                    1,
                )
            };
            (!c.is_null()).then(|| Component {
                c,
                _log: log,
                _m: PhantomData,
            })
        }

        /// Whether this is the NULL component.
        pub fn is_null(&self) -> bool {
            self.c.is_null()
        }

        fn inspect<T>(&self, f: impl FnOnce(&Instance<M>) -> T) -> T {
            assert!(!self.c.is_null(), "the NULL component has no instance");
            // SAFETY: `c` is the live instance this component owns; no shim runs during `f` (the
            // component is neither Send nor Sync, and `f` gets no access to it), so this shared
            // borrow is the only reference while it lives.
            f(unsafe { &*(*self.c.cast::<Slot<M>>()).instance.get() })
        }

        /// The machine state.
        pub fn state(&self) -> crate::machine::State {
            self.inspect(|i| i.state())
        }

        /// The communication time.
        pub fn time(&self) -> f64 {
            self.inspect(|i| i.time())
        }

        /// How many FMU states the instance holds.
        pub fn saved_state_count(&self) -> usize {
            self.inspect(|i| i.saved_states().len())
        }

        /// `fmi2SetDebugLogging`; `None` entries are NULL names.
        pub fn set_debug_logging(
            &self,
            on: bool,
            n: usize,
            categories: Option<&[Option<&CStr>]>,
        ) -> c_int {
            let cats = strings(categories);
            // SAFETY: the array is NULL or holds at least n pointers, each NULL or a live string.
            unsafe { set_debug_logging::<M>(self.c, c_int::from(on), n, arr(cats.as_deref(), n)) }
        }

        /// `fmi2SetupExperiment`.
        pub fn setup_experiment(
            &self,
            tolerance: Option<f64>,
            start: f64,
            stop: Option<f64>,
        ) -> c_int {
            // SAFETY: `c` is NULL or live.
            unsafe {
                setup_experiment::<M>(
                    self.c,
                    c_int::from(tolerance.is_some()),
                    tolerance.unwrap_or(0.0),
                    start,
                    c_int::from(stop.is_some()),
                    stop.unwrap_or(0.0),
                )
            }
        }

        /// `fmi2EnterInitializationMode`.
        pub fn enter_initialization_mode(&self) -> c_int {
            // SAFETY: `c` is NULL or live.
            unsafe { enter_initialization_mode::<M>(self.c) }
        }

        /// `fmi2ExitInitializationMode`.
        pub fn exit_initialization_mode(&self) -> c_int {
            // SAFETY: `c` is NULL or live.
            unsafe { exit_initialization_mode::<M>(self.c) }
        }

        /// `fmi2Terminate`.
        pub fn terminate(&self) -> c_int {
            // SAFETY: `c` is NULL or live.
            unsafe { terminate::<M>(self.c) }
        }

        /// `fmi2Reset`.
        pub fn reset(&self) -> c_int {
            // SAFETY: `c` is NULL or live.
            unsafe { reset::<M>(self.c) }
        }

        /// `fmi2DoStep`.
        pub fn do_step(&self, t: f64, h: f64) -> c_int {
            // SAFETY: `c` is NULL or live.
            unsafe { do_step::<M>(self.c, t, h, 1) }
        }

        /// `fmi2GetReal`.
        pub fn get_real(&self, vr: Option<&[u32]>, n: usize, out: Option<&mut [f64]>) -> c_int {
            // SAFETY: both arrays are NULL or hold at least n elements.
            unsafe { get_real::<M>(self.c, arr(vr, n), n, arr_mut(out, n)) }
        }

        /// `fmi2GetInteger`.
        pub fn get_integer(&self, vr: Option<&[u32]>, n: usize, out: Option<&mut [i32]>) -> c_int {
            // SAFETY: both arrays are NULL or hold at least n elements.
            unsafe { get_integer::<M>(self.c, arr(vr, n), n, arr_mut(out, n)) }
        }

        /// `fmi2GetBoolean`.
        pub fn get_boolean(&self, vr: Option<&[u32]>, n: usize, out: Option<&mut [i32]>) -> c_int {
            // SAFETY: both arrays are NULL or hold at least n elements.
            unsafe { get_boolean::<M>(self.c, arr(vr, n), n, arr_mut(out, n)) }
        }

        /// `fmi2GetString`.
        pub fn get_string(
            &self,
            vr: Option<&[u32]>,
            n: usize,
            out: Option<&mut [fmi2String]>,
        ) -> c_int {
            // SAFETY: both arrays are NULL or hold at least n elements.
            unsafe { get_string::<M>(self.c, arr(vr, n), n, arr_mut(out, n)) }
        }

        /// `fmi2SetReal`.
        pub fn set_real(&self, vr: Option<&[u32]>, n: usize, v: Option<&[f64]>) -> c_int {
            // SAFETY: both arrays are NULL or hold at least n elements.
            unsafe { set_real::<M>(self.c, arr(vr, n), n, arr(v, n)) }
        }

        /// `fmi2SetRealInputDerivatives`.
        pub fn set_real_input_derivatives(
            &self,
            vr: Option<&[u32]>,
            n: usize,
            order: Option<&[i32]>,
            v: Option<&[f64]>,
        ) -> c_int {
            // SAFETY: the three arrays are NULL or hold at least n elements.
            unsafe {
                set_real_input_derivatives::<M>(self.c, arr(vr, n), n, arr(order, n), arr(v, n))
            }
        }

        /// `fmi2SetInteger`.
        pub fn set_integer(&self, vr: Option<&[u32]>, n: usize, v: Option<&[i32]>) -> c_int {
            // SAFETY: both arrays are NULL or hold at least n elements.
            unsafe { set_integer::<M>(self.c, arr(vr, n), n, arr(v, n)) }
        }

        /// `fmi2SetBoolean`.
        pub fn set_boolean(&self, vr: Option<&[u32]>, n: usize, v: Option<&[i32]>) -> c_int {
            // SAFETY: both arrays are NULL or hold at least n elements.
            unsafe { set_boolean::<M>(self.c, arr(vr, n), n, arr(v, n)) }
        }

        /// `fmi2SetString`.
        pub fn set_string(&self, vr: Option<&[u32]>, n: usize, v: Option<&[&CStr]>) -> c_int {
            let ptrs: Option<Vec<fmi2String>> = v.map(|v| v.iter().map(|s| s.as_ptr()).collect());
            // SAFETY: both arrays are NULL or hold at least n elements, each a live string.
            unsafe { set_string::<M>(self.c, arr(vr, n), n, arr(ptrs.as_deref(), n)) }
        }

        /// `fmi2GetFMUstate`.
        pub fn get_fmu_state(&self, slot: Option<&mut fmi2FMUstate>) -> c_int {
            // SAFETY: the slot is NULL or a valid pointer; its value is only compared.
            unsafe { get_fmu_state::<M>(self.c, one(slot)) }
        }

        /// `fmi2SetFMUstate`: any handle value is sound, it is only compared.
        #[allow(
            clippy::not_unsafe_ptr_arg_deref,
            reason = "FMU-state handles are tokens the shims compare, never dereference"
        )]
        pub fn set_fmu_state(&self, s: fmi2FMUstate) -> c_int {
            // SAFETY: `c` is NULL or live; `s` is never dereferenced.
            unsafe { set_fmu_state::<M>(self.c, s) }
        }

        /// `fmi2FreeFMUstate`.
        pub fn free_fmu_state(&self, slot: Option<&mut fmi2FMUstate>) -> c_int {
            // SAFETY: the slot is NULL or a valid pointer; its value is only compared.
            unsafe { free_fmu_state::<M>(self.c, one(slot)) }
        }

        /// `fmi2SerializedFMUstateSize`.
        #[allow(
            clippy::not_unsafe_ptr_arg_deref,
            reason = "FMU-state handles are tokens the shims compare, never dereference"
        )]
        pub fn serialized_fmu_state_size(
            &self,
            s: fmi2FMUstate,
            size: Option<&mut usize>,
        ) -> c_int {
            // SAFETY: `size` is NULL or valid; `s` is never dereferenced.
            unsafe { serialized_fmu_state_size::<M>(self.c, s, one(size)) }
        }

        /// `fmi2SerializeFMUstate` into `buf`, announcing `size` bytes.
        #[allow(
            clippy::not_unsafe_ptr_arg_deref,
            reason = "FMU-state handles are tokens the shims compare, never dereference"
        )]
        pub fn serialize_fmu_state(
            &self,
            s: fmi2FMUstate,
            buf: Option<&mut [u8]>,
            size: usize,
        ) -> c_int {
            // SAFETY: the buffer is NULL or holds at least `size` bytes; `s` is never dereferenced.
            unsafe { serialize_fmu_state::<M>(self.c, s, arr_mut(buf, size).cast(), size) }
        }

        /// `fmi2DeSerializeFMUstate` from `buf`, announcing `size` bytes.
        pub fn deserialize_fmu_state(
            &self,
            buf: Option<&[u8]>,
            size: usize,
            slot: Option<&mut fmi2FMUstate>,
        ) -> c_int {
            // SAFETY: the buffer is NULL or holds at least `size` bytes; the slot NULL or valid.
            unsafe { deserialize_fmu_state::<M>(self.c, arr(buf, size).cast(), size, one(slot)) }
        }

        /// One of the entry points of a capability the FMU does not have.
        pub fn unsupported(&self, what: Unsupported) -> c_int {
            // SAFETY: `c` is NULL or live.
            unsafe { unsupported::<M>(self.c, what) }
        }

        /// `fmi2GetStatus`.
        pub fn get_status(&self, kind: c_int, value: Option<&mut c_int>) -> c_int {
            // SAFETY: `value` is NULL or valid.
            unsafe { get_status::<M>(self.c, kind, one(value)) }
        }

        /// `fmi2GetRealStatus`.
        pub fn get_real_status(&self, kind: c_int, value: Option<&mut f64>) -> c_int {
            // SAFETY: `value` is NULL or valid.
            unsafe { get_real_status::<M>(self.c, kind, one(value)) }
        }

        /// `fmi2GetIntegerStatus`.
        pub fn get_integer_status(&self, kind: c_int, value: Option<&mut i32>) -> c_int {
            // SAFETY: `value` is NULL or valid.
            unsafe { get_integer_status::<M>(self.c, kind, one(value)) }
        }

        /// `fmi2GetBooleanStatus`.
        pub fn get_boolean_status(&self, kind: c_int, value: Option<&mut i32>) -> c_int {
            // SAFETY: `value` is NULL or valid.
            unsafe { get_boolean_status::<M>(self.c, kind, one(value)) }
        }

        /// `fmi2GetStringStatus`.
        pub fn get_string_status(&self, kind: c_int, value: Option<&mut fmi2String>) -> c_int {
            // SAFETY: `value` is NULL or valid.
            unsafe { get_string_status::<M>(self.c, kind, one(value)) }
        }
    }
}
