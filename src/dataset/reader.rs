//! Opening a dataset directory and reading columns as row-major matrices for training.

use std::collections::{BTreeSet, HashSet};
use std::fs::File;
use std::path::{Path, PathBuf};

use polars::prelude::{BooleanChunked, DataFrame, DataType, ParquetReader, SerReader};

use super::{ColumnDtype, DatasetError, DatasetSchema, DatasetSidecar, PARQUET_FILE, SIDECAR_FILE};

/// A loaded dataset: its schema and the table.
#[derive(Debug, Clone)]
pub struct Dataset {
    dir: PathBuf,
    parquet: PathBuf,
    sidecar: DatasetSidecar,
    schema: DatasetSchema,
    frame: DataFrame,
}

/// A matrix element type the reader can produce (f32 for training, f64 for analysis).
pub trait MatrixElement: Copy + Default {
    /// Converts from the stored value.
    fn from_f64(v: f64) -> Self;
}

impl MatrixElement for f64 {
    fn from_f64(v: f64) -> Self {
        v
    }
}

impl MatrixElement for f32 {
    fn from_f64(v: f64) -> Self {
        v as f32
    }
}

fn polars_dtype(d: ColumnDtype) -> DataType {
    match d {
        ColumnDtype::U32 => DataType::UInt32,
        ColumnDtype::F64 => DataType::Float64,
        ColumnDtype::Bool => DataType::Boolean,
        ColumnDtype::Str => DataType::String,
    }
}

impl Dataset {
    /// Opens a dataset directory (or the `samples.parquet` / `dataset.json` inside one), checking
    /// that the table has exactly the schema's columns, in order, with the schema's types.
    pub fn open(path: &Path) -> Result<Self, DatasetError> {
        let dir = if path.is_file() {
            path.parent().map(Path::to_path_buf).unwrap_or_default()
        } else {
            path.to_path_buf()
        };
        let (sidecar, schema) = DatasetSidecar::read(&dir.join(SIDECAR_FILE))?;
        let parquet = dir.join(if sidecar.parquet.is_empty() {
            PARQUET_FILE
        } else {
            sidecar.parquet.as_str()
        });
        let file = File::open(&parquet).map_err(|e| DatasetError::io(&parquet, e))?;
        let frame = ParquetReader::new(file)
            .finish()
            .map_err(|e| DatasetError::polars(&parquet, e))?;
        if frame.height() as u64 != sidecar.rows {
            return Err(DatasetError::RowCount {
                path: dir,
                sidecar: sidecar.rows,
                parquet: frame.height() as u64,
            });
        }
        let ds = Self {
            dir,
            parquet,
            sidecar,
            schema,
            frame,
        };
        ds.check_columns()?;
        Ok(ds)
    }

    fn check_columns(&self) -> Result<(), DatasetError> {
        for spec in self.schema.columns() {
            let col = self
                .frame
                .column(&spec.name)
                .map_err(|_| self.missing(&spec.name))?;
            let want = polars_dtype(spec.dtype);
            if col.dtype() != &want {
                return Err(DatasetError::ColumnType {
                    path: self.parquet.clone(),
                    column: spec.name.clone(),
                    expected: want.to_string(),
                    got: col.dtype().to_string(),
                });
            }
            if col.null_count() > 0 {
                return Err(DatasetError::NullValues {
                    path: self.parquet.clone(),
                    column: spec.name.clone(),
                });
            }
        }
        let names: Vec<&str> = self
            .frame
            .get_column_names()
            .into_iter()
            .map(|s| s.as_str())
            .collect();
        // Columns a producer declared after the schema's (a DAgger round's `round`), in any
        // order; readers of the schema's columns ignore them.
        let declared: Vec<&str> = self
            .sidecar
            .attributes
            .get("extra_columns")
            .and_then(|v| v.as_object())
            .map(|m| m.keys().map(String::as_str).collect())
            .unwrap_or_default();
        let n = self.schema.names().len();
        let trailing_declared =
            names.len() == n + declared.len() && names[n..].iter().all(|c| declared.contains(c));
        if names[..n.min(names.len())] != self.schema.names()[..] || !trailing_declared {
            let extra: Vec<&str> = names
                .iter()
                .copied()
                .filter(|n| self.schema.column(n).is_none() && !declared.contains(n))
                .collect();
            let detail = if extra.is_empty() {
                "columns are out of schema order".to_string()
            } else {
                format!("extra columns {extra:?}")
            };
            return Err(DatasetError::SchemaMismatch {
                path: self.parquet.clone(),
                detail,
            });
        }
        Ok(())
    }

    fn missing(&self, column: &str) -> DatasetError {
        DatasetError::MissingColumn {
            path: self.parquet.clone(),
            column: column.to_string(),
        }
    }

    fn with_frame(&self, frame: DataFrame) -> Self {
        let mut sidecar = self.sidecar.clone();
        sidecar.rows = frame.height() as u64;
        let mut ds = Self {
            dir: self.dir.clone(),
            parquet: self.parquet.clone(),
            sidecar,
            schema: self.schema.clone(),
            frame,
        };
        if let Ok(ids) = ds.rollout_ids() {
            ds.sidecar.rollouts = ids.len() as u64;
        }
        ds
    }

    /// The dataset directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The parquet file.
    pub fn parquet_path(&self) -> &Path {
        &self.parquet
    }

    /// The sidecar (for a filtered dataset, `rows` and `rollouts` are the filtered counts).
    pub fn sidecar(&self) -> &DatasetSidecar {
        &self.sidecar
    }

