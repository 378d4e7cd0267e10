//! Gait events from marker trajectories (.trc), after the coordinate-based method of Zeni, Richards
//! and Higginson (2008, Gait & Posture 27:710–714): with the sacrum taken as the midpoint of the
//! posterior superior iliac spine markers, a heel strike is a maximum of the heel marker's position
//! relative to the sacrum along the walking direction (the foot at its most anterior), a toe off a
//! minimum of the toe marker's (the foot at its most posterior).
//!
//! The lab frame is found from the data, not assumed: the vertical axis is the one along which the
//! sacrum lies farthest above the heels; the walking direction is the pelvis's horizontal
//! displacement over the trial, so trials walked either way along the walkway (or diagonally) are
//! handled alike.
//!
//! Zeni's heel strike is the end of the foot's forward swing relative to the pelvis, which in
//! late swing precedes the foot's landing: in BCN_CP1's trial 10 by 3–5 frames (30–50 ms) against
//! the lab's event sheet. The initial contact is therefore taken as the end of the heel marker's
//! descent that follows: the first minimum of its height within [`CONTACT_SEARCH_S`] after Zeni's
//! instant (in that trial within 1 frame of the lab's sheet; see `tests/marker_events.rs`). Where
//! no such minimum is found (a gap, a heel that keeps descending), Zeni's instant is kept and a
//! note says so.
//!
//! Gaps (`NaN` in the .trc) are never bridged: an extremum counts only where the markers involved
//! are seen at it and at both neighbouring frames, and it must be the extremum of every seen frame
//! within [`EXTREMUM_WINDOW_S`] either side, so that noise within a stride makes no second event.
//! Frames where the pelvis moves forward slower than [`MIN_WALKING_SPEED`] (standing before or
//! after the walk) give no events.

use crate::dofs::Side;
use predgait_osim::Trc;

/// Marker names of the Plug-in Gait set (the lab's; Vicon's default names).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct MarkerNames {
    pub heel: [String; 2],
    pub toe: [String; 2],
    pub psis: [String; 2],
}

impl Default for MarkerNames {
    fn default() -> Self {
        let s = |a: &str, b: &str| [a.to_string(), b.to_string()];
        MarkerNames { heel: s("LHEE", "RHEE"), toe: s("LTOE", "RTOE"), psis: s("LPSI", "RPSI") }
    }
}

/// Half-width of the window an extremum must dominate, s (a stride lasts about 1 s).
pub const EXTREMUM_WINDOW_S: f64 = 0.2;
/// How long after Zeni's heel strike the heel's height minimum is searched for, s.
pub const CONTACT_SEARCH_S: f64 = 0.15;
/// Forward speed of the pelvis below which the participant is not walking, m/s.
pub const MIN_WALKING_SPEED: f64 = 0.1;
/// Smallest pelvis displacement over a trial that is taken as walking, m.
const MIN_TRIAL_DISPLACEMENT_M: f64 = 1.0;
/// Smallest height of the sacrum above the heels for the vertical axis to be trusted, m.
const MIN_SACRUM_HEIGHT_M: f64 = 0.3;

/// The lab frame of a trial as found from its markers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LabFrame {
    /// Index (0, 1, 2 = X, Y, Z) of the vertical axis.
    pub vertical: usize,
    /// Unit walking direction, horizontal.
    pub forward: [f64; 3],
}

/// One side's events in a trial.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SideEvents {
    /// Initial contacts, s (Zeni's heel strike refined to the heel's landing).
    pub heel_strikes: Vec<f64>,
    /// Zeni's heel strikes before refinement, s (same order).
    pub zeni_heel_strikes: Vec<f64>,
    /// Toe offs (Zeni), s.
    pub toe_offs: Vec<f64>,
}

/// Events of a marker trial.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerEvents {
    pub frame: LabFrame,
    /// Indexed by [`side_index`].
    pub sides: [SideEvents; 2],
    /// The sacrum (PSIS midpoint) per frame, m; `NaN` where a PSIS marker is in a gap.
    pub sacrum: Vec<[f64; 3]>,
    /// What the detection could not do as described (a heel height minimum not found, …).
    pub notes: Vec<String>,
}

