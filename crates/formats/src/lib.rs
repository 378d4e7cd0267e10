//! predgait's own file formats, each defined once as a serde type that both
//! its writer and its readers use. No physics and no solver here: the study
//! crate reads a solve's `summary.json` through this crate without linking
//! the optimization crates.

pub mod error;
pub mod participant;
pub mod personalization;
pub mod predsim_solution;
pub mod sim_config;
pub mod study;
pub mod summary;
mod toml_read;

pub use error::FormatError;
pub use participant::{GaitEvents, Participant, ParticipantFile};
pub use predsim_solution::{CsvTable, PredSimSolution, PredSimSummary};
pub use sim_config::SimConfig;
pub use study::StudyFile;
pub use summary::Summary;
