//! The direct search on the episode score (no libtorch): it never ends below
//! its start, its result does not depend on the thread count, and the score
//! it reports is the weights' own.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use uavreg::env::{ActionDecoding, ActionSpace, EdgeRule, Env};
use uavreg::learn::search::{SearchSettings, greedy_score, search};
use uavreg::policy::{ActorWeights, Normalization};
use uavreg::scenario::Scenario;

mod common;

/// A small deterministic actor for `sdim` → `adim`.
fn actor(sdim: usize, adim: usize) -> ActorWeights {
    common::xorshift_weights(&[sdim, 16, 16, adim], 0x9E37_79B9, 0.6)
}

fn settings(threads: usize) -> SearchSettings {
    SearchSettings {
        generations: 40,
        directions: 6,
        sigma: 0.05,
        step: 0.5,
        top: 3,
        threads,
        seed: 11,
        max_seconds: 0.0,
    }
}

#[test]
fn the_search_never_ends_below_its_start_and_ignores_the_thread_count() {
    let s = Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/one-uav.toml"))
        .unwrap();
    let c = &s.config;
    let norm = Normalization::for_scenario(c);
    let space = ActionSpace {
        decoding: ActionDecoding::Cartesian,
        d_max: c.params.d_max,
        edge: EdgeRule::Shorten,
    };
    let start = actor(c.layout.dim(c.uavs.len()), 2 * c.uavs.len());
    let mut env = Env::new(c.clone());
    let start_sc = greedy_score(&mut env, &start, &norm, &space).unwrap().0;
    let mut log = Vec::new();
    let one = search(
        c,
        &norm,
        &space,
        &start,
        &settings(1),
        &AtomicBool::new(false),
        &mut |g| log.push(*g),
    )
    .unwrap();
    assert_eq!(one.start_score, start_sc);
    assert_eq!(one.generations, 40);
    assert!(one.score >= start_sc, "{} < {start_sc}", one.score);
    // The incumbent's score never drops from one generation to the next.
    assert!(log.windows(2).all(|w| w[1].score >= w[0].score));
    assert_eq!(log.last().unwrap().score, one.score);
    // The weights score what the search says.
    assert_eq!(
        greedy_score(&mut env, &one.weights, &norm, &space)
            .unwrap()
            .0,
        one.score
    );
    // Two threads: the same weights.
    let two = search(
        c,
        &norm,
        &space,
        &start,
        &settings(2),
        &AtomicBool::new(false),
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(two.weights, one.weights);
    // A stop before the first generation returns the start.
    let none = search(
        c,
        &norm,
        &space,
        &start,
        &settings(2),
        &AtomicBool::new(true),
        &mut |_| {},
    )
    .unwrap();
    assert_eq!((none.generations, none.score), (0, start_sc));
    assert_eq!(none.weights, start);
}
