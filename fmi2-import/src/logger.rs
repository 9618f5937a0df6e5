//! Routing of FMU log messages to a [`LogSink`], and memory of the last message of level
//! Discard or above (the reason a failing call gives).
//!
//! The FMU calls the C shim `hydroarm_fmi2_logger` (logger.c), which formats the variadic message
//! and calls [`deliver`] through the first field of the [`LoggerContext`] passed as
//! `componentEnvironment`. The shim formats defensively (its header comment has the policy): `%n`
//! is never honoured and every string the FMU hands over, the format included, is read through
//! the kernel, so a message with conversions but no arguments cannot crash the master. What
//! reaches [`deliver`] is always the shim's own NUL-terminated copy.

use std::borrow::Cow;
use std::ffi::{CStr, c_char, c_int, c_void};
use std::io::Write;
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use fmi2_sys::{fmi2CallbackFunctions, fmi2Status};

use crate::error::known_status;
use crate::library::FATAL;

/// Receives every message an instance logs, already formatted.
pub trait LogSink: Send + Sync {
    /// One message. `category` is empty when the FMU passed NULL.
    fn log(&self, instance: &str, status: fmi2Status, category: &str, message: &str);

    /// One message logged with `status`, a code that is not an [`fmi2Status`] (FMI 2.0 defines
    /// 0 to 5). It counts as an error-level message (it is remembered as the reason of a failing
    /// call). The default passes it to [`Self::log`] as `fmi2Error`, the message prefixed with
    /// `[status N] `, so that it is neither hidden nor mistaken for `fmi2Fatal`; a sink that
    /// prints the status overrides this to print `[status N]` in its place.
    fn log_invalid_status(&self, instance: &str, status: c_int, category: &str, message: &str) {
        self.log(
            instance,
            fmi2Status::fmi2Error,
            category,
            &format!("[status {status}] {message}"),
        );
    }
}

/// Writes each message as one line to standard error.
#[derive(Debug, Clone, Copy, Default)]
pub struct StderrSink;

impl LogSink for StderrSink {
    fn log(&self, instance: &str, status: fmi2Status, category: &str, message: &str) {
        // A failed write to stderr has nowhere better to be reported.
        let _ = writeln!(
            std::io::stderr().lock(),
            "[{}] {instance} ({category}): {message}",
            status.name()
        );
    }

    fn log_invalid_status(&self, instance: &str, status: c_int, category: &str, message: &str) {
        // A failed write to stderr has nowhere better to be reported.
        let _ = writeln!(
            std::io::stderr().lock(),
            "[status {status}] {instance} ({category}): {message}"
        );
    }
}

unsafe extern "C" {
    /// The variadic FMI 2 logger implemented in logger.c.
    fn hydroarm_fmi2_logger(
        env: *mut c_void,
        instance_name: *const c_char,
        status: c_int,
        category: *const c_char,
        message: *const c_char,
        ...
    );
}

type DeliverFn =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);

/// Per-instance environment handed to the FMU. Its address must stay fixed while the FMU lives,
/// so it is always heap-allocated (leaked from a `Box`) and owned through a raw pointer by the
/// instance, which frees it with `Box::from_raw` after `fmi2FreeInstance`.
#[repr(C)]
pub(crate) struct LoggerContext {
    /// Read by logger.c; must stay the first field.
    deliver: DeliverFn,
    sink: Arc<dyn LogSink>,
    /// The library's state word (see `Fmi2Library`): its low bits count the messages of level
    /// Discard or above of all instances of the library, which numbers this instance's messages
    /// so that a failing call can tell whether the last one was logged during that call.
    errors_seen: Arc<AtomicU64>,
    last_error: Mutex<Option<(u64, String)>>,
    /// The callback struct given to `fmi2Instantiate`; kept here so that it outlives the instance
    /// even for FMUs that keep the pointer instead of copying the struct.
    pub(crate) callbacks: fmi2CallbackFunctions,
}

