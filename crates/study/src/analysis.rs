//! The study's outcome analysis (seed, "Outcome measures and statistical analysis"), from the result
//! store: the lowest-cost converged solution per model, agreement with the measured mean per DOF and
//! side, sagittal / non-sagittal means, median and IQR across participants with MID flags, SPM1D
//! paired t-tests GEN vs each model per DOF (legs pooled), and Shapley values of W, C, G.
//!
//! SPM1D is computed only across enough participants ([`Study::spm_min_participants`], default
//! [`predgait_formats::study::DEFAULT_SPM_MIN_PARTICIPANTS`] = 5) and refused, saying so, below
//! that. The seed pools both legs of each child (pairs = participants × legs), but the two legs of
//! one child are not independent samples of the children the test speaks about: the sample is
//! the participants.
//! One child gives 2 pairs, df = 1 and an RFT threshold of ±1286 on 101 nodes — a "significant"
//! cluster from two curves. Five keeps the conservative count (one observation per child) at
//! 4 degrees of freedom, where the two-tailed 0D critical t (2.78) is within 1.5× of its
//! large-sample value (1.96) and no single child weighs more than a fifth; the seed had 8.

use crate::agreement::{beyond_mid, mean, pearson_r, rmsd, MedianIqr, MID_R, MID_RMSD_DEG};
use crate::dofs::{Dof, Plane, Side, DOFS};
use crate::gait_cycle::{MeasuredGait, TrialEvents};
use crate::predicted::{predicted_curves, Curves};
use crate::store::{plan, Store};
use crate::study_config::Study;
use crate::variants::{variants, Alias, Variants};
use crate::walking_speed::WalkingSpeed;
use crate::{shapley, ttest_paired, EightModels, ShapleyResult, SpmInference};
use serde_json::{json, Value};
use std::collections::BTreeMap;

/// The solution kept for a model: the converged solve with the lowest objective (the seed's rule).
#[derive(Debug, Clone)]
pub struct BestSolve {
    pub solve: String,
    pub guess: usize,
    pub guess_label: String,
    pub objective: f64,
}

/// The next-lowest converged solve of a model beside the one kept: how far the seed's choice is
/// from its alternative, in cost and in gait. Two optima of nearly one cost can be two gaits.
#[derive(Debug, Clone)]
pub struct RunnerUp {
    pub solve: String,
    pub guess_label: String,
    pub objective: f64,
    /// 100 (objective / kept objective − 1).
    pub excess_percent: f64,
    /// Mean over the sagittal DOFs and both sides of the RMSD (°) between its predicted cycle and
    /// the kept one's (each cut at its heel strikes); None where its outputs cannot be read.
    pub rmsd_sagittal_to_kept: Option<f64>,
}

/// Converged solves within this fraction above the kept one's cost count as its spare (the seed
/// keeps the lowest of ≥ 2 guesses; a second one nearby says the choice is reproducible).
pub const SPARE_FRACTION: f64 = 0.01;

/// One model of one participant.
#[derive(Debug, Clone)]
pub struct ModelResult {
    pub model: String,
    /// The variant is the same model as another ([`crate::variants`]): the counts, the solve kept
    /// and the curves are that model's.
    pub same: Option<Alias>,
    pub finished: usize,
    pub converged: usize,
    pub planned: usize,
    pub best: Option<BestSolve>,
    /// Converged solves within [`SPARE_FRACTION`] of the kept one's cost, the kept one included.
    pub within_spare: usize,
    pub runner_up: Option<RunnerUp>,
    /// Why there is no curve (none converged, solves missing, unreadable outputs).
    pub note: Option<String>,
    pub curves: Option<Curves>,
}

/// RMSD and r of one DOF on one side.
#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    pub model: String,
    pub dof: &'static str,
    pub side: Side,
    pub rmsd: f64,
    pub r: Option<f64>,
}

/// The four summary outcomes of a participant–model pair.
pub const OUTCOMES: [&str; 4] = ["rmsd_sagittal", "rmsd_non_sagittal", "r_sagittal", "r_non_sagittal"];

#[derive(Debug, Clone)]
pub struct ParticipantAnalysis {
    pub id: String,
    /// The speed simulated, m/s, and the speed measured from the markers.
    pub speed: f64,
    pub measured_speed: Option<WalkingSpeed>,
    /// The gait trials with their events and where these come from.
    pub trials: Vec<TrialEvents>,
    /// Notes of the event detection and stride checks.
    pub notes: Vec<String>,
    pub measured: MeasuredGait,
    pub models: Vec<ModelResult>,
    pub metrics: Vec<Metric>,
    /// outcome → model → value
    pub outcomes: BTreeMap<&'static str, BTreeMap<String, f64>>,
    /// outcome → Shapley result (when all eight models have the outcome)
    pub shapley: BTreeMap<&'static str, ShapleyResult>,
}

