//! How many users a join scenario's fleet can serve in the joiner's first
//! serving epoch, when the epoch before it the N serving UAVs still serve
//! their own static optimum: the best n(r) over placements r of N + 1 UAVs
//! whose first N lie within d_max of a placement q of N with n(q) at the
//! optimum for N (the joiner can be anywhere: it flies while it climbs).
//! A seeded annealing over (q, r) together, from many starts. Its best is a
//! lower bound on what is reachable there; the transition-gain bound assumes
//! the optimum for N + 1.
//!
//! ```sh
//! cargo run --release --example join_reach -- join-n4
//! ```

use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uavreg::control::optimum::{SearchConfig, static_optimum};
use uavreg::model::{AccessModel, Evaluator, Point};
use uavreg::scenario::Scenario;

/// Annealing starts, and proposals per start.
const STARTS: u64 = 200;
const STEPS: usize = 40_000;

fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "join-n4".into());
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let s = match Scenario::load(&root.join(format!("bringup/scenarios/{name}.toml"))) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("join_reach: {e}");
            std::process::exit(1);
        }
    };
    let p = &s.config.params;
    let access = AccessModel::new(p);
    let users = s.config.crowd.initial().to_vec();
    let n = s.config.uavs.iter().filter(|u| u.launch.is_none()).count();
    let (side, d_max) = (p.area_side, p.d_max);
    let cfg = SearchConfig::default();
    let before = static_optimum(&access, &users, n, side, &cfg, None);
    let after = static_optimum(&access, &users, n + 1, side, &cfg, None);
    println!(
        "{name}: optimum {} for {n} UAVs, {} for {}",
        before.served,
        after.served,
        n + 1
    );
    let mut eval = Evaluator::new();
    let mut served = |pos: &[Point]| eval.served(&access, pos, &users);
    let clamp = |q: Point| Point::new(q.x.clamp(0.0, side), q.y.clamp(0.0, side));
    let within = |q: Point, c: Point| {
        let d = q.dist(c);
        if d <= d_max {
            q
        } else {
            Point::new(c.x + (q.x - c.x) * d_max / d, c.y + (q.y - c.y) * d_max / d)
        }
    };
    let mut best = 0;
    for start in 0..STARTS {
        let mut rng = ChaCha8Rng::seed_from_u64(start);
        // Start from a placement of the optimum for N, and one for N + 1
        // pulled within reach of it.
        let mut q = static_optimum(
            &access,
            &users,
            n,
            side,
            &SearchConfig {
                seed: start + 1,
                restarts: 4,
                iterations: 4000,
            },
            None,
        )
        .positions;
        if served(&q) < before.served {
            continue;
        }
        let mut r: Vec<Point> = after.positions.clone();
        let order = uavreg::control::matching::assign(&q, &r[..n]);
        let mut rr: Vec<Point> = (0..n).map(|i| within(r[order[i]], q[i])).collect();
        rr.push(r[(0..=n).find(|k| !order.contains(k)).unwrap_or(n)]);
        r = rr;
        let mut cur = served(&r);
        let steps = STEPS;
        for it in 0..steps {
            let temp = 2.0 * (1.0 - it as f64 / steps as f64);
            let step = 0.05 + 0.5 * (1.0 - it as f64 / steps as f64);
            let (mut q2, mut r2) = (q.clone(), r.clone());
            let k = rng.random_range(0..2 * n + 1);
            let jitter = |c: Point, rng: &mut ChaCha8Rng| {
                clamp(Point::new(
                    c.x + rng.random_range(-step..step),
                    c.y + rng.random_range(-step..step),
                ))
            };
            if k < n {
                q2[k] = jitter(q2[k], &mut rng);
                r2[k] = within(r2[k], q2[k]);
            } else {
                let j = k - n;
                r2[j] = jitter(r2[j], &mut rng);
                if j < n {
                    r2[j] = within(r2[j], q2[j]);
                }
            }
            if served(&q2) < before.served {
                continue;
            }
            let v = served(&r2);
            if v >= cur || rng.random::<f64>() < ((v as f64 - cur as f64) / temp.max(1e-3)).exp() {
                (q, r, cur) = (q2, r2, v);
                best = best.max(cur);
            }
        }
    }
    println!(
        "best reachable in the first serving epoch from the optimum for {n}: {best} (optimum for {}: {})",
        n + 1,
        after.served
    );
}
