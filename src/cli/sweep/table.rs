//! The study's tables: a column list written as Parquet (Arrow arrays, uncompressed) and as CSV. The
//! summary (one row per case) and a case's outputs (one row per output time) are both tables.
//!
//! CSV numbers are Rust's shortest round-trip form (`{}`), so a value read back is the one
//! written; a missing value is an empty field. Parquet columns carry their unit as the field's
//! metadata `unit` (pyarrow: `schema.field(name).metadata[b"unit"]`).

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::{EnabledStatistics, WriterProperties};

use super::record::{tmp_path, write_atomic};

/// A column's values.
pub(super) enum Values {
    /// Counts and case numbers.
    U64(Vec<u64>),
    /// Numbers, `None` where there is none.
    F64(Vec<Option<f64>>),
    /// Numbers, all there (a run's outputs: no validity bitmap to build or write).
    Full(Vec<f64>),
    /// Text, `None` where there is none.
    Str(Vec<Option<String>>),
}

/// A named column with its unit (empty for none).
pub(super) struct Column {
    pub(super) name: String,
    pub(super) unit: String,
    pub(super) values: Values,
}

impl Column {
    pub(super) fn new(name: impl Into<String>, unit: impl Into<String>, values: Values) -> Self {
        Column { name: name.into(), unit: unit.into(), values }
    }

    fn len(&self) -> usize {
        match &self.values {
            Values::U64(v) => v.len(),
            Values::F64(v) => v.len(),
            Values::Full(v) => v.len(),
            Values::Str(v) => v.len(),
        }
    }

    fn field(&self, k: usize) -> String {
        match &self.values {
            Values::U64(v) => v[k].to_string(),
            Values::F64(v) => v[k].map_or(String::new(), |x| x.to_string()),
            Values::Full(v) => v[k].to_string(),
            Values::Str(v) => v[k].clone().unwrap_or_default(),
        }
    }
}

/// Writes `columns` as CSV to `path` (atomically): a header of the names, a row per entry.
pub(super) fn write_csv(path: &Path, columns: &[Column]) -> Result<(), String> {
    let rows = columns.first().map_or(0, Column::len);
    let mut w = csv::Writer::from_writer(Vec::new());
    let io = |e: csv::Error| format!("`{}`: {e}", path.display());
    w.write_record(columns.iter().map(|c| c.name.as_str())).map_err(io)?;
    for k in 0..rows {
        w.write_record(columns.iter().map(|c| c.field(k))).map_err(io)?;
    }
    let bytes = w.into_inner().map_err(|e| format!("`{}`: {e}", path.display()))?;
    write_atomic(path, &bytes)
}

/// Writes `columns` as one Parquet row group to `path` (atomically).
pub(super) fn write_parquet(path: &Path, columns: Vec<Column>) -> Result<(), String> {
    let fields: Vec<Field> = columns
        .iter()
        .map(|c| {
            let (ty, nullable) = match &c.values {
                Values::U64(_) => (DataType::UInt64, false),
                Values::F64(v) => (DataType::Float64, v.iter().any(Option::is_none)),
                Values::Full(_) => (DataType::Float64, false),
                Values::Str(v) => (DataType::Utf8, v.iter().any(Option::is_none)),
            };
            let f = Field::new(&c.name, ty, nullable);
            if c.unit.is_empty() {
                f
            } else {
                f.with_metadata(HashMap::from([("unit".to_string(), c.unit.clone())]))
            }
        })
        .collect();
    let schema = Arc::new(Schema::new(fields));
    let arrays: Vec<ArrayRef> = columns
        .into_iter()
        .map(|c| -> ArrayRef {
            match c.values {
                Values::U64(v) => Arc::new(UInt64Array::from(v)),
                Values::F64(v) => Arc::new(Float64Array::from(v)),
                Values::Full(v) => Arc::new(Float64Array::from(v)),
                Values::Str(v) => Arc::new(StringArray::from(v)),
            }
        })
        .collect();
    let err = |e: &dyn std::fmt::Display| format!("cannot write `{}`: {e}", path.display());
    let batch = RecordBatch::try_new(schema.clone(), arrays).map_err(|e| err(&e))?;
    let tmp = tmp_path(path);
    let file = std::fs::File::create(&tmp).map_err(|e| err(&e))?;
    // No dictionary encoding: the values are floats that rarely repeat, and trying a dictionary
    // first and falling back to plain encoding was most of the cost of writing a case's file.
    // Nor statistics: the files are read whole, never filtered by row group or page.
    let props = WriterProperties::builder()
        .set_compression(Compression::UNCOMPRESSED)
        .set_dictionary_enabled(false)
        .set_statistics_enabled(EnabledStatistics::None)
        .build();
    let mut w = ArrowWriter::try_new(file, schema, Some(props)).map_err(|e| err(&e))?;
    w.write(&batch).map_err(|e| err(&e))?;
    w.close().map_err(|e| err(&e))?;
    std::fs::rename(&tmp, path).map_err(|e| err(&e))
}

/// A run's outputs as columns: `t` and one per output, each with its unit.
pub(super) fn outputs(mem: &crate::solver::Memory) -> Vec<Column> {
    let mut cols = vec![Column::new("t", "s", Values::Full(mem.t.clone()))];
    for (k, name) in mem.names.iter().enumerate() {
        let values = mem.rows.iter().map(|r| r[k]).collect();
        cols.push(Column::new(name.clone(), mem.units[k].clone(), Values::Full(values)));
    }
    cols
}
