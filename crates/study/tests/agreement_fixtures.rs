//! Agreement metrics and measured gait cycles against numpy / scipy
//! (fixtures/agreement/agreement_cases.json from scripts/fixtures/make_agreement_fixtures.py).

use predgait_study::agreement::{pearson_r, quantile, rmsd, MedianIqr};
use predgait_study::dofs::Side;
use predgait_study::gait_cycle::{measured_gait, TrialEvents};
use serde_json::Value;
use std::path::PathBuf;

fn fixture() -> Value {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/agreement/agreement_cases.json");
    serde_json::from_str(&std::fs::read_to_string(&p).expect("agreement fixture")).expect("fixture JSON")
}

fn vec(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

#[test]
fn rmsd_and_pearson_match_numpy_scipy() {
    let f = fixture();
    let mut worst = (0.0f64, 0.0f64);
    for c in f["curves"].as_array().unwrap() {
        let (a, b) = (vec(&c["a"]), vec(&c["b"]));
        let e_rmsd = rel(rmsd(&a, &b), c["rmsd"].as_f64().unwrap());
        let e_r = (pearson_r(&a, &b).unwrap() - c["r"].as_f64().unwrap()).abs();
        worst = (worst.0.max(e_rmsd), worst.1.max(e_r));
    }
    println!("RMSD max rel. error {:.1e}, r max abs. error {:.1e} vs numpy/scipy", worst.0, worst.1);
    assert!(worst.0 < 1e-13 && worst.1 < 1e-13, "{worst:?}");
}

#[test]
fn quartiles_match_numpy_percentile() {
    for c in fixture()["quantiles"].as_array().unwrap() {
        let v = vec(&c["values"]);
        let m = MedianIqr::of(&v).unwrap();
        for (got, key) in [(m.q1, "q1"), (m.median, "median"), (m.q3, "q3")] {
            assert!(rel(got, c[key].as_f64().unwrap()) < 1e-14, "{key} of {v:?}: {got} vs {}", c[key]);
        }
    }
    assert_eq!(quantile(&[], 0.5), None);
}

#[test]
fn gait_cycles_match_numpy_interp() {
    let f = fixture();
    let t = &f["trial"];
    let dir = std::env::temp_dir().join(format!("predgait-agreement-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mot = dir.join("trial_IK.mot");
    std::fs::write(&mot, t["mot"].as_str().unwrap()).unwrap();
    let te = TrialEvents::typed(mot, vec(&t["events"]["left"]), vec(&t["events"]["right"]));
    let g = measured_gait(&[te], None, "fixture").unwrap();
    let mut worst = 0.0f64;
    let mut checked = 0;
    for (key, e) in t["expected"].as_object().unwrap() {
        let (dof, side) = key.split_once('/').unwrap();
        let side = if side == "left" { Side::Left } else { Side::Right };
        let dof = predgait_study::dofs::dof(dof).unwrap().key;
        let strides = &g.strides[&(dof, side)];
        let want: Vec<Vec<f64>> = e["strides"].as_array().unwrap().iter().map(vec).collect();
        assert_eq!(strides.len(), want.len(), "{key}: number of strides");
        let c = &g.curves[&(dof, side)];
        for (got, w) in strides.iter().zip(&want).flat_map(|(s, w)| s.iter().zip(w)) {
            worst = worst.max((got - w).abs());
        }
        for (got, w) in c.mean.iter().zip(vec(&e["mean"])).chain(c.sd.as_ref().unwrap().iter().zip(vec(&e["sd"]))) {
            worst = worst.max((got - w).abs());
        }
        checked += 1;
    }
    std::fs::remove_dir_all(&dir).ok();
    println!("gait cycles: {checked} DOF-sides, max abs. error {worst:.1e}° vs numpy.interp / mean / std(ddof=1)");
    assert_eq!(checked, 6);
    assert!(worst < 1e-10, "{worst}");
}
