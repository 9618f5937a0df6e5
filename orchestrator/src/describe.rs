//! The text of `orchestrator info`: an FMU's model information, capabilities and variables, or
//! a system's experiment, components, connections and parameters. The CLI prints it; the Python
//! package returns it.

use std::path::Path;

use model_description::fmi3::ScalarView;
use model_description::{ModelDescription, VariableValue};

use crate::error::{BuildError, FmuError};
use crate::fmu::{read_model_description, read_model_for_info};
use crate::spec::SystemSpec;

/// A Real as the orchestrator writes numbers: the shortest digits that read back to it, in
/// exponent form outside 1e-5..1e16 (`1e308`, not 309 digits).
fn real(x: f64) -> String {
    crate::error::Num(x).to_string()
}

fn value_text(value: &crate::Value) -> String {
    match value {
        crate::Value::Real(x) => real(*x),
        crate::Value::Integer(i) => i.to_string(),
        crate::Value::Boolean(b) => b.to_string(),
        crate::Value::String(s) => format!("{s:?}"),
    }
}

/// `info` of a system: experiment, components (with their FMU's model name and GUID),
/// connections and parameters (the components' model descriptions are read, not their
/// binaries).
pub fn describe_system(spec: &SystemSpec) -> Result<String, BuildError> {
    use std::fmt::Write;
    let mut out = String::new();
    let number = |v: Option<f64>| v.map_or_else(|| "-".to_owned(), real);
    let _ = writeln!(out, "System Info\n");
    let _ = writeln!(out, "  Name               {}", spec.name);
    let _ = writeln!(out, "  Components         {}", spec.components.len());
    let _ = writeln!(out, "  Connections        {}", spec.connections.len());
    let _ = writeln!(out, "\nExperiment\n");
    let _ = writeln!(
        out,
        "  Start Time         {}",
        number(spec.experiment.start_time)
    );
    let _ = writeln!(
        out,
        "  Stop Time          {}",
        number(spec.experiment.stop_time)
    );
    let _ = writeln!(
        out,
        "  Step Size          {}",
        number(spec.experiment.step_size)
    );
    let _ = writeln!(
        out,
        "  Master Algorithm   {}",
        spec.experiment
            .algorithm
            .map_or("- (jacobi unless --algorithm)", |a| a.name())
    );
    if let Some(coupling) = &spec.coupling {
        let mut text = format!("extrapolation {}", coupling.extrapolation.name());
        if let Some(control) = coupling.step_control {
            let _ = write!(
                text,
                ", step tolerance {:e}, max step {} s{}",
                control.tolerance,
                control.max_step,
                if control.rollback {
                    ""
                } else {
                    ", no rollback"
                }
            );
        }
        if coupling.loops.is_some() {
            text.push_str(", algebraic loops solved");
        }
        for bond in &coupling.bonds {
            let _ = write!(text, ", bond {} x {}", bond.effort, bond.flow);
        }
        let _ = writeln!(out, "  Coupling           {text}");
    }
    let _ = writeln!(out, "\nComponents ({})\n", spec.components.len());
    let _ = writeln!(
        out,
        "{:<20} {:<28} {:<22} {:<10} GUID",
        "Name", "FMU", "Model Name", "Decimation"
    );
    // Read once per FMU file: components often share one.
    let mut descriptions: std::collections::HashMap<&Path, ModelDescription> =
        std::collections::HashMap::new();
    for component in &spec.components {
        let md = match descriptions.entry(component.source.as_path()) {
            std::collections::hash_map::Entry::Occupied(known) => known.into_mut(),
            std::collections::hash_map::Entry::Vacant(new) => {
                new.insert(read_model_description(&component.source).map_err(|source| {
                    BuildError::Fmu {
                        component: component.name.clone(),
                        origin: Some(component.origin.clone()),
                        source,
                    }
                })?)
            }
        };
        let file = component
            .source
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
        let _ = writeln!(
            out,
            "{:<20} {:<28} {:<22} {:<10} {}",
            component.name, file, md.model_name, component.decimation, md.guid
        );
    }
    let _ = writeln!(out, "\nConnections ({})\n", spec.connections.len());
    for connection in &spec.connections {
        let _ = writeln!(
            out,
            "  {}.{} -> {}.{}",
            connection.from.0, connection.from.1, connection.to.0, connection.to.1
        );
    }
    let count: usize = spec.components.iter().map(|c| c.parameters.len()).sum();
    let _ = writeln!(out, "\nParameters ({count})\n");
    for component in &spec.components {
        for parameter in &component.parameters {
            let unit = parameter
                .unit
                .as_ref()
                .map_or(String::new(), |u| format!(" {}", u.name));
            let _ = writeln!(
                out,
                "  {}.{} = {}{unit}    ({})",
                component.name,
                parameter.variable,
                value_text(&parameter.value),
                parameter.origin
            );
        }
    }
    Ok(out)
}

