//! Values across the system: units converted or refused, NaN/inf outputs stopped, String
//! variables recorded, connected and set, names resolved with and without the component, and
//! close names suggested. The model is tests/c_fmu/values_model.c; its units are declared here.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use fmi2_import::{LogSink, fmi2Status};
use orchestrator::spec::{ComponentSpec, ConnectionSpec, Origin, SystemSpec};
use orchestrator::system::NonFinite;
use orchestrator::{
    BuildError, CsvRecorder, MemoryRecorder, OrchestratorError, RecordOptions, Simulation,
    SimulationConfig, StepError, SystemBuilder, Value,
};

#[path = "../../fmi2-import/tests/c_fmu/fixture.rs"]
mod fixture;

const GUID: &str = "{orchestrator-test-values}";

fn library() -> &'static Path {
    static LIBRARY: OnceLock<PathBuf> = OnceLock::new();
    LIBRARY.get_or_init(|| {
        let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/c_fmu/values_model.c");
        let out_dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("orchestrator-values");
        let flags = ["-O2", "-shared", "-fPIC", "-Wall", "-Wextra"];
        fixture::compile_c_library(&source, &out_dir, "values", &flags, &["-lm"])
    })
}

/// The values model built with `-DONCE_PER_PROCESS`: its library refuses a second live instance.
fn once_library() -> &'static Path {
    static LIBRARY: OnceLock<PathBuf> = OnceLock::new();
    LIBRARY.get_or_init(|| {
        let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/c_fmu/values_model.c");
        let out_dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("orchestrator-values-once");
        let flags = ["-O2", "-shared", "-fPIC", "-Wall", "-DONCE_PER_PROCESS"];
        fixture::compile_c_library(&source, &out_dir, "values", &flags, &["-lm"])
    })
}

const UNITS: &str = r#"  <UnitDefinitions>
    <Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/><DisplayUnit name="mbar" factor="0.01"/></Unit>
    <Unit name="kPa"><BaseUnit kg="1" m="-1" s="-2" factor="1000"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="deg"><BaseUnit rad="1" factor="0.017453292519943295"/></Unit>
    <Unit name="K"><BaseUnit K="1"/></Unit>
    <Unit name="degC"><BaseUnit K="1" offset="273.15"/></Unit>
  </UnitDefinitions>
"#;

