//! The participant file (TOML, issue #6 contract): the model(s), anthropometry,
//! imposed speed, clinical exam and measured gait trials. Paths are relative
//! to the participant file. Unknown keys, wrong types, non-positive numbers
//! and missing files are errors naming the file and field.
//!
//! ```toml
//! [participant]
//! id = "BCN_CP1"
//! model = "BCN_CP1_PredSim.osim"  # scaled (or generic) model: the GEN source
//! geo_model = "BCN_CP1_GEO.osim"  # optional MRI-informed model
//! mass = 31.0                     # kg (optional: the model's mass)
//! height = 1.40                   # m (optional)
//! model_height = 1.70             # m (optional: the generic model's height;
//!                                 #  with `height`, lengths scale by their ratio)
//! speed = 1.124                   # m/s
//! exam = "CE_BCN_CP1.xlsx"        # .xlsx, .csv or .toml
//! gait = ["CP4_T0_10_L_IK.mot"]
//! ```

use crate::error::PersonalizeError;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq)]
pub struct Participant {
    /// The participant file itself.
    pub source: PathBuf,
    pub id: String,
    pub model: PathBuf,
    pub geo_model: Option<PathBuf>,
    /// Subject mass (kg); None: the model's mass (the model is already scaled).
    pub mass: Option<f64>,
    pub height: Option<f64>,
    /// Height of the (generic) model; with `height`, segment lengths are scaled.
    pub model_height: Option<f64>,
    pub speed: f64,
    pub exam: PathBuf,
    pub gait: Vec<PathBuf>,
}

const KEYS: &[&str] = &["id", "model", "geo_model", "mass", "height", "model_height", "speed", "exam", "gait"];

/// Read and validate a participant file.
pub fn read_participant(path: &Path) -> Result<Participant, PersonalizeError> {
    let file = path.display().to_string();
    let err = |field: &str, m: String| PersonalizeError::new(file.clone(), field, m);
    let text = std::fs::read_to_string(path).map_err(|e| err("", format!("cannot read file: {e}")))?;
    let doc: toml::Table = text.parse().map_err(|e| err("", format!("invalid TOML: {e}")))?;
    // [gait_events] belongs to the study (heel strikes per trial; read by
    // predgait-study); anything else is an error.
    for k in doc.keys() {
        if k != "participant" && k != "gait_events" {
            return Err(err(k, "unknown table or key (expected [participant] and optionally [gait_events])".into()));
        }
    }
    let t = doc.get("participant").and_then(|v| v.as_table()).ok_or_else(|| err("participant", "missing [participant] table".into()))?;
    for k in t.keys() {
        if !KEYS.contains(&k.as_str()) {
            return Err(err(&format!("participant.{k}"), format!("unknown key (known: {})", KEYS.join(", "))));
        }
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let field = |k: &str| format!("participant.{k}");
    let string = |k: &str| -> Result<Option<String>, PersonalizeError> {
        match t.get(k) {
            None => Ok(None),
            Some(toml::Value::String(s)) if !s.trim().is_empty() => Ok(Some(s.clone())),
            Some(v) => Err(err(&field(k), format!("expected a non-empty string, found {v}"))),
        }
    };
    let file_at = |k: &str, s: &str| -> Result<PathBuf, PersonalizeError> {
        let p = dir.join(s);
        if p.is_file() {
            Ok(p)
        } else {
            Err(err(&field(k), format!("file '{}' not found", p.display())))
        }
    };
    let number = |k: &str| -> Result<Option<f64>, PersonalizeError> {
        let v = match t.get(k) {
            None => return Ok(None),
            Some(toml::Value::Float(f)) => *f,
            Some(toml::Value::Integer(i)) => *i as f64,
            Some(v) => return Err(err(&field(k), format!("expected a number, found {v}"))),
        };
        if !(v.is_finite() && v > 0.0) {
            return Err(err(&field(k), format!("must be a positive number, found {v}")));
        }
        Ok(Some(v))
    };
    let required = |k: &str| -> Result<String, PersonalizeError> { string(k)?.ok_or_else(|| err(&field(k), "missing (required)".into())) };
    let id = required("id")?;
    let model = file_at("model", &required("model")?)?;
    let geo_model = string("geo_model")?.map(|s| file_at("geo_model", &s)).transpose()?;
    let mass = number("mass")?;
    let height = number("height")?;
    let model_height = number("model_height")?;
    let speed = number("speed")?.ok_or_else(|| err(&field("speed"), "missing (required)".into()))?;
    if mass.is_some_and(|m| !(1.0..=300.0).contains(&m)) {
        return Err(err(&field("mass"), format!("mass must be in [1, 300] kg, found {}", mass.unwrap())));
    }
    if height.is_some_and(|h| !(0.3..=2.5).contains(&h)) {
        return Err(err(&field("height"), format!("height must be in [0.3, 2.5] m, found {}", height.unwrap())));
    }
    if let Some(h) = model_height.filter(|h| !(0.3..=2.5).contains(h)) {
        return Err(err(&field("model_height"), format!("height must be in [0.3, 2.5] m, found {h}")));
    }
    if model_height.is_some() && height.is_none() {
        return Err(err(&field("model_height"), "given without the participant's height".into()));
    }
    if speed > 5.0 {
        return Err(err(&field("speed"), format!("walking speed must be at most 5 m/s, found {speed}")));
    }
    let exam = file_at("exam", &required("exam")?)?;
    let gait = match t.get("gait") {
        None => Vec::new(),
        Some(toml::Value::Array(a)) => a
            .iter()
            .enumerate()
            .map(|(i, v)| match v {
                toml::Value::String(s) => file_at(&format!("gait[{i}]"), s),
                other => Err(err(&field(&format!("gait[{i}]")), format!("expected a file name, found {other}"))),
            })
            .collect::<Result<_, _>>()?,
        Some(v) => return Err(err(&field("gait"), format!("expected an array of file names, found {v}"))),
    };
    Ok(Participant { source: path.to_path_buf(), id, model, geo_model, mass, height, model_height, speed, exam, gait })
}
