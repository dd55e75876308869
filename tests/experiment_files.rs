//! Every experiment file the repository ships resolves into a stage graph: a README command
//! that names one must not fail on a config error after a config or schema change.

mod common;

use std::path::PathBuf;

use gaitlab::cli::pipeline::pipeline;
use gaitlab::engine::Experiment;

#[test]
fn every_shipped_experiment_resolves_into_a_graph() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("experiments");
    let files: Vec<PathBuf> = common::files(&root)
        .into_keys()
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| root.join(p))
        .collect();
    // The paper's four files, the smoke tests and the DAgger ablations at least.
    assert!(files.len() >= 10, "found only {files:?}");
    for f in &files {
        let exp = Experiment::load(f, &[], &pipeline())
            .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let stages: Vec<&str> = exp.graph.nodes().iter().map(|n| n.stage()).collect();
        assert!(stages.contains(&"collect"), "{}: {stages:?}", f.display());
        // A base file without `[[eval]]` grids (biped_base.toml) ends at its trainings.
        if stages.contains(&"eval") {
            assert!(stages.contains(&"plot"), "{}: {stages:?}", f.display());
        }
    }
}
