//! The `fleet_sim` node: the fleet and users of a scenario stepped by the
//! model; publishes `/clock`, every UAV's pose, battery and altitude and
//! `/fleet/status`, applies `/uavK/cmd`, in lockstep or real time, and can
//! record everything as a rosbag2 MCAP (ROS.md).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Result, anyhow};
use futures::StreamExt;
use futures::stream::{BoxStream, select_all};
use ros2_client::{Parameter, ParameterValue};

use crate::scenario::Scenario;

use super::args::ToParameter;
use super::bag::BagWriter;
use super::fleet::{CommandOutcome, Fleet, RunSummary};
use super::msg::{BatteryState, Clock, FleetStatus, Float64, MoveCommand, PoseStamped};
use super::node::{RosNode, Validator, runtime, shutdown_signal};
use super::topics::{CLOCK, FLEET_STATUS, UavTopic, qos_clock, qos_reliable, resolve, uav_topic};

/// The node's name.
pub const NODE_NAME: &str = "fleet_sim";

/// fleet_sim's settings: its ROS parameters (ROS.md) and where it runs.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetSimOptions {
    /// `scenario`: the scenario file.
    pub scenario: PathBuf,
    /// `use_sim_time`: publish `/clock` and stamp with simulated time (true).
    pub use_sim_time: bool,
    /// `lockstep`: step as soon as every command is in (default: as
    /// `use_sim_time`); else every epoch period of wall time.
    pub lockstep: bool,
    /// `command_timeout`: lockstep's longest wait for the commands, s (5).
    pub command_timeout: f64,
    /// `record`: rosbag2 MCAP folder to write; `None` = no recording.
    pub record: Option<PathBuf>,
    /// How long to wait for ground_control to appear before epoch 0, s
    /// (either mode; then it starts anyway, with a warning).
    pub wait_for_control: f64,
    /// Namespace ("/" = root).
    pub namespace: String,
    /// Node name.
    pub node_name: String,
    /// Log only warnings and errors to stderr.
    pub quiet: bool,
    /// DDS domain; `None` = `ROS_DOMAIN_ID` (default 0).
    pub domain: Option<u16>,
}

impl FleetSimOptions {
    /// The ROS.md defaults for `scenario`.
    pub fn new(scenario: PathBuf) -> Self {
        Self {
            scenario,
            use_sim_time: true,
            lockstep: true,
            command_timeout: 5.0,
            record: None,
            wait_for_control: 30.0,
            namespace: "/".into(),
            node_name: NODE_NAME.into(),
            quiet: false,
            domain: None,
        }
    }

    /// The ROS parameter names, in ROS.md's order.
    pub const PARAMETERS: [&'static str; 5] = [
        "scenario",
        "use_sim_time",
        "lockstep",
        "command_timeout",
        "record",
    ];
}

fn validator() -> Validator {
    Box::new(|name: &str, v: &ParameterValue| match name {
        "command_timeout" => match v {
            ParameterValue::Double(d) if d.is_finite() && *d >= 0.0 => Ok(()),
            ParameterValue::Integer(i) if *i >= 0 => Ok(()),
            _ => Err("command_timeout must be a number ≥ 0".into()),
        },
        _ => Ok(()),
    })
}

