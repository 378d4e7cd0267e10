//! Polynomial surrogates of every muscle's MTU length in the coordinates it
//! spans (moment arms from the same polynomial), fitted to the exact path
//! geometry — PredSim's approach (Falisse et al. 2019, J R Soc Interface).
//!
//! Sampling range (documented contract): each spanned, unlocked coordinate is
//! sampled quasi-randomly (Halton) over its *gait window* ([`GAIT_WINDOWS`]:
//! the ranges of motion PredSim fits its polynomials over, in degrees)
//! intersected with the coordinate's `.osim` range. Where a model uses the
//! opposite sign convention (e.g. knee flexion positive) so that the window
//! and the range barely overlap, the mirrored window is used. Coordinates
//! without a window use their `.osim` range (rotations limited to ±π).
//! Explicit ranges in [`SurrogateOptions::ranges`] override all of this.
//! Locked and non-spanned coordinates stay at their default values. Training
//! and validation sets are disjoint parts of the same sequence. The order is
//! the lowest in 3..=9 whose validation RMS of lengths and of moment arms are
//! both ≤ the tolerance (default 1 mm).

use crate::kinematics::{forward_kinematics, KinematicsData, Stage};
use crate::model::Model;
use crate::surrogate::{fit_auto_report, n_terms, sample_box, FitQuality, MtuSample, PolySurrogate, SurrogateError};
use num_dual::Dual64;
use std::fmt::Write;

/// Sampling windows (degrees) by coordinate name without the `_r`/`_l`
/// suffix: typical walking ranges of motion with margin, as used by PredSim
/// for its polynomial fits (Falisse et al. 2019; D'Hondt et al. 2024).
pub const GAIT_WINDOWS: &[(&str, f64, f64)] = &[
    ("hip_flexion", -50.0, 50.0),
    ("hip_adduction", -30.0, 30.0),
    ("hip_rotation", -30.0, 30.0),
    ("knee_angle", -90.0, 0.0),
    ("ankle_angle", -30.0, 30.0),
    ("subtalar_angle", -30.0, 30.0),
    ("mtj_angle", -30.0, 30.0),
    ("mtp_angle", -20.0, 50.0),
    ("lumbar_extension", -30.0, 30.0),
    ("lumbar_bending", -30.0, 30.0),
    ("lumbar_rotation", -30.0, 30.0),
];

/// The sampling range of coordinate `c` (radians or metres) and how it was chosen.
pub fn sampling_range(model: &Model, c: usize, overrides: &[(String, [f64; 2])]) -> ([f64; 2], &'static str) {
    let co = &model.coordinates[c];
    if let Some((_, r)) = overrides.iter().find(|(n, _)| *n == co.name) {
        return (*r, "override");
    }
    let base = co.name.strip_suffix("_r").or_else(|| co.name.strip_suffix("_l")).unwrap_or(&co.name);
    let osim = if co.motion_type == predgait_osim::MotionType::Translational {
        co.range
    } else {
        [co.range[0].max(-std::f64::consts::PI), co.range[1].min(std::f64::consts::PI)]
    };
    if let Some(&(_, lo, hi)) = GAIT_WINDOWS.iter().find(|(n, _, _)| *n == base) {
        let (lo, hi) = (lo.to_radians(), hi.to_radians());
        let clip = |a: f64, b: f64| [a.max(osim[0]), b.min(osim[1])];
        let direct = clip(lo, hi);
        if direct[1] - direct[0] >= 0.5 * (hi - lo) {
            return (direct, "gait window");
        }
        let mirrored = clip(-hi, -lo);
        if mirrored[1] - mirrored[0] >= 0.5 * (hi - lo) {
            return (mirrored, "mirrored gait window");
        }
    }
    (osim, ".osim range")
}

/// Settings of the fit.
#[derive(Debug, Clone)]
pub struct SurrogateOptions {
    /// RMS tolerance on lengths and moment arms (m).
    pub tolerance: f64,
    pub min_order: usize,
    pub max_order: usize,
    /// Training samples per polynomial term of the highest order tried.
    pub samples_per_term: usize,
    /// Cap on training samples per muscle.
    pub max_training: usize,
    /// Validation samples per muscle.
    pub validation: usize,
    /// Explicit sampling ranges by coordinate name (radians or metres).
    pub ranges: Vec<(String, [f64; 2])>,
}

