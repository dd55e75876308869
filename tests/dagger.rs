//! `[dagger]`: round datasets (collect's schema plus `round`, `expert_share`), labels that are
//! the expert's actions on the states the policy visited (replayed here without the stage's
//! code), β = 1 reproducing the expert's own rollout, round 0 sharing the BC experiment's keys,
//! and datasets that do not depend on `--jobs`.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use gaitlab::dataset::Dataset;
use gaitlab::eval::{policy_controller, PolicyStart};
use gaitlab::expert::{build_expert, Expert};
use gaitlab::policy::ActionKind;
use gaitlab::policy::Policy;
use gaitlab::robot::RobotDescription;
use gaitlab::sim::{
    run_episode, Actuation, Controller, EpisodeOptions, RobotState, SimOptions, Simulator,
    TerminationLimits,
};
use gaitlab::stages::collect::dataset_schema;
use gaitlab::stages::rounds::ROUND_ID_BASE;
use gaitlab::stages::sim_options::sim_options;

mod common;
use common::entries;

const SMOKE_DAGGER: &str = "experiments/smoke_dagger.toml";

/// The single committed entry of `stage` whose output has `file` and whose JSON `file`
/// matches `round`.
fn round_entry(results: &Path, stage: &str, file: &str, round: u64) -> PathBuf {
    let found: Vec<PathBuf> = entries(results, stage)
        .into_iter()
        .filter(|e| {
            let p = e.join("out").join(file);
            std::fs::read(&p)
                .ok()
                .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
                .is_some_and(|v| v["round"].as_u64() == Some(round))
        })
        .collect();
    assert_eq!(
        found.len(),
        1,
        "one {stage} entry of round {round}: {found:?}"
    );
    found[0].join("out")
}

fn rows_of(ds: &Dataset, rollout: u32, columns: &[String]) -> Vec<Vec<f64>> {
    let ids = ds.rollout_column().expect("rollout column");
    let names: Vec<&str> = columns.iter().map(String::as_str).collect();
    let (m, n, d) = ds.matrix::<f64, _>(&names).expect("columns");
    (0..n)
        .filter(|&r| ids[r] == rollout)
        .map(|r| m[r * d..(r + 1) * d].to_vec())
        .collect()
}

/// A round's `dagger.json` and its episode 0's first segment (vx, vy, gait).
fn first_segment(round: &Path) -> (serde_json::Value, (f64, f64, String)) {
    let info: serde_json::Value =
        serde_json::from_slice(&std::fs::read(round.join("dagger.json")).expect("dagger.json"))
            .expect("JSON");
    let seg = &info["segments"][0][0];
    let first = (
        seg["vx"].as_f64().expect("vx"),
        seg["vy"].as_f64().expect("vy"),
        seg["gait"].as_str().expect("gait").to_string(),
    );
    (info, first)
}

fn go2() -> Arc<RobotDescription> {
    Arc::new(RobotDescription::load(Path::new("robots/go2")).expect("robots/go2 loads"))
}

/// Replays a round episode: the round's policy drives as in evaluation (PD actuation in the
/// simulator), a fresh expert beside it sees every state; its clamped torques at the sampled
/// ticks are the labels the stage should have written.
struct Replay {
    policy: gaitlab::eval::PolicyController,
    expert: Box<dyn Expert>,
    limits: Vec<f64>,
    every: usize,
    tick: usize,
    labels: Vec<Vec<f64>>,
    scratch: Vec<f64>,
}

impl Controller for Replay {
    fn reset(&mut self, state: &RobotState) {
        self.expert.reset(state);
    }

    fn act(&mut self, state: &RobotState, command: &mut [f64]) -> Result<(), String> {
        self.expert.act(state, &mut self.scratch)?;
        if self.tick.is_multiple_of(self.every) {
            self.labels.push(
                self.scratch
                    .iter()
                    .zip(&self.limits)
                    .map(|(t, l)| t.clamp(-l, *l))
                    .collect(),
            );
        }
        self.tick += 1;
        self.policy.act(state, command)
    }
}