fn unit(unit: Option<&str>) -> String {
    unit.map(|u| format!(r#" unit="{u}""#)).unwrap_or_default()
}

/// `<stem>.fmu` in `dir`: the values model with output `p` in `p_unit` and input `u` in `u_unit`.
fn write_fmu(dir: &Path, stem: &str, p_unit: Option<&str>, u_unit: Option<&str>) -> PathBuf {
    write_fmu_of(dir, stem, p_unit, u_unit, false)
}

/// [`write_fmu`], of the library that can be instantiated only once per process if `once`.
fn write_fmu_of(
    dir: &Path,
    stem: &str,
    p_unit: Option<&str>,
    u_unit: Option<&str>,
    once: bool,
) -> PathBuf {
    let (p, u) = (unit(p_unit), unit(u_unit));
    let description = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="values" guid="{GUID}" generationTool="orchestrator tests">
  <CoSimulation modelIdentifier="values" canHandleVariableCommunicationStepSize="true" canBeInstantiatedOnlyOncePerProcess="{once}"/>
{UNITS}  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="p" valueReference="0" causality="output" variability="continuous"><Real{p}/></ScalarVariable>
    <ScalarVariable name="u" valueReference="1" causality="input" variability="continuous"><Real{u} start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="k" valueReference="3" causality="parameter" variability="fixed" initial="exact"><Real start="1" max="10"/></ScalarVariable>
    <ScalarVariable name="nan_at" valueReference="4" causality="parameter" variability="fixed" initial="exact"><Integer start="-1"/></ScalarVariable>
    <ScalarVariable name="steps" valueReference="5" causality="output" variability="discrete"><Integer/></ScalarVariable>
    <ScalarVariable name="label" valueReference="0" causality="output" variability="discrete"><String/></ScalarVariable>
    <ScalarVariable name="text" valueReference="1" causality="input" variability="discrete"><String start=""/></ScalarVariable>
    <ScalarVariable name="echo" valueReference="2" causality="output" variability="discrete"><String/></ScalarVariable>
    <ScalarVariable name="greeting" valueReference="3" causality="parameter" variability="fixed" initial="exact"><String start="hello"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="3" dependencies="2"/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="9" dependencies="8"/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
"#
    );
    let binary = fs::read(if once { once_library() } else { library() }).expect("read model");
    let path = dir.join(format!("{stem}.fmu"));
    fixture::write_zip(
        &path,
        &[
            ("modelDescription.xml", description.as_bytes()),
            ("binaries/linux64/values.so", &binary),
        ],
    );
    path
}

fn config() -> SimulationConfig {
    SimulationConfig {
        stop_time: Some(1.0),
        step_size: Some(0.1),
        ..SimulationConfig::default()
    }
}

fn record(variables: &[&str]) -> MemoryRecorder {
    MemoryRecorder::new(RecordOptions {
        variables: variables.iter().map(|&v| v.to_owned()).collect(),
        ..RecordOptions::default()
    })
}

/// Messages logged through the builder's sink.
#[derive(Debug, Default)]
struct Captured(Mutex<Vec<(fmi2Status, String)>>);

impl LogSink for Captured {
    fn log(&self, _instance: &str, status: fmi2Status, _category: &str, message: &str) {
        self.0
            .lock()
            .expect("log lock")
            .push((status, message.to_owned()));
    }
}

impl Captured {
    fn messages(&self) -> Vec<String> {
        self.0
            .lock()
            .expect("log lock")
            .iter()
            .map(|(_, m)| m.clone())
            .collect()
    }
}

/// src.p (in `p_unit`, = k * t) -> dst.u (in `u_unit`); dst.y echoes u.
fn pair(dir: &Path, p_unit: &str, u_unit: &str, log: &Arc<Captured>) -> SystemBuilder {
    let src = write_fmu(dir, "src", Some(p_unit), None);
    let dst = write_fmu(dir, "dst", None, Some(u_unit));
    SystemBuilder::new()
        .log(Arc::clone(log) as Arc<dyn LogSink>)
        .component("src", src)
        .component("dst", dst)
        .connect("src.p", "dst.u")
}

fn run_pair(dir: &Path, p_unit: &str, u_unit: &str) -> (Vec<f64>, Vec<f64>, Vec<String>) {
    let log = Arc::new(Captured::default());
    let system = pair(dir, p_unit, u_unit, &log).build().expect("build");
    assert_eq!(system.conversions().len(), 1, "{:?}", system.conversions());
    let mut recorder = record(&["src.p", "dst.y"]);
    Simulation::new(system, &config())
        .expect("simulation")
        .run(&mut recorder)
        .expect("run");
    let p = recorder.series("src.p").expect("p");
    let y = recorder.series("dst.y").expect("y");
    (p, y, log.messages())
}

#[test]
fn kilopascal_output_reaches_a_pascal_input_converted() {
    let dir = tempfile::tempdir().expect("dir");
    let (p, y, messages) = run_pair(dir.path(), "kPa", "Pa");
    assert_eq!(p.len(), 11);
    // Jacobi: dst.y at tick n is the value of src.p published at tick n - 1 (or t0).
    for n in 1..p.len() {
        assert!(p[n - 1] > 0.0 || n == 1);
        assert!(
            (y[n] - 1000.0 * p[n - 1]).abs() < 1e-9,
            "tick {n}: {} vs {}",
            y[n],
            p[n - 1]
        );
    }
    assert!(
        messages
            .iter()
            .any(|m| m.contains("src.p -> dst.u") && m.contains("kPa") && m.contains("Pa")),
        "{messages:?}"
    );
}

#[test]
fn degrees_reach_radians_and_celsius_kelvin_with_the_offset() {
    let dir = tempfile::tempdir().expect("dir");
    let (p, y, _) = run_pair(dir.path(), "deg", "rad");
    for n in 1..p.len() {
        assert!((y[n] - p[n - 1].to_radians()).abs() < 1e-12, "tick {n}");
    }
    let (p, y, _) = run_pair(dir.path(), "degC", "K");
    for n in 1..p.len() {
        assert!((y[n] - (p[n - 1] + 273.15)).abs() < 1e-9, "tick {n}");
    }
    // Initialization propagates converted values too: u(t0) = p(t0) + 273.15 = 273.15.
    assert!((y[0] - 273.15).abs() < 1e-9, "{}", y[0]);
}

#[test]
fn unconverted_connections_report_no_conversion() {
    let dir = tempfile::tempdir().expect("dir");
    let log = Arc::new(Captured::default());
    let system = pair(dir.path(), "Pa", "Pa", &log).build().expect("build");
    assert!(system.conversions().is_empty());
    assert!(log.messages().is_empty(), "{:?}", log.messages());
}

#[test]
fn pascal_output_to_radian_input_is_refused_naming_both_sides() {
    let dir = tempfile::tempdir().expect("dir");
    let log = Arc::new(Captured::default());
    let error = pair(dir.path(), "Pa", "rad", &log)
        .build()
        .expect_err("Pa -> rad must be refused");
    let message = error.to_string();
    assert!(
        matches!(error, BuildError::UnitMismatch { .. }),
        "{error:?}"
    );
    for part in ["src.p", "dst.u", "[Pa]", "[rad]"] {
        assert!(message.contains(part), "`{part}` missing: {message}");
    }
    assert_eq!(
        OrchestratorError::from(error).kind(),
        orchestrator::ErrorKind::BadInput
    );
}

#[test]
fn unit_mismatch_in_a_system_file_names_the_file_and_line() {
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
                source: write_fmu(dir.path(), "src", Some("kPa"), None),
                shown_as: None,
                parameters: vec![],
                decimation: 1,
                origin: origin(3),
                placement: orchestrator::remote::Placement::default(),
            },
            ComponentSpec {
                name: "dst".to_owned(),
                source: write_fmu(dir.path(), "dst", None, Some("deg")),
                shown_as: None,
                parameters: vec![],
                decimation: 1,
                origin: origin(5),
                placement: orchestrator::remote::Placement::default(),
            },
        ],
        connections: vec![ConnectionSpec {
            from: ("src".to_owned(), "p".to_owned()),
            to: ("dst".to_owned(), "u".to_owned()),
            origin: origin(12),
        }],
        ..SystemSpec::default()
    };
    let message = SystemBuilder::from_spec(&spec)
        .build()
        .expect_err("kPa -> deg must be refused")
        .to_string();
    assert!(message.starts_with("system.ssd:12: "), "{message}");
    assert!(
        message.contains("kg m-1 s-2") && message.contains("rad"),
        "{message}"
    );
}

