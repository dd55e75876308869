//! Figures of `gaitlab::plot`: every kind writes a decodable PNG and a well-formed SVG with its
//! title as text; text really reaches the pixels; bad data is an error, not a panic.

use std::path::{Path, PathBuf};

use gaitlab::plot::*;

/// Output directory: `GAITLAB_PLOT_KEEP` (to look at the figures) or a fresh temp dir.
fn out_dir(name: &str) -> (PathBuf, Option<tempfile::TempDir>) {
    match std::env::var_os("GAITLAB_PLOT_KEEP") {
        Some(d) => {
            let d = PathBuf::from(d).join(name);
            std::fs::create_dir_all(&d).unwrap();
            (d, None)
        }
        None => {
            let t = tempfile::tempdir().unwrap();
            (t.path().to_path_buf(), Some(t))
        }
    }
}

struct Image {
    width: u32,
    height: u32,
    /// RGB triplets, row-major.
    rgb: Vec<[u8; 3]>,
}

impl Image {
    fn at(&self, x: u32, y: u32) -> [u8; 3] {
        self.rgb[(y * self.width + x) as usize]
    }
}

fn read_png(path: &Path) -> Image {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} lacks the PNG signature",
        path.display()
    );
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let step = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => panic!("unexpected PNG colour type {other:?}"),
    };
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let rgb = buf[..info.buffer_size()]
        .chunks(step)
        .map(|c| [c[0], c[1], c[2]])
        .collect::<Vec<_>>();
    assert_eq!(rgb.len(), (info.width * info.height) as usize);
    Image {
        width: info.width,
        height: info.height,
        rgb,
    }
}

/// Checks that tags nest properly under one `<svg>` root and returns the text.
fn read_svg(path: &Path) -> String {
    let s = std::fs::read_to_string(path).unwrap();
    let mut stack: Vec<String> = Vec::new();
    let mut roots = 0;
    let mut rest = s.as_str();
    while let Some(start) = rest.find('<') {
        rest = &rest[start + 1..];
        let end = rest.find('>').expect("unterminated tag");
        let tag = &rest[..end];
        rest = &rest[end + 1..];
        if tag.starts_with('?') || tag.starts_with('!') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            let open = stack.pop().expect("closing tag without opening");
            assert_eq!(open, name.trim(), "mismatched closing tag");
            continue;
        }
        let name = tag
            .split(|c: char| c.is_whitespace() || c == '/')
            .next()
            .unwrap()
            .to_string();
        if stack.is_empty() {
            roots += 1;
            assert_eq!(name, "svg", "root element must be <svg>");
        }
        if !tag.ends_with('/') {
            stack.push(name);
        }
    }
    assert!(stack.is_empty(), "unclosed tags: {stack:?}");
    assert_eq!(roots, 1);
    s
}

fn assert_svg_has_text(path: &Path, needle: &str) {
    let s = read_svg(path);
    assert!(
        s.contains("<text"),
        "{} has no <text> element",
        path.display()
    );
    assert!(
        s.contains(needle),
        "{} lacks the text {needle:?}",
        path.display()
    );
}

fn saturated_pixels(img: &Image) -> usize {
    img.rgb
        .iter()
        .filter(|p| p.iter().max().unwrap() - p.iter().min().unwrap() > 60)
        .count()
}

fn non_white_in_rows(img: &Image, y0: u32, y1: u32) -> usize {
    (y0..y1.min(img.height))
        .flat_map(|y| (0..img.width).map(move |x| (x, y)))
        .filter(|&(x, y)| img.at(x, y) != [255, 255, 255])
        .count()
}

fn centers(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let n = ((hi - lo) / step).round() as usize;
    (0..=n).map(|i| lo + i as f64 * step).collect()
}

const POLICIES: [&str; 4] = ["Con.", "Vel.+Gait", "Vel.+Gait+Con.", "Con.+Gait"];

