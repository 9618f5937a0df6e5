//! What a component in a host process costs per step, measured in one run as ratios to the same
//! system in-process: the cheap chain source -> gain -> gain (the FMUs cost nanoseconds, so the
//! difference is the link) and the paper run (plant and controller, the 1300 steps of the
//! paper's 2.6 s). Placements: in-process, a local host over shared memory, a local host over a
//! Unix socket, and a host behind `orchestrator serve` on loopback TCP, each for every component;
//! for the paper also the plant alone over shared memory (the FMU one would isolate: two
//! processes, not three, on a machine of two cores). Each figure is the median over rounds that interleave
//! the placements; the machine load (`/proc/loadavg`) is printed before and after.
//!
//! Run: `cargo bench -p orchestrator --bench isolation`.

#[path = "../tests/support/mod.rs"]
mod support;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Instant;

use orchestrator::remote::{HostOptions, LocalLink, Placement};
use orchestrator::{Algorithm, Simulation, SimulationConfig, SystemBuilder};
use support::{Model, write_fmu};

const ROUNDS: usize = 5;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Where {
    InProcess,
    Shm,
    Socket,
    Tcp,
    /// One component (the paper's plant) in a host over shared memory, the others in-process.
    ShmOne(&'static str),
}

impl Where {
    const ALL: [Where; 4] = [Where::InProcess, Where::Shm, Where::Socket, Where::Tcp];

    fn label(self) -> String {
        match self {
            Where::InProcess => "in-process".to_owned(),
            Where::Shm => "host, shared memory".to_owned(),
            Where::Socket => "host, Unix socket".to_owned(),
            Where::Tcp => "remote, loopback TCP".to_owned(),
            Where::ShmOne(name) => format!("{name} only, shared memory"),
        }
    }

    /// How many components it puts in hosts, of a system of `components`.
    fn hosted(self, components: usize) -> usize {
        match self {
            Where::InProcess => 0,
            Where::ShmOne(_) => 1,
            _ => components,
        }
    }

    fn apply(self, builder: SystemBuilder, address: &str) -> SystemBuilder {
        let (placement, link) = match self {
            Where::InProcess => (Placement::InProcess, LocalLink::SharedMemory),
            Where::Shm => (Placement::Process, LocalLink::SharedMemory),
            Where::Socket => (Placement::Process, LocalLink::Socket),
            Where::Tcp => (Placement::Remote(address.to_owned()), LocalLink::Socket),
            Where::ShmOne(name) => {
                return builder
                    .default_placement(Placement::InProcess)
                    .placement(name, Placement::Process)
                    .host_options(HostOptions::default());
            }
        };
        builder
            .default_placement(placement)
            .host_options(HostOptions {
                local_link: link,
                ..HostOptions::default()
            })
    }
}

/// Seconds for `steps` steps of `builder`'s system (initialization and teardown excluded).
fn timed(builder: SystemBuilder, step: f64, steps: u64, algorithm: Algorithm) -> f64 {
    let system = builder.build().expect("build");
    let config = SimulationConfig {
        start_time: Some(0.0),
        stop_time: Some(step * steps as f64),
        step_size: Some(step),
        algorithm,
        tolerance: None,
    };
    let mut simulation = Simulation::new(system, &config).expect("simulation");
    simulation.initialize().expect("initialize");
    let started = Instant::now();
    let done = simulation.advance(steps).expect("advance");
    let seconds = started.elapsed().as_secs_f64();
    assert_eq!(done, steps);
    seconds
}

fn chain(dir: &Path) -> SystemBuilder {
    SystemBuilder::new()
        .component("src", write_fmu(dir, Model::Source))
        .component("g1", write_fmu(dir, Model::Gain))
        .component("g2", write_fmu(dir, Model::Gain))
        .connect("src.y", "g1.u")
        .connect("g1.y", "g2.u")
}

fn paper(ssp: &Path) -> (SystemBuilder, orchestrator::ssp::SspArchive) {
    let (spec, archive) = orchestrator::ssp::read_system(ssp).expect("paper.ssp");
    (
        SystemBuilder::from_spec(&spec),
        archive.expect("an .ssp is an archive"),
    )
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".to_owned())
}

fn serve() -> (Child, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_orchestrator"))
        .args(["serve", "--listen", "127.0.0.1:0"])
        .stderr(Stdio::piped())
        .spawn()
        .expect("serve");
    let mut lines = BufReader::new(child.stderr.take().expect("stderr")).lines();
    let first = lines.next().expect("line").expect("utf-8");
    let address = first
        .strip_prefix("serve: listening on ")
        .expect("address")
        .to_owned();
    std::thread::spawn(move || for _ in lines {});
    (child, address)
}

fn main() {
    let dir = tempfile::tempdir().expect("dir");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let ssp = root.join("target/fmu/paper.ssp");
    assert!(
        ssp.exists(),
        "{} is missing: run `cargo xtask fmu` first",
        ssp.display()
    );
    let (mut server, address) = serve();
    println!("load before: {}", load());
    const CHAIN_STEPS: u64 = 20_000;
    // The paper's run: 2.6 s of 2 ms steps (a longer run adds steps of an arm at rest, which
    // cost the plant far less).
    const PAPER_STEPS: u64 = 1_300;
    let paper_places: Vec<Where> = Where::ALL
        .into_iter()
        .chain([Where::ShmOne("plant")])
        .collect();
    let mut chain_times = vec![Vec::new(); Where::ALL.len()];
    let mut paper_times = vec![Vec::new(); paper_places.len()];
    for _ in 0..ROUNDS {
        for (i, place) in Where::ALL.iter().enumerate() {
            chain_times[i].push(timed(
                place.apply(chain(dir.path()), &address),
                1e-3,
                CHAIN_STEPS,
                Algorithm::Jacobi,
            ));
        }
        for (i, place) in paper_places.iter().enumerate() {
            let (builder, _archive) = paper(&ssp);
            paper_times[i].push(timed(
                place.apply(builder, &address),
                2e-3,
                PAPER_STEPS,
                Algorithm::GaussSeidel,
            ));
        }
    }
    println!("load after:  {}", load());
    let report = |title: &str, places: &[Where], times: &[Vec<f64>], steps: u64, components| {
        println!("\n{title} ({steps} steps, median of {ROUNDS})");
        let base = median(times[0].clone()) / steps as f64;
        for (i, place) in places.iter().enumerate() {
            let per_step = median(times[i].clone()) / steps as f64;
            let added = (per_step - base) / place.hosted(components).max(1) as f64;
            println!(
                "  {:<22} {:>8.2} us/step   x{:>6.2} of in-process   +{:>7.2} us per hosted component per step",
                place.label(),
                per_step * 1e6,
                per_step / base,
                added * 1e6
            );
        }
    };
    report(
        "three-FMU chain source -> gain -> gain",
        &Where::ALL,
        &chain_times,
        CHAIN_STEPS,
        3,
    );
    report(
        "paper run (plant + controller, Gauss-Seidel, 2.6 s)",
        &paper_places,
        &paper_times,
        PAPER_STEPS,
        2,
    );
    let _ = server.kill();
    let _ = server.wait();
}
