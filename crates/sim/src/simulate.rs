//! The solve strategy around single solves: several guesses (the seed's
//! rule: the lowest-cost converged solution is kept) and mesh continuation
//! (coarser meshes first, each from the previous solution).

use crate::error::SimError;
use crate::executor::Executor;
use crate::job::Job;
use crate::mesh_solve::{load_guess, stopped_by_watch, QUASI_RANDOM};
use crate::output_folder::OutputFolder;
use crate::personalization::PersonalizationChoice;
use crate::progress::Progress;
use crate::solve_settings::SolveSettings;
use predgait_formats::summary::{GuessOutcome, StageOutcome};
use predgait_formats::Summary;
use predgait_model::force_elements::ForceElements;
use predgait_ocp::setup::{Guess, SimulationSettings};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// A predictive simulation: a model, its settings, one or several guesses,
/// an output folder.
#[derive(Debug, Clone)]
pub struct Simulation {
    pub model: PathBuf,
    /// The problem's settings, the personalization already applied.
    pub settings: SimulationSettings,
    pub solve: SolveSettings,
    /// "quasi-random", motion files, earlier solutions; at least one.
    pub guesses: Vec<String>,
    pub out: PathBuf,
    /// Several guesses: how many are solved at a time.
    pub jobs: usize,
    pub personalization: Option<PersonalizationChoice>,
    pub quiet: bool,
    /// Replace what `out` holds (otherwise a non-empty `out` is refused;
    /// [`crate::output_folder`]).
    pub force: bool,
    /// The folder of muscle-geometry surrogates shared by the solves
    /// (a study's, for its models that share a geometry); None:
    /// [`SURROGATE_FOLDER`] in `out`.
    pub surrogate_cache: Option<PathBuf>,
}

/// The folder in a run's `out` that holds its muscle-geometry surrogates
/// when no other is given: fitted by the run's first solve, read by the
/// solves after it (guesses solved side by side may each fit once;
/// [`predgait_ocp::surrogate_cache`]).
pub const SURROGATE_FOLDER: &str = ".surrogates";

/// The files of the selected guess's solve that become the run's results.
const RESULT_FILES: [&str; 10] = [
    "kinematics.mot",
    "grf.mot",
    "external_loads.xml",
    "joint_torques.sto",
    "speeds.sto",
    "muscles.sto",
    "actuators.sto",
    "settings.toml",
    "kinematics.svg",
    "solution.bin",
];

impl Simulation {
    /// The folder of guess `i` (0-based) of several.
    pub fn guess_dir(&self, i: usize) -> PathBuf {
        self.out.join(format!("guess-{}", i + 1))
    }

    /// Solve: one guess here (each of its solves by `exec`), several each by
    /// `exec` into `out/guess-K/` (`jobs` at a time), the selected solve's
    /// files copied into `out`. Returns the summary written to
    /// `out/summary.json`. The results appear in `out` when the run ended
    /// (converged or not); a run that fails leaves `out` as it was
    /// ([`crate::output_folder`]).
    pub fn run(&self, exec: &dyn Executor, progress: &dyn Progress) -> Result<Summary, SimError> {
        if self.guesses.is_empty() {
            return Err(SimError::Problem("no initial guess given".into()));
        }
        // Every guess file is read before any solve starts.
        let guesses: Vec<Guess> = self.guesses.iter().map(|g| load_guess(g)).collect::<Result<_, _>>()?;
        // The model is checked before any solve starts (each solve runs in its own process).
        let model = predgait_model::load_model(&self.model).map_err(SimError::Problem)?;
        let in_model = |e: String| SimError::Problem(format!("{}: {e}", self.model.display()));
        let forces = ForceElements::from_model(&model).map_err(|e| in_model(e.to_string()))?;
        predgait_ocp::setup::check_actuators(&model, &forces).map_err(in_model)?;
        if let Some(p) = &self.personalization {
            crate::personalization::check_model(&model, &self.model, p, &self.settings)?;
        }
        // A surrogate folder given is made (or found) before any solve: one
        // that cannot be is an error naming it, not a warning per solve.
        if let Some(dir) = &self.surrogate_cache {
            std::fs::create_dir_all(dir).map_err(|e| SimError::Problem(format!("surrogate cache {}: {e}", dir.display())))?;
        }
        let folder = OutputFolder::prepare(&self.out, self.force, &self.guesses)?;
        let surrogate_cache = Some(self.surrogate_cache.clone().unwrap_or_else(|| folder.staging().join(SURROGATE_FOLDER)));
        let staged = Simulation { out: folder.staging().to_path_buf(), surrogate_cache, ..self.clone() };
        let summary = staged.run_in(&guesses, exec, progress)?;
        folder.commit()?;
        Ok(summary)
    }

