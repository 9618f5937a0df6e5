//! The `orchestrator` binary: run, info, exit codes.

mod support;

use std::fs;
use std::path::Path;
use std::process::{Command, Output};

use support::*;

fn orchestrator(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_orchestrator"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run orchestrator")
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// The command ended with exit code `code` and said `needle` on standard error.
fn assert_refused(output: &Output, code: i32, needle: &str) {
    let text = stderr(output);
    assert_eq!(output.status.code(), Some(code), "{text}");
    assert!(text.contains(needle), "`{needle}` missing in: {text}");
}

#[test]
fn run_single_fmu_writes_csv() {
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Source);
    let output = orchestrator(
        &[
            "run",
            "source.fmu",
            "--stop-time",
            "1",
            "--step",
            "0.1",
            "--output",
            "out.csv",
            "--param",
            "source.k=2",
            "--param",
            "source.y0=0.5",
            "--quiet",
        ],
        dir.path(),
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = fs::read_to_string(dir.path().join("out.csv")).expect("csv");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "time,source.y,source.steps,source.positive,source.last_h"
    );
    assert_eq!(lines.len(), 12);
    let last: Vec<f64> = lines[11]
        .split(',')
        .map(|v| v.parse().expect("number"))
        .collect();
    assert_eq!(last[0], 1.0);
    assert_eq!(last[1], 2.0 * 1.0f64.sin() + 0.5);
    assert_eq!(last[2], 10.0);
    assert_eq!(last[3], 1.0);
}

/// With standard error or output closed (`2>&1 | head -c 1`), a run that finished is a success
/// with its results on disk, and `info` ends quietly: the closing lines cannot be written, which
/// panicked (exit 101).
#[test]
fn closed_standard_streams_do_not_turn_success_into_a_crash() {
    use std::process::Stdio;
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Source);
    let spawn = |args: &[&str], close_stdout: bool| {
        let mut child = Command::new(env!("CARGO_BIN_EXE_orchestrator"))
            .args(args)
            .current_dir(dir.path())
            .stdout(if close_stdout {
                Stdio::piped()
            } else {
                Stdio::null()
            })
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn");
        // Closed before the child writes anything: each write meets a broken pipe.
        drop(child.stderr.take());
        drop(child.stdout.take());
        child.wait().expect("wait")
    };
    let status = spawn(
        &[
            "run",
            "source.fmu",
            "--stop-time",
            "1",
            "--step",
            "0.1",
            "-o",
            "out.csv",
        ],
        false,
    );
    assert_eq!(status.code(), Some(0));
    assert_eq!(
        fs::read_to_string(dir.path().join("out.csv"))
            .expect("csv")
            .lines()
            .count(),
        12
    );
    // A failing run keeps its own exit code.
    let status = spawn(
        &["run", "source.fmu", "--stop-time", "1", "--step", "0"],
        false,
    );
    assert_eq!(status.code(), Some(2));
    let status = spawn(&["info", "source.fmu"], true);
    assert_eq!(status.code(), Some(0));
}

#[test]
fn run_uses_the_default_experiment_and_records_patterns() {
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Source);
    let output = orchestrator(
        &[
            "run",
            "source.fmu",
            "--record",
            "*.steps",
            "--record-every",
            "5",
        ],
        dir.path(),
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    // DefaultExperiment: stop 1, step 0.1; default output file <stem>_out.csv.
    let text = fs::read_to_string(dir.path().join("source_out.csv")).expect("csv");
    assert_eq!(text, "time,source.steps\n0.0,0\n0.5,5\n1.0,10\n");
    assert!(stderr(&output).contains("10 steps"), "{}", stderr(&output));
}

