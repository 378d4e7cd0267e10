//! The result store: one folder per finished solve, written atomically (staged in `tmp/`, then
//! renamed into `solves/`), so a killed study loses nothing finished and a re-run skips it.
//!
//! ```text
//! OUT/personalized/<participant>/   GEN.osim … WCG.osim, personalization.json (from `personalize`)
//! OUT/solves/<participant>__<model>__g<k>/   simulate's outputs + solve.json (the record)
//! OUT/failed/<solve>.json   a solver command that failed (retried on the next run)
//! OUT/logs/<solve>.log      output of the last attempt
//! OUT/tmp/                  staging; anything left here is an unfinished attempt
//! OUT/surrogates/           muscle-geometry surrogates, one file per geometry, fitted by the
//!                           first solve of a geometry and read by the others (the running
//!                           predgait as the solver; a `solver` of the user's own is not told)
//! OUT/analysis/, OUT/report/, OUT/slurm/
//! ```

use crate::study_config::{GuessSpec, Study};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// One planned solve: a participant's model from one initial guess.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveSpec {
    pub participant: String,
    pub model: String,
    /// Index into the study's guesses.
    pub guess: usize,
}

impl SolveSpec {
    /// The folder name in `solves/`.
    pub fn id(&self) -> String {
        format!("{}__{}__g{}", self.participant, self.model, self.guess)
    }
}

/// Every solve of the study in a fixed order (participant, model, guess), GEN's solves continued
/// from the other models' solutions last (participant, guess): a Slurm array task id is an index
/// into this list, and a task waits for the solves it continues from, so those come first.
pub fn plan(study: &Study) -> Vec<SolveSpec> {
    let mut v = Vec::new();
    for p in &study.participants {
        for m in &study.models {
            for (g, guess) in study.guesses.iter().enumerate() {
                // GEN is the model the others continue from, not one of them; only GEN continues
                // from the others' solutions (below).
                let skip = match guess {
                    GuessSpec::GenSolution => m == "GEN",
                    GuessSpec::VariantSolution(_) => true,
                    _ => false,
                };
                if !skip {
                    v.push(SolveSpec { participant: p.id.clone(), model: m.clone(), guess: g });
                }
            }
        }
    }
    for p in &study.participants {
        for (g, guess) in study.guesses.iter().enumerate() {
            if matches!(guess, GuessSpec::VariantSolution(_)) {
                v.push(SolveSpec { participant: p.id.clone(), model: "GEN".into(), guess: g });
            }
        }
    }
    v
}

/// The result store of a study.
#[derive(Debug, Clone)]
pub struct Store {
    pub root: PathBuf,
}

static STAGE_COUNTER: AtomicU64 = AtomicU64::new(0);

fn io(p: &Path, e: std::io::Error) -> String {
    format!("{}: {e}", p.display())
}

impl Store {
    pub fn open(root: &Path) -> Result<Store, String> {
        for d in ["personalized", "solves", "failed", "logs", "tmp"] {
            let p = root.join(d);
            std::fs::create_dir_all(&p).map_err(|e| io(&p, e))?;
        }
        Ok(Store { root: root.to_path_buf() })
    }

    pub fn solve_dir(&self, s: &SolveSpec) -> PathBuf {
        self.root.join("solves").join(s.id())
    }

    /// The muscle-geometry surrogates the solves share: the models of a participant that
    /// share a geometry (GEN, W, C, WC) fit them once (predgait-ocp's `surrogate_cache` module).
    pub fn surrogate_dir(&self) -> PathBuf {
        self.root.join("surrogates")
    }

    pub fn personalized_dir(&self, participant: &str) -> PathBuf {
        self.root.join("personalized").join(participant)
    }

    pub fn log_path(&self, name: &str) -> PathBuf {
        self.root.join("logs").join(format!("{name}.log"))
    }

    pub fn failed_path(&self, s: &SolveSpec) -> PathBuf {
        self.root.join("failed").join(format!("{}.json", s.id()))
    }

    /// A fresh staging folder (unique per process and call).
    pub fn stage(&self, name: &str) -> Result<PathBuf, String> {
        let n = STAGE_COUNTER.fetch_add(1, Ordering::SeqCst);
        let p = self.root.join("tmp").join(format!("{name}.{}.{n}", std::process::id()));
        if p.exists() {
            std::fs::remove_dir_all(&p).map_err(|e| io(&p, e))?;
        }
        std::fs::create_dir_all(&p).map_err(|e| io(&p, e))?;
        Ok(p)
    }

    /// Move a finished staging folder into place atomically. If another worker finished the same
    /// item first, its result is kept and ours discarded (both are complete).
    pub fn commit(&self, staged: &Path, target: &Path) -> Result<(), String> {
        match std::fs::rename(staged, target) {
            Ok(()) => Ok(()),
            Err(_) if target.join(RECORD).is_file() || target.join(PERSONALIZED_MARK).is_file() => {
                std::fs::remove_dir_all(staged).map_err(|e| io(staged, e))
            }
            Err(e) => Err(format!("cannot move {} to {}: {e}", staged.display(), target.display())),
        }
    }

