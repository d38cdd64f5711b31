//! The ROS 2 edge (docs/ros.md): the `ground_control` and `fleet_sim` nodes over
//! ros2-client/RustDDS, and what they are built from.
//!
//! ```text
//! fleet_sim ── pose, battery, altitude, /fleet/status, /clock ──► ground_control
//!     ▲                                                              │
//!     └──────────────────────── /uavK/cmd ◄─────────────────────────┘
//! ```
//!
//! Four rooms and two shared files:
//!
//! - [`rcl`]: what any ROS 2 node here is built on, as rcl gives it to C++
//!   nodes: the command line ([`rcl::args`], [`rcl::params_file`]), the
//!   parameter table of both nodes ([`rcl::params`]), the node, its spinner,
//!   logging and signals ([`rcl::node`], [`rcl::middleware_log`],
//!   [`rcl::ratelimit`]), topic names and QoS ([`rcl::topics`]).
//! - [`bag`]: the rosbag2 MCAP recorder; [`bag::repair`]: a cut recording
//!   made whole.
//! - [`ground_control`]: the node serving a policy, its DDS shell;
//!   [`ground_control::decide`]: its epoch logic, no DDS.
//! - [`fleet_sim`]: the node emulating the fleet, its DDS shell;
//!   [`fleet_sim::fleet`]: its epoch logic, no DDS.
//! - [`msg`]: the wire types (CDR through serde) and their definitions.
//! - [`error`]: [`ArgsError`], [`BagError`], [`RosError`], [`ReadError`].

pub mod bag;
pub mod error;
pub mod fleet_sim;
pub mod ground_control;
pub mod msg;
pub mod rcl;

pub use error::{ArgsError, BagError, CdrError, ReadError, RosError};
