//! `cosim [--split SSP] [--reference SSP] [--docs DIR] [--out DIR] [--stop S] [--jobs N]
//! [--quick]`: the co-simulation study of the split plant (see `paper::cosim`). `cargo xtask
//! cosim` runs it from the repository root after packaging the FMUs.
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use paper::cosim::{self, CosimOptions, Scheme};

/// The split plant against the monolithic one: error against cost for every master scheme.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    /// The split system (`cargo xtask fmu` writes it).
    #[arg(long, default_value = "target/fmu/split_paper.ssp")]
    split: PathBuf,
    /// The monolithic reference system.
    #[arg(long, default_value = "target/fmu/paper.ssp")]
    reference: PathBuf,
    /// Where COSIM.md and figures/ go (the committed docs/); not written with --quick.
    #[arg(long, default_value = "docs")]
    docs: PathBuf,
    /// Where the per-run table with wall times goes.
    #[arg(long, default_value = "out/cosim")]
    out: PathBuf,
    /// Stop time (s).
    #[arg(long, default_value_t = 2.6)]
    stop: f64,
    /// Worker threads (default: one per core).
    #[arg(long)]
    jobs: Option<usize>,
    /// Three steps and two tolerances only; writes to --out, not to docs.
    #[arg(long)]
    quick: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let options = CosimOptions {
        split: cli.split,
        reference: cli.reference,
        docs: cli.docs,
        out: cli.out,
        stop: cli.stop,
        jobs: cli
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
    };
    let plan = cosim::plan(cli.quick);
    let total = plan.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let outcome = cosim::run_all(&options, &plan, &|point| {
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        let what = match point.scheme {
            Scheme::Controlled(tol) => format!("tolerance {tol:e}"),
            _ => format!("step {}", point.step),
        };
        eprintln!(
            "[{n}/{total}] {:<40} {:<18} {:>8} steps  q error {:.2e}{}",
            point.scheme.family(),
            what,
            point.steps,
            point.error_q,
            if point.stable { "" } else { "  unstable" }
        );
    });
    let (_, points) = match outcome {
        Ok(done) => done,
        Err(error) => {
            eprintln!("error: {error}");
            return ExitCode::FAILURE;
        }
    };
    let write = |path: PathBuf, text: String| -> Result<(), String> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))
    };
    let result = (|| -> Result<(), String> {
        write(options.out.join("runs.md"), cosim::timings(&points))?;
        let target = if cli.quick {
            options.out.clone()
        } else {
            options.docs.clone()
        };
        let figures =
            cosim::figures(&points, &target.join("figures")).map_err(|e| e.to_string())?;
        write(
            target.join("COSIM.md"),
            cosim::markdown(&points, options.stop, &figures),
        )?;
        println!("{}", cosim::timings(&points));
        let verdict = cosim::verdict(&points);
        match verdict.ratio {
            Some(ratio) => println!(
                "error-controlled master: {ratio:.1}x fewer communication steps than the best fixed-step scheme at {:e} rad; {} written",
                cosim::GOAL_ERROR,
                target.join("COSIM.md").display()
            ),
            None => println!(
                "no pair of runs reached {:e} rad; {} written",
                cosim::GOAL_ERROR,
                target.join("COSIM.md").display()
            ),
        }
        Ok(())
    })();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
