//! The predgait musculoskeletal model: a multibody tree built from an OpenSim
//! model, with kinematics, inverse dynamics and muscle-path geometry written
//! once over a generic [`math::Scalar`] (f64 or dual numbers).
//!
//! Pipeline (see docs/architecture.md): `predgait_osim::OsimModel` →
//! [`Model::from_osim`] → algorithms as free functions over
//! (model, workspace, state): [`kinematics::forward_kinematics`],
//! [`dynamics::inverse_dynamics`], [`path::muscle_geometry`].

/// A digest of this crate's source files (its build script): results of its
/// algorithms kept on disk name the code that computed them.
pub const SOURCE_DIGEST: &str = env!("PREDGAIT_MODEL_SOURCE_DIGEST");

pub mod activation;
pub mod actuator;
pub mod contact;
pub mod dynamics;
pub mod error;
pub mod force_elements;
pub mod function;
pub mod geometry_path;
pub mod kinematics;
pub mod math;
pub mod metabolics;
pub mod model;
pub mod muscle;
pub mod muscle_set;
pub mod muscle_surrogate;
pub mod passive;
pub mod path;
mod path_build;
pub mod report;
pub mod surrogate;
pub mod wrap;

pub use error::ModelError;
pub use model::Model;

use std::path::Path;

/// Read an `.osim` file and build the model; errors name the file and component.
pub fn load_model(path: &Path) -> Result<Model, String> {
    let spec = predgait_osim::read_osim(path).map_err(|e| e.to_string())?;
    Model::from_osim(&spec).map_err(|e| format!("{}: {e}", path.display()))
}
