//! `predgait evaluate`: the problem's cost, constraint violations and
//! physics at a given trajectory, without optimizing — predgait's own
//! solution (an output folder's solution.bin: every variable, exact), its
//! OpenSim tables at the mesh points (kinematics.mot, speeds.sto,
//! muscles.sto, actuators.sto: [`MotionTables`]) or PredSim's exported one (a folder of per-mesh-point CSV tables,
//! [`PredSimSolution`]), which is also compared with PredSim's own figures
//! there: cost terms, per-muscle metabolic rates and heat terms, MTU
//! quantities, joint torques and ground reaction forces.

use crate::motion_tables::MotionTables;
use crate::SimError;
use predgait_formats::{FormatError, PredSimSolution};
use predgait_model::Model;
use predgait_ocp::evaluate::{evaluate, evaluate_at, mesh_trajectory_of, Evaluation, MeshTrajectory};
use predgait_ocp::setup::{build_with_guess, Guess, SimulationSettings};
use predgait_ocp::transcription::GaitNlp;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Where a trajectory comes from.
#[derive(Debug, Clone)]
pub enum TrajectorySource {
    /// predgait's solution file (an output folder's solution.bin).
    Solution(PathBuf),
    /// predgait's OpenSim tables at the mesh points (a kinematics.mot and
    /// the tables beside it).
    Tables(Box<MotionTables>),
    /// PredSim's solution exported per mesh point.
    PredSim(Box<PredSimSolution>),
}

impl TrajectorySource {
    /// The trajectory at `path`: a kinematics.mot file (predgait's tables
    /// beside it), or a folder: predgait's output folder (its solution.bin;
    /// without one, its kinematics.mot) or a PredSim export (summary.json
    /// and kinematics_rad.csv).
    pub fn open(path: &Path) -> Result<TrajectorySource, SimError> {
        if path.is_file() {
            return Ok(TrajectorySource::Tables(Box::new(MotionTables::read(path)?)));
        }
        let dir = path;
        if dir.join("solution.bin").is_file() {
            Ok(TrajectorySource::Solution(dir.join("solution.bin")))
        } else if dir.join("kinematics_rad.csv").is_file() {
            Ok(TrajectorySource::PredSim(Box::new(PredSimSolution::read(dir)?)))
        } else if dir.join("kinematics.mot").is_file() {
            Ok(TrajectorySource::Tables(Box::new(MotionTables::read(&dir.join("kinematics.mot"))?)))
        } else {
            Err(SimError::Problem(format!(
                "{}: neither a predgait output folder (solution.bin, or kinematics.mot with speeds.sto and muscles.sto) nor a PredSim solution export (summary.json, kinematics_rad.csv, muscles_*.csv)",
                dir.display()
            )))
        }
    }
}

/// What `predgait evaluate` reports.
#[derive(Debug, Clone, Serialize)]
pub struct EvaluationReport {
    pub trajectory: String,
    /// How the collocation points' values were obtained.
    pub collocation_points: &'static str,
    pub evaluation: Evaluation,
    /// Against PredSim's own figures, for a PredSim export.
    pub predsim: Option<PredSimComparison>,
}

