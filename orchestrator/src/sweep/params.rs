//! Parameter sets: grids (lists and ranges), random samples (plain or Latin hypercube, seeded),
//! CSV files of sets, combined as a product (or zipped, all grid axes or groups of them).
//!
//! Values are kept as text, exactly as the run's `parameter_text` will parse them (so Integer,
//! Boolean and enumeration parameters sweep too), and numbers generated here are written in the
//! shortest form that reads back to the same `f64`: the text in the summary is the value used.
//!
//! Grid axis syntax (`NAME=SPEC`, `NAME` is `instance.variable`):
//! - `v1,v2,v3`: a list (any text; `--grid 'plant.payload.m=0,2.5,5'`);
//! - `a:step:b`: `a, a+step, a+2*step, ...` up to `b` (included when it is reached within
//!   1e-9 of a step); every value is `a + i*step`, never accumulated; `step` may be negative;
//! - `a:lin:b:n`: `n` values evenly spaced from `a` to `b`, both included;
//! - `a:log:b:n`: `n` values geometrically spaced from `a` to `b`, both included (`a`, `b` > 0;
//!   `1e-3:log:1e3:7` is `0.001, 0.01, ..., 1000`).
//!
//! Distributions (`--dist NAME=DIST`): `uniform(a,b)`, `loguniform(a,b)` (`a`, `b` > 0; uniform
//! in the logarithm), `normal(mean,sd)`. Samples are drawn by inverting the distribution's CDF at
//! a uniform number in (0, 1) (the normal quantile is `statrs`' `Normal::inverse_cdf`): plain
//! sampling draws that number from `rand`'s `Open01` on a `ChaCha8Rng` seeded with
//! `seed_from_u64`, Latin hypercube sampling puts the `i`-th of `N` samples of each parameter in
//! the stratum `[p_i/N, (p_i+1)/N)` of a per-parameter random permutation `p` (a Fisher-Yates
//! shuffle, `SliceRandom::shuffle`) at an `Open01` position inside it.
//!
//! ChaCha8 is one of `rand`'s named portable generators: its stream for a seed is the same on
//! every platform and in every version. The values drawn from it (`Open01`, `shuffle`) are
//! value-stable within a `rand` release series; the lockfile pins the version, so a seed gives
//! the same sets on every build of this repository.

use std::fmt;
use std::path::Path;

use rand::distr::Open01;
use rand::rngs::ChaCha8Rng;
use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use statrs::distribution::{ContinuousCDF, Normal};

/// One parameter set: `(instance.variable, value as text)` in a fixed order. The default, no
/// values, is the system as its description gives it.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ParameterSet {
    /// The values, one per parameter of the sweep, in the sweep's parameter order.
    pub values: Vec<(String, String)>,
}

/// A parameter-generation error, with the argument it is about.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParamError(pub String);

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ParamError {}

fn err<T>(message: String) -> Result<T, ParamError> {
    Err(ParamError(message))
}

/// One grid axis: a parameter and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// `instance.variable`.
    pub name: String,
    /// Its values as text.
    pub values: Vec<String>,
}

/// The most parameter sets one sweep may have, per axis and in all (a `--grid`, `--samples`,
/// `--sets` file and their product): checked before anything is allocated, since every set is
/// held in memory (a count near `usize::MAX` panicked with "capacity overflow", 10^8 sets took
/// gigabytes) and more than 10^7 runs is no sweep one machine finishes.
pub const MAX_SETS: usize = 10_000_000;

/// Refuses `count` sets of `what` if above [`MAX_SETS`].
fn check_count(count: usize, what: &str) -> Result<(), ParamError> {
    if count > MAX_SETS {
        return err(format!(
            "{what}: {count} parameter sets, more than the limit of {MAX_SETS}"
        ));
    }
    Ok(())
}

