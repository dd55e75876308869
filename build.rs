//! Embeds the crate's sources, `Cargo.lock` and the compiler version, from which every stage's
//! code inputs are derived at run time (src/engine/code_inputs.rs): the files its code reaches,
//! the dependency versions they link, the toolchain.

use std::fs;
use std::path::{Path, PathBuf};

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
        } else if name.ends_with(".rs") {
            out.push(p);
        }
    }
}

fn main() {
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=Cargo.lock");
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into()));
    let src = root.join("src");
    let mut files = Vec::new();
    walk(&src, &mut files);
    files.sort();
    let mut code = String::from(
        "/// Every `.rs` file under src/ (path relative to src/, `/`-separated) and its text.\n\
         pub const SOURCES: &[(&str, &str)] = &[\n",
    );
    for f in files {
        let rel = f.strip_prefix(&src).unwrap_or(&f);
        let rel: Vec<String> = rel
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        // Paths relative to the manifest, resolved when the crate compiles: a target folder
        // shared by two checkouts (CI's clone and the developer's) must not read the other's files.
        let rel = rel.join("/");
        code.push_str(&format!(
            "    ({rel:?}, include_str!(concat!(env!(\"CARGO_MANIFEST_DIR\"), \"/src/{rel}\"))),\n"
        ));
    }
    code.push_str("];\n");
    // Two checkouts sharing a target folder share this script's output, and cargo reruns it only
    // when this checkout's files are newer than its last run: after a build of another checkout
    // the list above is that checkout's, and a file only this one has would be left out of every
    // key. The crate then refuses to compile instead.
    code.push_str(&format!(
        "const fn same_root(a: &str, b: &str) -> bool {{\n\
         \x20   let (a, b) = (a.as_bytes(), b.as_bytes());\n\
         \x20   if a.len() != b.len() {{\n        return false;\n    }}\n\
         \x20   let mut i = 0;\n\
         \x20   while i < a.len() {{\n        if a[i] != b[i] {{\n            return false;\n        }}\n        i += 1;\n    }}\n\
         \x20   true\n}}\n\
         const _: () = assert!(\n\
         \x20   same_root(\"{root}\", env!(\"CARGO_MANIFEST_DIR\")),\n\
         \x20   \"the embedded source list was made for another checkout ({root}) that shares this \
         target folder: `touch build.rs` here and build again\"\n);\n",
        root = root.display().to_string().escape_default(),
    ));
    let lock = root.join("Cargo.lock");
    if lock.exists() {
        code.push_str(
            "/// The workspace's Cargo.lock.\npub const CARGO_LOCK: &str = \
             include_str!(concat!(env!(\"CARGO_MANIFEST_DIR\"), \"/Cargo.lock\"));\n",
        );
    } else {
        code.push_str(
            "/// No Cargo.lock was present at build time.\npub const CARGO_LOCK: &str = \"\";\n",
        );
    }
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let version = std::process::Command::new(rustc)
        .arg("-vV")
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .and_then(|s| s.lines().next().map(str::to_string))
        .unwrap_or_else(|| "rustc (unknown)".into());
    code.push_str(&format!(
        "/// `rustc -vV`, first line.\npub const RUSTC_VERSION: &str = {version:?};\n"
    ));
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap_or_else(|_| ".".into()))
        .join("embedded_sources.rs");
    if let Err(e) = fs::write(&out, code) {
        panic!("cannot write {}: {e}", out.display());
    }
}
