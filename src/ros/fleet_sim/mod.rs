//! The `fleet_sim` node: the fleet and users of a scenario stepped by the
//! model; publishes `/clock`, every UAV's pose, battery and altitude and
//! `/fleet/status`, applies `/uavK/cmd`, in lockstep or real time, and can
//! record everything as a rosbag2 MCAP (docs/ros.md).

/// The epoch logic, no DDS.
mod alone;
mod commands;
mod diagnostics;
mod endpoints;
pub mod fleet;
pub mod markers;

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
use crate::ros::rcl::args::ToParameter;
use crate::ros::rcl::graph::{self, WriterGid, hex, participant_of};
use crate::ros::rcl::identity::NodeIdentity;
use crate::ros::rcl::node::{RosNode, ShutdownSignals, runtime};
use crate::ros::rcl::params::handles::fs;
use crate::ros::rcl::params::{self, ParamSpec};
use crate::ros::rcl::topics::{
    CLOCK, DIAGNOSTICS, FLEET_CONSTANTS, FLEET_MARKERS, FLEET_STATUS, Naming, USERS, UavTopics,
    qos_clock, qos_latched, qos_reliable,
};

use alone::alone;
use endpoints::Endpoints;

/// The node's name.
pub const NODE_NAME: &str = "fleet_sim";

/// fleet_sim's settings: its ROS parameters (docs/ros.md) and where it runs.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetSimOptions {
    /// `scenario`: the scenario file.
    pub scenario: PathBuf,
    /// `draw`: the day of the scenario's family (0: the file as written).
    pub draw: u64,
    /// `use_sim_time`: publish `/clock` and stamp with simulated time (true).
    pub use_sim_time: bool,
    /// `lockstep`: step as soon as every command is in (default: as
    /// `use_sim_time`); else every epoch period of wall time.
    pub lockstep: bool,
    /// `command_timeout`: lockstep's longest wait for the commands, s (5).
    pub command_timeout: f64,
    /// `discovery_settle`: in lockstep, epoch 0 comes no sooner than this
    /// many seconds after the node started (2.5), so that readers already on
    /// the graph are matched first.
    pub discovery_settle: f64,
    /// `record`: rosbag2 MCAP folder to write; `None` = no recording.
    pub record: Option<PathBuf>,
    /// `on_controller_lost`: what a lockstep run does when its controller
    /// goes away.
    pub on_controller_lost: OnLost,
    /// How long to wait for ground_control to appear before epoch 0, s
    /// (either mode; then it starts anyway, with a warning).
    pub wait_for_control: f64,
    /// `controller`: the node whose commands move the fleet (relative to
    /// the namespace).
    pub controller: String,
    /// Who the node is on the graph: namespace, name, remaps, domain,
    /// enclave, quiet.
    pub identity: NodeIdentity,
}

impl FleetSimOptions {
    /// The documented defaults for `scenario`.
    pub fn new(scenario: PathBuf) -> Self {
        Self {
            scenario,
            draw: 0,
            use_sim_time: true,
            lockstep: true,
            command_timeout: 5.0,
            discovery_settle: 2.5,
            record: None,
            on_controller_lost: OnLost::Stop,
            wait_for_control: 30.0,
            controller: "ground_control".to_string(),
            identity: NodeIdentity::new(NODE_NAME),
        }
    }

    /// The ROS parameters (name, type, default, range, read-only).
    pub const PARAMETERS: &'static [ParamSpec] = params::FLEET_SIM;
}

/// What a lockstep run does when its controller goes away (`kill -9`, a
/// crash): no command for two command timeouts in a row, or no writer left
/// on any cmd topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnLost {
    /// End the run, keeping the recording.
    Stop,
    /// Hold the fleet at the epoch reached (no epoch passes, nothing is
    /// recorded twice), publishing its states again every command timeout,
    /// until a controller (the same or a new one) commands it; the run is
    /// then bound to that controller.
    Hover,
}

