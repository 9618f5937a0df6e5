//! Components in another process: a host program that serves one FMU instance's FMI 2.0 calls
//! over a stream socket, and the master's side of that conversation.
//!
//! - [`Placement`]: where a component runs: in the master's process (the default), in a local
//!   host process (`process`: a Unix socket pair, the host is `orchestrator host`), or in a host
//!   on another machine (`remote`: TCP to an `orchestrator serve` listener, which starts one host
//!   process per connection).
//! - [`wire`]: the protocol (versioned, length-checked frames).
//! - [`host`]: the host's loop (one instance per process) and the `serve` listener.
//! - [`client`]: [`HostedInstance`](client::HostedInstance), the master's proxy that a
//!   [`Slave`](crate::Slave) holds instead of an in-process instance.
//!
//! A crash, `exit()` or hang of a hosted FMU ends its host process only; the master reports the
//! component, the call and how the process ended (signal or exit status), and the run ends with
//! an FMU failure after keeping every completed row. Isolation does not protect against an FMU
//! that computes wrong numbers, nor against one that exhausts the machine's memory or disk.
//!
//! Per step, a hosted component costs one round trip: staged input values (and input
//! derivatives) travel with the `fmi2DoStep` request, and the outputs the master reads after
//! every step (learned from the first steps) come back with its reply.

pub mod cli;
pub mod client;
pub mod host;
pub mod wire;

use std::ffi::OsString;
use std::io::{self, Read, Write};
use std::net::TcpStream;
use std::os::unix::net::UnixStream;
use std::os::unix::process::ExitStatusExt;
use std::path::PathBuf;
use std::process::{Command, ExitStatus};
use std::sync::Mutex;
use std::time::Duration;

/// Where a component's FMU runs.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Placement {
    /// Loaded into the master's process (the default; the fastest).
    #[default]
    InProcess,
    /// In a host process of its own on this machine.
    Process,
    /// In a host process started by `orchestrator serve` at this address (`HOST:PORT`).
    Remote(String),
}

impl std::fmt::Display for Placement {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::InProcess => f.write_str("in-process"),
            Self::Process => f.write_str("process"),
            Self::Remote(address) => write!(f, "remote {address}"),
        }
    }
}

/// What carries the messages between the master and a local host process.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LocalLink {
    /// Rings in a shared file with a futex hand-off (`/dev/shm`): no system call per message
    /// while both sides are awake. Falls back to a socket if the file cannot be made.
    #[default]
    SharedMemory,
    /// A Unix socket pair: a system call and a wake-up per message.
    Socket,
}

/// How hosted components are started and reached.
#[derive(Debug, Clone, Default)]
pub struct HostOptions {
    /// The link to a local host process.
    pub local_link: LocalLink,
    /// The host program (`orchestrator`, run as `orchestrator host`); `None`: found by
    /// [`host_program`].
    pub program: Option<HostCommand>,
    /// The token a remote listener requires (`orchestrator serve --token-file`).
    pub token: Option<Vec<u8>>,
    /// The largest frame accepted from a host (default [`wire::DEFAULT_MAX_FRAME`]); a value
    /// below [`wire::MIN_MAX_FRAME`] (the host's own floor, `host --max-message`) is taken as it.
    pub max_frame: Option<u32>,
    /// The longest one FMU call may take (`--call-timeout`); a host is told it too, so that a
    /// remote one ends itself when a call hangs.
    pub call_timeout: Option<Duration>,
}

/// Checks that `address` has the form `HOST:PORT` (PORT 1 to 65535; an IPv6 host in brackets),
/// so that a typo is bad input before anything is loaded rather than a failed connection later.
pub fn check_address(address: &str) -> Result<(), String> {
    let Some((host, port)) = address.rsplit_once(':') else {
        return Err(format!("remote address `{address}`: expected HOST:PORT"));
    };
    if host.is_empty() || host == "[]" {
        return Err(format!(
            "remote address `{address}`: no host before the port"
        ));
    }
    match port.parse::<u16>() {
        Ok(p) if p > 0 => Ok(()),
        _ => Err(format!(
            "remote address `{address}`: port `{port}` is not a number from 1 to 65535"
        )),
    }
}

