//! Stick-figure animation of a robot episode: side view (x–z) and top view (x–y) side by side,
//! camera following the base, contact feet filled, written as an animated GIF (or one frame as a
//! still PNG/SVG).

use std::path::{Path, PathBuf};

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::error::PlotError;
use super::font::ensure_font;
use super::legend::text_width;
use super::output::{create_parent, render, Canvas, DrawFailure, ImageFormat};
use super::style::{anchored, bold, text, GRID_COLOR, SECONDARY_TEXT};

/// The robot at one instant.
#[derive(Clone, Debug)]
pub struct StickFrame {
    /// Time in seconds (drives frame decimation and the time label).
    pub t: f64,
    /// World positions [x, y, z] in metres of the skeleton points (base, joints, feet).
    pub points: Vec<[f64; 3]>,
    /// Contact flag per entry of [`StickFigureAnimation::feet`].
    pub contacts: Vec<bool>,
}

/// A sequence of frames sharing one skeleton.
#[derive(Clone, Debug)]
pub struct StickFigureAnimation {
    /// Title drawn above the views (e.g. "go2 · stand").
    pub title: String,
    /// Skeleton segments as pairs of point indices.
    pub segments: Vec<(usize, usize)>,
    /// Point indices of the feet (drawn as circles, filled while in contact).
    pub feet: Vec<usize>,
    /// Point index of the base, which the camera follows.
    pub base: usize,
    /// Frames in time order (e.g. every simulation step at 1 kHz).
    pub frames: Vec<StickFrame>,
}

/// How the animation is rendered.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GifOptions {
    /// GIF frames per second (GIF delays are in 1/100 s, so at most 100).
    pub fps: f64,
    /// Simulated seconds per played second (0.25 = slow motion).
    pub playback_speed: f64,
    /// Image size in pixels (both views together).
    pub size: (u32, u32),
    /// Horizontal extent in metres of each view; the vertical extent follows at equal scale.
    pub view_width: f64,
}

impl Default for GifOptions {
    fn default() -> Self {
        GifOptions {
            fps: 25.0,
            playback_speed: 1.0,
            size: (800, 360),
            view_width: 1.2,
        }
    }
}

/// Skeleton segments of a kinematic tree: one `(parent, child)` per point with a parent.
pub fn segments_from_parents(parents: &[Option<usize>]) -> Vec<(usize, usize)> {
    parents
        .iter()
        .enumerate()
        .filter_map(|(child, p)| p.map(|p| (p, child)))
        .collect()
}

/// Indices of the frames shown at one GIF frame every `interval` seconds of `times`.
///
/// The first frame with a finite time is always kept; then each frame whose time reaches the next
/// multiple of `interval` after it (e.g. 1 kHz data at interval 0.04 s keeps every 40th frame).
pub fn select_frames(times: &[f64], interval: f64) -> Vec<usize> {
    let mut keep = Vec::new();
    let mut t0 = None;
    let mut next = 0usize;
    for (i, &t) in times.iter().enumerate() {
        if !t.is_finite() {
            continue;
        }
        let start = *t0.get_or_insert(t);
        if interval.is_nan() || interval <= 0.0 {
            keep.push(i);
            continue;
        }
        let slot = (t - start) / interval;
        if slot >= next as f64 - 1e-6 {
            keep.push(i);
            next = (slot + 1e-6).floor() as usize + 1;
        }
    }
    keep
}

