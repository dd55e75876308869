//! Shared look of all figures: font sizes, text styles and the qualitative palette.

use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, IntoFont, RGBColor, TextStyle, BLACK};

use super::font::FONT_FAMILY;

// Sizes are even: plotters' ab_glyph renderer places glyphs at `size / 2 + top` truncated to
// whole pixels, so odd sizes lift dots and commas by a pixel against the digits.

/// Figure title.
pub(crate) const TITLE_SIZE: f64 = 24.0;
/// Panel titles and column headers.
pub(crate) const PANEL_TITLE_SIZE: f64 = 20.0;
/// Axis descriptions ("vx [m/s]").
pub(crate) const AXIS_DESC_SIZE: f64 = 18.0;
/// Tick labels.
pub(crate) const TICK_SIZE: f64 = 16.0;
/// Legend entries.
pub(crate) const LEGEND_SIZE: f64 = 16.0;
/// Small annotations (values on bars, ring labels).
pub(crate) const NOTE_SIZE: f64 = 14.0;

/// Regular text of `size` pixels in black, anchored at its top-left corner.
pub(crate) fn text(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, size).into_font()).color(&BLACK)
}

/// Bold text of `size` pixels in black.
pub(crate) fn bold(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, size, FontStyle::Bold).into_font()).color(&BLACK)
}

/// `style` anchored at the given point of its box.
pub(crate) fn anchored(style: TextStyle<'static>, h: HPos, v: VPos) -> TextStyle<'static> {
    style.pos(Pos::new(h, v))
}

/// Tableau-10 colours: distinguishable, print and colour-blind friendly enough for 4–6 series.
const PALETTE: [RGBColor; 10] = [
    RGBColor(0x4e, 0x79, 0xa7),
    RGBColor(0xf2, 0x8e, 0x2b),
    RGBColor(0xe1, 0x57, 0x59),
    RGBColor(0x76, 0xb7, 0xb2),
    RGBColor(0x59, 0xa1, 0x4f),
    RGBColor(0xed, 0xc9, 0x48),
    RGBColor(0xb0, 0x7a, 0xa1),
    RGBColor(0xff, 0x9d, 0xa7),
    RGBColor(0x9c, 0x75, 0x5f),
    RGBColor(0xba, 0xb0, 0xac),
];

/// Series colour `index` of the shared qualitative palette (wraps around after 10).
///
/// Callers give each policy a fixed index so it has the same colour in every figure.
pub fn palette_color(index: usize) -> RGBColor {
    PALETTE[index % PALETTE.len()]
}

/// Green used for reference series (e.g. the commanded velocity in the polar plot).
pub const REFERENCE_COLOR: RGBColor = RGBColor(0x2c, 0xa0, 0x2c);

/// Light grey of grid lines and secondary axes.
pub(crate) const GRID_COLOR: RGBColor = RGBColor(0xd9, 0xd9, 0xd9);

/// Dark grey of secondary text.
pub(crate) const SECONDARY_TEXT: RGBColor = RGBColor(0x55, 0x55, 0x55);
