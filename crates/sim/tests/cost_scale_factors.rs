//! The cost's subject scale factors (Van Den Bosch et al. 2025, eq. 2–3): s₁
//! multiplies the metabolic term and s₄ the passive-torque term, nothing
//! else. Set by hand in SIM.toml's [weights] or from personalization.json
//! (`simulate --personalization`); evaluated at one guess vector, no solve.
use predgait_ocp::results::cost_terms;
use predgait_ocp::setup::build;
use predgait_sim::config::read_config;
use predgait_sim::personalization::apply_personalization;
use std::path::{Path, PathBuf};

fn model() -> predgait_model::Model {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim");
    predgait_model::load_model(&p).expect("run scripts/fetch-models.sh")
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("predgait-cost-scale-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn s1_scales_the_metabolic_term_and_s4_the_passive_torques() {
    let dir = temp_dir("weights");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let base = "[simulation]\nmesh_intervals = 4\nspeed = 1.2\n";
    let (generic, _) = read_config(&write("generic.toml", base)).unwrap();
    let (s1, s4) = (1.4602, 2.2);
    let (scaled, _) = read_config(&write("scaled.toml", &format!("{base}[weights]\ns1 = {s1}\ns4 = {s4}\n"))).unwrap();
    assert_eq!((generic.weights.s1, generic.weights.s4), (1.0, 1.0));
    assert_eq!((scaled.weights.s1, scaled.weights.s4), (s1, s4));
    let mut a = build(model(), &generic).unwrap();
    let mut b = build(model(), &scaled).unwrap();
    let x = a.guess.clone();
    assert_eq!(b.guess, x, "the guess does not depend on the weights");
    let (ta, tb) = (cost_terms(&a, &x), cost_terms(&b, &x));
    assert!(ta["metabolic_energy"] > 0.0 && ta["passive_torques"] > 0.0, "{ta:?}");
    for (name, va) in &ta {
        let f = match name.as_str() {
            "metabolic_energy" => s1,
            "passive_torques" => s4,
            _ => 1.0,
        };
        let vb = tb[name];
        assert!((vb - f * va).abs() <= 1e-12 * va.abs().max(1e-300), "{name}: {vb} against {f} × {va}");
    }
    // The objective is the sum of its terms in both problems.
    let (oa, ob) = (a.objective(&x), b.objective(&x));
    let sum = |t: &std::collections::BTreeMap<String, f64>| t.values().sum::<f64>();
    assert!((oa - sum(&ta)).abs() <= 1e-9 * oa, "{oa} against {}", sum(&ta));
    assert!((ob - sum(&tb)).abs() <= 1e-9 * ob, "{ob} against {}", sum(&tb));
    let expected = oa + (s1 - 1.0) * ta["metabolic_energy"] + (s4 - 1.0) * ta["passive_torques"];
    assert!((ob - expected).abs() <= 1e-9 * ob, "{ob} against {expected}");
    println!(
        "generic objective {oa:.6} (metabolic {:.6}, passive {:.6}); s1 = {s1}, s4 = {s4}: {ob:.6}",
        ta["metabolic_energy"], ta["passive_torques"]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn personalization_sets_the_scale_factors_and_refuses_bad_ones() {
    let dir = temp_dir("personalization");
    let file = dir.join("personalization.json");
    let json = |s1: &str| {
        format!(
            "{{\"models\": {{\"GEN\": {{}}}}, \"cost_scale_factors\": {{\"generic_height\": 1.7, \"generic_mass\": 62.0, \
             \"s1\": {s1}, \"s4\": 5.2, \"subject_height\": 1.4, \"subject_mass\": 31.0}}}}"
        )
    };
    std::fs::write(&file, json("2.9")).unwrap();
    let (mut s, _) = read_config(&{
        let p = dir.join("SIM.toml");
        std::fs::write(&p, "[weights]\ns1 = 0.5\n").unwrap();
        p
    })
    .unwrap();
    apply_personalization(&file, "GEN", &mut s).unwrap();
    assert_eq!((s.weights.s1, s.weights.s4), (2.9, 5.2));
    // A file without them (written before they were computed) leaves SIM.toml's.
    std::fs::write(&file, "{\"models\": {\"GEN\": {}}}").unwrap();
    let mut s = predgait_ocp::setup::SimulationSettings::default();
    s.weights.s1 = 0.5;
    apply_personalization(&file, "GEN", &mut s).unwrap();
    assert_eq!((s.weights.s1, s.weights.s4), (0.5, 1.0));
    std::fs::write(&file, json("-1.0")).unwrap();
    let e = apply_personalization(&file, "GEN", &mut s).unwrap_err().to_string();
    assert!(e.contains("personalization.json") && e.contains("cost_scale_factors.s1"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
