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
