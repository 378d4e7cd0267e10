//! The eight models on BCN_CP1 (../shared, skipped when absent): against
//! OpenSim 4.6 (fixtures/personalize/opensim_torques.json from
//! scripts/fixtures/make_personalize_fixtures.py), known answers of the
//! constructed exam (fixtures/personalize/exam.toml), the real exam sheet, and
//! OpenSim loading the written files (scripts/check_personalized_models.py).
use predgait_model::Model;
use predgait_personalize::contracture::{FitStatus, TARGET_TORQUE};
use predgait_personalize::deformity::max_group_torque;
use predgait_personalize::osim_edit::OsimText;
use predgait_personalize::torque::{posture_q, ParamSet, PostureGeometry};
use predgait_personalize::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn bcn_model(test: &str) -> Option<PathBuf> {
    let p = root().join("../shared/models/cp/BCN_CP1_PredSim.osim");
    if p.exists() {
        Some(p)
    } else {
        println!("SKIP {test}: {} absent", p.display());
        None
    }
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("predgait-pers-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The synthetic GEO stand-in of fixtures/personalize/geo_recipe.json.
fn make_geo(model: &Path, dst: &Path) {
    let recipe: Value =
        serde_json::from_str(&std::fs::read_to_string(root().join("fixtures/personalize/geo_recipe.json")).unwrap()).unwrap();
    let mut t = OsimText::read(model).unwrap();
    for (name, off) in recipe["offsets"].as_object().unwrap() {
        let loc = t.get_numbers(name, &["location"]).unwrap();
        let new: Vec<f64> = loc.iter().zip(off.as_array().unwrap()).map(|(x, d)| x + d.as_f64().unwrap()).collect();
        t.set_numbers(name, &["location"], &new).unwrap();
    }
    std::fs::write(dst, t.render()).unwrap();
}

/// The participant of the OpenSim fixture: constructed exam, mass 64.7 kg, synthetic GEO.
fn fixture_participant(model: &Path, with_geo: bool, dir: &Path) -> Participant {
    let geo = dir.join("GEO.osim");
    make_geo(model, &geo);
    let exam = root().join("fixtures/personalize/exam.toml");
    let geo_line = if with_geo { format!("geo_model = \"{}\"\n", geo.display()) } else { String::new() };
    let p = dir.join("participant.toml");
    std::fs::write(
        &p,
        format!(
            "[participant]\nid = \"FIX\"\nmodel = \"{}\"\n{geo_line}mass = 64.7\nspeed = 1.124\nexam = \"{}\"\n",
            model.display(),
            exam.display()
        ),
    )
    .unwrap();
    read_participant(&p).unwrap()
}

fn load_text(text: &OsimText) -> Model {
    Model::from_osim(&predgait_osim::parse_osim(&text.render(), &text.file).unwrap()).unwrap()
}

/// The written model of a variant with the variant's limit torques.
fn written(v: &Variant) -> (Model, ParamSet) {
    let m = load_text(&v.osim);
    let mut p = ParamSet::of_model(&m);
    p.limits = v.params.limits.clone();
    (m, p)
}

fn variant<'a>(pz: &'a Personalization, name: &str) -> &'a Variant {
    pz.variants.iter().find(|v| v.name == name).unwrap()
}

