//! Recording results: which variables, read how (one batched get per component and type), and
//! where to (CSV file or memory).

use std::fs::File;
use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use model_description::{BaseType, Causality};

use crate::error::{RecordError, StepError};
use crate::output::{Inputs, ResultFile};
use crate::system::{NonFinite, System};

/// Receives the system after initialization and after every tick.
pub trait Recorder {
    /// Called once after initialization, before the first [`Recorder::record`].
    fn start(&mut self, system: &mut System) -> Result<(), RecordError> {
        let _ = system;
        Ok(())
    }

    /// Called at tick 0 (after initialization) and after every tick.
    fn record(&mut self, system: &mut System, tick: u64) -> Result<(), RecordError>;

    /// Called when a component ended the simulation (`fmi2Terminated`, FMI 3.0
    /// `terminateSimulation`) and the run ends at `tick`, after [`Recorder::record`] was called
    /// for that tick, while the system's values are still those of `tick`: it is the run's last
    /// communication point, so a recorder that skipped it (one that records every n-th tick)
    /// takes it now. At most once per run. Not called when the values moved on (a component
    /// refused the step from `tick` after others of the system had taken it): the last row is
    /// then the last one taken.
    fn end_early(&mut self, system: &mut System, tick: u64) -> Result<(), RecordError> {
        let _ = (system, tick);
        Ok(())
    }

    /// Called once at the end of the run, also when the run failed.
    fn finish(&mut self) -> Result<(), RecordError> {
        Ok(())
    }

    /// Called once after [`Recorder::finish`] when the run ended normally (it reached its stop
    /// time, or an FMU terminated the simulation): the results are complete. A file recorder
    /// moves its file into place here; it is never called after a failure or an interrupt.
    fn complete(&mut self) -> Result<(), RecordError> {
        Ok(())
    }

    /// Whether [`Recorder::record`] does anything; `false` lets a run step many ticks per loop
    /// without calling it.
    fn records(&self) -> bool {
        true
    }

    /// What writes the completed rows from another thread while the run is stuck in an FMU
    /// call (after an interrupt, before a second signal ends the process), for a recorder that
    /// holds rows back: none by default.
    fn flusher(&self) -> Option<RowFlusher> {
        None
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
    /// component. String variables are recorded as text, quoted as RFC 4180 says.
    pub variables: Vec<String>,
    /// Record every `every`-th tick (and always the last one); at least 1.
    pub every: u64,
}

impl Default for RecordOptions {
    fn default() -> Self {
        Self {
            variables: Vec::new(),
            every: 1,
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
pub(crate) enum Column {
    Real(usize, usize),
    Integer(usize, usize),
    Boolean(usize, usize),
    String(usize, usize),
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
    string_vrs: Vec<u32>,
    string: Vec<String>,
}

/// The chosen variables, resolved to value references, with their latest values: what every
/// recorder reads (CSV, memory, the sweep's metrics), one batched get per component and type.
#[derive(Debug, Default)]
pub(crate) struct Sampler {
    names: Vec<String>,
    columns: Vec<Column>,
    sampled: Vec<Sampled>,
    every: u64,
    /// Per column: whether a non-finite value was already reported (`NonFinite::Warn`).
    warned: Vec<bool>,
    /// Whether any column is a String one.
    has_text: bool,
    /// The tick of the last row taken.
    taken: Option<u64>,
}

impl Sampler {
    pub(crate) fn new(system: &System, options: &RecordOptions) -> Result<Self, RecordError> {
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
                    BaseType::String => {
                        sampled.string_vrs.push(info.vr);
                        Column::String(slot, sampled.string_vrs.len() - 1)
                    }
                };
                sampler.columns.push(column);
                sampler.names.push(name);
            }
            sampled.real = vec![0.0; sampled.real_vrs.len()];
            sampled.integer = vec![0; sampled.integer_vrs.len()];
            sampled.boolean = vec![false; sampled.boolean_vrs.len()];
            sampled.string = vec![String::new(); sampled.string_vrs.len()];
            sampler.sampled.push(sampled);
        }
        if let Some(unused) = used.iter().position(|used| !used) {
            return Err(RecordError::NoMatch(options.variables[unused].clone()));
        }
        sampler.has_text = sampler
            .columns
            .iter()
            .any(|c| matches!(c, Column::String(..)));
        Ok(sampler)
    }

    /// The row of the tick a run ended early at, unless it was taken already.
    fn wants_end(&self, tick: u64) -> bool {
        self.taken != Some(tick)
    }

