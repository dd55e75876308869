//! Polar plot like the paper's Fig. 5: achieved velocity (direction and magnitude) per commanded
//! direction over 0..360°, per policy, with the commanded velocity as a green reference.
//!
//! Angles are in degrees, 0° = +x (forward) pointing right, counter-clockwise (90° = +y, left).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::error::PlotError;
use super::font::ensure_font;
use super::legend::{draw_row_legend, row_legend_height, LegendEntry, Swatch};
use super::legend::{text_width, title_width};
use super::output::{render, Canvas, DrawFailure, ImageFormat};
use super::style::{
    anchored, bold, palette_color, text, GRID_COLOR, NOTE_SIZE, PANEL_TITLE_SIZE, REFERENCE_COLOR,
    SECONDARY_TEXT, TICK_SIZE, TITLE_SIZE,
};
use super::ticks::{format_tick, nice_step, tick_decimals};

/// A point in polar coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolarPoint {
    /// Direction in degrees (0° = +x, counter-clockwise).
    pub angle_deg: f64,
    /// Distance from the centre (e.g. speed in m/s); negative radii point the opposite way.
    pub radius: f64,
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PolarMark {
    /// A ray from the centre to every point, with a dot at its tip.
    Rays,
    /// A closed line through the points in angle order, with dots.
    Line,
    /// Dots only.
    Points,
}

/// One series of polar points.
#[derive(Clone, Debug)]
pub struct PolarSeries {
    /// Legend label (and panel title with [`PolarLayout::PanelPerSeries`]).
    pub label: String,
    /// Palette index (see [`palette_color`]); ignored for the reference, which is green.
    pub color: usize,
    /// Drawing style.
    pub mark: PolarMark,
    /// The points; non-finite ones are skipped.
    pub points: Vec<PolarPoint>,
}

/// Whether all series share one panel or each gets its own (with the reference repeated).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PolarLayout {
    /// All series in one panel.
    Overlay,
    /// One panel per series, side by side.
    PanelPerSeries,
}

/// A polar figure.
#[derive(Clone, Debug)]
pub struct PolarFigure {
    /// Figure title.
    pub title: String,
    /// What the radius means (e.g. "velocity [m/s]"); noted under the panels.
    pub radial_label: String,
    /// Outer ring radius; `None` = largest |radius| rounded up to a ring step.
    pub r_max: Option<f64>,
    /// Panel arrangement.
    pub layout: PolarLayout,
    /// Reference drawn in green under every panel's data (e.g. the commanded velocity).
    pub reference: Option<PolarSeries>,
    /// The series (e.g. one per policy).
    pub series: Vec<PolarSeries>,
}

/// Draws the figure to `stem.png` / `stem.svg`; returns the written paths.
pub fn draw_polar(
    figure: &PolarFigure,
    stem: &Path,
    formats: &[ImageFormat],
) -> Result<Vec<PathBuf>, PlotError> {
    // Layout measures text, so the font must be registered first.
    ensure_font()?;
    let canvas = PolarCanvas::new(figure, stem)?;
    render(&canvas, stem, formats)
}

const MARGIN: i32 = 14;
const TITLE_H: i32 = 44;
const CAPTION_H: i32 = 30;
const PANEL: i32 = 400;
const PANEL_GAP: i32 = 16;
const NOTE_H: i32 = 26;
/// Data half-width of a panel relative to the outer ring: room for the angle labels.
const PANEL_EXTENT: f64 = 1.3;

struct PolarCanvas<'a> {
    fig: &'a PolarFigure,
    r_max: f64,
    ring_step: f64,
    entries: Vec<LegendEntry>,
    legend_h: i32,
}

