//! The study on the CP child BCN_CP1 (../shared): its measured IK trials cut into gait cycles, eight
//! models solved from two guesses each by the deterministic stand-in solver (a test double for
//! `predgait personalize` / `simulate`; GEO and the real optimizer are not involved), from a clean
//! folder to the report. Skips (SKIP line) without ../shared.
//!
//! The two trials each hold one stride cut at heel strike by the lab: CP4_T0_10_L_IK.mot runs from
//! a left heel strike (1.59 s) to the next (2.86 s), CP4_T0_10_R_IK.mot from a right heel strike
//! (2.21 s) to the next (3.46 s) — the pelvis travels 1.41 m in 1.27 s (1.11 m/s; the imposed speed
//! is 1.124 m/s), and each starts near its side's peak hip flexion.

mod support;

use serde_json::Value;
use std::path::PathBuf;
use support::*;

fn shared() -> Option<PathBuf> {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/cp/BCN_CP1");
    d.join("CP4_T0_10_L_IK.mot").is_file().then_some(d)
}

#[test]
fn bcn_cp1_study_from_clean_folder_to_report() {
    let name = "bcn_cp1_study_from_clean_folder_to_report";
    let Some(data) = shared() else {
        println!("SKIP {name}: ../shared/data/cp/BCN_CP1 not found");
        return;
    };
    let Some(()) = python_or_skip(name) else { return };
    let dir = scratch("bcn");
    let (l, r) = (data.join("CP4_T0_10_L_IK.mot"), data.join("CP4_T0_10_R_IK.mot"));
    std::fs::write(
        dir.join("BCN_CP1.toml"),
        format!(
            "[participant]\nid = \"BCN_CP1\"\nmodel = \"{m}\"\nexam = \"{e}\"\nspeed = 1.124\ngait = [\"{l}\", \"{r}\"]\n\n\
             [gait_events.\"{l}\"]\nleft = [1.59, 2.86]\n\n[gait_events.\"{r}\"]\nright = [2.21, 3.46]\n",
            m = data.join("../../../models/cp/BCN_CP1_PredSim.osim").display(),
            e = data.join("CE_BCN_CP1.xlsx").display(),
            l = l.display(),
            r = r.display()
        ),
    )
    .unwrap();
    let study = dir.join("study.toml");
    std::fs::write(
        &study,
        format!(
            "[study]\nname = \"BCN_CP1 (stand-in solver)\"\nparticipants = [\"BCN_CP1.toml\"]\nout = \"out\"\n\
             guesses = [\"quasi-random\", \"measured\"]\nmesh = 50\nsolver = [\"python3\", \"{}\"]\n",
            stand_in().display()
        ),
    )
    .unwrap();
    let s = study.to_str().unwrap();
    ok(&run(&["study", "run", s], &[]));
    assert_eq!(finished(&dir.join("out")).len(), 16);
    let a: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("out/analysis/analysis.json")).unwrap()).unwrap();
    let p = &a["participants"][0];
    // measured: one stride per side, the 2D model's three sagittal DOFs; 0 % and 100 % are the first
    // and last frames of the trial (knee flexion = −knee_angle)
    let measured = p["measured"].as_array().unwrap();
    assert_eq!(measured.len(), 6);
    let curve = |dof: &str, side: &str| measured.iter().find(|m| m["dof"] == dof && m["side"] == side).unwrap();
    let knee_l = curve("knee_flexion", "left");
    assert_eq!(knee_l["n_strides"], 1);
    assert!(knee_l["sd"].is_null());
    let mean: Vec<f64> = knee_l["mean"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert_eq!(mean.len(), 101);
    assert!((mean[0] - 17.73385090).abs() < 1e-9 && (mean[100] - 30.44561095).abs() < 1e-9, "{} {}", mean[0], mean[100]);
    let hip_r = curve("hip_flexion", "right");
    assert!((hip_r["mean"][0].as_f64().unwrap() - 21.84792484).abs() < 1e-9);
    // agreement for all 8 models × 3 DOFs × 2 sides, Shapley; SPM per DOF refused (one child:
    // 2 pairs, its legs, below the 5 participants a verdict needs)
    assert_eq!(p["metrics"].as_array().unwrap().len(), 48);
    // A sagittal 2D IK: hip adduction and rotation are not measured, so neither they nor the
    // non-sagittal outcomes appear (never as zero), and the report says so.
    assert_eq!(p["not_measured"], serde_json::json!(["hip_adduction", "hip_rotation"]));
    assert!(p["outcomes"].get("rmsd_non_sagittal").is_none() && p["outcomes"].get("r_non_sagittal").is_none(), "{}", p["outcomes"]);
    let page = std::fs::read_to_string(dir.join("out/report/BCN_CP1.html")).unwrap();
    assert!(page.contains("id=\"not-measured\"") && page.contains("Hip adduction") && page.contains("Hip rotation"));
    assert_eq!(a["spm"].as_array().unwrap().len(), 21);
    assert!(a["spm"].as_array().unwrap().iter().all(|x| x["n_pairs"] == 2 && x["spm"].is_null() && x["refused"].is_string()));
    let index = std::fs::read_to_string(dir.join("out/report/index.html")).unwrap();
    assert!(index.contains("id=\"spm-refused\"") && !index.contains("p = "), "the one-child report states no SPM significance");
    assert!(p["shapley"]["rmsd_sagittal"]["W"].is_number());
    // MID flags: |median(model) − median(GEN)| ≥ 1.6° (RMSD) or ≥ 0.05 (r); the stand-in's offsets
    // grow with the model index, so CG and WCG pass the RMSD MID and W does not
    let summary = a["summary"].as_array().unwrap();
    for x in summary.iter().filter(|x| x["model"] != "GEN") {
        let mid = if x["outcome"].as_str().unwrap().starts_with("rmsd") { 1.6 } else { 0.05 };
        assert_eq!(x["beyond_mid"].as_bool().unwrap(), x["diff_from_gen"].as_f64().unwrap().abs() >= mid, "{x}");
    }
    let flag =
        |m: &str| summary.iter().find(|x| x["model"] == m && x["outcome"] == "rmsd_sagittal").unwrap()["beyond_mid"].as_bool().unwrap();
    assert!(flag("CG") && flag("WCG") && !flag("W"));
    assert!(dir.join("out/report/BCN_CP1.html").is_file());
    println!(
        "BCN_CP1: GEN sagittal RMSD {:.2}°, r {:.3} (stand-in predictions vs measured)",
        p["outcomes"]["rmsd_sagittal"]["GEN"].as_f64().unwrap(),
        p["outcomes"]["r_sagittal"]["GEN"].as_f64().unwrap()
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// BCN_CP1 given only its four trials' .trc and IK files (no typed events, no speed): events
/// from the markers, every stride, the measured speed simulated, mean ± SD in the report, and no
/// SPM verdict for one child.
#[test]
fn bcn_cp1_study_from_markers_only() {
    let name = "bcn_cp1_study_from_markers_only";
    let Some(data) = shared() else {
        println!("SKIP {name}: ../shared/data/cp/BCN_CP1 not found");
        return;
    };
    let g = data.join("gait_trials");
    if !g.join("markers/CP4_T0_10_gapFilled.trc").is_file() {
        println!("SKIP {name}: ../shared/data/cp/BCN_CP1/gait_trials not found");
        return;
    }
    let Some(()) = python_or_skip(name) else { return };
    let dir = scratch("bcn-markers");
    let trials = ["06", "07", "09", "10"];
    let ik = |side: &str, t: &str| g.join(format!("{side}_2D/CP4_T0_{t}_IK.mot")).display().to_string();
    let mut toml = format!(
        "[participant]\nid = \"BCN_CP1\"\nmodel = \"{}\"\nexam = \"{}\"\ngait = [{}]\n",
        data.join("../../../models/cp/BCN_CP1_PredSim.osim").display(),
        data.join("CE_BCN_CP1.xlsx").display(),
        trials.iter().flat_map(|t| [format!("\"{}\"", ik("left", t)), format!("\"{}\"", ik("right", t))]).collect::<Vec<_>>().join(", ")
    );
    for t in trials {
        for side in ["left", "right"] {
            let trc = g.join(format!("markers/CP4_T0_{t}_gapFilled.trc"));
            toml += &format!("\n[gait_events.\"{}\"]\nmarkers = \"{}\"\nsides = [\"{side}\"]\n", ik(side, t), trc.display());
        }
    }
    std::fs::write(dir.join("BCN_CP1.toml"), toml).unwrap();
    let study = dir.join("study.toml");
    std::fs::write(
        &study,
        format!(
            "[study]\nname = \"BCN_CP1 from markers\"\nparticipants = [\"BCN_CP1.toml\"]\nout = \"out\"\n\
             guesses = [\"quasi-random\", \"measured\"]\nmesh = 50\nmodels = [\"GEN\", \"W\"]\nsolver = [\"python3\", \"{}\"]\n",
            stand_in().display()
        ),
    )
    .unwrap();
    let o = run(&["study", "run", study.to_str().unwrap()], &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(
            "BCN_CP1: 6 left + 6 right strides (12 not used, see the report), speed 1.127 m/s measured from the markers over 12 strides"
        ),
        "{err}"
    );
    ok(&o);
    let a: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("out/analysis/analysis.json")).unwrap()).unwrap();
    let p = &a["participants"][0];
    let measured = p["measured_speed"]["speed"].as_f64().unwrap();
    assert_eq!(p["speed"].as_f64(), Some(measured), "the measured speed is simulated");
    assert!((measured - 1.127).abs() < 5e-4 && p["measured_speed"]["strides"] == 12, "{}", p["measured_speed"]);
    // the solves were given that speed
    let solve: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("out/solves/BCN_CP1__GEN__g0/solve.json")).unwrap()).unwrap();
    assert_eq!(solve["settings"]["speed"].as_f64(), Some(measured), "{solve}");
    for t in p["trials"].as_array().unwrap() {
        let side = if t["file"].as_str().unwrap().contains("left_2D") { "left" } else { "right" };
        assert_eq!(t[side]["source"], "markers", "{t}");
    }
    for m in p["measured"].as_array().unwrap() {
        assert_eq!(m["n_strides"], 6, "{}", m["dof"]);
        assert_eq!(m["sd"].as_array().unwrap().len(), 101);
    }
    assert!(p["strides_rejected"].as_array().unwrap().iter().any(|r| r.as_str().unwrap().contains("failed IK")));
    assert!(a["spm"].as_array().unwrap().iter().all(|x| x["refused"].is_string()));
    let page = std::fs::read_to_string(dir.join("out/report/BCN_CP1.html")).unwrap();
    assert!(page.contains("measured from the PSIS markers: 1.127 m/s over 12 strides") && page.contains("measured ± SD (n=6)"));
    let index = std::fs::read_to_string(dir.join("out/report/index.html")).unwrap();
    assert!(index.contains("id=\"spm-refused\"") && !index.contains("p = "));
    println!("BCN_CP1 from markers: speed {measured:.3} m/s over 12 strides, 6 strides per side, SPM refused");
    std::fs::remove_dir_all(&dir).ok();
}
