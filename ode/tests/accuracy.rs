//! Accuracy, step control and resumability of the integrators against closed-form solutions.

use std::cell::Cell;

use ode::{Dopri5, OdeError, OdeSystem, Rk4, Solver, Stats, Tolerances};

/// ẋ = −k x, x(t) = x0 e^{−k t}.
struct Decay {
    k: f64,
}

impl OdeSystem<1> for Decay {
    fn rhs(&self, _t: f64, x: &[f64; 1], dx: &mut [f64; 1]) {
        dx[0] = -self.k * x[0];
    }
}

/// ẍ = −ω² x as a first-order system; x = cos ωt, v = −ω sin ωt from (1, 0).
struct Oscillator {
    omega: f64,
}

impl OdeSystem<2> for Oscillator {
    fn rhs(&self, _t: f64, x: &[f64; 2], dx: &mut [f64; 2]) {
        dx[0] = x[1];
        dx[1] = -self.omega * self.omega * x[0];
    }
}

/// ẋ = −λ (x − cos t): a fast transient onto a slow solution (stiff-ish for an explicit method).
struct Relaxation {
    lambda: f64,
    latest_t: Cell<f64>,
}

impl OdeSystem<1> for Relaxation {
    fn rhs(&self, t: f64, x: &[f64; 1], dx: &mut [f64; 1]) {
        self.latest_t.set(self.latest_t.get().max(t));
        dx[0] = -self.lambda * (x[0] - t.cos());
    }
}

fn relaxation_exact(lambda: f64, x0: f64, t: f64) -> f64 {
    // Particular solution λ(λ cos t + sin t)/(λ² + 1) plus the decaying homogeneous part.
    let particular = |t: f64| lambda * (lambda * t.cos() + t.sin()) / (lambda * lambda + 1.0);
    particular(t) + (x0 - particular(0.0)) * (-lambda * t).exp()
}

fn rel_err(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs()
}

#[test]
fn decay_reaches_rtol_1e9() {
    let mut solver = Dopri5::new(Tolerances::uniform(1e-10, 1e-14));
    let mut x = [1.0];
    let stats = solver
        .integrate(&Decay { k: 1.5 }, 0.0, 4.0, &mut x)
        .expect("integrates");
    let err = rel_err(x[0], (-6.0f64).exp());
    assert!(err < 1e-9, "relative error {err:e}");
    assert!(stats.steps > 10 && stats.rhs_evals >= 6 * stats.steps);
}

#[test]
fn oscillator_reaches_rtol_1e9() {
    let omega = 2.0;
    let mut solver = Dopri5::new(Tolerances::uniform(1e-11, 1e-13));
    let mut x = [1.0, 0.0];
    solver
        .integrate(&Oscillator { omega }, 0.0, 10.0, &mut x)
        .expect("integrates");
    let t = 10.0;
    let (want_x, want_v) = ((omega * t).cos(), -omega * (omega * t).sin());
    // Errors relative to the amplitudes (1 and ω), since a component may pass through zero.
    let err = ((x[0] - want_x).abs()).max((x[1] - want_v).abs() / omega);
    assert!(err < 1e-9, "error {err:e}");
}

#[test]
fn tighter_tolerance_gives_smaller_error() {
    let omega = 3.0;
    let mut errors = Vec::new();
    for rtol in [1e-5, 1e-7, 1e-9] {
        let mut solver = Dopri5::new(Tolerances::uniform(rtol, rtol * 1e-3));
        let mut x = [1.0, 0.0];
        solver
            .integrate(&Oscillator { omega }, 0.0, 5.0, &mut x)
            .expect("integrates");
        errors.push((x[0] - (omega * 5.0).cos()).abs());
    }
    assert!(
        errors[0] > 10.0 * errors[1] && errors[1] > 10.0 * errors[2],
        "{errors:?}"
    );
}

#[test]
fn lands_exactly_on_t1_and_never_beyond() {
    let sys = Relaxation {
        lambda: 50.0,
        latest_t: Cell::new(f64::NEG_INFINITY),
    };
    let mut solver = Dopri5::new(Tolerances::uniform(1e-8, 1e-12));
    let mut x = [2.0];
    // Awkward interval ends, as from a master's communication points.
    let ends = [0.0, 0.1, 0.3, 1.0 / 3.0, 0.7, 1.1];
    for w in ends.windows(2) {
        solver
            .integrate(&sys, w[0], w[1], &mut x)
            .expect("integrates");
        assert_eq!(
            sys.latest_t.get(),
            w[1],
            "the last stage is evaluated exactly at t1"
        );
        let err = (x[0] - relaxation_exact(50.0, 2.0, w[1])).abs();
        assert!(err < 1e-7, "error {err:e} at {}", w[1]);
    }
}

