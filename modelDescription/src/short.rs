//! Numbers in messages.

use std::fmt;

/// A number as messages show it: positional where that is short (`0.002`, `2.6`, `-1`), in
/// exponent form outside 1e-5..1e16 (`1e308`, `1e-300`), where `{}` of an `f64` writes
/// hundreds of digits. Both are the shortest text that parses back to the value. Shared by the
/// export layer's and the orchestrator's messages (the `ode` crate, which depends on nothing,
/// has its own).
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

#[cfg(test)]
mod tests {
    use super::Short;

    #[test]
    fn numbers_print_short_and_parse_back() {
        for (x, text) in [
            (0.002, "0.002"),
            (2.6, "2.6"),
            (-1.0, "-1"),
            (0.0, "0"),
            (1e308, "1e308"),
            (-1e-300, "-1e-300"),
            (1.7e9, "1700000000"),
            (f64::INFINITY, "inf"),
        ] {
            assert_eq!(Short(x).to_string(), text);
            if x.is_finite() {
                assert_eq!(text.parse::<f64>(), Ok(x));
            }
        }
    }
}