/// Writes the animation to `path` (GIF); returns the path and the number of GIF frames.
pub fn write_stick_figure_gif(
    anim: &StickFigureAnimation,
    path: &Path,
    opts: &GifOptions,
) -> Result<(PathBuf, usize), PlotError> {
    ensure_font()?;
    validate(anim, opts, path)?;
    if !(opts.fps.is_finite() && opts.fps > 0.0 && opts.fps <= 100.0) {
        return Err(invalid(
            path,
            format!("fps must be in (0, 100], got {}", opts.fps),
        ));
    }
    if !(opts.playback_speed.is_finite() && opts.playback_speed > 0.0) {
        return Err(invalid(
            path,
            format!(
                "playback_speed must be finite and > 0, got {}",
                opts.playback_speed
            ),
        ));
    }
    create_parent(path)?;
    let times: Vec<f64> = anim.frames.iter().map(|f| f.t).collect();
    let shown = select_frames(&times, opts.playback_speed / opts.fps);
    let cameras = cameras(anim);
    let delay_cs = (100.0 / opts.fps).round().max(1.0) as u16;
    let draw_err = |message: String| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    };
    let file = std::fs::File::create(path).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let (w, h) = opts.size;
    let mut encoder = gif::Encoder::new(std::io::BufWriter::new(file), w as u16, h as u16, &[])
        .map_err(|e| draw_err(e.to_string()))?;
    encoder
        .set_repeat(gif::Repeat::Infinite)
        .map_err(|e| draw_err(e.to_string()))?;
    let mut rgb = vec![0u8; 3 * w as usize * h as usize];
    for &i in &shown {
        let canvas = FrameCanvas {
            anim,
            opts,
            frame: i,
            camera: cameras[i],
        };
        let result = draw_into_buffer(&canvas, &mut rgb, opts.size);
        result.map_err(|DrawFailure(m)| draw_err(m))?;
        let mut frame = indexed_frame(&rgb, w as u16, h as u16);
        frame.delay = delay_cs;
        encoder
            .write_frame(&frame)
            .map_err(|e| draw_err(e.to_string()))?;
    }
    drop(encoder);
    Ok((path.to_path_buf(), shown.len()))
}

fn draw_into_buffer(
    canvas: &FrameCanvas<'_>,
    rgb: &mut [u8],
    size: (u32, u32),
) -> Result<(), DrawFailure> {
    let root = BitMapBackend::with_buffer(rgb, size).into_drawing_area();
    root.fill(&WHITE)?;
    canvas.draw(&root)?;
    root.present()?;
    Ok(())
}

/// A GIF frame with an exact palette of the 256 most frequent colours; rarer ones (anti-aliased
/// text edges) map to their nearest palette entry. Several times faster than NeuQuant on every
/// frame, and flat colours (contact feet, links) stay exact.
fn indexed_frame(rgb: &[u8], w: u16, h: u16) -> gif::Frame<'static> {
    use std::collections::HashMap;
    let mut counts: HashMap<[u8; 3], u32> = HashMap::new();
    for_each_run(rgb, |c, n| *counts.entry(c).or_insert(0) += n);
    let mut colors: Vec<([u8; 3], u32)> = counts.into_iter().collect();
    colors.sort_unstable_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let palette: Vec<[u8; 3]> = colors.iter().take(256).map(|c| c.0).collect();
    let mut index: HashMap<[u8; 3], u8> = palette
        .iter()
        .enumerate()
        .map(|(i, c)| (*c, i as u8))
        .collect();
    let dist = |a: &[u8; 3], b: &[u8; 3]| -> i32 {
        (0..3).map(|k| (a[k] as i32 - b[k] as i32).pow(2)).sum()
    };
    for (c, _) in colors.iter().skip(256) {
        let nearest = (0..palette.len())
            .min_by_key(|&i| dist(&palette[i], c))
            .unwrap_or(0);
        index.insert(*c, nearest as u8);
    }
    let mut pixels = Vec::with_capacity(rgb.len() / 3);
    for_each_run(rgb, |c, n| {
        let i = index.get(&c).copied().unwrap_or(0);
        pixels.extend(std::iter::repeat_n(i, n as usize));
    });
    let flat: Vec<u8> = palette.iter().flatten().copied().collect();
    gif::Frame::from_palette_pixels(w, h, &pixels, &flat, None)
}

/// Calls `f(colour, run length)` for each run of equal RGB pixels.
fn for_each_run(rgb: &[u8], mut f: impl FnMut([u8; 3], u32)) {
    let mut run: Option<([u8; 3], u32)> = None;
    for px in rgb.chunks_exact(3) {
        let c = [px[0], px[1], px[2]];
        match &mut run {
            Some((rc, n)) if *rc == c => *n += 1,
            _ => {
                if let Some((rc, n)) = run {
                    f(rc, n);
                }
                run = Some((c, 1));
            }
        }
    }
    if let Some((rc, n)) = run {
        f(rc, n);
    }
}

