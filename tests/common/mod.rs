//! What the pipeline tests share: running an experiment file and finding committed cache entries.

use std::path::{Path, PathBuf};

use gaitlab::cli::{execute, pipeline::pipeline};

/// `gaitlab --results <results> run <experiment> --no-progress <extra...>`; panics with the log.
pub fn run_experiment(results: &Path, experiment: &str, extra: &[&str]) -> String {
    let mut args = vec![
        "gaitlab".to_string(),
        "--results".into(),
        results.display().to_string(),
        "run".into(),
        experiment.into(),
        "--no-progress".into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let mut out = Vec::new();
    execute(args, &pipeline(), &mut out).unwrap_or_else(|e| {
        panic!(
            "{experiment} failed: {e}\n{}",
            String::from_utf8_lossy(&out)
        )
    });
    String::from_utf8_lossy(&out).into_owned()
}

/// Committed entries (those with a manifest) of `stage` in the cache, sorted.
pub fn entries(results: &Path, stage: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(results.join("cache").join(stage))
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.join("manifest.json").exists())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}
