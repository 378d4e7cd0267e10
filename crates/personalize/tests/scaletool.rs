//! predgait's scaled GEN against OpenSim 4.6's own ScaleTool (issue 24, item 4).
//!
//! The fixture fixtures/personalize/scaletool_dhondt.json comes from
//! scripts/fixtures/make_scaletool_fixtures.py: the ScaleTool (manual
//! scaling, uniform factor s = 1.40/1.70 on every body, preserve mass
//! distribution, subject mass 31 kg) applied to
//! ../shared/models/predsim/DHondt_et_al_2024_3seg.osim and evaluated at 12
//! seeded random states. Here `personalize` scales the same generic model to
//! the same child (mass 31 kg, height 1.40 m, model_height 1.70 m) and its GEN
//! is evaluated with predgait's kinematics and muscle geometry.
//!
//! Agreed (same math): body origins and rotations, markers, muscle-tendon
//! lengths and moment arms at every state (the root translated by up to 1 m,
//! so the pelvis translations' meaning is part of it); body masses, mass
//! centres, inertias; optimal fibre and tendon slack lengths (the ScaleTool
//! multiplies them by the MTU length ratio, which uniform scaling makes s);
//! the functions of ground_pelvis's translation axes (the identity in both).
//!
//! Deliberate differences (README, "Personalization"), tested against
//! predgait's rule, with the ScaleTool's value checked to be the generic one:
//! max isometric forces × r^(2/3) (seed eq. 4; the ScaleTool leaves them),
//! contact sphere locations and radii × s and SmoothSphereHalfSpaceForce
//! stiffness × r/s² (the ScaleTool leaves the contact geometry and forces
//! unscaled, so its spheres stay where the adult's foot had them).
//!
//! Needs only the fixture and ../shared's generic model (SKIP line otherwise).
use predgait_model::force_elements::ForceElements;
use predgait_model::kinematics::{forward_kinematics, KinematicsData, Stage};
use predgait_model::math::Vec3;
use predgait_model::path::muscle_geometry;
use predgait_model::Model;
use predgait_personalize::*;
use serde_json::Value;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The fixture and the generic model's path; None (SKIP printed) when the
/// generic model is absent.
fn fixture(test: &str) -> Option<(Value, PathBuf)> {
    let p = root().join("fixtures/personalize/scaletool_dhondt.json");
    let fx: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))).unwrap();
    let model = root().join(fx["source"].as_str().unwrap());
    if !model.exists() {
        println!("SKIP {test}: {} is absent", model.display());
        return None;
    }
    Some((fx, model))
}

