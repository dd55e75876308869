//! Resolution of experiment files: extends order, --set, provenance, defaults, subsets.

use std::path::{Path, PathBuf};

use gaitlab::config::schema::{ExpertKind, Observation, Sweep};
use gaitlab::config::{load, Origin};
use gaitlab::goal::GoalBlock;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/config")
        .join(name)
}

#[test]
fn child_overrides_parent_and_provenance_names_the_file_and_line() {
    let r = load(&fixture("ablations/wide.toml"), &[]).unwrap();
    assert_eq!(r.config.experiment.name, "fixture_wide");
    assert_eq!(r.config.network.hidden, vec![512, 512, 512]);
    assert_eq!(r.config.rollout.n_rollouts, 10, "inherited from base");
    let hidden = r.provenance.get("network.hidden");
    assert!(
        matches!(&hidden.origin, Origin::File(p) if p.ends_with("ablations/wide.toml")),
        "{hidden:?}"
    );
    assert_eq!(hidden.line, Some(8));
    let n = r.provenance.get("rollout.n_rollouts");
    assert!(
        matches!(&n.origin, Origin::File(p) if p.ends_with("config/base.toml")),
        "{n:?}"
    );
    assert_eq!(n.line, Some(10));
    assert_eq!(r.provenance.get("train.lr").origin, Origin::Default);
    assert_eq!(r.files.len(), 2);
    assert!(
        r.files[0].ends_with("config/base.toml"),
        "parents first: {:?}",
        r.files
    );
    // Paths are shown as written, `..` removed lexically.
    assert!(
        !r.files[0].to_string_lossy().contains(".."),
        "{:?}",
        r.files
    );
}

#[test]
fn diamond_extends_merges_shared_parent_once_in_order() {
    let r = load(&fixture("ablations/diamond.toml"), &[]).unwrap();
    assert_eq!(
        r.config.network.hidden,
        vec![512, 512, 512],
        "wide's value survives: base is not merged again after it"
    );
    assert_eq!(r.config.train.lr, 0.0005);
    assert_eq!(r.config.experiment.name, "fixture_diamond");
    assert_eq!(r.files.len(), 4);
}

#[test]
fn set_overrides_win_and_are_recorded_as_such() {
    let sets = vec![
        "network.hidden=[64, 64]".to_string(),
        "robot.name=bolt".to_string(),
        "train.lr=1e-4".to_string(),
    ];
    let r = load(&fixture("ablations/wide.toml"), &sets).unwrap();
    assert_eq!(r.config.network.hidden, vec![64, 64]);
    assert_eq!(r.config.robot.name, "bolt");
    assert_eq!(r.config.robot.resolved_dir(), "robots/bolt");
    assert_eq!(r.config.train.lr, 1e-4);
    assert_eq!(
        r.provenance.get("network.hidden").origin,
        Origin::Set("network.hidden=[64, 64]".into())
    );
    assert_eq!(
        r.provenance.get("network.hidden").to_string(),
        "--set network.hidden=[64, 64]"
    );
    // A later --set wins over an earlier one.
    let r = load(
        &fixture("base.toml"),
        &["train.epochs=3".into(), "train.epochs=7".into()],
    )
    .unwrap();
    assert_eq!(r.config.train.epochs, 7);
}

#[test]
fn minimal_file_gets_documented_defaults_and_presets_expand() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("min.toml");
    std::fs::write(
        &f,
        "[experiment]\nname = \"min\"\n[goals]\ncon = \"con\"\nmine = { blocks = [\"velocity\", \"phase\", \"contact\"], contact_horizon = 2 }\n",
    )
    .unwrap();
    let r = load(&f, &[]).unwrap();
    let c = &r.config;
    assert_eq!(c.experiment.seeds, vec![0]);
    assert_eq!(c.expert.horizon_knots, 10);
    assert_eq!(c.expert.knot_dt, 0.05);
    assert_eq!(c.expert.mu, 0.6);
    assert_eq!(c.network.hidden, vec![256, 256, 256]);
    assert_eq!(c.train.val_fraction, 0.2);
    assert_eq!(c.rollout.gaits.get("trot"), Some(&1.0));
    assert_eq!(c.plot.formats.len(), 2);
    assert_eq!(
        c.goals["con"].blocks,
        vec![GoalBlock::Contact { horizon: 1 }]
    );
    assert_eq!(
        c.goals["mine"].blocks,
        vec![
            GoalBlock::Velocity,
            GoalBlock::Phase,
            GoalBlock::Contact { horizon: 2 }
        ]
    );
    assert_eq!(c.goals["mine"].contact_horizon(), 2);
}

