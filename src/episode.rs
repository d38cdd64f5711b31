//! Running one episode of a controller on an environment, and what it leaves:
//! the served count and the UAVs at every epoch.

use crate::control::{Controller, View};
use crate::env::{Env, Move, Uav};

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
    controller.reset();
    let name = controller.name();
    run_moves(
        env,
        name,
        true,
        &mut |env, _| controller.act(&View::of(env)),
        on_epoch,
    )
}

/// The episode loop every runner shares (controllers, the trainer's greedy
/// tests, the direct search, eval and the report): from `env.reset()` to
/// the end, `decide(env, state)` giving each epoch's moves from the
/// environment and its observation S_t. `frames`: keep the UAVs of every
/// epoch (a search scoring thousands of episodes leaves them out, and
/// `Episode::frames` is then empty). `name` names the runner.
pub fn run_moves(
    env: &mut Env,
    name: String,
    frames: bool,
    decide: &mut dyn FnMut(&Env, &[f64]) -> Vec<Move>,
    on_epoch: &mut dyn FnMut(u32),
) -> Episode {
    let mut state = env.reset();
    let mut ep = Episode {
        controller: name,
        served: Vec::with_capacity(env.params().horizon as usize + 1),
        frames: Vec::new(),
        changes: Vec::new(),
        terminated_at: None,
        total_reward: 0.0,
    };
    ep.served.push(env.served());
    if frames {
        ep.frames.push(env.uavs().to_vec());
    }
    while !env.is_done() {
        let moves = decide(env, &state);
        let step = env.step(&moves);
        ep.served.push(step.served);
        if frames {
            ep.frames.push(env.uavs().to_vec());
        }
        ep.total_reward += step.reward;
        if step.lineup_changed {
            ep.changes.push(env.epoch());
        }
        if step.terminated {
            ep.terminated_at = Some(env.epoch());
        }
        state = step.observation;
        on_epoch(env.epoch());
    }
    ep
}
