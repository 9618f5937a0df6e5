//! The plant FMU in process, through the C-ABI functions the shared library exports (`fmi2_export::ffi` with
//! `HydraulicRobotFmu`) and through the safe `Instance` where a log message is checked.

use std::ffi::{CString, c_int};
use std::path::Path;
use std::ptr::null_mut;
use std::sync::{Arc, Mutex};

use fmi2_export::description::{check_committed_xml, model_description};
use fmi2_export::fmi2_sys::*;
use fmi2_export::{Instance, Logger, ffi};
use fmu_plant::fmu::{HydraulicRobotFmu, INFO, solver_item, vr};
use fmu_plant::{HydraulicRobot, N_STATES, PlantSimulator, SolverChoice};
use robot_model::RobotParams;

const OK: c_int = fmi2Status::fmi2OK as c_int;
const ERROR: c_int = fmi2Status::fmi2Error as c_int;
type M = HydraulicRobotFmu;

const OPEN_LOOP: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../data/reference/openloop_check.csv"
));

/// State vector order of the reference CSV, as value references of the FMU's outputs (the spool velocities are
/// not outputs).
const STATE_OUTPUTS: [u32; 8] = [
    vr::Q[0],
    vr::Q[1],
    vr::DQ[0],
    vr::DQ[1],
    vr::P_LOAD[0],
    vr::P_LOAD[1],
    vr::SPOOL_X[0],
    vr::SPOOL_X[1],
];

/// All outputs, for bitwise comparisons.
const OUTPUTS: [u32; 14] = [
    vr::Q[0],
    vr::Q[1],
    vr::DQ[0],
    vr::DQ[1],
    vr::P_LOAD[0],
    vr::P_LOAD[1],
    vr::PISTON_X[0],
    vr::PISTON_X[1],
    vr::PISTON_V[0],
    vr::PISTON_V[1],
    vr::SPOOL_X[0],
    vr::SPOOL_X[1],
    vr::FLOW[0],
    vr::FLOW[1],
];

/// The reference's open-loop input.
fn open_loop_input(t: f64) -> [f64; 2] {
    let pi = core::f64::consts::PI;
    [2.0 * (2.0 * pi * t).sin(), -1.5 * (3.0 * pi * t).sin()]
}

/// One instance driven through the exported C-ABI functions.
struct Fmu(fmi2Component);

impl Fmu {
    fn new() -> Fmu {
        let name = CString::new("plant").unwrap();
        let guid = CString::new(INFO.guid()).unwrap();
        let cb = fmi2CallbackFunctions {
            logger: None,
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: null_mut(),
        };
        // SAFETY: valid strings and callback struct for the duration of the call.
        let c = unsafe {
            ffi::instantiate::<M>(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                std::ptr::null(),
                &cb,
                0,
                0,
            )
        };
        assert!(!c.is_null(), "instantiate failed");
        Fmu(c)
    }

