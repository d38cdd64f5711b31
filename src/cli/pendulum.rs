//! `uavreg pendulum --algorithm ddpg|td3 --seed S --steps N
//! --learning-starts M --out FILE.csv`: the learner on Gymnasium's
//! Pendulum-v1 as CleanRL runs it (feature `train`); writes each episode's
//! return as CleanRL prints it (`global_step,episodic_return`).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result, anyhow};

use crate::learn::pendulum_run::{PendulumRun, final_return, train};

/// Options of `pendulum`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// `ddpg` or `td3`.
    #[arg(long, default_value = "td3")]
    pub algorithm: String,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Environment steps in all.
    #[arg(long, default_value_t = 25_000)]
    pub steps: usize,
    /// Random actions before learning.
    #[arg(long, default_value_t = 2_500)]
    pub learning_starts: usize,
    /// The returns' CSV.
    #[arg(long)]
    pub out: PathBuf,
}

/// Trains and writes the returns.
pub fn run(a: Args) -> Result<()> {
    let td3 = match a.algorithm.as_str() {
        "ddpg" => false,
        "td3" => true,
        other => return Err(anyhow!("--algorithm {other:?}: expected ddpg or td3")),
    };
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create", dir.display()))?;
    }
    let mut file = std::io::BufWriter::new(
        std::fs::File::create(&a.out)
            .with_context(|| format!("{}: cannot create", a.out.display()))?,
    );
    writeln!(file, "global_step,episodic_return")?;
    let mut failed = None;
    let t0 = std::time::Instant::now();
    let run = PendulumRun {
        td3,
        seed: a.seed,
        total_steps: a.steps,
        learning_starts: a.learning_starts,
    };
    let returns = train(&run, &mut |e| {
        if let Err(err) =
            writeln!(file, "{},{}", e.step, e.episodic_return).and_then(|()| file.flush())
        {
            failed.get_or_insert(err);
        }
    })?;
    if let Some(err) = failed {
        return Err(anyhow!("{}: cannot write: {err}", a.out.display()));
    }
    println!(
        "pendulum {} seed {}: {} episodes in {:.0} s; mean return of the last 10: {:.1}; wrote {}",
        a.algorithm,
        a.seed,
        returns.len(),
        t0.elapsed().as_secs_f64(),
        final_return(&returns, 10),
        a.out.display()
    );
    Ok(())
}
