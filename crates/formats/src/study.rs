//! The study file (STUDY.toml): which participants, how each model is solved, where results go.
//!
//! ```toml
//! [study]
//! name = "BCN pilot"                          # optional (default: the file's stem)
//! participants = ["BCN_CP1.toml"]             # participant TOMLs (personalization contract)
//! out = "study-out"                           # the result store
//! guesses = ["quasi-random", "measured", "gen-solution", "variant-solutions"]
//!                                             # ≥ 2 of quasi-random | measured | FILE.mot, and
//!                                             # gen-solution: the other models also continue from
//!                                             # GEN's best converged solution;
//!                                             # variant-solutions: GEN also continues from each
//!                                             # other model's best converged solution
//! mesh = 100                                  # mesh intervals
//! config = "predsim-cp-2d.toml"               # optional SIM.toml for `predgait simulate`
//! max_iter = 3000                             # optional IPOPT iteration limit
//! models = ["GEN", "W", "C", "G", "WC", "WG", "CG", "WCG"]   # optional subset (default: all 8)
//! solver = ["predgait"]                       # optional: command implementing the personalize /
//!                                             # simulate CLI contract (default: this executable)
//! pass_personalization = true                 # add --personalization FILE --variant M to simulate (default)
//! solve_time_limit = 3600                     # s per solver command; a solve still running is killed (default)
//!
//! [analysis]
//! alpha = 0.05                                # SPM1D significance level (two-tailed)
//! spm_min_participants = 5                     # fewer participants with a DOF: SPM refused
//! ```
//!
//! Relative paths are relative to the study file; the types hold them as written. The checks
//! here need only the file itself; the study crate checks the files it names and reads the
//! participants.

use crate::error::FormatError;
use crate::toml_read::{from_toml, Context};
use serde::{Deserialize, Deserializer, Serialize};
use std::path::{Path, PathBuf};

/// The eight models of the seed's factorial design: weakness (W), contractures (C), bony geometry (G).
pub const MODELS: [&str; 8] = ["GEN", "W", "C", "G", "WC", "WG", "CG", "WCG"];

/// Default SPM1D significance level.
pub const DEFAULT_ALPHA: f64 = 0.05;

/// The whole study file.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    pub study: Study,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub analysis: Option<Analysis>,
}

/// `[study]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Participant TOMLs, at least one.
    pub participants: Vec<PathBuf>,
    /// The result store.
    pub out: PathBuf,
    /// Initial guesses, at least 2, distinct: `quasi-random`, `measured` (the participant's first
    /// gait trial) or a .mot file.
    pub guesses: Vec<String>,
    /// Mesh intervals, at least 2.
    #[serde(deserialize_with = "integer")]
    pub mesh: i64,
    /// SIM.toml passed to `predgait simulate`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub config: Option<PathBuf>,
    /// IPOPT iteration limit, ≥ 0.
    #[serde(default, deserialize_with = "some_integer", skip_serializing_if = "Option::is_none")]
    pub max_iter: Option<i64>,
    /// A subset of [`MODELS`] including GEN (default: all eight).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub models: Option<Vec<String>>,
    /// Program and leading arguments implementing the personalize / simulate CLI contracts
    /// (default: the running predgait executable).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solver: Option<Vec<String>>,
    /// Give simulate `--personalization FILE --variant M` (default true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pass_personalization: Option<bool>,
    /// Wall-clock limit of one solver command in seconds (default
    /// [`DEFAULT_SOLVE_TIME_LIMIT`]): a solve still running then is killed
    /// and recorded as failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solve_time_limit: Option<f64>,
}

/// The guess that continues a participant's other models from its GEN
/// model's best converged solution (all variables and multipliers).
pub const GEN_SOLUTION: &str = "gen-solution";

/// The guesses that continue a participant's GEN model from each other
/// model's best converged solution (one solve per model; the study crate
/// expands it into one guess per model, labelled `<model>-solution`).
pub const VARIANT_SOLUTIONS: &str = "variant-solutions";

/// The default per-solve wall-clock limit (s): a 3D solve of 100 intervals
/// takes 3–5 min on 2 cores, a 2D CP solve under 5 min, PredSim's own 3D
/// run 94 min; an hour stops a hung solve without cutting a slow one.
pub const DEFAULT_SOLVE_TIME_LIMIT: f64 = 3600.0;

