//! Sequential colour maps for heatmaps.

use plotters::style::RGBColor;

/// Viridis sampled at t = 0, 0.1, …, 1 (sRGB); linear interpolation in between is visually
/// indistinguishable from the full 256-entry table at heatmap cell sizes.
const VIRIDIS: [(u8, u8, u8); 11] = [
    (0x44, 0x01, 0x54),
    (0x48, 0x24, 0x75),
    (0x41, 0x44, 0x87),
    (0x35, 0x5f, 0x8d),
    (0x2a, 0x78, 0x8e),
    (0x21, 0x91, 0x8c),
    (0x22, 0xa8, 0x84),
    (0x44, 0xbf, 0x70),
    (0x7a, 0xd1, 0x51),
    (0xbd, 0xdf, 0x26),
    (0xfd, 0xe7, 0x25),
];

/// A perceptually uniform sequential colour map.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Colormap {
    /// Dark purple (low) to yellow (high); for errors, so large errors stand out bright.
    Viridis,
    /// Yellow (low) to dark purple (high); for survival, so early failures stand out bright.
    ViridisReversed,
}

impl Colormap {
    /// Colour at `t` in [0, 1] (clamped; NaN maps to the low end).
    pub fn color(self, t: f64) -> RGBColor {
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        let t = match self {
            Colormap::Viridis => t,
            Colormap::ViridisReversed => 1.0 - t,
        };
        let x = t * (VIRIDIS.len() - 1) as f64;
        let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
        let f = x - i as f64;
        let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
        let lerp = |p: u8, q: u8| (p as f64 + (q as f64 - p as f64) * f).round() as u8;
        RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
    }

    /// Colour of `value` on the scale `lo..hi`.
    pub fn color_in(self, value: f64, lo: f64, hi: f64) -> RGBColor {
        let span = hi - lo;
        let t = if span > 0.0 { (value - lo) / span } else { 0.5 };
        self.color(t)
    }
}
