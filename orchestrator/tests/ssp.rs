//! SSP reader and writer: the reference PI system, parameter bindings, archives, error lines,
//! and the write -> read round trip.

use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use orchestrator::Algorithm;
use orchestrator::spec::{
    ComponentSpec, ConnectionSpec, ExperimentSpec, Origin, ParameterSpec, SystemSpec, Value,
};
use orchestrator::ssp::{ConnectorType, SspError, read_ssd, read_ssp, read_system, write_ssd};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/ssp")
        .join(name)
}

/// The (variable, value, origin line) triples of a component, for compact comparisons.
fn parameters(component: &ComponentSpec) -> Vec<(&str, &Value, usize)> {
    component
        .parameters
        .iter()
        .map(|p| (p.variable.as_str(), &p.value, p.origin.line))
        .collect()
}

fn pairs(connection: &ConnectionSpec) -> ((&str, &str), (&str, &str)) {
    (
        (connection.from.0.as_str(), connection.from.1.as_str()),
        (connection.to.0.as_str(), connection.to.1.as_str()),
    )
}

#[test]
fn reference_pi_system_parses() {
    let path = data("pi.ssd");
    let spec = read_ssd(&path).expect("pi.ssd");
    assert_eq!(spec.name, "pi");
    let names: Vec<_> = spec.components.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["ctrl", "plant"]);
    assert_eq!(
        spec.components[0].source,
        data("resources/PIController.fmu"),
        "sources resolve against the ssd's directory"
    );
    assert!(spec.components.iter().all(|c| c.source.is_absolute()));
    assert!(spec.components.iter().all(|c| c.decimation == 1));
    assert!(spec.components.iter().all(|c| c.parameters.is_empty()));
    assert_eq!(spec.components[1].origin.line, 22);
    let connections: Vec<_> = spec.connections.iter().map(pairs).collect();
    assert_eq!(
        connections,
        [
            (("ctrl", "u"), ("plant", "u")),
            (("plant", "y"), ("ctrl", "y"))
        ]
    );
    assert_eq!(spec.connections[1].origin.line, 31);
    assert_eq!(
        spec.experiment,
        ExperimentSpec {
            start_time: Some(0.0),
            stop_time: Some(10.0),
            step_size: Some(0.001),
            algorithm: None,
        }
    );
}

#[test]
fn inline_external_prefixed_and_system_parameters() {
    let spec = read_ssd(&data("params.ssd")).expect("params.ssd");
    assert_eq!(spec.name, "params");
    let ctrl = &spec.components[0];
    assert_eq!(
        parameters(ctrl),
        [
            ("k", &Value::Real(1.0), 4),
            ("Ti", &Value::Real(0.25), 5),
            ("n", &Value::Integer(-7), 6),
            ("k", &Value::Real(2.5), 19),
            ("mode", &Value::Integer(3), 20),
            ("enabled", &Value::Boolean(true), 21),
            ("label", &Value::String("a & b".to_owned()), 22),
        ]
    );
    assert!(ctrl.parameters[0].origin.file.ends_with("params/ctrl.ssv"));
    assert!(ctrl.parameters[3].origin.file.ends_with("params.ssd"));
    assert_eq!(
        ctrl.decimation, 2,
        "StepSizeHint 0.004 over base step 0.002"
    );

    // The component's own bindings (prefix "init.") come first, then the system's, which
    // take precedence (SSP 1.0 §5: "bindings at a system level take precedence over bindings
    // at a sub-system or component level"), so the later value wins.
    let plant = &spec.components[1];
    assert_eq!(
        parameters(plant),
        [
            ("init.y0", &Value::Real(-1e-3), 42),
            ("T", &Value::Real(0.1), 4),
            ("init.y0", &Value::Real(5.0), 5),
        ]
    );
    assert!(
        plant.parameters[1]
            .origin
            .file
            .ends_with("params/plant.ssv")
    );
    assert_eq!(plant.decimation, 1);
    assert_eq!(
        spec.experiment,
        ExperimentSpec {
            start_time: Some(0.5),
            stop_time: Some(3.0),
            step_size: Some(0.002),
            algorithm: None,
        }
    );
}

/// A directory with placeholder FMUs `resources/a.fmu` and `resources/b.fmu`.
fn workspace() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("tempdir");
    fs::create_dir(dir.path().join("resources")).expect("mkdir");
    for name in ["a", "b"] {
        fs::write(dir.path().join(format!("resources/{name}.fmu")), b"").expect("fmu");
    }
    dir
}

const HEAD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" name="t" version="1.0">
  <ssd:System name="t">
    <ssd:Elements>
"#;

/// Components `a` (output `y`, input `u`) and `b` (input `u`, output `y`), lines 5-16.
const COMPONENTS: &str = r#"      <ssd:Component name="a" source="resources/a.fmu">
        <ssd:Connectors>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="b" source="resources/b.fmu">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="y" kind="output"><ssc:Integer/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
"#;

const TAIL: &str = "  </ssd:System>\n</ssd:SystemStructureDescription>\n";

/// HEAD + COMPONENTS + `extra_elements` + the given connections (first one on line 19 when
/// `extra_elements` is empty) + `extra_system` + TAIL.
fn document(extra_elements: &str, connections: &str, extra_system: &str) -> String {
    format!(
        "{HEAD}{COMPONENTS}{extra_elements}    </ssd:Elements>\n    <ssd:Connections>\n\
         {connections}    </ssd:Connections>\n{extra_system}{TAIL}"
    )
}

fn connection(from: (&str, &str), to: (&str, &str)) -> String {
    format!(
        "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>\n",
        from.0, from.1, to.0, to.1
    )
}

fn read_text(text: &str) -> Result<SystemSpec, SspError> {
    let dir = workspace();
    let path = dir.path().join("t.ssd");
    fs::write(&path, text).expect("write");
    read_ssd(&path)
}

