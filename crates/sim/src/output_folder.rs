//! The output folder of a run (`--out DIR`): what may be written there and
//! when the results appear.
//!
//! - DIR must be absent or empty; a folder holding anything else is refused
//!   unless the run is told to replace it (`--force`), and never when it is
//!   the folder of the solution being continued (`--guess DIR`).
//! - Everything is written into a staging folder inside DIR
//!   (`DIR/.predgait-partial-<pid>/`) and moved into DIR only when the run
//!   ended (converged or not); a run that fails leaves DIR as it was (with
//!   `--force`, the earlier results stay until the new ones are complete).
//! - Nothing is written outside DIR.

use crate::error::SimError;
use std::path::{Path, PathBuf};

/// A prepared output folder and its staging folder.
#[derive(Debug)]
pub struct OutputFolder {
    dir: PathBuf,
    staging: PathBuf,
    /// Entries of DIR to remove before the results move in (`--force`).
    replace: Vec<PathBuf>,
    /// DIR did not exist before (removed again if the run fails).
    created: bool,
    committed: bool,
}

/// The prefix of staging folders (skipped when deciding whether DIR is empty:
/// they are a killed run's leftovers).
const STAGING_PREFIX: &str = ".predgait-partial-";

impl OutputFolder {
    /// Check `dir` against the policy and create its staging folder. `guesses`
    /// are the run's guesses (a solution folder among them may not be `dir`).
    pub fn prepare(dir: &Path, force: bool, guesses: &[String]) -> Result<OutputFolder, SimError> {
        let refuse = |m: String| SimError::Problem(format!("--out {}: {m}", dir.display()));
        if dir.exists() && !dir.is_dir() {
            return Err(refuse("exists and is not a folder".into()));
        }
        if dir.is_dir() {
            let canonical = dir.canonicalize().map_err(|e| SimError::io(dir, e))?;
            for g in guesses {
                let g = Path::new(g);
                if g.is_dir() && g.canonicalize().is_ok_and(|c| c == canonical) {
                    return Err(refuse(format!("is the folder of the guess being continued ({}); choose another --out", g.display())));
                }
            }
        }
        // Leftover staging folders of killed runs are removed with the rest.
        let mut existing = Vec::new();
        if dir.is_dir() {
            for e in std::fs::read_dir(dir).map_err(|e| SimError::io(dir, e))? {
                let e = e.map_err(|e| SimError::io(dir, e))?;
                existing.push(e.path());
            }
        }
        let leftovers = |p: &PathBuf| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with(STAGING_PREFIX));
        let foreign: Vec<&PathBuf> = existing.iter().filter(|p| !leftovers(p)).collect();
        if !foreign.is_empty() && !force {
            let names: Vec<String> =
                foreign.iter().take(3).map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()).collect();
            return Err(refuse(format!(
                "is not empty ({}{}); give an empty or new folder, or --force to replace its contents",
                names.join(", "),
                if foreign.len() > 3 { ", …" } else { "" }
            )));
        }
        let created = !dir.exists();
        let staging = dir.join(format!("{STAGING_PREFIX}{}", std::process::id()));
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(|e| SimError::io(&staging, e))?;
        }
        std::fs::create_dir_all(&staging).map_err(|e| SimError::io(&staging, e))?;
        Ok(OutputFolder { dir: dir.to_path_buf(), staging, replace: existing, created, committed: false })
    }

    /// Where the run writes.
    pub fn staging(&self) -> &Path {
        &self.staging
    }

    /// The folder the results end up in.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Move the results into DIR (after removing what `--force` replaces).
    pub fn commit(mut self) -> Result<(), SimError> {
        for p in &self.replace {
            let r = if p.is_dir() { std::fs::remove_dir_all(p) } else { std::fs::remove_file(p) };
            r.map_err(|e| SimError::io(p, e))?;
        }
        for e in std::fs::read_dir(&self.staging).map_err(|e| SimError::io(&self.staging, e))? {
            let from = e.map_err(|e| SimError::io(&self.staging, e))?.path();
            let to = self.dir.join(from.file_name().expect("a folder entry has a name"));
            std::fs::rename(&from, &to).map_err(|e| SimError::io(&to, e))?;
        }
        std::fs::remove_dir(&self.staging).map_err(|e| SimError::io(&self.staging, e))?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for OutputFolder {
    /// A run that did not commit leaves no partial results behind.
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
            if self.created {
                // Only if nothing else appeared in it meanwhile.
                let _ = std::fs::remove_dir(&self.dir);
            }
        }
    }
}
