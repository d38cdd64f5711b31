//! The `ground_control` node: subscribes to every UAV's pose, battery and
//! altitude, decides each epoch with the trained actor (nalgebra inference)
//! and publishes one `/uavK/cmd` per UAV per epoch (ROS.md).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Result, anyhow};
use futures::StreamExt;
use futures::stream::{BoxStream, select_all};
use ros2_client::{Parameter, ParameterValue};
use serde::Serialize;

use crate::control::trained::PolicyController;
use crate::model::Params;
use crate::policy::Policy;

use super::args::ToParameter;
use super::decide::{Decider, DeciderConfig, Ingest, Reading};
use super::msg::{BatteryState, FleetStatus, Float64, MoveCommand, PoseStamped, Time};
use super::node::{RosNode, Validator, runtime, shutdown_signal};
use super::topics::{FLEET_STATUS, UavTopic, default_names, qos_reliable, resolve, uav_topic};

/// The node's name.
pub const NODE_NAME: &str = "ground_control";

/// ground_control's settings: its ROS parameters (ROS.md) and where it runs.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundControlOptions {
    /// `policy`: the policy sidecar.
    pub policy: PathBuf,
    /// `uavs`: the UAV names; `None` = `uav1..uavN` from the policy.
    pub uavs: Option<Vec<String>>,
    /// `epoch_period`, s (10).
    pub epoch_period: f64,
    /// `use_sim_time` (false).
    pub use_sim_time: bool,
    /// `battery_capacity` E_cap, unit·s (2000).
    pub battery_capacity: f64,
    /// `decision_timeout`, s of wall time (2).
    pub decision_timeout: f64,
    /// `stale_after`, epochs (3).
    pub stale_after: u32,
    /// Namespace ("/" = root).
    pub namespace: String,
    /// Node name.
    pub node_name: String,
    /// Log only warnings and errors to stderr.
    pub quiet: bool,
    /// DDS domain; `None` = `ROS_DOMAIN_ID` (default 0).
    pub domain: Option<u16>,
}

impl GroundControlOptions {
    /// The ROS.md defaults for `policy`.
    pub fn new(policy: PathBuf) -> Self {
        let p = Params::default();
        Self {
            policy,
            uavs: None,
            epoch_period: p.slot_s,
            use_sim_time: false,
            battery_capacity: p.e_cap,
            decision_timeout: 2.0,
            stale_after: 3,
            namespace: "/".into(),
            node_name: NODE_NAME.into(),
            quiet: false,
            domain: None,
        }
    }

    /// The ROS parameter names, in ROS.md's order.
    pub const PARAMETERS: [&'static str; 7] = [
        "policy",
        "uavs",
        "epoch_period",
        "use_sim_time",
        "battery_capacity",
        "decision_timeout",
        "stale_after",
    ];
}

/// What a ground_control run did, returned when it shuts down.
#[derive(Debug, Clone, Default, Serialize)]
pub struct GroundControlReport {
    /// Epochs decided.
    pub decisions: u64,
    /// Commands published.
    pub commands: u64,
    /// Epochs decided on the timeout (not every state there).
    pub timeouts: u64,
    /// Readings dropped as bad.
    pub dropped: u64,
    /// Wall µs from the last state that completed an epoch to its last
    /// command published, per epoch decided that way.
    pub latency_us: Vec<f64>,
    /// Why it stopped.
    pub stopped_by: String,
}

enum Input {
    Reading(usize, Result<(Option<Time>, Reading), String>),
    Status(Result<FleetStatus, String>),
}

