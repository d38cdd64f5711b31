//! `uavreg ground-control --policy FILE [...]` and `uavreg fleet-sim
//! --scenario FILE [...]`: the two ROS 2 nodes. Both also take ROS 2's own
//! `--ros-args -p name:=value -r __ns:=/ns -r __node:=name`; a flag given
//! here wins over the same `-p` parameter.

use std::path::PathBuf;

use anyhow::{Context, Result, anyhow, bail};
use serde_json::json;

use crate::control::passive::Passive;
use crate::env::Env;
use crate::episode::run_episode;
use crate::measure::transition_gain;
use crate::ros::args::{LogLevel, RosArgs, check_known, lookup, parse_ros_args};
use crate::ros::fleet::RunSummary;
use crate::ros::fleet_sim::{self, FleetSimOptions};
use crate::ros::ground_control::{self, GroundControlOptions};

/// Options of `ground-control`.
#[derive(Debug, clap::Args)]
pub struct GroundControlArgs {
    /// Policy sidecar (`policies/NAME.toml`); or `-p policy:=FILE`.
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// Policy schedule (`policies/NAME.schedule.toml`), instead of a policy:
    /// one policy per lineup change; or `-p schedule:=FILE`.
    #[arg(long, conflicts_with = "policy")]
    pub schedule: Option<PathBuf>,
    /// UAV names, comma-separated (default `uav1..uavN` from the policy).
    #[arg(long, value_delimiter = ',')]
    pub uavs: Option<Vec<String>>,
    /// Epoch period T, s (10).
    #[arg(long)]
    pub epoch_period: Option<f64>,
    /// Follow `/clock` (simulated time).
    #[arg(long, num_args = 0..=1, default_missing_value = "true")]
    pub use_sim_time: Option<bool>,
    /// Battery capacity E_cap, unit·s (2000).
    #[arg(long)]
    pub battery_capacity: Option<f64>,
    /// Longest wall-time wait for an epoch's states, s (2).
    #[arg(long)]
    pub decision_timeout: Option<f64>,
    /// Epochs without a good state after which a UAV hovers (3).
    #[arg(long)]
    pub stale_after: Option<u32>,
    /// Read the UAV states with SensorDataQoS (best effort), for a
    /// best-effort publisher such as an autopilot bridge.
    #[arg(long, num_args = 0..=1, default_missing_value = "true")]
    pub sensor_qos: Option<bool>,
    /// Log only warnings and errors to stderr.
    #[arg(long)]
    pub quiet: bool,
    /// At shutdown, write what the run did (decisions, latencies) as JSON.
    #[arg(long, value_name = "FILE")]
    pub report_json: Option<PathBuf>,
}

