//! A PredSim solution exported per mesh point: one folder with one CSV table
//! per quantity (a header `time,<name>,…`, one row per mesh point of one gait
//! cycle) and `summary.json` (PredSim's cost terms and figures). The tables
//! are PredSim's post-processed results (`R.kinematics`, `R.muscles`,
//! `R.metabolics.Bhargava2004`, `R.kinetics`, `R.ground_reaction`,
//! `R.torque_actuators`), written by a script from its result file:
//!
//! - `kinematics_rad.csv`: `<coordinate>:q`, `:qdot`, `:qdotdot` (rad, m);
//! - `muscles_<field>.csv`: a, da (ȧ), e, FTtilde, dFTtilde, lMT, vMT, FT,
//!   Fce, Fpass, Fiso, lM, lMtilde, vM, vMtilde, lT, vT, one column per muscle;
//! - `metabolics_<term>.csv`: Edot_gait, Adot, Mdot, Sdot, Wdot per muscle (W),
//!   `Edot_incl_basal` (W);
//! - `kinetics_T_<kind>.csv`: ID, spring, damping, limit torques per coordinate;
//! - `ground_reaction.csv`: `<side>_GRF_<axis>`, `_GRM_`, `_COP_`;
//! - `torque_actuators.csv`: a, e, T of the model's torque actuators.

use crate::FormatError;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One CSV table of numbers with a header row.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvTable {
    pub file: PathBuf,
    pub columns: Vec<String>,
    /// `rows[k][j]`: row k, column j (as many values as columns).
    pub rows: Vec<Vec<f64>>,
}

impl CsvTable {
    /// Read a table; an error names the file, the line and the column.
    /// Empty fields at the end of a row (a trailing comma) are ignored.
    pub fn read(path: &Path) -> Result<CsvTable, FormatError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| FormatError::new(&file, "", e.to_string()))?;
        Self::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<CsvTable, FormatError> {
        let file = path.display().to_string();
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines.next().ok_or_else(|| FormatError::new(&file, "", "empty file: expected a header row"))?;
        let columns: Vec<String> = trim_trailing(header.split(',').map(|s| s.trim().to_string()).collect());
        if columns.is_empty() {
            return Err(FormatError::new(&file, "line 1", "the header names no column"));
        }
        for (j, c) in columns.iter().enumerate() {
            if c.is_empty() {
                return Err(FormatError::new(&file, "line 1", format!("column {} has no name", j + 1)));
            }
            if columns[..j].contains(c) {
                return Err(FormatError::new(&file, "line 1", format!("column '{c}' appears twice")));
            }
        }
        let mut rows = Vec::new();
        for (i, line) in lines {
            let fields = trim_trailing(line.split(',').map(|s| s.trim().to_string()).collect());
            if fields.len() != columns.len() {
                return Err(FormatError::new(
                    &file,
                    format!("line {}", i + 1),
                    format!("{} values for {} columns", fields.len(), columns.len()),
                ));
            }
            let mut row = Vec::with_capacity(fields.len());
            for (j, f) in fields.iter().enumerate() {
                let v: f64 = f.parse().map_err(|_| {
                    FormatError::new(&file, format!("line {}, column '{}'", i + 1, columns[j]), format!("'{f}' is not a number"))
                })?;
                if !v.is_finite() {
                    return Err(FormatError::new(&file, format!("line {}, column '{}'", i + 1, columns[j]), format!("{f} is not finite")));
                }
                row.push(v);
            }
            rows.push(row);
        }
        if rows.is_empty() {
            return Err(FormatError::new(&file, "", "no data rows"));
        }
        Ok(CsvTable { file: path.to_path_buf(), columns, rows })
    }

    /// The values of column `name`, or an error naming the file and the column.
    pub fn column(&self, name: &str) -> Result<Vec<f64>, FormatError> {
        let j = self.columns.iter().position(|c| c == name).ok_or_else(|| {
            FormatError::new(self.file.display().to_string(), name, format!("no such column (columns: {})", self.columns.join(", ")))
        })?;
        Ok(self.rows.iter().map(|r| r[j]).collect())
    }

    pub fn has_column(&self, name: &str) -> bool {
        self.columns.iter().any(|c| c == name)
    }
}

fn trim_trailing(mut v: Vec<String>) -> Vec<String> {
    while v.last().is_some_and(|s| s.is_empty()) {
        v.pop();
    }
    v
}

