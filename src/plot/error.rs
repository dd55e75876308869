//! Errors of the figure library.

use std::path::PathBuf;

use super::font::FONT_ENV;

/// Why no usable font could be registered (cloneable: the outcome is cached per process).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FontError {
    /// None of the candidate font files exists.
    #[error(
        "no TTF font found for figure text; tried {}. Install the Debian package \
         `fonts-dejavu-core` or set {FONT_ENV}=/path/to/font.ttf",
        join_paths(.tried)
    )]
    NotFound {
        /// Every path looked at, in search order.
        tried: Vec<PathBuf>,
    },
    /// A font file exists but cannot be read or parsed.
    #[error("font file {}: {reason}", .path.display())]
    Invalid {
        /// The font file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
}

/// Errors of every figure function; each names the file it concerns.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// No font for the text of the figures.
    #[error(transparent)]
    Font(#[from] FontError),
    /// Creating the output directory or file failed.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The directory or file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// plotters failed while drawing or encoding the figure.
    #[error("drawing {}: {message}", .path.display())]
    Draw {
        /// The output file.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
    /// The figure data are inconsistent (lengths, ranges, indices).
    #[error("figure {}: invalid data: {message}", .path.display())]
    InvalidData {
        /// The output file (or stem) of the figure.
        path: PathBuf,
        /// Which field is wrong, expected and got.
        message: String,
    },
}

fn join_paths(paths: &[PathBuf]) -> String {
    let parts: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    parts.join(", ")
}
