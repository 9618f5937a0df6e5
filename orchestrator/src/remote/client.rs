//! The master's side: [`HostedInstance`] offers an in-process [`Instance`]'s calls and makes
//! them in a host process.
//!
//! Two things keep a step to one round trip. Input values (and input derivatives) set on the
//! stepping path are *staged* ([`HostedInstance::stage_real`] and friends): they are sent as
//! quiet requests in front of the next request that needs an answer (its failure, if any, is
//! that request's answer, naming the set function). And the Real outputs read right after each
//! `fmi2DoStep` are learned from the first steps: the host reads them after every later step
//! and sends them with the step's reply, so the master's reads are served from that copy until
//! the next set, step or other call. Values are the FMU's own, bit for bit.
//!
//! [`Instance`]: fmi2_import::Instance

use std::io::{self, BufReader};
use std::net::{TcpStream, ToSocketAddrs};
use std::os::fd::OwnedFd;
use std::os::unix::net::UnixStream;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use fmi2_import::{FmiError, LogSink, StepOutcome, fmi2Status};

use super::wire::{
    self, Cursor, FrameReader, FrameWriter, MAX_PREFETCH_LISTS, QUIET, RemoteError, Reply,
    error_kind, kind,
};
use super::{
    HostOptions, Input, LocalLink, Output, Placement, Stream, describe_exit, function_name,
    host_program,
};

/// How long a host may take to end after its socket is closed before it is killed.
const GRACE: Duration = Duration::from_secs(2);
/// The most Real values the host is asked to send with each step's reply.
const MAX_PREFETCH_VALUES: usize = 4096;

/// The host process behind a local placement, or the address of a remote one.
#[derive(Debug)]
enum Peer {
    Local(Child),
    Remote(String),
}

/// A way to end, from another thread, a call that a hosted component does not return from: kill
/// its local host (through a pidfd, which names that process and no later one with its pid) or
/// shut a remote one's socket down. The blocked read then ends and reports the host lost.
#[derive(Debug)]
pub(crate) enum Canceller {
    /// The local host process.
    Process(std::os::fd::OwnedFd),
    /// The socket to a remote host.
    Socket(Stream),
}

impl Canceller {
    /// Ends the host's current call (the host is gone or cut off afterwards).
    pub(crate) fn cancel(&self) {
        // Already ended is as good.
        match self {
            Self::Process(pidfd) => {
                let _ = rustix::process::pidfd_send_signal(pidfd, rustix::process::Signal::KILL);
            }
            Self::Socket(stream) => stream.shutdown(),
        }
    }
}

/// The connection: socket, buffers, the host process.
struct Connection {
    input: BufReader<Input>,
    output: Output,
    reader: FrameReader,
    out: FrameWriter,
    peer: Peer,
    name: String,
    log: Arc<dyn LogSink>,
    timeout: Option<Duration>,
    /// Once the host is gone: why, for every later call.
    lost: Option<String>,
    /// A step request was sent and its reply not read yet.
    step_pending: bool,
}

impl std::fmt::Debug for Connection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Connection")
            .field("peer", &self.peer)
            .field("name", &self.name)
            .field("lost", &self.lost)
            .finish_non_exhaustive()
    }
}

impl Connection {
    fn host_error(&self, function: &'static str, detail: String) -> FmiError {
        FmiError::Host {
            instance: self.name.clone(),
            function,
            detail,
        }
    }

    fn describe_peer(&self) -> String {
        match &self.peer {
            Peer::Local(child) => format!("its host process (pid {})", child.id()),
            Peer::Remote(address) => format!("its remote host at {address}"),
        }
    }

    /// The host is gone or unusable: find out how (a local process is reaped), remember it.
    #[cold]
    fn lose(&mut self, function: &'static str, cause: String, kill: bool) -> FmiError {
        self.output.shutdown();
        let who = self.describe_peer();
        let how = match &mut self.peer {
            Peer::Local(child) => {
                if kill {
                    // Already ended is as good.
                    let _ = child.kill();
                }
                match wait_for(child, GRACE) {
                    Some(status) => describe_exit(status),
                    None => {
                        let _ = child.kill();
                        match child.wait() {
                            Ok(status) => format!("did not end and {}", describe_exit(status)),
                            Err(e) => format!("could not be reaped ({e})"),
                        }
                    }
                }
            }
            Peer::Remote(_) => String::new(),
        };
        let detail = if how.is_empty() {
            format!("{who}: {cause}")
        } else {
            format!("{who} {how} ({cause})")
        };
        self.lost = Some(detail.clone());
        self.host_error(function, detail)
    }

    /// Sends what is staged plus the request in `out` and returns the reply's payload; logs
    /// that precede the reply go to the sink.
    fn call(&mut self, function: &'static str) -> Result<(), FmiError> {
        self.send(function)?;
        self.receive(function)
    }

