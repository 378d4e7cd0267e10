//! OpenSim/Vicon marker trajectory files (.trc, `PathFileType 4 (X/Y/Z)`): three header lines
//! (the file type; the keys `DataRate … NumFrames NumMarkers Units …`; their values), the marker
//! names after `Frame#` and `Time` (each name over its three columns), the `X1 Y1 Z1 …` line, then
//! one row per frame: frame number, time and X, Y, Z of every marker.
//!
//! A marker that was not seen in a frame (a gap) is `NaN` or an empty cell; gaps are kept as
//! `NaN` for the caller to handle, and a row may end early (the markers after its last value are
//! gaps), as Vicon writes them. Everything else is checked, and an error names the file, the line
//! and the marker or key: the keys present with numbers, `NumMarkers` equal to the names given,
//! names distinct, `NumFrames` equal to the rows, no row longer than the markers, numbers where
//! numbers belong, time finite and strictly increasing, `Units` one of `mm`, `cm`, `m`.
//! Positions are returned in metres.
//!
//! Limits as for motion files ([`crate::input`]): at most [`MAX_STORAGE_BYTES`] and
//! [`MAX_STORAGE_COLUMNS`] columns (3 per marker + 2).

use crate::error::{OsimError, Result};
use crate::input::{read_text_file, MAX_STORAGE_BYTES, MAX_STORAGE_COLUMNS};
use std::collections::HashSet;
use std::path::Path;

/// The marker trajectories of one trial.
#[derive(Debug, Clone, PartialEq)]
pub struct Trc {
    /// Frames per second (`DataRate`).
    pub data_rate: f64,
    /// Marker names in file order.
    pub markers: Vec<String>,
    /// Time of each frame, s (strictly increasing).
    pub time: Vec<f64>,
    /// `positions[m][k]`: marker `m` at frame `k`, metres, in the lab frame; `NaN` in a gap.
    pub positions: Vec<Vec<[f64; 3]>>,
}

impl Trc {
    /// Trajectory of a marker by name.
    pub fn marker(&self, name: &str) -> Option<&[[f64; 3]]> {
        self.markers.iter().position(|m| m == name).map(|i| self.positions[i].as_slice())
    }
}

fn err(file: &str, line: usize, element: &str, message: String) -> OsimError {
    OsimError { file: file.to_string(), line: line as u32, element: element.to_string(), message }
}

/// Read a .trc file (see the module documentation for what is checked).
pub fn read_trc(path: &Path) -> Result<Trc> {
    let text = read_text_file(path, MAX_STORAGE_BYTES)?;
    parse_trc(&text, &path.display().to_string())
}