fn error_of(text: &str) -> SspError {
    match read_text(text) {
        Ok(spec) => panic!("accepted: {spec:?}"),
        Err(e) => e,
    }
}

fn assert_error(text: &str, line: usize, needle: &str) {
    let error = error_of(text);
    assert_eq!(error.origin.line, line, "{error}");
    assert!(error.message.contains(needle), "{error}");
    assert!(error.origin.file.ends_with("t.ssd"), "{error}");
    assert_eq!(
        error.to_string(),
        format!("{}:{line}: {}", error.origin.file, error.message)
    );
}

#[test]
fn the_test_document_itself_is_valid() {
    let spec =
        read_text(&document("", &connection(("a", "y"), ("b", "u")), "")).expect("valid document");
    assert_eq!(spec.components.len(), 2);
    assert_eq!(spec.connections[0].origin.line, 19);
    assert_eq!(spec.experiment, ExperimentSpec::default());
}

#[test]
fn malformed_xml_names_the_line() {
    let text = document("", &connection(("a", "y"), ("b", "u")), "").replace(
        "      </ssd:Component>\n      <ssd:Component name=\"b\"",
        "      </ssd:Componen>\n      <ssd:Component name=\"b\"",
    );
    assert_error(&text, 10, "malformed XML");
    assert_error("<a>\n<b>\n</a>\n", 3, "malformed XML");
    assert_error(
        "<ssd:SystemStructureDescription version=\"1.0\">\n  <ssd:System>\n",
        3,
        "not closed",
    );
}

