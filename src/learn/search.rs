//! Direct search on the episode score: a random search over every actor
//! weight (ARS, Mania et al. 2018), started from the trained actor, that
//! optimises exactly the undiscounted score a policy is judged on.
//!
//! - Each generation draws `directions` Gaussian directions δ_k from a stream
//!   seeded by (seed, generation, k), and scores θ ± σ_g δ_k (mirrored
//!   samples). σ_g walks a ladder 4σ, 2σ, σ, σ/2, σ/4, one rung a
//!   generation: the score is piecewise constant in the weights, and no
//!   single scale both escapes a plateau and makes the last fine moves.
//!   The environment is deterministic, so every candidate of a generation
//!   meets the same episode (common random numbers).
//! - The update steps along the `top` best directions, weighted by
//!   (SC(θ + σδ) − SC(θ − σδ)) and scaled by the spread of their scores.
//! - The incumbent is replaced only by a candidate (the update or the best
//!   single perturbation) that scores strictly higher: the search never ends
//!   below its start.
//!
//! Episodes run on plain threads with the nalgebra forward pass; no libtorch.
//! The outcome depends on the seed and the budget only, not on the thread
//! count.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::env::{ActionSpace, Env, EnvConfig};
use crate::episode::run_moves;
use crate::measure::episode_score;
use crate::policy::{Actor, ActorWeights, Normalization, WeightsError};

/// The search's settings (the trainer's `search_*` hyper-parameters).
#[derive(Debug, Clone, PartialEq)]
pub struct SearchSettings {
    /// Generations to run.
    pub generations: u64,
    /// Mirrored pairs per generation.
    pub directions: usize,
    /// Perturbation standard deviation per weight.
    pub sigma: f64,
    /// Update step, in units of `sigma`.
    pub step: f64,
    /// Best directions the update uses.
    pub top: usize,
    /// Threads (0 = one per core).
    pub threads: usize,
    /// Seed of the directions.
    pub seed: u64,
    /// Wall-clock budget in seconds (0 = none).
    pub max_seconds: f64,
}

/// One generation, as the search logs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchLog {
    /// 1-based generation.
    pub generation: u64,
    /// Episodes run so far (the start's included).
    pub episodes: u64,
    /// Seconds since the search began.
    pub elapsed_s: f64,
    /// The incumbent's episode score after this generation.
    pub score: f64,
    /// The best score among this generation's candidates.
    pub generation_best: f64,
}

/// What the search leaves.
#[derive(Debug, Clone)]
pub struct SearchOutcome {
    /// The incumbent at the end.
    pub weights: ActorWeights,
    /// Its episode score.
    pub score: f64,
    /// The start's episode score.
    pub start_score: f64,
    /// Episodes run.
    pub episodes: u64,
    /// Generations run (fewer than asked when stopped).
    pub generations: u64,
    /// Wall time, seconds.
    pub wall_s: f64,
}

/// Served count per epoch (epoch 0 first) and the lineup-change epochs of
/// one greedy episode of `actor` on `env`, its output turned into moves by
/// `space` (the episode loop of [`crate::episode::run_moves`]).
pub fn greedy_run(env: &mut Env, actor: &Actor, space: &ActionSpace) -> (Vec<usize>, Vec<u32>) {
    let side = env.params().area_side;
    let mut positions = Vec::new();
    let ep = run_moves(
        env,
        "actor".into(),
        false,
        &mut |env, state| {
            positions.clear();
            positions.extend(env.uavs().iter().map(|u| u.pos));
            space.moves(&actor.act(state), &positions, side)
        },
        &mut |_| {},
    );
    (ep.served, ep.changes)
}

/// The episode score SC over epochs 1..N_T of `weights` run greedily on
/// `env`, and the served count per epoch: the one greedy score of the
/// trainer, its search and its export.
pub fn greedy_score(
    env: &mut Env,
    weights: &ActorWeights,
    norm: &Normalization,
    space: &ActionSpace,
) -> Result<(f64, Vec<usize>), WeightsError> {
    let actor = Actor::new(weights, norm)?;
    let (served, _) = greedy_run(env, &actor, space);
    let p = env.params();
    Ok((episode_score(&served, p.beta, p.horizon), served))
}

/// σ of generation `g`: the ladder 4σ, 2σ, σ, σ/2, σ/4, repeated.
fn sigma_at(sigma: f64, g: u64) -> f64 {
    sigma * [4.0, 2.0, 1.0, 0.5, 0.25][(g % 5) as usize]
}

