//! The host side: one process serves one FMU instance to one master over a stream socket
//! ([`serve_connection`]), and the `serve` listener starts such a process per TCP connection
//! ([`listen`]).
//!
//! The host process is the `orchestrator` binary itself (`orchestrator host`): its standard input
//! is the socket (a Unix socket pair for a local host, the accepted TCP connection for `serve`),
//! so no path or port is shared with anyone else, and its standard output and error stay the
//! master's (or the listener's), where the FMU's own prints go.

use std::collections::HashMap;
use std::io::{self, BufReader, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::os::fd::OwnedFd;
use std::path::PathBuf;
use std::process::Stdio;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fmi2_import::fmi3::{Fmi3FmuState, Fmi3Instance, Fmi3Library, Routes};
use fmi2_import::{
    ExtractLimits, ExtractedFmu, Fmi2Library, FmiError, FmuState, Instance, LogSink, StepOutcome,
    fmi2Status,
};
use model_description::fmi3::{ScalarView, is_fmi3};

use super::wire::{
    self, FmuLocation, FrameReader, FrameWriter, QUIET, Request, WireError, error_kind, kind,
};
use super::{Input, Output, SharedWriter, describe_exit};

/// What a host accepts.
#[derive(Debug, Clone)]
pub struct HostConfig {
    /// The largest frame accepted (an FMU archive travels in one frame).
    pub max_frame: u32,
    /// The token a Hello must carry (`None`: any, including none).
    pub token: Option<Vec<u8>>,
    /// The longest a call may take before the host ends itself (also bounded by the master's
    /// own timeout from its Hello).
    pub call_timeout: Option<Duration>,
    /// The Hello was already checked (by the `serve` listener); the first frame is a request.
    pub greeted: bool,
}

impl Default for HostConfig {
    fn default() -> Self {
        Self {
            max_frame: wire::DEFAULT_MAX_FRAME,
            token: None,
            call_timeout: None,
            greeted: false,
        }
    }
}

/// The FMU's messages, sent to the master as they are logged.
struct WireLog {
    writer: SharedWriter,
}

impl LogSink for WireLog {
    fn log(&self, _instance: &str, status: fmi2Status, category: &str, message: &str) {
        let mut frame = FrameWriter::default();
        frame
            .begin(kind::LOG)
            .u8(status as u8)
            .str(category)
            .str(message);
        frame.end();
        if let Ok(mut stream) = self.writer.lock() {
            // A master that is gone reads nothing; the next reply write ends the host.
            let _ = frame.flush_to(&mut *stream);
        }
    }
}

/// The instance a host serves: FMI 2.0, or FMI 3.0 addressed by its scalar view's value
/// references (the master sends the same requests for both).
#[allow(
    clippy::large_enum_variant,
    reason = "the FMI 2.0 instance stays inline as before; the FMI 3.0 one is boxed"
)]
enum HostInstance {
    V2(Instance),
    V3(Box<Fmi3Instance>),
}

/// A saved state of a [`HostInstance`].
enum HostState {
    V2(FmuState),
    V3(Fmi3FmuState),
}

/// Calls the same method on either kind of instance.
macro_rules! both {
    ($self:ident, $i:ident => $call:expr) => {
        match $self {
            HostInstance::V2($i) => $call,
            HostInstance::V3($i) => $call,
        }
    };
}

fn foreign_state(instance: &HostInstance, function: &'static str) -> FmiError {
    FmiError::Argument {
        instance: instance.name().to_owned(),
        function,
        detail: "the state belongs to an instance of another FMI version".to_owned(),
    }
}