impl LoggerContext {
    /// Allocates a context and fills in the callback struct that points back to it.
    pub(crate) fn new_raw(sink: Arc<dyn LogSink>, state: Arc<AtomicU64>) -> NonNull<LoggerContext> {
        let context = NonNull::from(Box::leak(Box::new(LoggerContext {
            deliver,
            sink,
            errors_seen: state,
            last_error: Mutex::new(None),
            callbacks: fmi2CallbackFunctions {
                logger: Some(hydroarm_fmi2_logger),
                allocate_memory: Some(libc::calloc),
                free_memory: Some(libc::free),
                step_finished: None,
                component_environment: std::ptr::null_mut(),
            },
        })));
        // SAFETY: `context` was just leaked from a box and is not shared yet.
        unsafe { (*context.as_ptr()).callbacks.component_environment = context.as_ptr().cast() };
        context
    }

    /// A marker to pass to [`Self::error_since`] after a call.
    #[inline(always)]
    pub(crate) fn mark(&self) -> u64 {
        self.errors_seen.load(Ordering::Acquire) & !FATAL
    }

    /// The last error-level message, if it was logged after `mark` was taken.
    pub(crate) fn error_since(&self, mark: u64) -> Option<String> {
        let guard = self
            .last_error
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        guard
            .as_ref()
            .filter(|(sequence, _)| *sequence > mark & !FATAL)
            .map(|(_, text)| text.clone())
    }

    /// The last error-level message this instance logged, whenever that was.
    pub(crate) fn last_error(&self) -> Option<String> {
        let guard = self
            .last_error
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        guard.as_ref().map(|(_, text)| text.clone())
    }

    fn record(&self, instance: &str, status: fmi2Status, category: &str, message: &str) {
        // Discard included: an FMU that refuses a value with fmi2Discard logs its reason at that
        // level, and the caller's error must carry it whatever the sink shows.
        if status >= fmi2Status::fmi2Discard {
            self.remember_error(message);
        }
        self.sink.log(instance, status, category, message);
    }

    /// A message logged with a code that is not an `fmi2Status`: an error-level message, passed
    /// on as what it is ([`LogSink::log_invalid_status`]).
    fn record_invalid(&self, instance: &str, status: c_int, category: &str, message: &str) {
        self.remember_error(message);
        self.sink
            .log_invalid_status(instance, status, category, message);
    }

    fn remember_error(&self, message: &str) {
        let mut guard = self
            .last_error
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        // Shared with the other instances of the library: numbers are unique and increasing, so
        // that a message of this instance is newer than a marker exactly if it was logged after
        // the marker was taken.
        let sequence = (self.errors_seen.fetch_add(1, Ordering::AcqRel) + 1) & !FATAL;
        *guard = Some((sequence, message.to_owned()));
    }
}

/// A C string from a logger callback as text ("" for NULL).
///
/// # Safety
/// `pointer` is NULL or a NUL-terminated string that stays valid while the result lives (the
/// callers use it only within the callback that received the pointer).
pub(crate) unsafe fn text<'a>(pointer: *const c_char) -> Cow<'a, str> {
    if pointer.is_null() {
        return Cow::Borrowed("");
    }
    // SAFETY: non-NULL, NUL-terminated and live for `'a`, by the caller's contract.
    unsafe { CStr::from_ptr(pointer) }.to_string_lossy()
}

/// Called by logger.c with the formatted message.
///
/// # Safety
///
/// `env` must be NULL or the `componentEnvironment` registered by [`LoggerContext::new_raw`],
/// still alive; the three strings must be NULL or NUL-terminated and valid for the call. logger.c
/// guarantees both: it passes the environment the FMU handed it and its own copies of the texts.
unsafe extern "C" fn deliver(
    env: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: logger.c calls this only with the `componentEnvironment` we registered, which points
    // to a live `LoggerContext` (freed only after fmi2FreeInstance returned); only shared access
    // is taken, and all its mutable state is behind atomics or a mutex.
    let context = unsafe { &*env.cast::<LoggerContext>() };
    // A panicking sink must not unwind into the FMU's C frames (that would abort the process).
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // SAFETY: logger.c passes NULL or NUL-terminated strings that live for this callback,
        // and the texts are used only within it.
        let (name, category, message) =
            unsafe { (text(instance_name), text(category), text(message)) };
        // `fmi2Status::from_raw` would call an undefined code fmi2Fatal.
        match known_status(status) {
            Some(known) => context.record(&name, known, &category, &message),
            None => context.record_invalid(&name, status, &category, &message),
        }
    }));
}

/// The FMI 3.0 logger, a child of this module so that it shares `LoggerContext`.
#[path = "fmi3/logger.rs"]
pub(crate) mod fmi3;
