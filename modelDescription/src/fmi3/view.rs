//! The scalar view of an FMI 3.0 description (see the module documentation of [`super`]).

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use super::read::{Positions, read};
use super::{Fmi3ModelDescription, Fmi3Type, Fmi3Unknown, Fmi3Value, Fmi3Variable};
use crate::error::{LineIndex, LocatedProblem, ParseError, ParseErrorKind};
use crate::kinds::{Causality, Initial, Variability};
use crate::types::{
    CoSimulation, ModelDescription, ModelExchange, ModelStructure, ScalarVariable, SimpleType,
    SimpleTypeKind, Unknown, VariableValue,
};
use crate::validate::{Problem, Severity, Subject};

/// The most scalars an array may flatten into (a bigger one is refused rather than expanded).
pub const MAX_ARRAY_ELEMENTS: u64 = 1 << 20;

/// The most scalars all arrays together may flatten into. Each scalar of the view costs a few
/// hundred bytes (its name and variable record), so the per-array limit alone let ten arrays at
/// the limit take gigabytes from a model description of a few hundred kilobytes.
pub const MAX_VIEW_ELEMENTS: u64 = 1 << 21;

/// Where one scalar of the view lives in the FMU: `fmi3Get<fmi3_type>` of `value_reference`,
/// and for an array element the 0-based row-major `element` of `len` values.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ScalarElement {
    /// The FMI 3.0 type (picks the get/set function).
    pub fmi3_type: Fmi3Type,
    /// The FMI 3.0 value reference of the variable.
    pub value_reference: u32,
    /// The element of an array variable; `None` for a scalar variable.
    pub element: Option<u32>,
    /// Number of values of the variable (1 for a scalar).
    pub len: u32,
    /// Position of the variable in [`Fmi3ModelDescription::model_variables`].
    pub variable: usize,
    /// The array's shape (empty for a scalar).
    pub shape: Vec<u64>,
}

/// An FMI 3.0 description seen as FMI 2.0 scalars, with the routing back to FMI 3.0.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarView {
    /// The scalar view: an FMI 2.0 [`ModelDescription`] with `fmi_version` `"3.0"` and `guid`
    /// the instantiation token.
    pub description: ModelDescription,
    /// `elements[i]` is where `description.model_variables[i]` lives in the FMU.
    pub elements: Vec<ScalarElement>,
    /// The FMI 3.0 description as read.
    pub model: Fmi3ModelDescription,
    /// `shapes[i]` is the shape of `model.model_variables[i]` (empty for a scalar), with each
    /// dimension a structural parameter sizes resolved to that parameter's start value.
    pub shapes: Vec<Vec<u64>>,
    /// The variables the view leaves out, which a master cannot exchange, in declaration order.
    pub left_out: Vec<LeftOut>,
    /// The warnings of the FMI 2.0 checks on the view (the file is not refused for them), with
    /// the line of the FMI 3.0 element, in file order.
    pub warnings: Vec<LocatedProblem>,
}

/// A variable of the FMI 3.0 description that has no scalars in the view: the FMU runs, but
/// the variable cannot be connected, set or recorded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LeftOut {
    /// Position of the variable in [`Fmi3ModelDescription::model_variables`].
    pub variable: usize,
    /// Why, for `info` and for an error that names the variable.
    pub reason: &'static str,
}

/// Why a `Binary` variable is left out.
const BINARY_LEFT_OUT: &str = "a Binary variable, which this importer does not exchange";

/// Why a `Clock` is left out (of a view that only describes: a master refuses to run it).
const CLOCK_LEFT_OUT: &str = "a clock, which ticks only in Event Mode (not supported)";

/// Why a `String` array is left out.
const STRING_ARRAY_LEFT_OUT: &str = "a String array, which this importer does not exchange";

impl ScalarView {
    /// Reads FMI 3.0 text, refuses what this importer does not support (see the module
    /// documentation), builds the scalar view and runs the FMI 2.0 checks on it, refusing any
    /// error-severity problem (except the `fmiVersion` rule, which is FMI 2.0's). Every error
    /// has the line and column of the FMI 3.0 element it is about. A `DefaultExperiment`
    /// `stepSize` that is not positive is left out, as by
    /// [`ModelDescription::from_xml_checked`].
    pub fn from_xml_checked(xml: &str) -> Result<Self, ParseError> {
        Self::checked(xml, Purpose::Run)
    }