#[test]
fn stiff_transient_causes_rejections() {
    let lambda = 2000.0;
    let sys = Relaxation {
        lambda,
        latest_t: Cell::new(0.0),
    };
    let mut solver = Dopri5::new(Tolerances::uniform(1e-6, 1e-9));
    let mut x = [5.0];
    let stats = solver
        .integrate(&sys, 0.0, 2.0, &mut x)
        .expect("integrates");
    assert!(stats.rejected > 0, "{stats:?}");
    // Explicit stability limits the step to about 3.3/λ, so there are hundreds of steps, but the answer is right.
    assert!(stats.steps > 500, "{stats:?}");
    let err = (x[0] - relaxation_exact(lambda, 5.0, 2.0)).abs();
    assert!(err < 1e-5, "error {err:e}");
}

#[test]
fn step_size_is_carried_across_calls() {
    let sys = Oscillator { omega: 2.0 };
    let tol = Tolerances::uniform(1e-9, 1e-12);

    let mut one = Dopri5::new(tol);
    let mut x_one = [1.0, 0.0];
    let s_one = one
        .integrate(&sys, 0.0, 2.0, &mut x_one)
        .expect("integrates");

    let mut many = Dopri5::new(tol);
    let mut x_many = [1.0, 0.0];
    let mut total = Stats::default();
    for k in 0..20 {
        let s = many
            .integrate(&sys, k as f64 * 0.1, (k + 1) as f64 * 0.1, &mut x_many)
            .expect("integrates");
        total.accumulate(&s);
    }
    // Each of the 20 calls adds at most a shortened final step; a restart from a tiny step would cost far more.
    assert!(
        total.steps <= s_one.steps + 25,
        "one call {s_one:?}, 20 calls {total:?}"
    );
    assert!(
        many.state()[0] > 1e-3,
        "step size guess {}",
        many.state()[0]
    );
    assert!((x_many[0] - x_one[0]).abs() < 1e-8);
}

#[test]
fn state_restore_reproduces_bit_for_bit() {
    let sys = Relaxation {
        lambda: 30.0,
        latest_t: Cell::new(0.0),
    };
    let mut solver = Dopri5::new(Tolerances::uniform(1e-7, 1e-10));
    let mut x = [1.5];
    solver
        .integrate(&sys, 0.0, 0.37, &mut x)
        .expect("integrates");
    let (saved_x, saved_state) = (x, solver.state());

    solver
        .integrate(&sys, 0.37, 0.9, &mut x)
        .expect("integrates");
    solver
        .integrate(&sys, 0.9, 1.3, &mut x)
        .expect("integrates");
    let first = (x, solver.state());

    // A different solver instance with the same settings, given the saved memory, must retrace exactly.
    let mut other = Dopri5::new(Tolerances::uniform(1e-7, 1e-10));
    other.set_state(saved_state);
    let mut y = saved_x;
    other
        .integrate(&sys, 0.37, 0.9, &mut y)
        .expect("integrates");
    other.integrate(&sys, 0.9, 1.3, &mut y).expect("integrates");
    assert_eq!(first.0[0].to_bits(), y[0].to_bits());
    assert_eq!(first.1.map(f64::to_bits), other.state().map(f64::to_bits));
}

#[test]
fn rk4_is_fourth_order() {
    let omega = 2.0;
    let t1 = 3.0;
    let err = |h: f64| {
        let mut solver = Rk4::new(h);
        let mut x = [1.0, 0.0];
        let stats = solver
            .integrate(&Oscillator { omega }, 0.0, t1, &mut x)
            .expect("integrates");
        assert_eq!(stats.steps, (t1 / h).round() as u64);
        (x[0] - (omega * t1).cos()).abs()
    };
    let (e1, e2, e3) = (err(0.02), err(0.01), err(0.005));
    let (r1, r2) = (e1 / e2, e2 / e3);
    assert!(
        (14.0..18.0).contains(&r1) && (14.0..18.0).contains(&r2),
        "ratios {r1}, {r2}"
    );
}

#[test]
fn rk4_uses_equal_substeps_that_end_on_t1() {
    let sys = Relaxation {
        lambda: 1.0,
        latest_t: Cell::new(0.0),
    };
    let mut solver = Rk4::new(0.5e-3);
    let mut x = [0.0];
    // 2 ms / 0.5 ms is 4 sub-steps, even though the ratio is not exactly 4 in floating point.
    let stats = solver
        .integrate(&sys, 0.1, 0.102, &mut x)
        .expect("integrates");
    assert_eq!(stats.steps, 4);
    assert_eq!(stats.rhs_evals, 16);
    assert_eq!(sys.latest_t.get(), 0.1 + 4.0 * ((0.102 - 0.1) / 4.0));
    let stats = solver
        .integrate(&sys, 0.102, 0.1031, &mut x)
        .expect("integrates");
    assert_eq!(stats.steps, 3);
}

