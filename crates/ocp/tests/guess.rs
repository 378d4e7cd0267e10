//! PredSim's quasi-random guess (getGuess_QR_opti.m): the pelvis moves
//! forward at the target speed, activations and tendon forces are 0.1,
//! their rates 0.01 /s, actuator activations and excitations 0.1.
mod common;
use predgait_ocp::setup::{build, SimulationSettings};
use std::path::PathBuf;

fn check(model: &std::path::Path, expect_actuators: bool) {
    let s = SimulationSettings { mesh_intervals: 3, speed: 1.2, ..Default::default() };
    let nlp = build(predgait_model::load_model(model).unwrap(), &s).unwrap();
    let (l, x) = (nlp.layout, &nlp.guess);
    let ns = l.n_states();
    let tf = x[nlp.final_time()];
    assert_eq!(tf, predgait_ocp::setup::quasi_random_final_time(1.2, false));
    let fx = nlp.settings.forward_coordinate;
    for p in 0..nlp.n_state_points() {
        let t = nlp.state(p, l.q(fx));
        assert!((x[t] - 1.2 * tf * (p / 3) as f64 / 3.0 - 1.2 * tf * nlp.radau.tau[p % 3] / 3.0).abs() < 1e-12);
        for m in 0..l.nm {
            assert_eq!((x[nlp.state(p, l.a(m))], x[nlp.state(p, l.ft(m))]), (0.1, 0.1));
        }
        for k in 0..l.na {
            assert_eq!(x[nlp.state(p, l.aa(k))], 0.1);
        }
    }
    for c in 0..nlp.n_collocation() {
        for m in 0..l.nm {
            assert_eq!((x[nlp.control(c, l.da(m) - ns)], x[nlp.control(c, l.dft(m) - ns)]), (0.01, 0.01));
        }
        for k in 0..l.na {
            assert_eq!(x[nlp.control(c, l.ea(k) - ns)], 0.1);
        }
    }
    assert_eq!(l.na > 0, expect_actuators);
}

#[test]
fn quasi_random_guess_is_predsims() {
    check(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim"), false);
    let Some(falisse) = common::shared("models/predsim/Falisse_et_al_2022.osim", "quasi-random guess with arm actuators") else {
        return;
    };
    check(&falisse, true);
}

/// `guess_pelvis_height` (PredSim's `S.subject.IG_pelvis_y`): the guess's
/// pelvis height and the reference of the pelvis-height bounds; without it
/// the model's standing height, where the lowest contact sphere sinks 3 mm.
#[test]
fn guess_pelvis_height_sets_the_guess_and_its_bounds() {
    let model = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim");
    let ty_of =
        |nlp: &predgait_ocp::transcription::GaitNlp| nlp.dynamics.model.coordinates.iter().position(|c| c.name == "pelvis_ty").unwrap();
    let standing =
        build(predgait_model::load_model(&model).unwrap(), &SimulationSettings { mesh_intervals: 3, ..Default::default() }).unwrap();
    let s = SimulationSettings { mesh_intervals: 3, guess_pelvis_height: Some(0.87), ..Default::default() };
    let nlp = build(predgait_model::load_model(&model).unwrap(), &s).unwrap();
    let (l, ty) = (nlp.layout, ty_of(&nlp));
    let (lo, hi) = nlp.variable_bounds();
    for p in 0..nlp.n_state_points() {
        let v = nlp.state(p, l.q(ty));
        assert_eq!(nlp.guess[v], 0.87);
        assert!((lo[v] - 0.5 * 0.87).abs() < 1e-12 && (hi[v] - 1.2 * 0.87).abs() < 1e-12, "bounds [{}, {}]", lo[v], hi[v]);
        assert!((standing.guess[standing.state(p, l.q(ty))] - 0.87).abs() > 0.01, "the default is not the standing height");
    }
}
