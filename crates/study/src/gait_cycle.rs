//! Measured gait: OpenSim IK trials cut into gait cycles at heel strikes, time-normalized to
//! 0–100 % of the cycle (101 samples) and averaged over strides per side (seed: "Means and standard
//! deviations of the experimental gait were calculated based on five to ten strides per side").
//!
//! Every complete stride of every trial is used, except those that cannot be: a stride reaching
//! beyond the IK's frames (the lab's IK covers only part of the walk the markers saw), a stride
//! from markers that does not hold exactly one toe off of its side (an event lost in a marker gap
//! joins two strides into one) and a stride with an angle of failed IK ([`crate::ik_check`]). Each
//! of those is rejected with a note ([`MeasuredGait::rejected`]).

use crate::dofs::{Dof, Side, DOFS};
use crate::ik_check::IkRanges;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Samples per normalized cycle: 0, 1, …, 100 % of the gait cycle.
pub const CYCLE_NODES: usize = 101;

/// Tolerance on event times against the trial's time range (s).
const TIME_EPS: f64 = 1e-9;

/// An IK trial: strictly increasing time and the clinical angles (degrees) of the DOFs present.
#[derive(Debug, Clone)]
pub struct Trial {
    pub file: PathBuf,
    pub time: Vec<f64>,
    /// Clinical angle per (DOF key, side), degrees.
    pub angles: BTreeMap<(&'static str, Side), Vec<f64>>,
}

/// Read an OpenSim .mot/.sto IK result. Angles are converted to degrees when the header says
/// `inDegrees=no` and mapped to clinical sign (see [`crate::dofs::DOFS`]). Rows that repeat the
/// previous time with identical values (IK tools often duplicate the first frame) are dropped; a
/// repeated time with different values, a decreasing time or a NaN is an error naming the file.
pub fn read_trial(path: &Path) -> Result<Trial, String> {
    let file = path.display().to_string();
    let st = predgait_osim::read_storage(path).map_err(|e| e.to_string())?;
    let tcol = st.column("time").ok_or_else(|| format!("{file}: no 'time' column"))?;
    let scale = if st.in_degrees { 1.0 } else { 180.0 / std::f64::consts::PI };
    let mut keep: Vec<usize> = Vec::with_capacity(st.data.len());
    for (r, row) in st.data.iter().enumerate() {
        if let Some(&p) = keep.last() {
            let prev: &Vec<f64> = &st.data[p];
            if row[tcol] == prev[tcol] {
                if row == prev {
                    continue;
                }
                return Err(format!("{file}: data row {}: time {} repeats with different values", r + 1, row[tcol]));
            }
            if row[tcol] < prev[tcol] {
                return Err(format!("{file}: data row {}: time {} decreases (previous {})", r + 1, row[tcol], prev[tcol]));
            }
        }
        keep.push(r);
    }
    if keep.len() < 2 {
        return Err(format!("{file}: need at least two time samples"));
    }
    let time: Vec<f64> = keep.iter().map(|&r| st.data[r][tcol]).collect();
    let mut angles = BTreeMap::new();
    for dof in DOFS.iter() {
        for side in Side::BOTH {
            let name = dof.coordinate_for(side);
            if let Some(c) = st.column(&name) {
                let v: Vec<f64> = keep.iter().map(|&r| dof.sign * scale * st.data[r][c]).collect();
                if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                    return Err(format!("{file}: column '{name}', data row {}: non-finite value", keep[i] + 1));
                }
                angles.insert((dof.key, side), v);
            }
        }
    }
    if angles.is_empty() {
        return Err(format!(
            "{file}: none of the study's coordinates (hip_flexion_l/r, hip_adduction_l/r, hip_rotation_l/r, knee_angle_l/r, ankle_angle_l/r) is present"
        ));
    }
    Ok(Trial { file: path.to_path_buf(), time, angles })
}

/// Linear interpolation of `(time, values)` at `t` (time strictly increasing, t within range).
fn interp(time: &[f64], values: &[f64], t: f64) -> f64 {
    let k = time.partition_point(|&x| x <= t).clamp(1, time.len() - 1);
    let (t0, t1) = (time[k - 1], time[k]);
    let w = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
    values[k - 1] + w * (values[k] - values[k - 1])
}

