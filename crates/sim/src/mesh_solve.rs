//! One IPOPT solve of the problem on one mesh, from one guess, with every
//! output file written: summary.json, kinematics.mot, kinematics.svg,
//! grf.mot, external_loads.xml, joint_torques.sto, speeds.sto, muscles.sto,
//! settings.toml and solution.bin (the primal–dual point to continue from).

use crate::config::settings_toml;
use crate::error::SimError;
use crate::job::Job;
use crate::progress::Progress;
use crate::stall::{Report, STALLED};
use crate::SolveSettings;
use predgait_formats::summary::{DualResidual, Sides};
use predgait_formats::Summary;
use predgait_ipopt::OptionValue;
use predgait_ocp::results::{cost_of_transport, cost_terms, stance_percent, trajectories, write_trajectories};
use predgait_ocp::setup::{build_with_guess_cached, Guess};
use predgait_ocp::surrogate_cache::SurrogateCache;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The solution file a guess names: a `.bin` file, or a folder (an earlier
/// run's output) holding `solution.bin`.
pub fn solution_file_of(guess: &str) -> Option<PathBuf> {
    let p = Path::new(guess);
    if p.is_dir() {
        return predsim_export_of(guess).is_none().then(|| p.join("solution.bin"));
    }
    (p.extension().and_then(|e| e.to_str()) == Some("bin")).then(|| p.to_path_buf())
}

/// The PredSim solution export a guess names: a folder without solution.bin
/// holding `kinematics_rad.csv` ([`predgait_formats::PredSimSolution`]).
pub fn predsim_export_of(guess: &str) -> Option<PathBuf> {
    let p = Path::new(guess);
    (p.is_dir() && !p.join("solution.bin").exists() && p.join("kinematics_rad.csv").is_file()).then(|| p.to_path_buf())
}

/// The `--guess` value of PredSim's quasi-random guess.
pub const QUASI_RANDOM: &str = "quasi-random";

/// The guess a `--guess` value names: "quasi-random", an earlier solution
/// (its variables and multipliers are read when the problem is built), or a
/// motion file (.mot/.sto).
pub fn load_guess(guess: &str) -> Result<Guess, SimError> {
    if guess == QUASI_RANDOM || predsim_export_of(guess).is_some() {
        // A PredSim export replaces the guess once the problem is built.
        Ok(Guess::QuasiRandom)
    } else if let Some(file) = solution_file_of(guess) {
        // Its contents are read against the problem when it is built.
        if !file.is_file() {
            return Err(SimError::Problem(format!("--guess {guess}: {} not found", file.display())));
        }
        Ok(Guess::QuasiRandom)
    } else {
        let motion = predgait_osim::read_storage(Path::new(guess)).map_err(|e| SimError::Problem(e.to_string()))?;
        Ok(Guess::Motion(motion, guess.to_string()))
    }
}

/// Solve `job` on its settings' mesh (its coarse stages ignored) and write
/// every output into `job.out`.
pub fn solve_on_mesh(job: &Job, guess: &Guess, progress: &dyn Progress) -> Result<Summary, SimError> {
    let (s, ip, out, quiet) = (job.settings, job.solve, job.out, job.quiet);
    let note = |line: &str| {
        if !quiet {
            progress.note(line)
        }
    };
    if let Some(line) = predgait_ipopt::reproducible::unpinned_kernels_note() {
        note(&line);
    }
    let model = predgait_model::load_model(job.model).map_err(SimError::Problem)?;
    let mass = model.mass();
    let settings_file = out.join("settings.toml");
    std::fs::write(&settings_file, settings_toml(s, ip, job.model, job.guess, job.personalization))
        .map_err(|e| SimError::io(&settings_file, e))?;
    let t0 = Instant::now();
    let cache = job.surrogate_cache.map(SurrogateCache::new);
    let (mut nlp, origin) = build_with_guess_cached(model, s, guess, cache.as_ref()).map_err(SimError::Problem)?;
    if let Some(line) = origin.note() {
        note(&line);
    }
    // A previous solution: its variables and multipliers (IPOPT warm start).
    let warm = match solution_file_of(job.guess) {
        Some(file) => {
            let sol = predgait_ocp::solution_file::read(&file, &nlp).map_err(SimError::Problem)?;
            if sol.mirrored {
                note(&format!("{}: half-cycle solution mirrored into a full cycle on {} intervals", file.display(), s.mesh_intervals));
            } else if let Some(n_old) = sol.interpolated_from {
                note(&format!("{}: solution on {n_old} intervals, interpolated onto {}", file.display(), s.mesh_intervals));
            }
            nlp.guess = sol.x.clone();
            Some(sol)
        }
        None => None,
    };
    // PredSim's solution: every state and control, rebuilt at the
    // collocation points (predgait_ocp::evaluate::collocation_vector).
    if let Some(dir) = predsim_export_of(job.guess) {
        let sol = predgait_formats::PredSimSolution::read(&dir)?;
        if sol.summary.mesh_times_of_one_cycle != s.mesh_intervals {
            return Err(SimError::Problem(format!(
                "--guess {}: PredSim's solution has {} mesh points; the problem has {} mesh intervals (--mesh)",
                dir.display(),
                sol.summary.mesh_times_of_one_cycle,
                s.mesh_intervals
            )));
        }
        let tr = crate::evaluate::predsim_trajectory(&sol, &nlp.dynamics.model, nlp.layout.na)?;
        nlp.guess = predgait_ocp::evaluate::collocation_vector(&nlp, &tr)
            .map_err(|e| SimError::Problem(format!("--guess {}: {e}", dir.display())))?;
        note(&format!("guess: PredSim's solution in {}, every state and control", dir.display()));
    }
    if ip.exact_hessian {
        nlp.enable_exact_hessian().map_err(|e| SimError::Problem(format!("ipopt.hessian = \"exact\": {e}")))?;
    }
    note(&format!(
        "{} variables, {} constraints ({} mesh intervals, Radau 3); setup {:.1} s",
        nlp.n_variables(),
        nlp.n_constraints(),
        s.mesh_intervals,
        t0.elapsed().as_secs_f64()
    ));
    note(" iter      objective     inf_pr     inf_du   time");
    let mut opts = predgait_ipopt::SolverOptions {
        tol: ip.tol,
        max_iter: ip.max_iter,
        mu_strategy: ip.mu_strategy.clone(),
        carry_inertia_correction: ip.carry_inertia_correction,
        ..Default::default()
    };
    if let Some(t) = ip.constr_viol_tol {
        opts.extra.push(("constr_viol_tol".into(), OptionValue::Num(t)));
    }
    let own = |k: &str| ip.options.iter().any(|(o, _)| o == k);
    // The factor handed to IPOPT on top of its own gradient-based scaling.
    let mut objective_scaling = 1.0;
    if ip.predsim_objective_scaling && !own("obj_scaling_factor") {
        // Continuing a solution: the factor its solve had, rescaled on
        // another mesh (the gradient's entries scale with the interval length).
        objective_scaling = match &warm {
            Some(sol) if !sol.mirrored => sol.objective_scaling * sol.interpolated_from.map_or(1.0, |n| n as f64 / s.mesh_intervals as f64),
            // A new problem's start (a guess, a mirrored half cycle): its own.
            _ => {
                let start = nlp.guess.clone();
                predgait_ocp::solve::predsim_objective_scaling(&mut nlp, &start)
            }
        };
        note(&format!("objective scaling (PredSim's form): {objective_scaling:.4e}"));
        opts.extra.push(("obj_scaling_factor".into(), OptionValue::Num(objective_scaling)));
    }
    if let Some(w) = &warm {
        let interpolated = w.interpolated_from.is_some();
        opts.extra.extend(predgait_ocp::solve::warm_start_options(interpolated).into_iter().filter(|(k, _)| !own(k)));
    }
    opts.extra.extend(ip.options.iter().cloned());
    if ip.log {
        opts.output_file = Some(predgait_ipopt::OutputFile { path: out.join("ipopt.log"), print_level: 5 });
    }
    let start = nlp.guess.clone();
    let mut watch = SolveWatch::new(ip);
    let (r, multipliers) = predgait_ocp::solve::solve_from(&mut nlp, start, warm.as_ref().map(|w| &w.multipliers), &opts, |it| {
        if it.iter % 10 == 0 {
            // IPOPT reports the iteration that enters restoration twice; `r` marks it as IPOPT does.
            let r = if it.restoration { "r" } else { " " };
            note(&format!("{:5}{r}{:14.6e} {:10.2e} {:10.2e} {:6.1}s", it.iter, it.objective, it.inf_pr, it.inf_du, it.elapsed));
        }
        progress.solve_report(Report::Iteration(it.iter));
        watch.go_on(it.inf_du, it.elapsed)
    })
    .map_err(SimError::Solver)?;
    progress.solve_report(Report::End);
    if let Some(why) = &watch.stopped {
        note(&format!("stopped: {why}"));
    }
    use predgait_ipopt::SolveStatus::{InvalidOption, InvalidProblemDefinition, NotEnoughDegreesOfFreedom};
    if matches!(r.status, InvalidOption | InvalidProblemDefinition | NotEnoughDegreesOfFreedom) {
        // IPOPT refused the problem or an option before iterating: an error, not a result.
        return Err(SimError::Solver(format!("IPOPT refused the problem: {} (an option in [ipopt.options]?)", r.status)));
    }
    // Interrupted: keep the best iterate seen.
    let x = if r.status.is_success() { r.x.clone() } else { r.best_x.clone().or(r.last_iterate.clone()).unwrap_or(r.x.clone()) };
    // IPOPT's final primal–dual point (also when stopped), to continue from.
    let solution =
        predgait_ocp::solution_file::Solution { x: r.x.clone(), multipliers, objective_scaling, interpolated_from: None, mirrored: false };
    predgait_ocp::solution_file::write(&out.join("solution.bin"), &nlp, &solution).map_err(SimError::Problem)?;
    let tr = trajectories(&nlp, &x);
    write_trajectories(&nlp, &tr, out).map_err(|e| SimError::io(out, e))?;
    predgait_ocp::opensim_files::write_opensim_files(&nlp, &x, &tr, out, s.output_cycles).map_err(|e| SimError::io(out, e))?;
    let model = &nlp.dynamics.model;
    let curves: Vec<(String, Vec<f64>)> = model
        .coordinates
        .iter()
        .enumerate()
        .filter(|(_, c)| c.motion_type == predgait_osim::MotionType::Rotational && !c.locked)
        .map(|(i, c)| (c.name.clone(), tr.q.iter().map(|q| q[i].to_degrees()).collect()))
        .collect();
    let title = format!("{}: predicted joint angles at {} m/s", job.model.display(), s.speed);
    let svg = out.join("kinematics.svg");
    std::fs::write(&svg, crate::plot::joint_angles_svg(&title, &curves)).map_err(|e| SimError::io(&svg, e))?;
    // One full gait cycle (a half-cycle solution is mirrored in `tr`).
    let tf = tr.time[tr.time.len() - 1];
    let distance = s.speed * tf;
    let stance = stance_percent(&tr, 20.0);
    let basal = predgait_model::metabolics::basal_rate(&nlp.dynamics.muscles.metabolics, mass);
    // Not converged: say where the Lagrangian is not stationary.
    let residuals = if r.status.is_success() { Vec::new() } else { predgait_ocp::solve::largest_dual_residuals(&mut nlp, &r, 8) };
    if !residuals.is_empty() {
        note("largest dual-infeasibility entries at the final point:");
        for (v, g) in &residuals {
            note(&format!("  {g:12.4e}  {v}"));
        }
    }
    let objective = nlp.objective(&x);
    let summary = Summary {
        // A NaN objective is no optimum, whatever IPOPT's status.
        converged: r.status.is_success() && objective.is_finite() && watch.stopped.is_none(),
        status: watch.stopped.clone().unwrap_or_else(|| r.status.to_string()),
        iterations: i64::from(r.iterations),
        objective,
        cost_terms: cost_terms(&nlp, &x),
        speed: s.speed,
        gait_cycle_duration: tf,
        stride_length: distance,
        stance_percent: Sides { r: stance[0], l: stance[1] },
        cost_of_transport: cost_of_transport(&tr, mass, distance, basal),
        cost_of_transport_muscles: cost_of_transport(&tr, mass, distance, 0.0),
        solve_seconds: r.seconds,
        evaluation_seconds: r.eval_seconds,
        n_variables: nlp.n_variables(),
        n_constraints: nlp.n_constraints(),
        guess: job.guess.to_string(),
        objective_scaling,
        s1: s.weights.s1,
        s4: s.weights.s4,
        largest_dual_residuals: residuals.into_iter().map(|(variable, residual)| DualResidual { variable, residual }).collect(),
        mesh_continuation: Vec::new(),
        total_solve_seconds: None,
        selected_guess: None,
        guesses: Vec::new(),
        blas_kernels: predgait_ipopt::reproducible::blas_core_name(),
    };
    let file = out.join("summary.json");
    summary.write(&file).map_err(|e| SimError::io(&file, e))?;
    Ok(summary)
}

/// The status of a solve [`SolveWatch`] stopped for diverging begins so.
pub const DIVERGED: &str = "Diverged:";
/// The status of a solve [`SolveWatch`] stopped at its time limit begins so.
pub const TIME_LIMIT: &str = "Time limit:";

/// Whether a solve's status says [`SolveWatch`] stopped it (diverged, or
/// past its time limit) or its supervisor killed it as stalled
/// ([`crate::stall`]): its last point is no start for another solve.
pub fn stopped_by_watch(status: &str) -> bool {
    status.starts_with(DIVERGED) || status.starts_with(TIME_LIMIT) || status.starts_with(STALLED)
}

/// Stops a solve that diverges (dual infeasibility above a threshold for
/// many iterations in a row) or runs past its time limit, and says why.
struct SolveWatch {
    threshold: f64,
    iterations: i32,
    time_limit: Option<f64>,
    above: i32,
    stopped: Option<String>,
}

impl SolveWatch {
    fn new(ip: &SolveSettings) -> Self {
        SolveWatch { threshold: ip.divergence.0, iterations: ip.divergence.1, time_limit: ip.time_limit, above: 0, stopped: None }
    }

    /// Whether IPOPT goes on after an iteration with dual infeasibility
    /// `inf_du` at `elapsed` seconds.
    fn go_on(&mut self, inf_du: f64, elapsed: f64) -> bool {
        self.above = if inf_du > self.threshold || !inf_du.is_finite() { self.above + 1 } else { 0 };
        if self.above >= self.iterations {
            self.stopped = Some(format!(
                "{DIVERGED} dual infeasibility above {:.0e} for {} iterations in a row (ipopt.divergence_dual_infeasibility, ipopt.divergence_iterations)",
                self.threshold, self.iterations
            ));
        } else if let Some(t) = self.time_limit.filter(|&t| elapsed > t) {
            self.stopped = Some(format!("{TIME_LIMIT} stopped after {elapsed:.0} s (ipopt.time_limit = {t} s)"));
        }
        self.stopped.is_none()
    }
}

#[cfg(test)]
mod tests {
    use super::{predsim_export_of, solution_file_of, stopped_by_watch, SolveWatch, DIVERGED, TIME_LIMIT};

    #[test]
    fn a_folder_guess_is_an_earlier_solution_or_a_predsim_export() {
        let dir = std::env::temp_dir().join(format!("predgait-guess-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let g = dir.to_str().unwrap();
        // An empty folder: a predgait output folder whose solution.bin is missing.
        assert_eq!(solution_file_of(g), Some(dir.join("solution.bin")));
        assert_eq!(predsim_export_of(g), None);
        std::fs::write(dir.join("kinematics_rad.csv"), "time\n0\n").unwrap();
        assert_eq!(predsim_export_of(g), Some(dir.clone()));
        assert_eq!(solution_file_of(g), None);
        // predgait's own solution wins.
        std::fs::write(dir.join("solution.bin"), "").unwrap();
        assert_eq!(predsim_export_of(g), None);
        assert_eq!(solution_file_of(g), Some(dir.join("solution.bin")));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn stops_a_diverging_or_overlong_solve() {
        let ip = crate::SolveSettings { divergence: (1e10, 3), time_limit: Some(100.0), ..Default::default() };
        let mut w = SolveWatch::new(&ip);
        // Two iterations above, one below: the count starts again.
        assert!(w.go_on(1e11, 1.0) && w.go_on(1e12, 2.0) && w.go_on(1.0, 3.0));
        assert!(w.go_on(1e11, 4.0) && w.go_on(f64::NAN, 5.0));
        assert!(!w.go_on(1e13, 6.0));
        assert!(stopped_by_watch(w.stopped.as_ref().unwrap()) && w.stopped.as_ref().unwrap().starts_with(DIVERGED), "{:?}", w.stopped);
        let mut w = SolveWatch::new(&ip);
        assert!(w.go_on(1.0, 99.0));
        assert!(!w.go_on(1.0, 101.0));
        assert!(stopped_by_watch(w.stopped.as_ref().unwrap()) && w.stopped.as_ref().unwrap().starts_with(TIME_LIMIT), "{:?}", w.stopped);
        assert!(stopped_by_watch("Stalled: iteration 40 still running after 900 s"));
        assert!(!stopped_by_watch("Maximum_Iterations_Exceeded"));
    }
}
