//! Slurm execution: an sbatch job-array script whose task `i` runs `predgait study task STUDY.toml i`
//! (the solve at index `i` of the study's plan, see [`crate::store::plan`]); finished solves are skipped
//! by the task itself, so re-submitting a study is safe.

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

fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// The sbatch script for `n_tasks` tasks; task output goes to `log_dir/task-<i>.out`.
pub fn array_script(exe: &Path, study: &Path, n_tasks: usize, log_dir: &Path, o: &SlurmOptions) -> String {
    let mut s = String::from("#!/bin/bash\n# predgait study: one solve per array task (written by `predgait study submit --slurm`)\n");
    s += &format!("#SBATCH --job-name={}\n", o.job_name);
    let limit = o.max_parallel.map(|k| format!("%{k}")).unwrap_or_default();
    s += &format!("#SBATCH --array=0-{}{limit}\n", n_tasks.saturating_sub(1));
    s += &format!("#SBATCH --cpus-per-task={}\n", o.cpus_per_task);
    s += &format!("#SBATCH --output={}/task-%a.out\n", log_dir.display());
    if let Some(p) = &o.partition {
        s += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(t) = &o.time {
        s += &format!("#SBATCH --time={t}\n");
    }
    s += "set -eu\n";
    s += &format!(
        "exec {} study task {} \"$SLURM_ARRAY_TASK_ID\"\n",
        quote(&exe.display().to_string()),
        quote(&study.display().to_string())
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn script_runs_one_task_per_solve() {
        let o = SlurmOptions { job_name: "s".into(), partition: Some("debug".into()), time: None, cpus_per_task: 2, max_parallel: Some(4) };
        let s = array_script(Path::new("/x/predgait"), Path::new("/d/it's.toml"), 16, Path::new("/d/out/slurm"), &o);
        assert!(s.contains("#SBATCH --array=0-15%4\n"));
        assert!(s.contains("#SBATCH --partition=debug\n"));
        assert!(s.contains("exec '/x/predgait' study task '/d/it'\\''s.toml' \"$SLURM_ARRAY_TASK_ID\"\n"));
    }
}
