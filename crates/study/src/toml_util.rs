//! Small helpers for reading the study's TOML files with errors that name the file and the key.

use std::path::{Path, PathBuf};

pub type Table = toml::Table;

/// Parse a TOML file into a table.
pub fn read_table(path: &Path) -> Result<Table, String> {
    let file = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{file}: {e}"))?;
    text.parse::<Table>().map_err(|e| format!("{file}: invalid TOML: {e}"))
}

/// A sub-table `[name]`, `None` when absent.
pub fn table<'a>(t: &'a Table, name: &str, file: &Path) -> Result<Option<&'a Table>, String> {
    match t.get(name) {
        None => Ok(None),
        Some(v) => v.as_table().map(Some).ok_or_else(|| format!("{}: [{name}] must be a table", file.display())),
    }
}

/// Reject keys not in `known` (typos must not be silently ignored).
pub fn check_keys(t: &Table, known: &[&str], section: &str, file: &Path) -> Result<(), String> {
    for k in t.keys() {
        if !known.contains(&k.as_str()) {
            return Err(format!("{}: {section}.{k}: unknown key (known: {})", file.display(), known.join(", ")));
        }
    }
    Ok(())
}

pub fn string(t: &Table, key: &str, section: &str, file: &Path) -> Result<Option<String>, String> {
    match t.get(key) {
        None => Ok(None),
        Some(v) => v
            .as_str()
            .map(|s| Some(s.to_string()))
            .ok_or_else(|| format!("{}: {section}.{key}: expected a string, found {v}", file.display())),
    }
}

pub fn number(t: &Table, key: &str, section: &str, file: &Path) -> Result<Option<f64>, String> {
    match t.get(key) {
        None => Ok(None),
        Some(v) => v
            .as_float()
            .or_else(|| v.as_integer().map(|i| i as f64))
            .filter(|x| x.is_finite())
            .map(Some)
            .ok_or_else(|| format!("{}: {section}.{key}: expected a finite number, found {v}", file.display())),
    }
}

pub fn integer(t: &Table, key: &str, section: &str, file: &Path) -> Result<Option<i64>, String> {
    match t.get(key) {
        None => Ok(None),
        Some(v) => v.as_integer().map(Some).ok_or_else(|| format!("{}: {section}.{key}: expected an integer, found {v}", file.display())),
    }
}

pub fn boolean(t: &Table, key: &str, section: &str, file: &Path) -> Result<Option<bool>, String> {
    match t.get(key) {
        None => Ok(None),
        Some(v) => v.as_bool().map(Some).ok_or_else(|| format!("{}: {section}.{key}: expected true or false, found {v}", file.display())),
    }
}

pub fn strings(t: &Table, key: &str, section: &str, file: &Path) -> Result<Option<Vec<String>>, String> {
    match t.get(key) {
        None => Ok(None),
        Some(v) => {
            let bad = || format!("{}: {section}.{key}: expected an array of strings, found {v}", file.display());
            let a = v.as_array().ok_or_else(bad)?;
            a.iter().map(|x| x.as_str().map(str::to_string).ok_or_else(bad)).collect::<Result<Vec<_>, _>>().map(Some)
        }
    }
}

pub fn numbers(v: &toml::Value, what: &str, file: &Path) -> Result<Vec<f64>, String> {
    let bad = || format!("{}: {what}: expected an array of numbers, found {v}", file.display());
    let a = v.as_array().ok_or_else(bad)?;
    a.iter().map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)).filter(|x| x.is_finite()).ok_or_else(bad)).collect()
}

/// A path written in `file`, relative to the folder of `file` unless absolute.
pub fn relative_to(file: &Path, p: &str) -> PathBuf {
    let p = Path::new(p);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        file.parent().unwrap_or(Path::new(".")).join(p)
    }
}