/// Evaluate the problem of `model` with `settings` at `source`. For a PredSim
/// export or predgait's tables the problem is the full cycle on their mesh
/// (their rows); for a predgait solution the settings must be the solve's
/// (its settings.toml).
pub fn evaluate_trajectory(model: &Path, settings: &SimulationSettings, source: &TrajectorySource) -> Result<EvaluationReport, SimError> {
    let model = predgait_model::load_model(model).map_err(SimError::Problem)?;
    match source {
        TrajectorySource::Solution(file) => {
            let mut nlp = build(model, settings)?;
            let sol = predgait_ocp::solution_file::read(file, &nlp).map_err(SimError::Problem)?;
            let mesh = mesh_trajectory_of(&nlp, &sol.x);
            Ok(EvaluationReport {
                trajectory: file.display().to_string(),
                collocation_points: "the solution's own",
                evaluation: evaluate_at(&mut nlp, &sol.x, &mesh),
                predsim: None,
            })
        }
        TrajectorySource::Tables(tables) => {
            // The tables hold one full cycle (a half-cycle solve's mirrored
            // into one): its problem is the full cycle on their mesh.
            let s = SimulationSettings { half_cycle: false, mesh_intervals: tables.mesh_intervals()?, ..settings.clone() };
            let mut nlp = build(model, &s)?;
            let tr = tables.trajectory(&nlp)?;
            let evaluation =
                evaluate(&mut nlp, &tr).map_err(|e| SimError::Problem(format!("{}: {e}", tables.kinematics.file.display())))?;
            Ok(EvaluationReport {
                trajectory: tables.kinematics.file.display().to_string(),
                collocation_points: REBUILT,
                evaluation,
                predsim: None,
            })
        }
        TrajectorySource::PredSim(sol) => {
            let s = SimulationSettings { mesh_intervals: sol.summary.mesh_times_of_one_cycle, ..settings.clone() };
            let mut nlp = build(model, &s)?;
            let tr = predsim_trajectory(sol, &nlp.dynamics.model, nlp.layout.na)?;
            let evaluation = evaluate(&mut nlp, &tr).map_err(SimError::Problem)?;
            let predsim = compare_with_predsim(&nlp, &evaluation, sol, &tr)?;
            Ok(EvaluationReport {
                trajectory: sol.dir.display().to_string(),
                collocation_points: REBUILT,
                evaluation,
                predsim: Some(predsim),
            })
        }
    }
}

/// How a trajectory given at the mesh points reaches the collocation points
/// ([`predgait_ocp::evaluate::collocation_vector`]).
const REBUILT: &str =
    "rebuilt from the mesh points: q, q̇ and q̈ as their collocation polynomials (exact), a linear (exact), F̃ᵀ cubic Hermite";

fn build(model: Model, s: &SimulationSettings) -> Result<GaitNlp, SimError> {
    build_with_guess(model, s, &Guess::QuasiRandom).map_err(SimError::Problem)
}

/// PredSim's export as the problem's mesh trajectory: coordinates and
/// muscles by name. PredSim's `torque_actuators.csv` names no actuator, so
/// its columns `a`, `e` are taken for a model with one activation actuator.
pub fn predsim_trajectory(sol: &PredSimSolution, model: &Model, n_actuators: usize) -> Result<MeshTrajectory, SimError> {
    let n = sol.summary.mesh_times_of_one_cycle;
    let duration = sol.summary.gait_cycle_duration;
    let time = sol.column("kinematics_rad", "time")?;
    let h = duration / n as f64;
    if let Some(k) = (0..n).find(|&k| (time[k] - k as f64 * h).abs() > 1e-6 * duration) {
        return Err(FormatError::new(
            sol.table("kinematics_rad")?.file.display().to_string(),
            format!("line {}, column 'time'", k + 2),
            format!("{} s is not mesh point {k} of {n} over the cycle's {duration} s", time[k]),
        )
        .into());
    }
    let by_point = |columns: Vec<Vec<f64>>| -> Vec<Vec<f64>> { (0..n).map(|k| columns.iter().map(|c| c[k]).collect()).collect() };
    let coords = |suffix: &str| -> Result<Vec<Vec<f64>>, SimError> {
        let cols =
            model.coordinates.iter().map(|c| sol.column("kinematics_rad", &format!("{}:{suffix}", c.name))).collect::<Result<_, _>>()?;
        Ok(by_point(cols))
    };
    let muscles = |table: &str| -> Result<Vec<Vec<f64>>, SimError> {
        let cols = model.muscles.iter().map(|m| sol.column(table, &m.name)).collect::<Result<_, _>>()?;
        Ok(by_point(cols))
    };
    let (aa, ea) = match n_actuators {
        0 => (vec![vec![]; n], vec![vec![]; n]),
        1 => (by_point(vec![sol.column("torque_actuators", "a")?]), by_point(vec![sol.column("torque_actuators", "e")?])),
        k => {
            return Err(SimError::Problem(format!(
                "{}: the model has {k} activation actuators; PredSim's torque_actuators.csv does not name its columns' actuators",
                sol.dir.display()
            )))
        }
    };
    Ok(MeshTrajectory {
        duration,
        q: coords("q")?,
        qd: coords("qdot")?,
        qdd: coords("qddot")?,
        a: muscles("muscles_a")?,
        da: muscles("muscles_da")?,
        ft: muscles("muscles_FTtilde")?,
        dft: muscles("muscles_dFTtilde")?,
        aa,
        ea,
    })
}

