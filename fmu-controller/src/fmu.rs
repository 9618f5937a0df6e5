//! The controller as an FMI 2.0 Co-Simulation FMU, `AdaptiveController` (the C symbols are emitted in the crate
//! root by `fmi2_export::export_fmu!`).
//!
//! # Interface
//!
//! - Inputs: the measured joint angles `joint[i].q` (rad), and an optional external reference `ref_in[i].q`,
//!   `ref_in[i].dq`, `ref_in[i].ddq`, read only when the Boolean parameter `reference.external` is true.
//! - Outputs (all `discrete`, they change only at communication points): the saturated valve commands
//!   `valve[i].u`, the reference in use `ref[i].q`, `ref[i].dq`, the tracking error `error[i] = q_d − q`, the
//!   feedforward `ff[i].u`, the applied feedback `fb[i].du = valve[i].u − ff[i].u`, the gravity factor `factor[i]`
//!   the estimates `est[i].a1 … est[i].d2`, the learned feedforward factors `aff[i].down`, `aff[i].up` and the
//!   Boolean flags `est[i].b0_on_bound`.
//! - Parameters: `scheme` (the eleven schemes of MODEL.md §9, then `aff_GMVfixed` and `aff_GMV`) sets the
//!   defaults of `feedforward`, `factor_rule`, `feedback` and `aff.enabled`, each of which can override it; the
//!   learned-factor settings `aff.*` ([`crate::adaptive_feedforward`]); the RGLS safeguards
//!   `rgls.constant_trace`, `rgls.hold_b`; the number of trajectory repetitions `traj.cycles`; the design numbers of MODEL.md §8 (`mu[i]`, `Kp[i]`,
//!   `theta0[i].*`, …, start values equal to [`crate::design::design`] at the default robot, trajectory and
//!   `Ts`, and *not* recomputed when those change); the trajectory `traj.*`; and the robot-fmi block of the
//!   controller's own copy of the robot model (used by the feedforward and for `u_max`).
//!
//! # Sampling
//!
//! The controller samples at `t_k = t_start + k·Ts`, where `t_start` is the experiment's start time; its
//! trajectory clock starts there too (`q_d` at `t_k` is the trajectory at `k·Ts`).
//!
//! - A DoStep that starts at a sample instant `t_k` (within 1e-9 relative) reads the inputs — the `q(t_k)` the
//!   master set at that communication point — computes sample `k` ([`AdaptiveController::sample`]) and writes
//!   the outputs. They become visible at the end of this DoStep, i.e. at the communication point `t_k + h`, and
//!   are held until the DoStep that starts at `t_{k+1}`. A DoStep that starts between samples only holds.
//! - The communication step may equal `Ts` or divide it. It may also be a whole multiple `m·Ts` from a sample
//!   instant: the DoStep then runs samples `k … k+m−1` with the inputs held at the values set at `t_k` (as a
//!   sampled controller exported from a block-diagram tool does), the outputs at its end are those of sample
//!   `k+m−1`, and the first such step logs one Warning-level message per instance. Any other step that would
//!   reach past the next sample instant is an error, because it would take a sample between communication points.
//! - No output depends directly on an input set at the same communication point (`dependencies=""`): outputs
//!   are computed inside DoStep from the inputs given before it. Hence:
//!   - a Jacobi master with `h = Ts` hands `u(k)` to the plant at `t_{k+1}`, one sample late; with `h = Ts/m`
//!     the delay is `Ts/m`;
//!   - a Gauss–Seidel master that steps the controller *before* the plant in each macro step applies `u(k)` on
//!     `[t_k, t_{k+1})`: exactly the zero-delay semantics of MODEL.md §5.
//! - `comp_delay = true` models a full-sample computation delay (MODEL.md §5): the command outputs of sample `k`
//!   (`valve`, `ff`, `fb`, `factor`) show the values computed at sample `k − 1` (idle values at `k = 0`); the
//!   reference, error and estimates are those of sample `k`.
//!
//! # Initialization
//!
//! At the exit of initialization mode no sample has been taken: `valve`, `ff`, `fb` and `error` are 0, `factor`
//! is 1, `ref` is the reference at `t_start` and `est` are the initial estimates `θ0`, `d0`. The plant starts at
//! its leakage-holding equilibrium, so 0 V for the first communication step only adds the small start-up
//! ripple of MODEL.md §3. A parameter combination that the controller cannot run with is an error at the exit
//! of initialization mode, naming the parameter.
//!
//! # State
//!
//! The FMU state holds the controller memory, the sample counter, the delayed command and the parameters the
//! controller was built from (the configuration is rebuilt from them on restore), all bit for bit. DoStep does
//! not allocate.

