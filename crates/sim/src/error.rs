//! What can go wrong in a simulation: a settings file, a file system
//! operation, the problem's set-up (model, guess), IPOPT, or a solve run by
//! another process.

use predgait_formats::FormatError;
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Format(#[from] FormatError),
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The model, the problem's set-up or the guess.
    #[error("{0}")]
    Problem(String),
    /// IPOPT refused or failed.
    #[error("{0}")]
    Solver(String),
    /// A solve run by a child process failed; its last line of error output.
    #[error("{0}")]
    Child(String),
    /// One guess of several failed.
    #[error("guess {index} ({guess}): {source}")]
    Guess {
        index: usize,
        guess: String,
        #[source]
        source: Box<SimError>,
    },
}

impl SimError {
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        SimError::Io { path: path.into(), source }
    }
}
