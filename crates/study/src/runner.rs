//! Running a study's solves: personalization once per participant, then every planned solve that
//! is not finished — each distinct model once ([`crate::variants`]: a variant that is the same model
//! as another is not solved, its representative's solves stand for it) — by local parallel workers
//! in the order of [`crate::schedule`], or one at a time as Slurm array tasks.

use crate::executor::Executor;
use crate::store::{
    continues_from_gen, continues_from_variant, gen_solution, gen_solves, gen_start, model_solves, plan, simulate_args, variant_solution,
    FailureNote, RecordedSettings, SolveRecord, SolveSpec, Store, PERSONALIZED_MARK, RECORD,
};
use crate::study_config::{GuessSpec, Study};
use crate::variants::{variants, Alias};
use predgait_formats::Summary;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// What happened to one solve.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Already finished in the store.
    Skipped,
    Solved {
        converged: bool,
        objective: Option<f64>,
        seconds: f64,
    },
    /// The solver command failed or broke its output contract (retried on the next run).
    Failed(String),
    /// Not solved: the variant is the same model as `same_as` ([`crate::variants`]), whose solve
    /// `solve` (a solve id; `None` for an alias of GEN from gen-solution) stands for it.
    SameModel {
        same_as: String,
        solve: Option<String>,
    },
}

/// Progress events for a display.
#[derive(Debug, Clone)]
pub enum Event<'a> {
    Started {
        spec: &'a SolveSpec,
        index: usize,
        total: usize,
    },
    Finished {
        spec: &'a SolveSpec,
        index: usize,
        total: usize,
        outcome: &'a Outcome,
    },
    /// Every [`TICK`] while a solve runs: the last line its solver wrote (e.g. IPOPT's iteration).
    Running {
        spec: &'a SolveSpec,
        last_line: String,
        seconds: f64,
    },
    /// Once per alias after personalization: its solves are another variant's.
    SameModel {
        participant: &'a str,
        alias: &'a Alias,
    },
}

/// Interval of [`Event::Running`] reports.
pub const TICK: std::time::Duration = std::time::Duration::from_secs(10);

/// The last non-empty line of a log file.
fn last_line(path: &std::path::Path) -> String {
    std::fs::read_to_string(path).unwrap_or_default().lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("").trim().to_string()
}

/// The settings a finished solve must match for a re-run to reuse it: the study's settings and the
/// contents of every input file ([`crate::inputs`]).
fn settings(study: &Study, store: &Store, s: &SolveSpec) -> Result<RecordedSettings, String> {
    let p = study.participants.iter().find(|p| p.id == s.participant).ok_or_else(|| format!("unknown participant {}", s.participant))?;
    let measured = crate::study_config::absolute(p.measured_guess());
    Ok(RecordedSettings {
        guess: study.guesses[s.guess].label(),
        mesh: study.mesh,
        config: study.config.as_ref().map(|c| c.display().to_string()),
        max_iter: study.max_iter,
        speed: p.speed,
        pass_personalization: study.pass_personalization,
        inputs: {
            let mut d = crate::inputs::solve_inputs(study, &p.file, &study.guesses[s.guess], &measured)?;
            if let Some(dir) = gen_start(study, store, s)? {
                let file = dir.join("solution.bin");
                d.insert(file.display().to_string(), crate::inputs::digest(&file)?);
            }
            d
        },
    })
}

/// Wait until every solve of `specs` is finished or failed (a solve continuing from the best of
/// them), at most as long as `limit`.
fn wait_for(store: &Store, specs: &[SolveSpec], limit: std::time::Duration) -> Result<(), String> {
    let t0 = Instant::now();
    loop {
        let mut done = true;
        for g in specs {
            done &= store.record(g)?.is_some() || store.failure(g).is_some();
        }
        if done || t0.elapsed() > limit {
            return Ok(());
        }
        std::thread::sleep(std::time::Duration::from_millis(500));
    }
}

