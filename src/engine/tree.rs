//! Flattening JSON trees into dotted leaf paths, and leaf-by-leaf differences; shared by plan,
//! diff, why and show.

use std::collections::BTreeMap;

/// Every leaf of `v` by dotted path (arrays of scalars are leaves; arrays holding tables are
/// numbered, `eval.0.vx`).
pub fn flatten(v: &serde_json::Value) -> BTreeMap<String, serde_json::Value> {
    fn go(
        v: &serde_json::Value,
        path: &mut Vec<String>,
        out: &mut BTreeMap<String, serde_json::Value>,
    ) {
        match v {
            serde_json::Value::Object(m) if !m.is_empty() => {
                for (k, c) in m {
                    path.push(k.clone());
                    go(c, path, out);
                    path.pop();
                }
            }
            serde_json::Value::Array(a) if a.iter().any(|x| x.is_object()) => {
                for (i, c) in a.iter().enumerate() {
                    path.push(i.to_string());
                    go(c, path, out);
                    path.pop();
                }
            }
            leaf => {
                out.insert(path.join("."), leaf.clone());
            }
        }
    }
    let mut out = BTreeMap::new();
    go(v, &mut Vec::new(), &mut out);
    out
}

/// One leaf that differs between two trees.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// Dotted path.
    pub path: String,
    /// Value before (`None`: absent).
    pub before: Option<serde_json::Value>,
    /// Value after (`None`: absent).
    pub after: Option<serde_json::Value>,
}

/// The leaves that differ, in path order.
pub fn changes(before: &serde_json::Value, after: &serde_json::Value) -> Vec<Change> {
    let a = flatten(before);
    let b = flatten(after);
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .filter(|k| a.get(*k) != b.get(*k))
        .map(|k| Change {
            path: k.clone(),
            before: a.get(k).cloned(),
            after: b.get(k).cloned(),
        })
        .collect()
}

/// Compact display of an optional value (`-` when absent).
pub fn show(v: &Option<serde_json::Value>) -> String {
    match v {
        None => "-".into(),
        Some(serde_json::Value::String(s)) => s.clone(),
        Some(v) => v.to_string(),
    }
}
