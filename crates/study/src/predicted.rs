//! Predicted gait from `predgait simulate`'s outputs: one full cycle in `kinematics.mot`, cut per side
//! at that side's heel strike (vertical ground reaction force of the side rising above a threshold in
//! `grf.mot`) and resampled to 0–100 % of its cycle, so that it compares with the measured cycles
//! (which start at heel strike of the same side).

use crate::dofs::{Side, DOFS};
use crate::gait_cycle::CYCLE_NODES;
use std::collections::BTreeMap;
use std::path::Path;

/// Vertical GRF threshold for foot contact, N (the same 20 N `predgait simulate` uses for stance %).
pub const CONTACT_THRESHOLD_N: f64 = 20.0;

/// Predicted clinical angles (degrees, 101 nodes) per (DOF, side).
pub type Curves = BTreeMap<(&'static str, Side), Vec<f64>>;

/// Linear interpolation of the periodic signal sampled at `time` (first and last sample one period
/// apart) at phase `t` (any real; wrapped into the period).
fn periodic_interp(time: &[f64], v: &[f64], t: f64) -> f64 {
    let (t0, period) = (time[0], time[time.len() - 1] - time[0]);
    let t = t0 + (t - t0).rem_euclid(period);
    let k = time.partition_point(|&x| x <= t).clamp(1, time.len() - 1);
    let w = ((t - time[k - 1]) / (time[k] - time[k - 1])).clamp(0.0, 1.0);
    v[k - 1] + w * (v[k] - v[k - 1])
}

/// Time of the first contact onset (rising crossing of the threshold, cyclically) in a periodic force.
pub fn heel_strike(time: &[f64], fy: &[f64], threshold: f64) -> Option<f64> {
    let n = time.len() - 1; // last sample repeats the first (periodic)
    (0..n).find_map(|k| {
        let (a, b) = (fy[(k + n - 1) % n], fy[k]);
        (a <= threshold && b > threshold).then(|| {
            // crossing between the previous sample and this one
            let (tp, tk) = if k == 0 { (time[n - 1] - (time[n] - time[0]), time[0]) } else { (time[k - 1], time[k]) };
            tp + (threshold - a) / (b - a) * (tk - tp)
        })
    })
}

fn load(path: &Path) -> Result<(Vec<f64>, predgait_osim::Storage), String> {
    let st = predgait_osim::read_storage(path).map_err(|e| e.to_string())?;
    let time = st.time().ok_or_else(|| format!("{}: no 'time' column", path.display()))?;
    if time.len() < 3 || time.windows(2).any(|w| w[1] <= w[0]) {
        return Err(format!("{}: time must be strictly increasing with at least 3 samples", path.display()));
    }
    if st.data.iter().flatten().any(|x| !x.is_finite()) {
        return Err(format!("{}: non-finite value", path.display()));
    }
    Ok((time, st))
}

/// Per-side predicted cycles of a solve folder.
pub fn predicted_curves(dir: &Path) -> Result<Curves, String> {
    let kpath = dir.join("kinematics.mot");
    let gpath = dir.join("grf.mot");
    let (kt, kin) = load(&kpath)?;
    let (gt, grf) = load(&gpath)?;
    let scale = if kin.in_degrees { 1.0 } else { 180.0 / std::f64::consts::PI };
    let mut curves = Curves::new();
    for side in Side::BOTH {
        let col = format!("ground_force_{}_vy", side.suffix());
        let c = grf.column(&col).ok_or_else(|| format!("{}: no '{col}' column", gpath.display()))?;
        let hs = heel_strike(&gt, &grf.series(c), CONTACT_THRESHOLD_N).ok_or_else(|| {
            format!("{}: '{col}' never rises above {CONTACT_THRESHOLD_N} N, so the {} heel strike is unknown", gpath.display(), side.name())
        })?;
        let period = kt[kt.len() - 1] - kt[0];
        for dof in DOFS.iter() {
            if let Some(c) = kin.column(&dof.coordinate_for(side)) {
                let v: Vec<f64> = kin.series(c).iter().map(|x| dof.sign * scale * x).collect();
                let curve = (0..CYCLE_NODES).map(|i| periodic_interp(&kt, &v, hs + period * i as f64 / (CYCLE_NODES - 1) as f64)).collect();
                curves.insert((dof.key, side), curve);
            }
        }
    }
    Ok(curves)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heel_strike_interpolates_the_crossing() {
        let time = [0.0, 0.1, 0.2, 0.3, 0.4];
        let fy = [0.0, 0.0, 40.0, 40.0, 0.0];
        assert!((heel_strike(&time, &fy, 20.0).unwrap() - 0.15).abs() < 1e-12);
        assert_eq!(heel_strike(&time, &[50.0; 5], 20.0), None);
    }

    #[test]
    fn periodic_interp_wraps() {
        let time = [0.0, 1.0, 2.0];
        let v = [0.0, 2.0, 0.0];
        assert!((periodic_interp(&time, &v, 2.5) - 1.0).abs() < 1e-12);
        assert!((periodic_interp(&time, &v, -0.5) - 1.0).abs() < 1e-12);
    }
}
