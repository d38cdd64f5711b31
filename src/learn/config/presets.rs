//! The named configurations: the paper's, `tune`'s RL stage and the
//! shipped recipe's defaults.

use super::{Algorithm, TrainConfig};
use crate::env::{ActionDecoding, EdgeRule};

impl TrainConfig {
    /// The paper's settings, unchanged.
    pub fn paper() -> Self {
        Self {
            algorithm: Algorithm::Apc,
            workers: 0,
            seed: 1,
            episodes: 10_000,
            max_minutes: 30.0,
            hidden: vec![400, 300],
            actor_lr: 1e-4,
            critic_lr: 1e-4,
            l2: 1e-4,
            batch: 512,
            tau: 0.001,
            gamma: 0.9,
            noise_variance: 0.6,
            noise_decay: 0.9995,
            noise_per_episode: true,
            noise_min_variance: 0.0,
            buffer: 2_000_000,
            warmup: 512,
            updates_per_step: 1.0,
            edge: EdgeRule::Terminate,
            eval_every: 10,
            keep: 5,
            patience: 0,
            demo_episodes: 0,
            demo_noise: 0.2,
            bc_updates: 0,
            teachers: vec!["planner:1".into()],
            dagger_rounds: 0,
            bc_lr: 1e-3,
            bc_l2: 1e-4,
            bc_weight: 0.0,
            bc_batch: 128,
            bc_decay: 1.0,
            action_l2: 0.0,
            q_filter: false,
            decoding: ActionDecoding::Polar,
            td3: false,
            policy_delay: 2,
            target_noise: 0.2,
            target_noise_clip: 0.5,
            n_step: 1,
            critic_warmup: 0,
            search_generations: 0,
            search_directions: 8,
            search_sigma: 0.002,
            search_step: 0.5,
            search_top: 4,
            search_threads: 0,
            search_max_minutes: 0.0,
        }
    }

    /// The defaults of `uavreg tune`'s RL stage (docs/training.md, "The RL
    /// stage over a family"): TD3 in the APC structure on the actor's
    /// widths, the paper's γ, small exploration around the base (a
    /// correction's whole range is ±1), critic-only updates first, the actor's output pulled toward zero
    /// (`action_l2`: quit-n5, 300 episodes, training days' mean ratio to the
    /// base 0.983 with 0, 0.988 with 0.1, 0.988 with 1; 0.985 with 0.1 and a
    /// tenth of the actor's rate), no warm start (the untrained residual is
    /// the planner's clone), no search of its own.
    pub fn family_stage(seed: u64, episodes: u64, hidden: &[usize]) -> Self {
        Self {
            algorithm: Algorithm::Apc,
            td3: true,
            seed,
            episodes,
            max_minutes: 20.0,
            hidden: hidden.to_vec(),
            actor_lr: 1e-4,
            critic_lr: 1e-3,
            batch: 256,
            tau: 0.005,
            noise_variance: 0.04,
            noise_decay: 0.999,
            noise_per_episode: true,
            noise_min_variance: 0.0025,
            action_l2: 1.0,
            buffer: 1_000_000,
            warmup: 5_000,
            critic_warmup: 5_000,
            eval_every: 50,
            patience: 0,
            demo_episodes: 0,
            bc_updates: 0,
            dagger_rounds: 0,
            bc_weight: 0.0,
            search_generations: 0,
            ..Self::default()
        }
    }
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            edge: EdgeRule::Shorten,
            decoding: ActionDecoding::Cartesian,
            hidden: vec![128, 128],
            batch: 256,
            patience: 30,
            demo_episodes: 16,
            demo_noise: 0.1,
            teachers: vec![
                "passive".into(),
                "planner:1".into(),
                "planner:1:sweep".into(),
            ],
            dagger_rounds: 4,
            bc_updates: 10_000,
            bc_l2: 0.0,
            bc_weight: 2.0,
            episodes: 0,
            noise_per_episode: false,
            search_generations: 10_000,
            ..Self::paper()
        }
    }
}
