//! The `fleet_sim` node: the fleet and users of a scenario stepped by the
//! model; publishes `/clock`, every UAV's pose, battery and altitude and
//! `/fleet/status`, applies `/uavK/cmd`, in lockstep or real time, and can
//! record everything as a rosbag2 MCAP (docs/ros.md).

/// The epoch logic, no DDS.
mod alone;
mod commands;
mod diagnostics;
mod endpoints;
mod episode;
pub mod fleet;
pub mod markers;
mod options;
mod sim;

use std::collections::HashSet;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use futures::StreamExt;
use futures::stream::{BoxStream, SelectAll, select_all};
use ros2_client::{Parameter, ParameterValue};

use crate::scenario::Scenario;

use crate::ros::bag::BagWriter;
use crate::ros::error::{ReadError, RosError};
use crate::ros::fleet_sim::fleet::{CommandOutcome, Fleet, RunSummary};
use crate::ros::msg::{
    BatteryState, Clock, DiagnosticArray, FleetConstants, FleetStatus, Float64, Header,
    MarkerArray, MoveCommand, PoseArray, PoseStamped, Time,
};
use crate::ros::rcl::graph::{self, WriterGid, hex, participant_of};
use crate::ros::rcl::identity::NodeIdentity;
use crate::ros::rcl::node::RosNode;
use crate::ros::rcl::params::handles::fs;
use crate::ros::rcl::params::{self, ParamSpec};
use crate::ros::rcl::signals::{ShutdownSignals, runtime};
use crate::ros::rcl::topics::{
    CLOCK, DIAGNOSTICS, FLEET_CONSTANTS, FLEET_MARKERS, FLEET_STATUS, Naming, USERS, UavTopics,
    qos_clock, qos_latched, qos_reliable,
};
use crate::ros::rcl::values::ToParameter;

use alone::alone;
use endpoints::Endpoints;
use episode::episode;
use options::declared;
pub use options::{FleetSimOptions, OnLost};
use sim::{Command, Next, Outcome, Sim};

/// The node's name.
pub const NODE_NAME: &str = "fleet_sim";

/// Wall-clock stamps (use_sim_time false) start at the next whole epoch;
/// refused when the run's last epoch would not fit `MoveCommand.epoch`
/// (uint32): wall time in epochs of under about 0.42 s.
fn wall_offset(use_sim_time: bool, period: f64, horizon: u32) -> Result<u32, RosError> {
    if use_sim_time {
        return Ok(0);
    }
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0);
    wall_epoch_offset(now, period, horizon)
}

/// The first wall-clock epoch at `now` (s since 1970) with `period`-s
/// epochs, refused when the run's `horizon` epochs would pass uint32.
pub fn wall_epoch_offset(now: f64, period: f64, horizon: u32) -> Result<u32, RosError> {
    let first = (now / period).ceil();
    if first + f64::from(horizon) > f64::from(u32::MAX) {
        return Err(RosError::Setup(format!(
            "on wall time with {period} s epochs the epoch number ({first:.0}) does not fit MoveCommand.epoch (uint32): use epochs of at least {:.2} s, or simulated time",
            (now / f64::from(u32::MAX - horizon)).max(0.01) + 0.005
        )));
    }
    Ok(first as u32)
}

