//! Every validity rule has an example that breaks it, starting from a valid description.

mod common;

use model_description::*;

/// Asserts that exactly the expected problem (by location and message fragment) is reported.
#[track_caller]
fn assert_problem(md: &ModelDescription, location: &str, fragment: &str) {
    let problems = md.validate();
    assert!(
        problems
            .iter()
            .any(|p| p.location == location && p.message.contains(fragment)),
        "expected a problem at {location:?} containing {fragment:?}, got {problems:#?}"
    );
}

fn with(f: impl FnOnce(&mut ModelDescription)) -> ModelDescription {
    let mut md = common::plant_like();
    assert_eq!(
        md.validate(),
        Vec::new(),
        "the base description must be valid"
    );
    f(&mut md);
    md
}

fn var_mut<'a>(md: &'a mut ModelDescription, name: &str) -> &'a mut ScalarVariable {
    md.model_variables
        .iter_mut()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("{name} missing"))
}

fn set_real_start(md: &mut ModelDescription, name: &str, value: Option<f64>) {
    match &mut var_mut(md, name).value {
        VariableValue::Real { start, .. } => *start = value,
        other => panic!("{name} is {}", other.type_name()),
    }
}

#[test]
fn fmi_version_must_be_2_0() {
    assert_problem(
        &with(|md| md.fmi_version = "2.0.4".to_owned()),
        "fmiModelDescription",
        "fmiVersion",
    );
}

#[test]
fn root_attributes() {
    assert_problem(&with(|md| md.guid.clear()), "fmiModelDescription", "guid");
    assert_problem(
        &with(|md| md.model_name.clear()),
        "fmiModelDescription",
        "modelName",
    );
    assert_problem(
        &with(|md| md.generation_date_and_time = Some("2024-01-01 10:00".to_owned())),
        "fmiModelDescription",
        "xs:dateTime",
    );
    assert_problem(
        &with(|md| md.variable_naming_convention = Some("dotted".to_owned())),
        "fmiModelDescription",
        "variableNamingConvention",
    );
}

#[test]
fn co_simulation_is_required_and_identifier_is_c() {
    assert_problem(
        &with(|md| md.co_simulation = None),
        "fmiModelDescription",
        "CoSimulation",
    );
    assert_problem(
        &with(|md| {
            if let Some(cs) = &mut md.co_simulation {
                cs.model_identifier = "hydraulic-robot".to_owned();
            }
        }),
        "CoSimulation",
        "C identifier",
    );
    assert_problem(
        &with(|md| {
            md.model_exchange = Some(ModelExchange {
                model_identifier: "1me".to_owned(),
            })
        }),
        "ModelExchange",
        "C identifier",
    );
}

#[test]
fn variable_names_are_unique() {
    assert_problem(
        &with(|md| var_mut(md, "label").name = "supply.p".to_owned()),
        "supply.p",
        "not unique",
    );
}

#[test]
fn value_references_are_unique_per_base_type() {
    assert_problem(
        &with(|md| var_mut(md, "joint[1].q_est").value_reference = 2),
        "joint[1].q_est",
        "valueReference 2",
    );
    // Enumerations are accessed as Integers, so they share the Integer space.
    assert_problem(
        &with(|md| var_mut(md, "mass.total").value_reference = 0),
        "mass.total",
        "valueReference 0",
    );
    // The same number in different base types is fine.
    assert_eq!(
        with(|md| var_mut(md, "enabled").value_reference = 1).validate(),
        Vec::new()
    );
}

#[test]
fn non_real_must_not_be_continuous() {
    assert_problem(
        &with(|md| var_mut(md, "enabled").variability = Variability::Continuous),
        "enabled",
        "continuous",
    );
}

