//! The error of building a [`crate::Model`] from a parsed `.osim` file.

use std::fmt;

/// Error building a model from a parsed file.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    /// The component concerned (e.g. `joint 'knee_r'`).
    pub component: String,
    pub message: String,
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.component, self.message)
    }
}
impl std::error::Error for ModelError {}

pub(crate) fn merr(component: impl Into<String>, message: impl Into<String>) -> ModelError {
    ModelError { component: component.into(), message: message.into() }
}
