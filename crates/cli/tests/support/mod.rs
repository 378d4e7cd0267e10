//! Shared helpers of the study integration tests: a synthetic measured trial, study files that use
//! the deterministic stand-in solver (tests/support/stand_in_solver.py, a test double implementing the
//! `personalize` / `simulate` CLI contracts), and running `predgait`.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn predgait() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_predgait"))
}

pub fn stand_in() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/support/stand_in_solver.py")
}

/// `None` when python3 (which runs the stand-in) is unavailable, after printing a SKIP line.
pub fn python_or_skip(test: &str) -> Option<()> {
    match Command::new("python3").arg("--version").output() {
        Ok(o) if o.status.success() => Some(()),
        _ => {
            println!("SKIP {test}: python3 (runs the stand-in solver) not found");
            None
        }
    }
}

/// A fresh scratch folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("predgait-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A measured IK trial (degrees, 100 Hz, 3 s, the 2D gait1018 / BCN coordinate names) with right heel strikes at 0.1, 1.2,
/// 2.3 s and left ones at 0.65, 1.75, 2.85 s: two strides per side, a little stride-to-stride variation.
pub fn write_trial(path: &Path, seed: f64) {
    let mut s = String::from("Coordinates\nversion=1\nnRows=301\nnColumns=11\ninDegrees=yes\nendheader\n");
    s += "time\tpelvis_tilt\tpelvis_tx\tpelvis_ty\thip_flexion_l\thip_flexion_r\tknee_angle_l\tknee_angle_r\tankle_angle_l\tankle_angle_r\tlumbar_extension\n";
    for i in 0..=300 {
        let t = i as f64 * 0.01;
        let w = |t0: f64| 2.0 * std::f64::consts::PI * (t - t0) / 1.1;
        let var = 1.5 * (0.7 * t + seed).sin();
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

/// Participants P1…Pn (each with its own synthetic trial) and a study using the stand-in solver.
pub fn write_study(dir: &Path, n: usize, models: Option<&[&str]>) -> PathBuf {
    let mut list = Vec::new();
    // The participants' model: the stand-in solver never reads it; the study takes its contents
    // into each result's inputs and its coordinate ranges (none here) to check the IK.
    std::fs::write(dir.join("generic.osim"), "<OpenSimDocument Version=\"40000\"><Model name=\"generic\"></Model></OpenSimDocument>\n")
        .unwrap();
    for k in 1..=n {
        let id = format!("P{k}");
        write_trial(&dir.join(format!("{id}_IK.mot")), k as f64);
        std::fs::write(
            dir.join(format!("{id}.toml")),
            format!(
                "[participant]\nid = \"{id}\"\nmodel = \"generic.osim\"\nspeed = 1.1\ngait = [\"{id}_IK.mot\"]\n\n[gait_events.\"{id}_IK.mot\"]\nleft = [0.65, 1.75, 2.85]\nright = [0.1, 1.2, 2.3]\n"
            ),
        )
        .unwrap();
        list.push(format!("\"{id}.toml\""));
    }
    let models =
        models.map(|m| format!("models = [{}]\n", m.iter().map(|x| format!("\"{x}\"")).collect::<Vec<_>>().join(", "))).unwrap_or_default();
    let study = dir.join("study.toml");
    std::fs::write(
        &study,
        format!(
            "[study]\nname = \"synthetic\"\nparticipants = [{}]\nout = \"out\"\nguesses = [\"quasi-random\", \"measured\"]\nmesh = 40\n{models}solver = [\"python3\", \"{}\"]\n",
            list.join(", "),
            stand_in().display()
        ),
    )
    .unwrap();
    study
}

/// Run predgait with extra environment variables.
pub fn run(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(predgait());
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run predgait")
}

pub fn ok(o: &Output) -> String {
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "predgait failed ({}):\nstdout:\n{out}\nstderr:\n{}", o.status, String::from_utf8_lossy(&o.stderr));
    out
}

/// A study command that ran to its end but left a model without a converged solve: exit 3.
pub fn incomplete(o: &Output) -> String {
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(o.status.code(), Some(3), "predgait ({}):\nstdout:\n{out}\nstderr:\n{}", o.status, String::from_utf8_lossy(&o.stderr));
    out
}

/// Solve folders of a store that hold a finished record.
pub fn finished(out: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(out.join("solves"))
        .map(|rd| rd.filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).collect())
        .unwrap_or_default();
    v.sort();
    for d in &v {
        assert!(out.join("solves").join(d).join("solve.json").is_file(), "partial solve folder {d} in solves/ (not atomic)");
    }
    v
}
