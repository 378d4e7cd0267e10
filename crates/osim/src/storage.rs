//! OpenSim Storage files (.mot / .sto): header lines up to `endheader`, a
//! row of column labels, then rows of numbers (tab- or space-separated).
//! Rotations are converted to radians when the header says `inDegrees=yes`
//! and the caller says which columns are rotational.
//!
//! A header without `inDegrees` means radians, as in OpenSim (`Storage`
//! starts with `_inDegrees = false` and only a header line `inDegrees=yes`
//! sets it; Moco converts a table only when its `inDegrees` metadata is
//! `yes`). Because a file in degrees read as radians gives a silently wrong
//! (or diverging) result, [`Storage::check_radians`] refuses rotational
//! values beyond 2π in a file whose header does not say.
//!
//! Limits (see [`crate::input`]): the file is at most
//! [`MAX_STORAGE_BYTES`](crate::input::MAX_STORAGE_BYTES), has at most
//! [`MAX_STORAGE_COLUMNS`](crate::input::MAX_STORAGE_COLUMNS) columns, and
//! the time column (when there is one) increases strictly, as OpenSim's
//! `TimeSeriesTable` requires of its time stamps.

use crate::error::{OsimError, Result};
use crate::input::{MAX_STORAGE_BYTES, MAX_STORAGE_COLUMNS};
use std::collections::HashSet;
use std::path::Path;

/// A table of time series.
#[derive(Debug, Clone, PartialEq)]
pub struct Storage {
    pub name: String,
    pub labels: Vec<String>,
    /// Row-major data; `data[r][c]` belongs to `labels[c]`.
    pub data: Vec<Vec<f64>>,
    pub in_degrees: bool,
    /// Whether the header has an `inDegrees` line (absent: radians, as OpenSim).
    pub in_degrees_declared: bool,
    /// 1-based line of each data row in the file (for errors).
    pub row_lines: Vec<usize>,
}

impl Storage {
    /// Index of a column by label.
    pub fn column(&self, label: &str) -> Option<usize> {
        self.labels.iter().position(|l| l == label)
    }

    /// One column as a vector.
    pub fn series(&self, c: usize) -> Vec<f64> {
        self.data.iter().map(|r| r[c]).collect()
    }

    /// The `time` column (first column by convention).
    pub fn time(&self) -> Option<Vec<f64>> {
        self.column("time").map(|c| self.series(c))
    }

    /// Refuse, when the header does not declare `inDegrees`, a value beyond
    /// 2π in magnitude in a rotational column (`rotational`: the column
    /// labels that are angles, known to the caller from the model): such a
    /// file is in degrees, and reading it as radians (OpenSim's rule for an
    /// absent `inDegrees`) would silently give nonsense. The error names the
    /// file, line, column and value and says to add `inDegrees=yes`.
    pub fn check_radians(&self, file: &str, rotational: &[&str]) -> Result<()> {
        if self.in_degrees_declared {
            return Ok(());
        }
        for label in rotational {
            let Some(c) = self.column(label) else { continue };
            if let Some(r) = self.data.iter().position(|row| row[c].abs() > std::f64::consts::TAU) {
                let line = self.row_lines.get(r).copied().unwrap_or(0);
                return Err(err(
                    file,
                    line,
                    format!(
                        "column '{label}': angle {} exceeds 2π in magnitude, but the header has no inDegrees line, so \
                         the values are read as radians (OpenSim's rule); if the file is in degrees, add 'inDegrees=yes' \
                         to the header (before 'endheader'), otherwise 'inDegrees=no'",
                        self.data[r][c]
                    ),
                ));
            }
        }
        Ok(())
    }
}

fn err(file: &str, line: usize, message: impl Into<String>) -> OsimError {
    OsimError { file: file.to_string(), line: line as u32, element: String::new(), message: message.into() }
}

/// Read a .mot/.sto file.
pub fn read_storage(path: &Path) -> Result<Storage> {
    let text = crate::input::read_text_file(path, MAX_STORAGE_BYTES)?;
    parse_storage(&text, &path.display().to_string())
}

