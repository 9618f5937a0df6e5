//! `cosim [--fmu-dir DIR] [--docs DIR] [--out DIR] [--stop S] [--jobs N] [--quick]`: the co-simulation study of the split plant (see `paper::cosim`). `cargo xtask
//! cosim` runs it from the repository root after packaging the FMUs.
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use paper::cosim::{self, Benchmark, CosimOptions, Section};

/// The split plant against the monolithic one: error against cost for every master scheme.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    /// Where `cargo xtask fmu` put split.ssp, openloop.ssp, split_paper.ssp and paper.ssp.
    #[arg(long, default_value = "target/fmu")]
    fmu_dir: PathBuf,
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
    /// Only the schemes whose family name contains this text (e.g. `Newton`); writes to
    /// --out, not to docs.
    #[arg(long, value_name = "TEXT")]
    only: Option<String>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let options = CosimOptions {
        fmu_dir: cli.fmu_dir,
        docs: cli.docs,
        out: cli.out,
        stop: cli.stop,
        jobs: cli
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
    };
    let target = if cli.quick || cli.only.is_some() {
        options.out.clone()
    } else {
        options.docs.clone()
    };
    let mut sections = Vec::new();
    for benchmark in Benchmark::ALL {
        let mut plan = cosim::plan(benchmark, cli.quick);
        if let Some(only) = &cli.only {
            plan.retain(|(scheme, _)| scheme.family().contains(only.as_str()));
        }
        let total = plan.len();
        let done = std::sync::atomic::AtomicUsize::new(0);
        let outcome = cosim::run_all(&options, benchmark, &plan, &|point| {
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            let what = match point.scheme.tolerance() {
                Some(tol) => format!("tolerance {tol:e}"),
                None => format!("step {}", point.step),
            };
            eprintln!(
                "{} [{n}/{total}] {:<40} {:<18} {:>8} steps  q error {:.2e}{}",
                benchmark.slug(),
                point.scheme.family(),
                what,
                point.steps,
                point.error_q,
                if point.stable { "" } else { "  unstable" }
            );
        });
        let points = match outcome {
            Ok(points) => points,
            Err(error) => {
                eprintln!("error: {error}");
                return ExitCode::FAILURE;
            }
        };
        let figures = match cosim::figures(benchmark, &points, &target.join("figures")) {
            Ok(figures) => figures,
            Err(error) => {
                eprintln!("error: {error}");
                return ExitCode::FAILURE;
            }
        };
        println!("{}\n{}", benchmark.title(), cosim::timings(&points));
        let verdict = cosim::verdict(&points);
        match verdict.ratio {
            Some(ratio) => println!(
                "error-controlled master: {ratio:.1}x fewer communication steps than the best fixed-step scheme at {:e} rad\n",
                cosim::GOAL_ERROR
            ),
            None => println!("no pair of runs reached {:e} rad\n", cosim::GOAL_ERROR),
        }
        sections.push(Section {
            benchmark,
            points,
            figures,
        });
    }
    let path = target.join("COSIM.md");
    let result = std::fs::create_dir_all(&target)
        .and_then(|()| std::fs::write(&path, cosim::markdown(&sections, options.stop)))
        .map(|()| println!("{} written", path.display()))
        .map_err(|e| format!("{}: {e}", path.display()));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