fn validator() -> Validator {
    Box::new(|name: &str, v: &ParameterValue| {
        let positive = |v: &ParameterValue| match v {
            ParameterValue::Double(d) if d.is_finite() && *d > 0.0 => Ok(()),
            ParameterValue::Integer(i) if *i > 0 => Ok(()),
            _ => Err(format!("{name} must be a number > 0")),
        };
        match name {
            "epoch_period" | "battery_capacity" => positive(v),
            "decision_timeout" => match v {
                ParameterValue::Double(d) if d.is_finite() && *d >= 0.0 => Ok(()),
                ParameterValue::Integer(i) if *i >= 0 => Ok(()),
                _ => Err("decision_timeout must be a number ≥ 0".into()),
            },
            "stale_after" => match v {
                ParameterValue::Integer(i) if *i >= 1 => Ok(()),
                _ => Err("stale_after must be an integer ≥ 1".into()),
            },
            _ => Ok(()),
        }
    })
}

fn get_f64(node: &ros2_client::Node, name: &str) -> Option<f64> {
    match node.get_parameter(name)? {
        ParameterValue::Double(d) => Some(d),
        ParameterValue::Integer(i) => Some(i as f64),
        _ => None,
    }
}

/// Loads the policy and checks it against the fleet: the one-line reason
/// when it does not parse or does not fit (ROS.md: stop at start-up).
pub fn load_decider(opts: &GroundControlOptions) -> Result<Decider> {
    let policy = Policy::load(&opts.policy).map_err(|e| anyhow!(e))?;
    let n = policy.meta.scenario.uavs;
    let names = opts.uavs.clone().unwrap_or_else(|| default_names(n));
    let p = Params::default();
    let config = DeciderConfig {
        epoch_period: opts.epoch_period,
        battery_capacity: opts.battery_capacity,
        stale_after: opts.stale_after.max(1),
        ..DeciderConfig::defaults(names)
    };
    if policy.meta.action.d_max > p.d_max + 1e-12 {
        return Err(anyhow!(
            "{}: the policy moves up to {} units per epoch, more than d_max = {}",
            opts.policy.display(),
            policy.meta.action.d_max,
            p.d_max
        ));
    }
    Decider::new(config, PolicyController::new(policy)).map_err(|e| anyhow!(e))
}

