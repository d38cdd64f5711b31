//! The host (paper Algorithm 1): owns the networks and the replay buffer and
//! trains without pause, while K workers run whole episodes with the newest
//! actor it handed them (APC); or plain DDPG, one environment stepped in
//! lockstep with the updates.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::config::{Algorithm, TrainConfig};
use super::ddpg::Learner;
use super::replay::{Batch, Replay};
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
    /// The demonstrations: planner lead, its episode score, transitions.
    pub demo: Option<(u32, f64, usize)>,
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

/// Scores a weight set by one greedy episode (the environment is
/// deterministic): SC = Σ_{t≥1} n_t^β.
pub fn greedy_score(
    config: &Arc<EnvConfig>,
    w: &ActorWeights,
    norm: &Normalization,
    cfg: &TrainConfig,
) -> (f64, Vec<usize>) {
    let actor = Actor::new(w, norm).expect("exported weights are valid");
    let mut r = Rollout::new(
        Env::new(Arc::clone(config)),
        norm.clone(),
        cfg.edge,
        Noise::new(0.0, 1.0, 0.0),
        0,
    );
    let ep = r.episode(&actor, true);
    let beta = config.params.beta;
    let sc = ep.served[1..].iter().map(|&n| (n as f64).powf(beta)).sum();
    (sc, ep.served)
}

struct Book<'a> {
    cfg: &'a TrainConfig,
    config: &'a Arc<EnvConfig>,
    norm: &'a Normalization,
    start: Instant,
    log: Vec<EpisodeLog>,
    rewards: std::collections::VecDeque<f64>,
    candidates: Vec<Candidate>,
    best_test: f64,
    since_best: u64,
    steps: u64,
    demo: Option<(u32, f64, usize)>,
}

