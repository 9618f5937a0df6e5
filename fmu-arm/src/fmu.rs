//! The arm as an FMI 2.0 Co-Simulation FMU, model identifier `Arm`.
//!
//! The interface is the const table [`VARIABLES`]: time, the hydraulic joint torques as inputs, the joint
//! angles and velocities as outputs (states: no direct feedthrough), the robot's parameter block (shared
//! through `robot-fmi`) and the arm's own parameters. The torques are interpolated over a step from the
//! derivatives the host sets (`fmi2SetRealInputDerivatives`, orders 1 and 2), else held.

use fmi2_export::table::{UNNUMBERED, numbered};
use fmi2_export::{
    CoSimModel, Context, Dependencies, Experiment, ModelError, ModelInfo, StateError, StateReader,
    StateWriter, UnitDecl, Values, Variable, concat,
};
use robot_fmi::N_PARAMS;
use robot_model::N_ARM;

use crate::simulator::{ArmSimulator, Poly, at_rest};

/// Value references, taken by name from the numbered table [`VARIABLES`].
pub mod vr {
    use super::VARIABLES as T;
    use fmi2_export::BaseType::Real;
    use fmi2_export::table::{value_reference as one, value_references as all};

    /// `time`.
    pub const TIME: u32 = one(&T, Real, "time");
    /// `joint[i].tau` (input).
    pub const TAU: [u32; 2] = all(&T, Real, ["joint[1].tau", "joint[2].tau"]);
    /// `joint[i].q` (output).
    pub const Q: [u32; 2] = all(&T, Real, ["joint[1].q", "joint[2].q"]);
    /// `joint[i].dq` (output).
    pub const DQ: [u32; 2] = all(&T, Real, ["joint[1].dq", "joint[2].dq"]);
    /// First variable of the robot parameter block.
    pub const ROBOT: u32 = robot_fmi::first_vr(&T);
    /// `payload.m`.
    pub const PAYLOAD: u32 = one(&T, Real, "payload.m");
    /// `q0[i]`.
    pub const Q0: [u32; 2] = all(&T, Real, ["q0[1]", "q0[2]"]);
    /// `solver.rtol`.
    pub const RTOL: u32 = one(&T, Real, "solver.rtol");
}

/// The units: the shared list and the joint torque.
pub const UNITS: [UnitDecl; robot_fmi::UNITS.len() + 1] = concat(&[
    robot_fmi::UNITS,
    &[UnitDecl::si("N.m", [1, 2, -2, 0, 0, 0, 0, 0])],
]);

const AT_REST: [&str; 2] = ["q0[1]", "q0[2]"];

const fn output(name: &'static str, unit: &'static str, description: &'static str) -> Variable {
    Variable::real_output(name, UNNUMBERED)
        .unit(unit)
        .describe(description)
        .depends(Dependencies::None)
        .initially_depends(Dependencies::On(&AT_REST))
}

const SIGNALS: [Variable; 7] = [
    Variable::time(UNNUMBERED),
    // Start values: 0, not the holding torque; connect joint[i].tau to the drive (whose initial torque holds the
    // arm at q0), or set them.
    Variable::real_input("joint[1].tau", UNNUMBERED, 0.0)
        .unit("N.m")
        .describe("Hydraulic torque on joint 1 (from the drive)"),
    Variable::real_input("joint[2].tau", UNNUMBERED, 0.0)
        .unit("N.m")
        .describe("Hydraulic torque on joint 2 (from the drive)"),
    output("joint[1].q", "rad", "Angle of link 1 from the horizontal").display("deg"),
    output("joint[2].q", "rad", "Angle of link 2 relative to link 1").display("deg"),
    output("joint[1].dq", "rad/s", "Angular velocity of joint 1").display("deg/s"),
    output("joint[2].dq", "rad/s", "Angular velocity of joint 2").display("deg/s"),
];

const ARM_PARAMETERS: [Variable; 4] = [
    Variable::real_parameter("payload.m", UNNUMBERED, 0.0)
        .unit("kg")
        .min(0.0)
        .describe("Point mass carried at the tip of link 2"),
    Variable::real_parameter("q0[1]", UNNUMBERED, (-15.0f64).to_radians())
        .unit("rad")
        .display("deg")
        .describe("Initial angle of joint 1; the arm starts at rest"),
    Variable::real_parameter("q0[2]", UNNUMBERED, 70.0f64.to_radians())
        .unit("rad")
        .display("deg")
        .describe("Initial angle of joint 2; the arm starts at rest"),
    Variable::real_parameter("solver.rtol", UNNUMBERED, 1e-9)
        .range(robot_fmi::solver::RTOL_MIN, robot_fmi::solver::RTOL_MAX)
        .describe("Relative tolerance of dopri5 when the host sets no tolerance (the host's tolerance wins)"),
];