mod codec;
mod configure;
mod table;

pub use configure::{FmuOptions, configure};
pub use table::{INFO, defaults, vr};

use fmi2_export::Short;
use fmi2_export::fmi2_sys::fmi2Status;
use fmi2_export::instance::same_point;
use fmi2_export::logging::Category;
use fmi2_export::{
    CoSimModel, Context, ModelError, ModelInfo, StateError, StateReader, StateWriter, Values,
};

use crate::controller::{
    AdaptiveController, ControllerConfig, ControllerInputs, ControllerOutputs, ControllerState,
};
use crate::scheme::Scheme;
use crate::trajectory::RefSample;

/// The most controller samples one `fmi2DoStep` computes (a second or so): a step of 1e9 s, or
/// an ordinary step with Ts = 1e-12 s, would otherwise compute for days.
pub const MAX_SAMPLES_PER_STEP: u64 = 1_000_000;

/// The command part of a sample's outputs: what `comp_delay` holds back by one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// `valve[i].u` (V).
    pub u: [f64; 2],
    /// `ff[i].u` (V).
    pub u_ff: [f64; 2],
    /// `fb[i].du` (V).
    pub du: [f64; 2],
    /// `factor[i]`.
    pub factor: [f64; 2],
}

impl Command {
    /// The output name of the first non-finite value, if any.
    fn first_non_finite(&self) -> Option<String> {
        let named = [
            ("valve", ".u", &self.u),
            ("ff", ".u", &self.u_ff),
            ("fb", ".du", &self.du),
            ("factor", "", &self.factor),
        ];
        named.iter().find_map(|(name, field, values)| {
            let i = values.iter().position(|v| !v.is_finite())?;
            Some(format!("{name}[{}]{field}", i + 1))
        })
    }

    /// The command before the first sample: valves closed, no factor.
    pub const IDLE: Command = Command {
        u: [0.0; 2],
        u_ff: [0.0; 2],
        du: [0.0; 2],
        factor: [1.0; 2],
    };

    fn of(out: &ControllerOutputs) -> Command {
        Command {
            u: out.u,
            u_ff: out.u_ff,
            du: out.du,
            factor: out.factor,
        }
    }
}

/// The `AdaptiveController` FMU: the controller, its sampling clock and the parameters it was built from.
#[derive(Debug, Clone)]
pub struct AdaptiveControllerFmu {
    controller: AdaptiveController,
    options: FmuOptions,
    /// Experiment start time, `t_0` of the sample grid.
    t_start: f64,
    /// Index `k` of the next sample to take.
    next_sample: u64,
    /// Command of the latest sample, shown one sample late under `comp_delay`.
    previous_command: Command,
    /// The store the controller was configured from (only its parameters matter), for rebuilding the
    /// configuration when an FMU state is restored.
    parameters: Values,
    /// Whether the warning about a step spanning several samples was logged (once per instance).
    held_warning_logged: bool,
}

impl AdaptiveControllerFmu {
    /// The controller inside (for tests and inspection).
    pub fn controller(&self) -> &AdaptiveController {
        &self.controller
    }

    /// The FMU options in effect.
    pub fn options(&self) -> FmuOptions {
        self.options
    }

    /// Index of the next sample.
    pub fn next_sample(&self) -> u64 {
        self.next_sample
    }

    /// Time of sample `k`.
    fn sample_time(&self, k: u64) -> f64 {
        self.t_start + k as f64 * self.controller.config.ts
    }

    /// The reference of sample `k`, from the inputs when it is external.
    fn external_reference(&self, values: &Values, k: u64) -> RefSample {
        let c = &self.controller.config;
        let pair = |v: [u32; 2]| [values.real(v[0]), values.real(v[1])];
        RefSample {
            q: pair(vr::REF_IN_Q),
            dq: pair(vr::REF_IN_DQ),
            ddq: pair(vr::REF_IN_DDQ),
            dddq: [0.0; 2],
            // The paper rule is defined by the trajectory's timing, which the traj.* parameters still give.
            phase: c.trajectory.sample(k as f64 * c.ts).phase,
        }
    }

