//! Scaling the generic model to height (uniform length ratio) and mass:
//! geometry scales exactly (predgait's own kinematics and OpenSim 4.6 via
//! scripts/check_personalized_models.py), forces follow eq. 4.
use predgait_model::path::muscle_geometry;
use predgait_model::Model;
use predgait_personalize::osim_edit::OsimText;
use predgait_personalize::scaling::scale_lengths;
use predgait_personalize::*;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn model_of(text: &OsimText) -> Model {
    Model::from_osim(&predgait_osim::parse_osim(&text.render(), &text.file).unwrap()).unwrap()
}

/// Rotational coordinates at a fraction of their range, translations 0.
fn posture(m: &Model, frac: f64) -> Vec<f64> {
    m.coordinates
        .iter()
        .map(|c| {
            if matches!(c.motion_type, predgait_osim::MotionType::Rotational) {
                c.range[0] + frac * (c.range[1] - c.range[0])
            } else {
                0.0
            }
        })
        .collect()
}

#[test]
fn lengths_scale_uniformly() {
    let s = 1.1;
    for rel in ["../shared/models/cp/BCN_CP1_PredSim.osim", "../shared/models/predsim/DHondt_et_al_2024_3seg.osim"] {
        let path = root().join(rel);
        if !path.exists() {
            println!("SKIP lengths_scale_uniformly ({rel}): absent");
            continue;
        }
        let src = OsimText::read(&path).unwrap();
        let mut t = src.clone();
        let n = scale_lengths(&mut t, s).unwrap();
        let (a, b) = (model_of(&src), model_of(&t));
        let (mut d_len, mut d_arm, mut d_marker): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for frac in [0.2, 0.5, 0.8] {
            let (q, z) = (posture(&a, frac), vec![0.0; a.n_coordinates()]);
            let (ga, gb) = (muscle_geometry(&a, &q, &z), muscle_geometry(&b, &q, &z));
            for k in 0..a.muscles.len() {
                d_len = d_len.max((gb.length[k] / (s * ga.length[k]) - 1.0).abs());
                for ((_, ra), (_, rb)) in ga.moment_arms[k].iter().zip(&gb.moment_arms[k]) {
                    d_arm = d_arm.max((rb - s * ra).abs());
                }
            }
            let mut ka = predgait_model::kinematics::KinematicsData::<f64>::new(&a);
            let mut kb = predgait_model::kinematics::KinematicsData::<f64>::new(&b);
            predgait_model::kinematics::forward_kinematics(&a, &q, &[], &[], predgait_model::kinematics::Stage::Position, &mut ka);
            predgait_model::kinematics::forward_kinematics(&b, &q, &[], &[], predgait_model::kinematics::Stage::Position, &mut kb);
            for (ma, mb) in a.markers.iter().zip(&b.markers) {
                let pa = ka.x_ground[ma.body].apply(&predgait_model::math::Vec3::from_f64(ma.location));
                let pb = kb.x_ground[mb.body].apply(&predgait_model::math::Vec3::from_f64(mb.location));
                d_marker = d_marker.max((pb.x() - s * pa.x()).abs()).max((pb.y() - s * pa.y()).abs()).max((pb.z() - s * pa.z()).abs());
            }
        }
        for (ma, mb) in a.muscles.iter().zip(&b.muscles) {
            assert!((mb.optimal_fiber_length / ma.optimal_fiber_length - s).abs() < 1e-15);
            assert!((mb.tendon_slack_length / ma.tendon_slack_length - s).abs() < 1e-15);
        }
        assert_eq!(a.mass(), b.mass());
        println!("{rel}: {n} values scaled; |l/(s·l0) − 1| {d_len:.2e}, moment arms {d_arm:.2e} m, markers {d_marker:.2e} m");
        assert!(d_len < 1e-12 && d_arm < 1e-12 && d_marker < 1e-12);
    }
}

