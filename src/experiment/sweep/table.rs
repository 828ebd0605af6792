//! The sweep's results as one table: `results.csv` and `results.parquet` (arrow 58, the version
//! rerun already brings), one row per case sorted by case, one column per plan key and output.

use std::path::Path;
use std::sync::Arc;

use arrow_array::{ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};

use super::{io, CaseResult, SweepError};

/// Column names and rows of the results, as JSON values.
#[derive(Debug, Clone, PartialEq)]
pub struct ResultTable {
    /// `case`, `hash`, the plan keys, the outputs.
    pub columns: Vec<String>,
    /// One row per case, sorted by case.
    pub rows: Vec<Vec<serde_json::Value>>,
}

impl ResultTable {
    /// Build from case results (any order).
    pub fn new(cases: &[CaseResult]) -> Self {
        let mut sorted: Vec<&CaseResult> = cases.iter().collect();
        sorted.sort_by_key(|c| c.case);
        let (keys, outputs) = sorted
            .first()
            .map(|c| (c.keys.clone(), c.output_names.clone()))
            .unwrap_or_default();
        let mut columns = vec!["case".to_string(), "hash".to_string()];
        columns.extend(keys.iter().cloned());
        columns.extend(outputs.iter().cloned());
        let rows = sorted
            .iter()
            .map(|c| {
                let mut row = vec![
                    serde_json::Value::from(c.case),
                    serde_json::Value::from(c.hash.clone()),
                ];
                row.extend(
                    keys.iter()
                        .map(|k| c.params.get(k).cloned().unwrap_or_default()),
                );
                row.extend(
                    outputs
                        .iter()
                        .map(|o| c.outputs.get(o).cloned().unwrap_or_default()),
                );
                row
            })
            .collect();
        Self { columns, rows }
    }

    /// A column's values.
    pub fn column(&self, name: &str) -> Option<Vec<&serde_json::Value>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| &r[i]).collect())
    }
}

fn cell(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => String::new(),
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Write `dir/results.csv` and `dir/results.parquet`.
pub fn write_tables(dir: &Path, cases: &[CaseResult]) -> Result<(), SweepError> {
    let table = ResultTable::new(cases);
    let csv_path = dir.join("results.csv");
    let mut w = csv::Writer::from_path(&csv_path).map_err(|e| io(&csv_path, e))?;
    w.write_record(&table.columns)
        .map_err(|e| io(&csv_path, e))?;
    for row in &table.rows {
        w.write_record(row.iter().map(cell))
            .map_err(|e| io(&csv_path, e))?;
    }
    w.flush().map_err(|e| io(&csv_path, e))?;
    write_parquet(&dir.join("results.parquet"), &table)
}

fn write_parquet(path: &Path, table: &ResultTable) -> Result<(), SweepError> {
    let mut fields = Vec::new();
    let mut arrays: Vec<ArrayRef> = Vec::new();
    for (i, name) in table.columns.iter().enumerate() {
        let values: Vec<&serde_json::Value> = table.rows.iter().map(|r| &r[i]).collect();
        let all = |f: fn(&serde_json::Value) -> bool| values.iter().all(|v| v.is_null() || f(v));
        let (dtype, array): (DataType, ArrayRef) = if name == "case" {
            (
                DataType::UInt64,
                Arc::new(UInt64Array::from(
                    values.iter().map(|v| v.as_u64()).collect::<Vec<_>>(),
                )),
            )
        } else if all(serde_json::Value::is_boolean) && values.iter().any(|v| v.is_boolean()) {
            (
                DataType::Boolean,
                Arc::new(BooleanArray::from(
                    values.iter().map(|v| v.as_bool()).collect::<Vec<_>>(),
                )),
            )
        } else if all(serde_json::Value::is_number) {
            (
                DataType::Float64,
                Arc::new(Float64Array::from(
                    values.iter().map(|v| v.as_f64()).collect::<Vec<_>>(),
                )),
            )
        } else {
            let strings: Vec<Option<String>> = values
                .iter()
                .map(|v| (!v.is_null()).then(|| cell(v)))
                .collect();
            (DataType::Utf8, Arc::new(StringArray::from(strings)))
        };
        fields.push(Field::new(name, dtype, true));
        arrays.push(array);
    }
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(schema.clone(), arrays).map_err(|e| io(path, e))?;
    let file = std::fs::File::create(path).map_err(|e| io(path, e))?;
    let mut writer =
        parquet::arrow::ArrowWriter::try_new(file, schema, None).map_err(|e| io(path, e))?;
    writer.write(&batch).map_err(|e| io(path, e))?;
    writer.close().map_err(|e| io(path, e))?;
    Ok(())
}