#[test]
fn dagger_rounds_label_the_policys_own_states_with_the_experts_actions() {
    let dir = tempfile::tempdir().expect("temp folder");
    let log = common::run_experiment(dir.path(), SMOKE_DAGGER, &[]);
    assert!(log.contains("0 failed"), "{log}");
    assert_eq!(entries(dir.path(), "dagger").len(), 2, "two rounds of con");

    let collect = Dataset::open(&entries(dir.path(), "collect")[0].join("out/dataset"))
        .expect("collect dataset");
    let round1 = round_entry(dir.path(), "dagger", "dagger.json", 1);
    let ds = Dataset::open(&round1.join("dataset")).expect("round dataset opens");
    // Collect's schema, then the two round columns.
    let mut want: Vec<String> = collect
        .frame()
        .get_column_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    want.extend(["round".to_string(), "expert_share".to_string()]);
    let got: Vec<String> = ds
        .frame()
        .get_column_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert_eq!(got, want);
    assert_eq!(ds.schema().columns(), collect.schema().columns());
    let share = ds.frame().column("expert_share").expect("expert_share");
    let share = share.as_materialized_series().f64().expect("f64 column");
    assert!(share.into_no_null_iter().all(|b| b == 0.0));
    let ids = ds.rollout_column().unwrap();
    assert!(ids
        .iter()
        .all(|&r| r == ROUND_ID_BASE || r == ROUND_ID_BASE + 1));

    // Replay episode 0 of round 1 with the BC policy (round 0), outside the stage's code.
    let (_, (vx, vy, gait)) = first_segment(&round1);
    let resolved = gaitlab::config::load(Path::new(SMOKE_DAGGER), &[]).expect("config");
    let cfg = &resolved.config;
    let desc = go2();
    let bc = entries(dir.path(), "train")
        .into_iter()
        .map(|e| e.join("out"))
        .find(|e| {
            let v: serde_json::Value =
                serde_json::from_slice(&std::fs::read(e.join("train.json")).unwrap()).unwrap();
            v["policy"] == "con" && v["round"] == 0
        })
        .expect("the BC training of con");
    let policy = Policy::load(&bc.join("policy")).expect("BC policy");
    let blocks = cfg.goals["con"].blocks.clone();
    let gaits: Vec<String> = cfg.rollout.gaits.keys().cloned().collect();
    let start = PolicyStart {
        gait: &gait,
        command: [vx, vy, 0.0],
        switches: &[],
    };
    let (controller, actuation) = policy_controller(
        &desc,
        &cfg.expert,
        policy,
        &blocks,
        ActionKind::Pd,
        &dataset_schema(&desc, &gaits, &blocks).expect("schema"),
        &start,
    )
    .expect("policy controller");
    assert!(matches!(actuation, Actuation::Pd { .. }));
    let mut replay = Replay {
        policy: controller,
        expert: build_expert(&desc, &cfg.expert, &gait, [vx, vy, 0.0], 2).expect("expert"),
        limits: desc.torque_limits.clone(),
        every: cfg.rollout.sample_every_ticks as usize,
        tick: 0,
        labels: Vec::new(),
        scratch: vec![0.0; desc.model.n_joints()],
    };
    let mut sim = Simulator::new(
        desc.clone(),
        SimOptions {
            actuation,
            ..sim_options(&cfg.sim)
        },
    )
    .expect("simulator");
    let opts = EpisodeOptions {
        seconds: 0.5,
        control_dt: desc.control_dt,
        limits: TerminationLimits::from_description(&desc),
        ..EpisodeOptions::default()
    };
    run_episode(&mut sim, &mut replay, &opts).expect("episode");
    let recorded = rows_of(
        &ds,
        ROUND_ID_BASE,
        &ds.schema().action_columns(ActionKind::Torque),
    );
    assert!(recorded.len() > 10, "{} rows", recorded.len());
    assert_eq!(recorded.len(), replay.labels.len());
    for (i, (a, b)) in recorded.iter().zip(&replay.labels).enumerate() {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= 1e-9, "row {i}: label {x} vs expert {y}");
        }
    }

    // The round trainings stack collect and the rounds so far.
    let rows = |round: u64| -> u64 {
        let out = round_entry(dir.path(), "train", "train.json", round);
        let v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("train.json")).unwrap()).unwrap();
        v["rows"].as_u64().unwrap()
    };
    let round_rows = |round: u64| -> u64 {
        let out = round_entry(dir.path(), "dagger", "dagger.json", round);
        Dataset::open(&out.join("dataset")).unwrap().n_rows() as u64
    };
    assert_eq!(rows(1), collect.n_rows() as u64 + round_rows(1));
    assert_eq!(rows(2), rows(1) + round_rows(2));

    // The report reads the last round and adds the learning curve.
    let report = std::fs::read_to_string(dir.path().join("smoke_dagger").join("report.md"))
        .expect("report.md");
    assert!(report.contains("## DAgger rounds"), "{report}");
    let curve: Vec<&str> = report
        .lines()
        .skip_while(|l| !l.starts_with("## DAgger rounds"))
        .filter(|l| l.starts_with("| tiny |"))
        .collect();
    assert_eq!(curve.len(), 3, "rounds 0, 1, 2 of Con.: {curve:?}");
    // ... and draws it.
    let figure = dir
        .path()
        .join("smoke_dagger")
        .join("figures")
        .join("dagger_tiny.png");
    let png = std::fs::read(&figure).expect("the learning-curve figure");
    assert!(png.starts_with(b"\x89PNG"), "{}", figure.display());
    assert!(report.contains("figures/dagger_tiny.png"), "{report}");
}

