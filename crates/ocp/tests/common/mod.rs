//! Helpers shared by the transcription's derivative tests.
use predgait_ocp::transcription::GaitNlp;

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