#[test]
fn the_warnings_of_a_model_description_are_shown_by_run_sweep_and_info() {
    // A DefaultExperiment stepSize of -1 is not refused but ignored: said with its line, where
    // it was silent (the run only said that no step was given).
    let dir = tempfile::tempdir().expect("dir");
    let description = model_description(Model::Source);
    let start = description
        .find("<DefaultExperiment")
        .expect("DefaultExperiment");
    let end = start + description[start..].find("/>").expect("end") + 2;
    let description = format!(
        "{}<DefaultExperiment startTime=\"0\" stopTime=\"2\" stepSize=\"-1\"/>{}",
        &description[..start],
        &description[end..]
    );
    let line = description[..start].lines().count();
    let binary = fs::read(library(Model::Source)).expect("read compiled model");
    write_zip(
        &dir.path().join("negstep.fmu"),
        &[
            ("modelDescription.xml", description.as_bytes()),
            ("binaries/linux64/source.so", &binary),
        ],
    );
    let expected = format!(
        "modelDescription.xml line {line}, column 3: DefaultExperiment: stepSize -1 is not positive and is ignored (treated as absent) (FMI 2.0 §2.2.5)"
    );
    let output = orchestrator(&["run", "negstep.fmu", "--no-output"], dir.path());
    assert_refused(&output, 0, &format!("warning: FMU negstep.fmu: {expected}"));
    let output = orchestrator(
        &["run", "negstep.fmu", "--no-output", "--quiet"],
        dir.path(),
    );
    assert!(!stderr(&output).contains("warning:"), "{}", stderr(&output));
    let output = orchestrator(
        &[
            "sweep",
            "negstep.fmu",
            "--grid",
            "negstep.k=1,2",
            "--metric",
            "max(negstep.steps)",
        ],
        dir.path(),
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert_eq!(
        stderr(&output).matches("warning: FMU").count(),
        1,
        "once per FMU: {}",
        stderr(&output)
    );
    let output = orchestrator(&["info", "negstep.fmu"], dir.path());
    let text = String::from_utf8_lossy(&output.stdout).into_owned();
    assert!(
        text.contains(&format!("Warnings (1)\n\n  {expected}\n")),
        "{text}"
    );
    // A well-formed FMU has none.
    write_fmu(dir.path(), Model::Source);
    let output = orchestrator(&["run", "source.fmu", "--no-output"], dir.path());
    assert!(!stderr(&output).contains("warning:"), "{}", stderr(&output));
    let output = orchestrator(&["info", "source.fmu"], dir.path());
    assert!(!String::from_utf8_lossy(&output.stdout).contains("Warnings"));
}

#[test]
fn control_characters_from_the_files_read_reach_the_terminal_escaped() {
    // A carriage return in a model description (legal XML as `&#13;`) made `info` overwrite
    // the start of its own line, and an escape sequence in a file name or a message could
    // clear the screen or retitle the window: `info` and every message print them escaped.
    let dir = tempfile::tempdir().expect("dir");
    let description = model_description(Model::Source);
    let at = description.find("modelName=").expect("modelName");
    let description = format!(
        "{}description=\"shown&#13;hidden\" {}",
        &description[..at],
        &description[at..]
    );
    let binary = fs::read(library(Model::Source)).expect("read compiled model");
    write_zip(
        &dir.path().join("cr.fmu"),
        &[
            ("modelDescription.xml", description.as_bytes()),
            ("binaries/linux64/source.so", &binary),
        ],
    );
    let output = orchestrator(&["info", "cr.fmu"], dir.path());
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = String::from_utf8_lossy(&output.stdout).into_owned();
    assert!(!text.contains('\r'), "{text:?}");
    assert!(
        text.contains("Description        shown\\rhidden\n"),
        "{text}"
    );
    // The raw byte cannot enter through XML (the reader refuses it), but a file name can.
    let output = orchestrator(&["info", "\u{1b}[2J\u{1b}]0;owned\u{7}.fmu"], dir.path());
    assert_refused(&output, 2, "\\u{1b}[2J\\u{1b}]0;owned\\u{7}.fmu");
    assert!(
        !stderr(&output).contains(['\u{1b}', '\u{7}']),
        "{:?}",
        stderr(&output)
    );
}

#[test]
fn a_file_size_limit_ends_the_run_with_a_message_and_whole_rows() {
    // `ulimit -f` (as a full disk) killed the run with SIGXFSZ in the middle of a row, with no
    // message; with the signal ignored it said "every completed row (N)" of a file holding
    // fewer, the last one cut.
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Source);
    let output = Command::new("sh")
        .arg("-c")
        // 32 KiB: a few thousand rows of the 100,000.
        .arg(
            "ulimit -f 64 && exec \"$0\" run source.fmu --stop-time 10000 --step 0.1 -q -o out.csv",
        )
        .arg(env!("CARGO_BIN_EXE_orchestrator"))
        .current_dir(dir.path())
        .output()
        .expect("sh");
    let text = stderr(&output);
    assert_eq!(output.status.code(), Some(1), "{text}");
    assert!(text.contains("File too large"), "{text}");
    let data = fs::read_to_string(dir.path().join("out.csv.partial")).expect("partial");
    assert!(data.ends_with('\n'), "a cut row at the end");
    let rows = data.lines().count() - 1;
    assert!(rows > 100, "{rows}");
    let header: Vec<&str> = data.lines().next().expect("header").split(',').collect();
    let steps = header
        .iter()
        .position(|&c| c == "source.steps")
        .expect("column");
    for (k, line) in data.lines().skip(1).enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), header.len(), "row {k}: {line}");
        assert_eq!(fields[steps], k.to_string(), "row {k}: {line}");
    }
    assert!(
        text.contains(&format!("{rows} of the ")),
        "the message counts the rows on disk ({rows}): {text}"
    );
    // No room to unpack the FMU: the machine's failure (1), not bad input (2).
    let output = Command::new("sh")
        .arg("-c")
        .arg("ulimit -f 1 && exec \"$0\" run source.fmu --no-output -q")
        .arg(env!("CARGO_BIN_EXE_orchestrator"))
        .current_dir(dir.path())
        .output()
        .expect("sh");
    assert_refused(&output, 1, "cannot unpack");
}

