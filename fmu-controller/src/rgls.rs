//! Recursive generalised least squares (Clarke 1967; Hastings-James & Sage 1969), MODEL.md §7.3.
//!
//! Two coupled RLS loops per joint: the process loop estimates `θ = [a1, a2, b0, b1]` from data filtered by the
//! current noise model `D̂`, the noise loop estimates `d = [d1, d2]` from the residual sequence `ξ̂`. Filtering by
//! `D̂` whitens the equation error, which removes the bias plain least squares has under coloured noise.

use crate::history::SignalHistory;

/// One recursive least-squares estimator with exponential forgetting and a covariance trace bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rls<const N: usize> {
    /// Parameter estimate.
    pub theta: [f64; N],
    /// Covariance matrix, kept symmetric.
    pub p: [[f64; N]; N],
}

impl<const N: usize> Rls<N> {
    /// Estimator at `theta0` with diagonal covariance `p0_diag`.
    pub fn new(theta0: [f64; N], p0_diag: [f64; N]) -> Self {
        let mut p = [[0.0; N]; N];
        for (i, row) in p.iter_mut().enumerate() {
            row[i] = p0_diag[i];
        }
        Self { theta: theta0, p }
    }

    /// Trace of the covariance.
    pub fn trace(&self) -> f64 {
        (0..N).map(|i| self.p[i][i]).sum()
    }

    /// One update with regressor `phi` and measurement `y` (prediction error `ε = y − φᵀθ`).
    ///
    /// `K = Pφ/(λ + φᵀPφ)`, `θ ← θ + Kε`, `P ← (P − K(Pφ)ᵀ)/λ`, symmetrised; if `tr P > trace_max`, `P` is scaled
    /// down to that trace so that forgetting cannot wind the covariance up without bound.
    #[allow(
        clippy::needless_range_loop,
        reason = "index form mirrors the matrix formulas"
    )]
    pub fn update(&mut self, phi: &[f64; N], y: f64, lambda: f64, trace_max: f64) {
        let mut eps = y;
        let mut p_phi = [0.0; N];
        for i in 0..N {
            eps -= phi[i] * self.theta[i];
            for j in 0..N {
                p_phi[i] += self.p[i][j] * phi[j];
            }
        }
        let mut denom = lambda;
        for i in 0..N {
            denom += phi[i] * p_phi[i];
        }
        let mut gain = [0.0; N];
        for i in 0..N {
            gain[i] = p_phi[i] / denom;
            self.theta[i] += gain[i] * eps;
        }
        for i in 0..N {
            for j in 0..N {
                self.p[i][j] = (self.p[i][j] - gain[i] * p_phi[j]) / lambda;
            }
        }
        for i in 0..N {
            for j in (i + 1)..N {
                let s = 0.5 * (self.p[i][j] + self.p[j][i]);
                self.p[i][j] = s;
                self.p[j][i] = s;
            }
        }
        let tr = self.trace();
        if tr > trace_max {
            self.scale(trace_max / tr);
        }
    }

    /// Rescale the covariance to trace `target` (the constant-trace algorithm); a zero or non-finite trace is
    /// left alone, since no scale could fix it.
    pub fn set_trace(&mut self, target: f64) {
        let tr = self.trace();
        if tr > 0.0 && tr.is_finite() {
            self.scale(target / tr);
        }
    }

    fn scale(&mut self, factor: f64) {
        for row in &mut self.p {
            for v in row.iter_mut() {
                *v *= factor;
            }
        }
    }
}

/// `x` clipped to `[lo, hi]`; NaN when the bounds are not an interval (NaN, or `lo > hi`), where
/// `f64::clamp` would panic. Extreme parameters can make a bound non-finite, and an estimate that
/// has diverged is then reported by the controller's check of its outputs, not by an unwinding
/// panic inside the FMU.
fn clip(x: f64, lo: f64, hi: f64) -> f64 {
    if lo <= hi { x.clamp(lo, hi) } else { f64::NAN }
}

/// Known sign and magnitude range of the leading input coefficient `b0` (step 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct B0Bounds {
    /// Sign of `b0`: −1 for the joints (a positive `δu` lowers `δq`).
    pub sign: f64,
    /// Smallest allowed `|b0|`.
    pub min_abs: f64,
    /// Largest allowed `|b0|`.
    pub max_abs: f64,
}

impl B0Bounds {
    /// Project `b0` onto the allowed set: `|b0| ← clip(sign·b0, min, max)`, `b0 = sign·|b0|`.
    pub fn project(&self, b0: f64) -> f64 {
        self.sign * clip(self.sign * b0, self.min_abs, self.max_abs)
    }

    /// Whether `b0` sits on a bound of the allowed set (or outside it): the projection of step 4 is active, a
    /// sign that the data push the estimate away from what the bounds allow (MODEL.md §11.3).
    pub fn is_on_bound(&self, b0: f64) -> bool {
        let m = self.sign * b0;
        m <= self.min_abs || m >= self.max_abs
    }
}

