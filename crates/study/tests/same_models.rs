//! Variants that are the same model are solved once (crates/study/src/variants.rs): decided from
//! the personalized files' contents, reported under every name, named in status and report, and
//! not solved again by Slurm array tasks; the local run's order (crates/study/src/schedule.rs).
//!
//! Solves use a stand-in executor (a test double for `predgait personalize` / `simulate`, in
//! process): its personalization writes model files whose contents the test chooses, its
//! simulate writes outputs of the documented shapes from the model file's contents, so equal
//! contents give equal results and every call is logged.

use predgait_study::executor::Executor;
use predgait_study::runner::{run_local, run_task, status, Event, Outcome};
use predgait_study::store::plan;
use predgait_study::study_config::{read_study, Study};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

const MODELS: [&str; 8] = ["GEN", "W", "C", "G", "WC", "WG", "CG", "WCG"];

/// The stand-in: `osim` and `entries` are what its personalization writes per model (entries:
/// the model's `personalization.json` entry); `calls` logs `model guess` per simulate.
struct StandIn {
    osim: BTreeMap<String, String>,
    entries: BTreeMap<String, Value>,
    calls: Mutex<Vec<String>>,
}

impl StandIn {
    /// Contents for a participant without a geometry model: a G variant's files are those of the
    /// same variant without G (as `predgait personalize` writes them).
    fn without_geometry() -> StandIn {
        let base = |m: &str| {
            let b: String = m.chars().filter(|c| *c != 'G' || m == "GEN").collect();
            if b.is_empty() {
                "GEN".to_string()
            } else {
                b
            }
        };
        let osim = MODELS.iter().map(|m| (m.to_string(), format!("<!-- stand-in model {} -->\n", base(m)))).collect();
        let entries = MODELS.iter().map(|m| (m.to_string(), json!({"muscles": {}, "coordinates": {}}))).collect();
        StandIn { osim, entries, calls: Mutex::new(Vec::new()) }
    }

    fn calls(&self) -> Vec<String> {
        self.calls.lock().unwrap().clone()
    }

    fn simulated_models(&self) -> Vec<String> {
        let mut m: Vec<String> = self.calls().iter().map(|c| c.split(' ').next().unwrap().to_string()).collect();
        m.sort();
        m.dedup();
        m
    }
}

fn arg<'a>(args: &'a [String], key: &str) -> &'a str {
    let i = args.iter().position(|a| a == key).unwrap_or_else(|| panic!("no {key} in {args:?}"));
    &args[i + 1]
}

fn write_mot(path: &Path, labels: &[&str], rows: &[Vec<f64>], degrees: bool) {
    let mut s = format!(
        "stand-in\nversion=1\nnRows={}\nnColumns={}\ninDegrees={}\nendheader\n{}\n",
        rows.len(),
        labels.len(),
        if degrees { "yes" } else { "no" },
        labels.join("\t")
    );
    for r in rows {
        s += &r.iter().map(|x| format!("{x:.10}")).collect::<Vec<_>>().join("\t");
        s.push('\n');
    }
    std::fs::write(path, s).unwrap();
}

