//! Muscle contractures (seed, "Modeling muscle contractures"), modelled by a
//! shorter optimal fiber length, only where the exam is outside the typical
//! range ([`TypicalRanges`]):
//!
//! - soleus: maximal dorsiflexion with the knee flexed 90° (`pROM_Ankledf90`);
//! - gastrocnemii: maximal dorsiflexion with the knee extended (`pROM_Ankledf0`);
//! - knee flexors (one scale for all): bilateral popliteal angle (`pROM_Poplbi`),
//!   both hips flexed 90°.
//!
//! In that posture all muscles are activated to 1 % and the optimal fiber
//! length of the contracted muscles is scaled (bisection on the scale) until
//! the net modelled joint torque — all muscles plus the coordinate's limit
//! torque ([`crate::torque`]) — is 15 N·m against the motion at the measured
//! end of range. The fits interact (the gastrocnemii add ankle torque in the
//! soleus posture, ...), so they are repeated in turn until no scale changes:
//! every target holds in the final model. A rule whose torque is already at
//! least 15 N·m with the nominal l_opt changes nothing.
//!
//! - rectus femoris: slow Duncan-Ely score 0/1/2 → l_opt scale 1.0/0.9/0.8;
//! - iliopsoas (eq. 6): Δθ_hip = (θ_bi − θ_uni)·mean(ma_knee/ma_hip) over the
//!   bi-articular knee flexors at the bilateral-popliteal posture; the
//!   contralateral iliopsoas is fitted to 15 N·m of flexing torque at hip
//!   flexion Δθ_hip (it stops hip extension there), knee and ankle at 0;
//! - knee extension deficit (`pROM_Knext`, knee angle): the upper onset of
//!   the knee limit torque moves to the measured angle − 2°;
//! - plantarflexion deficit, graded (`pf_deficit`: none/discrete/severe) or
//!   from the maximal plantarflexion (`pROM_Anklepf`, ankle angle, negative =
//!   plantarflexion: 'discrete' below the typical range, 'severe' below
//!   `plantarflexion_severe`): lower onset of the ankle limit torque at 25°
//!   plantarflexion ('discrete') or 0° ('severe').
//!
//! Angles in the exam are joint angles of the model's convention, degrees:
//! ankle dorsiflexion positive, knee flexion negative (the BCN sheets write
//! a popliteal angle of 65° of flexion as −65).

use crate::error::PersonalizeError;
use crate::exam::{canonical, ClinicalExam};
use crate::names::{coordinate_of, muscles_of, other_side};
use crate::torque::{posture_q, ParamSet, PostureGeometry};
use predgait_model::Model;

/// Net joint torque at the end of the measured range (seed: 15 N·m).
pub const TARGET_TORQUE: f64 = 15.0;
/// Activation of all muscles during the passive exam (seed: 1 %).
pub const EXAM_ACTIVATION: f64 = 0.01;
/// Knee limit-torque onset relative to the measured extension (seed: −2°).
pub const KNEE_ONSET_OFFSET_DEG: f64 = 2.0;
/// Ankle lower limit-torque onsets for a 'discrete' and a 'severe'
/// plantarflexion deficit (seed: 25° plantarflexion, 0°).
pub const PF_ONSET_DISCRETE_DEG: f64 = -25.0;
pub const PF_ONSET_SEVERE_DEG: f64 = 0.0;
/// Bounds of the fitted optimal-fiber-length scale.
pub const MIN_SCALE: f64 = 0.25;
/// Slow Duncan-Ely score 0, 1, 2 → rectus femoris l_opt scale (seed).
pub const DUNCAN_ELY_SCALE: [f64; 3] = [1.0, 0.9, 0.8];

