//! The seed's eight models (Table 2) from a participant: GEN (scaled
//! reference), W (weakness), C (contractures), G (bony deformities: the
//! MRI-informed GEO geometry) and their combinations WC, WG, CG, WCG.
//!
//! - W: active-force scale factors from MMT ([`crate::weakness`]); on GEO
//!   geometry corrected by eq. 7 ([`crate::deformity`]).
//! - C: optimal fiber lengths and limit-torque onsets ([`crate::contracture`]),
//!   estimated on GEN for C/WC and separately on GEO for CG/WCG (seed).
//! - G: the GEO model file (its joint centres, muscle paths, optimal fiber
//!   and tendon slack lengths), scaled to the participant's mass like GEN
//!   when its mass differs, with GEN's max isometric forces; all other
//!   parameters (active-force scales, limit torques) as GEN.
//!   Without a `geo_model` the G variants use GEN's geometry (so G = GEN,
//!   WG = W, CG = C, WCG = WC); this is stated in the notes and the change table.
//! - Contracture fits use unit active-force scales (weakness does not change
//!   the passive exam at 1 % activation in the seed's procedure).

use crate::contracture::{self, ContractureMuscles, Contractures, TypicalRanges};
use crate::deformity::geo_weakness_ratio;
use crate::error::PersonalizeError;
use crate::exam::{canonical, read_exam, recorded_fields, ClinicalExam};
use crate::names::split_side;
use crate::osim_edit::OsimText;
use crate::participant::Participant;
use crate::scaling::{cost_scale_factors, scale_lengths, scale_to_mass};
use crate::torque::ParamSet;
use crate::weakness::{seed_muscle_groups, weakness_factors, MuscleGroup, Weakness};
use predgait_formats::personalization::CostScaleFactors;
use predgait_model::Model;
use std::collections::BTreeSet;

/// The eight models, in the seed's order.
pub const VARIANTS: [&str; 8] = ["GEN", "W", "C", "G", "WC", "WG", "CG", "WCG"];

/// The overridable tables.
#[derive(Debug, Clone)]
pub struct Options {
    pub groups: Vec<MuscleGroup>,
    pub typical: TypicalRanges,
    pub contracture_muscles: ContractureMuscles,
}

impl Default for Options {
    fn default() -> Self {
        Options { groups: seed_muscle_groups(), typical: contracture::TYPICAL_RANGES, contracture_muscles: ContractureMuscles::default() }
    }
}

/// One changed parameter (issue #6 contract of `personalization.json`).
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    pub model: String,
    pub target: String,
    pub parameter: String,
    pub old: f64,
    pub new: f64,
    pub exam_field: Option<String>,
    pub exam_value: Option<f64>,
}

/// One of the eight models.
#[derive(Debug, Clone)]
pub struct Variant {
    pub name: &'static str,
    /// The .osim text (GEN's or GEO's source, edited in place).
    pub osim: OsimText,
    /// Uses GEO geometry (false also for G variants without a geo_model).
    pub geo: bool,
    pub params: ParamSet,
}

/// Everything personalization produced.
#[derive(Debug, Clone)]
pub struct Personalization {
    pub participant: Participant,
    pub exam: ClinicalExam,
    pub gen: Model,
    pub geo: Option<Model>,
    pub weakness: Vec<Weakness>,
    /// Eq. 7 per muscle: (sf_geo, T_max^GEN, T_max^GEO) when computed.
    pub weakness_geo: Vec<(f64, Option<(f64, f64)>)>,
    pub contractures_gen: Contractures,
    pub contractures_geo: Contractures,
    pub variants: Vec<Variant>,
    pub changes: Vec<Change>,
    pub notes: Vec<String>,
    /// Problems worth a look that do not stop the personalization (unknown exam fields); they
    /// head the notes of `changes.md`.
    pub warnings: Vec<String>,
    /// The cost's subject scale factors s₁, s₄ (eq. 2–3), the same for every variant.
    pub cost_scale_factors: CostScaleFactors,
}

