//! Benchmark of the predictive-simulation engine on the 2D models, next to
//! PredSim's logged figures for BCN_CP1 (470 iterations, 382.7 s, of which
//! ≈ 47 s function/derivative evaluation): wall time, iterations, time per
//! iteration and the share spent in predgait's evaluations vs inside IPOPT.
//!
//! `cargo run --release -p predgait-ocp --example bench_ocp [-- ITERATIONS]`:
//! the first ITERATIONS (default 30) iterations of each problem (per-iteration
//! cost); `-- full [MAX_ITER]`: each problem solved to IPOPT's termination
//! (default at most 1000 iterations), with its status; `-- 3d [MAX_ITER]`:
//! the 3D models (Falisse_et_al_2022, DHondt_et_al_2024_3seg) with
//! examples/predsim-3d.toml's settings, solved to termination, next to
//! PredSim's log for Falisse_et_al_2022 (895 iterations, 5630 s);
//! `-- jacobian`: one Jacobian and Hessian evaluation several ways (table);
//! `-- hessian [N]`: N Hessians of DHondt's 100 intervals, for a profiler.
//! Needs ../shared (skips models that are absent).
use predgait_ocp::setup::{build_with_guess, Guess, SimulationSettings};
use std::path::Path;

struct Case {
    label: &'static str,
    /// PredSim's 3D settings (examples/predsim-3d.toml) instead of its 2D CP ones.
    three_d: bool,
    model: &'static str,
    guess: Option<&'static str>,
    speed: f64,
    mesh: usize,
    half_cycle: bool,
}

