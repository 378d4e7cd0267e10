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
    /// The subject scale factors of the cost (seed eq. 2–3), the same for
    /// every variant; absent in files written before they were computed
    /// (then the problem keeps the generic model's s₁ = s₄ = 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost_scale_factors: Option<CostScaleFactors>,
}

/// s₁ = 1 / ((M_subject/M_generic)·(L_subject/L_generic)²) on the metabolic
/// term and s₄ = ((M_generic·L_generic)/(M_subject·L_subject))² on the
/// passive-torque term (Van Den Bosch et al. 2025, eq. 2–3), with M the mass
/// (kg) and L the height (m) of the participant and of the generic model.
/// Fields in alphabetical order, as written.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CostScaleFactors {
    pub generic_height: f64,
    pub generic_mass: f64,
    pub s1: f64,
    pub s4: f64,
    pub subject_height: f64,
    pub subject_mass: f64,
}

impl CostScaleFactors {
    /// The factors of eq. 2–3 from the masses (kg) and heights (m).
    pub fn new(subject_mass: f64, subject_height: f64, generic_mass: f64, generic_height: f64) -> CostScaleFactors {
        let (rm, rl) = (subject_mass / generic_mass, subject_height / generic_height);
        CostScaleFactors {
            generic_height,
            generic_mass,
            s1: 1.0 / (rm * rl * rl),
            s4: (1.0 / (rm * rl)).powi(2),
            subject_height,
            subject_mass,
        }
    }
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
        if let Some(c) = &p.cost_scale_factors {
            for (k, x) in [
                ("generic_height", c.generic_height),
                ("generic_mass", c.generic_mass),
                ("s1", c.s1),
                ("s4", c.s4),
                ("subject_height", c.subject_height),
                ("subject_mass", c.subject_mass),
            ] {
                if !(x.is_finite() && x > 0.0) {
                    return Err(crate::FormatError::new(
                        &file,
                        format!("cost_scale_factors.{k}"),
                        format!("expected a finite number > 0, found {x}"),
                    ));
                }
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_factors_of_a_child_against_the_generic_model() {
        // 31 kg and 1.40 m against 62 kg and 1.70 m: s1 = 1/(0.5·(1.4/1.7)²),
        // s4 = (62·1.7/(31·1.4))².
        let c = CostScaleFactors::new(31.0, 1.40, 62.0, 1.70);
        assert!((c.s1 - 2.0 * (1.7f64 / 1.4).powi(2)).abs() < 1e-14);
        assert!((c.s4 - (62.0 * 1.7 / (31.0 * 1.4f64)).powi(2)).abs() < 1e-12);
        let same = CostScaleFactors::new(62.0, 1.7, 62.0, 1.7);
        assert_eq!((same.s1, same.s4), (1.0, 1.0));
    }

    #[test]
    fn files_with_and_without_scale_factors_read() {
        let dir = std::env::temp_dir().join(format!("predgait-formats-personalization-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("personalization.json");
        let mut p =
            PersonalizationFile { models: BTreeMap::from([("GEN".to_string(), VariantParameters::default())]), ..Default::default() };
        std::fs::write(&file, p.to_json()).unwrap();
        assert!(!std::fs::read_to_string(&file).unwrap().contains("cost_scale_factors"));
        assert_eq!(PersonalizationFile::read(&file).unwrap(), p);
        // Short decimals, which JSON reads back exactly.
        p.cost_scale_factors = Some(CostScaleFactors {
            generic_height: 1.7,
            generic_mass: 62.0,
            s1: 2.949,
            s4: 5.898,
            subject_height: 1.4,
            subject_mass: 31.0,
        });
        std::fs::write(&file, p.to_json()).unwrap();
        assert_eq!(PersonalizationFile::read(&file).unwrap(), p);
        let bad = p.to_json().replace("\"subject_mass\": 31.0", "\"subject_mass\": 0.0");
        std::fs::write(&file, bad).unwrap();
        let e = PersonalizationFile::read(&file).unwrap_err().to_string();
        assert!(e.contains("cost_scale_factors.subject_mass"), "{e}");
        let unknown = p.to_json().replace("\"s4\"", "\"s5\": 1.0, \"s4\"");
        std::fs::write(&file, unknown).unwrap();
        assert!(PersonalizationFile::read(&file).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
