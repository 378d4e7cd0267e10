//! Errors of the OpenSim file readers: every error names the file, the line
//! and the element path it comes from.

/// A problem in an OpenSim file, shown as `file:line: element: message`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}:{line}: {}{message}", element_prefix(element))]
pub struct OsimError {
    /// File name (or `<string>` when parsed from memory).
    pub file: String,
    /// 1-based line of the offending element (0 when unknown).
    pub line: u32,
    /// Element path, e.g. `Model/ForceSet/Thelen2003Muscle[glut_med1_r]/max_isometric_force`.
    pub element: String,
    /// What is wrong.
    pub message: String,
}

fn element_prefix(element: &str) -> String {
    if element.is_empty() {
        String::new()
    } else {
        format!("{element}: ")
    }
}

pub type Result<T> = std::result::Result<T, OsimError>;
