//! Systems of connected components: a builder (by name, from code or from a [`SystemSpec`]) and
//! the resolved, runnable [`System`] in which every name has become an index or a value
//! reference and every buffer of the stepping path has its final size.

use std::collections::HashMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use fmi2_import::{Deferred, FmiError, LogSink, StepOutcome};
use model_description::{
    BaseType, Causality, EnumItem, ModelDescription, SimpleTypeKind, VariableValue,
};

use crate::error::{BuildError, StepError};
use crate::fmu::{Fmu, LogLevel, StderrLog, VariableInfo};
use crate::slave::{Slave, value_type_name};
use crate::spec::{ExperimentSpec, Origin, SystemSpec, Value};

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
        }
    }

    /// The builder of a system read from a file; errors will name the spec's origins.
    pub fn from_spec(spec: &SystemSpec) -> Self {
        let mut builder = Self::new().name(&spec.name);
        builder.experiment = spec.experiment;
        for component in &spec.components {
            builder.components.push(ComponentDecl {
                name: component.name.clone(),
                source: FmuSource::Path(component.source.clone()),
                decimation: component.decimation,
                origin: Some(component.origin.clone()),
            });
            for (variable, value, origin) in &component.parameters {
                builder.parameters.push(ParameterDecl {
                    reference: Reference::Split(component.name.clone(), variable.clone()),
                    value: ParameterValue::Typed(value.clone()),
                    origin: Some(origin.clone()),
                });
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
            origin: None,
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
                            let fmu = Fmu::open(path).map_err(|source| BuildError::Fmu {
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
            let slave =
                Slave::instantiate(&fmu, &decl.name, Arc::clone(&self.log), self.logging_on)
                    .map_err(|source| BuildError::Instantiate {
                        component: decl.name.clone(),
                        source,
                    })?;
            components.push(Component {
                slave,
                decimation: decl.decimation,
                ports: Ports::default(),
                local_tick: 0,
            });
        }

        let resolver = Resolver {
            index: &index,
            components: &components,
        };
        let mut parameters = Vec::with_capacity(self.parameters.len());
        for decl in &self.parameters {
            let (component, info) = resolver.resolve(&decl.reference, &decl.origin)?;
            let description = components[component].slave.fmu().description();
            let items = enumeration_items(description, info.index);
            let value = typed_value(&decl.value, info.base_type, items).map_err(|detail| {
                BuildError::InvalidParameter {
                    reference: decl.reference.text(),
                    detail,
                    origin: decl.origin.clone(),
                }
            })?;
            parameters.push(Parameter {
                component,
                vr: info.vr,
                value,
            });
        }

        let mut connections: Vec<Connection> = Vec::with_capacity(self.connections.len());
        for decl in &self.connections {
            let connection = resolver.connection(decl)?;
            if connections
                .iter()
                .any(|c| c.dst == connection.dst && c.dst_var == connection.dst_var)
            {
                return Err(BuildError::DuplicateInput {
                    input: decl.to.text(),
                    origin: decl.origin.clone(),
                });
            }
            connections.push(connection);
        }

        let order = match &self.order {
            None => None,
            Some(names) => Some(resolve_order(names, &index)?),
        };

        let mut system = System {
            name: self.name,
            components,
            real: Exchange::default(),
            integer: Exchange::default(),
            boolean: Exchange::default(),
            connections,
            parameters,
            experiment: self.experiment,
            clock: Clock {
                start: 0.0,
                step: 1.0,
                steps: 0,
                stop: 0.0,
            },
            decimated: false,
            order,
            order_names: self.order.unwrap_or_default(),
        };
        system.decimated = system.components.iter().any(|c| c.decimation > 1);
        system.prepare_exchanges();
        Ok(system)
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
    /// every dot is tried as the separator, left to right.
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
        let unknown_variable = |component: &str, variable: &str| BuildError::UnknownVariable {
            component: component.to_owned(),
            variable: variable.to_owned(),
            origin: origin.clone(),
        };
        match reference {
            Reference::Split(component, variable) => match lookup(component, variable) {
                Some((position, Some(info))) => Ok((position, info)),
                Some((_, None)) => Err(unknown_variable(component, variable)),
                None => Err(BuildError::UnknownComponent {
                    reference: reference.text(),
                    origin: origin.clone(),
                }),
            },
            Reference::Dotted(text) => {
                let mut first_known: Option<(&str, &str)> = None;
                for (dot, _) in text.match_indices('.') {
                    let (component, variable) = (&text[..dot], &text[dot + 1..]);
                    match lookup(component, variable) {
                        Some((position, Some(info))) => return Ok((position, info)),
                        Some((_, None)) if first_known.is_none() => {
                            first_known = Some((component, variable));
                        }
                        _ => {}
                    }
                }
                match first_known {
                    Some((component, variable)) => Err(unknown_variable(component, variable)),
                    None => Err(BuildError::UnknownComponent {
                        reference: text.clone(),
                        origin: origin.clone(),
                    }),
                }
            }
        }
    }

    fn connection(&self, decl: &ConnectionDecl) -> Result<Connection, BuildError> {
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
        if from.base_type == BaseType::String {
            return Err(BuildError::StringConnection {
                from: decl.from.text(),
                to: decl.to.text(),
                origin: decl.origin.clone(),
            });
        }
        Ok(Connection {
            src,
            src_var: from.index,
            src_vr: from.vr,
            dst,
            dst_var: to.index,
            dst_vr: to.vr,
            ty: from.base_type,
        })
    }
}

/// A resolved connection from an output to an input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Connection {
    /// Source component index.
    pub src: usize,
    /// Source variable, 0-based index in its model description.
    pub src_var: usize,
    /// Source value reference.
    pub src_vr: u32,
    /// Destination component index.
    pub dst: usize,
    /// Destination variable, 0-based index in its model description.
    pub dst_var: usize,
    /// Destination value reference.
    pub dst_vr: u32,
    /// Base type (Real, Integer or Boolean).
    pub ty: BaseType,
}

/// A start value resolved to (component, value reference).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Parameter {
    pub(crate) component: usize,
    pub(crate) vr: u32,
    pub(crate) value: Value,
}

