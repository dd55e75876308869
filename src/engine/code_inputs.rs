//! A stage's code inputs, derived rather than listed: the source files its entry files reach
//! ([`SourceGraph`]), the Cargo.lock versions of the crates those files link, and the compiler.
//!
//! The sources, `Cargo.lock` and `rustc -vV` are embedded at build time by `build.rs`, so the
//! keys a binary computes describe the code that binary runs.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::{Mutex, OnceLock};

use super::cargo_lock::LockFile;
use super::code_text::normalized;
use super::source_graph::SourceGraph;

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/embedded_sources.rs"));
}

/// The package whose direct dependencies a stage's code can name.
const ROOT_PACKAGE: &str = "gaitlab";

/// A stage's entries and the modules it does not run.
type MemoKey = (Vec<String>, Vec<String>);

/// Everything a stage's code key is computed from.
#[derive(Debug)]
pub struct CodeInputs {
    graph: SourceGraph,
    fingerprints: BTreeMap<String, String>,
    lock: LockFile,
    toolchain: String,
    /// (Entries, code not run) -> their code: an experiment has dozens of instances of a few
    /// stages.
    memo: Mutex<BTreeMap<MemoKey, StageCode>>,
}

/// The code inputs of one stage.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StageCode {
    /// Source file (relative to `src/`) -> fingerprint of its code (comments and layout
    /// aside, `engine::code_text`), for every file reached.
    pub files: BTreeMap<String, String>,
    /// Crate -> locked version, for every crate those files link, transitively.
    pub dependencies: BTreeMap<String, String>,
    /// The compiler (`rustc -vV` first line).
    pub toolchain: String,
}

impl CodeInputs {
    /// The inputs of the code this binary was built from.
    pub fn embedded() -> &'static CodeInputs {
        static INPUTS: OnceLock<CodeInputs> = OnceLock::new();
        INPUTS.get_or_init(|| {
            let sources: BTreeMap<String, String> = embedded::SOURCES
                .iter()
                .map(|(p, t)| (p.to_string(), t.to_string()))
                .collect();
            CodeInputs::from_sources(&sources, embedded::CARGO_LOCK, embedded::RUSTC_VERSION)
        })
    }

    /// Inputs from explicit sources (path relative to `src/` -> text), lock file text and
    /// toolchain string: what a test uses to ask "which keys would this edit change?".
    pub fn from_sources(sources: &BTreeMap<String, String>, lock: &str, toolchain: &str) -> Self {
        let fingerprints = sources
            .iter()
            .map(|(p, t)| {
                (
                    p.clone(),
                    blake3::hash(normalized(t).as_bytes()).to_hex()[..32].to_string(),
                )
            })
            .collect();
        Self {
            graph: SourceGraph::parse(sources),
            fingerprints,
            lock: LockFile::parse(lock),
            toolchain: toolchain.to_string(),
            memo: Mutex::new(BTreeMap::new()),
        }
    }

    /// The module graph.
    pub fn graph(&self) -> &SourceGraph {
        &self.graph
    }

    /// The code inputs of a stage whose code starts at `entries` (files such as
    /// `"src/stages/eval.rs"`, as `file!()` gives them, or module names such as `"sim"`) and
    /// never runs the code of `not_run` (same forms, see [`SourceGraph::closure_avoiding`]);
    /// `Err(name)` names an entry or a `not_run` module that matches no source file.
    pub fn stage_code(&self, entries: &[String], not_run: &[String]) -> Result<StageCode, String> {
        let memo_key = (entries.to_vec(), not_run.to_vec());
        if let Some(hit) = self
            .memo
            .lock()
            .ok()
            .and_then(|m| m.get(&memo_key).cloned())
        {
            return Ok(hit);
        }
        if let Some(missing) = not_run.iter().find(|n| self.graph.files_of(n).is_empty()) {
            return Err(missing.clone());
        }
        let avoid: Vec<&str> = not_run.iter().map(String::as_str).collect();
        let mut reach = BTreeSet::new();
        for e in entries {
            let r = self.graph.closure_avoiding(&[e.as_str()], &avoid);
            if r.is_empty() {
                return Err(e.clone());
            }
            reach.extend(r);
        }
        let files = reach
            .iter()
            .filter_map(|f| self.fingerprints.get(f).map(|fp| (f.clone(), fp.clone())))
            .collect();
        let crates = self.graph.crates(&reach);
        let code = StageCode {
            files,
            dependencies: self.lock.versions_linked(ROOT_PACKAGE, &crates),
            toolchain: self.toolchain.clone(),
        };
        if let Ok(mut m) = self.memo.lock() {
            m.insert(memo_key, code.clone());
        }
        Ok(code)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_inputs_cover_the_crate() {
        let inputs = CodeInputs::embedded();
        let eval = inputs
            .stage_code(&["src/stages/eval.rs".to_string()], &[])
            .unwrap();
        assert!(eval.files.contains_key("stages/eval.rs"));
        assert!(eval.files.contains_key("sim/simulator.rs"));
        assert!(eval.dependencies.contains_key("rapier3d"));
        assert!(eval.toolchain.starts_with("rustc "));
        assert_eq!(
            inputs.stage_code(&["no_such_module".to_string()], &[]),
            Err("no_such_module".to_string())
        );
        assert_eq!(
            inputs.stage_code(
                &["src/stages/eval.rs".to_string()],
                &["expert/no_such_expert".to_string()]
            ),
            Err("expert/no_such_expert".to_string())
        );
        // Code a stage never runs leaves its key, and the crates only it links go with it.
        let without_rapier = inputs
            .stage_code(
                &["src/stages/eval.rs".to_string()],
                &["sim/rapier_backend.rs".to_string()],
            )
            .unwrap();
        assert!(eval.files.contains_key("sim/rapier_backend.rs"));
        assert!(!without_rapier.files.contains_key("sim/rapier_backend.rs"));
        assert!(without_rapier.files.contains_key("sim/simulator.rs"));
    }
}
