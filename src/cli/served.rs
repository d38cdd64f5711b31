//! `uavreg served --uavs U.csv --users P.csv [--json]`.

use std::path::PathBuf;

use anyhow::{Result, bail};

use crate::model::access::MAX_UAVS;
use crate::model::{AccessModel, Evaluator, Params};
use crate::points::read_points;

/// Options of `served`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// UAV positions, CSV with header `x,y` (units); all serve at altitude H.
    #[arg(long)]
    pub uavs: PathBuf,
    /// User positions, CSV with header `x,y` (units).
    #[arg(long)]
    pub users: PathBuf,
    /// Print `{"served": n, "assoc": [uav index or -1 per user]}`.
    #[arg(long)]
    pub json: bool,
}

/// Prints the served count (and with `--json` the association).
pub fn run(a: Args) -> Result<()> {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let uavs = read_points(&a.uavs)?;
    let users = read_points(&a.users)?;
    if uavs.len() > MAX_UAVS {
        bail!(
            "{}: at most {MAX_UAVS} UAVs (got {})",
            a.uavs.display(),
            uavs.len()
        );
    }
    let access = AccessModel::new(&Params::default());
    let mut assoc = Vec::new();
    let served = Evaluator::new().associate(&access, &uavs, &users, &mut assoc);
    if a.json {
        let assoc: Vec<i64> = assoc.iter().map(|a| a.map_or(-1, |i| i as i64)).collect();
        outln!(
            out,
            "{}",
            serde_json::json!({ "served": served, "assoc": assoc })
        );
    } else {
        outln!(out, "{served}");
    }
    Ok(())
}
