//! Build → to_xml → from_xml gives back the same description, and the XML has the shape the
//! XSD demands.

mod common;

use model_description::ModelDescription;

#[test]
fn built_description_is_valid() {
    let md = common::plant_like();
    assert_eq!(md.validate(), Vec::new());
    assert_eq!(md.expected_initial_unknowns(), vec![4, 9, 10]);
}

#[test]
fn round_trip_is_lossless() {
    let md = common::plant_like();
    let xml = md.to_xml();
    let back = ModelDescription::from_xml(&xml).unwrap_or_else(|e| panic!("{e}\n{xml}"));
    assert_eq!(back, md, "{xml}");
    // Writing again is byte-identical (no drift through a round trip).
    assert_eq!(back.to_xml(), xml);
}

#[test]
fn xml_follows_schema_order_and_conventions() {
    let xml = common::plant_like().to_xml();
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription "));
    let order = [
        "<CoSimulation ",
        "<UnitDefinitions>",
        "<TypeDefinitions>",
        "<LogCategories>",
        "<DefaultExperiment ",
        "<ModelVariables>",
        "<ModelStructure>",
        "<Outputs>",
        "<Derivatives>",
        "<InitialUnknowns>",
    ];
    let positions: Vec<usize> = order
        .iter()
        .map(|tag| xml.find(tag).unwrap_or_else(|| panic!("{tag} missing")))
        .collect();
    assert!(
        positions.windows(2).all(|w| w[0] < w[1]),
        "{positions:?}\n{xml}"
    );
    assert!(
        xml.contains("\n  <ModelVariables>\n    <ScalarVariable name=\"time\""),
        "2-space indent"
    );
    assert!(xml.contains("canGetAndSetFMUstate=\"true\""));
    assert!(!xml.contains("=\"false\""), "default flags are omitted");
    assert!(
        xml.contains("<BaseUnit kg=\"1\" m=\"-1\" s=\"-2\" factor=\"100000\"/>"),
        "{xml}"
    );
    assert!(xml.contains("<BaseUnit rad=\"1\"/>"));
    assert!(xml.contains("factor=\"57.29577951308232\""));
    assert!(xml.contains("start=\"1e-300\""));
    assert!(xml.contains("<Unknown index=\"3\" dependencies=\"\"/>"));
    assert!(xml.contains("<Unknown index=\"4\"/>"));
    assert!(xml.contains("<Boolean start=\"true\"/>"));
    assert!(
        xml.contains("&#10;")
            && xml.contains("&amp;")
            && xml.contains("&lt;")
            && xml.contains("&quot;")
    );
}

#[test]
fn empty_lists_are_omitted() {
    let mut md = common::plant_like();
    md.unit_definitions.clear();
    md.type_definitions.clear();
    md.log_categories.clear();
    md.model_structure.outputs.clear();
    md.model_structure.derivatives.clear();
    md.model_structure.initial_unknowns.clear();
    let xml = md.to_xml();
    for tag in [
        "UnitDefinitions",
        "TypeDefinitions",
        "LogCategories",
        "Outputs",
        "Derivatives",
        "InitialUnknowns",
    ] {
        assert!(!xml.contains(tag), "{tag} written although empty:\n{xml}");
    }
    assert!(xml.contains("<ModelStructure/>"));
}

#[test]
fn non_finite_values_are_never_written() {
    let mut md = common::plant_like();
    if let model_description::VariableValue::Real { start, .. } = &mut md.model_variables[1].value {
        *start = Some(f64::NAN);
    }
    if let Some(d) = &mut md.default_experiment {
        d.stop_time = Some(f64::INFINITY);
    }
    let xml = md.to_xml();
    assert!(
        !xml.to_lowercase().contains("nan") && !xml.to_lowercase().contains("inf"),
        "{xml}"
    );
    assert!(
        md.validate()
            .iter()
            .any(|p| p.location == "valve[1].u" && p.message.contains("finite"))
    );
    assert!(
        md.validate()
            .iter()
            .any(|p| p.location == "DefaultExperiment")
    );
}