    /// Every `every`-th tick, and the stop time (the end of a run a component ended early is
    /// taken by [`Recorder::end_early`]).
    fn wants(&self, system: &System, tick: u64) -> bool {
        tick.is_multiple_of(self.every) || tick == system.clock().steps
    }

    /// Reads the components whose time is the system time; the others keep their last values.
    /// Reads the latest values of the components whose time is the system's at `tick`.
    pub(crate) fn refresh(&mut self, system: &mut System, tick: u64) -> Result<(), RecordError> {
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
            if result.is_ok() && !sampled.string_vrs.is_empty() {
                result = slave.get_string(&sampled.string_vrs, &mut sampled.string);
            }
            result.map_err(|e| RecordError::Step(system.fmi_error(c, tick, e)))?;
        }
        Ok(())
    }

    /// The column of the variable named `name` (`instance.variable`), if it was chosen.
    pub(crate) fn column(&self, name: &str) -> Option<Column> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(self.columns[k])
    }

    /// [`Sampler::refresh`], then the check that no recorded Real is NaN or infinite (as the
    /// system's [`NonFinite`] mode says): a recorded output that is connected nowhere is checked
    /// here, so that a NaN never reaches the results silently (connected ones are checked by the
    /// system every step).
    fn refresh_checked(&mut self, system: &mut System, tick: u64) -> Result<(), RecordError> {
        self.refresh(system, tick)?;
        if system.on_non_finite() != NonFinite::Ignore
            && self
                .sampled
                .iter()
                .any(|s| s.real.iter().any(|x| !x.is_finite()))
        {
            self.non_finite(system, tick)?;
        }
        Ok(())
    }

    #[cold]
    fn non_finite(&mut self, system: &System, tick: u64) -> Result<(), StepError> {
        self.warned.resize(self.columns.len(), false);
        let time = system.clock().time(tick);
        for (k, column) in self.columns.iter().enumerate() {
            let Column::Real(s, i) = *column else {
                continue;
            };
            let value = self.sampled[s].real[i];
            if value.is_finite() {
                continue;
            }
            let name = &self.names[k];
            let (component, variable) = name.split_once('.').unwrap_or(("", name));
            if system.on_non_finite() == NonFinite::Error {
                return Err(StepError::NonFinite {
                    component: component.to_owned(),
                    variable: variable.to_owned(),
                    time,
                    value,
                });
            }
            if !std::mem::replace(&mut self.warned[k], true)
                && let Some(slave) = system.slave(self.sampled[s].component)
            {
                let message = format!(
                    "t = {time}: recorded output `{name}` is {value}; going on (--on-non-finite warn)"
                );
                slave.log_sink().log(
                    slave.name(),
                    fmi2_import::fmi2Status::fmi2Warning,
                    "non-finite",
                    &message,
                );
            }
        }
        Ok(())
    }

    /// The latest text of a String `column`; `None` for the other types.
    pub(crate) fn text(&self, column: Column) -> Option<&str> {
        match column {
            Column::String(s, i) => Some(&self.sampled[s].string[i]),
            _ => None,
        }
    }

    /// The latest value of `column` as a number (Strings: NaN).
    pub(crate) fn value(&self, column: Column) -> f64 {
        match column {
            Column::Real(s, i) => self.sampled[s].real[i],
            Column::Integer(s, i) => f64::from(self.sampled[s].integer[i]),
            Column::Boolean(s, i) => f64::from(u8::from(self.sampled[s].boolean[i])),
            // Text has no number: NaN in a `MemoryRecorder` (the CSV file has the text).
            Column::String(..) => f64::NAN,
        }
    }
}

/// Writes `time,instance.variable,...` rows to a CSV file: full precision (shortest round-trip
/// form), integers and booleans (0/1) as numbers.
///
/// The rows go to `<path>.partial` (see [`crate::output`]), locked against a second run, and are
/// handed to the operating system whole, at the latest [`FLUSH_INTERVAL`] after they were
/// completed (a `write` per row would cost more than the step of a fast system: a few
/// microseconds per call on a virtual machine). Every path the process can still run code on
/// writes the pending rows: the end of the run (also after an FMU error or an interrupt), a
/// panic (on drop), a call timeout and an FMU's `exit()` (through a [`RowFlusher`], see
/// [`Simulation::set_abort_hook`](crate::Simulation::set_abort_hook)). A process killed
/// outright (an FMU that crashes it, SIGKILL, a second Ctrl-C) loses at most the rows of the
/// last [`FLUSH_INTERVAL`]; the file always holds whole rows. Only [`Recorder::complete`],
/// called when the run ended normally, renames the file to `path`.
#[derive(Debug)]
pub struct CsvRecorder {
    target: PathBuf,
    partial: PathBuf,
    /// `None` once committed.
    file: Option<ResultFile>,
    /// Completed rows not yet written, shared with the [`RowFlusher`]s.
    pending: Arc<Mutex<Pending>>,
    last_write: Instant,
    options: RecordOptions,
    sampler: Sampler,
    rows: u64,
    /// One row is formatted here; reserved in `start` for the longest possible row, so
    /// recording does not allocate.
    line: Vec<u8>,
}

