//! `predgait evaluate`: the problem's cost terms, constraint violations and
//! per-mesh-point physics at a given trajectory (predgait's output folder or
//! a PredSim export), and for a PredSim export the comparison with PredSim's
//! own figures. The work is predgait-sim's.

use predgait_ocp::setup::SimulationSettings;
use predgait_sim::evaluate::{evaluate_trajectory, EvaluationReport, TrajectorySource};
use std::path::PathBuf;

/// The cost and physics of the problem at a given trajectory, without optimizing
#[derive(clap::Args, Debug, Clone)]
pub struct EvaluateArgs {
    /// A predgait output folder (its solution.bin and settings.toml), predgait's kinematics.mot (with speeds.sto,
    /// muscles.sto and actuators.sto beside it), or a PredSim solution exported per mesh point (summary.json,
    /// kinematics_rad.csv, muscles_*.csv, …)
    #[arg(long, value_name = "DIR|kinematics.mot")]
    pub trajectory: PathBuf,
    /// The OpenSim model (default: models/registry/gait9dof18musc.osim, or $PREDGAIT_DEFAULT_MODEL)
    #[arg(long, value_name = "MODEL.osim")]
    pub model: Option<PathBuf>,
    /// The problem's settings (default: settings.toml in DIR or beside kinematics.mot, when there is one)
    #[arg(long, value_name = "SIM.toml")]
    pub config: Option<PathBuf>,
    /// The imposed average speed (m/s; overrides the settings')
    #[arg(long, value_name = "M_PER_S", value_parser = crate::cli::walking_speed, allow_negative_numbers = true)]
    pub speed: Option<f64>,
    /// Print the whole report as JSON (cost terms, violations, every mesh point's muscles, torques and forces)
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &EvaluateArgs) -> Result<(), String> {
    let model = match &args.model {
        Some(p) => p.clone(),
        None => crate::model_cmd::default_model_path()?,
    };
    // A folder's settings, or those beside a kinematics.mot.
    let folder = if args.trajectory.is_file() { args.trajectory.parent().unwrap_or(std::path::Path::new(".")) } else { &args.trajectory };
    let own_settings = folder.join("settings.toml");
    let config = args.config.clone().or_else(|| own_settings.is_file().then_some(own_settings));
    let mut settings = match &config {
        Some(c) => predgait_sim::config::read_config(c).map_err(|e| e.to_string())?.0,
        None => SimulationSettings::default(),
    };
    if let Some(v) = args.speed {
        settings.speed = v;
    }
    let source = TrajectorySource::open(&args.trajectory).map_err(|e| e.to_string())?;
    let report = evaluate_trajectory(&model, &settings, &source).map_err(|e| e.to_string())?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?);
    } else {
        print_report(&report);
    }
    Ok(())
}

fn print_report(r: &EvaluationReport) {
    println!("{}: objective {:.6}", r.trajectory, r.evaluation.objective);
    println!("collocation points: {}", r.collocation_points);
    match &r.predsim {
        Some(c) => {
            println!("{:22} {:>16} {:>16} {:>10}", "term", "predgait", "PredSim", "diff %");
            for t in c.cost_terms.iter().chain([&c.objective]) {
                println!("{:22} {:>16.6} {:>16.6} {:>+10.4}", t.term, t.predgait, t.predsim, 100.0 * t.relative_difference);
            }
            println!("per mesh point, largest |predgait − PredSim| / |PredSim| range:");
            for q in &c.quantities {
                println!("  {:72} {:.2e} ({})", q.quantity, q.relative_to_range, q.worst_column);
            }
        }
        None => {
            for (name, v) in &r.evaluation.cost_terms {
                println!("{name:22} {v:>16.6}");
            }
        }
    }
    if r.evaluation.bound_violations.is_empty() {
        println!("every variable within its bounds");
    } else {
        println!("variables out of their bounds (largest excess):");
        for (v, amount) in &r.evaluation.bound_violations {
            println!("  {v:45} {amount:.3e}");
        }
    }
    println!("largest constraint violation by kind (scaled):");
    for (kind, v) in &r.evaluation.largest_violation_by_kind {
        println!("  {kind:45} {v:.2e}");
    }
}
