//! `solution.bin`: a primal–dual point written and read back bit for bit;
//! a file of another problem, a truncated file and a file of another kind
//! are errors naming the file and what differs.
use predgait_ocp::setup::{build, SimulationSettings};
use predgait_ocp::solution_file::{read, write, Multipliers, Solution};
use predgait_ocp::transcription::GaitNlp;
use std::path::PathBuf;

fn nlp(mesh: usize, half_cycle: bool) -> GaitNlp {
    let model =
        predgait_model::load_model(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim")).unwrap();
    build(model, &SimulationSettings { mesh_intervals: mesh, half_cycle, ..Default::default() }).unwrap()
}

/// Distinct values everywhere (negative, tiny, large) so that a swapped or
/// shifted array cannot pass.
fn solution(nlp: &GaitNlp) -> Solution {
    let (n, m) = (nlp.n_variables(), nlp.n_constraints());
    let v = |k: usize, salt: f64| (0..k).map(|i| ((i as f64 + salt) * 0.37).sin() * 10f64.powi((i % 7) as i32 - 3)).collect::<Vec<_>>();
    Solution {
        x: v(n, 0.1),
        multipliers: Multipliers { lambda: v(m, 0.2), z_lower: v(n, 0.3), z_upper: v(n, 0.4) },
        objective_scaling: 6.2e-3,
    }
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("predgait-solution-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn round_trip_is_exact() {
    let p = nlp(4, true);
    let s = solution(&p);
    let file = temp("round.bin");
    write(&file, &p, &s).unwrap();
    let back = read(&file, &p).unwrap();
    assert!(back.x.iter().zip(&s.x).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert_eq!(back, s);
}

#[test]
fn another_problem_is_refused() {
    let p = nlp(4, true);
    let file = temp("other.bin");
    write(&file, &p, &solution(&p)).unwrap();
    let err = read(&file, &nlp(5, true)).unwrap_err();
    assert!(err.contains("other.bin") && err.contains("mesh_intervals is 4 in the file, 5 in the problem"), "{err}");
    let err = read(&file, &nlp(4, false)).unwrap_err();
    assert!(err.contains("half_cycle is true in the file, false in the problem"), "{err}");
    // A model with other muscles: the first that differs is named.
    let mut q = nlp(4, true);
    q.dynamics.model.muscles[2].name = "renamed".into();
    let err = read(&file, &q).unwrap_err();
    assert!(err.contains("muscles[2]") && err.contains("renamed"), "{err}");
}

#[test]
fn damaged_files_are_refused() {
    let p = nlp(4, true);
    let file = temp("damaged.bin");
    write(&file, &p, &solution(&p)).unwrap();
    let bytes = std::fs::read(&file).unwrap();
    std::fs::write(&file, &bytes[..bytes.len() - 8]).unwrap();
    let err = read(&file, &p).unwrap_err();
    assert!(err.contains("damaged.bin") && err.contains("truncated"), "{err}");
    // A NaN among the values.
    let mut s = solution(&p);
    s.multipliers.z_upper[3] = f64::NAN;
    write(&file, &p, &s).unwrap();
    let err = read(&file, &p).unwrap_err();
    assert!(err.contains("z_upper[3] is not finite"), "{err}");
    std::fs::write(&file, "time\tpelvis_tx\n0\t0\n").unwrap();
    let err = read(&file, &p).unwrap_err();
    assert!(err.contains("damaged.bin") && err.contains("not a predgait solution file"), "{err}");
    std::fs::write(&file, "no newline").unwrap();
    assert!(read(&file, &p).unwrap_err().contains("not a predgait solution file"));
}