    fn init(&self) {
        // SAFETY: live instance.
        unsafe {
            assert_eq!(ffi::setup_experiment::<M>(self.0, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(ffi::enter_initialization_mode::<M>(self.0), OK);
            assert_eq!(ffi::exit_initialization_mode::<M>(self.0), OK);
        }
    }

    fn set_real(&self, vrs: &[u32], v: &[f64]) -> c_int {
        assert_eq!(vrs.len(), v.len());
        // SAFETY: live instance; slices of equal length.
        unsafe { ffi::set_real::<M>(self.0, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
    }

    fn set_integer(&self, vrs: &[u32], v: &[i32]) -> c_int {
        // SAFETY: live instance; slices of equal length.
        unsafe { ffi::set_integer::<M>(self.0, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
    }

    fn get<const N: usize>(&self, vrs: &[u32; N]) -> [f64; N] {
        let mut out = [f64::NAN; N];
        // SAFETY: live instance; slices of equal length.
        let s = unsafe { ffi::get_real::<M>(self.0, vrs.as_ptr(), N, out.as_mut_ptr()) };
        assert_eq!(s, OK);
        out
    }

    fn step(&self, t: f64, h: f64) -> c_int {
        // SAFETY: live instance.
        unsafe { ffi::do_step::<M>(self.0, t, h, 0) }
    }

    /// `n` steps of `h` from step index `k0` (time `k0 h`) with the open-loop input held at each point; returns
    /// the outputs after each step.
    fn run_open_loop(&self, k0: usize, n: usize, h: f64) -> Vec<[f64; 14]> {
        (k0..k0 + n)
            .map(|k| {
                let t = k as f64 * h;
                assert_eq!(self.set_real(&vr::U, &open_loop_input(t)), OK);
                assert_eq!(self.step(t, h), OK, "step at t = {t}");
                self.get(&OUTPUTS)
            })
            .collect()
    }

    fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = null_mut();
        // SAFETY: live instance and a valid state slot.
        assert_eq!(unsafe { ffi::get_fmu_state::<M>(self.0, &mut s) }, OK);
        s
    }

    /// `fmi2GetFMUstate` into the existing state `*s` (overwritten in place).
    fn get_state_into(&self, s: &mut fmi2FMUstate) {
        // SAFETY: live instance; `*s` is a live state of this model, the slot is writable.
        assert_eq!(unsafe { ffi::get_fmu_state::<M>(self.0, s) }, OK);
    }

    fn set_state(&self, s: fmi2FMUstate) {
        // SAFETY: `s` came from get_fmu_state or deserialize of this model.
        assert_eq!(unsafe { ffi::set_fmu_state::<M>(self.0, s) }, OK);
    }

    fn free_state(&self, mut s: fmi2FMUstate) {
        // SAFETY: `s` is a live state of this model.
        assert_eq!(unsafe { ffi::free_fmu_state::<M>(self.0, &mut s) }, OK);
    }

    fn serialize(&self, s: fmi2FMUstate) -> Vec<fmi2Byte> {
        let mut size = 0usize;
        // SAFETY: live instance and state; buffer of the announced size.
        unsafe {
            assert_eq!(
                ffi::serialized_fmu_state_size::<M>(self.0, s, &mut size),
                OK
            );
            let mut buf = vec![0 as fmi2Byte; size];
            assert_eq!(
                ffi::serialize_fmu_state::<M>(self.0, s, buf.as_mut_ptr(), size),
                OK
            );
            buf
        }
    }

    fn deserialize(&self, buf: &[fmi2Byte]) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = null_mut();
        // SAFETY: `buf` is valid for its length.
        let st =
            unsafe { ffi::deserialize_fmu_state::<M>(self.0, buf.as_ptr(), buf.len(), &mut s) };
        assert_eq!(st, OK);
        s
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: live instance, never used again.
        unsafe { ffi::free_instance::<M>(self.0) }
    }
}

fn bits<const N: usize>(rows: &[[f64; N]]) -> Vec<[u64; N]> {
    rows.iter().map(|r| r.map(f64::to_bits)).collect()
}

fn reference_rows() -> Vec<[f64; 11]> {
    OPEN_LOOP
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l
                .split(',')
                .map(|s| s.trim().parse().expect("number"))
                .collect();
            core::array::from_fn(|i| v[i])
        })
        .collect()
}

#[test]
fn description_is_valid_and_committed() {
    assert_eq!(INFO.check(), Ok(()));
    let problems = model_description(&INFO).validate();
    assert!(problems.is_empty(), "{problems:#?}");
    let committed = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../modelDescription/generated/HydraulicRobot.xml"
    ));
    if let Err(e) = check_committed_xml(&INFO, committed) {
        panic!("{e}");
    }
}