impl Book<'_> {
    fn keep(&mut self, c: Candidate) {
        self.candidates.push(c);
        self.candidates.sort_by(|a, b| b.merit.total_cmp(&a.merit));
        self.candidates.truncate(self.cfg.keep.max(1) * 2);
    }

    /// Runs a greedy test of `w`; keeps it as a candidate when it beats the
    /// best test so far. Returns its SC and whether it did.
    fn test_and_keep(&mut self, w: Arc<ActorWeights>, version: u64) -> (f64, bool) {
        let (sc, _) = greedy_score(self.config, &w, self.norm, self.cfg);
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

/// Trains on `config` with `cfg` until the episode or time budget, early
/// convergence, or `stop` (Ctrl-C) ends it.
pub fn run(
    config: &Arc<EnvConfig>,
    cfg: &TrainConfig,
    stop: &AtomicBool,
    progress: Progress<'_>,
) -> Result<RunResult, String> {
    cfg.validate()?;
    let norm = Normalization::for_scenario(config);
    let n = config.uavs.len();
    let sdim = config.layout.dim(n);
    let adim = 2 * n;
    let mut learner = Learner::new(cfg, sdim, adim)?;
    let mut replay = Replay::new(cfg.buffer, sdim, adim);
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x5EED);
    let mut batch = Batch::default();
    let deadline = Duration::from_secs_f64(cfg.max_minutes * 60.0);
    let mut book = Book {
        cfg,
        config,
        norm: &norm,
        start: Instant::now(),
        log: Vec::new(),
        rewards: Default::default(),
        candidates: Vec::new(),
        best_test: f64::NEG_INFINITY,
        since_best: 0,
        steps: 0,
        demo: None,
    };
    // Warm start from the planner's demonstrations (both algorithms): its
    // episodes, then DAgger rounds in which the warm-started actor acts and
    // the planner labels; the actor is regressed on all labels so far.
    let mut imitation: Option<(usize, Vec<f32>)> = None;
    if cfg.demo_episodes > 0 {
        let mut teacher = super::demo::Teacher::new(config, cfg);
        let mut demos = super::demo::Demos::default();
        teacher.collect(cfg.demo_episodes, None, &mut demos);
        let mut pushed = 0;
        let mut rows = Vec::new();
        let mut label = Vec::new();
        let width = 3 * n;
        let per_round = cfg.bc_updates / (cfg.dagger_rounds + 1);
        learner.set_actor_lr(cfg.bc_lr);
        learner.set_actor_l2(cfg.bc_l2);
        for round in 0..=cfg.dagger_rounds {
            if round > 0 {
                let actor = Actor::new(&learner.actor_weights(), &norm)?;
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
                replay.sample_first(cfg.batch, pushed, &mut rng, &mut batch, &mut rows);
                gather_labels(&rows, &demos.labels, width, &mut label);
                bc_loss = learner.bc_update(&batch, &label).actor;
            }
            if std::env::var_os("UAVREG_TRAIN_DEBUG").is_some() {
                let (sc, served) = greedy_score(config, &learner.actor_weights(), &norm, cfg);
                eprintln!(
                    "warm start round {round}: {pushed} labels, loss {bc_loss:.5}; planner lead {} SC {:.0}; actor SC {sc:.0}, served {:?}",
                    demos.lead,
                    demos.score,
                    &served[..served.len().min(30)]
                );
            }
        }
        learner.set_actor_lr(cfg.actor_lr);
        learner.set_actor_l2(cfg.l2);
        // The warm-started actor is the first candidate: DDPG proper has to
        // beat its greedy test to replace it.
        book.test_and_keep(Arc::new(learner.actor_weights()), learner.updates());
        book.demo = Some((demos.lead, demos.score, pushed));
        imitation = Some((pushed, demos.labels));
    }
    let noise = || Noise::new(cfg.noise_variance, cfg.noise_decay, cfg.noise_min_variance);
    let mut demo_batch = Batch::default();
    let mut demo_rows = Vec::new();
    let mut demo_labels = Vec::new();
    let mut update = |learner: &mut Learner, replay: &Replay| {
        replay.sample(cfg.batch, &mut rng, &mut batch);
        match &imitation {
            Some((m, labels)) if cfg.bc_weight > 0.0 => {
                let width = 3 * n;
                replay.sample_first(cfg.bc_batch, *m, &mut rng, &mut demo_batch, &mut demo_rows);
                gather_labels(&demo_rows, labels, width, &mut demo_labels);
                learner.update(&batch, Some((&demo_batch, &demo_labels, cfg.bc_weight)))
            }
            _ => learner.update(&batch, None),
        };
    };
    let stopped;
    match cfg.algorithm {
        Algorithm::Ddpg => {
            let mut rollout = Rollout::new(
                Env::new(Arc::clone(config)),
                norm.clone(),
                cfg.edge,
                noise(),
                cfg.seed,
            );
            let mut weights = Arc::new(learner.actor_weights());
            let mut actor = Actor::new(&weights, &norm)?;
            let mut owed = 0.0;
            let mut episode_start = Arc::clone(&weights);
            let mut version = 0;
            stopped = loop {
                if stop.load(Ordering::Relaxed) {
                    break "interrupted".to_string();
                }
                if book.start.elapsed() > deadline {
                    break "time budget".to_string();
                }
                let (t, done) = rollout.step(&actor, false);
                replay.push(&t);
                if replay.len() >= cfg.warmup.max(cfg.batch) {
                    owed += cfg.updates_per_step;
                    while owed >= 1.0 {
                        update(&mut learner, &replay);
                        owed -= 1.0;
                    }
                    weights = Arc::new(learner.actor_weights());
                    actor = Actor::new(&weights, &norm)?;
                }
                if let Some(ep) = done {
                    let var = rollout.noise_variance();
                    let converged = book.episode(
                        0,
                        version,
                        &ep,
                        var,
                        &learner,
                        Some(&episode_start),
                        &mut *progress,
                    );
                    episode_start = Arc::clone(&weights);
                    version = learner.updates();
                    if converged {
                        break "converged".to_string();
                    }
                    if book.log.len() as u64 >= cfg.episodes {
                        break "episode budget".to_string();
                    }
                }
            };
        }
        Algorithm::Apc => {
            let k = cfg.worker_count();
            let (done_tx, done_rx) = mpsc::channel::<Done>();
            let mut job_txs = Vec::new();
            let mut handles = Vec::new();
            for w in 0..k {
                let (job_tx, job_rx) = mpsc::channel::<Job>();
                job_txs.push(job_tx);
                let done_tx = done_tx.clone();
                let mut rollout = Rollout::new(
                    Env::new(Arc::clone(config)),
                    norm.clone(),
                    cfg.edge,
                    noise(),
                    cfg.seed.wrapping_mul(1_000_003).wrapping_add(w as u64 + 1),
                );
                handles.push(std::thread::spawn(move || {
                    // Run whole episodes with the newest actor, hand them
                    // over, wait for fresh parameters.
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
            let mut weights = Arc::new(learner.actor_weights());
            let mut actor = Arc::new(Actor::new(&weights, &norm)?);
            let mut weights_version = 0;
            let mut used: Vec<Arc<ActorWeights>> = vec![Arc::clone(&weights); k];
            for tx in &job_txs {
                let _ = tx.send(Job {
                    actor: Arc::clone(&actor),
                    version: 0,
                });
            }
            let mut pending: std::collections::VecDeque<usize> = Default::default();
            let warm = cfg.warmup.max(cfg.batch);
            stopped = loop {
                if stop.load(Ordering::Relaxed) {
                    break "interrupted".to_string();
                }
                if book.start.elapsed() > deadline {
                    break "time budget".to_string();
                }
                if book.log.len() as u64 >= cfg.episodes {
                    break "episode budget".to_string();
                }
                let allowed = cfg.updates_per_step * book.steps as f64;
                let train_now = replay.len() >= warm && (learner.updates() as f64) < allowed;
                // Finished episodes; wait briefly for one when there is
                // nothing to train on.
                let mut incoming = Vec::new();
                if !train_now && let Ok(d) = done_rx.recv_timeout(Duration::from_millis(20)) {
                    incoming.push(d);
                }
                incoming.extend(done_rx.try_iter());
                let mut converged = false;
                for d in incoming {
                    if book.log.len() as u64 >= cfg.episodes {
                        break; // over budget: the rest are not used
                    }
                    for t in &d.data.transitions {
                        replay.push(t);
                    }
                    converged |= book.episode(
                        d.worker,
                        d.version,
                        &d.data,
                        d.noise_variance,
                        &learner,
                        Some(&used[d.worker]),
                        &mut *progress,
                    );
                    pending.push_back(d.worker);
                }
                if converged {
                    break "converged".to_string();
                }
                let allowed = cfg.updates_per_step * book.steps as f64;
                let can_train = replay.len() >= warm;
                // Hand fresh parameters to waiting workers once the host has
                // caught up with the steps collected (at once before training).
                while !pending.is_empty() && (!can_train || learner.updates() as f64 >= allowed) {
                    let w = pending.pop_front().expect("non-empty");
                    if weights_version != learner.updates() {
                        weights = Arc::new(learner.actor_weights());
                        actor = Arc::new(Actor::new(&weights, &norm)?);
                        weights_version = learner.updates();
                    }
                    used[w] = Arc::clone(&weights);
                    let _ = job_txs[w].send(Job {
                        actor: Arc::clone(&actor),
                        version: weights_version,
                    });
                }
                if can_train && (learner.updates() as f64) < allowed {
                    update(&mut learner, &replay);
                }
            };
            drop(job_txs);
            for h in handles {
                let _ = h.join();
            }
        }
    }
    let last = Arc::new(learner.actor_weights());
    Ok(RunResult {
        wall_s: book.start.elapsed().as_secs_f64(),
        log: book.log,
        candidates: book.candidates,
        last,
        updates: learner.updates(),
        steps: book.steps,
        stopped,
        demo: book.demo,
    })
}