#[test]
fn illegal_causality_variability_pairs() {
    assert_problem(
        &with(|md| var_mut(md, "supply.p").variability = Variability::Continuous),
        "supply.p",
        "not allowed",
    );
    assert_problem(
        &with(|md| var_mut(md, "valve[1].u").variability = Variability::Fixed),
        "valve[1].u",
        "not allowed",
    );
    assert_problem(
        &with(|md| var_mut(md, "time").variability = Variability::Discrete),
        "time",
        "not allowed",
    );
}

#[test]
fn illegal_initial_values() {
    assert_problem(
        &with(|md| var_mut(md, "supply.p").initial = Some(Initial::Approx)),
        "supply.p",
        "initial=\"approx\"",
    );
    assert_problem(
        &with(|md| var_mut(md, "mass.total").initial = Some(Initial::Exact)),
        "mass.total",
        "initial=\"exact\"",
    );
}

#[test]
fn no_initial_on_inputs_or_independent() {
    assert_problem(
        &with(|md| var_mut(md, "valve[1].u").initial = Some(Initial::Exact)),
        "valve[1].u",
        "must not be given",
    );
    assert_problem(
        &with(|md| var_mut(md, "time").initial = Some(Initial::Exact)),
        "time",
        "must not be given",
    );
}

#[test]
fn start_value_required() {
    assert_problem(
        &with(|md| set_real_start(md, "valve[1].u", None)),
        "valve[1].u",
        "start value is required",
    );
    assert_problem(
        &with(|md| set_real_start(md, "supply.p", None)),
        "supply.p",
        "start value is required",
    );
    assert_problem(
        &with(|md| set_real_start(md, "joint[1].q", None)),
        "joint[1].q",
        "start value is required",
    );
    assert_problem(
        &with(|md| {
            let v = var_mut(md, "joint[1].q_est");
            v.causality = Causality::Local;
            v.variability = Variability::Constant;
            md.model_structure.outputs.retain(|u| u.index != 9);
            md.model_structure.initial_unknowns.retain(|u| u.index != 9);
        }),
        "joint[1].q_est",
        "start value is required",
    );
}

#[test]
fn start_value_forbidden() {
    assert_problem(
        &with(|md| set_real_start(md, "joint[1].q_est", Some(1.0))),
        "joint[1].q_est",
        "initial=\"calculated\"",
    );
    assert_problem(
        &with(|md| set_real_start(md, "time", Some(0.0))),
        "time",
        "independent",
    );
}

#[test]
fn at_most_one_independent_and_it_is_real() {
    assert_problem(
        &with(|md| {
            let mut second = common::var(
                "t2",
                99,
                Causality::Independent,
                Variability::Continuous,
                None,
                common::real(None, None),
            );
            second.name = "t2".to_owned();
            md.model_variables.push(second);
        }),
        "t2",
        "second independent",
    );
    assert_problem(
        &with(|md| {
            let t = var_mut(md, "time");
            t.value = VariableValue::Integer {
                declared_type: None,
                min: None,
                max: None,
                start: None,
            };
            t.value_reference = 50;
        }),
        "time",
        "must be of type Real",
    );
}

#[test]
fn units_must_be_defined() {
    assert_problem(
        &with(|md| md.unit_definitions.retain(|u| u.name != "bar")),
        "supply.p",
        "unit \"bar\"",
    );
    // Via declaredType: joint[1].q gets rad from the Angle type.
    assert_problem(
        &with(|md| md.unit_definitions.retain(|u| u.name != "rad")),
        "joint[1].q",
        "unit \"rad\"",
    );
    assert_problem(
        &with(|md| md.unit_definitions.retain(|u| u.name != "rad")),
        "TypeDefinitions/Angle",
        "unit \"rad\"",
    );
    assert_problem(
        &with(|md| {
            if let VariableValue::Real { display_unit, .. } =
                &mut var_mut(md, "der(joint[1].q)").value
            {
                *display_unit = Some("deg/s".to_owned());
            }
        }),
        "der(joint[1].q)",
        "displayUnit \"deg/s\" is not defined",
    );
    assert_problem(
        &with(|md| {
            if let VariableValue::Real { display_unit, .. } = &mut var_mut(md, "valve[1].u").value {
                *display_unit = Some("deg".to_owned());
            }
        }),
        "valve[1].u",
        "without a unit",
    );
    assert_problem(
        &with(|md| md.unit_definitions.push(md.unit_definitions[0].clone())),
        "UnitDefinitions/rad",
        "twice",
    );
}

