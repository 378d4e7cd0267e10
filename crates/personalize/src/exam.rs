//! The clinical examination of a participant, read from the clinics' Excel
//! sheet (.xlsx), CSV or TOML, with tolerant field names and strict values.
//!
//! Field names are matched case-insensitively, ignoring spaces, and with
//! `p_ROM` read as `pROM` (the sheets spell it both ways): `p_ROM_Poplbi_R`,
//! `pROM_Ankledf 0_L` → `prom_poplbi_r`, `prom_ankledf0_l`. Values: manual
//! muscle testing (`strength_*`) integer 0–5; selectivity (`selective_*`)
//! 0–2 (half points allowed); passive ranges of motion (`prom_*`) in degrees within ±180; the slow
//! Duncan-Ely score (`duncan_ely_*`) 0–2; the plantarflexion deficit
//! (`pf_deficit_*`) `none`/`discrete`/`severe` (or 0/1/2). An empty cell, `NA`, `N/A`, `-`
//! or `NaN` means "not measured" (not personalized). Anything else that is
//! not a number, or out of range, is an error naming the file and field.

use std::collections::BTreeMap;
use std::path::Path;

/// A problem in an exam file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {}{message}", crate::error::field_prefix(.field))]
pub struct ExamError {
    pub file: String,
    /// Field (as written) or cell, when known.
    pub field: String,
    pub message: String,
}

/// What kind of measurement a field holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldKind {
    /// Manual muscle testing score 0–5.
    Strength,
    /// Selective motor control 0–2.
    Selectivity,
    /// Passive range of motion, degrees.
    RangeOfMotion,
    /// Slow Duncan-Ely score 0–2.
    DuncanEly,
    /// Plantarflexion deficit: 0 none, 1 'discrete', 2 'severe'.
    PlantarflexionDeficit,
    /// Anything else (kept as read, not used).
    Other,
}

/// One field of the exam.
#[derive(Debug, Clone, PartialEq)]
pub struct ExamField {
    /// The name as written in the file.
    pub original: String,
    pub kind: FieldKind,
    /// None: not measured.
    pub value: Option<f64>,
}

/// The exam: canonical field name → field.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ClinicalExam {
    pub source: String,
    pub fields: BTreeMap<String, ExamField>,
}

/// Canonical form of a field name.
pub fn canonical(name: &str) -> String {
    let s: String = name.chars().filter(|c| !c.is_whitespace()).collect::<String>().to_ascii_lowercase();
    let s = s.replace("p_rom", "prom");
    s.replace("duncanely", "duncan_ely")
        .replace("duncan-ely", "duncan_ely")
        .replace("pfdeficit", "pf_deficit")
        .replace("pf-deficit", "pf_deficit")
}

fn kind_of(canon: &str) -> FieldKind {
    if canon.starts_with("strength_") {
        FieldKind::Strength
    } else if canon.starts_with("selective_") {
        FieldKind::Selectivity
    } else if canon.starts_with("prom_") {
        FieldKind::RangeOfMotion
    } else if canon.starts_with("duncan_ely") || canon.starts_with("ely_") {
        FieldKind::DuncanEly
    } else if canon.starts_with("pf_deficit") {
        FieldKind::PlantarflexionDeficit
    } else {
        FieldKind::Other
    }
}

fn is_missing(text: &str) -> bool {
    matches!(text.trim().to_ascii_lowercase().as_str(), "" | "na" | "n/a" | "-" | "nan" | "none")
}

impl ClinicalExam {
    /// Add a field from its written name and cell text (validating it).
    pub fn insert(&mut self, original: &str, text: &str) -> Result<(), ExamError> {
        let err = |m: String| ExamError { file: self.source.clone(), field: original.trim().to_string(), message: m };
        let canon = canonical(original);
        if canon.is_empty() {
            return Ok(());
        }
        let kind = kind_of(&canon);
        // "none" is a graded answer for the plantarflexion deficit, and means
        // "not measured" everywhere else.
        let graded_none = kind == FieldKind::PlantarflexionDeficit && text.trim().eq_ignore_ascii_case("none");
        let value = if is_missing(text) && !graded_none {
            None
        } else if kind == FieldKind::Other {
            text.trim().parse::<f64>().ok()
        } else if kind == FieldKind::PlantarflexionDeficit {
            match text.trim().to_ascii_lowercase().as_str() {
                "none" | "0" => Some(0.0),
                "discrete" | "1" => Some(1.0),
                "severe" | "2" => Some(2.0),
                other => return Err(err(format!("plantarflexion deficit must be none, discrete or severe (0, 1, 2), found '{other}'"))),
            }
        } else {
            let v: f64 = text.trim().parse().map_err(|_| err(format!("expected a number, found '{}'", text.trim())))?;
            if !v.is_finite() {
                return Err(err(format!("non-finite value '{}'", text.trim())));
            }
            let (lo, hi, integer, what) = match kind {
                FieldKind::Strength => (0.0, 5.0, true, "manual muscle testing score"),
                // The clinics grade selectivity in half points (e.g. 1.5).
                FieldKind::Selectivity => (0.0, 2.0, false, "selectivity score"),
                FieldKind::DuncanEly => (0.0, 2.0, true, "Duncan-Ely score"),
                FieldKind::RangeOfMotion => (-180.0, 180.0, false, "range of motion (degrees)"),
                FieldKind::Other | FieldKind::PlantarflexionDeficit => unreachable!("handled above"),
            };
            if v < lo || v > hi || (integer && v.fract() != 0.0) {
                return Err(err(format!("{what} must be {} in [{lo}, {hi}], found {v}", if integer { "an integer" } else { "a number" })));
            }
            Some(v)
        };
        if let Some(prev) = self.fields.get(&canon) {
            return Err(err(format!("given twice (also as '{}')", prev.original)));
        }
        self.fields.insert(canon, ExamField { original: original.trim().to_string(), kind, value });
        Ok(())
    }