/// The FMU with the open-loop input held over communication steps of 1e-4 s, against (a) the pure-Rust simulator
/// driven by the same held input, which must agree bit for bit, and (b) the reference (continuous input).
///
/// Bound for (b): the held input `u(t_k)` on `[t_k, t_k + h)` equals on average the continuous input delayed by
/// `h/2`. To first order the state error is then `e(t) = -(h/2) (ẋ(t) - Φ(t,0) ẋ(0))`, where `ẋ` is the rate of
/// the continuous response (differentiate `ẋ = f(x, u)` once: `ẍ = A ẋ + B u̇`, and compare with
/// `ė = A e + B δu`, `δu ≈ -u̇ h/2`). So per state `|e_i| ≤ (h/2) · 2 max|ẋ_i|`, with `max|ẋ_i|` taken from the
/// model's right-hand side along the reference rows (with a margin of 1.5 for peaks between the 10 ms rows and
/// for the nonlinearity), plus the reference's own 1e-9 relative accuracy.
#[test]
fn open_loop_with_held_input_matches_plant_and_reference() {
    let rows = reference_rows();
    let h = 1e-4;
    let per_row = 100; // CSV rows are 10 ms apart
    let n = (rows.len() - 1) * per_row;

    let fmu = Fmu::new();
    fmu.init();
    let x0 = fmu.get(&STATE_OUTPUTS);
    for (i, v) in x0.iter().enumerate() {
        assert!(
            (v - rows[0][1 + i]).abs() <= 1e-11 * rows[0][1 + i].abs(),
            "initial state {i}"
        );
    }
    let got = fmu.run_open_loop(0, n, h);

    // (a) The pure-Rust plant, stepped the same way.
    let robot = HydraulicRobot::new(RobotParams::default());
    let q0 = [(-15.0f64).to_radians(), 70.0f64.to_radians()];
    let mut sim = PlantSimulator::new(
        robot,
        SolverChoice::Dopri5 { rtol: 1e-9 },
        0.0,
        robot.static_equilibrium(q0).expect("equilibrium"),
    );
    let want: Vec<[f64; 14]> = (0..n)
        .map(|k| {
            sim.t = k as f64 * h;
            sim.u = open_loop_input(sim.t);
            sim.step(h).expect("integrates");
            let y = sim.outputs();
            [
                y.q[0],
                y.q[1],
                y.dq[0],
                y.dq[1],
                y.p_load[0],
                y.p_load[1],
                y.piston_x[0],
                y.piston_x[1],
                y.piston_v[0],
                y.piston_v[1],
                y.spool_x[0],
                y.spool_x[1],
                y.flow[0],
                y.flow[1],
            ]
        })
        .collect();
    assert!(bits(&got) == bits(&want), "FMU and pure-Rust plant differ");

    // (b) Against the reference.
    let state_of = |y: &[f64; 14]| [y[0], y[1], y[2], y[3], y[4], y[5], y[10], y[11]];
    let mut peak_rate = [0.0f64; N_STATES];
    for r in &rows {
        let x: [f64; N_STATES] = core::array::from_fn(|i| r[1 + i]);
        let mut dx = [0.0; N_STATES];
        robot.derivatives(&x, &open_loop_input(r[0]), &mut dx);
        for i in 0..N_STATES {
            peak_rate[i] = peak_rate[i].max(dx[i].abs());
        }
    }
    let states = [0, 1, 2, 3, 4, 5, 6, 7]; // CSV columns of STATE_OUTPUTS
    let mut worst = [0.0f64; 8];
    for (j, r) in rows.iter().enumerate().skip(1) {
        let y = state_of(&got[j * per_row - 1]);
        for (s, &i) in states.iter().enumerate() {
            let bound = 1.5 * (h / 2.0) * 2.0 * peak_rate[i] + 1e-9 * r[1 + i].abs();
            let err = (y[s] - r[1 + i]).abs();
            worst[s] = worst[s].max(err / bound);
            assert!(
                err <= bound,
                "state {i} at t = {}: error {err:e} > bound {bound:e}",
                r[0]
            );
        }
    }
    println!(
        "ZOH error / bound per state: {}",
        worst.map(|w| format!("{w:.2}")).join(" ")
    );
    // The bound is not vacuous: the held input does make a difference that is a visible part of it.
    assert!(
        worst.iter().any(|&w| w > 0.05),
        "ZOH error suspiciously small: {worst:?}"
    );
}

