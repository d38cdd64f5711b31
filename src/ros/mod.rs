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
//! - [`args`]: `--ros-args -p name:=value -r __ns:=/ns`.
//! - [`decide`]: ground_control's epoch logic, no DDS.
//! - [`fleet`]: fleet_sim's epoch logic, no DDS.
//! - [`bag`]: the rosbag2 MCAP recorder.
//! - [`error`]: [`ArgsError`], [`BagError`], [`RosError`].
//! - [`node`]: what both nodes share (context, spinner, logging, signals).
//! - [`ground_control`], [`fleet_sim`]: the nodes.

pub mod args;
pub mod bag;
pub mod decide;
pub mod error;
pub mod fleet;
pub mod fleet_sim;
pub mod ground_control;
pub mod msg;
pub mod node;
pub mod topics;

pub use error::{ArgsError, BagError, CdrError, RosError};
