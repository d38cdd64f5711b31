//! What ground_control is given (its pilot and parameters) and what a run
//! returns.

use super::*;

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
