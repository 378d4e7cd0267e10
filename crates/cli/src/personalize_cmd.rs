//! `predgait personalize PARTICIPANT.toml --out DIR [--tables TABLES.toml]`:
//! the seed's eight models.

use predgait_personalize::{personalize, read_participant, read_tables, Options};
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct PersonalizeArgs {
    /// The participant: model, clinical exam, geometry model (paths relative to it)
    #[arg(value_name = "PARTICIPANT.toml")]
    pub participant: PathBuf,
    /// Output folder (the eight models and personalization.json)
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Override the muscle-name tables ([[muscle_group]] entries, contracture muscles)
    #[arg(long, value_name = "TABLES.toml")]
    pub tables: Option<PathBuf>,
}

pub fn run(a: &PersonalizeArgs) -> Result<(), String> {
    let part = read_participant(&a.participant).map_err(|e| e.to_string())?;
    let mut opts = Options::default();
    if let Some(t) = &a.tables {
        (opts.groups, opts.contracture_muscles) = read_tables(t, opts.groups, opts.contracture_muscles).map_err(|e| e.to_string())?;
    }
    let p = personalize(&part, &opts).map_err(|e| e.to_string())?;
    let written = p.write(&a.out).map_err(|e| e.to_string())?;
    for w in &p.warnings {
        eprintln!("warning: {w}");
    }
    for n in &p.notes {
        eprintln!("note: {n}");
    }
    for f in &written {
        println!("{}", f.display());
    }
    Ok(())
}
