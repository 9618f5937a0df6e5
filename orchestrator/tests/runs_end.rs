//! How a CLI run ends, and what it leaves on disk: the output is never an input, results appear
//! under their name only when complete, every completed row survives a failure, an interrupt,
//! a hung call or an FMU's `exit()`, and an FMU's legal early termination is a normal end.

mod misbehaving;

use std::fs;
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use misbehaving::*;

/// A one-component SSP archive around `victim.fmu`, with a parameter binding.
fn write_ssp(dir: &Path) -> std::path::PathBuf {
    let fmu = fs::read(write_victim(dir)).expect("fmu");
    let ssd = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" name="one" version="1.0">
  <ssd:System name="one">
    <ssd:Elements>
      <ssd:Component name="victim" source="resources/victim.fmu" type="application/x-fmu-sharedlibrary">
        <ssd:Connectors>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="p">
                <ssv:Parameters>
                  <ssv:Parameter name="sleep_us"><ssv:Integer value="0"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="0.1">
    <ssd:Annotations>
<ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.001"/></osp:Algorithm></ssc:Annotation></ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"#;
    let path = dir.join("victim.ssp");
    misbehaving_zip(
        &path,
        &[
            ("SystemStructure.ssd", ssd.as_bytes()),
            ("resources/victim.fmu", &fmu),
        ],
    );
    path
}

fn misbehaving_zip(path: &Path, entries: &[(&str, &[u8])]) {
    use std::io::Write;
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (name, content) in entries {
        zip.start_file(*name, zip::write::SimpleFileOptions::default())
            .expect("entry");
        zip.write_all(content).expect("write");
    }
    fs::write(path, zip.finish().expect("zip").into_inner()).expect("write ssp");
}

#[test]
fn an_output_that_is_an_input_of_the_run_is_refused() {
    let dir = tempfile::tempdir().expect("dir");
    let ssp = write_ssp(dir.path());
    let before = fs::read(&ssp).expect("ssp");
    let output = run(
        dir.path(),
        &args(&["run", "victim.ssp", "-o", "victim.ssp", "--quiet"]),
    );
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(
        stderr(&output).contains("the system file"),
        "{}",
        stderr(&output)
    );
    assert_eq!(
        fs::read(&ssp).expect("ssp"),
        before,
        "the archive was overwritten"
    );
    // The FMU of a single-FMU run is both the system file and the component's FMU.
    let output = run(
        dir.path(),
        &args(&["run", "victim.fmu", "-o", "./victim.fmu", "--quiet"]),
    );
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(Path::new(&dir.path().join("victim.fmu")).exists());
    // The same archive as a plain run works.
    let output = run(
        dir.path(),
        &args(&["run", "victim.ssp", "-o", "out.csv", "--quiet"]),
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert_eq!(rows(&dir.path().join("out.csv")).len(), 101);
    assert!(
        leftovers(dir.path()).is_empty(),
        "{:?}",
        leftovers(dir.path())
    );
}

#[test]
fn an_fmu_error_keeps_every_completed_row_in_the_partial_file() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    fs::write(dir.path().join("out.csv"), "an older result\n").expect("old");
    let mut list = args(&["run", "victim.fmu", "-o", "out.csv", "--quiet"]);
    list.extend(act(Action::Error, 500));
    let output = run(dir.path(), &list);
    assert_eq!(output.status.code(), Some(3), "{}", stderr(&output));
    // Rows t = 0 .. 0.499: the initial row and the 499 completed steps.
    let rows = rows(&dir.path().join("out.csv.partial"));
    assert_eq!(rows.len(), 500);
    assert_eq!(rows[499][0], 0.499);
    assert_eq!(
        fs::read_to_string(dir.path().join("out.csv")).expect("old"),
        "an older result\n",
        "a failed run must not replace the previous result"
    );
    assert!(
        stderr(&output).contains("out.csv.partial"),
        "{}",
        stderr(&output)
    );
    assert!(
        leftovers(dir.path()).is_empty(),
        "{:?}",
        leftovers(dir.path())
    );
}

