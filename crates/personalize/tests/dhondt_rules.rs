//! Every personalization rule changes exactly the intended muscles of the 3D
//! DHondt_et_al_2024_3seg model (92 muscles), and the eight 3D models load
//! in OpenSim 4.6 (issue 24, item 5).
//!
//! The intended muscles are written out here, in DHondt's names, from the
//! seed's text ("Modeling muscle weakness", "Modeling muscle contractures"),
//! independently of crates/personalize's tables:
//! hip abductors = gluteus minimus and medius, tensor fasciae latae,
//! piriformis; adductors = adductors and pectineus; hip flexors = iliacus and
//! psoas; hip extensors = gluteus maximus and biceps femoris long head; knee
//! flexors = the remaining knee flexors attaching on pelvis or femur; knee
//! extensors = quadriceps; plantar flexors = gastrocnemius medialis and
//! lateralis, soleus (one factor step lower); dorsiflexors = tibialis anterior
//! and toe extensors; evertors = peronei; invertors = toe flexors and
//! tibialis posterior. Contractures: soleus (pROM_Ankledf90), gastrocnemii
//! (pROM_Ankledf0), one scale for biceps femoris long head, semimembranosus,
//! semitendinosus, gracilis, sartorius (pROM_Poplbi), rectus femoris from the
//! slow Duncan-Ely score (0.9, 0.8), the contralateral iliopsoas from eq. 6.
//!
//! Exams: fixtures/personalize/exam_3d.toml (constructed: every rule on both
//! sides) and BCN_CP1's own CE_BCN_CP1.xlsx (../shared). The model is scaled
//! to BCN_CP1 (31 kg, 1.40 m, model_height 1.70 m) as in the seed.
use predgait_personalize::contracture::{FitStatus, DUNCAN_ELY_SCALE};
use predgait_personalize::exam::canonical;
use predgait_personalize::*;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

const MODEL: &str = "../shared/models/predsim/DHondt_et_al_2024_3seg.osim";

/// The seed's weakness groups in DHondt's muscle stems: (group, MMT field
/// stem, stems, plantar flexor).
const GROUPS: &[(&str, &str, &[&str], bool)] = &[
    (
        "hip abductors",
        "strength_hpabd",
        &["glut_med1", "glut_med2", "glut_med3", "glut_min1", "glut_min2", "glut_min3", "tfl", "peri"],
        false,
    ),
    ("hip adductors", "strength_hpadd", &["add_long", "add_brev", "add_mag1", "add_mag2", "add_mag3", "pect"], false),
    ("hip flexors", "strength_hpfl", &["iliacus", "psoas"], false),
    ("hip extensors", "strength_hpext", &["glut_max1", "glut_max2", "glut_max3", "bifemlh"], false),
    ("knee flexors", "strength_knfl", &["semimem", "semiten", "bifemsh", "grac", "sar"], false),
    ("knee extensors", "strength_knext", &["rect_fem", "vas_med", "vas_int", "vas_lat"], false),
    ("ankle plantar flexors", "strength_anklepf", &["med_gas", "lat_gas", "soleus"], true),
    ("ankle dorsiflexors", "strength_ankledf90", &["tib_ant", "ext_dig", "ext_hal"], false),
    ("ankle evertors", "strength_ankleev", &["per_brev", "per_long", "per_tert"], false),
    ("ankle invertors", "strength_ankleinv", &["flex_dig", "flex_hal", "tib_post"], false),
];
/// In no group (quadratus femoris, gemellus, the trunk muscles).
const UNGROUPED: &[&str] = &["quad_fem", "gem", "ercspn", "intobl", "extobl"];

/// The muscles (stems) of each fitted contracture rule.
fn contracture_stems(rule: &str) -> &'static [&'static str] {
    match rule {
        "soleus" => &["soleus"],
        "gastrocnemii" => &["med_gas", "lat_gas"],
        "knee flexors" => &["bifemlh", "semimem", "semiten", "grac", "sar"],
        "iliopsoas" => &["iliacus", "psoas"],
        other => panic!("unexpected contracture rule {other}"),
    }
}

fn split(name: &str) -> (&str, &str) {
    name.rsplit_once('_').unwrap()
}

fn names(stems: &[&str], side: &str) -> BTreeSet<String> {
    stems.iter().map(|s| format!("{s}_{side}")).collect()
}

