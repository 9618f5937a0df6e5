//! `dlopen` of an FMU binary and its table of the 34 Co-Simulation entry points.
//!
//! FMUs built with pythonfmu (and other embedded-Python exporters) do not link libpython: they
//! expect the host process to provide the Python C API, so a plain `dlopen` fails with
//! `undefined symbol: _Py_NoneStruct` (or another `Py…` symbol). When that happens the loader
//! loads a libpython with `RTLD_GLOBAL`, says so on standard error, and tries once more. The
//! libpython is, in this order: the one passed to [`Fmi2Library::load_with_libpython`] /
//! [`Fmi2Library::load_from_fmu_with_libpython`], the one set for the process with
//! [`set_default_libpython`] (the orchestrator's `--libpython`), the file named by the environment variable
//! `HYDROARM_LIBPYTHON`, or the shared libpython of the `python3` found on `PATH` (asked through
//! `sysconfig`). It stays loaded for the life of the process (Python cannot be unloaded).

use std::ffi::{CStr, CString, c_int, c_void};
use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use fmi2_sys::*;

use crate::archive::ExtractedFmu;
use crate::error::FmiError;

/// Declares a function table once and derives from it both the struct and the resolver, so a
/// field cannot be added without its symbol (and the unit tests check the symbol lists). An
/// entry with `or $stub` is one a library may leave out: it then gets the stub, which answers
/// every call with an error, and the symbol is listed as missing (see
/// [`Fmi2Library::missing_functions`]). Serves the FMI 2.0 table here and the FMI 3.0 one in
/// `fmi3`; `$header` names the C header whose prototypes the field types are.
macro_rules! function_table {
    (
        $(#[$attr:meta])*
        $table:ident from $header:literal {
            $( $field:ident : $ty:ty = $symbol:literal $(or $stub:expr)?, )*
        }
    ) => {
        $(#[$attr])*
        ///
        #[doc = concat!("The field types are the prototypes of `", $header, "`.")]
        #[derive(Clone, Copy)]
        pub(crate) struct $table {
            $( pub(crate) $field: $ty, )*
        }

        /// Symbol names in declaration order (checked against the `CO_SIMULATION_SYMBOLS` of
        /// `fmi2_sys`).
        #[cfg(test)]
        const TABLE_SYMBOLS: &[&str] = &[$( $symbol, )*];

        impl $table {
            /// The table, with the symbols that were missing and got their stub.
            fn resolve(
                handle: *mut c_void,
                library: &Path,
                origin: &str,
            ) -> Result<(Self, Vec<&'static str>), FmiError> {
                let mut missing = Vec::new();
                let table = Self {
                    $( $field: match lookup(handle, concat!($symbol, "\0"), $symbol, library, origin) {
                        // SAFETY: `address` is the non-NULL address of the exported function
                        // named by the entry's symbol, whose C prototype in the version's
                        // function-types header (the table's `from`) is exactly the entry's
                        // function-pointer type; data and function pointers have the same size
                        // and representation on the platforms dlopen supports.
                        Ok(address) => unsafe { std::mem::transmute::<*mut c_void, $ty>(address) },
                        Err(error) => or_stub!(error, missing, $symbol $(, $stub)?),
                    }, )*
                };
                Ok((table, missing))
            }
        }
    };
}

/// The fallback of a table entry (see `function_table!`): none, the load fails; a stub, it is
/// taken and the symbol noted.
macro_rules! or_stub {
    ($error:expr, $missing:ident, $symbol:literal) => {
        return Err($error)
    };
    ($error:expr, $missing:ident, $symbol:literal, $stub:expr) => {{
        let _not_exported = $error;
        $missing.push($symbol);
        $stub
    }};
}

/// Stand-ins for entry points a library does not export (see `function_table!`): each refuses
/// the call with `$error` (the version's error status) without touching its arguments.
macro_rules! refusing_stubs {
    ($error:expr; $( $name:ident $(<$generic:ident>)? ( $($arg:ty),* ); )*) => {$(
        extern "C" fn $name $(<$generic>)? ($(_: $arg),*) -> c_int {
            $error
        }
    )*};
}

// FMI 2.0 §2.3 asks every Co-Simulation function to be present, but libraries from some tools
// leave out the ones their FMU's capabilities do not need (fmpy runs them): refusing the whole
// FMU for a function no call of the run makes helped nobody.
refusing_stubs! {
    fmi2Status::fmi2Error as c_int;
    missing_get_fmu_state(fmi2Component, *mut fmi2FMUstate);
    missing_set_fmu_state(fmi2Component, fmi2FMUstate);
    missing_free_fmu_state(fmi2Component, *mut fmi2FMUstate);
    missing_serialized_fmu_state_size(fmi2Component, fmi2FMUstate, *mut usize);
    missing_serialize_fmu_state(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize);
    missing_deserialize_fmu_state(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate);
    missing_get_directional_derivative(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2ValueReference,
        usize,
        *const fmi2Real,
        *mut fmi2Real
    );
    missing_set_real_input_derivatives(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Integer,
        *const fmi2Real
    );
    missing_get_real_output_derivatives(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Integer,
        *mut fmi2Real
    );
    missing_cancel_step(fmi2Component);
    missing_get_status(fmi2Component, c_int, *mut c_int);
    missing_get_real_status(fmi2Component, c_int, *mut fmi2Real);
    missing_get_integer_status(fmi2Component, c_int, *mut fmi2Integer);
    missing_get_boolean_status(fmi2Component, c_int, *mut fmi2Boolean);
    missing_get_string_status(fmi2Component, c_int, *mut fmi2String);
}

function_table! {
    /// Every entry point of an FMI 2.0 Co-Simulation library, resolved once at load.
    #[allow(
        dead_code,
        reason = "all 34 are resolved (or stubbed, for the capability-only ones); \
                  the Model-Exchange-style extras are not wrapped yet"
    )]
    Fmi2Functions from "fmi2FunctionTypes.h" {
        get_types_platform: fmi2GetTypesPlatformTYPE = "fmi2GetTypesPlatform",
        get_version: fmi2GetVersionTYPE = "fmi2GetVersion",
        set_debug_logging: fmi2SetDebugLoggingTYPE = "fmi2SetDebugLogging",
        instantiate: fmi2InstantiateTYPE = "fmi2Instantiate",
        free_instance: fmi2FreeInstanceTYPE = "fmi2FreeInstance",
        setup_experiment: fmi2SetupExperimentTYPE = "fmi2SetupExperiment",
        enter_initialization_mode: fmi2ComponentFnTYPE = "fmi2EnterInitializationMode",
        exit_initialization_mode: fmi2ComponentFnTYPE = "fmi2ExitInitializationMode",
        terminate: fmi2ComponentFnTYPE = "fmi2Terminate",
        reset: fmi2ComponentFnTYPE = "fmi2Reset",
        get_real: fmi2GetRealTYPE = "fmi2GetReal",
        get_integer: fmi2GetIntegerTYPE = "fmi2GetInteger",
        get_boolean: fmi2GetBooleanTYPE = "fmi2GetBoolean",
        get_string: fmi2GetStringTYPE = "fmi2GetString",
        set_real: fmi2SetRealTYPE = "fmi2SetReal",
        set_integer: fmi2SetIntegerTYPE = "fmi2SetInteger",
        set_boolean: fmi2SetBooleanTYPE = "fmi2SetBoolean",
        set_string: fmi2SetStringTYPE = "fmi2SetString",
        get_fmu_state: fmi2GetFMUstateTYPE = "fmi2GetFMUstate" or missing_get_fmu_state,
        set_fmu_state: fmi2SetFMUstateTYPE = "fmi2SetFMUstate" or missing_set_fmu_state,
        free_fmu_state: fmi2FreeFMUstateTYPE = "fmi2FreeFMUstate" or missing_free_fmu_state,
        serialized_fmu_state_size: fmi2SerializedFMUstateSizeTYPE = "fmi2SerializedFMUstateSize" or missing_serialized_fmu_state_size,
        serialize_fmu_state: fmi2SerializeFMUstateTYPE = "fmi2SerializeFMUstate" or missing_serialize_fmu_state,
        deserialize_fmu_state: fmi2DeSerializeFMUstateTYPE = "fmi2DeSerializeFMUstate" or missing_deserialize_fmu_state,
        get_directional_derivative: fmi2GetDirectionalDerivativeTYPE = "fmi2GetDirectionalDerivative" or missing_get_directional_derivative,
        set_real_input_derivatives: fmi2SetRealInputDerivativesTYPE = "fmi2SetRealInputDerivatives" or missing_set_real_input_derivatives,
        get_real_output_derivatives: fmi2GetRealOutputDerivativesTYPE = "fmi2GetRealOutputDerivatives" or missing_get_real_output_derivatives,
        do_step: fmi2DoStepTYPE = "fmi2DoStep",
        cancel_step: fmi2ComponentFnTYPE = "fmi2CancelStep" or missing_cancel_step,
        get_status: fmi2GetStatusTYPE = "fmi2GetStatus" or missing_get_status,
        get_real_status: fmi2GetRealStatusTYPE = "fmi2GetRealStatus" or missing_get_real_status,
        get_integer_status: fmi2GetIntegerStatusTYPE = "fmi2GetIntegerStatus" or missing_get_integer_status,
        get_boolean_status: fmi2GetBooleanStatusTYPE = "fmi2GetBooleanStatus" or missing_get_boolean_status,
        get_string_status: fmi2GetStringStatusTYPE = "fmi2GetStringStatus" or missing_get_string_status,
    }
}