/// Typical ranges (degrees, model joint-angle convention); a contracture is
/// modelled only outside them. predgait's defaults, from normative values
/// for typically developing children (the seed's ref. 43 is not
/// reproduced in the paper); override by constructing your own.
#[derive(Debug, Clone, PartialEq)]
pub struct TypicalRanges {
    /// Minimal typical dorsiflexion, knee flexed 90° (soleus).
    pub ankle_df_knee_flexed: f64,
    /// Minimal typical dorsiflexion, knee extended (gastrocnemii).
    pub ankle_df_knee_extended: f64,
    /// Minimal typical knee angle at the bilateral popliteal test (−30: 30° flexion).
    pub popliteal_bilateral: f64,
    /// Minimal typical passive knee extension (knee angle).
    pub knee_extension: f64,
    /// Minimal typical plantarflexion (ankle angle; −30: 30° plantarflexion).
    pub plantarflexion: f64,
    /// Plantarflexion less than this (ankle angle) is a 'severe' deficit.
    pub plantarflexion_severe: f64,
}

pub const TYPICAL_RANGES: TypicalRanges = TypicalRanges {
    ankle_df_knee_flexed: 10.0,
    ankle_df_knee_extended: 5.0,
    popliteal_bilateral: -30.0,
    knee_extension: 0.0,
    plantarflexion: -30.0,
    plantarflexion_severe: -10.0,
};

/// The muscles (name stems) each rule changes, for the gait2392/PredSim
/// 92-muscle family and the 2D gait1018/BCN models; overridable.
#[derive(Debug, Clone, PartialEq)]
pub struct ContractureMuscles {
    pub soleus: Vec<String>,
    pub gastrocnemii: Vec<String>,
    /// The seed's knee flexors: biceps femoris long head, semimembranosus,
    /// semitendinosus, gracilis, sartorius (2D: hamstrings).
    pub knee_flexors: Vec<String>,
    pub rectus_femoris: Vec<String>,
    pub iliopsoas: Vec<String>,
}

impl Default for ContractureMuscles {
    fn default() -> Self {
        let v = |x: &[&str]| x.iter().map(|s| s.to_string()).collect();
        ContractureMuscles {
            soleus: v(&["soleus"]),
            gastrocnemii: v(&["med_gas", "lat_gas", "gastroc"]),
            knee_flexors: v(&["bifemlh", "semimem", "semiten", "grac", "sar", "hamstrings"]),
            rectus_femoris: v(&["rect_fem"]),
            iliopsoas: v(&["iliacus", "psoas", "iliopsoas"]),
        }
    }
}

/// How a fit ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FitStatus {
    /// The torque equals the target at the fitted scale.
    Fitted,
    /// Already at least the target with the nominal l_opt: not changed.
    AlreadyAtTarget,
    /// Target not reached at the smallest scale [`MIN_SCALE`] (kept there).
    BoundReached,
}

/// One fitted contracture.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    pub rule: &'static str,
    pub muscles: Vec<String>,
    pub coordinate: String,
    /// Posture (coordinate, rad); all other coordinates 0.
    pub posture: Vec<(String, f64)>,
    pub exam_field: String,
    pub exam_value: f64,
    /// Signed target torque (N·m).
    pub target: f64,
    pub torque_nominal: f64,
    pub scale: f64,
    pub torque: f64,
    pub status: FitStatus,
}

/// Where a parameter change came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    pub exam_field: String,
    pub exam_value: f64,
}

/// Contractures estimated on one model geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct Contractures {
    /// Optimal fiber length scale per muscle (model order; 1 = unchanged).
    pub lopt_scale: Vec<f64>,
    pub lopt_source: Vec<Option<Source>>,
    /// Limit-torque onsets (lower, upper) per coordinate after the rules and their sources.
    pub limits: Vec<Option<(f64, f64)>>,
    pub limit_source: Vec<(Option<Source>, Option<Source>)>,
    pub fits: Vec<Fit>,
    /// Exam fields inside the typical range or absent: not personalized.
    pub notes: Vec<String>,
}

/// The exam fields the contracture rules read (canonical names without the `_r`/`_l` suffix).
pub const EXAM_FIELDS: [&str; 8] =
    ["duncan_ely", "prom_knext", "pf_deficit", "prom_anklepf", "prom_ankledf90", "prom_ankledf0", "prom_poplbi", "prom_popluni"];

