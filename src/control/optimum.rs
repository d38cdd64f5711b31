//! The static optimum: the placement of a set of serving UAVs that maximises
//! the served count for fixed users, by a seeded global search (simulated
//! annealing from several starts, then a pattern-search polish).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;

use crate::model::{AccessModel, Evaluator, Point};

/// The search's knobs. The same knobs, users and warm start give the same
/// placement on every machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SearchConfig {
    /// Seed of the search.
    pub seed: u64,
    /// Independent annealing runs.
    pub restarts: u32,
    /// Proposals per run.
    pub iterations: u32,
}

impl Default for SearchConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            restarts: 24,
            iterations: 10000,
        }
    }
}

/// A placement and the served count it achieves.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Placement {
    /// Users served.
    pub served: usize,
    /// UAV positions, units.
    pub positions: Vec<Point>,
}

struct Search<'a> {
    access: &'a AccessModel,
    users: &'a [Point],
    side: f64,
    eval: Evaluator,
    evaluations: u64,
}

impl Search<'_> {
    fn score(&mut self, pos: &[Point]) -> usize {
        self.evaluations += 1;
        self.eval.served(self.access, pos, self.users)
    }

    fn clamp(&self, p: Point) -> Point {
        Point::new(p.x.clamp(0.0, self.side), p.y.clamp(0.0, self.side))
    }

    fn anneal(&mut self, start: Vec<Point>, iterations: u32, rng: &mut ChaCha8Rng) -> Placement {
        let n = start.len();
        let mut cur = start;
        let mut cur_s = self.score(&cur);
        let mut best = Placement {
            served: cur_s,
            positions: cur.clone(),
        };
        let unit = Normal::new(0.0, 1.0).expect("valid");
        for it in 0..iterations {
            let frac = f64::from(it) / f64::from(iterations.max(1));
            let temp = 2.0 * (1.0 - frac) + 0.05;
            let step = 2.0 * (1.0 - frac) + 0.03;
            let i = rng.random_range(0..n);
            let old = cur[i];
            let proposal = if rng.random_bool(0.1) && !self.users.is_empty() {
                let u = self.users[rng.random_range(0..self.users.len())];
                Point::new(u.x + 0.3 * unit.sample(rng), u.y + 0.3 * unit.sample(rng))
            } else {
                Point::new(
                    old.x + step * unit.sample(rng),
                    old.y + step * unit.sample(rng),
                )
            };
            cur[i] = self.clamp(proposal);
            let s = self.score(&cur);
            let accept = s >= cur_s || {
                let delta = s as f64 - cur_s as f64;
                rng.random_bool((delta / temp).exp().min(1.0))
            };
            if accept {
                cur_s = s;
                if s > best.served {
                    best = Placement {
                        served: s,
                        positions: cur.clone(),
                    };
                }
            } else {
                cur[i] = old;
            }
        }
        self.polish(best)
    }

    /// Pattern search: moves one UAV at a time along 8 directions at shrinking
    /// scales, keeping strict improvements.
    fn polish(&mut self, mut p: Placement) -> Placement {
        const D: f64 = std::f64::consts::FRAC_1_SQRT_2;
        let dirs: [(f64, f64); 8] = [
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, 1.0),
            (0.0, -1.0),
            (D, D),
            (-D, D),
            (D, -D),
            (-D, -D),
        ];
        for &scale in &[0.5, 0.25, 0.1, 0.05, 0.02] {
            let mut improved = true;
            let mut rounds = 0;
            while improved && rounds < 20 {
                improved = false;
                rounds += 1;
                for i in 0..p.positions.len() {
                    for &(dx, dy) in &dirs {
                        let old = p.positions[i];
                        p.positions[i] =
                            self.clamp(Point::new(old.x + scale * dx, old.y + scale * dy));
                        let s = self.score(&p.positions);
                        if s > p.served {
                            p.served = s;
                            improved = true;
                        } else {
                            p.positions[i] = old;
                        }
                    }
                }
            }
        }
        p
    }
}

/// The static optimum of `n` serving UAVs over `users` in the square
/// [0, side]². With `warm`, that placement is the first run's start and is
/// returned unless the search finds a strictly better one.
pub fn static_optimum(
    access: &AccessModel,
    users: &[Point],
    n: usize,
    side: f64,
    cfg: &SearchConfig,
    warm: Option<&[Point]>,
) -> Placement {
    let key = memo_key(access, users, n, side, cfg, warm);
    if let Some(p) = memo().lock().ok().and_then(|m| m.get(&key).cloned()) {
        return p;
    }
    let p = static_optimum_observed(access, users, n, side, cfg, warm, &mut |_| {});
    if let Ok(mut m) = memo().lock() {
        if m.len() >= MEMO_ENTRIES {
            m.clear();
        }
        m.insert(key, p.clone());
    }
    p
}

