//! The FMI 3.0 reader and its scalar view, on the orchestrator's FMI 3.0 test model and on
//! descriptions it must refuse.

use model_description::fmi3::{Fmi3ModelDescription, Fmi3Type, ScalarView, fmi_version_of};
use model_description::{
    BaseType, Causality, LocatedProblem, ParseError, ParseErrorKind, Variability, VariableValue,
};

const MODEL3: &str = include_str!("../../orchestrator/tests/c_fmu3/modelDescription.xml");

#[test]
fn reads_every_type_and_the_co_simulation_element() {
    let md = Fmi3ModelDescription::from_xml(MODEL3).unwrap();
    assert_eq!(md.instantiation_token, "{hydroarm-test-fmi3-model3}");
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(cs.model_identifier, "model3");
    assert!(cs.can_get_and_set_fmu_state && cs.can_serialize_fmu_state);
    assert!(!cs.has_event_mode);
    let kinds: Vec<Fmi3Type> = md.model_variables.iter().map(|v| v.kind).collect();
    for kind in [
        Fmi3Type::Float64,
        Fmi3Type::Float32,
        Fmi3Type::Int32,
        Fmi3Type::Int64,
        Fmi3Type::UInt8,
        Fmi3Type::Boolean,
        Fmi3Type::String,
        Fmi3Type::Enumeration,
    ] {
        assert!(kinds.contains(&kind), "{kind:?}");
    }
    let (_, n) = md.variable_by_vr(6).unwrap();
    assert_eq!(n.variability, Variability::Discrete);
    let (_, big) = md.variable_by_vr(7).unwrap();
    assert_eq!(
        big.variability,
        Variability::Discrete,
        "FMI 3.0 default for integers"
    );
    let (_, v) = md.variable_by_vr(16).unwrap();
    assert_eq!(v.shape(), Some(vec![2]));
    assert_eq!(md.model_structure.outputs.len(), 8);
    assert_eq!(md.model_structure.outputs[7].dependencies, Some(vec![18]));
    assert_eq!(fmi_version_of(MODEL3).as_deref(), Some("3.0"));
}

#[test]
fn scalar_view_maps_types_flattens_arrays_and_keeps_units() {
    let view = ScalarView::from_xml_checked(MODEL3).unwrap();
    let md = &view.description;
    assert_eq!(md.fmi_version, "3.0");
    assert_eq!(md.guid, "{hydroarm-test-fmi3-model3}");
    let names: Vec<&str> = md.model_variables.iter().map(|v| v.name.as_str()).collect();
    assert!(
        names.contains(&"v[1]") && names.contains(&"v[2]"),
        "{names:?}"
    );
    assert!(names.contains(&"w[1]") && names.contains(&"w[2]"));
    assert!(!names.contains(&"v"));
    let by_name = |name: &str| md.variable_by_name(name).unwrap();
    assert_eq!(by_name("uf").1.value.base_type(), BaseType::Real);
    assert_eq!(by_name("big").1.value.base_type(), BaseType::Integer);
    assert_eq!(by_name("small").1.value.base_type(), BaseType::Integer);
    assert_eq!(by_name("flag").1.value.base_type(), BaseType::Boolean);
    assert_eq!(by_name("label").1.value.base_type(), BaseType::String);
    assert!(matches!(
        &by_name("mode").1.value,
        VariableValue::Enumeration { declared_type, start: Some(1), .. } if declared_type == "Mode"
    ));
    assert!(matches!(
        &by_name("label").1.value,
        VariableValue::String { start: Some(s), .. } if s == "hello"
    ));
    assert!(matches!(
        &by_name("y").1.value,
        VariableValue::Real { unit: Some(u), .. } if u == "m"
    ));
    assert_eq!(by_name("u").1.value.declared_type(), Some("Speed"));
    assert!(md.simple_type("Speed").is_some());
    assert_eq!(md.unit("m/s").unwrap().base_unit.unwrap().s, -1);
    // Scalars keep their value references; array elements get synthetic ones above the largest (19).
    assert_eq!(by_name("y").1.value_reference, 2);
    let (v1_index, v1) = by_name("v[1]");
    let (_, v2) = by_name("v[2]");
    let (_, w1) = by_name("w[1]");
    assert_eq!(
        (v1.value_reference, v2.value_reference, w1.value_reference),
        (20, 21, 22)
    );
    let element = &view.elements[v1_index - 1];
    assert_eq!(element.fmi3_type, Fmi3Type::Float64);
    assert_eq!(
        (element.value_reference, element.element, element.len),
        (16, Some(0), 2)
    );
    assert_eq!(view.elements[by_name("v[2]").0 - 1].element, Some(1));
    assert_eq!(
        view.elements[by_name("small").0 - 1].fmi3_type,
        Fmi3Type::UInt8
    );
    // ModelStructure: the array output becomes one entry per element, depending on both w's.
    let (w1_index, _) = by_name("w[1]");
    let (w2_index, _) = by_name("w[2]");
    let v_entries: Vec<_> = md
        .model_structure
        .outputs
        .iter()
        .filter(|u| md.variable(u.index).unwrap().name.starts_with("v["))
        .collect();
    assert_eq!(v_entries.len(), 2);
    for entry in v_entries {
        assert_eq!(
            entry.dependencies,
            Some(vec![w1_index as u32, w2_index as u32])
        );
    }
    let (y_index, _) = by_name("y");
    let y_entry = md
        .model_structure
        .outputs
        .iter()
        .find(|u| u.index as usize == y_index)
        .unwrap();
    assert_eq!(y_entry.dependencies, Some(vec![]));
    assert_eq!(by_name("time").1.causality, Causality::Independent);
}