/// A `u32` range into the exchange buffers (`Copy`, unlike `Range`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Span {
    start: u32,
    end: u32,
}

impl Span {
    #[inline]
    fn range(self) -> Range<usize> {
        self.start as usize..self.end as usize
    }

    #[inline]
    fn is_empty(self) -> bool {
        self.start == self.end
    }
}

/// A component's connected inputs of one type: its span of the input buffers and, when those
/// inputs read a contiguous run of published outputs in the same order (the common case: one
/// input per source, or a bus connected in order), the start of that run, so that the values are
/// passed to `fmi2Set*` straight from the published outputs instead of being gathered first.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct InSpan {
    span: Span,
    direct: Option<u32>,
}

/// A component's slices of the exchange buffers, per base type.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Ports {
    real_out: Span,
    real_in: InSpan,
    integer_out: Span,
    integer_in: InSpan,
    boolean_out: Span,
    boolean_in: InSpan,
}

/// One component's share of a tick plan (see [`System::execute`]), resolved when the algorithm
/// is created: the inputs it sets, whether it steps, and the outputs it publishes at this
/// position of the plan (empty spans for a phase it has nothing for, so no FMI call is empty).
/// The spans are copied here so that a stage reads one contiguous record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Stage {
    component: u32,
    /// Which phases the stage has ([`Stage::REAL_IN`], ...): one load and one bit test each,
    /// instead of a span comparison per type and direction.
    phases: u8,
    real_in: InSpan,
    integer_in: InSpan,
    boolean_in: InSpan,
    real_out: Span,
    integer_out: Span,
    boolean_out: Span,
}

impl Stage {
    const REAL_IN: u8 = 1;
    const OTHER_IN: u8 = 2;
    const STEP: u8 = 4;
    const REAL_OUT: u8 = 8;
    const OTHER_OUT: u8 = 16;

    #[inline(always)]
    fn has(&self, phase: u8) -> bool {
        self.phases & phase != 0
    }
}

/// One FMI call (or out-of-line group of calls) of a compiled tick plan: the plan of an
/// undecimated system flattened by [`System::compile`], so that the executor does one `match`
/// per call instead of a test per phase, type and direction of every stage, and a single-value
/// exchange (the common case: one connection per input) takes its value reference and buffer
/// position from the op itself instead of slicing the exchange buffers.
// `repr(u32)`: a plain tag word, loaded and dispatched on directly, rather than a discriminant
// folded into the niche of `InSpan::direct`, which costs a subtraction and a select per op.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub(crate) enum Op {
    /// `fmi2SetReal` of one input from the published output at `source`.
    SetReal {
        component: u32,
        vr: u32,
        source: u32,
    },
    /// `fmi2SetReal` of several inputs (straight from the published outputs or gathered).
    SetReals { component: u32, input: InSpan },
    /// The Integer and Boolean inputs of the stage (out of line).
    SetOthers { stage: u32 },
    /// `fmi2DoStep(t, h)`.
    Step { component: u32 },
    /// `fmi2GetReal` of one output into the published value at `output`.
    GetReal {
        component: u32,
        vr: u32,
        output: u32,
    },
    /// `fmi2GetReal` of several outputs.
    GetReals { component: u32, output: Span },
    /// The Integer and Boolean outputs of the stage (out of line).
    GetOthers { stage: u32 },
}

/// A failed op: the component and what the call returned.
pub(crate) type Failure = (usize, Result<StepOutcome, FmiError>);

/// Stores `cause` for the caller of [`System::run_op`]; returns `false`.
#[cold]
#[inline(never)]
fn fail(failure: &mut Option<Failure>, cause: Failure) -> bool {
    *failure = Some(cause);
    false
}

/// The component an op calls.
fn op_component(op: &Op, program: &Program) -> usize {
    match *op {
        Op::SetReal { component, .. }
        | Op::SetReals { component, .. }
        | Op::Step { component }
        | Op::GetReal { component, .. }
        | Op::GetReals { component, .. } => component as usize,
        Op::SetOthers { stage } | Op::GetOthers { stage } => program
            .stages
            .get(stage as usize)
            .map_or(0, |s| s.component as usize),
    }
}

