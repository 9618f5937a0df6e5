//! Errors of controller construction.

/// Why a controller could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControllerError {
    /// The scheme name is not one of spec sec. 9.
    #[error(
        "unknown scheme name `{0}` (expected one of the names of spec sec. 9, e.g. `modgeo_GMV`)"
    )]
    UnknownScheme(String),
    /// A parameter is outside its meaningful range.
    #[error("invalid controller parameter `{name}`: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// What is required of it.
        reason: &'static str,
    },
}
