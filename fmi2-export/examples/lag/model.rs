//! `Lag`: the smallest complete model of the export layer, and the page to copy when you write
//! your own FMU.
//!
//! A first-order lag `dx/dt = (k*u - x)/tau`, integrated exactly over each communication step
//! (or by explicit Euler when `mode = euler`), with a step counter as internal state. It has one
//! variable of every kind the layer handles: the independent `time`, a Real input and output, fixed
//! and tunable Real parameters with bounds and a unit, an Integer output, an enumeration parameter,
//! and a tunable Boolean parameter. Two parameters exist so that tests can make it fail on
//! purpose: `failAt` (an `fmi2Error` from `do_step` from that time on) and `hold` (an
//! `fmi2Discard`); and an input of exactly 13 makes `do_step` panic, which the layer must turn
//! into `fmi2Error`.
//!
//! The three steps of a model crate, all in this file and `lib.rs` beside it:
//! 1. the interface as one `const` [`ModelInfo`] table ([`INFO`]): the export layer derives the
//!    GUID, the value store, the start values, get/set rules and modelDescription.xml from it;
//! 2. the behaviour as an impl of [`CoSimModel`] over plain Rust data and the [`Values`] store;
//! 3. `fmi2_export::export_fmu!(Lag);` in the crate built as the `cdylib` (see `lib.rs`).
//!
//! The export layer's own tests include this file, and run the conformance kit on it.

use fmi2_export::*;

/// Value references: dense per base type, starting at 0.
pub mod vr {
    /// `time` (Real).
    pub const TIME: u32 = 0;
    /// `u`, the input (Real).
    pub const U: u32 = 1;
    /// `x`, the output (Real).
    pub const X: u32 = 2;
    /// `k`, the gain (Real, fixed parameter in [0, 10]).
    pub const K: u32 = 3;
    /// `tau`, the time constant (Real, tunable parameter > 0).
    pub const TAU: u32 = 4;
    /// `failAt` (Real parameter): `do_step` fails from this time on.
    pub const FAIL_AT: u32 = 5;
    /// `steps` (Integer output).
    pub const STEPS: u32 = 0;
    /// `mode` (Integer, enumeration `Mode`).
    pub const MODE: u32 = 1;
    /// `hold` (Boolean, tunable parameter): `do_step` discards while it is set.
    pub const HOLD: u32 = 0;
}

/// The variables, in value-reference order per base type.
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

/// The whole interface: names, default experiment, units, enumerations, variables.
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
    max_input_derivative_order: 0,
};

/// The model's own state: everything that is not in the value store.
#[derive(Debug, Clone, PartialEq)]
pub struct Lag {
    /// The lag's state.
    pub x: f64,
    /// Steps taken since initialization.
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
