//! Runs that must not lose, mix or misreport results: the --out policy of
//! `predgait simulate` (refusal of a non-empty folder, --force, the folder of
//! the guess being continued, a failing re-run leaving the old results),
//! exit codes (0 converged, 3 ran without converging, 2 error), a closed
//! standard output, and a study that notices an input file edited in place.
//! Each case runs a few IPOPT iterations at most.

mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use support::*;

fn simulate(args: &[&str]) -> (i32, String) {
    let out = Command::new(predgait()).arg("simulate").args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into())
}

fn sandbox(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("predgait-runs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Every path under `dir` (relative, sorted).
fn tree(dir: &Path) -> Vec<String> {
    fn walk(base: &Path, d: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            out.push(p.strip_prefix(base).unwrap().display().to_string());
            if p.is_dir() {
                walk(base, &p, out);
            }
        }
    }
    let mut v = Vec::new();
    walk(dir, dir, &mut v);
    v.sort();
    v
}

/// A short run of the default model into `out` (3 iterations: ends without converging).
fn short_run(out: &Path, extra: &[&str]) -> (i32, String) {
    let mut args = vec!["--mesh", "3", "--max-iter", "3", "--quiet", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    simulate(&args)
}

#[test]
fn a_non_empty_out_folder_is_refused_and_left_untouched() {
    let dir = sandbox("foreign");
    let out = dir.join("results");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("thesis.docx"), "my thesis").unwrap();
    let (code, err) = short_run(&out, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(&format!("--out {}", out.display())) && err.contains("not empty") && err.contains("thesis.docx"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(tree(&dir), ["results", "results/thesis.docx"]);
    assert_eq!(std::fs::read_to_string(out.join("thesis.docx")).unwrap(), "my thesis");
    // A file where the folder should be.
    let (code, err) = short_run(&out.join("thesis.docx"), &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("is not a folder"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn force_replaces_and_a_failing_rerun_keeps_the_old_results() {
    let dir = sandbox("force");
    let out = dir.join("run");
    let (code, err) = short_run(&out, &[]);
    assert_eq!(code, 3, "ran without converging: {err}");
    let first = tree(&out);
    for f in ["summary.json", "kinematics.mot", "grf.mot", "muscles.sto", "settings.toml", "solution.bin", "kinematics.svg"] {
        assert!(first.contains(&f.to_string()), "{f} missing: {first:?}");
    }
    assert!(!first.iter().any(|f| f.contains(".predgait-partial")), "{first:?}");
    // Again into the same folder: refused without --force.
    let (code, err) = short_run(&out, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--force"), "{err}");
    // A re-run with --force that fails (an unreadable model) leaves the first results as they were.
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let bad = dir.join("bad.osim");
    std::fs::write(&bad, "<OpenSimDocument Version=\"40000\"><Model name=\"x\"><BodySet>").unwrap();
    let (code, err) = short_run(&out, &["--force", "--model", bad.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bad.osim"), "{err}");
    assert_eq!(tree(&out), first);
    assert_eq!(std::fs::read_to_string(out.join("summary.json")).unwrap(), summary);
    // --force with a good run replaces them (an extra file of the old folder goes too).
    std::fs::write(out.join("stale.txt"), "old").unwrap();
    let (code, err) = short_run(&out, &["--force", "--speed", "1.0"]);
    assert_eq!(code, 3, "{err}");
    assert_eq!(tree(&out), first);
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["speed"], 1.0);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_folder_of_the_guess_being_continued_is_never_the_out_folder() {
    let dir = sandbox("continue");
    let out = dir.join("run");
    let (code, err) = short_run(&out, &[]);
    assert_eq!(code, 3, "{err}");
    let before = std::fs::read(out.join("solution.bin")).unwrap();
    for extra in [&["--guess", out.to_str().unwrap()][..], &["--force", "--guess", out.to_str().unwrap()][..]] {
        let (code, err) = short_run(&out, extra);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("folder of the guess being continued"), "{err}");
    }
    assert_eq!(std::fs::read(out.join("solution.bin")).unwrap(), before);
    // Continued into another folder it runs; a solution file that is not there is named.
    let (code, err) = short_run(&dir.join("next"), &["--guess", out.to_str().unwrap()]);
    assert_eq!(code, 3, "{err}");
    let missing = dir.join("nowhere/solution.bin");
    let (code, err) = short_run(&dir.join("next2"), &["--guess", missing.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(&missing.display().to_string()), "{err}");
    assert!(!dir.join("next2").exists(), "a refused run created its --out");
    std::fs::remove_dir_all(&dir).ok();
}

/// Several guesses: the selected guess's solution.bin is the folder's (it
/// was left stale before), and every path in summary.json is relative to it.
#[test]
fn a_multi_guess_run_keeps_the_selected_solution_and_relative_folders() {
    let dir = sandbox("multi");
    let out = dir.join("run");
    let (code, err) = short_run(&out, &["--guess", "quasi-random,quasi-random", "--jobs", "1"]);
    assert_eq!(code, 3, "{err}");
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let folders: Vec<&str> = s["guesses"].as_array().unwrap().iter().map(|g| g["folder"].as_str().unwrap()).collect();
    assert_eq!(folders, ["guess-1", "guess-2"]);
    // The seed's rule picks the first of equal objectives.
    let guesses = s["guesses"].as_array().unwrap();
    let k = 1 + guesses.iter().position(|g| g["objective"] == s["objective"]).unwrap();
    assert_eq!(std::fs::read(out.join("solution.bin")).unwrap(), std::fs::read(out.join(format!("guess-{k}/solution.bin"))).unwrap());
    assert!(!tree(&out).iter().any(|f| f.contains(".predgait-partial")));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn exit_codes_tell_converged_from_not_converged_from_errors() {
    let dir = sandbox("codes");
    // IPOPT rejects an option value: an error, not a result.
    let cfg = dir.join("sim.toml");
    std::fs::write(&cfg, "[ipopt.options]\nmu_oracle = \"clairvoyant\"\n").unwrap();
    let (code, err) = short_run(&dir.join("bad-option"), &["--config", cfg.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("IPOPT") && err.contains("mu_oracle") && err.contains("clairvoyant"), "{err}");
    assert!(!dir.join("bad-option").exists(), "no results for a refused problem");
    // Not converged within the iterations: 3, with converged = false in summary.json.
    let (code, err) = short_run(&dir.join("short"), &[]);
    assert_eq!(code, 3, "{err}");
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("short/summary.json")).unwrap()).unwrap();
    assert_eq!(s["converged"], false);
    // Usage errors: 2.
    let (code, _) = simulate(&["--mesh", "1", "--out", dir.join("x").to_str().unwrap()]);
    assert_eq!(code, 2);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_closed_standard_output_ends_the_command_without_a_panic() {
    let mut child = Command::new(predgait()).args(["model", "inspect"]).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    // Read nothing and close the pipe: the command's next write fails.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
}

/// An exam or SIM.toml edited in place (same path, new contents) makes the
/// finished results stale: the study refuses them, naming the file.
#[test]
fn a_study_notices_an_input_edited_in_place() {
    let Some(()) = python_or_skip("a_study_notices_an_input_edited_in_place") else { return };
    let dir = sandbox("stale");
    let study = write_study(&dir, 1, Some(&["GEN", "W"]));
    let config = dir.join("sim.toml");
    std::fs::write(&config, "[ipopt]\nmax_iter = 100\n").unwrap();
    let text = std::fs::read_to_string(&study).unwrap().replace("mesh = 40\n", "mesh = 40\nconfig = \"sim.toml\"\n");
    std::fs::write(&study, text).unwrap();
    ok(&run(&["study", "run", study.to_str().unwrap()], &[]));
    // Nothing changed: nothing to do.
    ok(&run(&["study", "run", study.to_str().unwrap()], &[]));
    std::fs::write(&config, "[ipopt]\nmax_iter = 200\n").unwrap();
    let o = run(&["study", "run", study.to_str().unwrap()], &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("inputs since changed") && err.contains("sim.toml"), "{err}");
    // The participant file itself (the personalization's input).
    std::fs::write(&config, "[ipopt]\nmax_iter = 100\n").unwrap();
    let p = dir.join("P1.toml");
    let t = std::fs::read_to_string(&p).unwrap().replace("speed = 1.1", "speed = 1.1 # edited");
    std::fs::write(&p, t).unwrap();
    let o = run(&["study", "run", study.to_str().unwrap()], &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("inputs since changed") && err.contains("P1.toml"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A personalization applied to a model it was not made for (its muscle
/// parameters differ from the model's, or it names muscles the model lacks),
/// and speeds no one walks at, are refused before anything is written.
#[test]
fn a_personalization_for_another_model_and_impossible_speeds_are_refused() {
    let dir = sandbox("foreign-personalization");
    let pj = dir.join("personalization.json");
    // gait9dof18musc's soleus_r does not have F_max 2500 N.
    for (json, expect) in [
        (
            r#"{"models": {"W": {"muscles": {"soleus_r": {"active_force_scale": 0.3, "max_isometric_force": 2500.0}}}}}"#,
            "models.W.muscles.soleus_r.max_isometric_force: 2500 but",
        ),
        (r#"{"models": {"W": {"muscles": {"soleus_long_r": {"active_force_scale": 0.3}}}}}"#, "has no muscle 'soleus_long_r'"),
    ] {
        std::fs::write(&pj, json).unwrap();
        let out = dir.join("out");
        let (code, err) = short_run(&out, &["--personalization", pj.to_str().unwrap(), "--variant", "W"]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("personalization.json") && err.contains(expect), "{err}");
        assert!(!out.exists());
    }
    let cfg = dir.join("sim.toml");
    std::fs::write(&cfg, "[simulation]\nspeed = 1000.0\n").unwrap();
    for extra in [&["--config", cfg.to_str().unwrap()][..], &["--speed", "1000"][..]] {
        let (code, err) = short_run(&dir.join("fast"), extra);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("at most 12 m/s") && err.contains("1000"), "{err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
