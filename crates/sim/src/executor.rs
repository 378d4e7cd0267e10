//! Who runs a solve: this process, or a child `predgait simulate` process.
//!
//! IPOPT 3.11's MUMPS interface allows one solve at a time per process
//! (predgait-ipopt serializes in-process solves), and a second IPOPT solve
//! in one process can take another path than the same solve in a fresh
//! process; so the CLI runs every IPOPT solve (each coarse stage of a mesh
//! continuation, and the problem's own mesh) in a child process of its own
//! ([`ChildProcess`], which also kills a solve stuck in one iteration:
//! [`crate::stall`]), and each of several guesses in a child that runs its
//! solves so, while a library user without the binary can run the same
//! strategy in-process ([`InProcess`]).

use crate::config::settings_toml;
use crate::error::SimError;
use crate::job::Job;
use crate::progress::Progress;
use crate::stall::{IterationTimes, Report};
use predgait_formats::summary::NOT_CONVERGED_EXIT;
use predgait_formats::Summary;
use predgait_ocp::setup::Guess;
use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

pub trait Executor: Sync {
    /// Solve `job` (one guess, every stage of its mesh continuation) into
    /// `job.out`; `label` prefixes the lines it reports.
    fn solve(&self, job: &Job, label: &str, progress: &dyn Progress) -> Result<Summary, SimError>;

    /// One IPOPT solve of `job` on its settings' mesh (its coarse stages
    /// ignored), every output file written into `job.out`; `guess` is
    /// `job.guess` read ([`crate::mesh_solve::load_guess`]).
    fn solve_on_mesh(&self, job: &Job, guess: &Guess, label: &str, progress: &dyn Progress) -> Result<Summary, SimError>;
}

/// Solves in this process, one at a time. Nothing watches a solve here for
/// stalling: one IPOPT iteration that never returns (MUMPS's factorization)
/// blocks the caller; only [`ChildProcess`] has the stall watchdog.
pub struct InProcess;

impl Executor for InProcess {
    fn solve(&self, job: &Job, _label: &str, progress: &dyn Progress) -> Result<Summary, SimError> {
        std::fs::create_dir_all(job.out).map_err(|e| SimError::io(job.out, e))?;
        crate::simulate::solve_guess(job, self, progress)
    }

    fn solve_on_mesh(&self, job: &Job, guess: &Guess, _label: &str, progress: &dyn Progress) -> Result<Summary, SimError> {
        std::fs::create_dir_all(job.out).map_err(|e| SimError::io(job.out, e))?;
        crate::mesh_solve::solve_on_mesh(job, guess, progress)
    }
}

/// Solves by a child `predgait simulate` (the executable `exe`), given the
/// job's settings as the settings.toml written into its folder first; its
/// output lines are forwarded with the label.
///
/// A single solve ([`Executor::solve_on_mesh`]) runs `predgait simulate
/// --supervised`, which solves in its own process and reports each IPOPT
/// iteration ([`crate::stall::Report`], consumed here); the child is killed
/// when its job's [`crate::solve_settings::StallRule`] says it stalled, and
/// the solve is then returned not converged, its summary.json written here
/// with a status beginning with [`crate::stall::STALLED`].
pub struct ChildProcess {
    pub exe: PathBuf,
}

/// The folder, inside a single solve's `job.out`, the child writes into (a
/// `predgait simulate --force` replaces what its `--out` holds, and
/// `job.out` may hold a mesh continuation's stages); its files are moved up
/// into `job.out` when the child ended, and the folder removed.
pub const CHILD_FOLDER: &str = ".predgait-solve";

/// How often a supervised child's iterations are looked at.
const POLL: Duration = Duration::from_millis(100);

impl ChildProcess {
    /// The running executable (the `predgait` binary itself).
    pub fn current() -> Result<ChildProcess, SimError> {
        let exe = std::env::current_exe().map_err(|e| SimError::Problem(format!("cannot find the predgait executable: {e}")))?;
        Ok(ChildProcess { exe })
    }

