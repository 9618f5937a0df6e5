//! `orchestrator host` (started by a master, hidden) and `orchestrator serve`, whose command
//! lines live in the library (`orchestrator::remote::cli`, shared with embeddings), and the
//! placement options of `run`.

use std::path::PathBuf;
use std::time::Duration;

use clap::ValueEnum;
use orchestrator::SystemBuilder;
use orchestrator::remote::cli::{self, HostArgs, ServeArgs};
use orchestrator::remote::{HostCommand, HostOptions, LocalLink, Placements};

use crate::cli_common::{Failure, bad_input};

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

/// `orchestrator host`: serve one instance to the master that started this process.
pub fn host(args: &HostArgs) -> Result<(), Failure> {
    cli::run_host(args).map_err(failure)
}

/// `orchestrator serve`: its hosts are this executable.
pub fn serve(args: &ServeArgs) -> Result<(), Failure> {
    let program = std::env::current_exe()
        .map_err(|e| bad_input(format!("serve: cannot find this executable: {e}")))?;
    cli::serve(args, HostCommand::program(program)).map_err(failure)
}

fn failure(failure: cli::Failure) -> Failure {
    Failure {
        code: failure.code,
        message: failure.message,
    }
}

impl PlacementArgs {
    /// Applies the options to `builder`; `call_timeout` is told to the hosts.
    pub fn apply(
        &self,
        builder: SystemBuilder,
        call_timeout: Option<Duration>,
    ) -> Result<SystemBuilder, Failure> {
        let mut remote = Vec::with_capacity(self.remote.len());
        for item in &self.remote {
            let Some((name, address)) = item.split_once('=') else {
                return Err(bad_input(format!(
                    "--remote `{item}`: expected NAME=HOST:PORT"
                )));
            };
            remote.push((name.to_owned(), address.to_owned()));
        }
        let placements = Placements::from_options(&self.isolate, &remote).map_err(bad_input)?;
        Ok(placements.apply(builder).host_options(HostOptions {
            local_link: match self.local_link {
                LinkArg::Shm => LocalLink::SharedMemory,
                LinkArg::Socket => LocalLink::Socket,
            },
            program: None,
            token: cli::read_token(self.token_file.as_deref())
                .map_err(|e| bad_input(format!("--token-file {e}")))?,
            max_frame: None,
            call_timeout,
        }))
    }
}
