//! Every relative link in the README, `docs/` and the results page resolves
//! to a file or folder inside the repository, and no document names a path
//! outside it.

use std::path::{Component, Path, PathBuf};

fn documents(root: &Path) -> Vec<PathBuf> {
    let mut docs = vec![root.join("README.md"), root.join("results/README.md")];
    for e in std::fs::read_dir(root.join("docs")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "md") {
            docs.push(p);
        }
    }
    docs
}

/// The targets of `[text](target)` links in `md`, without `#anchors`.
fn links(md: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = md;
    while let Some(i) = rest.find("](") {
        rest = &rest[i + 2..];
        if let Some(j) = rest.find(')') {
            let target = rest[..j].split('#').next().unwrap_or("").trim();
            if !target.is_empty() {
                out.push(target.to_string());
            }
            rest = &rest[j..];
        }
    }
    out
}

/// `p` with `.` and `..` resolved lexically; `None` when it climbs above
/// its start.
fn normal(p: &Path) -> Option<PathBuf> {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::ParentDir => {
                if !out.pop() {
                    return None;
                }
            }
            Component::CurDir => {}
            Component::Normal(s) => out.push(s),
            _ => return None,
        }
    }
    Some(out)
}

#[test]
fn every_relative_link_resolves_inside_the_repository() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut checked = 0;
    for doc in documents(root) {
        let text = std::fs::read_to_string(&doc).unwrap();
        let dir = doc.parent().unwrap().strip_prefix(root).unwrap();
        for target in links(&text) {
            if target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            let rel = normal(&dir.join(&target))
                .unwrap_or_else(|| panic!("{}: {target} leaves the repository", doc.display()));
            assert!(
                root.join(&rel).exists(),
                "{}: link {target} does not resolve",
                doc.display()
            );
            checked += 1;
        }
        assert_names_nothing_outside(&doc, &text);
    }
    assert!(checked >= 10, "only {checked} links checked");
}

/// Names of files that live outside the repository (the team's brief).
const OUTSIDE: [&str; 5] = [
    "../shared",
    "shared/spec",
    "shared/notes",
    "MODEL.md",
    "ROS.md",
];

fn assert_names_nothing_outside(file: &Path, text: &str) {
    for outside in OUTSIDE {
        assert!(
            !text.contains(outside),
            "{}: names {outside}, outside the repository",
            file.display()
        );
    }
}

/// Every file under `dir`, recursively.
fn files_under(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files_under(&p, out);
        } else {
            out.push(p);
        }
    }
}

#[test]
fn no_source_or_script_names_a_file_outside_the_repository() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in [
        "src", "tests", "benches", "examples", "bringup", "msg", ".ci",
    ] {
        files_under(&root.join(dir), &mut files);
    }
    // This file names them to look for them.
    files.retain(|f| !f.ends_with("tests/docs_links.rs"));
    assert!(files.len() > 50, "only {} files found", files.len());
    for f in files {
        if let Ok(text) = std::fs::read_to_string(&f) {
            assert_names_nothing_outside(&f, &text);
        }
    }
}

#[test]
fn the_link_parser_finds_targets_and_climbing_links_are_caught() {
    assert_eq!(
        links("see [a](docs/a.md#x) and [b](../b.md) and `[c]`"),
        vec!["docs/a.md", "../b.md"]
    );
    assert_eq!(
        normal(Path::new("docs/../README.md")),
        Some(PathBuf::from("README.md"))
    );
    assert_eq!(normal(Path::new("../x")), None);
}
