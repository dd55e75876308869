//! Content-addressed keys: blake3 over a canonical serialisation of the key preimage.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// Everything a stage instance's output depends on. Stored in the manifest and the index so
/// `plan` and `why` can say what changed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KeyPreimage {
    /// Stage name.
    pub stage: String,
    /// Stage version.
    pub version: u32,
    /// The params subset, canonicalised (object keys sorted).
    pub params: serde_json::Value,
    /// Source file (relative to `src/`) -> fingerprint, for every file the stage's code reaches.
    pub code: BTreeMap<String, String>,
    /// Crate -> Cargo.lock version, for every crate that code links (transitively).
    #[serde(default)]
    pub dependencies: BTreeMap<String, String>,
    /// The compiler that built the code.
    #[serde(default)]
    pub toolchain: String,
    /// Upstream stage names and keys, in the instance's upstream order.
    pub upstream: Vec<UpstreamKey>,
    /// Seed.
    pub seed: Option<u64>,
}

/// One upstream dependency in a preimage.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct UpstreamKey {
    /// Upstream stage name.
    pub stage: String,
    /// Upstream key.
    pub key: String,
}

impl KeyPreimage {
    /// The key: the first 128 bits of blake3 over the canonical JSON, as 32 hex digits.
    pub fn key(&self) -> String {
        let v = serde_json::to_value(self).unwrap_or(serde_json::Value::Null);
        let mut text = String::new();
        write_canonical(&v, &mut text);
        blake3::hash(text.as_bytes()).to_hex()[..32].to_string()
    }

    /// The key random draws are seeded from: stage, version, params and seed, without the
    /// code, dependency, toolchain and upstream parts of the key. A change that rekeys a stage
    /// but keeps its behaviour (a refactor, a dependency bump that changes nothing) then redraws
    /// nothing, so its rerun reproduces the cached numbers exactly and a difference is a real one.
    pub fn draw_key(&self) -> String {
        let v = serde_json::json!({
            "stage": self.stage,
            "version": self.version,
            "params": self.params,
            "seed": self.seed,
        });
        let mut text = String::new();
        write_canonical(&v, &mut text);
        blake3::hash(text.as_bytes()).to_hex()[..32].to_string()
    }
}

/// blake3 (hex) of a file's bytes. Stages whose outputs depend on files outside the configuration
/// (a robot's URDF and robot.toml, say) put these digests into their params, so editing the file
/// changes the key.
pub fn file_digest(path: &std::path::Path) -> std::io::Result<String> {
    Ok(blake3::hash(&std::fs::read(path)?).to_hex().to_string())
}

/// Returns `v` with every object's keys in sorted order.
pub fn canonicalize(v: &serde_json::Value) -> serde_json::Value {
    let mut text = String::new();
    write_canonical(v, &mut text);
    serde_json::from_str(&text).unwrap_or(serde_json::Value::Null)
}

/// Compact JSON with object keys sorted, independent of serde_json's map ordering features.
pub fn write_canonical(v: &serde_json::Value, out: &mut String) {
    use serde_json::Value::*;
    match v {
        Object(m) => {
            let mut keys: Vec<&std::string::String> = m.keys().collect();
            keys.sort();
            out.push('{');
            for (i, k) in keys.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&serde_json::Value::String((*k).clone()).to_string());
                out.push(':');
                write_canonical(&m[*k], out);
            }
            out.push('}');
        }
        Array(a) => {
            out.push('[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_canonical(x, out);
            }
            out.push(']');
        }
        other => out.push_str(&other.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn pre(params: serde_json::Value) -> KeyPreimage {
        KeyPreimage {
            stage: "train".into(),
            version: 1,
            params,
            code: BTreeMap::new(),
            dependencies: BTreeMap::new(),
            toolchain: String::new(),
            upstream: vec![],
            seed: Some(0),
        }
    }

    #[test]
    fn key_ignores_key_order_but_not_values() {
        let a = pre(json!({"a": 1, "b": {"c": [1, 2], "d": "x"}}));
        let b = pre(json!({"b": {"d": "x", "c": [1, 2]}, "a": 1}));
        let c = pre(json!({"b": {"d": "x", "c": [2, 1]}, "a": 1}));
        assert_eq!(a.key(), b.key());
        assert_ne!(a.key(), c.key());
        let mut d = a.clone();
        d.seed = Some(1);
        assert_ne!(a.key(), d.key());
        assert_eq!(a.key().len(), 32);
    }

    #[test]
    fn draw_key_ignores_code_and_upstream_but_not_params_or_seed() {
        let a = pre(json!({"a": 1}));
        let mut code = a.clone();
        code.code.insert("stages/train.rs".into(), "f00".into());
        code.dependencies.insert("rapier3d".into(), "0.36.1".into());
        code.toolchain = "rustc 1.90".into();
        code.upstream.push(UpstreamKey {
            stage: "collect".into(),
            key: "k".into(),
        });
        assert_ne!(a.key(), code.key());
        assert_eq!(a.draw_key(), code.draw_key());
        let mut seed = a.clone();
        seed.seed = Some(7);
        assert_ne!(a.draw_key(), seed.draw_key());
        assert_ne!(a.draw_key(), pre(json!({"a": 2})).draw_key());
        assert_ne!(a.draw_key(), a.key());
    }
}
