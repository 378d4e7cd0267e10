//! `predgait study` end to end with the deterministic stand-in solver (a test double for
//! `predgait personalize` / `predgait simulate`): result store, resumption after a kill, lowest-cost
//! selection, failures retried, report rendered in headless Chromium.

mod support;

use serde_json::Value;
use std::process::Command;
use std::time::{Duration, Instant};
use support::*;

fn analysis(out: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("analysis/analysis.json")).unwrap()).unwrap()
}

/// The solve id of a stand-in log line (`simulate P M GUESS OUT`, OUT = tmp/<id>.<pid>.<n>).
fn logged_ids(log: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(log)
        .unwrap_or_default()
        .lines()
        .map(|l| {
            let out = l.rsplit(' ').next().unwrap();
            let name = std::path::Path::new(out).file_name().unwrap().to_string_lossy().into_owned();
            name.split('.').next().unwrap().to_string()
        })
        .collect()
}

#[test]
fn killed_study_resumes_without_redoing_finished_solves() {
    let Some(()) = python_or_skip("killed_study_resumes_without_redoing_finished_solves") else { return };
    let dir = scratch("resume");
    let study = write_study(&dir, 2, None);
    // two participants: SPM with the test's minimum lowered to them (the default, 5, refuses)
    let text = std::fs::read_to_string(&study).unwrap();
    std::fs::write(&study, format!("{text}\n[analysis]\nspm_min_participants = 2\n")).unwrap();
    let out = dir.join("out");
    // one stand-in log per run: solver processes still running when the first run is killed may
    // log after the kill, and must not be counted as calls of the re-run
    let logs = [dir.join("run1.log"), dir.join("run2.log"), dir.join("run3.log")];
    let env = |k: usize| {
        [
            ("STAND_IN_SECONDS", "0.12".to_string()),
            ("STAND_IN_LOG", logs[k].display().to_string()),
            ("STAND_IN_NOT_CONVERGED", "P2/CG".into()),
        ]
    };
    // first run, killed once a few solves are finished
    let mut c = Command::new(predgait());
    c.args(["study", "run", study.to_str().unwrap(), "--workers", "2"]);
    for (k, v) in env(0) {
        c.env(k, v);
    }
    let mut child = c.stderr(std::process::Stdio::null()).spawn().unwrap();
    let t0 = Instant::now();
    while finished(&out).len() < 5 {
        assert!(t0.elapsed() < Duration::from_secs(30), "no progress");
        assert!(child.try_wait().unwrap().is_none(), "study finished before it could be killed");
        std::thread::sleep(Duration::from_millis(20));
    }
    // SIGKILL to predgait only (by its id): its running stand-ins finish into tmp/ and are never committed
    child.kill().unwrap();
    child.wait().unwrap();
    let before = finished(&out);
    assert!(before.len() >= 5 && before.len() < 32, "{} finished at the kill", before.len());
    let status = ok(&run(&["study", "status", study.to_str().unwrap()], &[]));
    assert!(status.contains(&format!("{} of 32 solves finished", before.len())), "{status}");

    // second run: finishes the rest, redoes nothing finished
    let e = env(1);
    let e: Vec<(&str, &str)> = e.iter().map(|(k, v)| (*k, v.as_str())).collect();
    // P2's CG converges from neither guess: the study ends with exit 3.
    incomplete(&run(&["study", "run", study.to_str().unwrap(), "--workers", "2"], &e));
    let after = finished(&out);
    assert_eq!(after.len(), 32);
    let new_calls = logged_ids(&logs[1]);
    for id in &before {
        assert!(!new_calls.contains(id), "{id} was finished before the kill but solved again");
    }
    assert_eq!(new_calls.len(), 32 - before.len(), "the re-run solves exactly the unfinished ones");
    println!("killed after {} of 32 solves; the re-run solved the other {}", before.len(), new_calls.len());
    // a third run has nothing to do
    let e = env(2);
    let e: Vec<(&str, &str)> = e.iter().map(|(k, v)| (*k, v.as_str())).collect();
    incomplete(&run(&["study", "run", study.to_str().unwrap()], &e));
    assert!(logged_ids(&logs[2]).is_empty());

    // lowest-cost converged solution per model (stand-in: the data-informed guess g1 is cheaper for
    // even-indexed models GEN, C, WC, CG; the quasi-random g0 for W, G, WG, WCG)
    let a = analysis(&out);
    let p1 = &a["participants"][0];
    for (m, g) in [("GEN", 1), ("W", 0), ("C", 1), ("G", 0), ("WC", 1), ("WG", 0), ("CG", 1), ("WCG", 0)] {
        let r = p1["models"].as_array().unwrap().iter().find(|r| r["model"] == m).unwrap();
        assert_eq!(r["best"]["guess"], g, "{m}: {r}");
    }
    let p2cg = a["participants"][1]["models"].as_array().unwrap().iter().find(|r| r["model"] == "CG").unwrap();
    assert!(p2cg["best"].is_null());
    assert_eq!(p2cg["note"], "none of the 2 finished solves converged");
    // Shapley for P1 (all eight models) but not for P2; efficiency holds
    let sh = &p1["shapley"]["rmsd_sagittal"];
    let o = &p1["outcomes"]["rmsd_sagittal"];
    let eff = sh["W"].as_f64().unwrap() + sh["C"].as_f64().unwrap() + sh["G"].as_f64().unwrap();
    assert!((eff - (o["WCG"].as_f64().unwrap() - o["GEN"].as_f64().unwrap())).abs() < 1e-12);
    assert!(a["participants"][1]["shapley"].as_object().unwrap().is_empty());
    // SPM: 2 participants × 2 legs = 4 pairs per DOF, except CG (P2 has none): one participant,
    // below the minimum, refused
    let spm = a["spm"].as_array().unwrap();
    assert_eq!(spm.len(), 3 * 7, "3 sagittal DOFs × 7 models");
    assert_eq!(a["spm_min_participants"], 2);
    for s in spm {
        let (pairs, participants) = if s["model"] == "CG" { (2, 1) } else { (4, 2) };
        assert_eq!((s["n_pairs"].as_u64(), s["n_participants"].as_u64()), (Some(pairs), Some(participants)), "{s}");
        if s["model"] == "CG" {
            assert!(s["spm"].is_null() && s["refused"].as_str().unwrap().contains("1 participant (2 pairs"), "{s}");
        } else {
            assert!(s["spm"]["zstar"].as_f64().is_some() && s["refused"].is_null(), "{s}");
        }
    }
    for f in ["metrics.csv", "summary.csv", "outcomes.csv", "spm.csv", "spm_clusters.csv", "shapley.csv", "curves.csv", "selection.csv"] {
        assert!(out.join("analysis").join(f).is_file(), "{f}");
    }
    assert!(out.join("report/index.html").is_file() && out.join("report/P1.html").is_file());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn failed_solves_are_reported_and_retried() {
    let Some(()) = python_or_skip("failed_solves_are_reported_and_retried") else { return };
    let dir = scratch("failed");
    let study = write_study(&dir, 1, Some(&["GEN", "W"]));
    let s = study.to_str().unwrap();
    let o = run(&["study", "run", s], &[("STAND_IN_FAIL", "W")]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("2 solves failed"), "{}", String::from_utf8_lossy(&o.stderr));
    let st: Value = serde_json::from_str(&ok(&run(&["study", "status", s, "--json"], &[]))).unwrap();
    let states: Vec<&str> = st.as_array().unwrap().iter().map(|x| x["state"].as_str().unwrap()).collect();
    assert_eq!(states, ["finished", "finished", "failed", "failed"]);
    assert!(st[2]["note"].as_str().unwrap().contains("STAND_IN_FAIL"), "{}", st[2]);
    ok(&run(&["study", "run", s], &[]));
    assert_eq!(finished(&dir.join("out")).len(), 4);
    std::fs::remove_dir_all(&dir).ok();
}

/// A one-participant GEN + W study whose guesses include gen-solution.
fn gen_solution_study(dir: &std::path::Path) -> std::path::PathBuf {
    let study = write_study(dir, 1, Some(&["GEN", "W"]));
    let text = std::fs::read_to_string(&study).unwrap();
    let guesses = "guesses = [\"quasi-random\", \"measured\", \"gen-solution\"]";
    std::fs::write(&study, text.replace("guesses = [\"quasi-random\", \"measured\"]", guesses)).unwrap();
    study
}

#[test]
fn gen_solution_guess_continues_the_other_models_from_gens_best() {
    let Some(()) = python_or_skip("gen_solution_guess_continues_the_other_models_from_gens_best") else { return };
    let dir = scratch("gen-solution");
    let study = gen_solution_study(&dir);
    let s = study.to_str().unwrap();
    let log = dir.join("stand-in.log");
    ok(&run(&["study", "run", s, "--workers", "2"], &[("STAND_IN_LOG", log.to_str().unwrap())]));
    // GEN from its two guesses, W from three: the third continues from GEN's
    // lower-cost solve (the stand-in's GEN reaches the lower cost from the
    // measured guess, g1).
    let mut ids = finished(&dir.join("out"));
    ids.sort();
    assert_eq!(ids, ["P1__GEN__g0", "P1__GEN__g1", "P1__W__g0", "P1__W__g1", "P1__W__g2"]);
    let calls = std::fs::read_to_string(&log).unwrap();
    let w2: Vec<&str> = calls.lines().filter(|l| l.starts_with("simulate P1 W ") && l.contains("P1__W__g2")).collect();
    assert_eq!(w2.len(), 1, "{calls}");
    assert!(w2[0].contains("solves/P1__GEN__g1 "), "{}", w2[0]);
    // W's quasi-random solve starts from GEN's quasi-random solve's half-cycle stage.
    let w0: Vec<&str> = calls.lines().filter(|l| l.starts_with("simulate P1 W ") && l.contains("P1__W__g0")).collect();
    assert_eq!(w0.len(), 1, "{calls}");
    assert!(w0[0].contains("solves/P1__GEN__g0/mesh-10 "), "{}", w0[0]);
    let gen0: Vec<&str> = calls.lines().filter(|l| l.starts_with("simulate P1 GEN quasi-random ")).collect();
    assert_eq!(gen0.len(), 1, "{calls}");
    // A second run finds every solve finished (the GEN solution's digest unchanged).
    ok(&run(&["study", "run", s], &[("STAND_IN_LOG", log.to_str().unwrap())]));
    assert_eq!(std::fs::read_to_string(&log).unwrap(), calls);
    // With GEN's solves failing there is nothing to continue from: W's third
    // solve fails, naming why.
    let dir2 = scratch("gen-solution-failed");
    let study2 = gen_solution_study(&dir2);
    let o = run(&["study", "run", study2.to_str().unwrap()], &[("STAND_IN_FAIL", "GEN")]);
    assert!(!o.status.success());
    let st: Value = serde_json::from_str(&ok(&run(&["study", "status", study2.to_str().unwrap(), "--json"], &[]))).unwrap();
    let w2 = st.as_array().unwrap().iter().find(|x| x["note"].as_str().is_some_and(|n| n.contains("no converged GEN solve"))).cloned();
    assert!(w2.is_some(), "{st}");
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_dir_all(&dir2).ok();
}

#[test]
fn variant_solutions_continue_gen_from_each_distinct_models_best() {
    let Some(()) = python_or_skip("variant_solutions_continue_gen_from_each_distinct_models_best") else { return };
    let dir = scratch("variant-solutions");
    let study = write_study(&dir, 1, None);
    let text = std::fs::read_to_string(&study).unwrap();
    let guesses = "guesses = [\"quasi-random\", \"measured\", \"gen-solution\", \"variant-solutions\"]";
    std::fs::write(&study, text.replace("guesses = [\"quasi-random\", \"measured\"]", guesses)).unwrap();
    let s = study.to_str().unwrap();
    let log = dir.join("stand-in.log");
    // No geometry model: G = GEN, WG = W, CG = C, WCG = WC. Guesses 3…9 are GEN from W, C, G, WC,
    // WG, CG and WCG's best; only W's, C's and WC's are solves of their own.
    let env = [("STAND_IN_NO_GEO", "1"), ("STAND_IN_LOG", log.to_str().unwrap())];
    let o = run(&["study", "run", s, "--workers", "2"], &env);
    ok(&o);
    let mut ids = finished(&dir.join("out"));
    ids.sort();
    let gen: Vec<&String> = ids.iter().filter(|i| i.contains("__GEN__")).collect();
    assert_eq!(gen, ["P1__GEN__g0", "P1__GEN__g1", "P1__GEN__g3", "P1__GEN__g4", "P1__GEN__g6"], "{ids:?}");
    assert_eq!(ids.len(), 2 + 3 * 3 + 3, "{ids:?}");
    let calls = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<&str> = calls.lines().collect();
    let at = |id: &str| lines.iter().position(|l| l.contains(&format!("/{id}."))).unwrap_or_else(|| panic!("{id} not solved: {calls}"));
    // GEN from W's best (the stand-in's W: quasi-random, g0) once every W solve has ended; from
    // C's best (measured, g1; its gen-solution solve ties and comes later)
    assert!(lines[at("P1__GEN__g3")].contains("solves/P1__W__g0 "), "{calls}");
    assert!(lines[at("P1__GEN__g4")].contains("solves/P1__C__g1 "), "{calls}");
    assert!(["P1__W__g0", "P1__W__g1", "P1__W__g2"].iter().all(|w| at(w) < at("P1__GEN__g3")), "{calls}");
    // The other models continue from GEN's best of its own guesses (g1), not from GEN's
    // continued solves, which come after them.
    assert!(lines[at("P1__W__g2")].contains("solves/P1__GEN__g1 "), "{calls}");
    // GEN's kept solution: the first of its equal lowest (the stand-in's neighbouring basin).
    let a = analysis(&dir.join("out"));
    let gen = a["participants"][0]["models"].as_array().unwrap().iter().find(|r| r["model"] == "GEN").unwrap().clone();
    assert_eq!((&gen["best"]["solve"], &gen["best"]["guess_label"]), (&Value::from("P1__GEN__g3"), &Value::from("W-solution")), "{gen}");
    assert_eq!(gen["planned"], 5, "{gen}");
    // Its alternative: GEN from C's, of the same cost, hip 1° further (the stand-in): the mean
    // over hip, knee and ankle on both sides of the sagittal RMSD to the kept gait is 1/3°.
    assert_eq!(gen["within_1_percent"], 3, "{gen}");
    let next = &gen["runner_up"];
    assert_eq!((&next["solve"], &next["guess_label"]), (&Value::from("P1__GEN__g4"), &Value::from("C-solution")), "{next}");
    assert!(next["excess_percent"].as_f64().unwrap().abs() < 1e-9, "{next}");
    assert!((next["rmsd_sagittal_to_kept_deg"].as_f64().unwrap() - 1.0 / 3.0).abs() < 1e-9, "{next}");
    let sel = std::fs::read_to_string(dir.join("out/analysis/selection.csv")).unwrap();
    let row = sel.lines().find(|l| l.starts_with("P1,GEN,")).unwrap();
    let tail: Vec<f64> = row.rsplit(',').take(2).map(|x| x.parse().unwrap()).collect();
    assert!(row.contains(",3,P1__GEN__g4,") && tail[1].abs() < 1e-9 && (tail[0] - 1.0 / 3.0).abs() < 1e-9, "{row}");
    // Status: GEN from G's is none (G is GEN's model), GEN from WG's is GEN from W's.
    let json: Value = serde_json::from_str(&ok(&run(&["study", "status", s, "--json"], &[]))).unwrap();
    let find = |id: &str| json.as_array().unwrap().iter().find(|x| x["solve"] == id).unwrap().clone();
    let g5 = find("P1__GEN__g5");
    assert_eq!(g5["state"], "same-model", "{g5}");
    assert!(g5["note"].as_str().unwrap().contains("G: same model as GEN"), "{g5}");
    let g7 = find("P1__GEN__g7");
    assert_eq!((&g7["solved_as"], &g7["state"]), (&Value::from("P1__GEN__g3"), &Value::from("finished")), "{g7}");
    // A second run solves nothing again.
    ok(&run(&["study", "run", s], &env));
    assert_eq!(std::fs::read_to_string(&log).unwrap(), calls);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn variants_that_are_the_same_model_are_solved_once_and_named() {
    let Some(()) = python_or_skip("variants_that_are_the_same_model_are_solved_once_and_named") else { return };
    let dir = scratch("same-models");
    let study = write_study(&dir, 1, None);
    let s = study.to_str().unwrap();
    let log = dir.join("stand-in.log");
    let env = [("STAND_IN_NO_GEO", "1"), ("STAND_IN_LOG", log.to_str().unwrap())];
    let o = run(&["study", "run", s, "--workers", "2"], &env);
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("P1 G: same model as GEN (no geometry model): solved once for both"), "{err}");
    assert!(err.contains("8 solved, 0 already finished, 0 failed, 8 planned solves were the same model as another's"), "{err}");
    // GEN, W, C, WC from two guesses each
    let mut calls = logged_ids(&log);
    calls.sort();
    assert_eq!(calls.len(), 8, "{calls:?}");
    assert!(calls.iter().all(|c| ["GEN", "W", "C", "WC"].contains(&c.split("__").nth(1).unwrap())), "{calls:?}");
    let st = ok(&run(&["study", "status", s], &[]));
    assert!(st.contains("8 of 8 solves finished (8 converged), 0 failed, 0 pending; 8 more are the same model as another's"), "{st}");
    assert!(st.contains("P1 WCG: same model as WC (no geometry model)"), "{st}");
    assert!(st.lines().any(|l| l.contains("P1__CG__g1") && l.contains("(same model as C: P1__C__g1)")), "{st}");
    let json: Value = serde_json::from_str(&ok(&run(&["study", "status", s, "--json"], &[]))).unwrap();
    let g0 = json.as_array().unwrap().iter().find(|x| x["solve"] == "P1__G__g0").unwrap();
    assert_eq!(
        (&g0["same_model_as"], &g0["solved_as"], &g0["state"]),
        (&Value::from("GEN"), &Value::from("P1__GEN__g0"), &Value::from("finished"))
    );
    let a = analysis(&dir.join("out"));
    let models = a["participants"][0]["models"].as_array().unwrap();
    assert_eq!(models.len(), 8);
    assert!(models.iter().all(|m| m["best"]["objective"].is_number()), "every variant has its solution");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn study_file_errors_name_file_and_key() {
    let dir = scratch("errors");
    let study = write_study(&dir, 1, None);
    let text = std::fs::read_to_string(&study).unwrap();
    for (edit, msg) in [
        (
            text.replace("guesses = [\"quasi-random\", \"measured\"]", "guesses = [\"quasi-random\"]"),
            "study.guesses: the seed solves every model from at least 2",
        ),
        (text.replace("mesh = 40", "mesh = 40\nmeshh = 3"), "study.meshh: unknown key"),
        (text.replace("mesh = 40", "mesh = \"forty\""), "study.mesh: expected an integer"),
        (text.replace("[study]", "[study]\nmodels = [\"W\", \"X\"]"), "study.models: unknown model 'X'"),
    ] {
        std::fs::write(&study, edit).unwrap();
        let o = run(&["study", "status", study.to_str().unwrap()], &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains("study.toml") && err.contains(msg), "{err}");
    }
    std::fs::write(&study, &text).unwrap();
    let p = dir.join("P1.toml");
    let pt = std::fs::read_to_string(&p).unwrap();
    for (cmd, edit, msg) in [
        ("collect", pt.replace("right = [0.1, 1.2, 2.3]", "right = [0.1, 1.2, 9.5]"), "right heel strike at 9.5 s is outside the trial"),
        ("collect", pt.replace("right = [0.1, 1.2, 2.3]", "right = [1.2, 0.1]"), "right heel strikes must be strictly increasing"),
        (
            "status",
            pt.replace("[gait_events.\"P1_IK.mot\"]", "[gait_events.\"other.mot\"]"),
            "gait_events.\"other.mot\": not one of participant.gait",
        ),
        ("status", pt.replace("left = [", "lefft = ["), "unknown key"),
        ("status", pt.replace("speed = 1.1", "speed = -1.1"), "participant.speed: must be positive"),
        ("status", pt.replace("id = \"P1\"", "id = \"P 1/x\""), "participant.id"),
        ("status", pt.replace("speed = 1.1\n", ""), "participant.speed: missing"),
    ] {
        std::fs::write(&p, edit).unwrap();
        let o = run(&["study", cmd, study.to_str().unwrap()], &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains("P1.toml") && err.contains(msg), "{msg}: {err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

fn chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|c| Command::new(c).arg("--version").output().is_ok_and(|o| o.status.success()))
}

/// Run a headless browser with a time limit; returns (success, stdout). Output goes through files
/// (a full pipe would block the browser while we wait).
fn headless(browser: &str, args: &[&str], scratch: &std::path::Path) -> (bool, String) {
    let (out, err) = (scratch.join("browser.out"), scratch.join("browser.err"));
    let mut child = Command::new(browser)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--no-first-run"])
        .args(args)
        .stdin(std::process::Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{browser} did not finish in 60 s: {}", std::fs::read_to_string(&err).unwrap_or_default());
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    if !status.success() {
        eprintln!("{browser}: {}", std::fs::read_to_string(&err).unwrap_or_default());
    }
    (status.success(), std::fs::read_to_string(&out).unwrap_or_default())
}

#[test]
fn report_renders_in_headless_chromium() {
    let Some(()) = python_or_skip("report_renders_in_headless_chromium") else { return };
    let Some(browser) = chromium() else {
        println!("SKIP report_renders_in_headless_chromium: chromium not installed (scripts/setup.sh --tests installs it)");
        return;
    };
    let dir = scratch("report");
    let study = write_study(&dir, 2, None);
    let default_text = std::fs::read_to_string(&study).unwrap();
    std::fs::write(&study, format!("{default_text}\n[analysis]\nspm_min_participants = 2\n")).unwrap();
    ok(&run(&["study", "run", study.to_str().unwrap()], &[]));
    spm_wiring_matches_the_stats_command(&dir);
    // a re-run with other settings is refused: finished solves would not match them
    let text = std::fs::read_to_string(&study).unwrap();
    std::fs::write(&study, text.replace("mesh = 40", "mesh = 41")).unwrap();
    let o = run(&["study", "run", study.to_str().unwrap()], &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("finished with other settings") && err.contains("\"mesh\":40"), "{err}");
    std::fs::write(&study, text).unwrap();
    let index = dir.join("out/report/index.html");
    let page = dir.join("out/report/P1.html");
    for (html, svgs, marks) in
        [(&index, 3 * 7 + 2, ["class=\"threshold\"", "class=\"bar\""]), (&page, 6 + 2, ["class=\"band\"", "class=\"bar\""])]
    {
        let url = format!("file://{}", html.display());
        let (success, dom) = headless(browser, &["--dump-dom", &url], &dir);
        assert!(success && dom.contains("</html>"), "{browser} --dump-dom failed");
        // the browser parsed every chart: (SPM 3 DOFs × 7 models | 6 kinematics plots) + Shapley charts of
        // the 2 sagittal outcomes (a 2D model has no non-sagittal DOF)
        assert_eq!(dom.matches("<svg").count(), svgs, "{}", html.display());
        assert!(dom.contains("class=\"curve\"") && marks.iter().all(|m| dom.contains(m)), "{}", html.display());
        let png = dir.join("shot.png");
        let (success, _) = headless(browser, &["--window-size=1400,2000", &format!("--screenshot={}", png.display()), &url], &dir);
        let bytes = std::fs::read(&png).unwrap_or_default();
        assert!(
            success && bytes.starts_with(b"\x89PNG") && bytes.len() > 20_000,
            "screenshot of {}: {} bytes",
            html.display(),
            bytes.len()
        );
        println!("{}: {svgs} SVG charts in the DOM, screenshot {} bytes", html.display(), bytes.len());
        std::fs::remove_file(&png).ok();
    }
    // With the default minimum (5 participants) the same two participants get no SPM verdict:
    // the refusal is stated, no SPM{t} plot or cluster p-value is drawn.
    std::fs::write(&study, &default_text).unwrap();
    ok(&run(&["study", "collect", study.to_str().unwrap()], &[]));
    let a = analysis(&dir.join("out"));
    assert!(a["spm"].as_array().unwrap().iter().all(|s| s["refused"].is_string() && s["spm"].is_null()), "{}", a["spm"]);
    let html = std::fs::read_to_string(&index).unwrap();
    assert!(
        html.contains("id=\"spm-refused\"")
            && !html.contains("p = ")
            && !html.contains("supra-threshold")
            && !html.contains("class=\"threshold\"")
    );
    let (success, dom) = headless(browser, &["--dump-dom", &format!("file://{}", index.display())], &dir);
    assert!(success && dom.matches("<svg").count() == 2, "only the Shapley charts remain");
    std::fs::remove_dir_all(&dir).ok();
}

/// The analysis' SPM of GEN vs W at hip flexion equals `predgait stats spm-paired` (spm1d-tested) on
/// |GEN − measured| and |W − measured| rebuilt from analysis.json, one row per participant and leg.
fn spm_wiring_matches_the_stats_command(dir: &std::path::Path) {
    let a = analysis(&dir.join("out"));
    let floats = |v: &Value| -> Vec<f64> { v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect() };
    let (mut ra, mut rb) = (String::new(), String::new());
    for p in a["participants"].as_array().unwrap() {
        for side in ["left", "right"] {
            let meas = p["measured"].as_array().unwrap().iter().find(|m| m["dof"] == "hip_flexion" && m["side"] == side).unwrap();
            let meas = floats(&meas["mean"]);
            let curve = |model: &str| {
                let m = p["models"].as_array().unwrap().iter().find(|m| m["model"] == model).unwrap();
                floats(&m["curves"].as_array().unwrap().iter().find(|c| c["dof"] == "hip_flexion" && c["side"] == side).unwrap()["angles"])
            };
            let dev = |c: Vec<f64>| c.iter().zip(&meas).map(|(x, y)| format!("{:.17e}", (x - y).abs())).collect::<Vec<_>>().join(",");
            ra += &(dev(curve("GEN")) + "\n");
            rb += &(dev(curve("W")) + "\n");
        }
    }
    std::fs::write(dir.join("a.csv"), ra).unwrap();
    std::fs::write(dir.join("b.csv"), rb).unwrap();
    let o = ok(&run(
        &["stats", "spm-paired", "--a", dir.join("a.csv").to_str().unwrap(), "--b", dir.join("b.csv").to_str().unwrap(), "--json"],
        &[],
    ));
    let cli: Value = serde_json::from_str(&o).unwrap();
    let ours = a["spm"].as_array().unwrap().iter().find(|s| s["model"] == "W" && s["dof"] == "hip_flexion").unwrap();
    assert_eq!(ours["n_pairs"], 4);
    let (t1, t2) = (floats(&ours["spm"]["t"]), floats(&cli["t"]));
    let worst = t1.iter().zip(&t2).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-9, "SPM{{t}} differs from the stats command by {worst}");
    let (z1, z2) = (ours["spm"]["zstar"].as_f64().unwrap(), cli["zstar"].as_f64().unwrap());
    assert!((z1 - z2).abs() < 1e-9 * z2.abs(), "t* {z1} vs {z2}");
    println!("SPM wiring: GEN vs W hip flexion, 4 pairs, t equal to `stats spm-paired` within {worst:.1e}");
}