fn refused(xml: &str) -> String {
    let error = ScalarView::from_xml_checked(xml).unwrap_err();
    assert!(error.line >= 1);
    error.to_string()
}

fn with_variables(variables: &str) -> String {
    MODEL3.replace(
        "  </ModelVariables>",
        &format!("{variables}\n  </ModelVariables>"),
    )
}

#[test]
fn refuses_clocks_and_missing_co_simulation() {
    let clock = refused(&with_variables(
        r#"    <Clock name="tick" valueReference="40" causality="input" intervalVariability="constant" intervalDecimal="0.1"/>"#,
    ));
    assert!(
        clock.contains("Clock variable `tick`") && clock.contains("clocks are not supported"),
        "{clock}"
    );
    assert!(clock.starts_with("line 52,"), "{clock}");
    let no_cs = refused(&MODEL3.replace("<CoSimulation", "<ModelExchange"));
    assert!(no_cs.contains("no <CoSimulation> element"), "{no_cs}");
    let tool = refused(&MODEL3.replace(
        r#"modelIdentifier="model3""#,
        r#"modelIdentifier="model3" needsExecutionTool="true""#,
    ));
    assert!(tool.contains("needsExecutionTool"), "{tool}");
    let wide = refused(&with_variables(
        r#"    <Int64 name="huge" valueReference="44" causality="parameter" variability="fixed" start="5000000000"/>"#,
    ));
    assert!(
        wide.contains("`huge`") && wide.contains("does not fit"),
        "{wide}"
    );
}

