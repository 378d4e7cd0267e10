//! The muscle-name tables cover the gait2392/PredSim 92-muscle family and the
//! 2D gait1018/BCN models; a 3D model runs through the whole pipeline.
use predgait_personalize::contracture::{ContractureMuscles, FitStatus};
use predgait_personalize::osim_edit::OsimText;
use predgait_personalize::torque::{posture_q, ParamSet, PostureGeometry};
use predgait_personalize::*;
use std::path::PathBuf;

/// gait2392 / Falisse 2022 / D'Hondt 2024 muscle stems (one side).
const FAMILY_92: &[&str] = &[
    "glut_med1",
    "glut_med2",
    "glut_med3",
    "glut_min1",
    "glut_min2",
    "glut_min3",
    "semimem",
    "semiten",
    "bifemlh",
    "bifemsh",
    "sar",
    "add_long",
    "add_brev",
    "add_mag1",
    "add_mag2",
    "add_mag3",
    "tfl",
    "pect",
    "grac",
    "glut_max1",
    "glut_max2",
    "glut_max3",
    "iliacus",
    "psoas",
    "quad_fem",
    "gem",
    "peri",
    "rect_fem",
    "vas_med",
    "vas_int",
    "vas_lat",
    "med_gas",
    "lat_gas",
    "soleus",
    "tib_post",
    "flex_dig",
    "flex_hal",
    "tib_ant",
    "per_brev",
    "per_long",
    "per_tert",
    "ext_dig",
    "ext_hal",
    "ercspn",
    "intobl",
    "extobl",
];
/// Not in any of the seed's groups: quadratus femoris and gemellus (removed
/// in the seed's model) and the trunk muscles.
const UNGROUPED: &[&str] = &["quad_fem", "gem", "ercspn", "intobl", "extobl"];
const BCN_2D: &[&str] = &["hamstrings", "bifemsh", "glut_max", "iliopsoas", "rect_fem", "vasti", "gastroc", "soleus", "tib_ant"];

fn group_of(stem: &str) -> Vec<String> {
    seed_muscle_groups().into_iter().filter(|g| g.muscles.iter().any(|m| m == stem)).map(|g| g.name).collect()
}

#[test]
fn every_muscle_has_one_seed_group() {
    for &m in FAMILY_92.iter().chain(BCN_2D) {
        let g = group_of(m);
        if UNGROUPED.contains(&m) {
            assert!(g.is_empty(), "{m}");
        } else {
            assert_eq!(g.len(), 1, "{m}: {g:?}");
        }
    }
    // The seed's grouping (hip extensors: gluteus maximus and biceps femoris long head, ...).
    for (m, g) in [
        ("bifemlh", "hip extensors"),
        ("glut_max2", "hip extensors"),
        ("semiten", "knee flexors"),
        ("bifemsh", "knee flexors"),
        ("hamstrings", "knee flexors"),
        ("peri", "hip abductors"),
        ("pect", "hip adductors"),
        ("psoas", "hip flexors"),
        ("vasti", "knee extensors"),
        ("lat_gas", "ankle plantar flexors"),
        ("ext_hal", "ankle dorsiflexors"),
        ("per_tert", "ankle evertors"),
        ("tib_post", "ankle invertors"),
    ] {
        assert_eq!(group_of(m), vec![g], "{m}");
    }
    // Contracture rules name muscles of the same tables.
    let c = ContractureMuscles::default();
    for m in c.soleus.iter().chain(&c.gastrocnemii).chain(&c.knee_flexors).chain(&c.rectus_femoris).chain(&c.iliopsoas) {
        assert!(FAMILY_92.contains(&m.as_str()) || BCN_2D.contains(&m.as_str()), "{m}");
    }
}

