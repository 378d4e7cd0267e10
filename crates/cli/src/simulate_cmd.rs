//! `predgait simulate`: a predictive simulation from a model, written to a
//! folder (summary.json, kinematics.mot, grf.mot, muscles.sto, settings.toml).

use predgait_ocp::bounds::{CoordinateBounds, CoordinateBoundsSource};
use predgait_ocp::results::{cost_of_transport, cost_terms, stance_percent, trajectories, write_trajectories};
use predgait_ocp::setup::{build_with_guess, DistanceSpec, Guess, SimulationSettings};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    #[arg(long, value_name = "M_PER_S", value_parser = crate::cli::positive_number, allow_negative_numbers = true)]
    pub speed: Option<f64>,
    /// Initial guess: quasi-random (default), FILE.mot, an earlier --out DIR or FILE.bin. Several (repeated or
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
}

/// IPOPT settings of a run.
#[derive(Clone)]
struct IpoptSettings {
    tol: f64,
    /// IPOPT's constr_viol_tol (its default 1e-4; PredSim sets 1e-6).
    constr_viol_tol: Option<f64>,
    max_iter: i32,
    mu_strategy: String,
    /// Any other IPOPT option, `[ipopt.options]` name = value.
    options: Vec<(String, predgait_ipopt::OptionValue)>,
    /// Exact Hessian of the Lagrangian (true) or IPOPT's limited-memory
    /// approximation (false, the default as in PredSim).
    exact_hessian: bool,
    /// Write IPOPT's own log (print level 5) to DIR/ipopt.log.
    log: bool,
    /// With the exact Hessian, start each iteration's inertia correction
    /// from the previous one (`SolverOptions::carry_inertia_correction`).
    carry_inertia_correction: bool,
    /// Scale the objective as IPOPT's gradient-based scaling would scale
    /// PredSim's form of it (`objective_scaling = "predsim"`), instead of
    /// leaving IPOPT to scale predgait's form (`"ipopt"`).
    predsim_objective_scaling: bool,
    /// Coarser meshes solved first, each from the previous solution (the
    /// first from the guess), the problem's mesh last from the finest.
    mesh_continuation: Vec<usize>,
    /// The coarse stages' Hessian: one for all, or one per stage (empty:
    /// as `exact_hessian`).
    coarse_exact_hessian: Vec<bool>,
    /// The coarse stages' tolerance (None: `tol`).
    coarse_tol: Option<f64>,
    /// IPOPT options of the coarse stages only, over `options`
    /// (`[ipopt.mesh_continuation_options]`): one value for every stage, or
    /// one per stage.
    coarse_options: Vec<(String, Vec<predgait_ipopt::OptionValue>)>,
}

impl Default for IpoptSettings {
    /// `predgait simulate`'s defaults (PredSim's tol 1e-4, adaptive mu).
    fn default() -> Self {
        IpoptSettings {
            tol: 1e-4,
            constr_viol_tol: None,
            max_iter: 3000,
            mu_strategy: "adaptive".into(),
            options: Vec::new(),
            exact_hessian: false,
            log: false,
            carry_inertia_correction: false,
            predsim_objective_scaling: false,
            mesh_continuation: Vec::new(),
            coarse_exact_hessian: Vec::new(),
            coarse_tol: None,
            coarse_options: Vec::new(),
        }
    }
}

/// `hessian = "exact" | "limited-memory"` as `exact_hessian`.
fn hessian_kind(v: &toml::Value, key: &str, file: &str) -> Result<bool, String> {
    match v.as_str() {
        Some("exact") => Ok(true),
        Some("limited-memory") => Ok(false),
        _ => Err(format!("{file}: {key}: expected \"exact\" or \"limited-memory\", found {v}")),
    }
}

fn num(v: &toml::Value, key: &str, file: &str) -> Result<f64, String> {
    v.as_float()
        .or_else(|| v.as_integer().map(|i| i as f64))
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("{file}: {key}: expected a number, found {v}"))
}

fn pair(v: &toml::Value, key: &str, file: &str) -> Result<[f64; 2], String> {
    let a = v.as_array().filter(|a| a.len() == 2).ok_or_else(|| format!("{file}: {key}: expected [lower, upper]"))?;
    let p = [num(&a[0], key, file)?, num(&a[1], key, file)?];
    if p[0] > p[1] {
        return Err(format!("{file}: {key}: lower bound {} exceeds upper bound {}", p[0], p[1]));
    }
    Ok(p)
}