/// Fig. 6-like synthetic data: error grows and survival shrinks away from the training box.
fn fig6(title: &str, missing: bool) -> HeatmapGrid {
    let vx = centers(-0.4, 1.2, 0.1);
    let vy = centers(-0.6, 0.6, 0.1);
    let mut err = Vec::new();
    let mut surv = Vec::new();
    for p in 0..POLICIES.len() {
        let mut e = Vec::new();
        let mut s = Vec::new();
        for &y in &vy {
            for &x in &vx {
                let d = ((x - 0.2f64).max(0.0).powi(2) + (y / 1.5).powi(2)).sqrt()
                    * (1.0 + p as f64 * 0.3);
                e.push(if missing { f64::NAN } else { 0.05 + d * d });
                s.push(if missing {
                    f64::NAN
                } else {
                    (10.0 - 12.0 * (d - 0.3).max(0.0)).clamp(0.3, 10.0)
                });
            }
        }
        err.push(e);
        surv.push(s);
    }
    HeatmapGrid {
        title: title.to_string(),
        x_label: "vx [m/s]".into(),
        y_label: "vy [m/s]".into(),
        x_centers: vx,
        y_centers: vy,
        columns: POLICIES.iter().map(|s| s.to_string()).collect(),
        rows: vec![
            HeatmapRow {
                metric: "scaled error ε".into(),
                colormap: Colormap::Viridis,
                range: Some((0.0, 1.5)),
                panels: err,
            },
            HeatmapRow {
                metric: "T_surv [s]".into(),
                colormap: Colormap::ViridisReversed,
                range: Some((0.0, 10.0)),
                panels: surv,
            },
        ],
        outline: Some(RangeBox {
            x: (-0.1, 0.5),
            y: (-0.3, 0.3),
        }),
    }
}

#[test]
fn heatmap_grid_writes_png_and_svg() {
    let (dir, _keep) = out_dir("heatmap");
    let fig = fig6("Trot", false);
    let paths = draw_heatmap_grid(&fig, &dir.join("fig6_trot"), &ImageFormat::ALL).unwrap();
    assert_eq!(
        paths,
        vec![dir.join("fig6_trot.png"), dir.join("fig6_trot.svg")]
    );
    let img = read_png(&paths[0]);
    assert!(
        img.width > 1000 && img.height > 400,
        "{} × {}",
        img.width,
        img.height
    );
    assert_svg_has_text(&paths[1], "Trot");
    assert_svg_has_text(&paths[1], "Vel.+Gait+Con.");

    let mut two = fig.clone();
    two.columns.truncate(2);
    for row in &mut two.rows {
        row.panels.truncate(2);
    }
    let narrow =
        read_png(&draw_heatmap_grid(&two, &dir.join("two"), &[ImageFormat::Png]).unwrap()[0]);
    assert!(
        narrow.width < img.width - 400,
        "two columns: {} vs four: {}",
        narrow.width,
        img.width
    );
    assert_eq!(narrow.height, img.height);

    // The training range is outlined in red in every panel, and only when asked for.
    let red = |img: &Image| img.rgb.iter().filter(|p| **p == [0xe3, 0x1a, 0x1c]).count();
    // 8 panels × a 3 px wide outline of 7 × 7 cells of about 15 px.
    assert!(red(&img) > 8 * 3 * 4 * 90, "outline pixels: {}", red(&img));
    let mut plain = fig.clone();
    plain.outline = None;
    let plain =
        read_png(&draw_heatmap_grid(&plain, &dir.join("plain"), &[ImageFormat::Png]).unwrap()[0]);
    assert_eq!(red(&plain), 0);
}

#[test]
fn heatmap_missing_cells_are_blank() {
    let (dir, _keep) = out_dir("heatmap_missing");
    let full = read_png(
        &draw_heatmap_grid(&fig6("Jump", false), &dir.join("full"), &[ImageFormat::Png]).unwrap()
            [0],
    );
    let empty = read_png(
        &draw_heatmap_grid(&fig6("Jump", true), &dir.join("empty"), &[ImageFormat::Png]).unwrap()
            [0],
    );
    assert_eq!((full.width, full.height), (empty.width, empty.height));
    let (f, e) = (saturated_pixels(&full), saturated_pixels(&empty));
    // 8 panels of about 260 × 200 pixels are coloured in one and blank in the other.
    assert!(
        f > e + 8 * 260 * 200 / 2,
        "coloured pixels: full {f}, all-NaN {e}"
    );
}

