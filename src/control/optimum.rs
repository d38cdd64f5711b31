//! The static optimum: the placement of a set of serving UAVs that maximises
//! the served count for fixed users, by a seeded global search (simulated
//! annealing from several starts, then a pattern-search polish).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;

use crate::model::{AccessModel, Evaluator, MoveEvaluator, Point};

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

/// One annealing run's search state.
struct Search<'a> {
    access: &'a AccessModel,
    users: &'a [Point],
    side: f64,
}

impl Search<'_> {
    fn clamp(&self, p: Point) -> Point {
        Point::new(p.x.clamp(0.0, self.side), p.y.clamp(0.0, self.side))
    }

    fn anneal(&self, start: &[Point], iterations: u32, rng: &mut ChaCha8Rng) -> Placement {
        let n = start.len();
        let mut cur = MoveEvaluator::new(self.access, start, self.users);
        let mut best = Placement {
            served: cur.served(),
            positions: start.to_vec(),
        };
        let unit = Normal::new(0.0, 1.0).expect("valid");
        for it in 0..iterations {
            let frac = f64::from(it) / f64::from(iterations.max(1));
            let temp = 2.0 * (1.0 - frac) + 0.05;
            let step = 2.0 * (1.0 - frac) + 0.03;
            let i = rng.random_range(0..n);
            let old = cur.positions()[i];
            let proposal = if rng.random_bool(0.1) && !self.users.is_empty() {
                let u = self.users[rng.random_range(0..self.users.len())];
                Point::new(u.x + 0.3 * unit.sample(rng), u.y + 0.3 * unit.sample(rng))
            } else {
                Point::new(
                    old.x + step * unit.sample(rng),
                    old.y + step * unit.sample(rng),
                )
            };
            let cur_s = cur.served();
            let s = cur.propose(self.access, self.users, i, self.clamp(proposal));
            let accept = s >= cur_s || {
                let delta = s as f64 - cur_s as f64;
                rng.random_bool((delta / temp).exp().min(1.0))
            };
            if accept {
                if s > best.served {
                    best = Placement {
                        served: s,
                        positions: cur.positions().to_vec(),
                    };
                }
            } else {
                cur.reject();
            }
        }
        self.polish(best)
    }

    /// Pattern search: moves one UAV at a time along 8 directions at shrinking
    /// scales, keeping strict improvements.
    fn polish(&self, best: Placement) -> Placement {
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
        let mut cur = MoveEvaluator::new(self.access, &best.positions, self.users);
        for &scale in &[0.5, 0.25, 0.1, 0.05, 0.02] {
            let mut improved = true;
            let mut rounds = 0;
            while improved && rounds < 20 {
                improved = false;
                rounds += 1;
                for i in 0..best.positions.len() {
                    for &(dx, dy) in &dirs {
                        let served = cur.served();
                        let old = cur.positions()[i];
                        let to = self.clamp(Point::new(old.x + scale * dx, old.y + scale * dy));
                        if cur.propose(self.access, self.users, i, to) > served {
                            improved = true;
                        } else {
                            cur.reject();
                        }
                    }
                }
            }
        }
        Placement {
            served: cur.served(),
            positions: cur.positions().to_vec(),
        }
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
    let search = Search {
        access,
        users,
        side,
    };
    if n == 0 {
        return Placement {
            served: 0,
            positions: Vec::new(),
        };
    }
    let warm: Option<Placement> = warm.map(|w| {
        let positions: Vec<Point> = w.iter().map(|p| search.clamp(*p)).collect();
        Placement {
            served: Evaluator::new().served(access, &positions, users),
            positions,
        }
    });
    // Each run is a pure function of its index (its own seeded stream, and
    // the warm start for run 0), so the runs share the machine's threads
    // and the best is picked in run order, as one thread would.
    let run = |r: u32| -> Placement {
        let mut rng = ChaCha8Rng::seed_from_u64(
            cfg.seed
                .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                .wrapping_add(u64::from(r)),
        );
        let start: Vec<Point> = match (r, &warm) {
            (0, Some(w)) => w.positions.clone(),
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
        search.anneal(&start, cfg.iterations, &mut rng)
    };
    let runs = cfg.restarts.max(1);
    let found = in_parallel(runs, &run, on_run);
    let mut best = warm;
    for p in found {
        if best.as_ref().is_none_or(|b| p.served > b.served) {
            best = Some(p);
        }
    }
    best.expect("at least one run")
}

/// `run(0..runs)` on the machine's threads (at most one per run), in run
/// order; `on_run(k)` after the k-th run to finish.
fn in_parallel(
    runs: u32,
    run: &(dyn Fn(u32) -> Placement + Sync),
    on_run: &mut dyn FnMut(u32),
) -> Vec<Placement> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .min(runs as usize);
    if threads <= 1 {
        return (0..runs)
            .map(|r| {
                let p = run(r);
                on_run(r + 1);
                p
            })
            .collect();
    }
    let next = std::sync::atomic::AtomicU32::new(0);
    let (tx, rx) = std::sync::mpsc::channel();
    let mut found: Vec<Option<Placement>> = vec![None; runs as usize];
    std::thread::scope(|scope| {
        for _ in 0..threads {
            let tx = tx.clone();
            let next = &next;
            scope.spawn(move || {
                loop {
                    let r = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    if r >= runs || tx.send((r, run(r))).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        for (done, (r, p)) in rx.iter().enumerate() {
            found[r as usize] = Some(p);
            on_run(done as u32 + 1);
        }
    });
    found
        .into_iter()
        .map(|p| p.expect("every run reports"))
        .collect()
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
