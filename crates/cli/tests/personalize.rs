//! `predgait personalize PARTICIPANT.toml --out DIR` contract: the eight
//! models, personalization.json, changes.md; bad input is a clear error.
use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_predgait")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn writes_the_eight_models() {
    if !root().join("../shared/models/cp/BCN_CP1_PredSim.osim").exists() {
        println!("SKIP writes_the_eight_models: ../shared/models/cp/BCN_CP1_PredSim.osim absent");
        return;
    }
    let out = std::env::temp_dir().join(format!("predgait-cli-pers-{}", std::process::id()));
    let part = root().join("fixtures/personalize/participant.toml");
    let (code, stdout, err) = run(&["personalize", part.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    for v in ["GEN", "W", "C", "G", "WC", "WG", "CG", "WCG"] {
        let f = out.join(format!("FIX_{v}.osim"));
        assert!(f.is_file() && stdout.contains(f.to_str().unwrap()), "{v}");
    }
    let j: Value = serde_json::from_str(&std::fs::read_to_string(out.join("personalization.json")).unwrap()).unwrap();
    assert_eq!(j["models"].as_object().unwrap().len(), 8);
    assert!(!j["changes"].as_array().unwrap().is_empty());
    assert!(std::fs::read_to_string(out.join("changes.md")).unwrap().contains("Duncan_Ely_L = 1"));
    assert!(err.contains("no geo_model"), "{err}");
}

#[test]
fn bad_invocations() {
    let (code, _, err) = run(&["personalize"]);
    assert_eq!(code, 2);
    assert!(err.contains("Usage: predgait personalize") && err.contains("PARTICIPANT.toml"), "{err}");
    let (code, _, err) = run(&["personalize", "p.toml"]);
    assert_eq!(code, 2);
    assert!(err.contains("--out"), "{err}");
    let part = root().join("fixtures/personalize/participant.toml");
    if root().join("../shared/models/cp/BCN_CP1_PredSim.osim").exists() {
        let (code, _, err) = run(&["personalize", part.to_str().unwrap(), "--out", "/tmp/x", "--tables", "/nonexistent/t.toml"]);
        assert_eq!(code, 2);
        assert!(err.contains("/nonexistent/t.toml") && err.contains("cannot read"), "{err}");
    }
    let (code, _, err) = run(&["personalize", "/nonexistent/p.toml", "--out", "/tmp/x"]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent/p.toml") && err.contains("cannot read"), "{err}");
}
