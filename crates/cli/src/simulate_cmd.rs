//! `predgait simulate`: a predictive simulation from a model, written to a
//! folder (summary.json, kinematics.mot, grf.mot, muscles.sto, settings.toml).

use crate::args::Args;
use predgait_ocp::results::{cost_of_transport, cost_terms, stance_percent, trajectories, write_trajectories};
use predgait_ocp::setup::{build_with_guess, Guess, SimulationSettings};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// IPOPT settings of a run.
struct IpoptSettings {
    tol: f64,
    max_iter: i32,
    mu_strategy: String,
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
    for (section, table) in &doc {
        let t = table.as_table().ok_or_else(|| format!("{file}: [{section}] must be a table"))?;
        for (key, v) in t {
            let k = format!("{section}.{key}");
            match (section.as_str(), key.as_str()) {
                ("simulation", "mesh_intervals") => s.mesh_intervals = num(v, &k, &file)? as usize,
                ("simulation", "speed") => s.speed = num(v, &k, &file)?,
                ("simulation", "final_time_bounds") => s.final_time_bounds = pair(v, &k, &file)?,
                ("simulation", "activation_bounds") => s.activation_bounds = pair(v, &k, &file)?,
                ("simulation", "velocity_bound_factor") => s.velocity_bound_factor = num(v, &k, &file)?,
                ("simulation", "acceleration_bound_factor") => s.acceleration_bound_factor = num(v, &k, &file)?,
                ("simulation", "pelvis_height_factors") => s.pelvis_height_factors = pair(v, &k, &file)?,
                ("simulation", "joint_damping") => s.joint_damping = num(v, &k, &file)?,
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
                ("simulation", "guess_final_time") => s.guess_final_time = num(v, &k, &file)?,
                ("simulation", "specific_tension") => s.specific_tension = num(v, &k, &file)?,
                ("simulation", "tendon_stiffness_scale") => {
                    let t = v.as_table().ok_or_else(|| format!("{file}: {k}: expected a table of muscle-name prefix = factor"))?;
                    s.tendon_stiffness_scale = t.iter().map(|(m, f)| Ok((m.clone(), num(f, &k, &file)?))).collect::<Result<_, String>>()?;
                }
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
                ("ipopt", "max_iter") => ip.max_iter = num(v, &k, &file)? as i32,
                ("ipopt", "mu_strategy") => {
                    ip.mu_strategy = v.as_str().ok_or_else(|| format!("{file}: {k}: expected a string"))?.to_string()
                }
                _ => return Err(format!("{file}: unknown setting '{k}'")),
            }
        }
    }
    Ok(())
}

fn settings_toml(s: &SimulationSettings, ip: &IpoptSettings, model: &Path, guess: &str) -> String {
    let w = &s.weights;
    let mut out = format!(
        "# predgait simulate settings (repeat with --config this file)\n# model = \"{}\"\n# guess = \"{}\"\n\n[simulation]\nmesh_intervals = {}\nspeed = {}\nfinal_time_bounds = [{}, {}]\nactivation_bounds = [{}, {}]\nvelocity_bound_factor = {}\nacceleration_bound_factor = {}\npelvis_height_factors = [{}, {}]\njoint_damping = {}\npredsim_limit_torques = {}\n",
        model.display(), guess, s.mesh_intervals, s.speed, s.final_time_bounds[0], s.final_time_bounds[1], s.activation_bounds[0], s.activation_bounds[1],
        s.velocity_bound_factor, s.acceleration_bound_factor, s.pelvis_height_factors[0], s.pelvis_height_factors[1], s.joint_damping, s.predsim_limit_torques
    );
    if let Some(k) = s.tendon_stiffness {
        out += &format!("tendon_stiffness = {k}\n");
    }
    out += &format!(
        "activation_dynamics_smoothing = {}\nmetabolic_smoothing = {}\nmetabolic_model = \"{}\"\nspecific_tension = {}\nguess_final_time = {}\n",
        s.activation_dynamics_smoothing, s.metabolic_smoothing, s.metabolic_model.name(), s.specific_tension, s.guess_final_time
    );
    if !s.tendon_stiffness_scale.is_empty() {
        out += "tendon_stiffness_scale = { ";
        out += &s.tendon_stiffness_scale.iter().map(|(m, f)| format!("{m} = {f}")).collect::<Vec<_>>().join(", ");
        out += " }\n";
    }
    out += &format!(
        "\n[weights]\nmetabolic = {}\nmetabolic_exponent = {}\nmetabolic_per_muscle = {}\nactivation = {}\njoint_acceleration = {}\npassive_torque = {}\nactuator_excitation = {}\nslack = {}\n\n[ipopt]\ntol = {}\nmax_iter = {}\nmu_strategy = \"{}\"\n",
        w.metabolic, w.metabolic_exponent, w.metabolic_per_muscle, w.activation, w.joint_acceleration, w.passive_torque, w.actuator_excitation, w.slack, ip.tol, ip.max_iter, ip.mu_strategy
    );
    out
}