#[test]
fn overridden_tables_from_toml() {
    let dir = std::env::temp_dir().join(format!("predgait-tables-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("e.csv");
    std::fs::write(&p, "strength_Knfl_R,2\n").unwrap();
    let exam = read_exam(&p).unwrap();
    let t = dir.join("t.toml");
    std::fs::write(
        &t,
        "[[muscle_group]]\nname = \"knee flexors\"\nexam_fields = [\"strength_Knfl\"]\nmuscles = [\"my_hamstring\"]\n\n[contracture_muscles]\nsoleus = [\"my_soleus\"]\n",
    )
    .unwrap();
    let (groups, cm) = read_tables(&t, seed_muscle_groups(), ContractureMuscles::default()).unwrap();
    let w = weakness_factors(&exam, &["my_hamstring_r", "semimem_r"], &groups);
    assert_eq!(w.len(), 1, "the table replaces the seed's");
    assert_eq!((w[0].muscle.as_str(), w[0].factor), ("my_hamstring_r", 0.2));
    assert_eq!(cm.soleus, ["my_soleus"]);
    assert_eq!(cm.gastrocnemii, ContractureMuscles::default().gastrocnemii, "lists not given stay");
    for (text, words) in [
        (
            "[[muscle_group]]\nname = \"toe flexors\"\nexam_fields = [\"a\"]\nmuscles = [\"b\"]\n",
            vec!["muscle_group[0].name", "unknown group"],
        ),
        ("[[muscle_group]]\nname = \"knee flexors\"\nexam_fields = [\"a\"]\n", vec!["muscle_group[0].muscles", "array of strings"]),
        ("[[muscle_group]]\nname = \"knee flexors\"\nexam_fields = []\nmuscles = [\"b\"]\n", vec!["muscle_group[0].exam_fields", "empty"]),
        (
            "[[muscle_group]]\nname = \"knee flexors\"\nexam_fields = [\"a\"]\nmuscles = [\"b\"]\nside = 1\n",
            vec!["muscle_group[0].side", "unknown key"],
        ),
        ("[contracture_muscles]\nhamstring = [\"x\"]\n", vec!["contracture_muscles.hamstring", "unknown key"]),
        ("[other]\n", vec!["other", "unknown table"]),
    ] {
        std::fs::write(&t, text).unwrap();
        let e = read_tables(&t, seed_muscle_groups(), ContractureMuscles::default()).unwrap_err().to_string();
        assert!(e.contains("t.toml"), "{e}");
        for w in words {
            assert!(e.contains(w), "'{w}' not in {e}");
        }
    }
}

#[test]
fn dhondt_3d_model_through_the_pipeline() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let model = root.join("../shared/models/predsim/DHondt_et_al_2024_3seg.osim");
    if !model.exists() {
        println!("SKIP dhondt_3d_model_through_the_pipeline: {} absent", model.display());
        return;
    }
    let dir = std::env::temp_dir().join(format!("predgait-dh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("p.toml");
    let exam = root.join("fixtures/personalize/exam.toml");
    std::fs::write(
        &p,
        format!("[participant]\nid = \"DH\"\nmodel = \"{}\"\nspeed = 1.2\nexam = \"{}\"\n", model.display(), exam.display()),
    )
    .unwrap();
    let pz = personalize(&read_participant(&p).unwrap(), &Options::default()).unwrap();
    assert_eq!(pz.gen.muscles.len(), 92);
    assert_eq!(pz.weakness.len(), 92 - 2 * UNGROUPED.len());
    let c = pz.variants.iter().find(|v| v.name == "C").unwrap();
    let m = predgait_model::Model::from_osim(&predgait_osim::parse_osim(&c.osim.render(), "C.osim").unwrap()).unwrap();
    let mut params = ParamSet::of_model(&m);
    params.limits = c.params.limits.clone();
    let mut n = 0;
    for f in pz.contractures_gen.fits.iter().filter(|f| f.status == FitStatus::Fitted) {
        let pg = PostureGeometry::new(&m, posture_q(&m, &f.posture).unwrap());
        let t = pg.net_torque(&m, &params, m.coordinate(&f.coordinate).unwrap(), 0.01).unwrap();
        assert!((t - f.target).abs() < 1e-9, "{}: {t}", f.rule);
        n += 1;
    }
    assert!(n >= 4, "{n} fits");
    // All knee flexors of a side share one scale (seed).
    let kf: Vec<f64> = ["bifemlh_r", "semimem_r", "semiten_r", "grac_r", "sar_r"]
        .iter()
        .map(|x| pz.contractures_gen.lopt_scale[pz.gen.muscle(x).unwrap()])
        .collect();
    assert!(kf.iter().all(|s| *s == kf[0] && *s < 1.0), "{kf:?}");
    // Only the changed values differ from the source text.
    let src = OsimText::read(&model).unwrap();
    assert_eq!(src.text.lines().count(), c.osim.render().lines().count());
}
