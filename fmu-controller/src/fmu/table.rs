//! The interface table of `AdaptiveController`: value references, design defaults, units, enumerations and
//! the variables, from which the export layer derives the GUID, the value store and modelDescription.xml.

use fmi2_export::table::{EnumItem, UNNUMBERED, item_names, item_value, numbered};
use fmi2_export::{Dependencies, EnumTypeDecl, Experiment, ModelInfo, UnitDecl, Variable};

use crate::controller::FeedbackKind;
use crate::feedforward::{FactorRule, FeedforwardKind};
use crate::scheme::Scheme;

/// Value references (Real unless noted), taken by name from the numbered table: none is written as a number, and
/// a misspelt name or a wrong base type stops the build.
pub mod vr {
    use super::VARIABLES as TABLE;
    use fmi2_export::BaseType::{Boolean, Integer, Real};
    use fmi2_export::table::{value_reference as one, value_references as all};

    /// `time`.
    pub const TIME: u32 = one(&TABLE, Real, "time");
    /// `joint[i].q`.
    pub const Q: [u32; 2] = all(&TABLE, Real, ["joint[1].q", "joint[2].q"]);
    /// `ref_in[i].q`.
    pub const REF_IN_Q: [u32; 2] = all(&TABLE, Real, ["ref_in[1].q", "ref_in[2].q"]);
    /// `ref_in[i].dq`.
    pub const REF_IN_DQ: [u32; 2] = all(&TABLE, Real, ["ref_in[1].dq", "ref_in[2].dq"]);
    /// `ref_in[i].ddq`.
    pub const REF_IN_DDQ: [u32; 2] = all(&TABLE, Real, ["ref_in[1].ddq", "ref_in[2].ddq"]);
    /// `valve[i].u`.
    pub const VALVE_U: [u32; 2] = all(&TABLE, Real, ["valve[1].u", "valve[2].u"]);
    /// `ref[i].q`.
    pub const REF_Q: [u32; 2] = all(&TABLE, Real, ["ref[1].q", "ref[2].q"]);
    /// `ref[i].dq`.
    pub const REF_DQ: [u32; 2] = all(&TABLE, Real, ["ref[1].dq", "ref[2].dq"]);
    /// `error[i]`.
    pub const ERROR: [u32; 2] = all(&TABLE, Real, ["error[1]", "error[2]"]);
    /// `ff[i].u`.
    pub const FF_U: [u32; 2] = all(&TABLE, Real, ["ff[1].u", "ff[2].u"]);
    /// `fb[i].du`.
    pub const FB_DU: [u32; 2] = all(&TABLE, Real, ["fb[1].du", "fb[2].du"]);
    /// `factor[i]`.
    pub const FACTOR: [u32; 2] = all(&TABLE, Real, ["factor[1]", "factor[2]"]);
    /// `est[i].a1, a2, b0, b1, d1, d2`.
    pub const EST: [[u32; 6]; 2] = [
        all(
            &TABLE,
            Real,
            [
                "est[1].a1",
                "est[1].a2",
                "est[1].b0",
                "est[1].b1",
                "est[1].d1",
                "est[1].d2",
            ],
        ),
        all(
            &TABLE,
            Real,
            [
                "est[2].a1",
                "est[2].a2",
                "est[2].b0",
                "est[2].b1",
                "est[2].d1",
                "est[2].d2",
            ],
        ),
    ];
    /// `Ts`.
    pub const TS: u32 = one(&TABLE, Real, "Ts");
    /// `gamma_down[i]`.
    pub const GAMMA_DOWN: [u32; 2] = all(&TABLE, Real, ["gamma_down[1]", "gamma_down[2]"]);
    /// `pressure_rate_step`.
    pub const PRESSURE_RATE_STEP: u32 = one(&TABLE, Real, "pressure_rate_step");
    /// `traj.q_start[i]`.
    pub const TRAJ_Q_START: [u32; 2] = all(&TABLE, Real, ["traj.q_start[1]", "traj.q_start[2]"]);
    /// `traj.q_via[i]`.
    pub const TRAJ_Q_VIA: [u32; 2] = all(&TABLE, Real, ["traj.q_via[1]", "traj.q_via[2]"]);
    /// `traj.t_rest`.
    pub const TRAJ_T_REST: u32 = one(&TABLE, Real, "traj.t_rest");
    /// `traj.T[i]`.
    pub const TRAJ_T: [u32; 2] = all(&TABLE, Real, ["traj.T[1]", "traj.T[2]"]);
    /// `traj.t_end`.
    pub const TRAJ_T_END: u32 = one(&TABLE, Real, "traj.t_end");
    /// `mu[i]`.
    pub const MU: [u32; 2] = all(&TABLE, Real, ["mu[1]", "mu[2]"]);
    /// `Kp[i]`.
    pub const KP: [u32; 2] = all(&TABLE, Real, ["Kp[1]", "Kp[2]"]);
    /// `Ki[i]`.
    pub const KI: [u32; 2] = all(&TABLE, Real, ["Ki[1]", "Ki[2]"]);
    /// `Kd[i]`.
    pub const KD: [u32; 2] = all(&TABLE, Real, ["Kd[1]", "Kd[2]"]);
    /// `theta0[i].a1, a2, b0, b1`, `d0[i].d1, d2`.
    pub const THETA0: [[u32; 6]; 2] = [
        all(
            &TABLE,
            Real,
            [
                "theta0[1].a1",
                "theta0[1].a2",
                "theta0[1].b0",
                "theta0[1].b1",
                "d0[1].d1",
                "d0[1].d2",
            ],
        ),
        all(
            &TABLE,
            Real,
            [
                "theta0[2].a1",
                "theta0[2].a2",
                "theta0[2].b0",
                "theta0[2].b1",
                "d0[2].d1",
                "d0[2].d2",
            ],
        ),
    ];
    /// `lambda`.
    pub const LAMBDA: u32 = one(&TABLE, Real, "lambda");
    /// `lambda_d`.
    pub const LAMBDA_D: u32 = one(&TABLE, Real, "lambda_d");
    /// `P0.a_std`.
    pub const P0_A_STD: u32 = one(&TABLE, Real, "P0.a_std");
    /// `P0.b_rel_std`.
    pub const P0_B_REL_STD: u32 = one(&TABLE, Real, "P0.b_rel_std");
    /// `Pd0`.
    pub const PD0: u32 = one(&TABLE, Real, "Pd0");
    /// `trace_factor`.
    pub const TRACE_FACTOR: u32 = one(&TABLE, Real, "trace_factor");
    /// `b0_range.lower`.
    pub const B0_RANGE_LOWER: u32 = one(&TABLE, Real, "b0_range.lower");
    /// `b0_range.upper`.
    pub const B0_RANGE_UPPER: u32 = one(&TABLE, Real, "b0_range.upper");
    /// `d_max`.
    pub const D_MAX: u32 = one(&TABLE, Real, "d_max");
    /// First value reference of the robot-fmi parameter block (checked to be followed by the rest of it).
    pub const ROBOT: u32 = robot_fmi::first_vr(&TABLE);
    /// `aff[i].down`.
    pub const AFF_DOWN: [u32; 2] = all(&TABLE, Real, ["aff[1].down", "aff[2].down"]);
    /// `aff[i].up`.
    pub const AFF_UP: [u32; 2] = all(&TABLE, Real, ["aff[1].up", "aff[2].up"]);
    /// `aff.threshold`.
    pub const AFF_THRESHOLD: u32 = one(&TABLE, Real, "aff.threshold");
    /// `aff.lambda`.
    pub const AFF_LAMBDA: u32 = one(&TABLE, Real, "aff.lambda");
    /// `aff.p0`.
    pub const AFF_P0: u32 = one(&TABLE, Real, "aff.p0");
    /// `aff.gamma_min`.
    pub const AFF_GAMMA_MIN: u32 = one(&TABLE, Real, "aff.gamma_min");
    /// `aff.gamma_max`.
    pub const AFF_GAMMA_MAX: u32 = one(&TABLE, Real, "aff.gamma_max");

