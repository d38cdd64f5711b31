//! The `ground_control` node: subscribes to every UAV's pose, battery and
//! altitude, decides each epoch with the trained actor (nalgebra inference)
//! and publishes one `/uavK/cmd` per UAV per epoch (docs/ros.md).

/// The epoch logic, no DDS.
pub mod decide;
mod diagnostics;
pub mod lifecycle;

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
use crate::ros::rcl::node::{RosNode, runtime, shutdown_signal};
use crate::ros::rcl::params::handles::gc;
use crate::ros::rcl::params::{self, ParamSpec};
use crate::ros::rcl::topics::{
    DIAGNOSTICS, FLEET_CONSTANTS, FLEET_STATUS, Naming, USERS, UavTopics, default_names,
    qos_latched, qos_reliable, qos_states,
};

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

/// One message that reached the node, or why it could not be read.
enum Input {
    Reading(usize, Result<(Option<Time>, Reading), ReadError>),
    /// A `/fleet/status` and the GUID of the writer that sent it.
    Status(Result<(FleetStatus, ros2_client::gid::Gid), ReadError>),
    /// The fleet's constants (`/fleet/constants`).
    Constants(Result<FleetConstants, ReadError>),
    /// A `/users` message: its stamp and the users, metres.
    Users(Result<(Time, Vec<(f64, f64)>), ReadError>),
    /// A message read but refused, with the warning to log.
    Refused(String),
    /// A call to a lifecycle service.
    Lifecycle(lifecycle::Call),
    /// A `/diagnostics` message and its writer: the bound fleet's says
    /// which controller it takes commands from.
    Diagnostics(DiagnosticArray, ros2_client::gid::Gid),
    /// A reading, `/users` or `/fleet/constants` and the GUID of its writer:
    /// taken only from the bound fleet's participant.
    Fleet(ros2_client::gid::Gid, Box<Input>),
}

/// The writer of a message read.
fn writer_of<M, E>(r: &Result<(M, ros2_client::MessageInfo), E>) -> Option<ros2_client::gid::Gid> {
    r.as_ref().ok().map(|(_, i)| i.publisher_gid())
}

/// `input` tagged with its writer, when known.
fn from_writer(writer: Option<ros2_client::gid::Gid>, input: Input) -> Input {
    match writer {
        Some(w) => Input::Fleet(w, Box::new(input)),
        None => input,
    }
}

/// `stale_after` as set now (at least 1; 3 when unreadable).
fn stale_after(node: &ros2_client::Node) -> u32 {
    gc::STALE_AFTER.read(node).filter(|&n| n >= 1).unwrap_or(3)
}

/// Loads the policy and checks it against the fleet: the one-line reason
/// when it does not parse or does not fit (stop at start-up).
pub fn load_decider(opts: &GroundControlOptions) -> Result<Decider, RosError> {
    let file = match &opts.pilot {
        Pilot::Schedule(file) => return load_schedule(opts, file),
        Pilot::Policy(file) => file,
    };
    let policy = Policy::load(file)?;
    let n = policy.meta.scenario.uavs;
    let names = opts.uavs.clone().unwrap_or_else(|| default_names(n));
    check_names(&names, &opts.identity.namespace)?;
    let p = Params::default();
    let config = decider_config(opts, names);
    if policy.meta.action.d_max > p.d_max + 1e-12 {
        return Err(crate::policy::PolicyError::new(
            file.display(),
            format!(
                "the policy moves up to {} units per epoch, more than d_max = {}",
                policy.meta.action.d_max, p.d_max
            ),
        )
        .into());
    }
    Decider::new(config, PolicyController::new(policy))
}

/// The decider's configuration from the node's options, for the UAVs
/// `names`: the one place both pilots get it from.
fn decider_config(opts: &GroundControlOptions, names: Vec<String>) -> DeciderConfig {
    DeciderConfig {
        epoch_period: opts.epoch_period,
        battery_capacity: opts.battery_capacity,
        stale_after: opts.stale_after.max(1),
        epoch_origin: opts.epoch_origin,
        guard: opts.guard,
        ..DeciderConfig::defaults(names)
    }
}

