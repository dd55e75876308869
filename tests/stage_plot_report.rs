//! The plot stage on synthetic eval/train outputs: tables, figures (valid PNG/SVG), the summary
//! numbers, report.md with its computed claims, missing cells, and errors that name the file.

use std::collections::BTreeSet;
use std::fs::File;
use std::path::{Path, PathBuf};

use gaitlab::config::Config;
use gaitlab::engine::Stage;
use gaitlab::goal::GoalPreset;
use gaitlab::policy::{ActionKind, KeepWeights};
use gaitlab::stages::plot::Plot;
use gaitlab::stages::report::{
    render_report, render_report_detailed, ReportError, ReportInputs, ReportParams, Verdict,
};
use gaitlab::stages::train_record::TrainRecord;
use polars::prelude::*;

const CONFIG: &str = r#"
[experiment]
name = "synthetic"
description = "Synthetic tables for the report tests."
seeds = [0, 1]

[rollout]
n_rollouts = 12
vx = [-0.1, 0.5]
vy = [-0.3, 0.3]
hold_velocity = 0.25

[goals]
con = "con"
vel_gait = "vel_gait"
vel_gait_con = "vel_gait_con"
con_gait = "con_gait"

[train]
epochs = 5
keep_weights = { ema = 0.99 }

[[eval]]
name = "ood"
gaits = ["trot", "jump"]
vx = { from = -0.3, to = 0.7, step = 0.2 }
vy = { from = -0.5, to = 0.5, step = 0.25 }
duration_s = 10.0

[[eval]]
name = "switch"
gaits = ["trot", "jump"]
vx = [0.2, 0.9]
vy = [0.0]
duration_s = 8.0
episodes_per_cell = 3
switching = { times_per_episode = 2 }

[[eval]]
name = "line"
gaits = ["trot"]
vx = [0.0, 0.3, 0.6]
vy = [0.0]
duration_s = 5.0
"#;

fn config() -> Config {
    toml::from_str(CONFIG).expect("test config parses")
}

/// One synthetic row of `episodes.parquet`.
#[derive(Clone, Debug)]
struct Row {
    grid: String,
    policy: String,
    seed: u64,
    gait: String,
    vx: f64,
    vy: f64,
    episode: u32,
    in_distribution: bool,
    switching: bool,
    t_surv: f64,
    t_max: f64,
    error: f64,
}

fn in_range(vx: f64, vy: f64) -> bool {
    (-0.1 - 1e-9..=0.5 + 1e-9).contains(&vx) && (-0.3 - 1e-9..=0.3 + 1e-9).contains(&vy)
}

/// Which policy survives an out-of-distribution command: `con` always, `vel_gait` when vx > 0.2,
/// `con_gait` when vy >= 0, `vel_gait_con` never; swapped roles with `swap`.
fn survives_ood(policy: &str, vx: f64, vy: f64, swap: bool) -> bool {
    let policy = match (swap, policy) {
        (true, "con") => "vel_gait_con",
        (true, "vel_gait_con") => "con",
        (_, p) => p,
    };
    match policy {
        "expert" | "con" => true,
        "vel_gait" => vx > 0.2,
        "con_gait" => vy >= -1e-9,
        _ => false,
    }
}

fn axis(from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step + 1e-3).floor() as usize;
    (0..=n).map(|i| from + i as f64 * step).collect()
}

#[allow(clippy::too_many_arguments)]
fn grid_rows(
    grid: &str,
    gaits: &[&str],
    vx: &[f64],
    vy: &[f64],
    t_max: f64,
    per_cell: u32,
    switching: bool,
    swap: bool,
) -> Vec<Row> {
    let mut rows = Vec::new();
    let policies = [
        ("expert", 0u64),
        ("con", 0),
        ("con", 1),
        ("vel_gait", 0),
        ("vel_gait", 1),
        ("vel_gait_con", 0),
        ("vel_gait_con", 1),
        ("con_gait", 0),
        ("con_gait", 1),
    ];
    for &(policy, seed) in &policies {
        for gait in gaits {
            for &x in vx {
                for &y in vy {
                    for episode in 0..per_cell {
                        let inside = in_range(x, y);
                        let ok = inside || survives_ood(policy, x, y, swap);
                        let t_surv = if ok { t_max } else { 0.3 * t_max };
                        let error = if policy == "expert" {
                            0.0
                        } else {
                            (0.1 + 0.01 * seed as f64) / (t_surv / t_max).max(0.1)
                        };
                        rows.push(Row {
                            grid: grid.into(),
                            policy: policy.into(),
                            seed,
                            gait: gait.to_string(),
                            vx: x,
                            vy: y,
                            episode,
                            in_distribution: inside,
                            switching,
                            t_surv,
                            t_max,
                            error,
                        });
                    }
                }
            }
        }
    }
    rows
}