/// What SPM1D gave for one DOF and model.
#[derive(Debug, Clone)]
pub enum SpmOutcome {
    Computed(SpmInference),
    /// Too few participants for the test to mean something (the reason, with the minimum).
    Refused(String),
    /// The test could not be computed (no solutions, zero variance, …).
    Failed(String),
}

/// SPM1D of one DOF: GEN vs one model.
#[derive(Debug, Clone)]
pub struct SpmResult {
    pub model: String,
    pub dof: &'static str,
    pub n_pairs: usize,
    /// Participants contributing pairs.
    pub n_participants: usize,
    pub result: SpmOutcome,
}

#[derive(Debug, Clone, PartialEq)]
pub struct OutcomeSummary {
    pub model: String,
    pub outcome: &'static str,
    pub stats: MedianIqr,
    /// median(model) − median(GEN)
    pub diff_from_gen: Option<f64>,
    /// IQR(model) − IQR(GEN)
    pub iqr_diff_from_gen: Option<f64>,
    pub beyond_mid: Option<bool>,
}

#[derive(Debug, Clone)]
pub struct StudyAnalysis {
    pub name: String,
    pub models: Vec<String>,
    pub alpha: f64,
    /// Fewest participants SPM1D is computed with.
    pub spm_min_participants: usize,
    pub participants: Vec<ParticipantAnalysis>,
    pub summary: Vec<OutcomeSummary>,
    pub spm: Vec<SpmResult>,
    /// Shapley values of the medians across participants, per outcome.
    pub shapley: BTreeMap<&'static str, ShapleyResult>,
}

fn pick_best(study: &Study, store: &Store, variants: &Variants, participant: &str, model: &str) -> Result<ModelResult, String> {
    // An alias's solves are its representative's, each once (GEN's from two aliases' solutions
    // may be one solve).
    let representative = variants.representative(model);
    let mut specs: Vec<_> = Vec::new();
    for s in plan(study).into_iter().filter(|s| s.participant == participant && s.model == representative) {
        if let Some(r) = variants.solve_for(study, &s).filter(|r| !specs.contains(r)) {
            specs.push(r);
        }
    }
    let same = variants.alias(model).cloned();
    let mut r = ModelResult {
        model: model.into(),
        same,
        finished: 0,
        converged: 0,
        planned: specs.len(),
        best: None,
        within_spare: 0,
        runner_up: None,
        note: None,
        curves: None,
    };
    // The converged solves by cost; the first of equal costs in the plan's order stays first.
    let mut converged: Vec<BestSolve> = Vec::new();
    for s in &specs {
        let Some(rec) = store.record(s)? else { continue };
        r.finished += 1;
        if rec.converged {
            r.converged += 1;
            let obj = rec.objective.unwrap_or(f64::INFINITY);
            converged.push(BestSolve { solve: s.id(), guess: s.guess, guess_label: study.guesses[s.guess].label(), objective: obj });
        }
    }
    converged.sort_by(|a, b| a.objective.total_cmp(&b.objective));
    r.best = converged.first().cloned();
    let solve_dir = |id: &str| store.root.join("solves").join(id);
    match &r.best {
        None if r.finished == 0 => r.note = Some(format!("no finished solve (0 of {})", r.planned)),
        None => r.note = Some(format!("none of the {} finished solves converged", r.finished)),
        Some(b) => match predicted_curves(&solve_dir(&b.solve)) {
            Ok(c) => r.curves = Some(c),
            Err(e) => r.note = Some(e),
        },
    }
    if let Some(b) = &r.best {
        r.within_spare = converged.iter().filter(|c| c.objective <= b.objective + SPARE_FRACTION * b.objective.abs()).count();
        r.runner_up = converged.get(1).map(|c| RunnerUp {
            solve: c.solve.clone(),
            guess_label: c.guess_label.clone(),
            objective: c.objective,
            excess_percent: 100.0 * (c.objective / b.objective - 1.0),
            rmsd_sagittal_to_kept: r.curves.as_ref().zip(predicted_curves(&solve_dir(&c.solve)).ok()).and_then(|(kept, other)| {
                let v: Vec<f64> = kept
                    .iter()
                    .filter(|((d, _), _)| crate::dofs::dof(d).is_some_and(|d| d.plane == Plane::Sagittal))
                    .filter_map(|(k, a)| other.get(k).map(|o| rmsd(a, o)))
                    .collect();
                mean(&v)
            }),
        });
    }
    if r.best.is_some() && r.finished < r.planned {
        let n = format!("{} of {} solves finished", r.finished, r.planned);
        r.note = Some(r.note.map_or(n.clone(), |x| format!("{x}; {n}")));
    }
    if let Some(a) = &r.same {
        let n = format!("{}: {}'s solves", a.describe(), a.same_as);
        r.note = Some(r.note.map_or(n.clone(), |x| format!("{n}; {x}")));
    }
    Ok(r)
}

