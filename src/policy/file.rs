//! The policy file: the actor's weights as safetensors plus a TOML sidecar
//! with everything needed to use it (scenario, layout, normalisation, action
//! scaling, provenance, evaluation figures).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::actor::{Actor, ActorWeights, Normalization};
use super::error::PolicyError;
use super::tensors::{weights_from_safetensors, weights_to_safetensors};
pub use crate::env::EdgeRule;
use crate::env::{ActionDecoding, ActionSpace, EnvConfig, Residual, StateLayout};

/// The sidecar's `format` value this version reads and writes.
pub const FORMAT: &str = "uavreg-policy/1";

/// `[scenario]`: what the policy was trained on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioRef {
    /// Scenario name.
    pub name: String,
    /// SHA-256 of the scenario file's bytes.
    pub sha256: String,
    /// UAV count N (all UAVs, waiting and quit ones too).
    pub uavs: usize,
    /// State layout.
    pub layout: StateLayout,
    /// State dimension, 3N (+1 with time).
    pub state_dim: usize,
    /// Action dimension, 2N.
    pub action_dim: usize,
}

/// `[action]`: how the actor's output becomes moves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActionMeta {
    /// d_max, units: the longest move per slot.
    pub d_max: f64,
    /// What a move past the edge becomes.
    pub edge: EdgeRule,
    /// How the actor's output is decoded; sidecars written before the field
    /// existed are polar.
    #[serde(default)]
    pub decoding: ActionDecoding,
}

impl ActionMeta {
    /// The action space this describes.
    pub fn space(&self) -> ActionSpace {
        ActionSpace {
            decoding: self.decoding,
            d_max: self.d_max,
            edge: self.edge,
        }
    }
}

/// `[actor]`: the network's shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActorMeta {
    /// Hidden widths (ReLU), e.g. [400, 300]; the output is tanh.
    pub hidden: Vec<usize>,
}

/// `[training]`: how the policy was made, to reproduce it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct TrainingMeta {
    /// The command that trains it.
    pub command: String,
    /// Algorithm: `apc` or `ddpg`.
    pub algorithm: String,
    /// Seed.
    pub seed: u64,
    /// Workers.
    pub workers: usize,
    /// Episodes run.
    pub episodes: u64,
    /// Gradient updates made.
    pub updates: u64,
    /// Wall time of the whole command that made the policy (for `tune`:
    /// the days' bases, the RL stage, the search, the validation and the
    /// evaluation), seconds.
    pub wall_time_s: f64,
    /// Git commit of the trainer.
    pub commit: String,
    /// Direct-search generations run after training (0: none).
    #[serde(default)]
    pub search_generations: u64,
    /// Episodes the direct search ran.
    #[serde(default)]
    pub search_episodes: u64,
    /// Wall time of the direct search, seconds (part of `wall_time_s`).
    #[serde(default)]
    pub search_wall_time_s: f64,
    /// Every hyper-parameter, as the trainer's config.
    pub hyperparameters: toml::Table,
}

/// `[evaluation]`: the greedy policy's figures on its scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct EvalMeta {
    /// SC over the episode.
    pub score: f64,
    /// Served count at the last epoch.
    pub final_served: usize,
    /// Mean served count over the last 10 epochs.
    pub settled_served: f64,
    /// The static optimum for the UAVs serving at the end.
    pub optimum: usize,
    /// Passive reaction's SC over the episode.
    pub passive_score: f64,
    /// Transition gain over passive reaction (when the lineup changes).
    pub gain: Option<f64>,
    /// The transition window [from, to].
    pub window: Option<[u32; 2]>,
}

/// The sidecar TOML.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyMeta {
    /// Must be [`FORMAT`].
    pub format: String,
    /// Policy name.
    pub name: String,
    /// Weights file, relative to the sidecar.
    pub weights: String,
    /// Scenario.
    pub scenario: ScenarioRef,
    /// Normalisation.
    pub normalization: Normalization,
    /// Action decoding.
    pub action: ActionMeta,
    /// Network shape.
    pub actor: ActorMeta,
    /// Provenance.
    pub training: TrainingMeta,
    /// Evaluation.
    #[serde(default)]
    pub evaluation: EvalMeta,
    /// A residual policy's base and correction (absent: the actor's
    /// output is the moves).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub residual: Option<Residual>,
}

impl PolicyMeta {
    /// The state dimension the actor reads: the layout's, plus the user
    /// view for a residual policy.
    pub fn state_dim(&self) -> usize {
        let s = &self.scenario;
        s.layout.dim(s.uavs)
            + self
                .residual
                .as_ref()
                .map_or(0, |_| Residual::view_dim(s.uavs))
    }
}

/// A loaded policy: its sidecar and its runnable actor.
#[derive(Debug, Clone)]
pub struct Policy {
    /// Where the sidecar was read from.
    pub path: PathBuf,
    /// The sidecar.
    pub meta: PolicyMeta,
    /// The weights as stored.
    pub weights: ActorWeights,
    /// The actor.
    pub actor: Actor,
}

