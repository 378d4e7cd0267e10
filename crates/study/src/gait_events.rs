//! Heel strikes from measured ground reaction forces: the instants the vertical force under a foot
//! rises above a threshold (force onset), as an alternative to event times typed into the
//! participant TOML (e.g. treadmill or multi-plate trials whose force columns are assigned to the
//! left and right foot).

use std::path::Path;

/// Default contact threshold on the vertical GRF, N (the same 20 N the predicted gait uses),
/// as the participant file defines it.
pub const DEFAULT_THRESHOLD_N: f64 = predgait_formats::participant::DEFAULT_GRF_THRESHOLD_N;

/// Rising crossings of `threshold` in a sampled signal, linearly interpolated in time.
pub fn onsets(time: &[f64], f: &[f64], threshold: f64) -> Vec<f64> {
    (1..time.len())
        .filter(|&k| f[k - 1] <= threshold && f[k] > threshold)
        .map(|k| time[k - 1] + (threshold - f[k - 1]) / (f[k] - f[k - 1]) * (time[k] - time[k - 1]))
        .collect()
}

/// Heel strikes in `[t_min, t_max]` from column `column` of a GRF .mot/.sto file.
pub fn heel_strikes_from_grf(path: &Path, column: &str, threshold: f64, t_min: f64, t_max: f64) -> Result<Vec<f64>, String> {
    let file = path.display();
    let st = predgait_osim::read_storage(path).map_err(|e| e.to_string())?;
    let time = st.time().ok_or_else(|| format!("{file}: no 'time' column"))?;
    let c = st.column(column).ok_or_else(|| format!("{file}: no column '{column}' (columns: {})", st.labels.join(", ")))?;
    let f = st.series(c);
    if let Some(i) = f.iter().position(|x| !x.is_finite()) {
        return Err(format!("{file}: column '{column}', data row {}: non-finite value", i + 1));
    }
    if time.windows(2).any(|w| w[1] <= w[0]) {
        return Err(format!("{file}: time must be strictly increasing"));
    }
    Ok(onsets(&time, &f, threshold).into_iter().filter(|t| *t >= t_min && *t <= t_max).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn onsets_are_interpolated_rising_crossings() {
        let t = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6];
        let f = [0.0, 10.0, 30.0, 500.0, 0.0, 20.0, 120.0];
        let o = onsets(&t, &f, 20.0);
        assert_eq!(o.len(), 2);
        assert!((o[0] - 0.15).abs() < 1e-12 && (o[1] - 0.5).abs() < 1e-12, "{o:?}");
    }
}