impl Default for SurrogateOptions {
    fn default() -> Self {
        SurrogateOptions {
            tolerance: 1e-3,
            min_order: 3,
            max_order: 9,
            samples_per_term: 4,
            max_training: 4000,
            validation: 400,
            ranges: Vec::new(),
        }
    }
}

/// One muscle's surrogate and its validation quality.
#[derive(Debug, Clone)]
pub struct MuscleSurrogate {
    pub muscle: String,
    /// Names of the surrogate's input coordinates, in input order.
    pub coordinates: Vec<String>,
    /// Model indices of the input coordinates.
    pub coordinate_indices: Vec<usize>,
    pub poly: PolySurrogate,
    pub quality: FitQuality,
    pub n_terms: usize,
    pub tolerance_reached: bool,
    /// Conditional path points that switch inside the sampling range (the
    /// exact length is discontinuous there, which limits any smooth fit).
    pub discontinuities: Vec<String>,
}

/// Surrogates of all muscles of a model.
#[derive(Debug, Clone)]
pub struct SurrogateSet {
    pub muscles: Vec<MuscleSurrogate>,
    pub sampling_description: String,
    pub tolerance: f64,
}

impl SurrogateSet {
    /// A readable table of the fit quality per muscle.
    pub fn report(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "polynomial MTU-length surrogates (tolerance {:.1e} m RMS on lengths and moment arms)", self.tolerance);
        let _ = writeln!(s, "{}\n", self.sampling_description);
        let _ = writeln!(
            s,
            "{:<22} {:>5} {:>6} {:>11} {:>11} {:>11} {:>11}  coordinates",
            "muscle", "order", "terms", "l RMS (m)", "l max (m)", "r RMS (m)", "r max (m)"
        );
        for m in &self.muscles {
            let _ = writeln!(
                s,
                "{:<22} {:>5} {:>6} {:>11.2e} {:>11.2e} {:>11.2e} {:>11.2e}  {}{}",
                m.muscle,
                m.quality.order,
                m.n_terms,
                m.quality.length_rms,
                m.quality.length_max,
                m.quality.moment_arm_rms,
                m.quality.moment_arm_max,
                m.coordinates.join(","),
                if m.tolerance_reached { "" } else { "  TOLERANCE NOT REACHED" }
            );
            for d in &m.discontinuities {
                let _ = writeln!(s, "{:<22} conditional path point {d}", "");
            }
        }
        let missed = self.muscles.iter().filter(|m| !m.tolerance_reached).count();
        let _ = writeln!(s, "{} of {} muscles within tolerance", self.muscles.len() - missed, self.muscles.len());
        s
    }
}

/// One line per sampled coordinate: its range and how it was chosen.
fn sampling_table(model: &Model, overrides: &[(String, [f64; 2])]) -> String {
    let mut used: Vec<usize> =
        model.muscles.iter().flat_map(|m| m.spanned_coordinates.iter().copied()).filter(|&c| !model.coordinates[c].locked).collect();
    used.sort_unstable();
    used.dedup();
    let mut s = String::from("sampling ranges (Halton; other coordinates at default):");
    for c in used {
        let (r, how) = sampling_range(model, c, overrides);
        let _ = write!(s, "\n  {:<22} [{:>9.4}, {:>9.4}]  ({how})", model.coordinates[c].name, r[0], r[1]);
    }
    s
}