/// A compiled tick plan (see [`Op`]); the stages it came from are kept for the out-of-line
/// Integer and Boolean exchanges.
#[derive(Debug, Clone, Default)]
pub(crate) struct Program {
    ops: Vec<Op>,
    stages: Vec<Stage>,
    /// The same plan as uniform per-component loops, when it has that shape (see [`Sweep`]);
    /// then `ops` is empty and [`System::run_sweep`] runs it.
    sweep: Option<Sweep>,
}

/// One component's share of a [`Sweep`]: the Real inputs it sets before its step and the Real
/// outputs it reads right after (none: empty value references, one well-predicted branch). The
/// value references are copied here and the buffer positions are ranges, so that each call costs
/// two range checks and no further lookup.
#[derive(Debug, Clone)]
struct Lane {
    component: usize,
    in_vrs: Box<[u32]>,
    /// The input values: `out_values[inputs]` of the Real exchange, or, if `gathered`,
    /// `in_values[inputs]` after gathering them from the published outputs.
    inputs: Range<usize>,
    gathered: bool,
    out_vrs: Box<[u32]>,
    /// Where the outputs are published: `out_values[outputs]`.
    outputs: Range<usize>,
}

/// The plan of an undecimated system whose connections are all Real, as loops without a per-call
/// dispatch: for each lane {set its inputs, step, read its outputs}, then for each entry of
/// `publish` {read its outputs}. Gauss-Seidel is all lanes (each reads its outputs right after
/// its step); Jacobi's lanes read nothing, and `publish` reads every output after all steps, so
/// inputs only ever see the outputs of the last communication point.
#[derive(Debug, Clone, Default)]
struct Sweep {
    lanes: Vec<Lane>,
    publish: Vec<Lane>,
    /// Whether `lanes`, and `publish` unless empty, are the components in order (Jacobi): then
    /// the loops walk the components alongside, without an index and its bounds check.
    in_order: bool,
}

/// One component of a running system.
#[derive(Debug)]
pub(crate) struct Component {
    pub(crate) slave: Slave,
    pub(crate) decimation: u32,
    ports: Ports,
    /// The tick the FMU's own time corresponds to (the end of its last step).
    pub(crate) local_tick: u64,
}

/// The scalar types exchanged over connections, with their get/set calls.
pub(crate) trait Scalar: Copy + Default {
    fn get(slave: &mut Slave, vrs: &[u32], out: &mut [Self]) -> Result<(), FmiError>;
    fn set(slave: &mut Slave, vrs: &[u32], values: &[Self]) -> Result<(), FmiError>;
}

impl Scalar for f64 {
    #[inline]
    fn get(slave: &mut Slave, vrs: &[u32], out: &mut [Self]) -> Result<(), FmiError> {
        slave.get_real(vrs, out)
    }
    #[inline]
    fn set(slave: &mut Slave, vrs: &[u32], values: &[Self]) -> Result<(), FmiError> {
        slave.set_real(vrs, values)
    }
}

impl Scalar for i32 {
    #[inline]
    fn get(slave: &mut Slave, vrs: &[u32], out: &mut [Self]) -> Result<(), FmiError> {
        slave.get_integer(vrs, out)
    }
    #[inline]
    fn set(slave: &mut Slave, vrs: &[u32], values: &[Self]) -> Result<(), FmiError> {
        slave.set_integer(vrs, values)
    }
}

impl Scalar for bool {
    #[inline]
    fn get(slave: &mut Slave, vrs: &[u32], out: &mut [Self]) -> Result<(), FmiError> {
        slave.get_boolean(vrs, out)
    }
    #[inline]
    fn set(slave: &mut Slave, vrs: &[u32], values: &[Self]) -> Result<(), FmiError> {
        slave.set_boolean(vrs, values)
    }
}

/// The connections of one base type as flat buffers: the distinct source outputs grouped by
/// component (one `get` per component), the inputs grouped by component (one `set` per
/// component), and for every input the position of its source value.
#[derive(Debug)]
pub(crate) struct Exchange<T> {
    out_vrs: Vec<u32>,
    /// The latest published output values (the last communication point, or newer under
    /// Gauss-Seidel for components already stepped).
    out_values: Vec<T>,
    in_vrs: Vec<u32>,
    in_values: Vec<T>,
    gather: Vec<u32>,
}

impl<T> Default for Exchange<T> {
    fn default() -> Self {
        Self {
            out_vrs: Vec::new(),
            out_values: Vec::new(),
            in_vrs: Vec::new(),
            in_values: Vec::new(),
            gather: Vec::new(),
        }
    }
}