/// An SSD with one component `dst` (input `u` in `u_unit`) whose inline parameter set gives
/// `u = value` in `unit`, with `units` (ssc:Unit elements) in the set's Units.
fn unit_ssd(dir: &Path, u_unit: &str, value: &str, unit: &str, units: &str) -> PathBuf {
    unit_ssd_with(dir, u_unit, value, unit, units, "")
}

/// [`unit_ssd`] with `ssd_units` in the SSD's own Units.
fn unit_ssd_with(
    dir: &Path,
    u_unit: &str,
    value: &str,
    unit: &str,
    units: &str,
    ssd_units: &str,
) -> PathBuf {
    write_fmu(dir, "dst", None, Some(u_unit));
    let text = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="units">
  <ssd:System name="units">
    <ssd:Elements>
      <ssd:Component name="dst" source="dst.fmu">
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="set">
                <ssv:Parameters>
                  <ssv:Parameter name="u"><ssv:Real value="{value}" unit="{unit}"/></ssv:Parameter>
                </ssv:Parameters>
                <ssv:Units>{units}</ssv:Units>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
  <ssd:Units>{ssd_units}</ssd:Units>
</ssd:SystemStructureDescription>
"#
    );
    let path = dir.join("units.ssd");
    fs::write(&path, text).expect("write ssd");
    path
}

