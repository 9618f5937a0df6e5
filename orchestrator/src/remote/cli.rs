//! The command lines of the host side, `host` (a process a master starts for one component)
//! and `serve` (a listener for remote masters), for every executable that hosts: the
//! `orchestrator` binary and embeddings of the library (the Python package runs them as
//! `python -I .../hydroarm/_host.py host ...` and `python -m hydroarm serve ...`).

use std::ffi::OsString;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::os::fd::AsFd;
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::time::Duration;

use clap::{Parser, ValueEnum};

use super::host::{self, HostConfig, ListenConfig};
use super::{HostCommand, Input, Output, Stream, wire};
use crate::interrupt::Interrupt;

/// A failure with the exit code the process ends with (2: bad input; 3: the host failed).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Failure {
    /// The exit code.
    pub code: u8,
    /// What went wrong.
    pub message: String,
}

fn bad_input(message: String) -> Failure {
    Failure { code: 2, message }
}

/// What standard input is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Transport {
    /// Standard input is a Unix socket.
    Unix,
    /// Standard input is a TCP connection (handed over by `serve`).
    Tcp,
    /// The shared-memory link file given by `--link`.
    Shm,
}

/// Serve one FMU instance over the socket on standard input (the master starts this).
#[derive(Debug, clap::Args)]
pub struct HostArgs {
    /// What standard input is.
    #[arg(long, value_enum)]
    transport: Transport,
    /// The shared-memory link file (with `--transport shm`).
    #[arg(long, value_name = "PATH", required_if_eq("transport", "shm"))]
    link: Option<PathBuf>,
    /// The Hello was checked by the `serve` listener.
    #[arg(long)]
    greeted: bool,
    /// The largest frame accepted, in bytes (at least 1024).
    #[arg(long, value_name = "BYTES", value_parser = frame_size())]
    max_message: Option<u32>,
    /// End this host if one call takes longer than SECONDS.
    #[arg(long, value_name = "SECONDS")]
    call_timeout: Option<f64>,
}

/// Accept masters and serve each one's FMU instance in a host process of its own.
#[derive(Debug, clap::Args)]
pub struct ServeArgs {
    /// The address to listen on; a non-loopback address requires a token.
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1:7450")]
    listen: SocketAddr,
    /// The token every master must present (the file's first line) [default:
    /// $HYDROARM_TOKEN].
    #[arg(long, value_name = "FILE")]
    token_file: Option<PathBuf>,
    /// The largest message accepted, in bytes, at least 1024 (an FMU archive travels in one).
    #[arg(long, value_name = "BYTES", default_value_t = wire::DEFAULT_MAX_FRAME, value_parser = frame_size())]
    max_message: u32,
    /// End a host whose FMU call takes longer than SECONDS [default: the master's timeout].
    #[arg(long, value_name = "SECONDS")]
    call_timeout: Option<f64>,
    /// Serve this many connections (at least 1), then exit [default: serve until killed].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    connections: Option<u64>,
}

/// `--max-message`: a limit below the protocol's own small messages (a Hello, a step and its
/// reply are tens of bytes; a variable name can be longer) would refuse every master with a
/// message about frame sizes, so it is refused at the command line instead.
fn frame_size() -> clap::builder::RangedI64ValueParser<u32> {
    clap::value_parser!(u32).range(i64::from(wire::MIN_MAX_FRAME)..)
}

/// The two commands, for an embedding that parses its own command line ([`main`]).
#[derive(Debug, Parser)]
#[command(about = "Host FMU instances for a hydroarm master")]
enum HostingCommand {
    /// Serve one FMU instance to the master that started this process (internal).
    #[command(hide = true)]
    Host(HostArgs),
    /// Accept masters on a TCP port and run each one's FMU instance in a host process of its
    /// own.
    Serve(ServeArgs),
}

/// Runs `host ...` or `serve ...` from `args` (the first is the program's name, as in
/// `std::env::args_os`); `serve` starts its hosts with `program()`. Returns the exit code,
/// having printed what went wrong on standard error (`error: ...`, as the `orchestrator` binary
/// does), or clap's help (code 0) or usage error.
pub fn main(
    args: impl IntoIterator<Item = OsString>,
    program: impl FnOnce() -> std::io::Result<HostCommand>,
) -> u8 {
    let result = match HostingCommand::try_parse_from(args) {
        Ok(HostingCommand::Host(args)) => run_host(&args),
        Ok(HostingCommand::Serve(args)) => match program() {
            Ok(program) => serve(&args, program),
            Err(e) => Err(bad_input(format!("serve: {e}"))),
        },
        Err(error) => {
            // Nothing to do if the terminal is gone: the exit code still says it.
            let _ = error.print();
            return u8::try_from(error.exit_code()).unwrap_or(2);
        }
    };
    match result {
        Ok(()) => 0,
        Err(failure) => {
            crate::error::note(format_args!("error: {}", failure.message));
            failure.code
        }
    }
}