    fn write_outputs(values: &mut Values, out: &ControllerOutputs, cmd: &Command) {
        for i in 0..2 {
            values.set_real(vr::VALVE_U[i], cmd.u[i]);
            values.set_real(vr::FF_U[i], cmd.u_ff[i]);
            values.set_real(vr::FB_DU[i], cmd.du[i]);
            values.set_real(vr::FACTOR[i], cmd.factor[i]);
            values.set_real(vr::REF_Q[i], out.q_d[i]);
            values.set_real(vr::REF_DQ[i], out.dq_d[i]);
            values.set_real(vr::ERROR[i], out.error[i]);
            let est = out.theta[i].iter().chain(&out.d[i]);
            for (&vr, &x) in vr::EST[i].iter().zip(est) {
                values.set_real(vr, x);
            }
            values.set_real(vr::AFF_DOWN[i], out.aff[i][0]);
            values.set_real(vr::AFF_UP[i], out.aff[i][1]);
            values.set_boolean(vr::B0_ON_BOUND[i], out.b0_on_bound[i]);
        }
    }
}

impl CoSimModel for AdaptiveControllerFmu {
    const INFO: ModelInfo = INFO;

    fn new() -> Self {
        let config = ControllerConfig::for_scheme(Scheme::ModgeoGmv);
        AdaptiveControllerFmu {
            controller: AdaptiveController {
                state: ControllerState::initial(&config),
                config,
            },
            options: FmuOptions::default(),
            t_start: 0.0,
            next_sample: 0,
            previous_command: Command::IDLE,
            parameters: Values::from_start_values(&INFO),
            held_warning_logged: false,
        }
    }

