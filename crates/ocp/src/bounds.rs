//! Bounds on coordinates, their speeds and accelerations.
//!
//! PredSim (since 2023) bounds q, q̇ and q̈ of the coordinates it knows by a
//! table (its `Default_Coordinate_Bounds.csv`, values derived from measured
//! walking by Falisse et al. 2019), and every other coordinate by its
//! .osim range with q̇ and q̈ bounds proportional to the range of motion.
//! The bounds also set the variable scales (max |bound|) and the scale of q̈
//! in the cost, so the table changes the problem, not only its search box.

/// Bounds of one coordinate; None falls back to the model-range rule.
#[derive(Debug, Clone, PartialEq)]
pub struct CoordinateBounds {
    pub coordinate: String,
    pub q: Option<[f64; 2]>,
    pub qdot: Option<[f64; 2]>,
    pub qddot: Option<[f64; 2]>,
}

/// Where the table of coordinate bounds comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum CoordinateBoundsSource {
    /// PredSim's default table ([`PREDSIM_COORDINATE_BOUNDS`]).
    PredSim,
    /// None: the .osim ranges and the range-of-motion factors for all.
    Model,
}

impl CoordinateBoundsSource {
    pub fn name(&self) -> &'static str {
        match self {
            CoordinateBoundsSource::PredSim => "predsim",
            CoordinateBoundsSource::Model => "model",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "predsim" => Some(CoordinateBoundsSource::PredSim),
            "model" => Some(CoordinateBoundsSource::Model),
            _ => None,
        }
    }
    /// The rows of this source's table.
    pub fn rows(&self) -> Vec<CoordinateBounds> {
        match self {
            CoordinateBoundsSource::Model => Vec::new(),
            CoordinateBoundsSource::PredSim => PREDSIM_COORDINATE_BOUNDS
                .iter()
                .map(|&(name, q0, q1, v0, v1, a0, a1)| CoordinateBounds {
                    coordinate: name.to_string(),
                    q: Some([q0, q1]),
                    qdot: Some([v0, v1]),
                    qddot: Some([a0, a1]),
                })
                .collect(),
        }
    }
}

/// PredSim's default coordinate bounds (facts of PredSim's
/// `Default_Coordinate_Bounds.csv`; rad, rad/s, rad/s², m for the pelvis
/// translations): (name, q lower, q upper, q̇ lower, q̇ upper, q̈ lower, q̈ upper).
/// Names without a side apply to both sides (`_r`, `_l`).
pub const PREDSIM_COORDINATE_BOUNDS: &[(&str, f64, f64, f64, f64, f64, f64)] = &[
    ("pelvis_tilt", -0.349065850398866, 0.0672853815966567, -1.17661021014571, 1.23301647140312, -18.9606634063809, 19.7868467414337),
    ("pelvis_list", -0.416176698891006, 0.416176698891006, -6.20777751508605, 6.20777751508605, -92.0322640837515, 92.0322640837515),
    ("pelvis_rotation", -0.259769033215136, 0.259769033215136, -2.99626777308132, 2.99626777308132, -61.5491912530299, 61.5491912530299),
    ("pelvis_tx", 0.0, 4.0, 0.0277777478510077, 2.73042182851602, -61.3654839686098, 51.2810856526254),
    ("pelvis_ty", 0.469888297089066, 1.12773191301376, -1.36140613050148, 1.37488356845919, -16.8717040926935, 16.6025220893694),
    ("pelvis_tz", -0.1, 0.1, -0.482392334446795, 0.478769572481235, -5.91181614451626, 5.53552928730173),
    ("hip_flexion", -1.91811668705238, 2.11902321356129, -20.602433630207, 21.8538877946295, -192.948963697409, 201.444953217385),
    ("hip_adduction", -0.638811890374141, 0.718717426177655, -10.218650823043, 10.2485691751461, -141.245441049244, 145.547403290364),
    ("hip_rotation", -0.507448251989306, 0.471590337211414, -6.66936686209078, 6.95586801186067, -135.270786246774, 136.868089242219),
    ("knee_angle", -3.05478772880409, 1.69794152173642, -38.8846957065914, 39.5051541565237, -435.367703797436, 441.781759234749),
    ("ankle_angle", -1.41741948253318, 1.35480884656812, -25.9805180688803, 24.1560084145248, -396.4473478646, 430.342899579853),
    ("subtalar_angle", -0.820228847927354, 0.904224761190195, -14.8908126981949, 14.6701996427156, -231.206373976965, 232.898661432864),
    ("mtp_angle", -0.5, 1.05, -13.0, 13.0, -500.0, 500.0),
    ("lumbar_extension", -0.279630627332122, 0.0662674076360778, -3.21683161481279, 3.47245815941314, -52.8353944368335, 50.1717554529689),
    ("lumbar_bending", -0.530838053030837, 0.530838053030837, -7.72383789474667, 7.72383789474667, -109.744952455678, 109.744952455678),
    ("lumbar_rotation", -0.665432069883924, 0.665432069883924, -3.60092697535602, 3.60092697535602, -38.7491413742998, 38.7491413742998),
    ("arm_flex", -0.605174316256392, 0.550257358709403, -5.40369812464309, 5.23819521163105, -65.5162052654476, 66.7384551990015),
    ("arm_add", -0.743894308431628, -0.23474166819783, -4.09015441771715, 4.17281078290233, -39.4371938024175, 39.2956913610813),
    ("arm_rot", -0.229648726171374, 0.338379488110166, -5.57904842207819, 6.04191841348758, -114.880165221124, 114.025121975772),
    ("elbow_flex", 0.0, 2.0063530656144, -12.3175244287771, 12.9033775787822, -93.3112613500639, 94.2769275856337),
];

