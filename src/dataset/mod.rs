//! Behaviour-cloning datasets: the column schema, a deterministic parquet writer, a reader that
//! hands row-major matrices to training, and `inspect` statistics.
//!
//! A dataset is a directory holding `samples.parquet` (one row per recorded control tick, columns
//! in [`DatasetSchema`] order) and `dataset.json` (the schema with units and frames, gait names,
//! PD gains, free-form attributes). Both are readable without gaitlab; `docs/dataset.md` documents
//! the format.
//!
//! Flow: the collect stage builds a [`DatasetSchema`] from the robot and the experiment, fills one
//! [`DatasetWriter`] per rollout (in parallel), [`DatasetWriter::merge`]s them and calls
//! [`DatasetWriter::finish`]. Rows are ordered by rollout id at finish, so the bytes do not depend
//! on thread count or merge order. Training opens it with [`Dataset::open`].

mod inspect;
mod reader;
mod row;
mod schema;
mod sidecar;
mod writer;

pub use inspect::{inspect, ColumnStats, GaitCounts, InspectReport};
pub use reader::{Dataset, MatrixElement};
pub use row::{RowValues, SampleState};
pub use schema::{
    foot_labels, ColumnDtype, ColumnFrame, ColumnRole, ColumnSpec, DatasetSchema, PdGains,
    SchemaSpec,
};
pub use sidecar::{DatasetSidecar, FORMAT, FORMAT_VERSION, PARQUET_FILE, SIDECAR_FILE};
pub use writer::{ConstantColumn, DatasetWriter, WrittenDataset};

use std::path::PathBuf;

/// Errors building, writing or reading a dataset.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// File or directory concerned.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// polars failed to encode or decode the table.
    #[error("{path}: parquet: {source}")]
    Polars {
        /// Parquet file concerned.
        path: PathBuf,
        /// Underlying error.
        source: polars::prelude::PolarsError,
    },
    /// The sidecar is not valid JSON for this format.
    #[error("{path}: {source}")]
    Json {
        /// Sidecar file.
        path: PathBuf,
        /// Underlying error.
        source: serde_json::Error,
    },
    /// The sidecar names another format or version.
    #[error("{path}: format {got:?}, expected {expected:?}")]
    Format {
        /// Sidecar file.
        path: PathBuf,
        /// Format and version expected.
        expected: String,
        /// Format and version found.
        got: String,
    },
    /// A column the schema (or a caller) asks for is not in the table.
    #[error("{path}: missing column `{column}`")]
    MissingColumn {
        /// Dataset file.
        path: PathBuf,
        /// Column name.
        column: String,
    },
    /// A column has another type than the schema says.
    #[error("{path}: column `{column}` has type {got}, expected {expected}")]
    ColumnType {
        /// Dataset file.
        path: PathBuf,
        /// Column name.
        column: String,
        /// Type from the schema.
        expected: String,
        /// Type found.
        got: String,
    },
    /// A column holds nulls (a gaitlab dataset never does).
    #[error("{path}: column `{column}` holds null values")]
    NullValues {
        /// Dataset file.
        path: PathBuf,
        /// Column name.
        column: String,
    },
    /// The table's columns differ from the schema's (extra columns or another order).
    #[error("{path}: columns differ from the schema: {detail}")]
    SchemaMismatch {
        /// Dataset file.
        path: PathBuf,
        /// What differs.
        detail: String,
    },
    /// The parquet row count differs from the sidecar's.
    #[error("{path}: {parquet} rows in the parquet file, the sidecar says {sidecar}")]
    RowCount {
        /// Dataset directory.
        path: PathBuf,
        /// Rows according to the sidecar.
        sidecar: u64,
        /// Rows in the parquet file.
        parquet: u64,
    },
    /// Two schema columns would share a name.
    #[error("duplicate column name `{column}`")]
    DuplicateColumn {
        /// Column name.
        column: String,
    },
    /// The schema description is inconsistent.
    #[error("invalid dataset schema: {field}: {detail}")]
    InvalidSpec {
        /// Field of [`SchemaSpec`].
        field: &'static str,
        /// What is wrong.
        detail: String,
    },
    /// A row field has the wrong length for the schema.
    #[error("row field `{field}` has {got} values, the schema expects {expected}")]
    RowWidth {
        /// Field of [`RowValues`] or [`SampleState`].
        field: &'static str,
        /// Length from the schema.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A gait index or name is not one of the schema's gaits.
    #[error("unknown gait {gait}; the dataset has {known:?}")]
    UnknownGait {
        /// Gait asked for (name or index).
        gait: String,
        /// The schema's gait names.
        known: Vec<String>,
    },
    /// Two writers being merged both hold rows of one rollout.
    #[error("rollout {rollout} appears in two merged writers")]
    DuplicateRollout {
        /// Rollout id.
        rollout: u32,
    },
    /// Writers built from different schemas cannot be merged.
    #[error("cannot merge writers with different schemas")]
    MergeSchema,
    /// A goal block asked for is not (fully) stored in the dataset.
    #[error("goal block `{block}` needs column `{column}`, which the dataset does not store")]
    GoalNotStored {
        /// Block name.
        block: &'static str,
        /// First missing column.
        column: String,
    },
    /// The expert's plan could not fill the goal blocks.
    #[error("goal features: {0}")]
    Goal(#[from] crate::goal::GoalError),
    /// A string column was asked for as numbers.
    #[error("column `{column}` is not numeric")]
    NotNumeric {
        /// Column name.
        column: String,
    },
}

impl DatasetError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        DatasetError::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn polars(path: impl Into<PathBuf>, source: polars::prelude::PolarsError) -> Self {
        DatasetError::Polars {
            path: path.into(),
            source,
        }
    }
}