pub fn run(argv: &[String]) -> Result<(), String> {
    let args = Args::parse(argv, &["model", "config", "speed", "guess", "mesh", "out", "max-iter"], &["quiet"])?;
    let model_path = match args.option("model") {
        Some(p) => PathBuf::from(p),
        None => crate::model_cmd::default_model_path()?,
    };
    let out = PathBuf::from(args.option("out").ok_or("missing --out DIR")?);
    let mut s = SimulationSettings::default();
    let mut ip = IpoptSettings { tol: 1e-4, max_iter: 3000, mu_strategy: "adaptive".into() };
    if let Some(c) = args.option("config") {
        read_config(Path::new(c), &mut s, &mut ip)?;
    }
    if let Some(v) = args.option("speed") {
        s.speed = v
            .parse::<f64>()
            .ok()
            .filter(|x| *x > 0.0 && x.is_finite())
            .ok_or_else(|| format!("--speed: expected a positive number (m/s), found '{v}'"))?;
    }
    if let Some(v) = args.option("mesh") {
        s.mesh_intervals =
            v.parse::<usize>().ok().filter(|n| *n >= 2).ok_or_else(|| format!("--mesh: expected an integer ≥ 2, found '{v}'"))?;
    }
    if let Some(v) = args.option("max-iter") {
        ip.max_iter =
            v.parse::<i32>().ok().filter(|n| *n >= 0).ok_or_else(|| format!("--max-iter: expected a non-negative integer, found '{v}'"))?;
    }
    let guess_arg = args.option("guess").unwrap_or("quasi-random").to_string();
    let guess = if guess_arg == "quasi-random" {
        Guess::QuasiRandom
    } else {
        Guess::Motion(predgait_osim::read_storage(Path::new(&guess_arg)).map_err(|e| e.to_string())?, guess_arg.clone())
    };
    let model = predgait_model::load_model(&model_path)?;
    let mass = model.mass();
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    std::fs::write(out.join("settings.toml"), settings_toml(&s, &ip, &model_path, &guess_arg)).map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    let mut nlp = build_with_guess(model, &s, &guess)?;
    let quiet = args.flag("quiet");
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
    let interrupt = predgait_ipopt::interrupt_flag();
    let flag = interrupt.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::SeqCst));
    let opts =
        predgait_ipopt::SolverOptions { tol: ip.tol, max_iter: ip.max_iter, mu_strategy: ip.mu_strategy.clone(), ..Default::default() };
    let start = nlp.guess.clone();
    let r = predgait_ocp::solve::solve(&mut nlp, start, &opts, |it| {
        if !quiet && (it.iter % 10 == 0) {
            eprintln!("{:5} {:14.6e} {:10.2e} {:10.2e} {:6.1}s", it.iter, it.objective, it.inf_pr, it.inf_du, it.elapsed);
        }
        true
    })?;
    // Interrupted: keep the best iterate seen.
    let x = if r.status.is_success() { r.x.clone() } else { r.best_x.clone().or(r.last_iterate.clone()).unwrap_or(r.x.clone()) };
    let tr = trajectories(&nlp, &x);
    write_trajectories(&nlp, &tr, &out).map_err(|e| format!("{}: {e}", out.display()))?;
    let tf = x[nlp.final_time()];
    let distance = s.speed * tf;
    let stance = stance_percent(&tr, 20.0);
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
        "cost_of_transport": cost_of_transport(&tr, mass, distance),
        "solve_seconds": r.seconds,
        "evaluation_seconds": r.eval_seconds,
        "n_variables": nlp.n_variables(),
        "n_constraints": nlp.n_constraints(),
    });
    std::fs::write(out.join("summary.json"), serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?)
        .map_err(|e| e.to_string())?;
    println!(
        "{}: {} after {} iterations, objective {:.4}, {:.1} s; results in {}",
        model_path.display(),
        r.status,
        r.iterations,
        summary["objective"],
        r.seconds,
        out.display()
    );
    Ok(())
}
