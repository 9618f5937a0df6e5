//! Components in host processes (`--isolate`, `--remote`, `Placement`): the same results bit
//! for bit, and an FMU that crashes, exits, aborts or hangs ends only its host while the run
//! ends with exit code 3, the component, the call, the time and how the host ended, and every
//! completed row.

// Both fixtures compile their C FMUs with the same helper file; each copy is private to its
// module, so loading it twice is harmless.
#![allow(clippy::duplicate_mod, reason = "two fixture modules share fixture.rs")]

mod misbehaving;
mod support;

use std::fs;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use misbehaving::{Action, act, args, command, leftovers, rows, run, stderr, write_victim};
use orchestrator::remote::{HostOptions, LocalLink, Placement};
use orchestrator::{MemoryRecorder, RecordOptions, Simulation, SimulationConfig, SystemBuilder};
use support::{Model, write_fmu};

/// A run of the victim with `action` at step `at`, isolated, that must end with exit code 3
/// and a message holding every part of `expected`; the completed rows are checked too.
fn contained(action: Action, at: u32, extra: &[&str], expected: &[&str], completed: usize) {
    for link in ["shm", "socket"] {
        let mut extra = extra.to_vec();
        extra.extend(["--local-link", link]);
        contained_over(action, at, &extra, expected, completed);
    }
}

fn contained_over(action: Action, at: u32, extra: &[&str], expected: &[&str], completed: usize) {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let mut list = args(&[
        "run",
        "victim.fmu",
        "-o",
        "out.csv",
        "--quiet",
        "--isolate",
        "all",
    ]);
    list.extend(extra.iter().map(|s| (*s).to_owned()));
    list.extend(act(action, at));
    let started = Instant::now();
    let output = run(dir.path(), &list);
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(3), "{action:?}: {message}");
    for part in expected {
        assert!(
            message.contains(part),
            "{action:?}: `{part}` missing in: {message}"
        );
    }
    // The master survived, so every completed row reached the file, none lost to the crash.
    let partial = dir.path().join("out.csv.partial");
    if completed == 0 {
        // Nothing was completed: no row, at most the file.
        let text = fs::read_to_string(&partial).unwrap_or_default();
        assert!(text.lines().count() <= 1, "{action:?}: {text}");
    } else {
        assert_eq!(rows(&partial).len(), completed, "{action:?}: {message}");
    }
    assert!(!dir.path().join("out.csv").exists());
    assert!(
        leftovers(dir.path()).is_empty(),
        "{:?}",
        leftovers(dir.path())
    );
    assert!(started.elapsed() < Duration::from_secs(20));
}

#[test]
fn a_segfault_in_a_hosted_fmu_ends_the_run_with_the_signal_and_every_row() {
    contained(
        Action::Crash,
        300,
        &[],
        &[
            "`victim`",
            "fmi2DoStep",
            "t = 0.299",
            "signal 11 (SIGSEGV)",
            "out.csv.partial",
        ],
        300,
    );
}

#[test]
fn an_abort_in_a_hosted_fmu_is_reported_as_sigabrt() {
    contained(
        Action::Abort,
        40,
        &[],
        &["`victim`", "fmi2DoStep", "t = 0.039", "signal 6 (SIGABRT)"],
        40,
    );
}

#[test]
fn exit_0_in_a_hosted_fmu_is_a_failure_with_its_status() {
    contained(
        Action::Exit,
        10,
        &[],
        &[
            "`victim`",
            "fmi2DoStep",
            "t = 0.009",
            "exited with status 0",
        ],
        10,
    );
}

#[test]
fn a_hosted_fmu_that_hangs_in_do_step_is_killed_after_the_call_timeout() {
    contained(
        Action::Hang,
        300,
        &["--call-timeout", "0.5"],
        &[
            "`victim`",
            "fmi2DoStep",
            "t = 0.299",
            "did not return within 0.5 s",
            "signal 9",
        ],
        300,
    );
}

#[test]
fn a_hosted_fmu_that_hangs_in_initialization_is_killed_after_the_call_timeout() {
    contained(
        Action::HangInInitialization,
        1,
        &["--call-timeout", "0.5"],
        &[
            "`victim`",
            "fmi2EnterInitializationMode",
            "did not return within 0.5 s",
        ],
        0,
    );
}

#[test]
fn a_broken_log_format_in_a_hosted_fmu_neither_crashes_nor_stops_the_run() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let mut list = args(&["run", "victim.fmu", "-o", "out.csv", "--isolate", "victim"]);
    list.extend(act(Action::BadFormat, 5));
    let output = run(dir.path(), &list);
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(0), "{message}");
    // The message arrives (formatted without the missing arguments) in the master's log.
    assert!(message.contains("victim"), "{message}");
    assert_eq!(rows(&dir.path().join("out.csv")).len(), 1001);
}

#[test]
fn an_unknown_component_to_isolate_is_refused_with_a_hint() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let output = run(
        dir.path(),
        &args(&["run", "victim.fmu", "--no-output", "--isolate", "victm"]),
    );
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(2), "{message}");
    assert!(
        message.contains("victm") && message.contains("victim"),
        "{message}"
    );
}

/// The chain source -> gain -> integrator, every component placed by `place`.
fn chain(dir: &Path, place: impl Fn(&str) -> Placement) -> Vec<Vec<u64>> {
    chain_over(dir, LocalLink::SharedMemory, place)
}

