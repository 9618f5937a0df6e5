//! Recording results: which variables, read how (one batched get per component and type), and
//! where to (CSV file or memory).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use model_description::{BaseType, Causality};

use crate::error::RecordError;
use crate::system::System;

/// Receives the system after initialization and after every tick.
pub trait Recorder {
    /// Called once after initialization, before the first [`Recorder::record`].
    fn start(&mut self, system: &mut System) -> Result<(), RecordError> {
        let _ = system;
        Ok(())
    }

    /// Called at tick 0 (after initialization) and after every tick.
    fn record(&mut self, system: &mut System, tick: u64) -> Result<(), RecordError>;

    /// Called once at the end of the run, also when the run failed.
    fn finish(&mut self) -> Result<(), RecordError> {
        Ok(())
    }

    /// Whether [`Recorder::record`] does anything; `false` lets a run step many ticks per loop
    /// without calling it.
    fn records(&self) -> bool {
        true
    }
}

/// Records nothing (for benchmarks and runs that only need the final state).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoRecorder;

impl Recorder for NoRecorder {
    fn record(&mut self, _system: &mut System, _tick: u64) -> Result<(), RecordError> {
        Ok(())
    }

    fn records(&self) -> bool {
        false
    }
}

/// Which variables to record and how often.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordOptions {
    /// `instance.variable` patterns (`*` matches any text); empty = every output of every
    /// component. String variables are never recorded.
    pub variables: Vec<String>,
    /// Record every `every`-th tick (and always the last one); at least 1.
    pub every: u64,
    /// Flush the CSV file every this many rows.
    pub flush_rows: u64,
}

impl Default for RecordOptions {
    fn default() -> Self {
        Self {
            variables: Vec::new(),
            every: 1,
            flush_rows: 256,
        }
    }
}

/// `*` glob match of `text` against `pattern`.
pub fn matches(pattern: &str, text: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    if parts.len() == 1 {
        return pattern == text;
    }
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !text.starts_with(first) || text.len() < first.len() + last.len() || !text.ends_with(last) {
        return false;
    }
    let mut rest = &text[first.len()..text.len() - last.len()];
    for part in &parts[1..parts.len() - 1] {
        match rest.find(part) {
            Some(at) => rest = &rest[at + part.len()..],
            None => return false,
        }
    }
    true
}

#[derive(Debug, Clone, Copy)]
enum Column {
    Real(usize, usize),
    Integer(usize, usize),
    Boolean(usize, usize),
}

#[derive(Debug, Default)]
struct Sampled {
    component: usize,
    real_vrs: Vec<u32>,
    real: Vec<f64>,
    integer_vrs: Vec<u32>,
    integer: Vec<i32>,
    boolean_vrs: Vec<u32>,
    boolean: Vec<bool>,
}

/// The chosen variables, resolved to value references, with their latest values.
#[derive(Debug, Default)]
struct Sampler {
    names: Vec<String>,
    columns: Vec<Column>,
    sampled: Vec<Sampled>,
    every: u64,
}

impl Sampler {
    fn new(system: &System, options: &RecordOptions) -> Result<Self, RecordError> {
        let mut sampler = Sampler {
            every: options.every.max(1),
            ..Sampler::default()
        };
        let mut used = vec![false; options.variables.len()];
        for component in 0..system.len() {
            let Some(slave) = system.slave(component) else {
                continue;
            };
            let mut sampled = Sampled {
                component,
                ..Sampled::default()
            };
            let slot = sampler.sampled.len();
            for (variable, info) in slave.fmu().variables() {
                let name = format!("{}.{}", slave.name(), variable.name);
                let chosen = if options.variables.is_empty() {
                    info.causality == Causality::Output
                } else {
                    let mut any = false;
                    for (pattern, used) in options.variables.iter().zip(used.iter_mut()) {
                        if matches(pattern, &name) {
                            *used = true;
                            any = true;
                        }
                    }
                    any
                };
                if !chosen {
                    continue;
                }
                let column = match info.base_type {
                    BaseType::Real => {
                        sampled.real_vrs.push(info.vr);
                        Column::Real(slot, sampled.real_vrs.len() - 1)
                    }
                    BaseType::Integer => {
                        sampled.integer_vrs.push(info.vr);
                        Column::Integer(slot, sampled.integer_vrs.len() - 1)
                    }
                    BaseType::Boolean => {
                        sampled.boolean_vrs.push(info.vr);
                        Column::Boolean(slot, sampled.boolean_vrs.len() - 1)
                    }
                    BaseType::String => continue,
                };
                sampler.columns.push(column);
                sampler.names.push(name);
            }
            sampled.real = vec![0.0; sampled.real_vrs.len()];
            sampled.integer = vec![0; sampled.integer_vrs.len()];
            sampled.boolean = vec![false; sampled.boolean_vrs.len()];
            sampler.sampled.push(sampled);
        }
        if let Some(unused) = used.iter().position(|used| !used) {
            return Err(RecordError::NoMatch(options.variables[unused].clone()));
        }
        Ok(sampler)
    }

