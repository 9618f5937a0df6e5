//! Figures of merit: a reduction of one recorded variable over a run, computed as the run goes
//! (nothing of the series is kept).
//!
//! `REDUCTION(instance.variable)`, with the reductions
//! - `min`, `max`, `max_abs` (largest `|x|`), `final` (the value at the last recorded tick);
//! - `mean`, `rms` (`sqrt(mean(x^2))`): over the recorded samples, tick 0 (after initialization)
//!   and every tick after it, which are equally spaced in time;
//! - `integral`: the trapezoidal rule in time over the same samples.
//!
//! Real, Integer and Boolean (0/1) variables of any causality can be reduced. A NaN sample makes
//! every reduction of that variable NaN except `final` (if a later sample is finite).

use crate::error::RecordError;
use crate::record::{Column, RecordOptions, Recorder, Sampler};
use crate::system::System;

/// What a metric computes from the series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reduction {
    /// Smallest value.
    Min,
    /// Largest value.
    Max,
    /// Largest absolute value.
    MaxAbs,
    /// Mean of the samples.
    Mean,
    /// Root mean square of the samples.
    Rms,
    /// Value at the last recorded tick.
    Final,
    /// Trapezoidal integral in time.
    Integral,
}

impl Reduction {
    /// Every reduction, in the documented order.
    pub const ALL: [Reduction; 7] = [
        Self::Min,
        Self::Max,
        Self::MaxAbs,
        Self::Mean,
        Self::Rms,
        Self::Final,
        Self::Integral,
    ];

    /// The name used in a metric (`max_abs`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Min => "min",
            Self::Max => "max",
            Self::MaxAbs => "max_abs",
            Self::Mean => "mean",
            Self::Rms => "rms",
            Self::Final => "final",
            Self::Integral => "integral",
        }
    }
}

/// One figure of merit: a reduction of a variable.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Metric {
    /// The reduction.
    pub reduction: Reduction,
    /// `instance.variable`.
    pub variable: String,
}

impl Metric {
    /// Parses `REDUCTION(instance.variable)`, e.g. `max_abs(controller.error[1])`.
    pub fn parse(text: &str) -> Result<Metric, String> {
        let names = || {
            Reduction::ALL
                .iter()
                .map(|r| r.name())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let text = text.trim();
        let Some((name, rest)) = text.split_once('(') else {
            return Err(format!(
                "metric `{text}`: expected REDUCTION(instance.variable), REDUCTION one of {}",
                names()
            ));
        };
        let Some(variable) = rest.strip_suffix(')').map(str::trim) else {
            return Err(format!("metric `{text}`: missing the closing `)`"));
        };
        let Some(reduction) = Reduction::ALL.into_iter().find(|r| r.name() == name.trim()) else {
            return Err(format!(
                "metric `{text}`: unknown reduction `{}` (known: {})",
                name.trim(),
                names()
            ));
        };
        if variable.is_empty() {
            return Err(format!("metric `{text}`: no variable"));
        }
        Ok(Metric {
            reduction,
            variable: variable.to_owned(),
        })
    }

    /// The column label: `max_abs(controller.error[1])`.
    pub fn label(&self) -> String {
        format!("{}({})", self.reduction.name(), self.variable)
    }
}

/// The running reductions of one series.
#[derive(Debug, Clone, Copy)]
pub struct Accumulator {
    count: u64,
    min: f64,
    max: f64,
    max_abs: f64,
    sum: f64,
    sum_squares: f64,
    integral: f64,
    last: f64,
    last_time: f64,
}

impl Default for Accumulator {
    fn default() -> Self {
        Self {
            count: 0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            max_abs: 0.0,
            sum: 0.0,
            sum_squares: 0.0,
            integral: 0.0,
            last: f64::NAN,
            last_time: f64::NAN,
        }
    }
}

impl Accumulator {
    /// Adds the sample `x` at time `t` (times increasing).
    #[inline]
    pub fn add(&mut self, t: f64, x: f64) {
        if self.count > 0 {
            self.integral += 0.5 * (t - self.last_time) * (x + self.last);
        }
        // `min`/`max` of f64 ignore NaN; a NaN is carried by the sum instead (see `value`).
        self.min = self.min.min(x);
        self.max = self.max.max(x);
        self.max_abs = self.max_abs.max(x.abs());
        self.sum += x;
        self.sum_squares += x * x;
        self.count += 1;
        self.last = x;
        self.last_time = t;
    }