    /// The column schema.
    pub fn schema(&self) -> &DatasetSchema {
        &self.schema
    }

    /// The table.
    pub fn frame(&self) -> &DataFrame {
        &self.frame
    }

    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.frame.height()
    }

    /// Calls `f(row, value)` for every value of a column as f64 (flags as 0/1, gait names as
    /// their index in the schema's gaits).
    pub fn for_each_value(
        &self,
        column: &str,
        mut f: impl FnMut(usize, f64),
    ) -> Result<(), DatasetError> {
        let spec = self
            .schema
            .column(column)
            .ok_or_else(|| self.missing(column))?;
        let col = self
            .frame
            .column(column)
            .map_err(|_| self.missing(column))?;
        let pe = |e| DatasetError::polars(&self.parquet, e);
        let nulls = || DatasetError::NullValues {
            path: self.parquet.clone(),
            column: column.to_string(),
        };
        match spec.dtype {
            ColumnDtype::F64 => {
                for (i, v) in col.f64().map_err(pe)?.iter().enumerate() {
                    f(i, v.ok_or_else(nulls)?);
                }
            }
            ColumnDtype::U32 => {
                for (i, v) in col.u32().map_err(pe)?.iter().enumerate() {
                    f(i, f64::from(v.ok_or_else(nulls)?));
                }
            }
            ColumnDtype::Bool => {
                for (i, v) in col.bool().map_err(pe)?.iter().enumerate() {
                    f(i, if v.ok_or_else(nulls)? { 1.0 } else { 0.0 });
                }
            }
            ColumnDtype::Str => {
                if column != "gait" {
                    return Err(DatasetError::NotNumeric {
                        column: column.to_string(),
                    });
                }
                for (i, g) in self.gait_indices()?.into_iter().enumerate() {
                    f(i, g as f64);
                }
            }
        }
        Ok(())
    }

    /// The named columns as a row-major matrix: `(data, n_rows, n_cols)`, `data[r * n_cols + c]`.
    pub fn matrix<T: MatrixElement, S: AsRef<str>>(
        &self,
        columns: &[S],
    ) -> Result<(Vec<T>, usize, usize), DatasetError> {
        let (rows, cols) = (self.n_rows(), columns.len());
        let mut data = vec![T::default(); rows * cols];
        for (c, name) in columns.iter().enumerate() {
            self.for_each_value(name.as_ref(), |r, v| data[r * cols + c] = T::from_f64(v))?;
        }
        Ok((data, rows, cols))
    }

    /// One column as f64 values.
    pub fn column_f64(&self, column: &str) -> Result<Vec<f64>, DatasetError> {
        let mut out = vec![0.0; self.n_rows()];
        self.for_each_value(column, |r, v| out[r] = v)?;
        Ok(out)
    }

    /// The `rollout` column.
    pub fn rollout_column(&self) -> Result<Vec<u32>, DatasetError> {
        let col = self
            .frame
            .column("rollout")
            .map_err(|_| self.missing("rollout"))?;
        let ca = col
            .u32()
            .map_err(|e| DatasetError::polars(&self.parquet, e))?;
        ca.iter()
            .map(|v| {
                v.ok_or_else(|| DatasetError::NullValues {
                    path: self.parquet.clone(),
                    column: "rollout".into(),
                })
            })
            .collect()
    }

    /// Distinct rollout ids, ascending.
    pub fn rollout_ids(&self) -> Result<Vec<u32>, DatasetError> {
        let ids: BTreeSet<u32> = self.rollout_column()?.into_iter().collect();
        Ok(ids.into_iter().collect())
    }

    /// Each row's gait as an index into the schema's gait names.
    pub fn gait_indices(&self) -> Result<Vec<usize>, DatasetError> {
        let col = self
            .frame
            .column("gait")
            .map_err(|_| self.missing("gait"))?;
        let ca = col
            .str()
            .map_err(|e| DatasetError::polars(&self.parquet, e))?;
        ca.iter()
            .map(|g| {
                let g = g.ok_or_else(|| DatasetError::NullValues {
                    path: self.parquet.clone(),
                    column: "gait".into(),
                })?;
                self.schema
                    .gait_index(g)
                    .ok_or_else(|| DatasetError::UnknownGait {
                        gait: g.to_string(),
                        known: self.schema.gaits().to_vec(),
                    })
            })
            .collect()
    }

    /// The rows whose gait is `gait`.
    pub fn filter_gait(&self, gait: &str) -> Result<Dataset, DatasetError> {
        let g = self
            .schema
            .gait_index(gait)
            .ok_or_else(|| DatasetError::UnknownGait {
                gait: gait.to_string(),
                known: self.schema.gaits().to_vec(),
            })?;
        let mask: BooleanChunked = self.gait_indices()?.into_iter().map(|i| i == g).collect();
        self.filtered(&mask)
    }

    /// The rows of the given rollouts (e.g. a train or validation split), in file order.
    pub fn filter_rollouts(&self, ids: &[u32]) -> Result<Dataset, DatasetError> {
        let keep: HashSet<u32> = ids.iter().copied().collect();
        let mask: BooleanChunked = self
            .rollout_column()?
            .into_iter()
            .map(|r| keep.contains(&r))
            .collect();
        self.filtered(&mask)
    }

    fn filtered(&self, mask: &BooleanChunked) -> Result<Dataset, DatasetError> {
        let frame = self
            .frame
            .filter(mask)
            .map_err(|e| DatasetError::polars(&self.parquet, e))?;
        Ok(self.with_frame(frame))
    }
}
