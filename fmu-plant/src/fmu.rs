//! The plant as an FMI 2.0 Co-Simulation FMU, model identifier `HydraulicRobot`.
//!
//! The interface is the const table [`VARIABLES`]: time, the two valve voltages, fourteen measured quantities,
//! the robot's parameter block (shared with the controller FMU through `robot-fmi`), and the plant's own
//! parameters (payload, initial pose, integrator). [`HydraulicRobotFmu`] implements the export layer's
//! [`CoSimModel`] over a [`PlantSimulator`]: `initialize` builds the robot and its static equilibrium from the
//! parameters once, and each `do_step` holds the inputs over the communication step (zero-order hold).

use fmi2_export::table::{EnumItem, UNNUMBERED, decode_item, item_names, numbered};
use fmi2_export::{
    CoSimModel, Context, Dependencies, EnumTypeDecl, Experiment, ModelError, ModelInfo, StateError,
    StateReader, StateWriter, Values, Variable, concat,
};
use ode::{Solver, Stats};
use robot_fmi::N_PARAMS;

use crate::robot::{HydraulicRobot, N_INPUTS, N_STATES, PlantOutputs};
use crate::simulator::{PlantSimulator, SolverChoice};

/// Value references, taken by name from the numbered table [`VARIABLES`]: none is written as a number, and a
/// misspelt name or a wrong base type stops the build.
pub mod vr {
    use super::VARIABLES as T;
    use fmi2_export::BaseType::{Integer, Real};
    use fmi2_export::table::{value_reference as one, value_references as all};

    /// `time`.
    pub const TIME: u32 = one(&T, Real, "time");
    /// `valve[i].u`.
    pub const U: [u32; 2] = all(&T, Real, super::INPUT_NAMES);
    /// `joint[i].q`.
    pub const Q: [u32; 2] = all(&T, Real, ["joint[1].q", "joint[2].q"]);
    /// `joint[i].dq`.
    pub const DQ: [u32; 2] = all(&T, Real, ["joint[1].dq", "joint[2].dq"]);
    /// `cylinder[i].p`.
    pub const P_LOAD: [u32; 2] = all(&T, Real, ["cylinder[1].p", "cylinder[2].p"]);
    /// `cylinder[i].x`.
    pub const PISTON_X: [u32; 2] = all(&T, Real, ["cylinder[1].x", "cylinder[2].x"]);
    /// `cylinder[i].v`.
    pub const PISTON_V: [u32; 2] = all(&T, Real, ["cylinder[1].v", "cylinder[2].v"]);
    /// `valve[i].xv`.
    pub const SPOOL_X: [u32; 2] = all(&T, Real, ["valve[1].xv", "valve[2].xv"]);
    /// `cylinder[i].Q`.
    pub const FLOW: [u32; 2] = all(&T, Real, ["cylinder[1].Q", "cylinder[2].Q"]);
    /// First variable of the robot parameter block (`robot_fmi::parameters`), checked to be followed by the rest.
    pub const ROBOT: u32 = robot_fmi::first_vr(&T);
    /// `payload.m`.
    pub const PAYLOAD: u32 = one(&T, Real, "payload.m");
    /// `q0[i]`.
    pub const Q0: [u32; 2] = all(&T, Real, ["q0[1]", "q0[2]"]);
    /// `solver.rtol`.
    pub const RTOL: u32 = one(&T, Real, "solver.rtol");
    /// `solver.h_max`.
    pub const H_MAX: u32 = one(&T, Real, "solver.h_max");
    /// `payload.pickup.m`.
    pub const PICKUP_M: u32 = one(&T, Real, "payload.pickup.m");
    /// `payload.pickup.t`.
    pub const PICKUP_T: u32 = one(&T, Real, "payload.pickup.t");
    /// `solver` (Integer, enumeration `Integrator`).
    pub const SOLVER: u32 = one(&T, Integer, "solver");
}

/// The integration method the `solver` parameter selects.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// Dormand–Prince 5(4), error-controlled.
    Dopri5,
    /// Fixed-step RK4.
    Rk4,
}

impl Integrator {
    /// The name of the `solver` item that selects this method.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Dopri5 => "dopri5",
            Integrator::Rk4 => "rk4",
        }
    }
}