/// Exact length and moment arms (about `coords`) of muscle `k` at `q`.
pub fn exact_length_and_moment_arms(
    model: &Model,
    k: usize,
    q: &[f64],
    coords: &[usize],
    kin: &mut KinematicsData<Dual64>,
    buf: &mut Vec<crate::math::Vec3<Dual64>>,
) -> (f64, Vec<f64>) {
    let path = &model.muscles[k].path;
    let mut qd: Vec<Dual64> = q.iter().map(|&v| Dual64::from(v)).collect();
    if coords.is_empty() {
        forward_kinematics(model, &qd, &[], &[], Stage::Position, kin);
        return (path.length(model, &qd, kin, buf).re, vec![]);
    }
    let mut length = 0.0;
    let mut arms = Vec::with_capacity(coords.len());
    for &c in coords {
        qd[c] = Dual64::new(q[c], 1.0);
        forward_kinematics(model, &qd, &[], &[], Stage::Position, kin);
        let l = path.length(model, &qd, kin, buf);
        length = l.re;
        arms.push(-l.eps);
        qd[c] = Dual64::from(q[c]);
    }
    (length, arms)
}

/// The inputs of muscle `k`'s surrogate: the coordinates it spans that are
/// not locked, in model order.
pub fn surrogate_inputs(model: &Model, k: usize) -> Vec<usize> {
    model.muscles[k].spanned_coordinates.iter().copied().filter(|&c| !model.coordinates[c].locked).collect()
}

/// Fit a surrogate for every muscle of the model.
pub fn fit_model_surrogates(model: &Model, opts: &SurrogateOptions) -> Result<SurrogateSet, SurrogateError> {
    let mut kin = KinematicsData::<Dual64>::new(model);
    let mut buf = Vec::new();
    let mut out = Vec::new();
    for (k, m) in model.muscles.iter().enumerate() {
        let coords = surrogate_inputs(model, k);
        let (lo, hi): (Vec<f64>, Vec<f64>) = coords.iter().map(|&c| sampling_range(model, c, &opts.ranges).0).map(|r| (r[0], r[1])).unzip();
        let n = coords.len();
        let top = (opts.min_order..=opts.max_order).rev().find(|&o| n_terms(n, o) <= 1000).unwrap_or(opts.min_order);
        let n_train = (n_terms(n, top) * opts.samples_per_term).clamp(50, opts.max_training);
        let sample = |pts: Vec<Vec<f64>>, kin: &mut KinematicsData<Dual64>, buf: &mut Vec<_>| -> Vec<MtuSample> {
            pts.into_iter()
                .map(|x| {
                    let mut q = model.default_q();
                    for (i, &c) in coords.iter().enumerate() {
                        q[c] = x[i];
                    }
                    let (length, moment_arms) = exact_length_and_moment_arms(model, k, &q, &coords, kin, buf);
                    MtuSample { q: x, length, moment_arms }
                })
                .collect()
        };
        let training = sample(sample_box(&lo, &hi, n_train, 0), &mut kin, &mut buf);
        let validation = sample(sample_box(&lo, &hi, opts.validation, n_train + 1), &mut kin, &mut buf);
        let fit = fit_auto_report(&training, &validation, opts.min_order..=opts.max_order, opts.tolerance)?;
        out.push(MuscleSurrogate {
            muscle: m.name.clone(),
            coordinates: coords.iter().map(|&c| model.coordinates[c].name.clone()).collect(),
            coordinate_indices: coords.clone(),
            n_terms: fit.surrogate.n_terms(),
            poly: fit.surrogate,
            quality: fit.quality,
            tolerance_reached: fit.tolerance_reached,
            discontinuities: m
                .path
                .points
                .iter()
                .filter_map(|p| match &p.kind {
                    crate::geometry_path::PointKind::Conditional { coordinate, range, .. } => {
                        let i = coords.iter().position(|c| c == coordinate)?;
                        let inside: Vec<String> = range
                            .iter()
                            .filter(|&&b| b > lo[i] && b < hi[i])
                            .map(|b| format!("{}={b:.4}", model.coordinates[*coordinate].name))
                            .collect();
                        (!inside.is_empty()).then(|| format!("{} switches at {}", p.name, inside.join(" and ")))
                    }
                    _ => None,
                })
                .collect(),
        });
    }
    Ok(SurrogateSet { muscles: out, sampling_description: sampling_table(model, &opts.ranges), tolerance: opts.tolerance })
}
