//! Embeds a fingerprint of every source file under `src/` so a stage's cache key changes
//! exactly when the code of the modules it depends on changes (see src/engine/fingerprint.rs).
//! FNV-1a 128 is enough here: the fingerprint detects edits, it is not a security boundary.

use std::fs;
use std::path::{Path, PathBuf};

fn fnv1a128(bytes: &[u8]) -> u128 {
    const OFFSET: u128 = 0x6c62272e07bb014262b821756295c58d;
    const PRIME: u128 = 0x0000000001000000000000000000013B;
    let mut h = OFFSET;
    for b in bytes {
        h ^= u128::from(*b);
        h = h.wrapping_mul(PRIME);
    }
    h
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        // Editor swap and backup files are not source.
        if name.starts_with('.') || name.ends_with('~') {
            continue;
        }
        if p.is_dir() {
            walk(&p, out);
        } else {
            out.push(p);
        }
    }
}

fn main() {
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=build.rs");
    let src = Path::new("src");
    let mut files = Vec::new();
    walk(src, &mut files);
    files.sort();
    let mut code = String::from(
        "/// Every file under src/ (path relative to src/, `/`-separated) and its content fingerprint.\n\
         pub const SOURCE_FILES: &[(&str, &str)] = &[\n",
    );
    for f in files {
        let Ok(bytes) = fs::read(&f) else { continue };
        let rel = f.strip_prefix(src).unwrap_or(&f);
        let rel: Vec<String> = rel
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        code.push_str(&format!(
            "    ({:?}, \"{:032x}\"),\n",
            rel.join("/"),
            fnv1a128(&bytes)
        ));
    }
    code.push_str("];\n");
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap_or_else(|_| ".".into()))
        .join("source_fingerprints.rs");
    if let Err(e) = fs::write(&out, code) {
        panic!("cannot write {}: {e}", out.display());
    }
}
