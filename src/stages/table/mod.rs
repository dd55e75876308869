//! Result tables below both the eval stage and the report: one [`Table`] type (built column by
//! column or read from parquet, written as parquet and CSV) and the episode table
//! (`episodes.parquet`) with its one writer and one validating reader, so eval and report
//! cannot disagree on a column's name, type or meaning.

pub mod episodes;
mod frame;

use std::path::PathBuf;

pub use episodes::{
    episodes_table, load_episodes, read_episode_table, Episode, EPISODES_FILE, SURVIVAL_TOL,
};
pub use frame::{Table, Values};

/// Why a table could not be built, read or written; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// Opening, creating or flushing the file failed.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// polars could not parse or write the table.
    #[error("table {}: {message}", .path.display())]
    Polars {
        /// The file.
        path: PathBuf,
        /// polars' message.
        message: String,
    },
    /// A required column is absent.
    #[error("table {}: missing column `{column}` (found: {found})", .path.display())]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The column asked for.
        column: String,
        /// The columns present, comma-separated.
        found: String,
    },
    /// A column has the wrong type.
    #[error("table {}: column `{column}` should be {expected}, got {got}", .path.display())]
    ColumnType {
        /// The file.
        path: PathBuf,
        /// The column.
        column: String,
        /// The type wanted.
        expected: &'static str,
        /// The type found.
        got: String,
    },
    /// A value is out of its range.
    #[error("table {}: row {row}, column `{column}`: {message}", .path.display())]
    BadValue {
        /// The file.
        path: PathBuf,
        /// Row index.
        row: usize,
        /// The column.
        column: String,
        /// What is wrong with it.
        message: String,
    },
    /// Columns of a built table have different lengths.
    #[error("table {}: column `{column}` has {rows} rows, expected {expected}", .path.display())]
    Length {
        /// Where it was to be written.
        path: PathBuf,
        /// The column.
        column: String,
        /// Its length.
        rows: usize,
        /// The first column's length.
        expected: usize,
    },
}