    /// Integer (enumeration) `scheme`.
    pub const SCHEME: u32 = one(&TABLE, Integer, "scheme");
    /// Integer (enumeration) `feedforward`.
    pub const FEEDFORWARD: u32 = one(&TABLE, Integer, "feedforward");
    /// Integer (enumeration) `factor_rule`.
    pub const FACTOR_RULE: u32 = one(&TABLE, Integer, "factor_rule");
    /// Integer (enumeration) `feedback`.
    pub const FEEDBACK: u32 = one(&TABLE, Integer, "feedback");
    /// Integer `traj.cycles`.
    pub const TRAJ_CYCLES: u32 = one(&TABLE, Integer, "traj.cycles");
    /// Integer (enumeration) `aff.enabled`.
    pub const AFF_ENABLED: u32 = one(&TABLE, Integer, "aff.enabled");

    /// Boolean `reference.external`.
    pub const EXTERNAL_REFERENCE: u32 = one(&TABLE, Boolean, "reference.external");
    /// Boolean `comp_delay`.
    pub const COMP_DELAY: u32 = one(&TABLE, Boolean, "comp_delay");
    /// Boolean `estimate_noise`.
    pub const ESTIMATE_NOISE: u32 = one(&TABLE, Boolean, "estimate_noise");
    /// Boolean `rgls.constant_trace`.
    pub const CONSTANT_TRACE: u32 = one(&TABLE, Boolean, "rgls.constant_trace");
    /// Boolean `rgls.hold_b`.
    pub const HOLD_B: u32 = one(&TABLE, Boolean, "rgls.hold_b");
    /// Boolean outputs `est[i].b0_on_bound`.
    pub const B0_ON_BOUND: [u32; 2] = all(
        &TABLE,
        Boolean,
        ["est[1].b0_on_bound", "est[2].b0_on_bound"],
    );
}