/// How a host process is started: a program and the arguments that come before `host`
/// (none for the `orchestrator` binary; an interpreter and a script for an embedding such as
/// the Python package, whose host is `python -I .../hydroarm/_host.py`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HostCommand {
    /// The executable.
    pub program: PathBuf,
    /// Its arguments before `host` and the host's own.
    pub args: Vec<OsString>,
}

impl HostCommand {
    /// The `orchestrator` executable at `program`, run as `program host ...`.
    pub fn program(program: impl Into<PathBuf>) -> Self {
        Self {
            program: program.into(),
            args: Vec::new(),
        }
    }

    /// The command line up to, not including, `host`.
    pub fn command(&self) -> Command {
        let mut command = Command::new(&self.program);
        command.args(&self.args);
        command
    }
}

impl std::fmt::Display for HostCommand {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.program.display())?;
        for arg in &self.args {
            write!(f, " {}", arg.to_string_lossy())?;
        }
        Ok(())
    }
}

/// The host command of this process, set by the program that embeds the library.
static EMBEDDER_HOST: Mutex<Option<HostCommand>> = Mutex::new(None);

/// Names the host command of this process for when `$HYDROARM_HOST` does not name one: what an
/// embedding whose executable is not `orchestrator` (the Python package: the interpreter) runs
/// to host a component. Process-wide, as the executable is.
pub fn set_default_host(command: HostCommand) {
    // A poisoned lock holds a complete value (the store below cannot panic half-way).
    *EMBEDDER_HOST.lock().unwrap_or_else(|e| e.into_inner()) = Some(command);
}

/// The command started as a local host: `$HYDROARM_HOST`, else the one the embedding set
/// ([`set_default_host`]), else this executable if it is the `orchestrator` binary, else an
/// `orchestrator` beside this executable or one directory up (where Cargo puts it for tests and
/// examples).
pub fn host_program() -> io::Result<HostCommand> {
    if let Some(path) = std::env::var_os("HYDROARM_HOST") {
        return Ok(HostCommand::program(path));
    }
    if let Some(command) = EMBEDDER_HOST
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .clone()
    {
        return Ok(command);
    }
    let exe = std::env::current_exe()?;
    if exe.file_stem().is_some_and(|stem| stem == "orchestrator") {
        return Ok(HostCommand::program(exe));
    }
    let mut dir = exe.parent();
    for _ in 0..2 {
        let Some(here) = dir else { break };
        let candidate = here.join("orchestrator");
        if candidate.is_file() {
            return Ok(HostCommand::program(candidate));
        }
        dir = here.parent();
    }
    Err(io::Error::new(
        io::ErrorKind::NotFound,
        format!(
            "no host program for isolated components: {} is not the orchestrator binary and none \
             was found beside it; set HYDROARM_HOST to the `orchestrator` executable",
            exe.display()
        ),
    ))
}

/// Where the components of a run go, as a run's options say (`--isolate`, `--remote`, the
/// Python package's `isolate=` and `remote=`): per component, and a default for the others.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Placements {
    /// `None`: every component without its own entry. Later entries win.
    entries: Vec<(Option<String>, Placement)>,
}

impl Placements {
    /// Components `isolate` in host processes of their own (`all`: every component), and each
    /// `(name, HOST:PORT)` of `remote` on that remote host. A component given both, a malformed
    /// address or an empty name is an error saying so.
    pub fn from_options(isolate: &[String], remote: &[(String, String)]) -> Result<Self, String> {
        let mut entries = Vec::with_capacity(isolate.len() + remote.len());
        for name in isolate {
            let name = name.trim();
            if name.is_empty() {
                return Err("an empty component name to isolate".to_owned());
            }
            entries.push(if name == "all" {
                (None, Placement::Process)
            } else {
                (Some(name.to_owned()), Placement::Process)
            });
        }
        for (name, address) in remote {
            let (name, address) = (name.trim(), address.trim());
            if name.is_empty() {
                return Err(format!(
                    "remote address `{address}` for no component (an empty name)"
                ));
            }
            if address.is_empty() {
                return Err(format!("component `{name}`: no remote address"));
            }
            check_address(address).map_err(|e| format!("component `{name}`: {e}"))?;
            if isolate.iter().any(|n| n.trim() == name) {
                return Err(format!(
                    "component `{name}` is both isolated and remote: choose one"
                ));
            }
            entries.push((Some(name.to_owned()), Placement::Remote(address.to_owned())));
        }
        Ok(Self { entries })
    }

