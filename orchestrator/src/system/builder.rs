//! The builder: components, start values and connections by name (from code or from a
//! [`SystemSpec`]), resolved once into the indices and value references of a [`System`].

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use fmi2_import::{FmiError, LogSink, fmi2Status};
use model_description::{
    BaseType, Causality, EnumItem, Initial, ModelDescription, ScalarVariable, SimpleTypeKind, Unit,
    Variability, VariableValue,
};

use super::{Component, Connection, NonFinite, Parameter, System, UnitConversion};
use crate::error::{BuildError, FmuError};
use crate::fmu::{Fmu, LogLevel, StderrLog, VariableInfo};
use crate::remote::{HostOptions, Placement};
use crate::slave::{Slave, value_type_name};
use crate::spec::{ExperimentSpec, Origin, ParameterSpec, SystemSpec, Value};
use crate::units::{UnitMatch, match_units, unit_of, value_in_unit};

/// Where a component's FMU comes from: a file (opened once per distinct path) or an FMU already
/// opened (shared, e.g. across the systems of a parameter sweep).
#[derive(Debug, Clone)]
pub enum FmuSource {
    /// An `.fmu` file.
    Path(PathBuf),
    /// An opened FMU.
    Loaded(Arc<Fmu>),
}

impl From<&str> for FmuSource {
    fn from(path: &str) -> Self {
        Self::Path(PathBuf::from(path))
    }
}

impl From<&Path> for FmuSource {
    fn from(path: &Path) -> Self {
        Self::Path(path.to_path_buf())
    }
}

impl From<PathBuf> for FmuSource {
    fn from(path: PathBuf) -> Self {
        Self::Path(path)
    }
}

impl From<&PathBuf> for FmuSource {
    fn from(path: &PathBuf) -> Self {
        Self::Path(path.clone())
    }
}

impl From<Arc<Fmu>> for FmuSource {
    fn from(fmu: Arc<Fmu>) -> Self {
        Self::Loaded(fmu)
    }
}

impl From<&Arc<Fmu>> for FmuSource {
    fn from(fmu: &Arc<Fmu>) -> Self {
        Self::Loaded(Arc::clone(fmu))
    }
}

#[derive(Debug)]
struct ComponentDecl {
    name: String,
    source: FmuSource,
    /// [`ComponentSpec::shown_as`](crate::spec::ComponentSpec).
    shown_as: Option<String>,
    decimation: u32,
    origin: Option<Origin>,
}

#[derive(Debug)]
enum ParameterValue {
    Typed(Value),
    /// Text to be parsed according to the variable's type (command-line `--param`).
    Text(String),
}

#[derive(Debug)]
struct ParameterDecl {
    reference: Reference,
    value: ParameterValue,
    /// The unit a Real value is given in, if not the variable's own.
    unit: Option<Unit>,
    origin: Option<Origin>,
}

/// `instance.variable` as one string, or already split (from a [`SystemSpec`]).
#[derive(Debug, Clone)]
enum Reference {
    Dotted(String),
    Split(String, String),
}

impl Reference {
    fn text(&self) -> String {
        match self {
            Self::Dotted(text) => text.clone(),
            Self::Split(component, variable) => format!("{component}.{variable}"),
        }
    }
}

#[derive(Debug)]
struct ConnectionDecl {
    from: Reference,
    to: Reference,
    origin: Option<Origin>,
}

/// Builds a [`System`]; nothing is opened or checked before [`SystemBuilder::build`].
///
/// ```no_run
/// use orchestrator::{SystemBuilder, Value};
/// # fn main() -> Result<(), orchestrator::BuildError> {
/// let system = SystemBuilder::new()
///     .component("source", "source.fmu")
///     .component("gain", "gain.fmu")
///     .decimation(2)
///     .parameter("gain.k", Value::Real(2.0))
///     .connect("source.y", "gain.u")
///     .build()?;
/// # Ok(()) }
/// ```
pub struct SystemBuilder {
    name: String,
    components: Vec<ComponentDecl>,
    parameters: Vec<ParameterDecl>,
    connections: Vec<ConnectionDecl>,
    experiment: ExperimentSpec,
    log: Arc<dyn LogSink>,
    logging_on: bool,
    order: Option<Vec<String>>,
    non_finite: NonFinite,
    /// Placements by component name (`None`: every component not named).
    placements: Vec<(Option<String>, Placement)>,
    host_options: HostOptions,
}