    fn wants(&self, system: &System, tick: u64) -> bool {
        tick.is_multiple_of(self.every) || tick == system.clock().steps
    }

    /// Reads the components whose time is the system time; the others keep their last values.
    fn refresh(&mut self, system: &mut System, tick: u64) -> Result<(), RecordError> {
        for sampled in &mut self.sampled {
            let c = sampled.component;
            if !system.is_synchronized(c, tick) {
                continue;
            }
            let Some(slave) = system.slave_mut(c) else {
                continue;
            };
            let mut result = Ok(());
            if !sampled.real_vrs.is_empty() {
                result = slave.get_real(&sampled.real_vrs, &mut sampled.real);
            }
            if result.is_ok() && !sampled.integer_vrs.is_empty() {
                result = slave.get_integer(&sampled.integer_vrs, &mut sampled.integer);
            }
            if result.is_ok() && !sampled.boolean_vrs.is_empty() {
                result = slave.get_boolean(&sampled.boolean_vrs, &mut sampled.boolean);
            }
            result.map_err(|e| RecordError::Step(system.fmi_error(c, tick, e)))?;
        }
        Ok(())
    }

    fn value(&self, column: Column) -> f64 {
        match column {
            Column::Real(s, i) => self.sampled[s].real[i],
            Column::Integer(s, i) => f64::from(self.sampled[s].integer[i]),
            Column::Boolean(s, i) => f64::from(u8::from(self.sampled[s].boolean[i])),
        }
    }
}

/// Writes `time,instance.variable,...` rows to a CSV file: full precision (shortest round-trip
/// form), integers and booleans (0/1) as numbers, flushed every few rows, at the end and when
/// the run fails, so the rows up to an error stay on disk.
#[derive(Debug)]
pub struct CsvRecorder {
    path: PathBuf,
    out: BufWriter<File>,
    options: RecordOptions,
    sampler: Sampler,
    rows_since_flush: u64,
    /// One row is formatted here and written with a single call; reserved in `start` for the
    /// longest possible row, so recording does not allocate.
    line: Vec<u8>,
}

/// Longest text of one CSV field: ryu's 24 characters for an f64 (an i32 needs 11), plus comma.
const FIELD_BYTES: usize = 25;