impl<T: Scalar> Exchange<T> {
    /// Lays out the buffers for `connections` (all of this type); returns the per-component
    /// (out, in) spans.
    fn prepare(&mut self, connections: &[&Connection], components: usize) -> Vec<(Span, InSpan)> {
        let mut spans = vec![(Span::default(), InSpan::default()); components];
        // Distinct (component, vr) sources, grouped by component in component order.
        let mut sources: Vec<(usize, u32)> = Vec::new();
        for (component, span) in spans.iter_mut().enumerate() {
            span.0.start = sources.len() as u32;
            for connection in connections.iter().filter(|c| c.src == component) {
                if !sources.contains(&(component, connection.src_vr)) {
                    sources.push((component, connection.src_vr));
                }
            }
            span.0.end = sources.len() as u32;
        }
        self.out_vrs = sources.iter().map(|(_, vr)| *vr).collect();
        self.out_values = vec![T::default(); sources.len()];
        for (component, span) in spans.iter_mut().enumerate() {
            let start = self.in_vrs.len();
            for connection in connections.iter().filter(|c| c.dst == component) {
                let source = sources
                    .iter()
                    .position(|s| *s == (connection.src, connection.src_vr))
                    .unwrap_or_default();
                self.in_vrs.push(connection.dst_vr);
                self.gather.push(source as u32);
            }
            let gathered = &self.gather[start..];
            let contiguous = gathered.windows(2).all(|pair| pair[1] == pair[0] + 1);
            span.1 = InSpan {
                span: Span {
                    start: start as u32,
                    end: self.in_vrs.len() as u32,
                },
                direct: gathered.first().copied().filter(|_| contiguous),
            };
        }
        self.in_values = vec![T::default(); self.in_vrs.len()];
        spans
    }

    /// Sets the inputs in `input` from the published outputs.
    #[inline(always)]
    fn apply(&mut self, slave: &mut Slave, input: InSpan) -> Result<(), FmiError> {
        if input.span.is_empty() {
            return Ok(());
        }
        let range = input.span.range();
        if let Some(start) = input.direct {
            let start = start as usize;
            let values = &self.out_values[start..start + range.len()];
            return T::set(slave, &self.in_vrs[range], values);
        }
        for (value, source) in self.in_values[range.clone()]
            .iter_mut()
            .zip(&self.gather[range.clone()])
        {
            *value = self.out_values[*source as usize];
        }
        T::set(slave, &self.in_vrs[range.clone()], &self.in_values[range])
    }

    /// Reads the outputs in `span` into the published values.
    #[inline(always)]
    fn publish(&mut self, slave: &mut Slave, span: Span) -> Result<(), FmiError> {
        if span.is_empty() {
            return Ok(());
        }
        let range = span.range();
        T::get(
            slave,
            &self.out_vrs[range.clone()],
            &mut self.out_values[range],
        )
    }
}

impl Exchange<f64> {
    /// One lane of a [`Sweep`]: set the inputs, step from `t` by `h`, read the outputs. On a
    /// failure (held by the instance) the tick offset of its time: 0, or 1 for the outputs.
    #[inline(always)]
    fn run_lane(&mut self, slave: &mut Slave, lane: &Lane, t: f64, h: f64) -> Result<(), u64> {
        if !lane.in_vrs.is_empty() {
            let values = if lane.gathered {
                self.gather(lane.inputs.clone())
            } else {
                &self.out_values[lane.inputs.clone()]
            };
            if slave.set_real_deferred(&lane.in_vrs, values).is_err() {
                return Err(0);
            }
        }
        if slave.do_step_deferred(t, h).is_err() {
            return Err(0);
        }
        self.publish_lane(slave, lane).map_err(|_| 1)
    }

    /// The output half of [`Exchange::run_lane`].
    #[inline(always)]
    fn publish_lane(&mut self, slave: &mut Slave, lane: &Lane) -> Result<(), Deferred> {
        if lane.out_vrs.is_empty() {
            return Ok(());
        }
        slave.get_real_deferred(&lane.out_vrs, &mut self.out_values[lane.outputs.clone()])
    }

    /// Gathers the published values of the inputs at `range` of the input buffers (inputs that do
    /// not read a contiguous run of outputs); out of line, like any other uncommon exchange.
    #[inline(never)]
    fn gather(&mut self, range: Range<usize>) -> &[f64] {
        for (value, source) in self.in_values[range.clone()]
            .iter_mut()
            .zip(&self.gather[range.clone()])
        {
            *value = self.out_values[*source as usize];
        }
        &self.in_values[range]
    }
}

/// Integer-tick time base: tick `n` is `start + n * step`; the run has `steps` ticks and its
/// last tick is exactly `stop` (not `start + N * step`, which may differ in the last bit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    /// Start time `t0`.
    pub start: f64,
    /// Base step `h`.
    pub step: f64,
    /// Number of base steps `N`.
    pub steps: u64,
    /// Stop time.
    pub stop: f64,
}

impl Clock {
    /// `t0 + n * h`, and exactly `stop` at `n = N`.
    #[inline]
    pub fn time(&self, tick: u64) -> f64 {
        if tick >= self.steps {
            self.stop
        } else {
            self.start + tick as f64 * self.step
        }
    }
}