#[test]
fn heatmap_rejects_inconsistent_data() {
    let (dir, _keep) = out_dir("heatmap_bad");
    let mut fig = fig6("Trot", false);
    fig.rows[1].panels[2].pop();
    let err = draw_heatmap_grid(&fig, &dir.join("bad"), &[ImageFormat::Png]).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, PlotError::InvalidData { .. }), "{msg}");
    assert!(
        msg.contains("bad") && msg.contains("Vel.+Gait+Con.") && msg.contains("221"),
        "{msg}"
    );
    assert!(!dir.join("bad.png").exists());

    let mut fig = fig6("Trot", false);
    fig.x_centers.swap(0, 1);
    assert!(draw_heatmap_grid(&fig, &dir.join("bad2"), &[ImageFormat::Png]).is_err());
    let fig = fig6("Trot", false);
    let err = draw_heatmap_grid(&fig, &dir.join("none"), &[]).unwrap_err();
    assert!(err.to_string().contains("no output format"), "{err}");
}

#[test]
fn panel_from_cells_averages_into_nearest_cell() {
    let xs = [0.0, 0.1, 0.2];
    let ys = [-0.1, 0.1];
    let panel = panel_from_cells(
        &xs,
        &ys,
        [
            (0.1, 0.1, 2.0),
            (0.1001, 0.0999, 4.0),
            (0.0, -0.1, 1.0),
            (0.5, 0.1, 9.0),       // outside the grid
            (0.2, -0.1, f64::NAN), // dropped
        ],
    );
    assert_eq!(panel.len(), 6);
    assert_eq!(panel[0], 1.0);
    assert!((panel[3 + 1] - 3.0).abs() < 1e-12);
    assert!(panel[2].is_nan() && panel[5].is_nan());
}

fn fig7(title: &str) -> BarChart {
    BarChart {
        title: title.to_string(),
        y_label: "survival [%]".into(),
        groups: vec!["in distribution".into(), "out of distribution".into()],
        series: POLICIES
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let v = [92.0 - 3.0 * i as f64, 71.0 - 12.0 * i as f64];
                BarSeries {
                    name: p.to_string(),
                    color: i,
                    values: v.to_vec(),
                    intervals: Some(
                        v.iter()
                            .map(|x| (x - 6.0, (x + 5.0f64).min(100.0)))
                            .collect(),
                    ),
                }
            })
            .collect(),
        y_range: None,
        show_values: true,
    }
}

#[test]
fn bar_chart_writes_png_and_svg() {
    let (dir, _keep) = out_dir("bars");
    let paths = draw_bar_chart(
        &fig7("Gait switching"),
        &dir.join("fig7"),
        &ImageFormat::ALL,
    )
    .unwrap();
    let img = read_png(&paths[0]);
    assert!(
        img.width >= 560 && img.height >= 400,
        "{} × {}",
        img.width,
        img.height
    );
    assert_svg_has_text(&paths[1], "Gait switching");
    assert_svg_has_text(&paths[1], "out of distribution");

    let mut bad = fig7("x");
    bad.series[0].intervals = Some(vec![(0.0, 1.0)]);
    let err = draw_bar_chart(&bad, &dir.join("bad"), &[ImageFormat::Svg]).unwrap_err();
    assert!(err.to_string().contains("intervals"), "{err}");
}

#[test]
fn title_text_is_rendered_into_the_png() {
    let (dir, _keep) = out_dir("title");
    let with = read_png(
        &draw_bar_chart(
            &fig7("Survival per policy"),
            &dir.join("with"),
            &[ImageFormat::Png],
        )
        .unwrap()[0],
    );
    let without =
        read_png(&draw_bar_chart(&fig7(""), &dir.join("without"), &[ImageFormat::Png]).unwrap()[0]);
    assert_eq!((with.width, with.height), (without.width, without.height));
    // The title band is the top 14 + 44 pixels.
    let (a, b) = (
        non_white_in_rows(&with, 0, 58),
        non_white_in_rows(&without, 0, 58),
    );
    assert_eq!(b, 0, "empty title band has {b} inked pixels");
    assert!(a > 300, "title band has only {a} inked pixels");
}

