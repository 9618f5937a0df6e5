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
    /// The step budget of one call was used up (RK4: it would have been, checked before the
    /// first step).
    TooManySteps {
        /// Time reached.
        t: f64,
        /// The budget: the solver's `max_steps`, so that the message says what to raise.
        limit: u64,
    },
    /// The interval is empty in the wrong direction, not finite, or a solver setting is invalid.
    InvalidInput,
}

/// A time as messages show it: positional where that is short (`0.002`), in exponent form outside
/// 1e-5..1e16 (`4.5e-300`), where `{}` of an `f64` writes hundreds of digits (a tolerance of 1e-300
/// stopped the integration at such a time).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Short(pub f64);

impl fmt::Display for Short {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x.is_finite() && x != 0.0 && !(1e-5..1e16).contains(&x.abs()) {
            write!(f, "{x:e}")
        } else {
            write!(f, "{x}")
        }
    }
}

impl fmt::Display for OdeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OdeError::StepSizeUnderflow { t } => {
                write!(f, "step size underflow at t = {}", Short(*t))
            }
            OdeError::NonFinite { t } => {
                write!(f, "non-finite state or derivative at t = {}", Short(*t))
            }
            OdeError::TooManySteps { t, limit } => {
                write!(
                    f,
                    "too many steps (more than {limit}), stopped at t = {}",
                    Short(*t)
                )
            }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_are_written_short() {
        assert_eq!(
            OdeError::TooManySteps {
                t: 4.516962934391918e-300,
                limit: 100_000
            }
            .to_string(),
            "too many steps (more than 100000), stopped at t = 4.516962934391918e-300"
        );
        assert_eq!(Short(0.002).to_string(), "0.002");
        assert_eq!(Short(0.0).to_string(), "0");
        assert_eq!(Short(2.6).to_string(), "2.6");
        assert_eq!(Short(1e308).to_string(), "1e308");
    }
}
