//! `predgait model …`: inspect a model, evaluate it at a state, fit surrogates.

use predgait_model::dynamics::{inverse_dynamics, DynamicsData};
use predgait_model::muscle_set::MuscleSet;
use predgait_model::path::muscle_geometry;
use predgait_model::report::{default_state, eval_json, state_from_json, EvalState};
use predgait_model::Model;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

#[derive(clap::Subcommand, Debug)]
pub enum ModelCommand {
    /// Bodies, joints, coordinates, muscles and forces of a model
    Inspect(InspectArgs),
    /// Inverse dynamics, muscle geometry and physics, contact and passive forces at a state
    Eval(EvalArgs),
    /// Fit polynomial surrogates of the muscle paths and report their validation error
    Surrogates(SurrogatesArgs),
}

/// The model argument all `model` commands share.
#[derive(clap::Args, Debug, Clone)]
pub struct ModelArg {
    /// The OpenSim model (default: models/registry/gait9dof18musc.osim, or $PREDGAIT_DEFAULT_MODEL)
    #[arg(value_name = "MODEL.osim")]
    pub model: Option<PathBuf>,
}

#[derive(clap::Args, Debug, Clone)]
pub struct InspectArgs {
    #[command(flatten)]
    pub model: ModelArg,
    /// Print JSON (the CLI contract) instead of a table
    #[arg(long)]
    pub json: bool,
}

/// Passive limit torques added to the model's forces.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitTorques {
    /// PredSim's exponential limit torques (damping 0.1 N·m·s/rad)
    Predsim,
    /// Only the model's own forces
    None,
}

#[derive(clap::Args, Debug, Clone)]
pub struct EvalArgs {
    #[command(flatten)]
    pub model: ModelArg,
    /// The state (JSON: q, qdot, qddot, activation, … by name); missing entries take OpenSim's default state
    #[arg(long, value_name = "STATE.json")]
    pub state: Option<PathBuf>,
    /// Passive limit torques to add
    #[arg(long, value_enum, value_name = "KIND", default_value_t = LimitTorques::None)]
    pub limit_torques: LimitTorques,
    /// Print JSON (the CLI contract) instead of a table
    #[arg(long)]
    pub json: bool,
}

/// A coordinate's sampling range, `NAME=LO:HI`.
#[derive(Debug, Clone, PartialEq)]
pub struct CoordinateRange {
    pub name: String,
    pub range: [f64; 2],
}

fn coordinate_range(item: &str) -> Result<CoordinateRange, String> {
    let parse = || -> Option<CoordinateRange> {
        let (name, r) = item.split_once('=')?;
        let (lo, hi) = r.split_once(':')?;
        let (lo, hi) = (lo.trim().parse::<f64>().ok()?, hi.trim().parse::<f64>().ok()?);
        (lo.is_finite() && hi.is_finite() && lo < hi).then(|| CoordinateRange { name: name.trim().to_string(), range: [lo, hi] })
    };
    parse().ok_or_else(|| "expected NAME=LO:HI with LO < HI".to_string())
}

#[derive(clap::Args, Debug, Clone)]
pub struct SurrogatesArgs {
    #[command(flatten)]
    pub model: ModelArg,
    /// RMS tolerance on MTU lengths and moment arms (m)
    #[arg(long, value_name = "M", default_value_t = 1e-3, value_parser = crate::cli::positive_number, allow_negative_numbers = true)]
    pub tolerance: f64,
    /// Samples per polynomial term (≥ 3)
    #[arg(long, value_name = "N", value_parser = crate::cli::at_least::<3>)]
    pub samples: Option<usize>,
    /// Sampling range of coordinates (rad or m), instead of their model ranges; comma-separated or repeated
    #[arg(long, value_name = "NAME=LO:HI", value_delimiter = ',', value_parser = coordinate_range, allow_negative_numbers = true)]
    pub range: Vec<CoordinateRange>,
    /// Print JSON instead of the report
    #[arg(long)]
    pub json: bool,
}

pub fn run(command: &ModelCommand) -> Result<(), String> {
    match command {
        ModelCommand::Inspect(a) => inspect(a),
        ModelCommand::Eval(a) => eval(a),
        ModelCommand::Surrogates(a) => surrogates(a),
    }
}

/// The registry-shipped default model.
pub fn default_model_path() -> Result<PathBuf, String> {
    if let Ok(p) = std::env::var("PREDGAIT_DEFAULT_MODEL") {
        return Ok(PathBuf::from(p));
    }
    let candidates = [
        PathBuf::from("models/registry/gait9dof18musc.osim"),
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/registry/gait9dof18musc.osim")),
    ];
    candidates
        .into_iter()
        .find(|p| p.exists())
        .ok_or_else(|| "default model gait9dof18musc.osim not found: run scripts/fetch-models.sh (or pass MODEL.osim)".to_string())
}

fn model_from(arg: &ModelArg) -> Result<(Model, PathBuf), String> {
    let path = match &arg.model {
        Some(p) => p.clone(),
        None => default_model_path()?,
    };
    let model = predgait_model::load_model(&path)?;
    Ok((model, path))
}