/// Parse the text of a .trc file; `file` names it in errors.
pub fn parse_trc(text: &str, file: &str) -> Result<Trc> {
    let lines: Vec<&str> = text.lines().map(|l| l.trim_end_matches('\r')).collect();
    if lines.len() < 5 {
        return Err(err(file, lines.len(), "", "not a .trc file: fewer than the 5 header lines".into()));
    }
    if !lines[0].starts_with("PathFileType") {
        return Err(err(
            file,
            1,
            "",
            format!("not a .trc file: the first line must start with 'PathFileType', found '{}'", short(lines[0])),
        ));
    }
    let keys: Vec<&str> = lines[1].split('\t').map(str::trim).collect();
    let values: Vec<&str> = lines[2].split('\t').map(str::trim).collect();
    let value = |key: &str| -> Result<&str> {
        let i = keys
            .iter()
            .position(|k| *k == key)
            .ok_or_else(|| err(file, 2, key, format!("missing header key (keys: {})", keys.join(", "))))?;
        values.get(i).copied().filter(|v| !v.is_empty()).ok_or_else(|| err(file, 3, key, "missing value".into()))
    };
    let number = |key: &str| -> Result<f64> {
        let v = value(key)?;
        v.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite() && *x > 0.0)
            .ok_or_else(|| err(file, 3, key, format!("expected a positive number, found '{}'", short(v))))
    };
    let data_rate = number("DataRate")?;
    let count = |key: &str| -> Result<usize> {
        let v = number(key)?;
        if v.fract() != 0.0 || v > MAX_STORAGE_COLUMNS as f64 * 1e4 {
            return Err(err(file, 3, key, format!("expected a whole number, found {v}")));
        }
        Ok(v as usize)
    };
    let n_frames = count("NumFrames")?;
    let n_markers = count("NumMarkers")?;
    let units = value("Units")?;
    let per_m = match units {
        "mm" => 1000.0,
        "cm" => 100.0,
        "m" => 1.0,
        u => return Err(err(file, 3, "Units", format!("expected mm, cm or m, found '{}'", short(u)))),
    };
    if 2 + 3 * n_markers > MAX_STORAGE_COLUMNS {
        return Err(err(file, 3, "NumMarkers", format!("{n_markers} markers exceed the limit of {MAX_STORAGE_COLUMNS} columns")));
    }
    let names_line: Vec<&str> = lines[3].split('\t').collect();
    if names_line.first().map(|s| s.trim()) != Some("Frame#") || names_line.get(1).map(|s| s.trim()) != Some("Time") {
        return Err(err(file, 4, "", "the marker-name line must start with 'Frame#' and 'Time'".into()));
    }
    let markers: Vec<String> = names_line[2..].iter().map(|s| s.trim()).filter(|s| !s.is_empty()).map(String::from).collect();
    if markers.len() != n_markers {
        return Err(err(file, 4, "NumMarkers", format!("the header says {n_markers} markers, the name line has {}", markers.len())));
    }
    let mut seen = HashSet::new();
    if let Some(d) = markers.iter().find(|m| !seen.insert(m.as_str())) {
        return Err(err(file, 4, d, "marker name given twice".into()));
    }
    // Data rows: after the X1 Y1 Z1 line, skipping blank lines.
    let rows: Vec<(usize, &str)> =
        lines.iter().enumerate().skip(5).filter(|(_, l)| !l.trim().is_empty()).map(|(i, l)| (i + 1, *l)).collect();
    if rows.len() != n_frames {
        return Err(err(file, 3, "NumFrames", format!("the header says {n_frames} frames, the file has {} data rows", rows.len())));
    }
    if rows.len() < 2 {
        return Err(err(file, 6, "", "need at least two frames".into()));
    }
    let mut time = Vec::with_capacity(rows.len());
    let mut positions = vec![Vec::with_capacity(rows.len()); n_markers];
    for (line, row) in rows {
        let cells: Vec<&str> = row.split('\t').map(str::trim).collect();
        if cells.len() > 2 + 3 * n_markers && cells[2 + 3 * n_markers..].iter().any(|c| !c.is_empty()) {
            return Err(err(file, line, "", format!("{} values, more than Frame#, Time and 3 × {n_markers} markers", cells.len())));
        }
        let t: f64 =
            cells.get(1).and_then(|c| c.parse().ok()).filter(|t: &f64| t.is_finite()).ok_or_else(|| {
                err(file, line, "Time", format!("expected a finite number, found '{}'", short(cells.get(1).unwrap_or(&""))))
            })?;
        if let Some(&prev) = time.last() {
            if t <= prev {
                return Err(err(file, line, "Time", format!("time must increase strictly: {t} after {prev}")));
            }
        }
        time.push(t);
        for (m, traj) in positions.iter_mut().enumerate() {
            let mut p = [f64::NAN; 3];
            for (a, x) in p.iter_mut().enumerate() {
                let c = cells.get(2 + 3 * m + a).copied().unwrap_or("");
                if c.is_empty() || c.eq_ignore_ascii_case("nan") {
                    continue;
                }
                let v: f64 = c.parse().ok().filter(|v: &f64| v.is_finite()).ok_or_else(|| {
                    err(
                        file,
                        line,
                        &format!("{}.{}", markers[m], ["X", "Y", "Z"][a]),
                        format!("expected a number or NaN (a gap), found '{}'", short(c)),
                    )
                })?;
                *x = v / per_m;
            }
            // A marker is either seen (three coordinates) or in a gap.
            if p.iter().any(|x| x.is_nan()) {
                p = [f64::NAN; 3];
            }
            traj.push(p);
        }
    }
    Ok(Trc { data_rate, markers, time, positions })
}