    fn initialize(&mut self, values: &mut Values, ctx: &Context<'_>) -> Result<(), ModelError> {
        let (config, options) = configure(values)?;
        self.controller =
            AdaptiveController::new(config).map_err(|e| ModelError::error(e.to_string()))?;
        self.options = options;
        self.t_start = ctx.start_time;
        self.next_sample = 0;
        self.previous_command = Command::IDLE;
        self.parameters = values.clone();

        let r = if options.external_reference {
            self.external_reference(values, 0)
        } else {
            config.trajectory.sample(0.0)
        };
        let before = ControllerOutputs {
            q_d: r.q,
            dq_d: r.dq,
            ..self.controller.state.last
        };
        Self::write_outputs(values, &before, &Command::IDLE);
        ctx.logger.event(&format!(
            "initialized: feedforward {:?}, factor rule {:?}, feedback {:?}, Ts = {} s, external reference {}, \
             computation delay {}",
            config.feedforward,
            config.factor_rule,
            config.feedback,
            config.ts,
            options.external_reference,
            options.comp_delay
        ));
        Ok(())
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        t: f64,
        h: f64,
        ctx: &Context<'_>,
    ) -> Result<(), ModelError> {
        let k = self.next_sample;
        let t_k = self.sample_time(k);
        let ts = self.controller.config.ts;
        // Instants match within a few ulps, or 1e-9 relative and half the shorter of the step
        // and Ts: at an epoch-scale time 1e-9 alone is 1.7 s, which took every point for a sample.
        let same = |a: f64, b: f64| same_point(a, b, h.min(ts));
        let at_sample = same(t, t_k);
        if !at_sample && t > t_k {
            return Err(ModelError::error(format!(
                "communication point t = {} lies past the sample at t_k = {} that was never taken",
                Short(t),
                Short(t_k)
            )));
        }
        // The next sample instant this step must not pass.
        let next = if at_sample {
            self.sample_time(k + 1)
        } else {
            t_k
        };
        let end = t + h;
        let samples = if end <= next || same(end, next) {
            u64::from(at_sample)
        } else {
            // A longer step is a whole number of samples from a sample instant: each runs with the inputs held.
            let n_end = ((end - self.t_start) / ts).round();
            let aligned = at_sample
                && n_end.is_finite()
                && n_end < u64::MAX as f64
                && n_end as u64 > k + 1
                && same(end, self.sample_time(n_end as u64));
            if !aligned {
                return Err(ModelError::error(format!(
                    "communication step from t = {} to {} (h = {}) skips the sample at t_k = {} \
                     (Ts = {}); use a step that divides Ts, or a whole multiple of Ts from a sample instant",
                    Short(t),
                    Short(end),
                    Short(h),
                    Short(next),
                    Short(ts)
                )));
            }
            n_end as u64 - k
        };
        if samples > MAX_SAMPLES_PER_STEP {
            return Err(ModelError::error(format!(
                "communication step h = {} s spans {samples} samples of Ts = {} s, more than the \
                 {MAX_SAMPLES_PER_STEP} one fmi2DoStep computes; take shorter communication steps",
                Short(h),
                Short(ts)
            )));
        }
        if samples == 0 {
            return Ok(());
        }
        if samples > 1 && !self.held_warning_logged {
            self.held_warning_logged = true;
            ctx.logger.log(
                fmi2Status::fmi2Warning,
                Category::StatusWarning,
                &format!(
                    "communication step h = {} s spans {samples} samples of Ts = {} s: the inputs set at \
                     t = {} s are held over all {samples} (logged once)",
                    Short(h),
                    Short(ts),
                    Short(t)
                ),
            );
        }

        let inputs = ControllerInputs {
            q: [values.real(vr::Q[0]), values.real(vr::Q[1])],
        };
        for j in k..k + samples {
            let out = if self.options.external_reference {
                let r = self.external_reference(values, j);
                self.controller.sample_with_reference(j, &inputs, &r)
            } else {
                self.controller.sample(j, &inputs)
            };
            let now = Command::of(&out);
            if let Some(bad) = now.first_non_finite() {
                return Err(ModelError::error(format!(
                    "{bad} became non-finite at the sample t_k = {} s: the identification or the \
                     feedforward diverged with the parameters set (check lambda and the valve, \
                     cylinder and trajectory parameters)",
                    self.sample_time(j)
                )));
            }
            let shown = if self.options.comp_delay {
                self.previous_command
            } else {
                now
            };
            self.previous_command = now;
            if j + 1 == k + samples {
                Self::write_outputs(values, &out, &shown);
            }
        }
        self.next_sample = k + samples;
        Ok(())
    }

    fn save_state(&self, w: &mut StateWriter) {
        self.parameters.write_to(w);
        w.f64(self.t_start);
        w.u64(self.next_sample);
        let c = &self.previous_command;
        for a in [c.u, c.u_ff, c.du, c.factor] {
            w.f64(a[0]);
            w.f64(a[1]);
        }
        codec::write_state(w, &self.controller.state);
    }