/// Items of the `Integrator` enumeration, each with the method it selects.
pub const SOLVER_ITEMS: [EnumItem<Integrator>; 2] = [
    (
        "dopri5",
        "Dormand-Prince 5(4), error-controlled at the host's tolerance or solver.rtol",
        Integrator::Dopri5,
    ),
    (
        "rk4",
        "Classic fixed-step Runge-Kutta 4 with sub-steps of at most solver.h_max",
        Integrator::Rk4,
    ),
];

/// Item values of the `solver` enumeration.
pub mod solver_item {
    use fmi2_export::table::item_value;

    /// Dormand–Prince 5(4).
    pub const DOPRI5: i32 = item_value(&super::SOLVER_ITEMS, "dopri5");
    /// Fixed-step RK4.
    pub const RK4: i32 = item_value(&super::SOLVER_ITEMS, "rk4");
}

const INPUT_NAMES: [&str; N_INPUTS] = ["valve[1].u", "valve[2].u"];

const fn output(name: &'static str, unit: &'static str, description: &'static str) -> Variable {
    Variable::real_output(name, UNNUMBERED)
        .unit(unit)
        .describe(description)
        .depends(Dependencies::None)
        .initially_depends(Dependencies::On(&AT_REST))
}

/// What the outputs are computed from at the exit of initialization mode: the static equilibrium at `q0` of the
/// robot carrying `payload.m` (not the inputs, which act from the first step on).
const AT_REST: [&str; N_PARAMS + 3] =
    concat(&[&robot_fmi::NAMES, &["payload.m", "q0[1]", "q0[2]"]]);

const SIGNALS: [Variable; 17] = [
    Variable::time(UNNUMBERED),
    // No min/max on the inputs: a command beyond ±u_max saturates inside the model, as the amplifier does, instead
    // of being rejected by the layer.
    Variable::real_input(INPUT_NAMES[0], UNNUMBERED, 0.0)
        .unit("V")
        .describe("Servovalve 1 command voltage, saturated to ±valve.u_max inside the model"),
    Variable::real_input(INPUT_NAMES[1], UNNUMBERED, 0.0)
        .unit("V")
        .describe("Servovalve 2 command voltage, saturated to ±valve.u_max inside the model"),
    output("joint[1].q", "rad", "Angle of link 1 from the horizontal").display("deg"),
    output("joint[2].q", "rad", "Angle of link 2 relative to link 1").display("deg"),
    output("joint[1].dq", "rad/s", "Angular velocity of joint 1").display("deg/s"),
    output("joint[2].dq", "rad/s", "Angular velocity of joint 2").display("deg/s"),
    output(
        "cylinder[1].p",
        "Pa",
        "Load pressure of cylinder 1, positive toward extension",
    )
    .display("bar"),
    output(
        "cylinder[2].p",
        "Pa",
        "Load pressure of cylinder 2, positive toward extension",
    )
    .display("bar"),
    output("cylinder[1].x", "m", "Piston 1 position from mid-stroke").display("mm"),
    output("cylinder[2].x", "m", "Piston 2 position from mid-stroke").display("mm"),
    output("cylinder[1].v", "m/s", "Piston 1 velocity"),
    output("cylinder[2].v", "m/s", "Piston 2 velocity"),
    output("valve[1].xv", "m", "Spool displacement of servovalve 1").display("mm"),
    output("valve[2].xv", "m", "Spool displacement of servovalve 2").display("mm"),
    output("cylinder[1].Q", "m3/s", "Valve load flow into cylinder 1").display("L/min"),
    output("cylinder[2].Q", "m3/s", "Valve load flow into cylinder 2").display("L/min"),
];

