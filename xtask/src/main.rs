//! `cargo xtask <command>`: the project's automation, in Rust so it needs nothing but cargo.
//!
//! - `fmu`: build the FMU crates (profile `fmu-release`: stripped) and write the five FMUs to
//!   `target/fmu/`, the systems `{paper,split,openloop,split_paper}.ssp` with their FMUs inside, and
//!   the FMI 3.0 plant, controller and voltage source with `paper.ssp` and `openloop.ssp` to
//!   `target/fmu/fmi3/`. Fails if an FMU's modelDescription.xml differs from the committed
//!   `modelDescription/generated/<Model>.xml` (`fmi3/<Model>.xml`); `fmu --bless` rewrites the
//!   committed copies instead.
//! - `paper`: `fmu`, then the paper's experiments through the orchestrator (results table, CSV, plots).
//! - `cosim`: `fmu`, then the co-simulation study of the split plant (every master scheme against
//!   the monolithic reference; writes docs/COSIM.md and its figures).
//! - `tidy`: the repository's invariants (dependency directions, `unsafe`, MSRV, paths, links).
//! - `miri`: only the export layer's tests under Miri (fails if Miri cannot be had).
//! - `pytest [ARGS]`: only the Python suite (venv, the `hydroarm` wheel, foreign FMUs, then pytest
//!   with ARGS).
//! - `wheel`: build the Python package `hydroarm` (`python/`) as an abi3 wheel into
//!   `target/wheels/` and install it into `.venv`.
//! - `test`: everything CI runs, in order: tidy, formatting, clippy, rustdoc with warnings denied, the
//!   fuzz targets' build, `fmu`, the Rust tests (`--no-fail-fast`), the export layer's tests under
//!   Miri (nightly; installed with rustup if missing, and if it cannot be had the step says so in
//!   capitals and in the summary), and the Python cross-tool tests in a private venv that this
//!   command creates. Every step runs even if an earlier one failed
//!   (except the tests when packaging failed), and a summary lists each step's result and time.
//!   `--no-lint` skips formatting, clippy, rustdoc and the fuzz build.
#![forbid(unsafe_code)]

