//! Slurm execution: an sbatch job-array script whose task `i` runs `predgait study task STUDY.toml i`
//! (the solve at index `i` of the study's plan, see [`crate::store::plan`]); finished solves are skipped
//! by the task itself, so re-submitting a study is safe. The plan names every variant; the task of a
//! variant that is the same model as another ([`crate::variants`]) solves nothing (its
//! representative's task solves it once), so the array never solves one model twice.
//!
//! Every value written into the script is checked or quoted, so no option or path can add a line or
//! a shell command to it: `--time` must be one of Slurm's time formats, `--partition` letters,
//! digits and `_-.,`, the job name letters, digits and `_-.`; the two paths of the `exec` line are
//! single-quoted for the shell, and the log folder in `#SBATCH --output` is double-quoted with
//! backslash escapes (sbatch's own parsing of `#SBATCH` lines) and `%` doubled (sbatch's file-name
//! patterns). A path with a control character (a newline) is refused: neither form can hold one
//! on a single `#SBATCH` line.

use std::path::Path;

/// Options of the array job.
#[derive(Debug, Clone)]
pub struct SlurmOptions {
    pub job_name: String,
    pub partition: Option<String>,
    /// `--time` limit per task, e.g. `02:00:00`.
    pub time: Option<String>,
    pub cpus_per_task: usize,
    /// Maximum number of tasks running at once (`--array=0-N%K`).
    pub max_parallel: Option<usize>,
}

/// A value that cannot go into the sbatch script: the option (as on the command line, or the
/// path's role) and the value as given.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{option}: {value:?} {problem}")]
pub struct SlurmError {
    pub option: &'static str,
    pub value: String,
    pub problem: String,
}

fn refuse(option: &'static str, value: &str, problem: impl Into<String>) -> SlurmError {
    SlurmError { option, value: value.to_string(), problem: problem.into() }
}

/// Slurm's time formats: `MM`, `MM:SS`, `HH:MM:SS`, `D-HH`, `D-HH:MM`, `D-HH:MM:SS` (digits only),
/// or `UNLIMITED` / `INFINITE`.
pub fn valid_time(t: &str) -> bool {
    if t.eq_ignore_ascii_case("unlimited") || t.eq_ignore_ascii_case("infinite") {
        return true;
    }
    let digits = |s: &str| !s.is_empty() && s.len() <= 9 && s.bytes().all(|b| b.is_ascii_digit());
    let (days, rest) = match t.split_once('-') {
        Some((d, r)) => (Some(d), r),
        None => (None, t),
    };
    let parts: Vec<&str> = rest.split(':').collect();
    if !parts.iter().all(|p| digits(p)) || days.is_some_and(|d| !digits(d)) {
        return false;
    }
    // With days: hours[:minutes[:seconds]]; without: minutes[:seconds] or hours:minutes:seconds.
    parts.len() <= 3
}

/// Partition names (a comma-separated list for several): letters, digits, `_`, `-`, `.`.
pub fn valid_partition(p: &str) -> bool {
    !p.is_empty() && p.split(',').all(|x| !x.is_empty() && x.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c)))
}

/// Job names written here: letters, digits, `_`, `-`, `.`, at most 200 characters.
pub fn valid_job_name(n: &str) -> bool {
    !n.is_empty() && n.len() <= 200 && n.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
}

/// The job name of a study: `predgait-` and the study's name with every character other than a
/// letter, digit, `-` or `_` replaced by `_`.
pub fn job_name(study_name: &str) -> String {
    let name: String =
        study_name.chars().take(150).map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect();
    format!("predgait-{name}")
}

impl SlurmOptions {
    /// Check every option against the form sbatch accepts; the error names the option and value.
    pub fn validate(&self) -> Result<(), SlurmError> {
        if !valid_job_name(&self.job_name) {
            return Err(refuse("job name", &self.job_name, "may contain only letters, digits, '_', '-', '.'"));
        }
        if let Some(p) = self.partition.as_deref().filter(|p| !valid_partition(p)) {
            return Err(refuse("--partition", p, "is not a partition name (letters, digits, '_', '-', '.'; ',' between several)"));
        }
        if let Some(t) = self.time.as_deref().filter(|t| !valid_time(t)) {
            return Err(refuse("--time", t, "is not a Slurm time (MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS or UNLIMITED)"));
        }
        if self.cpus_per_task == 0 {
            return Err(refuse("--cpus-per-task", "0", "must be at least 1"));
        }
        if self.max_parallel == Some(0) {
            return Err(refuse("--max-parallel", "0", "must be at least 1"));
        }
        Ok(())
    }
}

/// `s` single-quoted for the shell (`'` written as `'\''`).
pub fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// A path as text, refused when it holds a control character (a newline would end the line).
fn path_text(option: &'static str, p: &Path) -> Result<String, SlurmError> {
    let s = p.display().to_string();
    if s.chars().any(char::is_control) {
        return Err(refuse(option, &s, "contains a control character (e.g. a newline)"));
    }
    Ok(s)
}

/// `s` for inside a double-quoted argument of an `#SBATCH` line: `\` and `"` escaped with `\`, `%`
/// doubled (sbatch expands `%a`, `%j`, … in file names).
fn sbatch_escape(s: &str) -> String {
    let mut q = String::new();
    for c in s.chars() {
        match c {
            '\\' | '"' => {
                q.push('\\');
                q.push(c)
            }
            '%' => q.push_str("%%"),
            c => q.push(c),
        }
    }
    q
}

