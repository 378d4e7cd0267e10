//! What `predgait model inspect --json` and `predgait model eval --json`
//! report (the CLI contract in README.md), as JSON values built once for the
//! CLI and the Python package.

use crate::dynamics::{inverse_dynamics, DynamicsData};
use crate::force_elements::ForceElements;
use crate::kinematics::{forward_kinematics, KinematicsData, Stage};
use crate::muscle_set::MuscleSet;
use crate::path::muscle_geometry;
use crate::Model;
use serde_json::{json, Map, Value};
use std::path::Path;

/// The model's bodies, joints, coordinates, muscles and forces (`inspect --json`).
pub fn inspect_json(model: &Model, path: &Path) -> Value {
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
    json!({"name": model.name, "file": path.display().to_string(), "mass": model.mass(),
        "coordinates": coordinates, "bodies": bodies, "muscles": muscles, "forces": forces})
}

/// A state from STATE.json (contract in README.md). Missing entries take
/// OpenSim's default-state values: coordinates their default value, speeds
/// and accelerations 0, activation the muscle's default_activation,
/// normalized tendon force its default (0.5), its derivative 0, excitation
/// equal to activation, actuator activation 0.
pub struct EvalState {
    pub q: Vec<f64>,
    pub qdot: Vec<f64>,
    pub qddot: Vec<f64>,
    pub activation: Vec<f64>,
    pub norm_tendon_force: Vec<f64>,
    pub norm_tendon_force_dot: Vec<f64>,
    pub excitation: Vec<Option<f64>>,
    pub actuator_activation: Vec<(String, f64)>,
}

pub fn default_state(model: &Model, muscles: &MuscleSet) -> EvalState {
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

/// The state a STATE.json's contents `v` give (`file` names it in errors).
pub fn state_from_json(model: &Model, muscles: &MuscleSet, v: &Value, file: &str) -> Result<EvalState, String> {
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

/// Inverse dynamics, muscle geometry and physics, body kinematics, contact,
/// passive and actuator forces at `st` (`eval --json`); with
/// `predsim_limit_torques`, PredSim's exponential limit torques are added.
pub fn eval_json(model: &Model, st: &EvalState, predsim_limit_torques: bool) -> Result<Value, String> {
    let muscles = MuscleSet::new(model);
    let (q, qd, qdd) = (&st.q, &st.qdot, &st.qddot);
    let mut dd = DynamicsData::<f64>::new(model);
    let mut tau = vec![0.0; model.n_coordinates()];
    inverse_dynamics(model, q, qd, qdd, &mut dd, &mut tau);
    let mut kin = KinematicsData::<f64>::new(model);
    forward_kinematics(model, q, qd, &[], Stage::Velocity, &mut kin);
    let geo = muscle_geometry(model, q, qd);
    let mut forces = ForceElements::from_model(model).map_err(|e| e.to_string())?;
    if predsim_limit_torques {
        forces.add_predsim_limit_torques(model, 0.1);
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
            crate::force_elements::ActuatorKind::Coordinate(c) => c.generalized_force(x),
            crate::force_elements::ActuatorKind::Activation(c) => c.generalized_force(x),
        };
        actuators.insert(a.name.clone(), json!({"coordinate": model.coordinates[a.coordinate].name, "generalized_force": t}));
    }
    let mut total_metabolic = crate::metabolics::basal_rate(&muscles.metabolics, model.mass());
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
    Ok(json!({"generalized_forces": gf, "muscles": muscles, "bodies": bodies, "total_metabolic_rate": total_metabolic,
        "contact_forces": contact, "passive_torques": passive, "actuators": actuators}))
}
