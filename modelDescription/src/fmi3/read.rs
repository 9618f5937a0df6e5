//! The FMI 3.0 reader: the element tree of the FMI 2.0 reader (same line and column reporting),
//! converted into [`Fmi3ModelDescription`]. Elements and attributes not modelled are skipped.

use std::str::FromStr;

use super::{
    Fmi3CoSimulation, Fmi3Dimension, Fmi3EnumItem, Fmi3ModelDescription, Fmi3ModelStructure,
    Fmi3Type, Fmi3TypeDefinition, Fmi3Unknown, Fmi3Value, Fmi3Variable,
};
use crate::error::{ParseError, ParseErrorKind};
use crate::kinds::{Causality, Initial, Variability};
use crate::read::{Node, category, default_experiment, list_of, parse_tree, unit};

/// Byte offsets of the elements the scalar view's checks can name.
#[derive(Debug, Default)]
pub(crate) struct Positions {
    pub(crate) root: usize,
    pub(crate) children: Vec<(String, usize)>,
    pub(crate) units: Vec<usize>,
    pub(crate) types: Vec<usize>,
    /// The `<Item>`s of each element of `types` (empty but for an `EnumerationType`).
    pub(crate) items: Vec<Vec<usize>>,
    pub(crate) variables: Vec<usize>,
}

impl Positions {
    pub(crate) fn child(&self, name: &str) -> Option<usize> {
        self.children
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, pos)| *pos)
    }
}

impl Fmi3ModelDescription {
    /// Reads FMI 3.0 modelDescription.xml text. `fmiVersion` other than 3.0 gives
    /// [`ParseErrorKind::UnsupportedVersion`]. Nothing is refused here for being unsupported by
    /// an importer: that is [`ScalarView::from_xml_checked`](super::ScalarView::from_xml_checked).
    pub fn from_xml(xml: &str) -> Result<Self, ParseError> {
        read(xml).map(|(md, _)| md)
    }
}

pub(crate) fn read(xml: &str) -> Result<(Fmi3ModelDescription, Positions), ParseError> {
    let tree = parse_tree(xml)?;
    let root = Node {
        xml,
        element: &tree,
    };
    if root.name() != "fmiModelDescription" {
        return Err(root.error(ParseErrorKind::UnexpectedRoot(root.name().to_owned())));
    }
    let fmi_version = root.required_string("fmiVersion")?;
    if !(fmi_version == "3.0" || fmi_version.starts_with("3.0.")) {
        return Err(root.error(ParseErrorKind::UnsupportedVersion(fmi_version)));
    }
    root.at_most_once(&[
        "ModelExchange",
        "CoSimulation",
        "ScheduledExecution",
        "UnitDefinitions",
        "TypeDefinitions",
        "LogCategories",
        "DefaultExperiment",
        "Annotations",
        "ModelVariables",
        "ModelStructure",
    ])?;
    let model_identifier = |name: &'static str| {
        root.child(name)
            .map(|n| n.required_string("modelIdentifier"))
            .transpose()
    };
    let md = Fmi3ModelDescription {
        fmi_version,
        model_name: root.required_string("modelName")?,
        instantiation_token: root.required_string("instantiationToken")?,
        description: root.string("description"),
        author: root.string("author"),
        version: root.string("version"),
        copyright: root.string("copyright"),
        license: root.string("license"),
        generation_tool: root.string("generationTool"),
        generation_date_and_time: root.string("generationDateAndTime"),
        variable_naming_convention: root.string("variableNamingConvention"),
        model_exchange: model_identifier("ModelExchange")?,
        co_simulation: root
            .child("CoSimulation")
            .map(|cs| co_simulation(&cs))
            .transpose()?,
        scheduled_execution: model_identifier("ScheduledExecution")?,
        unit_definitions: list_of(&root, "UnitDefinitions", "Unit", unit)?,
        type_definitions: match root.child("TypeDefinitions") {
            None => Vec::new(),
            Some(list) => list
                .children()
                .map(|n| type_definition(&n))
                .collect::<Result<_, _>>()?,
        },
        log_categories: list_of(&root, "LogCategories", "Category", category)?,
        default_experiment: root
            .child("DefaultExperiment")
            .map(|d| default_experiment(&d))
            .transpose()?,
        model_variables: match root.child("ModelVariables") {
            None => Vec::new(),
            Some(list) => list
                .children()
                .map(|n| variable(&n))
                .collect::<Result<_, _>>()?,
        },
        model_structure: match root.child("ModelStructure") {
            None => Fmi3ModelStructure::default(),
            Some(ms) => model_structure(&ms)?,
        },
    };
    if let Some(ms) = root.child("ModelStructure") {
        known_references(&ms, &md)?;
    }
    let mut positions = Positions {
        root: tree.pos,
        ..Positions::default()
    };
    for c in root.children() {
        if positions.child(c.name()).is_none() {
            positions
                .children
                .push((c.name().to_owned(), c.element.pos));
        }
    }
    let all = |list: &'static str| -> Vec<usize> {
        root.child(list)
            .map(|l| l.children().map(|n| n.element.pos).collect())
            .unwrap_or_default()
    };
    positions.units = root
        .child("UnitDefinitions")
        .map(|l| l.children_named("Unit").map(|n| n.element.pos).collect())
        .unwrap_or_default();
    positions.types = all("TypeDefinitions");
    positions.items = root
        .child("TypeDefinitions")
        .map(|l| {
            l.children()
                .map(|t| t.children_named("Item").map(|n| n.element.pos).collect())
                .collect()
        })
        .unwrap_or_default();
    positions.variables = all("ModelVariables");
    Ok((md, positions))
}