/// `[analysis]`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Analysis {
    /// SPM1D significance level (two-tailed), in (0, 1); default [`DEFAULT_ALPHA`].
    #[serde(default, deserialize_with = "crate::participant::some_number", skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// Fewest participants for the SPM1D test of a DOF, at least 2; default
    /// [`DEFAULT_SPM_MIN_PARTICIPANTS`] (the study crate's `analysis` module says why).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spm_min_participants: Option<i64>,
}

/// Default of `[analysis] spm_min_participants`.
pub const DEFAULT_SPM_MIN_PARTICIPANTS: usize = 5;

impl StudyFile {
    /// Read, parse and validate a study file.
    pub fn read(path: &Path) -> Result<StudyFile, FormatError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| FormatError::new(&file, "", format!("cannot read file: {e}")))?;
        StudyFile::parse(&text, &file)
    }

    /// Parse and validate the text of a study file; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<StudyFile, FormatError> {
        let s: StudyFile = from_toml(text, file, Context::Study)?;
        s.validate(file)?;
        Ok(s)
    }

    /// The significance level.
    pub fn alpha(&self) -> f64 {
        self.analysis.as_ref().and_then(|a| a.alpha).unwrap_or(DEFAULT_ALPHA)
    }

    /// The fewest participants SPM1D is computed with.
    pub fn spm_min_participants(&self) -> usize {
        self.analysis.as_ref().and_then(|a| a.spm_min_participants).map_or(DEFAULT_SPM_MIN_PARTICIPANTS, |n| n as usize)
    }

    /// The models to solve, in [`MODELS`] order.
    pub fn models(&self) -> Vec<String> {
        let list = self.study.models.as_deref();
        MODELS.iter().filter(|m| list.is_none_or(|l| l.iter().any(|x| x == *m))).map(|m| m.to_string()).collect()
    }

    fn validate(&self, file: &str) -> Result<(), FormatError> {
        let err = |k: &str, m: String| Err(FormatError::new(file, format!("study.{k}"), m));
        let s = &self.study;
        if s.participants.is_empty() {
            return err("participants", "no participants".into());
        }
        let cold = s.guesses.iter().filter(|g| ![GEN_SOLUTION, VARIANT_SOLUTIONS].contains(&g.as_str())).count();
        if cold < 2 {
            return err(
                "guesses",
                format!(
                    "the seed solves every model from at least 2 initial guesses, found {cold}{}",
                    if cold < s.guesses.len() { " (besides gen-solution and variant-solutions)" } else { "" }
                ),
            );
        }
        for (i, g) in s.guesses.iter().enumerate() {
            if s.guesses[..i].contains(g) {
                return err("guesses", format!("'{g}' appears twice"));
            }
        }
        if s.mesh < 2 {
            return err("mesh", format!("need at least 2 mesh intervals, found {}", s.mesh));
        }
        if let Some(m) = s.max_iter.filter(|m| *m < 0) {
            return err("max_iter", format!("must be ≥ 0, found {m}"));
        }
        if let Some(list) = &s.models {
            if let Some(m) = list.iter().find(|m| !MODELS.contains(&m.as_str())) {
                return err("models", format!("unknown model '{m}' (GEN, W, C, G, WC, WG, CG, WCG)"));
            }
            if !list.iter().any(|m| m == "GEN") {
                return err("models", "GEN is required (every comparison is against it)".into());
            }
        }
        if let Some(t) = s.solve_time_limit.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return err("solve_time_limit", format!("must be a positive number of seconds, found {t}"));
        }
        if s.solver.as_ref().is_some_and(|v| v.is_empty()) {
            return err("solver", "empty command".into());
        }
        if let Some(a) = self.analysis.as_ref().and_then(|a| a.alpha).filter(|a| !(*a > 0.0 && *a < 1.0)) {
            return Err(FormatError::new(file, "analysis.alpha", format!("expected a number in (0, 1), found {a}")));
        }
        if let Some(n) = self.analysis.as_ref().and_then(|a| a.spm_min_participants).filter(|n| *n < 2) {
            return Err(FormatError::new(
                file,
                "analysis.spm_min_participants",
                format!("expected a whole number of at least 2 (a paired t-test needs two pairs), found {n}"),
            ));
        }
        Ok(())
    }
}

struct IntegerVisitor;

