//! How a study runs personalization and simulation: as subprocesses through the documented CLI
//! contracts (`predgait personalize PARTICIPANT.toml --out DIR`, `predgait simulate --model … --out DIR`),
//! never through another crate's internals. The program is the running `predgait` by default; a study
//! may name another command implementing the same contract (tests use a deterministic stand-in).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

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
}

impl CommandExecutor {
    /// The running executable (the real path: `predgait personalize` / `predgait simulate`).
    pub fn current_exe() -> Result<Self, String> {
        let program = std::env::current_exe().map_err(|e| format!("cannot locate the predgait executable: {e}"))?;
        Ok(CommandExecutor { program, prefix: vec![] })
    }

    /// `solver` from the study file (program then arguments), or the running executable.
    pub fn from_study(solver: Option<&[String]>) -> Result<Self, String> {
        match solver {
            Some([program, rest @ ..]) => Ok(CommandExecutor { program: PathBuf::from(program), prefix: rest.to_vec() }),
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
        let status = Command::new(&self.program)
            .args(&self.prefix)
            .args(args)
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err)
            .status()
            .map_err(|e| format!("cannot run {}: {e}", self.program.display()))?;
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
