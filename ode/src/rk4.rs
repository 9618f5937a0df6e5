//! Classic fixed-step fourth-order Runge–Kutta.

use crate::{OdeError, OdeSystem, Stats};

/// Fixed-step RK4: an interval is split into the fewest equal sub-steps not longer than `h_max`.
#[derive(Debug, Clone)]
pub struct Rk4<const N: usize> {
    /// Largest sub-step length.
    pub h_max: f64,
    /// Most sub-steps of one call: an interval that needs more is refused before any is taken
    /// (an unbounded count let one call run for days), as dopri5 stops at its `max_steps`.
    pub max_steps: u64,
    k: [[f64; N]; 4],
    y_stage: [f64; N],
}

/// Relative slack when counting sub-steps, so that an interval that is a whole multiple of `h_max` up to
/// rounding (e.g. 2 ms / 0.5 ms) is not split into one extra step.
const COUNT_SLACK: f64 = 1e-9;

/// The default [`Rk4::max_steps`]: ten times dopri5's default, since a fixed step is never
/// rejected and its cost is known in advance (about a second of a small system).
pub const MAX_STEPS: u64 = 1_000_000;

impl<const N: usize> Rk4<N> {
    /// An RK4 integrator with sub-steps of at most `h_max`.
    pub fn new(h_max: f64) -> Self {
        Self {
            h_max,
            max_steps: MAX_STEPS,
            k: [[0.0; N]; 4],
            y_stage: [0.0; N],
        }
    }

    /// Integrates `x` from `t0` to exactly `t1` (`t0 ≤ t1`) in `n = ceil((t1 − t0)/h_max)` equal sub-steps, with
    /// sub-step times `t0 + k h` (no accumulated rounding).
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
            && self.h_max > 0.0
            && self.h_max.is_finite())
        {
            return Err(OdeError::InvalidInput);
        }
        let mut stats = Stats::default();
        if t1 == t0 {
            return Ok(stats);
        }
        let ratio = (t1 - t0) / self.h_max;
        let n = (ratio * (1.0 - COUNT_SLACK)).ceil().max(1.0);
        if n > self.max_steps as f64 {
            return Err(OdeError::TooManySteps {
                t: t0,
                limit: self.max_steps,
            });
        }
        let h = (t1 - t0) / n;
        let n = n as u64;
        for step in 0..n {
            let t = t0 + step as f64 * h;
            sys.rhs(t, x, &mut self.k[0]);
            self.stage(x, 0.5 * h, 0);
            sys.rhs(t + 0.5 * h, &self.y_stage, &mut self.k[1]);
            self.stage(x, 0.5 * h, 1);
            sys.rhs(t + 0.5 * h, &self.y_stage, &mut self.k[2]);
            self.stage(x, h, 2);
            sys.rhs(t + h, &self.y_stage, &mut self.k[3]);
            let mut finite = true;
            for i in 0..N {
                let k = &self.k;
                x[i] += h / 6.0 * (k[0][i] + 2.0 * (k[1][i] + k[2][i]) + k[3][i]);
                finite &= x[i].is_finite();
            }
            stats.steps += 1;
            stats.rhs_evals += 4;
            if !finite {
                return Err(OdeError::NonFinite { t });
            }
        }
        Ok(stats)
    }

    /// `y_stage = x + h k_j`.
    fn stage(&mut self, x: &[f64; N], h: f64, j: usize) {
        for ((y, xi), ki) in self.y_stage.iter_mut().zip(x).zip(&self.k[j]) {
            *y = xi + h * ki;
        }
    }
}
