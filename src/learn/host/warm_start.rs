//! The warm start: each teacher cloned by a fresh actor, from its
//! demonstrations and DAgger rounds; fine-tuning goes on from the best
//! clone.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use super::Training;
use crate::learn::ddpg::Learner;
use crate::learn::error::TrainError;
use crate::learn::replay::Replay;
use crate::policy::Actor;

/// The labels (`width` values per row) of the sampled demonstration `rows`.
pub(super) fn gather_labels(rows: &[usize], labels: &[f32], width: usize, out: &mut Vec<f32>) {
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

impl Training {
    /// Warm start: each teacher is cloned by a fresh actor, from its
    /// demonstrations and then DAgger rounds in which the actor acts and the
    /// teacher labels (the actor regressed on all labels so far). Every
    /// round's actor is a candidate; fine-tuning goes on from the learner
    /// of the teacher whose clone scored best.
    pub(super) fn warm_start(&mut self, stop: &AtomicBool) -> Result<(), TrainError> {
        let teachers = crate::learn::demo::Teacher::all(&self.config, &self.cfg)?;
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
    pub(super) fn clone_teacher(
        &mut self,
        mut teacher: crate::learn::demo::Teacher,
        learner: &mut Learner,
        replay: &mut Replay,
        stop: &AtomicBool,
    ) -> Result<(f64, (usize, Vec<f32>)), TrainError> {
        let cfg = self.cfg.clone();
        let mut demos = crate::learn::demo::Demos::default();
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
}
