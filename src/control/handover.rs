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
    let mut anneal = Anneal {
        access,
        users,
        reach: Reach { side, d_max },
        target,
        steps: search.steps,
        eval: Evaluator::new(),
    };
    let mut best: Option<Handover> = None;
    for start in 0..search.starts {
        let opt = SearchConfig {
            seed: start + 1,
            restarts: 4,
            iterations: 4000,
        };
        let q = static_optimum(access, users, n, side, &opt, None).positions;
        if anneal.served(&q) < target {
            continue;
        }
        // The optimum for n + 1, its n nearest places pulled within reach.
        let order = assign(&q, &after.positions[..n]);
        let mut r: Vec<Point> = (0..n)
            .map(|i| anneal.reach.within(after.positions[order[i]], q[i]))
            .collect();
        r.push(after.positions[n]);
        anneal.run(start, q, r, &mut best);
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

/// The square area and one slot's flight.
#[derive(Debug, Clone, Copy)]
struct Reach {
    side: f64,
    d_max: f64,
}

impl Reach {
    /// `q` moved into the area.
    fn clamp(self, q: Point) -> Point {
        Point::new(q.x.clamp(0.0, self.side), q.y.clamp(0.0, self.side))
    }

    /// `q`, pulled toward `c` to within one slot's flight of it.
    fn within(self, q: Point, c: Point) -> Point {
        let d = q.dist(c);
        if d <= self.d_max {
            q
        } else {
            Point::new(
                c.x + (q.x - c.x) * self.d_max / d,
                c.y + (q.y - c.y) * self.d_max / d,
            )
        }
    }
}

/// One annealing start of the handover search.
struct Anneal<'a> {
    access: &'a AccessModel,
    users: &'a [Point],
    reach: Reach,
    /// What the waiting placement must keep serving.
    target: usize,
    /// Proposals per start.
    steps: usize,
    eval: Evaluator,
}

impl Anneal<'_> {
    /// The users `pos` serves.
    fn served(&mut self, pos: &[Point]) -> usize {
        self.eval.served(self.access, pos, self.users)
    }

    /// Anneals the pair (`q` waiting, `r` serving with the joiner last)
    /// from start `start`: each proposal jitters one place, the waiting
    /// placement must keep `target`, and every accepted pair that serves
    /// more than `best` becomes it.
    fn run(
        &mut self,
        start: u64,
        mut q: Vec<Point>,
        mut r: Vec<Point>,
        best: &mut Option<Handover>,
    ) {
        let n = q.len();
        let mut rng = ChaCha8Rng::seed_from_u64(start);
        let mut cur = self.served(&r);
        for it in 0..self.steps {
            let left = 1.0 - it as f64 / self.steps as f64;
            let (temp, step) = (2.0 * left, 0.05 + 0.5 * left);
            let (mut q2, mut r2) = (q.clone(), r.clone());
            let k = rng.random_range(0..2 * n + 1);
            let reach = self.reach;
            let mut jitter = |c: Point| {
                reach.clamp(Point::new(
                    c.x + rng.random_range(-step..step),
                    c.y + rng.random_range(-step..step),
                ))
            };
            if k < n {
                q2[k] = jitter(q2[k]);
                r2[k] = reach.within(r2[k], q2[k]);
            } else if k - n < n {
                r2[k - n] = reach.within(jitter(r2[k - n]), q2[k - n]);
            } else {
                r2[n] = jitter(r2[n]);
            }
            if self.served(&q2) < self.target {
                continue;
            }
            let v = self.served(&r2);
            let accept =
                v >= cur || rng.random::<f64>() < ((v as f64 - cur as f64) / temp.max(1e-3)).exp();
            if accept {
                (q, r, cur) = (q2, r2, v);
                if best.as_ref().is_none_or(|b| cur > b.after) {
                    *best = Some(Handover {
                        wait: q.clone(),
                        serve: r.clone(),
                        before: self.target,
                        after: cur,
                    });
                }
            }
        }
    }
}
