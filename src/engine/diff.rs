//! `diff A B`: resolved-configuration differences with the file:line of each side, and the
//! stage instances whose keys differ.

use std::fmt;

use crate::config::{Location, Resolved};

use super::graph::Graph;
use super::tree::{changes, show};

/// One differing configuration value.
#[derive(Debug, Clone, PartialEq)]
pub struct ValueDiff {
    /// Dotted key path.
    pub path: String,
    /// Value in A (`None`: absent).
    pub a: Option<serde_json::Value>,
    /// Where A's value came from.
    pub a_from: Location,
    /// Value in B.
    pub b: Option<serde_json::Value>,
    /// Where B's value came from.
    pub b_from: Location,
}

/// One instance whose key differs (or that exists on one side only).
#[derive(Debug, Clone, PartialEq)]
pub struct KeyDiff {
    /// Instance id.
    pub id: String,
    /// Key in A.
    pub a: Option<String>,
    /// Key in B.
    pub b: Option<String>,
}

/// The whole comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct DiffReport {
    /// A's file.
    pub a: String,
    /// B's file.
    pub b: String,
    /// Differing values.
    pub values: Vec<ValueDiff>,
    /// Differing keys.
    pub stages: Vec<KeyDiff>,
    /// Instances with equal keys.
    pub unchanged: usize,
}

/// Compares two resolved experiments and their graphs.
pub fn diff(a: &Resolved, ga: &Graph, b: &Resolved, gb: &Graph) -> DiffReport {
    let values = changes(&a.value, &b.value)
        .into_iter()
        .map(|c| ValueDiff {
            a_from: a.provenance.get(&c.path),
            b_from: b.provenance.get(&c.path),
            path: c.path,
            a: c.before,
            b: c.after,
        })
        .collect();
    let mut stages = Vec::new();
    let mut unchanged = 0;
    for n in ga.nodes() {
        match gb.get(n.id()) {
            Some(m) if m.key == n.key => unchanged += 1,
            other => stages.push(KeyDiff {
                id: n.id().into(),
                a: Some(n.key.clone()),
                b: other.map(|m| m.key.clone()),
            }),
        }
    }
    for m in gb.nodes() {
        if ga.get(m.id()).is_none() {
            stages.push(KeyDiff {
                id: m.id().into(),
                a: None,
                b: Some(m.key.clone()),
            });
        }
    }
    DiffReport {
        a: a.path.display().to_string(),
        b: b.path.display().to_string(),
        values,
        stages,
        unchanged,
    }
}

impl fmt::Display for DiffReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "--- {}\n+++ {}", self.a, self.b)?;
        if self.values.is_empty() {
            writeln!(f, "resolved configurations are identical")?;
        } else {
            writeln!(f, "configuration ({} differences):", self.values.len())?;
            for v in &self.values {
                writeln!(f, "  {}", v.path)?;
                writeln!(f, "    - {}  ({})", show(&v.a), v.a_from)?;
                writeln!(f, "    + {}  ({})", show(&v.b), v.b_from)?;
            }
        }
        if self.stages.is_empty() {
            writeln!(
                f,
                "no stage keys differ ({} stages identical)",
                self.unchanged
            )?;
        } else {
            writeln!(
                f,
                "stages whose keys differ ({}; {} identical):",
                self.stages.len(),
                self.unchanged
            )?;
            let w = self.stages.iter().map(|s| s.id.len()).max().unwrap_or(0);
            for s in &self.stages {
                let k = |k: &Option<String>| {
                    k.as_ref()
                        .map(|k| k[..12].to_string())
                        .unwrap_or_else(|| "(absent)".into())
                };
                writeln!(f, "  {:w$}  {} -> {}", s.id, k(&s.a), k(&s.b))?;
            }
        }
        Ok(())
    }
}
