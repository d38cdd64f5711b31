//! The ROS layer's errors, one line each: a command line or parameter that
//! cannot be used, a recording that cannot be written, and why a node could
//! not start or had to stop.

use crate::policy::PolicyError;
use crate::scenario::ScenarioError;

/// A `--ros-args` argument, a parameter value or a ROS name that cannot be
/// used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ArgsError {
    /// The argument, parameter or name at fault.
    pub arg: String,
    /// The one-line message users see.
    pub message: String,
}

impl ArgsError {
    /// An error about `arg`.
    pub fn new(arg: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            arg: arg.into(),
            message: message.into(),
        }
    }
}

/// A message that reached a node but could not be read (the middleware's
/// deserialisation refused it), as one line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ReadError(pub String);

impl ReadError {
    /// The middleware's refusal `e`, as one line.
    pub fn of(e: impl std::fmt::Debug) -> Self {
        Self(format!("{e:?}"))
    }
}

/// A message that is not valid CDR for its type.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct CdrError(pub String);

/// A rosbag2 recording that cannot be written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {reason}")]
pub struct BagError {
    /// The recording's folder or file.
    pub file: String,
    /// What went wrong.
    pub reason: String,
}

impl BagError {
    /// An error about `file`.
    pub fn new(file: impl std::fmt::Display, reason: impl std::fmt::Display) -> Self {
        Self {
            file: file.to_string(),
            reason: reason.to_string(),
        }
    }
}

/// Why a node could not start, or stopped before its end.
#[derive(Debug, thiserror::Error)]
pub enum RosError {
    /// Its command line or parameters.
    #[error(transparent)]
    Args(#[from] ArgsError),
    /// fleet_sim's scenario.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// ground_control's policy.
    #[error(transparent)]
    Policy(#[from] PolicyError),
    /// The recording.
    #[error(transparent)]
    Bag(#[from] BagError),
    /// The environment, the runtime or the middleware refused to start.
    #[error("{0}")]
    Setup(String),
    /// The run cannot go on (wrong fleet, no controller left).
    #[error("{0}")]
    Stopped(String),
}