    /// For `info`: the view of a file whether or not a master could run it, with the reason it
    /// could not ([`ParseErrorKind::Unsupported`], as [`Self::from_xml_checked`] gives it). A
    /// file without `<CoSimulation>`, with `needsExecutionTool`, or with clocks (left out, see
    /// [`Self::left_out`]) is described; an error of the file itself is still an error.
    pub fn describe_xml(xml: &str) -> Result<(Self, Option<ParseError>), ParseError> {
        match Self::checked(xml, Purpose::Run) {
            Ok(view) => Ok((view, None)),
            Err(refusal) if matches!(refusal.kind, ParseErrorKind::Unsupported(_)) => {
                let view = Self::checked(xml, Purpose::Describe)?;
                Ok((view, Some(refusal)))
            }
            Err(error) => Err(error),
        }
    }

    fn checked(xml: &str, purpose: Purpose) -> Result<Self, ParseError> {
        let (model, positions) = read(xml)?;
        let lines = LineIndex::new(xml);
        shared_value_references(&model, &lines, &positions)?;
        let view = build(&model, xml, &positions, purpose)?;
        let (mut errors, mut warnings): (Vec<LocatedProblem>, Vec<LocatedProblem>) = view
            .description
            .findings()
            .into_iter()
            // The view's fmiVersion is FMI 3.0's, which the FMI 2.0 rule would refuse.
            .filter(|(problem, _)| !problem.message.starts_with("fmiVersion"))
            .map(|(mut problem, subject)| {
                problem.rule = crate::validate::rule::shared_by_fmi3(problem.rule);
                let pos = position(&positions, &view, subject);
                let (line, column) = lines.position(pos);
                LocatedProblem {
                    line,
                    column,
                    problem,
                }
            })
            .partition(|p| p.problem.severity == Severity::Error);
        errors.sort_by_key(|e| (e.line, e.column));
        warnings.sort_by_key(|w| (w.line, w.column));
        let mut view = view;
        view.warnings = warnings;
        for d in [
            &mut view.description.default_experiment,
            &mut view.model.default_experiment,
        ]
        .into_iter()
        .flatten()
        {
            d.ignore_non_positive_step();
        }
        match errors.first() {
            None => Ok(view),
            Some(first) => Err(ParseError {
                line: first.line,
                column: first.column,
                kind: ParseErrorKind::Invalid(errors),
            }),
        }
    }

    /// The FMI 3.0 variable behind scalar `index` (0-based position in the view).
    pub fn variable_of(&self, index: usize) -> Option<&Fmi3Variable> {
        let element = self.elements.get(index)?;
        self.model.model_variables.get(element.variable)
    }

    /// The variable named `name` if the view leaves it out, with the reason.
    pub fn left_out_named(&self, name: &str) -> Option<(&Fmi3Variable, &'static str)> {
        self.left_out.iter().find_map(|l| {
            let v = self.model.model_variables.get(l.variable)?;
            (v.name == name).then_some((v, l.reason))
        })
    }
}

fn position(positions: &Positions, view: &ScalarView, subject: Subject) -> usize {
    let found = match subject {
        Subject::Root => None,
        Subject::Child(name) => positions.child(name),
        Subject::Unit(i) => positions.units.get(i).copied(),
        Subject::Type(i) => positions.types.get(i).copied(),
        Subject::Variable(i) => view
            .elements
            .get(i)
            .and_then(|e| positions.variables.get(e.variable))
            .copied(),
        Subject::List(_) | Subject::Unknown(..) => positions.child("ModelStructure"),
    };
    found.unwrap_or(positions.root)
}

/// The FMI 3.0 section that makes value references unique.
const UNIQUE_VALUE_REFERENCES: &str = "FMI 3.0 §2.4.7";