    /// A field's value by (any spelling of) its name; None if absent or not measured.
    pub fn value(&self, name: &str) -> Option<f64> {
        self.fields.get(&canonical(name)).and_then(|f| f.value)
    }

    /// Fields present but not measured.
    pub fn not_measured(&self) -> Vec<&str> {
        self.fields.values().filter(|f| f.value.is_none() && f.kind != FieldKind::Other).map(|f| f.original.as_str()).collect()
    }
}

/// Read an exam from .xlsx, .csv or .toml (by extension).
pub fn read_exam(path: &Path) -> Result<ClinicalExam, ExamError> {
    let file = path.display().to_string();
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let mut exam = ClinicalExam { source: file.clone(), fields: BTreeMap::new() };
    let fail = |m: String| ExamError { file: file.clone(), field: String::new(), message: m };
    let cells: Vec<Vec<String>> = match ext.as_str() {
        "xlsx" | "xlsm" | "xls" | "ods" => {
            use calamine::{open_workbook_auto, Reader};
            let mut wb = open_workbook_auto(path).map_err(|e| fail(format!("cannot read workbook: {e}")))?;
            let name = wb.sheet_names().first().cloned().ok_or_else(|| fail("workbook has no sheets".into()))?;
            let range = wb.worksheet_range(&name).map_err(|e| fail(format!("sheet '{name}': {e}")))?;
            range.rows().map(|r| r.iter().map(|c| c.to_string()).collect()).collect()
        }
        "csv" => {
            let text = std::fs::read_to_string(path).map_err(|e| fail(format!("cannot read file: {e}")))?;
            text.lines().map(|l| l.split(',').map(|c| c.trim().trim_matches('"').to_string()).collect()).collect()
        }
        "toml" => {
            let text = std::fs::read_to_string(path).map_err(|e| fail(format!("cannot read file: {e}")))?;
            let doc: toml::Table = text.parse().map_err(|e| fail(format!("invalid TOML: {e}")))?;
            let table = doc.get("exam").and_then(|v| v.as_table()).unwrap_or(&doc);
            let mut rows = Vec::new();
            for (k, v) in table {
                let text = match v {
                    toml::Value::Integer(i) => i.to_string(),
                    toml::Value::Float(f) => f.to_string(),
                    toml::Value::String(s) => s.clone(),
                    other => {
                        return Err(ExamError {
                            file: file.clone(),
                            field: k.clone(),
                            message: format!("expected a number or text, found {other}"),
                        })
                    }
                };
                rows.push(vec![k.clone(), text]);
            }
            rows
        }
        other => return Err(fail(format!("unsupported exam format '.{other}' (use .xlsx, .csv or .toml)"))),
    };
    // Vertical sheets (name, value per row) or horizontal ones (names in the
    // first row, values in the second): choose by where the field names are.
    let known = |s: &str| kind_of(&canonical(s)) != FieldKind::Other;
    let vertical = cells.iter().filter(|r| r.first().is_some_and(|c| known(c))).count();
    let horizontal = cells.first().map(|r| r.iter().filter(|c| known(c)).count()).unwrap_or(0);
    if vertical == 0 && horizontal == 0 {
        return Err(fail("no exam fields found (names like strength_Hpext_R, pROM_Ankledf90_L)".into()));
    }
    if vertical >= horizontal {
        for r in &cells {
            if let Some(name) = r.first() {
                exam.insert(name, r.get(1).map(String::as_str).unwrap_or(""))?;
            }
        }
    } else {
        let values = cells.get(1).cloned().unwrap_or_default();
        for (j, name) in cells[0].iter().enumerate() {
            exam.insert(name, values.get(j).map(String::as_str).unwrap_or(""))?;
        }
    }
    Ok(exam)
}
