//! The result files of `predgait simulate` in OpenSim 4.6 (python3 with the
//! opensim module; skipped without it): OpenSim loads the motion with its
//! activations, the ground reactions and their ExternalLoads, and its inverse
//! dynamics of the predicted motion under the predicted loads gives back
//! predgait's joint torques (`scripts/check_opensim_outputs.py`; the figures
//! and tolerances are in docs/benchmarks.md, "Results in OpenSim").
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn have_opensim(test: &str) -> bool {
    let ok = Command::new("python3").args(["-c", "import opensim"]).output().map(|o| o.status.success()).unwrap_or(false);
    if !ok {
        println!("SKIP {test}: python3 with the opensim module unavailable");
    }
    ok
}

fn simulate(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_predgait")).arg("simulate").args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into())
}

/// The checker's report on `dir` (its stdout ends with one JSON object).
fn check(dir: &Path, model: &Path) -> Value {
    let o = Command::new("python3").arg(root().join("scripts/check_opensim_outputs.py")).arg(dir).arg(model).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "check_opensim_outputs.py failed: {text}{}", String::from_utf8_lossy(&o.stderr));
    let start = text.find("{\n").expect("a JSON report");
    serde_json::from_str(&text[start..]).unwrap()
}

/// Largest entry of a JSON map of numbers, with its key.
fn largest(map: &Value) -> (String, f64) {
    map.as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| (k.clone(), v.as_f64().unwrap()))
        .fold((String::new(), 0.0), |a, b| if b.1 > a.1 { b } else { a })
}