/// A loaded FMU shared library. Instances hold it in an `Arc`, so it is closed only after the last
/// instance (and the last saved state) is freed.
pub struct Fmi2Library {
    handle: *mut c_void,
    functions: Fmi2Functions,
    path: PathBuf,
    /// The library's call state, shared with its instances and their loggers: the [`FATAL`] bit,
    /// set when any instance returned `fmi2Fatal` (the standard then makes every instance of this
    /// model unusable, so no further call is made and nothing is freed or closed), and below it
    /// the number of error-level messages logged by any of its instances. One word, so that the
    /// stepping path tests the flag and takes the log marker with one load.
    state: Arc<AtomicU64>,
    /// The libpython loaded (`RTLD_GLOBAL`) so that this library could be loaded, if one was.
    libpython: Option<PathBuf>,
    /// The capability-only entry points the library does not export, answered by stubs.
    missing: Vec<&'static str>,
}

/// The fatal bit of [`Fmi2Library`]'s state word; the bits below count logged errors.
pub(crate) const FATAL: u64 = 1 << 63;

// SAFETY: the handle is only passed to `dlclose` in `Drop` (which has exclusive access); the
// function table is plain code pointers. FMI 2.0 allows different instances of one library to be
// used from different threads, and per-instance exclusivity is enforced by `Instance` (`&mut self`).
unsafe impl Send for Fmi2Library {}
// SAFETY: see `Send`; the only mutable state is the atomic state word.
unsafe impl Sync for Fmi2Library {}