/// Options of `fleet-sim`.
#[derive(Debug, clap::Args)]
pub struct FleetSimArgs {
    /// Scenario file (TOML); or `-p scenario:=FILE`.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Publish `/clock` and stamp with simulated time (default true).
    #[arg(long, num_args = 0..=1, default_missing_value = "true")]
    pub use_sim_time: Option<bool>,
    /// Step as soon as every command is in (default: as use_sim_time);
    /// false steps every epoch period of wall time.
    #[arg(long, num_args = 0..=1, default_missing_value = "true")]
    pub lockstep: Option<bool>,
    /// Lockstep's longest wait for the commands, s (5).
    #[arg(long)]
    pub command_timeout: Option<f64>,
    /// Write a rosbag2 MCAP recording to this (new) folder.
    #[arg(long, value_name = "DIR")]
    pub record: Option<PathBuf>,
    /// Longest wait for ground_control before epoch 0, s (30).
    #[arg(long, default_value_t = 30.0)]
    pub wait_for_control: f64,
    /// After the run, also run passive reaction in-process and print the
    /// transition gain over it (only `passive`).
    #[arg(long)]
    pub compare: Option<String>,
    /// Print the run as one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Log only warnings and errors to stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// The `--ros-args` of the node `node` (its default name): `-p` names
/// checked against `known`, its remaps, its parameter files read (their
/// parameters before the `-p` ones). What it ignores is warned about.
fn ros_args(raw: &[String], known: &[&str], node: &str) -> Result<RosArgs> {
    let r = parse_ros_args(raw).map_err(|e| anyhow!("--ros-args: {e}"))?;
    check_known(&r, known).map_err(|e| anyhow!("--ros-args: {e}"))?;
    let r = r.for_node(node).map_err(|e| anyhow!("--ros-args: {e}"))?;
    let name = r.node_name.clone().unwrap_or_else(|| node.to_string());
    let fqn = match r.namespace.as_deref() {
        None | Some("/") => format!("/{name}"),
        Some(ns) => format!("{ns}/{name}"),
    };
    let (r, unused) = r.with_params_files(&fqn, known)?;
    for i in &r.ignored {
        eprintln!("[WARN] [{name}]: --ros-args: `{i}` is not used by this node; ignored");
    }
    if !unused.is_empty() {
        eprintln!(
            "[WARN] [{name}]: --params-file: parameters {name} does not declare, ignored: {}",
            unused.join(", ")
        );
    }
    Ok(r)
}

/// Whether the node logs only warnings and errors on stderr: `--quiet`, or
/// `--log-level` warn or above.
fn quiet(flag: bool, ros: &RosArgs, node: &str) -> bool {
    flag || ros.log_level(node).is_some_and(|l| l >= LogLevel::Warn)
}

/// The middleware's log backend (RustDDS, ros2-client): stderr, at
/// warnings unless `RUST_LOG` says otherwise.
fn init_middleware_log() {
    let _ = env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn"))
        .format_timestamp(None)
        .try_init();
}

fn pick<T: crate::ros::args::FromParameter>(
    flag: Option<T>,
    ros: &RosArgs,
    name: &str,
) -> Result<Option<T>> {
    match flag {
        Some(v) => Ok(Some(v)),
        None => lookup(ros, name).map_err(|e| anyhow!("--ros-args: {e}")),
    }
}

/// Runs ground_control until SIGINT/SIGTERM.
pub fn run_ground_control(a: GroundControlArgs, raw_ros: &[String]) -> Result<()> {
    let ros = ros_args(
        raw_ros,
        &GroundControlOptions::PARAMETERS,
        ground_control::NODE_NAME,
    )?;
    let policy_flag = a.policy.is_some();
    let policy: Option<String> = pick(a.policy.map(|p| p.display().to_string()), &ros, "policy")?;
    let schedule: Option<String> = pick(
        a.schedule.map(|p| p.display().to_string()),
        &ros,
        "schedule",
    )?;
    let schedule = schedule.filter(|s| !s.is_empty()).map(PathBuf::from);
    let policy = match (policy.filter(|p| !p.is_empty()), &schedule) {
        (Some(p), None) => p,
        (None, Some(_)) => String::new(),
        // A schedule wins over a `policy` parameter (a launch file passes
        // both); the two flags together are refused by the parser.
        (Some(_), Some(_)) if !policy_flag => String::new(),
        (Some(_), Some(_)) => bail!("ground-control takes --policy or --schedule, not both"),
        (None, None) => {
            bail!("ground-control needs --policy FILE or --schedule FILE (or -p policy:=FILE)")
        }
    };
    let mut o = GroundControlOptions::new(PathBuf::from(policy));
    o.schedule = schedule;
    o.uavs = pick(a.uavs, &ros, "uavs")?;
    if let Some(v) = pick(a.epoch_period, &ros, "epoch_period")? {
        o.epoch_period = v;
    }
    if let Some(v) = pick(a.use_sim_time, &ros, "use_sim_time")? {
        o.use_sim_time = v;
    }
    if let Some(v) = pick(a.battery_capacity, &ros, "battery_capacity")? {
        o.battery_capacity = v;
    }
    if let Some(v) = pick(a.decision_timeout, &ros, "decision_timeout")? {
        if !(v.is_finite() && v >= 0.0) {
            return Err(anyhow!("decision_timeout must be ≥ 0 s, got {v}"));
        }
        o.decision_timeout = v;
    }
    if let Some(v) = pick(a.stale_after, &ros, "stale_after")? {
        if v == 0 {
            return Err(anyhow!("stale_after must be ≥ 1 epoch"));
        }
        o.stale_after = v;
    }
    if let Some(ns) = ros.namespace.clone() {
        o.namespace = ns;
    }
    if let Some(n) = ros.node_name.clone() {
        o.node_name = n;
    }
    if let Some(v) = pick(a.sensor_qos, &ros, "sensor_qos")? {
        o.sensor_qos = v;
    }
    o.remaps = ros.remaps.clone();
    o.quiet = quiet(a.quiet, &ros, ground_control::NODE_NAME);
    init_middleware_log();
    let report = ground_control::run(o, None)?;
    if let Some(path) = a.report_json {
        std::fs::write(&path, serde_json::to_string(&report)?)
            .with_context(|| format!("{}: cannot write", path.display()))?;
    }
    Ok(())
}

/// Runs one fleet_sim episode and prints its record.
pub fn run_fleet_sim(a: FleetSimArgs, raw_ros: &[String]) -> Result<()> {
    let ros = ros_args(raw_ros, &FleetSimOptions::PARAMETERS, fleet_sim::NODE_NAME)?;
    let scenario: Option<String> = pick(
        a.scenario.map(|p| p.display().to_string()),
        &ros,
        "scenario",
    )?;
    let scenario = scenario
        .ok_or_else(|| anyhow!("fleet-sim needs --scenario FILE (or -p scenario:=FILE)"))?;
    let mut o = FleetSimOptions::new(PathBuf::from(scenario));
    if let Some(v) = pick(a.use_sim_time, &ros, "use_sim_time")? {
        o.use_sim_time = v;
    }
    o.lockstep = pick(a.lockstep, &ros, "lockstep")?.unwrap_or(o.use_sim_time);
    if let Some(v) = pick(a.command_timeout, &ros, "command_timeout")? {
        if !(v.is_finite() && v >= 0.0) {
            return Err(anyhow!("command_timeout must be ≥ 0 s, got {v}"));
        }
        o.command_timeout = v;
    }
    let record: Option<String> = pick(a.record.map(|p| p.display().to_string()), &ros, "record")?;
    o.record = record.filter(|r| !r.is_empty()).map(PathBuf::from);
    o.wait_for_control = a.wait_for_control;
    if let Some(ns) = ros.namespace.clone() {
        o.namespace = ns;
    }
    if let Some(n) = ros.node_name.clone() {
        o.node_name = n;
    }
    o.remaps = ros.remaps.clone();
    o.quiet = quiet(a.quiet, &ros, fleet_sim::NODE_NAME);
    init_middleware_log();
    let compare = match a.compare.as_deref() {
        None => false,
        Some("passive") => true,
        Some(other) => {
            return Err(anyhow!(
                "--compare: only `passive` is supported (got `{other}`)"
            ));
        }
    };
    let scenario_path = o.scenario.clone();
    let summary = fleet_sim::run(o)?;
    let gain = if compare {
        let s = crate::scenario::Scenario::load(&scenario_path)?;
        let mut env = Env::new(s.config.clone());
        let pe = run_episode(&mut env, &mut Passive::new(Default::default()));
        let beta = s.config.params.beta;
        let ps = crate::measure::episode_score(&pe.served, beta, s.config.params.horizon);
        Some((
            transition_gain(
                &pe.served,
                &pe.changes,
                &summary.served,
                &summary.changes.iter().map(|c| c.epoch).collect::<Vec<_>>(),
                beta,
            ),
            ps,
        ))
    } else {
        None
    };
    print_summary(&summary, gain, a.json)
}

type Gain = Option<(Option<crate::measure::TransitionGain>, f64)>;

fn print_summary(s: &RunSummary, gain: Gain, as_json: bool) -> Result<()> {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if as_json {
        let mut o = json!(s);
        if let Some((g, ps)) = gain {
            o["passive_score"] = json!(ps);
            o["gain"] = json!(g.map(|g| g.gain));
            o["transition"] = json!(g);
        }
        outln!(out, "{o}");
        return Ok(());
    }
    let epochs = s.served.len().saturating_sub(1);
    outln!(
        out,
        "{} over ROS 2: score SC = {:.0} over epochs 1..{epochs}; commands for {} of {} UAV-epochs",
        s.scenario,
        s.score,
        s.commands.iter().sum::<usize>(),
        s.commands.len() * s.positions.first().map_or(0, Vec::len)
    );
    if s.changes.is_empty() {
        outln!(out, "lineup changes: none");
    } else {
        let c: Vec<String> = s
            .changes
            .iter()
            .map(|c| format!("epoch {}: {} {}", c.epoch, c.uav, c.status))
            .collect();
        outln!(out, "lineup changes: {}", c.join("; "));
    }
    super::write_served(&mut out, &s.served)?;
    if let Some((g, ps)) = gain {
        match g {
            None => outln!(
                out,
                "vs passive reaction (SC {ps:.0}): no lineup change to compare"
            ),
            Some(g) => outln!(
                out,
                "vs passive reaction: SC {:.0} vs {ps:.0}; transition gain {:+.2}% over epochs {}..{} (SC {:.0} vs {:.0})",
                s.score,
                100.0 * g.gain,
                g.from,
                g.to,
                g.score,
                g.passive_score
            ),
        }
    }
    Ok(())
}
