//! The reference model GEN (seed, "Reference model", eq. 4). The participant's
//! model is taken as already scaled to the participant's anthropometry
//! (OpenSim Scale Tool) unless the participant file says otherwise:
//!
//! - `mass` differing from the model's (by more than [`MASS_TOLERANCE`]):
//!   [`scale_to_mass`] with r = M_subject/M_model — body masses and inertias
//!   × r; max isometric forces × r^(2/3) (eq. 4; OpenSim's Scale Tool leaves
//!   them); SmoothSphereHalfSpaceForce stiffness × r (the Hertz force is
//!   linear in the stiffness: same static indentation under body weight;
//!   dissipation and friction unchanged); passive joint stiffness and damping
//!   in the file (SpringGeneralizedForce, CoordinateLimitForce) × r (passive
//!   torques in proportion to the gravitational torques M·g·L).
//! - `height` and `model_height` (the generic model's height) given:
//!   [`scale_lengths`] by s = height/model_height, uniformly for all
//!   segments (rules in its doc).
//!
//! PredSim's limit torques, which are not part of the .osim, are not scaled.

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

/// Function classes whose output is multiplied by scaling the listed property.
const FUNCTION_OUTPUT: &[(&str, &str)] = &[
    ("Constant", "value"),
    ("LinearFunction", "coefficients"),
    ("PolynomialFunction", "coefficients"),
    ("SimmSpline", "y"),
    ("NaturalCubicSpline", "y"),
    ("GCVSpline", "y"),
    ("PiecewiseLinearFunction", "y"),
    ("PiecewiseConstantFunction", "y"),
    ("MultiplierFunction", "scale"),
];

/// Which values a uniform length scaling multiplies by `s` (model frames
/// all scale alike, so every position, length and radius in a body frame).
fn length_property(path: &[(&str, Option<&str>)]) -> bool {
    let n = path.len();
    let tag = path[n - 1].0;
    let parent = if n >= 2 { path[n - 2].0 } else { "" };
    // Outputs of functions driving translations: CustomJoint translation
    // axes and MovingPathPoint locations; the outermost function only.
    for (i, (t, name)) in path.iter().enumerate() {
        let driving = (*t == "TransformAxis" && name.is_some_and(|x| x.starts_with("translation")))
            || (["x_location", "y_location", "z_location"].contains(t) && i >= 1 && path[i - 1].0 == "MovingPathPoint");
        if driving {
            return n == i + 3 && FUNCTION_OUTPUT.contains(&(path[i + 1].0, tag));
        }
    }
    matches!(
        (parent, tag),
        ("PathPoint" | "ConditionalPathPoint" | "MovingPathPoint" | "Marker" | "ContactSphere", "location")
            | ("ContactSphere", "radius")
            | ("Body", "mass_center")
            | ("PhysicalOffsetFrame", "translation")
            | ("WrapCylinder" | "WrapSphere" | "WrapEllipsoid" | "WrapTorus", "translation")
            | ("WrapCylinder" | "WrapSphere", "radius")
            | ("WrapCylinder", "length")
            | ("WrapEllipsoid", "dimensions")
            | ("WrapTorus", "inner_radius" | "outer_radius")
            | ("PointActuator", "point")
            | ("Mesh", "scale_factors")
            | (_, "optimal_fiber_length" | "tendon_slack_length")
    )
}

/// Scale all segment lengths uniformly by `s` (height ratio) in a 4.x model:
/// positions of joint frames, path points (incl. the outputs of
/// MovingPathPoint and CustomJoint translation functions), wrap objects,
/// markers, contact spheres (location and radius), mass centres, visual
/// mesh scales, and optimal fiber / tendon slack lengths (the MTU length
/// scales by `s`, so both keep their share of it, as OpenSim's Scale Tool
/// does). Inertias × s², smooth-sphere stiffness × 1/s² (same relative
/// indentation under weight: F ∝ E·√R·δ^{3/2} ∝ E·s²), passive joint
/// stiffness and damping × s (torque ∝ M·g·L). Combine with
/// [`scale_to_mass`] for the mass ratio. Returns the number of values changed.
pub fn scale_lengths(text: &mut OsimText, s: f64) -> Result<usize, PersonalizeError> {
    let version: u32 = text
        .text
        .split("Version=\"")
        .nth(1)
        .and_then(|t| t.split('"').next())
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| PersonalizeError::new(text.file.clone(), "OpenSimDocument", "no Version attribute"))?;
    if version < 40000 {
        return Err(PersonalizeError::new(
            text.file.clone(),
            "OpenSimDocument",
            format!("length scaling needs an OpenSim 4.x model (Version {version}); open and save it in OpenSim 4 first"),
        ));
    }
    text.scale_where(|path| {
        let n = path.len();
        let (tag, parent) = (path[n - 1].0, if n >= 2 { path[n - 2].0 } else { "" });
        if length_property(path) {
            Some(s)
        } else if (parent, tag) == ("Body", "inertia") {
            Some(s * s)
        } else if (parent, tag) == ("SmoothSphereHalfSpaceForce", "stiffness") {
            Some(1.0 / (s * s))
        } else if matches!(
            (parent, tag),
            ("SpringGeneralizedForce", "stiffness" | "viscosity")
                | ("CoordinateLimitForce", "upper_stiffness" | "lower_stiffness" | "damping")
        ) {
            Some(s)
        } else {
            None
        }
    })
}