    /// Whether no component is placed (everything stays where the system says).
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The components named, without `all`.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.entries.iter().filter_map(|(name, _)| name.as_deref())
    }

    /// Gives `builder` these placements (after those the system declares, so they win).
    pub fn apply(&self, mut builder: crate::SystemBuilder) -> crate::SystemBuilder {
        for (name, placement) in &self.entries {
            builder = match name {
                Some(name) => builder.placement(name, placement.clone()),
                None => builder.default_placement(placement.clone()),
            };
        }
        builder
    }
}

/// A connected stream socket, local or TCP.
#[derive(Debug)]
pub enum Stream {
    /// A Unix socket (a local host).
    Unix(UnixStream),
    /// TCP (a remote host).
    Tcp(TcpStream),
}

impl Stream {
    /// A second handle on the same socket (one for reading, one for writing).
    pub fn try_clone(&self) -> io::Result<Self> {
        Ok(match self {
            Self::Unix(s) => Self::Unix(s.try_clone()?),
            Self::Tcp(s) => Self::Tcp(s.try_clone()?),
        })
    }

    /// `SO_RCVTIMEO`.
    pub fn set_read_timeout(&self, timeout: Option<Duration>) -> io::Result<()> {
        match self {
            Self::Unix(s) => s.set_read_timeout(timeout),
            Self::Tcp(s) => s.set_read_timeout(timeout),
        }
    }

    /// `SO_SNDTIMEO`.
    pub fn set_write_timeout(&self, timeout: Option<Duration>) -> io::Result<()> {
        match self {
            Self::Unix(s) => s.set_write_timeout(timeout),
            Self::Tcp(s) => s.set_write_timeout(timeout),
        }
    }

    /// Shuts both directions down (the peer reads the end of the stream).
    pub fn shutdown(&self) {
        // Already closed by the peer is as good.
        let _ = match self {
            Self::Unix(s) => s.shutdown(std::net::Shutdown::Both),
            Self::Tcp(s) => s.shutdown(std::net::Shutdown::Both),
        };
    }
}

impl Read for Stream {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self {
            Self::Unix(s) => s.read(buf),
            Self::Tcp(s) => s.read(buf),
        }
    }
}

impl Write for Stream {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Self::Unix(s) => s.write(buf),
            Self::Tcp(s) => s.write(buf),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// The receiving half of a link: a socket, or a shared-memory ring (a local host).
#[derive(Debug)]
pub enum Input {
    /// A Unix or TCP socket.
    Socket(Stream),
    /// A shared-memory ring.
    Shm(shm_channel::Reader),
}

/// The sending half of a link.
#[derive(Debug)]
pub enum Output {
    /// A Unix or TCP socket.
    Socket(Stream),
    /// A shared-memory ring.
    Shm(shm_channel::Writer),
}

impl Input {
    /// The longest a read may wait (`None`: for ever); then it fails with `TimedOut` or
    /// `WouldBlock`.
    pub fn set_timeout(&mut self, timeout: Option<Duration>) {
        match self {
            // Only a zero duration is refused, and none is passed.
            Self::Socket(s) => drop(s.set_read_timeout(timeout)),
            Self::Shm(r) => r.set_timeout(timeout),
        }
    }
}

impl Output {
    /// Ends the stream where that means something (a socket: the peer reads its end).
    pub fn shutdown(&self) {
        if let Self::Socket(s) = self {
            s.shutdown();
        }
    }

