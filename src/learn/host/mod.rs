//! The host (paper Algorithm 1): owns the networks and the replay buffer and
//! trains without pause, while K workers run whole episodes with the newest
//! actor it handed them (APC); or plain DDPG, one environment stepped in
//! lockstep with the updates.
//!
//! A run has phases, each a method of `Training` in its own file: the warm
//! start (`warm_start`: the teacher's demonstrations, DAgger rounds), then
//! fine-tuning with DDPG or TD3 in the APC structure (`apc`) or plainly
//! (`plain`), checkpointed and resumed by `resume`; `book` keeps the
//! episodes and candidates. The direct search that follows is
//! `learn::search`.

mod apc;
mod book;
mod family;
mod plain;
mod resume;
mod warm_start;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::checkpoint::{Plan, RolloutState, Saved};
use super::config::{Algorithm, TrainConfig};
use super::ddpg::Learner;
use super::error::TrainError;
use super::family::FamilyTask;
use super::replay::{Batch, Replay};
use super::rollout::{Noise, Rollout, Task};
use crate::env::{Env, EnvConfig};
use crate::policy::{ActorWeights, Normalization};
use book::Book;
pub use family::{FamilyRun, Stage, run_family, stage};
use warm_start::gather_labels;

/// One finished training episode, as the host logs it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeLog {
    /// 1-based episode count at the host.
    pub episode: u64,
    /// Worker that ran it.
    pub worker: usize,
    /// Version (host update count) of the actor the worker used.
    pub actor_version: u64,
    /// Steps in the episode.
    pub steps: usize,
    /// Σ r (with exploration noise).
    pub reward: f64,
    /// Mean reward of the last 100 episodes.
    pub smoothed: f64,
    /// Noise variance at the episode's end.
    pub noise_variance: f64,
    /// Host updates so far.
    pub updates: u64,
    /// Seconds since the start.
    pub elapsed_s: f64,
    /// SC of a greedy test episode, when one was run after this episode.
    pub test_score: Option<f64>,
}

/// A candidate agent kept for the final test.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// Its weights.
    pub weights: Arc<ActorWeights>,
    /// The training reward or test score that made it a candidate.
    pub merit: f64,
    /// Host updates when it was taken.
    pub version: u64,
}

/// What a training run leaves.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Per-episode log.
    pub log: Vec<EpisodeLog>,
    /// Candidates: best training episodes and best greedy tests.
    pub candidates: Vec<Candidate>,
    /// The final actor.
    pub last: Arc<ActorWeights>,
    /// Gradient updates made.
    pub updates: u64,
    /// Environment steps collected.
    pub steps: u64,
    /// Wall time, seconds.
    pub wall_s: f64,
    /// Why it stopped.
    pub stopped: String,
}

/// Called after each logged episode (progress display).
pub type Progress<'a> = &'a mut dyn FnMut(&EpisodeLog);

/// The greedy test of `w` on `config` in the trainer's evaluation space:
/// [`super::search::greedy_score`] on a fresh environment.
pub fn greedy(
    config: &Arc<EnvConfig>,
    w: &ActorWeights,
    norm: &Normalization,
    cfg: &TrainConfig,
) -> (f64, Vec<usize>) {
    let mut env = Env::new(Arc::clone(config));
    super::search::greedy_score(&mut env, w, norm, &cfg.eval_space(config))
        .expect("exported weights are valid")
}

/// One training run in progress: the learner, the replay buffer and the book
/// of episodes and candidates, taken through its phases.
struct Training {
    cfg: TrainConfig,
    config: Arc<EnvConfig>,
    norm: Normalization,
    learner: Learner,
    replay: Replay,
    rng: ChaCha8Rng,
    batch: Batch,
    book: Book,
    deadline: Duration,
    /// Demonstrated transitions (the first rows of the buffer) and their
    /// labels, kept for the imitation term during fine-tuning.
    imitation: Option<(usize, Vec<f32>)>,
    demo_batch: Batch,
    demo_rows: Vec<usize>,
    demo_labels: Vec<f32>,
    /// Where and how often to checkpoint.
    plan: Option<Plan>,
    last_checkpoint: Instant,
    /// The workers' streams and noise of the checkpoint resumed from.
    resumed: Option<Vec<RolloutState>>,
    /// Plain DDPG's updates owed at the checkpoint resumed from.
    resumed_owed: f64,
    /// Each APC worker's noise variance after its last episode.
    worker_noise: Vec<f64>,
    /// The family days a residual policy trains on, if it is one.
    family: Option<FamilyRun>,
}

impl Training {
    pub(super) fn new(config: &Arc<EnvConfig>, cfg: &TrainConfig) -> Result<Self, TrainError> {
        let norm = Normalization::for_scenario(config);
        let sdim = config.layout.dim(config.uavs.len());
        Self::with_state(config, cfg, sdim, norm, None)
    }

    /// A run of the residual policy `family.meta` over `family.days`: its
    /// actor reads the state and the user view, and starts with a zero
    /// output layer, so that the untrained policy is its base (the clone of
    /// the planner that a residual policy starts as).
    fn for_family(
        config: &Arc<EnvConfig>,
        cfg: &TrainConfig,
        family: FamilyRun,
    ) -> Result<Self, TrainError> {
        let norm = family.meta.normalization.clone();
        let sdim = family.meta.state_dim();
        let mut t = Self::with_state(config, cfg, sdim, norm, Some(family))?;
        t.learner.zero_actor_output()?;
        Ok(t)
    }