#[test]
fn opensim_torques_at_the_exam_postures() {
    let Some(model) = bcn_model("opensim_torques_at_the_exam_postures") else { return };
    let fx: Value =
        serde_json::from_str(&std::fs::read_to_string(root().join("fixtures/personalize/opensim_torques.json")).unwrap()).unwrap();
    let part = fixture_participant(&model, true, &tmp("fx"));
    let pz = personalize(&part, &Options::default()).unwrap();
    let (mut d_torque, mut d_force, mut d_arm, mut d_net, mut d_eq6): (f64, f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut n_fitted = 0;
    for (vname, fits) in [("C", &pz.contractures_gen.fits), ("CG", &pz.contractures_geo.fits)] {
        let (m, p) = written(variant(&pz, vname));
        let fxv = &fx["variants"][vname];
        assert_eq!(fxv["fits"].as_array().unwrap().len(), fits.len(), "{vname}: same rules triggered");
        for ff in fxv["fits"].as_array().unwrap() {
            let rule = ff["rule"].as_str().unwrap();
            let coord = ff["coordinate"].as_str().unwrap();
            let f = fits.iter().find(|f| f.rule == rule && f.coordinate == coord).unwrap_or_else(|| panic!("{vname} {rule} {coord}"));
            // Same posture (the iliopsoas angle is eq. 6 with OpenSim's moment arms).
            let posture = ff["posture"].as_object().unwrap();
            assert_eq!(posture.len(), f.posture.len());
            for (name, val) in &f.posture {
                let d = (posture[name].as_f64().unwrap() - val).abs();
                if rule == "iliopsoas" {
                    d_eq6 = d_eq6.max(d);
                } else {
                    assert_eq!(d, 0.0, "{name}");
                }
            }
            let pg = PostureGeometry::new(&m, posture_q(&m, &f.posture).unwrap());
            let c = m.coordinate(coord).unwrap();
            let all: Vec<usize> = (0..m.muscles.len()).collect();
            let ours = pg.muscle_torque(&m, &p, &all, c, 0.01).unwrap();
            let theirs = ff["muscle_torque"].as_f64().unwrap();
            d_torque = d_torque.max((ours - theirs).abs());
            for (name, mr) in ff["muscles"].as_object().unwrap() {
                let k = m.muscle(name).unwrap();
                d_arm = d_arm.max((pg.moment_arm(k, c) - mr["moment_arm"].as_f64().unwrap()).abs());
                d_force = d_force.max((pg.tendon_force(&m, &p.muscles[k], k, 0.01).unwrap() - mr["tendon_force"].as_f64().unwrap()).abs());
            }
            // Net torque = OpenSim's muscle torque + the PredSim limit torque.
            let net = theirs + p.limits[c].map(|l| l.elastic(pg.q[c])).unwrap_or(0.0);
            match f.status {
                FitStatus::Fitted => {
                    n_fitted += 1;
                    d_net = d_net.max((net - f.target).abs());
                }
                FitStatus::AlreadyAtTarget => assert!(net * f.target.signum() > TARGET_TORQUE, "{vname} {rule}: {net}"),
                FitStatus::BoundReached => panic!("{vname} {rule}: bound reached"),
            }
        }
    }
    println!(
        "OpenSim vs predgait: muscle torque {d_torque:.2e} N·m, tendon force {d_force:.2e} N, moment arm {d_arm:.2e} m, \
         eq. 6 angle {d_eq6:.2e} rad; |net − 15| over {n_fitted} fits {d_net:.2e} N·m"
    );
    assert!(n_fitted >= 5);
    assert!(d_torque < 1e-7 && d_force < 1e-6 && d_arm < 1e-12 && d_eq6 < 1e-12 && d_net < 1e-7);
    // Eq. 7: T_max per group at the MMT posture on GEN and GEO, and sf_geo.
    let mut d_tmax: f64 = 0.0;
    for key in ["GEN", "G"] {
        let (m, p) = written(variant(&pz, key));
        for (gk, t) in fx["variants"][key]["t_max"].as_object().unwrap() {
            let (gname, side) = gk.split_once('/').unwrap();
            let g = seed_muscle_groups().into_iter().find(|g| g.name == gname).unwrap();
            let ours = max_group_torque(&m, &p, &g, side).unwrap().unwrap();
            d_tmax = d_tmax.max((ours - t.as_f64().unwrap()).abs());
        }
    }
    let mut n_eq7 = 0;
    let wg = variant(&pz, "WG");
    let mut d_eq7: f64 = 0.0;
    for (k, w) in pz.weakness.iter().enumerate() {
        if w.factor == 1.0 {
            continue;
        }
        let side = &w.muscle[w.muscle.len() - 1..];
        let t = |key: &str| fx["variants"][key]["t_max"][format!("{}/{side}", w.group)].as_f64();
        if let (Some(a), Some(b)) = (t("GEN"), t("G")) {
            let expect = w.factor * a / b;
            d_eq7 = d_eq7.max((pz.weakness_geo[k].0 - expect).abs() / expect);
            assert_eq!(wg.params.muscles[pz.gen.muscle(&w.muscle).unwrap()].active_force_scale, pz.weakness_geo[k].0);
            n_eq7 += 1;
        }
    }
    println!("T_max difference {d_tmax:.2e} N·m (GEN and GEO, all groups); eq. 7 sf_geo on {n_eq7} muscles: relative {d_eq7:.2e}");
    // OpenSim's equilibrium bisection stops at an F̃ᵀ interval of 1e-10:
    // up to 5e-11·F_max·|r| ≈ 1e-8 N·m per muscle at full activation.
    assert!(d_tmax < 5e-8 && d_eq7 < 1e-8 && n_eq7 >= 10);
    // The synthetic GEO's moved hamstring insertion changes the knee-flexor T_max.
    let hk = pz.weakness.iter().position(|w| w.muscle == "hamstrings_r").unwrap();
    assert_ne!(pz.weakness_geo[hk].0, pz.weakness[hk].factor);
}

#[test]
fn constructed_exam_known_answers() {
    let Some(model) = bcn_model("constructed_exam_known_answers") else { return };
    let part = read_participant(&root().join("fixtures/personalize/participant.toml")).unwrap();
    let pz = personalize(&part, &Options::default()).unwrap();
    let src = predgait_model::load_model(&model).unwrap();
    let gen = &pz.gen;
    let mi = |n: &str| gen.muscle(n).unwrap();
    // Eq. 4 and mass scaling.
    let r = 64.7 / src.mass();
    assert!((gen.mass() - 64.7).abs() < 1e-12 * 64.7, "{}", gen.mass());
    for (a, b) in src.muscles.iter().zip(&gen.muscles) {
        assert!((b.max_isometric_force / a.max_isometric_force - r.powf(2.0 / 3.0)).abs() < 1e-14, "{}", a.name);
    }
    // W: the seed's factors per group (plantar flexors one step lower).
    let w = &variant(&pz, "W").params;
    for (m, f) in [
        ("hamstrings_l", 0.1),
        ("bifemsh_l", 0.1),
        ("soleus_r", 0.2),
        ("gastroc_r", 0.2),
        ("gastroc_l", 0.5),
        ("tib_ant_l", 0.05),
        ("tib_ant_r", 0.5),
        ("iliopsoas_l", 0.2),
        ("iliopsoas_r", 0.7),
        ("glut_max_l", 0.3),
        ("vasti_r", 0.3),
        ("rect_fem_r", 0.3),
        ("rect_fem_l", 0.5),
    ] {
        assert_eq!(w.muscles[mi(m)].active_force_scale, f, "{m}");
    }
    // C: Duncan-Ely, limit-torque onsets.
    let c = &variant(&pz, "C").params;
    let g = ParamSet::of_model(gen);
    assert_eq!(c.muscles[mi("rect_fem_l")].optimal_fiber_length, g.muscles[mi("rect_fem_l")].optimal_fiber_length * 0.9);
    assert_eq!(c.muscles[mi("rect_fem_r")].optimal_fiber_length, g.muscles[mi("rect_fem_r")].optimal_fiber_length);
    let ci = |n: &str| gen.coordinate(n).unwrap();
    assert_eq!(c.limits[ci("knee_angle_l")].unwrap().upper, (-12f64).to_radians());
    assert_eq!(c.limits[ci("knee_angle_r")].unwrap().upper, 0.13, "PredSim default");
    assert_eq!(c.limits[ci("ankle_angle_r")].unwrap().lower, (-25f64).to_radians(), "'discrete'");
    assert_eq!(c.limits[ci("ankle_angle_l")].unwrap().lower, 0.0, "'severe'");
    // Every fitted contracture gives 15 N·m when re-evaluated on the written C model.
    let (m, p) = written(variant(&pz, "C"));
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for f in pz.contractures_gen.fits.iter().filter(|f| f.status == FitStatus::Fitted) {
        let pg = PostureGeometry::new(&m, posture_q(&m, &f.posture).unwrap());
        let t = pg.net_torque(&m, &p, m.coordinate(&f.coordinate).unwrap(), 0.01).unwrap();
        worst = worst.max((t - f.target).abs());
        assert!(f.scale < 1.0 && f.scale > 0.25);
        n += 1;
    }
    println!("re-evaluated contracture torques ({n} fits): max |τ − target| = {worst:.2e} N·m");
    assert!(worst < 1e-9 && n >= 4);
    // No geo_model: the G variants are the GEN-geometry ones.
    for (a, b) in [("G", "GEN"), ("WG", "W"), ("CG", "C"), ("WCG", "WC")] {
        assert_eq!(variant(&pz, a).params, variant(&pz, b).params, "{a} = {b}");
        assert_eq!(variant(&pz, a).osim.render(), variant(&pz, b).osim.render());
        assert!(!variant(&pz, a).geo);
    }
    assert!(pz.notes.iter().any(|n| n.contains("no geo_model")));
    // JSON contract: every muscle of every model, and the changes.
    let j: serde_json::Value = serde_json::from_str(&pz.to_file().to_json()).unwrap();
    for v in VARIANTS {
        let mm = j["models"][v]["muscles"].as_object().unwrap();
        assert_eq!(mm.len(), gen.muscles.len());
        for x in mm.values() {
            let keys: Vec<&str> = x.as_object().unwrap().keys().map(String::as_str).collect();
            assert_eq!(keys, ["active_force_scale", "max_isometric_force", "optimal_fiber_length", "tendon_slack_length"]);
        }
        for x in j["models"][v]["coordinates"].as_object().unwrap().values() {
            assert_eq!(x.as_object().unwrap().len(), 2);
            assert!(x["limit_torque_lower_onset"].is_f64() && x["limit_torque_upper_onset"].is_f64());
        }
    }
    assert_eq!(j["models"]["WC"]["muscles"]["hamstrings_l"]["active_force_scale"], 0.1);
    let ch = j["changes"].as_array().unwrap();
    for x in ch {
        assert_eq!(x.as_object().unwrap().len(), 7);
    }
    let duncan = ch.iter().find(|x| x["model"] == "C" && x["target"] == "rect_fem_l").unwrap();
    assert_eq!(
        (duncan["parameter"].as_str(), duncan["exam_field"].as_str(), duncan["exam_value"].as_f64()),
        (Some("optimal_fiber_length"), Some("Duncan_Ely_L"), Some(1.0))
    );
    // In place: the written C file differs from the input only on lines of changed values.
    let a = std::fs::read_to_string(&model).unwrap();
    let b = variant(&pz, "C").osim.render();
    let (la, lb): (Vec<&str>, Vec<&str>) = (a.lines().collect(), b.lines().collect());
    assert_eq!(la.len(), lb.len());
    let differing: Vec<&str> = la.iter().zip(&lb).filter(|(x, y)| x != y).map(|(_, y)| *y).collect();
    assert_eq!(differing.len(), variant(&pz, "C").osim.n_edits());
    for l in differing {
        let tag = l.trim().trim_start_matches('<').split('>').next().unwrap();
        assert!(["mass", "inertia", "max_isometric_force", "optimal_fiber_length", "stiffness"].contains(&tag), "{l}");
    }
}

#[test]
fn bcn_cp1_real_exam() {
    let Some(model) = bcn_model("bcn_cp1_real_exam") else { return };
    let exam = root().join("../shared/data/cp/BCN_CP1/CE_BCN_CP1.xlsx");
    let dir = tmp("bcn");
    let p = dir.join("BCN_CP1.toml");
    std::fs::write(
        &p,
        format!("[participant]\nid = \"BCN_CP1\"\nmodel = \"{}\"\nspeed = 1.124\nexam = \"{}\"\n", model.display(), exam.display()),
    )
    .unwrap();
    let pz = personalize(&read_participant(&p).unwrap(), &Options::default()).unwrap();
    let out = dir.join("out");
    let files = pz.write(&out).unwrap();
    assert_eq!(files.len(), 10);
    for v in VARIANTS {
        assert!(out.join(format!("BCN_CP1_{v}.osim")).is_file());
    }
    // The sheet: popliteal −65° both sides, DF90 R 0°, DF0 R −5° → contractures; L DF within range.
    let rules: Vec<(&str, &str)> = pz.contractures_gen.fits.iter().map(|f| (f.rule, f.coordinate.as_str())).collect();
    assert_eq!(
        rules,
        [
            ("soleus", "ankle_angle_r"),
            ("gastrocnemii", "ankle_angle_r"),
            ("knee flexors", "knee_angle_r"),
            ("knee flexors", "knee_angle_l")
        ]
    );
    assert!(pz.contractures_gen.fits.iter().all(|f| f.status == FitStatus::Fitted && (f.torque - f.target).abs() < 1e-9));
    let w = |m: &str| pz.weakness.iter().find(|w| w.muscle == m).unwrap().factor;
    assert_eq!((w("gastroc_r"), w("soleus_l"), w("hamstrings_r"), w("iliopsoas_l"), w("tib_ant_r")), (0.3, 0.5, 0.5, 0.7, 0.5));
    let json: Value = serde_json::from_str(&std::fs::read_to_string(out.join("personalization.json")).unwrap()).unwrap();
    assert_eq!(json["models"].as_object().unwrap().len(), 8);
    assert_eq!(json["models"]["GEN"]["muscles"].as_object().unwrap().len(), 18);
    let table = std::fs::read_to_string(out.join("changes.md")).unwrap();
    assert!(table.contains("p_ROM_Poplbi_R = -65") && table.contains("strength_Anklepf_R = 4"));
    println!("{table}");
}

#[test]
fn opensim_loads_the_written_models() {
    let Some(model) = bcn_model("opensim_loads_the_written_models") else { return };
    let have = std::process::Command::new("python3").args(["-c", "import opensim"]).output().map(|o| o.status.success()).unwrap_or(false);
    if !have {
        println!("SKIP opensim_loads_the_written_models: python3 with the opensim module unavailable");
        return;
    }
    let dir = tmp("load");
    let pz = personalize(&fixture_participant(&model, true, &dir), &Options::default()).unwrap();
    let out = dir.join("out");
    pz.write(&out).unwrap();
    let o = std::process::Command::new("python3")
        .arg(root().join("scripts/check_personalized_models.py"))
        .arg(&out)
        .args(["--mass", "64.7"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    println!("{text}{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success() && text.trim_end().ends_with("OK"));
    assert_eq!(text.matches("loads; 54 muscle parameters equal").count(), 8);
}

#[test]
fn geo_model_must_match_gen() {
    let Some(model) = bcn_model("geo_model_must_match_gen") else { return };
    let dir = tmp("geobad");
    let mut part = fixture_participant(&model, true, &dir);
    let bad = dir.join("GEO_bad.osim");
    std::fs::write(&bad, std::fs::read_to_string(&model).unwrap().replace("name=\"soleus_l\"", "name=\"soleus2_l\"")).unwrap();
    part.geo_model = Some(bad.clone());
    let e = personalize(&part, &Options::default()).unwrap_err().to_string();
    assert!(e.contains("GEO_bad.osim") && e.contains("muscles"), "{e}");
}

#[test]
fn exam_errors_reach_the_caller() {
    let Some(model) = bcn_model("exam_errors_reach_the_caller") else { return };
    let dir = tmp("exambad");
    for (text, words) in [
        ("[exam]\npROM_Poplbi_R = -20\npROM_Popluni_R = 65\n", vec!["pROM_Popluni_R", "knee angle", "65"]),
        ("[exam]\npROM_Poplbi_R = 65\n", vec!["pROM_Poplbi_R", "knee angle", "65"]),
        ("[exam]\npROM_Knext_L = 20\n", vec!["pROM_Knext_L", "knee angle"]),
        ("[exam]\nstrength_Knfl_L = 7\n", vec!["strength_Knfl_L", "[0, 5]"]),
        ("[exam]\npROM_Anklepf_R = 40\n", vec!["pROM_Anklepf_R", "plantarflexion negative", "40"]),
        ("[exam]\nPF_deficit_L = \"mild\"\n", vec!["PF_deficit_L", "none, discrete or severe", "mild"]),
        ("[exam]\nDuncan_Ely_R = 3\n", vec!["Duncan_Ely_R", "[0, 2]"]),
        ("[exam]\npROM_Ankledf90_R = \"stiff\"\n", vec!["pROM_Ankledf90_R", "expected a number"]),
    ] {
        std::fs::write(dir.join("e.toml"), text).unwrap();
        let p = dir.join("p.toml");
        std::fs::write(&p, format!("[participant]\nid = \"E\"\nmodel = \"{}\"\nspeed = 1\nexam = \"e.toml\"\n", model.display())).unwrap();
        let e = personalize(&read_participant(&p).unwrap(), &Options::default()).unwrap_err().to_string();
        assert!(e.contains("e.toml"), "{e}");
        for w in words {
            assert!(e.contains(w), "'{w}' not in {e}");
        }
    }
}

#[test]
fn graded_plantarflexion_deficit() {
    let Some(model) = bcn_model("graded_plantarflexion_deficit") else { return };
    let dir = tmp("pfgrade");
    std::fs::write(dir.join("e.csv"), "PF_deficit_R,severe\nPF deficit_L,discrete\npROM_Anklepf_L,-50\n").unwrap();
    let p = dir.join("p.toml");
    std::fs::write(&p, format!("[participant]\nid = \"E\"\nmodel = \"{}\"\nspeed = 1\nexam = \"e.csv\"\n", model.display())).unwrap();
    let pz = personalize(&read_participant(&p).unwrap(), &Options::default()).unwrap();
    let c = &variant(&pz, "C").params;
    let ci = |n: &str| pz.gen.coordinate(n).unwrap();
    assert_eq!(c.limits[ci("ankle_angle_r")].unwrap().lower, 0.0);
    assert_eq!(c.limits[ci("ankle_angle_l")].unwrap().lower, (-25f64).to_radians(), "graded field wins over the angle");
    let ch = pz.changes.iter().find(|x| x.model == "C" && x.target == "ankle_angle_r").unwrap();
    assert_eq!((ch.exam_field.as_deref(), ch.exam_value), (Some("PF_deficit_R"), Some(2.0)));
}