/// Time-normalize the stretch `[t0, t1]` of a signal to [`CYCLE_NODES`] samples at 0, 1, …, 100 %.
pub fn normalize_cycle(time: &[f64], values: &[f64], t0: f64, t1: f64) -> Vec<f64> {
    (0..CYCLE_NODES).map(|i| interp(time, values, t0 + (t1 - t0) * i as f64 / (CYCLE_NODES - 1) as f64)).collect()
}

/// Check one side's heel strikes against a trial: finite, within the trial's time range and
/// strictly increasing. The message names the side, the trial and the offending times.
pub fn check_heel_strikes(trial: &Trial, side: Side, heel_strikes: &[f64]) -> Result<(), String> {
    let file = trial.file.display();
    let (first, last) = (trial.time[0], *trial.time.last().expect("a trial has at least two samples"));
    for &t in heel_strikes {
        if !t.is_finite() || t < first - TIME_EPS || t > last + TIME_EPS {
            return Err(format!("{} heel strike at {t} s is outside the trial {file} ({first} … {last} s)", side.name()));
        }
    }
    if heel_strikes.windows(2).any(|w| w[1] <= w[0]) {
        return Err(format!("{} heel strikes must be strictly increasing, found {heel_strikes:?}", side.name()));
    }
    Ok(())
}

/// Mean and sample standard deviation (n − 1) over strides, node by node.
#[derive(Debug, Clone, PartialEq)]
pub struct MeanSd {
    pub mean: Vec<f64>,
    /// `None` with a single stride (the SD is undefined).
    pub sd: Option<Vec<f64>>,
    pub n_strides: usize,
}

/// Node-wise mean ± SD of equally long curves (at least one).
pub fn mean_sd(strides: &[Vec<f64>]) -> MeanSd {
    let n = strides.len();
    let m = strides[0].len();
    let mean: Vec<f64> = (0..m).map(|j| strides.iter().map(|s| s[j]).sum::<f64>() / n as f64).collect();
    let sd =
        (n >= 2).then(|| (0..m).map(|j| (strides.iter().map(|s| (s[j] - mean[j]).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()).collect());
    MeanSd { mean, sd, n_strides: n }
}

/// Where a side's gait events come from, in the order of preference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventSource {
    /// Detected from marker trajectories ([`crate::marker_events`]).
    Markers,
    /// Detected from the vertical GRF onset ([`crate::gait_events`]).
    ForcePlate,
    /// Typed into the participant file.
    Typed,
}

impl EventSource {
    pub fn name(self) -> &'static str {
        match self {
            EventSource::Markers => "markers",
            EventSource::ForcePlate => "force plate",
            EventSource::Typed => "typed",
        }
    }
}

/// A trial of a participant with its heel-strike times per side (s), where they come from, and
/// (from markers) the toe offs.
#[derive(Debug, Clone)]
pub struct TrialEvents {
    pub file: PathBuf,
    pub left: Vec<f64>,
    pub right: Vec<f64>,
    /// Source of the left and right events (`None`: that side has none).
    pub sources: [Option<EventSource>; 2],
    /// Toe offs per side (left, right), s; detected from markers only.
    pub toe_offs: [Vec<f64>; 2],
    /// The marker file the events were detected from.
    pub markers: Option<PathBuf>,
}

impl TrialEvents {
    /// A trial with typed-in heel strikes.
    pub fn typed(file: PathBuf, left: Vec<f64>, right: Vec<f64>) -> TrialEvents {
        let src = |v: &Vec<f64>| (!v.is_empty()).then_some(EventSource::Typed);
        TrialEvents { sources: [src(&left), src(&right)], file, left, right, toe_offs: Default::default(), markers: None }
    }

    /// The heel strikes of one side.
    pub fn heel_strikes(&self, side: Side) -> &[f64] {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }

    pub fn source(&self, side: Side) -> Option<EventSource> {
        self.sources[crate::marker_events::side_index(side)]
    }
}