fn co_simulation(n: &Node<'_, '_>) -> Result<Fmi3CoSimulation, ParseError> {
    Ok(Fmi3CoSimulation {
        model_identifier: n.required_string("modelIdentifier")?,
        needs_execution_tool: n.flag("needsExecutionTool")?,
        can_be_instantiated_only_once_per_process: n.flag("canBeInstantiatedOnlyOncePerProcess")?,
        can_get_and_set_fmu_state: n.flag("canGetAndSetFMUState")?,
        can_serialize_fmu_state: n.flag("canSerializeFMUState")?,
        provides_directional_derivatives: n.flag("providesDirectionalDerivatives")?,
        provides_adjoint_derivatives: n.flag("providesAdjointDerivatives")?,
        provides_per_element_dependencies: n.flag("providesPerElementDependencies")?,
        can_handle_variable_communication_step_size: n
            .flag("canHandleVariableCommunicationStepSize")?,
        fixed_internal_step_size: n.f64("fixedInternalStepSize")?,
        max_output_derivative_order: n.u32("maxOutputDerivativeOrder")?.unwrap_or(0),
        recommended_intermediate_input_smoothness: n
            .i32("recommendedIntermediateInputSmoothness")?
            .unwrap_or(0),
        provides_intermediate_update: n.flag("providesIntermediateUpdate")?,
        might_return_early_from_do_step: n.flag("mightReturnEarlyFromDoStep")?,
        can_return_early_after_intermediate_update: n
            .flag("canReturnEarlyAfterIntermediateUpdate")?,
        has_event_mode: n.flag("hasEventMode")?,
        provides_evaluate_discrete_states: n.flag("providesEvaluateDiscreteStates")?,
    })
}

/// One value of type `kind` from attribute text.
fn value(
    n: &Node<'_, '_>,
    attribute: &str,
    kind: Fmi3Type,
    raw: &str,
) -> Result<Fmi3Value, ParseError> {
    let item = raw.trim();
    if kind.is_float() {
        let v = parse::<f64>(n, attribute, raw, item, "xs:double")?;
        // A finite value that a Float32 cannot hold (xs:float): the FMU would get infinity.
        // Parsed as f32, not compared with f32::MAX, so that f32::MAX's own shortest text
        // (3.4028235e38, a little above it) stays in range.
        if kind == Fmi3Type::Float32
            && v.is_finite()
            && item.parse::<f32>().is_ok_and(f32::is_infinite)
        {
            return Err(n.invalid(attribute, raw, "xs:float"));
        }
        return Ok(Fmi3Value::Float(v));
    }
    if let Some((min, max)) = kind.integer_range() {
        let v = parse::<i128>(n, attribute, raw, item, kind.name())?;
        if v < min || v > max {
            return Err(n.invalid(attribute, raw, kind.name()));
        }
        return Ok(Fmi3Value::Integer(v));
    }
    match kind {
        Fmi3Type::Boolean => match item {
            "true" | "1" => Ok(Fmi3Value::Boolean(true)),
            "false" | "0" => Ok(Fmi3Value::Boolean(false)),
            _ => Err(n.invalid(attribute, raw, "xs:boolean")),
        },
        _ => Ok(Fmi3Value::String(raw.to_owned())),
    }
}

fn parse<T: FromStr>(
    n: &Node<'_, '_>,
    attribute: &str,
    raw: &str,
    item: &str,
    expected: &str,
) -> Result<T, ParseError> {
    item.parse()
        .map_err(|_| n.invalid(attribute, raw, expected))
}

