//! The parameter block: one fixed Real parameter per field of [`RobotParams`], in a fixed order.
//!
//! The block is declared once, as the table [`ENTRIES`]; [`parameters`] turns it into FMI variables with
//! consecutive value references, and [`read`]/[`robot_params`] read it back from an instance's value store.
//! Start values are the parameter table of MODEL.md §1, written as the same expressions `robot-model` uses
//! for its defaults, so that they are bit-identical to `RobotParams::default()`.

use core::f64::consts::PI;

use fmi2_export::table::{UNNUMBERED, value_reference};
use fmi2_export::{BaseType, Values, Variable};
use robot_model::{ActuatorParams, ArmParams, CylinderMount, Geometry, RobotParams};

/// Number of variables in the block.
pub const N_PARAMS: usize = 35;

/// The physical range of a parameter. FMI's `min` can only say `≥`; values that must be strictly positive
/// (a length or volume that is divided by, a supply pressure under a square root) are declared `min = 0` and
/// checked by [`validate`] before the model is built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// Any finite value (angles, and centre-of-mass offsets, which a counterweight can make negative).
    Any,
    /// `≥ 0` (masses, inertias, friction, leakage, damping).
    NonNegative,
    /// `> 0`.
    Positive,
}

/// One parameter of the block.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    /// Structured variable name.
    pub name: &'static str,
    /// Start value: the default of MODEL.md §1.
    pub start: f64,
    /// Unit, if dimensional.
    pub unit: Option<&'static str>,
    /// Display unit.
    pub display: Option<&'static str>,
    /// Physical range.
    pub bound: Bound,
    /// Upper limit, where there is a physical one.
    pub max: Option<f64>,
    /// Description.
    pub description: &'static str,
}

impl Entry {
    const fn new(
        name: &'static str,
        start: f64,
        unit: Option<&'static str>,
        bound: Bound,
        description: &'static str,
    ) -> Self {
        Entry {
            name,
            start,
            unit,
            display: None,
            bound,
            max: None,
            description,
        }
    }

    const fn display(mut self, d: &'static str) -> Self {
        self.display = Some(d);
        self
    }

    const fn max(mut self, m: f64) -> Self {
        self.max = Some(m);
        self
    }

    /// The FMI variable of this entry with value reference `vr`.
    pub const fn variable(&self, vr: u32) -> Variable {
        let mut v = Variable::real_parameter(self.name, vr, self.start).describe(self.description);
        v.unit = self.unit;
        v.display_unit = self.display;
        v.min = match self.bound {
            Bound::Any => None,
            Bound::NonNegative | Bound::Positive => Some(0.0),
        };
        v.max = self.max;
        v
    }
}