/// A process killed outright can only lose the rows of the last flush interval (1 ms): with
/// steps of 2 ms, at most the last one. Today 256-row buffers leave the rows up to the last
/// multiple of 256.
#[test]
fn a_crashing_fmu_leaves_every_row_but_those_of_the_last_millisecond() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let mut list = args(&[
        "run",
        "victim.fmu",
        "-o",
        "out.csv",
        "--quiet",
        "--param",
        "victim.sleep_us=2000",
    ]);
    list.extend(act(Action::Crash, 300));
    let output = run(dir.path(), &list);
    assert_eq!(
        output.status.code(),
        None,
        "killed by SIGSEGV: {}",
        stderr(&output)
    );
    let rows = rows(&dir.path().join("out.csv.partial"));
    // 300 completed rows (t = 0 .. 0.299); the one completed in the last millisecond may miss.
    assert!((299..=300).contains(&rows.len()), "{} rows", rows.len());
    assert!(!dir.path().join("out.csv").exists());
}

#[test]
fn an_fmu_calling_exit_does_not_pass_for_success() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let mut list = args(&["run", "victim.fmu", "-o", "out.csv", "--quiet"]);
    list.extend(act(Action::Exit, 10));
    let output = run(dir.path(), &list);
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(3), "{message}");
    assert!(
        message.contains("exit()") && message.contains("fmi2DoStep"),
        "{message}"
    );
    assert!(
        message.contains("`victim`") && message.contains("t = 0.009"),
        "{message}"
    );
    assert_eq!(rows(&dir.path().join("out.csv.partial")).len(), 10);
    assert!(!dir.path().join("out.csv").exists());
    assert!(
        leftovers(dir.path()).is_empty(),
        "{:?}",
        leftovers(dir.path())
    );
}

/// Runs `list` in `dir`, which must end with exit 3 by its call timeout; without the timeout the
/// run would hang for ever, so it is given 20 s and then killed. Returns its stderr.
fn ended_by_the_call_timeout(dir: &Path, list: &[String]) -> String {
    let started = Instant::now();
    let mut child = command(dir, list)
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break Some(status);
        }
        if started.elapsed() > Duration::from_secs(20) {
            child.kill().expect("kill");
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let output = child.wait_with_output().expect("output");
    let message = stderr(&output);
    let status = status.expect("the run hung although a call timeout was given");
    assert_eq!(status.code(), Some(3), "{message}");
    message
}

#[test]
fn a_hung_call_ends_the_run_after_the_call_timeout_naming_component_and_call() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let mut list = args(&[
        "run",
        "victim.fmu",
        "-o",
        "out.csv",
        "--quiet",
        "--call-timeout",
        "0.5",
    ]);
    list.extend(act(Action::Hang, 300));
    let message = ended_by_the_call_timeout(dir.path(), &list);
    // The sub-second limit with its decimals (it said "after 0 s").
    for part in [
        "fmi2DoStep",
        "`victim`",
        "t = 0.299",
        "out.csv.partial",
        "has not returned after 0.",
        "(--call-timeout 0.5)",
    ] {
        assert!(message.contains(part), "`{part}` missing: {message}");
    }
    assert_eq!(rows(&dir.path().join("out.csv.partial")).len(), 300);
    assert!(
        leftovers(dir.path()).is_empty(),
        "{:?}",
        leftovers(dir.path())
    );
}