#[test]
fn declared_type_must_exist_and_match() {
    assert_problem(
        &with(|md| md.type_definitions.retain(|t| t.name != "Mode")),
        "mode",
        "declaredType \"Mode\" is not defined",
    );
    assert_problem(
        &with(|md| {
            if let VariableValue::Integer { declared_type, .. } =
                &mut var_mut(md, "mass.total").value
            {
                *declared_type = Some("Angle".to_owned());
            }
        }),
        "mass.total",
        "is a Real type",
    );
    assert_problem(
        &with(|md| md.type_definitions[1].name = "mass.total".to_owned()),
        "TypeDefinitions/mass.total",
        "also the name of a variable",
    );
}

#[test]
fn enumeration_start_within_items() {
    assert_problem(
        &with(|md| {
            if let VariableValue::Enumeration { start, .. } = &mut var_mut(md, "mode").value {
                *start = Some(3);
            }
        }),
        "mode",
        "start=3",
    );
    assert_problem(
        &with(|md| {
            if let Some(SimpleType {
                kind: SimpleTypeKind::Enumeration { items },
                ..
            }) = md.type_definitions.last_mut()
            {
                items[1].value = 1;
            }
        }),
        "TypeDefinitions/Mode",
        "value 1 is used twice",
    );
}

#[test]
fn empty_enumeration_is_invalid() {
    let md = with(|md| {
        md.type_definitions.push(SimpleType {
            name: "Empty".to_owned(),
            description: None,
            kind: SimpleTypeKind::Enumeration { items: Vec::new() },
        });
    });
    assert_problem(&md, "TypeDefinitions/Empty", "no items");
    // It still round-trips as an enumeration.
    assert_eq!(ModelDescription::from_xml(&md.to_xml()).as_ref(), Ok(&md));
}

#[test]
fn bounds_and_finite_values() {
    assert_problem(
        &with(|md| set_real_start(md, "joint[1].q", Some(4.0))),
        "joint[1].q",
        "outside [min, max]",
    );
    // mass.total inherits max=100 from its Count type.
    assert_problem(
        &with(|md| {
            if let VariableValue::Integer { start, .. } = &mut var_mut(md, "mass.total").value {
                *start = Some(101);
            }
        }),
        "mass.total",
        "outside",
    );
    assert_problem(
        &with(|md| set_real_start(md, "supply.p", Some(f64::NAN))),
        "supply.p",
        "not finite",
    );
    assert_problem(
        &with(|md| {
            md.default_experiment = Some(DefaultExperiment {
                start_time: Some(1.0),
                stop_time: Some(0.5),
                ..DefaultExperiment::default()
            })
        }),
        "DefaultExperiment",
        "stopTime",
    );
    assert_problem(
        &with(|md| {
            md.default_experiment = Some(DefaultExperiment {
                step_size: Some(0.0),
                ..DefaultExperiment::default()
            })
        }),
        "DefaultExperiment",
        "stepSize",
    );
}

#[test]
fn outputs_must_list_every_output_once() {
    assert_problem(
        &with(|md| {
            md.model_structure.outputs.remove(1);
        }),
        "ModelStructure/Outputs",
        "joint[1].q_est (index 9) is not listed",
    );
    assert_problem(
        &with(|md| md.model_structure.outputs.push(Unknown::new(3))),
        "ModelStructure/Outputs",
        "listed twice",
    );
    assert_problem(
        &with(|md| md.model_structure.outputs.push(Unknown::new(2))),
        "ModelStructure/Outputs",
        "not an output",
    );
}

