//! The paper's network model, one equation per function: pure computation,
//! no I/O, no learning, no ROS.
//!
//! - [`params`]: docs/model.md's constants table.
//! - [`geometry`]: points of the target area.
//! - [`channel`]: coverage disk, path loss, SINR.
//! - [`access`]: RB need and the greedy association → served users.
//! - [`moves`]: the served count kept up to date under one UAV's moves.
//! - [`energy`]: propulsion power and slot energy.
//! - [`users`]: hot spots and their snapshots over time.

pub mod access;
pub mod channel;
pub mod energy;
pub mod geometry;
pub mod moves;
pub mod params;
pub mod users;

pub use access::{AccessModel, Evaluator};
pub use geometry::Point;
pub use moves::MoveEvaluator;
pub use params::Params;
