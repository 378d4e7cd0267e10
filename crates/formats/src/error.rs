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

    /// Deserialize `T` from JSON text; an error names the field (its
    /// dotted path, e.g. `models.W.muscles.soleus_r.active_force_scale`).
    pub fn from_json<T: serde::de::DeserializeOwned>(text: &str, file: &str) -> Result<T, FormatError> {
        let de = &mut serde_json::Deserializer::from_str(text);
        serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            FormatError::new(file, if path == "." { String::new() } else { path }, e.into_inner().to_string())
        })
    }
}
