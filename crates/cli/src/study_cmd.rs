//! `predgait study …`: the seed's eight-model study from one STUDY.toml — local runs, Slurm job
//! arrays, progress and the analysis/report (see predgait_study for the pipeline).

use crate::cli::Outcome as CliOutcome;
use predgait_study::executor::CommandExecutor;
use predgait_study::runner::{self, Event, Outcome};
use predgait_study::slurm::{array_script, job_name, SlurmOptions};
use predgait_study::store::plan;
use predgait_study::study_config::{read_study, Study};
use std::path::PathBuf;

#[derive(clap::Subcommand, Debug)]
pub enum StudyCommand {
    /// Solve what is unfinished, locally, then analyse
    Run(RunArgs),
    /// Progress from the result store
    Status(StatusArgs),
    /// Write an sbatch job array (one task per solve) and submit it
    Submit(SubmitArgs),
    /// Run one array task
    Task(TaskArgs),
    /// Analysis and report from what is finished
    Collect(CollectArgs),
}

/// The study file all `study` commands take.
#[derive(clap::Args, Debug, Clone)]
pub struct StudyArg {
    /// The study: participants, models, guesses, solver settings, output folder
    #[arg(value_name = "STUDY.toml")]
    pub study: PathBuf,
}

#[derive(clap::Args, Debug, Clone)]
pub struct RunArgs {
    #[command(flatten)]
    pub study: StudyArg,
    /// Solves at a time (default: the number of cores)
    #[arg(long, value_name = "N", value_parser = crate::cli::at_least::<1>)]
    pub workers: Option<usize>,
}

#[derive(clap::Args, Debug, Clone)]
pub struct StatusArgs {
    #[command(flatten)]
    pub study: StudyArg,
    /// Print JSON (one entry per task)
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug, Clone)]
pub struct SubmitArgs {
    #[command(flatten)]
    pub study: StudyArg,
    /// Submit to Slurm (the only scheduler supported; required)
    #[arg(long)]
    pub slurm: bool,
    /// Only write OUT/slurm/array.sbatch, do not run sbatch
    #[arg(long)]
    pub no_submit: bool,
    /// Slurm partition
    #[arg(long, value_name = "P")]
    pub partition: Option<String>,
    /// Time limit per task (Slurm's --time)
    #[arg(long, value_name = "T")]
    pub time: Option<String>,
    /// CPUs per task (default 1)
    #[arg(long, value_name = "N", value_parser = crate::cli::at_least::<1>)]
    pub cpus_per_task: Option<usize>,
    /// At most K tasks at a time
    #[arg(long, value_name = "K", value_parser = crate::cli::at_least::<1>)]
    pub max_parallel: Option<usize>,
}

#[derive(clap::Args, Debug, Clone)]
pub struct TaskArgs {
    #[command(flatten)]
    pub study: StudyArg,
    /// The task's index (default: $SLURM_ARRAY_TASK_ID)
    #[arg(value_name = "ID")]
    pub id: Option<usize>,
}

#[derive(clap::Args, Debug, Clone)]
pub struct CollectArgs {
    #[command(flatten)]
    pub study: StudyArg,
}

pub fn run(command: &StudyCommand) -> Result<CliOutcome, String> {
    let done = |r: Result<(), String>| r.map(|()| CliOutcome::Done);
    match command {
        StudyCommand::Run(a) => run_cmd(a),
        StudyCommand::Status(a) => done(status_cmd(a)),
        StudyCommand::Task(a) => task_cmd(a),
        StudyCommand::Submit(a) => done(submit_cmd(a)),
        StudyCommand::Collect(a) => collect_cmd(a),
    }
}

fn load(arg: &StudyArg) -> Result<Study, String> {
    read_study(&arg.study).map_err(|e| e.to_string())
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
        Outcome::SameModel { same_as, solve } => match solve {
            Some(id) => format!("same model as {same_as}: not solved again ({id} stands for it)"),
            None => format!("same model as {same_as}: not solved ({same_as}'s other solves stand for it)"),
        },
    }
}

