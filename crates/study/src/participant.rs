//! The study's view of a participant TOML: the id, the imposed walking speed, the measured IK
//! trials and their heel-strike events (`[gait_events."TRIAL"]`, typed in or detected from a GRF
//! file). The file is defined once in [`predgait_formats::participant`], which checks keys, types
//! and values for `predgait personalize` and the study alike; the study requires on top that
//! `gait` lists at least one trial and that every trial has its `[gait_events]` table.
//!
//! Everything the analysis will need from the measured gait is checked here, when the study is
//! read and before anything runs: every trial is read (it exists, is an OpenSim storage with a
//! strictly increasing time and at least one of the study's coordinates), GRF heel strikes are
//! detected (the GRF file and its columns exist), every heel strike lies within its trial's time
//! range and each side's are strictly increasing, and each side has at least one gait cycle (two
//! heel strikes in one trial). Errors name the participant file, the trial's `gait_events` entry
//! and the problem.

use crate::dofs::Side;
use crate::gait_cycle::{check_heel_strikes, read_trial, TrialEvents};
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

/// Read a participant file, its gait trials and their events (heel strikes from GRF files
/// detected), checking them as the module doc says.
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
        let path = f.resolve(g);
        let trial = read_trial(&path).map_err(|m| err(&sec, &m))?;
        let (t0, t1) = (trial.time[0], *trial.time.last().expect("read_trial keeps at least two samples"));
        // A typed-in list wins; else the GRF column (required by the shared validation when `grf`
        // is given); else no heel strikes on that side.
        let side = |side: Side, list: &Option<Vec<f64>>, column: &Option<String>| -> Result<Vec<f64>, FormatError> {
            let (hs, key) = match (list, column) {
                (Some(l), _) => (l.clone(), side.name().to_string()),
                (None, Some(col)) => (grf_heel_strikes(&f, e, col, t0, t1).map_err(|m| err(&sec, &m))?, format!("grf_{}", side.name())),
                (None, None) => return Ok(Vec::new()),
            };
            check_heel_strikes(&trial, side, &hs).map_err(|m| err(&format!("{sec}.{key}"), &m))?;
            Ok(hs)
        };
        let left = side(Side::Left, &e.left, &e.grf_left)?;
        let right = side(Side::Right, &e.right, &e.grf_right)?;
        trials.push(TrialEvents { file: path, left, right });
    }
    for s in Side::BOTH {
        let strikes = |t: &TrialEvents| if s == Side::Left { t.left.len() } else { t.right.len() };
        if trials.iter().all(|t| strikes(t) < 2) {
            let counts: Vec<String> = gait.iter().zip(&trials).map(|(g, t)| format!("{}: {}", g.display(), strikes(t))).collect();
            return Err(err(
                "gait_events",
                &format!(
                    "no {side} gait cycle can be cut: a cycle needs two {side} heel strikes in one trial ({side} heel strikes per trial: {})",
                    counts.join(", "),
                    side = s.name()
                ),
            ));
        }
    }
    let p = f.participant;
    Ok(Participant { file: path.to_path_buf(), id: p.id, speed: p.speed, trials })
}

/// Heel strikes within the trial's time range `[t0, t1]` from column `column` of the events' GRF file.
fn grf_heel_strikes(f: &ParticipantFile, e: &GaitEvents, column: &str, t0: f64, t1: f64) -> Result<Vec<f64>, String> {
    let grf = f.resolve(e.grf.as_deref().ok_or("grf_left / grf_right need grf = \"FILE.mot\"")?);
    crate::gait_events::heel_strikes_from_grf(&grf, column, e.threshold(), t0, t1)
}