    fn load_state(&mut self, r: &mut StateReader<'_>) -> Result<(), StateError> {
        let mut p = Values::from_start_values(&INFO);
        p.read_from(r)?;
        let (config, options) = configure(&p)
            .map_err(|e| StateError(format!("saved parameters are invalid: {}", e.message)))?;
        let t_start = r.f64()?;
        let next_sample = r.u64()?;
        let mut pair = || -> Result<[f64; 2], StateError> { Ok([r.f64()?, r.f64()?]) };
        let previous_command = Command {
            u: pair()?,
            u_ff: pair()?,
            du: pair()?,
            factor: pair()?,
        };
        let state = codec::read_state(r)?;
        *self = AdaptiveControllerFmu {
            controller: AdaptiveController { config, state },
            options,
            t_start,
            next_sample,
            previous_command,
            parameters: p,
            held_warning_logged: self.held_warning_logged,
        };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::table::{DEFAULT_SCHEME, SCHEME_ITEMS};
    use super::*;
    use crate::controller::FeedbackKind;
    use crate::design::{DesignChoices, design};
    use crate::feedforward::{FactorRule, FeedforwardKind};
    use crate::trajectory::QuinticTrajectory;
    use robot_model::RobotParams;

    #[test]
    fn table_is_consistent() {
        INFO.check().expect("table");
        assert_eq!(SCHEME_ITEMS.len(), Scheme::ALL.len());
        for (s, (name, _, item)) in Scheme::ALL.iter().zip(SCHEME_ITEMS) {
            assert_eq!(s.name(), name);
            assert_eq!(*s, item);
        }
        assert_eq!(Scheme::ALL[DEFAULT_SCHEME as usize - 1], Scheme::ModgeoGmv);
    }

    fn initialized(sets: &[(u32, i32)]) -> fmi2_export::Instance<AdaptiveControllerFmu> {
        use fmi2_export::fmi2_sys::fmi2Status::fmi2OK;
        let logger = fmi2_export::Logger::silent("controller");
        let mut fmu = fmi2_export::Instance::new(logger, &INFO.guid(), None).expect("instantiate");
        for &(vr, x) in sets {
            assert_eq!(fmu.set_integer(&[vr], &[x]), fmi2OK, "set {vr} = {x}");
        }
        assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
        assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
        assert_eq!(fmu.exit_initialization_mode(), fmi2OK, "{sets:?}");
        fmu
    }

    /// What a choice parameter decoded to, named as the model's own types name it.
    type Decoded = fn(&ControllerConfig) -> &'static str;
    /// What the same parameter means under `scheme`.
    type SchemeDefault = fn(Scheme) -> &'static str;

    /// Every item of every enumeration parameter, set through the FMI set call, decodes to the model value of
    /// the same name (a swapped decoding, or swapped items, fails here), and each `scheme` item defers to every
    /// scheme.
    #[test]
    fn every_enumeration_item_decodes_to_the_value_of_its_name() {
        fn on_off(on: bool) -> &'static str {
            if on { "on" } else { "off" }
        }
        let choices: [(&str, Decoded, SchemeDefault); 4] = [
            (
                "feedforward",
                |c| c.feedforward.name(),
                |s| s.feedforward().0.name(),
            ),
            (
                "factor_rule",
                |c| c.factor_rule.name(),
                |s| s.feedforward().1.name(),
            ),
            ("feedback", |c| c.feedback.name(), |s| s.feedback().name()),
            (
                "aff.enabled",
                |c| on_off(c.aff.enabled),
                |s| on_off(s.adaptive_feedforward()),
            ),
        ];
        let mut checked = 0;
        for v in INFO.variables {
            let fmi2_export::VarType::Enumeration(type_name) = v.ty else {
                continue;
            };
            let items = INFO
                .enum_types
                .iter()
                .find(|t| t.name == type_name)
                .expect("declared type")
                .items;
            for (n, (item, _)) in items.iter().enumerate() {
                let value = n as i32 + 1;
                if v.name == "scheme" {
                    let fmu = initialized(&[(v.vr, value)]);
                    let want = Scheme::from_name(item).expect("a scheme item names a scheme");
                    assert_eq!(
                        fmu.model().controller().config,
                        ControllerConfig::for_scheme(want),
                        "{item}"
                    );
                    continue;
                }
                let (_, decoded, default) =
                    choices.iter().find(|c| c.0 == v.name).unwrap_or_else(|| {
                        panic!("enumeration parameter {} has no decoding check", v.name)
                    });
                if *item == "scheme" {
                    for (k, s) in Scheme::ALL.iter().enumerate() {
                        let fmu = initialized(&[(vr::SCHEME, k as i32 + 1), (v.vr, value)]);
                        assert_eq!(
                            decoded(&fmu.model().controller().config),
                            default(*s),
                            "{} under {s}",
                            v.name
                        );
                    }
                } else {
                    let fmu = initialized(&[(v.vr, value)]);
                    assert_eq!(
                        decoded(&fmu.model().controller().config),
                        *item,
                        "{} = {value}",
                        v.name
                    );
                }
                checked += 1;
            }
        }
        // feedforward 5, factor_rule 3, feedback 6, aff.enabled 3.
        assert_eq!(checked, 17);
    }

    /// The value of every output at the exit of initialization mode, after `set` (called in initialization
    /// mode), Reals as bits and Booleans as 0/1.
    fn initial_outputs(
        set: impl FnOnce(&mut fmi2_export::Instance<AdaptiveControllerFmu>),
    ) -> Vec<u64> {
        use fmi2_export::fmi2_sys::fmi2Status::fmi2OK;
        let logger = fmi2_export::Logger::silent("controller");
        let mut fmu = fmi2_export::Instance::new(logger, &INFO.guid(), None).expect("instantiate");
        assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
        assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
        set(&mut fmu);
        assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
        output_bits(&mut fmu)
    }

