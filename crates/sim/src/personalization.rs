//! A personalized variant's parameters (personalization.json, written by
//! `predgait personalize`) applied to the problem's settings.

use predgait_formats::personalization::PersonalizationFile;
use predgait_formats::FormatError;
use predgait_model::Model;
use predgait_ocp::setup::{LimitTorqueOnsets, MuscleOverride, SimulationSettings};
use std::path::{Path, PathBuf};

/// A personalization file and the variant of it to apply.
#[derive(Debug, Clone, PartialEq)]
pub struct PersonalizationChoice {
    pub file: PathBuf,
    pub variant: String,
}

/// Apply `variant`'s muscle parameters (active-force scale, F_max, l_opt,
/// l_s^T), limit-torque onsets and the file's cost scale factors s₁, s₄
/// from `path` to `s`.
pub fn apply_personalization(path: &Path, variant: &str, s: &mut SimulationSettings) -> Result<(), FormatError> {
    let file = path.display().to_string();
    let p = PersonalizationFile::read(path)?;
    let m = p.variant(variant, &file)?;
    for (name, mu) in &m.muscles {
        s.muscle_overrides.push(MuscleOverride {
            muscle: name.clone(),
            active_force_scale: mu.active_force_scale,
            max_isometric_force: mu.max_isometric_force,
            optimal_fiber_length: mu.optimal_fiber_length,
            tendon_slack_length: mu.tendon_slack_length,
        });
    }
    // The cost's subject scale factors (seed eq. 2–3), common to all
    // variants; they replace those of SIM.toml's [weights].
    if let Some(c) = &p.cost_scale_factors {
        s.weights.s1 = c.s1;
        s.weights.s4 = c.s4;
    }
    for (name, c) in &m.coordinates {
        s.limit_torque_onsets.push(LimitTorqueOnsets {
            coordinate: name.clone(),
            lower: c.limit_torque_lower_onset,
            upper: c.limit_torque_upper_onset,
        });
    }
    Ok(())
}

/// Check that `model` is the one `choice` was made for: every muscle
/// parameter the variant gives that the .osim file also holds (F_max, l_opt,
/// l_s^T; `predgait personalize` writes both) must agree, else the file
/// belongs to another model (or another variant).
pub fn check_model(model: &Model, model_file: &Path, choice: &PersonalizationChoice, s: &SimulationSettings) -> Result<(), FormatError> {
    let file = choice.file.display().to_string();
    for o in &s.muscle_overrides {
        let Some(m) = model.muscles.iter().find(|m| m.name == o.muscle) else {
            return Err(FormatError::new(
                &file,
                format!("models.{}.muscles.{}", choice.variant, o.muscle),
                format!("{} has no muscle '{}': the personalization was made for another model", model_file.display(), o.muscle),
            ));
        };
        for (key, given, own) in [
            ("max_isometric_force", o.max_isometric_force, m.max_isometric_force),
            ("optimal_fiber_length", o.optimal_fiber_length, m.optimal_fiber_length),
            ("tendon_slack_length", o.tendon_slack_length, m.tendon_slack_length),
        ] {
            // The .osim text holds the same decimal as the JSON; 1e-9 allows for a rewritten file.
            if let Some(v) = given.filter(|v| (v - own).abs() > 1e-9 * v.abs().max(own.abs())) {
                return Err(FormatError::new(
                    &file,
                    format!("models.{}.muscles.{}.{key}", choice.variant, o.muscle),
                    format!(
                        "{v} but {} has {own}: the personalization's variant {} was made for another model",
                        model_file.display(),
                        choice.variant
                    ),
                ));
            }
        }
    }
    Ok(())
}