/// Wait for `participant`'s GEN solves (a gen-solution solve continues from the best of them), at
/// most as long as they may take.
fn wait_for_gen(study: &Study, store: &Store, participant: &str) -> Result<(), String> {
    let gen = gen_solves(study, participant);
    wait_for(store, &gen, std::time::Duration::from_secs_f64(study.solve_time_limit * (gen.len() as f64 + 1.0)))
}

/// Wait for the solves of `participant`'s model `model` (GEN continues from the best of them),
/// at most as long as they and the GEN solves they may start from may take.
fn wait_for_model(study: &Study, store: &Store, participant: &str, model: &str) -> Result<(), String> {
    let specs = model_solves(study, participant, model);
    let n = specs.len() + gen_solves(study, participant).len();
    wait_for(store, &specs, std::time::Duration::from_secs_f64(study.solve_time_limit * (n as f64 + 1.0)))
}

/// The message refusing a result whose inputs or settings changed.
fn stale(what: &Path, recorded: &RecordedSettings, now: &RecordedSettings) -> String {
    let files = crate::inputs::changed(&recorded.inputs, &now.inputs);
    let why = if files.is_empty() {
        let json =
            |v: &RecordedSettings| serde_json::to_string(&RecordedSettings { inputs: Default::default(), ..v.clone() }).unwrap_or_default();
        format!("other settings ({}) than the study now asks ({})", json(recorded), json(now))
    } else {
        format!("inputs since changed: {}", files.join(", "))
    };
    format!("{}: finished with {why}; use a new study.out folder (or remove that result)", what.display())
}

/// The inputs a personalization was made from (`personalization.done` in its folder).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct PersonalizationInputs {
    inputs: crate::inputs::Digests,
}

/// Personalize a participant unless done: `personalize PARTICIPANT.toml --out DIR`, staged and
/// renamed into `personalized/<id>/` when every model file is there.
pub fn ensure_personalized(study: &Study, store: &Store, exec: &dyn Executor, participant: &str) -> Result<PathBuf, String> {
    let target = store.personalized_dir(participant);
    let p = study.participants.iter().find(|p| p.id == participant).ok_or_else(|| format!("unknown participant {participant}"))?;
    let inputs = PersonalizationInputs { inputs: crate::inputs::personalization_inputs(&p.file)? };
    let mark = target.join(PERSONALIZED_MARK);
    if mark.is_file() {
        let text = std::fs::read_to_string(&mark).map_err(|e| format!("{}: {e}", mark.display()))?;
        // A mark without digests (or unreadable) counts as other inputs.
        let recorded = serde_json::from_str::<PersonalizationInputs>(&text).unwrap_or(PersonalizationInputs { inputs: Default::default() });
        if recorded != inputs {
            let files = crate::inputs::changed(&recorded.inputs, &inputs.inputs);
            return Err(format!(
                "{}: personalized from inputs since changed: {}; use a new study.out folder (or remove that folder)",
                target.display(),
                files.join(", ")
            ));
        }
        return Ok(target);
    }
    let staged = store.stage(&format!("personalize-{participant}"))?;
    let args = vec![
        "personalize".to_string(),
        crate::study_config::absolute(&p.file).display().to_string(),
        "--out".into(),
        staged.display().to_string(),
    ];
    exec.run(&args, &store.log_path(&format!("personalize-{participant}")))?;
    for m in &study.models {
        let f = staged.join(format!("{m}.osim"));
        // `predgait personalize` names its files <id>_<V>.osim; the store keeps <V>.osim.
        let named = staged.join(format!("{participant}_{m}.osim"));
        if !f.is_file() && named.is_file() {
            std::fs::rename(&named, &f).map_err(|e| format!("{}: {e}", named.display()))?;
        }
        if !f.is_file() {
            return Err(format!(
                "personalization of {participant}: `personalize` did not write {m}.osim or {participant}_{m}.osim (in {})",
                staged.display()
            ));
        }
    }
    std::fs::write(staged.join(PERSONALIZED_MARK), serde_json::to_string(&inputs).expect("digests are JSON")).map_err(|e| e.to_string())?;
    store.commit(&staged, &target)?;
    Ok(target)
}

