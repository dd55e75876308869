//! Resolution of an experiment file: `extends` chains, `--set` overrides, a figment merge that
//! remembers where every value came from, typed deserialisation and validation.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Component, Path, PathBuf};

use figment::value::{Dict, Map, Value as FValue};
use figment::{error::Kind, Figment, Metadata, Profile, Provider, Source};

use super::error::{ConfigError, Diagnostic, Location, Origin};
use super::resolved::{Provenance, Resolved};
use super::schema::Config;
use super::spans::{location_in, Part, SourceFile};
use super::suggest::closest;
use super::validate::{Checker, Validate, Violation};

/// Loads `path`, applies its `extends` chain and the `--set` overrides, deserialises and
/// validates. Every error names the file, line and key.
pub fn load(path: &Path, sets: &[String]) -> Result<Resolved, ConfigError> {
    let mut loader = Loader::default();
    let display = normalize(path);
    if !display.is_file() {
        return Err(
            Diagnostic::new(format!("experiment file `{}` not found", display.display()))
                .at(Location::of(Origin::File(display.clone())))
                .into(),
        );
    }
    loader.load_file(display.clone(), None)?;

    let mut fig = Figment::new();
    for layer in &loader.layers {
        let dict = to_dict(&layer.table).map_err(|e| {
            Diagnostic::new(format!("cannot read `{}`: {e}", layer.path.display()))
                .at(Location::of(Origin::File(layer.path.clone())))
        })?;
        fig = fig.merge(Layer {
            name: layer.path.display().to_string(),
            source: Source::File(layer.path.clone()),
            dict,
        });
    }
    let mut set_errors = Vec::new();
    for arg in sets {
        match parse_set(arg) {
            Ok((segs, value)) => {
                let mut table = toml::Table::new();
                let mut v = value;
                for s in segs.iter().skip(1).rev() {
                    let mut t = toml::Table::new();
                    t.insert(s.clone(), v);
                    v = toml::Value::Table(t);
                }
                table.insert(segs[0].clone(), v);
                match to_dict(&table) {
                    Ok(dict) => {
                        fig = fig.merge(Layer {
                            name: format!("--set {arg}"),
                            source: Source::Custom(arg.clone()),
                            dict,
                        })
                    }
                    Err(e) => set_errors.push(
                        Diagnostic::new(format!("bad --set `{arg}`: {e}"))
                            .at(Location::of(Origin::Set(arg.clone()))),
                    ),
                }
            }
            Err(d) => set_errors.push(d),
        }
    }
    if !set_errors.is_empty() {
        return Err(ConfigError {
            diagnostics: set_errors,
        });
    }

    let root = fig.find_value("").ok();
    let ctx = Ctx {
        fig: &fig,
        root: root.as_ref(),
        sources: &loader.sources,
    };
    let mut config: Config = match fig.extract() {
        Ok(c) => c,
        Err(e) => {
            return Err(ConfigError {
                diagnostics: e.into_iter().map(|e| ctx.figment_diagnostic(e)).collect(),
            })
        }
    };

    let mut violations: Vec<Violation> = Vec::new();
    config.validate(&mut Checker::new(&mut violations));
    if !violations.is_empty() {
        let diagnostics = violations
            .into_iter()
            .map(|v| {
                let segs: Vec<String> = v.path.split('.').map(str::to_string).collect();
                Diagnostic::new(format!("invalid value for `{}`", v.path))
                    .key(v.path.clone())
                    .at(ctx.locate(&segs, Part::Value))
                    .detail(format!("expected {}, found {}", v.expected, v.found))
            })
            .collect();
        return Err(ConfigError { diagnostics });
    }

    for grid in &mut config.eval {
        grid.fill_defaults();
    }
    let mut entries = BTreeMap::new();
    if let Some(root) = &root {
        ctx.record(root, &mut Vec::new(), &mut entries);
    }
    let value = serde_json::to_value(&config).map_err(|e| {
        Diagnostic::new(format!("cannot serialise the resolved configuration: {e}"))
    })?;
    Ok(Resolved {
        config,
        path: display,
        files: loader.layers.iter().map(|l| l.path.clone()).collect(),
        sets: sets.to_vec(),
        provenance: Provenance { entries },
        value,
    })
}

/// One provider per file or `--set`, so figment tags each value with its origin.
struct Layer {
    name: String,
    source: Source,
    dict: Dict,
}

impl Provider for Layer {
    fn metadata(&self) -> Metadata {
        Metadata::named(self.name.clone()).source(self.source.clone())
    }
    fn data(&self) -> Result<Map<Profile, Dict>, figment::Error> {
        Ok(Profile::Default.collect(self.dict.clone()))
    }
}

