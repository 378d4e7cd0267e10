//! `predgait simulate`: a predictive simulation from a model, written to a
//! folder (summary.json, kinematics.mot, grf.mot, muscles.sto, settings.toml,
//! solution.bin). The work is predgait-sim's.

use predgait_ocp::setup::SimulationSettings;
use predgait_sim::executor::{ChildProcess, InProcess};
use predgait_sim::personalization::{apply_personalization, PersonalizationChoice};
use predgait_sim::progress::{Console, Supervised};
use predgait_sim::{Simulation, SolveSettings};
use std::path::PathBuf;

/// A predictive simulation from a model, written to a folder (summary.json,
/// kinematics.mot, grf.mot, muscles.sto, settings.toml, solution.bin).
#[derive(clap::Args, Debug, Clone)]
pub struct SimulateArgs {
    /// The OpenSim model (default: models/registry/gait9dof18musc.osim, or $PREDGAIT_DEFAULT_MODEL)
    #[arg(long, value_name = "MODEL.osim")]
    pub model: Option<PathBuf>,
    /// The simulation settings (an earlier run's settings.toml repeats it)
    #[arg(long, value_name = "SIM.toml")]
    pub config: Option<PathBuf>,
    /// The imposed average speed (m/s; overrides the settings')
    #[arg(long, value_name = "M_PER_S", value_parser = crate::cli::walking_speed, allow_negative_numbers = true)]
    pub speed: Option<f64>,
    /// Initial guess: quasi-random (default), FILE.mot, an earlier --out DIR or FILE.bin, a PredSim export DIR. Several (repeated or
    /// comma-separated) are each solved in DIR/guess-K/, the lowest-cost converged solution copied to DIR
    #[arg(long, value_name = "GUESS")]
    pub guess: Vec<String>,
    /// Mesh intervals (≥ 2; overrides the settings')
    #[arg(long, value_name = "N", value_parser = crate::cli::at_least::<2>)]
    pub mesh: Option<usize>,
    /// Output folder
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// IPOPT's iteration limit (≥ 0; overrides the settings')
    #[arg(long, value_name = "K", value_parser = crate::cli::non_negative_i32, allow_negative_numbers = true)]
    pub max_iter: Option<i32>,
    /// Guesses solved at a time (default: as many as guesses, at most the number of cores)
    #[arg(long, value_name = "J", value_parser = crate::cli::at_least::<1>)]
    pub jobs: Option<usize>,
    /// A personalization.json written by `predgait personalize` (with --variant)
    #[arg(long, value_name = "P.json", requires = "variant")]
    pub personalization: Option<PathBuf>,
    /// The personalization's model variant: GEN, W, C, G, WC, WG, CG or WCG (with --personalization)
    #[arg(long, value_name = "V", requires = "personalization")]
    pub variant: Option<String>,
    /// Less progress output
    #[arg(long)]
    pub quiet: bool,
    /// Replace the contents of a non-empty --out folder (otherwise refused)
    #[arg(long)]
    pub force: bool,
    /// Folder of fitted muscle-geometry surrogates, one file per geometry,
    /// shared with other runs (default: --out's .surrogates)
    #[arg(long, value_name = "DIR")]
    pub surrogate_cache: Option<PathBuf>,
    /// Run by a supervising predgait (ChildProcess): solve in this process,
    /// report each IPOPT iteration on standard error, leave the outcome line
    /// to the parent
    #[arg(long, hide = true)]
    pub supervised: bool,
}

pub fn run(args: &SimulateArgs) -> Result<crate::cli::Outcome, String> {
    let model = match &args.model {
        Some(p) => p.clone(),
        None => crate::model_cmd::default_model_path()?,
    };
    let (mut settings, mut solve) = match &args.config {
        Some(c) => predgait_sim::config::read_config(c).map_err(|e| e.to_string())?,
        None => (SimulationSettings::default(), SolveSettings::default()),
    };
    // clap requires --personalization and --variant together.
    let personalization = match (&args.personalization, &args.variant) {
        (Some(file), Some(variant)) => {
            apply_personalization(file, variant, &mut settings).map_err(|e| e.to_string())?;
            Some(PersonalizationChoice { file: file.clone(), variant: variant.clone() })
        }
        _ => None,
    };
    // Ranges checked by clap's value parsers (crate::cli).
    if let Some(v) = args.speed {
        settings.speed = v;
    }
    if let Some(n) = args.mesh {
        settings.mesh_intervals = n;
    }
    if let Some(k) = args.max_iter {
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
        Some(j) => j,
        None => guesses.len().min(std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)),
    };
    let interrupt = predgait_ipopt::interrupt_flag();
    let _ = ctrlc::set_handler(move || interrupt.store(true, std::sync::atomic::Ordering::SeqCst));
    let n_guesses = guesses.len();
    let sim = Simulation {
        model,
        settings,
        solve,
        guesses,
        out: args.out.clone(),
        jobs,
        personalization,
        quiet: args.quiet,
        force: args.force,
        surrogate_cache: args.surrogate_cache.clone(),
    };
    if args.supervised {
        let summary = sim.run(&InProcess, &Supervised).map_err(|e| e.to_string())?;
        return Ok(if summary.converged { crate::cli::Outcome::Done } else { crate::cli::Outcome::NotConverged });
    }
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
    Ok(if summary.converged { crate::cli::Outcome::Done } else { crate::cli::Outcome::NotConverged })
}