    /// Changing a known (an input or a parameter) before the exit of initialization mode changes only the
    /// outputs whose declared initial dependencies name it: none is missing from the XML's InitialUnknowns.
    #[test]
    fn initial_outputs_change_only_with_the_knowns_they_declare() {
        use fmi2_export::fmi2_sys::fmi2Status::fmi2OK;
        use fmi2_export::{Causality, Dependencies, VarType};
        let outputs: Vec<_> = INFO
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .collect();
        let baseline = initial_outputs(|_| {});
        let mut moved = 0;
        for k in INFO.variables {
            if !matches!(k.causality, Causality::Input | Causality::Parameter) {
                continue;
            }
            let start = k.start.expect("a known has a start value");
            let after = initial_outputs(|fmu| {
                let status = match k.ty {
                    // Down by 1 % (or off zero): valid for every parameter's range.
                    VarType::Real => {
                        fmu.set_real(&[k.vr], &[if start == 0.0 { 1e-3 } else { 0.99 * start }])
                    }
                    VarType::Boolean => fmu.set_boolean(&[k.vr], &[start == 0.0]),
                    VarType::Integer | VarType::Enumeration(_) => {
                        fmu.set_integer(&[k.vr], &[if start == 1.0 { 2 } else { 1 }])
                    }
                };
                assert_eq!(status, fmi2OK, "set {}", k.name);
            });
            for (o, (a, b)) in outputs.iter().zip(baseline.iter().zip(&after)) {
                if a == b {
                    continue;
                }
                moved += 1;
                let declared = match o.initial_dependencies {
                    Dependencies::All => true,
                    Dependencies::None => false,
                    Dependencies::On(names) => names.contains(&k.name),
                };
                assert!(
                    declared,
                    "{} at initialization changes with {}, which it does not declare",
                    o.name, k.name
                );
            }
        }
        // The check saw real changes: est[i].* with theta0[i].*, d0[i].* (12) and ref[i].q with traj.q_start[i]
        // (2); ref[i].dq is 0 at rest whatever the trajectory.
        assert_eq!(moved, 14);
    }

    const TS: f64 = 2e-3;

    /// An initialized instance whose Warning-level messages are collected, with the Booleans set first.
    fn host(
        booleans: &[(u32, bool)],
    ) -> (
        fmi2_export::Instance<AdaptiveControllerFmu>,
        std::sync::Arc<std::sync::Mutex<Vec<String>>>,
    ) {
        use fmi2_export::fmi2_sys::fmi2Status::{fmi2OK, fmi2Warning};
        let warnings = std::sync::Arc::<std::sync::Mutex<Vec<String>>>::default();
        let sink = warnings.clone();
        let logger = fmi2_export::Logger::with_sink(
            "controller",
            Box::new(move |status, _, m| {
                if status == fmi2Warning {
                    sink.lock().unwrap().push(m.to_owned());
                }
            }),
        );
        let mut fmu = fmi2_export::Instance::new(logger, &INFO.guid(), None).expect("instantiate");
        for &(vr, x) in booleans {
            assert_eq!(fmu.set_boolean(&[vr], &[x]), fmi2OK);
        }
        assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
        assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
        assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
        (fmu, warnings)
    }

    /// Every output, Reals as bits and Booleans as 0/1.
    fn output_bits(fmu: &mut fmi2_export::Instance<AdaptiveControllerFmu>) -> Vec<u64> {
        use fmi2_export::fmi2_sys::fmi2Status::fmi2OK;
        let mut bits = Vec::new();
        for v in INFO
            .variables
            .iter()
            .filter(|v| v.causality == fmi2_export::Causality::Output)
        {
            if v.ty == fmi2_export::VarType::Boolean {
                let mut b = [false];
                assert_eq!(fmu.get_boolean(&[v.vr], &mut b), fmi2OK);
                bits.push(u64::from(b[0]));
            } else {
                let mut x = [0.0];
                assert_eq!(fmu.get_real(&[v.vr], &mut x), fmi2OK);
                bits.push(x[0].to_bits());
            }
        }
        bits
    }