#[allow(clippy::result_large_err)] // figment's own error type; converted once per file load
fn to_dict(table: &toml::Table) -> Result<Dict, figment::Error> {
    FValue::serialize(table)?
        .into_dict()
        .ok_or_else(|| figment::Error::from("a TOML document is not a table".to_string()))
}

struct FileLayer {
    path: PathBuf,
    table: toml::Table,
}

#[derive(Default)]
struct Loader {
    layers: Vec<FileLayer>,
    sources: BTreeMap<PathBuf, SourceFile>,
    loaded: BTreeSet<PathBuf>,
    stack: Vec<(PathBuf, PathBuf)>,
}

impl Loader {
    /// Loads `display` after its parents (depth first, in `extends` order). A file reached twice
    /// (a diamond) is merged once, at its first position.
    fn load_file(&mut self, display: PathBuf, from: Option<Location>) -> Result<(), ConfigError> {
        let at = |d: Diagnostic| match &from {
            Some(l) => d.at(l.clone()),
            None => d.at(Location::of(Origin::File(display.clone()))),
        };
        let canonical = fs::canonicalize(&display).map_err(|e| {
            at(Diagnostic::new(format!(
                "cannot open `{}`: {e}",
                display.display()
            )))
        })?;
        if let Some(pos) = self.stack.iter().position(|(c, _)| *c == canonical) {
            let mut chain: Vec<String> = self.stack[pos..]
                .iter()
                .map(|(_, d)| d.display().to_string())
                .collect();
            chain.push(display.display().to_string());
            let d = Diagnostic::new("`extends` cycle")
                .key("extends")
                .detail(format!("cycle: {}", chain.join(" -> ")));
            return Err(at(d).into());
        }
        if self.loaded.contains(&canonical) {
            return Ok(());
        }
        let text = fs::read_to_string(&display).map_err(|e| {
            at(Diagnostic::new(format!(
                "cannot read `{}`: {e}",
                display.display()
            )))
        })?;
        let source = SourceFile::parse(&display, text.clone()).map_err(|(msg, loc)| {
            Diagnostic::new(format!("TOML syntax error: {}", first_line(&msg)))
                .at(loc)
                .detail(msg)
        })?;
        let mut table: toml::Table = toml::from_str(&text).map_err(|e| {
            let loc = match e.span() {
                Some(span) => location_in(&display, &text, span),
                None => Location::of(Origin::File(display.clone())),
            };
            Diagnostic::new(format!("TOML error: {}", first_line(e.message()))).at(loc)
        })?;

        let mut parents: Vec<(PathBuf, Location)> = Vec::new();
        if let Some(ext) = table.remove("extends") {
            let here = |segs: &[&str]| {
                let segs: Vec<String> = segs.iter().map(|s| s.to_string()).collect();
                source
                    .locate(&segs, Part::Value)
                    .unwrap_or_else(|| Location::of(Origin::File(display.clone())))
            };
            let entries: Vec<(String, Location)> = match ext {
                toml::Value::String(s) => vec![(s, here(&["extends"]))],
                toml::Value::Array(items) => {
                    let mut v = Vec::new();
                    for (i, item) in items.into_iter().enumerate() {
                        let idx = i.to_string();
                        match item {
                            toml::Value::String(s) => v.push((s, here(&["extends", &idx]))),
                            other => {
                                return Err(Diagnostic::new("wrong type in `extends`")
                                    .key(format!("extends.{i}"))
                                    .at(here(&["extends", &idx]))
                                    .detail(format!(
                                        "expected a file path string, found {}",
                                        other.type_str()
                                    ))
                                    .into())
                            }
                        }
                    }
                    v
                }
                other => {
                    return Err(Diagnostic::new("wrong type for `extends`")
                        .key("extends")
                        .at(here(&["extends"]))
                        .detail(format!(
                            "expected an array of file paths, found {}",
                            other.type_str()
                        ))
                        .into())
                }
            };
            let dir = display.parent().map(Path::to_path_buf).unwrap_or_default();
            for (rel, loc) in entries {
                let target = normalize(&dir.join(&rel));
                if !target.is_file() {
                    return Err(
                        Diagnostic::new(format!("`extends` target `{rel}` not found"))
                            .key("extends")
                            .at(loc)
                            .detail(format!(
                                "looked for `{}` (paths are relative to the declaring file)",
                                target.display()
                            ))
                            .into(),
                    );
                }
                parents.push((target, loc));
            }
        }

        self.stack.push((canonical.clone(), display.clone()));
        for (target, loc) in parents {
            self.load_file(target, Some(loc))?;
        }
        self.stack.pop();
        self.loaded.insert(canonical);
        self.layers.push(FileLayer {
            path: display.clone(),
            table,
        });
        self.sources.insert(display, source);
        Ok(())
    }
}