impl CsvRecorder {
    /// Creates (truncates) the file; the variables are chosen in [`Recorder::start`].
    pub fn create(path: &Path, options: RecordOptions) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(|source| RecordError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Self {
            path: path.to_path_buf(),
            out: BufWriter::new(file),
            options,
            sampler: Sampler::default(),
            rows_since_flush: 0,
            line: Vec::new(),
        })
    }

    /// The column headers after `time` (known after [`Recorder::start`]).
    pub fn columns(&self) -> &[String] {
        &self.sampler.names
    }

    fn io(&self, source: std::io::Error) -> RecordError {
        RecordError::Io {
            path: self.path.clone(),
            source,
        }
    }

    fn write_header(&mut self) -> std::io::Result<()> {
        self.out.write_all(b"time")?;
        for name in &self.sampler.names {
            self.out.write_all(b",")?;
            if name.contains([',', '"', '\n', '\r']) {
                write!(self.out, "\"{}\"", name.replace('"', "\"\""))?;
            } else {
                self.out.write_all(name.as_bytes())?;
            }
        }
        self.out.write_all(b"\n")
    }

    fn write_row(&mut self, time: f64) -> std::io::Result<()> {
        let mut number = ryu::Buffer::new();
        self.out.write_all(number.format(time).as_bytes())?;
        for &column in &self.sampler.columns {
            self.out.write_all(b",")?;
            match column {
                Column::Real(s, i) => {
                    let value = self.sampler.sampled[s].real[i];
                    self.out.write_all(number.format(value).as_bytes())?;
                }
                Column::Integer(s, i) => {
                    write!(self.out, "{}", self.sampler.sampled[s].integer[i])?;
                }
                Column::Boolean(s, i) => {
                    let bit: &[u8] = if self.sampler.sampled[s].boolean[i] {
                        b"1"
                    } else {
                        b"0"
                    };
                    self.out.write_all(bit)?;
                }
            }
        }
        self.out.write_all(b"\n")
    }
}

impl Recorder for CsvRecorder {
    fn start(&mut self, system: &mut System) -> Result<(), RecordError> {
        self.sampler = Sampler::new(system, &self.options)?;
        self.line = Vec::with_capacity(FIELD_BYTES * (self.sampler.columns.len() + 1) + 1);
        self.write_header().map_err(|e| self.io(e))
    }

    fn record(&mut self, system: &mut System, tick: u64) -> Result<(), RecordError> {
        if !self.sampler.wants(system, tick) {
            return Ok(());
        }
        self.sampler.refresh(system, tick)?;
        self.write_row(system.clock().time(tick))
            .map_err(|e| self.io(e))?;
        self.rows_since_flush += 1;
        if self.rows_since_flush >= self.options.flush_rows.max(1) {
            self.rows_since_flush = 0;
            self.out.flush().map_err(|e| self.io(e))?;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), RecordError> {
        self.out.flush().map_err(|e| self.io(e))
    }
}

/// Keeps the recorded rows in memory (tests, sweeps): `times[k]` and `rows[k][column]`, with
/// integers and booleans converted to `f64`.
#[derive(Debug, Default)]
pub struct MemoryRecorder {
    options: RecordOptions,
    sampler: Sampler,
    /// Time of each row.
    pub times: Vec<f64>,
    /// Values of each row, one per column.
    pub rows: Vec<Vec<f64>>,
}

impl MemoryRecorder {
    /// A recorder of the variables chosen by `options`.
    pub fn new(options: RecordOptions) -> Self {
        Self {
            options,
            ..Self::default()
        }
    }

    /// Column names (`instance.variable`), known after [`Recorder::start`].
    pub fn columns(&self) -> &[String] {
        &self.sampler.names
    }

    /// The recorded series of column `name`.
    pub fn series(&self, name: &str) -> Option<Vec<f64>> {
        let column = self.sampler.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|row| row[column]).collect())
    }
}

impl Recorder for MemoryRecorder {
    fn start(&mut self, system: &mut System) -> Result<(), RecordError> {
        self.sampler = Sampler::new(system, &self.options)?;
        Ok(())
    }

    fn record(&mut self, system: &mut System, tick: u64) -> Result<(), RecordError> {
        if !self.sampler.wants(system, tick) {
            return Ok(());
        }
        self.sampler.refresh(system, tick)?;
        self.times.push(system.clock().time(tick));
        let row = self
            .sampler
            .columns
            .iter()
            .map(|&column| self.sampler.value(column))
            .collect();
        self.rows.push(row);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::matches;

    #[test]
    fn glob() {
        assert!(matches("a.y", "a.y"));
        assert!(!matches("a.y", "a.yy"));
        assert!(matches("a.*", "a.y"));
        assert!(matches("*.y", "gain.y"));
        assert!(matches("*", "anything"));
        assert!(matches("g*n.*y", "gain.xy"));
        assert!(!matches("g*n.*y", "gain.yx"));
        assert!(!matches("ab*ba", "aba"));
    }
}