/// The solve's summary.json (predgait-formats' `Summary`, the `simulate` contract) and its
/// kinematics.mot, or what is missing.
fn read_summary(dir: &std::path::Path) -> Result<Summary, String> {
    let p = dir.join("summary.json");
    if !p.is_file() {
        return Err(format!("simulate did not write {}", p.display()));
    }
    let v = Summary::read(&p).map_err(|e| e.to_string())?;
    if v.converged && !v.objective.is_finite() {
        return Err(format!("{}: converged but 'objective' is not a finite number", p.display()));
    }
    if !dir.join("kinematics.mot").is_file() {
        return Err(format!("simulate did not write {}", dir.join("kinematics.mot").display()));
    }
    Ok(v)
}

/// Run one solve unless finished. Errors are problems of the study itself (bad store, changed
/// settings); a failing solver is an [`Outcome::Failed`].
pub fn run_solve(study: &Study, store: &Store, exec: &dyn Executor, s: &SolveSpec) -> Result<Outcome, String> {
    let fail = |msg: String| -> Result<Outcome, String> {
        let note = FailureNote { solve: s.id(), error: msg };
        std::fs::write(store.failed_path(s), serde_json::to_string_pretty(&note).expect("a note is JSON")).map_err(|e| e.to_string())?;
        Ok(Outcome::Failed(note.error))
    };
    let finished = store.record(s)?;
    // Which variants are the same model is known once the participant is personalized.
    if finished.is_none() {
        if let Err(e) = ensure_personalized(study, store, exec, &s.participant) {
            return fail(e);
        }
    }
    let same = match variants(study, store, &s.participant) {
        Ok(v) => match v.solve_for(study, s) {
            Some(r) if r == *s => None,
            r => {
                // GEN from an alias's solution stands for GEN from its representative's.
                let model = continues_from_variant(&study.guesses, s).unwrap_or(&s.model);
                Some((v.representative(model).to_string(), r.map(|r| r.id())))
            }
        },
        Err(e) => return fail(e),
    };
    if let Some((same_as, solve)) = same {
        return Ok(Outcome::SameModel { same_as, solve });
    }
    if continues_from_gen(&study.guesses, s) && finished.is_none() {
        wait_for_gen(study, store, &s.participant)?;
        if study.guesses[s.guess] == GuessSpec::GenSolution {
            if let Err(e) = gen_solution(study, store, &s.participant) {
                return fail(e);
            }
        }
    }
    if let Some(m) = continues_from_variant(&study.guesses, s).filter(|_| finished.is_none()) {
        wait_for_model(study, store, &s.participant, m)?;
        if let Err(e) = variant_solution(study, store, &s.participant, m) {
            return fail(e);
        }
    }
    let want = settings(study, store, s)?;
    if let Some(rec) = finished {
        if rec.settings != want {
            return Err(stale(&store.solve_dir(s), &rec.settings, &want));
        }
        return Ok(Outcome::Skipped);
    }
    let t0 = Instant::now();
    let staged = store.stage(&s.id())?;
    let mut args = simulate_args(study, store, s)?;
    args.extend(["--out".into(), staged.display().to_string()]);
    if let Err(e) = exec.run(&args, &store.log_path(&s.id())) {
        let _ = std::fs::remove_dir_all(&staged);
        return fail(e);
    }
    let summary = match read_summary(&staged) {
        Ok(v) => v,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&staged);
            return fail(e);
        }
    };
    let seconds = t0.elapsed().as_secs_f64();
    let rec = SolveRecord::new(s, &study.guesses[s.guess].label(), &exec.describe(), &args, seconds, &summary, want);
    std::fs::write(staged.join(RECORD), serde_json::to_string_pretty(&rec).expect("a record is JSON")).map_err(|e| e.to_string())?;
    store.commit(&staged, &store.solve_dir(s))?;
    let _ = std::fs::remove_file(store.failed_path(s));
    Ok(Outcome::Solved { converged: summary.converged, objective: Some(summary.objective).filter(|x| x.is_finite()), seconds })
}

