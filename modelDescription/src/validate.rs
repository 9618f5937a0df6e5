//! Semantic checks that the schema alone does not express (FMI 2.0 §2.2.7–2.2.9 and what
//! `fmpy validate` checks), plus a few XSD rules the typed model cannot rule out by itself
//! (empty lists, non-finite doubles, xs:dateTime).

use std::collections::{HashMap, HashSet};
use std::fmt;

use crate::kinds::{Causality, Initial, Variability, is_legal_combination};
use crate::naming::{flat_name_problem, is_c_identifier, is_structured_name};
use crate::types::{
    BaseType, ModelDescription, ScalarVariable, SimpleTypeKind, Unknown, VariableValue,
};

/// One violated rule.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// Where: a variable name, or an element path such as `ModelStructure/Outputs`.
    pub location: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.location, self.message)
    }
}

#[derive(Default)]
struct Problems(Vec<Problem>);

impl Problems {
    fn push(&mut self, location: impl Into<String>, message: impl Into<String>) {
        self.0.push(Problem {
            location: location.into(),
            message: message.into(),
        });
    }
}

impl ModelDescription {
    /// Checks the description against the FMI 2.0 rules; an empty result means valid.
    pub fn validate(&self) -> Vec<Problem> {
        let mut p = Problems::default();
        self.check_root(&mut p);
        self.check_units(&mut p);
        self.check_types(&mut p);
        self.check_variables(&mut p);
        self.check_model_structure(&mut p);
        p.0
    }

    fn check_root(&self, p: &mut Problems) {
        const ROOT: &str = "fmiModelDescription";
        if self.fmi_version != "2.0" {
            p.push(
                ROOT,
                format!("fmiVersion is \"{}\", must be \"2.0\"", self.fmi_version),
            );
        }
        if self.model_name.is_empty() {
            p.push(ROOT, "modelName is empty");
        }
        if self.guid.is_empty() {
            p.push(ROOT, "guid is empty");
        }
        if let Some(date) = &self.generation_date_and_time
            && !is_xs_date_time(date)
        {
            p.push(ROOT, format!("generationDateAndTime \"{date}\" is not an xs:dateTime such as 2025-01-01T00:00:00Z"));
        }
        if let Some(convention) = &self.variable_naming_convention
            && convention != "flat"
            && convention != "structured"
        {
            p.push(
                ROOT,
                format!(
                    "variableNamingConvention \"{convention}\" must be \"flat\" or \"structured\""
                ),
            );
        }
        if let Some(me) = &self.model_exchange
            && !is_c_identifier(&me.model_identifier)
        {
            p.push(
                "ModelExchange",
                format!(
                    "modelIdentifier \"{}\" is not a C identifier",
                    me.model_identifier
                ),
            );
        }
        match &self.co_simulation {
            None => p.push(
                ROOT,
                "no <CoSimulation> element (only Co-Simulation FMUs are supported)",
            ),
            Some(cs) if !is_c_identifier(&cs.model_identifier) => {
                p.push(
                    "CoSimulation",
                    format!(
                        "modelIdentifier \"{}\" is not a C identifier",
                        cs.model_identifier
                    ),
                );
            }
            Some(_) => {}
        }
        let mut categories = HashSet::new();
        for c in &self.log_categories {
            if !categories.insert(c.name.as_str()) {
                p.push(
                    "LogCategories",
                    format!("category \"{}\" is defined twice", c.name),
                );
            }
        }
        if let Some(d) = &self.default_experiment {
            const DE: &str = "DefaultExperiment";
            for (name, value) in [
                ("startTime", d.start_time),
                ("stopTime", d.stop_time),
                ("tolerance", d.tolerance),
                ("stepSize", d.step_size),
            ] {
                if value.is_some_and(|v| !v.is_finite()) {
                    p.push(DE, format!("{name} is not finite"));
                }
            }
            if let (Some(start), Some(stop)) = (d.start_time, d.stop_time)
                && stop <= start
            {
                p.push(
                    DE,
                    format!("stopTime {stop} is not after startTime {start}"),
                );
            }
            if d.tolerance.is_some_and(|t| t <= 0.0) {
                p.push(DE, "tolerance must be positive");
            }
            if d.step_size.is_some_and(|h| h <= 0.0) {
                p.push(DE, "stepSize must be positive");
            }
        }
    }