/// Refuses variables that share a value reference. FMI 3.0 has no aliases by value reference
/// (an alias is an `<Alias>` child of its variable): each variable, scalar or array, has its
/// own. Two scalars on one reference got past `info` and failed `run` without a position, and
/// two arrays on one were accepted, their elements routed to the same FMU variable.
fn shared_value_references(
    model: &Fmi3ModelDescription,
    lines: &LineIndex<'_>,
    positions: &Positions,
) -> Result<(), ParseError> {
    let at = |i: usize| {
        let pos = positions
            .variables
            .get(i)
            .copied()
            .unwrap_or(positions.root);
        lines.position(pos)
    };
    let mut first_of: HashMap<u32, usize> = HashMap::new();
    let mut problems = Vec::new();
    for (i, v) in model.model_variables.iter().enumerate() {
        let Some(&first) = first_of.get(&v.value_reference) else {
            first_of.insert(v.value_reference, i);
            continue;
        };
        let other = &model.model_variables[first];
        let (other_line, other_column) = at(first);
        let (line, column) = at(i);
        problems.push(LocatedProblem {
            line,
            column,
            problem: Problem {
                location: v.name.clone(),
                message: format!(
                    "valueReference {} is also that of `{}` (line {other_line}, column \
                     {other_column}): each FMI 3.0 variable has its own value reference \
                     (FMI 3.0 has no aliases by value reference)",
                    v.value_reference, other.name
                ),
                rule: UNIQUE_VALUE_REFERENCES,
                severity: Severity::Error,
            },
        });
    }
    match problems.first() {
        None => Ok(()),
        Some(first) => Err(ParseError {
            line: first.line,
            column: first.column,
            kind: ParseErrorKind::Invalid(problems),
        }),
    }
}

fn unsupported(xml: &str, pos: usize, text: String) -> ParseError {
    ParseError::at(xml, pos, ParseErrorKind::Unsupported(text))
}

/// Whether [`build`] makes the view a master runs (refusing what it cannot run) or the one
/// `info` shows (where that is described, not refused).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Purpose {
    Run,
    Describe,
}