#[test]
fn an_fmu_that_terminates_the_simulation_ends_the_run_normally() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let mut list = args(&["run", "victim.fmu", "-o", "out.csv", "--quiet"]);
    // Like the Reference FMU Stair: Discard + Terminated in the step from t = 0.899.
    list.extend(act(Action::Terminate, 900));
    let output = run(dir.path(), &list);
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(0), "{message}");
    assert!(
        message.contains("`victim` terminated the simulation at t = 0.899"),
        "{message}"
    );
    let rows = rows(&dir.path().join("out.csv"));
    assert_eq!(rows.len(), 900);
    assert_eq!(rows[899][0], 0.899);
    assert_eq!(rows[899][1], 0.899, "the last successful row is kept");
    assert!(!dir.path().join("out.csv.partial").exists());

    // The same end after a completed step (last successful time = the step's end, as FMI 3.0's
    // terminateSimulation): that tick is finished and recorded, and the run ends there.
    let mut list = args(&["run", "victim.fmu", "-o", "done.csv", "--quiet"]);
    list.extend(act(Action::CompleteThenTerminate, 900));
    let output = run(dir.path(), &list);
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(0), "{message}");
    assert!(
        message.contains("`victim` terminated the simulation at t = 0.9 "),
        "{message}"
    );
    let done = misbehaving::rows(&dir.path().join("done.csv"));
    assert_eq!(done.len(), 901);
    assert_eq!(done[900][0], 0.9);
    assert_eq!(done[900][1], 0.9, "the completed step's row is recorded");

    // Recording every 2nd tick, the last row is still the run's end, once: tick 899 (the step
    // from it failed) and tick 901 (completed, then the run ended).
    for (action, at, file, last, before) in [
        (Action::Terminate, 900, "every.csv", 0.899, 0.898),
        (
            Action::CompleteThenTerminate,
            901,
            "every_done.csv",
            0.901,
            0.9,
        ),
    ] {
        let mut list = args(&["run", "victim.fmu", "-o", file, "--quiet"]);
        list.extend(args(&["--record-every", "2"]));
        list.extend(act(action, at));
        let output = run(dir.path(), &list);
        assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
        let rows = misbehaving::rows(&dir.path().join(file));
        let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
        assert_eq!(times.last(), Some(&last), "{file}");
        assert_eq!(rows.last().map(|r| r[1]), Some(last), "{file}");
        assert_eq!(
            times[times.len() - 2],
            before,
            "{file}: every 2nd tick before the end"
        );
        let mut sorted = times.clone();
        sorted.dedup();
        assert_eq!(sorted, times, "{file}: no row twice");
    }

    // A Discard that does not terminate is still an FMU failure.
    let mut list = args(&["run", "victim.fmu", "-o", "out2.csv", "--quiet"]);
    list.extend(act(Action::Discard, 900));
    let output = run(dir.path(), &list);
    assert_eq!(output.status.code(), Some(3), "{}", stderr(&output));
    let message = stderr(&output);
    assert!(
        message.contains("fmi2DoStep of instance `victim` (victim.fmu) returned fmi2Discard"),
        "{message}"
    );
    assert!(
        message.contains("last successful time") && !message.contains("Some("),
        "the time reads as a number: {message}"
    );
}

#[test]
fn a_second_run_on_the_same_output_is_refused_while_the_first_writes() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    // The first run takes about 1 s (1000 steps of 1 ms).
    let first = command(
        dir.path(),
        &args(&[
            "run",
            "victim.fmu",
            "-o",
            "out.csv",
            "--quiet",
            "--param",
            "victim.sleep_us=1000",
        ]),
    )
    .stderr(Stdio::piped())
    .spawn()
    .expect("spawn");
    let partial = dir.path().join("out.csv.partial");
    let deadline = Instant::now() + Duration::from_secs(10);
    while !partial.exists() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(5));
    }
    let second = run(
        dir.path(),
        &args(&["run", "victim.fmu", "-o", "out.csv", "--quiet"]),
    );
    let message = stderr(&second);
    assert_eq!(second.status.code(), Some(1), "{message}");
    assert!(
        message.contains("being written by another run"),
        "{message}"
    );
    let first = first.wait_with_output().expect("first");
    assert_eq!(first.status.code(), Some(0), "{}", stderr(&first));
    let rows = rows(&dir.path().join("out.csv"));
    assert_eq!(rows.len(), 1001);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row[2], k as f64, "row {k} is not the first run's");
    }
}