/// A runnable system: instantiated components, resolved connections, sized buffers.
#[derive(Debug)]
pub struct System {
    name: String,
    pub(crate) components: Vec<Component>,
    real: Exchange<f64>,
    integer: Exchange<i32>,
    boolean: Exchange<bool>,
    connections: Vec<Connection>,
    pub(crate) parameters: Vec<Parameter>,
    experiment: ExperimentSpec,
    pub(crate) clock: Clock,
    /// Whether any component has a decimation above 1 (selects the plan executor).
    decimated: bool,
    /// The explicit Gauss-Seidel order, as component indices.
    order: Option<Vec<usize>>,
    /// The explicit order as given, for messages.
    order_names: Vec<String>,
}

impl System {
    fn prepare_exchanges(&mut self) {
        let n = self.components.len();
        let of_type =
            |ty| -> Vec<&Connection> { self.connections.iter().filter(|c| c.ty == ty).collect() };
        let real = self.real.prepare(&of_type(BaseType::Real), n);
        let integer = self.integer.prepare(&of_type(BaseType::Integer), n);
        let boolean = self.boolean.prepare(&of_type(BaseType::Boolean), n);
        for (c, component) in self.components.iter_mut().enumerate() {
            component.ports = Ports {
                real_out: real[c].0,
                real_in: real[c].1,
                integer_out: integer[c].0,
                integer_in: integer[c].1,
                boolean_out: boolean[c].0,
                boolean_in: boolean[c].1,
            };
        }
    }

    /// The system name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The default experiment given by the description (if any).
    pub fn experiment(&self) -> &ExperimentSpec {
        &self.experiment
    }

    /// Number of components.
    pub fn len(&self) -> usize {
        self.components.len()
    }

    /// Whether the system has no component (never true for a built system).
    pub fn is_empty(&self) -> bool {
        self.components.is_empty()
    }

    /// The component at `index`.
    pub fn slave(&self, index: usize) -> Option<&Slave> {
        self.components.get(index).map(|c| &c.slave)
    }

    /// The component at `index`, mutably (for calls by name between runs or in tests).
    pub fn slave_mut(&mut self, index: usize) -> Option<&mut Slave> {
        self.components.get_mut(index).map(|c| &mut c.slave)
    }

    /// The index of the component called `name`.
    pub fn component_index(&self, name: &str) -> Option<usize> {
        self.components.iter().position(|c| c.slave.name() == name)
    }

    /// The decimation factor of component `index`.
    pub fn decimation(&self, index: usize) -> Option<u32> {
        self.components.get(index).map(|c| c.decimation)
    }

    /// The explicit Gauss-Seidel order given to [`SystemBuilder::order`], as component indices.
    pub fn order(&self) -> Option<&[usize]> {
        self.order.as_deref()
    }

    /// The explicit order as given (empty if none).
    pub(crate) fn order_names(&self) -> &[String] {
        &self.order_names
    }

    /// The resolved connections, in declaration order.
    pub fn connections(&self) -> &[Connection] {
        &self.connections
    }

    /// The time base of the current run.
    pub fn clock(&self) -> Clock {
        self.clock
    }

    /// Whether component `index`'s own time equals the system time at `tick` (always true
    /// without decimation); only then are its outputs current.
    #[inline]
    pub fn is_synchronized(&self, index: usize, tick: u64) -> bool {
        self.components
            .get(index)
            .is_some_and(|c| !self.decimated || c.local_tick == tick)
    }

    /// Sets component `c`'s connected inputs from the published outputs.
    #[inline]
    pub(crate) fn apply_inputs(&mut self, c: usize, tick: u64) -> Result<(), StepError> {
        let component = &mut self.components[c];
        let ports = component.ports;
        let slave = &mut component.slave;
        let result = self
            .real
            .apply(slave, ports.real_in)
            .and_then(|()| self.integer.apply(slave, ports.integer_in))
            .and_then(|()| self.boolean.apply(slave, ports.boolean_in));
        result.map_err(|source| self.fmi_error(c, tick, source))
    }

    /// Reads component `c`'s connected outputs into the published values.
    #[inline]
    pub(crate) fn publish_outputs(&mut self, c: usize, tick: u64) -> Result<(), StepError> {
        let component = &mut self.components[c];
        let ports = component.ports;
        let slave = &mut component.slave;
        let result = self
            .real
            .publish(slave, ports.real_out)
            .and_then(|()| self.integer.publish(slave, ports.integer_out))
            .and_then(|()| self.boolean.publish(slave, ports.boolean_out));
        result.map_err(|source| self.fmi_error(c, tick, source))
    }

    /// The plan stage of component `c` that sets its inputs (if `set`), steps it (if `step`)
    /// and publishes its outputs (if `publish`); `None` if that stage would do nothing.
    pub(crate) fn stage(&self, c: usize, set: bool, step: bool, publish: bool) -> Option<Stage> {
        let ports = self.components.get(c)?.ports;
        let input = |span: InSpan| if set { span } else { InSpan::default() };
        let output = |span: Span| if publish { span } else { Span::default() };
        let mut stage = Stage {
            component: c as u32,
            phases: 0,
            real_in: input(ports.real_in),
            integer_in: input(ports.integer_in),
            boolean_in: input(ports.boolean_in),
            real_out: output(ports.real_out),
            integer_out: output(ports.integer_out),
            boolean_out: output(ports.boolean_out),
        };
        for (present, phase) in [
            (!stage.real_in.span.is_empty(), Stage::REAL_IN),
            (
                !(stage.integer_in.span.is_empty() && stage.boolean_in.span.is_empty()),
                Stage::OTHER_IN,
            ),
            (step, Stage::STEP),
            (!stage.real_out.is_empty(), Stage::REAL_OUT),
            (
                !(stage.integer_out.is_empty() && stage.boolean_out.is_empty()),
                Stage::OTHER_OUT,
            ),
        ] {
            if present {
                stage.phases |= phase;
            }
        }
        (stage.phases != 0).then_some(stage)
    }

