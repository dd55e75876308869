//! [`Table`]: named columns of equal length, built in memory or read from parquet, with typed
//! getters whose errors name the file and column, and one parquet + CSV writer.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use polars::prelude::{
    BooleanChunked, Column, CsvWriter, DataFrame, DataType, Float64Chunked, IntoColumn,
    NewChunkedArray, ParquetReader, ParquetWriter, PlSmallStr, SerReader, SerWriter, StringChunked,
    UInt32Chunked, UInt64Chunked,
};

use super::TableError;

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
    fn into_column(self, name: &str) -> Column {
        let pl = PlSmallStr::from(name);
        match self {
            Values::F64(x) => Float64Chunked::from_vec(pl, x).into_column(),
            Values::U32(x) => UInt32Chunked::from_vec(pl, x).into_column(),
            Values::U64(x) => UInt64Chunked::from_vec(pl, x).into_column(),
            Values::Str(x) => {
                StringChunked::from_iter_values(pl, x.iter().map(|s| s.as_str())).into_column()
            }
            Values::Bool(x) => BooleanChunked::from_slice(pl, &x).into_column(),
        }
    }
}

/// A table of named columns; `path` is the file it was read from (empty when built in memory).
#[derive(Debug, Clone, Default)]
pub struct Table {
    path: PathBuf,
    columns: Vec<Column>,
}

impl Table {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a column (lengths are checked when the table is written).
    pub fn column(mut self, name: &str, values: Values) -> Self {
        self.columns.push(values.into_column(name));
        self
    }

