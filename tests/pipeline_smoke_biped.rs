//! The biped smoke experiment through the whole DAG (collect → train → eval → plot): Bolt's
//! DCM expert collects walk/run data with switches, policies train and run in closed loop
//! with the stepper as their contact planner, and the report and figures come out.

use std::path::Path;

use gaitlab::dataset::Dataset;
use gaitlab::robot::StateLayout;
use gaitlab::stages::table::read_episode_table;

mod common;
use common::entries;

fn run(results: &Path) -> String {
    common::run_experiment(results, "experiments/smoke_biped.toml", &[])
}

#[test]
fn biped_smoke_runs_collect_train_eval_and_plot() {
    let dir = tempfile::tempdir().unwrap();
    let log = run(dir.path());
    assert!(log.contains("0 failed"), "{log}");

    // The dataset: Bolt's layout, both gaits, planned touchdowns below the base.
    let collect = entries(dir.path(), "collect");
    assert_eq!(collect.len(), 1, "{collect:?}");
    let ds = Dataset::open(&collect[0].join("out").join("dataset")).unwrap();
    assert_eq!(ds.schema().n_joints(), 6);
    assert_eq!(ds.schema().n_feet(), 2);
    assert!(ds.n_rows() > 200, "{} rows", ds.n_rows());
    // Bolt's heading-frame observation (31, biped_base.toml) and both declared next-touchdown
    // goals (smoke_biped's con in world axes, the others' in the heading frame) are stored.
    assert_eq!(ds.schema().state_layout(), StateLayout::BoltHeading);
    assert_eq!(ds.schema().policy_state_features().len(), 31);
    assert_eq!(
        ds.column_f64("goal_next_touchdown_time").unwrap(),
        ds.column_f64("goal_next_touchdown_h_time").unwrap()
    );
    let tt = ds.column_f64("goal_next_touchdown_time").unwrap();
    assert!(
        tt.iter().all(|t| (0.0..1.0).contains(t)),
        "time to touchdown"
    );
    let planned = ds.column_f64("plan_contact_FL").unwrap();
    assert!(planned.contains(&1.0) && planned.contains(&0.0));
    let gaits = ds.gait_indices().unwrap();
    assert!(
        gaits.contains(&0) && gaits.contains(&1),
        "walk and run rows"
    );
    for foot in ["FL", "FR"] {
        let mode = ds
            .column_f64(&format!("goal_contact0_{foot}_mode"))
            .unwrap();
        let z = ds
            .column_f64(&format!("goal_contact0_{foot}_target_z"))
            .unwrap();
        let tts = ds
            .column_f64(&format!("goal_contact0_{foot}_time"))
            .unwrap();
        assert!(mode.contains(&1.0) && mode.contains(&0.0));
        for ((m, z), t) in mode.iter().zip(&z).zip(&tts) {
            assert!((0.0..1.0).contains(t), "time to switch {t}");
            if *m == 1.0 {
                // Base frame, not world (where a touchdown is at z ≈ 0): well below the base,
                // by less than the nominal 0.3 m when a push or restart has crouched it.
                assert!(*z < -0.10, "touchdown target z {z} in the base frame");
            }
        }
    }

    // Each published policy records its state layout and width (31 + goal).
    let trains = entries(dir.path(), "train");
    assert_eq!(trains.len(), 4, "{trains:?}");
    let mut widths = Vec::new();
    for t in &trains {
        let info: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(t.join("out").join("train.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(info["observation"], "bolt_heading", "{info}");
        widths.push((
            info["policy"].as_str().unwrap().to_string(),
            info["inputs"].as_u64().unwrap(),
        ));
    }
    widths.sort();
    let want = [
        ("con", 35),
        ("con_gait", 37),
        ("vel_con", 38),
        ("vel_gait", 37),
    ]
    .map(|(n, w)| (n.to_string(), w));
    assert_eq!(widths, want);

    // Eval: per grid the expert and each policy, one row per episode of the 2 x 2 grid and of
    // the four-direction polar grid.
    let evals = entries(dir.path(), "eval");
    assert_eq!(
        evals.len(),
        2 * (1 + 4),
        "expert + four policies per grid: {evals:?}"
    );
    let mut expert_rows = 0;
    let mut polar_tables = 0;
    for e in &evals {
        let out = e.join("out");
        let csv = std::fs::read_to_string(out.join("episodes.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + 4, "{csv}");
        let header = csv.lines().next().unwrap();
        assert!(
            header.contains("cmd_speed") && header.contains("cmd_direction_deg"),
            "{header}"
        );
        for line in csv.lines().skip(1).filter(|l| l.contains(",expert,")) {
            expert_rows += 1;
            assert!(line.contains(",0.5,0.5,"), "the expert survives: {line}");
        }
        let rows = read_episode_table(&out.join("episodes.parquet")).unwrap();
        if rows[0].grid == "polar" {
            polar_tables += 1;
            let got: Vec<(f64, f64, f64, f64)> = rows
                .iter()
                .map(|r| (r.cmd_direction_deg, r.cmd_speed, r.vx, r.vy))
                .collect();
            assert_eq!(
                got,
                [
                    (0.0, 0.3, 0.3, 0.0),
                    (90.0, 0.3, 0.0, 0.3),
                    (180.0, 0.3, -0.3, 0.0),
                    (270.0, 0.3, 0.0, -0.3)
                ],
                "{csv}"
            );
            // Trained with vy = 0: only the sagittal directions are in distribution.
            let inside: Vec<bool> = rows.iter().map(|r| r.in_distribution).collect();
            assert_eq!(inside, [true, false, true, false]);
        } else {
            // A cartesian grid's polar form is computed from vx, vy.
            for r in &rows {
                assert_eq!(
                    (r.cmd_speed, r.cmd_direction_deg),
                    (r.vx.abs(), if r.vx < 0.0 { 180.0 } else { 0.0 })
                );
            }
        }
    }
    assert_eq!(polar_tables, 5);
    assert_eq!(expert_rows, 8);

    let view = dir.path().join("smoke_biped");
    // A published Bolt policy runs from the CLI (in the layout its train.json names, not
    // robot.toml's); one whose train.json names a layout its inputs are not is refused with
    // a message naming the layout and the stored inputs.
    let published = view.join("policies").join("vel_con_seed0");
    let episode = |policy: &Path| common::policy_episode("bolt", policy, "0.2", &[]);
    let out = episode(&published).unwrap_or_else(|e| panic!("episode: {e}"));
    let report: serde_json::Value = serde_json::from_slice(&out).expect("json report");
    assert!(report["survived_s"].as_f64().unwrap() > 0.0, "{report}");
    let other = tempfile::tempdir().unwrap();
    let copy = other.path().join("generic");
    std::fs::create_dir_all(copy.join("policy")).unwrap();
    for f in ["policy/policy.json", "policy/policy.safetensors"] {
        std::fs::copy(published.join(f), copy.join(f)).unwrap();
    }
    let info = std::fs::read_to_string(published.join("train.json")).unwrap();
    assert!(info.contains("\"bolt_heading\""), "{info}");
    std::fs::write(
        copy.join("train.json"),
        info.replace("\"bolt_heading\"", "\"generic\""),
    )
    .unwrap();
    let err = episode(&copy)
        .expect_err("layout mismatch refused")
        .to_string();
    assert!(
        err.contains("`generic`") && err.contains("base_tilt_x"),
        "{err}"
    );
    let report = std::fs::read_to_string(view.join("report.md")).expect("report.md");
    assert!(
        report.contains("con") && report.contains("vel_gait"),
        "{report}"
    );
    // How episodes end: both horizons per policy, and one column per termination reason.
    assert!(
        report.contains("## How episodes end")
            && report
                .contains("| grid | policy | episodes | survival 2 s [%] | survival T_max [%] |")
            && report.contains("survival at 2 s (reactive_planners_ccbc's episode length)"),
        "{report}"
    );
    // Fig. 5 and its table and claims.
    assert!(
        report.contains("### Grid `polar`, lateral tracking"),
        "{report}"
    );
    assert!(
        report.contains("**Claim 3**") && report.contains("**Claim 4**"),
        "{report}"
    );
    assert!(
        report.contains(
            "![Grid polar: velocity per direction (Fig. 5)](figures/polar_polar_walk.png)"
        ),
        "{report}"
    );
    common::assert_png(&view.join("figures").join("polar_polar_walk.png"));
    common::assert_svg(&view.join("figures").join("polar_polar_walk.svg"));
    let pngs = std::fs::read_dir(view.join("figures"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().extension().is_some_and(|x| x == "png"))
        .count();
    assert!(pngs >= 3, "{pngs} figures");
}