    /// The plan flattened into FMI calls, for [`System::run_program`]; `None` if a component is
    /// decimated (its calls depend on the tick, so the stage executor runs the plan).
    pub(crate) fn compile(&self, plan: &[Stage]) -> Option<Program> {
        if self.decimated {
            return None;
        }
        if let Some(sweep) = self.sweep(plan) {
            return Some(Program {
                ops: Vec::new(),
                stages: plan.to_vec(),
                sweep: Some(sweep),
            });
        }
        let mut ops = Vec::new();
        for (index, stage) in plan.iter().enumerate() {
            let component = stage.component;
            let at = index as u32;
            if stage.has(Stage::REAL_IN) {
                let input = stage.real_in;
                ops.push(match input.direct {
                    Some(source) if input.span.end - input.span.start == 1 => Op::SetReal {
                        component,
                        vr: self.real.in_vrs[input.span.start as usize],
                        source,
                    },
                    _ => Op::SetReals { component, input },
                });
            }
            if stage.has(Stage::OTHER_IN) {
                ops.push(Op::SetOthers { stage: at });
            }
            if stage.has(Stage::STEP) {
                ops.push(Op::Step { component });
            }
            if stage.has(Stage::REAL_OUT) {
                let output = stage.real_out;
                ops.push(if output.end - output.start == 1 {
                    Op::GetReal {
                        component,
                        vr: self.real.out_vrs[output.start as usize],
                        output: output.start,
                    }
                } else {
                    Op::GetReals { component, output }
                });
            }
            if stage.has(Stage::OTHER_OUT) {
                ops.push(Op::GetOthers { stage: at });
            }
        }
        Some(Program {
            ops,
            stages: plan.to_vec(),
            sweep: None,
        })
    }

    /// `plan` as a [`Sweep`], if it has that shape: only Real exchanges, every stage that steps
    /// before every stage that does not, and those only read outputs.
    fn sweep(&self, plan: &[Stage]) -> Option<Sweep> {
        let mut sweep = Sweep::default();
        for stage in plan {
            if stage.has(Stage::OTHER_IN | Stage::OTHER_OUT) {
                return None;
            }
            let input = stage.real_in;
            let output = stage.real_out.range();
            let lane = Lane {
                component: stage.component as usize,
                in_vrs: self.real.in_vrs[input.span.range()].into(),
                inputs: match input.direct {
                    Some(start) => start as usize..start as usize + input.span.range().len(),
                    None => input.span.range(),
                },
                gathered: input.direct.is_none(),
                out_vrs: self.real.out_vrs[output.clone()].into(),
                outputs: output,
            };
            if stage.has(Stage::STEP) {
                if !sweep.publish.is_empty() {
                    return None;
                }
                sweep.lanes.push(lane);
            } else if stage.has(Stage::REAL_IN) {
                return None;
            } else {
                sweep.publish.push(lane);
            }
        }
        let n = self.components.len();
        let ascending = |lanes: &[Lane]| lanes.windows(2).all(|w| w[0].component < w[1].component);
        if sweep.lanes.len() == n && ascending(&sweep.lanes) && ascending(&sweep.publish) {
            // Components without outputs get an empty publish lane, so that both loops walk
            // all components in order.
            let mut publish = sweep.publish.into_iter().peekable();
            sweep.publish = if publish.peek().is_none() {
                Vec::new()
            } else {
                (0..n)
                    .map(|c| {
                        publish.next_if(|lane| lane.component == c).unwrap_or(Lane {
                            component: c,
                            in_vrs: Box::default(),
                            inputs: 0..0,
                            gathered: false,
                            out_vrs: Box::default(),
                            outputs: 0..0,
                        })
                    })
                    .collect()
            };
            sweep.in_order = true;
        }
        Some(sweep)
    }

