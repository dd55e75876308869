//! Which source files a file's code can reach: the crate's module graph read from `src/`, so a
//! stage's key covers exactly the code it runs without a hand-kept module list.
//!
//! ```
//! use std::collections::BTreeMap;
//! use gaitlab::engine::source_graph::SourceGraph;
//! let src: BTreeMap<String, String> = [
//!     ("lib.rs", "pub mod a; pub mod b; pub mod c;"),
//!     ("a.rs", "use crate::b::f; pub fn g() { f() }"),
//!     ("b.rs", "pub fn f() {}"),
//!     ("c.rs", "pub fn h() {}"),
//! ]
//! .into_iter()
//! .map(|(p, t)| (p.to_string(), t.to_string()))
//! .collect();
//! let graph = SourceGraph::parse(&src);
//! let reach = graph.closure(&["a.rs"]);
//! assert!(reach.contains("b.rs") && !reach.contains("c.rs"));
//! ```
//!
//! The graph is file-grained and errs on the side of reaching too much: a path
//! `crate::x::y::Item` reaches the file defining module `x::y` (or, when `Item` is a `pub use`
//! re-export or an import the module makes, the file it comes from); a file reaches its private child modules (they can
//! only act through it, e.g. trait impls in `as_expert.rs`), and so does passing through a module
//! on the way to a deeper one; a whole-module import (`use crate::plot;`, `crate::plot::*`)
//! reaches the module's whole subtree. Code under `#[cfg(test)] mod tests { .. }` is ignored.
//! What a path cannot show (a trait impl in an unrelated public module) is not seen; the
//! project keeps impls next to their type or in a private child module.

use std::collections::{BTreeMap, BTreeSet, VecDeque};

/// One lexical token of Rust source, as much as the path scanner needs.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Tok {
    Ident(String),
    PathSep,
    Punct(char),
}

/// A `use` tree leaf or an expression path: segments, and the alias of a `use .. as x`.
#[derive(Debug, Clone)]
struct RawPath {
    segs: Vec<String>,
    alias: Option<String>,
    /// True for the leaves of a `use` tree: the name it binds is an alias other files can
    /// reach the target through (`pub use` from anywhere, a private `use` from child modules).
    import: bool,
}

/// What one file declares and names.
#[derive(Debug, Clone, Default)]
struct FileSyntax {
    /// `mod x;` declarations: name and whether they are public (`pub`, `pub(crate)`).
    children: Vec<(String, bool)>,
    paths: Vec<RawPath>,
}

/// One file of the graph.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SourceFile {
    /// Files (relative to `src/`) this file's code reaches directly.
    pub deps: BTreeSet<String>,
    /// The subset of `deps` its paths name: where an item or module it writes lives, without
    /// the private children a path passes through or the `mod x;` it declares.
    pub named: BTreeSet<String>,
    /// External crates this file names (as written in code: `rapier3d`, `serde_json`).
    pub crates: BTreeSet<String>,
}

/// The module graph of a crate's `src/` folder.
#[derive(Debug, Clone, Default)]
pub struct SourceGraph {
    files: BTreeMap<String, SourceFile>,
    /// Module path (`["sim", "world"]`) -> file.
    modules: BTreeMap<Vec<String>, String>,
}