fn field(exam: &ClinicalExam, name: &str) -> Option<Source> {
    // Keeps EXAM_FIELDS (the known fields of unknown-field warnings) in step with the rules.
    debug_assert!(
        EXAM_FIELDS.iter().any(|f| canonical(name).strip_suffix(['r', 'l']).and_then(|s| s.strip_suffix('_')) == Some(f)),
        "{name}"
    );
    let f = exam.fields.get(&canonical(name))?;
    Some(Source { exam_field: f.original.clone(), exam_value: f.value? })
}

/// Estimate the contractures of `model` (base parameters `base`) from the exam.
pub fn estimate(
    model: &Model,
    base: &ParamSet,
    exam: &ClinicalExam,
    typical: &TypicalRanges,
    muscles: &ContractureMuscles,
) -> Result<Contractures, PersonalizeError> {
    let nm = model.muscles.len();
    let mut p = base.clone();
    let mut out = Contractures {
        lopt_scale: vec![1.0; nm],
        lopt_source: vec![None; nm],
        limits: base.limits.iter().map(|l| l.map(|l| (l.lower, l.upper))).collect(),
        limit_source: vec![(None, None); model.n_coordinates()],
        fits: Vec::new(),
        notes: Vec::new(),
    };
    let deg = f64::to_radians;
    let bad = |f: &Source, m: String| PersonalizeError::new(exam.source.clone(), f.exam_field.clone(), m);
    let mut jobs: Vec<Job> = Vec::new();
    for side in ["r", "l"] {
        let (Some(_hip), Some(knee), Some(ankle)) = (
            coordinate_of(model, "hip_flexion", side),
            coordinate_of(model, "knee_angle", side),
            coordinate_of(model, "ankle_angle", side),
        ) else {
            out.notes.push(format!("side {side}: model lacks hip_flexion/knee_angle/ankle_angle_{side}; no contractures"));
            continue;
        };
        let cname = |c: usize| model.coordinates[c].name.clone();
        // Rectus femoris from the slow Duncan-Ely score.
        match field(exam, &format!("duncan_ely_{side}")) {
            Some(f) => {
                let s = DUNCAN_ELY_SCALE[f.exam_value as usize];
                for m in muscles_of(model, &muscles.rectus_femoris, side) {
                    out.lopt_scale[m] = s;
                    out.lopt_source[m] = Some(f.clone());
                    p.muscles[m].optimal_fiber_length = base.muscles[m].optimal_fiber_length * s;
                }
            }
            None => out.notes.push(format!("duncan_ely_{side}: not measured, rectus femoris not personalized")),
        }
        // Knee extension deficit → knee upper limit onset.
        if let Some(f) = field(exam, &format!("prom_knext_{side}")) {
            if f.exam_value > 10.0 {
                return Err(bad(&f, format!("knee extension is a knee angle (flexion negative) ≤ 10°, found {}", f.exam_value)));
            }
            if f.exam_value < typical.knee_extension {
                if let Some(l) = p.limits[knee].as_mut() {
                    l.upper = deg(f.exam_value - KNEE_ONSET_OFFSET_DEG);
                    out.limits[knee] = Some((l.lower, l.upper));
                    out.limit_source[knee].1 = Some(f);
                } else {
                    out.notes.push(format!("{}: {} has no PredSim limit torque, not personalized", f.exam_field, cname(knee)));
                }
            } else {
                out.notes.push(format!(
                    "{}: {} within the typical range (≥ {}°), knee limit torque not personalized",
                    f.exam_field, f.exam_value, typical.knee_extension
                ));
            }
        } else {
            out.notes.push(format!("prom_knext_{side}: not measured, knee limit torque not personalized"));
        }
        // Plantarflexion deficit → ankle lower limit onset: the graded field
        // if given, else from the measured maximal plantarflexion.
        if let Some(f) = field(exam, &format!("pf_deficit_{side}")) {
            let onset = [None, Some(PF_ONSET_DISCRETE_DEG), Some(PF_ONSET_SEVERE_DEG)][f.exam_value as usize];
            match (onset, p.limits[ankle].as_mut()) {
                (None, _) => out.notes.push(format!("{}: none, ankle limit torque not personalized", f.exam_field)),
                (Some(o), Some(l)) => {
                    l.lower = deg(o);
                    out.limits[ankle] = Some((l.lower, l.upper));
                    out.limit_source[ankle].0 = Some(f);
                }
                (Some(_), None) => {
                    out.notes.push(format!("{}: {} has no PredSim limit torque, not personalized", f.exam_field, cname(ankle)))
                }
            }
        } else if let Some(f) = field(exam, &format!("prom_anklepf_{side}")) {
            if f.exam_value > 20.0 {
                return Err(bad(
                    &f,
                    format!("maximal plantarflexion is an ankle angle (plantarflexion negative) ≤ 20°, found {}", f.exam_value),
                ));
            }
            if f.exam_value <= typical.plantarflexion {
                out.notes.push(format!(
                    "{}: {} within the typical range (≤ {}°), ankle limit torque not personalized",
                    f.exam_field, f.exam_value, typical.plantarflexion
                ));
            } else {
                let onset = if f.exam_value > typical.plantarflexion_severe { PF_ONSET_SEVERE_DEG } else { PF_ONSET_DISCRETE_DEG };
                if let Some(l) = p.limits[ankle].as_mut() {
                    l.lower = deg(onset);
                    out.limits[ankle] = Some((l.lower, l.upper));
                    out.limit_source[ankle].0 = Some(f);
                } else {
                    out.notes.push(format!("{}: {} has no PredSim limit torque, not personalized", f.exam_field, cname(ankle)));
                }
            }
        } else {
            out.notes.push(format!("prom_anklepf_{side}: not measured, ankle limit torque not personalized"));
        }
        // Soleus (knee 90° flexed) and gastrocnemii (knee extended).
        for (rule, stems, fname, knee_deg, min) in [
            ("soleus", &muscles.soleus, "prom_ankledf90", -90.0, typical.ankle_df_knee_flexed),
            ("gastrocnemii", &muscles.gastrocnemii, "prom_ankledf0", 0.0, typical.ankle_df_knee_extended),
        ] {
            let Some(f) = field(exam, &format!("{fname}_{side}")) else {
                out.notes.push(format!("{fname}_{side}: not measured, {rule} not personalized"));
                continue;
            };
            if f.exam_value >= min {
                out.notes.push(format!("{}: {} within the typical range (≥ {min}°), {rule} not personalized", f.exam_field, f.exam_value));
                continue;
            }
            let posture = vec![(cname(knee), deg(knee_deg)), (cname(ankle), deg(f.exam_value))];
            jobs.push(Job { rule, which: muscles_of(model, stems, side), c: ankle, posture, target: -TARGET_TORQUE, src: f });
        }
        // Knee flexors at the bilateral popliteal angle.
        if let Some(f) = field(exam, &format!("prom_poplbi_{side}")) {
            if f.exam_value > 10.0 {
                return Err(bad(&f, format!("the popliteal angle is a knee angle (flexion negative) ≤ 10°, found {}", f.exam_value)));
            }
            if f.exam_value >= typical.popliteal_bilateral {
                out.notes.push(format!(
                    "{}: {} within the typical range (≥ {}°), knee flexors not personalized",
                    f.exam_field, f.exam_value, typical.popliteal_bilateral
                ));
            } else {
                let posture = bilateral_posture(model, side, f.exam_value)?;
                jobs.push(Job {
                    rule: "knee flexors",
                    which: muscles_of(model, &muscles.knee_flexors, side),
                    c: knee,
                    posture,
                    target: -TARGET_TORQUE,
                    src: f,
                });
            }
        } else {
            out.notes.push(format!("prom_poplbi_{side}: not measured, knee flexors not personalized"));
        }
    }
    // Iliopsoas (eq. 6), after both sides' knee flexors.
    for side in ["r", "l"] {
        let (Some(bi), Some(uni)) = (field(exam, &format!("prom_poplbi_{side}")), field(exam, &format!("prom_popluni_{side}"))) else {
            out.notes.push(format!("prom_popluni_{side}/prom_poplbi_{side}: not both measured, contralateral iliopsoas not personalized"));
            continue;
        };
        if uni.exam_value > 10.0 {
            return Err(bad(&uni, format!("the popliteal angle is a knee angle (flexion negative) ≤ 10°, found {}", uni.exam_value)));
        }
        let dtheta = hip_flexion_increase(model, side, bi.exam_value, uni.exam_value, &muscles.knee_flexors)?;
        if dtheta <= 0.0 {
            out.notes.push(format!(
                "{}: unilateral popliteal angle not larger than the bilateral one, iliopsoas not personalized",
                uni.exam_field
            ));
            continue;
        }
        let c = other_side(side);
        let (Some(hip), Some(_)) = (coordinate_of(model, "hip_flexion", c), coordinate_of(model, "knee_angle", c)) else { continue };
        let posture = vec![(model.coordinates[hip].name.clone(), dtheta)];
        let src = Source { exam_field: format!("{} − {}", bi.exam_field, uni.exam_field), exam_value: bi.exam_value - uni.exam_value };
        jobs.push(Job { rule: "iliopsoas", which: muscles_of(model, &muscles.iliopsoas, c), c: hip, posture, target: TARGET_TORQUE, src });
    }
    // The fits interact (e.g. a shorter gastrocnemius adds ankle torque in the
    // soleus posture): repeat them in turn, each with the others' current
    // scales, until no scale changes (all targets then hold in the final model).
    jobs.retain(|j| {
        if j.which.is_empty() {
            out.notes.push(format!("{}: the model has no {} muscles", j.src.exam_field, j.rule));
        }
        !j.which.is_empty()
    });
    let geometry: Vec<PostureGeometry> =
        jobs.iter().map(|j| Ok(PostureGeometry::new(model, posture_q(model, &j.posture)?))).collect::<Result<_, PersonalizeError>>()?;
    let mut fits: Vec<Fit> = Vec::new();
    for pass in 0..MAX_PASSES {
        let mut change: f64 = 0.0;
        let mut now = Vec::new();
        for (j, pg) in jobs.iter().zip(&geometry) {
            let f = fit(model, &mut p, base, j, pg)?;
            let prev = fits.get(now.len()).map(|x: &Fit| x.scale).unwrap_or(1.0);
            change = change.max((f.scale - prev).abs());
            now.push(f);
        }
        fits = now;
        if change < 1e-13 || pass + 1 == MAX_PASSES {
            break;
        }
    }
    for (j, f) in jobs.iter().zip(&fits) {
        for &m in &j.which {
            out.lopt_scale[m] = f.scale;
            out.lopt_source[m] = if f.status == FitStatus::AlreadyAtTarget { None } else { Some(j.src.clone()) };
        }
    }
    out.fits = fits;
    Ok(out)
}