    /// Reads the parquet file at `path`.
    pub fn read_parquet(path: &Path) -> Result<Self, TableError> {
        let file = File::open(path).map_err(|source| TableError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let frame = ParquetReader::new(file)
            .finish()
            .map_err(|e| TableError::Polars {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
        Ok(Self {
            path: path.to_path_buf(),
            columns: frame.into_columns(),
        })
    }

    /// Number of rows.
    pub fn height(&self) -> usize {
        self.columns.first().map_or(0, Column::len)
    }

    /// Whether the table has a column `name`.
    pub fn has_column(&self, name: &str) -> bool {
        self.columns.iter().any(|c| c.name().as_str() == name)
    }

    fn get(&self, name: &str) -> Result<&Column, TableError> {
        self.columns
            .iter()
            .find(|c| c.name().as_str() == name)
            .ok_or_else(|| TableError::MissingColumn {
                path: self.path.clone(),
                column: name.to_string(),
                found: self
                    .columns
                    .iter()
                    .map(|c| c.name().to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    fn wrong_type(&self, name: &str, expected: &'static str, got: &DataType) -> TableError {
        TableError::ColumnType {
            path: self.path.clone(),
            column: name.to_string(),
            expected,
            got: got.to_string(),
        }
    }

    fn null_at(&self, name: &str, row: usize) -> TableError {
        self.bad_value(row, name, "null where a value is required".to_string())
    }

    /// An out-of-range value at `row` of column `name`, naming this table's file.
    pub fn bad_value(&self, row: usize, name: &str, message: String) -> TableError {
        TableError::BadValue {
            path: self.path.clone(),
            row,
            column: name.to_string(),
            message,
        }
    }

    /// A string column; nulls are errors.
    pub fn strings(&self, name: &str) -> Result<Vec<String>, TableError> {
        let col = self.get(name)?;
        let ca = col
            .str()
            .map_err(|_| self.wrong_type(name, "a string", col.dtype()))?;
        ca.iter()
            .enumerate()
            .map(|(row, v)| v.map(str::to_string).ok_or_else(|| self.null_at(name, row)))
            .collect()
    }

    /// A string column where null means empty (e.g. `termination`).
    pub fn strings_or_empty(&self, name: &str) -> Result<Vec<String>, TableError> {
        let col = self.get(name)?;
        let ca = col
            .str()
            .map_err(|_| self.wrong_type(name, "a string", col.dtype()))?;
        Ok(ca.iter().map(|v| v.unwrap_or("").to_string()).collect())
    }

    /// A numeric column as f64 (any integer or float type); nulls become NaN.
    pub fn floats(&self, name: &str) -> Result<Vec<f64>, TableError> {
        let col = self.get(name)?;
        if !col.dtype().is_primitive_numeric() {
            return Err(self.wrong_type(name, "a number", col.dtype()));
        }
        let cast = col
            .cast(&DataType::Float64)
            .map_err(|_| self.wrong_type(name, "a number", col.dtype()))?;
        let ca = cast
            .f64()
            .map_err(|_| self.wrong_type(name, "a number", col.dtype()))?;
        Ok(ca.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
    }

    /// A non-negative integer column as u64; nulls, negatives and fractions are errors.
    pub fn unsigned(&self, name: &str) -> Result<Vec<u64>, TableError> {
        let col = self.get(name)?;
        if !col.dtype().is_integer() {
            return Err(self.wrong_type(name, "an unsigned integer", col.dtype()));
        }
        let cast = col
            .strict_cast(&DataType::UInt64)
            .map_err(|_| self.wrong_type(name, "an unsigned integer", col.dtype()))?;
        let ca = cast
            .u64()
            .map_err(|_| self.wrong_type(name, "an unsigned integer", col.dtype()))?;
        ca.iter()
            .enumerate()
            .map(|(row, v)| v.ok_or_else(|| self.null_at(name, row)))
            .collect()
    }

    /// A boolean column; nulls are errors.
    pub fn bools(&self, name: &str) -> Result<Vec<bool>, TableError> {
        let col = self.get(name)?;
        let ca = col
            .bool()
            .map_err(|_| self.wrong_type(name, "a boolean", col.dtype()))?;
        ca.iter()
            .enumerate()
            .map(|(row, v)| v.ok_or_else(|| self.null_at(name, row)))
            .collect()
    }

    /// The polars frame; `dest` names the table in a length error.
    fn frame(&self, dest: &Path) -> Result<DataFrame, TableError> {
        let n = self.height();
        if let Some(c) = self.columns.iter().find(|c| c.len() != n) {
            return Err(TableError::Length {
                path: dest.to_path_buf(),
                column: c.name().to_string(),
                rows: c.len(),
                expected: n,
            });
        }
        DataFrame::new(n, self.columns.clone()).map_err(|e| TableError::Polars {
            path: dest.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// Writes `<stem>.parquet` and `<stem>.csv` (with a header row).
    pub fn write(&self, stem: &Path) -> Result<(), TableError> {
        let mut frame = self.frame(stem)?;
        let parquet = stem.with_extension("parquet");
        let csv = stem.with_extension("csv");
        let polars_err = |path: &Path| {
            let path = path.to_path_buf();
            move |e: polars::prelude::PolarsError| TableError::Polars {
                path,
                message: e.to_string(),
            }
        };
        let mut w = BufWriter::new(create(&parquet)?);
        ParquetWriter::new(&mut w)
            .finish(&mut frame)
            .map_err(polars_err(&parquet))?;
        flush(w, &parquet)?;
        let mut w = BufWriter::new(create(&csv)?);
        CsvWriter::new(&mut w)
            .include_header(true)
            .finish(&mut frame)
            .map_err(polars_err(&csv))?;
        flush(w, &csv)
    }
}

fn create(path: &Path) -> Result<File, TableError> {
    File::create(path).map_err(|source| TableError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Flushes explicitly: dropping a `BufWriter` would swallow a failed write.
fn flush(mut w: BufWriter<File>, path: &Path) -> Result<(), TableError> {
    w.flush().map_err(|source| TableError::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_built_table_round_trips_and_errors_name_file_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("t");
        Table::new()
            .column("x", Values::F64(vec![0.5, -1.0]))
            .column("n", Values::U32(vec![3, 4]))
            .column("s", Values::Str(vec!["a".into(), "b".into()]))
            .column("b", Values::Bool(vec![true, false]))
            .write(&stem)
            .unwrap();
        assert!(dir.path().join("t.csv").exists());
        let path = dir.path().join("t.parquet");
        let t = Table::read_parquet(&path).unwrap();
        assert_eq!(t.height(), 2);
        assert_eq!(t.floats("x").unwrap(), vec![0.5, -1.0]);
        assert_eq!(t.unsigned("n").unwrap(), vec![3, 4]);
        assert_eq!(t.floats("n").unwrap(), vec![3.0, 4.0]);
        assert_eq!(t.strings("s").unwrap(), vec!["a", "b"]);
        assert_eq!(t.bools("b").unwrap(), vec![true, false]);
        let e = t.floats("nope").unwrap_err().to_string();
        assert!(
            e.contains("t.parquet") && e.contains("`nope`") && e.contains("x, n"),
            "{e}"
        );
        let e = t.unsigned("x").unwrap_err().to_string();
        assert!(e.contains("unsigned integer"), "{e}");

        let e = Table::new()
            .column("x", Values::F64(vec![0.5, -1.0]))
            .column("y", Values::F64(vec![1.0]))
            .write(&stem)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`y` has 1 rows, expected 2"), "{e}");
    }
}