/// `dst.u` at t0 as the FMU received it (`dst.y` echoes it), from [`unit_ssd`].
fn start_value_through_units(
    dir: &Path,
    u_unit: &str,
    value: &str,
    unit: &str,
    units: &str,
) -> Result<f64, String> {
    let spec = orchestrator::ssp::read_ssd(&unit_ssd(dir, u_unit, value, unit, units))
        .map_err(|e| e.to_string())?;
    let system = SystemBuilder::from_spec(&spec)
        .build()
        .map_err(|e| e.to_string())?;
    let mut recorder = record(&["dst.y"]);
    Simulation::new(system, &config())
        .expect("simulation")
        .run(&mut recorder)
        .expect("run");
    Ok(recorder.series("dst.y").expect("y")[0])
}

#[test]
fn ssp_parameter_values_are_converted_from_their_unit() {
    let dir = tempfile::tempdir().expect("dir");
    let bar =
        r#"<ssc:Unit name="bar"><ssc:BaseUnit kg="1" m="-1" s="-2" factor="100000"/></ssc:Unit>"#;
    // A unit the parameter set defines, converted through SI: 2 bar = 200000 Pa.
    let pa = start_value_through_units(dir.path(), "Pa", "2", "bar", bar).expect("bar");
    assert_eq!(pa, 200_000.0);
    // With an offset: 25 degC = 298.15 K (the FMU's own degC is not consulted; the set's is).
    let celsius = r#"<ssc:Unit name="Celsius"><ssc:BaseUnit K="1" offset="273.15"/></ssc:Unit>"#;
    let kelvin = start_value_through_units(dir.path(), "K", "25", "Celsius", celsius).expect("C");
    assert!((kelvin - 298.15).abs() < 1e-12, "{kelvin}");
    // The variable's own unit, undefined in the set: unchanged.
    let same = start_value_through_units(dir.path(), "Pa", "3", "Pa", "").expect("Pa");
    assert_eq!(same, 3.0);
    // A display unit of the variable's unit in its FMU: 5 mbar = 500 Pa.
    let display = start_value_through_units(dir.path(), "Pa", "5", "mbar", "").expect("mbar");
    assert!((display - 500.0).abs() < 1e-9, "{display}");
    // Another dimension, and a unit the master cannot relate, are refused with file and line.
    let error = start_value_through_units(dir.path(), "rad", "2", "bar", bar).expect_err("dim");
    assert!(
        error.contains("units.ssd:11") && error.contains("kg m-1 s-2") && error.contains("rad"),
        "{error}"
    );
    let error = start_value_through_units(dir.path(), "Pa", "2", "psi", "").expect_err("psi");
    assert!(
        error.contains("units.ssd:11") && error.contains("`psi`") && error.contains("BaseUnit"),
        "{error}"
    );
    // The SSD's own Units serve a set inline in it.
    let spec = orchestrator::ssp::read_ssd(&unit_ssd_with(dir.path(), "Pa", "3", "bar", "", bar))
        .expect("read");
    let system = SystemBuilder::from_spec(&spec).build().expect("build");
    let mut recorder = record(&["dst.y"]);
    Simulation::new(system, &config())
        .expect("simulation")
        .run(&mut recorder)
        .expect("run");
    assert_eq!(recorder.series("dst.y").expect("y")[0], 300_000.0);
    // A unit definition with a zero factor is refused where it stands.
    let broken = r#"<ssc:Unit name="bar"><ssc:BaseUnit kg="1" factor="0"/></ssc:Unit>"#;
    let error = start_value_through_units(dir.path(), "Pa", "2", "bar", broken).expect_err("0");
    assert!(
        error.contains("units.ssd:13") && error.contains("non-zero"),
        "{error}"
    );
}

