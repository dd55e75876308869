//! Training curves: loss against epoch, one line per policy (or seed), train solid and
//! validation dashed by convention, optional logarithmic y axis.

use std::path::{Path, PathBuf};

use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::error::PlotError;
use super::font::ensure_font;
use super::legend::{column_legend_width, draw_column_legend, LegendEntry, Swatch, LEGEND_LINE_H};
use super::output::{render, Canvas, DrawFailure, ImageFormat};
use super::style::{
    anchored, bold, palette_color, text, AXIS_DESC_SIZE, GRID_COLOR, TICK_SIZE, TITLE_SIZE,
};
use super::ticks::{format_log_tick, format_tick, tick_decimals};

/// One line of (x, y) points.
#[derive(Clone, Debug)]
pub struct Curve {
    /// Legend label; curves with equal label, colour and dash share one legend entry (seeds).
    pub label: String,
    /// Palette index (see [`super::palette_color`]).
    pub color: usize,
    /// Dashed line (validation loss by convention).
    pub dashed: bool,
    /// What marks every point (a curve of one point shows only this).
    pub marker: CurveMarker,
    /// Points in drawing order; non-finite points (and y ≤ 0 on a log axis) are skipped.
    pub points: Vec<(f64, f64)>,
}

/// The mark drawn at each point of a curve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CurveMarker {
    /// No mark: the line alone.
    None,
    /// A filled circle.
    Dot,
    /// A diagonal cross, for points that stand apart from a curve (a baseline).
    Cross,
}

/// A line chart of several curves with the legend to the right of the plot.
#[derive(Clone, Debug)]
pub struct CurveFigure {
    /// Figure title.
    pub title: String,
    /// Horizontal axis description (e.g. "epoch").
    pub x_label: String,
    /// Vertical axis description (e.g. "loss (MSE)").
    pub y_label: String,
    /// Logarithmic y axis (decades).
    pub log_y: bool,
    /// The curves.
    pub curves: Vec<Curve>,
}

/// Draws the curves to `stem.png` / `stem.svg`; returns the written paths.
pub fn draw_curves(
    figure: &CurveFigure,
    stem: &Path,
    formats: &[ImageFormat],
) -> Result<Vec<PathBuf>, PlotError> {
    // Layout measures text, so the font must be registered first.
    ensure_font()?;
    let canvas = CurveCanvas::new(figure, stem)?;
    render(&canvas, stem, formats)
}

const MARGIN: i32 = 14;
const TITLE_H: i32 = 44;
const PLOT_W: i32 = 700;
const MIN_PLOT_H: i32 = 420;
const X_AREA: i32 = 56;
const LEGEND_PAD: i32 = 18;

struct CurveCanvas<'a> {
    fig: &'a CurveFigure,
    x_range: (f64, f64),
    y_range: (f64, f64),
    entries: Vec<LegendEntry>,
    y_area: i32,
}

impl<'a> CurveCanvas<'a> {
    fn new(fig: &'a CurveFigure, stem: &Path) -> Result<Self, PlotError> {
        let invalid = |message: String| PlotError::InvalidData {
            path: stem.to_path_buf(),
            message,
        };
        let usable =
            |&(x, y): &(f64, f64)| x.is_finite() && y.is_finite() && (!fig.log_y || y > 0.0);
        let pts: Vec<(f64, f64)> = fig
            .curves
            .iter()
            .flat_map(|c| c.points.iter().copied())
            .filter(usable)
            .collect();
        if pts.is_empty() {
            return Err(invalid(format!(
                "no drawable points in {} curves (need finite x, y{})",
                fig.curves.len(),
                if fig.log_y { " > 0 for log_y" } else { "" }
            )));
        }
        let fold = |f: fn(&(f64, f64)) -> f64| {
            pts.iter()
                .map(f)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(v), hi.max(v))
                })
        };
        let (mut x0, mut x1) = fold(|p| p.0);
        if x0 == x1 {
            x0 -= 0.5;
            x1 += 0.5;
        }
        let (y0, y1) = fold(|p| p.1);
        let y_range = if fig.log_y {
            let lo = 10f64.powf(y0.log10().floor());
            let mut hi = 10f64.powf(y1.log10().ceil());
            if hi <= lo {
                hi = lo * 10.0;
            }
            // A hair outside the decades, so both end decades get their labels.
            (lo * 0.999, hi * 1.001)
        } else if y0 == y1 {
            (y0 - 0.5, y1 + 0.5)
        } else {
            let pad = 0.05 * (y1 - y0);
            (y0 - pad, y1 + pad)
        };
        let mut entries: Vec<LegendEntry> = Vec::new();
        let mut seen: Vec<(String, usize, bool)> = Vec::new();
        for c in &fig.curves {
            let key = (c.label.clone(), c.color, c.dashed);
            if !seen.contains(&key) {
                seen.push(key);
                let color = palette_color(c.color);
                // A lone point has no line to show: its legend shows its mark.
                let drawn = c
                    .points
                    .iter()
                    .filter(|&&(x, y)| x.is_finite() && y.is_finite())
                    .count();
                let swatch = match (drawn, c.marker) {
                    (1, CurveMarker::Dot) => Swatch::Marker(color),
                    (1, CurveMarker::Cross) => Swatch::Cross(color),
                    _ => Swatch::Line {
                        color,
                        dashed: c.dashed,
                    },
                };
                entries.push(LegendEntry {
                    label: c.label.clone(),
                    swatch,
                });
            }
        }
        let labels: Vec<String> = if fig.log_y {
            vec![format_log_tick(y_range.0), format_log_tick(y_range.1)]
        } else {
            let d = tick_decimals(y_range.0, y_range.1, 8);
            vec![format_tick(y_range.0, d), format_tick(y_range.1, d)]
        };
        let tick_w = labels
            .iter()
            .map(|l| super::legend::text_width(l, TICK_SIZE))
            .max()
            .unwrap_or(30)
            .max(20);
        Ok(CurveCanvas {
            fig,
            x_range: (x0, x1),
            y_range,
            entries,
            y_area: tick_w + 14 + AXIS_DESC_SIZE as i32 + 8,
        })
    }

    fn legend_w(&self) -> i32 {
        column_legend_width(&self.entries) + 2 * LEGEND_PAD
    }

    fn plot_h(&self) -> i32 {
        MIN_PLOT_H.max(self.entries.len() as i32 * LEGEND_LINE_H + 20)
    }
}