impl Executor for StandIn {
    fn run(&self, args: &[String], _log: &Path) -> Result<(), String> {
        let out = PathBuf::from(arg(args, "--out"));
        std::fs::create_dir_all(&out).unwrap();
        if args[0] == "personalize" {
            for (m, text) in &self.osim {
                std::fs::write(out.join(format!("{m}.osim")), text).unwrap();
            }
            let p = json!({"models": self.entries, "changes": []});
            std::fs::write(out.join("personalization.json"), p.to_string()).unwrap();
            return Ok(());
        }
        let model_file = PathBuf::from(arg(args, "--model"));
        let model = model_file.file_stem().unwrap().to_string_lossy().into_owned();
        let guess = arg(args, "--guess").to_string();
        // The study's own solver (no `solver` key) shares one surrogate folder, OUT/surrogates.
        let cache = PathBuf::from(arg(args, "--surrogate-cache"));
        assert_eq!(cache.file_name().unwrap(), "surrogates");
        assert_eq!(cache.parent(), out.ancestors().find(|a| a.join("solves").is_dir()), "{args:?}");
        self.calls.lock().unwrap().push(format!("{model} {guess}"));
        // The "prediction" depends on the model file's contents only (k from its bytes).
        let text = std::fs::read_to_string(&model_file).unwrap();
        let k = (text.bytes().map(u64::from).sum::<u64>() % 7) as f64;
        let objective = 1.0 + 0.1 * k + if guess == "quasi-random" { 0.05 } else { 0.0 };
        let n = 40;
        let (mut kin, mut grf) = (Vec::new(), Vec::new());
        for i in 0..=n {
            let ph = i as f64 / n as f64;
            let t = 1.1 * ph;
            let w = |shift: f64| 2.0 * std::f64::consts::PI * (ph - shift);
            let hip = |s: f64| 10.0 + (22.0 + k) * w(s).cos();
            let knee = |s: f64| -(25.0 - 20.0 * (w(s) + 0.6).cos() + 3.0 * k);
            let ankle = |s: f64| 2.0 + 8.0 * w(s).sin() - 0.3 * k;
            kin.push(vec![t, -5.0, 1.1 * t, 0.9, hip(0.52), hip(0.02), knee(0.52), knee(0.02), ankle(0.52), ankle(0.02), 2.0]);
            let fr = if (0.02..0.62).contains(&ph) { 400.0 } else { 0.0 };
            let fl = if !(0.12..0.52).contains(&ph) { 400.0 } else { 0.0 };
            grf.push(vec![t, 0.0, fr, 0.0, 0.0, fl, 0.0]);
        }
        let labels = [
            "time",
            "pelvis_tilt",
            "pelvis_tx",
            "pelvis_ty",
            "hip_flexion_l",
            "hip_flexion_r",
            "knee_angle_l",
            "knee_angle_r",
            "ankle_angle_l",
            "ankle_angle_r",
            "lumbar_extension",
        ];
        write_mot(&out.join("kinematics.mot"), &labels, &kin, true);
        let g = [
            "time",
            "ground_force_r_vx",
            "ground_force_r_vy",
            "ground_force_r_vz",
            "ground_force_l_vx",
            "ground_force_l_vy",
            "ground_force_l_vz",
        ];
        write_mot(&out.join("grf.mot"), &g, &grf, false);
        let summary = json!({"converged": true, "status": "Solve_Succeeded", "iterations": 10, "objective": objective,
            "speed": 1.1, "gait_cycle_duration": 1.1, "stride_length": 1.21, "stance_percent": {"r": 60.0, "l": 60.0},
            "cost_of_transport": 3.0, "solve_seconds": 0.0, "n_variables": 0, "n_constraints": 0, "guess": guess});
        std::fs::write(out.join("summary.json"), summary.to_string()).unwrap();
        std::fs::write(out.join("solution.bin"), format!("stand-in solution of {model} from {guess}\n")).unwrap();
        Ok(())
    }

    fn describe(&self) -> String {
        "stand-in".into()
    }
}

/// A measured IK trial (degrees, 100 Hz, 3 s) with right heel strikes at 0.1, 1.2, 2.3 s and left
/// ones at 0.65, 1.75, 2.85 s.
fn write_trial(path: &Path) {
    let mut s = String::from("Coordinates\nversion=1\nnRows=301\nnColumns=11\ninDegrees=yes\nendheader\n");
    s += "time\tpelvis_tilt\tpelvis_tx\tpelvis_ty\thip_flexion_l\thip_flexion_r\tknee_angle_l\tknee_angle_r\tankle_angle_l\tankle_angle_r\tlumbar_extension\n";
    for i in 0..=300 {
        let t = i as f64 * 0.01;
        let w = |t0: f64| 2.0 * std::f64::consts::PI * (t - t0) / 1.1;
        let var = 1.5 * (0.7 * t + 1.0).sin();
        let (wr, wl) = (w(0.1), w(0.65));
        s += &format!(
            "{t:.4}\t-4\t{:.4}\t0.92\t{:.6}\t{:.6}\t{:.6}\t{:.6}\t{:.6}\t{:.6}\t0\n",
            1.2 * t,
            12.0 + 24.0 * wl.cos() + var,
            11.0 + 23.0 * wr.cos() + var,
            -(28.0 - 22.0 * (wl + 0.5).cos() + var),
            -(26.0 - 21.0 * (wr + 0.5).cos() - var),
            3.0 + 9.0 * wl.sin() + 0.5 * var,
            2.0 + 8.0 * wr.sin() - 0.5 * var,
        );
    }
    std::fs::write(path, s).unwrap();
}

