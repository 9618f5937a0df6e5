//! The one declaration of a model's interface.
//!
//! A model lists its variables, units and enumeration types once, as `const` data. Everything else is
//! derived from that table: the value references used by get/set, the start values applied at
//! instantiation, the GUID (a hash of the table), the generated modelDescription.xml and the HTML
//! documentation. Value references are dense per base type (`0..n` in table order), so the value
//! storage is a plain vector indexed by value reference and needs no lookup on the hot path.

pub use model_description::{Causality, Initial, Variability};

/// The FMI base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    /// `fmi2Real`.
    Real,
    /// `fmi2Integer`.
    Integer,
    /// `fmi2Boolean`.
    Boolean,
    /// An enumeration (an `fmi2Integer` on the C API) of the named type in [`ModelInfo::enum_types`].
    Enumeration(&'static str),
}

impl VarType {
    /// The storage class a value reference indexes into.
    pub const fn base(self) -> BaseType {
        match self {
            VarType::Real => BaseType::Real,
            VarType::Integer | VarType::Enumeration(_) => BaseType::Integer,
            VarType::Boolean => BaseType::Boolean,
        }
    }
}

/// The FMI 3.0 type of a variable: its element in modelDescription.xml and the `fmi3Get*`/`fmi3Set*`
/// functions that access it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fmi3Type {
    /// `<Float64>`, `fmi3GetFloat64`.
    Float64,
    /// `<Int32>`, `fmi3GetInt32`.
    Int32,
    /// `<Boolean>`, `fmi3GetBoolean`.
    Boolean,
    /// `<Enumeration>`, accessed as `fmi3GetInt64` (FMI 3.0 gives enumerations 64-bit values).
    Enumeration,
}

impl Fmi3Type {
    /// The element name in modelDescription.xml.
    pub const fn element(self) -> &'static str {
        match self {
            Fmi3Type::Float64 => "Float64",
            Fmi3Type::Int32 => "Int32",
            Fmi3Type::Boolean => "Boolean",
            Fmi3Type::Enumeration => "Enumeration",
        }
    }
}

impl VarType {
    /// The FMI 3.0 type that carries this variable.
    pub const fn fmi3(self) -> Fmi3Type {
        match self {
            VarType::Real => Fmi3Type::Float64,
            VarType::Integer => Fmi3Type::Int32,
            VarType::Boolean => Fmi3Type::Boolean,
            VarType::Enumeration(_) => Fmi3Type::Enumeration,
        }
    }
}

/// The three value stores of an instance (enumerations are integers on the C API).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseType {
    /// Reals.
    Real,
    /// Integers and enumerations.
    Integer,
    /// Booleans.
    Boolean,
}

/// Which inputs an output depends on directly (within one communication point).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dependencies {
    /// Attribute omitted: depends on every known.
    All,
    /// `dependencies=""`: no direct feedthrough.
    None,
    /// The named variables (inputs or states).
    On(&'static [&'static str]),
}

/// One scalar variable of the model.
#[derive(Debug, Clone, Copy)]
pub struct Variable {
    /// Structured name, e.g. `joint[1].q`.
    pub name: &'static str,
    /// Value reference within its base type; must equal the variable's position among the table's
    /// variables of that base type.
    pub vr: u32,
    /// Base type.
    pub ty: VarType,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// `initial`, when it must be written explicitly (None = the standard's default).
    pub initial: Option<Initial>,
    /// Start value (as f64 for every numeric type; booleans use 0/1).
    pub start: Option<f64>,
    /// Unit (must be declared in [`ModelInfo::units`]).
    pub unit: Option<&'static str>,
    /// Display unit (must be declared under `unit`).
    pub display_unit: Option<&'static str>,
    /// Minimum.
    pub min: Option<f64>,
    /// Maximum.
    pub max: Option<f64>,
    /// Human-readable description.
    pub description: &'static str,
    /// Output dependencies at a communication point (only meaningful for outputs): on inputs.
    pub dependencies: Dependencies,
    /// Dependencies in initialization mode (only meaningful for an `<InitialUnknowns>` entry, i.e. an output
    /// with initial = calculated): on inputs and on `initial = exact` variables (parameters).
    pub initial_dependencies: Dependencies,
}

