//! Demonstrations: episodes of the best model-based controller (of the
//! `teachers` tried, by episode score), their transitions for the replay
//! buffer and the teacher's moves as labels for the warm start (DDPG from
//! demonstrations, Vecerik et al. 2017; DAgger, Ross et al. 2011).

use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::config::TrainConfig;
use super::error::TrainError;
use super::replay::Transition;
use crate::control::optimum::SearchConfig;
use crate::control::passive::Passive;
use crate::control::{Controller, View, model_based};
use crate::env::{ActionSpace, Env, EnvConfig};
use crate::episode::run_episode;
use crate::measure::episode_score;
use crate::policy::{Actor, Normalization};

/// Demonstrated transitions and, row by row, the teacher's own move as
/// [cos α_1.., sin α_1.., a_d1..] (a_d = 2d/d_max − 1; see
/// `Learner::bc_update`).
#[derive(Debug, Clone, Default)]
pub struct Demos {
    /// Transitions (with the executed, possibly noisy, action).
    pub transitions: Vec<Transition>,
    /// Labels, 3N values per transition.
    pub labels: Vec<f32>,
    /// The teacher used.
    pub teacher: String,
    /// The clean teacher episode's score.
    pub score: f64,
}

/// A model-based controller as a teacher: it demonstrates and labels
/// visited states.
pub struct Teacher {
    env: Env,
    teacher: Box<dyn Controller + Send>,
    norm: Normalization,
    rng: ChaCha8Rng,
    noise: Normal<f64>,
    space: ActionSpace,
    gamma: f32,
    name: String,
    score: f64,
}

impl std::fmt::Debug for Teacher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Teacher")
            .field("teacher", &self.name)
            .field("score", &self.score)
            .finish()
    }
}

impl Teacher {
    /// The teachers of `cfg.teachers` for `config`, best episode score
    /// first; a teacher whose clean episode serves exactly what an earlier
    /// one does is left out (on a static scenario the planner is passive).
    pub fn all(config: &Arc<EnvConfig>, cfg: &TrainConfig) -> Result<Vec<Self>, TrainError> {
        let p = &config.params;
        let search = SearchConfig::default();
        let mut env = Env::new(Arc::clone(config));
        let mut tried: Vec<(String, f64, Vec<usize>)> = Vec::new();
        for spec in &cfg.teachers {
            let mut c = model_based(spec, search)?;
            let ep = run_episode(&mut env, c.as_mut());
            if tried.iter().any(|t| t.2 == ep.served) {
                continue;
            }
            let sc = episode_score(&ep.served, p.beta, p.horizon);
            tried.push((spec.clone(), sc, ep.served));
        }
        tried.sort_by(|a, b| b.1.total_cmp(&a.1));
        tried
            .into_iter()
            .map(|(name, score, _)| {
                // Labels must be one function of the state across episodes:
                // the planner keeps its plans between episodes (no reset),
                // passive reaction its targets (memoized).
                let teacher: Box<dyn Controller + Send> = if name == "passive" {
                    Box::new(Passive::new(search).memoized())
                } else {
                    model_based(&name, search)?
                };
                Ok(Self {
                    env: Env::new(Arc::clone(config)),
                    teacher,
                    norm: Normalization::for_scenario(config),
                    rng: ChaCha8Rng::seed_from_u64(cfg.seed ^ 0xDE30),
                    noise: Normal::new(0.0, cfg.demo_noise.max(1e-12)).expect("valid"),
                    space: cfg.action_space(config),
                    gamma: cfg.gamma as f32,
                    name,
                    score,
                })
            })
            .collect()
    }

    /// Runs `episodes` episodes and appends their transitions and the
    /// teacher's labels to `out`. Without `actor` the teacher acts (the first
    /// episode clean, the rest with noise); with it the actor acts (plus
    /// noise) and the teacher only labels (DAgger).
    pub fn collect(&mut self, episodes: u64, actor: Option<&Actor>, out: &mut Demos) {
        let p = self.env.params().clone();
        let n = self.env.uavs().len();
        out.teacher = self.name.clone();
        out.score = self.score;
        for e in 0..episodes {
            let mut state = self.env.reset();
            while !self.env.is_done() {
                let clean = self.teacher.act(&View::of(&self.env));
                let mut a = match actor {
                    None => self.space.decoding.encode(&clean, p.d_max),
                    Some(actor) => actor.act(&state),
                };
                if e > 0 || actor.is_some() {
                    for v in a.iter_mut() {
                        *v = (*v + self.noise.sample(&mut self.rng)).clamp(-1.0, 1.0);
                    }
                }
                let positions: Vec<_> = self.env.uavs().iter().map(|u| u.pos).collect();
                let moves = self.space.moves(&a, &positions, p.area_side);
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
                    discount: if step.terminated { 0.0 } else { self.gamma },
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
