//! A small predictive problem solves to IPOPT's "Optimal Solution Found":
//! the registry model gait9dof18musc (the README demo's settings, from
//! PredSim's quasi-random guess; needs nothing outside the project) and the
//! CP child's 2D model (BCN_CP1, PredSim's settings for it) on a coarse
//! mesh from the child's measured gait, full cycle and half cycle with
//! left/right symmetry. The solution is checked independently of IPOPT's
//! verdict: every constraint holds, the cycle is periodic (mirrored for the
//! half cycle) and the pelvis moves at the imposed speed; a second solve of
//! the same problem ends at the same point.
mod common;
use common::shared;
use predgait_ocp::setup::{build_with_guess, ContactOverride, Guess, SimulationSettings};
use predgait_ocp::solve::solve;
use std::path::PathBuf;

fn solve_bcn(half_cycle: bool, mesh: usize, exact_hessian: bool) {
    let (Some(model), Some(motion)) =
        (shared("models/cp/BCN_CP1_PredSim.osim", "converges"), shared("data/cp/BCN_CP1/CP1_T0_10_IK_adjusted.mot", "converges"))
    else {
        return;
    };
    let s = SimulationSettings {
        mesh_intervals: mesh,
        speed: 1.124,
        half_cycle,
        tendon_stiffness_scale: vec![("soleus".into(), 0.5), ("gastroc".into(), 0.5)],
        specific_tension: 0.75e6,
        ..Default::default()
    };
    let guess = Guess::Motion(predgait_osim::read_storage(&motion).unwrap(), motion.display().to_string());
    solve_and_check(&model, &s, &guess, 1500, !half_cycle && !exact_hessian, exact_hessian);
}

/// Solve to "Optimal Solution Found" within `max_iter` iterations and check
/// the returned point independently; `again`: a second solve of the same
/// problem takes the same path bit for bit; `exact_hessian`: IPOPT gets the
/// exact Hessian of the Lagrangian instead of its limited-memory one.
fn solve_and_check(model: &std::path::Path, s: &SimulationSettings, guess: &Guess, max_iter: i32, again: bool, exact_hessian: bool) {
    let half_cycle = s.half_cycle;
    let mesh = s.mesh_intervals;
    let model = predgait_model::load_model(model).unwrap();
    let mut nlp = build_with_guess(model, s, guess).unwrap();
    if exact_hessian {
        nlp.enable_exact_hessian().unwrap();
    }
    // PredSim's constraint-violation tolerance (S.solver.constr_viol_tol_ipopt
    // = 6), so that IPOPT guarantees the 1e-6 checked below at the point it
    // tested; honor_original_bounds = no returns that point (IPOPT would
    // otherwise project it onto the unrelaxed variable bounds, moving the
    // constraint values by up to ~1e-6).
    let opts = predgait_ipopt::SolverOptions {
        max_iter,
        extra: vec![
            ("constr_viol_tol".into(), predgait_ipopt::OptionValue::Num(1e-6)),
            ("honor_original_bounds".into(), predgait_ipopt::OptionValue::Str("no".into())),
        ],
        ..Default::default()
    };
    let start = nlp.guess.clone();
    let r_start = start.clone();
    let r = solve(&mut nlp, start, &opts, |_| true).unwrap();
    println!("half_cycle {half_cycle}, N {mesh}: {} after {} iterations, objective {:.3}", r.status, r.iterations, r.objective);
    assert!(r.status.is_success(), "{}", r.status);
    if again {
        // Reproducible: the same problem takes the same path (predgait_ipopt
        // runs SCOTCH and OpenBLAS single-threaded for this).
        let again = solve(&mut nlp, r_start.clone(), &opts, |_| true).unwrap();
        assert_eq!(again.iterations, r.iterations);
        assert!(again.x.iter().zip(&r.x).all(|(a, b)| a.to_bits() == b.to_bits()), "a second solve ended elsewhere");
    }

    // Independent checks on the returned point (unscaled constraints).
    let x = &r.x;
    let mut g = vec![0.0; nlp.n_constraints()];
    nlp.constraints(x, &mut g);
    let (glo, ghi) = nlp.constraint_bounds();
    let scales = nlp.constraint_scales();
    let violation = |i: usize| (glo[i] - g[i]).max(g[i] - ghi[i]).max(0.0) / scales[i];
    let w = (0..g.len()).max_by(|&a, &b| violation(a).total_cmp(&violation(b))).unwrap();
    let worst = violation(w);
    assert!(worst < 1e-6, "constraint violation {worst:.3e} at row {w}: {}", nlp.describe_row(w));
    let l = nlp.layout;
    let last = nlp.n_state_points() - 1;
    let fx = nlp.settings.forward_coordinate;
    let tf = x[nlp.final_time()];
    let moved = x[nlp.state(last, l.q(fx))] - x[nlp.state(0, l.q(fx))];
    assert!((moved - s.speed * tf).abs() < 1e-6 * s.speed * tf, "distance {moved} vs {}", s.speed * tf);
    let names: Vec<&str> = nlp.dynamics.model.coordinates.iter().map(|c| c.name.as_str()).collect();
    for (i, name) in names.iter().enumerate() {
        if i == fx {
            continue;
        }
        // The end state is the start state (full cycle) or its mirror image.
        let partner = if half_cycle {
            predgait_ocp::setup::mirror_name(name).map(|m| names.iter().position(|n| *n == m).unwrap()).unwrap_or(i)
        } else {
            i
        };
        let (end, start) = (x[nlp.state(last, l.q(i))], x[nlp.state(0, l.q(partner))]);
        assert!((end - start).abs() < 1e-6, "{name}: end {end} vs start of {} {start}", names[partner]);
    }
    assert!(tf > s.final_time_bounds[0] && tf < s.final_time_bounds[1], "duration {tf} at a bound {:?}", s.final_time_bounds);
}