#[test]
fn a_finished_run_whose_result_cannot_be_put_in_place_says_where_it_is() {
    // Another command took the target's lock, or replaced the `.partial`, while the run wrote:
    // the rename is refused, and the message said "the run did not finish" (and, for a
    // replaced file, that the rows were in it).
    for replace in [false, true] {
        let dir = tempfile::tempdir().expect("dir");
        write_fmu(dir.path(), Model::Source);
        let target = dir.path().join("out.csv");
        fs::write(&target, "old\n").expect("old result");
        let child = Command::new(env!("CARGO_BIN_EXE_orchestrator"))
            // 10^8 steps (a few seconds), one row in 1000.
            .args([
                "run",
                "source.fmu",
                "--stop-time",
                "10000000",
                "--step",
                "0.1",
                "--record-every",
                "1000",
                "-q",
                "-o",
                "out.csv",
            ])
            .current_dir(dir.path())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("spawn");
        let partial = dir.path().join("out.csv.partial");
        let started = std::time::Instant::now();
        while fs::metadata(&partial).map_or(0, |m| m.len()) < 1000 {
            assert!(started.elapsed().as_secs() < 30, "no rows");
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        let _lock = if replace {
            let other = dir.path().join("other");
            fs::write(&other, "someone else's\n").expect("other");
            fs::rename(&other, &partial).expect("replace");
            None
        } else {
            let file = fs::File::open(&target).expect("target");
            file.lock().expect("lock");
            Some(file)
        };
        let output = child.wait_with_output().expect("wait");
        let text = stderr(&output);
        assert_eq!(output.status.code(), Some(1), "{text}");
        assert!(!text.contains("did not finish"), "{text}");
        assert_eq!(fs::read_to_string(&target).unwrap(), "old\n");
        if replace {
            assert!(
                text.contains("was replaced or removed by another process"),
                "{text}"
            );
            assert!(text.contains("rows went with the replaced file"), "{text}");
        } else {
            let rows = fs::read_to_string(&partial)
                .expect("partial")
                .lines()
                .count()
                - 1;
            assert_eq!(rows, 100_001);
            assert!(text.contains("being written by another command"), "{text}");
            assert!(
                text.contains(&format!(
                    "the run finished: its complete result ({rows} rows) is in out.csv.partial, not renamed"
                )),
                "{text}"
            );
        }
    }
}

#[test]
fn serve_refuses_limits_under_which_no_master_could_connect() {
    // `--max-message 0` refused every Hello with a message about frame sizes, and
    // `--connections 0` exited at once; both were accepted.
    let dir = tempfile::tempdir().expect("dir");
    for (option, value) in [("--max-message", "1023"), ("--connections", "0")] {
        let output = orchestrator(&["serve", option, value], dir.path());
        assert_refused(
            &output,
            2,
            &format!("invalid value '{value}' for '{option}"),
        );
    }
}

#[test]
fn a_partial_file_planted_as_a_link_is_refused_and_changes_nothing() {
    // `<output>.partial` was opened through a symbolic or hard link: a link planted there to
    // the run's own FMU (or any file) had it overwritten with CSV.
    let dir = tempfile::tempdir().expect("dir");
    let fmu = write_fmu(dir.path(), Model::Source);
    let before = fs::read(&fmu).expect("fmu");
    std::os::unix::fs::symlink(&fmu, dir.path().join("out.csv.partial")).expect("symlink");
    let output = orchestrator(&["run", "source.fmu", "-q", "-o", "out.csv"], dir.path());
    assert_refused(
        &output,
        2,
        "through out.csv.partial: it is a symbolic link; remove it",
    );
    fs::hard_link(&fmu, dir.path().join("hard.csv.partial")).expect("hard link");
    let output = orchestrator(&["run", "source.fmu", "-q", "-o", "hard.csv"], dir.path());
    assert_refused(&output, 2, "it is a file with 2 names (a hard link");
    std::os::unix::fs::symlink(&fmu, dir.path().join("summary.csv")).expect("symlink");
    let output = orchestrator(
        &[
            "sweep",
            "source.fmu",
            "--grid",
            "source.k=1,2",
            "--metric",
            "max(source.y)",
            "-o",
            "summary.csv",
        ],
        dir.path(),
    );
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert_eq!(fs::read(&fmu).expect("fmu"), before, "the FMU is untouched");
    assert!(!dir.path().join("out.csv").exists() && !dir.path().join("hard.csv").exists());
    // A FIFO there (no reader: the open fails) is refused the same way, not as an I/O error.
    let made = Command::new("mkfifo")
        .arg(dir.path().join("fifo.csv.partial"))
        .status()
        .expect("mkfifo");
    assert!(made.success());
    let output = orchestrator(&["run", "source.fmu", "-q", "-o", "fifo.csv"], dir.path());
    assert_refused(&output, 2, "it is not a regular file");
}

#[test]
fn outputs_and_token_files_that_cannot_work_are_refused_before_the_run() {
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Source);
    // A trailing slash (the run went to its end, then failed with "Not a directory", exit 1).
    let output = orchestrator(&["run", "source.fmu", "-q", "-o", "out.csv/"], dir.path());
    assert_refused(&output, 2, "it ends with `/`, which names a directory");
    // A name that fits, but not with `.partial` (exit 1, "File name too long", late).
    let long = format!("{}.csv", "x".repeat(246));
    let output = orchestrator(&["run", "source.fmu", "-q", "-o", &long], dir.path());
    assert_refused(&output, 2, "its file name has 250 bytes; with `.partial`");
    // A token file that is a FIFO: the read blocked for ever, and Ctrl-C with it.
    let fifo = dir.path().join("token.fifo");
    let made = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(made.success());
    let output = orchestrator(
        &[
            "run",
            "source.fmu",
            "-q",
            "--no-output",
            "--token-file",
            "token.fifo",
        ],
        dir.path(),
    );
    assert_refused(&output, 2, "--token-file token.fifo: not a regular file");
}

#[test]
fn sweep_values_no_run_could_read_are_bad_input_before_the_first_run() {
    // They were one failed run each, and the sweep exited 3 as for an FMU failure.
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Source);
    // A blank line in between: the csv reader skips it, and the line named is the record's.
    fs::write(dir.path().join("bad.csv"), "source.k\n1\n\nabc\n").expect("csv");
    let sweep = |extra: &[&str]| {
        let mut args = vec!["sweep", "source.fmu", "--metric", "max(source.y)", "-q"];
        args.extend_from_slice(extra);
        orchestrator(&args, dir.path())
    };
    let output = sweep(&["--sets", "bad.csv", "-o", "a.csv"]);
    assert_refused(
        &output,
        2,
        "bad.csv line 4: parameter `source.k`: `abc` is not a Real number",
    );
    assert!(!dir.path().join("a.csv").exists(), "nothing ran");
    let output = sweep(&["--grid", "source.k=1,nan", "-o", "b.csv"]);
    assert_refused(
        &output,
        2,
        "the set of run 1: parameter `source.k`: the value NaN is not finite",
    );
    let output = sweep(&["--grid", "source.mode=slow,nope", "-o", "c.csv"]);
    assert_refused(&output, 2, "`nope` is not an item of the enumeration");
}

/// An FMU whose DefaultExperiment gives no step size runs, as in fmpy, at its automatic interval,
/// and the run says so; it used to stop with "no step size".
#[test]
fn a_run_without_a_step_size_anywhere_takes_fmpys_default() {
    let dir = tempfile::tempdir().expect("dir");
    let description = model_description(Model::Source);
    let start = description
        .find("<DefaultExperiment")
        .expect("DefaultExperiment");
    let end = start + description[start..].find("/>").expect("end") + 2;
    let description = format!(
        "{}<DefaultExperiment startTime=\"0\" stopTime=\"2\"/>{}",
        &description[..start],
        &description[end..]
    );
    assert!(!description.contains("stepSize"), "{description}");
    let binary = fs::read(library(Model::Source)).expect("read compiled model");
    write_zip(
        &dir.path().join("nostep.fmu"),
        &[
            ("modelDescription.xml", description.as_bytes()),
            ("binaries/linux64/source.so", &binary),
        ],
    );
    let output = orchestrator(&["run", "nostep.fmu", "--record", "*.steps"], dir.path());
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let message = stderr(&output);
    assert!(
        message.contains("using 0.004 s (500 steps), fmpy's automatic interval")
            && message.contains("500 steps to t = 2"),
        "{message}"
    );
    let text = fs::read_to_string(dir.path().join("nostep_out.csv")).expect("csv");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 502, "{text}");
    assert_eq!(lines[501], "2.0,500");
    // --quiet leaves the note out; a sweep says it too.
    let output = orchestrator(&["run", "nostep.fmu", "--quiet", "-o", "q.csv"], dir.path());
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        !stderr(&output).contains("note: no step size"),
        "{}",
        stderr(&output)
    );
    let output = orchestrator(
        &[
            "sweep",
            "nostep.fmu",
            "--grid",
            "nostep.k=1,2",
            "--metric",
            "max(nostep.steps)",
        ],
        dir.path(),
    );
    assert_refused(&output, 0, "using 0.004 s (500 steps)");
    let summary = fs::read_to_string(dir.path().join("nostep_sweep.csv")).expect("summary");
    assert!(
        summary
            .lines()
            .skip(1)
            .all(|row| row.contains(",ok,500.0,")),
        "{summary}"
    );
    // A step given on the command line is taken without the note.
    let output = orchestrator(&["run", "nostep.fmu", "--step", "0.5"], dir.path());
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        !stderr(&output).contains("note: no step size"),
        "{}",
        stderr(&output)
    );
    assert!(stderr(&output).contains("4 steps"), "{}", stderr(&output));
}