impl<'a> PolarCanvas<'a> {
    fn new(fig: &'a PolarFigure, stem: &Path) -> Result<Self, PlotError> {
        if fig.series.is_empty() && fig.reference.is_none() {
            return Err(PlotError::InvalidData {
                path: stem.to_path_buf(),
                message: "no series and no reference to draw".to_string(),
            });
        }
        let largest = fig
            .series
            .iter()
            .chain(fig.reference.iter())
            .flat_map(|s| s.points.iter())
            .filter(|p| p.angle_deg.is_finite() && p.radius.is_finite())
            .map(|p| p.radius.abs())
            .fold(0.0, f64::max);
        let r_max = match fig.r_max {
            Some(r) if r.is_finite() && r > 0.0 => r,
            Some(r) => {
                return Err(PlotError::InvalidData {
                    path: stem.to_path_buf(),
                    message: format!("r_max must be finite and > 0, got {r}"),
                })
            }
            None => {
                let step = nice_step(largest / 5.0);
                ((largest / step - 1e-9).ceil().max(1.0)) * step
            }
        };
        let ring_step = nice_step(r_max / 5.0);
        let mut entries = Vec::new();
        if let Some(r) = &fig.reference {
            entries.push(entry(r, REFERENCE_COLOR));
        }
        entries.extend(fig.series.iter().map(|s| entry(s, palette_color(s.color))));
        let mut canvas = PolarCanvas {
            fig,
            r_max,
            ring_step,
            entries,
            legend_h: 0,
        };
        canvas.legend_h = row_legend_height(&canvas.entries, canvas.width() - 2 * MARGIN);
        Ok(canvas)
    }

    fn panels(&self) -> usize {
        match self.fig.layout {
            PolarLayout::Overlay => 1,
            PolarLayout::PanelPerSeries => self.fig.series.len().max(1),
        }
    }

    fn caption_h(&self) -> i32 {
        match self.fig.layout {
            PolarLayout::Overlay => 0,
            PolarLayout::PanelPerSeries => CAPTION_H,
        }
    }

    fn panels_width(&self) -> i32 {
        let n = self.panels() as i32;
        n * PANEL + (n - 1) * PANEL_GAP
    }

    fn width(&self) -> i32 {
        (2 * MARGIN + self.panels_width()).max(2 * MARGIN + title_width(&self.fig.title) + 20)
    }

    /// Left edge of the first panel (panels are centred when the title is wider).
    fn panels_left(&self) -> i32 {
        (self.width() - self.panels_width()) / 2
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        left: i32,
        top: i32,
        series: &[&PolarSeries],
    ) -> Result<(), DrawFailure> {
        let area = root.clone().shrink((left, top), (PANEL, PANEL));
        let l = self.r_max * PANEL_EXTENT;
        let mut chart = ChartBuilder::on(&area).build_cartesian_2d(-l..l, -l..l)?;
        let r_max = self.r_max;
        let at = |deg: f64, r: f64| {
            let a = deg.to_radians();
            (r * a.cos(), r * a.sin())
        };
        let step = self.ring_step;
        let mut rings: Vec<f64> = (1..)
            .map(|k| k as f64 * step)
            .take_while(|r| *r < r_max * (1.0 - 1e-9))
            .collect();
        rings.push(r_max);
        for (k, &r) in rings.iter().enumerate() {
            let color = if k + 1 == rings.len() {
                SECONDARY_TEXT
            } else {
                GRID_COLOR
            };
            chart.draw_series(std::iter::once(PathElement::new(
                (0..=180).map(|i| at(i as f64 * 2.0, r)).collect::<Vec<_>>(),
                color.stroke_width(1),
            )))?;
        }
        chart.draw_series((0..12).map(|i| {
            PathElement::new(
                vec![(0.0, 0.0), at(i as f64 * 30.0, r_max)],
                GRID_COLOR.stroke_width(1),
            )
        }))?;
        for i in 0..12 {
            let deg = i as f64 * 30.0;
            let (c, s) = (deg.to_radians().cos(), deg.to_radians().sin());
            let h = if c > 0.3 {
                HPos::Left
            } else if c < -0.3 {
                HPos::Right
            } else {
                HPos::Center
            };
            let v = if s > 0.3 {
                VPos::Bottom
            } else if s < -0.3 {
                VPos::Top
            } else {
                VPos::Center
            };
            let (px, py) = chart.backend_coord(&at(deg, r_max * 1.05));
            root.draw(&Text::new(
                format!("{deg:.0}°"),
                (px, py),
                anchored(text(TICK_SIZE), h, v),
            ))?;
        }
        if let Some(r) = &self.fig.reference {
            draw_series(&mut chart, r, REFERENCE_COLOR)?;
        }
        for s in series {
            draw_series(&mut chart, s, palette_color(s.color))?;
        }
        // Ring labels last, on white, so rays never hide them.
        let dec = tick_decimals(0.0, r_max, rings.len());
        for &r in &rings {
            let label = format_tick(r, dec);
            let (px, py) = chart.backend_coord(&at(22.5, r));
            let tw = text_width(&label, NOTE_SIZE);
            let th = NOTE_SIZE as i32;
            root.draw(&Rectangle::new(
                [
                    (px - tw / 2 - 2, py - th / 2 - 1),
                    (px + tw / 2 + 2, py + th / 2 + 1),
                ],
                WHITE.mix(0.85).filled(),
            ))?;
            root.draw(&Text::new(
                label,
                (px, py),
                anchored(
                    text(NOTE_SIZE).color(&SECONDARY_TEXT),
                    HPos::Center,
                    VPos::Center,
                ),
            ))?;
        }
        Ok(())
    }
}

