//! Font discovery and registration with plotters' ab_glyph text renderer, once per process.
//!
//! plotters built without its `ttf` feature has no system font lookup, so a TTF file is read at
//! run time and registered under the family `sans-serif` (the family every figure asks for; SVG
//! viewers then use their own sans-serif face).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::style::{register_font, FontStyle};

use super::error::FontError;

/// Environment variable naming a TTF/OTF file that overrides the system search.
pub const FONT_ENV: &str = "GAITLAB_FONT";

/// Family name under which the font is registered and which the figures request.
pub const FONT_FAMILY: &str = "sans-serif";

/// (regular, bold) font files searched in this order when `GAITLAB_FONT` is unset.
pub const SYSTEM_FONTS: &[(&str, &str)] = &[
    (
        "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf",
    ),
    (
        "/usr/share/fonts/TTF/DejaVuSans.ttf",
        "/usr/share/fonts/TTF/DejaVuSans-Bold.ttf",
    ),
    (
        "/usr/share/fonts/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/dejavu/DejaVuSans-Bold.ttf",
    ),
    (
        "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
        "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans-Bold.ttf",
    ),
    (
        "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
        "/usr/share/fonts/truetype/liberation/LiberationSans-Bold.ttf",
    ),
    (
        "/usr/share/fonts/liberation-sans/LiberationSans-Regular.ttf",
        "/usr/share/fonts/liberation-sans/LiberationSans-Bold.ttf",
    ),
    (
        "/usr/share/fonts/truetype/freefont/FreeSans.ttf",
        "/usr/share/fonts/truetype/freefont/FreeSansBold.ttf",
    ),
    (
        "/System/Library/Fonts/Supplemental/Arial.ttf",
        "/System/Library/Fonts/Supplemental/Arial Bold.ttf",
    ),
    (
        "C:\\Windows\\Fonts\\arial.ttf",
        "C:\\Windows\\Fonts\\arialbd.ttf",
    ),
];

/// The font files chosen for figure text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FontFiles {
    /// Regular face.
    pub regular: PathBuf,
    /// Bold face, when one sits next to the regular one; titles fall back to regular otherwise.
    pub bold: Option<PathBuf>,
}

/// Picks the font files: the override if given (it must exist), else the first existing candidate.
pub fn discover_font(
    override_path: Option<&Path>,
    candidates: &[(&str, &str)],
) -> Result<FontFiles, FontError> {
    if let Some(path) = override_path {
        if path.is_file() {
            return Ok(FontFiles {
                regular: path.to_path_buf(),
                bold: None,
            });
        }
        return Err(FontError::NotFound {
            tried: vec![path.to_path_buf()],
        });
    }
    for (regular, bold) in candidates {
        let regular = Path::new(regular);
        if regular.is_file() {
            let bold = Path::new(bold);
            return Ok(FontFiles {
                regular: regular.to_path_buf(),
                bold: bold.is_file().then(|| bold.to_path_buf()),
            });
        }
    }
    Err(FontError::NotFound {
        tried: candidates.iter().map(|(r, _)| PathBuf::from(r)).collect(),
    })
}

/// Finds and registers the figure font on first use; later calls return the cached outcome.
pub fn ensure_font() -> Result<&'static FontFiles, FontError> {
    static REGISTERED: OnceLock<Result<FontFiles, FontError>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            let override_path = std::env::var_os(FONT_ENV)
                .filter(|v| !v.is_empty())
                .map(PathBuf::from);
            let files = discover_font(override_path.as_deref(), SYSTEM_FONTS)?;
            register_file(&files.regular, FontStyle::Normal)?;
            if let Some(bold) = &files.bold {
                // A broken bold face only costs bold titles; regular text still works.
                if register_file(bold, FontStyle::Bold).is_err() {
                    return Ok(FontFiles {
                        regular: files.regular.clone(),
                        bold: None,
                    });
                }
            }
            Ok(files)
        })
        .as_ref()
        .map_err(Clone::clone)
}

fn register_file(path: &Path, style: FontStyle) -> Result<(), FontError> {
    let bytes = std::fs::read(path).map_err(|e| FontError::Invalid {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    // plotters keeps `&'static [u8]`; the font lives for the whole process anyway (registered once).
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    register_font(FONT_FAMILY, style, bytes).map_err(|_| FontError::Invalid {
        path: path.to_path_buf(),
        reason: "not a parseable TrueType/OpenType font".to_string(),
    })
}