impl SourceGraph {
    /// Parses every file of `sources` (path relative to `src/`, `/`-separated -> text).
    /// Identifiers that are not modules of the crate are taken as external crate names when
    /// they start a path; callers intersect `crates` with the real dependency list.
    pub fn parse(sources: &BTreeMap<String, String>) -> Self {
        let modules: BTreeMap<Vec<String>, String> = sources
            .keys()
            .filter_map(|p| module_path(p).map(|m| (m, p.clone())))
            .collect();
        let syntax: BTreeMap<&String, FileSyntax> = sources
            .iter()
            .map(|(p, text)| (p, scan(&tokenize(text))))
            .collect();
        let mut graph = SourceGraph {
            files: BTreeMap::new(),
            modules,
        };
        // Names each module binds with `use`, resolved to absolute segments: name -> target path.
        let mut reexports: BTreeMap<Vec<String>, BTreeMap<String, Vec<String>>> = BTreeMap::new();
        for (path, syn) in &syntax {
            let Some(here) = module_path(path) else {
                continue;
            };
            for p in syn.paths.iter().filter(|p| p.import) {
                if let Some(Target::Crate(abs)) = absolute(&here, syn, &p.segs) {
                    let name = p.alias.clone().or_else(|| p.segs.last().cloned());
                    if let Some(name) = name.filter(|n| n != "*") {
                        reexports.entry(here.clone()).or_default().insert(name, abs);
                    }
                }
            }
        }
        for (path, syn) in &syntax {
            let mut file = SourceFile::default();
            let Some(here) = module_path(path) else {
                graph.files.insert((*path).clone(), file);
                continue;
            };
            for (child, public) in &syn.children {
                let mut m = here.clone();
                m.push(child.clone());
                if !public {
                    if let Some(f) = graph.modules.get(&m) {
                        file.deps.insert(f.clone());
                    }
                }
            }
            for p in &syn.paths {
                match absolute(&here, syn, &p.segs) {
                    Some(Target::Crate(abs)) => {
                        let mut passed = BTreeSet::new();
                        graph.resolve(&abs, &reexports, &syntax, 0, &mut file.named, &mut passed);
                        file.deps.extend(passed);
                    }
                    Some(Target::External(name)) => {
                        file.crates.insert(name);
                    }
                    None => {}
                }
            }
            file.named.remove(*path);
            file.deps.extend(file.named.iter().cloned());
            file.deps.remove(*path);
            graph.files.insert((*path).clone(), file);
        }
        graph
    }

    /// The files of the graph.
    pub fn files(&self) -> &BTreeMap<String, SourceFile> {
        &self.files
    }

    /// Every file reachable from `entries` (files like `"stages/eval.rs"`, or module names like
    /// `"sim"`, which reach the module's whole subtree), entries included.
    pub fn closure(&self, entries: &[&str]) -> BTreeSet<String> {
        self.closure_avoiding(entries, &[])
    }

    /// [`Self::closure`] with the files of `avoid` (files or module subtrees, as for entries)
    /// taken out of the graph: what a stage reaches when it never runs that code, such as the
    /// other robot's expert behind a dispatch on `[expert] kind`.
    pub fn closure_avoiding(&self, entries: &[&str], avoid: &[&str]) -> BTreeSet<String> {
        let blocked: BTreeSet<String> = avoid.iter().flat_map(|a| self.files_of(a)).collect();
        let mut seen = BTreeSet::new();
        let mut queue: VecDeque<String> = entries
            .iter()
            .flat_map(|e| self.files_of(e))
            .filter(|f| !blocked.contains(f))
            .collect();
        while let Some(f) = queue.pop_front() {
            if !seen.insert(f.clone()) {
                continue;
            }
            if let Some(node) = self.files.get(&f) {
                queue.extend(
                    node.deps
                        .iter()
                        .filter(|d| !seen.contains(*d) && !blocked.contains(*d))
                        .cloned(),
                );
            }
        }
        seen
    }

    /// The files a name stands for: the file itself (`"sim/world.rs"`, `"src/"` optional), or
    /// every file of the module subtree (`"sim"`, `"expert/biped"`); empty when neither exists.
    pub fn files_of(&self, name: &str) -> Vec<String> {
        let name = name.trim_start_matches("src/").trim_end_matches('/');
        if self.files.contains_key(name) {
            return vec![name.to_string()];
        }
        let m: Vec<String> = name.split('/').map(str::to_string).collect();
        self.subtree(&m)
    }

    /// A shortest chain of files from `from` to `to` (both included), if `to` is reachable:
    /// the answer to "why does this stage's key depend on that file?".
    pub fn path_between(&self, from: &str, to: &str) -> Option<Vec<String>> {
        let from = from.trim_start_matches("src/");
        let mut parent: BTreeMap<String, String> = BTreeMap::new();
        let mut queue = VecDeque::from([from.to_string()]);
        let mut seen = BTreeSet::from([from.to_string()]);
        while let Some(f) = queue.pop_front() {
            if f == to {
                let mut chain = vec![f.clone()];
                let mut cur = f;
                while let Some(p) = parent.get(&cur) {
                    chain.push(p.clone());
                    cur = p.clone();
                }
                chain.reverse();
                return Some(chain);
            }
            for d in self.files.get(&f).map(|n| &n.deps).into_iter().flatten() {
                if seen.insert(d.clone()) {
                    parent.insert(d.clone(), f.clone());
                    queue.push_back(d.clone());
                }
            }
        }
        None
    }

