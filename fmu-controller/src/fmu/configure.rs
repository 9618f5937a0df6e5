//! From parameter values to a validated controller configuration, naming the first invalid parameter.

use fmi2_export::{BaseType, ModelError, Values};

use super::table::{INFO, vr};
use crate::adaptive_feedforward::AffConfig;
use crate::baseline::PidGains;
use crate::controller::{ControllerConfig, FeedbackKind, JointSettings};
use crate::feedforward::{FactorRule, FeedforwardKind};
use crate::rgls::{B0Bounds, RglsConfig};
use crate::scheme::Scheme;
use crate::trajectory::QuinticTrajectory;

/// Options that belong to the FMU rather than to the control algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FmuOptions {
    /// Track `ref_in[i].*` instead of the internal trajectory.
    pub external_reference: bool,
    /// Show the command of the previous sample (full-sample computation delay).
    pub comp_delay: bool,
}

fn invalid(name: &str, value: f64, requirement: &str) -> ModelError {
    ModelError::error(format!(
        "invalid parameter {name} = {value}: must be {requirement}"
    ))
}

/// Fails with the parameter's name unless `ok(value)`.
fn check(
    values: &Values,
    vr: u32,
    ok: impl Fn(f64) -> bool,
    requirement: &str,
) -> Result<f64, ModelError> {
    let x = values.real(vr);
    if ok(x) {
        return Ok(x);
    }
    let name = INFO
        .variables
        .iter()
        .find(|v| v.ty.base() == BaseType::Real && v.vr == vr)
        .map_or("?", |v| v.name);
    Err(invalid(name, x, requirement))
}

fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

fn non_negative(x: f64) -> bool {
    x.is_finite() && x >= 0.0
}

fn enum_item(values: &Values, vr: u32, n: usize, name: &str) -> Result<usize, ModelError> {
    let x = values.integer(vr);
    usize::try_from(x)
        .ok()
        .filter(|&i| (1..=n).contains(&i))
        .ok_or_else(|| invalid(name, f64::from(x), "an item of its enumeration"))
}

