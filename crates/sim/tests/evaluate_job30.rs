//! predgait's problem at PredSim's own BCN_CP1 optimum (job30, exported per
//! mesh point in ../shared): cost terms, per-muscle MTU and metabolic
//! quantities, joint torques and ground reaction forces against PredSim's.
//!
//! job30 ran with PredSim's specific-tension table of before 2026
//! ("predsim-2024"); with it, predgait's muscle model and metabolics at
//! PredSim's own MTU lengths and speeds equal PredSim's to rounding. What
//! remains is the MTU geometry: PredSim's polynomials are up to 0.6 mm
//! (0.3 %) from OpenSim's path, predgait's surrogate is fitted to that path.
use predgait_sim::evaluate::{evaluate_trajectory, EvaluationReport, QuantityComparison, TrajectorySource};
use std::path::{Path, PathBuf};

fn shared(rel: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared").join(rel);
    if p.exists() {
        Some(p)
    } else {
        println!("SKIP evaluate_job30: {} absent", p.display());
        None
    }
}

fn report() -> Option<EvaluationReport> {
    let (model, dir) = (shared("models/cp/BCN_CP1_PredSim.osim")?, shared("data/cp/BCN_CP1/job30_solution")?);
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/predsim-cp-2d.toml");
    let (mut settings, _) = predgait_sim::config::read_config(&config).unwrap();
    settings.speed = 1.124;
    settings.specific_tensions = predgait_ocp::specific_tension::predsim_2024_specific_tensions();
    let source = TrajectorySource::open(&dir).unwrap();
    Some(evaluate_trajectory(&model, &settings, &source).unwrap())
}

fn quantity<'a>(r: &'a EvaluationReport, name: &str) -> &'a QuantityComparison {
    let c = r.predsim.as_ref().unwrap();
    c.quantities.iter().find(|q| q.quantity == name).unwrap_or_else(|| panic!("no quantity '{name}'"))
}

#[test]
fn cost_terms_at_predsim_job30() {
    let Some(r) = report() else { return };
    let c = r.predsim.as_ref().unwrap();
    for t in c.cost_terms.iter().chain([&c.objective, &c.metabolic_term_mesh_rule]) {
        println!("{:22} predgait {:>14.6} PredSim {:>14.6} ({:+.4} %)", t.term, t.predgait, t.predsim, 100.0 * t.relative_difference);
    }
    let rel = |name: &str| c.cost_terms.iter().find(|t| t.term == name).unwrap().relative_difference.abs();
    // Terms of the states and controls the export holds exactly (activation,
    // actuator excitation, limit torques) or determines exactly (the joint
    // accelerations at the collocation points): equal to rounding.
    for name in ["muscle_activation", "actuator_excitation", "passive_torques", "joint_accelerations"] {
        assert!(rel(name) < 1e-9, "{name}: {}", rel(name));
    }
    // The metabolic term differs by the MTU geometry (measured −0.031 %);
    // the objective by the same (−0.025 %).
    assert!(rel("metabolic_energy") < 1e-3, "metabolic {}", rel("metabolic_energy"));
    assert!(c.objective.relative_difference.abs() < 1e-3, "objective {}", c.objective.relative_difference);
    // The export is PredSim's optimum: predgait's collocation defects of q,
    // q̇ and a vanish at the rebuilt collocation points.
    let v = &r.evaluation.largest_violation_by_kind;
    for kind in ["collocation defect of q", "collocation defect of qdot", "collocation defect of a", "periodicity of q"] {
        assert!(v[kind] < 1e-9, "{kind}: {}", v[kind]);
    }
    // Within predgait's variable bounds (PredSim's tables), up to IPOPT's
    // bound relaxation (1e-8 relative): a feasible point of the same problem.
    for (var, amount) in &r.evaluation.bound_violations {
        assert!(*amount < 2e-8, "{var}: {amount}");
    }
    // PredSim's activation-rate bounds (De Groote 2009, the default) hold
    // at its optimum to rounding.
    for kind in ["activation-rate lower bound of", "activation-rate upper bound of"] {
        assert!(v[kind] < 1e-8, "{kind}: {}", v[kind]);
    }
}