const PLANT_PARAMETERS: [Variable; 8] = [
    Variable::real_parameter("payload.m", UNNUMBERED, 0.0)
        .unit("kg")
        .min(0.0)
        .describe("Point mass carried at the tip of link 2"),
    Variable::real_parameter("q0[1]", UNNUMBERED, (-15.0f64).to_radians())
        .unit("rad")
        .display("deg")
        .describe("Initial angle of joint 1; the arm starts at rest in static equilibrium"),
    Variable::real_parameter("q0[2]", UNNUMBERED, 70.0f64.to_radians())
        .unit("rad")
        .display("deg")
        .describe("Initial angle of joint 2; the arm starts at rest in static equilibrium"),
    Variable::enum_parameter("solver", UNNUMBERED, "Integrator", solver_item::DOPRI5)
        .describe("Integrator of the plant between communication points"),
    Variable::real_parameter("solver.rtol", UNNUMBERED, 1e-9)
        .range(robot_fmi::solver::RTOL_MIN, robot_fmi::solver::RTOL_MAX)
        .describe("Relative tolerance of dopri5 when the host sets no tolerance (the host's tolerance wins)"),
    Variable::real_parameter("solver.h_max", UNNUMBERED, 1e-4)
        .unit("s")
        .range(1e-8, 1.0)
        .describe("Largest sub-step of rk4"),
    Variable::real_parameter("payload.pickup.m", UNNUMBERED, 0.0)
        .unit("kg")
        .min(0.0)
        .describe(
            "Mass added to the tip payload during the run (picked up); 0 = none. The state is kept, so the arm \
             sags until the controller recovers",
        ),
    Variable::real_parameter("payload.pickup.t", UNNUMBERED, 0.0)
        .unit("s")
        .describe(
            "Pick-up time: the tip mass becomes payload.m + payload.pickup.m from the first communication step \
             that starts at or after it",
        ),
];

/// Number of variables of the FMU.
pub const N_VARIABLES: usize = SIGNALS.len() + N_PARAMS + PLANT_PARAMETERS.len();

/// The interface, in ScalarVariable order, numbered: value references are positions, and [`vr`] reads them back
/// by name.
pub const VARIABLES: [Variable; N_VARIABLES] = numbered(concat(&[
    &SIGNALS,
    &robot_fmi::parameters(),
    &PLANT_PARAMETERS,
]));

/// The static description of the FMU.
pub const INFO: ModelInfo = ModelInfo {
    model_name: "HydraulicRobot",
    model_identifier: "HydraulicRobot",
    description: "Two-link hydraulic manipulator in a vertical plane: rigid arm with piston masses, valve-controlled \
                  symmetric cylinders with oil compliance and leakage, second-order servovalves (10 states). Inputs \
                  are held constant over each communication step.",
    author: "hydroarm",
    version: env!("CARGO_PKG_VERSION"),
    default_experiment: Experiment {
        start_time: 0.0,
        stop_time: 2.6,
        step_size: 0.002,
        tolerance: None,
    },
    units: robot_fmi::UNITS,
    enum_types: &[EnumTypeDecl {
        name: "Integrator",
        description: "Integration method of the plant",
        items: &item_names(&SOLVER_ITEMS),
    }],
    variables: &VARIABLES,
    max_input_derivative_order: 0,
};

/// The plant FMU: nothing before initialization, then the running simulator and the integrator it was built with.
#[derive(Debug, Clone, Default)]
pub struct HydraulicRobotFmu {
    running: Option<Running>,
}

#[derive(Debug, Clone)]
struct Running {
    sim: PlantSimulator,
    solver: SolverChoice,
    /// A payload still to be picked up; `None` once picked up or if there is none.
    pickup: Option<Pickup>,
}

/// A pending change of the tip mass during the run.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pickup {
    /// The first communication step starting at or after this time switches (s).
    t: f64,
    /// The robot parameters from then on (tip mass `payload.m + payload.pickup.m`).
    params: robot_model::RobotParams,
}

impl Pickup {
    /// Whether a step starting at `t` is due to switch; the layer's clock is `start + n h`, so a pick-up time
    /// given as such a point may come out a rounding error early or late: the tolerance is relative, as for the
    /// controller's sample instants.
    fn due(&self, t: f64) -> bool {
        t >= self.t - 1e-9 * self.t.abs().max(1.0)
    }
}

impl HydraulicRobotFmu {
    /// The simulator, once initialized (for tests and inspection).
    pub fn simulator(&self) -> Option<&PlantSimulator> {
        self.running.as_ref().map(|r| &r.sim)
    }

    /// The integrator in use, once initialized.
    pub fn solver(&self) -> Option<SolverChoice> {
        self.running.as_ref().map(|r| r.solver)
    }
}