#[test]
fn fmu_state_restores_bit_for_bit() {
    for solver in [solver_item::DOPRI5, solver_item::RK4] {
        let h = 2e-3;
        let fmu = Fmu::new();
        assert_eq!(fmu.set_integer(&[vr::SOLVER], &[solver]), OK);
        fmu.init();
        fmu.run_open_loop(0, 500, h); // to t = 1.0
        let state = fmu.get_state();
        let first = fmu.run_open_loop(500, 500, h); // to t = 2.0
        fmu.set_state(state);
        let again = fmu.run_open_loop(500, 500, h);
        assert!(
            bits(&first) == bits(&again),
            "solver {solver}: restore did not continue bit for bit"
        );

        // Through a serialized copy, into a fresh instance that was never initialized.
        let bytes = fmu.serialize(state);
        let other = Fmu::new();
        let restored = other.deserialize(&bytes);
        other.set_state(restored);
        other.free_state(restored);
        let third = other.run_open_loop(500, 500, h);
        assert!(
            bits(&first) == bits(&third),
            "solver {solver}: deserialized state differs"
        );
        fmu.free_state(state);
    }
}

/// A state saved into an existing one through the C ABI (what the coupling loop does every
/// step) keeps its handle, holds the newest point, continues bit for bit after a restore and
/// serializes as a state taken afresh there.
#[test]
fn fmu_state_saved_in_place_restores_bit_for_bit() {
    let h = 2e-3;
    let fmu = Fmu::new();
    fmu.init();
    let mut state = fmu.get_state();
    let start = fmu.run_open_loop(0, 250, h);
    let handle = state;
    fmu.get_state_into(&mut state); // t = 0.5
    assert_eq!(state, handle, "not overwritten in place");
    fmu.run_open_loop(250, 250, h);
    fmu.get_state_into(&mut state); // t = 1.0
    assert_eq!(state, handle, "not overwritten in place");
    let first = fmu.run_open_loop(500, 500, h);
    assert!(bits(&first) != bits(&start));
    fmu.set_state(state);
    let again = fmu.run_open_loop(500, 500, h);
    assert!(
        bits(&first) == bits(&again),
        "restore of an overwritten state did not continue bit for bit"
    );
    fmu.set_state(state);
    let fresh = fmu.get_state();
    assert_eq!(fmu.serialize(state), fmu.serialize(fresh));
    fmu.free_state(fresh);
    fmu.free_state(state);
}

#[test]
fn holding_input_keeps_the_arm_still() {
    let robot = HydraulicRobot::default();
    let q0 = [(-15.0f64).to_radians(), 70.0f64.to_radians()];
    let x0 = robot.static_equilibrium(q0).expect("equilibrium");
    let hold = robot.holding_input(&x0);
    let max_motion = |u: [f64; 2]| {
        let fmu = Fmu::new();
        fmu.init();
        let mut worst = 0.0f64;
        for k in 0..500 {
            assert_eq!(fmu.set_real(&vr::U, &u), OK);
            assert_eq!(fmu.step(k as f64 * 2e-3, 2e-3), OK);
            let [q1, q2, dq1, dq2] = fmu.get(&[vr::Q[0], vr::Q[1], vr::DQ[0], vr::DQ[1]]);
            worst = worst
                .max((q1 - q0[0]).abs())
                .max((q2 - q0[1]).abs())
                .max(dq1.abs())
                .max(dq2.abs());
        }
        worst
    };
    let held = max_motion(hold);
    assert!(held < 1e-9, "arm moved by {held:e} under the holding input");
    // Without the leakage-holding opening the arm sags (MODEL.md §1: about 1.2 and 3.5 degrees per second).
    let sag = max_motion([0.0, 0.0]);
    assert!(sag > 1e-2, "arm did not sag without input ({sag:e})");
}