mod fmu;
mod python;
mod tidy;

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("fmu") => match &args[1..] {
            [] => fmu::package_all(fmu::Committed::Check).map(|_| ()),
            [flag] if flag == "--bless" => fmu::package_all(fmu::Committed::Bless).map(|_| ()),
            _ => Err(anyhow::anyhow!("usage: cargo xtask fmu [--bless]")),
        },
        Some("paper") => paper(&args[1..]),
        Some("cosim") => cosim(&args[1..]),
        Some("tidy") => tidy::run(),
        Some("pytest") => python::run_pytest(&args[1..]),
        Some("wheel") => python::wheel(),
        Some("test") => test(&args[1..]),
        Some("miri") => miri().and_then(|done| match done {
            Done::Ran => Ok(()),
            Done::Unavailable(why) => Err(anyhow::anyhow!(why)),
        }),
        _ => {
            eprintln!(
                "usage: cargo xtask <fmu|paper|cosim|tidy|pytest|wheel|miri|test>\n  fmu [--bless]      build and package the FMUs into target/fmu/ (--bless: rewrite modelDescription/generated/)\n  paper              run the paper's experiments end to end (writes out/)\n  cosim [--quick]    the co-simulation study of the split plant (writes docs/COSIM.md)\n  tidy               check the repository's invariants\n  pytest [ARGS]      only the Python suite (pytest ARGS, default tests/; needs `fmu` and the release orchestrator)\n  wheel              build the Python package hydroarm into target/wheels/ and install it into .venv\n  miri               the export layer's tests under Miri (nightly)\n  test [--no-lint]   run every gate and test (Rust and Python; sets up .venv)"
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
    fmu::package_all(fmu::Committed::Check)?;
    let mut cmd = cargo();
    cmd.args(["run", "--release", "--quiet", "-p", "paper", "--"])
        .args(args);
    run(&mut cmd)
}

fn cosim(args: &[String]) -> Result<()> {
    fmu::package_all(fmu::Committed::Check)?;
    let mut cmd = cargo();
    cmd.args([
        "run",
        "--release",
        "--quiet",
        "-p",
        "paper",
        "--bin",
        "cosim",
        "--",
    ])
    .args(args);
    run(&mut cmd)
}

/// The steps of `cargo xtask test`, in order; `lint` steps are skipped by `--no-lint`.
fn test(args: &[String]) -> Result<()> {
    if let Some(other) = args.iter().find(|a| *a != "--no-lint") {
        bail!("usage: cargo xtask test [--no-lint] (unknown argument {other})");
    }
    let lint = !args.iter().any(|a| a == "--no-lint");
    type Step = (&'static str, bool, fn() -> Result<Done>);
    let steps: [Step; 9] = [
        ("tidy", false, || tidy::run().map(|()| Done::Ran)),
        ("fmt", true, || {
            ran(cargo().args(["fmt", "--all", "--", "--check"]))
        }),
        ("clippy", true, || {
            ran(cargo().args([
                "clippy",
                "--workspace",
                "--all-targets",
                "--",
                "-D",
                "warnings",
            ]))
        }),
        ("doc", true, || {
            ran(cargo()
                .args(["doc", "--workspace", "--no-deps"])
                .env("RUSTDOCFLAGS", "-D warnings"))
        }),
        ("fuzz build", true, || fuzz_build().map(|()| Done::Ran)),
        ("package", false, || {
            fmu::package_all(fmu::Committed::Check).map(|_| Done::Ran)
        }),
        ("rust tests", false, || {
            // Every test binary runs even if an earlier one failed, so one CI log shows all failures.
            ran(cargo().args(["test", "--workspace", "--release", "--no-fail-fast"]))
        }),
        ("miri", false, miri),
        ("python tests", false, || {
            python::run_tests().map(|()| Done::Ran)
        }),
    ];
    let started = Instant::now();
    let selected: Vec<&Step> = steps.iter().filter(|(_, l, _)| lint || !l).collect();
    let mut outcomes: Vec<(&str, String)> = Vec::new();
    let mut failed = Vec::new();
    for (i, (name, _, step)) in selected.iter().enumerate() {
        eprintln!("\nxtask: ==== [{}/{}] {name} ====", i + 1, selected.len());
        // The tests run on the packaged FMUs: without them they can only fail for that reason.
        if failed.contains(&"package") && name.ends_with("tests") {
            eprintln!("xtask: ==== {name}: skipped (packaging failed) ====");
            outcomes.push((name, "skipped".into()));
            continue;
        }
        let t = Instant::now();
        let result = step();
        let secs = t.elapsed().as_secs_f64();
        match result {
            Ok(Done::Ran) => {
                eprintln!("xtask: ==== {name}: ok in {secs:.1} s ====");
                outcomes.push((name, format!("ok {secs:.0} s")));
            }
            Ok(Done::Unavailable(why)) => {
                eprintln!("xtask: ==== {name}: NOT RUN: {why} ====");
                outcomes.push((name, "NOT RUN (unavailable)".into()));
            }
            Err(e) => {
                eprintln!("xtask: ==== {name}: FAILED after {secs:.1} s: {e:#} ====");
                outcomes.push((name, format!("FAILED {secs:.0} s")));
                failed.push(*name);
            }
        }
    }
    let summary: Vec<String> = outcomes.iter().map(|(n, o)| format!("{n}: {o}")).collect();
    eprintln!(
        "\nxtask: {} in {:.0} s ({})",
        if failed.is_empty() {
            "all steps passed"
        } else {
            "some steps failed"
        },
        started.elapsed().as_secs_f64(),
        summary.join(", ")
    );
    if !failed.is_empty() {
        bail!("failed: {}", failed.join(", "));
    }
    Ok(())
}

/// How a step of `cargo xtask test` that did not fail ended.
enum Done {
    Ran,
    /// The step's tool cannot be had on this machine (said loudly, listed in the summary).
    Unavailable(String),
}

fn ran(cmd: &mut Command) -> Result<Done> {
    run(cmd).map(|()| Done::Ran)
}

/// The export layer's tests under Miri, which checks the FFI shims for undefined behaviour
/// (docs/RELIABILITY.md §6). Miri needs the nightly toolchain; rustup adds the component if it
/// can. Where it cannot (no nightly, no network), this is not a pass: the step reports itself as
/// not run, in capitals here and in the summary, and RELIABILITY.md has the last clean run.
fn miri() -> Result<Done> {
    let available = || {
        Command::new("cargo")
            .args(["+nightly", "miri", "--version"])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if !available() {
        eprintln!(
            "xtask: Miri is missing; trying `rustup component add --toolchain nightly miri rust-src`"
        );
        let _ = Command::new("rustup")
            .args([
                "component",
                "add",
                "--toolchain",
                "nightly",
                "miri",
                "rust-src",
            ])
            .status();
    }
    if !available() {
        let why = "MIRI IS NOT AVAILABLE ON THIS MACHINE (needs the nightly toolchain with the miri and rust-src components): THE FFI SHIMS WERE NOT CHECKED FOR UNDEFINED BEHAVIOUR; docs/RELIABILITY.md section 6 records the last clean run".to_string();
        eprintln!("\nxtask: ********************************************************************");
        eprintln!("xtask: {why}");
        eprintln!("xtask: ********************************************************************\n");
        return Ok(Done::Unavailable(why));
    }
    // `--lib --tests`: the cdylib example cannot be built by Miri. Plain `cargo` (not $CARGO,
    // which is the stable cargo running xtask) so that `+nightly` is honoured by rustup's proxy.
    ran(Command::new("cargo").args([
        "+nightly",
        "miri",
        "test",
        "-p",
        "fmi2-export",
        "--lib",
        "--tests",
    ]))
}

/// Builds the fuzz targets (their own workspace under `fuzz/`) with the stable toolchain.
/// A plain `cargo build` compiles and links them against libfuzzer-sys (which builds libFuzzer from
/// source with the C++ compiler), so this needs neither cargo-fuzz nor nightly; fuzzing itself
/// (`cargo +nightly fuzz run`, docs/RELIABILITY.md) additionally instruments the code. The artifacts
/// go under `target/` (not `fuzz/target/`, which nothing ignores).
fn fuzz_build() -> Result<()> {
    let target_dir = root().join("target").join("fuzz");
    run(cargo()
        .args([
            "build",
            "--manifest-path",
            "fuzz/Cargo.toml",
            "--bins",
            "--target-dir",
        ])
        .arg(target_dir))
}