    /// External crate names the files of `closure` name.
    pub fn crates<'a>(&self, closure: impl IntoIterator<Item = &'a String>) -> BTreeSet<String> {
        closure
            .into_iter()
            .filter_map(|f| self.files.get(f))
            .flat_map(|n| n.crates.iter().cloned())
            .collect()
    }

    /// The files of module `m` and every module below it.
    fn subtree(&self, m: &[String]) -> Vec<String> {
        self.modules
            .iter()
            .filter(|(k, _)| k.starts_with(m))
            .map(|(_, f)| f.clone())
            .collect()
    }

    /// Adds the files an absolute path names to `out`, and the private children of the
    /// modules it passes through to `passed`.
    fn resolve(
        &self,
        abs: &[String],
        reexports: &BTreeMap<Vec<String>, BTreeMap<String, Vec<String>>>,
        syntax: &BTreeMap<&String, FileSyntax>,
        depth: usize,
        out: &mut BTreeSet<String>,
        passed: &mut BTreeSet<String>,
    ) {
        let mut cur: Vec<String> = Vec::new();
        for seg in abs {
            if seg == "*" {
                // A glob brings every item of `cur` into scope, child modules included.
                out.extend(self.subtree(&cur));
                return;
            }
            let mut next = cur.clone();
            next.push(seg.clone());
            if self.modules.contains_key(&next) {
                // Passing through `cur`: its private children may hold impls for the types
                // below (`expert/biped/as_expert.rs` implements `Expert` for a type of
                // `controller.rs`), and nothing outside `cur` can name them.
                if !cur.is_empty() {
                    self.private_children(&cur, syntax, passed);
                }
                cur = next;
                continue;
            }
            // `seg` is an item of module `cur`.
            if let Some(target) = reexports.get(&cur).and_then(|r| r.get(seg)) {
                if depth < 8 && target.as_slice() != abs {
                    self.resolve(target, reexports, syntax, depth + 1, out, passed);
                    return;
                }
            }
            if let Some(f) = self.modules.get(&cur) {
                out.insert(f.clone());
            }
            return;
        }
        // The path names a module itself (`use crate::plot;`): later `plot::x::y` paths are
        // not traced through the alias, so the whole subtree is reached.
        out.extend(self.subtree(&cur));
    }

    fn private_children(
        &self,
        m: &[String],
        syntax: &BTreeMap<&String, FileSyntax>,
        out: &mut BTreeSet<String>,
    ) {
        let Some(file) = self.modules.get(m) else {
            return;
        };
        let Some(syn) = syntax.get(file) else {
            return;
        };
        for (child, public) in &syn.children {
            if !public {
                let mut c = m.to_vec();
                c.push(child.clone());
                if let Some(f) = self.modules.get(&c) {
                    out.insert(f.clone());
                }
            }
        }
    }
}

/// Where a path points: into this crate (absolute module segments + item) or an external crate.
enum Target {
    Crate(Vec<String>),
    External(String),
}

/// The module path of a file: `lib.rs` -> `[]`, `sim/mod.rs` -> `["sim"]`, `sim/world.rs` ->
/// `["sim", "world"]`; `None` for files outside the library's tree (`main.rs`, non-Rust).
fn module_path(file: &str) -> Option<Vec<String>> {
    if file == "lib.rs" {
        return Some(Vec::new());
    }
    if file == "main.rs" || !file.ends_with(".rs") {
        return None;
    }
    let stem = file.trim_end_matches(".rs");
    let mut segs: Vec<String> = stem.split('/').map(str::to_string).collect();
    if segs.last().map(String::as_str) == Some("mod") {
        segs.pop();
    }
    Some(segs)
}

