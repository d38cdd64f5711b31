//! Demonstrations: episodes of the proactive planner (the lead that scores
//! best), their transitions for the replay buffer and the planner's moves as
//! displacement labels for the warm start (DDPG from demonstrations, Vecerik
//! et al. 2017).

use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::config::TrainConfig;
use super::replay::Transition;
use crate::control::optimum::SearchConfig;
use crate::control::planner::Planner;
use crate::control::{Controller, View};
use crate::env::{Env, EnvConfig, decode_action, encode_action, shorten_to_area};
use crate::episode::run_episode;
use crate::measure::episode_score;
use crate::policy::{Actor, EdgeRule, Normalization};

/// Demonstrated transitions and, row by row, the planner's own move as
/// [cos α_1.., sin α_1.., a_d1..] (a_d = 2d/d_max − 1; see
/// `Learner::bc_update`).
#[derive(Debug, Clone, Default)]
pub struct Demos {
    /// Transitions (with the executed, possibly noisy, action).
    pub transitions: Vec<Transition>,
    /// Labels, 3N values per transition.
    pub labels: Vec<f32>,
    /// The planner lead used.
    pub lead: u32,
    /// The clean planner episode's score.
    pub score: f64,
}

/// The planner as a teacher: it demonstrates and labels visited states.
#[derive(Debug)]
pub struct Teacher {
    env: Env,
    planner: Planner,
    norm: Normalization,
    rng: ChaCha8Rng,
    noise: Normal<f64>,
    edge: EdgeRule,
    lead: u32,
    score: f64,
}

impl Teacher {
    /// A teacher for `config`, using the planner lead (of
    /// `cfg.planner_leads`) with the best episode score.
    pub fn new(config: &Arc<EnvConfig>, cfg: &TrainConfig) -> Self {
        let p = &config.params;
        let search = SearchConfig::default();
        let mut env = Env::new(Arc::clone(config));
        let (mut lead, mut score) = (cfg.planner_leads[0], f64::NEG_INFINITY);
        let planner = |l: u32| {
            let p = Planner::new(l, search);
            if cfg.planner_sweep { p.sweeping() } else { p }
        };
        for &l in &cfg.planner_leads {
            let ep = run_episode(&mut env, &mut planner(l));
            let sc = episode_score(&ep.served, p.beta, p.horizon);
            if sc > score {
                (lead, score) = (l, sc);
            }
        }
        Self {
            env,
            planner: planner(lead),
            norm: Normalization::for_scenario(config),
            rng: ChaCha8Rng::seed_from_u64(cfg.seed ^ 0xDE30),
            noise: Normal::new(0.0, cfg.demo_noise.max(1e-12)).expect("valid"),
            edge: cfg.edge,
            lead,
            score,
        }
    }

    /// Runs `episodes` episodes and appends their transitions and the
    /// planner's labels to `out`. Without `actor` the planner acts (the first
    /// episode clean, the rest with noise); with it the actor acts (plus
    /// noise) and the planner only labels (DAgger).
    pub fn collect(&mut self, episodes: u64, actor: Option<&Actor>, out: &mut Demos) {
        let p = self.env.params().clone();
        let n = self.env.uavs().len();
        out.lead = self.lead;
        out.score = self.score;
        for e in 0..episodes {
            let mut state = self.env.reset();
            while !self.env.is_done() {
                let clean = self.planner.act(&View::of(&self.env));
                let mut a = match actor {
                    None => encode_action(&clean, p.d_max),
                    Some(actor) => actor.act(&state),
                };
                if e > 0 || actor.is_some() {
                    for v in a.iter_mut() {
                        *v = (*v + self.noise.sample(&mut self.rng)).clamp(-1.0, 1.0);
                    }
                }
                let mut moves = decode_action(&a, p.d_max);
                if self.edge == EdgeRule::Shorten {
                    for (m, u) in moves.iter_mut().zip(self.env.uavs()) {
                        *m = shorten_to_area(u.pos, *m, p.area_side);
                    }
                }
                let step = self.env.step(&moves);
                out.transitions.push(Transition {
                    state: self.norm.apply(&state).iter().map(|&x| x as f32).collect(),
                    action: a.iter().map(|&x| x as f32).collect(),
                    reward: step.reward as f32,
                    next_state: self
                        .norm
                        .apply(&step.observation)
                        .iter()
                        .map(|&x| x as f32)
                        .collect(),
                    terminal: step.terminated,
                });
                let mut label = vec![0.0f32; 3 * n];
                for (i, m) in clean.iter().enumerate() {
                    let m = m.sanitized(p.d_max);
                    label[i] = m.direction.cos() as f32;
                    label[n + i] = m.direction.sin() as f32;
                    label[2 * n + i] = (2.0 * m.distance / p.d_max - 1.0) as f32;
                }
                out.labels.extend(label);
                state = step.observation;
            }
        }
    }
}