/// Seed eq. 5: 0.7, 0.5, 0.3, 0.2, 0.1, 0.05 for MMT 5..0; plantar flexors one step lower.
fn seed_factor(score: f64, plantar_flexor: bool) -> f64 {
    let step = (5.0 - score) as usize + usize::from(plantar_flexor);
    [0.7, 0.5, 0.3, 0.2, 0.1, 0.05][step.min(5)]
}

/// Personalize the scaled DHondt with `exam`; None (SKIP printed) without ../shared.
fn run(test: &str, exam: &Path) -> Option<(Personalization, PathBuf)> {
    let model = root().join(MODEL);
    if !model.exists() || !exam.exists() {
        println!("SKIP {test}: {} or {} is absent", model.display(), exam.display());
        return None;
    }
    let dir = std::env::temp_dir().join(format!("predgait-rules-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("p.toml");
    std::fs::write(
        &p,
        format!(
            "[participant]\nid = \"DH3D\"\nmodel = \"{}\"\nmass = 31\nheight = 1.40\nmodel_height = 1.70\nspeed = 1\nexam = \"{}\"\n",
            model.display(),
            exam.display()
        ),
    )
    .unwrap();
    Some((personalize(&read_participant(&p).unwrap(), &Options::default()).unwrap(), dir))
}

/// What each rule changed, checked against the intended muscles; returns
/// (rules that fired with their side, muscles whose l_opt the C variant changes).
fn check_rules(pz: &Personalization) -> (BTreeSet<String>, BTreeSet<String>) {
    let gen = &pz.gen;
    assert_eq!(gen.muscles.len(), 92);
    let mut fired = BTreeSet::new();
    // Every DHondt muscle is in exactly one intended group or ungrouped.
    let group_of: BTreeMap<String, usize> = gen
        .muscles
        .iter()
        .filter_map(|m| {
            let (stem, _) = split(&m.name);
            let g: Vec<usize> = (0..GROUPS.len()).filter(|&g| GROUPS[g].2.contains(&stem)).collect();
            assert!(g.len() == 1 || (g.is_empty() && UNGROUPED.contains(&stem)), "{}: groups {g:?}", m.name);
            g.first().map(|&g| (m.name.clone(), g))
        })
        .collect();
    // Weakness: one entry per grouped muscle, with the intended group and the
    // seed's factor of that group's score.
    let listed: BTreeSet<String> = pz.weakness.iter().map(|w| w.muscle.clone()).collect();
    assert_eq!(listed, group_of.keys().cloned().collect(), "muscles with a weakness entry");
    let field = |name: &str| pz.exam.fields.get(name).and_then(|f| f.value);
    for w in &pz.weakness {
        let (stem_group, side) = (GROUPS[group_of[&w.muscle]], split(&w.muscle).1);
        assert_eq!(w.group, stem_group.0, "{}", w.muscle);
        let score = field(&format!("{}_{side}", stem_group.1));
        assert_eq!(w.score, score, "{}", w.muscle);
        let want = score.map(|s| seed_factor(s, stem_group.3)).unwrap_or(1.0);
        assert_eq!(w.factor, want, "{}: factor", w.muscle);
        if want != 1.0 {
            fired.insert(format!("weakness {} {side}", stem_group.0));
        }
    }
    // Contracture fits: each rule's muscles are the intended ones of its side
    // (iliopsoas: the side opposite the popliteal angles).
    let mut lopt_changed = BTreeSet::new();
    for f in &pz.contractures_gen.fits {
        let side = split(&f.coordinate).1;
        let want = names(contracture_stems(f.rule), side);
        assert_eq!(f.muscles.iter().cloned().collect::<BTreeSet<_>>(), want, "{} ({side})", f.rule);
        let coordinate_stem = match f.rule {
            "soleus" | "gastrocnemii" => "ankle_angle",
            "knee flexors" => "knee_angle",
            _ => "hip_flexion",
        };
        assert_eq!(split(&f.coordinate).0, coordinate_stem, "{}", f.rule);
        // Iliopsoas: from the other side's popliteal angles (eq. 6).
        let from = if f.rule == "iliopsoas" {
            if side == "r" {
                "l"
            } else {
                "r"
            }
        } else {
            side
        };
        assert!(canonical(&f.exam_field).contains(&format!("_{from}")), "{} {side}: from {}", f.rule, f.exam_field);
        if f.status != FitStatus::AlreadyAtTarget {
            assert!(f.scale < 1.0, "{} {side}: scale {}", f.rule, f.scale);
            lopt_changed.extend(want);
            fired.insert(format!("contracture {} {side}", f.rule));
        }
    }
    // Rectus femoris from the Duncan-Ely score: rect_fem of that side only.
    for side in ["r", "l"] {
        if let Some(d) = field(&format!("duncan_ely_{side}")) {
            let m = gen.muscle(&format!("rect_fem_{side}")).unwrap();
            assert_eq!(pz.contractures_gen.lopt_scale[m], DUNCAN_ELY_SCALE[d as usize]);
            if d > 0.0 {
                lopt_changed.insert(format!("rect_fem_{side}"));
                fired.insert(format!("contracture rectus femoris {side}"));
            }
        }
    }
    // The variants: W changes only active-force scales (of the weakened
    // muscles), C only the l_opt of the intended muscles and limit onsets of
    // knee_angle (upper) and ankle_angle (lower), WC both; no geo_model, so
    // G = GEN, WG = W, CG = C, WCG = WC. Nothing else differs from GEN.
    let by_name = |n: &str| pz.variants.iter().find(|v| v.name == n).unwrap();
    let gen_v = by_name("GEN");
    let weak: BTreeSet<String> = pz.weakness.iter().filter(|w| w.factor != 1.0).map(|w| w.muscle.clone()).collect();
    for v in &pz.variants {
        let (w, c) = (v.name.contains('W'), v.name.contains('C'));
        for (k, mu) in gen.muscles.iter().enumerate() {
            let (a, b) = (&gen_v.params.muscles[k], &v.params.muscles[k]);
            let afs = if w && weak.contains(&mu.name) {
                pz.weakness.iter().find(|x| x.muscle == mu.name).unwrap().factor
            } else {
                a.active_force_scale
            };
            assert_eq!(b.active_force_scale, afs, "{} {}: active force scale", v.name, mu.name);
            let lopt_scaled = c && lopt_changed.contains(&mu.name);
            assert_eq!(b.optimal_fiber_length != a.optimal_fiber_length, lopt_scaled, "{} {}: l_opt", v.name, mu.name);
            assert_eq!(
                (b.tendon_slack_length, b.max_isometric_force, b.max_contraction_velocity),
                (a.tendon_slack_length, a.max_isometric_force, a.max_contraction_velocity),
                "{} {}",
                v.name,
                mu.name
            );
        }
        for (k, co) in gen.coordinates.iter().enumerate() {
            let (a, b) = (gen_v.params.limits[k], v.params.limits[k]);
            let (lower, upper) = (a.map(|l| l.lower) != b.map(|l| l.lower), a.map(|l| l.upper) != b.map(|l| l.upper));
            let (stem, side) = (split(&co.name).0, split(&co.name).1);
            if c && stem == "knee_angle" && field(&format!("prom_knext_{side}")).is_some_and(|x| x < 0.0) {
                let want = (field(&format!("prom_knext_{side}")).unwrap() - 2.0).to_radians();
                assert_eq!(b.unwrap().upper, want, "{} {}", v.name, co.name);
                assert!(!lower);
                fired.insert(format!("limit knee {side}"));
            } else if c && stem == "ankle_angle" && lower {
                let (pf, graded) = (field(&format!("prom_anklepf_{side}")), field(&format!("pf_deficit_{side}")));
                let want = match (graded, pf) {
                    (Some(g), _) => [f64::NAN, -25.0, 0.0][g as usize],
                    (None, Some(x)) => {
                        if x > -10.0 {
                            0.0
                        } else {
                            -25.0
                        }
                    }
                    _ => panic!("{}: ankle onset changed without an exam field", co.name),
                };
                assert_eq!(b.unwrap().lower, want.to_radians(), "{} {}", v.name, co.name);
                assert!(!upper);
                fired.insert(format!("limit ankle {side}"));
            } else {
                assert!(!lower && !upper, "{} {}: limit onsets changed", v.name, co.name);
            }
        }
        // The .osim files: W's text is GEN's (active-force scales live in
        // personalization.json); C's differs only in the changed l_opt values.
        let m = predgait_model::Model::from_osim(&predgait_osim::parse_osim(&v.osim.render(), v.name).unwrap()).unwrap();
        for (k, mu) in m.muscles.iter().enumerate() {
            assert_eq!(mu.optimal_fiber_length, v.params.muscles[k].optimal_fiber_length, "{} {}", v.name, mu.name);
        }
        let changed_lines = v.osim.render().lines().zip(gen_v.osim.render().lines()).filter(|(a, b)| a != b).count();
        assert_eq!(changed_lines, if c { lopt_changed.len() } else { 0 }, "{}: lines differing from GEN's .osim", v.name);
    }
    // The change table names exactly these targets.
    for (model, param, want) in [
        ("W", "active_force_scale", weak.clone()),
        ("C", "optimal_fiber_length", lopt_changed.clone()),
        ("WC", "optimal_fiber_length", lopt_changed.clone()),
        ("WC", "active_force_scale", weak.clone()),
        ("C", "active_force_scale", BTreeSet::new()),
        ("W", "optimal_fiber_length", BTreeSet::new()),
    ] {
        let got: BTreeSet<String> =
            pz.changes.iter().filter(|c| c.model == model && c.parameter == param).map(|c| c.target.clone()).collect();
        assert_eq!(got, want, "changes of {model} {param}");
    }
    (fired, lopt_changed)
}

#[test]
fn every_rule_changes_exactly_the_intended_dhondt_muscles() {
    let test = "every_rule_changes_exactly_the_intended_dhondt_muscles";
    let Some((pz, dir)) = run(test, &root().join("fixtures/personalize/exam_3d.toml")) else { return };
    assert!(pz.warnings.is_empty(), "{:?}", pz.warnings);
    let (fired, lopt) = check_rules(&pz);
    // The constructed exam fires every rule on both sides.
    let mut all: BTreeSet<String> = BTreeSet::new();
    for side in ["r", "l"] {
        all.extend(GROUPS.iter().map(|g| format!("weakness {} {side}", g.0)));
        for r in ["soleus", "gastrocnemii", "knee flexors", "iliopsoas", "rectus femoris"] {
            all.insert(format!("contracture {r} {side}"));
        }
        all.insert(format!("limit knee {side}"));
        all.insert(format!("limit ankle {side}"));
    }
    assert_eq!(fired, all);
    let weak = pz.weakness.iter().filter(|w| w.factor != 1.0).count();
    println!(
        "exam_3d.toml on DHondt (31 kg, 1.40 m): {} rules fired; {weak} muscles weakened, {} l_opt changed ({lopt:?})",
        fired.len(),
        lopt.len()
    );
    assert_eq!(weak, 92 - 2 * UNGROUPED.len());
    assert_eq!(lopt.len(), 2 * (1 + 2 + 5 + 2 + 1));
    check_in_opensim(test, &pz, &dir);
}

#[test]
fn bcn_cp1_exam_changes_only_the_intended_dhondt_muscles() {
    let test = "bcn_cp1_exam_changes_only_the_intended_dhondt_muscles";
    let Some((pz, dir)) = run(test, &root().join("../shared/data/cp/BCN_CP1/CE_BCN_CP1.xlsx")) else { return };
    let (fired, lopt) = check_rules(&pz);
    println!("CE_BCN_CP1.xlsx on DHondt (31 kg, 1.40 m): fired {fired:?}; l_opt changed {lopt:?}");
    assert!(fired.iter().any(|r| r.starts_with("weakness")) && fired.iter().any(|r| r.starts_with("contracture")), "{fired:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The eight written 3D models load in OpenSim 4.6 (opensim.Model +
/// initSystem) with every muscle parameter as personalization.json says
/// and the child's mass (scripts/check_personalized_models.py).
fn check_in_opensim(test: &str, pz: &Personalization, dir: &Path) {
    let out = dir.join("out");
    pz.write(&out).unwrap();
    let have = std::process::Command::new("python3").args(["-c", "import opensim"]).output().map(|o| o.status.success()).unwrap_or(false);
    if !have {
        println!("SKIP {test} (OpenSim part): python3 with the opensim module unavailable");
        return;
    }
    let o = std::process::Command::new("python3")
        .arg(root().join("scripts/check_personalized_models.py"))
        .arg(&out)
        .args(["--mass", "31"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    println!("{text}{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success() && text.trim_end().ends_with("OK"));
    for v in VARIANTS {
        assert!(text.contains(&format!("{v}: DH3D_{v}.osim loads; 276 muscle parameters equal")), "{v}");
    }
    std::fs::remove_dir_all(dir).unwrap();
}