/// What the view leaves out instead of refusing the FMU (the Reference FMU Feedthrough has
/// Binary variables; a String array cannot be set element by element), and arrays sized by a
/// structural parameter or a constant, which take its start value (as the Reference FMU
/// StateSpace's matrices do).
#[test]
fn binaries_and_string_arrays_are_left_out_and_structural_sizes_resolved() {
    let xml = with_variables(
        r#"    <Binary name="blob" valueReference="41" causality="input"><Start value="00ff"/></Binary>
    <String name="labels" valueReference="45" causality="parameter" variability="fixed"><Dimension start="2"/><Start value="a"/><Start value="b"/></String>
    <UInt64 name="rows" valueReference="42" causality="structuralParameter" variability="fixed" start="3"/>
    <UInt64 name="two" valueReference="46" variability="constant" start="2"/>
    <Float64 name="a" valueReference="43" causality="parameter" variability="fixed" start="1.5"><Dimension valueReference="42"/><Dimension valueReference="46"/></Float64>
    <Float64 name="empty" valueReference="47" causality="parameter" variability="fixed" start="0"><Dimension valueReference="48"/></Float64>
    <UInt64 name="zero" valueReference="48" causality="structuralParameter" variability="tunable" start="0"/>"#,
    );
    let view = ScalarView::from_xml_checked(&xml).expect("view");
    let names: Vec<&str> = view
        .description
        .model_variables
        .iter()
        .map(|v| v.name.as_str())
        .collect();
    assert!(
        !names
            .iter()
            .any(|n| n.starts_with("blob") || n.starts_with("labels")),
        "{names:?}"
    );
    let left: Vec<(&str, &str)> = view
        .left_out
        .iter()
        .map(|l| {
            (
                view.model.model_variables[l.variable].name.as_str(),
                l.reason,
            )
        })
        .collect();
    assert_eq!(left.len(), 2, "{left:?}");
    assert_eq!(left[0].0, "blob");
    assert!(left[0].1.contains("Binary"), "{left:?}");
    assert_eq!(left[1].0, "labels");
    assert!(left[1].1.contains("String array"), "{left:?}");
    assert_eq!(
        view.left_out_named("blob").map(|(v, _)| v.value_reference),
        Some(41)
    );
    assert!(view.left_out_named("a").is_none());
    // `a` is 3 x 2, each element the scalar start 1.5; `empty` has no elements.
    let elements: Vec<&str> = names
        .iter()
        .copied()
        .filter(|n| n.starts_with("a["))
        .collect();
    assert_eq!(
        elements,
        ["a[1,1]", "a[1,2]", "a[2,1]", "a[2,2]", "a[3,1]", "a[3,2]"]
    );
    assert!(!names.iter().any(|n| n.starts_with("empty")), "{names:?}");
    let a = view
        .model
        .model_variables
        .iter()
        .position(|v| v.name == "a")
        .unwrap();
    assert_eq!(view.shapes[a], vec![3, 2]);
    // The structural parameter itself stays in the view, as a parameter.
    assert!(names.contains(&"rows"), "{names:?}");

    // A size that no UInt64 constant or structural parameter with a start value gives.
    for (sizing, expected) in [
        (
            r#"<UInt64 name="s" valueReference="42" causality="parameter" variability="fixed" start="3"/>"#,
            "neither a structural parameter nor a constant",
        ),
        (
            r#"<Float64 name="s" valueReference="42" causality="structuralParameter" variability="fixed" start="3"/>"#,
            "a Float64 scalar",
        ),
        (
            r#"<UInt64 name="s" valueReference="42" causality="structuralParameter" variability="fixed"/>"#,
            "no start value",
        ),
        (
            r#"<Int64 name="s" valueReference="42" causality="structuralParameter" variability="fixed" start="-1"/>"#,
            "start value -1 is negative",
        ),
        (
            r#"<UInt64 name="s" valueReference="49" causality="structuralParameter" variability="fixed" start="3"/>"#,
            "which no variable has",
        ),
    ] {
        let error = refused(&with_variables(&format!(
            "    {sizing}\n    <Float64 name=\"a\" valueReference=\"43\" causality=\"parameter\" variability=\"fixed\" start=\"1\"><Dimension valueReference=\"42\"/></Float64>"
        )));
        assert!(
            error.contains(expected) && error.contains("line "),
            "{sizing}: {error}"
        );
    }
}

/// FMI 3.0 lets an input say initial="exact" (the Reference FMU Feedthrough does); the FMI 2.0
/// checks of the view refused that as an FMI 2.0 rule.
#[test]
fn an_input_with_initial_exact_is_fmi3_and_accepted() {
    let xml = with_variables(
        r#"    <Float64 name="u2" valueReference="41" causality="input" start="0" initial="exact"/>"#,
    );
    let view = ScalarView::from_xml_checked(&xml).expect("view");
    let u2 = view
        .description
        .model_variables
        .iter()
        .find(|v| v.name == "u2")
        .expect("u2");
    assert_eq!(u2.initial, None);
    assert_eq!(u2.causality, Causality::Input);
}

#[test]
fn fmi2_checks_run_on_the_view_with_fmi3_positions() {
    // An input without a start value breaks a rule FMI 2.0 and 3.0 share.
    let xml = MODEL3.replace(
        r#"<Float64 name="u" valueReference="1" causality="input" declaredType="Speed" start="0"/>"#,
        r#"<Float64 name="u" valueReference="1" causality="input" declaredType="Speed"/>"#,
    );
    let error = ScalarView::from_xml_checked(&xml).unwrap_err();
    assert!(matches!(error.kind, ParseErrorKind::Invalid(_)), "{error}");
    assert_eq!(error.line, 27, "{error}");
    assert!(error.to_string().contains("u"), "{error}");
}

