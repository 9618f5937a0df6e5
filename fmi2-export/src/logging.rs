//! Messages to the host: the declared log categories, what is enabled, and formatting rules.
//!
//! The FMI 2 logger has printf semantics, so the text is passed as the format string with every `%`
//! doubled (a host that formats gets the text back; one that prints the raw string shows `%%` at
//! worst, never reads a missing argument). The FMI 3 logger takes the text as it is. The call
//! itself is in `ffi`, the only unsafe module.

use fmi2_sys::fmi3::{fmi3InstanceEnvironment, fmi3LogMessageCallback};
use fmi2_sys::{fmi2CallbackFunctions, fmi2Status};
use std::ffi::{CStr, CString};

/// A log category of every FMU built with this layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Category {
    /// Informational messages about what the model did (initialization results, solver choice).
    Events = 0,
    /// Messages that accompany an `fmi2Warning`.
    StatusWarning = 1,
    /// Messages that accompany an `fmi2Discard`.
    StatusDiscard = 2,
    /// Messages that accompany an `fmi2Error`.
    StatusError = 3,
    /// Messages that accompany an `fmi2Fatal`.
    StatusFatal = 4,
}

/// Declared categories: (name, description), indexed by [`Category`].
pub const CATEGORIES: [(&CStr, &str); 5] = [
    (
        c"logEvents",
        "Informational messages: initialization results, solver settings",
    ),
    (c"logStatusWarning", "Reasons for fmi2Warning"),
    (c"logStatusDiscard", "Reasons for fmi2Discard"),
    (c"logStatusError", "Reasons for fmi2Error"),
    (c"logStatusFatal", "Reasons for fmi2Fatal"),
];

impl Category {
    /// The category that explains a status.
    pub fn for_status(status: fmi2Status) -> Category {
        match status {
            fmi2Status::fmi2Warning => Category::StatusWarning,
            fmi2Status::fmi2Discard => Category::StatusDiscard,
            fmi2Status::fmi2Error => Category::StatusError,
            fmi2Status::fmi2Fatal => Category::StatusFatal,
            _ => Category::Events,
        }
    }

    /// Looks a category up by its declared name; `logAll` is not a category but selects all.
    pub fn from_name(name: &str) -> Option<Category> {
        CATEGORIES
            .iter()
            .position(|(n, _)| n.to_str() == Ok(name))
            .map(|i| match i {
                0 => Category::Events,
                1 => Category::StatusWarning,
                2 => Category::StatusDiscard,
                3 => Category::StatusError,
                _ => Category::StatusFatal,
            })
    }
}

/// Where the host wants messages, as the FMI version of its instantiate call defines it.
#[derive(Debug, Clone, Copy)]
pub(crate) enum HostLogger {
    /// FMI 2.0: the variadic, printf-style logger of the callback struct.
    Fmi2(fmi2CallbackFunctions),
    /// FMI 3.0: a plain function of (environment, status, category, message).
    Fmi3 {
        env: fmi3InstanceEnvironment,
        log: fmi3LogMessageCallback,
    },
}

/// The host's callbacks plus the per-category switches of one instance.
pub struct Logger {
    pub(crate) host: HostLogger,
    pub(crate) instance_name: CString,
    enabled: [bool; 5],
    sink: Option<Box<Sink>>,
}

/// A Rust-side receiver of messages, for hosts that live in the same process (tests).
pub type Sink = dyn Fn(fmi2Status, &str, &str) + Send + Sync;

impl std::fmt::Debug for Logger {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Logger")
            .field("instance_name", &self.instance_name)
            .field("enabled", &self.enabled)
            .finish()
    }
}

impl Logger {
    /// Copies the callbacks and the instance name. Status messages are on from the start (a host
    /// wants to know why a call failed); `logEvents` follows `loggingOn`.
    pub fn new(callbacks: fmi2CallbackFunctions, instance_name: CString, logging_on: bool) -> Self {
        Logger {
            host: HostLogger::Fmi2(callbacks),
            instance_name,
            enabled: [logging_on, true, true, true, true],
            sink: None,
        }
    }

