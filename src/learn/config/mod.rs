//! Every hyper-parameter of the trainer, in one visible place (CleanRL
//! style). `paper()` gives the paper's section "Training Tune-Ups";
//! `Default` is the same except where a measurement showed the paper's value
//! does not learn in minutes here (each such field says so). Any field can be
//! overridden from the scenario file's `[train]` table or with
//! `uavreg train --set name=value`.

use serde::{Deserialize, Serialize};

use crate::env::{ActionDecoding, EdgeRule};

use super::error::ConfigError;

mod presets;
mod validate;

/// The training algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Algorithm {
    /// The paper's asynchronous parallel computing structure: one host trains,
    /// K workers run whole episodes (Algorithms 1 and 2).
    Apc,
    /// Plain DDPG: one actor, one environment, one update per step.
    Ddpg,
}

/// The trainer's hyper-parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// APC (the paper) or plain DDPG.
    pub algorithm: Algorithm,
    /// APC workers K; 0 = one per core.
    pub workers: usize,
    /// Seed of networks, noise and sampling.
    pub seed: u64,
    /// Episodes to run at most.
    pub episodes: u64,
    /// Wall-clock budget of the whole run, minutes (the search gets what
    /// training leaves unless `search_max_minutes` is set).
    pub max_minutes: f64,
    /// Hidden widths of actor and critic (paper: 400, 300).
    pub hidden: Vec<usize>,
    /// Actor learning rate (paper: 1e-4).
    pub actor_lr: f64,
    /// Critic learning rate (paper: 1e-4).
    pub critic_lr: f64,
    /// L2 regularisation factor, as Adam weight decay (paper: "L2
    /// regularisation", no value; MATLAB's default 1e-4).
    pub l2: f64,
    /// Mini-batch (paper: 512).
    pub batch: usize,
    /// Target-network rate τ (paper: 0.001).
    pub tau: f64,
    /// Discount γ (paper: 0.9).
    pub gamma: f64,
    /// Initial variance of the Gaussian exploration noise (paper: 0.6).
    pub noise_variance: f64,
    /// Decay factor of the noise variance, per step or per episode
    /// (`noise_per_episode`) (paper: 0.9995).
    pub noise_decay: f64,
    /// Whether the noise decays once per episode (the host's episode count
    /// sets each episode's variance) rather than once per step. The paper
    /// says "decaying variance over time steps", but ×0.9995 per 100-step
    /// episode leaves σ² ≈ 0 after about 140 episodes of its 10,000; per
    /// episode it leaves σ² = 0.6 · 0.9995^10000 ≈ 0.004, the reading the
    /// paper's budget implies (`paper()`: true; default: false).
    pub noise_per_episode: bool,
    /// Floor of the noise variance (paper: none, 0).
    pub noise_min_variance: f64,
    /// Replay capacity; the paper keeps every experience.
    pub buffer: usize,
    /// Transitions collected before the first update.
    pub warmup: usize,
    /// Gradient updates per environment step (1, as DDPG).
    pub updates_per_step: f64,
    /// What a move past the area's edge becomes. Paper: `terminate` (cancel
    /// and end the episode). Default `shorten`: a paper-style agent soon
    /// learns to leave the area, ending its episodes early; shortening keeps
    /// every episode 100 steps long.
    pub edge: EdgeRule,
    /// Greedy test episode every this many episodes.
    pub eval_every: u64,
    /// Candidate agents kept (best training-episode rewards).
    pub keep: usize,
    /// Stop once this many evaluations in a row did not improve the best
    /// greedy score (0 = never stop early).
    pub patience: u64,
    /// Demonstration episodes of the proactive planner put in the replay
    /// buffer before training (paper: none). Default 16: in the first probe
    /// and here, DDPG from scratch did not get near the optimum in minutes.
    pub demo_episodes: u64,
    /// Standard deviation of the actor-space noise on demonstrated actions
    /// (the first demonstration is clean).
    pub demo_noise: f64,
    /// Warm-start updates on the demonstrations (critic TD, actor regressed
    /// onto the planner's moves) before DDPG proper (paper: none).
    pub bc_updates: u64,
    /// The model-based controllers tried as teachers (`passive`,
    /// `planner:LEAD`, `planner:LEAD:sweep`); the one with the best episode
    /// score demonstrates and labels.
    pub teachers: Vec<String>,
    /// DAgger rounds after the demonstrations: the warm-started actor acts,
    /// the planner labels (Ross et al. 2011).
    pub dagger_rounds: u64,
    /// Actor learning rate during the warm start.
    pub bc_lr: f64,
    /// L2 factor (Adam weight decay) of the actor during the warm start; `l2`
    /// applies again after it. Adam scales the decay up on weights whose
    /// gradients are small, so 1e-4 keeps the actor from fitting sharp
    /// demonstrations (quit-n5's sweep, same demonstrations and 12k updates:
    /// imitation loss 0.12 with 1e-4, 0.03 with 0).
    pub bc_l2: f64,
    /// Weight of the imitation loss kept in the actor's loss after the warm
    /// start (Nair et al. 2018; paper: none). 0 drops it.
    pub bc_weight: f64,
    /// Demonstrated transitions per update for that loss.
    pub bc_batch: usize,
    /// Per-update factor on `bc_weight` during fine-tuning (1 keeps it).
    pub bc_decay: f64,
    /// Weight λ of a penalty λ·mean(a²) on the actor's output in its
    /// fine-tuning loss: it pulls a residual policy's correction toward
    /// zero, its base, where the critic's gradient is noise (TD3+BC's idea,
    /// Fujimoto & Gu 2021, with the zero action as the demonstration;
    /// paper: none, 0).
    pub action_l2: f64,
    /// Apply the imitation term only where the critic rates the
    /// demonstrated action above the actor's (Q-filter, Nair et al. 2018).
    pub q_filter: bool,
    /// How the actor's output is decoded into moves. Paper: `polar`.
    /// Default `cartesian`: hovering is the zero output and no direction
    /// wraps, so a clone of the teacher fits far closer.
    pub decoding: ActionDecoding,
    /// TD3 instead of DDPG for fine-tuning (Fujimoto et al. 2018): twin
    /// critics, target policy smoothing, delayed actor updates.
    pub td3: bool,
    /// TD3: critic updates per actor update.
    pub policy_delay: u64,
    /// TD3: standard deviation of the target policy's smoothing noise.
    pub target_noise: f64,
    /// TD3: the smoothing noise is clipped to ±this.
    pub target_noise_clip: f64,
    /// Steps per return: r_t + γ r_{t+1} + … + γ^n Q'(s_{t+n}) (paper: 1).
    pub n_step: usize,
    /// Critic-only updates on the warm-started actor's own rollouts before
    /// the first actor update (WSRL; paper: none).
    pub critic_warmup: u64,
    /// Generations of the direct search on the episode score after
    /// fine-tuning (0: no search; paper: none).
    pub search_generations: u64,
    /// Mirrored perturbation pairs per generation.
    pub search_directions: usize,
    /// Standard deviation of a perturbation of every actor weight.
    pub search_sigma: f64,
    /// Step size of the search's update along its best directions, in
    /// units of `search_sigma`.
    pub search_step: f64,
    /// Directions (by the better of each pair) the update uses.
    pub search_top: usize,
    /// Threads that run the search's episodes (0 = one per core).
    pub search_threads: usize,
    /// Wall-clock budget of the search, minutes (0: what is left of
    /// `max_minutes` after training). The shipped recipe stops on its
    /// generation budget long before, which reproduces a run exactly.
    pub search_max_minutes: f64,
}