    /// The record of a finished solve, `None` when not finished.
    pub fn record(&self, s: &SolveSpec) -> Result<Option<SolveRecord>, String> {
        let p = self.solve_dir(s).join(RECORD);
        if !p.is_file() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&p).map_err(|e| io(&p, e))?;
        predgait_formats::FormatError::from_json(&text, &p.display().to_string()).map(Some).map_err(|e| e.to_string())
    }

    /// The failure note of a solve whose command failed on its last attempt.
    pub fn failure(&self, s: &SolveSpec) -> Option<String> {
        let text = std::fs::read_to_string(self.failed_path(s)).ok()?;
        serde_json::from_str::<FailureNote>(&text).ok().map(|n| n.error)
    }
}

/// `failed/<solve>.json`: a solver command that failed, retried on the next run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailureNote {
    pub solve: String,
    pub error: String,
}

/// The record written last into a solve folder: its presence marks the solve finished.
pub const RECORD: &str = "solve.json";
/// The file marking a participant's personalization finished.
pub const PERSONALIZED_MARK: &str = "personalization.done";

/// The `predgait simulate` arguments of a solve (without `--out`).
pub fn simulate_args(study: &Study, store: &Store, s: &SolveSpec) -> Result<Vec<String>, String> {
    let p = study.participants.iter().find(|p| p.id == s.participant).ok_or_else(|| format!("unknown participant {}", s.participant))?;
    let pdir = store.personalized_dir(&p.id);
    let model = pdir.join(format!("{}.osim", s.model));
    let guess = match (gen_start(study, store, s)?, &study.guesses[s.guess]) {
        (Some(dir), _) => dir.display().to_string(),
        (None, GuessSpec::Measured) => crate::study_config::absolute(p.measured_guess()).display().to_string(),
        (None, GuessSpec::File(f)) => f.display().to_string(),
        // (gen-solution and a variant's solution always have a folder, or gen_start failed.)
        (None, GuessSpec::QuasiRandom | GuessSpec::GenSolution | GuessSpec::VariantSolution(_)) => "quasi-random".to_string(),
    };
    let mut a = vec!["simulate".to_string(), "--model".into(), model.display().to_string()];
    if let Some(c) = &study.config {
        a.extend(["--config".into(), c.display().to_string()]);
    }
    a.extend(["--speed".into(), p.speed.to_string(), "--guess".into(), guess, "--mesh".into(), study.mesh.to_string()]);
    // The running predgait shares one surrogate folder among the study's solves; a solver of
    // the user's own gets the documented contract's arguments only.
    if study.solver.is_none() {
        a.extend(["--surrogate-cache".into(), store.surrogate_dir().display().to_string()]);
    }
    if let Some(m) = study.max_iter {
        a.extend(["--max-iter".into(), m.to_string()]);
    }
    if study.pass_personalization {
        a.extend([
            "--personalization".into(),
            pdir.join("personalization.json").display().to_string(),
            "--variant".into(),
            s.model.clone(),
        ]);
    }
    Ok(a)
}

/// The folder of the participant's solve (or its stage) that a solve starts from: GEN's best for
/// the gen-solution guess ([`gen_solution`]), GEN's half cycle for another model's quasi-random
/// guess ([`gen_half_cycle`]), the named model's best for GEN's guess from a variant's solution
/// ([`variant_solution`]); None for a guess of its own.
pub fn gen_start(study: &Study, store: &Store, s: &SolveSpec) -> Result<Option<PathBuf>, String> {
    match &study.guesses[s.guess] {
        GuessSpec::GenSolution => gen_solution(study, store, &s.participant).map(Some),
        GuessSpec::QuasiRandom => gen_half_cycle(store, s),
        GuessSpec::VariantSolution(m) => variant_solution(study, store, &s.participant, m).map(Some),
        GuessSpec::Measured | GuessSpec::File(_) => Ok(None),
    }
}

/// Whether a solve starts from one of its participant's GEN solves, and so waits for them: the
/// gen-solution guess, and the quasi-random guess of every other model ([`gen_half_cycle`]).
pub fn continues_from_gen(guesses: &[GuessSpec], s: &SolveSpec) -> bool {
    match guesses[s.guess] {
        GuessSpec::GenSolution => true,
        GuessSpec::QuasiRandom => s.model != "GEN",
        GuessSpec::Measured | GuessSpec::File(_) | GuessSpec::VariantSolution(_) => false,
    }
}

/// The model whose solves a solve starts from and so waits for, other than GEN: GEN's guess from
/// a variant's solution ([`variant_solution`]).
pub fn continues_from_variant<'a>(guesses: &'a [GuessSpec], s: &SolveSpec) -> Option<&'a str> {
    match &guesses[s.guess] {
        GuessSpec::VariantSolution(m) => Some(m),
        _ => None,
    }
}