fn all_rows(swap: bool) -> Vec<Vec<Row>> {
    vec![
        grid_rows(
            "ood",
            &["trot", "jump"],
            &axis(-0.3, 0.7, 0.2),
            &axis(-0.5, 0.5, 0.25),
            10.0,
            1,
            false,
            swap,
        ),
        grid_rows(
            "switch",
            &["trot", "jump"],
            &[0.2, 0.9],
            &[0.0],
            8.0,
            3,
            true,
            swap,
        ),
        grid_rows(
            "line",
            &["trot"],
            &[0.0, 0.3, 0.6],
            &[0.0],
            5.0,
            1,
            false,
            swap,
        ),
    ]
}

fn write_episodes(dir: &Path, rows: &[Row]) {
    std::fs::create_dir_all(dir).unwrap();
    let s = |name: &str, f: fn(&Row) -> String| {
        Column::new(name.into(), rows.iter().map(f).collect::<Vec<_>>())
    };
    let f = |name: &str, f: fn(&Row) -> f64| {
        Column::new(name.into(), rows.iter().map(f).collect::<Vec<_>>())
    };
    let b = |name: &str, f: fn(&Row) -> bool| {
        Column::new(name.into(), rows.iter().map(f).collect::<Vec<_>>())
    };
    let mut df = DataFrame::new(
        rows.len(),
        vec![
            s("grid", |r| r.grid.clone()),
            s("policy", |r| r.policy.clone()),
            Column::new(
                "seed".into(),
                rows.iter().map(|r| r.seed).collect::<Vec<u64>>(),
            ),
            s("gait", |r| r.gait.clone()),
            f("vx", |r| r.vx),
            f("vy", |r| r.vy),
            Column::new(
                "episode".into(),
                rows.iter().map(|r| r.episode).collect::<Vec<u32>>(),
            ),
            b("in_distribution", |r| r.in_distribution),
            b("switching", |r| r.switching),
            f("t_surv", |r| r.t_surv),
            f("t_max", |r| r.t_max),
            s("termination", |r| {
                if r.t_surv < r.t_max {
                    "pitch".to_string()
                } else {
                    String::new()
                }
            }),
            f("v_policy_x", |r| r.vx * 0.9),
            f("v_policy_y", |r| r.vy * 0.9),
            f("v_expert_x", |r| r.vx),
            f("v_expert_y", |r| r.vy),
            f("scaled_error", |r| r.error),
        ],
    )
    .unwrap();
    let mut file = File::create(dir.join("episodes.parquet")).unwrap();
    ParquetWriter::new(&mut file).finish(&mut df).unwrap();
}

fn write_train(dir: &Path, policy: &str, seed: u64, epochs: u32) {
    std::fs::create_dir_all(dir).unwrap();
    let e: Vec<u32> = (0..epochs).collect();
    let train: Vec<f64> = e
        .iter()
        .map(|&i| 1.0 / (1.0 + i as f64) + 0.01 * seed as f64)
        .collect();
    let val: Vec<f64> = train.iter().map(|t| 1.2 * t).collect();
    let secs: Vec<f64> = e.iter().map(|&i| 0.5 * (i + 1) as f64).collect();
    let (last_train, last_val) = (train.last().copied(), val.last().copied());
    let mut df = DataFrame::new(
        e.len(),
        vec![
            Column::new("epoch".into(), e),
            Column::new("train_loss".into(), train),
            Column::new("val_loss".into(), val),
            Column::new("seconds".into(), secs),
        ],
    )
    .unwrap();
    let mut file = File::create(dir.join("curve.parquet")).unwrap();
    ParquetWriter::new(&mut file).finish(&mut df).unwrap();
    TrainRecord {
        policy: policy.to_string(),
        seed,
        round: 0,
        goal: GoalPreset::Con.spec(),
        gaits: vec!["trot".into()],
        observation: "generic".into(),
        action: ActionKind::Torque,
        inputs: 65,
        outputs: 12,
        rows: 1000,
        final_train_loss: last_train,
        final_val_loss: last_val,
        best_val_loss: last_val,
        keep_weights: KeepWeights::Ema(0.99),
        bc_baseline: false,
        // Distinct from every curve value, so the report's column must come from the record.
        kept_val_loss: Some(0.0123 + 1e-4 * seed as f64),
    }
    .write(dir)
    .unwrap();
}

/// Upstream folders like the engine's: one eval folder per grid, one train folder per run.
fn upstream(root: &Path, grids: &[Vec<Row>]) -> ReportInputs {
    let mut eval_dirs = Vec::new();
    for (i, rows) in grids.iter().enumerate() {
        let d = root.join(format!("eval{i}"));
        write_episodes(&d, rows);
        eval_dirs.push(d);
    }
    let mut train_dirs = Vec::new();
    for policy in ["con", "vel_gait", "vel_gait_con", "con_gait"] {
        for seed in [0, 1] {
            let d = root.join(format!("train_{policy}_{seed}"));
            write_train(&d, policy, seed, 5);
            train_dirs.push(d);
        }
    }
    ReportInputs {
        params: ReportParams::from_config(&config()),
        eval_dirs,
        train_dirs,
    }
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert!(info.width > 200 && info.height > 200, "{}", path.display());
    // Not blank: a drawn figure has many distinct colours.
    let distinct: BTreeSet<&[u8]> = buf[..info.buffer_size()].chunks(3).collect();
    assert!(distinct.len() > 20, "{} looks blank", path.display());
}