/// The sbatch script for `n_tasks` tasks; task output goes to `log_dir/task-<i>.out`. The options
/// are checked first ([`SlurmOptions::validate`]).
pub fn array_script(exe: &Path, study: &Path, n_tasks: usize, log_dir: &Path, o: &SlurmOptions) -> Result<String, SlurmError> {
    o.validate()?;
    if n_tasks == 0 {
        return Err(refuse("array", "0", "the study plans no solves"));
    }
    let exe = path_text("predgait executable", exe)?;
    let study = path_text("study file", study)?;
    let log_dir = path_text("log folder", log_dir)?;
    let mut s = String::from("#!/bin/bash\n# predgait study: one solve per array task (written by `predgait study submit --slurm`)\n");
    s += &format!("#SBATCH --job-name={}\n", o.job_name);
    let limit = o.max_parallel.map(|k| format!("%{k}")).unwrap_or_default();
    s += &format!("#SBATCH --array=0-{}{limit}\n", n_tasks - 1);
    s += &format!("#SBATCH --cpus-per-task={}\n", o.cpus_per_task);
    s += &format!("#SBATCH --output=\"{}/task-%a.out\"\n", sbatch_escape(&log_dir));
    if let Some(p) = &o.partition {
        s += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(t) = &o.time {
        s += &format!("#SBATCH --time={t}\n");
    }
    s += "set -eu\n";
    s += &format!("exec {} study task {} \"$SLURM_ARRAY_TASK_ID\"\n", shell_quote(&exe), shell_quote(&study));
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts() -> SlurmOptions {
        SlurmOptions { job_name: "s".into(), partition: Some("debug".into()), time: None, cpus_per_task: 2, max_parallel: Some(4) }
    }

    #[test]
    fn script_runs_one_task_per_solve() {
        let s = array_script(Path::new("/x/predgait"), Path::new("/d/it's.toml"), 16, Path::new("/d/out/slurm"), &opts()).unwrap();
        assert!(s.contains("#SBATCH --array=0-15%4\n"));
        assert!(s.contains("#SBATCH --partition=debug\n"));
        assert!(s.contains("#SBATCH --output=\"/d/out/slurm/task-%a.out\"\n"), "{s}");
        assert!(s.contains("exec '/x/predgait' study task '/d/it'\\''s.toml' \"$SLURM_ARRAY_TASK_ID\"\n"));
    }

    #[test]
    fn log_folder_is_quoted_for_sbatch() {
        let s = array_script(Path::new("/x/p"), Path::new("/s.toml"), 2, Path::new("/d/my \"100%\" \\ out"), &opts()).unwrap();
        assert!(s.contains("#SBATCH --output=\"/d/my \\\"100%%\\\" \\\\ out/task-%a.out\"\n"), "{s}");
    }

    #[test]
    fn times_in_slurm_formats() {
        for t in ["30", "30:00", "02:00:00", "1-12", "1-12:30", "1-12:30:00", "UNLIMITED", "infinite"] {
            assert!(valid_time(t), "{t}");
        }
        for t in ["", "2h", "02:00:00\nrm -rf ~", "1-", "-5", "1:2:3:4", "1-2:3:4:5", "02:00:00 ", "$(id)", "1--2"] {
            assert!(!valid_time(t), "{t:?}");
        }
    }

    #[test]
    fn values_that_could_add_lines_are_refused() {
        let bad = |o: SlurmOptions, option: &str| {
            let e = array_script(Path::new("/x/p"), Path::new("/s.toml"), 2, Path::new("/d"), &o).unwrap_err();
            assert_eq!(e.option, option, "{e}");
        };
        bad(SlurmOptions { time: Some("01:00:00\n#SBATCH --uid=0".into()), ..opts() }, "--time");
        bad(SlurmOptions { partition: Some("debug\necho pwned".into()), ..opts() }, "--partition");
        bad(SlurmOptions { partition: Some("a;b".into()), ..opts() }, "--partition");
        bad(SlurmOptions { partition: Some("a,,b".into()), ..opts() }, "--partition");
        bad(SlurmOptions { job_name: "x y".into(), ..opts() }, "job name");
        bad(SlurmOptions { cpus_per_task: 0, ..opts() }, "--cpus-per-task");
        bad(SlurmOptions { max_parallel: Some(0), ..opts() }, "--max-parallel");
        let e = array_script(Path::new("/x/p"), Path::new("/s.toml"), 2, Path::new("/d\n#SBATCH --x"), &opts()).unwrap_err();
        assert_eq!(e.option, "log folder");
        assert!(e.to_string().starts_with("log folder: \"/d\\n#SBATCH --x\" contains a control character"), "{e}");
        let e = array_script(Path::new("/x/p"), Path::new("/s\n.toml"), 2, Path::new("/d"), &opts()).unwrap_err();
        assert_eq!(e.option, "study file");
        assert!(valid_partition("gpu,debug-2.x") && !valid_partition(""));
    }

    #[test]
    fn job_names_of_any_study_name_are_valid() {
        assert_eq!(job_name("BCN pilot (2024)"), "predgait-BCN_pilot__2024_");
        assert!(valid_job_name(&job_name("é\n$(x)")));
        assert!(valid_job_name(&job_name(&"x".repeat(1000))));
    }
}