/// Refuses a UAV named twice in `uavs`, after resolving each name in the
/// node's namespace (`uav1` and `/uav1` are the same UAV at the root: their
/// topics are the same), or a name that is not a valid topic name.
fn check_names(names: &[String], namespace: &str) -> Result<(), RosError> {
    let mut seen: Vec<(String, &str)> = Vec::with_capacity(names.len());
    for n in names {
        let full = crate::ros::rcl::topics::resolve(namespace, n)
            .map_err(|e| crate::ros::ArgsError::new("uavs", format!("uavs: {e}")))?
            .to_string();
        if let Some((_, first)) = seen.iter().find(|(f, _)| *f == full) {
            let what = if *first == n.as_str() {
                format!("uavs: `{n}` is named twice")
            } else {
                format!("uavs: `{first}` and `{n}` are the same UAV ({full})")
            };
            return Err(crate::ros::ArgsError::new("uavs", what).into());
        }
        seen.push((full, n));
    }
    Ok(())
}

/// The schedule in `file`, checked against the fleet of the scenario it
/// serves (its UAVs, or `uavs`).
fn load_schedule(opts: &GroundControlOptions, file: &Path) -> Result<Decider, RosError> {
    let schedule = Schedule::load(file).map_err(|e| RosError::Setup(e.to_string()))?;
    let scenario = Scenario::load(&schedule.scenario)?;
    let n = scenario.config.uavs.len();
    let names = opts.uavs.clone().unwrap_or_else(|| default_names(n));
    check_names(&names, &opts.identity.namespace)?;
    if names.len() != n {
        return Err(RosError::Setup(format!(
            "{}: the schedule's fleet ({}) has {n} UAVs but `uavs` names {}",
            file.display(),
            schedule.scenario.display(),
            names.len()
        )));
    }
    schedule
        .check(&scenario.config, &names)
        .map_err(|e| RosError::Setup(e.to_string()))?;
    Decider::scheduled(decider_config(opts, names), &schedule)
}

/// What drives the fleet, for logs: the policy or the schedule file.
fn pilot_name(opts: &GroundControlOptions) -> String {
    opts.pilot.path().display().to_string()
}

/// The node's parameters as declared at start-up.
fn declared(opts: &GroundControlOptions, names: &[String]) -> Vec<Parameter> {
    let shown = |p: &Path| p.display().to_string();
    let (policy, schedule) = match &opts.pilot {
        Pilot::Policy(f) => (shown(f), String::new()),
        Pilot::Schedule(f) => (String::new(), shown(f)),
    };
    let p = |name: &str, value: ParameterValue| Parameter {
        name: name.into(),
        value,
    };
    vec![
        // The pilot not chosen is declared empty, as its default is.
        p(gc::POLICY.name(), policy.to_parameter()),
        p(gc::SCHEDULE.name(), schedule.to_parameter()),
        p(gc::UAVS.name(), names.to_vec().to_parameter()),
        p(gc::EPOCH_PERIOD.name(), opts.epoch_period.to_parameter()),
        p(gc::USE_SIM_TIME.name(), opts.use_sim_time.to_parameter()),
        p(
            gc::BATTERY_CAPACITY.name(),
            opts.battery_capacity.to_parameter(),
        ),
        p(
            gc::DECISION_TIMEOUT.name(),
            opts.decision_timeout.to_parameter(),
        ),
        p(gc::STALE_AFTER.name(), opts.stale_after.to_parameter()),
        p(gc::FRAME_ID.name(), opts.frame_id.clone().to_parameter()),
        p(
            gc::EPOCH_ORIGIN.name(),
            ParameterValue::Integer(opts.epoch_origin.map_or(-1, i64::from)),
        ),
        p(gc::GUARD.name(), opts.guard.is_some().to_parameter()),
        p(
            gc::GUARD_MARGIN.name(),
            opts.guard.unwrap_or_default().margin.to_parameter(),
        ),
        p(
            gc::GUARD_EPOCHS.name(),
            opts.guard.unwrap_or_default().epochs.to_parameter(),
        ),
        p(gc::AUTOSTART.name(), opts.autostart.to_parameter()),
        p(gc::FLEET.name(), opts.fleet.clone().to_parameter()),
    ]
}

