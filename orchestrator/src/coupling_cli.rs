//! The `run` options of the coupling loop (input extrapolation, error-controlled step, algebraic
//! loops, power bonds) and its report.

use clap::ValueEnum;
use orchestrator::{
    Bond, CouplingOptions, CouplingReport, Extrapolation, IterationMethod, LoopSolver, StepControl,
};

use crate::cli_common::{Failure, bad_input};

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum ExtrapolationArg {
    Constant,
    Linear,
    Quadratic,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum IterateByArg {
    FixedPoint,
    Newton,
}

impl IterateByArg {
    fn method(self) -> IterationMethod {
        match self {
            Self::FixedPoint => IterationMethod::FixedPoint,
            Self::Newton => IterationMethod::Newton,
        }
    }
}

/// Any of these options runs the system with the coupling loop instead of the fixed-step tick
/// plan (docs/COSIM.md).
#[derive(clap::Args)]
pub(crate) struct CouplingArgs {
    /// Extrapolate the Real inputs of continuously stepping components from the last
    /// communication points: as value and derivatives (fmi2SetRealInputDerivatives) for FMUs
    /// that declare canInterpolateInputs, else as the polynomial's mean over the step. Outputs
    /// of decimated (sampled) components are always held.
    #[arg(long, value_enum, value_name = "ORDER")]
    extrapolate: Option<ExtrapolationArg>,
    /// Give every FMU the extrapolation's mean over the step, even those that can interpolate.
    #[arg(long)]
    no_input_derivatives: bool,
    /// Control the communication step: a step whose extrapolated outputs miss their actual
    /// values at its end by more than TOL * max(|y|, nominal) is rolled back and retried
    /// shorter; --step is then the shortest step and the grid of communication points.
    #[arg(long, value_name = "TOL")]
    step_tolerance: Option<f64>,
    /// The longest communication step of the step control [default: 100 base steps].
    #[arg(long, value_name = "SECONDS", requires = "step_tolerance")]
    max_step: Option<f64>,
    /// Without rollback: a step over the tolerance is kept, and only the next one is shorter.
    #[arg(long, requires = "step_tolerance")]
    no_rollback: bool,
    /// Iterate each communication step up to N times: roll back and step again with the inputs
    /// refitted through their sources' new values at the step's end, until those settle within
    /// the step tolerance (implicit coupling, stable past the explicit step limit; needs
    /// canGetAndSetFMUstate).
    #[arg(long, value_name = "N", default_value_t = 0)]
    iterate: u32,
    /// How --iterate moves the end values: to the outputs the last repetition gave
    /// (fixed-point, which converges only while the step is short against the stiffest coupled
    /// mode), or by Newton on the interface with a finite-difference Jacobian through rollback
    /// (newton: also converges past that, at one extra step of a value's readers per coupled
    /// value whenever the Jacobian is renewed; the scheme's own stability still bounds the
    /// step). Alone, it changes only that in the loop the system declares.
    #[arg(long, value_enum, value_name = "METHOD")]
    iterate_by: Option<IterateByArg>,
    /// Solve algebraic loops at every communication point (fixed-point iteration, then Newton
    /// with a finite-difference Jacobian) instead of running them one step lagged.
    #[arg(long)]
    solve_loops: bool,
    /// Convergence tolerance of --solve-loops (relative change of the loop's inputs).
    #[arg(
        long,
        value_name = "TOL",
        requires = "solve_loops",
        default_value_t = 1e-10
    )]
    loop_tolerance: f64,
    /// Run the fixed-step tick plan even if the system declares a coupling loop (its
    /// `org.hydroarm.master` Master element).
    #[arg(long, conflicts_with_all = ["extrapolate", "step_tolerance", "iterate", "iterate_by", "solve_loops", "bond"])]
    no_coupling: bool,
    /// Report the energy residual of a power bond: the effort output of one component and the
    /// flow output of the other, `--bond drive.joint[1].tau,arm.joint[1].dq` (repeatable).
    #[arg(long, value_name = "EFFORT,FLOW")]
    bond: Vec<String>,
}