#[test]
fn payload_raises_the_holding_pressures() {
    let payload = 5.0;
    let fmu = Fmu::new();
    assert_eq!(fmu.set_real(&[vr::PAYLOAD], &[payload]), OK);
    fmu.init();
    let got = fmu.get(&vr::P_LOAD);

    let mut params = RobotParams::default();
    params.arm = params.arm.with_payload(payload);
    let q0 = [(-15.0f64).to_radians(), 70.0f64.to_radians()];
    let x = HydraulicRobot::new(params)
        .static_equilibrium(q0)
        .expect("equilibrium");
    assert_eq!(got, [x[4], x[5]]);
    let unloaded = HydraulicRobot::default()
        .static_equilibrium(q0)
        .expect("equilibrium");
    for i in 0..2 {
        assert!(
            got[i] > unloaded[4 + i] * 1.05,
            "joint {i}: {} vs {}",
            got[i],
            unloaded[4 + i]
        );
    }
}

#[test]
fn inputs_saturate_and_non_finite_inputs_are_rejected() {
    let run = |u: [f64; 2]| {
        let fmu = Fmu::new();
        fmu.init();
        assert_eq!(fmu.set_real(&vr::U, &u), OK);
        assert_eq!(fmu.step(0.0, 0.01), OK);
        fmu.get(&OUTPUTS).map(f64::to_bits)
    };
    assert_eq!(run([10.0, -10.0]), run([250.0, -1e9]), "no saturation");

    for bad in [f64::NAN, f64::INFINITY] {
        let fmu = Fmu::new();
        fmu.init();
        assert_eq!(fmu.set_real(&[vr::U[1]], &[bad]), ERROR, "{bad} accepted");
    }
}

type Messages = Arc<Mutex<Vec<String>>>;

fn instance() -> (Instance<M>, Messages) {
    let log: Messages = Arc::default();
    let sink = log.clone();
    let logger = Logger::with_sink(
        "plant",
        Box::new(move |_, _, msg| sink.lock().unwrap().push(msg.to_owned())),
    );
    (
        Instance::new(logger, &INFO.guid(), None).expect("instance"),
        log,
    )
}

#[test]
fn impossible_equilibrium_is_an_error_with_a_reason() {
    let (mut inst, log) = instance();
    assert_eq!(inst.set_real(&[vr::PAYLOAD], &[500.0]), fmi2Status::fmi2OK);
    assert_eq!(inst.setup_experiment(None, 0.0, None), fmi2Status::fmi2OK);
    assert_eq!(inst.enter_initialization_mode(), fmi2Status::fmi2OK);
    assert_eq!(inst.exit_initialization_mode(), fmi2Status::fmi2Error);
    let log = log.lock().unwrap();
    assert!(
        log.iter()
            .any(|m| m.contains("no static equilibrium") && m.contains("q0")),
        "{log:?}"
    );
}

#[test]
fn zero_parameter_is_rejected_by_name() {
    let (mut inst, log) = instance();
    let v_t = INFO
        .variables
        .iter()
        .find(|v| v.name == "cylinder.V_t")
        .expect("declared");
    assert_eq!(inst.set_real(&[v_t.vr], &[0.0]), fmi2Status::fmi2OK);
    assert_eq!(inst.setup_experiment(None, 0.0, None), fmi2Status::fmi2OK);
    assert_eq!(inst.enter_initialization_mode(), fmi2Status::fmi2OK);
    assert_eq!(inst.exit_initialization_mode(), fmi2Status::fmi2Error);
    assert!(
        log.lock()
            .unwrap()
            .iter()
            .any(|m| m.contains("cylinder.V_t"))
    );
}

