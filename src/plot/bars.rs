//! Grouped bar chart like the paper's Fig. 7 (survival % per policy, in vs out of distribution),
//! with optional interval bars.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::error::PlotError;
use super::font::ensure_font;
use super::legend::{
    draw_row_legend, row_legend_height, text_width, title_width, LegendEntry, Swatch,
};
use super::output::{render, Canvas, DrawFailure, ImageFormat};
use super::style::{
    anchored, bold, palette_color, text, AXIS_DESC_SIZE, GRID_COLOR, NOTE_SIZE, TICK_SIZE,
    TITLE_SIZE,
};
use super::ticks::{format_tick, format_value, nice_ceiling, tick_decimals};

/// One series of bars (e.g. one policy), one bar per group.
#[derive(Clone, Debug)]
pub struct BarSeries {
    /// Legend label.
    pub name: String,
    /// Palette index (see [`palette_color`]); keep it fixed per policy across figures.
    pub color: usize,
    /// One value per group; NaN = no bar.
    pub values: Vec<f64>,
    /// Optional (low, high) interval per group (e.g. 95 %), drawn as an error bar; NaN = none.
    pub intervals: Option<Vec<(f64, f64)>>,
}

/// A grouped bar chart: groups along x, one bar per series inside each group.
#[derive(Clone, Debug)]
pub struct BarChart {
    /// Figure title.
    pub title: String,
    /// Vertical axis description (e.g. "survival [%]").
    pub y_label: String,
    /// Group names along x (e.g. "in distribution", "out of distribution").
    pub groups: Vec<String>,
    /// The series, drawn left to right inside each group.
    pub series: Vec<BarSeries>,
    /// Vertical range; `None` = from 0 (or the lowest value) to a rounded-up maximum with room
    /// for the value labels.
    pub y_range: Option<(f64, f64)>,
    /// Print each bar's value above it.
    pub show_values: bool,
}

/// Draws the chart to `stem.png` / `stem.svg`; returns the written paths.
pub fn draw_bar_chart(
    chart: &BarChart,
    stem: &Path,
    formats: &[ImageFormat],
) -> Result<Vec<PathBuf>, PlotError> {
    // Layout measures text, so the font must be registered first.
    ensure_font()?;
    let canvas = BarCanvas::new(chart, stem)?;
    render(&canvas, stem, formats)
}

const MARGIN: i32 = 14;
const TITLE_H: i32 = 44;
const PLOT_H: i32 = 340;
const X_AREA: i32 = 44;
const BAR_PX: i32 = 46;
const GROUP_GAP_PX: i32 = 44;
/// Share of a group's width taken by its bars.
const GROUP_FILL: f64 = 0.82;

struct BarCanvas<'a> {
    chart: &'a BarChart,
    y_range: (f64, f64),
    y_area: i32,
    width: i32,
    legend_h: i32,
    entries: Vec<LegendEntry>,
}

impl<'a> BarCanvas<'a> {
    fn new(chart: &'a BarChart, stem: &Path) -> Result<Self, PlotError> {
        let invalid = |message: String| PlotError::InvalidData {
            path: stem.to_path_buf(),
            message,
        };
        if chart.groups.is_empty() || chart.series.is_empty() {
            return Err(invalid(format!(
                "need at least one group and one series, got {} groups and {} series",
                chart.groups.len(),
                chart.series.len()
            )));
        }
        let n = chart.groups.len();
        let mut top = f64::NEG_INFINITY;
        let mut bottom = 0f64;
        for s in &chart.series {
            if s.values.len() != n {
                return Err(invalid(format!(
                    "series {}: expected {n} values (one per group), got {}",
                    s.name,
                    s.values.len()
                )));
            }
            if let Some(iv) = &s.intervals {
                if iv.len() != n {
                    return Err(invalid(format!(
                        "series {}: expected {n} intervals (one per group), got {}",
                        s.name,
                        iv.len()
                    )));
                }
            }
            let ends = s.intervals.iter().flatten().flat_map(|&(lo, hi)| [lo, hi]);
            for v in s
                .values
                .iter()
                .copied()
                .chain(ends)
                .filter(|v| v.is_finite())
            {
                top = top.max(v);
                bottom = bottom.min(v);
            }
        }
        let y_range = match chart.y_range {
            Some((lo, hi)) if lo.is_finite() && hi.is_finite() && lo < hi => (lo, hi),
            Some((lo, hi)) => {
                return Err(invalid(format!(
                    "y_range must be finite with min < max, got ({lo}, {hi})"
                )))
            }
            None => {
                let hi = if top > 0.0 {
                    nice_ceiling(top * 1.12)
                } else {
                    1.0
                };
                let lo = if bottom < 0.0 {
                    -nice_ceiling(-bottom * 1.12)
                } else {
                    0.0
                };
                (lo, hi)
            }
        };
        let dec = tick_decimals(y_range.0, y_range.1, 6);
        let tick_w = [y_range.0, y_range.1]
            .iter()
            .map(|&v| text_width(&format_tick(v, dec), TICK_SIZE))
            .max()
            .unwrap_or(30);
        let y_area = tick_w + 16 + AXIS_DESC_SIZE as i32 + 12;
        let series_n = chart.series.len() as i32;
        let plot_w = (n as i32 * (series_n * BAR_PX + GROUP_GAP_PX)).max(360);
        let group_label_w = chart
            .groups
            .iter()
            .map(|g| text_width(g, AXIS_DESC_SIZE))
            .max()
            .unwrap_or(0);
        let plot_w = plot_w.max(n as i32 * (group_label_w + 20));
        let width =
            (2 * MARGIN + y_area + plot_w + 16).max(title_width(&chart.title) + 2 * MARGIN + 20);
        let entries: Vec<LegendEntry> = chart
            .series
            .iter()
            .map(|s| LegendEntry {
                label: s.name.clone(),
                swatch: Swatch::Bar(palette_color(s.color)),
            })
            .collect();
        let legend_h = row_legend_height(&entries, width - 2 * MARGIN);
        Ok(BarCanvas {
            chart,
            y_range,
            y_area,
            width,
            legend_h,
            entries,
        })
    }
}

