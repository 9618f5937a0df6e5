//! Figures of merit of one run: tracking errors, control effort, and the decomposition of the
//! continuity equation ([Z] eq. 4) into its geometric and dynamic parts.

use crate::error::PaperError;
use crate::models::Scenario;
use crate::run::Trace;

/// rad → deg.
pub const DEG: f64 = 180.0 / std::f64::consts::PI;
/// m³/s → L/min.
pub const LPM: f64 = 60_000.0;

/// Figures of merit of one run; index 0 is joint / actuator 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// max_k |δq_i(k)| [deg], δq = q_d − q from the controller's `error[i]`, over all samples.
    pub max_error_deg: [f64; 2],
    /// RMS of δq_i over all samples [deg].
    pub rms_error_deg: [f64; 2],
    /// Time of the largest |δq_i| [s].
    pub max_error_time: [f64; 2],
    /// max |δq_i| in the first half (t < t_rest + T1) and the last half of the run [deg].
    pub max_error_half_deg: [[f64; 2]; 2],
    /// Largest change of δq_i within each half, max |δq_i(t) − δq_i(start of the half)| [deg]:
    /// what the half itself adds, also without feedback, where the error only accumulates.
    pub error_growth_half_deg: [[f64; 2]; 2],
    /// max_k |u_i(k)| of the applied (saturated) command `valve[i].u` [V].
    pub peak_u: [f64; 2],
    /// Share of the flow taken by the geometric path: 1 − ‖Q − A·ẋ‖₂ / ‖Q‖₂ over all samples.
    pub geometric_share: [f64; 2],
    /// Peak |Q_i| [L/min].
    pub peak_flow_lpm: [f64; 2],
}

impl Metrics {
    /// Computes the metrics of `trace`.
    pub fn of(trace: &Trace, scenario: &Scenario) -> Result<Self, PaperError> {
        let mut m = Metrics {
            max_error_deg: [0.0; 2],
            rms_error_deg: [0.0; 2],
            max_error_time: [0.0; 2],
            max_error_half_deg: [[0.0; 2]; 2],
            error_growth_half_deg: [[0.0; 2]; 2],
            peak_u: [0.0; 2],
            geometric_share: [0.0; 2],
            peak_flow_lpm: [0.0; 2],
        };
        let half = scenario.half_time();
        for i in 0..2 {
            let j = i + 1;
            let error = trace.column(&format!("controller.error[{j}]"))?;
            let (at, max) = arg_max_abs(error);
            m.max_error_deg[i] = max * DEG;
            m.max_error_time[i] = trace.time.get(at).copied().unwrap_or(0.0);
            m.rms_error_deg[i] = rms(error) * DEG;
            let mut start = [0.0, 0.0];
            let mut started = [false; 2];
            for (k, e) in error.iter().enumerate() {
                let h = usize::from(trace.time[k] >= half);
                if !started[h] {
                    (start[h], started[h]) = (*e, true);
                }
                m.max_error_half_deg[i][h] = m.max_error_half_deg[i][h].max(e.abs() * DEG);
                let growth = (e - start[h]).abs() * DEG;
                m.error_growth_half_deg[i][h] = m.error_growth_half_deg[i][h].max(growth);
            }
            m.peak_u[i] = arg_max_abs(trace.column(&format!("controller.valve[{j}].u"))?).1;
            let flow = FlowDecomposition::of(trace, scenario, j)?;
            m.geometric_share[i] = flow.geometric_share();
            m.peak_flow_lpm[i] = arg_max_abs(&flow.total).1 * LPM;
        }
        Ok(m)
    }
}

/// [Z] eq. 4 at the communication points: Q = A·ẋ + (V_t/4β)·Ṗ_L + c_sl·P_L.
#[derive(Debug, Clone, PartialEq)]
pub struct FlowDecomposition {
    /// Total valve load flow Q (`cylinder[i].Q`) [m³/s].
    pub total: Vec<f64>,
    /// Geometric part A·ẋ (`cylinder.A` × `cylinder[i].v`) [m³/s].
    pub geometric: Vec<f64>,
    /// Dynamic part Q − A·ẋ [m³/s].
    pub dynamic: Vec<f64>,
    /// Its leakage share c_sl·P_L [m³/s]; the rest, (V_t/4β)·Ṗ_L, is compressibility.
    pub leakage: Vec<f64>,
}

impl FlowDecomposition {
    /// The decomposition for actuator `joint` (1 or 2).
    pub fn of(trace: &Trace, scenario: &Scenario, joint: usize) -> Result<Self, PaperError> {
        let total = trace
            .column(&format!("plant.cylinder[{joint}].Q"))?
            .to_vec();
        let velocity = trace.column(&format!("plant.cylinder[{joint}].v"))?;
        let pressure = trace.column(&format!("plant.cylinder[{joint}].p"))?;
        let geometric: Vec<f64> = velocity.iter().map(|v| scenario.piston_area * v).collect();
        let dynamic = total.iter().zip(&geometric).map(|(q, g)| q - g).collect();
        let leakage = pressure.iter().map(|p| scenario.leakage * p).collect();
        Ok(Self {
            total,
            geometric,
            dynamic,
            leakage,
        })
    }