impl CouplingArgs {
    /// The coupling options of the run: the command line's, which replace the `declared` ones
    /// (the system's) as a whole, if any of its options asks for the coupling loop; else the
    /// declared ones, with `--no-input-derivatives` and `--iterate-by` applied to them. `step` is
    /// the base step.
    pub(crate) fn options(
        &self,
        step: f64,
        declared: Option<CouplingOptions>,
    ) -> Result<Option<CouplingOptions>, Failure> {
        if self.no_coupling {
            return Ok(None);
        }
        if self.extrapolate.is_none()
            && self.step_tolerance.is_none()
            && !self.solve_loops
            && self.iterate == 0
            && self.bond.is_empty()
        {
            if !self.no_input_derivatives && self.iterate_by.is_none() {
                return Ok(declared);
            }
            // Modifiers of the declared loop; alone on a system without one they would mean
            // nothing, so they are refused rather than ignored.
            let modifier = if self.no_input_derivatives {
                "--no-input-derivatives changes how the coupling loop extrapolates"
            } else {
                "--iterate-by changes how the coupling loop iterates its steps"
            };
            return match declared {
                Some(declared) => Ok(Some(CouplingOptions {
                    input_derivatives: declared.input_derivatives && !self.no_input_derivatives,
                    iterate_by: self
                        .iterate_by
                        .map_or(declared.iterate_by, IterateByArg::method),
                    ..declared
                })),
                None => Err(bad_input(format!(
                    "{modifier}, and neither the system nor the command line (--extrapolate \
                     linear|quadratic, --step-tolerance, --iterate) asks for the loop"
                ))),
            };
        }
        let bonds = self
            .bond
            .iter()
            .map(|text| {
                let Some((effort, flow)) = text.split_once(',') else {
                    return Err(bad_input(format!(
                        "--bond `{text}`: expected EFFORT,FLOW (two instance.variable names)"
                    )));
                };
                Ok(Bond {
                    effort: effort.trim().to_owned(),
                    flow: flow.trim().to_owned(),
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let loops = if self.solve_loops {
            if !(self.loop_tolerance.is_finite() && self.loop_tolerance > 0.0) {
                return Err(bad_input(format!(
                    "--loop-tolerance {}: must be a positive number",
                    self.loop_tolerance
                )));
            }
            Some(LoopSolver {
                tolerance: self.loop_tolerance,
                ..LoopSolver::default()
            })
        } else {
            None
        };
        Ok(Some(CouplingOptions {
            extrapolation: match self.extrapolate {
                None | Some(ExtrapolationArg::Constant) => Extrapolation::Constant,
                Some(ExtrapolationArg::Linear) => Extrapolation::Linear,
                Some(ExtrapolationArg::Quadratic) => Extrapolation::Quadratic,
            },
            input_derivatives: !self.no_input_derivatives,
            step_control: self.step_tolerance.map(|tolerance| StepControl {
                tolerance,
                max_step: self.max_step.unwrap_or(100.0 * step),
                rollback: !self.no_rollback,
            }),
            loops,
            bonds,
            iterations: self.iterate,
            iterate_by: self
                .iterate_by
                .map_or(IterationMethod::FixedPoint, IterateByArg::method),
        }))
    }
}

/// The report's lines for standard error.
pub(crate) fn report_text(report: &CouplingReport) -> String {
    let mut text = format!(
        "coupling: {} steps ({} rolled back, {} kept over the tolerance at the shortest step), step {:.3e} to {:.3e} s, {} FMU calls",
        report.steps,
        report.rejected,
        report.forced,
        report.min_step,
        report.max_step,
        report.calls
    );
    if report.refused > 0 {
        text += &format!(
            "\n  refused by an FMU and retried shorter: {} steps",
            report.refused
        );
    }
    if report.iterations > 0 {
        text += &format!("\n  iterated steps: {} repetitions", report.iterations);
        if report.jacobians > 0 {
            text += &format!(", {} interface Jacobians", report.jacobians);
        }
    }
    if report.loop_evaluations > 0 {
        text += &format!(
            "\n  algebraic loops: {} evaluations, Newton at {} points",
            report.loop_evaluations, report.newton_solves
        );
    }
    for output in &report.outputs {
        text += &format!(
            "\n  {}: largest extrapolation mismatch {:.3e}",
            output.name, output.max_mismatch
        );
    }
    for bond in &report.bonds {
        text += &format!(
            "\n  bond {} x {}: energy residual {:.4e} J of {:.4e} J transferred",
            bond.bond.effort, bond.bond.flow, bond.residual, bond.transferred
        );
    }
    text
}

#[cfg(test)]
mod tests {
    use clap::Parser;
    use orchestrator::{CouplingOptions, Extrapolation, StepControl};

    use super::CouplingArgs;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        coupling: CouplingArgs,
    }

    fn options(
        args: &[&str],
        declared: Option<CouplingOptions>,
    ) -> Result<Option<CouplingOptions>, String> {
        let cli = Cli::try_parse_from(std::iter::once("run").chain(args.iter().copied()))
            .map_err(|e| e.to_string())?;
        cli.coupling
            .options(1e-3, declared)
            .map_err(|f| f.message.clone())
    }

    fn declared() -> CouplingOptions {
        CouplingOptions {
            extrapolation: Extrapolation::Quadratic,
            step_control: Some(StepControl {
                tolerance: 1e-4,
                max_step: 0.05,
                rollback: true,
            }),
            ..CouplingOptions::default()
        }
    }

    /// `--no-input-derivatives` alone modifies the declared loop (it was ignored), is refused
    /// without one, and the loop's own options replace the declared ones as a whole.
    #[test]
    fn the_command_line_modifies_or_replaces_the_declared_loop() {
        assert_eq!(options(&[], Some(declared())), Ok(Some(declared())));
        assert_eq!(options(&[], None), Ok(None));
        assert_eq!(
            options(&["--no-input-derivatives"], Some(declared())),
            Ok(Some(CouplingOptions {
                input_derivatives: false,
                ..declared()
            }))
        );
        let refused = options(&["--no-input-derivatives"], None).expect_err("refused");
        assert!(refused.contains("--no-input-derivatives"), "{refused}");
        let replaced = options(&["--extrapolate", "linear"], Some(declared()))
            .expect("options")
            .expect("loop");
        assert_eq!(replaced.extrapolation, Extrapolation::Linear);
        assert_eq!(replaced.step_control, None);
        assert_eq!(options(&["--no-coupling"], Some(declared())), Ok(None));
    }
}
