//! An in-process host for the `AdaptiveController` FMU: one `Instance`, variables by name, messages captured.
#![allow(
    dead_code,
    reason = "each test binary uses a different part of this module"
)]

use fmi2_export::fmi2_sys::fmi2Status;
use fmi2_export::{BaseType, Instance, Logger};
use fmu_controller::ControllerOutputs;
use fmu_controller::fmu::{AdaptiveControllerFmu, INFO};
use std::sync::{Arc, Mutex};

pub const OK: fmi2Status = fmi2Status::fmi2OK;
pub const ERROR: fmi2Status = fmi2Status::fmi2Error;

/// Number of outputs compared: 30 Real, then the 2 Boolean ones (as 0.0 / 1.0).
pub const N_OUT: usize = 32;

/// Number of Real outputs at the front of [`OUTPUTS`].
pub const N_REAL_OUT: usize = 30;

/// The outputs compared against the library, in this order.
pub const OUTPUTS: [&str; N_OUT] = [
    "valve[1].u",
    "valve[2].u",
    "ref[1].q",
    "ref[1].dq",
    "ref[2].q",
    "ref[2].dq",
    "error[1]",
    "error[2]",
    "ff[1].u",
    "ff[2].u",
    "fb[1].du",
    "fb[2].du",
    "factor[1]",
    "factor[2]",
    "est[1].a1",
    "est[1].a2",
    "est[1].b0",
    "est[1].b1",
    "est[1].d1",
    "est[1].d2",
    "est[2].a1",
    "est[2].a2",
    "est[2].b0",
    "est[2].b1",
    "est[2].d1",
    "est[2].d2",
    "aff[1].down",
    "aff[1].up",
    "aff[2].down",
    "aff[2].up",
    "est[1].b0_on_bound",
    "est[2].b0_on_bound",
];

/// The library's outputs in [`OUTPUTS`] order.
pub fn expected(o: &ControllerOutputs) -> [f64; N_OUT] {
    [
        o.u[0],
        o.u[1],
        o.q_d[0],
        o.dq_d[0],
        o.q_d[1],
        o.dq_d[1],
        o.error[0],
        o.error[1],
        o.u_ff[0],
        o.u_ff[1],
        o.du[0],
        o.du[1],
        o.factor[0],
        o.factor[1],
        o.theta[0][0],
        o.theta[0][1],
        o.theta[0][2],
        o.theta[0][3],
        o.d[0][0],
        o.d[0][1],
        o.theta[1][0],
        o.theta[1][1],
        o.theta[1][2],
        o.theta[1][3],
        o.d[1][0],
        o.d[1][1],
        o.aff[0][0],
        o.aff[0][1],
        o.aff[1][0],
        o.aff[1][1],
        f64::from(u8::from(o.b0_on_bound[0])),
        f64::from(u8::from(o.b0_on_bound[1])),
    ]
}

pub fn vr(name: &str) -> (BaseType, u32) {
    let v = INFO
        .variables
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"));
    (v.ty.base(), v.vr)
}

pub fn real_vr(name: &str) -> u32 {
    let (b, r) = vr(name);
    assert_eq!(b, BaseType::Real, "{name}");
    r
}

pub struct Host {
    pub fmu: Instance<AdaptiveControllerFmu>,
    pub log: Arc<Mutex<Vec<String>>>,
}

impl Host {
    pub fn new() -> Host {
        let log: Arc<Mutex<Vec<String>>> = Arc::default();
        let sink = log.clone();
        let logger = Logger::with_sink(
            "controller",
            Box::new(move |_, _, m| sink.lock().unwrap().push(m.to_owned())),
        );
        Host {
            fmu: Instance::new(logger, &INFO.guid(), None).expect("instantiate"),
            log,
        }
    }

    /// Setup at `t0`, enter and exit initialization mode.
    pub fn init(&mut self, t0: f64) -> fmi2Status {
        assert_eq!(self.fmu.setup_experiment(None, t0, None), OK);
        assert_eq!(self.fmu.enter_initialization_mode(), OK);
        self.fmu.exit_initialization_mode()
    }

    pub fn set(&mut self, name: &str, x: f64) -> fmi2Status {
        self.fmu.set_real(&[real_vr(name)], &[x])
    }

    pub fn set_integer(&mut self, name: &str, x: i32) -> fmi2Status {
        let (b, r) = vr(name);
        assert_eq!(b, BaseType::Integer, "{name}");
        self.fmu.set_integer(&[r], &[x])
    }

    pub fn set_boolean(&mut self, name: &str, x: bool) -> fmi2Status {
        let (b, r) = vr(name);
        assert_eq!(b, BaseType::Boolean, "{name}");
        self.fmu.set_boolean(&[r], &[x])
    }

    pub fn get(&mut self, name: &str) -> f64 {
        let mut out = [0.0];
        assert_eq!(self.fmu.get_real(&[real_vr(name)], &mut out), OK);
        out[0]
    }

    pub fn outputs(&mut self) -> [f64; N_OUT] {
        let mut out = [0.0; N_OUT];
        let vrs: Vec<u32> = OUTPUTS[..N_REAL_OUT].iter().map(|n| real_vr(n)).collect();
        assert_eq!(self.fmu.get_real(&vrs, &mut out[..N_REAL_OUT]), OK);
        let flags: Vec<u32> = OUTPUTS[N_REAL_OUT..]
            .iter()
            .map(|n| {
                let (b, r) = vr(n);
                assert_eq!(b, BaseType::Boolean, "{n}");
                r
            })
            .collect();
        let mut b = vec![false; flags.len()];
        assert_eq!(self.fmu.get_boolean(&flags, &mut b), OK);
        for (o, b) in out[N_REAL_OUT..].iter_mut().zip(b) {
            *o = f64::from(u8::from(b));
        }
        out
    }

    pub fn set_q(&mut self, q: [f64; 2]) {
        assert_eq!(
            self.fmu
                .set_real(&[real_vr("joint[1].q"), real_vr("joint[2].q")], &q),
            OK
        );
    }

    pub fn last_message(&self) -> String {
        self.log.lock().unwrap().last().cloned().unwrap_or_default()
    }
}

/// A measured angle near the reference: `q_d(t_k)` minus a small, smooth, known error.
pub fn measured(q_d: [f64; 2], k: u64) -> [f64; 2] {
    let t = k as f64 * 2e-3;
    [
        q_d[0] - 0.004 * (9.0 * t).sin() - 0.001,
        q_d[1] + 0.003 * (6.0 * t).cos(),
    ]
}

/// Bit-exact comparison of output vectors, naming the first differing output.
pub fn assert_bits(what: &str, got: &[f64; N_OUT], want: &[f64; N_OUT]) {
    for n in 0..N_OUT {
        assert_eq!(
            got[n].to_bits(),
            want[n].to_bits(),
            "{what}: {} = {} but the library gives {}",
            OUTPUTS[n],
            got[n],
            want[n]
        );
    }
}
