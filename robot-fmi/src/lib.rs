//! The robot's physical parameters as FMI 2.0 parameter variables, shared by the plant FMU and the controller FMU.
//!
//! The controller carries its own copy of the robot model for its model-based compensation. Both FMUs therefore
//! declare the same block of parameters (same names, units, start values), and a user can study model mismatch by
//! giving the two FMUs different values.
//!
//! - [`params`]: the parameter block ([`parameters`]), and the way back from the value store to
//!   [`RobotParams`](robot_model::RobotParams) ([`robot_params`]).
//! - [`units`]: the unit declarations both FMUs use ([`UNITS`]).
//! - [`concat()`]: builds one variable table from several blocks in `const` context.
#![forbid(unsafe_code)]

pub mod params;
pub mod units;

pub use params::{
    Bound, InvalidParameter, N_PARAMS, from_array, parameters, read, robot_params, to_array,
    validate,
};
pub use units::UNITS;

use fmi2_export::Variable;

/// Concatenates blocks of variables into one table of exactly `N` entries, in `const` context.
///
/// Value references are not renumbered: each block must already carry the references of its position (the
/// export layer's `ModelInfo::check` verifies that they are dense). A wrong `N` is a compile-time error when
/// this is evaluated for a `const`, which is what it is for.
pub const fn concat<const N: usize>(parts: &[&[Variable]]) -> [Variable; N] {
    let mut out = [Variable::real_parameter("", 0, 0.0); N];
    let mut n = 0;
    let mut p = 0;
    while p < parts.len() {
        let part = parts[p];
        let mut i = 0;
        while i < part.len() {
            assert!(n < N, "concat: the blocks hold more than N variables");
            out[n] = part[i];
            n += 1;
            i += 1;
        }
        p += 1;
    }
    assert!(n == N, "concat: the blocks hold fewer than N variables");
    out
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
}
