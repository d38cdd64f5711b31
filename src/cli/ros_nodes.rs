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
use crate::ros::fleet_sim::fleet::RunSummary;
use crate::ros::fleet_sim::{self, FleetSimOptions, OnLost};
use crate::ros::ground_control::{self, GroundControlOptions, Pilot};
use crate::ros::rcl::args::{RosArgs, check_known, parse_ros_args};
use crate::ros::rcl::identity::NodeIdentity;
use crate::ros::rcl::middleware_log;
use crate::ros::rcl::params::handles::{Param, Typed, fs, gc};
use crate::ros::rcl::params::{self, Kind, ParamSpec};

/// The parameters of a node's table (src/ros/rcl/params.rs), as flags.
pub trait NodeTable {
    /// The node's parameters.
    const TABLE: &'static [ParamSpec];
}

/// ground_control's table.
#[derive(Debug, Clone)]
pub struct GroundControlTable;
impl NodeTable for GroundControlTable {
    const TABLE: &'static [ParamSpec] = GroundControlOptions::PARAMETERS;
}

/// fleet_sim's table.
#[derive(Debug, Clone)]
pub struct FleetSimTable;
impl NodeTable for FleetSimTable {
    const TABLE: &'static [ParamSpec] = FleetSimOptions::PARAMETERS;
}

/// One flag per parameter of the table `T` (`--epoch-period S` for
/// `epoch_period`), as given on the command line.
#[derive(Debug, Clone)]
pub struct ParamFlags<T> {
    /// (parameter name, text given), in table order.
    pub given: Vec<(&'static str, String)>,
    table: std::marker::PhantomData<T>,
}

impl<T: NodeTable> clap::FromArgMatches for ParamFlags<T> {
    fn from_arg_matches(m: &clap::ArgMatches) -> Result<Self, clap::Error> {
        let given = T::TABLE
            .iter()
            .filter_map(|s| m.get_one::<String>(s.name).map(|v| (s.name, v.clone())))
            .collect();
        Ok(Self {
            given,
            table: std::marker::PhantomData,
        })
    }

    fn update_from_arg_matches(&mut self, m: &clap::ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(m)?;
        Ok(())
    }
}

impl<T: NodeTable> clap::Args for ParamFlags<T> {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        T::TABLE.iter().fold(cmd, |cmd, s| {
            let unit = if s.unit.is_empty() {
                String::new()
            } else {
                format!(" [{}]", s.unit)
            };
            // clap keeps a flag's name for the life of the program; these
            // few are made once, at start-up.
            let long: &'static str = Box::leak(s.flag().into_boxed_str());
            let mut arg = clap::Arg::new(s.name).long(long).help(format!(
                "{}{unit}; default {} (or -p {}:=…)",
                s.description,
                s.default_doc(),
                s.name
            ));
            arg = match s.kind {
                Kind::Bool => arg
                    .value_name("BOOL")
                    .num_args(0..=1)
                    .default_missing_value("true"),
                Kind::StringArray => arg.value_name("A,B,…"),
                Kind::Integer => arg.value_name("N"),
                Kind::Double => arg.value_name("X"),
                Kind::String => arg.value_name("TEXT"),
            };
            cmd.arg(arg)
        })
    }

    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_args(cmd)
    }
}

/// Options of `ground-control` besides its parameters' flags.
#[derive(Debug, clap::Args)]
pub struct GroundControlArgs {
    /// Every parameter as a flag.
    #[command(flatten)]
    pub params: ParamFlags<GroundControlTable>,
    /// Log only warnings and errors to stderr.
    #[arg(long)]
    pub quiet: bool,
    /// At shutdown, write what the run did (decisions, latencies) as JSON.
    #[arg(long, value_name = "FILE")]
    pub report_json: Option<PathBuf>,
}