    /// Runs ticks `*tick..end` of a [`Sweep`], advancing `*tick` after each (as
    /// [`System::run_program`]). The calls hold their failure in the instance (a one-branch
    /// test); the error is built out of line.
    #[inline]
    fn run_sweep(&mut self, sweep: &Sweep, tick: &mut u64, end: u64) -> Result<(), StepError> {
        let clock = self.clock;
        // A local counter (stored back at the end or on an error), not a store per tick.
        let mut n = *tick;
        while n < end {
            let t = clock.time(n);
            if sweep.in_order {
                for (component, lane) in self.components.iter_mut().zip(&sweep.lanes) {
                    if let Err(at) = self
                        .real
                        .run_lane(&mut component.slave, lane, t, clock.step)
                    {
                        *tick = n;
                        return Err(self.deferred_error(lane.component, n + at));
                    }
                }
                for (component, lane) in self.components.iter_mut().zip(&sweep.publish) {
                    if self.real.publish_lane(&mut component.slave, lane).is_err() {
                        *tick = n;
                        return Err(self.deferred_error(lane.component, n + 1));
                    }
                }
            } else {
                for lane in &sweep.lanes {
                    let slave = &mut self.components[lane.component].slave;
                    if let Err(at) = self.real.run_lane(slave, lane, t, clock.step) {
                        *tick = n;
                        return Err(self.deferred_error(lane.component, n + at));
                    }
                }
                for lane in &sweep.publish {
                    let slave = &mut self.components[lane.component].slave;
                    if self.real.publish_lane(slave, lane).is_err() {
                        *tick = n;
                        return Err(self.deferred_error(lane.component, n + 1));
                    }
                }
            }
            n += 1;
        }
        *tick = n;
        Ok(())
    }

    /// The error of component `c`'s failed deferred call at `tick`.
    #[cold]
    #[inline(never)]
    fn deferred_error(&mut self, c: usize, tick: u64) -> StepError {
        let outcome = self.components[c].slave.take_deferred_failure();
        self.step_error(c, tick, outcome)
    }

    /// Runs ticks `*tick..end` of a compiled plan, advancing `*tick` after each: the tight loop
    /// of an undecimated system. On an error `*tick` is the tick that failed. Components'
    /// `local_tick` is not maintained here: without decimation every component is always
    /// synchronized ([`System::is_synchronized`]).
    #[inline]
    pub(crate) fn run_program(
        &mut self,
        program: &Program,
        tick: &mut u64,
        end: u64,
    ) -> Result<(), StepError> {
        if let Some(sweep) = &program.sweep {
            return self.run_sweep(sweep, tick, end);
        }
        let clock = self.clock;
        let mut failure = None;
        while *tick < end {
            let t = clock.time(*tick);
            for op in &program.ops {
                if !self.run_op(op, program, t, clock.step, &mut failure) {
                    return Err(self.op_error(op, program, *tick, failure));
                }
            }
            *tick += 1;
        }
        Ok(())
    }

    /// One op; `false` after storing the component index and the failure in `failure`. (A
    /// `bool` rather than a `Result`: the large error would otherwise be built and tested on
    /// the stack after every call.)
    #[inline(always)]
    fn run_op(
        &mut self,
        op: &Op,
        program: &Program,
        t: f64,
        h: f64,
        failure: &mut Option<Failure>,
    ) -> bool {
        let wrap = |c: u32| move |e: FmiError| (c as usize, Err(e));
        let result = match *op {
            Op::SetReal {
                component,
                vr,
                source,
            } => {
                let value = self.real.out_values[source as usize];
                self.components[component as usize]
                    .slave
                    .set_real(&[vr], &[value])
                    .map_err(wrap(component))
            }
            Op::SetReals { component, input } => self
                .real
                .apply(&mut self.components[component as usize].slave, input)
                .map_err(wrap(component)),
            Op::Step { component } => {
                return match self.components[component as usize].slave.do_step(t, h) {
                    Ok(StepOutcome::Ok) => true,
                    other => fail(failure, (component as usize, other)),
                };
            }
            Op::GetReal {
                component,
                vr,
                output,
            } => {
                let value = &mut self.real.out_values[output as usize];
                self.components[component as usize]
                    .slave
                    .get_real(&[vr], std::slice::from_mut(value))
                    .map_err(wrap(component))
            }
            Op::GetReals { component, output } => self
                .real
                .publish(&mut self.components[component as usize].slave, output)
                .map_err(wrap(component)),
            Op::SetOthers { stage } | Op::GetOthers { stage } => {
                self.run_others(op, &program.stages[stage as usize])
            }
        };
        match result {
            Ok(()) => true,
            Err(cause) => fail(failure, cause),
        }
    }

    /// The Integer and Boolean ops, out of line.
    #[inline(never)]
    fn run_others(&mut self, op: &Op, stage: &Stage) -> Result<(), Failure> {
        let c = stage.component as usize;
        let slave = &mut self.components[c].slave;
        let result = if matches!(op, Op::SetOthers { .. }) {
            Self::apply_others(&mut self.integer, &mut self.boolean, slave, stage)
        } else {
            Self::publish_others(&mut self.integer, &mut self.boolean, slave, stage)
        };
        result.map_err(|e| (c, Err(e)))
    }

    /// The error of `op` at `tick`: outputs are read at `tick + 1`.
    #[cold]
    #[inline(never)]
    fn op_error(
        &self,
        op: &Op,
        program: &Program,
        tick: u64,
        failure: Option<Failure>,
    ) -> StepError {
        let at = match op {
            Op::GetReal { .. } | Op::GetReals { .. } | Op::GetOthers { .. } => tick + 1,
            _ => tick,
        };
        let (c, outcome) = failure.unwrap_or((
            op_component(op, program),
            Err(FmiError::BadResult {
                instance: String::new(),
                function: "fmi2DoStep",
                detail: "internal: a failed op left no error".to_owned(),
            }),
        ));
        self.step_error(c, at, outcome)
    }

