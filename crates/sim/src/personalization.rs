//! A personalized variant's parameters (personalization.json, written by
//! `predgait personalize`) applied to the problem's settings.

use predgait_formats::personalization::PersonalizationFile;
use predgait_formats::FormatError;
use predgait_ocp::setup::{LimitTorqueOnsets, MuscleOverride, SimulationSettings};
use std::path::{Path, PathBuf};

/// A personalization file and the variant of it to apply.
#[derive(Debug, Clone, PartialEq)]
pub struct PersonalizationChoice {
    pub file: PathBuf,
    pub variant: String,
}

/// Apply `variant`'s muscle parameters (active-force scale, F_max, l_opt,
/// l_s^T) and limit-torque onsets from `path` to `s`.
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
    for (name, c) in &m.coordinates {
        s.limit_torque_onsets.push(LimitTorqueOnsets {
            coordinate: name.clone(),
            lower: c.limit_torque_lower_onset,
            upper: c.limit_torque_upper_onset,
        });
    }
    Ok(())
}