fn assert_svg(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(text.contains("<svg"), "{} lacks <svg", path.display());
    assert!(text.contains("<text"), "{} lacks <text", path.display());
    assert!(
        text.trim_end().ends_with("</svg>"),
        "{} is truncated",
        path.display()
    );
}

/// `GAITLAB_REPORT_KEEP=/dir` keeps the output of a test there, to look at it.
fn keep_dir(name: &str) -> Option<PathBuf> {
    let d = PathBuf::from(std::env::var_os("GAITLAB_REPORT_KEEP")?).join(name);
    // A kept folder from an earlier run must not leave stale figures behind.
    let _ = std::fs::remove_dir_all(&d);
    Some(d)
}

fn read_parquet(path: &Path) -> DataFrame {
    ParquetReader::new(File::open(path).unwrap())
        .finish()
        .unwrap()
}

#[test]
fn synthetic_run_writes_tables_figures_and_report() {
    let tmp = tempfile::tempdir().unwrap();
    let inputs = upstream(&tmp.path().join("up"), &all_rows(false));
    let out = keep_dir("main").unwrap_or_else(|| tmp.path().join("out"));
    let rendered = render_report_detailed(&inputs, &out).unwrap();

    // Every expected figure exists in both formats and is valid.
    let stems = [
        "heatmap_ood_trot",
        "heatmap_ood_jump",
        "switching_switch",
        "sweep_switch_trot_survival",
        "sweep_switch_jump_error",
        "sweep_line_trot_survival",
        "sweep_line_trot_error",
        "training_curves",
    ];
    for stem in stems {
        assert_png(&out.join(format!("figures/{stem}.png")));
        assert_svg(&out.join(format!("figures/{stem}.svg")));
    }
    let published: BTreeSet<&str> = rendered
        .summary
        .view
        .iter()
        .map(|v| v.name.as_str())
        .collect();
    for stem in stems {
        assert!(
            published.contains(format!("figures/{stem}.png").as_str()),
            "{stem}"
        );
        assert!(
            published.contains(format!("figures/{stem}.svg").as_str()),
            "{stem}"
        );
    }
    for f in [
        "report.md",
        "summary.csv",
        "summary_by_policy.csv",
        "episodes_all.csv",
    ] {
        assert!(published.contains(f), "{f} not published");
        assert!(out.join(f).is_file(), "{f} missing");
    }
    for v in &rendered.summary.view {
        assert!(
            out.join(&v.output).is_file(),
            "{} published but absent",
            v.output
        );
    }

    // Concatenated episodes: every row of every grid.
    let n_rows: usize = all_rows(false).iter().map(Vec::len).sum();
    let all = read_parquet(&out.join("episodes_all.parquet"));
    assert_eq!(all.height(), n_rows);
    assert_eq!(rendered.summary.metrics["episodes"], n_rows as f64);
    let csv = std::fs::read_to_string(out.join("episodes_all.csv")).unwrap();
    assert_eq!(csv.lines().count(), n_rows + 1);
    assert!(csv.starts_with("grid,policy,seed,round,gait,vx,vy,episode,in_distribution,switching,"));

    // Summary rows: one per distinct (grid, policy, gait, in_distribution).
    let keys: BTreeSet<(String, String, String, bool)> = all_rows(false)
        .concat()
        .into_iter()
        .map(|r| (r.grid, r.policy, r.gait, r.in_distribution))
        .collect();
    assert_eq!(rendered.rows.len(), keys.len());
    let summary = read_parquet(&out.join("summary.parquet"));
    assert_eq!(summary.height(), keys.len());
    let header = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(header.starts_with(
        "grid,policy,gait,in_distribution,n_episodes,n_seeds,survival_rate,survival_lo,survival_hi,"
    ));

    // Numbers of known groups. OOD cells of grid "ood": 30 cells, 12 inside the training range.
    let row = |grid: &str, policy: &str, gait: &str, inside: bool| {
        rendered
            .rows
            .iter()
            .find(|r| {
                r.grid == grid
                    && r.policy == policy
                    && r.gait == gait
                    && r.in_distribution == inside
            })
            .unwrap_or_else(|| panic!("no row {grid} {policy} {gait} {inside}"))
            .clone()
    };
    let vgc = row("ood", "vel_gait_con", "trot", false);
    assert_eq!((vgc.n_episodes, vgc.n_seeds), (36, 2));
    assert_eq!(vgc.survival_rate, 0.0);
    assert_eq!((vgc.survival_lo, vgc.survival_hi), (0.0, 0.0));
    assert!((vgc.t_surv_mean - 3.0).abs() < 1e-12 && (vgc.t_surv_median - 3.0).abs() < 1e-12);
    // ε = (0.1 + 0.01 seed) / 0.3: mean over seeds 0 and 1 is 0.105 / 0.3.
    assert!(
        (vgc.error_mean - 0.105 / 0.3).abs() < 1e-12,
        "{}",
        vgc.error_mean
    );
    assert!(vgc.error_lo <= vgc.error_mean && vgc.error_mean <= vgc.error_hi);
    assert!(vgc.error_lo >= 0.1 / 0.3 - 1e-12 && vgc.error_hi <= 0.11 / 0.3 + 1e-12);
    // vel_gait survives OOD when vx > 0.2: vx ∈ {0.3, 0.5, 0.7} of the 18 OOD cells.
    let vg = row("ood", "vel_gait", "jump", false);
    let ood_cells: Vec<(f64, f64)> = axis(-0.3, 0.7, 0.2)
        .into_iter()
        .flat_map(|x| axis(-0.5, 0.5, 0.25).into_iter().map(move |y| (x, y)))
        .filter(|&(x, y)| !in_range(x, y))
        .collect();
    let ok = ood_cells.iter().filter(|c| c.0 > 0.2).count();
    assert_eq!(ood_cells.len(), 18);
    assert!((vg.survival_rate - ok as f64 / 18.0).abs() < 1e-12);
    assert!(vg.survival_lo < vg.survival_rate && vg.survival_rate < vg.survival_hi);
    let t = row("ood", "con", "trot", true);
    assert_eq!(
        (t.n_episodes, t.survival_rate, t.t_surv_mean),
        (24, 1.0, 10.0)
    );
    // Pooled over gaits, with 3 episodes per cell on the switching grid.
    let pooled = rendered
        .by_policy
        .iter()
        .find(|r| r.grid == "switch" && r.policy == "con_gait" && !r.in_distribution)
        .unwrap();
    assert_eq!(
        (pooled.gait.as_str(), pooled.n_episodes),
        ("all", 2 * 2 * 3)
    );

    // report.md: configuration, the table, figures and claims with computed numbers.
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "# Experiment `synthetic`",
        "Synthetic tables for the report tests.",
        "| con | Con. | contact | 1 |",
        "| vel_gait_con | Vel.+Gait+Con. | velocity + gait + phase + contact | 1 |",
        "5 epochs",
        "- Weights kept: exponential moving average over steps, decay 0.99",
        "a later segment keeps the previous (vx, vy) with probability 0.25",
        "| best val loss | kept weights' val loss |",
        "| 1.2300e-2 |",
        "| 1.2400e-2 |",
        "| policy | gait | commands | episodes | seeds | survival [%] |",
        "| Vel.+Gait+Con. | trot | out | 36 | 2 | 0.0 [0.0, 0.0] | 3.00 [3.00, 3.00] | 3.00 |",
        "![Grid ood: heatmaps (Fig. 6)](figures/heatmap_ood_trot.png)",
        "(figures/switching_switch.png)",
        "(figures/training_curves.png)",
        "## Comparison with the paper",
        "**supported** on grid `ood`",
        "Con. 36/36 cells (100.0 %)",
        "Vel.+Gait+Con. 0/36 cells (0.0 %)",
    ] {
        assert!(md.contains(needle), "report.md lacks {needle:?}:\n{md}");
    }
    let claims: Vec<_> = rendered
        .claims
        .checks
        .iter()
        .filter(|c| c.grid == "ood")
        .collect();
    assert_eq!(claims.len(), 2);
    assert!(
        claims.iter().all(|c| c.verdict == Verdict::Supported),
        "{claims:?}"
    );
    let m = &rendered.summary.metrics;
    assert_eq!(m["survival_ood_con"], 1.0);
    assert_eq!(m["survival_ood_vel_gait_con"], 0.0);
    assert_eq!(m["survival_id_vel_gait"], 1.0);
    assert_eq!(m["claim1_ood"], 1.0);

    // Deterministic: a second render gives the same tables and report.
    let out2 = tmp.path().join("out2");
    render_report(&inputs, &out2).unwrap();
    for f in ["summary.csv", "report.md", "episodes_all.csv"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(out2.join(f)).unwrap(),
            "{f} differs between runs"
        );
    }
}

