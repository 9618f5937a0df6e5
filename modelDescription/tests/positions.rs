//! Reported positions do not depend on a UTF-8 byte order mark or on the line-end convention
//! (LF, CR LF, CR alone), for the FMI 2.0 and the FMI 3.0 reader. A BOM used to shift every
//! position three bytes early (an element in columns 1-3 was reported on the line before), and a
//! file with CR line ends reported every error on line 1.

use model_description::fmi3::ScalarView;
use model_description::*;

/// `lines` joined by `end`, with a BOM in front if `bom`.
fn text(lines: &[&str], end: &str, bom: bool) -> String {
    let mut text = if bom {
        "\u{FEFF}".to_owned()
    } else {
        String::new()
    };
    text.push_str(&lines.join(end));
    text.push_str(end);
    text
}

/// Every combination of BOM and line end, with a name for the messages.
fn variants(lines: &[&str]) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for bom in [false, true] {
        for (end_name, end) in [("LF", "\n"), ("CRLF", "\r\n"), ("CR", "\r")] {
            let name = format!("{}{end_name}", if bom { "BOM+" } else { "" });
            out.push((name, text(lines, end, bom)));
        }
    }
    out
}

#[track_caller]
fn assert_at(name: &str, error: &ParseError, line: usize, column: usize, fragment: &str) {
    assert_eq!(
        (error.line, error.column),
        (line, column),
        "{name}: {error}"
    );
    assert!(error.to_string().contains(fragment), "{name}: {error}");
}

const FMI2_HEAD: [&str; 4] = [
    r#"<?xml version="1.0" encoding="UTF-8"?>"#,
    r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{m}">"#,
    r#"  <CoSimulation modelIdentifier="m"/>"#,
    "  <ModelVariables>",
];

#[test]
fn fmi2_positions_ignore_the_bom_and_line_ends() {
    // A value error in an element at column 1 (line 5).
    let mut bad_value = FMI2_HEAD.to_vec();
    bad_value.extend([
        r#"<ScalarVariable name="k" valueReference="x2" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>"#,
        "  </ModelVariables>",
        "</fmiModelDescription>",
    ]);
    // A rule of the checked reader, on line 6 at column 5.
    let mut no_start = FMI2_HEAD.to_vec();
    no_start.extend([
        r#"    <ScalarVariable name="y" valueReference="0" causality="local" variability="continuous"><Real/></ScalarVariable>"#,
        r#"    <ScalarVariable name="u" valueReference="1" causality="input" variability="continuous"><Real/></ScalarVariable>"#,
        "  </ModelVariables>",
        "</fmiModelDescription>",
    ]);
    // Malformed XML: a mismatched end tag at column 3 of line 6.
    let mut malformed = FMI2_HEAD.to_vec();
    malformed.extend([
        r#"<ScalarVariable name="y" valueReference="0"><Real/></ScalarVariable>"#,
        "  </ModelVariablez>",
        "</fmiModelDescription>",
    ]);
    for (name, xml) in variants(&bad_value) {
        let error = ModelDescription::from_xml(&xml).unwrap_err();
        assert_at(&name, &error, 5, 1, r#"valueReference="x2""#);
        let error = ModelDescription::from_xml_checked(&xml).unwrap_err();
        assert_at(&name, &error, 5, 1, r#"valueReference="x2""#);
    }
    for (name, xml) in variants(&no_start) {
        let error = ModelDescription::from_xml_checked(&xml).unwrap_err();
        assert_at(&name, &error, 6, 5, "u: a start value is required");
    }
    for (name, xml) in variants(&malformed) {
        let error = ModelDescription::from_xml(&xml).unwrap_err();
        assert!(
            matches!(error.kind, ParseErrorKind::Xml(_)),
            "{name}: {error}"
        );
        assert_eq!(error.line, 6, "{name}: {error}");
        assert!(error.column <= 3, "{name}: {error}");
    }
}

#[test]
fn a_bom_takes_no_column_on_the_first_line() {
    let xml = "\u{FEFF}<fmiModelDescription fmiVersion=\"2.0\" guid=\"g\"/>";
    let error = ModelDescription::from_xml(xml).unwrap_err();
    assert_at("BOM", &error, 1, 1, "no modelName");
}

const FMI3_HEAD: [&str; 4] = [
    r#"<?xml version="1.0" encoding="UTF-8"?>"#,
    r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{m}">"#,
    r#"  <CoSimulation modelIdentifier="m"/>"#,
    "  <ModelVariables>",
];

#[test]
fn fmi3_positions_ignore_the_bom_and_line_ends() {
    let tail = ["  </ModelVariables>", "</fmiModelDescription>"];
    let mut bad_value = FMI3_HEAD.to_vec();
    bad_value.push(r#"<Float64 name="x" valueReference="0" start="zz"/>"#);
    bad_value.extend(tail);
    let mut clock = FMI3_HEAD.to_vec();
    clock.push(r#"    <Float64 name="x" valueReference="0"/>"#);
    clock.push(
        r#"<Clock name="c" valueReference="1" causality="input" intervalVariability="constant"/>"#,
    );
    clock.extend(tail);
    let mut no_start = FMI3_HEAD.to_vec();
    no_start.push(r#"    <Float64 name="x" valueReference="0"/>"#);
    no_start.push(r#"  <Float64 name="u" valueReference="1" causality="input"/>"#);
    no_start.extend(tail);
    for (name, xml) in variants(&bad_value) {
        let error = ScalarView::from_xml_checked(&xml).unwrap_err();
        assert_at(&name, &error, 5, 1, r#"start="zz""#);
    }
    for (name, xml) in variants(&clock) {
        let error = ScalarView::from_xml_checked(&xml).unwrap_err();
        assert_at(&name, &error, 6, 1, "Clock variable `c`");
    }
    for (name, xml) in variants(&no_start) {
        let error = ScalarView::from_xml_checked(&xml).unwrap_err();
        assert_at(&name, &error, 6, 3, "u: a start value is required");
    }
}
