//! The exact Hessian of the Lagrangian σ∇²f + Σ λᵣ∇²gᵣ equals fourth-order
//! central finite differences of the exact Lagrangian gradient σ∇f + Jᵀλ, and its
//! pattern holds every nonzero (a missing entry shows as a mismatch).
mod common;
use predgait_ocp::setup::{build, SimulationSettings};
use predgait_ocp::transcription::GaitNlp;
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

/// A branched 3D tree (pelvis, two 4-DOF legs) with the feet kept apart:
/// the skeleton's blocks by subtree leave the legs' cross blocks out of the
/// pattern except where the distance couples them.
#[test]
fn hessian_matches_finite_differences_3d_legs() {
    let s = SimulationSettings { mesh_intervals: 2, speed: 1.2, distance_constraints: vec![common::feet_apart()], ..Default::default() };
    check(&registry("gait14dof22musc.osim"), s);
}

/// The same with the Falisse et al. 2022 model's arms, trunk and toes.
#[test]
fn hessian_matches_finite_differences_falisse() {
    let Some(p) = common::shared("models/predsim/Falisse_et_al_2022.osim", "Falisse Hessian") else { return };
    let s = SimulationSettings {
        mesh_intervals: 1,
        speed: 1.33,
        half_cycle: true,
        distance_constraints: vec![common::feet_apart()],
        ..Default::default()
    };
    check(&p, s);
}

/// The CP child's model has arm-free 2D muscles; its ActivationCoordinate
/// actuators (if any) and lumbar muscles exercise the remaining paths.
#[test]
fn hessian_matches_finite_differences_bcn_cp1() {
    let Some(p) = common::shared("models/cp/BCN_CP1_PredSim.osim", "BCN_CP1 Hessian") else { return };
    check(&p, SimulationSettings { mesh_intervals: 2, speed: 1.124, ..Default::default() });
}

fn lagrangian_gradient(nlp: &mut GaitNlp, x: &[f64], sigma: f64, lambda: &[f64], s: &[(usize, usize)]) -> Vec<f64> {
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
    // through the whole point function, and the diagonal blocks by
    // symmetric hyper-duals (default) those by general ones; each way has
    // its own pattern, so the entries are compared by (row, column).
    let entries = |hs: &[(usize, usize)], hv: &[f64]| {
        let mut e = std::collections::HashMap::new();
        for (&rc, &v) in hs.iter().zip(hv) {
            *e.entry(rc).or_insert(0.0) += v;
        }
        e
    };
    let default = entries(&hs, &hv);
    type Way = fn(&mut GaitNlp, bool);
    let ways: [(&str, Way); 2] = [
        ("muscle blocks through the whole point function", |nlp, on| nlp.use_direct_muscle_hessian(!on)),
        ("general hyper-duals on diagonal blocks", |nlp, on| nlp.use_symmetric_diagonal_blocks(!on)),
    ];
    for (way, set) in ways {
        set(&mut nlp, true);
        let other_hs = nlp.hessian_structure().unwrap();
        let mut other = vec![0.0; other_hs.len()];
        nlp.hessian_values(&x, sigma, &lambda, &mut other);
        set(&mut nlp, false);
        let other = entries(&other_hs, &other);
        assert_eq!(other.len(), default.len(), "{way}: the same entries");
        let differ =
            default.iter().map(|(rc, a)| (a - other.get(rc).copied().unwrap_or(f64::NAN)).abs() / (1.0 + a.abs())).fold(0.0, f64::max);
        assert!(differ < 1e-12, "{way}: differs from the default by {differ:e}");
    }
    // Hyper-duals of the smaller size on the blocks that fit them (default)
    // give the values of the larger ones to the bit: each part is computed
    // from the same parts of the operands.
    nlp.use_small_hyper_duals(false);
    assert_eq!(nlp.hessian_structure().unwrap(), hs, "the same pattern");
    let mut larger = vec![0.0; hs.len()];
    nlp.hessian_values(&x, sigma, &lambda, &mut larger);
    nlp.use_small_hyper_duals(true);
    if let Some(k) = hv.iter().zip(&larger).position(|(a, b)| a.to_bits() != b.to_bits()) {
        panic!("entry {k} {:?}: {:e} on the smaller hyper-duals, {:e} on the larger", hs[k], hv[k], larger[k]);
    }
    let to_dense = |hs: &[(usize, usize)], hv: &[f64]| {
        let mut dense = vec![vec![0.0; n]; n];
        for (&(r, c), v) in hs.iter().zip(hv) {
            assert!(r >= c, "upper-triangle entry ({r}, {c})");
            dense[r][c] += v;
            if r != c {
                dense[c][r] += v;
            }
        }
        dense
    };
    let dense = to_dense(&hs, &hv);
    // The skeleton's blocks by subtree (default) equal those of every chunk
    // pair through the whole skeleton, whose pattern has at least as many entries.
    nlp.enable_exact_hessian_with(false).unwrap();
    let hs_all = nlp.hessian_structure().unwrap();
    let mut hv_all = vec![0.0; hs_all.len()];
    nlp.hessian_values(&x, sigma, &lambda, &mut hv_all);
    nlp.enable_exact_hessian_with(true).unwrap();
    let all = to_dense(&hs_all, &hv_all);
    // Relative to the column's largest entry: the two paths sum the bodies'
    // terms in other orders, and contact terms (stiffness ~1e6 N/m) cancel
    // to entries far below them (differences ~1e-10 of the column).
    let mut differ: f64 = 0.0;
    for j in 0..n {
        let scale = 1.0 + all.iter().fold(0.0f64, |a, row| a.max(row[j].abs()));
        for i in 0..n {
            differ = differ.max((dense[i][j] - all[i][j]).abs() / scale);
        }
    }
    println!("skeleton by subtree: {} Hessian entries, {} through the whole skeleton", hs.len(), hs_all.len());
    assert!(differ < 1e-9, "skeleton blocks: by subtree and through the whole skeleton differ by {differ:e}");
    assert!(hs.len() <= hs_all.len());
    let js = nlp.jacobian_structure();
    let mut worst: f64 = 0.0;
    let mut worst_at = (0, 0);
    for j in 0..n {
        if lo[j] == hi[j] {
            continue;
        }
        // Falisse's toes make smaller steps round-off bound (its worst error
        // grows 10× per 10× smaller step from here).
        let h = 1e-4 * (1.0 + x[j].abs());
        let mut at = |k: f64| {
            let mut xs = x.clone();
            xs[j] += k * h;
            lagrangian_gradient(&mut nlp, &xs, sigma, &lambda, &js)
        };
        let (gp, gm, gp2, gm2) = (at(1.0), at(-1.0), at(2.0), at(-2.0));
        let scale = 1.0 + dense[j].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for i in 0..n {
            if lo[i] == hi[i] {
                continue;
            }
            // Fourth-order central difference (error O(h⁴)).
            let fd = (8.0 * (gp[i] - gm[i]) - (gp2[i] - gm2[i])) / (12.0 * h);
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