#[test]
fn claims_follow_the_numbers_when_the_roles_swap() {
    let tmp = tempfile::tempdir().unwrap();
    let inputs = upstream(&tmp.path().join("up"), &all_rows(true)[..1]);
    let out = tmp.path().join("out");
    let rendered = render_report_detailed(&inputs, &out).unwrap();
    let checks = &rendered.claims.checks;
    assert_eq!(checks.len(), 2);
    assert!(
        checks.iter().all(|c| c.verdict == Verdict::NotSupported),
        "{checks:?}"
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("**not supported** on grid `ood`"), "{md}");
    assert!(md.contains("Con. 0/36 cells (0.0 %)"), "{md}");
    assert_eq!(rendered.summary.metrics["claim2_ood"], 0.0);
}

#[test]
fn a_grid_with_missing_cells_and_policies_still_renders() {
    let tmp = tempfile::tempdir().unwrap();
    let mut rows = all_rows(false).swap_remove(0);
    // Drop every third row, and con_gait entirely for jump.
    let mut k = 0;
    rows.retain(|r| {
        k += 1;
        k % 3 != 0 && !(r.policy == "con_gait" && r.gait == "jump")
    });
    let mut inputs = upstream(&tmp.path().join("up"), &[rows.clone()]);
    inputs.train_dirs.clear();
    let out = tmp.path().join("out");
    let rendered = render_report_detailed(&inputs, &out).unwrap();
    for stem in ["heatmap_ood_trot", "heatmap_ood_jump"] {
        assert_png(&out.join(format!("figures/{stem}.png")));
        assert_svg(&out.join(format!("figures/{stem}.svg")));
    }
    let jump_svg = std::fs::read_to_string(out.join("figures/heatmap_ood_jump.svg")).unwrap();
    assert!(
        !jump_svg.contains("Con.+Gait"),
        "absent policy drawn as a column"
    );
    assert!(rendered
        .figures
        .notes
        .iter()
        .any(|n| n.contains("No train outputs")));
    assert!(!out.join("figures/training_curves.png").exists());
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("No train outputs upstream"));
}

