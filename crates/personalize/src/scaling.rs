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
//!
//! The cost's subject scale factors s₁ and s₄ (seed eq. 2–3) come from the
//! same masses and heights: [`cost_scale_factors`].

use crate::error::PersonalizeError;
use crate::osim_edit::OsimText;
use crate::participant::Participant;
use predgait_formats::personalization::CostScaleFactors;
use predgait_model::Model;

/// The generic model's height (m) when the participant file gives no
/// `model_height`. Neither the seed nor PredSim's subject settings state the
/// height of DHondt_et_al_2024_3seg (62.0 kg); 1.70 m is assumed, the value
/// of the participant contract's example. `model_height` overrides it.
pub const DEFAULT_MODEL_HEIGHT: f64 = 1.70;

/// The cost's subject scale factors (Van Den Bosch et al. 2025, eq. 2–3):
/// s₁ = 1 / ((M_subject/M_generic)·(L_subject/L_generic)²) on the metabolic
/// term, s₄ = ((M_generic·L_generic)/(M_subject·L_subject))² on the
/// passive-torque term. The generic model is the participant file's `model`
/// before any scaling: M_generic is its total body mass, L_generic the file's
/// `model_height` or [`DEFAULT_MODEL_HEIGHT`]. The subject's mass and height
/// are the file's `mass` and `height`; where one is absent the generic
/// model's value stands in (that ratio is 1). Returns the factors and a note
/// saying where each figure came from. A non-positive or non-finite mass or
/// height is an error naming the participant file (or the model) and the field.
pub fn cost_scale_factors(part: &Participant, generic: &Model) -> Result<(CostScaleFactors, String), PersonalizeError> {
    let file = part.source.display().to_string();
    let positive = |v: f64, at: &str, file: &str| -> Result<f64, PersonalizeError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(PersonalizeError::new(file, at, format!("must be a positive number, found {v}")))
        }
    };
    let m0 = positive(generic.mass(), "total body mass", &part.model.display().to_string())?;
    let l0 = positive(part.model_height.unwrap_or(DEFAULT_MODEL_HEIGHT), "participant.model_height", &file)?;
    let m = positive(part.mass.unwrap_or(m0), "participant.mass", &file)?;
    let l = positive(part.height.unwrap_or(l0), "participant.height", &file)?;
    let f = CostScaleFactors::new(m, l, m0, l0);
    let source = |given: bool, what: &str| if given { String::new() } else { format!(" ({what})") };
    let note = format!(
        "cost scale factors (eq. 2–3): s1 = {:.6}, s4 = {:.6} from subject {m} kg{}, {l} m{} and generic model {m0:.3} kg (the model's), {l0} m{}",
        f.s1,
        f.s4,
        source(part.mass.is_some(), "no mass: the model's"),
        source(part.height.is_some(), "no height: the generic model's"),
        source(part.model_height.is_some(), "no model_height: predgait's default"),
    );
    Ok((f, note))
}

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

/// The CustomJoint translation axes driven by a translational coordinate,
/// as (joint name, axis name): a coordinate listed in a translation axis and
/// in no rotation axis of any joint (a free root's `pelvis_tx`, `pelvis_ty`,
/// `pelvis_tz`). Such an axis's function maps the coordinate, itself a
/// length, to the translation (typically LinearFunction 1 0, the identity);
/// scaling its output would change what the coordinate means, not a segment
/// length, so it is left as it is — as OpenSim's Scale Tool does. Translation
/// axes without coordinates (constant joint offsets) and those driven by a
/// rotational coordinate (a knee's translation as a spline of the knee angle)
/// give lengths and are scaled.
fn coordinate_translation_axes(text: &OsimText) -> Result<std::collections::HashSet<(String, String)>, PersonalizeError> {
    // `::` renamed as OsimText parses OpenSim's nested class names.
    let parse_text = text.text.replace("::", "__");
    let doc =
        roxmltree::Document::parse(&parse_text).map_err(|e| PersonalizeError::new(text.file.clone(), "", format!("invalid XML: {e}")))?;
    let coords_of = |axis: roxmltree::Node| -> Vec<String> {
        axis.children()
            .find(|c| c.is_element() && c.tag_name().name() == "coordinates")
            .and_then(|c| c.text())
            .map(|t| t.split_whitespace().map(str::to_string).collect())
            .unwrap_or_default()
    };
    let axes: Vec<roxmltree::Node> = doc.descendants().filter(|n| n.is_element() && n.tag_name().name() == "TransformAxis").collect();
    let rotational: std::collections::HashSet<String> =
        axes.iter().filter(|a| a.attribute("name").is_some_and(|x| x.starts_with("rotation"))).flat_map(|a| coords_of(*a)).collect();
    let mut out = std::collections::HashSet::new();
    for a in &axes {
        let Some(axis) = a.attribute("name").filter(|x| x.starts_with("translation")) else { continue };
        let Some(joint) = a.ancestors().find(|p| p.is_element() && p.tag_name().name() == "CustomJoint").and_then(|j| j.attribute("name"))
        else {
            continue;
        };
        let coords = coords_of(*a);
        if !coords.is_empty() && coords.iter().all(|c| !rotational.contains(c)) {
            out.insert((joint.to_string(), axis.to_string()));
        }
    }
    Ok(out)
}