/// `summary.json` of an exported PredSim solution (PredSim's names).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct PredSimSummary {
    /// PredSim's `R.objective.absoluteValues` by label ("metabolic energy",
    /// "muscle activation", "actuator excitation", "joint accelerations",
    /// "limit torques", "dadt", "dFdt", "arm accelerations").
    pub objective_terms_absolute: BTreeMap<String, f64>,
    /// kg.
    pub body_mass: f64,
    /// s.
    pub gait_cycle_duration: f64,
    /// Rows per table (mesh points of one cycle).
    pub mesh_times_of_one_cycle: usize,
    /// J/(kg·m), basal rate included.
    #[serde(default)]
    pub cost_of_transport: Option<f64>,
    pub coordinates: Vec<String>,
    pub muscles: Vec<String>,
}

impl PredSimSummary {
    /// PredSim's objective: the sum of its terms.
    pub fn objective(&self) -> f64 {
        self.objective_terms_absolute.values().sum()
    }
}

/// A PredSim solution folder: its summary and every table in it, by file
/// stem (`kinematics_rad`, `muscles_a`, …).
#[derive(Debug, Clone)]
pub struct PredSimSolution {
    pub dir: PathBuf,
    pub summary: PredSimSummary,
    pub tables: BTreeMap<String, CsvTable>,
}

impl PredSimSolution {
    /// Read `dir/summary.json` and every `dir/*.csv`; each table must have
    /// `summary.mesh_times_of_one_cycle` rows and a first column `time`.
    pub fn read(dir: &Path) -> Result<PredSimSolution, FormatError> {
        let summary_file = dir.join("summary.json");
        let name = summary_file.display().to_string();
        let text = std::fs::read_to_string(&summary_file).map_err(|e| FormatError::new(&name, "", e.to_string()))?;
        let summary: PredSimSummary = FormatError::from_json(&text, &name)?;
        let mut tables = BTreeMap::new();
        let entries = std::fs::read_dir(dir).map_err(|e| FormatError::new(dir.display().to_string(), "", e.to_string()))?;
        for entry in entries {
            let path = entry.map_err(|e| FormatError::new(dir.display().to_string(), "", e.to_string()))?.path();
            if path.extension().and_then(|e| e.to_str()) != Some("csv") || !path.is_file() {
                continue;
            }
            let table = CsvTable::read(&path)?;
            let file = path.display().to_string();
            if table.columns[0] != "time" {
                return Err(FormatError::new(&file, "line 1", format!("the first column is '{}', expected 'time'", table.columns[0])));
            }
            if table.rows.len() != summary.mesh_times_of_one_cycle {
                return Err(FormatError::new(
                    &file,
                    "",
                    format!("{} rows, but summary.json's mesh_times_of_one_cycle is {}", table.rows.len(), summary.mesh_times_of_one_cycle),
                ));
            }
            let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or_default().to_string();
            tables.insert(stem, table);
        }
        Ok(PredSimSolution { dir: dir.to_path_buf(), summary, tables })
    }

    /// The table of file stem `name`, or an error naming the missing file.
    pub fn table(&self, name: &str) -> Result<&CsvTable, FormatError> {
        self.tables.get(name).ok_or_else(|| FormatError::new(self.dir.join(format!("{name}.csv")).display().to_string(), "", "missing"))
    }

    /// Column `column` of table `name`.
    pub fn column(&self, name: &str, column: &str) -> Result<Vec<f64>, FormatError> {
        self.table(name)?.column(column)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_table_with_trailing_commas() {
        let t = CsvTable::parse("time,a,b,\n0,1,2,\n0.1,3,4\n", Path::new("x.csv")).unwrap();
        assert_eq!(t.columns, ["time", "a", "b"]);
        assert_eq!(t.column("b").unwrap(), [2.0, 4.0]);
    }

    #[test]
    fn names_the_line_and_column_of_a_bad_value() {
        let e = CsvTable::parse("time,a\n0,1\n0.1,x\n", Path::new("x.csv")).unwrap_err();
        assert_eq!(e.to_string(), "x.csv: line 3, column 'a': 'x' is not a number");
        let e = CsvTable::parse("time,a\n0,1,2\n", Path::new("x.csv")).unwrap_err();
        assert_eq!(e.to_string(), "x.csv: line 2: 3 values for 2 columns");
        let e = CsvTable::parse("time,a,a\n0,1,2\n", Path::new("x.csv")).unwrap_err();
        assert!(e.to_string().contains("'a' appears twice"), "{e}");
        let e = CsvTable::parse("time,a\n0,NaN\n", Path::new("x.csv")).unwrap_err();
        assert!(e.to_string().contains("not finite"), "{e}");
        let t = CsvTable::parse("time,a\n0,1\n", Path::new("x.csv")).unwrap();
        assert!(t.column("b").unwrap_err().to_string().contains("x.csv: b: no such column"));
    }
}
