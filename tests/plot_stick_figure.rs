//! Stick-figure animation: frame decimation, GIF frame count and delays, contact feet filled.

use std::path::{Path, PathBuf};

use gaitlab::plot::*;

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

/// A trotting quadruped drawn as 13 points: base, then hip, knee, foot per leg (FL, FR, RL, RR).
fn trot(seconds: f64, rate: f64, contacts: Option<bool>) -> StickFigureAnimation {
    let legs: [(f64, f64); 4] = [(0.19, 0.05), (0.19, -0.05), (-0.19, 0.05), (-0.19, -0.05)];
    let n = (seconds * rate).round() as usize + 1;
    let frames = (0..n)
        .map(|k| {
            let t = k as f64 / rate;
            let x = 0.4 * t;
            let phase = (t * 2.0 * std::f64::consts::PI * 2.0).sin();
            let mut points = vec![[x, 0.0, 0.30]];
            let mut flags = Vec::new();
            for (i, &(dx, dy)) in legs.iter().enumerate() {
                let swing = if i == 0 || i == 3 { phase } else { -phase };
                let lift = if swing > 0.0 { 0.06 * swing } else { 0.0 };
                points.push([x + dx, dy + dy.signum() * 0.04, 0.30]);
                points.push([x + dx + 0.05, dy + dy.signum() * 0.05, 0.16 + lift * 0.5]);
                points.push([x + dx + 0.03 * swing, dy + dy.signum() * 0.05, 0.02 + lift]);
                flags.push(contacts.unwrap_or(lift == 0.0));
            }
            StickFrame {
                t,
                points,
                contacts: flags,
            }
        })
        .collect();
    let mut segments = vec![(1, 4), (4, 10), (10, 7), (7, 1)];
    for leg in 0..4 {
        let h = 1 + 3 * leg;
        segments.extend([(0, h), (h, h + 1), (h + 1, h + 2)]);
    }
    StickFigureAnimation {
        title: "go2 · trot (synthetic)".into(),
        segments,
        feet: vec![3, 6, 9, 12],
        base: 0,
        frames,
    }
}

#[test]
fn select_frames_decimates_by_time() {
    let times: Vec<f64> = (0..=2000).map(|k| k as f64 * 0.001).collect();
    let keep = select_frames(&times, 0.04);
    assert_eq!(keep.len(), 51);
    assert!(
        keep.iter().enumerate().all(|(i, &k)| k == 40 * i),
        "{keep:?}"
    );
    assert_eq!(select_frames(&times, 0.02).len(), 101);
    let with_nan = [f64::NAN, 0.0, 0.01, 0.03, 0.05, 0.06];
    assert_eq!(select_frames(&with_nan, 0.02), vec![1, 3, 4, 5]);
    assert_eq!(select_frames(&[0.0, 0.5], 0.0), vec![0, 1]);
}

#[test]
fn gif_has_one_frame_per_decimated_step() {
    let (dir, _keep) = out_dir("stick");
    let anim = trot(2.0, 1000.0, None);
    let opts = GifOptions {
        size: (480, 220),
        ..GifOptions::default()
    };
    let path = dir.join("trot.gif");
    let (written, frames) = write_stick_figure_gif(&anim, &path, &opts).unwrap();
    assert_eq!(written, path);
    assert_eq!(frames, 51);

    let file = std::fs::File::open(&path).unwrap();
    let mut dec = gif::DecodeOptions::new().read_info(file).unwrap();
    assert_eq!((dec.width(), dec.height()), (480, 220));
    let mut count = 0;
    while let Some(frame) = dec.read_next_frame().unwrap() {
        assert_eq!(frame.delay, 4, "25 fps = 4 centiseconds per frame");
        count += 1;
    }
    assert_eq!(count, 51);

    // Half-speed playback shows twice as many frames of the same episode.
    let slow = GifOptions {
        playback_speed: 0.5,
        ..opts
    };
    let (_, frames) =
        write_stick_figure_gif(&trot(0.4, 1000.0, None), &dir.join("slow.gif"), &slow).unwrap();
    assert_eq!(frames, 21);
}

fn read_rgb(path: &Path) -> Vec<[u8; 3]> {
    let mut reader = png::Decoder::new(std::fs::File::open(path).unwrap())
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf[..info.buffer_size()]
        .chunks(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect()
}

#[test]
fn contact_feet_are_filled() {
    let (dir, _keep) = out_dir("stick_still");
    let opts = GifOptions::default();
    let orange = |path: &Path| {
        read_rgb(path)
            .iter()
            .filter(|p| **p == [0xd9, 0x5f, 0x02])
            .count()
    };
    let on = draw_stick_figure_frame(
        &trot(0.1, 100.0, Some(true)),
        3,
        &opts,
        &dir.join("on"),
        &ImageFormat::ALL,
    )
    .unwrap();
    let off = draw_stick_figure_frame(
        &trot(0.1, 100.0, Some(false)),
        3,
        &opts,
        &dir.join("off"),
        &[ImageFormat::Png],
    )
    .unwrap();
    let (a, b) = (orange(&on[0]), orange(&off[0]));
    // 8 foot discs (two views) of radius 6 are filled in one and rings in the other.
    assert!(
        a > b + 8 * 25,
        "orange pixels: in contact {a}, in flight {b}"
    );
    let svg = std::fs::read_to_string(&on[1]).unwrap();
    assert!(
        svg.contains("<text") && svg.contains("t = 0.03 s"),
        "time label missing"
    );
}

#[test]
fn bad_frames_are_errors_and_nan_states_still_draw() {
    let (dir, _keep) = out_dir("stick_bad");
    let opts = GifOptions {
        size: (400, 200),
        ..GifOptions::default()
    };
    let mut anim = trot(0.2, 100.0, None);
    anim.frames[5].contacts.pop();
    let err = write_stick_figure_gif(&anim, &dir.join("bad.gif"), &opts).unwrap_err();
    assert!(
        err.to_string().contains("frame 5") && err.to_string().contains("contact"),
        "{err}"
    );

    let mut anim = trot(0.2, 100.0, None);
    anim.segments.push((0, 99));
    assert!(write_stick_figure_gif(&anim, &dir.join("bad2.gif"), &opts).is_err());

    let mut anim = trot(0.2, 100.0, None);
    for f in &mut anim.frames[10..] {
        for p in &mut f.points {
            *p = [f64::NAN; 3];
        }
    }
    let (_, frames) = write_stick_figure_gif(&anim, &dir.join("nan.gif"), &opts).unwrap();
    assert_eq!(frames, 6);
    let err = write_stick_figure_gif(&anim, &dir.join("x.gif"), &GifOptions { fps: 0.0, ..opts })
        .unwrap_err();
    assert!(err.to_string().contains("fps"), "{err}");
}

#[test]
fn segments_follow_the_kinematic_tree() {
    let parents = [None, Some(0), Some(1), Some(0), Some(3)];
    assert_eq!(
        segments_from_parents(&parents),
        vec![(0, 1), (1, 2), (0, 3), (3, 4)]
    );
}
