//! `why <file> <stage>`: the key-preimage difference between what this experiment last cached
//! for a stage and what would run now.

use crate::config::Provenance;

use super::error::EngineError;
use super::graph::Graph;
use super::index;
use super::store::Store;
use super::tree::{changes, show};

/// A text report for every instance the selector names.
pub fn why(
    graph: &Graph,
    store: &Store,
    experiment: &str,
    provenance: &Provenance,
    selector: &str,
) -> Result<String, EngineError> {
    let mut out = String::new();
    for i in graph.select(selector)? {
        let node = &graph.nodes()[i];
        let cached = store.is_committed(node.stage(), &node.key);
        let state = if cached { "cached" } else { "not cached" };
        out.push_str(&format!(
            "{} (stage {}): key {} is {state}\n",
            node.id(),
            node.stage(),
            node.key
        ));
        match index::read(store, experiment, node.id()) {
            None => out.push_str(&format!(
                "  no earlier run of `{experiment}` recorded this stage; nothing to compare\n"
            )),
            Some(prev) if prev.key == node.key => {
                out.push_str("  same key as the last run: nothing changed\n")
            }
            Some(prev) => {
                out.push_str(&format!("  last run had key {}\n", prev.key));
                let (a, b) = match (
                    serde_json::to_value(&prev.preimage),
                    serde_json::to_value(&node.preimage),
                ) {
                    (Ok(a), Ok(b)) => (a, b),
                    _ => continue,
                };
                for c in changes(&a, &b) {
                    let from = match c.path.strip_prefix("params.") {
                        Some(p) => format!("  ({})", provenance.get(p)),
                        None => String::new(),
                    };
                    let label = if let Some(f) = c.path.strip_prefix("code.") {
                        format!("code of src/{f}")
                    } else if let Some(d) = c.path.strip_prefix("dependencies.") {
                        format!("dependency {d}")
                    } else {
                        c.path.clone()
                    };
                    let label = match c.path.strip_prefix("upstream.") {
                        Some(rest) => {
                            let j: Option<usize> =
                                rest.split('.').next().and_then(|s| s.parse().ok());
                            let id = j
                                .and_then(|j| node.upstream.get(j))
                                .map(|&u| graph.nodes()[u].id().to_string());
                            format!("{} [{}]", c.path, id.unwrap_or_default())
                        }
                        None => label,
                    };
                    out.push_str(&format!(
                        "  {label}: {} -> {}{from}\n",
                        show(&c.before),
                        show(&c.after)
                    ));
                }
            }
        }
    }
    Ok(out)
}