/// One cost term: predgait's value at PredSim's trajectory and PredSim's.
#[derive(Debug, Clone, Serialize)]
pub struct TermComparison {
    pub term: String,
    pub predgait: f64,
    pub predsim: f64,
    /// (predgait − PredSim) / PredSim.
    pub relative_difference: f64,
}

/// One per-point quantity over all mesh points and columns (muscles,
/// coordinates, axes).
#[derive(Debug, Clone, Serialize)]
pub struct QuantityComparison {
    pub quantity: String,
    /// PredSim's table and column name pattern.
    pub table: String,
    /// max_k |predgait − PredSim| / max_k |PredSim| of the worst column.
    pub relative_to_range: f64,
    pub worst_column: String,
    /// The largest pointwise |predgait − PredSim| / |PredSim| (points where
    /// |PredSim| ≥ 1 % of its column's largest).
    pub pointwise: f64,
    pub pointwise_at: String,
}

/// predgait at PredSim's trajectory against PredSim's own figures.
#[derive(Debug, Clone, Serialize)]
pub struct PredSimComparison {
    pub objective: TermComparison,
    pub cost_terms: Vec<TermComparison>,
    /// The metabolic term by the rectangle rule over the mesh points from
    /// each side's per-muscle rates: the same quadrature on both sides, so
    /// the difference is the rates' alone.
    pub metabolic_term_mesh_rule: TermComparison,
    pub quantities: Vec<QuantityComparison>,
}

/// predgait's term names and PredSim's labels (its slack terms summed).
const TERMS: [(&str, &[&str]); 6] = [
    ("metabolic_energy", &["metabolic energy"]),
    ("muscle_activation", &["muscle activation"]),
    ("joint_accelerations", &["joint accelerations"]),
    ("passive_torques", &["limit torques"]),
    ("actuator_excitation", &["actuator excitation"]),
    ("slack_controls", &["dadt", "dFdt", "arm accelerations"]),
];

fn term(name: &str, predgait: f64, predsim: f64) -> TermComparison {
    TermComparison { term: name.into(), predgait, predsim, relative_difference: (predgait - predsim) / predsim }
}