fn chain_over(dir: &Path, link: LocalLink, place: impl Fn(&str) -> Placement) -> Vec<Vec<u64>> {
    let mut builder = SystemBuilder::new();
    for (name, model) in [
        ("src", Model::Source),
        ("gain", Model::Gain),
        ("int", Model::Integrator),
    ] {
        builder = builder
            .component(name, write_fmu(dir, model))
            .placement(name, place(name));
    }
    let system = builder
        .host_options(HostOptions {
            local_link: link,
            ..HostOptions::default()
        })
        .parameter("gain.k", orchestrator::Value::Real(2.5))
        .connect("src.y", "gain.u")
        .connect("gain.y", "int.u")
        .build()
        .expect("build");
    let config = SimulationConfig {
        stop_time: Some(2.0),
        step_size: Some(0.01),
        ..Default::default()
    };
    let mut recorder = MemoryRecorder::new(RecordOptions::default());
    let mut simulation = Simulation::new(system, &config).expect("simulation");
    simulation.run(&mut recorder).expect("run");
    let names: Vec<String> = recorder.columns().to_vec();
    names
        .iter()
        .map(|name| {
            recorder
                .series(name)
                .expect("series")
                .iter()
                .map(|v| v.to_bits())
                .collect()
        })
        .collect()
}

#[test]
fn a_system_of_foreign_fmus_gives_the_same_bits_in_process_and_isolated() {
    let dir = tempfile::tempdir().expect("dir");
    let reference = chain(dir.path(), |_| Placement::InProcess);
    assert!(
        reference.iter().all(|s| s.len() == 201),
        "201 rows per series"
    );
    assert_eq!(chain(dir.path(), |_| Placement::Process), reference);
    assert_eq!(
        chain_over(dir.path(), LocalLink::Socket, |_| Placement::Process),
        reference
    );
    assert_eq!(
        chain(dir.path(), |name| if name == "gain" {
            Placement::Process
        } else {
            Placement::InProcess
        }),
        reference
    );
}

/// `orchestrator serve` on a free loopback port for `connections` connections; the address.
fn serve(connections: usize, extra: &[&str]) -> (Child, String) {
    serve_in(connections, extra, None)
}

/// [`serve`] with `$TMPDIR` set to `tmp`, if given.
fn serve_in(connections: usize, extra: &[&str], tmp: Option<&Path>) -> (Child, String) {
    let mut command = Command::new(env!("CARGO_BIN_EXE_orchestrator"));
    if let Some(tmp) = tmp {
        command.env("TMPDIR", tmp);
    }
    let mut child = command
        .args(["serve", "--listen", "127.0.0.1:0", "--connections"])
        .arg(connections.to_string())
        .args(extra)
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn serve");
    let mut lines = BufReader::new(child.stderr.take().expect("stderr")).lines();
    let first = lines.next().expect("a line").expect("utf-8");
    let address = first
        .strip_prefix("serve: listening on ")
        .unwrap_or_else(|| panic!("unexpected first line {first:?}"))
        .to_owned();
    // Keep reading its messages so that it never blocks on a full pipe.
    std::thread::spawn(move || for _ in lines {});
    (child, address)
}

#[test]
fn a_system_of_foreign_fmus_gives_the_same_bits_on_a_remote_host() {
    let dir = tempfile::tempdir().expect("dir");
    let reference = chain(dir.path(), |_| Placement::InProcess);
    let (mut server, address) = serve(3, &[]);
    let remote = chain(dir.path(), |_| Placement::Remote(address.clone()));
    assert_eq!(remote, reference);
    assert!(server.wait().expect("serve ends").success());
}

/// A copy of the paper system (`target/fmu/paper.ssp`, packaged if missing) in `dir`, taken
/// under the packaging lock that every reader of it holds.
fn paper_ssp(dir: &Path) -> PathBuf {
    packaged(dir, "paper.ssp")
}

/// A copy of `target/fmu/<name>`, a packaged system or FMU, in `dir` (see [`paper_ssp`]).
fn packaged(dir: &Path, name: &str) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let target = root.join("target");
    fs::create_dir_all(&target).unwrap();
    let lock = fs::File::create(target.join("fmu-package.lock")).unwrap();
    lock.lock().unwrap();
    let ssp = target.join("fmu").join(name);
    if !ssp.exists() {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let status = Command::new(cargo)
            .args(["run", "--release", "--quiet", "-p", "xtask", "--", "fmu"])
            .current_dir(root)
            .status()
            .unwrap();
        assert!(status.success(), "cargo xtask fmu: {status}");
    }
    let copy = dir.join(Path::new(name).file_name().unwrap());
    fs::copy(&ssp, &copy).unwrap();
    copy
}