/// Settings of one joint's estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RglsConfig {
    /// Forgetting factor of the process loop `λ`.
    pub lambda: f64,
    /// Forgetting factor of the noise loop `λ_d`.
    pub lambda_d: f64,
    /// Initial process covariance (diagonal).
    pub p0: [f64; 4],
    /// Initial noise covariance (diagonal).
    pub pd0: [f64; 2],
    /// Trace bound of each covariance as a multiple of its initial trace.
    pub trace_factor: f64,
    /// `b0` protection; `None` disables it (e.g. for open-loop identification with unknown sign).
    pub b0_bounds: Option<B0Bounds>,
    /// Margin of the `D̂` stability projection (step 7), 0.9 in the design of MODEL.md §8.
    pub d_max: f64,
    /// Estimate the noise model `D̂` (RGLS). `false` gives plain RLS: `D̂` stays at its initial value.
    pub estimate_noise: bool,
    /// Safeguard against drift (not part of \[Z\]): both loops run with `λ = 1` and their covariance is rescaled
    /// to its initial trace after every update (constant-trace algorithm), instead of `λ`, `λ_d` and the trace
    /// bound. The gain stays alive without the exponential wind-up that forgetting causes in unexcited
    /// directions.
    pub constant_trace: bool,
    /// Safeguard against drift (not part of \[Z\]): hold `B = [b0, b1]` at its initial value and estimate only
    /// `A` (their prior variances are taken as 0). Smooth closed-loop data do not identify `B` (MODEL.md §11.3).
    pub hold_b: bool,
}

impl RglsConfig {
    /// Initial process covariance in effect: `p0`, with the `B` entries zeroed under [`RglsConfig::hold_b`].
    pub fn process_p0(&self) -> [f64; 4] {
        let mut p0 = self.p0;
        if self.hold_b {
            p0[2] = 0.0;
            p0[3] = 0.0;
        }
        p0
    }
}

/// State of one joint's RGLS estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rgls {
    /// Process loop, `θ = [a1, a2, b0, b1]`.
    pub process: Rls<4>,
    /// Noise loop, `d = [d1, d2]`.
    pub noise: Rls<2>,
    /// Residuals `ξ̂(k−1), ξ̂(k−2)`.
    pub residuals: [f64; 2],
}

impl Rgls {
    /// Estimator at `θ0`, `d0` with the covariances of `config`.
    pub fn new(theta0: [f64; 4], d0: [f64; 2], config: &RglsConfig) -> Self {
        Self {
            // Under `hold_b` the B rows and columns of P start at 0 and stay 0 (the gain of b0, b1 is then 0).
            process: Rls::new(theta0, config.process_p0()),
            noise: Rls::new(d0, config.pd0),
            residuals: [0.0; 2],
        }
    }

    /// Current `θ̂ = [a1, a2, b0, b1]`.
    pub fn theta(&self) -> [f64; 4] {
        self.process.theta
    }

    /// Current `d̂ = [d1, d2]`.
    pub fn d(&self) -> [f64; 2] {
        self.noise.theta
    }

