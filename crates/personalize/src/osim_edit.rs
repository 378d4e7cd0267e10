//! Edit an .osim file in place: only the text of the changed property values
//! is replaced, so comments, formatting and every component predgait does not
//! model are preserved byte for byte.
//!
//! A value is addressed by a component's `name` attribute (unique in the
//! file) and a path of child element tags, e.g.
//! (`soleus_r`, `["optimal_fiber_length"]`) or (`heel_r`, `["radius"]`);
//! `Class:name` restricts the match to elements of that class (`Body:pelvis`).

use crate::error::PersonalizeError;
use std::ops::Range;

/// The source text of a model and the replacements made to it.
#[derive(Debug, Clone)]
pub struct OsimText {
    pub file: String,
    pub text: String,
    edits: Vec<(Range<usize>, String)>,
    /// Byte ranges of the elements with a `name` attribute, by name.
    named: std::collections::HashMap<String, Vec<(String, Range<usize>)>>,
    parse_error: Option<String>,
    /// The text with `::` renamed `__` (same length), as predgait-osim parses
    /// OpenSim's nested class names such as `HuntCrossleyForce::ContactParametersSet`.
    parse_text: String,
}

/// Shortest text that reads back as exactly `v` (Rust's round-trip format).
pub fn format_number(v: f64) -> String {
    format!("{v:?}")
}

