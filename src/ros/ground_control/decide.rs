//! ground_control's epoch logic, free of DDS: it holds each UAV's newest good
//! state, says when an epoch can be decided (docs/ros.md),
//! and turns the policy's moves into one command per UAV. The node
//! (`ground_control.rs`) only feeds it messages and publishes what it returns.

use crate::control::guard::{GuardConfig, GuardCore};
use crate::control::schedule::{Member, Runner, Seen};
use crate::control::trained::PolicyController;
use crate::env::{Move, Status, shorten_to_area};
use crate::model::Point;
use crate::policy::{PolicyError, Schedule};

use crate::ros::error::{ArgsError, RosError};
use crate::ros::msg::{Header, MoveCommand, Time};

/// The epoch of a stamp `s` seconds with epochs of `period` s:
/// floor(s / T + 1e-6) (docs/ros.md).
pub fn epoch_of(s: f64, period: f64) -> u32 {
    let e = (s / period + 1e-6).floor();
    if e.is_finite() && e >= 0.0 {
        e.min(f64::from(u32::MAX)) as u32
    } else {
        0
    }
}

/// ground_control's settings (its ROS parameters, in model units).
#[derive(Debug, Clone, PartialEq)]
pub struct DeciderConfig {
    /// The UAV names, policy order.
    pub uavs: Vec<String>,
    /// Epoch period T, s.
    pub epoch_period: f64,
    /// E_cap, unit·s: battery percentage × E_cap = E.
    pub battery_capacity: f64,
    /// Epochs without a good state after which a UAV is stale (hovers).
    pub stale_after: u32,
    /// Metres per unit.
    pub unit_m: f64,
    /// Area side L, units.
    pub area_side: f64,
    /// Highest altitude accepted, units (above: out of range).
    pub max_altitude: f64,
    /// Serving altitude H, units: a UAV there serves.
    pub altitude: f64,
    /// Ground altitude h_min, units: a UAV there has not launched.
    pub h_min: f64,
    /// E_Thre, unit·s: a UAV at or below it has quit.
    pub e_thre: f64,
    /// The epoch counted as the policy's t = 0; `None`: the run's first
    /// epoch heard.
    pub epoch_origin: Option<u32>,
    /// The runtime guard (docs/model.md): passive reaction takes over when
    /// the policy's moves predict fewer served users; `None`: no guard.
    pub guard: Option<GuardConfig>,
}

impl DeciderConfig {
    /// The model constants a residual policy's base plans with: the model's
    /// defaults with this node's area, altitudes, battery and epoch.
    pub fn params(&self, d_max: f64) -> crate::model::Params {
        crate::model::Params {
            unit_m: self.unit_m,
            area_side: self.area_side,
            altitude: self.altitude,
            h_min: self.h_min,
            e_thre: self.e_thre,
            e_cap: self.battery_capacity,
            slot_s: self.epoch_period,
            d_max,
            ..crate::model::Params::default()
        }
    }

    /// docs/ros.md's defaults for the UAVs `uavs` in docs/model.md's area: T = 10 s,
    /// E_cap = 2000 unit·s, stale after 3 epochs, altitudes up to 2H.
    pub fn defaults(uavs: Vec<String>) -> Self {
        let p = crate::model::Params::default();
        Self {
            uavs,
            epoch_period: p.slot_s,
            battery_capacity: p.e_cap,
            stale_after: 3,
            unit_m: p.unit_m,
            area_side: p.area_side,
            max_altitude: 2.0 * p.altitude,
            altitude: p.altitude,
            h_min: p.h_min,
            e_thre: p.e_thre,
            epoch_origin: None,
            guard: None,
        }
    }
}

/// One reading from a UAV topic, as it arrived (metres, fraction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reading {
    /// `/uavK/pose`: position, metres.
    Pose {
        /// East, m.
        x: f64,
        /// North, m.
        y: f64,
        /// Up, m.
        z: f64,
    },
    /// `/uavK/battery`: `percentage`.
    Battery {
        /// E / E_cap.
        percentage: f32,
    },
    /// `/uavK/altitude`, metres.
    Altitude {
        /// Metres above ground.
        metres: f64,
    },
}

