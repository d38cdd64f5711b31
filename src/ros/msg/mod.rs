//! The ROS 2 messages on our topics, as Rust types whose serde field order is
//! the `.msg` field order, so that ros2-client's CDR serialiser writes exactly
//! the bytes an rmw implementation puts on the wire (tested against the
//! `.msg` definitions by an independent reader, `tests/ros_cdr.rs`).
//!
//! Also here: each type's ROS name and its full `ros2msg` definition (with
//! its dependencies, in rosbag2's concatenated form) for MCAP schemas.

use serde::{Deserialize, Serialize};

mod cdr;
mod definition;
mod diagnostics;
pub mod lifecycle;
mod markers;
mod type_hash;

pub use cdr::{CDR_LE_HEADER, from_cdr, to_cdr};
pub(crate) use definition::{DEP_HEADER, TIME_MSG, concat};
pub use definition::{FLEET_CONSTANTS_MSG, FLEET_STATUS_MSG, MOVE_COMMAND_MSG, RosMessage};
pub use diagnostics::{DiagnosticArray, DiagnosticStatus, KeyValue, Level};
pub use markers::{ColorRGBA, Marker, MarkerArray, Vector3};
pub use type_hash::{announced_type_hashes, type_hash, type_hash_user_data};

/// `builtin_interfaces/msg/Time`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds, in [0, 1e9).
    pub nanosec: u32,
}

impl Time {
    /// The time `s` seconds after zero (negative or non-finite gives zero;
    /// rounded to the nanosecond).
    pub fn from_secs(s: f64) -> Self {
        if !s.is_finite() || s <= 0.0 {
            return Self::default();
        }
        let ns = (s * 1e9).round() as i64;
        Self::from_nanos(ns)
    }

    /// The time `ns` nanoseconds after zero (saturating at `i32::MAX` s).
    pub fn from_nanos(ns: i64) -> Self {
        let ns = ns.max(0);
        let sec = (ns / 1_000_000_000).min(i64::from(i32::MAX)) as i32;
        Self {
            sec,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }

    /// Nanoseconds since zero.
    pub fn to_nanos(self) -> i64 {
        i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
    }

    /// Seconds since zero; `None` when `nanosec` is out of range.
    pub fn to_secs(self) -> Option<f64> {
        (self.nanosec < 1_000_000_000).then(|| f64::from(self.sec) + f64::from(self.nanosec) * 1e-9)
    }
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    /// When the data was measured (or, for a command, the epoch it is for).
    pub stamp: Time,
    /// The frame; ours is always "map".
    pub frame_id: String,
}

impl Header {
    /// A header in the "map" frame stamped `stamp`.
    pub fn map(stamp: Time) -> Self {
        Self {
            stamp,
            frame_id: FRAME_ID.to_string(),
        }
    }
}

/// The frame every message of ours is in (docs/ros.md: x east, y north, z up,
/// origin at the area's south-west corner).
pub const FRAME_ID: &str = "map";

/// `geometry_msgs/msg/Point`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    /// East, metres.
    pub x: f64,
    /// North, metres.
    pub y: f64,
    /// Up, metres.
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Quaternion {
    /// No rotation.
    pub const IDENTITY: Self = Self {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };
}

/// `geometry_msgs/msg/Pose`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// Position, metres.
    pub position: Point,
    /// Orientation (identity for ours).
    pub orientation: Quaternion,
}

/// `geometry_msgs/msg/PoseStamped`: a UAV's position (z = altitude).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

/// `geometry_msgs/msg/PoseArray`: the users of an epoch on `/users` (one
/// pose per user, metres in the `map` frame, z = 0, identity orientation).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseArray {
    /// Stamp and frame.
    pub header: Header,
    /// One pose per user.
    pub poses: Vec<Pose>,
}

/// `sensor_msgs/msg/BatteryState`. docs/ros.md uses `percentage` = E / E_cap;
/// unmeasured float fields are NaN and `present` is true.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BatteryState {
    /// Stamp and frame.
    pub header: Header,
    /// Volts.
    pub voltage: f32,
    /// °C.
    pub temperature: f32,
    /// Amperes (negative when discharging).
    pub current: f32,
    /// Ah.
    pub charge: f32,
    /// Ah.
    pub capacity: f32,
    /// Ah.
    pub design_capacity: f32,
    /// Charge fraction in [0, 1].
    pub percentage: f32,
    /// `POWER_SUPPLY_STATUS_*`.
    pub power_supply_status: u8,
    /// `POWER_SUPPLY_HEALTH_*`.
    pub power_supply_health: u8,
    /// `POWER_SUPPLY_TECHNOLOGY_*`.
    pub power_supply_technology: u8,
    /// Whether a battery is present.
    pub present: bool,
    /// Per cell, volts.
    pub cell_voltage: Vec<f32>,
    /// Per cell, °C.
    pub cell_temperature: Vec<f32>,
    /// Where the battery is.
    pub location: String,
    /// Serial number.
    pub serial_number: String,
}

impl BatteryState {
    /// `POWER_SUPPLY_STATUS_DISCHARGING`.
    pub const STATUS_DISCHARGING: u8 = 2;
    /// `POWER_SUPPLY_STATUS_NOT_CHARGING` (on the ground, waiting or quit).
    pub const STATUS_NOT_CHARGING: u8 = 3;
    /// `POWER_SUPPLY_HEALTH_UNKNOWN`.
    pub const HEALTH_UNKNOWN: u8 = 0;
    /// `POWER_SUPPLY_TECHNOLOGY_UNKNOWN`.
    pub const TECHNOLOGY_UNKNOWN: u8 = 0;