/// Runs the packaged system `target/fmu/<name>` (components `components`) to `stop` seconds in the master's
/// process, with every component and with `components[1]` alone in host processes, over a
/// socket and on a loopback `serve`, and checks that every CSV has the in-process one's bytes.
/// With `derivatives`, the system declares a coupling loop that hands its FMUs input
/// derivatives, and a run without them must differ: the comparison would then see a hosted FMU
/// that was given only the polynomial's mean.
fn same_csv_in_every_placement(name: &str, components: &[&str], stop: &str, derivatives: bool) {
    let dir = tempfile::tempdir().expect("dir");
    let system = packaged(dir.path(), name);
    let file = system.file_name().unwrap().to_str().unwrap();
    let (mut server, address) = serve(components.len(), &[]);
    let mut variants: Vec<(&str, Vec<String>)> = vec![
        ("local.csv", vec![]),
        ("isolated.csv", args(&["--isolate", "all"])),
        ("one.csv", args(&["--isolate", components[1]])),
        (
            "socket.csv",
            args(&["--isolate", "all", "--local-link", "socket"]),
        ),
        (
            "remote.csv",
            components
                .iter()
                .flat_map(|c| ["--remote".to_owned(), format!("{c}={address}")])
                .collect(),
        ),
    ];
    let compared = variants.len();
    if derivatives {
        // The declared loop without the derivatives.
        variants.push(("held.csv", args(&["--no-input-derivatives"])));
    }
    for (output, extra) in &variants {
        let mut list = args(&["run", file, "--stop-time", stop, "--quiet", "-o", output]);
        list.extend(extra.iter().cloned());
        let result = run(dir.path(), &list);
        assert_eq!(
            result.status.code(),
            Some(0),
            "{name} {output}: {}",
            stderr(&result)
        );
    }
    let reference = fs::read(dir.path().join("local.csv")).unwrap();
    assert!(
        reference.len() > 10_000,
        "{name}: {} bytes",
        reference.len()
    );
    for (output, _) in &variants[1..compared] {
        assert!(
            fs::read(dir.path().join(output)).unwrap() == reference,
            "{name}: {output} differs from the in-process run"
        );
    }
    if derivatives {
        assert!(
            fs::read(dir.path().join("held.csv")).unwrap() != reference,
            "{name}: the run without input derivatives gave the same CSV: the comparison shows \
             nothing"
        );
    }
    assert!(server.wait().expect("serve ends").success());
}

/// The split plant under the coupling loop its system file declares (quadratic extrapolation
/// handed to HydraulicDrive and Arm as `fmi2SetRealInputDerivatives`, error-controlled step with
/// rollback): hosted in processes or on a remote host, the FMUs get the same derivatives and
/// give the same CSV, byte for byte, as in the master's process.
#[test]
fn the_split_plant_under_its_coupling_loop_gives_the_same_csv_in_process_isolated_and_remote() {
    same_csv_in_every_placement("split.ssp", &["source", "drive", "arm"], "0.5", true);
}

/// The paper's closed loop over the split plant (the same coupling loop, a sampled controller).
#[test]
fn the_split_paper_system_gives_the_same_csv_in_process_isolated_and_remote() {
    same_csv_in_every_placement(
        "split_paper.ssp",
        &["controller", "drive", "arm"],
        "0.5",
        true,
    );
}

/// The split plant's monolithic reference.
#[test]
fn the_open_loop_system_gives_the_same_csv_in_process_isolated_and_remote() {
    same_csv_in_every_placement("openloop.ssp", &["source", "plant"], "0.5", false);
}

/// The FMI 3.0 builds of the paper system and of the open loop.
#[test]
fn the_fmi3_systems_give_the_same_csv_in_process_isolated_and_remote() {
    same_csv_in_every_placement("fmi3/paper.ssp", &["plant", "controller"], "0.5", false);
    same_csv_in_every_placement("fmi3/openloop.ssp", &["source", "plant"], "0.5", false);
}

/// `Slave::set_real_input_derivatives` reaches a hosted FMU as it reaches an in-process one:
/// the same acceptance of good derivatives and the same error, naming the function and the
/// FMU's message, for an order the FMU refuses.
#[test]
fn a_hosted_fmu_takes_and_refuses_input_derivatives_as_in_process() {
    use orchestrator::{Fmu, Slave};
    let dir = tempfile::tempdir().expect("dir");
    let fmu = Fmu::open(&packaged(dir.path(), "HydraulicDrive.fmu")).expect("open");
    let log = Arc::new(orchestrator::StderrLog {
        level: orchestrator::LogLevel::Off,
    });
    let refusals: Vec<String> = [Placement::InProcess, Placement::Process]
        .iter()
        .map(|placement| {
            let mut slave = Slave::instantiate_at(
                &fmu,
                "drive",
                log.clone(),
                false,
                placement,
                &HostOptions::default(),
            )
            .expect("instantiate");
            assert!(slave.can_interpolate_inputs(), "{placement}");
            slave.setup_experiment(None, 0.0, None).expect("setup");
            slave.enter_initialization_mode().expect("enter");
            slave.exit_initialization_mode().expect("exit");
            let u = slave.variable("valve[1].u").expect("valve[1].u").vr;
            let q = slave.variable("joint[1].q").expect("joint[1].q").vr;
            slave
                .set_real_input_derivatives(&[u, u], &[1, 2], &[50.0, 1e3])
                .unwrap_or_else(|e| panic!("{placement}: {e}"));
            slave.do_step(0.0, 1e-4).expect("step");
            let refusal = slave
                .set_real_input_derivatives(&[q], &[3], &[1.0])
                .expect_err("order 3");
            assert_eq!(
                refusal.logged_message(),
                Some("fmi2SetRealInputDerivatives: derivative order 3 for joint[1].q is outside 1..=2"),
                "{placement}: {refusal}"
            );
            refusal.to_string()
        })
        .collect();
    assert_eq!(refusals[0], refusals[1]);
}