impl Canvas for CurveCanvas<'_> {
    fn size(&self) -> (u32, u32) {
        let w = MARGIN + self.y_area + PLOT_W + self.legend_w() + MARGIN;
        let h = MARGIN + TITLE_H + self.plot_h() + X_AREA + MARGIN;
        (w as u32, h as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawFailure> {
        let fig = self.fig;
        let (w, _) = self.size();
        let plot_left = MARGIN + self.y_area;
        root.draw(&Text::new(
            fig.title.clone(),
            (plot_left + PLOT_W / 2, MARGIN + TITLE_H / 2),
            anchored(bold(TITLE_SIZE), HPos::Center, VPos::Center),
        ))?;
        let top = MARGIN + TITLE_H;
        let area = root.clone().shrink(
            (MARGIN, top),
            (self.y_area + PLOT_W, self.plot_h() + X_AREA),
        );
        let builder = |area| {
            let mut b = ChartBuilder::on(area);
            b.x_label_area_size(X_AREA)
                .y_label_area_size(self.y_area)
                .margin_top(6);
            b
        };
        let (x0, x1) = self.x_range;
        let (y0, y1) = self.y_range;
        if fig.log_y {
            let mut chart = builder(&area).build_cartesian_2d(x0..x1, (y0..y1).log_scale())?;
            draw_lines(&mut chart, fig, self.x_range, &|v: &f64| {
                format_log_tick(*v)
            })?;
        } else {
            let mut chart = builder(&area).build_cartesian_2d(x0..x1, y0..y1)?;
            let d = tick_decimals(y0, y1, 8);
            draw_lines(&mut chart, fig, self.x_range, &move |v: &f64| {
                format_tick(*v, d)
            })?;
        }
        let legend_left = w as i32 - MARGIN - self.legend_w() + LEGEND_PAD;
        draw_column_legend(root, &self.entries, legend_left, top + 6)?;
        Ok(())
    }
}

fn draw_lines<DB: DrawingBackend, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, Y>>,
    fig: &CurveFigure,
    (x0, x1): (f64, f64),
    fy: &dyn Fn(&f64) -> String,
) -> Result<(), DrawFailure>
where
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let xd = tick_decimals(x0, x1, 10);
    let fx = move |v: &f64| format_tick(*v, xd);
    chart
        .configure_mesh()
        .max_light_lines(0)
        .bold_line_style(GRID_COLOR.stroke_width(1))
        .x_labels(10)
        .y_labels(8)
        .label_style(text(TICK_SIZE))
        .axis_desc_style(text(AXIS_DESC_SIZE))
        .x_label_formatter(&fx)
        .y_label_formatter(fy)
        .x_desc(fig.x_label.clone())
        .y_desc(fig.y_label.clone())
        .draw()?;
    for c in &fig.curves {
        let pts: Vec<(f64, f64)> = c
            .points
            .iter()
            .copied()
            .filter(|&(x, y)| x.is_finite() && y.is_finite() && (!fig.log_y || y > 0.0))
            .collect();
        let style = palette_color(c.color).stroke_width(2);
        match c.marker {
            CurveMarker::None => {}
            CurveMarker::Dot => {
                let fill = palette_color(c.color).filled();
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 5, fill)))?;
            }
            CurveMarker::Cross => {
                let pen = palette_color(c.color).stroke_width(3);
                chart.draw_series(pts.iter().map(|&p| Cross::new(p, 7, pen)))?;
            }
        }
        if c.dashed {
            chart.draw_series(DashedLineSeries::new(pts, 9, 6, style))?;
        } else {
            chart.draw_series(LineSeries::new(pts, style))?;
        }
    }
    Ok(())
}