impl std::fmt::Debug for Fmi2Library {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmi2Library")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

impl Fmi2Library {
    /// Loads the shared library at `path` (`RTLD_NOW | RTLD_LOCAL`) and resolves all 34 symbols
    /// (see [`Self::missing_functions`] for the ones that may be missing).
    /// A library that needs the Python C API gets a libpython first (see the module docs). A
    /// library whose `fmi2GetTypesPlatform()` is not `"default"` (FMI 2.0 §2.1.4: it uses other C
    /// types) is refused with [`FmiError::Load`].
    pub fn load(path: &Path) -> Result<Self, FmiError> {
        Self::load_with_origin(path, String::new(), None)
    }

    /// [`Self::load`], with `libpython` as the library to provide the Python C API if the binary
    /// needs it (`None`: `HYDROARM_LIBPYTHON`, else the libpython of `python3` on `PATH`).
    pub fn load_with_libpython(path: &Path, libpython: Option<&Path>) -> Result<Self, FmiError> {
        Self::load_with_origin(path, String::new(), libpython)
    }

    /// Loads `binaries/linux64/<model_identifier>.so` of an unpacked FMU; errors name the `.fmu`.
    /// Without that file the error says what is there instead
    /// ([`ExtractedFmu::binary_problem`]).
    pub fn load_from_fmu(fmu: &ExtractedFmu, model_identifier: &str) -> Result<Self, FmiError> {
        Self::load_from_fmu_with_libpython(fmu, model_identifier, None)
    }