/// The product of set counts, refused above [`MAX_SETS`] (also where it overflows `usize`).
fn checked_total(counts: impl IntoIterator<Item = usize>, what: &str) -> Result<usize, ParamError> {
    let mut total: usize = 1;
    let mut shown = String::new();
    for count in counts {
        if !shown.is_empty() {
            shown.push_str(" x ");
        }
        shown.push_str(&count.to_string());
        total = match total.checked_mul(count) {
            Some(total) if total <= MAX_SETS => total,
            _ => {
                return err(format!(
                    "{what}: {shown}{} parameter sets, more than the limit of {MAX_SETS}",
                    if total.checked_mul(count).is_some() {
                        ""
                    } else {
                        " (overflows)"
                    }
                ));
            }
        };
    }
    Ok(total)
}

/// The shortest text that parses back to `x`, in exponent form outside 1e-5..1e16 (a draw of
/// `uniform(-1e308,1e308)` took 309 digits in the summary).
pub fn number_text(x: f64) -> String {
    crate::error::Num(x).to_string()
}

fn parse_number(text: &str, what: &str, argument: &str) -> Result<f64, ParamError> {
    match text.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => err(format!(
            "`{argument}`: {what} `{text}` is not a finite number"
        )),
    }
}

fn parse_count(text: &str, argument: &str) -> Result<usize, ParamError> {
    match text.trim().parse::<usize>() {
        Ok(n) if n > MAX_SETS => check_count(n, &format!("`{argument}`")).map(|()| n),
        Ok(n) if n >= 1 => Ok(n),
        _ => err(format!(
            "`{argument}`: the number of points `{text}` must be a whole number >= 1"
        )),
    }
}

fn split_assignment(argument: &str) -> Result<(String, &str), ParamError> {
    match argument.split_once('=') {
        Some((name, spec)) if !name.trim().is_empty() && !spec.trim().is_empty() => {
            Ok((name.trim().to_owned(), spec.trim()))
        }
        _ => err(format!(
            "`{argument}`: expected instance.variable=VALUES (a list `a,b,c`, a range \
             `a:step:b`, `a:lin:b:n` or `a:log:b:n`)"
        )),
    }
}

/// Parses a `--grid` argument (see the module documentation for the syntax).
pub fn parse_axis(argument: &str) -> Result<Axis, ParamError> {
    let (name, spec) = split_assignment(argument)?;
    let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
    let values = match parts.as_slice() {
        [_] => spec.split(',').map(|v| v.trim().to_owned()).collect(),
        [a, mode @ ("lin" | "log"), b, n] => {
            let a = parse_number(a, "the start", argument)?;
            let b = parse_number(b, "the end", argument)?;
            let n = parse_count(n, argument)?;
            if *mode == "log" && !(a > 0.0 && b > 0.0) {
                return err(format!(
                    "`{argument}`: a log range needs a start and end > 0"
                ));
            }
            spaced(a, b, n, *mode == "log")
                .into_iter()
                .map(number_text)
                .collect()
        }
        [a, step, b] => {
            let a = parse_number(a, "the start", argument)?;
            let step = parse_number(step, "the step", argument)?;
            let b = parse_number(b, "the end", argument)?;
            if step == 0.0 || (b - a) * step < 0.0 {
                return err(format!(
                    "`{argument}`: the step must be nonzero and go from the start towards the end"
                ));
            }
            let count = ((b - a) / step + 1e-9).floor();
            // count + 1 values; NaN where the width overflowed against an infinite step.
            if count.is_nan() || count >= MAX_SETS as f64 {
                return err(format!(
                    "`{argument}`: {count:e} values, more than the limit of {MAX_SETS} \
                     parameter sets"
                ));
            }
            (0..=count as u64)
                .map(|i| {
                    // `0:0.1:0.3` gives 0.30000000000000004 as its last value: one within
                    // rounding of the end is the end, as the documentation promises.
                    let x = a + i as f64 * step;
                    number_text(if (x - b).abs() <= 1e-9 * step.abs() {
                        b
                    } else {
                        x
                    })
                })
                .collect()
        }
        _ => {
            return err(format!(
                "`{argument}`: a range is `a:step:b`, `a:lin:b:n` or `a:log:b:n`"
            ));
        }
    };
    let values: Vec<String> = values;
    if values.iter().any(String::is_empty) {
        return err(format!("`{argument}`: an empty value in the list"));
    }
    Ok(Axis { name, values })
}

