//! Integration failures.

use core::fmt;

/// Why an integration stopped before `t1`. In every case the state passed to `integrate` holds the last accepted
/// value, at time `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OdeError {
    /// The step size needed for the tolerance became negligible relative to `t`.
    StepSizeUnderflow {
        /// Time reached.
        t: f64,
    },
    /// The right-hand side or the state became NaN or infinite and shrinking the step did not help.
    NonFinite {
        /// Time reached.
        t: f64,
    },
    /// The step budget of one call was used up.
    TooManySteps {
        /// Time reached.
        t: f64,
    },
    /// The interval is empty in the wrong direction, not finite, or a solver setting is invalid.
    InvalidInput,
}

impl fmt::Display for OdeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OdeError::StepSizeUnderflow { t } => write!(f, "step size underflow at t = {t}"),
            OdeError::NonFinite { t } => write!(f, "non-finite state or derivative at t = {t}"),
            OdeError::TooManySteps { t } => write!(f, "too many steps, stopped at t = {t}"),
            OdeError::InvalidInput => {
                write!(
                    f,
                    "invalid integration interval or solver setting (need finite t0 <= t1, positive step limits)"
                )
            }
        }
    }
}

impl std::error::Error for OdeError {}