/// Every topic the node reads or writes, UAVs in the policy's order.
struct Endpoints {
    poses: Vec<ros2_client::Subscription<PoseStamped>>,
    batteries: Vec<ros2_client::Subscription<BatteryState>>,
    altitudes: Vec<ros2_client::Subscription<Float64>>,
    cmds: Vec<ros2_client::Publisher<MoveCommand>>,
    status: ros2_client::Subscription<FleetStatus>,
    users: ros2_client::Subscription<PoseArray>,
    constants: ros2_client::Subscription<FleetConstants>,
    /// `/diagnostics`, once a second.
    diagnostics: ros2_client::Publisher<DiagnosticArray>,
    /// `/diagnostics` read: the fleet's says whose commands it takes.
    fleet_diagnostics: ros2_client::Subscription<DiagnosticArray>,
    /// The lifecycle services and `~/transition_event`.
    lifecycle: lifecycle::Services,
}

impl Endpoints {
    fn open(ros: &mut RosNode, naming: &Naming<'_>, names: &[String]) -> Result<Self, RosError> {
        let qos = qos_reliable();
        let states = qos_states();
        let (mut poses, mut batteries, mut altitudes, mut cmds) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for name in names {
            let t = UavTopics::of(naming, name)?;
            poses.push(ros.subscription(&t.pose, &states)?);
            batteries.push(ros.subscription(&t.battery, &states)?);
            altitudes.push(ros.subscription(&t.altitude, &states)?);
            cmds.push(ros.publisher(&t.cmd, &qos)?);
        }
        let status = ros.subscription::<FleetStatus>(&naming.topic(FLEET_STATUS)?, &qos)?;
        let users = ros.subscription::<PoseArray>(&naming.topic(USERS)?, &states)?;
        let constants =
            ros.subscription::<FleetConstants>(&naming.topic(FLEET_CONSTANTS)?, &qos_latched())?;
        let diagnostics = ros.publisher::<DiagnosticArray>(&naming.topic(DIAGNOSTICS)?, &qos)?;
        let fleet_diagnostics =
            ros.subscription::<DiagnosticArray>(&naming.topic(DIAGNOSTICS)?, &qos)?;
        let lifecycle = lifecycle::Services::open(ros)?;
        Ok(Self {
            fleet_diagnostics,
            lifecycle,
            constants,
            diagnostics,
            poses,
            batteries,
            altitudes,
            cmds,
            status,
            users,
        })
    }

    /// Every subscription merged into one stream of [`Input`]s.
    fn inputs<'a>(
        &'a self,
        names: &'a [String],
        frame_id: &'a str,
    ) -> futures::stream::SelectAll<BoxStream<'a, Input>> {
        let mut streams: Vec<BoxStream<'_, Input>> = Vec::new();
        for (k, s) in self.poses.iter().enumerate() {
            let s = s.async_stream().map(move |r| {
                match r {
                    // A pose in another frame would be read as a map position.
                    Ok((m, _)) if m.header.frame_id != frame_id => Input::Refused(format!(
                        "dropped {}/pose: frame_id `{}` is not `{frame_id}`",
                        names[k], m.header.frame_id
                    )),
                    r => {
                        let writer = writer_of(&r);
                        let r = r.map(|(m, _)| {
                            let p = m.pose.position;
                            let reading = Reading::Pose {
                                x: p.x,
                                y: p.y,
                                z: p.z,
                            };
                            (Some(m.header.stamp), reading)
                        });
                        from_writer(writer, Input::Reading(k, r.map_err(ReadError::of)))
                    }
                }
            });
            streams.push(s.boxed());
        }
        for (k, s) in self.batteries.iter().enumerate() {
            let s = s.async_stream().map(move |r| {
                let writer = writer_of(&r);
                let r = r.map(|(m, _)| {
                    let reading = Reading::Battery {
                        percentage: m.percentage,
                    };
                    (Some(m.header.stamp), reading)
                });
                from_writer(writer, Input::Reading(k, r.map_err(ReadError::of)))
            });
            streams.push(s.boxed());
        }
        for (k, s) in self.altitudes.iter().enumerate() {
            let s = s.async_stream().map(move |r| {
                let writer = writer_of(&r);
                let r = r.map(|(m, _)| (None, Reading::Altitude { metres: m.data }));
                from_writer(writer, Input::Reading(k, r.map_err(ReadError::of)))
            });
            streams.push(s.boxed());
        }
        let status = self.status.async_stream().map(move |r| {
            Input::Status(
                r.map(|(m, i)| (m, i.publisher_gid()))
                    .map_err(ReadError::of),
            )
        });
        streams.push(status.boxed());
        let users = self.users.async_stream().map(move |r| match r {
            Ok((m, _)) if m.header.frame_id != frame_id => Input::Refused(format!(
                "dropped /users: frame_id `{}` is not `{frame_id}`",
                m.header.frame_id
            )),
            r => {
                let writer = writer_of(&r);
                let users = r
                    .map(|(m, _)| {
                        let pts = m
                            .poses
                            .iter()
                            .map(|p| (p.position.x, p.position.y))
                            .collect();
                        (m.header.stamp, pts)
                    })
                    .map_err(ReadError::of);
                from_writer(writer, Input::Users(users))
            }
        });
        streams.push(users.boxed());
        let constants = self.constants.async_stream().map(|r| {
            let writer = writer_of(&r);
            from_writer(
                writer,
                Input::Constants(r.map(|(m, _)| m).map_err(ReadError::of)),
            )
        });
        streams.push(constants.boxed());
        // Unreadable diagnostics are other nodes' business: skipped.
        let diagnostics = self.fleet_diagnostics.async_stream().filter_map(|r| {
            futures::future::ready(
                r.ok()
                    .map(|(m, i)| Input::Diagnostics(m, i.publisher_gid())),
            )
        });
        streams.push(diagnostics.boxed());
        for calls in self.lifecycle.calls() {
            streams.push(calls.map(Input::Lifecycle).boxed());
        }
        select_all(streams)
    }
}

