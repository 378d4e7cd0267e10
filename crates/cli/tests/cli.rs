//! The CLI contract: `predgait model inspect|eval` JSON, checked against the
//! OpenSim fixture of the default model; bad input exits non-zero with a
//! message naming the file and element.
use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn default_model() -> PathBuf {
    let p = root().join("models/registry/gait9dof18musc.osim");
    assert!(p.exists(), "{} missing: run scripts/fetch-models.sh", p.display());
    p
}

fn predgait(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_predgait")).args(args).output().expect("run predgait");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

#[test]
fn inspect_json_contract() {
    let m = default_model();
    let (code, out, err) = predgait(&["model", "inspect", m.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["coordinates"].as_array().unwrap().len(), 10);
    let c0 = &v["coordinates"][0];
    assert_eq!(c0["name"], "pelvis_tilt");
    assert_eq!(c0["default"], -0.05);
    assert_eq!(c0["range"].as_array().unwrap().len(), 2);
    let mus = v["muscles"].as_array().unwrap();
    assert_eq!(mus.len(), 18);
    for key in ["name", "class", "max_isometric_force", "optimal_fiber_length", "tendon_slack_length", "pennation_angle_at_optimal"] {
        assert!(mus[0].get(key).is_some(), "muscle lacks {key}");
    }
    assert_eq!(mus[0]["class"], "Thelen2003Muscle");
    assert!(v["bodies"].as_array().unwrap().iter().any(|b| b["name"] == "pelvis"));
    let forces = v["forces"].as_array().unwrap();
    assert!(forces.iter().any(|f| f["class"] == "HuntCrossleyForce"));
    assert!(forces.iter().any(|f| f["class"] == "CoordinateLimitForce"));
}

#[test]
fn eval_json_equals_opensim_fixture() {
    let fx: Value = serde_json::from_str(&std::fs::read_to_string(root().join("fixtures/model/gait9dof18musc.json")).unwrap()).unwrap();
    let s = &fx["states"][7];
    let state = serde_json::json!({"q": s["q"], "qdot": s["qdot"], "qddot": s["qddot"]});
    let dir = std::env::temp_dir().join(format!("predgait-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let sp = dir.join("state.json");
    std::fs::write(&sp, state.to_string()).unwrap();
    let (code, out, err) = predgait(&["model", "eval", default_model().to_str().unwrap(), "--state", sp.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    for (c, t) in s["generalized_forces"].as_object().unwrap() {
        let (ours, want) = (v["generalized_forces"][c].as_f64().unwrap(), t.as_f64().unwrap());
        assert!((ours - want).abs() <= 1e-8 + 1e-6 * want.abs(), "{c}: {ours} vs {want}");
    }
    for (name, m) in s["muscles"].as_object().unwrap() {
        let ours = &v["muscles"][name];
        assert!((ours["length"].as_f64().unwrap() - m["length"].as_f64().unwrap()).abs() < 1e-9, "{name}");
        assert!((ours["lengthening_speed"].as_f64().unwrap() - m["lengthening_speed"].as_f64().unwrap()).abs() < 1e-9, "{name}");
        for (c, r) in m["moment_arms"].as_object().unwrap() {
            assert!((ours["moment_arms"][c].as_f64().unwrap() - r.as_f64().unwrap()).abs() < 1e-9, "{name} {c}");
        }
    }
    for (name, b) in s["bodies"].as_object().unwrap() {
        for k in 0..3 {
            let (o, w) = (v["bodies"][name]["position"][k].as_f64().unwrap(), b["position"][k].as_f64().unwrap());
            assert!((o - w).abs() < 1e-9, "{name}");
            for j in 0..3 {
                let (o, w) = (v["bodies"][name]["rotation"][k][j].as_f64().unwrap(), b["rotation"][k][j].as_f64().unwrap());
                assert!((o - w).abs() < 1e-9, "{name}");
            }
        }
    }
    // Bad state input: unknown coordinate, non-number, unknown key.
    for (bad, words) in [
        (r#"{"q":{"hip_flex":0.1}}"#, vec!["unknown coordinate 'hip_flex'"]),
        (r#"{"q":{"hip_flexion_r":"x"}}"#, vec!["q.hip_flexion_r", "expected a number"]),
        (r#"{"speeds":{}}"#, vec!["unknown key 'speeds'"]),
        (r#"{"q":"#, vec!["invalid JSON"]),
    ] {
        std::fs::write(&sp, bad).unwrap();
        let (code, _, err) = predgait(&["model", "eval", default_model().to_str().unwrap(), "--state", sp.to_str().unwrap(), "--json"]);
        assert_eq!(code, 2, "{bad}");
        assert!(err.contains("state.json"), "{err}");
        for w in words {
            assert!(err.contains(w), "'{err}' lacks '{w}'");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_model_and_arguments() {
    let (code, _, err) = predgait(&["model", "inspect", "/nonexistent.osim"]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent.osim"), "{err}");
    let (code, _, err) = predgait(&["model", "eval", "--frobnicate"]);
    assert_eq!(code, 2);
    assert!(err.contains("--frobnicate"), "{err}");
    let (code, _, err) = predgait(&["simulate-everything"]);
    assert_eq!(code, 2);
    assert!(err.contains("unrecognized subcommand") && err.contains("simulate-everything"), "{err}");
}

#[test]
fn eval_muscle_physics_equals_opensim_fixture() {
    let fx: Value = serde_json::from_str(&std::fs::read_to_string(root().join("fixtures/muscle/gait9dof18musc.json")).unwrap()).unwrap();
    let s = &fx["states"][3];
    let mut state = serde_json::json!({"q": s["q"], "qdot": s["qdot"], "activation": {}, "normalized_tendon_force": {},
        "normalized_tendon_force_derivative": {}, "excitation": {}});
    for (name, m) in s["muscles"].as_object().unwrap() {
        for key in ["activation", "normalized_tendon_force", "normalized_tendon_force_derivative", "excitation"] {
            state[key][name] = m[key].clone();
        }
    }
    let dir = std::env::temp_dir().join(format!("predgait-cli-m-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let sp = dir.join("state.json");
    std::fs::write(&sp, state.to_string()).unwrap();
    let (code, out, err) = predgait(&["model", "eval", default_model().to_str().unwrap(), "--state", sp.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    for (name, m) in s["muscles"].as_object().unwrap() {
        let o = &v["muscles"][name];
        for (ours, theirs) in [
            ("tendon_force", "tendon_force"),
            ("fiber_length", "fiber_length"),
            ("fiber_velocity", "fiber_velocity"),
            ("active_fiber_force", "active_fiber_force"),
            ("passive_fiber_force", "passive_fiber_force"),
            ("equilibrium_residual", "implicit_residual"),
        ] {
            let (a, b) = (o[ours].as_f64().unwrap(), m[theirs].as_f64().unwrap());
            assert!((a - b).abs() <= 1e-9 + 1e-6 * b.abs(), "{name} {ours}: {a} vs {b}");
        }
        let want = s["metabolics"]["smoothing_10"]["muscles"][name]["total"].as_f64().unwrap();
        let got = o["metabolic_rate"].as_f64().unwrap();
        assert!((got - want).abs() <= 1e-9 + 1e-6 * want.abs(), "{name} metabolic rate: {got} vs {want}");
    }
    let want = s["metabolics"]["smoothing_10"]["total_metabolic_rate"].as_f64().unwrap();
    let got = v["total_metabolic_rate"].as_f64().unwrap();
    assert!((got - want).abs() <= 1e-6 * want.abs(), "total metabolic rate {got} vs {want}");
    // Out-of-range and unknown names are errors naming the field.
    for (bad, words) in [
        (r#"{"activation":{"soleus_r":1.5}}"#, vec!["activation.soleus_r", "outside [0, 1]"]),
        (r#"{"excitation":{"soleus":0.5}}"#, vec!["unknown muscle 'soleus'"]),
        (r#"{"normalized_tendon_force":{"soleus_r":-0.1}}"#, vec!["normalized_tendon_force.soleus_r"]),
    ] {
        std::fs::write(&sp, bad).unwrap();
        let (code, _, err) = predgait(&["model", "eval", default_model().to_str().unwrap(), "--state", sp.to_str().unwrap(), "--json"]);
        assert_eq!(code, 2, "{bad}");
        for w in words {
            assert!(err.contains(w), "'{err}' lacks '{w}'");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn eval_contact_and_passive_torques() {
    // CoordinateLimitForces of the default model against OpenSim (fixtures/contact).
    let fx: Value = serde_json::from_str(&std::fs::read_to_string(root().join("fixtures/contact/contact_cases.json")).unwrap()).unwrap();
    let lim = &fx["limit"][0];
    let dir = std::env::temp_dir().join(format!("predgait-cli-c-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let sp = dir.join("state.json");
    for k in 0..5 {
        let mut q = serde_json::Map::new();
        let mut u = serde_json::Map::new();
        let mut want = Vec::new();
        for (f, entry) in lim["forces"].as_array().unwrap().iter().zip(lim["states"][k].as_array().unwrap()) {
            let c = f["coordinate"].as_str().unwrap().to_string();
            q.insert(c.clone(), entry["q"].clone());
            u.insert(c.clone(), entry["u"].clone());
            want.push((c, entry["generalized_force"].as_f64().unwrap()));
        }
        std::fs::write(&sp, serde_json::json!({"q": q, "qdot": u}).to_string()).unwrap();
        let (code, out, err) = predgait(&["model", "eval", default_model().to_str().unwrap(), "--state", sp.to_str().unwrap(), "--json"]);
        assert_eq!(code, 0, "{err}");
        let v: Value = serde_json::from_str(&out).unwrap();
        for (c, w) in want {
            let got = v["passive_torques"][&c].as_f64().unwrap();
            assert!((got - w).abs() <= 1e-9 + 1e-6 * w.abs(), "{c}: {got} vs OpenSim {w}");
        }
        // Four converted Hunt–Crossley spheres report force and point.
        let contacts = v["contact_forces"].as_object().unwrap();
        assert_eq!(contacts.len(), 4);
        for c in contacts.values() {
            assert_eq!(c["force"].as_array().unwrap().len(), 3);
            assert_eq!(c["point"].as_array().unwrap().len(), 3);
        }
    }
    let (code, _, err) = predgait(&["model", "eval", default_model().to_str().unwrap(), "--limit-torques", "opensim"]);
    assert_eq!(code, 2);
    assert!(err.contains("--limit-torques"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Every command's `--help` (generated from the argument definitions) exits 0 and names its options.
#[test]
fn every_command_has_help() {
    for (cmd, words) in [
        (vec![], vec!["model", "simulate", "personalize", "stats", "study", "--version"]),
        (vec!["model"], vec!["inspect", "eval", "surrogates"]),
        (vec!["model", "inspect"], vec!["MODEL.osim", "--json"]),
        (vec!["model", "eval"], vec!["MODEL.osim", "--state", "--limit-torques", "predsim", "none", "--json"]),
        (vec!["model", "surrogates"], vec!["MODEL.osim", "--tolerance", "--samples", "--range", "--json"]),
        (
            vec!["simulate"],
            vec![
                "--model",
                "--config",
                "--speed",
                "--guess",
                "--mesh",
                "--out",
                "--max-iter",
                "--jobs",
                "--personalization",
                "--variant",
                "--quiet",
            ],
        ),
        (vec!["personalize"], vec!["PARTICIPANT.toml", "--out", "--tables"]),
        (vec!["stats"], vec!["spm-paired", "shapley"]),
        (vec!["stats", "spm-paired"], vec!["--a", "--b", "--alpha", "--one-tailed", "--json"]),
        (vec!["stats", "shapley"], vec!["--values", "--json"]),
        (vec!["study"], vec!["run", "status", "submit", "task", "collect"]),
        (vec!["study", "run"], vec!["STUDY.toml", "--workers"]),
        (vec!["study", "status"], vec!["STUDY.toml", "--json"]),
        (
            vec!["study", "submit"],
            vec!["STUDY.toml", "--slurm", "--no-submit", "--partition", "--time", "--cpus-per-task", "--max-parallel"],
        ),
        (vec!["study", "task"], vec!["STUDY.toml", "[ID]", "SLURM_ARRAY_TASK_ID"]),
        (vec!["study", "collect"], vec!["STUDY.toml"]),
    ] {
        let mut args = cmd.clone();
        args.push("--help");
        let (code, out, err) = predgait(&args);
        assert_eq!(code, 0, "{args:?}: {err}");
        for w in words {
            assert!(out.contains(w), "`predgait {}` lacks '{w}':\n{out}", args.join(" "));
        }
    }
    // Without arguments: the overview, exit 0.
    let (code, out, _) = predgait(&[]);
    assert_eq!(code, 0);
    assert!(out.contains("simulate"), "{out}");
    let (code, out, _) = predgait(&["--version"]);
    assert_eq!(code, 0);
    assert_eq!(out.trim(), format!("predgait {}", env!("CARGO_PKG_VERSION")));
}

/// Usage errors exit 2 with a message naming the argument, before any work is done.
#[test]
fn usage_errors_name_the_argument() {
    let dir = std::env::temp_dir().join(format!("predgait-cli-usage-{}", std::process::id()));
    let out = dir.to_str().unwrap();
    for (args, words) in [
        (vec!["simulate", "extra.osim", "--out", out], vec!["unexpected argument", "extra.osim"]),
        (vec!["simulate", "--personalization", "p.json", "--out", out], vec!["--variant"]),
        (vec!["simulate", "--variant", "W", "--out", out], vec!["--personalization"]),
        (vec!["simulate", "--speed", "-1", "--out", out], vec!["--speed", "positive"]),
        (vec!["simulate", "--speed", "fast", "--out", out], vec!["--speed"]),
        (vec!["simulate", "--mesh", "1", "--out", out], vec!["--mesh", "≥ 2"]),
        (vec!["simulate", "--jobs", "0", "--out", out], vec!["--jobs", "≥ 1"]),
        (vec!["simulate", "--max-iter", "-1", "--out", out], vec!["--max-iter", "non-negative"]),
        (vec!["simulate", "--mesh", "4"], vec!["--out"]),
        (vec!["model", "inspect", "a.osim", "b.osim"], vec!["unexpected argument", "b.osim"]),
        (vec!["model", "surrogates", "--range", "knee_angle_r=1:0"], vec!["--range", "LO < HI"]),
        (vec!["model", "surrogates", "--tolerance", "0"], vec!["--tolerance"]),
        (vec!["stats", "spm-paired", "--a", "a.csv", "--b", "b.csv", "--alpha", "1.5"], vec!["--alpha"]),
        (vec!["stats", "spm-paired", "--a", "a.csv"], vec!["--b"]),
        (vec!["study", "run", "s.toml", "--workers", "0"], vec!["--workers"]),
        (vec!["study", "task", "s.toml", "x"], vec!["'x'"]),
        (vec!["study", "status"], vec!["STUDY.toml"]),
        (vec!["study"], vec!["run", "collect"]),
        (vec!["model", "frobnicate"], vec!["frobnicate"]),
    ] {
        let (code, _, err) = predgait(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        for w in words {
            assert!(err.contains(w), "`predgait {}`: '{err}' lacks '{w}'", args.join(" "));
        }
    }
    assert!(!dir.exists(), "a refused command created {}", dir.display());
}