impl Reading {
    fn kind(&self) -> usize {
        match self {
            Reading::Pose { .. } => 0,
            Reading::Battery { .. } => 1,
            Reading::Altitude { .. } => 2,
        }
    }

    fn topic(&self) -> &'static str {
        ["pose", "battery", "altitude"][self.kind()]
    }
}

/// What ingesting a reading did.
#[derive(Debug, Clone, PartialEq)]
pub enum Ingest {
    /// Stored; it is stamped in this epoch.
    Stored(u32),
    /// Older than what is held for that topic; ignored.
    Old,
}

#[derive(Debug, Clone, Copy, Default)]
struct Held {
    /// (epoch, value) of the newest good reading per topic: x|y, E, H.
    pose: Option<(u32, Point)>,
    energy: Option<(u32, f64)>,
    altitude: Option<(u32, f64)>,
    stamp_ns: [i64; 3],
}

impl Held {
    fn newest_epoch(&self) -> Option<u32> {
        [
            self.pose.map(|p| p.0),
            self.energy.map(|p| p.0),
            self.altitude.map(|p| p.0),
        ]
        .into_iter()
        .flatten()
        .max()
    }

    fn complete_in(&self, epoch: u32) -> bool {
        self.pose.is_some_and(|p| p.0 == epoch)
            && self.energy.is_some_and(|p| p.0 == epoch)
            && self.altitude.is_some_and(|p| p.0 == epoch)
    }
}

/// The decision of one epoch.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// The epoch decided.
    pub epoch: u32,
    /// One command per UAV, config order.
    pub commands: Vec<MoveCommand>,
    /// The UAVs commanded to hover because they are stale.
    pub stale: Vec<usize>,
    /// The UAVs whose command was shortened at the area's edge.
    pub shortened: Vec<usize>,
    /// A schedule's stage that starts deciding at this epoch: its number
    /// (1-based), its policy file and the UAV in each of its slots.
    pub switched: Option<(usize, String, Vec<String>)>,
    /// What the schedule warns about at this epoch (a stage that cannot
    /// start).
    pub warnings: Vec<String>,
}

/// One UAV as ground_control knows it ([`Decider::health`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UavHealth {
    /// No good state for `stale_after` epochs: it is commanded to hover.
    pub stale: bool,
    /// The epoch of its newest good reading, if any.
    pub last_epoch: Option<u32>,
    /// Its battery E (unit·s), from the newest good `BatteryState`.
    pub energy: Option<f64>,
    /// Its status (the fleet's lineup, or read from its state).
    pub status: Status,
}

/// ground_control's state between messages.
#[derive(Debug, Clone)]
pub struct Decider {
    config: DeciderConfig,
    runner: Runner,
    held: Vec<Held>,
    /// Each UAV's status from `/fleet/status`, and its epoch.
    lineup: Option<(u32, Vec<Status>)>,
    /// The UAVs whose battery was seen at or below E_Thre (a quit is final).
    quit: Vec<bool>,
    /// The epoch of the first good reading from anyone (staleness counts
    /// from it for a UAV never heard).
    start: Option<u32>,
    /// The newest epoch decided.
    decided: Option<u32>,
    /// The epochs (first, last) of the readings in a row stamped back in
    /// time (see [`Decider::back_in_time`]).
    back: Option<(u32, u32)>,
    /// The newest users heard on `/users` (epoch, units).
    users: Option<(u32, Vec<Point>)>,
    /// Whether "no users heard" was said this run.
    said_no_users: bool,
    /// The runtime guard, when configured.
    guard: Option<GuardCore>,
}

/// What a reading's epoch means against the epochs decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Back {
    /// Not back in time: take it.
    No,
    /// Back in time, but not yet `stale_after` epochs in a row: drop it.
    Dropped,
    /// Back in time for `stale_after` epochs in a row: a restarted run.
    Restart,
}

