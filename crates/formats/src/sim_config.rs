//! SIM.toml, the settings of `predgait simulate`: the model's physics, the cost
//! weights and the solve strategy. Every key is optional (absent: predgait's
//! default, PredSim's for the problem), unknown keys are errors, and the same
//! type writes `settings.toml`, the resolved settings that repeat a run.
//!
//! Units: SI and radians, except the specific tensions (MPa, PredSim's unit).
//! Ranges are checked where the settings are resolved (`predgait-sim`), since
//! some depend on one another (e.g. a distance's reference height needs the
//! body height).

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The whole file.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
    #[serde(default)]
    pub simulation: SimulationSection,
    #[serde(default, skip_serializing_if = "ContactSection::is_empty")]
    pub contact: ContactSection,
    #[serde(default)]
    pub weights: WeightsSection,
    #[serde(default)]
    pub ipopt: IpoptSection,
    /// `[coordinate_bounds.NAME]`: rows replacing the table's (q, q̇, q̈).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub coordinate_bounds: BTreeMap<String, BoundsRow>,
    /// `[specific_tensions]`: muscle = σ (MPa), over `simulation.specific_tensions`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub specific_tensions: BTreeMap<String, f64>,
    /// `[slow_twitch_ratios]`: muscle = ratio in [0, 1], over `simulation.slow_twitch_ratios`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub slow_twitch_ratios: BTreeMap<String, f64>,
    /// `[[distance]]`: transverse-plane distance bounds between body points.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub distance: Vec<DistanceEntry>,
}

/// Full cycle, or half a cycle with left/right symmetry (PredSim's `HalfGaitCycle`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GaitCycle {
    Full,
    Half,
}

/// The smooth form of Bhargava et al. (2004) in the cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MetabolicModelName {
    /// Falisse et al. (2019), as PredSim.
    Predsim,
    /// OpenSim 4.6's Bhargava2004SmoothedMuscleMetabolics.
    Opensim,
}

/// The constants of the De Groote 2016 muscle's curves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MuscleCurvesName {
    /// De Groote et al. (2016) as published, PredSim's.
    Predsim,
    /// OpenSim 4's DeGrooteFregly2016Muscle.
    Opensim,
}

/// The activation dynamics of the activation-rate bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ActivationDynamicsName {
    /// De Groote et al. (2009), PredSim's: −a/τ_deact ≤ ȧ ≤ (1 − a)/τ_act.
    Predsim,
    /// De Groote et al. (2016), OpenSim's DeGrooteFregly2016Muscle.
    DeGroote2016,
}

/// `[simulation]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSection {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gait_cycle: Option<GaitCycle>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mesh_intervals: Option<usize>,
    /// Imposed average speed (m/s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// Duration of the problem's cycle (s): [lower, upper].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_time_bounds: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub activation_bounds: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity_bound_factor: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub acceleration_bound_factor: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pelvis_height_factors: Option<[f64; 2]>,
    /// Absolute pelvis-height bounds (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pelvis_height_bounds: Option<[f64; 2]>,
    /// The subject's height (m): scales `[[distance]]` entries with a `reference_height`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body_height: Option<f64>,
    /// N·m·s/rad on every non-root coordinate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joint_damping: Option<f64>,
    /// Coordinate (exact or unsided name) = damping (N·m·s/rad).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coordinate_damping: Option<BTreeMap<String, f64>>,
    /// Coordinate = linear stiffness about q = 0 (N·m/rad).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coordinate_stiffness: Option<BTreeMap<String, f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub remove_muscles: Option<Vec<String>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub arm_base_joints: Option<Vec<String>>,
    /// "predsim" (PredSim's table), "model" (the .osim ranges) or a CSV file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coordinate_bounds: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub predsim_limit_torques: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tendon_stiffness: Option<f64>,
    /// Muscle-name prefix = factor on tendon stiffness.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tendon_stiffness_scale: Option<BTreeMap<String, f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub muscle_curves: Option<MuscleCurvesName>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub activation_dynamics: Option<ActivationDynamicsName>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub activation_dynamics_smoothing: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metabolic_smoothing: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metabolic_model: Option<MetabolicModelName>,
    /// Pa, for muscles without a per-muscle value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub specific_tension: Option<f64>,
    /// "predsim", "predsim-2024" (PredSim's table before 2026), "none" or a CSV file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub specific_tensions: Option<String>,
    /// "predsim", "none" or a CSV file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slow_twitch_ratios: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub guess_final_time: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub guess_pelvis_height: Option<f64>,
    /// Gait cycles written into the result files (kinematics.mot, grf.mot,
    /// joint_torques.sto); ≥ 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub output_cycles: Option<usize>,
}

