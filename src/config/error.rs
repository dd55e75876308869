//! Configuration errors rendered cargo-style: title, `--> file:line:col`, the source line, help.

use std::fmt;
use std::path::PathBuf;

/// Where a configuration value or error comes from.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum Origin {
    /// A TOML file (path as the user would type it).
    File(PathBuf),
    /// A `--set key=value` argument (the whole argument).
    Set(String),
    /// The schema's documented default.
    Default,
}

/// A point in a configuration source, with the source line when it is a file.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Location {
    /// The file or argument.
    pub origin: Origin,
    /// 1-based line (files only).
    pub line: Option<usize>,
    /// 1-based column (files only).
    pub column: Option<usize>,
    /// Width of the span to underline.
    pub width: usize,
    /// The text of the line.
    pub source_line: Option<String>,
}

impl Location {
    /// A location with no line information.
    pub fn of(origin: Origin) -> Self {
        Self {
            origin,
            line: None,
            column: None,
            width: 1,
            source_line: None,
        }
    }
}

impl fmt::Display for Location {
    /// `file:line` (or `--set k=v`, or `default`), the short form used by `plan` and `diff`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.origin {
            Origin::File(p) => match self.line {
                Some(l) => write!(f, "{}:{l}", p.display()),
                None => write!(f, "{}", p.display()),
            },
            Origin::Set(arg) => write!(f, "--set {arg}"),
            Origin::Default => f.write_str("default"),
        }
    }
}

/// One configuration problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    /// Headline, e.g. "unknown key `network.hiden`".
    pub title: String,
    /// Dotted key path involved, if any.
    pub key: Option<String>,
    /// Where it is.
    pub location: Option<Location>,
    /// Expected / found explanation.
    pub detail: Option<String>,
    /// Suggestion, e.g. "did you mean `hidden`?".
    pub help: Option<String>,
}

impl Diagnostic {
    /// A diagnostic with just a title.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            key: None,
            location: None,
            detail: None,
            help: None,
        }
    }
    /// Sets the key path.
    pub fn key(mut self, key: impl Into<String>) -> Self {
        self.key = Some(key.into());
        self
    }
    /// Sets the location.
    pub fn at(mut self, loc: Location) -> Self {
        self.location = Some(loc);
        self
    }
    /// Sets the detail line.
    pub fn detail(mut self, d: impl Into<String>) -> Self {
        self.detail = Some(d.into());
        self
    }
    /// Sets the help line.
    pub fn help(mut self, h: impl Into<String>) -> Self {
        self.help = Some(h.into());
        self
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "error: {}", self.title)?;
        if let Some(loc) = &self.location {
            match (&loc.origin, loc.line) {
                (Origin::File(p), Some(line)) => {
                    let col = loc.column.unwrap_or(1);
                    writeln!(f, "  --> {}:{line}:{col}", p.display())?;
                    if let Some(src) = &loc.source_line {
                        let gutter = line.to_string().len();
                        let pad = " ".repeat(gutter);
                        writeln!(f, " {pad} |")?;
                        writeln!(f, " {line} | {src}")?;
                        let caret_pad = " ".repeat(col.saturating_sub(1));
                        writeln!(f, " {pad} | {caret_pad}{}", "^".repeat(loc.width.max(1)))?;
                    }
                }
                _ => writeln!(f, "  --> {loc}")?,
            }
        }
        if let Some(key) = &self.key {
            writeln!(f, "   = key: {key}")?;
        }
        if let Some(d) = &self.detail {
            writeln!(f, "   = {d}")?;
        }
        if let Some(h) = &self.help {
            writeln!(f, "   = help: {h}")?;
        }
        Ok(())
    }
}

/// Every problem found while resolving an experiment (at least one).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct ConfigError {
    /// The problems, in source order where known.
    pub diagnostics: Vec<Diagnostic>,
}

impl ConfigError {
    /// An error with one diagnostic.
    pub fn one(d: Diagnostic) -> Self {
        Self {
            diagnostics: vec![d],
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.diagnostics.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{d}")?;
        }
        Ok(())
    }
}

impl From<Diagnostic> for ConfigError {
    fn from(d: Diagnostic) -> Self {
        Self::one(d)
    }
}
