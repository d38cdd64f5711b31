//! The `uavreg` command line (clap): one module per subcommand.

/// `writeln!` to the command's output, with `?` on the I/O error (so that a
/// closed pipe ends the command instead of panicking as `println!` does).
macro_rules! outln {
    ($out:expr, $($arg:tt)*) => {
        std::io::Write::write_fmt(&mut $out, format_args!("{}\n", format_args!($($arg)*)))?
    };
}

mod bag;
mod eval;
mod eval_draws;
mod optimize;
#[cfg(feature = "train")]
mod pendulum;
mod progress;
mod report;
mod ros_nodes;
mod served;
#[cfg(feature = "train")]
mod train;
mod tune;
mod users;

use std::path::Path;

use anyhow::Result;
use clap::{Parser, Subcommand};

use crate::control::optimum::SearchConfig;
use crate::scenario::Scenario;

/// Responsive regulation of a UAV base-station fleet (Zhang et al.).
#[derive(Debug, Parser)]
#[command(name = "uavreg", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
    /// What followed `--ros-args` (set by `main`, see
    /// [`crate::ros::rcl::args::split_ros_args`]).
    #[arg(skip)]
    pub ros_args: Vec<String>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Write a scenario's users at epoch 0 as CSV (header `x,y`, units).
    Users(users::Args),
    /// Count the users served by UAVs listed in a CSV.
    Served(served::Args),
    /// Search the static optimum of a scenario's users.
    Optimize(optimize::Args),
    /// Run one episode of a controller and score it.
    Eval(eval::Args),
    /// Regenerate the results page from the shipped policies.
    Report(report::Args),
    /// The ROS 2 ground_control node: runs a policy on a fleet over DDS.
    GroundControl(ros_nodes::GroundControlArgs),
    /// The ROS 2 fleet_sim node: emulates a scenario's fleet and users.
    FleetSim(ros_nodes::FleetSimArgs),
    /// Train a residual policy over a family's training days (no libtorch).
    Tune(tune::Args),
    /// Recordings: `bag repair DIR` makes a cut one whole.
    Bag(bag::Args),
    /// Train a policy with DDPG in the APC structure (feature `train`).
    #[cfg(feature = "train")]
    Train(train::Args),
    /// The learner on Gymnasium's Pendulum-v1, as CleanRL runs it (feature
    /// `train`): the check against a peer.
    #[cfg(feature = "train")]
    Pendulum(pendulum::Args),
}

/// Options of the static-optimum search, shared by `optimize` and `eval`.
#[derive(Debug, Clone, clap::Args)]
pub struct SearchArgs {
    /// Seed of the static-optimum search.
    #[arg(long, default_value_t = SearchConfig::default().seed)]
    pub search_seed: u64,
    /// Annealing runs of the search (1..=10000).
    #[arg(long, default_value_t = SearchConfig::default().restarts,
          value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub restarts: u32,
    /// Proposals per run (1..=10000000).
    #[arg(long, default_value_t = SearchConfig::default().iterations,
          value_parser = clap::value_parser!(u32).range(1..=10_000_000))]
    pub iterations: u32,
}

impl SearchArgs {
    /// The search configuration these options give.
    pub fn config(&self) -> SearchConfig {
        SearchConfig {
            seed: self.search_seed,
            restarts: self.restarts,
            iterations: self.iterations,
        }
    }
}

fn load(path: &Path) -> Result<Scenario> {
    Ok(Scenario::load(path)?)
}

/// The short hash of the checkout's HEAD, for a policy's provenance
/// (`unknown` outside a git checkout).
fn commit() -> String {
    std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

/// The day `draw` of the family of the scenario at `path` (0: the file).
fn load_draw(path: &Path, draw: u64) -> Result<Scenario> {
    let s = Scenario::load(path)?;
    Ok(if draw == 0 { s } else { s.drawn(draw)? })
}

/// Writes `served` (epoch 0 first) as rows of ten, each headed by its
/// epoch range: the "served per epoch" block of `eval` and `fleet-sim`.
fn write_served(out: &mut impl std::io::Write, served: &[usize]) -> std::io::Result<()> {
    writeln!(out, "served per epoch:")?;
    for (row, chunk) in served.chunks(10).enumerate() {
        let line: Vec<String> = chunk.iter().map(|n| format!("{n:3}")).collect();
        writeln!(
            out,
            "  {:3}-{:3}: {}",
            row * 10,
            row * 10 + chunk.len() - 1,
            line.join(" ")
        )?;
    }
    Ok(())
}

/// Whether `e` is a write to a closed pipe (`uavreg … | head`), which ends
/// the command quietly.
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    if !cli.ros_args.is_empty()
        && !matches!(
            cli.command,
            Command::GroundControl(_) | Command::FleetSim(_)
        )
    {
        anyhow::bail!("--ros-args is only for ground-control and fleet-sim");
    }
    match cli.command {
        Command::Users(a) => users::run(a),
        Command::Served(a) => served::run(a),
        Command::Optimize(a) => optimize::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Report(a) => report::run(a),
        Command::GroundControl(a) => ros_nodes::run_ground_control(a, &cli.ros_args),
        Command::FleetSim(a) => ros_nodes::run_fleet_sim(a, &cli.ros_args),
        Command::Bag(a) => bag::run(a),
        Command::Tune(a) => tune::run(a),
        #[cfg(feature = "train")]
        Command::Train(a) => train::run(a),
        #[cfg(feature = "train")]
        Command::Pendulum(a) => pendulum::run(a),
    }
}
