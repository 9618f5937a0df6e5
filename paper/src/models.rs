//! The two packaged FMUs, opened once and shared by every run, and what this program reads from
//! their model descriptions instead of hard-coding it: the scheme enumeration, the sample time, the
//! run length, the GMV weights, the piston area and the trajectory timing.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use model_description::{ModelDescription, SimpleTypeKind, VariableValue};
use orchestrator::Fmu;

use crate::error::PaperError;

/// File name of the plant FMU in the package directory.
pub const PLANT_FMU: &str = "HydraulicRobot.fmu";
/// File name of the controller FMU in the package directory.
pub const CONTROLLER_FMU: &str = "AdaptiveController.fmu";

/// One item of the controller's `scheme` enumeration.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Scheme {
    /// Item name, e.g. `modgeo_GMV`.
    pub name: String,
    /// Item value, set through `fmi2SetInteger`.
    pub value: i32,
    /// Item description.
    pub description: String,
}

/// Numbers of the scenario, all start values of the FMUs' parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    /// Controller sample time `Ts` [s]; also the communication step.
    pub ts: f64,
    /// Stop time of one run [s] (the controller's default experiment).
    pub stop_time: f64,
    /// GMV control weights `mu[1]`, `mu[2]` [mrad²/V²].
    pub mu: [f64; 2],
    /// Piston annulus area `cylinder.A` of the plant [m²].
    pub piston_area: f64,
    /// Leakage coefficient `cylinder.c_sl` of the plant [m³/(s·Pa)].
    pub leakage: f64,
    /// Initial rest `traj.t_rest` [s].
    pub t_rest: f64,
    /// Segment durations `traj.T[1]`, `traj.T[2]` [s].
    pub segment: [f64; 2],
    /// End of one cycle `traj.t_end` [s].
    pub t_end: f64,
    /// The controller's initial `theta0[i].b0` [mrad/V] (its sign is the known sign of b0).
    pub theta0_b0: [f64; 2],
    /// `b0_range.lower`, `b0_range.upper`: allowed |b0| as multiples of |theta0[i].b0|.
    pub b0_range: [f64; 2],
    /// `d_max`: margin of the noise model's stability projection.
    pub d_max: f64,
    /// `aff.gamma_min`, `aff.gamma_max`: clip of the learned factors.
    pub gamma_range: [f64; 2],
    /// Saturation voltage `valve.u_max` of the controller [V].
    pub u_max: f64,
}

impl Scenario {
    /// Start of the last half of the trajectory (segment 2).
    pub fn half_time(&self) -> f64 {
        self.t_rest + self.segment[0]
    }

    /// Period of the repeated trajectory (`traj.cycles`): max(t_end, t_rest + T1 + T2), as the
    /// controller defines it.
    pub fn period(&self) -> f64 {
        self.t_end
            .max(self.t_rest + self.segment[0] + self.segment[1])
    }
}

/// The opened FMUs and what was read from them.
#[derive(Debug, Clone)]
pub struct Models {
    /// The controller FMU.
    pub controller: Arc<Fmu>,
    /// The plant FMU.
    pub plant: Arc<Fmu>,
    /// The controller's `scheme` enumeration, in declaration order.
    pub schemes: Vec<Scheme>,
    /// The scenario's numbers.
    pub scenario: Scenario,
}

impl Models {
    /// Opens `dir/HydraulicRobot.fmu` and `dir/AdaptiveController.fmu` (as `cargo xtask fmu`
    /// writes them) and reads the scheme list and scenario numbers.
    pub fn open(dir: &Path) -> Result<Self, PaperError> {
        let controller = open_fmu(&dir.join(CONTROLLER_FMU))?;
        let plant = open_fmu(&dir.join(PLANT_FMU))?;
        let c = controller.description();
        let p = plant.description();
        let stop_time = c
            .default_experiment
            .and_then(|e| e.stop_time)
            .ok_or_else(|| interface(c, "no DefaultExperiment stopTime"))?;
        let scenario = Scenario {
            ts: real_start(c, "Ts")?,
            stop_time,
            mu: [real_start(c, "mu[1]")?, real_start(c, "mu[2]")?],
            piston_area: real_start(p, "cylinder.A")?,
            leakage: real_start(p, "cylinder.c_sl")?,
            t_rest: real_start(c, "traj.t_rest")?,
            segment: [real_start(c, "traj.T[1]")?, real_start(c, "traj.T[2]")?],
            t_end: real_start(c, "traj.t_end")?,
            theta0_b0: [
                real_start(c, "theta0[1].b0")?,
                real_start(c, "theta0[2].b0")?,
            ],
            b0_range: [
                real_start(c, "b0_range.lower")?,
                real_start(c, "b0_range.upper")?,
            ],
            d_max: real_start(c, "d_max")?,
            gamma_range: [
                real_start(c, "aff.gamma_min")?,
                real_start(c, "aff.gamma_max")?,
            ],
            u_max: real_start(c, "valve.u_max")?,
        };
        Ok(Self {
            schemes: enumeration_items(c, "scheme")?,
            controller,
            plant,
            scenario,
        })
    }

    /// The scheme called `name`.
    pub fn scheme(&self, name: &str) -> Result<&Scheme, PaperError> {
        self.schemes.iter().find(|s| s.name == name).ok_or_else(|| {
            interface(
                self.controller.description(),
                &format!("the scheme enumeration has no item `{name}`"),
            )
        })
    }
}

fn open_fmu(path: &Path) -> Result<Arc<Fmu>, PaperError> {
    if !path.is_file() {
        return Err(PaperError::MissingFmu {
            path: path.to_path_buf(),
        });
    }
    Fmu::open(path).map_err(|e| PaperError::orchestrator(format!("opening {}", path.display()), e))
}

fn interface(description: &ModelDescription, detail: &str) -> PaperError {
    PaperError::Interface {
        fmu: description.model_name.clone(),
        detail: detail.to_owned(),
    }
}

/// The start value of the Real variable `name`.
pub fn real_start(description: &ModelDescription, name: &str) -> Result<f64, PaperError> {
    match description.variable_by_name(name) {
        Some((_, variable)) => match &variable.value {
            VariableValue::Real {
                start: Some(start), ..
            } => Ok(*start),
            _ => Err(interface(
                description,
                &format!("`{name}` is not a Real with a start value"),
            )),
        },
        None => Err(interface(description, &format!("no variable `{name}`"))),
    }
}

/// The items of the enumeration type declared by the variable `name`.
pub fn enumeration_items(
    description: &ModelDescription,
    name: &str,
) -> Result<Vec<Scheme>, PaperError> {
    let declared = description
        .variable_by_name(name)
        .and_then(|(_, v)| match &v.value {
            VariableValue::Enumeration { declared_type, .. } => Some(declared_type.clone()),
            _ => None,
        })
        .ok_or_else(|| interface(description, &format!("no Enumeration variable `{name}`")))?;
    match description.simple_type(&declared).map(|t| &t.kind) {
        Some(SimpleTypeKind::Enumeration { items }) => Ok(items
            .iter()
            .map(|item| Scheme {
                name: item.name.clone(),
                value: item.value,
                description: item.description.clone().unwrap_or_default(),
            })
            .collect()),
        _ => Err(interface(
            description,
            &format!("no enumeration type `{declared}`"),
        )),
    }
}

/// `root/target/fmu`, where `cargo xtask fmu` packages the FMUs.
pub fn default_fmu_dir(root: &Path) -> PathBuf {
    root.join("target").join("fmu")
}
