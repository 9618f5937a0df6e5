//! Bit-exact byte form of [`ControllerState`] for the FMU state.

use fmi2_export::{StateError, StateReader, StateWriter};

use crate::adaptive_feedforward::FactorEstimator;
use crate::baseline::PidState;
use crate::controller::{ControllerOutputs, ControllerState, JointState};
use crate::history::SignalHistory;
use crate::rgls::{Rgls, Rls};

fn write_rls<const N: usize>(w: &mut StateWriter, rls: &Rls<N>) {
    rls.theta.iter().for_each(|&x| w.f64(x));
    rls.p.iter().flatten().for_each(|&x| w.f64(x));
}

fn read_rls<const N: usize>(r: &mut StateReader<'_>) -> Result<Rls<N>, StateError> {
    let mut rls = Rls::new([0.0; N], [0.0; N]);
    for x in rls.theta.iter_mut().chain(rls.p.iter_mut().flatten()) {
        *x = r.f64()?;
    }
    Ok(rls)
}

fn write_f64s(w: &mut StateWriter, xs: &[f64]) {
    xs.iter().for_each(|&x| w.f64(x));
}

fn read_f64s<const N: usize>(r: &mut StateReader<'_>) -> Result<[f64; N], StateError> {
    let mut a = [0.0; N];
    for x in &mut a {
        *x = r.f64()?;
    }
    Ok(a)
}

pub(super) fn write_state(w: &mut StateWriter, s: &ControllerState) {
    for j in &s.joints {
        write_f64s(w, &j.history.dq);
        write_f64s(w, &j.history.du);
        w.u8(j.history.filled() as u8);
        write_rls(w, &j.estimator.process);
        write_rls(w, &j.estimator.noise);
        write_f64s(w, &j.estimator.residuals);
        w.f64(j.pid.integral);
        w.f64(j.pid.prev_error);
        write_f64s(w, &j.factors.gamma);
        write_f64s(w, &j.factors.p);
    }
    let o = &s.last;
    w.f64(o.t);
    w.u8(o.phase);
    for a in [
        o.q_d,
        o.dq_d,
        o.error,
        o.factor,
        o.u_ff,
        o.du_request,
        o.du,
        o.u,
    ] {
        write_f64s(w, &a);
    }
    for i in 0..2 {
        write_f64s(w, &o.theta[i]);
        write_f64s(w, &o.d[i]);
        write_f64s(w, &o.aff[i]);
        w.bool(o.b0_on_bound[i]);
    }
}

pub(super) fn read_state(r: &mut StateReader<'_>) -> Result<ControllerState, StateError> {
    let mut joint = || -> Result<JointState, StateError> {
        let dq = read_f64s(r)?;
        let du = read_f64s(r)?;
        let filled = r.u8()?;
        if filled > 5 {
            return Err(StateError(format!("history fill {filled} exceeds 5")));
        }
        Ok(JointState {
            history: SignalHistory::from_parts(dq, du, usize::from(filled)),
            estimator: Rgls {
                process: read_rls(r)?,
                noise: read_rls(r)?,
                residuals: read_f64s(r)?,
            },
            pid: PidState {
                integral: r.f64()?,
                prev_error: r.f64()?,
            },
            factors: FactorEstimator {
                gamma: read_f64s(r)?,
                p: read_f64s(r)?,
            },
        })
    };
    let joints = [joint()?, joint()?];
    let mut last = ControllerOutputs {
        t: r.f64()?,
        phase: r.u8()?,
        ..ControllerOutputs::default()
    };
    for a in [
        &mut last.q_d,
        &mut last.dq_d,
        &mut last.error,
        &mut last.factor,
        &mut last.u_ff,
        &mut last.du_request,
        &mut last.du,
        &mut last.u,
    ] {
        *a = read_f64s(r)?;
    }
    for i in 0..2 {
        last.theta[i] = read_f64s(r)?;
        last.d[i] = read_f64s(r)?;
        last.aff[i] = read_f64s(r)?;
        last.b0_on_bound[i] = r.bool()?;
    }
    Ok(ControllerState { joints, last })
}