fn print_json(v: &Value) -> Result<(), String> {
    println!("{}", serde_json::to_string_pretty(v).map_err(|e| e.to_string())?);
    Ok(())
}

fn inspect(args: &InspectArgs) -> Result<(), String> {
    let (model, path) = model_from(&args.model)?;
    if args.json {
        return print_json(&predgait_model::report::inspect_json(&model, &path));
    }
    println!("model '{}' ({}), total mass {:.3} kg", model.name, path.display(), model.mass());
    println!(
        "{} bodies, {} joints, {} coordinates, {} muscles, {} forces",
        model.bodies.len() - 1,
        model.joints.len(),
        model.n_coordinates(),
        model.muscles.len(),
        model.source.forces.len()
    );
    println!("\ncoordinates:");
    for c in &model.coordinates {
        println!(
            "  {:<24} default {:>9.4}  range [{:>9.4}, {:>9.4}]{}",
            c.name,
            c.default_value,
            c.range[0],
            c.range[1],
            if c.locked { "  locked" } else { "" }
        );
    }
    println!("\nmuscles:");
    for m in &model.muscles {
        println!(
            "  {:<20} {:<30} Fmax {:>7.1} N  lopt {:.4} m  lslack {:.4} m  spans {}",
            m.name,
            m.class.class_name(),
            m.max_isometric_force,
            m.optimal_fiber_length,
            m.tendon_slack_length,
            m.spanned_coordinates.iter().map(|&c| model.coordinates[c].name.as_str()).collect::<Vec<_>>().join(",")
        );
    }
    Ok(())
}

/// The state of `--state STATE.json` (contract in README.md), or OpenSim's
/// default state.
fn read_state(model: &Model, muscles: &MuscleSet, path: &Path) -> Result<EvalState, String> {
    let file = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{file}: {e}"))?;
    let v: Value = serde_json::from_str(&text).map_err(|e| format!("{file}: invalid JSON: {e}"))?;
    state_from_json(model, muscles, &v, &file.to_string())
}

fn eval(args: &EvalArgs) -> Result<(), String> {
    let (model, _path) = model_from(&args.model)?;
    let muscles = MuscleSet::new(&model);
    let st = match &args.state {
        Some(p) => read_state(&model, &muscles, p)?,
        None => default_state(&model, &muscles),
    };
    if args.json {
        return print_json(&eval_json(&model, &st, args.limit_torques == LimitTorques::Predsim)?);
    }
    let (q, qd, qdd) = (&st.q, &st.qdot, &st.qddot);
    let mut dd = DynamicsData::<f64>::new(&model);
    let mut tau = vec![0.0; model.n_coordinates()];
    inverse_dynamics(&model, q, qd, qdd, &mut dd, &mut tau);
    let geo = muscle_geometry(&model, q, qd);
    println!("inverse dynamics (multibody only, gravity included):");
    for (c, t) in model.coordinates.iter().zip(&tau) {
        println!("  {:<24} {:>12.5} {}", c.name, t, if c.motion_type == predgait_osim::MotionType::Translational { "N" } else { "N·m" });
    }
    println!("\nmuscle–tendon units:");
    for (k, m) in model.muscles.iter().enumerate() {
        let arms: Vec<String> = geo.moment_arms[k].iter().map(|&(c, r)| format!("{} {:+.4}", model.coordinates[c].name, r)).collect();
        println!(
            "  {:<20} length {:.5} m  speed {:+.5} m/s  moment arms (m): {}",
            m.name,
            geo.length[k],
            geo.lengthening_speed[k],
            arms.join(", ")
        );
    }
    Ok(())
}

fn surrogates(args: &SurrogatesArgs) -> Result<(), String> {
    let (model, _path) = model_from(&args.model)?;
    let tolerance = args.tolerance;
    let mut opts = predgait_model::muscle_surrogate::SurrogateOptions { tolerance, ..Default::default() };
    if let Some(n) = args.samples {
        opts.samples_per_term = n;
    }
    for r in &args.range {
        if model.coordinate(&r.name).is_none() {
            return Err(format!("--range: unknown coordinate '{}'", r.name));
        }
        opts.ranges.push((r.name.clone(), r.range));
    }
    let set = predgait_model::muscle_surrogate::fit_model_surrogates(&model, &opts).map_err(|e| e.to_string())?;
    if args.json {
        let rows: Vec<Value> = set
            .muscles
            .iter()
            .map(|r| {
                json!({"muscle": r.muscle, "coordinates": r.coordinates, "order": r.quality.order, "n_terms": r.n_terms,
                       "length_rms": r.quality.length_rms, "length_max": r.quality.length_max,
                       "moment_arm_rms": r.quality.moment_arm_rms, "moment_arm_max": r.quality.moment_arm_max,
                       "tolerance_reached": r.tolerance_reached})
            })
            .collect();
        return print_json(&json!({"tolerance": tolerance, "sampling": set.sampling_description, "muscles": rows}));
    }
    println!("{}", set.report());
    Ok(())
}