/// `[contact]`: values replacing the model's on every contact sphere.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSection {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dissipation: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub static_friction: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dynamic_friction: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub viscous_friction: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transition_velocity: Option<f64>,
}

impl ContactSection {
    pub fn is_empty(&self) -> bool {
        *self == ContactSection::default()
    }
}

/// `[weights]`: the cost's weights (seed eq. 1).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightsSection {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metabolic: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metabolic_exponent: Option<i32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metabolic_per_muscle: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub activation: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joint_acceleration: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub passive_torque: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub actuator_excitation: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slack: Option<f64>,
    /// Subject scale factor s₁ on the metabolic term (seed eq. 2–3; default 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub s1: Option<f64>,
    /// Subject scale factor s₄ on the passive-torque term (seed eq. 2–3; default 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub s4: Option<f64>,
}

/// IPOPT's Hessian of the Lagrangian: predgait's exact one or IPOPT's
/// limited-memory (BFGS) approximation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Hessian {
    Exact,
    LimitedMemory,
}

/// The factor on the objective handed to IPOPT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ObjectiveScaling {
    /// IPOPT's gradient-based scaling of predgait's objective.
    Ipopt,
    /// The factor IPOPT's gradient-based scaling gives PredSim's form of the
    /// objective (distance and duration as variables).
    Predsim,
}

/// A named solve strategy (predgait-sim's presets).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StrategyName {
    /// PredSim's: IPOPT with its limited-memory Hessian on the problem's mesh.
    Predsim,
    /// The 3D models': a coarse limited-memory stage, then predgait's exact
    /// Hessian on the problem's mesh.
    #[serde(rename = "3d")]
    ThreeD,
    /// The 2D models': a coarse limited-memory stage, a second coarse stage
    /// and the problem's mesh with predgait's exact Hessian.
    #[serde(rename = "2d")]
    TwoD,
}

/// One value for every coarse stage, or one per stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PerStage<T> {
    One(T),
    Each(Vec<T>),
}

impl<T> PerStage<T> {
    pub fn values(&self) -> &[T] {
        match self {
            PerStage::One(v) => std::slice::from_ref(v),
            PerStage::Each(v) => v,
        }
    }
}

/// `[ipopt]`: the solve.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IpoptSection {
    /// The preset the keys below refine (default "predsim").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub strategy: Option<StrategyName>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tol: Option<f64>,
    /// IPOPT's constr_viol_tol (its default 1e-4; PredSim sets 1e-6).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub constr_viol_tol: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_iter: Option<i32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mu_strategy: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hessian: Option<Hessian>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub objective_scaling: Option<ObjectiveScaling>,
    /// IPOPT's own log (print level 5) to DIR/ipopt.log.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub log: Option<bool>,
    /// With the exact Hessian, each iteration's inertia correction starts
    /// from the last one that worked.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub carry_inertia_correction: Option<bool>,
    /// A quasi-random guess's first coarse stage solves a half gait cycle
    /// (PredSim's limited-memory settings); the next stage starts from its
    /// mirror image as a full cycle.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quasi_random_half_cycle: Option<bool>,
    /// Coarser meshes solved first, each from the previous solution.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mesh_continuation: Option<Vec<usize>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mesh_continuation_hessian: Option<PerStage<Hessian>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mesh_continuation_tol: Option<f64>,
    /// The limited-memory coarse stages' history (IPOPT's
    /// limited_memory_max_history).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mesh_continuation_memory: Option<i32>,
    /// Stop a solve whose dual infeasibility stays above this value ...
    #[serde(skip_serializing_if = "Option::is_none")]
    pub divergence_dual_infeasibility: Option<f64>,
    /// ... for this many iterations in a row (reported as diverged).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub divergence_iterations: Option<i32>,
    /// Stop a solve (each mesh stage) after this many seconds of wall time.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_limit: Option<f64>,
    /// A solve run by a child process is killed as stalled when no
    /// iteration has ended for this many times its longest iteration ...
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stall_factor: Option<f64>,
    /// ... or for this many seconds, whichever is longer ...
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stall_min_seconds: Option<f64>,
    /// ... or, before its first iteration, for this many seconds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stall_startup_seconds: Option<f64>,
    /// Any other IPOPT option by name, over the strategy's.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub options: BTreeMap<String, toml::Value>,
    /// IPOPT options of the coarse stages only (a value may be a list, one
    /// per stage), over the strategy's and `options`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub mesh_continuation_options: BTreeMap<String, toml::Value>,
}

