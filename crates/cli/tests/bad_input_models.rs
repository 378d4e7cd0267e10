//! A corpus of bad and hostile input: malformed or unphysical `.osim`
//! models and `.mot` motions given to `predgait model inspect|eval` and
//! `predgait simulate`. Every case must exit 2 with a message naming the
//! file and what is wrong in it (element, line, column or value), never
//! panic, write nothing outside its sandbox and finish quickly.
//!
//! The models are the default model (models/registry/gait9dof18musc.osim,
//! OpenSim 3.x format) edited by string replacement; the motions a valid
//! motion of its coordinates, edited likewise.
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn default_model_path() -> PathBuf {
    let p = root().join("models/registry/gait9dof18musc.osim");
    assert!(p.exists(), "{} missing: run scripts/setup.sh", p.display());
    p
}

/// Replace the first `from` after the first `anchor` (which must exist, as
/// must `from` after it): edits one element of one component.
fn edit_after(text: &str, anchor: &str, from: &str, to: &str) -> String {
    let a = text.find(anchor).unwrap_or_else(|| panic!("base lacks {anchor}"));
    let k = a + text[a..].find(from).unwrap_or_else(|| panic!("base lacks {from} after {anchor}"));
    format!("{}{to}{}", &text[..k], &text[k + from.len()..])
}

/// Replace the first `from` (which must exist).
fn edit(text: &str, from: &str, to: &str) -> String {
    edit_after(text, "", from, to)
}

const SOLEUS: &str = "<Thelen2003Muscle name=\"soleus_r\">";

/// The coordinates of the default model, in its order.
const COORDS: [&str; 10] = [
    "pelvis_tilt",
    "pelvis_tx",
    "pelvis_ty",
    "hip_flexion_r",
    "knee_angle_r",
    "ankle_angle_r",
    "hip_flexion_l",
    "knee_angle_l",
    "ankle_angle_l",
    "lumbar_extension",
];

/// A valid motion of the default model over 1 s, in degrees (line 7 holds
/// the labels, lines 8–12 the rows at t = 0, 0.25, …, 1).
fn base_motion() -> String {
    let mut s = String::from("walk\nversion=1\nnRows=5\nnColumns=11\ninDegrees=yes\nendheader\n");
    s += &format!("time\t{}\n", COORDS.join("\t"));
    for k in 0..5 {
        let t = k as f64 * 0.25;
        let v = [-3.0, 1.2 * t, 0.95, 20.0, -40.0 - 10.0 * t, 5.0, -10.0, -20.0, 2.0, -5.0];
        s += &format!("{t}\t{}\n", v.map(|x| x.to_string()).join("\t"));
    }
    s
}

