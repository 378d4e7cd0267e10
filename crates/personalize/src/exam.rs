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
//! not a number, or out of range, is an error naming the file, the field and the value.
//!
//! Text files: a UTF-8 byte-order mark is removed, UTF-16 with a byte-order mark is decoded,
//! and text that is not UTF-8 is read as Latin-1 (older Excel exports); field names are ASCII.
//! CSV: fields may be quoted (`"…"`, `""` inside for a quote); the separator is detected: `,`,
//! `;` or tab, whichever splits the file into the most exam field names (Excel writes `;` where
//! the decimal separator is a comma, so with `;` or tab a value `12,5` reads as 12.5). A sheet
//! holds one participant: names in the first column (values in the second) or in the first row
//! (values in the second row); a further row of values is an error.
//!
//! Unknown fields: a clinic's sheet carries columns predgait does not use (codes, selectivity
//! scales, free-text remarks), so a field that is not one predgait knows is not an error. It is
//! not silently dropped either, since it may be a misspelling of a field that is used
//! (`strenght_Hpext_R`): [`ClinicalExam::unknown_fields`] lists each with the nearest known
//! field name, and the personalization reports it as a warning (stderr and the notes of
//! `changes.md`). Known fields are those the personalization reads (see
//! `crate::pipeline::known_exam_fields`) and the recorded-but-unused fields of the clinics'
//! sheets ([`RECORDED_FIELDS`]).

use std::collections::{BTreeMap, BTreeSet};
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

/// Fields of the clinics' sheets that predgait recognizes but does not use (canonical names; side
/// suffix `_r`/`_l` where the list's entry ends in `_`): the participant code and date, the
/// selective motor control grades and the SCALE items.
pub const RECORDED_FIELDS: &[&str] = &[
    "code",
    "id",
    "date",
    "selective_hpfl_",
    "selective_hpext_",
    "selective_hpabd_",
    "selective_hpadd_",
    "selective_knfl_",
    "selective_knext_",
    "selective_ankledf90_",
    "selective_ankledf0_",
    "selective_anklepf_",
    "selective_ankleinv_",
    "selective_ankleev_",
    "scale_hp_",
    "scale_kn_",
    "scale_ankle_",
    "scale_stj_",
    "scale_toes_",
    "scale_total_",
];

/// [`RECORDED_FIELDS`] with their side suffixes.
pub fn recorded_fields() -> Vec<String> {
    RECORDED_FIELDS
        .iter()
        .flat_map(|f| if f.ends_with('_') { vec![format!("{f}r"), format!("{f}l")] } else { vec![f.to_string()] })
        .collect()
}

/// A field of the exam file that predgait does not know.
#[derive(Debug, Clone, PartialEq)]
pub struct UnknownField {
    /// The name as written.
    pub original: String,
    /// The nearest known field (canonical name), by edit distance.
    pub nearest: Option<String>,
}

/// Levenshtein distance of two names.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

impl ClinicalExam {
    /// Fields not in `known` (canonical names), each with the nearest known name.
    pub fn unknown_fields(&self, known: &BTreeSet<String>) -> Vec<UnknownField> {
        self.fields
            .iter()
            .filter(|(canon, _)| !known.contains(*canon))
            .map(|(canon, f)| UnknownField {
                original: f.original.clone(),
                nearest: known.iter().min_by_key(|k| edit_distance(canon, k)).cloned(),
            })
            .collect()
    }
}

/// The text of a file: UTF-8 without its byte-order mark, UTF-16 with a byte-order mark, or Latin-1.
fn read_text(path: &Path) -> Result<String, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read file: {e}"))?;
    let utf16 = |b: &[u8], le: bool| -> Result<String, String> {
        let units = b.chunks(2).map(|c| {
            if le {
                u16::from_le_bytes([c[0], *c.get(1).unwrap_or(&0)])
            } else {
                u16::from_be_bytes([c[0], *c.get(1).unwrap_or(&0)])
            }
        });
        char::decode_utf16(units).collect::<Result<String, _>>().map_err(|_| "invalid UTF-16 text".to_string())
    };
    Ok(match bytes.as_slice() {
        [0xEF, 0xBB, 0xBF, rest @ ..] => String::from_utf8_lossy(rest).into_owned(),
        [0xFF, 0xFE, rest @ ..] => utf16(rest, true)?,
        [0xFE, 0xFF, rest @ ..] => utf16(rest, false)?,
        b => match std::str::from_utf8(b) {
            Ok(t) => t.to_string(),
            Err(_) => b.iter().map(|&c| c as char).collect(),
        },
    })
}