/// Totals of a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunTotals {
    pub skipped: usize,
    pub solved: usize,
    pub failed: usize,
    /// Planned solves of variants that are the same model as another, not solved themselves.
    pub same_model: usize,
}

/// The plan's solves that are solved themselves, and how many it names for aliases: per participant
/// the representative's solves only ([`crate::variants`]; a participant whose variants cannot be
/// read keeps every solve, which then fails naming why).
fn distinct_solves(study: &Study, store: &Store, specs: &[SolveSpec]) -> (Vec<SolveSpec>, usize) {
    let mut keep = Vec::new();
    let mut same = 0;
    for p in &study.participants {
        let v = variants(study, store, &p.id).unwrap_or_default();
        for s in specs.iter().filter(|s| s.participant == p.id) {
            if v.solve_for(study, s).as_ref() == Some(s) {
                keep.push(s.clone());
            } else {
                same += 1;
            }
        }
    }
    (keep, same)
}

/// Run every unfinished solve with `workers` local threads (each solve is a subprocess), each
/// distinct model once ([`crate::variants`]), in the order of [`crate::schedule`].
pub fn run_local(study: &Study, exec: &dyn Executor, workers: usize, progress: &(dyn Fn(Event) + Sync)) -> Result<RunTotals, String> {
    let store = Store::open(&study.out)?;
    let planned = plan(study);
    let totals = Mutex::new(RunTotals::default());
    let first_error: Mutex<Option<String>> = Mutex::new(None);
    // Personalize up front, one participant at a time, so workers never race on it.
    for p in &study.participants {
        let outcome = match ensure_personalized(study, &store, exec, &p.id) {
            Ok(_) => match variants(study, &store, &p.id) {
                Ok(v) => {
                    for alias in v.in_order(study) {
                        progress(Event::SameModel { participant: &p.id, alias });
                    }
                    continue;
                }
                Err(e) => Outcome::Failed(e),
            },
            Err(e) => Outcome::Failed(e),
        };
        let spec = SolveSpec { participant: p.id.clone(), model: "(personalize)".into(), guess: 0 };
        progress(Event::Finished { spec: &spec, index: 0, total: planned.len(), outcome: &outcome });
    }
    let (specs, same_model) = distinct_solves(study, &store, &planned);
    totals.lock().unwrap().same_model = same_model;
    let total = specs.len();
    let queue = Mutex::new(crate::schedule::Queue::new(&study.guesses, specs));
    let started = AtomicUsize::new(0);
    let running: Mutex<Vec<(SolveSpec, Instant)>> = Mutex::new(Vec::new());
    let active = AtomicUsize::new(workers.max(1));
    std::thread::scope(|scope| {
        // the per-solve progress display: what each running solve printed last
        scope.spawn(|| {
            let mut last = Instant::now();
            while active.load(Ordering::SeqCst) > 0 {
                std::thread::sleep(std::time::Duration::from_millis(100));
                if last.elapsed() < TICK {
                    continue;
                }
                last = Instant::now();
                let now: Vec<(SolveSpec, Instant)> = running.lock().unwrap().clone();
                for (s, t0) in &now {
                    progress(Event::Running {
                        spec: s,
                        last_line: last_line(&store.log_path(&s.id())),
                        seconds: t0.elapsed().as_secs_f64(),
                    });
                }
            }
        });
        for _ in 0..workers.max(1) {
            scope.spawn(|| loop {
                // Checked under the queue's lock: an error is set before its solve leaves the queue,
                // so nothing waiting for that solve starts after it.
                let next = {
                    let mut q = queue.lock().unwrap();
                    if first_error.lock().unwrap().is_some() {
                        q.clear();
                    }
                    q.take_next()
                };
                let s = match next {
                    crate::schedule::Next::Start(s) => s,
                    crate::schedule::Next::Wait => {
                        std::thread::sleep(std::time::Duration::from_millis(200));
                        continue;
                    }
                    crate::schedule::Next::Done => {
                        active.fetch_sub(1, Ordering::SeqCst);
                        break;
                    }
                };
                let i = started.fetch_add(1, Ordering::SeqCst);
                if store.record(&s).ok().flatten().is_none() {
                    progress(Event::Started { spec: &s, index: i, total });
                    running.lock().unwrap().push((s.clone(), Instant::now()));
                }
                let result = run_solve(study, &store, exec, &s);
                running.lock().unwrap().retain(|(r, _)| *r != s);
                if let Err(e) = &result {
                    first_error.lock().unwrap().get_or_insert(e.clone());
                }
                queue.lock().unwrap().finished(&s);
                if let Ok(o) = result {
                    {
                        let mut t = totals.lock().unwrap();
                        match &o {
                            Outcome::Skipped => t.skipped += 1,
                            Outcome::Solved { .. } => t.solved += 1,
                            Outcome::Failed(_) => t.failed += 1,
                            Outcome::SameModel { .. } => t.same_model += 1,
                        }
                    }
                    progress(Event::Finished { spec: &s, index: i, total, outcome: &o });
                }
            });
        }
    });
    if let Some(e) = first_error.into_inner().unwrap() {
        return Err(e);
    }
    Ok(totals.into_inner().unwrap())
}