impl OnLost {
    /// The parameter's value for it.
    pub fn name(self) -> &'static str {
        match self {
            OnLost::Stop => "stop",
            OnLost::Hover => "hover",
        }
    }

    /// `stop` or `hover`.
    pub fn parse(s: &str) -> Result<Self, RosError> {
        match s {
            "stop" => Ok(OnLost::Stop),
            "hover" => Ok(OnLost::Hover),
            other => Err(RosError::Setup(format!(
                "on_controller_lost must be `stop` or `hover`, got `{other}`"
            ))),
        }
    }
}

/// The node's parameters as declared at start-up.
fn declared(opts: &FleetSimOptions) -> Vec<Parameter> {
    let p = |name: &str, value: ParameterValue| Parameter {
        name: name.into(),
        value,
    };
    let record = opts.record.as_ref().map(|p| p.display().to_string());
    vec![
        p(
            fs::SCENARIO.name(),
            opts.scenario.display().to_string().to_parameter(),
        ),
        p(
            fs::DRAW.name(),
            (opts.draw.min(i64::MAX as u64) as i64).to_parameter(),
        ),
        p(fs::USE_SIM_TIME.name(), opts.use_sim_time.to_parameter()),
        p(fs::LOCKSTEP.name(), opts.lockstep.to_parameter()),
        p(
            fs::COMMAND_TIMEOUT.name(),
            opts.command_timeout.to_parameter(),
        ),
        p(
            fs::DISCOVERY_SETTLE.name(),
            opts.discovery_settle.to_parameter(),
        ),
        p(fs::RECORD.name(), record.unwrap_or_default().to_parameter()),
        p(
            fs::ON_CONTROLLER_LOST.name(),
            opts.on_controller_lost.name().to_string().to_parameter(),
        ),
        p(
            fs::CONTROLLER.name(),
            opts.controller.clone().to_parameter(),
        ),
    ]
}

/// A DDS participant: the 12-byte prefix of its writers' GIDs (one
/// ground_control writes every `/uavK/cmd` from one participant).
type Participant = [u8; 12];

/// One command as it arrived on UAV k's topic, with its writer, or why it
/// could not be read.
type Command = (usize, Result<(MoveCommand, WriterGid), ReadError>);

/// Why the run ended, or the error that ended it.
type Outcome = Result<String, RosError>;

/// One episode over DDS: the fleet, its recording and its clock.
struct Sim<'a> {
    ros: &'a RosNode,
    io: &'a Endpoints,
    fleet: Fleet,
    bag: Option<BagWriter>,
    opts: &'a FleetSimOptions,
    /// Epochs added to the fleet's on wall time (stamps start at the next
    /// whole epoch); 0 on simulated time.
    offset_epochs: u32,
    period: f64,
    /// The controller node's fully qualified name (`controller`).
    controller_node: String,
    /// Writers the graph has shown to be the controller node's.
    controller_writers: HashSet<WriterGid>,
    /// The controller this episode is bound to: the participant of the
    /// controller node whose command was the first one taken.
    controller: Option<Participant>,
    /// Commands from other participants ignored so far.
    strangers: u64,
    /// The participants whose commands were ignored (the first 64).
    ignored: HashSet<Participant>,
    /// Lockstep epochs in a row without a single command since the
    /// controller was bound.
    silent: u32,
    /// Holding the fleet for a lost controller (`on_controller_lost` hover).
    holding: bool,
    /// The run has ended (the last `/diagnostics` says so).
    ended: bool,
    /// Commands for this epoch from participants other than the controller.
    others: Vec<(WriterGid, usize, MoveCommand)>,
    /// When the node (its DDS participant) came up.
    started: Instant,
    /// The same, in ns since 1970, as its status writer announces it.
    started_ns: u128,
    /// When `/diagnostics` was last published.
    diagnosed: Option<Instant>,
}