/// Passes over the interacting fits.
const MAX_PASSES: usize = 100;

/// One contracture to fit.
struct Job {
    rule: &'static str,
    which: Vec<usize>,
    c: usize,
    posture: Vec<(String, f64)>,
    target: f64,
    src: Source,
}

/// Bilateral popliteal posture: both hips flexed 90°, the tested knee at `knee_deg`.
fn bilateral_posture(model: &Model, side: &str, knee_deg: f64) -> Result<Vec<(String, f64)>, PersonalizeError> {
    let mut v = Vec::new();
    for s in ["r", "l"] {
        if let Some(h) = coordinate_of(model, "hip_flexion", s) {
            v.push((model.coordinates[h].name.clone(), 90f64.to_radians()));
        }
    }
    let k = coordinate_of(model, "knee_angle", side)
        .ok_or_else(|| PersonalizeError::new(model.name.clone(), format!("knee_angle_{side}"), "no such coordinate"))?;
    v.push((model.coordinates[k].name.clone(), knee_deg.to_radians()));
    Ok(v)
}

/// Eq. 6: increase of hip flexion (rad) from the popliteal angles (degrees),
/// with the moment arms of the bi-articular knee flexors (those spanning the
/// hip and the knee) at the bilateral-popliteal posture.
pub fn hip_flexion_increase<S: AsRef<str>>(
    model: &Model,
    side: &str,
    theta_bi: f64,
    theta_uni: f64,
    knee_flexors: &[S],
) -> Result<f64, PersonalizeError> {
    let (Some(hip), Some(knee)) = (coordinate_of(model, "hip_flexion", side), coordinate_of(model, "knee_angle", side)) else {
        return Err(PersonalizeError::new(model.name.clone(), format!("hip_flexion_{side}"), "eq. 6 needs hip_flexion and knee_angle"));
    };
    let pg = PostureGeometry::new(model, posture_q(model, &bilateral_posture(model, side, theta_bi)?)?);
    let ratios: Vec<f64> = muscles_of(model, knee_flexors, side)
        .into_iter()
        .map(|m| (pg.moment_arm(m, knee), pg.moment_arm(m, hip)))
        .filter(|(k, h)| *k != 0.0 && *h != 0.0)
        .map(|(k, h)| k / h)
        .collect();
    if ratios.is_empty() {
        return Err(PersonalizeError::new(model.name.clone(), format!("knee flexors ({side})"), "no bi-articular knee flexor for eq. 6"));
    }
    Ok((theta_bi - theta_uni).to_radians() * ratios.iter().sum::<f64>() / ratios.len() as f64)
}