    /// Sends what is staged plus the request in `out`. A step whose reply was not read yet
    /// (the caller stopped between [`HostedInstance::begin_step`] and its end, after an error
    /// elsewhere) is read first, so that replies never pair with the wrong request.
    fn send(&mut self, function: &'static str) -> Result<(), FmiError> {
        if self.step_pending {
            self.step_pending = false;
            // Its outcome no longer matters: the run already ends with another error.
            let _ = self.receive("fmi2DoStep");
        }
        if let Some(lost) = &self.lost {
            self.out.flush_to(&mut io::sink()).ok();
            return Err(self.host_error(function, lost.clone()));
        }
        if let Err(error) = self.out.flush_to(&mut self.output) {
            return Err(self.lose(function, format!("sending failed: {error}"), false));
        }
        Ok(())
    }

    /// Reads the reply to the request sent last (logs before it go to the sink).
    fn receive(&mut self, function: &'static str) -> Result<(), FmiError> {
        if let Some(lost) = &self.lost {
            return Err(self.host_error(function, lost.clone()));
        }
        let started = Instant::now();
        loop {
            let frame = match self.reader.read(&mut self.input) {
                Ok(Some(frame)) => frame,
                Ok(None) => {
                    return Err(self.lose(function, "the connection closed".to_owned(), false));
                }
                Err(wire::WireError::Io(error))
                    if matches!(
                        error.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                    ) =>
                {
                    let cause = self.timed_out(function, started);
                    return Err(self.lose(function, cause, true));
                }
                Err(error) => {
                    return Err(self.lose(
                        function,
                        format!("reading its reply failed: {error}"),
                        false,
                    ));
                }
            };
            let (frame_kind, payload) = frame;
            // Decoding borrows the reader's buffer; copy the little a log or failure needs.
            match wire::decode_reply(frame_kind, payload) {
                Ok(Reply::Ok(_)) => break,
                Ok(Reply::Log {
                    status,
                    category,
                    message,
                }) => {
                    self.log.log(
                        &self.name,
                        fmi2Status::from_raw(i32::from(status)),
                        category,
                        message,
                    );
                }
                Ok(Reply::Failure(remote)) => {
                    let error = rebuild(&self.name, &remote);
                    return Err(error);
                }
                Ok(Reply::Ended(how)) => {
                    let cause = format!("the host process {how}");
                    return Err(self.lose(function, cause, false));
                }
                Ok(Reply::Challenge(_)) => {
                    let cause = "its reply broke the protocol: a challenge out of turn".to_owned();
                    return Err(self.lose(function, cause, true));
                }
                Err(error) => {
                    let cause = format!("its reply broke the protocol: {error}");
                    return Err(self.lose(function, cause, true));
                }
            }
        }
        // The loop broke on an OK frame, which stays in the reader's buffer for the caller
        // (`self.reader.last_payload()`).
        Ok(())
    }

    /// Reads a listener's first frame, its challenge: the nonce to prove the token with.
    fn challenge(&mut self) -> Result<Vec<u8>, FmiError> {
        const FUNCTION: &str = "hello";
        let started = Instant::now();
        let cause = match self.reader.read(&mut self.input) {
            Ok(Some((kind, payload))) => match wire::decode_reply(kind, payload) {
                Ok(Reply::Challenge(nonce)) => return Ok(nonce.to_vec()),
                Ok(Reply::Failure(remote)) => return Err(rebuild(&self.name, &remote)),
                Ok(_) => "the listener did not open with a challenge (is it a host of protocol \
                          3 or later?)"
                    .to_owned(),
                Err(error) => format!("its first frame broke the protocol: {error}"),
            },
            Ok(None) => "the connection closed".to_owned(),
            Err(wire::WireError::Io(error))
                if matches!(
                    error.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                self.timed_out(FUNCTION, started)
            }
            Err(error) => format!("reading its first frame failed: {error}"),
        };
        Err(self.lose(FUNCTION, cause, true))
    }

    /// Why a read timed out: the call timeout, or (the Hello, without one) a peer that is no
    /// host.
    fn timed_out(&self, function: &str, started: Instant) -> String {
        let waited = started.elapsed().as_secs_f64();
        // The Hello waits the shorter of the call timeout and HELLO_PATIENCE, and a host answers
        // it at once: a peer that does not is no host, whatever the call timeout.
        let timeout = if function == "hello" {
            None
        } else {
            self.timeout
        };
        match timeout {
            Some(limit) => format!(
                "{function} did not return within {} s (call timeout) and was abandoned after \
                 {waited:.1} s",
                limit.as_secs_f64()
            ),
            None => format!(
                "{function} got no answer in {waited:.1} s: the peer does not speak the host \
                 protocol (is it `orchestrator serve` or `python -m hydroarm serve`?)"
            ),
        }
    }
}

/// How long a master waits for a host's answer to its Hello without a call timeout.
const HELLO_PATIENCE: Duration = Duration::from_secs(10);

