//! SIM.toml ([`SimConfig`]) resolved into the problem's settings
//! ([`SimulationSettings`]) and the solve's ([`SolveSettings`]), every range
//! checked; and back, for the `settings.toml` that repeats a run.

use crate::personalization::PersonalizationChoice;
use crate::solve_settings::SolveSettings;
use crate::strategy::Strategy;
use predgait_formats::sim_config::{
    ActivationDynamicsName, BoundsRow, ContactSection, DistanceEntry, GaitCycle, Hessian, IpoptSection, MetabolicModelName,
    MuscleCurvesName, ObjectiveScaling, PerStage, SimulationSection, StrategyName, WeightsSection,
};
use predgait_formats::{FormatError, SimConfig};
use predgait_ipopt::OptionValue;
use predgait_model::activation::ActivationModel;
use predgait_ocp::bounds::{CoordinateBounds, CoordinateBoundsSource};
use predgait_ocp::setup::{ContactOverride, DistanceSpec, MetabolicModel, MuscleCurvesChoice, SimulationSettings};
use std::collections::BTreeMap;
use std::path::Path;

/// Read SIM.toml and resolve it over predgait's defaults (tables named in it
/// are relative to its folder).
pub fn read_config(path: &Path) -> Result<(SimulationSettings, SolveSettings), FormatError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| FormatError::new(&file, "", e.to_string()))?;
    let config = SimConfig::parse(&text, &file)?;
    resolve(&config, path)
}

/// `config` over predgait's defaults; `path` is the file it came from (for
/// errors and the tables it names).
pub fn resolve(config: &SimConfig, path: &Path) -> Result<(SimulationSettings, SolveSettings), FormatError> {
    let file = path.display().to_string();
    let c = Check { file: &file };
    let mut s = SimulationSettings::default();
    resolve_simulation(&config.simulation, path, &c, &mut s)?;
    resolve_contact(&config.contact, &c, &mut s)?;
    resolve_weights(&config.weights, &c, &mut s)?;
    let solve = resolve_solve(&config.ipopt, &c)?;

    let overrides = config
        .coordinate_bounds
        .iter()
        .map(|(name, row)| {
            let key = |k: &str| format!("coordinate_bounds.{name}.{k}");
            Ok(CoordinateBounds {
                coordinate: name.clone(),
                q: row.q.map(|p| c.pair(p, &key("q"))).transpose()?,
                qdot: row.qdot.map(|p| c.pair(p, &key("qdot"))).transpose()?,
                qddot: row.qddot.map(|p| c.pair(p, &key("qddot"))).transpose()?,
            })
        })
        .collect::<Result<Vec<_>, FormatError>>()?;
    predgait_ocp::bounds::merge(&mut s.coordinate_bounds, &overrides);
    // Rows typed in the config must name the model's coordinates (checked when the problem is
    // built); a table (PredSim's, or a CSV in its layout) may have rows for others.
    s.user_coordinate_bounds = config.coordinate_bounds.keys().cloned().collect();
    for (m, &v) in &config.specific_tensions {
        // MPa in the file (PredSim's unit), Pa in the settings.
        override_row(&mut s.specific_tensions, m, c.positive(v, &format!("specific_tensions.{m}"))? * 1e6);
    }
    for (m, &v) in &config.slow_twitch_ratios {
        let key = format!("slow_twitch_ratios.{m}");
        c.require((0.0..=1.0).contains(&c.finite(v, &key)?), &key, format!("expected a slow-twitch fibre ratio in [0, 1], found {v}"))?;
        override_row(&mut s.slow_twitch_ratios, m, v);
    }
    s.distance_constraints =
        config.distance.iter().enumerate().map(|(i, d)| distance(d, i, config.simulation.body_height, &c)).collect::<Result<_, _>>()?;
    Ok((s, solve))
}

/// The fastest imposed speed accepted (m/s): above sprinting (~10 m/s).
pub const MAX_SPEED: f64 = 12.0;

/// `v` if it is at most [`MAX_SPEED`]; else why not.
pub fn speed_limit(v: f64) -> Result<f64, String> {
    if v <= MAX_SPEED {
        Ok(v)
    } else {
        Err(format!("expected a walking or running speed of at most {MAX_SPEED} m/s, found {v}"))
    }
}

/// Range checks that name the file and key.
struct Check<'a> {
    file: &'a str,
}

impl Check<'_> {
    fn err(&self, key: &str, message: impl Into<String>) -> FormatError {
        FormatError::new(self.file, key, message)
    }
    fn require(&self, ok: bool, key: &str, message: impl Into<String>) -> Result<(), FormatError> {
        if ok {
            Ok(())
        } else {
            Err(self.err(key, message))
        }
    }
    fn finite(&self, v: f64, key: &str) -> Result<f64, FormatError> {
        self.require(v.is_finite(), key, format!("expected a finite number, found {v}"))?;
        Ok(v)
    }
    fn positive(&self, v: f64, key: &str) -> Result<f64, FormatError> {
        self.require(self.finite(v, key)? > 0.0, key, format!("expected a positive number, found {v}"))?;
        Ok(v)
    }
    fn non_negative(&self, v: f64, key: &str) -> Result<f64, FormatError> {
        self.require(self.finite(v, key)? >= 0.0, key, format!("expected a number ≥ 0, found {v}"))?;
        Ok(v)
    }
    /// A walking or running speed: in (0, MAX_SPEED] m/s.
    fn speed(&self, v: f64, key: &str) -> Result<f64, FormatError> {
        speed_limit(self.positive(v, key)?).map_err(|m| self.err(key, m))
    }
    /// [lower, upper] with lower ≤ upper.
    fn pair(&self, p: [f64; 2], key: &str) -> Result<[f64; 2], FormatError> {
        self.finite(p[0], key)?;
        self.finite(p[1], key)?;
        self.require(p[0] <= p[1], key, format!("lower bound {} exceeds upper bound {}", p[0], p[1]))?;
        Ok(p)
    }
    fn positive_pair(&self, p: [f64; 2], key: &str) -> Result<[f64; 2], FormatError> {
        let p = self.pair(p, key)?;
        self.require(p[0] > 0.0, key, format!("expected positive bounds, found [{}, {}]", p[0], p[1]))?;
        Ok(p)
    }
    fn mesh(&self, n: usize, key: &str) -> Result<usize, FormatError> {
        self.require(n >= 2, key, format!("expected an integer ≥ 2, found {n}"))?;
        Ok(n)
    }
    fn table(
        &self,
        t: &BTreeMap<String, f64>,
        key: &str,
        check: fn(&Self, f64, &str) -> Result<f64, FormatError>,
    ) -> Result<Vec<(String, f64)>, FormatError> {
        t.iter().map(|(n, &v)| Ok((n.clone(), check(self, v, &format!("{key}.{n}"))?))).collect()
    }
}