/// Completed rows are written at the latest this long after they were completed.
pub const FLUSH_INTERVAL: Duration = Duration::from_millis(1);

/// Pending bytes that trigger a write whatever the time.
const PENDING_BYTES: usize = 64 * 1024;

/// Rows completed but not written yet, and the file they go to.
#[derive(Debug)]
struct Pending {
    file: Option<File>,
    bytes: Vec<u8>,
    /// Rows on disk (written).
    written: u64,
    /// Bytes on disk: the header and the whole rows written.
    on_disk: u64,
    /// Rows in `bytes`.
    waiting: u64,
}

impl Pending {
    fn write_out(&mut self) -> std::io::Result<()> {
        if self.bytes.is_empty() {
            return Ok(());
        }
        let Some(file) = &mut self.file else {
            return Err(std::io::Error::other("the result file is already complete"));
        };
        // `write_all`, counting what went out: a full disk or a file-size limit can take part
        // of the bytes.
        let mut done = 0;
        let result = loop {
            if done == self.bytes.len() {
                break Ok(());
            }
            match file.write(&self.bytes[done..]) {
                Ok(0) => break Err(std::io::ErrorKind::WriteZero.into()),
                Ok(n) => done += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => break Err(e),
            }
        };
        match &result {
            Ok(()) => {
                self.written += self.waiting;
                self.on_disk += self.bytes.len() as u64;
            }
            // Keep the whole rows that made it and cut the file back after the last of them,
            // so that what is on disk still reads as a CSV file (best effort: the file system
            // already refused once).
            Err(_) => {
                let (whole, lines) = whole_lines(&self.bytes[..done]);
                // Nothing on disk yet: the first line is the header, not a row.
                let header = u64::from(self.on_disk == 0 && lines > 0);
                self.written += lines - header;
                self.on_disk += whole as u64;
                let _ = file.set_len(self.on_disk);
                let _ = file.seek(SeekFrom::Start(self.on_disk));
            }
        }
        self.bytes.clear();
        self.waiting = 0;
        result
    }
}

/// The length of the whole CSV lines at the start of `bytes` (which starts at a line's start),
/// and how many they are. A newline inside a quoted field (a String value, a quoted column name)
/// ends no line.
fn whole_lines(bytes: &[u8]) -> (usize, u64) {
    let (mut quoted, mut end, mut lines) = (false, 0, 0);
    for (i, &b) in bytes.iter().enumerate() {
        match b {
            // An escaped quote (`""`) toggles twice.
            b'"' => quoted = !quoted,
            b'\n' if !quoted => {
                end = i + 1;
                lines += 1;
            }
            _ => {}
        }
    }
    (end, lines)
}

fn lock(pending: &Mutex<Pending>) -> MutexGuard<'_, Pending> {
    pending
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Writes a [`CsvRecorder`]'s pending rows from anywhere (another thread, an exit hook), for an
/// end of the process that does not return through the run.
#[derive(Debug, Clone)]
pub struct RowFlusher {
    pending: Arc<Mutex<Pending>>,
    partial: PathBuf,
}

impl RowFlusher {
    /// The file the rows go to (the `.partial` file while the run lasts).
    pub fn path(&self) -> &Path {
        &self.partial
    }

    /// Writes the pending rows; returns the number of data rows on disk. Waits at most 100 ms
    /// for the recorder (which holds the rows only while it appends one), so it never hangs.
    pub fn flush(&self) -> std::io::Result<u64> {
        let deadline = Instant::now() + Duration::from_millis(100);
        loop {
            match self.pending.try_lock() {
                Ok(mut pending) => {
                    pending.write_out()?;
                    return Ok(pending.written);
                }
                Err(std::sync::TryLockError::Poisoned(poisoned)) => {
                    let mut pending = poisoned.into_inner();
                    pending.write_out()?;
                    return Ok(pending.written);
                }
                Err(std::sync::TryLockError::WouldBlock) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(1));
                }
                Err(std::sync::TryLockError::WouldBlock) => {
                    return Err(std::io::Error::other("the recorder is busy"));
                }
            }
        }
    }
}