#[test]
fn garbage_and_malformed_inputs_are_errors_naming_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let params = ReportParams::from_config(&config());
    let out = tmp.path().join("out");

    let garbage = tmp.path().join("garbage");
    std::fs::create_dir_all(&garbage).unwrap();
    std::fs::write(garbage.join("episodes.parquet"), b"this is not parquet").unwrap();
    let inputs = ReportInputs {
        params: params.clone(),
        eval_dirs: vec![garbage.clone()],
        train_dirs: vec![],
    };
    let err = render_report(&inputs, &out).unwrap_err();
    assert!(matches!(err, ReportError::Table { .. }), "{err:?}");
    assert!(
        err.to_string()
            .contains(&garbage.join("episodes.parquet").display().to_string()),
        "{err}"
    );

    // A table without `scaled_error`.
    let partial = tmp.path().join("partial");
    std::fs::create_dir_all(&partial).unwrap();
    let mut df = DataFrame::new(1, vec![Column::new("grid".into(), vec!["g"])]).unwrap();
    ParquetWriter::new(File::create(partial.join("episodes.parquet")).unwrap())
        .finish(&mut df)
        .unwrap();
    let inputs = ReportInputs {
        eval_dirs: vec![partial.clone()],
        ..inputs
    };
    let err = render_report(&inputs, &out).unwrap_err().to_string();
    assert!(
        err.contains("partial") && err.contains("missing column `policy`"),
        "{err}"
    );

    // A string where a number belongs.
    let typed = tmp.path().join("typed");
    let mut rows = all_rows(false).swap_remove(2);
    rows.truncate(2);
    write_episodes(&typed, &rows);
    let mut df = read_parquet(&typed.join("episodes.parquet"));
    df.replace(
        "t_surv",
        Column::new("t_surv".into(), vec!["long", "short"]),
    )
    .unwrap();
    ParquetWriter::new(File::create(typed.join("episodes.parquet")).unwrap())
        .finish(&mut df)
        .unwrap();
    let inputs = ReportInputs {
        eval_dirs: vec![typed.clone()],
        ..inputs
    };
    let err = render_report(&inputs, &out).unwrap_err().to_string();
    assert!(
        err.contains("typed") && err.contains("`t_surv`") && err.contains("number"),
        "{err}"
    );

    // A missing folder, an empty table and a broken train.json.
    let inputs = ReportInputs {
        eval_dirs: vec![tmp.path().join("nowhere")],
        ..inputs
    };
    assert!(render_report(&inputs, &out)
        .unwrap_err()
        .to_string()
        .contains("nowhere"));
    let empty = tmp.path().join("empty");
    write_episodes(&empty, &[]);
    let inputs = ReportInputs {
        eval_dirs: vec![empty.clone()],
        ..inputs
    };
    let err = render_report(&inputs, &out).unwrap_err();
    assert!(matches!(err, ReportError::NoEpisodes { .. }), "{err:?}");
    let good = tmp.path().join("good");
    write_episodes(&good, &rows);
    let train = tmp.path().join("train_bad");
    write_train(&train, "con", 0, 3);
    std::fs::write(train.join("train.json"), "{\"seed\": 0}").unwrap();
    let inputs = ReportInputs {
        eval_dirs: vec![good],
        train_dirs: vec![train.clone()],
        ..inputs
    };
    let err = render_report(&inputs, &out).unwrap_err().to_string();
    assert!(
        err.contains("train.json") && err.contains("`policy`"),
        "{err}"
    );
}

