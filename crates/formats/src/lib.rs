//! predgait's own file formats, each defined once as a serde type that both
//! its writer and its readers use. No physics and no solver here: the study
//! crate reads a solve's `summary.json` through this crate without linking
//! the optimization crates.

pub mod participant;
pub mod study;

pub use participant::{FormatError, GaitEvents, Participant, ParticipantFile};
pub use study::StudyFile;