fn first_line(s: &str) -> &str {
    s.lines().next().unwrap_or(s).trim()
}

/// Lexically removes `.` and `x/..` so paths read as the user would write them.
fn normalize(path: &Path) -> PathBuf {
    let mut out: Vec<Component> = Vec::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => match out.last() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                _ => out.push(c),
            },
            other => out.push(other),
        }
    }
    if out.is_empty() {
        PathBuf::from(".")
    } else {
        out.iter().collect()
    }
}

/// Parses one `--set a.b=value` argument: TOML value syntax, bare words taken as strings.
#[allow(clippy::result_large_err)] // a Diagnostic carries the source line; errors are rare and cold
pub fn parse_set(arg: &str) -> Result<(Vec<String>, toml::Value), Diagnostic> {
    let bad = |why: String| {
        Diagnostic::new(format!("bad --set `{arg}`"))
            .at(Location::of(Origin::Set(arg.to_string())))
            .detail(why)
    };
    let Some((key, value)) = arg.split_once('=') else {
        return Err(bad(
            "expected KEY=VALUE, e.g. network.hidden=[512, 512]".into()
        ));
    };
    let key = key.trim();
    let segs: Vec<String> = key.split('.').map(str::to_string).collect();
    for s in &segs {
        if s.is_empty()
            || !s
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(bad(format!(
                "`{key}` is not a dotted key path (letters, digits, `_`, `-` separated by `.`)"
            )));
        }
        if s.chars().all(|c| c.is_ascii_digit()) {
            return Err(bad(format!(
                "`{key}` indexes an array; set the whole array instead"
            )));
        }
    }
    if segs[0] == "extends" {
        return Err(bad("`extends` can only be given in a file".into()));
    }
    let value = value.trim();
    if value.is_empty() {
        return Err(bad("missing value after `=`".into()));
    }
    if value.contains('\n') {
        return Err(bad("the value spans several lines".into()));
    }
    match toml::from_str::<toml::Table>(&format!("v = {value}")) {
        Ok(mut t) => match t.remove("v") {
            Some(v) if t.is_empty() => Ok((segs, v)),
            _ => Err(bad(format!("`{value}` is not a single TOML value"))),
        },
        Err(e) => {
            if value
                .chars()
                .all(|c| c.is_alphanumeric() || "_-./:+".contains(c))
            {
                Ok((segs, toml::Value::String(value.to_string())))
            } else {
                Err(bad(format!(
                    "`{value}` is not a TOML value: {}",
                    first_line(e.message())
                )))
            }
        }
    }
}

struct Ctx<'a> {
    fig: &'a Figment,
    root: Option<&'a FValue>,
    sources: &'a BTreeMap<PathBuf, SourceFile>,
}