/// One Slurm array task: the solve at `index` of the plan.
pub fn run_task(study: &Study, exec: &dyn Executor, index: usize) -> Result<(SolveSpec, Outcome), String> {
    let specs = plan(study);
    let s = specs
        .get(index)
        .cloned()
        .ok_or_else(|| format!("task {index}: the study has {} solves (tasks 0…{})", specs.len(), specs.len().saturating_sub(1)))?;
    let store = Store::open(&study.out)?;
    let o = run_solve(study, &store, exec, &s)?;
    Ok((s, o))
}

/// Progress of a study read from its store.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveStatus {
    pub spec: SolveSpec,
    /// `finished`, `failed` or `pending` (an alias: those of the solve standing for it);
    /// `same-model` for an alias without one (GEN is not solved from gen-solution).
    pub state: &'static str,
    pub converged: Option<bool>,
    pub objective: Option<f64>,
    pub note: Option<String>,
    /// The variant (for GEN's solve from a variant's solution: that variant) is the same model as
    /// another, whose solve `solve` stands for it.
    pub same: Option<Alias>,
    pub solve: Option<SolveSpec>,
}

/// Every planned solve (every variant's), by plan index; an alias shows the state of the solve
/// that stands for it.
pub fn status(study: &Study) -> Result<Vec<SolveStatus>, String> {
    let store = Store { root: study.out.clone() };
    let variants = if study.out.is_dir() { crate::variants::all_variants(study, &store)? } else { Default::default() };
    let mut v = Vec::new();
    for s in plan(study) {
        let vars = variants.get(&s.participant).cloned().unwrap_or_default();
        // GEN's solve from an alias's solution stands as the alias's solves do.
        let same = vars.alias(&s.model).or_else(|| continues_from_variant(&study.guesses, &s).and_then(|m| vars.alias(m))).cloned();
        let solve = vars.solve_for(study, &s);
        let Some(r) = solve.clone() else {
            let note = same.as_ref().map(|a| format!("{}; GEN's other solves stand for it", a.describe()));
            v.push(SolveStatus { spec: s, state: "same-model", converged: None, objective: None, note, same, solve });
            continue;
        };
        let rec = if study.out.is_dir() { store.record(&r)? } else { None };
        let (state, converged, objective, note) = match rec {
            Some(rec) => ("finished", Some(rec.converged), rec.objective, Some(rec.status)),
            None => match store.failure(&r) {
                Some(e) => ("failed", None, None, Some(e)),
                None => ("pending", None, None, None),
            },
        };
        v.push(SolveStatus { spec: s, state, converged, objective, note, same, solve });
    }
    Ok(v)
}