/// Waits up to `limit` for `child` to end.
fn wait_for(child: &mut Child, limit: Duration) -> Option<std::process::ExitStatus> {
    let deadline = Instant::now() + limit;
    loop {
        match child.try_wait() {
            Ok(Some(status)) => return Some(status),
            Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(2)),
            _ => return None,
        }
    }
}

/// An [`FmiError`] as an in-process call would have returned it.
fn rebuild(instance: &str, remote: &RemoteError<'_>) -> FmiError {
    let function = function_name(remote.function);
    let instance = instance.to_owned();
    match remote.kind {
        error_kind::STATUS => FmiError::Status {
            instance,
            function,
            status: fmi2Status::from_raw(i32::from(remote.status)),
            message: remote.message.map(str::to_owned),
        },
        error_kind::INSTANTIATE => FmiError::Instantiate {
            instance,
            library: "(in the host process)".into(),
            message: remote.message.map(str::to_owned),
        },
        error_kind::ARGUMENT => FmiError::Argument {
            instance,
            function,
            detail: remote.text.to_owned(),
        },
        error_kind::LOAD => FmiError::Load {
            library: remote.message.unwrap_or("(in the host process)").into(),
            origin: String::new(),
            reason: remote.text.to_owned(),
        },
        error_kind::BAD_RESULT => FmiError::BadResult {
            instance,
            function,
            detail: remote.text.to_owned(),
        },
        _ => FmiError::Host {
            instance,
            function,
            detail: remote.text.to_owned(),
        },
    }
}

/// Which outputs come with each step's reply, and the copy that did.
#[derive(Debug, Default)]
struct Prefetch {
    /// (get request kind, value references), as registered with the host.
    lists: Vec<(u8, Vec<u32>)>,
    /// Start of each list's values in `bytes`.
    offsets: Vec<usize>,
    /// The values of the last step, raw (see [`wire::Request::Prefetch`]).
    bytes: Vec<u8>,
    /// `bytes` are the FMU's current outputs (nothing was set or stepped since).
    valid: bool,
    /// No call but reads since the last step: a read now is one "after the step".
    after_step: bool,
    /// Lists changed since the host was told.
    dirty: bool,
}

/// Bytes per value of a get kind.
fn width(get: u8) -> usize {
    match get {
        kind::GET_REAL => 8,
        kind::GET_INTEGER => 4,
        _ => 1,
    }
}

impl Prefetch {
    fn total_bytes(&self) -> usize {
        self.lists
            .iter()
            .map(|(get, list)| list.len() * width(*get))
            .sum()
    }

    fn total_values(&self) -> usize {
        self.lists.iter().map(|(_, list)| list.len()).sum()
    }

    /// The raw values of `vrs` from the last step, if the copy holds them.
    fn find(&self, get: u8, vrs: &[u32]) -> Option<&[u8]> {
        if !self.valid {
            return None;
        }
        let i = self
            .lists
            .iter()
            .position(|(g, list)| *g == get && list == vrs)?;
        let start = self.offsets[i];
        self.bytes.get(start..start + vrs.len() * width(get))
    }

    /// A read after the step that the copy did not serve: learn it for the next steps.
    fn learn(&mut self, get: u8, vrs: &[u32]) {
        if self.after_step
            && !vrs.is_empty()
            && self.lists.len() < MAX_PREFETCH_LISTS
            && self.total_values() + vrs.len() <= MAX_PREFETCH_VALUES
            && !self.lists.iter().any(|(g, list)| *g == get && list == vrs)
        {
            self.offsets.push(self.total_bytes());
            self.lists.push((get, vrs.to_vec()));
            self.dirty = true;
        }
    }

    /// Something other than a read happened: the copy no longer holds current values.
    fn invalidate(&mut self) {
        self.valid = false;
        self.after_step = false;
    }
}

/// An FMU instance served by a host process (local or remote).
#[derive(Debug)]
pub struct HostedInstance {
    conn: Connection,
    prefetch: Prefetch,
    /// What `Placement` it was started with, for messages.
    placement: Placement,
}

/// What [`HostedInstance::start`] needs of the FMU.
#[derive(Debug, Clone, Copy)]
pub struct FmuInfo<'a> {
    /// The `.fmu` archive (sent to a remote host).
    pub archive: &'a Path,
    /// Where the master unpacked it (a local host loads it from there).
    pub unpacked: &'a Path,
    /// The master's resources URI for it.
    pub resources_uri: &'a str,
    /// `CoSimulation/@modelIdentifier`.
    pub model_identifier: &'a str,
    /// The GUID.
    pub guid: &'a str,
}

