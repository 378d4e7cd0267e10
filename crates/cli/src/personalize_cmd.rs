//! `predgait personalize PARTICIPANT.toml --out DIR [--tables TABLES.toml]`:
//! the seed's eight models.

use crate::args::Args;
use predgait_personalize::{personalize, read_participant, read_tables, Options};
use std::path::Path;

pub fn run(argv: &[String]) -> Result<(), String> {
    let a = Args::parse(argv, &["out", "tables"], &[])?;
    let [file] = a.positional.as_slice() else {
        return Err("usage: predgait personalize PARTICIPANT.toml --out DIR [--tables TABLES.toml]".into());
    };
    let out = a.option("out").ok_or("missing --out DIR")?;
    let part = read_participant(Path::new(file)).map_err(|e| e.to_string())?;
    let mut opts = Options::default();
    if let Some(t) = a.option("tables") {
        (opts.groups, opts.contracture_muscles) =
            read_tables(Path::new(t), opts.groups, opts.contracture_muscles).map_err(|e| e.to_string())?;
    }
    let p = personalize(&part, &opts).map_err(|e| e.to_string())?;
    let written = p.write(Path::new(out)).map_err(|e| e.to_string())?;
    for n in &p.notes {
        eprintln!("note: {n}");
    }
    for f in &written {
        println!("{}", f.display());
    }
    Ok(())
}