/// FMI 2.0 sec. 4.3.1: an FMU that can be instantiated only once per process needs one process
/// per instance. The second of two components of it in one system, and a system built on an
/// opened FMU another system holds, get a copy of the FMU, whose library has its own global
/// state, and run; the FMU itself refuses a second instance of one library.
#[test]
fn an_fmu_instantiable_once_per_process_runs_twice_from_copies() {
    let dir = tempfile::tempdir().expect("dir");
    let fmu = write_fmu_of(dir.path(), "once", Some("Pa"), Some("Pa"), true);
    let log = Arc::new(Captured::default());
    let build = || {
        SystemBuilder::new()
            .log(Arc::clone(&log) as Arc<dyn LogSink>)
            .component("a", fmu.clone())
            .component("b", fmu.clone())
            .parameter("a.k", Value::Real(2.0))
            .connect("a.p", "b.u")
            .build()
            .expect("build")
    };
    for system in [build(), build()] {
        let mut recorder = record(&["b.y"]);
        Simulation::new(system, &config())
            .expect("simulation")
            .run(&mut recorder)
            .expect("run");
        let y = recorder.series("b.y").expect("y");
        assert!((y[10] - 2.0 * 0.9).abs() < 1e-12, "{y:?}");
    }
    assert!(
        log.messages()
            .iter()
            .any(|m| m.contains("only once per process") && m.contains("copy of its own")),
        "{:?}",
        log.messages()
    );
    // One opened FMU shared by systems (as a sweep's workers share it): the first instance runs
    // from it, one built while that lives from a copy, and once the first system is gone (its
    // claim released with its instance) the next runs from the shared FMU again.
    let shared = orchestrator::Fmu::open(&fmu).expect("open");
    let one = |log: &Arc<Captured>| {
        SystemBuilder::new()
            .log(Arc::clone(log) as Arc<dyn LogSink>)
            .component("a", Arc::clone(&shared))
            .build()
            .expect("build")
    };
    let copied = |log: &Arc<Captured>| log.messages().iter().any(|m| m.contains("copy of its own"));
    let (first_log, second_log, third_log) = (
        Arc::new(Captured::default()),
        Arc::new(Captured::default()),
        Arc::new(Captured::default()),
    );
    let first = one(&first_log);
    let second = one(&second_log);
    assert!(!copied(&first_log) && copied(&second_log));
    drop(first);
    let third = one(&third_log);
    assert!(!copied(&third_log), "the claim was not released");
    drop((second, third));
    // The copies are needed: the library itself refuses a second instance.
    let _held = orchestrator::Slave::instantiate(&shared, "x", log.clone(), false).expect("one");
    let again = orchestrator::Slave::instantiate(&shared, "y", log.clone(), false);
    assert!(again.is_err(), "the model refuses a second instance itself");
    // A copy holds only `binaries/`: it shares the original's `resources/` (a large one was
    // unpacked again for every component) and the original's description.
    let copy = shared.open_copy().expect("copy");
    assert_ne!(copy.unpacked_dir(), shared.unpacked_dir());
    assert!(copy.unpacked_dir().join("binaries").is_dir());
    assert!(!copy.unpacked_dir().join("modelDescription.xml").exists());
    assert_eq!(copy.resources_uri(), shared.resources_uri());
    let copy_dir = copy.unpacked_dir().to_path_buf();
    let _instance = orchestrator::Slave::instantiate(&copy, "z", log.clone(), false)
        .expect("the copy's library has an instance of its own");
    drop(_instance);
    drop(copy);
    assert!(
        !copy_dir.exists(),
        "the copy's directory is removed with it"
    );
}