    /// [`Self::load_from_fmu`] with an explicit libpython (see [`Self::load_with_libpython`]).
    pub fn load_from_fmu_with_libpython(
        fmu: &ExtractedFmu,
        model_identifier: &str,
        libpython: Option<&Path>,
    ) -> Result<Self, FmiError> {
        let path = fmu.binary_path(model_identifier);
        let origin = format!(" of FMU {}", fmu.fmu_path().display());
        if let Some(reason) = library_file_name_problem(model_identifier) {
            return Err(FmiError::Load {
                library: path,
                origin,
                reason,
            });
        }
        if let Some(problem) = fmu.binary_problem("linux64", model_identifier) {
            return Err(FmiError::Load {
                library: path,
                origin,
                reason: problem,
            });
        }
        Self::load_with_origin(&path, origin, libpython)
    }

    fn load_with_origin(
        path: &Path,
        origin: String,
        libpython: Option<&Path>,
    ) -> Result<Self, FmiError> {
        let (handle, provided) = open_library(path, &origin, libpython)?;
        let checked = Fmi2Functions::resolve(handle, path, &origin).and_then(|resolved| {
            check_types_platform(&resolved.0, path, &origin)?;
            Ok(resolved)
        });
        match checked {
            Ok((functions, missing)) => Ok(Self {
                handle,
                functions,
                missing,
                path: path.to_path_buf(),
                state: Arc::new(AtomicU64::new(0)),
                libpython: provided,
            }),
            Err(error) => {
                // SAFETY: `handle` came from a successful dlopen and nothing from it is in use.
                unsafe { libc::dlclose(handle) };
                Err(error)
            }
        }
    }

    /// The path the library was loaded from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The libpython that had to be loaded (`RTLD_GLOBAL`) before this library would load, if
    /// any (see the module docs).
    pub fn libpython(&self) -> Option<&Path> {
        self.libpython.as_deref()
    }

    /// `fmi2GetVersion()` (expected `"2.0"`).
    pub fn version(&self) -> String {
        // SAFETY: the function takes no arguments; the result is checked for NULL in `static_str`.
        static_str(unsafe { (self.functions.get_version)() })
    }

    /// `fmi2GetTypesPlatform()` (expected `"default"`).
    pub fn types_platform(&self) -> String {
        // SAFETY: as in `version`.
        static_str(unsafe { (self.functions.get_types_platform)() })
    }

    /// The entry points the library does not export (FMI 2.0 asks for all 34), each answered by
    /// a stub that refuses every call with `fmi2Error`: only functions that a capability needs
    /// (FMU state, directional and input/output derivatives, `fmi2CancelStep`, the
    /// `fmi2Get*Status` family) may be missing; any other missing one fails the load.
    pub fn missing_functions(&self) -> &[&'static str] {
        &self.missing
    }

    #[inline]
    pub(crate) fn functions(&self) -> &Fmi2Functions {
        &self.functions
    }

    /// Whether a call of an instance of this library returned fatal: the standard then forbids
    /// every further call of the library's instances, freeing included.
    #[inline(always)]
    pub fn is_fatal(&self) -> bool {
        self.state.load(Ordering::Relaxed) & FATAL != 0
    }

    /// The state word (see the field), for instances and their loggers.
    pub(crate) fn state(&self) -> &Arc<AtomicU64> {
        &self.state
    }