impl std::fmt::Debug for SystemBuilder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SystemBuilder")
            .field("name", &self.name)
            .field("components", &self.components)
            .field("connections", &self.connections)
            .finish_non_exhaustive()
    }
}

impl Default for SystemBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl SystemBuilder {
    /// An empty system called `system`; FMU messages of level warning and above go to stderr.
    pub fn new() -> Self {
        Self {
            name: "system".to_owned(),
            components: Vec::new(),
            parameters: Vec::new(),
            connections: Vec::new(),
            experiment: ExperimentSpec::default(),
            log: Arc::new(StderrLog {
                level: LogLevel::Warning,
            }),
            logging_on: false,
            order: None,
            non_finite: NonFinite::Error,
            placements: Vec::new(),
            host_options: HostOptions::default(),
        }
    }

    /// The builder of a system read from a file; errors will name the spec's origins.
    pub fn from_spec(spec: &SystemSpec) -> Self {
        let mut builder = Self::new().name(&spec.name);
        builder.experiment = spec.experiment;
        for component in &spec.components {
            if component.placement != Placement::InProcess {
                builder
                    .placements
                    .push((Some(component.name.clone()), component.placement.clone()));
            }
            builder.components.push(ComponentDecl {
                name: component.name.clone(),
                source: FmuSource::Path(component.source.clone()),
                shown_as: component.shown_as.clone(),
                decimation: component.decimation,
                origin: Some(component.origin.clone()),
            });
            for parameter in &component.parameters {
                builder = builder.parameter_spec(&component.name, parameter);
            }
        }
        for connection in &spec.connections {
            builder.connections.push(ConnectionDecl {
                from: Reference::Split(connection.from.0.clone(), connection.from.1.clone()),
                to: Reference::Split(connection.to.0.clone(), connection.to.1.clone()),
                origin: Some(connection.origin.clone()),
            });
        }
        builder
    }

    /// Sets the system name.
    pub fn name(mut self, name: &str) -> Self {
        name.clone_into(&mut self.name);
        self
    }

    /// Adds a component (an instance of an FMU) called `name`.
    pub fn component(mut self, name: &str, fmu: impl Into<FmuSource>) -> Self {
        self.components.push(ComponentDecl {
            name: name.to_owned(),
            source: fmu.into(),
            shown_as: None,
            decimation: 1,
            origin: None,
        });
        self
    }

    /// Sets the decimation of the component added last: it steps every `factor` base steps with
    /// a step of `factor * h`. Ignored if no component was added yet.
    pub fn decimation(mut self, factor: u32) -> Self {
        if let Some(last) = self.components.last_mut() {
            last.decimation = factor;
        }
        self
    }

    /// A start value, applied before initialization: `reference` is `instance.variable`.
    pub fn parameter(mut self, reference: &str, value: Value) -> Self {
        self.parameters.push(ParameterDecl {
            reference: Reference::Dotted(reference.to_owned()),
            value: ParameterValue::Typed(value),
            unit: None,
            origin: None,
        });
        self
    }

    /// A start value of component `component` as a system description gives it: in its unit
    /// (converted to the variable's, or refused when it cannot be) and with its origin for
    /// messages.
    pub fn parameter_spec(mut self, component: &str, parameter: &ParameterSpec) -> Self {
        self.parameters.push(ParameterDecl {
            reference: Reference::Split(component.to_owned(), parameter.variable.clone()),
            value: ParameterValue::Typed(parameter.value.clone()),
            unit: parameter.unit.clone(),
            origin: Some(parameter.origin.clone()),
        });
        self
    }