/// Draws frame `index` as a still to `stem.png` / `stem.svg`; returns the written paths.
pub fn draw_stick_figure_frame(
    anim: &StickFigureAnimation,
    index: usize,
    opts: &GifOptions,
    stem: &Path,
    formats: &[ImageFormat],
) -> Result<Vec<PathBuf>, PlotError> {
    ensure_font()?;
    validate(anim, opts, stem)?;
    if index >= anim.frames.len() {
        return Err(invalid(
            stem,
            format!(
                "frame index {index} out of range ({} frames)",
                anim.frames.len()
            ),
        ));
    }
    let canvas = FrameCanvas {
        anim,
        opts,
        frame: index,
        camera: cameras(anim)[index],
    };
    render(&canvas, stem, formats)
}

fn invalid(path: &Path, message: String) -> PlotError {
    PlotError::InvalidData {
        path: path.to_path_buf(),
        message,
    }
}

fn validate(anim: &StickFigureAnimation, opts: &GifOptions, path: &Path) -> Result<(), PlotError> {
    if anim.frames.is_empty() {
        return Err(invalid(path, "no frames".to_string()));
    }
    let (w, h) = opts.size;
    if !(200..=4096).contains(&w) || !(120..=4096).contains(&h) {
        return Err(invalid(
            path,
            format!("size must be within 200..=4096 × 120..=4096 pixels, got {w} × {h}"),
        ));
    }
    if !(opts.view_width.is_finite() && opts.view_width > 0.0) {
        return Err(invalid(
            path,
            format!("view_width must be finite and > 0, got {}", opts.view_width),
        ));
    }
    for (k, f) in anim.frames.iter().enumerate() {
        let n = f.points.len();
        let bad_index = anim
            .segments
            .iter()
            .flat_map(|&(a, b)| [a, b])
            .chain(anim.feet.iter().copied())
            .chain(std::iter::once(anim.base))
            .find(|&i| i >= n);
        if let Some(i) = bad_index {
            return Err(invalid(
                path,
                format!("frame {k}: point index {i} out of range ({n} points)"),
            ));
        }
        if f.contacts.len() != anim.feet.len() {
            return Err(invalid(
                path,
                format!(
                    "frame {k}: expected {} contact flags (one per foot), got {}",
                    anim.feet.len(),
                    f.contacts.len()
                ),
            ));
        }
    }
    Ok(())
}

/// Camera centre per frame: the base position, held at the last finite one when the state blew up.
fn cameras(anim: &StickFigureAnimation) -> Vec<[f64; 3]> {
    let mut last = anim
        .frames
        .iter()
        .map(|f| f.points[anim.base])
        .find(|p| p.iter().all(|v| v.is_finite()))
        .unwrap_or([0.0; 3]);
    anim.frames
        .iter()
        .map(|f| {
            let p = f.points[anim.base];
            if p.iter().all(|v| v.is_finite()) {
                last = p;
            }
            last
        })
        .collect()
}

const MARGIN: i32 = 10;
const TITLE_H: i32 = 34;
const CAPTION_H: i32 = 22;
const X_AREA: i32 = 26;
const Y_AREA: i32 = 44;
const VIEW_GAP: i32 = 20;
/// Lowest z shown in the side view, so the ground hatching is visible.
const GROUND_DEPTH: f64 = 0.06;
const GROUND_MARK: f64 = 0.1;
const TOP_GRID: f64 = 0.25;
const LINK_COLOR: RGBColor = RGBColor(0x2f, 0x3e, 0x5c);
const FOOT_COLOR: RGBColor = RGBColor(0xd9, 0x5f, 0x02);
const GROUND_FILL: RGBColor = RGBColor(0xee, 0xea, 0xe2);
const GROUND_LINE: RGBColor = RGBColor(0x8a, 0x80, 0x70);