fn resolve_simulation(t: &SimulationSection, path: &Path, c: &Check, s: &mut SimulationSettings) -> Result<(), FormatError> {
    let key = |k: &str| format!("simulation.{k}");
    if let Some(g) = t.gait_cycle {
        s.half_cycle = g == GaitCycle::Half;
    }
    if let Some(n) = t.mesh_intervals {
        s.mesh_intervals = c.mesh(n, &key("mesh_intervals"))?;
    }
    if let Some(v) = t.speed {
        s.speed = c.speed(v, &key("speed"))?;
    }
    if let Some(p) = t.final_time_bounds {
        s.final_time_bounds = c.positive_pair(p, &key("final_time_bounds"))?;
    }
    if let Some(p) = t.activation_bounds {
        let k = key("activation_bounds");
        let p = c.pair(p, &k)?;
        c.require(p[0] >= 0.0 && p[1] <= 1.0, &k, format!("expected bounds within [0, 1], found [{}, {}]", p[0], p[1]))?;
        s.activation_bounds = p;
    }
    if let Some(v) = t.velocity_bound_factor {
        s.velocity_bound_factor = c.positive(v, &key("velocity_bound_factor"))?;
    }
    if let Some(v) = t.acceleration_bound_factor {
        s.acceleration_bound_factor = c.positive(v, &key("acceleration_bound_factor"))?;
    }
    if let Some(p) = t.pelvis_height_factors {
        s.pelvis_height_factors = c.positive_pair(p, &key("pelvis_height_factors"))?;
    }
    if let Some(p) = t.pelvis_height_bounds {
        s.pelvis_height_bounds = Some(c.positive_pair(p, &key("pelvis_height_bounds"))?);
    }
    if let Some(h) = t.body_height {
        c.positive(h, &key("body_height"))?;
    }
    if let Some(v) = t.joint_damping {
        s.joint_damping = c.non_negative(v, &key("joint_damping"))?;
    }
    if let Some(m) = &t.coordinate_damping {
        s.coordinate_damping = c.table(m, &key("coordinate_damping"), Check::non_negative)?;
    }
    if let Some(m) = &t.coordinate_stiffness {
        s.coordinate_stiffness = c.table(m, &key("coordinate_stiffness"), Check::non_negative)?;
    }
    if let Some(m) = &t.remove_muscles {
        s.removed_muscles = m.clone();
    }
    if let Some(j) = &t.arm_base_joints {
        s.arm_base_joints = Some(j.clone());
    }
    if let Some(name) = &t.coordinate_bounds {
        s.coordinate_bounds = match CoordinateBoundsSource::parse(name) {
            Some(src) => src.rows(),
            None => table_file(path, name, &key("coordinate_bounds"), predgait_ocp::bounds::read_csv)?,
        }
    }
    if let Some(b) = t.predsim_limit_torques {
        s.predsim_limit_torques = b;
    }
    if let Some(k) = t.tendon_stiffness {
        s.tendon_stiffness = Some(c.positive(k, &key("tendon_stiffness"))?);
    }
    if let Some(m) = &t.tendon_stiffness_scale {
        s.tendon_stiffness_scale = c.table(m, &key("tendon_stiffness_scale"), Check::positive)?;
    }
    if let Some(v) = t.activation_dynamics_smoothing {
        s.activation_dynamics_smoothing = c.positive(v, &key("activation_dynamics_smoothing"))?;
    }
    if let Some(v) = t.metabolic_smoothing {
        s.metabolic_smoothing = c.positive(v, &key("metabolic_smoothing"))?;
    }
    if let Some(a) = t.activation_dynamics {
        s.activation_model = match a {
            ActivationDynamicsName::Predsim => ActivationModel::DeGroote2009,
            ActivationDynamicsName::DeGroote2016 => ActivationModel::DeGroote2016,
        };
    }
    if let Some(c) = t.muscle_curves {
        s.muscle_curves = match c {
            MuscleCurvesName::Predsim => MuscleCurvesChoice::PredSim,
            MuscleCurvesName::Opensim => MuscleCurvesChoice::OpenSim,
        };
    }
    if let Some(m) = t.metabolic_model {
        s.metabolic_model = match m {
            MetabolicModelName::Predsim => MetabolicModel::PredSim,
            MetabolicModelName::Opensim => MetabolicModel::OpenSim,
        };
    }
    if let Some(v) = t.specific_tension {
        s.specific_tension = c.positive(v, &key("specific_tension"))?;
    }
    if let Some(name) = &t.specific_tensions {
        s.specific_tensions = if name == "predsim-2024" {
            predgait_ocp::specific_tension::predsim_2024_specific_tensions()
        } else {
            muscle_table(path, name, &key("specific_tensions"), predgait_ocp::specific_tension::predsim_specific_tensions, |t, f| {
                predgait_ocp::specific_tension::read_specific_tensions_csv(t, f)
            })?
        };
    }
    if let Some(name) = &t.slow_twitch_ratios {
        s.slow_twitch_ratios =
            muscle_table(path, name, &key("slow_twitch_ratios"), predgait_ocp::slow_twitch::predsim_slow_twitch_ratios, |t, f| {
                predgait_ocp::slow_twitch::read_slow_twitch_csv(t, f)
            })?;
    }
    if let Some(v) = t.guess_final_time {
        s.guess_final_time = Some(c.positive(v, &key("guess_final_time"))?);
    }
    if let Some(v) = t.guess_pelvis_height {
        s.guess_pelvis_height = Some(c.positive(v, &key("guess_pelvis_height"))?);
    }
    if let Some(n) = t.output_cycles {
        c.require(n >= 1, &key("output_cycles"), format!("expected an integer ≥ 1, found {n}"))?;
        s.output_cycles = n;
    }
    Ok(())
}

