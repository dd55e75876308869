//! Figures drawn with plotters: plain data structs in, PNG/SVG/GIF files out.
//!
//! Independent of the rest of gaitlab: the eval, train and episode stages fill the structs of
//! this module. Every still figure is written in the formats the caller asks for (`stem.png`,
//! `stem.svg`) and the written paths are returned. Text needs a TTF font at run time (see
//! [`font`]): Debian/Ubuntu package `fonts-dejavu-core`, or `GAITLAB_FONT=/path/to/font.ttf`.
//!
//! | figure | data | function |
//! |---|---|---|
//! | Fig. 6 heatmap grid | [`HeatmapGrid`] | [`draw_heatmap_grid`] |
//! | Fig. 7 grouped bars | [`BarChart`] | [`draw_bar_chart`] |
//! | training curves | [`CurveFigure`] | [`draw_curves`] |
//! | Fig. 5 polar plot | [`PolarFigure`] | [`draw_polar`] |
//! | stick-figure GIF | [`StickFigureAnimation`] | [`write_stick_figure_gif`] |
//!
//! Details and the data structs: docs/plot.md.

pub mod bars;
pub mod colormap;
pub mod curves;
pub mod error;
pub mod font;
pub mod heatmap;
mod legend;
pub mod output;
pub mod polar;
pub mod stick_figure;
pub mod style;
mod ticks;

pub use bars::{draw_bar_chart, BarChart, BarSeries};
pub use colormap::Colormap;
pub use curves::{draw_curves, Curve, CurveFigure, CurveMarker};
pub use error::{FontError, PlotError};
pub use font::{discover_font, ensure_font, FontFiles, FONT_ENV, SYSTEM_FONTS};
pub use heatmap::{draw_heatmap_grid, panel_from_cells, HeatmapGrid, HeatmapRow, RangeBox};
pub use output::{output_path, ImageFormat};
pub use polar::{draw_polar, PolarFigure, PolarLayout, PolarMark, PolarPoint, PolarSeries};
pub use stick_figure::{
    draw_stick_figure_frame, segments_from_parents, select_frames, write_stick_figure_gif,
    GifOptions, StickFigureAnimation, StickFrame,
};
pub use style::{palette_color, REFERENCE_COLOR};