/// How many readings from another participant than the bound fleet's are
/// held (a restarted fleet's epoch-0 states: three per UAV).
const FOREIGN_HELD: usize = 256;

/// Statuses held while their writer's participant has not yet named its
/// nodes on the graph (at most this many, for at most [`UNNAMED_WAIT`]).
const UNNAMED_HELD: usize = 16;

/// How long a status waits for its participant's node names:
/// `ros_discovery_info` comes on its own topic, and can come a little after
/// a fleet's first status.
const UNNAMED_WAIT: Duration = Duration::from_secs(5);

/// How long a message stamped ahead of the node's clock is held for the
/// clock to get there before it is dropped. `/clock` is best effort and read
/// by the spinner thread, so on a loaded machine it can lag a lockstep run's
/// states by several epochs; a forged stamp far ahead is still dropped.
const AHEAD_WAIT: Duration = Duration::from_secs(2);

/// A message stamped ahead of the clock, held ([`AHEAD_WAIT`]).
enum Ahead {
    /// A reading of UAV `k`.
    Reading(usize, Option<Time>, Reading),
    /// A `/users` message.
    Users(Time, Vec<(f64, f64)>),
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

    /// Whether a message of the fleet's comes from the bound fleet's
    /// participant (or no fleet is bound yet: a run's first states come
    /// before its first status). Another participant's is ignored, with a
    /// warning: a stranger's pose cannot move a UAV's state.
    fn of_the_fleet(&mut self, writer: ros2_client::gid::Gid, input: &Input) -> bool {
        let Some(bound) = self.fleet_writer else {
            return true;
        };
        if bound.as_bytes()[..12] == writer.as_bytes()[..12] {
            return true;
        }
        if let Input::Reading(k, Ok((stamp, reading))) = input {
            if self.foreign.len() >= FOREIGN_HELD {
                self.foreign.remove(0);
            }
            self.foreign.push((writer, *k, *stamp, *reading));
        }
        let what = match input {
            Input::Reading(k, _) => format!("a reading of {}", self.names[*k]),
            Input::Users(_) => "/users".to_string(),
            _ => "/fleet/constants".to_string(),
        };
        self.refuse(&format!(
            "ignored {what} from writer {writer:?}: not the participant of the bound fleet's writer {bound:?}"
        ));
        false
    }