/// Rows of a CSV text with separator `sep`: quoted fields (`""` a quote, separators and line
/// breaks inside quotes kept), cells trimmed.
fn parse_csv(text: &str, sep: char) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    let (mut row, mut cell, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if quoted {
            match c {
                '"' if chars.peek() == Some(&'"') => {
                    cell.push('"');
                    chars.next();
                }
                '"' => quoted = false,
                c => cell.push(c),
            }
        } else if c == '"' {
            quoted = true;
        } else if c == sep {
            row.push(cell.trim().to_string());
            cell.clear();
        } else if c == '\n' || c == '\r' {
            if c == '\r' && chars.peek() == Some(&'\n') {
                chars.next();
            }
            row.push(cell.trim().to_string());
            cell.clear();
            rows.push(std::mem::take(&mut row));
        } else {
            cell.push(c);
        }
    }
    if !cell.trim().is_empty() || !row.is_empty() {
        row.push(cell.trim().to_string());
        rows.push(row);
    }
    rows
}

/// A cell that names a measured exam field (a graded family, ASCII name characters only).
fn names_a_field(cell: &str) -> bool {
    let c = canonical(cell);
    kind_of(&c) != FieldKind::Other && c.chars().all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

/// The CSV separator, `,` `;` or tab, that yields the most exam field names (`,` on a tie).
fn detect_separator(text: &str) -> char {
    let score = |sep: char| parse_csv(text, sep).iter().flatten().filter(|c| names_a_field(c)).count();
    let mut best = (',', score(','));
    for sep in [';', '\t'] {
        let s = score(sep);
        if s > best.1 {
            best = (sep, s);
        }
    }
    best.0
}

/// `12,5` → `12.5` (a decimal comma, with `;` or tab separating the cells).
fn decimal_comma(cell: &str) -> String {
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    match cell.split_once(',') {
        Some((a, b)) if digits(a.trim_start_matches(['-', '+'])) && digits(b) => format!("{a}.{b}"),
        _ => cell.to_string(),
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
            range.rows().map(|r| r.iter().map(|c| c.to_string().trim().to_string()).collect()).collect()
        }
        "csv" => {
            let text = read_text(path).map_err(fail)?;
            let sep = detect_separator(&text);
            let rows = parse_csv(&text, sep);
            if sep == ',' {
                rows
            } else {
                rows.into_iter().map(|r| r.iter().map(|c| decimal_comma(c)).collect()).collect()
            }
        }
        "toml" => {
            let text = read_text(path).map_err(fail)?;
            let doc: toml::Table = text.parse().map_err(|e| fail(format!("invalid TOML: {e}")))?;
            let table = match doc.get("exam") {
                Some(toml::Value::Table(t)) => {
                    if let Some(k) = doc.keys().find(|k| *k != "exam") {
                        return Err(ExamError {
                            file: file.clone(),
                            field: k.clone(),
                            message: "outside [exam] (put every field in [exam])".into(),
                        });
                    }
                    t
                }
                Some(_) => return Err(ExamError { file: file.clone(), field: "exam".into(), message: "expected a table [exam]".into() }),
                None => &doc,
            };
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
        return Err(fail(
            "no exam fields found (names like strength_Hpext_R, pROM_Ankledf90_L; CSV cells separated by ',', ';' or tab)".into(),
        ));
    }
    if vertical >= horizontal {
        for r in &cells {
            if let Some(name) = r.first() {
                exam.insert(name, r.get(1).map(String::as_str).unwrap_or(""))?;
            }
        }
    } else {
        let blank = |r: &Vec<String>| r.iter().all(|c| c.is_empty());
        let mut data = cells.iter().enumerate().skip(1).filter(|(_, r)| !blank(r));
        let values = data.next().map(|(_, r)| r.clone()).unwrap_or_default();
        if let Some((i, _)) = data.next() {
            return Err(fail(format!(
                "row {}: a second row of values (an exam file holds one participant: field names in the first row, values in the second)",
                i + 1
            )));
        }
        for (j, name) in cells[0].iter().enumerate() {
            exam.insert(name, values.get(j).map(String::as_str).unwrap_or(""))?;
        }
    }
    Ok(exam)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, bytes: &[u8]) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("predgait-exam-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    #[test]
    fn bom_and_separators() {
        let mut bom = vec![0xEF, 0xBB, 0xBF];
        bom.extend_from_slice(b"strength_Hpext_R,pROM_Ankledf90_L\n4,-5\n");
        let e = read_exam(&write("bom.csv", &bom)).unwrap();
        assert_eq!((e.value("strength_Hpext_R"), e.value("pROM_Ankledf90_L")), (Some(4.0), Some(-5.0)));
        for (name, text) in [
            ("semi.csv", "strength_Hpext_R;pROM_Ankledf90_L\n4;-5,5\n"),
            ("tab.csv", "strength_Hpext_R\t4\npROM_Ankledf90_L\t-5,5\n"),
            ("quoted.csv", "\"strength_Hpext_R\",\"pROM_Ankledf90_L\",\"remarks\"\n\"4\",\"-5.5\",\"walks, with \"\"help\"\"\"\n"),
        ] {
            let e = read_exam(&write(name, text.as_bytes())).unwrap();
            assert_eq!((e.value("strength_hpext_r"), e.value("prom_ankledf90_l")), (Some(4.0), Some(-5.5)), "{name}");
        }
        let e = read_exam(&write("q.csv", b"remarks,strength_Hpext_R\n\"walks, with \"\"help\"\"\",3\n")).unwrap();
        assert_eq!(e.fields["remarks"].original, "remarks");
        let utf16: Vec<u8> = [0xFF, 0xFE].into_iter().chain("strength_Hpext_R,2\n".encode_utf16().flat_map(|u| u.to_le_bytes())).collect();
        assert_eq!(read_exam(&write("u16.csv", &utf16)).unwrap().value("strength_hpext_r"), Some(2.0));
        let latin1 = b"strength_Hpext_R,2\nremarque,\xe9quin\n";
        assert_eq!(read_exam(&write("l1.csv", latin1)).unwrap().value("strength_hpext_r"), Some(2.0));
    }

    #[test]
    fn value_errors_name_file_field_and_value() {
        let p = write("bad.csv", b"strength_Hpext_R;pROM_Ankledf90_L\nfour;-5\n");
        let e = read_exam(&p).unwrap_err();
        assert_eq!((e.field.as_str(), e.message.as_str()), ("strength_Hpext_R", "expected a number, found 'four'"));
        assert!(e.to_string().starts_with(&format!("{}: strength_Hpext_R: ", p.display())), "{e}");
        let e = read_exam(&write("two.csv", b"strength_Hpext_R,strength_Hpext_L\n4,3\n\n5,5\n")).unwrap_err();
        assert!(e.message.contains("row 4: a second row of values"), "{e}");
        let e = read_exam(&write("x.toml", b"[exam]\nstrength_Hpext_R = 4\n[other]\nx = 1\n")).unwrap_err();
        assert_eq!(e.field, "other");
    }

    #[test]
    fn unknown_fields_get_the_nearest_known_name() {
        let e = read_exam(&write("u.csv", b"strenght_Hpext_R,3\nstrength_Hpext_L,4\nremarks,ok\n")).unwrap();
        let known: BTreeSet<String> = ["strength_hpext_r", "strength_hpext_l", "code"].iter().map(|s| s.to_string()).collect();
        let u = e.unknown_fields(&known);
        assert_eq!(u.len(), 2);
        assert_eq!((u[0].original.as_str(), u[0].nearest.as_deref()), ("remarks", Some("code")));
        assert_eq!((u[1].original.as_str(), u[1].nearest.as_deref()), ("strenght_Hpext_R", Some("strength_hpext_r")));
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert!(recorded_fields().contains(&"selective_hpfl_r".to_string()));
    }
}
