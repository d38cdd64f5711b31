//! The policy layer's errors: one line each, naming the file.

/// A policy file (sidecar or weights) that cannot be read, written or used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {reason}")]
pub struct PolicyError {
    /// The sidecar or weights file.
    pub file: String,
    /// What is wrong with it.
    pub reason: String,
}

impl PolicyError {
    /// `file: reason`.
    pub fn new(file: impl std::fmt::Display, reason: impl Into<String>) -> Self {
        Self {
            file: file.to_string(),
            reason: reason.into(),
        }
    }
}

/// Actor weights that do not form a usable network (before a file is named).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{reason}")]
pub struct WeightsError {
    /// The layer at fault, when one is.
    pub layer: Option<usize>,
    /// What is wrong.
    pub reason: String,
}

impl WeightsError {
    /// An error about the whole network.
    pub fn whole(reason: impl Into<String>) -> Self {
        Self {
            layer: None,
            reason: reason.into(),
        }
    }

    /// An error about layer `i`, written `layer {i}: reason`.
    pub fn layer(i: usize, reason: impl std::fmt::Display) -> Self {
        Self {
            layer: Some(i),
            reason: format!("layer {i}: {reason}"),
        }
    }
}