    fn with_state(
        config: &Arc<EnvConfig>,
        cfg: &TrainConfig,
        sdim: usize,
        norm: Normalization,
        family: Option<FamilyRun>,
    ) -> Result<Self, TrainError> {
        cfg.validate()?;
        let adim = 2 * config.uavs.len();
        Ok(Self {
            learner: Learner::new(cfg, sdim, adim)?,
            replay: Replay::new(cfg.buffer, sdim, adim),
            rng: ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x5EED),
            batch: Batch::default(),
            book: Book {
                cfg: cfg.clone(),
                config: Arc::clone(config),
                norm: norm.clone(),
                start: Instant::now(),
                log: Vec::new(),
                rewards: Default::default(),
                candidates: Vec::new(),
                best_test: f64::NEG_INFINITY,
                since_best: 0,
                steps: 0,
                family: family.clone(),
            },
            deadline: Duration::from_secs_f64(cfg.max_minutes * 60.0),
            cfg: cfg.clone(),
            config: Arc::clone(config),
            norm,
            imitation: None,
            demo_batch: Batch::default(),
            demo_rows: Vec::new(),
            demo_labels: Vec::new(),
            plan: None,
            last_checkpoint: Instant::now(),
            resumed: None,
            resumed_owed: 0.0,
            worker_noise: Vec::new(),
            family,
        })
    }

    pub(super) fn width(&self) -> usize {
        3 * self.config.uavs.len()
    }

    pub(super) fn rollout(&self, seed: u64) -> Rollout {
        let c = &self.cfg;
        let task = match &self.family {
            Some(f) => Task::Family(Box::new(
                f.meta
                    .residual
                    .clone()
                    .and_then(|r| FamilyTask::new(Arc::clone(&f.days), r))
                    .expect("run_family checked the residual and the days"),
            )),
            None => Task::Scenario {
                env: Box::new(Env::new(Arc::clone(&self.config))),
                space: c.action_space(&self.config),
            },
        };
        Rollout::new(
            task,
            self.norm.clone(),
            c.gamma,
            {
                let noise = Noise::new(c.noise_variance, c.noise_decay, c.noise_min_variance);
                if c.noise_per_episode {
                    noise.per_episode()
                } else {
                    noise
                }
            },
            seed,
        )
    }

    /// One fine-tuning update on a batch of the buffer, with the imitation
    /// term on a batch of demonstrations when there are any and it weighs.
    pub(super) fn update(&mut self) {
        self.replay
            .sample(self.cfg.batch, &mut self.rng, &mut self.batch);
        match &self.imitation {
            Some((m, labels)) if self.cfg.bc_weight > 0.0 => {
                let width = 3 * self.config.uavs.len();
                self.replay.sample_first(
                    self.cfg.bc_batch,
                    *m,
                    &mut self.rng,
                    &mut self.demo_batch,
                    &mut self.demo_rows,
                );
                gather_labels(&self.demo_rows, labels, width, &mut self.demo_labels);
                self.learner.update(
                    &self.batch,
                    Some((&self.demo_batch, &self.demo_labels, self.cfg.bc_weight)),
                );
            }
            _ => {
                self.learner.update(&self.batch, None);
            }
        }
    }

    /// Why the fine-tuning loop should stop now, if it should.
    pub(super) fn out_of_budget(&self, stop: &AtomicBool) -> Option<String> {
        if stop.load(Ordering::Relaxed) {
            Some("interrupted".into())
        } else if self.book.start.elapsed() > self.deadline {
            Some("time budget".into())
        } else if self.book.log.len() as u64 >= self.cfg.episodes {
            Some("episode budget".into())
        } else {
            None
        }
    }

    /// Fine-tuning in the configured structure (APC or plain); returns why
    /// it stopped.
    pub(super) fn fine_tune(
        &mut self,
        stop: &AtomicBool,
        progress: Progress<'_>,
    ) -> Result<String, TrainError> {
        match self.cfg.algorithm {
            Algorithm::Ddpg => self.plain(stop, progress),
            Algorithm::Apc => self.apc(stop, progress),
        }
    }

    pub(super) fn finish(self, stopped: String) -> RunResult {
        RunResult {
            wall_s: self.book.start.elapsed().as_secs_f64(),
            last: Arc::new(self.learner.actor_weights()),
            updates: self.learner.updates(),
            steps: self.book.steps,
            log: self.book.log,
            candidates: self.book.candidates,
            stopped,
        }
    }
}

/// Trains on `config` with `cfg`: the warm start (when `demo_episodes` > 0),
/// then fine-tuning (when `episodes` > 0) until its episode or time budget,
/// early convergence, or `stop` (Ctrl-C) ends it.
pub fn run(
    config: &Arc<EnvConfig>,
    cfg: &TrainConfig,
    stop: &AtomicBool,
    progress: Progress<'_>,
) -> Result<RunResult, TrainError> {
    run_with(config, cfg, stop, progress, None, None)
}

/// [`run`], checkpointing fine-tuning as `plan` says, or going on from the
/// checkpoint `resume` (no warm start then: it was done before the first
/// checkpoint). See `learn::checkpoint` for what resumes exactly.
pub fn run_with(
    config: &Arc<EnvConfig>,
    cfg: &TrainConfig,
    stop: &AtomicBool,
    progress: Progress<'_>,
    plan: Option<Plan>,
    resume: Option<Saved>,
) -> Result<RunResult, TrainError> {
    let resuming = resume.is_some();
    let mut t = match resume {
        Some(saved) => Training::resume(config, cfg, saved)?,
        None => Training::new(config, cfg)?,
    };
    t.plan = plan;
    if cfg.demo_episodes > 0 && !resuming {
        t.warm_start(stop)?;
    }
    let stopped = if cfg.episodes == 0 {
        "warm start only".to_string()
    } else {
        t.fine_tune(stop, progress)?
    };
    Ok(t.finish(stopped))
}
