//! `uavreg optimize --scenario FILE [--uavs N]`.

use std::path::PathBuf;

use anyhow::{Result, bail};

use super::SearchArgs;
use crate::control::optimum::static_optimum_observed;
use crate::model::AccessModel;
use crate::model::access::MAX_UAVS;

/// Options of `optimize`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML); its parameters and its users at epoch 0 are used.
    #[arg(long)]
    pub scenario: PathBuf,
    /// Number of serving UAVs to place (default: every UAV of the scenario).
    #[arg(long)]
    pub uavs: Option<usize>,
    /// Print one JSON object `{"served": n, "positions": [{"x":…,"y":…}, …]}`.
    #[arg(long, conflicts_with = "toml")]
    pub json: bool,
    /// Print the placement as `[[uavs]]` tables for a scenario file.
    #[arg(long)]
    pub toml: bool,
    #[command(flatten)]
    pub search: SearchArgs,
}

/// Prints the served count and the positions of the static optimum.
pub fn run(a: Args) -> Result<()> {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let s = super::load(&a.scenario)?;
    let cfg = &s.config;
    let n = a.uavs.unwrap_or(cfg.uavs.len());
    if n == 0 || n > MAX_UAVS {
        bail!("--uavs: must be in 1..={MAX_UAVS} (got {n})");
    }
    let access = AccessModel::new(&cfg.params);
    let search = a.search.config();
    let users = cfg.crowd.initial();
    let bar = super::progress::bar(u64::from(search.restarts.max(1)), "optimize: runs");
    let p = static_optimum_observed(
        &access,
        users,
        n,
        cfg.params.area_side,
        &search,
        None,
        &mut |r| bar.set_position(u64::from(r)),
    );
    bar.finish_and_clear();
    if a.json {
        outln!(out, "{}", serde_json::to_string(&p)?);
    } else if a.toml {
        outln!(
            out,
            "# static optimum: {} of {} users served (uavreg optimize, search seed {}, {} runs x {} proposals)",
            p.served,
            users.len(),
            search.seed,
            search.restarts,
            search.iterations
        );
        for q in &p.positions {
            outln!(out, "[[uavs]]\nx = {}\ny = {}\n", q.x, q.y);
        }
    } else {
        outln!(
            out,
            "served {} of {} users with {n} UAVs",
            p.served,
            users.len()
        );
        for (i, q) in p.positions.iter().enumerate() {
            outln!(out, "uav{} {:.6} {:.6}", i + 1, q.x, q.y);
        }
    }
    Ok(())
}