    pub(crate) fn mark_fatal(&self) {
        self.state.fetch_or(FATAL, Ordering::Relaxed);
    }
}

impl Drop for Fmi2Library {
    fn drop(&mut self) {
        if self.is_fatal() {
            // A fatal FMU may still run code (threads, leaked instances); unmapping it could crash
            // the process, so the handle is deliberately leaked.
            return;
        }
        // SAFETY: every instance holds an `Arc` of this library, so none is alive any more, and
        // no function pointer of the table survives this value.
        unsafe { libc::dlclose(self.handle) };
    }
}

/// FMI 2.0 §2.1.4: `fmi2GetTypesPlatform()` must return `"default"`, the platform of the
/// standard's `fmi2TypesPlatform.h`. Any other answer means the binary was compiled with other C
/// types for `fmi2Real`, `fmi2Integer`, … than the ones every call of this importer passes, so
/// the library is refused at load rather than called with mismatched arguments.
fn check_types_platform(
    functions: &Fmi2Functions,
    library: &Path,
    origin: &str,
) -> Result<(), FmiError> {
    // SAFETY: the function takes no arguments and returns a pointer to a static string or NULL.
    let platform = unsafe { (functions.get_types_platform)() };
    let answer = if platform.is_null() {
        "NULL".to_owned()
    } else {
        let text = static_str(platform);
        if text == "default" {
            return Ok(());
        }
        format!("\"{}\"", text.escape_debug())
    };
    Err(FmiError::Load {
        library: library.to_path_buf(),
        origin: origin.to_owned(),
        reason: format!(
            "fmi2GetTypesPlatform() returned {answer}, but FMI 2.0 (section 2.1.4) requires \
             \"default\": the binary was built with other C types than fmi2TypesPlatform.h, \
             which this importer uses"
        ),
    })
}

/// `dlopen`s `path`, providing a libpython first if the binary needs the Python C API (see the
/// module docs); returns the handle and the libpython that had to be loaded, if any. Shared by
/// the FMI 2.0 and FMI 3.0 loaders.
pub(crate) fn open_library(
    path: &Path,
    origin: &str,
    libpython: Option<&Path>,
) -> Result<(*mut c_void, Option<PathBuf>), FmiError> {
    let load_error = |reason: String| FmiError::Load {
        library: path.to_path_buf(),
        origin: origin.to_owned(),
        reason,
    };
    let c_path = CString::new(path.as_os_str().as_bytes())
        .map_err(|_| load_error("path contains a NUL byte".to_owned()))?;
    check_segments(path).map_err(load_error)?;
    match dlopen_local(&c_path) {
        Ok(handle) => Ok((handle, None)),
        Err(reason) => {
            let Some(symbol) = missing_python_symbol(&reason) else {
                return Err(load_error(reason));
            };
            let python = provide_libpython(libpython).map_err(|why| {
                load_error(format!(
                    "{reason}. The library needs the Python C API (`{symbol}`), as FMUs \
                     built with pythonfmu do, but no libpython could be loaded: {why}. Set \
                     HYDROARM_LIBPYTHON to a shared libpython (e.g. libpython3.11.so.1.0) \
                     or put the matching python3 on PATH"
                ))
            })?;
            let handle = dlopen_local(&c_path).map_err(|again| {
                load_error(format!(
                    "{again} (after loading {} for `{symbol}`)",
                    python.display()
                ))
            })?;
            Ok((handle, Some(python)))
        }
    }
}

/// Refuses a library whose loadable segments reach past the end of its file. `dlopen` maps the
/// segments from the file, and touching a page beyond its end raises SIGBUS in the loading
/// process before any error can be returned: a truncated binary (a damaged download or archive)
/// would crash the master instead of failing its load. Only the headers are read.
fn check_segments(path: &Path) -> Result<(), String> {
    use object::read::elf::{FileHeader, ProgramHeader};
    let file = std::fs::File::open(path).map_err(|e| format!("cannot open it: {e}"))?;
    let length = file
        .metadata()
        .map_err(|e| format!("cannot read its size: {e}"))?
        .len();
    let data = object::ReadCache::new(file);
    let damaged =
        |e: object::read::Error| format!("not a loadable 64-bit ELF library ({e}); {length} bytes");
    // The program headers only: they are what the loader maps (section headers are optional).
    let header = object::elf::FileHeader64::<object::Endianness>::parse(&data).map_err(damaged)?;
    let endian = header.endian().map_err(damaged)?;
    for segment in header.program_headers(endian, &data).map_err(damaged)? {
        if segment.p_type(endian) != object::elf::PT_LOAD {
            continue;
        }
        let (offset, size) = segment.file_range(endian);
        match offset.checked_add(size) {
            Some(end) if end <= length => {}
            _ => {
                return Err(format!(
                    "the file is truncated: a loadable segment spans bytes {offset} to {} of a \
                     {length}-byte file",
                    offset.saturating_add(size)
                ));
            }
        }
    }
    Ok(())
}

/// `dlopen(path, RTLD_NOW | RTLD_LOCAL)`, or the `dlerror()` text.
fn dlopen_local(path: &CStr) -> Result<*mut c_void, String> {
    // SAFETY: `path` is a valid NUL-terminated string. Loading runs the library's initialisers;
    // trusting an FMU's code is inherent to importing it.
    let handle = unsafe { libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
    if handle.is_null() {
        Err(last_dl_error())
    } else {
        Ok(handle)
    }
}

/// The symbol of an `undefined symbol: NAME` loader error if it belongs to the Python C API.
fn missing_python_symbol(dl_error: &str) -> Option<&str> {
    let (_, rest) = dl_error.split_once("undefined symbol: ")?;
    let symbol = rest.split(|c: char| c.is_whitespace() || c == ',').next()?;
    (symbol.starts_with("Py") || symbol.starts_with("_Py")).then_some(symbol)
}

/// The libpython loaded for earlier libraries: `RTLD_GLOBAL` is process-wide, so one is enough
/// (and a second, different one would clash with the first).
static LIBPYTHON: Mutex<Option<PathBuf>> = Mutex::new(None);

/// The libpython chosen for the whole process (see [`set_default_libpython`]).
static DEFAULT_LIBPYTHON: Mutex<Option<PathBuf>> = Mutex::new(None);

/// Undoes [`set_default_libpython`].
pub fn clear_default_libpython() {
    *DEFAULT_LIBPYTHON
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner()) = None;
}

/// The libpython set by [`set_default_libpython`], if any (a host process of this master is
/// told the same one).
pub fn default_libpython() -> Option<PathBuf> {
    DEFAULT_LIBPYTHON
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
        .clone()
}

/// Chooses the libpython that every later load needing the Python C API uses when none is
/// passed explicitly (before `HYDROARM_LIBPYTHON` and the `python3` on `PATH`). An application
/// sets it once from its options, before opening FMUs.
pub fn set_default_libpython(path: impl Into<PathBuf>) {
    *DEFAULT_LIBPYTHON
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner()) = Some(path.into());
}