/// Every weight and bias of `w`, layer by layer.
fn flatten(w: &ActorWeights) -> Vec<f32> {
    w.layers
        .iter()
        .flat_map(|l| l.weight.iter().chain(&l.bias).copied())
        .collect()
}

/// `w`'s shapes filled from `theta` (the inverse of [`flatten`]).
fn unflatten(shape: &ActorWeights, theta: &[f32]) -> ActorWeights {
    let mut w = shape.clone();
    let mut k = 0;
    for l in &mut w.layers {
        let nw = l.weight.len();
        l.weight.copy_from_slice(&theta[k..k + nw]);
        k += nw;
        let nb = l.bias.len();
        l.bias.copy_from_slice(&theta[k..k + nb]);
        k += nb;
    }
    w
}

/// Direction k of generation g: standard normal, from its own stream.
fn direction(seed: u64, generation: u64, k: usize, len: usize, out: &mut Vec<f32>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(generation.wrapping_mul(1 << 20).wrapping_add(k as u64));
    out.clear();
    out.extend((0..len).map(|_| {
        let z: f64 = StandardNormal.sample(&mut rng);
        z as f32
    }));
}

/// What a search maximises: the score of a candidate's weights (a failed
/// candidate scores −∞). It is called from several threads at once.
pub type Objective<'a> = dyn Fn(&ActorWeights) -> f64 + Sync + 'a;

/// Scores the candidates θ + s_i·σ·δ_{k_i} for `jobs` = [(k_i, s_i)], spread
/// over `threads` threads; results in the order of `jobs`.
fn score_candidates(
    objective: &Objective<'_>,
    shape: &ActorWeights,
    theta: &[f32],
    s: &SearchSettings,
    generation: u64,
    jobs: &[(usize, f32)],
    threads: usize,
) -> Vec<f64> {
    let mut scores = vec![f64::NEG_INFINITY; jobs.len()];
    let chunk = jobs.len().div_ceil(threads.max(1)).max(1);
    std::thread::scope(|scope| {
        for (job_chunk, out) in jobs.chunks(chunk).zip(scores.chunks_mut(chunk)) {
            scope.spawn(move || {
                let mut delta = Vec::new();
                let mut cand = vec![0.0f32; theta.len()];
                for (&(k, sign), o) in job_chunk.iter().zip(out.iter_mut()) {
                    direction(s.seed, generation, k, theta.len(), &mut delta);
                    let amp = sign * s.sigma as f32;
                    for ((c, t), d) in cand.iter_mut().zip(theta).zip(&delta) {
                        *c = t + amp * d;
                    }
                    *o = objective(&unflatten(shape, &cand));
                }
            });
        }
    });
    scores
}

/// Runs the search from `start` on `config`'s one deterministic episode
/// (the objective is its greedy episode score). Stops after
/// `s.generations` generations, past `s.max_seconds`, or when `stop` is
/// set; calls `progress` after each generation.
pub fn search(
    config: &Arc<EnvConfig>,
    norm: &Normalization,
    space: &ActionSpace,
    start: &ActorWeights,
    s: &SearchSettings,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(&SearchLog),
) -> Result<SearchOutcome, WeightsError> {
    Actor::new(start, norm)?;
    let objective = |w: &ActorWeights| {
        let mut env = Env::new(Arc::clone(config));
        greedy_score(&mut env, w, norm, space).map_or(f64::NEG_INFINITY, |(sc, _)| sc)
    };
    Ok(search_objective(&objective, start, s, stop, progress))
}

