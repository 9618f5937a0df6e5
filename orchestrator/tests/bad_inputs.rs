//! Bad inputs give clear, typed errors (no panic), and an FMU error mid-run keeps the rows
//! recorded so far.

mod support;

use std::fs;
use std::path::{Path, PathBuf};

use orchestrator::spec::{ComponentSpec, ConnectionSpec, Origin, SystemSpec};
use orchestrator::{
    Algorithm, BuildError, CsvRecorder, ErrorKind, Fmu, OrchestratorError, RecordOptions,
    Simulation, SimulationConfig, StepError, SystemBuilder, Value,
};
use support::*;

fn open_error(path: &Path) -> String {
    let error = Fmu::open(path).expect_err("must be refused");
    let message = error.to_string();
    assert!(
        message.contains(&path.display().to_string()),
        "error does not name the file: {message}"
    );
    assert_eq!(OrchestratorError::from(error).kind(), ErrorKind::BadInput);
    message
}

fn fmu_with(dir: &Path, name: &str, entries: &[(&str, &[u8])]) -> PathBuf {
    let path = dir.join(name);
    write_zip(&path, entries);
    path
}

#[test]
fn corrupt_zip() {
    let dir = tempfile::tempdir().expect("dir");
    let path = dir.path().join("corrupt.fmu");
    fs::write(&path, b"PK\x03\x04 this is not really a zip archive").expect("write");
    let message = open_error(&path);
    assert!(message.contains("zip"), "{message}");
}

#[test]
fn zip_with_parent_directory_entry() {
    let dir = tempfile::tempdir().expect("dir");
    let md = model_description(Model::Gain);
    let path = fmu_with(
        dir.path(),
        "evil.fmu",
        &[
            ("modelDescription.xml", md.as_bytes()),
            ("../evil.txt", b"x"),
        ],
    );
    let message = open_error(&path);
    assert!(
        message.contains("../evil.txt") && message.contains(".."),
        "{message}"
    );
}

#[test]
fn missing_binary() {
    let dir = tempfile::tempdir().expect("dir");
    let md = model_description(Model::Gain);
    let path = fmu_with(
        dir.path(),
        "nobin.fmu",
        &[("modelDescription.xml", md.as_bytes())],
    );
    let message = open_error(&path);
    assert!(message.contains("binaries/linux64/gain.so"), "{message}");
}

#[test]
fn binary_for_another_platform_only() {
    let dir = tempfile::tempdir().expect("dir");
    let md = model_description(Model::Gain);
    let binary = fs::read(library(Model::Gain)).expect("binary");
    let path = fmu_with(
        dir.path(),
        "win.fmu",
        &[
            ("modelDescription.xml", md.as_bytes()),
            ("binaries/win64/gain.so", &binary),
        ],
    );
    let message = open_error(&path);
    assert!(
        message.contains("win64") && message.contains("linux64"),
        "{message}"
    );
}

/// A binary under another case, or a directory in its place, is named for what it is (both
/// were reported as missing, "the FMU has binaries only for linux64").
#[test]
fn binary_in_another_case_or_a_directory_says_so() {
    let dir = tempfile::tempdir().expect("dir");
    let md = model_description(Model::Gain);
    let binary = fs::read(library(Model::Gain)).expect("binary");
    let path = fmu_with(
        dir.path(),
        "case.fmu",
        &[
            ("modelDescription.xml", md.as_bytes()),
            ("binaries/linux64/Gain.so", &binary),
        ],
    );
    let message = open_error(&path);
    assert!(
        message.contains("binaries/linux64 has Gain.so") && message.contains("needs gain.so"),
        "{message}"
    );
    assert!(message.contains("case.fmu"), "{message}");
    let path = fmu_with(
        dir.path(),
        "dir.fmu",
        &[
            ("modelDescription.xml", md.as_bytes()),
            ("binaries/linux64/gain.so/inner", b"x"),
        ],
    );
    let message = open_error(&path);
    assert!(message.contains("gain.so is a directory"), "{message}");
}

/// An FMU that returns NULL from fmi2Instantiate (here: a GUID its binary does not know) is an
/// FMU failure naming the component, its .fmu file, the model identifier and the library.
#[test]
fn a_failed_instantiation_names_the_fmu_file() {
    let dir = tempfile::tempdir().expect("dir");
    let md = model_description(Model::Gain).replace(&Model::Gain.guid(), "{not-this-binary}");
    let binary = fs::read(library(Model::Gain)).expect("binary");
    let path = fmu_with(
        dir.path(),
        "other.fmu",
        &[
            ("modelDescription.xml", md.as_bytes()),
            ("binaries/linux64/gain.so", &binary),
        ],
    );
    let error = SystemBuilder::new()
        .component("g", &path)
        .build()
        .expect_err("NULL instance");
    let message = error.to_string();
    assert!(matches!(error, BuildError::Instantiate { .. }), "{error:?}");
    for part in [
        "component `g` of ",
        "other.fmu",
        "model identifier `gain`",
        "returned NULL",
    ] {
        assert!(message.contains(part), "`{part}` missing: {message}");
    }
    assert_eq!(OrchestratorError::from(error).kind(), ErrorKind::FmuFailure);
}