impl Sim<'_> {
    /// The epoch as the wire shows it.
    fn ros_epoch(&self) -> u32 {
        self.fleet.epoch() + self.offset_epochs
    }

    fn stamp_ns(&self) -> u64 {
        u64::from(self.ros_epoch()) * (self.period * 1e9) as u64
    }

    /// Publishes `/clock`, every UAV's state and the status, and records
    /// them unless `again` (the epoch published once already: held for a
    /// lost controller, or resent while commands are missing). A resend
    /// leaves the altitudes out: `std_msgs/Float64` has no stamp, and one
    /// that came after ground_control's decision would count as the next
    /// epoch's.
    fn publish_epoch(&mut self, again: bool, resend: bool) -> Result<(), RosError> {
        let stamp_ns = self.stamp_ns();
        let stamp = Time::from_nanos(stamp_ns as i64);
        let mut m = self.fleet.messages();
        for h in m
            .poses
            .iter_mut()
            .map(|p| &mut p.header)
            .chain(m.batteries.iter_mut().map(|b| &mut b.header))
            .chain([&mut m.status.header, &mut m.users.header])
        {
            h.stamp = stamp;
        }
        m.clock.clock = stamp;
        m.status.epoch = self.ros_epoch();
        let (io, ros) = (self.io, self.ros);
        if let Some(c) = &io.clock {
            let _ = c.publish(m.clock);
            if let Some(b) = self.bag.as_mut().filter(|_| !again) {
                b.write_qos(&io.clock_name, &m.clock, stamp_ns, true)?;
            }
        }
        for (k, names) in io.topics.iter().enumerate() {
            let uav = &self.fleet.names()[k];
            let warn =
                |what: &str, e: String| ros.warn(&format!("cannot publish {uav}/{what}: {e}"));
            if let Err(e) = io.poses[k].publish(m.poses[k].clone()) {
                warn("pose", format!("{e:?}"));
            }
            if let Err(e) = io.batteries[k].publish(m.batteries[k].clone()) {
                warn("battery", format!("{e:?}"));
            }
            if !resend && let Err(e) = io.altitudes[k].publish(m.altitudes[k]) {
                warn("altitude", format!("{e:?}"));
            }
            if let Some(b) = self.bag.as_mut().filter(|_| !again) {
                b.write(&names.pose.to_string(), &m.poses[k], stamp_ns)?;
                b.write(&names.battery.to_string(), &m.batteries[k], stamp_ns)?;
                b.write(&names.altitude.to_string(), &m.altitudes[k], stamp_ns)?;
            }
        }
        // The users before the status: a controller that decides on the
        // status has them.
        if let Err(e) = io.users.publish(m.users.clone()) {
            ros.warn(&format!("cannot publish {}: {e:?}", io.users_name));
        }
        if let Some(b) = self.bag.as_mut().filter(|_| !again) {
            b.write(&io.users_name, &m.users, stamp_ns)?;
        }
        if let Err(e) = io.status.publish(m.status.clone()) {
            ros.warn(&format!("cannot publish {}: {e:?}", io.status_name));
        }
        self.diagnose();
        if let Some(b) = self.bag.as_mut().filter(|_| !again) {
            b.write(&io.status_name, &m.status, stamp_ns)?;
        }
        // Drawn once per epoch, after what a controller needs.
        if !resend {
            let markers = self.fleet.markers(m.status.header.clone());
            if let Err(e) = io.markers.publish(markers.clone()) {
                ros.warn(&format!("cannot publish {}: {e:?}", io.markers_name));
            }
            if let Some(b) = self.bag.as_mut().filter(|_| !again) {
                b.write(&io.markers_name, &markers, stamp_ns)?;
            }
        }
        Ok(())
    }

    /// How long to gather this epoch's commands: lockstep's command timeout
    /// (the parameter, as set now), or up to the next epoch of wall time.
    fn gather_time(&self, start: Instant) -> Duration {
        if self.opts.lockstep {
            let ct = fs::COMMAND_TIMEOUT
                .read(&self.ros.node)
                .filter(|&d| d >= 0.0)
                .unwrap_or(self.opts.command_timeout);
            Duration::from_secs_f64(ct)
        } else {
            let next = Duration::from_secs_f64(f64::from(self.fleet.epoch() + 1) * self.period);
            next.saturating_sub(start.elapsed())
        }
    }
}

