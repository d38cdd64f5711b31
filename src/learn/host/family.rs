//! A residual policy trained over a family's training days: the RL stage
//! of `uavreg tune` (docs/training.md, "The RL stage over a family").

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use super::{Progress, RunResult, Training};
use crate::env::EnvConfig;
use crate::learn::config::TrainConfig;
use crate::learn::error::TrainError;
use crate::learn::family::{BaseRun, Day, mean_ratio};
use crate::policy::{ActorWeights, PolicyMeta};

/// A residual policy trained over a family's training days
/// ([`run_family`]): the days, and the sidecar to be, whose residual,
/// normalisation and state size the actor has.
#[derive(Debug, Clone)]
pub struct FamilyRun {
    /// The training days, each with its warm base.
    pub days: Arc<[Day]>,
    /// The sidecar to be.
    pub meta: PolicyMeta,
}

/// Trains the residual policy `family.meta` over `family.days` with `cfg`'s
/// DDPG or TD3, in the APC structure or plainly (`config` is the family's
/// scenario file, which gives the UAVs). There is no warm start: the
/// untrained actor is the policy's base, the planner's clone. Its greedy
/// tests are the mean ratio of the policy's SC to the base's over the
/// training days. Not checkpointed: a family run is minutes long.
pub fn run_family(
    config: &Arc<EnvConfig>,
    cfg: &TrainConfig,
    family: FamilyRun,
    stop: &AtomicBool,
    progress: Progress<'_>,
) -> Result<RunResult, TrainError> {
    let has_base = family
        .meta
        .residual
        .as_ref()
        .and_then(crate::control::trained::residual_base)
        .is_some();
    if !has_base || family.days.is_empty() {
        return Err(TrainError::Config(crate::learn::ConfigError::rule(
            "family",
            "a family run needs a residual policy with a base and at least one training day",
        )));
    }
    let mut t = Training::for_family(config, cfg, family)?;
    let stopped = if cfg.episodes == 0 {
        "no episodes".to_string()
    } else {
        t.fine_tune(stop, progress)?
    };
    Ok(t.finish(stopped))
}

/// What the RL stage leaves: its run, its trained actor (the best of its
/// tested actors and its last one on the training days, with fresh bases)
/// and that actor's mean ratio to the base there, beside the start's.
#[derive(Debug, Clone)]
pub struct Stage {
    /// The run.
    pub run: RunResult,
    /// The trained actor.
    pub trained: ActorWeights,
    /// Its mean ratio to the base over the training days.
    pub ratio: f64,
    /// The start's (1 for a zero actor).
    pub start_ratio: f64,
}

impl Stage {
    /// Where the search goes on from: the trained actor if it beats the
    /// start on the training days, else `start`.
    pub fn from<'a>(&'a self, start: &'a ActorWeights) -> &'a ActorWeights {
        if self.ratio > self.start_ratio {
            &self.trained
        } else {
            start
        }
    }
}

/// The RL stage: [`run_family`] over `family`'s days, and its trained
/// actor picked on them as deployed (fresh bases).
pub fn stage(
    config: &Arc<EnvConfig>,
    cfg: &TrainConfig,
    family: FamilyRun,
    start: &ActorWeights,
    stop: &AtomicBool,
    progress: Progress<'_>,
) -> Result<Stage, TrainError> {
    let (days, meta) = (Arc::clone(&family.days), family.meta.clone());
    let run = run_family(config, cfg, family, stop, progress)?;
    let exact = |w: &ActorWeights| mean_ratio(&days, &meta, w, BaseRun::Fresh);
    let mut best: Option<(f64, ActorWeights)> = None;
    for w in run
        .candidates
        .iter()
        .map(|c| &*c.weights)
        .chain(std::iter::once(&*run.last))
    {
        let r = exact(w);
        if best.as_ref().is_none_or(|b| r > b.0) {
            best = Some((r, w.clone()));
        }
    }
    let (ratio, trained) = best.expect("the last actor is always there");
    Ok(Stage {
        start_ratio: exact(start),
        run,
        trained,
        ratio,
    })
}