impl Variable {
    const fn base(
        name: &'static str,
        vr: u32,
        ty: VarType,
        causality: Causality,
        variability: Variability,
    ) -> Self {
        Variable {
            name,
            vr,
            ty,
            causality,
            variability,
            initial: None,
            start: None,
            unit: None,
            display_unit: None,
            min: None,
            max: None,
            description: "",
            dependencies: Dependencies::All,
            initial_dependencies: Dependencies::All,
        }
    }

    /// The independent variable `time` (Real, continuous).
    pub const fn time(vr: u32) -> Self {
        Self::base(
            "time",
            vr,
            VarType::Real,
            Causality::Independent,
            Variability::Continuous,
        )
        .unit("s")
        .describe("Simulation time")
    }

    /// A continuous Real input with a start value.
    pub const fn real_input(name: &'static str, vr: u32, start: f64) -> Self {
        Self::base(
            name,
            vr,
            VarType::Real,
            Causality::Input,
            Variability::Continuous,
        )
        .start(start)
    }

    /// A continuous Real output, computed (initial = calculated).
    pub const fn real_output(name: &'static str, vr: u32) -> Self {
        Self::base(
            name,
            vr,
            VarType::Real,
            Causality::Output,
            Variability::Continuous,
        )
    }

    /// A discrete Real output (a sampled-data value that changes only at communication points).
    pub const fn discrete_output(name: &'static str, vr: u32) -> Self {
        Self::base(
            name,
            vr,
            VarType::Real,
            Causality::Output,
            Variability::Discrete,
        )
    }

    /// A fixed Real parameter (settable before initialization only).
    pub const fn real_parameter(name: &'static str, vr: u32, start: f64) -> Self {
        Self::base(
            name,
            vr,
            VarType::Real,
            Causality::Parameter,
            Variability::Fixed,
        )
        .start(start)
    }

    /// A fixed Integer parameter.
    pub const fn integer_parameter(name: &'static str, vr: u32, start: i32) -> Self {
        Self::base(
            name,
            vr,
            VarType::Integer,
            Causality::Parameter,
            Variability::Fixed,
        )
        .start(start as f64)
    }

    /// A fixed Boolean parameter.
    pub const fn boolean_parameter(name: &'static str, vr: u32, start: bool) -> Self {
        Self::base(
            name,
            vr,
            VarType::Boolean,
            Causality::Parameter,
            Variability::Fixed,
        )
        .start(if start { 1.0 } else { 0.0 })
    }

    /// A fixed enumeration parameter of the named type; `start` is the item value (1-based).
    pub const fn enum_parameter(
        name: &'static str,
        vr: u32,
        type_name: &'static str,
        start: i32,
    ) -> Self {
        Self::base(
            name,
            vr,
            VarType::Enumeration(type_name),
            Causality::Parameter,
            Variability::Fixed,
        )
        .start(start as f64)
    }

    /// A discrete Boolean output.
    pub const fn boolean_output(name: &'static str, vr: u32) -> Self {
        Self::base(
            name,
            vr,
            VarType::Boolean,
            Causality::Output,
            Variability::Discrete,
        )
    }

    /// Makes a parameter tunable (settable between steps).
    pub const fn tunable(mut self) -> Self {
        self.variability = Variability::Tunable;
        self
    }

    /// Sets the start value.
    pub const fn start(mut self, v: f64) -> Self {
        self.start = Some(v);
        self
    }

    /// Sets the unit.
    pub const fn unit(mut self, u: &'static str) -> Self {
        self.unit = Some(u);
        self
    }

    /// Sets the display unit.
    pub const fn display(mut self, u: &'static str) -> Self {
        self.display_unit = Some(u);
        self
    }

    /// Sets min and max.
    pub const fn range(mut self, min: f64, max: f64) -> Self {
        self.min = Some(min);
        self.max = Some(max);
        self
    }

    /// Sets the minimum.
    pub const fn min(mut self, min: f64) -> Self {
        self.min = Some(min);
        self
    }

    /// Sets the description.
    pub const fn describe(mut self, d: &'static str) -> Self {
        self.description = d;
        self
    }

    /// Declares the output's direct dependencies at a communication point.
    pub const fn depends(mut self, d: Dependencies) -> Self {
        self.dependencies = d;
        self
    }

