//! From a model and settings to the transcribed problem: muscle surrogates,
//! force elements, bounds (documented rules after PredSim), quasi-random
//! initial guess.

use crate::bounds::{CoordinateBounds, CoordinateBoundsSource};
use crate::names::{flips_sign_in_mirror, unknown_name};
pub use crate::names::{matches_unsided, mirror_name};
use crate::point::{DistanceConstraint, PointDynamics};
use crate::surrogate_cache::{SurrogateCache, SurrogateOrigin};
use crate::transcription::{CostWeights, GaitNlp, Periodicity, PointBounds, TranscriptionSettings};
use predgait_model::activation::ActivationModel;
use predgait_model::force_elements::{ActuatorKind, ForceElements, PassiveElement};
use predgait_model::metabolics::{linear_fiber_length_dependence, MetabolicsSettings};
use predgait_model::muscle_set::MuscleSet;
use predgait_model::muscle_surrogate::{fit_model_surrogates, SurrogateOptions};
use predgait_model::Model;
use predgait_osim::MotionType;

/// Which smooth form of Bhargava et al. (2004) the cost uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MetabolicModel {
    /// Falisse et al. (2019), as PredSim: force-dependent shortening heat,
    /// no negative work, maintenance heat ∝ l̃ᴹ, 1 W/kg floor smoothed per kg.
    PredSim,
    /// OpenSim 4.6's Bhargava2004SmoothedMuscleMetabolics defaults, with its
    /// piecewise-linear length dependence rounded (smooth_fiber_length_dependence).
    OpenSim,
}

impl MetabolicModel {
    pub fn name(self) -> &'static str {
        match self {
            MetabolicModel::PredSim => "predsim",
            MetabolicModel::OpenSim => "opensim",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "predsim" => Some(MetabolicModel::PredSim),
            "opensim" => Some(MetabolicModel::OpenSim),
            _ => None,
        }
    }
}

/// Which constants the De Groote 2016 muscle's curves have
/// ([`predgait_model::muscle::MuscleCurves`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MuscleCurvesChoice {
    /// De Groote et al. (2016) as published, PredSim's (tendon curve
    /// shifted per kT).
    PredSim,
    /// OpenSim 4's DeGrooteFregly2016Muscle (f_L(1) = f_V(0) = 1, f_T(1) = 0).
    OpenSim,
}

/// A distance constraint by body names (see [`DistanceConstraint`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceSpec {
    pub body_a: String,
    pub point_a: [f64; 3],
    pub body_b: String,
    pub point_b: [f64; 3],
    /// Minimum and maximum transverse-plane distance (m).
    pub min: f64,
    pub max: f64,
}

/// Muscle parameters that replace the model's (a personalized variant's
/// personalization.json entry); None keeps the model's value.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MuscleOverride {
    pub muscle: String,
    /// Scale of the active fiber force (weakness, seed eq. 5).
    pub active_force_scale: Option<f64>,
    pub max_isometric_force: Option<f64>,
    pub optimal_fiber_length: Option<f64>,
    pub tendon_slack_length: Option<f64>,
}

/// Onsets (rad) of PredSim's exponential limit torque of one coordinate.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitTorqueOnsets {
    pub coordinate: String,
    pub lower: f64,
    pub upper: f64,
}

/// Contact parameters that replace the model's on every contact sphere
/// (None keeps the model's value).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ContactOverride {
    pub stiffness: Option<f64>,
    pub dissipation: Option<f64>,
    pub static_friction: Option<f64>,
    pub dynamic_friction: Option<f64>,
    pub viscous_friction: Option<f64>,
    pub transition_velocity: Option<f64>,
}