    /// The longest a write may block.
    pub fn set_timeout(&self, timeout: Option<Duration>) {
        if let Self::Socket(s) = self {
            // Only a zero duration is refused, and none is passed.
            let _ = s.set_write_timeout(timeout);
        }
    }
}

impl Read for Input {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self {
            Self::Socket(s) => s.read(buf),
            Self::Shm(r) => r.read(buf),
        }
    }
}

impl Write for Output {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Self::Socket(s) => s.write(buf),
            Self::Shm(w) => w.write(buf),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// A stream shared by a host's reply path and its FMU's logger (messages may come from any
/// thread of the FMU, always while a request is being served).
pub(crate) type SharedWriter = std::sync::Arc<Mutex<Output>>;

/// `killed by signal 11 (SIGSEGV)` or `exited with status 0`.
pub fn describe_exit(status: ExitStatus) -> String {
    if let Some(signal) = status.signal() {
        let core = if status.core_dumped() {
            ", core dumped"
        } else {
            ""
        };
        format!(
            "was killed by signal {signal} ({}{core})",
            signal_name(signal)
        )
    } else if let Some(code) = status.code() {
        format!("exited with status {code}")
    } else {
        format!("ended ({status})")
    }
}

fn signal_name(signal: i32) -> &'static str {
    match signal {
        1 => "SIGHUP",
        2 => "SIGINT",
        3 => "SIGQUIT",
        4 => "SIGILL",
        5 => "SIGTRAP",
        6 => "SIGABRT",
        7 => "SIGBUS",
        8 => "SIGFPE",
        9 => "SIGKILL",
        11 => "SIGSEGV",
        13 => "SIGPIPE",
        14 => "SIGALRM",
        15 => "SIGTERM",
        24 => "SIGXCPU",
        25 => "SIGXFSZ",
        31 => "SIGSYS",
        _ => "a signal",
    }
}

/// The FMI function names a host may report (FMI 2.0 and 3.0), so that an error rebuilt on the
/// master's side carries the same `&'static str` as an in-process one.
pub(crate) fn function_name(name: &str) -> &'static str {
    const NAMES: &[&str] = &[
        "fmi2Instantiate",
        "fmi2FreeInstance",
        "fmi2SetDebugLogging",
        "fmi2SetupExperiment",
        "fmi2EnterInitializationMode",
        "fmi2ExitInitializationMode",
        "fmi2Terminate",
        "fmi2Reset",
        "fmi2GetReal",
        "fmi2GetInteger",
        "fmi2GetBoolean",
        "fmi2GetString",
        "fmi2SetReal",
        "fmi2SetRealInputDerivatives",
        "fmi2SetInteger",
        "fmi2SetBoolean",
        "fmi2SetString",
        "fmi2GetFMUstate",
        "fmi2SetFMUstate",
        "fmi2FreeFMUstate",
        "fmi2SerializedFMUstateSize",
        "fmi2SerializeFMUstate",
        "fmi2DeSerializeFMUstate",
        "fmi2DoStep",
        "fmi2GetStatus",
        "fmi2GetRealStatus",
        "fmi2GetIntegerStatus",
        "fmi2GetBooleanStatus",
        "fmi2GetStringStatus",
        "fmi2GetVersion",
        "fmi2GetTypesPlatform",
        // A hosted FMI 3.0 instance reports the FMI 3.0 names.
        "fmi3DeserializeFMUState",
        "fmi3DoStep",
        "fmi3EnterInitializationMode",
        "fmi3ExitInitializationMode",
        "fmi3FreeFMUState",
        "fmi3FreeInstance",
        "fmi3GetBoolean",
        "fmi3GetFMUState",
        "fmi3GetFloat32",
        "fmi3GetFloat64",
        "fmi3GetInt16",
        "fmi3GetInt32",
        "fmi3GetInt64",
        "fmi3GetInt8",
        "fmi3GetString",
        "fmi3GetUInt16",
        "fmi3GetUInt32",
        "fmi3GetUInt64",
        "fmi3GetUInt8",
        "fmi3GetVersion",
        "fmi3InstantiateCoSimulation",
        "fmi3Reset",
        "fmi3SerializeFMUState",
        "fmi3SerializedFMUStateSize",
        "fmi3SetBoolean",
        "fmi3SetDebugLogging",
        "fmi3SetFMUState",
        "fmi3SetFloat32",
        "fmi3SetFloat64",
        "fmi3SetInt16",
        "fmi3SetInt32",
        "fmi3SetInt64",
        "fmi3SetInt8",
        "fmi3SetString",
        "fmi3SetUInt16",
        "fmi3SetUInt32",
        "fmi3SetUInt64",
        "fmi3SetUInt8",
        "fmi3Terminate",
        "load",
        "hello",
    ];
    NAMES
        .iter()
        .find(|known| **known == name)
        .copied()
        .unwrap_or("an FMI function")
}