/// Runs one episode of the scenario over DDS; returns its record (and
/// writes the recording, when asked). Stops early on SIGINT or SIGTERM,
/// keeping what was recorded.
pub fn run(opts: FleetSimOptions) -> Result<RunSummary> {
    let scenario = Scenario::load(&opts.scenario)?;
    let mut fleet = Fleet::new(scenario.config.clone());
    let names = fleet.names().to_vec();
    let period = fleet.env().params().slot_s;
    let mut bag = match &opts.record {
        Some(dir) => Some(BagWriter::create(dir)?),
        None => None,
    };
    let params = vec![
        Parameter {
            name: "scenario".into(),
            value: opts.scenario.display().to_string().to_parameter(),
        },
        Parameter {
            name: "use_sim_time".into(),
            value: opts.use_sim_time.to_parameter(),
        },
        Parameter {
            name: "lockstep".into(),
            value: opts.lockstep.to_parameter(),
        },
        Parameter {
            name: "command_timeout".into(),
            value: opts.command_timeout.to_parameter(),
        },
        Parameter {
            name: "record".into(),
            value: opts
                .record
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default()
                .to_parameter(),
        },
    ];
    let mut ros = RosNode::start(
        opts.domain,
        &opts.node_name,
        &opts.namespace,
        params,
        &["scenario", "record", "lockstep"],
        validator(),
        opts.quiet,
    )?;
    let ns = opts.namespace.clone();
    let qos = qos_reliable();
    let err = |e: String| anyhow!(e);
    let mut poses = Vec::new();
    let mut batteries = Vec::new();
    let mut altitudes = Vec::new();
    let mut cmds = Vec::new();
    let mut topic_names = Vec::new();
    for name in &names {
        let t = |k| uav_topic(&ns, name, k).map_err(err);
        poses.push(ros.publisher::<PoseStamped>(&t(UavTopic::Pose)?, &qos)?);
        batteries.push(ros.publisher::<BatteryState>(&t(UavTopic::Battery)?, &qos)?);
        altitudes.push(ros.publisher::<Float64>(&t(UavTopic::Altitude)?, &qos)?);
        cmds.push(ros.subscription::<MoveCommand>(&t(UavTopic::Cmd)?, &qos)?);
        topic_names.push([
            t(UavTopic::Pose)?.to_string(),
            t(UavTopic::Battery)?.to_string(),
            t(UavTopic::Altitude)?.to_string(),
            t(UavTopic::Cmd)?.to_string(),
        ]);
    }
    let status_name = resolve(&ns, FLEET_STATUS).map_err(err)?;
    let status_pub = ros.publisher::<FleetStatus>(&status_name, &qos)?;
    let clock_name = resolve(&ns, CLOCK).map_err(err)?;
    let clock_pub = if opts.use_sim_time {
        Some(ros.publisher::<Clock>(&clock_name, &qos_clock())?)
    } else {
        None
    };
    let (status_name, clock_name) = (status_name.to_string(), clock_name.to_string());
    ros.info(&format!(
        "scenario {} ({} UAVs, {} users), {}, {}",
        scenario.name(),
        names.len(),
        fleet.env().users().len(),
        if opts.lockstep {
            "lockstep"
        } else {
            "real time"
        },
        if opts.use_sim_time {
            "simulated time"
        } else {
            "wall time"
        }
    ));

    // Wall-clock stamps (use_sim_time false) start at the next whole epoch.
    let offset_epochs: u32 = if opts.use_sim_time {
        0
    } else {
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs_f64())
            .unwrap_or(0.0);
        (now / period).ceil() as u32
    };
    let rt = runtime()?;
    let outcome: Result<String> = rt.block_on(async {
        let signal = shutdown_signal();
        tokio::pin!(signal);
        // Wait for ground_control before epoch 0: every cmd topic has a
        // writer and every state topic a reader (at most wait_for_control).
        {
            let t0 = Instant::now();
            loop {
                let ready = cmds.iter().all(|s| s.get_publisher_count(&ros.node) > 0)
                    && poses.iter().all(|p| p.get_subscription_count(&ros.node) > 0)
                    && altitudes.iter().all(|p| p.get_subscription_count(&ros.node) > 0)
                    && batteries.iter().all(|p| p.get_subscription_count(&ros.node) > 0);
                if ready {
                    // Let the other side finish matching our writers too.
                    tokio::time::sleep(Duration::from_millis(300)).await;
                    break;
                }
                if t0.elapsed().as_secs_f64() > opts.wait_for_control {
                    ros.warn(&format!(
                        "no controller on every UAV topic after {} s; starting anyway",
                        opts.wait_for_control
                    ));
                    break;
                }
                tokio::select! {
                    _ = tokio::time::sleep(Duration::from_millis(20)) => {}
                    s = &mut signal => return Ok(s.map(str::to_string).unwrap_or_else(|e| format!("{e:#}"))),
                }
            }
        }
        let mut streams: Vec<BoxStream<'_, (usize, Result<MoveCommand, String>)>> = cmds
            .iter()
            .enumerate()
            .map(|(k, s)| {
                s.async_stream()
                    .map(move |r| (k, r.map(|(m, _)| m).map_err(|e| format!("{e:?}"))))
                    .boxed()
            })
            .collect();
        let mut inputs = select_all(streams.drain(..));
        let start = Instant::now();
        loop {
            let t = fleet.epoch();
            let ros_epoch = t + offset_epochs;
            let stamp_ns = u64::from(ros_epoch) * (period * 1e9) as u64;
            let mut m = fleet.messages();
            let stamp = super::msg::Time::from_nanos(stamp_ns as i64);
            for h in m
                .poses
                .iter_mut()
                .map(|p| &mut p.header)
                .chain(m.batteries.iter_mut().map(|b| &mut b.header))
                .chain(std::iter::once(&mut m.status.header))
            {
                h.stamp = stamp;
            }
            m.clock.clock = stamp;
            m.status.epoch = ros_epoch;
            if let Some(c) = &clock_pub {
                let _ = c.publish(m.clock);
                if let Some(b) = bag.as_mut() {
                    b.write_qos(&clock_name, &m.clock, stamp_ns, true)?;
                }
            }
            for k in 0..names.len() {
                let warn = |what: &str, e: String| ros.warn(&format!("cannot publish {}/{what}: {e}", names[k]));
                poses[k].publish(m.poses[k].clone()).unwrap_or_else(|e| warn("pose", format!("{e:?}")));
                batteries[k].publish(m.batteries[k].clone()).unwrap_or_else(|e| warn("battery", format!("{e:?}")));
                altitudes[k].publish(m.altitudes[k]).unwrap_or_else(|e| warn("altitude", format!("{e:?}")));
                if let Some(b) = bag.as_mut() {
                    b.write(&topic_names[k][0], &m.poses[k], stamp_ns)?;
                    b.write(&topic_names[k][1], &m.batteries[k], stamp_ns)?;
                    b.write(&topic_names[k][2], &m.altitudes[k], stamp_ns)?;
                }
            }
            status_pub
                .publish(m.status.clone())
                .unwrap_or_else(|e| ros.warn(&format!("cannot publish {status_name}: {e:?}")));
            if let Some(b) = bag.as_mut() {
                b.write(&status_name, &m.status, stamp_ns)?;
            }
            if fleet.is_done() {
                return Ok("end of episode".to_string());
            }
            // Gather the commands for epoch t.
            let wait = if opts.lockstep {
                let ct = match ros.node.get_parameter("command_timeout") {
                    Some(ParameterValue::Double(d)) if d >= 0.0 => d,
                    Some(ParameterValue::Integer(i)) if i >= 0 => i as f64,
                    _ => opts.command_timeout,
                };
                Duration::from_secs_f64(ct)
            } else {
                let next = Duration::from_secs_f64(f64::from(t + 1) * period);
                next.saturating_sub(start.elapsed())
            };
            let deadline = tokio::time::Instant::now() + wait;
            loop {
                if opts.lockstep && fleet.all_commanded() {
                    break;
                }
                tokio::select! {
                    got = inputs.next() => {
                        let Some((k, r)) = got else { break };
                        match r {
                            Err(e) => ros.warn(&format!("unreadable {}/cmd dropped: {e}", names[k])),
                            Ok(mut cmd) => {
                                let received = cmd.clone();
                                cmd.epoch = cmd.epoch.wrapping_sub(offset_epochs);
                                match fleet.command(k, &cmd) {
                                    CommandOutcome::Accepted => {
                                        if let Some(b) = bag.as_mut() {
                                            b.write(&topic_names[k][3], &received, stamp_ns)?;
                                        }
                                    }
                                    CommandOutcome::Duplicate => ros.warn(&format!(
                                        "second {}/cmd for epoch {ros_epoch} ignored", names[k]
                                    )),
                                    CommandOutcome::OtherEpoch(e) => ros.warn(&format!(
                                        "{}/cmd for epoch {} ignored (now {ros_epoch})",
                                        names[k], e.wrapping_add(offset_epochs)
                                    )),
                                    CommandOutcome::Invalid(w) => ros.warn(&w),
                                }
                            }
                        }
                    }
                    _ = tokio::time::sleep_until(deadline) => {
                        if opts.lockstep {
                            if cmds.iter().all(|s| s.get_publisher_count(&ros.node) == 0) {
                                return Err(anyhow!(
                                    "epoch {ros_epoch}: no controller publishes on any /uavK/cmd any more; stopping"
                                ));
                            }
                            ros.warn(&format!(
                                "epoch {ros_epoch}: no command from every UAV within the command timeout; the rest hover"
                            ));
                        }
                        break;
                    }
                    s = &mut signal => return Ok(s.map(str::to_string).unwrap_or_else(|e| format!("{e:#}"))),
                }
            }
            for c in fleet.step() {
                ros.info(&format!("epoch {}: {} is now {}", c.epoch + offset_epochs, c.uav, c.status));
            }
        }
    });
    // The recording is finished whatever ended the run.
    if let Some(b) = bag.take() {
        let n = b.message_count();
        let dir = b.finish()?;
        ros.info(&format!("recorded {n} messages to {}", dir.display()));
    }
    let why = match outcome {
        Ok(why) => why,
        Err(e) => {
            ros.error(&format!("{e:#}"));
            drop((poses, batteries, altitudes, cmds, status_pub, clock_pub));
            ros.shutdown();
            return Err(e);
        }
    };
    let summary = fleet.summary().clone();
    ros.info(&format!(
        "stopped ({why}) at epoch {}: SC {:.0}",
        fleet.epoch(),
        summary.score
    ));
    drop((poses, batteries, altitudes, cmds, status_pub, clock_pub));
    ros.shutdown();
    Ok(summary)
}
