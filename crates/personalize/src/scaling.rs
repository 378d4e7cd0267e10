//! The reference model GEN (seed, "Reference model", eq. 4). The participant's
//! model is taken as already scaled to the participant's anthropometry
//! (OpenSim Scale Tool) unless the participant file gives a `mass` that
//! differs from the model's (by more than [`MASS_TOLERANCE`]); then the model
//! is scaled to that mass with the rules below (ratio r = M_subject/M_model):
//!
//! - body masses × r, inertias × r (segment lengths unchanged);
//! - max isometric forces × r^(2/3) (eq. 4; OpenSim's Scale Tool leaves them);
//! - SmoothSphereHalfSpaceForce stiffness × r: with unchanged sphere radii
//!   the Hertz force is linear in the stiffness, so the static indentation
//!   under body weight stays the same; dissipation and friction unchanged;
//! - passive joint stiffness and damping in the file (SpringGeneralizedForce
//!   stiffness/viscosity, CoordinateLimitForce stiffnesses/damping) × r:
//!   passive torques are kept in proportion to the gravitational torques
//!   M·g·L at unchanged segment lengths L.
//!
//! Segment lengths are not scaled here (scale geometry with OpenSim's Scale
//! Tool and pass the scaled model); PredSim's limit torques, which are not
//! part of the .osim, are not scaled either.

use crate::error::PersonalizeError;
use crate::osim_edit::OsimText;
use predgait_model::Model;

/// Relative mass difference below which the model counts as scaled already.
pub const MASS_TOLERANCE: f64 = 1e-3;

/// One parameter changed by scaling: (component, property, old, new).
pub type ScaleEdit = (String, String, f64, f64);

/// Scale `text` (the model `model`) to `subject_mass`; returns the edits
/// (empty when the model already has that mass).
pub fn scale_to_mass(text: &mut OsimText, model: &Model, subject_mass: f64) -> Result<Vec<ScaleEdit>, PersonalizeError> {
    let m0 = model.mass();
    let r = subject_mass / m0;
    if (r - 1.0).abs() < MASS_TOLERANCE {
        return Ok(Vec::new());
    }
    let mut edits = Vec::new();
    let mut scale = |text: &mut OsimText, comp: String, prop: &str, f: f64| -> Result<(), PersonalizeError> {
        let old = text.get_numbers(&comp, &[prop])?;
        let new: Vec<f64> = old.iter().map(|v| v * f).collect();
        text.set_numbers(&comp, &[prop], &new)?;
        edits.push((comp.clone(), prop.to_string(), old[0], new[0]));
        Ok(())
    };
    for b in model.bodies.iter().skip(1) {
        scale(text, format!("Body:{}", b.name), "mass", r)?;
        scale(text, format!("Body:{}", b.name), "inertia", r)?;
    }
    for m in &model.muscles {
        scale(text, m.name.clone(), "max_isometric_force", r.powf(2.0 / 3.0))?;
    }
    for name in text.names_of("SmoothSphereHalfSpaceForce") {
        scale(text, format!("SmoothSphereHalfSpaceForce:{name}"), "stiffness", r)?;
    }
    for name in text.names_of("SpringGeneralizedForce") {
        for prop in ["stiffness", "viscosity"] {
            scale(text, format!("SpringGeneralizedForce:{name}"), prop, r)?;
        }
    }
    for name in text.names_of("CoordinateLimitForce") {
        for prop in ["upper_stiffness", "lower_stiffness", "damping"] {
            scale(text, format!("CoordinateLimitForce:{name}"), prop, r)?;
        }
    }
    Ok(edits)
}
