//! Whether an experiment view still shows what today's code and config compute.
//!
//! A view (`results/<name>/`) is copied from the cache when its experiment runs and stays as it
//! is until that experiment runs again, so after a code or config change it shows results that
//! today's keys would not reuse. Each run records, beside the view, the experiment file, its
//! `--set`s and every stage's key (`view.json`); the index re-plans the experiment from that
//! record and says per view whether it is current, incomplete or stale.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::engine::{EngineError, Experiment, Pipeline, Store};

/// Name of the record inside a view folder.
pub const RECORD_FILE: &str = "view.json";

/// What a view was made from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewRecord {
    /// The experiment file, as given on the command line.
    pub file: PathBuf,
    /// The `--set` overrides (a sweep variant's assignments included), in order.
    pub sets: Vec<String>,
    /// Stage instance id → key, for every stage of the experiment's graph.
    pub stages: BTreeMap<String, String>,
    /// The stages whose outputs the view holds: those committed when it was refreshed.
    pub shown: BTreeSet<String>,
}

impl ViewRecord {
    /// The record of `exp` as loaded from `file` with `sets`, its view refreshed from `store`.
    pub fn of(exp: &Experiment, file: &Path, sets: &[String], store: &Store) -> Self {
        let nodes = exp.graph.nodes();
        Self {
            file: file.to_path_buf(),
            sets: sets.to_vec(),
            stages: nodes
                .iter()
                .map(|n| (n.id().to_string(), n.key.clone()))
                .collect(),
            shown: nodes
                .iter()
                .filter(|n| store.is_committed(n.stage(), &n.key))
                .map(|n| n.id().to_string())
                .collect(),
        }
    }

    /// Writes the record into `view_dir` (which the run has just refreshed).
    pub fn write(&self, view_dir: &Path) -> Result<(), EngineError> {
        let path = view_dir.join(RECORD_FILE);
        let text = serde_json::to_string_pretty(self).map_err(|e| EngineError::Encode {
            path: path.clone(),
            message: e.to_string(),
        })?;
        fs::write(&path, text).map_err(EngineError::io("writing the view record", &path))
    }

    /// Records the view of `exp` in `store` (`results/<name>/`), if the run refreshed one, and
    /// returns the view's path.
    pub fn record_view(
        exp: &Experiment,
        file: &Path,
        sets: &[String],
        store: &Store,
    ) -> Result<PathBuf, EngineError> {
        let view = store.root().join(exp.name());
        if view.is_dir() {
            Self::of(exp, file, sets, store).write(&view)?;
        }
        Ok(view)
    }

    fn read(view_dir: &Path) -> Result<Option<Self>, String> {
        let path = view_dir.join(RECORD_FILE);
        let Ok(text) = fs::read_to_string(&path) else {
            return Ok(None);
        };
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// How a view relates to what today's code and config compute.
#[derive(Debug, Clone, PartialEq)]
pub enum Freshness {
    /// Every stage has the key the view was made with, the view shows it, and it is still
    /// cached.
    Current,
    /// The keys are today's, but the view lacks these stages (not cached when it was made:
    /// failed or not run) or their cache entries are gone since.
    Incomplete {
        /// Stage ids the view lacks or the cache lost.
        missing: Vec<String>,
        /// Stages in the graph.
        total: usize,
    },
    /// These stages have other keys today (or were added or removed): the view shows older
    /// results.
    Stale {
        /// Stage ids whose key changed, appeared or disappeared.
        changed: Vec<String>,
        /// Stages in today's graph.
        total: usize,
        /// The experiment file to rerun.
        file: PathBuf,
    },
    /// No verdict, with the reason (no record, the file no longer loads, ...).
    Unchecked(String),
}

/// The freshness of the view in `view_dir`, re-planned through `pipeline` against `store`.
pub fn freshness(view_dir: &Path, store: &Store, pipeline: &Pipeline) -> Freshness {
    let record = match ViewRecord::read(view_dir) {
        Ok(Some(r)) => r,
        Ok(None) => {
            return Freshness::Unchecked(format!(
                "no {RECORD_FILE} (made before views recorded their keys)"
            ))
        }
        Err(e) => return Freshness::Unchecked(e),
    };
    let exp = match Experiment::load(&record.file, &record.sets, pipeline) {
        Ok(e) => e,
        Err(e) => {
            return Freshness::Unchecked(format!(
                "{} does not load today: {}",
                record.file.display(),
                e.to_string().lines().next().unwrap_or_default()
            ))
        }
    };
    compare(&record, &exp, store)
}

fn compare(record: &ViewRecord, exp: &Experiment, store: &Store) -> Freshness {
    let nodes = exp.graph.nodes();
    let mut changed: Vec<String> = nodes
        .iter()
        .filter(|n| record.stages.get(n.id()) != Some(&n.key))
        .map(|n| n.id().to_string())
        .collect();
    changed.extend(
        record
            .stages
            .keys()
            .filter(|id| exp.graph.get(id).is_none())
            .cloned(),
    );
    if !changed.is_empty() {
        return Freshness::Stale {
            changed,
            total: nodes.len(),
            file: record.file.clone(),
        };
    }
    let missing: Vec<String> = nodes
        .iter()
        .filter(|n| !record.shown.contains(n.id()) || !store.is_committed(n.stage(), &n.key))
        .map(|n| n.id().to_string())
        .collect();
    if missing.is_empty() {
        Freshness::Current
    } else {
        Freshness::Incomplete {
            missing,
            total: nodes.len(),
        }
    }
}

impl Freshness {
    /// One Markdown line for the index.
    pub fn line(&self) -> String {
        match self {
            Self::Current => {
                "Current: every stage has today's key and is in the view and the cache.".to_string()
            }
            Self::Incomplete { missing, total } => format!(
                "**Incomplete**: {} of {total} stages are not in this view or no longer cached ({}).",
                missing.len(),
                first_few(missing)
            ),
            Self::Stale {
                changed,
                total,
                file,
            } => format!(
                "**Stale**: {} of {total} stages have other keys under today's code and config \
                 ({}); `gaitlab run {}` recomputes them.",
                changed.len(),
                first_few(changed),
                file.display()
            ),
            Self::Unchecked(why) => format!("Not checked: {why}."),
        }
    }
}

fn first_few(ids: &[String]) -> String {
    const SHOWN: usize = 3;
    let mut s = ids
        .iter()
        .take(SHOWN)
        .map(|id| format!("`{id}`"))
        .collect::<Vec<_>>()
        .join(", ");
    if ids.len() > SHOWN {
        s.push_str(&format!(" and {} more", ids.len() - SHOWN));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_list_is_cut_after_three() {
        let ids: Vec<String> = (0..5).map(|i| format!("s{i}")).collect();
        assert_eq!(first_few(&ids), "`s0`, `s1`, `s2` and 2 more");
        assert_eq!(first_few(&ids[..1]), "`s0`");
    }

    #[test]
    fn a_view_without_a_record_is_not_checked() {
        let dir = tempfile::tempdir().expect("temp folder");
        let f = freshness(
            dir.path(),
            &Store::new(dir.path()),
            &crate::cli::pipeline::pipeline(),
        );
        assert!(matches!(f, Freshness::Unchecked(_)), "{f:?}");
        assert!(
            f.line().starts_with("Not checked: no view.json"),
            "{}",
            f.line()
        );
    }
}