/// A model identifier with `-` and `.` (binary FMUs of real tools have them) goes through the
/// description, the FMU and its library: the run works; one that would leave the platform
/// directory is refused.
#[test]
fn a_model_identifier_with_dashes_and_dots_runs() {
    let dir = tempfile::tempdir().expect("dir");
    let binary = fs::read(library(Model::Source)).expect("read compiled model");
    for (identifier, ok) in [("source-v1.2", true), ("..", false)] {
        let description = model_description(Model::Source).replace(
            r#"modelIdentifier="source""#,
            &format!(r#"modelIdentifier="{identifier}""#),
        );
        assert!(description.contains(identifier));
        let fmu = dir.path().join("dashed.fmu");
        write_zip(
            &fmu,
            &[
                ("modelDescription.xml", description.as_bytes()),
                (&format!("binaries/linux64/{identifier}.so"), &binary),
            ],
        );
        let output = orchestrator(&["run", "dashed.fmu", "--quiet", "-o", "d.csv"], dir.path());
        if ok {
            assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
            let text = fs::read_to_string(dir.path().join("d.csv")).expect("csv");
            assert!(text.lines().count() > 2, "{text}");
        } else {
            assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
            assert!(
                stderr(&output).contains("cannot name a library file"),
                "{}",
                stderr(&output)
            );
        }
    }
}

#[test]
fn exit_codes_distinguish_bad_input_from_fmu_failure() {
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Gain);
    fs::write(dir.path().join("corrupt.fmu"), b"not a zip").expect("write");

    let output = orchestrator(&["run", "corrupt.fmu", "--quiet"], dir.path());
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("corrupt.fmu"),
        "{}",
        stderr(&output)
    );

    let output = orchestrator(&["run", "gain.fmu", "--step", "0.3", "--quiet"], dir.path());
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));

    let output = orchestrator(
        &["run", "gain.fmu", "--param", "gain.nothing=1"],
        dir.path(),
    );
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("no variable `nothing`"),
        "{}",
        stderr(&output)
    );

    let output = orchestrator(&["run", "gain.fmu", "--frobnicate"], dir.path());
    assert_eq!(output.status.code(), Some(2));

    let output = orchestrator(
        &[
            "run",
            "gain.fmu",
            "--param",
            "gain.fail_at=0.5",
            "-o",
            "partial.csv",
            "--quiet",
        ],
        dir.path(),
    );
    assert_eq!(output.status.code(), Some(3), "{}", stderr(&output));
    let message = stderr(&output);
    assert!(
        message.contains("fmi2DoStep") && message.contains("injected failure"),
        "{message}"
    );
    // A failed run never leaves the target: every completed row is in the `.partial` file.
    assert!(!dir.path().join("partial.csv").exists());
    let text = fs::read_to_string(dir.path().join("partial.csv.partial")).expect("partial csv");
    assert_eq!(text.lines().count(), 1 + 6, "{text}");
}

#[test]
fn info_lists_capabilities_and_variables() {
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Gain);
    let output = orchestrator(&["info", "gain.fmu"], dir.path());
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = String::from_utf8_lossy(&output.stdout);
    for part in [
        "FMI Version        2.0",
        "CoSimulation",
        "linux64",
        "Get/Set FMU State                yes",
        "fail_at",
        "offset",
        "Integer",
    ] {
        assert!(text.contains(part), "`{part}` missing:\n{text}");
    }
    let output = orchestrator(&["info", "missing.fmu"], dir.path());
    assert_eq!(output.status.code(), Some(2));
}

/// `chain.ssd` in `dir`: source `src` -> gain `g1` (gain `k`), 0..0.5 s in steps of 0.1, with
/// the declared master `algorithm`.
fn write_chain_ssd(dir: &Path, k: f64, algorithm: Option<orchestrator::Algorithm>) {
    use orchestrator::spec::{
        ComponentSpec, ConnectionSpec, ExperimentSpec, Origin, SystemSpec, Value,
    };
    let component = |name: &str, model: Model, parameters| ComponentSpec {
        name: name.to_owned(),
        source: write_fmu(dir, model),
        shown_as: None,
        parameters,
        decimation: 1,
        origin: Origin::default(),
        placement: orchestrator::remote::Placement::default(),
    };
    let spec = SystemSpec {
        name: "chain".to_owned(),
        components: vec![
            component("src", Model::Source, vec![]),
            component(
                "g1",
                Model::Gain,
                vec![orchestrator::spec::ParameterSpec::new(
                    "k",
                    Value::Real(k),
                    Origin::default(),
                )],
            ),
        ],
        connections: vec![ConnectionSpec {
            from: ("src".to_owned(), "y".to_owned()),
            to: ("g1".to_owned(), "u".to_owned()),
            origin: Origin::default(),
        }],
        experiment: ExperimentSpec {
            start_time: Some(0.0),
            stop_time: Some(0.5),
            step_size: Some(0.1),
            algorithm,
        },
        coupling: None,
    };
    let ssd = orchestrator::ssp::write_ssd(&spec, dir, &|_, _| None);
    fs::write(dir.join("chain.ssd"), ssd).expect("write ssd");
}

