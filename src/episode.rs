//! Running one episode of a controller on an environment, and what it leaves:
//! the served count and the UAVs at every epoch.

use crate::control::{Controller, View};
use crate::env::{Env, Uav};

/// The record of one episode.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    /// Controller name.
    pub controller: String,
    /// Served count n_t per epoch, epoch 0 first.
    pub served: Vec<usize>,
    /// The UAVs at each epoch, epoch 0 first.
    pub frames: Vec<Vec<Uav>>,
    /// Epochs at which the serving set changed.
    pub changes: Vec<u32>,
    /// The epoch at which a move left the area and ended the episode.
    pub terminated_at: Option<u32>,
    /// Σ r_t over the episode.
    pub total_reward: f64,
}

/// Runs `controller` on `env` from reset to the end of the episode.
pub fn run_episode(env: &mut Env, controller: &mut dyn Controller) -> Episode {
    run_episode_observed(env, controller, &mut |_| {})
}

/// [`run_episode`], calling `on_epoch(t)` after each step (for a progress
/// bar).
pub fn run_episode_observed(
    env: &mut Env,
    controller: &mut dyn Controller,
    on_epoch: &mut dyn FnMut(u32),
) -> Episode {
    env.reset();
    controller.reset();
    let mut ep = Episode {
        controller: controller.name(),
        served: vec![env.served()],
        frames: vec![env.uavs().to_vec()],
        changes: Vec::new(),
        terminated_at: None,
        total_reward: 0.0,
    };
    while !env.is_done() {
        let moves = controller.act(&View::of(env));
        let step = env.step(&moves);
        ep.served.push(step.served);
        ep.frames.push(env.uavs().to_vec());
        ep.total_reward += step.reward;
        if step.lineup_changed {
            ep.changes.push(env.epoch());
        }
        if step.terminated {
            ep.terminated_at = Some(env.epoch());
        }
        on_epoch(env.epoch());
    }
    ep
}