/// A reading refused as bad: the warning to log, naming the UAV and topic.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct BadReading {
    /// `dropped uavK/topic: why`.
    pub message: String,
}

/// A setting that must be a finite number > 0 (`epoch_period` in s,
/// `battery_capacity` in unit·s).
fn check_positive(name: &str, unit: &str, v: f64) -> Result<(), ArgsError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ArgsError::new(
            name,
            format!("{name} must be > 0 {unit}, got {v}"),
        ))
    }
}

fn check_epoch_period(t: f64) -> Result<(), ArgsError> {
    check_positive("epoch_period", "s", t)
}

fn check_battery_capacity(e: f64) -> Result<(), ArgsError> {
    check_positive("battery_capacity", "unit·s", e)
}

impl Decider {
    /// A decider for a fleet running `controller`; the policy must already
    /// fit the fleet (`uavs.len()` = its UAV count).
    pub fn new(config: DeciderConfig, controller: PolicyController) -> Result<Self, RosError> {
        let policy = controller.policy();
        let n = policy.meta.scenario.uavs;
        if config.uavs.len() != n {
            return Err(PolicyError::new(
                policy.path.display(),
                format!(
                    "the policy drives {n} UAVs but the fleet has {} ({})",
                    config.uavs.len(),
                    config.uavs.join(", ")
                ),
            )
            .into());
        }
        let runner = Runner::single(policy.clone(), config.uavs.clone());
        Self::with_runner(config, runner)
    }

    /// A decider for a fleet running `schedule`; the schedule must already
    /// fit the fleet (checked against its scenario).
    pub fn scheduled(config: DeciderConfig, schedule: &Schedule) -> Result<Self, RosError> {
        let runner = Runner::new(schedule, config.uavs.clone());
        Self::with_runner(config, runner)
    }

    fn with_runner(config: DeciderConfig, runner: Runner) -> Result<Self, RosError> {
        check_epoch_period(config.epoch_period)?;
        check_battery_capacity(config.battery_capacity)?;
        let n = config.uavs.len();
        let guard = config.guard.map(GuardCore::new);
        Ok(Self {
            guard,
            held: vec![Held::default(); n],
            quit: vec![false; n],
            lineup: None,
            config,
            runner,
            start: None,
            decided: None,
            back: None,
            users: None,
            said_no_users: false,
        })
    }

    /// Takes `/fleet/status`'s lineup for `epoch` (`uav_status`, fleet
    /// order); it drives a schedule's stage switches when it is there. A
    /// lineup of another length or with an unknown status is ignored.
    pub fn set_lineup(&mut self, epoch: u32, status: &[u8]) {
        let parsed: Option<Vec<Status>> = status.iter().map(|&s| Status::from_code(s)).collect();
        if let Some(st) = parsed.filter(|st| st.len() == self.config.uavs.len()) {
            self.lineup = Some((epoch, st));
        }
    }

    /// UAV `i`'s status at `epoch`: the lineup's for that epoch when it came,
    /// else read from its state (a battery at or below E_Thre has quit, a
    /// UAV at H serves, one above the ground climbs, else it waits).
    fn status(&self, i: usize, epoch: u32) -> Status {
        if let Some((e, st)) = &self.lineup
            && *e == epoch
        {
            return st[i];
        }
        let c = &self.config;
        let alt = self.held[i].altitude.map_or(c.altitude, |a| a.1);
        if self.quit[i] {
            Status::Quit
        } else if alt >= c.altitude - 1e-9 {
            Status::Serving
        } else if alt > c.h_min + 1e-9 {
            Status::Ascending
        } else {
            Status::Waiting
        }
    }

    /// What ground_control knows of UAV `uav` at `epoch` (for
    /// `/diagnostics`): stale or not, its newest good reading's epoch, its
    /// battery and its status.
    pub fn health(&self, uav: usize, epoch: u32) -> UavHealth {
        let held = &self.held[uav];
        UavHealth {
            stale: self.is_stale(uav, epoch),
            last_epoch: held.newest_epoch(),
            energy: held.energy.map(|e| e.1),
            status: self.status(uav, epoch),
        }
    }