    /// Declares what the output's value at the exit of initialization mode is computed from: inputs and
    /// parameters, by name (`Dependencies::None`: a constant).
    pub const fn initially_depends(mut self, d: Dependencies) -> Self {
        self.initial_dependencies = d;
        self
    }

    /// Sets `initial` explicitly.
    pub const fn initial(mut self, i: Initial) -> Self {
        self.initial = Some(i);
        self
    }

    /// Whether the host may set this variable at all (in some state).
    pub fn is_settable(&self) -> bool {
        matches!(self.causality, Causality::Input | Causality::Parameter)
    }
}

/// A unit with SI base-unit exponents, written to `<UnitDefinitions>`.
#[derive(Debug, Clone, Copy)]
pub struct UnitDecl {
    /// Unit name, e.g. `Pa`.
    pub name: &'static str,
    /// Exponents of kg, m, s, A, K, mol, cd, rad.
    pub exponents: [i32; 8],
    /// Factor to SI.
    pub factor: f64,
    /// Display units: (name, factor, offset).
    pub display: &'static [(&'static str, f64, f64)],
}

impl UnitDecl {
    /// A unit that is exactly its SI base combination.
    pub const fn si(name: &'static str, exponents: [i32; 8]) -> Self {
        UnitDecl {
            name,
            exponents,
            factor: 1.0,
            display: &[],
        }
    }

    /// Adds display units.
    pub const fn with_display(mut self, display: &'static [(&'static str, f64, f64)]) -> Self {
        self.display = display;
        self
    }
}

/// A row type of a const table ([`Variable`], [`UnitDecl`]) that [`concat()`] can assemble.
pub trait TableRow: Copy {
    /// What `concat` fills the table with before it copies the blocks in; every entry is overwritten, so this
    /// never reaches a finished table.
    const PLACEHOLDER: Self;
}

impl TableRow for Variable {
    const PLACEHOLDER: Self = Variable::real_parameter("", 0, 0.0);
}

impl TableRow for UnitDecl {
    const PLACEHOLDER: Self = UnitDecl::si("", [0; 8]);
}

/// Lists of variable names (e.g. the knowns a [`Dependencies::On`] names).
impl TableRow for &'static str {
    const PLACEHOLDER: Self = "";
}

/// Concatenates blocks of rows into one table of exactly `N` entries, in `const` context.
///
/// A model composes its interface from shared blocks (e.g. a parameter block both FMUs declare) and its own,
/// and a `static` table needs a fixed length. Value references are not renumbered: each block of variables must
/// already carry the references of its position ([`ModelInfo::check`] verifies that they are dense). A wrong
/// `N` is a compile-time error when this is evaluated for a `const` or `static`, which is what it is for.
pub const fn concat<T: TableRow, const N: usize>(parts: &[&[T]]) -> [T; N] {
    let mut out = [T::PLACEHOLDER; N];
    let mut n = 0;
    let mut p = 0;
    while p < parts.len() {
        let part = parts[p];
        let mut i = 0;
        while i < part.len() {
            assert!(n < N, "concat: the blocks hold more than N rows");
            out[n] = part[i];
            n += 1;
            i += 1;
        }
        p += 1;
    }
    assert!(n == N, "concat: the blocks hold fewer than N rows");
    out
}

/// The value reference a table row carries before [`numbered`] gives it its position.
///
/// It is not a valid reference: a table that was not numbered fails [`ModelInfo::check`].
pub const UNNUMBERED: u32 = u32::MAX;

/// Numbers the variables of a table: each gets its position among the table's variables of the same base type
/// (`0, 1, …` in table order), the numbering [`ModelInfo::check`] requires. The value references a row carried
/// are ignored, so a table need not write them at all ([`UNNUMBERED`]); the model then takes its references from
/// the numbered table by name ([`value_reference`]).
pub const fn numbered<const N: usize>(mut vars: [Variable; N]) -> [Variable; N] {
    let mut next = [0u32; 3];
    let mut i = 0;
    while i < N {
        let b = vars[i].ty.base() as usize;
        vars[i].vr = next[b];
        next[b] += 1;
        i += 1;
    }
    vars
}