impl TrainConfig {
    /// The action space policies trained with this config use on `config`.
    pub fn action_space(&self, config: &crate::env::EnvConfig) -> crate::env::ActionSpace {
        crate::env::ActionSpace {
            decoding: self.decoding,
            d_max: config.params.d_max,
            edge: self.edge,
        }
    }

    /// The action space a trained policy is judged in: its decoding and
    /// d_max, with every move shortened at the edge (evaluation uses
    /// *shorten* for every controller, whatever the training's edge rule).
    pub fn eval_space(&self, config: &crate::env::EnvConfig) -> crate::env::ActionSpace {
        crate::env::ActionSpace {
            edge: EdgeRule::Shorten,
            ..self.action_space(config)
        }
    }

    /// Workers to run: `workers`, or the core count when 0 (1 for DDPG).
    pub fn worker_count(&self) -> usize {
        match self.algorithm {
            Algorithm::Ddpg => 1,
            Algorithm::Apc if self.workers > 0 => self.workers,
            Algorithm::Apc => std::thread::available_parallelism().map_or(2, |n| n.get()),
        }
    }

    /// Applies `name=value` overrides (TOML values).
    pub fn with_overrides(&self, sets: &[String]) -> Result<Self, ConfigError> {
        let mut table = toml::Table::try_from(self).map_err(|e| ConfigError::set("", e))?;
        for s in sets {
            let (k, v) = s
                .split_once('=')
                .ok_or_else(|| ConfigError::set(s, "expected name=value"))?;
            let k = k.trim();
            if !table.contains_key(k) {
                return Err(ConfigError::set(
                    s,
                    format!("unknown hyper-parameter `{k}`"),
                ));
            }
            let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {}", v.trim()))
                .ok()
                .and_then(|mut t| t.remove("v"))
                .unwrap_or_else(|| toml::Value::String(v.trim().to_string()));
            table.insert(k.to_string(), value);
        }
        let c: Self = table.try_into().map_err(|e: toml::de::Error| ConfigError {
            field: "--set".into(),
            message: format!("--set: {}", e.message()),
        })?;
        c.validate()?;
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_parse_and_validate() {
        let c = TrainConfig::default()
            .with_overrides(&[
                "tau=0.005".into(),
                "edge=terminate".into(),
                "hidden=[64, 64]".into(),
            ])
            .unwrap();
        assert_eq!(c.tau, 0.005);
        assert_eq!(c.edge, EdgeRule::Terminate);
        assert_eq!(c.hidden, vec![64, 64]);
        assert!(
            TrainConfig::default()
                .with_overrides(&["nope=1".into()])
                .is_err()
        );
        assert!(
            TrainConfig::default()
                .with_overrides(&["tau=-1".into()])
                .is_err()
        );
    }

    #[test]
    fn paper_values() {
        let p = TrainConfig::paper();
        assert_eq!(
            (p.batch, p.tau, p.gamma, p.actor_lr),
            (512, 0.001, 0.9, 1e-4)
        );
        assert_eq!((p.noise_variance, p.noise_decay), (0.6, 0.9995));
    }
}
