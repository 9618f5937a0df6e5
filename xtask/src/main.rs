//! `cargo xtask <command>`: the project's automation, in Rust so it needs nothing but cargo.
//!
//! - `fmu`: build both FMU crates in release and write `target/fmu/{HydraulicRobot,AdaptiveController}.fmu`
//!   plus `target/fmu/paper.ssp` (the paper's system with both FMUs inside).
//! - `paper`: `fmu`, then the paper's experiments through the orchestrator (results table, CSV, plots).
//! - `test`: everything CI runs: formatting, clippy, `fmu`, the Rust tests, and the Python
//!   cross-tool tests in a private venv that this command creates.
#![forbid(unsafe_code)]

mod fmu;
mod python;

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("fmu") => fmu::package_all().map(|_| ()),
        Some("paper") => paper(&args[1..]),
        Some("test") => test(&args[1..]),
        _ => {
            eprintln!(
                "usage: cargo xtask <fmu|paper|test>\n  fmu    build and package the FMUs into target/fmu/\n  paper  run the paper's experiments end to end (writes out/)\n  test   run every test (Rust and Python; sets up .venv)"
            );
            return std::process::ExitCode::from(2);
        }
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

/// The workspace root (the parent of this crate's manifest directory).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// Runs a command in the workspace root, echoing it, and fails if it fails.
pub fn run(cmd: &mut Command) -> Result<()> {
    eprintln!("xtask: $ {}", display(cmd));
    let status = cmd
        .current_dir(root())
        .status()
        .with_context(|| format!("cannot start {}", display(cmd)))?;
    if !status.success() {
        bail!("`{}` failed with {status}", display(cmd));
    }
    Ok(())
}

fn display(cmd: &Command) -> String {
    std::iter::once(cmd.get_program().to_string_lossy().into_owned())
        .chain(cmd.get_args().map(|a| a.to_string_lossy().into_owned()))
        .collect::<Vec<_>>()
        .join(" ")
}

fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}

fn paper(args: &[String]) -> Result<()> {
    fmu::package_all()?;
    let mut cmd = cargo();
    cmd.args(["run", "--release", "--quiet", "-p", "paper", "--"])
        .args(args);
    run(&mut cmd)
}

fn test(args: &[String]) -> Result<()> {
    let quick = args.iter().any(|a| a == "--no-lint");
    if !quick {
        run(cargo().args(["fmt", "--all", "--", "--check"]))?;
        run(cargo().args([
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ]))?;
    }
    fmu::package_all()?;
    run(cargo().args(["test", "--workspace", "--release"]))?;
    python::run_tests()
}