/// Waits until `path` holds at least `lines` lines (a run or sweep under way has written them);
/// fails the test after 30 s.
fn wait_for_lines(path: &Path, lines: usize) {
    let started = Instant::now();
    while fs::read_to_string(path).map_or(0, |t| t.lines().count()) < lines {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "{} never had {lines} lines",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// `sweep victim.fmu OPTIONS --metric final(victim.y) --quiet`, with `--resume` if `resume`.
fn victim_sweep(options: &[&str], resume: bool) -> Vec<String> {
    let mut list = args(&["sweep", "victim.fmu"]);
    list.extend(options.iter().map(|s| (*s).to_owned()));
    list.extend(args(&["--metric", "final(victim.y)", "--quiet"]));
    if resume {
        list.push("--resume".to_owned());
    }
    list
}

/// Sends `signal` (by name, via kill(1)) to the run once it has written some rows.
fn interrupt_run(signal: &str, extra: &[&str]) -> (tempfile::TempDir, std::process::Output) {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let mut list = args(&[
        "run",
        "victim.fmu",
        "-o",
        "out.csv",
        "--param",
        "victim.sleep_us=2000",
        "--stop-time",
        "20",
    ]);
    list.extend(extra.iter().map(|s| (*s).to_owned()));
    let child = command(dir.path(), &list)
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    wait_for_lines(&dir.path().join("out.csv.partial"), 20);
    let status = std::process::Command::new("kill")
        .args([format!("-{signal}"), child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let output = child.wait_with_output().expect("wait");
    (dir, output)
}

#[test]
fn sigint_and_sigterm_stop_the_run_with_every_row_and_no_temporary_directory() {
    for (signal, code) in [("INT", 130), ("TERM", 143), ("HUP", 129)] {
        let (dir, output) = interrupt_run(signal, &["--quiet"]);
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(code), "SIG{signal}: {message}");
        let rows = rows(&dir.path().join("out.csv.partial"));
        assert!(rows.len() >= 20, "{}", rows.len());
        let last = rows.last().expect("row");
        let expected = format!("interrupted by SIG{signal} at t = {}", last[0]);
        assert!(
            message.contains(&expected),
            "`{expected}` missing: {message}"
        );
        assert!(
            message.contains(&format!("{} rows in out.csv.partial", rows.len())),
            "{message}"
        );
        assert!(!dir.path().join("out.csv").exists());
        assert!(
            leftovers(dir.path()).is_empty(),
            "SIG{signal}: {:?}",
            leftovers(dir.path())
        );
    }
}

#[test]
fn an_interrupt_is_seen_quickly_without_recording_too() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let child = command(
        dir.path(),
        &args(&[
            "run",
            "victim.fmu",
            "--no-output",
            "--quiet",
            "--param",
            "victim.sleep_us=1000",
            "--stop-time",
            "100",
        ]),
    )
    .stderr(Stdio::piped())
    .spawn()
    .expect("spawn");
    std::thread::sleep(Duration::from_millis(300));
    let sent = Instant::now();
    std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    let output = child.wait_with_output().expect("wait");
    assert_eq!(output.status.code(), Some(130), "{}", stderr(&output));
    // 64 ticks of ~1 ms at most between two polls, plus process exit.
    assert!(
        sent.elapsed() < Duration::from_millis(500),
        "{:?}",
        sent.elapsed()
    );
    assert!(
        leftovers(dir.path()).is_empty(),
        "{:?}",
        leftovers(dir.path())
    );
}

#[test]
fn negative_numbers_reach_the_real_checks() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    for (option, value, expected) in [
        ("--step", "-0.002", "step size -0.002 must be positive"),
        ("--start-time", "-inf", "must be finite"),
        (
            "--call-timeout",
            "-1",
            "--call-timeout -1: must be a positive",
        ),
        ("--tolerance", "-1", "tolerance -1 must be positive"),
    ] {
        let output = run(
            dir.path(),
            &args(&["run", "victim.fmu", "--no-output", option, value]),
        );
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(2), "{option} {value}: {message}");
        assert!(message.contains(expected), "{option} {value}: {message}");
        assert!(!message.contains("unexpected argument"), "{message}");
    }
    // A negative start time is legal.
    let output = run(
        dir.path(),
        &args(&[
            "run",
            "victim.fmu",
            "-o",
            "neg.csv",
            "--quiet",
            "--start-time",
            "-0.01",
            "--stop-time",
            "0",
        ]),
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert_eq!(rows(&dir.path().join("neg.csv"))[0][0], -0.01);
}

#[test]
fn a_second_signal_ends_a_stuck_run_at_once_with_every_completed_row() {
    // The victim's steps take no time, so its rows wait to be written with the next one, which
    // a hung step never gives: the second signal lost them all. The first one now has them
    // written at once and, once the step has not returned for a second, says what it waits for.
    for gap in [Duration::from_millis(200), Duration::from_millis(1500)] {
        let dir = tempfile::tempdir().expect("dir");
        write_victim(dir.path());
        let mut list = args(&["run", "victim.fmu", "-o", "out.csv", "--quiet"]);
        // Stuck for ever in its 50th step: the first SIGINT waits for that step.
        list.extend(act(Action::Hang, 50));
        let child = command(dir.path(), &list)
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn");
        std::thread::sleep(Duration::from_millis(400));
        let kill = |signal: &str| {
            std::process::Command::new("kill")
                .args([signal, &child.id().to_string()])
                .status()
                .expect("kill")
        };
        kill("-INT");
        std::thread::sleep(gap);
        let sent = Instant::now();
        kill("-INT");
        let output = child.wait_with_output().expect("wait");
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(130), "{message}");
        assert!(
            sent.elapsed() < Duration::from_secs(2),
            "{:?}",
            sent.elapsed()
        );
        // Whole rows only (checked by `rows`): t = 0 and the 49 steps before the hung one.
        let rows = rows(&dir.path().join("out.csv.partial"));
        assert_eq!(rows.len(), 50, "{gap:?}: {message}");
        assert!(!dir.path().join("out.csv").exists());
        let note = "note: SIGINT: waiting for fmi2DoStep of component `victim` at t = 0.049 to \
                    return (a call in process cannot be stopped); every completed row (50) is in \
                    out.csv.partial; a second SIGINT ends the process at once";
        assert_eq!(
            message.contains(note),
            gap > Duration::from_secs(1),
            "{gap:?}: {message}"
        );
    }
}

