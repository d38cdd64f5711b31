//! The host (paper Algorithm 1): owns the networks and the replay buffer and
//! trains without pause, while K workers run whole episodes with the newest
//! actor it handed them (APC); or plain DDPG, one environment stepped in
//! lockstep with the updates.
//!
//! A run has phases, each a method of [`Training`]: the warm start (the
//! teacher's demonstrations, DAgger rounds), then fine-tuning with DDPG or
//! TD3 in the APC structure or plainly. The direct search that follows is
//! `learn::search`.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tch::Tensor;

use super::checkpoint::{self, BookState, Plan, RolloutState, RunState, Saved};
use super::config::{Algorithm, TrainConfig};
use super::ddpg::Learner;
use super::error::TrainError;
use super::replay::{Batch, Replay, n_step};
use super::rng_state::RngState;
use super::rollout::{EpisodeData, Noise, Rollout};
use crate::env::{Env, EnvConfig};
use crate::policy::{Actor, ActorWeights, Normalization};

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

struct Job {
    actor: Arc<Actor>,
    version: u64,
    /// The episode's noise variance, when it decays per episode.
    noise: Option<f64>,
}

struct Done {
    worker: usize,
    version: u64,
    data: EpisodeData,
    noise_variance: f64,
}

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

struct Book {
    cfg: TrainConfig,
    config: Arc<EnvConfig>,
    norm: Normalization,
    start: Instant,
    log: Vec<EpisodeLog>,
    rewards: std::collections::VecDeque<f64>,
    candidates: Vec<Candidate>,
    best_test: f64,
    since_best: u64,
    steps: u64,
}

impl Book {
    fn keep(&mut self, c: Candidate) {
        self.candidates.push(c);
        self.candidates.sort_by(|a, b| b.merit.total_cmp(&a.merit));
        self.candidates.truncate(self.cfg.keep.max(1) * 2);
    }

    /// Runs a greedy test of `w`; keeps it as a candidate when it beats the
    /// best test so far. Returns its SC and whether it did.
    fn test_and_keep(&mut self, w: Arc<ActorWeights>, version: u64) -> (f64, bool) {
        let (sc, _) = greedy(&self.config, &w, &self.norm, &self.cfg);
        if sc <= self.best_test {
            return (sc, false);
        }
        self.best_test = sc;
        // Normalised like a reward sum so it ranks with the others.
        let nu = self.config.crowd.len() as f64;
        self.keep(Candidate {
            weights: w,
            merit: sc / nu.powf(self.config.params.beta) + 1e6,
            version,
        });
        (sc, true)
    }

    /// Logs an episode; returns whether training should stop (converged).
    #[allow(clippy::too_many_arguments)]
    fn episode(
        &mut self,
        worker: usize,
        version: u64,
        data: &EpisodeData,
        noise_variance: f64,
        learner: &Learner,
        used: Option<&Arc<ActorWeights>>,
        progress: Progress<'_>,
    ) -> bool {
        self.steps += data.transitions.len() as u64;
        self.rewards.push_back(data.reward);
        if self.rewards.len() > 100 {
            self.rewards.pop_front();
        }
        let episode = self.log.len() as u64 + 1;
        // Keep the agents with the best episode rewards.
        let worst_kept = self
            .candidates
            .iter()
            .map(|c| c.merit)
            .fold(f64::INFINITY, f64::min);
        if let Some(w) = used
            && (self.candidates.len() < self.cfg.keep || data.reward > worst_kept)
        {
            self.keep(Candidate {
                weights: Arc::clone(w),
                merit: data.reward,
                version,
            });
        }
        let mut test_score = None;
        let mut stop = false;
        if episode.is_multiple_of(self.cfg.eval_every) && learner.updates() > 0 {
            let (sc, better) =
                self.test_and_keep(Arc::new(learner.actor_weights()), learner.updates());
            test_score = Some(sc);
            if better {
                self.since_best = 0;
            } else {
                self.since_best += 1;
                stop = self.cfg.patience > 0 && self.since_best >= self.cfg.patience;
            }
        }
        let entry = EpisodeLog {
            episode,
            worker,
            actor_version: version,
            steps: data.transitions.len(),
            reward: data.reward,
            smoothed: self.rewards.iter().sum::<f64>() / self.rewards.len() as f64,
            noise_variance,
            updates: learner.updates(),
            elapsed_s: self.start.elapsed().as_secs_f64(),
            test_score,
        };
        progress(&entry);
        self.log.push(entry);
        stop
    }
}

