//! The house's one-way data flow (src/lib.rs): each module of the library
//! imports only modules below it in [`LAYERS`], so there is no upward
//! arrow and no cycle. Read from the sources: every `crate::NAME` outside
//! comments and test modules.

use std::path::Path;

/// The library's top-level modules, lowest first.
const LAYERS: &[&str] = &[
    "files", "measure", "model", "points", "env", "scenario", "policy", "control", "episode",
    "heldout", "learn", "report", "ros", "cli",
];

/// Every `.rs` file under `dir`.
fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The modules `text` names as `crate::NAME`, outside comments and the
/// test module.
fn imports(text: &str) -> Vec<String> {
    let code = text.split("#[cfg(test)]\nmod tests").next().unwrap_or("");
    let mut found = Vec::new();
    for line in code.lines() {
        let line = line.split("//").next().unwrap_or("");
        let mut rest = line;
        while let Some(i) = rest.find("crate::") {
            rest = &rest[i + "crate::".len()..];
            let name: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            found.push(name);
        }
    }
    found
}

/// The top-level module a source file belongs to (`None`: the crate root).
fn module_of(path: &Path, src: &Path) -> Option<String> {
    let rel = path.strip_prefix(src).ok()?;
    let first = rel.components().next()?.as_os_str().to_str()?;
    let name = first.trim_end_matches(".rs");
    (name != "lib" && name != "main").then(|| name.to_string())
}

#[test]
fn every_import_points_down() {
    let src = Path::new("src");
    let mut files = Vec::new();
    sources(src, &mut files);
    let rank = |m: &str| LAYERS.iter().position(|l| *l == m);
    let mut upward = Vec::new();
    for path in &files {
        let Some(module) = module_of(path, src) else {
            continue;
        };
        let own = rank(&module).unwrap_or_else(|| panic!("{module} is not in LAYERS"));
        let text = std::fs::read_to_string(path).unwrap();
        for used in imports(&text) {
            let Some(r) = rank(&used) else { continue };
            if r > own {
                upward.push(format!("{} uses crate::{used}", path.display()));
            }
        }
    }
    assert!(upward.is_empty(), "upward imports:\n{}", upward.join("\n"));
}

#[test]
fn the_reader_sees_imports_and_skips_comments() {
    let text = "use crate::model::Point;\n// crate::cli in a comment\nfn f() { crate::env::x() }\n#[cfg(test)]\nmod tests {\n use crate::cli;\n}\n";
    assert_eq!(imports(text), vec!["model", "env"]);
}