/// Which values a uniform length scaling multiplies by `s` (model frames
/// all scale alike, so every position, length and radius in a body frame).
/// `kept`: the translation axes driven by translational coordinates
/// ([`coordinate_translation_axes`]), whose functions are not scaled.
fn length_property(path: &[(&str, Option<&str>)], kept: &std::collections::HashSet<(String, String)>) -> bool {
    let n = path.len();
    let tag = path[n - 1].0;
    let parent = if n >= 2 { path[n - 2].0 } else { "" };
    // Outputs of functions driving translations: CustomJoint translation
    // axes and MovingPathPoint locations; the outermost function only.
    for (i, (t, name)) in path.iter().enumerate() {
        let axis = name.filter(|x| *t == "TransformAxis" && x.starts_with("translation"));
        if let Some(axis) = axis {
            let joint = path[..i].iter().rev().find(|(t, _)| *t == "CustomJoint").and_then(|(_, j)| *j).unwrap_or("");
            if kept.contains(&(joint.to_string(), axis.to_string())) {
                return false;
            }
        }
        let driving =
            axis.is_some() || (["x_location", "y_location", "z_location"].contains(t) && i >= 1 && path[i - 1].0 == "MovingPathPoint");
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
/// MovingPathPoint and CustomJoint translation functions, except those of
/// axes driven by a translational coordinate: a free root's own
/// translations stay the identity), wrap objects,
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
    let kept = coordinate_translation_axes(text)?;
    text.scale_where(|path| {
        let n = path.len();
        let (tag, parent) = (path[n - 1].0, if n >= 2 { path[n - 2].0 } else { "" });
        if length_property(path, &kept) {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn participant(mass: Option<f64>, height: Option<f64>, model_height: Option<f64>) -> Participant {
        Participant {
            source: "P.toml".into(),
            id: "P".into(),
            model: "m.osim".into(),
            geo_model: None,
            mass,
            height,
            model_height,
            speed: None,
            exam: "e.csv".into(),
            gait: Vec::new(),
        }
    }

    fn model() -> Model {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim");
        predgait_model::load_model(&p).expect("run scripts/fetch-models.sh")
    }

    #[test]
    fn cost_scale_factors_follow_eq_2_and_3() {
        let m = model();
        let m0 = m.mass();
        let (c, note) = cost_scale_factors(&participant(Some(31.0), Some(1.40), Some(1.70)), &m).unwrap();
        let (rm, rl) = (31.0 / m0, 1.40 / 1.70);
        assert!((c.s1 - 1.0 / (rm * rl * rl)).abs() < 1e-14 * c.s1);
        assert!((c.s4 - (1.0 / (rm * rl)).powi(2)).abs() < 1e-14 * c.s4);
        assert!(note.contains("s1 = ") && !note.contains("default"), "{note}");
        // No model_height: predgait's default generic height, said in the note.
        let (c, note) = cost_scale_factors(&participant(Some(31.0), Some(1.40), None), &m).unwrap();
        assert_eq!(c.generic_height, DEFAULT_MODEL_HEIGHT);
        assert!(note.contains("no model_height"), "{note}");
        // Neither mass nor height: the generic model's own, s1 = s4 = 1.
        let (c, _) = cost_scale_factors(&participant(None, None, None), &m).unwrap();
        assert_eq!((c.s1, c.s4, c.subject_mass, c.subject_height), (1.0, 1.0, m0, DEFAULT_MODEL_HEIGHT));
    }

    #[test]
    fn non_positive_masses_and_heights_are_errors_naming_the_field() {
        let m = model();
        for (p, field) in [
            (participant(Some(0.0), None, None), "participant.mass"),
            (participant(Some(-31.0), None, None), "participant.mass"),
            (participant(None, Some(-1.4), None), "participant.height"),
            (participant(None, Some(1.4), Some(f64::NAN)), "participant.model_height"),
        ] {
            let e = cost_scale_factors(&p, &m).unwrap_err();
            assert_eq!((e.file.as_str(), e.field.as_str()), ("P.toml", field), "{e}");
        }
    }
}