/// A `stepSize` that is not positive is left out of the view (and of the model as read by the
/// checked reader), as by the FMI 2.0 reader, instead of refusing the FMU.
#[test]
fn a_non_positive_step_size_is_treated_as_absent() {
    for step in ["0", "-1"] {
        let xml = MODEL3.replace(r#"stepSize="0.1""#, &format!("stepSize=\"{step}\""));
        let view = ScalarView::from_xml_checked(&xml).unwrap_or_else(|e| panic!("{step}: {e}"));
        let d = view.description.default_experiment.unwrap();
        assert_eq!(
            (d.start_time, d.stop_time, d.step_size),
            (Some(0.0), Some(1.0), None)
        );
        assert_eq!(view.model.default_experiment.unwrap().step_size, None);
    }
    let view = ScalarView::from_xml_checked(MODEL3).unwrap();
    assert_eq!(
        view.description.default_experiment.unwrap().step_size,
        Some(0.1)
    );
}

/// Value references are unique per variable in FMI 3.0 (no aliases): a second scalar or array on
/// one is refused at load with its line and column and the other variable named. Two scalars on
/// one got past `info` and failed `run` without a position; two arrays were accepted silently.
#[test]
fn shared_value_references_are_refused_at_load() {
    let invalid = |xml: &str| -> (ParseError, Vec<LocatedProblem>) {
        let error = ScalarView::from_xml_checked(xml).unwrap_err();
        match &error.kind {
            ParseErrorKind::Invalid(problems) => {
                let problems = problems.clone();
                (error, problems)
            }
            other => panic!("refused for another reason: {other}"),
        }
    };
    // A scalar on the reference of the scalar `y` (line 28).
    let (error, problems) = invalid(&with_variables(
        r#"    <Float64 name="q" valueReference="2" causality="local"/>"#,
    ));
    assert_eq!(problems.len(), 1, "{problems:#?}");
    assert_eq!((error.line, error.column), (52, 5), "{error}");
    let text = error.to_string();
    assert!(
        text.starts_with(
            "line 52, column 5: q: valueReference 2 is also that of `y` (line 28, column 5)"
        ) && text.contains("FMI 3.0 §2.4.7"),
        "{text}"
    );
    // An array on the reference of the array `v` (line 44), and a scalar on that of the array
    // `w` (line 48).
    let (error, problems) = invalid(&with_variables(
        r#"    <Float64 name="v2" valueReference="16" causality="local"><Dimension start="2"/></Float64>
    <Int32 name="i" valueReference="18" causality="local"/>"#,
    ));
    let found: Vec<(usize, &str)> = problems
        .iter()
        .map(|p| (p.line, p.problem.location.as_str()))
        .collect();
    assert_eq!(found, vec![(52, "v2"), (53, "i")], "{problems:#?}");
    assert!(
        problems[0]
            .problem
            .message
            .contains("`v` (line 44, column 5)")
            && problems[1]
                .problem
                .message
                .contains("`w` (line 48, column 5)"),
        "{problems:#?}"
    );
    assert_eq!(error.line, 52);

    // Many variables on one reference: linear, and the message lists a bounded number.
    let many: String = (0..20_000)
        .map(|i| format!("<Float64 name=\"x{i}\" valueReference=\"7\"/>\n"))
        .collect();
    let xml = format!(
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"m\" instantiationToken=\"t\"><CoSimulation modelIdentifier=\"m\"/><ModelVariables>\n{many}</ModelVariables></fmiModelDescription>"
    );
    let started = std::time::Instant::now();
    let (error, problems) = invalid(&xml);
    assert_eq!(problems.len(), 19_999);
    assert!(error.to_string().contains("and 19989 more"), "{error}");
    assert!(started.elapsed() < std::time::Duration::from_secs(20));
}

/// An `EnumerationType` item whose value does not fit the 32-bit Integer of the view is refused
/// at load with its line, column, value and the range; it used to be dropped silently (missing
/// from `info`, and not a name `--param` takes).
#[test]
fn enumeration_items_beyond_i32_are_refused() {
    for value in ["-3000000000", "2147483648", "9223372036854775807"] {
        let xml = MODEL3.replace(
            r#"<Item name="fast" value="2"/>"#,
            &format!(r#"<Item name="fast" value="{value}"/>"#),
        );
        let error = ScalarView::from_xml_checked(&xml).unwrap_err();
        assert!(
            matches!(error.kind, ParseErrorKind::Unsupported(_)),
            "{error}"
        );
        assert_eq!((error.line, error.column), (21, 7), "{error}");
        let text = error.to_string();
        assert!(
            text.contains(&format!(
                "EnumerationType `Mode`: item `fast` has the value {value}"
            )) && text.contains("-2147483648 to 2147483647"),
            "{text}"
        );
    }
    // The ends of the range are kept, every item with its value.
    let xml = MODEL3
        .replace(
            r#"<Item name="slow" value="1"/>"#,
            r#"<Item name="slow" value="-2147483648"/>"#,
        )
        .replace(
            r#"<Item name="fast" value="2"/>"#,
            r#"<Item name="fast" value="2147483647"/>"#,
        )
        .replace(
            r#"declaredType="Mode" causality="parameter" variability="fixed" start="1""#,
            r#"declaredType="Mode" causality="parameter" variability="fixed" start="2147483647""#,
        );
    let view = ScalarView::from_xml_checked(&xml).unwrap_or_else(|e| panic!("{e}"));
    let Some(model_description::SimpleTypeKind::Enumeration { items }) =
        view.description.simple_type("Mode").map(|t| &t.kind)
    else {
        panic!("no Mode");
    };
    let values: Vec<(&str, i32)> = items.iter().map(|i| (i.name.as_str(), i.value)).collect();
    assert_eq!(values, vec![("slow", i32::MIN), ("fast", i32::MAX)]);
}

#[test]
fn garbled_or_hostile_xml_is_an_error_with_a_line_never_a_panic() {
    let cases = [
        String::new(),
        "<fmiModelDescription fmiVersion=\"3.0\"".to_owned(),
        MODEL3.replace("</ModelVariables>", "</ModelVariablez>"),
        MODEL3.replace(r#"start="0 0""#, r#"start="0 zero""#),
        MODEL3.replace(r#"<Dimension start="2"/>"#, r#"<Dimension start="-2"/>"#),
        MODEL3.replace(r#"<Dimension start="2"/>"#, r#"<Dimension start="99999999999999999999"/>"#),
        MODEL3.replace(r#"<Dimension start="2"/>"#, r#"<Dimension start="0"/>"#),
        MODEL3.replace(r#"start="0 0""#, r#"start="0 0 0""#),
        MODEL3.replace(r#"valueReference="9" causality="input" start="0""#, r#"valueReference="9" causality="input" start="300""#),
        MODEL3.replace("<Int32 ", "<Int33 "),
        MODEL3.replace(r#"instantiationToken="{hydroarm-test-fmi3-model3}""#, ""),
        format!("{}<x>", &MODEL3[..MODEL3.len() / 2]),
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"m\" instantiationToken=\"t\"><CoSimulation modelIdentifier=\"m\"/><ModelVariables><Float64 name=\"a\" valueReference=\"0\"><Dimension start=\"1048577\"/></Float64></ModelVariables></fmiModelDescription>".to_owned(),
    ];
    for (i, xml) in cases.iter().enumerate() {
        match ScalarView::from_xml_checked(xml) {
            Err(error) => assert!(error.line >= 1, "case {i}: {error}"),
            Ok(view) => {
                // A zero-size array is legal and simply has no scalars.
                assert_eq!(i, 6, "case {i} was accepted");
                assert!(view.description.variable_by_name("v[1]").is_none());
            }
        }
    }
}

/// Three arrays each at the per-array limit are refused together, before they are expanded (ten
/// of them once took 20 s and more than 6 GB to read from a 354 KB file).
#[test]
fn arrays_are_limited_in_total_too() {
    let arrays: String = (0..3)
        .map(|i| {
            format!(
                "<Float64 name=\"a{i}\" valueReference=\"{i}\"><Dimension start=\"1048576\"/></Float64>"
            )
        })
        .collect();
    let xml = format!(
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"m\" instantiationToken=\"t\"><CoSimulation modelIdentifier=\"m\"/><ModelVariables>{arrays}</ModelVariables></fmiModelDescription>"
    );
    let started = std::time::Instant::now();
    let error = ScalarView::from_xml_checked(&xml).unwrap_err();
    assert!(error.to_string().contains("together"), "{error}");
    assert!(error.to_string().contains("a2"), "{error}");
    assert!(started.elapsed() < std::time::Duration::from_secs(30));
}

#[test]
fn the_version_is_sniffed_from_the_root_start_tag_only() {
    assert_eq!(fmi_version_of(""), None);
    assert_eq!(fmi_version_of("<<<"), None);
    assert_eq!(fmi_version_of("<fmiModelDescription/>"), None);
    assert_eq!(
        fmi_version_of(
            "<?xml version=\"1.0\"?><!-- c --><fmiModelDescription fmiVersion=\" 2.0 \">"
        )
        .as_deref(),
        Some("2.0"),
        "the rest of the file is not needed"
    );
    assert_eq!(fmi_version_of(MODEL3).as_deref(), Some("3.0"));
}

/// Our two FMUs' descriptions written as FMI 3.0 (`to_fmi3_xml`, the committed
/// `modelDescription/generated/fmi3/`) and read back by the FMI 3.0 reader: the scalar view is the
/// FMI 2.0 description again, except the version, the value references (positions) and the model
/// structure's numbering. So writer and reader agree, and nothing of the interface is lost.
#[test]
fn our_fmi3_descriptions_read_back_as_their_fmi2_descriptions() {
    for name in ["HydraulicRobot", "AdaptiveController"] {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/generated");
        let fmi2 = std::fs::read_to_string(format!("{dir}/{name}.xml")).unwrap();
        let committed3 = std::fs::read_to_string(format!("{dir}/fmi3/{name}.xml")).unwrap();
        let md2 = model_description::ModelDescription::from_xml_checked(&fmi2).unwrap();
        let written = md2.to_fmi3_xml();
        assert_eq!(
            written, committed3,
            "{name}: the committed FMI 3.0 XML is stale"
        );
        let view = ScalarView::from_xml_checked(&written).unwrap_or_else(|e| panic!("{name}: {e}"));
        let md3 = &view.description;
        assert_eq!(md3.fmi_version, "3.0");
        assert_eq!(md3.guid, md2.guid);
        assert_eq!(md3.model_variables.len(), md2.model_variables.len());
        for (position, (v2, v3)) in md2
            .model_variables
            .iter()
            .zip(&md3.model_variables)
            .enumerate()
        {
            assert_eq!(v3.value_reference, position as u32, "{name}: {}", v2.name);
            let mut same = v3.clone();
            same.value_reference = v2.value_reference;
            assert_eq!(&same, v2, "{name}: {}", v2.name);
            assert!(view.elements[position].element.is_none());
        }
        assert_eq!(md3.unit_definitions, md2.unit_definitions, "{name}");
        assert_eq!(md3.type_definitions, md2.type_definitions, "{name}");
        assert_eq!(md3.default_experiment, md2.default_experiment, "{name}");
        let names = |md: &model_description::ModelDescription,
                     us: &[model_description::Unknown]| {
            us.iter()
                .map(|u| {
                    let deps = u.dependencies.as_ref().map(|d| {
                        d.iter()
                            .map(|i| md.model_variables[*i as usize - 1].name.clone())
                            .collect::<Vec<_>>()
                    });
                    (md.model_variables[u.index as usize - 1].name.clone(), deps)
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(
            names(md3, &md3.model_structure.outputs),
            names(&md2, &md2.model_structure.outputs),
            "{name}"
        );
        assert_eq!(
            names(md3, &md3.model_structure.initial_unknowns),
            names(&md2, &md2.model_structure.initial_unknowns),
            "{name}"
        );
    }
}

/// A scalar has one start value; more are refused at the element, at the first value beyond
/// the count, before the rest are even read (75 million of them once made a 4 GB vector).
#[test]
fn a_scalar_start_with_more_than_one_value_is_refused() {
    for (from, to) in [
        (
            r#"valueReference="3" causality="parameter" variability="fixed" start="1""#,
            r#"valueReference="3" causality="parameter" variability="fixed" start="7 3""#,
        ),
        (
            r#"valueReference="11" causality="input" start="false""#,
            r#"valueReference="11" causality="input" start="true false 1""#,
        ),
    ] {
        assert_eq!(MODEL3.matches(from).count(), 1, "{from}");
        let xml = MODEL3.replace(from, to);
        let error = Fmi3ModelDescription::from_xml(&xml).unwrap_err();
        let line = MODEL3[..MODEL3.find(from).unwrap()].lines().count();
        assert_eq!((error.line, error.column), (line, 5), "{error}");
        assert!(error.to_string().contains("is a scalar"), "{error}");
    }
    // Too many for an array is refused the same way, the rest unread: the last value is no
    // Float64 at all.
    let xml = MODEL3.replace(r#"start="0 0""#, r#"start="0 0 0 x""#);
    let error = Fmi3ModelDescription::from_xml(&xml).unwrap_err();
    assert!(
        error.to_string().contains(
            "<Float64> `w` gives more than 2 start values, where it takes 2 start values, one per element of `w`"
        ),
        "{error}"
    );
    assert!(!error.to_string().contains("is not a valid"), "{error}");
    // Two <Start> children on a scalar String.
    let xml = MODEL3.replace(
        r#"<Start value="hello"/>"#,
        r#"<Start value="hello"/><Start value="again"/>"#,
    );
    let error = Fmi3ModelDescription::from_xml(&xml).unwrap_err();
    assert!(error.to_string().contains("`label` is a scalar"), "{error}");
    // Millions of values stop at the second.
    let many = "1 ".repeat(5_000_000);
    let xml = MODEL3.replace(
        r#"valueReference="3" causality="parameter" variability="fixed" start="1""#,
        &format!(r#"valueReference="3" causality="parameter" variability="fixed" start="{many}""#),
    );
    let started = std::time::Instant::now();
    let error = Fmi3ModelDescription::from_xml(&xml).unwrap_err();
    assert!(error.to_string().contains("is a scalar"), "{error}");
    assert!(started.elapsed() < std::time::Duration::from_secs(5));
}

/// A finite Float32 value beyond the f32 range is refused like an Int8 of 300; the infinities,
/// NaN and f32::MAX itself are values of the type.
#[test]
fn float32_values_beyond_its_range_are_refused() {
    let from = r#"<Float32 name="uf" valueReference="4" causality="input" start="0"/>"#;
    assert_eq!(MODEL3.matches(from).count(), 1);
    let line = MODEL3[..MODEL3.find(from).unwrap()].lines().count();
    for start in ["1e300", "3.5e38", "-3.5e38", "1 2"] {
        let xml = MODEL3.replace(
            from,
            &from.replace(r#"start="0""#, &format!(r#"start="{start}""#)),
        );
        let error = Fmi3ModelDescription::from_xml(&xml).unwrap_err();
        assert_eq!((error.line, error.column), (line, 5), "{start}: {error}");
    }
    for attribute in ["min", "max"] {
        let xml = MODEL3.replace(
            from,
            &from.replace("/>", &format!(r#" {attribute}="1e39"/>"#)),
        );
        let error = Fmi3ModelDescription::from_xml(&xml).unwrap_err();
        assert!(
            error.to_string().contains("xs:float"),
            "{attribute}: {error}"
        );
    }
    for start in [
        "3.4028235e38",
        "-3.4028235e38",
        "INF",
        "-INF",
        "NaN",
        "1e-50",
    ] {
        let xml = MODEL3.replace(
            from,
            &from.replace(r#"start="0""#, &format!(r#"start="{start}""#)),
        );
        Fmi3ModelDescription::from_xml(&xml).unwrap_or_else(|e| panic!("{start}: {e}"));
    }
    // A Float64 holds what a Float32 does not.
    let k = r#"valueReference="3" causality="parameter" variability="fixed" start="1""#;
    Fmi3ModelDescription::from_xml(
        &MODEL3.replace(k, &k.replace(r#"start="1""#, r#"start="1e300""#)),
    )
    .unwrap();
}

/// What the schema allows once, or one way, is refused when given twice or both ways, with the
/// position of the surplus element: a reader taking the first would silently ignore the rest.
#[test]
fn schema_breaches_are_refused_where_they_are() {
    let twice = refused(&MODEL3.replace(
        "  <ModelStructure>",
        "  <ModelVariables/>\n  <ModelStructure>",
    ));
    assert!(
        twice.contains("<ModelVariables> is given a second time") && twice.starts_with("line 53,"),
        "{twice}"
    );
    let both = refused(&with_variables(
        r#"    <UInt64 name="size" valueReference="42" causality="structuralParameter" variability="fixed" start="3"/>
    <Float64 name="a" valueReference="43" causality="output"><Dimension start="3" valueReference="42"/></Float64>"#,
    ));
    assert!(
        both.contains("both start=\"3\" and valueReference=\"42\"") && both.starts_with("line 53,"),
        "{both}"
    );
    let output = refused(&MODEL3.replace(
        r#"<Output valueReference="2" dependencies=""/>"#,
        r#"<Output valueReference="999" dependencies=""/>"#,
    ));
    assert!(
        output.contains("valueReference names value reference 999, which no variable has")
            && output.starts_with("line 54,"),
        "{output}"
    );
    let dependency = refused(&MODEL3.replace(
        r#"<Output valueReference="5" dependencies="4"/>"#,
        r#"<Output valueReference="5" dependencies="4 777"/>"#,
    ));
    assert!(
        dependency.contains("dependencies names value reference 777")
            && dependency.starts_with("line 55,"),
        "{dependency}"
    );
    let trailing = refused(&format!("{MODEL3}garbage\n"));
    assert!(
        trailing.contains("text after the root element"),
        "{trailing}"
    );
    let leading = refused(&MODEL3.replacen("<fmiModelDescription", "x <fmiModelDescription", 1));
    assert!(
        leading.contains("text before the root element"),
        "{leading}"
    );
    // Whitespace and comments around the root are fine.
    ScalarView::from_xml_checked(&format!("{MODEL3}\n<!-- end -->\n  \n"))
        .unwrap_or_else(|e| panic!("{e}"));
}

/// A problem of an FMI 3.0 file found by the FMI 2.0 rules says so in its citation; an FMI 3.0
/// String with a start attribute (Dymola 2023x writes one; FMI 3.0 gives `<Start>` children) is
/// refused saying just that, not that the start value is missing; and a pre-release version is
/// named as unsupported without calling the reader FMI 2.0 only.
#[test]
fn fmi3_messages_say_what_is_wrong_in_fmi3_terms() {
    let missing_start = refused(&with_variables(
        r#"    <Float64 name="p" valueReference="41" causality="parameter" variability="fixed"/>"#,
    ));
    assert!(
        missing_start.contains("a start value is required")
            && missing_start.contains("FMI 2.0 §2.2.7, a rule FMI 3.0 shares"),
        "{missing_start}"
    );
    let string_start = ScalarView::from_xml_checked(&with_variables(
        r#"    <String name="p_string" valueReference="41" causality="parameter" variability="fixed" start="Hello World!"/>"#,
    ))
    .unwrap_err();
    assert!(
        matches!(string_start.kind, ParseErrorKind::Schema(_)),
        "{string_start:?}"
    );
    let text = string_start.to_string();
    assert!(
        text.contains("`p_string` has a start attribute")
            && text.contains("<Start value=\"...\"/> children (FMI 3.0 §2.4.7.5)")
            && text.starts_with("line "),
        "{text}"
    );
    // Where no start value is needed (a local here) the stray attribute is ignored, as before.
    ScalarView::from_xml_checked(&with_variables(
        r#"    <String name="note" valueReference="41" causality="local" variability="discrete" start="ignored"/>"#,
    ))
    .expect("a stray start attribute on a local String");
    let beta = ScalarView::from_xml_checked(&MODEL3.replacen(
        r#"fmiVersion="3.0""#,
        r#"fmiVersion="3.0-beta.3""#,
        1,
    ))
    .unwrap_err()
    .to_string();
    assert!(
        beta.contains("fmiVersion '3.0-beta.3' is not supported")
            && !beta.contains("FMI 2.0 importer"),
        "{beta}"
    );
}

/// FMI 3.0's `inverse` attribute of a display unit is read (a master must not take such a unit
/// as a linear one).
#[test]
fn an_inverse_display_unit_is_read_as_such() {
    let xml = MODEL3.replace(
        r#"<Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>"#,
        r#"<Unit name="m/s"><BaseUnit m="1" s="-1"/><DisplayUnit name="s/km" factor="1000" inverse="true"/><DisplayUnit name="km/h" factor="3.6"/></Unit>"#,
    );
    assert_ne!(xml, MODEL3);
    let view = ScalarView::from_xml_checked(&xml).expect("view");
    let unit = view
        .description
        .unit_definitions
        .iter()
        .find(|u| u.name == "m/s")
        .expect("m/s");
    let flags: Vec<(&str, bool)> = unit
        .display_units
        .iter()
        .map(|d| (d.name.as_str(), d.inverse))
        .collect();
    assert_eq!(flags, [("s/km", true), ("km/h", false)]);
}