impl HostInstance {
    fn name(&self) -> &str {
        both!(self, i => i.name())
    }
    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Served {
        both!(self, i => i.setup_experiment(tolerance, start, stop))
    }
    fn enter_initialization_mode(&mut self) -> Served {
        both!(self, i => i.enter_initialization_mode())
    }
    fn exit_initialization_mode(&mut self) -> Served {
        both!(self, i => i.exit_initialization_mode())
    }
    fn terminate(&mut self) -> Served {
        both!(self, i => i.terminate())
    }
    fn reset(&mut self) -> Served {
        both!(self, i => i.reset())
    }
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Served {
        both!(self, i => i.get_real(vrs, out))
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Served {
        both!(self, i => i.set_real(vrs, values))
    }
    /// An FMI 3.0 instance refuses, as it does in the master's process: its master never asks
    /// (it cannot interpolate), so a request here is a master's mistake, answered with the same
    /// error an in-process call gives.
    fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Served {
        match self {
            HostInstance::V2(i) => i.set_real_input_derivatives(vrs, orders, values),
            HostInstance::V3(i) => Err(crate::slave::no_input_derivatives(i.name())),
        }
    }
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Served {
        both!(self, i => i.get_integer(vrs, out))
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Served {
        both!(self, i => i.set_integer(vrs, values))
    }
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Served {
        both!(self, i => i.get_boolean(vrs, out))
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Served {
        both!(self, i => i.set_boolean(vrs, values))
    }
    fn get_string(&mut self, vrs: &[u32], out: &mut [String]) -> Served {
        both!(self, i => i.get_string(vrs, out))
    }
    fn set_string<S: AsRef<str>>(&mut self, vrs: &[u32], values: &[S]) -> Served {
        both!(self, i => i.set_string(vrs, values))
    }
    fn do_step(&mut self, t: f64, h: f64, no_set_prior: bool) -> Result<StepOutcome, FmiError> {
        both!(self, i => i.do_step(t, h, no_set_prior))
    }
    fn last_successful_time(&mut self) -> Result<f64, FmiError> {
        both!(self, i => i.last_successful_time())
    }
    fn terminated(&mut self) -> Result<bool, FmiError> {
        both!(self, i => i.terminated())
    }
    fn get_fmu_state(&mut self) -> Result<HostState, FmiError> {
        Ok(match self {
            HostInstance::V2(i) => HostState::V2(i.get_fmu_state()?),
            HostInstance::V3(i) => HostState::V3(i.get_fmu_state()?),
        })
    }
    fn set_fmu_state(&mut self, state: &HostState) -> Served {
        match (&mut *self, state) {
            (HostInstance::V2(i), HostState::V2(s)) => i.set_fmu_state(s),
            (HostInstance::V3(i), HostState::V3(s)) => i.set_fmu_state(s),
            _ => Err(foreign_state(self, "fmi2SetFMUstate")),
        }
    }
    fn free_fmu_state(&mut self, state: HostState) -> Served {
        match (&mut *self, state) {
            (HostInstance::V2(i), HostState::V2(s)) => i.free_fmu_state(s),
            (HostInstance::V3(i), HostState::V3(s)) => i.free_fmu_state(s),
            _ => Err(foreign_state(self, "fmi2FreeFMUstate")),
        }
    }
    fn serialize_fmu_state(&mut self, state: &HostState) -> Result<Vec<u8>, FmiError> {
        match (&mut *self, state) {
            (HostInstance::V2(i), HostState::V2(s)) => i.serialize_fmu_state(s),
            (HostInstance::V3(i), HostState::V3(s)) => i.serialize_fmu_state(s),
            _ => Err(foreign_state(self, "fmi2SerializeFMUstate")),
        }
    }
    fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<HostState, FmiError> {
        Ok(match self {
            HostInstance::V2(i) => HostState::V2(i.deserialize_fmu_state(bytes)?),
            HostInstance::V3(i) => HostState::V3(i.deserialize_fmu_state(bytes)?),
        })
    }
}

/// A loaded FMI 3.0 FMU: its library, routing table and `resourcePath`.
struct Fmi3Loaded {
    library: Arc<Fmi3Library>,
    routes: Arc<Routes>,
    resources_path: String,
}

/// The FMU and its instance in this process.
struct Host {
    writer: SharedWriter,
    out: FrameWriter,
    log: Arc<WireLog>,
    library: Option<Arc<Fmi2Library>>,
    /// The FMU when it is FMI 3.0 (then `library` stays empty).
    fmi3: Option<Fmi3Loaded>,
    /// Keeps an FMU sent as an archive unpacked.
    extracted: Option<ExtractedFmu>,
    /// The unpacked FMU's resources URI (for an FMU sent as an archive).
    resources_uri: String,
    instance: Option<HostInstance>,
    states: HashMap<u64, HostState>,
    next_state: u64,
    prefetch: Vec<(u8, Vec<u32>)>,
    /// The prefetched values of one step, before they join the reply.
    fetched: Vec<u8>,
    vrs: Vec<u32>,
    reals: Vec<f64>,
    integers: Vec<i32>,
    booleans: Vec<bool>,
    strings: Vec<String>,
    /// `start-ms << 8 | request kind` of the call in flight, 0 when idle (the watchdog's view).
    busy: Arc<AtomicU64>,
    call_timeout: Option<Duration>,
}

type Served = Result<(), FmiError>;

fn no_instance(function: &'static str) -> FmiError {
    FmiError::Host {
        instance: String::new(),
        function,
        detail: "no instance: the master must send Load and Instantiate first".to_owned(),
    }
}

impl Host {
    fn instance(&mut self, function: &'static str) -> Result<&mut HostInstance, FmiError> {
        self.instance.as_mut().ok_or_else(|| no_instance(function))
    }

    fn ok(&mut self) -> &mut FrameWriter {
        self.out.begin(kind::OK)
    }

    fn load(
        &mut self,
        model_identifier: &str,
        location: FmuLocation<'_>,
        libpython: &str,
    ) -> Served {
        let failed = |detail: String| FmiError::Host {
            instance: String::new(),
            function: "load",
            detail,
        };
        if self.library.is_some() || self.fmi3.is_some() {
            return Err(failed("an FMU is loaded already".to_owned()));
        }
        // The rule of the in-process loader: a name that stays inside the platform directory.
        if let Some(reason) = fmi2_import::library_file_name_problem(model_identifier) {
            return Err(failed(reason));
        }
        // The unpacked FMU's root, its modelDescription.xml, the FMI 2.0 resources URI to use
        // when the master sends none.
        let (root, xml, uri) = match location {
            FmuLocation::Directory(dir) => {
                let dir = PathBuf::from(dir);
                let xml = std::fs::read_to_string(dir.join("modelDescription.xml"))
                    .map_err(|e| failed(format!("cannot read modelDescription.xml: {e}")))?;
                (dir, xml, String::new())
            }
            FmuLocation::Archive(bytes) => {
                let scratch = tempfile::Builder::new()
                    .prefix("hydroarm-host-")
                    .tempdir()
                    .map_err(|e| failed(format!("cannot create a temporary directory: {e}")))?;
                let archive = scratch.path().join("received.fmu");
                std::fs::write(&archive, bytes)
                    .map_err(|e| failed(format!("cannot store the FMU: {e}")))?;
                let extracted = ExtractedFmu::extract(&archive, &ExtractLimits::default())
                    .map_err(|e| failed(e.to_string()))?;
                let xml = extracted
                    .model_description_xml()
                    .map_err(|e| failed(e.to_string()))?;
                let root = extracted.dir().to_path_buf();
                let uri = extracted.resources_uri();
                self.extracted = Some(extracted);
                drop(scratch);
                (root, xml, uri)
            }
        };
        let binary_in = |platform: &str| {
            root.join("binaries")
                .join(platform)
                .join(format!("{model_identifier}.so"))
        };
        if is_fmi3(&xml) {
            let view = ScalarView::from_xml_checked(&xml)
                .map_err(|e| failed(format!("modelDescription.xml {e}")))?;
            let routes = crate::fmu::routes_of(&view, &root).map_err(|e| failed(e.to_string()))?;
            let libpython = (!libpython.is_empty()).then(|| PathBuf::from(libpython));
            let library =
                Fmi3Library::load_with_libpython(&binary_in("x86_64-linux"), libpython.as_deref())?;
            let version = library.version();
            if !version.starts_with("3.") {
                return Err(failed(format!(
                    "fmi3GetVersion() returned \"{version}\", expected \"3.0\""
                )));
            }
            self.fmi3 = Some(Fmi3Loaded {
                library: Arc::new(library),
                routes: Arc::new(routes),
                resources_path: format!("{}/", root.join("resources").display()),
            });
            self.ok();
            return Ok(());
        }
        let binary = binary_in("linux64");
        let libpython = (!libpython.is_empty()).then(|| PathBuf::from(libpython));
        let library = Fmi2Library::load_with_libpython(&binary, libpython.as_deref())?;
        let version = library.version();
        if !version.starts_with("2.") {
            return Err(failed(format!(
                "fmi2GetVersion() returned \"{version}\", expected \"2.0\""
            )));
        }
        self.library = Some(Arc::new(library));
        self.resources_uri = uri;
        self.ok();
        Ok(())
    }

    fn serve(&mut self, request: Request<'_>) -> Served {
        match request {
            Request::Hello { .. } => Err(FmiError::Host {
                instance: String::new(),
                function: "hello",
                detail: "a second Hello".to_owned(),
            }),
            Request::Load {
                model_identifier,
                location,
                libpython,
            } => self.load(model_identifier, location, libpython),
            Request::Instantiate {
                name,
                guid,
                resource_uri,
                visible,
                logging_on,
            } => {
                if self.library.is_none() && self.fmi3.is_none() {
                    return Err(no_instance("fmi2Instantiate"));
                }
                if self.instance.is_some() {
                    return Err(FmiError::Host {
                        instance: name.to_owned(),
                        function: "fmi2Instantiate",
                        detail: "this host serves one instance and has it already".to_owned(),
                    });
                }
                let uri = if resource_uri.is_empty() {
                    self.resources_uri.clone()
                } else {
                    resource_uri.to_owned()
                };
                let log: Arc<dyn LogSink> = self.log.clone();
                self.instance = Some(match (&self.library, &self.fmi3) {
                    (_, Some(fmi3)) => HostInstance::V3(Box::new(Fmi3Instance::instantiate(
                        Arc::clone(&fmi3.library),
                        name,
                        guid,
                        &fmi3.resources_path,
                        visible,
                        logging_on,
                        log,
                        Arc::clone(&fmi3.routes),
                    )?)),
                    (Some(library), None) => HostInstance::V2(Instance::instantiate(
                        Arc::clone(library),
                        name,
                        guid,
                        &uri,
                        visible,
                        logging_on,
                        log,
                    )?),
                    (None, None) => return Err(no_instance("fmi2Instantiate")),
                });
                self.ok();
                Ok(())
            }
            Request::SetupExperiment {
                tolerance,
                start,
                stop,
            } => {
                self.instance("fmi2SetupExperiment")?
                    .setup_experiment(tolerance, start, stop)?;
                self.ok();
                Ok(())
            }
            Request::EnterInitialization => {
                self.instance("fmi2EnterInitializationMode")?
                    .enter_initialization_mode()?;
                self.ok();
                Ok(())
            }
            Request::ExitInitialization => {
                self.instance("fmi2ExitInitializationMode")?
                    .exit_initialization_mode()?;
                self.ok();
                Ok(())
            }
            Request::Terminate => {
                self.instance("fmi2Terminate")?.terminate()?;
                self.ok();
                Ok(())
            }
            Request::Reset => {
                self.instance("fmi2Reset")?.reset()?;
                self.ok();
                Ok(())
            }
            Request::DoStep { t, h, no_set_prior } => self.do_step(t, h, no_set_prior),
            Request::Get(what, refs) => {
                self.vrs.resize(refs.len(), 0);
                refs.copy_to(&mut self.vrs);
                self.get(what)
            }
            Request::SetReal(refs, values) => {
                self.vrs.resize(refs.len(), 0);
                refs.copy_to(&mut self.vrs);
                self.reals.resize(refs.len(), 0.0);
                values.copy_to(&mut self.reals);
                let instance = self
                    .instance
                    .as_mut()
                    .ok_or_else(|| no_instance("fmi2SetReal"))?;
                instance.set_real(&self.vrs, &self.reals)?;
                self.ok();
                Ok(())
            }
            Request::SetRealInputDerivatives(refs, orders, values) => {
                self.vrs.resize(refs.len(), 0);
                refs.copy_to(&mut self.vrs);
                self.integers.resize(refs.len(), 0);
                orders.copy_to(&mut self.integers);
                self.reals.resize(refs.len(), 0.0);
                values.copy_to(&mut self.reals);
                let instance = self
                    .instance
                    .as_mut()
                    .ok_or_else(|| no_instance("fmi2SetRealInputDerivatives"))?;
                instance.set_real_input_derivatives(&self.vrs, &self.integers, &self.reals)?;
                self.ok();
                Ok(())
            }
            Request::SetInteger(refs, values) => {
                self.vrs.resize(refs.len(), 0);
                refs.copy_to(&mut self.vrs);
                self.integers.resize(refs.len(), 0);
                values.copy_to(&mut self.integers);
                let instance = self
                    .instance
                    .as_mut()
                    .ok_or_else(|| no_instance("fmi2SetInteger"))?;
                instance.set_integer(&self.vrs, &self.integers)?;
                self.ok();
                Ok(())
            }
            Request::SetBoolean(refs, values) => {
                self.vrs.resize(refs.len(), 0);
                refs.copy_to(&mut self.vrs);
                self.booleans.clear();
                self.booleans.extend(values.iter().map(|b| *b == 1));
                let instance = self
                    .instance
                    .as_mut()
                    .ok_or_else(|| no_instance("fmi2SetBoolean"))?;
                instance.set_boolean(&self.vrs, &self.booleans)?;
                self.ok();
                Ok(())
            }
            Request::SetString(refs, values) => {
                self.vrs.resize(refs.len(), 0);
                refs.copy_to(&mut self.vrs);
                let instance = self
                    .instance
                    .as_mut()
                    .ok_or_else(|| no_instance("fmi2SetString"))?;
                instance.set_string(&self.vrs, &values)?;
                self.ok();
                Ok(())
            }
            Request::GetState => {
                let state = self.instance("fmi2GetFMUstate")?.get_fmu_state()?;
                self.next_state += 1;
                let id = self.next_state;
                self.states.insert(id, state);
                self.ok().u64(id);
                Ok(())
            }
            Request::SetState(id) => {
                let state = self.state(id, "fmi2SetFMUstate")?;
                let instance = self
                    .instance
                    .as_mut()
                    .ok_or_else(|| no_instance("fmi2SetFMUstate"))?;
                let result = instance.set_fmu_state(&state);
                self.states.insert(id, state);
                result?;
                self.ok();
                Ok(())
            }
            Request::FreeState(id) => {
                let state = self.state(id, "fmi2FreeFMUstate")?;
                self.instance("fmi2FreeFMUstate")?.free_fmu_state(state)?;
                self.ok();
                Ok(())
            }
            Request::SerializeState(id) => {
                let state = self.state(id, "fmi2SerializeFMUstate")?;
                let instance = self
                    .instance
                    .as_mut()
                    .ok_or_else(|| no_instance("fmi2SerializeFMUstate"))?;
                let result = instance.serialize_fmu_state(&state);
                self.states.insert(id, state);
                let bytes = result?;
                self.ok().bytes(&bytes);
                Ok(())
            }
            Request::DeserializeState(bytes) => {
                let state = self
                    .instance("fmi2DeSerializeFMUstate")?
                    .deserialize_fmu_state(bytes)?;
                self.next_state += 1;
                let id = self.next_state;
                self.states.insert(id, state);
                self.ok().u64(id);
                Ok(())
            }
            Request::LastSuccessfulTime => {
                let t = self.instance("fmi2GetRealStatus")?.last_successful_time()?;
                self.ok().f64(t);
                Ok(())
            }
            Request::Terminated => {
                let terminated = self.instance("fmi2GetBooleanStatus")?.terminated()?;
                self.ok().bool(terminated);
                Ok(())
            }
            // Handled by the loop (it ends the host).
            Request::Goodbye => Ok(()),
            Request::Prefetch(lists) => {
                self.prefetch = lists
                    .iter()
                    .map(|(get, refs)| (*get, refs.iter().collect::<Vec<u32>>()))
                    .collect();
                self.ok();
                Ok(())
            }
        }
    }

    fn state(&mut self, id: u64, function: &'static str) -> Result<HostState, FmiError> {
        self.states.remove(&id).ok_or_else(|| FmiError::Argument {
            instance: self
                .instance
                .as_ref()
                .map(|i| i.name().to_owned())
                .unwrap_or_default(),
            function,
            detail: format!("no saved state {id} in this host"),
        })
    }

    fn get(&mut self, what: u8) -> Served {
        let n = self.vrs.len();
        let instance = self
            .instance
            .as_mut()
            .ok_or_else(|| no_instance("fmi2Get"))?;
        match what {
            kind::GET_REAL => {
                self.reals.resize(n, 0.0);
                instance.get_real(&self.vrs, &mut self.reals)?;
                self.out.begin(kind::OK).reals(&self.reals);
            }
            kind::GET_INTEGER => {
                self.integers.resize(n, 0);
                instance.get_integer(&self.vrs, &mut self.integers)?;
                self.out.begin(kind::OK).integers(&self.integers);
            }
            kind::GET_BOOLEAN => {
                self.booleans.resize(n, false);
                instance.get_boolean(&self.vrs, &mut self.booleans)?;
                let out = self.out.begin(kind::OK).u32(n as u32);
                for b in &self.booleans {
                    out.bool(*b);
                }
            }
            _ => {
                self.strings.resize(n, String::new());
                instance.get_string(&self.vrs, &mut self.strings)?;
                let out = self.out.begin(kind::OK).u32(n as u32);
                for s in &self.strings {
                    out.str(s);
                }
            }
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, no_set_prior: bool) -> Served {
        let instance = self
            .instance
            .as_mut()
            .ok_or_else(|| no_instance("fmi2DoStep"))?;
        let outcome = instance.do_step(t, h, no_set_prior)?;
        let out = self.out.begin(kind::OK);
        match outcome {
            StepOutcome::Ok => {
                out.u8(0);
            }
            StepOutcome::Discard {
                last_successful_time,
                terminated,
            } => {
                out.u8(1).opt_f64(last_successful_time).bool(terminated);
            }
        }
        // The outputs the master reads after every step, read now so that they travel with
        // this reply. A failure here is not the step's: the master then asks itself and gets
        // the error from that call.
        let fetched =
            outcome == StepOutcome::Ok && !self.prefetch.is_empty() && self.fetch_outputs().is_ok();
        self.out.bool(fetched);
        if fetched {
            self.out.raw(&self.fetched);
        }
        Ok(())
    }

    /// Reads every prefetch list into `fetched`, as raw little-endian values.
    fn fetch_outputs(&mut self) -> Served {
        let instance = self
            .instance
            .as_mut()
            .ok_or_else(|| no_instance("fmi2DoStep"))?;
        self.fetched.clear();
        for (get, list) in &self.prefetch {
            match *get {
                kind::GET_REAL => {
                    self.reals.resize(list.len(), 0.0);
                    instance.get_real(list, &mut self.reals)?;
                    for v in &self.reals {
                        self.fetched.extend_from_slice(&v.to_bits().to_le_bytes());
                    }
                }
                kind::GET_INTEGER => {
                    self.integers.resize(list.len(), 0);
                    instance.get_integer(list, &mut self.integers)?;
                    for v in &self.integers {
                        self.fetched.extend_from_slice(&v.to_le_bytes());
                    }
                }
                _ => {
                    self.booleans.resize(list.len(), false);
                    instance.get_boolean(list, &mut self.booleans)?;
                    self.fetched
                        .extend(self.booleans.iter().map(|b| u8::from(*b)));
                }
            }
        }
        Ok(())
    }

    fn fail(&mut self, error: &FmiError) {
        let (code, function, status, message, text) = encode_error(error);
        self.out
            .begin(kind::FAILURE)
            .u8(code)
            .str(function)
            .u8(status)
            .opt_str(message)
            .str(&text);
        self.out.end();
    }

    fn send(&mut self) -> io::Result<()> {
        let mut stream = self
            .writer
            .lock()
            .map_err(|_| io::Error::other("the reply stream's lock is poisoned"))?;
        self.out.flush_to(&mut *stream)
    }
}

/// An [`FmiError`] as its wire fields.
fn encode_error(error: &FmiError) -> (u8, &str, u8, Option<&str>, String) {
    match error {
        FmiError::Status {
            function,
            status,
            message,
            ..
        } => (
            error_kind::STATUS,
            function,
            *status as u8,
            message.as_deref(),
            error.to_string(),
        ),
        FmiError::Instantiate { message, .. } => (
            error_kind::INSTANTIATE,
            "fmi2Instantiate",
            0,
            message.as_deref(),
            error.to_string(),
        ),
        FmiError::Argument {
            function, detail, ..
        } => (error_kind::ARGUMENT, function, 0, None, detail.clone()),
        FmiError::BadResult {
            function, detail, ..
        } => (error_kind::BAD_RESULT, function, 0, None, detail.clone()),
        // The library's path travels as the message, the reason as the text, so that the
        // master rebuilds the error it would have had loading the library itself.
        FmiError::Load {
            library, reason, ..
        } => (
            error_kind::LOAD,
            "load",
            0,
            library.to_str(),
            reason.clone(),
        ),
        FmiError::Symbol {
            library,
            symbol,
            reason,
            ..
        } => (
            error_kind::LOAD,
            "load",
            0,
            library.to_str(),
            format!("does not export `{symbol}`: {reason}"),
        ),
        FmiError::Host {
            function, detail, ..
        } => (error_kind::OTHER, function, 0, None, detail.clone()),
    }
}

/// Ends this process at once when a call has been running longer than the timeout, or when the
/// master that started it is gone (this process was re-parented): a hung FMU must not outlive
/// the run it belongs to.
fn start_watchdog(busy: Arc<AtomicU64>, epoch: Instant, timeout: Option<Duration>) {
    let parent = std::os::unix::process::parent_id();
    let spawned = std::thread::Builder::new()
        .name("host-watchdog".to_owned())
        .spawn(move || {
            loop {
                std::thread::sleep(Duration::from_millis(50));
                if std::os::unix::process::parent_id() != parent {
                    crate::error::note(format_args!(
                        "hydroarm host: the process that started this host is gone; ending"
                    ));
                    fmi2_import::exit_immediately(3);
                }
                let word = busy.load(Ordering::Relaxed);
                let Some(limit) = timeout else { continue };
                if word == 0 {
                    continue;
                }
                let started = Duration::from_millis(word >> 8);
                // One second of grace: the master's own timeout acts first and reports.
                if epoch.elapsed().saturating_sub(started) > limit + Duration::from_secs(1) {
                    crate::error::note(format_args!(
                        "hydroarm host: request {} has not returned after {:.1} s; ending the host",
                        word & 0xff,
                        (epoch.elapsed() - started).as_secs_f64()
                    ));
                    fmi2_import::exit_immediately(3);
                }
            }
        });
    if let Err(error) = spawned {
        crate::error::note(format_args!(
            "hydroarm host: no watchdog thread ({error}); hung calls are not ended"
        ));
    }
}

/// Serves one master on the link until it closes the connection or says goodbye: the host's
/// whole life.
/// Errors are the connection's (a malformed frame, a bad Hello, a broken stream); an FMU's
/// failures are sent to the master and do not end the loop.
pub fn serve_connection(
    input: Input,
    output: Output,
    config: &HostConfig,
) -> Result<(), WireError> {
    let writer: SharedWriter = Arc::new(Mutex::new(output));
    let mut input = BufReader::with_capacity(1 << 16, input);
    let mut reader = FrameReader::new(config.max_frame);
    let epoch = Instant::now();
    let busy = Arc::new(AtomicU64::new(0));
    let mut host = Host {
        log: Arc::new(WireLog {
            writer: Arc::clone(&writer),
        }),
        writer,
        out: FrameWriter::default(),
        library: None,
        fmi3: None,
        extracted: None,
        resources_uri: String::new(),
        instance: None,
        states: HashMap::new(),
        next_state: 0,
        prefetch: Vec::new(),
        fetched: Vec::new(),
        vrs: Vec::new(),
        reals: Vec::new(),
        integers: Vec::new(),
        booleans: Vec::new(),
        strings: Vec::new(),
        busy: Arc::clone(&busy),

        call_timeout: config.call_timeout,
    };
    if !config.greeted {
        let Some((kind, payload)) = reader.read(&mut input)? else {
            return Ok(());
        };
        match check_hello(kind, payload, config, &[]) {
            Ok(timeout) => {
                host.call_timeout = shorter(host.call_timeout, timeout);
                host.out.begin(kind::OK).u16(wire::VERSION);
                host.out.end();
                host.send()?;
            }
            Err(refusal) => {
                host.fail(&FmiError::Host {
                    instance: String::new(),
                    function: "hello",
                    detail: refusal.clone(),
                });
                host.send()?;
                return Err(WireError::Malformed(refusal));
            }
        }
    }
    start_watchdog(Arc::clone(&busy), epoch, host.call_timeout);
    // After a staged (quiet) request failed: skip to the next request that wants a reply; the
    // failure already answered it.
    let mut skipping = false;
    while let Some((kind, payload)) = reader.read(&mut input)? {
        if kind & !QUIET == wire::kind::GOODBYE {
            break;
        }
        let quiet = kind & QUIET != 0;
        if skipping {
            skipping = quiet;
            continue;
        }
        let request = match wire::decode_request(kind, payload) {
            Ok(request) => request,
            Err(error) => {
                host.fail(&FmiError::Host {
                    instance: String::new(),
                    function: "an FMI function",
                    detail: format!("the host refused a frame: {error}"),
                });
                host.send()?;
                return Err(error);
            }
        };
        host.busy.store(
            ((epoch.elapsed().as_millis() as u64) << 8) | u64::from(kind & !QUIET),
            Ordering::Relaxed,
        );
        let served = host.serve(request);
        host.busy.store(0, Ordering::Relaxed);
        match served {
            Ok(()) if quiet => host.out.abandon(),
            Ok(()) => host.out.end(),
            Err(error) => {
                host.out.abandon();
                host.fail(&error);
                skipping = quiet;
            }
        }
        if !host.out.is_empty() {
            host.send()?;
        }
    }
    Ok(())
}

fn shorter(a: Option<Duration>, b: Option<Duration>) -> Option<Duration> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, None) => a,
        (None, b) => b,
    }
}

/// Checks the first frame; the master's call timeout on success, the reason on refusal.
/// `nonce`: the challenge a listener sent, which the token's proof is over (empty for a local
/// host, which has no token).
fn check_hello(
    kind: u8,
    payload: &[u8],
    config: &HostConfig,
    nonce: &[u8],
) -> Result<Option<Duration>, String> {
    if kind != wire::kind::HELLO {
        return Err(format!("the first frame must be a Hello, not kind {kind}"));
    }
    match wire::decode_request(kind, payload) {
        Ok(Request::Hello {
            version,
            token,
            call_timeout_ms,
        }) => {
            if version != wire::VERSION {
                return Err(format!(
                    "protocol version {version} is not this host's version {}",
                    wire::VERSION
                ));
            }
            if let Some(expected) = &config.token
                && !wire::proves_token(expected, nonce, token)
            {
                return Err("wrong or missing token (give the listener's token with \
                            --token-file or HYDROARM_TOKEN)"
                    .to_owned());
            }
            Ok((call_timeout_ms > 0).then(|| Duration::from_millis(call_timeout_ms)))
        }
        Ok(_) => Err("the first frame must be a Hello".to_owned()),
        Err(error) => Err(error.to_string()),
    }
}

/// What `orchestrator serve` is told.
#[derive(Debug, Clone)]
pub struct ListenConfig {
    /// The address to bind.
    pub address: SocketAddr,
    /// Forwarded to each host.
    pub host: HostConfig,
    /// The host command (`orchestrator`, or what the embedding runs: see
    /// [`HostCommand`](super::HostCommand)).
    pub program: super::HostCommand,
    /// Serve this many connections, then return (`None`: forever). For tests.
    pub connections: Option<usize>,
    /// Stops the listener: its hosts are killed and their directories removed, then
    /// [`listen`] returns [`Listened::Interrupted`] (the CLI connects it to SIGINT, SIGTERM and
    /// SIGHUP, so that a stopped `serve` leaves nothing behind).
    pub interrupt: crate::interrupt::Interrupt,
}

/// How [`listen`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Listened {
    /// It served its [`ListenConfig::connections`].
    Served,
    /// The interrupt stopped it, with this signal number (or
    /// [`Interrupt::REQUESTED`](crate::interrupt::Interrupt::REQUESTED)).
    Interrupted(i32),
}