/// Makes `segs` (as written in module `here`) absolute, or names the external crate.
fn absolute(here: &[String], syn: &FileSyntax, segs: &[String]) -> Option<Target> {
    let first = segs.first()?;
    let (mut base, rest): (Vec<String>, &[String]) = match first.as_str() {
        "crate" => (Vec::new(), &segs[1..]),
        "self" => (here.to_vec(), &segs[1..]),
        "super" => {
            let mut b = here.to_vec();
            let mut i = 0;
            while segs.get(i).map(String::as_str) == Some("super") {
                b.pop();
                i += 1;
            }
            (b, &segs[i..])
        }
        name if syn.children.iter().any(|(c, _)| c == name) => (here.to_vec(), segs),
        "std" | "core" | "alloc" | "Self" => return None,
        name if name.chars().next().is_some_and(|c| c.is_ascii_lowercase()) => {
            return Some(Target::External(name.to_string()))
        }
        _ => return None,
    };
    base.extend(rest.iter().filter(|s| *s != "self").cloned());
    Some(Target::Crate(base))
}

/// Splits source into identifiers, `::` and single punctuation; drops comments and literals.
fn tokenize(text: &str) -> Vec<Tok> {
    let c: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < c.len() {
        let ch = c[i];
        if ch.is_whitespace() {
            i += 1;
        } else if ch == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if ch == '/' && c.get(i + 1) == Some(&'*') {
            i = skip_block_comment(&c, i);
        } else if ch == '"' {
            i = skip_string(&c, i + 1);
        } else if (ch == 'r' || ch == 'b')
            && matches!(c.get(i + 1), Some('"') | Some('#'))
            && raw_string_start(&c, i).is_some()
        {
            i = raw_string_start(&c, i)
                .map_or(i + 1, |(start, hashes)| skip_raw_string(&c, start, hashes));
        } else if ch == 'b' && c.get(i + 1) == Some(&'"') {
            i = skip_string(&c, i + 2);
        } else if ch == '\'' {
            if c.get(i + 1) == Some(&'\\') {
                i += 2;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
            } else if c.get(i + 2) == Some(&'\'') {
                i += 3;
            } else {
                // A lifetime: the identifier that follows is harmless.
                i += 1;
            }
        } else if ch.is_alphanumeric() || ch == '_' {
            let start = i;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            let mut word: String = c[start..i].iter().collect();
            if word == "r" && c.get(i) == Some(&'#') {
                // Raw identifier r#name.
                i += 1;
                let s = i;
                while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                    i += 1;
                }
                word = c[s..i].iter().collect();
            }
            if !word.starts_with(|x: char| x.is_ascii_digit()) {
                out.push(Tok::Ident(word));
            }
        } else if ch == ':' && c.get(i + 1) == Some(&':') {
            out.push(Tok::PathSep);
            i += 2;
        } else {
            out.push(Tok::Punct(ch));
            i += 1;
        }
    }
    out
}

/// The index after the (nested) block comment starting at `i`.
pub(super) fn skip_block_comment(c: &[char], mut i: usize) -> usize {
    let mut depth = 0;
    while i < c.len() {
        if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            depth += 1;
            i += 2;
        } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
            depth -= 1;
            i += 2;
            if depth == 0 {
                break;
            }
        } else {
            i += 1;
        }
    }
    i
}

pub(super) fn skip_string(c: &[char], mut i: usize) -> usize {
    while i < c.len() {
        match c[i] {
            '\\' => i += 2,
            '"' => return i + 1,
            _ => i += 1,
        }
    }
    i
}

/// For `r"`, `r#"`, `br#"`: the index after the opening quote and the number of `#`.
pub(super) fn raw_string_start(c: &[char], i: usize) -> Option<(usize, usize)> {
    let mut j = i;
    if c.get(j) == Some(&'b') {
        j += 1;
    }
    if c.get(j) != Some(&'r') {
        return None;
    }
    j += 1;
    let mut hashes = 0;
    while c.get(j) == Some(&'#') {
        hashes += 1;
        j += 1;
    }
    (c.get(j) == Some(&'"')).then_some((j + 1, hashes))
}

