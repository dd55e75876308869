//! Bad input that names something the engine resolves later (a gait, a robot folder) or a
//! non-finite number on the command line is refused before anything runs, naming where it
//! came from.

use std::path::PathBuf;

use gaitlab::cli::{execute, pipeline::pipeline};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn cli(args: &[&str]) -> Result<String, String> {
    let mut out = Vec::new();
    let mut full = vec!["gaitlab"];
    full.extend(args);
    execute(full, &pipeline(), &mut out)
        .map(|_| String::from_utf8_lossy(&out).into_owned())
        .map_err(|e| e.to_string())
}

#[test]
fn non_finite_episode_numbers_are_refused_naming_the_flag() {
    for (flag, value) in [("--vx", "nan"), ("--vy", "inf"), ("--yaw-rate", "-inf")] {
        let err = cli(&[
            "episode",
            "--robot",
            "go2",
            flag,
            value,
            "--seconds",
            "0.01",
        ])
        .expect_err("a non-finite command must be refused");
        assert!(
            err.contains(flag) && err.contains("finite"),
            "{flag}: {err}"
        );
    }
    let err = cli(&[
        "episode",
        "--robot",
        "go2",
        "--seconds",
        "0.01",
        "--push",
        "base:0.5:nan,0,0:0.1",
    ])
    .expect_err("a non-finite push must be refused");
    assert!(err.contains("fx") && err.contains("finite"), "{err}");
}

#[test]
fn an_unknown_robot_or_eval_gait_fails_at_plan_naming_the_key() {
    let smoke = root().join("experiments/smoke.toml");
    let smoke = smoke.to_str().unwrap();
    let err = cli(&["plan", smoke, "--set", "robot.name=\"spot\""]).expect_err("no robot spot");
    assert!(
        err.contains("robot.name") && err.contains("robots/spot") && err.contains("--set"),
        "{err}"
    );
    let tmp = tempfile::tempdir().unwrap();
    // In a file, the error quotes the line with a caret under the name and lists the robots.
    let spot = tmp.path().join("spot.toml");
    std::fs::write(
        &spot,
        format!("extends = {smoke:?}\n\n[robot]\nname = \"spot\"\n"),
    )
    .unwrap();
    let err = cli(&["plan", spot.to_str().unwrap()]).expect_err("no robot spot");
    assert!(
        err.contains("spot.toml:4:")
            && err.contains("name = \"spot\"")
            && err.contains("^^^^^^")
            && err.contains("bolt")
            && err.contains("go2"),
        "{err}"
    );
    // A copy of smoke.toml whose grid names a gait the rollouts never collect.
    for f in ["smoke.toml", "quadruped_base.toml"] {
        let text = std::fs::read_to_string(root().join("experiments").join(f)).unwrap();
        std::fs::write(
            tmp.path().join(f),
            text.replace("gaits = [\"trot\"]", "gaits = [\"gallop\"]"),
        )
        .unwrap();
    }
    let bad = tmp.path().join("smoke.toml");
    let err = cli(&["plan", bad.to_str().unwrap()]).expect_err("no gait gallop");
    assert!(
        err.contains("gallop") && err.contains("trot") && err.contains("smoke.toml:"),
        "{err}"
    );
}

#[test]
fn a_gait_or_robot_the_expert_cannot_drive_fails_at_plan_naming_the_line() {
    let tmp = tempfile::tempdir().unwrap();
    let smoke = root().join("experiments/smoke.toml");
    let gallop = tmp.path().join("gallop.toml");
    std::fs::write(
        &gallop,
        format!("extends = {:?}\n\n[rollout.gaits]\ngallop = 1.0\n", smoke),
    )
    .unwrap();
    let err = cli(&["plan", gallop.to_str().unwrap()]).expect_err("the MPC has no gallop");
    assert!(
        err.contains("gallop.toml:4:")
            && err.contains("rollout.gaits.gallop")
            && err.contains("quadruped_mpc")
            && err.contains("trot, jump, stand"),
        "{err}"
    );
    // The quadruped MPC on Bolt: two feet where it plans four.
    let smoke = smoke.to_str().unwrap();
    let err = cli(&["plan", smoke, "--set", "robot.name=\"bolt\""])
        .expect_err("the MPC cannot drive a biped");
    assert!(
        err.contains("expert.kind")
            && err.contains("2 feet")
            && err.contains("quadruped_mpc")
            && err.contains("4 feet"),
        "{err}"
    );
}

#[test]
fn each_expert_kinds_gait_list_is_what_its_expert_builds_and_names_match_the_config() {
    use std::sync::Arc;

    use gaitlab::config::schema::{ExpertKind, ExpertSection};
    use gaitlab::expert::build_expert;
    use gaitlab::robot::RobotDescription;

    // The pre-run check refuses what `ExpertKind::gaits` leaves out: every name it lists must
    // build, a name outside it must not, and `as_str` must be the config's own spelling.
    for (kind, robot) in [
        (ExpertKind::QuadrupedMpc, "go2"),
        (ExpertKind::BipedDcm, "bolt"),
    ] {
        let desc = Arc::new(
            RobotDescription::load(&root().join("robots").join(robot)).expect("shipped robot"),
        );
        assert_eq!(desc.feet.len(), kind.feet(), "{robot}");
        let section = ExpertSection {
            kind,
            ..ExpertSection::default()
        };
        assert_eq!(
            serde_json::to_value(kind).unwrap(),
            serde_json::json!(kind.as_str())
        );
        for gait in kind.gaits() {
            assert!(
                build_expert(&desc, &section, gait, [0.0; 3], 1).is_ok(),
                "{} lists {gait} but cannot build it",
                kind.as_str()
            );
        }
        let err = build_expert(&desc, &section, "gallop", [0.0; 3], 1)
            .err()
            .expect("no expert gallops");
        assert!(err.to_string().contains(&kind.gaits().join(", ")), "{err}");
    }
}