/// Waits for the controller node's writers on every cmd topic before epoch
/// 0 (at most `wait_for_control` s), and then, in lockstep, until
/// `discovery_settle` s after the node started; `Some(why)` when a signal
/// came first.
///
/// The settling is for the readers that were on the graph before us: an
/// rclpy `echo` started first is matched by our writers 0.1 to 1.2 s after
/// we start (two clusters, about 0.75 s apart, whose cause we have not
/// found; RustDDS peers within 0.1 s), and a lockstep run reaches its last
/// epoch in well under a second. Without it such an echo lost the run's first epochs, or all of
/// them (docs/ros.md, "Discovery before the run").
async fn wait_for_control(
    sim: &Sim<'_>,
    signals: &mut ShutdownSignals,
) -> Result<Option<String>, RosError> {
    let (ros, io, opts, started) = (sim.ros, sim.io, sim.opts, sim.started);
    let wait = opts.wait_for_control;
    let t0 = Instant::now();
    // Give the spinner a moment to register our own readers and writers
    // (asked before that, ros2-client logs them as unknown).
    tokio::time::sleep(Duration::from_millis(100)).await;
    loop {
        if io.controlled(&ros.node)
            && io.controlled_by(
                &ros.node,
                &graph::writers_of(&ros.node, &sim.controller_node),
            )
        {
            // Let the other side finish matching our writers too.
            tokio::time::sleep(Duration::from_millis(300)).await;
            if opts.lockstep {
                let settle = Duration::from_secs_f64(opts.discovery_settle);
                let mut readers = io.state_readers(&ros.node);
                let mut last_match = started.elapsed();
                while started.elapsed() < settle {
                    tokio::select! {
                        _ = tokio::time::sleep(Duration::from_millis(10)) => {}
                        s = signals.recv() => return Ok(Some(s.to_string())),
                    }
                    let now = io.state_readers(&ros.node);
                    if now != readers {
                        (readers, last_match) = (now, started.elapsed());
                    }
                }
                ros.info(&format!(
                    "epoch 0 at {:.3} s: {readers} readers matched on the state topics, the last at {:.3} s",
                    started.elapsed().as_secs_f64(),
                    last_match.as_secs_f64()
                ));
            }
            return alone(sim).map(|()| None);
        }
        if t0.elapsed().as_secs_f64() > wait {
            ros.warn(&format!(
                "no writer of the node {} on every /uavK/cmd after {wait} s ({} writers of other participants there); starting anyway",
                sim.controller_node,
                io.cmds.iter().map(|c| c.get_publisher_count(&ros.node)).sum::<usize>()
            ));
            return alone(sim).map(|()| None);
        }
        tokio::select! {
            _ = tokio::time::sleep(Duration::from_millis(20)) => {}
            s = signals.recv() => return Ok(Some(s.to_string())),
        }
    }
}

/// Runs the episode to its end (or a signal): publish, gather, step.
async fn episode(sim: &mut Sim<'_>, signals: &mut ShutdownSignals) -> Outcome {
    if let Some(why) = wait_for_control(sim, signals).await? {
        return Ok(why);
    }
    let mut inputs = sim.io.commands();
    let start = Instant::now();
    loop {
        sim.publish_epoch(sim.holding, false)?;
        if sim.fleet.is_done() {
            return Ok("end of episode".to_string());
        }
        let deadline = tokio::time::Instant::now() + sim.gather_time(start);
        let lost = match gather(sim, &mut inputs, deadline, signals).await? {
            Gathered::Lost(lost) => lost,
            Gathered::Signalled(why) => return Ok(why),
        };
        match sim.settle(lost)? {
            Next::Step => sim.step()?,
            Next::Wait => {}
        }
    }
}

