//! One UAV's status machine (docs/model.md).

use serde::{Deserialize, Serialize};

use crate::model::Point;

/// Where a UAV is in its life cycle. The discriminants are the wire values of
/// `uavreg_msgs/FleetStatus` (docs/ros.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[repr(u8)]
pub enum Status {
    /// On the ground at its charging point, not launched yet; frozen.
    Waiting = 0,
    /// Launched, climbing towards H; moves under the action, does not serve.
    Ascending = 1,
    /// At altitude H; moves under the action and serves.
    Serving = 2,
    /// Battery reached E_Thre; frozen, never serves again.
    Quit = 3,
}

impl Status {
    /// Whether the UAV flies under the action (ascending or serving).
    pub fn is_flying(self) -> bool {
        matches!(self, Status::Ascending | Status::Serving)
    }

    /// The status of a wire code (`uavreg_msgs/FleetStatus`'s constants).
    pub fn from_code(code: u8) -> Option<Self> {
        [
            Status::Waiting,
            Status::Ascending,
            Status::Serving,
            Status::Quit,
        ]
        .into_iter()
        .find(|s| *s as u8 == code)
    }

    /// The lower-case name used in CSV files.
    pub fn name(self) -> &'static str {
        match self {
            Status::Waiting => "waiting",
            Status::Ascending => "ascending",
            Status::Serving => "serving",
            Status::Quit => "quit",
        }
    }
}

/// The state of one UAV at an epoch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Uav {
    /// Horizontal position, units.
    pub pos: Point,
    /// Battery residual E, unit·s.
    pub energy: f64,
    /// Altitude, units.
    pub altitude: f64,
    /// Life-cycle status.
    pub status: Status,
    /// Launch epoch t_c, for a UAV that starts on the ground.
    pub launch: Option<u32>,
    /// Slots climbed since launch.
    pub climbed: u32,
}

/// The default UAV names for a fleet of `n`: `uav1` .. `uavN` (UAV k of a
/// scenario is `uavK` on the wire and in schedules).
pub fn default_names(n: usize) -> Vec<String> {
    (1..=n).map(|k| format!("uav{k}")).collect()
}

/// How one UAV of a scenario starts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UavInit {
    /// Horizontal start position, units.
    pub pos: Point,
    /// Battery at epoch 0, unit·s.
    pub energy: f64,
    /// Launch epoch t_c; `None` for a UAV serving from epoch 0.
    pub launch: Option<u32>,
}

impl Uav {
    /// The UAV at epoch 0: serving at `altitude`, or waiting at `h_min` (or
    /// ascending, when it launches at epoch 0).
    pub fn start(init: &UavInit, altitude: f64, h_min: f64) -> Self {
        let (status, alt) = match init.launch {
            None => (Status::Serving, altitude),
            Some(0) => (Status::Ascending, h_min),
            Some(_) => (Status::Waiting, h_min),
        };
        Self {
            pos: init.pos,
            energy: init.energy,
            altitude: alt,
            status,
            launch: init.launch,
            climbed: 0,
        }
    }
}