#[test]
fn beta_one_reproduces_the_experts_rollout() {
    let dir = tempfile::tempdir().expect("temp folder");
    let log = common::run_experiment(
        dir.path(),
        SMOKE_DAGGER,
        &["--set", "dagger.beta=[1.0]", "--set", "dagger.rounds=1"],
    );
    assert!(log.contains("0 failed"), "{log}");
    let round1 = round_entry(dir.path(), "dagger", "dagger.json", 1);
    let ds = Dataset::open(&round1.join("dataset")).expect("round dataset");
    let (info, (vx, vy, gait)) = first_segment(&round1);
    assert_eq!(info["episodes_fallen"], 0, "{info}");
    let resolved = gaitlab::config::load(Path::new(SMOKE_DAGGER), &[]).expect("config");
    let cfg = &resolved.config;
    let desc = go2();

    /// The expert alone, recording the state at the sampled ticks.
    struct Alone {
        expert: Box<dyn Expert>,
        every: usize,
        tick: usize,
        states: Vec<Vec<f64>>,
    }
    impl Controller for Alone {
        fn reset(&mut self, state: &RobotState) {
            self.expert.reset(state);
        }
        fn act(&mut self, state: &RobotState, command: &mut [f64]) -> Result<(), String> {
            if self.tick.is_multiple_of(self.every) {
                let mut row = vec![state.q[2]];
                row.extend_from_slice(state.joint_positions());
                row.extend_from_slice(state.joint_velocities());
                self.states.push(row);
            }
            self.tick += 1;
            self.expert.act(state, command)
        }
    }
    let mut alone = Alone {
        expert: build_expert(&desc, &cfg.expert, &gait, [vx, vy, 0.0], 2).expect("expert"),
        every: cfg.rollout.sample_every_ticks as usize,
        tick: 0,
        states: Vec::new(),
    };
    let mut sim = Simulator::new(desc.clone(), sim_options(&cfg.sim)).expect("simulator");
    let opts = EpisodeOptions {
        seconds: 0.5,
        control_dt: desc.control_dt,
        limits: TerminationLimits::from_description(&desc),
        ..EpisodeOptions::default()
    };
    let out = run_episode(&mut sim, &mut alone, &opts).expect("episode");
    assert!(out.termination.is_none());
    let joints = desc.model.joint_names();
    let mut columns = vec!["base_z".to_string()];
    columns.extend(joints.iter().map(|j| format!("q_{j}")));
    columns.extend(joints.iter().map(|j| format!("dq_{j}")));
    let recorded = rows_of(&ds, ROUND_ID_BASE, &columns);
    assert_eq!(recorded.len(), alone.states.len());
    for (i, (a, b)) in recorded.iter().zip(&alone.states).enumerate() {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= 1e-12, "row {i}: round {x} vs expert {y}");
        }
    }
}