/// Read SIM.toml into the settings (unknown keys are errors).
fn read_config(path: &Path, s: &mut SimulationSettings, ip: &mut IpoptSettings) -> Result<(), String> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{file}: {e}"))?;
    let doc: toml::Table = text.parse().map_err(|e| format!("{file}: invalid TOML: {e}"))?;
    let mut bound_overrides = Vec::new();
    let mut distances = Vec::new();
    let mut body_height = None;
    let mut tension_overrides: Vec<(String, f64)> = Vec::new();
    let mut twitch_overrides: Vec<(String, f64)> = Vec::new();
    for (section, table) in &doc {
        if section == "distance" {
            distances = read_distances(table, &file)?;
            continue;
        }
        if section == "coordinate_bounds" {
            bound_overrides = read_coordinate_bounds(table, &file)?;
            continue;
        }
        if section == "specific_tensions" {
            // Muscle name = σ in MPa (PredSim's unit).
            tension_overrides = name_values(table, "specific_tensions", &file)?;
            if let Some((m, v)) = tension_overrides.iter().find(|(_, v)| *v <= 0.0) {
                return Err(format!("{file}: specific_tensions.{m}: expected a positive specific tension (MPa), found {v}"));
            }
            continue;
        }
        if section == "slow_twitch_ratios" {
            twitch_overrides = name_values(table, "slow_twitch_ratios", &file)?;
            if let Some((m, v)) = twitch_overrides.iter().find(|(_, v)| !(0.0..=1.0).contains(v)) {
                return Err(format!("{file}: slow_twitch_ratios.{m}: expected a slow-twitch fibre ratio in [0, 1], found {v}"));
            }
            continue;
        }
        let t = table.as_table().ok_or_else(|| format!("{file}: [{section}] must be a table"))?;
        for (key, v) in t {
            let k = format!("{section}.{key}");
            match (section.as_str(), key.as_str()) {
                ("simulation", "gait_cycle") => {
                    s.half_cycle = match v.as_str() {
                        Some("full") => false,
                        Some("half") => true,
                        _ => return Err(format!("{file}: {k}: expected \"full\" or \"half\", found {v}")),
                    }
                }
                ("simulation", "mesh_intervals") => {
                    s.mesh_intervals =
                        v.as_integer().filter(|n| *n >= 2).ok_or_else(|| format!("{file}: {k}: expected an integer ≥ 2, found {v}"))?
                            as usize
                }
                ("simulation", "speed") => {
                    s.speed = Some(num(v, &k, &file)?)
                        .filter(|x| *x > 0.0)
                        .ok_or_else(|| format!("{file}: {k}: expected a positive speed (m/s), found {v}"))?
                }
                ("simulation", "final_time_bounds") => s.final_time_bounds = pair(v, &k, &file)?,
                ("simulation", "activation_bounds") => s.activation_bounds = pair(v, &k, &file)?,
                ("simulation", "velocity_bound_factor") => s.velocity_bound_factor = num(v, &k, &file)?,
                ("simulation", "acceleration_bound_factor") => s.acceleration_bound_factor = num(v, &k, &file)?,
                ("simulation", "pelvis_height_factors") => s.pelvis_height_factors = pair(v, &k, &file)?,
                ("simulation", "pelvis_height_bounds") => s.pelvis_height_bounds = Some(pair(v, &k, &file)?),
                ("simulation", "body_height") => {
                    let h = num(v, &k, &file)?;
                    if h <= 0.0 {
                        return Err(format!("{file}: {k}: expected a positive height (m), found {v}"));
                    }
                    body_height = Some(h)
                }
                ("simulation", "joint_damping") => s.joint_damping = num(v, &k, &file)?,
                ("simulation", "coordinate_damping") => s.coordinate_damping = name_values(v, &k, &file)?,
                ("simulation", "coordinate_stiffness") => s.coordinate_stiffness = name_values(v, &k, &file)?,
                ("simulation", "remove_muscles") => s.removed_muscles = names(v, "muscle", &k, &file)?,
                ("simulation", "arm_base_joints") => s.arm_base_joints = Some(names(v, "joint", &k, &file)?),
                ("simulation", "coordinate_bounds") => {
                    let name = v.as_str().ok_or_else(|| format!("{file}: {k}: expected \"predsim\", \"model\" or a CSV file"))?;
                    s.coordinate_bounds = match CoordinateBoundsSource::parse(name) {
                        Some(src) => src.rows(),
                        None => read_table_file(path, name, &k, predgait_ocp::bounds::read_csv)?,
                    }
                }
                ("simulation", "predsim_limit_torques") => {
                    s.predsim_limit_torques = v.as_bool().ok_or_else(|| format!("{file}: {k}: expected true or false"))?
                }
                ("simulation", "tendon_stiffness") => s.tendon_stiffness = Some(num(v, &k, &file)?),
                ("simulation", "activation_dynamics_smoothing") => s.activation_dynamics_smoothing = num(v, &k, &file)?,
                ("simulation", "metabolic_smoothing") => s.metabolic_smoothing = num(v, &k, &file)?,
                ("simulation", "metabolic_model") => {
                    let name = v.as_str().ok_or_else(|| format!("{file}: {k}: expected \"predsim\" or \"opensim\""))?;
                    s.metabolic_model = predgait_ocp::setup::MetabolicModel::parse(name)
                        .ok_or_else(|| format!("{file}: {k}: unknown metabolic model \"{name}\" (expected \"predsim\" or \"opensim\")"))?
                }
                ("simulation", "guess_final_time") => s.guess_final_time = Some(num(v, &k, &file)?),
                ("simulation", "guess_pelvis_height") => {
                    let h = num(v, &k, &file)?;
                    if h <= 0.0 {
                        return Err(format!("{file}: {k}: the pelvis height must be positive (m), found {h}"));
                    }
                    s.guess_pelvis_height = Some(h);
                }
                ("simulation", "specific_tension") => s.specific_tension = num(v, &k, &file)?,
                ("simulation", "specific_tensions") => {
                    s.specific_tensions =
                        muscle_table(v, path, &k, &file, predgait_ocp::specific_tension::predsim_specific_tensions, |t, f| {
                            predgait_ocp::specific_tension::read_specific_tensions_csv(t, f)
                        })?
                }
                ("simulation", "slow_twitch_ratios") => {
                    s.slow_twitch_ratios =
                        muscle_table(v, path, &k, &file, predgait_ocp::slow_twitch::predsim_slow_twitch_ratios, |t, f| {
                            predgait_ocp::slow_twitch::read_slow_twitch_csv(t, f)
                        })?
                }
                ("simulation", "tendon_stiffness_scale") => {
                    let t = v.as_table().ok_or_else(|| format!("{file}: {k}: expected a table of muscle-name prefix = factor"))?;
                    s.tendon_stiffness_scale = t.iter().map(|(m, f)| Ok((m.clone(), num(f, &k, &file)?))).collect::<Result<_, String>>()?;
                }
                ("contact", "stiffness") => s.contact.stiffness = Some(num(v, &k, &file)?),
                ("contact", "dissipation") => s.contact.dissipation = Some(num(v, &k, &file)?),
                ("contact", "static_friction") => s.contact.static_friction = Some(num(v, &k, &file)?),
                ("contact", "dynamic_friction") => s.contact.dynamic_friction = Some(num(v, &k, &file)?),
                ("contact", "viscous_friction") => s.contact.viscous_friction = Some(num(v, &k, &file)?),
                ("contact", "transition_velocity") => s.contact.transition_velocity = Some(num(v, &k, &file)?),
                ("weights", "metabolic") => s.weights.metabolic = num(v, &k, &file)?,
                ("weights", "metabolic_exponent") => s.weights.metabolic_exponent = num(v, &k, &file)? as i32,
                ("weights", "metabolic_per_muscle") => {
                    s.weights.metabolic_per_muscle = v.as_bool().ok_or_else(|| format!("{file}: {k}: expected true or false"))?
                }
                ("weights", "activation") => s.weights.activation = num(v, &k, &file)?,
                ("weights", "joint_acceleration") => s.weights.joint_acceleration = num(v, &k, &file)?,
                ("weights", "passive_torque") => s.weights.passive_torque = num(v, &k, &file)?,
                ("weights", "actuator_excitation") => s.weights.actuator_excitation = num(v, &k, &file)?,
                ("weights", "slack") => s.weights.slack = num(v, &k, &file)?,
                ("ipopt", "tol") => ip.tol = num(v, &k, &file)?,
                ("ipopt", "constr_viol_tol") => {
                    let t = num(v, &k, &file)?;
                    if t <= 0.0 {
                        return Err(format!("{file}: {k}: expected a positive tolerance, found {v}"));
                    }
                    ip.constr_viol_tol = Some(t)
                }
                ("ipopt", "max_iter") => ip.max_iter = num(v, &k, &file)? as i32,
                ("ipopt", "options") => ip.options = ipopt_options(v, &file, &k)?.into_iter().map(|(k, mut v)| (k, v.remove(0))).collect(),
                ("ipopt", "mesh_continuation_options") => ip.coarse_options = ipopt_options(v, &file, &k)?,
                ("ipopt", "log") => ip.log = v.as_bool().ok_or_else(|| format!("{file}: {k}: expected true or false"))?,
                ("ipopt", "carry_inertia_correction") => {
                    ip.carry_inertia_correction = v.as_bool().ok_or_else(|| format!("{file}: {k}: expected true or false"))?
                }
                ("ipopt", "mesh_continuation") => {
                    let bad = || format!("{file}: {k}: expected a list of mesh-interval counts, e.g. [10], found {v}");
                    let list = v.as_array().ok_or_else(bad)?;
                    ip.mesh_continuation = list
                        .iter()
                        .map(|n| n.as_integer().filter(|&n| n > 0).map(|n| n as usize).ok_or_else(bad))
                        .collect::<Result<_, _>>()?;
                }
                ("ipopt", "objective_scaling") => {
                    ip.predsim_objective_scaling = match v.as_str() {
                        Some("predsim") => true,
                        Some("ipopt") => false,
                        _ => return Err(format!("{file}: {k}: expected \"predsim\" or \"ipopt\", found {v}")),
                    }
                }
                ("ipopt", "hessian") => ip.exact_hessian = hessian_kind(v, &k, &file)?,
                ("ipopt", "mesh_continuation_hessian") => {
                    ip.coarse_exact_hessian = match v.as_array() {
                        Some(list) => list.iter().map(|h| hessian_kind(h, &k, &file)).collect::<Result<_, _>>()?,
                        None => vec![hessian_kind(v, &k, &file)?],
                    }
                }
                ("ipopt", "mesh_continuation_tol") => {
                    let t = num(v, &k, &file)?;
                    if t <= 0.0 {
                        return Err(format!("{file}: {k}: expected a positive tolerance, found {v}"));
                    }
                    ip.coarse_tol = Some(t)
                }
                ("ipopt", "mu_strategy") => {
                    ip.mu_strategy = v.as_str().ok_or_else(|| format!("{file}: {k}: expected a string"))?.to_string()
                }
                _ => return Err(format!("{file}: unknown setting '{k}'")),
            }
        }
    }
    let (nh, ns) = (ip.coarse_exact_hessian.len(), ip.mesh_continuation.len());
    if nh > 1 && nh != ns {
        return Err(format!(
            "{file}: ipopt.mesh_continuation_hessian: {nh} Hessians for {ns} mesh_continuation stages (give one for all, or one per stage)"
        ));
    }
    for (key, values) in &ip.coarse_options {
        if values.len() > 1 && values.len() != ns {
            return Err(format!(
                "{file}: ipopt.mesh_continuation_options.{key}: {} values for {ns} mesh_continuation stages (give one for all, or one per stage)",
                values.len()
            ));
        }
    }
    predgait_ocp::bounds::merge(&mut s.coordinate_bounds, &bound_overrides);
    override_rows(&mut s.specific_tensions, tension_overrides.into_iter().map(|(m, v)| (m, v * 1e6)));
    override_rows(&mut s.slow_twitch_ratios, twitch_overrides);
    // Distances given for a reference height scale with the body height.
    s.distance_constraints = Vec::new();
    for (i, (mut d, reference)) in distances.into_iter().enumerate() {
        if let Some(r) = reference {
            let h = body_height.ok_or_else(|| {
                format!("{file}: distance[{}].reference_height needs simulation.body_height (the subject's height, m)", i + 1)
            })?;
            d.min *= h / r;
            d.max *= h / r;
        }
        s.distance_constraints.push(d);
    }
    Ok(())
}

