//! Maps a key path to file:line:col by re-parsing the TOML file with toml_edit (which keeps
//! spans), so every error can show the offending source line.

use std::ops::Range;
use std::path::{Path, PathBuf};

use toml_edit::{ImDocument, Item, Table, Value};

use super::error::{Location, Origin};

/// A parsed configuration file that can answer "where is key a.b.c?".
#[derive(Debug)]
pub struct SourceFile {
    /// Path as displayed to the user.
    pub path: PathBuf,
    text: String,
    doc: ImDocument<String>,
}

/// Which part of a `key = value` pair a location should point at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// The key (unknown keys).
    Key,
    /// The value (type and range errors).
    Value,
}

enum Node<'a> {
    Item(&'a Item),
    Table(&'a Table),
    Value(&'a Value),
}

impl SourceFile {
    /// Parses `text` read from `path`; a syntax error comes back with its location.
    pub fn parse(path: &Path, text: String) -> Result<Self, (String, Location)> {
        match ImDocument::parse(text.clone()) {
            Ok(doc) => Ok(Self {
                path: path.to_path_buf(),
                text,
                doc,
            }),
            Err(e) => {
                let span = e.span().unwrap_or(0..0);
                let loc = location_in(path, &text, span);
                let msg = e.message().trim().to_string();
                Err((msg, loc))
            }
        }
    }

    /// The root table.
    pub fn table(&self) -> &Table {
        self.doc.as_table()
    }

    /// The location of `path` (or of its deepest existing ancestor) in this file.
    pub fn locate(&self, path: &[String], part: Part) -> Option<Location> {
        let mut node = Node::Table(self.doc.as_table());
        let mut best: Option<Range<usize>> = None;
        for seg in path {
            let (key_span, next): (Option<Range<usize>>, Option<Node>) = match node {
                Node::Item(Item::Table(t)) | Node::Table(t) => match t.get_key_value(seg) {
                    Some((k, it)) => (k.span().or_else(|| it.span()), Some(Node::Item(it))),
                    None => (None, None),
                },
                Node::Item(Item::ArrayOfTables(a)) => {
                    match seg.parse::<usize>().ok().and_then(|i| a.get(i)) {
                        Some(t) => (t.span(), Some(Node::Table(t))),
                        None => (None, None),
                    }
                }
                Node::Item(Item::Value(v)) | Node::Value(v) => match v {
                    Value::InlineTable(t) => match t.get_key_value(seg) {
                        Some((k, it)) => (k.span().or_else(|| it.span()), Some(Node::Item(it))),
                        None => (None, None),
                    },
                    Value::Array(a) => match seg.parse::<usize>().ok().and_then(|i| a.get(i)) {
                        Some(v) => (v.span(), Some(Node::Value(v))),
                        None => (None, None),
                    },
                    _ => (None, None),
                },
                Node::Item(Item::None) => (None, None),
            };
            let Some(next) = next else { break };
            if key_span.is_some() {
                best = key_span;
            }
            if part == Part::Value {
                let value_span = match &next {
                    Node::Item(Item::Value(v)) => v.span(),
                    Node::Value(v) => v.span(),
                    _ => None,
                };
                if value_span.is_some() {
                    best = value_span;
                }
            }
            node = next;
        }
        best.map(|span| location_in(&self.path, &self.text, span))
    }
}

/// Converts a byte span of `text` into a line/column location with the line's text.
pub fn location_in(path: &Path, text: &str, span: Range<usize>) -> Location {
    let mut start = span.start.min(text.len());
    while !text.is_char_boundary(start) {
        start -= 1;
    }
    let mut end = span.end.min(text.len()).max(start);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let line_start = text[..start].rfind('\n').map(|i| i + 1).unwrap_or(0);
    let line_end = text[start..]
        .find('\n')
        .map(|i| start + i)
        .unwrap_or(text.len());
    let line_no = text[..start].matches('\n').count() + 1;
    let column = text[line_start..start].chars().count() + 1;
    let source_line = text[line_start..line_end]
        .trim_end_matches('\r')
        .to_string();
    let width = text[start..end.clamp(start, line_end)]
        .chars()
        .count()
        .max(1);
    Location {
        origin: Origin::File(path.to_path_buf()),
        line: Some(line_no),
        column: Some(column),
        width,
        source_line: Some(source_line),
    }
}
