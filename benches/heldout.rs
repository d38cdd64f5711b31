//! Criterion benchmarks of held-out evaluation: days scored per second
//! (`heldout::score_draws`: the shipped quit-n5 policy, passive and
//! planner:1 on 4 days, on the machine's threads), with every static-optimum
//! search done afresh and with the searches remembered across the
//! controllers of a day; and one static optimum at N = 5 / 100 users and
//! at 16 UAVs / 1,000 users.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use uavreg::control::Controller;
use uavreg::control::optimum::{SearchConfig, forget_searches, static_optimum};
use uavreg::control::trained::PolicyController;
use uavreg::heldout::{HELD_OUT_FIRST, score_draws};
use uavreg::model::AccessModel;
use uavreg::policy::Policy;
use uavreg::scenario::Scenario;

fn bench(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let s = Scenario::load(&root.join("bringup/scenarios/quit-n5.toml")).expect("scenario");
    let policy = Policy::load(&root.join("policies/quit-n5.toml")).expect("policy");
    let seeds: Vec<u64> = (HELD_OUT_FIRST..HELD_OUT_FIRST + 4).collect();
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get());
    let make = |_: &Scenario| -> anyhow::Result<Vec<Box<dyn Controller>>> {
        Ok(vec![Box::new(PolicyController::new(policy.clone()))])
    };
    let mut g = c.benchmark_group("heldout");
    g.sample_size(10);
    g.bench_function("quit-n5/4 days/searches afresh", |b| {
        b.iter(|| {
            forget_searches();
            black_box(score_draws(&s, &seeds, workers, &make, &|| {}).expect("days"))
        })
    });
    let p = &s.config.params;
    let access = AccessModel::new(p);
    g.bench_function("static optimum/N=5, 100 users", |b| {
        b.iter(|| {
            forget_searches();
            black_box(static_optimum(
                &access,
                s.config.crowd.initial(),
                5,
                p.area_side,
                &SearchConfig::default(),
                None,
            ))
        })
    });
    // 16 UAVs on a 4 × 4 grid over 1,000 users: the four hot spots at 175
    // each and 300 spread uniformly.
    let mut text = String::from(
        "name = \"big-16\"\n[users]\nspot_counts = [175, 175, 175, 175]\nuniform = 300\n",
    );
    for i in 0..16 {
        let (x, y) = (1.5 + 2.33 * f64::from(i % 4), 1.5 + 2.33 * f64::from(i / 4));
        text.push_str(&format!("[[uavs]]\nx = {x:.2}\ny = {y:.2}\n"));
    }
    let big = Scenario::parse(&text, Path::new("big-16.toml")).expect("scenario");
    let p = &big.config.params;
    let big_access = AccessModel::new(p);
    g.bench_function("static optimum/16 UAVs, 1,000 users", |b| {
        b.iter(|| {
            forget_searches();
            black_box(static_optimum(
                &big_access,
                big.config.crowd.initial(),
                16,
                p.area_side,
                &SearchConfig::default(),
                None,
            ))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