#[test]
fn the_stage_declares_its_name_modules_and_params() {
    let stage = Plot::new(&config());
    assert_eq!(stage.name(), "plot");
    // Its code inputs are derived from its own file: they reach the report and the figures.
    let code = gaitlab::engine::code_inputs::CodeInputs::embedded()
        .stage_code(&stage.modules(), &stage.modules_not_run())
        .unwrap();
    assert!(code.files.contains_key("stages/report/claims.rs"));
    assert!(code.files.contains_key("plot/heatmap.rs"));
    let p = stage.params();
    assert_eq!(p["experiment"]["name"], "synthetic");
    assert_eq!(p["rollout"]["vx"], serde_json::json!([-0.1, 0.5]));
    assert!(p["eval"]["ood"]["vx"].is_object());
    assert!(p["eval"]["switch"]["switching"].is_object());
    assert_eq!(p["plot"]["formats"], serde_json::json!(["png", "svg"]));
    assert!(p["goals"]["vel_gait_con"]["blocks"].is_array());
    // Params are the stage's whole input besides upstream: a changed plot key changes them.
    let mut c = config();
    c.plot.dpi = 200;
    assert_ne!(Plot::new(&c).params(), p);
}

#[test]
fn claims_are_not_testable_without_the_policy_and_unknown_policies_keep_their_name() {
    let tmp = tempfile::tempdir().unwrap();
    let mut inputs = upstream(&tmp.path().join("up"), &all_rows(false)[..1]);
    inputs.params.goals.remove("con");
    inputs.train_dirs.truncate(2);
    let out = tmp.path().join("out");
    let rendered = render_report_detailed(&inputs, &out).unwrap();
    let c1 = rendered
        .claims
        .checks
        .iter()
        .find(|c| c.number == 1)
        .unwrap();
    assert_eq!(c1.verdict, Verdict::NotTestable);
    assert!(c1.explanation.contains("[contact]"), "{}", c1.explanation);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("**not testable** on grid `ood`"), "{md}");
    // The policy still appears under its goal name.
    assert!(md.contains("| con | trot | in | 24 | 2 |"), "{md}");
    assert!(!rendered.summary.metrics.contains_key("claim1_ood"));
}

#[test]
fn a_paper_sized_grid_renders() {
    let tmp = tempfile::tempdir().unwrap();
    let vx = axis(-0.4, 1.2, 0.1);
    let vy = axis(-0.6, 0.6, 0.1);
    assert_eq!(vx.len() * vy.len(), 221);
    // A grid name not in the config: the axes come from the table alone.
    let mut rows = grid_rows("paper", &["trot", "jump"], &vx, &vy, 10.0, 1, false, false);
    // A third seed for every learned policy.
    let extra: Vec<Row> = rows
        .iter()
        .filter(|r| r.policy != "expert" && r.seed == 1)
        .map(|r| Row {
            seed: 2,
            ..r.clone()
        })
        .collect();
    rows.extend(extra);
    let inputs = upstream(&tmp.path().join("up"), &[rows.clone()]);
    let out = keep_dir("paper").unwrap_or_else(|| tmp.path().join("out"));
    let start = std::time::Instant::now();
    let rendered = render_report_detailed(&inputs, &out).unwrap();
    eprintln!(
        "paper-sized report: {} episodes in {:?}",
        rows.len(),
        start.elapsed()
    );
    assert_png(&out.join("figures/heatmap_paper_jump.png"));
    let con = rendered
        .rows
        .iter()
        .find(|r| r.policy == "con" && r.gait == "trot" && !r.in_distribution)
        .unwrap();
    let ood = vx
        .iter()
        .flat_map(|&x| vy.iter().map(move |&y| (x, y)))
        .filter(|&(x, y)| !in_range(x, y))
        .count();
    assert_eq!((con.n_episodes as usize, con.n_seeds), (3 * ood, 3));
}

/// A stand-in for the real eval/train stages: writes the synthetic tables of its instance.
struct FakeUpstream {
    name: &'static str,
    params: serde_json::Value,
    rows: Vec<Row>,
    train: Option<(String, u64)>,
}

impl Stage for FakeUpstream {
    fn name(&self) -> &str {
        self.name
    }
    fn version(&self) -> u32 {
        1
    }
    fn params(&self) -> serde_json::Value {
        self.params.clone()
    }
    fn modules(&self) -> Vec<String> {
        vec!["stages/report".to_string()]
    }
    fn run(
        &self,
        _ctx: &gaitlab::engine::StageContext<'_>,
        out: &Path,
    ) -> Result<gaitlab::engine::Summary, gaitlab::engine::StageError> {
        match &self.train {
            Some((policy, seed)) => write_train(out, policy, *seed, 4),
            None => write_episodes(out, &self.rows),
        }
        Ok(gaitlab::engine::Summary::default())
    }
}

fn engine_pipeline() -> gaitlab::engine::Pipeline {
    use gaitlab::engine::StageInstance;
    gaitlab::engine::Pipeline::new()
        .stage("train", |r, _| {
            let mut v = Vec::new();
            for goal in r.config.goals.keys() {
                for &seed in &r.config.experiment.seeds {
                    let s = FakeUpstream {
                        name: "train",
                        params: r.subset(&[&format!("goals.{goal}"), "train"]),
                        rows: Vec::new(),
                        train: Some((goal.clone(), seed)),
                    };
                    v.push(StageInstance::new(format!("train/{goal}/seed{seed}"), s).seed(seed));
                }
            }
            Ok(v)
        })
        .stage("eval", |r, _| {
            let grids = all_rows(false);
            Ok(r.config
                .eval
                .iter()
                .zip(grids)
                .map(|(g, rows)| {
                    let s = FakeUpstream {
                        name: "eval",
                        params: r.subset(&[&format!("eval.{}", g.name)]),
                        rows,
                        train: None,
                    };
                    StageInstance::new(format!("eval/{}", g.name), s)
                })
                .collect())
        })
        .stage("plot", |r, made| {
            let mut inst = StageInstance::new("plot", Plot::new(&r.config));
            for m in made
                .iter()
                .filter(|m| matches!(m.stage.name(), "eval" | "train"))
            {
                inst = inst.after(m.id.clone());
            }
            Ok(vec![inst])
        })
}