    fn check_units(&self, p: &mut Problems) {
        let mut names = HashSet::new();
        for unit in &self.unit_definitions {
            let location = format!("UnitDefinitions/{}", unit.name);
            if !names.insert(unit.name.as_str()) {
                p.push(&location, "unit is defined twice");
            }
            if let Some(b) = &unit.base_unit
                && (!b.factor.is_finite() || !b.offset.is_finite())
            {
                p.push(&location, "BaseUnit factor/offset is not finite");
            }
            let mut display_names = HashSet::new();
            for d in &unit.display_units {
                if !display_names.insert(d.name.as_str()) {
                    p.push(
                        &location,
                        format!("display unit \"{}\" is defined twice", d.name),
                    );
                }
                if !d.factor.is_finite() || !d.offset.is_finite() {
                    p.push(
                        &location,
                        format!("display unit \"{}\" factor/offset is not finite", d.name),
                    );
                }
            }
        }
    }

    /// A `unit`/`displayUnit` pair must name a defined unit and one of its display units.
    fn check_unit_reference(
        &self,
        p: &mut Problems,
        location: &str,
        unit: Option<&str>,
        display_unit: Option<&str>,
    ) {
        let defined = unit.and_then(|u| self.unit(u));
        if let (Some(u), None) = (unit, defined) {
            p.push(
                location,
                format!("unit \"{u}\" is not defined in UnitDefinitions"),
            );
        }
        if let Some(d) = display_unit {
            match (unit, defined) {
                (None, _) => p.push(
                    location,
                    format!("displayUnit \"{d}\" is given without a unit"),
                ),
                (Some(u), Some(defined)) if !defined.display_units.iter().any(|x| x.name == d) => {
                    p.push(
                        location,
                        format!("displayUnit \"{d}\" is not defined for unit \"{u}\""),
                    );
                }
                _ => {}
            }
        }
    }

    fn check_types(&self, p: &mut Problems) {
        let variable_names: HashSet<&str> = self
            .model_variables
            .iter()
            .map(|v| v.name.as_str())
            .collect();
        let mut names = HashSet::new();
        for t in &self.type_definitions {
            let location = format!("TypeDefinitions/{}", t.name);
            if !names.insert(t.name.as_str()) {
                p.push(&location, "type is defined twice");
            }
            if variable_names.contains(t.name.as_str()) {
                p.push(&location, "type name is also the name of a variable");
            }
            match &t.kind {
                SimpleTypeKind::Real {
                    unit,
                    display_unit,
                    min,
                    max,
                    nominal,
                    ..
                } => {
                    self.check_unit_reference(
                        p,
                        &location,
                        unit.as_deref(),
                        display_unit.as_deref(),
                    );
                    check_finite(
                        p,
                        &location,
                        &[("min", *min), ("max", *max), ("nominal", *nominal)],
                    );
                    check_range(p, &location, *min, *max, None);
                }
                SimpleTypeKind::Integer { min, max } => check_range(p, &location, *min, *max, None),
                SimpleTypeKind::Boolean | SimpleTypeKind::String => {}
                SimpleTypeKind::Enumeration { items } => {
                    if items.is_empty() {
                        p.push(&location, "enumeration has no items");
                    }
                    let mut item_names = HashSet::new();
                    let mut values = HashSet::new();
                    for item in items {
                        if !item_names.insert(item.name.as_str()) {
                            p.push(
                                &location,
                                format!("item name \"{}\" is used twice", item.name),
                            );
                        }
                        if !values.insert(item.value) {
                            p.push(
                                &location,
                                format!("item value {} is used twice", item.value),
                            );
                        }
                    }
                }
            }
        }
    }

