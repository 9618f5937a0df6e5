//! The hydraulic drive as an FMI 2.0 Co-Simulation FMU, model identifier `HydraulicDrive`.
//!
//! The interface is the const table [`VARIABLES`]: time, the valve voltages and the joint motion as inputs,
//! the hydraulic joint torques, load pressures and spool positions as outputs, the robot's parameter block
//! (shared with the plant and the controller through `robot-fmi`) and the drive's own parameters. The inputs
//! are interpolated over a step from the derivatives the host sets (`fmi2SetRealInputDerivatives`, orders 1
//! and 2), else held. The torque `joint[i].tau = r_i(q_i) A P_L,i` depends directly on the input `joint[i].q`.

use fmi2_export::table::{UNNUMBERED, numbered};
use fmi2_export::{
    CoSimModel, Context, Dependencies, Experiment, ModelError, ModelInfo, StateError, StateReader,
    StateWriter, UnitDecl, Values, Variable, concat,
};
use robot_fmi::N_PARAMS;
use robot_model::N_DRIVE;
use robot_model::split::drive_state;

use crate::simulator::{DriveInputs, DriveSimulator, Poly, eval, static_equilibrium};

/// Value references, taken by name from the numbered table [`VARIABLES`].
pub mod vr {
    use super::VARIABLES as T;
    use fmi2_export::BaseType::Real;
    use fmi2_export::table::{value_reference as one, value_references as all};

