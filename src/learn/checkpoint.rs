//! A fine-tuning run's whole state on disk, so that `uavreg train --resume
//! DIR` goes on where it stopped: the networks, their targets and Adam
//! moments, the replay buffer, every random stream, the noise, the episode
//! log and the candidates.
//!
//! A checkpoint is a directory of two files: `state.json` (counters, streams,
//! the configuration, the episode log) and `tensors.safetensors` (networks,
//! moments, the buffer's rows, the candidates' weights). It is written whole
//! into `DIR.partial` and then renamed over `DIR`, so a run killed while
//! writing leaves the previous checkpoint (kept as `DIR.old` for that
//! moment) rather than half of one.
//!
//! Plain DDPG resumes exactly: it is checkpointed between episodes, where
//! the environment has just been reset, and every stream is restored, so the
//! resumed run makes the same updates as the uninterrupted one. APC does
//! not: the workers' episodes in flight are dropped, the workers start new
//! streams, and which episode reaches the host first depends on thread
//! timing anyway.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use tch::Tensor;

use super::config::TrainConfig;
use super::ddpg::LearnerState;
use super::error::TrainError;
use super::host::EpisodeLog;
use super::replay::Replay;
use super::rng_state::RngState;
use crate::policy::{ActorWeights, LayerWeights};

/// The format tag `state.json` starts with.
pub const FORMAT: &str = "uavreg-checkpoint/1";

/// Where and how often a run checkpoints, and what it records of the
/// command that started it (the CLI's business: kept as it is given).
#[derive(Debug, Clone)]
pub struct Plan {
    /// The checkpoint directory.
    pub dir: PathBuf,
    /// Seconds between checkpoints (one is also written when the run ends).
    pub every_s: f64,
    /// The command's options, returned as they are on resuming.
    pub command: serde_json::Value,
    /// The scenario file's SHA-256, checked on resuming.
    pub scenario_sha256: String,
}

/// A worker's stream and noise between episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RolloutState {
    /// The exploration noise's stream.
    pub rng: RngState,
    /// The noise variance.
    pub noise_variance: f64,
}

/// The book of episodes: the log, the moving window, the tests.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BookState {
    /// Every episode so far.
    pub log: Vec<EpisodeLog>,
    /// The last (up to 100) episode rewards.
    pub rewards: Vec<f64>,
    /// The best greedy test score so far (none yet: `None`).
    pub best_test: Option<f64>,
    /// Tests since the best.
    pub since_best: u64,
    /// Environment steps collected.
    pub steps: u64,
    /// Each candidate's merit and version (weights in the tensors file).
    pub candidates: Vec<(f64, u64)>,
}

/// Everything but the tensors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    /// [`FORMAT`].
    pub format: String,
    /// The command's options ([`Plan::command`]).
    pub command: serde_json::Value,
    /// The scenario file's SHA-256.
    pub scenario_sha256: String,
    /// The configuration the run uses.
    pub config: TrainConfig,
    /// Wall time so far, s.
    pub elapsed_s: f64,
    /// The learner's counters and stream.
    pub learner: LearnerState,
    /// The host's sampling stream.
    pub host_rng: RngState,
    /// Each worker's stream and noise (plain DDPG: one).
    pub rollouts: Vec<RolloutState>,
    /// Plain DDPG: updates owed (a fraction, with `updates_per_step` < 1).
    pub owed: f64,
    /// The replay buffer's capacity, size and next row.
    pub replay: (usize, usize, usize),
    /// Demonstrated rows at the buffer's start (their labels in the tensors
    /// file), when the imitation term is kept.
    pub imitation_rows: Option<usize>,
    /// The book.
    pub book: BookState,
}

/// A checkpoint read back: its state and tensors by name.
#[derive(Debug)]
pub struct Saved {
    /// The state.
    pub state: RunState,
    /// The tensors.
    pub tensors: HashMap<String, Tensor>,
}