#[test]
fn round_zero_is_the_bc_experiments_cache_and_jobs_do_not_change_round_data() {
    let dir = tempfile::tempdir().expect("temp folder");
    let bc = common::run_experiment(dir.path(), "experiments/smoke.toml", &["-j", "1"]);
    assert!(bc.contains("0 failed"), "{bc}");
    let log = common::run_experiment(dir.path(), SMOKE_DAGGER, &["-j", "1"]);
    // Only the 2 rounds, their 2 trainings and 2 evaluations, and the plot run: smoke.toml's
    // collect, 4 trainings and 5 evaluations are cache hits.
    assert!(log.contains("10 cached, 7 ran, 0 failed"), "{log}");

    let other = tempfile::tempdir().expect("temp folder");
    common::run_experiment(other.path(), SMOKE_DAGGER, &["-j", "4"]);
    let bytes = |results: &Path| -> Vec<Vec<u8>> {
        entries(results, "dagger")
            .iter()
            .map(|e| std::fs::read(e.join("out/dataset/samples.parquet")).expect("parquet"))
            .collect()
    };
    assert_eq!(bytes(dir.path()), bytes(other.path()));
}

#[test]
fn dagger_settings_are_checked() {
    let dir = tempfile::tempdir().expect("temp folder");
    let path = dir.path().join("bad.toml");
    let smoke = std::fs::canonicalize("experiments/smoke.toml").unwrap();
    std::fs::write(
        &path,
        format!(
            "extends = [{:?}]\n[experiment]\nname = \"bad\"\n[dagger]\nrounds = 2\nbeta = [1.5]\ngoals = [\"nope\"]\n",
            smoke.display().to_string()
        ),
    )
    .unwrap();
    let Err(err) = gaitlab::config::load(&path, &[]) else {
        panic!("a beta of 1.5 and an unknown goal must be rejected");
    };
    let err = err.to_string();
    assert!(err.contains("dagger.beta.0"), "{err}");
    assert!(err.contains("dagger.goals.0"), "{err}");
}

/// The ablation files resolve to what their headers say, and everything of the BC experiment
/// they extend (collect, trainings, evaluations) is round 0 with the same key: a run after the
/// BC experiment computes only the rounds.
#[test]
fn the_dagger_ablations_reuse_the_bc_experiments_stages() {
    use gaitlab::cli::pipeline::pipeline;
    use gaitlab::engine::Experiment;
    let load = |p: &str| {
        Experiment::load(Path::new(p), &[], &pipeline()).unwrap_or_else(|e| panic!("{p}: {e}"))
    };
    for (ablation, base, goals) in [
        (
            "experiments/ablations/biped_dagger.toml",
            "experiments/biped_in_distribution.toml",
            vec!["con"],
        ),
        (
            "experiments/ablations/quadruped_dagger.toml",
            "experiments/quadruped_ood.toml",
            vec!["con", "vel_gait"],
        ),
    ] {
        let dagger = load(ablation);
        let bc = load(base);
        let keys: std::collections::BTreeMap<&str, &str> = dagger
            .graph
            .nodes()
            .iter()
            .map(|n| (n.id(), n.key.as_str()))
            .collect();
        for n in bc.graph.nodes().iter().filter(|n| n.stage() != "plot") {
            assert_eq!(
                keys.get(n.id()),
                Some(&n.key.as_str()),
                "{ablation}: {} should be the BC experiment's",
                n.id()
            );
        }
        let d = dagger.resolved.config.dagger.as_ref().expect("[dagger]");
        assert_eq!(d.rounds, 3);
        let seeds = &dagger.resolved.config.experiment.seeds;
        let rounds = dagger
            .graph
            .nodes()
            .iter()
            .filter(|n| n.stage() == "dagger")
            .count();
        assert_eq!(rounds, goals.len() * seeds.len() * 3, "{ablation}");
        for g in goals {
            for s in seeds {
                for k in 1..=3 {
                    let id = format!("train/{g}/seed{s}/round{k}");
                    assert!(keys.contains_key(id.as_str()), "{ablation}: {id}");
                }
            }
        }
    }
}

