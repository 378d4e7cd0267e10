//! Bad and hostile input to `predgait personalize` and `predgait study`, table-driven: participant
//! TOMLs, exam files (CSV, TOML, xlsx), STUDY.toml and the participants' gait trials and events,
//! `study submit --no-submit` options, and misuse of the commands. Each case runs in a sandbox
//! folder of its own and asserts the exit code, that stderr names the file and the field, element
//! or value concerned, that nothing panicked, and that afterwards the sandbox holds exactly its
//! input files plus the paths the case allows (hostile ids point into the sandbox, so a write
//! outside the output folder is caught). Nothing is solved: a study names the stand-in solver,
//! and every bad study must be refused before it runs.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;

/// A file of a case's sandbox.
enum Content {
    Text(String),
    Bytes(Vec<u8>),
    /// A synthetic IK trial (support::write_trial: right heel strikes 0.1, 1.2, 2.3 s, left 0.65,
    /// 1.75, 2.85 s, 0 … 3 s).
    Trial,
    /// A one-sheet workbook of these rows (inline strings), written by python3's zipfile.
    Xlsx(Vec<Vec<&'static str>>),
}

/// What a case needs beyond the binary; without it the case is skipped with a SKIP line.
#[derive(Clone, Copy, PartialEq)]
enum Needs {
    Nothing,
    /// ../shared/models/cp/BCN_CP1_PredSim.osim (a personalization that runs to the end).
    Model,
    /// python3 (the xlsx writer).
    Python,
}

struct Case {
    name: &'static str,
    files: Vec<(String, Content)>,
    /// Arguments; `{S}` is the sandbox folder.
    args: Vec<String>,
    code: i32,
    /// Substrings of stderr (with `{S}` replaced).
    stderr: Vec<String>,
    /// Paths (relative to the sandbox) the command may create; a path is allowed when it is one of
    /// them or lies under one. Each must exist afterwards when the command succeeds.
    allowed: Vec<&'static str>,
    needs: Needs,
    /// Further checks on the sandbox after the run.
    check: Option<fn(&Path, &str)>,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn shared_model() -> PathBuf {
    root().join("../shared/models/cp/BCN_CP1_PredSim.osim")
}

fn s(x: &str) -> String {
    x.to_string()
}

fn args(list: &[&str]) -> Vec<String> {
    list.iter().map(|a| a.to_string()).collect()
}

fn text(path: &str, body: impl Into<String>) -> (String, Content) {
    (path.to_string(), Content::Text(body.into()))
}

/// A participant file for `personalize`: `id`, the model (`real`: the shared BCN_CP1 model, else a
/// stand-in file that is never read because the exam fails first), the exam file `exam`.
fn participant(id: &str, exam: &str, real: bool) -> (String, Content) {
    let model = if real { shared_model().display().to_string() } else { "m.osim".into() };
    text("in/P.toml", format!("[participant]\nid = {id}\nmodel = \"{model}\"\nspeed = 1.124\nexam = \"{exam}\"\n"))
}

/// The files of a personalize case whose exam is `exam_name` with `exam`.
fn exam_case(exam_name: &str, exam: Content, real: bool) -> Vec<(String, Content)> {
    vec![participant("\"P1\"", exam_name, real), (format!("in/{exam_name}"), exam), text("in/m.osim", "not a model")]
}

fn personalize_args() -> Vec<String> {
    args(&["personalize", "{S}/in/P.toml", "--out", "{S}/out"])
}

const EXAM_OK: &str = "strength_Hpext_R,strength_Hpext_L,pROM_Ankledf90_R\n4,3,0\n";

/// A study of one participant P1 with the synthetic trial, the stand-in solver; `part` and
/// `study` edit the two files' texts.
fn study_files(part: impl Fn(String) -> String, study: impl Fn(String) -> String) -> Vec<(String, Content)> {
    let p = s("[participant]\nid = \"P1\"\nspeed = 1.1\ngait = [\"P1_IK.mot\"]\n\n[gait_events.\"P1_IK.mot\"]\nleft = [0.65, 1.75, 2.85]\nright = [0.1, 1.2, 2.3]\n");
    let st = format!(
        "[study]\nname = \"bad input\"\nparticipants = [\"P1.toml\"]\nout = \"out\"\nguesses = [\"quasi-random\", \"measured\"]\nmesh = 40\n\
         solver = [\"python3\", \"{}\"]\n",
        support::stand_in().display()
    );
    vec![("P1_IK.mot".into(), Content::Trial), text("P1.toml", part(p)), text("study.toml", study(st))]
}

fn run_args(cmd: &str) -> Vec<String> {
    match cmd {
        "submit" => args(&["study", "submit", "{S}/study.toml", "--slurm", "--no-submit"]),
        c => vec![s("study"), s(c), s("{S}/study.toml")],
    }
}

/// A study case refused before anything runs: exit 2, stderr names P1.toml plus `words`.
fn study_case(name: &'static str, cmd: &str, part: impl Fn(String) -> String, words: &[&str]) -> Case {
    let mut stderr = vec![s("{S}/P1.toml")];
    stderr.extend(words.iter().map(|w| w.to_string()));
    Case {
        name,
        files: study_files(part, |t| t),
        args: run_args(cmd),
        code: 2,
        stderr,
        allowed: vec![],
        needs: Needs::Nothing,
        check: None,
    }
}

/// An erroneous `personalize` case: exit 2, nothing written.
fn refused(name: &'static str, files: Vec<(String, Content)>, args: Vec<String>, stderr: &[&str], needs: Needs) -> Case {
    Case { name, files, args, code: 2, stderr: stderr.iter().map(|x| x.to_string()).collect(), allowed: vec![], needs, check: None }
}

/// `study submit --no-submit` with extra options, refused: nothing written.
fn submit_refused(name: &'static str, extra: &[&str], stderr: &[&str]) -> Case {
    let mut a = run_args("submit");
    a.extend(extra.iter().map(|x| x.to_string()));
    refused(name, study_files(|t| t, |t| t), a, stderr, Needs::Nothing)
}

fn cases() -> Vec<Case> {
    let p_toml = "{S}/in/P.toml";
    vec![
        // --- participant TOML: ids that would leave --out, and other bad fields
        refused(
            "id_climbs_out_of_out",
            vec![participant("\"../../x/pwn\"", "e.csv", true), text("in/e.csv", EXAM_OK)],
            args(&["personalize", "{S}/in/P.toml", "--out", "{S}/a/b/out"]),
            &[p_toml, "participant.id: '../../x/pwn' may contain only letters, digits"],
            Needs::Nothing,
        ),
        refused(
            "id_absolute",
            vec![participant("\"{S}/abs/pwn\"", "e.csv", true), text("in/e.csv", EXAM_OK)],
            personalize_args(),
            &[p_toml, "participant.id: '{S}/abs/pwn' may contain only"],
            Needs::Nothing,
        ),
        refused(
            "id_dot_dot",
            vec![participant("\"..\"", "e.csv", true), text("in/e.csv", EXAM_OK)],
            personalize_args(),
            &[p_toml, "participant.id: '..'"],
            Needs::Nothing,
        ),
        refused(
            "id_backslash",
            vec![participant("'a\\b'", "e.csv", true), text("in/e.csv", EXAM_OK)],
            personalize_args(),
            &[p_toml, "participant.id: 'a\\b'"],
            Needs::Nothing,
        ),
        refused(
            "id_newline",
            vec![participant("\"P\\n1\"", "e.csv", true), text("in/e.csv", EXAM_OK)],
            personalize_args(),
            &[p_toml, "participant.id: 'P\n1'"],
            Needs::Nothing,
        ),
        refused(
            "id_too_long",
            vec![participant(&format!("\"{}\"", "x".repeat(65)), "e.csv", true), text("in/e.csv", EXAM_OK)],
            personalize_args(),
            &[p_toml, "participant.id", "at most 64 characters"],
            Needs::Nothing,
        ),
        refused(
            "id_empty",
            vec![participant("\"\"", "e.csv", true), text("in/e.csv", EXAM_OK)],
            personalize_args(),
            &[p_toml, "participant.id: '' may contain"],
            Needs::Nothing,
        ),
        refused(
            "model_file_missing",
            vec![text("in/P.toml", "[participant]\nid = \"P1\"\nmodel = \"nope.osim\"\nspeed = 1\nexam = \"e.csv\"\n"), text("in/e.csv", EXAM_OK)],
            personalize_args(),
            &[p_toml, "participant.model: file '{S}/in/nope.osim' not found"],
            Needs::Nothing,
        ),
        refused(
            "exam_key_missing",
            vec![text("in/P.toml", "[participant]\nid = \"P1\"\nmodel = \"m.osim\"\nspeed = 1\n"), text("in/m.osim", "x")],
            personalize_args(),
            &[p_toml, "participant.exam: missing (required)"],
            Needs::Nothing,
        ),
        refused(
            "participant_unknown_key",
            vec![text("in/P.toml", "[participant]\nid = \"P1\"\nspeed = 1\ncolour = 3\n")],
            personalize_args(),
            &[p_toml, "participant.colour: unknown key"],
            Needs::Nothing,
        ),
        refused(
            "participant_speed_not_a_number",
            vec![text("in/P.toml", "[participant]\nid = \"P1\"\nspeed = \"fast\"\n")],
            personalize_args(),
            &[p_toml, "participant.speed: expected a number, found string \"fast\""],
            Needs::Nothing,
        ),
        refused(
            "participant_negative_mass",
            vec![text("in/P.toml", "[participant]\nid = \"P1\"\nspeed = 1\nmass = -3\n")],
            personalize_args(),
            &[p_toml, "participant.mass: must be positive, found -3"],
            Needs::Nothing,
        ),
        refused(
            "participant_invalid_toml",
            vec![text("in/P.toml", "[participant\nid = 1\n")],
            personalize_args(),
            &[p_toml, "invalid TOML"],
            Needs::Nothing,
        ),
        // --- exam files
        refused(
            "exam_csv_bom_first_field_is_read",
            exam_case("e.csv", Content::Bytes([&[0xEF, 0xBB, 0xBF][..], b"strength_Hpext_R,strength_Hpext_L\nfour,3\n"].concat()), false),
            personalize_args(),
            &["{S}/in/e.csv: strength_Hpext_R: expected a number, found 'four'"],
            Needs::Nothing,
        ),
        refused(
            "exam_csv_semicolons_are_detected",
            exam_case("e.csv", Content::Text(s("strength_Hpext_R;pROM_Ankledf90_L\nfour;-5\n")), false),
            personalize_args(),
            &["{S}/in/e.csv: strength_Hpext_R: expected a number, found 'four'"],
            Needs::Nothing,
        ),
        refused(
            "exam_csv_tabs_are_detected",
            exam_case("e.csv", Content::Text(s("strength_Hpext_R\t4\npROM_Ankledf90_L\t-5\nDuncan_Ely_L\t3\n")), false),
            personalize_args(),
            &["{S}/in/e.csv: Duncan_Ely_L: Duncan-Ely score must be an integer in [0, 2], found 3"],
            Needs::Nothing,
        ),
        refused(
            "exam_strength_out_of_range",
            exam_case("e.csv", Content::Text(s("strength_Knfl_L,7\n")), false),
            personalize_args(),
            &["{S}/in/e.csv: strength_Knfl_L: manual muscle testing score must be an integer in [0, 5], found 7"],
            Needs::Nothing,
        ),
        refused(
            "exam_toml_text_for_a_number",
            exam_case("e.toml", Content::Text(s("[exam]\npROM_Poplbi_R = \"minus fifty\"\n")), false),
            personalize_args(),
            &["{S}/in/e.toml: pROM_Poplbi_R: expected a number, found 'minus fifty'"],
            Needs::Nothing,
        ),
        refused(
            "exam_toml_boolean",
            exam_case("e.toml", Content::Text(s("[exam]\nstrength_Hpfl_R = true\n")), false),
            personalize_args(),
            &["{S}/in/e.toml: strength_Hpfl_R: expected a number or text, found true"],
            Needs::Nothing,
        ),
        refused(
            "exam_toml_key_outside_exam",
            exam_case("e.toml", Content::Text(s("[exam]\nstrength_Hpfl_R = 4\n[notes]\nx = 1\n")), false),
            personalize_args(),
            &["{S}/in/e.toml: notes: outside [exam]"],
            Needs::Nothing,
        ),
        refused(
            "exam_pf_deficit_unknown_grade",
            exam_case("e.csv", Content::Text(s("pf_deficit_R,mild\n")), false),
            personalize_args(),
            &["{S}/in/e.csv: pf_deficit_R: plantarflexion deficit must be none, discrete or severe (0, 1, 2), found 'mild'"],
            Needs::Nothing,
        ),
        refused(
            "exam_field_given_twice",
            exam_case("e.csv", Content::Text(s("strength_Hpext_R,4\nStrength_HpExt_R,3\n")), false),
            personalize_args(),
            &["{S}/in/e.csv: Strength_HpExt_R: given twice (also as 'strength_Hpext_R')"],
            Needs::Nothing,
        ),
        refused(
            "exam_two_participants_in_one_sheet",
            exam_case("e.csv", Content::Text(s("strength_Hpext_R,strength_Hpext_L\n4,3\n5,5\n")), false),
            personalize_args(),
            &["{S}/in/e.csv: row 3: a second row of values"],
            Needs::Nothing,
        ),
        refused(
            "exam_no_fields",
            exam_case("e.csv", Content::Text(s("name,age\nAna,9\n")), false),
            personalize_args(),
            &["{S}/in/e.csv: no exam fields found"],
            Needs::Nothing,
        ),
        refused(
            "exam_unsupported_extension",
            exam_case("e.txt", Content::Text(s(EXAM_OK)), false),
            personalize_args(),
            &["{S}/in/e.txt: unsupported exam format '.txt'"],
            Needs::Nothing,
        ),
        refused(
            "exam_xlsx_not_a_workbook",
            exam_case("e.xlsx", Content::Text(s(EXAM_OK)), false),
            personalize_args(),
            &["{S}/in/e.xlsx: cannot read workbook"],
            Needs::Nothing,
        ),
        refused(
            "exam_xlsx_text_for_a_number",
            exam_case("e.xlsx", Content::Xlsx(vec![vec!["strength_Hpext_R", "4"], vec!["pROM_Ankledf 0_L", "ten"]]), false),
            personalize_args(),
            &["{S}/in/e.xlsx: pROM_Ankledf 0_L: expected a number, found 'ten'"],
            Needs::Python,
        ),
        Case {
            name: "exam_unknown_fields_are_warned_and_noted",
            files: exam_case(
                "e.csv",
                Content::Text(s("strenght_Hpext_L;strength_Hpext_R;Duncan_Elly_L;remarks;Code\n3;4;1;\"walks; tires\";BCN_CP1\n")),
                true,
            ),
            args: personalize_args(),
            code: 0,
            stderr: vec![
                s("warning: {S}/in/e.csv: exam field 'strenght_Hpext_L' is not one predgait knows, ignored (nearest known field: strength_hpext_l)"),
                s("warning: {S}/in/e.csv: exam field 'Duncan_Elly_L' is not one predgait knows, ignored (nearest known field: duncan_ely_l)"),
                s("warning: {S}/in/e.csv: exam field 'remarks' is not one predgait knows"),
            ],
            allowed: vec!["out/P1_GEN.osim", "out/P1_WCG.osim", "out/personalization.json", "out/changes.md", "out"],
            needs: Needs::Model,
            check: Some(|d, err| {
                let notes = std::fs::read_to_string(d.join("out/changes.md")).unwrap();
                assert!(notes.contains(&format!("- warning: {}/in/e.csv: exam field 'strenght_Hpext_L'", d.display())), "{notes}");
                assert!(notes.contains("strength_Hpext_R = 4"), "the known field is used: {notes}");
                assert!(!err.contains("exam field 'Code'"), "Code is a known sheet field: {err}");
            }),
        },
        Case {
            name: "exam_csv_bom_semicolons_decimal_commas_personalize",
            files: exam_case(
                "e.csv",
                Content::Bytes([&[0xEF, 0xBB, 0xBF][..], b"strength_Hpext_R;pROM_Ankledf90_R;pROM_Poplbi_L\n4;-2,5;-45,5\n"].concat()),
                true,
            ),
            args: personalize_args(),
            code: 0,
            stderr: vec![],
            allowed: vec!["out"],
            needs: Needs::Model,
            check: Some(|d, err| {
                let notes = std::fs::read_to_string(d.join("out/changes.md")).unwrap();
                for used in ["strength_Hpext_R = 4", "pROM_Ankledf90_R = -2.5", "pROM_Poplbi_L = -45.5"] {
                    assert!(notes.contains(used), "{used} not in changes.md:\n{notes}");
                }
                assert!(!err.contains("warning"), "{err}");
            }),
        },
        // --- personalize misuse
        refused("personalize_without_out", vec![], args(&["personalize", "{S}/P.toml"]), &["--out"], Needs::Nothing),
        refused(
            "personalize_participant_missing",
            vec![],
            personalize_args(),
            &["{S}/in/P.toml: cannot read file"],
            Needs::Nothing,
        ),
        refused(
            "personalize_participant_is_a_folder",
            vec![text("in/P.toml/x", "")],
            personalize_args(),
            &["{S}/in/P.toml: cannot read file"],
            Needs::Nothing,
        ),
        refused(
            "personalize_out_is_a_file",
            {
                let mut f = exam_case("e.csv", Content::Text(s(EXAM_OK)), true);
                f.push(text("out", "a file"));
                f
            },
            personalize_args(),
            &["{S}/out: cannot write"],
            Needs::Model,
        ),
        refused(
            "personalize_tables_missing",
            exam_case("e.csv", Content::Text(s(EXAM_OK)), false),
            args(&["personalize", "{S}/in/P.toml", "--out", "{S}/out", "--tables", "{S}/t.toml"]),
            &["{S}/t.toml", "cannot read"],
            Needs::Nothing,
        ),
        // --- study: gait trials and events are checked before anything runs
        study_case(
            "study_heel_strikes_unsorted",
            "run",
            |t| t.replace("right = [0.1, 1.2, 2.3]", "right = [1.2, 0.1, 2.3]"),
            &["gait_events.\"P1_IK.mot\".right: right heel strikes must be strictly increasing, found [1.2, 0.1, 2.3]"],
        ),
        study_case(
            "study_heel_strike_outside_trial",
            "run",
            |t| t.replace("left = [0.65, 1.75, 2.85]", "left = [0.65, 1.75, 9.5]"),
            &["gait_events.\"P1_IK.mot\".left: left heel strike at 9.5 s is outside the trial {S}/P1_IK.mot (0 … 3 s)"],
        ),
        study_case(
            "study_trial_file_missing",
            "run",
            |t| t.replace("P1_IK.mot", "gone_IK.mot"),
            &["gait_events.\"gone_IK.mot\": {S}/gone_IK.mot", "cannot read file"],
        ),
        study_case(
            "study_one_heel_strike_on_a_side",
            "run",
            |t| t.replace("left = [0.65, 1.75, 2.85]", "left = [0.65]"),
            &["gait_events: no left gait cycle can be cut", "P1_IK.mot: 1"],
        ),
        study_case(
            "study_grf_file_missing",
            "run",
            |t| t.replace("left = [0.65, 1.75, 2.85]", "grf = \"grf.mot\"\ngrf_left = \"plate2_vy\""),
            &["gait_events.\"P1_IK.mot\": {S}/grf.mot", "cannot read file"],
        ),
        Case {
            name: "study_grf_column_missing",
            files: {
                let mut f = study_files(|t| t.replace("left = [0.65, 1.75, 2.85]", "grf = \"grf.mot\"\ngrf_left = \"plate9_vy\""), |t| t);
                f.push(text("grf.mot", "grf\nversion=1\nendheader\ntime\tplate1_vy\tplate2_vy\n0\t0\t0\n1\t30\t30\n"));
                f
            },
            args: run_args("run"),
            code: 2,
            stderr: vec![s("{S}/P1.toml: gait_events.\"P1_IK.mot\": {S}/grf.mot: no column 'plate9_vy' (columns: time, plate1_vy, plate2_vy)")],
            allowed: vec![],
            needs: Needs::Nothing,
            check: None,
        },
        Case {
            name: "study_trial_without_study_coordinates",
            files: {
                let mut f = study_files(|t| t, |t| t);
                f[0].1 = Content::Text(s("ik\nversion=1\ninDegrees=yes\nendheader\ntime\tpelvis_tx\n0\t0\n1\t1\n"));
                f
            },
            args: run_args("run"),
            code: 2,
            stderr: vec![s("{S}/P1.toml: gait_events.\"P1_IK.mot\": {S}/P1_IK.mot: none of the study's coordinates")],
            allowed: vec![],
            needs: Needs::Nothing,
            check: None,
        },
        study_case("study_status_checks_events_too", "status", |t| t.replace("right = [0.1, 1.2, 2.3]", "right = [0.1, 0.1]"), &[
            "right heel strikes must be strictly increasing",
        ]),
        study_case("study_participant_id_index", "run", |t| t.replace("id = \"P1\"", "id = \"index\""), &[
            "participant.id: 'index' is reserved",
        ]),
        study_case("study_participant_id_path", "run", |t| t.replace("id = \"P1\"", "id = \"../P1\""), &["participant.id: '../P1'"]),
        Case {
            name: "study_participant_twice",
            files: study_files(|t| t, |t| t.replace("[\"P1.toml\"]", "[\"P1.toml\", \"./P1.toml\"]")),
            args: run_args("run"),
            code: 2,
            stderr: vec![s("{S}/study.toml: study.participants: participant id 'P1' appears twice")],
            allowed: vec![],
            needs: Needs::Nothing,
            check: None,
        },
        Case {
            name: "study_unknown_key",
            files: study_files(|t| t, |t| t.replace("mesh = 40", "mesh = 40\nmeshh = 3")),
            args: run_args("run"),
            code: 2,
            stderr: vec![s("{S}/study.toml: study.meshh: unknown key")],
            allowed: vec![],
            needs: Needs::Nothing,
            check: None,
        },
        Case {
            name: "study_guess_file_missing",
            files: study_files(|t| t, |t| t.replace("\"measured\"]", "\"g.mot\"]")),
            args: run_args("run"),
            code: 2,
            stderr: vec![s("{S}/study.toml: study.guesses: guess file {S}/g.mot not found")],
            allowed: vec![],
            needs: Needs::Nothing,
            check: None,
        },
        Case {
            name: "study_participant_file_missing",
            files: study_files(|t| t, |t| t.replace("P1.toml", "P9.toml")),
            args: run_args("run"),
            code: 2,
            stderr: vec![s("{S}/P9.toml: cannot read file")],
            allowed: vec![],
            needs: Needs::Nothing,
            check: None,
        },
        refused("study_file_missing", vec![], run_args("run"), &["{S}/study.toml: cannot read file"], Needs::Nothing),
        refused("study_run_zero_workers", study_files(|t| t, |t| t), [run_args("run"), args(&["--workers", "0"])].concat(), &[
            "invalid value '0' for '--workers <N>'",
        ], Needs::Nothing),
        refused("study_task_out_of_range", study_files(|t| t, |t| t), [run_args("task"), args(&["999"])].concat(), &[
            "task 999: the study has 16 solves (tasks 0…15)",
        ], Needs::Nothing),
        // --- study submit: every value written into the sbatch script
        submit_refused("submit_time_newline", &["--time", "01:00:00\n#SBATCH --uid=0"], &[
            "--time: \"01:00:00\\n#SBATCH --uid=0\" is not a Slurm time",
        ]),
        submit_refused("submit_time_command_substitution", &["--time", "$(id)"], &["--time: \"$(id)\" is not a Slurm time"]),
        submit_refused("submit_partition_semicolon", &["--partition", "debug;rm -rf ~"], &[
            "--partition: \"debug;rm -rf ~\" is not a partition name",
        ]),
        submit_refused("submit_partition_newline", &["--partition", "debug\necho pwned"], &[
            "--partition: \"debug\\necho pwned\" is not a partition name",
        ]),
        submit_refused("submit_cpus_zero", &["--cpus-per-task", "0"], &["invalid value '0' for '--cpus-per-task <N>'"]),
        submit_refused("submit_max_parallel_not_a_number", &["--max-parallel", "4;id"], &["invalid value '4;id' for '--max-parallel <K>'"]),
        refused("submit_without_slurm", study_files(|t| t, |t| t), args(&["study", "submit", "{S}/study.toml", "--no-submit"]), &[
            "choose the scheduler with --slurm",
        ], Needs::Nothing),
        refused(
            "submit_study_with_bad_events",
            study_files(|t| t.replace("left = [0.65, 1.75, 2.85]", "left = [2.85, 0.65]"), |t| t),
            run_args("submit"),
            &["{S}/P1.toml: gait_events.\"P1_IK.mot\".left: left heel strikes must be strictly increasing"],
            Needs::Nothing,
        ),
        Case {
            name: "submit_hostile_name_and_out_are_quoted",
            files: study_files(
                |t| t,
                |t| t.replace("name = \"bad input\"", "name = \"x\\\"; rm -rf ~; \\\"\\n#SBATCH --uid=0\"").replace("out = \"out\"", "out = \"out dir'\\\"$(id)%j\""),
            ),
            args: [run_args("submit"), args(&["--time", "1-02:30:00", "--partition", "gpu,debug", "--max-parallel", "3"])].concat(),
            code: 0,
            stderr: vec![],
            allowed: vec!["out dir'\"$(id)%j/slurm/array.sbatch"],
            needs: Needs::Nothing,
            check: Some(|d, _| {
                let script = std::fs::read_to_string(d.join("out dir'\"$(id)%j/slurm/array.sbatch")).unwrap();
                let lines: Vec<&str> = script.lines().collect();
                assert_eq!(lines.len(), 10, "{script}");
                assert!(lines[..8].iter().all(|l| l.starts_with('#')), "{script}");
                assert_eq!(lines[2], "#SBATCH --job-name=predgait-x___rm_-rf_______SBATCH_--uid_0");
                assert_eq!(lines[3], "#SBATCH --array=0-15%3");
                assert_eq!(lines[5], format!("#SBATCH --output=\"{}/out dir'\\\"$(id)%%j/slurm/task-%a.out\"", d.display()));
                assert_eq!((lines[6], lines[7], lines[8]), ("#SBATCH --partition=gpu,debug", "#SBATCH --time=1-02:30:00", "set -eu"));
                // the exec line, run by bash with printf in place of exec, gives the arguments back verbatim
                let line = lines[9].strip_prefix("exec ").expect("exec line");
                let o = Command::new("bash")
                    .args(["-c", &format!("printf '%s\\n' {line}")])
                    .env("SLURM_ARRAY_TASK_ID", "7")
                    .output()
                    .unwrap();
                let words = String::from_utf8_lossy(&o.stdout).into_owned();
                let study = d.join("study.toml").display().to_string();
                assert_eq!(words, format!("{}\nstudy\ntask\n{study}\n7\n", support::predgait().display()), "{line}");
            }),
        },
    ]
}

/// Every path under `dir` (files and folders), relative.
fn tree(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            if e.file_type().unwrap().is_dir() {
                todo.push(p);
            }
        }
    }
    out.sort();
    out
}

