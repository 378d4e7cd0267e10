//! `predgait study …`: the seed's eight-model study from one STUDY.toml — local runs, Slurm job
//! arrays, progress and the analysis/report (see predgait_study for the pipeline).

use crate::args::Args;
use predgait_study::executor::CommandExecutor;
use predgait_study::runner::{self, Event, Outcome};
use predgait_study::slurm::{array_script, SlurmOptions};
use predgait_study::store::plan;
use predgait_study::study_config::{read_study, Study};
use std::path::Path;

const HELP: &str = "study commands: run, status, task, submit, collect";

pub fn run(argv: &[String]) -> Result<(), String> {
    let rest = argv.get(1..).unwrap_or(&[]);
    match argv.first().map(String::as_str) {
        Some("run") => run_cmd(&Args::parse(rest, &["workers"], &[])?),
        Some("status") => status_cmd(&Args::parse(rest, &[], &["json"])?),
        Some("task") => task_cmd(&Args::parse(rest, &[], &[])?),
        Some("submit") => submit_cmd(&Args::parse(rest, &["partition", "time", "cpus-per-task", "max-parallel"], &["slurm", "no-submit"])?),
        Some("collect") => collect_cmd(&Args::parse(rest, &[], &[])?),
        Some(other) => Err(format!("unknown study command '{other}' ({HELP})")),
        None => Err(format!("missing study command ({HELP})")),
    }
}

fn load(args: &Args) -> Result<Study, String> {
    let p = args.positional.first().ok_or("missing STUDY.toml")?;
    read_study(Path::new(p)).map_err(|e| e.to_string())
}

fn positive(args: &Args, name: &str) -> Result<Option<usize>, String> {
    args.option(name)
        .map(|v| v.parse::<usize>().ok().filter(|n| *n >= 1).ok_or_else(|| format!("--{name}: expected an integer ≥ 1, found '{v}'")))
        .transpose()
}

fn outcome_text(o: &Outcome) -> String {
    match o {
        Outcome::Skipped => "already finished".into(),
        Outcome::Solved { converged, objective, seconds } => format!(
            "{} objective {} ({seconds:.1} s)",
            if *converged { "converged," } else { "NOT converged," },
            objective.map_or("–".into(), |x| format!("{x:.6}"))
        ),
        Outcome::Failed(e) => format!("FAILED: {e}"),
    }
}

fn run_cmd(args: &Args) -> Result<(), String> {
    let study = load(args)?;
    let exec = CommandExecutor::from_study(study.solver.as_deref())?;
    let workers = positive(args, "workers")?.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let n = plan(&study).len();
    eprintln!("study {}: {n} solves, {workers} workers, results in {}", study.name, study.out.display());
    let progress = |e: Event| match e {
        Event::Started { spec, index, total } => eprintln!("[{}/{total}] {} started", index + 1, spec.id()),
        Event::Running { spec, last_line, seconds } => eprintln!("      {} running {seconds:.0} s: {last_line}", spec.id()),
        Event::Finished { spec, index, total, outcome } => {
            if *outcome != Outcome::Skipped {
                eprintln!("[{}/{total}] {} {}", index + 1, spec.id(), outcome_text(outcome));
            }
        }
    };
    let t = runner::run_local(&study, &exec, workers, &progress)?;
    eprintln!("{} solved, {} already finished, {} failed", t.solved, t.skipped, t.failed);
    collect(&study)?;
    if t.failed > 0 {
        return Err(format!("{} solves failed (see {}/failed/); re-run to retry them", t.failed, study.out.display()));
    }
    Ok(())
}