/// The default model (registry gait9dof18musc: heel spheres on calcn, toe
/// spheres on toes, so grf.mot has per-body columns and external_loads.xml
/// four ExternalForces), half a cycle mirrored, written as two cycles, after
/// 3 iterations (not converged: the dynamics' residual is large, and
/// joint_torques.sto says how large). OpenSim's InverseDynamicsSolver at
/// predgait's q, q̇, q̈ under the written loads equals predgait's own inverse
/// dynamics under its contact forces (muscle + passive + actuator +
/// residual) to the files' rounding; the InverseDynamicsTool runs on them.
#[test]
fn opensim_loads_the_outputs_and_its_inverse_dynamics_is_predgaits() {
    if !have_opensim("opensim_loads_the_outputs_and_its_inverse_dynamics_is_predgaits") {
        return;
    }
    let dir = std::env::temp_dir().join(format!("predgait-osim-out-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("sim.toml");
    std::fs::write(&cfg, "[simulation]\ngait_cycle = \"half\"\noutput_cycles = 2\n").unwrap();
    let out = dir.join("out");
    let (code, err) = simulate(&[
        "--config",
        cfg.to_str().unwrap(),
        "--mesh",
        "4",
        "--speed",
        "1.2",
        "--max-iter",
        "3",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 3, "{err}");
    // Two cycles of the full (mirrored) cycle's 8 intervals, the joining sample once.
    let k = predgait_osim::read_storage(&out.join("kinematics.mot")).unwrap();
    assert_eq!(k.data.len(), 2 * 8 + 1);
    assert!(k.column("soleus_r/activation").is_some(), "{:?}", k.labels);
    let g = predgait_osim::read_storage(&out.join("grf.mot")).unwrap();
    for c in ["ground_force_r_vy", "ground_force_l_px", "ground_torque_r_y", "toes_l_force_vy", "calcn_r_torque_y"] {
        assert!(g.column(c).is_some(), "grf.mot lacks {c}: {:?}", g.labels);
    }
    // predgait's own reader takes the first of the cycles as a guess: the
    // continued run (no iteration) lasts one cycle, not two.
    let again = dir.join("again");
    let (code, err) = simulate(&[
        "--config",
        cfg.to_str().unwrap(),
        "--mesh",
        "4",
        "--speed",
        "1.2",
        "--max-iter",
        "0",
        "--quiet",
        "--guess",
        out.join("kinematics.mot").to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert_eq!(code, 3, "{err}");
    let duration = |d: &Path| -> f64 {
        let s: Value = serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
        s["gait_cycle_duration"].as_f64().unwrap()
    };
    let (first, continued) = (duration(&out), duration(&again));
    assert!((first - continued).abs() < 1e-6, "cycle {first} s, continued from its motion file {continued} s");
    let model = root().join("models/registry/gait9dof18musc.osim");
    let report = check(&out, &model);
    println!("{report:#}");
    let exact = &report["exact_kinematics"];
    assert_eq!(exact["rows_compared"], 17);
    let (worst, d) = largest(&exact["max_difference_to_inverse_dynamics"]);
    assert!(d < 1e-4, "OpenSim's inverse dynamics differs from predgait's by {d:e} at {worst}");
    // Not converged: the residual is far from zero, so the comparison above
    // is not one of muscle + passive + actuator alone.
    let (_, r) = largest(&exact["max_difference"]);
    assert!(r > 1.0, "{r}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A converged predicted gait (gait1018, half a cycle on 15 intervals,
/// mirrored, written as three cycles). OpenSim's InverseDynamicsSolver at
/// predgait's q, q̇, q̈ under the written loads gives predgait's muscle +
/// passive + actuator torques; OpenSim's InverseDynamicsTool on the files
/// (coordinates splined and differentiated by OpenSim, no filter), on the
/// second and third cycles away from the heel strikes, within the
/// discretization error measured for this mesh (docs/benchmarks.md).
#[test]
fn predicted_gait_round_trip_through_opensim_inverse_dynamics() {
    let model = root().join("../shared/models/predsim/gait1018.osim");
    if !model.exists() {
        println!("SKIP predicted_gait_round_trip_through_opensim_inverse_dynamics: ../shared/models/predsim/gait1018.osim absent");
        return;
    }
    if !have_opensim("predicted_gait_round_trip_through_opensim_inverse_dynamics") {
        return;
    }
    let dir = std::env::temp_dir().join(format!("predgait-osim-id-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("sim.toml");
    std::fs::write(&cfg, "[simulation]\ngait_cycle = \"half\"\noutput_cycles = 3\n\n[ipopt]\nconstr_viol_tol = 1e-6\n").unwrap();
    let out = dir.join("out");
    let (code, err) = simulate(&[
        "--model",
        model.to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
        "--mesh",
        "15",
        "--speed",
        "1.2",
        "--max-iter",
        "1500",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let report = check(&out, &model);
    println!("{report:#}");
    let exact = &report["exact_kinematics"];
    assert_eq!(exact["rows_compared"], 3 * 30 + 1);
    // The files' rounding (8 decimals: a centre of pressure to 5e-9 m under
    // ≤ 1 kN) and the dynamics' constraint tolerance (1e-6 × m g / 10).
    let (worst, d) = largest(&exact["max_difference"]);
    assert!(d < 1e-3, "OpenSim's inverse dynamics differs from muscle + passive + actuator by {d:e} at {worst}");
    // The InverseDynamicsTool: q̇, q̈ from OpenSim's quintic spline through
    // 30 samples per cycle instead of predgait's collocation values; RMS over
    // cycles 2 and 3, more than 2 samples from a heel strike (the impact's
    // q̈ spike is one or two samples wide). Measured with PredSim's curve
    // constants (the default): hip 9.0, knee 4.7, ankle 1.26 N·m on 15
    // intervals, 9.5/8.4, 4.5/4.3, 0.26 on 30; with OpenSim's constants
    // 3.5, 2.2, 0.45 on 15 and 0.3, 0.2, 0.16 on 30 (docs/benchmarks.md).
    // The spline's q̈ differs from the collocation q̈, not the loads: the
    // solver check above holds to 1e-3. The bounds guard against gross
    // errors in the written loads (a misplaced centre of pressure moves
    // these by tens of N·m).
    let tool = &report["coordinates"];
    assert!(report["rows_away_from_heel_strike"].as_u64().unwrap() >= 30, "{}", report["rows_away_from_heel_strike"]);
    for (joint, bound) in [("hip_flexion", 14.0), ("knee_angle", 7.0), ("ankle_angle", 2.0)] {
        for side in ["r", "l"] {
            let c = &tool[format!("{joint}_{side}")];
            let rms = c["rms_difference_away_from_heel_strike"].as_f64().unwrap();
            println!(
                "InverseDynamicsTool {joint}_{side}: RMS difference {rms:.3} N·m (peak {:.1} N·m)",
                c["max_predgait"].as_f64().unwrap()
            );
            assert!(rms < bound, "{joint}_{side}: RMS difference {rms:.3} N·m");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}
