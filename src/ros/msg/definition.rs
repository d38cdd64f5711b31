//! Each message type's ROS name and its full `ros2msg` definition, the
//! text its type hash and a recording's schema are made from.

use serde::{Deserialize, Serialize};

use super::{
    BatteryState, Clock, FleetConstants, FleetStatus, Float64, MoveCommand, PoseArray, PoseStamped,
};

/// A message type we put on a topic: its ROS name and its definition.
pub trait RosMessage: Serialize + for<'de> Deserialize<'de> + Clone + Send + 'static {
    /// Package, e.g. "geometry_msgs".
    const PACKAGE: &'static str;
    /// Type, e.g. "PoseStamped".
    const NAME: &'static str;
    /// The full `ros2msg` definition: the type's own `.msg` text, then each
    /// dependency after a line of 80 `=` and `MSG: pkg/Type`.
    fn definition() -> String;

    /// "pkg/msg/Type", as rosbag2 writes it.
    fn ros_name() -> String {
        format!("{}/msg/{}", Self::PACKAGE, Self::NAME)
    }
}

pub(crate) const TIME_MSG: &str = "int32 sec\nuint32 nanosec\n";
const HEADER_MSG: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const POINT_MSG: &str = "float64 x\nfloat64 y\nfloat64 z\n";
const QUATERNION_MSG: &str = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";
const POSE_MSG: &str = "Point position\nQuaternion orientation\n";
const POSE_STAMPED_MSG: &str = "std_msgs/Header header\nPose pose\n";
const POSE_ARRAY_MSG: &str = "std_msgs/Header header\nPose[] poses\n";
const BATTERY_STATE_MSG: &str = "\
uint8 POWER_SUPPLY_STATUS_UNKNOWN = 0
uint8 POWER_SUPPLY_STATUS_CHARGING = 1
uint8 POWER_SUPPLY_STATUS_DISCHARGING = 2
uint8 POWER_SUPPLY_STATUS_NOT_CHARGING = 3
uint8 POWER_SUPPLY_STATUS_FULL = 4
uint8 POWER_SUPPLY_HEALTH_UNKNOWN = 0
uint8 POWER_SUPPLY_HEALTH_GOOD = 1
uint8 POWER_SUPPLY_HEALTH_OVERHEAT = 2
uint8 POWER_SUPPLY_HEALTH_DEAD = 3
uint8 POWER_SUPPLY_HEALTH_OVERVOLTAGE = 4
uint8 POWER_SUPPLY_HEALTH_UNSPEC_FAILURE = 5
uint8 POWER_SUPPLY_HEALTH_COLD = 6
uint8 POWER_SUPPLY_HEALTH_WATCHDOG_TIMER_EXPIRE = 7
uint8 POWER_SUPPLY_HEALTH_SAFETY_TIMER_EXPIRE = 8
uint8 POWER_SUPPLY_TECHNOLOGY_UNKNOWN = 0
uint8 POWER_SUPPLY_TECHNOLOGY_NIMH = 1
uint8 POWER_SUPPLY_TECHNOLOGY_LION = 2
uint8 POWER_SUPPLY_TECHNOLOGY_LIPO = 3
uint8 POWER_SUPPLY_TECHNOLOGY_LIFE = 4
uint8 POWER_SUPPLY_TECHNOLOGY_NICD = 5
uint8 POWER_SUPPLY_TECHNOLOGY_LIMN = 6
uint8 POWER_SUPPLY_TECHNOLOGY_TERNARY = 7
uint8 POWER_SUPPLY_TECHNOLOGY_VRLA = 8
std_msgs/Header header
float32 voltage
float32 temperature
float32 current
float32 charge
float32 capacity
float32 design_capacity
float32 percentage
uint8 power_supply_status
uint8 power_supply_health
uint8 power_supply_technology
bool present
float32[] cell_voltage
float32[] cell_temperature
string location
string serial_number
";
const FLOAT64_MSG: &str = "float64 data\n";
const CLOCK_MSG: &str = "builtin_interfaces/Time clock\n";