    /// The measured angles the host holds over the macro step that starts at sample `k`: the reference minus a
    /// known error, so that the estimator and the feedback have work to do.
    fn measured(lib: &AdaptiveController, k: u64) -> [f64; 2] {
        let r = lib.config.trajectory.sample(k as f64 * TS);
        let t = k as f64 * TS;
        [
            r.q[0] - 0.004 * (9.0 * t).sin() - 0.001,
            r.q[1] + 0.003 * (6.0 * t).cos(),
        ]
    }

    /// A step of `m` samples equals `m` steps of `Ts` with the same input held, bit for bit, and with `m = 1` it
    /// is the library's sample; with and without the computation delay.
    #[test]
    fn a_step_of_m_samples_equals_m_steps_of_ts_with_the_input_held() {
        use fmi2_export::fmi2_sys::fmi2Status::fmi2OK;
        let lib =
            AdaptiveController::new(ControllerConfig::for_scheme(Scheme::ModgeoGmv)).expect("lib");
        for comp_delay in [false, true] {
            for m in [1u64, 2, 5] {
                let flags = [(vr::COMP_DELAY, comp_delay)];
                let (mut long, warnings) = host(&flags);
                let (mut short, _) = host(&flags);
                let mut reference = lib.clone();
                // 0.8 s: the rest, and most of segment 1, where the feedforward and the estimator act.
                for step in 0..400 / m {
                    let k = step * m;
                    let q = measured(&lib, k);
                    assert_eq!(long.set_real(&vr::Q, &q), fmi2OK);
                    let t = long.time();
                    assert_eq!(long.do_step(t, m as f64 * TS), fmi2OK, "m = {m} at t = {t}");
                    assert_eq!(short.set_real(&vr::Q, &q), fmi2OK);
                    let mut want = None;
                    for j in k..k + m {
                        let t = short.time();
                        assert_eq!(short.do_step(t, TS), fmi2OK);
                        want = Some(reference.sample(j, &ControllerInputs { q }));
                    }
                    assert_eq!(long.model().next_sample(), k + m);
                    let got = output_bits(&mut long);
                    assert_eq!(
                        got,
                        output_bits(&mut short),
                        "m = {m}, comp_delay {comp_delay}, k = {k}"
                    );
                    if m == 1 && !comp_delay {
                        let o = want.expect("one sample");
                        let mut u = [0.0; 2];
                        assert_eq!(long.get_real(&vr::VALVE_U, &mut u), fmi2OK);
                        assert_eq!(u.map(f64::to_bits), o.u.map(f64::to_bits), "k = {k}");
                    }
                }
                assert_eq!(long.model().controller().state, reference.state, "m = {m}");
                let warnings = warnings.lock().unwrap();
                if m == 1 {
                    assert!(warnings.is_empty(), "{warnings:?}");
                } else {
                    assert_eq!(warnings.len(), 1, "m = {m}: {warnings:?}");
                    assert!(
                        warnings[0].contains(&format!("spans {m} samples")),
                        "{}",
                        warnings[0]
                    );
                    assert!(warnings[0].contains("held"), "{}", warnings[0]);
                }
            }
        }
    }

    /// Steps that mix sizes: sub-sample steps, then several samples at once, then Ts again, all on the sample grid.
    #[test]
    fn step_sizes_can_change_between_sub_sample_and_multi_sample() {
        use fmi2_export::fmi2_sys::fmi2Status::fmi2OK;
        let (mut fmu, warnings) = host(&[]);
        for (h, next) in [
            (TS / 2.0, 1),
            (TS / 2.0, 1),
            (3.0 * TS, 4),
            (TS, 5),
            (4.0 * TS, 9),
        ] {
            let t = fmu.time();
            assert_eq!(fmu.do_step(t, h), fmi2OK, "h = {h} from t = {t}");
            assert_eq!(
                fmu.model().next_sample(),
                next,
                "after h = {h} from t = {t}"
            );
        }
        assert_eq!(warnings.lock().unwrap().len(), 1);
    }