impl HostedInstance {
    /// A [`Canceller`] of this instance's host; `None` if it is already lost or none can be
    /// had (no pidfd).
    pub(crate) fn canceller(&self) -> Option<Canceller> {
        if self.conn.lost.is_some() {
            return None;
        }
        match &self.conn.peer {
            Peer::Local(child) => {
                let pid = rustix::process::Pid::from_raw(i32::try_from(child.id()).ok()?)?;
                rustix::process::pidfd_open(pid, rustix::process::PidfdFlags::empty())
                    .ok()
                    .map(Canceller::Process)
            }
            Peer::Remote(_) => match &self.conn.output {
                Output::Socket(stream) => stream.try_clone().ok().map(Canceller::Socket),
                Output::Shm(_) => None,
            },
        }
    }

    /// Starts (or connects to) a host for `placement`, loads the FMU there and instantiates it
    /// under `name`. `placement` must not be [`Placement::InProcess`].
    pub fn start(
        placement: &Placement,
        fmu: FmuInfo<'_>,
        name: &str,
        log: Arc<dyn LogSink>,
        logging_on: bool,
        options: &HostOptions,
    ) -> Result<HostedInstance, FmiError> {
        let failed = |function: &'static str, detail: String| FmiError::Host {
            instance: name.to_owned(),
            function,
            detail,
        };
        // The shared file of a shared-memory link: removed once the host has opened it.
        let mut link_file = None;
        let (input, output, peer) = match placement {
            Placement::InProcess => {
                return Err(failed(
                    "fmi2Instantiate",
                    "an in-process component has no host".to_owned(),
                ));
            }
            Placement::Process => {
                let host = match &options.program {
                    Some(host) => host.clone(),
                    None => host_program().map_err(|e| failed("fmi2Instantiate", e.to_string()))?,
                };
                let mut command = host.command();
                command
                    .arg("host")
                    // Its own process group: a Ctrl-C at the terminal reaches the master, which
                    // ends the run in order, and not the hosts in the middle of a call.
                    .process_group(0);
                if let Some(limit) = options.max_frame {
                    // The host refuses less at its command line, which would end it unexplained.
                    command
                        .arg("--max-message")
                        .arg(limit.max(wire::MIN_MAX_FRAME).to_string());
                }
                // Shared memory unless told otherwise (or unavailable): no system call per
                // message while both sides are awake.
                let shm = match options.local_link {
                    LocalLink::Socket => None,
                    LocalLink::SharedMemory => shm_channel::create(
                        &shm_channel::default_dir(),
                        shm_channel::DEFAULT_CAPACITY,
                    )
                    .ok(),
                };
                let (input, output) = match shm {
                    Some((writer, reader, file)) => {
                        command
                            .arg("--transport")
                            .arg("shm")
                            .arg("--link")
                            .arg(file.path())
                            .stdin(Stdio::null());
                        link_file = Some(file);
                        (Input::Shm(reader), Output::Shm(writer))
                    }
                    None => {
                        let (ours, theirs) = UnixStream::pair().map_err(|e| {
                            failed("fmi2Instantiate", format!("no socket pair: {e}"))
                        })?;
                        command
                            .arg("--transport")
                            .arg("unix")
                            .stdin(Stdio::from(OwnedFd::from(theirs)));
                        let input = ours
                            .try_clone()
                            .map_err(|e| failed("fmi2Instantiate", format!("socket: {e}")))?;
                        (
                            Input::Socket(Stream::Unix(input)),
                            Output::Socket(Stream::Unix(ours)),
                        )
                    }
                };
                let child = command.spawn().map_err(|e| {
                    failed(
                        "fmi2Instantiate",
                        format!("cannot start the host program {host}: {e}"),
                    )
                })?;
                let (mut input, mut output) = (input, output);
                if let (Input::Shm(reader), Output::Shm(writer)) = (&mut input, &mut output) {
                    reader.set_peer(shm_channel::Peer::Child(child.id()));
                    writer.set_peer(shm_channel::Peer::Child(child.id()));
                }
                (input, output, Peer::Local(child))
            }
            Placement::Remote(address) => {
                let stream = connect(address).map_err(|e| {
                    failed("fmi2Instantiate", format!("cannot reach {address}: {e}"))
                })?;
                let input = stream
                    .try_clone()
                    .map_err(|e| failed("fmi2Instantiate", format!("socket: {e}")))?;
                (
                    Input::Socket(Stream::Tcp(input)),
                    Output::Socket(Stream::Tcp(stream)),
                    Peer::Remote(address.clone()),
                )
            }
        };
        let mut hosted = HostedInstance {
            conn: Connection {
                input: BufReader::with_capacity(1 << 16, input),
                output,
                reader: FrameReader::new(
                    options
                        .max_frame
                        .map_or(wire::DEFAULT_MAX_FRAME, |m| m.max(wire::MIN_MAX_FRAME)),
                ),
                out: FrameWriter::default(),
                peer,
                name: name.to_owned(),
                log,
                timeout: options.call_timeout,
                lost: None,
                step_pending: false,
            },
            prefetch: Prefetch::default(),
            placement: placement.clone(),
        };
        // A host that does not answer the Hello within a while is not a host; with a call
        // timeout, that while is no longer than any call may take (a silent peer on a wrong
        // port held the run 30 s past a 1 s timeout).
        let patience = options
            .call_timeout
            .map_or(HELLO_PATIENCE, |limit| limit.min(HELLO_PATIENCE));
        hosted.conn.input.get_mut().set_timeout(Some(patience));
        hosted.hello(options.token.as_deref().unwrap_or_default())?;
        drop(link_file);
        hosted.set_call_timeout(options.call_timeout);
        let archive;
        let location = match placement {
            Placement::Remote(_) => {
                archive = std::fs::read(fmu.archive).map_err(|e| {
                    failed(
                        "load",
                        format!("cannot read {} to send it: {e}", fmu.archive.display()),
                    )
                })?;
                wire::FmuLocation::Archive(&archive)
            }
            _ => wire::FmuLocation::Directory(fmu.unpacked.to_str().ok_or_else(|| {
                failed("load", format!("{} is not UTF-8", fmu.unpacked.display()))
            })?),
        };
        let libpython = fmi2_import::default_libpython()
            .map(|p| p.to_string_lossy().into_owned())
            .unwrap_or_default();
        {
            let out = hosted.conn.out.begin(kind::LOAD).str(fmu.model_identifier);
            match location {
                wire::FmuLocation::Directory(dir) => out.u8(0).str(dir),
                wire::FmuLocation::Archive(bytes) => out.u8(1).bytes(bytes),
            };
            out.str(&libpython);
            out.end();
        }
        hosted.conn.call("load").map_err(|error| match error {
            // Named as an in-process load names it: the library of that FMU.
            FmiError::Load {
                library, reason, ..
            } => FmiError::Load {
                library,
                origin: format!(" of FMU {} (in its host process)", fmu.archive.display()),
                reason,
            },
            other => other,
        })?;
        let uri = match placement {
            Placement::Remote(_) => "",
            _ => fmu.resources_uri,
        };
        hosted
            .conn
            .out
            .begin(kind::INSTANTIATE)
            .str(name)
            .str(fmu.guid)
            .str(uri)
            .bool(false)
            .bool(logging_on);
        hosted.conn.out.end();
        hosted.conn.call("fmi2Instantiate")?;
        Ok(hosted)
    }

    fn hello(&mut self, token: &[u8]) -> Result<(), FmiError> {
        let timeout_ms = self
            .conn
            .timeout
            .map_or(0, |t| t.as_millis().min(u128::from(u64::MAX)) as u64);
        // A listener challenges first; the token is proved on its nonce, never sent. A local
        // host (started by this master) needs no token.
        let proof = match self.placement {
            Placement::Remote(_) => {
                let nonce = self.conn.challenge()?;
                if token.is_empty() {
                    Vec::new()
                } else {
                    wire::token_proof(token, &nonce).to_vec()
                }
            }
            _ => Vec::new(),
        };
        let out = self.conn.out.begin(kind::HELLO);
        for byte in wire::MAGIC {
            out.u8(*byte);
        }
        out.u16(wire::VERSION).bytes(&proof).u64(timeout_ms);
        out.end();
        self.conn.call("hello")?;
        let payload = self.conn.reader.last_payload();
        let mut c = Cursor::new(payload);
        let version = c
            .u16("host version")
            .map_err(|e| self.conn.host_error("hello", e.to_string()))?;
        if version != wire::VERSION {
            return Err(self.conn.host_error(
                "hello",
                format!(
                    "the host speaks protocol {version}, this master {}",
                    wire::VERSION
                ),
            ));
        }
        Ok(())
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.conn.name
    }

    /// Where it runs.
    pub fn placement(&self) -> &Placement {
        &self.placement
    }

    /// The longest any later call may take; a call that takes longer kills a local host (a
    /// remote one ends itself) and fails with [`FmiError::Host`].
    pub fn set_call_timeout(&mut self, timeout: Option<Duration>) {
        self.conn.timeout = timeout;
        self.conn.input.get_mut().set_timeout(timeout);
        self.conn.output.set_timeout(timeout);
    }

    fn simple(&mut self, request: u8, function: &'static str) -> Result<(), FmiError> {
        self.prefetch.invalidate();
        self.conn.out.begin(request);
        self.conn.out.end();
        self.conn.call(function)
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), FmiError> {
        self.prefetch.valid = false;
        self.conn
            .out
            .begin(kind::SETUP_EXPERIMENT)
            .opt_f64(tolerance)
            .f64(start)
            .opt_f64(stop);
        self.conn.out.end();
        self.conn.call("fmi2SetupExperiment")
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<(), FmiError> {
        self.simple(kind::ENTER_INITIALIZATION, "fmi2EnterInitializationMode")
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<(), FmiError> {
        self.simple(kind::EXIT_INITIALIZATION, "fmi2ExitInitializationMode")
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), FmiError> {
        self.simple(kind::TERMINATE, "fmi2Terminate")
    }

    /// `fmi2Reset`.
    pub fn reset(&mut self) -> Result<(), FmiError> {
        self.simple(kind::RESET, "fmi2Reset")
    }

    /// `fmi2DoStep`; the reply brings the learned outputs along.
    pub fn do_step(&mut self, t: f64, h: f64, no_set_prior: bool) -> Result<StepOutcome, FmiError> {
        self.begin_step(t, h, no_set_prior)?;
        self.end_step()
    }

    /// Sends `fmi2DoStep` (with what is staged) without waiting for it: several hosts then
    /// step at once, and [`end_step`](Self::end_step) collects the outcome. Any other call in
    /// between reads and drops the step's reply first.
    pub fn begin_step(&mut self, t: f64, h: f64, no_set_prior: bool) -> Result<(), FmiError> {
        let prefetch = &mut self.prefetch;
        if prefetch.dirty {
            let out = self.conn.out.begin(kind::PREFETCH | QUIET);
            out.u32(prefetch.lists.len() as u32);
            for (get, list) in &prefetch.lists {
                out.u8(*get).refs(list);
            }
            out.end();
            prefetch.dirty = false;
        }
        prefetch.valid = false;
        prefetch.after_step = false;
        self.conn
            .out
            .begin(kind::DO_STEP)
            .f64(t)
            .f64(h)
            .bool(no_set_prior);
        self.conn.out.end();
        self.conn.send("fmi2DoStep")?;
        self.conn.step_pending = true;
        Ok(())
    }

    /// The outcome of the step [`begin_step`](Self::begin_step) sent; the reply brings the
    /// learned outputs along.
    pub fn end_step(&mut self) -> Result<StepOutcome, FmiError> {
        if !self.conn.step_pending {
            return Err(self.conn.host_error(
                "fmi2DoStep",
                "no step is in progress (end_step without begin_step)".to_owned(),
            ));
        }
        self.conn.step_pending = false;
        self.conn.receive("fmi2DoStep")?;
        let prefetch = &mut self.prefetch;
        let payload = self.conn.reader.last_payload();
        let name = &self.conn.name;
        let broken = |e: wire::WireError| FmiError::Host {
            instance: name.clone(),
            function: "fmi2DoStep",
            detail: format!("its reply broke the protocol: {e}"),
        };
        let mut c = Cursor::new(payload);
        let outcome = match c.u8("step outcome").map_err(broken)? {
            0 => StepOutcome::Ok,
            _ => StepOutcome::Discard {
                last_successful_time: c.opt_f64("last successful time").map_err(broken)?,
                terminated: c.bool("terminated").map_err(broken)?,
            },
        };
        if c.bool("prefetched").map_err(broken)? {
            let raw = c
                .raw(prefetch.total_bytes(), "prefetched values")
                .map_err(broken)?;
            prefetch.bytes.clear();
            prefetch.bytes.extend_from_slice(raw);
            prefetch.valid = true;
        }
        c.finish("step reply").map_err(broken)?;
        prefetch.after_step = true;
        Ok(outcome)
    }

    /// `fmi2GetReal`, from the copy that came with the step when it holds these outputs.
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), FmiError> {
        length_check(&self.conn.name, "fmi2GetReal", vrs.len(), out.len())?;
        if let Some(raw) = self.prefetch.find(kind::GET_REAL, vrs) {
            for (slot, b) in out.iter_mut().zip(raw.chunks_exact(8)) {
                *slot = f64::from_le_bytes(b.try_into().unwrap_or_default());
            }
            return Ok(());
        }
        self.prefetch.learn(kind::GET_REAL, vrs);
        self.conn.out.begin(kind::GET_REAL).refs(vrs);
        self.conn.out.end();
        self.conn.call("fmi2GetReal")?;
        let payload = self.conn.reader.last_payload();
        let mut c = Cursor::new(payload);
        let name = &self.conn.name;
        c.reals_into(out, "values")
            .and_then(|()| c.finish("reply"))
            .map_err(|e| protocol(name, "fmi2GetReal", e))
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), FmiError> {
        length_check(&self.conn.name, "fmi2GetInteger", vrs.len(), out.len())?;
        if let Some(raw) = self.prefetch.find(kind::GET_INTEGER, vrs) {
            for (slot, b) in out.iter_mut().zip(raw.chunks_exact(4)) {
                *slot = i32::from_le_bytes(b.try_into().unwrap_or_default());
            }
            return Ok(());
        }
        self.prefetch.learn(kind::GET_INTEGER, vrs);
        self.conn.out.begin(kind::GET_INTEGER).refs(vrs);
        self.conn.out.end();
        self.conn.call("fmi2GetInteger")?;
        let payload = self.conn.reader.last_payload();
        let mut c = Cursor::new(payload);
        let name = &self.conn.name;
        let values = c
            .integers("values")
            .map_err(|e| protocol(name, "fmi2GetInteger", e))?;
        length_check(name, "fmi2GetInteger", values.len(), out.len())?;
        values.copy_to(out);
        Ok(())
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), FmiError> {
        length_check(&self.conn.name, "fmi2GetBoolean", vrs.len(), out.len())?;
        if let Some(raw) = self.prefetch.find(kind::GET_BOOLEAN, vrs) {
            for (slot, b) in out.iter_mut().zip(raw) {
                *slot = *b != 0;
            }
            return Ok(());
        }
        self.prefetch.learn(kind::GET_BOOLEAN, vrs);
        self.conn.out.begin(kind::GET_BOOLEAN).refs(vrs);
        self.conn.out.end();
        self.conn.call("fmi2GetBoolean")?;
        let payload = self.conn.reader.last_payload();
        let mut c = Cursor::new(payload);
        let name = &self.conn.name;
        let count = c
            .u32("count")
            .map_err(|e| protocol(name, "fmi2GetBoolean", e))? as usize;
        length_check(name, "fmi2GetBoolean", count, out.len())?;
        for slot in out.iter_mut() {
            *slot = c
                .bool("value")
                .map_err(|e| protocol(name, "fmi2GetBoolean", e))?;
        }
        Ok(())
    }

    /// `fmi2GetString`.
    pub fn get_string(&mut self, vrs: &[u32], out: &mut [String]) -> Result<(), FmiError> {
        length_check(&self.conn.name, "fmi2GetString", vrs.len(), out.len())?;
        self.conn.out.begin(kind::GET_STRING).refs(vrs);
        self.conn.out.end();
        self.conn.call("fmi2GetString")?;
        let payload = self.conn.reader.last_payload();
        let mut c = Cursor::new(payload);
        let name = &self.conn.name;
        let count = c
            .u32("count")
            .map_err(|e| protocol(name, "fmi2GetString", e))? as usize;
        length_check(name, "fmi2GetString", count, out.len())?;
        for slot in out.iter_mut() {
            let text = c
                .str("value")
                .map_err(|e| protocol(name, "fmi2GetString", e))?;
            slot.clear();
            slot.push_str(text);
        }
        Ok(())
    }

    fn set_frame(&mut self, request: u8) -> &mut FrameWriter {
        self.prefetch.invalidate();
        self.conn.out.begin(request)
    }

    /// `fmi2SetReal`, answered now.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        length_check(&self.conn.name, "fmi2SetReal", vrs.len(), values.len())?;
        self.set_frame(kind::SET_REAL).refs(vrs).reals(values).end();
        self.conn.call("fmi2SetReal")
    }

    /// `fmi2SetReal`, sent with the next call that needs an answer.
    pub fn stage_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        length_check(&self.conn.name, "fmi2SetReal", vrs.len(), values.len())?;
        self.set_frame(kind::SET_REAL | QUIET)
            .refs(vrs)
            .reals(values)
            .end();
        Ok(())
    }

    /// `fmi2SetRealInputDerivatives`, answered now (`staged`: sent with the next call, as the
    /// coupling loop does before each step). The host's FMU judges the orders, as an in-process
    /// one would.
    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
        staged: bool,
    ) -> Result<(), FmiError> {
        const FUNCTION: &str = "fmi2SetRealInputDerivatives";
        length_check(&self.conn.name, FUNCTION, vrs.len(), values.len())?;
        length_check(&self.conn.name, FUNCTION, vrs.len(), orders.len())?;
        let request = if staged {
            kind::SET_REAL_INPUT_DERIVATIVES | QUIET
        } else {
            kind::SET_REAL_INPUT_DERIVATIVES
        };
        self.set_frame(request)
            .refs(vrs)
            .integers(orders)
            .reals(values)
            .end();
        if staged {
            return Ok(());
        }
        self.conn.call(FUNCTION)
    }

    /// `fmi2SetInteger`, answered now (`staged`: sent with the next call).
    pub fn set_integer(
        &mut self,
        vrs: &[u32],
        values: &[i32],
        staged: bool,
    ) -> Result<(), FmiError> {
        length_check(&self.conn.name, "fmi2SetInteger", vrs.len(), values.len())?;
        let request = if staged {
            kind::SET_INTEGER | QUIET
        } else {
            kind::SET_INTEGER
        };
        self.set_frame(request).refs(vrs).integers(values).end();
        if staged {
            return Ok(());
        }
        self.conn.call("fmi2SetInteger")
    }

    /// `fmi2SetBoolean`, answered now (`staged`: sent with the next call).
    pub fn set_boolean(
        &mut self,
        vrs: &[u32],
        values: &[bool],
        staged: bool,
    ) -> Result<(), FmiError> {
        length_check(&self.conn.name, "fmi2SetBoolean", vrs.len(), values.len())?;
        let request = if staged {
            kind::SET_BOOLEAN | QUIET
        } else {
            kind::SET_BOOLEAN
        };
        let out = self.set_frame(request).refs(vrs).u32(values.len() as u32);
        for v in values {
            out.bool(*v);
        }
        out.end();
        if staged {
            return Ok(());
        }
        self.conn.call("fmi2SetBoolean")
    }

    /// `fmi2SetString`.
    pub fn set_string<S: AsRef<str>>(&mut self, vrs: &[u32], values: &[S]) -> Result<(), FmiError> {
        length_check(&self.conn.name, "fmi2SetString", vrs.len(), values.len())?;
        let out = self
            .set_frame(kind::SET_STRING)
            .refs(vrs)
            .u32(values.len() as u32);
        for v in values {
            out.str(v.as_ref());
        }
        out.end();
        self.conn.call("fmi2SetString")
    }

    fn id_call(&mut self, request: u8, id: u64, function: &'static str) -> Result<(), FmiError> {
        self.prefetch.invalidate();
        self.conn.out.begin(request).u64(id);
        self.conn.out.end();
        self.conn.call(function)
    }

    /// `fmi2GetFMUstate`: a state kept by the host, by number.
    pub fn get_fmu_state(&mut self) -> Result<u64, FmiError> {
        self.prefetch.after_step = false;
        self.conn.out.begin(kind::GET_STATE);
        self.conn.out.end();
        self.conn.call("fmi2GetFMUstate")?;
        let payload = self.conn.reader.last_payload();
        let name = &self.conn.name;
        Cursor::new(payload)
            .u64("state id")
            .map_err(|e| protocol(name, "fmi2GetFMUstate", e))
    }

    /// `fmi2SetFMUstate`.
    pub fn set_fmu_state(&mut self, id: u64) -> Result<(), FmiError> {
        self.id_call(kind::SET_STATE, id, "fmi2SetFMUstate")
    }

    /// `fmi2FreeFMUstate`.
    pub fn free_fmu_state(&mut self, id: u64) -> Result<(), FmiError> {
        self.id_call(kind::FREE_STATE, id, "fmi2FreeFMUstate")
    }

    /// `fmi2SerializeFMUstate`.
    pub fn serialize_fmu_state(&mut self, id: u64) -> Result<Vec<u8>, FmiError> {
        self.id_call(kind::SERIALIZE_STATE, id, "fmi2SerializeFMUstate")?;
        let payload = self.conn.reader.last_payload();
        let name = &self.conn.name;
        Cursor::new(payload)
            .bytes("state")
            .map(<[u8]>::to_vec)
            .map_err(|e| protocol(name, "fmi2SerializeFMUstate", e))
    }

    /// `fmi2DeSerializeFMUstate`: a new host-side state.
    pub fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<u64, FmiError> {
        self.prefetch.after_step = false;
        self.conn.out.begin(kind::DESERIALIZE_STATE).bytes(bytes);
        self.conn.out.end();
        self.conn.call("fmi2DeSerializeFMUstate")?;
        let payload = self.conn.reader.last_payload();
        let name = &self.conn.name;
        Cursor::new(payload)
            .u64("state id")
            .map_err(|e| protocol(name, "fmi2DeSerializeFMUstate", e))
    }
}