/// An FMI 3.0 instance cannot interpolate its inputs, in-process or hosted, and a host refuses
/// input derivatives for it with the error the master's process gives.
#[test]
fn an_fmi3_instance_refuses_input_derivatives_alike_in_process_and_hosted() {
    use orchestrator::{Fmu, Slave};
    let dir = tempfile::tempdir().expect("dir");
    let fmu = Fmu::open(&packaged(dir.path(), "fmi3/VoltageSource.fmu")).expect("open");
    assert!(fmu.is_fmi3());
    let log = Arc::new(orchestrator::StderrLog {
        level: orchestrator::LogLevel::Off,
    });
    let refusals: Vec<String> = [Placement::InProcess, Placement::Process]
        .iter()
        .map(|placement| {
            let mut slave = Slave::instantiate_at(
                &fmu,
                "source",
                log.clone(),
                false,
                placement,
                &HostOptions::default(),
            )
            .expect("instantiate");
            assert!(!slave.can_interpolate_inputs(), "{placement}");
            let refusal = slave
                .set_real_input_derivatives(&[0], &[1], &[1.0])
                .expect_err("FMI 3.0");
            assert!(
                refusal.to_string().contains("FMI 3.0"),
                "{placement}: {refusal}"
            );
            refusal.to_string()
        })
        .collect();
    assert_eq!(refusals[0], refusals[1]);
}

/// A master of another protocol version is refused at its Hello, with both versions named (a
/// host of version 1 would otherwise meet `fmi2SetRealInputDerivatives` as an unknown request
/// in the middle of a run).
#[test]
fn a_master_of_another_protocol_version_is_refused_at_the_hello() {
    use orchestrator::remote::wire::{self, FrameReader, FrameWriter, Reply, kind};
    use std::io::Write;
    let (mut server, address) = serve(1, &[]);
    let mut stream = std::net::TcpStream::connect(&address).expect("connect");
    let old = wire::VERSION - 1;
    let mut hello = FrameWriter::default();
    hello
        .begin(kind::HELLO)
        .raw(wire::MAGIC)
        .u16(old)
        .bytes(b"")
        .u64(0);
    hello.end();
    stream.write_all(hello.as_bytes()).expect("write");
    let mut reader = FrameReader::new(1 << 16);
    // The listener's challenge comes first (protocol 3); the old master ignores it.
    let (frame_kind, payload) = reader.read(&mut stream).expect("a frame").expect("a frame");
    assert!(matches!(
        wire::decode_reply(frame_kind, payload),
        Ok(Reply::Challenge(_))
    ));
    let (frame_kind, payload) = reader.read(&mut stream).expect("a reply").expect("a frame");
    let Ok(Reply::Failure(failure)) = wire::decode_reply(frame_kind, payload) else {
        panic!("not a failure: kind {frame_kind}");
    };
    let expected = format!(
        "protocol version {old} is not this host's version {}",
        wire::VERSION
    );
    assert!(failure.text.contains(&expected), "{:?}", failure.text);
    assert_eq!(failure.function, "hello");
    assert!(server.wait().expect("serve ends").success());
}

#[test]
fn the_paper_system_gives_the_same_csv_in_process_isolated_and_remote() {
    let dir = tempfile::tempdir().expect("dir");
    paper_ssp(dir.path());
    let (mut server, address) = serve(2, &[]);
    let variants: [(&str, Vec<String>); 5] = [
        ("local.csv", vec![]),
        ("isolated.csv", args(&["--isolate", "all"])),
        ("plant.csv", args(&["--isolate", "plant"])),
        (
            "socket.csv",
            args(&["--isolate", "all", "--local-link", "socket"]),
        ),
        (
            "remote.csv",
            vec![
                "--remote".to_owned(),
                format!("plant={address}"),
                "--remote".to_owned(),
                format!("controller={address}"),
            ],
        ),
    ];
    for (output, extra) in &variants {
        let mut list = args(&[
            "run",
            "paper.ssp",
            "--stop-time",
            "1",
            "--quiet",
            "-o",
            output,
        ]);
        list.extend(extra.iter().cloned());
        let result = run(dir.path(), &list);
        assert_eq!(
            result.status.code(),
            Some(0),
            "{output}: {}",
            stderr(&result)
        );
    }
    let reference = fs::read(dir.path().join("local.csv")).unwrap();
    assert!(reference.len() > 10_000);
    for (output, _) in &variants[1..] {
        assert!(
            fs::read(dir.path().join(output)).unwrap() == reference,
            "{output} differs from the in-process run"
        );
    }
    assert!(server.wait().expect("serve ends").success());
}

#[test]
fn a_remote_crash_is_reported_with_its_signal_and_the_listener_stays_ready() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let serve_tmp = tempfile::tempdir().expect("serve's TMPDIR");
    let (mut server, address) = serve_in(2, &[], Some(serve_tmp.path()));
    let remote = format!("victim={address}");
    let mut list = args(&[
        "run",
        "victim.fmu",
        "-o",
        "out.csv",
        "--quiet",
        "--remote",
        &remote,
    ]);
    list.extend(act(Action::Crash, 100));
    let output = run(dir.path(), &list);
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(3), "{message}");
    for part in ["`victim`", "fmi2DoStep", "t = 0.099", "SIGSEGV", &address] {
        assert!(message.contains(part), "`{part}` missing in: {message}");
    }
    assert_eq!(rows(&dir.path().join("out.csv.partial")).len(), 100);
    // The same listener serves the next master.
    let list = args(&[
        "run",
        "victim.fmu",
        "-o",
        "next.csv",
        "--quiet",
        "--remote",
        &remote,
    ]);
    let output = run(dir.path(), &list);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert_eq!(rows(&dir.path().join("next.csv")).len(), 1001);
    assert!(server.wait().expect("serve ends").success());
    // The crashed host could not remove the FMU it unpacked; the listener did.
    let left: Vec<_> = fs::read_dir(serve_tmp.path())
        .expect("read TMPDIR")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert!(left.is_empty(), "left in serve's TMPDIR: {left:?}");
}