impl Ctx<'_> {
    /// Origin of the deepest existing value along `path`.
    fn origin(&self, path: &[String]) -> Origin {
        let Some(mut cur) = self.root else {
            return Origin::Default;
        };
        let mut tag = None;
        for s in path {
            let next = match cur {
                FValue::Dict(_, d) => d.get(s),
                FValue::Array(_, a) => s.parse::<usize>().ok().and_then(|i| a.get(i)),
                _ => None,
            };
            let Some(n) = next else { break };
            tag = Some(n.tag());
            cur = n;
        }
        let meta = tag.and_then(|t| self.fig.get_metadata(t));
        match meta.and_then(|m| m.source.clone()) {
            Some(Source::File(p)) => Origin::File(p),
            Some(Source::Custom(arg)) => Origin::Set(arg),
            _ => Origin::Default,
        }
    }

    fn locate(&self, path: &[String], part: Part) -> Location {
        let origin = self.origin(path);
        match &origin {
            Origin::File(p) => self
                .sources
                .get(p)
                .and_then(|s| s.locate(path, part))
                .unwrap_or_else(|| Location::of(origin.clone())),
            _ => Location::of(origin),
        }
    }

    fn record(&self, v: &FValue, path: &mut Vec<String>, out: &mut BTreeMap<String, Location>) {
        match v {
            FValue::Dict(_, d) => {
                for (k, child) in d {
                    path.push(k.clone());
                    self.record(child, path, out);
                    path.pop();
                }
            }
            FValue::Array(_, items) if items.iter().any(|i| matches!(i, FValue::Dict(..))) => {
                for (i, child) in items.iter().enumerate() {
                    path.push(i.to_string());
                    let mut sub = BTreeMap::new();
                    self.record(child, path, &mut sub);
                    path.pop();
                    // Named elements (`[[eval]] name = "g"`) are also reachable as `eval.g.*`.
                    if let Some(name) = child.find_ref("name").and_then(|n| n.as_str()) {
                        let by_index = format!(
                            "{}.",
                            path.iter()
                                .chain([&i.to_string()])
                                .cloned()
                                .collect::<Vec<_>>()
                                .join(".")
                        );
                        let by_name = format!(
                            "{}.",
                            path.iter()
                                .chain([&name.to_string()])
                                .cloned()
                                .collect::<Vec<_>>()
                                .join(".")
                        );
                        for (k, loc) in &sub {
                            if let Some(rest) = k.strip_prefix(&by_index) {
                                out.insert(format!("{by_name}{rest}"), loc.clone());
                            }
                        }
                    }
                    out.extend(sub);
                }
            }
            _ => {
                out.insert(path.join("."), self.locate(path, Part::Value));
            }
        }
    }

    fn figment_diagnostic(&self, e: figment::Error) -> Diagnostic {
        let mut path = e.path.clone();
        let dotted = |p: &[String]| p.join(".");
        match &e.kind {
            Kind::UnknownField(field, expected) => {
                if path.last() != Some(field) {
                    path.push(field.clone());
                }
                let key = dotted(&path);
                let mut d = Diagnostic::new(format!("unknown key `{key}`"))
                    .key(key)
                    .at(self.locate(&path, Part::Key))
                    .detail(format!("expected one of: {}", expected.join(", ")));
                if let Some(s) = closest(field, expected) {
                    d = d.help(format!("did you mean `{s}`?"));
                }
                d
            }
            Kind::UnknownVariant(found, expected) => {
                let key = dotted(&path);
                let mut d = Diagnostic::new(format!("invalid value for `{key}`"))
                    .key(key)
                    .at(self.locate(&path, Part::Value))
                    .detail(format!(
                        "expected one of: {}; found `{found}`",
                        expected.join(", ")
                    ));
                if let Some(s) = closest(found, expected) {
                    d = d.help(format!("did you mean `{s}`?"));
                }
                d
            }
            Kind::MissingField(name) => {
                let key = if path.is_empty() {
                    name.to_string()
                } else {
                    format!("{}.{name}", dotted(&path))
                };
                Diagnostic::new(format!("missing key `{key}`"))
                    .key(key)
                    .at(self.locate(&path, Part::Key))
                    .detail("this key has no default and must be given")
            }
            Kind::InvalidType(actual, expected) => {
                let key = dotted(&path);
                Diagnostic::new(format!("wrong type for `{key}`"))
                    .key(key)
                    .at(self.locate(&path, Part::Value))
                    .detail(format!("expected {expected}, found {actual}"))
            }
            Kind::InvalidLength(n, expected) => {
                let key = dotted(&path);
                Diagnostic::new(format!("wrong length for `{key}`"))
                    .key(key)
                    .at(self.locate(&path, Part::Value))
                    .detail(format!("expected {expected}, found {n} elements"))
            }
            other => {
                let key = dotted(&path);
                Diagnostic::new(format!("invalid value for `{key}`"))
                    .key(key)
                    .at(self.locate(&path, Part::Value))
                    .detail(other.to_string())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_values_parse_as_toml_with_bare_word_fallback() {
        let (k, v) = parse_set("network.hidden=[512, 512]").unwrap();
        assert_eq!(k, vec!["network", "hidden"]);
        assert_eq!(
            v,
            toml::Value::Array(vec![toml::Value::Integer(512), toml::Value::Integer(512)])
        );
        assert_eq!(
            parse_set("robot.name=bolt").unwrap().1,
            toml::Value::String("bolt".into())
        );
        assert_eq!(
            parse_set("train.lr=1e-4").unwrap().1,
            toml::Value::Float(1e-4)
        );
        assert!(parse_set("network.hidden=[512,").is_err());
        assert!(parse_set("novalue").is_err());
        assert!(parse_set("a..b=1").is_err());
        assert!(parse_set("eval.0.name=x").is_err());
    }

    #[test]
    fn normalize_is_lexical() {
        assert_eq!(
            normalize(Path::new("experiments/ablations/../base.toml")),
            PathBuf::from("experiments/base.toml")
        );
        assert_eq!(
            normalize(Path::new("./a/./b.toml")),
            PathBuf::from("a/b.toml")
        );
    }
}