/// Compare `ev` (predgait at `sol`'s trajectory `tr`, [`predsim_trajectory`])
/// with `sol`'s own figures.
pub fn compare_with_predsim(
    nlp: &GaitNlp,
    ev: &Evaluation,
    sol: &PredSimSolution,
    tr: &MeshTrajectory,
) -> Result<PredSimComparison, SimError> {
    let model = &nlp.dynamics.model;
    let theirs = &sol.summary.objective_terms_absolute;
    let mut cost_terms = Vec::new();
    for (ours, labels) in TERMS {
        let predsim: f64 = labels.iter().filter_map(|l| theirs.get(*l)).sum();
        cost_terms.push(term(ours, ev.cost_terms.get(ours).copied().unwrap_or(0.0), predsim));
    }
    let objective = term("objective", ev.objective, sol.summary.objective());
    // Rectangle rule (periodic) of the metabolic integrand on both sides.
    let w = &nlp.settings.weights;
    let mass = model.mass();
    let mesh_rule = |rates: &dyn Fn(usize) -> Vec<f64>| -> f64 {
        let n = ev.mesh_points.len();
        let mut d = vec![0.0; model.muscles.len()];
        (0..n).map(|k| w.metabolic_term(&rates(k), mass, &mut d)).sum::<f64>() / (n as f64 * nlp.settings.speed)
    };
    let their_rates: Vec<Vec<f64>> = model.muscles.iter().map(|m| sol.column("metabolics_Edot_gait", &m.name)).collect::<Result<_, _>>()?;
    let metabolic_term_mesh_rule = term(
        "metabolic_energy",
        mesh_rule(&|k| ev.mesh_points[k].muscles.iter().map(|m| m.metabolic_rate).collect()),
        mesh_rule(&|k| their_rates.iter().map(|c| c[k]).collect()),
    );
    let mut quantities = Vec::new();
    type Pick = fn(&predgait_ocp::evaluate::MusclePoint) -> f64;
    // PredSim's F_ce includes the fiber damping, its F_pass does not.
    let muscle_quantities: [(&str, &str, Pick); 15] = [
        ("MTU length", "muscles_lMT", |m| m.mtu_length),
        ("MTU lengthening speed", "muscles_vMT", |m| m.mtu_speed),
        ("fiber length", "muscles_lM", |m| m.fiber_length),
        ("normalized fiber length", "muscles_lMtilde", |m| m.normalized_fiber_length),
        ("fiber velocity", "muscles_vM", |m| m.fiber_velocity),
        ("normalized fiber velocity", "muscles_vMtilde", |m| m.normalized_fiber_velocity),
        ("tendon length", "muscles_lT", |m| m.tendon_length),
        ("tendon force", "muscles_FT", |m| m.tendon_force),
        ("contractile force (active + damping)", "muscles_Fce", |m| m.active_fiber_force + m.damping_force),
        ("passive elastic force", "muscles_Fpass", |m| m.passive_fiber_force - m.damping_force),
        ("metabolic rate", "metabolics_Edot_gait", |m| m.metabolic_rate),
        ("activation heat", "metabolics_Adot", |m| m.activation_heat),
        ("maintenance heat", "metabolics_Mdot", |m| m.maintenance_heat),
        ("shortening heat", "metabolics_Sdot", |m| m.shortening_heat),
        ("mechanical work", "metabolics_Wdot", |m| m.mechanical_work),
    ];
    for (quantity, table, pick) in muscle_quantities {
        if !sol.tables.contains_key(table) {
            continue;
        }
        let mut columns = Vec::new();
        for (m, muscle) in model.muscles.iter().enumerate() {
            let ours: Vec<f64> = ev.mesh_points.iter().map(|p| pick(&p.muscles[m])).collect();
            columns.push((muscle.name.clone(), ours, sol.column(table, &muscle.name)?));
        }
        quantities.push(compare_columns(quantity, table, &columns));
    }
    // The geometry: predgait's surrogate and the exact path (the reference
    // both surrogates approximate) against PredSim's polynomials.
    if sol.tables.contains_key("muscles_lMT") {
        let exact: Vec<_> = (0..tr.q.len()).map(|k| predgait_model::path::muscle_geometry(model, &tr.q[k], &tr.qd[k])).collect();
        let mut columns = Vec::new();
        let mut speeds = Vec::new();
        for (m, muscle) in model.muscles.iter().enumerate() {
            columns.push((muscle.name.clone(), exact.iter().map(|g| g.length[m]).collect(), sol.column("muscles_lMT", &muscle.name)?));
            speeds.push((
                muscle.name.clone(),
                exact.iter().map(|g| g.lengthening_speed[m]).collect(),
                sol.column("muscles_vMT", &muscle.name)?,
            ));
        }
        quantities.push(compare_columns("MTU length, exact path (not the surrogate)", "muscles_lMT", &columns));
        quantities.push(compare_columns("MTU lengthening speed, exact path (not the surrogate)", "muscles_vMT", &speeds));
        // The muscle model alone: predgait's MTU and metabolics at PredSim's
        // own MTU lengths and speeds.
        let d = &nlp.dynamics;
        let mut per_quantity: Vec<Vec<Column>> = vec![Vec::new(); 4];
        let tables = ["muscles_lMtilde", "muscles_vMtilde", "muscles_Fce", "metabolics_Edot_gait"];
        for (m, muscle) in model.muscles.iter().enumerate() {
            let (l, v) = (sol.column("muscles_lMT", &muscle.name)?, sol.column("muscles_vMT", &muscle.name)?);
            let states: Vec<_> =
                (0..tr.q.len()).map(|k| d.muscle_at_length(m, l[k], v[k], [tr.a[k][m], tr.ft[k][m], tr.dft[k][m]])).collect();
            let ours: [Vec<f64>; 4] = [
                states.iter().map(|(o, _)| o.normalized_fiber_length).collect(),
                states.iter().map(|(o, _)| o.normalized_fiber_velocity).collect(),
                states.iter().map(|(o, _)| o.active_fiber_force + o.damping_force).collect(),
                states.iter().map(|(_, r)| r.total).collect(),
            ];
            for (q, (values, table)) in ours.into_iter().zip(tables).enumerate() {
                if sol.tables.contains_key(table) {
                    per_quantity[q].push((muscle.name.clone(), values, sol.column(table, &muscle.name)?));
                }
            }
        }
        let names = ["normalized fiber length", "normalized fiber velocity", "contractile force (active + damping)", "metabolic rate"];
        for ((name, table), columns) in names.iter().zip(tables).zip(&per_quantity) {
            if !columns.is_empty() {
                quantities.push(compare_columns(&format!("{name}, at PredSim's MTU lengths and speeds"), table, columns));
            }
        }
    }
    type PickT = fn(&predgait_ocp::evaluate::CoordinateTorques) -> f64;
    let torque_quantities: [(&str, &str, PickT); 2] =
        [("inverse-dynamics torque", "kinetics_T_ID", |t| t.inverse_dynamics), ("limit torque", "kinetics_T_limit", |t| t.limit)];
    for (quantity, table, pick) in torque_quantities {
        if !sol.tables.contains_key(table) {
            continue;
        }
        let mut columns = Vec::new();
        for (i, c) in model.coordinates.iter().enumerate() {
            let ours: Vec<f64> = ev.mesh_points.iter().map(|p| pick(&p.coordinates[i])).collect();
            columns.push((c.name.clone(), ours, sol.column(table, &c.name)?));
        }
        // Relative to the table's largest torque: the unactuated
        // coordinates' torques are ~0 on both sides.
        quantities.push(compare_columns_to_table_range(quantity, table, &columns));
    }
    if sol.tables.contains_key("ground_reaction") {
        let mut columns = Vec::new();
        for (side, s) in ["r", "l"].iter().enumerate() {
            for (axis, a) in ["x", "y", "z"].iter().enumerate() {
                let name = format!("{s}_GRF_{a}");
                let ours: Vec<f64> = ev.mesh_points.iter().map(|p| p.ground_reaction[side][axis]).collect();
                columns.push((name.clone(), ours, sol.column("ground_reaction", &name)?));
            }
        }
        quantities.push(compare_columns("ground reaction force", "ground_reaction", &columns));
    }
    Ok(PredSimComparison { objective, cost_terms, metabolic_term_mesh_rule, quantities })
}