/// `-- jacobian`: time of one constraint-Jacobian evaluation (all
/// collocation points, in parallel) with each color's pass evaluating only
/// the parts it reaches, against every part in every pass (same run,
/// alternating, median of 7); and of one exact Hessian of the Lagrangian
/// (median of 5) five ways in turn: the skeleton's blocks through the whole
/// skeleton and the muscles' through the whole point function (baseline);
/// each muscle on its own inputs; and also the skeleton by subtree; and
/// also predgait's own hyper-dual numbers instead of num-dual's; and also
/// the diagonal blocks by symmetric hyper-duals, each muscle in one pass
/// (the default).
fn jacobian_table(root: &Path) {
    let mut table = String::from(
        "| problem | variables | colors | all parts per pass (ms) | reached parts only (ms) | ratio | exact Hessian entries (whole skeleton / by subtree) | Hessian, baseline (ms) | muscles from their own inputs (ms) | and skeleton by subtree (ms) | and own hyper-duals (ms) | own / num-dual's | and symmetric diagonal blocks (ms) | symmetric / general | ratio to baseline |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let cases = [
        ("BCN_CP1, full cycle, 100 intervals", "../shared/models/cp/BCN_CP1_PredSim.osim", 100, false),
        ("Falisse_et_al_2022, half cycle, 50 intervals", "../shared/models/predsim/Falisse_et_al_2022.osim", 50, true),
        ("DHondt_et_al_2024_3seg, half cycle, 100 intervals", "../shared/models/predsim/DHondt_et_al_2024_3seg.osim", 100, true),
    ];
    for (label, model, mesh, half) in cases {
        let mp = root.join(model);
        if !mp.exists() {
            eprintln!("skip {label}: {} absent", mp.display());
            continue;
        }
        let m = predgait_model::load_model(&mp).unwrap();
        let s = SimulationSettings { mesh_intervals: mesh, half_cycle: half, speed: 1.2, ..Default::default() };
        let mut nlp = build_with_guess(m, &s, &Guess::QuasiRandom).unwrap();
        let x = nlp.guess.clone();
        let mut vals = vec![0.0; nlp.jacobian_structure().len()];
        let mut times = [Vec::new(), Vec::new()];
        for rep in 0..14 {
            let masked = rep % 2 == 1;
            nlp.use_part_masks(masked);
            let t = std::time::Instant::now();
            nlp.jacobian_values(&x, &mut vals);
            times[masked as usize].push(t.elapsed().as_secs_f64() * 1e3);
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let (full, masked) = (median(&mut times[0]), median(&mut times[1]));
        // The exact Hessian of the Lagrangian at the same point (unit
        // multipliers), four ways in turn: the skeleton's blocks through the
        // whole skeleton with the muscles' through the whole point function
        // (baseline), then with each muscle on its own inputs, then also the
        // skeleton's blocks by subtree, all three with num-dual's hyper-dual
        // numbers, then with predgait's own, then with its symmetric ones on
        // the diagonal blocks (the default); the values agree.
        let lambda = vec![1.0; nlp.n_constraints()];
        let ways = [
            (false, false, true, false),
            (false, true, true, false),
            (true, true, true, false),
            (true, true, false, false),
            (true, true, false, true),
        ];
        let mut ht = vec![Vec::new(); ways.len()];
        let mut values: Vec<std::collections::HashMap<(usize, usize), f64>> = vec![Default::default(); ways.len()];
        let mut entries = [0; 5];
        for rep in 0..5 * ways.len() {
            let w = rep % ways.len();
            let (by_subtree, direct, num_dual, symmetric) = ways[w];
            nlp.enable_exact_hessian_with(by_subtree).unwrap();
            nlp.use_direct_muscle_hessian(direct);
            nlp.use_num_dual_hyper_duals(num_dual);
            nlp.use_symmetric_diagonal_blocks(symmetric);
            let hs = nlp.hessian_structure().unwrap();
            let mut hv = vec![0.0; hs.len()];
            let t = std::time::Instant::now();
            nlp.hessian_values(&x, 1.0, &lambda, &mut hv);
            ht[w].push(t.elapsed().as_secs_f64() * 1e3);
            entries[w] = hs.len();
            values[w].clear();
            for (&rc, &v) in hs.iter().zip(&hv) {
                *values[w].entry(rc).or_insert(0.0) += v;
            }
        }
        let scale = 1.0 + values[0].values().fold(0.0f64, |a, v| a.max(v.abs()));
        for w in 1..ways.len() {
            let differ = values[0].iter().map(|(rc, a)| (a - values[w].get(rc).copied().unwrap_or(0.0)).abs()).fold(0.0, f64::max);
            assert!(differ / scale < 1e-9, "the Hessian paths differ by {differ:e} (largest entry {scale:e})");
        }
        let [h0, h1, h2, h3, h4] = [0, 1, 2, 3, 4].map(|w| median(&mut ht[w]));
        table += &format!(
            "| {label} | {} | {} | {full:.1} | {masked:.1} | {:.2} | {} / {} | {h0:.1} | {h1:.1} | {h2:.1} | {h3:.1} | {:.2} | {h4:.1} | {:.2} | {:.2} |\n",
            nlp.n_variables(),
            nlp.sparsity.n_colors,
            full / masked,
            entries[0],
            entries[2],
            h2 / h3,
            h3 / h4,
            h0 / h4
        );
        eprintln!("{}", table.lines().last().unwrap());
    }
    println!("{table}");
}

/// `-- hessian [N] [3d|2d] [default|k-sized]`: N exact Hessians of
/// DHondt_et_al_2024_3seg's 100-interval half cycle (`2d`: BCN_CP1's
/// 100-interval full cycle), unit multipliers at the quasi-random guess,
/// each time printed, by the default path or (`k-sized`) with every block on
/// hyper-duals of K inputs: a target for a profiler (`RAYON_NUM_THREADS=1
/// perf record`) and the two ways' timings.
fn hessian_repeat(root: &Path, n: usize, two_d: bool, k_sized: bool) {
    let (model, half, speed) = if two_d {
        ("../shared/models/cp/BCN_CP1_PredSim.osim", false, 1.124)
    } else {
        ("../shared/models/predsim/DHondt_et_al_2024_3seg.osim", true, 1.33)
    };
    let mp = root.join(model);
    if !mp.exists() {
        eprintln!("skip: {} absent", mp.display());
        return;
    }
    let m = predgait_model::load_model(&mp).unwrap();
    let s = SimulationSettings { mesh_intervals: 100, half_cycle: half, speed, ..Default::default() };
    let mut nlp = build_with_guess(m, &s, &Guess::QuasiRandom).unwrap();
    let x = nlp.guess.clone();
    let lambda = vec![1.0; nlp.n_constraints()];
    nlp.enable_exact_hessian_with(true).unwrap();
    nlp.use_small_hyper_duals(!k_sized);
    let mut hv = vec![0.0; nlp.hessian_structure().unwrap().len()];
    for _ in 0..n {
        let t = std::time::Instant::now();
        nlp.hessian_values(&x, 1.0, &lambda, &mut hv);
        println!("Hessian: {:.1} ms ({} entries, sum {:e})", t.elapsed().as_secs_f64() * 1e3, hv.len(), hv.iter().sum::<f64>());
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(|a| a == "jacobian").unwrap_or(false) {
        jacobian_table(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."));
        return;
    }
    if args.first().map(|a| a == "hessian").unwrap_or(false) {
        let n = args.get(1).map(|v| v.parse().unwrap()).unwrap_or(5);
        let two_d = args.get(2).is_some_and(|a| a == "2d");
        let k_sized = args.get(3).is_some_and(|a| a == "k-sized");
        hessian_repeat(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."), n, two_d, k_sized);
        return;
    }
    let three_d = args.first().map(|a| a == "3d").unwrap_or(false);
    let full = args.first().map(|a| a == "full" || a == "3d").unwrap_or(false);
    let iters: i32 =
        if full { args.get(1).map(|v| v.parse().unwrap()).unwrap_or(1000) } else { args.first().map(|v| v.parse().unwrap()).unwrap_or(30) };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let bcn = "../shared/models/cp/BCN_CP1_PredSim.osim";
    let bcn_guess = Some("../shared/data/cp/BCN_CP1/CP1_T0_10_IK_adjusted.mot");
    let gait1018 = "../shared/models/predsim/gait1018.osim";
    let falisse = "../shared/models/predsim/Falisse_et_al_2022.osim";
    let dhondt = "../shared/models/predsim/DHondt_et_al_2024_3seg.osim";
    let three_d_cases = vec![
        Case {
            label: "Falisse_et_al_2022, half cycle, quasi-random guess",
            three_d: true,
            model: falisse,
            guess: None,
            speed: 1.33,
            mesh: 50,
            half_cycle: true,
        },
        Case {
            label: "DHondt_et_al_2024_3seg, half cycle, quasi-random guess",
            three_d: true,
            model: dhondt,
            guess: None,
            speed: 1.33,
            mesh: 50,
            half_cycle: true,
        },
    ];
    let mut cases = vec![
        Case {
            three_d: false,
            label: "BCN_CP1, full cycle, data-informed guess",
            model: bcn,
            guess: bcn_guess,
            speed: 1.124,
            mesh: 100,
            half_cycle: false,
        },
        Case {
            three_d: false,
            label: "gait1018, full cycle, quasi-random guess",
            model: gait1018,
            guess: None,
            speed: 1.33,
            mesh: 100,
            half_cycle: false,
        },
    ];
    if full {
        cases.push(Case {
            three_d: false,
            label: "BCN_CP1, full cycle, data-informed guess",
            model: bcn,
            guess: bcn_guess,
            speed: 1.124,
            mesh: 25,
            half_cycle: false,
        });
        cases.push(Case {
            three_d: false,
            label: "BCN_CP1, half cycle, quasi-random guess",
            model: bcn,
            guess: None,
            speed: 1.124,
            mesh: 50,
            half_cycle: true,
        });
        cases.push(Case {
            three_d: false,
            label: "gait1018, half cycle, quasi-random guess",
            model: gait1018,
            guess: None,
            speed: 1.33,
            mesh: 50,
            half_cycle: true,
        });
    }
    if three_d {
        cases = three_d_cases;
    }
    let mut table = String::from(
        "| problem | intervals | variables | constraints | status | iterations | wall (s) | s/iteration | evaluation share |\n|---|---:|---:|---:|---|---:|---:|---:|---:|\n",
    );
    for c in cases {
        let mp = root.join(c.model);
        if !mp.exists() {
            eprintln!("skip {}: {} absent", c.label, mp.display());
            continue;
        }
        let m = predgait_model::load_model(&mp).unwrap();
        let g = match c.guess {
            Some(p) => {
                let p = root.join(p);
                Guess::Motion(predgait_osim::read_storage(&p).unwrap(), p.display().to_string())
            }
            None => Guess::QuasiRandom,
        };
        // PredSim's settings for the 2D models (examples/predsim-cp-2d.toml).
        let mut s = SimulationSettings {
            mesh_intervals: c.mesh,
            half_cycle: c.half_cycle,
            speed: c.speed,
            tendon_stiffness_scale: vec![("soleus".into(), 0.5), ("gastroc".into(), 0.5)],
            specific_tension: 0.75e6,
            ..Default::default()
        };
        if c.three_d {
            // examples/predsim-3d.toml: MTP spring–damper, distance constraints.
            s.tendon_stiffness_scale.clear();
            s.coordinate_stiffness = vec![("mtp_angle".into(), 25.0)];
            s.coordinate_damping = vec![("mtp_angle".into(), 2.0)];
            let d = |a: &str, b: &str, min: f64| predgait_ocp::setup::DistanceSpec {
                body_a: a.into(),
                point_a: [0.0; 3],
                body_b: b.into(),
                point_b: [0.0; 3],
                min,
                max: 2.0,
            };
            s.distance_constraints = vec![
                d("calcn_r", "calcn_l", 0.09),
                d("hand_r", "femur_r", 0.18),
                d("hand_l", "femur_l", 0.18),
                d("tibia_r", "tibia_l", 0.11),
                d("toes_r", "toes_l", 0.10),
            ];
        }
        let mut nlp = build_with_guess(m, &s, &g).unwrap();
        let opts = predgait_ipopt::SolverOptions { max_iter: iters, ..Default::default() };
        let start = nlp.guess.clone();
        let r = predgait_ocp::solve::solve(&mut nlp, start, &opts, |_| true).unwrap();
        let status = if full { r.status.to_string() } else { format!("first {iters} iterations") };
        table += &format!(
            "| {} | {} | {} | {} | {status} | {} | {:.1} | {:.3} | {:.0} % |\n",
            c.label,
            c.mesh,
            nlp.n_variables(),
            nlp.n_constraints(),
            r.iterations,
            r.seconds,
            r.seconds / r.iterations.max(1) as f64,
            100.0 * r.eval_seconds / r.seconds
        );
        eprintln!("{}", table.lines().last().unwrap());
    }
    if three_d {
        table += "| PredSim, Falisse_et_al_2022, half cycle (logged) | 50 | 74,504 | 97,854 | Optimal Solution Found | 895 | 5630.3 | 6.291 | 17 % |\n";
    } else {
        table +=
            "| PredSim, BCN_CP1, full cycle (logged) | 100 | 33,157 | 42,057 | Optimal Solution Found | 470 | 382.7 | 0.814 | 12 % |\n";
    }
    println!("{table}");
}
