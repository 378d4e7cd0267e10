//! A personalized variant's parameters (personalization.json, applied with
//! `simulate --personalization --variant`) reach the problem: muscle
//! parameters by name, PredSim limit-torque onsets by coordinate; unknown
//! names are errors naming them.
use predgait_model::force_elements::PassiveElement;
use predgait_ocp::setup::{build, LimitTorqueOnsets, MuscleOverride, SimulationSettings};
use std::path::PathBuf;

fn model() -> predgait_model::Model {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim");
    predgait_model::load_model(&p).expect("run scripts/fetch-models.sh")
}

fn settings() -> SimulationSettings {
    SimulationSettings { mesh_intervals: 2, speed: 1.2, ..Default::default() }
}

#[test]
fn muscle_parameters_and_limit_onsets_are_applied() {
    let s = SimulationSettings {
        muscle_overrides: vec![MuscleOverride {
            muscle: "soleus_r".into(),
            active_force_scale: Some(0.3),
            max_isometric_force: Some(5000.0),
            optimal_fiber_length: Some(0.04),
            tendon_slack_length: None,
        }],
        limit_torque_onsets: vec![LimitTorqueOnsets { coordinate: "knee_angle_l".into(), lower: -2.0, upper: -0.2 }],
        ..settings()
    };
    let nlp = build(model(), &s).unwrap();
    let d = &nlp.dynamics;
    let k = d.model.muscles.iter().position(|m| m.name == "soleus_r").unwrap();
    let p = &d.muscles.params[k];
    assert_eq!((p.active_force_scale, p.max_isometric_force, p.optimal_fiber_length), (0.3, 5000.0, 0.04));
    // Untouched: the tendon slack length of the model and every other muscle.
    let base = build(model(), &settings()).unwrap();
    assert_eq!(p.tendon_slack_length, base.dynamics.muscles.params[k].tendon_slack_length);
    let other = d.model.muscles.iter().position(|m| m.name == "soleus_l").unwrap();
    assert_eq!(d.muscles.params[other], base.dynamics.muscles.params[other]);
    let c = d.model.coordinates.iter().position(|c| c.name == "knee_angle_l").unwrap();
    let onsets: Vec<(f64, f64)> = d
        .forces
        .passive
        .iter()
        .filter(|p| p.coordinate == c)
        .filter_map(|p| match &p.element {
            PassiveElement::ExponentialLimit(t) => Some((t.lower, t.upper)),
            _ => None,
        })
        .collect();
    assert_eq!(onsets, vec![(-2.0, -0.2)]);
}

#[test]
fn unknown_names_are_errors() {
    let s = SimulationSettings { muscle_overrides: vec![MuscleOverride { muscle: "nope_r".into(), ..Default::default() }], ..settings() };
    let e = build(model(), &s).err().unwrap();
    assert!(e.contains("no muscle 'nope_r'"), "{e}");
    let s = SimulationSettings {
        limit_torque_onsets: vec![LimitTorqueOnsets { coordinate: "elbow".into(), lower: 0.0, upper: 1.0 }],
        ..settings()
    };
    let e = build(model(), &s).err().unwrap();
    assert!(e.contains("no coordinate 'elbow'"), "{e}");
}

#[test]
fn unknown_names_list_close_names() {
    let m = model();
    let e = build(m.clone(), &SimulationSettings { tendon_stiffness_scale: vec![("solues".into(), 0.5)], ..settings() }).err().unwrap();
    assert!(e.starts_with("tendon_stiffness_scale:") && e.contains("'solues'") && e.contains("soleus_r"), "{e}");
    let e = build(m.clone(), &SimulationSettings { user_coordinate_bounds: vec!["knee_angel".into()], ..settings() }).err().unwrap();
    assert!(e.starts_with("coordinate_bounds:") && e.contains("'knee_angel'") && e.contains("knee_angle_r"), "{e}");
    let e = build(m.clone(), &SimulationSettings { coordinate_damping: vec![("ankle_angel".into(), 1.0)], ..settings() }).err().unwrap();
    assert!(e.contains("coordinate_damping") && e.contains("ankle_angle_r"), "{e}");
    let e = build(m.clone(), &SimulationSettings { removed_muscles: vec!["bifmsh".into()], ..settings() }).err().unwrap();
    assert!(e.contains("remove_muscles") && e.contains("bifemsh_r"), "{e}");
    let s = SimulationSettings { muscle_overrides: vec![MuscleOverride { muscle: "soleus".into(), ..Default::default() }], ..settings() };
    let e = build(m.clone(), &s).err().unwrap();
    assert!(e.contains("no muscle 'soleus'") && e.contains("soleus_r"), "{e}");
    // PredSim's default table has rows this model lacks (arms, mtp): fine;
    // a user row for a coordinate the model has, sided or not, is fine.
    let s = SimulationSettings { user_coordinate_bounds: vec!["knee_angle".into(), "pelvis_tilt".into()], ..settings() };
    build(m, &s).unwrap();
}
