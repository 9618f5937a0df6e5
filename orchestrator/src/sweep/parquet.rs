//! The summary table as Parquet, for pandas, polars and pyarrow.
//!
//! The file has the summary CSV's columns in its order: `run` (uint64), each parameter (float64
//! when every value is a number, else string), `status` (string), each metric (float64, NaN for
//! a failed run), `seconds` (float64), `error` (string). Units go in two places: the Arrow field
//! metadata `unit` of each column that has one (`pyarrow.parquet.read_schema(f).field(c).metadata`),
//! and the file's key-value metadata `hydroarm.units` (a JSON object column -> unit). The key
//! `hydroarm.sweep` holds the sweep's configuration as JSON (the command line, the system, the
//! axes, the seed, the timing).

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;

use super::summary::SummaryError;
use crate::output::{Inputs, ResultFile};

fn error(path: &Path, message: impl std::fmt::Display) -> SummaryError {
    SummaryError {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

fn number(text: &str) -> Option<f64> {
    match text {
        "NaN" => Some(f64::NAN),
        _ => text.parse().ok(),
    }
}

/// Converts the summary CSV at `summary` (as written by
/// [`SummaryWriter`](super::summary::SummaryWriter)) into the Parquet file `output`, with
/// `units` (column label -> unit) and `configuration` (JSON text) as metadata.
pub fn summary_to_parquet(
    summary: &Path,
    output: &Path,
    units: &HashMap<String, String>,
    configuration: &str,
) -> Result<(), SummaryError> {
    let mut reader = csv::Reader::from_path(summary).map_err(|e| error(summary, e))?;
    let headers: Vec<String> = reader
        .headers()
        .map_err(|e| error(summary, e))?
        .iter()
        .map(str::to_owned)
        .collect();
    let status = headers
        .iter()
        .position(|h| h == "status")
        .ok_or_else(|| error(summary, "no `status` column: not a sweep summary"))?;
    let mut columns: Vec<Vec<String>> = vec![Vec::new(); headers.len()];
    for record in reader.records() {
        let record = record.map_err(|e| error(summary, e))?;
        for (column, value) in columns.iter_mut().zip(record.iter()) {
            column.push(value.to_owned());
        }
    }
    let last = headers.len() - 1;
    let mut fields = Vec::with_capacity(headers.len());
    let mut arrays: Vec<ArrayRef> = Vec::with_capacity(headers.len());
    for (i, (name, values)) in headers.iter().zip(&columns).enumerate() {
        let numeric =
            i > 0 && i != status && i != last && values.iter().all(|v| number(v).is_some());
        let (data_type, array): (DataType, ArrayRef) = if i == 0 {
            let runs = values
                .iter()
                .map(|v| {
                    v.parse::<u64>()
                        .map_err(|_| error(summary, format!("run `{v}` is not a number")))
                })
                .collect::<Result<Vec<_>, _>>()?;
            (DataType::UInt64, Arc::new(UInt64Array::from(runs)))
        } else if numeric {
            let numbers: Vec<f64> = values.iter().filter_map(|v| number(v)).collect();
            (DataType::Float64, Arc::new(Float64Array::from(numbers)))
        } else {
            (
                DataType::Utf8,
                Arc::new(StringArray::from_iter_values(values.iter())),
            )
        };
        let mut field = Field::new(name, data_type, false);
        if let Some(unit) = units.get(name) {
            field = field.with_metadata(HashMap::from([("unit".to_owned(), unit.clone())]));
        }
        fields.push(field);
        arrays.push(array);
    }
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(Arc::clone(&schema), arrays).map_err(|e| error(output, e))?;
    let units_json = serde_json::to_string(units).map_err(|e| error(output, e))?;
    let properties = WriterProperties::builder()
        .set_key_value_metadata(Some(vec![
            KeyValue::new("hydroarm.sweep".to_owned(), configuration.to_owned()),
            KeyValue::new("hydroarm.units".to_owned(), units_json),
        ]))
        .build();
    // Written as a result is: into a locked `<output>.partial`, renamed into place once whole,
    // so that a stopped sweep or a second sweep on the same name leaves no half table under the
    // final name.
    let file = ResultFile::create(output, &Inputs::new()).map_err(|e| error(output, e))?;
    let written = file
        .try_clone()
        .map_err(|e| e.to_string())
        .and_then(|handle| {
            let mut writer = ArrowWriter::try_new(handle, schema, Some(properties))
                .map_err(|e| e.to_string())?;
            writer.write(&batch).map_err(|e| e.to_string())?;
            writer.close().map(drop).map_err(|e| e.to_string())
        });
    match written {
        Ok(()) => file.commit().map(drop).map_err(|e| error(output, e)),
        // A table that could not be written whole is no result: nothing is left of it.
        Err(message) => {
            file.discard();
            Err(error(output, message))
        }
    }
}
