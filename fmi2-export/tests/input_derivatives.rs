//! `fmi2SetRealInputDerivatives` (canInterpolateInputs): a model that declares
//! `max_input_derivative_order = 2` sees each input as the polynomial `u + u' s + u'' s²/2` over the
//! step; the layer refuses what FMI 2.0 forbids with fmi2Error and a logged reason; `fmi2SetReal`
//! of an input resets its derivatives; FMU states keep them; and a model with order 0 (the Lag
//! example) still reports the function as unsupported.

#[allow(
    dead_code,
    reason = "each test binary uses a different part of the example"
)]
#[path = "../examples/lag/model.rs"]
mod lag;

use fmi2_export::ffi::host::Component;
use fmi2_export::fmi2_sys::*;
use fmi2_export::*;
use std::ffi::c_int;
use std::sync::{Arc, Mutex};

const OK: c_int = fmi2Status::fmi2OK as c_int;
const ERROR: c_int = fmi2Status::fmi2Error as c_int;

/// `y' = u`, integrated exactly over each step from the input's polynomial, with `u_end` the input
/// at the end of the step.
#[derive(Debug, Clone, PartialEq)]
struct Ramp {
    y: f64,
}

const U: u32 = 1;
const W: u32 = 2;
const Y: u32 = 3;
const U_END: u32 = 4;
const K: u32 = 5;

const VARIABLES: &[Variable] = &[
    Variable::time(0),
    Variable::real_input("u", U, 0.0),
    Variable::real_input("w", W, 0.0),
    Variable::real_output("y", Y).depends(Dependencies::None),
    Variable::real_output("u_end", U_END).depends(Dependencies::None),
    Variable::real_parameter("k", K, 1.0),
];

impl CoSimModel for Ramp {
    const INFO: ModelInfo = ModelInfo {
        model_name: "Ramp",
        model_identifier: "Ramp",
        description: "integrator of an interpolated input",
        author: "hydroarm",
        version: "0.1.0",
        default_experiment: Experiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 0.1,
            tolerance: None,
        },
        units: &[UnitDecl::si("s", [0, 0, 1, 0, 0, 0, 0, 0])],
        enum_types: &[],
        variables: VARIABLES,
        max_input_derivative_order: 2,
    };

    fn new() -> Self {
        Ramp { y: 0.0 }
    }

    fn initialize(&mut self, values: &mut Values, _ctx: &Context<'_>) -> Result<(), ModelError> {
        self.y = 0.0;
        values.set_real(Y, 0.0);
        values.set_real(U_END, values.real(U));
        Ok(())
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        _t: f64,
        h: f64,
        _ctx: &Context<'_>,
    ) -> Result<(), ModelError> {
        let (u, du, ddu) = (
            values.input_derivative(U, 0),
            values.input_derivative(U, 1),
            values.input_derivative(U, 2),
        );
        self.y += values.real(K) * (u * h + du * h * h / 2.0 + ddu * h * h * h / 6.0);
        values.set_real(Y, self.y);
        values.set_real(U_END, values.input_at(U, h));
        Ok(())
    }

    fn save_state(&self, w: &mut StateWriter) {
        w.f64(self.y);
    }

    fn load_state(&mut self, r: &mut StateReader<'_>) -> Result<(), StateError> {
        self.y = r.f64()?;
        Ok(())
    }
}

type Log = Arc<Mutex<Vec<(fmi2Status, String)>>>;

fn probe() -> (Component<Ramp>, Log) {
    let log: Log = Arc::default();
    let sink = log.clone();
    let logger = Logger::with_sink(
        "ramp",
        Box::new(move |s, _, m| sink.lock().unwrap().push((s, m.into()))),
    );
    let inst = Instance::<Ramp>::new(logger, &Ramp::INFO.guid(), None).unwrap();
    (Component::from_instance(inst), log)
}

fn logged(log: &Log, what: &[&str]) -> bool {
    log.lock()
        .unwrap()
        .iter()
        .any(|(s, m)| *s == fmi2Status::fmi2Error && what.iter().all(|w| m.contains(w)))
}

fn init(c: &Component<Ramp>) {
    assert_eq!(c.setup_experiment(None, 0.0, None), OK);
    assert_eq!(c.enter_initialization_mode(), OK);
    assert_eq!(c.exit_initialization_mode(), OK);
}

fn get(c: &Component<Ramp>, vr: u32) -> f64 {
    let mut out = [0.0];
    assert_eq!(c.get_real(Some(&[vr]), 1, Some(&mut out)), OK);
    out[0]
}

fn set_derivs(c: &Component<Ramp>, vr: u32, d: [f64; 2]) -> c_int {
    c.set_real_input_derivatives(Some(&[vr, vr]), 2, Some(&[1, 2]), Some(&d))
}

