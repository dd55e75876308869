//! The smoke experiment through the whole DAG: collect → train → eval (→ plot), with the
//! dataset read back and checked against what the expert planned.

use std::path::{Path, PathBuf};

use gaitlab::dataset::Dataset;

mod common;
use common::entries;

fn run(results: &Path, extra: &[&str]) -> String {
    common::run_experiment(results, "experiments/smoke.toml", extra)
}

fn dataset(results: &Path) -> Dataset {
    let collect = entries(results, "collect");
    assert_eq!(collect.len(), 1, "one collect entry: {collect:?}");
    Dataset::open(&collect[0].join("out").join("dataset")).expect("dataset opens")
}

#[test]
fn smoke_runs_the_whole_dag_and_a_rerun_is_a_no_op() {
    let dir = tempfile::tempdir().unwrap();
    let first = run(dir.path(), &[]);
    assert!(first.contains("0 failed"), "{first}");
    let second = run(dir.path(), &[]);
    assert!(
        second.contains("0 ran"),
        "rerun must be all cache hits: {second}"
    );

    // Eval tables: the paper's metrics per episode, for the expert and each policy.
    let evals = entries(dir.path(), "eval");
    assert_eq!(evals.len(), 1 + 4, "expert + four policies: {evals:?}");
    for e in &evals {
        let csv = std::fs::read_to_string(e.join("out").join("episodes.csv")).unwrap();
        let header = csv.lines().next().unwrap();
        for col in [
            "grid",
            "policy",
            "seed",
            "gait",
            "vx",
            "vy",
            "in_distribution",
            "t_surv",
            "t_max",
            "termination",
            "v_policy_x",
            "v_expert_x",
            "scaled_error",
        ] {
            assert!(
                header.split(',').any(|h| h == col),
                "missing column {col} in {header}"
            );
        }
        assert_eq!(csv.lines().count(), 1 + 2, "two episodes per controller");
    }

    // Training on the smoke dataset reduces the loss.
    for t in entries(dir.path(), "train") {
        let path = t.join("out").join("curve.parquet");
        let table = gaitlab::stages::table::Table::read_parquet(&path).unwrap();
        let cols = [table.floats("train_loss").unwrap()];
        let loss = &cols[0];
        assert!(
            loss.len() >= 2 && loss[loss.len() - 1] < loss[0],
            "train loss did not decrease: {loss:?}"
        );
    }

    // The human-facing view: report and figures, real PNG and SVG files.
    let view = dir.path().join("smoke");
    let report = std::fs::read_to_string(view.join("report.md")).expect("report.md in the view");
    assert!(
        report.contains("con") && report.contains("vel_gait"),
        "{report}"
    );
    let mut pngs = 0;
    let mut svgs = 0;
    for e in walk(&view) {
        let bytes = std::fs::read(&e).unwrap();
        match e.extension().and_then(|x| x.to_str()) {
            Some("png") => {
                assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", e.display());
                pngs += 1;
            }
            Some("svg") => {
                let text = String::from_utf8_lossy(&bytes);
                assert!(
                    text.contains("<svg") && text.contains("</svg>"),
                    "{}",
                    e.display()
                );
                svgs += 1;
            }
            _ => {}
        }
    }
    assert!(
        pngs >= 1 && svgs >= 1,
        "figures in the view: {pngs} png, {svgs} svg"
    );

    // Every trained policy is published runnable; the episode command drives the robot with
    // it and, shadowed by the expert, reports the torque gap on the states it visits.
    let policy = view.join("policies").join("con_seed0");
    for f in [
        "policy/policy.json",
        "policy/policy.safetensors",
        "train.json",
    ] {
        assert!(policy.join(f).exists(), "{} published", f);
    }
    for extra in ["--shadow-expert", "--expert-drives"] {
        let out = common::policy_episode("go2", &policy, "0.3", &[extra])
            .unwrap_or_else(|e| panic!("episode {extra}: {e}"));
        let report: serde_json::Value = serde_json::from_slice(&out).expect("json report");
        let shadow = &report["controller_stats"]["shadow_expert"];
        let err = shadow["torque_error_nm"].as_f64().expect("shadow error");
        assert!(err.is_finite() && err > 0.0, "{report}");
        assert!(!shadow["bins"].as_array().unwrap().is_empty(), "{report}");
        if extra == "--expert-drives" {
            assert_eq!(report["survived"], true, "the expert drives: {report}");
        }
    }
}

