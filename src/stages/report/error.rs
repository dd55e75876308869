//! Errors of the plot/report stage; every variant names the file it concerns.

use std::path::PathBuf;

use crate::plot::PlotError;

/// Why the report could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// Reading or writing a file failed.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// polars could not read or write a table.
    #[error("table {}: {message}", .path.display())]
    Table {
        /// The table file.
        path: PathBuf,
        /// polars' message.
        message: String,
    },
    /// A required column is absent.
    #[error("table {}: missing column `{column}` (found: {found})", .path.display())]
    MissingColumn {
        /// The table file.
        path: PathBuf,
        /// The column looked for.
        column: String,
        /// The columns the file has, comma separated.
        found: String,
    },
    /// A column has the wrong type.
    #[error("table {}: column `{column}` should be {expected}, got {got}", .path.display())]
    ColumnType {
        /// The table file.
        path: PathBuf,
        /// The column.
        column: String,
        /// Expected type.
        expected: &'static str,
        /// Actual polars type.
        got: String,
    },
    /// A value that must be present or valid is not.
    #[error("table {}: row {row}, column `{column}`: {message}", .path.display())]
    BadValue {
        /// The table file.
        path: PathBuf,
        /// Zero-based row.
        row: usize,
        /// The column.
        column: String,
        /// What is wrong.
        message: String,
    },
    /// A JSON file is unreadable or lacks a key.
    #[error("{}: {message}", .path.display())]
    Json {
        /// The JSON file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// No eval output contained an episode.
    #[error("no episodes to report: the eval outputs {} hold no rows", dirs_list(.dirs))]
    NoEpisodes {
        /// The eval output folders that were read.
        dirs: Vec<PathBuf>,
    },
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

fn dirs_list(dirs: &[PathBuf]) -> String {
    if dirs.is_empty() {
        return "(none given)".to_string();
    }
    let parts: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
    parts.join(", ")
}