    /// Whether the runtime guard has handed the fleet to passive reaction
    /// (`None`: no guard).
    pub fn guard_in_charge(&self) -> Option<bool> {
        self.guard.as_ref().map(GuardCore::passive_in_charge)
    }

    /// The settings.
    pub fn config(&self) -> &DeciderConfig {
        &self.config
    }

    /// Changes the epoch period, E_cap or stale_after at run time (the
    /// parameter services); invalid values are refused with the reason.
    pub fn set_epoch_period(&mut self, t: f64) -> Result<(), ArgsError> {
        check_epoch_period(t)?;
        self.config.epoch_period = t;
        Ok(())
    }

    /// See [`Decider::set_epoch_period`].
    pub fn set_stale_after(&mut self, n: u32) {
        self.config.stale_after = n;
    }

    /// See [`Decider::set_epoch_period`].
    pub fn set_battery_capacity(&mut self, e: f64) -> Result<(), ArgsError> {
        check_battery_capacity(e)?;
        self.config.battery_capacity = e;
        Ok(())
    }

    /// Forgets every state and decision (time went backwards: a new run).
    pub fn restart(&mut self) {
        self.held.iter_mut().for_each(|h| *h = Held::default());
        self.quit.iter_mut().for_each(|q| *q = false);
        self.lineup = None;
        self.runner.reset();
        self.start = None;
        self.decided = None;
        self.back = None;
        self.users = None;
        self.said_no_users = false;
        if let Some(g) = self.guard.as_mut() {
            g.reset();
        }
    }

    /// The longest move the policy (any stage's) commands, units.
    pub fn policy_d_max(&self) -> f64 {
        self.runner
            .stages()
            .iter()
            .map(|s| s.policy.meta.action.d_max)
            .fold(0.0, f64::max)
    }

    /// Whether the policy reads the users (a residual policy): its epochs
    /// wait for `/users` too.
    pub fn needs_users(&self) -> bool {
        self.runner.needs_users() || self.guard.is_some()
    }

    /// Takes the users of `epoch` from `/users` (metres, in the `map`
    /// frame); older than those held: ignored. A non-finite position drops
    /// the message (returns false).
    pub fn set_users(&mut self, epoch: u32, metres: &[(f64, f64)]) -> bool {
        if metres
            .iter()
            .any(|(x, y)| !(x.is_finite() && y.is_finite()))
        {
            return false;
        }
        if self.users.as_ref().is_some_and(|(e, _)| *e > epoch) {
            return true;
        }
        let u = self.config.unit_m;
        let pts = metres
            .iter()
            .map(|&(x, y)| Point::new(x / u, y / u))
            .collect();
        self.users = Some((epoch, pts));
        true
    }

    /// Whether a reading stamped in `epoch` means time went backwards: more
    /// than `stale_after` epochs before the newest epoch decided.
    pub fn is_time_jump_back(&self, epoch: u32) -> bool {
        self.decided
            .is_some_and(|d| epoch.saturating_add(self.config.stale_after.max(1)) < d)
    }

    /// Sorts a reading stamped in `epoch`: one back in time (more than
    /// `stale_after` epochs before the newest decided) is dropped, unless
    /// such readings come `stale_after` epochs in a row (a restarted run:
    /// each epoch the one before or after the last); any other reading
    /// breaks the row. A single stream going backwards (a broken clock, a
    /// forged stamp) therefore never restarts a run that goes on.
    pub fn back_in_time(&mut self, epoch: u32) -> Back {
        if !self.is_time_jump_back(epoch) {
            self.back = None;
            return Back::No;
        }
        let run = match self.back {
            Some((first, last)) if epoch.abs_diff(last) <= 1 => (first.min(epoch), last.max(epoch)),
            _ => (epoch, epoch),
        };
        self.back = Some(run);
        if run.1 - run.0 + 1 >= self.config.stale_after.max(1) {
            Back::Restart
        } else {
            Back::Dropped
        }
    }

