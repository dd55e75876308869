//! `gaitlab stage-run`: exactly one stage instance through the cache's commit protocol, a hit
//! when already committed, refused when its upstream is missing or its key is not the one the
//! submitter computed.

use gaitlab::cli::{execute, pipeline::pipeline, CliError};

const SMOKE: &str = "experiments/smoke.toml";

fn stage_run(results: &std::path::Path, extra: &[&str]) -> (Result<(), CliError>, String) {
    let mut args = vec![
        "gaitlab".to_string(),
        "--results".into(),
        results.display().to_string(),
        "stage-run".into(),
        SMOKE.into(),
        "--no-progress".into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let mut out = Vec::new();
    let r = execute(args, &pipeline(), &mut out);
    (r, String::from_utf8_lossy(&out).into_owned())
}

#[test]
fn stage_run_commits_one_instance_then_exits_as_a_hit() {
    let dir = tempfile::tempdir().expect("temp folder");
    let (r, _) = stage_run(dir.path(), &["--stage", "train/con/seed0"]);
    let e = r.expect_err("collect is not committed yet").to_string();
    assert!(
        e.contains("needs `collect`") && e.contains("not committed"),
        "{e}"
    );

    let (r, out) = stage_run(dir.path(), &["--stage", "collect"]);
    assert!(r.is_ok(), "{out}");
    assert!(out.starts_with("ran    collect ("), "{out}");
    let entries: Vec<_> = std::fs::read_dir(dir.path().join("cache/collect"))
        .expect("collect folder")
        .flatten()
        .filter(|e| e.path().join("manifest.json").is_file())
        .collect();
    assert_eq!(entries.len(), 1, "exactly one committed entry");
    assert!(
        !dir.path().join("smoke").exists(),
        "stage-run leaves the view to the submitter"
    );

    let (r, out) = stage_run(dir.path(), &["--stage", "collect"]);
    assert!(r.is_ok(), "{out}");
    assert!(out.starts_with("cached collect"), "{out}");

    let (r, out) = stage_run(dir.path(), &["--stage", "train/con/seed0"]);
    assert!(
        r.is_ok() && out.starts_with("ran    train/con/seed0"),
        "{out}"
    );
}

#[test]
fn stage_run_refuses_a_key_other_than_the_submitted_one_and_an_unknown_instance() {
    let dir = tempfile::tempdir().expect("temp folder");
    let (r, _) = stage_run(dir.path(), &["--stage", "collect", "--key", "0123abcd"]);
    let e = r.expect_err("the key differs").to_string();
    assert!(
        e.contains("submitted for key 0123abcd") && e.contains("submit again"),
        "{e}"
    );
    assert!(!dir.path().join("cache/collect").exists(), "nothing ran");
    let (r, _) = stage_run(dir.path(), &["--stage", "train/nope/seed0"]);
    let e = r.expect_err("no such instance").to_string();
    assert!(
        e.contains("train/nope/seed0") && e.contains("train/con/seed0"),
        "{e}"
    );
}