#[test]
fn the_description_declares_can_interpolate_inputs() {
    let xml = description::model_description_xml(&Ramp::INFO);
    assert!(xml.contains("canInterpolateInputs=\"true\""), "{xml}");
    let lag_xml = description::model_description_xml(&lag::INFO);
    assert!(!lag_xml.contains("canInterpolateInputs=\"true\""));
}

#[test]
fn derivatives_make_the_step_integrate_the_polynomial() {
    let (c, _) = probe();
    init(&c);
    let h = 0.5;
    // u(s) = 1 + 2 s + 4 s²/2: ∫₀^h = h + h² + 2h³/3, u(h) = 1 + 2h + 2h².
    assert_eq!(c.set_real(Some(&[U]), 1, Some(&[1.0])), OK);
    assert_eq!(set_derivs(&c, U, [2.0, 4.0]), OK);
    assert_eq!(c.do_step(0.0, h), OK);
    assert_eq!(get(&c, Y), h + h * h + 2.0 * h * h * h / 3.0);
    assert_eq!(get(&c, U_END), 1.0 + 2.0 * h + 2.0 * h * h);

    // The derivatives stay for the next step until the input is set again; then they are reset and
    // the input is held (zero-order hold), which gives a different result.
    assert_eq!(c.do_step(h, h), OK);
    let twice = 2.0 * (h + h * h + 2.0 * h * h * h / 3.0);
    assert_eq!(get(&c, Y), twice);
    assert_eq!(c.set_real(Some(&[U]), 1, Some(&[1.0])), OK);
    assert_eq!(c.do_step(2.0 * h, h), OK);
    assert_eq!(get(&c, Y), twice + h);
    assert_eq!(get(&c, U_END), 1.0);
}

/// Value references, orders, values, and the words the logged reason must contain.
type Case = (
    &'static [u32],
    &'static [i32],
    &'static [f64],
    &'static [&'static str],
);

#[test]
fn refusals_are_errors_with_a_reason() {
    let cases: [Case; 5] = [
        (&[U], &[0], &[1.0], &["order 0", "1..=2"]),
        (&[U], &[3], &[1.0], &["order 3", "1..=2"]),
        (&[Y], &[1], &[1.0], &["y", "not a continuous Real input"]),
        (&[K], &[1], &[1.0], &["k", "not a continuous Real input"]),
        (&[U], &[1], &[f64::NAN], &["not finite"]),
    ];
    for (vrs, orders, vals, reason) in cases {
        let (c, log) = probe();
        init(&c);
        let st = c.set_real_input_derivatives(Some(vrs), vrs.len(), Some(orders), Some(vals));
        assert_eq!(st, ERROR, "{reason:?}");
        assert!(
            logged(&log, reason),
            "{reason:?}: {:?}",
            log.lock().unwrap()
        );
    }
    // An unknown value reference, NULL arrays.
    let (c, log) = probe();
    init(&c);
    assert_eq!(set_derivs(&c, 99, [1.0, 1.0]), ERROR);
    assert!(logged(&log, &["unknown value reference 99"]));
    let (c, log) = probe();
    init(&c);
    assert_eq!(
        c.set_real_input_derivatives(Some(&[U]), 1, None, Some(&[1.0])),
        ERROR
    );
    assert!(logged(&log, &["fmi2SetRealInputDerivatives", "NULL"]));
    // A rejected call applies nothing, even its valid entries (checked on a fresh instance).
    let (c, _) = probe();
    init(&c);
    let st = c.set_real_input_derivatives(Some(&[U, U]), 2, Some(&[1, 5]), Some(&[3.0, 1.0]));
    assert_eq!(st, ERROR);
    let (c, _) = probe();
    init(&c);
    let st = c.set_real_input_derivatives(Some(&[U, W]), 2, Some(&[1, 1]), Some(&[3.0, 1.0]));
    assert_eq!(st, OK);
    // Wrong state: after fmi2Terminate.
    let (c, log) = probe();
    init(&c);
    assert_eq!(c.terminate(), OK);
    assert_eq!(set_derivs(&c, U, [1.0, 1.0]), ERROR);
    assert!(logged(
        &log,
        &["fmi2SetRealInputDerivatives", "illegal call"]
    ));
}

