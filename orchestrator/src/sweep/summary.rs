//! The summary table: one row per finished run.
//!
//! Columns: `run` (the index of the set in the sweep's list, from 0), one column per parameter
//! (the value as text, as passed to the run), `status` (`ok`, `terminated`, `failed`), one
//! column per metric (labelled `max_abs(controller.error[1])`; `NaN` for a failed run),
//! `seconds` (the run's own wall-clock time) and `error` (the failure or termination message).
//!
//! Each row is written and flushed as its run ends, so an interrupted sweep keeps every finished
//! run; `--resume` reads the file back ([`finished`]) and skips the sets that have a row.

use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::path::{Path, PathBuf};

use super::{ParameterSet, RunOutcome};

/// A summary-file error, naming the file.
#[derive(Debug, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct SummaryError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong.
    pub message: String,
}

fn error(path: &Path, message: impl Into<String>) -> SummaryError {
    SummaryError {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// The header of a summary with these parameters and metric labels.
pub fn header(parameters: &[String], metrics: &[String]) -> Vec<String> {
    let mut columns = vec!["run".to_owned()];
    columns.extend(parameters.iter().cloned());
    columns.push("status".to_owned());
    columns.extend(metrics.iter().cloned());
    columns.push("seconds".to_owned());
    columns.push("error".to_owned());
    columns
}

/// Writes summary rows, each flushed at once.
#[derive(Debug)]
pub struct SummaryWriter {
    path: PathBuf,
    writer: csv::Writer<File>,
    parameters: usize,
}

impl SummaryWriter {
    /// Creates `path` with the header (truncating it), or with `append` adds to an existing
    /// summary whose header must be exactly this one.
    pub fn open(
        path: &Path,
        parameters: &[String],
        metrics: &[String],
        append: bool,
    ) -> Result<Self, SummaryError> {
        let columns = header(parameters, metrics);
        let io = |e: std::io::Error| error(path, e.to_string());
        let existing = append && path.exists() && std::fs::metadata(path).map_err(io)?.len() > 0;
        if existing {
            let mut reader =
                csv::Reader::from_path(path).map_err(|e| error(path, e.to_string()))?;
            let found: Vec<String> = reader
                .headers()
                .map_err(|e| error(path, e.to_string()))?
                .iter()
                .map(str::to_owned)
                .collect();
            if found != columns {
                return Err(error(
                    path,
                    format!(
                        "its columns ({}) are not this sweep's ({}): --resume needs the same \
                         parameters and metrics",
                        found.join(","),
                        columns.join(",")
                    ),
                ));
            }
        }
        let file = if existing {
            OpenOptions::new().append(true).open(path).map_err(io)?
        } else {
            File::create(path).map_err(io)?
        };
        let mut writer = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(file);
        if !existing {
            writer
                .write_record(&columns)
                .and_then(|()| writer.flush().map_err(csv::Error::from))
                .map_err(|e| error(path, e.to_string()))?;
        }
        Ok(Self {
            path: path.to_path_buf(),
            writer,
            parameters: parameters.len(),
        })
    }

    /// Writes the row of a finished run and flushes it to the operating system.
    pub fn write(&mut self, set: &ParameterSet, outcome: &RunOutcome) -> Result<(), SummaryError> {
        debug_assert_eq!(set.values.len(), self.parameters);
        let mut row: Vec<String> = Vec::with_capacity(set.values.len() + outcome.metrics.len() + 4);
        row.push(outcome.index.to_string());
        row.extend(set.values.iter().map(|(_, v)| v.clone()));
        row.push(outcome.status.name().to_owned());
        let mut number = ryu::Buffer::new();
        for &value in &outcome.metrics {
            row.push(if value.is_nan() {
                "NaN".to_owned()
            } else {
                number.format(value).to_owned()
            });
        }
        row.push(format!("{:.6}", outcome.seconds));
        row.push(outcome.status.message());
        self.writer
            .write_record(&row)
            .and_then(|()| self.writer.flush().map_err(csv::Error::from))
            .map_err(|e| error(&self.path, e.to_string()))
    }
}

/// How many finished runs (rows of any status but `interrupted`) an existing summary has of each
/// set of parameter values, for `--resume`; the columns are found by their names. Counted, not
/// just noted: a sweep may run the same values more than once (repeated rows of a `--sets`
/// file), and one finished run had skipped all its twins. Keyed on the values rather than on the
/// run numbers, so that a summary still resumes the sets it has after rows were added to or
/// removed from the sets file.
pub fn finished(
    path: &Path,
    parameters: &[String],
) -> Result<HashMap<Vec<String>, usize>, SummaryError> {
    if std::fs::metadata(path).is_ok_and(|m| m.len() == 0) {
        // Created by a sweep that wrote no row yet.
        return Ok(HashMap::new());
    }
    let mut reader = csv::Reader::from_path(path).map_err(|e| error(path, e.to_string()))?;
    let headers = reader
        .headers()
        .map_err(|e| error(path, e.to_string()))?
        .clone();
    let position = |name: &str| {
        headers.iter().position(|h| h == name).ok_or_else(|| {
            error(
                path,
                format!("no column `{name}` (not this sweep's summary)"),
            )
        })
    };
    let columns: Vec<usize> = parameters
        .iter()
        .map(|p| position(p))
        .collect::<Result<_, _>>()?;
    let status = position("status")?;
    let run = position("run")?;
    let mut done = HashMap::new();
    for record in reader.records() {
        let record = record.map_err(|e| error(path, e.to_string()))?;
        // A row this sweep did not write (edited, or of another tool): resuming on it would
        // skip sets on the strength of rows that may not be theirs.
        let line = record.position().map_or(0, |p| p.line());
        let number = record.get(run).unwrap_or_default();
        if number.parse::<usize>().is_err() {
            return Err(error(
                path,
                format!("line {line}: run `{number}` is not a run number (is the summary edited?)"),
            ));
        }
        let state = record.get(status).unwrap_or_default();
        if !["ok", "terminated", "failed", "interrupted"].contains(&state) {
            return Err(error(
                path,
                format!("line {line}: status `{state}` is none this sweep writes"),
            ));
        }
        if state == "interrupted" {
            continue;
        }
        *done
            .entry(
                columns
                    .iter()
                    .map(|&c| record.get(c).unwrap_or_default().to_owned())
                    .collect(),
            )
            .or_insert(0) += 1;
    }
    Ok(done)
}

/// Cuts a row that a killed sweep left half-written (the file does not end in a newline) off
/// the end of the summary at `path`, so that `--resume` can read and append to it; returns the
/// dropped text, if any. The header line is never dropped.
pub fn drop_incomplete_line(path: &Path) -> Result<Option<String>, SummaryError> {
    let io = |e: std::io::Error| error(path, e.to_string());
    let bytes = std::fs::read(path).map_err(io)?;
    if bytes.is_empty() || bytes.ends_with(b"\n") {
        return Ok(None);
    }
    let Some(end) = bytes.iter().rposition(|&b| b == b'\n') else {
        // Only a partial header: nothing to resume from.
        return Err(error(
            path,
            "its header line is incomplete: not a sweep summary",
        ));
    };
    let dropped = String::from_utf8_lossy(&bytes[end + 1..]).into_owned();
    let file = OpenOptions::new().write(true).open(path).map_err(io)?;
    file.set_len(end as u64 + 1).map_err(io)?;
    file.sync_data().map_err(io)?;
    Ok(Some(dropped))
}

/// The key [`finished`] uses for a set.
pub fn key(set: &ParameterSet) -> Vec<String> {
    set.values.iter().map(|(_, v)| v.clone()).collect()
}