    /// Run `predgait simulate` for `job` into `out` (`--supervised`: one
    /// solve, its iterations reported and watched). Returns the child's
    /// exit status, its last line of error output, and, when it was killed
    /// as stalled, why.
    fn run(&self, job: &Job, out: &Path, supervised: bool, label: &str, progress: &dyn Progress) -> Result<Ran, SimError> {
        std::fs::create_dir_all(out).map_err(|e| SimError::io(out, e))?;
        let config = out.join("settings.toml");
        std::fs::write(&config, settings_toml(job.settings, job.solve, job.model, job.guess, job.personalization))
            .map_err(|e| SimError::io(&config, e))?;
        let mut cmd = Command::new(&self.exe);
        cmd.arg("simulate").arg("--model").arg(job.model).arg("--config").arg(&config).arg("--guess").arg(job.guess).arg("--out").arg(out);
        if let Some(p) = job.personalization {
            cmd.arg("--personalization").arg(&p.file).arg("--variant").arg(&p.variant);
        }
        if job.quiet {
            cmd.arg("--quiet");
        }
        if let Some(dir) = job.surrogate_cache {
            cmd.arg("--surrogate-cache").arg(dir);
        }
        if supervised {
            cmd.arg("--supervised");
        }
        // The folder is this run's own (made above, holding the settings given to the child).
        cmd.arg("--force");
        let mut child = cmd
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| SimError::Child(format!("cannot start {}: {e}", self.exe.display())))?;
        let start = Instant::now();
        let (stdout, stderr) = (child.stdout.take().expect("piped"), child.stderr.take().expect("piped"));
        let times = Mutex::new(IterationTimes::default());
        std::thread::scope(|scope| {
            scope.spawn(|| {
                for line in std::io::BufReader::new(stdout).lines().map_while(Result::ok) {
                    progress.output(&format!("{label}{line}"));
                }
            });
            let err = scope.spawn(|| {
                let mut last = String::new();
                for line in std::io::BufReader::new(stderr).lines().map_while(Result::ok) {
                    match Report::parse(&line) {
                        Some(r) => times.lock().expect("no reader panicked").report(r, start.elapsed().as_secs_f64()),
                        None => {
                            progress.note(&format!("{label}{line}"));
                            last = line;
                        }
                    }
                }
                last
            });
            let mut stalled = None;
            let status = loop {
                match child.try_wait() {
                    Ok(Some(status)) => break Ok(status),
                    Ok(None) => {}
                    Err(e) => {
                        // Not to be waited for on its output pipes.
                        let _ = child.kill();
                        break Err(SimError::Child(e.to_string()));
                    }
                }
                if supervised {
                    let why = job.solve.stall.check(&times.lock().expect("no reader panicked"), start.elapsed().as_secs_f64());
                    if let Some(why) = why {
                        // The child's own pid; a supervised child starts no processes of its own.
                        let _ = child.kill();
                        stalled = Some(why);
                        break child.wait().map_err(|e| SimError::Child(e.to_string()));
                    }
                }
                std::thread::sleep(POLL);
            };
            let last_err = err.join().unwrap_or_default();
            let last_iteration = times.lock().expect("no reader panicked").last_iteration();
            status.map(|status| Ran { status, last_err, stalled, last_iteration, seconds: start.elapsed().as_secs_f64() })
        })
    }
}

/// How the `predgait` command starts the line reporting its error (a child
/// process's last line, relayed by the parent without it).
pub const ERROR_PREFIX: &str = "predgait: error: ";

/// How a child ended.
struct Ran {
    status: ExitStatus,
    last_err: String,
    /// Killed as stalled: why (the solve's status).
    stalled: Option<String>,
    /// The last IPOPT iteration it reported.
    last_iteration: Option<i32>,
    seconds: f64,
}

impl Ran {
    /// Exit 3: the solve ran to its end without converging; its results are
    /// there. Any other failure is an error with the child's last line.
    fn check(&self) -> Result<(), SimError> {
        if !self.status.success() && self.status.code() != Some(NOT_CONVERGED_EXIT) {
            // The child's last line is its own error report.
            let last = self.last_err.strip_prefix(ERROR_PREFIX).unwrap_or(&self.last_err);
            let why = if last.is_empty() { format!("solver process failed ({})", self.status) } else { last.to_string() };
            return Err(SimError::Child(why));
        }
        Ok(())
    }
}