/// A CSV table named by setting `key` of config file `config`, relative to
/// the config's folder, read by `parse(text, csv_path)`.
fn read_table_file<T>(config: &Path, name: &str, key: &str, parse: impl Fn(&str, &str) -> Result<T, String>) -> Result<T, String> {
    let csv = config.parent().unwrap_or(Path::new(".")).join(name);
    let text = std::fs::read_to_string(&csv).map_err(|e| format!("{}: {key}: {}: {e}", config.display(), csv.display()))?;
    parse(&text, &csv.display().to_string())
}

/// A per-muscle table named in SIM.toml: "predsim" (PredSim's), "none", or
/// a CSV file beside the config read by `csv`.
fn muscle_table(
    v: &toml::Value,
    config: &Path,
    key: &str,
    file: &str,
    predsim: fn() -> Vec<(String, f64)>,
    csv: impl Fn(&str, &str) -> Result<Vec<(String, f64)>, String>,
) -> Result<Vec<(String, f64)>, String> {
    let name = v.as_str().ok_or_else(|| format!("{file}: {key}: expected \"predsim\", \"none\" or a CSV file"))?;
    match name {
        "predsim" => Ok(predsim()),
        "none" => Ok(Vec::new()),
        _ => read_table_file(config, name, key, csv),
    }
}

/// Replace or add per-muscle rows.
fn override_rows(rows: &mut Vec<(String, f64)>, overrides: impl IntoIterator<Item = (String, f64)>) {
    for (m, v) in overrides {
        match rows.iter_mut().find(|r| r.0 == m) {
            Some(r) => r.1 = v,
            None => rows.push((m, v)),
        }
    }
}

/// A list of names (remove_muscles: muscle names; arm_base_joints: joint names).
fn names(v: &toml::Value, what: &str, key: &str, file: &str) -> Result<Vec<String>, String> {
    let a = v.as_array().ok_or_else(|| format!("{file}: {key}: expected a list of {what} names"))?;
    a.iter().map(|m| m.as_str().map(str::to_string).ok_or_else(|| format!("{file}: {key}: expected {what} names, found {m}"))).collect()
}

/// A table of name = number (coordinate_damping, coordinate_stiffness).
fn name_values(v: &toml::Value, key: &str, file: &str) -> Result<Vec<(String, f64)>, String> {
    let t = v.as_table().ok_or_else(|| format!("{file}: {key}: expected a table of coordinate = value"))?;
    t.iter().map(|(n, x)| Ok((n.clone(), num(x, &format!("{key}.{n}"), file)?))).collect()
}

/// `[coordinate_bounds.NAME]` tables with optional q, qdot, qddot = [lower, upper].
fn read_coordinate_bounds(v: &toml::Value, file: &str) -> Result<Vec<CoordinateBounds>, String> {
    let t = v.as_table().ok_or_else(|| format!("{file}: [coordinate_bounds] must be a table"))?;
    t.iter()
        .map(|(name, row)| {
            let k = format!("coordinate_bounds.{name}");
            let r = row.as_table().ok_or_else(|| format!("{file}: {k}: expected a table with q, qdot, qddot"))?;
            let mut b = CoordinateBounds { coordinate: name.clone(), q: None, qdot: None, qddot: None };
            for (key, x) in r {
                let p = Some(pair(x, &format!("{k}.{key}"), file)?);
                match key.as_str() {
                    "q" => b.q = p,
                    "qdot" => b.qdot = p,
                    "qddot" => b.qddot = p,
                    _ => return Err(format!("{file}: unknown setting '{k}.{key}' (expected q, qdot, qddot)")),
                }
            }
            Ok(b)
        })
        .collect()
}

/// `[[distance]]` tables: body_a, body_b, min, max (m), optional point_a /
/// point_b (body-frame offsets, m) and reference_height (m: min and max are
/// for a body of that height and scale with simulation.body_height).
fn read_distances(v: &toml::Value, file: &str) -> Result<Vec<(DistanceSpec, Option<f64>)>, String> {
    let arr = v.as_array().ok_or_else(|| format!("{file}: distance: expected [[distance]] tables"))?;
    arr.iter()
        .enumerate()
        .map(|(i, d)| {
            let k = format!("distance[{}]", i + 1);
            let t = d.as_table().ok_or_else(|| format!("{file}: {k}: expected a table"))?;
            let text = |name: &str| -> Result<String, String> {
                t.get(name).and_then(|x| x.as_str()).map(str::to_string).ok_or_else(|| format!("{file}: {k}.{name}: expected a body name"))
            };
            let point = |name: &str| -> Result<[f64; 3], String> {
                match t.get(name) {
                    None => Ok([0.0; 3]),
                    Some(x) => {
                        let a = x.as_array().filter(|a| a.len() == 3).ok_or_else(|| format!("{file}: {k}.{name}: expected [x, y, z]"))?;
                        Ok([num(&a[0], &k, file)?, num(&a[1], &k, file)?, num(&a[2], &k, file)?])
                    }
                }
            };
            let value = |name: &str| -> Result<f64, String> {
                num(t.get(name).ok_or_else(|| format!("{file}: {k}.{name}: missing"))?, &format!("{k}.{name}"), file)
            };
            for key in t.keys() {
                if !["body_a", "body_b", "point_a", "point_b", "min", "max", "reference_height"].contains(&key.as_str()) {
                    return Err(format!("{file}: unknown setting '{k}.{key}'"));
                }
            }
            let reference = match t.get("reference_height") {
                None => None,
                Some(_) => {
                    let r = value("reference_height")?;
                    if r <= 0.0 {
                        return Err(format!("{file}: {k}.reference_height: expected a positive height (m), found {r}"));
                    }
                    Some(r)
                }
            };
            let spec = DistanceSpec {
                body_a: text("body_a")?,
                point_a: point("point_a")?,
                body_b: text("body_b")?,
                point_b: point("point_b")?,
                min: value("min")?,
                max: value("max")?,
            };
            Ok((spec, reference))
        })
        .collect()
}