/// Position of the entry called `name` in [`ENTRIES`]; evaluated in a `const`, a misspelt name stops the build.
const fn position(name: &str) -> usize {
    let mut i = 0;
    while i < N_PARAMS {
        if str_eq(ENTRIES[i].name, name) {
            return i;
        }
        i += 1;
    }
    panic!("no entry of that name in the robot block")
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

/// Position of the entry of `mount[k]` (`k` = 1, 2) with fields c, beta, d, alpha, q_mid, checked to follow in
/// that order.
const fn mount(names: [&str; 5]) -> usize {
    let first = position(names[0]);
    let mut f = 1;
    while f < 5 {
        assert!(
            position(names[f]) == first + f,
            "the mount fields must follow in the order c, beta, d, alpha, q_mid"
        );
        f += 1;
    }
    first
}

/// Positions of the fields in the block (offsets from its first value reference), looked up by name in
/// [`ENTRIES`].
pub mod index {
    use super::{mount, position};

    /// `arm.g`.
    pub const G: usize = position("arm.g");
    /// `arm.l[1]`, `arm.l[2]`.
    pub const L: [usize; 2] = [position("arm.l[1]"), position("arm.l[2]")];
    /// `arm.m[1]`, `arm.m[2]`.
    pub const M: [usize; 2] = [position("arm.m[1]"), position("arm.m[2]")];
    /// `arm.lc[1]`, `arm.lc[2]`.
    pub const LC: [usize; 2] = [position("arm.lc[1]"), position("arm.lc[2]")];
    /// `arm.I[1]`, `arm.I[2]`.
    pub const I: [usize; 2] = [position("arm.I[1]"), position("arm.I[2]")];
    /// First entry of `mount[1]` and `mount[2]`; the five fields follow in the order c, beta, d, alpha, q_mid.
    pub const MOUNT: [usize; 2] = [
        mount([
            "mount[1].c",
            "mount[1].beta",
            "mount[1].d",
            "mount[1].alpha",
            "mount[1].q_mid",
        ]),
        mount([
            "mount[2].c",
            "mount[2].beta",
            "mount[2].d",
            "mount[2].alpha",
            "mount[2].q_mid",
        ]),
    ];
    /// `cylinder.A`.
    pub const AREA: usize = position("cylinder.A");
    /// `cylinder.V_t`.
    pub const V_T: usize = position("cylinder.V_t");
    /// `piston.m`.
    pub const M_P: usize = position("piston.m");
    /// `piston.B`.
    pub const B_P: usize = position("piston.B");
    /// `cylinder.c_sl`.
    pub const C_SL: usize = position("cylinder.c_sl");
    /// `oil.beta`.
    pub const BETA: usize = position("oil.beta");
    /// `oil.rho`.
    pub const RHO: usize = position("oil.rho");
    /// `supply.p`.
    pub const P_S: usize = position("supply.p");
    /// `valve.Q_N`.
    pub const Q_N: usize = position("valve.Q_N");
    /// `valve.dp_N`.
    pub const DP_N: usize = position("valve.dp_N");
    /// `valve.u_max`.
    pub const U_MAX: usize = position("valve.u_max");
    /// `valve.x_vmax`.
    pub const X_VMAX: usize = position("valve.x_vmax");
    /// `valve.C_d`.
    pub const C_D: usize = position("valve.C_d");
    /// `valve.delta_reg`.
    pub const DELTA_REG: usize = position("valve.delta_reg");
    /// `valve.omega`.
    pub const OMEGA_S: usize = position("valve.omega");
    /// `valve.xi`.
    pub const XI_S: usize = position("valve.xi");
}

const RAD: Option<&str> = Some("rad");
const M: Option<&str> = Some("m");
const KG: Option<&str> = Some("kg");
const PA: Option<&str> = Some("Pa");

const fn deg(x: f64) -> f64 {
    x.to_radians()
}

/// The block, in value-reference order (see [`index`]).
pub const ENTRIES: [Entry; N_PARAMS] = {
    use Bound::{Any, NonNegative, Positive};
    [
        // Arm (MODEL.md §1 and §3).
        Entry::new(
            "arm.g",
            9.81,
            Some("m/s2"),
            NonNegative,
            "Gravitational acceleration in the plane of motion",
        ),
        Entry::new(
            "arm.l[1]",
            0.60,
            M,
            Positive,
            "Length of link 1, joint 1 to joint 2",
        ),
        Entry::new(
            "arm.l[2]",
            0.50,
            M,
            Positive,
            "Length of link 2, joint 2 to tip",
        ),
        Entry::new(
            "arm.m[1]",
            20.0,
            KG,
            NonNegative,
            "Mass of link 1 (includes cylinder 2 and valve 2)",
        ),
        Entry::new(
            "arm.m[2]",
            10.0,
            KG,
            NonNegative,
            "Mass of link 2 (includes the tool, not the payload)",
        ),
        Entry::new(
            "arm.lc[1]",
            0.30,
            M,
            Any,
            "Distance joint 1 to the centre of mass of link 1",
        ),
        Entry::new(
            "arm.lc[2]",
            0.30,
            M,
            Any,
            "Distance joint 2 to the centre of mass of link 2",
        ),
        Entry::new(
            "arm.I[1]",
            0.60,
            Some("kg.m2"),
            NonNegative,
            "Inertia of link 1 about its centre of mass",
        ),
        Entry::new(
            "arm.I[2]",
            0.25,
            Some("kg.m2"),
            NonNegative,
            "Inertia of link 2 about its centre of mass",
        ),
        // Cylinder 1: world frame, origin at joint 1 (MODEL.md §2).
        Entry::new(
            "mount[1].c",
            0.35,
            M,
            Positive,
            "Cylinder 1: distance joint 1 to the base pivot",
        ),
        Entry::new(
            "mount[1].beta",
            deg(-90.0),
            RAD,
            Any,
            "Cylinder 1: angle of the base pivot in the world frame",
        )
        .display("deg"),
        Entry::new(
            "mount[1].d",
            0.15,
            M,
            Positive,
            "Cylinder 1: distance joint 1 to the rod-end pivot on link 1",
        ),
        Entry::new(
            "mount[1].alpha",
            0.0,
            RAD,
            Any,
            "Cylinder 1: angle of the rod-end pivot relative to the link-1 axis",
        )
        .display("deg"),
        Entry::new(
            "mount[1].q_mid",
            deg(7.5),
            RAD,
            Any,
            "Joint-1 angle at which piston 1 is centred",
        )
        .display("deg"),
        // Cylinder 2: link-1 frame, origin at joint 2.
        Entry::new(
            "mount[2].c",
            0.30,
            M,
            Positive,
            "Cylinder 2: distance joint 2 to the base pivot on link 1",
        ),
        Entry::new(
            "mount[2].beta",
            deg(205.0),
            RAD,
            Any,
            "Cylinder 2: angle of the base pivot in the link-1 frame",
        )
        .display("deg"),
        Entry::new(
            "mount[2].d",
            0.05,
            M,
            Positive,
            "Cylinder 2: distance joint 2 to the rod-end pivot on link 2",
        ),
        Entry::new(
            "mount[2].alpha",
            deg(-90.0),
            RAD,
            Any,
            "Cylinder 2: angle of the rod-end pivot relative to the link-2 axis",
        )
        .display("deg"),
        Entry::new(
            "mount[2].q_mid",
            deg(35.0),
            RAD,
            Any,
            "Joint-2 angle at which piston 2 is centred",
        )
        .display("deg"),
        // Actuators, identical for both joints. The area is that of a 25 mm bore with a 16 mm rod.
        Entry::new(
            "cylinder.A",
            PI / 4.0 * (0.025 * 0.025 - 0.016 * 0.016),
            Some("m2"),
            Positive,
            "Piston annulus area of the double-rod cylinders",
        ),
        Entry::new(
            "cylinder.V_t",
            9.0e-5,
            Some("m3"),
            Positive,
            "Oil volume of both chambers plus lines, per actuator",
        ),
        Entry::new(
            "piston.m",
            1.2,
            KG,
            NonNegative,
            "Moving mass of piston and rods",
        ),
        Entry::new(
            "piston.B",
            500.0,
            Some("N.s/m"),
            NonNegative,
            "Viscous friction of piston and seals",
        ),
        Entry::new(
            "cylinder.c_sl",
            3.0e-13,
            Some("m3/(s.Pa)"),
            NonNegative,
            "Total piston leakage coefficient",
        ),
        Entry::new(
            "oil.beta",
            1.0e9,
            PA,
            Positive,
            "Effective bulk modulus of oil, hoses and entrained air",
        )
        .display("bar"),
        Entry::new("oil.rho", 870.0, Some("kg/m3"), Positive, "Oil density"),
        Entry::new(
            "supply.p",
            10.0e6,
            PA,
            Positive,
            "Supply pressure (the return pressure is zero)",
        )
        .display("bar"),
        Entry::new(
            "valve.Q_N",
            5.0e-3 / 60.0,
            Some("m3/s"),
            Positive,
            "Rated valve flow at rated signal and rated valve drop",
        )
        .display("L/min"),
        Entry::new(
            "valve.dp_N",
            7.0e6,
            PA,
            Positive,
            "Rated total valve pressure drop",
        )
        .display("bar"),
        Entry::new(
            "valve.u_max",
            10.0,
            Some("V"),
            Positive,
            "Rated and saturation input voltage",
        ),
        Entry::new(
            "valve.x_vmax",
            4.0e-4,
            M,
            Positive,
            "Spool displacement at the rated voltage",
        ),
        Entry::new(
            "valve.C_d",
            0.61,
            None,
            Positive,
            "Orifice discharge coefficient",
        )
        .max(1.0),
        Entry::new(
            "valve.delta_reg",
            1.0e5,
            PA,
            Positive,
            "Regularisation pressure of the orifice square root",
        )
        .display("bar"),
        Entry::new(
            "valve.omega",
            2.0 * PI * 190.0,
            Some("rad/s"),
            Positive,
            "Servovalve natural frequency",
        ),
        Entry::new(
            "valve.xi",
            0.63,
            None,
            NonNegative,
            "Servovalve damping ratio",
        ),
    ]
};

/// The block as FMI variables, not yet numbered ([`fmi2_export::table::UNNUMBERED`]): the model's table gives them
/// their references ([`fmi2_export::table::numbered`]) and finds the first with [`first_vr`].
pub const fn parameters() -> [Variable; N_PARAMS] {
    let mut out = [Variable::real_parameter("", UNNUMBERED, 0.0); N_PARAMS];
    let mut i = 0;
    while i < N_PARAMS {
        out[i] = ENTRIES[i].variable(UNNUMBERED);
        i += 1;
    }
    out
}

/// The names of the block's variables, in [`index`] order (e.g. to declare what depends on the robot).
pub const NAMES: [&str; N_PARAMS] = {
    let mut out = [""; N_PARAMS];
    let mut i = 0;
    while i < N_PARAMS {
        out[i] = ENTRIES[i].name;
        i += 1;
    }
    out
};

/// The value reference of the block's first entry in a numbered table, checked to be followed by the other
/// entries in [`index`] order (what [`read`] relies on); evaluated in a `const`, a violation stops the build.
pub const fn first_vr(table: &[Variable]) -> u32 {
    let first = value_reference(table, BaseType::Real, ENTRIES[0].name);
    let mut i = 1;
    while i < N_PARAMS {
        assert!(
            value_reference(table, BaseType::Real, ENTRIES[i].name) == first + i as u32,
            "the robot block must be consecutive in the table"
        );
        i += 1;
    }
    first
}

/// The block's current values, read from an instance's value store.
pub fn read(values: &Values, first_vr: u32) -> [f64; N_PARAMS] {
    core::array::from_fn(|i| values.real(first_vr + i as u32))
}

/// The robot described by the block's current values.
pub fn robot_params(values: &Values, first_vr: u32) -> RobotParams {
    from_array(&read(values, first_vr))
}

/// The robot described by block values in [`index`] order.
pub fn from_array(p: &[f64; N_PARAMS]) -> RobotParams {
    let mount = |k: usize| {
        let o = index::MOUNT[k];
        CylinderMount {
            c: p[o],
            beta: p[o + 1],
            d: p[o + 2],
            alpha: p[o + 3],
            q_mid: p[o + 4],
        }
    };
    RobotParams {
        arm: ArmParams {
            g: p[index::G],
            l1: p[index::L[0]],
            l2: p[index::L[1]],
            m1: p[index::M[0]],
            m2: p[index::M[1]],
            lc1: p[index::LC[0]],
            lc2: p[index::LC[1]],
            i1: p[index::I[0]],
            i2: p[index::I[1]],
        },
        geometry: Geometry {
            cylinders: [mount(0), mount(1)],
        },
        actuator: ActuatorParams {
            area: p[index::AREA],
            v_t: p[index::V_T],
            m_p: p[index::M_P],
            b_p: p[index::B_P],
            c_sl: p[index::C_SL],
            beta: p[index::BETA],
            rho: p[index::RHO],
            p_s: p[index::P_S],
            q_n: p[index::Q_N],
            dp_n: p[index::DP_N],
            u_max: p[index::U_MAX],
            x_vmax: p[index::X_VMAX],
            c_d: p[index::C_D],
            delta_reg: p[index::DELTA_REG],
            omega_s: p[index::OMEGA_S],
            xi_s: p[index::XI_S],
        },
    }
}

/// The block values of a robot, in [`index`] order: the inverse of [`from_array`] (used to save a model's
/// parameters in an FMU state).
pub fn to_array(r: &RobotParams) -> [f64; N_PARAMS] {
    let mut p = [0.0; N_PARAMS];
    let (arm, act) = (&r.arm, &r.actuator);
    p[index::G] = arm.g;
    p[index::L[0]] = arm.l1;
    p[index::L[1]] = arm.l2;
    p[index::M[0]] = arm.m1;
    p[index::M[1]] = arm.m2;
    p[index::LC[0]] = arm.lc1;
    p[index::LC[1]] = arm.lc2;
    p[index::I[0]] = arm.i1;
    p[index::I[1]] = arm.i2;
    for (k, m) in r.geometry.cylinders.iter().enumerate() {
        let o = index::MOUNT[k];
        p[o..o + 5].copy_from_slice(&[m.c, m.beta, m.d, m.alpha, m.q_mid]);
    }
    p[index::AREA] = act.area;
    p[index::V_T] = act.v_t;
    p[index::M_P] = act.m_p;
    p[index::B_P] = act.b_p;
    p[index::C_SL] = act.c_sl;
    p[index::BETA] = act.beta;
    p[index::RHO] = act.rho;
    p[index::P_S] = act.p_s;
    p[index::Q_N] = act.q_n;
    p[index::DP_N] = act.dp_n;
    p[index::U_MAX] = act.u_max;
    p[index::X_VMAX] = act.x_vmax;
    p[index::C_D] = act.c_d;
    p[index::DELTA_REG] = act.delta_reg;
    p[index::OMEGA_S] = act.omega_s;
    p[index::XI_S] = act.xi_s;
    p
}

/// A parameter value outside its physical range.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("parameter {name} = {value} must be {requirement}")]
pub struct InvalidParameter {
    /// Variable name.
    pub name: &'static str,
    /// Its value.
    pub value: f64,
    /// What it must be.
    pub requirement: &'static str,
}

/// Checks the block's current values against their physical ranges (the layer has already rejected
/// non-finite values and values below `min`; this adds the strict positivity FMI cannot declare).
pub fn validate(values: &Values, first_vr: u32) -> Result<(), InvalidParameter> {
    let p = read(values, first_vr);
    for (e, &value) in ENTRIES.iter().zip(&p) {
        let requirement = match e.bound {
            _ if !value.is_finite() => Some("finite"),
            Bound::Positive if value <= 0.0 => Some("positive"),
            Bound::NonNegative if value < 0.0 => Some("non-negative"),
            _ if e.max.is_some_and(|m| value > m) => Some("within its maximum"),
            _ => None,
        };
        if let Some(requirement) = requirement {
            return Err(InvalidParameter {
                name: e.name,
                value,
                requirement,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi2_export::{Causality, VarType, Variability};

    /// Every block name with the field it must land in, written independently of [`index`].
    #[allow(clippy::type_complexity, reason = "a test table of accessors")]
    const FIELDS: [(&str, fn(&RobotParams) -> f64); N_PARAMS] = [
        ("arm.g", |r| r.arm.g),
        ("arm.l[1]", |r| r.arm.l1),
        ("arm.l[2]", |r| r.arm.l2),
        ("arm.m[1]", |r| r.arm.m1),
        ("arm.m[2]", |r| r.arm.m2),
        ("arm.lc[1]", |r| r.arm.lc1),
        ("arm.lc[2]", |r| r.arm.lc2),
        ("arm.I[1]", |r| r.arm.i1),
        ("arm.I[2]", |r| r.arm.i2),
        ("mount[1].c", |r| r.geometry.cylinders[0].c),
        ("mount[1].beta", |r| r.geometry.cylinders[0].beta),
        ("mount[1].d", |r| r.geometry.cylinders[0].d),
        ("mount[1].alpha", |r| r.geometry.cylinders[0].alpha),
        ("mount[1].q_mid", |r| r.geometry.cylinders[0].q_mid),
        ("mount[2].c", |r| r.geometry.cylinders[1].c),
        ("mount[2].beta", |r| r.geometry.cylinders[1].beta),
        ("mount[2].d", |r| r.geometry.cylinders[1].d),
        ("mount[2].alpha", |r| r.geometry.cylinders[1].alpha),
        ("mount[2].q_mid", |r| r.geometry.cylinders[1].q_mid),
        ("cylinder.A", |r| r.actuator.area),
        ("cylinder.V_t", |r| r.actuator.v_t),
        ("piston.m", |r| r.actuator.m_p),
        ("piston.B", |r| r.actuator.b_p),
        ("cylinder.c_sl", |r| r.actuator.c_sl),
        ("oil.beta", |r| r.actuator.beta),
        ("oil.rho", |r| r.actuator.rho),
        ("supply.p", |r| r.actuator.p_s),
        ("valve.Q_N", |r| r.actuator.q_n),
        ("valve.dp_N", |r| r.actuator.dp_n),
        ("valve.u_max", |r| r.actuator.u_max),
        ("valve.x_vmax", |r| r.actuator.x_vmax),
        ("valve.C_d", |r| r.actuator.c_d),
        ("valve.delta_reg", |r| r.actuator.delta_reg),
        ("valve.omega", |r| r.actuator.omega_s),
        ("valve.xi", |r| r.actuator.xi_s),
    ];

    fn store(first_vr: u32) -> Values {
        Values {
            reals: vec![f64::NAN; first_vr as usize + N_PARAMS],
            integers: vec![],
            booleans: vec![],
            input_derivatives: vec![],
        }
    }

    #[test]
    fn start_values_are_the_model_defaults_bit_for_bit() {
        let d = RobotParams::default();
        for (v, (name, field)) in parameters().iter().zip(FIELDS) {
            assert_eq!(v.name, name);
            let start = v.start.expect("start value");
            assert_eq!(start.to_bits(), field(&d).to_bits(), "{name}");
        }
        assert_eq!(
            to_array(&d).map(f64::to_bits),
            ENTRIES.map(|e| e.start.to_bits())
        );
    }

    #[test]
    fn each_variable_sets_its_own_field() {
        let first = 7;
        for (k, (name, field)) in FIELDS.iter().enumerate() {
            let mut values = store(first);
            for (i, e) in ENTRIES.iter().enumerate() {
                values.set_real(first + i as u32, e.start);
            }
            values.set_real(first + k as u32, 1234.5);
            let r = robot_params(&values, first);
            assert_eq!(field(&r), 1234.5, "{name}");
            let changed = FIELDS.iter().filter(|(_, f)| f(&r) == 1234.5).count();
            assert_eq!(changed, 1, "{name} changed more than one field");
            assert_eq!(from_array(&to_array(&r)), r);
        }
    }

    #[test]
    fn block_is_fixed_real_parameters_with_consecutive_references() {
        // Behind 40 Real variables, as in a model's table.
        const PADDED: [Variable; 40 + N_PARAMS] =
            fmi2_export::table::numbered(fmi2_export::concat(&[
                &[Variable::real_parameter("pad", UNNUMBERED, 0.0); 40],
                &parameters(),
            ]));
        assert_eq!(first_vr(&PADDED), 40);
        for (i, v) in PADDED[40..].iter().enumerate() {
            assert_eq!(v.vr, 40 + i as u32);
            assert_eq!(v.ty, VarType::Real);
            assert_eq!(v.causality, Causality::Parameter);
            assert_eq!(v.variability, Variability::Fixed);
            assert!(!v.description.is_empty(), "{}", v.name);
            if let Some(u) = v.unit {
                assert!(crate::UNITS.iter().any(|d| d.name == u), "{u}");
            }
            assert!(v.min.is_none_or(|m| v.start.is_some_and(|s| s >= m)));
        }
    }

    #[test]
    fn validate_names_the_offending_parameter() {
        let mut values = store(3);
        for (i, e) in ENTRIES.iter().enumerate() {
            values.set_real(3 + i as u32, e.start);
        }
        assert_eq!(validate(&values, 3), Ok(()));
        values.set_real(3 + index::V_T as u32, 0.0);
        let err = validate(&values, 3).expect_err("zero volume accepted");
        assert_eq!(err.name, "cylinder.V_t");
        assert_eq!(err.requirement, "positive");
        values.set_real(3 + index::V_T as u32, 9e-5);
        values.set_real(3 + index::C_D as u32, 1.5);
        assert_eq!(validate(&values, 3).map_err(|e| e.name), Err("valve.C_d"));
    }
}
