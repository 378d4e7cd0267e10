//! The study's view of a participant TOML: the id, the imposed walking speed, the measured IK
//! trials and their heel-strike events (`[gait_events."TRIAL"]`, typed in or detected from a GRF
//! file). The file is defined once in [`predgait_formats::participant`], which checks keys, types
//! and values for `predgait personalize` and the study alike; the study requires on top that
//! `gait` lists at least one trial and that every trial has its `[gait_events]` table, and it
//! detects GRF heel strikes here (they need the trial's time range).

use crate::gait_cycle::TrialEvents;
use predgait_formats::{FormatError, GaitEvents, ParticipantFile};
use std::path::{Path, PathBuf};

pub use predgait_formats::participant::valid_id;

#[derive(Debug, Clone)]
pub struct Participant {
    pub file: PathBuf,
    pub id: String,
    pub speed: f64,
    pub trials: Vec<TrialEvents>,
}

/// Read a participant file and its gait events (heel strikes from GRF files detected).
pub fn read_participant(path: &Path) -> Result<Participant, FormatError> {
    let f = ParticipantFile::read(path)?;
    let file = path.display().to_string();
    let err = |field: &str, m: &str| FormatError::new(&file, field, m);
    let gait = f.participant.gait.as_deref().ok_or_else(|| err("participant.gait", "missing (measured IK trials)"))?;
    if gait.is_empty() {
        return Err(err("participant.gait", "no trials"));
    }
    if f.gait_events.is_none() {
        return Err(err("", "missing [gait_events] (heel strikes per trial)"));
    }
    let mut trials = Vec::new();
    for g in gait {
        let sec = format!("gait_events.\"{}\"", g.display());
        let e = f.events(g).ok_or_else(|| err(&sec, "missing (left = […], right = […] heel strikes)"))?;
        let trial = f.resolve(g);
        // A typed-in list wins; else the GRF column (required by the shared validation when `grf`
        // is given); else no heel strikes on that side.
        let side = |list: &Option<Vec<f64>>, column: &Option<String>| -> Result<Vec<f64>, FormatError> {
            match (list, column) {
                (Some(l), _) => Ok(l.clone()),
                (None, Some(col)) => grf_heel_strikes(&f, e, &trial, col).map_err(|m| err(&sec, &m)),
                (None, None) => Ok(Vec::new()),
            }
        };
        let left = side(&e.left, &e.grf_left)?;
        let right = side(&e.right, &e.grf_right)?;
        trials.push(TrialEvents { file: trial.clone(), left, right });
    }
    let p = f.participant;
    Ok(Participant { file: path.to_path_buf(), id: p.id, speed: p.speed, trials })
}

/// Heel strikes within the trial's time range from column `column` of the events' GRF file.
fn grf_heel_strikes(f: &ParticipantFile, e: &GaitEvents, trial: &Path, column: &str) -> Result<Vec<f64>, String> {
    let grf = f.resolve(e.grf.as_deref().ok_or("grf_left / grf_right need grf = \"FILE.mot\"")?);
    let st = predgait_osim::read_storage(trial).map_err(|e| e.to_string())?;
    let time = st.time().ok_or_else(|| format!("{}: no 'time' column", trial.display()))?;
    let (Some(&t0), Some(&t1)) = (time.first(), time.last()) else {
        return Err(format!("{}: no data rows", trial.display()));
    };
    crate::gait_events::heel_strikes_from_grf(&grf, column, e.threshold(), t0, t1)
}
