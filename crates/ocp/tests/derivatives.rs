//! The transcription's exact sparse Jacobian and objective gradient equal
//! central finite differences on a small mesh of the default model.
mod common;
use predgait_ocp::setup::{build, SimulationSettings};
use std::path::PathBuf;

#[test]
fn jacobian_and_gradient_match_finite_differences() {
    check(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim"));
}

#[test]
fn jacobian_and_gradient_match_finite_differences_bcn_cp1() {
    let Some(p) = common::shared("models/cp/BCN_CP1_PredSim.osim", "BCN_CP1") else { return };
    check(&p);
}

/// With a half gait cycle (mirrored periodicity) and a distance constraint
/// between the feet, both of which add their own Jacobian entries; the legs
/// stand in for arms (their accelerations weighted as slack controls).
#[test]
fn jacobian_matches_finite_differences_half_cycle_with_distance_constraint() {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim");
    let distance = common::feet_apart();
    check_with(
        &p,
        SimulationSettings {
            half_cycle: true,
            distance_constraints: vec![distance],
            arm_base_joints: Some(vec!["hip".into()]),
            ..settings()
        },
    );
}

/// With a joint spring and damper on some coordinates (the MTP
/// spring–damper's form) and a muscle removed: their entries are in the
/// sparsity pattern (a missing entry shows as a finite-difference mismatch).
#[test]
fn jacobian_matches_finite_differences_with_coordinate_springs_and_a_removed_muscle() {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim");
    check_with(
        &p,
        SimulationSettings {
            coordinate_stiffness: vec![("ankle_angle".into(), 25.0), ("lumbar_extension".into(), 40.0)],
            coordinate_damping: vec![("ankle_angle".into(), 2.0), ("pelvis_tilt".into(), 1.0)],
            removed_muscles: vec!["bifemsh".into()],
            ..settings()
        },
    );
}

#[test]
fn unknown_names_in_per_coordinate_settings_are_errors() {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim");
    let model = predgait_model::load_model(&p).unwrap();
    let e =
        build(model.clone(), &SimulationSettings { coordinate_stiffness: vec![("mtp_angle".into(), 25.0)], ..settings() }).err().unwrap();
    assert!(e.contains("coordinate_stiffness") && e.contains("mtp_angle"), "{e}");
    let e = build(model.clone(), &SimulationSettings { removed_muscles: vec!["quad_fem".into()], ..settings() }).err().unwrap();
    assert!(e.contains("remove_muscles") && e.contains("quad_fem"), "{e}");
    let nlp = build(model, &SimulationSettings { removed_muscles: vec!["bifemsh".into()], ..settings() }).unwrap();
    assert_eq!(nlp.layout.nm, 16);
    assert!(nlp.dynamics.model.muscles.iter().all(|m| !m.name.starts_with("bifemsh")));
}

fn settings() -> SimulationSettings {
    SimulationSettings { mesh_intervals: 2, speed: 1.2, ..Default::default() }
}

fn check(path: &std::path::Path) {
    check_with(path, settings());
}

fn check_with(path: &std::path::Path, settings: SimulationSettings) {
    let model = predgait_model::load_model(path).expect("run scripts/fetch-models.sh");
    let mut nlp = build(model, &settings).unwrap();
    let n = nlp.n_variables();
    let m = nlp.n_constraints();
    // A non-trivial point: the guess perturbed inside the bounds.
    let x = common::perturbed_guess(&nlp);
    let structure = nlp.jacobian_structure();
    let mut vals = vec![0.0; structure.len()];
    nlp.jacobian_values(&x, &mut vals);
    let mut dense = vec![vec![0.0; n]; m];
    for (k, &(r, c)) in structure.iter().enumerate() {
        dense[r][c] += vals[k];
    }
    let mut grad = vec![0.0; n];
    nlp.gradient(&x, &mut grad);
    let (mut gp, mut gm) = (vec![0.0; m], vec![0.0; m]);
    let mut worst_j: f64 = 0.0;
    let mut worst_g: f64 = 0.0;
    for j in 0..n {
        let h = 1e-6 * (1.0 + x[j].abs());
        let mut xp = x.clone();
        xp[j] += h;
        let mut xm = x.clone();
        xm[j] -= h;
        nlp.constraints(&xp, &mut gp);
        let fp = nlp.objective(&xp);
        nlp.constraints(&xm, &mut gm);
        let fm = nlp.objective(&xm);
        for r in 0..m {
            let fd = (gp[r] - gm[r]) / (2.0 * h);
            let err = (dense[r][j] - fd).abs() / (1.0 + fd.abs());
            worst_j = worst_j.max(err);
            assert!(err < 1e-5, "dg[{r}]/dx[{j}]: exact {} fd {fd}", dense[r][j]);
        }
        let fd = (fp - fm) / (2.0 * h);
        let err = (grad[j] - fd).abs() / (1.0 + fd.abs());
        worst_g = worst_g.max(err);
        assert!(err < 1e-5, "df/dx[{j}]: exact {} fd {fd}", grad[j]);
    }
    println!(
        "{n} variables, {m} constraints, {} Jacobian nonzeros, {} colors; worst Jacobian error {worst_j:.1e}, gradient {worst_g:.1e}",
        structure.len(),
        nlp.sparsity.n_colors
    );
}

/// Evaluations are pure functions of x: the same point gives bit-identical
/// constraints, Jacobian and gradient whatever was evaluated before (each
/// thread reuses its workspace across points, so leftover state would show).
#[test]
fn evaluation_is_deterministic() {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim");
    let model = predgait_model::load_model(&p).expect("run scripts/fetch-models.sh");
    let mut nlp = build(model, &SimulationSettings { mesh_intervals: 6, speed: 1.2, ..Default::default() }).unwrap();
    let (lo, hi) = nlp.variable_bounds();
    let point = |phase: f64| -> Vec<f64> {
        nlp.guess
            .iter()
            .enumerate()
            .map(|(i, &g)| (g + 0.05 * (hi[i] - lo[i]).min(2.0) * ((i as f64 * 0.77 + phase).sin())).clamp(lo[i], hi[i]))
            .collect()
    };
    let (x1, x2) = (point(0.0), point(1.3));
    let eval = |nlp: &mut predgait_ocp::transcription::GaitNlp, x: &[f64]| {
        let mut g = vec![0.0; nlp.n_constraints()];
        nlp.constraints(x, &mut g);
        let mut j = vec![0.0; nlp.jacobian_structure().len()];
        nlp.jacobian_values(x, &mut j);
        let mut grad = vec![0.0; x.len()];
        nlp.gradient(x, &mut grad);
        (g, j, grad, nlp.objective(x))
    };
    let first = eval(&mut nlp, &x1);
    for _ in 0..3 {
        eval(&mut nlp, &x2);
        let again = eval(&mut nlp, &x1);
        assert!(first.0.iter().zip(&again.0).all(|(a, b)| a.to_bits() == b.to_bits()), "constraints differ");
        assert!(first.1.iter().zip(&again.1).all(|(a, b)| a.to_bits() == b.to_bits()), "Jacobian differs");
        assert!(first.2.iter().zip(&again.2).all(|(a, b)| a.to_bits() == b.to_bits()), "gradient differs");
        assert_eq!(first.3.to_bits(), again.3.to_bits());
    }
}