impl Drop for HostedInstance {
    fn drop(&mut self) {
        // The host frees the instance when told goodbye or when the connection ends, then
        // exits; a host that is gone or stuck is killed after the grace period.
        if self.conn.lost.is_none() {
            self.conn.out.begin(kind::GOODBYE | QUIET);
            self.conn.out.end();
            let _ = self.conn.out.flush_to(&mut self.conn.output);
        }
        self.conn.output.shutdown();
        if let Peer::Local(child) = &mut self.conn.peer
            && wait_for(child, GRACE).is_none()
        {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

fn protocol(instance: &str, function: &'static str, error: wire::WireError) -> FmiError {
    FmiError::Host {
        instance: instance.to_owned(),
        function,
        detail: format!("its reply broke the protocol: {error}"),
    }
}

fn length_check(
    instance: &str,
    function: &'static str,
    vrs: usize,
    values: usize,
) -> Result<(), FmiError> {
    if vrs == values {
        Ok(())
    } else {
        Err(FmiError::Argument {
            instance: instance.to_owned(),
            function,
            detail: format!("{vrs} value references but {values} values"),
        })
    }
}

/// TCP to `address`, without Nagle's delay (every frame is a complete request).
fn connect(address: &str) -> io::Result<TcpStream> {
    let mut last = io::Error::new(io::ErrorKind::NotFound, "the address resolves to nothing");
    for candidate in address.to_socket_addrs()? {
        match TcpStream::connect_timeout(&candidate, Duration::from_secs(10)) {
            Ok(stream) => {
                stream.set_nodelay(true)?;
                return Ok(stream);
            }
            Err(error) => last = error,
        }
    }
    Err(last)
}
