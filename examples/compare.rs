//! Loads a scenario, runs passive reaction and the shipped policy for it,
//! and prints both episode scores.
//!
//! ```sh
//! cargo run --release --example compare -- quit-n5
//! ```

use std::path::Path;

use uavreg::control::passive::Passive;
use uavreg::control::trained::PolicyController;
use uavreg::env::Env;
use uavreg::episode::run_episode;
use uavreg::measure::episode_score;
use uavreg::policy::Policy;
use uavreg::scenario::Scenario;

fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "quit-n5".into());
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scenario = match Scenario::load(&root.join(format!("bringup/scenarios/{name}.toml"))) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("compare: {e}");
            std::process::exit(1);
        }
    };
    let policy = match Policy::load(&root.join(format!("policies/{name}.toml"))) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("compare: {e}");
            std::process::exit(1);
        }
    };
    let p = scenario.config.params.clone();
    let mut env = Env::new(scenario.config.clone());
    let passive = run_episode(&mut env, &mut Passive::default());
    let trained = run_episode(&mut env, &mut PolicyController::new(policy));
    let sc = |served: &[usize]| episode_score(served, p.beta, p.horizon);
    println!("{name}: passive SC {:.0}", sc(&passive.served));
    println!(
        "{name}: policy  SC {:.0} ({:+.2}% over passive)",
        sc(&trained.served),
        100.0 * (sc(&trained.served) / sc(&passive.served) - 1.0)
    );
}
