//! Criterion benchmarks of the hot path: the served-user count and one
//! environment step, at N = 5 and 6 UAVs with the 100 default users.
//! Target (issue 2): ≥ 300,000 steps per second on one core (≤ 3.3 µs).

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use uavreg::env::{Env, Move};
use uavreg::model::{AccessModel, Evaluator, Point};
use uavreg::scenario::Scenario;

fn scenario(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("bringup/scenarios")
        .join(format!("{name}.toml"));
    Scenario::load(&p).expect("scenario")
}

fn bench(c: &mut Criterion) {
    for (name, n) in [("quit-n5", 5), ("quit-n6", 6)] {
        let s = scenario(name);
        let cfg = s.config.clone();
        let access = AccessModel::new(&cfg.params);
        let users = cfg.crowd.initial().to_vec();
        let uavs: Vec<Point> = cfg.uavs.iter().map(|u| u.pos).collect();
        let mut eval = Evaluator::new();
        c.bench_function(&format!("served/N={n}/users=100"), |b| {
            b.iter(|| eval.served(&access, black_box(&uavs), black_box(&users)))
        });

        // Each UAV circles with small steps so it never leaves the area; the
        // episode is reset when it ends (every 100 steps).
        let mut env = Env::new(cfg.clone());
        let mut t = 0u32;
        c.bench_function(&format!("step/N={n}/users=100"), |b| {
            b.iter(|| {
                if env.is_done() {
                    env.reset();
                }
                let dir = f64::from(t % 8) * std::f64::consts::FRAC_PI_4;
                t = t.wrapping_add(1);
                let moves = [Move {
                    direction: dir,
                    distance: 0.3,
                }; 6];
                black_box(env.step(black_box(&moves[..n])))
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
