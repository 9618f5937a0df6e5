//! The misbehaving test FMU (tests/c_fmu/misbehave.c), compiled on the fly, and the CLI runner
//! for the tests of how runs end (tests/runs_*.rs).
#![allow(
    dead_code,
    reason = "each test binary uses a different part of the fixtures"
)]

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

#[path = "../../../fmi2-import/tests/c_fmu/fixture.rs"]
mod fixture;

/// What the FMU does at its `act_at`-th step (the `action` parameter).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    Nothing = 0,
    Error = 1,
    Exit = 2,
    Hang = 3,
    Crash = 4,
    Terminate = 5,
    Discard = 6,
    Abort = 7,
    BadFormat = 8,
    HangInInitialization = 9,
    CompleteThenTerminate = 10,
    Pending = 11,
    ReturnInvalidStatus = 12,
    LogInvalidStatus = 13,
    PendingForEver = 14,
}

fn library() -> &'static Path {
    static LIBRARY: OnceLock<PathBuf> = OnceLock::new();
    LIBRARY.get_or_init(|| compile("misbehave", &[]))
}

/// The misbehaving FMU built so that `fmi2GetTypesPlatform` returns `"x86_64-weird"`.
fn weird_platform_library() -> &'static Path {
    static LIBRARY: OnceLock<PathBuf> = OnceLock::new();
    LIBRARY.get_or_init(|| {
        compile(
            "misbehave-weird-platform",
            &["-DTYPES_PLATFORM=\"x86_64-weird\""],
        )
    })
}

fn compile(stem: &str, defines: &[&str]) -> PathBuf {
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/c_fmu/misbehave.c");
    let out_dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("orchestrator-misbehave");
    let flags = [&["-O2", "-shared", "-fPIC", "-Wall", "-Wextra"], defines].concat();
    fixture::compile_c_library(&source, &out_dir, stem, &flags, &[])
}

const MODEL_DESCRIPTION: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="misbehave" guid="{orchestrator-test-misbehave}" generationTool="orchestrator tests">
  <CoSimulation modelIdentifier="misbehave" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="steps" valueReference="1" causality="output" variability="discrete"><Integer/></ScalarVariable>
    <ScalarVariable name="action" valueReference="2" causality="parameter" variability="fixed" initial="exact"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="act_at" valueReference="3" causality="parameter" variability="fixed" initial="exact"><Integer start="-1"/></ScalarVariable>
    <ScalarVariable name="sleep_us" valueReference="4" causality="parameter" variability="fixed" initial="exact"><Integer start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#;

/// `<dir>/victim.fmu`: the misbehaving FMU (default experiment 0..1 s, step 1 ms).
pub fn write_victim(dir: &Path) -> PathBuf {
    write_victim_from(dir, library())
}

/// `<dir>/victim.fmu` whose `fmi2GetTypesPlatform` returns `"x86_64-weird"`.
pub fn write_weird_platform_victim(dir: &Path) -> PathBuf {
    write_victim_from(dir, weird_platform_library())
}

fn write_victim_from(dir: &Path, library: &Path) -> PathBuf {
    let binary = fs::read(library).expect("read compiled misbehave.so");
    let path = dir.join("victim.fmu");
    fixture::write_zip(
        &path,
        &[
            ("modelDescription.xml", MODEL_DESCRIPTION.as_bytes()),
            ("binaries/linux64/misbehave.so", &binary),
        ],
    );
    path
}

/// The `--param` arguments that make the victim do `action` at its `at`-th step.
pub fn act(action: Action, at: u32) -> Vec<String> {
    vec![
        "--param".to_owned(),
        format!("victim.action={}", action as i32),
        "--param".to_owned(),
        format!("victim.act_at={at}"),
    ]
}

/// The orchestrator binary run in `dir`, with `TMPDIR` set to `<dir>/tmp` (created) so that
/// the tests see every temporary directory a run leaves.
pub fn command(dir: &Path, args: &[String]) -> Command {
    let tmp = dir.join("tmp");
    fs::create_dir_all(&tmp).expect("tmp dir");
    let mut command = Command::new(env!("CARGO_BIN_EXE_orchestrator"));
    command.args(args).current_dir(dir).env("TMPDIR", &tmp);
    command
}

pub fn run(dir: &Path, args: &[String]) -> Output {
    command(dir, args).output().expect("run orchestrator")
}

pub fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// What is left in `<dir>/tmp`.
pub fn leftovers(dir: &Path) -> Vec<String> {
    fs::read_dir(dir.join("tmp"))
        .map(|entries| {
            entries
                .filter_map(Result::ok)
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default()
}

/// The data rows of a CSV file: each row's fields parsed, every row checked to be whole (as
/// many fields as the header, each a number).
pub fn rows(path: &Path) -> Vec<Vec<f64>> {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(text.ends_with('\n'), "{} ends mid-row", path.display());
    let mut lines = text.lines();
    let header = lines.next().expect("header");
    let columns = header.split(',').count();
    lines
        .map(|line| {
            let fields: Vec<f64> = line
                .split(',')
                .map(|f| {
                    f.parse()
                        .unwrap_or_else(|_| panic!("bad field in `{line}`"))
                })
                .collect();
            assert_eq!(fields.len(), columns, "malformed row `{line}`");
            fields
        })
        .collect()
}

pub fn args(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| (*s).to_owned()).collect()
}
