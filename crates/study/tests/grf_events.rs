//! Heel strikes detected from a GRF file (participant TOML `grf = …`) equal the known onsets, and the
//! resulting gait cycles equal those from typed-in events.

use predgait_study::participant::read_participant;
use std::fmt::Write as _;

const RIGHT: [f64; 3] = [0.1, 1.2, 2.3];
const LEFT: [f64; 3] = [0.65, 1.75, 2.85];

/// Vertical force of one foot: a linear ramp through 20 N at each heel strike (so linear
/// interpolation finds the onset exactly), 600 N plateau, unloaded 0.7 s after the strike.
fn force(t: f64, strikes: &[f64]) -> f64 {
    strikes.iter().map(|&hs| if t < hs + 0.7 { (20.0 + 10_000.0 * (t - hs)).clamp(0.0, 600.0) } else { 0.0 }).fold(0.0, f64::max)
}

#[test]
fn heel_strikes_from_grf_match_known_onsets() {
    let dir = std::env::temp_dir().join(format!("predgait-grf-events-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut ik = String::from("ik\nversion=1\ninDegrees=yes\nendheader\ntime\thip_flexion_l\thip_flexion_r\n");
    for i in 0..=300 {
        let t = i as f64 * 0.01;
        let _ = writeln!(ik, "{t:.3}\t{:.6}\t{:.6}", 20.0 * (5.7 * t).sin(), 20.0 * (5.7 * t + 1.0).cos());
    }
    std::fs::write(dir.join("walk_IK.mot"), ik).unwrap();
    // 1 kHz forces, from before the IK trial to after it (onsets outside the trial are ignored)
    let mut grf = String::from("grf\nversion=1\ninDegrees=no\nendheader\ntime\tplate1_vy\tplate2_vy\n");
    let mut extra_right = RIGHT.to_vec();
    extra_right.push(3.4);
    for i in 0..=3600 {
        let t = -0.3 + i as f64 * 0.001;
        let _ = writeln!(grf, "{t:.4}\t{:.6}\t{:.6}", force(t, &extra_right), force(t, &LEFT));
    }
    std::fs::write(dir.join("walk_grf.mot"), grf).unwrap();
    let toml = |events: &str| {
        format!("[participant]\nid = \"X\"\nspeed = 1.1\ngait = [\"walk_IK.mot\"]\n\n[gait_events.\"walk_IK.mot\"]\n{events}")
    };
    std::fs::write(dir.join("grf.toml"), toml("grf = \"walk_grf.mot\"\ngrf_left = \"plate2_vy\"\ngrf_right = \"plate1_vy\"\n")).unwrap();
    let p = read_participant(&dir.join("grf.toml")).unwrap();
    let worst =
        p.trials[0].left.iter().zip(&LEFT).chain(p.trials[0].right.iter().zip(&RIGHT)).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert_eq!((p.trials[0].left.len(), p.trials[0].right.len()), (3, 3), "{:?}", p.trials[0]);
    assert!(worst < 1e-9, "onsets off by {worst}");
    // the same cycles as with typed-in events
    std::fs::write(dir.join("typed.toml"), toml("left = [0.65, 1.75, 2.85]\nright = [0.1, 1.2, 2.3]\n")).unwrap();
    let q = read_participant(&dir.join("typed.toml")).unwrap();
    let a = predgait_study::gait_cycle::measured_gait(&p.trials, None, "grf").unwrap();
    let b = predgait_study::gait_cycle::measured_gait(&q.trials, None, "typed").unwrap();
    for (k, c) in &a.curves {
        let d = c.mean.iter().zip(&b.curves[k].mean).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(d < 1e-6, "{k:?}: {d}");
    }
    // errors name the file, the trial and the column
    std::fs::write(dir.join("bad.toml"), toml("grf = \"walk_grf.mot\"\ngrf_left = \"plate9_vy\"\ngrf_right = \"plate1_vy\"\n")).unwrap();
    let e = read_participant(&dir.join("bad.toml")).unwrap_err().to_string();
    assert!(e.contains("bad.toml") && e.contains("walk_IK.mot") && e.contains("no column 'plate9_vy'"), "{e}");
    std::fs::write(dir.join("bad2.toml"), toml("grf = \"walk_grf.mot\"\ngrf_right = \"plate1_vy\"\n")).unwrap();
    let e = read_participant(&dir.join("bad2.toml")).unwrap_err().to_string();
    assert!(e.contains("grf_left: missing"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
    println!("GRF onsets: 6 heel strikes within {worst:.1e} s of the known times");
}
