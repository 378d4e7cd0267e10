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
    let out = dir.join("out");
    pz.write(&out).unwrap();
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