/// 0 for the left side, 1 for the right (the order of [`MarkerNames`]' pairs).
pub fn side_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

fn seen(p: &[f64; 3]) -> bool {
    p.iter().all(|x| x.is_finite())
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn marker<'a>(trc: &'a Trc, name: &str, file: &str) -> Result<&'a [[f64; 3]], String> {
    trc.marker(name).ok_or_else(|| format!("{file}: no marker '{name}' (markers: {})", trc.markers.join(", ")))
}

/// Detect heel strikes and toe offs of both sides (see the module documentation).
pub fn detect(trc: &Trc, names: &MarkerNames, file: &str) -> Result<MarkerEvents, String> {
    let psis = [marker(trc, &names.psis[0], file)?, marker(trc, &names.psis[1], file)?];
    let heel = [marker(trc, &names.heel[0], file)?, marker(trc, &names.heel[1], file)?];
    let toe = [marker(trc, &names.toe[0], file)?, marker(trc, &names.toe[1], file)?];
    let n = trc.time.len();
    let sacrum: Vec<[f64; 3]> =
        (0..n)
            .map(|k| {
                if seen(&psis[0][k]) && seen(&psis[1][k]) {
                    [0, 1, 2].map(|a| 0.5 * (psis[0][k][a] + psis[1][k][a]))
                } else {
                    [f64::NAN; 3]
                }
            })
            .collect();
    let frame = lab_frame(&sacrum, &heel, file)?;
    let walking = walking_frames(&trc.time, &sacrum, &frame);
    let window = (EXTREMUM_WINDOW_S * trc.data_rate).round().max(1.0) as usize;
    let search = (CONTACT_SEARCH_S * trc.data_rate).round().max(1.0) as usize;
    let mut notes = Vec::new();
    let mut sides: [SideEvents; 2] = Default::default();
    for (s, side) in [Side::Left, Side::Right].into_iter().enumerate() {
        let rel = |m: &[[f64; 3]], k: usize| {
            if seen(&m[k]) && seen(&sacrum[k]) {
                dot(&[0, 1, 2].map(|a| m[k][a] - sacrum[k][a]), &frame.forward)
            } else {
                f64::NAN
            }
        };
        let d_heel: Vec<f64> = (0..n).map(|k| rel(heel[s], k)).collect();
        let d_toe: Vec<f64> = (0..n).map(|k| rel(toe[s], k)).collect();
        for k in extrema(&d_heel, window, 1.0).into_iter().filter(|&k| walking[k] && d_heel[k] > 0.0) {
            let height: Vec<f64> = heel[s].iter().map(|p| p[frame.vertical]).collect();
            let contact = match first_minimum(&height, k, search) {
                Some(j) => j,
                None => {
                    notes.push(format!(
                        "{file}: {} heel strike at {:.3} s: no minimum of the heel's height within {CONTACT_SEARCH_S} s after it; \
                         Zeni's instant kept",
                        side.name(),
                        trc.time[k]
                    ));
                    k
                }
            };
            sides[s].heel_strikes.push(trc.time[contact]);
            sides[s].zeni_heel_strikes.push(trc.time[k]);
        }
        sides[s].toe_offs =
            extrema(&d_toe, window, -1.0).into_iter().filter(|&k| walking[k] && d_toe[k] < 0.0).map(|k| trc.time[k]).collect();
    }
    Ok(MarkerEvents { frame, sides, sacrum, notes })
}

