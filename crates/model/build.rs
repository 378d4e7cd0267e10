//! `PREDGAIT_MODEL_SOURCE_DIGEST`: a digest (64-bit FNV-1a) of this crate's source files, so
//! that data computed by its algorithms and kept on disk (predgait-ocp's cached muscle-geometry
//! surrogates) is not taken for the output of other code.

use std::path::{Path, PathBuf};

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src/ is readable") {
        let path = entry.expect("src/ is readable").path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn main() {
    let mut files = Vec::new();
    sources(Path::new("src"), &mut files);
    files.sort();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for f in &files {
        let name = f.to_string_lossy().replace('\\', "/");
        let text = std::fs::read(f).expect("a source file is readable");
        for b in name.bytes().chain([0]).chain(text) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rustc-env=PREDGAIT_MODEL_SOURCE_DIGEST={h:016x}");
}
