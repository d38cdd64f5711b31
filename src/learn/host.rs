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

use super::config::{Algorithm, TrainConfig};
use super::ddpg::Learner;
use super::error::TrainError;
use super::replay::{Batch, Replay, n_step};
use super::rollout::{EpisodeData, Noise, Rollout};
use crate::env::{Env, EnvConfig};
use crate::policy::{Actor, ActorWeights, Normalization};

/// One finished training episode, as the host logs it.
#[derive(Debug, Clone, PartialEq)]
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
        })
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
            Noise::new(c.noise_variance, c.noise_decay, c.noise_min_variance),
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
    fn plain(&mut self, stop: &AtomicBool, progress: Progress<'_>) -> Result<String, TrainError> {
        let mut rollout = self.rollout(self.cfg.seed);
        let mut weights = Arc::new(self.learner.actor_weights());
        let mut actor = Actor::new(&weights, &self.norm)?;
        let mut owed = 0.0;
        let mut episode_start = Arc::clone(&weights);
        let mut version = 0;
        let warm = self.cfg.warmup.max(self.cfg.batch);
        loop {
            if let Some(why) = self.out_of_budget(stop) {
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
                episode_start = Arc::clone(&weights);
                version = self.learner.updates();
                if converged {
                    return Ok("converged".into());
                }
            }
        }
    }

    /// APC: K worker threads run whole episodes with the newest actor they
    /// were handed; the host trains without pause, keeping at most
    /// `updates_per_step` updates per collected step.
    fn apc(&mut self, stop: &AtomicBool, progress: Progress<'_>) -> Result<String, TrainError> {
        let k = self.cfg.worker_count();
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
                .wrapping_add(w as u64 + 1);
            let mut rollout = self.rollout(seed);
            handles.push(std::thread::spawn(move || {
                // Run whole episodes with the newest actor, hand them over,
                // wait for fresh parameters.
                while let Ok(job) = job_rx.recv() {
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
            });
        }
        let mut pending: std::collections::VecDeque<usize> = Default::default();
        let warm = self.cfg.warmup.max(self.cfg.batch);
        let per_step = self.cfg.updates_per_step;
        let stopped = loop {
            if let Some(why) = self.out_of_budget(stop) {
                break why;
            }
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
                pending.push_back(d.worker);
            }
            if converged {
                break "converged".to_string();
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
    let mut t = Training::new(config, cfg)?;
    if cfg.demo_episodes > 0 {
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