#[test]
fn an_fmu_whose_steps_return_pending_is_awaited_and_the_run_completes() {
    for placement in [&[][..], &["--isolate", "all"][..]] {
        let dir = tempfile::tempdir().expect("dir");
        write_victim(dir.path());
        let mut list = args(&["run", "victim.fmu", "-o", "out.csv", "--quiet"]);
        list.extend(args(placement));
        list.extend(act(Action::Pending, 1));
        let output = run(dir.path(), &list);
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(0), "{placement:?}: {message}");
        assert!(!message.contains("fmi2Pending"), "{message}");
        let rows = rows(&dir.path().join("out.csv"));
        assert_eq!(rows.len(), 1001, "{placement:?}");
        assert_eq!(rows[1000][0], 1.0);
    }
}

#[test]
fn an_asynchronous_step_that_never_ends_is_caught_by_the_call_timeout() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let mut list = args(&[
        "run",
        "victim.fmu",
        "-o",
        "out.csv",
        "--quiet",
        "--call-timeout",
        "0.5",
    ]);
    list.extend(act(Action::PendingForEver, 10));
    // The polling of fmi2GetStatus is part of the call the timeout bounds.
    let message = ended_by_the_call_timeout(dir.path(), &list);
    for part in [
        "fmi2DoStep",
        "`victim`",
        "t = 0.009",
        "(--call-timeout 0.5)",
    ] {
        assert!(message.contains(part), "`{part}` missing: {message}");
    }
    assert_eq!(rows(&dir.path().join("out.csv.partial")).len(), 10);
}

#[test]
fn a_step_returning_an_invalid_status_fails_the_run_as_such_not_as_fatal() {
    for placement in [&[][..], &["--isolate", "all"][..]] {
        let dir = tempfile::tempdir().expect("dir");
        write_victim(dir.path());
        let mut list = args(&["run", "victim.fmu", "-o", "out.csv", "--quiet"]);
        list.extend(args(placement));
        list.extend(act(Action::ReturnInvalidStatus, 5));
        let output = run(dir.path(), &list);
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(3), "{placement:?}: {message}");
        assert!(
            message.contains("fmi2DoStep") && message.contains("the invalid status 42"),
            "{placement:?}: {message}"
        );
        assert!(!message.contains("fmi2Fatal"), "{placement:?}: {message}");
        assert_eq!(rows(&dir.path().join("out.csv.partial")).len(), 5);
    }
}