    fn check_variables(&self, p: &mut Problems) {
        if self.model_variables.is_empty() {
            p.push("ModelVariables", "must contain at least one ScalarVariable");
        }
        let structured = self.variable_naming_convention.as_deref() == Some("structured");
        let mut names = HashSet::new();
        let mut value_references: HashMap<(BaseType, u32), &str> = HashMap::new();
        let mut independent: Option<&str> = None;
        for v in &self.model_variables {
            let at = v.name.as_str();
            if !names.insert(at) {
                p.push(at, "variable name is not unique");
            }
            if structured {
                if !is_structured_name(&v.name) {
                    p.push(
                        at,
                        "not a legal name for variableNamingConvention=\"structured\"",
                    );
                }
            } else if let Some(problem) = flat_name_problem(&v.name) {
                p.push(at, problem);
            }
            let key = (v.value.base_type(), v.value_reference);
            if let Some(other) = value_references.insert(key, at) {
                p.push(
                    at,
                    format!(
                        "valueReference {} is also used by {other} (same base type)",
                        v.value_reference
                    ),
                );
            }
            if v.causality == Causality::Independent {
                if let Some(first) = independent {
                    p.push(
                        at,
                        format!("second independent variable (the first is {first})"),
                    );
                }
                independent = Some(at);
                if v.value.base_type() != BaseType::Real {
                    p.push(at, "the independent variable must be of type Real");
                }
            }
            self.check_variable(p, v);
        }
    }

    fn check_variable(&self, p: &mut Problems, v: &ScalarVariable) {
        let at = v.name.as_str();
        if !matches!(v.value, VariableValue::Real { .. })
            && v.variability == Variability::Continuous
        {
            p.push(
                at,
                format!(
                    "type {} must not have variability=\"continuous\"",
                    v.value.type_name()
                ),
            );
        }
        if !is_legal_combination(v.causality, v.variability, None) {
            p.push(
                at,
                format!(
                    "causality=\"{}\" with variability=\"{}\" is not allowed",
                    v.causality, v.variability
                ),
            );
        } else if let Some(initial) = v.initial
            && !is_legal_combination(v.causality, v.variability, Some(initial))
        {
            let reason = if matches!(v.causality, Causality::Input | Causality::Independent) {
                format!(
                    "initial must not be given for causality=\"{}\"",
                    v.causality
                )
            } else {
                format!(
                    "initial=\"{initial}\" is not allowed with causality=\"{}\" and variability=\"{}\"",
                    v.causality, v.variability
                )
            };
            p.push(at, reason);
        }
        let initial = v.effective_initial();
        let start_required = matches!(initial, Some(Initial::Exact | Initial::Approx))
            || matches!(v.causality, Causality::Input | Causality::Parameter)
            || v.variability == Variability::Constant;
        let start_forbidden =
            initial == Some(Initial::Calculated) || v.causality == Causality::Independent;
        if start_forbidden && v.value.has_start() {
            let why = if v.causality == Causality::Independent {
                "causality=\"independent\""
            } else {
                "initial=\"calculated\""
            };
            p.push(at, format!("a start value is not allowed with {why}"));
        } else if start_required && !v.value.has_start() {
            p.push(
                at,
                "a start value is required (initial exact/approx, input, parameter or constant)",
            );
        }
        self.check_declared_type(p, v);
        match &v.value {
            VariableValue::Real {
                declared_type,
                unit,
                display_unit,
                min,
                max,
                nominal,
                start,
                derivative,
                ..
            } => {
                let declared = declared_type
                    .as_deref()
                    .and_then(|t| self.simple_type(t))
                    .map(|t| &t.kind);
                let (type_unit, type_display, type_min, type_max) = match declared {
                    Some(SimpleTypeKind::Real {
                        unit,
                        display_unit,
                        min,
                        max,
                        ..
                    }) => (unit.as_deref(), display_unit.as_deref(), *min, *max),
                    _ => (None, None, None, None),
                };
                let unit = unit.as_deref().or(type_unit);
                let display_unit = display_unit.as_deref().or(type_display);
                self.check_unit_reference(p, at, unit, display_unit);
                check_finite(
                    p,
                    at,
                    &[
                        ("min", *min),
                        ("max", *max),
                        ("nominal", *nominal),
                        ("start", *start),
                    ],
                );
                check_range(p, at, min.or(type_min), max.or(type_max), *start);
                if let Some(state) = derivative {
                    match self.variable(*state) {
                        None => p.push(
                            at,
                            format!("derivative={state} is not a ScalarVariable index"),
                        ),
                        Some(s) if !matches!(s.value, VariableValue::Real { .. }) => {
                            p.push(
                                at,
                                format!(
                                    "derivative={state} refers to {}, which is not Real",
                                    s.name
                                ),
                            );
                        }
                        Some(s) if s.name == v.name => {
                            p.push(at, "derivative refers to the variable itself")
                        }
                        Some(_) => {}
                    }
                }
            }
            VariableValue::Integer {
                declared_type,
                min,
                max,
                start,
            } => {
                let (type_min, type_max) = match declared_type
                    .as_deref()
                    .and_then(|t| self.simple_type(t))
                    .map(|t| &t.kind)
                {
                    Some(SimpleTypeKind::Integer { min, max }) => (*min, *max),
                    _ => (None, None),
                };
                check_range(p, at, min.or(type_min), max.or(type_max), *start);
            }
            VariableValue::Enumeration {
                declared_type,
                min,
                max,
                start,
            } => {
                check_range(p, at, *min, *max, *start);
                if let (Some(start), Some(SimpleTypeKind::Enumeration { items })) =
                    (start, self.simple_type(declared_type).map(|t| &t.kind))
                    && !items.iter().any(|i| i.value == *start)
                {
                    p.push(
                        at,
                        format!("start={start} is not the value of an item of {declared_type}"),
                    );
                }
            }
            VariableValue::Boolean { .. } | VariableValue::String { .. } => {}
        }
    }