/// One stride used: the trial, the side and its heel strikes.
#[derive(Debug, Clone, PartialEq)]
pub struct Stride {
    /// Index into the trials given to [`measured_gait`].
    pub trial: usize,
    pub side: Side,
    pub start: f64,
    pub end: f64,
}

/// Normalized strides and their mean ± SD per (DOF, side).
#[derive(Debug, Clone)]
pub struct MeasuredGait {
    pub strides: BTreeMap<(&'static str, Side), Vec<Vec<f64>>>,
    pub curves: BTreeMap<(&'static str, Side), MeanSd>,
    /// The strides used, in trial order.
    pub used: Vec<Stride>,
    /// Strides not used and why (file, side, times, reason).
    pub rejected: Vec<String>,
}

impl MeasuredGait {
    /// The DOFs with a measured curve on at least one side, in [`DOFS`] order.
    pub fn dofs(&self) -> Vec<&'static Dof> {
        DOFS.iter().filter(|d| Side::BOTH.iter().any(|s| self.curves.contains_key(&(d.key, *s)))).collect()
    }

    /// The seed's DOFs with no measured curve on either side (a sagittal 2D IK has no hip
    /// adduction or rotation): they have no agreement metrics, and an outcome averaged over a
    /// plane none of whose DOFs is measured is absent, never zero.
    pub fn not_measured(&self) -> Vec<&'static Dof> {
        DOFS.iter().filter(|d| Side::BOTH.iter().all(|s| !self.curves.contains_key(&(d.key, *s)))).collect()
    }
}

