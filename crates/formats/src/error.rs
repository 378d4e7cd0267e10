//! The error of reading one of predgait's files: the file, the field (dotted
//! key path, empty for the whole file) and what is wrong.

/// A file that cannot be read as its format.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {}{message}", if field.is_empty() { String::new() } else { format!("{field}: ") })]
pub struct FormatError {
    pub file: String,
    pub field: String,
    pub message: String,
}

impl FormatError {
    pub fn new(file: impl Into<String>, field: impl Into<String>, message: impl Into<String>) -> Self {
        FormatError { file: file.into(), field: field.into(), message: message.into() }
    }

    /// A TOML parse or schema error (toml's message names the line, the
    /// column and the key).
    pub fn toml(file: &str, e: toml::de::Error) -> Self {
        FormatError::new(file, "", e.to_string().trim_end().to_string())
    }

    /// A JSON parse or schema error (serde_json's message names the line and column).
    pub fn json(file: &str, e: serde_json::Error) -> Self {
        FormatError::new(file, "", e.to_string())
    }
}