/// Options of `fleet-sim` besides its parameters' flags.
#[derive(Debug, clap::Args)]
pub struct FleetSimArgs {
    /// Every parameter as a flag.
    #[command(flatten)]
    pub params: ParamFlags<FleetSimTable>,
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
fn ros_args(
    raw: &[String],
    table: &'static [ParamSpec],
    flags: &[(&'static str, String)],
    node: &str,
) -> Result<RosArgs> {
    let known = params::names(table);
    let r = parse_ros_args(raw).map_err(|e| anyhow!("--ros-args: {e}"))?;
    check_known(&r, &known).map_err(|e| anyhow!("--ros-args: {e}"))?;
    let r = r.for_node(node).map_err(|e| anyhow!("--ros-args: {e}"))?;
    let name = r.node_name.clone().unwrap_or_else(|| node.to_string());
    let fqn = match r.namespace.as_deref() {
        None | Some("/") => format!("/{name}"),
        Some(ns) => format!("{ns}/{name}"),
    };
    let (mut r, unused) = r.with_params_files(&fqn, &known)?;
    for i in &r.ignored {
        eprintln!("[WARN] [{name}]: --ros-args: `{i}` is not used by this node; ignored");
    }
    if !unused.is_empty() {
        eprintln!(
            "[WARN] [{name}]: --params-file: parameters {name} does not declare, ignored: {}",
            unused.join(", ")
        );
    }
    for (k, v) in &r.params {
        if let Some(s) = params::find(table, k) {
            s.check(v).map_err(|e| anyhow!("--ros-args: {e}"))?;
        }
    }
    // A flag wins over the same `-p` (it comes last).
    for (k, text) in flags {
        let s = params::find(table, k).ok_or_else(|| anyhow!("unknown parameter {k}"))?;
        let v = s.parse_flag(text).map_err(|e| anyhow!(e))?;
        r.params.push(((*k).to_string(), v));
    }
    Ok(r)
}

/// A parameter's value from `--ros-args`, through its typed handle.
fn get<T: Typed>(param: Param<T>, ros: &RosArgs) -> Result<Option<T>> {
    param.get(ros).map_err(|e| anyhow!("--ros-args: {e}"))
}

/// Runs ground_control until SIGINT/SIGTERM.
pub fn run_ground_control(a: GroundControlArgs, raw_ros: &[String]) -> Result<()> {
    let ros = ros_args(
        raw_ros,
        GroundControlOptions::PARAMETERS,
        &a.params.given,
        ground_control::NODE_NAME,
    )?;
    let flag = |name: &str| a.params.given.iter().any(|(k, _)| *k == name);
    if flag(gc::POLICY.name()) && flag(gc::SCHEDULE.name()) {
        bail!("ground-control takes --policy or --schedule, not both");
    }
    let policy: Option<String> = get(gc::POLICY, &ros)?;
    let schedule: Option<String> = get(gc::SCHEDULE, &ros)?;
    let schedule = schedule.filter(|s| !s.is_empty()).map(PathBuf::from);
    let pilot = match (policy.filter(|p| !p.is_empty()), schedule) {
        (Some(p), None) => Pilot::Policy(PathBuf::from(p)),
        (None, Some(s)) => Pilot::Schedule(s),
        // A schedule wins over a `policy` parameter (a launch file passes
        // both); the two flags together are refused above.
        (Some(_), Some(s)) if !flag(gc::POLICY.name()) => Pilot::Schedule(s),
        (Some(_), Some(_)) => bail!("ground-control takes --policy or --schedule, not both"),
        (None, None) => {
            bail!("ground-control needs --policy FILE or --schedule FILE (or -p policy:=FILE)")
        }
    };
    let mut o = GroundControlOptions::new(pilot);
    o.uavs = get(gc::UAVS, &ros)?;
    if let Some(v) = get(gc::EPOCH_PERIOD, &ros)? {
        o.epoch_period = v;
    }
    if let Some(v) = get(gc::USE_SIM_TIME, &ros)? {
        o.use_sim_time = v;
    }
    if let Some(v) = get(gc::BATTERY_CAPACITY, &ros)? {
        o.battery_capacity = v;
    }
    if let Some(v) = get(gc::DECISION_TIMEOUT, &ros)? {
        o.decision_timeout = v;
    }
    if let Some(v) = get(gc::STALE_AFTER, &ros)? {
        o.stale_after = v;
    }
    if let Some(v) = get(gc::FRAME_ID, &ros)? {
        o.frame_id = v;
    }
    if let Some(v) = get(gc::EPOCH_ORIGIN, &ros)? {
        o.epoch_origin = u32::try_from(v).ok();
    }
    if get(gc::GUARD, &ros)?.unwrap_or(false) {
        let d = crate::control::guard::GuardConfig::default();
        o.guard = Some(crate::control::guard::GuardConfig {
            margin: get(gc::GUARD_MARGIN, &ros)?.unwrap_or(d.margin),
            epochs: get(gc::GUARD_EPOCHS, &ros)?.unwrap_or(d.epochs),
        });
    }
    if let Some(v) = get(gc::AUTOSTART, &ros)? {
        o.autostart = v;
    }
    if let Some(v) = get(gc::FLEET, &ros)? {
        o.fleet = v;
    }
    o.identity = NodeIdentity::from_args(ground_control::NODE_NAME, &ros, a.quiet);
    middleware_log::install();
    let report = ground_control::run(o, None)?;
    if let Some(path) = a.report_json {
        std::fs::write(&path, serde_json::to_string(&report)?)
            .with_context(|| format!("{}: cannot write", path.display()))?;
    }
    Ok(())
}

/// Runs one fleet_sim episode and prints its record.
pub fn run_fleet_sim(a: FleetSimArgs, raw_ros: &[String]) -> Result<()> {
    let ros = ros_args(
        raw_ros,
        FleetSimOptions::PARAMETERS,
        &a.params.given,
        fleet_sim::NODE_NAME,
    )?;
    let scenario: Option<String> = get(fs::SCENARIO, &ros)?;
    let scenario = scenario
        .filter(|s| !s.is_empty())
        .ok_or_else(|| anyhow!("fleet-sim needs --scenario FILE (or -p scenario:=FILE)"))?;
    let mut o = FleetSimOptions::new(PathBuf::from(scenario));
    if let Some(v) = get(fs::DRAW, &ros)? {
        o.draw = u64::try_from(v).map_err(|_| anyhow!("--draw must be >= 0 (got {v})"))?;
    }
    if let Some(v) = get(fs::USE_SIM_TIME, &ros)? {
        o.use_sim_time = v;
    }
    o.lockstep = get(fs::LOCKSTEP, &ros)?.unwrap_or(o.use_sim_time);
    if let Some(v) = get(fs::COMMAND_TIMEOUT, &ros)? {
        o.command_timeout = v;
    }
    if let Some(v) = get(fs::DISCOVERY_SETTLE, &ros)? {
        o.discovery_settle = v;
    }
    let record: Option<String> = get(fs::RECORD, &ros)?;
    o.record = record.filter(|r| !r.is_empty()).map(PathBuf::from);
    if let Some(v) = get(fs::ON_CONTROLLER_LOST, &ros)? {
        o.on_controller_lost = OnLost::parse(&v)?;
    }
    if let Some(v) = get(fs::CONTROLLER, &ros)? {
        o.controller = v;
    }
    o.wait_for_control = a.wait_for_control;
    o.identity = NodeIdentity::from_args(fleet_sim::NODE_NAME, &ros, a.quiet);
    middleware_log::install();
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
