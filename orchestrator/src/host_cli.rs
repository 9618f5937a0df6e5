//! `orchestrator host` (started by a master, hidden), `orchestrator serve`, and the placement
//! options of `run`.

use std::net::{SocketAddr, TcpListener, TcpStream};
use std::os::fd::AsFd;
use std::os::unix::net::UnixStream;
use std::path::PathBuf;
use std::time::Duration;

use clap::ValueEnum;
use orchestrator::SystemBuilder;
use orchestrator::remote::host::{self, HostConfig, ListenConfig};
use orchestrator::remote::{HostOptions, Input, LocalLink, Output, Placement, Stream, wire};

use crate::cli_common::{Failure, bad_input};

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Transport {
    /// Standard input is a Unix socket.
    Unix,
    /// Standard input is a TCP connection (handed over by `serve`).
    Tcp,
    /// The shared-memory link file given by `--link`.
    Shm,
}

/// Serve one FMU instance over the socket on standard input (the master starts this).
#[derive(clap::Args)]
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
    /// The largest frame accepted, in bytes.
    #[arg(long, value_name = "BYTES")]
    max_message: Option<u32>,
    /// End this host if one call takes longer than SECONDS.
    #[arg(long, value_name = "SECONDS")]
    call_timeout: Option<f64>,
}

/// Where components run: `run --isolate`, `--remote`, `--token-file`.
#[derive(clap::Args)]
pub struct PlacementArgs {
    /// Run component NAME in a host process of its own (repeatable; `all` for every
    /// component): a crash, exit() or hang of its FMU then ends only that process, and the run
    /// ends with an error naming the component and how its host ended, keeping every completed
    /// row [default: the placement the system declares, else in the master's process].
    #[arg(long = "isolate", value_name = "NAME|all")]
    isolate: Vec<String>,
    /// Run component NAME in a host process started by `orchestrator serve` at ADDR
    /// (`--remote plant=10.0.0.5:7450`, repeatable).
    #[arg(long = "remote", value_name = "NAME=HOST:PORT")]
    remote: Vec<String>,
    /// The token remote listeners require (the file's first line) [default:
    /// $HYDROARM_TOKEN].
    #[arg(long, value_name = "FILE")]
    token_file: Option<PathBuf>,
    /// What links the master to a local host process: `shm` (shared memory, the fastest) or
    /// `socket` (a Unix socket pair).
    #[arg(long, value_enum, default_value_t = LinkArg::Shm)]
    local_link: LinkArg,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum LinkArg {
    Shm,
    Socket,
}

/// Accept masters and serve each one's FMU instance in a host process of its own.
#[derive(clap::Args)]
pub struct ServeArgs {
    /// The address to listen on; a non-loopback address requires a token.
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1:7450")]
    listen: SocketAddr,
    /// The token every master must present (the file's first line) [default:
    /// $HYDROARM_TOKEN].
    #[arg(long, value_name = "FILE")]
    token_file: Option<PathBuf>,
    /// The largest message accepted, in bytes (an FMU archive travels in one).
    #[arg(long, value_name = "BYTES", default_value_t = wire::DEFAULT_MAX_FRAME)]
    max_message: u32,
    /// End a host whose FMU call takes longer than SECONDS [default: the master's timeout].
    #[arg(long, value_name = "SECONDS")]
    call_timeout: Option<f64>,
    /// Serve this many connections, then exit [default: serve until killed].
    #[arg(long, value_name = "N")]
    connections: Option<usize>,
}

fn seconds(flag: &str, value: Option<f64>) -> Result<Option<Duration>, Failure> {
    crate::cli_common::timeout_seconds(flag, value)
}

/// The token from `file`, else `$HYDROARM_TOKEN`; an empty one is none.
fn token(file: Option<&PathBuf>) -> Result<Option<Vec<u8>>, Failure> {
    let text = match file {
        Some(path) => std::fs::read_to_string(path)
            .map_err(|e| bad_input(format!("--token-file {}: {e}", path.display())))?,
        None => std::env::var("HYDROARM_TOKEN").unwrap_or_default(),
    };
    let line = text.lines().next().unwrap_or("").trim();
    Ok((!line.is_empty()).then(|| line.as_bytes().to_vec()))
}

/// `orchestrator host`: the socket is standard input.
pub fn host(args: &HostArgs) -> Result<(), Failure> {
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
        call_timeout: seconds("--call-timeout", args.call_timeout)?,
        greeted: args.greeted,
    };
    host::serve_connection(input, output, &config).map_err(|e| failed(e.to_string()))
}