    /// The reduction over the samples so far (NaN without samples).
    pub fn value(&self, reduction: Reduction) -> f64 {
        if self.count == 0 {
            return f64::NAN;
        }
        let poisoned = self.sum.is_nan();
        let n = self.count as f64;
        match reduction {
            Reduction::Final => self.last,
            _ if poisoned => f64::NAN,
            Reduction::Min => self.min,
            Reduction::Max => self.max,
            Reduction::MaxAbs => self.max_abs,
            Reduction::Mean => self.sum / n,
            Reduction::Rms => (self.sum_squares / n).sqrt(),
            Reduction::Integral => self.integral,
        }
    }
}

/// A [`Recorder`] that computes the metrics while the run goes, every tick, and keeps only
/// the accumulators (memory does not grow with the run). It reads through the recorders'
/// `Sampler`: one get per component and type, only for components whose time is the system
/// time (a decimated component keeps its last value in between, as in a CSV recording). Unlike
/// the CSV and memory recorders it does not stop on a NaN: a NaN sample is part of the result.
#[derive(Debug)]
pub struct MetricsRecorder {
    metrics: Vec<Metric>,
    sampler: Sampler,
    /// Per metric: its variable's column in `sampler`.
    columns: Vec<Column>,
    accumulators: Vec<Accumulator>,
}

impl MetricsRecorder {
    /// A recorder of `metrics`; the variables are resolved in [`Recorder::start`].
    pub fn new(metrics: Vec<Metric>) -> Self {
        let n = metrics.len();
        Self {
            metrics,
            sampler: Sampler::default(),
            columns: Vec::new(),
            accumulators: vec![Accumulator::default(); n],
        }
    }

    /// The metrics' values, in the order given (NaN for a run that recorded nothing).
    pub fn values(&self) -> Vec<f64> {
        self.metrics
            .iter()
            .zip(&self.accumulators)
            .map(|(m, a)| a.value(m.reduction))
            .collect()
    }
}

impl Recorder for MetricsRecorder {
    fn start(&mut self, system: &mut System) -> Result<(), RecordError> {
        // In a system of one component a bare variable name is accepted, as in --grid.
        let single = (system.len() == 1)
            .then(|| system.slave(0).map(|s| s.name().to_owned()))
            .flatten();
        let names: Vec<String> = self
            .metrics
            .iter()
            .map(|m| match &single {
                Some(component)
                    if !m.variable.starts_with(&format!("{component}."))
                        && system
                            .slave(0)
                            .is_some_and(|s| s.fmu().variable(&m.variable).is_some()) =>
                {
                    format!("{component}.{}", m.variable)
                }
                _ => m.variable.clone(),
            })
            .collect();
        let options = RecordOptions {
            variables: names.clone(),
            every: 1,
        };
        self.sampler = Sampler::new(system, &options).map_err(|e| match e {
            RecordError::NoMatch(name) => {
                let metric = self
                    .metrics
                    .iter()
                    .zip(&names)
                    .find(|(_, n)| **n == name)
                    .map_or(name.clone(), |(m, _)| m.label());
                RecordError::Metric {
                    metric,
                    detail: format!("`{name}` is no variable of the system"),
                }
            }
            other => other,
        })?;
        self.columns.clear();
        self.accumulators = vec![Accumulator::default(); self.metrics.len()];
        for (metric, name) in self.metrics.iter().zip(&names) {
            // A name is matched as a pattern by the sampler; a metric names one variable.
            let column = match self.sampler.column(name) {
                Some(Column::String(..)) => {
                    return Err(RecordError::Metric {
                        metric: metric.label(),
                        detail: "a String variable has no number to reduce".to_owned(),
                    });
                }
                Some(column) => column,
                None => {
                    return Err(RecordError::Metric {
                        metric: metric.label(),
                        detail: format!("`{name}` is no variable of the system"),
                    });
                }
            };
            self.columns.push(column);
        }
        Ok(())
    }

    fn record(&mut self, system: &mut System, tick: u64) -> Result<(), RecordError> {
        self.sampler.refresh(system, tick)?;
        let t = system.clock().time(tick);
        for (&column, accumulator) in self.columns.iter().zip(&mut self.accumulators) {
            accumulator.add(t, self.sampler.value(column));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_label() {
        let m = Metric::parse("max_abs(controller.error[1])").unwrap();
        assert_eq!(m.reduction, Reduction::MaxAbs);
        assert_eq!(m.variable, "controller.error[1]");
        assert_eq!(m.label(), "max_abs(controller.error[1])");
        assert!(
            Metric::parse("median(a.b)")
                .unwrap_err()
                .contains("integral")
        );
        assert!(Metric::parse("max(a.b").is_err());
    }

    #[test]
    fn accumulator_against_direct_formulas() {
        let (t, x) = ([0.0, 0.5, 1.0, 2.0], [1.0, -3.0, 2.0, 0.5]);
        let mut a = Accumulator::default();
        for (t, x) in t.iter().zip(x) {
            a.add(*t, x);
        }
        assert_eq!(a.value(Reduction::Min), -3.0);
        assert_eq!(a.value(Reduction::Max), 2.0);
        assert_eq!(a.value(Reduction::MaxAbs), 3.0);
        assert_eq!(a.value(Reduction::Final), 0.5);
        assert_eq!(a.value(Reduction::Mean), 0.5 / 4.0);
        assert_eq!(a.value(Reduction::Rms), (14.25f64 / 4.0).sqrt());
        // 0.5*(1-3)/2 + 0.5*(-3+2)/2 + 1*(2+0.5)/2
        assert_eq!(a.value(Reduction::Integral), -0.5 - 0.25 + 1.25);
        a.add(3.0, f64::NAN);
        assert!(a.value(Reduction::Max).is_nan());
        assert!(Accumulator::default().value(Reduction::Min).is_nan());
    }
}
