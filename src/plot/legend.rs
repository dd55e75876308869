//! Legends drawn outside the plotting area, so they never cover data.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::output::DrawFailure;
use super::style::{anchored, text, LEGEND_SIZE};

/// The symbol in front of a legend label.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Swatch {
    /// A filled box (bars).
    Bar(RGBColor),
    /// A line segment (curves, rays).
    Line { color: RGBColor, dashed: bool },
    /// A filled dot (points).
    Marker(RGBColor),
    /// A diagonal cross (a point apart from the curves, such as a baseline).
    Cross(RGBColor),
}

/// One legend entry.
#[derive(Clone, Debug)]
pub(crate) struct LegendEntry {
    pub(crate) label: String,
    pub(crate) swatch: Swatch,
}

const SWATCH_W: i32 = 30;
const SWATCH_GAP: i32 = 8;
const ENTRY_GAP: i32 = 26;
/// Height of one legend line.
pub(crate) const LEGEND_LINE_H: i32 = 26;

/// Width in pixels of `s` at `size`; a rough estimate when the font cannot measure it.
pub(crate) fn text_width(s: &str, size: f64) -> i32 {
    text(size)
        .font
        .box_size(s)
        .map(|(w, _)| w as i32)
        .unwrap_or_else(|_| (s.chars().count() as f64 * size * 0.6) as i32)
}

/// Width in pixels of `s` as a bold figure title.
pub(crate) fn title_width(s: &str) -> i32 {
    super::style::bold(super::style::TITLE_SIZE)
        .font
        .box_size(s)
        .map(|(w, _)| w as i32)
        .unwrap_or_else(|_| (s.chars().count() as f64 * super::style::TITLE_SIZE * 0.7) as i32)
}

fn entry_width(e: &LegendEntry) -> i32 {
    SWATCH_W + SWATCH_GAP + text_width(&e.label, LEGEND_SIZE)
}

/// Greedy split of the entries into lines no wider than `max_width`.
pub(crate) fn legend_lines(entries: &[LegendEntry], max_width: i32) -> Vec<Vec<usize>> {
    let mut lines: Vec<Vec<usize>> = Vec::new();
    let mut width = 0;
    for (i, e) in entries.iter().enumerate() {
        let w = entry_width(e);
        match lines.last_mut() {
            Some(line) if width + ENTRY_GAP + w <= max_width => {
                line.push(i);
                width += ENTRY_GAP + w;
            }
            _ => {
                lines.push(vec![i]);
                width = w;
            }
        }
    }
    lines
}

/// Height of the centred row legend of `entries` within `max_width`.
pub(crate) fn row_legend_height(entries: &[LegendEntry], max_width: i32) -> i32 {
    legend_lines(entries, max_width).len() as i32 * LEGEND_LINE_H
}

/// Widest entry, for a column legend.
pub(crate) fn column_legend_width(entries: &[LegendEntry]) -> i32 {
    entries.iter().map(entry_width).max().unwrap_or(0)
}

/// Draws `entries` in centred lines starting at `top`, wrapped to `max_width` around `center_x`.
pub(crate) fn draw_row_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    center_x: i32,
    top: i32,
    max_width: i32,
) -> Result<(), DrawFailure> {
    for (k, line) in legend_lines(entries, max_width).iter().enumerate() {
        let total: i32 = line.iter().map(|&i| entry_width(&entries[i])).sum::<i32>()
            + ENTRY_GAP * (line.len() as i32 - 1);
        let mut x = center_x - total / 2;
        let y = top + k as i32 * LEGEND_LINE_H + LEGEND_LINE_H / 2;
        for &i in line {
            draw_entry(area, &entries[i], x, y)?;
            x += entry_width(&entries[i]) + ENTRY_GAP;
        }
    }
    Ok(())
}

/// Draws `entries` one per line, left-aligned at `left`, from `top` down.
pub(crate) fn draw_column_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    left: i32,
    top: i32,
) -> Result<(), DrawFailure> {
    for (k, e) in entries.iter().enumerate() {
        draw_entry(
            area,
            e,
            left,
            top + k as i32 * LEGEND_LINE_H + LEGEND_LINE_H / 2,
        )?;
    }
    Ok(())
}

fn draw_entry<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    e: &LegendEntry,
    x: i32,
    y_mid: i32,
) -> Result<(), DrawFailure> {
    match e.swatch {
        Swatch::Bar(c) => {
            area.draw(&Rectangle::new(
                [(x + 4, y_mid - 7), (x + SWATCH_W - 4, y_mid + 7)],
                c.filled(),
            ))?;
        }
        Swatch::Line { color, dashed } => {
            let style = color.stroke_width(3);
            if dashed {
                for k in 0..3 {
                    let x0 = x + k * 11;
                    area.draw(&PathElement::new(vec![(x0, y_mid), (x0 + 7, y_mid)], style))?;
                }
            } else {
                area.draw(&PathElement::new(
                    vec![(x, y_mid), (x + SWATCH_W, y_mid)],
                    style,
                ))?;
            }
        }
        Swatch::Marker(c) => {
            area.draw(&Circle::new((x + SWATCH_W / 2, y_mid), 5, c.filled()))?;
        }
        Swatch::Cross(c) => {
            area.draw(&Cross::new((x + SWATCH_W / 2, y_mid), 7, c.stroke_width(3)))?;
        }
    }
    area.draw(&Text::new(
        e.label.clone(),
        (x + SWATCH_W + SWATCH_GAP, y_mid),
        anchored(text(LEGEND_SIZE), HPos::Left, VPos::Center),
    ))?;
    Ok(())
}