    fn check_declared_type(&self, p: &mut Problems, v: &ScalarVariable) {
        let Some(name) = v.value.declared_type() else {
            return;
        };
        let Some(t) = self.simple_type(name) else {
            p.push(
                &v.name,
                format!("declaredType \"{name}\" is not defined in TypeDefinitions"),
            );
            return;
        };
        let kind = match t.kind {
            SimpleTypeKind::Real { .. } => "Real",
            SimpleTypeKind::Integer { .. } => "Integer",
            SimpleTypeKind::Boolean => "Boolean",
            SimpleTypeKind::String => "String",
            SimpleTypeKind::Enumeration { .. } => "Enumeration",
        };
        if kind != v.value.type_name() {
            p.push(
                &v.name,
                format!(
                    "declaredType \"{name}\" is a {kind} type but the variable is {}",
                    v.value.type_name()
                ),
            );
        }
    }

    fn check_model_structure(&self, p: &mut Problems) {
        let ms = &self.model_structure;
        let n = self.model_variables.len();
        for (list, unknowns) in [
            ("Outputs", &ms.outputs),
            ("Derivatives", &ms.derivatives),
            ("InitialUnknowns", &ms.initial_unknowns),
        ] {
            let location = format!("ModelStructure/{list}");
            for u in unknowns {
                check_unknown(p, &location, u, n, list == "InitialUnknowns");
            }
        }

        const OUTPUTS: &str = "ModelStructure/Outputs";
        let mut listed = HashSet::new();
        for u in &ms.outputs {
            if !listed.insert(u.index) {
                p.push(OUTPUTS, format!("index {} is listed twice", u.index));
            }
            if let Some(v) = self.variable(u.index)
                && v.causality != Causality::Output
            {
                p.push(
                    OUTPUTS,
                    format!("index {} ({}) is not an output", u.index, v.name),
                );
            }
        }
        for (i, v) in self.model_variables.iter().enumerate() {
            let listed_here = u32::try_from(i + 1).is_ok_and(|index| listed.contains(&index));
            if v.causality == Causality::Output && !listed_here {
                p.push(
                    OUTPUTS,
                    format!("output {} (index {}) is not listed", v.name, i + 1),
                );
            }
        }

        for u in &ms.derivatives {
            if let Some(v) = self.variable(u.index)
                && !matches!(
                    v.value,
                    VariableValue::Real {
                        derivative: Some(_),
                        ..
                    }
                )
            {
                p.push(
                    "ModelStructure/Derivatives",
                    format!("{} (index {}) has no derivative attribute", v.name, u.index),
                );
            }
        }

        let expected = self.expected_initial_unknowns();
        let actual: Vec<u32> = ms.initial_unknowns.iter().map(|u| u.index).collect();
        if actual != expected {
            let mut actual_set = actual.clone();
            actual_set.sort_unstable();
            actual_set.dedup();
            let message = if actual_set == expected {
                "entries must be sorted by index and unique".to_owned()
            } else {
                format!("must list exactly the indices {expected:?} but lists {actual:?}")
            };
            p.push("ModelStructure/InitialUnknowns", message);
        }
    }
}