fn yes_no(flag: bool) -> &'static str {
    if flag { "yes" } else { "no" }
}

/// `info` of the FMU file at `path`, FMI 2.0 or 3.0 (its binary is not loaded).
pub fn describe_fmu_file(path: &Path) -> Result<String, FmuError> {
    use std::fmt::Write;
    let crate::fmu::ForInfo {
        extracted,
        description: md,
        view,
        refusal,
        warnings,
    } = read_model_for_info(path)?;
    let mut text = describe_fmu_view(&md, view.as_ref(), &extracted.platforms());
    if !warnings.is_empty() {
        let _ = writeln!(text, "\nWarnings ({})\n", warnings.len());
        for warning in &warnings {
            let _ = writeln!(text, "  {}", warning_text(warning));
        }
    }
    if let Some(reason) = refusal {
        let _ = writeln!(text, "\nNot runnable by this master\n\n  {reason}");
    }
    Ok(text)
}

/// A warning of a model description as `info` lists it and a run prints it:
/// `modelDescription.xml line 12, column 3: <element>: message (FMI 2.0 §x)`.
pub fn warning_text(warning: &model_description::LocatedProblem) -> String {
    format!(
        "modelDescription.xml line {}, column {}: {}",
        warning.line, warning.column, warning.problem
    )
}

/// `info` of an FMU: `platforms` are the directories under its `binaries/`.
pub fn describe_fmu(md: &ModelDescription, platforms: &[String]) -> String {
    describe_fmu_view(md, None, platforms)
}