/// Refuses a non-loopback address without a token: anyone who can reach the port could run
/// code in this process's name otherwise.
pub fn check_listen(config: &ListenConfig) -> Result<(), String> {
    if !config.address.ip().is_loopback() && config.host.token.is_none() {
        return Err(format!(
            "refusing to listen on {} without a token: a non-loopback address needs \
             --token-file FILE (or HYDROARM_TOKEN), which every master must present",
            config.address
        ));
    }
    Ok(())
}

/// Accepts masters on `listener`, one host process per connection. Each connection's Hello is
/// checked here; a good one hands the socket to a new `orchestrator host` process, and when that
/// process ends, the master is told how (so that a crash is reported with its signal) and the
/// connection is closed. A master that disconnects ends only its own host.
pub fn listen(listener: TcpListener, config: &ListenConfig) -> io::Result<Listened> {
    // Polled, so that the interrupt is seen between connections as well as during them.
    listener.set_nonblocking(true)?;
    let mut served = 0;
    let mut workers: Vec<std::thread::JoinHandle<()>> = Vec::new();
    while config.interrupt.requested().is_none() {
        workers.retain(|w| !w.is_finished());
        let stream = match listener.accept() {
            Ok((stream, _)) => stream,
            Err(error) if error.kind() == io::ErrorKind::WouldBlock => {
                std::thread::sleep(POLL);
                continue;
            }
            Err(error) => {
                crate::error::note(format_args!("serve: accept failed: {error}"));
                continue;
            }
        };
        stream.set_nonblocking(false)?;
        let peer = stream
            .peer_addr()
            .map(|a| a.to_string())
            .unwrap_or_else(|_| "?".to_owned());
        let connection = config.clone();
        workers.push(std::thread::spawn(move || {
            if let Err(error) = hand_over(stream, &connection) {
                crate::error::note(format_args!("serve: connection from {peer}: {error}"));
            }
        }));
        served += 1;
        if config.connections.is_some_and(|n| served >= n) {
            // Closed before the last connection is served: a later master is refused at once
            // rather than queued by the kernel and left waiting for a Hello nobody answers.
            drop(listener);
            break;
        }
    }
    // Every connection ends its host first (killing it if the interrupt came) and removes its
    // directory; tests wait for their connections to be served completely.
    for worker in workers {
        let _ = worker.join();
    }
    Ok(match config.interrupt.requested() {
        Some(signal) => Listened::Interrupted(signal),
        None => Listened::Served,
    })
}

