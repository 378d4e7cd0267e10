//! The study's view of a participant TOML: the id, the walking speed, the measured IK trials and
//! their gait events (`[gait_events."TRIAL"]`: detected from marker trajectories, detected from a
//! GRF file, or typed in). The file is defined once in [`predgait_formats::participant`], which
//! checks keys, types and values for `predgait personalize` and the study alike; the study
//! requires on top that `gait` lists at least one trial and that every trial has its
//! `[gait_events]` table.
//!
//! Everything the analysis will need from the measured gait is checked here, when the study is
//! read and before anything runs: every trial is read (it exists, is an OpenSim storage with a
//! strictly increasing time and at least one of the study's coordinates), events are detected
//! (the marker or GRF file and its markers or columns exist), typed and GRF heel strikes lie
//! within their trial's time range and each side's are strictly increasing, the strides are cut
//! (those beyond the IK's frames or with failed IK — angles beyond the `model`'s ranges,
//! [`crate::ik_check`] — rejected with a note) and each side keeps at least one. Without
//! `participant.speed`, the speed is measured from the marker trials over the strides used
//! ([`crate::walking_speed`], at least [`MIN_SPEED_STRIDES`]). Errors name the participant file,
//! the trial's `gait_events` entry and the problem.

use crate::dofs::Side;
use crate::gait_cycle::{check_heel_strikes, measured_gait, read_trial, EventSource, MeasuredGait, TrialEvents};
use crate::ik_check::IkRanges;
use crate::marker_events::{detect, side_index, MarkerEvents, MarkerNames};
use crate::walking_speed::{average_speed, forward_position, WalkingSpeed, MIN_SPEED_STRIDES};
use predgait_formats::{FormatError, GaitEvents, ParticipantFile};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub use predgait_formats::participant::valid_id;

#[derive(Debug, Clone)]
pub struct Participant {
    pub file: PathBuf,
    pub id: String,
    /// The speed simulated, m/s: `participant.speed`, else [`Participant::measured_speed`].
    pub speed: f64,
    /// Walking speed measured from the marker trials over the strides used (`None` without them).
    pub measured_speed: Option<WalkingSpeed>,
    pub trials: Vec<TrialEvents>,
    /// The strides cut from the trials, with those rejected.
    pub measured: MeasuredGait,
    /// What the event detection and the stride checks noted (shown in the report).
    pub notes: Vec<String>,
}

impl Participant {
    /// The trial of the `measured` guess: the first with a stride used (a trial whose IK failed
    /// throughout, or that holds no complete stride, is not a gait to start from).
    pub fn measured_guess(&self) -> &Path {
        let i = self.measured.used.first().map_or(0, |s| s.trial);
        &self.trials[i].file
    }
}

/// Read a participant file, its gait trials and their events, checking them as the module doc says.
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
    let mut notes = Vec::new();
    // Marker files detected once each (a trial's left and right IK share one).
    let mut detected: Detected = BTreeMap::new();
    let trials = gait.iter().map(|g| trial_events(&f, &file, g, &mut detected, &mut notes)).collect::<Result<Vec<_>, _>>()?;
    let ranges = match f.model() {
        Some(m) => Some(IkRanges::from_model(&m).map_err(|x| err("participant.model", &format!("reading the coordinate ranges: {x}")))?),
        None => {
            notes.push("participant.model not given: IK angles not checked against the model's ranges".into());
            None
        }
    };
    let measured = measured_gait(&trials, ranges.as_ref(), &file).map_err(|m| err("gait_events", &m))?;
    for s in Side::BOTH {
        if !measured.used.iter().any(|x| x.side == s) {
            let side = s.name();
            let rejected: Vec<&str> =
                measured.rejected.iter().filter(|r| r.contains(&format!(": {side} stride "))).map(String::as_str).collect();
            let message = if rejected.is_empty() {
                let counts: Vec<String> =
                    gait.iter().zip(&trials).map(|(g, t)| format!("{}: {}", g.display(), t.heel_strikes(s).len())).collect();
                format!(
                    "no {side} gait cycle can be cut: a cycle needs two {side} heel strikes in one trial ({side} heel strikes per trial: {})",
                    counts.join(", ")
                )
            } else {
                format!("no {side} stride can be used: {}", rejected.join("; "))
            };
            return Err(err("gait_events", &message));
        }
    }
    let by_trial: Vec<Option<&(predgait_osim::Trc, MarkerEvents)>> =
        gait.iter().map(|g| f.events(g).and_then(|e| e.markers.as_deref().map(|m| &detected[&(f.resolve(m), marker_names(e))]))).collect();
    let measured_speed = marker_speed(&trials, &measured, &by_trial, &mut notes);
    let speed = match (f.participant.speed, measured_speed) {
        (Some(v), _) => v,
        (None, Some(m)) if m.strides >= MIN_SPEED_STRIDES => m.speed,
        (None, Some(m)) => {
            return Err(err(
                "participant.speed",
                &format!(
                    "missing, and the marker trials give the speed over {} strides only (the seed's rule: at least {MIN_SPEED_STRIDES})",
                    m.strides
                ),
            ))
        }
        (None, None) => return Err(err("participant.speed", "missing, and no marker trial to measure it from (give speed = M_PER_S)")),
    };
    if !(speed > 0.0 && speed <= 5.0) {
        return Err(err(
            "participant.speed",
            &format!("measured from the markers as {speed:.3} m/s, outside (0, 5]: give speed = M_PER_S"),
        ));
    }
    Ok(Participant { file: path.to_path_buf(), id: f.participant.id, speed, measured_speed, trials, measured, notes })
}