    /// Whether a `/fleet/status` is the bound fleet's word. The first
    /// writer that the fleet node announces on the graph binds the node; a
    /// writer the graph does not give to it (a stranger, or a fleet under
    /// another name) is ignored, with a warning. Another writer's status is
    /// ignored while the bound one is still matched (a stranger's status
    /// neither resets the fleet check nor moves the epochs); once the bound
    /// writer has gone, the new one binds, and a status of it stamped back
    /// in time is a new fleet (a restarted simulation): a new run at once.
    fn on_fleet(
        &mut self,
        st: &FleetStatus,
        writer: ros2_client::gid::Gid,
        may_hold: bool,
    ) -> bool {
        if self.fleet_writer != Some(writer)
            && !graph::writers_of(&self.ros.node, &self.fleet_node).contains(&writer.to_bytes16())
        {
            let participant = graph::participant_of(&writer.to_bytes16());
            if may_hold
                && !graph::is_a_ros_participant(&self.ros.node, &participant)
                && self.unnamed.len() < UNNAMED_HELD
            {
                // Its node names may still be on their way: held, and
                // tried again each tick.
                self.unnamed.push((st.clone(), writer, Instant::now()));
                return false;
            }
            self.refuse(&format!(
                "ignored /fleet/status (epoch {}) from writer {writer:?}: not a writer of the node {} on the graph (a stranger on the domain, or a fleet under another name: set `fleet`)",
                st.epoch, self.fleet_node
            ));
            return false;
        }
        match self.fleet_writer {
            Some(w) if w == writer => return true,
            Some(bound) if self.status_sub.get_publisher_count(&self.ros.node) > 1 => {
                self.refuse(&format!(
                    "ignored /fleet/status (epoch {}) from writer {writer:?}: bound to the fleet's writer {bound:?}, which is still there",
                    st.epoch
                ));
                return false;
            }
            _ => {}
        }
        self.fleet_writer = Some(writer);
        // Time from one clock: the bound fleet's (until another binds).
        self.ros
            .node
            .set_clock_source(Some(graph::participant_of(&writer.to_bytes16())));
        if self.decider.is_time_jump_back(st.epoch) {
            self.new_run(&format!(
                "a new fleet publishes /fleet/status at epoch {} (epoch {} decided)",
                st.epoch,
                self.decider.decided().unwrap_or(0)
            ));
        }
        // The new fleet's readings that came before its status.
        let same = |g: &ros2_client::gid::Gid| g.as_bytes()[..12] == writer.as_bytes()[..12];
        for (g, k, stamp, reading) in std::mem::take(&mut self.foreign) {
            if same(&g) {
                self.on_reading(k, stamp, reading);
            }
        }
        true
    }

    /// Takes again the statuses held for their participant's node names:
    /// those whose names are in now, or that waited [`UNNAMED_WAIT`] (then
    /// refused as a stranger's, unless they are the fleet's after all).
    fn retry_unnamed(&mut self) -> Result<(), RosError> {
        if self.unnamed.is_empty() {
            return Ok(());
        }
        let node = &self.ros.node;
        let named = |w: &ros2_client::gid::Gid| {
            graph::is_a_ros_participant(node, &graph::participant_of(&w.to_bytes16()))
        };
        let (due, kept): (Vec<_>, Vec<_>) = std::mem::take(&mut self.unnamed)
            .into_iter()
            .partition(|(_, w, at)| named(w) || at.elapsed() >= UNNAMED_WAIT);
        self.unnamed = kept;
        for (st, w, _) in due {
            self.on_status(&st, w, false)?;
        }
        Ok(())
    }

    /// A `/fleet/status` from `writer`: taken when it is the bound fleet's
    /// word (`may_hold`: held while its participant has named no node
    /// yet), its lineup set and the fleet checked.
    fn on_status(
        &mut self,
        st: &FleetStatus,
        writer: ros2_client::gid::Gid,
        may_hold: bool,
    ) -> Result<(), RosError> {
        if !self.on_fleet(st, writer, may_hold) {
            return Ok(());
        }
        self.fleet_epoch = Some(self.fleet_epoch.unwrap_or(0).max(st.epoch));
        self.check_fleet(st)?;
        self.decider.set_lineup(st.epoch, &st.uav_status);
        if self.pending.contains_key(&st.epoch) {
            self.try_decide(st.epoch);
        }
        Ok(())
    }

