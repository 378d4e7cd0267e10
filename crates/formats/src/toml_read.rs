//! TOML files read into serde types with errors that name the field: the
//! key path is found from the error's position in the parsed document, and
//! serde's messages are reworded ("unknown key (known: …)", "missing
//! (required)", "expected …, found …").

use crate::error::FormatError;

/// Which file is being read: decides the wording of errors about top-level keys.
#[derive(Clone, Copy)]
pub(crate) enum Context {
    Participant,
    Study,
    Simulation,
}

impl Context {
    fn unknown_top_level(self) -> &'static str {
        match self {
            Context::Participant => "unknown table or key (expected [participant] and optionally [gait_events])",
            Context::Study => "unknown table or key (expected [study] and optionally [analysis])",
            Context::Simulation => {
                "unknown table or key (expected [simulation], [contact], [weights], [ipopt], [coordinate_bounds], [specific_tensions], [slow_twitch_ratios], [[distance]])"
            }
        }
    }
}

/// Deserialize `T` from TOML text. A syntax error is "invalid TOML: …"; a deserialization error
/// names the field, found from the error's span in the parsed document, with serde's messages
/// reworded: "unknown key (known: …)", "missing (required)", "expected …, found …".
pub(crate) fn from_toml<T: serde::de::DeserializeOwned>(text: &str, file: &str, context: Context) -> Result<T, FormatError> {
    let doc = toml::de::DeTable::parse(text).map_err(|e| FormatError::new(file, "", format!("invalid TOML: {e}")))?;
    let e = match toml::from_str::<T>(text) {
        Ok(v) => return Ok(v),
        Err(e) => e,
    };
    // A missing key's span is its table's: the whole document for a missing top-level table.
    let span = e.span().filter(|s| *s != doc.span());
    let mut path = span.and_then(|s| find_path(doc.get_ref(), s.start)).unwrap_or_default();
    let message = e.message();
    let quoted = |prefix: &str| message.strip_prefix(prefix).and_then(|r| r.split('`').next()).map(str::to_string);
    let message = if let Some(key) = quoted("unknown field `") {
        if path.last().is_none_or(|k| *k != toml_key(&key)) {
            path.push(toml_key(&key));
        }
        if path.len() == 1 {
            context.unknown_top_level().to_string()
        } else {
            // serde: "unknown field `k`, expected one of `a`, `b`, `c`", "…, expected `a` or `b`"
            // or "…, expected `a`"
            let known = message.split_once(", expected ").map(|(_, r)| r.strip_prefix("one of ").unwrap_or(r));
            let known: Vec<&str> =
                known.map(|k| k.split(", ").flat_map(|k| k.split(" or ")).map(|k| k.trim_matches('`')).collect()).unwrap_or_default();
            if known.is_empty() {
                "unknown key".to_string()
            } else {
                format!("unknown key (known: {})", known.join(", "))
            }
        }
    } else if let Some(key) = quoted("missing field `") {
        path.push(toml_key(&key));
        if path.len() == 1 {
            format!("missing [{key}] table")
        } else {
            "missing (required)".to_string()
        }
    } else if let Some((found, expected)) = message
        .strip_prefix("invalid type: ")
        .or_else(|| message.strip_prefix("invalid value: "))
        .and_then(|m| m.rsplit_once(", expected "))
    {
        // serde: "invalid type: string \"tall\", expected a number"
        format!("expected {}, found {found}", plain_type(expected))
    } else {
        message.to_string()
    };
    Err(FormatError::new(file, render_path(&path), message))
}

/// A TOML key as written in a dotted path: bare if it can be, else quoted.
pub(crate) fn toml_key(k: &str) -> String {
    if !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        k.to_string()
    } else {
        format!("{k:?}")
    }
}

fn render_path(path: &[String]) -> String {
    let mut s = String::new();
    for p in path {
        if !s.is_empty() && !p.starts_with('[') {
            s.push('.');
        }
        s.push_str(p);
    }
    s
}

/// The path (keys and `[i]` indices) of the innermost key or value at byte `pos` of the document.
fn find_path(t: &toml::de::DeTable<'_>, pos: usize) -> Option<Vec<String>> {
    for (k, v) in t {
        if k.span().contains(&pos) {
            return Some(vec![toml_key(k.get_ref())]);
        }
        if let Some(mut rest) = find_in_value(v, pos) {
            rest.insert(0, toml_key(k.get_ref()));
            return Some(rest);
        }
    }
    None
}

fn find_in_value(v: &toml::Spanned<toml::de::DeValue<'_>>, pos: usize) -> Option<Vec<String>> {
    // Tables given by headers may lie outside their value's span: search their keys first.
    match v.get_ref() {
        toml::de::DeValue::Table(t) => {
            if let Some(p) = find_path(t, pos) {
                return Some(p);
            }
        }
        toml::de::DeValue::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                if let Some(mut rest) = find_in_value(item, pos) {
                    rest.insert(0, format!("[{i}]"));
                    return Some(rest);
                }
            }
        }
        _ => {}
    }
    v.span().contains(&pos).then(Vec::new)
}

/// serde's name of a Rust type, in the words of the file's reader.
fn plain_type(expected: &str) -> &str {
    match expected {
        "f64" | "f32" => "a number",
        "i64" | "i32" => "an integer",
        "usize" | "u64" | "u32" => "a non-negative integer",
        "a boolean" => "true or false",
        other => other,
    }
}