/// Every exam field predgait knows (canonical names, both sides): those the weakness groups of
/// `opts` and the contracture rules read, and the recorded-but-unused fields of the sheets.
pub fn known_exam_fields(opts: &Options) -> BTreeSet<String> {
    let stems =
        opts.groups.iter().flat_map(|g| g.exam_fields.iter().map(|f| canonical(f))).chain(contracture::EXAM_FIELDS.map(String::from));
    let mut known: BTreeSet<String> = stems.flat_map(|f| [format!("{f}_r"), format!("{f}_l")]).collect();
    known.extend(recorded_fields());
    known
}

/// The warnings of the exam's unknown fields.
fn unknown_field_warnings(exam: &ClinicalExam, opts: &Options) -> Vec<String> {
    exam.unknown_fields(&known_exam_fields(opts))
        .into_iter()
        .map(|u| {
            let hint = u.nearest.map(|n| format!(" (nearest known field: {n})")).unwrap_or_default();
            format!("{}: exam field '{}' is not one predgait knows, ignored{hint}", exam.source, u.original)
        })
        .collect()
}

fn load(text: &OsimText) -> Result<Model, PersonalizeError> {
    let spec =
        predgait_osim::parse_osim(&text.render(), &text.file).map_err(|e| PersonalizeError::new(text.file.clone(), "", e.to_string()))?;
    Model::from_osim(&spec).map_err(|e| PersonalizeError::new(text.file.clone(), e.component.clone(), e.message.clone()))
}

/// Apply optimal-fiber-length scales and limit onsets to a parameter set.
fn with_contractures(base: &ParamSet, c: &Contractures) -> ParamSet {
    let mut p = base.clone();
    for (m, s) in c.lopt_scale.iter().enumerate() {
        p.muscles[m].optimal_fiber_length = base.muscles[m].optimal_fiber_length * s;
    }
    for (k, l) in p.limits.iter_mut().enumerate() {
        if let (Some(l), Some((lo, up))) = (l.as_mut(), c.limits[k]) {
            l.lower = lo;
            l.upper = up;
        }
    }
    p
}

/// Write a parameter set's MTU parameters that differ from the text's.
fn write_muscles(text: &mut OsimText, model: &Model, p: &ParamSet) -> Result<(), PersonalizeError> {
    for (m, mu) in model.muscles.iter().enumerate() {
        let q = &p.muscles[m];
        for (prop, old, new) in [
            ("optimal_fiber_length", mu.optimal_fiber_length, q.optimal_fiber_length),
            ("tendon_slack_length", mu.tendon_slack_length, q.tendon_slack_length),
            ("max_isometric_force", mu.max_isometric_force, q.max_isometric_force),
        ] {
            if old != new {
                text.set_number(&mu.name, &[prop], new)?;
            }
        }
    }
    Ok(())
}