#[test]
fn a_fine_tuning_round_starts_from_the_previous_policy() {
    use gaitlab::policy::PolicyCheckpoint;
    let dir = tempfile::tempdir().expect("temp folder");
    let log = common::run_experiment(
        dir.path(),
        SMOKE_DAGGER,
        &[
            "--set",
            "dagger.init=\"fine_tune\"",
            "--set",
            "dagger.fine_tune_epochs=1",
            "--set",
            "dagger.rounds=1",
        ],
    );
    assert!(log.contains("0 failed"), "{log}");
    let checkpoint = |policy: &str, round: u64| -> (PolicyCheckpoint, usize) {
        let out = entries(dir.path(), "train")
            .into_iter()
            .map(|e| e.join("out"))
            .find(|e| {
                let v: serde_json::Value =
                    serde_json::from_slice(&std::fs::read(e.join("train.json")).unwrap()).unwrap();
                v["policy"] == policy && v["round"] == round
            })
            .unwrap_or_else(|| panic!("train {policy} round {round}"));
        let csv = std::fs::read_to_string(out.join("curve.csv")).expect("curve.csv");
        (
            PolicyCheckpoint::load(&out.join("policy")).expect("checkpoint"),
            csv.lines().count() - 1,
        )
    };
    let (bc, _) = checkpoint("con", 0);
    let (tuned, epochs) = checkpoint("con", 1);
    assert_eq!(epochs, 1, "fine_tune_epochs");
    // Same input meaning (the BC normalisers), moved weights.
    assert_eq!(tuned.input_normaliser, bc.input_normaliser);
    assert_eq!(tuned.target_normaliser, bc.target_normaliser);
    assert_ne!(tuned.weights, bc.weights);
}

#[test]
fn the_bc_baseline_trains_on_as_many_labels_from_collect_alone() {
    let dir = tempfile::tempdir().expect("temp folder");
    let log = common::run_experiment(
        dir.path(),
        SMOKE_DAGGER,
        &["--set", "dagger.bc_baseline=true"],
    );
    assert!(log.contains("0 failed"), "{log}");
    let json = |p: PathBuf| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(&p).expect("json file")).expect("parses")
    };
    let collect = entries(dir.path(), "collect");
    assert_eq!(collect.len(), 1);
    let collect_info = json(collect[0].join("out/collect.json"));
    let collect_rows = collect_info["rows"].as_u64().expect("rows");
    let nominal = collect_info["nominal_rollouts"].as_u64().expect("nominal") as u32;

    let trains: Vec<serde_json::Value> = entries(dir.path(), "train")
        .into_iter()
        .map(|e| json(e.join("out/train.json")))
        .filter(|t| t["policy"] == "con")
        .collect();
    let last = trains
        .iter()
        .find(|t| t["round"] == 2 && t.get("bc_baseline").is_none())
        .expect("round 2's training");
    let baseline = trains
        .iter()
        .find(|t| t["bc_baseline"] == true)
        .expect("the baseline's training");
    let labels = last["rows"].as_u64().expect("rows");
    assert!(labels > collect_rows, "the rounds added labels");
    assert_eq!(baseline["rows"].as_u64(), Some(labels), "as many labels");
    assert_eq!(baseline["round"], 2);

    let more = entries(dir.path(), "collect_more");
    assert_eq!(more.len(), 1, "one extension for one goal and seed");
    let ds = Dataset::open(&more[0].join("out/dataset")).expect("dataset opens");
    assert_eq!(
        ds.n_rows() as u64,
        labels - collect_rows,
        "cut to the label count"
    );
    let ids = ds.rollout_column().expect("rollout ids");
    let stride = gaitlab::stages::collect::ROLLOUT_ID_STRIDE;
    assert!(
        ids.iter()
            .all(|&r| r >= nominal * stride && r < ROUND_ID_BASE),
        "rollouts numbered after collect's {nominal}"
    );

    // The baseline is evaluated on the grid and is one more row of the report's DAgger table.
    let baseline_evals: Vec<PathBuf> = entries(dir.path(), "eval")
        .into_iter()
        .filter(|e| {
            let csv = std::fs::read_to_string(e.join("out/episodes.csv")).expect("episodes");
            let header: Vec<&str> = csv.lines().next().expect("header").split(',').collect();
            let col = header
                .iter()
                .position(|h| *h == "bc_baseline")
                .expect("column");
            csv.lines()
                .skip(1)
                .all(|l| l.split(',').nth(col) == Some("true"))
        })
        .collect();
    assert_eq!(baseline_evals.len(), 1, "{baseline_evals:?}");
    let report =
        std::fs::read_to_string(dir.path().join("smoke_dagger/report.md")).expect("report");
    assert!(report.contains("| BC 2 |"), "{report}");
}
