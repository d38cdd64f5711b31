//! Criterion benchmarks of the direct search (no libtorch) at N = 5: one
//! greedy episode of the actor for each network size, and one search
//! generation (8 mirrored pairs: 16 episodes, plus the start's and the
//! update's) on the machine's threads. Episodes per second = 1 / the episode
//! time; per generation, 18 / its time.

use std::hint::black_box;
use std::path::Path;
use std::sync::atomic::AtomicBool;

use criterion::{Criterion, criterion_group, criterion_main};
use uavreg::env::{ActionDecoding, ActionSpace, EdgeRule, Env};
use uavreg::learn::search::{SearchSettings, greedy_score, search};
use uavreg::policy::{ActorWeights, LayerWeights, Normalization};
use uavreg::scenario::Scenario;

/// Deterministic weights for `dims` (xorshift), small enough to keep the
/// UAVs moving without saturating.
fn weights(dims: &[usize]) -> ActorWeights {
    let mut s: u32 = 0x2545_F491;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        (s as f32 / u32::MAX as f32 - 0.5) * 0.2
    };
    ActorWeights {
        layers: dims
            .windows(2)
            .map(|d| LayerWeights {
                out: d[1],
                inp: d[0],
                weight: (0..d[0] * d[1]).map(|_| next()).collect(),
                bias: (0..d[1]).map(|_| next()).collect(),
            })
            .collect(),
    }
}

fn bench(c: &mut Criterion) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("bringup/scenarios/quit-n5.toml");
    let s = Scenario::load(&p).expect("scenario");
    let config = &s.config;
    let norm = Normalization::for_scenario(config);
    let space = ActionSpace {
        decoding: ActionDecoding::Cartesian,
        d_max: config.params.d_max,
        edge: EdgeRule::Shorten,
    };
    for hidden in [[128, 128], [256, 256], [400, 300]] {
        let w = weights(&[15, hidden[0], hidden[1], 10]);
        let mut env = Env::new(config.clone());
        c.bench_function(
            &format!("search_episode/{}-{}/N=5", hidden[0], hidden[1]),
            |b| b.iter(|| black_box(greedy_score(&mut env, &w, &norm, &space).unwrap().0)),
        );
    }
    let w = weights(&[15, 128, 128, 10]);
    let settings = SearchSettings {
        generations: 1,
        directions: 8,
        sigma: 0.002,
        step: 0.5,
        top: 4,
        threads: 0,
        seed: 1,
        max_seconds: 0.0,
    };
    let stop = AtomicBool::new(false);
    c.bench_function("search_generation/128-128/N=5 (all threads)", |b| {
        b.iter(|| {
            black_box(search(config, &norm, &space, &w, &settings, &stop, &mut |_| {}).unwrap())
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