/// The registry model's half cycle (the README demo's settings before it
/// solved the full cycle, 25 intervals) with left/right symmetry from the
/// quasi-random guess. IPOPT's path
/// from this guess depends on the processor's rounding: on 20 intervals one
/// processor ends at a local optimum with the half cycle at its 0.9 s upper
/// bound and twice the objective (docs/benchmarks.md).
#[test]
fn default_model_half_cycle_converges() {
    let model = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim");
    let s = SimulationSettings {
        mesh_intervals: 25,
        speed: 1.2,
        half_cycle: true,
        final_time_bounds: [0.45, 0.9],
        specific_tension: 0.75e6,
        contact: ContactOverride { stiffness: Some(2.6e6), viscous_friction: Some(0.5), ..Default::default() },
        ..Default::default()
    };
    solve_and_check(&model, &s, &Guess::QuasiRandom, 1500, false, false);
}

#[test]
fn bcn_cp1_full_cycle_converges() {
    solve_bcn(false, 10, false);
}

#[test]
fn bcn_cp1_half_cycle_with_symmetry_converges() {
    solve_bcn(true, 10, false);
}

/// The exact Hessian through IPOPT (examples/predsim-cp-2d.toml's choice).
#[test]
fn bcn_cp1_full_cycle_converges_with_the_exact_hessian() {
    solve_bcn(false, 10, true);
}

/// Continuing from a solution (`solution.bin`, IPOPT's warm start with its
/// multipliers): the exact Hessian, started at the optimum it found, stays
/// there and converges again within a few iterations (BCN_CP1 on 100
/// intervals: 8 against 132 from the measured gait).
#[test]
fn bcn_cp1_warm_start_from_its_solution_converges_at_once() {
    let (Some(model), Some(motion)) =
        (shared("models/cp/BCN_CP1_PredSim.osim", "warm start"), shared("data/cp/BCN_CP1/CP1_T0_10_IK_adjusted.mot", "warm start"))
    else {
        return;
    };
    let s = SimulationSettings { mesh_intervals: 10, speed: 1.124, specific_tension: 0.75e6, ..Default::default() };
    let guess = Guess::Motion(predgait_osim::read_storage(&motion).unwrap(), motion.display().to_string());
    let mut nlp = build_with_guess(predgait_model::load_model(&model).unwrap(), &s, &guess).unwrap();
    nlp.enable_exact_hessian().unwrap();
    let opts = predgait_ipopt::SolverOptions { max_iter: 1500, ..Default::default() };
    let start = nlp.guess.clone();
    let (cold, multipliers) = predgait_ocp::solve::solve_from(&mut nlp, start, None, &opts, |_| true).unwrap();
    assert!(cold.status.is_success(), "{}", cold.status);
    let file = std::env::temp_dir().join(format!("predgait-warm-{}.bin", std::process::id()));
    let written = predgait_ocp::solution_file::Solution {
        x: cold.x.clone(),
        multipliers,
        objective_scaling: 1.0,
        interpolated_from: None,
        mirrored: false,
    };
    predgait_ocp::solution_file::write(&file, &nlp, &written).unwrap();
    let sol = predgait_ocp::solution_file::read(&file, &nlp).unwrap();
    std::fs::remove_file(&file).ok();
    let warm_opts = predgait_ipopt::SolverOptions { extra: predgait_ocp::solve::warm_start_options(false), ..opts.clone() };
    let (warm, _) = predgait_ocp::solve::solve_from(&mut nlp, sol.x, Some(&sol.multipliers), &warm_opts, |_| true).unwrap();
    println!(
        "cold {} iterations, objective {:.6}; warm {} iterations, objective {:.6}",
        cold.iterations, cold.objective, warm.iterations, warm.objective
    );
    assert!(warm.status.is_success(), "{}", warm.status);
    assert!(
        warm.iterations <= 10 && warm.iterations * 5 < cold.iterations,
        "warm start took {} iterations (cold {})",
        warm.iterations,
        cold.iterations
    );
    assert!((warm.objective - cold.objective).abs() < 1e-6 * cold.objective.abs(), "objective {} vs {}", warm.objective, cold.objective);
    // Without the multipliers the same primal point needs more iterations:
    // they carry the information a warm start adds.
    let (primal_only, _) = predgait_ocp::solve::solve_from(&mut nlp, cold.x.clone(), None, &opts, |_| true).unwrap();
    println!("primal point only: {} iterations", primal_only.iterations);
    assert!(primal_only.iterations > warm.iterations, "{} vs {}", primal_only.iterations, warm.iterations);
}