#[test]
fn run_ssd_system_with_gauss_seidel() {
    let dir = tempfile::tempdir().expect("dir");
    write_chain_ssd(dir.path(), 2.0, None);
    let output = orchestrator(
        &[
            "run",
            "chain.ssd",
            "--algorithm",
            "gauss-seidel",
            "--record",
            "*.y",
            "-o",
            "gs.csv",
            "--quiet",
        ],
        dir.path(),
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = fs::read_to_string(dir.path().join("gs.csv")).expect("csv");
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect();
    assert_eq!(text.lines().next(), Some("time,src.y,g1.y"));
    assert_eq!(rows.len(), 6);
    for row in &rows {
        assert_eq!(
            row[2],
            2.0 * row[1],
            "Gauss-Seidel: no lag through the gain"
        );
    }
}

fn single_value(dir: &Path, csv: &str, column: usize) -> f64 {
    let text = fs::read_to_string(dir.join(csv)).expect("csv");
    let last = text.lines().last().expect("a row");
    last.split(',')
        .nth(column)
        .expect("column")
        .parse()
        .expect("number")
}

#[test]
fn enumeration_parameters_take_item_names_or_values() {
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Source);
    let run = |value: &str| {
        orchestrator(
            &[
                "run",
                "source.fmu",
                "--param",
                &format!("source.mode={value}"),
                "--record",
                "source.mode",
                "-o",
                "mode.csv",
                "--quiet",
            ],
            dir.path(),
        )
    };
    for (given, expected) in [("fast", 5.0), ("slow", 2.0), ("5", 5.0), (" off ", 1.0)] {
        let output = run(given);
        assert_eq!(
            output.status.code(),
            Some(0),
            "{given}: {}",
            stderr(&output)
        );
        assert_eq!(single_value(dir.path(), "mode.csv", 1), expected, "{given}");
    }
    for bad in ["warp", "3", "FAST"] {
        let output = run(bad);
        assert_eq!(output.status.code(), Some(2), "{bad}: {}", stderr(&output));
        let message = stderr(&output);
        assert!(
            message.contains(&format!("`{bad}` is not an item"))
                && message.contains("off (1), slow (2), fast (5)"),
            "{message}"
        );
    }
}

#[test]
fn boolean_parameters_take_true_false_one_zero() {
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Gain);
    // gain: y = hold ? 0 : k*u + offset; with offset 3 the output shows whether hold was set.
    for (given, expected) in [("true", 0.0), ("1", 0.0), ("false", 3.0), ("0", 3.0)] {
        let output = orchestrator(
            &[
                "run",
                "gain.fmu",
                "--param",
                &format!("gain.hold={given}"),
                "--param",
                "gain.offset=3",
                "--record",
                "gain.y",
                "-o",
                "hold.csv",
                "--quiet",
            ],
            dir.path(),
        );
        assert_eq!(
            output.status.code(),
            Some(0),
            "{given}: {}",
            stderr(&output)
        );
        assert_eq!(single_value(dir.path(), "hold.csv", 1), expected, "{given}");
    }
    let output = orchestrator(
        &["run", "gain.fmu", "--param", "gain.hold=yes", "--quiet"],
        dir.path(),
    );
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    // The same variable twice is a slip, not an override.
    let output = orchestrator(
        &[
            "run",
            "gain.fmu",
            "--param",
            "gain.offset=1",
            "--param",
            "gain.offset = 2",
            "--quiet",
        ],
        dir.path(),
    );
    assert_refused(&output, 2, "gain.offset is given twice (`1` and ` 2`)");
}

