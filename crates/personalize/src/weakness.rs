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

/// A muscle group of the seed, the exam field(s) that grade it (first
/// present wins) and the muscle-name stems (side suffix removed) it holds,
/// for the gait2392/PredSim 92-muscle family and the 2D gait1018/BCN models.
#[derive(Debug, Clone)]
pub struct MuscleGroup {
    pub name: &'static str,
    pub exam_fields: &'static [&'static str],
    pub muscles: &'static [&'static str],
    pub plantar_flexor: bool,
}

/// The seed's groups (overridable: pass your own table to [`weakness_factors`]).
pub const MUSCLE_GROUPS: &[MuscleGroup] = &[
    MuscleGroup {
        name: "hip abductors",
        exam_fields: &["strength_hpabd"],
        muscles: &["glut_med1", "glut_med2", "glut_med3", "glut_min1", "glut_min2", "glut_min3", "tfl", "peri", "piri"],
        plantar_flexor: false,
    },
    MuscleGroup {
        name: "hip adductors",
        exam_fields: &["strength_hpadd"],
        muscles: &["add_long", "add_brev", "add_mag1", "add_mag2", "add_mag3", "pect"],
        plantar_flexor: false,
    },
    MuscleGroup {
        name: "hip flexors",
        exam_fields: &["strength_hpfl"],
        muscles: &["iliacus", "psoas", "iliopsoas"],
        plantar_flexor: false,
    },
    MuscleGroup {
        name: "hip extensors",
        exam_fields: &["strength_hpext"],
        muscles: &["glut_max1", "glut_max2", "glut_max3", "glut_max", "bifemlh"],
        plantar_flexor: false,
    },
    MuscleGroup {
        name: "knee flexors",
        exam_fields: &["strength_knfl"],
        muscles: &["semimem", "semiten", "bifemsh", "grac", "sar", "hamstrings"],
        plantar_flexor: false,
    },
    MuscleGroup {
        name: "knee extensors",
        exam_fields: &["strength_knext"],
        muscles: &["rect_fem", "vas_med", "vas_int", "vas_lat", "vasti"],
        plantar_flexor: false,
    },
    MuscleGroup {
        name: "ankle plantar flexors",
        exam_fields: &["strength_anklepf"],
        muscles: &["med_gas", "lat_gas", "soleus", "gastroc"],
        plantar_flexor: true,
    },
    MuscleGroup {
        name: "ankle dorsiflexors",
        exam_fields: &["strength_ankledf90", "strength_ankledf0", "strength_ankledf"],
        muscles: &["tib_ant", "ext_dig", "ext_hal"],
        plantar_flexor: false,
    },
    MuscleGroup {
        name: "ankle evertors",
        exam_fields: &["strength_ankleev"],
        muscles: &["per_brev", "per_long", "per_tert"],
        plantar_flexor: false,
    },
    MuscleGroup {
        name: "ankle invertors",
        exam_fields: &["strength_ankleinv"],
        muscles: &["flex_dig", "flex_hal", "tib_post"],
        plantar_flexor: false,
    },
];

/// The weakness of one muscle and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Weakness {
    pub muscle: String,
    pub group: &'static str,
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
        let Some(g) = groups.iter().find(|g| g.muscles.contains(&stem)) else { continue };
        // The first field with a value, else the first present (not measured).
        let present: Vec<String> = g.exam_fields.iter().map(|f| format!("{f}_{side}")).filter(|f| exam.fields.contains_key(f)).collect();
        let field = present.iter().find(|f| exam.fields[*f].value.is_some()).or(present.first()).cloned();
        let (exam_field, score) = match &field {
            Some(f) => (Some(exam.fields[f].original.clone()), exam.fields[f].value),
            None => (None, None),
        };
        let factor = score.and_then(|s| mmt_scale_factor(s as u8, g.plantar_flexor)).unwrap_or(1.0);
        out.push(Weakness { muscle: m.to_string(), group: g.name, exam_field, score, factor });
    }
    out
}
