//! Development aid: rows and columns of the point-Jacobian pattern with the most entries.
//! `cargo run --release -p predgait-ocp --example pattern_stats -- MODEL.osim`
use predgait_ocp::setup::{build, SimulationSettings};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let model = predgait_model::load_model(std::path::Path::new(&a[1])).unwrap();
    let nlp = build(model, &SimulationSettings { mesh_intervals: 2, ..Default::default() }).unwrap();
    let sp = &nlp.sparsity;
    let mut rows = vec![0usize; sp.n_out];
    let mut cols = vec![0usize; sp.n_in];
    for &(r, j) in &sp.nonzeros {
        rows[r] += 1;
        cols[j] += 1;
    }
    println!("inputs {} outputs {} nonzeros {} colors {}", sp.n_in, sp.n_out, sp.nonzeros.len(), sp.n_colors);
    let mut order: Vec<usize> = (0..sp.n_out).collect();
    order.sort_by_key(|&r| std::cmp::Reverse(rows[r]));
    for &r in order.iter().take(12) {
        let l = nlp.layout;
        let what = if r < l.n_constraints() {
            nlp.describe_row(r)
        } else if r < l.out_tp(0) {
            format!("metabolic rate of muscle {}", r - l.out_edot(0))
        } else {
            format!("limit torque of coordinate {}", r - l.out_tp(0))
        };
        println!("row {r} ({what}): {} entries", rows[r]);
    }
}