/// One compared column: its name, predgait's values, PredSim's.
type Column = (String, Vec<f64>, Vec<f64>);

fn compare_columns(quantity: &str, table: &str, columns: &[Column]) -> QuantityComparison {
    let mut out = QuantityComparison {
        quantity: quantity.into(),
        table: table.into(),
        relative_to_range: 0.0,
        worst_column: String::new(),
        pointwise: 0.0,
        pointwise_at: String::new(),
    };
    for (name, ours, theirs) in columns {
        let range = theirs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if range == 0.0 {
            continue;
        }
        let worst = ours.iter().zip(theirs).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / range;
        if worst > out.relative_to_range {
            out.relative_to_range = worst;
            out.worst_column = name.clone();
        }
        for (k, (a, b)) in ours.iter().zip(theirs).enumerate() {
            if b.abs() >= 0.01 * range {
                let r = (a - b).abs() / b.abs();
                if r > out.pointwise {
                    out.pointwise = r;
                    out.pointwise_at = format!("{name}, mesh point {k}");
                }
            }
        }
    }
    out
}

/// As [`compare_columns`], relative to the largest |PredSim| of all columns.
fn compare_columns_to_table_range(quantity: &str, table: &str, columns: &[Column]) -> QuantityComparison {
    let range = columns.iter().flat_map(|(_, _, t)| t.iter()).fold(0.0f64, |m, v| m.max(v.abs()));
    let mut out = compare_columns(quantity, table, columns);
    (out.relative_to_range, out.worst_column) = (0.0, String::new());
    for (name, ours, theirs) in columns {
        let worst = ours.iter().zip(theirs).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / range;
        if worst > out.relative_to_range {
            out.relative_to_range = worst;
            out.worst_column = name.clone();
        }
    }
    out
}