#[test]
fn initial_unknowns_must_be_the_expected_set_in_order() {
    assert_problem(
        &with(|md| {
            md.model_structure.initial_unknowns.remove(2);
        }),
        "ModelStructure/InitialUnknowns",
        "[4, 9, 10]",
    );
    assert_problem(
        &with(|md| md.model_structure.initial_unknowns.push(Unknown::new(3))),
        "ModelStructure/InitialUnknowns",
        "exactly",
    );
    assert_problem(
        &with(|md| md.model_structure.initial_unknowns.swap(0, 1)),
        "ModelStructure/InitialUnknowns",
        "sorted",
    );
    // Changing a variable changes the expected set: an output made initial="exact" leaves it.
    let md = with(|md| {
        let v = var_mut(md, "joint[1].q_est");
        v.initial = Some(Initial::Exact);
        set_real_start(md, "joint[1].q_est", Some(0.0));
    });
    assert_eq!(md.expected_initial_unknowns(), vec![4, 10]);
    assert_problem(&md, "ModelStructure/InitialUnknowns", "[4, 10]");
}

#[test]
fn dependencies_are_checked() {
    assert_problem(
        &with(|md| md.model_structure.outputs[0].dependencies = Some(vec![11])),
        "ModelStructure/Outputs",
        "dependency 11",
    );
    assert_problem(
        &with(|md| md.model_structure.derivatives[0].index = 0),
        "ModelStructure/Derivatives",
        "index 0",
    );
    assert_problem(
        &with(|md| {
            md.model_structure.outputs[1].dependencies_kind = Some(vec!["fixed".to_owned()])
        }),
        "ModelStructure/Outputs",
        "2 dependencies but 1",
    );
    assert_problem(
        &with(|md| {
            md.model_structure.initial_unknowns[0].dependencies_kind =
                Some(vec!["dependent".to_owned()]);
        }),
        "ModelStructure/InitialUnknowns",
        "without dependencies",
    );
    assert_problem(
        &with(|md| {
            md.model_structure.initial_unknowns[1].dependencies_kind =
                Some(vec!["fixed".to_owned()])
        }),
        "ModelStructure/InitialUnknowns",
        "\"fixed\"",
    );
}

#[test]
fn derivatives_need_the_derivative_attribute() {
    assert_problem(
        &with(|md| {
            md.model_structure.derivatives.push(Unknown::new(2));
        }),
        "ModelStructure/Derivatives",
        "no derivative attribute",
    );
    assert_problem(
        &with(|md| {
            if let VariableValue::Real { derivative, .. } =
                &mut var_mut(md, "der(joint[1].q)").value
            {
                *derivative = Some(42);
            }
        }),
        "der(joint[1].q)",
        "derivative=42",
    );
}

#[test]
fn structured_and_flat_names() {
    assert_problem(
        &with(|md| var_mut(md, "label").name = "my label".to_owned()),
        "my label",
        "structured",
    );
    assert_problem(
        &with(|md| var_mut(md, "label").name = "joint[1]..q".to_owned()),
        "joint[1]..q",
        "structured",
    );
    let flat = with(|md| {
        md.variable_naming_convention = None;
        var_mut(md, "label").name = "my label".to_owned();
    });
    assert_eq!(flat.validate(), Vec::new(), "spaces are fine in flat names");
    assert_problem(
        &with(|md| {
            md.variable_naming_convention = Some("flat".to_owned());
            var_mut(md, "label").name = "a\tb".to_owned();
        }),
        "a\tb",
        "tab",
    );
}

#[test]
fn model_variables_must_not_be_empty() {
    let md = with(|md| {
        md.model_variables.clear();
        md.model_structure = ModelStructure::default();
    });
    assert_problem(&md, "ModelVariables", "at least one");
}

#[test]
fn duplicate_log_categories() {
    assert_problem(
        &with(|md| md.log_categories.push(md.log_categories[0].clone())),
        "LogCategories",
        "twice",
    );
}
