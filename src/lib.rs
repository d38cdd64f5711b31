//! # uavreg
//!
//! Ground control for a fleet of UAV base stations that keeps serving as many
//! ground users as it can while UAVs quit and join and the users move; after
//! Zhang et al., "Responsive Regulation of Dynamic UAV Communication Networks
//! Based on Deep Reinforcement Learning".
//!
//! Data flows one way:
//!
//! ```text
//! scenario file ──► scenario ──► env (on model) ◄──► control (a Controller)
//!                                   │                       │
//!                                   └──► episode ──► measure (SC, gain)
//!
//! ros::fleet_sim (env over DDS) ◄──► ros::ground_control (policy actor)
//! ```
//!
//! Each module imports only modules below it, in this order from the
//! bottom: files, measure, model, points, env, scenario, policy, control,
//! episode, heldout, learn, report, ros, cli (`tests/layering.rs` checks
//! it). No file holds over 400 lines and no function over 80, outside test
//! modules (`tests/sizes.rs`). A scenario's `[train]` table is data the trainer checks.
//!
//! - [`model`]: the paper's equations; pure, no I/O.
//! - [`env`](mod@env): the UAV status machine and reset/step (Gymnasium's contract).
//! - [`scenario`]: TOML scenario files → environment configurations.
//! - [`control`]: the `Controller` trait; hold, passive reaction, the
//!   planner, a trained policy, the static-optimum search.
//! - [`episode`]: one controller run over one episode.
//! - [`learn`]: the trainer (feature `train`): DAgger warm start, DDPG/TD3
//!   in the APC structure; its config and the direct search always.
//! - [`heldout`]: held-out evaluation over a family of drawn days.
//! - [`measure`]: the episode score, the transition gain over both runs'
//!   window and its bound.
//! - [`points`]: `x,y` CSV point lists.
//! - [`policy`]: trained policies: file format and nalgebra inference.
//! - [`report`]: the results page (Markdown + SVG) beside the paper's.
//! - [`ros`]: the ROS 2 nodes `ground_control` and `fleet_sim` (the edge).
//! - [`cli`]: the `uavreg` command line.

#![warn(missing_docs)]

pub mod cli;
pub mod control;
pub mod env;
pub mod episode;
pub mod files;
pub mod heldout;
pub mod learn;
pub mod measure;
pub mod model;
pub mod points;
pub mod policy;
pub mod report;
pub mod ros;
pub mod scenario;