fn build(
    model: &Fmi3ModelDescription,
    xml: &str,
    positions: &Positions,
    purpose: Purpose,
) -> Result<ScalarView, ParseError> {
    let at_child = |name: &str| positions.child(name).unwrap_or(positions.root);
    let run = purpose == Purpose::Run;
    let cs = model.co_simulation.as_ref();
    if cs.is_none() && run {
        return Err(unsupported(
            xml,
            positions.root,
            "no <CoSimulation> element: this importer runs FMI 3.0 Co-Simulation FMUs only \
             (Model Exchange and Scheduled Execution are not supported)"
                .to_owned(),
        ));
    }
    if cs.is_some_and(|cs| cs.needs_execution_tool) && run {
        return Err(unsupported(
            xml,
            at_child("CoSimulation"),
            "needsExecutionTool=\"true\": FMUs that need an external tool are not supported"
                .to_owned(),
        ));
    }
    let at_variable = |i: usize| {
        positions
            .variables
            .get(i)
            .copied()
            .unwrap_or(positions.root)
    };
    // Refusals first, in declaration order. The view's enumerations are FMI 2.0's, with 32-bit
    // values (the master exchanges Integer as i32); an item beyond that used to be dropped, so it
    // was missing from `info` and no name for `--param`.
    for (t, items) in model.type_definitions.iter().zip(&positions.items) {
        for (item, pos) in t.items.iter().zip(items) {
            if i32::try_from(item.value).is_err() {
                return Err(unsupported(
                    xml,
                    *pos,
                    format!(
                        "EnumerationType `{}`: item `{}` has the value {}, outside the range of \
                         the 32-bit Integer this importer exchanges enumerations as ({} to {})",
                        t.name,
                        item.name,
                        item.value,
                        i32::MIN,
                        i32::MAX
                    ),
                ));
            }
        }
    }
    for (i, v) in model.model_variables.iter().enumerate() {
        let refuse = |what: &str| {
            Err(unsupported(
                xml,
                at_variable(i),
                format!(
                    "{} variable `{}` (valueReference {}): {what}",
                    v.kind.name(),
                    v.name,
                    v.value_reference
                ),
            ))
        };
        // A clock ticks only in Event Mode, which this importer does not enter: an FMU with
        // one would run without the ticks it was built around.
        if v.kind == Fmi3Type::Clock && run {
            return refuse("clocks are not supported by this importer");
        }
    }
    let shapes = model
        .model_variables
        .iter()
        .enumerate()
        .map(|(i, v)| shape_of(model, v).map_err(|text| unsupported(xml, at_variable(i), text)))
        .collect::<Result<Vec<_>, _>>()?;
    // Left out rather than refused: the FMU runs without the importer touching them. A String
    // array is left out because setting one element means setting the whole array, and the
    // other elements would be the FMU's own string pointers passed back to it, which it may
    // already have freed.
    let left_out: Vec<LeftOut> = model
        .model_variables
        .iter()
        .enumerate()
        .filter_map(|(variable, v)| {
            let reason = match v.kind {
                Fmi3Type::Binary => BINARY_LEFT_OUT,
                Fmi3Type::Clock => CLOCK_LEFT_OUT,
                Fmi3Type::String if !v.dimensions.is_empty() => STRING_ARRAY_LEFT_OUT,
                _ => return None,
            };
            Some(LeftOut { variable, reason })
        })
        .collect();
    let max_vr = model
        .model_variables
        .iter()
        .map(|v| v.value_reference)
        .max()
        .unwrap_or(0);
    let mut next_synthetic = u64::from(max_vr) + 1;
    let mut variables = Vec::new();
    let mut elements = Vec::new();
    // FMI 3.0 value reference -> the view indices (0-based) of its scalars.
    let mut scalars_of: HashMap<u32, Vec<usize>> = HashMap::new();
    // The total, before anything is expanded.
    let mut total: u64 = 0;
    for (i, (v, shape)) in model.model_variables.iter().zip(&shapes).enumerate() {
        if left_out.iter().any(|l| l.variable == i) {
            continue;
        }
        let count = shape
            .iter()
            .try_fold(1u64, |n, d| n.checked_mul(*d))
            .unwrap_or(u64::MAX);
        total = total.saturating_add(count.min(MAX_ARRAY_ELEMENTS + 1));
        if total > MAX_VIEW_ELEMENTS && count <= MAX_ARRAY_ELEMENTS {
            return Err(unsupported(
                xml,
                at_variable(i),
                format!(
                    "the arrays up to `{}` have more than {MAX_VIEW_ELEMENTS} elements together",
                    v.name
                ),
            ));
        }
    }
    for (i, (v, shape)) in model.model_variables.iter().zip(&shapes).enumerate() {
        if left_out.iter().any(|l| l.variable == i) {
            continue;
        }
        let pos = at_variable(i);
        let shape = shape.clone();
        let count = shape.iter().try_fold(1u64, |n, d| n.checked_mul(*d));
        let count = match count {
            Some(n) if n <= MAX_ARRAY_ELEMENTS => n,
            _ => {
                return Err(unsupported(
                    xml,
                    pos,
                    format!(
                        "array `{}` has more than {MAX_ARRAY_ELEMENTS} elements",
                        v.name
                    ),
                ));
            }
        };
        let len = u32::try_from(count).unwrap_or(u32::MAX);
        if !shape.is_empty()
            && !v.start.is_empty()
            && v.start.len() != 1
            && v.start.len() as u64 != count
        {
            return Err(ParseError::at(
                xml,
                pos,
                ParseErrorKind::InvalidAttribute {
                    element: v.kind.name().to_owned(),
                    attribute: "start".to_owned(),
                    value: format!("{} values", v.start.len()),
                    expected: format!("{count} values (one per element of `{}`)", v.name),
                },
            ));
        }
        let indices = scalars_of.entry(v.value_reference).or_default();
        for k in 0..count {
            let (name, vr, element) = if shape.is_empty() {
                (v.name.clone(), v.value_reference, None)
            } else {
                let vr = u32::try_from(next_synthetic).map_err(|_| {
                    unsupported(
                        xml,
                        pos,
                        "the array elements need more value references than 32 bits hold"
                            .to_owned(),
                    )
                })?;
                next_synthetic += 1;
                (
                    element_name(&v.name, &shape, k),
                    vr,
                    Some(u32::try_from(k).unwrap_or(u32::MAX)),
                )
            };
            let start = match v.start.len() {
                0 => None,
                1 => v.start.first(),
                _ => v.start.get(usize::try_from(k).unwrap_or(usize::MAX)),
            };
            let value = scalar_value(v, start).map_err(|text| unsupported(xml, pos, text))?;
            indices.push(variables.len());
            variables.push(ScalarVariable {
                name,
                value_reference: vr,
                description: v.description.clone(),
                causality: v.causality,
                variability: v.variability,
                // FMI 3.0 lets an input say initial="exact" (the Reference FMU Feedthrough
                // does); FMI 2.0 has no initial for inputs and uses an input's start the same
                // way.
                initial: match (v.causality, v.initial) {
                    (Causality::Input, Some(Initial::Exact)) => None,
                    (_, initial) => initial,
                },
                value,
            });
            elements.push(ScalarElement {
                fmi3_type: v.kind,
                value_reference: v.value_reference,
                element,
                len,
                variable: i,
                shape: shape.clone(),
            });
        }
    }
    let list = |unknowns: &[Fmi3Unknown]| -> Vec<Unknown> {
        let one_based = |vr: &u32| -> Vec<u32> {
            scalars_of
                .get(vr)
                .map(|ix| {
                    ix.iter()
                        .filter_map(|i| u32::try_from(i + 1).ok())
                        .collect()
                })
                .unwrap_or_default()
        };
        let mut out = Vec::new();
        for u in unknowns {
            let dependencies = u
                .dependencies
                .as_ref()
                .map(|deps| deps.iter().flat_map(one_based).collect::<Vec<u32>>());
            for index in one_based(&u.value_reference) {
                out.push(Unknown {
                    index,
                    dependencies: dependencies.clone(),
                    dependencies_kind: None,
                });
            }
        }
        out
    };
    let mut initial_unknowns = list(&model.model_structure.initial_unknowns);
    initial_unknowns.sort_by_key(|u| u.index);
    let description = ModelDescription {
        fmi_version: model.fmi_version.clone(),
        model_name: model.model_name.clone(),
        guid: model.instantiation_token.clone(),
        description: model.description.clone(),
        author: model.author.clone(),
        version: model.version.clone(),
        copyright: model.copyright.clone(),
        license: model.license.clone(),
        generation_tool: model.generation_tool.clone(),
        generation_date_and_time: model.generation_date_and_time.clone(),
        variable_naming_convention: model.variable_naming_convention.clone(),
        model_exchange: model.model_exchange.as_ref().map(|id| ModelExchange {
            model_identifier: id.clone(),
        }),
        co_simulation: cs.map(|cs| CoSimulation {
            model_identifier: cs.model_identifier.clone(),
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: cs
                .can_handle_variable_communication_step_size,
            can_interpolate_inputs: false,
            max_output_derivative_order: cs.max_output_derivative_order,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: cs.can_be_instantiated_only_once_per_process,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: cs.can_get_and_set_fmu_state,
            can_serialize_fmu_state: cs.can_serialize_fmu_state,
            provides_directional_derivative: cs.provides_directional_derivatives,
        }),
        unit_definitions: model.unit_definitions.clone(),
        type_definitions: model
            .type_definitions
            .iter()
            .filter_map(|t| {
                let kind = match t.kind {
                    k if k.is_float() => SimpleTypeKind::Real {
                        quantity: t.quantity.clone(),
                        unit: t.unit.clone(),
                        display_unit: t.display_unit.clone(),
                        min: float(&t.min),
                        max: float(&t.max),
                        nominal: t.nominal,
                    },
                    k if k.is_integer() => SimpleTypeKind::Integer {
                        min: int32(&t.min),
                        max: int32(&t.max),
                    },
                    Fmi3Type::Boolean => SimpleTypeKind::Boolean,
                    Fmi3Type::String => SimpleTypeKind::String,
                    Fmi3Type::Enumeration => SimpleTypeKind::Enumeration {
                        items: t.items.iter().filter_map(|i| i.to_fmi2()).collect(),
                    },
                    _ => return None,
                };
                Some(SimpleType {
                    name: t.name.clone(),
                    description: t.description.clone(),
                    kind,
                })
            })
            .collect(),
        log_categories: model.log_categories.clone(),
        default_experiment: model.default_experiment,
        model_variables: variables,
        model_structure: ModelStructure {
            outputs: list(&model.model_structure.outputs),
            derivatives: Vec::new(),
            initial_unknowns,
        },
    };
    Ok(ScalarView {
        description,
        elements,
        model: model.clone(),
        shapes,
        left_out,
        // Filled by the checked reader.
        warnings: Vec::new(),
    })
}