/// A `serve` stopped by SIGTERM while one of its hosts hangs in a step kills that host, removes
/// what it unpacked and exits with 128 + 15; the master reports its host's end (exit 3) with
/// every completed row. The listener killed by the signal's default action left its
/// connections' directories behind.
#[test]
fn a_stopped_serve_ends_its_hosts_and_leaves_nothing_behind() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let serve_tmp = tempfile::tempdir().expect("serve's TMPDIR");
    let (mut server, address) = serve_in(5, &[], Some(serve_tmp.path()));
    let remote = format!("victim={address}");
    let mut list = args(&[
        "run",
        "victim.fmu",
        "-o",
        "out.csv",
        "--quiet",
        "--remote",
        &remote,
    ]);
    list.extend(act(Action::Hang, 100));
    let master = command(dir.path(), &list)
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn run");
    // The host has unpacked the FMU (its directory exists) and, a moment later, hangs in its
    // 100th step.
    let started = Instant::now();
    while fs::read_dir(serve_tmp.path()).expect("TMPDIR").count() == 0 {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "no host started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(1000));
    let status = Command::new("kill")
        .args(["-TERM", &server.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let ended = server.wait().expect("serve ends");
    assert_eq!(ended.code(), Some(128 + 15), "{ended:?}");
    let left: Vec<_> = fs::read_dir(serve_tmp.path())
        .expect("read TMPDIR")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert!(left.is_empty(), "left in serve's TMPDIR: {left:?}");
    let output = master.wait_with_output().expect("run ends");
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(3), "{message}");
    assert_eq!(rows(&dir.path().join("out.csv.partial")).len(), 100);
    // Said as what it was; it read as a crash ("was killed by signal 9 (SIGKILL)").
    assert!(
        message.contains("was ended by its `serve` listener, which was stopped by SIGTERM"),
        "{message}"
    );
}

/// A peer that accepts the connection and never answers the Hello is given up after the call
/// timeout (it held the run 30 s past a 1 s timeout).
#[test]
fn a_silent_peer_is_given_up_after_the_call_timeout() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let address = listener.local_addr().expect("address").to_string();
    std::thread::spawn(move || {
        let mut held = Vec::new();
        for stream in listener.incoming() {
            held.push(stream);
        }
    });
    let remote = format!("victim={address}");
    let started = std::time::Instant::now();
    let output = run(
        dir.path(),
        &args(&[
            "run",
            "victim.fmu",
            "--no-output",
            "--quiet",
            "--remote",
            &remote,
            "--call-timeout",
            "1",
        ]),
    );
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(3), "{message}");
    assert!(message.contains("hello"), "{message}");
    assert!(
        started.elapsed() < Duration::from_secs(15),
        "{:?}",
        started.elapsed()
    );
}

#[test]
fn a_master_that_disconnects_mid_run_leaves_the_listener_ready() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let (mut server, address) = serve(2, &[]);
    let remote = format!("victim={address}");
    // A slow run (1 ms per step), killed while it steps.
    let mut first = command(
        dir.path(),
        &args(&[
            "run",
            "victim.fmu",
            "--no-output",
            "--quiet",
            "--remote",
            &remote,
            "--param",
            "victim.sleep_us=1000",
        ]),
    )
    .spawn()
    .expect("spawn");
    std::thread::sleep(Duration::from_millis(300));
    first.kill().expect("kill");
    first.wait().expect("reap");
    let list = args(&[
        "run",
        "victim.fmu",
        "-o",
        "next.csv",
        "--quiet",
        "--remote",
        &remote,
    ]);
    let output = run(dir.path(), &list);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert_eq!(rows(&dir.path().join("next.csv")).len(), 1001);
    assert!(server.wait().expect("serve ends").success());
}

#[test]
fn a_listener_checks_the_token_and_refuses_a_public_address_without_one() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    // No token on a non-loopback address: refused before listening.
    let output = Command::new(env!("CARGO_BIN_EXE_orchestrator"))
        .args(["serve", "--listen", "0.0.0.0:0"])
        .env_remove("HYDROARM_TOKEN")
        .output()
        .expect("serve");
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("without a token"),
        "{}",
        stderr(&output)
    );

    let token = dir.path().join("token");
    fs::write(&token, "s3cret\n").unwrap();
    let token = token.to_str().unwrap().to_owned();
    let (mut server, address) = serve(2, &["--token-file", &token]);
    let remote = format!("victim={address}");
    let base = args(&[
        "run",
        "victim.fmu",
        "--no-output",
        "--quiet",
        "--remote",
        &remote,
    ]);
    let output = command(dir.path(), &base)
        .env_remove("HYDROARM_TOKEN")
        .output()
        .expect("run");
    assert_eq!(output.status.code(), Some(3), "{}", stderr(&output));
    assert!(
        stderr(&output).contains("wrong or missing token"),
        "{}",
        stderr(&output)
    );
    let output = command(dir.path(), &base)
        .env("HYDROARM_TOKEN", "s3cret")
        .output()
        .expect("run");
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(server.wait().expect("serve ends").success());
}