/// Where a case's input comes from.
enum Input {
    /// Text written into the sandbox under this file name.
    Text(&'static str, String),
    /// Raw bytes written into the sandbox under this file name.
    Bytes(&'static str, Vec<u8>),
    /// A sparse file of this size (bytes) in the sandbox: huge on paper, instant to make.
    Sparse(&'static str, u64),
    /// A path outside the sandbox, only read (a device, a directory).
    Path(&'static str),
}

impl Input {
    /// Make the input in `dir`; its path.
    fn make(&self, dir: &Path) -> PathBuf {
        match self {
            Input::Text(name, text) => {
                let p = dir.join(name);
                std::fs::write(&p, text).unwrap();
                p
            }
            Input::Bytes(name, bytes) => {
                let p = dir.join(name);
                std::fs::write(&p, bytes).unwrap();
                p
            }
            Input::Sparse(name, size) => {
                let p = dir.join(name);
                std::fs::File::create(&p).unwrap().set_len(*size).unwrap();
                p
            }
            Input::Path(p) => PathBuf::from(p),
        }
    }
}

#[derive(Clone, Copy)]
enum Cmd {
    Inspect,
    Eval,
    /// `simulate --model M --guess G.mot --max-iter 0`.
    Simulate,
}

/// Which input the message must name.
#[derive(Clone, Copy, PartialEq)]
enum Names {
    Model,
    Guess,
}

struct Case {
    name: &'static str,
    cmd: Cmd,
    model: Input,
    guess: Option<Input>,
    names: Names,
    /// Words the message must contain besides the file (element, line, column, value).
    expect: Vec<&'static str>,
    /// Time bound (huge inputs get longer).
    limit: Duration,
}

fn cases() -> Vec<Case> {
    let base = std::fs::read_to_string(default_model_path()).unwrap();
    let motion = base_motion();
    let fast = Duration::from_secs(5);
    let m = |name: &'static str, cmd: Cmd, text: String, expect: Vec<&'static str>| Case {
        name,
        cmd,
        model: Input::Text("model.osim", text),
        guess: None,
        names: Names::Model,
        expect,
        limit: fast,
    };
    let g = |name: &'static str, text: String, expect: Vec<&'static str>| Case {
        name,
        cmd: Cmd::Simulate,
        model: Input::Path(""),
        guess: Some(Input::Text("guess.mot", text)),
        names: Names::Guess,
        expect,
        limit: fast,
    };
    let deep = |n: usize| format!("{}{}", "<deep>".repeat(n), "</deep>".repeat(n));
    let mut cases = vec![
        // Resource exhaustion.
        m(
            "deep_nesting",
            Cmd::Inspect,
            edit(&base, "<length_units>", &format!("{}<length_units>", deep(10_000))),
            vec![":6:", "nested more than 256", "<deep>"],
        ),
        Case {
            limit: Duration::from_secs(30),
            ..m(
                "deep_nesting_15_mb",
                Cmd::Inspect,
                edit(&base, "<length_units>", &format!("{}<length_units>", deep(1_100_000))),
                vec!["nested more than 256"],
            )
        },
        Case {
            limit: Duration::from_secs(30),
            ..m(
                "too_many_nodes",
                Cmd::Inspect,
                edit(&base, "<length_units>", &format!("{}<length_units>", "<n/>".repeat(4_100_000))),
                vec!["more than 4000000 XML nodes"],
            )
        },
        m(
            "deep_multiplier_functions",
            Cmd::Eval,
            {
                // Wrap the first spline after the knee's coordinate in 300 multipliers.
                let a = base.find("<Coordinate name=\"knee_angle_r\">").unwrap();
                let open = a + base[a..].find("<SimmSpline").unwrap();
                let close = open + base[open..].find("</SimmSpline>").unwrap() + "</SimmSpline>".len();
                format!(
                    "{}{}{}{}{}",
                    &base[..open],
                    "<MultiplierFunction><function>".repeat(300),
                    &base[open..close],
                    "</function></MultiplierFunction>".repeat(300),
                    &base[close..]
                )
            },
            vec!["nested more than 256", "<MultiplierFunction>"],
        ),
        Case {
            model: Input::Sparse("huge.osim", 300 << 20),
            ..m("huge_model", Cmd::Inspect, String::new(), vec!["too large", "268435456"])
        },
        Case { model: Input::Path("/dev/zero"), ..m("dev_zero_model", Cmd::Inspect, String::new(), vec!["not a regular file"]) },
        Case { model: Input::Path("/dev/zero"), ..m("dev_zero_model_simulate", Cmd::Simulate, String::new(), vec!["not a regular file"]) },
        Case { model: Input::Path("/"), ..m("directory_as_model", Cmd::Eval, String::new(), vec!["directory"]) },
        // Malformed files.
        m("truncated_xml", Cmd::Inspect, base[..base.len() / 2].to_string(), vec!["malformed XML"]),
        Case {
            model: Input::Bytes("model.osim", edit(&base, "soleus_r", "sol\u{1}eus_r").replace('\u{1}', "\u{0}").into_bytes()),
            ..m("control_character", Cmd::Inspect, String::new(), vec!["malformed XML"])
        },
        Case {
            model: Input::Bytes("model.osim", {
                let mut b = base.clone().into_bytes();
                let k = base.find("<Body name=\"toes_r\">").unwrap();
                b[k + 12] = 0xff;
                b
            }),
            ..m("not_utf8", Cmd::Inspect, String::new(), vec!["not UTF-8"])
        },
        m("no_version", Cmd::Inspect, edit(&base, " Version=\"30000\"", ""), vec!["missing Version attribute"]),
        m("wrong_root", Cmd::Inspect, base.replace("OpenSimDocument", "Document"), vec!["expected <OpenSimDocument>"]),
        m(
            "missing_parent_body",
            Cmd::Inspect,
            edit(&base, "<parent_body>calcn_r</parent_body>", ""),
            vec!["WeldJoint[mtp_r]", "missing required element <parent_body>"],
        ),
        m(
            "unknown_parent_body",
            Cmd::Eval,
            edit(&base, "<parent_body>calcn_r</parent_body>", "<parent_body>calcn_x</parent_body>"),
            vec!["calcn_x", "does not exist"],
        ),
        m(
            "duplicate_body",
            Cmd::Inspect,
            edit(&base, "<Body name=\"femur_l\">", "<Body name=\"femur_r\">"),
            vec!["duplicate body name 'femur_r'"],
        ),
        m(
            "bad_number",
            Cmd::Inspect,
            edit_after(&base, SOLEUS, "<max_isometric_force>7924.996721", "<max_isometric_force>79x"),
            vec!["Thelen2003Muscle[soleus_r]/max_isometric_force", "'79x'"],
        ),
        m(
            "nan_number",
            Cmd::Eval,
            edit_after(&base, SOLEUS, "<optimal_fiber_length>0.044", "<optimal_fiber_length>NaN"),
            vec!["soleus_r]/optimal_fiber_length", "non-finite"],
        ),
        m(
            "range_of_three_numbers",
            Cmd::Inspect,
            edit_after(&base, "<Coordinate name=\"knee_angle_r\">", "<range>", "<range>3 "),
            vec!["Coordinate[knee_angle_r]/range", "expected 2 numbers, found 3"],
        ),
        // Model values that used to pass the reader and give NaN later.
        m(
            "negative_mass",
            Cmd::Inspect,
            edit(&base, "<mass>0.2166</mass>", "<mass>-0.2166</mass>"),
            vec!["Body[toes_r]/mass", "negative mass -0.2166"],
        ),
        m(
            "negative_moment_of_inertia",
            Cmd::Eval,
            edit_after(&base, "<Body name=\"toes_r\">", "<inertia_yy>0.0002", "<inertia_yy>-0.0002"),
            vec!["Body[toes_r]/inertia_xx", "not positive semi-definite"],
        ),
        m(
            "inertia_not_positive_semi_definite",
            Cmd::Inspect,
            edit_after(&base, "<Body name=\"toes_r\">", "<inertia_xy>0</inertia_xy>", "<inertia_xy>0.01</inertia_xy>"),
            vec!["Body[toes_r]", "not positive semi-definite"],
        ),
        m(
            "massless_moving_subtree",
            Cmd::Eval,
            {
                let t = edit(&base, "<mass>34.2366</mass>", "<mass>0</mass>");
                let t = edit_after(&t, "<Body name=\"torso\">", "<inertia_xx>1.4745", "<inertia_xx>0");
                let t = edit_after(&t, "<Body name=\"torso\">", "<inertia_yy>0.7555", "<inertia_yy>0");
                let t = edit_after(&t, "<Body name=\"torso\">", "<inertia_zz>1.4314", "<inertia_zz>0");
                let t = edit(&t, "<mass>4.5</mass>", "<mass>0</mass>");
                // The model locks the lumbar joint (locked coordinates do not move the body).
                edit_after(&t, "<Coordinate name=\"lumbar_extension\">", "<locked>true</locked>", "<locked>false</locked>")
            },
            vec!["Body[torso]/mass", "zero mass and inertia", "lumbar_extension"],
        ),
        m(
            "default_activation_5",
            Cmd::Inspect,
            edit_after(&base, SOLEUS, "<FmaxTendonStrain>", "<default_activation>5</default_activation><FmaxTendonStrain>"),
            vec!["soleus_r]/default_activation", "[0, 1]", "5"],
        ),
        m(
            "tendon_strain_zero",
            Cmd::Inspect,
            edit_after(&base, SOLEUS, "<FmaxTendonStrain>0.1", "<FmaxTendonStrain>0"),
            vec!["soleus_r]/FmaxTendonStrain", "must be positive, found 0"],
        ),
        m(
            "tendon_strain_negative",
            Cmd::Eval,
            edit_after(&base, SOLEUS, "<FmaxTendonStrain>0.1", "<FmaxTendonStrain>-0.1"),
            vec!["soleus_r]/FmaxTendonStrain", "-0.1"],
        ),
        m(
            "passive_strain_zero",
            Cmd::Inspect,
            edit_after(&base, SOLEUS, "<FmaxTendonStrain>", "<FmaxMuscleStrain>0</FmaxMuscleStrain><FmaxTendonStrain>"),
            vec!["soleus_r]/FmaxMuscleStrain", "must be positive"],
        ),
        m(
            "negative_max_isometric_force",
            Cmd::Inspect,
            edit_after(&base, SOLEUS, "<max_isometric_force>7924.996721", "<max_isometric_force>-7924.996721"),
            vec!["soleus_r]/max_isometric_force", "must be positive"],
        ),
        m(
            "zero_optimal_fiber_length",
            Cmd::Eval,
            edit_after(&base, SOLEUS, "<optimal_fiber_length>0.044", "<optimal_fiber_length>0"),
            vec!["soleus_r]/optimal_fiber_length", "must be positive, found 0"],
        ),
        m(
            "negative_tendon_slack_length",
            Cmd::Inspect,
            edit_after(&base, SOLEUS, "<tendon_slack_length>0.244", "<tendon_slack_length>-0.244"),
            vec!["soleus_r]/tendon_slack_length", "must be positive"],
        ),
        m(
            "pennation_90_degrees",
            Cmd::Inspect,
            edit_after(&base, SOLEUS, "<pennation_angle_at_optimal>0.43633231", "<pennation_angle_at_optimal>1.5707963268"),
            vec!["soleus_r]/pennation_angle_at_optimal", "outside [0, pi/2)"],
        ),
        m(
            "default_activation_5_simulate",
            Cmd::Simulate,
            edit_after(&base, SOLEUS, "<FmaxTendonStrain>", "<default_activation>5</default_activation><FmaxTendonStrain>"),
            vec!["soleus_r]/default_activation"],
        ),
        m(
            "coordinate_actuator_simulate",
            Cmd::Simulate,
            edit_after(
                &base,
                "<ForceSet>",
                "<objects>",
                "<objects><CoordinateActuator name=\"tiltAct\"><coordinate>pelvis_tilt</coordinate>\
                 <optimal_force>150</optimal_force></CoordinateActuator>",
            ),
            vec!["CoordinateActuator 'tiltAct' (coordinate 'pelvis_tilt')", "ActivationCoordinateActuator"],
        ),
        // Motions.
        g("motion_without_header", motion.replacen("endheader\n", "", 1), vec!["endheader"]),
        g(
            "motion_in_degrees_undeclared",
            motion.replacen("inDegrees=yes\n", "", 1),
            vec!["guess.mot:7:", "column 'hip_flexion_r'", "angle 20", "inDegrees=yes"],
        ),
        g("motion_bad_in_degrees", motion.replacen("inDegrees=yes", "inDegrees=maybe", 1), vec![":5:", "'maybe'"]),
        g("motion_nan", edit(&motion, "\t20\t-42.5", "\tNaN\t-42.5"), vec!["guess.mot:9:", "column 'hip_flexion_r'", "non-finite"]),
        g("motion_inf", edit(&motion, "\t20\t-42.5", "\t1e999\t-42.5"), vec!["guess.mot:9:", "column 'hip_flexion_r'", "non-finite"]),
        g("motion_not_a_number", edit(&motion, "\t20\t-42.5", "\t2O\t-42.5"), vec!["guess.mot:9:", "column 'hip_flexion_r'", "'2O'"]),
        g("motion_time_backwards", edit(&motion, "\n0.5\t", "\n0.2\t"), vec!["guess.mot:10:", "time 0.2", "must not decrease"]),
        g("motion_time_repeated", edit(&motion, "\n0.5\t", "\n0.25\t"), vec!["guess.mot", "time must increase strictly"]),
        g(
            "motion_duplicate_column",
            edit(&motion, "\tknee_angle_l", "\tknee_angle_r"),
            vec!["guess.mot:7:", "duplicate column 'knee_angle_r'"],
        ),
        g("motion_short_row", edit(&motion, "\t-42.5", ""), vec!["guess.mot:9:", "10 values but there are 11 columns"]),
        g("motion_no_rows", motion.lines().take(7).collect::<Vec<_>>().join("\n"), vec!["no data rows"]),
        g(
            "motion_missing_coordinate",
            motion.replace("\tknee_angle_l", "\tknee_angle_x"),
            vec!["missing coordinate column", "knee_angle_l"],
        ),
        g(
            "motion_300k_columns",
            {
                let labels: Vec<String> = (0..300_000).map(|k| format!("c{k}")).collect();
                format!("walk\nendheader\ntime {}\n", labels.join(" "))
            },
            vec!["guess.mot:3:", "300001 columns", "limit of 100000"],
        ),
        g(
            "motion_100k_columns_read_fast",
            {
                let labels: Vec<String> = (0..99_990).map(|k| format!("c{k}")).collect();
                let n = labels.len() + 1;
                format!("walk\ninDegrees=yes\nendheader\ntime {}\n{}\n", labels.join(" "), vec!["0"; n].join(" "))
            },
            vec!["missing coordinate column", "pelvis_ty"],
        ),
        Case { guess: Some(Input::Path("/dev/zero")), ..g("dev_zero_guess", String::new(), vec!["not a regular file"]) },
        Case { guess: Some(Input::Sparse("huge.mot", (1 << 30) + 1)), ..g("huge_guess", String::new(), vec!["too large", "1073741824"]) },
        Case {
            guess: Some(Input::Bytes("guess.mot", {
                let mut b = motion.clone().into_bytes();
                b[2] = 0xc3;
                b
            })),
            ..g("guess_not_utf8", String::new(), vec!["not UTF-8"])
        },
    ];
    // The guess cases use the default model itself.
    for c in &mut cases {
        if let Input::Path("") = c.model {
            c.model = Input::Path(Box::leak(default_model_path().display().to_string().into_boxed_str()));
        }
    }
    cases
}

/// Every file and folder under `dir`, relative.
fn listing(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            if e.file_type().map(|t| t.is_dir()).unwrap_or(false) {
                stack.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Run one case in `sandbox`; the problems found (empty: passed).
fn run(case: &Case, sandbox: &Path) -> Vec<String> {
    let inputs = sandbox.join("in");
    let home = sandbox.join("home");
    std::fs::create_dir_all(&inputs).unwrap();
    std::fs::create_dir_all(&home).unwrap();
    let model = case.model.make(&inputs);
    let guess = case.guess.as_ref().map(|g| g.make(&inputs));
    let out = sandbox.join("out");
    let mut args: Vec<String> = match case.cmd {
        Cmd::Inspect => vec!["model".into(), "inspect".into(), model.display().to_string(), "--json".into()],
        Cmd::Eval => vec!["model".into(), "eval".into(), model.display().to_string(), "--json".into()],
        Cmd::Simulate => vec!["simulate".into(), "--model".into(), model.display().to_string(), "--max-iter".into(), "0".into()],
    };
    if let Some(g) = &guess {
        args.extend(["--guess".into(), g.display().to_string()]);
    }
    if matches!(case.cmd, Cmd::Simulate) {
        args.extend(["--mesh".into(), "4".into(), "--quiet".into(), "--out".into(), out.display().to_string()]);
    }
    let before = listing(&inputs);
    let start = Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_predgait"))
        .args(&args)
        .current_dir(sandbox)
        .env("HOME", &home)
        .env("TMPDIR", &home)
        .output()
        .expect("run predgait");
    let took = start.elapsed();
    let err = String::from_utf8_lossy(&o.stderr);
    let mut problems = Vec::new();
    if o.status.code() != Some(2) {
        problems.push(format!("exit {:?}, expected 2", o.status.code()));
    }
    if err.contains("panicked") {
        problems.push("panicked".into());
    }
    let file = match case.names {
        Names::Model => model.display().to_string(),
        Names::Guess => guess.as_ref().expect("a guess case has a guess").display().to_string(),
    };
    if !err.contains(&format!("{file}:")) {
        problems.push(format!("message does not name {file}"));
    }
    for w in &case.expect {
        if !err.contains(w) {
            problems.push(format!("message lacks '{w}'"));
        }
    }
    if took > case.limit {
        problems.push(format!("took {took:?}, limit {:?}", case.limit));
    }
    // Nothing written next to the inputs, nor anywhere but out/ and home/.
    if listing(&inputs) != before {
        problems.push("files written next to the inputs".into());
    }
    for p in listing(sandbox) {
        let top = p.components().next().unwrap().as_os_str().to_string_lossy().to_string();
        if !["in", "out", "home"].contains(&top.as_str()) {
            problems.push(format!("wrote {} into the working directory", p.display()));
        }
    }
    if !listing(&home).is_empty() {
        problems.push(format!("wrote into HOME/TMPDIR: {:?}", listing(&home)));
    }
    if !problems.is_empty() {
        problems.push(format!("stderr: {}", err.chars().take(600).collect::<String>()));
    }
    problems
}

#[test]
fn bad_input_corpus() {
    let cases = cases();
    assert!(cases.len() >= 35, "{} cases", cases.len());
    let mut names: Vec<&str> = cases.iter().map(|c| c.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), cases.len(), "case names must be unique");
    let registry = root().join("models/registry");
    let registry_before = listing(&registry);
    let top = std::env::temp_dir().join(format!("predgait-bad-input-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&top);
    let mut failures = Vec::new();
    for case in &cases {
        let sandbox = top.join(case.name);
        let problems = run(case, &sandbox);
        if problems.is_empty() {
            // Free the sandbox at once: some inputs are large.
            std::fs::remove_dir_all(&sandbox).ok();
        } else {
            failures.push(format!("{}:\n  {}", case.name, problems.join("\n  ")));
        }
    }
    assert_eq!(listing(&registry), registry_before, "the model registry changed");
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), cases.len(), failures.join("\n"));
    std::fs::remove_dir_all(&top).ok();
}