    /// A start value given as text, parsed by the variable's type (`1.5`, `3`, `true`/`false`/
    /// `1`/`0`, any text for strings). For an Enumeration variable the text is an item name of
    /// its declared type (`FF_geo`) or the integer value of an item; anything else is refused
    /// with the list of valid items.
    pub fn parameter_text(mut self, reference: &str, text: &str) -> Self {
        self.parameters.push(ParameterDecl {
            reference: Reference::Dotted(reference.to_owned()),
            value: ParameterValue::Text(text.to_owned()),
            unit: None,
            origin: None,
        });
        self
    }

    /// Connects output `from` to input `to` (both `instance.variable`).
    pub fn connect(mut self, from: &str, to: &str) -> Self {
        self.connections.push(ConnectionDecl {
            from: Reference::Dotted(from.to_owned()),
            to: Reference::Dotted(to.to_owned()),
            origin: None,
        });
        self
    }

    /// An explicit Gauss-Seidel step order: every component by name, each exactly once (checked
    /// by [`SystemBuilder::build`]). Gauss-Seidel then steps in this order instead of computing
    /// one, and refuses it (when the simulation is created) if it steps a component before the
    /// producer of a direct-feedthrough output connected to it. Jacobi ignores it.
    pub fn order(mut self, components: &[&str]) -> Self {
        self.order = Some(components.iter().map(|&name| name.to_owned()).collect());
        self
    }

    /// Sets the default experiment (start, stop, step) of the system.
    pub fn experiment(mut self, experiment: ExperimentSpec) -> Self {
        self.experiment = experiment;
        self
    }

    /// Where FMU log messages go (default: [`StderrLog`] at [`LogLevel::Warning`]).
    pub fn log(mut self, sink: Arc<dyn LogSink>) -> Self {
        self.log = sink;
        self
    }

    /// What a published NaN or infinite output does (default [`NonFinite::Error`]); see
    /// [`System::set_on_non_finite`].
    pub fn on_non_finite(mut self, mode: NonFinite) -> Self {
        self.non_finite = mode;
        self
    }

    /// Where component `name` runs (default [`Placement::InProcess`]): in a host process of its
    /// own or on a remote host (see [`crate::remote`]). It is a component like any other; a
    /// name that is not a component is refused by [`build`](Self::build).
    pub fn placement(mut self, name: &str, placement: Placement) -> Self {
        self.placements.push((Some(name.to_owned()), placement));
        self
    }

    /// Where every component not given its own [`placement`](Self::placement) runs.
    pub fn default_placement(mut self, placement: Placement) -> Self {
        self.placements.push((None, placement));
        self
    }

    /// How hosted components are started and reached (host program, token, frame limit).
    pub fn host_options(mut self, options: HostOptions) -> Self {
        self.host_options = options;
        self
    }

    /// The placement of `name`: its own, else the default, else in-process.
    fn placement_of(&self, name: &str) -> Placement {
        let own = self
            .placements
            .iter()
            .rev()
            .find(|(n, _)| n.as_deref() == Some(name));
        let default = self.placements.iter().rev().find(|(n, _)| n.is_none());
        own.or(default)
            .map(|(_, placement)| placement.clone())
            .unwrap_or_default()
    }

    /// The `loggingOn` argument of `fmi2Instantiate` (default `false`).
    pub fn fmu_logging(mut self, on: bool) -> Self {
        self.logging_on = on;
        self
    }

