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
