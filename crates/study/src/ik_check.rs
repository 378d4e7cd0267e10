//! Failed inverse kinematics: where IK loses the markers (frames outside the walking, marker
//! gaps) it returns angles no joint can take — in BCN_CP1's trial 06 ankle angles of −189° and a
//! pelvis tilted −100°. A stride is used only when every angle of its side lies within the
//! participant model's coordinate range widened by [`RANGE_MARGIN_DEG`]; the margin keeps real
//! gait that touches a range end (a model's range is a modelling choice, not a measurement) and
//! still refuses angles no IK fit of a walking child gives.

use crate::dofs::{Side, DOFS};
use crate::gait_cycle::Trial;
use std::collections::BTreeMap;
use std::path::Path;

/// How far outside the model's range an angle may lie before the frame counts as failed IK, degrees.
pub const RANGE_MARGIN_DEG: f64 = 10.0;

/// Clinical-angle ranges (degrees) per (DOF key, side), from a model's coordinate ranges.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IkRanges {
    pub ranges: BTreeMap<(&'static str, Side), [f64; 2]>,
    /// The model the ranges come from.
    pub model: String,
}

impl IkRanges {
    /// The ranges of the study's DOFs in an .osim model (those it has).
    pub fn from_model(path: &Path) -> Result<IkRanges, String> {
        let m = predgait_osim::read_osim(path).map_err(|e| e.to_string())?;
        let mut ranges = BTreeMap::new();
        for dof in DOFS.iter() {
            for side in Side::BOTH {
                let name = dof.coordinate_for(side);
                if let Some(c) = m.joints.iter().flat_map(|j| &j.coordinates).find(|c| c.name == name) {
                    let (a, b) = (dof.sign * c.range[0].to_degrees(), dof.sign * c.range[1].to_degrees());
                    ranges.insert((dof.key, side), [a.min(b), a.max(b)]);
                }
            }
        }
        Ok(IkRanges { ranges, model: path.display().to_string() })
    }

    /// The first angle of `side` in `trial` between `t0` and `t1` (inclusive) beyond its range by
    /// more than the margin, described; `None` when all are within.
    pub fn failed_frame(&self, trial: &Trial, side: Side, t0: f64, t1: f64) -> Option<String> {
        for ((key, s), values) in &trial.angles {
            let Some([lo, hi]) = self.ranges.get(&(*key, *s)).copied().filter(|_| *s == side) else { continue };
            for (t, v) in trial.time.iter().zip(values) {
                if *t >= t0 && *t <= t1 && (*v < lo - RANGE_MARGIN_DEG || *v > hi + RANGE_MARGIN_DEG) {
                    return Some(format!(
                        "{key} {} = {v:.1}° at {t:.3} s, outside the model's range [{lo:.1}°, {hi:.1}°] by more than {RANGE_MARGIN_DEG}° (failed IK)",
                        side.name()
                    ));
                }
            }
        }
        None
    }
}