pub(super) fn skip_raw_string(c: &[char], mut i: usize, hashes: usize) -> usize {
    while i < c.len() {
        if c[i] == '"' && (0..hashes).all(|h| c.get(i + 1 + h) == Some(&'#')) {
            return i + 1 + hashes;
        }
        i += 1;
    }
    i
}

fn ident(t: Option<&Tok>) -> Option<&str> {
    match t {
        Some(Tok::Ident(s)) => Some(s),
        _ => None,
    }
}

/// Module declarations and paths of one file's tokens (test modules skipped).
fn scan(toks: &[Tok]) -> FileSyntax {
    let mut syn = FileSyntax::default();
    let mut i = 0;
    while i < toks.len() {
        if is_cfg_test_attr(toks, i) {
            // `#[cfg(test)]` (7 tokens) before `mod x { .. }`: skip the whole block.
            let j = i + 7;
            if ident(toks.get(j)) == Some("mod") && toks.get(j + 2) == Some(&Tok::Punct('{')) {
                i = skip_block(toks, j + 2);
                continue;
            }
        }
        if ident(toks.get(i)) == Some("mod") {
            if let (Some(name), Some(Tok::Punct(';'))) = (ident(toks.get(i + 1)), toks.get(i + 2)) {
                let public = i > 0
                    && (ident(toks.get(i - 1)) == Some("pub")
                        || toks.get(i - 1) == Some(&Tok::Punct(')')));
                syn.children.push((name.to_string(), public));
                i += 3;
                continue;
            }
        }
        let starts_path = matches!(toks.get(i), Some(Tok::Ident(_)))
            && toks.get(i + 1) == Some(&Tok::PathSep)
            && (i == 0 || toks[i - 1] != Tok::PathSep);
        let use_group =
            ident(toks.get(i)) == Some("use") && toks.get(i + 1) == Some(&Tok::Punct('{'));
        if starts_path || use_group {
            let import = use_at(toks, i).is_some();
            let start = if use_group { i + 1 } else { i };
            let mut j = start;
            let mut leaves = Vec::new();
            parse_tree(toks, &mut j, Vec::new(), &mut leaves);
            for (segs, alias) in leaves {
                syn.paths.push(RawPath {
                    segs,
                    alias,
                    import,
                });
            }
            i = j.max(i + 1);
            continue;
        }
        i += 1;
    }
    syn
}

fn is_cfg_test_attr(toks: &[Tok], i: usize) -> bool {
    let want = [
        Tok::Punct('#'),
        Tok::Punct('['),
        Tok::Ident("cfg".into()),
        Tok::Punct('('),
        Tok::Ident("test".into()),
        Tok::Punct(')'),
        Tok::Punct(']'),
    ];
    toks.len() >= i + want.len() && toks[i..i + want.len()] == want
}

/// The index after the brace block opening at `open`.
fn skip_block(toks: &[Tok], open: usize) -> usize {
    let mut depth = 0usize;
    let mut i = open;
    while i < toks.len() {
        match toks[i] {
            Tok::Punct('{') => depth += 1,
            Tok::Punct('}') => {
                depth = depth.saturating_sub(1);
                if depth == 0 {
                    return i + 1;
                }
            }
            _ => {}
        }
        i += 1;
    }
    i
}

/// The index of the `use` keyword when the path at `i` is a `use` tree.
fn use_at(toks: &[Tok], i: usize) -> Option<usize> {
    if ident(toks.get(i)) == Some("use") {
        Some(i)
    } else if i > 0 && ident(toks.get(i - 1)) == Some("use") {
        Some(i - 1)
    } else {
        None
    }
}