/// The labels (`width` values per row) of the sampled demonstration `rows`.
fn gather_labels(rows: &[usize], labels: &[f32], width: usize, out: &mut Vec<f32>) {
    out.clear();
    for &r in rows {
        out.extend_from_slice(&labels[r * width..(r + 1) * width]);
    }
}

/// One teacher's clone: its best round's greedy score, its learner, its
/// demonstrations and their labels.
struct TeacherClone {
    score: f64,
    learner: Learner,
    replay: Replay,
    imitation: (usize, Vec<f32>),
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
}

impl Training {
    fn new(config: &Arc<EnvConfig>, cfg: &TrainConfig) -> Result<Self, TrainError> {
        cfg.validate()?;
        let norm = Normalization::for_scenario(config);
        let n = config.uavs.len();
        let sdim = config.layout.dim(n);
        let adim = 2 * n;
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
        })
    }

    /// A run restored from `saved` (made by a run of the same `config` and
    /// `cfg`); fine-tuning goes on from it.
    fn resume(
        config: &Arc<EnvConfig>,
        cfg: &TrainConfig,
        saved: Saved,
    ) -> Result<Self, TrainError> {
        let Saved { state, tensors } = saved;
        let mut t = Self::new(config, cfg)?;
        t.learner.restore(&state.learner, &tensors)?;
        t.learner.set_actor_lr(cfg.actor_lr);
        t.learner.set_actor_l2(cfg.l2);
        let n = config.uavs.len();
        t.replay = checkpoint::replay_from(&tensors, state.replay, config.layout.dim(n), 2 * n)?;
        t.rng = state
            .host_rng
            .try_rng()
            .ok_or_else(|| TrainError::Checkpoint("the host's stream is malformed".into()))?;
        if let Some(rows) = state.imitation_rows {
            let labels = tensors
                .get("imitation.labels")
                .ok_or_else(|| TrainError::Checkpoint("no tensor imitation.labels".into()))?;
            let labels = Vec::<f32>::try_from(labels.flatten(0, -1))
                .map_err(|e| TrainError::Checkpoint(format!("imitation.labels: {e}")))?;
            t.imitation = Some((rows, labels));
        }
        let b = state.book;
        for (i, &(merit, version)) in b.candidates.iter().enumerate() {
            let weights = Arc::new(checkpoint::weights_from(
                &tensors,
                &format!("candidate.{i}"),
            )?);
            t.book.candidates.push(Candidate {
                weights,
                merit,
                version,
            });
        }
        t.book.log = b.log;
        t.book.rewards = b.rewards.into();
        t.book.best_test = b.best_test.unwrap_or(f64::NEG_INFINITY);
        t.book.since_best = b.since_best;
        t.book.steps = b.steps;
        let elapsed = Duration::from_secs_f64(state.elapsed_s.max(0.0));
        t.book.start = Instant::now()
            .checked_sub(elapsed)
            .unwrap_or_else(Instant::now);
        t.resumed = Some(state.rollouts);
        t.resumed_owed = state.owed;
        Ok(t)
    }

    /// Writes a checkpoint when one is planned and due (or `now`), with
    /// the workers' `rollouts` and plain DDPG's `owed` updates.
    fn checkpoint(
        &mut self,
        rollouts: Vec<RolloutState>,
        owed: f64,
        now: bool,
    ) -> Result<(), TrainError> {
        let Some(plan) = &self.plan else {
            return Ok(());
        };
        if !now && self.last_checkpoint.elapsed().as_secs_f64() < plan.every_s {
            return Ok(());
        }
        let (learner, mut tensors) = self.learner.state();
        tensors.extend(checkpoint::replay_tensors(&self.replay));
        if let Some((_, labels)) = &self.imitation {
            tensors.push(("imitation.labels".into(), Tensor::from_slice(labels)));
        }
        for (i, c) in self.book.candidates.iter().enumerate() {
            tensors.extend(checkpoint::weights_tensors(
                &format!("candidate.{i}"),
                &c.weights,
            ));
        }
        let b = &self.book;
        let state = RunState {
            format: checkpoint::FORMAT.into(),
            command: plan.command.clone(),
            scenario_sha256: plan.scenario_sha256.clone(),
            config: self.cfg.clone(),
            elapsed_s: b.start.elapsed().as_secs_f64(),
            learner,
            host_rng: RngState::of(&self.rng),
            rollouts,
            owed,
            replay: self.replay.meta(),
            imitation_rows: self.imitation.as_ref().map(|(m, _)| *m),
            book: BookState {
                log: b.log.clone(),
                rewards: b.rewards.iter().copied().collect(),
                best_test: b.best_test.is_finite().then_some(b.best_test),
                since_best: b.since_best,
                steps: b.steps,
                candidates: b.candidates.iter().map(|c| (c.merit, c.version)).collect(),
            },
        };
        checkpoint::write(&plan.dir, &state, &tensors)?;
        self.last_checkpoint = Instant::now();
        Ok(())
    }

    fn width(&self) -> usize {
        3 * self.config.uavs.len()
    }

    fn rollout(&self, seed: u64) -> Rollout {
        let c = &self.cfg;
        Rollout::new(
            Env::new(Arc::clone(&self.config)),
            self.norm.clone(),
            c.action_space(&self.config),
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

    /// Warm start: each teacher is cloned by a fresh actor, from its
    /// demonstrations and then DAgger rounds in which the actor acts and the
    /// teacher labels (the actor regressed on all labels so far). Every
    /// round's actor is a candidate; fine-tuning goes on from the learner
    /// of the teacher whose clone scored best.
    fn warm_start(&mut self, stop: &AtomicBool) -> Result<(), TrainError> {
        let teachers = super::demo::Teacher::all(&self.config, &self.cfg)?;
        let mut best: Option<TeacherClone> = None;
        for teacher in teachers {
            let n = self.config.uavs.len();
            let sdim = self.config.layout.dim(n);
            let mut learner = Learner::new(&self.cfg, sdim, 2 * n)?;
            let mut replay = Replay::new(self.cfg.buffer, sdim, 2 * n);
            let (score, imitation) =
                self.clone_teacher(teacher, &mut learner, &mut replay, stop)?;
            if best.as_ref().is_none_or(|b| score > b.score) {
                best = Some(TeacherClone {
                    score,
                    learner,
                    replay,
                    imitation,
                });
            }
        }
        if let Some(TeacherClone {
            learner,
            replay,
            imitation,
            ..
        }) = best
        {
            self.learner = learner;
            self.replay = replay;
            self.imitation = Some(imitation);
        }
        self.learner.set_actor_lr(self.cfg.actor_lr);
        self.learner.set_actor_l2(self.cfg.l2);
        Ok(())
    }

    /// Clones `teacher` into `learner` (the demonstrations go into
    /// `replay`); returns the best round's greedy score and the
    /// demonstrations' count and labels.
    fn clone_teacher(
        &mut self,
        mut teacher: super::demo::Teacher,
        learner: &mut Learner,
        replay: &mut Replay,
        stop: &AtomicBool,
    ) -> Result<(f64, (usize, Vec<f32>)), TrainError> {
        let cfg = self.cfg.clone();
        let mut demos = super::demo::Demos::default();
        teacher.collect(cfg.demo_episodes, None, &mut demos);
        let mut pushed = 0;
        let mut label = Vec::new();
        let width = self.width();
        let per_round = cfg.bc_updates / (cfg.dagger_rounds + 1);
        learner.set_actor_lr(cfg.bc_lr);
        learner.set_actor_l2(cfg.bc_l2);
        let mut best = f64::NEG_INFINITY;
        for round in 0..=cfg.dagger_rounds {
            if round > 0 {
                let actor = Actor::new(&learner.actor_weights(), &self.norm)?;
                teacher.collect((cfg.demo_episodes / 2).max(1), Some(&actor), &mut demos);
            }
            for t in &demos.transitions[pushed..] {
                replay.push(t);
            }
            pushed = demos.transitions.len();
            let mut bc_loss = 0.0;
            for _ in 0..per_round {
                if stop.load(Ordering::Relaxed) {
                    break;
                }
                replay.sample_first(
                    cfg.batch,
                    pushed,
                    &mut self.rng,
                    &mut self.batch,
                    &mut self.demo_rows,
                );
                gather_labels(&self.demo_rows, &demos.labels, width, &mut label);
                bc_loss = learner.bc_update(&self.batch, &label).actor;
            }
            let w = Arc::new(learner.actor_weights());
            let (sc, _) = self.book.test_and_keep(w, learner.updates());
            best = best.max(sc);
            if std::env::var_os("UAVREG_TRAIN_DEBUG").is_some() {
                eprintln!(
                    "warm start round {round}: {pushed} labels, loss {bc_loss:.5}; teacher {} SC {:.0}; actor SC {sc:.0}",
                    demos.teacher, demos.score
                );
            }
        }
        Ok((best, (pushed, demos.labels)))
    }

    /// One fine-tuning update on a batch of the buffer, with the imitation
    /// term on a batch of demonstrations when there are any and it weighs.
    fn update(&mut self) {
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
    fn out_of_budget(&self, stop: &AtomicBool) -> Option<String> {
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

    /// Plain DDPG/TD3: one environment stepped in lockstep with the updates.
    /// Checkpointed between episodes, it resumes exactly.
    fn plain(&mut self, stop: &AtomicBool, progress: Progress<'_>) -> Result<String, TrainError> {
        let mut rollout = self.rollout(self.cfg.seed);
        let mut owed = 0.0;
        if let Some(r) = self.resumed.take().and_then(|r| r.into_iter().next()) {
            rollout.set_rng(
                r.rng
                    .try_rng()
                    .unwrap_or_else(|| ChaCha8Rng::seed_from_u64(0)),
            );
            rollout.noise_mut().set_variance(r.noise_variance);
            owed = self.resumed_owed;
        }
        let mut weights = Arc::new(self.learner.actor_weights());
        let mut actor = Actor::new(&weights, &self.norm)?;
        let mut episode_start = Arc::clone(&weights);
        let mut version = self.learner.updates();
        let warm = self.cfg.warmup.max(self.cfg.batch);
        let state = |r: &Rollout| {
            vec![RolloutState {
                rng: r.rng_state(),
                noise_variance: r.noise_variance(),
            }]
        };
        loop {
            if let Some(why) = self.out_of_budget(stop) {
                self.checkpoint(state(&rollout), owed, true)?;
                return Ok(why);
            }
            let (t, done) = rollout.step(&actor, false);
            if self.cfg.n_step == 1 {
                self.replay.push(&t);
            }
            if self.replay.len() >= warm {
                owed += self.cfg.updates_per_step;
                while owed >= 1.0 {
                    self.update();
                    owed -= 1.0;
                }
                weights = Arc::new(self.learner.actor_weights());
                actor = Actor::new(&weights, &self.norm)?;
            }
            if let Some(ep) = done {
                if self.cfg.n_step > 1 {
                    for t in n_step(&ep.transitions, self.cfg.n_step) {
                        self.replay.push(&t);
                    }
                }
                let var = rollout.noise_variance();
                let converged = self.book.episode(
                    0,
                    version,
                    &ep,
                    var,
                    &self.learner,
                    Some(&episode_start),
                    &mut *progress,
                );
                if self.cfg.noise_per_episode {
                    rollout.noise_mut().at_episode(self.book.log.len() as u64);
                }
                episode_start = Arc::clone(&weights);
                version = self.learner.updates();
                if converged {
                    self.checkpoint(state(&rollout), owed, true)?;
                    return Ok("converged".into());
                }
                self.checkpoint(state(&rollout), owed, false)?;
            }
        }
    }

    /// The noise variance of the host's next episode, when it decays per
    /// episode.
    fn episode_noise(&self) -> Option<f64> {
        self.cfg.noise_per_episode.then(|| {
            let mut n = Noise::new(
                self.cfg.noise_variance,
                self.cfg.noise_decay,
                self.cfg.noise_min_variance,
            );
            n.at_episode(self.book.log.len() as u64);
            n.variance()
        })
    }

    /// APC's workers' state for a checkpoint: their noise (their streams
    /// are not the host's to read; a resumed run starts new ones).
    fn worker_states(&self) -> Vec<RolloutState> {
        let fresh = ChaCha8Rng::seed_from_u64(self.cfg.seed ^ self.book.log.len() as u64);
        self.worker_noise
            .iter()
            .map(|&noise_variance| RolloutState {
                rng: RngState::of(&fresh),
                noise_variance,
            })
            .collect()
    }

    /// APC: K worker threads run whole episodes with the newest actor they
    /// were handed; the host trains without pause, keeping at most
    /// `updates_per_step` updates per collected step.
    fn apc(&mut self, stop: &AtomicBool, progress: Progress<'_>) -> Result<String, TrainError> {
        let k = self.cfg.worker_count();
        let resumed = self.resumed.take();
        // A resumed run's workers start new streams (the episode count in
        // their seed), with the noise they had.
        let offset = if resumed.is_some() {
            self.book.log.len() as u64
        } else {
            0
        };
        self.worker_noise = vec![self.cfg.noise_variance; k];
        if let Some(r) = &resumed {
            for (w, s) in r.iter().take(k).enumerate() {
                self.worker_noise[w] = s.noise_variance;
            }
        }
        let (done_tx, done_rx) = mpsc::channel::<Done>();
        let mut job_txs = Vec::new();
        let mut handles = Vec::new();
        for w in 0..k {
            let (job_tx, job_rx) = mpsc::channel::<Job>();
            job_txs.push(job_tx);
            let done_tx = done_tx.clone();
            let seed = self
                .cfg
                .seed
                .wrapping_mul(1_000_003)
                .wrapping_add(w as u64 + 1)
                .wrapping_add(offset.wrapping_mul(0x9E37_79B9));
            let mut rollout = self.rollout(seed);
            rollout.noise_mut().set_variance(self.worker_noise[w]);
            handles.push(std::thread::spawn(move || {
                // Run whole episodes with the newest actor, hand them over,
                // wait for fresh parameters.
                while let Ok(job) = job_rx.recv() {
                    if let Some(v) = job.noise {
                        rollout.noise_mut().set_variance(v);
                    }
                    let data = rollout.episode(&job.actor, false);
                    let done = Done {
                        worker: w,
                        version: job.version,
                        data,
                        noise_variance: rollout.noise_variance(),
                    };
                    if done_tx.send(done).is_err() {
                        break;
                    }
                }
            }));
        }
        drop(done_tx);
        let mut weights = Arc::new(self.learner.actor_weights());
        let mut actor = Arc::new(Actor::new(&weights, &self.norm)?);
        let mut weights_version = 0;
        let mut used: Vec<Arc<ActorWeights>> = vec![Arc::clone(&weights); k];
        for tx in &job_txs {
            let _ = tx.send(Job {
                actor: Arc::clone(&actor),
                version: 0,
                noise: self.episode_noise(),
            });
        }
        let mut pending: std::collections::VecDeque<usize> = Default::default();
        let warm = self.cfg.warmup.max(self.cfg.batch);
        let per_step = self.cfg.updates_per_step;
        let stopped = loop {
            if let Some(why) = self.out_of_budget(stop) {
                break why;
            }
            let logged = self.book.log.len();
            let allowed = per_step * self.book.steps as f64;
            let train_now = self.replay.len() >= warm && (self.learner.updates() as f64) < allowed;
            // Finished episodes; wait briefly for one when there is nothing
            // to train on.
            let mut incoming = Vec::new();
            if !train_now && let Ok(d) = done_rx.recv_timeout(Duration::from_millis(20)) {
                incoming.push(d);
            }
            incoming.extend(done_rx.try_iter());
            let mut converged = false;
            for d in incoming {
                if self.book.log.len() as u64 >= self.cfg.episodes {
                    break; // over budget: the rest are not used
                }
                for t in n_step(&d.data.transitions, self.cfg.n_step) {
                    self.replay.push(&t);
                }
                converged |= self.book.episode(
                    d.worker,
                    d.version,
                    &d.data,
                    d.noise_variance,
                    &self.learner,
                    Some(&used[d.worker]),
                    &mut *progress,
                );
                self.worker_noise[d.worker] = d.noise_variance;
                pending.push_back(d.worker);
            }
            if converged {
                break "converged".to_string();
            }
            if self.book.log.len() != logged {
                self.checkpoint(self.worker_states(), 0.0, false)?;
            }
            let allowed = per_step * self.book.steps as f64;
            let can_train = self.replay.len() >= warm;
            // Hand fresh parameters to waiting workers once the host has
            // caught up with the steps collected (at once before training).
            while !pending.is_empty() && (!can_train || self.learner.updates() as f64 >= allowed) {
                let w = pending.pop_front().expect("non-empty");
                if weights_version != self.learner.updates() {
                    weights = Arc::new(self.learner.actor_weights());
                    actor = Arc::new(Actor::new(&weights, &self.norm)?);
                    weights_version = self.learner.updates();
                }
                used[w] = Arc::clone(&weights);
                let _ = job_txs[w].send(Job {
                    actor: Arc::clone(&actor),
                    version: weights_version,
                    noise: self.episode_noise(),
                });
            }
            if can_train && (self.learner.updates() as f64) < allowed {
                self.update();
            }
        };
        drop(job_txs);
        for h in handles {
            let _ = h.join();
        }
        self.checkpoint(self.worker_states(), 0.0, true)?;
        Ok(stopped)
    }

    fn finish(self, stopped: String) -> RunResult {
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
        match cfg.algorithm {
            Algorithm::Ddpg => t.plain(stop, progress)?,
            Algorithm::Apc => t.apc(stop, progress)?,
        }
    };
    Ok(t.finish(stopped))
}