fn write_xlsx(path: &Path, rows: &[Vec<&str>]) {
    let esc = |x: &str| x.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;");
    let mut sheet = String::from(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?><worksheet xmlns=\"http://schemas.openxmlformats.org/spreadsheetml/2006/main\"><sheetData>",
    );
    for (i, r) in rows.iter().enumerate() {
        sheet += &format!("<row r=\"{}\">", i + 1);
        for (j, c) in r.iter().enumerate() {
            let cell = format!("{}{}", (b'A' + j as u8) as char, i + 1);
            match c.parse::<f64>() {
                Ok(x) => sheet += &format!("<c r=\"{cell}\"><v>{x}</v></c>"),
                Err(_) => sheet += &format!("<c r=\"{cell}\" t=\"inlineStr\"><is><t>{}</t></is></c>", esc(c)),
            }
        }
        sheet += "</row>";
    }
    sheet += "</sheetData></worksheet>";
    let script = r#"
import sys, zipfile
ct = '<?xml version="1.0" encoding="UTF-8"?><Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types"><Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/><Default Extension="xml" ContentType="application/xml"/><Override PartName="/xl/workbook.xml" ContentType="application/vnd.openxmlformats-officedocument.spreadsheetml.sheet.main+xml"/><Override PartName="/xl/worksheets/sheet1.xml" ContentType="application/vnd.openxmlformats-officedocument.spreadsheetml.worksheet+xml"/></Types>'
rels = '<?xml version="1.0" encoding="UTF-8"?><Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships"><Relationship Id="rId1" Type="http://schemas.openxmlformats.org/officeDocument/2006/relationships/officeDocument" Target="xl/workbook.xml"/></Relationships>'
wb = '<?xml version="1.0" encoding="UTF-8"?><workbook xmlns="http://schemas.openxmlformats.org/spreadsheetml/2006/main" xmlns:r="http://schemas.openxmlformats.org/officeDocument/2006/relationships"><sheets><sheet name="CE" sheetId="1" r:id="rId1"/></sheets></workbook>'
wbrels = '<?xml version="1.0" encoding="UTF-8"?><Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships"><Relationship Id="rId1" Type="http://schemas.openxmlformats.org/officeDocument/2006/relationships/worksheet" Target="worksheets/sheet1.xml"/></Relationships>'
with zipfile.ZipFile(sys.argv[1], 'w') as z:
    z.writestr('[Content_Types].xml', ct)
    z.writestr('_rels/.rels', rels)
    z.writestr('xl/workbook.xml', wb)
    z.writestr('xl/_rels/workbook.xml.rels', wbrels)
    z.writestr('xl/worksheets/sheet1.xml', sys.stdin.read())
"#;
    let mut child =
        Command::new("python3").args(["-c", script, path.to_str().unwrap()]).stdin(std::process::Stdio::piped()).spawn().expect("python3");
    use std::io::Write as _;
    child.stdin.take().unwrap().write_all(sheet.as_bytes()).unwrap();
    assert!(child.wait().unwrap().success(), "python3 zipfile");
}

