//! The `ground_control` node: subscribes to every UAV's pose, battery and
//! altitude, decides each epoch with the trained actor (nalgebra inference)
//! and publishes one `/uavK/cmd` per UAV per epoch (docs/ros.md).

/// The epoch logic, no DDS.
mod binding;
pub mod decide;
mod diagnostics;
mod endpoints;
pub mod lifecycle;
mod pilot;
mod stamps;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use futures::StreamExt;
use futures::stream::{BoxStream, select_all};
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
use crate::ros::rcl::args::ToParameter;
use crate::ros::rcl::graph;
use crate::ros::rcl::identity::NodeIdentity;
use crate::ros::rcl::node::{RosNode, ShutdownSignals, runtime};
use crate::ros::rcl::params::handles::gc;
use crate::ros::rcl::params::{self, ParamSpec};
use crate::ros::rcl::topics::{
    DIAGNOSTICS, FLEET_CONSTANTS, FLEET_STATUS, Naming, USERS, UavTopics, default_names,
    qos_latched, qos_reliable, qos_states,
};

use endpoints::{Endpoints, Input};
pub use pilot::load_decider;
use pilot::{declared, pilot_name};
use stamps::{Ahead, FOREIGN_HELD};

/// The node's name.
pub const NODE_NAME: &str = "ground_control";

/// What drives the fleet: one policy, or a schedule of one policy per
/// lineup change.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Pilot {
    /// `policy`: a policy sidecar.
    Policy(PathBuf),
    /// `schedule`: a policy schedule.
    Schedule(PathBuf),
}

impl Pilot {
    /// The file it is read from.
    pub fn path(&self) -> &Path {
        match self {
            Pilot::Policy(p) | Pilot::Schedule(p) => p,
        }
    }
}

/// ground_control's settings: its ROS parameters (docs/ros.md) and where it runs.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundControlOptions {
    /// What drives the fleet: `policy` or `schedule`.
    pub pilot: Pilot,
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
    /// `frame_id`: the frame poses must be in (`map`).
    pub frame_id: String,
    /// `epoch_origin`: the epoch counted as the policy's t = 0; `None`: the
    /// first epoch heard in each run.
    pub epoch_origin: Option<u32>,
    /// `guard`, `guard_margin`, `guard_epochs`: the runtime guard; `None`:
    /// none (the default).
    pub guard: Option<GuardConfig>,
    /// `autostart` (true): start active; false: start unconfigured, for a
    /// lifecycle manager.
    pub autostart: bool,
    /// `fleet`: the node whose `/fleet/status` binds this controller
    /// (relative to the namespace).
    pub fleet: String,
    /// Who the node is on the graph: namespace, name, remaps, domain,
    /// enclave, quiet.
    pub identity: NodeIdentity,
}

impl GroundControlOptions {
    /// The documented defaults for `pilot`.
    pub fn new(pilot: Pilot) -> Self {
        let p = Params::default();
        Self {
            pilot,
            uavs: None,
            epoch_period: p.slot_s,
            use_sim_time: false,
            battery_capacity: p.e_cap,
            decision_timeout: 2.0,
            stale_after: 3,
            frame_id: FRAME_ID.into(),
            epoch_origin: None,
            guard: None,
            autostart: true,
            fleet: "fleet_sim".to_string(),
            identity: NodeIdentity::new(NODE_NAME),
        }
    }