/// Settings of a predictive simulation.
#[derive(Debug, Clone)]
pub struct SimulationSettings {
    /// Imposed average forward speed of the pelvis (m/s).
    pub speed: f64,
    pub mesh_intervals: usize,
    /// Solve half a gait cycle with left/right symmetry instead of a full
    /// cycle (PredSim's `HalfGaitCycle`); outputs are still one full cycle.
    pub half_cycle: bool,
    pub weights: CostWeights,
    /// Bounds on distances between body points in the transverse plane at
    /// every collocation point (PredSim keeps the feet, tibias and hands
    /// apart this way in 3D; none by default).
    pub distance_constraints: Vec<DistanceSpec>,
    /// Contact parameters for every sphere (e.g. PredSim's, for a model whose
    /// HuntCrossleyForce contact is soft and frictionless at speed).
    pub contact: ContactOverride,
    /// Personalized muscle parameters (by muscle name).
    pub muscle_overrides: Vec<MuscleOverride>,
    /// Personalized limit-torque onsets (by coordinate name).
    pub limit_torque_onsets: Vec<LimitTorqueOnsets>,
    pub final_time_bounds: [f64; 2],
    pub activation_bounds: [f64; 2],
    /// Bounds of q, q̇, q̈ by coordinate (default: PredSim's table); the
    /// coordinates without a row, or a row's missing bounds, follow the
    /// .osim range and the factors below.
    pub coordinate_bounds: Vec<CoordinateBounds>,
    /// Coordinates named by the user's rows of `coordinate_bounds` (a
    /// configuration's `[coordinate_bounds.NAME]` overrides, the rows of a
    /// CSV table it names): each must be a coordinate of the model (exact or
    /// unsided name), else building the problem fails naming it. PredSim's
    /// default rows are not listed: that table legitimately has rows for
    /// coordinates a given model lacks (arms, MTP). Default: none.
    pub user_coordinate_bounds: Vec<String>,
    /// Velocity bounds: ± factor × range of motion (rad/s, m/s).
    pub velocity_bound_factor: f64,
    /// Acceleration bounds: ± factor × range of motion.
    pub acceleration_bound_factor: f64,
    /// Pelvis height bounds as factors of the guess's pelvis height.
    pub pelvis_height_factors: [f64; 2],
    /// Absolute pelvis height bounds (m), replacing the factors when given.
    pub pelvis_height_bounds: Option<[f64; 2]>,
    /// Joint damping on all non-root coordinates (N·m·s/rad).
    pub joint_damping: f64,
    /// Damping (N·m·s/rad) replacing `joint_damping` on selected coordinates
    /// (exact or unsided names, e.g. ("mtp_angle", 2.0)).
    pub coordinate_damping: Vec<(String, f64)>,
    /// Linear stiffness about q = 0 (N·m/rad) on selected coordinates (e.g.
    /// PredSim's MTP spring ("mtp_angle", 25.0)).
    pub coordinate_stiffness: Vec<(String, f64)>,
    /// Muscles left out of the problem (exact or unsided names, e.g. the
    /// seed's "quad_fem" and "gem").
    pub removed_muscles: Vec<String>,
    /// Add PredSim's exponential limit torques.
    pub predsim_limit_torques: bool,
    /// Scale of tendon stiffness per muscle-name prefix (e.g. ("soleus", 0.5)).
    pub tendon_stiffness_scale: Vec<(String, f64)>,
    /// Tendon stiffness kT for every muscle (PredSim: 35); None: from the
    /// tendon strain at one normalized force as OpenSim.
    pub tendon_stiffness: Option<f64>,
    pub muscle_curves: MuscleCurvesChoice,
    /// The activation-rate bounds' dynamics (and the excitation written
    /// out): PredSim's De Groote 2009 by default.
    pub activation_model: ActivationModel,
    pub activation_dynamics_smoothing: f64,
    pub metabolic_smoothing: f64,
    pub metabolic_model: MetabolicModel,
    /// Specific tension (Pa) for the metabolic model's muscle masses
    /// (OpenSim default 0.25 MPa; PredSim's per-muscle table: 0.6–1.0 MPa).
    pub specific_tension: f64,
    /// Per-muscle specific tensions (Pa) by exact muscle name, replacing
    /// `specific_tension` for those muscles (default PredSim's table,
    /// [`crate::specific_tension::predsim_specific_tensions`]).
    pub specific_tensions: Vec<(String, f64)>,
    /// Slow-twitch fibre ratio by exact muscle name (default PredSim's table,
    /// [`crate::slow_twitch::predsim_slow_twitch_ratios`]); 0.5 for others.
    pub slow_twitch_ratios: Vec<(String, f64)>,
    /// Initial guess of the gait-cycle duration (s).
    /// Duration of the problem's cycle (s) in the quasi-random guess; None:
    /// PredSim's rule by speed ([`quasi_random_final_time`]).
    pub guess_final_time: Option<f64>,
    /// Pelvis height (m) of the quasi-random guess and the reference of
    /// `pelvis_height_factors` (PredSim's `S.subject.IG_pelvis_y`); None:
    /// [`standing_pelvis_height`] (quasi-random) or the motion's mean height.
    pub guess_pelvis_height: Option<f64>,
    pub surrogate_tolerance: f64,
    /// Joints where the arms begin (PredSim's `base_joints_arms`, matched as
    /// the exact name, `NAME_r` or `r_NAME`, and its mirror): the
    /// coordinates from there on are the arms, whose accelerations the cost
    /// weights as slack controls. None: `acromial` if the model has it,
    /// otherwise no arms.
    pub arm_base_joints: Option<Vec<String>>,
    /// Gait cycles written into the result files
    /// ([`crate::opensim_files::write_opensim_files`]); not part of the problem.
    pub output_cycles: usize,
}

impl Default for SimulationSettings {
    fn default() -> Self {
        SimulationSettings {
            speed: 1.33,
            mesh_intervals: 100,
            half_cycle: false,
            weights: CostWeights::default(),
            distance_constraints: Vec::new(),
            contact: ContactOverride::default(),
            muscle_overrides: Vec::new(),
            limit_torque_onsets: Vec::new(),
            final_time_bounds: [0.1, 2.0],
            activation_bounds: [0.05, 1.0],
            coordinate_bounds: CoordinateBoundsSource::PredSim.rows(),
            user_coordinate_bounds: Vec::new(),
            velocity_bound_factor: 10.0,
            acceleration_bound_factor: 155.0,
            pelvis_height_factors: [0.5, 1.2],
            pelvis_height_bounds: None,
            joint_damping: 0.1,
            coordinate_damping: Vec::new(),
            coordinate_stiffness: Vec::new(),
            removed_muscles: Vec::new(),
            predsim_limit_torques: true,
            tendon_stiffness_scale: Vec::new(),
            tendon_stiffness: Some(35.0),
            muscle_curves: MuscleCurvesChoice::PredSim,
            activation_model: ActivationModel::DeGroote2009,
            activation_dynamics_smoothing: 10.0,
            metabolic_smoothing: 10.0,
            metabolic_model: MetabolicModel::PredSim,
            specific_tension: 0.25e6,
            specific_tensions: crate::specific_tension::predsim_specific_tensions(),
            slow_twitch_ratios: crate::slow_twitch::predsim_slow_twitch_ratios(),
            guess_final_time: None,
            guess_pelvis_height: None,
            surrogate_tolerance: 1e-3,
            arm_base_joints: None,
            output_cycles: 1,
        }
    }
}

