//! Agreement between simulated and mean measured kinematics (seed, "Outcome measures and statistical
//! analysis"): root-mean-square difference (degrees) and Pearson correlation per DOF, their means over
//! sagittal and non-sagittal DOFs, median and interquartile range across participants, and the
//! minimal important differences used to interpret model differences.

/// Minimal important difference of RMSD, degrees (seed ref. 44).
pub const MID_RMSD_DEG: f64 = 1.6;
/// Difference in Pearson r deemed practically relevant by the seed.
pub const MID_R: f64 = 0.05;

/// Root-mean-square difference √(Σ(aᵢ − bᵢ)²/n) of two equally long curves.
pub fn rmsd(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "rmsd: curves of different length");
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

/// Pearson product-moment correlation; `None` when either curve is constant (r undefined).
pub fn pearson_r(a: &[f64], b: &[f64]) -> Option<f64> {
    assert_eq!(a.len(), b.len(), "pearson_r: curves of different length");
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        let (dx, dy) = (x - ma, y - mb);
        sab += dx * dy;
        saa += dx * dx;
        sbb += dy * dy;
    }
    if saa == 0.0 || sbb == 0.0 {
        return None;
    }
    Some((sab / (saa.sqrt() * sbb.sqrt())).clamp(-1.0, 1.0))
}

/// Arithmetic mean, `None` for no values.
pub fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Quantile with linear interpolation between order statistics (numpy's default, Hyndman–Fan type 7):
/// position h = (n − 1)·q in the sorted values.
pub fn quantile(values: &[f64], q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut s = values.to_vec();
    s.sort_by(f64::total_cmp);
    let h = (s.len() - 1) as f64 * q;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(s.len() - 1);
    Some(s[lo] + (h - lo as f64) * (s[hi] - s[lo]))
}

/// Median and quartiles of a metric across participants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MedianIqr {
    pub median: f64,
    pub q1: f64,
    pub q3: f64,
    pub n: usize,
}

impl MedianIqr {
    pub fn of(values: &[f64]) -> Option<MedianIqr> {
        Some(MedianIqr { median: quantile(values, 0.5)?, q1: quantile(values, 0.25)?, q3: quantile(values, 0.75)?, n: values.len() })
    }

    pub fn iqr(&self) -> f64 {
        self.q3 - self.q1
    }
}

/// Does a model's median differ from GEN's by at least the minimal important difference?
/// (`mid` = [`MID_RMSD_DEG`] or [`MID_R`]; the MID is the smallest difference deemed relevant.)
pub fn beyond_mid(model_median: f64, gen_median: f64, mid: f64) -> bool {
    (model_median - gen_median).abs() >= mid
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_cases() {
        assert!((rmsd(&[0.0, 3.0], &[4.0, 3.0]) - 8f64.sqrt()).abs() < 1e-15);
        assert!((pearson_r(&[1.0, 2.0, 3.0], &[2.0, 4.0, 6.0]).unwrap() - 1.0).abs() < 1e-15);
        assert!((pearson_r(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]).unwrap() + 1.0).abs() < 1e-15);
        assert_eq!(pearson_r(&[1.0, 1.0], &[1.0, 2.0]), None);
        assert_eq!(quantile(&[4.0, 1.0, 3.0, 2.0], 0.5), Some(2.5));
        assert_eq!(quantile(&[4.0, 1.0, 3.0, 2.0], 0.25), Some(1.75));
        assert!(beyond_mid(3.7, 2.0, MID_RMSD_DEG));
        assert!(!beyond_mid(3.5, 2.0, MID_RMSD_DEG));
        assert!(!beyond_mid(0.90, 0.86, MID_R));
    }
}