fn plane_mean(metrics: &[Metric], model: &str, plane: Plane, f: impl Fn(&Metric) -> Option<f64>) -> Option<f64> {
    let v: Vec<f64> =
        metrics.iter().filter(|m| m.model == model && crate::dofs::dof(m.dof).is_some_and(|d| d.plane == plane)).filter_map(f).collect();
    mean(&v)
}

fn analyse_participant(study: &Study, store: &Store, p: &crate::participant::Participant) -> Result<ParticipantAnalysis, String> {
    let measured = p.measured.clone();
    let variants = variants(study, store, &p.id)?;
    let mut models = Vec::new();
    for m in &study.models {
        models.push(pick_best(study, store, &variants, &p.id, m)?);
    }
    let mut metrics = Vec::new();
    for mr in &models {
        let Some(curves) = &mr.curves else { continue };
        for ((dof, side), meas) in &measured.curves {
            if let Some(sim) = curves.get(&(*dof, *side)) {
                metrics.push(Metric {
                    model: mr.model.clone(),
                    dof,
                    side: *side,
                    rmsd: rmsd(sim, &meas.mean),
                    r: pearson_r(sim, &meas.mean),
                });
            }
        }
    }
    let mut outcomes: BTreeMap<&'static str, BTreeMap<String, f64>> = BTreeMap::new();
    for mr in &models {
        let vals = [
            plane_mean(&metrics, &mr.model, Plane::Sagittal, |m| Some(m.rmsd)),
            plane_mean(&metrics, &mr.model, Plane::NonSagittal, |m| Some(m.rmsd)),
            plane_mean(&metrics, &mr.model, Plane::Sagittal, |m| m.r),
            plane_mean(&metrics, &mr.model, Plane::NonSagittal, |m| m.r),
        ];
        for (o, v) in OUTCOMES.iter().zip(vals) {
            if let Some(v) = v {
                outcomes.entry(o).or_default().insert(mr.model.clone(), v);
            }
        }
    }
    let shapley = shapley_of(&outcomes);
    Ok(ParticipantAnalysis {
        id: p.id.clone(),
        speed: p.speed,
        measured_speed: p.measured_speed,
        trials: p.trials.clone(),
        notes: p.notes.clone(),
        measured,
        models,
        metrics,
        outcomes,
        shapley,
    })
}