/// How an epoch's gathering of commands ended.
enum Gathered {
    /// Every command in, or the deadline passed (with why the controller is
    /// lost, when no writer is left).
    Lost(Option<String>),
    /// A shutdown signal.
    Signalled(String),
}

/// In lockstep, how long the epoch's states wait for every command before
/// they are published again (not recorded again; the altitudes, unstamped,
/// not at all). ground_control reads them
/// best effort, so one lost sample would otherwise cost the epoch a
/// decision on its timeout (2 s by default) without that UAV. Secured, the
/// first samples can also come before the reader holds the writer's keys.
const RESEND_AFTER: Duration = Duration::from_millis(500);

/// Takes this epoch's commands until every UAV has one (lockstep) or the
/// deadline passes; in lockstep, publishes the epoch's states again every
/// [`RESEND_AFTER`] while commands are missing.
async fn gather(
    sim: &mut Sim<'_>,
    inputs: &mut SelectAll<BoxStream<'_, Command>>,
    deadline: tokio::time::Instant,
    signals: &mut ShutdownSignals,
) -> Result<Gathered, RosError> {
    let now = sim.ros_epoch();
    let mut resend =
        tokio::time::interval_at(tokio::time::Instant::now() + RESEND_AFTER, RESEND_AFTER);
    let second = Duration::from_secs(1);
    let mut diagnose = tokio::time::interval_at(tokio::time::Instant::now() + second, second);
    loop {
        if sim.opts.lockstep && sim.fleet.all_commanded() {
            return Ok(Gathered::Lost(None));
        }
        tokio::select! {
            _ = resend.tick(), if sim.opts.lockstep => sim.publish_epoch(true, true)?,
            _ = diagnose.tick() => sim.diagnose(),
            got = inputs.next() => match got {
                None => return Ok(Gathered::Lost(None)),
                Some((k, Err(e))) => {
                    let uav = &sim.fleet.names()[k];
                    sim.ros.warn(&format!("unreadable {uav}/cmd dropped: {e}"));
                }
                Some((k, Ok((cmd, from)))) => sim.on_command(k, cmd, from)?,
            },
            _ = tokio::time::sleep_until(deadline) => {
                if sim.opts.lockstep && !sim.holding {
                    if sim.io.abandoned(&sim.ros.node) {
                        return Ok(Gathered::Lost(Some(format!(
                            "epoch {now}: no controller publishes on any /uavK/cmd any more"
                        ))));
                    }
                    sim.ros.warn(&format!(
                        "epoch {now}: no command from every UAV within the command timeout; the rest hover"
                    ));
                }
                return Ok(Gathered::Lost(None));
            }
            s = signals.recv() => return Ok(Gathered::Signalled(s.to_string())),
        }
    }
}

/// What follows an epoch's gathering.
enum Next {
    /// Step the fleet to the next epoch.
    Step,
    /// Hold it at this one (a lost controller, `hover`).
    Wait,
}

