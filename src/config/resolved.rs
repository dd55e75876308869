//! A resolved experiment as the rest of the crate sees it: the typed config, where each value
//! came from, and key subsets of it. Kept apart from loading and validation (loading.rs,
//! validate.rs), which only the command line and the planner run: a stage keys on the values
//! it is given, not on the code that parsed and checked them.

use std::collections::BTreeMap;
use std::path::PathBuf;

use super::error::{Location, Origin};
use super::schema::Config;

/// A fully resolved experiment: the typed config plus where each value came from.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The typed, validated configuration.
    pub config: Config,
    /// The experiment file as given.
    pub path: PathBuf,
    /// Every file that took part, in merge order (parents first, the experiment file last).
    pub files: Vec<PathBuf>,
    /// The `--set` arguments, in order.
    pub sets: Vec<String>,
    /// Origin of every value that a file or `--set` provided.
    pub provenance: Provenance,
    /// The resolved configuration (defaults included) as JSON, for key subsets and diffs.
    pub value: serde_json::Value,
}

impl Resolved {
    /// The sub-tree of the resolved configuration made of the given dotted paths
    /// (`["network", "train.lr", "goals.con"]`), in the same nesting as the config, so that a
    /// change inside it can be named by its config key. An element of an array of tables is
    /// selected by index or by its `name` (`eval.in_dist`; prefer the name, so reordering grids
    /// does not change keys). Paths that do not exist are left out.
    pub fn subset(&self, paths: &[&str]) -> serde_json::Value {
        let mut out = serde_json::Value::Object(serde_json::Map::new());
        for p in paths {
            let segs: Vec<&str> = p.split('.').filter(|s| !s.is_empty()).collect();
            let Some(v) = lookup(&self.value, &segs) else {
                continue;
            };
            insert_path(&mut out, &segs, v.clone());
        }
        out
    }
}

fn lookup<'a>(v: &'a serde_json::Value, segs: &[&str]) -> Option<&'a serde_json::Value> {
    let mut cur = v;
    for s in segs {
        cur = match cur {
            serde_json::Value::Object(m) => m.get(*s)?,
            serde_json::Value::Array(a) => match s.parse::<usize>() {
                Ok(i) => a.get(i)?,
                Err(_) => a
                    .iter()
                    .find(|x| x.get("name").and_then(|n| n.as_str()) == Some(*s))?,
            },
            _ => return None,
        };
    }
    Some(cur)
}

fn insert_path(out: &mut serde_json::Value, segs: &[&str], v: serde_json::Value) {
    let Some((last, init)) = segs.split_last() else {
        *out = v;
        return;
    };
    let mut cur = out;
    for s in init {
        let serde_json::Value::Object(m) = cur else {
            return;
        };
        cur = m
            .entry(s.to_string())
            .or_insert_with(|| serde_json::Value::Object(serde_json::Map::new()));
    }
    if let serde_json::Value::Object(m) = cur {
        m.insert(last.to_string(), v);
    }
}

/// Where each configured value came from, by dotted key path.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Provenance {
    pub(super) entries: BTreeMap<String, Location>,
}

impl Provenance {
    /// The origin of `key`, or of its nearest ancestor that was set explicitly; `default` when
    /// no file or `--set` provided it.
    pub fn get(&self, key: &str) -> Location {
        let mut k = key;
        loop {
            if let Some(loc) = self.entries.get(k) {
                return loc.clone();
            }
            match k.rfind('.') {
                Some(i) => k = &k[..i],
                None => return Location::of(Origin::Default),
            }
        }
    }

    /// Every recorded leaf and its origin.
    pub fn iter(&self) -> impl Iterator<Item = (&String, &Location)> {
        self.entries.iter()
    }
}
