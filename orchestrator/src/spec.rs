//! A system as read from a file (SSP) or written by hand, before anything is loaded: names only.
//!
//! This is the contract between the SSP reader (`ssp`) and the system builder (`system`). Names are
//! resolved to value references exactly once, when the builder turns a `SystemSpec` into a
//! runnable system.

use std::path::PathBuf;

pub use crate::remote::Placement;

/// Where a construct came from, for error messages: the file and the 1-based line.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Origin {
    /// The file (the .ssd, the .ssv, or the .ssp archive plus the entry name).
    pub file: String,
    /// 1-based line in that file, 0 if unknown.
    pub line: usize,
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.line > 0 {
            write!(f, "{}:{}", self.file, self.line)
        } else {
            f.write_str(&self.file)
        }
    }
}

/// A parameter or start value given by the system description.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `ssv:Real`.
    Real(f64),
    /// `ssv:Integer` (also used for enumerations).
    Integer(i32),
    /// `ssv:Boolean`.
    Boolean(bool),
    /// `ssv:String`.
    String(String),
}

/// A start value of one variable of a component.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterSpec {
    /// The variable's name in its FMU.
    pub variable: String,
    /// The value.
    pub value: Value,
    /// The unit a Real value is given in (SSP: the `unit` attribute of `ssv:Real`, with its
    /// definition from the parameter set's or the system's `Units` if it has one); `None`: the
    /// variable's own unit. The builder converts the value to the variable's unit, or refuses
    /// it when it cannot.
    pub unit: Option<model_description::Unit>,
    /// Where it was given.
    pub origin: Origin,
}

impl ParameterSpec {
    /// A value in the variable's own unit.
    pub fn new(variable: impl Into<String>, value: Value, origin: Origin) -> Self {
        Self {
            variable: variable.into(),
            value,
            unit: None,
            origin,
        }
    }
}

/// One FMU instance of the system.
#[derive(Debug, Clone, PartialEq)]
pub struct ComponentSpec {
    /// Instance name, unique in the system.
    pub name: String,
    /// The .fmu file (absolute, or relative to the current directory).
    pub source: PathBuf,
    /// How messages name the FMU when `source` is not a name the user knows:
    /// `archive.ssp!/resources/X.fmu` for one unpacked from an `.ssp` into a temporary directory
    /// (which is gone when the message is read). `None`: `source` itself.
    pub shown_as: Option<String>,
    /// Start values to apply before initialization, in order (a later value of the same
    /// variable wins).
    pub parameters: Vec<ParameterSpec>,
    /// Communication step of this component as a multiple of the system's base step (>= 1).
    pub decimation: u32,
    /// Where the component was declared.
    pub origin: Origin,
    /// Where it runs (SSP annotation `org.hydroarm.placement`; the CLI's `--isolate` and
    /// `--remote` override it).
    pub placement: Placement,
}

/// One connection from an output to an input.
#[derive(Debug, Clone, PartialEq)]
pub struct ConnectionSpec {
    /// (component, variable) of the source; the variable must be an output.
    pub from: (String, String),
    /// (component, variable) of the destination; the variable must be an input.
    pub to: (String, String),
    /// Where the connection was declared.
    pub origin: Origin,
}

/// Timing of the run, as far as the description gives it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ExperimentSpec {
    /// Start time.
    pub start_time: Option<f64>,
    /// Stop time.
    pub stop_time: Option<f64>,
    /// Base communication step (from the OSP or OpenModelica annotation, or given by the user).
    pub step_size: Option<f64>,
    /// The master algorithm the system asks for (SSP: the `org.hydroarm.master` annotation of
    /// the System, see the orchestrator README); a run uses it unless told otherwise.
    pub algorithm: Option<crate::Algorithm>,
}

/// A whole system, by name.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SystemSpec {
    /// System name.
    pub name: String,
    /// Components in declaration order.
    pub components: Vec<ComponentSpec>,
    /// Connections in declaration order.
    pub connections: Vec<ConnectionSpec>,
    /// Default experiment.
    pub experiment: ExperimentSpec,
    /// The coupling loop the system asks for (SSP: attributes and `Bond` children of the
    /// `org.hydroarm.master` annotation's Master element); a run uses it unless told otherwise.
    pub coupling: Option<crate::CouplingOptions>,
}

