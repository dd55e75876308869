//! The human-facing view `results/<experiment>/`: copies of the files stages publish (figures,
//! tables, report.md), regenerated from the cache after every run. Never read by the engine.

use std::fs;
use std::path::{Component, Path, PathBuf};

use super::error::EngineError;
use super::graph::Graph;
use super::lock::KeyLock;
use super::store::Store;

/// Rebuilds `results/<experiment>/` from the committed entries of the graph and returns its path.
pub fn refresh(graph: &Graph, store: &Store, experiment: &str) -> Result<PathBuf, EngineError> {
    let dir = store.root().join(experiment);
    let lock_path = store
        .cache_dir()
        .join(".locks")
        .join(format!("view-{experiment}"));
    let _lock = KeyLock::acquire(&lock_path)?;
    // Leftovers of killed refreshes; safe to remove while holding the view lock.
    let stale = [
        format!(".view~{experiment}~"),
        format!(".view-old~{experiment}~"),
    ];
    if let Ok(entries) = fs::read_dir(store.root()) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if stale.iter().any(|p| name.starts_with(p.as_str())) {
                fs::remove_dir_all(e.path())
                    .map_err(EngineError::io("removing stale view", e.path()))?;
            }
        }
    }
    let tmp = store
        .root()
        .join(format!(".view~{experiment}~{}", std::process::id()));
    fs::create_dir_all(&tmp).map_err(EngineError::io("creating view", &tmp))?;
    for node in graph.nodes() {
        let Some(m) = store.manifest(node.stage(), &node.key) else {
            continue;
        };
        for v in &m.summary.view {
            if !is_relative_inside(&v.name) {
                continue;
            }
            let from = store.out_dir(node.stage(), &node.key).join(&v.output);
            let to = tmp.join(&v.name);
            if let Some(parent) = to.parent() {
                fs::create_dir_all(parent)
                    .map_err(EngineError::io("creating view folder", parent))?;
            }
            fs::copy(&from, &to).map_err(EngineError::io("copying into the view", &from))?;
        }
    }
    if dir.exists() {
        let trash = store
            .root()
            .join(format!(".view-old~{experiment}~{}", std::process::id()));
        fs::rename(&dir, &trash).map_err(EngineError::io("replacing view", &dir))?;
        fs::rename(&tmp, &dir).map_err(EngineError::io("replacing view", &dir))?;
        fs::remove_dir_all(&trash).map_err(EngineError::io("removing old view", &trash))?;
    } else {
        fs::rename(&tmp, &dir).map_err(EngineError::io("creating view", &dir))?;
    }
    Ok(dir)
}

/// A published name must stay inside the view folder.
fn is_relative_inside(name: &str) -> bool {
    let p = Path::new(name);
    !name.is_empty() && p.components().all(|c| matches!(c, Component::Normal(_)))
}