/// The integrator the parameters and the host's tolerance ask for.
fn solver_choice(values: &Values, tolerance: f64) -> Result<SolverChoice, ModelError> {
    let item = values.integer(vr::SOLVER);
    match decode_item(&SOLVER_ITEMS, item) {
        Some(Integrator::Dopri5) => Ok(SolverChoice::Dopri5 { rtol: tolerance }),
        Some(Integrator::Rk4) => Ok(SolverChoice::Rk4 {
            h_max: values.real(vr::H_MAX),
        }),
        None => Err(ModelError::error(format!(
            "solver = {item} is not an item of Integrator"
        ))),
    }
}

fn write_outputs(values: &mut Values, y: &PlantOutputs) {
    for i in 0..2 {
        values.set_real(vr::Q[i], y.q[i]);
        values.set_real(vr::DQ[i], y.dq[i]);
        values.set_real(vr::P_LOAD[i], y.p_load[i]);
        values.set_real(vr::PISTON_X[i], y.piston_x[i]);
        values.set_real(vr::PISTON_V[i], y.piston_v[i]);
        values.set_real(vr::SPOOL_X[i], y.spool_x[i]);
        values.set_real(vr::FLOW[i], y.flow[i]);
    }
}

/// The state component that is not finite, if any.
fn non_finite(x: &[f64; N_STATES]) -> Option<usize> {
    x.iter().position(|v| !v.is_finite())
}

const SOLVER_TAG_DOPRI5: u8 = 1;
const SOLVER_TAG_RK4: u8 = 2;

impl CoSimModel for HydraulicRobotFmu {
    const INFO: ModelInfo = INFO;

    fn new() -> Self {
        Self::default()
    }

