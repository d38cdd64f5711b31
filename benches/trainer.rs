//! Criterion benchmarks of the trainer's throughput (feature `train`): one
//! DDPG update at the paper's sizes (400-300, batch 512), and one worker step
//! (nalgebra actor + noise + environment), at N = 5.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use uavreg::env::Env;
use uavreg::learn::config::TrainConfig;
use uavreg::learn::ddpg::Learner;
use uavreg::learn::replay::{Batch, Replay, Transition};
use uavreg::learn::rollout::{Noise, Rollout};
use uavreg::policy::{Actor, EdgeRule, Normalization};
use uavreg::scenario::Scenario;

fn bench(c: &mut Criterion) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("bringup/scenarios/quit-n5.toml");
    let s = Scenario::load(&p).expect("scenario");
    let cfg = TrainConfig::default();
    let (sdim, adim) = (15, 10);
    let mut learner = Learner::new(&cfg, sdim, adim).expect("learner");
    let mut replay = Replay::new(10_000, sdim, adim);
    for k in 0..5_000 {
        let f = |i: usize| ((k * 31 + i * 7) % 97) as f32 / 48.0 - 1.0;
        replay.push(&Transition {
            state: (0..sdim).map(f).collect(),
            action: (0..adim).map(|i| f(i + 3)).collect(),
            reward: f(1).abs(),
            next_state: (0..sdim).map(|i| f(i + 1)).collect(),
            terminal: k % 100 == 99,
        });
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut batch = Batch::default();
    c.bench_function("ddpg_update/400-300/batch=512/N=5", |b| {
        b.iter(|| {
            replay.sample(512, &mut rng, &mut batch);
            black_box(learner.update(&batch, None))
        })
    });
    let norm = Normalization::for_scenario(&s.config);
    let actor = Actor::new(&learner.actor_weights(), &norm).expect("actor");
    let mut rollout = Rollout::new(
        Env::new(s.config.clone()),
        norm,
        EdgeRule::Shorten,
        Noise::new(0.6, 0.9995, 0.0),
        1,
    );
    c.bench_function("worker_step/N=5", |b| {
        b.iter(|| black_box(rollout.step(&actor, false)))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
