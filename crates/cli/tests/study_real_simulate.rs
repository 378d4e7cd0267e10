//! The study's real path: `predgait study run` calling the real `predgait simulate` (this build) as a
//! subprocess, on gait1018 (../shared) with a few IPOPT iterations. Personalization is the test
//! double tests/support/copy_personalize_then_predgait.sh (copies the model; `predgait personalize`
//! is not in this branch). Proves the simulate contract is called as documented and its outputs
//! recorded; the solves stop at max_iter, so the analysis reports that none converged.
//! Skips (SKIP line) without ../shared.

mod support;

use serde_json::Value;
use std::path::PathBuf;
use support::*;

#[test]
fn study_runs_the_real_simulate_command() {
    let name = "study_runs_the_real_simulate_command";
    let model = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models/predsim/gait1018.osim");
    if !model.is_file() {
        println!("SKIP {name}: ../shared/models/predsim/gait1018.osim not found");
        return;
    }
    let dir = scratch("real");
    write_trial(&dir.join("P1_IK.mot"), 1.0);
    std::fs::write(
        dir.join("P1.toml"),
        format!(
            "[participant]\nid = \"P1\"\nmodel = \"{}\"\nspeed = 1.2\ngait = [\"P1_IK.mot\"]\n\n[gait_events.\"P1_IK.mot\"]\nleft = [0.65, 1.75]\nright = [0.1, 1.2]\n",
            model.canonicalize().unwrap().display()
        ),
    )
    .unwrap();
    let shim = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/support/copy_personalize_then_predgait.sh");
    let study = dir.join("study.toml");
    std::fs::write(
        &study,
        format!(
            "[study]\nparticipants = [\"P1.toml\"]\nout = \"out\"\nguesses = [\"quasi-random\", \"measured\"]\nmesh = 10\nmax_iter = 3\n\
             models = [\"GEN\"]\nsolver = [\"bash\", \"{}\", \"{}\"]\n",
            shim.display(),
            predgait().display()
        ),
    )
    .unwrap();
    // Exit 3: the study ran, but its one model has no converged solve.
    incomplete(&run(&["study", "run", study.to_str().unwrap(), "--workers", "2"], &[]));
    assert_eq!(finished(&dir.join("out")).len(), 2);
    for g in 0..2 {
        let sd = dir.join(format!("out/solves/P1__GEN__g{g}"));
        for f in ["summary.json", "kinematics.mot", "grf.mot", "muscles.sto", "settings.toml"] {
            assert!(sd.join(f).is_file(), "simulate did not write {f}");
        }
        let rec: Value = serde_json::from_str(&std::fs::read_to_string(sd.join("solve.json")).unwrap()).unwrap();
        let args: Vec<&str> = rec["args"].as_array().unwrap().iter().map(|a| a.as_str().unwrap()).collect();
        assert_eq!(&args[..2], ["simulate", "--model"]);
        assert!(args.windows(2).any(|w| w == ["--mesh", "10"]) && args.windows(2).any(|w| w == ["--max-iter", "3"]));
        assert!(args.windows(2).any(|w| w == ["--speed", "1.2"]));
        assert_eq!(rec["converged"], false, "3 iterations cannot converge: {rec}");
        // A solver of the user's own gets the contract's arguments only.
        assert!(!args.contains(&"--surrogate-cache"), "{args:?}");
    }
    let a: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("out/analysis/analysis.json")).unwrap()).unwrap();
    assert_eq!(a["participants"][0]["models"][0]["note"], "none of the 2 finished solves converged");
    std::fs::remove_dir_all(&dir).ok();
}
