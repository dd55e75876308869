//! Bolt policies that output PD set points (`[network] action = "pd"`, upstream Kp 2, Kd 0.1
//! from robots/bolt/robot.toml): labels derived from the expert torques, training, evaluation
//! under PD actuation and a CLI episode of the published policy.

use gaitlab::dataset::Dataset;

mod common;
use common::entries;

#[test]
fn a_bolt_pd_policy_trains_and_runs_episodes() {
    let dir = tempfile::tempdir().unwrap();
    let log = common::run_experiment(
        dir.path(),
        "experiments/smoke_biped.toml",
        &["--set", "network.action=\"pd\""],
    );
    assert!(log.contains("0 failed"), "{log}");

    // The labels: q_pd = q + (tau + Kd dq) / Kp with upstream's gains, so that PD actuation at
    // those gains applies the expert's torque.
    let collect = entries(dir.path(), "collect");
    let ds = Dataset::open(&collect[0].join("out").join("dataset")).unwrap();
    let col = |name: &str| ds.column_f64(name).unwrap();
    for j in ["FL_HAA", "FR_KFE"] {
        let (q, dq, tau, qpd) = (
            col(&format!("q_{j}")),
            col(&format!("dq_{j}")),
            col(&format!("tau_{j}")),
            col(&format!("qpd_{j}")),
        );
        for i in (0..ds.n_rows()).step_by(37) {
            let applied = 2.0 * (qpd[i] - q[i]) - 0.1 * dq[i];
            assert!((applied - tau[i]).abs() < 1e-9, "{j} row {i}");
        }
    }

    for t in entries(dir.path(), "train") {
        let info = std::fs::read_to_string(t.join("out").join("train.json")).unwrap();
        let info: serde_json::Value = serde_json::from_str(&info).unwrap();
        assert_eq!(info["action"], "pd", "{info}");
    }
    // Every policy episode ran under PD actuation and lasted some time.
    let evals = entries(dir.path(), "eval");
    let mut policy_rows = 0;
    for e in &evals {
        let csv = std::fs::read_to_string(e.join("out").join("episodes.csv")).unwrap();
        policy_rows += csv
            .lines()
            .skip(1)
            .filter(|l| !l.contains(",expert,"))
            .count();
    }
    assert_eq!(
        policy_rows,
        2 * 4 * 4,
        "two grids x four policies x four episodes"
    );

    let published = dir
        .path()
        .join("smoke_biped")
        .join("policies")
        .join("con_seed0");
    let out = common::policy_episode("bolt", &published, "0.3", &["--gait", "run"])
        .unwrap_or_else(|e| panic!("episode: {e}"));
    let report: serde_json::Value = serde_json::from_slice(&out).expect("json report");
    assert!(report["survived_s"].as_f64().unwrap() > 0.0, "{report}");
}
