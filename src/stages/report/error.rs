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
    /// A result table could not be read, validated or written.
    #[error(transparent)]
    Table(#[from] crate::stages::table::TableError),
    /// No eval output contained an episode.
    #[error("no episodes to report: the eval outputs {} hold no rows", dirs_list(.dirs))]
    NoEpisodes {
        /// The eval output folders that were read.
        dirs: Vec<PathBuf>,
    },
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A train stage's `train.json` could not be read.
    #[error(transparent)]
    TrainRecord(#[from] crate::stages::train_record::TrainRecordError),
}

fn dirs_list(dirs: &[PathBuf]) -> String {
    if dirs.is_empty() {
        return "(none given)".to_string();
    }
    let parts: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
    parts.join(", ")
}