/// One participant's measured gait: strides per side, rejected strides, the speed and its source.
fn measured_line(p: &predgait_study::participant::Participant) -> String {
    use predgait_study::dofs::Side;
    let n = |s: Side| p.measured.used.iter().filter(|x| x.side == s).count();
    let speed = match p.measured_speed {
        Some(v) if v.speed == p.speed => format!("speed {:.3} m/s measured from the markers over {} strides", p.speed, v.strides),
        Some(v) => format!("speed {:.3} m/s (given; the markers give {:.3} m/s over {} strides)", p.speed, v.speed, v.strides),
        None => format!("speed {:.3} m/s (given)", p.speed),
    };
    format!(
        "{}: {} left + {} right strides ({} not used, see the report), {speed}",
        p.id,
        n(Side::Left),
        n(Side::Right),
        p.measured.rejected.len()
    )
}

fn run_cmd(args: &RunArgs) -> Result<CliOutcome, String> {
    let study = load(&args.study)?;
    let exec = CommandExecutor {
        time_limit: Some(std::time::Duration::from_secs_f64(study.solve_time_limit)),
        ..CommandExecutor::from_study(study.solver.as_deref())?
    };
    let workers = args.workers.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let n = plan(&study).len();
    eprintln!("study {}: {n} solves, {workers} workers, results in {}", study.name, study.out.display());
    for p in &study.participants {
        eprintln!("{}", measured_line(p));
    }
    let progress = |e: Event| match e {
        Event::Started { spec, index, total } => eprintln!("[{}/{total}] {} started", index + 1, spec.id()),
        Event::Running { spec, last_line, seconds } => eprintln!("      {} running {seconds:.0} s: {last_line}", spec.id()),
        Event::SameModel { participant, alias } => eprintln!("{participant} {}: solved once for both", alias.describe()),
        Event::Finished { spec, index, total, outcome } => {
            if *outcome != Outcome::Skipped {
                eprintln!("[{}/{total}] {} {}", index + 1, spec.id(), outcome_text(outcome));
            }
        }
    };
    let t = runner::run_local(&study, &exec, workers, &progress)?;
    eprintln!(
        "{} solved, {} already finished, {} failed, {} planned solves were the same model as another's",
        t.solved, t.skipped, t.failed, t.same_model
    );
    let outcome = collect(&study)?;
    if t.failed > 0 {
        return Err(format!("{} solves failed (see {}/failed/); re-run to retry them", t.failed, study.out.display()));
    }
    Ok(outcome)
}

fn status_cmd(args: &StatusArgs) -> Result<(), String> {
    let study = load(&args.study)?;
    let st = runner::status(&study)?;
    if args.json {
        let v: Vec<serde_json::Value> = st
            .iter()
            .enumerate()
            .map(|(i, s)| {
                serde_json::json!({"task": i, "solve": s.spec.id(), "participant": s.spec.participant, "model": s.spec.model,
                    "guess": s.spec.guess, "state": s.state, "converged": s.converged, "objective": s.objective, "note": s.note,
                    "same_model_as": s.same.as_ref().map(|a| &a.same_as), "same_model_reason": s.same.as_ref().map(|a| &a.reason),
                    "solved_as": s.solve.as_ref().filter(|_| s.same.is_some()).map(|r| r.id())})
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?);
        return Ok(());
    }
    // The counts are of the solves run; an alias's row shows the solve standing for it.
    let own: Vec<_> = st.iter().filter(|s| s.same.is_none()).collect();
    let count = |w: &str| own.iter().filter(|s| s.state == w).count();
    let conv = own.iter().filter(|s| s.converged == Some(true)).count();
    let aliases = st.len() - own.len();
    println!(
        "study {}: {} of {} solves finished ({conv} converged), {} failed, {} pending{} — {}",
        study.name,
        count("finished"),
        own.len(),
        count("failed"),
        count("pending"),
        if aliases > 0 { format!("; {aliases} more are the same model as another's") } else { String::new() },
        study.out.display()
    );
    let mut seen = Vec::new();
    for a in st.iter().filter_map(|s| s.same.as_ref().map(|a| (&s.spec.participant, a))) {
        if !seen.contains(&a) {
            println!("{} {}", a.0, a.1.describe());
            seen.push(a);
        }
    }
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
        let detail = match (&s.same, &s.solve) {
            (Some(a), Some(r)) => format!("{detail} (same model as {}: {})", a.same_as, r.id()).trim_start().to_string(),
            (Some(a), None) => format!("same model as {}: {}'s other solves stand for it", a.same_as, a.same_as),
            _ => detail,
        };
        println!("{i:4}  {:<32} {:<9} {detail}", s.spec.id(), s.state);
    }
    Ok(())
}

