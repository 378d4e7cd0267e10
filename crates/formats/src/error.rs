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

#[cfg(test)]
mod tests {
    /// Numbers read back exactly as written (serde_json's `float_roundtrip`):
    /// a personalization that repeats a model's parameters must give the
    /// same problem, not one a unit in the last place away (which sent a
    /// quasi-random BCN_CP1 solve on another, diverging path).
    #[test]
    fn json_numbers_round_trip_exactly() {
        for text in ["0.09189186889371113", "776.0918804003517", "0.3282611017627205", "1e-300", "2.2250738585072014e-308"] {
            let v: f64 = super::FormatError::from_json(text, "x.json").unwrap();
            assert_eq!(v, text.parse::<f64>().unwrap(), "{text}");
            assert_eq!(serde_json::to_string(&v).unwrap().parse::<f64>().unwrap(), v);
        }
    }
}
