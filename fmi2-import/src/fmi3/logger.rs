//! The FMI 3.0 logger: `fmi3LogMessageCallback` is not variadic (the FMU formats the message),
//! so a plain Rust `extern "C"` function receives it, and no C shim is needed. Messages go to
//! the same [`LogSink`] and error memory as FMI 2.0's (a child of `logger`, whose
//! `LoggerContext` it reuses).

use std::ffi::{c_int, c_void};
use std::ptr::NonNull;
use std::sync::Arc;
use std::sync::atomic::AtomicU64;

use fmi2_sys::fmi3::fmi3String;

use super::{LogSink, LoggerContext, text};

/// The instance environment of an FMI 3.0 instance: the shared logger context and the instance
/// name (which FMI 3.0 does not pass to the callback). Heap-allocated and freed by the instance
/// after `fmi3FreeInstance`.
pub(crate) struct Fmi3LogEnv {
    pub(crate) context: LoggerContext,
    name: String,
}

impl Fmi3LogEnv {
    /// Allocates an environment; the caller frees it with `Box::from_raw` once the FMU is done
    /// with it.
    pub(crate) fn new_raw(
        sink: Arc<dyn LogSink>,
        state: Arc<AtomicU64>,
        name: &str,
    ) -> NonNull<Fmi3LogEnv> {
        let base = LoggerContext::new_raw(sink, state);
        // SAFETY: `base` was just leaked from a box by `new_raw` and is not shared: take it
        // back, move the context out; its callback struct (FMI 2.0's) is never handed to an FMU.
        let context = *unsafe { Box::from_raw(base.as_ptr()) };
        NonNull::from(Box::leak(Box::new(Fmi3LogEnv {
            context,
            name: name.to_owned(),
        })))
    }
}

/// The `fmi3LogMessageCallback` given to every FMI 3.0 instance.
///
/// # Safety
///
/// `env` must be NULL or the instance environment registered with [`Fmi3LogEnv::new_raw`],
/// still alive; `category` and `message` must be NULL or NUL-terminated strings valid for the
/// call (the FMI 3.0 contract of the callback).
pub(crate) unsafe extern "C" fn log_message(
    env: *mut c_void,
    status: c_int,
    category: fmi3String,
    message: fmi3String,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: the FMU passes back the environment we registered, which stays allocated until
    // after fmi3FreeInstance; only shared access is taken (atomics and a mutex inside).
    let env = unsafe { &*env.cast::<Fmi3LogEnv>() };
    // A panicking sink must not unwind into the FMU's C frames.
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // SAFETY: the FMU passes NULL or NUL-terminated strings that live for this callback
        // (the FMI 3.0 contract of logMessage), and the texts are used only within it.
        let (category, message) = unsafe { (text(category), text(message)) };
        // The five FMI 3.0 statuses have the values of FMI 2.0's first five; any other code
        // is passed on as what it is (`fmi3Status::from_raw` would call it fmi3Fatal).
        match crate::error::known_fmi3_status(status) {
            Some(known) => env.context.record(&env.name, known, &category, &message),
            None => env
                .context
                .record_invalid(&env.name, status, &category, &message),
        }
    }));
}