impl SystemSpec {
    /// Runs the system on a base step of `step` seconds instead of its own: every decimated
    /// component keeps its sampling period (its decimation times the system's base step, as an
    /// `osp:StepSizeHint` gave it), so its decimation becomes that period over `step`, which
    /// must be a whole number. Without this a decimation read for a 0.1 ms base step would make
    /// a 2 ms controller sample every 20 ms on a 1 ms step. The experiment's step becomes `step`.
    pub fn rebase_step(&mut self, step: f64) -> Result<(), String> {
        let Some(base) = self.experiment.step_size else {
            self.experiment.step_size = Some(step);
            return Ok(());
        };
        if base == step || !(step.is_finite() && step > 0.0) {
            // Equal: nothing to do; not a step: the run's own check reports it.
            return Ok(());
        }
        for component in &mut self.components {
            if component.decimation <= 1 {
                continue;
            }
            let period = f64::from(component.decimation) * base;
            let Some(decimation) = decimation_of(period, step) else {
                return Err(format!(
                    "component `{}` samples every {period} s (decimation {} of the system's base \
                     step {base} s), which is not a whole multiple of the step {step} s",
                    component.name, component.decimation
                ));
            };
            component.decimation = decimation;
        }
        self.experiment.step_size = Some(step);
        Ok(())
    }
}

/// `period` as a whole number of base steps of `step` s (within 1e-9 relative, at least 1 and
/// at most `u32::MAX`): the decimation of a component sampled every `period` s; `None` if it
/// is not one. Used for `osp:StepSizeHint` and by [`SystemSpec::rebase_step`].
pub(crate) fn decimation_of(period: f64, step: f64) -> Option<u32> {
    let ratio = period / step;
    let whole = ratio.round();
    let fits = ratio.is_finite()
        && whole >= 1.0
        && whole <= f64::from(u32::MAX)
        && (ratio - whole).abs() <= 1e-9 * whole;
    // In range: checked just above.
    fits.then_some(whole as u32)
}

/// The instance name of an FMU run on its own: the file stem, with characters other than
/// letters, digits, `_` and `-` as `_` (`model` if nothing is left).
pub fn instance_name(path: &std::path::Path) -> String {
    let cleaned: String = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if cleaned.is_empty() {
        "model".to_owned()
    } else {
        cleaned
    }
}

#[cfg(test)]
mod tests {
    use super::{ComponentSpec, ExperimentSpec, SystemSpec};

    fn system(base: f64, decimations: &[u32]) -> SystemSpec {
        SystemSpec {
            components: decimations
                .iter()
                .enumerate()
                .map(|(i, &decimation)| ComponentSpec {
                    name: format!("c{i}"),
                    source: "c.fmu".into(),
                    shown_as: None,
                    parameters: Vec::new(),
                    decimation,
                    origin: Default::default(),
                    placement: Default::default(),
                })
                .collect(),
            experiment: ExperimentSpec {
                step_size: Some(base),
                ..ExperimentSpec::default()
            },
            ..SystemSpec::default()
        }
    }

    /// A controller sampled every 2 ms on a 0.1 ms base step keeps its 2 ms on another step.
    #[test]
    fn a_new_base_step_keeps_every_sampling_period() {
        let mut spec = system(1e-4, &[1, 20]);
        spec.rebase_step(1e-3).expect("rebase");
        let decimations: Vec<u32> = spec.components.iter().map(|c| c.decimation).collect();
        assert_eq!(decimations, [1, 2]);
        assert_eq!(spec.experiment.step_size, Some(1e-3));
        let error = system(1e-4, &[1, 20])
            .rebase_step(8e-4)
            .expect_err("2 ms is not a multiple of 0.8 ms");
        assert!(error.contains("`c1` samples every 0.002 s"), "{error}");
        // A step longer than the period: no whole decimation either.
        assert!(system(1e-4, &[20]).rebase_step(4e-3).is_err());
    }
}
