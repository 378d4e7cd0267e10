//! PredSim's per-muscle specific tensions, for the muscle masses of the
//! metabolic model (mass = F_max / σ · ρ · l_opt; Bhargava et al. 2004 as
//! Falisse et al. 2019 use it).

/// σ (MPa) by muscle name: facts of PredSim's `default_specific_tensions.csv`
/// (its gait2392-family 3D names, the 2D gait1018/BCN names, and FDB).
pub const PREDSIM_SPECIFIC_TENSIONS: &[(&str, f64)] = &[
    ("glut_med1_r", 0.74455),
    ("glut_med2_r", 0.75395),
    ("glut_med3_r", 0.75057),
    ("glut_min1_r", 0.75),
    ("glut_min2_r", 0.75),
    ("glut_min3_r", 0.75116),
    ("semimem_r", 0.62524),
    ("semiten_r", 0.62121),
    ("bifemlh_r", 0.62222),
    ("bifemsh_r", 1.005),
    ("sar_r", 0.74286),
    ("add_mag1_r", 0.55217),
    ("add_mag2_r", 0.55323),
    ("add_mag3_r", 0.54831),
    ("tfl_r", 0.75161),
    ("pect_r", 0.76),
    ("grac_r", 0.73636),
    ("glut_max1_r", 0.75395),
    ("glut_max2_r", 0.74455),
    ("glut_max3_r", 0.74595),
    ("iliacus_r", 1.2477),
    ("psoas_r", 1.5041),
    ("quad_fem_r", 0.74706),
    ("gem_r", 0.74545),
    ("peri_r", 0.75254),
    ("rect_fem_r", 0.74936),
    ("vas_med_r", 0.49961),
    ("vas_int_r", 0.55263),
    ("vas_lat_r", 0.50027),
    ("med_gas_r", 0.69865),
    ("lat_gas_r", 0.69694),
    ("soleus_r", 0.62703),
    ("tib_post_r", 0.6252),
    ("flex_dig_r", 0.5),
    ("flex_hal_r", 0.50313),
    ("tib_ant_r", 0.75417),
    ("per_brev_r", 0.62143),
    ("per_long_r", 0.6245),
    ("per_tert_r", 1.0),
    ("ext_dig_r", 0.75294),
    ("ext_hal_r", 0.73636),
    ("ercspn_r", 0.25),
    ("intobl_r", 0.25),
    ("extobl_r", 0.25),
    ("add_long_r", 0.74643),
    ("add_brev_r", 0.75263),
    ("FDB_r", 0.25),
    ("glut_med1_l", 0.74455),
    ("glut_med2_l", 0.75395),
    ("glut_med3_l", 0.75057),
    ("glut_min1_l", 0.75),
    ("glut_min2_l", 0.75),
    ("glut_min3_l", 0.75116),
    ("semimem_l", 0.62524),
    ("semiten_l", 0.62121),
    ("bifemlh_l", 0.62222),
    ("bifemsh_l", 1.005),
    ("sar_l", 0.74286),
    ("add_mag1_l", 0.55217),
    ("add_mag2_l", 0.55323),
    ("add_mag3_l", 0.54831),
    ("tfl_l", 0.75161),
    ("pect_l", 0.76),
    ("grac_l", 0.73636),
    ("glut_max1_l", 0.75395),
    ("glut_max2_l", 0.74455),
    ("glut_max3_l", 0.74595),
    ("iliacus_l", 1.2477),
    ("psoas_l", 1.5041),
    ("quad_fem_l", 0.74706),
    ("gem_l", 0.74545),
    ("peri_l", 0.75254),
    ("rect_fem_l", 0.74936),
    ("vas_med_l", 0.49961),
    ("vas_int_l", 0.55263),
    ("vas_lat_l", 0.50027),
    ("med_gas_l", 0.69865),
    ("lat_gas_l", 0.69694),
    ("soleus_l", 0.62703),
    ("tib_post_l", 0.6252),
    ("flex_dig_l", 0.5),
    ("flex_hal_l", 0.50313),
    ("tib_ant_l", 0.75417),
    ("per_brev_l", 0.62143),
    ("per_long_l", 0.6245),
    ("per_tert_l", 1.0),
    ("ext_dig_l", 0.75294),
    ("ext_hal_l", 0.73636),
    ("ercspn_l", 0.25),
    ("intobl_l", 0.25),
    ("extobl_l", 0.25),
    ("add_long_l", 0.74643),
    ("add_brev_l", 0.75263),
    ("FDB_l", 0.25),
    ("hamstrings_r", 0.6236),
    ("glut_max_r", 0.7477),
    ("iliopsoas_r", 1.3782),
    ("vasti_r", 0.5159),
    ("gastroc_r", 0.6981),
    ("hamstrings_l", 0.6236),
    ("glut_max_l", 0.7477),
    ("iliopsoas_l", 1.3782),
    ("vasti_l", 0.5159),
    ("gastroc_l", 0.6981),
];

