//! Training over a family of days (docs/training.md, "Residual policies
//! over a family"): a residual policy on the observed planner, its weights
//! searched (the direct search of [`search`](super::search)) on the mean
//! score over many *training* days of the family, the same days for every
//! candidate (common random numbers). No libtorch.
//!
//! Training days are drawn from seeds below [`HELD_OUT_FIRST`]; evaluation
//! uses seeds from it on, so a training run never sees an evaluation day.
//!
//! The actor starts with a zero output layer: the untrained policy is its
//! base, and the search never ends below its start on the training days.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::search::{SearchLog, SearchOutcome, SearchSettings, search_objective};
use crate::control::planner::Planner;
use crate::control::trained::PolicyController;
use crate::control::trained::residual_base;
use crate::env::{Env, Residual};
use crate::episode::run_episode;
use crate::heldout::HELD_OUT_FIRST;
use crate::measure::episode_score;
use crate::policy::{ActorWeights, LayerWeights, Normalization, Policy, PolicyMeta};
use crate::scenario::{Scenario, ScenarioError};

mod task;
pub use task::FamilyTask;

/// The settings of a family run.
#[derive(Debug, Clone, PartialEq)]
pub struct FamilySettings {
    /// Training days.
    pub days: usize,
    /// First training draw seed (days `first_day .. first_day + days`).
    pub first_day: u64,
    /// Hidden widths of the actor.
    pub hidden: Vec<usize>,
    /// The residual: its base and its scale.
    pub residual: Residual,
    /// Validation days, drawn after the training days: the search's result
    /// is kept only if it beats the start on them too (0: always kept).
    pub validation_days: usize,
    /// Least gain of the validation days' mean ratio for the search's
    /// result to be kept.
    pub min_gain: f64,
    /// Seed of the hidden layers' initial weights.
    pub init_seed: u64,
    /// The direct search.
    pub search: SearchSettings,
}

/// Why a family run cannot start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FamilyError {
    /// The training days would reach the held-out seeds, or there are none.
    #[error(
        "training days {first}..{last} must be at least 1 day and end below the held-out seeds ({HELD_OUT_FIRST}..)"
    )]
    Seeds {
        /// First seed.
        first: u64,
        /// Last seed.
        last: u64,
    },
    /// The residual's base is not `planner:LEAD:observed`.
    #[error(
        "residual base `{0}` is not planner:LEAD:observed or planner:LEAD:forecast with its motion"
    )]
    Base(String),
    /// A drawn day does not build.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
}

/// One training day: its scenario, its base planner after one run (holding
/// the day's targets) and the base's score.
#[derive(Debug, Clone)]
pub struct Day {
    config: Arc<crate::env::EnvConfig>,
    base: Planner,
    base_score: f64,
    /// The base's served count per epoch, epoch 0 first.
    base_served: Vec<usize>,
}

/// A family run's days: the training days the stages learn on, and the
/// validation days that decide whether their result is kept.
#[derive(Debug, Clone)]
pub struct Days {
    /// The training days.
    pub train: Arc<[Day]>,
    /// The validation days (drawn after the training days).
    pub validation: Vec<Day>,
}

impl Days {
    /// The days of `s` for `scenario`, each with its base run once (on all
    /// cores).
    pub fn draw(scenario: &Scenario, s: &FamilySettings) -> Result<Self, FamilyError> {
        let base =
            residual_base(&s.residual).ok_or_else(|| FamilyError::Base(s.residual.base.clone()))?;
        let seeds = training_seeds(s)?;
        let mut train = warm_days(scenario, &seeds, &base)?;
        let validation = train.split_off(s.days);
        Ok(Self {
            train: train.into(),
            validation,
        })
    }
}

