//! Grid of heatmaps in the layout of the paper's Fig. 6: one row per metric, one column per
//! policy, each panel a heatmap over the commanded (vx, vy) cells, a colour bar per row and the
//! training range outlined.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::colormap::Colormap;
use super::error::PlotError;
use super::font::ensure_font;
use super::legend::{text_width, title_width};
use super::output::{render, Canvas, DrawFailure, ImageFormat};
use super::style::{
    anchored, bold, text, AXIS_DESC_SIZE, NOTE_SIZE, PANEL_TITLE_SIZE, SECONDARY_TEXT, TICK_SIZE,
    TITLE_SIZE,
};
use super::ticks::{format_tick, tick_decimals};

/// An axis-aligned box in data coordinates, `x = (min, max)`, `y = (min, max)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RangeBox {
    /// Range along the horizontal axis.
    pub x: (f64, f64),
    /// Range along the vertical axis.
    pub y: (f64, f64),
}

/// One metric drawn for every policy, sharing one colour scale.
#[derive(Clone, Debug)]
pub struct HeatmapRow {
    /// Metric name; labels the row's colour bar (e.g. "scaled error ε").
    pub metric: String,
    /// Colour map of the row.
    pub colormap: Colormap,
    /// Colour-scale range; `None` uses min..max of the row's finite values. Values outside clamp.
    pub range: Option<(f64, f64)>,
    /// One panel per column: `values[iy * nx + ix]` for `x_centers[ix]`, `y_centers[iy]`; NaN =
    /// missing (drawn blank).
    pub panels: Vec<Vec<f64>>,
}

/// A figure of heatmap panels (one gait of Fig. 6).
#[derive(Clone, Debug)]
pub struct HeatmapGrid {
    /// Figure title (e.g. "Trot").
    pub title: String,
    /// Horizontal axis description (e.g. "vx [m/s]").
    pub x_label: String,
    /// Vertical axis description (e.g. "vy [m/s]").
    pub y_label: String,
    /// Cell centres along x, strictly increasing.
    pub x_centers: Vec<f64>,
    /// Cell centres along y, strictly increasing.
    pub y_centers: Vec<f64>,
    /// Column (policy) names, drawn above the first row.
    pub columns: Vec<String>,
    /// Rows, one per metric.
    pub rows: Vec<HeatmapRow>,
    /// Training range: the outline encloses every cell whose centre lies inside it.
    pub outline: Option<RangeBox>,
}

/// Averages scattered `(x, y, value)` samples into a panel on the given cell centres.
///
/// A sample belongs to the cell whose centre is nearest, within half the local spacing; samples
/// outside the grid and NaN values are dropped; cells without samples are NaN. Several samples in
/// one cell (seeds, repeats) are averaged.
pub fn panel_from_cells(
    x_centers: &[f64],
    y_centers: &[f64],
    cells: impl IntoIterator<Item = (f64, f64, f64)>,
) -> Vec<f64> {
    let nx = x_centers.len();
    let mut sum = vec![0.0; nx * y_centers.len()];
    let mut count = vec![0usize; sum.len()];
    for (x, y, v) in cells {
        if !v.is_finite() {
            continue;
        }
        if let (Some(ix), Some(iy)) = (nearest_cell(x_centers, x), nearest_cell(y_centers, y)) {
            sum[iy * nx + ix] += v;
            count[iy * nx + ix] += 1;
        }
    }
    sum.iter()
        .zip(&count)
        .map(|(s, &n)| if n > 0 { s / n as f64 } else { f64::NAN })
        .collect()
}

fn nearest_cell(centers: &[f64], v: f64) -> Option<usize> {
    if !v.is_finite() {
        return None;
    }
    let edges = cell_edges(centers);
    (0..centers.len()).find(|&i| {
        let tol = 1e-9 * (edges[i + 1] - edges[i]).abs().max(1.0);
        (edges[i] - tol..=edges[i + 1] + tol).contains(&v)
    })
}

/// Cell boundaries: midpoints between centres, ends extended by half the neighbouring spacing.
fn cell_edges(centers: &[f64]) -> Vec<f64> {
    match centers.len() {
        0 => vec![],
        1 => vec![centers[0] - 0.05, centers[0] + 0.05],
        n => {
            let mut e = Vec::with_capacity(n + 1);
            e.push(centers[0] - 0.5 * (centers[1] - centers[0]));
            for w in centers.windows(2) {
                e.push(0.5 * (w[0] + w[1]));
            }
            e.push(centers[n - 1] + 0.5 * (centers[n - 1] - centers[n - 2]));
            e
        }
    }
}