#[test]
fn through_the_engine_the_report_lands_in_the_view_and_reruns_are_cached() {
    use gaitlab::engine::{Experiment, RunOptions, Store};
    let tmp = tempfile::tempdir().unwrap();
    let exp = tmp.path().join("exp.toml");
    std::fs::write(&exp, CONFIG).unwrap();
    let store = Store::new(tmp.path().join("results"));
    let opts = RunOptions {
        progress: false,
        jobs: 2,
        ..RunOptions::default()
    };
    let run = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Experiment::load(&exp, &sets, &engine_pipeline())
            .unwrap()
            .run(&store, &opts)
            .unwrap()
    };
    let r = run(&[]);
    assert_eq!((r.ran(), r.failed()), (8 + 3 + 1, 0));
    let view = tmp.path().join("results/synthetic");
    let md = std::fs::read_to_string(view.join("report.md")).unwrap();
    assert!(md.contains("## Comparison with the paper") && md.contains("**supported**"));
    assert_png(&view.join("figures/heatmap_ood_trot.png"));
    assert_svg(&view.join("figures/switching_switch.svg"));
    assert_png(&view.join("figures/training_curves.png"));
    assert!(view.join("summary.csv").is_file());
    // The report's relative figure links resolve inside the view.
    for line in md.lines().filter(|l| l.starts_with("![")) {
        let link = &line[line.find("](").unwrap() + 2..line.len() - 1];
        assert!(view.join(link).is_file(), "broken link {link}");
    }
    let r = run(&[]);
    assert_eq!((r.ran(), r.cached()), (0, 12));
    // A plot-only change reruns only the plot stage; SVG-only output drops the PNGs.
    let r = run(&["plot.formats=[\"svg\"]"]);
    assert_eq!((r.ran(), r.cached()), (1, 11));
    assert!(view.join("figures/heatmap_ood_trot.svg").is_file());
    assert!(!view.join("figures/heatmap_ood_trot.png").exists());
}

/// Fig. 5 on synthetic numbers: 36 directions at 0.5 m/s; each policy reaches a fixed share
/// of the commanded (vx, vy). The table has no `cmd_*` columns, so the reader derives them.
fn write_polar(dir: &Path, lateral_gain: &[(&str, f64)]) {
    std::fs::create_dir_all(dir).unwrap();
    /// Column vectors of the synthetic episode table.
    #[derive(Default)]
    struct Cols {
        policy: Vec<String>,
        vx: Vec<f64>,
        vy: Vec<f64>,
        v_policy_x: Vec<f64>,
        v_policy_y: Vec<f64>,
        inside: Vec<bool>,
        t_surv: Vec<f64>,
    }
    let mut cols = Cols::default();
    for (policy, gain) in lateral_gain {
        for k in 0..36 {
            let t = (10.0 * k as f64).to_radians();
            let (vx, vy) = (
                (0.5 * t.cos() * 1e9).round() / 1e9 + 0.0,
                (0.5 * t.sin() * 1e9).round() / 1e9 + 0.0,
            );
            cols.policy.push(policy.to_string());
            cols.vx.push(vx);
            cols.vy.push(vy);
            cols.v_policy_x.push(0.9 * vx);
            cols.v_policy_y.push(gain * vy);
            cols.inside.push(vy == 0.0);
            // Everyone but the worst lateral tracker survives.
            cols.t_surv
                .push(if *gain < 0.2 && vy != 0.0 { 3.0 } else { 10.0 });
        }
    }
    let n = cols.policy.len();
    let mut df = DataFrame::new(
        n,
        vec![
            Column::new("grid".into(), vec!["polar"; n]),
            Column::new("policy".into(), cols.policy.clone()),
            Column::new("seed".into(), vec![0u64; n]),
            Column::new("gait".into(), vec!["walk"; n]),
            Column::new("vx".into(), cols.vx.clone()),
            Column::new("vy".into(), cols.vy.clone()),
            Column::new("episode".into(), vec![0u32; n]),
            Column::new("in_distribution".into(), cols.inside.clone()),
            Column::new("switching".into(), vec![false; n]),
            Column::new("t_surv".into(), cols.t_surv.clone()),
            Column::new("t_max".into(), vec![10.0; n]),
            Column::new("termination".into(), vec![""; n]),
            Column::new("v_policy_x".into(), cols.v_policy_x.clone()),
            Column::new("v_policy_y".into(), cols.v_policy_y.clone()),
            Column::new("v_expert_x".into(), cols.vx.clone()),
            Column::new("v_expert_y".into(), cols.vy.clone()),
            Column::new("scaled_error".into(), vec![0.1; n]),
        ],
    )
    .unwrap();
    let mut file = File::create(dir.join("episodes.parquet")).unwrap();
    ParquetWriter::new(&mut file).finish(&mut df).unwrap();
}

