//! One error type for personalization: the file, the field or component, and what is wrong.

use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub struct PersonalizeError {
    pub file: String,
    /// Field, component or muscle concerned (empty when the whole file is).
    pub field: String,
    pub message: String,
}

impl PersonalizeError {
    pub fn new(file: impl Into<String>, field: impl Into<String>, message: impl Into<String>) -> Self {
        PersonalizeError { file: file.into(), field: field.into(), message: message.into() }
    }
}

impl fmt::Display for PersonalizeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(f, "{}: {}: {}", self.file, self.field, self.message)
        }
    }
}
impl std::error::Error for PersonalizeError {}

impl From<crate::exam::ExamError> for PersonalizeError {
    fn from(e: crate::exam::ExamError) -> Self {
        PersonalizeError { file: e.file, field: e.field, message: e.message }
    }
}