#[test]
fn two_fresh_runs_write_byte_identical_outputs() {
    // Every output file is a function of its stage key alone: wall times live in manifests.
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    run(a.path(), &[]);
    run(b.path(), &[]);
    let outputs = |root: &Path| -> Vec<PathBuf> {
        let cache = root.join("cache");
        let mut files: Vec<PathBuf> = walk(&cache)
            .into_iter()
            .filter(|p| p.components().any(|c| c.as_os_str() == "out"))
            .map(|p| p.strip_prefix(&cache).unwrap().to_path_buf())
            .collect();
        files.sort();
        files
    };
    let files = outputs(a.path());
    assert_eq!(files, outputs(b.path()));
    assert!(files.len() > 20, "{files:?}");
    for f in &files {
        let (x, y) = (
            std::fs::read(a.path().join("cache").join(f)).unwrap(),
            std::fs::read(b.path().join("cache").join(f)).unwrap(),
        );
        assert!(x == y, "{} differs between two runs", f.display());
    }
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(walk(&p));
            } else {
                out.push(p);
            }
        }
    }
    out
}

#[test]
fn dataset_has_the_documented_schema_and_contact_goals_match_contact_flags() {
    let dir = tempfile::tempdir().unwrap();
    // Plan fidelity is a property of the undisturbed expert: pushes and torque noise (on in the
    // base config) legitimately move touchdowns off the plan, by amounts that depend on the draw.
    run(
        dir.path(),
        &[
            "--only",
            "collect",
            "--set",
            "rollout.pushes.probability=0.0",
            "--set",
            "rollout.action_noise.torque_fraction=0.0",
        ],
    );
    let ds = dataset(dir.path());
    let schema = ds.schema();
    assert_eq!(schema.n_joints(), 12);
    assert_eq!(schema.n_feet(), 4);
    assert_eq!(schema.policy_state_features().len(), 45);
    assert!(ds.n_rows() > 100, "{} rows", ds.n_rows());
    let rollouts = ds.rollout_ids().unwrap();
    assert!(
        rollouts.iter().any(|r| r % 1000 != 0),
        "perturbed restarts present: {rollouts:?}"
    );

    // At each planned switch (time to switch below one sample), the measured contact flag
    // must reach the planned mode within a short window after the switch time.
    let t = ds.column_f64("t").unwrap();
    let rid = ds.rollout_column().unwrap();
    let mut events = 0;
    let mut agree = 0;
    for foot in ["FL", "FR", "RL", "RR"] {
        let mode = ds
            .column_f64(&format!("goal_contact0_{foot}_mode"))
            .unwrap();
        let tts = ds
            .column_f64(&format!("goal_contact0_{foot}_time"))
            .unwrap();
        let contact = ds.column_f64(&format!("contact_{foot}")).unwrap();
        for i in 0..t.len() {
            if tts[i] > 0.005 {
                continue;
            }
            let t_switch = t[i] + tts[i];
            let rows: Vec<usize> = (i..t.len())
                .take_while(|&j| rid[j] == rid[i] && t[j] <= t_switch + 0.04)
                .filter(|&j| t[j] >= t_switch - 1e-9)
                .collect();
            if rows.is_empty() {
                continue;
            }
            events += 1;
            if rows.iter().any(|&j| contact[j] == mode[i]) {
                agree += 1;
            }
        }
    }
    assert!(events >= 10, "only {events} planned switches seen");
    assert!(
        agree as f64 >= 0.9 * events as f64,
        "{agree} of {events} planned switches reached by the measured contact flags"
    );
}

