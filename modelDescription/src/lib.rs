//! FMI 2.0 `modelDescription.xml` as Rust types, shared by the FMU export layer (which builds a
//! [`ModelDescription`] and writes it with [`ModelDescription::to_xml`]) and the orchestrator
//! (which reads foreign FMUs with [`ModelDescription::from_xml`]).
//!
//! - Writing follows the XSD: schema element order, no empty list elements, attribute defaults
//!   left out, doubles in shortest round-trip form.
//! - Reading is lenient: elements and attributes this crate does not model are skipped, so real
//!   files with `VendorAnnotations`, `Annotations`, `SourceFiles` or Model-Exchange details load.
//!   Errors name the line and column. FMI 1.0/3.0 files give
//!   [`ParseErrorKind::UnsupportedVersion`].
//! - [`ModelDescription::validate`] checks the rules `fmpy validate` checks (legal
//!   causality/variability/initial, start values, units, ModelStructure sets, names) and a few
//!   more (alias rules for shared value references, C-identifier `modelIdentifier`). Each
//!   [`Problem`] names its FMI 2.0 section and a [`Severity`].
//! - [`ModelDescription::from_xml_checked`] is the importer's reader: it refuses a file with any
//!   [`Severity::Error`] problem, naming the line and column of each offending element.
//! - [`fmi3`]: FMI 3.0 descriptions, read into their own data model and seen as FMI 2.0 scalars
//!   ([`fmi3::ScalarView`]) with the routing back to the FMI 3.0 variables.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

mod error;
pub mod fmi3;
mod kinds;
mod naming;
mod read;
mod short;
mod types;
mod validate;
mod write;
mod write3;

pub use error::{LocatedProblem, ParseError, ParseErrorKind};
pub use kinds::{
    Causality, Initial, UnknownKeyword, Variability, default_initial, is_legal_combination,
};
pub use naming::is_structured_name;
pub use read::{ForbiddenChar, forbidden_xml_char, text_outside_root};
pub use short::Short;
pub use types::{
    BaseType, BaseUnit, Category, CoSimulation, DefaultExperiment, DisplayUnit, EnumItem,
    ModelDescription, ModelExchange, ModelStructure, ScalarVariable, SimpleType, SimpleTypeKind,
    Unit, Unknown, VariableValue,
};
pub use validate::{Problem, Severity};