impl serde::de::Visitor<'_> for IntegerVisitor {
    type Value = i64;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("an integer")
    }
    fn visit_i64<E>(self, v: i64) -> Result<i64, E> {
        Ok(v)
    }
    fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<i64, E> {
        i64::try_from(v).map_err(|_| E::custom(format!("integer {v} is too large")))
    }
}

/// A TOML integer, with "expected an integer" in type errors.
fn integer<'de, D: Deserializer<'de>>(d: D) -> Result<i64, D::Error> {
    d.deserialize_any(IntegerVisitor)
}

fn some_integer<'de, D: Deserializer<'de>>(d: D) -> Result<Option<i64>, D::Error> {
    integer(d).map(Some)
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "[study]\nparticipants = [\"P1.toml\"]\nout = \"out\"\nguesses = [\"quasi-random\", \"measured\"]\nmesh = 40\n";

    #[test]
    fn valid_study_files() {
        let s = StudyFile::parse(BASE, "S.toml").unwrap();
        assert_eq!((s.study.mesh, s.alpha(), s.models().len(), s.study.pass_personalization), (40, 0.05, 8, None));
        let text = format!(
            "{BASE}name = \"pilot\"\nconfig = \"sim.toml\"\nmax_iter = 3000\nmodels = [\"W\", \"GEN\"]\nsolver = [\"python3\", \"s.py\"]\n\
             pass_personalization = false\n\n[analysis]\nalpha = 0.01\n"
        );
        let s = StudyFile::parse(&text, "S.toml").unwrap();
        assert_eq!(
            (s.study.max_iter, s.alpha(), s.models(), s.study.pass_personalization),
            (Some(3000), 0.01, vec!["GEN".to_string(), "W".into()], Some(false))
        );
        let back: StudyFile = toml::from_str(&toml::to_string(&s).unwrap()).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn errors_name_file_and_key() {
        for (text, field, words) in [
            (BASE.replace("mesh = 40", "mesh = 40\nmeshh = 3"), "study.meshh", "unknown key (known: name, participants"),
            (BASE.replace("mesh = 40", "mesh = \"forty\""), "study.mesh", "expected an integer"),
            (BASE.replace("mesh = 40", "mesh = 1"), "study.mesh", "at least 2 mesh intervals"),
            (BASE.replace("out = \"out\"\n", ""), "study.out", "missing (required)"),
            (BASE.replace("[\"quasi-random\", \"measured\"]", "[\"quasi-random\"]"), "study.guesses", "at least 2 initial guesses"),
            (BASE.replace("\"measured\"]", "\"quasi-random\"]"), "study.guesses", "'quasi-random' appears twice"),
            (
                BASE.replace("\"measured\"]", "\"variant-solutions\", \"gen-solution\"]"),
                "study.guesses",
                "found 1 (besides gen-solution and",
            ),
            (BASE.replace("[\"P1.toml\"]", "[]"), "study.participants", "no participants"),
            (format!("{BASE}models = [\"W\", \"X\"]\n"), "study.models", "unknown model 'X'"),
            (format!("{BASE}models = [\"W\"]\n"), "study.models", "GEN is required"),
            (format!("{BASE}max_iter = -1\n"), "study.max_iter", "must be ≥ 0"),
            (format!("{BASE}solver = []\n"), "study.solver", "empty command"),
            (format!("{BASE}[analysis]\nalpha = 1.5\n"), "analysis.alpha", "in (0, 1)"),
            (format!("{BASE}[analysis]\nbeta = 1\n"), "analysis.beta", "unknown key (known: alpha, spm_min_participants)"),
            (format!("{BASE}[analysis]\nspm_min_participants = 1\n"), "analysis.spm_min_participants", "at least 2"),
            (format!("{BASE}[analysis]\nspm_min_participants = 2.5\n"), "analysis.spm_min_participants", "expected"),
            (format!("{BASE}[extra]\n"), "extra", "unknown table or key (expected [study]"),
            ("[analysis]\nalpha = 0.1\n".to_string(), "study", "missing [study] table"),
        ] {
            let e = StudyFile::parse(&text, "S.toml").expect_err(&text);
            assert_eq!(e.field, field, "{e}");
            assert!(e.message.contains(words), "'{words}' not in: {e}");
            assert!(e.to_string().starts_with(&format!("S.toml: {field}: ")), "{e}");
        }
    }
}