impl OsimText {
    pub fn read(path: &std::path::Path) -> Result<OsimText, PersonalizeError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| PersonalizeError::new(file.clone(), "", format!("cannot read: {e}")))?;
        Ok(OsimText::new(file, text))
    }

    pub fn new(file: String, text: String) -> OsimText {
        let mut named: std::collections::HashMap<String, Vec<(String, Range<usize>)>> = Default::default();
        let parse_text = text.replace("::", "__");
        let parse_error = match roxmltree::Document::parse(&parse_text) {
            Ok(doc) => {
                for n in doc.descendants().filter(|n| n.is_element()) {
                    if let Some(name) = n.attribute("name") {
                        named.entry(name.to_string()).or_default().push((n.tag_name().name().to_string(), n.range()));
                    }
                }
                None
            }
            Err(e) => Some(e.to_string()),
        };
        OsimText { file, text, edits: Vec::new(), named, parse_error, parse_text }
    }

    fn err(&self, at: String, m: impl Into<String>) -> PersonalizeError {
        PersonalizeError::new(self.file.clone(), at, m)
    }

    /// Byte range of the value text of `component`/`path`.
    fn locate(&self, component: &str, path: &[&str]) -> Result<Range<usize>, PersonalizeError> {
        let at = format!("{component}/{}", path.join("/"));
        if let Some(e) = &self.parse_error {
            return Err(self.err(String::new(), format!("invalid XML: {e}")));
        }
        let (class, name) = match component.split_once(':') {
            Some((c, n)) => (Some(c), n),
            None => (None, component),
        };
        let hits: Vec<&Range<usize>> =
            self.named.get(name).into_iter().flatten().filter(|(tag, _)| class.is_none_or(|c| c == tag)).map(|(_, r)| r).collect();
        let whole = match hits.as_slice() {
            [] => return Err(self.err(at, "no component of this name")),
            [r] => (*r).clone(),
            _ => return Err(self.err(at, "several components have this name")),
        };
        // Parse only the component's element (cheap for repeated edits).
        let doc =
            roxmltree::Document::parse(&self.parse_text[whole.clone()]).map_err(|e| self.err(at.clone(), format!("invalid XML: {e}")))?;
        let mut n = doc.root_element();
        for tag in path {
            n = n
                .children()
                .find(|c| c.is_element() && c.tag_name().name() == *tag)
                .ok_or_else(|| self.err(at.clone(), format!("no <{tag}> element")))?;
        }
        let texts: Vec<_> = n.children().filter(|c| c.is_text() && !c.text().unwrap_or("").trim().is_empty()).collect();
        match texts.as_slice() {
            [t] => {
                let r = t.range();
                let r = r.start + whole.start..r.end + whole.start;
                // Keep surrounding whitespace: replace the trimmed value only.
                let s = &self.text[r.clone()];
                let start = r.start + (s.len() - s.trim_start().len());
                Ok(start..start + s.trim().len())
            }
            _ => Err(self.err(at, "element has no single text value")),
        }
    }

    /// The current (possibly edited) text of a value.
    pub fn get(&self, component: &str, path: &[&str]) -> Result<String, PersonalizeError> {
        let r = self.locate(component, path)?;
        Ok(self.edits.iter().find(|(e, _)| *e == r).map(|(_, v)| v.clone()).unwrap_or_else(|| self.text[r].to_string()))
    }

    /// Numbers of a value (one or several, whitespace separated).
    pub fn get_numbers(&self, component: &str, path: &[&str]) -> Result<Vec<f64>, PersonalizeError> {
        let s = self.get(component, path)?;
        s.split_whitespace()
            .map(|w| w.parse::<f64>().map_err(|_| self.err(format!("{component}/{}", path.join("/")), format!("not a number: '{w}'"))))
            .collect()
    }

    /// Replace a value's text.
    pub fn set(&mut self, component: &str, path: &[&str], value: String) -> Result<(), PersonalizeError> {
        let r = self.locate(component, path)?;
        self.edits.retain(|(e, _)| *e != r);
        self.edits.push((r, value));
        Ok(())
    }

    pub fn set_number(&mut self, component: &str, path: &[&str], v: f64) -> Result<(), PersonalizeError> {
        self.set(component, path, format_number(v))
    }

    pub fn set_numbers(&mut self, component: &str, path: &[&str], v: &[f64]) -> Result<(), PersonalizeError> {
        self.set(component, path, v.iter().map(|x| format_number(*x)).collect::<Vec<_>>().join(" "))
    }

    /// Names of the elements of a class (e.g. all `Body` names).
    pub fn names_of(&self, class: &str) -> Vec<String> {
        let Ok(doc) = roxmltree::Document::parse(&self.parse_text) else {
            return Vec::new();
        };
        doc.descendants()
            .filter(|n| n.is_element() && n.tag_name().name() == class)
            .filter_map(|n| n.attribute("name").map(str::to_string))
            .collect()
    }

    /// Multiply every numeric value whose element is picked: `pick` gets the
    /// element path from the root as (tag, name attribute) pairs and returns
    /// the factor (None: leave it). Returns the number of values changed.
    pub fn scale_where(&mut self, pick: impl Fn(&[(&str, Option<&str>)]) -> Option<f64>) -> Result<usize, PersonalizeError> {
        if let Some(e) = &self.parse_error {
            return Err(self.err(String::new(), format!("invalid XML: {e}")));
        }
        let doc = roxmltree::Document::parse(&self.parse_text).map_err(|e| self.err(String::new(), format!("invalid XML: {e}")))?;
        let mut todo = Vec::new();
        for n in doc.descendants().filter(|n| n.is_element()) {
            let mut path: Vec<(&str, Option<&str>)> =
                n.ancestors().filter(|a| a.is_element()).map(|a| (a.tag_name().name(), a.attribute("name"))).collect();
            path.reverse();
            let Some(f) = pick(&path) else { continue };
            let texts: Vec<_> = n.children().filter(|c| c.is_text() && !c.text().unwrap_or("").trim().is_empty()).collect();
            let [t] = texts.as_slice() else { continue };
            let r = t.range();
            let raw = &self.text[r.clone()];
            let start = r.start + (raw.len() - raw.trim_start().len());
            let range = start..start + raw.trim().len();
            let at = || path.iter().map(|(t, n)| n.map(|n| format!("{t}[{n}]")).unwrap_or(t.to_string())).collect::<Vec<_>>().join("/");
            // Compose with an earlier edit of the same value.
            let current = self.edits.iter().find(|(e, _)| *e == range).map(|(_, v)| v.as_str()).unwrap_or(raw.trim());
            let values: Vec<f64> = current
                .split_whitespace()
                .map(|w| w.parse::<f64>().map_err(|_| self.err(at(), format!("not a number: '{w}'"))))
                .collect::<Result<_, _>>()?;
            todo.push((range, values.iter().map(|v| format_number(v * f)).collect::<Vec<_>>().join(" ")));
        }
        let n = todo.len();
        for (r, v) in todo {
            self.edits.retain(|(e, _)| *e != r);
            self.edits.push((r, v));
        }
        Ok(n)
    }

    /// The edited text.
    pub fn render(&self) -> String {
        let mut edits = self.edits.clone();
        edits.sort_by_key(|(r, _)| r.start);
        let mut out = String::with_capacity(self.text.len());
        let mut at = 0;
        for (r, v) in edits {
            out.push_str(&self.text[at..r.start]);
            out.push_str(&v);
            at = r.end;
        }
        out.push_str(&self.text[at..]);
        out
    }

    pub fn n_edits(&self) -> usize {
        self.edits.len()
    }
}