/// A fresh folder with participant P1 (no geometry model) and a study of the eight models from
/// `guesses`.
fn study(name: &str, guesses: &[&str]) -> Study {
    let dir = std::env::temp_dir().join(format!("predgait-same-models-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("generic.osim"), "<OpenSimDocument Version=\"40000\"><Model name=\"generic\"></Model></OpenSimDocument>\n")
        .unwrap();
    write_trial(&dir.join("P1_IK.mot"));
    std::fs::write(
        dir.join("P1.toml"),
        "[participant]\nid = \"P1\"\nmodel = \"generic.osim\"\nspeed = 1.1\ngait = [\"P1_IK.mot\"]\n\n\
         [gait_events.\"P1_IK.mot\"]\nleft = [0.65, 1.75, 2.85]\nright = [0.1, 1.2, 2.3]\n",
    )
    .unwrap();
    let g: Vec<String> = guesses.iter().map(|g| format!("\"{g}\"")).collect();
    let file = dir.join("study.toml");
    std::fs::write(
        &file,
        format!("[study]\nname = \"same\"\nparticipants = [\"P1.toml\"]\nout = \"out\"\nguesses = [{}]\nmesh = 40\n", g.join(", ")),
    )
    .unwrap();
    read_study(&file).unwrap()
}

fn cleanup(s: &Study) {
    std::fs::remove_dir_all(s.file.parent().unwrap()).ok();
}

/// Run locally, collecting the "same model" events.
fn run(s: &Study, exec: &StandIn, workers: usize) -> (predgait_study::runner::RunTotals, Vec<String>) {
    let events = Mutex::new(Vec::new());
    let progress = |e: Event| {
        if let Event::SameModel { participant, alias } = e {
            events.lock().unwrap().push(format!("{participant} {}", alias.describe()));
        }
    };
    let t = run_local(s, exec, workers, &progress).unwrap();
    (t, events.into_inner().unwrap())
}

fn solve_dirs(s: &Study) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(s.out.join("solves")).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

#[test]
fn without_a_geometry_model_each_distinct_model_is_solved_once() {
    let s = study("no-geo", &["quasi-random", "measured"]);
    let exec = StandIn::without_geometry();
    let (t, events) = run(&s, &exec, 2);
    // four distinct models × two guesses
    assert_eq!(exec.calls().len(), 8, "{:?}", exec.calls());
    assert_eq!(exec.simulated_models(), ["C", "GEN", "W", "WC"]);
    assert_eq!((t.solved, t.same_model, t.failed), (8, 8, 0));
    assert_eq!(solve_dirs(&s).len(), 8);
    assert_eq!(
        events,
        [
            "P1 G: same model as GEN (no geometry model)",
            "P1 WG: same model as W (no geometry model)",
            "P1 CG: same model as C (no geometry model)",
            "P1 WCG: same model as WC (no geometry model)"
        ]
    );

    // the analysis has all eight models, each alias with its representative's solve and curves
    let a = predgait_study::analysis::analyse(&s).unwrap();
    let p = &a.participants[0];
    assert_eq!(p.models.len(), 8);
    let by = |m: &str| p.models.iter().find(|r| r.model == m).unwrap();
    for (alias, rep) in [("G", "GEN"), ("WG", "W"), ("CG", "C"), ("WCG", "WC")] {
        let (x, r) = (by(alias), by(rep));
        assert_eq!(x.same.as_ref().unwrap().same_as, rep);
        assert!(r.same.is_none());
        let (bx, br) = (x.best.as_ref().unwrap(), r.best.as_ref().unwrap());
        assert_eq!((&bx.solve, bx.objective), (&br.solve, br.objective), "{alias}");
        assert!(bx.solve.starts_with(&format!("P1__{rep}__")), "{}", bx.solve);
        assert_eq!(x.curves, r.curves);
        assert_eq!((x.planned, x.finished, x.converged), (2, 2, 2));
    }
    // every outcome of all eight models, so Shapley values; G changes nothing, so its share is 0
    assert_eq!(p.outcomes.keys().collect::<Vec<_>>(), [&"r_sagittal", &"rmsd_sagittal"], "the 2D DOFs are sagittal");
    for (o, by_model) in &p.outcomes {
        assert_eq!(by_model.len(), 8, "{o}");
        let sh = &p.shapley[o];
        assert_eq!(sh.g, 0.0, "{o}");
        assert_ne!(sh.w, 0.0, "{o}");
    }
    // SPM of G vs GEN: refused as the same model (one participant here, below the minimum, so
    // every other model is refused for the count)
    for r in a.spm.iter().filter(|r| r.model == "G") {
        match &r.result {
            predgait_study::analysis::SpmOutcome::Failed(e) => {
                assert!(e.contains("G is the same model as GEN for every participant"), "{e}")
            }
            other => panic!("G vs GEN: {other:?}"),
        }
    }
    // the JSON, CSV and HTML name the aliases
    let j = a.to_json();
    let jm = j["participants"][0]["models"].as_array().unwrap();
    assert_eq!(jm.iter().find(|m| m["model"] == "WCG").unwrap()["same_model_as"], "WC");
    assert!(jm.iter().find(|m| m["model"] == "WC").unwrap()["same_model_as"].is_null());
    predgait_study::report::write_outputs(&a, &s.out).unwrap();
    let page = std::fs::read_to_string(s.out.join("report/P1.html")).unwrap();
    assert!(page.contains("G: same model as GEN (no geometry model)"), "{page}");
    assert!(page.contains("WCG: same model as WC (no geometry model)"));
    let index = std::fs::read_to_string(s.out.join("report/index.html")).unwrap();
    assert!(index.contains("same models, solved once: G = GEN, WG = W, CG = C, WCG = WC"), "{index}");
    let sel = std::fs::read_to_string(s.out.join("analysis/selection.csv")).unwrap();
    let col = sel.lines().next().unwrap().split(',').position(|c| c == "same_model_as").unwrap();
    // (the note before it is quoted and has no comma here)
    assert!(sel.lines().any(|l| l.starts_with("P1,CG,") && l.split(',').nth(col) == Some("C")), "{sel}");

    // status: all sixteen planned solves, the aliases with the solve standing for them
    let st = status(&s).unwrap();
    assert_eq!(st.len(), 16);
    for row in &st {
        assert_eq!(row.state, "finished", "{}", row.spec.id());
        let expect_alias = ["G", "WG", "CG", "WCG"].contains(&row.spec.model.as_str());
        assert_eq!(row.same.is_some(), expect_alias, "{}", row.spec.id());
        if let (Some(a), Some(r)) = (&row.same, &row.solve) {
            assert_eq!(r.model, a.same_as);
            assert_eq!(r.guess, row.spec.guess);
        }
    }
    // a second run solves nothing
    let (t2, _) = run(&s, &exec, 2);
    assert_eq!((t2.solved, t2.skipped, t2.same_model), (0, 8, 8));
    assert_eq!(exec.calls().len(), 8);
    cleanup(&s);
}

#[test]
fn a_changed_byte_or_personalization_entry_makes_separate_solves() {
    let s = study("changed", &["quasi-random", "measured"]);
    let mut exec = StandIn::without_geometry();
    // one byte more in WCG's model file, one parameter more in CG's personalization entry
    exec.osim.get_mut("WCG").unwrap().push(' ');
    exec.entries.insert("CG".into(), json!({"muscles": {"soleus_r": {"active_force_scale": 0.9}}, "coordinates": {}}));
    let (t, events) = run(&s, &exec, 1);
    assert_eq!(exec.simulated_models(), ["C", "CG", "GEN", "W", "WC", "WCG"]);
    assert_eq!((t.solved, t.same_model), (12, 4));
    assert_eq!(events, ["P1 G: same model as GEN (no geometry model)", "P1 WG: same model as W (no geometry model)"]);
    // without the personalization passed to simulate, CG's entry is not part of its problem
    let dir = s.out.parent().unwrap().to_path_buf();
    let text = std::fs::read_to_string(&s.file).unwrap().replace("mesh = 40", "mesh = 40\npass_personalization = false\nout = \"out2\"");
    let text = text.replacen("out = \"out\"\n", "", 1);
    std::fs::write(dir.join("study2.toml"), text).unwrap();
    let s2 = read_study(&dir.join("study2.toml")).unwrap();
    let exec2 = StandIn { osim: exec.osim.clone(), entries: exec.entries.clone(), calls: Mutex::new(Vec::new()) };
    let (t2, _) = run(&s2, &exec2, 1);
    assert_eq!(exec2.simulated_models(), ["C", "GEN", "W", "WC", "WCG"]);
    assert_eq!((t2.solved, t2.same_model), (10, 6));
    cleanup(&s);
}

#[test]
fn slurm_tasks_of_aliases_do_not_solve_again() {
    let s = study("slurm", &["quasi-random", "measured", "gen-solution"]);
    let mut exec = StandIn::without_geometry();
    // the exam gives no weakness either: W = GEN, WC = C (and so WG, WCG)
    for (m, same) in [("W", "GEN"), ("WG", "GEN"), ("WC", "C"), ("WCG", "C")] {
        let t = exec.osim[same].clone();
        exec.osim.insert(m.into(), t);
    }
    let n = plan(&s).len();
    // 8 models × 3 guesses, but GEN not from gen-solution
    assert_eq!(n, 23);
    // every array task, in index order (GEN's tasks come first, as the gen-solution ones need them)
    let mut outcomes = Vec::new();
    for i in 0..n {
        let (spec, o) = run_task(&s, &exec, i).unwrap();
        outcomes.push((spec.id(), o));
    }
    // GEN from two guesses, C from three: five solves
    let mut calls = exec.calls();
    calls.sort();
    assert_eq!(calls.len(), 5, "{calls:?}");
    assert_eq!(exec.simulated_models(), ["C", "GEN"]);
    let same = |id: &str| outcomes.iter().find(|(i, _)| i == id).map(|(_, o)| o.clone()).unwrap();
    assert_eq!(same("P1__WCG__g1"), Outcome::SameModel { same_as: "C".into(), solve: Some("P1__C__g1".into()) });
    assert_eq!(same("P1__G__g2"), Outcome::SameModel { same_as: "GEN".into(), solve: None });
    assert!(matches!(same("P1__C__g2"), Outcome::Solved { .. }));
    // re-running the array solves nothing
    for i in 0..n {
        run_task(&s, &exec, i).unwrap();
    }
    assert_eq!(exec.calls().len(), 5);
    let st = status(&s).unwrap();
    assert_eq!(st.len(), n);
    let g2 = st.iter().find(|r| r.spec.id() == "P1__G__g2").unwrap();
    assert_eq!(g2.state, "same-model");
    assert!(g2.note.as_deref().unwrap().contains("G: same model as GEN (no geometry model)"), "{g2:?}");
    let w = st.iter().find(|r| r.spec.id() == "P1__W__g0").unwrap();
    assert_eq!((w.state, w.same.as_ref().map(|a| a.reason.as_str())), ("finished", Some("the exam gives no weakness")));
    let wg = st.iter().find(|r| r.spec.id() == "P1__WG__g1").unwrap();
    assert_eq!(wg.same.as_ref().unwrap().reason, "the exam gives no weakness, no geometry model");
    // analysis: W stands on GEN's two solves
    let a = predgait_study::analysis::analyse(&s).unwrap();
    let wr = a.participants[0].models.iter().find(|r| r.model == "W").unwrap();
    assert_eq!((wr.planned, wr.finished), (2, 2));
    cleanup(&s);
}

#[test]
fn one_worker_runs_gen_first_then_independent_then_those_from_gens() {
    let s = study("order", &["measured", "quasi-random", "gen-solution"]);
    let mut exec = StandIn::without_geometry();
    // every model distinct
    for m in MODELS {
        exec.osim.insert(m.into(), format!("<!-- stand-in model {m} -->\n"));
    }
    let mut st = s.clone();
    st.models = vec!["GEN".into(), "W".into(), "C".into()];
    run(&st, &exec, 1);
    let calls: Vec<String> = exec.calls().iter().map(|c| c.replace(&st.out.display().to_string(), "OUT")).collect();
    let measured = predgait_study::study_config::absolute(st.participants[0].measured_guess()).display().to_string();
    let calls: Vec<String> = calls.iter().map(|c| c.replace(&measured, "IK")).collect();
    assert_eq!(
        calls,
        [
            "GEN quasi-random",
            "GEN IK",
            "W IK",
            "C IK",
            // the stand-in's GEN solve has no half-cycle stage: the models' own quasi-random guess
            "W quasi-random",
            "C quasi-random",
            "W OUT/solves/P1__GEN__g0",
            "C OUT/solves/P1__GEN__g0"
        ]
    );
    cleanup(&s);
}
