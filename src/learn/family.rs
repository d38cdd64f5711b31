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
struct Day {
    config: Arc<crate::env::EnvConfig>,
    base: Planner,
    base_score: f64,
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

/// Per day of `days`, the SC of the policy `meta` + `w` divided by the
/// base's SC on that day (empty for weights that do not run).
fn ratios(days: &[Day], meta: &PolicyMeta, w: &ActorWeights) -> Vec<f64> {
    let Some(policy) = policy_from(meta, w) else {
        return Vec::new();
    };
    days.iter()
        .map(|d| {
            let mut c = PolicyController::new(policy.clone()).with_warm_base(d.base.clone());
            let mut env = Env::new(Arc::clone(&d.config));
            let p = &d.config.params;
            let ep = run_episode(&mut env, &mut c);
            crate::heldout::ratio(episode_score(&ep.served, p.beta, p.horizon), d.base_score)
        })
        .collect()
}

/// The mean of [`ratios`] (−∞ for weights that do not run).
fn mean_ratio(days: &[Day], meta: &PolicyMeta, w: &ActorWeights) -> f64 {
    let r = ratios(days, meta, w);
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

/// Runs the family search for `scenario` from `meta` (the sidecar to be;
/// its shape gives the actor's) and `start`, then checks its result on the
/// validation days. The search's `score` is the mean ratio to the base over
/// the training days.
pub fn train(
    scenario: &Scenario,
    meta: &PolicyMeta,
    start: &ActorWeights,
    s: &FamilySettings,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(&SearchLog),
) -> Result<FamilyOutcome, FamilyError> {
    let base =
        residual_base(&s.residual).ok_or_else(|| FamilyError::Base(s.residual.base.clone()))?;
    let seeds = training_seeds(s)?;
    let mut days = warm_days(scenario, &seeds, &base)?;
    let validation = days.split_off(s.days);
    let objective = |w: &ActorWeights| mean_ratio(&days, meta, w);
    let search = search_objective(&objective, start, &s.search, stop, progress);
    if validation.is_empty() {
        return Ok(FamilyOutcome {
            weights: search.weights.clone(),
            search,
            validation: None,
            kept: true,
        });
    }
    // Kept only as a Pareto improvement on the validation days: a mean at
    // least `min_gain` higher, and no day below the base (a mean bought
    // with a worse day is what held-out days punish).
    let per_day = ratios(&validation, meta, &search.weights);
    let searched = mean_ratio(&validation, meta, &search.weights);
    let base = mean_ratio(&validation, meta, start);
    let no_worse_day = !per_day.is_empty() && per_day.iter().all(|&r| r >= 1.0 - 1e-12);
    let kept = searched > base + s.min_gain && no_worse_day;
    let weights = if kept {
        search.weights.clone()
    } else {
        start.clone()
    };
    Ok(FamilyOutcome {
        search,
        validation: Some((searched, base)),
        kept,
        weights,
    })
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
        config: day.config,
        base,
    })
}