/// Number of variables of the FMU.
pub const N_VARIABLES: usize = SIGNALS.len() + N_PARAMS + ARM_PARAMETERS.len();

/// The interface, in ScalarVariable order, numbered.
pub const VARIABLES: [Variable; N_VARIABLES] = numbered(concat(&[
    &SIGNALS,
    &robot_fmi::parameters(),
    &ARM_PARAMETERS,
]));

/// The static description of the FMU.
pub const INFO: ModelInfo = ModelInfo {
    model_name: "Arm",
    model_identifier: "Arm",
    description: "Rigid two-link arm in a vertical plane with the piston masses, piston friction and piston weight \
                  of its two cylinders (the plant split at its power bond; 4 states). Inputs: the hydraulic joint \
                  torques, interpolated over a step from their derivatives (order 2); outputs: joint angles and \
                  velocities.",
    author: "hydroarm",
    version: env!("CARGO_PKG_VERSION"),
    default_experiment: Experiment {
        start_time: 0.0,
        stop_time: 2.6,
        step_size: 0.0001,
        tolerance: None,
    },
    units: &UNITS,
    enum_types: &[],
    variables: &VARIABLES,
    max_input_derivative_order: 2,
};

/// The arm FMU: nothing before initialization, then the running simulator.
#[derive(Debug, Clone, Default)]
pub struct ArmFmu {
    sim: Option<ArmSimulator>,
}

impl ArmFmu {
    /// The simulator, once initialized.
    pub fn simulator(&self) -> Option<&ArmSimulator> {
        self.sim.as_ref()
    }
}

fn poly(values: &Values, vr: u32) -> Poly {
    [
        values.input_derivative(vr, 0),
        values.input_derivative(vr, 1),
        values.input_derivative(vr, 2),
    ]
}

fn write_outputs(values: &mut Values, sim: &ArmSimulator) {
    let (q, dq) = (sim.q(), sim.dq());
    for i in 0..2 {
        values.set_real(vr::Q[i], q[i]);
        values.set_real(vr::DQ[i], dq[i]);
    }
}

impl CoSimModel for ArmFmu {
    const INFO: ModelInfo = INFO;

    fn new() -> Self {
        Self::default()
    }

    fn initialize(&mut self, values: &mut Values, ctx: &Context<'_>) -> Result<(), ModelError> {
        self.sim = None;
        robot_fmi::validate(values, vr::ROBOT).map_err(|e| ModelError::error(e.to_string()))?;
        let mut params = robot_fmi::robot_params(values, vr::ROBOT);
        params.arm = params.arm.with_payload(values.real(vr::PAYLOAD));
        let q0 = [values.real(vr::Q0[0]), values.real(vr::Q0[1])];
        let rtol = robot_fmi::solver::relative_tolerance(ctx, values.real(vr::RTOL));
        let sim = ArmSimulator::new(params, rtol, ctx.start_time, at_rest(q0));
        write_outputs(values, &sim);
        self.sim = Some(sim);
        Ok(())
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        t: f64,
        h: f64,
        _ctx: &Context<'_>,
    ) -> Result<(), ModelError> {
        let Some(sim) = self.sim.as_mut() else {
            return Err(ModelError::error("DoStep before initialization"));
        };
        let tau = [poly(values, vr::TAU[0]), poly(values, vr::TAU[1])];
        for (i, p) in tau.iter().enumerate() {
            if p.iter().any(|c| !c.is_finite()) {
                return Err(ModelError::error(format!(
                    "input joint[{}].tau at t = {t} s is not finite",
                    i + 1
                )));
            }
        }
        sim.t = t;
        sim.step(h, &tau).map_err(|e| {
            ModelError::error(format!(
                "arm integration over [{}, {}] s stopped at t = {} s: {e}",
                ode::Short(t),
                ode::Short(t + h),
                ode::Short(sim.t)
            ))
        })?;
        if let Some(i) = sim.x.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::error(format!(
                "arm state component {i} became {} at t = {} s",
                sim.x[i], sim.t
            )));
        }
        write_outputs(values, sim);
        Ok(())
    }

    fn save_state(&self, w: &mut StateWriter) {
        let run = self.sim.as_ref().map(ArmSimulator::run_state);
        robot_fmi::run_state::write(w, run.as_ref());
    }

    fn load_state(&mut self, r: &mut StateReader<'_>) -> Result<(), StateError> {
        self.sim = robot_fmi::run_state::read::<N_ARM>(r)?
            .as_ref()
            .map(ArmSimulator::from_run_state);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_consistent() {
        assert_eq!(INFO.check(), Ok(()));
        assert_eq!(VARIABLES[vr::ROBOT as usize].name, "arm.g");
        assert_eq!(VARIABLES[vr::RTOL as usize].name, "solver.rtol");
        assert_eq!(INFO.counts(), [N_VARIABLES, 0, 0]);
    }
}
