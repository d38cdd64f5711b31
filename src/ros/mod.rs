//! The ROS 2 edge (docs/ros.md): the `ground_control` and `fleet_sim` nodes over
//! ros2-client/RustDDS, and what they are built from.
//!
//! ```text
//! fleet_sim ── pose, battery, altitude, /fleet/status, /clock ──► ground_control
//!     ▲                                                              │
//!     └──────────────────────── /uavK/cmd ◄─────────────────────────┘
//! ```
//!
//! - [`msg`]: the wire types (CDR through serde) and their definitions.
//! - [`topics`]: topic names and QoS.
//! - [`args`]: `--ros-args -p name:=value -r from:=to --params-file FILE …`;
//!   [`params_file`]: rcl's parameter YAML.
//! - [`decide`]: ground_control's epoch logic, no DDS.
//! - [`fleet`]: fleet_sim's epoch logic, no DDS.
//! - [`bag`]: the rosbag2 MCAP recorder; [`bag_repair`]: a cut recording made whole.
//! - [`error`]: [`ArgsError`], [`BagError`], [`RosError`].
//! - [`params`]: every parameter of both nodes, defined once.
//! - [`node`]: what both nodes share (context, spinner, logging, signals);
//!   [`middleware_log`]: RustDDS's and ros2-client's messages to stderr and `/rosout`;
//!   [`ratelimit`]: log floods cut per cause and overall.
//! - [`ground_control`], [`fleet_sim`]: the nodes.

pub mod args;
pub mod bag;
pub mod bag_repair;
pub mod decide;
pub mod error;
pub mod fleet;
pub mod fleet_sim;
pub mod ground_control;
pub mod middleware_log;
pub mod msg;
pub mod node;
pub mod params;
pub mod params_file;
pub mod ratelimit;
pub mod topics;

pub use error::{ArgsError, BagError, CdrError, RosError};