    fn initialize(&mut self, values: &mut Values, ctx: &Context<'_>) -> Result<(), ModelError> {
        self.running = None;
        robot_fmi::validate(values, vr::ROBOT).map_err(|e| ModelError::error(e.to_string()))?;
        let base = robot_fmi::robot_params(values, vr::ROBOT);
        let mut params = base;
        params.arm = base.arm.with_payload(values.real(vr::PAYLOAD));
        let robot = HydraulicRobot::new(params);
        let pickup_m = values.real(vr::PICKUP_M);
        let pickup = (pickup_m != 0.0).then(|| {
            let mut params = base;
            params.arm = base.arm.with_payload(values.real(vr::PAYLOAD) + pickup_m);
            Pickup {
                t: values.real(vr::PICKUP_T),
                params,
            }
        });
        if let Some(p) = &pickup
            && !p.t.is_finite()
        {
            return Err(ModelError::error(format!(
                "invalid parameter payload.pickup.t = {}: must be finite",
                p.t
            )));
        }
        let q0 = [values.real(vr::Q0[0]), values.real(vr::Q0[1])];
        let x0 = robot.static_equilibrium(q0).map_err(|e| {
            ModelError::error(format!(
                "cannot start at q0 = ({:.4}°, {:.4}°): {e}",
                q0[0].to_degrees(),
                q0[1].to_degrees()
            ))
        })?;
        if let Some(i) = non_finite(&x0) {
            return Err(ModelError::error(format!(
                "the static equilibrium at q0 has a non-finite state component {i} ({}); check the parameters",
                x0[i]
            )));
        }
        let rtol = robot_fmi::solver::relative_tolerance(ctx, values.real(vr::RTOL));
        let solver = solver_choice(values, rtol)?;
        let sim = PlantSimulator::new(robot, solver, ctx.start_time, x0);
        write_outputs(values, &sim.outputs());
        self.running = Some(Running {
            sim,
            solver,
            pickup,
        });
        Ok(())
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        t: f64,
        h: f64,
        _ctx: &Context<'_>,
    ) -> Result<(), ModelError> {
        let Some(run) = self.running.as_mut() else {
            return Err(ModelError::error("DoStep before initialization"));
        };
        let u = [values.real(vr::U[0]), values.real(vr::U[1])];
        // The layer already rejects non-finite sets; this guards against a store restored from elsewhere.
        if let Some(i) = u.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::error(format!(
                "input {} = {} at t = {} s is not finite",
                INPUT_NAMES[i],
                u[i],
                ode::Short(t)
            )));
        }
        // One comparison per step while nothing is pending (the common case).
        if let Some(pickup) = run.pickup
            && pickup.due(t)
        {
            // Mass changes, state does not: the arm now carries more than the pressures hold.
            run.sim.robot = HydraulicRobot::new(pickup.params);
            run.pickup = None;
        }
        let sim = &mut run.sim;
        sim.u = u;
        // The layer's clock is drift-free (start + n h); follow it rather than accumulate t += h
        // here.
        sim.t = t;
        sim.step(h).map_err(|e| {
            ModelError::error(format!(
                "plant integration over [{}, {}] s stopped at t = {} s: {e}",
                ode::Short(t),
                ode::Short(t + h),
                ode::Short(sim.t)
            ))
        })?;
        if let Some(i) = non_finite(&sim.x) {
            return Err(ModelError::error(format!(
                "plant state component {i} became {} at t = {} s",
                sim.x[i],
                ode::Short(sim.t)
            )));
        }
        write_outputs(values, &sim.outputs());
        Ok(())
    }

    fn save_state(&self, w: &mut StateWriter) {
        let Some(run) = &self.running else {
            w.bool(false);
            return;
        };
        w.bool(true);
        match run.solver {
            SolverChoice::Dopri5 { rtol } => {
                w.u8(SOLVER_TAG_DOPRI5);
                w.f64(rtol);
            }
            SolverChoice::Rk4 { h_max } => {
                w.u8(SOLVER_TAG_RK4);
                w.f64(h_max);
            }
        }
        let sim = &run.sim;
        // The parameters as the simulator uses them (payload merged), so no store is needed to rebuild it.
        w.f64s(&robot_fmi::to_array(&sim.robot.params));
        w.f64s(&sim.x);
        w.f64(sim.t);
        w.f64s(&sim.u);
        w.f64s(&sim.solver_state());
        w.u64(sim.stats.steps);
        w.u64(sim.stats.rejected);
        w.u64(sim.stats.rhs_evals);
        match &run.pickup {
            None => w.bool(false),
            Some(p) => {
                w.bool(true);
                w.f64(p.t);
                w.f64s(&robot_fmi::to_array(&p.params));
            }
        }
    }

    fn load_state(&mut self, r: &mut StateReader<'_>) -> Result<(), StateError> {
        if !r.bool()? {
            self.running = None;
            return Ok(());
        }
        let solver = match (r.u8()?, r.f64()?) {
            (SOLVER_TAG_DOPRI5, rtol) => SolverChoice::Dopri5 { rtol },
            (SOLVER_TAG_RK4, h_max) => SolverChoice::Rk4 { h_max },
            (tag, _) => return Err(StateError(format!("unknown integrator tag {tag}"))),
        };
        let mut params = [0.0; N_PARAMS];
        r.f64s_into(&mut params)?;
        let mut x = [0.0; N_STATES];
        r.f64s_into(&mut x)?;
        let t = r.f64()?;
        let mut u = [0.0; N_INPUTS];
        r.f64s_into(&mut u)?;
        let mut solver_state = [0.0; Solver::<N_STATES>::STATE_LEN];
        r.f64s_into(&mut solver_state)?;
        let stats = Stats {
            steps: r.u64()?,
            rejected: r.u64()?,
            rhs_evals: r.u64()?,
        };
        let pickup = if r.bool()? {
            let t = r.f64()?;
            let mut params = [0.0; N_PARAMS];
            r.f64s_into(&mut params)?;
            Some(Pickup {
                t,
                params: robot_fmi::from_array(&params),
            })
        } else {
            None
        };
        let robot = HydraulicRobot::new(robot_fmi::from_array(&params));
        let mut sim = PlantSimulator::new(robot, solver, t, x);
        sim.u = u;
        sim.set_solver_state(solver_state);
        sim.stats = stats;
        self.running = Some(Running {
            sim,
            solver,
            pickup,
        });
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
        assert_eq!(VARIABLES[vr::PAYLOAD as usize].name, "payload.m");
        assert_eq!(VARIABLES[vr::H_MAX as usize + 1].name, "solver.h_max");
        assert_eq!(
            VARIABLES[vr::PICKUP_T as usize + 1].name,
            "payload.pickup.t"
        );
        assert_eq!(INFO.counts(), [N_VARIABLES - 1, 1, 0]);
    }
}
