//! Per-step master overhead, 10,000 base steps, no recording, on two chains of three C FMUs:
//! the cheap test models (source -> gain -> gain, ~2.5 ns per FMU step) and three
//! Reference-FMU-sized ones (rf_vanderpol -> rf_lag -> rf_integrator, ~20 ns per FMU step, so
//! that a plain C loop costs about the 0.07 us per step of three Reference FMUs). Our Jacobi and
//! Gauss-Seidel run against a plain C loop that makes the same FMI calls in the same order
//! (benches/c_master.c, compiled here; Jacobi order and Gauss-Seidel order) and against the same
//! calls through `fmi2-import`; plus the added cost of recording every output every step to CSV.
//! Rounds interleave all loops of both systems; each prints medians over several runs, and the
//! summary the medians over the rounds, as ratios to the C loop of the same order measured in the
//! same round (and to the C Jacobi loop), with the machine load (`/proc/loadavg`) before and
//! after. Last, the initialization of chains of 100 and 1,000 components (source -> gain -> ...):
//! milliseconds and the ratio t(1000)/t(100), about 10 when initialization is linear.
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

/// A chain of three FMUs a -> b -> c (`a.y -> b.u`, `b.y -> c.u`).
#[derive(Debug, Clone, Copy)]
struct Chain {
    label: &'static str,
    models: [Model; 3],
    names: [&'static str; 3],
}

const CHEAP: Chain = Chain {
    label: "cheap chain source -> gain -> gain",
    models: [Model::Source, Model::Gain, Model::Gain],
    names: ["src", "g1", "g2"],
};

const RF_SIZED: Chain = Chain {
    label: "Reference-FMU-sized chain rf_vanderpol -> rf_lag -> rf_integrator",
    models: [Model::RfVanderpol, Model::RfLag, Model::RfIntegrator],
    names: ["vdp", "lag", "int"],
};

impl Chain {
    fn fmu(&self, dir: &Path, i: usize) -> std::path::PathBuf {
        dir.join(format!("{}.fmu", self.models[i].identifier()))
    }
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn chain(dir: &Path, algorithm: Algorithm) -> Simulation {
    chain_of(&CHEAP, dir, algorithm, STEPS)
}

fn chain_of(chain: &Chain, dir: &Path, algorithm: Algorithm, steps: u64) -> Simulation {
    let [a, b, c] = chain.names;
    let system = SystemBuilder::new()
        .component(a, chain.fmu(dir, 0))
        .component(b, chain.fmu(dir, 1))
        .component(c, chain.fmu(dir, 2))
        .connect(&format!("{a}.y"), &format!("{b}.u"))
        .connect(&format!("{b}.y"), &format!("{c}.u"))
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

/// How the benchmark drives the simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Drive {
    /// `while simulation.step()? {}`: one call per tick.
    Step,
    /// `simulation.advance(u64::MAX)`: the run loop of `Simulation::run` without recording.
    Run,
    /// [`Drive::Run`] with call tracking on, as the command line runs.
    Tracked,
}

/// µs per step of the tick loop alone (initialization excluded).
fn ours(chain: &Chain, dir: &Path, algorithm: Algorithm, drive: Drive) -> f64 {
    ours_of(chain, dir, algorithm, drive, STEPS, REPEATS)
}

fn ours_of(
    chain: &Chain,
    dir: &Path,
    algorithm: Algorithm,
    drive: Drive,
    steps: u64,
    repeats: usize,
) -> f64 {
    let runs = (0..repeats)
        .map(|repeat| {
            shift_heap(repeat);
            let mut simulation = chain_of(chain, dir, algorithm, steps);
            simulation.set_call_tracking(drive == Drive::Tracked);
            simulation.initialize().expect("init");
            let started = Instant::now();
            match drive {
                Drive::Step => while simulation.step().expect("step") {},
                Drive::Run | Drive::Tracked => {
                    assert_eq!(simulation.advance(u64::MAX).expect("run"), steps)
                }
            }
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

/// The same calls through `fmi2-import` directly (no orchestrator), in the order of `algorithm`:
/// the importer's share.
fn importer_loop(chain: &Chain, dir: &Path, algorithm: Algorithm) -> f64 {
    importer_loop_of(chain, dir, algorithm, STEPS, REPEATS)
}

fn importer_loop_of(
    chain: &Chain,
    dir: &Path,
    algorithm: Algorithm,
    steps: u64,
    repeats: usize,
) -> f64 {
    use support::{VR_U, VR_Y, raw, raw_enter};
    let runs = (0..repeats)
        .map(|repeat| {
            shift_heap(repeat);
            let stop = steps as f64 * H;
            let instance = |i: usize| raw(&chain.fmu(dir, i), chain.models[i], chain.names[i]);
            let (mut a, mut b, mut c) = (instance(0), instance(1), instance(2));
            for r in [&mut a, &mut b, &mut c] {
                raw_enter(r, 0.0, stop, &[]);
                r.instance.exit_initialization_mode().expect("exit");
            }
            let (a, b, c) = (&mut a.instance, &mut b.instance, &mut c.instance);
            let (mut s, mut y1) = ([0.0], [0.0]);
            let started = Instant::now();
            if algorithm == Algorithm::GaussSeidel {
                for n in 0..steps {
                    let t = n as f64 * H;
                    a.do_step(t, H, true).expect("step");
                    a.get_real(&[VR_Y], &mut s).expect("get");
                    b.set_real(&[VR_U], &s).expect("set");
                    b.do_step(t, H, true).expect("step");
                    b.get_real(&[VR_Y], &mut y1).expect("get");
                    c.set_real(&[VR_U], &y1).expect("set");
                    c.do_step(t, H, true).expect("step");
                }
            } else {
                for n in 0..steps {
                    let t = n as f64 * H;
                    b.set_real(&[VR_U], &s).expect("set");
                    c.set_real(&[VR_U], &y1).expect("set");
                    a.do_step(t, H, true).expect("step");
                    b.do_step(t, H, true).expect("step");
                    c.do_step(t, H, true).expect("step");
                    a.get_real(&[VR_Y], &mut s).expect("get");
                    b.get_real(&[VR_Y], &mut y1).expect("get");
                }
            }
            started.elapsed().as_secs_f64() * 1e6 / steps as f64
        })
        .collect();
    median(runs)
}

/// Moves the heap on by a different amount before each repeat of a loop, by leaking a small
/// allocation. The speed of the same calls depends on where the FMUs' instances (allocated by
/// the FMUs through `calloc`) and the master's buffers land: on this machine the plain C loop
/// runs 0.09 or 0.12-0.14 µs per step on the Reference-FMU-sized chain depending on the
/// addresses alone. The C loop leaks its instances, so each of its repeats sees other
/// addresses; without this, every repeat of a Rust loop would reuse the same freed memory and
/// measure one layout only, lucky or not. So every loop's median is over many layouts.
fn shift_heap(repeat: usize) {
    std::mem::forget(Vec::<u8>::with_capacity(48 + 80 * (repeat % 16)));
}

/// Compiles benches/c_master.c into `dir` (once per run of the benchmark).
fn compile_c_master(dir: &Path) {
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/c_master.c");
    let status = Command::new("cc")
        .args(["-O2", "-Wall", "-o"])
        .arg(dir.join("c_master"))
        .arg(&source)
        .arg("-ldl")
        .status()
        .expect("run cc");
    assert!(status.success(), "cc failed on {}", source.display());
}

fn c_loop(chain: &Chain, dir: &Path, algorithm: Algorithm) -> f64 {
    c_loop_of(chain, dir, algorithm, STEPS, REPEATS)
}

fn c_loop_of(chain: &Chain, dir: &Path, algorithm: Algorithm, steps: u64, repeats: usize) -> f64 {
    let mut command = Command::new(dir.join("c_master"));
    command
        .arg(algorithm.name())
        .arg(format!("file://{}/", dir.display()))
        .arg(steps.to_string())
        .arg(repeats.to_string());
    for model in chain.models {
        command.arg(library(model)).arg(model.guid());
    }
    let output = command.output().expect("run c_master");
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

/// The loops of one round, each with the position in [`LOOPS`] of the C loop of the same call
/// order, which its ratio is taken to: Gauss-Seidel's steps wait for each other's outputs, so
/// it is compared to a C loop that waits the same way (and also shown against the C Jacobi
/// loop, the fastest order of the same calls).
const LOOPS: [(&str, usize); 9] = [
    ("plain C loop, Jacobi order", 0),
    ("plain C loop, Gauss-Seidel order", 1),
    ("fmi2-import loop, Jacobi order", 0),
    ("fmi2-import loop, Gauss-Seidel order", 1),
    ("Jacobi, run loop (advance)", 0),
    ("Gauss-Seidel, run loop (advance)", 1),
    ("Jacobi, step() per tick", 0),
    ("Gauss-Seidel, step() per tick", 1),
    ("Jacobi + call tracking (the CLI)", 0),
];

/// One round's µs per step of each loop of [`LOOPS`] on `chain`.
fn round_of(chain: &Chain, dir: &Path) -> [f64; LOOPS.len()] {
    [
        c_loop(chain, dir, Algorithm::Jacobi),
        c_loop(chain, dir, Algorithm::GaussSeidel),
        importer_loop(chain, dir, Algorithm::Jacobi),
        importer_loop(chain, dir, Algorithm::GaussSeidel),
        ours(chain, dir, Algorithm::Jacobi, Drive::Run),
        ours(chain, dir, Algorithm::GaussSeidel, Drive::Run),
        ours(chain, dir, Algorithm::Jacobi, Drive::Step),
        ours(chain, dir, Algorithm::GaussSeidel, Drive::Step),
        ours(chain, dir, Algorithm::Jacobi, Drive::Tracked),
    ]
}

fn print_round(chain: &Chain, values: &[f64; LOOPS.len()]) {
    println!("  {}:", chain.label);
    for ((name, reference), value) in LOOPS.iter().zip(values) {
        let c = values[*reference];
        println!(
            "    {name:<38}{value:8.4} us/step   ({:.2}x its C loop, {:.2}x C Jacobi, {:+.1} ns)",
            value / c,
            value / values[0],
            (value - c) * 1e3
        );
    }
}

/// The machine load, `/proc/loadavg` (1, 5 and 15 minute averages).
fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|text| {
            text.split_whitespace()
                .take(3)
                .collect::<Vec<_>>()
                .join(" ")
        })
        .unwrap_or_else(|_| "unknown".to_owned())
}

/// A chain `src -> g1 -> ... -> g<n-1>` of `n` components, declared last to first.
fn long_chain(dir: &Path, n: usize) -> SystemBuilder {
    let source = dir.join("source.fmu");
    let gain = dir.join("gain.fmu");
    let mut builder = SystemBuilder::new();
    for g in (1..n).rev() {
        builder = builder.component(&format!("g{g}"), &gain);
    }
    builder = builder.component("src", &source).connect("src.y", "g1.u");
    for g in 2..n {
        builder = builder.connect(&format!("g{}.y", g - 1), &format!("g{g}.u"));
    }
    builder
}

/// Milliseconds of (build, `Simulation::new`, `initialize`) of an `n`-component chain, medians
/// of `repeats` runs.
fn init_scaling(dir: &Path, n: usize, algorithm: Algorithm, repeats: usize) -> [f64; 3] {
    let mut times = [Vec::new(), Vec::new(), Vec::new()];
    for _ in 0..repeats {
        let started = Instant::now();
        let system = long_chain(dir, n).build().expect("build");
        times[0].push(started.elapsed().as_secs_f64() * 1e3);
        let config = SimulationConfig {
            stop_time: Some(1.0),
            step_size: Some(H),
            algorithm,
            ..SimulationConfig::default()
        };
        let started = Instant::now();
        let mut simulation = Simulation::new(system, &config).expect("simulation");
        times[1].push(started.elapsed().as_secs_f64() * 1e3);
        let started = Instant::now();
        simulation.initialize().expect("init");
        times[2].push(started.elapsed().as_secs_f64() * 1e3);
    }
    times.map(median)
}

fn print_init_scaling(dir: &Path) {
    println!(
        "initialization of a chain of N components (source -> gain -> ...), medians of 7 runs:"
    );
    for algorithm in [Algorithm::Jacobi, Algorithm::GaussSeidel] {
        let small = init_scaling(dir, 100, algorithm, 7);
        let large = init_scaling(dir, 1000, algorithm, 7);
        for (n, [build, new, init]) in [(100, small), (1000, large)] {
            println!(
                "  {:<13} N = {n:>4}: build {build:7.2} ms, Simulation::new {new:6.2} ms, initialize {init:6.2} ms",
                algorithm.name()
            );
        }
        println!(
            "  {:<13} t(1000)/t(100): Simulation::new + initialize {:.1}, initialize {:.1}, build {:.1}",
            algorithm.name(),
            (large[1] + large[2]) / (small[1] + small[2]),
            large[2] / small[2],
            large[0] / small[0]
        );
    }
}

fn main() {
    // `cargo bench` passes `--bench`; any other argument is ignored.
    let dir = tempfile::tempdir().expect("dir");
    for model in CHEAP.models.iter().chain(&RF_SIZED.models) {
        write_fmu(dir.path(), *model);
    }
    compile_c_master(dir.path());

    // For profiling (`perf record`, `valgrind --tool=callgrind`): `ORCHESTRATOR_BENCH_PROFILE=N`
    // runs one loop once, for N steps: `ORCHESTRATOR_BENCH_LOOP=jacobi` (default),
    // `gauss-seidel` (both with `advance`), `jacobi-step`, `gauss-seidel-step` (`step()` per
    // tick), `importer`, `importer-gauss-seidel`, `c` or `c-gauss-seidel` (a child process: use `--trace-children=yes`), on
    // `ORCHESTRATOR_BENCH_SYSTEM=cheap` (default) or `rf`. `ORCHESTRATOR_BENCH_INIT=1` runs only
    // the initialization scaling.
    if let Some(steps) = std::env::var("ORCHESTRATOR_BENCH_PROFILE")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
    {
        let which = std::env::var("ORCHESTRATOR_BENCH_LOOP").unwrap_or_default();
        let chain = match std::env::var("ORCHESTRATOR_BENCH_SYSTEM").as_deref() {
            Ok("rf") => &RF_SIZED,
            _ => &CHEAP,
        };
        let us = match which.as_str() {
            "importer" => importer_loop_of(chain, dir.path(), Algorithm::Jacobi, steps, 1),
            "importer-gauss-seidel" => {
                importer_loop_of(chain, dir.path(), Algorithm::GaussSeidel, steps, 1)
            }
            "c" => c_loop_of(chain, dir.path(), Algorithm::Jacobi, steps, 1),
            "c-gauss-seidel" => c_loop_of(chain, dir.path(), Algorithm::GaussSeidel, steps, 1),
            "gauss-seidel" => ours_of(
                chain,
                dir.path(),
                Algorithm::GaussSeidel,
                Drive::Run,
                steps,
                1,
            ),
            "gauss-seidel-step" => ours_of(
                chain,
                dir.path(),
                Algorithm::GaussSeidel,
                Drive::Step,
                steps,
                1,
            ),
            "jacobi-step" => ours_of(chain, dir.path(), Algorithm::Jacobi, Drive::Step, steps, 1),
            _ => ours_of(chain, dir.path(), Algorithm::Jacobi, Drive::Run, steps, 1),
        };
        println!("{which} {us:.4} us/step over {steps} steps");
        return;
    }
    if std::env::var("ORCHESTRATOR_BENCH_INIT").is_ok() {
        print_init_scaling(dir.path());
        return;
    }
    println!("load average at start: {}", load());
    println!("two chains a -> b -> c, {STEPS} steps of {H} s, median of {REPEATS} runs per loop");
    println!("every loop makes the same 7 FMI calls per step: fmi2SetReal on b and c (1 value");
    println!("each), fmi2DoStep on a, b, c, fmi2GetReal on a and b (1 value each):");
    println!(
        "  C            benches/c_master.c: dlopen'd function pointers, values passed in place,"
    );
    println!("               statuses OR-ed and tested once per step");
    println!("  fmi2-import  the same calls through the safe `Instance` API, each status tested");
    println!(
        "  Jacobi / GS  the orchestrator's one executor over the algorithm's tick plan (published"
    );
    println!(
        "               outputs in exchange buffers, errors typed), run by `Simulation::advance`"
    );
    println!(
        "               (the loop of `run` without recording) or by one `Simulation::step` per tick"
    );
    const ROUNDS: usize = 5;
    let chains = [CHEAP, RF_SIZED];
    let mut rounds: Vec<[[f64; LOOPS.len()]; 2]> = Vec::new();
    for round in 1..=ROUNDS {
        let results = chains.map(|chain| round_of(&chain, dir.path()));
        let (plain, recorded, columns) = recording(dir.path());
        let per_value_ns = (recorded - plain) * 1e3 / columns as f64;
        println!("round {round}:");
        for (chain, values) in chains.iter().zip(&results) {
            print_round(chain, values);
        }
        println!(
            "  cheap chain, Jacobi + CSV of all {columns} outputs  {recorded:8.4} us/step   (run() without recorder {plain:.4}; +{per_value_ns:.1} ns per recorded value)"
        );
        rounds.push(results);
    }
    println!(
        "medians over {ROUNDS} rounds (µs/step; ratio to the C loop of the same order and of the same round):"
    );
    for (k, chain) in chains.iter().enumerate() {
        println!("  {}:", chain.label);
        for (l, (name, reference)) in LOOPS.iter().enumerate() {
            let us = median(rounds.iter().map(|r| r[k][l]).collect());
            let ratio = median(rounds.iter().map(|r| r[k][l] / r[k][*reference]).collect());
            let jacobi = median(rounds.iter().map(|r| r[k][l] / r[k][0]).collect());
            println!(
                "    {name:<38}{us:8.4} us/step   {ratio:.2}x its C loop   {jacobi:.2}x C Jacobi"
            );
        }
    }
    println!("load average at end: {}", load());
    print_init_scaling(dir.path());
}