/// Longest text of one CSV field: ryu's 24 characters for an f64 (an i32 needs 11), plus comma.
const FIELD_BYTES: usize = 25;

impl CsvRecorder {
    /// Opens `<path>.partial` (locked, truncated) for the rows; the variables are chosen in
    /// [`Recorder::start`].
    pub fn create(path: &Path, options: RecordOptions) -> Result<Self, RecordError> {
        Self::create_protecting(path, options, &Inputs::new())
    }

    /// As [`CsvRecorder::create`], refusing a `path` that is one of the run's `inputs` (the
    /// system file, an FMU) or lies inside an unpacked archive.
    pub fn create_protecting(
        path: &Path,
        options: RecordOptions,
        inputs: &Inputs,
    ) -> Result<Self, RecordError> {
        let file = ResultFile::create(path, inputs)?;
        let handle = file.try_clone()?;
        Ok(Self {
            target: path.to_path_buf(),
            partial: file.partial().to_path_buf(),
            file: Some(file),
            pending: Arc::new(Mutex::new(Pending {
                file: Some(handle),
                bytes: Vec::new(),
                written: 0,
                on_disk: 0,
                waiting: 0,
            })),
            last_write: Instant::now(),
            options,
            sampler: Sampler::default(),
            rows: 0,
            line: Vec::new(),
        })
    }

    /// The column headers after `time` (known after [`Recorder::start`]).
    pub fn columns(&self) -> &[String] {
        &self.sampler.names
    }

    /// Data rows completed so far (the header not counted); all of them are on disk once the
    /// run has returned.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Data rows on disk: [`CsvRecorder::rows`] unless writing failed (a full disk), which
    /// leaves the file at its last whole row.
    pub fn rows_on_disk(&self) -> u64 {
        lock(&self.pending).written
    }

    /// A handle that writes the pending rows from elsewhere (see [`RowFlusher`]).
    pub fn flusher(&self) -> RowFlusher {
        RowFlusher {
            pending: Arc::clone(&self.pending),
            partial: self.partial.clone(),
        }
    }

    /// Writes the pending rows now.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        let result = lock(&self.pending).write_out();
        self.last_write = Instant::now();
        result.map_err(|e| self.io(e))
    }

    /// Where the results go once complete.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Where the rows are until [`Recorder::complete`] (what a failed run leaves).
    pub fn partial(&self) -> &Path {
        &self.partial
    }

    /// Removes the `.partial` file of a run that holds no result (it never started), before
    /// the lock on it is released (see [`ResultFile::discard`]).
    pub fn discard(mut self) {
        if let Some(file) = self.file.take() {
            lock(&self.pending).file = None;
            file.discard();
        }
    }

    /// Whether [`Recorder::complete`] moved the file into place.
    pub fn is_complete(&self) -> bool {
        self.file.is_none()
    }

    /// The file the current rows are in: the target once complete, else the `.partial` file.
    pub fn current_path(&self) -> &Path {
        if self.is_complete() {
            &self.target
        } else {
            &self.partial
        }
    }

    fn io(&self, source: std::io::Error) -> RecordError {
        RecordError::Io {
            path: self.partial.clone(),
            source,
        }
    }

    /// Appends the line buffer (one whole row, or the header with `rows` = 0) to the pending
    /// bytes, and writes them if [`FLUSH_INTERVAL`] has passed since the last write or they fill
    /// the buffer.
    fn emit(&mut self, rows: u64) -> std::io::Result<()> {
        let mut pending = lock(&self.pending);
        if pending.bytes.len() + self.line.len() > pending.bytes.capacity() {
            pending.write_out()?;
        }
        pending.bytes.extend_from_slice(&self.line);
        pending.waiting += rows;
        self.line.clear();
        let now = Instant::now();
        if now.duration_since(self.last_write) >= FLUSH_INTERVAL {
            self.last_write = now;
            pending.write_out()?;
        }
        Ok(())
    }

    fn write_header(&mut self) -> std::io::Result<()> {
        self.line.clear();
        self.line.extend_from_slice(b"time");
        for name in &self.sampler.names {
            self.line.push(b',');
            if name.contains([',', '"', '\n', '\r']) {
                self.line.push(b'"');
                self.line
                    .extend_from_slice(name.replace('"', "\"\"").as_bytes());
                self.line.push(b'"');
            } else {
                self.line.extend_from_slice(name.as_bytes());
            }
        }
        self.line.push(b'\n');
        self.emit(0)
    }

    /// Formats one row into the line buffer (within its reserved capacity) and writes it.
    fn write_row(&mut self, time: f64) -> std::io::Result<()> {
        let mut number = ryu::Buffer::new();
        let mut integer = itoa::Buffer::new();
        self.line.clear();
        self.line.extend_from_slice(number.format(time).as_bytes());
        for &column in &self.sampler.columns {
            self.line.push(b',');
            match column {
                Column::Real(s, i) => {
                    let value = self.sampler.sampled[s].real[i];
                    self.line.extend_from_slice(number.format(value).as_bytes());
                }
                Column::Integer(s, i) => {
                    let value = self.sampler.sampled[s].integer[i];
                    self.line
                        .extend_from_slice(integer.format(value).as_bytes());
                }
                Column::Boolean(s, i) => {
                    let bit = if self.sampler.sampled[s].boolean[i] {
                        b'1'
                    } else {
                        b'0'
                    };
                    self.line.push(bit);
                }
                Column::String(s, i) => {
                    // Always quoted (RFC 4180), inner quotes doubled; text longer than the
                    // reserved field makes the line buffer grow.
                    let text = &self.sampler.sampled[s].string[i];
                    self.line.push(b'"');
                    for &byte in text.as_bytes() {
                        if byte == b'"' {
                            self.line.push(b'"');
                        }
                        self.line.push(byte);
                    }
                    self.line.push(b'"');
                }
            }
        }
        self.line.push(b'\n');
        self.emit(1)
    }
}