/// The search of the module's description on any objective, from `start`.
/// Stops after `s.generations` generations, past `s.max_seconds`, or when
/// `stop` is set; calls `progress` after each generation.
pub fn search_objective(
    objective: &Objective<'_>,
    start: &ActorWeights,
    s: &SearchSettings,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(&SearchLog),
) -> SearchOutcome {
    let began = Instant::now();
    let threads = if s.threads > 0 {
        s.threads
    } else {
        std::thread::available_parallelism().map_or(2, |n| n.get())
    };
    let start_score = objective(start);
    let mut theta = flatten(start);
    let mut score = start_score;
    let mut episodes = 1u64;
    let mut generations = 0;
    let mut delta = Vec::new();
    for g in 0..s.generations {
        let out_of_time = s.max_seconds > 0.0 && began.elapsed().as_secs_f64() > s.max_seconds;
        if stop.load(Ordering::Relaxed) || out_of_time {
            break;
        }
        let s = &SearchSettings {
            sigma: sigma_at(s.sigma, g),
            ..s.clone()
        };
        let jobs: Vec<(usize, f32)> = (0..s.directions)
            .flat_map(|k| [(k, 1.0f32), (k, -1.0f32)])
            .collect();
        let r = score_candidates(objective, start, &theta, s, g, &jobs, threads);
        episodes += r.len() as u64;
        let pairs = ranked_pairs(&r, s);
        let (best_i, best_r) =
            r.iter().enumerate().fold(
                (0, f64::NEG_INFINITY),
                |acc, (i, &v)| {
                    if v > acc.1 { (i, v) } else { acc }
                },
            );
        let mut candidates: Vec<(Vec<f32>, f64)> = Vec::new();
        if let Some(c) = step_along(objective, start, &theta, s, g, &pairs, &mut delta) {
            episodes += 1;
            candidates.push(c);
        }
        if best_r > score {
            let (k, sign) = jobs[best_i];
            direction(s.seed, g, k, theta.len(), &mut delta);
            let amp = sign * s.sigma as f32;
            let cand: Vec<f32> = theta.iter().zip(&delta).map(|(t, d)| t + amp * d).collect();
            candidates.push((cand, best_r));
        }
        let gen_best = candidates.iter().map(|c| c.1).fold(best_r, f64::max);
        if let Some((cand, sc)) = candidates.into_iter().max_by(|a, b| a.1.total_cmp(&b.1))
            && sc > score
        {
            theta = cand;
            score = sc;
        }
        generations = g + 1;
        progress(&SearchLog {
            generation: generations,
            episodes,
            elapsed_s: began.elapsed().as_secs_f64(),
            score,
            generation_best: gen_best,
        });
    }
    SearchOutcome {
        weights: unflatten(start, &theta),
        score,
        start_score,
        episodes,
        generations,
        wall_s: began.elapsed().as_secs_f64(),
    }
}

/// A generation's pairs (k, SC(θ+σδ_k), SC(θ−σδ_k)) from the scores `r`
/// of its mirrored jobs, the best `top` by their better side (ties by k).
fn ranked_pairs(r: &[f64], s: &SearchSettings) -> Vec<(usize, f64, f64)> {
    let mut pairs: Vec<(usize, f64, f64)> = (0..s.directions)
        .map(|k| (k, r[2 * k], r[2 * k + 1]))
        .collect();
    pairs.sort_by(|a, b| b.1.max(b.2).total_cmp(&a.1.max(a.2)).then(a.0.cmp(&b.0)));
    pairs.truncate(s.top);
    pairs
}

/// The step from `theta` along the `pairs`' differences, scaled by their
/// spread (ARS), and its score; `None` when the pairs' scores do not
/// spread.
fn step_along(
    objective: &Objective<'_>,
    start: &ActorWeights,
    theta: &[f32],
    s: &SearchSettings,
    g: u64,
    pairs: &[(usize, f64, f64)],
    delta: &mut Vec<f32>,
) -> Option<(Vec<f32>, f64)> {
    let used: Vec<f64> = pairs.iter().flat_map(|p| [p.1, p.2]).collect();
    let mean = used.iter().sum::<f64>() / used.len() as f64;
    let sd = (used.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / used.len() as f64).sqrt();
    if !(sd > 0.0 && sd.is_finite()) {
        return None;
    }
    let mut next = theta.to_vec();
    let coef = s.step * s.sigma / (pairs.len() as f64 * sd);
    for &(k, plus, minus) in pairs {
        direction(s.seed, g, k, theta.len(), delta);
        let c = (coef * (plus - minus)) as f32;
        for (t, d) in next.iter_mut().zip(delta.iter()) {
            *t += c * d;
        }
    }
    let sc = objective(&unflatten(start, &next));
    Some((next, sc))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::LayerWeights;

    #[test]
    fn flatten_round_trips() {
        let w = ActorWeights {
            layers: vec![
                LayerWeights {
                    out: 2,
                    inp: 3,
                    weight: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
                    bias: vec![7.0, 8.0],
                },
                LayerWeights {
                    out: 1,
                    inp: 2,
                    weight: vec![9.0, 10.0],
                    bias: vec![11.0],
                },
            ],
        };
        let theta = flatten(&w);
        assert_eq!(theta.len(), 11);
        assert_eq!(unflatten(&w, &theta), w);
    }

    #[test]
    fn directions_depend_on_seed_generation_and_index_only() {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        direction(3, 5, 2, 100, &mut a);
        direction(3, 5, 2, 100, &mut b);
        assert_eq!(a, b);
        direction(3, 5, 3, 100, &mut b);
        assert_ne!(a, b);
        direction(3, 6, 2, 100, &mut b);
        assert_ne!(a, b);
    }
}