#[test]
fn host_tolerance_wins_and_rk4_can_be_chosen() {
    let (mut inst, _) = instance();
    assert_eq!(
        inst.setup_experiment(Some(1e-6), 0.0, None),
        fmi2Status::fmi2OK
    );
    assert_eq!(inst.enter_initialization_mode(), fmi2Status::fmi2OK);
    assert_eq!(inst.exit_initialization_mode(), fmi2Status::fmi2OK);
    assert_eq!(
        inst.model().solver(),
        Some(SolverChoice::Dopri5 { rtol: 1e-6 })
    );

    let (mut inst, _) = instance();
    assert_eq!(inst.set_real(&[vr::RTOL], &[1e-7]), fmi2Status::fmi2OK);
    assert_eq!(inst.setup_experiment(None, 0.0, None), fmi2Status::fmi2OK);
    assert_eq!(inst.enter_initialization_mode(), fmi2Status::fmi2OK);
    assert_eq!(inst.exit_initialization_mode(), fmi2Status::fmi2OK);
    assert_eq!(
        inst.model().solver(),
        Some(SolverChoice::Dopri5 { rtol: 1e-7 })
    );

    let (mut inst, _) = instance();
    assert_eq!(
        inst.set_integer(&[vr::SOLVER], &[solver_item::RK4]),
        fmi2Status::fmi2OK
    );
    assert_eq!(inst.set_real(&[vr::H_MAX], &[5e-4]), fmi2Status::fmi2OK);
    assert_eq!(
        inst.setup_experiment(Some(1e-6), 0.0, None),
        fmi2Status::fmi2OK
    );
    assert_eq!(inst.enter_initialization_mode(), fmi2Status::fmi2OK);
    assert_eq!(inst.exit_initialization_mode(), fmi2Status::fmi2OK);
    assert_eq!(
        inst.model().solver(),
        Some(SolverChoice::Rk4 { h_max: 5e-4 })
    );
    assert_eq!(inst.do_step(0.0, 2e-3), fmi2Status::fmi2OK);
    // A step RK4 would take 2e12 sub-steps for is refused at once (it ran for weeks).
    let started = std::time::Instant::now();
    assert_eq!(inst.do_step(2e-3, 1e9), fmi2Status::fmi2Error);
    assert!(started.elapsed().as_secs() < 1);
}

/// `n` steps of `h` from step index `k0` with the input `u` held throughout; the outputs after each step.
fn run_held(fmu: &Fmu, k0: usize, n: usize, h: f64, u: [f64; 2]) -> Vec<[f64; 14]> {
    (k0..k0 + n)
        .map(|k| {
            assert_eq!(fmu.set_real(&vr::U, &u), OK);
            assert_eq!(fmu.step(k as f64 * h, h), OK, "step {k}");
            fmu.get(&OUTPUTS)
        })
        .collect()
}

/// A plant FMU with `payload.pickup.m`, `payload.pickup.t` set (none if `pickup` is `None`), initialized.
fn with_pickup(pickup: Option<(f64, f64)>) -> Fmu {
    let fmu = Fmu::new();
    if let Some((m, t)) = pickup {
        assert_eq!(fmu.set_real(&[vr::PICKUP_M, vr::PICKUP_T], &[m, t]), OK);
    }
    fmu.init();
    fmu
}

/// The first step at which two runs' outputs differ in any bit.
fn first_difference(a: &[[f64; 14]], b: &[[f64; 14]]) -> Option<usize> {
    bits(a).iter().zip(bits(b)).position(|(x, y)| *x != y)
}