type View<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

struct FrameCanvas<'a> {
    anim: &'a StickFigureAnimation,
    opts: &'a GifOptions,
    frame: usize,
    camera: [f64; 3],
}

impl FrameCanvas<'_> {
    fn view_area_size(&self) -> (i32, i32) {
        let (w, h) = self.opts.size;
        let view_w = (w as i32 - 2 * MARGIN - VIEW_GAP) / 2;
        let view_h = h as i32 - 2 * MARGIN - TITLE_H;
        (view_w, view_h)
    }

    /// Data extent (horizontal, vertical) of one view at equal metric scale on both axes.
    fn extent(&self) -> (f64, f64) {
        let (vw, vh) = self.view_area_size();
        let (pw, ph) = (
            (vw - Y_AREA).max(1) as f64,
            (vh - CAPTION_H - X_AREA).max(1) as f64,
        );
        (self.opts.view_width, self.opts.view_width * ph / pw)
    }

    fn build_view<'b, DB: DrawingBackend>(
        &self,
        area: &'b DrawingArea<DB, Shift>,
        caption: &str,
        x: (f64, f64),
        y: (f64, f64),
    ) -> Result<View<'b, DB>, DrawFailure> {
        let mut chart = ChartBuilder::on(area)
            .caption(caption, text(16.0))
            .x_label_area_size(X_AREA)
            .y_label_area_size(Y_AREA)
            .build_cartesian_2d(x.0..x.1, y.0..y.1)?;
        let fmt = |v: &f64| format!("{v:.1}");
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(5)
            .y_labels(4)
            .label_style(text(12.0))
            .x_label_formatter(&fmt)
            .y_label_formatter(&fmt)
            .draw()?;
        Ok(chart)
    }

    fn draw_side<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawFailure> {
        let (ew, eh) = self.extent();
        let cx = self.camera[0];
        let x = (cx - 0.5 * ew, cx + 0.5 * ew);
        let z = (-GROUND_DEPTH, eh - GROUND_DEPTH);
        let mut chart = self.build_view(area, "side view (x–z) [m]", x, z)?;
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x.0, z.0), (x.1, 0.0)],
            GROUND_FILL.filled(),
        )))?;
        let first = (x.0 / GROUND_MARK).floor() as i64;
        let last = (x.1 / GROUND_MARK).ceil() as i64;
        chart.draw_series((first..=last).map(|k| {
            let gx = k as f64 * GROUND_MARK;
            PathElement::new(
                vec![(gx, 0.0), (gx - 0.03, -0.03)],
                GROUND_LINE.stroke_width(1),
            )
        }))?;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(x.0, 0.0), (x.1, 0.0)],
            GROUND_LINE.stroke_width(2),
        )))?;
        // Camera on the robot's right (−y): links on the far (+y) side are drawn lighter, first.
        let far = |p: &[f64; 3]| p[1] > self.camera[1] + 0.01;
        self.draw_skeleton(&mut chart, |p| (p[0], p[2]), |a, b| far(a) && far(b))
    }

    fn draw_top<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawFailure> {
        let (ew, eh) = self.extent();
        let (cx, cy) = (self.camera[0], self.camera[1]);
        let x = (cx - 0.5 * ew, cx + 0.5 * ew);
        let y = (cy - 0.5 * eh, cy + 0.5 * eh);
        let mut chart = self.build_view(area, "top view (x–y) [m]", x, y)?;
        let lines = |lo: f64, hi: f64| {
            ((lo / TOP_GRID).ceil() as i64..=(hi / TOP_GRID).floor() as i64)
                .map(|k| k as f64 * TOP_GRID)
                .collect::<Vec<f64>>()
        };
        let grid = GRID_COLOR.stroke_width(1);
        chart.draw_series(
            lines(x.0, x.1)
                .into_iter()
                .map(|gx| PathElement::new(vec![(gx, y.0), (gx, y.1)], grid)),
        )?;
        chart.draw_series(
            lines(y.0, y.1)
                .into_iter()
                .map(|gy| PathElement::new(vec![(x.0, gy), (x.1, gy)], grid)),
        )?;
        // Seen from above, the lower links are hidden under the body: draw them lighter.
        let low = |p: &[f64; 3]| p[2] < self.camera[2] - 0.05;
        self.draw_skeleton(&mut chart, |p| (p[0], p[1]), |a, b| low(a) && low(b))
    }

    fn draw_skeleton<DB: DrawingBackend>(
        &self,
        chart: &mut View<'_, DB>,
        project: impl Fn(&[f64; 3]) -> (f64, f64),
        behind: impl Fn(&[f64; 3], &[f64; 3]) -> bool,
    ) -> Result<(), DrawFailure> {
        let frame = &self.anim.frames[self.frame];
        let finite = |p: &[f64; 3]| p.iter().all(|v| v.is_finite());
        let pts = &frame.points;
        let light = LINK_COLOR.mix(0.35);
        for pass_behind in [true, false] {
            let style = if pass_behind {
                light.stroke_width(3)
            } else {
                LINK_COLOR.stroke_width(4)
            };
            chart.draw_series(
                self.anim
                    .segments
                    .iter()
                    .filter(|&&(a, b)| finite(&pts[a]) && finite(&pts[b]))
                    .filter(|&&(a, b)| behind(&pts[a], &pts[b]) == pass_behind)
                    .map(|&(a, b)| {
                        PathElement::new(vec![project(&pts[a]), project(&pts[b])], style)
                    }),
            )?;
        }
        let is_foot = |i: usize| self.anim.feet.contains(&i);
        chart.draw_series(
            (0..pts.len())
                .filter(|&i| finite(&pts[i]) && !is_foot(i) && i != self.anim.base)
                .map(|i| Circle::new(project(&pts[i]), 3, LINK_COLOR.filled())),
        )?;
        let base = &pts[self.anim.base];
        if finite(base) {
            chart.draw_series(std::iter::once(Circle::new(
                project(base),
                6,
                LINK_COLOR.filled(),
            )))?;
        }
        for (k, &i) in self.anim.feet.iter().enumerate() {
            if !finite(&pts[i]) {
                continue;
            }
            let style = if frame.contacts[k] {
                FOOT_COLOR.filled()
            } else {
                FOOT_COLOR.stroke_width(2)
            };
            chart.draw_series(std::iter::once(Circle::new(project(&pts[i]), 6, style)))?;
        }
        Ok(())
    }
}