#[test]
fn height_and_mass_scaling_through_the_pipeline_and_opensim() {
    let model = root().join("../shared/models/predsim/DHondt_et_al_2024_3seg.osim");
    if !model.exists() {
        println!("SKIP height_and_mass_scaling_through_the_pipeline_and_opensim: {} absent", model.display());
        return;
    }
    let dir = std::env::temp_dir().join(format!("predgait-scale-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("e.csv"), "strength_Knfl_R,3\n").unwrap();
    let p = dir.join("p.toml");
    std::fs::write(
        &p,
        format!(
            "[participant]\nid = \"S\"\nmodel = \"{}\"\nheight = 1.3\nmodel_height = 1.7\nmass = 30\nspeed = 1\nexam = \"e.csv\"\n",
            model.display()
        ),
    )
    .unwrap();
    let pz = personalize(&read_participant(&p).unwrap(), &Options::default()).unwrap();
    let src = predgait_model::load_model(&model).unwrap();
    let (s, r) = (1.3 / 1.7, 30.0 / src.mass());
    assert!((pz.gen.mass() - 30.0).abs() < 1e-12 * 30.0);
    for (a, b) in src.muscles.iter().zip(&pz.gen.muscles) {
        assert!((b.max_isometric_force / a.max_isometric_force - r.powf(2.0 / 3.0)).abs() < 1e-14);
        assert!((b.optimal_fiber_length / a.optimal_fiber_length - s).abs() < 1e-15);
    }
    for (a, b) in src.bodies.iter().zip(&pz.gen.bodies).skip(1) {
        assert!((b.inertia[0][0] / a.inertia[0][0] - r * s * s).abs() < 1e-14, "{}", a.name);
    }
    // The cost's subject scale factors (eq. 2–3) against the ratios.
    let c = pz.cost_scale_factors;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs();
    assert!(close(c.s1, 1.0 / (r * s * s)) && close(c.s4, (1.0 / (r * s)).powi(2)), "{c:?}");
    assert_eq!((c.subject_mass, c.subject_height, c.generic_mass, c.generic_height), (30.0, 1.3, src.mass(), 1.7));
    println!("DHondt ({:.3} kg, 1.7 m) to 30 kg, 1.3 m: s1 = {:.6}, s4 = {:.6}", src.mass(), c.s1, c.s4);
    let out = dir.join("out");
    pz.write(&out).unwrap();
    let written = predgait_formats::personalization::PersonalizationFile::read(&out.join("personalization.json")).unwrap();
    // serde_json reads decimals back to within an ulp.
    let w = written.cost_scale_factors.expect("personalization.json has cost_scale_factors");
    for (a, b) in [(w.s1, c.s1), (w.s4, c.s4), (w.generic_mass, c.generic_mass), (w.subject_height, c.subject_height)] {
        assert!((a - b).abs() <= 1e-15 * b, "{w:?} against {c:?}");
    }
    let have = std::process::Command::new("python3").args(["-c", "import opensim"]).output().map(|o| o.status.success()).unwrap_or(false);
    if !have {
        println!("SKIP OpenSim part: python3 with the opensim module unavailable");
        return;
    }
    let o = std::process::Command::new("python3")
        .arg(root().join("scripts/check_personalized_models.py"))
        .arg(&out)
        .args(["--mass", "30", "--length-scale", &format!("{s}"), "--source", model.to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    println!("{text}{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success() && text.trim_end().ends_with("OK"));
    assert!(text.contains("max relative difference"));
}

/// The text of a TransformAxis's function value (`joint`/`axis`, function
/// tag, property), read from the .osim text.
fn axis_value(text: &str, joint: &str, axis: &str, function: &str, prop: &str) -> Vec<f64> {
    let doc = roxmltree::Document::parse(text).unwrap();
    let j = doc.descendants().find(|n| n.tag_name().name() == "CustomJoint" && n.attribute("name") == Some(joint)).unwrap();
    let a = j.descendants().find(|n| n.tag_name().name() == "TransformAxis" && n.attribute("name") == Some(axis)).unwrap();
    let f = a.descendants().find(|n| n.tag_name().name() == function).unwrap_or_else(|| panic!("{joint}/{axis}: no {function}"));
    let v = f.descendants().find(|n| n.tag_name().name() == prop).unwrap();
    v.text().unwrap().split_whitespace().map(|w| w.parse().unwrap()).collect()
}

/// DHondt_et_al_2024_3seg (the seed's generic model, 62 kg) scaled to a
/// child of 31 kg and 1.40 m (model height 1.70 m): the free root's own
/// translations (pelvis_tx/ty/tz, LinearFunction 1 0) stay the identity, as
/// OpenSim's Scale Tool leaves them; constant joint offsets (the hips'
/// MultiplierFunction scales, the MTP joints' Constants) scale by s; the
/// scaled model loads and builds a problem.
#[test]
fn scaled_dhondt_keeps_its_root_translations_and_builds_a_problem() {
    let rel = "../shared/models/predsim/DHondt_et_al_2024_3seg.osim";
    let path = root().join(rel);
    if !path.exists() {
        println!("SKIP scaled_dhondt_keeps_its_root_translations_and_builds_a_problem ({rel}): absent");
        return;
    }
    let s = 1.40 / 1.70;
    let src = OsimText::read(&path).unwrap();
    let mut t = src.clone();
    scale_lengths(&mut t, s).unwrap();
    scaling::scale_to_mass(&mut t, &model_of(&src), 31.0).unwrap();
    let (before, after) = (src.text.clone(), t.render());
    for axis in ["translation1", "translation2", "translation3"] {
        assert_eq!(axis_value(&after, "ground_pelvis", axis, "LinearFunction", "coefficients"), vec![1.0, 0.0], "{axis}");
        for (joint, function, prop) in
            [("hip_r", "MultiplierFunction", "scale"), ("mtp_l", "Constant", "value"), ("back", "MultiplierFunction", "scale")]
        {
            let (a, b) = (axis_value(&before, joint, axis, function, prop), axis_value(&after, joint, axis, function, prop));
            assert!(a.iter().zip(&b).all(|(a, b)| (b - s * a).abs() <= 1e-15 * a.abs().max(1.0)), "{joint}/{axis}: {a:?} -> {b:?}");
        }
    }
    let model = model_of(&t);
    assert!((model.mass() - 31.0).abs() < 1e-9, "mass {}", model.mass());
    let tx = model.coordinates.iter().find(|c| c.name == "pelvis_tx").unwrap();
    assert_eq!(tx.motion_type, predgait_osim::MotionType::Translational);
    let settings = predgait_ocp::setup::SimulationSettings { mesh_intervals: 3, speed: 1.0, ..Default::default() };
    let nlp = predgait_ocp::setup::build(model, &settings).unwrap();
    assert!(nlp.guess.iter().all(|v| v.is_finite()));
    println!("scaled DHondt (s = {s:.6}, 31 kg): problem of {} variables on 3 intervals", nlp.guess.len());
}

/// The scaled DHondt against OpenSim 4.6's own scaling of it
/// (`Model::scale`, the Scale Tool's step, uniform factor s on every body):
/// every body origin in ground agrees at postures with the root translated,
/// so the free root's translations, the constant joint offsets and the
/// coordinate-driven translations are scaled alike. Needs python3 with the
/// opensim module (scripts/setup.sh --tests).
#[test]
fn scaled_dhondt_equals_opensims_scaling() {
    let rel = "../shared/models/predsim/DHondt_et_al_2024_3seg.osim";
    let path = root().join(rel);
    if !path.exists() {
        println!("SKIP scaled_dhondt_equals_opensims_scaling ({rel}): absent");
        return;
    }
    let have = std::process::Command::new("python3").args(["-c", "import opensim"]).output().map(|o| o.status.success()).unwrap_or(false);
    if !have {
        println!("SKIP scaled_dhondt_equals_opensims_scaling: python3 with the opensim module unavailable");
        return;
    }
    let s = 1.40 / 1.70;
    let dir = std::env::temp_dir().join(format!("predgait-scale-opensim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let theirs = dir.join("opensim_scaled.osim");
    let script = format!(
        "import opensim as osim\nm = osim.Model(r'{}')\nst = m.initSystem()\nss = osim.ScaleSet()\n\
         for i in range(m.getBodySet().getSize()):\n    sc = osim.Scale()\n    sc.setSegmentName(m.getBodySet().get(i).getName())\n    \
         sc.setScaleFactors(osim.Vec3({s}, {s}, {s}))\n    sc.setApply(True)\n    ss.cloneAndAppend(sc)\n\
         m.scale(st, ss, True, 31.0)\nm.printToXML(r'{}')\n",
        path.display(),
        theirs.display()
    );
    let o = std::process::Command::new("python3").args(["-c", &script]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut t = OsimText::read(&path).unwrap();
    scale_lengths(&mut t, s).unwrap();
    let ours = model_of(&t);
    let opensim = predgait_model::load_model(&theirs).unwrap();
    let mut worst: f64 = 0.0;
    for frac in [0.2, 0.5, 0.8] {
        let mut q = posture(&ours, frac);
        for (k, c) in ours.coordinates.iter().enumerate() {
            if c.motion_type == predgait_osim::MotionType::Translational {
                q[k] = 0.3 * frac + 0.1;
            }
        }
        let mut ka = predgait_model::kinematics::KinematicsData::<f64>::new(&ours);
        let mut kb = predgait_model::kinematics::KinematicsData::<f64>::new(&opensim);
        predgait_model::kinematics::forward_kinematics(&ours, &q, &[], &[], predgait_model::kinematics::Stage::Position, &mut ka);
        predgait_model::kinematics::forward_kinematics(&opensim, &q, &[], &[], predgait_model::kinematics::Stage::Position, &mut kb);
        for (b, (xa, xb)) in ka.x_ground.iter().zip(&kb.x_ground).enumerate().skip(1) {
            let (pa, pb) =
                (xa.apply(&predgait_model::math::Vec3::from_f64([0.0; 3])), xb.apply(&predgait_model::math::Vec3::from_f64([0.0; 3])));
            let d = (pa.x() - pb.x()).abs().max((pa.y() - pb.y()).abs()).max((pa.z() - pb.z()).abs());
            assert!(d < 1e-12, "{}: {d:e} m", ours.bodies[b].name);
            worst = worst.max(d);
        }
    }
    println!("scaled DHondt (s = {s:.6}) against OpenSim's Model::scale: body origins within {worst:.2e} m");
    std::fs::remove_dir_all(&dir).unwrap();
}