const fn str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The value reference of the variable called `name`, which must be of base type `base`.
///
/// Evaluated in a `const`, a name that is not in the table or a variable of another base type stops the build,
/// so a model's value-reference constants can be derived from its table instead of being typed as numbers.
pub const fn value_reference(vars: &[Variable], base: BaseType, name: &str) -> u32 {
    let mut i = 0;
    while i < vars.len() {
        if str_eq(vars[i].name, name) {
            assert!(
                vars[i].ty.base() as u8 == base as u8,
                "value_reference: the variable has another base type"
            );
            return vars[i].vr;
        }
        i += 1;
    }
    panic!("value_reference: no variable of that name in the table")
}

/// [`value_reference`] of each of `names`.
pub const fn value_references<const K: usize>(
    vars: &[Variable],
    base: BaseType,
    names: [&str; K],
) -> [u32; K] {
    let mut out = [0u32; K];
    let mut k = 0;
    while k < K {
        out[k] = value_reference(vars, base, names[k]);
        k += 1;
    }
    out
}

/// One item of an enumeration as a model declares it: name, description, and the model value it stands for.
///
/// A model lists its items once, as `[EnumItem<T>; N]`: the item's value on the FMI side is its position + 1,
/// [`item_names`] gives the `(name, description)` list of the [`EnumTypeDecl`], and [`decode_item`] turns an
/// `fmi2Integer` back into the model value. No item number is written anywhere else.
pub type EnumItem<T> = (&'static str, &'static str, T);

/// The `(name, description)` pairs of a model's item list, for [`EnumTypeDecl::items`].
pub const fn item_names<T: Copy, const N: usize>(
    items: &[EnumItem<T>; N],
) -> [(&'static str, &'static str); N] {
    let mut out = [("", ""); N];
    let mut i = 0;
    while i < N {
        out[i] = (items[i].0, items[i].1);
        i += 1;
    }
    out
}

/// The value (1-based) of the item called `name`; evaluated in a `const`, a misspelt name stops the build.
pub const fn item_value<T: Copy>(items: &[EnumItem<T>], name: &str) -> i32 {
    let mut i = 0;
    while i < items.len() {
        if str_eq(items[i].0, name) {
            return i as i32 + 1;
        }
        i += 1;
    }
    panic!("item_value: no item of that name")
}

/// The model value of the item with FMI value `value` (1-based), or `None` if there is no such item.
pub fn decode_item<T: Copy>(items: &[EnumItem<T>], value: i32) -> Option<T> {
    let i = usize::try_from(value).ok()?.checked_sub(1)?;
    items.get(i).map(|item| item.2)
}

/// An enumeration type, written to `<TypeDefinitions>`; items take the values 1, 2, ...
#[derive(Debug, Clone, Copy)]
pub struct EnumTypeDecl {
    /// Type name.
    pub name: &'static str,
    /// Description.
    pub description: &'static str,
    /// (item name, item description).
    pub items: &'static [(&'static str, &'static str)],
}

/// The `DefaultExperiment` of the model.
#[derive(Debug, Clone, Copy)]
pub struct Experiment {
    /// startTime.
    pub start_time: f64,
    /// stopTime.
    pub stop_time: f64,
    /// stepSize (the preferred communication step).
    pub step_size: f64,
    /// tolerance (relative tolerance of internal integrators).
    pub tolerance: Option<f64>,
}

/// Everything that describes a model statically.
#[derive(Debug, Clone, Copy)]
pub struct ModelInfo {
    /// `modelName`.
    pub model_name: &'static str,
    /// `modelIdentifier`: the shared-library name inside the FMU (a C identifier).
    pub model_identifier: &'static str,
    /// One-paragraph description.
    pub description: &'static str,
    /// Author.
    pub author: &'static str,
    /// Model version.
    pub version: &'static str,
    /// Default experiment.
    pub default_experiment: Experiment,
    /// Units.
    pub units: &'static [UnitDecl],
    /// Enumeration types.
    pub enum_types: &'static [EnumTypeDecl],
    /// Variables in ScalarVariable order.
    pub variables: &'static [Variable],
    /// Highest order of input derivatives `fmi2SetRealInputDerivatives` accepts for the continuous
    /// Real inputs; 0 means `canInterpolateInputs="false"` and the function is unsupported (the
    /// inputs are held over a step). The layer stores the derivatives in the [`crate::Values`]
    /// store, where `CoSimModel::do_step` reads them ([`crate::Values::input_derivative`],
    /// [`crate::Values::input_at`]).
    pub max_input_derivative_order: u8,
}

