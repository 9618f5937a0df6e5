//! Typed errors: [`ImportError`] for unpacking an FMU, [`FmiError`] for loading and calling it.

use std::ffi::c_int;
use std::io;
use std::path::{Path, PathBuf};

use fmi2_sys::fmi2Status;

/// Why an `.fmu` archive could not be unpacked or read. Every variant names the `.fmu` file.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The file could not be opened or read.
    #[error("cannot read FMU {}: {source}", fmu.display())]
    Open {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// The underlying I/O error.
        source: io::Error,
    },
    /// The file is not a readable zip archive.
    #[error("FMU {} is not a valid zip archive: {source}", fmu.display())]
    Zip {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// What the zip reader reported.
        source: zip::result::ZipError,
    },
    /// An entry was refused because unpacking it could escape or subvert the target directory.
    #[error("FMU {}: entry `{entry}` rejected: {reason}", fmu.display())]
    UnsafeEntry {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// The entry name as stored in the archive (lossy UTF-8).
        entry: String,
        /// Which rule it broke.
        reason: &'static str,
    },
    /// The archive exceeds an [`ExtractLimits`](crate::ExtractLimits) cap.
    #[error("FMU {}: {what} exceeds the limit of {limit}", fmu.display())]
    LimitExceeded {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// Which quantity (for example "uncompressed size in bytes").
        what: &'static str,
        /// The cap in force.
        limit: u64,
    },
    /// An entry could not be unpacked (bad data, checksum, disk full, ...).
    #[error("FMU {}: cannot unpack `{entry}`: {source}", fmu.display())]
    Extract {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// The entry, or the directory being created.
        entry: String,
        /// The underlying error.
        source: io::Error,
    },
    /// A file the caller asked for is not in the archive.
    #[error("FMU {} contains no `{entry}`", fmu.display())]
    Missing {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// The path inside the archive.
        entry: String,
    },
}

/// Why loading an FMU's library or calling one of its functions failed.
#[derive(Debug, thiserror::Error)]
pub enum FmiError {
    /// `dlopen` failed (or the binary is missing); `reason` carries the `dlerror()` text.
    #[error("cannot load shared library {}{origin}: {reason}", library.display())]
    Load {
        /// The shared library.
        library: PathBuf,
        /// `" of FMU <path>"` when the library came from an extracted FMU, else empty.
        origin: String,
        /// `dlerror()` text or a description of the problem.
        reason: String,
    },
    /// A required FMI symbol is not exported by the library.
    #[error("shared library {}{origin} does not export `{symbol}`: {reason}", library.display())]
    Symbol {
        /// The shared library.
        library: PathBuf,
        /// `" of FMU <path>"` when the library came from an extracted FMU, else empty.
        origin: String,
        /// The missing symbol.
        symbol: &'static str,
        /// `dlerror()` text.
        reason: String,
    },
    /// `fmi2Instantiate` returned NULL. The text names the instance, the model identifier (the
    /// library's file stem) and the library; a caller that knows the `.fmu` file adds it.
    #[error(
        "fmi2Instantiate of instance `{instance}` {} returned NULL{}",
        instantiated_from(library),
        logged_suffix(message)
    )]
    Instantiate {
        /// The requested instance name.
        instance: String,
        /// The shared library (`binaries/<platform>/<modelIdentifier>.so`, or a description such
        /// as `(in the host process)` when it was loaded elsewhere).
        library: PathBuf,
        /// The last error-level message the FMU logged during the call.
        message: Option<String>,
    },
    /// An FMI function returned a status that ends the operation (Discard outside `fmi2DoStep`,
    /// Error, Fatal, or Pending from a call other than `fmi2DoStep`). A code that is not an
    /// `fmi2Status` at all is a [`FmiError::BadResult`] instead.
    #[error(
        "{function} of instance `{instance}` returned {}{}",
        status_name(function, *status),
        logged_suffix(message)
    )]
    Status {
        /// The instance name.
        instance: String,
        /// The FMI function, e.g. `"fmi2DoStep"`.
        function: &'static str,
        /// The status returned.
        status: fmi2Status,
        /// The last error-level message the instance logged during the call.
        message: Option<String>,
    },
    /// The caller's arguments cannot be passed to the FMU (length mismatch, NUL in a string,
    /// a saved state of another instance).
    #[error("{function} of instance `{instance}`: invalid argument: {detail}")]
    Argument {
        /// The instance name.
        instance: String,
        /// The FMI function that was not called.
        function: &'static str,
        /// What is wrong.
        detail: String,
    },
    /// The instance lives in another process (an isolated or remote component) and that process
    /// or the connection to it failed: it crashed, exited, did not answer in time, or broke the
    /// protocol. `detail` says which, with the signal or exit status.
    #[error("{function} of instance `{instance}` failed in its host: {detail}")]
    Host {
        /// The instance name.
        instance: String,
        /// The FMI function in flight.
        function: &'static str,
        /// What happened.
        detail: String,
    },
    /// The FMU broke the ABI contract: a NULL string with `fmi2OK`, a status code that FMI 2.0
    /// does not define (`the invalid status 42`, which counts as `fmi2Error`), or an
    /// asynchronous `fmi2DoStep` (`fmi2Pending`) whose final status `fmi2GetStatus` cannot tell.
    #[error("{function} of instance `{instance}` returned an invalid result: {detail}")]
    BadResult {
        /// The instance name.
        instance: String,
        /// The FMI function.
        function: &'static str,
        /// What is wrong.
        detail: String,
    },
}