    /// The newest epoch decided.
    pub fn decided(&self) -> Option<u32> {
        self.decided
    }

    /// The epoch of a stamp.
    pub fn epoch_of(&self, stamp: Time) -> Option<u32> {
        stamp
            .to_secs()
            .map(|s| epoch_of(s, self.config.epoch_period))
    }

    /// Takes one reading of UAV `uav` stamped `stamp`. A reading that is
    /// NaN, infinite or out of range (or has a bad stamp) is refused with the
    /// warning to log; the UAV keeps its last good state.
    ///
    /// `std_msgs/Float64` has no header, so an altitude comes with `None`:
    /// it counts for the epoch being gathered, the newer of the UAV's newest
    /// stamped state and the epoch after the last one decided.
    pub fn ingest(
        &mut self,
        uav: usize,
        stamp: Option<Time>,
        reading: Reading,
    ) -> Result<Ingest, BadReading> {
        let c = &self.config;
        let name = c
            .uavs
            .get(uav)
            .cloned()
            .unwrap_or_else(|| format!("#{uav}"));
        let bad = |what: String| BadReading {
            message: format!("dropped {name}/{}: {what}", reading.topic()),
        };
        if uav >= self.held.len() {
            return Err(bad("no such UAV".into()));
        }
        let (epoch, ns) = match stamp {
            Some(stamp) => {
                let secs = stamp
                    .to_secs()
                    .ok_or_else(|| bad(format!("stamp nanosec {} out of range", stamp.nanosec)))?;
                if secs < 0.0 {
                    return Err(bad(format!("negative stamp {secs} s")));
                }
                (epoch_of(secs, c.epoch_period), stamp.to_nanos())
            }
            None => {
                let next = self.decided.map_or(0, |d| d.saturating_add(1));
                let newest = self.held[uav].newest_epoch().unwrap_or(0);
                (next.max(newest).max(self.start.unwrap_or(0)), i64::MIN)
            }
        };
        let side_m = c.area_side * c.unit_m;
        let tol = 1e-6 * c.unit_m;
        let in_range = |v: f64, lo: f64, hi: f64| v.is_finite() && v >= lo - tol && v <= hi + tol;
        let max_alt_m = c.max_altitude * c.unit_m;
        let held = &mut self.held[uav];
        let k = reading.kind();
        let fresh = (ns == i64::MIN || ns >= held.stamp_ns[k])
            && match k {
                0 => held.pose.is_none_or(|p| p.0 <= epoch),
                1 => held.energy.is_none_or(|p| p.0 <= epoch),
                _ => held.altitude.is_none_or(|p| p.0 <= epoch),
            };
        match reading {
            Reading::Pose { x, y, z } => {
                if !in_range(x, 0.0, side_m) || !in_range(y, 0.0, side_m) {
                    return Err(bad(format!(
                        "position ({x}, {y}) m is not inside [0, {side_m}]²"
                    )));
                }
                if !in_range(z, 0.0, max_alt_m) {
                    return Err(bad(format!("z = {z} m is not in [0, {max_alt_m}]")));
                }
                if !fresh {
                    return Ok(Ingest::Old);
                }
                let p = Point::new(
                    (x / c.unit_m).clamp(0.0, c.area_side),
                    (y / c.unit_m).clamp(0.0, c.area_side),
                );
                held.pose = Some((epoch, p));
            }
            Reading::Battery { percentage } => {
                let p = f64::from(percentage);
                if !(p.is_finite() && (0.0..=1.0).contains(&p)) {
                    return Err(bad(format!("percentage {percentage} is not in [0, 1]")));
                }
                if !fresh {
                    return Ok(Ingest::Old);
                }
                let e = p * c.battery_capacity;
                held.energy = Some((epoch, e));
                // The percentage is an f32: allow its rounding at E_Thre.
                if e <= c.e_thre + f64::from(f32::EPSILON) * c.battery_capacity {
                    self.quit[uav] = true;
                }
            }
            Reading::Altitude { metres } => {
                if !in_range(metres, 0.0, max_alt_m) {
                    return Err(bad(format!(
                        "altitude {metres} m is not in [0, {max_alt_m}]"
                    )));
                }
                if !fresh {
                    return Ok(Ingest::Old);
                }
                held.altitude = Some((epoch, (metres / c.unit_m).max(0.0)));
            }
        }
        if ns != i64::MIN {
            held.stamp_ns[k] = ns;
        }
        self.start = Some(self.start.map_or(epoch, |s| s.min(epoch)));
        Ok(Ingest::Stored(epoch))
    }

