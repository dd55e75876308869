//! Typed access to table columns and parquet/CSV writing, with errors that name the file.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use polars::prelude::{
    Column, CsvWriter, DataFrame, DataType, ParquetReader, ParquetWriter, SerReader, SerWriter,
};

use super::error::ReportError;

/// A parquet table read from `path`, with the path kept for error messages.
pub struct Table<'p> {
    /// The file it came from.
    pub path: &'p Path,
    /// Its rows.
    pub frame: DataFrame,
}

impl<'p> Table<'p> {
    /// Reads the parquet file at `path`.
    pub fn read_parquet(path: &'p Path) -> Result<Self, ReportError> {
        let file = File::open(path).map_err(|source| ReportError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let frame = ParquetReader::new(file)
            .finish()
            .map_err(|e| ReportError::Table {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
        Ok(Self { path, frame })
    }

    /// Number of rows.
    pub fn height(&self) -> usize {
        self.frame.height()
    }

    /// Whether the table has a column `name`.
    pub fn has_column(&self, name: &str) -> bool {
        self.frame.column(name).is_ok()
    }

    fn column(&self, name: &str) -> Result<&Column, ReportError> {
        self.frame
            .column(name)
            .map_err(|_| ReportError::MissingColumn {
                path: self.path.to_path_buf(),
                column: name.to_string(),
                found: self
                    .frame
                    .get_column_names()
                    .iter()
                    .map(|n| n.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    fn wrong_type(&self, name: &str, expected: &'static str, got: &DataType) -> ReportError {
        ReportError::ColumnType {
            path: self.path.to_path_buf(),
            column: name.to_string(),
            expected,
            got: got.to_string(),
        }
    }

    fn null_at(&self, name: &str, row: usize) -> ReportError {
        ReportError::BadValue {
            path: self.path.to_path_buf(),
            row,
            column: name.to_string(),
            message: "null where a value is required".to_string(),
        }
    }

    /// A string column; nulls are errors.
    pub fn strings(&self, name: &str) -> Result<Vec<String>, ReportError> {
        let col = self.column(name)?;
        let ca = col
            .str()
            .map_err(|_| self.wrong_type(name, "a string", col.dtype()))?;
        ca.iter()
            .enumerate()
            .map(|(row, v)| v.map(str::to_string).ok_or_else(|| self.null_at(name, row)))
            .collect()
    }

    /// A string column where null means empty (e.g. `termination`).
    pub fn strings_or_empty(&self, name: &str) -> Result<Vec<String>, ReportError> {
        let col = self.column(name)?;
        let ca = col
            .str()
            .map_err(|_| self.wrong_type(name, "a string", col.dtype()))?;
        Ok(ca.iter().map(|v| v.unwrap_or("").to_string()).collect())
    }

    /// A numeric column as f64 (any integer or float type); nulls become NaN.
    pub fn floats(&self, name: &str) -> Result<Vec<f64>, ReportError> {
        let col = self.column(name)?;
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
    pub fn unsigned(&self, name: &str) -> Result<Vec<u64>, ReportError> {
        let col = self.column(name)?;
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
    pub fn bools(&self, name: &str) -> Result<Vec<bool>, ReportError> {
        let col = self.column(name)?;
        let ca = col
            .bool()
            .map_err(|_| self.wrong_type(name, "a boolean", col.dtype()))?;
        ca.iter()
            .enumerate()
            .map(|(row, v)| v.ok_or_else(|| self.null_at(name, row)))
            .collect()
    }
}

/// Writes `frame` to `stem.parquet` and `stem.csv`.
pub fn write_parquet_and_csv(frame: &mut DataFrame, stem: &Path) -> Result<(), ReportError> {
    let parquet = stem.with_extension("parquet");
    let csv = stem.with_extension("csv");
    let create = |path: &Path| {
        File::create(path).map_err(|source| ReportError::Io {
            path: path.to_path_buf(),
            source,
        })
    };
    let table_err = |path: &Path| {
        let path = path.to_path_buf();
        move |e: polars::prelude::PolarsError| ReportError::Table {
            path,
            message: e.to_string(),
        }
    };
    let mut w = BufWriter::new(create(&parquet)?);
    ParquetWriter::new(&mut w)
        .finish(frame)
        .map_err(table_err(&parquet))?;
    flush(w, &parquet)?;
    let mut w = BufWriter::new(create(&csv)?);
    CsvWriter::new(&mut w)
        .include_header(true)
        .finish(frame)
        .map_err(table_err(&csv))?;
    flush(w, &csv)
}

/// Flushes explicitly: dropping a `BufWriter` would swallow a failed write.
fn flush(mut w: BufWriter<File>, path: &Path) -> Result<(), ReportError> {
    use std::io::Write;
    w.flush().map_err(|source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    })
}