fn resolve_contact(t: &ContactSection, c: &Check, s: &mut SimulationSettings) -> Result<(), FormatError> {
    let positive = |v: Option<f64>, k: &str| v.map(|v| c.positive(v, &format!("contact.{k}"))).transpose();
    let non_negative = |v: Option<f64>, k: &str| v.map(|v| c.non_negative(v, &format!("contact.{k}"))).transpose();
    s.contact = ContactOverride {
        stiffness: positive(t.stiffness, "stiffness")?,
        dissipation: non_negative(t.dissipation, "dissipation")?,
        static_friction: non_negative(t.static_friction, "static_friction")?,
        dynamic_friction: non_negative(t.dynamic_friction, "dynamic_friction")?,
        viscous_friction: non_negative(t.viscous_friction, "viscous_friction")?,
        transition_velocity: positive(t.transition_velocity, "transition_velocity")?,
    };
    Ok(())
}

fn resolve_weights(t: &WeightsSection, c: &Check, s: &mut SimulationSettings) -> Result<(), FormatError> {
    let w = &mut s.weights;
    let weight = |v: Option<f64>, target: &mut f64, k: &str| -> Result<(), FormatError> {
        if let Some(v) = v {
            *target = c.non_negative(v, &format!("weights.{k}"))?;
        }
        Ok(())
    };
    weight(t.metabolic, &mut w.metabolic, "metabolic")?;
    weight(t.activation, &mut w.activation, "activation")?;
    weight(t.joint_acceleration, &mut w.joint_acceleration, "joint_acceleration")?;
    weight(t.passive_torque, &mut w.passive_torque, "passive_torque")?;
    weight(t.actuator_excitation, &mut w.actuator_excitation, "actuator_excitation")?;
    weight(t.slack, &mut w.slack, "slack")?;
    // The subject scale factors of eq. 2–3 multiply a term: 0 would drop it.
    for (v, target, k) in [(t.s1, &mut w.s1, "s1"), (t.s4, &mut w.s4, "s4")] {
        if let Some(v) = v {
            *target = c.positive(v, &format!("weights.{k}"))?;
        }
    }
    if let Some(p) = t.metabolic_exponent {
        c.require(p >= 1, "weights.metabolic_exponent", format!("expected an integer ≥ 1, found {p}"))?;
        w.metabolic_exponent = p;
    }
    if let Some(b) = t.metabolic_per_muscle {
        w.metabolic_per_muscle = b;
    }
    Ok(())
}

fn resolve_solve(t: &IpoptSection, c: &Check) -> Result<SolveSettings, FormatError> {
    let mut ip = SolveSettings::default();
    Strategy::named(t.strategy.unwrap_or(StrategyName::Predsim)).apply(&mut ip);
    if let Some(v) = t.tol {
        ip.tol = c.positive(v, "ipopt.tol")?;
    }
    if let Some(v) = t.constr_viol_tol {
        ip.constr_viol_tol = Some(c.positive(v, "ipopt.constr_viol_tol")?);
    }
    if let Some(n) = t.max_iter {
        c.require(n >= 0, "ipopt.max_iter", format!("expected an integer ≥ 0, found {n}"))?;
        ip.max_iter = n;
    }
    if let Some(m) = &t.mu_strategy {
        c.require(
            ["adaptive", "monotone"].contains(&m.as_str()),
            "ipopt.mu_strategy",
            format!("expected \"adaptive\" or \"monotone\", found \"{m}\""),
        )?;
        ip.mu_strategy = m.clone();
    }
    if let Some(h) = t.hessian {
        ip.exact_hessian = h == Hessian::Exact;
    }
    if let Some(o) = t.objective_scaling {
        ip.predsim_objective_scaling = o == ObjectiveScaling::Predsim;
    }
    if let Some(b) = t.log {
        ip.log = b;
    }
    if let Some(b) = t.carry_inertia_correction {
        ip.carry_inertia_correction = b;
    }
    if let Some(b) = t.quasi_random_half_cycle {
        ip.quasi_random_half_cycle = b;
    }
    if let Some(v) = t.divergence_dual_infeasibility {
        ip.divergence.0 = c.positive(v, "ipopt.divergence_dual_infeasibility")?;
    }
    if let Some(k) = t.divergence_iterations {
        c.require(k >= 1, "ipopt.divergence_iterations", format!("expected an integer ≥ 1, found {k}"))?;
        ip.divergence.1 = k;
    }
    if let Some(v) = t.time_limit {
        ip.time_limit = Some(c.positive(v, "ipopt.time_limit")?);
    }
    if let Some(v) = t.stall_factor {
        ip.stall.factor = c.positive(v, "ipopt.stall_factor")?;
    }
    if let Some(v) = t.stall_min_seconds {
        ip.stall.min_seconds = c.positive(v, "ipopt.stall_min_seconds")?;
    }
    if let Some(v) = t.stall_startup_seconds {
        ip.stall.startup_seconds = c.positive(v, "ipopt.stall_startup_seconds")?;
    }
    if let Some(stages) = &t.mesh_continuation {
        ip.mesh_continuation = stages.iter().map(|&n| c.mesh(n, "ipopt.mesh_continuation")).collect::<Result<_, _>>()?;
    }
    if let Some(h) = &t.mesh_continuation_hessian {
        ip.coarse_exact_hessian = h.values().iter().map(|&h| h == Hessian::Exact).collect();
    }
    if let Some(v) = t.mesh_continuation_tol {
        ip.coarse_tol = Some(c.positive(v, "ipopt.mesh_continuation_tol")?);
    }
    for (k, v) in &t.options {
        let value = option_value(k, v, c, "ipopt.options", false)?;
        set_option(&mut ip.options, k, value);
    }
    for (k, v) in &t.mesh_continuation_options {
        let values = match v {
            toml::Value::Array(list) if !list.is_empty() => {
                list.iter().map(|x| option_value(k, x, c, "ipopt.mesh_continuation_options", true)).collect::<Result<_, _>>()?
            }
            v => vec![option_value(k, v, c, "ipopt.mesh_continuation_options", true)?],
        };
        set_option(&mut ip.coarse_options, k, values);
    }
    if let Some(m) = t.mesh_continuation_memory {
        c.require(m >= 1, "ipopt.mesh_continuation_memory", format!("expected an integer ≥ 1, found {m}"))?;
        set_option(&mut ip.coarse_options, "limited_memory_max_history", vec![OptionValue::Int(m)]);
    }
    let ns = ip.mesh_continuation.len();
    let nh = ip.coarse_exact_hessian.len();
    let given = if t.mesh_continuation_hessian.is_some() { "" } else { " (the strategy's; set ipopt.mesh_continuation_hessian)" };
    c.require(
        nh <= 1 || nh == ns,
        "ipopt.mesh_continuation_hessian",
        format!("{nh} Hessians{given} for {ns} mesh_continuation stages (give one for all, or one per stage)"),
    )?;
    for (k, values) in &ip.coarse_options {
        c.require(
            values.len() <= 1 || values.len() == ns,
            &format!("ipopt.mesh_continuation_options.{k}"),
            format!(
                "{} values{} for {ns} mesh_continuation stages (give one for all, or one per stage)",
                values.len(),
                if t.mesh_continuation_options.contains_key(k) { "" } else { " (the strategy's; set it for your stages)" }
            ),
        )?;
    }
    Ok(ip)
}