/// `n` values from `a` to `b`, both included, evenly spaced (or in the logarithm).
fn spaced(a: f64, b: f64, n: usize, log: bool) -> Vec<f64> {
    if n == 1 {
        return vec![a];
    }
    let last = (n - 1) as f64;
    (0..n)
        .map(|i| {
            if i == 0 {
                return a;
            }
            if i == n - 1 {
                return b;
            }
            let s = i as f64 / last;
            if log {
                (a.ln() + s * (b.ln() - a.ln())).exp()
            } else {
                a + s * (b - a)
            }
        })
        .collect()
}

/// The sets of a grid: every combination (the last axis varying fastest), or with `zip` the
/// `i`-th value of every axis together (all axes must have the same length).
pub fn grid(axes: &[Axis], zip: bool) -> Result<Vec<ParameterSet>, ParamError> {
    check_unique(axes.iter().map(|a| a.name.as_str()))?;
    if !zip || axes.is_empty() {
        return combine(axes, &[]);
    }
    let n = axes[0].values.len();
    if let Some(other) = axes.iter().find(|a| a.values.len() != n) {
        return err(format!(
            "--zip: `{}` has {} values but `{}` has {}",
            axes[0].name,
            n,
            other.name,
            other.values.len()
        ));
    }
    combine(axes, &[(0..axes.len()).collect()])
}

/// Splits a `--zip` group `NAME,NAME,...` into its axis names. A comma inside brackets belongs
/// to the name (`a.K[1,2]` is one name), as in a Modelica array element.
pub fn parse_zip(argument: &str) -> Result<Vec<String>, ParamError> {
    let mut names = Vec::new();
    let (mut depth, mut start) = (0usize, 0);
    for (at, c) in argument.char_indices() {
        match c {
            '[' => depth += 1,
            ']' => depth = depth.saturating_sub(1),
            ',' if depth == 0 => {
                names.push(argument[start..at].trim().to_owned());
                start = at + 1;
            }
            _ => {}
        }
    }
    names.push(argument[start..].trim().to_owned());
    if names.iter().any(String::is_empty) {
        return err(format!(
            "--zip `{argument}`: expected the names of the axes to zip, \
             `instance.variable,instance.variable,...`"
        ));
    }
    if names.len() < 2 {
        return err(format!(
            "--zip `{argument}`: a group zips two or more --grid axes (`--zip 'a.x,b.y'`); \
             plain --zip zips them all"
        ));
    }
    Ok(names)
}

