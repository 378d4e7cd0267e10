//! Who runs a solve: this process, or a child `predgait simulate` process.
//!
//! IPOPT 3.11's MUMPS interface allows one solve at a time per process
//! (predgait-ipopt serializes in-process solves), and a second IPOPT solve
//! in one process can take another path than the same solve in a fresh
//! process; so the CLI solves each coarse stage and each of several guesses
//! in its own process ([`ChildProcess`]), while a library user without the
//! binary can run the same strategy in-process ([`InProcess`]).

use crate::config::settings_toml;
use crate::error::SimError;
use crate::job::Job;
use crate::progress::Progress;
use predgait_formats::summary::NOT_CONVERGED_EXIT;
use predgait_formats::Summary;
use std::io::BufRead;
use std::path::PathBuf;
use std::process::{Command, Stdio};

pub trait Executor: Sync {
    /// Solve `job` (one guess, every stage of its mesh continuation) into
    /// `job.out`; `label` prefixes the lines it reports.
    fn solve(&self, job: &Job, label: &str, progress: &dyn Progress) -> Result<Summary, SimError>;
}

/// Solves in this process, one at a time.
pub struct InProcess;

impl Executor for InProcess {
    fn solve(&self, job: &Job, _label: &str, progress: &dyn Progress) -> Result<Summary, SimError> {
        std::fs::create_dir_all(job.out).map_err(|e| SimError::io(job.out, e))?;
        crate::simulate::solve_guess(job, self, progress)
    }
}

/// Solves by a child `predgait simulate` (the executable `exe`), given the
/// job's settings as the settings.toml written into its folder first; its
/// output lines are forwarded with the label.
pub struct ChildProcess {
    pub exe: PathBuf,
}

impl ChildProcess {
    /// The running executable (the `predgait` binary itself).
    pub fn current() -> Result<ChildProcess, SimError> {
        let exe = std::env::current_exe().map_err(|e| SimError::Problem(format!("cannot find the predgait executable: {e}")))?;
        Ok(ChildProcess { exe })
    }
}

impl Executor for ChildProcess {
    fn solve(&self, job: &Job, label: &str, progress: &dyn Progress) -> Result<Summary, SimError> {
        std::fs::create_dir_all(job.out).map_err(|e| SimError::io(job.out, e))?;
        let config = job.out.join("settings.toml");
        std::fs::write(&config, settings_toml(job.settings, job.solve, job.model, job.guess)).map_err(|e| SimError::io(&config, e))?;
        let mut cmd = Command::new(&self.exe);
        cmd.arg("simulate")
            .arg("--model")
            .arg(job.model)
            .arg("--config")
            .arg(&config)
            .arg("--guess")
            .arg(job.guess)
            .arg("--out")
            .arg(job.out);
        if let Some(p) = job.personalization {
            cmd.arg("--personalization").arg(&p.file).arg("--variant").arg(&p.variant);
        }
        if job.quiet {
            cmd.arg("--quiet");
        }
        // The folder is this run's own (made above, holding the settings given to the child).
        cmd.arg("--force");
        let mut child = cmd
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| SimError::Child(format!("cannot start {}: {e}", self.exe.display())))?;
        let (stdout, stderr) = (child.stdout.take().expect("piped"), child.stderr.take().expect("piped"));
        let last_err = std::thread::scope(|scope| {
            scope.spawn(|| {
                for line in std::io::BufReader::new(stdout).lines().map_while(Result::ok) {
                    progress.output(&format!("{label}{line}"));
                }
            });
            let err = scope.spawn(|| {
                let mut last = String::new();
                for line in std::io::BufReader::new(stderr).lines().map_while(Result::ok) {
                    progress.note(&format!("{label}{line}"));
                    last = line;
                }
                last
            });
            err.join().unwrap_or_default()
        });
        let status = child.wait().map_err(|e| SimError::Child(e.to_string()))?;
        // Exit 3: the solve ran to its end without converging; its results are there.
        if !status.success() && status.code() != Some(NOT_CONVERGED_EXIT) {
            return Err(SimError::Child(if last_err.is_empty() { format!("solver process failed ({status})") } else { last_err }));
        }
        Ok(Summary::read(&job.out.join("summary.json"))?)
    }
}
