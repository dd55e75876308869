//! The text of a source file as its key sees it: comments dropped, whitespace only where two
//! words would otherwise merge, and the trailing commas of vertical lists removed. A comment
//! edit or a `cargo fmt` re-wrap then keeps every key (and every hour of cached experiment)
//! while any change to code, a literal or a name still rekeys. Not normalised: import order
//! and rustfmt's braces around match arms, which rekey as code edits do.

use super::source_graph::{raw_string_start, skip_block_comment, skip_raw_string, skip_string};

/// `text` reduced to what the compiler reads (see the module docs).
pub fn normalized(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    // Whitespace or a comment since the last token, and whether it held a line break.
    let (mut gap, mut newline) = (false, false);
    // A comma waiting to see whether it ends a vertical list.
    let mut comma = false;
    while i < c.len() {
        let ch = c[i];
        if ch.is_whitespace() {
            gap = true;
            newline |= ch == '\n';
            i += 1;
            continue;
        }
        if ch == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
            gap = true;
            continue;
        }
        if ch == '/' && c.get(i + 1) == Some(&'*') {
            i = skip_block_comment(&c, i);
            gap = true;
            continue;
        }
        let end = token_end(&c, i);
        if comma {
            // rustfmt adds and removes the comma before a closing bracket on its own line.
            if !(newline && matches!(ch, ')' | ']' | '}')) {
                out.push(',');
            }
            comma = false;
        } else if gap && out.ends_with(is_word) && is_word(ch) {
            out.push(' ');
        }
        if ch == ',' {
            comma = true;
        } else if ch == '"' || (ch == 'b' && c.get(i + 1) == Some(&'"')) {
            push_string(&mut out, &c[i..end]);
        } else {
            out.extend(&c[i..end]);
        }
        (gap, newline) = (false, false);
        i = end;
    }
    if comma {
        out.push(',');
    }
    out
}

/// Copies a (non-raw) string literal, dropping the whitespace after each `\` line
/// continuation: it is not part of the string, and rustfmt re-indents it.
fn push_string(out: &mut String, lit: &[char]) {
    let mut i = 0;
    while i < lit.len() {
        out.push(lit[i]);
        if lit[i] == '\\' {
            if lit.get(i + 1) == Some(&'\n') {
                out.push('\n');
                i += 2;
                while i < lit.len() && lit[i].is_whitespace() {
                    i += 1;
                }
                continue;
            }
            if let Some(&next) = lit.get(i + 1) {
                out.push(next);
            }
            i += 2;
            continue;
        }
        i += 1;
    }
}

fn is_word(ch: char) -> bool {
    ch.is_alphanumeric() || ch == '_'
}

/// The index after the token starting at `i`: a literal kept whole, a word, or one character.
fn token_end(c: &[char], i: usize) -> usize {
    let ch = c[i];
    if ch == '"' {
        return skip_string(c, i + 1);
    }
    if (ch == 'r' || ch == 'b') && matches!(c.get(i + 1), Some('"') | Some('#') | Some('r')) {
        if let Some((start, hashes)) = raw_string_start(c, i) {
            return skip_raw_string(c, start, hashes);
        }
    }
    if ch == 'b' && c.get(i + 1) == Some(&'"') {
        return skip_string(c, i + 2);
    }
    if ch == '\'' {
        if c.get(i + 1) == Some(&'\\') {
            let mut j = i + 2;
            while j < c.len() && c[j] != '\'' {
                j += 1;
            }
            return (j + 1).min(c.len());
        }
        if c.get(i + 2) == Some(&'\'') {
            return i + 3;
        }
        // A lifetime's quote; its name is the next word.
        return i + 1;
    }
    if is_word(ch) {
        let mut j = i;
        while j < c.len() && is_word(c[j]) {
            j += 1;
        }
        return j;
    }
    i + 1
}

#[cfg(test)]
mod tests {
    use super::normalized;

    #[test]
    fn comments_and_rewraps_do_not_count() {
        let a = "/// Doc.\nfn f(a: u8, b: u8) -> u8 { g(a, b) } // why\n";
        let b = "//! Module.\n/* block /* nested */ */\nfn f(\n    a: u8,\n    b: u8,\n) -> u8 {\n    g(\n        a, b,\n    )\n}\n";
        assert_eq!(normalized(a), normalized(b));
        assert_eq!(normalized(a), "fn f(a:u8,b:u8)->u8{g(a,b)}");
    }

    #[test]
    fn code_literals_and_names_count() {
        let base = normalized("let x = f(1, \"a  b\", 'c');");
        for edit in [
            "let x = f(2, \"a  b\", 'c');",
            "let x = f(1, \"a b\", 'c');",
            "let x = f(1, \"a  b\", 'd');",
            "let y = f(1, \"a  b\", 'c');",
            "let x = f(1, \"a  b\", 'c',);",
            "let x = f(1, \"a  b\");",
            "let x = f (1, \"a  b\", 'c'); let z = 0;",
        ] {
            assert_ne!(normalized(edit), base, "{edit}");
        }
        // Whitespace and comments inside literals are code.
        assert_ne!(normalized("s(\"// x\")"), normalized("s(\"\")"));
        assert_ne!(normalized("r#\"a  b\"#"), normalized("r#\"a b\"#"));
        // ... except the indentation after a line continuation, which is not in the string.
        assert_eq!(
            normalized("f(\"a \\\n    b\\\"\")"),
            normalized("f(\n  \"a \\\n b\\\"\",\n)")
        );
        assert_ne!(normalized("\"a \\\n b\""), normalized("\"a \\\n c\""));
        // Words stay apart; a one-element tuple keeps its comma.
        assert_eq!(normalized("pub   fn\n x()"), "pub fn x()");
        assert_eq!(normalized("(a,)"), "(a,)");
        assert_eq!(normalized("fn f<'a>(x: &'a T)"), "fn f<'a>(x:&'a T)");
    }
}