#[test]
fn malformed_xml() {
    let dir = tempfile::tempdir().expect("dir");
    let binary = fs::read(library(Model::Gain)).expect("binary");
    let path = fmu_with(
        dir.path(),
        "badxml.fmu",
        &[
            (
                "modelDescription.xml",
                b"<fmiModelDescription fmiVersion=\"2.0\"><oops",
            ),
            ("binaries/linux64/gain.so", &binary),
        ],
    );
    let message = open_error(&path);
    assert!(
        message.contains("modelDescription.xml") && message.contains("line"),
        "{message}"
    );
}

#[test]
fn fmi_1_and_3_and_model_exchange_only() {
    let dir = tempfile::tempdir().expect("dir");
    let binary = fs::read(library(Model::Gain)).expect("binary");
    for (version, interface, expected) in [
        ("1.0", "CoSimulation", "fmiVersion"),
        // Read as FMI 3.0 (tests/fmi3.rs has real ones): an FMI 2.0 file relabelled lacks the
        // FMI 3.0 root attribute.
        ("3.0", "CoSimulation", "no instantiationToken attribute"),
        ("2.0", "ModelExchange", "Model Exchange"),
    ] {
        let md = model_description_with(Model::Gain, version, interface);
        let path = fmu_with(
            dir.path(),
            &format!("v{version}{interface}.fmu"),
            &[
                ("modelDescription.xml", md.as_bytes()),
                ("binaries/linux64/gain.so", &binary),
            ],
        );
        let message = open_error(&path);
        assert!(message.contains(expected), "{message}");
    }
}

fn build_error(connect: (&str, &str)) -> BuildError {
    let dir = tempfile::tempdir().expect("dir");
    SystemBuilder::new()
        .component("src", write_fmu(dir.path(), Model::Source))
        .component("gain", write_fmu(dir.path(), Model::Gain))
        .connect(connect.0, connect.1)
        .build()
        .expect_err("must be refused")
}

#[test]
fn connection_errors_name_component_and_variable() {
    let error = build_error(("src.nope", "gain.u"));
    assert!(
        matches!(&error, BuildError::UnknownVariable { component, variable, .. } if component == "src" && variable == "nope"),
        "{error}"
    );
    let error = build_error(("source.y", "gain.u"));
    assert!(
        matches!(error, BuildError::UnknownComponent { .. }),
        "{error}"
    );

    let error = build_error(("src.y", "gain.hold"));
    assert!(matches!(error, BuildError::TypeMismatch { .. }), "{error}");
    let message = error.to_string();
    assert!(
        message.contains("src.y") && message.contains("gain.hold"),
        "{message}"
    );

    let error = build_error(("src.y", "gain.y"));
    assert!(
        matches!(
            &error,
            BuildError::WrongCausality {
                role: "destination",
                ..
            }
        ),
        "{error}"
    );
    assert!(error.to_string().contains("gain.y"), "{error}");

    let error = build_error(("gain.u", "src.y"));
    assert!(
        matches!(&error, BuildError::WrongCausality { role: "source", .. }),
        "{error}"
    );
}

#[test]
fn duplicate_input_bad_parameter_and_duplicate_name() {
    let dir = tempfile::tempdir().expect("dir");
    let src = write_fmu(dir.path(), Model::Source);
    let gain = write_fmu(dir.path(), Model::Gain);
    let error = SystemBuilder::new()
        .component("src", &src)
        .component("gain", &gain)
        .connect("src.y", "gain.u")
        .connect("src.y", "gain.u")
        .build()
        .expect_err("duplicate input");
    assert!(
        matches!(error, BuildError::DuplicateInput { .. }),
        "{error}"
    );

    let error = SystemBuilder::new()
        .component("gain", &gain)
        .parameter_text("gain.k", "fast")
        .build()
        .expect_err("bad value");
    assert!(
        error.to_string().contains("`fast` is not a Real"),
        "{error}"
    );

    let error = SystemBuilder::new()
        .component("gain", &gain)
        .parameter("gain.hold", Value::Real(1.0))
        .build()
        .expect_err("bad type");
    assert!(
        matches!(error, BuildError::InvalidParameter { .. }),
        "{error}"
    );

    let error = SystemBuilder::new()
        .component("gain", &gain)
        .component("gain", &gain)
        .build()
        .expect_err("duplicate");
    assert!(
        matches!(error, BuildError::DuplicateComponent { .. }),
        "{error}"
    );
}