    /// [`Simulation::run`] writing straight into `out`, the guesses read.
    fn run_in(&self, guesses: &[Guess], exec: &dyn Executor, progress: &dyn Progress) -> Result<Summary, SimError> {
        fn job<'a>(sim: &'a Simulation, i: usize, out: &'a Path) -> Job<'a> {
            Job {
                model: &sim.model,
                settings: &sim.settings,
                solve: &sim.solve,
                guess: &sim.guesses[i],
                out,
                personalization: sim.personalization.as_ref(),
                quiet: sim.quiet,
                surrogate_cache: sim.surrogate_cache.as_deref(),
            }
        }
        if self.guesses.len() == 1 {
            return solve_read_guess(&job(self, 0, &self.out), &guesses[0], exec, progress);
        }
        let dirs: Vec<PathBuf> = (0..self.guesses.len()).map(|i| self.guess_dir(i)).collect();
        let next = AtomicUsize::new(0);
        let results: Vec<Mutex<Option<Result<Summary, SimError>>>> = (0..self.guesses.len()).map(|_| Mutex::new(None)).collect();
        std::thread::scope(|scope| {
            for _ in 0..self.jobs.max(1) {
                scope.spawn(|| loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    if i >= self.guesses.len() {
                        break;
                    }
                    let r = exec.solve(&job(self, i, &dirs[i]), &format!("[guess {}] ", i + 1), progress);
                    *results[i].lock().expect("no solve panicked") = Some(r);
                });
            }
        });
        let mut summaries = Vec::new();
        for (i, r) in results.into_iter().enumerate() {
            let wrap = |source: SimError| SimError::Guess { index: i + 1, guess: self.guesses[i].clone(), source: Box::new(source) };
            match r.into_inner().expect("no solve panicked") {
                Some(Ok(v)) => summaries.push(v),
                Some(Err(e)) => return Err(wrap(e)),
                None => return Err(wrap(SimError::Problem("not solved".into()))),
            }
        }
        let best = Summary::select(&summaries).expect("at least one guess");
        for f in RESULT_FILES {
            let (src, dst) = (dirs[best].join(f), self.out.join(f));
            if src.exists() {
                std::fs::copy(&src, &dst).map_err(|e| SimError::io(&dst, e))?;
            }
        }
        let mut summary = summaries[best].clone();
        summary.selected_guess = Some(self.guesses[best].clone());
        summary.guesses = summaries
            .iter()
            .zip(&self.guesses)
            .zip(&dirs)
            .map(|((v, g), d)| GuessOutcome {
                guess: g.clone(),
                folder: d.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
                converged: v.converged,
                status: v.status.clone(),
                objective: v.objective,
                iterations: v.iterations,
            })
            .collect();
        let file = self.out.join("summary.json");
        summary.write(&file).map_err(|e| SimError::io(&file, e))?;
        Ok(summary)
    }
}

/// Solve one guess: on the coarser meshes of its mesh continuation first
/// (each stage by `exec` into `out/mesh-N/`, each from the previous
/// solution, the first from the guess), then by `exec` on the problem's mesh
/// into `out` from the last of them; the summary lists the stages and their
/// total time.
pub fn solve_guess(job: &Job, exec: &dyn Executor, progress: &dyn Progress) -> Result<Summary, SimError> {
    solve_read_guess(job, &load_guess(job.guess)?, exec, progress)
}

/// The problem of a quasi-random guess's half-cycle first stage, on `n`
/// intervals: the problem's on a half cycle, with De Groote 2016's
/// activation-rate bounds whatever the problem's. The stage makes a guess
/// for the next one; it is no result. On PredSim's bounds it converged to
/// poor optima from the quasi-random guess (gait1018: a 0.58 s cycle,
/// objective 15,760; BCN_CP1: 3563 against 1439), and the full cycles
/// after it to 15,073 and, after 331 s, 1647.8. From this stage they reach
/// 1662.2 and 1645.8 on PredSim's bounds (docs/benchmarks.md).
///
/// `s` is a full-cycle problem: its `guess_final_time`, the full cycle's
/// duration, is halved for the half cycle's quasi-random guess (PredSim's
/// rule by speed, when it is unset, gives the half cycle's own).
fn half_cycle_problem(s: &SimulationSettings, n: usize) -> SimulationSettings {
    SimulationSettings {
        mesh_intervals: n,
        half_cycle: true,
        activation_model: predgait_model::activation::ActivationModel::DeGroote2016,
        guess_final_time: s.guess_final_time.map(|t| t / 2.0),
        ..s.clone()
    }
}

