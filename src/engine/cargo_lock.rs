//! The resolved dependency versions of `Cargo.lock`, so a stage's key changes when a crate its
//! code links (or anything that crate links) changes version.

use std::collections::{BTreeMap, BTreeSet};

/// One `[[package]]` of a lock file.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Package {
    name: String,
    version: String,
    /// Dependency entries as written: `"name"` or `"name version"`.
    deps: Vec<String>,
}

/// The packages of a `Cargo.lock`.
#[derive(Debug, Clone, Default)]
pub struct LockFile {
    packages: Vec<Package>,
}

impl LockFile {
    /// Reads the lock file format (v3/v4): `[[package]]` tables with `name`, `version` and a
    /// `dependencies` array. Unknown lines are skipped, so a newer format degrades to fewer
    /// dependencies named rather than an error.
    pub fn parse(text: &str) -> Self {
        let mut packages = Vec::new();
        let mut cur: Option<Package> = None;
        let mut in_deps = false;
        for line in text.lines() {
            let line = line.trim();
            if line.starts_with('[') && !in_deps {
                if let Some(p) = cur.take() {
                    packages.push(p);
                }
                if line == "[[package]]" {
                    cur = Some(Package {
                        name: String::new(),
                        version: String::new(),
                        deps: Vec::new(),
                    });
                }
                continue;
            }
            let Some(p) = cur.as_mut() else { continue };
            if in_deps {
                if line.starts_with(']') {
                    in_deps = false;
                } else if let Some(s) = quoted(line) {
                    p.deps.push(s);
                }
            } else if let Some(v) = line.strip_prefix("name = ") {
                p.name = quoted(v).unwrap_or_default();
            } else if let Some(v) = line.strip_prefix("version = ") {
                p.version = quoted(v).unwrap_or_default();
            } else if let Some(v) = line.strip_prefix("dependencies = [") {
                // Inline arrays (`dependencies = ["a", "b"]`) and multi-line ones.
                for item in v.trim_end_matches(']').split(',') {
                    if let Some(s) = quoted(item.trim()) {
                        p.deps.push(s);
                    }
                }
                in_deps = !v.trim_end().ends_with(']');
            }
        }
        if let Some(p) = cur {
            packages.push(p);
        }
        Self { packages }
    }

    /// `name -> version` of every package reachable from the packages `crates` names (code
    /// spelling, `_` for `-`) among the direct dependencies of `root`. Two versions of one name
    /// are joined with `, `.
    pub fn versions_linked(
        &self,
        root: &str,
        crates: &BTreeSet<String>,
    ) -> BTreeMap<String, String> {
        let Some(root) = self.packages.iter().position(|p| p.name == root) else {
            return BTreeMap::new();
        };
        let index = self.index();
        let find = |d: &String| Self::find(&index, d);
        let mut seen: BTreeSet<usize> = BTreeSet::new();
        let mut stack: Vec<usize> = self.packages[root]
            .deps
            .iter()
            .filter_map(find)
            .filter(|&i| crates.contains(&self.packages[i].name.replace('-', "_")))
            .collect();
        while let Some(i) = stack.pop() {
            if seen.insert(i) {
                stack.extend(self.packages[i].deps.iter().filter_map(find));
            }
        }
        let mut out: BTreeMap<String, Vec<String>> = BTreeMap::new();
        for i in seen {
            let p = &self.packages[i];
            out.entry(p.name.clone())
                .or_default()
                .push(p.version.clone());
        }
        out.into_iter()
            .map(|(k, mut v)| {
                v.sort();
                (k, v.join(", "))
            })
            .collect()
    }

    /// Name -> (version, package index) of every package.
    fn index(&self) -> BTreeMap<&str, Vec<(&str, usize)>> {
        let mut out: BTreeMap<&str, Vec<(&str, usize)>> = BTreeMap::new();
        for (i, p) in self.packages.iter().enumerate() {
            out.entry(p.name.as_str())
                .or_default()
                .push((p.version.as_str(), i));
        }
        out
    }

    /// The package a dependency entry (`"name"` or `"name version"`) refers to.
    fn find(index: &BTreeMap<&str, Vec<(&str, usize)>>, entry: &str) -> Option<usize> {
        let mut parts = entry.split_whitespace();
        let candidates = index.get(parts.next()?)?;
        let version = parts.next();
        candidates
            .iter()
            .find(|(v, _)| version.is_none_or(|want| *v == want))
            .map(|(_, i)| *i)
    }
}

/// The content of the first `"..."` in `s`.
fn quoted(s: &str) -> Option<String> {
    let start = s.find('"')? + 1;
    let end = s[start..].find('"')? + start;
    Some(s[start..end].to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    const LOCK: &str = r#"
version = 4

[[package]]
name = "app"
version = "0.1.0"
dependencies = [
 "physics",
 "rand 0.8.5",
 "serde_json",
]

[[package]]
name = "physics"
version = "0.36.1"
dependencies = ["linalg"]

[[package]]
name = "linalg"
version = "0.35.0"

[[package]]
name = "rand"
version = "0.8.5"

[[package]]
name = "rand"
version = "0.9.0"

[[package]]
name = "serde_json"
version = "1.0.1"
source = "registry+https://github.com/rust-lang/crates.io-index"
"#;

    #[test]
    fn transitive_versions_of_the_named_crates_only() {
        let lock = LockFile::parse(LOCK);
        let crates: BTreeSet<String> = ["physics", "rand"].iter().map(|s| s.to_string()).collect();
        let v = lock.versions_linked("app", &crates);
        let want: BTreeMap<String, String> = [
            ("linalg", "0.35.0"),
            ("physics", "0.36.1"),
            ("rand", "0.8.5"),
        ]
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
        assert_eq!(v, want);
        assert!(lock.versions_linked("nope", &crates).is_empty());
    }
}