#[test]
fn eval_sweeps_expand_inclusively_and_subset_mirrors_the_config() {
    let r = load(&fixture("base.toml"), &[]).unwrap();
    let vx = r.config.eval[0].vx.clone().unwrap_or_default().values();
    assert_eq!(vx.len(), 7, "{vx:?}");
    assert!((vx[6] - 0.5).abs() < 1e-9);
    assert_eq!(Sweep::List(vec![1.0, 2.0]).values(), vec![1.0, 2.0]);
    let s = r.subset(&["network", "train.lr", "goals.con", "eval.0.name", "no.such"]);
    assert_eq!(s["network"]["hidden"], serde_json::json!([256, 256, 256]));
    assert_eq!(s["train"]["lr"], serde_json::json!(0.001));
    assert_eq!(s["goals"]["con"]["blocks"], serde_json::json!(["contact"]));
    assert_eq!(s["eval"]["0"]["name"], serde_json::json!("in_dist"));
    assert!(s.get("no").is_none());
    let by_name = r.subset(&["eval.in_dist.vx"]);
    assert_eq!(
        by_name["eval"]["in_dist"]["vx"]["step"],
        serde_json::json!(0.1)
    );
    let step = r.provenance.get("eval.in_dist.vx.step");
    assert_eq!(
        (step.line, step.to_string().contains("base.toml:22")),
        (Some(22), true),
        "{step:?}"
    );
    assert_eq!(r.provenance.get("eval.0.vx.step"), step);
    assert!(s.get("rollout").is_none());
}

#[test]
fn the_biped_experiments_declare_the_four_paper_policies_with_the_next_touchdown_block() {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments");
    use GoalBlock::*;
    // The default observes in the heading frame; the ablation in upstream's world axes.
    for (file, observation, touchdown) in [
        (
            "biped_base.toml",
            Observation::BoltHeading,
            NextTouchdownHeading,
        ),
        (
            "biped_in_distribution.toml",
            Observation::BoltHeading,
            NextTouchdownHeading,
        ),
        (
            "smoke_biped.toml",
            Observation::BoltHeading,
            NextTouchdownHeading,
        ),
        (
            "ablations/biped_upstream_frames.toml",
            Observation::BoltUpstream,
            NextTouchdown,
        ),
    ] {
        let r = load(&base.join(file), &[]).unwrap();
        assert_eq!(r.config.robot.observation, Some(observation), "{file}");
        let g = &r.config.goals;
        let names: Vec<&str> = g.keys().map(String::as_str).collect();
        assert_eq!(names, ["con", "con_gait", "vel_con", "vel_gait"], "{file}");
        if file != "smoke_biped.toml" {
            assert_eq!(g["con"].blocks, vec![touchdown], "{file}");
        }
        assert_eq!(g["con_gait"].blocks, vec![touchdown, Gait], "{file}");
        assert_eq!(g["vel_gait"].blocks, vec![Velocity, Gait, Phase], "{file}");
        assert_eq!(g["vel_con"].blocks, vec![Velocity, touchdown], "{file}");
    }
    // An unknown block name lists the accepted ones, the new one among them.
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("bad.toml");
    std::fs::write(
        &f,
        "[experiment]\nname = \"bad\"\n[goals]\nc = { blocks = [\"next_touchdwn\"] }\n",
    )
    .unwrap();
    let err = load(&f, &[]).unwrap_err().to_string();
    assert!(err.contains("next_touchdown"), "{err}");
}

#[test]
fn expert_kind_all_lists_every_variant_once_under_its_config_name() {
    // The match has no wildcard, so a new variant fails to compile here until it is listed.
    let listed = |k: ExpertKind| match k {
        ExpertKind::QuadrupedMpc | ExpertKind::BipedDcm => ExpertKind::ALL.contains(&k),
    };
    assert!(listed(ExpertKind::QuadrupedMpc) && listed(ExpertKind::BipedDcm));
    let names: Vec<&str> = ExpertKind::ALL.iter().map(|k| k.as_str()).collect();
    assert_eq!(names, ["biped_dcm", "quadruped_mpc"]);
}
