//! Constraints on fixed variables only are not handed to IPOPT: with the
//! default model's locked lumbar coordinate, exactly its collocation defects
//! and periodicity rows are constant, and they hold.
use predgait_ocp::setup::{build, SimulationSettings};
use predgait_ocp::solve::ScaledNlp;
use std::path::PathBuf;

#[test]
fn locked_coordinate_rows_are_left_out() {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim");
    let model = predgait_model::load_model(&p).unwrap();
    let locked: Vec<String> = model.coordinates.iter().filter(|c| c.locked).map(|c| c.name.clone()).collect();
    assert_eq!(locked, ["lumbar_extension"]);
    let mesh = 3;
    let mut nlp = build(model, &SimulationSettings { mesh_intervals: mesh, half_cycle: true, speed: 1.2, ..Default::default() }).unwrap();
    let start = nlp.guess.clone();
    let mut p = ScaledNlp::new(&mut nlp, start);
    assert!(p.violated_constant_rows().is_empty());
    let rows = p.constant_rows();
    let names: Vec<String> = rows.iter().map(|&r| p.nlp.describe_row(r)).collect();
    // q and q̇ defects at the 3 collocation points of every interval, and
    // the two periodicity rows.
    assert_eq!(rows.len(), 2 * 3 * mesh + 2, "{names:#?}");
    for n in &names {
        assert!(n.contains("lumbar_extension") && (n.contains("defect") || n.contains("periodicity")), "{n}");
    }
    assert_eq!(predgait_ipopt::Nlp::m(&p) + rows.len(), p.nlp.n_constraints());
}
