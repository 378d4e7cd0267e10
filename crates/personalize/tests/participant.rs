//! The participant file: contract fields, paths relative to the file, and
//! errors naming the file and field.
use predgait_personalize::read_participant;
use std::path::PathBuf;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("predgait-participant-{}", std::process::id()));
    std::fs::create_dir_all(d.join("sub")).unwrap();
    std::fs::write(d.join("sub/m.osim"), "<OpenSimDocument/>").unwrap();
    std::fs::write(d.join("sub/exam.csv"), "strength_Hpext_R,4\n").unwrap();
    std::fs::write(d.join("sub/t1.mot"), "").unwrap();
    d
}

fn write(name: &str, text: &str) -> PathBuf {
    let p = dir().join("sub").join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn contract_fields_and_relative_paths() {
    let p = write(
        "ok.toml",
        "[participant]\nid = \"X1\"\nmodel = \"m.osim\"\nmass = 31\nheight = 1.4\nspeed = 1.124\nexam = \"exam.csv\"\ngait = [\"t1.mot\"]\n",
    );
    let part = read_participant(&p).unwrap();
    assert_eq!(part.id, "X1");
    assert_eq!(part.model, dir().join("sub/m.osim"));
    assert_eq!(part.exam, dir().join("sub/exam.csv"));
    assert_eq!(part.gait, vec![dir().join("sub/t1.mot")]);
    assert_eq!((part.mass, part.height, part.speed), (Some(31.0), Some(1.4), Some(1.124)));
    assert_eq!(part.geo_model, None);
}

#[test]
fn malformed_participant_files_name_the_field() {
    let base = "id = \"X\"\nmodel = \"m.osim\"\nspeed = 1.0\nexam = \"exam.csv\"\n";
    for (i, (text, words)) in [
        (format!("[participant]\n{base}colour = 3\n"), vec!["participant.colour", "unknown key"]),
        (format!("[participant]\n{}", base.replace("model = \"m.osim\"\n", "")), vec!["participant.model", "missing"]),
        (format!("[participant]\n{}", base.replace("m.osim", "nope.osim")), vec!["participant.model", "not found", "nope.osim"]),
        (format!("[participant]\n{base}geo_model = \"geo.osim\"\n"), vec!["participant.geo_model", "not found"]),
        (format!("[participant]\n{base}mass = -3\n"), vec!["participant.mass", "positive"]),
        (format!("[participant]\n{base}mass = 900\n"), vec!["participant.mass", "[1, 300]"]),
        (format!("[participant]\n{base}height = \"tall\"\n"), vec!["participant.height", "expected a number"]),
        (format!("[participant]\n{base}model_height = 1.7\n"), vec!["participant.model_height", "without the participant's height"]),
        (format!("[participant]\n{base}height = 1.2\nmodel_height = 17\n"), vec!["participant.model_height", "[0.3, 2.5]"]),
        (format!("[participant]\n{}", base.replace("speed = 1.0", "speed = nan")), vec!["participant.speed", "positive"]),
        (format!("[participant]\n{base}gait = [\"t1.mot\", 3]\n"), vec!["participant.gait[1]", "file name"]),
        (format!("[participant]\n{base}gait = \"t1.mot\"\n"), vec!["participant.gait", "array"]),
        (format!("[participant]\n{}", base.replace("id = \"X\"", "id = 4")), vec!["participant.id", "string"]),
        (base.to_string(), vec!["unknown table or key", "expected [participant]"]),
        ("[participant\n".to_string(), vec!["invalid TOML"]),
    ]
    .into_iter()
    .enumerate()
    {
        let p = write(&format!("bad{i}.toml"), &text);
        let e = read_participant(&p).expect_err(&text).to_string();
        assert!(e.contains(&format!("bad{i}.toml")), "{e}");
        for w in words {
            assert!(e.contains(w), "'{w}' not in: {e}");
        }
    }
}