fn entry(s: &PolarSeries, color: RGBColor) -> LegendEntry {
    LegendEntry {
        label: s.label.clone(),
        swatch: match s.mark {
            PolarMark::Points => Swatch::Marker(color),
            PolarMark::Rays | PolarMark::Line => Swatch::Line {
                color,
                dashed: false,
            },
        },
    }
}

fn draw_series<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    s: &PolarSeries,
    color: RGBColor,
) -> Result<(), DrawFailure> {
    let mut pts: Vec<PolarPoint> = s
        .points
        .iter()
        .copied()
        .filter(|p| p.angle_deg.is_finite() && p.radius.is_finite())
        .collect();
    let xy = |p: &PolarPoint| {
        let a = p.angle_deg.to_radians();
        (p.radius * a.cos(), p.radius * a.sin())
    };
    match s.mark {
        PolarMark::Rays => {
            chart.draw_series(
                pts.iter()
                    .map(|p| PathElement::new(vec![(0.0, 0.0), xy(p)], color.stroke_width(2))),
            )?;
        }
        PolarMark::Line => {
            pts.sort_by(|a, b| {
                a.angle_deg
                    .rem_euclid(360.0)
                    .total_cmp(&b.angle_deg.rem_euclid(360.0))
            });
            let mut line: Vec<(f64, f64)> = pts.iter().map(xy).collect();
            if line.len() >= 3 {
                line.push(line[0]);
            }
            chart.draw_series(std::iter::once(PathElement::new(
                line,
                color.stroke_width(2),
            )))?;
        }
        PolarMark::Points => {}
    }
    let radius = if s.mark == PolarMark::Points { 4 } else { 3 };
    chart.draw_series(
        pts.iter()
            .map(|p| Circle::new(xy(p), radius, color.filled())),
    )?;
    Ok(())
}

impl Canvas for PolarCanvas<'_> {
    fn size(&self) -> (u32, u32) {
        let h = MARGIN + TITLE_H + self.legend_h + self.caption_h() + PANEL + NOTE_H + MARGIN;
        (self.width() as u32, h as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawFailure> {
        let fig = self.fig;
        let w = self.width();
        root.draw(&Text::new(
            fig.title.clone(),
            (w / 2, MARGIN + TITLE_H / 2),
            anchored(bold(TITLE_SIZE), HPos::Center, VPos::Center),
        ))?;
        draw_row_legend(root, &self.entries, w / 2, MARGIN + TITLE_H, w - 2 * MARGIN)?;
        let top = MARGIN + TITLE_H + self.legend_h;
        match fig.layout {
            PolarLayout::Overlay => {
                let all: Vec<&PolarSeries> = fig.series.iter().collect();
                self.draw_panel(root, self.panels_left(), top, &all)?;
            }
            PolarLayout::PanelPerSeries => {
                for (i, s) in fig.series.iter().enumerate() {
                    let left = self.panels_left() + i as i32 * (PANEL + PANEL_GAP);
                    root.draw(&Text::new(
                        s.label.clone(),
                        (left + PANEL / 2, top + CAPTION_H / 2),
                        anchored(text(PANEL_TITLE_SIZE), HPos::Center, VPos::Center),
                    ))?;
                    self.draw_panel(root, left, top + CAPTION_H, &[s])?;
                }
                if fig.series.is_empty() {
                    self.draw_panel(root, self.panels_left(), top + CAPTION_H, &[])?;
                }
            }
        }
        let note = format!("radius: {} · 0° = +x, counter-clockwise", fig.radial_label);
        root.draw(&Text::new(
            note,
            (w / 2, top + self.caption_h() + PANEL + NOTE_H / 2),
            anchored(
                text(NOTE_SIZE).color(&SECONDARY_TEXT),
                HPos::Center,
                VPos::Center,
            ),
        ))?;
        Ok(())
    }
}