fn status_cmd(args: &Args) -> Result<(), String> {
    let study = load(args)?;
    let st = runner::status(&study)?;
    if args.flag("json") {
        let v: Vec<serde_json::Value> = st
            .iter()
            .enumerate()
            .map(|(i, s)| {
                serde_json::json!({"task": i, "solve": s.spec.id(), "participant": s.spec.participant, "model": s.spec.model,
                    "guess": s.spec.guess, "state": s.state, "converged": s.converged, "objective": s.objective, "note": s.note})
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?);
        return Ok(());
    }
    let count = |w: &str| st.iter().filter(|s| s.state == w).count();
    let conv = st.iter().filter(|s| s.converged == Some(true)).count();
    println!(
        "study {}: {} of {} solves finished ({conv} converged), {} failed, {} pending — {}",
        study.name,
        count("finished"),
        st.len(),
        count("failed"),
        count("pending"),
        study.out.display()
    );
    for (i, s) in st.iter().enumerate() {
        let detail = match s.state {
            "finished" => format!(
                "{} objective {}",
                if s.converged == Some(true) { "converged," } else { "not converged," },
                s.objective.map_or("–".into(), |x| format!("{x:.6}"))
            ),
            "failed" => s.note.clone().unwrap_or_default().lines().next().unwrap_or("").to_string(),
            _ => String::new(),
        };
        println!("{i:4}  {:<32} {:<9} {detail}", s.spec.id(), s.state);
    }
    Ok(())
}

fn task_cmd(args: &Args) -> Result<(), String> {
    let study = load(args)?;
    let id = match args.positional.get(1) {
        Some(v) => v.clone(),
        None => std::env::var("SLURM_ARRAY_TASK_ID").map_err(|_| "missing task ID (or SLURM_ARRAY_TASK_ID)".to_string())?,
    };
    let index: usize = id.parse().map_err(|_| format!("task ID: expected a non-negative integer, found '{id}'"))?;
    let exec = CommandExecutor::from_study(study.solver.as_deref())?;
    let (spec, o) = runner::run_task(&study, &exec, index)?;
    println!("task {index}: {} {}", spec.id(), outcome_text(&o));
    match o {
        Outcome::Failed(e) => Err(e),
        _ => Ok(()),
    }
}

fn submit_cmd(args: &Args) -> Result<(), String> {
    if !args.flag("slurm") {
        return Err("study submit: choose the scheduler with --slurm (the only one supported)".into());
    }
    let study = load(args)?;
    let n = plan(&study).len();
    let exe = std::env::current_exe().map_err(|e| format!("cannot locate the predgait executable: {e}"))?;
    let dir = study.out.join("slurm");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let o = SlurmOptions {
        job_name: format!("predgait-{}", study.name.replace(|c: char| !c.is_ascii_alphanumeric() && c != '-' && c != '_', "_")),
        partition: args.option("partition").map(str::to_string),
        time: args.option("time").map(str::to_string),
        cpus_per_task: positive(args, "cpus-per-task")?.unwrap_or(1),
        max_parallel: positive(args, "max-parallel")?,
    };
    let study_file = predgait_study::study_config::absolute(&study.file);
    let script = dir.join("array.sbatch");
    std::fs::write(&script, array_script(&exe, &study_file, n, &dir, &o)).map_err(|e| format!("{}: {e}", script.display()))?;
    println!("wrote {} ({n} array tasks)", script.display());
    if args.flag("no-submit") {
        return Ok(());
    }
    let out = std::process::Command::new("sbatch")
        .arg("--parsable")
        .arg(&script)
        .output()
        .map_err(|e| format!("cannot run sbatch (is Slurm installed and SLURM_CONF set?): {e}"))?;
    if !out.status.success() {
        return Err(format!("sbatch failed ({}): {}", out.status, String::from_utf8_lossy(&out.stderr).trim()));
    }
    let job = String::from_utf8_lossy(&out.stdout).trim().split(';').next().unwrap_or("").to_string();
    std::fs::write(dir.join("job_id"), format!("{job}\n")).map_err(|e| e.to_string())?;
    println!("submitted job array {job}; follow with `predgait study status`, then `predgait study collect`");
    Ok(())
}

fn collect(study: &Study) -> Result<(), String> {
    let a = predgait_study::analysis::analyse(study)?;
    let index = predgait_study::report::write_outputs(&a, &study.out)?;
    for p in &a.participants {
        for m in p.models.iter().filter(|m| m.curves.is_none()) {
            eprintln!("{} {}: {}", p.id, m.model, m.note.as_deref().unwrap_or("no solution"));
        }
    }
    println!("report: {}", index.display());
    Ok(())
}

fn collect_cmd(args: &Args) -> Result<(), String> {
    collect(&load(args)?)
}