/// Searches remembered by [`static_optimum`]: the search is a pure function
/// of its inputs (seeded), and the controllers run on one day (passive, the
/// planners, a residual policy's base, the guard's passive) ask for the same
/// searches again and again. Keyed by every input, bit for bit, so a hit
/// returns exactly what the search would.
type MemoKey = (String, Vec<u64>);

/// At most this many remembered searches (then all are forgotten).
const MEMO_ENTRIES: usize = 8192;

/// Forgets every remembered search (for a benchmark of the search itself).
pub fn forget_searches() {
    if let Ok(mut m) = memo().lock() {
        m.clear();
    }
}

fn memo() -> &'static std::sync::Mutex<std::collections::HashMap<MemoKey, Placement>> {
    static MEMO: std::sync::OnceLock<
        std::sync::Mutex<std::collections::HashMap<MemoKey, Placement>>,
    > = std::sync::OnceLock::new();
    MEMO.get_or_init(Default::default)
}

fn memo_key(
    access: &AccessModel,
    users: &[Point],
    n: usize,
    side: f64,
    cfg: &SearchConfig,
    warm: Option<&[Point]>,
) -> MemoKey {
    let mut k = vec![
        n as u64,
        side.to_bits(),
        cfg.seed,
        u64::from(cfg.restarts),
        u64::from(cfg.iterations),
        users.len() as u64,
    ];
    k.extend(users.iter().flat_map(|u| [u.x.to_bits(), u.y.to_bits()]));
    match warm {
        None => k.push(u64::MAX),
        Some(w) => {
            k.push(w.len() as u64);
            k.extend(w.iter().flat_map(|p| [p.x.to_bits(), p.y.to_bits()]));
        }
    }
    (format!("{access:?}"), k)
}

/// [`static_optimum`], calling `on_run(r)` after each of its runs (for a
/// progress bar).
pub fn static_optimum_observed(
    access: &AccessModel,
    users: &[Point],
    n: usize,
    side: f64,
    cfg: &SearchConfig,
    warm: Option<&[Point]>,
    on_run: &mut dyn FnMut(u32),
) -> Placement {
    let mut search = Search {
        access,
        users,
        side,
        eval: Evaluator::new(),
        evaluations: 0,
    };
    if n == 0 {
        return Placement {
            served: 0,
            positions: Vec::new(),
        };
    }
    let mut best: Option<Placement> = warm.map(|w| {
        let positions: Vec<Point> = w.iter().map(|p| search.clamp(*p)).collect();
        Placement {
            served: search.score(&positions),
            positions,
        }
    });
    for r in 0..cfg.restarts.max(1) {
        let mut rng = ChaCha8Rng::seed_from_u64(
            cfg.seed
                .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                .wrapping_add(u64::from(r)),
        );
        let start: Vec<Point> = match (r, &best, warm) {
            (0, Some(b), Some(_)) => b.positions.clone(),
            _ => (0..n)
                .map(|_| {
                    if users.is_empty() {
                        Point::new(rng.random_range(0.0..=side), rng.random_range(0.0..=side))
                    } else {
                        users[rng.random_range(0..users.len())]
                    }
                })
                .collect(),
        };
        let found = search.anneal(start, cfg.iterations, &mut rng);
        if best.as_ref().is_none_or(|b| found.served > b.served) {
            best = Some(found);
        }
        on_run(r + 1);
    }
    best.expect("at least one run")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Params;

    #[test]
    fn finds_the_obvious_optimum_and_is_reproducible() {
        let access = AccessModel::new(&Params::default());
        // Two tight clusters of 20 users 6 units apart: two UAVs serve all 40.
        let mut users = Vec::new();
        for k in 0..20 {
            let a = k as f64 * 0.3;
            users.push(Point::new(2.0 + 0.3 * a.cos(), 2.0 + 0.3 * a.sin()));
            users.push(Point::new(8.0 + 0.3 * a.cos(), 8.0 + 0.3 * a.sin()));
        }
        let cfg = SearchConfig {
            seed: 3,
            restarts: 4,
            iterations: 1500,
        };
        let a = static_optimum(&access, &users, 2, 10.0, &cfg, None);
        assert_eq!(a.served, 40);
        let b = static_optimum(&access, &users, 2, 10.0, &cfg, None);
        assert_eq!(a, b);
    }

    #[test]
    fn a_warm_start_is_kept_unless_beaten() {
        let access = AccessModel::new(&Params::default());
        let users = vec![Point::new(5.0, 5.0); 10];
        let warm = [Point::new(5.2, 5.0)];
        let cfg = SearchConfig {
            seed: 1,
            restarts: 2,
            iterations: 200,
        };
        let p = static_optimum(&access, &users, 1, 10.0, &cfg, Some(&warm));
        assert_eq!(p.served, 10);
        assert_eq!(p.positions, warm.to_vec());
    }
}
