//! Ratio of slow-twitch fibres per muscle, for the Bhargava et al. (2004)
//! activation and maintenance heat rates. PredSim's values come from Uchida
//! et al. (2016), "Stretching your energetic budget", PLoS ONE 11(3):e0150378;
//! muscles without data get 0.5.

/// Slow-twitch fibre ratio by muscle name without the side suffix (the same
/// value for `_r` and `_l`): facts of PredSim's `getSlowTwitchRatios`
/// (gait2392-family 3D names and the 2D gait1018 muscle groups).
pub const PREDSIM_SLOW_TWITCH_RATIOS: &[(&str, f64)] = &[
    ("glut_med1", 0.55),
    ("glut_med2", 0.55),
    ("glut_med3", 0.55),
    ("glut_min1", 0.55),
    ("glut_min2", 0.55),
    ("glut_min3", 0.55),
    ("semimem", 0.4925),
    ("semiten", 0.425),
    ("bifemlh", 0.5425),
    ("bifemsh", 0.529),
    ("sar", 0.5),
    ("add_mag1", 0.552),
    ("add_mag2", 0.552),
    ("add_mag3", 0.552),
    ("tfl", 0.5),
    ("pect", 0.5),
    ("grac", 0.5),
    ("glut_max1", 0.55),
    ("glut_max2", 0.55),
    ("glut_max3", 0.55),
    ("iliacus", 0.5),
    ("psoas", 0.5),
    ("quad_fem", 0.5),
    ("gem", 0.5),
    ("peri", 0.5),
    ("rect_fem", 0.3865),
    ("vas_med", 0.503),
    ("vas_int", 0.543),
    ("vas_lat", 0.455),
    ("med_gas", 0.566),
    ("lat_gas", 0.507),
    ("soleus", 0.803),
    ("tib_post", 0.6),
    ("flex_dig", 0.6),
    ("flex_hal", 0.6),
    ("tib_ant", 0.7),
    ("per_brev", 0.6),
    ("per_long", 0.6),
    ("per_tert", 0.75),
    ("ext_dig", 0.75),
    ("ext_hal", 0.75),
    ("ercspn", 0.6),
    ("intobl", 0.56),
    ("extobl", 0.58),
    ("add_long", 0.5),
    ("add_brev", 0.5),
    ("hamstrings", 0.5425),
    ("glut_max", 0.55),
    ("iliopsoas", 0.5),
    ("vasti", 0.543),
    ("gastroc", 0.566),
];

/// PredSim's table as (muscle, ratio), both sides.
pub fn predsim_slow_twitch_ratios() -> Vec<(String, f64)> {
    PREDSIM_SLOW_TWITCH_RATIOS.iter().flat_map(|&(m, r)| [(format!("{m}_r"), r), (format!("{m}_l"), r)]).collect()
}

/// Read a table `name,slow_twitch_fiber_ratio` (ratios in [0, 1]); errors
/// name the file and line.
pub fn read_slow_twitch_csv(text: &str, file: &str) -> Result<Vec<(String, f64)>, String> {
    crate::specific_tension::read_muscle_csv(text, file, "slow_twitch_fiber_ratio", "a ratio in [0, 1]", |r| (0.0..=1.0).contains(&r))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_and_csv() {
        let t = predsim_slow_twitch_ratios();
        assert_eq!(t.len(), 2 * PREDSIM_SLOW_TWITCH_RATIOS.len());
        let get = |m: &str| t.iter().find(|r| r.0 == m).map(|r| r.1);
        assert_eq!(get("soleus_l"), Some(0.803));
        assert_eq!(get("rect_fem_r"), Some(0.3865));
        assert_eq!(get("FDB_r"), None);
        let rows = read_slow_twitch_csv("name,slow_twitch_fiber_ratio\nsoleus_r,0.7\n", "t.csv").unwrap();
        assert_eq!(rows, vec![("soleus_r".to_string(), 0.7)]);
        let e = read_slow_twitch_csv("name,slow_twitch_fiber_ratio\nsoleus_r,1.5\n", "t.csv").unwrap_err();
        assert!(e.contains("t.csv:2") && e.contains("[0, 1]"), "{e}");
    }
}