/// A variant's parameters from `predgait personalize`'s personalization.json
/// (contract: models.V.muscles.NAME.{active_force_scale, max_isometric_force,
/// optimal_fiber_length, tendon_slack_length}, models.V.coordinates.NAME.
/// {limit_torque_lower_onset, limit_torque_upper_onset}).
fn read_personalization(path: &Path, variant: &str, s: &mut SimulationSettings) -> Result<(), String> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{file}: {e}"))?;
    let doc: serde_json::Value = serde_json::from_str(&text).map_err(|e| format!("{file}: invalid JSON: {e}"))?;
    let models = doc.get("models").and_then(|m| m.as_object()).ok_or_else(|| format!("{file}: no \"models\" object"))?;
    let m = models
        .get(variant)
        .ok_or_else(|| format!("{file}: no model variant '{variant}' (has: {})", models.keys().cloned().collect::<Vec<_>>().join(", ")))?;
    let number = |v: &serde_json::Value, key: &str| -> Result<f64, String> {
        v.as_f64().filter(|x| x.is_finite()).ok_or_else(|| format!("{file}: models.{variant}.{key}: expected a finite number, found {v}"))
    };
    if let Some(muscles) = m.get("muscles") {
        let muscles = muscles.as_object().ok_or_else(|| format!("{file}: models.{variant}.muscles: expected an object"))?;
        for (name, p) in muscles {
            let field =
                |k: &str| -> Result<Option<f64>, String> { p.get(k).map(|v| number(v, &format!("muscles.{name}.{k}"))).transpose() };
            s.muscle_overrides.push(predgait_ocp::setup::MuscleOverride {
                muscle: name.clone(),
                active_force_scale: field("active_force_scale")?,
                max_isometric_force: field("max_isometric_force")?,
                optimal_fiber_length: field("optimal_fiber_length")?,
                tendon_slack_length: field("tendon_slack_length")?,
            });
        }
    }
    if let Some(coords) = m.get("coordinates") {
        let coords = coords.as_object().ok_or_else(|| format!("{file}: models.{variant}.coordinates: expected an object"))?;
        for (name, c) in coords {
            let field = |k: &str| -> Result<f64, String> {
                number(
                    c.get(k).ok_or_else(|| format!("{file}: models.{variant}.coordinates.{name}.{k}: missing"))?,
                    &format!("coordinates.{name}.{k}"),
                )
            };
            s.limit_torque_onsets.push(predgait_ocp::setup::LimitTorqueOnsets {
                coordinate: name.clone(),
                lower: field("limit_torque_lower_onset")?,
                upper: field("limit_torque_upper_onset")?,
            });
        }
    }
    Ok(())
}

/// The personalized parameters a run applied (from --personalization), as
/// comment lines of settings.toml: repeating the run needs the same
/// --personalization/--variant.
fn personalization_comment(s: &SimulationSettings) -> String {
    let mut out = String::new();
    for o in &s.muscle_overrides {
        let f = |name: &str, v: Option<f64>| v.map(|v| format!(" {name} = {v}")).unwrap_or_default();
        out += &format!(
            "# personalized muscle {}:{}{}{}{}\n",
            o.muscle,
            f("active_force_scale", o.active_force_scale),
            f("max_isometric_force", o.max_isometric_force),
            f("optimal_fiber_length", o.optimal_fiber_length),
            f("tendon_slack_length", o.tendon_slack_length)
        );
    }
    for o in &s.limit_torque_onsets {
        out += &format!("# personalized limit torque {}: lower onset {} rad, upper onset {} rad\n", o.coordinate, o.lower, o.upper);
    }
    out
}