fn nan_system(dir: &Path, mode: NonFinite) -> Simulation {
    let src = write_fmu(dir, "src", None, None);
    let dst = write_fmu(dir, "dst", None, None);
    let system = SystemBuilder::new()
        .component("src", src)
        .component("dst", dst)
        .parameter("src.nan_at", Value::Integer(3))
        .connect("src.p", "dst.u")
        .on_non_finite(mode)
        .build()
        .expect("build");
    Simulation::new(system, &config()).expect("simulation")
}

#[test]
fn a_nan_output_stops_the_run_naming_variable_and_time() {
    let dir = tempfile::tempdir().expect("dir");
    let mut simulation = nan_system(dir.path(), NonFinite::Error);
    let mut recorder = record(&["dst.y"]);
    let error = simulation
        .run(&mut recorder)
        .expect_err("NaN must stop the run");
    let OrchestratorError::Step(StepError::NonFinite {
        component,
        variable,
        time,
        value,
    }) = &error
    else {
        panic!("{error:?}");
    };
    assert_eq!((component.as_str(), variable.as_str()), ("src", "p"));
    // The third step ends at t = 0.3, where p becomes NaN.
    assert!((time - 0.3).abs() < 1e-12, "{time}");
    assert!(value.is_nan());
    assert!(error.to_string().contains("src.p"), "{error}");
    assert_eq!(error.kind(), orchestrator::ErrorKind::FmuFailure);
    // No NaN reached an input: every recorded y is finite.
    assert!(recorder.rows.iter().flatten().all(|y| y.is_finite()));
}

#[test]
fn warn_and_ignore_let_non_finite_values_through() {
    let dir = tempfile::tempdir().expect("dir");
    for mode in [NonFinite::Warn, NonFinite::Ignore] {
        let mut simulation = nan_system(dir.path(), mode);
        let mut recorder = record(&["dst.y"]);
        simulation.run(&mut recorder).expect("run goes on");
        let y = recorder.series("dst.y").expect("y");
        assert_eq!(y.len(), 11);
        assert!(y[10].is_nan(), "{mode:?}: {y:?}");
    }
}

#[test]
fn a_recorded_nan_that_feeds_nothing_stops_the_run_too() {
    // One FMU, no connections: the NaN can only reach the results, and must not do so silently.
    let dir = tempfile::tempdir().expect("dir");
    let system = |mode| {
        SystemBuilder::new()
            .component("src", write_fmu(dir.path(), "src", None, None))
            .parameter("src.nan_at", Value::Integer(3))
            .on_non_finite(mode)
            .build()
            .expect("build")
    };
    let mut recorder = record(&["src.p"]);
    let error = Simulation::new(system(NonFinite::Error), &config())
        .expect("simulation")
        .run(&mut recorder)
        .expect_err("a recorded NaN must stop the run");
    let text = error.to_string();
    assert!(text.contains("src.p") && text.contains("t = 0.3"), "{text}");
    assert!(recorder.rows.iter().flatten().all(|p| p.is_finite()));
    let mut recorder = record(&["src.p"]);
    Simulation::new(system(NonFinite::Warn), &config())
        .expect("simulation")
        .run(&mut recorder)
        .expect("warn goes on");
    assert!(recorder.series("src.p").expect("p")[10].is_nan());
}