#[test]
fn de_groote_2016s_activation_bounds_cut_predsims_optimum_off() {
    let (Some(model), Some(dir)) = (shared("models/cp/BCN_CP1_PredSim.osim"), shared("data/cp/BCN_CP1/job30_solution")) else { return };
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/predsim-cp-2d.toml");
    let (mut settings, _) = predgait_sim::config::read_config(&config).unwrap();
    settings.speed = 1.124;
    settings.activation_model = predgait_model::activation::ActivationModel::DeGroote2016;
    let r = evaluate_trajectory(&model, &settings, &TrajectorySource::open(&dir).unwrap()).unwrap();
    // Measured 5.72e-2 (scaled): the lower bound −a z/τ_deact is above
    // PredSim's −a/τ_deact where a < 1/3.
    let v = r.evaluation.largest_violation_by_kind["activation-rate lower bound of"];
    assert!(v > 1e-2, "{v}");
}

#[test]
fn muscle_model_and_metabolics_equal_predsims_at_its_geometry() {
    let Some(r) = report() else { return };
    for q in &r.predsim.as_ref().unwrap().quantities {
        println!(
            "{:75} {:.3e} of range ({}), pointwise {:.3e} ({})",
            q.quantity, q.relative_to_range, q.worst_column, q.pointwise, q.pointwise_at
        );
    }
    for name in [
        "normalized fiber length, at PredSim's MTU lengths and speeds",
        "normalized fiber velocity, at PredSim's MTU lengths and speeds",
        "contractile force (active + damping), at PredSim's MTU lengths and speeds",
        "metabolic rate, at PredSim's MTU lengths and speeds",
    ] {
        let q = quantity(&r, name);
        assert!(q.pointwise < 1e-8, "{name}: {} at {}", q.pointwise, q.pointwise_at);
    }
    // From the states alone: tendon force and length, activation heat and
    // limit torques do not depend on the geometry.
    for name in ["tendon force", "tendon length", "activation heat", "limit torque"] {
        let q = quantity(&r, name);
        assert!(q.pointwise < 1e-8, "{name}: {} at {}", q.pointwise, q.pointwise_at);
    }
    // Multibody dynamics and contact: inverse-dynamics torques within
    // 2.9e-4 of the largest, ground reaction forces 1.8e-4 (measured).
    assert!(quantity(&r, "inverse-dynamics torque").relative_to_range < 1e-3);
    assert!(quantity(&r, "ground reaction force").relative_to_range < 1e-3);
    // The geometry: PredSim's polynomials against OpenSim's path (predgait's
    // exact path) differ by up to 0.31 % of the MTU length (measured).
    let l = quantity(&r, "MTU length, exact path (not the surrogate)");
    assert!(l.relative_to_range < 4e-3 && l.relative_to_range > 1e-3, "{}", l.relative_to_range);
}

#[test]
fn predsims_excitations_follow_from_its_activations_and_their_rates() {
    // PredSim's muscles_e.csv is its De Groote 2009 (Raasch) excitation of
    // muscles_a.csv and muscles_da.csv (computeExcitationRaasch), which the
    // default activation model gives back; measured to 1.0e-12.
    use predgait_model::activation::{ActivationDynamics, ActivationModel};
    let Some(dir) = shared("data/cp/BCN_CP1/job30_solution") else { return };
    let sol = predgait_formats::PredSimSolution::read(&dir).unwrap();
    let ad = ActivationDynamics {
        activation_time_constant: 0.015,
        deactivation_time_constant: 0.06,
        model: ActivationModel::DeGroote2009,
        ..Default::default()
    };
    let mut largest = 0.0f64;
    for m in &sol.summary.muscles {
        let (a, da, e) = (sol.column("muscles_a", m).unwrap(), sol.column("muscles_da", m).unwrap(), sol.column("muscles_e", m).unwrap());
        for k in 0..a.len() {
            largest = largest.max((ad.excitation_from_activation(a[k], da[k]) - e[k]).abs());
            assert!((ad.activation_rate_from_excitation(a[k], e[k]) - da[k]).abs() < 1e-9 * (1.0 + da[k].abs()), "{m} point {k}");
        }
    }
    assert!(largest < 1e-10, "largest excitation difference {largest:e}");
}
