//! personalization.json, written by `predgait personalize` beside the eight
//! .osim files and read by `predgait simulate --personalization FILE
//! --variant V`: every muscle and every limit-torque coordinate of every
//! variant (GEN, W, C, G, WC, WG, CG, WCG), and the changes relative to GEN
//! with the exam values behind them. The active-force scale (weakness, seed
//! eq. 5) and the limit-torque onsets exist only here, not in the .osim files.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PersonalizationFile {
    /// Variant name → its parameters.
    pub models: BTreeMap<String, VariantParameters>,
    #[serde(default)]
    pub changes: Vec<Change>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantParameters {
    /// Muscle name → its parameters.
    #[serde(default)]
    pub muscles: BTreeMap<String, MuscleParameters>,
    /// Coordinate name → PredSim's limit-torque onsets (rad).
    #[serde(default)]
    pub coordinates: BTreeMap<String, LimitTorqueOnsets>,
}

/// A muscle's parameters (None: the model's own). Fields in alphabetical
/// order, as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MuscleParameters {
    /// Scale of the active fiber force (weakness).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub active_force_scale: Option<f64>,
    /// N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_isometric_force: Option<f64>,
    /// m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimal_fiber_length: Option<f64>,
    /// m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tendon_slack_length: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitTorqueOnsets {
    pub limit_torque_lower_onset: f64,
    pub limit_torque_upper_onset: f64,
}

/// One parameter changed relative to GEN (GEN's: relative to the input
/// model). Fields in alphabetical order, as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Change {
    pub exam_field: Option<String>,
    pub exam_value: Option<f64>,
    pub model: String,
    pub new: f64,
    pub old: f64,
    pub parameter: String,
    pub target: String,
}

impl PersonalizationFile {
    pub fn read(path: &Path) -> Result<PersonalizationFile, crate::FormatError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| crate::FormatError::new(&file, "", e.to_string()))?;
        let p: PersonalizationFile = crate::FormatError::from_json(&text, &file)?;
        for (v, m) in &p.models {
            for (name, mu) in &m.muscles {
                for (k, x) in [
                    ("active_force_scale", mu.active_force_scale),
                    ("max_isometric_force", mu.max_isometric_force),
                    ("optimal_fiber_length", mu.optimal_fiber_length),
                    ("tendon_slack_length", mu.tendon_slack_length),
                ] {
                    if x.is_some_and(|x| !(x.is_finite() && x >= 0.0)) {
                        return Err(crate::FormatError::new(
                            &file,
                            format!("models.{v}.muscles.{name}.{k}"),
                            "expected a finite number ≥ 0",
                        ));
                    }
                }
            }
        }
        Ok(p)
    }

    /// The parameters of `variant`; the error lists the variants the file has.
    pub fn variant(&self, variant: &str, file: &str) -> Result<&VariantParameters, crate::FormatError> {
        self.models.get(variant).ok_or_else(|| {
            let has: Vec<&str> = self.models.keys().map(String::as_str).collect();
            crate::FormatError::new(file, "models", format!("no model variant '{variant}' (has: {})", has.join(", ")))
        })
    }

    /// The JSON text (pretty-printed, with a final newline).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("JSON of finite numbers") + "\n"
    }
}