/// The shape of `v` (empty for a scalar), a dimension sized by a variable taking that
/// variable's start value. FMI 3.0 §2.4.7.4: the sizing variable is a `UInt64` constant or
/// structural parameter. This importer never enters Configuration Mode, so a structural
/// parameter keeps its start value, and so does the array's size.
fn shape_of(model: &Fmi3ModelDescription, v: &Fmi3Variable) -> Result<Vec<u64>, String> {
    v.dimensions
        .iter()
        .map(|d| match (d.start, d.value_reference) {
            (Some(size), _) => Ok(size),
            (None, Some(vr)) => dimension_size(model, vr),
            // The reader refuses a <Dimension> with neither.
            (None, None) => Err("a <Dimension> without start or valueReference".to_owned()),
        })
        .collect()
}

/// The size a `<Dimension valueReference="vr"/>` stands for.
fn dimension_size(model: &Fmi3ModelDescription, vr: u32) -> Result<u64, String> {
    let Some(sizing) = model
        .model_variables
        .iter()
        .find(|v| v.value_reference == vr)
    else {
        return Err(format!(
            "an array dimension refers to valueReference {vr}, which no variable has"
        ));
    };
    let refuse = |what: &str| {
        Err(format!(
            "an array dimension is sized by `{}` (valueReference {vr}), {what} (FMI 3.0 \
             §2.4.7.4: a UInt64 constant or structural parameter with a start value)",
            sizing.name
        ))
    };
    if !sizing.kind.is_integer() || !sizing.dimensions.is_empty() {
        return refuse(&format!(
            "a {} {}",
            sizing.kind.name(),
            if sizing.dimensions.is_empty() {
                "scalar"
            } else {
                "array"
            }
        ));
    }
    if !(sizing.structural_parameter || sizing.variability == Variability::Constant) {
        return refuse("which is neither a structural parameter nor a constant");
    }
    match sizing.start.as_slice() {
        [Fmi3Value::Integer(size)] => u64::try_from(*size)
            .or_else(|_| refuse(&format!("whose start value {size} is negative"))),
        _ => refuse("which has no start value"),
    }
}