fn check_unknown(p: &mut Problems, location: &str, u: &Unknown, n: usize, initial_unknown: bool) {
    let in_range = |i: u32| usize::try_from(i).is_ok_and(|i| (1..=n).contains(&i));
    if !in_range(u.index) {
        p.push(
            location,
            format!("index {} is not a ScalarVariable index (1..={n})", u.index),
        );
    }
    if let Some(dependencies) = &u.dependencies {
        for d in dependencies.iter().filter(|d| !in_range(**d)) {
            p.push(
                location,
                format!(
                    "index {}: dependency {d} is not a ScalarVariable index (1..={n})",
                    u.index
                ),
            );
        }
    }
    if let Some(kinds) = &u.dependencies_kind {
        match &u.dependencies {
            None => p.push(
                location,
                format!(
                    "index {}: dependenciesKind is given without dependencies",
                    u.index
                ),
            ),
            Some(d) if d.len() != kinds.len() => p.push(
                location,
                format!(
                    "index {}: {} dependencies but {} dependenciesKind entries",
                    u.index,
                    d.len(),
                    kinds.len()
                ),
            ),
            Some(_) => {}
        }
        let allowed: &[&str] = if initial_unknown {
            &["dependent", "constant"]
        } else {
            &["dependent", "constant", "fixed", "tunable", "discrete"]
        };
        for k in kinds.iter().filter(|k| !allowed.contains(&k.as_str())) {
            p.push(
                location,
                format!(
                    "index {}: dependenciesKind \"{k}\" is not one of {allowed:?}",
                    u.index
                ),
            );
        }
    }
}

fn check_finite(p: &mut Problems, location: &str, values: &[(&str, Option<f64>)]) {
    for (name, value) in values {
        if value.is_some_and(|v| !v.is_finite()) {
            p.push(
                location,
                format!("{name} is not finite (NaN/INF are not allowed)"),
            );
        }
    }
}

fn check_range<T: PartialOrd + fmt::Display + Copy>(
    p: &mut Problems,
    location: &str,
    min: Option<T>,
    max: Option<T>,
    start: Option<T>,
) {
    if let (Some(min), Some(max)) = (min, max)
        && min > max
    {
        p.push(location, format!("min {min} is greater than max {max}"));
    }
    if let Some(start) = start
        && (min.is_some_and(|min| start < min) || max.is_some_and(|max| start > max))
    {
        p.push(location, format!("start {start} is outside [min, max]"));
    }
}

/// `YYYY-MM-DDThh:mm:ss[.f+][Z|±hh:mm]`, the xs:dateTime lexical form.
fn is_xs_date_time(s: &str) -> bool {
    let b = s.as_bytes();
    let digits = |range: std::ops::Range<usize>| {
        b.get(range)
            .is_some_and(|d| d.iter().all(u8::is_ascii_digit))
    };
    let at = |i: usize, c: u8| b.get(i) == Some(&c);
    if !(digits(0..4)
        && at(4, b'-')
        && digits(5..7)
        && at(7, b'-')
        && digits(8..10)
        && at(10, b'T'))
    {
        return false;
    }
    if !(digits(11..13) && at(13, b':') && digits(14..16) && at(16, b':') && digits(17..19)) {
        return false;
    }
    let mut i = 19;
    if at(i, b'.') {
        let start = i + 1;
        i = start;
        while b.get(i).is_some_and(u8::is_ascii_digit) {
            i += 1;
        }
        if i == start {
            return false;
        }
    }
    match b.get(i) {
        None => true,
        Some(b'Z') => i + 1 == b.len(),
        Some(b'+' | b'-') => {
            digits(i + 1..i + 3) && at(i + 3, b':') && digits(i + 4..i + 6) && i + 6 == b.len()
        }
        Some(_) => false,
    }
}

#[cfg(test)]
mod tests {
    use super::is_xs_date_time;

    #[test]
    fn date_time_forms() {
        for ok in [
            "2025-01-01T00:00:00Z",
            "2025-01-01T00:00:00",
            "2025-01-01T10:00:00.123+01:00",
            "2025-01-01T10:00:00-05:30",
        ] {
            assert!(is_xs_date_time(ok), "{ok}");
        }
        for bad in [
            "2024-01-01 10:00",
            "2025-01-01",
            "2025-01-01T00:00:00.Z",
            "2025-01-01T00:00:00+0100",
            "2025-01-01T00:00:00Zx",
        ] {
            assert!(!is_xs_date_time(bad), "{bad}");
        }
    }
}