#[test]
fn coupling_options_run_the_coupling_loop_and_report_it() {
    let dir = tempfile::tempdir().expect("dir");
    write_chain_ssd(dir.path(), 2.0, None);
    let run = |extra: &[&str]| {
        let mut args = vec!["run", "chain.ssd", "--no-output"];
        args.extend_from_slice(extra);
        orchestrator(&args, dir.path())
    };
    let output = run(&[
        "--extrapolate",
        "linear",
        "--step-tolerance",
        "1e-3",
        "--max-step",
        "0.5",
        "--bond",
        "src.y,g1.y",
    ]);
    // src and g1 do not feed each other: not a bond.
    assert_refused(&output, 2, "bond src.y / g1.y");

    let output = run(&[
        "--extrapolate",
        "quadratic",
        "--step-tolerance",
        "1e-3",
        "--iterate",
        "3",
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = stderr(&output);
    assert!(text.contains("coupling: "), "{text}");
    assert!(
        text.contains("src.y: largest extrapolation mismatch"),
        "{text}"
    );

    let output = run(&[
        "--extrapolate",
        "quadratic",
        "--step-tolerance",
        "1e-3",
        "--iterate",
        "3",
        "--iterate-by",
        "newton",
    ]);
    assert_refused(&output, 0, "interface Jacobians");

    // Alone, --iterate-by changes only the method of the loop the system declares.
    let mut spec = orchestrator::ssp::read_ssd(&dir.path().join("chain.ssd")).expect("chain.ssd");
    spec.coupling = Some(orchestrator::CouplingOptions {
        extrapolation: orchestrator::Extrapolation::Quadratic,
        step_control: Some(orchestrator::StepControl {
            tolerance: 1e-3,
            max_step: 0.5,
            rollback: true,
        }),
        iterations: 3,
        ..orchestrator::CouplingOptions::default()
    });
    fs::write(
        dir.path().join("declared.ssd"),
        orchestrator::ssp::write_ssd(&spec, dir.path(), &|_, _| None),
    )
    .expect("write");
    let declared = |extra: &[&str]| {
        let mut args = vec!["run", "declared.ssd", "--no-output"];
        args.extend_from_slice(extra);
        orchestrator(&args, dir.path())
    };
    let plain = declared(&[]);
    assert_eq!(plain.status.code(), Some(0), "{}", stderr(&plain));
    assert!(stderr(&plain).contains("repetitions"), "{}", stderr(&plain));
    assert!(
        !stderr(&plain).contains("interface Jacobians"),
        "{}",
        stderr(&plain)
    );
    let newton = declared(&["--iterate-by", "newton"]);
    assert_eq!(newton.status.code(), Some(0), "{}", stderr(&newton));
    let text = stderr(&newton);
    assert!(text.contains("interface Jacobians"), "{text}");
    // The declared step control is kept: the summary still reports a step range.
    assert!(text.contains("step 1.000e-1 to"), "{text}");

    for (args, message) in [
        (&["--extrapolate", "cubic"][..], "invalid value 'cubic'"),
        (&["--max-step", "1"][..], "--step-tolerance"),
        (&["--bond", "a.y"][..], "expected EFFORT,FLOW"),
        (
            &["--iterate-by", "newton"][..],
            "--iterate-by changes how the coupling loop iterates",
        ),
        (&["--step-tolerance", "0"][..], "positive number"),
        (
            &["--step-tolerance", "1e-3", "--max-step", "0.01"][..],
            "at least the base step",
        ),
    ] {
        let output = run(args);
        assert_eq!(
            output.status.code(),
            Some(2),
            "{args:?}: {}",
            stderr(&output)
        );
        assert!(
            stderr(&output).contains(message),
            "{args:?}: {}",
            stderr(&output)
        );
    }
}

#[test]
fn order_is_checked_and_needs_gauss_seidel() {
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Source);
    let run = |extra: &[&str]| {
        let mut args = vec!["run", "source.fmu", "--no-output", "--quiet"];
        args.extend_from_slice(extra);
        orchestrator(&args, dir.path())
    };
    let output = run(&["--algorithm", "gauss-seidel", "--order", "source"]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));

    let output = run(&["--algorithm", "gauss-seidel", "--order", "source,nope"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("`nope` is not a component"),
        "{}",
        stderr(&output)
    );

    let output = run(&["--order", "source"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("--algorithm gauss-seidel"),
        "{}",
        stderr(&output)
    );
}

#[test]
fn record_patterns_match_whole_names_with_star_only() {
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Source);
    let header = |patterns: &[&str]| {
        let mut args = vec!["run", "source.fmu", "-o", "rec.csv", "--quiet"];
        for pattern in patterns {
            args.extend_from_slice(&["--record", pattern]);
        }
        let output = orchestrator(&args, dir.path());
        (
            output.status.code(),
            fs::read_to_string(dir.path().join("rec.csv"))
                .unwrap_or_default()
                .lines()
                .next()
                .unwrap_or_default()
                .to_owned(),
        )
    };
    // Parameters are recorded when a pattern names them; columns keep the FMU's order; a
    // variable matched by two patterns appears once.
    assert_eq!(
        header(&["source.y0", "source.k", "*.k"]),
        (Some(0), "time,source.k,source.y0".to_owned())
    );
    // `*` spans dots; other characters are literal.
    assert_eq!(header(&["source*y"]), (Some(0), "time,source.y".to_owned()));
    let (code, _) = header(&["source.?"]);
    assert_eq!(code, Some(2), "a pattern matching nothing is an error");
}

#[test]
fn info_names_enumeration_items_and_describes_a_system() {
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Gain);
    let output = orchestrator(&["info", "gain.fmu"], dir.path());
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = String::from_utf8_lossy(&output.stdout);
    for part in [
        "Enumeration Types",
        "off = 1, slow = 2, fast = 5",
        "Enumeration(Mode)",
        "1 (off)",
    ] {
        assert!(text.contains(part), "missing `{part}` in:\n{text}");
    }

    write_chain_ssd(dir.path(), 2.5, Some(orchestrator::Algorithm::GaussSeidel));
    let output = orchestrator(&["info", "chain.ssd"], dir.path());
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = String::from_utf8_lossy(&output.stdout);
    for part in [
        "Components         2",
        "Master Algorithm   gauss-seidel",
        "src.y -> g1.u",
        "g1.k = 2.5",
        "source.fmu",
    ] {
        assert!(text.contains(part), "missing `{part}` in:\n{text}");
    }
    // A component whose FMU cannot be read is named, with its line in the system file.
    fs::write(dir.path().join("source.fmu"), b"not a zip").expect("break the FMU");
    let output = orchestrator(&["info", "chain.ssd"], dir.path());
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    let text = stderr(&output);
    assert!(
        text.contains("chain.ssd:") && text.contains("component `src`"),
        "{text}"
    );
}

#[test]
fn on_non_finite_is_an_option_of_run() {
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Gain);
    let output = orchestrator(
        &[
            "run",
            "gain.fmu",
            "--on-non-finite",
            "sometimes",
            "--no-output",
        ],
        dir.path(),
    );
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    for mode in ["error", "warn", "ignore"] {
        let output = orchestrator(
            &[
                "run",
                "gain.fmu",
                "--on-non-finite",
                mode,
                "--no-output",
                "--quiet",
            ],
            dir.path(),
        );
        assert_eq!(output.status.code(), Some(0), "{mode}: {}", stderr(&output));
    }
}

/// A directory system: `sys/SystemStructure.ssd` with the chain and its FMUs.
fn write_directory_system(dir: &Path) -> std::path::PathBuf {
    let sys = dir.join("sys");
    fs::create_dir(&sys).expect("mkdir");
    write_chain_ssd(&sys, 2.0, None);
    fs::rename(sys.join("chain.ssd"), sys.join("SystemStructure.ssd")).expect("rename");
    sys
}