impl CsvRecorder {
    /// Writes the row of `tick`.
    fn take(&mut self, system: &mut System, tick: u64) -> Result<(), RecordError> {
        self.sampler.refresh_checked(system, tick)?;
        self.sampler.taken = Some(tick);
        self.write_row(system.clock().time(tick))
            .map_err(|e| self.io(e))?;
        self.rows += 1;
        Ok(())
    }
}

impl Recorder for CsvRecorder {
    fn flusher(&self) -> Option<RowFlusher> {
        Some(CsvRecorder::flusher(self))
    }

    fn start(&mut self, system: &mut System) -> Result<(), RecordError> {
        self.sampler = Sampler::new(system, &self.options)?;
        let header: usize = self.sampler.names.iter().map(|n| 2 * n.len() + 3).sum();
        let row = FIELD_BYTES * (self.sampler.columns.len() + 1) + 1;
        self.line = Vec::with_capacity(row.max(header + 5));
        {
            let mut pending = lock(&self.pending);
            pending.bytes = Vec::with_capacity(PENDING_BYTES.max(2 * self.line.capacity()));
        }
        let result = self
            .write_header()
            .and_then(|()| lock(&self.pending).write_out());
        result.map_err(|e| self.io(e))
    }

    fn record(&mut self, system: &mut System, tick: u64) -> Result<(), RecordError> {
        if !self.sampler.wants(system, tick) {
            return Ok(());
        }
        self.take(system, tick)
    }

    fn end_early(&mut self, system: &mut System, tick: u64) -> Result<(), RecordError> {
        if !self.sampler.wants_end(tick) {
            return Ok(());
        }
        self.take(system, tick)
    }

    fn finish(&mut self) -> Result<(), RecordError> {
        self.flush()
    }

    fn complete(&mut self) -> Result<(), RecordError> {
        self.flush()?;
        match self.file.take() {
            Some(file) => {
                lock(&self.pending).file = None;
                file.commit()?;
                Ok(())
            }
            None => Ok(()),
        }
    }
}

impl Drop for CsvRecorder {
    /// Writes the pending rows (a panic or an early return must not lose them); the file stays
    /// `.partial` unless [`Recorder::complete`] was called.
    fn drop(&mut self) {
        // Nowhere to report a failure from a drop; `finish` reports it on the normal paths.
        let _ = lock(&self.pending).write_out();
    }
}

/// Keeps the recorded rows in memory (tests, sweeps): `times[k]` and `rows[k][column]`, with
/// integers and booleans converted to `f64` and String columns NaN.
#[derive(Debug, Default)]
pub struct MemoryRecorder {
    options: RecordOptions,
    sampler: Sampler,
    /// Time of each row.
    pub times: Vec<f64>,
    /// Values of each row, one per column (String columns NaN: their text is in `texts`).
    pub rows: Vec<Vec<f64>>,
    /// The String columns' text of each row, in column order (empty without String columns).
    pub texts: Vec<Vec<String>>,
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

