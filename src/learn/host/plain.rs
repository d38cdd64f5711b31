//! Plain DDPG/TD3: one environment stepped in lockstep with the updates.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use super::{Progress, Training};
use crate::learn::checkpoint::RolloutState;
use crate::learn::error::TrainError;
use crate::learn::replay::n_step;
use crate::learn::rollout::Rollout;
use crate::policy::Actor;

impl Training {
    /// Plain DDPG/TD3: one environment stepped in lockstep with the updates.
    /// Checkpointed between episodes, it resumes exactly.
    pub(super) fn plain(
        &mut self,
        stop: &AtomicBool,
        progress: Progress<'_>,
    ) -> Result<String, TrainError> {
        let mut rollout = self.rollout(self.cfg.seed);
        let mut owed = 0.0;
        if let Some(r) = self.resumed.take().and_then(|r| r.into_iter().next()) {
            let rng = r.rng.try_rng().ok_or_else(|| {
                TrainError::Checkpoint("the worker's random stream is malformed".into())
            })?;
            rollout.set_rng(rng);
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
}
