//! The study TOML: which participants, how each model is solved, where results go.
//!
//! ```toml
//! [study]
//! name = "BCN pilot"                          # optional
//! participants = ["BCN_CP1.toml"]             # participant TOMLs (personalization contract)
//! out = "study-out"                           # the result store
//! guesses = ["quasi-random", "measured"]      # ≥ 2: quasi-random | measured | FILE.mot
//! mesh = 100                                  # mesh intervals
//! config = "predsim-cp-2d.toml"               # optional SIM.toml for `predgait simulate`
//! max_iter = 3000                             # optional IPOPT iteration limit
//! models = ["GEN", "W", "C", "G", "WC", "WG", "CG", "WCG"]   # optional subset (default: all 8)
//! solver = ["predgait"]                       # optional: command implementing the personalize /
//!                                             # simulate CLI contract (default: this executable)
//! pass_personalization = true                 # add --personalization FILE --variant M to simulate (default)
//!
//! [analysis]
//! alpha = 0.05                                # SPM1D significance level (two-tailed)
//! ```
//! Relative paths are relative to the study file. `measured` is the participant's first gait trial
//! (a data-informed guess, as the seed's).

use crate::participant::{read_participant, Participant};
use crate::toml_util::{self as tu};
use std::path::{Path, PathBuf};

/// The eight models of the seed's factorial design: weakness (W), contractures (C), bony geometry (G).
pub const MODELS: [&str; 8] = ["GEN", "W", "C", "G", "WC", "WG", "CG", "WCG"];

/// An initial guess for `predgait simulate --guess`.
#[derive(Debug, Clone, PartialEq)]
pub enum GuessSpec {
    QuasiRandom,
    /// The participant's first measured gait trial.
    Measured,
    File(PathBuf),
}

impl GuessSpec {
    pub fn label(&self) -> String {
        match self {
            GuessSpec::QuasiRandom => "quasi-random".into(),
            GuessSpec::Measured => "measured".into(),
            GuessSpec::File(p) => p.display().to_string(),
        }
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
    pub alpha: f64,
}

const STUDY_KEYS: [&str; 10] =
    ["name", "participants", "out", "guesses", "mesh", "config", "max_iter", "models", "solver", "pass_personalization"];

pub fn read_study(path: &Path) -> Result<Study, String> {
    let file = path.display().to_string();
    let doc = tu::read_table(path)?;
    tu::check_keys(&doc, &["study", "analysis"], "", path)?;
    let s = tu::table(&doc, "study", path)?.ok_or_else(|| format!("{file}: missing [study] table"))?;
    tu::check_keys(s, &STUDY_KEYS, "study", path)?;
    let missing = |k: &str| format!("{file}: study.{k}: missing");
    let name = tu::string(s, "name", "study", path)?
        .unwrap_or_else(|| path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default());
    let plist = tu::strings(s, "participants", "study", path)?.ok_or_else(|| missing("participants"))?;
    if plist.is_empty() {
        return Err(format!("{file}: study.participants: no participants"));
    }
    let mut participants: Vec<Participant> = Vec::new();
    for p in &plist {
        let part = read_participant(&tu::relative_to(path, p)).map_err(|e| e.to_string())?;
        if participants.iter().any(|q| q.id == part.id) {
            return Err(format!("{file}: study.participants: participant id '{}' appears twice", part.id));
        }
        participants.push(part);
    }
    let out = tu::relative_to(path, &tu::string(s, "out", "study", path)?.ok_or_else(|| missing("out"))?);
    let glist = tu::strings(s, "guesses", "study", path)?.ok_or_else(|| missing("guesses"))?;
    let guesses: Vec<GuessSpec> = glist
        .iter()
        .map(|g| match g.as_str() {
            "quasi-random" => GuessSpec::QuasiRandom,
            "measured" => GuessSpec::Measured,
            f => GuessSpec::File(tu::relative_to(path, f)),
        })
        .collect();
    if guesses.len() < 2 {
        return Err(format!("{file}: study.guesses: the seed solves every model from at least 2 initial guesses, found {}", guesses.len()));
    }
    for (i, g) in guesses.iter().enumerate() {
        if guesses[..i].contains(g) {
            return Err(format!("{file}: study.guesses: '{}' appears twice", g.label()));
        }
        if let GuessSpec::File(f) = g {
            if !f.is_file() {
                return Err(format!("{file}: study.guesses: guess file {} not found", f.display()));
            }
        }
    }
    let mesh = tu::integer(s, "mesh", "study", path)?.ok_or_else(|| missing("mesh"))?;
    if mesh < 2 {
        return Err(format!("{file}: study.mesh: need at least 2 mesh intervals, found {mesh}"));
    }
    let config = tu::string(s, "config", "study", path)?.map(|c| tu::relative_to(path, &c));
    if let Some(c) = &config {
        if !c.is_file() {
            return Err(format!("{file}: study.config: {} not found", c.display()));
        }
    }
    let max_iter = tu::integer(s, "max_iter", "study", path)?;
    if let Some(m) = max_iter {
        if m < 0 {
            return Err(format!("{file}: study.max_iter: must be ≥ 0, found {m}"));
        }
    }
    let models = match tu::strings(s, "models", "study", path)? {
        None => MODELS.iter().map(|m| m.to_string()).collect(),
        Some(list) => {
            for m in &list {
                if !MODELS.contains(&m.as_str()) {
                    return Err(format!("{file}: study.models: unknown model '{m}' (GEN, W, C, G, WC, WG, CG, WCG)"));
                }
            }
            if !list.iter().any(|m| m == "GEN") {
                return Err(format!("{file}: study.models: GEN is required (every comparison is against it)"));
            }
            MODELS.iter().filter(|m| list.iter().any(|x| x == *m)).map(|m| m.to_string()).collect()
        }
    };
    let solver = match tu::strings(s, "solver", "study", path)? {
        None => None,
        Some(v) if v.is_empty() => return Err(format!("{file}: study.solver: empty command")),
        Some(mut v) => {
            // A program given with a path is relative to the study file; a bare name is looked up on PATH.
            if v[0].contains('/') {
                v[0] = absolute(&tu::relative_to(path, &v[0])).display().to_string();
            }
            for a in v.iter_mut().skip(1) {
                let p = tu::relative_to(path, a);
                if !a.starts_with('-') && p.is_file() {
                    *a = absolute(&p).display().to_string();
                }
            }
            Some(v)
        }
    };
    let pass_personalization = tu::boolean(s, "pass_personalization", "study", path)?.unwrap_or(true);
    let mut alpha = 0.05;
    if let Some(a) = tu::table(&doc, "analysis", path)? {
        tu::check_keys(a, &["alpha"], "analysis", path)?;
        if let Some(x) = tu::number(a, "alpha", "analysis", path)? {
            if !(x > 0.0 && x < 1.0) {
                return Err(format!("{file}: analysis.alpha: expected a number in (0, 1), found {x}"));
            }
            alpha = x;
        }
    }
    Ok(Study {
        file: path.to_path_buf(),
        name,
        participants,
        out: absolute(&out),
        guesses,
        mesh: mesh as usize,
        config: config.map(|c| absolute(&c)),
        max_iter,
        models,
        solver,
        pass_personalization,
        alpha,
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
