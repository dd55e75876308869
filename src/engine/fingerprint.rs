//! Code fingerprints of source modules, embedded at build time by `build.rs`.
//!
//! A stage lists the modules it depends on (`"sim"`, `"expert"`, or a single file such as
//! `"stages/collect.rs"`); its key includes their fingerprints, so editing `src/plot/` never
//! invalidates collect while editing `src/sim/` does.

include!(concat!(env!("OUT_DIR"), "/source_fingerprints.rs"));

/// The fingerprint of a module (`"sim"` = every file under `src/sim/` plus `src/sim.rs`) or of one
/// file (`"stages/collect.rs"`), as hex; `None` when no source file matches.
pub fn module_fingerprint(module: &str) -> Option<String> {
    let module = module.trim_start_matches("src/").trim_end_matches('/');
    let dir_prefix = format!("{module}/");
    let file = format!("{module}.rs");
    let mut hasher = blake3::Hasher::new();
    let mut any = false;
    for (path, fp) in SOURCE_FILES {
        if *path == module || *path == file || path.starts_with(&dir_prefix) {
            any = true;
            hasher.update(path.as_bytes());
            hasher.update(b"\0");
            hasher.update(fp.as_bytes());
            hasher.update(b"\n");
        }
    }
    any.then(|| hasher.finalize().to_hex()[..32].to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modules_have_distinct_fingerprints_and_unknown_is_none() {
        let engine = module_fingerprint("engine").unwrap();
        let config = module_fingerprint("config").unwrap();
        assert_ne!(engine, config);
        assert_eq!(module_fingerprint("src/engine/"), Some(engine));
        assert!(module_fingerprint("engine/fingerprint.rs").is_some());
        assert_eq!(module_fingerprint("no_such_module"), None);
    }
}
