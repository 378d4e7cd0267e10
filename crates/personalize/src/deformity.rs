//! Bony deformities (seed, "Modeling bony deformities", eq. 7): the MRI-based
//! (GEO) model's geometry already explains part of the weakness measured by
//! manual muscle testing through moment arms, so its weakness factors are
//! corrected: sf_geo = sf·(T_max^GEO / T_max^GEN)⁻¹, with T_max the torque of
//! the group's muscles at full activation (muscle–tendon equilibrium, De
//! Groote MTU) in the MMT posture ([`MMT_POSTURES`]).

use crate::error::PersonalizeError;
use crate::names::{coordinate_of, muscles_of};
use crate::torque::{posture_q, ParamSet, PostureGeometry};
use crate::weakness::MuscleGroup;
use predgait_model::Model;

/// MMT posture of a muscle group: the coordinate the group is tested about
/// and the posture (coordinate stem, degrees; same side; all others 0).
/// predgait's table (the seed gives none): standard MMT positions.
#[derive(Debug, Clone, PartialEq)]
pub struct MmtPosture {
    pub group: &'static str,
    pub coordinate: &'static str,
    pub posture: &'static [(&'static str, f64)],
}

pub const MMT_POSTURES: &[MmtPosture] = &[
    // side-lying / supine, hip neutral
    MmtPosture { group: "hip abductors", coordinate: "hip_adduction", posture: &[] },
    MmtPosture { group: "hip adductors", coordinate: "hip_adduction", posture: &[] },
    // seated: hip and knee 90° flexed
    MmtPosture { group: "hip flexors", coordinate: "hip_flexion", posture: &[("hip_flexion", 90.0), ("knee_angle", -90.0)] },
    // prone, knee extended
    MmtPosture { group: "hip extensors", coordinate: "hip_flexion", posture: &[] },
    // prone, knee 45° flexed
    MmtPosture { group: "knee flexors", coordinate: "knee_angle", posture: &[("knee_angle", -45.0)] },
    // seated, knee 90° flexed
    MmtPosture { group: "knee extensors", coordinate: "knee_angle", posture: &[("hip_flexion", 90.0), ("knee_angle", -90.0)] },
    // knee extended, ankle neutral
    MmtPosture { group: "ankle plantar flexors", coordinate: "ankle_angle", posture: &[] },
    MmtPosture { group: "ankle dorsiflexors", coordinate: "ankle_angle", posture: &[] },
    MmtPosture { group: "ankle evertors", coordinate: "subtalar_angle", posture: &[] },
    MmtPosture { group: "ankle invertors", coordinate: "subtalar_angle", posture: &[] },
];

/// |T_max| (N·m) of `group` on side `side`: None when the model lacks the
/// coordinate or the group's muscles.
pub fn max_group_torque(model: &Model, params: &ParamSet, group: &MuscleGroup, side: &str) -> Result<Option<f64>, PersonalizeError> {
    let Some(mp) = MMT_POSTURES.iter().find(|p| p.group == group.name) else {
        return Err(PersonalizeError::new(model.name.clone(), group.name.clone(), "no MMT posture for this muscle group"));
    };
    let Some(c) = coordinate_of(model, mp.coordinate, side) else { return Ok(None) };
    let which = muscles_of(model, &group.muscles, side);
    if which.is_empty() {
        return Ok(None);
    }
    let set: Vec<(String, f64)> = mp
        .posture
        .iter()
        .filter_map(|(stem, d)| coordinate_of(model, stem, side).map(|k| (model.coordinates[k].name.clone(), d.to_radians())))
        .collect();
    let pg = PostureGeometry::new(model, posture_q(model, &set)?);
    Ok(Some(pg.muscle_torque(model, params, &which, c, 1.0)?.abs()))
}

/// Eq. 7 ratio T_max^GEN / T_max^GEO of a group (1 when either is unavailable).
pub fn geo_weakness_ratio(
    gen: (&Model, &ParamSet),
    geo: (&Model, &ParamSet),
    group: &MuscleGroup,
    side: &str,
) -> Result<(f64, Option<(f64, f64)>), PersonalizeError> {
    let a = max_group_torque(gen.0, gen.1, group, side)?;
    let b = max_group_torque(geo.0, geo.1, group, side)?;
    match (a, b) {
        (Some(a), Some(b)) if a > 0.0 && b > 0.0 => Ok((a / b, Some((a, b)))),
        _ => Ok((1.0, None)),
    }
}
