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
    // 30 Real outputs and the two Boolean flags est[i].b0_on_bound.
    assert_eq!(outputs.len(), 32);
    let flags: Vec<_> = outputs
        .iter()
        .filter(|v| v.ty.base() == fmi2_export::BaseType::Boolean)
        .map(|v| v.name)
        .collect();
    assert_eq!(flags, ["est[1].b0_on_bound", "est[2].b0_on_bound"]);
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

#[test]
fn earlier_value_references_and_scheme_items_are_kept() {
    // The learned-factor additions come after the robot block and at the end of the enumeration, so that a
    // master configured against the earlier interface by value reference or item value still works.
    let real = |name: &str| {
        INFO.variables
            .iter()
            .find(|v| v.name == name)
            .map(|v| v.vr)
            .unwrap_or_else(|| panic!("{name}"))
    };
    assert_eq!(real("valve[1].u"), 9);
    assert_eq!(real("est[2].d2"), 34);
    assert_eq!(real("d_max"), 75);
    assert_eq!(real("aff[1].down"), 111);
    let scheme = INFO
        .enum_types
        .iter()
        .find(|e| e.name == "ControlScheme")
        .expect("scheme enumeration");
    let names: Vec<_> = scheme.items.iter().map(|i| i.0).collect();
    assert_eq!(names[7], "modgeo_GMV");
    assert_eq!(names[10], "modgeo_general_GMV");
    assert_eq!(&names[11..], ["aff_GMVfixed", "aff_GMV"]);
}
