//! After a run, `results/index.md` links every experiment view's report, its claim verdicts and
//! its figures, and every link resolves inside the results folder.

mod common;

use std::path::Path;

#[test]
fn a_run_writes_an_index_whose_links_all_resolve() {
    let dir = tempfile::tempdir().expect("temp folder");
    let log = common::run_experiment(dir.path(), "experiments/smoke.toml", &[]);
    let index_path = dir.path().join("index.md");
    assert!(
        log.contains(&format!("index: {}", index_path.display())),
        "{log}"
    );
    let index = std::fs::read_to_string(&index_path).expect("index.md");
    assert!(index.contains("## [smoke](smoke/report.md)"), "{index}");
    // smoke's grid has no out-of-distribution cells, so no claim verdicts (the unit tests in
    // src/cli/results_index.rs read them from a report that has them).
    assert!(index.contains("Go2 trot/jump behaviour cloning"), "{index}");
    let links: Vec<&str> = index
        .split("](")
        .skip(1)
        .filter_map(|rest| rest.split_once(')').map(|(link, _)| link))
        .collect();
    assert!(
        links.iter().any(|l| l.ends_with(".png")),
        "figures are linked: {index}"
    );
    for link in links {
        assert!(
            dir.path().join(Path::new(link)).is_file(),
            "{link} does not resolve:\n{index}"
        );
    }
    // The cache is not an experiment.
    assert!(!index.contains("[cache]"), "{index}");
}

/// The index says per view whether today's code and config compute it: a view whose experiment
/// file changed since it was made is stale (naming the stages that changed), one that lacks a
/// stage or whose cache entries went missing is incomplete, and a view just made is current.
#[test]
fn the_index_flags_stale_and_incomplete_views() {
    let dir = tempfile::tempdir().expect("temp folder");
    let results = dir.path().join("results");
    let smoke = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/smoke.toml");
    let copy = dir.path().join("copy.toml");
    let write_copy = |extra: &str| {
        let text = format!(
            "extends = [{:?}]\n[experiment]\nname = \"smoke_copy\"\n{extra}",
            smoke.display().to_string()
        );
        std::fs::write(&copy, text).expect("experiment copy");
    };
    write_copy("");
    common::run_experiment(&results, "experiments/smoke.toml", &[]);
    common::run_experiment(&results, &copy.display().to_string(), &[]);
    let index = std::fs::read_to_string(results.join("index.md")).expect("index.md");
    assert_eq!(index.matches("Current: every stage").count(), 2, "{index}");

    // Another training budget in the copy's file: its view now shows older results.
    write_copy("[train]\nepochs = 2\n");
    // A cache entry of smoke's goes missing (as after `gaitlab gc` of another experiment).
    let record: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(results.join("smoke/view.json")).expect("smoke's view.json"),
    )
    .expect("view.json is JSON");
    let key = record["stages"]["eval/tiny/expert"]
        .as_str()
        .expect("the record has every stage's key");
    std::fs::remove_dir_all(results.join("cache/eval").join(key)).expect("remove the entry");
    // And its view is made to lack a stage that is cached (as a view refreshed before that
    // stage was computed, by a run of another experiment that shares it).
    let mut record = record;
    let shown = record["shown"]
        .as_array_mut()
        .expect("the record lists the stages the view shows");
    shown.retain(|id| id != "train/vel_gait/seed0");
    std::fs::write(results.join("smoke/view.json"), record.to_string()).expect("view.json");
    // Any run rewrites the index: here a cached collect of a third experiment without a report.
    let third = dir.path().join("third.toml");
    std::fs::write(
        &third,
        format!(
            "extends = [{:?}]\n[experiment]\nname = \"third\"\n",
            smoke.display().to_string()
        ),
    )
    .expect("third experiment");
    common::run_experiment(
        &results,
        &third.display().to_string(),
        &["--only", "collect"],
    );
    let index = std::fs::read_to_string(results.join("index.md")).expect("index.md");
    let section = |name: &str| {
        let start = index
            .find(&format!("## [{name}]"))
            .unwrap_or_else(|| panic!("{name} is listed: {index}"));
        let rest = &index[start + 3..];
        rest[..rest.find("\n## ").unwrap_or(rest.len())].to_string()
    };
    let copy_section = section("smoke_copy");
    assert!(
        copy_section.contains("**Stale**") && copy_section.contains("`train/con/seed0`"),
        "{copy_section}"
    );
    assert!(
        copy_section.contains(&format!("`gaitlab run {}`", copy.display())),
        "{copy_section}"
    );
    let smoke_section = section("smoke");
    assert!(
        smoke_section.contains("**Incomplete**: 2 of")
            && smoke_section.contains("`eval/tiny/expert`")
            && smoke_section.contains("`train/vel_gait/seed0`"),
        "{smoke_section}"
    );
}
