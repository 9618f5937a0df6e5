//! Dormand–Prince 5(4) with FSAL and Hairer's PI step-size control.
//!
//! Coefficients and controller constants follow Hairer, Nørsett & Wanner, *Solving Ordinary Differential
//! Equations I* (2nd ed., sec. II.4 and II.5) and the structure of their `DOPRI5` code.

use crate::{OdeError, OdeSystem, Stats};

/// Error tolerances: component `i` is accepted if its error estimate is below `atol[i] + rtol·|x_i|` (in RMS).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances<const N: usize> {
    /// Relative tolerance, the same for all components.
    pub rtol: f64,
    /// Absolute tolerance per component, in the component's unit.
    pub atol: [f64; N],
}

impl<const N: usize> Tolerances<N> {
    /// The same absolute tolerance for every component.
    pub fn uniform(rtol: f64, atol: f64) -> Self {
        Self {
            rtol,
            atol: [atol; N],
        }
    }

    fn is_valid(&self) -> bool {
        self.rtol >= 0.0
            && self.rtol.is_finite()
            && self.atol.iter().all(|a| *a >= 0.0 && a.is_finite())
    }
}

/// Stage times c2..c5; c6 = c7 = 1.
const C: [f64; 5] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0];
const A2: [f64; 1] = [1.0 / 5.0];
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
/// Fifth-order weights; also the last stage's row (first same as last).
const B: [f64; 6] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
/// Difference between the fifth- and the embedded fourth-order weights (stages 1..7).
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// Safety factor of the step proposal.
const SAFE: f64 = 0.9;
/// Largest step decrease (h_new ≥ h/5) and increase (h_new ≤ 10 h) per step.
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
/// PI controller: h_new = h · err^(−α) · err_old^β with α = 1/5 − 0.75 β (Hairer's recommended β = 0.04).
const PI_BETA: f64 = 0.04;
const PI_ALPHA: f64 = 0.2 - 0.75 * PI_BETA;
/// Lower bound of the remembered error, so that an exact step does not freeze the controller.
const ERR_OLD_MIN: f64 = 1e-4;
/// Steps within this factor of the remaining interval are stretched to land on it (avoids a sliver step).
const STRETCH: f64 = 1.01;

/// Dormand–Prince 5(4) integrator for an `N`-dimensional system, with all stage buffers inside.
#[derive(Debug, Clone)]
pub struct Dopri5<const N: usize> {
    /// Error tolerances.
    pub tol: Tolerances<N>,
    /// Largest step size (default: unbounded).
    pub h_max: f64,
    /// Largest number of attempted steps per `integrate` call (default 100 000).
    pub max_steps: u64,
    /// Step size to try first in the next call; 0 means "unknown, estimate it".
    h_guess: f64,
    /// Error of the last accepted step, memory of the PI controller.
    err_old: f64,
    k: [[f64; N]; 7],
    y_stage: [f64; N],
    y_new: [f64; N],
}

/// Number of `f64`s in [`Dopri5::state`].
pub const DOPRI5_STATE_LEN: usize = 2;

impl<const N: usize> Dopri5<N> {
    /// A fresh integrator; the first call estimates its initial step size.
    pub fn new(tol: Tolerances<N>) -> Self {
        Self {
            tol,
            h_max: f64::INFINITY,
            max_steps: 100_000,
            h_guess: 0.0,
            err_old: ERR_OLD_MIN,
            k: [[0.0; N]; 7],
            y_stage: [0.0; N],
            y_new: [0.0; N],
        }
    }

    /// The integrator's memory between calls: `[next step size guess, PI controller error memory]`.
    ///
    /// Restoring it with [`Dopri5::set_state`] (with the same settings and the same ODE state) reproduces the
    /// following calls bit for bit.
    pub fn state(&self) -> [f64; DOPRI5_STATE_LEN] {
        [self.h_guess, self.err_old]
    }