/// Replace the option of that name, or add it.
fn set_option<T>(options: &mut Vec<(String, T)>, name: &str, value: T) {
    match options.iter_mut().find(|(k, _)| k == name) {
        Some(o) => o.1 = value,
        None => options.push((name.to_string(), value)),
    }
}

/// An IPOPT option's value from TOML (strings, integers, floats; true/false
/// as yes/no). Options predgait sets itself, or that would abort or break
/// the solve, are refused with the reason.
fn option_value(k: &str, v: &toml::Value, c: &Check, table: &str, coarse: bool) -> Result<OptionValue, FormatError> {
    let key = format!("{table}.{k}");
    match k {
        "tol" if coarse => return Err(c.err(&key, "set it as ipopt.mesh_continuation_tol")),
        "tol" | "max_iter" | "mu_strategy" | "constr_viol_tol" => return Err(c.err(&key, format!("set it as ipopt.{k}"))),
        "hessian_approximation" => {
            let hessian = if coarse { "mesh_continuation_hessian" } else { "hessian" };
            return Err(c.err(&key, format!("set ipopt.{hessian} = \"exact\" or \"limited-memory\"")));
        }
        "print_level" | "file_print_level" | "output_file" => return Err(c.err(&key, "predgait prints its own progress; not settable")),
        _ => {}
    }
    let value = match v {
        toml::Value::String(s) => OptionValue::Str(s.clone()),
        toml::Value::Integer(i) => OptionValue::Int(i32::try_from(*i).map_err(|_| c.err(&key, format!("{i} is out of range")))?),
        toml::Value::Float(x) if x.is_finite() => OptionValue::Num(*x),
        toml::Value::Boolean(b) => OptionValue::from(*b),
        _ if coarse => return Err(c.err(&key, "expected a string, integer, float or true/false, or a list of them (one per stage)")),
        _ => return Err(c.err(&key, "expected a string, integer, float or true/false")),
    };
    // IPOPT 3.11.9 aborts the whole process with this scaling method.
    if k == "nlp_scaling_method"
        && matches!(&value, OptionValue::Str(s) if s == "equilibration-based")
        && predgait_ipopt::IPOPT_VERSION.starts_with("3.11")
    {
        return Err(c.err(&key, format!("\"equilibration-based\" aborts IPOPT {}", predgait_ipopt::IPOPT_VERSION)));
    }
    Ok(value)
}

/// A distance constraint; one given for a reference height scales with the body height.
fn distance(d: &DistanceEntry, i: usize, body_height: Option<f64>, c: &Check) -> Result<DistanceSpec, FormatError> {
    let k = format!("distance[{}]", i + 1);
    let (mut min, mut max) = (c.non_negative(d.min, &format!("{k}.min"))?, c.finite(d.max, &format!("{k}.max"))?);
    c.require(min <= max, &k, format!("min {min} exceeds max {max}"))?;
    let point = |p: Option<[f64; 3]>, name: &str| -> Result<[f64; 3], FormatError> {
        let p = p.unwrap_or([0.0; 3]);
        for x in p {
            c.finite(x, &format!("{k}.{name}"))?;
        }
        Ok(p)
    };
    if let Some(r) = d.reference_height {
        c.positive(r, &format!("{k}.reference_height"))?;
        let h =
            body_height.ok_or_else(|| c.err(&format!("{k}.reference_height"), "needs simulation.body_height (the subject's height, m)"))?;
        min *= h / r;
        max *= h / r;
    }
    Ok(DistanceSpec {
        body_a: d.body_a.clone(),
        point_a: point(d.point_a, "point_a")?,
        body_b: d.body_b.clone(),
        point_b: point(d.point_b, "point_b")?,
        min,
        max,
    })
}

