//! A fast, general FMI 2.0 Co-Simulation master, which also runs FMI 3.0 Co-Simulation FMUs.
//!
//! - [`Fmu`]: an `.fmu` opened once (unpacked, model description checked for FMI 2.0 and
//!   Co-Simulation, `binaries/linux64/<modelIdentifier>.so` loaded), shared by its instances. An
//!   FMI 3.0 FMU (`fmiVersion="3.0"`, `binaries/x86_64-linux/`) is opened through its scalar view
//!   (`model_description::fmi3::ScalarView`: FMI 2.0 kinds, arrays flattened to `name[i]`), so
//!   the rest of the master treats both versions alike; see `docs/FMI3.md`.
//! - [`Slave`]: one instance, with calls by value reference and by name (an FMI 3.0 instance by
//!   the value references of its scalar view).
//! - [`SystemBuilder`] → [`System`]: components, start values and connections, by name from code
//!   or from a [`spec::SystemSpec`] (SSP, see [`ssp`]); every name is resolved once, so stepping
//!   does no lookup, hashing or allocation.
//! - [`Algorithm`]: Jacobi or Gauss-Seidel (in the [`GaussSeidel`] order), with per-component
//!   decimation (multi-rate), on an integer tick clock `t = t0 + n*h`; one executor runs either.
//! - [`Simulation`]: initialization, the run, termination; [`CsvRecorder`] /
//!   [`MemoryRecorder`] record chosen variables.
//!
//! ```no_run
//! use orchestrator::{CsvRecorder, RecordOptions, Simulation, SimulationConfig, SystemBuilder};
//! # fn main() -> Result<(), orchestrator::OrchestratorError> {
//! let system = SystemBuilder::new()
//!     .component("source", "source.fmu")
//!     .component("gain", "gain.fmu")
//!     .connect("source.y", "gain.u")
//!     .build()?;
//! let config = SimulationConfig { stop_time: Some(10.0), step_size: Some(1e-3), ..Default::default() };
//! let mut recorder = CsvRecorder::create("out.csv".as_ref(), RecordOptions::default())?;
//! Simulation::new(system, &config)?.run(&mut recorder)?;
//! # Ok(()) }
//! ```
//!
//! Architecture invariant: no `unsafe` here; every FMU call goes through `fmi2-import`.
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![allow(
    clippy::result_large_err,
    reason = "errors carry names, paths and the FMU's message for the user; they are built only \
              on the cold failure path, and an `Ok(())` costs the same whatever the error size"
)]

pub mod algorithm;
pub mod describe;
pub mod error;
pub mod fmu;
pub mod interrupt;
mod memory;
pub mod output;
pub mod record;
pub mod remote;
pub mod run;
pub mod slave;
pub mod spec;
pub mod ssp;
pub mod sweep;
pub mod system;
pub mod units;
pub mod watchdog;

pub use algorithm::{Algorithm, GaussSeidel};
pub use error::{
    BuildError, ConfigError, ErrorKind, FmuError, OrchestratorError, RecordError, SlaveError,
    StepError,
};
pub use fmu::{Fmu, LogLevel, StderrLog, VariableInfo};
pub use record::{CsvRecorder, MemoryRecorder, NoRecorder, RecordOptions, Recorder};
pub use run::{RunSummary, Simulation, SimulationConfig, default_step};
pub use slave::Slave;
pub use spec::Value;
pub use system::{
    Bond, BondReport, Clock, Connection, CouplingOptions, CouplingReport, Extrapolation, FmuSource,
    IterationMethod, LoopSolver, NonFinite, OutputEstimate, StepControl, System, SystemBuilder,
};