/// What a family run leaves.
#[derive(Debug, Clone)]
pub struct FamilyOutcome {
    /// The search on the training days.
    pub search: SearchOutcome,
    /// The mean ratio to the base over the validation days, of the search's
    /// result and of the start (`None` without validation days).
    pub validation: Option<(f64, f64)>,
    /// Whether the search's result is kept: a mean at least `min_gain`
    /// above the start's on the validation days and no validation day
    /// below the base.
    pub kept: bool,
    /// The weights kept: the search's, or the start's.
    pub weights: ActorWeights,
}

/// The seeds of the training days of `s`, then of its validation days.
pub fn training_seeds(s: &FamilySettings) -> Result<Vec<u64>, FamilyError> {
    let all = s.days + s.validation_days;
    let last = s.first_day.saturating_add(all as u64).saturating_sub(1);
    if s.days == 0 || s.first_day == 0 || last >= HELD_OUT_FIRST {
        return Err(FamilyError::Seeds {
            first: s.first_day,
            last,
        });
    }
    Ok((s.first_day..=last).collect())
}

/// How a replay of a training day runs the policy's base.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseRun {
    /// A copy of the day's warm base, which holds the targets of the base's
    /// own run: no static-optimum search, so thousands of candidates cost
    /// an episode each. Exact for a zero actor only: the base matches its
    /// targets to the UAVs where they are when it first needs them, and a
    /// corrected fleet is elsewhere then (quit-n4, a constant correction:
    /// 59 served after the quit instead of 60).
    Warm,
    /// A fresh base, as a deployed policy runs it (eval, ground_control):
    /// exact, and a static-optimum search per lineup change the correction
    /// moved (about 0.4 s at N = 5 and 100 users).
    Fresh,
}

/// Per day of `days`, the SC of the policy `meta` + `w` divided by the
/// base's SC on that day (empty for weights that do not run).
pub fn ratios(days: &[Day], meta: &PolicyMeta, w: &ActorWeights, base: BaseRun) -> Vec<f64> {
    let Some(policy) = policy_from(meta, w) else {
        return Vec::new();
    };
    days.iter()
        .map(|d| {
            let c = PolicyController::new(policy.clone());
            let mut c = match base {
                BaseRun::Warm => c.with_warm_base(d.base.clone()),
                BaseRun::Fresh => c,
            };
            let mut env = Env::new(Arc::clone(&d.config));
            let p = &d.config.params;
            let ep = run_episode(&mut env, &mut c);
            crate::heldout::ratio(episode_score(&ep.served, p.beta, p.horizon), d.base_score)
        })
        .collect()
}

/// The mean of [`ratios`] (−∞ for weights that do not run).
pub fn mean_ratio(days: &[Day], meta: &PolicyMeta, w: &ActorWeights, base: BaseRun) -> f64 {
    let r = ratios(days, meta, w, base);
    if r.is_empty() {
        return f64::NEG_INFINITY;
    }
    r.iter().sum::<f64>() / r.len() as f64
}

/// The normalisation of a residual policy on `scenario`: the layout's, then
/// the user view's (base moves over d_max, user counts around 1).
pub fn residual_normalization(scenario: &Scenario) -> Normalization {
    let c = &scenario.config;
    let n = c.uavs.len();
    let mut norm = Normalization::for_scenario(c);
    for _ in 0..2 * n {
        norm.mean.push(0.0);
        norm.scale.push(c.params.d_max);
    }
    for _ in 0..n {
        norm.mean.push(1.0);
        norm.scale.push(1.0);
    }
    norm
}

/// Initial actor weights: hidden layers drawn (He), the output layer zero,
/// so the policy starts as its base.
pub fn initial_weights(inp: usize, hidden: &[usize], out: usize, seed: u64) -> ActorWeights {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut layers = Vec::new();
    let mut prev = inp;
    for &h in hidden {
        let sd = (2.0 / prev as f64).sqrt();
        let normal = Normal::new(0.0, sd).unwrap_or_else(|_| Normal::new(0.0, 1.0).expect("sd 1"));
        layers.push(LayerWeights {
            out: h,
            inp: prev,
            weight: (0..h * prev)
                .map(|_| normal.sample(&mut rng) as f32)
                .collect(),
            bias: vec![0.0; h],
        });
        prev = h;
    }
    layers.push(LayerWeights {
        out,
        inp: prev,
        weight: vec![0.0; out * prev],
        bias: vec![0.0; out],
    });
    ActorWeights { layers }
}