/// A problem in a model's declaration table (a bug in the model crate, found by its own tests and at
/// instantiation).
#[derive(Debug, Clone, PartialEq)]
pub struct TableError(pub String);

impl std::fmt::Display for TableError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl ModelInfo {
    /// Number of variables per base type (Real, Integer, Boolean).
    pub fn counts(&self) -> [usize; 3] {
        let mut n = [0usize; 3];
        for v in self.variables {
            n[v.ty.base() as usize] += 1;
        }
        n
    }

    /// The variable with a given FMI 3.0 value reference. FMI 3.0 numbers all variables together
    /// (FMI 2.0 numbers each base type on its own), so a variable's FMI 3.0 reference is its
    /// position in the table: found without a search, and derived like the FMI 2.0 one.
    pub fn fmi3_variable(&self, vr: u32) -> Option<&'static Variable> {
        self.variables.get(usize::try_from(vr).ok()?)
    }

    /// The variable with a given base type and value reference.
    pub fn variable(&self, base: BaseType, vr: u32) -> Option<&'static Variable> {
        self.variables
            .iter()
            .find(|v| v.ty.base() == base && v.vr == vr)
    }

    /// Checks the invariants the export layer relies on: dense value references per base type in
    /// table order, unique names, declared units and enumeration types, start values where needed.
    /// The full FMI rule set is checked on the generated description by `model-description`.
    pub fn check(&self) -> Result<(), TableError> {
        let mut next = [0u32; 3];
        for (i, v) in self.variables.iter().enumerate() {
            let b = v.ty.base() as usize;
            if v.vr != next[b] {
                return Err(TableError(format!(
                    "variable {} (index {}) has value reference {} but {} was expected (dense per base type)",
                    v.name,
                    i + 1,
                    v.vr,
                    next[b]
                )));
            }
            next[b] += 1;
            if self.variables[..i].iter().any(|w| w.name == v.name) {
                return Err(TableError(format!(
                    "variable name {} is declared twice",
                    v.name
                )));
            }
            if let Some(u) = v.unit
                && !self.units.iter().any(|d| d.name == u)
            {
                return Err(TableError(format!(
                    "variable {} uses undeclared unit {u}",
                    v.name
                )));
            }
            if let VarType::Enumeration(t) = v.ty
                && !self.enum_types.iter().any(|e| e.name == t)
            {
                return Err(TableError(format!(
                    "variable {} uses undeclared enumeration {t}",
                    v.name
                )));
            }
            if v.is_settable() && v.start.is_none() {
                return Err(TableError(format!(
                    "variable {} can be set but has no start value",
                    v.name
                )));
            }
            self.check_dependencies(v, v.dependencies, "dependencies", |k| {
                k.causality == Causality::Input
            })?;
            // Knowns in initialization mode: inputs and variables with initial = exact (the parameters).
            self.check_dependencies(v, v.initial_dependencies, "initial dependencies", |k| {
                matches!(k.causality, Causality::Input | Causality::Parameter)
            })?;
        }
        Ok(())
    }

    /// Each variable a dependency list names exists and is a known of its kind.
    fn check_dependencies(
        &self,
        v: &Variable,
        d: Dependencies,
        what: &str,
        known: impl Fn(&Variable) -> bool,
    ) -> Result<(), TableError> {
        let Dependencies::On(names) = d else {
            return Ok(());
        };
        for name in names {
            match self.variables.iter().find(|k| k.name == *name) {
                None => {
                    return Err(TableError(format!(
                        "{what} of {} name {name}, which is not a variable",
                        v.name
                    )));
                }
                Some(k) if !known(k) => {
                    return Err(TableError(format!(
                        "{what} of {} name {name}, which is not a known there ({:?})",
                        v.name, k.causality
                    )));
                }
                Some(_) => {}
            }
        }
        Ok(())
    }

    /// The GUID: a name-based UUID (v5) over a canonical text of the whole table, so that any change
    /// of the interface changes the GUID, and identical tables give identical GUIDs on every build.
    pub fn guid(&self) -> String {
        let canonical = self.canonical_text();
        let id = uuid::Uuid::new_v5(&uuid::Uuid::NAMESPACE_OID, canonical.as_bytes());
        format!("{{{id}}}")
    }

    fn canonical_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let e = &self.default_experiment;
        let _ = writeln!(
            s,
            "{}|{}|{}|{}|{:?}|{:?}|{:?}|{:?}",
            self.model_name,
            self.model_identifier,
            self.version,
            self.description,
            e.start_time,
            e.stop_time,
            e.step_size,
            e.tolerance
        );
        // Only when declared, so that the GUIDs of FMUs that hold their inputs stay what they were.
        if self.max_input_derivative_order > 0 {
            let _ = writeln!(s, "inputDerivatives {}", self.max_input_derivative_order);
        }
        for u in self.units {
            let _ = writeln!(
                s,
                "unit {}|{:?}|{:?}|{:?}",
                u.name, u.exponents, u.factor, u.display
            );
        }
        for t in self.enum_types {
            let _ = writeln!(s, "enum {}|{:?}", t.name, t.items);
        }
        for v in self.variables {
            let _ = writeln!(
                s,
                "var {}|{}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}",
                v.name,
                v.vr,
                v.ty,
                v.causality,
                v.variability,
                v.initial,
                v.start,
                v.unit,
                v.display_unit,
                v.min,
                v.max,
                v.dependencies,
                v.initial_dependencies
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn concat_keeps_order_and_count() {
        const A: [Variable; 2] = [Variable::time(0), Variable::real_input("u", 1, 0.0)];
        const B: [Variable; 1] = [Variable::real_output("y", 2)];
        const ALL: [Variable; 3] = concat(&[&A, &[], &B]);
        let names: Vec<_> = ALL.iter().map(|v| (v.name, v.vr)).collect();
        assert_eq!(names, [("time", 0), ("u", 1), ("y", 2)]);
    }

    #[test]
    fn numbered_counts_per_base_type_and_names_find_the_references() {
        const T: [Variable; 5] = numbered([
            Variable::time(UNNUMBERED),
            Variable::enum_parameter("mode", UNNUMBERED, "Mode", 1),
            Variable::real_input("u", UNNUMBERED, 0.0),
            Variable::boolean_parameter("on", UNNUMBERED, false),
            Variable::integer_parameter("n", UNNUMBERED, 3),
        ]);
        let refs: Vec<_> = T.iter().map(|v| (v.name, v.vr)).collect();
        assert_eq!(
            refs,
            [("time", 0), ("mode", 0), ("u", 1), ("on", 0), ("n", 1)]
        );
        const U: u32 = value_reference(&T, BaseType::Real, "u");
        const N: [u32; 2] = value_references(&T, BaseType::Integer, ["n", "mode"]);
        assert_eq!((U, N), (1, [1, 0]));
    }

    #[test]
    fn items_are_numbered_from_one_and_decode_back() {
        const ITEMS: [EnumItem<char>; 3] =
            [("a", "first", 'a'), ("b", "second", 'b'), ("c", "", 'c')];
        assert_eq!(
            item_names(&ITEMS),
            [("a", "first"), ("b", "second"), ("c", "")]
        );
        const B: i32 = item_value(&ITEMS, "b");
        assert_eq!(B, 2);
        assert_eq!(decode_item(&ITEMS, B), Some('b'));
        for bad in [0, 4, -1, i32::MIN, i32::MAX] {
            assert_eq!(decode_item(&ITEMS, bad), None, "{bad}");
        }
    }

    #[test]
    fn concat_joins_unit_lists() {
        const SHARED: &[UnitDecl] = &[UnitDecl::si("s", [0, 0, 1, 0, 0, 0, 0, 0])];
        const OWN: &[UnitDecl] = &[
            UnitDecl::si("m", [0, 1, 0, 0, 0, 0, 0, 0]),
            UnitDecl::si("kg", [1, 0, 0, 0, 0, 0, 0, 0]),
        ];
        const ALL: [UnitDecl; 3] = concat(&[SHARED, OWN]);
        let names: Vec<_> = ALL.iter().map(|u| (u.name, u.exponents)).collect();
        assert_eq!(
            names,
            [
                ("s", [0, 0, 1, 0, 0, 0, 0, 0]),
                ("m", [0, 1, 0, 0, 0, 0, 0, 0]),
                ("kg", [1, 0, 0, 0, 0, 0, 0, 0])
            ]
        );
    }
}
