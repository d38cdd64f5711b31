//! The house's size rule (src/lib.rs): no file in `src/` over
//! 400 lines and no function over 80, outside test modules. A file's
//! lines are counted up to its `#[cfg(test)]` module; a function runs from
//! its `fn` line to the closing brace at the same indent.

use std::path::{Path, PathBuf};

/// The most lines a source file may hold before its test module.
const FILE_LINES: usize = 400;
/// The most lines one function may span, signature to closing brace.
const FN_LINES: usize = 80;

/// Every `.rs` file under `dir`.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The lines of `text` before its test module.
fn code_lines(text: &str) -> Vec<&str> {
    text.lines()
        .take_while(|line| line.trim_end() != "#[cfg(test)]")
        .collect()
}

/// Whether `line` opens a function item (not a call, not a pointer type).
fn opens_fn(line: &str) -> bool {
    let mut rest = line.trim_start();
    for prefix in [
        "pub(crate) ",
        "pub(super) ",
        "pub ",
        "const ",
        "async ",
        "unsafe ",
        "extern \"C\" ",
    ] {
        if let Some(r) = rest.strip_prefix(prefix) {
            rest = r;
        }
    }
    rest.starts_with("fn ")
}

/// `(first line, length)` of each function in `lines` with a body that
/// spans more than one line. 1-based line numbers.
fn functions(lines: &[&str]) -> Vec<(usize, usize)> {
    let mut found = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        if !opens_fn(line) {
            continue;
        }
        let indent = line.len() - line.trim_start().len();
        let close = format!("{}}}", " ".repeat(indent));
        // A declaration without a body (a trait's) ends in `;` before any `{`.
        let head: String = lines[i..]
            .iter()
            .take_while(|l| !l.contains('{'))
            .copied()
            .collect();
        if head.trim_end().ends_with(';') {
            continue;
        }
        if let Some(end) = lines[i..].iter().position(|l| l.trim_end() == close) {
            found.push((i + 1, end + 1));
        }
    }
    found
}

#[test]
fn no_file_or_function_is_over_the_limits() {
    let mut files = Vec::new();
    sources(Path::new("src"), &mut files);
    files.sort();
    let mut over = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        let lines = code_lines(&text);
        if lines.len() > FILE_LINES {
            over.push(format!("{}: {} lines", path.display(), lines.len()));
        }
        for (line, length) in functions(&lines) {
            if length > FN_LINES {
                over.push(format!(
                    "{}:{line}: a function of {length} lines",
                    path.display()
                ));
            }
        }
    }
    assert!(
        over.is_empty(),
        "over {FILE_LINES} lines a file or {FN_LINES} a function:\n{}",
        over.join("\n")
    );
}

#[test]
fn the_counter_measures_functions_and_skips_tests() {
    let text = "fn a() {\n    x();\n}\n    pub fn b(\n        y: u8,\n    ) -> u8 {\n        y\n    }\nfn c();\nlet f = |x| x;\n#[cfg(test)]\nmod tests {\n fn t() {\n }\n}\n";
    let lines = code_lines(text);
    assert_eq!(lines.len(), 10);
    assert_eq!(functions(&lines), vec![(1, 3), (4, 5)]);
}
