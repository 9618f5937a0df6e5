//! Per-step master overhead on a chain of three cheap C FMUs (source -> gain -> gain),
//! 10,000 base steps, no recording: our Jacobi and Gauss-Seidel against a plain C loop that
//! makes the same FMI calls (benches/c_master.c, compiled here), and the added cost of
//! recording every output every step to CSV. Prints medians over several repeats.
//!
//! Run: `cargo bench -p orchestrator --bench master_overhead`.

#[path = "../tests/support/mod.rs"]
mod support;

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use orchestrator::{
    Algorithm, CsvRecorder, NoRecorder, RecordOptions, Simulation, SimulationConfig, SystemBuilder,
};
use support::{Model, library, write_fmu};

const STEPS: u64 = 10_000;
const H: f64 = 1e-3;
const REPEATS: usize = 31;

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn chain(dir: &Path, algorithm: Algorithm) -> Simulation {
    chain_of(dir, algorithm, STEPS)
}

fn chain_of(dir: &Path, algorithm: Algorithm, steps: u64) -> Simulation {
    let system = SystemBuilder::new()
        .component("src", dir.join("source.fmu"))
        .component("g1", dir.join("gain.fmu"))
        .component("g2", dir.join("gain.fmu"))
        .connect("src.y", "g1.u")
        .connect("g1.y", "g2.u")
        .build()
        .expect("build");
    let config = SimulationConfig {
        stop_time: Some(steps as f64 * H),
        step_size: Some(H),
        algorithm,
        ..SimulationConfig::default()
    };
    Simulation::new(system, &config).expect("simulation")
}

/// µs per step of the tick loop alone (initialization excluded).
fn ours(dir: &Path, algorithm: Algorithm) -> f64 {
    ours_of(dir, algorithm, STEPS, REPEATS)
}

fn ours_of(dir: &Path, algorithm: Algorithm, steps: u64, repeats: usize) -> f64 {
    let runs = (0..repeats)
        .map(|_| {
            let mut simulation = chain_of(dir, algorithm, steps);
            simulation.initialize().expect("init");
            let started = Instant::now();
            while simulation.step().expect("step") {}
            started.elapsed().as_secs_f64() * 1e6 / steps as f64
        })
        .collect();
    median(runs)
}

/// µs per step of whole runs (initialization + loop) without and with CSV recording of every
/// output; returns (without, with, recorded values per row).
fn recording(dir: &Path) -> (f64, f64, usize) {
    let csv = dir.join("bench.csv");
    let mut plain = Vec::new();
    let mut recorded = Vec::new();
    let mut columns = 0;
    for _ in 0..REPEATS {
        let mut simulation = chain(dir, Algorithm::Jacobi);
        simulation.initialize().expect("init");
        let started = Instant::now();
        simulation.run(&mut NoRecorder).expect("run");
        plain.push(started.elapsed().as_secs_f64() * 1e6 / STEPS as f64);

        let mut simulation = chain(dir, Algorithm::Jacobi);
        simulation.initialize().expect("init");
        let mut recorder = CsvRecorder::create(&csv, RecordOptions::default()).expect("csv");
        let started = Instant::now();
        simulation.run(&mut recorder).expect("run");
        recorded.push(started.elapsed().as_secs_f64() * 1e6 / STEPS as f64);
        columns = recorder.columns().len();
    }
    (median(plain), median(recorded), columns)
}

/// The same calls through `fmi2-import` directly (no orchestrator): the importer's share.
fn importer_loop(dir: &Path) -> f64 {
    importer_loop_of(dir, STEPS, REPEATS)
}

fn importer_loop_of(dir: &Path, steps: u64, repeats: usize) -> f64 {
    use support::{VR_U, VR_Y, raw, raw_enter};
    let runs = (0..repeats)
        .map(|_| {
            let stop = steps as f64 * H;
            let mut src = raw(&dir.join("source.fmu"), Model::Source, "src");
            let mut g1 = raw(&dir.join("gain.fmu"), Model::Gain, "g1");
            let mut g2 = raw(&dir.join("gain.fmu"), Model::Gain, "g2");
            for r in [&mut src, &mut g1, &mut g2] {
                raw_enter(r, 0.0, stop, &[]);
                r.instance.exit_initialization_mode().expect("exit");
            }
            let (mut s, mut y1) = ([0.0], [0.0]);
            let started = Instant::now();
            for n in 0..steps {
                let t = n as f64 * H;
                g1.instance.set_real(&[VR_U], &s).expect("set");
                g2.instance.set_real(&[VR_U], &y1).expect("set");
                src.instance.do_step(t, H, true).expect("step");
                g1.instance.do_step(t, H, true).expect("step");
                g2.instance.do_step(t, H, true).expect("step");
                src.instance.get_real(&[VR_Y], &mut s).expect("get");
                g1.instance.get_real(&[VR_Y], &mut y1).expect("get");
            }
            started.elapsed().as_secs_f64() * 1e6 / steps as f64
        })
        .collect();
    median(runs)
}