/// `[coordinate_bounds.NAME]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundsRow {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub q: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub qdot: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub qddot: Option<[f64; 2]>,
}

/// `[[distance]]`: body points (body-frame offsets, m; default the origin)
/// whose transverse-plane distance stays in [min, max] (m); with
/// `reference_height`, min and max are for a body of that height and scale
/// with `simulation.body_height`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistanceEntry {
    pub body_a: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point_a: Option<[f64; 3]>,
    pub body_b: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point_b: Option<[f64; 3]>,
    pub min: f64,
    pub max: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_height: Option<f64>,
}

impl SimConfig {
    /// Parse SIM.toml text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<SimConfig, crate::FormatError> {
        crate::toml_read::from_toml(text, file, crate::toml_read::Context::Simulation)
    }

    /// The TOML text of these settings.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("SIM.toml values are TOML-representable")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_keys_and_wrong_types_are_refused_with_their_place() {
        let e = SimConfig::parse("[simulation]\nspeeed = 1.0\n", "SIM.toml").unwrap_err().to_string();
        assert!(e.starts_with("SIM.toml") && e.contains("speeed"), "{e}");
        let e = SimConfig::parse("[ipopt]\nmax_iter = 2.9\n", "SIM.toml").unwrap_err().to_string();
        assert!(e.contains("max_iter"), "{e}");
        let e = SimConfig::parse("[nonsense]\n", "SIM.toml").unwrap_err().to_string();
        assert!(e.contains("nonsense"), "{e}");
        let e = SimConfig::parse("[ipopt]\nhessian = \"approximate\"\n", "SIM.toml").unwrap_err().to_string();
        assert!(e.contains("approximate"), "{e}");
    }

    #[test]
    fn per_stage_values_and_strategy_names_read() {
        let c = SimConfig::parse(
            "[ipopt]\nstrategy = \"3d\"\nmesh_continuation = [20, 50]\nmesh_continuation_hessian = [\"limited-memory\", \"exact\"]\n",
            "SIM.toml",
        )
        .unwrap();
        assert_eq!(c.ipopt.strategy, Some(StrategyName::ThreeD));
        assert_eq!(c.ipopt.mesh_continuation_hessian.unwrap().values(), &[Hessian::LimitedMemory, Hessian::Exact]);
        let c = SimConfig::parse("[ipopt]\nmesh_continuation_hessian = \"exact\"\n", "SIM.toml").unwrap();
        assert_eq!(c.ipopt.mesh_continuation_hessian.unwrap().values(), &[Hessian::Exact]);
    }

    #[test]
    fn written_text_reads_back_to_the_same_config() {
        let text = "[simulation]\ngait_cycle = \"half\"\nspeed = 1.2\ncoordinate_damping = { mtp_angle = 2.0 }\n\n[weights]\nmetabolic = 500.0\n\n[ipopt]\ntol = 1e-4\n\n[ipopt.options]\nmumps_scaling = 0\n\n[coordinate_bounds.pelvis_tilt]\nq = [-0.5, 0.5]\n\n[[distance]]\nbody_a = \"calcn_r\"\nbody_b = \"calcn_l\"\nmin = 0.09\nmax = 2.0\n";
        let c = SimConfig::parse(text, "SIM.toml").unwrap();
        let again = SimConfig::parse(&c.to_toml(), "written").unwrap();
        assert_eq!(c, again);
    }
}