/// The vertical axis and the walking direction (see the module documentation).
fn lab_frame(sacrum: &[[f64; 3]], heel: &[&[[f64; 3]]; 2], file: &str) -> Result<LabFrame, String> {
    let mut height = [0.0; 3];
    let mut count = 0usize;
    for (k, s) in sacrum.iter().enumerate() {
        for h in heel {
            if seen(s) && seen(&h[k]) {
                for (a, x) in height.iter_mut().enumerate() {
                    *x += s[a] - h[k][a];
                }
                count += 1;
            }
        }
    }
    if count == 0 {
        return Err(format!("{file}: the PSIS markers and the heel markers are never seen in the same frame"));
    }
    let vertical = (0..3).max_by(|&a, &b| height[a].total_cmp(&height[b])).expect("three axes");
    let h = height[vertical] / count as f64;
    if h < MIN_SACRUM_HEIGHT_M {
        return Err(format!("{file}: cannot find the vertical axis: the sacrum is at most {h:.3} m above the heels along any lab axis"));
    }
    let first = sacrum.iter().find(|p| seen(p)).expect("a seen sacrum frame");
    let last = sacrum.iter().rev().find(|p| seen(p)).expect("a seen sacrum frame");
    let mut d = [0, 1, 2].map(|a| last[a] - first[a]);
    d[vertical] = 0.0;
    let len = dot(&d, &d).sqrt();
    if len < MIN_TRIAL_DISPLACEMENT_M {
        return Err(format!(
            "{file}: the pelvis moves {len:.2} m horizontally over the trial (less than {MIN_TRIAL_DISPLACEMENT_M} m): not a walking trial"
        ));
    }
    Ok(LabFrame { vertical, forward: d.map(|x| x / len) })
}

/// Frames at which the pelvis moves forward at least [`MIN_WALKING_SPEED`] (central differences
/// over seen neighbours; `false` where it cannot be told).
fn walking_frames(time: &[f64], sacrum: &[[f64; 3]], frame: &LabFrame) -> Vec<bool> {
    (0..time.len())
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(time.len() - 1));
            seen(&sacrum[a])
                && seen(&sacrum[b])
                && b > a
                && dot(&[0, 1, 2].map(|i| sacrum[b][i] - sacrum[a][i]), &frame.forward) / (time[b] - time[a]) >= MIN_WALKING_SPEED
        })
        .collect()
}

/// Frames where `sign · x` has a strict local maximum that dominates every finite value within
/// `window` frames either side; the frame and both neighbours must be finite.
pub fn extrema(x: &[f64], window: usize, sign: f64) -> Vec<usize> {
    let v: Vec<f64> = x.iter().map(|x| sign * x).collect();
    (1..v.len().saturating_sub(1))
        .filter(|&k| {
            let (a, b, c) = (v[k - 1], v[k], v[k + 1]);
            if !(a.is_finite() && b.is_finite() && c.is_finite() && b > a && b >= c) {
                return false;
            }
            let lo = k.saturating_sub(window);
            let hi = (k + window).min(v.len() - 1);
            (lo..=hi).all(|j| j == k || !v[j].is_finite() || v[j] < b || (v[j] == b && j > k))
        })
        .collect()
}