/// `orchestrator serve`.
pub fn serve(args: &ServeArgs) -> Result<(), Failure> {
    let program = std::env::current_exe()
        .map_err(|e| bad_input(format!("serve: cannot find this executable: {e}")))?;
    let config = ListenConfig {
        address: args.listen,
        host: HostConfig {
            max_frame: args.max_message,
            token: token(args.token_file.as_ref())?,
            call_timeout: seconds("--call-timeout", args.call_timeout)?,
            greeted: true,
        },
        program,
        connections: args.connections,
        // A stopped `serve` kills its hosts and removes what they unpacked.
        interrupt: orchestrator::interrupt::Interrupt::on_termination_signals()
            .map_err(|e| bad_input(format!("serve: cannot install the signal handlers: {e}")))?,
    };
    host::check_listen(&config).map_err(crate::bad_input)?;
    let listener = TcpListener::bind(config.address)
        .map_err(|e| bad_input(format!("serve: cannot listen on {}: {e}", args.listen)))?;
    let bound = listener
        .local_addr()
        .map_err(|e| bad_input(format!("serve: {e}")))?;
    // Scripts (and the tests) read the port from this line when they asked for port 0.
    note!("serve: listening on {bound}");
    match host::listen(listener, &config) {
        Ok(host::Listened::Served) => Ok(()),
        Ok(host::Listened::Interrupted(signal)) => Err(Failure {
            code: u8::try_from(orchestrator::interrupt::Interrupt::exit_status(signal))
                .unwrap_or(130),
            message: format!(
                "serve: stopped by {}; its hosts were ended and their files removed",
                orchestrator::interrupt::Interrupt::signal_name(signal)
            ),
        }),
        Err(e) => Err(Failure {
            code: 3,
            message: format!("serve: {e}"),
        }),
    }
}

impl PlacementArgs {
    /// Applies the options to `builder`; `call_timeout` is told to the hosts.
    pub fn apply(
        &self,
        mut builder: SystemBuilder,
        call_timeout: Option<Duration>,
    ) -> Result<SystemBuilder, Failure> {
        for name in &self.isolate {
            let name = name.trim();
            builder = if name == "all" {
                builder.default_placement(Placement::Process)
            } else {
                builder.placement(name, Placement::Process)
            };
        }
        for item in &self.remote {
            let Some((name, address)) = item.split_once('=') else {
                return Err(bad_input(format!(
                    "--remote `{item}`: expected NAME=HOST:PORT"
                )));
            };
            if address.trim().is_empty() {
                return Err(bad_input(format!(
                    "--remote `{item}`: no address after `=`"
                )));
            }
            orchestrator::remote::check_address(address.trim())
                .map_err(|e| bad_input(format!("--remote `{item}`: {e}")))?;
            if self.isolate.iter().any(|n| n.trim() == name.trim()) {
                return Err(bad_input(format!(
                    "component `{}` is given both --isolate and --remote: choose one",
                    name.trim()
                )));
            }
            builder = builder.placement(name.trim(), Placement::Remote(address.trim().to_owned()));
        }
        Ok(builder.host_options(HostOptions {
            local_link: match self.local_link {
                LinkArg::Shm => LocalLink::SharedMemory,
                LinkArg::Socket => LocalLink::Socket,
            },
            program: None,
            token: token(self.token_file.as_ref())?,
            max_frame: None,
            call_timeout,
        }))
    }
}
