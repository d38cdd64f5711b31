//! The `ground_control` node: subscribes to every UAV's pose, battery and
//! altitude, decides each epoch with the trained actor (nalgebra inference)
//! and publishes one `/uavK/cmd` per UAV per epoch (docs/ros.md).

/// The epoch logic, no DDS.
mod binding;
mod constants;
mod control;
pub mod decide;
mod diagnostics;
mod endpoints;
pub mod lifecycle;
mod options;
mod pilot;
mod stamps;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use futures::StreamExt;
use futures::stream::{BoxStream, SelectAll, select_all};
use ros2_client::{Parameter, ParameterValue};
use serde::Serialize;

use crate::control::guard::GuardConfig;
use crate::control::trained::PolicyController;
use crate::model::Params;
use crate::policy::{Policy, Schedule};
use crate::scenario::Scenario;

use crate::ros::error::{ReadError, RosError};
use crate::ros::ground_control::decide::{
    Back, Decider, DeciderConfig, Decision, Ingest, Reading, epoch_of,
};
use crate::ros::msg::{
    BatteryState, DiagnosticArray, FRAME_ID, FleetConstants, FleetStatus, Float64, MoveCommand,
    PoseArray, PoseStamped, Time,
};
use crate::ros::rcl::graph;
use crate::ros::rcl::identity::NodeIdentity;
use crate::ros::rcl::node::RosNode;
use crate::ros::rcl::params::handles::gc;
use crate::ros::rcl::params::{self, ParamSpec};
use crate::ros::rcl::signals::{ShutdownSignals, runtime};
use crate::ros::rcl::topics::{
    DIAGNOSTICS, FLEET_CONSTANTS, FLEET_STATUS, Naming, USERS, UavTopics, default_names,
    qos_latched, qos_reliable, qos_states,
};
use crate::ros::rcl::values::ToParameter;

use control::Control;
use endpoints::{Endpoints, Input};
pub use options::{GroundControlOptions, GroundControlReport, Pilot};
pub use pilot::load_decider;
use pilot::{declared, pilot_name};
use stamps::{Ahead, FOREIGN_HELD};

/// The node's name.
pub const NODE_NAME: &str = "ground_control";

/// Resolves when `stop` does, or never without one.
async fn stopped(stop: Option<tokio::sync::oneshot::Receiver<()>>) {
    match stop {
        Some(rx) => {
            let _ = rx.await;
        }
        None => futures::future::pending::<()>().await,
    }
}

/// The event loop: each input, and a tick every 20 ms, until the inputs
/// end, a signal, `stop`, or a lifecycle `shutdown`; an error stops it.
async fn serve(
    control: &mut Control<'_>,
    mut inputs: SelectAll<BoxStream<'_, Input>>,
    signals: &mut ShutdownSignals,
    stop: Option<tokio::sync::oneshot::Receiver<()>>,
) -> Result<(), RosError> {
    let mut tick = tokio::time::interval(Duration::from_millis(20));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let stop = stopped(stop);
    tokio::pin!(stop);
    loop {
        tokio::select! {
            input = inputs.next() => match input {
                Some(input) => {
                    control.on_input(input)?;
                    if control.life == lifecycle::Primary::Finalized {
                        // Let the shutdown's answer and events go out.
                        tokio::time::sleep(Duration::from_millis(300)).await;
                        break;
                    }
                }
                None => break,
            },
            _ = tick.tick() => control.on_tick()?,
            s = signals.recv() => {
                control.report.stopped_by = s.to_string();
                break;
            }
            _ = &mut stop => {
                control.report.stopped_by = "stop".into();
                break;
            }
        }
    }
    Ok(())
}

/// Runs ground_control until SIGINT or SIGTERM (or `stop` resolves, for
/// in-process use); returns what it did.
pub fn run(
    opts: GroundControlOptions,
    stop: Option<tokio::sync::oneshot::Receiver<()>>,
) -> Result<GroundControlReport, RosError> {
    // Listening for SIGINT/SIGTERM first: a signal while the node starts is
    // kept for the event loop (where SIGINT came in ignored, as it does for
    // a shell's background jobs, it would otherwise be lost).
    let rt = runtime()?;
    let mut signals = ShutdownSignals::install(&rt)?;
    let decider = load_decider(&opts)?;
    let names = decider.config().uavs.clone();
    let mut ros = opts
        .identity
        .start(declared(&opts, &names), params::GROUND_CONTROL)?;
    let _ = ros
        .node
        .set_parameter("use_sim_time", ParameterValue::Boolean(opts.use_sim_time));
    let fleet_node = graph::resolve_node(&ros.namespace, &opts.fleet)
        .map_err(|e| RosError::Setup(format!("fleet: {e}")))?;
    let naming = opts.identity.naming();
    let endpoints = Endpoints::open(&mut ros, &naming, &names)?;
    let policy_name = pilot_name(&opts);
    ros.info(&format!(
        "driving {} UAVs ({}) with {policy_name}; epoch {} s, sim time {}",
        names.len(),
        names.join(", "),
        opts.epoch_period,
        opts.use_sim_time
    ));
    if !opts.autostart {
        ros.info(
            "autostart false: unconfigured; waiting for ~/change_state (configure, then activate)",
        );
    }
    let uav_names = names.clone();
    let mut control = Control::new(
        &ros,
        &opts,
        &endpoints,
        names,
        policy_name,
        decider,
        fleet_node,
    );
    let outcome = rt.block_on(async {
        let inputs = endpoints.inputs(&uav_names, &opts.frame_id);
        serve(&mut control, inputs, &mut signals, stop).await
    });
    let report = std::mem::take(&mut control.report);
    drop(endpoints);
    if outcome.is_ok() {
        ros.summary(&format!(
            "stopped ({}): {} epochs decided, {} commands, {} on timeout, {} readings dropped",
            report.stopped_by, report.decisions, report.commands, report.timeouts, report.dropped
        ));
    }
    ros.shutdown();
    outcome.map(|()| report)
}
