//! `uavreg users --scenario FILE [--draw SEED]`.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};

/// Options of `users`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML).
    #[arg(long)]
    pub scenario: PathBuf,
    /// The day of the scenario's family (docs/model.md; 0: the file).
    #[arg(long, default_value_t = 0)]
    pub draw: u64,
}

/// Writes the scenario's users at epoch 0 to standard output.
pub fn run(a: Args) -> Result<()> {
    let s = super::load_draw(&a.scenario, a.draw)?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    crate::points::write_points(&mut out, s.config.crowd.initial()).context("writing users")?;
    out.flush().context("writing users")?;
    Ok(())
}