    /// Opens the FMUs (each distinct file once), instantiates the components and resolves every
    /// name to an index or value reference.
    pub fn build(self) -> Result<System, BuildError> {
        if self.components.is_empty() {
            return Err(BuildError::Empty);
        }
        for (name, _) in &self.placements {
            if let Some(name) = name
                && !self.components.iter().any(|c| &c.name == name)
            {
                return Err(BuildError::UnknownComponent {
                    reference: name.clone(),
                    hint: hint(name, self.components.iter().map(|c| c.name.clone())),
                    origin: None,
                });
            }
        }
        let mut index: HashMap<&str, usize> = HashMap::new();
        let mut opened: HashMap<PathBuf, Arc<Fmu>> = HashMap::new();
        let mut components = Vec::with_capacity(self.components.len());
        for (position, decl) in self.components.iter().enumerate() {
            if index.insert(decl.name.as_str(), position).is_some() {
                return Err(BuildError::DuplicateComponent {
                    component: decl.name.clone(),
                    origin: decl.origin.clone(),
                });
            }
            if decl.decimation == 0 {
                return Err(BuildError::InvalidDecimation {
                    component: decl.name.clone(),
                    origin: decl.origin.clone(),
                });
            }
            let fmu = match &decl.source {
                FmuSource::Loaded(fmu) => Arc::clone(fmu),
                FmuSource::Path(path) => {
                    let key = path.canonicalize().unwrap_or_else(|_| path.clone());
                    match opened.get(&key) {
                        Some(fmu) => Arc::clone(fmu),
                        None => {
                            // Loaded below only if an in-process instance needs it.
                            let fmu = Fmu::open_unloaded_as(path, decl.shown_as.as_deref())
                                .map_err(|source| BuildError::Fmu {
                                    component: decl.name.clone(),
                                    origin: decl.origin.clone(),
                                    source,
                                })?;
                            opened.insert(key, Arc::clone(&fmu));
                            fmu
                        }
                    }
                }
            };
            let placement = self.placement_of(&decl.name);
            let mut claim = None;
            let fmu = if placement == Placement::InProcess && fmu.once_per_process() {
                match fmu.claim() {
                    Some(held) => {
                        claim = Some(held);
                        fmu
                    }
                    None => {
                        // Another instance in this process holds the library: this one runs
                        // from a copy of the FMU (a library loaded from another file has global
                        // state of its own), as FMI 2.0 sec. 4.3.1 asks for such FMUs.
                        let copy = fmu.open_copy().map_err(|source| BuildError::Fmu {
                            component: decl.name.clone(),
                            origin: decl.origin.clone(),
                            source,
                        })?;
                        self.log.log(
                            &decl.name,
                            fmi2Status::fmi2OK,
                            "once per process",
                            &format!(
                                "{} can be instantiated only once per process and another \
                                 instance has it; this one runs from a copy of its own",
                                fmu.shown().display()
                            ),
                        );
                        claim = copy.claim();
                        copy
                    }
                }
            } else {
                fmu
            };
            if placement == Placement::InProcess {
                fmu.load().map_err(|source| BuildError::Fmu {
                    component: decl.name.clone(),
                    origin: decl.origin.clone(),
                    source,
                })?;
            }
            let slave = Slave::instantiate_at(
                &fmu,
                &decl.name,
                Arc::clone(&self.log),
                self.logging_on,
                &placement,
                &self.host_options,
            )
            .map_err(|source| match source {
                // A host that cannot load the library: the same error as loading it here.
                FmiError::Load { .. } => BuildError::Fmu {
                    component: decl.name.clone(),
                    origin: decl.origin.clone(),
                    source: FmuError::Load(source),
                },
                source => BuildError::Instantiate {
                    component: decl.name.clone(),
                    fmu: fmu.shown().to_path_buf(),
                    origin: decl.origin.clone(),
                    source,
                },
            })?;
            components.push(Component::new(slave, claim, decl.decimation));
        }

        let resolver = Resolver {
            index: &index,
            components: &components,
        };
        let mut parameters = Vec::with_capacity(self.parameters.len());
        for decl in &self.parameters {
            let (component, info) = resolver.resolve(&decl.reference, &decl.origin)?;
            let description = components[component].slave.fmu().description();
            let invalid = |detail: String| BuildError::InvalidParameter {
                reference: decl.reference.text(),
                detail,
                origin: decl.origin.clone(),
            };
            components[component]
                .slave
                .fmu()
                .settable(info.index)
                .map_err(invalid)?;
            let items = enumeration_items(description, info.index);
            let mut value = typed_value(&decl.value, info.base_type, items).map_err(invalid)?;
            if let (Some(unit), Value::Real(x)) = (&decl.unit, &mut value) {
                let variable = &description.model_variables[info.index];
                let to = unit_of(description, variable);
                if let Some(conversion) = value_in_unit(unit, description, to).map_err(invalid)? {
                    *x = conversion.apply(*x);
                }
            }
            // Refused here (exit 2) rather than passed on for the FMU to fail with.
            if let Value::Real(x) = value
                && !x.is_finite()
            {
                return Err(invalid(format!("the value {x} is not finite")));
            }
            parameters.push(Parameter {
                component,
                vr: info.vr,
                reference: resolver.full_name(component, info.index),
                value,
            });
        }

        let mut connections: Vec<Connection> = Vec::with_capacity(self.connections.len());
        let mut conversions: Vec<UnitConversion> = Vec::new();
        let mut connected_inputs: HashSet<(usize, usize)> = HashSet::new();
        for decl in &self.connections {
            let (connection, units) = resolver.connection(decl)?;
            if !connected_inputs.insert((connection.dst, connection.dst_var)) {
                return Err(BuildError::DuplicateInput {
                    input: decl.to.text(),
                    origin: decl.origin.clone(),
                });
            }
            let described = || {
                format!(
                    "{}{} -> {}",
                    crate::error::at(&decl.origin),
                    resolver.full_name(connection.src, connection.src_var),
                    resolver.full_name(connection.dst, connection.dst_var)
                )
            };
            match units {
                UnitMatch::Same => {}
                UnitMatch::Convert { conversion, text } => {
                    let message = format!("{}: converted {text}", described());
                    self.log
                        .log(&self.name, fmi2Status::fmi2Warning, "units", &message);
                    conversions.push(UnitConversion {
                        connection: connections.len(),
                        conversion,
                        text: message,
                    });
                }
                UnitMatch::Undefined { text } => {
                    let message = format!("{}: {text}", described());
                    self.log
                        .log(&self.name, fmi2Status::fmi2Warning, "units", &message);
                }
            }
            connections.push(connection);
        }

        let order = match &self.order {
            None => None,
            Some(names) => Some(resolve_order(names, &index)?),
        };

        let mut system = System::new(
            self.name,
            components,
            connections,
            conversions,
            parameters,
            self.experiment,
            order,
            self.order.unwrap_or_default(),
        );
        system.set_on_non_finite(self.non_finite);
        Ok(system)
    }
}