/// Design numbers of MODEL.md §8 at the default robot, trajectory and `Ts` (what [`crate::design::design`]
/// computes, written out because start values must be constants; a unit test keeps them equal bit for bit).
pub mod defaults {
    /// GMV weights μ (mrad²/V²).
    pub const MU: [f64; 2] = [0.7204467057960636, 16.91308817301156];
    /// Proportional gains `K_p` (V/rad).
    pub const KP: [f64; 2] = [61.91377252938719, 12.391421511288394];
    /// Integral gains `K_i` (V/(rad·s)).
    pub const KI: [f64; 2] = [154.78443132346797, 30.978553778220984];
    /// Initial estimates `θ0 = [a1, a2, b0, b1]`.
    pub const THETA0: [[f64; 4]; 2] = [
        [
            -1.778800783071405,
            0.7788007830714049,
            -0.044844644928075786,
            -0.04126065572414869,
        ],
        [
            -1.778800783071405,
            0.7788007830714049,
            -0.2106327875889346,
            -0.19379899086866692,
        ],
    ];
    /// Trajectory start angles, −15° and 70° (rad).
    pub const Q_START: [f64; 2] = [(-15.0f64).to_radians(), 70.0f64.to_radians()];
    /// Trajectory via angles, 30° and 0° (rad).
    pub const Q_VIA: [f64; 2] = [30.0f64.to_radians(), 0.0];
}

/// Units the controller uses beyond robot-fmi's list.
const EXTRA_UNITS: &[UnitDecl] = &[
    UnitDecl::si("rad/s2", [0, 0, -2, 0, 0, 0, 0, 1]),
    UnitDecl::si("V/rad", [1, 2, -3, -1, 0, 0, 0, -1]),
    UnitDecl::si("V/(rad.s)", [1, 2, -4, -1, 0, 0, 0, -1]),
    UnitDecl::si("V.s/rad", [1, 2, -2, -1, 0, 0, 0, -1]),
    UnitDecl {
        name: "mrad/V",
        exponents: [-1, -2, 3, 1, 0, 0, 0, 1],
        factor: 1e-3,
        display: &[],
    },
    UnitDecl {
        name: "mrad2/V2",
        exponents: [-2, -4, 6, 2, 0, 0, 0, 2],
        factor: 1e-6,
        display: &[],
    },
];

const UNITS: [UnitDecl; robot_fmi::UNITS.len() + EXTRA_UNITS.len()] =
    fmi2_export::concat(&[robot_fmi::UNITS, EXTRA_UNITS]);

/// An item of a choice that can defer to the scheme: `scheme`, or one fixed model value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Choice<T> {
    /// "As the scheme says".
    Scheme,
    /// This value, whatever the scheme.
    Fixed(T),
}

impl<T> Choice<T> {
    /// The value chosen, `scheme`'s if the item defers to it.
    pub fn or(self, scheme: T) -> T {
        match self {
            Choice::Scheme => scheme,
            Choice::Fixed(x) => x,
        }
    }
}

