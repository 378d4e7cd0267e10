//! The clinics' exam sheet is read with tolerant names and strict values;
//! weakness factors follow the seed's table.
use predgait_personalize::*;
use std::path::PathBuf;

fn tmp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("predgait-exam-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn bcn_cp1_sheet() {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/cp/BCN_CP1/CE_BCN_CP1.xlsx");
    if !p.exists() {
        println!("SKIP BCN_CP1 exam: {} absent", p.display());
        return;
    }
    let e = read_exam(&p).unwrap();
    // Spelling variants resolve to one canonical name.
    assert_eq!(e.value("strength_Hpext_R"), Some(4.0));
    assert!(e.fields.contains_key("prom_poplbi_r"), "p_ROM_Poplbi_R");
    assert!(e.fields.contains_key("prom_ankledf0_l"), "pROM_Ankledf 0_L");
    let muscles = ["hamstrings_r", "glut_max_r", "iliopsoas_r", "soleus_r", "gastroc_l", "tib_ant_l", "vasti_r"];
    let w = weakness_factors(&e, &muscles, &seed_muscle_groups());
    assert_eq!(w.len(), muscles.len());
    for x in &w {
        if let Some(s) = x.score {
            let pf = x.group == "ankle plantar flexors";
            assert_eq!(x.factor, mmt_scale_factor(s as u8, pf).unwrap(), "{x:?}");
        }
    }
    println!("{:#?}", w);
}

#[test]
fn constructed_exam_known_answers() {
    let p = tmp(
        "exam.csv",
        "strength_Hpext_R,5\nstrength_Hpfl_L,3\nStrength_AnklePF_R,3\nstrength_Anklepf_L,0\nstrength_Knext_R,\npROM_Poplbi_R,-45\nselective_Knfl_L,2\nnotes,walks with orthoses\n",
    );
    let e = read_exam(&p).unwrap();
    let w = weakness_factors(
        &e,
        &["glut_max1_r", "iliacus_l", "soleus_r", "med_gas_l", "vas_lat_r", "tib_ant_r", "unknown_r"],
        &seed_muscle_groups(),
    );
    let f = |m: &str| w.iter().find(|x| x.muscle == m).unwrap().factor;
    assert_eq!(f("glut_max1_r"), 0.7);
    assert_eq!(f("iliacus_l"), 0.3);
    assert_eq!(f("soleus_r"), 0.2, "plantar flexors one step lower");
    assert_eq!(f("med_gas_l"), 0.05, "lowest factor");
    assert_eq!(f("vas_lat_r"), 1.0, "empty cell: not personalized");
    assert_eq!(f("tib_ant_r"), 1.0, "absent field: not personalized");
    assert!(w.iter().all(|x| x.muscle != "unknown_r"));
    assert_eq!(e.not_measured(), vec!["strength_Knext_R"]);
    assert_eq!(e.value("prom_poplbi_r"), Some(-45.0));
    // Horizontal layout and TOML give the same values.
    let h = read_exam(&tmp("h.csv", "strength_Hpext_R,strength_Hpfl_L\n5,3\n")).unwrap();
    assert_eq!(h.value("strength_hpfl_l"), Some(3.0));
    let t = read_exam(&tmp("e.toml", "[exam]\nstrength_Hpext_R = 5\npROM_Ankledf90_L = 10.5\n")).unwrap();
    assert_eq!(t.value("prom_ankledf90_l"), Some(10.5));
    for (k, s) in [(5u8, [0.7, 0.5]), (4, [0.5, 0.3]), (3, [0.3, 0.2]), (2, [0.2, 0.1]), (1, [0.1, 0.05]), (0, [0.05, 0.05])] {
        assert_eq!(mmt_scale_factor(k, false), Some(s[0]));
        assert_eq!(mmt_scale_factor(k, true), Some(s[1]));
    }
    assert_eq!(mmt_scale_factor(6, false), None);
}

#[test]
fn malformed_exams_name_the_field() {
    for (text, words) in [
        ("strength_Hpext_R,7\n", vec!["strength_Hpext_R", "[0, 5]", "7"]),
        ("strength_Hpext_R,3.5\n", vec!["strength_Hpext_R", "integer"]),
        ("pROM_Poplbi_R,400\n", vec!["pROM_Poplbi_R", "400"]),
        ("strength_Knfl_L,weak\n", vec!["strength_Knfl_L", "expected a number", "weak"]),
        ("selective_Hpfl_R,3\n", vec!["selective_Hpfl_R", "[0, 2]"]),
        ("duncan_ely_R,1.5\n", vec!["duncan_ely_R", "integer"]),
        ("strength_Hpext_R,4\nStrength_HpExt_R,5\n", vec!["given twice"]),
        ("name,value\nfoo,1\n", vec!["no exam fields"]),
    ] {
        let p = tmp("bad.csv", text);
        let e = read_exam(&p).unwrap_err().to_string();
        assert!(e.contains("bad.csv"), "{e}");
        for w in words {
            assert!(e.contains(w), "'{e}' lacks '{w}'");
        }
    }
    let e = read_exam(&tmp("x.json", "{}")).unwrap_err().to_string();
    assert!(e.contains("unsupported exam format"), "{e}");
    let e = read_exam(&tmp("broken.xlsx", "not a zip")).unwrap_err().to_string();
    assert!(e.contains("broken.xlsx") && e.contains("cannot read workbook"), "{e}");
}

/// "none" grades the plantarflexion deficit (0) while it marks any other
/// field as not measured.
#[test]
fn graded_none_for_the_plantarflexion_deficit() {
    let p = tmp("pf_none.csv", "PF_deficit_R,none\nPF_deficit_L,severe\nstrength_Hpext_R,none\n");
    let e = read_exam(&p).unwrap();
    assert_eq!(e.value("PF_deficit_R"), Some(0.0));
    assert_eq!(e.value("PF_deficit_L"), Some(2.0));
    assert_eq!(e.value("strength_Hpext_R"), None);
}
