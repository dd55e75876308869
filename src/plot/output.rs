//! Output formats and the one place where a figure is rendered to PNG/SVG files.

use std::error::Error;
use std::ffi::OsString;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::error::PlotError;
use super::font::ensure_font;

/// File format of a still figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ImageFormat {
    /// Raster image (RGB PNG).
    Png,
    /// Vector image; text stays text (`<text>` elements).
    Svg,
}

impl ImageFormat {
    /// Both formats, PNG first.
    pub const ALL: [ImageFormat; 2] = [ImageFormat::Png, ImageFormat::Svg];

    /// File extension without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Png => "png",
            ImageFormat::Svg => "svg",
        }
    }
}

/// `stem` with `.png`/`.svg` appended (appended, not replaced, so `fig.v2` stays intact).
pub fn output_path(stem: &Path, format: ImageFormat) -> PathBuf {
    let mut name = OsString::from(stem.as_os_str());
    name.push(".");
    name.push(format.extension());
    PathBuf::from(name)
}

/// A drawing failure before the output path is attached.
#[derive(Debug)]
pub(crate) struct DrawFailure(pub(crate) String);

impl<E: Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawFailure {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        DrawFailure(e.to_string())
    }
}

/// A validated figure with its pixel size, drawable on any plotters backend.
pub(crate) trait Canvas {
    /// Width and height in pixels (SVG user units).
    fn size(&self) -> (u32, u32);
    /// Draws everything on a white `root` covering `size()`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawFailure>;
}

/// Creates the parent directory of `path`.
pub(crate) fn create_parent(path: &Path) -> Result<(), PlotError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    Ok(())
}

/// Draws `canvas` once per requested format to `stem.<ext>`; returns the written paths.
pub(crate) fn render<C: Canvas>(
    canvas: &C,
    stem: &Path,
    formats: &[ImageFormat],
) -> Result<Vec<PathBuf>, PlotError> {
    ensure_font()?;
    if formats.is_empty() {
        return Err(PlotError::InvalidData {
            path: stem.to_path_buf(),
            message: "no output format requested (expected png and/or svg)".to_string(),
        });
    }
    create_parent(stem)?;
    let mut written = Vec::new();
    for &format in formats {
        let path = output_path(stem, format);
        if written.contains(&path) {
            continue;
        }
        let size = canvas.size();
        let result = match format {
            ImageFormat::Png => {
                let root = BitMapBackend::new(&path, size).into_drawing_area();
                draw_and_present(canvas, &root)
            }
            ImageFormat::Svg => {
                let root = SVGBackend::new(&path, size).into_drawing_area();
                draw_and_present(canvas, &root)
            }
        };
        result.map_err(|DrawFailure(message)| PlotError::Draw {
            path: path.clone(),
            message,
        })?;
        written.push(path);
    }
    Ok(written)
}

fn draw_and_present<C: Canvas, DB: DrawingBackend>(
    canvas: &C,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), DrawFailure> {
    root.fill(&WHITE)?;
    canvas.draw(root)?;
    root.present()?;
    Ok(())
}