/// Items of the `ControlScheme` enumeration, in `Scheme::ALL` order.
#[rustfmt::skip]
pub const SCHEME_ITEMS: [EnumItem<Scheme>; 13] = [
    ("FF_geo", "Geometric feedforward only", Scheme::FfGeo),
    ("FF_modgeo", "Geometric feedforward with the paper's gravity factors only", Scheme::FfModgeo),
    ("FF_complete", "Complete (inverse dynamics) compensation only", Scheme::FfComplete),
    ("P_only", "Proportional feedback, no feedforward", Scheme::POnly),
    ("PID_only", "PID feedback, no feedforward", Scheme::PidOnly),
    ("modgeo_P", "Modified geometric feedforward plus P feedback", Scheme::ModgeoP),
    ("geo_GMV", "Geometric feedforward plus adaptive GMV", Scheme::GeoGmv),
    ("modgeo_GMV", "Modified geometric feedforward plus adaptive GMV (the paper's scheme)", Scheme::ModgeoGmv),
    ("complete_GMV", "Complete compensation plus adaptive GMV", Scheme::CompleteGmv),
    ("modgeo_GMVfixed", "Modified geometric feedforward plus GMV with frozen initial estimates", Scheme::ModgeoGmvFixed),
    ("modgeo_general_GMV", "Geometric feedforward with the general gravity rule plus adaptive GMV", Scheme::ModgeoGeneralGmv),
    // Not in the paper; appended so that the items above keep their values.
    ("aff_GMVfixed", "Geometric feedforward with learned per-direction factors plus GMV with frozen initial estimates", Scheme::AffGmvFixed),
    ("aff_GMV", "Geometric feedforward with learned per-direction factors plus adaptive GMV", Scheme::AffGmv),
];

/// Items of `FeedforwardChoice`.
#[rustfmt::skip]
pub const FEEDFORWARD_ITEMS: [EnumItem<Choice<FeedforwardKind>>; 5] = [
    ("scheme", "As the scheme says", Choice::Scheme),
    ("none", "No feedforward", Choice::Fixed(FeedforwardKind::None)),
    ("geometric", "Geometric compensation", Choice::Fixed(FeedforwardKind::Geometric)),
    ("modified", "Geometric compensation times the gravity factor", Choice::Fixed(FeedforwardKind::Modified)),
    ("complete", "Inverse dynamics plus static actuator inverse", Choice::Fixed(FeedforwardKind::Complete)),
];

/// Items of `FactorRuleChoice`.
#[rustfmt::skip]
pub const FACTOR_RULE_ITEMS: [EnumItem<Choice<FactorRule>>; 3] = [
    ("scheme", "As the scheme says", Choice::Scheme),
    ("paper", "Link 1 in segment 2, link 2 in segment 1", Choice::Fixed(FactorRule::Paper)),
    ("general", "Whenever the joint moves in the gravity-assisted direction", Choice::Fixed(FactorRule::General)),
];

/// Items of `FeedbackChoice`.
#[rustfmt::skip]
pub const FEEDBACK_ITEMS: [EnumItem<Choice<FeedbackKind>>; 6] = [
    ("scheme", "As the scheme says", Choice::Scheme),
    ("none", "Open loop", Choice::Fixed(FeedbackKind::None)),
    ("P", "Proportional", Choice::Fixed(FeedbackKind::P)),
    ("PID", "PID with conditional-integration anti-windup", Choice::Fixed(FeedbackKind::Pid)),
    ("GMV", "GMV with RGLS adaptation", Choice::Fixed(FeedbackKind::Gmv)),
    ("GMV_frozen", "GMV with the initial estimates frozen", Choice::Fixed(FeedbackKind::GmvFrozen)),
];

/// Items of `AdaptiveFeedforwardChoice` (the value is whether the learned factors are on).
#[rustfmt::skip]
pub const AFF_ITEMS: [EnumItem<Choice<bool>>; 3] = [
    ("scheme", "As the scheme says (on for the aff_* schemes)", Choice::Scheme),
    ("off", "The scheme's feedforward as it is", Choice::Fixed(false)),
    ("on", "The scheme's feedforward times factors learned from the applied command", Choice::Fixed(true)),
];

/// Item value of `modgeo_GMV`.
pub(super) const DEFAULT_SCHEME: i32 = item_value(&SCHEME_ITEMS, "modgeo_GMV");

