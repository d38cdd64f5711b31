//! Topic names and QoS of docs/ros.md, in one place.

use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{MessageTypeName, Name, QosProfile};

use crate::ros::error::ArgsError;
use crate::ros::msg::RosMessage;
use crate::ros::rcl::args::Remap;

/// The fleet-status topic (relative to the node's namespace).
pub const FLEET_STATUS: &str = "fleet/status";
/// The fleet's constants (relative to the node's namespace), latched.
pub const FLEET_CONSTANTS: &str = "fleet/constants";
/// The users topic (relative to the node's namespace): each epoch's users,
/// `geometry_msgs/PoseArray` in metres.
pub const USERS: &str = "users";
/// The fleet drawn for RViz and Foxglove (relative to the node's
/// namespace): `visualization_msgs/MarkerArray`, metres, `map` frame.
pub const FLEET_MARKERS: &str = "fleet/markers";
/// The diagnostics topic (absolute, as diagnostic_updater has it): REP-107's
/// `diagnostic_msgs/DiagnosticArray`.
pub const DIAGNOSTICS: &str = "/diagnostics";
/// The simulated-clock topic (always absolute, as ROS 2 has it).
pub const CLOCK: &str = "/clock";

/// What a per-UAV topic carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UavTopic {
    /// `/uavK/pose`, PoseStamped.
    Pose,
    /// `/uavK/battery`, BatteryState.
    Battery,
    /// `/uavK/altitude`, Float64.
    Altitude,
    /// `/uavK/cmd`, MoveCommand.
    Cmd,
}

impl UavTopic {
    /// The last path element.
    pub fn leaf(self) -> &'static str {
        match self {
            UavTopic::Pose => "pose",
            UavTopic::Battery => "battery",
            UavTopic::Altitude => "altitude",
            UavTopic::Cmd => "cmd",
        }
    }
}

pub use crate::env::default_names;

/// The fully qualified topic `namespace/relative` ("" or "/" is the root).
pub fn resolve(namespace: &str, relative: &str) -> Result<Name, ArgsError> {
    let full = if relative.starts_with('/') {
        relative.to_string()
    } else {
        let ns = namespace.trim_end_matches('/');
        format!("{ns}/{relative}")
    };
    Name::parse(&full).map_err(|e| ArgsError::new(&full, format!("bad topic name `{full}`: {e:?}")))
}

/// The topic of UAV `uav`'s `kind` in `namespace`.
pub fn uav_topic(namespace: &str, uav: &str, kind: UavTopic) -> Result<Name, ArgsError> {
    resolve(namespace, &format!("{uav}/{}", kind.leaf()))
}

/// `name` fully qualified in `namespace` for the node `node`: absolute as it
/// is, `~/x` in the node's private namespace, else under the namespace.
fn expand(name: &str, namespace: &str, node: &str) -> String {
    let ns = namespace.trim_end_matches('/');
    if name.starts_with('/') {
        name.to_string()
    } else if let Some(rest) = name.strip_prefix("~/") {
        format!("{ns}/{node}/{rest}")
    } else {
        format!("{ns}/{name}")
    }
}

/// `name` after the first of `rules` whose `from` names it (both sides
/// expanded in `namespace` for `node`, as rcl does); `name` itself when none.
pub fn remap(name: Name, rules: &[Remap], namespace: &str, node: &str) -> Result<Name, ArgsError> {
    let full = name.to_string();
    match rules
        .iter()
        .find(|r| expand(&r.from, namespace, node) == full)
    {
        None => Ok(name),
        Some(r) => {
            let to = expand(&r.to, namespace, node);
            Name::parse(&to).map_err(|e| {
                ArgsError::new(
                    &r.to,
                    format!("-r {}:={}: bad topic name `{to}`: {e:?}", r.from, r.to),
                )
            })
        }
    }
}

/// Where a node's topics are: its namespace, its name and its remappings.
#[derive(Debug, Clone, Copy)]
pub struct Naming<'a> {
    /// The node's namespace ("/" = root).
    pub namespace: &'a str,
    /// The node's name.
    pub node: &'a str,
    /// `-r from:=to` rules for this node.
    pub remaps: &'a [Remap],
}

impl Naming<'_> {
    /// `relative` resolved in the namespace, then remapped.
    pub fn topic(&self, relative: &str) -> Result<Name, ArgsError> {
        remap(
            resolve(self.namespace, relative)?,
            self.remaps,
            self.namespace,
            self.node,
        )
    }
}

/// One UAV's four topics, fully qualified.
#[derive(Debug, Clone)]
pub struct UavTopics {
    /// `uavK/pose`.
    pub pose: Name,
    /// `uavK/battery`.
    pub battery: Name,
    /// `uavK/altitude`.
    pub altitude: Name,
    /// `uavK/cmd`.
    pub cmd: Name,
}

impl UavTopics {
    /// UAV `uav`'s topics, as `naming` resolves and remaps them.
    pub fn of(naming: &Naming<'_>, uav: &str) -> Result<Self, ArgsError> {
        let t = |k: UavTopic| naming.topic(&format!("{uav}/{}", k.leaf()));
        Ok(Self {
            pose: t(UavTopic::Pose)?,
            battery: t(UavTopic::Battery)?,
            altitude: t(UavTopic::Altitude)?,
            cmd: t(UavTopic::Cmd)?,
        })
    }
}

/// The ROS type name of `M` for ros2-client.
pub fn type_name<M: RosMessage>() -> MessageTypeName {
    MessageTypeName::new(M::PACKAGE, M::NAME)
}

/// QoS of every topic but `/clock`: reliable, volatile, keep-last 10.
pub fn qos_reliable() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Wait(std::time::Duration::from_millis(500)))
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// QoS of `/fleet/constants`, both ends: reliable, transient local,
/// keep-last 1 (a latched topic: a reader that comes later gets it).
pub fn qos_latched() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Wait(std::time::Duration::from_millis(500)))
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// ground_control's state subscriptions: best effort, volatile, keep-last
/// 10. A best-effort reader matches reliable writers (fleet_sim) and
/// best-effort ones (rclcpp's `SensorDataQoS`, usual in autopilot bridges)
/// alike; a reliable one would never match the latter.
pub fn qos_states() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_best_effort()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// QoS of `/clock`: best effort, volatile, keep-last 1.
pub fn qos_clock() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_best_effort()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 1 })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_ros_md() {
        assert_eq!(default_names(3), ["uav1", "uav2", "uav3"]);
        let n = uav_topic("/", "uav1", UavTopic::Cmd).unwrap();
        assert_eq!(n.to_string(), "/uav1/cmd");
        let n = uav_topic("/team_a", "uav2", UavTopic::Pose).unwrap();
        assert_eq!(n.to_string(), "/team_a/uav2/pose");
        assert_eq!(resolve("/x", CLOCK).unwrap().to_string(), "/clock");
        assert!(uav_topic("/", "uav 1", UavTopic::Pose).is_err());
    }
}
