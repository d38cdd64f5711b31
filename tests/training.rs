//! The trainer (feature `train`): the tch/nalgebra parity of the actor, the
//! APC plumbing, and learning a small scenario within 60 s.
#![cfg(feature = "train")]

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use uavreg::control::optimum::{SearchConfig, static_optimum};
use uavreg::learn::config::{Algorithm, TrainConfig};
use uavreg::learn::ddpg::Learner;
use uavreg::learn::host;
use uavreg::model::AccessModel;
use uavreg::policy::{Actor, Normalization};
use uavreg::scenario::Scenario;

fn scenario(rel: &str) -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).unwrap()
}

#[test]
fn nalgebra_actor_equals_tch_actor() {
    let s = scenario("bringup/scenarios/quit-n6.toml");
    let cfg = TrainConfig::default();
    let n = s.config.uavs.len();
    let learner = Learner::new(&cfg, 3 * n, 2 * n).unwrap();
    let norm = Normalization::for_scenario(&s.config);
    let actor = Actor::new(&learner.actor_weights(), &norm).unwrap();
    // Random-looking raw states over the physical ranges.
    let mut worst: f64 = 0.0;
    for k in 0..64 {
        let raw: Vec<f64> = (0..3 * n)
            .map(|i| {
                let u = ((k * 37 + i * 11) % 101) as f64 / 100.0;
                if i < 2 * n {
                    10.0 * u
                } else {
                    150.0 + 1850.0 * u
                }
            })
            .collect();
        let normed: Vec<f32> = norm.apply(&raw).iter().map(|&x| x as f32).collect();
        let t = learner.actor_forward(&normed);
        let a = actor.act(&raw);
        for (x, y) in a.iter().zip(&t) {
            worst = worst.max((x - f64::from(*y)).abs());
        }
    }
    assert!(worst < 1e-5, "largest difference {worst}");
}

fn small(cfg: TrainConfig) -> TrainConfig {
    TrainConfig {
        hidden: vec![64, 64],
        batch: 64,
        warmup: 64,
        buffer: 100_000,
        ..cfg
    }
}

#[test]
fn apc_workers_all_deliver_and_get_newer_parameters() {
    let s = scenario("tests/data/one-uav.toml");
    let cfg = small(TrainConfig {
        algorithm: Algorithm::Apc,
        workers: 3,
        episodes: 24,
        demo_episodes: 0,
        bc_updates: 0,
        patience: 0,
        ..TrainConfig::default()
    });
    let mut seen = 0;
    let r = host::run(&s.config, &cfg, &AtomicBool::new(false), &mut |_| seen += 1).unwrap();
    assert_eq!(r.log.len(), 24);
    assert_eq!(seen, 24);
    let mut versions: BTreeMap<usize, Vec<u64>> = BTreeMap::new();
    for e in &r.log {
        versions.entry(e.worker).or_default().push(e.actor_version);
    }
    assert_eq!(
        versions.keys().copied().collect::<Vec<_>>(),
        vec![0, 1, 2],
        "every worker's episodes reach the host"
    );
    for (w, v) in &versions {
        assert!(
            v.windows(2).all(|p| p[0] <= p[1]),
            "worker {w} got older parameters: {v:?}"
        );
        assert!(
            v.last() > v.first(),
            "worker {w} never got newer parameters: {v:?}"
        );
    }
    // The host kept its update-per-step ratio.
    assert!(r.updates as f64 <= cfg.updates_per_step * r.steps as f64 + 1.0);
    assert!(r.updates > 0);
}

#[test]
fn ddpg_learns_one_uav_to_90_percent_of_its_optimum_in_60_s() {
    let s = scenario("tests/data/one-uav.toml");
    let access = AccessModel::new(&s.config.params);
    let optimum = static_optimum(
        &access,
        s.config.crowd.initial(),
        1,
        10.0,
        &SearchConfig::default(),
        None,
    )
    .served;
    assert_eq!(optimum, 20);
    let cfg = small(TrainConfig {
        algorithm: Algorithm::Ddpg,
        max_minutes: 1.0,
        episodes: 10_000,
        demo_episodes: 0,
        bc_updates: 0,
        actor_lr: 1e-3,
        critic_lr: 1e-3,
        tau: 0.01,
        patience: 0,
        ..TrainConfig::default()
    });
    let r = host::run(&s.config, &cfg, &AtomicBool::new(false), &mut |_| {}).unwrap();
    assert!(r.wall_s < 75.0);
    let norm = Normalization::for_scenario(&s.config);
    let config = Arc::clone(&s.config);
    let best = r
        .candidates
        .iter()
        .map(|c| &c.weights)
        .chain(std::iter::once(&r.last))
        .map(|w| host::greedy_score(&config, w, &norm, &cfg).1)
        .map(|served| served[served.len() - 10..].iter().sum::<usize>() as f64 / 10.0)
        .fold(0.0, f64::max);
    assert!(
        best >= 0.9 * optimum as f64,
        "settled at {best} of {optimum}"
    );
}