/// Item value of `scheme` in each choice enumeration.
const AS_SCHEME: i32 = item_value(&FEEDFORWARD_ITEMS, "scheme");

const ENUM_TYPES: &[EnumTypeDecl] = &[
    EnumTypeDecl {
        name: "ControlScheme",
        description: "The controller variants: feedforward, gravity factor and feedback",
        items: &item_names(&SCHEME_ITEMS),
    },
    EnumTypeDecl {
        name: "FeedforwardChoice",
        description: "Feedforward compensation",
        items: &item_names(&FEEDFORWARD_ITEMS),
    },
    EnumTypeDecl {
        name: "FactorRuleChoice",
        description: "When the gravity factor of the modified compensation applies",
        items: &item_names(&FACTOR_RULE_ITEMS),
    },
    EnumTypeDecl {
        name: "FeedbackChoice",
        description: "Feedback law",
        items: &item_names(&FEEDBACK_ITEMS),
    },
    EnumTypeDecl {
        name: "AdaptiveFeedforwardChoice",
        description: "Learned per-direction feedforward factors",
        items: &item_names(&AFF_ITEMS),
    },
];

const fn out(name: &'static str, unit: Option<&'static str>, d: &'static str) -> Variable {
    let mut v = Variable::discrete_output(name, UNNUMBERED)
        .depends(Dependencies::None)
        .initially_depends(Dependencies::None)
        .describe(d);
    v.unit = unit;
    v
}

const fn input(name: &'static str, start: f64, unit: &'static str, d: &'static str) -> Variable {
    Variable::real_input(name, UNNUMBERED, start)
        .unit(unit)
        .describe(d)
}

const fn par(
    name: &'static str,
    start: f64,
    unit: Option<&'static str>,
    d: &'static str,
) -> Variable {
    let mut v = Variable::real_parameter(name, UNNUMBERED, start).describe(d);
    v.unit = unit;
    v
}

const RAD: Option<&str> = Some("rad");
const RAD_S: Option<&str> = Some("rad/s");
const S: Option<&str> = Some("s");
const V: Option<&str> = Some("V");
const MRAD_V: Option<&str> = Some("mrad/V");
const MU_UNIT: Option<&str> = Some("mrad2/V2");