/// The status as the standard of `function` spells it (`fmi3Error` for an `fmi3…` function:
/// FMI 3.0's statuses are FMI 2.0's first five, and are carried as [`fmi2Status`]).
fn status_name(function: &str, status: fmi2Status) -> String {
    let name = status.name();
    match function.strip_prefix("fmi3") {
        Some(_) => name.replacen("fmi2", "fmi3", 1),
        None => name.to_owned(),
    }
}

/// `(model identifier `m`, library /…/m.so)` for a library file, `from …` for a description.
fn instantiated_from(library: &Path) -> String {
    let stem = library
        .file_stem()
        .filter(|_| library.extension().is_some_and(|e| e == "so"));
    match stem {
        Some(stem) => format!(
            "(model identifier `{}`, library {})",
            stem.to_string_lossy(),
            library.display()
        ),
        // A description rather than a path, such as `(in the host process)`.
        None if library.to_string_lossy().starts_with('(') => library.display().to_string(),
        None => format!("from {}", library.display()),
    }
}

/// The [`fmi2Status`] of a status code, or `None` for a code FMI 2.0 does not define (an FMU may
/// return anything; `fmi2Status::from_raw` would call it `fmi2Fatal`).
pub(crate) fn known_status(raw: c_int) -> Option<fmi2Status> {
    (0..=fmi2Status::fmi2Pending as c_int)
        .contains(&raw)
        .then(|| fmi2Status::from_raw(raw))
}

/// The [`fmi2Status`] of an FMI 3.0 status code (its five statuses have the values of FMI 2.0's
/// first five), or `None` for a code FMI 3.0 does not define.
pub(crate) fn known_fmi3_status(raw: c_int) -> Option<fmi2Status> {
    (0..=fmi2Status::fmi2Fatal as c_int)
        .contains(&raw)
        .then(|| fmi2Status::from_raw(raw))
}

/// What an FMI function returning the status code `raw`, which its standard does not define,
/// is reported as (the `detail` of a [`FmiError::BadResult`]): taken as an error, not as fatal.
/// `message`: what the FMU logged during the call.
pub(crate) fn invalid_status_detail(raw: c_int, fmi3: bool, message: &Option<String>) -> String {
    let (version, range, error) = if fmi3 {
        ("3.0", "0 to 4", "fmi3Error")
    } else {
        ("2.0", "0 to 5", "fmi2Error")
    };
    format!(
        "the invalid status {raw} (FMI {version} defines {range}), taken as {error}{}",
        logged_suffix(message)
    )
}

/// How a status code is named in messages: `fmi2Error`, or `the invalid status 42`.
pub(crate) fn status_text(raw: c_int) -> String {
    match known_status(raw) {
        Some(status) => status.name().to_owned(),
        None => format!("the invalid status {raw}"),
    }
}

pub(crate) fn logged_suffix(message: &Option<String>) -> String {
    match message {
        Some(text) => format!("; the FMU logged: {text}"),
        None => String::new(),
    }
}

impl FmiError {
    /// The FMI status behind a [`FmiError::Status`], if that is what this is.
    pub fn status(&self) -> Option<fmi2Status> {
        match self {
            Self::Status { status, .. } => Some(*status),
            _ => None,
        }
    }

    /// The message the FMU logged with the failure, if any.
    pub fn logged_message(&self) -> Option<&str> {
        match self {
            Self::Status { message, .. } | Self::Instantiate { message, .. } => message.as_deref(),
            _ => None,
        }
    }
}