fn settings_toml(s: &SimulationSettings, ip: &IpoptSettings, model: &Path, guess: &str) -> String {
    let w = &s.weights;
    let mut out = format!(
        "# predgait simulate settings (repeat with --config this file)\n# model = \"{}\"\n# guess = \"{}\"\n{}\n[simulation]\ngait_cycle = \"{}\"\nmesh_intervals = {}\nspeed = {}\nfinal_time_bounds = [{}, {}]\nactivation_bounds = [{}, {}]\nvelocity_bound_factor = {}\nacceleration_bound_factor = {}\npelvis_height_factors = [{}, {}]\njoint_damping = {}\npredsim_limit_torques = {}\n",
        model.display(), guess, personalization_comment(s), if s.half_cycle { "half" } else { "full" }, s.mesh_intervals, s.speed, s.final_time_bounds[0], s.final_time_bounds[1], s.activation_bounds[0], s.activation_bounds[1],
        s.velocity_bound_factor, s.acceleration_bound_factor, s.pelvis_height_factors[0], s.pelvis_height_factors[1], s.joint_damping, s.predsim_limit_torques
    );
    if let Some(k) = s.tendon_stiffness {
        out += &format!("tendon_stiffness = {k}\n");
    }
    out += &format!(
        "activation_dynamics_smoothing = {}\nmetabolic_smoothing = {}\nmetabolic_model = \"{}\"\nspecific_tension = {}\n",
        s.activation_dynamics_smoothing,
        s.metabolic_smoothing,
        s.metabolic_model.name(),
        s.specific_tension
    );
    if let Some(t) = s.guess_final_time {
        out += &format!("guess_final_time = {t}\n");
    }
    if let Some(h) = s.guess_pelvis_height {
        out += &format!("guess_pelvis_height = {h}\n");
    }
    if let Some([a, b]) = s.pelvis_height_bounds {
        out += &format!("pelvis_height_bounds = [{a}, {b}]\n");
    }
    let table = |v: &[(String, f64)]| v.iter().map(|(m, f)| format!("{m} = {f}")).collect::<Vec<_>>().join(", ");
    if !s.coordinate_damping.is_empty() {
        out += &format!("coordinate_damping = {{ {} }}\n", table(&s.coordinate_damping));
    }
    if !s.coordinate_stiffness.is_empty() {
        out += &format!("coordinate_stiffness = {{ {} }}\n", table(&s.coordinate_stiffness));
    }
    let quoted = |v: &[String]| v.iter().map(|m| format!("\"{m}\"")).collect::<Vec<_>>().join(", ");
    if !s.removed_muscles.is_empty() {
        out += &format!("remove_muscles = [{}]\n", quoted(&s.removed_muscles));
    }
    if let Some(j) = &s.arm_base_joints {
        out += &format!("arm_base_joints = [{}]\n", quoted(j));
    }
    // The resolved tables, so that a re-run needs no other file.
    out += "coordinate_bounds = \"model\"\n";
    out += "specific_tensions = \"none\"\n";
    out += "slow_twitch_ratios = \"none\"\n";
    if !s.tendon_stiffness_scale.is_empty() {
        out += &format!("tendon_stiffness_scale = {{ {} }}\n", table(&s.tendon_stiffness_scale));
    }
    let c = &s.contact;
    let contact: Vec<String> = [
        ("stiffness", c.stiffness),
        ("dissipation", c.dissipation),
        ("static_friction", c.static_friction),
        ("dynamic_friction", c.dynamic_friction),
        ("viscous_friction", c.viscous_friction),
        ("transition_velocity", c.transition_velocity),
    ]
    .iter()
    .filter_map(|(k, v)| v.map(|v| format!("{k} = {v}\n")))
    .collect();
    if !contact.is_empty() {
        out += "\n[contact]\n";
        out += &contact.concat();
    }
    if !s.coordinate_bounds.is_empty() {
        out += "\n[coordinate_bounds]\n";
        let b = |p: Option<[f64; 2]>, k: &str| p.map(|[a, b]| format!("{k} = [{a}, {b}]"));
        let mut rows: Vec<_> = s.coordinate_bounds.iter().collect();
        rows.sort_by(|a, b| a.coordinate.cmp(&b.coordinate));
        for r in rows {
            let items: Vec<String> = [b(r.q, "q"), b(r.qdot, "qdot"), b(r.qddot, "qddot")].into_iter().flatten().collect();
            out += &format!("{} = {{ {} }}\n", r.coordinate, items.join(", "));
        }
    }
    if !s.specific_tensions.is_empty() {
        out += "\n[specific_tensions]  # MPa\n";
        let mut rows: Vec<_> = s.specific_tensions.iter().collect();
        rows.sort_by(|a, b| a.0.cmp(&b.0));
        for (m, v) in rows {
            out += &format!("{m} = {}\n", v / 1e6);
        }
    }
    if !s.slow_twitch_ratios.is_empty() {
        out += "\n[slow_twitch_ratios]\n";
        let mut rows: Vec<_> = s.slow_twitch_ratios.iter().collect();
        rows.sort_by(|a, b| a.0.cmp(&b.0));
        for (m, v) in rows {
            out += &format!("{m} = {v}\n");
        }
    }
    for d in &s.distance_constraints {
        let p = |v: [f64; 3]| format!("[{}, {}, {}]", v[0], v[1], v[2]);
        out += &format!(
            "\n[[distance]]\nbody_a = \"{}\"\npoint_a = {}\nbody_b = \"{}\"\npoint_b = {}\nmin = {}\nmax = {}\n",
            d.body_a,
            p(d.point_a),
            d.body_b,
            p(d.point_b),
            d.min,
            d.max
        );
    }
    out += &format!(
        "\n[weights]\nmetabolic = {}\nmetabolic_exponent = {}\nmetabolic_per_muscle = {}\nactivation = {}\njoint_acceleration = {}\npassive_torque = {}\nactuator_excitation = {}\nslack = {}\n\n[ipopt]\ntol = {}\nmax_iter = {}\nmu_strategy = \"{}\"\n",
        w.metabolic, w.metabolic_exponent, w.metabolic_per_muscle, w.activation, w.joint_acceleration, w.passive_torque, w.actuator_excitation, w.slack, ip.tol, ip.max_iter, ip.mu_strategy
    );
    if let Some(t) = ip.constr_viol_tol {
        out += &format!("constr_viol_tol = {t}\n");
    }
    out += &format!("hessian = \"{}\"\n", if ip.exact_hessian { "exact" } else { "limited-memory" });
    out += &format!("objective_scaling = \"{}\"\n", if ip.predsim_objective_scaling { "predsim" } else { "ipopt" });
    if ip.log {
        out += "log = true\n";
    }
    if ip.carry_inertia_correction {
        out += "carry_inertia_correction = true\n";
    }
    if !ip.mesh_continuation.is_empty() {
        out += &format!("mesh_continuation = {:?}\n", ip.mesh_continuation);
    }
    if !ip.coarse_exact_hessian.is_empty() {
        let kinds: Vec<String> =
            ip.coarse_exact_hessian.iter().map(|&e| format!("\"{}\"", if e { "exact" } else { "limited-memory" })).collect();
        out += &format!("mesh_continuation_hessian = [{}]\n", kinds.join(", "));
    }
    if let Some(t) = ip.coarse_tol {
        out += &format!("mesh_continuation_tol = {t:?}\n");
    }
    let toml_value = |v: &predgait_ipopt::OptionValue| match v {
        predgait_ipopt::OptionValue::Str(s) => format!("\"{s}\""),
        predgait_ipopt::OptionValue::Int(i) => format!("{i}"),
        predgait_ipopt::OptionValue::Num(x) => format!("{x:?}"),
    };
    if !ip.options.is_empty() {
        out += "\n[ipopt.options]\n";
        for (k, v) in &ip.options {
            out += &format!("{k} = {}\n", toml_value(v));
        }
    }
    if !ip.coarse_options.is_empty() {
        out += "\n[ipopt.mesh_continuation_options]\n";
        for (k, values) in &ip.coarse_options {
            out += &match values.as_slice() {
                [one] => format!("{k} = {}\n", toml_value(one)),
                per_stage => format!("{k} = [{}]\n", per_stage.iter().map(toml_value).collect::<Vec<_>>().join(", ")),
            };
        }
    }
    out
}

/// `[ipopt.options]` (or `[ipopt.mesh_continuation_options]`, the coarse
/// stages' own, named by `table`): IPOPT options by name (strings,
/// integers, floats; true/false as yes/no), each with one value (the coarse
/// stages' may also be a list, one value per stage). Options predgait sets
/// itself, or that would abort or break the solve, are refused with the
/// reason.
fn ipopt_options(v: &toml::Value, file: &str, table: &str) -> Result<Vec<(String, Vec<predgait_ipopt::OptionValue>)>, String> {
    use predgait_ipopt::OptionValue;
    let t = v.as_table().ok_or_else(|| format!("{file}: {table}: expected a table of IPOPT option = value"))?;
    let coarse = table == "ipopt.mesh_continuation_options";
    let mut out = Vec::new();
    for (k, v) in t {
        let key = format!("{table}.{k}");
        match k.as_str() {
            "tol" if coarse => return Err(format!("{file}: {key}: set it as ipopt.mesh_continuation_tol")),
            "tol" | "max_iter" | "mu_strategy" | "constr_viol_tol" => {
                return Err(format!("{file}: {key}: set it as ipopt.{k}"));
            }
            "hessian_approximation" => {
                let hessian = if coarse { "mesh_continuation_hessian" } else { "hessian" };
                return Err(format!("{file}: {key}: set ipopt.{hessian} = \"exact\" or \"limited-memory\""));
            }
            "print_level" | "file_print_level" | "output_file" => {
                return Err(format!("{file}: {key}: predgait prints its own progress; not settable"));
            }
            _ => {}
        }
        let value = |v: &toml::Value| -> Result<OptionValue, String> {
            let value = match v {
                toml::Value::String(s) => OptionValue::Str(s.clone()),
                toml::Value::Integer(i) => OptionValue::Int(i32::try_from(*i).map_err(|_| format!("{file}: {key}: {i} is out of range"))?),
                toml::Value::Float(x) if x.is_finite() => OptionValue::Num(*x),
                toml::Value::Boolean(b) => OptionValue::from(*b),
                _ if coarse => {
                    return Err(format!(
                        "{file}: {key}: expected a string, integer, float or true/false, or a list of them (one per stage)"
                    ))
                }
                _ => return Err(format!("{file}: {key}: expected a string, integer, float or true/false")),
            };
            // IPOPT 3.11.9 aborts the whole process with this scaling method.
            if k == "nlp_scaling_method"
                && matches!(&value, OptionValue::Str(s) if s == "equilibration-based")
                && predgait_ipopt::IPOPT_VERSION.starts_with("3.11")
            {
                return Err(format!("{file}: {key}: \"equilibration-based\" aborts IPOPT {}", predgait_ipopt::IPOPT_VERSION));
            }
            Ok(value)
        };
        let values = match v {
            toml::Value::Array(list) if coarse && !list.is_empty() => list.iter().map(value).collect::<Result<_, _>>()?,
            v => vec![value(v)?],
        };
        out.push((k.clone(), values));
    }
    Ok(out)
}