/// Makes the Python C API globally available: loads the chosen libpython with `RTLD_GLOBAL`
/// (once per process) and returns its path, or says why it could not.
fn provide_libpython(explicit: Option<&Path>) -> Result<PathBuf, String> {
    let mut loaded = LIBPYTHON
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let default = DEFAULT_LIBPYTHON
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
        .clone();
    let explicit = explicit.map(Path::to_path_buf).or(default);
    let (candidate, source) = match (explicit, std::env::var_os("HYDROARM_LIBPYTHON")) {
        (Some(path), _) => (path, "as requested".to_owned()),
        (None, Some(path)) if !path.is_empty() => {
            (PathBuf::from(path), "from HYDROARM_LIBPYTHON".to_owned())
        }
        _ => match &*loaded {
            // Already provided; the retry failing again would not be about Python.
            Some(path) => return Ok(path.clone()),
            None => (python3_libpython()?, "of the python3 on PATH".to_owned()),
        },
    };
    if loaded.as_deref() == Some(candidate.as_path()) {
        return Ok(candidate);
    }
    let c_path = CString::new(candidate.as_os_str().as_bytes())
        .map_err(|_| format!("{} contains a NUL byte", candidate.display()))?;
    // SAFETY: `c_path` is a valid NUL-terminated string. Loading libpython runs its
    // initialisers, which do not start the interpreter; the handle is deliberately never closed.
    let handle = unsafe { libc::dlopen(c_path.as_ptr(), libc::RTLD_NOW | libc::RTLD_GLOBAL) };
    if handle.is_null() {
        return Err(format!(
            "cannot load {} ({source}): {}",
            candidate.display(),
            last_dl_error()
        ));
    }
    eprintln!(
        "note: an FMU binary needs the Python C API; loaded {} ({source}) with RTLD_GLOBAL",
        candidate.display()
    );
    *loaded = Some(candidate.clone());
    Ok(candidate)
}