/// [`solve_guess`] with `job.guess` already read into `guess`.
fn solve_read_guess(job: &Job, guess: &Guess, exec: &dyn Executor, progress: &dyn Progress) -> Result<Summary, SimError> {
    let ip = job.solve;
    if ip.mesh_continuation.is_empty() {
        return exec.solve_on_mesh(job, guess, "", progress);
    }
    let fine = ip.fine_stage();
    // PredSim's solution is a trajectory on the problem's own mesh (its
    // rows are checked against it), every state and control: the problem's
    // mesh from it, without coarse stages.
    if crate::mesh_solve::predsim_export_of(job.guess).is_some() {
        if !job.quiet {
            progress.note("mesh continuation: none, PredSim's solution is on the problem's mesh");
        }
        let summary = exec.solve_on_mesh(&job.with(job.settings, &fine, job.guess, job.out), guess, "", progress)?;
        return write_run(job, summary);
    }
    let mut from = job.guess.to_string();
    let mut stages = Vec::new();
    // The quasi-random guess is the same on both sides: its first stage may
    // solve a half cycle, mirrored into a full one for the next stage (a
    // guess from data keeps its own left and right).
    let half_first = ip.quasi_random_half_cycle && job.guess == QUASI_RANDOM && !job.settings.half_cycle;
    for (stage, &n) in ip.mesh_continuation.iter().enumerate() {
        // A stage is coarser than the problem's mesh or it is left out (a
        // strategy's stages, a problem solved on a coarse mesh itself).
        if n >= job.settings.mesh_intervals {
            continue;
        }
        let half = half_first && stages.is_empty();
        let coarse_ip = if half { ip.half_cycle_stage() } else { ip.coarse_stage(stage) };
        let coarse =
            if half { half_cycle_problem(job.settings, n) } else { SimulationSettings { mesh_intervals: n, ..job.settings.clone() } };
        let dir = job.out.join(format!("mesh-{n}"));
        if !job.quiet {
            let cycle = if half { " (half gait cycle)" } else { "" };
            progress.note(&format!("mesh continuation: {n} intervals{cycle} into {}", dir.display()));
        }
        let stage_job = job.with(&coarse, &coarse_ip, &from, &dir);
        // The first stage from the guess read, the others from the stage before (read by the solve).
        let stage_guess = if stages.is_empty() { guess } else { &Guess::QuasiRandom };
        let v = exec.solve_on_mesh(&stage_job, stage_guess, &format!("[mesh {n}] "), progress)?;
        if !job.quiet {
            progress.note(&format!(
                "mesh continuation: {n} intervals: {} after {} iterations, {:.1} s",
                v.status, v.iterations, v.solve_seconds
            ));
        }
        stages.push(StageOutcome {
            mesh_intervals: n,
            half_cycle: half,
            folder: format!("mesh-{n}"),
            status: v.status.clone(),
            iterations: v.iterations,
            solve_seconds: v.solve_seconds,
        });
        // A stage stopped for diverging, for its time or as stalled is no
        // start for the next: the guess ends there, not converged, saying where.
        if stopped_by_watch(&v.status) {
            let mut summary = v;
            summary.converged = false;
            summary.status =
                format!("{} (on the {n}-interval stage; the {}-interval problem not solved)", summary.status, job.settings.mesh_intervals);
            summary.total_solve_seconds = Some(stages.iter().map(|s| s.solve_seconds).sum::<f64>());
            summary.guess = job.guess.to_string();
            summary.mesh_continuation = stages;
            let file = job.out.join("summary.json");
            summary.write(&file).map_err(|e| SimError::io(&file, e))?;
            return Ok(summary);
        }
        from = dir.display().to_string();
    }
    if !job.quiet {
        progress.note(&format!("mesh continuation: {} intervals from {from}", job.settings.mesh_intervals));
    }
    let mut summary = exec.solve_on_mesh(&job.with(job.settings, &fine, &from, job.out), &Guess::QuasiRandom, "", progress)?;
    summary.total_solve_seconds = Some(stages.iter().map(|s| s.solve_seconds).sum::<f64>() + summary.solve_seconds);
    summary.mesh_continuation = stages;
    write_run(job, summary)
}

