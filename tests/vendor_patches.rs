//! `vendor/NAME` is the published crate, cut to what the build compiles,
//! plus `vendor/patches/NAME.diff` (vendor/README.md). For each vendored
//! crate the published `.crate` is taken from cargo's registry cache
//! (fetched with `cargo fetch` when it is not there yet), unpacked, patched
//! with `git apply`, and every file of `vendor/NAME` must equal the patched
//! file of the same path.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The vendored crates and their published versions (Cargo.lock's).
const CRATES: &[(&str, &str)] = &[("rustdds", "0.15.1"), ("ros2-client", "0.12.1")];

/// cargo's home: `CARGO_HOME`, else `~/.cargo`.
fn cargo_home() -> PathBuf {
    std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(std::env::var_os("HOME").expect("HOME")).join(".cargo"))
}

/// The `.crate` of `name` `version` in the registry cache, if there.
fn cached(name: &str, version: &str) -> Option<PathBuf> {
    let cache = cargo_home().join("registry").join("cache");
    let file = format!("{name}-{version}.crate");
    std::fs::read_dir(cache)
        .ok()?
        .flatten()
        .map(|d| d.path().join(&file))
        .find(|p| p.is_file())
}

/// The published `.crate`, fetched into the cache through a throw-away
/// project that depends on it (ours patches it away, so ours never fetches
/// it).
fn published(name: &str, version: &str, scratch: &Path) -> PathBuf {
    if let Some(p) = cached(name, version) {
        return p;
    }
    let dir = scratch.join("fetch");
    std::fs::create_dir_all(dir.join("src")).unwrap();
    std::fs::write(dir.join("src/lib.rs"), "").unwrap();
    std::fs::write(
        dir.join("Cargo.toml"),
        format!(
            "[package]\nname = \"fetch-{name}\"\nversion = \"0.0.0\"\nedition = \"2021\"\n\n[dependencies]\n{name} = {{ version = \"={version}\", default-features = false }}\n\n[workspace]\n"
        ),
    )
    .unwrap();
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let out = Command::new(cargo)
        .arg("fetch")
        .arg("--manifest-path")
        .arg(dir.join("Cargo.toml"))
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo fetch {name} {version}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    cached(name, version).unwrap_or_else(|| panic!("{name}-{version}.crate not in the cache"))
}

/// Every file under `dir`, as paths relative to it.
fn files(dir: &Path, base: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files(&path, base, out);
        } else {
            out.push(path.strip_prefix(base).unwrap().to_path_buf());
        }
    }
}

#[test]
fn each_vendored_crate_is_the_published_one_plus_its_patch() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (name, version) in CRATES {
        let scratch = tempfile::tempdir().unwrap();
        let krate = published(name, version, scratch.path());
        let status = Command::new("tar")
            .arg("xzf")
            .arg(&krate)
            .arg("-C")
            .arg(scratch.path())
            .status()
            .expect("tar runs");
        assert!(status.success(), "tar xzf {}", krate.display());
        let tree = scratch.path().join(format!("{name}-{version}"));
        let patch = root.join("vendor/patches").join(format!("{name}.diff"));
        let out = Command::new("git")
            .args(["apply", "-p1", "--whitespace=nowarn"])
            .arg(&patch)
            .current_dir(&tree)
            .output()
            .expect("git runs");
        assert!(
            out.status.success(),
            "{} does not apply to {name} {version}: {}",
            patch.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        let ours = root.join("vendor").join(name);
        let mut kept = Vec::new();
        files(&ours, &ours, &mut kept);
        assert!(kept.iter().any(|f| f == Path::new("Cargo.toml")));
        let differ: Vec<String> = kept
            .iter()
            .filter(|f| std::fs::read(ours.join(f)).ok() != std::fs::read(tree.join(f)).ok())
            .map(|f| f.display().to_string())
            .collect();
        assert!(
            differ.is_empty(),
            "vendor/{name} is not {name} {version} + {}: {}",
            patch.display(),
            differ.join(", ")
        );
    }
}