#[test]
fn warn_logs_once_per_variable() {
    let dir = tempfile::tempdir().expect("dir");
    let log = Arc::new(Captured::default());
    let system = SystemBuilder::new()
        .log(Arc::clone(&log) as Arc<dyn LogSink>)
        .component("src", write_fmu(dir.path(), "src", None, None))
        .component("dst", write_fmu(dir.path(), "dst", None, None))
        .parameter("src.nan_at", Value::Integer(3))
        .connect("src.p", "dst.u")
        .on_non_finite(NonFinite::Warn)
        .build()
        .expect("build");
    Simulation::new(system, &config())
        .expect("simulation")
        .run(&mut record(&["dst.y"]))
        .expect("run");
    let warnings: Vec<String> = log
        .messages()
        .into_iter()
        .filter(|m| m.contains("src.p"))
        .collect();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].contains("t = 0.3"), "{warnings:?}");
}

#[test]
fn string_outputs_are_recorded_quoted() {
    let dir = tempfile::tempdir().expect("dir");
    let system = SystemBuilder::new()
        .component("v", write_fmu(dir.path(), "v", None, None))
        .build()
        .expect("build");
    let csv = dir.path().join("out.csv");
    let options = RecordOptions {
        variables: vec!["v.label".to_owned(), "v.steps".to_owned()],
        ..RecordOptions::default()
    };
    let mut recorder = CsvRecorder::create(&csv, options).expect("create");
    Simulation::new(system, &config())
        .expect("simulation")
        .run(&mut recorder)
        .expect("run");
    let text = fs::read_to_string(&csv).expect("csv");
    let lines: Vec<&str> = text.lines().collect();
    // Columns in declaration order: steps before label.
    assert_eq!(lines[0], "time,v.steps,v.label");
    assert_eq!(lines.len(), 12);
    assert_eq!(lines[1], r#"0.0,0,"step 0, ""quoted""""#);
    assert_eq!(lines[11], r#"1.0,10,"step 10, ""quoted""""#);
}

/// The memory recorder keeps the text of String columns (the Python package's `simulate` returns
/// it, where it once had NaN only).
#[test]
fn string_outputs_are_kept_as_text_in_memory() {
    let dir = tempfile::tempdir().expect("dir");
    let system = SystemBuilder::new()
        .component("v", write_fmu(dir.path(), "v", None, None))
        .build()
        .expect("build");
    let mut recorder = record(&["v.label", "v.steps"]);
    Simulation::new(system, &config())
        .expect("simulation")
        .run(&mut recorder)
        .expect("run");
    assert_eq!(recorder.text_columns(), [1]);
    let labels = recorder.text_series("v.label").expect("label");
    assert_eq!(labels.len(), 11);
    assert_eq!(labels[0], "step 0, \"quoted\"");
    assert_eq!(labels[10], "step 10, \"quoted\"");
    assert!(recorder.series("v.label").expect("numbers")[0].is_nan());
    assert_eq!(recorder.text_series("v.steps"), None);
}

#[test]
fn string_connections_and_parameters_reach_the_fmu() {
    let dir = tempfile::tempdir().expect("dir");
    let system = SystemBuilder::new()
        .component("a", write_fmu(dir.path(), "a", None, None))
        .component("b", write_fmu(dir.path(), "b", None, None))
        .parameter_text("a.greeting", "good day, world")
        .connect("a.label", "b.text")
        .build()
        .expect("a String connection is accepted");
    let mut simulation = Simulation::new(system, &config()).expect("simulation");
    simulation.run(&mut record(&["b.steps"])).expect("run");
    let a = simulation.system().component_index("a").expect("a");
    let b = simulation.system().component_index("b").expect("b");
    let system = simulation.system_mut();
    assert_eq!(
        system
            .slave_mut(a)
            .expect("a")
            .get("greeting")
            .expect("get"),
        Value::String("good day, world".to_owned())
    );
    // String inputs are set once per communication point, right after every output is read:
    // b's input holds a's label of the last one (10 steps).
    assert_eq!(
        system.slave_mut(b).expect("b").get("echo").expect("get"),
        Value::String("step 10, \"quoted\"".to_owned())
    );
}

#[test]
fn a_single_component_takes_bare_variable_names() {
    let dir = tempfile::tempdir().expect("dir");
    let fmu = write_fmu(dir.path(), "HydraulicRobot", None, None);
    let system = SystemBuilder::new()
        .component("HydraulicRobot", &fmu)
        .parameter_text("k", "2")
        .parameter_text("HydraulicRobot.nan_at", "-1")
        .build()
        .expect("bare names resolve in a one-component system");
    let mut recorder = record(&["HydraulicRobot.p"]);
    Simulation::new(system, &config())
        .expect("simulation")
        .run(&mut recorder)
        .expect("run");
    let p = recorder.series("HydraulicRobot.p").expect("p");
    assert!((p[10] - 2.0).abs() < 1e-12, "k = 2 was applied: {p:?}");
}

#[test]
fn typos_get_close_names_suggested() {
    let dir = tempfile::tempdir().expect("dir");
    let fmu = write_fmu(dir.path(), "v", None, None);
    let single = SystemBuilder::new()
        .component("HydraulicRobot", &fmu)
        .parameter_text("greting", "x")
        .build()
        .expect_err("typo");
    assert!(
        single.to_string().contains("did you mean `greeting`?"),
        "{single}"
    );
    let two = || {
        SystemBuilder::new()
            .component("robot", &fmu)
            .component("ctrl", &fmu)
    };
    let variable = two()
        .parameter_text("robot.nan_a", "1")
        .build()
        .expect_err("typo");
    assert!(
        variable.to_string().contains("did you mean `nan_at`?"),
        "{variable}"
    );
    let component = two()
        .parameter_text("robt.k", "1")
        .build()
        .expect_err("typo");
    assert!(
        component.to_string().contains("did you mean `robot.k`, "),
        "{component}"
    );
    let far = two()
        .parameter_text("robot.torque", "1")
        .build()
        .expect_err("unknown");
    assert!(!far.to_string().contains("did you mean"), "{far}");
}

#[test]
fn a_refused_parameter_reports_the_fmus_reason_as_bad_input() {
    let dir = tempfile::tempdir().expect("dir");
    let system = SystemBuilder::new()
        .component("v", write_fmu(dir.path(), "v", None, None))
        .parameter_text("v.k", "20")
        .build()
        .expect("build: the range is the FMU's to check");
    let error = Simulation::new(system, &config())
        .expect("simulation")
        .run(&mut record(&[]))
        .expect_err("k = 20 is refused");
    let message = error.to_string();
    assert!(message.contains("above its maximum 10"), "{message}");
    assert!(message.contains("v.k"), "{message}");
    assert_eq!(error.kind(), orchestrator::ErrorKind::BadInput, "{message}");
}

#[test]
fn the_command_line_stops_on_a_nan_unless_told_otherwise() {
    // One FMU through `orchestrator run`: the NaN of `p` at t = 0.3 reaches only the CSV.
    let dir = tempfile::tempdir().expect("dir");
    write_fmu(dir.path(), "src", None, None);
    let run = |extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_orchestrator"))
            .args([
                "run", "src.fmu", "--param", "nan_at=3", "-o", "out.csv", "--quiet",
            ])
            .args(extra)
            .current_dir(dir.path())
            .output()
            .expect("orchestrator")
    };
    let output = run(&[]);
    let message = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(3), "{message}");
    assert!(
        message.contains("src.p") && message.contains("t = 0.3"),
        "{message}"
    );
    let partial = fs::read_to_string(dir.path().join("out.csv.partial")).expect("partial");
    assert!(!partial.contains("NaN"), "{partial}");
    assert_eq!(partial.lines().count(), 1 + 3, "{partial}");

    let output = run(&["--on-non-finite", "warn"]);
    let message = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(0), "{message}");
    let text = fs::read_to_string(dir.path().join("out.csv")).expect("csv");
    assert_eq!(text.lines().count(), 1 + 11, "{text}");
    assert!(text.to_lowercase().contains("nan"), "{text}");
}