/// Parse the text of a .mot/.sto file; `file` names it in errors.
pub fn parse_storage(text: &str, file: &str) -> Result<Storage> {
    let mut lines = text.lines().enumerate();
    let mut name = String::new();
    let mut in_degrees = false;
    let mut in_degrees_declared = false;
    let mut saw_end = false;
    for (i, line) in lines.by_ref() {
        let t = line.trim();
        if i == 0 && !t.contains('=') && !t.eq_ignore_ascii_case("endheader") {
            name = t.to_string();
        }
        if let Some(v) = t.strip_prefix("inDegrees=") {
            in_degrees = match v.trim().to_ascii_lowercase().as_str() {
                "yes" => true,
                "no" => false,
                other => return Err(err(file, i + 1, format!("inDegrees must be yes or no, found '{other}'"))),
            };
            in_degrees_declared = true;
        }
        if t.eq_ignore_ascii_case("endheader") {
            saw_end = true;
            break;
        }
    }
    if !saw_end {
        return Err(err(file, 0, "no 'endheader' line: not an OpenSim storage file"));
    }
    let (li, label_line) =
        lines.by_ref().find(|(_, l)| !l.trim().is_empty()).ok_or_else(|| err(file, 0, "no column labels after endheader"))?;
    // Bound the column count before collecting the labels.
    let n_labels = label_line.split_whitespace().count();
    if n_labels > MAX_STORAGE_COLUMNS {
        return Err(err(file, li + 1, format!("{n_labels} columns, more than the limit of {MAX_STORAGE_COLUMNS}")));
    }
    let labels: Vec<String> = label_line.split_whitespace().map(String::from).collect();
    if labels.is_empty() {
        return Err(err(file, li + 1, "empty column-label line"));
    }
    // Duplicates in one pass (a HashSet: the pairwise check was quadratic).
    let mut seen = HashSet::with_capacity(labels.len());
    for l in &labels {
        if !seen.insert(l.as_str()) {
            return Err(err(file, li + 1, format!("duplicate column '{l}'")));
        }
    }
    let time_col = labels.iter().position(|l| l == "time");
    let mut data: Vec<Vec<f64>> = Vec::new();
    let mut row_lines = Vec::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let row: Vec<f64> = line
            .split_whitespace()
            .enumerate()
            .map(|(k, t)| {
                let v: f64 = t.parse().map_err(|_| {
                    err(
                        file,
                        i + 1,
                        format!("column '{}': expected a number, found '{t}'", labels.get(k).map(String::as_str).unwrap_or("?")),
                    )
                })?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(err(file, i + 1, format!("column '{}': non-finite value '{t}'", labels.get(k).map(String::as_str).unwrap_or("?"))))
                }
            })
            .collect::<Result<_>>()?;
        if row.len() != labels.len() {
            return Err(err(file, i + 1, format!("row has {} values but there are {} columns", row.len(), labels.len())));
        }
        if let (Some(c), Some(prev)) = (time_col, data.last()) {
            // A repeated time is left to the reader of the motion (IK exports repeat
            // their first frame; the study drops identical repeats, a guess refuses them).
            if row[c] < prev[c] {
                return Err(err(
                    file,
                    i + 1,
                    format!("time {} decreases from the previous row's {}: the time column must not decrease", row[c], prev[c]),
                ));
            }
        }
        data.push(row);
        row_lines.push(i + 1);
    }
    if data.is_empty() {
        return Err(err(file, li + 1, "no data rows"));
    }
    Ok(Storage { name, labels, data, in_degrees, in_degrees_declared, row_lines })
}