/// Asks the `python3` on `PATH` where its shared libpython is.
fn python3_libpython() -> Result<PathBuf, String> {
    const SCRIPT: &str = "import os, sysconfig\n\
        v = sysconfig.get_config_var\n\
        dirs = [v('LIBDIR') or '', os.path.join(v('LIBDIR') or '', v('MULTIARCH') or '')]\n\
        names = [n for n in (v('INSTSONAME'), v('LDLIBRARY')) if n and '.so' in n]\n\
        found = [os.path.join(d, n) for n in names for d in dirs if os.path.isfile(os.path.join(d, n))]\n\
        print((found + names + [''])[0])\n";
    let output = Command::new("python3")
        .args(["-c", SCRIPT])
        .output()
        .map_err(|e| format!("cannot run python3 from PATH: {e}"))?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    let path = stdout.trim();
    if !output.status.success() || path.is_empty() {
        return Err(format!(
            "python3 on PATH reports no shared libpython (built without --enable-shared?){}",
            if output.stderr.is_empty() {
                String::new()
            } else {
                format!(": {}", String::from_utf8_lossy(&output.stderr).trim())
            }
        ));
    }
    Ok(PathBuf::from(path))
}

/// Why `model_identifier` cannot name a library file inside the FMU, if it cannot. FMI asks for a
/// C identifier, but binary FMUs from real tools use `-` and `.` as well
/// (`watertankController-Standalone`, `reversed.fmu`), and only the file name matters for a
/// shared library: letters, digits, `_`, `-` and `.` are accepted, not starting with a dot, so
/// that the name can never leave the platform directory.
pub fn library_file_name_problem(model_identifier: &str) -> Option<String> {
    let safe = !model_identifier.is_empty()
        && !model_identifier.starts_with('.')
        && model_identifier
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.'));
    (!safe).then(|| {
        format!(
            "model identifier `{model_identifier}` cannot name a library file (letters, digits, \
             `_`, `-` and `.`, not starting with a dot)"
        )
    })
}

pub(crate) fn lookup(
    handle: *mut c_void,
    symbol_with_nul: &'static str,
    symbol: &'static str,
    library: &Path,
    origin: &str,
) -> Result<*mut c_void, FmiError> {
    // Clearing first distinguishes "not found" from a stale error of an earlier call.
    // SAFETY: dlerror has no preconditions.
    unsafe { libc::dlerror() };
    // SAFETY: `handle` is a live dlopen handle; `symbol_with_nul` ends in exactly one NUL.
    let address = unsafe { libc::dlsym(handle, symbol_with_nul.as_ptr().cast()) };
    if address.is_null() {
        return Err(FmiError::Symbol {
            library: library.to_path_buf(),
            origin: origin.to_owned(),
            symbol,
            reason: last_dl_error(),
        });
    }
    Ok(address)
}

fn last_dl_error() -> String {
    // SAFETY: dlerror has no preconditions; it returns NULL or a NUL-terminated thread-local string.
    let message = unsafe { libc::dlerror() };
    if message.is_null() {
        return "unknown dynamic-loader error".to_owned();
    }
    // SAFETY: non-NULL results of dlerror are NUL-terminated and valid until the next dl* call.
    unsafe { CStr::from_ptr(message) }
        .to_string_lossy()
        .into_owned()
}

pub(crate) fn static_str(text: *const std::ffi::c_char) -> String {
    if text.is_null() {
        return String::new();
    }
    // SAFETY: both functions return a pointer to a static NUL-terminated string (FMI 2.0 §2.1.4).
    unsafe { CStr::from_ptr(text) }
        .to_string_lossy()
        .into_owned()
}

/// The FMI 3.0 loader, a child of this module so that it shares `open_library` and `lookup`.
#[path = "fmi3/library.rs"]
pub(crate) mod fmi3;

#[cfg(test)]
mod tests {
    #[test]
    fn table_covers_all_co_simulation_symbols() {
        assert_eq!(super::TABLE_SYMBOLS, &fmi2_sys::CO_SIMULATION_SYMBOLS[..]);
    }

    #[test]
    fn python_symbols_are_recognised_in_loader_errors() {
        use super::missing_python_symbol as m;
        assert_eq!(
            m("/tmp/x/binaries/linux64/gain.so: undefined symbol: _Py_NoneStruct"),
            Some("_Py_NoneStruct")
        );
        assert_eq!(
            m("a.so: undefined symbol: PyLong_FromLong, version Python"),
            Some("PyLong_FromLong")
        );
        assert_eq!(m("a.so: undefined symbol: cblas_dgemm"), None);
        assert_eq!(m("a.so: cannot open shared object file"), None);
    }
}
