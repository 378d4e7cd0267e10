//! Solve a predictive simulation from the command line (development aid):
//! `cargo run --release -p predgait-ocp --example try_solve -- MODEL.osim N SPEED [GUESS.mot]`.
use predgait_ocp::setup::{build_with_guess, Guess, SimulationSettings};
use predgait_ocp::solve::solve;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let model = predgait_model::load_model(std::path::Path::new(&a[1])).unwrap();
    let n: usize = a[2].parse().unwrap();
    let speed: f64 = a[3].parse().unwrap();
    let s = SimulationSettings {
        mesh_intervals: n,
        speed,
        tendon_stiffness_scale: vec![("soleus".into(), 0.5), ("gastroc".into(), 0.5)],
        specific_tension: 0.75e6,
        half_cycle: std::env::var("HALF").is_ok(),
        final_time_bounds: std::env::var("TF_BOUNDS")
            .map(|v| {
                let (a, b) = v.split_once(',').unwrap();
                [a.parse().unwrap(), b.parse().unwrap()]
            })
            .unwrap_or([0.1, 2.0]),
        contact: predgait_ocp::setup::ContactOverride {
            stiffness: std::env::var("CONTACT_K").ok().map(|v| v.parse().unwrap()),
            viscous_friction: std::env::var("CONTACT_UV").ok().map(|v| v.parse().unwrap()),
            ..Default::default()
        },
        guess_final_time: std::env::var("GUESS_TF").ok().map(|v| v.parse().unwrap()),
        ..Default::default()
    };
    let t0 = std::time::Instant::now();
    let guess = match a.get(4) {
        Some(p) if p != "-" => Guess::Motion(predgait_osim::read_storage(std::path::Path::new(p)).unwrap(), p.clone()),
        Some(_) => Guess::QuasiRandom,
        None => Guess::QuasiRandom,
    };
    let mut nlp = build_with_guess(model, &s, &guess).unwrap();
    println!(
        "setup {:.2} s: {} variables, {} constraints, {} colors",
        t0.elapsed().as_secs_f64(),
        nlp.n_variables(),
        nlp.n_constraints(),
        nlp.sparsity.n_colors
    );
    let mut start = nlp.guess.clone();
    // Mesh continuation: REFINE_FROM=N0 solves on N0 intervals first and
    // starts this problem from that solution.
    if let Ok(n0) = std::env::var("REFINE_FROM") {
        let s0 = SimulationSettings { mesh_intervals: n0.parse().unwrap(), ..s.clone() };
        let model0 = predgait_model::load_model(std::path::Path::new(&a[1])).unwrap();
        let mut coarse = build_with_guess(model0, &s0, &guess).unwrap();
        let g0 = coarse.guess.clone();
        let opts0 = predgait_ipopt::SolverOptions { max_iter: 3000, ..Default::default() };
        let r0 = solve(&mut coarse, g0, &opts0, |_| true).unwrap();
        println!("coarse ({n0} intervals): {} after {} iterations, {:.1} s", r0.status, r0.iterations, r0.seconds);
        start = predgait_ocp::setup::interpolated_guess(&coarse, &r0.x, &nlp);
    }
    let start_copy = start.clone();
    println!("cost terms at the start: {:?}", predgait_ocp::results::cost_terms(&nlp, &start));
    let mut opts = predgait_ipopt::SolverOptions { max_iter: a.get(5).map(|v| v.parse().unwrap()).unwrap_or(1000), ..Default::default() };
    // Extra IPOPT options for experiments: IPOPT_EXTRA="name=value,name=value".
    if let Ok(extra) = std::env::var("IPOPT_EXTRA") {
        for kv in extra.split(',').filter(|s| !s.is_empty()) {
            let (k, v) = kv.split_once('=').unwrap();
            let val = if let Ok(i) = v.parse::<i32>() {
                predgait_ipopt::OptionValue::Int(i)
            } else if let Ok(f) = v.parse::<f64>() {
                predgait_ipopt::OptionValue::Num(f)
            } else {
                predgait_ipopt::OptionValue::Str(v.to_string())
            };
            opts.extra.push((k.to_string(), val));
        }
    }
    let r = solve(&mut nlp, start, &opts, |it| {
        if it.iter % 10 == 0 {
            println!("{:5} {:14.6e} {:10.2e} {:10.2e} {:8.1e} {:7.1}s", it.iter, it.objective, it.inf_pr, it.inf_du, it.mu, it.elapsed);
        }
        true
    })
    .unwrap();
    // The most violated constraints at the returned point.
    let mut g = vec![0.0; nlp.n_constraints()];
    nlp.constraints(&r.x, &mut g);
    let (glo, ghi) = nlp.constraint_bounds();
    let sg = nlp.constraint_scales();
    let mut viol: Vec<(f64, usize)> = (0..g.len()).map(|i| (((glo[i] - g[i]).max(g[i] - ghi[i]).max(0.0)) / sg[i], i)).collect();
    viol.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (v, i) in viol.iter().take(8).filter(|(v, _)| *v > 1e-6) {
        println!("  violation {v:.3e}: {}", nlp.describe_row(*i));
    }
    // Where the dual infeasibility sits (IPOPT's scaled problem):
    // grad f + J^T lambda - z_L + z_U per variable.
    {
        let y: Vec<f64> = r.x.iter().zip(&nlp.scale).map(|(x, s)| x / s).collect();
        let mut p = predgait_ocp::solve::ScaledNlp::new(&mut nlp, start_copy.clone());
        use predgait_ipopt::Nlp;
        let mut grad = vec![0.0; y.len()];
        p.gradient(&y, &mut grad);
        let st = p.jacobian_structure();
        let mut vals = vec![0.0; st.len()];
        p.jacobian_values(&y, &mut vals);
        let mut res = grad.clone();
        for (k, &(row, col)) in st.iter().enumerate() {
            res[col] += vals[k] * r.lambda[row];
        }
        for i in 0..res.len() {
            res[i] += -r.z_lower[i] + r.z_upper[i];
        }
        let mut idx: Vec<usize> = (0..res.len()).collect();
        idx.sort_by(|a, b| res[*b].abs().total_cmp(&res[*a].abs()));
        let lmax = r.lambda.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        println!("dual residual (scaled): max |lambda| {lmax:.3e}");
        for &i in idx.iter().take(12) {
            println!(
                "  {:.3e} at {} (grad {:.3e}, zL {:.2e}, zU {:.2e})",
                res[i],
                nlp.describe_variable(i),
                grad[i],
                r.z_lower[i],
                r.z_upper[i]
            );
        }
    }
    println!(
        "{} after {} iterations, objective {:.6}, {:.1} s ({:.1} s evaluating), tf {:.4}",
        r.status,
        r.iterations,
        r.objective,
        r.seconds,
        r.eval_seconds,
        r.x[nlp.final_time()]
    );
}