    /// Runs one tick's `plan`, stage by stage (the plan comes from [`System::stage`]).
    #[inline(always)]
    pub(crate) fn execute(&mut self, plan: &[Stage], tick: u64) -> Result<(), StepError> {
        if self.decimated {
            self.execute_with::<true>(plan, tick)
        } else {
            self.execute_with::<false>(plan, tick)
        }
    }

    /// The plan executor. With `DECIMATED`, a component sets its inputs and steps only when it
    /// is due at `tick`, and publishes only when its step ends at `tick + 1`; without (every
    /// decimation is 1), every component is due at every tick and those tests are compiled out.
    /// Per stage: one bounds check, one test per type and direction, the batched FMI calls and
    /// a test of each call's status; errors are built out of line.
    #[inline(always)]
    fn execute_with<const DECIMATED: bool>(
        &mut self,
        plan: &[Stage],
        tick: u64,
    ) -> Result<(), StepError> {
        let clock = self.clock;
        let t = clock.time(tick);
        let remaining = clock.steps.saturating_sub(tick);
        for stage in plan {
            let c = stage.component as usize;
            let component = &mut self.components[c];
            if !DECIMATED || component.local_tick == tick {
                let slave = &mut component.slave;
                if stage.has(Stage::REAL_IN)
                    && let Err(source) = self.real.apply(slave, stage.real_in)
                {
                    return Err(self.fmi_error(c, tick, source));
                }
                if stage.has(Stage::OTHER_IN)
                    && let Err(source) =
                        Self::apply_others(&mut self.integer, &mut self.boolean, slave, stage)
                {
                    return Err(self.fmi_error(c, tick, source));
                }
                if stage.has(Stage::STEP) {
                    let (ticks, h) = if DECIMATED {
                        let ticks = u64::from(component.decimation).min(remaining);
                        (ticks, ticks as f64 * clock.step)
                    } else {
                        (1, clock.step)
                    };
                    match component.slave.do_step(t, h) {
                        Ok(StepOutcome::Ok) => component.local_tick = tick + ticks,
                        other => return Err(self.step_error(c, tick, other)),
                    }
                }
            }
            if !DECIMATED || component.local_tick == tick + 1 {
                let slave = &mut component.slave;
                if stage.has(Stage::REAL_OUT)
                    && let Err(source) = self.real.publish(slave, stage.real_out)
                {
                    return Err(self.fmi_error(c, tick + 1, source));
                }
                if stage.has(Stage::OTHER_OUT)
                    && let Err(source) =
                        Self::publish_others(&mut self.integer, &mut self.boolean, slave, stage)
                {
                    return Err(self.fmi_error(c, tick + 1, source));
                }
            }
        }
        Ok(())
    }

    /// The Integer and Boolean inputs of a stage. Out of line: the plan executor inlines only
    /// the Real exchange, so that the other buffers do not compete for registers in its loop.
    #[inline(never)]
    fn apply_others(
        integer: &mut Exchange<i32>,
        boolean: &mut Exchange<bool>,
        slave: &mut Slave,
        stage: &Stage,
    ) -> Result<(), FmiError> {
        integer.apply(slave, stage.integer_in)?;
        boolean.apply(slave, stage.boolean_in)
    }

    /// The Integer and Boolean outputs of a stage (see [`Self::apply_others`]).
    #[inline(never)]
    fn publish_others(
        integer: &mut Exchange<i32>,
        boolean: &mut Exchange<bool>,
        slave: &mut Slave,
        stage: &Stage,
    ) -> Result<(), FmiError> {
        integer.publish(slave, stage.integer_out)?;
        boolean.publish(slave, stage.boolean_out)
    }

    /// The error for a `fmi2DoStep` of component `c` at `tick` that did not return OK.
    #[cold]
    #[inline(never)]
    fn step_error(&self, c: usize, tick: u64, outcome: Result<StepOutcome, FmiError>) -> StepError {
        match outcome {
            Ok(StepOutcome::Discard {
                last_successful_time,
                ..
            }) => StepError::Discard {
                component: self.components[c].slave.name().to_owned(),
                time: self.clock.time(tick),
                last_successful_time,
            },
            Err(source) => self.fmi_error(c, tick, source),
            // Not reached: `execute` handles `Ok`; kept total rather than panicking.
            Ok(StepOutcome::Ok) => self.fmi_error(
                c,
                tick,
                FmiError::BadResult {
                    instance: self.components[c].slave.name().to_owned(),
                    function: "fmi2DoStep",
                    detail: "internal: a successful step reported as an error".to_owned(),
                },
            ),
        }
    }

    #[cold]
    #[inline(never)]
    pub(crate) fn fmi_error(&self, c: usize, tick: u64, source: FmiError) -> StepError {
        let slave = &self.components[c].slave;
        StepError::Fmi {
            component: slave.name().to_owned(),
            fmu: slave.fmu().path().to_path_buf(),
            time: self.clock.time(tick),
            source,
        }
    }
}