/// Fit the l_opt scale of the job's muscles so that the net torque about
/// its coordinate in its posture equals its (signed) target; applied to `p`.
fn fit(model: &Model, p: &mut ParamSet, base: &ParamSet, job: &Job, pg: &PostureGeometry) -> Result<Fit, PersonalizeError> {
    let (which, c, target) = (&job.which, job.c, job.target);
    let dir = target.signum();
    // g(s) = dir·τ(s) − |target|, decreasing in s; a failed equilibrium
    // (fibers stretched beyond F̃ᵀ = 5) counts as above the target.
    let eval = |s: f64, p: &mut ParamSet| -> Result<Option<f64>, PersonalizeError> {
        for &m in which.iter() {
            p.muscles[m].optimal_fiber_length = base.muscles[m].optimal_fiber_length * s;
        }
        match pg.net_torque(model, p, c, EXAM_ACTIVATION) {
            Ok(t) => Ok(Some(t)),
            Err(_) if s < 1.0 => Ok(None),
            Err(e) => Err(e),
        }
    };
    let nominal = eval(1.0, p)?.expect("s = 1 returns or errors");
    let g = |t: Option<f64>| t.map(|t| dir * t - target.abs()).unwrap_or(f64::INFINITY);
    let (scale, status) = if g(Some(nominal)) >= 0.0 {
        (1.0, FitStatus::AlreadyAtTarget)
    } else if g(eval(MIN_SCALE, p)?) < 0.0 {
        (MIN_SCALE, FitStatus::BoundReached)
    } else {
        let (mut lo, mut hi) = (MIN_SCALE, 1.0);
        while hi - lo > 1e-13 {
            let mid = 0.5 * (lo + hi);
            if g(eval(mid, p)?) >= 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (lo, FitStatus::Fitted)
    };
    let torque = eval(scale, p)?.unwrap_or(f64::NAN);
    Ok(Fit {
        rule: job.rule,
        muscles: which.iter().map(|&m| model.muscles[m].name.clone()).collect(),
        coordinate: model.coordinates[c].name.clone(),
        posture: job.posture.clone(),
        exam_field: job.src.exam_field.clone(),
        exam_value: job.src.exam_value,
        target,
        torque_nominal: nominal,
        scale,
        torque,
        status,
    })
}