#[test]
fn payload_pickup_switches_at_the_first_step_at_or_after_its_time() {
    let (h, n) = (2e-3, 500);
    let q0 = [(-15.0f64).to_radians(), 70.0f64.to_radians()];
    let robot = HydraulicRobot::default();
    let hold = robot.holding_input(&robot.static_equilibrium(q0).expect("equilibrium"));
    let plain = run_held(&with_pickup(None), 0, n, h, hold);
    // The holding input keeps the unloaded arm still, so any motion below is the pick-up's.
    let moved =
        |rows: &[[f64; 14]], k: usize| (rows[k][0] - q0[0]).abs().max((rows[k][1] - q0[1]).abs());
    assert!(moved(&plain, n - 1) < 1e-9);

    // Step 250 starts at t = 0.5 s (250 · 2 ms, rounding included); a time inside step 249 also switches at 250.
    for (t, switch_step) in [(0.5, 250), (0.499, 250), (0.501, 251), (0.0, 0)] {
        let picked = run_held(&with_pickup(Some((5.0, t))), 0, n, h, hold);
        assert_eq!(
            first_difference(&plain, &picked),
            Some(switch_step),
            "pick-up at t = {t} s: the runs must agree bit for bit up to the switching step"
        );
        // Mass changed, pressures did not: the arm sags (a 5 kg tip load is about +30 % on link 2's gravity torque).
        let sag = moved(&picked, n - 1);
        assert!(
            sag > 1e-3,
            "pick-up at t = {t} s: the arm moved only {sag:e} rad"
        );
    }
    // No mass, no switch, whatever the time.
    let none = run_held(&with_pickup(Some((0.0, 0.5))), 0, n, h, hold);
    assert_eq!(first_difference(&plain, &none), None);
}

#[test]
fn payload_pickup_survives_state_restore_bit_for_bit() {
    let (h, u) = (2e-3, [0.3, -0.2]);
    // Saved before the pick-up (pending) and after it (switched parameters).
    for save_step in [200, 300] {
        let fmu = with_pickup(Some((5.0, 0.5)));
        run_held(&fmu, 0, save_step, h, u);
        let state = fmu.get_state();
        let first = run_held(&fmu, save_step, 200, h, u);
        fmu.set_state(state);
        let again = run_held(&fmu, save_step, 200, h, u);
        assert!(bits(&first) == bits(&again), "restore at step {save_step}");

        let bytes = fmu.serialize(state);
        let other = Fmu::new();
        let restored = other.deserialize(&bytes);
        other.set_state(restored);
        other.free_state(restored);
        let third = run_held(&other, save_step, 200, h, u);
        assert!(
            bits(&first) == bits(&third),
            "deserialized at step {save_step}"
        );
        fmu.free_state(state);

        // And the restored runs really include the pick-up: without it they differ.
        let plain = with_pickup(None);
        run_held(&plain, 0, save_step, h, u);
        let without = run_held(&plain, save_step, 200, h, u);
        assert!(first_difference(&first, &without).is_some());
    }
}

/// Every item of the `solver` enumeration, set through the FMI set call, selects the integrator of the same name
/// (a swapped decoding, or swapped items, fails here).
#[test]
fn every_solver_item_selects_the_integrator_of_its_name() {
    let items = INFO
        .enum_types
        .iter()
        .find(|t| t.name == "Integrator")
        .expect("declared")
        .items;
    assert_eq!(items.len(), 2);
    for (n, (item, _)) in items.iter().enumerate() {
        let (mut inst, _) = instance();
        let value = n as i32 + 1;
        assert_eq!(
            inst.set_integer(&[vr::SOLVER], &[value]),
            fmi2Status::fmi2OK
        );
        assert_eq!(inst.setup_experiment(None, 0.0, None), fmi2Status::fmi2OK);
        assert_eq!(inst.enter_initialization_mode(), fmi2Status::fmi2OK);
        assert_eq!(inst.exit_initialization_mode(), fmi2Status::fmi2OK);
        let selected = match inst.model().solver().expect("initialized") {
            SolverChoice::Dopri5 { .. } => "dopri5",
            SolverChoice::Rk4 { .. } => "rk4",
        };
        assert_eq!(selected, *item, "solver = {value}");
    }
}

