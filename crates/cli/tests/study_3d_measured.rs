//! The seed's non-sagittal agreement (hip adduction and rotation) from a 3D measured trial:
//! subject01's walk (opensim-models' gait2392 IK, ../shared) with heel strikes from its force
//! plates, eight models predicted by the deterministic stand-in solver in 3D (`STAND_IN_3D`: its
//! kinematics hold hip adduction and rotation). Skips (SKIP line) without ../shared or python3.

mod support;

use serde_json::Value;
use std::path::PathBuf;
use support::*;

fn shared() -> Option<PathBuf> {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared");
    d.join("data/subject01/subject01_walk1_ik.mot").is_file().then_some(d)
}

/// (time, column) of a .mot file, degrees as written.
fn column(file: &std::path::Path, name: &str) -> (Vec<f64>, Vec<f64>) {
    let text = std::fs::read_to_string(file).unwrap();
    let body = text.split("endheader").nth(1).unwrap();
    let mut lines = body.lines().filter(|l| !l.trim().is_empty());
    let head: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
    let c = head.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect()).collect();
    (rows.iter().map(|r| r[0]).collect(), rows.iter().map(|r| r[c]).collect())
}

fn interp(t: &[f64], v: &[f64], x: f64) -> f64 {
    let i = t.partition_point(|&ti| ti <= x).clamp(1, t.len() - 1);
    v[i - 1] + (v[i] - v[i - 1]) * (x - t[i - 1]) / (t[i] - t[i - 1])
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn non_sagittal_agreement_from_a_3d_trial() {
    let name = "non_sagittal_agreement_from_a_3d_trial";
    let Some(sh) = shared() else {
        println!("SKIP {name}: ../shared/data/subject01 not found");
        return;
    };
    let Some(()) = python_or_skip(name) else { return };
    let dir = scratch("measured-3d");
    let ik = sh.join("data/subject01/subject01_walk1_ik.mot");
    let grf = sh.join("data/subject01/subject01_walk1_grf.mot");
    std::fs::write(
        dir.join("S01.toml"),
        format!(
            "[participant]\nid = \"S01\"\nmodel = \"{m}\"\nexam = \"{e}\"\nspeed = 1.3\ngait = [\"{ik}\"]\n\n\
             [gait_events.\"{ik}\"]\ngrf = \"{grf}\"\ngrf_right = \"ground_force_vy\"\ngrf_left = \"1_ground_force_vy\"\n",
            m = sh.join("models/opensim-models/gait2392_thelen2003muscle.osim").display(),
            e = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/personalize/exam.toml").display(),
            ik = ik.display(),
            grf = grf.display()
        ),
    )
    .unwrap();
    let study = dir.join("study.toml");
    std::fs::write(
        &study,
        format!(
            "[study]\nname = \"subject01 (stand-in solver, 3D)\"\nparticipants = [\"S01.toml\"]\nout = \"out\"\n\
             guesses = [\"quasi-random\", \"measured\"]\nmesh = 50\nsolver = [\"python3\", \"{}\"]\n",
            stand_in().display()
        ),
    )
    .unwrap();
    ok(&run(&["study", "run", study.to_str().unwrap()], &[("STAND_IN_3D", "1")]));
    let a: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("out/analysis/analysis.json")).unwrap()).unwrap();
    let p = &a["participants"][0];
    assert_eq!(p["not_measured"], serde_json::json!([]));
    // The measured right hip adduction: the stride between the right foot's force onsets
    // (vertical force crossing 20 N, linearly interpolated), resampled at 101 points.
    let (gt, gv) = column(&grf, "ground_force_vy");
    let onsets: Vec<f64> = gt
        .windows(2)
        .zip(gv.windows(2))
        .filter(|(_, v)| v[0] < 20.0 && v[1] >= 20.0)
        .map(|(t, v)| t[0] + (20.0 - v[0]) * (t[1] - t[0]) / (v[1] - v[0]))
        .collect();
    assert_eq!(onsets.len(), 2, "{onsets:?}");
    let (t, v) = column(&ik, "hip_adduction_r");
    let expected: Vec<f64> = (0..101).map(|i| interp(&t, &v, onsets[0] + (onsets[1] - onsets[0]) * i as f64 / 100.0)).collect();
    let measured = p["measured"].as_array().unwrap();
    let curve = |dof: &str, side: &str| floats(&measured.iter().find(|m| m["dof"] == dof && m["side"] == side).unwrap()["mean"]);
    let got = curve("hip_adduction", "right");
    let worst = got.iter().zip(&expected).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-9, "measured hip adduction off by {worst}°");
    assert!(expected.iter().any(|x| x.abs() > 1.0), "a real curve, not zeros");
    // Every model: RMSD and r for both non-sagittal DOFs on both sides, each recomputed from the
    // curves in the file, and the non-sagittal outcomes as their mean.
    let metrics = p["metrics"].as_array().unwrap();
    let models = p["models"].as_array().unwrap();
    assert_eq!(models.len(), 8);
    for m in models {
        let model = m["model"].as_str().unwrap();
        let predicted = |dof: &str, side: &str| {
            floats(&m["curves"].as_array().unwrap().iter().find(|c| c["dof"] == dof && c["side"] == side).unwrap()["angles"])
        };
        let mut rmsds = Vec::new();
        for dof in ["hip_adduction", "hip_rotation"] {
            for side in ["left", "right"] {
                let x = metrics.iter().find(|x| x["model"] == model && x["dof"] == dof && x["side"] == side).unwrap();
                let (sim, meas) = (predicted(dof, side), curve(dof, side));
                let rmsd = (sim.iter().zip(&meas).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / sim.len() as f64).sqrt();
                assert!((x["rmsd"].as_f64().unwrap() - rmsd).abs() < 1e-9, "{model} {dof} {side}: {x} vs {rmsd}");
                assert!(x["r"].is_number());
                rmsds.push(rmsd);
            }
        }
        let outcome = p["outcomes"]["rmsd_non_sagittal"][model].as_f64().unwrap();
        assert!((outcome - rmsds.iter().sum::<f64>() / 4.0).abs() < 1e-9, "{model}: {outcome}");
        assert!(p["outcomes"]["r_non_sagittal"][model].is_number());
    }
    assert!(p["shapley"]["rmsd_non_sagittal"]["W"].is_number());
    let page = std::fs::read_to_string(dir.join("out/report/S01.html")).unwrap();
    assert!(!page.contains("id=\"not-measured\""));
    std::fs::remove_dir_all(&dir).ok();
}