/// How often the listener and each connection look at the interrupt (and a connection at its
/// host).
const POLL: Duration = Duration::from_millis(20);

fn hand_over(stream: TcpStream, config: &ListenConfig) -> io::Result<()> {
    stream.set_nodelay(true)?;
    // A master that connects and says nothing must not hold a thread forever.
    stream.set_read_timeout(Some(Duration::from_secs(10)))?;
    let mut reply = FrameWriter::default();
    let mut reader = FrameReader::new(4096);
    let mut input = stream.try_clone()?;
    // The challenge first: the master proves the token on this nonce instead of sending it.
    let mut nonce = [0u8; wire::NONCE_LEN];
    let mut filled = 0;
    while filled < nonce.len() {
        filled +=
            rustix::rand::getrandom(&mut nonce[filled..], rustix::rand::GetRandomFlags::empty())
                .map_err(io::Error::from)?;
    }
    reply.begin(kind::CHALLENGE).bytes(&nonce);
    reply.end();
    reply.flush_to(&mut (&stream))?;
    let greeting = match reader.read(&mut input) {
        Ok(Some((kind, payload))) => check_hello(kind, payload, &config.host, &nonce),
        Ok(None) => return Ok(()),
        Err(error) => Err(error.to_string()),
    };
    let mut output = stream.try_clone()?;
    let timeout = match greeting {
        Ok(timeout) => timeout,
        Err(refusal) => {
            reply
                .begin(kind::FAILURE)
                .u8(error_kind::OTHER)
                .str("hello")
                .u8(0)
                .opt_str(None)
                .str(&refusal);
            reply.end();
            reply.flush_to(&mut output)?;
            // Read what the stray client sent before closing: closing a socket with unread
            // input resets the connection, and the client would lose the refusal.
            stream.shutdown(std::net::Shutdown::Write).ok();
            stream.set_read_timeout(Some(Duration::from_millis(500)))?;
            let _ = io::copy(&mut (&stream).take(1 << 20), &mut io::sink());
            return Err(io::Error::other(format!("refused: {refusal}")));
        }
    };
    stream.set_read_timeout(None)?;
    reply.begin(kind::OK).u16(wire::VERSION);
    reply.end();
    reply.flush_to(&mut output)?;
    let socket: OwnedFd = stream.try_clone()?.into();
    let mut command = config.program.command();
    command
        .arg("host")
        .arg("--transport")
        .arg("tcp")
        .arg("--greeted")
        .arg("--max-message")
        .arg(config.host.max_frame.max(wire::MIN_MAX_FRAME).to_string());
    if let Some(limit) = shorter(config.host.call_timeout, timeout) {
        command
            .arg("--call-timeout")
            .arg(limit.as_secs_f64().to_string());
    }
    // The host unpacks the FMU it is sent under a directory of this connection's own, removed
    // when the host has ended however it ended: a host that crashes, is killed on a call
    // timeout or loses its master cannot remove what it unpacked, and a long-lived `serve`
    // would pile those up.
    let scratch = tempfile::Builder::new()
        .prefix("hydroarm-serve-")
        .tempdir()?;
    command.env("TMPDIR", scratch.path());
    let mut child = command.stdin(Stdio::from(socket)).spawn()?;
    let (status, stopped) = loop {
        if let Some(status) = child.try_wait()? {
            break (status, None);
        }
        if let Some(signal) = config.interrupt.requested() {
            // The listener is stopping: the master sees its host end, and why (not as a
            // crash: the kill is the listener's).
            let _ = child.kill();
            break (child.wait()?, Some(signal));
        }
        std::thread::sleep(POLL);
    };
    drop(scratch);
    let how = match stopped {
        Some(signal) => format!(
            "was ended by its `serve` listener, which was stopped by {}",
            crate::interrupt::Interrupt::signal_name(signal)
        ),
        None => describe_exit(status),
    };
    if !status.success() {
        crate::error::note(format_args!("serve: host process {} {how}", child.id()));
    }
    reply
        .begin(kind::ENDED)
        .str(&format!("(pid {}) {how}", child.id()));
    reply.end();
    // A master that left reads nothing; there is nobody else to tell.
    let _ = reply.flush_to(&mut output);
    let _ = output.flush();
    stream.shutdown(std::net::Shutdown::Both).ok();
    Ok(())
}