fn optional_value(
    n: &Node<'_, '_>,
    attribute: &str,
    kind: Fmi3Type,
) -> Result<Option<Fmi3Value>, ParseError> {
    n.text(attribute)
        .map(|raw| value(n, attribute, kind, raw))
        .transpose()
}

fn type_definition(n: &Node<'_, '_>) -> Result<Fmi3TypeDefinition, ParseError> {
    let element = n.name();
    let kind = element
        .strip_suffix("Type")
        .and_then(Fmi3Type::from_name)
        .ok_or_else(|| {
            n.error(ParseErrorKind::Xml(format!(
                "<{element}> is not a type definition of FMI 3.0 (Float64Type, Int32Type, \
                 EnumerationType, ...)"
            )))
        })?;
    let bound_kind = if kind == Fmi3Type::Enumeration {
        Fmi3Type::Int64
    } else {
        kind
    };
    let items = n
        .children_named("Item")
        .map(|item| {
            let raw = item
                .text("value")
                .ok_or_else(|| item.missing_attribute("value"))?;
            Ok(Fmi3EnumItem {
                name: item.required_string("name")?,
                value: parse::<i64>(&item, "value", raw, raw.trim(), "Int64")?,
                description: item.string("description"),
            })
        })
        .collect::<Result<_, ParseError>>()?;
    Ok(Fmi3TypeDefinition {
        name: n.required_string("name")?,
        description: n.string("description"),
        kind,
        quantity: n.string("quantity"),
        unit: n.string("unit"),
        display_unit: n.string("displayUnit"),
        min: optional_value(n, "min", bound_kind)?,
        max: optional_value(n, "max", bound_kind)?,
        nominal: n.f64("nominal")?,
        items,
    })
}

fn variable(n: &Node<'_, '_>) -> Result<Fmi3Variable, ParseError> {
    let element = n.name();
    let kind = Fmi3Type::from_name(element).ok_or_else(|| {
        n.error(ParseErrorKind::Xml(format!(
            "<{element}> is not a variable element of FMI 3.0 (Float64, Int32, Boolean, ...)"
        )))
    })?;
    let (causality, structural_parameter) = match n.text("causality").map(str::trim) {
        Some("structuralParameter") => (Causality::Parameter, true),
        _ => (
            n.keyword("causality", "causality")?.unwrap_or_default(),
            false,
        ),
    };
    let default_variability = if kind.is_float() {
        Variability::Continuous
    } else {
        Variability::Discrete
    };
    let value_kind = if kind == Fmi3Type::Enumeration {
        Fmi3Type::Int64
    } else {
        kind
    };
    let name = n.required_string("name")?;
    let dimensions: Vec<Fmi3Dimension> = n
        .children_named("Dimension")
        .map(|d| {
            let dimension = Fmi3Dimension {
                start: d.parsed("start", "xs:unsignedLong")?,
                value_reference: d.u32("valueReference")?,
            };
            if dimension.start.is_none() && dimension.value_reference.is_none() {
                return Err(d.missing_attribute("start"));
            }
            if let (Some(start), Some(vr)) = (dimension.start, dimension.value_reference) {
                // The size is fixed or a structural parameter's, not both (FMI 3.0 §2.4.7.4).
                return Err(d.error(ParseErrorKind::Schema(format!(
                    "<Dimension> has both start=\"{start}\" and valueReference=\"{vr}\"; \
                     it is sized by one of them"
                ))));
            }
            Ok(dimension)
        })
        .collect::<Result<_, ParseError>>()?;
    // Elements of the variable, unknown while a structural parameter sizes it.
    let count = dimensions
        .iter()
        .try_fold(1u64, |count, d| d.start.map(|s| count.saturating_mul(s)));
    let variability = n
        .keyword("variability", "variability")?
        .unwrap_or(default_variability);
    let initial = n.keyword("initial", "initial")?;
    // Whether the variable must have a start value (inputs, parameters, constants, initial
    // exact or approx): the FMI 2.0 rule the view is checked by.
    let start_needed = matches!(causality, Causality::Input | Causality::Parameter)
        || variability == Variability::Constant
        || matches!(initial, Some(Initial::Exact | Initial::Approx));
    let start = match kind {
        // FMI 3.0 §2.4.7.5: String and Binary start values are <Start> children; a start
        // attribute is none (Dymola 2023x writes one). Where a start value is needed it is
        // refused, so that no value is guessed; elsewhere it is ignored, as before.
        Fmi3Type::String | Fmi3Type::Binary if n.text("start").is_some() && start_needed => {
            return Err(n.error(ParseErrorKind::Schema(format!(
                "{element} variable `{name}` has a start attribute; FMI 3.0 gives String and \
                 Binary start values as <Start value=\"...\"/> children (FMI 3.0 §2.4.7.5)"
            ))));
        }
        // Text values are <Start value="..."/> children, one per element.
        Fmi3Type::String | Fmi3Type::Binary => start_values(
            n,
            &name,
            count,
            n.children_named("Start")
                .map(|s| s.required_string("value").map(Fmi3Value::String)),
        )?,
        _ => match n.text("start") {
            None => Vec::new(),
            Some(raw) => start_values(
                n,
                &name,
                count,
                raw.split_whitespace()
                    .map(|item| value(n, "start", value_kind, item)),
            )?,
        },
    };
    Ok(Fmi3Variable {
        name,
        value_reference: n.required_u32("valueReference")?,
        description: n.string("description"),
        kind,
        causality,
        structural_parameter,
        variability,
        initial,
        declared_type: n.string("declaredType"),
        quantity: n.string("quantity"),
        unit: n.string("unit"),
        display_unit: n.string("displayUnit"),
        min: optional_value(n, "min", value_kind)?,
        max: optional_value(n, "max", value_kind)?,
        nominal: n.f64("nominal")?,
        start,
        derivative: n.u32("derivative")?,
        dimensions,
    })
}