    /// Restores a value returned by [`Dopri5::state`]. Values out of range are replaced by the fresh defaults.
    pub fn set_state(&mut self, state: [f64; DOPRI5_STATE_LEN]) {
        let [h, err] = state;
        self.h_guess = if h.is_finite() && h > 0.0 { h } else { 0.0 };
        self.err_old = if err.is_finite() && err >= ERR_OLD_MIN {
            err
        } else {
            ERR_OLD_MIN
        };
    }

    /// Forgets the step size history, as after [`Dopri5::new`] (use after a discontinuous state change).
    pub fn reset(&mut self) {
        self.set_state([0.0, ERR_OLD_MIN]);
    }

    /// Integrates `x` from `t0` to exactly `t1` (`t0 ≤ t1`).
    ///
    /// The first stage is evaluated afresh at `t0`, so the system may change (for instance a held input) between
    /// calls. On error, `x` holds the last accepted state at the time given in the error.
    pub fn integrate<S: OdeSystem<N> + ?Sized>(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        x: &mut [f64; N],
    ) -> Result<Stats, OdeError> {
        if !(t0.is_finite()
            && t1.is_finite()
            && t0 <= t1
            && self.tol.is_valid()
            && self.h_max > 0.0)
        {
            return Err(OdeError::InvalidInput);
        }
        let mut stats = Stats::default();
        if t1 == t0 {
            return Ok(stats);
        }

        sys.rhs(t0, x, &mut self.k[0]);
        stats.rhs_evals += 1;
        if !all_finite(&self.k[0]) || !all_finite(x) {
            return Err(OdeError::NonFinite { t: t0 });
        }

        let h_cap = self.h_max.min(t1 - t0);
        let mut h = if self.h_guess > 0.0 {
            self.h_guess.min(h_cap)
        } else {
            let h0 = self.initial_step(sys, t0, x, h_cap);
            stats.rhs_evals += 1;
            h0
        };
        let mut t = t0;
        let mut last_rejected = false;
        let mut last_non_finite = false;

        loop {
            if stats.steps + stats.rejected >= self.max_steps {
                return Err(OdeError::TooManySteps {
                    t,
                    limit: self.max_steps,
                });
            }
            h = h.min(self.h_max);
            let h_proposed = h;
            let last = t + STRETCH * h >= t1;
            if last {
                h = t1 - t;
            }
            if 0.1 * h <= t.abs() * f64::EPSILON || h <= 0.0 {
                return Err(if last_non_finite {
                    OdeError::NonFinite { t }
                } else {
                    OdeError::StepSizeUnderflow { t }
                });
            }

            // The last step's end is t1 itself, not t + (t1 − t), which may differ in the last bit.
            let t_next = if last { t1 } else { t + h };
            self.trial_step(sys, t, h, t_next, x);
            stats.rhs_evals += 6;
            let err = self.error_norm(h, x);

            if !err.is_finite() {
                // A trial state left the region where the model is defined; retreat without using the estimate.
                stats.rejected += 1;
                last_rejected = true;
                last_non_finite = true;
                h *= FAC_MIN * FAC_MIN;
                continue;
            }
            last_non_finite = false;

            let fac_err = err.powf(PI_ALPHA);
            if err <= 1.0 {
                let fac = (fac_err / self.err_old.powf(PI_BETA) / SAFE)
                    .clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
                let mut h_new = h / fac;
                if last_rejected {
                    // Right after a rejection, do not grow again (Hairer's rule against oscillating step sizes).
                    h_new = h_new.min(h);
                }
                self.err_old = err.max(ERR_OLD_MIN);
                *x = self.y_new;
                self.k[0] = self.k[6];
                stats.steps += 1;
                last_rejected = false;
                if last {
                    // A step shortened to hit t1 says little about the step size the dynamics allow: if its
                    // proposal was capped by the growth limit, keep the unshortened size for the next call.
                    let capped = fac <= 1.0 / FAC_MAX;
                    self.h_guess = if capped && h < h_proposed {
                        h_new.max(h_proposed)
                    } else {
                        h_new
                    };
                    return Ok(stats);
                }
                t = t_next;
                h = h_new;
            } else {
                stats.rejected += 1;
                last_rejected = true;
                h /= (fac_err / SAFE).min(1.0 / FAC_MIN);
            }
        }
    }