impl Canvas for FrameCanvas<'_> {
    fn size(&self) -> (u32, u32) {
        self.opts.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawFailure> {
        let (w, _) = self.opts.size;
        let frame = &self.anim.frames[self.frame];
        root.draw(&Text::new(
            self.anim.title.clone(),
            (MARGIN, MARGIN + TITLE_H / 2),
            anchored(bold(20.0), HPos::Left, VPos::Center),
        ))?;
        let in_contact = frame.contacts.iter().filter(|&&c| c).count();
        let long = format!(
            "t = {:.2} s   feet in contact (filled): {}/{}",
            frame.t,
            in_contact,
            frame.contacts.len()
        );
        let title_w = text_width(&self.anim.title, 20.0) * 11 / 10;
        // Narrow images keep only the time, so it never runs into the title.
        let label = if title_w + text_width(&long, 16.0) + 3 * MARGIN <= w as i32 {
            long
        } else {
            format!("t = {:.2} s", frame.t)
        };
        root.draw(&Text::new(
            label,
            (w as i32 - MARGIN, MARGIN + TITLE_H / 2),
            anchored(text(16.0).color(&SECONDARY_TEXT), HPos::Right, VPos::Center),
        ))?;
        let (vw, vh) = self.view_area_size();
        let top = MARGIN + TITLE_H;
        let side = root.clone().shrink((MARGIN, top), (vw, vh));
        self.draw_side(&side)?;
        let top_view = root.clone().shrink((MARGIN + vw + VIEW_GAP, top), (vw, vh));
        self.draw_top(&top_view)?;
        Ok(())
    }
}