/// Parses a path or use tree at `*i`, appending each leaf's full segments (and alias).
fn parse_tree(
    toks: &[Tok],
    i: &mut usize,
    prefix: Vec<String>,
    out: &mut Vec<(Vec<String>, Option<String>)>,
) {
    match toks.get(*i) {
        Some(Tok::Punct('{')) => {
            *i += 1;
            loop {
                match toks.get(*i) {
                    Some(Tok::Punct('}')) => {
                        *i += 1;
                        return;
                    }
                    Some(Tok::Punct(',')) => *i += 1,
                    None => return,
                    _ => {
                        let before = *i;
                        parse_tree(toks, i, prefix.clone(), out);
                        if *i == before {
                            *i += 1;
                        }
                    }
                }
            }
        }
        Some(Tok::Punct('*')) => {
            *i += 1;
            let mut segs = prefix;
            segs.push("*".into());
            out.push((segs, None));
        }
        Some(Tok::Ident(s)) => {
            let mut segs = prefix;
            segs.push(s.clone());
            *i += 1;
            while toks.get(*i) == Some(&Tok::PathSep) {
                match toks.get(*i + 1) {
                    Some(Tok::Ident(s)) => {
                        segs.push(s.clone());
                        *i += 2;
                    }
                    Some(Tok::Punct('{')) | Some(Tok::Punct('*')) => {
                        *i += 1;
                        parse_tree(toks, i, segs, out);
                        return;
                    }
                    _ => break,
                }
            }
            let alias = if ident(toks.get(*i)) == Some("as") {
                let a = ident(toks.get(*i + 1)).map(str::to_string);
                *i += 2;
                a
            } else {
                None
            };
            out.push((segs, alias));
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graph(files: &[(&str, &str)]) -> SourceGraph {
        let src = files
            .iter()
            .map(|(p, t)| (p.to_string(), t.to_string()))
            .collect();
        SourceGraph::parse(&src)
    }

    #[test]
    fn reexports_private_children_globs_and_tests() {
        let g = graph(&[
            (
                "lib.rs",
                "pub mod hub; pub mod sim; pub mod plot; pub mod x;",
            ),
            (
                "hub/mod.rs",
                "pub mod a; pub mod b; mod seeds; pub use seeds::item_seed;\n\
                 pub fn register() { b::draw() }",
            ),
            ("hub/a.rs", "use crate::hub::item_seed; use rapier3d::Foo;"),
            ("hub/b.rs", "pub fn draw() { crate::plot::line() }"),
            ("hub/seeds.rs", "pub fn item_seed() {}"),
            ("sim/mod.rs", "mod world; mod impls; pub use world::World;"),
            ("sim/world.rs", "pub struct World;"),
            ("sim/impls.rs", "impl super::World {}"),
            ("plot/mod.rs", "pub fn line() {}"),
            (
                "x.rs",
                "// crate::plot::line is only a comment\n\
                 const S: &str = \"crate::plot::line\";\n\
                 use crate::sim::{self, World as W};\n\
                 #[cfg(test)]\nmod tests { use crate::plot::line; }",
            ),
        ]);
        // A re-export reaches its target, not the hub's other code.
        let a = g.closure(&["hub/a.rs"]);
        assert!(a.contains("hub/seeds.rs"), "{a:?}");
        assert!(
            !a.contains("plot/mod.rs") && !a.contains("hub/mod.rs"),
            "{a:?}"
        );
        assert_eq!(g.crates(&a), BTreeSet::from(["rapier3d".to_string()]));
        // Importing a module reaches all of it, private impl files included.
        let x = g.closure(&["x.rs"]);
        assert!(
            x.contains("sim/impls.rs") && x.contains("sim/world.rs"),
            "{x:?}"
        );
        // Comments, strings and test modules are not code the stage runs.
        assert!(!x.contains("plot/mod.rs"), "{x:?}");
        // A module entry reaches its subtree.
        assert!(g.closure(&["hub"]).contains("hub/b.rs"));
    }

    #[test]
    fn super_paths_and_nested_groups_resolve() {
        let g = graph(&[
            ("lib.rs", "pub mod s;"),
            ("s/mod.rs", "pub mod a; pub mod b; pub mod c;"),
            ("s/a.rs", "use super::{b::{self}, c::Thing};"),
            ("s/b.rs", ""),
            ("s/c.rs", "pub struct Thing; fn f() -> r#\"x\"# {}"),
        ]);
        let a = g.closure(&["s/a.rs"]);
        assert!(a.contains("s/b.rs") && a.contains("s/c.rs"), "{a:?}");
    }
}
