//! `predgait simulate` runs the whole pipeline (setup, IPOPT, outputs) and
//! writes the contract's files. These runs stop after a few iterations:
//! they test the pipeline and the output contract, not convergence (long
//! solves stay out of the default test run).
use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;

/// `predgait simulate`'s exit code for a run that ended without converging
/// (these runs stop after a few iterations).
const NOT_CONVERGED: i32 = 3;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn simulate(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_predgait")).arg("simulate").args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into())
}

/// Write `text` as the SIM.toml `cfg` and run one iteration on 4 intervals into `out`.
fn simulate_config(cfg: &std::path::Path, text: &str, out: &std::path::Path) -> (i32, String) {
    std::fs::write(cfg, text).unwrap();
    simulate(&["--config", cfg.to_str().unwrap(), "--mesh", "4", "--max-iter", "1", "--quiet", "--out", out.to_str().unwrap()])
}

fn check_outputs(dir: &std::path::Path, n_mesh: usize) {
    let s: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "converged",
        "status",
        "iterations",
        "objective",
        "cost_terms",
        "speed",
        "gait_cycle_duration",
        "stride_length",
        "stance_percent",
        "cost_of_transport",
        "solve_seconds",
        "evaluation_seconds",
        "n_variables",
        "n_constraints",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks {key}");
    }
    assert!(s["objective"].as_f64().unwrap().is_finite());
    let k = predgait_osim::read_storage(&dir.join("kinematics.mot")).unwrap();
    assert!(k.in_degrees);
    assert_eq!(k.data.len(), n_mesh + 1);
    assert!(k.column("pelvis_tx").is_some());
    // The GUI's muscle colours: one `<muscle>/activation` column per muscle.
    assert!(k.labels.iter().any(|l| l.ends_with("/activation")), "{:?}", k.labels);
    let g = predgait_osim::read_storage(&dir.join("grf.mot")).unwrap();
    for c in ["ground_force_r_vy", "ground_force_l_pz", "ground_torque_r_y"] {
        assert!(g.column(c).is_some(), "grf.mot lacks {c}");
    }
    assert_eq!(g.data.len(), n_mesh + 1);
    assert!(std::fs::read_to_string(dir.join("external_loads.xml")).unwrap().contains("<datafile>grf.mot</datafile>"));
    predgait_osim::read_storage(&dir.join("joint_torques.sto")).unwrap();
    predgait_osim::read_storage(&dir.join("speeds.sto")).unwrap();
    predgait_osim::read_storage(&dir.join("muscles.sto")).unwrap();
    let settings = std::fs::read_to_string(dir.join("settings.toml")).unwrap();
    assert!(settings.contains(&format!("mesh_intervals = {n_mesh}")));
    // The stall watchdog's settings repeat too; the supervised child's folder is gone.
    assert!(settings.contains("stall_factor = ") && settings.contains("stall_min_seconds = "), "{settings}");
    assert!(!dir.join(".predgait-solve").exists());
}