    /// The bound fleet's `/diagnostics` names the controller it takes
    /// commands from (`controller`, a participant): when that is another
    /// participant than this node's, this node is told, once per change,
    /// on stderr and `/rosout`, that its commands are ignored.
    fn on_fleet_diagnostics(&mut self, d: &DiagnosticArray, writer: ros2_client::gid::Gid) {
        let Some(bound) = self.fleet_writer else {
            return;
        };
        if bound.as_bytes()[..12] != writer.as_bytes()[..12] {
            return; // another node's diagnostics
        }
        let fleet = format!("{}: fleet", self.fleet_node.trim_start_matches('/'));
        let value = |key: &str| {
            d.status
                .iter()
                .filter(|st| st.name == fleet)
                .flat_map(|st| &st.values)
                .find(|kv| kv.key == key)
                .map(|kv| kv.value.clone())
        };
        if value("run").as_deref() == Some("ended") {
            // Its last word: the next fleet binds at once, without waiting
            // for DDS to see this one leave (under load, its lease: 50 s).
            self.fleet_writer = None;
            self.fleet_controller = None;
            self.ros
                .info("the fleet says its run has ended: the next fleet binds");
            return;
        }
        let Some(controller) = value("controller") else {
            return;
        };
        if controller == "none" || self.fleet_controller.as_deref() == Some(controller.as_str()) {
            return;
        }
        let ours = graph::hex(&self.ros.participant_prefix());
        if controller != ours {
            self.ros.warn(&format!(
                "the fleet {} is bound to another controller (participant {controller}; this node is {ours}): its commands move the fleet and this node's are ignored; run one controller per fleet",
                self.fleet_node
            ));
        } else if self.fleet_controller.is_some() {
            self.ros.info(&format!(
                "the fleet {} takes this node's commands now",
                self.fleet_node
            ));
        }
        self.fleet_controller = Some(controller);
    }

    /// The first `/fleet/status` of a run must list the policy's UAVs.
    fn check_fleet(&mut self, st: &FleetStatus) -> Result<(), RosError> {
        if self.checked_fleet {
            return Ok(());
        }
        self.checked_fleet = true;
        if st.uav_names == self.names {
            return Ok(());
        }
        let msg = format!(
            "{}: the fleet reports UAVs [{}] but the policy drives [{}]",
            self.policy_name,
            st.uav_names.join(", "),
            self.names.join(", ")
        );
        self.ros.error(&msg);
        self.report.stopped_by = msg.clone();
        Err(RosError::Stopped(msg))
    }

    /// The latest epoch a reading may be stamped in: the one after the
    /// node's clock (the newest `/clock` on simulated time, else now), with
    /// `stale_after` epochs of slack (the spinner takes `/clock` on its own
    /// thread, and may lag the states a little).
    fn latest_epoch(&self) -> u32 {
        let now = self.ros.node.time_now().to_nanos().max(0) as f64 * 1e-9;
        let c = self.decider.config();
        // The bound fleet's own epoch counts too: a `/clock` held back (a
        // stranger's flood of sec = 0, a lagging best-effort clock) does not
        // stall the run.
        epoch_of(now, c.epoch_period)
            .max(self.fleet_epoch.unwrap_or(0))
            .saturating_add(1)
            .saturating_add(c.stale_after)
    }

    /// Stores a reading and decides its epoch once every state is in.
    fn on_reading(&mut self, k: usize, stamp: Option<Time>, reading: Reading) {
        if let Some(e) = stamp.and_then(|s| self.decider.epoch_of(s))
            && !self.stamp_taken(k, e, stamp, reading)
        {
            return;
        }
        match self.decider.ingest(k, stamp, reading) {
            Err(w) => self.refuse(&w.message),
            Ok(Ingest::Old) => {}
            Ok(Ingest::Stored(e)) => {
                if self.decider.decided().is_some_and(|d| e <= d) {
                    return;
                }
                self.pending.entry(e).or_insert_with(Instant::now);
                self.try_decide(e);
            }
        }
    }

    /// Holds a message stamped in epoch `e`, ahead of the clock, until the
    /// clock gets there or [`AHEAD_WAIT`] passes; dropped at once when as
    /// many are held as 16 epochs of the whole fleet would send.
    fn hold_ahead(&mut self, e: u32, msg: Ahead) {
        if self.ahead.len() >= 16 * (3 * self.names.len() + 1) {
            self.drop_ahead(e, &msg);
        } else {
            self.ahead.push((Instant::now(), e, msg));
        }
    }

    /// Drops a message stamped ahead of the clock, with the warning.
    fn drop_ahead(&mut self, e: u32, msg: &Ahead) {
        let latest = self.latest_epoch();
        let what = match msg {
            Ahead::Reading(k, ..) => format!("a reading of {}", self.names[*k]),
            Ahead::Users(..) => "/users".to_string(),
        };
        self.refuse(&format!(
            "dropped {what} stamped in epoch {e}: ahead of the clock (at most epoch {latest} is taken)"
        ));
    }

