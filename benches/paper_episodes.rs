//! Wall time per 1,000 training episodes of the paper's recipe (feature
//! `train`): `--paper` on static-n5 (APC, one worker per core, one update
//! per collected step, batch 512), with the shorten edge rule so that every
//! episode has its full 100 steps, for 400-300 (the paper's) and 128-128.
//! Not criterion: one measured run per size, after the buffer's warm-up,
//! timed from the host's own episode log.
//!
//! `cargo bench --features train --bench paper_episodes [-- EPISODES]`

use std::path::Path;
use std::sync::atomic::AtomicBool;

use uavreg::env::EdgeRule;
use uavreg::learn::config::TrainConfig;
use uavreg::learn::host;
use uavreg::scenario::Scenario;

fn main() {
    let episodes: u64 = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(30);
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("bringup/scenarios/static-n5.toml");
    let s = Scenario::load(&p).expect("scenario");
    for hidden in [vec![400, 300], vec![128, 128]] {
        let cfg = TrainConfig {
            hidden: hidden.clone(),
            edge: EdgeRule::Shorten,
            // Past the buffer's warm-up (512 steps) before timing starts.
            episodes: episodes + 6,
            max_minutes: 60.0,
            ..TrainConfig::paper()
        };
        let r = host::run(&s.config, &cfg, &AtomicBool::new(false), &mut |_| {}).expect("run");
        let start = &r.log[5];
        let end = r.log.last().expect("episodes");
        let n = (end.episode - start.episode) as f64;
        let per_1000 = 1000.0 * (end.elapsed_s - start.elapsed_s) / n;
        let updates = (end.updates - start.updates) as f64 / n;
        println!(
            "paper recipe, {}-{}, static-n5, {} workers: {:.0} s per 1,000 episodes ({:.2} h; {:.0} updates per episode, {:.1} ms per update)",
            hidden[0],
            hidden[1],
            cfg.worker_count(),
            per_1000,
            per_1000 / 3600.0,
            updates,
            1000.0 * (end.elapsed_s - start.elapsed_s) / (n * updates).max(1.0)
        );
    }
}
