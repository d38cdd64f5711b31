//! The trainer's errors: a hyper-parameter that cannot be used, or a stage
//! that could not run. One line each.

use crate::control::ControllerError;
use crate::policy::{PolicyError, WeightsError};

/// A hyper-parameter that is unknown, malformed or out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ConfigError {
    /// The hyper-parameter at fault (the first one, for a rule between
    /// several), e.g. `train.tau`.
    pub field: String,
    /// The one-line message users see.
    pub message: String,
}

impl ConfigError {
    /// `train.NAME: reason`.
    pub fn field(name: &str, reason: impl std::fmt::Display) -> Self {
        Self {
            field: format!("train.{name}"),
            message: format!("train.{name}: {reason}"),
        }
    }

    /// A rule that ties `name` to others, worded as a whole sentence.
    pub fn rule(name: &str, message: impl Into<String>) -> Self {
        Self {
            field: format!("train.{name}"),
            message: message.into(),
        }
    }

    /// A `--set` override that cannot be applied.
    pub fn set(set: &str, reason: impl std::fmt::Display) -> Self {
        Self {
            field: set
                .split_once('=')
                .map_or(set, |(k, _)| k.trim())
                .to_string(),
            message: format!("--set {set}: {reason}"),
        }
    }
}

/// Why a training stage could not run or write its result.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A hyper-parameter.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A teacher that is not a model-based controller.
    #[error("train.teachers: {0}")]
    Teacher(#[from] ControllerError),
    /// Writing or reading back the policy.
    #[error(transparent)]
    Policy(#[from] PolicyError),
    /// Weights that do not form an actor.
    #[error(transparent)]
    Weights(#[from] WeightsError),
    /// libtorch refused an operation.
    #[error("libtorch: {0}")]
    Torch(String),
    /// A checkpoint that does not fit the run it should resume.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    /// A file the trainer reads.
    #[error("{file}: {reason}")]
    Io {
        /// The file.
        file: String,
        /// What went wrong.
        reason: String,
    },
}