/// Draws the grid to `stem.png` / `stem.svg`; returns the written paths.
pub fn draw_heatmap_grid(
    figure: &HeatmapGrid,
    stem: &Path,
    formats: &[ImageFormat],
) -> Result<Vec<PathBuf>, PlotError> {
    // Layout measures text, so the font must be registered first.
    ensure_font()?;
    let canvas = HeatmapCanvas::new(figure, stem)?;
    render(&canvas, stem, formats)
}

const MARGIN: i32 = 14;
const TITLE_H: i32 = 44;
const HEADER_H: i32 = 30;
const X_LABEL_H: i32 = 58;
const COL_GAP: i32 = 14;
const ROW_GAP: i32 = 18;
const CB_GAP: i32 = 22;
const CB_W: i32 = 20;
const PANEL_W: i32 = 260;
const OUTLINE_COLOR: RGBColor = RGBColor(0xe3, 0x1a, 0x1c);
const OUTLINE_NOTE: &str = "red box: training range";

struct HeatmapCanvas<'a> {
    fig: &'a HeatmapGrid,
    x_edges: Vec<f64>,
    y_edges: Vec<f64>,
    ranges: Vec<(f64, f64)>,
    /// (ix_min, ix_max, iy_min, iy_max) of the outlined cells.
    outline: Option<(usize, usize, usize, usize)>,
    panel_h: i32,
    y_label_w: i32,
    cb_label_w: i32,
}

impl<'a> HeatmapCanvas<'a> {
    fn new(fig: &'a HeatmapGrid, stem: &Path) -> Result<Self, PlotError> {
        let invalid = |message: String| PlotError::InvalidData {
            path: stem.to_path_buf(),
            message,
        };
        for (name, c) in [("x_centers", &fig.x_centers), ("y_centers", &fig.y_centers)] {
            if c.is_empty() || c.iter().any(|v| !v.is_finite()) {
                return Err(invalid(format!(
                    "{name} must be non-empty and finite, got {c:?}"
                )));
            }
            if c.windows(2).any(|w| w[1] <= w[0]) {
                return Err(invalid(format!(
                    "{name} must be strictly increasing, got {c:?}"
                )));
            }
        }
        if fig.columns.is_empty() || fig.rows.is_empty() {
            return Err(invalid(format!(
                "need at least one column and one row, got {} columns and {} rows",
                fig.columns.len(),
                fig.rows.len()
            )));
        }
        let cells = fig.x_centers.len() * fig.y_centers.len();
        let mut ranges = Vec::with_capacity(fig.rows.len());
        for (r, row) in fig.rows.iter().enumerate() {
            if row.panels.len() != fig.columns.len() {
                return Err(invalid(format!(
                    "row {r} ({}): expected {} panels (one per column), got {}",
                    row.metric,
                    fig.columns.len(),
                    row.panels.len()
                )));
            }
            for (c, p) in row.panels.iter().enumerate() {
                if p.len() != cells {
                    return Err(invalid(format!(
                        "row {r} ({}), column {c} ({}): expected {cells} values (nx × ny), got {}",
                        row.metric,
                        fig.columns[c],
                        p.len()
                    )));
                }
            }
            ranges.push(row_range(row).map_err(|m| invalid(format!("row {r}: {m}")))?);
        }
        let outline = match fig.outline {
            None => None,
            Some(b) => {
                let inside = |centers: &[f64], (lo, hi): (f64, f64)| {
                    let tol = 1e-9 * (hi - lo).abs().max(1.0);
                    let idx: Vec<usize> = (0..centers.len())
                        .filter(|&i| (lo - tol..=hi + tol).contains(&centers[i]))
                        .collect();
                    idx.first().copied().zip(idx.last().copied())
                };
                match (inside(&fig.x_centers, b.x), inside(&fig.y_centers, b.y)) {
                    (Some((x0, x1)), Some((y0, y1))) => Some((x0, x1, y0, y1)),
                    // A training range with no cell centre inside has nothing to outline.
                    _ => None,
                }
            }
        };
        let x_edges = cell_edges(&fig.x_centers);
        let y_edges = cell_edges(&fig.y_centers);
        let aspect =
            (y_edges[y_edges.len() - 1] - y_edges[0]) / (x_edges[x_edges.len() - 1] - x_edges[0]);
        let panel_h = (PANEL_W as f64 * aspect).clamp(120.0, 420.0).round() as i32;
        let y_label_w = axis_label_width(&y_edges) + 16 + AXIS_DESC_SIZE as i32 + 10;
        let cb_label_w = ranges
            .iter()
            .map(|&(lo, hi)| axis_label_width(&[lo, hi]))
            .max()
            .unwrap_or(30)
            + 12
            + AXIS_DESC_SIZE as i32
            + 6;
        Ok(HeatmapCanvas {
            fig,
            x_edges,
            y_edges,
            ranges,
            outline,
            panel_h,
            y_label_w,
            cb_label_w,
        })
    }

