//! fleet_sim's settings: its ROS parameters, their defaults, and the
//! parameters it declares at start-up.

use super::*;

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
pub(super) fn declared(opts: &FleetSimOptions) -> Vec<Parameter> {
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