fn task_cmd(args: &TaskArgs) -> Result<CliOutcome, String> {
    let study = load(&args.study)?;
    let index = match args.id {
        Some(i) => i,
        None => {
            let id = std::env::var("SLURM_ARRAY_TASK_ID").map_err(|_| "missing task ID (or SLURM_ARRAY_TASK_ID)".to_string())?;
            id.parse().map_err(|_| format!("task ID: expected a non-negative integer, found '{id}'"))?
        }
    };
    let exec = CommandExecutor {
        time_limit: Some(std::time::Duration::from_secs_f64(study.solve_time_limit)),
        ..CommandExecutor::from_study(study.solver.as_deref())?
    };
    let (spec, o) = runner::run_task(&study, &exec, index)?;
    println!("task {index}: {} {}", spec.id(), outcome_text(&o));
    match o {
        Outcome::Failed(e) => Err(e),
        Outcome::Solved { converged: false, .. } => Ok(CliOutcome::NotConverged),
        _ => Ok(CliOutcome::Done),
    }
}

fn submit_cmd(args: &SubmitArgs) -> Result<(), String> {
    if !args.slurm {
        return Err("study submit: choose the scheduler with --slurm (the only one supported)".into());
    }
    let study = load(&args.study)?;
    let n = plan(&study).len();
    let exe = std::env::current_exe().map_err(|e| format!("cannot locate the predgait executable: {e}"))?;
    let dir = study.out.join("slurm");
    let o = SlurmOptions {
        job_name: job_name(&study.name),
        partition: args.partition.clone(),
        time: args.time.clone(),
        cpus_per_task: args.cpus_per_task.unwrap_or(1),
        max_parallel: args.max_parallel,
    };
    let study_file = predgait_study::study_config::absolute(&study.file);
    // Checked before anything is written.
    let text = array_script(&exe, &study_file, n, &dir, &o).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let script = dir.join("array.sbatch");
    std::fs::write(&script, text).map_err(|e| format!("{}: {e}", script.display()))?;
    println!("wrote {} ({n} array tasks)", script.display());
    if args.no_submit {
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

/// The analysis and report; NotConverged where a model of a participant has
/// no converged solve (left out of the statistics).
fn collect(study: &Study) -> Result<CliOutcome, String> {
    let a = predgait_study::analysis::analyse(study)?;
    let index = predgait_study::report::write_outputs(&a, &study.out)?;
    for p in &a.participants {
        for m in p.models.iter().filter(|m| m.curves.is_none()) {
            eprintln!("{} {}: {}", p.id, m.model, m.note.as_deref().unwrap_or("no solution"));
        }
    }
    println!("report: {}", index.display());
    let complete = a.participants.iter().all(|p| p.models.iter().all(|m| m.curves.is_some()));
    Ok(if complete { CliOutcome::Done } else { CliOutcome::NotConverged })
}

fn collect_cmd(args: &CollectArgs) -> Result<CliOutcome, String> {
    collect(&load(&args.study)?)
}
