//! The participant file as `predgait personalize` reads it: the shared definition
//! [`predgait_formats::ParticipantFile`] (keys, types, positive and plausible numbers, the id)
//! plus what personalization needs on top: `model` and `exam` given, and every file named
//! (`model`, `geo_model`, `exam`, `gait`) present. Paths are relative to the participant file;
//! errors name the file and field.

use crate::error::PersonalizeError;
use predgait_formats::ParticipantFile;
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
    /// Walking speed, m/s, when the file gives it (personalization does not use it).
    pub speed: Option<f64>,
    pub exam: PathBuf,
    pub gait: Vec<PathBuf>,
}

/// Read and validate a participant file.
pub fn read_participant(path: &Path) -> Result<Participant, PersonalizeError> {
    let f = ParticipantFile::read(path)?;
    let err = |field: &str, m: String| PersonalizeError::new(path.display().to_string(), format!("participant.{field}"), m);
    let file_at = |field: &str, p: PathBuf| -> Result<PathBuf, PersonalizeError> {
        if p.is_file() {
            Ok(p)
        } else {
            Err(err(field, format!("file '{}' not found", p.display())))
        }
    };
    let model = file_at("model", f.model().ok_or_else(|| err("model", "missing (required)".into()))?)?;
    let geo_model = f.geo_model().map(|p| file_at("geo_model", p)).transpose()?;
    let exam = file_at("exam", f.exam().ok_or_else(|| err("exam", "missing (required)".into()))?)?;
    let gait = f.gait().into_iter().enumerate().map(|(i, p)| file_at(&format!("gait[{i}]"), p)).collect::<Result<_, _>>()?;
    let p = f.participant;
    Ok(Participant {
        source: path.to_path_buf(),
        id: p.id,
        model,
        geo_model,
        mass: p.mass,
        height: p.height,
        model_height: p.model_height,
        speed: p.speed,
        exam,
        gait,
    })
}