    /// Takes the held messages the clock has reached, and drops those
    /// held for [`AHEAD_WAIT`].
    fn release_ahead(&mut self) {
        if self.ahead.is_empty() {
            return;
        }
        let latest = self.latest_epoch();
        for (since, e, msg) in std::mem::take(&mut self.ahead) {
            if e <= latest {
                match msg {
                    Ahead::Reading(k, stamp, reading) => self.on_reading(k, stamp, reading),
                    Ahead::Users(stamp, users) => self.on_users(stamp, &users),
                }
            } else if since.elapsed() >= AHEAD_WAIT {
                self.drop_ahead(e, &msg);
            } else {
                self.ahead.push((since, e, msg));
            }
        }
    }

    /// A reading refused: counted and warned about.
    fn refuse(&mut self, why: &str) {
        self.report.dropped += 1;
        self.ros.warn(why);
    }

    /// Whether a reading of UAV `k` stamped in epoch `e` is taken. Refused:
    /// an epoch past uint32 (wall-clock stamps in epochs under about 0.42 s:
    /// MoveCommand.epoch cannot say it); a stamp ahead of the clock (held
    /// for [`AHEAD_WAIT`] while the clock may catch up, then dropped: forged,
    /// or a broken clock, it would move the epoch there and stall the run);
    /// one back in time (held back: if such readings go on for
    /// `stale_after` epochs, they start a new run).
    fn stamp_taken(&mut self, k: usize, e: u32, stamp: Option<Time>, reading: Reading) -> bool {
        let uav = &self.names[k];
        if e == u32::MAX {
            let why = format!(
                "dropped a reading of {uav}: its epoch does not fit MoveCommand.epoch (uint32) with epoch_period {} s; use longer epochs or simulated time",
                self.decider.config().epoch_period
            );
            self.refuse(&why);
            return false;
        }
        if e > self.latest_epoch() {
            self.hold_ahead(e, Ahead::Reading(k, stamp, reading));
            return false;
        }
        let (decided, stale_after) = (
            self.decider.decided().unwrap_or(0),
            self.decider.config().stale_after,
        );
        match self.decider.back_in_time(e) {
            Back::No => self.held_back.clear(),
            Back::Dropped => {
                let why = format!(
                    "dropped a reading of {uav} stamped in epoch {e}: back in time (epoch {decided} decided); {stale_after} epochs in a row would mean a new run"
                );
                if self.held_back.len() < 16 * self.names.len() {
                    self.held_back.push((k, stamp, reading));
                }
                self.refuse(&why);
                return false;
            }
            Back::Restart => self.new_run(&format!(
                "time went back from epoch {decided} to {e} for {stale_after} epochs in a row"
            )),
        }
        true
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
    let outcome = runtime().and_then(|rt| {
        rt.block_on(async {
            let mut inputs = endpoints.inputs(&uav_names, &opts.frame_id);
            let mut tick = tokio::time::interval(Duration::from_millis(20));
            tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
            let signal = shutdown_signal();
            tokio::pin!(signal);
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
                    s = &mut signal => {
                        control.report.stopped_by = match s {
                            Ok(name) => name.to_string(),
                            Err(e) => e.to_string(),
                        };
                        break;
                    }
                    _ = &mut stop => {
                        control.report.stopped_by = "stop".into();
                        break;
                    }
                }
            }
            Ok(())
        })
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

#[cfg(test)]
mod tests {
    use super::check_names;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn a_uav_named_twice_is_refused_after_resolving() {
        assert!(check_names(&names(&["uav1", "uav2"]), "/").is_ok());
        let e = check_names(&names(&["uav1", "uav2", "/uav1"]), "/").unwrap_err();
        assert!(e.to_string().contains("same UAV"), "{e}");
        assert!(check_names(&names(&["uav1", "uav1"]), "/").is_err());
        // In a namespace, `/uav1` is another UAV than `uav1` (= /team/uav1).
        assert!(check_names(&names(&["uav1", "/uav1"]), "/team").is_ok());
        assert!(check_names(&names(&["uav1", "/team/uav1"]), "/team").is_err());
        assert!(check_names(&names(&["bad name"]), "/").is_err());
    }
}
