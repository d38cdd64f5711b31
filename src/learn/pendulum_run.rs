//! The trainer's learner on a task that is not ours: DDPG or TD3 on
//! [`Pendulum`], stepped as CleanRL's `ddpg_continuous_action.py` and
//! `td3_continuous_action.py` step it, so that the two can be compared run
//! for run (`uavreg pendulum`; `bringup/peers/cleanrl-pendulum.sh` runs
//! CleanRL's side).
//!
//! Each step: before `learning_starts` a uniform random action, after it
//! μ(s) plus Gaussian noise of sd 0.1 (in [−1, 1], CleanRL's
//! `exploration_noise` times the action scale 2, clipped); the transition
//! into the buffer (a truncation bootstraps: Pendulum never terminates);
//! past `learning_starts` one update of [`Learner`] on a batch. The
//! hyper-parameters are CleanRL's ([`cleanrl_config`]).
//!
//! Where the two differ, on purpose or by construction:
//! - CleanRL's critic sees the torque (±2), ours the actor's output (±1);
//! - CleanRL initialises every layer with torch's default, ours the last
//!   layers uniform in ±3e-3 (Lillicrap et al.);
//! - CleanRL's DDPG updates the actor and both targets every second step
//!   (`policy_frequency = 2`); ours, as the paper's DDPG, every step;
//! - CleanRL's TD3 moves the critics' targets on the actor's steps only,
//!   ours on every update;
//! - the random streams (numpy's and torch's there, ChaCha8 here).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::config::TrainConfig;
use super::ddpg::Learner;
use super::error::TrainError;
use super::pendulum::{MAX_TORQUE, Pendulum};
use super::replay::{Batch, Replay, Transition};

/// One run's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct PendulumRun {
    /// TD3 (twin critics, smoothing, delayed actor) rather than DDPG.
    pub td3: bool,
    /// Seed of networks, noise, resets and sampling.
    pub seed: u64,
    /// Environment steps in all (CleanRL's `total_timesteps`).
    pub total_steps: usize,
    /// Random actions before learning (CleanRL's `learning_starts`).
    pub learning_starts: usize,
}

/// One finished episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeReturn {
    /// The global step it ended at (0-based, as CleanRL prints it).
    pub step: usize,
    /// Σ r.
    pub episodic_return: f64,
}

/// CleanRL's hyper-parameters of `ddpg_continuous_action.py` (or, with
/// `td3`, `td3_continuous_action.py`) as a [`TrainConfig`]: 256-256, Adam
/// lr 3e-4 without L2, batch 256, τ = 0.005, γ = 0.99; TD3's policy delay
/// 2, smoothing sd 0.2 clipped to ±0.5.
pub fn cleanrl_config(td3: bool, seed: u64) -> TrainConfig {
    TrainConfig {
        seed,
        hidden: vec![256, 256],
        actor_lr: 3e-4,
        critic_lr: 3e-4,
        l2: 0.0,
        batch: 256,
        tau: 0.005,
        gamma: 0.99,
        buffer: 1_000_000,
        td3,
        policy_delay: 2,
        target_noise: 0.2,
        target_noise_clip: 0.5,
        ..TrainConfig::paper()
    }
}

/// CleanRL's exploration noise, in actor units: 0.1 × the action scale 2,
/// over the scale.
const EXPLORATION_SD: f64 = 0.1;

/// Runs `run`, calling `progress` after each episode; returns every
/// episode's return.
pub fn train(
    run: &PendulumRun,
    progress: &mut dyn FnMut(&EpisodeReturn),
) -> Result<Vec<EpisodeReturn>, TrainError> {
    let cfg = cleanrl_config(run.td3, run.seed);
    let mut learner = Learner::new(&cfg, 3, 1)?;
    let mut replay = Replay::new(cfg.buffer, 3, 1);
    let mut rng = ChaCha8Rng::seed_from_u64(run.seed);
    let noise = Normal::new(0.0, EXPLORATION_SD).expect("a positive sd");
    let mut batch = Batch::default();
    let mut env = Pendulum::reset(&mut rng);
    let mut ret = 0.0;
    let mut out = Vec::new();
    let f32s = |o: [f64; 3]| o.map(|x| x as f32);
    for step in 0..run.total_steps {
        let obs = f32s(env.observation());
        let a = if step < run.learning_starts {
            rng.random_range(-1.0..=1.0)
        } else {
            let mu = f64::from(learner.actor_forward(&obs)[0]);
            (mu + noise.sample(&mut rng)).clamp(-1.0, 1.0)
        };
        let s = env.step(a * MAX_TORQUE);
        ret += s.reward;
        replay.push(&Transition {
            state: obs.to_vec(),
            action: vec![a as f32],
            reward: s.reward as f32,
            next_state: f32s(s.observation).to_vec(),
            discount: cfg.gamma as f32,
        });
        if step > run.learning_starts {
            replay.sample(cfg.batch, &mut rng, &mut batch);
            learner.update(&batch, None);
        }
        if s.truncated {
            let e = EpisodeReturn {
                step,
                episodic_return: ret,
            };
            progress(&e);
            out.push(e);
            ret = 0.0;
            env = Pendulum::reset(&mut rng);
        }
    }
    Ok(out)
}

/// The mean return of the last `k` episodes (all when fewer).
pub fn final_return(returns: &[EpisodeReturn], k: usize) -> f64 {
    let tail = &returns[returns.len().saturating_sub(k)..];
    tail.iter().map(|e| e.episodic_return).sum::<f64>() / tail.len().max(1) as f64
}
