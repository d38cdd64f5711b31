//! Criterion benchmarks of the trainer's throughput (feature `train`) at
//! N = 5: one DDPG and one TD3 update for each network size (the paper's
//! 400-300 at batch 512; 256-256 and 128-128 at batch 256), and one worker
//! step (nalgebra actor + noise + environment).

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use uavreg::env::Env;
use uavreg::learn::config::TrainConfig;
use uavreg::learn::ddpg::Learner;
use uavreg::learn::replay::{Batch, Replay, Transition};
use uavreg::learn::rollout::{Noise, Rollout, Task};
use uavreg::policy::{Actor, Normalization};
use uavreg::scenario::Scenario;

fn bench(c: &mut Criterion) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("bringup/scenarios/quit-n5.toml");
    let s = Scenario::load(&p).expect("scenario");
    let (sdim, adim) = (15, 10);
    let mut replay = Replay::new(10_000, sdim, adim);
    for k in 0..5_000 {
        let f = |i: usize| ((k * 31 + i * 7) % 97) as f32 / 48.0 - 1.0;
        replay.push(&Transition {
            state: (0..sdim).map(f).collect(),
            action: (0..adim).map(|i| f(i + 3)).collect(),
            reward: f(1).abs(),
            next_state: (0..sdim).map(|i| f(i + 1)).collect(),
            discount: if k % 100 == 99 { 0.0 } else { 0.9 },
        });
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut batch = Batch::default();
    for (hidden, size) in [
        (vec![400, 300], 512),
        (vec![256, 256], 256),
        (vec![128, 128], 256),
    ] {
        for td3 in [false, true] {
            let cfg = TrainConfig {
                hidden: hidden.clone(),
                batch: size,
                td3,
                ..TrainConfig::default()
            };
            let mut learner = Learner::new(&cfg, sdim, adim).expect("learner");
            let name = format!(
                "{}_update/{}-{}/batch={size}/N=5",
                if td3 { "td3" } else { "ddpg" },
                hidden[0],
                hidden[1]
            );
            c.bench_function(&name, |b| {
                b.iter(|| {
                    replay.sample(size, &mut rng, &mut batch);
                    black_box(learner.update(&batch, None))
                })
            });
        }
    }
    let cfg = TrainConfig::default();
    let learner = Learner::new(&cfg, sdim, adim).expect("learner");
    let norm = Normalization::for_scenario(&s.config);
    let actor = Actor::new(&learner.actor_weights(), &norm).expect("actor");
    let task = Task::Scenario {
        env: Box::new(Env::new(s.config.clone())),
        space: cfg.action_space(&s.config),
    };
    let mut rollout = Rollout::new(task, norm, cfg.gamma, Noise::new(0.6, 0.9995, 0.0), 1);
    c.bench_function("worker_step/N=5 (128-128)", |b| {
        b.iter(|| black_box(rollout.step(&actor, false)))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