#[test]
fn the_token_never_travels_a_peer_learns_only_a_proof_of_its_own_nonce() {
    // A system file may name any address for a remote component, and the Hello carried the
    // token in clear to whoever listened there. Now the listener challenges with a nonce and
    // the master sends HMAC(token, nonce).
    use orchestrator::remote::wire::{self, FrameReader, FrameWriter, Request};
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let address = listener.local_addr().expect("address").to_string();
    let nonce = [7u8; wire::NONCE_LEN];
    let peer = std::thread::spawn(move || {
        let (mut stream, _) = listener.accept().expect("accept");
        let mut challenge = FrameWriter::default();
        challenge.begin(wire::kind::CHALLENGE).bytes(&nonce);
        challenge.end();
        challenge.flush_to(&mut stream).expect("challenge");
        let mut reader = FrameReader::new(4096);
        let (kind, payload) = reader.read(&mut stream).expect("read").expect("a hello");
        let raw = payload.to_vec();
        let proof = match wire::decode_request(kind, payload).expect("decode") {
            Request::Hello { token, .. } => token.to_vec(),
            other => panic!("not a hello: {other:?}"),
        };
        (raw, proof)
    });
    let remote = format!("victim={address}");
    let output = command(
        dir.path(),
        &args(&[
            "run",
            "victim.fmu",
            "--no-output",
            "--quiet",
            "--remote",
            &remote,
        ]),
    )
    .env("HYDROARM_TOKEN", "s3cr3t-user-token")
    .output()
    .expect("run");
    // The peer hung up after the Hello: the run fails, as against any broken host.
    assert_eq!(output.status.code(), Some(3), "{}", stderr(&output));
    let (raw, proof) = peer.join().expect("peer");
    let token = b"s3cr3t-user-token";
    assert!(
        !raw.windows(token.len()).any(|w| w == token),
        "the token travelled: {raw:?}"
    );
    assert_eq!(proof, wire::token_proof(token, &nonce));
    assert!(wire::proves_token(token, &nonce, &proof));
    assert!(!wire::proves_token(b"another", &nonce, &proof));
    assert!(!wire::proves_token(token, &[8u8; wire::NONCE_LEN], &proof));
}

#[test]
fn a_stray_client_gets_a_clear_refusal() {
    let (mut server, address) = serve(1, &[]);
    let mut stream = std::net::TcpStream::connect(&address).expect("connect");
    use std::io::{Read, Write};
    stream.write_all(b"GET / HTTP/1.1\r\n\r\n").expect("write");
    let mut reply = Vec::new();
    stream.read_to_end(&mut reply).expect("read");
    let text = String::from_utf8_lossy(&reply);
    assert!(
        text.contains("exceeds the limit") || text.contains("Hello") || text.contains("magic"),
        "{text:?}"
    );
    assert!(server.wait().expect("serve ends").success());
}

#[test]
fn a_library_user_places_components_without_the_cli() {
    // The host program is found beside the test binary (Cargo builds it for the tests).
    let dir = tempfile::tempdir().expect("dir");
    let log = Arc::new(orchestrator::StderrLog {
        level: orchestrator::LogLevel::Warning,
    });
    let system = SystemBuilder::new()
        .component("g", write_fmu(dir.path(), Model::Gain))
        .default_placement(Placement::Process)
        .log(log)
        .build()
        .expect("build");
    assert_eq!(system.slave(0).unwrap().placement(), Placement::Process);
    assert!(system.slave(0).unwrap().is_hosted());
}

#[test]
fn a_system_file_places_a_component_in_its_own_process() {
    use orchestrator::spec::{
        ComponentSpec, ExperimentSpec, Origin, ParameterSpec, SystemSpec, Value,
    };
    let dir = tempfile::tempdir().expect("dir");
    let victim = write_victim(dir.path());
    let spec = SystemSpec {
        name: "placed".to_owned(),
        components: vec![ComponentSpec {
            name: "victim".to_owned(),
            source: victim,
            shown_as: None,
            parameters: vec![
                (
                    "action".to_owned(),
                    Value::Integer(Action::Crash as i32),
                    Origin::default(),
                ),
                ("act_at".to_owned(), Value::Integer(20), Origin::default()),
            ]
            .into_iter()
            .map(|(variable, value, origin)| ParameterSpec::new(variable, value, origin))
            .collect(),
            decimation: 1,
            origin: Origin::default(),
            placement: Placement::Process,
        }],
        connections: vec![],
        experiment: ExperimentSpec {
            start_time: Some(0.0),
            stop_time: Some(1.0),
            step_size: Some(0.001),
            algorithm: None,
        },
        coupling: None,
    };
    let ssd = orchestrator::ssp::write_ssd(&spec, dir.path(), &|_, _| None);
    assert!(ssd.contains("mode=\"process\""), "{ssd}");
    fs::write(dir.path().join("placed.ssd"), ssd).expect("write");
    let output = run(
        dir.path(),
        &args(&["run", "placed.ssd", "-o", "out.csv", "--quiet"]),
    );
    let message = stderr(&output);
    // In-process this would be the master's own SIGSEGV (no exit code); here the host's.
    assert_eq!(output.status.code(), Some(3), "{message}");
    assert!(
        message.contains("SIGSEGV") && message.contains("`victim`"),
        "{message}"
    );
    assert_eq!(rows(&dir.path().join("out.csv.partial")).len(), 20);
}

