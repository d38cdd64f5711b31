//! Criterion benchmarks of ground_control's per-epoch work at N = 6 (issue
//! 4's target: actor inference ≤ 20 µs per decision): the actor's nalgebra
//! forward pass alone, and a whole decision (state built from the held
//! readings, actor, decoding, edge shortening, six MoveCommands).

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use uavreg::control::trained::PolicyController;
use uavreg::policy::Policy;
use uavreg::ros::ground_control::decide::{Decider, DeciderConfig, Reading};
use uavreg::ros::msg::Time;

/// "128-128" for `[128, 128]`.
fn hidden_name(h: &[usize]) -> String {
    h.iter().map(usize::to_string).collect::<Vec<_>>().join("-")
}

fn bench(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let policy = Policy::load(&root.join("policies/quit-n6.toml")).expect("policy");
    let n = policy.meta.scenario.uavs;
    assert_eq!(n, 6);
    // Two states: a typical one, and one with the batteries near empty
    // (different hidden units active).
    let mut typical: Vec<f64> = (0..n).map(|k| 1.0 + 1.3 * k as f64).collect();
    typical.extend(std::iter::repeat_n(5.0, n));
    typical.extend(std::iter::repeat_n(1600.0, n));
    let odd: Vec<f64> = (0..3 * n).map(|i| 1.0 + i as f64 * 0.37).collect();
    for (name, state) in [("typical", typical), ("batteries low", odd)] {
        c.bench_function(
            &format!(
                "actor/N=6 ({}, nalgebra), {name} state",
                hidden_name(&policy.meta.actor.hidden)
            ),
            |b| b.iter(|| policy.actor.act(black_box(&state))),
        );
    }
    let config = DeciderConfig::defaults((1..=n).map(|k| format!("uav{k}")).collect());
    let mut d = Decider::new(config, PolicyController::new(policy)).expect("decider");
    let mut t = 0u32;
    c.bench_function("decision/N=6 (ingest 18 readings + decide)", |b| {
        b.iter(|| {
            let stamp = Some(Time::from_secs(f64::from(t) * 10.0));
            for k in 0..n {
                let x = 100.0 + 130.0 * k as f64;
                d.ingest(
                    k,
                    stamp,
                    Reading::Pose {
                        x,
                        y: 500.0,
                        z: 300.0,
                    },
                )
                .unwrap();
                d.ingest(k, stamp, Reading::Battery { percentage: 0.8 })
                    .unwrap();
                d.ingest(k, None, Reading::Altitude { metres: 300.0 })
                    .unwrap();
            }
            let out = d.decide(t).expect("decided");
            t += 1;
            black_box(out)
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
