//! How many users a join scenario's fleet can serve in the joiner's first
//! serving epoch, when the epoch before it the N serving UAVs still serve
//! their own static optimum (`control::handover`): whether the largest
//! possible transition gain, which assumes the optimum for N + 1 there, can
//! be reached at all.
//!
//! ```sh
//! cargo run --release --example join_reach -- join-n4
//! ```

use std::path::Path;

use uavreg::control::handover::{HandoverSearch, handover};
use uavreg::model::AccessModel;
use uavreg::scenario::Scenario;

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
    let n = s.config.uavs.iter().filter(|u| u.launch.is_none()).count();
    let h = handover(
        &AccessModel::new(p),
        s.config.crowd.initial(),
        n,
        p.area_side,
        p.d_max,
        &HandoverSearch::default(),
    );
    println!(
        "{name}: from a placement serving {} (the optimum for {n}), one slot of flight serves {} with the joiner",
        h.before, h.after
    );
    for (i, (w, r)) in h.wait.iter().zip(&h.serve).enumerate() {
        println!(
            "  UAV slot {}: waits at ({:.3}, {:.3}), serves from ({:.3}, {:.3})",
            i + 1,
            w.x,
            w.y,
            r.x,
            r.y
        );
    }
    if let Some(j) = h.serve.last() {
        println!("  joiner: serves from ({:.3}, {:.3})", j.x, j.y);
    }
}
