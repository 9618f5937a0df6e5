//! The generated modelDescription.xml is valid, matches the committed copy, and describes the interface.

use fmi2_export::description::{check_committed_xml, model_description};
use fmi2_export::{Causality, Dependencies, Variability};
use fmu_controller::fmu::INFO;
use std::path::Path;

#[test]
fn table_is_consistent_and_the_description_valid() {
    INFO.check().expect("table");
    let problems = model_description(&INFO).validate();
    assert!(problems.is_empty(), "{problems:#?}");
}

#[test]
fn committed_xml_is_up_to_date() {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../modelDescription/generated/AdaptiveController.xml"
    ));
    check_committed_xml(&INFO, path).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn outputs_are_discrete_without_direct_feedthrough() {
    let outputs: Vec<_> = INFO
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .collect();
    assert_eq!(outputs.len(), 26);
    for v in outputs {
        assert_eq!(v.variability, Variability::Discrete, "{}", v.name);
        assert_eq!(v.dependencies, Dependencies::None, "{}", v.name);
    }
    let inputs: Vec<_> = INFO
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .map(|v| v.name)
        .collect();
    assert_eq!(
        inputs,
        [
            "joint[1].q",
            "joint[2].q",
            "ref_in[1].q",
            "ref_in[1].dq",
            "ref_in[1].ddq",
            "ref_in[2].q",
            "ref_in[2].dq",
            "ref_in[2].ddq"
        ]
    );
    let e = INFO.default_experiment;
    assert_eq!((e.start_time, e.stop_time, e.step_size), (0.0, 2.6, 0.002));
}