#[test]
fn errors_from_a_spec_name_file_and_line() {
    let dir = tempfile::tempdir().expect("dir");
    let origin = |line| Origin {
        file: "system.ssd".to_owned(),
        line,
    };
    let spec = SystemSpec {
        name: "s".to_owned(),
        components: vec![
            ComponentSpec {
                name: "src".to_owned(),
                source: write_fmu(dir.path(), Model::Source),
                shown_as: None,
                parameters: vec![],
                decimation: 1,
                origin: origin(3),
                placement: orchestrator::remote::Placement::default(),
            },
            ComponentSpec {
                name: "gain".to_owned(),
                source: write_fmu(dir.path(), Model::Gain),
                shown_as: None,
                parameters: vec![orchestrator::spec::ParameterSpec::new(
                    "k",
                    Value::Real(2.0),
                    origin(6),
                )],
                decimation: 1,
                origin: origin(5),
                placement: orchestrator::remote::Placement::default(),
            },
        ],
        connections: vec![ConnectionSpec {
            from: ("src".to_owned(), "y".to_owned()),
            to: ("gain".to_owned(), "input".to_owned()),
            origin: origin(12),
        }],
        ..SystemSpec::default()
    };
    let error = SystemBuilder::from_spec(&spec)
        .build()
        .expect_err("unknown variable");
    let message = error.to_string();
    assert!(message.starts_with("system.ssd:12: "), "{message}");
    assert!(
        message.contains("`gain`") && message.contains("`input`"),
        "{message}"
    );

    let missing = SystemSpec {
        components: vec![ComponentSpec {
            source: dir.path().join("missing.fmu"),
            shown_as: None,
            ..spec.components[0].clone()
        }],
        connections: vec![],
        ..spec.clone()
    };
    let message = SystemBuilder::from_spec(&missing)
        .build()
        .expect_err("missing file")
        .to_string();
    assert!(
        message.starts_with("system.ssd:3: ") && message.contains("missing.fmu"),
        "{message}"
    );
}

#[test]
fn fmu_error_mid_run_keeps_rows_and_names_instance_function_and_message() {
    let dir = tempfile::tempdir().expect("dir");
    let system = SystemBuilder::new()
        .component("src", write_fmu(dir.path(), Model::Source))
        .component("gain", write_fmu(dir.path(), Model::Gain))
        .parameter("gain.fail_at", Value::Real(0.5))
        .connect("src.y", "gain.u")
        .build()
        .expect("build");
    let csv = dir.path().join("out.csv");
    let mut recorder = CsvRecorder::create(&csv, RecordOptions::default()).expect("csv");
    let config = SimulationConfig {
        stop_time: Some(1.0),
        step_size: Some(0.1),
        algorithm: Algorithm::Jacobi,
        ..SimulationConfig::default()
    };
    let mut simulation = Simulation::new(system, &config).expect("simulation");
    let error = simulation.run(&mut recorder).expect_err("injected failure");
    assert_eq!(error.kind(), ErrorKind::FmuFailure);
    let message = error.to_string();
    for part in [
        "gain",
        "fmi2DoStep",
        "fmi2Error",
        "injected failure at t=0.5",
        "t = 0.5",
    ] {
        assert!(message.contains(part), "`{part}` missing in: {message}");
    }
    assert!(matches!(
        error,
        OrchestratorError::Step(StepError::Fmi { .. })
    ));
    // Rows for t = 0, 0.1, ..., 0.5 are on disk (in the `.partial` file of a failed run)
    // although the recorder is still alive.
    assert!(
        !csv.exists(),
        "a failed run must not leave its result under the final name"
    );
    let text = fs::read_to_string(recorder.partial()).expect("csv on disk");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "time,src.y,src.steps,src.positive,src.last_h,gain.y,gain.steps,gain.positive,gain.last_h"
    );
    assert_eq!(lines.len(), 1 + 6, "{text}");
    assert!(lines[6].starts_with("0.5,"), "{text}");
    drop(recorder);
}

#[test]
fn setting_an_output_is_refused_when_the_system_is_built() {
    // `steps` is an output the FMU calculates: FMI allows no start value for it. It was passed
    // on, the FMU refused it and the run failed as the FMU's fault (exit 3); it is the user's.
    let dir = tempfile::tempdir().expect("dir");
    let error = SystemBuilder::new()
        .component("src", write_fmu(dir.path(), Model::Source))
        .parameter("src.steps", Value::Integer(3))
        .build()
        .map(|_| ())
        .expect_err("refused");
    let error = OrchestratorError::from(error);
    assert_eq!(error.kind(), ErrorKind::BadInput);
    let message = error.to_string();
    assert!(
        message.contains("src.steps") && message.contains("output"),
        "{message}"
    );
}
