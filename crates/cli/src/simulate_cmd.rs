//! `predgait simulate`: a predictive simulation from a model, written to a
//! folder (summary.json, kinematics.mot, grf.mot, muscles.sto, settings.toml,
//! solution.bin). The work is predgait-sim's.

use predgait_ocp::setup::SimulationSettings;
use predgait_sim::executor::ChildProcess;
use predgait_sim::personalization::{apply_personalization, PersonalizationChoice};
use predgait_sim::progress::Console;
use predgait_sim::{Simulation, SolveSettings};
use std::path::PathBuf;

/// Solve a predictive simulation (direct collocation, IPOPT).
#[derive(clap::Args, Debug, Clone)]
pub struct SimulateArgs {
    /// The model (default: the registry-shipped gait9dof18musc).
    #[arg(long, value_name = "MODEL.osim")]
    pub model: Option<PathBuf>,
    /// Settings (SIM.toml; see examples/).
    #[arg(long, value_name = "SIM.toml")]
    pub config: Option<PathBuf>,
    /// Imposed average speed (m/s), over the config's.
    #[arg(long, value_name = "M_PER_S")]
    pub speed: Option<f64>,
    /// Initial guess: quasi-random, a motion file (.mot/.sto), or an earlier
    /// solution (solution.bin or its folder). Repeat it, or give a
    /// comma-separated list, to solve several: each in DIR/guess-K/, the
    /// lowest-cost converged solution copied to DIR.
    #[arg(long, value_name = "GUESS")]
    pub guess: Vec<String>,
    /// Mesh intervals, over the config's.
    #[arg(long, value_name = "N")]
    pub mesh: Option<usize>,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// IPOPT's iteration limit, over the config's.
    #[arg(long, value_name = "K")]
    pub max_iter: Option<i32>,
    /// Guesses solved at a time (default: as many as guesses, at most the cores).
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
    /// personalization.json from `predgait personalize`.
    #[arg(long, value_name = "P.json", requires = "variant")]
    pub personalization: Option<PathBuf>,
    /// The variant of the personalization to apply: GEN, W, C, G, WC, WG, CG or WCG.
    #[arg(long, value_name = "V", requires = "personalization")]
    pub variant: Option<String>,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(args: &SimulateArgs) -> Result<(), String> {
    let model = match &args.model {
        Some(p) => p.clone(),
        None => crate::model_cmd::default_model_path()?,
    };
    let (mut settings, mut solve) = match &args.config {
        Some(c) => predgait_sim::config::read_config(c).map_err(|e| e.to_string())?,
        None => (SimulationSettings::default(), SolveSettings::default()),
    };
    let personalization = match (&args.personalization, &args.variant) {
        (Some(file), Some(variant)) => {
            apply_personalization(file, variant, &mut settings).map_err(|e| e.to_string())?;
            Some(PersonalizationChoice { file: file.clone(), variant: variant.clone() })
        }
        (Some(_), None) => return Err("--personalization needs --variant GEN|W|C|G|WC|WG|CG|WCG".into()),
        (None, Some(_)) => return Err("--variant needs --personalization FILE".into()),
        (None, None) => None,
    };
    if let Some(v) = args.speed {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("--speed: expected a positive number (m/s), found '{v}'"));
        }
        settings.speed = v;
    }
    if let Some(n) = args.mesh {
        if n < 2 {
            return Err(format!("--mesh: expected an integer ≥ 2, found '{n}'"));
        }
        settings.mesh_intervals = n;
    }
    if let Some(k) = args.max_iter {
        if k < 0 {
            return Err(format!("--max-iter: expected a non-negative integer, found '{k}'"));
        }
        solve.max_iter = k;
    }
    // Several guesses: --guess repeated or comma-separated.
    let mut guesses: Vec<String> = args.guess.iter().flat_map(|g| g.split(',')).map(|g| g.trim().to_string()).collect();
    if guesses.is_empty() {
        guesses.push("quasi-random".into());
    }
    if guesses.iter().any(String::is_empty) {
        return Err(format!("--guess: empty entry in '{}'", args.guess.join(",")));
    }
    let jobs = match args.jobs {
        Some(0) => return Err("--jobs: expected an integer ≥ 1, found '0'".into()),
        Some(j) => j,
        None => guesses.len().min(std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)),
    };
    let interrupt = predgait_ipopt::interrupt_flag();
    let _ = ctrlc::set_handler(move || interrupt.store(true, std::sync::atomic::Ordering::SeqCst));
    let n_guesses = guesses.len();
    let sim = Simulation { model, settings, solve, guesses, out: args.out.clone(), jobs, personalization, quiet: args.quiet };
    let summary = sim.run(&ChildProcess::current().map_err(|e| e.to_string())?, &Console).map_err(|e| e.to_string())?;
    if let Some(g) = &summary.selected_guess {
        let k = sim.guesses.iter().position(|x| x == g).map_or(0, |i| i + 1);
        println!("selected guess {k} ({g}) of {n_guesses}");
    }
    println!(
        "{}: {} after {} iterations, objective {:.4}, {:.1} s; results in {}",
        sim.model.display(),
        summary.status,
        summary.iterations,
        summary.objective,
        summary.solve_seconds,
        sim.out.display()
    );
    Ok(())
}

/// `predgait simulate ARGS` parsed (the whole CLI moves to clap next).
pub fn parse(argv: &[String]) -> Result<SimulateArgs, String> {
    #[derive(clap::Parser)]
    #[command(name = "predgait simulate")]
    struct Cli {
        #[command(flatten)]
        args: SimulateArgs,
    }
    use clap::Parser;
    Cli::try_parse_from(std::iter::once("predgait simulate".to_string()).chain(argv.iter().cloned()))
        .map(|c| c.args)
        .map_err(|e| e.to_string())
}
