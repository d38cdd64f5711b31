//! A run's checkpoint written and read back (`learn::checkpoint` has the
//! format and says what resumes exactly).

use std::sync::Arc;
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tch::Tensor;

use super::{Candidate, Training};
use crate::env::EnvConfig;
use crate::learn::checkpoint::{self, BookState, RolloutState, RunState, Saved};
use crate::learn::config::TrainConfig;
use crate::learn::error::TrainError;
use crate::learn::rng_state::RngState;

impl Training {
    /// A run restored from `saved` (made by a run of the same `config` and
    /// `cfg`); fine-tuning goes on from it.
    pub(super) fn resume(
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
    pub(super) fn checkpoint(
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

    /// APC's workers' state for a checkpoint: their noise (their streams
    /// are not the host's to read; a resumed run starts new ones).
    pub(super) fn worker_states(&self) -> Vec<RolloutState> {
        let fresh = ChaCha8Rng::seed_from_u64(self.cfg.seed ^ self.book.log.len() as u64);
        self.worker_noise
            .iter()
            .map(|&noise_variance| RolloutState {
                rng: RngState::of(&fresh),
                noise_variance,
            })
            .collect()
    }
}