/// The start values of variable `name` with `count` elements, refused at the first one beyond
/// them: a scalar has one, an array one per element. Counting them all first would build them
/// all, and one scalar `start` of 75 million values made a 4 GB vector out of a 490 KB FMU.
fn start_values(
    n: &Node<'_, '_>,
    name: &str,
    count: Option<u64>,
    values: impl Iterator<Item = Result<Fmi3Value, ParseError>>,
) -> Result<Vec<Fmi3Value>, ParseError> {
    let mut start = Vec::new();
    for value in values {
        if let Some(count) = count.filter(|&count| start.len() as u64 == count) {
            let expected = if n.element.children.iter().any(|c| c.name == "Dimension") {
                let plural = if count == 1 { "" } else { "s" };
                format!("{count} start value{plural}, one per element of `{name}`")
            } else {
                format!("1 start value: `{name}` is a scalar")
            };
            return Err(n.error(ParseErrorKind::Schema(format!(
                "<{}> `{name}` gives more than {count} start values, where it takes {expected}",
                n.name()
            ))));
        }
        start.push(value?);
    }
    Ok(start)
}

fn model_structure(n: &Node<'_, '_>) -> Result<Fmi3ModelStructure, ParseError> {
    let list = |name: &'static str| -> Result<Vec<Fmi3Unknown>, ParseError> {
        n.children_named(name).map(|u| unknown(&u)).collect()
    };
    Ok(Fmi3ModelStructure {
        outputs: list("Output")?,
        continuous_state_derivatives: list("ContinuousStateDerivative")?,
        clocked_states: list("ClockedState")?,
        initial_unknowns: list("InitialUnknown")?,
        event_indicators: list("EventIndicator")?,
    })
}

/// Every value reference of the model structure (an unknown and its dependencies) must be a
/// variable's: the view drops what it cannot map, and a dependency lost that way would hide a
/// direct feedthrough from the master's loop analysis.
fn known_references(ms: &Node<'_, '_>, md: &Fmi3ModelDescription) -> Result<(), ParseError> {
    let known: std::collections::HashSet<u32> = md
        .model_variables
        .iter()
        .map(|v| v.value_reference)
        .collect();
    for u in ms.children() {
        let unknown = unknown(&u)?;
        let missing = std::iter::once(("valueReference", unknown.value_reference))
            .chain(
                unknown
                    .dependencies
                    .iter()
                    .flatten()
                    .map(|&vr| ("dependencies", vr)),
            )
            .find(|(_, vr)| !known.contains(vr));
        if let Some((attribute, vr)) = missing {
            return Err(u.error(ParseErrorKind::Schema(format!(
                "<{}> {attribute} names value reference {vr}, which no variable has",
                u.name()
            ))));
        }
    }
    Ok(())
}

fn unknown(n: &Node<'_, '_>) -> Result<Fmi3Unknown, ParseError> {
    Ok(Fmi3Unknown {
        value_reference: n.required_u32("valueReference")?,
        dependencies: n.list("dependencies", "list of value references")?,
        dependencies_kind: n.list("dependenciesKind", "list of dependency kinds")?,
    })
}