/// The generic model and predgait's GEN for the fixture's child, through the
/// whole personalization (participant file, exam, `personalize`).
fn generic_and_gen(fx: &Value, model: &std::path::Path, test: &str) -> (Model, Model) {
    let st = &fx["scale_tool"];
    let (mass, height, h0) =
        (st["subject_mass"].as_f64().unwrap(), st["subject_height"].as_f64().unwrap(), st["generic_height"].as_f64().unwrap());
    let dir = std::env::temp_dir().join(format!("predgait-scaletool-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("e.csv"), "strength_Knfl_R,3\n").unwrap();
    let p = dir.join("p.toml");
    std::fs::write(
        &p,
        format!(
            "[participant]\nid = \"S\"\nmodel = \"{}\"\nmass = {mass:?}\nheight = {height:?}\nmodel_height = {h0:?}\nspeed = 1\nexam = \"e.csv\"\n",
            model.display()
        ),
    )
    .unwrap();
    let pz = personalize(&read_participant(&p).unwrap(), &Options::default()).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    // The GEN variant's .osim text is the model `gen` was loaded from.
    let text = &pz.variants.iter().find(|v| v.name == "GEN").unwrap().osim;
    let reloaded = Model::from_osim(&predgait_osim::parse_osim(&text.render(), &text.file).unwrap()).unwrap();
    assert_eq!(reloaded.mass(), pz.gen.mass());
    (predgait_model::load_model(model).unwrap(), pz.gen)
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

fn vec3(v: &Value) -> [f64; 3] {
    let a = v.as_array().unwrap();
    [num(&a[0]), num(&a[1]), num(&a[2])]
}

/// Worst difference of a quantity and where.
#[derive(Default)]
struct Worst {
    value: f64,
    at: String,
}

impl Worst {
    fn see(&mut self, err: f64, at: impl FnOnce() -> String) {
        if err > self.value || err.is_nan() {
            self.value = if err.is_nan() { f64::INFINITY } else { err };
            self.at = at();
        }
    }
}

#[test]
fn scaled_gen_geometry_equals_scaletool_at_random_states() {
    let test = "scaled_gen_geometry_equals_scaletool_at_random_states";
    let Some((fx, model)) = fixture(test) else { return };
    let (_, gen) = generic_and_gen(&fx, &model, test);
    let names: Vec<&str> = fx["coordinates"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert_eq!(gen.coordinates.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(), names);
    let (mut pos, mut rot, mut marker, mut len, mut len_wrap, mut arm, mut arm_wrap) =
        (Worst::default(), Worst::default(), Worst::default(), Worst::default(), Worst::default(), Worst::default(), Worst::default());
    let mut kin = KinematicsData::<f64>::new(&gen);
    let states = fx["states"].as_array().unwrap();
    let mut max_translation: f64 = 0.0;
    for (si, s) in states.iter().enumerate() {
        let mut q = vec![0.0; gen.n_coordinates()];
        for (c, v) in s["q"].as_object().unwrap() {
            q[gen.coordinate(c).unwrap()] = num(v);
            if c.starts_with("pelvis_t") {
                max_translation = max_translation.max(num(v).abs());
            }
        }
        forward_kinematics(&gen, &q, &[], &[], Stage::Position, &mut kin);
        for (b, want) in s["bodies"].as_object().unwrap() {
            let x = &kin.x_ground[gen.body(b).unwrap()];
            let p = vec3(&want["position"]);
            let r = want["rotation"].as_array().unwrap();
            for i in 0..3 {
                pos.see((x.translation[i] - p[i]).abs(), || format!("state {si} body {b}"));
                let row = vec3(&r[i]);
                for (j, rij) in row.iter().enumerate() {
                    rot.see((x.rotation.0[i][j] - rij).abs(), || format!("state {si} body {b}"));
                }
            }
        }
        for (m, want) in s["markers"].as_object().unwrap() {
            let mk = gen.markers.iter().find(|k| &k.name == m).unwrap();
            let p = kin.station_position(mk.body, &Vec3::from_f64(mk.location));
            let w = vec3(want);
            for k in 0..3 {
                marker.see((p[k] - w[k]).abs(), || format!("state {si} marker {m}"));
            }
        }
        let geo = muscle_geometry(&gen, &q, &vec![0.0; q.len()]);
        for (m, want) in s["muscles"].as_object().unwrap() {
            let mi = gen.muscle(m).unwrap();
            let wrapping = want["wrapping"].as_bool().unwrap();
            let d = (geo.length[mi] - num(&want["length"])).abs();
            if wrapping { &mut len_wrap } else { &mut len }.see(d, || format!("state {si} muscle {m}"));
            // With an active wrap, computeMomentArm (virtual work) is not
            // −∂l/∂q of OpenSim's own length: there the fixture's central
            // differences of the length are the reference (as in crates/model's
            // OpenSim fixtures).
            let arms = if wrapping { &want["moment_arms_cd"] } else { &want["moment_arms"] }.as_object().unwrap();
            for (c, co) in gen.coordinates.iter().enumerate() {
                let w = arms.get(&co.name).map(num).unwrap_or(0.0);
                let got = geo.moment_arms[mi].iter().find(|(k, _)| *k == c).map(|x| x.1).unwrap_or(0.0);
                if wrapping { &mut arm_wrap } else { &mut arm }.see((got - w).abs(), || format!("state {si} muscle {m} about {}", co.name));
            }
        }
    }
    println!(
        "scaled DHondt (s = {:.6}, {} kg) against OpenSim 4.6 ScaleTool, {} states (|pelvis translations| up to {max_translation:.2} m): max |Δ| body origins {:.2e} m ({}), rotations {:.2e}, markers {:.2e} m, MTU lengths {:.2e} m ({}), wrapped {:.2e} m, moment arms {:.2e} m ({}), wrapping {:.2e} m",
        num(&fx["scale_tool"]["scale_factor"]),
        num(&fx["scale_tool"]["subject_mass"]),
        states.len(),
        pos.value,
        pos.at,
        rot.value,
        marker.value,
        len.value,
        len.at,
        len_wrap.value,
        arm.value,
        arm.at,
        arm_wrap.value
    );
    assert!(states.len() >= 10 && max_translation > 0.5, "the states must translate the root");
    // Same math on both sides: round-off only (the unscaled model's own
    // agreement, crates/model/tests/opensim_fixtures.rs, is at this level
    // too). Wrapping moment arms are against central differences of
    // OpenSim's length (step 1e-6: round-off ~1e-10 m).
    assert!(pos.value <= 1e-12, "body origin {:.3e} m at {}", pos.value, pos.at);
    assert!(rot.value <= 1e-12, "rotation {:.3e} at {}", rot.value, rot.at);
    assert!(marker.value <= 1e-12, "marker {:.3e} m at {}", marker.value, marker.at);
    assert!(len.value <= 1e-12, "MTU length {:.3e} m at {}", len.value, len.at);
    assert!(arm.value <= 1e-12, "moment arm {:.3e} m at {}", arm.value, arm.at);
    assert!(len_wrap.value <= 1e-12, "wrapped MTU length {:.3e} m at {}", len_wrap.value, len_wrap.at);
    assert!(arm_wrap.value <= 1e-9, "wrapped moment arm {:.3e} m at {}", arm_wrap.value, arm_wrap.at);
}

/// Relative difference.
fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / b.abs().max(a.abs())
    }
}

#[test]
fn scaled_gen_parameters_and_root_translations_equal_scaletool() {
    let test = "scaled_gen_parameters_and_root_translations_equal_scaletool";
    let Some((fx, model)) = fixture(test) else { return };
    let (generic, gen) = generic_and_gen(&fx, &model, test);
    let (mut mass, mut com, mut inertia, mut lopt, mut lts) =
        (Worst::default(), Worst::default(), Worst::default(), Worst::default(), Worst::default());
    for (b, want) in fx["bodies"].as_object().unwrap() {
        let body = &gen.bodies[gen.body(b).unwrap()];
        mass.see(rel(body.mass, num(&want["mass"])), || b.clone());
        let c = vec3(&want["mass_center"]);
        for k in 0..3 {
            com.see((body.mass_center[k] - c[k]).abs(), || b.clone());
        }
        // OpenSim's <inertia>: Ixx Iyy Izz Ixy Ixz Iyz (relative to the largest moment).
        let w: Vec<f64> = want["inertia"].as_array().unwrap().iter().map(num).collect();
        let i = &body.inertia;
        let ours = [i[0][0], i[1][1], i[2][2], i[0][1], i[0][2], i[1][2]];
        let scale = w[..3].iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        for k in 0..6 {
            inertia.see((ours[k] - w[k]).abs() / scale, || b.clone());
        }
    }
    assert_eq!(fx["bodies"].as_object().unwrap().len(), gen.bodies.len() - 1);
    for (m, want) in fx["muscles"].as_object().unwrap() {
        let mu = &gen.muscles[gen.muscle(m).unwrap()];
        lopt.see(rel(mu.optimal_fiber_length, num(&want["optimal_fiber_length"])), || m.clone());
        lts.see(rel(mu.tendon_slack_length, num(&want["tendon_slack_length"])), || m.clone());
    }
    assert_eq!(fx["muscles"].as_object().unwrap().len(), gen.muscles.len());
    let total = rel(gen.mass(), num(&fx["total_mass"]));
    // The coordinates' meaning: ground_pelvis's translation axes are driven by
    // pelvis_tx/ty/tz with the identity (LinearFunction 1 0) in the ScaleTool's
    // model; predgait's must give the same value at each sample point (and
    // differ from a length-scaled function, s·q, at each non-zero one).
    let s = num(&fx["scale_tool"]["scale_factor"]);
    let joint = gen.joints.iter().find(|j| j.name == "ground_pelvis").unwrap();
    let mut n_points = 0;
    for (axis, want) in fx["ground_pelvis_translations"].as_object().unwrap() {
        let slot: usize = axis.strip_prefix("translation").unwrap().parse::<usize>().unwrap() - 1;
        let ax = joint.translations.iter().find(|a| a.slot == slot).unwrap_or_else(|| panic!("ground_pelvis {axis}"));
        let coord = want["coordinates"][0].as_str().unwrap();
        assert_eq!(ax.coordinate.map(|c| gen.coordinates[c].name.as_str()), Some(coord), "{axis}");
        assert_eq!(want["function"], "LinearFunction");
        for pt in want["values"].as_array().unwrap() {
            let (x, y) = (num(&pt[0]), num(&pt[1]));
            let ours = ax.function.value(x);
            assert!((ours - y).abs() <= 1e-15, "ground_pelvis {axis}({x}) = {ours}, ScaleTool {y}");
            assert!(x == 0.0 || (y - s * x).abs() > 0.1 * x.abs(), "the sample must tell the identity from s·q");
            n_points += 1;
        }
    }
    // The generic model's masses, to show the scaling did something.
    let r = gen.mass() / generic.mass();
    println!(
        "scaled DHondt against OpenSim 4.6 ScaleTool ({:.3} kg → {:.3} kg, r = {r:.6}): max rel |Δ| body masses {:.2e} ({}), total mass {total:.2e}, inertias {:.2e} of the largest moment ({}), mass centres {:.2e} m; optimal fibre lengths {:.2e} ({}), tendon slack lengths {:.2e} ({}); ground_pelvis translations equal at {n_points} points",
        generic.mass(),
        gen.mass(),
        mass.value,
        mass.at,
        inertia.value,
        inertia.at,
        com.value,
        lopt.value,
        lopt.at,
        lts.value,
        lts.at
    );
    assert!(n_points == 15);
    assert!(mass.value <= 1e-13 && total <= 1e-13, "body mass {:.3e} at {}, total {total:.3e}", mass.value, mass.at);
    assert!(inertia.value <= 1e-13, "inertia {:.3e} at {}", inertia.value, inertia.at);
    assert!(com.value <= 1e-15, "mass centre {:.3e} m at {}", com.value, com.at);
    assert!(
        lopt.value <= 1e-13 && lts.value <= 1e-13,
        "optimal fibre {:.3e} at {}, tendon slack {:.3e} at {}",
        lopt.value,
        lopt.at,
        lts.value,
        lts.at
    );
}

/// Where predgait deliberately differs from the ScaleTool: the fixture's
/// values are the generic model's (the ScaleTool leaves them), predgait's
/// follow its documented rules (crates/personalize/src/scaling.rs).
#[test]
fn deliberate_differences_follow_predgaits_rules() {
    let test = "deliberate_differences_follow_predgaits_rules";
    let Some((fx, model)) = fixture(test) else { return };
    let (generic, gen) = generic_and_gen(&fx, &model, test);
    let s = num(&fx["scale_tool"]["scale_factor"]);
    let r = num(&fx["scale_tool"]["subject_mass"]) / generic.mass();
    // Max isometric force: seed eq. 4, F_max ∝ M^(2/3); ScaleTool: unchanged.
    let (mut f_tool, mut f_rule): (f64, f64) = (0.0, 0.0);
    for (m, want) in fx["muscles"].as_object().unwrap() {
        let k = gen.muscle(m).unwrap();
        let g = generic.muscles[k].max_isometric_force;
        f_tool = f_tool.max(rel(num(&want["max_isometric_force"]), g));
        f_rule = f_rule.max(rel(gen.muscles[k].max_isometric_force, g * r.powf(2.0 / 3.0)));
    }
    // Contact: spheres × s (location, radius), stiffness × r/s²; ScaleTool: unchanged.
    let (fa, fb) = (ForceElements::from_model(&generic).unwrap(), ForceElements::from_model(&gen).unwrap());
    let (mut c_tool, mut c_rule): (f64, f64) = (0.0, 0.0);
    let contact = fx["contact"].as_object().unwrap();
    assert_eq!(contact.len(), fb.contacts.len());
    for (name, want) in contact {
        let a = fa.contacts.iter().find(|c| &c.name == name).unwrap_or_else(|| panic!("{name}"));
        let b = fb.contacts.iter().find(|c| &c.name == name).unwrap();
        let loc = vec3(&want["location"]);
        c_tool = c_tool.max(rel(num(&want["radius"]), a.params.radius)).max(rel(num(&want["stiffness"]), a.params.stiffness));
        c_rule = c_rule.max(rel(b.params.radius, s * a.params.radius)).max(rel(b.params.stiffness, a.params.stiffness * r / (s * s)));
        for k in 0..3 {
            c_tool = c_tool.max((loc[k] - a.location_in_body[k]).abs());
            c_rule = c_rule.max((b.location_in_body[k] - s * a.location_in_body[k]).abs());
        }
    }
    println!(
        "deliberate differences (s = {s:.6}, r = {r:.6}): F_max ScaleTool/generic − 1 ≤ {f_tool:.1e}, predgait against generic × r^(2/3) ≤ {f_rule:.1e}; contact (radius, stiffness rel., location m) ScaleTool against generic ≤ {c_tool:.1e}, predgait against radius, location × s and stiffness × r/s² ≤ {c_rule:.1e}"
    );
    assert!(f_tool == 0.0 && c_tool == 0.0, "the ScaleTool was expected to leave F_max and contact alone");
    assert!(f_rule <= 1e-14 && c_rule <= 1e-14);
}