    /// The logger of an FMI 3.0 instance: `log` (NULL allowed) is called with `env`. Unlike FMI
    /// 2.0, `loggingOn = false` means no message at all (the standard: the callback is then not
    /// called); `fmi3SetDebugLogging` switches categories on later.
    pub fn new_fmi3(
        env: fmi3InstanceEnvironment,
        log: fmi3LogMessageCallback,
        instance_name: CString,
        logging_on: bool,
    ) -> Self {
        Logger {
            host: HostLogger::Fmi3 { env, log },
            instance_name,
            enabled: [logging_on; 5],
            sink: None,
        }
    }

    /// A logger that drops everything (used where no host callbacks exist, e.g. in unit tests).
    pub fn silent(instance_name: &str) -> Self {
        let callbacks = fmi2CallbackFunctions {
            logger: None,
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: std::ptr::null_mut(),
        };
        let name = CString::new(instance_name.replace('\0', "")).unwrap_or_default();
        Logger {
            host: HostLogger::Fmi2(callbacks),
            instance_name: name,
            enabled: [true; 5],
            sink: None,
        }
    }

    /// A logger that hands every enabled message to `sink` as (status, category, text).
    pub fn with_sink(instance_name: &str, sink: Box<Sink>) -> Self {
        Logger {
            sink: Some(sink),
            ..Logger::silent(instance_name)
        }
    }

    /// The same host callbacks, name and categories, without a Rust sink (for messages about an
    /// instance that cannot be reached through it).
    pub(crate) fn detached(&self) -> Logger {
        Logger {
            host: self.host,
            instance_name: self.instance_name.clone(),
            enabled: self.enabled,
            sink: None,
        }
    }

    /// The instance name as given to `fmi2Instantiate`.
    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("")
    }

    /// Switches every category.
    pub fn set_all(&mut self, on: bool) {
        self.enabled = [on; 5];
    }

    /// Switches one category.
    pub fn set(&mut self, c: Category, on: bool) {
        self.enabled[c as usize] = on;
    }

    /// Whether a category is on.
    pub fn is_enabled(&self, c: Category) -> bool {
        self.enabled[c as usize]
    }

    /// Sends a message if its category is enabled and the host gave a logger.
    pub fn log(&self, status: fmi2Status, category: Category, message: &str) {
        if !self.enabled[category as usize] {
            return;
        }
        let cat = CATEGORIES[category as usize].0;
        if let Some(sink) = &self.sink {
            sink(status, cat.to_str().unwrap_or(""), message);
        }
        match self.host {
            HostLogger::Fmi2(callbacks) if callbacks.logger.is_some() => {
                crate::ffi::call_logger(self, status, cat, &escape_printf(message));
            }
            // The FMI 3.0 logger takes the finished text: no printf escaping.
            HostLogger::Fmi3 { log: Some(_), .. } => {
                let text = CString::new(message.replace('\0', "")).unwrap_or_default();
                crate::ffi::call_logger(self, status, cat, &text);
            }
            _ => {}
        }
    }

    /// Logs an informational message (`logEvents`).
    pub fn event(&self, message: &str) {
        self.log(fmi2Status::fmi2OK, Category::Events, message);
    }
}

/// Doubles every `%` and drops NUL bytes, so that the text survives being used as a printf format.
pub fn escape_printf(message: &str) -> CString {
    let escaped: String = message
        .chars()
        .filter(|&c| c != '\0')
        .collect::<String>()
        .replace('%', "%%");
    // No NUL remains, so this cannot fail; fall back to an empty message rather than panic.
    CString::new(escaped).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_is_escaped_and_nul_dropped() {
        assert_eq!(
            escape_printf("50% of %s\0x").to_str().unwrap(),
            "50%% of %%sx"
        );
    }

    #[test]
    fn categories_by_name() {
        assert_eq!(
            Category::from_name("logStatusError"),
            Some(Category::StatusError)
        );
        assert_eq!(Category::from_name("logEvents"), Some(Category::Events));
        assert_eq!(Category::from_name("nope"), None);
    }
}