/// The row for a coordinate: an exact name first, then its unsided name.
pub fn find<'a>(rows: &'a [CoordinateBounds], coordinate: &str) -> Option<&'a CoordinateBounds> {
    rows.iter()
        .find(|r| r.coordinate == coordinate)
        .or_else(|| rows.iter().find(|r| crate::names::matches_unsided(coordinate, &r.coordinate)))
}

/// Read a table in PredSim's CSV layout (`name,Qs_lower,Qs_upper,Qdots_lower,
/// Qdots_upper,Qdotdots_lower,Qdotdots_upper`; empty or NaN cells keep the
/// model-range rule). Errors name the file and line.
pub fn read_csv(text: &str, file: &str) -> Result<Vec<CoordinateBounds>, String> {
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or_else(|| format!("{file}: empty coordinate-bounds table"))?;
    let cols: Vec<String> = header.split(',').map(|c| c.trim().to_ascii_lowercase()).collect();
    let expected = ["name", "qs_lower", "qs_upper", "qdots_lower", "qdots_upper", "qdotdots_lower", "qdotdots_upper"];
    let idx: Vec<usize> = expected
        .iter()
        .map(|e| cols.iter().position(|c| c == e).ok_or_else(|| format!("{file}:1: missing column '{e}'")))
        .collect::<Result<_, _>>()?;
    let mut rows = Vec::new();
    for (n, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let cell = |k: usize| -> Result<Option<f64>, String> {
            let c = cells.get(idx[k]).copied().unwrap_or("");
            if c.is_empty() || c.eq_ignore_ascii_case("nan") {
                return Ok(None);
            }
            c.parse::<f64>().map(Some).map_err(|_| format!("{file}:{}: column '{}': '{c}' is not a number", n + 1, expected[k]))
        };
        let pair = |k: usize| -> Result<Option<[f64; 2]>, String> {
            match (cell(k)?, cell(k + 1)?) {
                (Some(a), Some(b)) if a <= b => Ok(Some([a, b])),
                (Some(a), Some(b)) => Err(format!("{file}:{}: lower bound {a} above upper bound {b}", n + 1)),
                (None, None) => Ok(None),
                _ => Err(format!("{file}:{}: give both bounds of '{}' or neither", n + 1, expected[k])),
            }
        };
        let name = cells.get(idx[0]).copied().unwrap_or("");
        if name.is_empty() {
            return Err(format!("{file}:{}: empty coordinate name", n + 1));
        }
        rows.push(CoordinateBounds { coordinate: name.to_string(), q: pair(1)?, qdot: pair(3)?, qddot: pair(5)? });
    }
    Ok(rows)
}

/// Replace or add rows (later rows win, by exact coordinate name).
pub fn merge(base: &mut Vec<CoordinateBounds>, overrides: &[CoordinateBounds]) {
    for o in overrides {
        match base.iter_mut().find(|r| r.coordinate == o.coordinate) {
            Some(r) => {
                if o.q.is_some() {
                    r.q = o.q;
                }
                if o.qdot.is_some() {
                    r.qdot = o.qdot;
                }
                if o.qddot.is_some() {
                    r.qddot = o.qddot;
                }
            }
            None => base.push(o.clone()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sided_names_fall_back_to_the_unsided_row() {
        let rows = CoordinateBoundsSource::PredSim.rows();
        assert_eq!(find(&rows, "knee_angle_l").unwrap().coordinate, "knee_angle");
        assert_eq!(find(&rows, "pelvis_tilt").unwrap().q.unwrap()[1], 0.0672853815966567);
        assert!(find(&rows, "wrist_flex_r").is_none());
    }

    #[test]
    fn csv_is_read_and_errors_name_the_line() {
        let t = "name,Qs_lower,Qs_upper,Qdots_lower,Qdots_upper,Qdotdots_lower,Qdotdots_upper\nknee_angle_r,-2,0.1,-10,10,,\n";
        let rows = read_csv(t, "b.csv").unwrap();
        assert_eq!(rows[0].q, Some([-2.0, 0.1]));
        assert_eq!(rows[0].qddot, None);
        let e = read_csv("name,Qs_lower,Qs_upper,Qdots_lower,Qdots_upper,Qdotdots_lower,Qdotdots_upper\nx,1,a,,,,\n", "b.csv").unwrap_err();
        assert!(e.contains("b.csv:2") && e.contains("'a'"), "{e}");
        let e = read_csv("name,Qs_lower\n", "b.csv").unwrap_err();
        assert!(e.contains("missing column 'qs_upper'"), "{e}");
        let e = read_csv("name,Qs_lower,Qs_upper,Qdots_lower,Qdots_upper,Qdotdots_lower,Qdotdots_upper\nx,1,0,,,,\n", "b.csv").unwrap_err();
        assert!(e.contains("above"), "{e}");
    }

    #[test]
    fn overrides_replace_only_what_they_give() {
        let mut rows = CoordinateBoundsSource::PredSim.rows();
        merge(&mut rows, &[CoordinateBounds { coordinate: "knee_angle".into(), q: Some([-1.0, 0.0]), qdot: None, qddot: None }]);
        let k = find(&rows, "knee_angle_r").unwrap();
        assert_eq!(k.q, Some([-1.0, 0.0]));
        assert_eq!(k.qdot.unwrap()[0], -38.8846957065914);
    }
}
