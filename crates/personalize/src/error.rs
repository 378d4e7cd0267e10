//! One error type for personalization: the file, the field or component, and what is wrong.

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {}{message}", field_prefix(.field))]
pub struct PersonalizeError {
    pub file: String,
    /// Field, component or muscle concerned (empty when the whole file is).
    pub field: String,
    pub message: String,
}

/// `"FIELD: "`, or nothing for an error about the whole file.
pub(crate) fn field_prefix(field: &str) -> String {
    if field.is_empty() {
        String::new()
    } else {
        format!("{field}: ")
    }
}

impl PersonalizeError {
    pub fn new(file: impl Into<String>, field: impl Into<String>, message: impl Into<String>) -> Self {
        PersonalizeError { file: file.into(), field: field.into(), message: message.into() }
    }
}

impl From<crate::exam::ExamError> for PersonalizeError {
    fn from(e: crate::exam::ExamError) -> Self {
        PersonalizeError { file: e.file, field: e.field, message: e.message }
    }
}

impl From<predgait_formats::FormatError> for PersonalizeError {
    fn from(e: predgait_formats::FormatError) -> Self {
        PersonalizeError { file: e.file, field: e.field, message: e.message }
    }
}