/// The sets of a grid in which the axes of each group (names of `axes`, as [`parse_zip`] gives
/// them) are zipped: a group is taken as one axis whose `i`-th value is the `i`-th value of each
/// of its axes (they must have the same length), and the groups and the other axes combine as a
/// product, in the order of their first axis in `axes`, the last varying fastest. Each set lists
/// its values in the order of `axes`. No groups: the product, as [`grid`] without `zip`.
///
/// `--grid m=0,5 --grid mu1=1,2,4 --grid mu2=10,20,40 --zip mu1,mu2` gives the 6 sets `(0, 1,
/// 10), (0, 2, 20), (0, 4, 40), (5, 1, 10), ...`.
pub fn grid_zipped(axes: &[Axis], groups: &[Vec<String>]) -> Result<Vec<ParameterSet>, ParamError> {
    check_unique(axes.iter().map(|a| a.name.as_str()))?;
    let known = || {
        axes.iter()
            .map(|a| format!("`{}`", a.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut group_of: Vec<Option<usize>> = vec![None; axes.len()];
    let mut indices = Vec::with_capacity(groups.len());
    for (g, group) in groups.iter().enumerate() {
        let text = group.join(",");
        let mut members = Vec::with_capacity(group.len());
        for name in group {
            let Some(a) = axes.iter().position(|axis| axis.name == *name) else {
                return err(if axes.is_empty() {
                    format!("--zip `{text}`: `{name}` is not a --grid axis (there are none)")
                } else {
                    format!(
                        "--zip `{text}`: `{name}` is not a --grid axis (the axes: {})",
                        known()
                    )
                });
            };
            if let Some(other) = group_of[a].replace(g) {
                return err(if other == g {
                    format!("--zip `{text}`: `{name}` is named twice")
                } else {
                    format!(
                        "--zip `{text}`: `{name}` is in the group `{}` already",
                        groups[other].join(",")
                    )
                });
            }
            members.push(a);
        }
        let first = &axes[members[0]];
        if let Some(other) = members
            .iter()
            .map(|&a| &axes[a])
            .find(|a| a.values.len() != first.values.len())
        {
            return err(format!(
                "--zip `{text}`: zipped axes need the same number of values, but `{}` has {} \
                 and `{}` has {}",
                first.name,
                first.values.len(),
                other.name,
                other.values.len()
            ));
        }
        indices.push(members);
    }
    combine(axes, &indices)
}

/// The product of `axes`, the axes of each of `zipped` (indices into `axes`, disjoint) taken
/// as one: every combination of the units (a zipped group, or an axis in no group) in the
/// order of their first axis, the last unit varying fastest.
fn combine(axes: &[Axis], zipped: &[Vec<usize>]) -> Result<Vec<ParameterSet>, ParamError> {
    if axes.is_empty() {
        return Ok(Vec::new());
    }
    // For each axis, the unit it belongs to; the units in the order of their first axis.
    let mut unit_of = vec![usize::MAX; axes.len()];
    let mut lengths: Vec<usize> = Vec::new();
    for a in 0..axes.len() {
        if unit_of[a] != usize::MAX {
            continue;
        }
        let unit = lengths.len();
        match zipped.iter().find(|group| group.contains(&a)) {
            Some(group) => group.iter().for_each(|&b| unit_of[b] = unit),
            None => unit_of[a] = unit,
        }
        lengths.push(axes[a].values.len());
    }
    let total = checked_total(lengths.iter().copied(), "--grid")?;
    let mut at = vec![0; lengths.len()];
    let mut sets = Vec::with_capacity(total);
    for _ in 0..total {
        sets.push(ParameterSet {
            values: axes
                .iter()
                .zip(&unit_of)
                .map(|(axis, &unit)| (axis.name.clone(), axis.values[at[unit]].clone()))
                .collect(),
        });
        // The next combination: the last unit fastest.
        for unit in (0..at.len()).rev() {
            at[unit] += 1;
            if at[unit] < lengths[unit] {
                break;
            }
            at[unit] = 0;
        }
    }
    Ok(sets)
}

fn check_unique<'a>(names: impl Iterator<Item = &'a str>) -> Result<(), ParamError> {
    let mut seen = std::collections::HashSet::new();
    for name in names {
        if !seen.insert(name) {
            return err(format!("parameter `{name}` is given twice"));
        }
    }
    Ok(())
}

/// A distribution to sample a parameter from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    /// Uniform on `[a, b)`.
    Uniform(f64, f64),
    /// Uniform in the logarithm on `[a, b)`, `a, b > 0`.
    LogUniform(f64, f64),
    /// Normal with mean and standard deviation.
    Normal(f64, f64),
}

impl Distribution {
    /// The value at cumulative probability `u` in (0, 1).
    pub fn quantile(self, u: f64) -> f64 {
        match self {
            Self::Uniform(a, b) => {
                // `b - a` overflows to inf for a range like (-1e308, 1e308); the weighted sum
                // does not. Rounding may still reach `b`, which the half-open range excludes.
                let width = b - a;
                let x = if width.is_finite() {
                    a + u * width
                } else {
                    a * (1.0 - u) + b * u
                };
                if x >= b {
                    b.next_down().max(a)
                } else {
                    x.max(a)
                }
            }
            Self::LogUniform(a, b) => (a.ln() + u * (b.ln() - a.ln())).exp(),
            Self::Normal(mean, sd) => mean + sd * Normal::standard().inverse_cdf(u),
        }
    }
}

/// A `--dist` argument: a parameter and its distribution.
#[derive(Debug, Clone, PartialEq)]
pub struct Dist {
    /// `instance.variable`.
    pub name: String,
    /// Its distribution.
    pub distribution: Distribution,
}

/// Parses `NAME=uniform(a,b)`, `NAME=loguniform(a,b)` or `NAME=normal(mean,sd)`.
pub fn parse_dist(argument: &str) -> Result<Dist, ParamError> {
    let (name, spec) = split_assignment(argument)?;
    let usage = || {
        ParamError(format!(
            "`{argument}`: expected uniform(a,b), loguniform(a,b) or normal(mean,sd)"
        ))
    };
    let (kind, rest) = spec.split_once('(').ok_or_else(usage)?;
    let inner = rest.strip_suffix(')').ok_or_else(usage)?;
    let args: Vec<&str> = inner.split(',').collect();
    let [p, q] = args.as_slice() else {
        return Err(usage());
    };
    let p = parse_number(p, "the first argument", argument)?;
    let q = parse_number(q, "the second argument", argument)?;
    let distribution = match kind.trim() {
        "uniform" if p < q => Distribution::Uniform(p, q),
        "loguniform" if 0.0 < p && p < q => Distribution::LogUniform(p, q),
        "normal" if q > 0.0 => Distribution::Normal(p, q),
        "uniform" | "loguniform" | "normal" => {
            return err(format!(
                "`{argument}`: needs a < b (and a > 0 for loguniform, sd > 0 for normal)"
            ));
        }
        _ => return Err(usage()),
    };
    Ok(Dist { name, distribution })
}

/// The largest `f64` below 1: a cumulative probability stays in (0, 1), where every quantile is
/// finite.
const BELOW_ONE: f64 = 1.0 - f64::EPSILON / 2.0;

/// `n` samples of the distributions, seeded; Latin hypercube if `lhs`.
pub fn samples(
    dists: &[Dist],
    n: usize,
    seed: u64,
    lhs: bool,
) -> Result<Vec<ParameterSet>, ParamError> {
    check_unique(dists.iter().map(|d| d.name.as_str()))?;
    check_count(n, "--samples")?;
    if dists.is_empty() {
        return Ok(Vec::new());
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // u[d][i]: the cumulative probability of sample i of parameter d.
    let mut u = vec![vec![0.0; n]; dists.len()];
    for column in &mut u {
        if lhs {
            let mut permutation: Vec<usize> = (0..n).collect();
            permutation.shuffle(&mut rng);
            for (value, stratum) in column.iter_mut().zip(&permutation) {
                let within: f64 = rng.sample(Open01);
                // Below 1 also where `n - 1 + within` rounds up to `n`.
                *value = ((*stratum as f64 + within) / n as f64).min(BELOW_ONE);
            }
        } else {
            for value in column.iter_mut() {
                *value = rng.sample(Open01);
            }
        }
    }
    Ok((0..n)
        .map(|i| ParameterSet {
            values: dists
                .iter()
                .zip(&u)
                .map(|(d, column)| {
                    (
                        d.name.clone(),
                        number_text(d.distribution.quantile(column[i])),
                    )
                })
                .collect(),
        })
        .collect())
}

/// Reads a CSV file of parameter sets: a header of `instance.variable` names, one set per row.
pub fn read_sets(path: &Path) -> Result<Vec<ParameterSet>, ParamError> {
    let file = path.display();
    let data = std::fs::read(path).map_err(|e| ParamError(format!("{file}: {e}")))?;
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(&data[..]);
    let names: Vec<String> = reader
        .headers()
        .map_err(|e| ParamError(format!("{file}: {e}")))?
        .iter()
        .map(str::to_owned)
        .collect();
    if names.is_empty() || names.iter().any(String::is_empty) {
        return err(format!("{file}:1: the header must name every column"));
    }
    check_unique(names.iter().map(String::as_str))
        .map_err(|e| ParamError(format!("{file}:1: {e}")))?;
    let mut sets = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| ParamError(format!("{file}: {e}")))?;
        let line = line_of(&data, &record).unwrap_or(0);
        if record.iter().any(str::is_empty) {
            return err(format!("{file}:{line}: an empty value"));
        }
        if sets.len() == MAX_SETS {
            return err(format!(
                "{file}:{line}: more than the limit of {MAX_SETS} parameter sets"
            ));
        }
        sets.push(ParameterSet {
            values: names
                .iter()
                .cloned()
                .zip(record.iter().map(str::to_owned))
                .collect(),
        });
    }
    if sets.is_empty() {
        return err(format!("{file}: no parameter sets (only a header)"));
    }
    Ok(sets)
}