/// Write the guess's summary.json and the settings that repeat the whole
/// run (the strategy's stages included) into `job.out`.
fn write_run(job: &Job, mut summary: Summary) -> Result<Summary, SimError> {
    summary.guess = job.guess.to_string();
    let settings = job.out.join("settings.toml");
    std::fs::write(&settings, crate::config::settings_toml(job.settings, job.solve, job.model, job.guess, job.personalization))
        .map_err(|e| SimError::io(&settings, e))?;
    let file = job.out.join("summary.json");
    summary.write(&file).map_err(|e| SimError::io(&file, e))?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::solve_guess;
    use crate::error::SimError;
    use crate::executor::Executor;
    use crate::job::Job;
    use crate::progress::{Progress, Silent};
    use crate::solve_settings::SolveSettings;
    use predgait_formats::Summary;
    use predgait_model::activation::ActivationModel;
    use predgait_ocp::setup::{Guess, SimulationSettings};
    use std::sync::Mutex;

    /// Answers every coarse stage with `status`, recording the meshes asked
    /// for, and the stages' cycles and Hessians.
    struct Stages {
        status: &'static str,
        asked: Mutex<Vec<usize>>,
        cycles: Mutex<Vec<(bool, bool)>>,
        activation: Mutex<Vec<ActivationModel>>,
        guess_final_time: Mutex<Vec<Option<f64>>>,
    }

    impl Stages {
        fn new(status: &'static str) -> Stages {
            Stages {
                status,
                asked: Mutex::new(Vec::new()),
                cycles: Mutex::new(Vec::new()),
                activation: Mutex::new(Vec::new()),
                guess_final_time: Mutex::new(Vec::new()),
            }
        }
    }

    impl Executor for Stages {
        fn solve(&self, job: &Job, _label: &str, _progress: &dyn Progress) -> Result<Summary, SimError> {
            self.asked.lock().unwrap().push(job.settings.mesh_intervals);
            self.cycles.lock().unwrap().push((job.settings.half_cycle, job.solve.exact_hessian));
            self.activation.lock().unwrap().push(job.settings.activation_model);
            self.guess_final_time.lock().unwrap().push(job.settings.guess_final_time);
            let text = format!(
                r#"{{"converged": false, "status": "{}", "iterations": 7, "objective": 123.0, "speed": 1.2,
                "gait_cycle_duration": 1.0, "stride_length": 1.2, "stance_percent": {{"r": 60.0, "l": 60.0}},
                "cost_of_transport": 3.0, "solve_seconds": 2.5, "n_variables": 10, "n_constraints": 10}}"#,
                self.status
            );
            Ok(serde_json::from_str(&text).unwrap())
        }

        fn solve_on_mesh(&self, job: &Job, _guess: &Guess, label: &str, progress: &dyn Progress) -> Result<Summary, SimError> {
            self.solve(job, label, progress)
        }
    }

    /// A job of `settings` and `solve` from `guess` into `out`.
    fn job<'a>(settings: &'a SimulationSettings, solve: &'a SolveSettings, guess: &'a str, out: &'a std::path::Path) -> Job<'a> {
        Job { model: "no-model.osim".as_ref(), settings, solve, guess, out, personalization: None, quiet: true, surrogate_cache: None }
    }

    #[test]
    fn a_diverged_or_stalled_coarse_stage_ends_the_guess_and_stages_not_coarser_are_left_out() {
        let dir = std::env::temp_dir().join(format!("predgait-stages-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let settings = SimulationSettings { mesh_intervals: 25, ..Default::default() };
        // 30 and 25 are not coarser than the problem's 25 intervals; 10 is stopped, so 20 is never asked.
        let solve = SolveSettings { mesh_continuation: vec![30, 10, 25, 20], ..Default::default() };
        for status in [
            "Diverged: dual infeasibility above 1e10 for 100 iterations in a row",
            "Stalled: iteration 12 still running after 900 s (the longest before: 2.0 s, iteration 3); killed",
        ] {
            let exec = Stages::new(status);
            let job = job(&settings, &solve, "quasi-random", &dir);
            let s = solve_guess(&job, &exec, &Silent).unwrap();
            assert_eq!(*exec.asked.lock().unwrap(), vec![10]);
            assert!(!s.converged);
            let reason = status.split(':').next().unwrap();
            assert!(
                s.status.starts_with(reason) && s.status.ends_with("(on the 10-interval stage; the 25-interval problem not solved)"),
                "{}",
                s.status
            );
            assert_eq!(s.mesh_continuation.len(), 1);
            assert_eq!(Summary::read(&dir.join("summary.json")).unwrap().status, s.status);
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn predsims_solution_is_solved_on_the_problems_mesh_only() {
        let dir = std::env::temp_dir().join(format!("predgait-predsim-guess-{}", std::process::id()));
        let export = dir.join("job30_solution");
        std::fs::create_dir_all(&export).unwrap();
        std::fs::write(export.join("kinematics_rad.csv"), "time\n0\n").unwrap();
        let settings = SimulationSettings { mesh_intervals: 100, ..Default::default() };
        let mut solve = SolveSettings::default();
        crate::strategy::Strategy::two_d().apply(&mut solve);
        let exec = Stages::new("Optimal Solution Found");
        let guess = export.display().to_string();
        let out = dir.join("out");
        std::fs::create_dir_all(&out).unwrap();
        let s = solve_guess(&job(&settings, &solve, &guess, &out), &exec, &Silent).unwrap();
        // The fine stage alone, with its own (exact) Hessian.
        assert_eq!(*exec.asked.lock().unwrap(), vec![100]);
        assert_eq!(*exec.cycles.lock().unwrap(), vec![(false, true)]);
        assert!(s.mesh_continuation.is_empty());
        assert_eq!(s.guess, guess);
        assert!(out.join("settings.toml").is_file());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_quasi_random_guess_starts_on_a_half_cycle_a_motion_keeps_its_sides() {
        let dir = std::env::temp_dir().join(format!("predgait-half-first-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let motion = dir.join("walk.mot");
        std::fs::write(&motion, "walk\nversion=1\nnRows=2\nnColumns=2\ninDegrees=yes\nendheader\ntime\tpelvis_tx\n0\t0\n1\t1.2\n").unwrap();
        let settings = SimulationSettings { mesh_intervals: 100, ..Default::default() };
        let mut solve = SolveSettings::default();
        crate::strategy::Strategy::two_d().apply(&mut solve);
        let motion = motion.display().to_string();
        for (guess, first) in [("quasi-random", (true, false)), (motion.as_str(), (false, false))] {
            let exec = Stages::new("Optimal Solution Found");
            let job = job(&settings, &solve, guess, &dir);
            let s = solve_guess(&job, &exec, &Silent).unwrap();
            // (half cycle, exact Hessian): the first stage, the 25 intervals, the 100.
            assert_eq!(*exec.cycles.lock().unwrap(), vec![first, (false, true), (false, true)], "{guess}");
            assert_eq!(s.mesh_continuation.iter().map(|st| st.half_cycle).collect::<Vec<_>>(), vec![first.0, false], "{guess}");
            // The half cycle on De Groote 2016's activation bounds, the
            // problem's (PredSim's) after it.
            let (p, h) = (ActivationModel::DeGroote2009, ActivationModel::DeGroote2016);
            assert_eq!(*exec.activation.lock().unwrap(), vec![if first.0 { h } else { p }, p, p], "{guess}");
        }
        // A half-cycle problem has nothing to mirror into.
        let half = SimulationSettings { half_cycle: true, ..settings.clone() };
        let exec = Stages::new("Optimal Solution Found");
        let job = job(&half, &solve, "quasi-random", &dir);
        solve_guess(&job, &exec, &Silent).unwrap();
        assert_eq!(*exec.cycles.lock().unwrap(), vec![(true, false), (true, true), (true, true)]);
        assert_eq!(*exec.activation.lock().unwrap(), vec![ActivationModel::DeGroote2009; 3]);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn the_half_cycle_guess_lasts_half_the_full_cycles_given_duration() {
        let dir = std::env::temp_dir().join(format!("predgait-half-duration-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut solve = SolveSettings::default();
        crate::strategy::Strategy::two_d().apply(&mut solve);
        for (given, half) in [(Some(1.1), Some(0.55)), (None, None)] {
            let settings = SimulationSettings { mesh_intervals: 100, guess_final_time: given, ..Default::default() };
            let exec = Stages::new("Optimal Solution Found");
            solve_guess(&job(&settings, &solve, "quasi-random", &dir), &exec, &Silent).unwrap();
            assert_eq!(*exec.cycles.lock().unwrap(), vec![(true, false), (false, true), (false, true)]);
            // The later stages start from the stage before; their settings keep the full cycle's.
            assert_eq!(*exec.guess_final_time.lock().unwrap(), vec![half, given, given], "{given:?}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
