//! A worker's side of training (paper Algorithm 2): its own environment and
//! noise, acting with the actor it was last given, one step or one episode at
//! a time. No libtorch: the actor runs with nalgebra.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::family::FamilyTask;
use super::replay::Transition;
pub use super::rng_state::RngState;
use crate::env::{ActionSpace, Env, Step};
use crate::policy::{Actor, Normalization};

/// Zero-mean Gaussian exploration noise whose variance decays per step,
/// σ²_k = max(σ²_min, σ²_0 · decay^k), or per episode
/// ([`Noise::per_episode`], set by [`Noise::at_episode`]).
#[derive(Debug, Clone)]
pub struct Noise {
    initial: f64,
    variance: f64,
    decay: f64,
    min_variance: f64,
    per_episode: bool,
}

impl Noise {
    /// Noise starting at `variance`, decaying per step.
    pub fn new(variance: f64, decay: f64, min_variance: f64) -> Self {
        Self {
            initial: variance,
            variance,
            decay,
            min_variance,
            per_episode: false,
        }
    }

    /// The same noise, decaying only through [`Noise::at_episode`].
    pub fn per_episode(mut self) -> Self {
        self.per_episode = true;
        self
    }

    /// The current variance.
    pub fn variance(&self) -> f64 {
        self.variance
    }

    /// Sets the variance to what `k` decays leave: σ²_0 · decay^k, floored
    /// (a resumed run's state, or per episode the episodes done so far).
    pub fn at_episode(&mut self, k: u64) {
        let k = i32::try_from(k).unwrap_or(i32::MAX);
        self.variance = (self.initial * self.decay.powi(k)).max(self.min_variance);
    }

    /// Sets the variance as it was (a resumed run's state).
    pub fn set_variance(&mut self, variance: f64) {
        self.variance = variance;
    }

    /// Adds one draw to each component of `a` (clipped to [−1, 1]) and,
    /// per step, decays.
    pub fn perturb(&mut self, a: &mut [f64], rng: &mut ChaCha8Rng) {
        let sd = self.variance.sqrt();
        for v in a.iter_mut() {
            let z: f64 = StandardNormal.sample(rng);
            *v = (*v + sd * z).clamp(-1.0, 1.0);
        }
        if !self.per_episode {
            self.variance = (self.variance * self.decay).max(self.min_variance);
        }
    }
}

/// The result of one finished episode.
#[derive(Debug, Clone, Default)]
pub struct EpisodeData {
    /// Its transitions, in order.
    pub transitions: Vec<Transition>,
    /// Σ r over the episode.
    pub reward: f64,
    /// Served count per epoch, epoch 0 first.
    pub served: Vec<usize>,
}

/// What a rollout steps.
#[derive(Debug)]
pub enum Task {
    /// The scenario's own environment; the actor's outputs become moves
    /// through `space`.
    Scenario {
        /// The environment.
        env: Box<Env>,
        /// The action space.
        space: ActionSpace,
    },
    /// A residual policy over a family's training days: each episode a day
    /// drawn by the rollout's stream.
    Family(Box<FamilyTask>),
}

impl Task {
    fn reset(&mut self, rng: &mut ChaCha8Rng) -> Vec<f64> {
        match self {
            Self::Scenario { env, .. } => env.reset(),
            Self::Family(f) => {
                let day = rng.random_range(0..f.days());
                f.reset(day)
            }
        }
    }

    fn env(&self) -> &Env {
        match self {
            Self::Scenario { env, .. } => env,
            Self::Family(f) => f.env(),
        }
    }

    fn step(&mut self, a: &[f64]) -> Step {
        match self {
            Self::Scenario { env, space } => {
                let side = env.params().area_side;
                let positions: Vec<_> = env.uavs().iter().map(|u| u.pos).collect();
                let moves = space.moves(a, &positions, side);
                env.step(&moves)
            }
            Self::Family(f) => f.step(a),
        }
    }
}

/// One task with its noise and random stream.
#[derive(Debug)]
pub struct Rollout {
    task: Task,
    norm: Normalization,
    gamma: f32,
    noise: Noise,
    rng: ChaCha8Rng,
    state: Vec<f64>,
    current: EpisodeData,
}

fn to_f32(v: &[f64]) -> Vec<f32> {
    v.iter().map(|&x| x as f32).collect()
}

impl Rollout {
    /// A rollout of `task`, reset; each transition bootstraps with `gamma`
    /// and the actor reads states through `norm`.
    pub fn new(mut task: Task, norm: Normalization, gamma: f64, noise: Noise, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let state = task.reset(&mut rng);
        let served = vec![task.env().served()];
        Self {
            task,
            norm,
            gamma: gamma as f32,
            noise,
            rng,
            state,
            current: EpisodeData {
                served,
                ..Default::default()
            },
        }
    }

    /// The noise's current variance.
    pub fn noise_variance(&self) -> f64 {
        self.noise.variance()
    }

    /// The noise, to set its variance (per episode, or on resuming).
    pub fn noise_mut(&mut self) -> &mut Noise {
        &mut self.noise
    }

    /// The random stream's state: seed, stream and word position.
    pub fn rng_state(&self) -> RngState {
        RngState::of(&self.rng)
    }

    /// Restores the random stream (a resumed run, between episodes).
    pub fn set_rng(&mut self, rng: ChaCha8Rng) {
        self.rng = rng;
    }

    /// One step with `actor` (plus noise unless `greedy`); returns the
    /// transition and, when the episode ended, the whole episode (the
    /// environment is then reset).
    pub fn step(&mut self, actor: &Actor, greedy: bool) -> (Transition, Option<EpisodeData>) {
        let s_norm = self.norm.apply(&self.state);
        let mut a = actor.act(&self.state);
        if !greedy {
            self.noise.perturb(&mut a, &mut self.rng);
        }
        let step = self.task.step(&a);
        let t = Transition {
            state: to_f32(&s_norm),
            action: to_f32(&a),
            reward: step.reward as f32,
            next_state: to_f32(&self.norm.apply(&step.observation)),
            discount: if step.terminated { 0.0 } else { self.gamma },
        };
        self.current.reward += step.reward;
        self.current.served.push(step.served);
        self.current.transitions.push(t.clone());
        self.state = step.observation;
        if self.task.env().is_done() {
            self.state = self.task.reset(&mut self.rng);
            let next = EpisodeData {
                served: vec![self.task.env().served()],
                ..Default::default()
            };
            (t, Some(std::mem::replace(&mut self.current, next)))
        } else {
            (t, None)
        }
    }

    /// Runs steps until the episode ends.
    pub fn episode(&mut self, actor: &Actor, greedy: bool) -> EpisodeData {
        loop {
            if let (_, Some(ep)) = self.step(actor, greedy) {
                return ep;
            }
        }
    }
}