    /// `time`.
    pub const TIME: u32 = one(&T, Real, "time");
    /// `valve[i].u` (input).
    pub const U: [u32; 2] = all(&T, Real, ["valve[1].u", "valve[2].u"]);
    /// `joint[i].q` (input).
    pub const Q: [u32; 2] = all(&T, Real, ["joint[1].q", "joint[2].q"]);
    /// `joint[i].dq` (input).
    pub const DQ: [u32; 2] = all(&T, Real, ["joint[1].dq", "joint[2].dq"]);
    /// `joint[i].tau` (output).
    pub const TAU: [u32; 2] = all(&T, Real, ["joint[1].tau", "joint[2].tau"]);
    /// `cylinder[i].p` (output).
    pub const P_LOAD: [u32; 2] = all(&T, Real, ["cylinder[1].p", "cylinder[2].p"]);
    /// `valve[i].xv` (output).
    pub const SPOOL_X: [u32; 2] = all(&T, Real, ["valve[1].xv", "valve[2].xv"]);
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

/// What the outputs are computed from at the exit of initialization mode: the static equilibrium at `q0`.
const AT_REST: [&str; N_PARAMS + 3] =
    concat(&[&robot_fmi::NAMES, &["payload.m", "q0[1]", "q0[2]"]]);
const TAU1_INITIAL: [&str; N_PARAMS + 4] = concat(&[&AT_REST, &["joint[1].q"]]);
const TAU2_INITIAL: [&str; N_PARAMS + 4] = concat(&[&AT_REST, &["joint[2].q"]]);

const fn state_output(
    name: &'static str,
    unit: &'static str,
    description: &'static str,
) -> Variable {
    Variable::real_output(name, UNNUMBERED)
        .unit(unit)
        .describe(description)
        .depends(Dependencies::None)
        .initially_depends(Dependencies::On(&AT_REST))
}

const SIGNALS: [Variable; 13] = [
    Variable::time(UNNUMBERED),
    Variable::real_input("valve[1].u", UNNUMBERED, 0.0)
        .unit("V")
        .describe("Servovalve 1 command voltage, saturated to ±valve.u_max inside the model"),
    Variable::real_input("valve[2].u", UNNUMBERED, 0.0)
        .unit("V")
        .describe("Servovalve 2 command voltage, saturated to ±valve.u_max inside the model"),
    Variable::real_input("joint[1].q", UNNUMBERED, (-15.0f64).to_radians())
        .unit("rad")
        .display("deg")
        .describe("Angle of link 1 from the horizontal (from the arm)"),
    Variable::real_input("joint[2].q", UNNUMBERED, 70.0f64.to_radians())
        .unit("rad")
        .display("deg")
        .describe("Angle of link 2 relative to link 1 (from the arm)"),
    Variable::real_input("joint[1].dq", UNNUMBERED, 0.0)
        .unit("rad/s")
        .display("deg/s")
        .describe("Angular velocity of joint 1 (from the arm); moves piston 1 at r1 dq1"),
    Variable::real_input("joint[2].dq", UNNUMBERED, 0.0)
        .unit("rad/s")
        .display("deg/s")
        .describe("Angular velocity of joint 2 (from the arm); moves piston 2 at r2 dq2"),
    Variable::real_output("joint[1].tau", UNNUMBERED)
        .unit("N.m")
        .describe("Hydraulic torque of cylinder 1 on joint 1, r1(q1) A P_L1")
        .depends(Dependencies::On(&["joint[1].q"]))
        .initially_depends(Dependencies::On(&TAU1_INITIAL)),
    Variable::real_output("joint[2].tau", UNNUMBERED)
        .unit("N.m")
        .describe("Hydraulic torque of cylinder 2 on joint 2, r2(q2) A P_L2")
        .depends(Dependencies::On(&["joint[2].q"]))
        .initially_depends(Dependencies::On(&TAU2_INITIAL)),
    state_output(
        "cylinder[1].p",
        "Pa",
        "Load pressure of cylinder 1, positive toward extension",
    )
    .display("bar"),
    state_output(
        "cylinder[2].p",
        "Pa",
        "Load pressure of cylinder 2, positive toward extension",
    )
    .display("bar"),
    state_output("valve[1].xv", "m", "Spool displacement of servovalve 1").display("mm"),
    state_output("valve[2].xv", "m", "Spool displacement of servovalve 2").display("mm"),
];

const DRIVE_PARAMETERS: [Variable; 4] = [
    Variable::real_parameter("payload.m", UNNUMBERED, 0.0)
        .unit("kg")
        .min(0.0)
        .describe("Point mass carried at the tip of link 2 (sets the holding pressures at the start)"),
    Variable::real_parameter("q0[1]", UNNUMBERED, (-15.0f64).to_radians())
        .unit("rad")
        .display("deg")
        .describe("Initial angle of joint 1; the drive starts holding the arm at rest there"),
    Variable::real_parameter("q0[2]", UNNUMBERED, 70.0f64.to_radians())
        .unit("rad")
        .display("deg")
        .describe("Initial angle of joint 2; the drive starts holding the arm at rest there"),
    Variable::real_parameter("solver.rtol", UNNUMBERED, 1e-9)
        .range(robot_fmi::solver::RTOL_MIN, robot_fmi::solver::RTOL_MAX)
        .describe("Relative tolerance of dopri5 when the host sets no tolerance (the host's tolerance wins)"),
];

/// Number of variables of the FMU.
pub const N_VARIABLES: usize = SIGNALS.len() + N_PARAMS + DRIVE_PARAMETERS.len();

/// The interface, in ScalarVariable order, numbered.
pub const VARIABLES: [Variable; N_VARIABLES] = numbered(concat(&[
    &SIGNALS,
    &robot_fmi::parameters(),
    &DRIVE_PARAMETERS,
]));

/// The static description of the FMU.
pub const INFO: ModelInfo = ModelInfo {
    model_name: "HydraulicDrive",
    model_identifier: "HydraulicDrive",
    description: "Hydraulic drive of the two-link manipulator (the plant split at its power bond): two \
                  second-order servovalves and valve-controlled symmetric cylinders with oil compliance and \
                  leakage (6 states). Inputs: valve voltages and joint motion, interpolated over a step from \
                  their derivatives (order 2); outputs: the hydraulic joint torques.",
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

/// The drive FMU: nothing before initialization, then the running simulator.
#[derive(Debug, Clone, Default)]
pub struct HydraulicDriveFmu {
    sim: Option<DriveSimulator>,
}

impl HydraulicDriveFmu {
    /// The simulator, once initialized.
    pub fn simulator(&self) -> Option<&DriveSimulator> {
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

fn pair(values: &Values, vrs: [u32; 2]) -> [Poly; 2] {
    [poly(values, vrs[0]), poly(values, vrs[1])]
}

fn write_outputs(values: &mut Values, sim: &DriveSimulator, q: &[f64; 2]) {
    let tau = sim.torque(q);
    for (i, tau) in tau.into_iter().enumerate() {
        values.set_real(vr::TAU[i], tau);
        values.set_real(vr::P_LOAD[i], sim.x[drive_state::P_LOAD + i]);
        values.set_real(vr::SPOOL_X[i], sim.x[drive_state::SPOOL_X + i]);
    }
}

fn input_q(values: &Values) -> [f64; 2] {
    [values.real(vr::Q[0]), values.real(vr::Q[1])]
}

const NAMES: [&str; 6] = [
    "valve[1].u",
    "valve[2].u",
    "joint[1].q",
    "joint[2].q",
    "joint[1].dq",
    "joint[2].dq",
];

impl CoSimModel for HydraulicDriveFmu {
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
        let x0 = static_equilibrium(&params, q0).map_err(|(joint, p)| {
            ModelError::error(format!(
                "no static equilibrium at q0 = ({:.4}°, {:.4}°): holding pressure {p:.4e} Pa of joint {} \
                 exceeds the supply",
                q0[0].to_degrees(),
                q0[1].to_degrees(),
                joint + 1
            ))
        })?;
        if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::error(format!(
                "the static equilibrium at q0 has a non-finite state component {i}; check the parameters"
            )));
        }
        let rtol = robot_fmi::solver::relative_tolerance(ctx, values.real(vr::RTOL));
        let sim = DriveSimulator::new(params, rtol, ctx.start_time, x0);
        write_outputs(values, &sim, &input_q(values));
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
        let inputs = DriveInputs {
            u: pair(values, vr::U),
            q: pair(values, vr::Q),
            dq: pair(values, vr::DQ),
        };
        let all = [inputs.u, inputs.q, inputs.dq];
        for (k, p) in all.iter().flatten().enumerate() {
            if p.iter().any(|c| !c.is_finite()) {
                return Err(ModelError::error(format!(
                    "input {} at t = {t} s is not finite",
                    NAMES[k]
                )));
            }
        }
        sim.t = t;
        sim.step(h, &inputs).map_err(|e| {
            ModelError::error(format!(
                "drive integration over [{}, {}] s stopped at t = {} s: {e}",
                ode::Short(t),
                ode::Short(t + h),
                ode::Short(sim.t)
            ))
        })?;
        if let Some(i) = sim.x.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::error(format!(
                "drive state component {i} became {} at t = {} s",
                sim.x[i], sim.t
            )));
        }
        // The torque at the step's end, at the joint angles the inputs' polynomials reach there.
        let q_end = [eval(&inputs.q[0], h), eval(&inputs.q[1], h)];
        write_outputs(values, sim, &q_end);
        Ok(())
    }

    fn update_outputs(&mut self, values: &mut Values) -> Result<(), ModelError> {
        if let Some(sim) = &self.sim {
            let tau = sim.torque(&input_q(values));
            values.set_real(vr::TAU[0], tau[0]);
            values.set_real(vr::TAU[1], tau[1]);
        }
        Ok(())
    }

    fn save_state(&self, w: &mut StateWriter) {
        let run = self.sim.as_ref().map(DriveSimulator::run_state);
        robot_fmi::run_state::write(w, run.as_ref());
    }

    fn load_state(&mut self, r: &mut StateReader<'_>) -> Result<(), StateError> {
        self.sim = robot_fmi::run_state::read::<N_DRIVE>(r)?
            .as_ref()
            .map(DriveSimulator::from_run_state);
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
