//! `dlopen` of an FMU binary and its table of the 34 Co-Simulation entry points.

use std::ffi::{CStr, CString, c_void};
use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use fmi2_sys::*;

use crate::archive::ExtractedFmu;
use crate::error::FmiError;

/// Declares the function table once and derives from it both the struct and the resolver, so a
/// field cannot be added without its symbol (and the unit test checks the symbol list).
macro_rules! function_table {
    ($( $field:ident : $ty:ty = $symbol:literal, )*) => {
        /// Every entry point of an FMI 2.0 Co-Simulation library, resolved once at load.
        #[derive(Clone, Copy)]
        #[allow(
            dead_code,
            reason = "all 34 are resolved because a library lacking one is not a valid FMU; \
                      the Model-Exchange-style extras are not wrapped yet"
        )]
        pub(crate) struct Fmi2Functions {
            $( pub(crate) $field: $ty, )*
        }

        /// Symbol names in declaration order (checked against `fmi2_sys::CO_SIMULATION_SYMBOLS`).
        #[cfg(test)]
        const TABLE_SYMBOLS: &[&str] = &[$( $symbol, )*];

        impl Fmi2Functions {
            fn resolve(handle: *mut c_void, library: &Path, origin: &str) -> Result<Self, FmiError> {
                Ok(Self {
                    $( $field: {
                        let address = lookup(handle, concat!($symbol, "\0"), $symbol, library, origin)?;
                        // SAFETY: `address` is the non-NULL address of the exported function
                        // `$symbol`, whose C prototype in fmi2FunctionTypes.h is exactly the
                        // function-pointer type `$ty`; data and function pointers have the same
                        // size and representation on the platforms dlopen supports.
                        unsafe { std::mem::transmute::<*mut c_void, $ty>(address) }
                    }, )*
                })
            }
        }
    };
}

function_table! {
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
    get_fmu_state: fmi2GetFMUstateTYPE = "fmi2GetFMUstate",
    set_fmu_state: fmi2SetFMUstateTYPE = "fmi2SetFMUstate",
    free_fmu_state: fmi2FreeFMUstateTYPE = "fmi2FreeFMUstate",
    serialized_fmu_state_size: fmi2SerializedFMUstateSizeTYPE = "fmi2SerializedFMUstateSize",
    serialize_fmu_state: fmi2SerializeFMUstateTYPE = "fmi2SerializeFMUstate",
    deserialize_fmu_state: fmi2DeSerializeFMUstateTYPE = "fmi2DeSerializeFMUstate",
    get_directional_derivative: fmi2GetDirectionalDerivativeTYPE = "fmi2GetDirectionalDerivative",
    set_real_input_derivatives: fmi2SetRealInputDerivativesTYPE = "fmi2SetRealInputDerivatives",
    get_real_output_derivatives: fmi2GetRealOutputDerivativesTYPE = "fmi2GetRealOutputDerivatives",
    do_step: fmi2DoStepTYPE = "fmi2DoStep",
    cancel_step: fmi2ComponentFnTYPE = "fmi2CancelStep",
    get_status: fmi2GetStatusTYPE = "fmi2GetStatus",
    get_real_status: fmi2GetRealStatusTYPE = "fmi2GetRealStatus",
    get_integer_status: fmi2GetIntegerStatusTYPE = "fmi2GetIntegerStatus",
    get_boolean_status: fmi2GetBooleanStatusTYPE = "fmi2GetBooleanStatus",
    get_string_status: fmi2GetStringStatusTYPE = "fmi2GetStringStatus",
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
    /// Loads the shared library at `path` (`RTLD_NOW | RTLD_LOCAL`) and resolves all 34 symbols.
    pub fn load(path: &Path) -> Result<Self, FmiError> {
        Self::load_with_origin(path, String::new())
    }

    /// Loads `binaries/linux64/<model_identifier>.so` of an unpacked FMU; errors name the `.fmu`.
    pub fn load_from_fmu(fmu: &ExtractedFmu, model_identifier: &str) -> Result<Self, FmiError> {
        let path = fmu.binary_path(model_identifier);
        let origin = format!(" of FMU {}", fmu.fmu_path().display());
        let is_identifier = !model_identifier.is_empty()
            && model_identifier
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_');
        if !is_identifier {
            return Err(FmiError::Load {
                library: path,
                origin,
                reason: format!("model identifier `{model_identifier}` is not a C identifier"),
            });
        }
        if !path.is_file() {
            return Err(FmiError::Load {
                library: path,
                origin,
                reason: format!("the FMU has no binaries/linux64/{model_identifier}.so"),
            });
        }
        Self::load_with_origin(&path, origin)
    }

    fn load_with_origin(path: &Path, origin: String) -> Result<Self, FmiError> {
        let load_error = |reason: String| FmiError::Load {
            library: path.to_path_buf(),
            origin: origin.clone(),
            reason,
        };
        let c_path = CString::new(path.as_os_str().as_bytes())
            .map_err(|_| load_error("path contains a NUL byte".to_owned()))?;
        // SAFETY: `c_path` is a valid NUL-terminated string. Loading runs the library's
        // initialisers; trusting an FMU's code is inherent to importing it.
        let handle = unsafe { libc::dlopen(c_path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        if handle.is_null() {
            return Err(load_error(last_dl_error()));
        }
        match Fmi2Functions::resolve(handle, path, &origin) {
            Ok(functions) => Ok(Self {
                handle,
                functions,
                path: path.to_path_buf(),
                state: Arc::new(AtomicU64::new(0)),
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

    #[inline]
    pub(crate) fn functions(&self) -> &Fmi2Functions {
        &self.functions
    }

    #[inline(always)]
    pub(crate) fn is_fatal(&self) -> bool {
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

fn lookup(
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

fn static_str(text: *const std::ffi::c_char) -> String {
    if text.is_null() {
        return String::new();
    }
    // SAFETY: both functions return a pointer to a static NUL-terminated string (FMI 2.0 §2.1.4).
    unsafe { CStr::from_ptr(text) }
        .to_string_lossy()
        .into_owned()
}

#[cfg(test)]
mod tests {
    #[test]
    fn table_covers_all_co_simulation_symbols() {
        assert_eq!(super::TABLE_SYMBOLS, &fmi2_sys::CO_SIMULATION_SYMBOLS[..]);
    }
}