/// A timeout in seconds, as an option `what` gives it: finite, positive, at least a
/// nanosecond and at most 1e9 s; `None` is no timeout.
pub fn timeout_seconds(what: &str, value: Option<f64>) -> Result<Option<Duration>, String> {
    // About 31 years, far beyond any run, and far below the ~1.8e19 s where a `Duration`
    // overflows (which panicked).
    const MAX_SECONDS: f64 = 1e9;
    let Some(seconds) = value else {
        return Ok(None);
    };
    let shown = crate::error::Num(seconds);
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(format!(
            "{what} {shown}: must be a positive number of seconds"
        ));
    }
    if seconds > MAX_SECONDS {
        return Err(format!("{what} {shown}: at most {MAX_SECONDS:e} seconds"));
    }
    match Duration::try_from_secs_f64(seconds) {
        // Below a nanosecond it would be zero, which is no limit at all.
        Ok(duration) if !duration.is_zero() => Ok(Some(duration)),
        _ => Err(format!("{what} {shown}: must be at least a nanosecond")),
    }
}

/// The token from `file` (its first line), else `$HYDROARM_TOKEN`; an empty one is none.
pub fn read_token(file: Option<&Path>) -> Result<Option<Vec<u8>>, String> {
    let text = match file {
        Some(path) => {
            // A FIFO or a device would block the read (a run that needs no token at all waited
            // for a writer and ignored Ctrl-C).
            let metadata =
                std::fs::metadata(path).map_err(|e| format!("{}: {e}", path.display()))?;
            if !metadata.is_file() {
                return Err(format!("{}: not a regular file", path.display()));
            }
            std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?
        }
        None => std::env::var("HYDROARM_TOKEN").unwrap_or_default(),
    };
    let line = text.lines().next().unwrap_or("").trim();
    Ok((!line.is_empty()).then(|| line.as_bytes().to_vec()))
}

/// `host`: serve one instance over standard input (or the shared-memory link).
pub fn run_host(args: &HostArgs) -> Result<(), Failure> {
    let failed = |what: String| Failure {
        code: 3,
        message: format!("host: {what}"),
    };
    let (input, output) = match (args.transport, &args.link) {
        (Transport::Shm, Some(path)) => {
            let (mut writer, mut reader) = shm_channel::open(path)
                .map_err(|e| failed(format!("link {}: {e}", path.display())))?;
            // The master removes the file once the Hello is answered; nobody else needs it.
            let parent = shm_channel::Peer::Parent(std::os::unix::process::parent_id());
            reader.set_peer(parent);
            writer.set_peer(parent);
            (Input::Shm(reader), Output::Shm(writer))
        }
        (Transport::Shm, None) => return Err(failed("--transport shm needs --link".to_owned())),
        (transport, _) => {
            let fd = std::io::stdin()
                .as_fd()
                .try_clone_to_owned()
                .map_err(|e| failed(format!("standard input: {e}")))?;
            let stream = if transport == Transport::Unix {
                Stream::Unix(UnixStream::from(fd))
            } else {
                Stream::Tcp(TcpStream::from(fd))
            };
            let input = stream
                .try_clone()
                .map_err(|e| failed(format!("socket: {e}")))?;
            (Input::Socket(input), Output::Socket(stream))
        }
    };
    let config = HostConfig {
        max_frame: args.max_message.unwrap_or(wire::DEFAULT_MAX_FRAME),
        token: None,
        call_timeout: timeout_seconds("--call-timeout", args.call_timeout).map_err(bad_input)?,
        greeted: args.greeted,
    };
    host::serve_connection(input, output, &config).map_err(|e| failed(e.to_string()))
}

/// `serve`: listen, and start each connection's host with `program`.
pub fn serve(args: &ServeArgs, program: HostCommand) -> Result<(), Failure> {
    let config = ListenConfig {
        address: args.listen,
        host: HostConfig {
            max_frame: args.max_message,
            token: read_token(args.token_file.as_deref())
                .map_err(|e| bad_input(format!("--token-file {e}")))?,
            call_timeout: timeout_seconds("--call-timeout", args.call_timeout)
                .map_err(bad_input)?,
            greeted: true,
        },
        program,
        connections: args
            .connections
            .map(|n| usize::try_from(n).unwrap_or(usize::MAX)),
        // A stopped `serve` kills its hosts and removes what they unpacked.
        interrupt: Interrupt::on_termination_signals()
            .map_err(|e| bad_input(format!("serve: cannot install the signal handlers: {e}")))?,
    };
    host::check_listen(&config).map_err(bad_input)?;
    let listener = TcpListener::bind(config.address)
        .map_err(|e| bad_input(format!("serve: cannot listen on {}: {e}", args.listen)))?;
    let bound = listener
        .local_addr()
        .map_err(|e| bad_input(format!("serve: {e}")))?;
    // Scripts (and the tests) read the port from this line when they asked for port 0.
    crate::error::note(format_args!("serve: listening on {bound}"));
    match host::listen(listener, &config) {
        Ok(host::Listened::Served) => Ok(()),
        Ok(host::Listened::Interrupted(signal)) => Err(Failure {
            code: u8::try_from(Interrupt::exit_status(signal)).unwrap_or(130),
            message: format!(
                "serve: stopped by {}; its hosts were ended and their files removed",
                Interrupt::signal_name(signal)
            ),
        }),
        Err(e) => Err(Failure {
            code: 3,
            message: format!("serve: {e}"),
        }),
    }
}