/// The controller configuration and FMU options the parameters in `values` describe, or the first invalid
/// parameter by name.
pub fn configure(values: &Values) -> Result<(ControllerConfig, FmuOptions), ModelError> {
    let scheme = Scheme::ALL[enum_item(values, vr::SCHEME, Scheme::ALL.len(), "scheme")? - 1];
    let (scheme_ff, scheme_rule) = scheme.feedforward();
    let feedforward = match enum_item(values, vr::FEEDFORWARD, 5, "feedforward")? {
        1 => scheme_ff,
        2 => FeedforwardKind::None,
        3 => FeedforwardKind::Geometric,
        4 => FeedforwardKind::Modified,
        _ => FeedforwardKind::Complete,
    };
    let factor_rule = match enum_item(values, vr::FACTOR_RULE, 3, "factor_rule")? {
        1 => scheme_rule,
        2 => FactorRule::Paper,
        _ => FactorRule::General,
    };
    let feedback = match enum_item(values, vr::FEEDBACK, 6, "feedback")? {
        1 => scheme.feedback(),
        2 => FeedbackKind::None,
        3 => FeedbackKind::P,
        4 => FeedbackKind::Pid,
        5 => FeedbackKind::Gmv,
        _ => FeedbackKind::GmvFrozen,
    };
    let aff_enabled = match enum_item(values, vr::AFF_ENABLED, 3, "aff.enabled")? {
        1 => scheme.adaptive_feedforward(),
        2 => false,
        _ => true,
    };

    robot_fmi::validate(values, vr::ROBOT).map_err(|e| ModelError::error(e.to_string()))?;
    let params = robot_fmi::robot_params(values, vr::ROBOT);

    let pair = |v: [u32; 2]| [values.real(v[0]), values.real(v[1])];
    let trajectory = QuinticTrajectory {
        q_start: pair(vr::TRAJ_Q_START),
        q_via: pair(vr::TRAJ_Q_VIA),
        t_rest: values.real(vr::TRAJ_T_REST),
        segment_durations: [
            check(values, vr::TRAJ_T[0], positive, "positive")?,
            check(values, vr::TRAJ_T[1], positive, "positive")?,
        ],
        t_end: values.real(vr::TRAJ_T_END),
        cycles: {
            let n = values.integer(vr::TRAJ_CYCLES);
            u32::try_from(n)
                .ok()
                .filter(|&c| c >= 1)
                .ok_or_else(|| invalid("traj.cycles", f64::from(n), ">= 1"))?
        },
    };
    let ts = check(values, vr::TS, positive, "positive")?;
    let pressure_rate_step = check(values, vr::PRESSURE_RATE_STEP, positive, "positive")?;
    let forgetting = |l: f64| l > 0.0 && l <= 1.0;
    let lambda = check(values, vr::LAMBDA, forgetting, "in (0, 1]")?;
    let lambda_d = check(values, vr::LAMBDA_D, forgetting, "in (0, 1]")?;
    let a_std = check(values, vr::P0_A_STD, non_negative, "non-negative")?;
    let b_rel_std = check(values, vr::P0_B_REL_STD, non_negative, "non-negative")?;
    let pd0 = check(values, vr::PD0, non_negative, "non-negative")?;
    let trace_factor = check(values, vr::TRACE_FACTOR, |x| x >= 1.0, ">= 1")?;
    let b0_lower = check(values, vr::B0_RANGE_LOWER, positive, "positive")?;
    let b0_upper = check(
        values,
        vr::B0_RANGE_UPPER,
        |x| x.is_finite() && x >= b0_lower,
        ">= b0_range.lower",
    )?;
    let d_max = check(values, vr::D_MAX, |x| (0.0..1.0).contains(&x), "in [0, 1)")?;
    let aff_gamma_min = check(
        values,
        vr::AFF_GAMMA_MIN,
        |x| positive(x) && x <= 1.0,
        "in (0, 1]",
    )?;
    let aff = AffConfig {
        enabled: aff_enabled,
        threshold: check(values, vr::AFF_THRESHOLD, non_negative, "non-negative")?,
        lambda: check(values, vr::AFF_LAMBDA, forgetting, "in (0, 1]")?,
        p0: check(values, vr::AFF_P0, positive, "positive")?,
        gamma_min: aff_gamma_min,
        gamma_max: check(
            values,
            vr::AFF_GAMMA_MAX,
            |x| x.is_finite() && x >= 1.0,
            ">= 1 (the factors start at 1)",
        )?,
    };

    let mut joints = [0, 1].map(|_| JointSettings {
        theta0: [0.0; 4],
        d0: [0.0; 2],
        mu: 0.0,
        pid: PidGains {
            kp: 0.0,
            ki: 0.0,
            kd: 0.0,
        },
        rgls: RglsConfig {
            lambda,
            lambda_d,
            p0: [0.0; 4],
            pd0: [pd0; 2],
            trace_factor,
            b0_bounds: None,
            d_max,
            estimate_noise: values.boolean(vr::ESTIMATE_NOISE),
            constant_trace: values.boolean(vr::CONSTANT_TRACE),
            hold_b: values.boolean(vr::HOLD_B),
        },
    });
    for (i, j) in joints.iter_mut().enumerate() {
        let base = vr::THETA0[i];
        j.theta0 = core::array::from_fn(|n| values.real(base + n as u32));
        j.d0 = [values.real(base + 4), values.real(base + 5)];
        let b0 = check(values, base + 2, |x| x.is_finite() && x != 0.0, "nonzero")?;
        j.mu = check(values, vr::MU[i], non_negative, "non-negative")?;
        j.pid = PidGains {
            kp: values.real(vr::KP[i]),
            ki: values.real(vr::KI[i]),
            kd: values.real(vr::KD[i]),
        };
        // The same formulas as `design`, so that the defaults reproduce it bit for bit.
        j.rgls.p0 = [
            a_std * a_std,
            a_std * a_std,
            (b_rel_std * j.theta0[2]).powi(2),
            (b_rel_std * j.theta0[3]).powi(2),
        ];
        j.rgls.b0_bounds = Some(B0Bounds {
            sign: b0.signum(),
            min_abs: b0_lower * b0.abs(),
            max_abs: b0_upper * b0.abs(),
        });
    }

    let config = ControllerConfig {
        params,
        trajectory,
        ts,
        feedforward,
        factor_rule,
        gamma_down: pair(vr::GAMMA_DOWN),
        pressure_rate_step,
        feedback,
        joints,
        aff,
    };
    // A backstop for the rules of the control crate not mirrored above.
    config
        .validate()
        .map_err(|e| ModelError::error(format!("invalid controller configuration: {e}")))?;
    let options = FmuOptions {
        external_reference: values.boolean(vr::EXTERNAL_REFERENCE),
        comp_delay: values.boolean(vr::COMP_DELAY),
    };
    Ok((config, options))
}