    /// The ROS parameters (name, type, default, range, read-only).
    pub const PARAMETERS: &'static [ParamSpec] = params::GROUND_CONTROL;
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

/// `stale_after` as set now (at least 1; 3 when unreadable).
fn stale_after(node: &ros2_client::Node) -> u32 {
    gc::STALE_AFTER.read(node).filter(|&n| n >= 1).unwrap_or(3)
}

/// The node's state between messages: the decider, the epochs waiting for
/// states, and the running report.
struct Control<'a> {
    ros: &'a RosNode,
    /// The node's options (`configure` loads the policy from them again).
    opts: &'a GroundControlOptions,
    /// The lifecycle state: only an active node runs the policy.
    life: lifecycle::Primary,
    /// The lifecycle services.
    lifecycle: &'a lifecycle::Services,
    /// The fleet's constants, once they came (`configure` checks them).
    constants: Option<FleetConstants>,
    cmds: &'a [ros2_client::Publisher<MoveCommand>],
    names: Vec<String>,
    policy_name: String,
    decision_timeout: f64,
    decider: Decider,
    /// Epochs with some state in, and when the first one came.
    pending: BTreeMap<u32, Instant>,
    checked_fleet: bool,
    /// Whether the deferral of a changed run constant was said this run.
    deferred_said: bool,
    /// The fleet node's fully qualified name (`fleet`).
    fleet_node: String,
    /// The `/fleet/status` writer the node is bound to: the fleet node's
    /// first, or a new one of it once the bound one has gone.
    fleet_writer: Option<ros2_client::gid::Gid>,
    /// The newest epoch the bound fleet's status gave.
    fleet_epoch: Option<u32>,
    /// The controller the bound fleet last said it takes commands from
    /// (a participant, as its `/diagnostics` writes it).
    fleet_controller: Option<String>,
    /// Statuses from writers whose participant had named no node yet,
    /// oldest first, with when each came; tried again every tick.
    unnamed: Vec<(FleetStatus, ros2_client::gid::Gid, Instant)>,
    /// Readings from another participant than the bound fleet's, newest
    /// last (at most [`FOREIGN_HELD`]): a restarted fleet's first states
    /// come before its first status, and are the new run's once it binds.
    foreign: Vec<(ros2_client::gid::Gid, usize, Option<Time>, Reading)>,
    /// The `/fleet/status` subscription (how many writers it has matched).
    status_sub: &'a ros2_client::Subscription<FleetStatus>,
    /// The readings dropped as back in time since the last one that was
    /// not (replayed if they turn out to start a new run).
    held_back: Vec<(usize, Option<Time>, Reading)>,
    report: GroundControlReport,
    /// Messages stamped ahead of the clock: when each came, its epoch, the
    /// message.
    ahead: Vec<(Instant, u32, Ahead)>,
    /// `/diagnostics`.
    diagnostics: &'a ros2_client::Publisher<DiagnosticArray>,
    /// When `/diagnostics` was last published, and the counts then.
    diagnosed: (Instant, diagnostics::Since),
}

