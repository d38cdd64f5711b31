//! `uavreg report [--policies DIR] [--scenarios DIR] [--out DIR]`.

use std::path::PathBuf;

use anyhow::{Result, anyhow};

use crate::report::{Inputs, build};

/// The 14 scenarios of MODEL.md's table.
pub const SCENARIOS: [&str; 14] = [
    "static-n3",
    "static-n4",
    "static-n5",
    "static-n6",
    "quit-n4",
    "quit-n5",
    "quit-n6",
    "join-n3",
    "join-n4",
    "join-n5",
    "dyn-n4",
    "dyn-n5",
    "dyn-quit-n5",
    "dyn-join-n4",
];

/// Options of `report`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Folder of the policies and their logs.
    #[arg(long, default_value = "policies")]
    pub policies: PathBuf,
    /// Folder of the scenario files.
    #[arg(long, default_value = "bringup/scenarios")]
    pub scenarios: PathBuf,
    /// Output folder (README.md and fig/).
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
}

/// Regenerates the results page.
pub fn run(a: Args) -> Result<()> {
    let page = build(
        &Inputs {
            scenarios: a.scenarios,
            policies: a.policies,
            out: a.out,
        },
        &SCENARIOS,
    )
    .map_err(|e| anyhow!(e))?;
    println!("wrote {}", page.display());
    Ok(())
}