/// Move the files of `from` into `to` (replacing those of the same name)
/// and remove `from` with anything else in it (a killed child's staging
/// folder).
fn move_files_up(from: &Path, to: &Path) -> Result<(), SimError> {
    if !from.is_dir() {
        return Ok(());
    }
    for e in std::fs::read_dir(from).map_err(|e| SimError::io(from, e))? {
        let path = e.map_err(|e| SimError::io(from, e))?.path();
        if path.is_file() {
            let dst = to.join(path.file_name().expect("a folder entry has a name"));
            std::fs::rename(&path, &dst).map_err(|e| SimError::io(&dst, e))?;
        }
    }
    std::fs::remove_dir_all(from).map_err(|e| SimError::io(from, e))
}

impl Executor for ChildProcess {
    fn solve(&self, job: &Job, label: &str, progress: &dyn Progress) -> Result<Summary, SimError> {
        // The child runs each of the job's solves supervised by itself.
        self.run(job, job.out, false, label, progress)?.check()?;
        Ok(Summary::read(&job.out.join("summary.json"))?)
    }

    fn solve_on_mesh(&self, job: &Job, _guess: &Guess, label: &str, progress: &dyn Progress) -> Result<Summary, SimError> {
        let dir = job.out.join(CHILD_FOLDER);
        if dir.exists() {
            std::fs::remove_dir_all(&dir).map_err(|e| SimError::io(&dir, e))?;
        }
        let ran = self.run(job, &dir, true, label, progress);
        move_files_up(&dir, job.out)?;
        let ran = ran?;
        if let Some(why) = ran.stalled {
            if !job.quiet {
                progress.note(&format!("{label}stopped: {why}"));
            }
            let mut summary = Summary::without_solution(why, job.settings.speed, job.guess.to_string(), ran.seconds);
            summary.iterations = ran.last_iteration.map_or(0, i64::from);
            (summary.s1, summary.s4) = (job.settings.weights.s1, job.settings.weights.s4);
            let file = job.out.join("summary.json");
            summary.write(&file).map_err(|e| SimError::io(&file, e))?;
            return Ok(summary);
        }
        ran.check()?;
        Ok(Summary::read(&job.out.join("summary.json"))?)
    }
}

#[cfg(test)]
mod tests {
    use super::{ChildProcess, CHILD_FOLDER};
    use crate::progress::Progress;
    use crate::simulate::Simulation;
    use crate::solve_settings::{SolveSettings, StallRule};
    use crate::stall::{ITERATION_PREFIX, STALLED};
    use predgait_formats::Summary;
    use std::path::{Path, PathBuf};
    use std::sync::Mutex;
    use std::time::{Duration, Instant};

    /// Keeps every line.
    #[derive(Default)]
    struct Lines(Mutex<Vec<String>>);

    impl Progress for Lines {
        fn note(&self, line: &str) {
            self.0.lock().unwrap().push(line.to_string());
        }
        fn output(&self, line: &str) {
            self.0.lock().unwrap().push(line.to_string());
        }
    }

    /// A stand-in for `predgait simulate`: a shell script running `body`
    /// with `$out` set to its `--out` folder.
    fn stand_in(dir: &Path, name: &str, body: &str) -> PathBuf {
        use std::os::unix::fs::PermissionsExt;
        let file = dir.join(name);
        let text = format!("#!/bin/sh\nwhile [ $# -gt 0 ]; do if [ \"$1\" = --out ]; then out=\"$2\"; fi; shift; done\n{body}\n");
        std::fs::write(&file, text).unwrap();
        std::fs::set_permissions(&file, std::fs::Permissions::from_mode(0o755)).unwrap();
        file
    }

