//! Units of both FMUs, with SI base-unit exponents `[kg, m, s, A, K, mol, cd, rad]`.
//!
//! One list serves both FMUs; units a particular FMU does not use are harmless in its modelDescription.xml.

use core::f64::consts::PI;

use fmi2_export::UnitDecl;

const DEG_PER_RAD: f64 = 180.0 / PI;

/// Every unit the plant and the controller FMU use.
pub const UNITS: &[UnitDecl] = &[
    UnitDecl::si("s", [0, 0, 1, 0, 0, 0, 0, 0]),
    UnitDecl::si("1/s", [0, 0, -1, 0, 0, 0, 0, 0]),
    UnitDecl::si("rad", [0, 0, 0, 0, 0, 0, 0, 1]).with_display(&[("deg", DEG_PER_RAD, 0.0)]),
    UnitDecl::si("rad/s", [0, 0, -1, 0, 0, 0, 0, 1]).with_display(&[("deg/s", DEG_PER_RAD, 0.0)]),
    UnitDecl::si("m", [0, 1, 0, 0, 0, 0, 0, 0]).with_display(&[("mm", 1e3, 0.0)]),
    UnitDecl::si("m/s", [0, 1, -1, 0, 0, 0, 0, 0]),
    UnitDecl::si("m/s2", [0, 1, -2, 0, 0, 0, 0, 0]),
    UnitDecl::si("m2", [0, 2, 0, 0, 0, 0, 0, 0]),
    UnitDecl::si("m3", [0, 3, 0, 0, 0, 0, 0, 0]),
    UnitDecl::si("m3/s", [0, 3, -1, 0, 0, 0, 0, 0]).with_display(&[("L/min", 6e4, 0.0)]),
    UnitDecl::si("m3/(s.Pa)", [-1, 4, 1, 0, 0, 0, 0, 0]),
    UnitDecl::si("kg", [1, 0, 0, 0, 0, 0, 0, 0]),
    UnitDecl::si("kg.m2", [1, 2, 0, 0, 0, 0, 0, 0]),
    UnitDecl::si("kg/m3", [1, -3, 0, 0, 0, 0, 0, 0]),
    UnitDecl::si("N.s/m", [1, 0, -1, 0, 0, 0, 0, 0]),
    UnitDecl::si("Pa", [1, -1, -2, 0, 0, 0, 0, 0]).with_display(&[("bar", 1e-5, 0.0)]),
    UnitDecl::si("V", [1, 2, -3, -1, 0, 0, 0, 0]),
    UnitDecl::si("m/V", [-1, -1, 3, 1, 0, 0, 0, 0]),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_exponents_consistent() {
        for (i, u) in UNITS.iter().enumerate() {
            assert!(UNITS[..i].iter().all(|w| w.name != u.name), "{}", u.name);
        }
        let exp = |n: &str| UNITS.iter().find(|u| u.name == n).map(|u| u.exponents);
        let sub = |a: [i32; 8], b: [i32; 8]| core::array::from_fn::<i32, 8, _>(|k| a[k] - b[k]);
        // m3/(s.Pa) = (m3/s) / Pa, and m/V = m / V: derived independently of the literals above.
        let (q, pa, m, v) = (exp("m3/s"), exp("Pa"), exp("m"), exp("V"));
        assert_eq!(exp("m3/(s.Pa)"), q.zip(pa).map(|(q, p)| sub(q, p)));
        assert_eq!(exp("m/V"), m.zip(v).map(|(m, v)| sub(m, v)));
    }
}