/// Shapley values for every outcome that all eight models have.
fn shapley_of(outcomes: &BTreeMap<&'static str, BTreeMap<String, f64>>) -> BTreeMap<&'static str, ShapleyResult> {
    let mut out = BTreeMap::new();
    for (o, by_model) in outcomes {
        if let Ok(m) = EightModels::from_pairs(by_model.iter().map(|(k, v)| (k.as_str(), *v))) {
            out.insert(*o, shapley(&m));
        }
    }
    out
}

/// SPM1D paired t-test per DOF, GEN vs `model`, on the absolute deviation of simulated from mean
/// measured angles, left and right legs pooled (each participant–side one pair). A = |GEN − measured|,
/// B = |model − measured|: positive t where the personalized model is closer to the measurement.
fn spm_for(parts: &[ParticipantAnalysis], model: &str, dof: &Dof, alpha: f64, min_participants: usize) -> SpmResult {
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let mut n_participants = 0;
    for p in parts {
        let curves = |m: &str| p.models.iter().find(|r| r.model == m).and_then(|r| r.curves.as_ref());
        let (Some(g), Some(c)) = (curves("GEN"), curves(model)) else { continue };
        let before = a.len();
        for side in Side::BOTH {
            let key = (dof.key, side);
            if let (Some(meas), Some(gs), Some(ms)) = (p.measured.curves.get(&key), g.get(&key), c.get(&key)) {
                a.push(gs.iter().zip(&meas.mean).map(|(x, y)| (x - y).abs()).collect::<Vec<f64>>());
                b.push(ms.iter().zip(&meas.mean).map(|(x, y)| (x - y).abs()).collect::<Vec<f64>>());
            }
        }
        n_participants += usize::from(a.len() > before);
    }
    let n_pairs = a.len();
    let with_both =
        parts.iter().filter(|p| ["GEN", model].iter().all(|m| p.models.iter().any(|r| r.model == *m && r.curves.is_some()))).count();
    // GEN itself for every participant: the differences are zero, there is nothing to test.
    let same_as_gen =
        parts.iter().all(|p| p.models.iter().any(|r| r.model == model && r.same.as_ref().is_some_and(|a| a.same_as == "GEN")));
    let result = if with_both == 0 {
        SpmOutcome::Failed(format!("no participant has solutions of both GEN and {model}"))
    } else if same_as_gen {
        SpmOutcome::Failed(format!("not tested: {model} is the same model as GEN for every participant (no difference to test)"))
    } else if n_participants < min_participants {
        SpmOutcome::Refused(format!(
            "not tested: {n_participants} participant{} ({n_pairs} pairs, legs pooled); SPM1D needs at least {min_participants} \
             participants for a verdict (the legs of one child are not independent samples)",
            if n_participants == 1 { "" } else { "s" }
        ))
    } else {
        match ttest_paired(&a, &b).and_then(|t| t.inference(alpha, true)) {
            Ok(inf) => SpmOutcome::Computed(inf),
            Err(e) => SpmOutcome::Failed(e.to_string()),
        }
    };
    SpmResult { model: model.into(), dof: dof.key, n_pairs, n_participants, result }
}

/// Analyse a study from its store (solves need not all be finished: what is missing is reported).
pub fn analyse(study: &Study) -> Result<StudyAnalysis, String> {
    let store = Store { root: study.out.clone() };
    let participants = study.participants.iter().map(|p| analyse_participant(study, &store, p)).collect::<Result<Vec<_>, String>>()?;
    let mut summary = Vec::new();
    let mut medians: BTreeMap<&'static str, BTreeMap<String, f64>> = BTreeMap::new();
    for o in OUTCOMES {
        let gen_values: Vec<f64> = participants.iter().filter_map(|p| p.outcomes.get(o)?.get("GEN").copied()).collect();
        let gen = MedianIqr::of(&gen_values);
        let mid = if o.starts_with("rmsd") { MID_RMSD_DEG } else { MID_R };
        for m in &study.models {
            let v: Vec<f64> = participants.iter().filter_map(|p| p.outcomes.get(o)?.get(m).copied()).collect();
            if let Some(stats) = MedianIqr::of(&v) {
                medians.entry(o).or_default().insert(m.clone(), stats.median);
                let diff = gen.filter(|_| m != "GEN").map(|g| stats.median - g.median);
                summary.push(OutcomeSummary {
                    model: m.clone(),
                    outcome: o,
                    stats,
                    diff_from_gen: diff,
                    iqr_diff_from_gen: gen.filter(|_| m != "GEN").map(|g| stats.iqr() - g.iqr()),
                    beyond_mid: diff.map(|d| beyond_mid(d, 0.0, mid)),
                });
            }
        }
    }
    let mut spm = Vec::new();
    for dof in DOFS.iter() {
        if !participants.iter().any(|p| p.measured.curves.keys().any(|(d, _)| *d == dof.key)) {
            continue;
        }
        for m in study.models.iter().filter(|m| *m != "GEN") {
            spm.push(spm_for(&participants, m, dof, study.alpha, study.spm_min_participants));
        }
    }
    Ok(StudyAnalysis {
        name: study.name.clone(),
        models: study.models.clone(),
        alpha: study.alpha,
        spm_min_participants: study.spm_min_participants,
        participants,
        summary,
        shapley: shapley_of(&medians),
        spm,
    })
}

impl StudyAnalysis {
    /// Every number of the analysis as JSON.
    pub fn to_json(&self) -> Value {
        let parts: Vec<Value> = self
            .participants
            .iter()
            .map(|p| {
                let measured: Vec<Value> = p
                    .measured
                    .curves
                    .iter()
                    .map(|((d, s), c)| json!({"dof": d, "side": s.name(), "n_strides": c.n_strides, "mean": c.mean, "sd": c.sd}))
                    .collect();
                let models: Vec<Value> = p
                    .models
                    .iter()
                    .map(|m| {
                        json!({
                            "model": m.model, "planned": m.planned, "finished": m.finished, "converged": m.converged,
                            "same_model_as": m.same.as_ref().map(|a| &a.same_as), "same_model_reason": m.same.as_ref().map(|a| &a.reason),
                            "best": m.best.as_ref().map(|b| json!({"solve": b.solve, "guess": b.guess, "guess_label": b.guess_label, "objective": b.objective})),
                            "within_1_percent": m.best.as_ref().map(|_| m.within_spare),
                            "runner_up": m.runner_up.as_ref().map(|u| json!({"solve": u.solve, "guess_label": u.guess_label, "objective": u.objective,
                                "excess_percent": u.excess_percent, "rmsd_sagittal_to_kept_deg": u.rmsd_sagittal_to_kept})),
                            "note": m.note,
                            "curves": m.curves.as_ref().map(|c| c.iter().map(|((d, s), v)| json!({"dof": d, "side": s.name(), "angles": v})).collect::<Vec<_>>()),
                        })
                    })
                    .collect();
                let metrics: Vec<Value> =
                    p.metrics.iter().map(|m| json!({"model": m.model, "dof": m.dof, "side": m.side.name(), "rmsd": m.rmsd, "r": m.r})).collect();
                let side = |t: &TrialEvents, s: Side| {
                    json!({"source": t.source(s).map(|x| x.name()), "heel_strikes": t.heel_strikes(s),
                           "toe_offs": t.toe_offs[crate::marker_events::side_index(s)]})
                };
                let trials: Vec<Value> = p
                    .trials
                    .iter()
                    .map(|t| json!({"file": t.file, "markers": t.markers, "left": side(t, Side::Left), "right": side(t, Side::Right)}))
                    .collect();
                let used: Vec<Value> = p
                    .measured
                    .used
                    .iter()
                    .map(|s| json!({"file": p.trials[s.trial].file, "side": s.side.name(), "start": s.start, "end": s.end}))
                    .collect();
                json!({
                    "id": p.id, "speed": p.speed,
                    "measured_speed": p.measured_speed.map(|v| json!({"speed": v.speed, "strides": v.strides, "seconds": v.seconds})),
                    "trials": trials, "strides_used": used, "strides_rejected": p.measured.rejected, "notes": p.notes,
                    "measured": measured, "not_measured": p.measured.not_measured().iter().map(|d| d.key).collect::<Vec<_>>(),
                    "models": models, "metrics": metrics,
                    "outcomes": p.outcomes,
                    "shapley": p.shapley.iter().map(|(o, s)| (o.to_string(), s.to_json())).collect::<serde_json::Map<_, _>>(),
                })
            })
            .collect();
        let summary: Vec<Value> = self
            .summary
            .iter()
            .map(|s| {
                json!({"model": s.model, "outcome": s.outcome, "n": s.stats.n, "median": s.stats.median, "q1": s.stats.q1, "q3": s.stats.q3,
                       "iqr": s.stats.iqr(), "diff_from_gen": s.diff_from_gen, "iqr_diff_from_gen": s.iqr_diff_from_gen, "beyond_mid": s.beyond_mid})
            })
            .collect();
        let spm: Vec<Value> = self
            .spm
            .iter()
            .map(|s| {
                let head = json!({"model": s.model, "dof": s.dof, "n_pairs": s.n_pairs, "n_participants": s.n_participants});
                let (key, value) = match &s.result {
                    SpmOutcome::Computed(inf) => ("spm", inf.to_json()),
                    SpmOutcome::Refused(why) => ("refused", json!(why)),
                    SpmOutcome::Failed(e) => ("error", json!(e)),
                };
                let mut o = head;
                o[key] = value;
                o
            })
            .collect();
        json!({
            "study": self.name,
            "models": self.models,
            "mid": {"rmsd_deg": MID_RMSD_DEG, "r": MID_R},
            "alpha": self.alpha,
            "participants": parts,
            "summary": summary,
            "spm": spm,
            "spm_design": "paired t-test (two-tailed), A = |GEN - measured mean|, B = |model - measured mean|, one pair per participant and side",
            "spm_min_participants": self.spm_min_participants,
            "shapley": self.shapley.iter().map(|(o, s)| (o.to_string(), s.to_json())).collect::<serde_json::Map<_, _>>(),
        })
    }
}