pub fn run(args: &SimulateArgs) -> Result<(), String> {
    let model_path = match &args.model {
        Some(p) => p.clone(),
        None => crate::model_cmd::default_model_path()?,
    };
    let out = args.out.clone();
    let mut s = SimulationSettings::default();
    let mut ip = IpoptSettings::default();
    if let Some(c) = &args.config {
        read_config(c, &mut s, &mut ip)?;
    }
    match (&args.personalization, &args.variant) {
        (Some(p), Some(v)) => read_personalization(p, v, &mut s)?,
        (Some(_), None) => return Err("--personalization needs --variant GEN|W|C|G|WC|WG|CG|WCG".into()),
        (None, Some(_)) => return Err("--variant needs --personalization FILE".into()),
        (None, None) => {}
    }
    if let Some(v) = args.speed {
        s.speed = v;
    }
    if let Some(v) = args.mesh {
        s.mesh_intervals = v;
    }
    if let Some(v) = args.max_iter {
        ip.max_iter = v;
    }
    // Several initial guesses: --guess repeated or comma-separated.
    let mut guesses: Vec<String> = args.guess.iter().flat_map(|g| g.split(',')).map(|g| g.trim().to_string()).collect();
    if guesses.is_empty() {
        guesses.push("quasi-random".into());
    }
    if let Some(g) = guesses.iter().find(|g| g.is_empty()) {
        return Err(format!("--guess: empty entry in '{g}'"));
    }
    let jobs = match args.jobs {
        Some(v) => v,
        None => guesses.len().min(std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)),
    };
    // Read every guess file before any solve starts (errors early).
    let guess_data: Vec<Guess> = guesses
        .iter()
        .map(|g| {
            if g == "quasi-random" || solution_file_of(g).is_some() {
                Ok(Guess::QuasiRandom)
            } else {
                Ok(Guess::Motion(predgait_osim::read_storage(Path::new(g)).map_err(|e| e.to_string())?, g.clone()))
            }
        })
        .collect::<Result<_, String>>()?;
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let interrupt = predgait_ipopt::interrupt_flag();
    let flag = interrupt.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::SeqCst));
    let quiet = args.quiet;
    if guesses.len() == 1 {
        let summary = solve_guess(&model_path, &s, &ip, &guesses[0], &guess_data[0], &out, quiet, args)?;
        print_outcome(&model_path, &summary, &out);
        return Ok(());
    }
    // Each guess in its own folder, solved by its own `predgait simulate`
    // process (IPOPT's MUMPS allows one solve at a time per process), `jobs`
    // at a time; their output is forwarded line by line with a prefix.
    let dirs: Vec<PathBuf> = (0..guesses.len()).map(|i| out.join(format!("guess-{}", i + 1))).collect();
    let exe = std::env::current_exe().map_err(|e| format!("cannot find the predgait executable: {e}"))?;
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<std::sync::Mutex<Option<Result<serde_json::Value, String>>>> =
        (0..guesses.len()).map(|_| std::sync::Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                if i >= guesses.len() {
                    break;
                }
                let r =
                    solve_guess_in_child(&exe, &model_path, &s, &ip, &guesses[i], &dirs[i], &format!("[guess {}] ", i + 1), quiet, args);
                *results[i].lock().unwrap() = Some(r);
            });
        }
    });
    let mut summaries = Vec::new();
    for (i, r) in results.into_iter().enumerate() {
        match r.into_inner().unwrap() {
            Some(Ok(v)) => summaries.push(v),
            Some(Err(e)) => return Err(format!("guess {} ({}): {e}", i + 1, guesses[i])),
            None => return Err(format!("guess {} ({}): not solved", i + 1, guesses[i])),
        }
    }
    let best = select_solution(&summaries);
    // The selected solve's files become the folder's results.
    for f in ["kinematics.mot", "grf.mot", "muscles.sto", "settings.toml", "kinematics.svg"] {
        let src = dirs[best].join(f);
        if src.exists() {
            std::fs::copy(&src, out.join(f)).map_err(|e| format!("{}: {e}", out.join(f).display()))?;
        }
    }
    let mut summary = summaries[best].clone();
    summary["selected_guess"] = json!(guesses[best]);
    summary["guesses"] = summaries
        .iter()
        .zip(&guesses)
        .zip(&dirs)
        .map(|((v, g), d)| {
            json!({"guess": g, "folder": d.display().to_string(), "converged": v["converged"], "status": v["status"], "objective": v["objective"], "iterations": v["iterations"]})
        })
        .collect();
    std::fs::write(out.join("summary.json"), serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?)
        .map_err(|e| e.to_string())?;
    println!("selected guess {} ({}) of {}", best + 1, guesses[best], guesses.len());
    print_outcome(&model_path, &summary, &out);
    Ok(())
}

