//! `gc`: removes cache entries that no experiment file under `experiments/` still reaches.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

use crate::config;

use super::error::EngineError;
use super::lock::KeyLock;
use super::pipeline::Pipeline;
use super::store::Store;

/// What gc did (or would do with `--dry-run`).
#[derive(Debug, Clone, Default)]
pub struct GcReport {
    /// Removed (or removable) entries: stage, key.
    pub removed: Vec<(String, String)>,
    /// Entries still reached.
    pub kept: usize,
    /// Entries skipped because a run holds their lock.
    pub busy: usize,
    /// Experiment files that did not resolve (fragments meant for `extends`, or broken files).
    pub skipped: Vec<(PathBuf, String)>,
    /// Stale scratch folders removed.
    pub scratch: usize,
    /// True when nothing was deleted.
    pub dry_run: bool,
}

fn toml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            toml_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "toml") {
            out.push(p);
        }
    }
}

/// Resolves every `*.toml` under `experiments`, and removes each cache entry none of them reaches.
/// Refuses to run when no experiment resolves (that would delete everything).
pub fn gc(
    store: &Store,
    experiments: &Path,
    pipeline: &Pipeline,
    dry_run: bool,
) -> Result<GcReport, EngineError> {
    let mut files = Vec::new();
    toml_files(experiments, &mut files);
    files.sort();
    let mut report = GcReport {
        dry_run,
        ..Default::default()
    };
    let mut reached: BTreeSet<(String, String)> = BTreeSet::new();
    let mut resolved_any = false;
    for f in files {
        let graph = config::load(&f, &[])
            .map_err(EngineError::from)
            .and_then(|r| pipeline.build(&r));
        match graph {
            Ok(g) => {
                resolved_any = true;
                reached.extend(
                    g.nodes()
                        .iter()
                        .map(|n| (n.stage().to_string(), n.key.clone())),
                );
            }
            Err(e) => {
                let first = e.to_string().lines().next().unwrap_or("").to_string();
                report.skipped.push((f, first));
            }
        }
    }
    if !resolved_any {
        return Err(EngineError::Graph(format!(
            "no experiment under `{}` resolved; refusing to remove every cache entry",
            experiments.display()
        )));
    }
    if !dry_run {
        report.scratch = store.sweep_stale_scratch()?;
    }
    for (stage, key, path) in store.entries() {
        if reached.contains(&(stage.clone(), key.clone())) {
            report.kept += 1;
            continue;
        }
        if dry_run {
            report.removed.push((stage, key));
            continue;
        }
        match KeyLock::try_acquire(&store.lock_path(&stage, &key))? {
            Some(_lock) => {
                fs::remove_dir_all(&path)
                    .map_err(EngineError::io("removing cache entry", &path))?;
                report.removed.push((stage, key));
            }
            None => report.busy += 1,
        }
    }
    Ok(report)
}
