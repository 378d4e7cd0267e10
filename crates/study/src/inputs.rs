//! The contents a result depends on: SHA-256 digests of every input file of a
//! participant's personalization (participant file, exam, model, MRI-informed
//! model) and of a solve (those, the SIM.toml and the tables it names, the
//! guess's motion file). The result store keeps them with each result, so a
//! file edited in place (same path, new contents) is noticed and its stale
//! results are not reused.

use crate::study_config::{GuessSpec, Study};
use predgait_formats::{ParticipantFile, SimConfig};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// File (as the study names it) → SHA-256 of its contents (hex).
pub type Digests = BTreeMap<String, String>;

/// The SHA-256 of a file's contents.
pub fn digest(path: &Path) -> Result<String, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect())
}

fn add(d: &mut Digests, path: &Path) -> Result<(), String> {
    d.insert(path.display().to_string(), digest(path)?);
    Ok(())
}

/// The inputs of a participant's personalization.
pub fn personalization_inputs(participant_file: &Path) -> Result<Digests, String> {
    let mut d = Digests::new();
    add(&mut d, participant_file)?;
    let p = ParticipantFile::read(participant_file).map_err(|e| e.to_string())?;
    for f in [p.model(), p.geo_model(), p.exam()].into_iter().flatten() {
        add(&mut d, &f)?;
    }
    Ok(d)
}

/// The inputs of one solve of `participant_file`'s models from `guess`.
pub fn solve_inputs(study: &Study, participant_file: &Path, guess: &GuessSpec, measured: &Path) -> Result<Digests, String> {
    let mut d = personalization_inputs(participant_file)?;
    if let Some(config) = &study.config {
        add(&mut d, config)?;
        for table in config_tables(config)? {
            add(&mut d, &table)?;
        }
    }
    match guess {
        GuessSpec::QuasiRandom => {}
        GuessSpec::Measured => add(&mut d, measured)?,
        GuessSpec::File(f) => add(&mut d, f)?,
        // The solution continued from (the caller adds its solution.bin).
        GuessSpec::GenSolution | GuessSpec::VariantSolution(_) => {}
    }
    Ok(d)
}

/// The CSV tables a SIM.toml names (relative to it).
fn config_tables(config: &Path) -> Result<Vec<PathBuf>, String> {
    let text = std::fs::read_to_string(config).map_err(|e| format!("{}: {e}", config.display()))?;
    let c = SimConfig::parse(&text, &config.display().to_string()).map_err(|e| e.to_string())?;
    let dir = config.parent().unwrap_or(Path::new("."));
    let sim = &c.simulation;
    Ok([&sim.coordinate_bounds, &sim.specific_tensions, &sim.slow_twitch_ratios]
        .into_iter()
        .flatten()
        .filter(|name| !["predsim", "predsim-2024", "model", "none"].contains(&name.as_str()))
        .map(|name| dir.join(name))
        .collect())
}

/// The files whose digests differ between `recorded` and `now` (added,
/// removed or changed), for the message refusing a stale result.
pub fn changed(recorded: &Digests, now: &Digests) -> Vec<String> {
    let mut files: Vec<String> = now.iter().filter(|(f, h)| recorded.get(*f) != Some(h)).map(|(f, _)| f.clone()).collect();
    files.extend(recorded.keys().filter(|f| !now.contains_key(*f)).cloned());
    files
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_edited_file_changes_its_digest_and_is_named() {
        let dir = std::env::temp_dir().join(format!("predgait-inputs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("exam.csv");
        std::fs::write(&f, "a,b\n1,2\n").unwrap();
        let mut before = Digests::new();
        add(&mut before, &f).unwrap();
        assert_eq!(before[&f.display().to_string()].len(), 64);
        std::fs::write(&f, "a,b\n1,3\n").unwrap();
        let mut after = Digests::new();
        add(&mut after, &f).unwrap();
        assert_eq!(changed(&before, &after), vec![f.display().to_string()]);
        assert!(changed(&after, &after).is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn digest_is_sha256() {
        let dir = std::env::temp_dir().join(format!("predgait-sha-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("abc");
        std::fs::write(&f, "abc").unwrap();
        assert_eq!(digest(&f).unwrap(), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