impl Sim<'_> {
    /// After an epoch's commands: whether the run steps or holds, given
    /// why the controller is lost (if it is) — a controller that sent
    /// nothing for two whole command timeouts is gone too (killed: DDS
    /// still lists its writers until their lease ends), so the run stops
    /// or holds rather than hovering on timeout after timeout.
    fn settle(&mut self, mut lost: Option<String>) -> Result<Next, RosError> {
        let now = self.ros_epoch();
        // Commands held from a writer the graph did not name yet: taken if
        // the controller's after all.
        if self.controller.is_none() && !self.others.is_empty() && self.take_over()? {
            self.ros.info(&format!(
                "epoch {now}: the controller {} is named on the graph now; its commands are taken",
                self.controller_node
            ));
        }
        if self.holding {
            if !self.fleet.any_commanded() {
                return Ok(Next::Wait);
            }
            self.holding = false;
            self.ros.info(&format!(
                "epoch {now}: a controller commands the fleet again; the run goes on"
            ));
        }
        if self.opts.lockstep && self.controller.is_some() && lost.is_none() {
            self.silent = if self.fleet.any_commanded() {
                0
            } else {
                self.silent + 1
            };
            if self.silent >= 2 {
                lost = Some(format!(
                    "epochs {}..{now}: not one command from the controller: it is gone",
                    now - 1
                ));
            }
        }
        match lost {
            Some(why) => self.on_lost(&why),
            None => Ok(Next::Step),
        }
    }

    /// The controller is lost (`why`): stop, or (`hover`) forget its DDS
    /// participant and let a new controller that already commanded this
    /// epoch take over, else hold the fleet.
    fn on_lost(&mut self, why: &str) -> Result<Next, RosError> {
        let now = self.ros_epoch();
        if self.opts.on_controller_lost == OnLost::Stop {
            if let Some(b) = self.bag.as_mut() {
                b.checkpoint()?;
            }
            return Err(RosError::Stopped(format!("{why}; stopping")));
        }
        // Gone: forget it now rather than keep it matched until its lease
        // ends (it would cost memory per restart, and traffic to it).
        if let Some(old) = self.controller.take() {
            self.ros.forget_participant(old);
        }
        self.silent = 0;
        if self.take_over()? {
            self.ros.warn(&format!(
                "{why}; the controller {} takes over at epoch {now}",
                self.controller.as_ref().map(|p| hex(p)).unwrap_or_default()
            ));
            return Ok(Next::Step);
        }
        self.ros.warn(&format!(
            "{why}; holding the fleet at epoch {now} (hover) until a controller commands it"
        ));
        if let Some(b) = self.bag.as_mut() {
            b.checkpoint()?;
        }
        self.holding = true;
        Ok(Next::Wait)
    }

    /// Closes the epoch in the recording (whole from here, whatever crash
    /// follows) and steps the fleet.
    fn step(&mut self) -> Result<(), RosError> {
        if let Some(b) = self.bag.as_mut() {
            b.checkpoint()?;
        }
        self.others.clear();
        for c in self.fleet.step() {
            self.ros.info(&format!(
                "epoch {}: {} is now {}",
                c.epoch + self.offset_epochs,
                c.uav,
                c.status
            ));
        }
        Ok(())
    }
}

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
    ros.info(&format!(
        "scenario {}{} ({} UAVs, {} users), {}, {}",
        scenario.name(),
        if opts.draw == 0 {
            String::new()
        } else {
            format!(", draw {}", opts.draw)
        },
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
    // The run's last word on /diagnostics, however short it was: it says
    // the run has ended, so a controller need not wait for DDS to see this
    // fleet leave before the next one binds.
    sim.ended = true;
    sim.diagnose_now();
    // The recording is finished whatever ended the run.
    let finished = match sim.bag.take() {
        Some(b) => {
            let n = b.message_count();
            b.finish().map(|dir| {
                ros.info(&format!("recorded {n} messages to {}", dir.display()));
            })
        }
        None => Ok(()),
    };
    let (epoch, summary) = (sim.fleet.epoch(), sim.fleet.summary().clone());
    let outcome = outcome.and_then(|why| finished.map(|()| why).map_err(RosError::from));
    match &outcome {
        Ok(why) => ros.summary(&format!(
            "stopped ({why}) at epoch {epoch}: SC {:.0}",
            summary.score
        )),
        Err(e) => ros.error(&e.to_string()),
    }
    drop(io);
    ros.shutdown();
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
