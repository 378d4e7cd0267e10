//! The study's view of a participant TOML (the personalization contract, issue 6): the id, the
//! imposed walking speed, the measured IK trials and — the study's addition — their heel-strike
//! events:
//!
//! ```toml
//! [participant]
//! id = "BCN_CP1"
//! speed = 1.124
//! gait = ["CP4_T0_10_L_IK.mot", "CP4_T0_10_R_IK.mot"]
//!
//! [gait_events."CP4_T0_10_L_IK.mot"]   # heel-strike times (s) per side in that trial
//! left = [1.59, 2.86]
//! right = []
//! ```
//!
//! Other keys (model, exam, …) belong to `predgait personalize`, which reads the same file.

use crate::gait_cycle::TrialEvents;
use crate::toml_util::{self as tu};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone)]
pub struct Participant {
    pub file: PathBuf,
    pub id: String,
    pub speed: f64,
    pub trials: Vec<TrialEvents>,
}

/// Ids name folders of the result store: letters, digits, `_`, `-`, `.` only.
pub fn valid_id(id: &str) -> bool {
    !id.is_empty() && !id.starts_with('.') && id.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
}

pub fn read_participant(path: &Path) -> Result<Participant, String> {
    let file = path.display().to_string();
    let doc = tu::read_table(path)?;
    let p = tu::table(&doc, "participant", path)?.ok_or_else(|| format!("{file}: missing [participant] table"))?;
    let id = tu::string(p, "id", "participant", path)?.ok_or_else(|| format!("{file}: participant.id: missing"))?;
    if !valid_id(&id) {
        return Err(format!("{file}: participant.id: '{id}' may contain only letters, digits, '_', '-', '.'"));
    }
    let speed = tu::number(p, "speed", "participant", path)?.ok_or_else(|| format!("{file}: participant.speed: missing (m/s)"))?;
    if speed <= 0.0 {
        return Err(format!("{file}: participant.speed: must be positive, found {speed}"));
    }
    let gait =
        tu::strings(p, "gait", "participant", path)?.ok_or_else(|| format!("{file}: participant.gait: missing (measured IK trials)"))?;
    if gait.is_empty() {
        return Err(format!("{file}: participant.gait: no trials"));
    }
    let events = tu::table(&doc, "gait_events", path)?.ok_or_else(|| format!("{file}: missing [gait_events] (heel strikes per trial)"))?;
    for k in events.keys() {
        if !gait.contains(k) {
            return Err(format!("{file}: gait_events.\"{k}\": not one of participant.gait"));
        }
    }
    let mut trials = Vec::new();
    for g in &gait {
        let sec = format!("gait_events.\"{g}\"");
        let e = events
            .get(g)
            .and_then(|v| v.as_table())
            .ok_or_else(|| format!("{file}: {sec}: missing (left = […], right = […] heel strikes)"))?;
        tu::check_keys(e, &["left", "right"], &sec, path)?;
        let side = |k: &str| -> Result<Vec<f64>, String> {
            match e.get(k) {
                Some(v) => tu::numbers(v, &format!("{sec}.{k}"), path),
                None => Ok(vec![]),
            }
        };
        trials.push(TrialEvents { file: tu::relative_to(path, g), left: side("left")?, right: side("right")? });
    }
    Ok(Participant { file: path.to_path_buf(), id, speed, trials })
}