#[test]
fn a_message_logged_with_an_invalid_status_is_shown_with_it_not_as_fatal() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let mut list = args(&["run", "victim.fmu", "-o", "out.csv"]);
    list.extend(act(Action::LogInvalidStatus, 3));
    let output = run(dir.path(), &list);
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(0), "{message}");
    assert!(
        message.contains("[status 9]") && message.contains("logged with status 9"),
        "{message}"
    );
    assert!(!message.contains("fmi2Fatal"), "{message}");
}

#[test]
fn a_types_platform_other_than_default_is_refused_as_bad_input() {
    for placement in [&[][..], &["--isolate", "all"][..]] {
        let dir = tempfile::tempdir().expect("dir");
        write_weird_platform_victim(dir.path());
        let mut list = args(&["run", "victim.fmu", "-o", "out.csv", "--quiet"]);
        list.extend(args(placement));
        let output = run(dir.path(), &list);
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(2), "{placement:?}: {message}");
        assert!(
            message.contains("fmi2GetTypesPlatform() returned \"x86_64-weird\"")
                && message.contains("misbehave.so"),
            "{placement:?}: {message}"
        );
        assert!(!dir.path().join("out.csv").exists());
        assert!(!dir.path().join("out.csv.partial").exists());
    }
}

/// An FMU's `exit()` in one run of a sweep ends the sweep with exit 3 (never 0), names the
/// component and the call (sweep runs track their calls), and removes the unpacked FMUs: the
/// process ends without unwinding, so only the abort hook can.
#[test]
fn an_fmu_calling_exit_in_a_sweep_ends_it_with_3_and_leaves_nothing() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let sets: String = std::iter::once("victim.action,victim.act_at\n".to_owned())
        .chain((0..40).map(|i| {
            let action = if i == 25 {
                Action::Exit
            } else {
                Action::Nothing
            };
            format!("{},10\n", action as i32)
        }))
        .collect();
    fs::write(dir.path().join("sets.csv"), sets).expect("sets");
    let list = args(&[
        "sweep",
        "victim.fmu",
        "--sets",
        "sets.csv",
        "--metric",
        "final(victim.y)",
        "-j",
        "2",
        "-o",
        "summary.csv",
        "--quiet",
    ]);
    let output = run(dir.path(), &list);
    let message = stderr(&output);
    assert_eq!(
        output.status.code(),
        Some(3),
        "{message} {}",
        fs::read_to_string(dir.path().join("summary.csv")).unwrap_or_default()
    );
    assert!(
        message.contains("exit()")
            && message.contains("fmi2DoStep of component `victim`")
            && !message.contains("set_call_tracking"),
        "{message}"
    );
    assert!(
        leftovers(dir.path()).is_empty(),
        "{:?}",
        leftovers(dir.path())
    );
}

/// `--resume` skips finished runs by their number and values: a summary whose first of three
/// identical sets finished runs the other two (keyed on the values alone, all three counted as
/// done, and the sweep reported success with two runs missing).
#[test]
fn resume_runs_every_repeated_set_that_has_no_row() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    fs::write(
        dir.path().join("sets.csv"),
        "victim.act_at\n-1\n-1\n-1\n7\n",
    )
    .expect("sets");
    let sweep = |extra: &[&str]| {
        let mut list = args(&[
            "sweep",
            "victim.fmu",
            "--sets",
            "sets.csv",
            "--metric",
            "final(victim.y)",
            "-j",
            "1",
            "-o",
            "summary.csv",
            "--quiet",
        ]);
        list.extend(extra.iter().map(|s| (*s).to_owned()));
        run(dir.path(), &list)
    };
    let output = sweep(&[]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let summary = dir.path().join("summary.csv");
    let full = fs::read_to_string(&summary).expect("summary");
    // What a sweep killed after its first run leaves: the header and run 0.
    let first_two: String = full.lines().take(2).map(|l| format!("{l}\n")).collect();
    fs::write(&summary, first_two).expect("cut");
    let output = sweep(&["--resume"]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = fs::read_to_string(&summary).expect("summary");
    let mut runs: Vec<&str> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().expect("run"))
        .collect();
    runs.sort_unstable();
    assert_eq!(runs, ["0", "1", "2", "3"], "{text}");
}

