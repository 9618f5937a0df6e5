//! The coupling loop's options and its report (the public face of `coupling`).

/// How a continuous component's inputs follow their sources over a communication step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Extrapolation {
    /// Zero-order hold of the last communication point's value.
    #[default]
    Constant,
    /// The line through the last two communication points.
    Linear,
    /// The parabola through the last three communication points.
    Quadratic,
}

impl Extrapolation {
    /// Every extrapolation, lowest order first.
    pub const ALL: [Self; 3] = [Self::Constant, Self::Linear, Self::Quadratic];

    /// The polynomial's degree: 0, 1 or 2.
    pub fn order(self) -> usize {
        match self {
            Self::Constant => 0,
            Self::Linear => 1,
            Self::Quadratic => 2,
        }
    }

    /// `constant`, `linear` or `quadratic`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Constant => "constant",
            Self::Linear => "linear",
            Self::Quadratic => "quadratic",
        }
    }

    /// The extrapolation called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|e| e.name() == name)
    }
}

/// How an iterated communication step moves its inputs' end values between repetitions
/// ([`CouplingOptions::iterations`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IterationMethod {
    /// To the outputs the last repetition gave: converges only while the step is short against
    /// the stiffest coupled mode.
    #[default]
    FixedPoint,
    /// By Newton on the interface, `G(Y) - Y = 0`, with a finite-difference Jacobian through
    /// rollback (one extra step of a value's readers per coupled value, reused while it still
    /// makes the iteration contract): converges also where the fixed-point iteration diverges.
    /// It does not make the coupling stable at any step: the implicit scheme's own stability
    /// (that of the polynomials through past points and the step's end) still bounds it.
    Newton,
}

impl IterationMethod {
    /// Both, fixed point first.
    pub const ALL: [Self; 2] = [Self::FixedPoint, Self::Newton];

    /// `fixed-point` or `newton`.
    pub fn name(self) -> &'static str {
        match self {
            Self::FixedPoint => "fixed-point",
            Self::Newton => "newton",
        }
    }

    /// The method called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// The error-controlled communication step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepControl {
    /// The bound on each extrapolated output's mismatch at the end of a step, relative to
    /// `max(|y|, nominal)` (the variable's `nominal`, 1 if it has none).
    pub tolerance: f64,
    /// The largest communication step (s); the clock's base step is the smallest one and the
    /// grid every step is a multiple of.
    pub max_step: f64,
    /// Whether a step over the tolerance is rolled back and retried shorter (needs
    /// `canGetAndSetFMUstate` on every continuous component); without, the controller only
    /// shortens the next step.
    pub rollback: bool,
}

/// The solution of algebraic loops (cycles of connections and direct feedthrough).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopSolver {
    /// Converged when every loop input changes by at most `tolerance * max(1, |u|)`.
    pub tolerance: f64,
    /// Fixed-point iterations before Newton takes over (also when the residual grows).
    pub fixed_point_iterations: u32,
    /// Newton iterations (finite-difference Jacobian) before the loop is reported unsolved.
    pub newton_iterations: u32,
}

impl Default for LoopSolver {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            fixed_point_iterations: 20,
            newton_iterations: 20,
        }
    }
}

/// A power bond between two components: the effort output of one and the flow output of the
/// other (`drive.joint[1].tau` and `arm.joint[1].dq`), each connected to an input of the other.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Bond {
    /// `instance.variable` of the effort output (torque, force, pressure).
    pub effort: String,
    /// `instance.variable` of the flow output (angular velocity, velocity, volume flow).
    pub flow: String,
}

/// The options of the coupling loop; [`Simulation::set_coupling`](crate::Simulation::set_coupling)
/// installs them.
#[derive(Debug, Clone, PartialEq)]
pub struct CouplingOptions {
    /// Input extrapolation.
    pub extrapolation: Extrapolation,
    /// Hand the polynomial's derivatives to FMUs that declare `canInterpolateInputs` (else
    /// they get its mean over the step, as all other FMUs do).
    pub input_derivatives: bool,
    /// Error-controlled step; `None`: every step is the clock's base step.
    pub step_control: Option<StepControl>,
    /// Solve algebraic loops at every communication point; `None`: a loop runs lagged, as
    /// under Jacobi.
    pub loops: Option<LoopSolver>,
    /// Power bonds whose energy residual is reported.
    pub bonds: Vec<Bond>,
    /// Iterate each communication step up to this many times (0: never): roll every
    /// continuous component back and step again with each input's polynomial refitted through
    /// its source's new value at the step's end, until those values move by less than the
    /// step tolerance (1e-6 without step control), relative to `max(|y|, nominal)`: the
    /// implicit, waveform-relaxation coupling that stays stable past the explicit one's step
    /// limit. Needs `canGetAndSetFMUstate` on every continuous component.
    pub iterations: u32,
    /// How the repetitions of an iterated step move the end values.
    pub iterate_by: IterationMethod,
}

impl Default for CouplingOptions {
    fn default() -> Self {
        Self {
            extrapolation: Extrapolation::Constant,
            input_derivatives: true,
            step_control: None,
            loops: None,
            bonds: Vec::new(),
            iterations: 0,
            iterate_by: IterationMethod::FixedPoint,
        }
    }
}

/// What the coupling loop did and believed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CouplingReport {
    /// Accepted communication steps.
    pub steps: u64,
    /// Steps rolled back and retried.
    pub rejected: u64,
    /// Of the rolled-back steps, those an FMU refused (`fmi2DoStep` returned Discard or
    /// Error), retried shorter from the saved states.
    pub refused: u64,
    /// Steps accepted over the tolerance: already one base step long, or not rolled back
    /// (`rollback` off, or a continuous component without FMU states).
    pub forced: u64,
    /// Shortest and longest accepted step (s).
    pub min_step: f64,
    /// See `min_step`.
    pub max_step: f64,
    /// FMU calls the loop made (steps, gets, sets, state saves and restores).
    pub calls: u64,
    /// Evaluations of algebraic loops (fixed-point iterations and Newton's evaluations).
    pub loop_evaluations: u64,
    /// Communication points at which Newton took over from the fixed-point iteration.
    pub newton_solves: u64,
    /// Repetitions of communication steps by [`CouplingOptions::iterations`].
    pub iterations: u64,
    /// Interface Jacobians begun by [`IterationMethod::Newton`] (all but those a refused step
    /// cut short were completed).
    pub jacobians: u64,
    /// Per extrapolated output: the largest mismatch it had at the end of an accepted step
    /// (in the output's unit), the master's own estimate of the coupling error.
    pub outputs: Vec<OutputEstimate>,
    /// Per bond: the energy residual.
    pub bonds: Vec<BondReport>,
}

/// The master's error estimate for one extrapolated output.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputEstimate {
    /// `instance.variable`.
    pub name: String,
    /// The largest `|y(t + H) - p(t + H)|` over the accepted steps.
    pub max_mismatch: f64,
}

/// The energy residual of one power bond.
#[derive(Debug, Clone, PartialEq)]
pub struct BondReport {
    /// The bond as given.
    pub bond: Bond,
    /// `∫ (e_in f_out - e_out f_in) dt` (J): the energy the effort side's consumer received
    /// minus what the producer delivered, through the inputs each saw. Zero for an exact
    /// coupling; ECCO's indicator of the coupling error.
    pub residual: f64,
    /// `∫ |e f| dt` (J) of the actual outputs: the scale of the residual.
    pub transferred: f64,
}