    /// Computes stages 2..7 of a step of size `h` from `(t, x)`; `k[0]` must hold `f(t, x)`. The fifth-order
    /// result goes to `y_new` and its derivative (the next step's first stage) to `k[6]`. `t_next` is the step's
    /// end time, at which the last two stages are evaluated (`c6 = c7 = 1`).
    fn trial_step<S: OdeSystem<N> + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        h: f64,
        t_next: f64,
        x: &[f64; N],
    ) {
        self.combine(x, h, &A2);
        sys.rhs(t + C[1] * h, &self.y_stage, &mut self.k[1]);
        self.combine(x, h, &A3);
        sys.rhs(t + C[2] * h, &self.y_stage, &mut self.k[2]);
        self.combine(x, h, &A4);
        sys.rhs(t + C[3] * h, &self.y_stage, &mut self.k[3]);
        self.combine(x, h, &A5);
        sys.rhs(t + C[4] * h, &self.y_stage, &mut self.k[4]);
        self.combine(x, h, &A6);
        sys.rhs(t_next, &self.y_stage, &mut self.k[5]);
        self.combine(x, h, &B);
        self.y_new = self.y_stage;
        sys.rhs(t_next, &self.y_new, &mut self.k[6]);
    }

    /// `y_stage = x + h Σ_j a_j k_j` over the first `M` stages (a fixed length, so that the loops unroll).
    // Indexed loops over constant bounds: the compiler unrolls them (the zipped slices it did not).
    #[allow(clippy::needless_range_loop)]
    fn combine<const M: usize>(&mut self, x: &[f64; N], h: f64, a: &[f64; M]) {
        for i in 0..N {
            let mut sum = 0.0;
            for j in 0..M {
                sum += a[j] * self.k[j][i];
            }
            self.y_stage[i] = x[i] + h * sum;
        }
    }

    /// RMS of the local error estimate, scaled by the tolerances (≤ 1 means acceptable).
    fn error_norm(&self, h: f64, x: &[f64; N]) -> f64 {
        if N == 0 {
            return 0.0;
        }
        let mut sum = 0.0;
        for i in 0..N {
            let mut e = 0.0;
            for (ej, kj) in E.iter().zip(&self.k) {
                e += ej * kj[i];
            }
            let scale = self.tol.atol[i] + self.tol.rtol * x[i].abs().max(self.y_new[i].abs());
            let ratio = h * e / scale;
            sum += ratio * ratio;
        }
        (sum / N as f64).sqrt()
    }

    /// Hairer's starting step estimate from `f(t0, x)` (in `k[0]`) and one explicit Euler probe; uses `k[1]`.
    fn initial_step<S: OdeSystem<N> + ?Sized>(
        &mut self,
        sys: &S,
        t0: f64,
        x: &[f64; N],
        h_cap: f64,
    ) -> f64 {
        let scale: [f64; N] =
            core::array::from_fn(|i| self.tol.atol[i] + self.tol.rtol * x[i].abs());
        let weighted_sq =
            |v: &[f64; N]| -> f64 { v.iter().zip(&scale).map(|(v, s)| (v / s).powi(2)).sum() };
        let dnf = weighted_sq(&self.k[0]);
        let dny = weighted_sq(x);
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            (dny / dnf).sqrt() * 0.01
        };
        h = h.min(h_cap);
        for ((y, xi), fi) in self.y_stage.iter_mut().zip(x).zip(&self.k[0]) {
            *y = xi + h * fi;
        }
        sys.rhs(t0 + h, &self.y_stage, &mut self.k[1]);
        let diff: [f64; N] = core::array::from_fn(|i| self.k[1][i] - self.k[0][i]);
        let der2 = weighted_sq(&diff);
        let der2 = der2.sqrt() / h;
        let der12 = der2.max(dnf.sqrt());
        let h1 = if der12 <= 1e-15 || !der12.is_finite() {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(0.2)
        };
        (100.0 * h).min(h1).min(h_cap)
    }
}

fn all_finite<const N: usize>(v: &[f64; N]) -> bool {
    v.iter().all(|x| x.is_finite())
}