fn training_curves(log_y: bool) -> CurveFigure {
    let mut curves = Vec::new();
    for (i, p) in POLICIES.iter().enumerate() {
        for seed in 0..2 {
            for (dashed, scale) in [(false, 1.0), (true, 1.3)] {
                curves.push(Curve {
                    label: format!("{p} {}", if dashed { "val" } else { "train" }),
                    color: i,
                    dashed,
                    marker: CurveMarker::None,
                    points: (0..60)
                        .map(|e| {
                            let e = e as f64;
                            (
                                e,
                                scale
                                    * (0.02 + (1.0 + i as f64) * (-(e + seed as f64) / 12.0).exp()),
                            )
                        })
                        .collect(),
                });
            }
        }
    }
    CurveFigure {
        title: "Training loss".into(),
        x_label: "epoch".into(),
        y_label: "loss (MSE)".into(),
        log_y,
        curves,
    }
}

#[test]
fn curves_write_png_and_svg_linear_and_log() {
    let (dir, _keep) = out_dir("curves");
    for log_y in [false, true] {
        let stem = dir.join(if log_y { "loss_log" } else { "loss" });
        let paths = draw_curves(&training_curves(log_y), &stem, &ImageFormat::ALL).unwrap();
        let img = read_png(&paths[0]);
        assert!(img.width > 800 && img.height > 400);
        assert_svg_has_text(&paths[1], "Training loss");
        // Seeds share legend entries: 4 policies × train/val.
        let svg = std::fs::read_to_string(&paths[1]).unwrap();
        assert_eq!(
            svg.matches("\nVel.+Gait val\n").count(),
            1,
            "legend entries are deduplicated"
        );
    }
    let mut neg = training_curves(true);
    for c in &mut neg.curves {
        for p in &mut c.points {
            p.1 = -p.1;
        }
    }
    let err = draw_curves(&neg, &dir.join("neg"), &[ImageFormat::Png]).unwrap_err();
    assert!(err.to_string().contains("log_y"), "{err}");
}

fn fig5(layout: PolarLayout) -> PolarFigure {
    let angles: Vec<f64> = (0..36).map(|k| k as f64 * 10.0).collect();
    PolarFigure {
        title: "Biped, commanded 0.5 m/s in every direction".into(),
        radial_label: "velocity [m/s]".into(),
        r_max: None,
        layout,
        reference: Some(PolarSeries {
            label: "commanded".into(),
            color: 0,
            mark: PolarMark::Line,
            points: angles
                .iter()
                .map(|&a| PolarPoint {
                    angle_deg: a,
                    radius: 0.5,
                })
                .collect(),
        }),
        series: POLICIES
            .iter()
            .enumerate()
            .map(|(i, p)| PolarSeries {
                label: p.to_string(),
                color: i,
                mark: PolarMark::Rays,
                points: angles
                    .iter()
                    .map(|&a| PolarPoint {
                        // Lateral tracking degrades with the policy index.
                        angle_deg: a - (1.0 + i as f64) * 8.0 * (2.0 * a.to_radians()).sin(),
                        radius: 0.5 - 0.08 * i as f64 * a.to_radians().sin().abs(),
                    })
                    .collect(),
            })
            .collect(),
    }
}

#[test]
fn polar_writes_png_and_svg_in_both_layouts() {
    let (dir, _keep) = out_dir("polar");
    let over = draw_polar(
        &fig5(PolarLayout::Overlay),
        &dir.join("fig5_overlay"),
        &ImageFormat::ALL,
    )
    .unwrap();
    let panels = draw_polar(
        &fig5(PolarLayout::PanelPerSeries),
        &dir.join("fig5_panels"),
        &ImageFormat::ALL,
    )
    .unwrap();
    let (a, b) = (read_png(&over[0]), read_png(&panels[0]));
    assert!(
        b.width >= 4 * 400 && a.width < 2 * 400,
        "4 panels {} vs overlay {}",
        b.width,
        a.width
    );
    assert_svg_has_text(&over[1], "Biped, commanded");
    assert_svg_has_text(&panels[1], "Con.+Gait");
    assert_svg_has_text(&panels[1], "270°");
    // The reference is green.
    let green = a.rgb.iter().filter(|p| **p == [0x2c, 0xa0, 0x2c]).count();
    assert!(green > 200, "only {green} reference-green pixels");
}

