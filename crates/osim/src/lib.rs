//! OpenSim file formats for predgait: `.osim` models parsed into typed
//! structs ([`spec`]), motions ([`storage`]) and marker trajectories ([`trc`]),
//! with errors that name the file, line and element.
//!
//! This crate knows nothing of physics; `predgait-model` builds a computable
//! model from an [`OsimModel`].

pub mod error;
pub mod input;
pub mod read;
pub mod spec;
pub mod storage;
pub mod trc;
mod xml;

pub use error::{OsimError, Result};
pub use input::read_text_file;
pub use read::{parse_function, parse_osim, read_osim};
pub use spec::*;
pub use storage::{parse_storage, read_storage, write_storage, Storage};
pub use trc::{parse_trc, read_trc, Trc};
