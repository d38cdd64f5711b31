//! The PSR-APC trainer (feature `train`, with tch): DDPG in the paper's
//! asynchronous parallel computing structure, and plain DDPG beside it.
//!
//! - [`config`]: every hyper-parameter in one place (always built, so that
//!   scenario files and policy sidecars can carry them).
//! - `nets`, `ddpg`, `adam`: actor and critic in tch, the DDPG update, and
//!   Adam with its moments where a checkpoint can read them.
//! - `checkpoint`, `rng_state`: a fine-tuning run's whole state on disk, so
//!   that `train --resume` goes on where it stopped.
//! - `demo`: planner demonstrations for the warm start.
//! - `replay`, `rollout`: the replay buffer; a worker's environment + noise.
//! - `host`: the APC host and workers (Algorithms 1 and 2), or plain DDPG.
//! - `export`: choosing the best agent, evaluating it, writing the policy.
//! - [`pendulum`], `pendulum_run`: Gymnasium's Pendulum-v1 and DDPG/TD3 on
//!   it as CleanRL runs them: the learner checked on a task not ours.
//! - [`family`]: residual policies searched over a family's training days.
//! - [`search`]: the direct search on the episode score (no libtorch).
//! - [`error`]: [`ConfigError`] and [`TrainError`].

#[cfg(feature = "train")]
pub mod adam;
#[cfg(feature = "train")]
pub mod checkpoint;
pub mod config;
#[cfg(feature = "train")]
pub mod ddpg;
#[cfg(feature = "train")]
pub mod demo;
pub mod error;
#[cfg(feature = "train")]
pub mod export;
pub mod family;
#[cfg(feature = "train")]
pub mod host;
#[cfg(feature = "train")]
pub mod nets;
pub mod pendulum;
#[cfg(feature = "train")]
pub mod pendulum_run;
#[cfg(feature = "train")]
pub mod replay;
#[cfg(feature = "train")]
pub mod rng_state;
#[cfg(feature = "train")]
pub mod rollout;
pub mod search;

pub use config::{Algorithm, TrainConfig};
pub use error::{ConfigError, TrainError};