    fn panel_left(&self, c: usize) -> i32 {
        MARGIN + self.y_label_w + c as i32 * (PANEL_W + COL_GAP)
    }

    fn panel_top(&self, r: usize) -> i32 {
        MARGIN + TITLE_H + HEADER_H + r as i32 * (self.panel_h + ROW_GAP)
    }

    fn colorbar_left(&self) -> i32 {
        self.panel_left(self.fig.columns.len()) - COL_GAP + CB_GAP
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        r: usize,
        c: usize,
    ) -> Result<(), DrawFailure> {
        let fig = self.fig;
        let row = &fig.rows[r];
        let (lo, hi) = self.ranges[r];
        let xl = if r + 1 == fig.rows.len() {
            X_LABEL_H - 12
        } else {
            0
        };
        let yl = if c == 0 { self.y_label_w } else { 0 };
        let area = root.clone().shrink(
            (self.panel_left(c) - yl, self.panel_top(r)),
            (PANEL_W + yl, self.panel_h + xl),
        );
        let (x0, x1) = (self.x_edges[0], self.x_edges[self.x_edges.len() - 1]);
        let (y0, y1) = (self.y_edges[0], self.y_edges[self.y_edges.len() - 1]);
        let mut chart = ChartBuilder::on(&area)
            .x_label_area_size(xl)
            .y_label_area_size(yl)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        let x_dec = tick_decimals(x0, x1, 7);
        let y_dec = tick_decimals(y0, y1, 7);
        let fx = move |v: &f64| format_tick(*v, x_dec);
        let fy = move |v: &f64| format_tick(*v, y_dec);
        let mut mesh = chart.configure_mesh();
        mesh.disable_mesh()
            .set_all_tick_mark_size(5)
            .x_labels(7)
            .y_labels(7)
            .label_style(text(TICK_SIZE))
            .axis_desc_style(text(AXIS_DESC_SIZE))
            .x_label_formatter(&fx)
            .y_label_formatter(&fy);
        if xl == 0 {
            mesh.disable_x_axis();
        } else {
            mesh.x_desc(fig.x_label.clone());
        }
        if yl == 0 {
            mesh.disable_y_axis();
        } else {
            mesh.y_desc(fig.y_label.clone());
        }
        mesh.draw()?;

        let nx = fig.x_centers.len();
        let values = &row.panels[c];
        let xe = &self.x_edges;
        let ye = &self.y_edges;
        chart.draw_series(
            values
                .iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .map(|(k, &v)| {
                    let (ix, iy) = (k % nx, k / nx);
                    Rectangle::new(
                        [(xe[ix], ye[iy]), (xe[ix + 1], ye[iy + 1])],
                        row.colormap.color_in(v, lo, hi).filled(),
                    )
                }),
        )?;
        if let Some((ix0, ix1, iy0, iy1)) = self.outline {
            let (x0, x1, y0, y1) = (xe[ix0], xe[ix1 + 1], ye[iy0], ye[iy1 + 1]);
            let xm = 0.5 * (x0 + x1);
            // A path, not a Rectangle: plotters' SVG backend drops a rectangle's stroke width.
            // It starts mid-edge so every corner is a join (no notch at the closing corner).
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(xm, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0), (xm, y0)],
                OUTLINE_COLOR.stroke_width(3),
            )))?;
        }
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x0, y0), (x1, y1)],
            BLACK.stroke_width(1),
        )))?;
        Ok(())
    }

    fn draw_colorbar<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        r: usize,
    ) -> Result<(), DrawFailure> {
        let row = &self.fig.rows[r];
        let (lo, hi) = self.ranges[r];
        let area = root.clone().shrink(
            (self.colorbar_left(), self.panel_top(r)),
            (CB_W + self.cb_label_w, self.panel_h),
        );
        let mut chart = ChartBuilder::on(&area)
            .set_label_area_size(LabelAreaPosition::Right, self.cb_label_w)
            .build_cartesian_2d(0f64..1f64, lo..hi)?;
        const STEPS: usize = 128;
        let d = (hi - lo) / STEPS as f64;
        chart.draw_series((0..STEPS).map(|k| {
            let t = (k as f64 + 0.5) / STEPS as f64;
            Rectangle::new(
                [(0.0, lo + k as f64 * d), (1.0, lo + (k + 1) as f64 * d)],
                row.colormap.color(t).filled(),
            )
        }))?;
        let dec = tick_decimals(lo, hi, 6);
        let fy = move |v: &f64| format_tick(*v, dec);
        chart
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .set_all_tick_mark_size(5)
            .y_labels(6)
            .label_style(text(TICK_SIZE))
            .axis_desc_style(text(AXIS_DESC_SIZE))
            .y_label_formatter(&fy)
            .y_desc(row.metric.clone())
            .draw()?;
        chart.draw_series(std::iter::once(Rectangle::new(
            [(0.0, lo), (1.0, hi)],
            BLACK.stroke_width(1),
        )))?;
        Ok(())
    }
}