/// What `ref[i].q`, `ref[i].dq` are computed from at the exit of initialization mode: the external reference input
/// if `reference.external`, else the internal trajectory at the start time.
const fn initial_reference(
    input: &'static str,
    trajectory: [&'static str; 2],
) -> [&'static str; 9] {
    [
        input,
        "reference.external",
        trajectory[0],
        trajectory[1],
        "traj.t_rest",
        "traj.T[1]",
        "traj.T[2]",
        "traj.t_end",
        "traj.cycles",
    ]
}
const REF1_Q: Dependencies = Dependencies::On(&initial_reference(
    "ref_in[1].q",
    ["traj.q_start[1]", "traj.q_via[1]"],
));
const REF1_DQ: Dependencies = Dependencies::On(&initial_reference(
    "ref_in[1].dq",
    ["traj.q_start[1]", "traj.q_via[1]"],
));
const REF2_Q: Dependencies = Dependencies::On(&initial_reference(
    "ref_in[2].q",
    ["traj.q_start[2]", "traj.q_via[2]"],
));
const REF2_DQ: Dependencies = Dependencies::On(&initial_reference(
    "ref_in[2].dq",
    ["traj.q_start[2]", "traj.q_via[2]"],
));

/// The controller's own variables; the robot-fmi block follows them.
#[rustfmt::skip]
const OWN_VARIABLES: [Variable; 83] = {
    use defaults::{KI, KP, MU, Q_START, Q_VIA, THETA0};
    [
        Variable::time(UNNUMBERED),
        // Inputs.
        input("joint[1].q", Q_START[0], "rad", "Measured angle of joint 1").display("deg"),
        input("joint[2].q", Q_START[1], "rad", "Measured angle of joint 2").display("deg"),
        input("ref_in[1].q", Q_START[0], "rad", "External reference angle of joint 1 (used if reference.external)").display("deg"),
        input("ref_in[1].dq", 0.0, "rad/s", "External reference velocity of joint 1 (used if reference.external)"),
        input("ref_in[1].ddq", 0.0, "rad/s2", "External reference acceleration of joint 1 (used if reference.external)"),
        input("ref_in[2].q", Q_START[1], "rad", "External reference angle of joint 2 (used if reference.external)").display("deg"),
        input("ref_in[2].dq", 0.0, "rad/s", "External reference velocity of joint 2 (used if reference.external)"),
        input("ref_in[2].ddq", 0.0, "rad/s2", "External reference acceleration of joint 2 (used if reference.external)"),
        // Outputs.
        out("valve[1].u", V, "Saturated valve command of joint 1"),
        out("valve[2].u", V, "Saturated valve command of joint 2"),
        out("ref[1].q", RAD, "Desired angle of joint 1 at the latest sample").display("deg").initially_depends(REF1_Q),
        out("ref[1].dq", RAD_S, "Desired velocity of joint 1 at the latest sample").initially_depends(REF1_DQ),
        out("ref[2].q", RAD, "Desired angle of joint 2 at the latest sample").display("deg").initially_depends(REF2_Q),
        out("ref[2].dq", RAD_S, "Desired velocity of joint 2 at the latest sample").initially_depends(REF2_DQ),
        out("error[1]", RAD, "Tracking error q_d - q of joint 1").display("deg"),
        out("error[2]", RAD, "Tracking error q_d - q of joint 2").display("deg"),
        out("ff[1].u", V, "Feedforward of joint 1, gravity factor included"),
        out("ff[2].u", V, "Feedforward of joint 2, gravity factor included"),
        out("fb[1].du", V, "Applied feedback of joint 1, valve[1].u - ff[1].u"),
        out("fb[2].du", V, "Applied feedback of joint 2, valve[2].u - ff[2].u"),
        out("factor[1]", None, "Gravity factor applied to the feedforward of joint 1"),
        out("factor[2]", None, "Gravity factor applied to the feedforward of joint 2"),
        out("est[1].a1", None, "Estimate a1 of joint 1").initially_depends(Dependencies::On(&["theta0[1].a1"])),
        out("est[1].a2", None, "Estimate a2 of joint 1").initially_depends(Dependencies::On(&["theta0[1].a2"])),
        out("est[1].b0", MRAD_V, "Estimate b0 of joint 1").initially_depends(Dependencies::On(&["theta0[1].b0"])),
        out("est[1].b1", MRAD_V, "Estimate b1 of joint 1").initially_depends(Dependencies::On(&["theta0[1].b1"])),
        out("est[1].d1", None, "Noise-model estimate d1 of joint 1").initially_depends(Dependencies::On(&["d0[1].d1"])),
        out("est[1].d2", None, "Noise-model estimate d2 of joint 1").initially_depends(Dependencies::On(&["d0[1].d2"])),
        out("est[2].a1", None, "Estimate a1 of joint 2").initially_depends(Dependencies::On(&["theta0[2].a1"])),
        out("est[2].a2", None, "Estimate a2 of joint 2").initially_depends(Dependencies::On(&["theta0[2].a2"])),
        out("est[2].b0", MRAD_V, "Estimate b0 of joint 2").initially_depends(Dependencies::On(&["theta0[2].b0"])),
        out("est[2].b1", MRAD_V, "Estimate b1 of joint 2").initially_depends(Dependencies::On(&["theta0[2].b1"])),
        out("est[2].d1", None, "Noise-model estimate d1 of joint 2").initially_depends(Dependencies::On(&["d0[2].d1"])),
        out("est[2].d2", None, "Noise-model estimate d2 of joint 2").initially_depends(Dependencies::On(&["d0[2].d2"])),
        // Real parameters.
        par("Ts", 2e-3, S, "Sample time of the controller").min(0.0),
        par("gamma_down[1]", 0.7, None, "Gravity factor of joint 1 when it moves down"),
        par("gamma_down[2]", 0.8, None, "Gravity factor of joint 2 when it moves down"),
        par("pressure_rate_step", 1e-4, S, "Central-difference step of dP_d/dt in the complete compensation").min(0.0),
        par("traj.q_start[1]", Q_START[0], RAD, "Start and end angle of joint 1").display("deg"),
        par("traj.q_start[2]", Q_START[1], RAD, "Start and end angle of joint 2").display("deg"),
        par("traj.q_via[1]", Q_VIA[0], RAD, "Angle of joint 1 at the end of segment 1").display("deg"),
        par("traj.q_via[2]", Q_VIA[1], RAD, "Angle of joint 2 at the end of segment 1").display("deg"),
        par("traj.t_rest", 0.2, S, "Rest before segment 1"),
        par("traj.T[1]", 1.0, S, "Duration of segment 1").min(0.0),
        par("traj.T[2]", 1.0, S, "Duration of segment 2").min(0.0),
        par("traj.t_end", 2.6, S, "End of the run; the reference rests after segment 2"),
        par("mu[1]", MU[0], MU_UNIT, "GMV control weight of joint 1").min(0.0),
        par("mu[2]", MU[1], MU_UNIT, "GMV control weight of joint 2").min(0.0),
        par("Kp[1]", KP[0], Some("V/rad"), "Proportional gain of joint 1 (P and PID)"),
        par("Kp[2]", KP[1], Some("V/rad"), "Proportional gain of joint 2 (P and PID)"),
        par("Ki[1]", KI[0], Some("V/(rad.s)"), "Integral gain of joint 1 (PID)"),
        par("Ki[2]", KI[1], Some("V/(rad.s)"), "Integral gain of joint 2 (PID)"),
        par("Kd[1]", 0.0, Some("V.s/rad"), "Derivative gain of joint 1 (PID)"),
        par("Kd[2]", 0.0, Some("V.s/rad"), "Derivative gain of joint 2 (PID)"),
        par("theta0[1].a1", THETA0[0][0], None, "Initial estimate a1 of joint 1"),
        par("theta0[1].a2", THETA0[0][1], None, "Initial estimate a2 of joint 1"),
        par("theta0[1].b0", THETA0[0][2], MRAD_V, "Initial estimate b0 of joint 1; its sign is the known sign of b0"),
        par("theta0[1].b1", THETA0[0][3], MRAD_V, "Initial estimate b1 of joint 1"),
        par("d0[1].d1", 0.0, None, "Initial noise-model estimate d1 of joint 1"),
        par("d0[1].d2", 0.0, None, "Initial noise-model estimate d2 of joint 1"),
        par("theta0[2].a1", THETA0[1][0], None, "Initial estimate a1 of joint 2"),
        par("theta0[2].a2", THETA0[1][1], None, "Initial estimate a2 of joint 2"),
        par("theta0[2].b0", THETA0[1][2], MRAD_V, "Initial estimate b0 of joint 2; its sign is the known sign of b0"),
        par("theta0[2].b1", THETA0[1][3], MRAD_V, "Initial estimate b1 of joint 2"),
        par("d0[2].d1", 0.0, None, "Initial noise-model estimate d1 of joint 2"),
        par("d0[2].d2", 0.0, None, "Initial noise-model estimate d2 of joint 2"),
        par("lambda", 0.99, None, "Forgetting factor of the process estimator").range(0.0, 1.0),
        par("lambda_d", 0.99, None, "Forgetting factor of the noise estimator").range(0.0, 1.0),
        par("P0.a_std", 0.1, None, "Prior standard deviation of a1, a2").min(0.0),
        par("P0.b_rel_std", 0.3, None, "Prior standard deviation of b0, b1 relative to theta0").min(0.0),
        par("Pd0", 0.01, None, "Initial covariance (diagonal) of d1, d2").min(0.0),
        par("trace_factor", 100.0, None, "Covariance trace bound as a multiple of the initial trace"),
        par("b0_range.lower", 0.2, None, "Smallest allowed |b0| as a multiple of |theta0.b0|").min(0.0),
        par("b0_range.upper", 5.0, None, "Largest allowed |b0| as a multiple of |theta0.b0|").min(0.0),
        par("d_max", 0.9, None, "Margin of the stability projection of the noise model").range(0.0, 1.0),
        // Enumeration parameters.
        Variable::enum_parameter("scheme", UNNUMBERED, "ControlScheme", DEFAULT_SCHEME).describe("Controller variant; sets the defaults of feedforward, factor_rule and feedback"),
        Variable::enum_parameter("feedforward", UNNUMBERED, "FeedforwardChoice", AS_SCHEME).describe("Feedforward compensation (scheme = as the scheme says)"),
        Variable::enum_parameter("factor_rule", UNNUMBERED, "FactorRuleChoice", AS_SCHEME).describe("Gravity-factor rule (scheme = as the scheme says)"),
        Variable::enum_parameter("feedback", UNNUMBERED, "FeedbackChoice", AS_SCHEME).describe("Feedback law (scheme = as the scheme says)"),
        // Boolean parameters.
        Variable::boolean_parameter("reference.external", UNNUMBERED, false).describe("Track the inputs ref_in[i].* instead of the internal quintic trajectory"),
        Variable::boolean_parameter("comp_delay", UNNUMBERED, false).describe("Apply the command of sample k-1 on [t_k, t_k+1) (full-sample computation delay)"),
        Variable::boolean_parameter("estimate_noise", UNNUMBERED, true).describe("Estimate the noise model D (RGLS); false gives plain RLS"),
    ]
};

/// Variables added after the robot block for the learned feedforward factors, the RGLS safeguards and the
/// repeated trajectory (issue 9), so that the value references of the earlier ones did not change.
#[rustfmt::skip]
const LATER_VARIABLES: [Variable; 15] = [
    out("aff[1].down", None, "Learned feedforward factor of joint 1 while it moves down"),
    out("aff[1].up", None, "Learned feedforward factor of joint 1 while it moves up or rests"),
    out("aff[2].down", None, "Learned feedforward factor of joint 2 while it moves down"),
    out("aff[2].up", None, "Learned feedforward factor of joint 2 while it moves up or rests"),
    par("aff.threshold", 0.2, V, "Smallest |base feedforward| at which a sample updates the learned factor").min(0.0),
    par("aff.lambda", 0.998, None, "Forgetting factor of the learned-factor estimators").range(0.0, 1.0),
    par("aff.p0", 0.01, None, "Prior variance of each learned factor (covariance cap: 100 times this)").min(0.0),
    par("aff.gamma_min", 0.3, None, "Lower clip of the learned factors").min(0.0),
    par("aff.gamma_max", 2.0, None, "Upper clip of the learned factors").min(0.0),
    Variable::integer_parameter("traj.cycles", UNNUMBERED, 1).min(1.0).describe("Number of back-to-back repetitions of the trajectory (period max(traj.t_end, traj.t_rest + traj.T[1] + traj.T[2]))"),
    Variable::enum_parameter("aff.enabled", UNNUMBERED, "AdaptiveFeedforwardChoice", AS_SCHEME).describe("Learned feedforward factors (scheme = as the scheme says)"),
    Variable::boolean_parameter("rgls.constant_trace", UNNUMBERED, false).describe("Run both RGLS loops with lambda = 1 and a covariance rescaled to its initial trace (instead of lambda, lambda_d, trace_factor)"),
    Variable::boolean_parameter("rgls.hold_b", UNNUMBERED, false).describe("Hold b0, b1 at theta0 and estimate only a1, a2"),
    Variable::boolean_output("est[1].b0_on_bound", UNNUMBERED).depends(Dependencies::None).initially_depends(Dependencies::None).describe("The estimate b0 of joint 1 sits on a bound of b0_range"),
    Variable::boolean_output("est[2].b0_on_bound", UNNUMBERED).depends(Dependencies::None).initially_depends(Dependencies::None).describe("The estimate b0 of joint 2 sits on a bound of b0_range"),
];

const N_VARIABLES: usize = OWN_VARIABLES.len() + robot_fmi::N_PARAMS + LATER_VARIABLES.len();

/// The whole table, numbered: value references are positions, and [`vr`] reads them back by name.
static VARIABLES: [Variable; N_VARIABLES] = numbered(fmi2_export::concat(&[
    &OWN_VARIABLES,
    &robot_fmi::parameters(),
    &LATER_VARIABLES,
]));

/// The interface table of `AdaptiveController`.
pub const INFO: ModelInfo = ModelInfo {
    model_name: "AdaptiveController",
    model_identifier: "AdaptiveController",
    description: "Adaptive geometrical compensation controller of a two-link hydraulic manipulator: \
                  feedforward (geometric, modified, complete), RGLS-adaptive GMV feedback and baselines, \
                  sampled at Ts",
    author: "hydroarm",
    version: env!("CARGO_PKG_VERSION"),
    default_experiment: Experiment {
        start_time: 0.0,
        stop_time: 2.6,
        step_size: 0.002,
        tolerance: None,
    },
    units: &UNITS,
    enum_types: ENUM_TYPES,
    variables: &VARIABLES,
    max_input_derivative_order: 0,
};
