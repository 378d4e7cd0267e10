//! Gait events and walking speed from marker trajectories (Zeni et al. 2008, Gait & Posture
//! 27:710–714; `marker_events.rs`, `walking_speed.rs`):
//!
//! - a synthetic trial with known events (`fixtures/markers/`, written by
//!   `scripts/fixtures/make_marker_fixtures.py`), walked diagonally towards −X with marker gaps:
//!   every event where its markers are seen, none where a gap covers it, the speed, and the
//!   strides cut from its IK; always runs;
//! - BCN_CP1's trial 10 (../shared): the initial contacts detected from its .trc against the lab's
//!   own event sheet `timepoints_all_CP1.xlsx`, within 2 frames (20 ms);
//! - BCN_CP1's participant given only its four trials' .trc and IK files: strides, rejected
//!   strides of failed IK, mean ± SD and the measured speed. Both skip (SKIP line) without ../shared.

use predgait_study::dofs::Side;
use predgait_study::gait_cycle::{measured_gait, EventSource};
use predgait_study::ik_check::IkRanges;
use predgait_study::marker_events::{detect, MarkerNames};
use predgait_study::participant::read_participant;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn shared() -> Option<PathBuf> {
    let d = root().join("../shared/data/cp/BCN_CP1");
    d.join("gait_trials/markers/CP4_T0_10_gapFilled.trc").is_file().then_some(d)
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

#[test]
fn synthetic_trial_events_speed_and_strides() {
    let fx = root().join("fixtures/markers");
    let trc = predgait_osim::read_trc(&fx.join("synthetic_walk.trc")).unwrap();
    let ev = detect(&trc, &MarkerNames::default(), "synthetic_walk.trc").unwrap();
    assert_eq!(ev.frame.vertical, 1, "Y is vertical");
    let h = 20f64.to_radians();
    assert!(close(&ev.frame.forward, &[-h.cos(), 0.0, h.sin()], 1e-7), "walking direction {:?}", ev.frame.forward);
    let (l, r) = (&ev.sides[0], &ev.sides[1]);
    // Zeni's instants, and the landing 0.04 s later; the right one at 2.30 s lies in a gap of RHEE.
    assert!(close(&l.zeni_heel_strikes, &[0.80, 1.80, 2.80, 3.80], 1e-9), "{:?}", l.zeni_heel_strikes);
    assert!(close(&l.heel_strikes, &[0.84, 1.84, 2.84, 3.84], 1e-9), "{:?}", l.heel_strikes);
    assert!(close(&r.zeni_heel_strikes, &[0.30, 1.30, 3.30], 1e-9), "{:?}", r.zeni_heel_strikes);
    assert!(close(&r.heel_strikes, &[0.34, 1.34, 3.34], 1e-9), "{:?}", r.heel_strikes);
    // toe offs at 60 % of the stride
    assert!(close(&l.toe_offs, &[0.40, 1.40, 2.40, 3.40], 1e-9), "{:?}", l.toe_offs);
    assert!(close(&r.toe_offs, &[0.90, 1.90, 2.90, 3.90], 1e-9), "{:?}", r.toe_offs);
    assert!(ev.notes.is_empty(), "{:?}", ev.notes);

    // The participant: events from markers only, speed measured (1.0 m/s), strides cut.
    let dir = std::env::temp_dir().join(format!("predgait-marker-events-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let toml = format!(
        "[participant]\nid = \"SYN\"\ngait = [\"{ik}\"]\n\n[gait_events.\"{ik}\"]\nmarkers = \"{trc}\"\n",
        ik = fx.join("synthetic_walk_IK.mot").display(),
        trc = fx.join("synthetic_walk.trc").display()
    );
    std::fs::write(dir.join("SYN.toml"), toml).unwrap();
    let p = read_participant(&dir.join("SYN.toml")).unwrap();
    let t = &p.trials[0];
    assert_eq!(t.sources, [Some(EventSource::Markers), Some(EventSource::Markers)]);
    let v = p.measured_speed.unwrap();
    // 3 left strides + 1 right: the right heel strike lost in the RHEE gap joins two right
    // strides into one holding two toe offs, which is rejected
    assert_eq!(v.strides, 4, "{:?}", p.measured.used);
    assert_eq!(p.measured.rejected.len(), 1, "{:?}", p.measured.rejected);
    assert!(p.measured.rejected[0].contains("right stride 1.34–3.34 s: 2 toe offs"), "{}", p.measured.rejected[0]);
    assert!((v.speed - 1.0).abs() < 1e-6 && p.speed == v.speed, "speed {} m/s", v.speed);
    println!("synthetic trial: speed {:.7} m/s over {} strides ({:.2} s)", v.speed, v.strides, v.seconds);
    // every stride is one period of the IK's cosine, started at the landing
    let hip = &p.measured.curves[&("hip_flexion", Side::Left)];
    assert_eq!(hip.n_strides, 3);
    let worst = hip
        .mean
        .iter()
        .enumerate()
        .map(|(i, x)| (x - (10.0 + 20.0 * (std::f64::consts::TAU * i as f64 / 100.0).cos())).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.01, "hip flexion mean off the known curve by {worst}°");
    assert!(hip.sd.as_ref().unwrap().iter().all(|s| *s < 0.01), "identical strides have no SD");
    assert!(p.notes.iter().any(|n| n.contains("participant.model not given")), "{:?}", p.notes);
    // a stride with failed IK is rejected with a note
    let mut ranges = IkRanges::default();
    ranges.ranges.insert(("hip_flexion", Side::Left), [-30.0, 15.0]);
    let g = measured_gait(&p.trials, Some(&ranges), "SYN").unwrap();
    assert!(g.used.iter().all(|s| s.side == Side::Right), "every left stride reaches 30° hip flexion: {:?}", g.used);
    assert!(!g.curves.contains_key(&("hip_flexion", Side::Left)) && g.curves[&("hip_flexion", Side::Right)].n_strides == 1);
    assert_eq!(g.rejected.len(), 4, "{:?}", g.rejected);
    assert!(g.rejected[0].contains("hip_flexion left = 30.0°") && g.rejected[0].contains("failed IK"), "{}", g.rejected[0]);
    std::fs::remove_dir_all(&dir).ok();
}

/// The lab's initial contacts (s) of one trial from its event sheet: rows `Trial` = `<trial>_R`
/// or `_L`, columns `IC1`, `IC2`.
fn lab_sheet(path: &std::path::Path, trial: &str) -> [Vec<f64>; 2] {
    use calamine::{open_workbook_auto, Data, DataType, Reader};
    let mut wb = open_workbook_auto(path).unwrap();
    let name = wb.sheet_names()[0].clone();
    let range = wb.worksheet_range(&name).unwrap();
    let rows: Vec<&[Data]> = range.rows().collect();
    let col = |h: &str| rows[0].iter().position(|c| c.get_string() == Some(h)).unwrap_or_else(|| panic!("no column {h}"));
    let (tc, c1, c2) = (col("Trial"), col("IC1"), col("IC2"));
    let ics = |suffix: &str| -> Vec<f64> {
        let row = rows
            .iter()
            .find(|r| r[tc].get_string() == Some(format!("{trial}_{suffix}").as_str()))
            .unwrap_or_else(|| panic!("no row {trial}_{suffix}"));
        [c1, c2].iter().map(|&c| row[c].as_f64().expect("IC in seconds")).collect()
    };
    [ics("L"), ics("R")]
}

#[test]
fn bcn_cp1_initial_contacts_match_the_lab_sheet() {
    let name = "bcn_cp1_initial_contacts_match_the_lab_sheet";
    let Some(data) = shared() else {
        println!("SKIP {name}: ../shared/data/cp/BCN_CP1/gait_trials not found");
        return;
    };
    let g = data.join("gait_trials");
    let sheet = lab_sheet(&g.join("timepoints_all_CP1.xlsx"), "CP4_T0_10");
    let trc = predgait_osim::read_trc(&g.join("markers/CP4_T0_10_gapFilled.trc")).unwrap();
    let ev = detect(&trc, &MarkerNames::default(), "CP4_T0_10").unwrap();
    for (s, side) in ["left", "right"].iter().enumerate() {
        for &ic in &sheet[s] {
            let (k, t) = ev.sides[s]
                .heel_strikes
                .iter()
                .enumerate()
                .map(|(k, t)| (k, *t))
                .min_by(|a, b| (a.1 - ic).abs().total_cmp(&(b.1 - ic).abs()))
                .unwrap();
            let zeni = ev.sides[s].zeni_heel_strikes[k];
            println!(
                "BCN_CP1 trial 10 {side} IC: lab {ic:.2} s, detected {t:.2} s ({:+.0} ms; Zeni's instant {zeni:.2} s, {:+.0} ms)",
                (t - ic) * 1e3,
                (zeni - ic) * 1e3
            );
            assert!((t - ic).abs() <= 0.02 + 1e-9, "{side} initial contact {ic} s: nearest detected {t} s");
        }
    }
}

#[test]
fn bcn_cp1_strides_speed_and_mean_sd_from_markers_only() {
    let name = "bcn_cp1_strides_speed_and_mean_sd_from_markers_only";
    let Some(data) = shared() else {
        println!("SKIP {name}: ../shared/data/cp/BCN_CP1/gait_trials not found");
        return;
    };
    let g = data.join("gait_trials");
    let mut toml = format!(
        "[participant]\nid = \"BCN_CP1\"\nmodel = \"{}\"\ngait = [",
        data.join("../../../models/cp/BCN_CP1_PredSim.osim").display()
    );
    let trials = ["06", "07", "09", "10"];
    let ik = |side: &str, t: &str| g.join(format!("{side}_2D/CP4_T0_{t}_IK.mot")).display().to_string();
    toml +=
        &trials.iter().flat_map(|t| [format!("\"{}\"", ik("left", t)), format!("\"{}\"", ik("right", t))]).collect::<Vec<_>>().join(", ");
    toml += "]\n";
    for t in trials {
        for side in ["left", "right"] {
            toml += &format!(
                "\n[gait_events.\"{}\"]\nmarkers = \"{}\"\nsides = [\"{side}\"]\n",
                ik(side, t),
                g.join(format!("markers/CP4_T0_{t}_gapFilled.trc")).display()
            );
        }
    }
    let dir = std::env::temp_dir().join(format!("predgait-bcn-markers-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("BCN_CP1.toml"), &toml).unwrap();
    let p = read_participant(&dir.join("BCN_CP1.toml")).unwrap();
    let v = p.measured_speed.unwrap();
    let per_side = |s: Side| p.measured.used.iter().filter(|x| x.side == s).count();
    println!(
        "BCN_CP1 from markers: {} left + {} right strides, {} rejected, speed {:.3} m/s over {} strides ({:.2} s)",
        per_side(Side::Left),
        per_side(Side::Right),
        p.measured.rejected.len(),
        v.speed,
        v.strides,
        v.seconds
    );
    for r in &p.measured.rejected {
        println!("  rejected: {r}");
    }
    // trial 06's IK failed throughout (ankle near −180°): none of its strides is used
    assert!(p.measured.used.iter().all(|s| !p.trials[s.trial].file.to_string_lossy().contains("_06_")), "{:?}", p.measured.used);
    assert!(p.measured.rejected.iter().any(|r| r.contains("_06_") && r.contains("failed IK")), "{:?}", p.measured.rejected);
    assert!(per_side(Side::Left) >= 5 && per_side(Side::Right) >= 5, "the seed's five to ten strides per side");
    assert!(v.strides >= 4 && p.speed == v.speed);
    // The child's speed as PredSim imposed it (the workshop's participant file): 1.124 m/s.
    assert!((v.speed - 1.124).abs() < 0.1, "measured {} m/s", v.speed);
    // Against the lab's IK: the pelvis origin (pelvis_tx, walking along the lab's X either way)
    // over the same strides travels as far as the PSIS midpoint does.
    let (mut dist, mut secs) = (0.0, 0.0);
    for s in &p.measured.used {
        let st = predgait_osim::read_storage(&p.trials[s.trial].file).unwrap();
        let (t, x) = (st.time().unwrap(), st.series(st.column("pelvis_tx").unwrap()));
        let at = |u: f64| x[t.iter().position(|ti| (ti - u).abs() < 1e-6).expect("a heel strike at an IK frame")];
        dist += (at(s.end) - at(s.start)).abs();
        secs += s.end - s.start;
    }
    println!("  IK pelvis_tx over the same strides: {:.4} m/s (markers {:.4} m/s)", dist / secs, v.speed);
    assert!((v.speed - dist / secs).abs() < 0.005 * v.speed, "markers {} m/s, IK {} m/s", v.speed, dist / secs);
    for side in Side::BOTH {
        let k = &p.measured.curves[&("knee_flexion", side)];
        assert_eq!(k.n_strides, per_side(side));
        let sd = k.sd.as_ref().unwrap();
        let mean_sd = sd.iter().sum::<f64>() / sd.len() as f64;
        println!("  knee flexion {}: peak {:.1}°, mean SD {mean_sd:.1}°", side.name(), k.mean.iter().cloned().fold(f64::MIN, f64::max));
        assert!(mean_sd > 0.3 && mean_sd < 10.0, "stride-to-stride SD {mean_sd}°");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn marker_trial_errors_and_strides_beyond_the_ik() {
    let fx = root().join("fixtures/markers");
    let dir = std::env::temp_dir().join(format!("predgait-marker-errors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // the IK cut to 0.3–2.5 s, as labs export IK for part of the walk the cameras saw
    let ik = std::fs::read_to_string(fx.join("synthetic_walk_IK.mot")).unwrap();
    let keep = |l: &&str| l.split('\t').next().and_then(|t| t.parse::<f64>().ok()).is_none_or(|t| (0.3..=2.5).contains(&t));
    std::fs::write(dir.join("short_IK.mot"), ik.lines().filter(keep).collect::<Vec<_>>().join("\n") + "\n").unwrap();
    let trc = fx.join("synthetic_walk.trc");
    let toml = |events: &str, speed: &str| {
        format!("[participant]\nid = \"SYN\"\n{speed}gait = [\"short_IK.mot\"]\n\n[gait_events.\"short_IK.mot\"]\n{events}")
    };
    let read = |text: String| {
        std::fs::write(dir.join("P.toml"), text).unwrap();
        read_participant(&dir.join("P.toml"))
    };
    let p = read(toml(&format!("markers = \"{}\"\n", trc.display()), "speed = 1.2\n")).unwrap();
    assert_eq!(p.speed, 1.2, "a given speed is simulated");
    assert_eq!(p.measured.used.len(), 2, "left 0.84–1.84, right 0.34–1.34: {:?}", p.measured.used);
    let beyond: Vec<&String> = p.measured.rejected.iter().filter(|r| r.contains("beyond the IK's frames (0.30–2.50 s)")).collect();
    assert_eq!(beyond.len(), 3, "{:?}", p.measured.rejected);
    // IK only where no right stride fits: every right stride rejected, each reason named
    std::fs::write(
        dir.join("short_IK.mot"),
        ik.lines()
            .filter(|l| l.split('\t').next().and_then(|t| t.parse::<f64>().ok()).is_none_or(|t| (0.5..=2.5).contains(&t)))
            .collect::<Vec<_>>()
            .join("\n")
            + "\n",
    )
    .unwrap();
    let e = read(toml(&format!("markers = \"{}\"\n", trc.display()), "speed = 1.2\n")).unwrap_err().to_string();
    assert!(
        e.contains("gait_events: no right stride can be used: ") && e.contains("right stride 0.34–1.34 s: beyond the IK's frames"),
        "{e}"
    );
    std::fs::write(dir.join("short_IK.mot"), ik.lines().filter(keep).collect::<Vec<_>>().join("\n") + "\n").unwrap();
    // without a speed, two strides are fewer than the seed's four
    let e = read(toml(&format!("markers = \"{}\"\n", trc.display()), "")).unwrap_err().to_string();
    assert!(e.contains("P.toml: participant.speed: missing, and the marker trials give the speed over 2 strides only"), "{e}");
    // a marker file that is not there, and one without the heel markers
    let e = read(toml("markers = \"nowhere.trc\"\n", "speed = 1.2\n")).unwrap_err().to_string();
    assert!(e.contains("P.toml: gait_events.\"short_IK.mot\".markers: ") && e.contains("nowhere.trc"), "{e}");
    let text = std::fs::read_to_string(&trc).unwrap().replace("\tLHEE\t", "\tL_HEEL\t");
    std::fs::write(dir.join("renamed.trc"), text).unwrap();
    let e = read(toml("markers = \"renamed.trc\"\n", "speed = 1.2\n")).unwrap_err().to_string();
    assert!(e.contains("gait_events.\"short_IK.mot\".markers: ") && e.contains("no marker 'LHEE'"), "{e}");
    // named as the lab names them, the same events
    let q = read(toml("markers = \"renamed.trc\"\nheel_markers = [\"L_HEEL\", \"RHEE\"]\n", "speed = 1.2\n")).unwrap();
    assert_eq!((q.trials[0].left.clone(), q.trials[0].right.clone()), (p.trials[0].left.clone(), p.trials[0].right.clone()));
    std::fs::remove_dir_all(&dir).ok();
}