/// A second sweep on a summary that a running sweep writes is refused (exit 1), with or without
/// `--resume`: both had written into it, interleaving rows, and exited 0.
#[test]
fn a_summary_being_written_is_refused_to_a_second_sweep() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let list = |resume: bool| {
        victim_sweep(
            &[
                "--grid",
                "victim.sleep_us=3000,3001,3002,3003,3004,3005",
                "-j",
                "1",
                "-o",
                "summary.csv",
            ],
            resume,
        )
    };
    let mut first = command(dir.path(), &list(false)).spawn().expect("spawn");
    let summary = dir.path().join("summary.csv");
    wait_for_lines(&summary, 1);
    for resume in [false, true] {
        let output = run(dir.path(), &list(resume));
        let message = stderr(&output);
        if first.try_wait().expect("wait").is_some() {
            panic!("the first sweep ended too early for the test: {message}");
        }
        let expected = if resume {
            (Some(1), "being written by another sweep")
        } else {
            (Some(2), "exists: add --resume")
        };
        assert_eq!(output.status.code(), expected.0, "{message}");
        assert!(message.contains(expected.1), "{message}");
    }
    assert!(first.wait().expect("first ends").success());
    let text = fs::read_to_string(&summary).expect("summary");
    assert_eq!(text.lines().count(), 1 + 6, "{text}");
}