    /// Steps 2–7 of sample `k`, after `δq(k)` has been pushed into `history` (step 1) and before the control law
    /// (step 8). Does nothing until `history` holds five errors (`k ≥ 4`).
    pub fn update(&mut self, config: &RglsConfig, history: &SignalHistory) {
        if !history.is_full() {
            return;
        }
        let (dq, du) = (&history.dq, &history.du);

        // Step 2: filter the raw data with the D̂ of sample k−1.
        let [d1, d2] = self.noise.theta;
        let y_f = |j: usize| dq[j] + d1 * dq[j + 1] + d2 * dq[j + 2];
        let u_f = |j: usize| du[j] + d1 * du[j + 1] + d2 * du[j + 2];

        // Step 3: process RLS.
        let phi = [-y_f(1), -y_f(2), u_f(0), u_f(1)];
        let p0_trace = config.process_p0().iter().sum::<f64>();
        if config.constant_trace {
            self.process.update(&phi, y_f(0), 1.0, f64::INFINITY);
            self.process.set_trace(p0_trace);
        } else {
            self.process
                .update(&phi, y_f(0), config.lambda, config.trace_factor * p0_trace);
        }

        // Step 4: b0 sign and magnitude.
        if let Some(bounds) = &config.b0_bounds {
            self.process.theta[2] = bounds.project(self.process.theta[2]);
        }

        if !config.estimate_noise {
            return;
        }

        // Step 5: residual with the new θ̂ and the raw data.
        let [a1, a2, b0, b1] = self.process.theta;
        let xi = dq[0] + a1 * dq[1] + a2 * dq[2] - b0 * du[0] - b1 * du[1];

        // Step 6: noise RLS.
        let psi = [-self.residuals[0], -self.residuals[1]];
        let pd0_trace = config.pd0.iter().sum::<f64>();
        if config.constant_trace {
            self.noise.update(&psi, xi, 1.0, f64::INFINITY);
            self.noise.set_trace(pd0_trace);
        } else {
            self.noise
                .update(&psi, xi, config.lambda_d, config.trace_factor * pd0_trace);
        }
        self.residuals = [xi, self.residuals[0]];

        // Step 7: keep D̂ inside a shrunken stability triangle so that the data filter of step 2 stays stable.
        let m = config.d_max;
        let d2 = clip(self.noise.theta[1], -m, m);
        let d1_max = m * (1.0 + d2);
        self.noise.theta = [clip(self.noise.theta[0], -d1_max, d1_max), d2];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rls_converges_on_noise_free_data() {
        let mut rls = Rls::new([0.0; 2], [1e8; 2]);
        let truth = [2.0, -0.5];
        for k in 0..50 {
            let x = f64::from(k);
            let phi = [x.sin(), (0.3 * x).cos()];
            rls.update(&phi, truth[0] * phi[0] + truth[1] * phi[1], 1.0, 1e9);
        }
        assert!((rls.theta[0] - 2.0).abs() < 1e-6, "{:?}", rls.theta);
        assert!((rls.theta[1] + 0.5).abs() < 1e-6, "{:?}", rls.theta);
        assert_eq!(rls.p[0][1], rls.p[1][0]);
    }

    #[test]
    fn trace_bound_caps_covariance_windup() {
        let mut rls = Rls::new([0.0; 2], [1.0; 2]);
        for _ in 0..1000 {
            rls.update(&[0.0, 0.0], 0.0, 0.9, 200.0);
        }
        assert!((rls.trace() - 200.0).abs() < 1e-9);
    }

    #[test]
    fn b0_projection_enforces_sign_and_range() {
        let b = B0Bounds {
            sign: -1.0,
            min_abs: 0.1,
            max_abs: 2.0,
        };
        assert_eq!(b.project(0.5), -0.1);
        assert_eq!(b.project(-0.5), -0.5);
        assert_eq!(b.project(-3.0), -2.0);
    }

    fn config(constant_trace: bool, hold_b: bool) -> RglsConfig {
        RglsConfig {
            lambda: 0.95,
            lambda_d: 0.95,
            p0: [0.01, 0.01, 1e-3, 1e-3],
            pd0: [0.01, 0.01],
            trace_factor: 100.0,
            b0_bounds: Some(B0Bounds {
                sign: -1.0,
                min_abs: 0.01,
                max_abs: 1.0,
            }),
            d_max: 0.9,
            estimate_noise: true,
            constant_trace,
            hold_b,
        }
    }

    /// Runs the estimator on a deterministic closed-loop-like sequence and returns it.
    fn run(config: &RglsConfig) -> Rgls {
        let theta0 = [-1.7, 0.7, -0.05, -0.04];
        let mut rgls = Rgls::new(theta0, [0.0; 2], config);
        let mut h = SignalHistory::default();
        for k in 0..3000 {
            let x = f64::from(k);
            h.push_error(3.0 * (0.05 * x).sin() + 0.2 * (1.3 * x).cos());
            rgls.update(config, &h);
            h.push_input(0.5 * (0.031 * x).cos());
        }
        rgls
    }

    #[test]
    fn hold_b_keeps_b_at_its_initial_value() {
        let c = config(false, true);
        let rgls = run(&c);
        let theta = rgls.theta();
        assert_eq!([theta[2], theta[3]], [-0.05, -0.04]);
        assert_ne!([theta[0], theta[1]], [-1.7, 0.7], "A is still estimated");
        for i in 0..4 {
            assert_eq!(rgls.process.p[2][i], 0.0);
            assert_eq!(rgls.process.p[i][3], 0.0);
        }
        // Without the option the same data move B.
        assert_ne!(run(&config(false, false)).theta()[3], -0.04);
    }

    #[test]
    fn constant_trace_holds_both_covariance_traces() {
        let c = config(true, false);
        let rgls = run(&c);
        let (tr, tr_d) = (rgls.process.trace(), rgls.noise.trace());
        assert!((tr - 0.022).abs() < 1e-15, "{tr}");
        assert!((tr_d - 0.02).abs() < 1e-15, "{tr_d}");
        assert!(rgls.theta().iter().all(|x| x.is_finite()));
        // With hold_b the trace is that of the A block alone.
        let held = run(&config(true, true));
        assert!((held.process.trace() - 0.02).abs() < 1e-15);
    }

    #[test]
    fn b0_on_bound_is_detected() {
        let b = B0Bounds {
            sign: -1.0,
            min_abs: 0.1,
            max_abs: 2.0,
        };
        assert!(b.is_on_bound(b.project(0.5)));
        assert!(b.is_on_bound(b.project(-3.0)));
        assert!(!b.is_on_bound(b.project(-0.5)));
    }
}
