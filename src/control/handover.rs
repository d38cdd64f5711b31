//! The placement pair for a join: where N serving UAVs wait so that, one
//! slot of flight later, they and the joiner serve as many users as N + 1
//! UAVs can.
//!
//! A join scenario's fleet serves the optimum for N until the joiner serves,
//! then the optimum for N + 1 (docs/model.md, "Largest possible gain"). Most
//! placements of the optimum for N are more than d_max from every placement
//! of the optimum for N + 1, so the first serving epoch falls short of it.
//! [`handover`] searches both placements together: q (N UAVs) serving the
//! optimum for N, and r (N + 1) with r_i within d_max of q_i for the first N
//! (the joiner flies while it climbs, so its place is free), maximising the
//! users r serves. A seeded annealing from many starts: the same inputs give
//! the same pair on every machine.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::matching::assign;
use super::optimum::{SearchConfig, static_optimum};
use crate::model::{AccessModel, Evaluator, Point};

/// The search's size: annealing starts, and proposals per start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HandoverSearch {
    /// Seeded starts.
    pub starts: u64,
    /// Proposals per start.
    pub steps: usize,
}

impl Default for HandoverSearch {
    fn default() -> Self {
        Self {
            starts: 200,
            steps: 40_000,
        }
    }
}

/// A handover pair and what each placement serves.
#[derive(Debug, Clone, PartialEq)]
pub struct Handover {
    /// Where the N serving UAVs wait (serving `before`).
    pub wait: Vec<Point>,
    /// Where they and the joiner (last) serve from, one slot later.
    pub serve: Vec<Point>,
    /// Users `wait` serves.
    pub before: usize,
    /// Users `serve` serves.
    pub after: usize,
}

/// The pair for `n` serving UAVs and one joiner over `users`, the first n
/// of `serve` within `d_max` of `wait` (see the module).
pub fn handover(
    access: &AccessModel,
    users: &[Point],
    n: usize,
    side: f64,
    d_max: f64,
    search: &HandoverSearch,
) -> Handover {
    let cfg = SearchConfig::default();
    let target = static_optimum(access, users, n, side, &cfg, None).served;
    let after = static_optimum(access, users, n + 1, side, &cfg, None);
    let mut eval = Evaluator::new();
    let mut served = |pos: &[Point]| eval.served(access, pos, users);
    let clamp = |q: Point| Point::new(q.x.clamp(0.0, side), q.y.clamp(0.0, side));
    let within = |q: Point, c: Point| {
        let d = q.dist(c);
        if d <= d_max {
            q
        } else {
            Point::new(c.x + (q.x - c.x) * d_max / d, c.y + (q.y - c.y) * d_max / d)
        }
    };
    let mut best: Option<Handover> = None;
    for start in 0..search.starts {
        let mut rng = ChaCha8Rng::seed_from_u64(start);
        let opt = SearchConfig {
            seed: start + 1,
            restarts: 4,
            iterations: 4000,
        };
        let mut q = static_optimum(access, users, n, side, &opt, None).positions;
        if served(&q) < target {
            continue;
        }
        // The optimum for n + 1, its n nearest places pulled within reach.
        let order = assign(&q, &after.positions[..n]);
        let mut r: Vec<Point> = (0..n)
            .map(|i| within(after.positions[order[i]], q[i]))
            .collect();
        r.push(after.positions[n]);
        let mut cur = served(&r);
        for it in 0..search.steps {
            let left = 1.0 - it as f64 / search.steps as f64;
            let (temp, step) = (2.0 * left, 0.05 + 0.5 * left);
            let (mut q2, mut r2) = (q.clone(), r.clone());
            let k = rng.random_range(0..2 * n + 1);
            let mut jitter = |c: Point| {
                clamp(Point::new(
                    c.x + rng.random_range(-step..step),
                    c.y + rng.random_range(-step..step),
                ))
            };
            if k < n {
                q2[k] = jitter(q2[k]);
                r2[k] = within(r2[k], q2[k]);
            } else if k - n < n {
                r2[k - n] = within(jitter(r2[k - n]), q2[k - n]);
            } else {
                r2[n] = jitter(r2[n]);
            }
            if served(&q2) < target {
                continue;
            }
            let v = served(&r2);
            let accept =
                v >= cur || rng.random::<f64>() < ((v as f64 - cur as f64) / temp.max(1e-3)).exp();
            if accept {
                (q, r, cur) = (q2, r2, v);
                if best.as_ref().is_none_or(|b| cur > b.after) {
                    best = Some(Handover {
                        wait: q.clone(),
                        serve: r.clone(),
                        before: target,
                        after: cur,
                    });
                }
            }
        }
        if best.as_ref().is_some_and(|b| b.after >= after.served) {
            break;
        }
    }
    best.unwrap_or_else(|| Handover {
        wait: Vec::new(),
        serve: Vec::new(),
        before: target,
        after: 0,
    })
}