    /// One guess, no mesh continuation: the solve a standalone `predgait simulate` runs
    /// (on the default model, which the run checks before starting the child).
    fn simulation(dir: &Path, stall: StallRule) -> Simulation {
        Simulation {
            model: Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim"),
            settings: Default::default(),
            solve: SolveSettings { stall, ..Default::default() },
            guesses: vec!["quasi-random".into()],
            out: dir.join("out"),
            jobs: 1,
            personalization: None,
            quiet: false,
            force: false,
            surrogate_cache: None,
        }
    }

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("predgait-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// What the run left in `out`: its entries' names, sorted.
    fn entries(out: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    #[test]
    fn a_child_that_stops_reporting_iterations_is_killed_and_reported_stalled() {
        let dir = temp_dir("stall");
        // Four iterations of ~0.05 s, a progress line, then one that never ends.
        let exe = stand_in(
            &dir,
            "stalls",
            &format!("for i in 0 1 2 3; do echo \"{ITERATION_PREFIX}$i\" >&2; sleep 0.05; done\necho 'a progress line' >&2\nexec sleep 30"),
        );
        let sim = simulation(&dir, StallRule { factor: 4.0, min_seconds: 0.5, startup_seconds: 10.0 });
        let lines = Lines::default();
        let t0 = Instant::now();
        let s = sim.run(&ChildProcess { exe }, &lines).unwrap();
        assert!(t0.elapsed() < Duration::from_secs(10), "{:?}", t0.elapsed());
        // Not converged: `predgait simulate` exits 3 for it, as for any solve that ran without converging.
        assert!(!s.converged);
        assert!(s.status.starts_with(STALLED) && s.status.contains("iteration 4 still running after "), "{}", s.status);
        assert!(s.status.contains("ipopt.stall_min_seconds = 0.5 s") && s.status.contains("ipopt.stall_factor = 4"), "{}", s.status);
        assert_eq!(s.iterations, 3);
        assert!(s.objective.is_nan() && s.solve_seconds > 0.5);
        let out = sim.out.clone();
        assert_eq!(Summary::read(&out.join("summary.json")).unwrap().status, s.status);
        // The child's folder is gone; the settings it was given are kept.
        assert_eq!(entries(&out), ["settings.toml", "summary.json"]);
        let lines = lines.0.into_inner().unwrap();
        assert!(lines.iter().any(|l| l == "a progress line"), "{lines:?}");
        assert!(lines.iter().any(|l| l.starts_with("stopped: Stalled:")), "{lines:?}");
        assert!(!lines.iter().any(|l| l.contains(ITERATION_PREFIX.trim())), "{lines:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_child_without_any_iteration_is_killed_past_the_startup_allowance() {
        let dir = temp_dir("stall-start");
        let exe = stand_in(&dir, "never-starts", "exec sleep 30");
        let sim = simulation(&dir, StallRule { factor: 4.0, min_seconds: 0.2, startup_seconds: 0.5 });
        let t0 = Instant::now();
        let s = sim.run(&ChildProcess { exe }, &Lines::default()).unwrap();
        assert!(t0.elapsed() < Duration::from_secs(10), "{:?}", t0.elapsed());
        assert!(!s.converged && s.status.starts_with(STALLED), "{}", s.status);
        assert!(s.status.contains("ipopt.stall_startup_seconds = 0.5 s"), "{}", s.status);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_child_that_ends_is_read_and_its_files_moved_up() {
        let dir = temp_dir("stall-ends");
        let summary = r#"{"converged": false, "status": "Maximum_Iterations_Exceeded", "iterations": 1, "objective": 12.0, "speed": 1.2,
            "gait_cycle_duration": 1.0, "stride_length": 1.2, "stance_percent": {"r": 60.0, "l": 60.0},
            "cost_of_transport": 3.0, "solve_seconds": 0.1, "n_variables": 10, "n_constraints": 10}"#;
        let body = format!(
            "echo \"{ITERATION_PREFIX}0\" >&2\necho \"{ITERATION_PREFIX}1\" >&2\necho \"{ITERATION_PREFIX}end\" >&2\n\
             printf '%s' '{summary}' > \"$out/summary.json\"\necho motion > \"$out/kinematics.mot\"\nexit 3"
        );
        let exe = stand_in(&dir, "ends", &body);
        let sim = simulation(&dir, StallRule { factor: 4.0, min_seconds: 0.2, startup_seconds: 0.5 });
        let s = sim.run(&ChildProcess { exe }, &Lines::default()).unwrap();
        assert_eq!((s.converged, s.status.as_str(), s.objective), (false, "Maximum_Iterations_Exceeded", 12.0));
        let out = sim.out.clone();
        assert_eq!(entries(&out), ["kinematics.mot", "settings.toml", "summary.json"]);
        assert!(!out.join(CHILD_FOLDER).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