/// The rows for the 2D models' lumped muscles in PredSim's table before its
/// commit 8a7f413 (2026-01-15), which replaced them by the F_max-weighted
/// means of their 3D muscles (get_specific_tension_2Dmodel.m): each was the
/// value of one 3D muscle (hamstrings: bifemlh, glut_max: glut_max2,
/// iliopsoas: psoas, vasti: vas_int, gastroc: med_gas). PredSim runs of
/// the 2D CP models before 2026 (BCN_CP1's job30) used these.
pub const PREDSIM_2024_LUMPED_TENSIONS: &[(&str, f64)] = &[
    ("hamstrings_r", 0.62222),
    ("glut_max_r", 0.74455),
    ("iliopsoas_r", 1.5041),
    ("vasti_r", 0.55263),
    ("gastroc_r", 0.69865),
    ("hamstrings_l", 0.62222),
    ("glut_max_l", 0.74455),
    ("iliopsoas_l", 1.5041),
    ("vasti_l", 0.55263),
    ("gastroc_l", 0.69865),
];

/// PredSim's table of before 2026 ([`PREDSIM_2024_LUMPED_TENSIONS`]) as
/// (muscle, σ in Pa).
pub fn predsim_2024_specific_tensions() -> Vec<(String, f64)> {
    let mut t = predsim_specific_tensions();
    for &(m, v) in PREDSIM_2024_LUMPED_TENSIONS {
        if let Some(row) = t.iter_mut().find(|r| r.0 == m) {
            row.1 = v * 1e6;
        }
    }
    t
}

/// PredSim's table as (muscle, σ in Pa).
pub fn predsim_specific_tensions() -> Vec<(String, f64)> {
    PREDSIM_SPECIFIC_TENSIONS.iter().map(|&(m, s)| (m.to_string(), s * 1e6)).collect()
}

/// Read a table in PredSim's CSV layout (`name,specific_tension`, MPa) as
/// (muscle, σ in Pa); errors name the file and line.
pub fn read_specific_tensions_csv(text: &str, file: &str) -> Result<Vec<(String, f64)>, String> {
    let rows = read_muscle_csv(text, file, "specific_tension", "a positive number (MPa)", |s| s > 0.0)?;
    Ok(rows.into_iter().map(|(m, s)| (m, s * 1e6)).collect())
}

/// Read a per-muscle CSV table (`name,<column>`, one row per muscle), keeping
/// the values `valid` accepts; errors name the file, line and value.
pub fn read_muscle_csv(
    text: &str,
    file: &str,
    column: &str,
    expected: &str,
    valid: impl Fn(f64) -> bool,
) -> Result<Vec<(String, f64)>, String> {
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or_else(|| format!("{file}: empty {column} table"))?;
    let cols: Vec<String> = header.split(',').map(|c| c.trim().to_ascii_lowercase()).collect();
    let (Some(iname), Some(ival)) = (cols.iter().position(|c| c == "name"), cols.iter().position(|c| c == column)) else {
        return Err(format!("{file}:1: expected columns 'name' and '{column}'"));
    };
    lines
        .map(|(n, line)| {
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            let name = cells.get(iname).copied().filter(|s| !s.is_empty()).ok_or_else(|| format!("{file}:{}: empty muscle name", n + 1))?;
            let v = cells.get(ival).copied().unwrap_or("");
            let x = v
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && valid(*x))
                .ok_or_else(|| format!("{file}:{}: {column} '{v}' is not {expected}", n + 1))?;
            Ok((name.to_string(), x))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_and_csv() {
        let t = predsim_specific_tensions();
        let soleus = t.iter().find(|(m, _)| m == "soleus_r").map(|r| r.1).unwrap();
        assert!((soleus - 0.62703e6).abs() < 1e-6, "{soleus}");
        let rows = read_specific_tensions_csv("name,specific_tension\nsoleus_r,0.8\n", "s.csv").unwrap();
        assert_eq!(rows.len(), 1);
        assert_eq!(rows[0].0, "soleus_r");
        assert!((rows[0].1 - 0.8e6).abs() < 1e-6, "{}", rows[0].1);
        let e = read_specific_tensions_csv("name,specific_tension\nsoleus_r,-1\n", "s.csv").unwrap_err();
        assert!(e.contains("s.csv:2"), "{e}");
        assert!(read_specific_tensions_csv("muscle,sigma\n", "s.csv").unwrap_err().contains("'name'"));
    }
}