/// Runs ground_control until SIGINT or SIGTERM (or `stop` resolves, for
/// in-process use); returns what it did.
pub fn run(
    opts: GroundControlOptions,
    stop: Option<tokio::sync::oneshot::Receiver<()>>,
) -> Result<GroundControlReport> {
    let mut decider = load_decider(&opts)?;
    let names = decider.config().uavs.clone();
    let params = vec![
        Parameter {
            name: "policy".into(),
            value: opts.policy.display().to_string().to_parameter(),
        },
        Parameter {
            name: "uavs".into(),
            value: names.to_parameter(),
        },
        Parameter {
            name: "epoch_period".into(),
            value: opts.epoch_period.to_parameter(),
        },
        Parameter {
            name: "use_sim_time".into(),
            value: opts.use_sim_time.to_parameter(),
        },
        Parameter {
            name: "battery_capacity".into(),
            value: opts.battery_capacity.to_parameter(),
        },
        Parameter {
            name: "decision_timeout".into(),
            value: opts.decision_timeout.to_parameter(),
        },
        Parameter {
            name: "stale_after".into(),
            value: opts.stale_after.to_parameter(),
        },
    ];
    let mut ros = RosNode::start(
        opts.domain,
        &opts.node_name,
        &opts.namespace,
        params,
        &["policy", "uavs"],
        validator(),
        opts.quiet,
    )?;
    let _ = ros
        .node
        .set_parameter("use_sim_time", ParameterValue::Boolean(opts.use_sim_time));
    let qos = qos_reliable();
    let ns = opts.namespace.clone();
    let mut poses = Vec::new();
    let mut batteries = Vec::new();
    let mut altitudes = Vec::new();
    let mut cmds = Vec::new();
    for name in &names {
        let t = |k| uav_topic(&ns, name, k).map_err(|e| anyhow!(e));
        poses.push(ros.subscription::<PoseStamped>(&t(UavTopic::Pose)?, &qos)?);
        batteries.push(ros.subscription::<BatteryState>(&t(UavTopic::Battery)?, &qos)?);
        altitudes.push(ros.subscription::<Float64>(&t(UavTopic::Altitude)?, &qos)?);
        cmds.push(ros.publisher::<MoveCommand>(&t(UavTopic::Cmd)?, &qos)?);
    }
    let status_sub = ros
        .subscription::<FleetStatus>(&resolve(&ns, FLEET_STATUS).map_err(|e| anyhow!(e))?, &qos)?;
    let policy_name = opts.policy.display().to_string();
    ros.info(&format!(
        "driving {} UAVs ({}) with {policy_name}; epoch {} s, sim time {}",
        names.len(),
        names.join(", "),
        opts.epoch_period,
        opts.use_sim_time
    ));

    let rt = runtime()?;
    let report = rt.block_on(async {
        let mut streams: Vec<BoxStream<'_, Input>> = Vec::new();
        for (k, s) in poses.iter().enumerate() {
            streams.push(
                s.async_stream()
                    .map(move |r| {
                        Input::Reading(
                            k,
                            r.map(|(m, _)| {
                                let p = m.pose.position;
                                (Some(m.header.stamp), Reading::Pose { x: p.x, y: p.y, z: p.z })
                            })
                            .map_err(|e| format!("{e:?}")),
                        )
                    })
                    .boxed(),
            );
        }
        for (k, s) in batteries.iter().enumerate() {
            streams.push(
                s.async_stream()
                    .map(move |r| {
                        Input::Reading(
                            k,
                            r.map(|(m, _)| {
                                (Some(m.header.stamp), Reading::Battery { percentage: m.percentage })
                            })
                            .map_err(|e| format!("{e:?}")),
                        )
                    })
                    .boxed(),
            );
        }
        for (k, s) in altitudes.iter().enumerate() {
            streams.push(
                s.async_stream()
                    .map(move |r| {
                        Input::Reading(
                            k,
                            r.map(|(m, _)| (None, Reading::Altitude { metres: m.data }))
                                .map_err(|e| format!("{e:?}")),
                        )
                    })
                    .boxed(),
            );
        }
        streams.push(
            status_sub
                .async_stream()
                .map(|r| Input::Status(r.map(|(m, _)| m).map_err(|e| format!("{e:?}"))))
                .boxed(),
        );
        let mut inputs = select_all(streams);
        let mut report = GroundControlReport::default();
        let mut pending: BTreeMap<u32, Instant> = BTreeMap::new();
        let mut checked_fleet = false;
        let mut tick = tokio::time::interval(Duration::from_millis(20));
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        let signal = shutdown_signal();
        tokio::pin!(signal);
        let stop = async move {
            match stop {
                Some(rx) => {
                    let _ = rx.await;
                }
                None => futures::future::pending::<()>().await,
            }
        };
        tokio::pin!(stop);
        let publish = |d: super::decide::Decision,
                       report: &mut GroundControlReport,
                       ros: &RosNode| {
            for (k, c) in d.commands.into_iter().enumerate() {
                match cmds[k].publish(c) {
                    Ok(()) => report.commands += 1,
                    Err(e) => ros.warn(&format!("cannot publish {}/cmd: {e:?}", names[k])),
                }
            }
            report.decisions += 1;
            for &k in &d.stale {
                ros.warn(&format!(
                    "{} is stale at epoch {} (no good state for {} epochs): hover",
                    names[k],
                    d.epoch,
                    decider_stale_after(&ros.node)
                ));
            }
            for &k in &d.shortened {
                ros.info(&format!(
                    "{}'s command for epoch {} shortened at the area's edge",
                    names[k], d.epoch
                ));
            }
        };
        loop {
            tokio::select! {
                input = inputs.next() => {
                    let Some(input) = input else { break };
                    match input {
                        Input::Status(Err(e)) | Input::Reading(_, Err(e)) => {
                            report.dropped += 1;
                            ros.warn(&format!("unreadable message dropped: {e}"));
                        }
                        Input::Status(Ok(st)) => {
                            if !checked_fleet {
                                checked_fleet = true;
                                if st.uav_names != names {
                                    let msg = format!(
                                        "{policy_name}: the fleet reports UAVs [{}] but the policy drives [{}]",
                                        st.uav_names.join(", "),
                                        names.join(", ")
                                    );
                                    ros.error(&msg);
                                    report.stopped_by = msg.clone();
                                    return Err(anyhow!(msg));
                                }
                            }
                        }
                        Input::Reading(k, Ok((stamp, reading))) => {
                            if let Some(e) = stamp.and_then(|s| decider.epoch_of(s))
                                && decider.is_time_jump_back(e)
                            {
                                ros.warn(&format!(
                                    "time went back from epoch {} to {e}: a new run, starting over",
                                    decider.decided().unwrap_or(0)
                                ));
                                decider.restart();
                                pending.clear();
                                checked_fleet = false;
                            }
                            match decider.ingest(k, stamp, reading) {
                                Err(w) => {
                                    report.dropped += 1;
                                    ros.warn(&w);
                                }
                                Ok(Ingest::Old) => {}
                                Ok(Ingest::Stored(e)) => {
                                    if decider.decided().is_none_or(|d| e > d) {
                                        pending.entry(e).or_insert_with(Instant::now);
                                        if decider.ready(e) {
                                            let t0 = Instant::now();
                                            if let Some(d) = decider.decide(e) {
                                                publish(d, &mut report, &ros);
                                                report.latency_us.push(t0.elapsed().as_secs_f64() * 1e6);
                                            }
                                            pending.retain(|&p, _| p > e);
                                        }
                                    }
                                }
                            }
                        }
                    }
                }
                _ = tick.tick() => {
                    // Parameters set through the services take effect here.
                    if let Some(t) = get_f64(&ros.node, "epoch_period")
                        && t != decider.config().epoch_period
                        && decider.set_epoch_period(t).is_ok()
                    {
                        ros.info(&format!("epoch_period = {t} s"));
                    }
                    if let Some(e) = get_f64(&ros.node, "battery_capacity")
                        && e != decider.config().battery_capacity
                    {
                        let _ = decider.set_battery_capacity(e);
                    }
                    decider.set_stale_after(decider_stale_after(&ros.node));
                    let timeout = Duration::from_secs_f64(
                        get_f64(&ros.node, "decision_timeout").unwrap_or(opts.decision_timeout).max(0.0),
                    );
                    let due: Vec<u32> = pending
                        .iter()
                        .filter(|(_, t)| t.elapsed() >= timeout)
                        .map(|(&e, _)| e)
                        .collect();
                    if let Some(&e) = due.last() {
                        if let Some(d) = decider.decide(e) {
                            report.timeouts += 1;
                            ros.warn(&format!(
                                "epoch {e} decided on the timeout, without every UAV's state"
                            ));
                            publish(d, &mut report, &ros);
                        }
                        pending.retain(|&p, _| p > e);
                    }
                }
                s = &mut signal => {
                    report.stopped_by = match s {
                        Ok(name) => name.to_string(),
                        Err(e) => format!("{e:#}"),
                    };
                    break;
                }
                _ = &mut stop => {
                    report.stopped_by = "stop".into();
                    break;
                }
            }
        }
        Ok(report)
    });
    let report = match report {
        Ok(r) => r,
        Err(e) => {
            drop((poses, batteries, altitudes, cmds, status_sub));
            ros.shutdown();
            return Err(e);
        }
    };
    ros.info(&format!(
        "stopped ({}): {} epochs decided, {} commands, {} on timeout, {} readings dropped",
        report.stopped_by, report.decisions, report.commands, report.timeouts, report.dropped
    ));
    drop((poses, batteries, altitudes, cmds, status_sub));
    ros.shutdown();
    Ok(report)
}

fn decider_stale_after(node: &ros2_client::Node) -> u32 {
    match node.get_parameter("stale_after") {
        Some(ParameterValue::Integer(i)) if i >= 1 => i.min(i64::from(u32::MAX)) as u32,
        _ => 3,
    }
}
