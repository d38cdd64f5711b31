//! `uavreg report [--policies DIR] [--scenarios DIR] [--out DIR]`.

use std::path::PathBuf;

use anyhow::Result;

use crate::report::{Inputs, build};
use crate::scenario::names;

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
        &names(),
    )?;
    println!("wrote {}", page.display());
    Ok(())
}
