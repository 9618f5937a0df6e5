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
    let system = SystemBuilder::new()
        .component("src", dir.join("source.fmu"))
        .component("g1", dir.join("gain.fmu"))
        .component("g2", dir.join("gain.fmu"))
        .connect("src.y", "g1.u")
        .connect("g1.y", "g2.u")
        .build()
        .expect("build");
    let config = SimulationConfig {
        stop_time: Some(STEPS as f64 * H),
        step_size: Some(H),
        algorithm,
        ..SimulationConfig::default()
    };
    Simulation::new(system, &config).expect("simulation")
}

/// µs per step of the tick loop alone (initialization excluded).
fn ours(dir: &Path, algorithm: Algorithm) -> f64 {
    let runs = (0..REPEATS)
        .map(|_| {
            let mut simulation = chain(dir, algorithm);
            simulation.initialize().expect("init");
            let started = Instant::now();
            while simulation.step().expect("step") {}
            started.elapsed().as_secs_f64() * 1e6 / STEPS as f64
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
    use support::{VR_U, VR_Y, raw, raw_enter};
    let runs = (0..REPEATS)
        .map(|_| {
            let stop = STEPS as f64 * H;
            let mut src = raw(&dir.join("source.fmu"), Model::Source, "src");
            let mut g1 = raw(&dir.join("gain.fmu"), Model::Gain, "g1");
            let mut g2 = raw(&dir.join("gain.fmu"), Model::Gain, "g2");
            for r in [&mut src, &mut g1, &mut g2] {
                raw_enter(r, 0.0, stop, &[]);
                r.instance.exit_initialization_mode().expect("exit");
            }
            let (mut s, mut y1) = ([0.0], [0.0]);
            let started = Instant::now();
            for n in 0..STEPS {
                let t = n as f64 * H;
                g1.instance.set_real(&[VR_U], &s).expect("set");
                g2.instance.set_real(&[VR_U], &y1).expect("set");
                src.instance.do_step(t, H, true).expect("step");
                g1.instance.do_step(t, H, true).expect("step");
                g2.instance.do_step(t, H, true).expect("step");
                src.instance.get_real(&[VR_Y], &mut s).expect("get");
                g1.instance.get_real(&[VR_Y], &mut y1).expect("get");
            }
            started.elapsed().as_secs_f64() * 1e6 / STEPS as f64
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

    // For profiling: `ORCHESTRATOR_BENCH_PROFILE=1` runs only the Jacobi loop, for a while.
    if std::env::var_os("ORCHESTRATOR_BENCH_PROFILE").is_some() {
        for _ in 0..20 {
            println!("jacobi {:.4} us/step", ours(dir.path(), Algorithm::Jacobi));
        }
        return;
    }
    println!("chain source -> gain -> gain, {STEPS} steps of {H} s, median of {REPEATS} runs");
    for round in 1..=3 {
        let c = c_loop(dir.path());
        let importer = importer_loop(dir.path());
        let jacobi = ours(dir.path(), Algorithm::Jacobi);
        let gauss_seidel = ours(dir.path(), Algorithm::GaussSeidel);
        let (plain, recorded, columns) = recording(dir.path());
        let per_value_ns = (recorded - plain) * 1e3 / columns as f64;
        println!("round {round}:");
        println!("  plain C loop (same FMI calls)   {c:8.4} us/step");
        println!(
            "  fmi2-import loop (same calls)   {importer:8.4} us/step   ({:.2}x C)",
            importer / c
        );
        println!(
            "  orchestrator Jacobi             {jacobi:8.4} us/step   ({:.2}x C)",
            jacobi / c
        );
        println!(
            "  orchestrator Gauss-Seidel       {gauss_seidel:8.4} us/step   ({:.2}x C)",
            gauss_seidel / c
        );
        println!(
            "  Jacobi + CSV of all {columns} outputs  {recorded:8.4} us/step   (run() without recorder {plain:.4}; +{per_value_ns:.1} ns per recorded value)"
        );
    }
}
