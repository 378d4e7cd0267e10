//! The cost's normalizations follow PredSim (OCP_formulation.m with
//! createCasadi_GenHelper.m): joint accelerations are averaged over the
//! coordinates outside the arms and weighted by w₃; the arms' accelerations
//! are slack controls (w = 0.001, averaged over the arm coordinates); the
//! limit torques are averaged over the coordinates that have them.
mod common;
use common::shared;
use predgait_ocp::setup::{arm_coordinates, build, build_with_guess, Guess, SimulationSettings};
use std::path::PathBuf;

fn names(model: &predgait_model::Model, idx: &[usize]) -> Vec<String> {
    idx.iter().map(|&i| model.coordinates[i].name.clone()).collect()
}

#[test]
fn arm_coordinates_from_the_acromial_joints() {
    let registry =
        predgait_model::load_model(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim")).unwrap();
    // A model without the default base joint has no arms ...
    assert!(arm_coordinates(&registry, None).unwrap().is_empty());
    // ... but a base joint asked for by name must exist.
    let e = arm_coordinates(&registry, Some(&["acromial".to_string()])).unwrap_err();
    assert!(e.contains("'acromial'"), "{e}");
    // Its mirror must exist too (hip_r's is hip_l; back has none).
    let hips = arm_coordinates(&registry, Some(&["hip".to_string()])).unwrap();
    let leg: Vec<String> = ["hip_flexion", "knee_angle", "ankle_angle"].iter().flat_map(|c| [format!("{c}_r"), format!("{c}_l")]).collect();
    let mut got = names(&registry, &hips);
    got.sort();
    let mut want = leg.clone();
    want.sort();
    assert_eq!(got, want);
    let e = arm_coordinates(&registry, Some(&["back".to_string()])).unwrap_err();
    assert!(e.contains("'back'") && e.contains("mirror"), "{e}");

    let Some(path) = shared("models/predsim/Falisse_et_al_2022.osim", "cost_terms") else { return };
    let model = predgait_model::load_model(&path).unwrap();
    let arms = arm_coordinates(&model, None).unwrap();
    let mut got = names(&model, &arms);
    got.sort();
    let mut want: Vec<String> =
        ["arm_flex", "arm_add", "arm_rot", "elbow_flex"].iter().flat_map(|c| [format!("{c}_r"), format!("{c}_l")]).collect();
    want.sort();
    assert_eq!(got, want);

    // The cost weights per coordinate: 23 coordinates outside the arms,
    // 8 in them, 17 with PredSim's limit torques.
    let nlp = build(model.clone(), &SimulationSettings { mesh_intervals: 2, ..Default::default() }).unwrap();
    let w = &nlp.settings.weights;
    let mut limit = 0;
    for (i, c) in model.coordinates.iter().enumerate() {
        let expected = if arms.contains(&i) { w.slack / 8.0 } else { w.joint_acceleration / 23.0 };
        assert_eq!(nlp.acceleration_weight(i), expected, "{}", c.name);
        let wp = nlp.passive_torque_weight(i);
        if wp != 0.0 {
            limit += 1;
            assert_eq!(wp, w.passive_torque / 17.0, "{}", c.name);
        }
    }
    assert_eq!(limit, 17);
}

/// PredSim reports a limit-torque term of 4.43 for its BCN_CP1 prediction
/// (job30; predsim_job30_facts.md). The term depends on the kinematics only,
/// so it can be evaluated on job30's first cycle: averaged over the 7
/// limit-torque coordinates it is 4.43; over all 10 coordinates (predgait's
/// former normalization) it would be 3.10.
#[test]
fn limit_torque_term_matches_predsim_at_job30() {
    let (Some(model), Some(motion)) =
        (shared("models/cp/BCN_CP1_PredSim.osim", "cost_terms"), shared("data/cp/BCN_CP1/BCN_CP1_job30.mot", "cost_terms"))
    else {
        return;
    };
    let mut m = predgait_osim::read_storage(&motion).unwrap();
    // Two identical cycles of 100 rows: keep the first and the next cycle's first row.
    m.data.truncate(101);
    let s = SimulationSettings { mesh_intervals: 100, speed: 1.124, ..Default::default() };
    let nlp = build_with_guess(predgait_model::load_model(&model).unwrap(), &s, &Guess::Motion(m, motion.display().to_string())).unwrap();
    let terms = predgait_ocp::results::cost_terms(&nlp, &nlp.guess);
    let limit = terms["passive_torques"];
    // The .mot holds the mesh points only; linear interpolation to the
    // collocation points moves the exponential torques' term by ~0.5 %
    // (4.406 here; the mesh points' own average is 4.425).
    assert!((limit - 4.43).abs() < 0.03, "limit-torque term {limit}, PredSim 4.43");
}
