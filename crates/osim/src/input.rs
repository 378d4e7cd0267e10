//! Bounded reading of input files: every model and motion file goes through
//! [`read_text_file`], so that hostile or mistaken input (a device such as
//! `/dev/zero`, a FIFO, a directory, a file of gigabytes) gives an error
//! naming the file instead of exhausting memory.
//!
//! Limits (chosen well above real OpenSim files, low enough that reading and
//! parsing stays within a few GB of memory):
//! - [`MAX_OSIM_BYTES`], 256 MiB: the largest OpenSim models (full-body
//!   models with hundreds of muscles) are a few MB; meshes are separate files.
//! - [`MAX_STORAGE_BYTES`], 1 GiB: motion and states files grow with rows and
//!   columns (e.g. a 10 min trial at 1 kHz with 100 columns is ~ 700 MB).
//! - [`MAX_XML_DEPTH`], 256 nested elements: OpenSim models nest about 15
//!   deep (OpenSimDocument/Model/ForceSet/objects/Muscle/GeometryPath/…);
//!   functions nest a few levels more (MultiplierFunction). Bounding the depth
//!   also bounds the recursion of the readers over nested functions.
//! - [`MAX_XML_NODES`], 4 million nodes (elements, text, attributes count as
//!   nodes in roxmltree): ~ 100 times the node count of the default model,
//!   which bounds the parsed document to a few hundred MB.
//! - [`MAX_STORAGE_COLUMNS`], 100 000 columns: OpenSim states files of the
//!   largest models have a few thousand. Rows must have as many values as
//!   there are columns, so the column bound and the byte bound bound every line.

use crate::error::{OsimError, Result};
use std::io::Read;
use std::path::Path;

/// Largest `.osim` file read (bytes).
pub const MAX_OSIM_BYTES: u64 = 256 << 20;
/// Largest motion/storage file read (bytes).
pub const MAX_STORAGE_BYTES: u64 = 1 << 30;
/// Deepest element nesting accepted in an XML document.
pub const MAX_XML_DEPTH: usize = 256;
/// Most XML nodes accepted in a document (roxmltree's `nodes_limit`).
pub const MAX_XML_NODES: u32 = 4_000_000;
/// Most columns accepted in a motion/storage file.
pub const MAX_STORAGE_COLUMNS: usize = 100_000;

fn file_err(file: &str, message: String) -> OsimError {
    OsimError { file: file.to_string(), line: 0, element: String::new(), message }
}

/// Read a regular file of UTF-8 text of at most `limit` bytes. Devices,
/// FIFOs, sockets and directories are refused (they may never end, e.g.
/// `/dev/zero`); a regular file that grows while read is cut at `limit + 1`
/// bytes and refused, so the bound holds even when the size on disk lies
/// (files of `/proc` report size 0).
pub fn read_text_file(path: &Path, limit: u64) -> Result<String> {
    let file = path.display().to_string();
    let meta = std::fs::metadata(path).map_err(|e| file_err(&file, format!("cannot read file: {e}")))?;
    if !meta.is_file() {
        let kind = if meta.is_dir() { "a directory" } else { "not a regular file (a device, FIFO or socket)" };
        return Err(file_err(&file, format!("cannot read file: it is {kind}; predgait reads models and motions from regular files")));
    }
    let too_big = |n: u64| file_err(&file, format!("file is too large ({n} bytes or more; the limit is {limit} bytes)"));
    if meta.len() > limit {
        return Err(too_big(meta.len()));
    }
    let f = std::fs::File::open(path).map_err(|e| file_err(&file, format!("cannot read file: {e}")))?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    f.take(limit + 1).read_to_end(&mut bytes).map_err(|e| file_err(&file, format!("cannot read file: {e}")))?;
    if bytes.len() as u64 > limit {
        return Err(too_big(bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|e| {
        // Line of the first invalid byte, for the user to find it.
        let valid = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..valid].iter().filter(|&&b| b == b'\n').count() + 1;
        OsimError {
            file: file.clone(),
            line: line as u32,
            element: String::new(),
            message: format!("not UTF-8 text (invalid byte at offset {valid})"),
        }
    })
}

/// Parse XML with the node bound, then check the nesting depth (an
/// iterative walk: recursion over a hostile document could overflow the stack).
pub(crate) fn parse_xml<'i>(text: &'i str, file: &str) -> Result<roxmltree::Document<'i>> {
    let opt = roxmltree::ParsingOptions { nodes_limit: MAX_XML_NODES, ..Default::default() };
    let doc = roxmltree::Document::parse_with_options(text, opt).map_err(|e| {
        let message = match e {
            roxmltree::Error::NodesLimitReached => format!("malformed XML: more than {MAX_XML_NODES} XML nodes (the limit)"),
            _ => format!("malformed XML: {e}"),
        };
        OsimError { file: file.to_string(), line: e.pos().row, element: String::new(), message }
    })?;
    let mut node = Some(doc.root());
    let mut depth = 0usize;
    while let Some(n) = node {
        if n.is_element() && depth > MAX_XML_DEPTH {
            return Err(OsimError {
                file: file.to_string(),
                line: doc.text_pos_at(n.range().start).row,
                element: String::new(),
                message: format!("elements nested more than {MAX_XML_DEPTH} deep (at <{}>)", n.tag_name().name()),
            });
        }
        // Depth-first order: first child, else next sibling, else the next
        // sibling of the nearest ancestor that has one.
        if let Some(c) = n.first_child() {
            depth += 1;
            node = Some(c);
            continue;
        }
        let mut up = Some(n);
        node = None;
        while let Some(u) = up {
            if let Some(s) = u.next_sibling() {
                node = Some(s);
                break;
            }
            up = u.parent();
            depth = depth.saturating_sub(1);
        }
    }
    Ok(doc)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_and_directories_are_refused() {
        let e = read_text_file(Path::new("/dev/zero"), MAX_OSIM_BYTES).unwrap_err().to_string();
        assert!(e.starts_with("/dev/zero:") && e.contains("not a regular file"), "{e}");
        let e = read_text_file(Path::new("/"), MAX_OSIM_BYTES).unwrap_err().to_string();
        assert!(e.contains("directory"), "{e}");
    }

    #[test]
    fn size_limit_holds_for_files_that_report_no_size() {
        // /proc files are regular with size 0; the take() bound still holds.
        let e = read_text_file(Path::new("/proc/self/maps"), 10).unwrap_err().to_string();
        assert!(e.contains("too large") && e.contains("limit is 10 bytes"), "{e}");
    }

    #[test]
    fn depth_is_bounded_and_counted_exactly() {
        let nest = |d: usize| format!("{}{}", "<a>".repeat(d), "</a>".repeat(d));
        assert!(parse_xml(&nest(MAX_XML_DEPTH), "x.xml").is_ok());
        let e = parse_xml(&nest(MAX_XML_DEPTH + 1), "x.xml").unwrap_err().to_string();
        assert!(e.contains("nested more than 256"), "{e}");
        // Siblings do not add depth.
        let wide = format!("<r>{}</r>", "<a><b/></a>".repeat(1000));
        assert!(parse_xml(&wide, "x.xml").is_ok());
    }
}
