//! Coordinate bounds: PredSim's table by default (and through it the
//! variable scales and the q̈ scales of the cost), the model-range rule for
//! coordinates without a row or with `CoordinateBoundsSource::Model`.
use predgait_ocp::bounds::{CoordinateBounds, CoordinateBoundsSource};
use predgait_ocp::setup::{build, SimulationSettings};
use std::path::PathBuf;

fn model() -> predgait_model::Model {
    predgait_model::load_model(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim")).unwrap()
}

fn settings() -> SimulationSettings {
    SimulationSettings { mesh_intervals: 2, speed: 1.2, ..Default::default() }
}

#[test]
fn predsim_table_sets_bounds_and_scales() {
    let m = model();
    let knee = m.coordinates.iter().position(|c| c.name == "knee_angle_r").unwrap();
    let tilt = m.coordinates.iter().position(|c| c.name == "pelvis_tilt").unwrap();
    let nlp = build(m.clone(), &settings()).unwrap();
    let l = nlp.layout;
    let b = &nlp.point_bounds;
    // Table rows (unsided "knee_angle" applies to knee_angle_r).
    assert_eq!([b.lo[l.q(knee)], b.hi[l.q(knee)]], [-3.05478772880409, 1.69794152173642]);
    assert_eq!([b.lo[l.qd(tilt)], b.hi[l.qd(tilt)]], [-1.17661021014571, 1.23301647140312]);
    assert_eq!(nlp.acceleration_scale(knee), 441.781759234749);
    assert_eq!(nlp.scale[nlp.state(0, l.qd(tilt))], 1.23301647140312);

    // The model-range rule: 10 × and 155 × the range of motion.
    let model_rule =
        build(m.clone(), &SimulationSettings { coordinate_bounds: CoordinateBoundsSource::Model.rows(), ..settings() }).unwrap();
    let c = &m.coordinates[knee];
    let rom = c.range[1] - c.range[0];
    let b = &model_rule.point_bounds;
    assert_eq!([b.lo[l.q(knee)], b.hi[l.q(knee)]], c.range);
    assert!((b.hi[l.qd(knee)] - 10.0 * rom).abs() < 1e-12);
    assert!((model_rule.acceleration_scale(knee) - 155.0 * rom).abs() < 1e-9);

    // A row may give only some bounds; an empty range is an error naming the coordinate.
    let mut rows = CoordinateBoundsSource::Model.rows();
    rows.push(CoordinateBounds { coordinate: "knee_angle_r".into(), q: Some([-1.0, 0.0]), qdot: None, qddot: None });
    let partial = build(m.clone(), &SimulationSettings { coordinate_bounds: rows, ..settings() }).unwrap();
    assert_eq!([partial.point_bounds.lo[l.q(knee)], partial.point_bounds.hi[l.q(knee)]], [-1.0, 0.0]);
    assert!((partial.point_bounds.hi[l.qd(knee)] - 10.0 * rom).abs() < 1e-12);
    let bad = vec![CoordinateBounds { coordinate: "knee_angle_r".into(), q: None, qdot: Some([1.0, -1.0]), qddot: None }];
    let e = build(m, &SimulationSettings { coordinate_bounds: bad, ..settings() }).err().unwrap();
    assert!(e.contains("knee_angle_r") && e.contains("empty bounds"), "{e}");
}

/// A CoordinateActuator has no control variable in the problem: a model with
/// one is refused with its name and coordinate, not solved with the
/// coordinate unactuated.
#[test]
fn coordinate_actuator_is_refused_by_name() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim");
    let text = std::fs::read_to_string(&path).unwrap();
    let actuator = "<CoordinateActuator name=\"tiltAct\"><coordinate>pelvis_tilt</coordinate>\
                    <optimal_force>150</optimal_force></CoordinateActuator>";
    let force_set = text.find("<ForceSet>").expect("the model has a ForceSet");
    let at = force_set + text[force_set..].find("<objects>").expect("the ForceSet has objects") + "<objects>".len();
    let edited = format!("{}{actuator}{}", &text[..at], &text[at..]);
    let dir = std::env::temp_dir().join(format!("predgait-coordinate-actuator-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("with_coordinate_actuator.osim");
    std::fs::write(&file, edited).unwrap();
    let m = predgait_model::load_model(&file).unwrap();
    let Err(err) = build(m, &settings()) else { panic!("a model with a CoordinateActuator was built") };
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(err.contains("CoordinateActuator 'tiltAct' (coordinate 'pelvis_tilt')"), "{err}");
    assert!(err.contains("ActivationCoordinateActuator"), "{err}");
    // The unedited model builds.
    assert!(build(model(), &settings()).is_ok());
}