    /// 1 − ‖Q − A·ẋ‖₂ / ‖Q‖₂: 1 if the geometric path carries all of the flow, 0 if the dynamic
    /// part is as large as the flow itself.
    pub fn geometric_share(&self) -> f64 {
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let total = norm(&self.total);
        if total == 0.0 {
            return 0.0;
        }
        1.0 - norm(&self.dynamic) / total
    }
}

/// (index, value) of the largest |x|.
pub fn arg_max_abs(x: &[f64]) -> (usize, f64) {
    x.iter().map(|v| v.abs()).enumerate().fold(
        (0, 0.0),
        |best, (k, v)| if v > best.1 { (k, v) } else { best },
    )
}

/// Root mean square.
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// Tracking errors over one cycle of a repeated trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleErrors {
    /// max |δq_i| over the cycle's samples [deg].
    pub max_deg: [f64; 2],
    /// RMS of δq_i over the cycle's samples [deg].
    pub rms_deg: [f64; 2],
}

impl CycleErrors {
    /// The errors of each of the `cycles` periods of `trace`: cycle `c` holds the samples
    /// `t_k ∈ [c·T, (c+1)·T)`, `T` = [`Scenario::period`] (with a single cycle: the whole run).
    pub fn per_cycle(
        trace: &Trace,
        scenario: &Scenario,
        cycles: u32,
    ) -> Result<Vec<Self>, PaperError> {
        let samples = trace.time.len();
        let per_cycle = if cycles <= 1 {
            samples
        } else {
            (scenario.period() / scenario.ts).round() as usize
        };
        let errors = [
            trace.column("controller.error[1]")?,
            trace.column("controller.error[2]")?,
        ];
        Ok((0..cycles.max(1) as usize)
            .map(|c| {
                let range = (c * per_cycle).min(samples)..((c + 1) * per_cycle).min(samples);
                let of = |i: usize| &errors[i][range.clone()];
                CycleErrors {
                    max_deg: [arg_max_abs(of(0)).1 * DEG, arg_max_abs(of(1)).1 * DEG],
                    rms_deg: [rms(of(0)) * DEG, rms(of(1)) * DEG],
                }
            })
            .collect())
    }
}

/// Whether a run stayed bounded: what "no run diverges" is checked against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Health {
    /// Every recorded value of every sample is finite.
    pub finite: bool,
    /// max over both joints and all samples of the applied |u_i| [V].
    pub peak_u: f64,
    /// Every RGLS estimate is finite and within its declared bounds at every sample: b0 with the
    /// sign of θ0 and |b0| within `b0_range`·|θ0.b0|, (d1, d2) inside the `d_max` triangle.
    pub estimates_in_bounds: bool,
    /// Smallest and largest learned factor `aff[i].down`, `aff[i].up` over the run.
    pub factor_range: [f64; 2],
    /// Samples with `est[i].b0_on_bound` true.
    pub b0_on_bound_samples: [usize; 2],
}

impl Health {
    /// The checks on `trace`, with the bounds from the controller's start values in `scenario`.
    pub fn of(trace: &Trace, scenario: &Scenario) -> Result<Self, PaperError> {
        let finite = trace.data.iter().flatten().all(|v| v.is_finite());
        let mut peak_u = 0.0f64;
        let mut in_bounds = true;
        let mut factor_range = [f64::INFINITY, f64::NEG_INFINITY];
        let mut on_bound = [0; 2];
        // Rounding slack for values that sit exactly on a bound.
        let slack = 1e-12;
        let [lower, upper] = scenario.b0_range;
        let m = scenario.d_max;
        for (i, on_bound) in on_bound.iter_mut().enumerate() {
            let j = i + 1;
            let column = |name: &str| trace.column(&format!("controller.{name}"));
            peak_u = peak_u.max(arg_max_abs(column(&format!("valve[{j}].u"))?).1);
            let b0_0 = scenario.theta0_b0[i];
            for name in ["a1", "a2", "b1"] {
                in_bounds &= column(&format!("est[{j}].{name}"))?
                    .iter()
                    .all(|v| v.is_finite());
            }
            let b0 = column(&format!("est[{j}].b0"))?;
            in_bounds &= b0.iter().all(|&b| {
                let relative = b / b0_0; // positive iff b0 has θ0's sign
                relative >= lower * (1.0 - slack) && relative <= upper * (1.0 + slack)
            });
            let (d1, d2) = (
                column(&format!("est[{j}].d1"))?,
                column(&format!("est[{j}].d2"))?,
            );
            in_bounds &= d1
                .iter()
                .zip(d2)
                .all(|(&d1, &d2)| d2.abs() <= m + slack && d1.abs() <= m * (1.0 + d2) + slack);
            for name in ["down", "up"] {
                for &g in column(&format!("aff[{j}].{name}"))? {
                    factor_range = [factor_range[0].min(g), factor_range[1].max(g)];
                }
            }
            *on_bound = column(&format!("est[{j}].b0_on_bound"))?
                .iter()
                .filter(|&&v| v != 0.0)
                .count();
        }
        Ok(Self {
            finite,
            peak_u,
            estimates_in_bounds: in_bounds,
            factor_range,
            b0_on_bound_samples: on_bound,
        })
    }
}
