//! The exact Hessian of the Lagrangian σ∇²f + Σ λᵣ∇²gᵣ equals central
//! finite differences of the exact Lagrangian gradient σ∇f + Jᵀλ, and its
//! pattern holds every nonzero (a missing entry shows as a mismatch).
mod common;
use predgait_ocp::setup::{build, SimulationSettings};
use std::path::PathBuf;

fn registry(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry").join(name)
}

#[test]
fn hessian_matches_finite_differences_of_the_lagrangian_gradient() {
    check(&registry("gait9dof18musc.osim"), SimulationSettings { mesh_intervals: 2, speed: 1.2, ..Default::default() });
}

/// With a distance constraint, coordinate springs and the half-cycle
/// symmetry, and an actuator-free model's cost terms; the legs stand in for
/// arms (their accelerations weighted as slack controls).
#[test]
fn hessian_matches_finite_differences_half_cycle_distance_springs() {
    let distance = common::feet_apart();
    check(
        &registry("gait9dof18musc.osim"),
        SimulationSettings {
            mesh_intervals: 2,
            speed: 1.2,
            half_cycle: true,
            distance_constraints: vec![distance],
            coordinate_stiffness: vec![("ankle_angle".into(), 25.0)],
            coordinate_damping: vec![("ankle_angle".into(), 2.0)],
            arm_base_joints: Some(vec!["hip".into()]),
            ..Default::default()
        },
    );
}

/// The CP child's model has arm-free 2D muscles; its ActivationCoordinate
/// actuators (if any) and lumbar muscles exercise the remaining paths.
#[test]
fn hessian_matches_finite_differences_bcn_cp1() {
    let Some(p) = common::shared("models/cp/BCN_CP1_PredSim.osim", "BCN_CP1 Hessian") else { return };
    check(&p, SimulationSettings { mesh_intervals: 2, speed: 1.124, ..Default::default() });
}

fn lagrangian_gradient(
    nlp: &mut predgait_ocp::transcription::GaitNlp,
    x: &[f64],
    sigma: f64,
    lambda: &[f64],
    s: &[(usize, usize)],
) -> Vec<f64> {
    let mut g = vec![0.0; x.len()];
    nlp.gradient(x, &mut g);
    g.iter_mut().for_each(|v| *v *= sigma);
    let mut vals = vec![0.0; s.len()];
    nlp.jacobian_values(x, &mut vals);
    for (&(r, c), v) in s.iter().zip(&vals) {
        g[c] += v * lambda[r];
    }
    g
}

fn check(path: &std::path::Path, settings: SimulationSettings) {
    let model = predgait_model::load_model(path).expect("run scripts/fetch-models.sh");
    let mut nlp = build(model, &settings).unwrap();
    nlp.enable_exact_hessian().unwrap();
    let (n, m) = (nlp.n_variables(), nlp.n_constraints());
    let (lo, hi) = nlp.variable_bounds();
    let x = common::perturbed_guess(&nlp);
    // Multipliers of both signs and varied size on every row.
    let lambda: Vec<f64> = (0..m).map(|r| ((r as f64 * 1.37).sin() + 0.3) * (1.0 + (r % 7) as f64)).collect();
    let sigma = 0.7;
    let hs = nlp.hessian_structure().unwrap();
    let mut hv = vec![0.0; hs.len()];
    nlp.hessian_values(&x, sigma, &lambda, &mut hv);
    // The muscles' blocks from their own inputs (default) equal those
    // through the whole point function.
    nlp.use_direct_muscle_hessian(false);
    let mut through = vec![0.0; hs.len()];
    nlp.hessian_values(&x, sigma, &lambda, &mut through);
    nlp.use_direct_muscle_hessian(true);
    let differ = hv.iter().zip(&through).map(|(a, b)| (a - b).abs() / (1.0 + a.abs())).fold(0.0, f64::max);
    assert!(differ < 1e-12, "muscle blocks: the two paths differ by {differ:e}");
    let mut dense = vec![vec![0.0; n]; n];
    for (&(r, c), v) in hs.iter().zip(&hv) {
        assert!(r >= c, "upper-triangle entry ({r}, {c})");
        dense[r][c] += v;
        if r != c {
            dense[c][r] += v;
        }
    }
    let js = nlp.jacobian_structure();
    let mut worst: f64 = 0.0;
    let mut worst_at = (0, 0);
    for j in 0..n {
        if lo[j] == hi[j] {
            continue;
        }
        let h = 1e-6 * (1.0 + x[j].abs());
        let mut xp = x.clone();
        xp[j] += h;
        let mut xm = x.clone();
        xm[j] -= h;
        let gp = lagrangian_gradient(&mut nlp, &xp, sigma, &lambda, &js);
        let gm = lagrangian_gradient(&mut nlp, &xm, sigma, &lambda, &js);
        let scale = 1.0 + dense[j].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for i in 0..n {
            if lo[i] == hi[i] {
                continue;
            }
            let fd = (gp[i] - gm[i]) / (2.0 * h);
            let err = (dense[i][j] - fd).abs() / (scale + fd.abs());
            if err > worst {
                worst = err;
                worst_at = (i, j);
            }
        }
    }
    let (i, j) = worst_at;
    println!(
        "{n} variables, {} Hessian entries; worst relative error {worst:.1e} at ({}, {})",
        hs.len(),
        nlp.describe_variable(i),
        nlp.describe_variable(j)
    );
    assert!(worst < 1e-5, "H[{i}][{j}] ({} / {}): exact {}", nlp.describe_variable(i), nlp.describe_variable(j), dense[i][j]);
}