fn polar_report(
    tmp: &Path,
    gains: &[(&str, f64)],
    name: &str,
) -> (gaitlab::stages::report::RenderedReport, String, PathBuf) {
    let polar_grid = "\n[[eval]]\nname = \"polar\"\ngaits = [\"walk\"]\nspeed = 0.5\ndirection_deg = { from = 0, to = 350, step = 10 }\n";
    let config: Config = toml::from_str(&format!("{CONFIG}{polar_grid}")).unwrap();
    let up = tmp.join("up");
    write_polar(&up.join("eval_polar"), gains);
    let inputs = ReportInputs {
        params: ReportParams::from_config(&config),
        eval_dirs: vec![up.join("eval_polar")],
        train_dirs: Vec::new(),
    };
    let out = keep_dir(name).unwrap_or_else(|| tmp.join("out"));
    let rendered = render_report_detailed(&inputs, &out).unwrap();
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    (rendered, md, out)
}

#[test]
fn a_polar_grid_gets_fig5_a_lateral_table_and_claims_3_and_4() {
    let gains = [
        ("expert", 1.0),
        ("con", 0.9),
        ("vel_gait", 0.1),
        ("vel_gait_con", 0.6),
        ("con_gait", 0.5),
    ];
    let tmp = tempfile::tempdir().unwrap();
    let (rendered, md, out) = polar_report(&tmp.path().join("a"), &gains, "polar");
    assert_png(&out.join("figures/polar_polar_walk.png"));
    assert_svg(&out.join("figures/polar_polar_walk.svg"));
    let fig = rendered
        .figures
        .figures
        .iter()
        .find(|f| f.grid == "polar")
        .unwrap();
    assert_eq!(fig.files.len(), 2);
    assert!(
        !out.join("figures/heatmap_polar_walk.png").exists(),
        "a polar grid is not a heatmap"
    );
    // The lateral table: 36 directions each, errors from the gains (mean |0.5 sin θ| = 1/π·…).
    let rows = &rendered.claims.lateral["polar"];
    let order: Vec<&str> = rows.iter().map(|r| r.policy.as_str()).collect();
    assert_eq!(
        order,
        ["expert", "con", "vel_gait_con", "con_gait", "vel_gait"]
    );
    let mean_abs_vy: f64 = (0..36)
        .map(|k| (0.5 * (10.0 * k as f64).to_radians().sin()).abs())
        .sum::<f64>()
        / 36.0;
    for r in rows {
        assert_eq!(r.directions, 36);
        let gain = gains.iter().find(|g| g.0 == r.policy).unwrap().1;
        assert!(
            (r.lateral_error - (1.0 - gain) * mean_abs_vy).abs() < 1e-9,
            "{r:?}"
        );
    }
    assert!(md.contains("### Grid `polar`, lateral tracking"), "{md}");
    assert!(md.contains("| Con. | 36 | 36 |"), "{md}");
    assert!(
        md.contains("![Grid polar: velocity per direction (Fig. 5)](figures/polar_polar_walk.png)")
    );
    let verdict = |n: u32| {
        rendered
            .claims
            .checks
            .iter()
            .find(|c| c.number == n && c.grid == "polar")
            .unwrap()
            .verdict
    };
    assert_eq!(verdict(3), Verdict::Supported);
    assert_eq!(verdict(4), Verdict::Supported);
    assert!(
        !rendered.claims.checks.iter().any(|c| c.number <= 2),
        "claims 1-2 are about cartesian grids"
    );
    assert_eq!(rendered.summary.metrics["claim3_polar"], 1.0);
    // The per-episode table carries the command's polar form.
    let all = read_parquet(&out.join("episodes_all.parquet"));
    let dirs = all.column("cmd_direction_deg").unwrap().f64().unwrap();
    assert!(dirs.iter().flatten().any(|d| (d - 350.0).abs() < 1e-6));
    // Swapped roles: the report says so.
    let swapped = [
        ("expert", 1.0),
        ("con", 0.1),
        ("vel_gait", 0.9),
        ("vel_gait_con", 0.6),
        ("con_gait", 0.5),
    ];
    let (rendered, md, _) = polar_report(&tmp.path().join("b"), &swapped, "polar_swapped");
    for n in [3, 4] {
        let c = rendered
            .claims
            .checks
            .iter()
            .find(|c| c.number == n)
            .unwrap();
        assert_eq!(c.verdict, Verdict::NotSupported, "{}", c.explanation);
    }
    assert!(md.contains("**Claim 3** — Con. tracks the commanded lateral velocity most closely. **not supported**"), "{md}");
}
