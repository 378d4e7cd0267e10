//! `predgait model …`: inspect a model, evaluate it at a state, fit surrogates.

use predgait_model::dynamics::{inverse_dynamics, DynamicsData};
use predgait_model::force_elements::ForceElements;
use predgait_model::kinematics::{forward_kinematics, KinematicsData, Stage};
use predgait_model::muscle_set::MuscleSet;
use predgait_model::path::muscle_geometry;
use predgait_model::Model;
use serde_json::{json, Map, Value};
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
    let coordinates: Vec<Value> = model
        .coordinates
        .iter()
        .map(|c| {
            json!({"name": c.name, "default": c.default_value, "range": [c.range[0], c.range[1]],
                   "motion_type": format!("{:?}", c.motion_type).to_lowercase(), "locked": c.locked, "clamped": c.clamped,
                   "joint": model.joints[c.joint].name})
        })
        .collect();
    let bodies: Vec<Value> = model
        .bodies
        .iter()
        .skip(1)
        .map(|b| {
            let j = &model.joints[b.joint.expect("body has a joint")];
            let i = b.inertia;
            json!({"name": b.name, "mass": b.mass, "mass_center": b.mass_center,
                   "inertia": [i[0][0], i[1][1], i[2][2], i[0][1], i[0][2], i[1][2]],
                   "joint": j.name, "joint_class": j.class, "parent": model.bodies[j.parent].name})
        })
        .collect();
    let muscles: Vec<Value> = model
        .muscles
        .iter()
        .map(|m| {
            json!({"name": m.name, "class": m.class.class_name(), "max_isometric_force": m.max_isometric_force,
                   "optimal_fiber_length": m.optimal_fiber_length, "tendon_slack_length": m.tendon_slack_length,
                   "pennation_angle_at_optimal": m.pennation_angle_at_optimal,
                   "spanned_coordinates": m.spanned_coordinates.iter().map(|&c| model.coordinates[c].name.clone()).collect::<Vec<_>>()})
        })
        .collect();
    let forces: Vec<Value> = model.source.forces.iter().map(|f| json!({"name": f.name(), "class": f.class_name()})).collect();
    if args.json {
        return print_json(&json!({"name": model.name, "file": path.display().to_string(), "mass": model.mass(),
            "coordinates": coordinates, "bodies": bodies, "muscles": muscles, "forces": forces}));
    }
    println!("model '{}' ({}), total mass {:.3} kg", model.name, path.display(), model.mass());
    println!(
        "{} bodies, {} joints, {} coordinates, {} muscles, {} forces",
        model.bodies.len() - 1,
        model.joints.len(),
        model.n_coordinates(),
        model.muscles.len(),
        forces.len()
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

/// A state from STATE.json (contract in README.md). Missing entries take
/// OpenSim's default-state values: coordinates their default value, speeds
/// and accelerations 0, activation the muscle's default_activation,
/// normalized tendon force its default (0.5), its derivative 0, excitation
/// equal to activation, actuator activation 0.
struct EvalState {
    q: Vec<f64>,
    qdot: Vec<f64>,
    qddot: Vec<f64>,
    activation: Vec<f64>,
    norm_tendon_force: Vec<f64>,
    norm_tendon_force_dot: Vec<f64>,
    excitation: Vec<Option<f64>>,
    actuator_activation: Vec<(String, f64)>,
}

fn default_state(model: &Model, muscles: &MuscleSet) -> EvalState {
    let n = model.n_coordinates();
    let nm = model.muscles.len();
    EvalState {
        q: model.default_q(),
        qdot: vec![0.0; n],
        qddot: vec![0.0; n],
        activation: muscles.default_activation.clone(),
        norm_tendon_force: muscles.default_normalized_tendon_force.clone(),
        norm_tendon_force_dot: vec![0.0; nm],
        excitation: vec![None; nm],
        actuator_activation: Vec::new(),
    }
}

fn read_state(model: &Model, muscles: &MuscleSet, path: &Path) -> Result<EvalState, String> {
    let file = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{file}: {e}"))?;
    let v: Value = serde_json::from_str(&text).map_err(|e| format!("{file}: invalid JSON: {e}"))?;
    let obj = v.as_object().ok_or_else(|| format!("{file}: expected a JSON object"))?;
    let mut st = default_state(model, muscles);
    let actuators: Vec<&str> = model.source.forces.iter().filter(|f| f.class_name().contains("Actuator")).map(|f| f.name()).collect();
    const KEYS: [&str; 8] = [
        "q",
        "qdot",
        "qddot",
        "activation",
        "normalized_tendon_force",
        "normalized_tendon_force_derivative",
        "excitation",
        "actuator_activation",
    ];
    for (key, val) in obj {
        if !KEYS.contains(&key.as_str()) {
            return Err(format!("{file}: unknown key '{key}' (accepted: {})", KEYS.join(", ")));
        }
        let map = val.as_object().ok_or_else(|| format!("{file}: '{key}' must be an object of name: value"))?;
        for (name, x) in map {
            let x = x.as_f64().ok_or_else(|| format!("{file}: {key}.{name}: expected a number, found {x}"))?;
            let coord = || model.coordinate(name).ok_or_else(|| format!("{file}: {key}: unknown coordinate '{name}'"));
            let muscle = || model.muscle(name).ok_or_else(|| format!("{file}: {key}: unknown muscle '{name}'"));
            let in_range = |lo: f64, hi: f64| -> Result<f64, String> {
                if (lo..=hi).contains(&x) {
                    Ok(x)
                } else {
                    Err(format!("{file}: {key}.{name} = {x} is outside [{lo}, {hi}]"))
                }
            };
            match key.as_str() {
                "q" => st.q[coord()?] = x,
                "qdot" => st.qdot[coord()?] = x,
                "qddot" => st.qddot[coord()?] = x,
                "activation" => st.activation[muscle()?] = in_range(0.0, 1.0)?,
                "normalized_tendon_force" => st.norm_tendon_force[muscle()?] = in_range(0.0, 5.0)?,
                "normalized_tendon_force_derivative" => st.norm_tendon_force_dot[muscle()?] = x,
                "excitation" => st.excitation[muscle()?] = Some(in_range(0.0, 1.0)?),
                "actuator_activation" => {
                    if !actuators.contains(&name.as_str()) {
                        return Err(format!("{file}: actuator_activation: unknown actuator '{name}'"));
                    }
                    st.actuator_activation.push((name.clone(), x));
                }
                _ => unreachable!("keys are checked above"),
            }
        }
    }
    Ok(st)
}

fn eval(args: &EvalArgs) -> Result<(), String> {
    let (model, _path) = model_from(&args.model)?;
    let muscles = MuscleSet::new(&model);
    let st = match &args.state {
        Some(p) => read_state(&model, &muscles, p)?,
        None => default_state(&model, &muscles),
    };
    let (q, qd, qdd) = (&st.q, &st.qdot, &st.qddot);
    let mut dd = DynamicsData::<f64>::new(&model);
    let mut tau = vec![0.0; model.n_coordinates()];
    inverse_dynamics(&model, q, qd, qdd, &mut dd, &mut tau);
    let mut kin = KinematicsData::<f64>::new(&model);
    forward_kinematics(&model, q, qd, &[], Stage::Velocity, &mut kin);
    let geo = muscle_geometry(&model, q, qd);
    let mut forces = ForceElements::from_model(&model).map_err(|e| e.to_string())?;
    match args.limit_torques {
        LimitTorques::None => {}
        LimitTorques::Predsim => forces.add_predsim_limit_torques(&model, 0.1),
    }
    let mut contact = Map::new();
    for (i, c) in forces.contacts.iter().enumerate() {
        let cf = forces.contact_force(i, &kin);
        contact
            .insert(c.name.clone(), json!({"force": cf.force_on_sphere.0, "point": cf.point.0, "body": model.bodies[c.sphere_body].name}));
    }
    let mut passive = Map::new();
    for i in 0..forces.passive.len() {
        let name = &model.coordinates[forces.passive[i].coordinate].name;
        let t = forces.passive_torque(i, q, qd) + passive.get(name).and_then(|v: &Value| v.as_f64()).unwrap_or(0.0);
        passive.insert(name.clone(), json!(t));
    }
    let mut actuators = Map::new();
    for a in &forces.actuators {
        let x = st.actuator_activation.iter().find(|(n, _)| *n == a.name).map(|x| x.1).unwrap_or(0.0);
        let t = match &a.kind {
            predgait_model::force_elements::ActuatorKind::Coordinate(c) => c.generalized_force(x),
            predgait_model::force_elements::ActuatorKind::Activation(c) => c.generalized_force(x),
        };
        actuators.insert(a.name.clone(), json!({"coordinate": model.coordinates[a.coordinate].name, "generalized_force": t}));
    }
    let mut total_metabolic = predgait_model::metabolics::basal_rate(&muscles.metabolics, model.mass());
    let evals: Vec<_> = (0..model.muscles.len())
        .map(|k| {
            let a = st.activation[k];
            let e = st.excitation[k].unwrap_or(a);
            let ev =
                muscles.evaluate(k, a, st.norm_tendon_force[k], st.norm_tendon_force_dot[k], e, geo.length[k], geo.lengthening_speed[k]);
            total_metabolic += ev.metabolic.total;
            ev
        })
        .collect();

    let mut gf = Map::new();
    for (c, t) in model.coordinates.iter().zip(&tau) {
        gf.insert(c.name.clone(), json!(t));
    }
    let mut muscles = Map::new();
    for (k, m) in model.muscles.iter().enumerate() {
        let mut arms = Map::new();
        for &(c, r) in &geo.moment_arms[k] {
            arms.insert(model.coordinates[c].name.clone(), json!(r));
        }
        let o = &evals[k].mtu;
        muscles.insert(
            m.name.clone(),
            json!({"length": geo.length[k], "lengthening_speed": geo.lengthening_speed[k], "moment_arms": arms,
                   "tendon_force": o.tendon_force, "fiber_length": o.fiber_length, "fiber_velocity": o.fiber_velocity,
                   "active_fiber_force": o.active_fiber_force, "passive_fiber_force": o.passive_fiber_force,
                   "equilibrium_residual": o.equilibrium_residual, "metabolic_rate": evals[k].metabolic.total,
                   "activation_derivative": evals[k].activation_derivative}),
        );
    }
    let mut bodies = Map::new();
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        let x = &kin.x_ground[b];
        bodies.insert(
            body.name.clone(),
            json!({"position": x.translation.0, "rotation": x.rotation.0,
            "linear_velocity": kin.linear_velocity[b].0, "angular_velocity": kin.angular_velocity[b].0}),
        );
    }
    if args.json {
        return print_json(
            &json!({"generalized_forces": gf, "muscles": muscles, "bodies": bodies, "total_metabolic_rate": total_metabolic,
            "contact_forces": contact, "passive_torques": passive, "actuators": actuators}),
        );
    }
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