/// The first frame in `(k, k + search]` where `x` has a local minimum (not above the previous
/// frame, below the next), all three frames finite.
pub fn first_minimum(x: &[f64], k: usize, search: usize) -> Option<usize> {
    ((k + 1)..=(k + search).min(x.len().saturating_sub(2)))
        .find(|&j| x[j - 1].is_finite() && x[j].is_finite() && x[j + 1].is_finite() && x[j] <= x[j - 1] && x[j] < x[j + 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extrema_dominate_their_window_and_skip_gaps() {
        let x = [0.0, 1.0, 3.0, 2.0, 2.5, 1.0, 0.0, f64::NAN, 5.0, 4.0, 0.0, 1.0, 6.0, 1.0];
        // 3.0 at 2 dominates ±2; 2.5 at 4 is within 2 frames of 3.0; 5.0 at 8 has a gap before it;
        // 6.0 at 12 is a maximum.
        assert_eq!(extrema(&x, 2, 1.0), vec![2, 12]);
        assert_eq!(extrema(&x, 1, 1.0), vec![2, 4, 12]);
        let neg: Vec<f64> = x.iter().map(|v| -v).collect();
        assert_eq!(extrema(&neg, 2, -1.0), vec![2, 12]);
    }

    /// A trial at 100 Hz: standing for 1 s, then walking along +Z at 1 m/s with Zeni heel strikes
    /// every second (left at 1.5, 2.5, …, right at 1.25, 2.25, …); Y vertical. The heel sways
    /// while standing (maxima of its position relative to the pelvis that are no heel strikes).
    fn standing_then_walking() -> Trc {
        let n = 501;
        let time: Vec<f64> = (0..n).map(|k| k as f64 / 100.0).collect();
        let pelvis = |t: f64| if t < 1.0 { 0.0 } else { t - 1.0 };
        let swing = |t: f64, hs: f64| if t < 1.0 { 0.0 } else { 0.3 * (std::f64::consts::TAU * (t - hs)).cos() };
        let mut positions = vec![Vec::new(); 6];
        for &t in &time {
            let z = pelvis(t);
            // sway while standing: the heel's relative position has maxima, but the pelvis stands
            let sway = if t < 1.0 { 0.01 * (std::f64::consts::TAU * 3.0 * t).sin() } else { 0.0 };
            positions[0].push([-0.05, 0.9, z]);
            positions[1].push([0.05, 0.9, z]);
            for (m, hs, x) in [(2, 1.5, -0.08), (4, 2.25, 0.08)] {
                let height = 0.05 + 0.02 * (1.0 - (std::f64::consts::TAU * (t - hs - 0.04)).cos());
                positions[m].push([x, height, z + swing(t, hs) + sway]);
                positions[m + 1].push([x, 0.03, z - swing(t, hs + 0.6) + 0.1]);
            }
        }
        let markers = ["LPSI", "RPSI", "LHEE", "LTOE", "RHEE", "RTOE"].map(String::from).to_vec();
        Trc { data_rate: 100.0, markers, time, positions }
    }

    #[test]
    fn standing_gives_no_events() {
        let ev = detect(&standing_then_walking(), &MarkerNames::default(), "t.trc").unwrap();
        assert_eq!((ev.frame.vertical, ev.frame.forward), (1, [0.0, 0.0, 1.0]));
        let close = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9);
        assert!(close(&ev.sides[0].zeni_heel_strikes, &[1.5, 2.5, 3.5, 4.5]), "{:?}", ev.sides[0].zeni_heel_strikes);
        assert!(close(&ev.sides[0].heel_strikes, &[1.54, 2.54, 3.54, 4.54]), "{:?}", ev.sides[0].heel_strikes);
        assert!(close(&ev.sides[1].zeni_heel_strikes, &[1.25, 2.25, 3.25, 4.25]), "{:?}", ev.sides[1].zeni_heel_strikes);
    }

    #[test]
    fn bad_trials_are_errors_naming_the_file() {
        let mut trc = standing_then_walking();
        trc.markers[2] = "L_HEEL".into();
        let e = detect(&trc, &MarkerNames::default(), "t.trc").unwrap_err();
        assert!(e.starts_with("t.trc: no marker 'LHEE' (markers: LPSI, RPSI, L_HEEL"), "{e}");
        let mut trc = standing_then_walking();
        for m in [0, 1] {
            for p in trc.positions[m].iter_mut() {
                p[2] = 0.0;
            }
        }
        let e = detect(&trc, &MarkerNames::default(), "t.trc").unwrap_err();
        assert!(e.contains("t.trc: the pelvis moves 0.00 m") && e.contains("not a walking trial"), "{e}");
        let mut trc = standing_then_walking();
        for p in trc.positions[0].iter_mut() {
            *p = [f64::NAN; 3];
        }
        let e = detect(&trc, &MarkerNames::default(), "t.trc").unwrap_err();
        assert!(e.contains("never seen in the same frame"), "{e}");
    }

    #[test]
    fn first_minimum_after_an_instant() {
        let h = [5.0, 4.0, 3.0, 2.0, 2.5, 1.0, 3.0];
        assert_eq!(first_minimum(&h, 0, 4), Some(3));
        assert_eq!(first_minimum(&h, 3, 3), Some(5));
        assert_eq!(first_minimum(&h, 0, 2), None);
        assert_eq!(first_minimum(&[3.0, 2.0, f64::NAN, 1.0, 2.0], 0, 3), None, "a gap is not bridged");
    }
}