#[test]
fn outputs_never_overwrite_inputs_or_each_other() {
    let dir = tempfile::tempdir().expect("dir");
    let sys = write_directory_system(dir.path());
    let ssd = fs::read(sys.join("SystemStructure.ssd")).expect("ssd");
    // The system given as a directory: its .ssd is an input all the same.
    let output = orchestrator(
        &["run", "sys", "-o", "sys/SystemStructure.ssd", "--quiet"],
        dir.path(),
    );
    assert_refused(&output, 2, "the system file");
    assert_eq!(fs::read(sys.join("SystemStructure.ssd")).expect("ssd"), ssd);
    assert!(!sys.join("SystemStructure.ssd.partial").exists());

    // A hard link to an FMU is the FMU.
    fs::hard_link(sys.join("gain.fmu"), dir.path().join("link.csv")).expect("link");
    let output = orchestrator(&["run", "sys", "-o", "link.csv", "--quiet"], dir.path());
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(stderr(&output).contains("FMU"), "{}", stderr(&output));

    let fmu = write_fmu(dir.path(), Model::Source);
    let original = fs::read(&fmu).expect("fmu");
    for (out, parquet, what) in [
        ("s.csv", "source.fmu", "the system file"),
        ("s.csv", "s.csv", "the summary"),
        ("source.fmu", "s.parquet", "the system file"),
    ] {
        let output = orchestrator(
            &[
                "sweep",
                "source.fmu",
                "--grid",
                "source.k=1,2",
                "-o",
                out,
                "--parquet",
                parquet,
                // Else an existing -o is refused for existing, before the check that matters.
                "--resume",
                "-q",
            ],
            dir.path(),
        );
        assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
        assert!(stderr(&output).contains(what), "{}", stderr(&output));
        assert_eq!(fs::read(&fmu).expect("fmu"), original);
        assert!(!dir.path().join("s.csv").exists());
    }
}

#[test]
fn bad_output_locations_are_refused_before_the_run() {
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Source);
    fs::create_dir(dir.path().join("outdir")).expect("mkdir");
    let fifo = Command::new("mkfifo")
        .arg(dir.path().join("fifo"))
        .status()
        .expect("mkfifo");
    assert!(fifo.success());
    std::os::unix::fs::symlink("fifo", dir.path().join("link")).expect("symlink");
    for (out, what) in [
        ("outdir", "a directory"),
        ("fifo", "a FIFO"),
        // Through a link too. (No `-o /dev/null` here: should the check regress, a test run as
        // root would replace the system's /dev/null with a regular file.)
        ("link", "a FIFO"),
        ("missing/out.csv", "missing"),
        ("-", "standard output is not supported"),
    ] {
        let output = orchestrator(&["run", "source.fmu", "-o", out, "-q"], dir.path());
        assert_eq!(output.status.code(), Some(2), "{out}: {}", stderr(&output));
        assert!(stderr(&output).contains(what), "{out}: {}", stderr(&output));
        assert!(!dir.path().join(format!("{out}.partial")).exists(), "{out}");
    }
    let meta = fs::symlink_metadata(dir.path().join("fifo")).expect("fifo");
    assert!(std::os::unix::fs::FileTypeExt::is_fifo(&meta.file_type()));

    for parquet in ["outdir", "/nonexistent/x.parquet"] {
        let output = orchestrator(
            &[
                "sweep",
                "source.fmu",
                "--grid",
                "source.k=1,2",
                "-o",
                "s.csv",
                "--parquet",
                parquet,
                "-q",
            ],
            dir.path(),
        );
        assert_eq!(
            output.status.code(),
            Some(2),
            "{parquet}: {}",
            stderr(&output)
        );
        // Refused before the first run: no summary was started.
        assert!(!dir.path().join("s.csv").exists(), "{parquet}");
    }
}

#[test]
fn timing_and_timeouts_are_checked_with_short_numbers() {
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Source);
    for (options, expected) in [
        (
            &["--call-timeout", "1e20"][..],
            "--call-timeout 1e20: at most 1e9",
        ),
        (
            &["--call-timeout", "nan"][..],
            "--call-timeout NaN: must be a positive",
        ),
        (
            &[
                "--start-time",
                "1e15",
                "--stop-time",
                "1.000000000000001e15",
                "--step",
                "0.002",
            ][..],
            "step size 0.002 is below the resolution of time stamps at t = 1000000000000001",
        ),
        (
            &["--start-time", "-inf"][..],
            "start time -inf must be finite",
        ),
        (&["--stop-time", "nan"][..], "stop time NaN must be finite"),
        (
            &["--stop-time", "2e10", "--step", "1e-9"][..],
            "= 2e19 steps, more than the limit of 2^53",
        ),
        (&["--step", "1e308"][..], "1e308"),
        (
            &["--tolerance", "-1e-300"][..],
            "tolerance -1e-300 must be positive",
        ),
        (&["--step", "1e-300"][..], "1e-300"),
    ] {
        let mut args = vec!["run", "source.fmu", "--no-output", "-q"];
        args.extend_from_slice(options);
        let output = orchestrator(&args, dir.path());
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(2), "{options:?}: {message}");
        assert!(message.contains(expected), "{options:?}: {message}");
        // No number written out in hundreds of digits.
        assert!(message.len() < 400, "{options:?}: {message}");
    }
}

fn summary_rows(path: &Path) -> Vec<String> {
    fs::read_to_string(path)
        .expect("summary")
        .lines()
        .map(str::to_owned)
        .collect()
}

#[test]
fn resume_refuses_other_settings_and_drops_a_cut_off_row() {
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Source);
    let sweep = |stop: &str, extra: &[&str]| {
        let mut args = vec![
            "sweep",
            "source.fmu",
            "--grid",
            "source.k=1,2,3",
            "--metric",
            "max(source.y)",
            "--step",
            "0.1",
            "-o",
            "r.csv",
            "-q",
        ];
        args.extend_from_slice(&["--stop-time", stop]);
        args.extend_from_slice(extra);
        orchestrator(&args, dir.path())
    };
    let output = sweep("0.5", &[]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let rows = summary_rows(&dir.path().join("r.csv"));
    assert_eq!(rows.len(), 4, "{rows:?}");

    let output = sweep("0.3", &["--resume"]);
    assert_refused(&output, 2, "stop_time: 0.5");
    let mut grid = vec!["--resume"];
    grid.extend(["--grid", "source.y0=0,1"]);
    let output = sweep("0.5", &grid);
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(stderr(&output).contains("grid:"), "{}", stderr(&output));
    assert_eq!(summary_rows(&dir.path().join("r.csv")), rows);

    // A row cut off by a kill: dropped, and its set is run again.
    let text = fs::read_to_string(dir.path().join("r.csv")).expect("summary");
    fs::write(dir.path().join("r.csv"), &text[..text.len() - 6]).expect("cut");
    let output = sweep("0.5", &["--resume"]);
    assert_refused(&output, 0, "dropped its incomplete last line");
    let again = summary_rows(&dir.path().join("r.csv"));
    assert_eq!(again.len(), 4, "{again:?}");
    let mut runs: Vec<&str> = again[1..].iter().map(|r| &r[..1]).collect();
    runs.sort_unstable();
    assert_eq!(runs, ["0", "1", "2"]);
}