impl Canvas for HeatmapCanvas<'_> {
    fn size(&self) -> (u32, u32) {
        let rows = self.fig.rows.len() as i32;
        let w = (self.colorbar_left() + CB_W + self.cb_label_w + MARGIN)
            .max(title_width(&self.fig.title) + 2 * MARGIN);
        let h = self.panel_top(0) + rows * self.panel_h + (rows - 1) * ROW_GAP + X_LABEL_H + MARGIN;
        (w as u32, h as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawFailure> {
        let fig = self.fig;
        let (w, h) = self.size();
        root.draw(&Text::new(
            fig.title.clone(),
            (w as i32 / 2, MARGIN + TITLE_H / 2),
            anchored(bold(TITLE_SIZE), HPos::Center, VPos::Center),
        ))?;
        for (c, name) in fig.columns.iter().enumerate() {
            root.draw(&Text::new(
                name.clone(),
                (
                    self.panel_left(c) + PANEL_W / 2,
                    MARGIN + TITLE_H + HEADER_H / 2,
                ),
                anchored(text(PANEL_TITLE_SIZE), HPos::Center, VPos::Center),
            ))?;
        }
        for r in 0..fig.rows.len() {
            for c in 0..fig.columns.len() {
                self.draw_panel(root, r, c)?;
            }
            self.draw_colorbar(root, r)?;
        }
        if self.outline.is_some() {
            let note = text(NOTE_SIZE).color(&SECONDARY_TEXT);
            root.draw(&Text::new(
                OUTLINE_NOTE,
                (w as i32 - MARGIN, h as i32 - MARGIN),
                anchored(note, HPos::Right, VPos::Bottom),
            ))?;
        }
        Ok(())
    }
}

/// Colour range of a row: the explicit one, else min..max of its finite values.
fn row_range(row: &HeatmapRow) -> Result<(f64, f64), String> {
    if let Some((lo, hi)) = row.range {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(format!(
                "range must be finite with min < max, got ({lo}, {hi})"
            ));
        }
        return Ok((lo, hi));
    }
    let finite = row
        .panels
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite());
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo > hi {
        return Ok((0.0, 1.0));
    }
    if lo == hi {
        let d = (lo.abs() * 0.05).max(0.5);
        return Ok((lo - d, hi + d));
    }
    Ok((lo, hi))
}

/// Widest tick label expected on an axis over `values`' span.
fn axis_label_width(values: &[f64]) -> i32 {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let dec = tick_decimals(lo, hi, 7);
    [lo, hi, -hi.abs().max(lo.abs())]
        .iter()
        .map(|&v| text_width(&format_tick(v, dec), TICK_SIZE))
        .max()
        .unwrap_or(30)
}