/// Run the whole personalization for a participant.
pub fn personalize(part: &Participant, opts: &Options) -> Result<Personalization, PersonalizeError> {
    let mut notes = Vec::new();
    let exam = read_exam(&part.exam)?;
    let warnings = unknown_field_warnings(&exam, opts);
    // GEN: the participant's model, scaled to the participant's mass if it differs.
    let src_text = OsimText::read(&part.model)?;
    let src = load(&src_text)?;
    let mut gen_text = src_text.clone();
    let mut changes = Vec::new();
    let (scale_factors, note) = cost_scale_factors(part, &src)?;
    notes.push(note);
    if let (Some(h), Some(h0)) = (part.height, part.model_height) {
        let s = h / h0;
        if (s - 1.0).abs() > 1e-9 {
            let n = scale_lengths(&mut gen_text, s)?;
            notes.push(format!("segment lengths scaled by height {h} m / model height {h0} m = {s:.6} ({n} values)"));
            changes.push(Change {
                model: "GEN".into(),
                target: "model".into(),
                parameter: "length_scale".into(),
                old: 1.0,
                new: s,
                exam_field: Some("participant.height".into()),
                exam_value: Some(h),
            });
        }
    } else if part.height.is_some() {
        notes.push("height given without model_height: segment lengths taken as scaled".into());
    }
    if let Some(mass) = part.mass {
        let edits = scale_to_mass(&mut gen_text, &src, mass)?;
        if edits.is_empty() {
            notes.push(format!("model mass {:.3} kg equals the participant's: taken as scaled", src.mass()));
        } else {
            notes.push(format!("model scaled from {:.3} kg to {mass} kg (F_max × r^(2/3), eq. 4)", src.mass()));
        }
        for (target, parameter, old, new) in edits {
            changes.push(Change {
                model: "GEN".into(),
                target,
                parameter,
                old,
                new,
                exam_field: Some("participant.mass".into()),
                exam_value: Some(mass),
            });
        }
    } else {
        notes.push("no participant mass: the model is taken as scaled".into());
    }
    let gen = load(&gen_text)?;
    let gen_p = ParamSet::of_model(&gen);
    // GEO: the MRI-informed geometry with GEN's max isometric forces.
    let (geo_text, geo) = match &part.geo_model {
        Some(path) => {
            let mut t = OsimText::read(path)?;
            let mut g = load(&t)?;
            // Same anthropometry as GEN: body masses to the participant's mass.
            if let Some(mass) = part.mass {
                if !scale_to_mass(&mut t, &g, mass)?.is_empty() {
                    notes.push(format!("GEO model scaled from {:.3} kg to {mass} kg (same rules as GEN)", g.mass()));
                    g = load(&t)?;
                }
            }
            let names = |m: &Model| m.muscles.iter().map(|x| x.name.clone()).collect::<Vec<_>>();
            if names(&g) != names(&gen) || g.coordinates.iter().map(|c| &c.name).ne(gen.coordinates.iter().map(|c| &c.name)) {
                return Err(PersonalizeError::new(
                    path.display().to_string(),
                    "",
                    "the GEO model must have the GEN model's muscles and coordinates, in the same order",
                ));
            }
            for (m, mu) in g.muscles.iter().enumerate() {
                if mu.max_isometric_force != gen.muscles[m].max_isometric_force {
                    t.set_number(&mu.name, &["max_isometric_force"], gen.muscles[m].max_isometric_force)?;
                }
            }
            let g = load(&t)?;
            (t, Some(g))
        }
        None => {
            notes.push("no geo_model: G, WG, CG and WCG use the GEN geometry (G = GEN, WG = W, CG = C, WCG = WC)".into());
            (gen_text.clone(), None)
        }
    };
    let geo_model = geo.as_ref().unwrap_or(&gen);
    let geo_p = ParamSet::of_model(geo_model);
    // W and eq. 7.
    let names: Vec<&str> = gen.muscles.iter().map(|m| m.name.as_str()).collect();
    let weakness = weakness_factors(&exam, &names, &opts.groups);
    let mut weakness_geo = Vec::new();
    for w in &weakness {
        let g = opts.groups.iter().find(|g| g.name == w.group).expect("weakness_factors uses these groups");
        let side = split_side(&w.muscle).1;
        let (ratio, t) =
            if geo.is_some() && w.factor != 1.0 { geo_weakness_ratio((&gen, &gen_p), (geo_model, &geo_p), g, side)? } else { (1.0, None) };
        weakness_geo.push((w.factor * ratio, t));
    }
    for name in exam.not_measured() {
        notes.push(format!("{name}: not measured, not personalized"));
    }
    // C on GEN and on GEO.
    let contractures_gen = contracture::estimate(&gen, &gen_p, &exam, &opts.typical, &opts.contracture_muscles)?;
    let contractures_geo = match &geo {
        Some(g) => contracture::estimate(g, &geo_p, &exam, &opts.typical, &opts.contracture_muscles)?,
        None => contractures_gen.clone(),
    };
    // The eight parameter sets.
    let index = |m: &str| gen.muscle(m).expect("weakness lists model muscles");
    let weak = |base: &ParamSet, geo_corrected: bool| {
        let mut p = base.clone();
        for (k, w) in weakness.iter().enumerate() {
            p.muscles[index(&w.muscle)].active_force_scale = if geo_corrected { weakness_geo[k].0 } else { w.factor };
        }
        p
    };
    let mut variants = Vec::new();
    for name in VARIANTS {
        let (w, c, g) = (name.contains('W'), name.contains('C'), name.contains('G') && name != "GEN");
        let (mut text, model, base, cont) =
            if g { (geo_text.clone(), geo_model, &geo_p, &contractures_geo) } else { (gen_text.clone(), &gen, &gen_p, &contractures_gen) };
        let p = if c { with_contractures(base, cont) } else { base.clone() };
        let p = if w { weak(&p, g && geo.is_some()) } else { p };
        write_muscles(&mut text, model, &p)?;
        variants.push(Variant { name, osim: text, geo: g && geo.is_some(), params: p });
    }
    // Changes of every variant relative to GEN, with their sources.
    for v in &variants[1..] {
        let (cont, model) = if v.name.contains('G') { (&contractures_geo, geo_model) } else { (&contractures_gen, &gen) };
        for (m, mu) in model.muscles.iter().enumerate() {
            let (a, b) = (&gen_p.muscles[m], &v.params.muscles[m]);
            let wk = weakness.iter().position(|w| w.muscle == mu.name);
            let wsrc = wk.map(|k| (weakness[k].exam_field.clone(), weakness[k].score));
            let csrc = cont.lopt_source[m].as_ref().map(|s| (Some(s.exam_field.clone()), Some(s.exam_value)));
            let geo_src = (part.geo_model.as_ref().map(|p| format!("geo_model {}", p.display())), None);
            for (param, old, new, src) in [
                ("active_force_scale", a.active_force_scale, b.active_force_scale, wsrc.clone()),
                ("optimal_fiber_length", a.optimal_fiber_length, b.optimal_fiber_length, csrc.or(Some(geo_src.clone()))),
                ("tendon_slack_length", a.tendon_slack_length, b.tendon_slack_length, Some(geo_src.clone())),
                ("max_isometric_force", a.max_isometric_force, b.max_isometric_force, Some(geo_src.clone())),
            ] {
                if old != new {
                    let (f, x) = src.unwrap_or((None, None));
                    changes.push(Change {
                        model: v.name.into(),
                        target: mu.name.clone(),
                        parameter: param.into(),
                        old,
                        new,
                        exam_field: f,
                        exam_value: x,
                    });
                }
            }
        }
        for (k, co) in model.coordinates.iter().enumerate() {
            let (Some(a), Some(b)) = (gen_p.limits[k], v.params.limits[k]) else { continue };
            for (param, old, new, src) in [
                ("limit_torque_lower_onset", a.lower, b.lower, &cont.limit_source[k].0),
                ("limit_torque_upper_onset", a.upper, b.upper, &cont.limit_source[k].1),
            ] {
                if old != new {
                    changes.push(Change {
                        model: v.name.into(),
                        target: co.name.clone(),
                        parameter: param.into(),
                        old,
                        new,
                        exam_field: src.as_ref().map(|s| s.exam_field.clone()),
                        exam_value: src.as_ref().map(|s| s.exam_value),
                    });
                }
            }
        }
    }
    notes.extend(contractures_gen.notes.iter().cloned());
    if geo.is_some() {
        // The fits on the GEO model have notes of their own.
        notes.extend(contractures_geo.notes.iter().map(|n| format!("GEO: {n}")));
    }
    Ok(Personalization {
        participant: part.clone(),
        exam,
        gen,
        geo,
        weakness,
        weakness_geo,
        contractures_gen,
        contractures_geo,
        variants,
        changes,
        notes,
        warnings,
        cost_scale_factors: scale_factors,
    })
}