fn c_loop(dir: &Path) -> f64 {
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/c_master.c");
    let binary = dir.join("c_master");
    let status = Command::new("cc")
        .args(["-O2", "-Wall", "-o"])
        .arg(&binary)
        .arg(&source)
        .arg("-ldl")
        .status()
        .expect("run cc");
    assert!(status.success(), "cc failed on {}", source.display());
    let output = Command::new(&binary)
        .arg(library(Model::Source))
        .arg(library(Model::Gain))
        .arg(format!("file://{}/", dir.display()))
        .arg(STEPS.to_string())
        .arg(REPEATS.to_string())
        .output()
        .expect("run c_master");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let runs = String::from_utf8_lossy(&output.stdout)
        .lines()
        .filter_map(|line| line.trim().parse().ok())
        .collect();
    median(runs)
}

fn main() {
    // `cargo bench` passes `--bench`; any other argument is ignored.
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Source);
    write_fmu(dir.path(), Model::Gain);

    // For profiling (`perf record`, `valgrind --tool=callgrind`): `ORCHESTRATOR_BENCH_PROFILE=N`
    // runs one loop once, for N steps: `ORCHESTRATOR_BENCH_LOOP=jacobi` (default),
    // `gauss-seidel` or `importer`.
    if let Some(steps) = std::env::var("ORCHESTRATOR_BENCH_PROFILE")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
    {
        let which = std::env::var("ORCHESTRATOR_BENCH_LOOP").unwrap_or_default();
        let us = match which.as_str() {
            "importer" => importer_loop_of(dir.path(), steps, 1),
            "gauss-seidel" => ours_of(dir.path(), Algorithm::GaussSeidel, steps, 1),
            _ => ours_of(dir.path(), Algorithm::Jacobi, steps, 1),
        };
        println!("{which} {us:.4} us/step over {steps} steps");
        return;
    }
    println!("chain source -> gain -> gain, {STEPS} steps of {H} s, median of {REPEATS} runs");
    println!("every loop makes the same 7 FMI calls per step: fmi2SetReal on g1 and g2 (1 value");
    println!("each), fmi2DoStep on src, g1, g2, fmi2GetReal on src and g1 (1 value each):");
    println!(
        "  C            benches/c_master.c: dlopen'd function pointers, values passed in place,"
    );
    println!("               statuses OR-ed and tested once per step");
    println!("  fmi2-import  the same calls through the safe `Instance` API, each status tested");
    println!("  Jacobi / GS  `Simulation::step` of the orchestrator: plan executor, published");
    println!("               outputs in exchange buffers, decimation bookkeeping, errors typed");
    const ROUNDS: usize = 5;
    let mut ratios = [const { Vec::new() }; 3];
    for round in 1..=ROUNDS {
        let c = c_loop(dir.path());
        let importer = importer_loop(dir.path());
        let jacobi = ours(dir.path(), Algorithm::Jacobi);
        let gauss_seidel = ours(dir.path(), Algorithm::GaussSeidel);
        let (plain, recorded, columns) = recording(dir.path());
        let per_value_ns = (recorded - plain) * 1e3 / columns as f64;
        for (ratio, value) in ratios.iter_mut().zip([importer, jacobi, gauss_seidel]) {
            ratio.push(value / c);
        }
        println!("round {round}:");
        println!("  plain C loop (same FMI calls)   {c:8.4} us/step");
        println!(
            "  fmi2-import loop (same calls)   {importer:8.4} us/step   ({:.2}x C, +{:.1} ns)",
            importer / c,
            (importer - c) * 1e3
        );
        println!(
            "  orchestrator Jacobi             {jacobi:8.4} us/step   ({:.2}x C, +{:.1} ns)",
            jacobi / c,
            (jacobi - c) * 1e3
        );
        println!(
            "  orchestrator Gauss-Seidel       {gauss_seidel:8.4} us/step   ({:.2}x C, +{:.1} ns)",
            gauss_seidel / c,
            (gauss_seidel - c) * 1e3
        );
        println!(
            "  Jacobi + CSV of all {columns} outputs  {recorded:8.4} us/step   (run() without recorder {plain:.4}; +{per_value_ns:.1} ns per recorded value)"
        );
    }
    let [importer, jacobi, gauss_seidel] = ratios.map(median);
    println!(
        "median over {ROUNDS} rounds of the ratio to C: fmi2-import {importer:.2}x, \
         Jacobi {jacobi:.2}x, Gauss-Seidel {gauss_seidel:.2}x"
    );
}
