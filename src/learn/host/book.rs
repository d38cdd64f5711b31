//! The book of a run: every episode's log row, the moving window of
//! rewards, the greedy tests and the candidates kept for the final choice.

use std::sync::Arc;
use std::time::Instant;

use super::{Candidate, EpisodeLog, FamilyRun, Progress, greedy};
use crate::env::EnvConfig;
use crate::learn::config::TrainConfig;
use crate::learn::ddpg::Learner;
use crate::learn::rollout::EpisodeData;
use crate::policy::{ActorWeights, Normalization};

pub(super) struct Book {
    pub(super) cfg: TrainConfig,
    pub(super) config: Arc<EnvConfig>,
    pub(super) norm: Normalization,
    pub(super) start: Instant,
    pub(super) log: Vec<EpisodeLog>,
    pub(super) rewards: std::collections::VecDeque<f64>,
    pub(super) candidates: Vec<Candidate>,
    pub(super) best_test: f64,
    pub(super) since_best: u64,
    pub(super) steps: u64,
    /// A residual policy's family days: its greedy tests are the mean
    /// ratio to the base over them, and episodes (each on its own day) do
    /// not rank by reward.
    pub(super) family: Option<FamilyRun>,
}

impl Book {
    pub(super) fn keep(&mut self, c: Candidate) {
        self.candidates.push(c);
        self.candidates.sort_by(|a, b| b.merit.total_cmp(&a.merit));
        self.candidates.truncate(self.cfg.keep.max(1) * 2);
    }

    /// Runs a greedy test of `w`; keeps it as a candidate when it beats the
    /// best test so far. Returns its SC (for a family run, the mean ratio to
    /// the base over the training days) and whether it did.
    pub(super) fn test_and_keep(&mut self, w: Arc<ActorWeights>, version: u64) -> (f64, bool) {
        let (sc, merit) = match &self.family {
            Some(f) => {
                use crate::learn::family::{BaseRun, mean_ratio};
                let r = mean_ratio(&f.days, &f.meta, &w, BaseRun::Fresh);
                (r, r)
            }
            None => {
                let (sc, _) = greedy(&self.config, &w, &self.norm, &self.cfg);
                // Normalised like a reward sum so it ranks with the others.
                let nu = self.config.crowd.len() as f64;
                (sc, sc / nu.powf(self.config.params.beta))
            }
        };
        if sc <= self.best_test {
            return (sc, false);
        }
        self.best_test = sc;
        self.keep(Candidate {
            weights: w,
            merit: merit + 1e6,
            version,
        });
        (sc, true)
    }

    /// Logs an episode; returns whether training should stop (converged).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn episode(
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
            && self.family.is_none()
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