#[test]
fn missing_required_attributes() {
    let text = document("", &connection(("a", "y"), ("b", "u")), "")
        .replace(r#"name="b" source="resources/b.fmu""#, r#"name="b""#);
    assert_error(&text, 11, "`source`");
    let text = document(
        "",
        "      <ssd:Connection startElement=\"a\" startConnector=\"y\" endElement=\"b\"/>\n",
        "",
    );
    assert_error(&text, 19, "`endConnector`");
    let text = document("", "", "").replace(
        r#"<ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="b""#,
        r#"<ssd:Connector name="u"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="b""#,
    );
    assert_error(&text, 8, "`kind`");
    let text = document("", "", "").replace(r#" name="t" version="1.0""#, r#" name="t""#);
    assert_error(&text, 2, "`version`");
}

#[test]
fn duplicate_component_names() {
    let duplicate = "      <ssd:Component name=\"a\" source=\"resources/b.fmu\"/>\n";
    assert_error(
        &document(duplicate, "", ""),
        17,
        "duplicate component name `a` (first declared on line 5)",
    );
}

#[test]
fn connections_are_checked() {
    assert_error(
        &document("", &connection(("c", "y"), ("b", "u")), ""),
        19,
        "unknown component `c`",
    );
    assert_error(
        &document(
            "",
            &format!(
                "{}{}",
                connection(("a", "y"), ("b", "u")),
                connection(("b", "y"), ("x", "u"))
            ),
            "",
        ),
        20,
        "unknown component `x`",
    );
    assert_error(
        &document("", &connection(("a", "y"), ("b", "v")), ""),
        19,
        "declares no connector `v`",
    );
    assert_error(
        &document("", &connection(("a", "u"), ("b", "u")), ""),
        19,
        "connection joins two inputs, `a.u` (line 8) and `b.u` (line 13)",
    );
    assert_error(
        &document("", &connection(("a", "y"), ("b", "y")), ""),
        19,
        "must end at an input",
    );
    assert_error(
        &document("", &connection(("b", "y"), ("a", "u")), ""),
        19,
        "types differ",
    );
    let twice = format!(
        "{}{}",
        connection(("a", "y"), ("b", "u")),
        connection(("a", "y"), ("b", "u"))
    );
    assert_error(
        &document("", &twice, ""),
        20,
        "already fed by the connection on line 19",
    );
    assert_error(
        &document(
            "",
            "      <ssd:Connection startConnector=\"y\" endElement=\"b\" endConnector=\"u\"/>\n",
            "",
        ),
        19,
        "system's own connectors",
    );
}

#[test]
fn root_and_version() {
    assert_error(
        "<?xml version=\"1.0\"?>\n<fmiModelDescription fmiVersion=\"2.0\"/>\n",
        2,
        "expected <ssd:SystemStructureDescription>",
    );
    let valid = document("", &connection(("a", "y"), ("b", "u")), "");
    assert_error(
        &valid.replace(r#"version="1.0">"#, r#"version="3.1">"#),
        2,
        "version `3.1` is not supported",
    );
    read_text(&valid.replace(r#"version="1.0">"#, r#"version="2.0">"#)).expect("SSP 2.0 accepted");
}

#[test]
fn missing_source_file() {
    let text = document("", "", "").replace("resources/b.fmu", "resources/missing.fmu");
    let error = error_of(&text);
    assert_eq!(error.origin.line, 11, "{error}");
    assert!(
        error.message.contains("missing.fmu does not exist"),
        "{error}"
    );
}

#[test]
fn unsupported_constructs_are_errors_not_silence() {
    let nested = "      <ssd:System name=\"inner\"/>\n";
    assert_error(&document(nested, "", ""), 17, "nested systems");
    let fmu_type = document("", "", "").replace(
        r#"source="resources/b.fmu""#,
        r#"source="resources/b.fmu" type="application/x-ssp-package""#,
    );
    assert_error(&fmu_type, 11, "only FMUs");
    let scheme = document("", "", "").replace("resources/b.fmu", "http://example.com/b.fmu");
    assert_error(&scheme, 11, "scheme `http`");
}

/// What real tools write that the reader must not read past (a transformation, a request not to
/// convert units: refused), and what it must read: a connection written from its input end
/// (SSP: start and end do not denote the direction of the data flow), an enumeration value
/// given by its item name, and an empty `startElement` (OMSimulator) named a system connector.
#[test]
fn connections_and_values_as_other_tools_write_them() {
    let transformed = document(
        "",
        "      <ssd:Connection startElement=\"a\" startConnector=\"y\" endElement=\"b\" endConnector=\"u\">\n        <ssc:LinearTransformation factor=\"2.0\" offset=\"3.0\"/>\n      </ssd:Connection>\n",
        "",
    );
    assert_error(
        &transformed,
        20,
        "connection transformations (<ssc:LinearTransformation>) are not supported",
    );
    let suppressed = document(
        "",
        "      <ssd:Connection startElement=\"a\" startConnector=\"y\" endElement=\"b\" endConnector=\"u\" suppressUnitConversion=\"true\"/>\n",
        "",
    );
    assert_error(
        &suppressed,
        19,
        "suppressUnitConversion=\"true\" is not supported",
    );
    let system_connector = document(
        "",
        "      <ssd:Connection startElement=\"\" startConnector=\"y\" endElement=\"b\" endConnector=\"u\"/>\n",
        "",
    );
    assert_error(
        &system_connector,
        19,
        "connections to the system's own connectors",
    );

    let reversed = read_text(&document("", &connection(("b", "u"), ("a", "y")), ""))
        .expect("a connection written from its input end");
    assert_eq!(reversed.connections.len(), 1);
    assert_eq!(
        reversed.connections[0].from,
        ("a".to_owned(), "y".to_owned())
    );
    assert_eq!(reversed.connections[0].to, ("b".to_owned(), "u".to_owned()));

    let named = read_text(&with_bindings(&inline_set(
        "            <ssv:Parameter name=\"m\"><ssv:Enumeration value=\"fast\"/></ssv:Parameter>\n",
    )))
    .expect("an item name");
    let p = named.components.iter().find(|c| c.name == "p").unwrap();
    assert_eq!(p.parameters[0].value, Value::String("fast".to_owned()));
}

/// A component `p` with the given bindings, starting on line 17 (bindings from line 18).
fn with_bindings(bindings: &str) -> String {
    document(
        &format!(
            "      <ssd:Component name=\"p\" source=\"resources/a.fmu\">\n        <ssd:ParameterBindings>\n{bindings}        </ssd:ParameterBindings>\n      </ssd:Component>\n"
        ),
        "",
        "",
    )
}

fn inline_set(parameters: &str) -> String {
    format!(
        "          <ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version=\"1.0\" name=\"s\"><ssv:Parameters>\n{parameters}          </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>\n"
    )
}

#[test]
fn parameter_errors_name_the_line() {
    // An SSP 2.0 array parameter says it is one, not that its values are no number.
    assert_error(
        &with_bindings(&inline_set(
            "            <ssv:Parameter name=\"ok\"><ssv:Real value=\"1\"/></ssv:Parameter>\n            <ssv:Parameter name=\"m\"><ssv:Real value=\"1 2 3 4\"/><ssc:Dimension size=\"2\"/><ssc:Dimension size=\"2\"/></ssv:Parameter>\n",
        )),
        21,
        "parameter `m` is an array (SSP 2.0 <ssc:Dimension>)",
    );
    assert_error(
        &with_bindings(&inline_set(
            "            <ssv:Parameter name=\"x\"><ssv:Real value=\"1.0.0\"/></ssv:Parameter>\n",
        )),
        20,
        "`1.0.0` is not a real number",
    );
    assert_error(
        &with_bindings(&inline_set(
            "            <ssv:Parameter name=\"x\"><ssv:Integer value=\"3000000000\"/></ssv:Parameter>\n",
        )),
        20,
        "32-bit range",
    );
    assert_error(
        &with_bindings(&inline_set(
            "            <ssv:Parameter name=\"x\"><ssv:Boolean value=\"yes\"/></ssv:Parameter>\n",
        )),
        20,
        "not a boolean",
    );
    assert_error(
        &with_bindings(&inline_set("            <ssv:Parameter name=\"x\"/>\n")),
        20,
        "no value of a supported type",
    );
    // Twice is a slip, as a second --param of a name: one value would be lost (the last won).
    assert_error(
        &with_bindings(&inline_set(
            "            <ssv:Parameter name=\"x\"><ssv:Real value=\"1\"/></ssv:Parameter>\n            <ssv:Parameter name=\"x\"><ssv:Real value=\"2\"/></ssv:Parameter>\n",
        )),
        21,
        "parameter `x` is given twice in this set (first at line 20)",
    );
    assert_error(
        &with_bindings(&inline_set(
            "            <ssv:Parameter name=\"x\"><ssv:Real value=\"1\"/>\n<ssv:Real value=\"2\"/></ssv:Parameter>\n",
        )),
        21,
        "parameter `x` has two values (<ssv:Real> is its second)",
    );
    let units = "          <ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version=\"1.0\" name=\"s\"><ssv:Parameters>\n            <ssv:Parameter name=\"x\"><ssv:Real value=\"1\" unit=\"mm\"/></ssv:Parameter>\n          </ssv:Parameters><ssv:Units>\n<ssc:Unit name=\"mm\"><ssc:BaseUnit m=\"1\" factor=\"0.001\"/></ssc:Unit>\n<ssc:Unit name=\"mm\"><ssc:BaseUnit m=\"1\" factor=\"1000\"/></ssc:Unit>\n</ssv:Units></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>\n";
    assert_error(&with_bindings(units), 23, "unit `mm` is defined twice");
    assert_error(
        &with_bindings("          <ssd:ParameterBinding source=\"nowhere.ssv\"/>\n"),
        19,
        "nowhere.ssv does not exist",
    );
    // A system parameter must name a component; one that binds a connector of the system itself
    // (OMSimulator writes these) says so.
    let system_binding = |name: &str, after: &str| {
        format!(
            "    <ssd:ParameterBindings>\n{}    </ssd:ParameterBindings>\n{after}",
            inline_set(&format!(
                "            <ssv:Parameter name=\"{name}\"><ssv:Real value=\"1\"/></ssv:Parameter>\n"
            ))
        )
    };
    assert_error(
        &document("", "", &system_binding("zz.k", "")),
        22,
        "does not start with a component name",
    );
    let own_connector = system_binding(
        "k_cref",
        "    <ssd:Connectors><ssd:Connector name=\"k_cref\" kind=\"parameter\"/></ssd:Connectors>\n",
    );
    assert_error(
        &document("", "", &own_connector),
        22,
        "binds a connector of the system itself",
    );
}

/// A parameter file or FMU that exists but is not a regular file (a directory, a FIFO) is named
/// for what it is: reading a FIFO would block, and "does not exist" would send the user looking
/// for a file that is there.
#[test]
fn sources_that_are_not_regular_files_say_what_they_are() {
    assert_error(
        &with_bindings("          <ssd:ParameterBinding source=\"resources\"/>\n"),
        19,
        "resources is a directory, not a file",
    );
    let dir = workspace();
    let status = std::process::Command::new("mkfifo")
        .arg(dir.path().join("fifo.ssv"))
        .status()
        .expect("run mkfifo");
    assert!(status.success());
    let path = dir.path().join("t.ssd");
    fs::write(
        &path,
        with_bindings("          <ssd:ParameterBinding source=\"fifo.ssv\"/>\n"),
    )
    .expect("write");
    let error = read_ssd(&path).expect_err("a FIFO is refused");
    assert!(
        error.message.contains("fifo.ssv is not a regular file"),
        "{error}"
    );
    fs::write(
        &path,
        with_bindings("").replace("resources/a.fmu", "fifo.ssv"),
    )
    .expect("write");
    let error = read_ssd(&path).expect_err("a FIFO source is refused");
    assert!(
        error.message.contains("fifo.ssv is not a regular file"),
        "{error}"
    );
}

/// A FIFO given as the system itself (an .ssd, an .ssp, a directory's SystemStructure.ssd) or as
/// an .fmu is refused at once: opening one waits for a writer, and the run hung for ever.
#[test]
fn a_fifo_as_the_system_or_the_fmu_is_refused_not_waited_on() {
    let dir = workspace();
    let system = dir.path().join("system");
    fs::create_dir(&system).expect("dir");
    for path in [
        dir.path().join("f.ssd"),
        dir.path().join("f.ssp"),
        dir.path().join("f.fmu"),
        system.join("SystemStructure.ssd"),
    ] {
        let status = std::process::Command::new("mkfifo")
            .arg(&path)
            .status()
            .expect("run mkfifo");
        assert!(status.success());
    }
    let (done, waiting) = std::sync::mpsc::channel();
    let root = dir.path().to_path_buf();
    std::thread::spawn(move || {
        let messages: Vec<String> = [root.join("f.ssd"), root.join("f.ssp"), root.join("system")]
            .iter()
            .map(|path| {
                orchestrator::ssp::read_system(path)
                    .map(|_| ())
                    .expect_err("a FIFO")
                    .to_string()
            })
            .chain(std::iter::once(
                orchestrator::Fmu::open(&root.join("f.fmu"))
                    .map(|_| ())
                    .expect_err("a FIFO")
                    .to_string(),
            ))
            .collect();
        let _ = done.send(messages);
    });
    let messages = waiting
        .recv_timeout(std::time::Duration::from_secs(20))
        .expect("every FIFO refused within 20 s, not waited on");
    for message in messages {
        assert!(message.contains("not a regular file"), "{message}");
    }
}

#[test]
fn errors_in_an_ssv_file_name_that_file() {
    let dir = workspace();
    fs::write(
        dir.path().join("bad.ssv"),
        "<ssv:ParameterSet xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"bad\">\n  <ssv:Parameters>\n    <ssv:Parameter name=\"k\"><ssv:Real/></ssv:Parameter>\n  </ssv:Parameters>\n</ssv:ParameterSet>\n",
    )
    .expect("ssv");
    let path = dir.path().join("t.ssd");
    fs::write(
        &path,
        with_bindings("          <ssd:ParameterBinding source=\"bad.ssv\"/>\n"),
    )
    .expect("ssd");
    let error = read_ssd(&path).expect_err("Real without value");
    assert!(error.origin.file.ends_with("bad.ssv"), "{error}");
    assert_eq!(error.origin.line, 3, "{error}");
    assert!(error.message.contains("`value`"), "{error}");
}

#[test]
fn coupling_options_in_the_master_annotation_and_their_errors() {
    let master = |attributes: &str, children: &str| {
        format!(
            "    <ssd:Annotations><ssc:Annotation type=\"org.hydroarm.master\"><hydroarm:Master xmlns:hydroarm=\"x\" algorithm=\"jacobi\" {attributes}>{children}</hydroarm:Master></ssc:Annotation></ssd:Annotations>\n"
        )
    };
    let spec = read_text(&document(
        "",
        "",
        &master(
            "extrapolation=\"linear\" stepTolerance=\"1e-5\" maxStep=\"0.02\"",
            "<hydroarm:Bond effort=\"a.y\" flow=\"b.y\"/>",
        ),
    ))
    .expect("coupling");
    let coupling = spec.coupling.expect("coupling options");
    assert_eq!(coupling.extrapolation, orchestrator::Extrapolation::Linear);
    let control = coupling.step_control.expect("step control");
    assert_eq!(
        (control.tolerance, control.max_step, control.rollback),
        (1e-5, 0.02, true)
    );
    assert!(coupling.input_derivatives && coupling.loops.is_none());
    assert_eq!(coupling.bonds.len(), 1);
    assert_eq!(
        coupling.iterate_by,
        orchestrator::IterationMethod::FixedPoint
    );
    let newton = read_text(&document(
        "",
        "",
        &master("iterations=\"6\" iterateBy=\"newton\"", ""),
    ))
    .expect("newton")
    .coupling
    .expect("coupling options");
    assert_eq!(
        (newton.iterations, newton.iterate_by),
        (6, orchestrator::IterationMethod::Newton)
    );
    // A Master element with only the algorithm asks for no coupling loop.
    let plain = read_text(&document("", "", &master("", ""))).expect("plain");
    assert!(plain.coupling.is_none());
    for (attributes, children, message) in [
        (
            "extrapolation=\"cubic\"",
            "",
            "unknown extrapolation `cubic`",
        ),
        (
            "stepTolerance=\"-1\" maxStep=\"1\"",
            "",
            "stepTolerance=\"-1\"",
        ),
        ("stepTolerance=\"1e-4\"", "", "needs maxStep"),
        ("maxStep=\"1\"", "", "add stepTolerance"),
        ("loopTolerance=\"1e-6\"", "", "needs solveLoops"),
        ("solveLoops=\"maybe\"", "", "true or false"),
        ("iterations=\"-2\"", "", "whole number"),
        (
            "iterations=\"3\" iterateBy=\"secant\"",
            "",
            "unknown iterateBy `secant`",
        ),
        ("", "<hydroarm:Bond effort=\"a.y\"/>", "`flow`"),
        // A typo is refused, not ignored (the loop asked for would not run).
        (
            "iteration=\"5\"",
            "",
            "unknown Master attribute `iteration`",
        ),
        (
            "",
            "<hydroarm:Bund effort=\"a.y\" flow=\"b.y\"/>",
            "unknown element `Bund`",
        ),
        (
            "",
            "<hydroarm:Bond effort=\"a.y\" flow=\"b.y\" flwo=\"c.y\"/>",
            "unknown Bond attribute `flwo`",
        ),
        (
            "",
            "<hydroarm:Bond effort=\"a.y\" flow=\"b.y\"/><hydroarm:Bond effort=\"a.y\" flow=\"b.y\"/>",
            "declared twice",
        ),
    ] {
        let error = error_of(&document("", "", &master(attributes, children)));
        assert!(error.message.contains(message), "{attributes}: {error}");
        assert!(error.origin.line > 1, "{error}");
    }
}

#[test]
fn step_size_annotations_and_hints() {
    let oms = "    <ssd:Annotations><ssc:Annotation type=\"org.openmodelica\"><oms:Annotations xmlns:oms=\"x\"><oms:SimulationInformation><oms:FixedStepMaster description=\"oms-ma\" stepSize=\"0.01\"/></oms:SimulationInformation></oms:Annotations></ssc:Annotation></ssd:Annotations>\n";
    let spec = read_text(&document("", "", oms)).expect("oms step");
    assert_eq!(spec.experiment.step_size, Some(0.01));

    let experiment = |step: &str| {
        format!(
            "  <ssd:DefaultExperiment startTime=\"0\" stopTime=\"1\"><ssd:Annotations><ssc:Annotation type=\"com.opensimulationplatform\"><osp:Algorithm xmlns:osp=\"y\"><osp:FixedStepAlgorithm baseStepSize=\"{step}\"/></osp:Algorithm></ssc:Annotation></ssd:Annotations></ssd:DefaultExperiment>\n"
        )
    };
    let with_experiment = |system_extra: &str, step: &str| {
        document("", "", system_extra).replace(
            "  </ssd:System>\n",
            &format!("  </ssd:System>\n{}", experiment(step)),
        )
    };
    let spec = read_text(&with_experiment(oms, "0.01")).expect("agreeing annotations");
    assert_eq!(spec.experiment.step_size, Some(0.01));
    assert_error(
        &with_experiment(oms, "0.02"),
        20,
        "disagrees with the OSP baseStepSize",
    );
    assert_error(&with_experiment("", "-1"), 21, "must be positive");
    let twice = with_experiment("", "0.01").replace(
        "  </ssd:System>\n",
        &format!("  </ssd:System>\n{}", experiment("0.02")),
    );
    assert_error(&twice, 22, "a second <ssd:DefaultExperiment>");

    let hinted = |value: &str| {
        with_experiment("", "0.001").replace(
            "<ssd:Component name=\"b\" source=\"resources/b.fmu\">\n",
            &format!("<ssd:Component name=\"b\" source=\"resources/b.fmu\">\n<ssd:Annotations><ssc:Annotation type=\"com.opensimulationplatform\"><osp:StepSizeHint xmlns:osp=\"y\" value=\"{value}\"/></ssc:Annotation></ssd:Annotations>\n"),
        )
    };
    let spec = read_text(&hinted("0.005")).expect("hint");
    assert_eq!(
        spec.components
            .iter()
            .map(|c| c.decimation)
            .collect::<Vec<_>>(),
        [1, 5]
    );
    assert_error(&hinted("0.0025"), 12, "not a whole multiple");
    assert_error(
        &hinted("0.005\"/><osp:StepSizeHint xmlns:osp=\"y\" value=\"0.004"),
        12,
        "component `b` has a second StepSizeHint",
    );
    // Numbers written short, and a hint that is no step said to be one.
    assert_error(
        &hinted("1e-300"),
        12,
        "step size hint 1e-300 is not a whole multiple of the base step 0.001",
    );
    for bad in ["0", "-0.002", "NaN", "INF"] {
        assert_error(&hinted(bad), 12, "must be positive and finite");
    }
}

/// Builds an .ssp in memory from (entry name, contents).
fn zip_file(path: &Path, entries: &[(&str, &[u8])]) {
    let file = fs::File::create(path).expect("create");
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default();
    for (name, contents) in entries {
        zip.start_file(*name, options).expect("entry");
        zip.write_all(contents).expect("write");
    }
    zip.finish().expect("finish");
}

#[test]
fn archives_unpack_and_resolve_inside() {
    let dir = tempfile::tempdir().expect("tempdir");
    let ssp = dir.path().join("pi.ssp");
    let ssd = fs::read(data("pi.ssd")).expect("pi.ssd");
    zip_file(
        &ssp,
        &[
            ("SystemStructure.ssd", &ssd),
            ("resources/PIController.fmu", b"not really an fmu"),
            ("resources/FirstOrderPlant.fmu", b""),
        ],
    );
    let archive = read_ssp(&ssp).expect("pi.ssp");
    let unpacked = archive.dir().to_path_buf();
    assert_eq!(archive.spec.components.len(), 2);
    for component in &archive.spec.components {
        assert!(component.source.is_absolute());
        assert!(component.source.is_file(), "{}", component.source.display());
        assert!(
            component
                .source
                .starts_with(unpacked.canonicalize().expect("canonical"))
        );
    }
    assert_eq!(
        fs::read(&archive.spec.components[0].source).expect("read"),
        b"not really an fmu"
    );
    assert_eq!(
        archive.spec.components[0].origin.file,
        format!("{}!/SystemStructure.ssd", ssp.display())
    );
    // Messages name an FMU inside the archive, not by its temporary path.
    assert_eq!(
        archive.spec.components[0].shown_as.as_deref(),
        Some(format!("{}!/resources/PIController.fmu", ssp.display()).as_str())
    );
    let (spec, kept) = read_system(&ssp).expect("read_system .ssp");
    let kept = kept.expect("an archive is kept alive");
    assert_eq!(spec, kept.spec);
    assert_ne!(kept.dir(), archive.dir(), "each read unpacks afresh");
    drop(archive);
    assert!(!unpacked.exists(), "the unpacked files go with the archive");

    let (spec, kept) = read_system(&data("pi.ssd")).expect("read_system .ssd");
    assert!(kept.is_none());
    assert_eq!(spec.components.len(), 2);
    assert!(spec.components.iter().all(|c| c.shown_as.is_none()));
    // An unpacked SSP: a directory with SystemStructure.ssd at its root.
    let unpacked_dir = workspace();
    fs::copy(
        data("pi.ssd"),
        unpacked_dir.path().join("SystemStructure.ssd"),
    )
    .expect("copy");
    for fmu in ["PIController.fmu", "FirstOrderPlant.fmu"] {
        fs::write(unpacked_dir.path().join("resources").join(fmu), b"").expect("fmu");
    }
    let (spec, kept) = read_system(unpacked_dir.path()).expect("read_system dir");
    assert!(kept.is_none());
    assert!(spec.components[0].source.starts_with(unpacked_dir.path()));
    let error = read_system(&data("README.md")).expect_err("not a system");
    assert!(error.message.contains("expected an .ssd"), "{error}");
}

#[test]
fn archive_errors() {
    let dir = tempfile::tempdir().expect("tempdir");
    let ssp = dir.path().join("evil.ssp");
    zip_file(&ssp, &[("../evil.txt", b"x"), ("SystemStructure.ssd", b"")]);
    let error = read_ssp(&ssp).expect_err("zip slip");
    assert!(error.message.contains("unsafe entry name"), "{error}");
    assert!(
        !dir.path()
            .parent()
            .expect("parent")
            .join("evil.txt")
            .exists()
    );

    zip_file(&ssp, &[("resources/a.fmu", b"")]);
    let error = read_ssp(&ssp).expect_err("no ssd");
    assert!(error.message.contains("no SystemStructure.ssd"), "{error}");

    let escaping = document("", "", "").replace("resources/b.fmu", "../b.fmu");
    zip_file(
        &ssp,
        &[
            ("SystemStructure.ssd", escaping.as_bytes()),
            ("resources/a.fmu", b""),
        ],
    );
    let error = read_ssp(&ssp).expect_err("source outside the archive");
    assert_eq!(error.origin.line, 11, "{error}");
    assert!(
        error.origin.file.ends_with("evil.ssp!/SystemStructure.ssd"),
        "{error}"
    );
    assert!(error.message.contains("outside the archive"), "{error}");

    fs::write(&ssp, b"not a zip").expect("write");
    let error = read_ssp(&ssp).expect_err("not a zip");
    assert!(error.message.contains("not a valid zip"), "{error}");
}

/// Strips origins, which legitimately differ between the written and the original file.
fn without_origins(mut spec: SystemSpec) -> SystemSpec {
    for component in &mut spec.components {
        component.origin = Origin::default();
        for parameter in &mut component.parameters {
            parameter.origin = Origin::default();
        }
    }
    for connection in &mut spec.connections {
        connection.origin = Origin::default();
    }
    spec
}

#[test]
fn write_then_read_round_trips() {
    let dir = workspace();
    let base = dir.path().canonicalize().expect("canonical");
    let component = |name: &str, decimation: u32, parameters: Vec<ParameterSpec>| ComponentSpec {
        name: name.to_owned(),
        source: base.join(format!("resources/{name}.fmu")),
        shown_as: None,
        parameters,
        decimation,
        origin: Origin::default(),
        placement: orchestrator::remote::Placement::default(),
    };
    let p = |name: &str, value: Value| ParameterSpec::new(name, value, Origin::default());
    let spec = SystemSpec {
        name: "round <trip> & \"quotes\"".to_owned(),
        components: vec![
            component(
                "a",
                1,
                vec![
                    p("k", Value::Real(0.1 + 0.2)),
                    p("tiny", Value::Real(-1.25e-300)),
                    p("n", Value::Integer(i32::MIN)),
                    p("on", Value::Boolean(false)),
                    p(
                        "text",
                        Value::String("line 1\nline\t2 <&> \"q\"".to_owned()),
                    ),
                ],
            ),
            component(
                "b",
                3,
                vec![
                    p("joint[1].q0", Value::Real(0.5)),
                    // Units round-trip: a defined one with its BaseUnit (written to the set's
                    // Units), and one known by name only.
                    ParameterSpec {
                        unit: Some(model_description::Unit {
                            name: "bar".to_owned(),
                            base_unit: Some(model_description::BaseUnit {
                                kg: 1,
                                m: -1,
                                s: -2,
                                factor: 1e5,
                                ..model_description::BaseUnit::default()
                            }),
                            display_units: Vec::new(),
                        }),
                        ..p("supply.p", Value::Real(100.0))
                    },
                    ParameterSpec {
                        unit: Some(model_description::Unit {
                            name: "mbar".to_owned(),
                            base_unit: None,
                            display_units: Vec::new(),
                        }),
                        ..p("valve.dp_N", Value::Real(7.0))
                    },
                ],
            ),
        ],
        connections: vec![
            ConnectionSpec {
                from: ("a".to_owned(), "y".to_owned()),
                to: ("b".to_owned(), "u[1]".to_owned()),
                origin: Origin::default(),
            },
            ConnectionSpec {
                from: ("b".to_owned(), "flag".to_owned()),
                to: ("a".to_owned(), "u".to_owned()),
                origin: Origin::default(),
            },
        ],
        experiment: ExperimentSpec {
            start_time: Some(0.0),
            stop_time: Some(2.6),
            step_size: Some(0.002),
            // Round-trips through the org.hydroarm.master annotation.
            algorithm: Some(Algorithm::GaussSeidel),
        },
        // So do the coupling loop's options, in the same Master element.
        coupling: Some(orchestrator::CouplingOptions {
            extrapolation: orchestrator::Extrapolation::Quadratic,
            input_derivatives: false,
            step_control: Some(orchestrator::StepControl {
                tolerance: 1e-4,
                max_step: 0.01,
                rollback: false,
            }),
            loops: Some(orchestrator::LoopSolver {
                tolerance: 1e-9,
                ..orchestrator::LoopSolver::default()
            }),
            bonds: vec![orchestrator::Bond {
                effort: "a.y".to_owned(),
                flow: "b.flag<&>".to_owned(),
            }],
            iterations: 4,
            iterate_by: orchestrator::IterationMethod::Newton,
        }),
    };
    let types = |component: &str, variable: &str| match (component, variable) {
        ("b", "flag") | ("a", "u") => Some(ConnectorType::Boolean),
        _ => None,
    };
    let text = write_ssd(&spec, &base, &types);
    assert!(text.contains("source=\"resources/a.fmu\""), "{text}");
    assert!(text.contains("<ssd:Connector name=\"flag\" kind=\"output\"><ssc:Boolean/>"));
    assert!(text.contains("<ssd:Connector name=\"u[1]\" kind=\"input\"><ssc:Real/>"));
    assert!(
        text.contains("<osp:StepSizeHint value=\"0.006\"/>"),
        "{text}"
    );
    assert!(text.contains("stepSize=\"0.002\""));
    assert!(text.contains("baseStepSize=\"0.002\""));
    let path = base.join("written.ssd");
    fs::write(&path, &text).expect("write");
    let read = read_ssd(&path).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(without_origins(read), spec);

    // The reference file survives a round trip too; with a base the sources are not under,
    // they are written as absolute paths, so the copy may live anywhere.
    let pi = read_ssd(&data("pi.ssd")).expect("pi.ssd");
    let text = write_ssd(&pi, Path::new("/nonexistent"), &|_, _| None);
    let again_path = base.join("pi-again.ssd");
    fs::write(&again_path, &text).expect("write");
    let again = read_ssd(&again_path).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(without_origins(again), without_origins(pi));
}

#[test]
fn the_paper_system_parses() {
    // systems/paper.ssd names FMUs that `cargo xtask fmu` builds; check its structure against
    // placeholder FMUs in a scratch copy.
    let paper = Path::new(env!("CARGO_MANIFEST_DIR")).join("../systems/paper.ssd");
    let dir = tempfile::tempdir().expect("tempdir");
    fs::create_dir(dir.path().join("resources")).expect("mkdir");
    for fmu in ["HydraulicRobot.fmu", "AdaptiveController.fmu"] {
        fs::write(dir.path().join("resources").join(fmu), b"").expect("fmu");
    }
    let copy = dir.path().join("paper.ssd");
    fs::copy(&paper, &copy).expect("copy paper.ssd");
    let spec = read_ssd(&copy).expect("paper.ssd");
    let names: Vec<_> = spec.components.iter().map(|c| c.name.as_str()).collect();
    // The controller comes first so that Gauss-Seidel steps it before the plant (zero-delay sampling).
    assert_eq!(names, ["controller", "plant"]);
    assert!(
        spec.components[1]
            .source
            .ends_with("resources/HydraulicRobot.fmu")
    );
    assert!(
        spec.components[0]
            .source
            .ends_with("resources/AdaptiveController.fmu")
    );
    assert!(spec.components.iter().all(|c| c.parameters.is_empty()));
    let mut connections: Vec<_> = spec.connections.iter().map(pairs).collect();
    connections.sort();
    assert_eq!(
        connections,
        [
            (("controller", "valve[1].u"), ("plant", "valve[1].u")),
            (("controller", "valve[2].u"), ("plant", "valve[2].u")),
            (("plant", "joint[1].q"), ("controller", "joint[1].q")),
            (("plant", "joint[2].q"), ("controller", "joint[2].q")),
        ]
    );
    assert_eq!(
        spec.experiment,
        ExperimentSpec {
            start_time: Some(0.0),
            stop_time: Some(2.6),
            step_size: Some(0.002),
            // systems/paper.ssd declares its master: the controller-first Gauss-Seidel of RESULTS.md.
            algorithm: Some(Algorithm::GaussSeidel),
        }
    );
}

#[test]
fn written_parameters_keep_the_winning_value() {
    let spec = read_ssd(&data("params.ssd")).expect("params.ssd");
    let text = write_ssd(&spec, Path::new("/nonexistent"), &|_, _| None);
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("params-again.ssd");
    fs::write(&path, &text).expect("write");
    let again = read_ssd(&path).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let values = |c: &ComponentSpec| -> Vec<(String, Value)> {
        c.parameters
            .iter()
            .map(|p| (p.variable.clone(), p.value.clone()))
            .collect()
    };
    let expected = |c: &ComponentSpec| -> Vec<(String, Value)> {
        let all = values(c);
        all.iter()
            .enumerate()
            .filter(|(i, (n, _))| !all[i + 1..].iter().any(|(m, _)| m == n))
            .map(|(_, p)| p.clone())
            .collect()
    };
    assert_eq!(values(&again.components[0]), expected(&spec.components[0]));
    assert_eq!(values(&again.components[1]), expected(&spec.components[1]));
    assert_eq!(
        values(&again.components[1]),
        [
            ("T".to_owned(), Value::Real(0.1)),
            ("init.y0".to_owned(), Value::Real(5.0))
        ]
    );
    assert_eq!(again.components[0].decimation, 2);
    assert_eq!(again.experiment, spec.experiment);
}

#[test]
fn an_unknown_or_repeated_master_annotation_is_refused_with_its_line() {
    // pi.ssd with one more annotation on its System (line 33), beside the resources it names.
    let original = fs::read_to_string(data("pi.ssd")).expect("pi.ssd");
    let read = |master: &str| {
        let text = original.replace(
            "</ssc:Annotation></ssd:Annotations>\n  </ssd:System>",
            &format!(
                "</ssc:Annotation><ssc:Annotation type=\"org.hydroarm.master\">{master}\
                 </ssc:Annotation></ssd:Annotations>\n  </ssd:System>"
            ),
        );
        assert_ne!(text, original, "the annotation was not inserted");
        let path = data("master-annotation-test.ssd");
        fs::write(&path, text).expect("write");
        let spec = read_ssd(&path);
        fs::remove_file(&path).expect("remove");
        spec
    };
    assert_eq!(
        read_ssd(&data("pi.ssd")).expect("pi").experiment.algorithm,
        None
    );
    let ok = read("<Master algorithm=\"jacobi\"/>").expect("jacobi");
    assert_eq!(ok.experiment.algorithm, Some(Algorithm::Jacobi));
    let err = read("<Master algorithm=\"newton\"/>")
        .unwrap_err()
        .to_string();
    assert!(err.contains("master-annotation-test.ssd:33"), "{err}");
    assert!(err.contains("`newton`"), "{err}");
    let err = read("<Master algorithm=\"jacobi\"/><Master algorithm=\"jacobi\"/>")
        .unwrap_err()
        .to_string();
    assert!(err.contains("second"), "{err}");
}

#[test]
fn placement_annotations_are_read_written_and_checked() {
    use orchestrator::spec::Placement;
    let placed = |a: &str, b: &str| {
        let annotate = |attributes: &str| {
            format!(
                "<ssd:Annotations><ssc:Annotation type=\"org.hydroarm.placement\"><hydroarm:Placement xmlns:hydroarm=\"urn:hydroarm:ssp:master\" {attributes}/></ssc:Annotation></ssd:Annotations>\n"
            )
        };
        let mut text = document("", "", "");
        if !a.is_empty() {
            text = text.replace(
                "<ssd:Component name=\"a\" source=\"resources/a.fmu\">\n",
                &format!(
                    "<ssd:Component name=\"a\" source=\"resources/a.fmu\">\n{}",
                    annotate(a)
                ),
            );
        }
        if !b.is_empty() {
            text = text.replace(
                "<ssd:Component name=\"b\" source=\"resources/b.fmu\">\n",
                &format!(
                    "<ssd:Component name=\"b\" source=\"resources/b.fmu\">\n{}",
                    annotate(b)
                ),
            );
        }
        text
    };
    let mut spec = read_text(&placed(
        "mode=\"process\"",
        "mode=\"remote\" address=\"10.0.0.5:7450\"",
    ))
    .expect("placements");
    assert_eq!(spec.components[0].placement, Placement::Process);
    assert_eq!(
        spec.components[1].placement,
        Placement::Remote("10.0.0.5:7450".to_owned())
    );
    // Written back and read again: the same placements.
    let dir = workspace();
    for component in &mut spec.components {
        let file = component.source.file_name().expect("name").to_owned();
        component.source = dir.path().join("resources").join(file);
    }
    let text = write_ssd(&spec, dir.path(), &|_, _| None);
    assert!(text.contains("org.hydroarm.placement"), "{text}");
    let path = dir.path().join("again.ssd");
    fs::write(&path, text).expect("write");
    let again = read_ssd(&path).expect("round trip");
    let placements = |s: &SystemSpec| -> Vec<Placement> {
        s.components.iter().map(|c| c.placement.clone()).collect()
    };
    assert_eq!(placements(&again), placements(&spec));
    // No annotation: in-process; and refusals name the line.
    let plain = read_text(&placed("", "")).expect("plain");
    assert!(
        placements(&plain)
            .iter()
            .all(|p| *p == Placement::InProcess)
    );
    assert_error(
        &placed("mode=\"elsewhere\"", ""),
        6,
        "unknown placement mode `elsewhere`",
    );
    assert_error(
        &placed("mode=\"remote\" address=\" \"", ""),
        6,
        "non-empty address",
    );
    assert_error(&placed("mode=\"remote\"", ""), 6, "address");
}
