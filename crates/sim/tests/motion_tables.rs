//! predgait's OpenSim tables (kinematics.mot, speeds.sto, muscles.sto,
//! actuators.sto) read back as the mesh trajectory they were written from:
//! every state and control at the mesh points, to the tables' 8 decimals.

use predgait_ocp::evaluate::{mesh_trajectory_of, MeshTrajectory};
use predgait_ocp::setup::{build_with_guess, Guess, SimulationSettings};
use predgait_ocp::transcription::GaitNlp;
use predgait_sim::motion_tables::MotionTables;
use std::path::{Path, PathBuf};

fn nlp(model: &Path, mesh_intervals: usize) -> GaitNlp {
    problem(model, mesh_intervals, false)
}

fn problem(model: &Path, mesh_intervals: usize, half_cycle: bool) -> GaitNlp {
    let model = predgait_model::load_model(model).unwrap();
    let s = SimulationSettings { mesh_intervals, speed: 1.2, half_cycle, ..SimulationSettings::default() };
    build_with_guess(model, &s, &Guess::QuasiRandom).unwrap()
}

/// The guess with every variable but the duration moved by a different
/// amount, so that no column is zero or repeats another.
fn varied(nlp: &GaitNlp) -> Vec<f64> {
    let mut x = nlp.guess.clone();
    let last = x.len() - 1;
    for (i, v) in x[..last].iter_mut().enumerate() {
        *v += 0.05 * (1.7 * i as f64).sin();
    }
    x
}

/// Write the tables of `x` into a new folder `name`; the folder.
fn write(nlp: &GaitNlp, x: &[f64], name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("predgait-motion-tables-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let tr = predgait_ocp::results::trajectories(nlp, x);
    predgait_ocp::results::write_trajectories(nlp, &tr, &dir).unwrap();
    predgait_ocp::opensim_files::write_opensim_files(nlp, x, &tr, &dir, 1).unwrap();
    dir
}

/// Largest |read − written| of one field, over points and columns.
fn largest(read: &[Vec<f64>], written: &[Vec<f64>]) -> f64 {
    assert_eq!(read.len(), written.len());
    read.iter().flatten().zip(written.iter().flatten()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
}

fn check(read: &MeshTrajectory, written: &MeshTrajectory) {
    assert!((read.duration - written.duration).abs() < 1e-8, "duration {} {}", read.duration, written.duration);
    // 8 decimals (±5e-9): angles in degrees, the rest in SI units.
    for (name, r, w, tol) in [
        ("q", &read.q, &written.q, 1e-8),
        ("qdot", &read.qd, &written.qd, 1e-8),
        ("qdotdot", &read.qdd, &written.qdd, 1e-8),
        ("a", &read.a, &written.a, 1e-8),
        ("FTtilde", &read.ft, &written.ft, 1e-8),
        ("dFTtilde/dt", &read.dft, &written.dft, 1e-8),
        // ȧ from the excitation and activation (each ±5e-9): (e − a)/(τ_act z)
        // with τ_act z ≥ 0.0075 s.
        ("da/dt", &read.da, &written.da, 2e-6),
        ("actuator activation", &read.aa, &written.aa, 1e-8),
        ("actuator excitation", &read.ea, &written.ea, 1e-8),
    ] {
        let d = largest(r, w);
        assert!(d < tol, "{name}: largest difference {d:e} (tolerance {tol:e})");
        // Not a field of zeros (the check would not see a column mix-up).
        assert!(w.iter().flatten().any(|v| v.abs() > 1e-3) || w.iter().all(|p| p.is_empty()), "{name}: all zero");
    }
}

#[test]
fn the_tables_give_back_the_mesh_points_states_and_controls() {
    let model = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim");
    let nlp = nlp(&model, 8);
    let x = varied(&nlp);
    let dir = write(&nlp, &x, "gait9");
    let tables = MotionTables::read(&dir.join("kinematics.mot")).unwrap();
    assert_eq!(tables.mesh_intervals().unwrap(), 8);
    check(&tables.trajectory(&nlp).unwrap(), &mesh_trajectory_of(&nlp, &x));
    // Another mesh is refused, naming the file.
    let other = self::nlp(&model, 10);
    let e = tables.trajectory(&other).unwrap_err().to_string();
    assert!(e.contains("kinematics.mot") && e.contains("8 mesh intervals per cycle") && e.contains("10"), "{e}");
    // A missing column names the table and the column.
    let text = std::fs::read_to_string(dir.join("muscles.sto")).unwrap().replace("soleus_r_tendon_force_rate", "soleus_r_renamed");
    std::fs::write(dir.join("muscles.sto"), text).unwrap();
    let e = MotionTables::read(&dir.join("kinematics.mot")).unwrap().trajectory(&nlp).unwrap_err().to_string();
    assert!(e.contains("muscles.sto") && e.contains("soleus_r_tendon_force_rate") && e.contains("missing"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_half_cycle_solves_tables_are_its_full_cycle() {
    let model = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim");
    let half = problem(&model, 4, true);
    let x = varied(&half);
    let dir = write(&half, &x, "half");
    let tables = MotionTables::read(&dir.join("kinematics.mot")).unwrap();
    assert_eq!(tables.mesh_intervals().unwrap(), 8);
    let full = tables.trajectory(&problem(&model, 8, false)).unwrap();
    let first = mesh_trajectory_of(&half, &x);
    // The first half is the half cycle's own mesh points, the cycle twice its duration.
    let halve = |v: &[Vec<f64>]| v[..4].to_vec();
    assert!((full.duration - 2.0 * first.duration).abs() < 1e-8);
    for (name, r, w) in
        [("q", &full.q, &first.q), ("a", &full.a, &first.a), ("FTtilde", &full.ft, &first.ft), ("da/dt", &full.da, &first.da)]
    {
        let d = largest(&halve(r), w);
        assert!(d < 2e-6, "{name}: {d:e}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_models_activation_actuators_come_from_actuators_sto() {
    let model = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models/cp/BCN_CP1_PredSim.osim");
    if !model.is_file() {
        println!("SKIP: {} absent", model.display());
        return;
    }
    let nlp = nlp(&model, 6);
    assert!(nlp.layout.na > 0, "BCN_CP1 has an activation actuator");
    let x = varied(&nlp);
    let dir = write(&nlp, &x, "bcn");
    check(&MotionTables::read(&dir.join("kinematics.mot")).unwrap().trajectory(&nlp).unwrap(), &mesh_trajectory_of(&nlp, &x));
    std::fs::remove_file(dir.join("actuators.sto")).unwrap();
    let e = MotionTables::read(&dir.join("kinematics.mot")).unwrap().trajectory(&nlp).unwrap_err().to_string();
    assert!(e.contains("actuators.sto is not beside it"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
