//! A small model used to test the export layer without any physics: a first-order lag
//! `dx/dt = (k*u - x)/tau`, integrated exactly over each step, plus a step counter as internal state.
#![allow(
    dead_code,
    reason = "each test binary uses a different part of this module"
)]

use fmi2_export::*;

pub mod vr {
    pub const TIME: u32 = 0;
    pub const U: u32 = 1;
    pub const X: u32 = 2;
    pub const K: u32 = 3;
    pub const TAU: u32 = 4;
    pub const FAIL_AT: u32 = 5;
    pub const STEPS: u32 = 0; // Integer
    pub const MODE: u32 = 1; // Integer (enumeration)
    pub const HOLD: u32 = 0; // Boolean
}

pub const VARIABLES: &[Variable] = &[
    Variable::time(vr::TIME),
    Variable::real_input("u", vr::U, 0.0).describe("input"),
    Variable::real_output("x", vr::X)
        .depends(Dependencies::None)
        .describe("state"),
    Variable::real_parameter("k", vr::K, 2.0)
        .range(0.0, 10.0)
        .describe("gain"),
    Variable::real_parameter("tau", vr::TAU, 0.5)
        .tunable()
        .min(1e-6)
        .describe("time constant")
        .unit("s"),
    Variable::real_parameter("failAt", vr::FAIL_AT, 1e9)
        .describe("time from which DoStep fails")
        .unit("s"),
    Variable {
        ty: VarType::Integer,
        ..Variable::discrete_output("steps", vr::STEPS).depends(Dependencies::None)
    },
    Variable::enum_parameter("mode", vr::MODE, "Mode", 1),
    Variable::boolean_parameter("hold", vr::HOLD, false).tunable(),
];

pub const INFO: ModelInfo = ModelInfo {
    model_name: "Lag",
    model_identifier: "Lag",
    description: "First-order lag for export-layer tests",
    author: "hydroarm",
    version: "0.1.0",
    default_experiment: Experiment {
        start_time: 0.0,
        stop_time: 10.0,
        step_size: 0.01,
        tolerance: None,
    },
    units: &[UnitDecl::si("s", [0, 0, 1, 0, 0, 0, 0, 0])],
    enum_types: &[EnumTypeDecl {
        name: "Mode",
        description: "test",
        items: &[("exact", ""), ("euler", "")],
    }],
    variables: VARIABLES,
};

#[derive(Debug, Clone, PartialEq)]
pub struct Lag {
    pub x: f64,
    pub steps: u64,
}

impl CoSimModel for Lag {
    const INFO: ModelInfo = INFO;

    fn new() -> Self {
        Lag { x: 0.0, steps: 0 }
    }

    fn initialize(&mut self, values: &mut Values, ctx: &Context<'_>) -> Result<(), ModelError> {
        self.x = 0.0;
        self.steps = 0;
        values.set_real(vr::X, self.x);
        values.set_integer(vr::STEPS, 0);
        ctx.logger.event("initialized");
        Ok(())
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        t: f64,
        h: f64,
        _ctx: &Context<'_>,
    ) -> Result<(), ModelError> {
        if t + h > values.real(vr::FAIL_AT) {
            return Err(ModelError::error(format!(
                "asked to fail past {} (100% on purpose)",
                values.real(vr::FAIL_AT)
            )));
        }
        if values.boolean(vr::HOLD) {
            return Err(ModelError::discard("hold is set"));
        }
        let (u, k, tau) = (values.real(vr::U), values.real(vr::K), values.real(vr::TAU));
        // A deliberate bug, so that the tests can prove a panic never reaches the host.
        assert!(u != 13.0, "unlucky input");
        let target = k * u;
        self.x = match values.integer(vr::MODE) {
            1 => target + (self.x - target) * (-h / tau).exp(),
            _ => self.x + h * (target - self.x) / tau,
        };
        self.steps += 1;
        values.set_real(vr::X, self.x);
        values.set_integer(vr::STEPS, self.steps as i32);
        Ok(())
    }

    fn save_state(&self, w: &mut StateWriter) {
        w.f64(self.x);
        w.u64(self.steps);
    }

    fn load_state(&mut self, r: &mut StateReader<'_>) -> Result<(), StateError> {
        self.x = r.f64()?;
        self.steps = r.u64()?;
        Ok(())
    }
}