impl Canvas for BarCanvas<'_> {
    fn size(&self) -> (u32, u32) {
        let h = MARGIN + TITLE_H + self.legend_h + 8 + PLOT_H + X_AREA + MARGIN;
        (self.width as u32, h as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawFailure> {
        let bc = self.chart;
        let w = self.width;
        root.draw(&Text::new(
            bc.title.clone(),
            (w / 2, MARGIN + TITLE_H / 2),
            anchored(bold(TITLE_SIZE), HPos::Center, VPos::Center),
        ))?;
        draw_row_legend(root, &self.entries, w / 2, MARGIN + TITLE_H, w - 2 * MARGIN)?;

        let top = MARGIN + TITLE_H + self.legend_h + 8;
        let area = root
            .clone()
            .shrink((MARGIN, top), (w - 2 * MARGIN, PLOT_H + X_AREA));
        let (ylo, yhi) = self.y_range;
        let n = bc.groups.len();
        let mut chart = ChartBuilder::on(&area)
            .margin_right(16)
            .x_label_area_size(X_AREA)
            .y_label_area_size(self.y_area)
            .build_cartesian_2d(0f64..n as f64, ylo..yhi)?;
        let dec = tick_decimals(ylo, yhi, 6);
        let fy = move |v: &f64| format_tick(*v, dec);
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .y_labels(8)
            .max_light_lines(0)
            .bold_line_style(GRID_COLOR.stroke_width(1))
            .label_style(text(TICK_SIZE))
            .axis_desc_style(text(AXIS_DESC_SIZE))
            .y_label_formatter(&fy)
            .y_desc(bc.y_label.clone())
            .draw()?;

        let base = 0f64.clamp(ylo, yhi);
        let bw = GROUP_FILL / bc.series.len() as f64;
        let x_of = |g: usize, s: usize| g as f64 + 0.5 * (1.0 - GROUP_FILL) + s as f64 * bw;
        for (s, series) in bc.series.iter().enumerate() {
            let color = palette_color(series.color);
            chart.draw_series(
                series
                    .values
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.is_finite())
                    .map(|(g, &v)| {
                        let x0 = x_of(g, s) + 0.08 * bw;
                        let x1 = x_of(g, s) + 0.92 * bw;
                        Rectangle::new([(x0, base), (x1, v.clamp(ylo, yhi))], color.filled())
                    }),
            )?;
            if let Some(iv) = &series.intervals {
                for (g, &(lo, hi)) in iv.iter().enumerate() {
                    if !(lo.is_finite() && hi.is_finite()) {
                        continue;
                    }
                    let xc = x_of(g, s) + 0.5 * bw;
                    let cap = 0.2 * bw;
                    let style = BLACK.stroke_width(2);
                    chart.draw_series([
                        PathElement::new(vec![(xc, lo), (xc, hi)], style),
                        PathElement::new(vec![(xc - cap, lo), (xc + cap, lo)], style),
                        PathElement::new(vec![(xc - cap, hi), (xc + cap, hi)], style),
                    ])?;
                }
            }
        }
        if bc.show_values {
            for (s, series) in bc.series.iter().enumerate() {
                for (g, &v) in series.values.iter().enumerate() {
                    if !v.is_finite() {
                        continue;
                    }
                    let hi = series
                        .intervals
                        .as_ref()
                        .map(|iv| iv[g].1)
                        .filter(|h| h.is_finite())
                        .unwrap_or(v)
                        .max(v);
                    let (px, py) = chart.backend_coord(&(x_of(g, s) + 0.5 * bw, hi.min(yhi)));
                    root.draw(&Text::new(
                        format_value(v),
                        (px, py - 4),
                        anchored(text(NOTE_SIZE), HPos::Center, VPos::Bottom),
                    ))?;
                }
            }
        }
        for (g, name) in bc.groups.iter().enumerate() {
            let (px, py) = chart.backend_coord(&(g as f64 + 0.5, ylo));
            root.draw(&Text::new(
                name.clone(),
                (px, py + 12),
                anchored(text(AXIS_DESC_SIZE), HPos::Center, VPos::Top),
            ))?;
        }
        Ok(())
    }
}
