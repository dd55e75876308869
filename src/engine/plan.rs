//! `plan`: for every stage instance, `cached` or `runs` and why, computed from keys alone.

use std::fmt;

use crate::config::Provenance;

use super::error::EngineError;
use super::graph::Graph;
use super::index;
use super::key::KeyPreimage;
use super::store::Store;
use super::tree::{changes, show};

/// Whether an instance would run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Its key is committed.
    Cached,
    /// It would be computed.
    Runs,
}

/// One line of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanEntry {
    /// Instance id.
    pub id: String,
    /// Stage name.
    pub stage: String,
    /// Key it would have.
    pub key: String,
    /// Cached or runs.
    pub status: Status,
    /// Why it runs (empty when cached).
    pub reasons: Vec<String>,
}

/// The plan of one experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Experiment name.
    pub experiment: String,
    /// Entries in topological order.
    pub entries: Vec<PlanEntry>,
}

impl Plan {
    /// The entry of an instance.
    pub fn entry(&self, id: &str) -> Option<&PlanEntry> {
        self.entries.iter().find(|e| e.id == id)
    }
    /// Ids of the instances that would run.
    pub fn runs(&self) -> Vec<&str> {
        self.entries
            .iter()
            .filter(|e| e.status == Status::Runs)
            .map(|e| e.id.as_str())
            .collect()
    }
}

impl fmt::Display for Plan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let runs = self.runs().len();
        writeln!(
            f,
            "plan for `{}`: {} stages, {} cached, {} to run",
            self.experiment,
            self.entries.len(),
            self.entries.len() - runs,
            runs
        )?;
        let width = self.entries.iter().map(|e| e.id.len()).max().unwrap_or(0);
        for e in &self.entries {
            match e.status {
                Status::Cached => writeln!(f, "  cached  {:width$}  {}", e.id, &e.key[..12])?,
                Status::Runs => {
                    let mut reasons = e.reasons.iter();
                    writeln!(
                        f,
                        "  runs    {:width$}  {}",
                        e.id,
                        reasons.next().map(String::as_str).unwrap_or("")
                    )?;
                    for r in reasons {
                        writeln!(f, "          {:width$}  {r}", "")?;
                    }
                }
            }
        }
        Ok(())
    }
}

fn short(v: &Option<serde_json::Value>) -> String {
    let s = show(v);
    if s.chars().count() > 40 {
        format!("{}...", s.chars().take(37).collect::<String>())
    } else {
        s
    }
}

/// The reasons a key changed from `prev` to `cur`, naming config keys with their origin.
/// `upstream_ids` are the current upstream instance ids (same order as `cur.upstream`).
pub fn explain(
    prev: &KeyPreimage,
    cur: &KeyPreimage,
    provenance: &Provenance,
    upstream_ids: &[String],
) -> Vec<String> {
    let mut out = Vec::new();
    if prev.version != cur.version {
        out.push(format!(
            "stage version changed ({} -> {})",
            prev.version, cur.version
        ));
    }
    for c in changes(&prev.params, &cur.params) {
        let verb = match (&c.before, &c.after) {
            (None, _) => "added",
            (_, None) => "removed",
            _ => "changed",
        };
        out.push(format!(
            "{} {verb} ({}): {} -> {}",
            c.path,
            provenance.get(&c.path),
            short(&c.before),
            short(&c.after)
        ));
    }
    map_changes(&prev.code, &cur.code, &mut out, |m, change| match change {
        (Some(_), Some(_)) => format!("code of src/{m} changed"),
        (None, _) => format!("now depends on src/{m}"),
        (_, None) => format!("no longer depends on src/{m}"),
    });
    map_changes(
        &prev.dependencies,
        &cur.dependencies,
        &mut out,
        |c, change| match change {
            (Some(a), Some(b)) => format!("dependency {c} {a} -> {b}"),
            (None, Some(b)) => format!("now links dependency {c} {b}"),
            (Some(a), _) => format!("no longer links dependency {c} {a}"),
            (None, None) => String::new(),
        },
    );
    if prev.toolchain != cur.toolchain {
        let was = if prev.toolchain.is_empty() {
            "(not recorded)"
        } else {
            prev.toolchain.as_str()
        };
        out.push(format!("toolchain {was} -> {}", cur.toolchain));
    }
    if prev.seed != cur.seed {
        out.push(format!("seed changed ({:?} -> {:?})", prev.seed, cur.seed));
    }
    if prev.upstream.len() != cur.upstream.len() {
        out.push(format!(
            "upstream stages changed ({} -> {})",
            prev.upstream.len(),
            cur.upstream.len()
        ));
    } else {
        for (j, (a, b)) in prev.upstream.iter().zip(&cur.upstream).enumerate() {
            if a != b {
                let id = upstream_ids
                    .get(j)
                    .map(String::as_str)
                    .unwrap_or(b.stage.as_str());
                out.push(format!("upstream {id} changed"));
            }
        }
    }
    if out.is_empty() {
        out.push("key changed".into());
    }
    out
}

/// Appends `say(key, (before, after))` for every key whose value differs between two maps.
fn map_changes(
    prev: &std::collections::BTreeMap<String, String>,
    cur: &std::collections::BTreeMap<String, String>,
    out: &mut Vec<String>,
    say: impl Fn(&str, (Option<&String>, Option<&String>)) -> String,
) {
    let keys: std::collections::BTreeSet<&String> = prev.keys().chain(cur.keys()).collect();
    for k in keys {
        let (a, b) = (prev.get(k), cur.get(k));
        if a != b {
            out.push(say(k, (a, b)));
        }
    }
}

/// Plans a run of `graph` for `experiment` against the store; `force` selectors count as runs.
pub fn plan(
    graph: &Graph,
    store: &Store,
    experiment: &str,
    provenance: &Provenance,
    force: &[String],
) -> Result<Plan, EngineError> {
    let mut forced = vec![false; graph.nodes().len()];
    for s in force {
        for i in graph.select(s)? {
            forced[i] = true;
        }
    }
    let mut entries = Vec::new();
    for (i, node) in graph.nodes().iter().enumerate() {
        let committed = store.is_committed(node.stage(), &node.key);
        let (status, reasons) = if forced[i] {
            (Status::Runs, vec!["forced (--force)".to_string()])
        } else if committed {
            (Status::Cached, Vec::new())
        } else {
            let reasons = match index::read(store, experiment, node.id()) {
                None => vec![format!(
                    "not computed yet (no earlier run of `{experiment}` has this stage)"
                )],
                Some(prev) if prev.key == node.key => {
                    vec!["cache entry missing (removed by gc or by hand)".to_string()]
                }
                Some(prev) => {
                    let ids: Vec<String> = node
                        .upstream
                        .iter()
                        .map(|&u| graph.nodes()[u].id().to_string())
                        .collect();
                    explain(&prev.preimage, &node.preimage, provenance, &ids)
                }
            };
            (Status::Runs, reasons)
        };
        entries.push(PlanEntry {
            id: node.id().into(),
            stage: node.stage().into(),
            key: node.key.clone(),
            status,
            reasons,
        });
    }
    Ok(Plan {
        experiment: experiment.to_string(),
        entries,
    })
}
