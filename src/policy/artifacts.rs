//! The files of one policy, named in one place: a policy NAME in a folder
//! is `NAME.toml` (its sidecar), `NAME.safetensors` (the actor's weights),
//! `NAME.search.csv` (the direct search's log), `NAME.log.csv` (the
//! trainer's log) and, for a chain of lineup changes, `NAME.schedule.toml`.

use std::path::{Path, PathBuf};

/// Every file of the policy `name` in `dir`.
///
/// ```
/// use std::path::Path;
/// use uavreg::policy::Artifacts;
///
/// let a = Artifacts::at(Path::new("policies/quit-n5")).expect("a file name");
/// assert_eq!(a.sidecar(), Path::new("policies/quit-n5.toml"));
/// assert_eq!(a.weights_file(), "quit-n5.safetensors");
/// assert_eq!(a.search_log(), Path::new("policies/quit-n5.search.csv"));
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Artifacts {
    dir: PathBuf,
    name: String,
}

impl Artifacts {
    /// The policy `name` in `dir`.
    pub fn new(dir: &Path, name: &str) -> Self {
        Self {
            dir: dir.to_path_buf(),
            name: name.to_string(),
        }
    }

    /// The policy `name`, its folder left unsaid (for the names of its
    /// files relative to its sidecar).
    pub fn named(name: &str) -> Self {
        Self::new(Path::new(""), name)
    }

    /// The policy an output path without extension names
    /// (`policies/quit-n5`); `None` when the path has no file name (UTF-8).
    /// A dot in the name stays in it: `policies/a.v2` is the policy `a.v2`.
    pub fn at(out: &Path) -> Option<Self> {
        let name = out.file_name()?.to_str()?;
        let dir = out.parent().unwrap_or_else(|| Path::new(""));
        Some(Self::new(dir, name))
    }

    /// The policy's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The folder that holds its files.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn file(&self, suffix: &str) -> PathBuf {
        self.dir.join(format!("{}{suffix}", self.name))
    }

    /// `NAME.toml`, the sidecar.
    pub fn sidecar(&self) -> PathBuf {
        self.file(".toml")
    }

    /// The weights' file name as the sidecar's `weights` gives it, relative
    /// to the sidecar.
    pub fn weights_file(&self) -> String {
        format!("{}.safetensors", self.name)
    }

    /// `NAME.safetensors`, the actor's weights.
    pub fn weights(&self) -> PathBuf {
        self.file(".safetensors")
    }

    /// `NAME.search.csv`: generation, episodes, elapsed_s, score.
    pub fn search_log(&self) -> PathBuf {
        self.file(".search.csv")
    }

    /// `NAME.log.csv`: the trainer's log, one row per episode.
    pub fn training_log(&self) -> PathBuf {
        self.file(".log.csv")
    }

    /// `NAME.ckpt/`: a training run's checkpoint (`train --resume`); never
    /// shipped.
    pub fn checkpoint(&self) -> PathBuf {
        self.file(".ckpt")
    }

    /// `NAME-rl`: the policy an RL stage of `tune` picked, before the
    /// search and the validation step (kept beside the policy so that each
    /// stage's result can be scored on its own).
    pub fn rl_stage(&self) -> Self {
        Self::new(&self.dir, &format!("{}-rl", self.name))
    }

    /// `NAME.schedule.toml`: a policy schedule.
    pub fn schedule(&self) -> PathBuf {
        self.file(".schedule.toml")
    }
}