/// A CSV table named by `key` of the config at `config`, relative to its folder.
fn table_file<T>(config: &Path, name: &str, key: &str, parse: impl Fn(&str, &str) -> Result<T, String>) -> Result<T, FormatError> {
    let file = config.display().to_string();
    let csv = config.parent().unwrap_or(Path::new(".")).join(name);
    let text = std::fs::read_to_string(&csv).map_err(|e| FormatError::new(&file, key, format!("{}: {e}", csv.display())))?;
    parse(&text, &csv.display().to_string()).map_err(|e| FormatError::new(&file, key, e))
}

/// A per-muscle table: "predsim" (PredSim's), "none", or a CSV file beside the config.
fn muscle_table(
    config: &Path,
    name: &str,
    key: &str,
    predsim: fn() -> Vec<(String, f64)>,
    csv: impl Fn(&str, &str) -> Result<Vec<(String, f64)>, String>,
) -> Result<Vec<(String, f64)>, FormatError> {
    match name {
        "predsim" => Ok(predsim()),
        "none" => Ok(Vec::new()),
        _ => table_file(config, name, key, csv),
    }
}

fn override_row(rows: &mut Vec<(String, f64)>, name: &str, value: f64) {
    match rows.iter_mut().find(|r| r.0 == name) {
        Some(r) => r.1 = value,
        None => rows.push((name.to_string(), value)),
    }
}

/// The resolved settings as a SIM.toml that repeats them exactly: every
/// value explicit, the tables (coordinate bounds, specific tensions,
/// slow-twitch ratios) written out, the strategy expanded into its options.
pub fn to_config(s: &SimulationSettings, ip: &SolveSettings) -> SimConfig {
    let (bounds_source, bounds_rows) = bounds_for_file(&s.coordinate_bounds);
    let map = |v: &[(String, f64)]| v.iter().cloned().collect::<BTreeMap<_, _>>();
    let simulation = SimulationSection {
        gait_cycle: Some(if s.half_cycle { GaitCycle::Half } else { GaitCycle::Full }),
        mesh_intervals: Some(s.mesh_intervals),
        speed: Some(s.speed),
        final_time_bounds: Some(s.final_time_bounds),
        activation_bounds: Some(s.activation_bounds),
        velocity_bound_factor: Some(s.velocity_bound_factor),
        acceleration_bound_factor: Some(s.acceleration_bound_factor),
        pelvis_height_factors: Some(s.pelvis_height_factors),
        pelvis_height_bounds: s.pelvis_height_bounds,
        body_height: None,
        joint_damping: Some(s.joint_damping),
        coordinate_damping: (!s.coordinate_damping.is_empty()).then(|| map(&s.coordinate_damping)),
        coordinate_stiffness: (!s.coordinate_stiffness.is_empty()).then(|| map(&s.coordinate_stiffness)),
        remove_muscles: (!s.removed_muscles.is_empty()).then(|| s.removed_muscles.clone()),
        arm_base_joints: s.arm_base_joints.clone(),
        coordinate_bounds: Some(bounds_source.into()),
        predsim_limit_torques: Some(s.predsim_limit_torques),
        tendon_stiffness: s.tendon_stiffness,
        tendon_stiffness_scale: (!s.tendon_stiffness_scale.is_empty()).then(|| map(&s.tendon_stiffness_scale)),
        activation_dynamics: Some(match s.activation_model {
            ActivationModel::DeGroote2009 => ActivationDynamicsName::Predsim,
            ActivationModel::DeGroote2016 => ActivationDynamicsName::DeGroote2016,
        }),
        activation_dynamics_smoothing: Some(s.activation_dynamics_smoothing),
        metabolic_smoothing: Some(s.metabolic_smoothing),
        muscle_curves: Some(match s.muscle_curves {
            MuscleCurvesChoice::PredSim => MuscleCurvesName::Predsim,
            MuscleCurvesChoice::OpenSim => MuscleCurvesName::Opensim,
        }),
        metabolic_model: Some(match s.metabolic_model {
            MetabolicModel::PredSim => MetabolicModelName::Predsim,
            MetabolicModel::OpenSim => MetabolicModelName::Opensim,
        }),
        specific_tension: Some(s.specific_tension),
        specific_tensions: Some("none".into()),
        slow_twitch_ratios: Some("none".into()),
        guess_final_time: s.guess_final_time,
        guess_pelvis_height: s.guess_pelvis_height,
        output_cycles: Some(s.output_cycles),
    };
    let k = &s.contact;
    let contact = ContactSection {
        stiffness: k.stiffness,
        dissipation: k.dissipation,
        static_friction: k.static_friction,
        dynamic_friction: k.dynamic_friction,
        viscous_friction: k.viscous_friction,
        transition_velocity: k.transition_velocity,
    };
    let w = &s.weights;
    let weights = WeightsSection {
        metabolic: Some(w.metabolic),
        metabolic_exponent: Some(w.metabolic_exponent),
        metabolic_per_muscle: Some(w.metabolic_per_muscle),
        activation: Some(w.activation),
        joint_acceleration: Some(w.joint_acceleration),
        passive_torque: Some(w.passive_torque),
        actuator_excitation: Some(w.actuator_excitation),
        slack: Some(w.slack),
        s1: Some(w.s1),
        s4: Some(w.s4),
    };
    let hessian = |exact: bool| if exact { Hessian::Exact } else { Hessian::LimitedMemory };
    let ipopt = IpoptSection {
        strategy: Some(StrategyName::Predsim),
        tol: Some(ip.tol),
        constr_viol_tol: ip.constr_viol_tol,
        max_iter: Some(ip.max_iter),
        mu_strategy: Some(ip.mu_strategy.clone()),
        hessian: Some(hessian(ip.exact_hessian)),
        objective_scaling: Some(if ip.predsim_objective_scaling { ObjectiveScaling::Predsim } else { ObjectiveScaling::Ipopt }),
        log: ip.log.then_some(true),
        carry_inertia_correction: ip.carry_inertia_correction.then_some(true),
        quasi_random_half_cycle: ip.quasi_random_half_cycle.then_some(true),
        mesh_continuation: (!ip.mesh_continuation.is_empty()).then(|| ip.mesh_continuation.clone()),
        mesh_continuation_hessian: (!ip.coarse_exact_hessian.is_empty())
            .then(|| PerStage::Each(ip.coarse_exact_hessian.iter().map(|&e| hessian(e)).collect())),
        mesh_continuation_tol: ip.coarse_tol,
        mesh_continuation_memory: None,
        divergence_dual_infeasibility: Some(ip.divergence.0),
        divergence_iterations: Some(ip.divergence.1),
        time_limit: ip.time_limit,
        stall_factor: Some(ip.stall.factor),
        stall_min_seconds: Some(ip.stall.min_seconds),
        stall_startup_seconds: Some(ip.stall.startup_seconds),
        options: ip.options.iter().map(|(k, v)| (k.clone(), toml_value(v))).collect(),
        mesh_continuation_options: ip
            .coarse_options
            .iter()
            .map(|(k, values)| {
                (
                    k.clone(),
                    match values.as_slice() {
                        [one] => toml_value(one),
                        each => toml::Value::Array(each.iter().map(toml_value).collect()),
                    },
                )
            })
            .collect(),
    };
    SimConfig {
        simulation,
        contact,
        weights,
        ipopt,
        coordinate_bounds: bounds_rows
            .into_iter()
            .map(|r| (r.coordinate.clone(), BoundsRow { q: r.q, qdot: r.qdot, qddot: r.qddot }))
            .collect(),
        // Pa in the settings, MPa in the file.
        specific_tensions: s.specific_tensions.iter().map(|(m, v)| (m.clone(), v / 1e6)).collect(),
        slow_twitch_ratios: map(&s.slow_twitch_ratios),
        distance: s
            .distance_constraints
            .iter()
            .map(|d| DistanceEntry {
                body_a: d.body_a.clone(),
                point_a: Some(d.point_a),
                body_b: d.body_b.clone(),
                point_b: Some(d.point_b),
                min: d.min,
                max: d.max,
                reference_height: None,
            })
            .collect(),
    }
}

