//! Muscle weakness from manual muscle testing (seed, "Modeling muscle
//! weakness", eq. 5): the active fiber force of each muscle of a group is
//! scaled by a factor of the group's MMT score — 0.7, 0.5, 0.3, 0.2, 0.1,
//! 0.05 for scores 5, 4, 3, 2, 1, 0; plantar flexors one step lower
//! (score 3 → 0.2; score 0 stays at the lowest factor, 0.05).

use crate::exam::ClinicalExam;

/// The seed's scale factors for MMT scores 5, 4, 3, 2, 1, 0.
pub const SCALE_BY_SCORE: [f64; 6] = [0.7, 0.5, 0.3, 0.2, 0.1, 0.05];

/// Active-force scale factor of an (integer) MMT score.
pub fn mmt_scale_factor(score: u8, plantar_flexor: bool) -> Option<f64> {
    if score > 5 {
        return None;
    }
    let step = (5 - score) as usize + usize::from(plantar_flexor);
    Some(SCALE_BY_SCORE[step.min(SCALE_BY_SCORE.len() - 1)])
}

/// A muscle group: the exam field(s) that grade it (first measured wins,
/// side suffix added) and the muscle-name stems (side suffix removed) it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct MuscleGroup {
    pub name: String,
    pub exam_fields: Vec<String>,
    pub muscles: Vec<String>,
    pub plantar_flexor: bool,
}

/// The seed's groups as (name, exam fields, muscle stems, plantar flexor),
/// for the gait2392/PredSim 92-muscle family and the 2D gait1018/BCN models.
pub const SEED_GROUPS: &[(&str, &[&str], &[&str], bool)] = &[
    (
        "hip abductors",
        &["strength_hpabd"],
        &["glut_med1", "glut_med2", "glut_med3", "glut_min1", "glut_min2", "glut_min3", "tfl", "peri", "piri"],
        false,
    ),
    ("hip adductors", &["strength_hpadd"], &["add_long", "add_brev", "add_mag1", "add_mag2", "add_mag3", "pect"], false),
    ("hip flexors", &["strength_hpfl"], &["iliacus", "psoas", "iliopsoas"], false),
    ("hip extensors", &["strength_hpext"], &["glut_max1", "glut_max2", "glut_max3", "glut_max", "bifemlh"], false),
    ("knee flexors", &["strength_knfl"], &["semimem", "semiten", "bifemsh", "grac", "sar", "hamstrings"], false),
    ("knee extensors", &["strength_knext"], &["rect_fem", "vas_med", "vas_int", "vas_lat", "vasti"], false),
    ("ankle plantar flexors", &["strength_anklepf"], &["med_gas", "lat_gas", "soleus", "gastroc"], true),
    ("ankle dorsiflexors", &["strength_ankledf90", "strength_ankledf0", "strength_ankledf"], &["tib_ant", "ext_dig", "ext_hal"], false),
    ("ankle evertors", &["strength_ankleev"], &["per_brev", "per_long", "per_tert"], false),
    ("ankle invertors", &["strength_ankleinv"], &["flex_dig", "flex_hal", "tib_post"], false),
];

/// The seed's groups (overridable: pass your own table to [`weakness_factors`],
/// or read one with [`crate::tables::read_tables`]).
pub fn seed_muscle_groups() -> Vec<MuscleGroup> {
    SEED_GROUPS
        .iter()
        .map(|(name, fields, muscles, pf)| MuscleGroup {
            name: name.to_string(),
            exam_fields: fields.iter().map(|f| f.to_string()).collect(),
            muscles: muscles.iter().map(|m| m.to_string()).collect(),
            plantar_flexor: *pf,
        })
        .collect()
}

/// The weakness of one muscle and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Weakness {
    pub muscle: String,
    pub group: String,
    /// Exam field (as written) and score; None when not measured.
    pub exam_field: Option<String>,
    pub score: Option<f64>,
    /// Active-force scale factor (1 when not personalized).
    pub factor: f64,
}

/// Scale factors for every muscle of `muscles` (model names with `_r`/`_l`)
/// that belongs to a group; muscles of no group are not listed.
pub fn weakness_factors(exam: &ClinicalExam, muscles: &[&str], groups: &[MuscleGroup]) -> Vec<Weakness> {
    let mut out = Vec::new();
    for &m in muscles {
        let (stem, side) = match (m.strip_suffix("_r"), m.strip_suffix("_l")) {
            (Some(s), _) => (s, "r"),
            (_, Some(s)) => (s, "l"),
            _ => (m, ""),
        };
        let Some(g) = groups.iter().find(|g| g.muscles.iter().any(|x| x == stem)) else { continue };
        // The first field with a value, else the first present (not measured).
        let present: Vec<String> = g.exam_fields.iter().map(|f| format!("{f}_{side}")).filter(|f| exam.fields.contains_key(f)).collect();
        let field = present.iter().find(|f| exam.fields[*f].value.is_some()).or(present.first()).cloned();
        let (exam_field, score) = match &field {
            Some(f) => (Some(exam.fields[f].original.clone()), exam.fields[f].value),
            None => (None, None),
        };
        let factor = score.and_then(|s| mmt_scale_factor(s as u8, g.plantar_flexor)).unwrap_or(1.0);
        out.push(Weakness { muscle: m.to_string(), group: g.name.clone(), exam_field, score, factor });
    }
    out
}
