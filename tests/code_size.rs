//! Files and functions a reader can take in at once: no source file past 600 lines, no function
//! past 80 (`src/`, `tests/`, `build.rs`). The lengths come from a small Rust scanner that skips
//! comments, strings and character literals, so a brace inside one does not end a function.

use std::path::{Path, PathBuf};

const MAX_FILE_LINES: usize = 600;
const MAX_FUNCTION_LINES: usize = 80;

/// A function's name, its first line (from 1) and its length in lines, `fn` to closing brace.
#[derive(Debug, PartialEq)]
struct Function {
    name: String,
    line: usize,
    lines: usize,
}

/// `text` with every comment, string and character literal blanked (newlines kept), so that
/// the braces and `fn`s left are the code's.
fn code_only(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < chars.len() {
        let (c, next) = (chars[i], chars.get(i + 1).copied());
        let end = match c {
            '/' if next == Some('/') => Some(
                (i..chars.len())
                    .find(|&j| chars[j] == '\n')
                    .unwrap_or(chars.len()),
            ),
            '/' if next == Some('*') => Some(block_comment_end(&chars, i)),
            '"' => Some(string_end(&chars, i)),
            'r' if raw_start(&chars, i) => Some(string_end(&chars, i)),
            '\'' => char_literal_end(&chars, i),
            _ => None,
        };
        match end {
            Some(end) => {
                out.extend(
                    chars[i..end]
                        .iter()
                        .map(|&c| if c == '\n' { c } else { ' ' }),
                );
                i = end;
            }
            None => {
                out.push(c);
                i += 1;
            }
        }
    }
    out
}

/// Whether `r` at `i` opens a raw string (`r"`, `r#"`) rather than ending an identifier.
fn raw_start(chars: &[char], i: usize) -> bool {
    let after_ident = i > 0 && (chars[i - 1].is_alphanumeric() || chars[i - 1] == '_');
    let hashes = chars[i + 1..].iter().take_while(|&&c| c == '#').count();
    !after_ident && chars.get(i + 1 + hashes) == Some(&'"')
}

fn block_comment_end(chars: &[char], start: usize) -> usize {
    let (mut depth, mut i) = (0, start);
    while i + 1 < chars.len() {
        match (chars[i], chars[i + 1]) {
            ('/', '*') => (depth, i) = (depth + 1, i + 2),
            ('*', '/') => {
                (depth, i) = (depth - 1, i + 2);
                if depth == 0 {
                    return i;
                }
            }
            _ => i += 1,
        }
    }
    chars.len()
}

/// The end of the string opening at `start`: plain (with escapes) or raw (`r#"…"#`).
fn string_end(chars: &[char], start: usize) -> usize {
    if chars[start] == 'r' {
        let hashes = chars[start + 1..].iter().take_while(|&&c| c == '#').count();
        let mut i = start + 2 + hashes;
        while i < chars.len() {
            if chars[i] == '"'
                && chars[i + 1..]
                    .iter()
                    .take(hashes)
                    .filter(|&&c| c == '#')
                    .count()
                    == hashes
            {
                return i + 1 + hashes;
            }
            i += 1;
        }
        return chars.len();
    }
    let mut i = start + 1;
    while i < chars.len() {
        match chars[i] {
            '\\' => i += 2,
            '"' => return i + 1,
            _ => i += 1,
        }
    }
    chars.len()
}

/// The end of a character literal opening at `start` (`'x'`, `'\n'`, `'\u{7f}'`); `None` for a
/// lifetime or a label (`'a`).
fn char_literal_end(chars: &[char], start: usize) -> Option<usize> {
    match chars.get(start + 1)? {
        '\\' => (start + 2..chars.len().min(start + 12))
            .find(|&j| chars[j] == '\'')
            .map(|j| j + 1),
        _ => (chars.get(start + 2) == Some(&'\'')).then_some(start + 3),
    }
}

/// Every function with a body in `text`, found in its code (see [`code_only`]).
fn functions(text: &str) -> Vec<Function> {
    let code = code_only(text);
    let bytes = code.as_bytes();
    let line_of = |at: usize| code[..at].matches('\n').count() + 1;
    let mut found = Vec::new();
    let mut from = 0;
    while let Some(offset) = code[from..].find("fn ") {
        let at = from + offset;
        from = at + 3;
        let word_start =
            at == 0 || !(bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_');
        let name: String = code[at + 3..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        if !word_start || name.is_empty() {
            continue;
        }
        // The body's brace, or the `;` of a declaration, outside the signature's brackets
        // (`-> [T; 8]`).
        let mut nesting = 0i32;
        let Some(open) = (at..bytes.len()).find(|&i| {
            match bytes[i] {
                b'(' | b'[' => nesting += 1,
                b')' | b']' => nesting -= 1,
                _ => {}
            }
            nesting == 0 && matches!(bytes[i], b'{' | b';')
        }) else {
            continue;
        };
        if bytes[open] == b';' {
            continue;
        }
        let mut depth = 0;
        let close = (open..bytes.len()).find(|&i| {
            match bytes[i] {
                b'{' => depth += 1,
                b'}' => depth -= 1,
                _ => {}
            }
            depth == 0
        });
        if let Some(close) = close {
            found.push(Function {
                name,
                line: line_of(at),
                lines: line_of(close) - line_of(at) + 1,
            });
        }
    }
    found
}

/// The Rust files of `src/` and `tests/`, and `build.rs`.
fn sources() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![root.join("build.rs")];
    let mut stack = vec![root.join("src"), root.join("tests"), root.join("web/src")];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

#[test]
fn no_file_past_600_lines_and_no_function_past_80() {
    let mut long = Vec::new();
    for path in sources() {
        let text = std::fs::read_to_string(&path).unwrap();
        let name = path
            .strip_prefix(env!("CARGO_MANIFEST_DIR"))
            .unwrap()
            .display()
            .to_string();
        let lines = text.lines().count();
        if lines > MAX_FILE_LINES {
            long.push(format!("{name}: {lines} lines"));
        }
        for f in functions(&text) {
            if f.lines > MAX_FUNCTION_LINES {
                long.push(format!(
                    "{name}:{}: fn {} is {} lines",
                    f.line, f.name, f.lines
                ));
            }
        }
    }
    assert!(
        long.is_empty(),
        "too long to read at once:\n{}",
        long.join("\n")
    );
}

/// The scanner must see what it measures: a function of 81 lines is caught, and braces,
/// `fn`s and quotes inside comments, strings and character literals neither end nor start one.
#[test]
fn the_scanner_measures_functions_past_their_tricky_tokens() {
    let body = "    let x = 1;\n".repeat(79);
    let long = format!("fn long() {{\n{body}}}\n");
    assert_eq!(
        functions(&long),
        vec![Function {
            name: "long".into(),
            line: 1,
            lines: 81
        }]
    );
    let tricky = r####"
fn outer<'a>(s: &'a str) -> usize {
    // a comment with } and fn fake() {
    let a = "}}} \" fn inside() {";
    let b = r#"raw } "quoted" {"#;
    let c = '}';
    let d = '\'';
    /* block { /* nested } */ } */
    'label: loop {
        break 'label;
    }
    s.len()
}
fn after() -> [u8; 2] {
    [0; 2]
}
"####;
    let names: Vec<(String, usize)> = functions(tricky)
        .into_iter()
        .map(|f| (f.name, f.lines))
        .collect();
    assert_eq!(
        names,
        vec![("outer".to_string(), 12), ("after".to_string(), 3)]
    );
}
