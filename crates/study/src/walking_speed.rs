//! Walking speed from the markers, the seed's rule ("Walking speed was determined based on the
//! average forward speed of the posterior pelvis marker over at least four strides"): the
//! sacrum (midpoint of the PSIS markers) displaced along the walking direction over the strides
//! used, divided by their total duration — the time-weighted mean of the strides' speeds.

/// Fewest strides the seed averages the speed over.
pub const MIN_SPEED_STRIDES: usize = 4;

/// The measured walking speed and what it is averaged over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkingSpeed {
    /// m/s.
    pub speed: f64,
    pub strides: usize,
    /// Total duration of those strides, s.
    pub seconds: f64,
}

/// Forward position of the sacrum at `t` (m), linearly interpolated between the two frames around
/// it; `None` where either is in a gap or `t` is outside the frames.
pub fn forward_position(time: &[f64], sacrum: &[[f64; 3]], forward: &[f64; 3], t: f64) -> Option<f64> {
    let k = time.partition_point(|&x| x <= t);
    let at = |i: usize| Some(sacrum.get(i)?.iter().zip(forward).map(|(p, f)| p * f).sum::<f64>()).filter(|x: &f64| x.is_finite());
    if k == 0 || (k == time.len() && t > time[k - 1]) {
        return None;
    }
    if time[k - 1] == t {
        return at(k - 1);
    }
    let (a, b) = (at(k - 1)?, at(k)?);
    Some(a + (b - a) * (t - time[k - 1]) / (time[k] - time[k - 1]))
}

/// The average speed over strides given as (forward displacement m, duration s); `None` without
/// strides.
pub fn average_speed(strides: &[(f64, f64)]) -> Option<WalkingSpeed> {
    let seconds: f64 = strides.iter().map(|s| s.1).sum();
    (!strides.is_empty() && seconds > 0.0).then(|| WalkingSpeed {
        speed: strides.iter().map(|s| s.0).sum::<f64>() / seconds,
        strides: strides.len(),
        seconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolated_position_and_gaps() {
        let t = [0.0, 0.01, 0.02, 0.03];
        let nan = [f64::NAN; 3];
        let s = [[0.0, 1.0, 0.0], [0.02, 1.0, 0.0], nan, [0.06, 1.0, 0.0]];
        let f = [1.0, 0.0, 0.0];
        assert_eq!(forward_position(&t, &s, &f, 0.01), Some(0.02));
        assert!((forward_position(&t, &s, &f, 0.005).unwrap() - 0.01).abs() < 1e-15);
        assert_eq!(forward_position(&t, &s, &f, 0.015), None, "a gap is not bridged");
        assert_eq!(forward_position(&t, &s, &f, 0.03), Some(0.06));
        assert_eq!(forward_position(&t, &s, &f, 0.04), None);
        assert_eq!(forward_position(&t, &s, &f, -0.01), None);
    }

    #[test]
    fn speed_is_time_weighted() {
        let v = average_speed(&[(1.0, 1.0), (3.0, 2.0)]).unwrap();
        assert_eq!((v.speed, v.strides, v.seconds), (4.0 / 3.0, 2, 3.0));
        assert_eq!(average_speed(&[]), None);
    }
}
