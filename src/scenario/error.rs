//! A scenario file's errors: the file, the field and what is wrong.

/// A scenario file that cannot be used: where and why, on one line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {field}: {reason}")]
pub struct ScenarioError {
    /// The file.
    pub file: String,
    /// The field (e.g. `users.sigma`), or `line:col` for a syntax error.
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

/// A field that fails its check, before the file is named.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct FieldError {
    pub field: String,
    pub reason: String,
}

impl FieldError {
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// The error as the user sees it, naming `file`.
    pub fn in_file(self, file: &str) -> ScenarioError {
        ScenarioError {
            file: file.to_string(),
            field: self.field,
            reason: self.reason,
        }
    }
}