/// Solve one guess with a child `predgait simulate` writing into `dir`
/// (settings through a SIM.toml written there first; a personalization is
/// passed on as such); returns its summary.json.
#[allow(clippy::too_many_arguments)]
fn solve_guess_in_child(
    exe: &Path,
    model_path: &Path,
    s: &SimulationSettings,
    ip: &IpoptSettings,
    guess: &str,
    dir: &Path,
    label: &str,
    quiet: bool,
    args: &SimulateArgs,
) -> Result<serde_json::Value, String> {
    use std::io::BufRead;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let config = dir.join("settings.toml");
    std::fs::write(&config, settings_toml(s, ip, model_path, guess)).map_err(|e| format!("{}: {e}", config.display()))?;
    let mut cmd = std::process::Command::new(exe);
    cmd.arg("simulate").arg("--model").arg(model_path).arg("--config").arg(&config).arg("--guess").arg(guess).arg("--out").arg(dir);
    if let (Some(p), Some(v)) = (&args.personalization, &args.variant) {
        cmd.arg("--personalization").arg(p).arg("--variant").arg(v);
    }
    if quiet {
        cmd.arg("--quiet");
    }
    let mut child = cmd
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot start {}: {e}", exe.display()))?;
    let (stdout, stderr) = (child.stdout.take().expect("piped"), child.stderr.take().expect("piped"));
    let last_err = std::thread::scope(|scope| {
        let l = label;
        scope.spawn(move || {
            for line in std::io::BufReader::new(stdout).lines().map_while(Result::ok) {
                println!("{l}{line}");
            }
        });
        let err = scope.spawn(move || {
            let mut last = String::new();
            for line in std::io::BufReader::new(stderr).lines().map_while(Result::ok) {
                eprintln!("{l}{line}");
                last = line;
            }
            last
        });
        err.join().unwrap_or_default()
    });
    let status = child.wait().map_err(|e| e.to_string())?;
    if !status.success() {
        return Err(if last_err.is_empty() { format!("solver process failed ({status})") } else { last_err });
    }
    let summary = dir.join("summary.json");
    let text = std::fs::read_to_string(&summary).map_err(|e| format!("{}: {e}", summary.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", summary.display()))
}

/// The seed's rule: the converged solution with the lowest cost; if none
/// converged, the lowest cost among all.
fn select_solution(summaries: &[serde_json::Value]) -> usize {
    let cost = |v: &serde_json::Value| v["objective"].as_f64().unwrap_or(f64::INFINITY);
    let converged = |v: &serde_json::Value| v["converged"].as_bool().unwrap_or(false);
    let any_converged = summaries.iter().any(converged);
    (0..summaries.len())
        .filter(|&i| !any_converged || converged(&summaries[i]))
        .min_by(|&a, &b| cost(&summaries[a]).total_cmp(&cost(&summaries[b])))
        .unwrap_or(0)
}

fn print_outcome(model_path: &Path, summary: &serde_json::Value, out: &Path) {
    println!(
        "{}: {} after {} iterations, objective {:.4}, {:.1} s; results in {}",
        model_path.display(),
        summary["status"].as_str().unwrap_or("?"),
        summary["iterations"],
        summary["objective"].as_f64().unwrap_or(f64::NAN),
        summary["solve_seconds"].as_f64().unwrap_or(f64::NAN),
        out.display()
    );
}

/// A coarse-stage setting's value for `stage`: one value for every stage, or
/// one per stage (the count checked against the stages by `read_config`).
fn for_stage<T>(values: &[T], stage: usize) -> &T {
    if values.len() == 1 {
        &values[0]
    } else {
        &values[stage]
    }
}

/// The solution file a `--guess` names: a `.bin` file, or a directory
/// (an earlier `--out`) holding `solution.bin`.
fn solution_file_of(guess: &str) -> Option<PathBuf> {
    let p = Path::new(guess);
    if p.is_dir() {
        return Some(p.join("solution.bin"));
    }
    (p.extension().and_then(|e| e.to_str()) == Some("bin")).then(|| p.to_path_buf())
}

/// [`solve_on_mesh`], first on the coarser meshes of `mesh_continuation`
/// (each into `out/mesh-N/` by a child `predgait simulate`, each from the
/// previous solution, the first from the guess), then here on the
/// problem's mesh from the last of them; summary.json lists the stages and
/// their total time. (A second IPOPT solve in one process took another path
/// than the same solve in a fresh process, 2.6 instead of 1.9 s per
/// iteration for Falisse_et_al_2022 on 50 intervals.)
#[allow(clippy::too_many_arguments)]
fn solve_guess(
    model_path: &Path,
    s: &SimulationSettings,
    ip: &IpoptSettings,
    guess_arg: &str,
    guess: &Guess,
    out: &Path,
    quiet: bool,
    args: &SimulateArgs,
) -> Result<serde_json::Value, String> {
    if ip.mesh_continuation.is_empty() {
        return solve_on_mesh(model_path, s, ip, guess_arg, guess, out, quiet);
    }
    let single = IpoptSettings {
        mesh_continuation: Vec::new(),
        coarse_exact_hessian: Vec::new(),
        coarse_tol: None,
        coarse_options: Vec::new(),
        ..ip.clone()
    };
    let exe = std::env::current_exe().map_err(|e| format!("cannot find the predgait executable: {e}"))?;
    let mut from = guess_arg.to_string();
    let mut stages = Vec::new();
    for (stage, &n) in ip.mesh_continuation.iter().enumerate() {
        let exact = if ip.coarse_exact_hessian.is_empty() { ip.exact_hessian } else { *for_stage(&ip.coarse_exact_hessian, stage) };
        // The coarse stages' own options (this stage's value) replace those
        // of the same name.
        let mut options: Vec<_> = ip.options.iter().filter(|(k, _)| !ip.coarse_options.iter().any(|(c, _)| c == k)).cloned().collect();
        options.extend(ip.coarse_options.iter().map(|(k, v)| (k.clone(), for_stage(v, stage).clone())));
        let coarse_ip = IpoptSettings { exact_hessian: exact, tol: ip.coarse_tol.unwrap_or(ip.tol), options, ..single.clone() };
        let dir = out.join(format!("mesh-{n}"));
        if !quiet {
            eprintln!("mesh continuation: {n} intervals into {}", dir.display());
        }
        let coarse = SimulationSettings { mesh_intervals: n, ..s.clone() };
        let v = solve_guess_in_child(&exe, model_path, &coarse, &coarse_ip, &from, &dir, &format!("[mesh {n}] "), quiet, args)?;
        stages.push(json!({"mesh_intervals": n, "folder": dir.display().to_string(), "status": v["status"], "iterations": v["iterations"], "solve_seconds": v["solve_seconds"]}));
        from = dir.display().to_string();
    }
    if !quiet {
        eprintln!("mesh continuation: {} intervals from {from}", s.mesh_intervals);
    }
    let mut summary = solve_on_mesh(model_path, s, &single, &from, &Guess::QuasiRandom, out, quiet)?;
    let total: f64 = stages.iter().chain([&summary]).filter_map(|v| v["solve_seconds"].as_f64()).sum();
    summary["guess"] = json!(guess_arg);
    summary["mesh_continuation"] = json!(stages);
    summary["total_solve_seconds"] = json!(total);
    // The settings that repeat the whole run, stages included.
    std::fs::write(out.join("settings.toml"), settings_toml(s, ip, model_path, guess_arg)).map_err(|e| e.to_string())?;
    std::fs::write(out.join("summary.json"), serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?)
        .map_err(|e| e.to_string())?;
    Ok(summary)
}

/// Solve from one initial guess and write every output file into `out`.
fn solve_on_mesh(
    model_path: &Path,
    s: &SimulationSettings,
    ip: &IpoptSettings,
    guess_arg: &str,
    guess: &Guess,
    out: &Path,
    quiet: bool,
) -> Result<serde_json::Value, String> {
    let model = predgait_model::load_model(model_path)?;
    let mass = model.mass();
    std::fs::write(out.join("settings.toml"), settings_toml(s, ip, model_path, guess_arg)).map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    let mut nlp = build_with_guess(model, s, guess)?;
    // A previous solution: its variables and multipliers (IPOPT warm start).
    let warm = match solution_file_of(guess_arg) {
        Some(file) => {
            let sol = predgait_ocp::solution_file::read(&file, &nlp)?;
            if let (Some(n_old), false) = (sol.interpolated_from, quiet) {
                eprintln!("{}: solution on {n_old} intervals, interpolated onto {}", file.display(), s.mesh_intervals);
            }
            nlp.guess = sol.x.clone();
            Some(sol)
        }
        None => None,
    };
    if ip.exact_hessian {
        nlp.enable_exact_hessian().map_err(|e| format!("ipopt.hessian = \"exact\": {e}"))?;
    }
    if !quiet {
        eprintln!(
            "{} variables, {} constraints ({} mesh intervals, Radau 3); setup {:.1} s",
            nlp.n_variables(),
            nlp.n_constraints(),
            s.mesh_intervals,
            t0.elapsed().as_secs_f64()
        );
        eprintln!(" iter      objective     inf_pr     inf_du   time");
    }
    let mut opts = predgait_ipopt::SolverOptions {
        tol: ip.tol,
        max_iter: ip.max_iter,
        mu_strategy: ip.mu_strategy.clone(),
        carry_inertia_correction: ip.carry_inertia_correction,
        ..Default::default()
    };
    if let Some(t) = ip.constr_viol_tol {
        opts.extra.push(("constr_viol_tol".into(), predgait_ipopt::OptionValue::Num(t)));
    }
    // The factor handed to IPOPT on top of its own gradient-based scaling.
    let mut objective_scaling = 1.0;
    if ip.predsim_objective_scaling && !ip.options.iter().any(|(k, _)| k == "obj_scaling_factor") {
        // Continuing a solution: the factor its solve had (the same problem).
        // (On another mesh: rescaled, as the gradient's entries scale with
        // the interval length; at the quasi-random guess the factor is
        // 3.1e-2 on 10 intervals and 6.2e-3 on 50.)
        objective_scaling = match &warm {
            Some(sol) => sol.objective_scaling * sol.interpolated_from.map_or(1.0, |n| n as f64 / s.mesh_intervals as f64),
            None => {
                let start = nlp.guess.clone();
                predgait_ocp::solve::predsim_objective_scaling(&mut nlp, &start)
            }
        };
        if !quiet {
            eprintln!("objective scaling (PredSim's form): {objective_scaling:.4e}");
        }
        opts.extra.push(("obj_scaling_factor".into(), predgait_ipopt::OptionValue::Num(objective_scaling)));
    }
    if let Some(w) = &warm {
        let own = |k: &str| ip.options.iter().any(|(o, _)| o == k);
        let interpolated = w.interpolated_from.is_some();
        opts.extra.extend(predgait_ocp::solve::warm_start_options(interpolated).into_iter().filter(|(k, _)| !own(k)));
    }
    opts.extra.extend(ip.options.iter().cloned());
    if ip.log {
        opts.output_file = Some(predgait_ipopt::OutputFile { path: out.join("ipopt.log"), print_level: 5 });
    }
    let start = nlp.guess.clone();
    let (r, multipliers) = predgait_ocp::solve::solve_from(&mut nlp, start, warm.as_ref().map(|w| &w.multipliers), &opts, |it| {
        if !quiet && (it.iter % 10 == 0) {
            // IPOPT reports the iteration that enters restoration twice; `r` marks it as IPOPT does.
            let r = if it.restoration { "r" } else { " " };
            eprintln!("{:5}{r}{:14.6e} {:10.2e} {:10.2e} {:6.1}s", it.iter, it.objective, it.inf_pr, it.inf_du, it.elapsed);
        }
        true
    })?;
    // Interrupted: keep the best iterate seen.
    let x = if r.status.is_success() { r.x.clone() } else { r.best_x.clone().or(r.last_iterate.clone()).unwrap_or(r.x.clone()) };
    // IPOPT's final primal–dual point (also when stopped), to continue from.
    let solution = predgait_ocp::solution_file::Solution { x: r.x.clone(), multipliers, objective_scaling, interpolated_from: None };
    predgait_ocp::solution_file::write(&out.join("solution.bin"), &nlp, &solution)?;
    let tr = trajectories(&nlp, &x);
    write_trajectories(&nlp, &tr, out).map_err(|e| format!("{}: {e}", out.display()))?;
    let model = &nlp.dynamics.model;
    let curves: Vec<(String, Vec<f64>)> = model
        .coordinates
        .iter()
        .enumerate()
        .filter(|(_, c)| c.motion_type == predgait_osim::MotionType::Rotational && !c.locked)
        .map(|(i, c)| (c.name.clone(), tr.q.iter().map(|q| q[i].to_degrees()).collect()))
        .collect();
    let title = format!("{}: predicted joint angles at {} m/s", model_path.display(), s.speed);
    std::fs::write(out.join("kinematics.svg"), crate::plot::joint_angles_svg(&title, &curves))
        .map_err(|e| format!("{}: {e}", out.join("kinematics.svg").display()))?;
    // One full gait cycle (a half-cycle solution is mirrored in `tr`).
    let tf = tr.time[tr.time.len() - 1];
    let distance = s.speed * tf;
    let stance = stance_percent(&tr, 20.0);
    let basal = predgait_model::metabolics::basal_rate(&nlp.dynamics.muscles.metabolics, mass);
    // Not converged: say where the Lagrangian is not stationary.
    let residuals = if r.status.is_success() { Vec::new() } else { predgait_ocp::solve::largest_dual_residuals(&mut nlp, &r, 8) };
    if !quiet && !residuals.is_empty() {
        eprintln!("largest dual-infeasibility entries at the final point:");
        for (v, g) in &residuals {
            eprintln!("  {g:12.4e}  {v}");
        }
    }
    let summary = json!({
        "converged": r.status.is_success(),
        "status": r.status.to_string(),
        "iterations": r.iterations,
        "objective": nlp.objective(&x),
        "cost_terms": cost_terms(&nlp, &x),
        "speed": s.speed,
        "gait_cycle_duration": tf,
        "stride_length": distance,
        "stance_percent": {"r": stance[0], "l": stance[1]},
        "cost_of_transport": cost_of_transport(&tr, mass, distance, basal),
        "cost_of_transport_muscles": cost_of_transport(&tr, mass, distance, 0.0),
        "solve_seconds": r.seconds,
        "evaluation_seconds": r.eval_seconds,
        "n_variables": nlp.n_variables(),
        "n_constraints": nlp.n_constraints(),
        "guess": guess_arg,
        "objective_scaling": objective_scaling,
        "largest_dual_residuals": residuals.iter().map(|(v, g)| json!({"variable": v, "residual": g})).collect::<Vec<_>>(),
    });
    std::fs::write(out.join("summary.json"), serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?)
        .map_err(|e| e.to_string())?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::{read_config, select_solution, settings_toml, IpoptSettings};
    use predgait_ocp::setup::SimulationSettings;
    use serde_json::json;
    use std::path::{Path, PathBuf};

    /// Every example configuration reads, and the settings.toml written from
    /// it (to repeat a run) reads back to the same settings.
    #[test]
    fn example_configurations_read_and_round_trip() {
        let examples = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples");
        let mut files: Vec<PathBuf> = std::fs::read_dir(&examples)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        files.sort();
        assert!(files.len() >= 4, "examples: {files:?}");
        let dir = std::env::temp_dir().join(format!("predgait-examples-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let model = Path::new("model.osim");
        for file in &files {
            let (mut s, mut ip) = (SimulationSettings::default(), IpoptSettings::default());
            read_config(file, &mut s, &mut ip).unwrap_or_else(|e| panic!("{e}"));
            let written = settings_toml(&s, &ip, model, "quasi-random");
            let again = dir.join(file.file_name().unwrap());
            std::fs::write(&again, &written).unwrap();
            let (mut s2, mut ip2) = (SimulationSettings::default(), IpoptSettings::default());
            read_config(&again, &mut s2, &mut ip2).unwrap_or_else(|e| panic!("{} written back: {e}", file.display()));
            assert_eq!(settings_toml(&s2, &ip2, model, "quasi-random"), written, "{}", file.display());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn lowest_cost_converged_solution_is_selected() {
        let s = |c: bool, f: f64| json!({"converged": c, "objective": f});
        assert_eq!(select_solution(&[s(true, 3.0), s(false, 1.0), s(true, 2.0)]), 2);
        assert_eq!(select_solution(&[s(true, 3.0), s(false, 1.0)]), 0);
        assert_eq!(select_solution(&[s(false, 3.0), s(false, 1.0)]), 1);
    }
}