#[test]
fn a_library_a_host_cannot_load_is_the_same_bad_input_as_in_process() {
    use std::io::{Read, Write};
    let dir = tempfile::tempdir().expect("dir");
    let victim = write_victim(dir.path());
    // The victim's description with a binary that is not a shared library.
    let mut archive = zip::ZipArchive::new(fs::File::open(&victim).unwrap()).unwrap();
    let mut description = String::new();
    archive
        .by_name("modelDescription.xml")
        .unwrap()
        .read_to_string(&mut description)
        .unwrap();
    let broken = dir.path().join("broken.fmu");
    let mut zip = zip::ZipWriter::new(fs::File::create(&broken).unwrap());
    let options = zip::write::SimpleFileOptions::default();
    zip.start_file("modelDescription.xml", options).unwrap();
    zip.write_all(description.as_bytes()).unwrap();
    zip.start_file("binaries/linux64/misbehave.so", options)
        .unwrap();
    zip.write_all(b"not an ELF file").unwrap();
    zip.finish().unwrap();
    for extra in [&[][..], &["--isolate", "all"][..]] {
        let mut list = args(&["run", "broken.fmu", "--no-output"]);
        list.extend(extra.iter().map(|s| (*s).to_owned()));
        let output = run(dir.path(), &list);
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(2), "{extra:?}: {message}");
        assert!(
            message.contains("cannot load shared library") && message.contains("broken.fmu"),
            "{extra:?}: {message}"
        );
    }
}

#[test]
fn an_interrupted_isolated_run_ends_its_hosts_and_keeps_every_row() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let list = args(&[
        "run",
        "victim.fmu",
        "-o",
        "out.csv",
        "--quiet",
        "--isolate",
        "all",
        "--param",
        "victim.sleep_us=2000",
        "--stop-time",
        "20",
    ]);
    let child = command(dir.path(), &list)
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let partial = dir.path().join("out.csv.partial");
    let deadline = Instant::now() + Duration::from_secs(10);
    while fs::read_to_string(&partial).map_or(true, |t| t.lines().count() < 20)
        && Instant::now() < deadline
    {
        std::thread::sleep(Duration::from_millis(5));
    }
    // The hosts are the master's children, in process groups of their own: a Ctrl-C at a
    // terminal reaches only the master, which ends them in order.
    let hosts = children(child.id());
    assert_eq!(hosts.len(), 1, "one host process: {hosts:?}");
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let output = child.wait_with_output().expect("wait");
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(130), "{message}");
    assert!(message.contains("interrupted by SIGINT"), "{message}");
    assert!(rows(&partial).len() >= 20);
    assert!(
        leftovers(dir.path()).is_empty(),
        "{:?}",
        leftovers(dir.path())
    );
    for pid in hosts {
        assert!(
            !Path::new(&format!("/proc/{pid}")).exists(),
            "host process {pid} outlived its master"
        );
    }
}

/// The pids of `parent`'s child processes.
fn children(parent: u32) -> Vec<u32> {
    let mut found = Vec::new();
    for entry in fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = fs::read_to_string(entry.path().join("stat")) else {
            continue;
        };
        // `pid (comm) state ppid ...`; comm may contain spaces, so split after the last ')'.
        let after = stat.rsplit_once(')').map_or("", |(_, rest)| rest);
        if after.split_whitespace().nth(1) == Some(&parent.to_string()) {
            found.push(pid);
        }
    }
    found
}

#[test]
fn one_of_two_overlapped_hosts_crashing_ends_the_run_cleanly() {
    use orchestrator::spec::{
        ComponentSpec, ExperimentSpec, Origin, ParameterSpec, SystemSpec, Value,
    };
    let dir = tempfile::tempdir().expect("dir");
    let victim = write_victim(dir.path());
    let component = |name: &str, parameters: Vec<(String, Value, Origin)>| ComponentSpec {
        name: name.to_owned(),
        source: victim.clone(),
        shown_as: None,
        parameters: parameters
            .into_iter()
            .map(|(variable, value, origin)| ParameterSpec::new(variable, value, origin))
            .collect(),
        decimation: 1,
        origin: Origin::default(),
        placement: Placement::Process,
    };
    let spec = SystemSpec {
        name: "two".to_owned(),
        components: vec![
            // The first steps slowly, so its reply is still pending when the second dies.
            component(
                "slow",
                vec![(
                    "sleep_us".to_owned(),
                    Value::Integer(200),
                    Origin::default(),
                )],
            ),
            component(
                "victim",
                vec![
                    (
                        "action".to_owned(),
                        Value::Integer(Action::Crash as i32),
                        Origin::default(),
                    ),
                    ("act_at".to_owned(), Value::Integer(50), Origin::default()),
                ],
            ),
        ],
        connections: vec![],
        experiment: ExperimentSpec {
            start_time: Some(0.0),
            stop_time: Some(1.0),
            step_size: Some(0.001),
            algorithm: None,
        },
        coupling: None,
    };
    let ssd = orchestrator::ssp::write_ssd(&spec, dir.path(), &|_, _| None);
    fs::write(dir.path().join("two.ssd"), ssd).expect("write");
    let output = run(
        dir.path(),
        &args(&["run", "two.ssd", "-o", "out.csv", "--quiet"]),
    );
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(3), "{message}");
    assert!(
        message.contains("`victim`")
            && message.contains("SIGSEGV")
            && message.contains("t = 0.049"),
        "{message}"
    );
    assert_eq!(rows(&dir.path().join("out.csv.partial")).len(), 50);
    assert!(
        leftovers(dir.path()).is_empty(),
        "{:?}",
        leftovers(dir.path())
    );
}