/// `info` of an FMU; for FMI 3.0, `view` is the scalar view `md` came from: the text then also
/// shows the FMI 3.0 capabilities, each variable's FMI 3.0 type (`Real (Float32)`,
/// `Integer (UInt8)`, `Real (Float64[2,3])` for an array element) and the arrays with the
/// value references of their elements.
pub fn describe_fmu_view(
    md: &ModelDescription,
    view: Option<&ScalarView>,
    platforms: &[String],
) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let opt = |value: &Option<String>| value.clone().unwrap_or_else(|| "-".to_owned());
    let _ = writeln!(out, "Model Info\n");
    let _ = writeln!(out, "  FMI Version        {}", md.fmi_version);
    let _ = writeln!(out, "  Model Name         {}", md.model_name);
    let _ = writeln!(out, "  Description        {}", opt(&md.description));
    let _ = writeln!(out, "  GUID               {}", md.guid);
    let _ = writeln!(out, "  Generation Tool    {}", opt(&md.generation_tool));
    let _ = writeln!(
        out,
        "  Generation Date    {}",
        opt(&md.generation_date_and_time)
    );
    let _ = writeln!(out, "  Platforms          {}", platforms.join(", "));
    let mut types = Vec::new();
    if md.model_exchange.is_some() {
        types.push("ModelExchange");
    }
    if md.co_simulation.is_some() {
        types.push("CoSimulation");
    }
    let _ = writeln!(out, "  FMI Types          {}", types.join(", "));
    if let Some(cs) = &md.co_simulation {
        let _ = writeln!(out, "\nCo-Simulation Capabilities\n");
        let _ = writeln!(
            out,
            "  Model Identifier                 {}",
            cs.model_identifier
        );
        let capabilities = [
            (
                "Variable Communication Step",
                yes_no(cs.can_handle_variable_communication_step_size),
            ),
            ("Interpolate Inputs", yes_no(cs.can_interpolate_inputs)),
            (
                "Max Output Derivative Order",
                &cs.max_output_derivative_order.to_string(),
            ),
            ("Get/Set FMU State", yes_no(cs.can_get_and_set_fmu_state)),
            ("Serialize FMU State", yes_no(cs.can_serialize_fmu_state)),
            (
                "Directional Derivatives",
                yes_no(cs.provides_directional_derivative),
            ),
            (
                "Only One Instance per Process",
                yes_no(cs.can_be_instantiated_only_once_per_process),
            ),
            ("Needs Execution Tool", yes_no(cs.needs_execution_tool)),
        ];
        for (label, value) in capabilities {
            let _ = writeln!(out, "  {label:<33}{value}");
        }
        if let Some(cs) = view.and_then(|v| v.model.co_simulation.as_ref()) {
            let fixed = cs
                .fixed_internal_step_size
                .map_or_else(|| "-".to_owned(), real);
            let fmi3_capabilities = [
                ("Event Mode", yes_no(cs.has_event_mode)),
                (
                    "Intermediate Update",
                    yes_no(cs.provides_intermediate_update),
                ),
                (
                    "Might Return Early",
                    yes_no(cs.might_return_early_from_do_step),
                ),
                ("Fixed Internal Step Size", fixed.as_str()),
            ];
            for (label, value) in fmi3_capabilities {
                let _ = writeln!(out, "  {label:<33}{value}");
            }
            let _ = writeln!(
                out,
                "  (FMI 3.0: instantiated without event mode, early return or intermediate updates)"
            );
        }
    }
    if let Some(de) = &md.default_experiment {
        let number = |v: Option<f64>| v.map_or_else(|| "-".to_owned(), real);
        let _ = writeln!(out, "\nDefault Experiment\n");
        let _ = writeln!(out, "  Start Time         {}", number(de.start_time));
        let _ = writeln!(out, "  Stop Time          {}", number(de.stop_time));
        let _ = writeln!(out, "  Tolerance          {}", number(de.tolerance));
        let _ = writeln!(out, "  Step Size          {}", number(de.step_size));
    }
    let items = |declared: &str| -> Option<&Vec<model_description::EnumItem>> {
        match &md.simple_type(declared)?.kind {
            model_description::SimpleTypeKind::Enumeration { items } => Some(items),
            _ => None,
        }
    };
    let item_name = |declared: &str, value: i32| -> String {
        items(declared)
            .and_then(|items| items.iter().find(|item| item.value == value))
            .map_or_else(
                || value.to_string(),
                |item| format!("{value} ({})", item.name),
            )
    };
    let enumerations: Vec<_> = md
        .type_definitions
        .iter()
        .filter_map(|t| match &t.kind {
            model_description::SimpleTypeKind::Enumeration { items } => Some((&t.name, items)),
            _ => None,
        })
        .collect();
    if !enumerations.is_empty() {
        let _ = writeln!(out, "\nEnumeration Types\n");
        for (name, items) in enumerations {
            let listed: Vec<String> = items
                .iter()
                .map(|item| format!("{} = {}", item.name, item.value))
                .collect();
            let _ = writeln!(out, "  {name:<18} {}", listed.join(", "));
        }
    }
    let _ = writeln!(out, "\nVariables ({})\n", md.model_variables.len());
    let _ = writeln!(
        out,
        "{:<30} {:>6} {:<20} {:<18} {:<11} {:<12} {:<10} {:<10} {:<10} Description",
        "Name", "VR", "Causality", "Type", "Variability", "Start", "Min", "Max", "Unit"
    );
    for (index, v) in md.model_variables.iter().enumerate() {
        let text = |x: Option<String>| x.unwrap_or_default();
        let (min, max) = match &v.value {
            VariableValue::Real { min, max, .. } => (text(min.map(real)), text(max.map(real))),
            VariableValue::Integer { min, max, .. } => (
                text(min.map(|x| x.to_string())),
                text(max.map(|x| x.to_string())),
            ),
            VariableValue::Enumeration {
                min,
                max,
                declared_type,
                ..
            } => (
                text(min.map(|x| item_name(declared_type, x))),
                text(max.map(|x| item_name(declared_type, x))),
            ),
            _ => (String::new(), String::new()),
        };
        let type_name = match &v.value {
            VariableValue::Enumeration { declared_type, .. } => {
                format!("Enumeration({declared_type})")
            }
            other => other.type_name().to_owned(),
        };
        let type_name = match view.and_then(|view| view.elements.get(index)) {
            Some(element) if element.shape.is_empty() => {
                format!("{type_name} ({})", element.fmi3_type.name())
            }
            Some(element) => {
                let shape: Vec<String> = element.shape.iter().map(u64::to_string).collect();
                format!(
                    "{type_name} ({}[{}])",
                    element.fmi3_type.name(),
                    shape.join(",")
                )
            }
            None => type_name,
        };
        let (start, unit) = match &v.value {
            VariableValue::Real {
                start,
                unit,
                declared_type,
                ..
            } => {
                let unit = unit.clone().or_else(|| {
                    declared_type
                        .as_deref()
                        .and_then(|t| md.simple_type(t))
                        .and_then(|t| match &t.kind {
                            model_description::SimpleTypeKind::Real { unit, .. } => unit.clone(),
                            _ => None,
                        })
                });
                (start.map(real), unit)
            }
            VariableValue::Integer { start, .. } => (start.map(|x| x.to_string()), None),
            VariableValue::Enumeration {
                start,
                declared_type,
                ..
            } => (start.map(|x| item_name(declared_type, x)), None),
            VariableValue::Boolean { start, .. } => (start.map(|x| x.to_string()), None),
            VariableValue::String { start, .. } => (start.clone(), None),
        };
        let _ = writeln!(
            out,
            "{:<30} {:>6} {:<20} {:<18} {:<11} {:<12} {:<10} {:<10} {:<10} {}",
            v.name,
            v.value_reference,
            v.causality.as_str(),
            type_name,
            v.variability.as_str(),
            start.unwrap_or_default(),
            min,
            max,
            unit.unwrap_or_default(),
            v.description.clone().unwrap_or_default()
        );
    }
    if let Some(view) = view {
        describe_arrays(&mut out, view);
        describe_left_out(&mut out, view);
    }
    out
}