#[test]
fn solver_enum_dispatches() {
    let sys = Decay { k: 1.0 };
    let mut a = Solver::Dopri5(Dopri5::new(Tolerances::uniform(1e-10, 1e-14)));
    let mut b = Solver::Rk4(Rk4::new(1e-3));
    let (mut xa, mut xb) = ([1.0], [1.0]);
    a.integrate(&sys, 0.0, 1.0, &mut xa).expect("integrates");
    b.integrate(&sys, 0.0, 1.0, &mut xb).expect("integrates");
    let want = (-1.0f64).exp();
    assert!(rel_err(xa[0], want) < 1e-9 && rel_err(xb[0], want) < 1e-11);
    assert!(a.state()[0] > 0.0);
    assert_eq!(b.state(), [0.0; Solver::<1>::STATE_LEN]);
}

/// ẋ = x², blowing up at t = 1 from x(0) = 1.
struct BlowUp;

impl OdeSystem<1> for BlowUp {
    fn rhs(&self, _t: f64, x: &[f64; 1], dx: &mut [f64; 1]) {
        dx[0] = x[0] * x[0];
    }
}

/// A right-hand side that is NaN everywhere.
struct Broken;

impl OdeSystem<1> for Broken {
    fn rhs(&self, _t: f64, _x: &[f64; 1], dx: &mut [f64; 1]) {
        dx[0] = f64::NAN;
    }
}

#[test]
fn failures_are_reported_not_hidden() {
    let mut solver = Dopri5::new(Tolerances::uniform(1e-8, 1e-10));
    let mut x = [1.0];
    let err = solver
        .integrate(&BlowUp, 0.0, 2.0, &mut x)
        .expect_err("cannot pass the singularity");
    let t = match err {
        OdeError::StepSizeUnderflow { t }
        | OdeError::NonFinite { t }
        | OdeError::TooManySteps { t, .. } => t,
        OdeError::InvalidInput => panic!("wrong error {err}"),
    };
    // It stops at the singularity (possibly a rounding error beyond it), not at t1, ...
    assert!((t - 1.0).abs() < 1e-6, "stopped at {t}");
    // ... and the state is the last accepted one: finite and huge.
    assert!(x[0].is_finite() && x[0] > 1e5, "x = {} at t = {t}", x[0]);

    assert_eq!(
        solver.integrate(&Broken, 0.0, 1.0, &mut [1.0]),
        Err(OdeError::NonFinite { t: 0.0 })
    );
    assert_eq!(
        solver.integrate(&Decay { k: 1.0 }, 1.0, 0.0, &mut [1.0]),
        Err(OdeError::InvalidInput)
    );
    let mut rk = Rk4::new(0.1);
    assert!(matches!(
        rk.integrate(&Broken, 0.0, 1.0, &mut [1.0]),
        Err(OdeError::NonFinite { .. })
    ));

    let mut budget = Dopri5::new(Tolerances::uniform(1e-10, 1e-12));
    budget.max_steps = 5;
    assert!(matches!(
        budget.integrate(&Oscillator { omega: 10.0 }, 0.0, 10.0, &mut [1.0, 0.0]),
        Err(OdeError::TooManySteps { .. })
    ));

    // RK4 knows its sub-step count in advance: an interval needing more than its budget is
    // refused at once, untouched (a step of 1e9 s at 0.1 ms would have run for weeks).
    let mut rk = Rk4::new(1e-4);
    let mut x = [1.0, 0.0];
    let started = std::time::Instant::now();
    assert_eq!(
        rk.integrate(&Oscillator { omega: 10.0 }, 0.0, 1e9, &mut x),
        Err(OdeError::TooManySteps {
            t: 0.0,
            limit: 1_000_000
        })
    );
    assert!(started.elapsed().as_secs() < 1);
    assert_eq!(x, [1.0, 0.0]);
    rk.max_steps = 10;
    assert!(
        rk.integrate(&Oscillator { omega: 10.0 }, 0.0, 1e-3, &mut x)
            .is_ok()
    );
    assert!(matches!(
        rk.integrate(&Oscillator { omega: 10.0 }, 0.0, 1.1e-3, &mut x),
        Err(OdeError::TooManySteps { .. })
    ));
}

#[test]
fn empty_interval_is_a_no_op() {
    let mut solver = Dopri5::new(Tolerances::uniform(1e-8, 1e-10));
    let mut x = [1.0];
    assert_eq!(
        solver.integrate(&Broken, 0.5, 0.5, &mut x),
        Ok(Stats::default())
    );
    assert_eq!(x, [1.0]);
}
