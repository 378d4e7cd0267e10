//! Thin helpers over `roxmltree` that carry the file name and element path,
//! so that every value read can produce an error naming where it came from.

use crate::error::{OsimError, Result};

/// An element together with its context (file name). Its element path
/// (`Model/ForceSet/…/Thelen2003Muscle[soleus_r]`) is built only for an
/// error, from the node's ancestors: building it for every element read
/// would cost memory quadratic in the nesting depth.
#[derive(Clone)]
pub struct El<'a, 'input> {
    pub node: roxmltree::Node<'a, 'input>,
    pub ctx: &'a Ctx<'input>,
}

/// Per-document context.
pub struct Ctx<'input> {
    pub file: String,
    pub doc: &'input roxmltree::Document<'input>,
}

impl<'input> Ctx<'input> {
    pub fn new(file: String, doc: &'input roxmltree::Document<'input>) -> Self {
        Ctx { file, doc }
    }

    pub fn root<'a>(&'a self) -> El<'a, 'input> {
        El { node: self.doc.root_element(), ctx: self }
    }

    pub fn line_of(&self, node: roxmltree::Node) -> u32 {
        self.doc.text_pos_at(node.range().start).row
    }
}

impl<'a, 'input> El<'a, 'input> {
    pub fn tag(&self) -> &'a str {
        self.node.tag_name().name()
    }
    /// The `name` attribute ("" when absent).
    pub fn name(&self) -> &'a str {
        self.node.attribute("name").unwrap_or("")
    }
    pub fn line(&self) -> u32 {
        self.ctx.line_of(self.node)
    }

    /// The element path from the document's root element, each element as
    /// `tag` or `tag[name]` when it has a non-empty `name` attribute.
    pub fn path(&self) -> String {
        let mut segments: Vec<String> = self
            .node
            .ancestors()
            .filter(|n| n.is_element())
            .map(|n| match n.attribute("name") {
                Some(name) if !name.is_empty() => format!("{}[{name}]", n.tag_name().name()),
                _ => n.tag_name().name().to_string(),
            })
            .collect();
        segments.reverse();
        segments.join("/")
    }

    /// An error located at this element.
    pub fn err(&self, message: impl Into<String>) -> OsimError {
        OsimError { file: self.ctx.file.clone(), line: self.line(), element: self.path(), message: message.into() }
    }

    fn wrap(&self, node: roxmltree::Node<'a, 'input>) -> El<'a, 'input> {
        El { node, ctx: self.ctx }
    }

    /// Child elements in document order.
    pub fn children(&self) -> Vec<El<'a, 'input>> {
        self.node.children().filter(|n| n.is_element()).map(|n| self.wrap(n)).collect()
    }

    /// First child element with the given tag.
    pub fn child(&self, tag: &str) -> Option<El<'a, 'input>> {
        self.node.children().find(|n| n.is_element() && n.tag_name().name() == tag).map(|n| self.wrap(n))
    }

    /// Required child element.
    pub fn req(&self, tag: &str) -> Result<El<'a, 'input>> {
        self.child(tag).ok_or_else(|| self.err(format!("missing required element <{tag}>")))
    }

    /// Trimmed text content ("" when empty).
    pub fn text(&self) -> &'a str {
        self.node.text().map(str::trim).unwrap_or("")
    }

    /// Text of an optional child (trimmed).
    pub fn child_text(&self, tag: &str) -> Option<&'a str> {
        self.child(tag).map(|c| c.text())
    }

    /// Parse this element's text as one finite number.
    pub fn as_f64(&self) -> Result<f64> {
        parse_finite(self.text()).map_err(|m| self.err(m))
    }

    /// Parse this element's text as a list of finite numbers.
    pub fn as_f64s(&self) -> Result<Vec<f64>> {
        self.text().split_whitespace().map(|t| parse_finite(t).map_err(|m| self.err(m))).collect()
    }

    /// Optional scalar child.
    pub fn f64_opt(&self, tag: &str) -> Result<Option<f64>> {
        match self.child(tag) {
            Some(c) if !c.text().is_empty() => c.as_f64().map(Some),
            Some(c) => Err(c.err("empty value, expected a number")),
            None => Ok(None),
        }
    }

    /// Scalar child that may also be `Inf`/`-Inf` (control bounds), never NaN.
    pub fn f64_or_inf(&self, tag: &str, default: f64) -> Result<f64> {
        match self.child(tag) {
            None => Ok(default),
            Some(c) => {
                let t = c.text();
                let v: f64 = t.parse().map_err(|_| c.err(format!("expected a number, found '{t}'")))?;
                if v.is_nan() {
                    return Err(c.err("NaN is not a valid value"));
                }
                Ok(v)
            }
        }
    }

    /// Scalar child with OpenSim's default when absent.
    pub fn f64_or(&self, tag: &str, default: f64) -> Result<f64> {
        Ok(self.f64_opt(tag)?.unwrap_or(default))
    }

    /// Required scalar child.
    pub fn f64_req(&self, tag: &str) -> Result<f64> {
        self.req(tag)?.as_f64()
    }

    /// Fixed-length vector child (`N` numbers).
    pub fn vec_opt<const N: usize>(&self, tag: &str) -> Result<Option<[f64; N]>> {
        match self.child(tag) {
            None => Ok(None),
            Some(c) => {
                let v = c.as_f64s()?;
                let arr: [f64; N] = v.as_slice().try_into().map_err(|_| c.err(format!("expected {N} numbers, found {}", v.len())))?;
                Ok(Some(arr))
            }
        }
    }

    pub fn vec3_or(&self, tag: &str, default: [f64; 3]) -> Result<[f64; 3]> {
        Ok(self.vec_opt::<3>(tag)?.unwrap_or(default))
    }

    /// Boolean child (`true`/`false`, also `1`/`0`).
    pub fn bool_or(&self, tag: &str, default: bool) -> Result<bool> {
        match self.child(tag) {
            None => Ok(default),
            Some(c) => match c.text().to_ascii_lowercase().as_str() {
                "true" | "1" => Ok(true),
                "false" | "0" => Ok(false),
                "" => Ok(default),
                other => Err(c.err(format!("expected true or false, found '{other}'"))),
            },
        }
    }

    /// Integer list child.
    pub fn ints_opt(&self, tag: &str) -> Result<Option<Vec<i64>>> {
        match self.child(tag) {
            None => Ok(None),
            Some(c) => c
                .text()
                .split_whitespace()
                .map(|t| t.parse::<i64>().map_err(|_| c.err(format!("expected an integer, found '{t}'"))))
                .collect::<Result<Vec<_>>>()
                .map(Some),
        }
    }

    /// The elements inside `<objects>` of a set element (e.g. `<BodySet>`).
    pub fn set_objects(&self) -> Vec<El<'a, 'input>> {
        match self.child("objects") {
            Some(o) => o.children(),
            None => Vec::new(),
        }
    }
}

/// Parse a finite number; NaN and infinities are rejected.
pub fn parse_finite(t: &str) -> std::result::Result<f64, String> {
    let v: f64 = t.trim().parse().map_err(|_| format!("expected a number, found '{}'", t.trim()))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("non-finite number '{}'", t.trim()))
    }
}