/// The FMI 3.0 variables the scalar view leaves out (the FMU runs; they cannot be exchanged).
fn describe_left_out(out: &mut String, view: &ScalarView) {
    use std::fmt::Write;
    if view.left_out.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "\nFMI 3.0 variables left out ({}): not connected, set or recorded\n",
        view.left_out.len()
    );
    for left in &view.left_out {
        let v = &view.model.model_variables[left.variable];
        let _ = writeln!(
            out,
            "  {:<18} {} VR {} ({}): {}",
            v.name,
            v.kind.name(),
            v.value_reference,
            v.causality.as_str(),
            left.reason
        );
    }
}

/// The FMI 3.0 arrays of a scalar view: shape, value reference and the synthetic value
/// references of the elements.
fn describe_arrays(out: &mut String, view: &ScalarView) {
    use std::fmt::Write;
    let arrays: Vec<_> = view
        .model
        .model_variables
        .iter()
        .enumerate()
        .filter(|(i, v)| {
            !v.dimensions.is_empty() && !view.left_out.iter().any(|l| l.variable == *i)
        })
        .collect();
    if arrays.is_empty() {
        return;
    }
    let _ = writeln!(out, "\nFMI 3.0 Arrays ({})\n", arrays.len());
    for (position, v) in arrays {
        let shape: Vec<String> = view.shapes[position].iter().map(u64::to_string).collect();
        let elements: Vec<String> = view
            .elements
            .iter()
            .zip(&view.description.model_variables)
            .filter(|(e, _)| e.variable == position)
            .map(|(_, scalar)| format!("{} (VR {})", scalar.name, scalar.value_reference))
            .collect();
        let _ = writeln!(
            out,
            "  {:<18} {}[{}] VR {}: {}",
            v.name,
            v.kind.name(),
            shape.join(","),
            v.value_reference,
            elements.join(", ")
        );
    }
}