#[test]
fn missing_font_is_a_clear_error() {
    let err =
        discover_font(Some(Path::new("/nonexistent/fonts/Nope.ttf")), SYSTEM_FONTS).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("/nonexistent/fonts/Nope.ttf") && msg.contains("GAITLAB_FONT"),
        "{msg}"
    );
    let err = discover_font(
        None,
        &[
            ("/nope/a.ttf", "/nope/a-bold.ttf"),
            ("/nope/b.ttf", "/nope/b-bold.ttf"),
        ],
    )
    .unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("/nope/a.ttf")
            && msg.contains("/nope/b.ttf")
            && msg.contains("fonts-dejavu-core"),
        "{msg}"
    );
    assert!(matches!(err, FontError::NotFound { ref tried } if tried.len() == 2));
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("x.ttf");
    std::fs::write(&f, b"not a font").unwrap();
    assert_eq!(discover_font(Some(&f), &[]).unwrap().regular, f);
    // The process-wide registration found a real font (figures above depend on it).
    assert!(ensure_font().unwrap().regular.is_file());
}

#[test]
fn colormaps_run_from_purple_to_yellow_and_back() {
    assert_eq!(
        Colormap::Viridis.color(0.0),
        plotters::style::RGBColor(0x44, 0x01, 0x54)
    );
    assert_eq!(
        Colormap::Viridis.color(1.0),
        plotters::style::RGBColor(0xfd, 0xe7, 0x25)
    );
    assert_eq!(
        Colormap::ViridisReversed.color(0.0),
        Colormap::Viridis.color(1.0)
    );
    assert_eq!(
        Colormap::Viridis.color_in(5.0, 0.0, 10.0),
        Colormap::Viridis.color(0.5)
    );
    assert_eq!(Colormap::Viridis.color(7.0), Colormap::Viridis.color(1.0));
    // Luminance grows monotonically along viridis.
    let lum = |c: plotters::style::RGBColor| {
        0.2126 * c.0 as f64 + 0.7152 * c.1 as f64 + 0.0722 * c.2 as f64
    };
    let l: Vec<f64> = (0..=20)
        .map(|k| lum(Colormap::Viridis.color(k as f64 / 20.0)))
        .collect();
    assert!(l.windows(2).all(|w| w[1] > w[0]), "{l:?}");
}

#[test]
fn a_lone_baseline_point_is_a_cross_with_its_own_legend_mark() {
    let (dir, _keep) = out_dir("baseline_cross");
    let rounds = Curve {
        label: "Con.".into(),
        color: 0,
        dashed: false,
        marker: CurveMarker::Dot,
        points: vec![(130.0, 96.0), (170.0, 90.0), (210.0, 91.0), (250.0, 94.0)],
    };
    let figure = |curves: Vec<Curve>| CurveFigure {
        title: "DAgger rounds".into(),
        x_label: "labels".into(),
        y_label: "survival".into(),
        log_y: false,
        curves,
    };
    let cross = Curve {
        label: "Con. BC on as many labels".into(),
        color: 0,
        dashed: false,
        marker: CurveMarker::Cross,
        points: vec![(250.0, 92.0)],
    };
    let with = draw_curves(
        &figure(vec![rounds.clone(), cross]),
        &dir.join("with"),
        &ImageFormat::ALL,
    )
    .unwrap();
    let without = draw_curves(
        &figure(vec![rounds]),
        &dir.join("without"),
        &ImageFormat::ALL,
    )
    .unwrap();
    assert_svg_has_text(&with[1], "Con. BC on as many labels");
    let (a, b) = (read_png(&with[0]), read_png(&without[0]));
    let (inked_a, inked_b) = (
        non_white_in_rows(&a, 0, a.height),
        non_white_in_rows(&b, 0, b.height),
    );
    // The cross in the plot, its legend mark and its label: more ink, not a second line.
    assert!(
        inked_a > inked_b + 200,
        "{inked_a} against {inked_b} inked pixels"
    );
    let svg = std::fs::read_to_string(&with[1]).unwrap();
    assert_eq!(
        svg.matches("Con. BC on as many labels").count(),
        1,
        "one legend entry"
    );
}