impl Control<'_> {
    /// Publishes a decision's commands and logs its stale and shortened UAVs.
    fn publish(&mut self, d: Decision) {
        for (k, c) in d.commands.into_iter().enumerate() {
            match self.cmds[k].publish(c) {
                Ok(()) => self.report.commands += 1,
                Err(e) => self
                    .ros
                    .warn(&format!("cannot publish {}/cmd: {e:?}", self.names[k])),
            }
        }
        self.report.decisions += 1;
        if let Some((stage, policy, slots)) = &d.switched {
            self.ros.info(&format!(
                "epoch {}: schedule stage {stage} ({policy}) decides, slots [{}]",
                d.epoch,
                slots.join(", ")
            ));
        }
        for w in &d.warnings {
            self.ros.warn(w);
        }
        for &k in &d.stale {
            self.ros.warn(&format!(
                "{} is stale at epoch {} (no good state for {} epochs): hover",
                self.names[k],
                d.epoch,
                stale_after(&self.ros.node)
            ));
        }
        for &k in &d.shortened {
            self.ros.info(&format!(
                "{}'s command for epoch {} shortened at the area's edge",
                self.names[k], d.epoch
            ));
        }
    }

    /// Takes one input; an error stops the node (the fleet does not match).
    fn on_input(&mut self, input: Input) -> Result<(), RosError> {
        match input {
            Input::Status(Err(e))
            | Input::Reading(_, Err(e))
            | Input::Users(Err(e))
            | Input::Constants(Err(e)) => {
                self.report.dropped += 1;
                self.ros.warn(&format!("unreadable message dropped: {e}"));
                Ok(())
            }
            Input::Refused(w) => {
                self.report.dropped += 1;
                self.ros.warn(&w);
                Ok(())
            }
            Input::Status(Ok((st, writer))) => self.on_status(&st, writer, true),
            Input::Reading(k, Ok((stamp, reading))) => {
                self.on_reading(k, stamp, reading);
                Ok(())
            }
            Input::Users(Ok((stamp, users))) => {
                self.on_users(stamp, &users);
                Ok(())
            }
            Input::Constants(Ok(c)) => {
                self.constants = Some(c.clone());
                if self.life == lifecycle::Primary::Unconfigured {
                    return Ok(()); // `configure` checks them
                }
                self.check_constants(&c)
            }
            Input::Lifecycle(call) => {
                self.on_call(call);
                Ok(())
            }
            Input::Diagnostics(d, writer) => {
                self.on_fleet_diagnostics(&d, writer);
                Ok(())
            }
            Input::Fleet(writer, input) => {
                if self.of_the_fleet(writer, &input) {
                    self.on_input(*input)
                } else {
                    Ok(())
                }
            }
        }
    }

    /// The fleet's constants must be the ones the policy and this node work
    /// with: the same epoch, area, altitudes and battery, and a d_max at
    /// least the policy's. Otherwise ground_control stops with one line.
    fn check_constants(&mut self, c: &FleetConstants) -> Result<(), RosError> {
        let Some(msg) = self.misfit(c) else {
            return Ok(());
        };
        self.ros.error(&msg);
        self.report.stopped_by = msg.clone();
        Err(RosError::Stopped(msg))
    }

    /// Why the fleet's constants `c` do not fit the policy and this node, if
    /// they do not.
    fn misfit(&self, c: &FleetConstants) -> Option<String> {
        let d = self.decider.config();
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0);
        let mut wrong = Vec::new();
        for (name, fleet, ours) in [
            ("epoch period T (s)", c.epoch_period, d.epoch_period),
            ("metres per unit", c.unit_m, d.unit_m),
            ("area side L", c.area_side, d.area_side),
            ("serving altitude H", c.altitude, d.altitude),
            ("ground altitude h_min", c.h_min, d.h_min),
            ("battery capacity E_cap", c.e_cap, d.battery_capacity),
            ("quit threshold E_Thre", c.e_thre, d.e_thre),
        ] {
            if !fleet.is_finite() || !same(fleet, ours) {
                wrong.push(format!("{name} {fleet} (ours {ours})"));
            }
        }
        let policy_d = self.decider.policy_d_max();
        if !(c.d_max.is_finite() && policy_d <= c.d_max + 1e-12) {
            wrong.push(format!(
                "d_max {} (the policy moves up to {policy_d})",
                c.d_max
            ));
        }
        (!wrong.is_empty()).then(|| {
            format!(
                "{}: the fleet's constants do not fit: {}",
                self.policy_name,
                wrong.join("; ")
            )
        })
    }

    /// Decides epoch `e` as the lifecycle state says: the policy when
    /// active, a hover of every UAV when inactive, nothing otherwise.
    fn decide(&mut self, e: u32) -> Option<Decision> {
        match self.life {
            lifecycle::Primary::Active => self.decider.decide(e),
            lifecycle::Primary::Inactive => self.decider.hover(e),
            lifecycle::Primary::Unconfigured | lifecycle::Primary::Finalized => None,
        }
    }

    /// Stores an epoch's users and decides the epoch if it was waiting for
    /// them. Refused like a reading: ahead of the clock, or a non-finite
    /// position.
    fn on_users(&mut self, stamp: Time, users: &[(f64, f64)]) {
        let Some(e) = self.decider.epoch_of(stamp) else {
            self.refuse("dropped /users: its stamp is not a time");
            return;
        };
        if e > self.latest_epoch() {
            self.hold_ahead(e, Ahead::Users(stamp, users.to_vec()));
            return;
        }
        if !self.decider.set_users(e, users) {
            self.refuse(&format!(
                "dropped /users of epoch {e}: a position is not finite"
            ));
            return;
        }
        if self.pending.contains_key(&e) {
            self.try_decide(e);
        }
    }

    /// Decides epoch `e` if every state it needs is in.
    fn try_decide(&mut self, e: u32) {
        if self.decider.ready(e) {
            let t0 = Instant::now();
            if let Some(d) = self.decide(e) {
                self.publish(d);
                let took = t0.elapsed().as_secs_f64();
                self.report.latency_us.push(took * 1e6);
                let period = self.decider.config().epoch_period;
                if took >= period {
                    self.ros.warn(&format!(
                        "deciding epoch {e} took {took:.2} s, not under the epoch period ({period} s): on wall time its commands come after the epoch has ended"
                    ));
                }
            }
            self.pending.retain(|&p, _| p > e);
        }
    }

    /// A reading refused: counted and warned about.
    fn refuse(&mut self, why: &str) {
        self.report.dropped += 1;
        self.ros.warn(why);
    }

    /// Applies `epoch_period` and `battery_capacity` as set through the
    /// parameter services, between runs only: changed in the middle of a
    /// run, the epoch numbers of its stamps or the E of its states would
    /// jump, and the run would be lost (a stranger's one `set_parameters`
    /// ended a run). A value set during a run takes effect when the next run
    /// starts, and says so once.
    fn apply_run_constants(&mut self) {
        let node = &self.ros.node;
        let period = gc::EPOCH_PERIOD
            .read(node)
            .filter(|&t| t != self.decider.config().epoch_period);
        let capacity = gc::BATTERY_CAPACITY
            .read(node)
            .filter(|&e| e != self.decider.config().battery_capacity);
        if period.is_none() && capacity.is_none() {
            self.deferred_said = false;
            return;
        }
        if let Some(e) = self.decider.decided() {
            if !self.deferred_said {
                self.deferred_said = true;
                self.ros.warn(&format!(
                    "epoch_period / battery_capacity changed during a run (epoch {e} decided): they take effect when the next run starts"
                ));
            }
            return;
        }
        if let Some(t) = period
            && self.decider.set_epoch_period(t).is_ok()
        {
            self.ros.info(&format!("epoch_period = {t} s"));
        }
        if let Some(e) = capacity
            && self.decider.set_battery_capacity(e).is_ok()
        {
            self.ros.info(&format!("battery_capacity = {e} unit·s"));
        }
        self.deferred_said = false;
    }

    /// Forgets the run (time went back: a restarted simulation) and says why.
    fn new_run(&mut self, why: &str) {
        self.ros.warn(&format!("{why}: a new run, starting over"));
        self.decider.restart();
        self.apply_run_constants();
        self.pending.clear();
        self.checked_fleet = false;
        self.fleet_epoch = None;
        // The readings held back were the new run's first ones.
        for (k, stamp, reading) in std::mem::take(&mut self.held_back) {
            self.on_reading(k, stamp, reading);
        }
    }

    /// Applies parameters set through the services, takes again the
    /// statuses held for their node names, then decides the newest epoch
    /// that waited past the decision timeout.
    fn on_tick(&mut self) -> Result<(), RosError> {
        self.apply_run_constants();
        self.retry_unnamed()?;
        self.release_ahead();
        // The bound fleet gone (its status writer unmatched): the next
        // fleet's first states, which come before its first status, are
        // taken.
        if self.fleet_writer.is_some() && self.status_sub.get_publisher_count(&self.ros.node) == 0 {
            self.fleet_writer = None;
            self.ros
                .info("the fleet's /fleet/status writer has gone: the next fleet binds");
        }
        if self.diagnosed.0.elapsed() >= Duration::from_secs(1) {
            let mut since = self.diagnosed.1;
            let d = self.diagnostics(&mut since);
            self.diagnosed = (Instant::now(), since);
            if let Err(e) = self.diagnostics.publish(d) {
                self.ros
                    .warn(&format!("cannot publish {DIAGNOSTICS}: {e:?}"));
            }
        }
        let node = &self.ros.node;
        self.decider.set_stale_after(stale_after(node));
        let timeout = gc::DECISION_TIMEOUT
            .read(node)
            .unwrap_or(self.decision_timeout);
        let timeout = Duration::from_secs_f64(timeout.max(0.0));
        let due = self
            .pending
            .iter()
            .rev()
            .find(|(_, t)| t.elapsed() >= timeout)
            .map(|(&e, _)| e);
        if let Some(e) = due {
            if let Some(d) = self.decide(e) {
                self.report.timeouts += 1;
                self.ros.warn(&format!(
                    "epoch {e} decided on the timeout, without every UAV's state"
                ));
                self.publish(d);
            }
            self.pending.retain(|&p, _| p > e);
        }
        Ok(())
    }
}