/// A sweep stopped by SIGINT writes no Parquet table (it had one under the final name holding
/// the finished rows, with metadata naming every run), says that `--resume` writes it, and
/// `--resume` does; a run pointed at the summary while the sweep writes it is refused (it
/// replaced the summary under the sweep, which lost every row).
#[test]
fn an_interrupted_sweep_leaves_its_summary_whole_and_its_parquet_to_the_resume() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let list = |resume: bool| {
        victim_sweep(
            &[
                "--grid",
                "victim.sleep_us=2000:lin:2000:40",
                "--stop-time",
                "0.05",
                "-j",
                "1",
                "-o",
                "s.csv",
                "--parquet",
                "s.parquet",
                "--series-dir",
                "series",
            ],
            resume,
        )
    };
    let first = command(dir.path(), &list(false))
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let summary = dir.path().join("s.csv");
    wait_for_lines(&summary, 3);
    let output = run(
        dir.path(),
        &args(&["run", "victim.fmu", "-o", "s.csv", "--quiet"]),
    );
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(1), "{message}");
    assert!(
        message.contains("being written by another command"),
        "{message}"
    );
    let status = std::process::Command::new("kill")
        .args(["-INT", &first.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let output = first.wait_with_output().expect("wait");
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(130), "{message}");
    assert!(
        message.contains("--resume continues and writes s.parquet"),
        "{message}"
    );
    // The run the interrupt stopped left its series so far, which the message names.
    assert!(
        message.contains("what the stopped runs recorded is in series/run_*.csv.partial (1 file)"),
        "{message}"
    );
    assert!(!dir.path().join("s.parquet").exists());
    let text = fs::read_to_string(&summary).expect("summary");
    assert!(text.starts_with("run,victim.sleep_us,status"), "{text}");
    let finished = text.lines().count() - 1;
    assert!((2..40).contains(&finished), "{finished}");

    let output = run(dir.path(), &list(true));
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    use parquet::file::reader::{FileReader as _, SerializedFileReader};
    let file = fs::File::open(dir.path().join("s.parquet")).expect("parquet");
    let reader = SerializedFileReader::new(file).expect("read parquet");
    assert_eq!(reader.metadata().file_metadata().num_rows(), 40);
    assert!(!dir.path().join("s.parquet.partial").exists());
    // --resume ran the stopped set again, whose series replaced its `.partial`.
    let left: Vec<_> = fs::read_dir(dir.path().join("series"))
        .expect("series")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|name| name.ends_with(".partial"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

/// A second sweep on another summary but the same `--series-dir` is refused: after the first
/// (without `--resume`) because the directory holds its series, during it because the first
/// holds the directory's lock. It replaced the first sweep's `run_NNNNN.csv` silently, so that
/// the first summary no longer matched its series.
#[test]
fn a_series_directory_of_another_sweep_is_not_overwritten() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let sweep = |summary: &str, sleep: &str, extra: &[&str]| {
        let grid = format!("victim.sleep_us={sleep}");
        let mut options = vec![
            "--grid",
            &grid,
            "--stop-time",
            "0.02",
            "-j",
            "1",
            "-o",
            summary,
        ];
        options.extend(["--series-dir", "series"]);
        options.extend(extra.iter().copied().filter(|&e| e != "--resume"));
        victim_sweep(&options, extra.contains(&"--resume"))
    };
    let output = run(dir.path(), &sweep("a.csv", "0,1", &[]));
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let first = fs::read(dir.path().join("series/run_00000.csv")).expect("series");
    let output = run(dir.path(), &sweep("b.csv", "0,1,2", &[]));
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(2), "{message}");
    assert!(
        message.contains("already holds series files (run_00000.csv and 1 more), of another sweep"),
        "{message}"
    );
    assert!(!dir.path().join("b.csv").exists());
    assert_eq!(
        fs::read(dir.path().join("series/run_00000.csv")).unwrap(),
        first
    );
    // --resume of a summary that does not exist resumes nothing: the series are still another's.
    let output = run(dir.path(), &sweep("e.csv", "0,1", &["--resume"]));
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert_eq!(
        fs::read(dir.path().join("series/run_00000.csv")).unwrap(),
        first
    );
    // Its own series are no obstacle to --resume.
    let output = run(dir.path(), &sweep("a.csv", "0,1", &["--resume"]));
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));

    // While a sweep writes the directory, a second one (emptied directory, --resume or not)
    // is refused by its lock.
    fs::remove_dir_all(dir.path().join("series")).expect("empty it");
    let mut slow = command(dir.path(), &sweep("c.csv", "5000:lin:5000:20", &[]))
        .spawn()
        .expect("spawn");
    wait_for_lines(&dir.path().join("c.csv"), 2);
    let output = run(dir.path(), &sweep("d.csv", "0", &["--resume"]));
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(1), "{message}");
    assert!(
        message.contains("is being written by another sweep"),
        "{message}"
    );
    assert!(
        slow.try_wait().expect("wait").is_none(),
        "ended too early for the test"
    );
    assert!(slow.wait().expect("slow ends").success());
}

/// A summary that cannot grow (a file-size limit, as a full disk) stops the sweep at once with
/// the number of runs it holds and the way on (it ran every remaining set for nothing, and
/// said only "File too large"); `--resume` then completes it.
#[test]
fn a_summary_that_cannot_grow_stops_the_sweep_and_resume_completes_it() {
    let dir = tempfile::tempdir().expect("dir");
    write_victim(dir.path());
    let list = |resume: bool| {
        victim_sweep(
            &[
                "--grid",
                "victim.sleep_us=0:1:1000",
                "--stop-time",
                "0.01",
                "-j",
                "2",
                "-o",
                "s.csv",
            ],
            resume,
        )
    };
    // 30 KiB: the FMU unpacks, the summary of 1001 runs does not fit.
    let output = std::process::Command::new("sh")
        .arg("-c")
        .arg("ulimit -f 60 && exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_orchestrator"))
        .args(list(false))
        .current_dir(dir.path())
        .output()
        .expect("sh");
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(1), "{message}");
    let kept = fs::read_to_string(dir.path().join("s.csv")).expect("summary");
    let whole = kept.lines().count() - 2;
    assert!(
        message.contains("File too large")
            && (message.contains(&format!("the {whole} runs written before it"))
                || message.contains(&format!("the {} runs written before it", whole + 1))),
        "{message}"
    );
    let output = run(dir.path(), &list(true));
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let rows = fs::read_to_string(dir.path().join("s.csv")).expect("summary");
    assert_eq!(rows.lines().count(), 1 + 1001);
}