#[test]
fn default_model_pipeline_writes_the_contract_files() {
    let dir = std::env::temp_dir().join(format!("predgait-sim-{}", std::process::id()));
    let (code, err) = simulate(&["--mesh", "4", "--speed", "1.2", "--max-iter", "3", "--quiet", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, NOT_CONVERGED, "{err}");
    check_outputs(&dir, 4);
    // Not converged after 3 iterations: summary.json says where the
    // Lagrangian is not stationary, leaving out the fixed variables (the
    // locked lumbar coordinate).
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let residuals = summary["largest_dual_residuals"].as_array().unwrap();
    assert_eq!(residuals.len(), 8, "{residuals:?}");
    let values: Vec<f64> = residuals.iter().map(|r| r["residual"].as_f64().unwrap().abs()).collect();
    assert!(values.windows(2).all(|w| w[0] >= w[1]) && values[0] > 0.0, "{values:?}");
    for r in residuals {
        let v = r["variable"].as_str().unwrap();
        assert!(v.contains("point") || v == "final time", "{v}");
        assert!(!v.contains("lumbar_extension"), "fixed variable listed: {v}");
    }
    // The written settings repeat the run.
    let (code, err) = simulate(&[
        "--config",
        dir.join("settings.toml").to_str().unwrap(),
        "--quiet",
        "--max-iter",
        "1",
        "--out",
        dir.join("again").to_str().unwrap(),
    ]);
    assert_eq!(code, NOT_CONVERGED, "{err}");
    check_outputs(&dir.join("again"), 4);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bcn_cp1_data_informed_pipeline() {
    let model = root().join("../shared/models/cp/BCN_CP1_PredSim.osim");
    let guess = root().join("../shared/data/cp/BCN_CP1/CP1_T0_10_IK_adjusted.mot");
    if !model.exists() || !guess.exists() {
        println!("SKIP BCN_CP1 simulate: shared files absent");
        return;
    }
    let dir = std::env::temp_dir().join(format!("predgait-sim-bcn-{}", std::process::id()));
    let config = root().join("examples/predsim-cp-2d.toml");
    let (code, err) = simulate(&[
        "--model",
        model.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--speed",
        "1.124",
        "--guess",
        guess.to_str().unwrap(),
        "--mesh",
        "10",
        "--max-iter",
        "5",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, NOT_CONVERGED, "{err}");
    check_outputs(&dir, 10);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_simulate_input() {
    let dir = std::env::temp_dir().join(format!("predgait-sim-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("bad.toml");
    std::fs::write(&cfg, "[simulation]\nmesh_intervalls = 10\n").unwrap();
    let (code, err) = simulate(&["--config", cfg.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("bad.toml") && err.contains("simulation.mesh_intervalls"), "{err}");
    std::fs::write(&cfg, "[weights]\nmetabolic = \"a lot\"\n").unwrap();
    let (code, err) = simulate(&["--config", cfg.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("weights.metabolic") && err.contains("expected a number"), "{err}");
    let (code, err) = simulate(&["--speed", "-1", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("--speed"), "{err}");
    let (code, err) = simulate(&["--guess", "/nonexistent.mot", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent.mot"), "{err}");
    let (code, err) = simulate(&["--guess", "/nonexistent/solution.bin", "--mesh", "4", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent/solution.bin"), "{err}");
    // A surrogate folder that cannot be made: refused before anything is written.
    let not_a_folder = dir.join("surrogates-file");
    std::fs::write(&not_a_folder, "a file").unwrap();
    let out = dir.join("never-made");
    let (code, err) = simulate(&["--mesh", "4", "--surrogate-cache", not_a_folder.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("surrogate cache") && err.contains("surrogates-file"), "{err}");
    assert!(!out.exists());
    std::fs::write(&cfg, "[simulation]\nguess_pelvis_height = -0.9\n").unwrap();
    let (code, err) = simulate(&["--config", cfg.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("bad.toml") && err.contains("simulation.guess_pelvis_height") && err.contains("positive"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Two guesses: each solved in its own folder, the selection recorded, the
/// selected solve's files at the top; a variant read from personalization.json.
#[test]
fn several_guesses_and_a_personalized_variant() {
    let dir = std::env::temp_dir().join(format!("predgait-sim-multi-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let pj = dir.join("personalization.json");
    std::fs::write(
        &pj,
        r#"{"models": {"W": {"muscles": {"soleus_r": {"active_force_scale": 0.3}}, "coordinates": {"knee_angle_r": {"limit_torque_lower_onset": -2.0, "limit_torque_upper_onset": -0.1}}}}, "changes": []}"#,
    )
    .unwrap();
    let out = dir.join("out");
    let (code, err) = simulate(&[
        "--guess",
        "quasi-random",
        "--guess",
        "quasi-random",
        "--mesh",
        "3",
        "--max-iter",
        "2",
        "--personalization",
        pj.to_str().unwrap(),
        "--variant",
        "W",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, NOT_CONVERGED, "{err}");
    let s: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["guesses"].as_array().unwrap().len(), 2);
    assert_eq!(s["selected_guess"], "quasi-random");
    for k in [1, 2] {
        check_outputs(&out.join(format!("guess-{k}")), 3);
    }
    check_outputs(&out, 3);
    assert!(std::fs::read_to_string(out.join("kinematics.svg")).unwrap().contains("<polyline"));
    // Errors name the file and the variant.
    let (code, err) = simulate(&["--personalization", pj.to_str().unwrap(), "--variant", "C", "--out", out.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("personalization.json") && err.contains("no model variant 'C'") && err.contains("has: W"), "{err}");
    std::fs::write(&pj, r#"{"models": {"W": {"muscles": {"soleus_r": {"active_force_scale": "weak"}}}}}"#).unwrap();
    let (code, err) = simulate(&["--personalization", pj.to_str().unwrap(), "--variant", "W", "--out", out.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("muscles.soleus_r.active_force_scale"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The settings PredSim's 3D models need, on the default model: coordinate
/// bounds from a CSV in PredSim's layout plus a TOML override, per-coordinate
/// stiffness and damping, a removed muscle, and distance constraints scaled
/// with body height; settings.toml repeats them. Bad values name the key.
#[test]
fn coordinate_bounds_springs_removed_muscles_and_scaled_distances() {
    let dir = std::env::temp_dir().join(format!("predgait-sim-3dset-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("bounds.csv"),
        "name,Qs_lower,Qs_upper,Qdots_lower,Qdots_upper,Qdotdots_lower,Qdotdots_upper\nknee_angle,-2.0,0.1,-20,20,-300,300\n",
    )
    .unwrap();
    let cfg = dir.join("sim.toml");
    std::fs::write(
        &cfg,
        "[simulation]\ncoordinate_bounds = \"bounds.csv\"\ncoordinate_stiffness = { ankle_angle = 25.0 }\n\
         coordinate_damping = { ankle_angle = 2.0 }\nremove_muscles = [\"bifemsh\"]\nbody_height = 1.5\n\
         arm_base_joints = [\"hip\"]\n\
         specific_tensions = \"predsim\"\n[specific_tensions]\nsoleus_r = 0.8\n\
         [slow_twitch_ratios]\ntib_ant_l = 0.65\n\
         [coordinate_bounds.hip_flexion_r]\nqdot = [-15.0, 15.0]\n\
         [[distance]]\nbody_a = \"calcn_r\"\nbody_b = \"calcn_l\"\nmin = 0.09\nmax = 2.0\nreference_height = 1.8\n",
    )
    .unwrap();
    let out = dir.join("run");
    let (code, err) =
        simulate(&["--config", cfg.to_str().unwrap(), "--mesh", "4", "--max-iter", "1", "--quiet", "--out", out.to_str().unwrap()]);
    assert_eq!(code, NOT_CONVERGED, "{err}");
    check_outputs(&out, 4);
    // settings.toml repeats every resolved value (read with its own type).
    let settings = std::fs::read_to_string(out.join("settings.toml")).unwrap();
    let c = written_settings(&out);
    let sim = &c.simulation;
    assert_eq!(sim.coordinate_stiffness.as_ref().unwrap()["ankle_angle"], 25.0);
    assert_eq!(sim.coordinate_damping.as_ref().unwrap()["ankle_angle"], 2.0);
    assert_eq!(sim.remove_muscles.as_deref(), Some(&["bifemsh".to_string()][..]));
    assert_eq!(sim.arm_base_joints.as_deref(), Some(&["hip".to_string()][..]));
    assert_eq!(sim.coordinate_bounds.as_deref(), Some("model"));
    let knee = &c.coordinate_bounds["knee_angle"];
    assert_eq!((knee.q, knee.qdot, knee.qddot), (Some([-2.0, 0.1]), Some([-20.0, 20.0]), Some([-300.0, 300.0])));
    let hip = &c.coordinate_bounds["hip_flexion_r"];
    assert_eq!((hip.q, hip.qdot, hip.qddot), (None, Some([-15.0, 15.0]), None));
    // 0.09 m for a body of 1.8 m, at 1.5 m.
    assert!((c.distance[0].min - 0.075).abs() < 1e-12, "{:?}", c.distance);
    // The override and PredSim's table (MPa); the override and the default slow-twitch ratios.
    assert_eq!(c.specific_tensions["soleus_r"], 0.8);
    assert_eq!(c.specific_tensions["vasti_l"], 0.5159);
    assert_eq!(c.slow_twitch_ratios["tib_ant_l"], 0.65);
    assert_eq!(c.slow_twitch_ratios["tib_ant_r"], 0.7);
    assert_eq!(c.slow_twitch_ratios["soleus_l"], 0.803);
    let muscles = predgait_osim::read_storage(&out.join("muscles.sto")).unwrap();
    assert!(muscles.labels.iter().all(|l| !l.contains("bifemsh")), "{:?}", muscles.labels);
    // settings.toml repeats the run without the CSV.
    let (code, err) = simulate(&[
        "--config",
        out.join("settings.toml").to_str().unwrap(),
        "--max-iter",
        "1",
        "--quiet",
        "--out",
        dir.join("again").to_str().unwrap(),
    ]);
    assert_eq!(code, NOT_CONVERGED, "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.join("again/settings.toml")).unwrap().lines().skip(3).collect::<Vec<_>>(),
        settings.lines().skip(3).collect::<Vec<_>>()
    );

    for (text, expect) in [
        ("[simulation]\ncoordinate_stiffness = { mtp_angle = 25.0 }\n", "mtp_angle"),
        ("[simulation]\nremove_muscles = [\"gem\"]\n", "gem"),
        ("[simulation]\narm_base_joints = [\"acromial\"]\n", "acromial"),
        ("[simulation]\narm_base_joints = \"acromial\"\n", "arm_base_joints"),
        ("[simulation]\ncoordinate_bounds = \"missing.csv\"\n", "missing.csv"),
        ("[coordinate_bounds.knee_angle_r]\nq = [1.0, -1.0]\n", "coordinate_bounds.knee_angle_r.q"),
        ("[coordinate_bounds.knee_angle_r]\nqdd = [-1.0, 1.0]\n", "coordinate_bounds.knee_angle_r.qdd"),
        ("[specific_tensions]\nsoleus_r = -0.8\n", "specific_tensions.soleus_r"),
        ("[slow_twitch_ratios]\nsoleus_r = 1.2\n", "slow_twitch_ratios.soleus_r"),
        ("[simulation]\nslow_twitch_ratios = \"nofile.csv\"\n", "nofile.csv"),
        ("[[distance]]\nbody_a = \"calcn_r\"\nbody_b = \"calcn_l\"\nmin = 0.09\nmax = 2.0\nreference_height = 1.8\n", "body_height"),
    ] {
        let (code, err) = simulate_config(&cfg, text, &dir.join("bad"));
        assert_eq!(code, 2, "{text}: {err}");
        assert!(err.contains(expect), "{text}: {err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn ipopt_options_pass_through_and_are_checked() {
    let dir = std::env::temp_dir().join(format!("predgait-sim-ipopt-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("sim.toml");
    let run = |text: &str, out: &str| simulate_config(&cfg, text, &dir.join(out));
    let (code, err) = run("[ipopt.options]\nlimited_memory_max_history = 20\nbound_push = 0.001\nmu_oracle = \"loqo\"\n", "run");
    assert_eq!(code, NOT_CONVERGED, "{err}");
    let settings = std::fs::read_to_string(dir.join("run/settings.toml")).unwrap();
    for line in
        ["[ipopt.options]", "limited_memory_max_history = 20", "bound_push = 0.001", "mu_oracle = \"loqo\"", "hessian = \"limited-memory\""]
    {
        assert!(settings.contains(line), "settings.toml lacks '{line}':\n{settings}");
    }
    // The exact Hessian runs through IPOPT (one iteration) and is written back.
    let (code, err) = run("[ipopt]\nhessian = \"exact\"\nlog = true\n", "exact");
    assert_eq!(code, NOT_CONVERGED, "{err}");
    let settings = std::fs::read_to_string(dir.join("exact/settings.toml")).unwrap();
    assert!(settings.contains("hessian = \"exact\"") && settings.contains("log = true"), "{settings}");
    // IPOPT's own log, with the exact Hessian's nonzeros.
    let log = std::fs::read_to_string(dir.join("exact/ipopt.log")).unwrap();
    let nnz: usize = log
        .lines()
        .find(|l| l.starts_with("Number of nonzeros in Lagrangian Hessian"))
        .and_then(|l| l.rsplit(':').next())
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("no Hessian line in ipopt.log:\n{log}"));
    assert!(nnz > 0, "{log}");
    // objective_scaling = "predsim" hands IPOPT a factor (summary.json) that
    // multiplies IPOPT's own: the ratio of scaled to unscaled objective in
    // its log is that factor times the ratio without it.
    let ratio = |name: &str| -> f64 {
        let log = std::fs::read_to_string(dir.join(name).join("ipopt.log")).unwrap();
        let line = log.lines().find(|l| l.starts_with("Objective....")).unwrap_or_else(|| panic!("{log}"));
        let v: Vec<f64> = line.rsplit(':').next().unwrap().split_whitespace().map(|x| x.parse().unwrap()).collect();
        v[0] / v[1]
    };
    let (code, err) = run("[ipopt]\nlog = true\n", "own");
    assert_eq!(code, NOT_CONVERGED, "{err}");
    let (code, err) = run("[ipopt]\nlog = true\nobjective_scaling = \"predsim\"\n", "predsim");
    assert_eq!(code, NOT_CONVERGED, "{err}");
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("predsim/summary.json")).unwrap()).unwrap();
    let f = summary["objective_scaling"].as_f64().unwrap();
    assert!(f > 0.0 && f < 1.0, "{f}");
    assert!((ratio("predsim") / (f * ratio("own")) - 1.0).abs() < 1e-6, "{} vs {f} × {}", ratio("predsim"), ratio("own"));
    for (text, expect) in [
        ("[ipopt]\nobjective_scaling = \"gradient\"\n", "ipopt.objective_scaling"),
        ("[ipopt.options]\nhessian_approximation = \"exact\"\n", "ipopt.options.hessian_approximation"),
        ("[ipopt]\nhessian = \"bfgs\"\n", "ipopt.hessian"),
        ("[ipopt]\nhessian = \"exact\"\n[weights]\nmetabolic_per_muscle = false\n", "metabolic_per_muscle"),
        ("[ipopt.options]\ntol = 1e-6\n", "set it as ipopt.tol"),
        ("[ipopt.options]\nno_such_option = 3\n", "no_such_option"),
        ("[ipopt.options]\nbound_push = [1]\n", "ipopt.options.bound_push"),
    ] {
        let (code, err) = run(text, "bad");
        assert_ne!(code, 0, "{text}: {err}");
        assert!(err.contains(expect), "{text}: {err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Every run writes `solution.bin` (IPOPT's final primal–dual point);
/// `--guess DIR` (or the file itself) continues from it, a solution of
/// another problem is refused naming the file and the difference.
#[test]
fn a_run_continues_from_an_earlier_solution() {
    let dir = std::env::temp_dir().join(format!("predgait-sim-warm-{}", std::process::id()));
    let first = dir.join("first");
    let (code, err) = simulate(&["--mesh", "4", "--speed", "1.2", "--max-iter", "5", "--quiet", "--out", first.to_str().unwrap()]);
    assert_eq!(code, NOT_CONVERGED, "{err}");
    assert!(first.join("solution.bin").is_file());
    // No iteration: the continued run starts at the first run's final
    // point, bit for bit (the warm-start pushes leave a point inside its
    // bounds alone), with its multipliers (to rounding in the scaling).
    let again = dir.join("again");
    let (code, err) = simulate(&[
        "--mesh",
        "4",
        "--speed",
        "1.2",
        "--max-iter",
        "0",
        "--quiet",
        "--guess",
        first.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert_eq!(code, NOT_CONVERGED, "{err}");
    let values = |d: &std::path::Path| {
        let b = std::fs::read(d.join("solution.bin")).unwrap();
        let nl = b.iter().position(|&c| c == b'\n').unwrap();
        let head: Value = serde_json::from_slice(&b[..nl]).unwrap();
        let v: Vec<f64> = b[nl + 1..].chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
        (head["n_variables"].as_u64().unwrap() as usize, v)
    };
    let ((n, a), (_, b)) = (values(&first), values(&again));
    assert_eq!(a.len(), b.len());
    let moved = (0..n).filter(|&i| a[i].to_bits() != b[i].to_bits()).count();
    assert_eq!(moved, 0, "{moved} of {n} variables moved");
    let worst = (n..a.len()).map(|i| (a[i] - b[i]).abs() / (1.0 + a[i].abs())).fold(0.0, f64::max);
    assert!(worst < 1e-12, "multipliers changed by {worst:e}");
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(again.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["guess"], first.to_str().unwrap());
    // The file itself works as well, on another mesh too (interpolated);
    // the other cycle (half instead of full) is refused.
    let file = first.join("solution.bin");
    let (code, err) =
        simulate(&["--mesh", "7", "--max-iter", "0", "--guess", file.to_str().unwrap(), "--out", dir.join("finer").to_str().unwrap()]);
    assert_eq!(code, NOT_CONVERGED, "{err}");
    assert!(err.contains("solution on 4 intervals, interpolated onto 7"), "{err}");
    let cfg = dir.join("full.toml");
    std::fs::write(&cfg, "[simulation]\ngait_cycle = \"half\"\n").unwrap();
    let (code, err) = simulate(&[
        "--config",
        cfg.to_str().unwrap(),
        "--mesh",
        "4",
        "--max-iter",
        "0",
        "--quiet",
        "--guess",
        file.to_str().unwrap(),
        "--out",
        dir.join("bad").to_str().unwrap(),
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("solution.bin") && err.contains("half_cycle"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `[ipopt] mesh_continuation = [N, …]`: the coarser meshes first (each in
/// DIR/mesh-N/, each from the previous solution), the problem's mesh last;
/// summary.json lists the stages and their total time.
#[test]
fn mesh_continuation_solves_the_coarse_meshes_first() {
    let dir = std::env::temp_dir().join(format!("predgait-sim-cont-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("cont.toml");
    std::fs::write(&cfg, "[ipopt]\nmesh_continuation = [2, 3]\n").unwrap();
    let out = dir.join("out");
    let (code, err) = simulate(&["--config", cfg.to_str().unwrap(), "--mesh", "4", "--max-iter", "2", "--out", out.to_str().unwrap()]);
    assert_eq!(code, NOT_CONVERGED, "{err}");
    assert!(err.contains("interpolated onto 3") && err.contains("interpolated onto 4"), "{err}");
    // The first stage fits the muscle-geometry surrogates, the others read them.
    assert_eq!(err.matches("surrogates fitted and stored in").count(), 1, "{err}");
    assert_eq!(err.matches("surrogates read from").count(), 2, "{err}");
    let cached: Vec<_> = std::fs::read_dir(out.join(".surrogates")).unwrap().map(|e| e.unwrap().path()).collect();
    assert!(cached.len() == 1 && cached[0].extension().is_some_and(|e| e == "json"), "{cached:?}");
    check_outputs(&out.join("mesh-2"), 2);
    check_outputs(&out.join("mesh-3"), 3);
    check_outputs(&out, 4);
    let s: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["guess"], "quasi-random");
    let stages = s["mesh_continuation"].as_array().unwrap();
    assert_eq!(stages.iter().map(|v| v["mesh_intervals"].as_u64().unwrap()).collect::<Vec<_>>(), [2, 3]);
    let total = s["total_solve_seconds"].as_f64().unwrap();
    let parts: f64 = stages.iter().map(|v| v["solve_seconds"].as_f64().unwrap()).sum::<f64>() + s["solve_seconds"].as_f64().unwrap();
    assert!((total - parts).abs() < 1e-9, "{total} vs {parts}");
    let settings = std::fs::read_to_string(out.join("settings.toml")).unwrap();
    assert!(settings.contains("mesh_continuation = [2, 3]") && settings.contains("# guess = \"quasi-random\""), "{settings}");
    std::fs::write(&cfg, "[ipopt]\nmesh_continuation = [0]\n").unwrap();
    let (code, err) = simulate(&["--config", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("cont.toml") && err.contains("ipopt.mesh_continuation"), "{err}");
    for (bad, key) in [
        ("mesh_continuation_hessian = \"bfgs\"", "mesh_continuation_hessian"),
        ("mesh_continuation_hessian = [\"exact\", \"exact\"]", "2 Hessians for 1 mesh_continuation stages"),
        ("mesh_continuation_tol = 0", "mesh_continuation_tol"),
        ("carry_inertia_correction = 1", "ipopt.carry_inertia_correction"),
        ("[ipopt.mesh_continuation_options]\ntol = 1e-3", "ipopt.mesh_continuation_tol"),
        ("[ipopt.mesh_continuation_options]\nbound_push = [[1.0]]", "ipopt.mesh_continuation_options.bound_push"),
        ("[ipopt.mesh_continuation_options]\nbound_push = []", "ipopt.mesh_continuation_options.bound_push"),
        (
            "[ipopt.mesh_continuation_options]\nbound_push = [0.1, 0.2]",
            "ipopt.mesh_continuation_options.bound_push: 2 values for 1 mesh_continuation stages",
        ),
        ("[ipopt.options]\nbound_push = [0.1]", "ipopt.options.bound_push"),
    ] {
        std::fs::write(&cfg, format!("[ipopt]\nmesh_continuation = [2]\n{bad}\n")).unwrap();
        let (code, err) = simulate(&["--config", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(code, 2);
        assert!(err.contains("cont.toml") && err.contains(key), "{err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The coarse stages take `mesh_continuation_hessian` (one per stage here),
/// `mesh_continuation_tol` and `[ipopt.mesh_continuation_options]` (over
/// `[ipopt.options]`; a list is one value per stage); the problem's mesh
/// keeps `hessian`, `tol` and `[ipopt.options]`.
#[test]
fn mesh_continuation_stages_have_their_own_hessian_and_tolerance() {
    let dir = std::env::temp_dir().join(format!("predgait-sim-cont-stage-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("cont.toml");
    std::fs::write(
        &cfg,
        "[ipopt]\nhessian = \"exact\"\ncarry_inertia_correction = true\nmesh_continuation = [2, 3]\nmesh_continuation_hessian = [\"limited-memory\", \"exact\"]\nmesh_continuation_tol = 1e-3\n\
         [ipopt.options]\nmumps_scaling = 0\nacceptable_iter = 12\n[ipopt.mesh_continuation_options]\nacceptable_iter = 3\nacceptable_obj_change_tol = 1e-4\nmu_oracle = [\"probing\", \"quality-function\"]\n",
    )
    .unwrap();
    let out = dir.join("out");
    let (code, err) = simulate(&["--config", cfg.to_str().unwrap(), "--mesh", "4", "--max-iter", "2", "--out", out.to_str().unwrap()]);
    assert_eq!(code, NOT_CONVERGED, "{err}");
    use predgait_formats::sim_config::{Hessian, PerStage};
    for (n, hessian, oracle) in [(2, Hessian::LimitedMemory, "probing"), (3, Hessian::Exact, "quality-function")] {
        let coarse = written_settings(&out.join(format!("mesh-{n}")));
        let ip = &coarse.ipopt;
        assert_eq!((ip.hessian, ip.tol, ip.carry_inertia_correction), (Some(hessian), Some(1e-3), Some(true)), "{ip:?}");
        let options: Vec<String> = ip.options.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        let oracle = format!("mu_oracle = \"{oracle}\"");
        assert_eq!(options, ["acceptable_iter = 3", "acceptable_obj_change_tol = 0.0001", &oracle, "mumps_scaling = 0"], "{ip:?}");
        assert!(ip.mesh_continuation.is_none() && ip.mesh_continuation_options.is_empty(), "{ip:?}");
    }
    let fine = written_settings(&out).ipopt;
    assert_eq!((fine.hessian, fine.tol, fine.carry_inertia_correction), (Some(Hessian::Exact), Some(1e-4), Some(true)), "{fine:?}");
    let options: Vec<String> = fine.options.iter().map(|(k, v)| format!("{k} = {v}")).collect();
    assert_eq!(options, ["acceptable_iter = 12", "mumps_scaling = 0"], "{fine:?}");
    let coarse: Vec<String> = fine.mesh_continuation_options.iter().map(|(k, v)| format!("{k} = {v}")).collect();
    assert_eq!(coarse, ["acceptable_iter = 3", "acceptable_obj_change_tol = 0.0001", "mu_oracle = [\"probing\", \"quality-function\"]"]);
    assert_eq!(fine.mesh_continuation_hessian, Some(PerStage::Each(vec![Hessian::LimitedMemory, Hessian::Exact])));
    assert_eq!(fine.mesh_continuation_tol, Some(1e-3));
    std::fs::remove_dir_all(&dir).ok();
}

/// The settings.toml a run wrote into `dir`, read as a SIM.toml.
fn written_settings(dir: &std::path::Path) -> predgait_formats::SimConfig {
    let file = dir.join("settings.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    predgait_formats::SimConfig::parse(&text, &file.display().to_string()).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// The stall watchdog on a real solve: with `[ipopt] stall_min_seconds` and
/// `stall_factor` far below one iteration's time, the supervised child is
/// killed in its first iterations and the run reported as not converged
/// (exit 3), summary.json saying "Stalled: …" with the settings behind it;
/// a coarse stage killed so ends the guess there.
#[test]
fn a_stalled_solve_is_killed_and_reported_not_converged() {
    let dir = std::env::temp_dir().join(format!("predgait-sim-stall-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("stall.toml");
    let rule = "stall_factor = 0.001\nstall_min_seconds = 0.001\n";
    for (text, stalled_in) in [(format!("[ipopt]\n{rule}"), None), (format!("[ipopt]\nmesh_continuation = [3]\n{rule}"), Some("mesh-3"))] {
        std::fs::write(&cfg, &text).unwrap();
        let out = dir.join("out");
        let (code, err) = simulate(&[
            "--config",
            cfg.to_str().unwrap(),
            "--mesh",
            "4",
            "--max-iter",
            "300",
            "--quiet",
            "--force",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, NOT_CONVERGED, "{text}: {err}");
        let s: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        assert_eq!(s["converged"], false);
        let status = s["status"].as_str().unwrap();
        assert!(status.starts_with("Stalled: iteration ") && status.contains("ipopt.stall_factor = 0.001"), "{status}");
        assert!(s["objective"].is_null(), "{s}");
        // The settings the killed child was given stay in its folder.
        let folder = stalled_in.map_or(out.clone(), |stage| out.join(stage));
        assert!(folder.join("settings.toml").is_file() && !folder.join(".predgait-solve").exists());
        if let Some(stage) = stalled_in {
            assert!(status.ends_with("(on the 3-interval stage; the 4-interval problem not solved)"), "{status}");
            assert!(out.join(stage).join("summary.json").is_file());
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The CPU has AVX2 and FMA (std's run-time feature detection).
fn cpu_has_avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma");
    #[cfg(not(target_arch = "x86_64"))]
    return false;
}

/// The solve's OpenBLAS kernels, as summary.json names them, after one
/// iteration on 4 intervals with OPENBLAS_CORETYPE `core` (None: unset).
fn blas_kernels_with(core: Option<&str>, out: &std::path::Path) -> Option<String> {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_predgait"));
    cmd.args(["simulate", "--mesh", "4", "--speed", "1.2", "--max-iter", "1", "--quiet", "--out", out.to_str().unwrap()]);
    match core {
        Some(c) => cmd.env("OPENBLAS_CORETYPE", c),
        None => cmd.env_remove("OPENBLAS_CORETYPE"),
    };
    let run = cmd.output().unwrap();
    assert_eq!(run.status.code(), Some(NOT_CONVERGED), "{}", String::from_utf8_lossy(&run.stderr));
    let s: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    s.get("blas_kernels").and_then(|v| v.as_str()).map(str::to_owned)
}

/// The CLI pins OpenBLAS to its AVX2 kernels where the CPU runs them (the
/// quasi-random guess's path depends on the kernels' rounding), keeps a
/// kernel the user chose, and summary.json says which ran.
#[test]
fn solves_run_on_the_pinned_blas_kernels_or_the_users() {
    let dir = std::env::temp_dir().join(format!("predgait-blas-{}", std::process::id()));
    let Some(chosen) = blas_kernels_with(Some("Sandybridge"), &dir.join("chosen")) else {
        println!("SKIP: the linked BLAS is not OpenBLAS (summary.json names no kernels)");
        return;
    };
    assert_eq!(chosen, "Sandybridge");
    let pinned = blas_kernels_with(None, &dir.join("pinned")).unwrap();
    if cpu_has_avx2_fma() {
        assert_eq!(pinned, "Haswell");
    } else {
        assert_ne!(pinned, "Haswell", "AVX2 kernels pinned on a CPU without AVX2 and FMA");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