/// For the quasi-random guess of a model other than GEN: the half-cycle first stage of the
/// participant's GEN solve from the same guess (its `mesh-N/` folder, holding solution.bin), where
/// that solve finished and solved one (the `2d` strategy). The half cycle imposes left–right
/// symmetry, which holds for GEN but not for a model weakened or contracted on one side: BCN_CP1's
/// W, C and WC from their own half cycles did not converge within 150 s (their 25-interval stage
/// from the mirrored half cycle diverged), from GEN's they converge to within 0.003 % of their
/// gen-solution optimum (docs/benchmarks.md). None: the model's own quasi-random guess.
pub fn gen_half_cycle(store: &Store, s: &SolveSpec) -> Result<Option<PathBuf>, String> {
    if s.model == "GEN" {
        return Ok(None);
    }
    let gen = SolveSpec { model: "GEN".into(), ..s.clone() };
    if store.record(&gen)?.is_none() {
        return Ok(None);
    }
    let dir = store.solve_dir(&gen);
    let summary = predgait_formats::Summary::read(&dir.join("summary.json")).map_err(|e| e.to_string())?;
    Ok(summary
        .mesh_continuation
        .iter()
        .find(|stage| stage.half_cycle)
        .map(|stage| dir.join(&stage.folder))
        .filter(|stage| stage.join("solution.bin").is_file()))
}

/// The participant's GEN solves the other models continue from: those from guesses of its own
/// (not those continued from the other models' solutions, which come after them).
pub fn gen_solves(study: &Study, participant: &str) -> Vec<SolveSpec> {
    (0..study.guesses.len())
        .filter(|&g| !study.guesses[g].continues())
        .map(|g| SolveSpec { participant: participant.to_string(), model: "GEN".into(), guess: g })
        .collect()
}

/// Every planned solve of the participant's model `model` (GEN continues from them all).
pub fn model_solves(study: &Study, participant: &str, model: &str) -> Vec<SolveSpec> {
    plan(study).into_iter().filter(|s| s.participant == participant && s.model == model).collect()
}

/// The folder of the lowest-cost converged solve of `specs` that has a solution.bin, if any.
fn best_solve(store: &Store, specs: &[SolveSpec]) -> Result<Option<PathBuf>, String> {
    let mut best: Option<(f64, PathBuf)> = None;
    for s in specs {
        if let Some(r) = store.record(s)? {
            if let Some(obj) = r.objective.filter(|_| r.converged) {
                let dir = store.solve_dir(s);
                if dir.join("solution.bin").is_file() && best.as_ref().is_none_or(|(b, _)| obj < *b) {
                    best = Some((obj, dir));
                }
            }
        }
    }
    Ok(best.map(|(_, d)| d))
}

/// The folder of the participant's lowest-cost converged GEN solve (its
/// solution.bin continued with `simulate --guess DIR`), or why there is none.
pub fn gen_solution(study: &Study, store: &Store, participant: &str) -> Result<PathBuf, String> {
    best_solve(store, &gen_solves(study, participant))?
        .ok_or_else(|| format!("{participant}: no converged GEN solve (with solution.bin) to continue from"))
}

/// The folder of the lowest-cost converged solve of the participant's model `model` (every guess,
/// gen-solution's too), which GEN continues from, or why there is none. `model` is a
/// representative (a distinct model, [`crate::variants`]).
pub fn variant_solution(study: &Study, store: &Store, participant: &str, model: &str) -> Result<PathBuf, String> {
    best_solve(store, &model_solves(study, participant, model))?
        .ok_or_else(|| format!("{participant}: no converged {model} solve (with solution.bin) to continue GEN from"))
}

/// `solve.json`, the record of a finished solve: what was run, with which settings and inputs, and
/// the simulator's outcome. Written last into a solve folder; its presence marks the solve finished.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolveRecord {
    pub participant: String,
    pub model: String,
    /// Index into the study's guesses.
    pub guess: usize,
    pub guess_label: String,
    /// The solver command and its arguments.
    pub command: String,
    pub args: Vec<String>,
    pub wall_seconds: f64,
    pub converged: bool,
    /// None where the objective was not finite.
    pub objective: Option<f64>,
    pub status: String,
    pub settings: RecordedSettings,
}

/// The settings a finished solve must match for a re-run to reuse it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordedSettings {
    pub guess: String,
    pub mesh: usize,
    pub config: Option<String>,
    pub max_iter: Option<i64>,
    pub speed: f64,
    pub pass_personalization: bool,
    /// The contents of every input file ([`crate::inputs`]).
    #[serde(default)]
    pub inputs: crate::inputs::Digests,
}

impl SolveRecord {
    pub fn new(
        s: &SolveSpec,
        guess_label: &str,
        command: &str,
        args: &[String],
        seconds: f64,
        summary: &predgait_formats::Summary,
        settings: RecordedSettings,
    ) -> SolveRecord {
        SolveRecord {
            participant: s.participant.clone(),
            model: s.model.clone(),
            guess: s.guess,
            guess_label: guess_label.to_string(),
            command: command.to_string(),
            args: args.to_vec(),
            wall_seconds: seconds,
            converged: summary.converged,
            objective: Some(summary.objective).filter(|x| x.is_finite()),
            status: summary.status.clone(),
            settings,
        }
    }
}