/// At most 40 characters of a value, for messages.
fn short(s: &str) -> String {
    if s.chars().count() > 40 {
        format!("{}…", s.chars().take(40).collect::<String>())
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trc(rows: &str) -> String {
        let n = rows.lines().filter(|l| !l.trim().is_empty()).count();
        format!(
            "PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n100\t100\t{n}\t2\tmm\n\
             Frame#\tTime\tA\t\t\tB\t\t\nX1\tY1\tZ1\tX2\tY2\tZ2\n\n{rows}"
        )
    }

    #[test]
    fn reads_markers_in_metres_with_gaps() {
        let t = parse_trc(&trc("1\t0\t1000\t2000\t3000\t4\t5\t6\n2\t0.01\tNaN\tNaN\tNaN\t7\t8\t9\n3\t0.02\t1\t2\t3\n"), "x.trc").unwrap();
        assert_eq!(t.markers, ["A", "B"]);
        assert_eq!(t.time, [0.0, 0.01, 0.02]);
        assert_eq!(t.marker("A").unwrap()[0], [1.0, 2.0, 3.0]);
        assert!(t.marker("A").unwrap()[1][0].is_nan());
        assert_eq!(t.marker("B").unwrap()[1], [0.007, 0.008, 0.009]);
        assert!(t.marker("B").unwrap()[2].iter().all(|x| x.is_nan()), "a row ending early: the rest are gaps");
        assert_eq!(t.data_rate, 100.0);
        assert!(t.marker("C").is_none());
    }

    #[test]
    fn bad_files_name_line_and_element() {
        let good = trc("1\t0\t1\t2\t3\t4\t5\t6\n2\t0.01\t1\t2\t3\t4\t5\t6\n");
        for (text, words) in [
            (good.replace("PathFileType", "Path"), "first line must start with 'PathFileType'"),
            (good.replace("\tmm\n", "\tinch\n"), ":3: Units: expected mm, cm or m, found 'inch'"),
            (good.replace("\t2\tmm", "\t3\tmm"), ":4: NumMarkers: the header says 3 markers, the name line has 2"),
            (good.replace("100\t100\t2", "100\t100\t5"), ":3: NumFrames: the header says 5 frames, the file has 2 data rows"),
            (good.replace("DataRate", "Rate"), ":2: DataRate: missing header key"),
            (good.replace("\tB\t", "\tA\t"), ":4: A: marker name given twice"),
            (good.replace("2\t0.01\t1\t2", "2\t0.01\tx\t2"), ":8: A.X: expected a number or NaN (a gap), found 'x'"),
            (good.replace("2\t0.01", "2\t0"), ":8: Time: time must increase strictly"),
            (good.replace("2\t0.01\t1\t2\t3\t4\t5\t6", "2\t0.01\t1\t2\t3\t4\t5\t6\t7"), ":8: 9 values, more than"),
            ("PathFileType\t4\n".to_string(), "fewer than the 5 header lines"),
        ] {
            let e = parse_trc(&text, "x.trc").unwrap_err().to_string();
            assert!(e.starts_with("x.trc:") && e.contains(words), "'{words}' not in: {e}");
        }
    }

    #[test]
    fn devices_are_refused() {
        let e = read_trc(Path::new("/dev/zero")).unwrap_err().to_string();
        assert!(e.contains("not a regular file"), "{e}");
    }
}