/// `msg/MoveCommand.msg`, the file a ROS 2 user builds.
pub const MOVE_COMMAND_MSG: &str = include_str!("../../../msg/msg/MoveCommand.msg");
/// `msg/FleetConstants.msg`, the file a ROS 2 user builds.
pub const FLEET_CONSTANTS_MSG: &str = include_str!("../../../msg/msg/FleetConstants.msg");
/// `msg/FleetStatus.msg`, the file a ROS 2 user builds.
pub const FLEET_STATUS_MSG: &str = include_str!("../../../msg/msg/FleetStatus.msg");

pub(crate) fn concat(own: &str, deps: &[(&str, &str)]) -> String {
    let mut s = own.to_string();
    for (name, text) in deps {
        if !s.ends_with('\n') {
            s.push('\n');
        }
        s.push_str(&"=".repeat(80));
        s.push_str("\nMSG: ");
        s.push_str(name);
        s.push('\n');
        s.push_str(text);
    }
    s
}

pub(crate) const DEP_HEADER: [(&str, &str); 2] = [
    ("std_msgs/Header", HEADER_MSG),
    ("builtin_interfaces/Time", TIME_MSG),
];

impl RosMessage for PoseStamped {
    const PACKAGE: &'static str = "geometry_msgs";
    const NAME: &'static str = "PoseStamped";
    fn definition() -> String {
        concat(
            POSE_STAMPED_MSG,
            &[
                DEP_HEADER[0],
                DEP_HEADER[1],
                ("geometry_msgs/Pose", POSE_MSG),
                ("geometry_msgs/Point", POINT_MSG),
                ("geometry_msgs/Quaternion", QUATERNION_MSG),
            ],
        )
    }
}

impl RosMessage for PoseArray {
    const PACKAGE: &'static str = "geometry_msgs";
    const NAME: &'static str = "PoseArray";
    fn definition() -> String {
        concat(
            POSE_ARRAY_MSG,
            &[
                DEP_HEADER[0],
                DEP_HEADER[1],
                ("geometry_msgs/Pose", POSE_MSG),
                ("geometry_msgs/Point", POINT_MSG),
                ("geometry_msgs/Quaternion", QUATERNION_MSG),
            ],
        )
    }
}

impl RosMessage for BatteryState {
    const PACKAGE: &'static str = "sensor_msgs";
    const NAME: &'static str = "BatteryState";
    fn definition() -> String {
        concat(BATTERY_STATE_MSG, &DEP_HEADER)
    }
}

impl RosMessage for Float64 {
    const PACKAGE: &'static str = "std_msgs";
    const NAME: &'static str = "Float64";
    fn definition() -> String {
        FLOAT64_MSG.to_string()
    }
}

impl RosMessage for Clock {
    const PACKAGE: &'static str = "rosgraph_msgs";
    const NAME: &'static str = "Clock";
    fn definition() -> String {
        concat(CLOCK_MSG, &DEP_HEADER[1..])
    }
}

impl RosMessage for MoveCommand {
    const PACKAGE: &'static str = "uavreg_msgs";
    const NAME: &'static str = "MoveCommand";
    fn definition() -> String {
        concat(MOVE_COMMAND_MSG, &DEP_HEADER)
    }
}

impl RosMessage for FleetConstants {
    const PACKAGE: &'static str = "uavreg_msgs";
    const NAME: &'static str = "FleetConstants";
    fn definition() -> String {
        concat(FLEET_CONSTANTS_MSG, &DEP_HEADER)
    }
}

impl RosMessage for FleetStatus {
    const PACKAGE: &'static str = "uavreg_msgs";
    const NAME: &'static str = "FleetStatus";
    fn definition() -> String {
        concat(FLEET_STATUS_MSG, &DEP_HEADER)
    }
}