/// Runs one episode of the scenario over DDS; returns its record (and
/// writes the recording, when asked). Stops early on SIGINT or SIGTERM,
/// keeping what was recorded.
pub fn run(opts: FleetSimOptions) -> Result<RunSummary, RosError> {
    // Listening for SIGINT/SIGTERM first (as ground_control does).
    let rt = runtime()?;
    let mut signals = ShutdownSignals::install(&rt)?;
    let scenario = Scenario::load(&opts.scenario)?;
    let scenario = if opts.draw == 0 {
        scenario
    } else {
        scenario.drawn(opts.draw)?
    };
    let fleet = Fleet::new(scenario.config.clone());
    let names = fleet.names().to_vec();
    let period = fleet.env().params().slot_s;
    let offset_epochs = wall_offset(opts.use_sim_time, period, fleet.env().params().horizon)?;
    let bag = match &opts.record {
        Some(dir) => Some(BagWriter::create(dir)?),
        None => None,
    };
    let mut ros = opts.identity.start(declared(&opts), params::FLEET_SIM)?;
    let started = Instant::now();
    let controller_node = graph::resolve_node(&ros.namespace, &opts.controller)
        .map_err(|e| RosError::Setup(format!("controller: {e}")))?;
    // The status writer says when this fleet started: of two fleets on a
    // domain, the newer one stops (`alone`).
    let started_ns = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    ros.announce_beside_type_hash::<FleetStatus>(&graph::with_started(Vec::new(), started_ns));
    let naming = opts.identity.naming();
    let io = Endpoints::open(&mut ros, &naming, &names, opts.use_sim_time)?;
    let constants = FleetConstants::of(
        fleet.env().params(),
        Header::map(Time::from_secs(f64::from(offset_epochs) * period)),
    );
    if let Err(e) = io.constants.publish(constants) {
        ros.warn(&format!("cannot publish the fleet's constants: {e:?}"));
    }
    ros.info(&describe(
        &scenario,
        &opts,
        names.len(),
        fleet.env().users().len(),
    ));
    let mut sim = Sim {
        ros: &ros,
        io: &io,
        fleet,
        bag,
        opts: &opts,
        offset_epochs,
        period,
        controller_node,
        controller_writers: HashSet::new(),
        controller: None,
        strangers: 0,
        ignored: HashSet::new(),
        silent: 0,
        holding: false,
        ended: false,
        others: Vec::new(),
        started,
        started_ns,
        diagnosed: None,
    };
    let outcome = rt.block_on(episode(&mut sim, &mut signals));
    let outcome = finish(&mut sim, outcome);
    drop(io);
    ros.shutdown();
    outcome
}

/// The start's info line: the scenario (and draw), the fleet, the mode.
fn describe(scenario: &Scenario, opts: &FleetSimOptions, uavs: usize, users: usize) -> String {
    format!(
        "scenario {}{} ({uavs} UAVs, {users} users), {}, {}",
        scenario.name(),
        if opts.draw == 0 {
            String::new()
        } else {
            format!(", draw {}", opts.draw)
        },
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
    )
}

/// How long the end of a run waits at most for the readers to acknowledge
/// its last samples (`Endpoints::flush`).
const FLUSH: Duration = Duration::from_secs(2);

/// Ends the run whatever ended it: the last word on `/diagnostics` (the
/// run has ended, so a controller need not wait for DDS to see this fleet
/// leave before the next one binds), the recording finished, the summary
/// line; the run's record, or the error that ended it.
fn finish(sim: &mut Sim<'_>, outcome: Outcome) -> Result<RunSummary, RosError> {
    sim.ended = true;
    sim.diagnose_now();
    let ros = sim.ros;
    let finished = match sim.bag.take() {
        Some(b) => {
            let n = b.message_count();
            b.finish().map(|dir| {
                ros.info(&format!("recorded {n} messages to {}", dir.display()));
            })
        }
        None => Ok(()),
    };
    let late = sim.io.flush(FLUSH);
    if !late.is_empty() {
        ros.warn(&format!(
            "the last samples on {} were not acknowledged by every reader within {} s",
            late.join(", "),
            FLUSH.as_secs_f64()
        ));
    }
    let (epoch, summary) = (sim.fleet.epoch(), sim.fleet.summary().clone());
    let outcome = outcome.and_then(|why| finished.map(|()| why).map_err(RosError::from));
    match &outcome {
        Ok(why) => ros.summary(&format!(
            "stopped ({why}) at epoch {epoch}: SC {:.0}",
            summary.score
        )),
        Err(e) => ros.error(&e.to_string()),
    }
    outcome.map(|_| summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_epochs_must_fit_the_command_s_epoch_field() {
        let now = 1.8e9; // 2027
        assert_eq!(wall_epoch_offset(now, 10.0, 100).unwrap(), 180_000_000);
        assert!(wall_epoch_offset(now, 0.5, 100).is_ok());
        let e = wall_epoch_offset(now, 0.25, 100).unwrap_err().to_string();
        assert!(e.contains("uint32") && e.contains("at least 0.42 s"), "{e}");
    }
}