/// The arms' coordinates: those of the joints at and below each base joint
/// and its mirror (PredSim's `identify_kinematic_chains`). `bases` None:
/// PredSim's default `acromial`, or no arms if the model has no such joint.
pub fn arm_coordinates(model: &Model, bases: Option<&[String]>) -> Result<Vec<usize>, String> {
    let default = ["acromial".to_string()];
    let find = |name: &str| model.joints.iter().position(|j| j.name == name);
    let find_sided = |base: &str| {
        find(base).or_else(|| {
            model.joints.iter().position(|j| {
                let n = j.name.to_lowercase();
                let b = base.to_lowercase();
                n == format!("{b}_r") || n == format!("r_{b}")
            })
        })
    };
    let mut out = Vec::new();
    for base in bases.unwrap_or(&default) {
        let Some(right) = find_sided(base) else {
            if bases.is_none() {
                return Ok(Vec::new());
            }
            return Err(format!("arm_base_joints: the model has no joint '{base}' (nor '{base}_r', 'r_{base}')"));
        };
        let name = &model.joints[right].name;
        let mirrored = mirror_name(name)
            .or_else(|| name.strip_prefix("r_").map(|b| format!("l_{b}")).or_else(|| name.strip_prefix("l_").map(|b| format!("r_{b}"))));
        let left = mirrored
            .as_deref()
            .and_then(find)
            .ok_or_else(|| format!("arm_base_joints: joint '{name}' has no mirror joint in the model"))?;
        for (j, joint) in model.joints.iter().enumerate() {
            // Walk up from joint j towards ground; it is in an arm if the
            // walk passes a base joint.
            let mut k = Some(j);
            while let Some(kj) = k {
                if kj == right || kj == left {
                    out.extend(joint.coordinates.iter().copied());
                    break;
                }
                k = model.bodies[model.joints[kj].parent].joint;
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

/// The forward (x) translation of the root joint.
pub fn forward_coordinate(model: &Model) -> Result<usize, String> {
    model
        .coordinates
        .iter()
        .position(|c| model.joints[c.joint].parent == 0 && c.motion_type == MotionType::Translational && c.name.ends_with("tx"))
        .ok_or_else(|| "model has no forward pelvis translation (a translational root coordinate named *_tx)".into())
}

fn vertical_coordinate(model: &Model) -> Option<usize> {
    model
        .coordinates
        .iter()
        .position(|c| model.joints[c.joint].parent == 0 && c.motion_type == MotionType::Translational && c.name.ends_with("ty"))
}

/// Where the initial guess comes from.
#[derive(Debug, Clone)]
pub enum Guess {
    /// PredSim's quasi-random guess.
    QuasiRandom,
    /// A motion (coordinates over one gait cycle) and its file name.
    Motion(predgait_osim::Storage, String),
}

/// Pelvis height at which the lowest contact sphere touches the ground with
/// every other coordinate at its default (the model's standing height);
/// the default pelvis height when the model has no contact spheres.
pub fn standing_pelvis_height(model: &Model, forces: &ForceElements) -> Option<f64> {
    let ty = vertical_coordinate(model)?;
    let q = model.default_q();
    let mut kin = predgait_model::kinematics::KinematicsData::<f64>::new(model);
    predgait_model::kinematics::forward_kinematics(model, &q, &[], &[], predgait_model::kinematics::Stage::Position, &mut kin);
    let lowest = forces
        .contacts
        .iter()
        .map(|c| kin.station_position(c.sphere_body, &predgait_model::math::Vec3::from_f64(c.location_in_body)).y() - c.params.radius)
        .fold(f64::INFINITY, f64::min);
    if lowest.is_finite() {
        // 3 mm of penetration carries body weight on the spheres.
        Some(q[ty] - lowest - 0.003)
    } else {
        Some(model.coordinates[ty].default_value)
    }
}

/// Build the NLP with its initial guess (see [`Guess`]); pelvis height
/// bounds are factors of the guess's mean pelvis height.
pub fn build_with_guess(model: Model, s: &SimulationSettings, guess: &Guess) -> Result<GaitNlp, String> {
    build_with_guess_cached(model, s, guess, None).map(|(nlp, _)| nlp)
}

/// [`build_with_guess`], the muscle-geometry surrogates read from `cache`
/// when it holds this geometry's, else fitted (and stored there); returns
/// where they came from too.
pub fn build_with_guess_cached(
    model: Model,
    s: &SimulationSettings,
    guess: &Guess,
    cache: Option<&SurrogateCache>,
) -> Result<(GaitNlp, SurrogateOrigin), String> {
    if let Guess::Motion(m, file) = guess {
        // A motion whose header does not say inDegrees is in radians
        // (OpenSim's rule); refuse one whose angles are clearly degrees.
        let rotational: Vec<&str> =
            model.coordinates.iter().filter(|c| c.motion_type == MotionType::Rotational).map(|c| c.name.as_str()).collect();
        m.check_radians(file, &rotational).map_err(|e| e.to_string())?;
    }
    let forces = ForceElements::from_model(&model).map_err(|e| e.to_string())?;
    let ty = vertical_coordinate(&model);
    let height = match (guess, ty) {
        (_, Some(_)) if s.guess_pelvis_height.is_some() => s.guess_pelvis_height,
        (Guess::Motion(m, file), Some(ty)) => {
            let name = &model.coordinates[ty].name;
            let c = m.column(name).ok_or_else(|| format!("{file}: missing coordinate column {name}"))?;
            let v = m.series(c);
            Some(v.iter().sum::<f64>() / v.len() as f64)
        }
        _ => standing_pelvis_height(&model, &forces),
    };
    let (mut nlp, origin) = build_inner(model, s, height, cache)?;
    nlp.guess = match guess {
        Guess::QuasiRandom => quasi_random_guess(&nlp, s),
        Guess::Motion(m, file) => motion_guess(&nlp, s, m, file)?,
    };
    Ok((nlp, origin))
}

/// Build the NLP with the quasi-random initial guess (PredSim's: forward
/// translation at the target speed, everything else at its default).
pub fn build(model: Model, s: &SimulationSettings) -> Result<GaitNlp, String> {
    build_with_guess(model, s, &Guess::QuasiRandom)
}

/// The model without the muscles named in `removed` (exact or unsided
/// names); an error names any entry that matches no muscle.
pub fn remove_muscles(mut model: Model, removed: &[String]) -> Result<Model, String> {
    let names: Vec<&str> = model.muscles.iter().map(|m| m.name.as_str()).collect();
    for r in removed {
        if !names.iter().any(|m| matches_unsided(m, r)) {
            return Err(unknown_name("remove_muscles", "muscle", r, &format!("nor '{r}_r'/'{r}_l'"), &names));
        }
    }
    model.muscles.retain(|m| !removed.iter().any(|r| matches_unsided(&m.name, r)));
    Ok(model)
}

/// Per-coordinate values from (name, value) settings by exact or unsided
/// name; an error names an entry that matches no coordinate.
fn per_coordinate(model: &Model, entries: &[(String, f64)], what: &str, values: &mut [f64]) -> Result<(), String> {
    let names: Vec<&str> = model.coordinates.iter().map(|c| c.name.as_str()).collect();
    for (key, v) in entries {
        let mut any = false;
        for (i, c) in model.coordinates.iter().enumerate() {
            if matches_unsided(&c.name, key) {
                values[i] = *v;
                any = true;
            }
        }
        if !any {
            return Err(unknown_name(what, "coordinate", key, &format!("nor '{key}_r'/'{key}_l'"), &names));
        }
    }
    Ok(())
}

/// Every name in the settings that must match the model does, checked
/// before any work (surrogate fitting takes seconds): a setting naming a
/// muscle or coordinate the model lacks — a typo, or settings or a
/// personalization made for another model — is an error naming the setting,
/// the name and close names, never silently ignored. (`remove_muscles`,
/// `coordinate_damping` and `coordinate_stiffness` are checked where applied.)
fn check_setting_names(model: &Model, s: &SimulationSettings) -> Result<(), String> {
    let muscles: Vec<&str> = model.muscles.iter().map(|m| m.name.as_str()).collect();
    let coordinates: Vec<&str> = model.coordinates.iter().map(|c| c.name.as_str()).collect();
    for name in &s.user_coordinate_bounds {
        if !coordinates.iter().any(|c| matches_unsided(c, name)) {
            return Err(unknown_name("coordinate_bounds", "coordinate", name, &format!("nor '{name}_r'/'{name}_l'"), &coordinates));
        }
    }
    // Prefixes are checked against the model's muscles before
    // `remove_muscles` (scaling a removed muscle is harmless).
    for (prefix, _) in &s.tendon_stiffness_scale {
        if !muscles.iter().any(|m| m.starts_with(prefix.as_str())) {
            return Err(unknown_name("tendon_stiffness_scale", "muscle", prefix, "no muscle name starts with it", &muscles));
        }
    }
    for o in &s.muscle_overrides {
        if !muscles.contains(&o.muscle.as_str()) {
            return Err(unknown_name("personalization (muscle parameters)", "muscle", &o.muscle, "exact name", &muscles));
        }
    }
    for o in &s.limit_torque_onsets {
        if !coordinates.contains(&o.coordinate.as_str()) {
            return Err(unknown_name("personalization (limit torques)", "coordinate", &o.coordinate, "exact name", &coordinates));
        }
    }
    Ok(())
}

fn build_inner(
    model: Model,
    s: &SimulationSettings,
    pelvis_height: Option<f64>,
    cache: Option<&SurrogateCache>,
) -> Result<(GaitNlp, SurrogateOrigin), String> {
    check_setting_names(&model, s)?;
    let model = remove_muscles(model, &s.removed_muscles)?;
    let fx = forward_coordinate(&model)?;
    let fit = SurrogateOptions { tolerance: s.surrogate_tolerance, ..Default::default() };
    let (surrogates, origin) = match cache {
        Some(c) => c.surrogates(&model, &fit)?,
        None => (fit_model_surrogates(&model, &fit).map_err(|e| e.to_string())?, SurrogateOrigin::Fitted),
    };
    let mut muscles = MuscleSet::new(&model);
    for (k, m) in model.muscles.iter().enumerate() {
        if let Some(kt) = s.tendon_stiffness {
            muscles.params[k].tendon_stiffness = kt;
        }
        for (prefix, f) in &s.tendon_stiffness_scale {
            if m.name.starts_with(prefix.as_str()) {
                muscles.params[k].tendon_stiffness *= f;
            }
        }
        muscles.activation[k].smoothing = s.activation_dynamics_smoothing;
        muscles.activation[k].model = s.activation_model;
    }
    for o in &s.muscle_overrides {
        if s.removed_muscles.iter().any(|r| matches_unsided(&o.muscle, r)) {
            continue; // removed from the problem by configuration
        }
        let k = model
            .muscles
            .iter()
            .position(|m| m.name == o.muscle)
            .ok_or_else(|| format!("personalization: the model has no muscle '{}'", o.muscle))?;
        let p = &mut muscles.params[k];
        if let Some(v) = o.active_force_scale {
            p.active_force_scale = v;
        }
        if let Some(v) = o.max_isometric_force {
            p.max_isometric_force = v;
        }
        if let Some(v) = o.optimal_fiber_length {
            p.optimal_fiber_length = v;
        }
        if let Some(v) = o.tendon_slack_length {
            p.tendon_slack_length = v;
        }
    }
    for p in &mut muscles.params {
        p.curves = match s.muscle_curves {
            MuscleCurvesChoice::PredSim => predgait_model::muscle::MuscleCurves::predsim(p.tendon_stiffness),
            MuscleCurvesChoice::OpenSim => predgait_model::muscle::MuscleCurves::OPENSIM,
        };
    }
    let length_dependence = match s.metabolic_model {
        MetabolicModel::PredSim => {
            muscles.metabolics = MetabolicsSettings::predsim(s.metabolic_smoothing);
            linear_fiber_length_dependence()
        }
        MetabolicModel::OpenSim => {
            muscles.metabolics.velocity_smoothing = s.metabolic_smoothing;
            muscles.metabolics.power_smoothing = s.metabolic_smoothing;
            muscles.metabolics.heat_rate_smoothing = s.metabolic_smoothing;
            crate::point::smooth_fiber_length_dependence()
        }
    };
    for (k, p) in muscles.metabolic.iter_mut().enumerate() {
        let name = &model.muscles[k].name;
        p.specific_tension = s.specific_tensions.iter().find(|(m, _)| m == name).map(|r| r.1).unwrap_or(s.specific_tension);
        p.ratio_slow_twitch_fibers = s.slow_twitch_ratios.iter().find(|(m, _)| m == name).map_or(0.5, |r| r.1);
    }
    let mut forces = ForceElements::from_model(&model).map_err(|e| e.to_string())?;
    check_actuators(&model, &forces)?;
    forces.smooth_friction = Some(1e-4);
    for c in forces.contacts.iter_mut() {
        let (o, p) = (&s.contact, &mut c.params);
        let set = |v: &mut f64, x: Option<f64>| {
            if let Some(x) = x {
                *v = x;
            }
        };
        set(&mut p.stiffness, o.stiffness);
        set(&mut p.dissipation, o.dissipation);
        set(&mut p.static_friction, o.static_friction);
        set(&mut p.dynamic_friction, o.dynamic_friction);
        set(&mut p.viscous_friction, o.viscous_friction);
        set(&mut p.transition_velocity, o.transition_velocity);
    }
    if s.predsim_limit_torques {
        forces.add_predsim_limit_torques(&model, 0.0);
    }
    for o in &s.limit_torque_onsets {
        let c = model
            .coordinates
            .iter()
            .position(|c| c.name == o.coordinate)
            .ok_or_else(|| format!("personalization: the model has no coordinate '{}'", o.coordinate))?;
        let limit = forces.passive.iter_mut().find_map(|p| match &mut p.element {
            PassiveElement::ExponentialLimit(t) if p.coordinate == c => Some(t),
            _ => None,
        });
        let t = limit.ok_or_else(|| {
            format!(
                "personalization: coordinate '{}' has no limit torque to personalize (predsim_limit_torques off or not in PredSim's table)",
                o.coordinate
            )
        })?;
        t.lower = o.lower;
        t.upper = o.upper;
    }
    let body = |name: &str| {
        model.bodies.iter().position(|b| b.name == name).ok_or_else(|| format!("distance constraint: the model has no body '{name}'"))
    };
    let distances = s
        .distance_constraints
        .iter()
        .map(|d| {
            if !(d.min >= 0.0 && d.max > d.min && d.max.is_finite()) {
                return Err(format!("distance constraint {}–{}: need 0 ≤ min < max, found [{}, {}]", d.body_a, d.body_b, d.min, d.max));
            }
            Ok(DistanceConstraint {
                body_a: body(&d.body_a)?,
                point_a: d.point_a,
                body_b: body(&d.body_b)?,
                point_b: d.point_b,
                bounds: [d.min, d.max],
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    let mut dynamics = PointDynamics::new(model, muscles, surrogates, forces, s.joint_damping).with_distance_constraints(distances);
    dynamics.length_dependence = length_dependence;
    per_coordinate(&dynamics.model, &s.coordinate_damping, "coordinate_damping", &mut dynamics.damping)?;
    per_coordinate(&dynamics.model, &s.coordinate_stiffness, "coordinate_stiffness", &mut dynamics.stiffness)?;
    let l = dynamics.layout;
    let model = &dynamics.model;
    let n_in = l.n_inputs();
    let (mut lo, mut hi) = (vec![0.0; n_in], vec![0.0; n_in]);
    let ty = vertical_coordinate(model);
    for (i, co) in model.coordinates.iter().enumerate() {
        let translational = co.motion_type == MotionType::Translational;
        let range = (co.range[1] - co.range[0]).min(if translational { 1.0 } else { std::f64::consts::TAU });
        let row = crate::bounds::find(&s.coordinate_bounds, &co.name);
        let (mut qlo, mut qhi) = (co.range[0], co.range[1]);
        if let Some([a, b]) = row.and_then(|r| r.q) {
            (qlo, qhi) = (a, b);
        }
        // The forward translation starts at 0 and may travel the longest
        // cycle at the target speed; the pelvis height follows the guess.
        if i == fx {
            (qlo, qhi) = (-1.0, 1.0 + 2.0 * s.speed * s.final_time_bounds[1]);
        } else if Some(i) == ty {
            let h = pelvis_height.unwrap_or(co.default_value);
            (qlo, qhi) = match s.pelvis_height_bounds {
                Some([a, b]) => (a, b),
                None => (s.pelvis_height_factors[0] * h, s.pelvis_height_factors[1] * h),
            };
        }
        let v = s.velocity_bound_factor * range;
        let mut qd = row.and_then(|r| r.qdot).unwrap_or([-v, v]);
        let acc = s.acceleration_bound_factor * range;
        let mut qdd = row.and_then(|r| r.qddot).unwrap_or([-acc, acc]);
        if co.locked {
            (qlo, qhi) = (co.default_value, co.default_value);
            (qd, qdd) = ([0.0; 2], [0.0; 2]);
        }
        if !(qlo <= qhi && qd[0] <= qd[1] && qdd[0] <= qdd[1]) {
            return Err(format!("coordinate '{}': empty bounds (q [{qlo}, {qhi}], q̇ {qd:?}, q̈ {qdd:?})", co.name));
        }
        lo[l.q(i)] = qlo;
        hi[l.q(i)] = qhi;
        (lo[l.qd(i)], hi[l.qd(i)]) = (qd[0], qd[1]);
        (lo[l.qdd(i)], hi[l.qdd(i)]) = (qdd[0], qdd[1]);
    }
    for m in 0..l.nm {
        let ad = &dynamics.muscles.activation[m];
        (lo[l.a(m)], hi[l.a(m)]) = (s.activation_bounds[0], s.activation_bounds[1]);
        (lo[l.ft(m)], hi[l.ft(m)]) = (0.0, 5.0);
        (lo[l.da(m)], hi[l.da(m)]) = (-1.0 / ad.deactivation_time_constant, 1.0 / ad.activation_time_constant);
        let r = crate::transcription::TENDON_FORCE_RATE_SCALE;
        (lo[l.dft(m)], hi[l.dft(m)]) = (-r, r);
    }
    for k in 0..l.na {
        (lo[l.aa(k)], hi[l.aa(k)]) = (-1.0, 1.0);
        (lo[l.ea(k)], hi[l.ea(k)]) = (-1.0, 1.0);
    }
    let periodicity = if s.half_cycle { half_cycle_periodicity(&dynamics)? } else { Periodicity::full_cycle(l.n_states()) };
    let settings = TranscriptionSettings {
        mesh_intervals: s.mesh_intervals,
        speed: s.speed,
        weights: s.weights.clone(),
        forward_coordinate: fx,
        periodicity,
        arm_coordinates: arm_coordinates(&dynamics.model, s.arm_base_joints.as_deref())?,
    };
    let mut nlp = GaitNlp::new(dynamics, settings, PointBounds { lo, hi }, s.final_time_bounds, Vec::new());
    nlp.pelvis_height = pelvis_height;
    Ok((nlp, origin))
}

/// The problem's controls drive a coordinate through muscles or through an
/// ActivationCoordinateActuator (PredSim's torque actuators: excitation,
/// first-order activation dynamics). An OpenSim `CoordinateActuator`, whose
/// control is the torque itself, has no variable in the problem, so a model
/// with one is refused rather than solved with that coordinate unactuated.
pub fn check_actuators(model: &Model, forces: &ForceElements) -> Result<(), String> {
    let plain: Vec<String> = forces
        .actuators
        .iter()
        .filter(|a| matches!(a.kind, ActuatorKind::Coordinate(_)))
        .map(|a| format!("'{}' (coordinate '{}')", a.name, model.coordinates[a.coordinate].name))
        .collect();
    if plain.is_empty() {
        return Ok(());
    }
    Err(format!(
        "model '{}': CoordinateActuator {} cannot be solved: a predictive problem drives a coordinate by muscles or by an \
         ActivationCoordinateActuator (excitation in [-1, 1], activation time constant, optimal_force); replace each \
         CoordinateActuator by one (PredSim's torque actuators use a 0.035 s time constant) or remove it",
        model.name,
        plain.join(", ")
    ))
}

/// Left/right symmetry of the states for a half gait cycle: every sided
/// coordinate, muscle and actuator maps to its counterpart (an error names
/// any without one).
pub fn half_cycle_periodicity(d: &PointDynamics) -> Result<Periodicity, String> {
    let l = d.layout;
    let coords: Vec<&str> = d.model.coordinates.iter().map(|c| c.name.as_str()).collect();
    let muscles: Vec<&str> = d.model.muscles.iter().map(|m| m.name.as_str()).collect();
    let actuators: Vec<&str> = d.activation_actuators.iter().map(|&k| d.forces.actuators[k].name.as_str()).collect();
    let partner = |names: &[&str], i: usize, what: &str| -> Result<(usize, f64), String> {
        match mirror_name(names[i]) {
            Some(other) => names
                .iter()
                .position(|n| *n == other)
                .map(|j| (j, 1.0))
                .ok_or_else(|| format!("half gait cycle: {what} '{}' has no counterpart '{other}'", names[i])),
            None => Ok((i, if what == "coordinate" && flips_sign_in_mirror(names[i]) { -1.0 } else { 1.0 })),
        }
    };
    let mut map = vec![(0, 1.0); l.n_states()];
    for i in 0..l.nq {
        let (j, sign) = partner(&coords, i, "coordinate")?;
        map[l.q(i)] = (l.q(j), sign);
        map[l.qd(i)] = (l.qd(j), sign);
    }
    for m in 0..l.nm {
        let (j, _) = partner(&muscles, m, "muscle")?;
        map[l.a(m)] = (l.a(j), 1.0);
        map[l.ft(m)] = (l.ft(j), 1.0);
    }
    for k in 0..l.na {
        let (j, _) = partner(&actuators, k, "actuator")?;
        map[l.aa(k)] = (l.aa(j), 1.0);
    }
    Ok(Periodicity { half_cycle: true, map })
}

/// PredSim's guess of the half-cycle duration falls linearly from 0.70 s at
/// 0.73 m/s to 0.35 s at 2.73 m/s (Falisse et al. 2019's quasi-random guess;
/// clamped outside); a full cycle takes twice that.
pub fn quasi_random_final_time(speed: f64, half_cycle: bool) -> f64 {
    let t = (0.70 - 0.35 * (speed - 0.73) / 2.0).clamp(0.35, 0.70);
    if half_cycle {
        t
    } else {
        2.0 * t
    }
}

/// PredSim's quasi-random guess (getGuess_QR_opti.m): pelvis moving forward
/// at the target speed, every other coordinate at its default, activations
/// and tendon forces 0.1, their rates 0.01 /s, actuator activations and
/// excitations 0.1.
pub fn quasi_random_guess(nlp: &GaitNlp, s: &SimulationSettings) -> Vec<f64> {
    let l = nlp.layout;
    let model = &nlp.dynamics.model;
    let mut x = vec![0.0; nlp.n_variables()];
    let tf = s.guess_final_time.unwrap_or_else(|| quasi_random_final_time(s.speed, s.half_cycle));
    let fx = nlp.settings.forward_coordinate;
    let n_points = nlp.n_state_points();
    let tau = &nlp.radau.tau;
    for p in 0..n_points {
        let (k, r) = (p / 3, p % 3);
        let t = (k as f64 + tau[r]) * tf / s.mesh_intervals as f64;
        for (i, co) in model.coordinates.iter().enumerate() {
            x[nlp.state(p, l.q(i))] = if i == fx {
                s.speed * t
            } else if Some(i) == vertical_coordinate(model) {
                nlp.pelvis_height.unwrap_or(co.default_value)
            } else {
                co.default_value
            };
            x[nlp.state(p, l.qd(i))] = if i == fx { s.speed } else { 0.0 };
        }
        for m in 0..l.nm {
            x[nlp.state(p, l.a(m))] = 0.1;
            x[nlp.state(p, l.ft(m))] = 0.1;
        }
        for k in 0..l.na {
            x[nlp.state(p, l.aa(k))] = 0.1;
        }
    }
    // PredSim's getGuess_QR_opti: ȧ = 0.01 /s, dF̃ᵀ/dt = 0.01 /s, actuator
    // excitations 0.1 (these set IPOPT's gradient-based objective scaling).
    let ns = l.n_states();
    for c in 0..nlp.n_collocation() {
        for m in 0..l.nm {
            x[nlp.control(c, l.da(m) - ns)] = 0.01;
            x[nlp.control(c, l.dft(m) - ns)] = 0.01;
        }
        for k in 0..l.na {
            x[nlp.control(c, l.ea(k) - ns)] = 0.1;
        }
    }
    let last = nlp.final_time();
    x[last] = tf;
    x
}

/// Data-informed guess from a motion (.mot/.sto with coordinate columns):
/// the file's time span is taken as one gait cycle (its first of N when its
/// title, as predgait writes it, ends in "(N gait cycles)"), resampled (linear
/// interpolation) to the collocation points and lasting the file's span or,
/// when set, `guess_final_time`; speeds by central differences;
/// the forward translation starts at 0. Muscle states as the quasi-random
/// guess. Errors name the file and any coordinate column that is missing.
pub fn motion_guess(nlp: &GaitNlp, s: &SimulationSettings, motion: &predgait_osim::Storage, file: &str) -> Result<Vec<f64>, String> {
    let l = nlp.layout;
    let model = &nlp.dynamics.model;
    let time = motion.time().ok_or_else(|| format!("{file}: no 'time' column"))?;
    if time.len() < 2 || time.windows(2).any(|w| w[1] <= w[0]) {
        return Err(format!("{file}: time must increase strictly over at least two rows"));
    }
    let mut cols = Vec::new();
    let mut missing = Vec::new();
    for co in &model.coordinates {
        match motion.column(&co.name) {
            Some(c) => cols.push(Some(c)),
            None if co.locked => cols.push(None),
            None => {
                missing.push(co.name.clone());
                cols.push(None)
            }
        }
    }
    if !missing.is_empty() {
        return Err(format!("{file}: missing coordinate column(s): {}", missing.join(", ")));
    }
    // A file predgait wrote with several cycles (its title says how many)
    // gives its first; a half-cycle problem takes the first half of that.
    let (t0, mut t1) = (time[0], time[time.len() - 1]);
    t1 = t0 + (t1 - t0) / crate::opensim_files::cycles_in_title(&motion.name) as f64;
    if s.half_cycle {
        t1 = 0.5 * (t0 + t1);
    }
    let span = t1 - t0;
    // The motion's own duration, or `guess_final_time` (PredSim's
    // data-informed guess takes its speed rule and compresses the data into it).
    let tf = s.guess_final_time.unwrap_or(span);
    let mut x = quasi_random_guess(nlp, &SimulationSettings { guess_final_time: Some(tf), ..s.clone() });
    let fx = nlp.settings.forward_coordinate;
    let interp = |c: usize, t: f64| -> f64 {
        let k = time.partition_point(|&v| v <= t).clamp(1, time.len() - 1);
        let (ta, tb) = (time[k - 1], time[k]);
        let (a, b) = (motion.data[k - 1][c], motion.data[k][c]);
        a + (b - a) * (t - ta) / (tb - ta)
    };
    let tau = &nlp.radau.tau;
    for p in 0..nlp.n_state_points() {
        let (k, r) = (p / 3, p % 3);
        let t = t0 + (k as f64 + tau[r]) * span / s.mesh_intervals as f64;
        for (i, co) in model.coordinates.iter().enumerate() {
            let Some(c) = cols[i] else { continue };
            let conv = if motion.in_degrees && co.motion_type != MotionType::Translational { std::f64::consts::PI / 180.0 } else { 1.0 };
            // Speeds in the problem's time (the motion's time × tf / span).
            let conv_speed = conv * span / tf;
            let dt = 1e-3 * span;
            let (ta, tb) = ((t - dt).max(t0), (t + dt).min(t1));
            let mut q = interp(c, t) * conv;
            if i == fx {
                q -= interp(c, t0) * conv;
            }
            x[nlp.state(p, l.q(i))] = q;
            x[nlp.state(p, l.qd(i))] = (interp(c, tb) - interp(c, ta)) * conv_speed / (tb - ta);
        }
    }
    // Accelerations at the collocation points from the speeds (Radau derivative).
    let h = tf / s.mesh_intervals as f64;
    for c in 0..nlp.n_collocation() {
        let (k, j) = (c / 3, c % 3 + 1);
        for i in 0..l.nq {
            let d: f64 = (0..4).map(|r| nlp.radau.c[r][j] * x[nlp.state(3 * k + r, l.qd(i))]).sum();
            x[nlp.control(c, i)] = d / h;
        }
    }
    let last = nlp.final_time();
    x[last] = tf;
    Ok(x)
}

/// The solution `x_prev` of a problem on another mesh as a guess for `next`
/// (same model and variables): every state and control interpolated
/// linearly in normalized time between the previous points, the duration
/// kept. Used to refine a coarse solution (mesh continuation).
pub fn interpolated_guess(prev: &GaitNlp, x_prev: &[f64], next: &GaitNlp) -> Vec<f64> {
    let l = next.layout;
    let (ns, nu) = (l.n_states(), l.n_controls());
    // Normalized times of the previous state points and collocation points.
    let time = |nlp: &GaitNlp, p: usize| -> f64 { ((p / 3) as f64 + nlp.radau.tau[p % 3]) / nlp.settings.mesh_intervals as f64 };
    let prev_states: Vec<f64> = (0..prev.n_state_points()).map(|p| time(prev, p)).collect();
    let prev_controls: Vec<f64> = (0..prev.n_collocation()).map(|c| time(prev, c + 1)).collect();
    let interp = |ts: &[f64], t: f64, value: &dyn Fn(usize) -> f64| -> f64 {
        let k = ts.partition_point(|&v| v <= t).clamp(1, ts.len().max(2) - 1);
        let (ta, tb) = (ts[k - 1], ts[k]);
        let w = if tb > ta { ((t - ta) / (tb - ta)).clamp(0.0, 1.0) } else { 0.0 };
        value(k - 1) * (1.0 - w) + value(k) * w
    };
    let mut x = vec![0.0; next.n_variables()];
    for p in 0..next.n_state_points() {
        let t = time(next, p);
        for i in 0..ns {
            x[next.state(p, i)] = interp(&prev_states, t, &|q| x_prev[prev.state(q, i)]);
        }
    }
    for c in 0..next.n_collocation() {
        let t = time(next, c + 1);
        for i in 0..nu {
            x[next.control(c, i)] = interp(&prev_controls, t, &|q| x_prev[prev.control(q, i)]);
        }
    }
    x[next.final_time()] = x_prev[prev.final_time()];
    x
}