    #[test]
    fn default_design_literals_equal_the_design_bit_for_bit() {
        let traj = QuinticTrajectory::default();
        let d = design(&RobotParams::default(), &traj, &DesignChoices::default());
        for (i, d) in d.iter().enumerate() {
            assert_eq!(defaults::MU[i].to_bits(), d.mu.to_bits());
            assert_eq!(defaults::KP[i].to_bits(), d.k_p.to_bits());
            assert_eq!(defaults::KI[i].to_bits(), d.k_i.to_bits());
            assert_eq!(
                defaults::THETA0[i].map(f64::to_bits),
                d.theta0.map(f64::to_bits)
            );
        }
        assert_eq!(defaults::Q_START, traj.q_start);
        assert_eq!(defaults::Q_VIA, traj.q_via);
    }

    #[test]
    fn default_parameters_configure_every_scheme_as_the_library_does() {
        for (n, s) in Scheme::ALL.iter().enumerate() {
            let mut values = Values::from_start_values(&INFO);
            values.set_integer(vr::SCHEME, n as i32 + 1);
            let (config, options) = configure(&values).expect("defaults are valid");
            assert_eq!(config, ControllerConfig::for_scheme(*s), "{s}");
            assert_eq!(options, FmuOptions::default());
        }
    }

    #[test]
    fn fine_grained_choices_override_the_scheme() {
        let mut values = Values::from_start_values(&INFO);
        use fmi2_export::table::item_value;
        values.set_integer(vr::FEEDBACK, item_value(&table::FEEDBACK_ITEMS, "none"));
        values.set_integer(
            vr::FACTOR_RULE,
            item_value(&table::FACTOR_RULE_ITEMS, "general"),
        );
        let (config, _) = configure(&values).expect("valid");
        assert_eq!(config.feedback, FeedbackKind::None);
        assert_eq!(config.factor_rule, FactorRule::General);
        assert_eq!(config.feedforward, FeedforwardKind::Modified);
    }

    #[test]
    fn a_diverging_command_is_an_error_naming_the_output_not_a_panic() {
        use fmi2_export::fmi2_sys::fmi2Status::{fmi2Error, fmi2OK};
        // Within the variables' declared ranges, yet the feedforward (A r / Q_N) overflows, or
        // the noise model's bounds become NaN: both reached a `f64::clamp` with NaN bounds, a
        // panic the export layer caught and reported as "internal error".
        let area = vr::ROBOT + robot_fmi::params::index::AREA as u32;
        for (vr, x, fails) in [(area, 1e308, true), (vr::LAMBDA, 5e-324, false)] {
            let errors = std::sync::Arc::<std::sync::Mutex<Vec<String>>>::default();
            let sink = errors.clone();
            let logger = fmi2_export::Logger::with_sink(
                "controller",
                Box::new(move |status, _, m| {
                    if status == fmi2Error {
                        sink.lock().unwrap().push(m.to_owned());
                    }
                }),
            );
            let mut fmu: fmi2_export::Instance<AdaptiveControllerFmu> =
                fmi2_export::Instance::new(logger, &INFO.guid(), None).expect("instantiate");
            assert_eq!(fmu.set_real(&[vr], &[x]), fmi2OK);
            assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
            assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
            assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
            let failed = (0..200).any(|k| fmu.do_step(k as f64 * TS, TS) == fmi2Error);
            assert_eq!(failed, fails, "{vr} = {x}");
            let errors = errors.lock().unwrap();
            assert!(
                errors
                    .iter()
                    .all(|m| m.contains("valve[1].u became non-finite") && !m.contains("panic")),
                "{errors:?}"
            );
        }
    }

    #[test]
    fn invalid_parameters_are_named() {
        let cases: [(u32, f64, &str); 5] = [
            (vr::TS, 0.0, "Ts"),
            (vr::MU[1], -1.0, "mu[2]"),
            (vr::LAMBDA, 0.0, "lambda"),
            (vr::THETA0[0][2], 0.0, "theta0[1].b0"),
            (
                vr::ROBOT + robot_fmi::params::index::V_T as u32,
                0.0,
                "cylinder.V_t",
            ),
        ];
        for (vr, x, name) in cases {
            let mut values = Values::from_start_values(&INFO);
            values.set_real(vr, x);
            let err = configure(&values).expect_err(name);
            assert!(err.message.contains(name), "{name}: {}", err.message);
        }
    }
}
