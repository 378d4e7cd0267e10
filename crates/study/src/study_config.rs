//! The study TOML as the study runs it: [`predgait_formats::StudyFile`] (keys, types and the checks
//! that need only the file; format and example there and in README.md) plus the participants read
//! (ids distinct), the files named checked (guess files, `config`), relative paths resolved
//! against the study file and made absolute (Slurm tasks run in another working directory).
//! `measured` is the participant's first gait trial with a stride used (a data-informed guess, as the seed's). Every
//! participant's gait trials and heel-strike events are checked here too
//! ([`crate::participant::read_participant`]), so a study with bad measured data is refused before
//! its first solve rather than when the analysis cuts the gait cycles.

use crate::participant::{read_participant, Participant};
use predgait_formats::participant::relative_to;
use predgait_formats::{FormatError, StudyFile};
use std::path::{Path, PathBuf};

pub use predgait_formats::study::MODELS;

/// An initial guess for `predgait simulate --guess`.
#[derive(Debug, Clone, PartialEq)]
pub enum GuessSpec {
    QuasiRandom,
    /// The participant's first gait trial with a stride used ([`crate::participant::Participant::measured_guess`]).
    Measured,
    File(PathBuf),
    /// The participant's GEN model's lowest-cost converged solution (for the
    /// other models; GEN itself is not solved from it).
    GenSolution,
    /// The lowest-cost converged solution of the participant's model named here
    /// (for GEN only): GEN continued from a neighbouring variant's basin. The
    /// study file's `variant-solutions` is one of these per model but GEN.
    VariantSolution(String),
}

impl GuessSpec {
    pub fn label(&self) -> String {
        match self {
            GuessSpec::QuasiRandom => "quasi-random".into(),
            GuessSpec::Measured => "measured".into(),
            GuessSpec::File(p) => p.display().to_string(),
            GuessSpec::GenSolution => predgait_formats::study::GEN_SOLUTION.into(),
            GuessSpec::VariantSolution(m) => format!("{m}-solution"),
        }
    }

    /// Whether the guess continues from another solve of the study (gen-solution, a variant's
    /// solution), not a guess of its own.
    pub fn continues(&self) -> bool {
        matches!(self, GuessSpec::GenSolution | GuessSpec::VariantSolution(_))
    }
}

#[derive(Debug, Clone)]
pub struct Study {
    pub file: PathBuf,
    pub name: String,
    pub participants: Vec<Participant>,
    pub out: PathBuf,
    pub guesses: Vec<GuessSpec>,
    pub mesh: usize,
    pub config: Option<PathBuf>,
    pub max_iter: Option<i64>,
    pub models: Vec<String>,
    /// Program and leading arguments; `None`: the running predgait executable.
    pub solver: Option<Vec<String>>,
    pub pass_personalization: bool,
    /// Wall-clock limit of one solver command (s).
    pub solve_time_limit: f64,
    pub alpha: f64,
    /// Fewest participants SPM1D is computed with (`[analysis] spm_min_participants`).
    pub spm_min_participants: usize,
}

/// Read a study file and its participants.
pub fn read_study(path: &Path) -> Result<Study, FormatError> {
    let file = path.display().to_string();
    let f = StudyFile::read(path)?;
    let err = |k: &str, m: String| FormatError::new(&file, format!("study.{k}"), m);
    let dir = path.parent().unwrap_or(Path::new("."));
    let at = |p: &str| relative_to(dir, Path::new(p));
    let models = f.models();
    let alpha = f.alpha();
    let spm_min_participants = f.spm_min_participants();
    let s = f.study;
    let name = s.name.unwrap_or_else(|| path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default());
    let mut participants: Vec<Participant> = Vec::new();
    for p in &s.participants {
        let part = read_participant(&relative_to(dir, p))?;
        if participants.iter().any(|q| q.id == part.id) {
            return Err(err("participants", format!("participant id '{}' appears twice", part.id)));
        }
        // Ids name store folders and report pages (checked by the participant file: one plain
        // path component); `index` would be the report's index.html.
        if part.id.eq_ignore_ascii_case("index") {
            return Err(FormatError::new(
                part.file.display().to_string(),
                "participant.id",
                "'index' is reserved (the study report's index.html)",
            ));
        }
        participants.push(part);
    }
    let guesses: Vec<GuessSpec> = s
        .guesses
        .iter()
        .flat_map(|g| match g.as_str() {
            "quasi-random" => vec![GuessSpec::QuasiRandom],
            "measured" => vec![GuessSpec::Measured],
            predgait_formats::study::GEN_SOLUTION => vec![GuessSpec::GenSolution],
            predgait_formats::study::VARIANT_SOLUTIONS => {
                models.iter().filter(|m| *m != "GEN").map(|m| GuessSpec::VariantSolution(m.clone())).collect()
            }
            f => vec![GuessSpec::File(at(f))],
        })
        .collect();
    for g in &guesses {
        if let GuessSpec::File(f) = g {
            if !f.is_file() {
                return Err(err("guesses", format!("guess file {} not found", f.display())));
            }
        }
    }
    let config = s.config.map(|c| relative_to(dir, &c));
    if let Some(c) = config.as_ref().filter(|c| !c.is_file()) {
        return Err(err("config", format!("{} not found", c.display())));
    }
    let solver = s.solver.map(|mut v| {
        // A program given with a path is relative to the study file; a bare name is looked up on PATH.
        if v[0].contains('/') {
            v[0] = absolute(&at(&v[0])).display().to_string();
        }
        // Arguments naming existing files (relative to the study file) are made absolute.
        for a in v.iter_mut().skip(1) {
            let p = at(a);
            if !a.starts_with('-') && p.is_file() {
                *a = absolute(&p).display().to_string();
            }
        }
        v
    });
    Ok(Study {
        file: path.to_path_buf(),
        name,
        participants,
        out: absolute(&relative_to(dir, &s.out)),
        guesses,
        mesh: s.mesh as usize,
        config: config.map(|c| absolute(&c)),
        max_iter: s.max_iter,
        models,
        solver,
        pass_personalization: s.pass_personalization.unwrap_or(true),
        solve_time_limit: s.solve_time_limit.unwrap_or(predgait_formats::study::DEFAULT_SOLVE_TIME_LIMIT),
        alpha,
        spm_min_participants,
    })
}

/// An absolute form of `p` (Slurm tasks run in another working directory).
pub fn absolute(p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir().map(|d| d.join(p)).unwrap_or_else(|_| p.to_path_buf())
    }
}