    /// A battery at charge fraction `percentage`, everything unmeasured NaN.
    pub fn with_percentage(header: Header, percentage: f32, status: u8) -> Self {
        Self {
            header,
            voltage: f32::NAN,
            temperature: f32::NAN,
            current: f32::NAN,
            charge: f32::NAN,
            capacity: f32::NAN,
            design_capacity: f32::NAN,
            percentage,
            power_supply_status: status,
            power_supply_health: Self::HEALTH_UNKNOWN,
            power_supply_technology: Self::TECHNOLOGY_UNKNOWN,
            present: true,
            cell_voltage: Vec::new(),
            cell_temperature: Vec::new(),
            location: String::new(),
            serial_number: String::new(),
        }
    }
}

/// `std_msgs/msg/Float64`: a UAV's altitude, metres above ground.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Float64 {
    /// The value.
    pub data: f64,
}

/// `rosgraph_msgs/msg/Clock`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Clock {
    /// Simulated time.
    pub clock: Time,
}

/// `uavreg_msgs/msg/MoveCommand`: one UAV's move for one epoch.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MoveCommand {
    /// Stamp: the start of the epoch it is for; frame "map".
    pub header: Header,
    /// The epoch t this command is for.
    pub epoch: u32,
    /// α, radians in [0, 2π), counter-clockwise from +x (east).
    pub direction: f64,
    /// Metres in [0, d_max]; 0 hovers.
    pub distance: f64,
}

/// `uavreg_msgs/msg/FleetConstants`: the model constants of the fleet,
/// published once per run (transient local), in model units.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FleetConstants {
    /// Stamp (the run's start) and frame.
    pub header: Header,
    /// T, s.
    pub epoch_period: f64,
    /// Metres per unit.
    pub unit_m: f64,
    /// L, units.
    pub area_side: f64,
    /// d_max, units per epoch.
    pub d_max: f64,
    /// H, units.
    pub altitude: f64,
    /// h_min, units.
    pub h_min: f64,
    /// E_cap, unit·s.
    pub e_cap: f64,
    /// E_Thre, unit·s.
    pub e_thre: f64,
}

impl FleetConstants {
    /// The constants of `p`.
    pub fn of(p: &crate::model::Params, header: Header) -> Self {
        Self {
            header,
            epoch_period: p.slot_s,
            unit_m: p.unit_m,
            area_side: p.area_side,
            d_max: p.d_max,
            altitude: p.altitude,
            h_min: p.h_min,
            e_cap: p.e_cap,
            e_thre: p.e_thre,
        }
    }
}

/// `uavreg_msgs/msg/FleetStatus`: what fleet_sim measured at an epoch.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FleetStatus {
    /// Stamp (t·T) and frame.
    pub header: Header,
    /// The epoch t.
    pub epoch: u32,
    /// n_t.
    pub served_users: u32,
    /// N_u.
    pub total_users: u32,
    /// (n_t / N_u)^β, the epoch's reward.
    pub score: f64,
    /// "uav1", ...
    pub uav_names: Vec<String>,
    /// Per UAV, one of the status constants (the wire values of
    /// [`crate::env::Status`]).
    pub uav_status: Vec<u8>,
}

impl FleetStatus {
    /// On the ground, not launched yet.
    pub const WAITING: u8 = 0;
    /// Climbing to H.
    pub const ASCENDING: u8 = 1;
    /// At H, serving.
    pub const SERVING: u8 = 2;
    /// Battery at the threshold; out for good.
    pub const QUIT: u8 = 3;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_round_trips_and_rejects_bad_nanos() {
        let t = Time::from_secs(123.456_789_012);
        assert_eq!(t.sec, 123);
        assert_eq!(t.nanosec, 456_789_012);
        assert_eq!(Time::from_nanos(t.to_nanos()), t);
        assert_eq!(Time::from_secs(f64::NAN), Time::default());
        assert!(
            Time {
                sec: 1,
                nanosec: 2_000_000_000
            }
            .to_secs()
            .is_none()
        );
    }

    #[test]
    fn cdr_layout_of_a_move_command() {
        let m = MoveCommand {
            header: Header::map(Time {
                sec: 10,
                nanosec: 0,
            }),
            epoch: 1,
            direction: 0.5,
            distance: 100.0,
        };
        let b = to_cdr(&m).unwrap();
        // header(4) + sec(4) nanosec(4) + len(4) "map\0"(4) + epoch(4) +
        // pad to 8 (body offset 20 → 24) + 2×f64
        assert_eq!(&b[..4], &CDR_LE_HEADER);
        assert_eq!(&b[4..8], &10i32.to_le_bytes());
        assert_eq!(&b[12..16], &4u32.to_le_bytes());
        assert_eq!(&b[16..20], b"map\0");
        assert_eq!(&b[20..24], &1u32.to_le_bytes());
        assert_eq!(&b[28..36], &0.5f64.to_le_bytes());
        assert_eq!(b.len(), 4 + 40);
        assert_eq!(from_cdr::<MoveCommand>(&b).unwrap(), m);
    }

    #[test]
    fn definitions_name_their_dependencies() {
        let d = PoseStamped::definition();
        assert!(d.contains("MSG: geometry_msgs/Quaternion"));
        assert!(d.contains("MSG: builtin_interfaces/Time"));
        assert!(MoveCommand::definition().starts_with(MOVE_COMMAND_MSG));
    }
}
