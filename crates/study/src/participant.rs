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
//! or, per trial, heel strikes detected from measured ground reaction forces (vertical force onset;
//! sides with an explicit list keep it):
//!
//! ```toml
//! [gait_events."walk01_IK.mot"]
//! grf = "walk01_grf.mot"
//! grf_left = "2_ground_force_vy"       # the column under the left foot
//! grf_right = "1_ground_force_vy"
//! grf_threshold = 20.0                 # N (default 20)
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
        tu::check_keys(e, &["left", "right", "grf", "grf_left", "grf_right", "grf_threshold"], &sec, path)?;
        let trial = tu::relative_to(path, g);
        let grf = tu::string(e, "grf", &sec, path)?.map(|f| tu::relative_to(path, &f));
        let threshold = tu::number(e, "grf_threshold", &sec, path)?.unwrap_or(crate::gait_events::DEFAULT_THRESHOLD_N);
        if grf.is_none() && ["grf_left", "grf_right", "grf_threshold"].iter().any(|k| e.contains_key(*k)) {
            return Err(format!("{file}: {sec}: grf_left / grf_right / grf_threshold need grf = \"FILE.mot\""));
        }
        let side = |k: &str| -> Result<Vec<f64>, String> {
            if let Some(v) = e.get(k) {
                return tu::numbers(v, &format!("{sec}.{k}"), path);
            }
            let Some(grf) = &grf else { return Ok(vec![]) };
            let col = tu::string(e, &format!("grf_{k}"), &sec, path)?
                .ok_or_else(|| format!("{file}: {sec}.grf_{k}: missing (the GRF column under the {k} foot), or give {k} = [...]"))?;
            let st = predgait_osim::read_storage(&trial).map_err(|e| e.to_string())?;
            let time = st.time().ok_or_else(|| format!("{}: no 'time' column", trial.display()))?;
            let (Some(&t0), Some(&t1)) = (time.first(), time.last()) else {
                return Err(format!("{}: no data rows", trial.display()));
            };
            crate::gait_events::heel_strikes_from_grf(grf, &col, threshold, t0, t1).map_err(|err| format!("{file}: {sec}: {err}"))
        };
        trials.push(TrialEvents { file: trial.clone(), left: side("left")?, right: side("right")? });
    }
    Ok(Participant { file: path.to_path_buf(), id, speed, trials })
}
