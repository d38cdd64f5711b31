//! APC (paper Algorithms 1 and 2): K worker threads run whole episodes
//! with the newest actor they were handed; the host trains without pause.

use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc;
use std::time::Duration;

use super::RolloutState;
use super::{Progress, Training};
use crate::learn::error::TrainError;
use crate::learn::replay::n_step;
use crate::learn::rollout::{EpisodeData, Noise};
use crate::policy::{Actor, ActorWeights};

struct Job {
    actor: Arc<Actor>,
    version: u64,
    /// The episode's noise variance, when it decays per episode.
    noise: Option<f64>,
}

/// The worker threads: a job sender per worker, the receiver of their
/// finished episodes, and the threads.
struct Workers {
    jobs: Vec<mpsc::Sender<Job>>,
    done: mpsc::Receiver<Done>,
    handles: Vec<std::thread::JoinHandle<()>>,
}

/// The parameters last handed to workers: the weights, their actor and
/// the learner's update count they were taken at.
struct Handed {
    weights: Arc<ActorWeights>,
    actor: Arc<Actor>,
    version: u64,
}

struct Done {
    worker: usize,
    version: u64,
    data: EpisodeData,
    noise_variance: f64,
}

impl Training {
    /// The noise variance of the host's next episode, when it decays per
    /// episode.
    pub(super) fn episode_noise(&self) -> Option<f64> {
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

    /// APC: K worker threads run whole episodes with the newest actor they
    /// were handed; the host trains without pause, keeping at most
    /// `updates_per_step` updates per collected step.
    pub(super) fn apc(
        &mut self,
        stop: &AtomicBool,
        progress: Progress<'_>,
    ) -> Result<String, TrainError> {
        let k = self.cfg.worker_count();
        let resumed = self.resumed.take();
        // A resumed run's workers start new streams (the episode count in
        // their seed), with the noise they had.
        let offset = if resumed.is_some() {
            self.book.log.len() as u64
        } else {
            0
        };
        let Workers {
            jobs: job_txs,
            done: done_rx,
            handles,
        } = self.spawn_workers(k, offset, resumed.as_deref());
        let mut handed = self.handed(0)?;
        let mut used: Vec<Arc<ActorWeights>> = vec![Arc::clone(&handed.weights); k];
        for tx in &job_txs {
            let _ = tx.send(self.job(&handed));
        }
        let mut pending: VecDeque<usize> = VecDeque::new();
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
            let converged = self.take_episodes(incoming, &used, &mut pending, &mut *progress);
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
                if handed.version != self.learner.updates() {
                    handed = self.handed(self.learner.updates())?;
                }
                used[w] = Arc::clone(&handed.weights);
                let _ = job_txs[w].send(self.job(&handed));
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

    /// Starts `k` workers, each with its own rollout seed (a resumed run's
    /// offset by the episodes it had) and noise variance (a resumed run's
    /// as saved).
    fn spawn_workers(
        &mut self,
        k: usize,
        offset: u64,
        resumed: Option<&[RolloutState]>,
    ) -> Workers {
        self.worker_noise = vec![self.cfg.noise_variance; k];
        if let Some(r) = resumed {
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
        Workers {
            jobs: job_txs,
            done: done_rx,
            handles,
        }
    }

    /// Takes finished episodes into the replay buffer and the book (the
    /// rest once the episode budget is spent are dropped), marking their
    /// workers as waiting for parameters; whether the run converged.
    fn take_episodes(
        &mut self,
        incoming: Vec<Done>,
        used: &[Arc<ActorWeights>],
        pending: &mut VecDeque<usize>,
        progress: Progress<'_>,
    ) -> bool {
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
        converged
    }

    /// The learner's actor now, as handed to workers under `version`.
    fn handed(&self, version: u64) -> Result<Handed, TrainError> {
        let weights = Arc::new(self.learner.actor_weights());
        let actor = Arc::new(Actor::new(&weights, &self.norm)?);
        Ok(Handed {
            weights,
            actor,
            version,
        })
    }

    /// A worker's next episode with the parameters `h`.
    fn job(&self, h: &Handed) -> Job {
        Job {
            actor: Arc::clone(&h.actor),
            version: h.version,
            noise: self.episode_noise(),
        }
    }
}