/// Resolves when `stop` does, or never without one.
async fn stopped(stop: Option<tokio::sync::oneshot::Receiver<()>>) {
    match stop {
        Some(rx) => {
            let _ = rx.await;
        }
        None => futures::future::pending::<()>().await,
    }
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
    let mut control = Control {
        ros: &ros,
        opts: &opts,
        life: if opts.autostart {
            lifecycle::Primary::Active
        } else {
            lifecycle::Primary::Unconfigured
        },
        lifecycle: &endpoints.lifecycle,
        constants: None,
        cmds: &endpoints.cmds,
        names,
        policy_name,
        decision_timeout: opts.decision_timeout,
        decider,
        pending: BTreeMap::new(),
        checked_fleet: false,
        deferred_said: false,
        fleet_node,
        fleet_writer: None,
        fleet_epoch: None,
        unnamed: Vec::new(),
        fleet_controller: None,
        foreign: Vec::new(),
        status_sub: &endpoints.status,
        held_back: Vec::new(),
        report: GroundControlReport::default(),
        ahead: Vec::new(),
        diagnostics: &endpoints.diagnostics,
        diagnosed: (Instant::now(), diagnostics::Since::default()),
    };
    let outcome = rt.block_on(async {
        let mut inputs = endpoints.inputs(&uav_names, &opts.frame_id);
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