/// Whether a start value may be given to `variable`: the FMI rules for setting a variable
/// before initialization (fmi2SetXXX in Instantiated or Initialization Mode) are that it is an
/// input, or not constant with `initial` exact or approx (parameters, fixed or tunable, are
/// exact). An output computed by the FMU, the independent variable (time) or a constant
/// cannot be set; passing it on made the FMU fail the run (exit 3) instead of naming the
/// variable.
pub(crate) fn settable(variable: &ScalarVariable) -> Result<(), String> {
    if variable.causality == Causality::Independent {
        return Err("it is the independent variable (time), which the master sets".to_owned());
    }
    if variable.variability == Variability::Constant {
        return Err("it is a constant".to_owned());
    }
    if variable.causality == Causality::Input {
        return Ok(());
    }
    match variable.effective_initial() {
        Some(Initial::Exact | Initial::Approx) => Ok(()),
        _ => Err(format!(
            "it is {} {} variable the FMU calculates (initial = calculated): only parameters, \
             inputs and variables with a start value can be set",
            if variable.causality == Causality::Output {
                "an"
            } else {
                "a"
            },
            variable.causality.as_str()
        )),
    }
}

/// The items of the Enumeration type of variable `index` (0-based), if it is an Enumeration
/// variable whose declared type is defined.
fn enumeration_items(description: &ModelDescription, index: usize) -> Option<&[EnumItem]> {
    let variable = description.model_variables.get(index)?;
    let VariableValue::Enumeration { declared_type, .. } = &variable.value else {
        return None;
    };
    match &description.simple_type(declared_type)?.kind {
        SimpleTypeKind::Enumeration { items } => Some(items),
        _ => None,
    }
}

