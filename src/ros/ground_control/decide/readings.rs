//! What ground_control reads of each UAV: a reading as it arrived, what is
//! held of it, and how a reading is taken or refused (NaN, out of range,
//! back in time).

use super::{Decider, epoch_of};
use crate::env::Status;
use crate::model::Point;
use crate::ros::msg::Time;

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
    pub(super) fn kind(&self) -> usize {
        match self {
            Reading::Pose { .. } => 0,
            Reading::Battery { .. } => 1,
            Reading::Altitude { .. } => 2,
        }
    }

    pub(super) fn topic(&self) -> &'static str {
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
pub(super) struct Held {
    /// (epoch, value) of the newest good reading per topic: x|y, E, H.
    pub(super) pose: Option<(u32, Point)>,
    pub(super) energy: Option<(u32, f64)>,
    pub(super) altitude: Option<(u32, f64)>,
    pub(super) stamp_ns: [i64; 3],
}

impl Held {
    pub(super) fn newest_epoch(&self) -> Option<u32> {
        [
            self.pose.map(|p| p.0),
            self.energy.map(|p| p.0),
            self.altitude.map(|p| p.0),
        ]
        .into_iter()
        .flatten()
        .max()
    }

    pub(super) fn complete_in(&self, epoch: u32) -> bool {
        self.pose.is_some_and(|p| p.0 == epoch)
            && self.energy.is_some_and(|p| p.0 == epoch)
            && self.altitude.is_some_and(|p| p.0 == epoch)
    }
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

impl Decider {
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
        let (epoch, ns) = self.reading_epoch(uav, stamp).map_err(bad)?;
        if let Some(why) = self.out_of_range(&reading) {
            return Err(bad(why));
        }
        let c = &self.config;
        let held = &mut self.held[uav];
        let k = reading.kind();
        let fresh = (ns == i64::MIN || ns >= held.stamp_ns[k])
            && match k {
                0 => held.pose.is_none_or(|p| p.0 <= epoch),
                1 => held.energy.is_none_or(|p| p.0 <= epoch),
                _ => held.altitude.is_none_or(|p| p.0 <= epoch),
            };
        if !fresh {
            return Ok(Ingest::Old);
        }
        match reading {
            Reading::Pose { x, y, .. } => {
                let p = Point::new(
                    (x / c.unit_m).clamp(0.0, c.area_side),
                    (y / c.unit_m).clamp(0.0, c.area_side),
                );
                held.pose = Some((epoch, p));
            }
            Reading::Battery { percentage } => {
                let e = f64::from(percentage) * c.battery_capacity;
                held.energy = Some((epoch, e));
                // The percentage is an f32: allow its rounding at E_Thre.
                if e <= c.e_thre + f64::from(f32::EPSILON) * c.battery_capacity {
                    self.quit[uav] = true;
                }
            }
            Reading::Altitude { metres } => {
                held.altitude = Some((epoch, (metres / c.unit_m).max(0.0)));
            }
        }
        if ns != i64::MIN {
            held.stamp_ns[k] = ns;
        }
        self.start = Some(self.start.map_or(epoch, |s| s.min(epoch)));
        Ok(Ingest::Stored(epoch))
    }

    /// The epoch of a reading of `uav` and its stamp in nanoseconds
    /// (`i64::MIN`: none): its stamp's epoch, or without a stamp the next
    /// epoch to decide, never before what `uav` or the run already holds.
    fn reading_epoch(&self, uav: usize, stamp: Option<Time>) -> Result<(u32, i64), String> {
        match stamp {
            Some(stamp) => {
                let secs = stamp
                    .to_secs()
                    .ok_or_else(|| format!("stamp nanosec {} out of range", stamp.nanosec))?;
                if secs < 0.0 {
                    return Err(format!("negative stamp {secs} s"));
                }
                Ok((epoch_of(secs, self.config.epoch_period), stamp.to_nanos()))
            }
            None => {
                let next = self.decided.map_or(0, |d| d.saturating_add(1));
                let newest = self.held[uav].newest_epoch().unwrap_or(0);
                Ok((next.max(newest).max(self.start.unwrap_or(0)), i64::MIN))
            }
        }
    }

    /// Why `reading` is not a reading of this fleet (off the area, above
    /// the highest altitude, a battery fraction outside [0, 1]), if it is
    /// not.
    fn out_of_range(&self, reading: &Reading) -> Option<String> {
        let c = &self.config;
        let side_m = c.area_side * c.unit_m;
        let tol = 1e-6 * c.unit_m;
        let in_range = |v: f64, lo: f64, hi: f64| v.is_finite() && v >= lo - tol && v <= hi + tol;
        let max_alt_m = c.max_altitude * c.unit_m;
        match *reading {
            Reading::Pose { x, y, z } => {
                if !in_range(x, 0.0, side_m) || !in_range(y, 0.0, side_m) {
                    return Some(format!(
                        "position ({x}, {y}) m is not inside [0, {side_m}]²"
                    ));
                }
                if !in_range(z, 0.0, max_alt_m) {
                    return Some(format!("z = {z} m is not in [0, {max_alt_m}]"));
                }
                None
            }
            Reading::Battery { percentage } => {
                let p = f64::from(percentage);
                (!(p.is_finite() && (0.0..=1.0).contains(&p)))
                    .then(|| format!("percentage {percentage} is not in [0, 1]"))
            }
            Reading::Altitude { metres } => (!in_range(metres, 0.0, max_alt_m))
                .then(|| format!("altitude {metres} m is not in [0, {max_alt_m}]")),
        }
    }
}