#[test]
fn collection_is_bit_identical_at_any_thread_count() {
    let bytes = |threads: usize| {
        let dir = tempfile::tempdir().unwrap();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| run(dir.path(), &["--only", "collect"]));
        let ds = dataset(dir.path());
        std::fs::read(ds.parquet_path()).unwrap()
    };
    assert_eq!(bytes(1), bytes(2));
}

/// The observation the eval stage builds online must be the row the train stage reads.
#[test]
fn online_state_features_equal_the_dataset_columns_the_policy_trains_on() {
    use gaitlab::dataset::SampleState;
    use gaitlab::eval::observation::{state_width, write_state_features};
    use gaitlab::robot::StateLayout;
    let dir = tempfile::tempdir().unwrap();
    run(dir.path(), &["--only", "collect"]);
    let ds = dataset(dir.path());
    let schema = ds.schema();
    let names: Vec<String> = schema
        .policy_state_features()
        .into_iter()
        .map(|f| f.name)
        .collect();
    let (x, n, d) = ds.matrix::<f64, _>(&names).unwrap();
    assert_eq!(schema.state_layout(), StateLayout::Generic);
    assert_eq!(d, state_width(StateLayout::Generic, 12, 4));
    let col = |c: &str| ds.column_f64(c).unwrap();
    let joints = schema.spec().joints.clone();
    let feet = schema.spec().feet.clone();
    let g: Vec<Vec<f64>> = ["x", "y", "z"]
        .iter()
        .map(|a| col(&format!("gravity_b_{a}")))
        .collect();
    let lv: Vec<Vec<f64>> = ["x", "y", "z"]
        .iter()
        .map(|a| col(&format!("base_lin_vel_b_{a}")))
        .collect();
    let av: Vec<Vec<f64>> = ["x", "y", "z"]
        .iter()
        .map(|a| col(&format!("base_ang_vel_b_{a}")))
        .collect();
    let q: Vec<Vec<f64>> = joints.iter().map(|j| col(&format!("q_{j}"))).collect();
    let dq: Vec<Vec<f64>> = joints.iter().map(|j| col(&format!("dq_{j}"))).collect();
    let fb: Vec<Vec<Vec<f64>>> = feet
        .iter()
        .map(|f| {
            ["x", "y", "z"]
                .iter()
                .map(|a| col(&format!("foot_{f}_b_{a}")))
                .collect()
        })
        .collect();
    let mut out = vec![0.0; d];
    for r in (0..n).step_by(17) {
        let mut s = SampleState::zeros(12, 4);
        s.gravity_b = [g[0][r], g[1][r], g[2][r]];
        s.base_lin_vel_b = [lv[0][r], lv[1][r], lv[2][r]];
        s.base_ang_vel_b = [av[0][r], av[1][r], av[2][r]];
        for j in 0..12 {
            s.q[j] = q[j][r];
            s.dq[j] = dq[j][r];
        }
        for (dst, src) in s.feet_b.iter_mut().zip(&fb) {
            *dst = [src[0][r], src[1][r], src[2][r]];
        }
        write_state_features(StateLayout::Generic, &s, &mut out);
        assert_eq!(&out[..], &x[r * d..(r + 1) * d], "row {r}");
    }
}

#[test]
fn each_physics_backend_runs_the_whole_dag_under_its_own_keys() {
    let dir = tempfile::tempdir().unwrap();
    let rapier = run(dir.path(), &["--set", "sim.backend=\"rapier\""]);
    assert!(rapier.contains("0 failed"), "{rapier}");
    let native = run(dir.path(), &["--set", "sim.backend=\"native\""]);
    assert!(native.contains("0 failed"), "{native}");
    assert!(
        native.contains("0 cached"),
        "every simulating stage and what follows must rerun under another backend: {native}"
    );
    assert_eq!(
        entries(dir.path(), "collect").len(),
        2,
        "one dataset per backend"
    );
    let again = run(dir.path(), &["--set", "sim.backend=\"native\""]);
    assert!(again.contains("0 ran"), "{again}");
}