impl Policy {
    /// Loads a policy from its sidecar; the error is one line naming the file.
    ///
    /// A loaded policy acts as a controller, here over one episode of its
    /// scenario:
    ///
    /// ```
    /// use std::path::Path;
    /// use uavreg::control::trained::PolicyController;
    /// use uavreg::env::Env;
    /// use uavreg::episode::run_episode;
    /// use uavreg::measure::episode_score;
    /// use uavreg::policy::Policy;
    /// use uavreg::scenario::Scenario;
    ///
    /// let policy = Policy::load(Path::new("policies/static-n3.toml"))?;
    /// let s = Scenario::load(Path::new("bringup/scenarios/static-n3.toml"))?;
    /// let mut env = Env::new(s.config.clone());
    /// let ep = run_episode(&mut env, &mut PolicyController::new(policy));
    /// let p = &s.config.params;
    /// assert!(episode_score(&ep.served, p.beta, p.horizon) > 0.0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn load(sidecar: &Path) -> Result<Self, PolicyError> {
        let name = sidecar.display();
        let bad = |reason: String| PolicyError::new(&name, reason);
        let text =
            crate::files::read_text(sidecar, crate::files::MAX_TEXT).map_err(|e| bad(e.0))?;
        let meta: PolicyMeta = toml::from_str(&text).map_err(|e| {
            let msg = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
            bad(format!("not a policy sidecar: {msg}"))
        })?;
        if meta.format != FORMAT {
            return Err(bad(format!("format `{}` is not `{FORMAT}`", meta.format)));
        }
        let wpath = sidecar
            .parent()
            .unwrap_or(Path::new("."))
            .join(&meta.weights);
        let wname = wpath.display();
        let bytes = crate::files::read_limited(&wpath, crate::files::MAX_WEIGHTS)
            .map_err(|e| PolicyError::new(&wname, e.0))?;
        let weights =
            weights_from_safetensors(&bytes).map_err(|e| PolicyError::new(&wname, e.reason))?;
        let s = &meta.scenario;
        if weights.input_dim() != s.state_dim || weights.output_dim() != s.action_dim {
            return Err(bad(format!(
                "the weights map {} → {} but the sidecar says {} → {}",
                weights.input_dim(),
                weights.output_dim(),
                s.state_dim,
                s.action_dim
            )));
        }
        if let Some(r) = &meta.residual {
            if !(r.scale.is_finite() && r.scale > 0.0 && r.scale <= 2.0) {
                return Err(bad(format!(
                    "residual.scale must be in (0, 2] (got {})",
                    r.scale
                )));
            }
            if r.lead().is_none() {
                return Err(bad(format!(
                    "residual.base `{}` is not planner:LEAD:observed, or planner:LEAD:forecast with a [residual.motion] table",
                    r.base
                )));
            }
        }
        if s.state_dim != meta.state_dim() || s.action_dim != 2 * s.uavs {
            return Err(bad(format!(
                "dimensions do not fit {} UAVs in layout {}",
                s.uavs,
                s.layout.name()
            )));
        }
        if weights.hidden() != meta.actor.hidden {
            return Err(bad(format!(
                "hidden layers {:?} differ from the sidecar's {:?}",
                weights.hidden(),
                meta.actor.hidden
            )));
        }
        if !(meta.action.d_max.is_finite() && meta.action.d_max > 0.0) {
            return Err(bad("action.d_max must be > 0".into()));
        }
        let actor = Actor::new(&weights, &meta.normalization).map_err(|e| bad(e.reason))?;
        Ok(Self {
            path: sidecar.to_path_buf(),
            meta,
            weights,
            actor,
        })
    }

    /// Writes `meta` to `sidecar` and the weights beside it (`meta.weights`).
    pub fn save(
        sidecar: &Path,
        meta: &PolicyMeta,
        weights: &ActorWeights,
    ) -> Result<(), PolicyError> {
        let dir = sidecar.parent().unwrap_or(Path::new("."));
        let io = |p: &Path, e: std::io::Error| PolicyError::new(p.display(), e.to_string());
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
        let wpath = dir.join(&meta.weights);
        let bytes = weights_to_safetensors(weights)
            .map_err(|e| PolicyError::new(wpath.display(), e.reason))?;
        std::fs::write(&wpath, bytes).map_err(|e| io(&wpath, e))?;
        let text = toml::to_string(meta)
            .map_err(|e| PolicyError::new(sidecar.display(), e.to_string()))?;
        std::fs::write(sidecar, text).map_err(|e| io(sidecar, e))
    }

    /// Checks that the policy fits `config`: UAV count and state layout. A
    /// different scenario hash only warns (returned as `Ok(Some(warning))`).
    pub fn check_fits(
        &self,
        config: &EnvConfig,
        scenario_sha256: Option<&str>,
    ) -> Result<Option<String>, PolicyError> {
        let s = &self.meta.scenario;
        let name = self.path.display();
        if s.uavs != config.uavs.len() {
            return Err(PolicyError::new(
                &name,
                format!(
                    "the policy drives {} UAVs but scenario {} has {}",
                    s.uavs,
                    config.name,
                    config.uavs.len()
                ),
            ));
        }
        if self.meta.action.d_max > config.params.d_max + 1e-12 {
            return Err(PolicyError::new(
                &name,
                format!(
                    "the policy moves up to {} units per epoch, more than scenario {}'s d_max = {}",
                    self.meta.action.d_max, config.name, config.params.d_max
                ),
            ));
        }
        if s.layout != config.layout {
            return Err(PolicyError::new(
                &name,
                format!(
                    "the policy reads layout {} but scenario {} gives {}",
                    s.layout.name(),
                    config.name,
                    config.layout.name()
                ),
            ));
        }
        Ok(match scenario_sha256 {
            Some(h) if h != s.sha256 => Some(format!(
                "{name}: trained on scenario {} with another file hash; running it anyway",
                s.name
            )),
            _ => None,
        })
    }
}

/// SHA-256 of `bytes`, lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