    /// Whether UAV `uav` is stale at `epoch`: no good state for
    /// `stale_after` epochs (counted from the first reading of the run for
    /// a UAV never heard).
    pub fn is_stale(&self, uav: usize, epoch: u32) -> bool {
        let last = self.held[uav].newest_epoch().or(self.start);
        match last {
            Some(l) => epoch.saturating_sub(l) >= self.config.stale_after.max(1),
            None => true,
        }
    }

    /// Whether `epoch` can be decided now: not decided yet, and every UAV
    /// that is not stale holds pose, battery and altitude stamped in it.
    pub fn ready(&self, epoch: u32) -> bool {
        if self.decided.is_some_and(|d| d >= epoch) {
            return false;
        }
        // A policy that reads the users reads the statuses too (a UAV that
        // launched this epoch is still at the ground altitude, and only
        // /fleet/status says it climbs): it waits for both of the epoch.
        if self.needs_users()
            && (self.users.as_ref().is_none_or(|(e, _)| *e != epoch)
                || self.lineup.as_ref().is_none_or(|(e, _)| *e != epoch))
        {
            return false;
        }
        let mut any = false;
        for (i, h) in self.held.iter().enumerate() {
            if self.is_stale(i, epoch) {
                continue;
            }
            if !h.complete_in(epoch) {
                return false;
            }
            any = true;
        }
        any
    }

    /// Decides `epoch` as a hover of every UAV (a deactivated controller):
    /// `None` when `epoch` (or a later one) was decided already.
    pub fn hover(&mut self, epoch: u32) -> Option<Decision> {
        if self.decided.is_some_and(|d| d >= epoch) {
            return None;
        }
        self.decided = Some(epoch);
        let stamp = Time::from_secs(f64::from(epoch) * self.config.epoch_period);
        let commands = (0..self.held.len())
            .map(|_| MoveCommand {
                header: Header::map(stamp),
                epoch,
                direction: Move::HOVER.direction,
                distance: 0.0,
            })
            .collect();
        Some(Decision {
            epoch,
            commands,
            stale: Vec::new(),
            shortened: Vec::new(),
            switched: None,
            warnings: Vec::new(),
        })
    }

