//! Small result tables (training curves, evaluation episodes) built column by column and
//! written as parquet and CSV with polars.

use std::fs::File;
use std::path::Path;

use polars::prelude::{
    BooleanChunked, Column, CsvWriter, DataFrame, Float64Chunked, IntoColumn, NewChunkedArray,
    ParquetWriter, PlSmallStr, SerWriter, StringChunked, UInt32Chunked, UInt64Chunked,
};

use super::StageError;

/// One column's values.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// Floats.
    F64(Vec<f64>),
    /// Unsigned 32-bit.
    U32(Vec<u32>),
    /// Unsigned 64-bit.
    U64(Vec<u64>),
    /// Strings.
    Str(Vec<String>),
    /// Flags.
    Bool(Vec<bool>),
}

impl Values {
    fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::U32(v) => v.len(),
            Values::U64(v) => v.len(),
            Values::Str(v) => v.len(),
            Values::Bool(v) => v.len(),
        }
    }
}

/// A table of named columns of equal length.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    columns: Vec<(String, Values)>,
}

impl Table {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a column.
    pub fn column(mut self, name: &str, values: Values) -> Self {
        self.columns.push((name.to_string(), values));
        self
    }

    /// The polars frame.
    pub fn frame(&self) -> Result<DataFrame, StageError> {
        let n = self.columns.first().map(|(_, v)| v.len()).unwrap_or(0);
        let mut cols: Vec<Column> = Vec::with_capacity(self.columns.len());
        for (name, v) in &self.columns {
            if v.len() != n {
                return Err(
                    format!("table column `{name}` has {} rows, expected {n}", v.len()).into(),
                );
            }
            let pl = PlSmallStr::from(name.as_str());
            cols.push(match v {
                Values::F64(x) => Float64Chunked::from_vec(pl, x.clone()).into_column(),
                Values::U32(x) => UInt32Chunked::from_vec(pl, x.clone()).into_column(),
                Values::U64(x) => UInt64Chunked::from_vec(pl, x.clone()).into_column(),
                Values::Str(x) => {
                    StringChunked::from_iter_values(pl, x.iter().map(|s| s.as_str())).into_column()
                }
                Values::Bool(x) => BooleanChunked::from_slice(pl, x).into_column(),
            });
        }
        Ok(DataFrame::new(n, cols)?)
    }

    /// Writes `<stem>.parquet` and `<stem>.csv`.
    pub fn write(&self, dir: &Path, stem: &str) -> Result<(), StageError> {
        let mut df = self.frame()?;
        let p = dir.join(format!("{stem}.parquet"));
        let f = File::create(&p).map_err(|e| format!("{}: {e}", p.display()))?;
        ParquetWriter::new(f)
            .finish(&mut df)
            .map_err(|e| format!("{}: {e}", p.display()))?;
        let c = dir.join(format!("{stem}.csv"));
        let mut f = File::create(&c).map_err(|e| format!("{}: {e}", c.display()))?;
        CsvWriter::new(&mut f)
            .finish(&mut df)
            .map_err(|e| format!("{}: {e}", c.display()))?;
        Ok(())
    }
}