#[test]
fn sweep_names_are_checked_once_before_the_first_run() {
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Source);
    for (options, expected) in [
        (&["--grid", "source.kk=1,2"][..], "did you mean `k`"),
        (
            &["--grid", "source.y=1,2"][..],
            "parameter `source.y`: it is an output variable the FMU calculates",
        ),
        (
            &["--grid", "source.k=1,2", "--metric", "max(nope.x)"][..],
            "metric `max(nope.x)`",
        ),
        (
            &[
                "--grid",
                "source.k=1,2",
                "--series-dir",
                "sd",
                "--record",
                "nomatch",
            ][..],
            "record pattern `nomatch` matches no variable",
        ),
    ] {
        let mut args = vec![
            "sweep",
            "source.fmu",
            "--stop-time",
            "0.2",
            "-o",
            "n.csv",
            "-q",
        ];
        args.extend_from_slice(options);
        let output = orchestrator(&args, dir.path());
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(2), "{options:?}: {message}");
        assert!(message.contains(expected), "{options:?}: {message}");
        assert!(
            !dir.path().join("n.csv").exists(),
            "{options:?}: no run started"
        );
    }
    // Bare names of a one-FMU system, in --metric as in --grid.
    let output = orchestrator(
        &[
            "sweep",
            "source.fmu",
            "--grid",
            "k=1,2",
            "--metric",
            "final(y)",
            "--stop-time",
            "0.2",
            "--step",
            "0.1",
            "-o",
            "b.csv",
            "-q",
        ],
        dir.path(),
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let rows = summary_rows(&dir.path().join("b.csv"));
    assert!(rows[0].contains("final(y)"), "{rows:?}");
    // Rows are written as runs end: find run 1 (k = 2).
    let row = rows.iter().find(|r| r.starts_with("1,")).expect("run 1");
    let last: f64 = row
        .split(',')
        .nth(3)
        .expect("metric")
        .parse()
        .expect("number");
    assert_eq!(last, 2.0 * 0.2f64.sin());
}

#[test]
fn refused_start_values_are_bad_input_and_leave_no_partial_file() {
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), Model::Source);
    for (param, expected) in [
        ("source.y=1", "it is an output variable the FMU calculates"),
        ("source.k=nan", "the value NaN is not finite"),
        ("source.k=1e999", "the value inf is not finite"),
    ] {
        let output = orchestrator(
            &["run", "source.fmu", "-o", "o.csv", "--param", param, "-q"],
            dir.path(),
        );
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(2), "{param}: {message}");
        assert!(message.contains(expected), "{param}: {message}");
        assert!(
            message.contains("source."),
            "{param}: names the variable: {message}"
        );
        assert!(!dir.path().join("o.csv.partial").exists(), "{param}");
    }
    let output = orchestrator(
        &[
            "run",
            "source.fmu",
            "-o",
            "o.csv",
            "--record",
            "nomatch",
            "-q",
        ],
        dir.path(),
    );
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(!dir.path().join("o.csv.partial").exists());

    // A NaN parameter binding of the system file, with its file and line.
    let ssp = dir.path().join("nan");
    fs::create_dir(&ssp).expect("mkdir");
    write_chain_ssd(&ssp, f64::NAN, None);
    let output = orchestrator(&["run", "nan/chain.ssd", "--no-output", "-q"], dir.path());
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(2), "{message}");
    assert!(
        message.contains("chain.ssd:") && message.contains("g1.k: the value NaN is not finite"),
        "{message}"
    );
}

#[test]
fn help_texts_say_what_is_supported() {
    let dir = tempfile::tempdir().expect("dir");
    let top = String::from_utf8_lossy(&orchestrator(&["--help"], dir.path()).stdout).into_owned();
    assert!(top.contains("FMI 2.0 / 3.0"), "{top}");
    let run =
        String::from_utf8_lossy(&orchestrator(&["run", "--help"], dir.path()).stdout).into_owned();
    // Strings are recorded (quoted), so --help must not say they are left out.
    assert!(!run.contains("except String"), "{run}");
    assert!(run.contains("Strings are written quoted"), "{run}");
}

/// An FMU inside an `.ssp` runs from a temporary directory that is gone when the user reads the
/// message, so a failure names it inside the archive (`chain.ssp!/gain.fmu`), not by that path.
#[test]
fn a_failure_in_an_archive_names_the_fmu_inside_it() {
    use std::io::Write as _;
    let dir = tempfile::tempdir().expect("dir");
    write_chain_ssd(dir.path(), 2.0, None);
    let file = fs::File::create(dir.path().join("chain.ssp")).expect("create");
    let mut zip = zip::ZipWriter::new(file);
    let ssd = fs::read(dir.path().join("chain.ssd")).expect("ssd");
    let mut entries = vec![("SystemStructure.ssd".to_owned(), ssd)];
    for entry in fs::read_dir(dir.path()).expect("dir") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "fmu") {
            let name = path
                .file_name()
                .expect("name")
                .to_string_lossy()
                .into_owned();
            entries.push((name, fs::read(&path).expect("fmu")));
        }
    }
    for (name, contents) in &entries {
        zip.start_file(name.as_str(), zip::write::SimpleFileOptions::default())
            .expect("entry");
        zip.write_all(contents).expect("write");
    }
    zip.finish().expect("finish");
    let output = orchestrator(
        &[
            "run",
            "chain.ssp",
            "--param",
            "g1.fail_at=0.2",
            "-o",
            "out.csv",
            "--quiet",
        ],
        dir.path(),
    );
    assert_eq!(output.status.code(), Some(3), "{}", stderr(&output));
    let message = stderr(&output);
    assert!(
        message.contains("[FMU chain.ssp!/gain.fmu]") && !message.contains("hydroarm-ssp-"),
        "{message}"
    );
}
