//! How a study runs personalization and simulation: as subprocesses through the documented CLI
//! contracts (`predgait personalize PARTICIPANT.toml --out DIR`, `predgait simulate --model … --out DIR`),
//! never through another crate's internals. The program is the running `predgait` by default; a study
//! may name another command implementing the same contract (tests use a deterministic stand-in).

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs one CLI invocation (`args` after the program) with its output captured in `log`.
pub trait Executor: Sync {
    fn run(&self, args: &[String], log: &Path) -> Result<(), String>;
    /// How the command is shown (reports, solve records).
    fn describe(&self) -> String;
}

/// A program (plus leading arguments) implementing predgait's `personalize` and `simulate` commands.
#[derive(Debug, Clone)]
pub struct CommandExecutor {
    pub program: PathBuf,
    pub prefix: Vec<String>,
    /// Wall-clock limit of one command: past it the command (its process
    /// group, with any solves it started) is killed and the run fails.
    pub time_limit: Option<Duration>,
}

impl CommandExecutor {
    /// The running executable (the real path: `predgait personalize` / `predgait simulate`).
    pub fn current_exe() -> Result<Self, String> {
        let program = std::env::current_exe().map_err(|e| format!("cannot locate the predgait executable: {e}"))?;
        Ok(CommandExecutor { program, prefix: vec![], time_limit: None })
    }

    /// `solver` from the study file (program then arguments), or the running executable.
    pub fn from_study(solver: Option<&[String]>) -> Result<Self, String> {
        match solver {
            Some([program, rest @ ..]) => Ok(CommandExecutor { program: PathBuf::from(program), prefix: rest.to_vec(), time_limit: None }),
            _ => Self::current_exe(),
        }
    }
}

/// The gist of a log for error messages: its lines mentioning an error, else its last lines.
fn tail(log: &Path, lines: usize) -> String {
    let text = std::fs::read_to_string(log).unwrap_or_default();
    let errors: Vec<&str> = text.lines().filter(|l| l.to_ascii_lowercase().contains("error")).take(lines).collect();
    if !errors.is_empty() {
        return errors.join("\n");
    }
    let v: Vec<&str> = text.lines().collect();
    v[v.len().saturating_sub(lines)..].join("\n")
}

impl Executor for CommandExecutor {
    fn run(&self, args: &[String], log: &Path) -> Result<(), String> {
        let out = std::fs::File::create(log).map_err(|e| format!("{}: {e}", log.display()))?;
        let err = out.try_clone().map_err(|e| format!("{}: {e}", log.display()))?;
        // Its own process group, so that a kill reaches the solves it starts.
        let mut child = Command::new(&self.program)
            .args(&self.prefix)
            .args(args)
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err)
            .process_group(0)
            .spawn()
            .map_err(|e| format!("cannot run {}: {e}", self.program.display()))?;
        let start = Instant::now();
        let status = loop {
            if let Some(status) = child.try_wait().map_err(|e| format!("waiting for {}: {e}", self.program.display()))? {
                break status;
            }
            if self.time_limit.is_some_and(|t| start.elapsed() > t) {
                let group = child.id() as libc::pid_t;
                // SAFETY: signals the child's own process group (its id, > 1), nothing else.
                unsafe { libc::kill(-group, libc::SIGKILL) };
                let _ = child.wait();
                return Err(format!(
                    "`{} {}` still running after the study's solve_time_limit of {} s: killed; log {}",
                    self.describe(),
                    args.join(" "),
                    self.time_limit.map_or(0.0, |t| t.as_secs_f64()),
                    log.display()
                ));
            }
            std::thread::sleep(Duration::from_millis(100));
        };
        // `predgait simulate` exits 3 for a solve that ran without converging: its outputs are
        // there and say so (summary.json); a failure is any other non-zero exit.
        if status.success() || status.code() == Some(predgait_formats::summary::NOT_CONVERGED_EXIT) {
            Ok(())
        } else {
            Err(format!("`{} {}` failed ({status}); log {}:\n{}", self.describe(), args.join(" "), log.display(), tail(log, 8)))
        }
    }

    fn describe(&self) -> String {
        std::iter::once(self.program.display().to_string()).chain(self.prefix.iter().cloned()).collect::<Vec<_>>().join(" ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_command_past_its_time_limit_is_killed_with_its_children() {
        let dir = std::env::temp_dir().join(format!("predgait-exec-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let log = dir.join("log");
        let marker = dir.join("child-alive");
        // The shell starts a child that would write the marker after 2 s.
        let script = format!("(sleep 2; touch {}) & sleep 30", marker.display());
        let exec = CommandExecutor { program: "sh".into(), prefix: vec!["-c".into()], time_limit: Some(Duration::from_millis(300)) };
        let t0 = Instant::now();
        let e = exec.run(&[script], &log).unwrap_err();
        assert!(e.contains("solve_time_limit of 0.3 s: killed"), "{e}");
        assert!(t0.elapsed() < Duration::from_secs(5), "{:?}", t0.elapsed());
        std::thread::sleep(Duration::from_millis(2500));
        assert!(!marker.exists(), "the command's child outlived the kill");
        let ok = CommandExecutor { time_limit: Some(Duration::from_secs(10)), ..exec };
        ok.run(&["exit 0".into()], &log).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