/// The line of the `k`-th set (0-based) of the `--sets` file at `path`, for a message about it
/// (blank lines and quoted line breaks make it other than `k + 2`).
pub fn line_of_set(path: &Path, k: usize) -> Option<u64> {
    let data = std::fs::read(path).ok()?;
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(&data[..]);
    let record = reader.records().nth(k)?.ok()?;
    line_of(&data, &record)
}

/// The line a record of the CSV text `data` starts on: from the record's byte offset, past the
/// blank lines it was read across (the reader's own line count does not advance over the blank
/// lines it skips, and the offset is where its reading began).
fn line_of(data: &[u8], record: &csv::StringRecord) -> Option<u64> {
    let mut at = usize::try_from(record.position()?.byte()).ok()?;
    while matches!(data.get(at), Some(b'\n' | b'\r')) {
        at += 1;
    }
    let newlines = data.get(..at)?.iter().filter(|&&b| b == b'\n').count();
    Some(newlines as u64 + 1)
}

/// Every combination of one set from each non-empty group (the last group varying fastest).
pub fn product(groups: Vec<Vec<ParameterSet>>) -> Result<Vec<ParameterSet>, ParamError> {
    let groups: Vec<Vec<ParameterSet>> = groups.into_iter().filter(|g| !g.is_empty()).collect();
    let names: Vec<&str> = groups
        .iter()
        .flat_map(|g| g[0].values.iter().map(|(n, _)| n.as_str()))
        .collect();
    check_unique(names.into_iter())?;
    checked_total(groups.iter().map(Vec::len), "grid x samples x sets")?;
    let mut sets = vec![ParameterSet { values: Vec::new() }];
    for group in &groups {
        let mut next = Vec::with_capacity(sets.len() * group.len());
        for set in &sets {
            for other in group {
                let mut values = set.values.clone();
                values.extend(other.values.iter().cloned());
                next.push(ParameterSet { values });
            }
        }
        sets = next;
    }
    Ok(sets)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(argument: &str) -> Axis {
        parse_axis(argument).unwrap()
    }

    fn rows(sets: &[ParameterSet]) -> Vec<Vec<&str>> {
        sets.iter()
            .map(|s| s.values.iter().map(|(_, v)| v.as_str()).collect())
            .collect()
    }

    #[test]
    fn a_zipped_group_moves_together_and_the_other_axes_combine_with_it() {
        let axes = [
            axis("plant.payload.m=0,5"),
            axis("controller.mu[1]=1,2,4"),
            axis("controller.mu[2]=10,20,40"),
        ];
        let group = parse_zip("controller.mu[1], controller.mu[2]").unwrap();
        let sets = grid_zipped(&axes, &[group]).unwrap();
        assert_eq!(
            rows(&sets),
            [
                ["0", "1", "10"],
                ["0", "2", "20"],
                ["0", "4", "40"],
                ["5", "1", "10"],
                ["5", "2", "20"],
                ["5", "4", "40"],
            ]
        );
        let names: Vec<&str> = sets[0].values.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            ["plant.payload.m", "controller.mu[1]", "controller.mu[2]"]
        );
        // A group placed where its first axis is: here before the payload, whose axis is
        // between the two zipped ones; the values stay in the order of the axes.
        let axes = [axis("a.x=1,2"), axis("b.m=0,5,9"), axis("c.y=10,20")];
        let sets = grid_zipped(&axes, &[vec!["a.x".into(), "c.y".into()]]).unwrap();
        assert_eq!(
            rows(&sets),
            [
                ["1", "0", "10"],
                ["1", "5", "10"],
                ["1", "9", "10"],
                ["2", "0", "20"],
                ["2", "5", "20"],
                ["2", "9", "20"],
            ]
        );
    }

    #[test]
    fn groups_and_plain_zip_and_product_agree_where_they_mean_the_same() {
        let axes = [axis("a.x=1,2,3"), axis("b.y=4,5,6"), axis("c.z=7,8")];
        // No group: the product.
        assert_eq!(
            grid_zipped(&axes, &[]).unwrap(),
            grid(&axes, false).unwrap()
        );
        // One group of all axes of the same length: plain zip.
        let two = &axes[..2];
        let all = vec!["a.x".to_owned(), "b.y".to_owned()];
        assert_eq!(grid_zipped(two, &[all]).unwrap(), grid(two, true).unwrap());
        // Two groups: the product of two zipped pairs.
        let axes = [
            axis("a.x=1,2"),
            axis("b.y=3,4"),
            axis("c.z=5,6,7"),
            axis("d.w=8,9,10"),
        ];
        let groups = [parse_zip("a.x,b.y").unwrap(), parse_zip("c.z,d.w").unwrap()];
        let sets = grid_zipped(&axes, &groups).unwrap();
        assert_eq!(sets.len(), 2 * 3);
        assert_eq!(rows(&sets)[4], ["2", "4", "6", "9"]);
    }

    #[test]
    fn zip_errors_name_the_axes_and_their_lengths() {
        let axes = [
            axis("plant.payload.m=0,5"),
            axis("controller.mu[1]=1,2,4"),
            axis("controller.mu[2]=10,20"),
        ];
        let message = |group: &[&str]| {
            let group: Vec<String> = group.iter().map(|&n| n.to_owned()).collect();
            grid_zipped(&axes, &[group]).unwrap_err().0
        };
        let e = message(&["controller.mu[1]", "controller.mu[2]"]);
        assert!(
            e.contains("`controller.mu[1]` has 3") && e.contains("`controller.mu[2]` has 2"),
            "{e}"
        );
        assert!(
            e.starts_with("--zip `controller.mu[1],controller.mu[2]`"),
            "{e}"
        );
        let e = message(&["plant.payload.m", "controller.mu[3]"]);
        assert!(
            e.contains("`controller.mu[3]` is not a --grid axis")
                && e.contains("`plant.payload.m`, `controller.mu[1]`, `controller.mu[2]`"),
            "{e}"
        );
        let e = message(&["plant.payload.m", "plant.payload.m"]);
        assert!(e.contains("named twice"), "{e}");
        let groups = [
            parse_zip("plant.payload.m,controller.mu[2]").unwrap(),
            parse_zip("controller.mu[1],controller.mu[2]").unwrap(),
        ];
        let e = grid_zipped(&axes, &groups).unwrap_err().0;
        assert!(
            e.contains("`controller.mu[2]` is in the group `plant.payload.m,controller.mu[2]`"),
            "{e}"
        );
        let e = grid_zipped(&[], &[parse_zip("a.x,b.y").unwrap()])
            .unwrap_err()
            .0;
        assert!(
            e.contains("`a.x` is not a --grid axis (there are none)"),
            "{e}"
        );
    }

    #[test]
    fn zip_groups_are_split_at_commas_outside_brackets() {
        assert_eq!(parse_zip("a.K[1,2], b.y").unwrap(), ["a.K[1,2]", "b.y"]);
        assert_eq!(parse_zip("a.x,b.y,c.z").unwrap(), ["a.x", "b.y", "c.z"]);
        assert!(parse_zip("a.x").unwrap_err().0.contains("two or more"));
        assert!(parse_zip("a.x,,b.y").unwrap_err().0.contains("`a.x,,b.y`"));
        assert!(parse_zip("").is_err());
    }
}