    /// Decides `epoch` with the newest states held: runs the actor, shortens
    /// moves at the edge, hovers stale UAVs. `None` when `epoch` (or a later
    /// one) was decided already: one command per UAV per epoch.
    pub fn decide(&mut self, epoch: u32) -> Option<Decision> {
        if self.decided.is_some_and(|d| d >= epoch) {
            return None;
        }
        self.decided = Some(epoch);
        let centre = Point::new(self.config.area_side / 2.0, self.config.area_side / 2.0);
        let positions: Vec<Point> = self
            .held
            .iter()
            .map(|h| h.pose.map_or(centre, |p| p.1))
            .collect();
        let members: Vec<Member> = (0..self.held.len())
            .map(|i| Member {
                pos: positions[i],
                energy: self.held[i].energy.map_or(0.0, |e| e.1),
                altitude: self.held[i].altitude.map_or(0.0, |a| a.1),
                status: self.status(i, epoch),
            })
            .collect();
        let before = self.runner.switches().len();
        // Decoded by the runner, shortened here, so that every move is
        // shortened at the edge (docs/ros.md) whatever the policy's edge rule.
        // The policy's clock starts at the run's first epoch: with wall-clock
        // stamps the epoch itself is about 1.7e8, which no time-aware policy
        // was trained on.
        let origin = self.config.epoch_origin.or(self.start).unwrap_or(0);
        let t = epoch.saturating_sub(origin);
        let d_max = self.runner.policy().meta.action.d_max;
        let mut no_users = None;
        let mut guard_notes = Vec::new();
        let moves = match &self.users {
            None if self.runner.needs_users() => {
                if !self.said_no_users {
                    self.said_no_users = true;
                    no_users = Some(format!(
                        "epoch {epoch}: no users heard on /users; the policy needs them: every UAV hovers until they come"
                    ));
                }
                vec![Move::HOVER; members.len()]
            }
            users => {
                let params = self.config.params(d_max);
                if let Some((_, u)) = users {
                    self.runner.see(u, &params);
                }
                let mine = self.runner.moves(t, &members);
                match (self.guard.as_mut(), users) {
                    (Some(g), Some((_, u))) => {
                        let before = g.switches().len();
                        let layout = self.runner.policy().meta.scenario.layout;
                        let seen = Seen::of(&members, u, params, layout, "ground_control");
                        // Shortened first, as every controller's moves are
                        // in-process, so that the guard judges what is sent.
                        let side = self.config.area_side;
                        let mine = mine
                            .iter()
                            .zip(&members)
                            .map(|(m, u)| shorten_to_area(u.pos, m.sanitized(d_max), side))
                            .collect();
                        let moves = g.choose(&seen.view(t), mine);
                        for w in &g.switches()[before..] {
                            guard_notes.push(match w.reason {
                                Some(r) => format!(
                                    "epoch {epoch}: the guard hands the fleet to passive reaction ({r:?}: the policy's moves predict {} served, passive's {})",
                                    w.predicted.0, w.predicted.1
                                ),
                                None => format!(
                                    "epoch {epoch}: the lineup changed; the guard hands the fleet back to the policy"
                                ),
                            });
                        }
                        moves
                    }
                    (Some(_), None) => {
                        if !self.said_no_users {
                            self.said_no_users = true;
                            no_users = Some(format!(
                                "epoch {epoch}: no users heard on /users; the guard needs them: the policy runs unguarded until they come"
                            ));
                        }
                        mine
                    }
                    _ => mine,
                }
            }
        };
        let switched = self.runner.switches()[before..].last().map(|w| {
            let stage = &self.runner.stages()[w.stage];
            let slots = w
                .slots
                .iter()
                .map(|&i| self.config.uavs[i].clone())
                .collect();
            (w.stage + 1, stage.label(), slots)
        });
        let mut warnings = self.runner.take_warnings();
        warnings.extend(no_users);
        warnings.extend(guard_notes);
        let c = &self.config;
        let stamp = Time::from_secs(f64::from(epoch) * c.epoch_period);
        let mut out = Decision {
            epoch,
            commands: Vec::with_capacity(moves.len()),
            stale: Vec::new(),
            shortened: Vec::new(),
            switched,
            warnings,
        };
        for (i, m) in moves.iter().enumerate() {
            let m = if self.held[i].newest_epoch().or(self.start).is_none()
                || self.is_stale(i, epoch)
            {
                out.stale.push(i);
                Move::HOVER
            } else {
                let safe = m.sanitized(d_max);
                let short = shorten_to_area(positions[i], safe, c.area_side);
                if short.distance < safe.distance - 1e-12 {
                    out.shortened.push(i);
                }
                short
            };
            out.commands.push(MoveCommand {
                header: Header::map(stamp),
                epoch,
                direction: m.direction,
                distance: m.distance * c.unit_m,
            });
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epochs_of_stamps() {
        assert_eq!(epoch_of(0.0, 10.0), 0);
        assert_eq!(epoch_of(9.999_999_99, 10.0), 1); // within 1e-6 of the boundary
        assert_eq!(epoch_of(9.9, 10.0), 0);
        assert_eq!(epoch_of(20.0, 10.0), 2);
        assert_eq!(epoch_of(f64::NAN, 10.0), 0);
    }
}