/// Marker trials read and their events detected, by file and marker names.
type Detected = BTreeMap<(PathBuf, MarkerNames), (predgait_osim::Trc, MarkerEvents)>;

/// The events of gait trial `g` (as written in `participant.gait`), each side from its one source.
fn trial_events(
    f: &ParticipantFile,
    file: &str,
    g: &Path,
    detected: &mut Detected,
    notes: &mut Vec<String>,
) -> Result<TrialEvents, FormatError> {
    let err = |field: &str, m: &str| FormatError::new(file, field, m);
    let sec = format!("gait_events.\"{}\"", g.display());
    let e = f.events(g).ok_or_else(|| err(&sec, "missing (markers = \"FILE.trc\", or left = […], right = […] heel strikes)"))?;
    let path = f.resolve(g);
    let trial = read_trial(&path).map_err(|m| err(&sec, &m))?;
    let (t0, t1) = (trial.time[0], *trial.time.last().expect("read_trial keeps at least two samples"));
    let markers = e.markers.as_deref().map(|m| (f.resolve(m), marker_names(e)));
    if let Some(key) = &markers {
        if !detected.contains_key(key) {
            let (m, names) = key;
            let trc = predgait_osim::read_trc(m).map_err(|x| err(&format!("{sec}.markers"), &x.to_string()))?;
            let ev = detect(&trc, names, &m.display().to_string()).map_err(|x| err(&format!("{sec}.markers"), &x))?;
            notes.extend(ev.notes.iter().cloned());
            detected.insert(key.clone(), (trc, ev));
        }
    }
    let mut te = TrialEvents::typed(path.clone(), Vec::new(), Vec::new());
    te.markers = markers.as_ref().map(|m| m.0.clone());
    for side in Side::BOTH {
        let s = side_index(side);
        let (list, column) = match side {
            Side::Left => (&e.left, &e.grf_left),
            Side::Right => (&e.right, &e.grf_right),
        };
        // One source per side (the shared validation refuses two), in the order of preference.
        let (hs, source) = if e.from_markers(side.name()) {
            let ev = &detected[markers.as_ref().expect("from_markers needs markers")].1;
            te.toe_offs[s] = ev.sides[s].toe_offs.clone();
            (ev.sides[s].heel_strikes.clone(), EventSource::Markers)
        } else if let Some(col) = column.as_ref().filter(|_| list.is_none()) {
            let hs = grf_heel_strikes(f, e, col, t0, t1).map_err(|m| err(&sec, &m))?;
            check_heel_strikes(&trial, side, &hs).map_err(|m| err(&format!("{sec}.grf_{}", side.name()), &m))?;
            (hs, EventSource::ForcePlate)
        } else if let Some(l) = list {
            check_heel_strikes(&trial, side, l).map_err(|m| err(&format!("{sec}.{}", side.name()), &m))?;
            (l.clone(), EventSource::Typed)
        } else {
            continue;
        };
        te.sources[s] = (!hs.is_empty()).then_some(source);
        match side {
            Side::Left => te.left = hs,
            Side::Right => te.right = hs,
        }
    }
    Ok(te)
}

/// The seed's walking speed over the strides used whose events come from markers.
fn marker_speed(
    trials: &[TrialEvents],
    measured: &MeasuredGait,
    detected: &[Option<&(predgait_osim::Trc, MarkerEvents)>],
    notes: &mut Vec<String>,
) -> Option<WalkingSpeed> {
    let mut strides = Vec::new();
    for s in &measured.used {
        let te = &trials[s.trial];
        let (Some(m), Some(EventSource::Markers), Some((trc, ev))) = (&te.markers, te.source(s.side), detected[s.trial]) else { continue };
        let at = |t| forward_position(&trc.time, &ev.sacrum, &ev.frame.forward, t);
        match (at(s.start), at(s.end)) {
            (Some(a), Some(b)) => strides.push((b - a, s.end - s.start)),
            _ => notes.push(format!(
                "{}: {} stride {:.2}–{:.2} s: a PSIS marker is in a gap at a heel strike; not in the walking speed",
                m.display(),
                s.side.name(),
                s.start,
                s.end
            )),
        }
    }
    average_speed(&strides)
}

/// The marker names of a trial's `[gait_events]` (Plug-in Gait's where not given; the shared
/// validation has checked that each list holds two names).
fn marker_names(e: &GaitEvents) -> MarkerNames {
    let d = MarkerNames::default();
    let pair = |v: &Option<Vec<String>>, d: [String; 2]| v.as_ref().map_or(d, |v| [v[0].clone(), v[1].clone()]);
    MarkerNames { heel: pair(&e.heel_markers, d.heel), toe: pair(&e.toe_markers, d.toe), psis: pair(&e.psis_markers, d.psis) }
}

/// Heel strikes within the trial's time range `[t0, t1]` from column `column` of the events' GRF file.
fn grf_heel_strikes(f: &ParticipantFile, e: &GaitEvents, column: &str, t0: f64, t1: f64) -> Result<Vec<f64>, String> {
    let grf = f.resolve(e.grf.as_deref().ok_or("grf_left / grf_right need grf = \"FILE.mot\"")?);
    crate::gait_events::heel_strikes_from_grf(&grf, column, e.threshold(), t0, t1)
}