#[test]
fn a_sweep_over_a_hosted_fmu_records_a_crashing_run_as_failed_and_goes_on() {
    use orchestrator::spec::{ComponentSpec, ExperimentSpec, Origin, SystemSpec};
    use orchestrator::sweep::{ParameterSet, RunStatus, SweepOptions, SweepSystem, run_sets};
    let dir = tempfile::tempdir().expect("dir");
    let spec = SystemSpec {
        name: "sweep".to_owned(),
        components: vec![ComponentSpec {
            name: "victim".to_owned(),
            source: write_victim(dir.path()),
            shown_as: None,
            parameters: vec![],
            decimation: 1,
            origin: Origin::default(),
            placement: Placement::Process,
        }],
        connections: vec![],
        experiment: ExperimentSpec {
            start_time: Some(0.0),
            stop_time: Some(0.1),
            step_size: Some(0.001),
            algorithm: None,
        },
        coupling: None,
    };
    let system = SweepSystem::open(spec, SimulationConfig::default())
        .expect("open")
        .host_options(HostOptions {
            call_timeout: Some(Duration::from_millis(500)),
            ..HostOptions::default()
        });
    // Run 1 crashes its FMU at step 30, run 3 hangs there (a hung hosted FMU once held the
    // sweep for ever); runs 0 and 2 are normal.
    let sets: Vec<(usize, ParameterSet)> = [0, Action::Crash as i32, 0, Action::Hang as i32]
        .iter()
        .enumerate()
        .map(|(i, action)| {
            let values = vec![
                ("victim.action".to_owned(), action.to_string()),
                ("victim.act_at".to_owned(), "30".to_owned()),
            ];
            (i, ParameterSet { values })
        })
        .collect();
    let options = SweepOptions {
        jobs: 1,
        ..SweepOptions::default()
    };
    let mut outcomes = Vec::new();
    run_sets(&system, &sets, &options, &mut |outcome| {
        outcomes.push(outcome)
    });
    outcomes.sort_by_key(|o| o.index);
    let statuses: Vec<&str> = outcomes.iter().map(|o| o.status.name()).collect();
    assert_eq!(statuses, ["ok", "failed", "ok", "failed"]);
    let RunStatus::Failed(message) = &outcomes[1].status else {
        unreachable!()
    };
    assert!(
        message.contains("SIGSEGV") && message.contains("t = 0.029"),
        "{message}"
    );
    let RunStatus::Failed(message) = &outcomes[3].status else {
        unreachable!()
    };
    assert!(
        message.contains("did not return within 0.5 s") && message.contains("t = 0.029"),
        "{message}"
    );
}

/// Ctrl-C while a hosted FMU hangs in a step, without a call timeout: in process only a second
/// signal ends such a run (at once, leaving the unpacked files), but a host can be killed. One
/// second after the signal the master kills the host of the hung component and ends the run as
/// interrupted (exit 130), with every completed row in `.partial` and nothing left behind.
#[test]
fn an_interrupt_ends_a_run_whose_hosted_fmu_hangs() {
    let (mut server, address) = serve_in(1, &[], None);
    let remote = format!("victim={address}");
    for placement in [
        vec!["--isolate", "all", "--local-link", "shm"],
        vec!["--isolate", "all", "--local-link", "socket"],
        vec!["--remote", remote.as_str()],
    ] {
        let dir = tempfile::tempdir().expect("dir");
        write_victim(dir.path());
        let mut list = args(&["run", "victim.fmu", "-o", "out.csv", "--quiet"]);
        list.extend(placement.iter().map(|s| (*s).to_owned()));
        list.extend(act(Action::Hang, 100));
        let mut master = command(dir.path(), &list)
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn run");
        let mut pipe = master.stderr.take().expect("stderr");
        let message = std::thread::spawn(move || {
            let mut text = String::new();
            let _ = std::io::Read::read_to_string(&mut pipe, &mut text);
            text
        });
        // The rows are buffered while the run hangs (they reach the file when it ends): wait
        // until the victim has had ample time to reach its hang.
        let partial = dir.path().join("out.csv.partial");
        std::thread::sleep(Duration::from_millis(1500));
        let signalled = Instant::now();
        let status = Command::new("kill")
            .args(["-INT", &master.id().to_string()])
            .status()
            .expect("kill");
        assert!(status.success());
        // Before, the run waited for the hung call for ever (a second signal was needed).
        let status = loop {
            if let Some(status) = master.try_wait().expect("wait") {
                break status;
            }
            if signalled.elapsed() > Duration::from_secs(15) {
                let _ = master.kill();
                let _ = master.wait();
                panic!("{placement:?}: the run did not end after SIGINT");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let message = message.join().expect("stderr");
        assert_eq!(status.code(), Some(130), "{placement:?}: {message}");
        for part in [
            "the host of `victim` was killed",
            "1 s after SIGINT",
            "interrupted by SIGINT",
        ] {
            assert!(
                message.contains(part),
                "{placement:?}: `{part}` missing in {message}"
            );
        }
        assert_eq!(rows(&partial).len(), 100, "{placement:?}");
        assert!(!dir.path().join("out.csv").exists());
        assert!(
            leftovers(dir.path()).is_empty(),
            "{placement:?}: {:?}",
            leftovers(dir.path())
        );
    }
    let _ = server.kill();
    let _ = server.wait();
}