/// `name[i]`, `name[i,j]`, … (1-based) of the `k`-th element in row-major order.
fn element_name(name: &str, shape: &[u64], k: u64) -> String {
    let mut rest = k;
    let mut index = vec![0u64; shape.len()];
    for (slot, dim) in index.iter_mut().zip(shape).rev() {
        *slot = rest % dim + 1;
        rest /= dim;
    }
    let parts: Vec<String> = index.iter().map(u64::to_string).collect();
    format!("{name}[{}]", parts.join(","))
}

fn float(value: &Option<Fmi3Value>) -> Option<f64> {
    match value {
        Some(Fmi3Value::Float(x)) => Some(*x),
        _ => None,
    }
}

fn int32(value: &Option<Fmi3Value>) -> Option<i32> {
    match value {
        Some(Fmi3Value::Integer(i)) => i32::try_from(*i).ok(),
        _ => None,
    }
}

/// The FMI 2.0 type element of one scalar of `v` with the given start value.
fn scalar_value(v: &Fmi3Variable, start: Option<&Fmi3Value>) -> Result<VariableValue, String> {
    let integer_start = || -> Result<Option<i32>, String> {
        match start {
            Some(Fmi3Value::Integer(i)) => i32::try_from(*i).map(Some).map_err(|_| {
                format!(
                    "{} variable `{}`: start value {i} does not fit the 32-bit Integer this \
                     importer exchanges",
                    v.kind.name(),
                    v.name
                )
            }),
            _ => Ok(None),
        }
    };
    Ok(match v.kind {
        k if k.is_float() => VariableValue::Real {
            declared_type: v.declared_type.clone(),
            quantity: v.quantity.clone(),
            unit: v.unit.clone(),
            display_unit: v.display_unit.clone(),
            min: float(&v.min),
            max: float(&v.max),
            nominal: v.nominal,
            start: float(&start.cloned()),
            derivative: None,
        },
        k if k.is_integer() => VariableValue::Integer {
            declared_type: v.declared_type.clone(),
            min: int32(&v.min),
            max: int32(&v.max),
            start: integer_start()?,
        },
        Fmi3Type::Boolean => VariableValue::Boolean {
            declared_type: v.declared_type.clone(),
            start: match start {
                Some(Fmi3Value::Boolean(b)) => Some(*b),
                _ => None,
            },
        },
        Fmi3Type::String => VariableValue::String {
            declared_type: v.declared_type.clone(),
            start: match start {
                Some(Fmi3Value::String(s)) => Some(s.clone()),
                _ => None,
            },
        },
        Fmi3Type::Enumeration => VariableValue::Enumeration {
            declared_type: v
                .declared_type
                .clone()
                .ok_or_else(|| format!("Enumeration variable `{}` has no declaredType", v.name))?,
            min: int32(&v.min),
            max: int32(&v.max),
            start: integer_start()?,
        },
        other => return Err(format!("{} variables are not supported", other.name())),
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn element_names_are_row_major_and_one_based() {
        assert_eq!(super::element_name("x", &[3], 0), "x[1]");
        assert_eq!(super::element_name("x", &[3], 2), "x[3]");
        assert_eq!(super::element_name("m", &[2, 3], 0), "m[1,1]");
        assert_eq!(super::element_name("m", &[2, 3], 1), "m[1,2]");
        assert_eq!(super::element_name("m", &[2, 3], 3), "m[2,1]");
        assert_eq!(super::element_name("m", &[2, 3], 5), "m[2,3]");
    }
}