/// Component names to indices: every component exactly once.
fn resolve_order(names: &[String], index: &HashMap<&str, usize>) -> Result<Vec<usize>, BuildError> {
    let invalid = |detail: String| BuildError::InvalidOrder {
        order: names.to_vec(),
        detail,
    };
    let mut seen = vec![false; index.len()];
    let mut order = Vec::with_capacity(names.len());
    for name in names {
        let Some(&c) = index.get(name.as_str()) else {
            let mut known: Vec<&str> = index.keys().copied().collect();
            known.sort_unstable();
            return Err(invalid(format!(
                "`{name}` is not a component (components: {})",
                known.join(", ")
            )));
        };
        if std::mem::replace(&mut seen[c], true) {
            return Err(invalid(format!("`{name}` is listed twice")));
        }
        order.push(c);
    }
    let mut missing: Vec<&str> = index
        .iter()
        .filter(|&(_, &c)| !seen[c])
        .map(|(&name, _)| name)
        .collect();
    if !missing.is_empty() {
        missing.sort_unstable();
        return Err(invalid(format!(
            "every component must be listed; missing: {}",
            missing.join(", ")
        )));
    }
    Ok(order)
}

/// An enumeration value given as an item name or as the integer value of an item.
fn enumeration_value(text: &str, items: &[EnumItem]) -> Result<Value, String> {
    let found = items.iter().find(|item| item.name == text).or_else(|| {
        let value = text.parse::<i32>().ok()?;
        items.iter().find(|item| item.value == value)
    });
    match found {
        Some(item) => Ok(Value::Integer(item.value)),
        None => Err(format!(
            "`{text}` is not an item of the enumeration; valid items: {}",
            items
                .iter()
                .map(|item| format!("{} ({})", item.name, item.value))
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// Whether `text` is a value variable `index` of `description` (of `base_type`) takes, as the
/// build reads it: a number of its type, a Boolean, an enumeration item, finite. The check a
/// sweep makes of every set before its first run (a typo in one would otherwise be one failed
/// run among millions, with the exit code of an FMU failure).
pub(crate) fn check_text_value(
    description: &ModelDescription,
    index: usize,
    base_type: BaseType,
    text: &str,
) -> Result<(), String> {
    let items = enumeration_items(description, index);
    match typed_value(&ParameterValue::Text(text.to_owned()), base_type, items)? {
        Value::Real(x) if !x.is_finite() => Err(format!("the value {x} is not finite")),
        _ => Ok(()),
    }
}

/// `value` as a value of a variable of `base_type`; `items` are the enumeration items if the
/// variable is an Enumeration (item names are accepted for it, given as text or as a String).
fn typed_value(
    value: &ParameterValue,
    base_type: BaseType,
    items: Option<&[EnumItem]>,
) -> Result<Value, String> {
    if let Some(items) = items {
        match value {
            ParameterValue::Text(text) => return enumeration_value(text.trim(), items),
            ParameterValue::Typed(Value::String(text)) => return enumeration_value(text, items),
            ParameterValue::Typed(_) => {}
        }
    }
    match value {
        ParameterValue::Typed(value) => match (base_type, value) {
            (BaseType::Real, Value::Real(_))
            | (BaseType::Integer, Value::Integer(_))
            | (BaseType::Boolean, Value::Boolean(_))
            | (BaseType::String, Value::String(_)) => Ok(value.clone()),
            (BaseType::Real, Value::Integer(i)) => Ok(Value::Real(f64::from(*i))),
            (expected, given) => Err(format!(
                "the variable is {expected:?} but the value is {}",
                value_type_name(given)
            )),
        },
        ParameterValue::Text(text) => {
            let text = text.trim();
            match base_type {
                BaseType::Real => text
                    .parse::<f64>()
                    .map(Value::Real)
                    .map_err(|_| format!("`{text}` is not a Real number")),
                BaseType::Integer => text
                    .parse::<i32>()
                    .map(Value::Integer)
                    .map_err(|_| format!("`{text}` is not an Integer")),
                BaseType::Boolean => match text {
                    "true" | "1" => Ok(Value::Boolean(true)),
                    "false" | "0" => Ok(Value::Boolean(false)),
                    _ => Err(format!("`{text}` is not a Boolean (true/false/1/0)")),
                },
                BaseType::String => Ok(Value::String(text.to_owned())),
            }
        }
    }
}

struct Resolver<'a> {
    index: &'a HashMap<&'a str, usize>,
    components: &'a [Component],
}

impl Resolver<'_> {
    /// `instance.variable` → (component index, variable). Variable names may contain dots, so
    /// every dot is tried as the separator, left to right. In a system of one component, the
    /// variable name alone is accepted too.
    fn resolve(
        &self,
        reference: &Reference,
        origin: &Option<Origin>,
    ) -> Result<(usize, VariableInfo), BuildError> {
        let lookup = |component: &str, variable: &str| {
            let position = *self.index.get(component)?;
            let info = self.components[position].slave.fmu().variable(variable);
            Some((position, info))
        };
        let unknown_variable = |position: usize, variable: &str| BuildError::UnknownVariable {
            component: self.components[position].slave.name().to_owned(),
            variable: variable.to_owned(),
            hint: self.components[position]
                .slave
                .fmu()
                .missing_variable_hint(variable),
            origin: origin.clone(),
        };
        let single = (self.components.len() == 1).then_some(0);
        match reference {
            Reference::Split(component, variable) => match lookup(component, variable) {
                Some((position, Some(info))) => Ok((position, info)),
                Some((position, None)) => Err(unknown_variable(position, variable)),
                None => Err(BuildError::UnknownComponent {
                    reference: reference.text(),
                    hint: hint(
                        component,
                        self.components.iter().map(|c| c.slave.name().to_owned()),
                    ),
                    origin: origin.clone(),
                }),
            },
            Reference::Dotted(text) => {
                let mut first_known: Option<(usize, &str)> = None;
                for (dot, _) in text.match_indices('.') {
                    let (component, variable) = (&text[..dot], &text[dot + 1..]);
                    match lookup(component, variable) {
                        Some((position, Some(info))) => return Ok((position, info)),
                        Some((position, None)) if first_known.is_none() => {
                            first_known = Some((position, variable));
                        }
                        _ => {}
                    }
                }
                if let Some(only) = single
                    && first_known.is_none()
                {
                    // The variable name without the component's.
                    return match self.components[only].slave.fmu().variable(text) {
                        Some(info) => Ok((only, info)),
                        None => Err(unknown_variable(only, text)),
                    };
                }
                match first_known {
                    Some((position, variable)) => Err(unknown_variable(position, variable)),
                    None => Err(BuildError::UnknownComponent {
                        reference: text.clone(),
                        hint: hint(text, self.full_names()),
                        origin: origin.clone(),
                    }),
                }
            }
        }
    }

    /// Every `component.variable` of the system.
    fn full_names(&self) -> impl Iterator<Item = String> + '_ {
        self.components.iter().flat_map(|c| {
            let component = c.slave.name();
            c.slave
                .fmu()
                .variables()
                .map(move |(variable, _)| format!("{component}.{}", variable.name))
        })
    }

    /// `component.variable` of variable `index` (0-based) of component `position`.
    fn full_name(&self, position: usize, index: usize) -> String {
        let slave = &self.components[position].slave;
        format!(
            "{}.{}",
            slave.name(),
            slave.fmu().description().model_variables[index].name
        )
    }

    /// The connection `decl`, with what it does with the units of a Real connection.
    fn connection(&self, decl: &ConnectionDecl) -> Result<(Connection, UnitMatch), BuildError> {
        let (src, from) = self.resolve(&decl.from, &decl.origin)?;
        let (dst, to) = self.resolve(&decl.to, &decl.origin)?;
        let name = |component: usize, info: &VariableInfo| {
            self.components[component]
                .slave
                .fmu()
                .description()
                .model_variables[info.index]
                .name
                .clone()
        };
        let causality_error =
            |role, component: usize, info: &VariableInfo, expected| BuildError::WrongCausality {
                role,
                component: self.components[component].slave.name().to_owned(),
                variable: name(component, info),
                causality: info.causality,
                expected,
                origin: decl.origin.clone(),
            };
        if from.causality != Causality::Output {
            return Err(causality_error("source", src, &from, "output"));
        }
        if to.causality != Causality::Input {
            return Err(causality_error("destination", dst, &to, "input"));
        }
        if from.base_type != to.base_type {
            return Err(BuildError::TypeMismatch {
                from: decl.from.text(),
                from_type: from.base_type,
                to: decl.to.text(),
                to_type: to.base_type,
                origin: decl.origin.clone(),
            });
        }
        let units = if from.base_type == BaseType::Real {
            let from_fmu = self.components[src].slave.fmu().description();
            let to_fmu = self.components[dst].slave.fmu().description();
            let from_unit = unit_of(from_fmu, &from_fmu.model_variables[from.index]);
            let to_unit = unit_of(to_fmu, &to_fmu.model_variables[to.index]);
            match_units(from_fmu, from_unit, to_fmu, to_unit).map_err(|detail| {
                BuildError::UnitMismatch {
                    from: self.full_name(src, from.index),
                    from_unit: from_unit.unwrap_or_default().to_owned(),
                    to: self.full_name(dst, to.index),
                    to_unit: to_unit.unwrap_or_default().to_owned(),
                    detail,
                    origin: decl.origin.clone(),
                }
            })?
        } else {
            UnitMatch::Same
        };
        let connection = Connection {
            src,
            src_var: from.index,
            src_vr: from.vr,
            dst,
            dst_var: to.index,
            dst_vr: to.vr,
            ty: from.base_type,
        };
        Ok((connection, units))
    }
}

/// `; did you mean `a`?` (or `a`, `b` or `c`) with the up to three `candidates` closest to
/// `name` by edit distance, within a third of its length (at least 2); empty if none is close.
pub(crate) fn hint(name: &str, candidates: impl Iterator<Item = String>) -> String {
    let limit = (name.chars().count() / 3).max(2);
    let mut close: Vec<(usize, String)> = candidates
        .filter_map(|candidate| {
            let distance = edit_distance(name, &candidate);
            (distance <= limit).then_some((distance, candidate))
        })
        .collect();
    close.sort();
    close.dedup();
    close.truncate(3);
    let names: Vec<String> = close.into_iter().map(|(_, c)| format!("`{c}`")).collect();
    match names.as_slice() {
        [] => String::new(),
        [one] => format!("; did you mean {one}?"),
        [init @ .., last] => format!("; did you mean {} or {last}?", init.join(", ")),
    }
}

/// The Levenshtein distance between `a` and `b`, by characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let substitution = diagonal + usize::from(ca != cb);
            diagonal = row[j + 1];
            row[j + 1] = substitution.min(row[j] + 1).min(diagonal + 1);
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::{edit_distance, hint};

    #[test]
    fn distance() {
        assert_eq!(edit_distance("payload.m", "payload.m"), 0);
        assert_eq!(edit_distance("payload.n", "payload.m"), 1);
        assert_eq!(edit_distance("paylod.m", "payload.m"), 1);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
    }

    #[test]
    fn hints() {
        let names = || {
            ["payload.m", "payload.J", "q1", "q2"]
                .map(str::to_owned)
                .into_iter()
        };
        assert_eq!(
            hint("payload.n", names()),
            "; did you mean `payload.J` or `payload.m`?"
        );
        assert_eq!(
            hint("paylod.m", names()),
            "; did you mean `payload.m` or `payload.J`?"
        );
        let other = ["greeting", "steps", "text"].map(str::to_owned).into_iter();
        assert_eq!(hint("greting", other), "; did you mean `greeting`?");
        assert_eq!(hint("q3", names()), "; did you mean `q1` or `q2`?");
        assert_eq!(hint("torque", names()), "");
    }
}