/// Cut every trial into cycles at its heel strikes and average per side. A cycle beyond the IK's
/// frames, from markers without exactly one toe off, or (with `ranges`) with an angle of failed
/// IK is rejected with a note.
pub fn measured_gait(trials: &[TrialEvents], ranges: Option<&IkRanges>, what: &str) -> Result<MeasuredGait, String> {
    let mut strides: BTreeMap<(&'static str, Side), Vec<Vec<f64>>> = BTreeMap::new();
    let (mut used, mut rejected) = (Vec::new(), Vec::new());
    for (i, te) in trials.iter().enumerate() {
        let trial = read_trial(&te.file)?;
        let (first, last) = (trial.time[0], *trial.time.last().expect("a trial has at least two samples"));
        for side in Side::BOTH {
            let hs = te.heel_strikes(side);
            if te.source(side) != Some(EventSource::Markers) {
                // Typed and GRF events were checked against the trial when read; check again here
                // for callers that build events themselves.
                check_heel_strikes(&trial, side, hs).map_err(|e| format!("{what}: {e}"))?;
            }
            for w in hs.windows(2) {
                let (t0, t1) = (w[0], w[1]);
                let stride = format!("{}: {} stride {t0:.2}–{t1:.2} s", te.file.display(), side.name());
                if t0 < first - TIME_EPS || t1 > last + TIME_EPS {
                    rejected.push(format!("{stride}: beyond the IK's frames ({first:.2}–{last:.2} s)"));
                    continue;
                }
                let from_markers = te.source(side) == Some(EventSource::Markers);
                let toe_offs = te.toe_offs[crate::marker_events::side_index(side)].iter().filter(|t| **t > t0 && **t < t1).count();
                if from_markers && toe_offs != 1 {
                    // A stride has one toe off; two mean a heel strike between them was not
                    // detected (a marker gap), none a toe off that was not.
                    rejected.push(format!("{stride}: {toe_offs} toe offs detected in it, not one (an event lost in a marker gap)"));
                    continue;
                }
                if let Some(why) = ranges.and_then(|r| r.failed_frame(&trial, side, t0, t1)) {
                    rejected.push(format!("{stride}: {why}"));
                    continue;
                }
                used.push(Stride { trial: i, side, start: t0, end: t1 });
                for ((key, s), v) in &trial.angles {
                    if *s == side {
                        strides.entry((key, side)).or_default().push(normalize_cycle(&trial.time, v, t0, t1));
                    }
                }
            }
        }
    }
    if strides.is_empty() {
        let why = if rejected.is_empty() { String::new() } else { format!("; rejected: {}", rejected.join("; ")) };
        return Err(format!("{what}: no complete gait cycle (each side needs two heel strikes in one trial){why}"));
    }
    let curves = strides.iter().map(|(k, s)| (*k, mean_sd(s))).collect();
    Ok(MeasuredGait { strides, curves, used, rejected })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalize_linear_signal_exactly() {
        let time: Vec<f64> = (0..=50).map(|i| i as f64 * 0.02).collect();
        let v: Vec<f64> = time.iter().map(|t| 3.0 * t - 1.0).collect();
        let c = normalize_cycle(&time, &v, 0.13, 0.93);
        for (i, x) in c.iter().enumerate() {
            let t = 0.13 + 0.8 * i as f64 / 100.0;
            assert!((x - (3.0 * t - 1.0)).abs() < 1e-12);
        }
    }

    fn trial_file(test: &str, name: &str, body: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("predgait-gait-cycle-{}-{test}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join(format!("{name}.mot"));
        std::fs::write(&p, format!("t\nversion=1\ninDegrees=yes\nendheader\n{body}")).unwrap();
        p
    }

    #[test]
    fn bad_trials_are_errors_naming_file_and_column() {
        let p = trial_file("bad", "nan", "time\tknee_angle_r\n0\t1\n0.1\tnan\n0.2\t3\n");
        let e = read_trial(&p).unwrap_err();
        assert!(e.contains("nan.mot") && e.contains("knee_angle_r") && e.contains("non-finite"), "{e}");
        let p = trial_file("bad", "nodof", "time\tpelvis_tx\n0\t1\n0.1\t2\n");
        let e = read_trial(&p).unwrap_err();
        assert!(e.contains("nodof.mot") && e.contains("none of the study's coordinates"), "{e}");
        let p = trial_file("bad", "back", "time\thip_flexion_l\n0\t1\n0.2\t2\n0.1\t3\n");
        let e = read_trial(&p).unwrap_err();
        assert!(e.contains("back.mot") && e.contains("decreases"), "{e}");
        let p = trial_file("bad", "dup", "time\thip_flexion_l\n0\t1\n0\t1\n0.1\t3\n");
        let t = read_trial(&p).unwrap();
        assert_eq!(t.time, vec![0.0, 0.1], "an identical repeated frame is dropped");
        let p = trial_file("bad", "dup2", "time\thip_flexion_l\n0\t1\n0\t2\n0.1\t3\n");
        assert!(read_trial(&p).unwrap_err().contains("repeats with different values"));
        let e = measured_gait(&[TrialEvents::typed(p.with_file_name("dup.mot"), vec![0.0], vec![])], None, "P.toml").unwrap_err();
        assert!(e.contains("P.toml") && e.contains("no complete gait cycle"), "{e}");
        std::fs::remove_dir_all(p.parent().unwrap()).ok();
    }

    #[test]
    fn radians_are_converted_and_knee_sign_flipped() {
        let p = trial_file("rad", "rad", "time\tknee_angle_l\n0\t-0.5\n1\t-1\n");
        let text = std::fs::read_to_string(&p).unwrap().replace("inDegrees=yes", "inDegrees=no");
        std::fs::write(&p, text).unwrap();
        let t = read_trial(&p).unwrap();
        let k = &t.angles[&("knee_flexion", Side::Left)];
        assert!((k[0] - 0.5f64.to_degrees()).abs() < 1e-12 && (k[1] - 1f64.to_degrees()).abs() < 1e-12);
        std::fs::remove_dir_all(p.parent().unwrap()).ok();
    }

    #[test]
    fn sd_of_one_stride_is_undefined() {
        let m = mean_sd(&[vec![1.0, 2.0]]);
        assert_eq!(m.sd, None);
        let m = mean_sd(&[vec![1.0, 2.0], vec![3.0, 2.0]]);
        assert_eq!(m.mean, vec![2.0, 2.0]);
        assert_eq!(m.sd.unwrap(), vec![2f64.sqrt(), 0.0]);
    }
}