    /// The positions in [`MemoryRecorder::columns`] of the String columns, in order: the
    /// `k`-th of them is the `k`-th text of each row of [`MemoryRecorder::texts`].
    pub fn text_columns(&self) -> Vec<usize> {
        (0..self.sampler.columns.len())
            .filter(|&c| matches!(self.sampler.columns[c], Column::String(..)))
            .collect()
    }

    /// The recorded text of String column `name`.
    pub fn text_series(&self, name: &str) -> Option<Vec<String>> {
        let column = self.sampler.names.iter().position(|n| n == name)?;
        let k = self.text_columns().iter().position(|&c| c == column)?;
        Some(self.texts.iter().map(|row| row[k].clone()).collect())
    }
}

impl Recorder for MemoryRecorder {
    fn start(&mut self, system: &mut System) -> Result<(), RecordError> {
        self.sampler = Sampler::new(system, &self.options)?;
        // A run of 2^50 steps would fill the memory row by row until the allocator aborts the
        // process (an embedding's interpreter with it): known now, so refused now.
        let steps = system.clock().steps;
        let rows = steps / self.sampler.every + 2;
        let columns = self.sampler.columns.len();
        let needed = rows.saturating_mul(row_bytes(columns));
        if let Some(available) = crate::memory::available()
            && needed > available
        {
            return Err(RecordError::TooLarge {
                rows,
                columns,
                needed,
                available,
            });
        }
        Ok(())
    }

    fn record(&mut self, system: &mut System, tick: u64) -> Result<(), RecordError> {
        if !self.sampler.wants(system, tick) {
            return Ok(());
        }
        self.take(system, tick)
    }

    fn end_early(&mut self, system: &mut System, tick: u64) -> Result<(), RecordError> {
        if !self.sampler.wants_end(tick) {
            return Ok(());
        }
        self.take(system, tick)
    }
}

impl MemoryRecorder {
    /// Keeps the row of `tick`. Memory that cannot be had (under a process memory limit) is an
    /// error, not an abort.
    fn take(&mut self, system: &mut System, tick: u64) -> Result<(), RecordError> {
        self.sampler.refresh_checked(system, tick)?;
        self.sampler.taken = Some(tick);
        let columns = self.sampler.columns.len();
        let out_of_memory = |rows: usize| RecordError::OutOfMemory { rows, columns };
        let mut row = Vec::new();
        if row.try_reserve_exact(columns).is_err()
            || self.rows.try_reserve(1).is_err()
            || self.times.try_reserve(1).is_err()
            || (self.sampler.has_text && self.texts.try_reserve(1).is_err())
        {
            return Err(out_of_memory(self.rows.len()));
        }
        self.times.push(system.clock().time(tick));
        row.extend(
            self.sampler
                .columns
                .iter()
                .map(|&column| self.sampler.value(column)),
        );
        self.rows.push(row);
        if self.sampler.has_text {
            let texts = self
                .sampler
                .columns
                .iter()
                .filter_map(|&column| self.sampler.text(column).map(str::to_owned))
                .collect();
            self.texts.push(texts);
        }
        Ok(())
    }
}

/// The memory one recorded row of `columns` values takes: its time, its vector and the
/// allocator's header for it.
fn row_bytes(columns: usize) -> u64 {
    (8 + 24 + 16 + 8 * columns) as u64
}

#[cfg(test)]
mod tests {
    use super::{matches, whole_lines};

    #[test]
    fn a_cut_after_a_refused_write_ends_at_a_whole_row_not_inside_a_quoted_field() {
        // A String value holding a line break is quoted; that break ends no row.
        let rows = b"time,\"a.s\"\n0.0,\"two\nlines\"\n0.1,\"say \"\"hi\"\"\"\n0.2,\"cut";
        let (end, lines) = whole_lines(rows);
        assert_eq!(
            &rows[..end],
            b"time,\"a.s\"\n0.0,\"two\nlines\"\n0.1,\"say \"\"hi\"\"\"\n"
        );
        assert_eq!(lines, 3);
        // Cut inside the quoted line break: only the header is whole.
        let (end, lines) = whole_lines(&rows[..20]);
        assert_eq!((end, lines), (11, 1));
        assert_eq!(whole_lines(b"0.0,1"), (0, 0));
    }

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