/// Every output at the exit of initialization mode, as bits, after `set` (called in initialization mode).
fn initial_outputs(set: impl FnOnce(&mut Instance<M>)) -> Vec<u64> {
    let (mut inst, _) = instance();
    assert_eq!(inst.setup_experiment(None, 0.0, None), fmi2Status::fmi2OK);
    assert_eq!(inst.enter_initialization_mode(), fmi2Status::fmi2OK);
    set(&mut inst);
    assert_eq!(inst.exit_initialization_mode(), fmi2Status::fmi2OK);
    let vrs: Vec<u32> = INFO
        .variables
        .iter()
        .filter(|v| v.causality == fmi2_export::Causality::Output)
        .map(|v| v.vr)
        .collect();
    let mut y = vec![0.0; vrs.len()];
    assert_eq!(inst.get_real(&vrs, &mut y), fmi2Status::fmi2OK);
    y.iter().map(|x| x.to_bits()).collect()
}

/// Changing a known (an input or a parameter) before the exit of initialization mode changes only the outputs
/// whose declared initial dependencies name it; the inputs change none.
#[test]
fn initial_outputs_change_only_with_the_knowns_they_declare() {
    use fmi2_export::{Causality, Dependencies, VarType};
    let outputs: Vec<_> = INFO
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .collect();
    let baseline = initial_outputs(|_| {});
    let mut moved = 0;
    for k in INFO.variables {
        if !matches!(k.causality, Causality::Input | Causality::Parameter) {
            continue;
        }
        let start = k.start.expect("a known has a start value");
        let after = initial_outputs(|inst| {
            let status = match k.ty {
                // Down by 1 % (or off zero): valid for every parameter's range, and the arm still has an
                // equilibrium.
                VarType::Real => {
                    let x = if start == 0.0 { 1e-3 } else { 0.99 * start };
                    inst.set_real(&[k.vr], &[x])
                }
                VarType::Integer | VarType::Enumeration(_) => {
                    inst.set_integer(&[k.vr], &[if start == 1.0 { 2 } else { 1 }])
                }
                VarType::Boolean => inst.set_boolean(&[k.vr], &[start == 0.0]),
            };
            assert_eq!(status, fmi2Status::fmi2OK, "set {}", k.name);
        });
        for (o, (a, b)) in outputs.iter().zip(baseline.iter().zip(&after)) {
            if a == b {
                continue;
            }
            moved += 1;
            let declared = match o.initial_dependencies {
                Dependencies::All => true,
                Dependencies::None => false,
                Dependencies::On(names) => names.contains(&k.name),
            };
            assert!(
                declared,
                "{} at initialization changes with {}, which it does not declare",
                o.name, k.name
            );
            assert_ne!(k.causality, Causality::Input, "{}", k.name);
        }
    }
    // The equilibrium moves with the robot's parameters, the payload and q0.
    assert!(moved > 100, "only {moved} output changes");
}

/// A host tolerance outside `solver.rtol`'s range is brought into it with a warning, instead of
/// failing at the first step (1e300); one that is not a positive number is refused by
/// `fmi2SetupExperiment` itself.
#[test]
fn a_host_tolerance_out_of_range_is_clamped_with_a_warning() {
    for (host, used) in [
        (1e300, robot_fmi::solver::RTOL_MAX),
        (1e-300, robot_fmi::solver::RTOL_MIN),
    ] {
        let (mut inst, log) = instance();
        assert_eq!(
            inst.setup_experiment(Some(host), 0.0, None),
            fmi2Status::fmi2OK
        );
        assert_eq!(inst.enter_initialization_mode(), fmi2Status::fmi2OK);
        assert_eq!(inst.exit_initialization_mode(), fmi2Status::fmi2OK);
        assert_eq!(
            inst.model().solver(),
            Some(SolverChoice::Dopri5 { rtol: used }),
            "{host}"
        );
        assert!(
            log.lock()
                .unwrap()
                .iter()
                .any(|m| m.contains("outside") && m.contains("integrating at rtol")),
            "{host}: {:?}",
            log.lock().unwrap()
        );
        assert_eq!(inst.do_step(0.0, 2e-3), fmi2Status::fmi2OK, "{host}");
    }
    for host in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let (mut inst, _) = instance();
        assert_eq!(
            inst.setup_experiment(Some(host), 0.0, None),
            fmi2Status::fmi2Error,
            "{host}"
        );
    }
}