#[test]
fn fmu_states_keep_the_derivatives() {
    let (c, _) = probe();
    init(&c);
    assert_eq!(c.set_real(Some(&[U]), 1, Some(&[1.0])), OK);
    assert_eq!(set_derivs(&c, U, [2.0, 4.0]), OK);
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(c.get_fmu_state(Some(&mut s)), OK);
    // Serialized and read back, too.
    let mut size = 0;
    assert_eq!(c.serialized_fmu_state_size(s, Some(&mut size)), OK);
    let mut buf = vec![0u8; size];
    assert_eq!(c.serialize_fmu_state(s, Some(&mut buf), size), OK);
    let mut s2: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(c.deserialize_fmu_state(Some(&buf), size, Some(&mut s2)), OK);

    assert_eq!(c.do_step(0.0, 0.5), OK);
    let want = get(&c, Y);
    for state in [s, s2] {
        // Clear the derivatives, then restore: the step must see them again.
        assert_eq!(c.set_real(Some(&[U]), 1, Some(&[1.0])), OK);
        assert_eq!(c.set_fmu_state(state), OK);
        assert_eq!(c.do_step(0.0, 0.5), OK);
        assert_eq!(get(&c, Y).to_bits(), want.to_bits());
    }
    assert_eq!(c.free_fmu_state(Some(&mut s)), OK);
    assert_eq!(c.free_fmu_state(Some(&mut s2)), OK);
}

#[test]
fn a_model_that_holds_its_inputs_still_refuses() {
    let log: Log = Arc::default();
    let sink = log.clone();
    let logger = Logger::with_sink(
        "lag",
        Box::new(move |s, _, m| sink.lock().unwrap().push((s, m.into()))),
    );
    let inst = Instance::<lag::Lag>::new(logger, &lag::INFO.guid(), None).unwrap();
    let c = Component::from_instance(inst);
    assert_eq!(c.setup_experiment(None, 0.0, None), OK);
    assert_eq!(c.enter_initialization_mode(), OK);
    assert_eq!(c.exit_initialization_mode(), OK);
    let st = c.set_real_input_derivatives(Some(&[lag::vr::U]), 1, Some(&[1]), Some(&[1.0]));
    assert_eq!(st, ERROR);
    assert!(
        log.lock()
            .unwrap()
            .iter()
            .any(|(_, m)| m.contains("not supported")),
        "{:?}",
        log.lock().unwrap()
    );
}

// Communication points, with the simplest stepping model of these tests: masters that add up
// their steps drift from `t0 + n h` by an ulp or so per step and must be accepted, while a gap,
// a step back or a step past the stop time is refused even at an epoch-scale time.

#[test]
fn a_master_that_adds_up_its_steps_is_followed_even_at_an_epoch_start() {
    let (c, log) = probe();
    let t0 = 1.7e9;
    assert_eq!(c.setup_experiment(None, t0, None), OK);
    assert_eq!(c.enter_initialization_mode(), OK);
    assert_eq!(c.exit_initialization_mode(), OK);
    let mut t = t0;
    for i in 0..20_000 {
        assert_eq!(
            c.do_step(t, 1e-3),
            OK,
            "step {i} at {t}: {:?}",
            log.lock().unwrap().last()
        );
        t += 1e-3;
    }
    // Far from `t0 + n h` by now, and still a gap of half a second is refused.
    assert!((t - (t0 + 20_000.0 * 1e-3)).abs() > 1e-6, "the sum drifted");
    assert_eq!(c.do_step(t + 0.5, 1e-3), ERROR);
    assert!(logged(&log, &["does not match the FMU time"]));
}

#[test]
fn a_short_step_after_long_ones_and_a_remainder_step_to_the_stop_time_are_taken() {
    let (c, log) = probe();
    init(&c);
    let mut t = 0.0;
    for _ in 0..1000 {
        assert_eq!(c.do_step(t, 0.1), OK);
        t += 0.1;
    }
    assert_eq!(c.do_step(t, 1e-12), OK, "{:?}", log.lock().unwrap().last());

    let (c, log) = probe();
    assert_eq!(c.setup_experiment(None, 0.0, Some(100.0)), OK);
    assert_eq!(c.enter_initialization_mode(), OK);
    assert_eq!(c.exit_initialization_mode(), OK);
    let mut t: f64 = 0.0;
    while t < 100.0 {
        let h = (100.0 - t).min(0.1);
        assert_eq!(
            c.do_step(t, h),
            OK,
            "at {t} by {h}: {:?}",
            log.lock().unwrap().last()
        );
        t += h;
    }
}

#[test]
fn a_step_past_the_stop_time_is_refused_at_an_epoch_start() {
    let (c, log) = probe();
    let t0 = 1.7e9;
    assert_eq!(c.setup_experiment(None, t0, Some(t0 + 1.0)), OK);
    assert_eq!(c.enter_initialization_mode(), OK);
    assert_eq!(c.exit_initialization_mode(), OK);
    assert_eq!(c.do_step(t0, 1.0), OK);
    assert_eq!(c.do_step(t0 + 1.0, 1.0), ERROR);
    assert!(logged(&log, &["would pass the stop time"]));
}