fn python() -> bool {
    Command::new("python3").arg("--version").output().is_ok_and(|o| o.status.success())
}

/// Run one case in its sandbox `dir` and check its outcome.
fn run_case(c: &Case, dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    let sub = |x: &str| x.replace("{S}", &dir.display().to_string());
    for (rel, content) in &c.files {
        let p = dir.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        match content {
            Content::Text(t) => std::fs::write(&p, sub(t)).unwrap(),
            Content::Bytes(b) => std::fs::write(&p, b).unwrap(),
            Content::Trial => support::write_trial(&p, 1.0),
            Content::Xlsx(rows) => write_xlsx(&p, rows),
        }
    }
    let before = tree(dir);
    let a: Vec<String> = c.args.iter().map(|x| sub(x)).collect();
    let o = Command::new(support::predgait()).args(&a).env_remove("SLURM_ARRAY_TASK_ID").output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    let what = format!("case {}: predgait {a:?}\nstderr:\n{err}", c.name);
    assert_eq!(o.status.code(), Some(c.code), "{what}");
    assert!(!err.contains("panicked"), "{what}");
    for want in &c.stderr {
        assert!(err.contains(&sub(want)), "'{}' not in stderr of {what}", sub(want));
    }
    if c.code == 2 && !c.stderr.iter().any(|w| w.contains("invalid value") || w == "--out") {
        assert!(err.starts_with("predgait: error: "), "{what}");
    }
    let new: Vec<PathBuf> = tree(dir).into_iter().filter(|p| !before.contains(p)).collect();
    for p in &new {
        let ok = c.allowed.iter().any(|a| p.starts_with(a) || Path::new(a).starts_with(p));
        assert!(ok, "{}: wrote {} (allowed: {:?})", c.name, p.display(), c.allowed);
    }
    if c.code == 0 {
        for a in &c.allowed {
            assert!(dir.join(a).exists(), "{}: {a} was not written", c.name);
        }
    }
    if let Some(check) = c.check {
        check(dir, &err);
    }
}

#[test]
fn bad_input_corpus() {
    let base = std::env::temp_dir().join(format!("predgait-bad-input-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let (has_model, has_python) = (shared_model().is_file(), python());
    let cases = cases();
    let mut names: Vec<&str> = cases.iter().map(|c| c.name).collect();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), cases.len(), "case names are unique");
    let (mut ran, mut skipped, mut failed) = (0, Vec::new(), Vec::new());
    for c in &cases {
        if (c.needs == Needs::Model && !has_model) || (c.needs == Needs::Python && !has_python) {
            skipped.push(c.name);
            continue;
        }
        // Every case runs; the failures are listed together at the end.
        if std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_case(c, &base.join(c.name)))).is_err() {
            failed.push(c.name);
        }
        ran += 1;
    }
    assert!(failed.is_empty(), "{} of {ran} cases failed: {failed:?}", failed.len());
    println!("{ran} bad-input cases passed; skipped (missing ../shared model or python3): {skipped:?}");
    assert!(ran >= 35 || !skipped.is_empty(), "{ran} cases");
    std::fs::remove_dir_all(&base).ok();
}