/// The coordinate bounds as settings.toml writes them: over PredSim's table
/// (the rows begin with its rows, in its order), `"predsim"` and the rows
/// that differ from it or extend it (the config's own); otherwise `"model"`
/// and every row.
fn bounds_for_file(rows: &[CoordinateBounds]) -> (&'static str, Vec<&CoordinateBounds>) {
    let table = CoordinateBoundsSource::PredSim.rows();
    if rows.len() >= table.len() && rows.iter().zip(&table).all(|(r, t)| r.coordinate == t.coordinate) {
        ("predsim", rows.iter().enumerate().filter(|&(i, r)| table.get(i) != Some(r)).map(|(_, r)| r).collect())
    } else {
        ("model", rows.iter().collect())
    }
}

fn toml_value(v: &OptionValue) -> toml::Value {
    match v {
        OptionValue::Str(s) => toml::Value::String(s.clone()),
        OptionValue::Int(i) => toml::Value::Integer(i64::from(*i)),
        OptionValue::Num(x) => toml::Value::Float(*x),
    }
}

/// settings.toml: the resolved settings with the model, the guess, the
/// personalization they came from and its parameters as comments. The
/// personalized parameters are not settings: a run repeats only with the
/// same `--personalization` and `--variant`, which the first comment names.
pub fn settings_toml(
    s: &SimulationSettings,
    ip: &SolveSettings,
    model: &Path,
    guess: &str,
    personalization: Option<&PersonalizationChoice>,
) -> String {
    let repeat = match personalization {
        Some(p) => format!("repeat with --config this file --personalization \"{}\" --variant {}", p.file.display(), p.variant),
        None => "repeat with --config this file".to_string(),
    };
    let mut out = format!("# predgait simulate settings ({repeat})\n# model = \"{}\"\n# guess = \"{guess}\"\n", model.display());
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
    out + "\n" + &to_config(s, ip).to_toml()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A personalized run's settings name the personalization that repeats it:
    /// its parameters are comments, not settings.
    #[test]
    fn a_personalized_runs_settings_name_its_personalization() {
        let (s, ip) = resolve_text("[ipopt]\nstrategy = \"2d\"\n").unwrap();
        let choice = PersonalizationChoice { file: "out/personalized/BCN_CP1/personalization.json".into(), variant: "W".into() };
        let text = settings_toml(&s, &ip, Path::new("W.osim"), "quasi-random", Some(&choice));
        assert!(text.starts_with(
            "# predgait simulate settings (repeat with --config this file --personalization \"out/personalized/BCN_CP1/personalization.json\" --variant W)\n"
        ));
        let plain = settings_toml(&s, &ip, Path::new("W.osim"), "quasi-random", None);
        assert!(plain.starts_with("# predgait simulate settings (repeat with --config this file)\n"));
        // The header's first line is all that differs.
        assert_eq!(text.split_once('\n').unwrap().1, plain.split_once('\n').unwrap().1);
    }

    fn examples() -> Vec<std::path::PathBuf> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
        let mut files: Vec<_> =
            std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|e| e == "toml")).collect();
        files.sort();
        files
    }

    /// Every example configuration reads, and the settings.toml written from
    /// it reads back to the same settings.
    #[test]
    fn example_configurations_read_and_round_trip() {
        let files = examples();
        assert!(files.len() >= 4, "examples: {files:?}");
        let dir = std::env::temp_dir().join(format!("predgait-sim-examples-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let model = Path::new("model.osim");
        for file in &files {
            let (s, ip) = read_config(file).unwrap_or_else(|e| panic!("{e}"));
            let written = settings_toml(&s, &ip, model, "quasi-random", None);
            let again = dir.join(file.file_name().unwrap());
            std::fs::write(&again, &written).unwrap();
            let (s2, ip2) = read_config(&again).unwrap_or_else(|e| panic!("{} written back: {e}", file.display()));
            assert_eq!(settings_toml(&s2, &ip2, model, "quasi-random", None), written, "{}", file.display());
            assert_eq!(ip2, ip, "{}", file.display());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn resolve_text(text: &str) -> Result<(SimulationSettings, SolveSettings), FormatError> {
        resolve(&SimConfig::parse(text, "SIM.toml")?, Path::new("SIM.toml"))
    }

    #[test]
    fn out_of_range_values_are_refused_naming_the_key() {
        for (text, key) in [
            ("[simulation]\nspeed = -1.0\n", "simulation.speed"),
            ("[simulation]\nspeed = 1000.0\n", "simulation.speed"),
            ("[simulation]\nfinal_time_bounds = [0.0, 0.0]\n", "simulation.final_time_bounds"),
            ("[simulation]\nactivation_bounds = [-1.0, 2.0]\n", "simulation.activation_bounds"),
            ("[simulation]\nmesh_intervals = 1\n", "simulation.mesh_intervals"),
            ("[simulation]\noutput_cycles = 0\n", "simulation.output_cycles"),
            ("[simulation]\njoint_damping = -0.1\n", "simulation.joint_damping"),
            ("[simulation]\ncoordinate_stiffness = { mtp_angle = -25.0 }\n", "simulation.coordinate_stiffness.mtp_angle"),
            ("[contact]\nstiffness = -1.0\n", "contact.stiffness"),
            ("[contact]\nstatic_friction = -0.8\n", "contact.static_friction"),
            ("[weights]\nmetabolic = -500.0\n", "weights.metabolic"),
            ("[weights]\ns1 = 0.0\n", "weights.s1"),
            ("[weights]\ns4 = -2.0\n", "weights.s4"),
            ("[ipopt]\ntol = 0.0\n", "ipopt.tol"),
            ("[ipopt]\nmax_iter = -3\n", "ipopt.max_iter"),
            ("[ipopt]\nstall_factor = 0.0\n", "ipopt.stall_factor"),
            ("[ipopt]\nstall_min_seconds = -5.0\n", "ipopt.stall_min_seconds"),
            ("[ipopt]\nstall_startup_seconds = inf\n", "ipopt.stall_startup_seconds"),
            (
                "[ipopt]\nmesh_continuation = [10, 20]\nmesh_continuation_hessian = [\"exact\", \"exact\", \"exact\"]\n",
                "ipopt.mesh_continuation_hessian",
            ),
            ("[ipopt.options]\nhessian_approximation = \"exact\"\n", "ipopt.options.hessian_approximation"),
            (
                "[[distance]]\nbody_a = \"a\"\nbody_b = \"b\"\nmin = 0.1\nmax = 2.0\nreference_height = 1.7\n",
                "distance[1].reference_height",
            ),
            ("[slow_twitch_ratios]\nsoleus_r = 1.5\n", "slow_twitch_ratios.soleus_r"),
        ] {
            let e = resolve_text(text).err().unwrap_or_else(|| panic!("accepted: {text}"));
            assert_eq!(e.field, key, "{text}: {e}");
            assert!(e.to_string().starts_with("SIM.toml: "), "{e}");
        }
    }

    #[test]
    fn the_stall_rule_is_read_and_written_back() {
        let (_, plain) = resolve_text("").unwrap();
        assert_eq!(plain.stall, crate::solve_settings::STALL);
        let (s, ip) = resolve_text("[ipopt]\nstall_factor = 20.0\nstall_min_seconds = 30\nstall_startup_seconds = 90.5\n").unwrap();
        assert_eq!(ip.stall, crate::solve_settings::StallRule { factor: 20.0, min_seconds: 30.0, startup_seconds: 90.5 });
        let text = settings_toml(&s, &ip, Path::new("m.osim"), "quasi-random", None);
        assert!(text.contains("stall_factor = 20.0"), "{text}");
        assert_eq!(resolve_text(&text).unwrap().1, ip);
        let e = resolve_text("[ipopt]\nstall_factor = -2.0\n").unwrap_err().to_string();
        assert!(e.contains("ipopt.stall_factor") && e.contains("-2"), "{e}");
    }

    /// Over PredSim's table, settings.toml writes only the config's own rows,
    /// and those are the rows checked against the model.
    #[test]
    fn coordinate_bound_rows_typed_in_the_config_are_the_checked_ones() {
        let (s, ip) = resolve_text("[coordinate_bounds.knee_angle_r]\nq = [-2.0, 0.1]\n").unwrap();
        assert_eq!(s.user_coordinate_bounds, ["knee_angle_r"]);
        let c = to_config(&s, &ip);
        assert_eq!(c.simulation.coordinate_bounds.as_deref(), Some("predsim"));
        assert_eq!(c.coordinate_bounds.keys().collect::<Vec<_>>(), ["knee_angle_r"]);
        let (again, _) = resolve(&c, Path::new("settings.toml")).unwrap();
        assert_eq!(again.coordinate_bounds, s.coordinate_bounds);
        let (plain, _) = resolve_text("").unwrap();
        assert!(plain.user_coordinate_bounds.is_empty());
        assert!(to_config(&plain, &ip).coordinate_bounds.is_empty());
    }

    #[test]
    fn the_3d_strategy_is_refined_key_by_key() {
        let (_, preset) = resolve_text("[ipopt]\nstrategy = \"3d\"\n").unwrap();
        assert!(preset.exact_hessian && preset.predsim_objective_scaling && preset.carry_inertia_correction);
        assert_eq!(preset.mesh_continuation, vec![10]);
        assert_eq!(preset.coarse_exact_hessian, vec![false]);
        let (_, ip) = resolve_text(
            "[ipopt]\nstrategy = \"3d\"\nmesh_continuation = [20]\nmesh_continuation_memory = 3\n\n[ipopt.options]\nmumps_scaling = 77\n",
        )
        .unwrap();
        assert_eq!(ip.mesh_continuation, vec![20]);
        let get = |o: &[(String, Vec<OptionValue>)], k: &str| o.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone());
        assert_eq!(get(&ip.coarse_options, "limited_memory_max_history"), Some(vec![OptionValue::Int(3)]));
        assert_eq!(ip.options.iter().find(|(k, _)| k == "mumps_scaling").map(|(_, v)| v.clone()), Some(OptionValue::Int(77)));
        assert_eq!(ip.options.len(), preset.options.len());
        let (_, plain) = resolve_text("").unwrap();
        assert_eq!(plain, SolveSettings::default());
    }

    #[test]
    fn fewer_stages_than_the_strategy_has_hessians_ask_for_the_hessians() {
        let err = resolve_text("[ipopt]\nstrategy = \"2d\"\nmesh_continuation = [25]\n").unwrap_err().to_string();
        assert!(err.contains("2 Hessians (the strategy's; set ipopt.mesh_continuation_hessian) for 1 mesh_continuation stages"), "{err}");
        let err = resolve_text("[ipopt]\nstrategy = \"2d\"\nmesh_continuation = [25]\nmesh_continuation_hessian = \"exact\"\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("2 values (the strategy's; set it for your stages) for 1 mesh_continuation stages"), "{err}");
        let (_, ip) = resolve_text(
            "[ipopt]\nstrategy = \"3d\"\nmesh_continuation = [10, 25]\nmesh_continuation_hessian = [\"limited-memory\", \"exact\"]\n",
        )
        .unwrap();
        assert!(!ip.coarse_stage(0).exact_hessian && ip.coarse_stage(1).exact_hessian);
    }

    #[test]
    fn the_2d_strategy_is_the_3d_one_with_an_exact_25_interval_stage_and_a_lighter_fine_regularization() {
        let (_, two) = resolve_text("[ipopt]\nstrategy = \"2d\"\n").unwrap();
        let (_, three) = resolve_text("[ipopt]\nstrategy = \"3d\"\n").unwrap();
        assert_eq!(two.mesh_continuation, vec![10, 25]);
        assert_eq!(two.coarse_exact_hessian, vec![false, true]);
        assert_eq!(two.coarse_tol, None);
        assert_eq!((two.coarse_stage(0).exact_hessian, two.coarse_stage(1).exact_hessian), (false, true));
        assert_eq!((two.coarse_stage(1).tol, two.fine_stage().tol), (1e-4, 1e-4));
        // The fine stage: IPOPT's own globalization, a fixed constraint
        // regularization of 1e-7 with MUMPS's pivot threshold 1e-8; the
        // coarse stages are the 3D strategy's (they set every fine option
        // but MUMPS's scaling themselves, and keep MUMPS's threshold).
        let option = |o: &[(String, OptionValue)], k: &str| o.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone());
        assert_eq!(option(&two.options, "adaptive_mu_globalization"), None);
        assert_eq!(option(&two.options, "perturb_always_cd"), Some(OptionValue::Str("yes".into())));
        assert_eq!(option(&two.options, "jacobian_regularization_value"), Some(OptionValue::Num(1e-7)));
        assert_eq!(option(&two.options, "mumps_pivtol"), Some(OptionValue::Num(1e-8)));
        for stage in 0..2 {
            let o = two.coarse_stage(stage).options;
            assert_eq!(option(&o, "mumps_pivtol"), Some(OptionValue::Num(1e-6)));
            assert_eq!(option(&o, "perturb_always_cd"), Some(OptionValue::Str("no".into())));
        }
        // The 25-interval stage is the 3D coarse stage but for IPOPT's own
        // mu oracle; the 10-interval one also takes IPOPT's own history and
        // acceptable level.
        assert_eq!(option(&three.coarse_stage(0).options, "mu_oracle"), Some(OptionValue::Str("probing".into())));
        assert_eq!(option(&two.coarse_stage(1).options, "mu_oracle"), Some(OptionValue::Str("quality-function".into())));
        let others =
            |o: Vec<(String, OptionValue)>| o.into_iter().filter(|(n, _)| n != "mu_oracle" && n != "mumps_pivtol").collect::<Vec<_>>();
        assert_eq!(others(two.coarse_stage(1).options), others(three.coarse_stage(0).options));
        let first = two.coarse_stage(0).options;
        let get = |k: &str| option(&first, k);
        assert_eq!(get("mu_oracle"), Some(OptionValue::Str("quality-function".into())));
        assert_eq!(get("limited_memory_max_history"), Some(OptionValue::Int(6)));
        assert_eq!(get("jacobian_regularization_value"), Some(OptionValue::Num(1e-8)));
        // Every stage orders by SCOTCH but the quasi-random guess's half
        // cycle, which keeps IPOPT's and MUMPS's defaults.
        assert_eq!(get("mumps_pivot_order"), Some(OptionValue::Int(3)));
        assert_eq!(option(&two.coarse_stage(1).options, "mumps_pivot_order"), Some(OptionValue::Int(3)));
        let half = two.half_cycle_stage();
        assert_eq!((half.exact_hessian, half.options), (false, vec![]));
        // The written settings repeat it.
        let (s, _) = resolve_text("[ipopt]\nstrategy = \"2d\"\n").unwrap();
        let text = settings_toml(&s, &two, Path::new("m.osim"), "quasi-random", None);
        let (_, again) = resolve_text(&text).unwrap();
        assert_eq!(again, two);
    }
}