#[cfg(test)]
mod address_tests {
    use super::check_address;

    #[test]
    fn remote_addresses_are_host_and_port() {
        for good in ["127.0.0.1:7450", "machine.example:1", "[::1]:65535"] {
            assert_eq!(check_address(good), Ok(()), "{good}");
        }
        for (bad, message) in [
            ("nonsense", "expected HOST:PORT"),
            ("host:99999", "1 to 65535"),
            ("host:0", "1 to 65535"),
            (":7450", "no host"),
            ("host:port", "is not a number"),
        ] {
            let error = check_address(bad).expect_err(bad);
            assert!(error.contains(message), "{bad}: {error}");
        }
    }
}

#[cfg(test)]
mod placement_tests {
    use super::*;

    fn names(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| (*s).to_owned()).collect()
    }

    #[test]
    fn placements_read_isolate_and_remote() {
        let remote = [("arm".to_owned(), " 10.0.0.5:7450 ".to_owned())];
        let placements = Placements::from_options(&names(&["all", " plant "]), &remote).unwrap();
        assert_eq!(
            placements.entries,
            [
                (None, Placement::Process),
                (Some("plant".to_owned()), Placement::Process),
                (
                    Some("arm".to_owned()),
                    Placement::Remote("10.0.0.5:7450".to_owned())
                ),
            ]
        );
        assert_eq!(placements.names().collect::<Vec<_>>(), ["plant", "arm"]);
        assert!(Placements::from_options(&[], &[]).unwrap().is_empty());
    }

    #[test]
    fn placements_refuse_what_cannot_be_meant() {
        let refused = |isolate: &[&str], remote: &[(&str, &str)]| {
            let remote: Vec<(String, String)> = remote
                .iter()
                .map(|(a, b)| ((*a).to_owned(), (*b).to_owned()))
                .collect();
            Placements::from_options(&names(isolate), &remote).unwrap_err()
        };
        assert_eq!(refused(&[" "], &[]), "an empty component name to isolate");
        assert_eq!(
            refused(&[], &[("plant", "")]),
            "component `plant`: no remote address"
        );
        assert_eq!(
            refused(&[], &[("", "h:1")]),
            "remote address `h:1` for no component (an empty name)"
        );
        assert_eq!(
            refused(&[], &[("plant", "h:0")]),
            "component `plant`: remote address `h:0`: port `0` is not a number from 1 to 65535"
        );
        assert_eq!(
            refused(&["plant"], &[("plant", "h:1")]),
            "component `plant` is both isolated and remote: choose one"
        );
    }

    #[test]
    fn a_host_command_runs_its_arguments_before_host() {
        let command = HostCommand {
            program: PathBuf::from("/usr/bin/python3"),
            args: vec!["-I".into(), "/x/_host.py".into()],
        };
        assert_eq!(command.to_string(), "/usr/bin/python3 -I /x/_host.py");
        let built = command.command();
        assert_eq!(built.get_program(), "/usr/bin/python3");
        assert_eq!(built.get_args().collect::<Vec<_>>(), ["-I", "/x/_host.py"]);
    }
}