/// Write a motion file (`inDegrees` as given; values written as they are).
pub fn write_storage(path: &Path, name: &str, labels: &[String], rows: &[Vec<f64>], in_degrees: bool) -> std::io::Result<()> {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{name}\nversion=1\nnRows={}\nnColumns={}\ninDegrees={}\nendheader",
        rows.len(),
        labels.len(),
        if in_degrees { "yes" } else { "no" }
    );
    let _ = writeln!(s, "{}", labels.join("\t"));
    for r in rows {
        let cells: Vec<String> = r.iter().map(|v| format!("{v:.8}")).collect();
        let _ = writeln!(s, "{}", cells.join("\t"));
    }
    std::fs::write(path, s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_rejects() {
        let t = "trial\nversion=1\ninDegrees=yes\nendheader\ntime\ta\tb\n0\t1\t2\n0.1\t3\t4\n";
        let s = parse_storage(t, "x.mot").unwrap();
        assert!(s.in_degrees);
        assert_eq!(s.labels, vec!["time", "a", "b"]);
        assert_eq!(s.series(2), vec![2.0, 4.0]);
        let e = parse_storage("x\nendheader\ntime a\n0 nan\n", "x.mot").unwrap_err().to_string();
        assert!(e.contains("x.mot:4") && e.contains("non-finite"), "{e}");
        let e = parse_storage("x\nendheader\ntime a\n0 1 2\n", "x.mot").unwrap_err().to_string();
        assert!(e.contains("3 values but there are 2 columns"), "{e}");
        let e = parse_storage("time a\n0 1\n", "x.mot").unwrap_err().to_string();
        assert!(e.contains("endheader"), "{e}");
        let e = parse_storage("x\nendheader\ntime a\n0 abc\n", "x.mot").unwrap_err().to_string();
        assert!(e.contains("column 'a'") && e.contains("abc"), "{e}");
        let e = parse_storage("x\nendheader\ntime a\n0 1\n0.2 1\n0.1 1\n", "x.mot").unwrap_err().to_string();
        assert!(e.contains("x.mot:6") && e.contains("must not decrease"), "{e}");
        let e = parse_storage("x\nendheader\ntime a\n0 inf\n", "x.mot").unwrap_err().to_string();
        assert!(e.contains("x.mot:4") && e.contains("column 'a'") && e.contains("non-finite"), "{e}");
    }

    #[test]
    fn angles_beyond_two_pi_need_in_degrees() {
        let t = "x\nendheader\ntime knee pelvis_tx\n0 10 20\n\n0.1 60 21\n";
        let s = parse_storage(t, "x.mot").unwrap();
        assert!(!s.in_degrees_declared && !s.in_degrees);
        assert_eq!(s.row_lines, vec![4, 6]);
        let e = s.check_radians("x.mot", &["knee"]).unwrap_err().to_string();
        assert!(e.starts_with("x.mot:4:") && e.contains("column 'knee'") && e.contains("inDegrees=yes"), "{e}");
        // Only the columns the caller names as angles are checked (pelvis_tx
        // is a translation); a declared header is taken as it says.
        assert!(s.check_radians("x.mot", &["no_such_column"]).is_ok());
        let s = parse_storage(&t.replacen("x\n", "x\ninDegrees=no\n", 1), "x.mot").unwrap();
        assert!(s.check_radians("x.mot", &["knee"]).is_ok());
    }

    #[test]
    fn many_columns_are_linear_and_bounded() {
        let labels: Vec<String> = (0..MAX_STORAGE_COLUMNS).map(|k| format!("c{k}")).collect();
        let t = format!("x\nendheader\n{}\n{}\n", labels.join(" "), vec!["0"; labels.len()].join(" "));
        let start = std::time::Instant::now();
        assert_eq!(parse_storage(&t, "x.mot").unwrap().labels.len(), MAX_STORAGE_COLUMNS);
        assert!(start.elapsed().as_secs_f64() < 5.0);
        let e = parse_storage(&t.replacen(" c5 ", " c1 ", 1), "x.mot").unwrap_err().to_string();
        assert!(e.contains("x.mot:3") && e.contains("duplicate column 'c1'"), "{e}");
        let e = parse_storage(&t.replacen("c0 ", "c0 extra ", 1), "x.mot").unwrap_err().to_string();
        assert!(e.contains("more than the limit"), "{e}");
    }
}
