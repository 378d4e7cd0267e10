//! Helpers shared by the transcription's tests.
#![allow(dead_code)] // each test crate uses its own subset
use predgait_ocp::setup::DistanceSpec;
use predgait_ocp::transcription::GaitNlp;
use std::path::PathBuf;

/// A file of ../shared (relative to it), or None with a printed SKIP line
/// naming `what` where it is absent (a fresh clone elsewhere).
pub fn shared(rel: &str, what: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared").join(rel);
    if p.exists() {
        Some(p)
    } else {
        println!("SKIP {what}: {} absent", p.display());
        None
    }
}

/// A non-trivial point: the guess perturbed inside the bounds.
pub fn perturbed_guess(nlp: &GaitNlp) -> Vec<f64> {
    let (lo, hi) = nlp.variable_bounds();
    nlp.guess
        .iter()
        .enumerate()
        .map(|(i, &g)| {
            let w = (hi[i] - lo[i]).min(2.0);
            (g + 0.05 * w * ((i as f64 * 0.77).sin())).clamp(lo[i], hi[i])
        })
        .collect()
}

/// A distance constraint between the feet (0.09–2 m in the transverse
/// plane, one point off the body origin), which adds its own derivative entries.
pub fn feet_apart() -> DistanceSpec {
    DistanceSpec { body_a: "calcn_r".into(), point_a: [0.05, 0.0, 0.0], body_b: "calcn_l".into(), point_b: [0.0; 3], min: 0.09, max: 2.0 }
}
