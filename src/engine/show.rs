//! `show <file>...`: per stage kind, a table of finished runs' summary metrics with only the
//! parameters that vary between the rows.

use std::collections::{BTreeMap, BTreeSet};

use super::graph::Graph;
use super::store::Store;
use super::tree::{flatten, show as show_value};

/// One experiment to show: its name and graph.
pub struct Shown<'a> {
    /// Experiment name.
    pub experiment: &'a str,
    /// Its graph.
    pub graph: &'a Graph,
}

struct Row {
    label: String,
    params: BTreeMap<String, serde_json::Value>,
    metrics: BTreeMap<String, f64>,
}

/// Renders the tables (one per stage kind that has finished runs with metrics).
pub fn show(experiments: &[Shown<'_>], store: &Store) -> String {
    let mut by_stage: BTreeMap<String, Vec<Row>> = BTreeMap::new();
    let mut seen = BTreeSet::new();
    for e in experiments {
        for node in e.graph.nodes() {
            let Some(m) = store.manifest(node.stage(), &node.key) else {
                continue;
            };
            if m.summary.metrics.is_empty()
                || !seen.insert((e.experiment.to_string(), node.id().to_string()))
            {
                continue;
            }
            let mut params = flatten(&node.preimage.params);
            if let Some(seed) = node.preimage.seed {
                params.insert("seed".into(), serde_json::Value::from(seed));
            }
            by_stage
                .entry(node.stage().to_string())
                .or_default()
                .push(Row {
                    label: format!("{}:{}", e.experiment, node.id()),
                    params,
                    metrics: m.summary.metrics.clone(),
                });
        }
    }
    if by_stage.is_empty() {
        return "no finished runs with metrics\n".into();
    }
    let mut out = String::new();
    for (stage, rows) in by_stage {
        let all: BTreeSet<&String> = rows.iter().flat_map(|r| r.params.keys()).collect();
        let varying: Vec<String> = all
            .into_iter()
            .filter(|k| {
                let first = rows[0].params.get(*k);
                rows.iter().any(|r| r.params.get(*k) != first)
            })
            .cloned()
            .collect();
        let metrics: BTreeSet<&String> = rows.iter().flat_map(|r| r.metrics.keys()).collect();
        let mut header = vec!["run".to_string()];
        header.extend(varying.iter().cloned());
        header.extend(metrics.iter().map(|m| m.to_string()));
        let mut table = vec![header];
        for r in &rows {
            let mut line = vec![r.label.clone()];
            line.extend(
                varying
                    .iter()
                    .map(|k| show_value(&r.params.get(k).cloned())),
            );
            line.extend(metrics.iter().map(|m| {
                r.metrics
                    .get(*m)
                    .map(|v| number(*v))
                    .unwrap_or_else(|| "-".into())
            }));
            table.push(line);
        }
        let widths: Vec<usize> = (0..table[0].len())
            .map(|c| {
                table
                    .iter()
                    .map(|l| l[c].chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        out.push_str(&format!("{stage} ({} runs)\n", rows.len()));
        for (i, line) in table.iter().enumerate() {
            let cells: Vec<String> = line
                .iter()
                .zip(&widths)
                .map(|(c, w)| format!("{c:w$}"))
                .collect();
            out.push_str(&format!("  {}\n", cells.join("  ").trim_end()));
            if i == 0 {
                let rule: Vec<String> = widths.iter().map(|w| "-".repeat(*w)).collect();
                out.push_str(&format!("  {}\n", rule.join("  ")));
            }
        }
        out.push('\n');
    }
    out
}

/// Integers without decimals, other values with 4 decimals.
fn number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{v:.0}")
    } else {
        format!("{v:.4}")
    }
}