fn io(path: &Path, e: impl std::fmt::Display) -> TrainError {
    TrainError::Io {
        file: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// The buffer's rows as tensors (`replay.s` …).
pub fn replay_tensors(r: &Replay) -> Vec<(String, Tensor)> {
    r.arrays()
        .into_iter()
        .map(|(name, v)| (format!("replay.{name}"), Tensor::from_slice(v)))
        .collect()
}

/// The buffer [`replay_tensors`] saved, with `meta` = (capacity, len,
/// next).
pub fn replay_from(
    saved: &HashMap<String, Tensor>,
    meta: (usize, usize, usize),
    sdim: usize,
    adim: usize,
) -> Result<Replay, TrainError> {
    let get = |name: &str| -> Result<Vec<f32>, TrainError> {
        let key = format!("replay.{name}");
        let t = saved
            .get(&key)
            .ok_or_else(|| TrainError::Checkpoint(format!("no tensor {key}")))?;
        Vec::<f32>::try_from(t.flatten(0, -1))
            .map_err(|e| TrainError::Checkpoint(format!("{key}: {e}")))
    };
    let (capacity, len, next) = meta;
    Replay::from_arrays(
        capacity,
        sdim,
        adim,
        [
            get("s")?,
            get("a")?,
            get("r")?,
            get("s2")?,
            get("discount")?,
        ],
        len,
        next,
    )
}

/// An actor's layers as tensors named `PREFIX.K.weight` / `.bias`, with
/// each layer's shape in the weight's.
pub fn weights_tensors(prefix: &str, w: &ActorWeights) -> Vec<(String, Tensor)> {
    let mut out = Vec::new();
    for (k, l) in w.layers.iter().enumerate() {
        out.push((
            format!("{prefix}.{k}.weight"),
            Tensor::from_slice(&l.weight).view([l.out as i64, l.inp as i64]),
        ));
        out.push((format!("{prefix}.{k}.bias"), Tensor::from_slice(&l.bias)));
    }
    out
}

/// The actor [`weights_tensors`] saved under `prefix`.
pub fn weights_from(
    saved: &HashMap<String, Tensor>,
    prefix: &str,
) -> Result<ActorWeights, TrainError> {
    let mut layers = Vec::new();
    while let Some(w) = saved.get(&format!("{prefix}.{}.weight", layers.len())) {
        let k = layers.len();
        let bad = |e: tch::TchError| TrainError::Checkpoint(format!("{prefix}.{k}: {e}"));
        let b = saved
            .get(&format!("{prefix}.{k}.bias"))
            .ok_or_else(|| TrainError::Checkpoint(format!("no tensor {prefix}.{k}.bias")))?;
        let size = w.size();
        if size.len() != 2 {
            return Err(TrainError::Checkpoint(format!(
                "{prefix}.{k}.weight: shape {size:?}"
            )));
        }
        layers.push(LayerWeights {
            out: size[0] as usize,
            inp: size[1] as usize,
            weight: Vec::<f32>::try_from(w.flatten(0, -1)).map_err(bad)?,
            bias: Vec::<f32>::try_from(b.flatten(0, -1)).map_err(bad)?,
        });
    }
    if layers.is_empty() {
        return Err(TrainError::Checkpoint(format!("no layers of {prefix}")));
    }
    Ok(ActorWeights { layers })
}

/// Writes `state` and `tensors` as the checkpoint `dir` (whole or not at
/// all; see the module).
pub fn write(dir: &Path, state: &RunState, tensors: &[(String, Tensor)]) -> Result<(), TrainError> {
    let partial = dir.with_extension("partial");
    let old = dir.with_extension("old");
    let _ = std::fs::remove_dir_all(&partial);
    std::fs::create_dir_all(&partial).map_err(|e| io(&partial, e))?;
    let json = serde_json::to_vec(state).map_err(|e| io(dir, e))?;
    let state_path = partial.join("state.json");
    std::fs::write(&state_path, json).map_err(|e| io(&state_path, e))?;
    let tensor_path = partial.join("tensors.safetensors");
    Tensor::write_safetensors(tensors, &tensor_path).map_err(|e| io(&tensor_path, e))?;
    let _ = std::fs::remove_dir_all(&old);
    if dir.exists() {
        std::fs::rename(dir, &old).map_err(|e| io(dir, e))?;
    }
    std::fs::rename(&partial, dir).map_err(|e| io(dir, e))?;
    let _ = std::fs::remove_dir_all(&old);
    Ok(())
}

/// Reads the checkpoint `dir` (or, when a run died between the two renames
/// of [`write()`], `DIR.old`).
pub fn read(dir: &Path) -> Result<Saved, TrainError> {
    let old = dir.with_extension("old");
    let dir = if !dir.exists() && old.exists() {
        old.as_path()
    } else {
        dir
    };
    let state_path = dir.join("state.json");
    let text = std::fs::read(&state_path).map_err(|e| io(&state_path, e))?;
    let state: RunState = serde_json::from_slice(&text).map_err(|e| io(&state_path, e))?;
    if state.format != FORMAT {
        return Err(io(
            &state_path,
            format!("format {:?}, this build reads {FORMAT:?}", state.format),
        ));
    }
    let streams = std::iter::once(&state.learner.rng)
        .chain([&state.host_rng])
        .chain(state.rollouts.iter().map(|r| &r.rng));
    for s in streams {
        if s.try_rng().is_none() {
            return Err(io(&state_path, "a random stream is malformed"));
        }
    }
    let tensor_path = dir.join("tensors.safetensors");
    let tensors = Tensor::read_safetensors(&tensor_path)
        .map_err(|e| io(&tensor_path, e))?
        .into_iter()
        .collect();
    Ok(Saved { state, tensors })
}