/// A policy in memory from `meta` (whose dimensions fit `weights`).
pub fn policy_from(meta: &PolicyMeta, weights: &ActorWeights) -> Option<Policy> {
    let actor = crate::policy::Actor::new(weights, &meta.normalization).ok()?;
    Some(Policy {
        path: std::path::PathBuf::from(format!("{}.toml", meta.name)),
        meta: meta.clone(),
        weights: weights.clone(),
        actor,
    })
}

/// Runs the family search on `days` from `from` (the untrained `start`, or
/// what an earlier stage made of it), then checks its result against
/// `start` on the validation days. `meta` is the sidecar to be (its shape
/// gives the actor's). The search's `score` is the mean ratio to the base
/// over the training days.
pub fn train(
    days: &Days,
    meta: &PolicyMeta,
    start: &ActorWeights,
    from: &ActorWeights,
    s: &FamilySettings,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(&SearchLog),
) -> FamilyOutcome {
    let objective = |w: &ActorWeights| mean_ratio(&days.train, meta, w, BaseRun::Warm);
    let search = search_objective(&objective, from, &s.search, stop, progress);
    if days.validation.is_empty() {
        return FamilyOutcome {
            weights: search.weights.clone(),
            search,
            validation: None,
            kept: true,
        };
    }
    // Kept only as a Pareto improvement on the validation days: a mean at
    // least `min_gain` higher, and no day below the base (a mean bought
    // with a worse day is what held-out days punish). Judged as deployed,
    // with fresh bases.
    let validation = &days.validation;
    let per_day = ratios(validation, meta, &search.weights, BaseRun::Fresh);
    let searched = per_day.iter().sum::<f64>() / per_day.len().max(1) as f64;
    let base = mean_ratio(validation, meta, start, BaseRun::Fresh);
    let no_worse_day = !per_day.is_empty() && per_day.iter().all(|&r| r >= 1.0 - 1e-12);
    let kept = searched > base + s.min_gain && no_worse_day;
    let weights = if kept {
        search.weights.clone()
    } else {
        start.clone()
    };
    FamilyOutcome {
        search,
        validation: Some((searched, base)),
        kept,
        weights,
    }
}

/// The training days, each with its base planner run once (on all cores).
fn warm_days(scenario: &Scenario, seeds: &[u64], base: &Planner) -> Result<Vec<Day>, FamilyError> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = seeds.len().div_ceil(threads).max(1);
    let parts: Vec<Result<Vec<Day>, FamilyError>> = std::thread::scope(|scope| {
        let handles: Vec<_> = seeds
            .chunks(chunk)
            .map(|part| {
                scope.spawn(move || {
                    part.iter()
                        .map(|&s| warm_day(scenario, s, base.clone()))
                        .collect()
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|_| Ok(Vec::new())))
            .collect()
    });
    let mut days = Vec::with_capacity(seeds.len());
    for p in parts {
        days.extend(p?);
    }
    Ok(days)
}

/// One training day: drawn, and its base run once. `run_episode` resets the
/// controller before the episode, not after: the planner keeps the day's
/// targets.
fn warm_day(scenario: &Scenario, seed: u64, mut base: Planner) -> Result<Day, FamilyError> {
    let day = scenario.drawn(seed)?;
    let mut env = Env::new(Arc::clone(&day.config));
    let ep = run_episode(&mut env, &mut base);
    let p = &day.config.params;
    Ok(Day {
        base_score: episode_score(&ep.served, p.beta, p.horizon),
        base_served: ep.served,
        config: day.config,
        base,
    })
}
