//! Instantiate / simulate / free an FMU many times through the orchestrator, for leak checks:
//!
//! ```text
//! cargo build --release -p orchestrator --example lifecycle
//! valgrind --leak-check=full --error-exitcode=1 target/release/examples/lifecycle target/fmu/HydraulicRobot.fmu 1000
//! ```
//!
//! Every cycle builds a one-component system from the already opened FMU, initializes it, runs
//! `STEPS` steps, terminates and drops it (fmi2FreeInstance). Every 100 cycles the FMU itself is
//! dropped and opened again (unzip, dlopen ... dlclose, temporary directory removed).
#![forbid(unsafe_code)]

use orchestrator::{Fmu, NoRecorder, Simulation, SimulationConfig, SystemBuilder};
use std::path::PathBuf;
use std::process::ExitCode;

const STEPS: u32 = 10;

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let (Some(path), cycles) = (
        args.next().map(PathBuf::from),
        args.next().and_then(|n| n.parse::<u32>().ok()),
    ) else {
        eprintln!("usage: lifecycle FILE.fmu [CYCLES]");
        return ExitCode::from(2);
    };
    let cycles = cycles.unwrap_or(1000);
    let mut fmu = None;
    for cycle in 0..cycles {
        if cycle % 100 == 0 {
            drop(fmu.take()); // release the previous library before opening again
            match Fmu::open(&path) {
                Ok(f) => fmu = Some(f),
                Err(e) => {
                    eprintln!("lifecycle: {e}");
                    return ExitCode::from(2);
                }
            }
        }
        let Some(f) = fmu.clone() else {
            return ExitCode::FAILURE;
        };
        let step = f
            .description()
            .default_experiment
            .and_then(|e| e.step_size)
            .unwrap_or(1e-3);
        let config = SimulationConfig {
            start_time: Some(0.0),
            stop_time: Some(f64::from(STEPS) * step),
            step_size: Some(step),
            ..Default::default()
        };
        let failure = |e: &dyn std::fmt::Display| {
            eprintln!("lifecycle: cycle {cycle}: {e}");
            ExitCode::FAILURE
        };
        let system = match SystemBuilder::new().component("m", f).build() {
            Ok(system) => system,
            Err(e) => return failure(&e),
        };
        let mut simulation = match Simulation::new(system, &config) {
            Ok(simulation) => simulation,
            Err(e) => return failure(&e),
        };
        if let Err(e) = simulation.run(&mut NoRecorder) {
            return failure(&e);
        }
    }
    println!(
        "lifecycle: {cycles} instantiate/simulate/free cycles of {} done",
        path.display()
    );
    ExitCode::SUCCESS
}
