//! Variants that are the same model. Without a geometry (GEO/MRI) model G = GEN, WG = W, CG = C and
//! WCG = WC; an exam without weakness makes W = GEN; and so on. A study solves each distinct model
//! once per guess and reports the result under every variant name it stands for.
//!
//! Sameness is decided from content, never from names: the SHA-256 of what `predgait simulate`
//! receives for a variant — the personalized `<V>.osim` bytes, the variant's entry of
//! `personalization.json` with the cost scale factors (when the study passes the personalization),
//! and the study's settings of the participant's solves (speed, mesh, SIM.toml, iteration limit). The
//! guess is common to every variant of one guess index, so equal digests mean equal problems from
//! every guess. Of a group of equal variants the representative is GEN when it is one of them, else
//! the first in the study's model order; the others are its aliases and are not solved.

use crate::store::{SolveSpec, Store, PERSONALIZED_MARK};
use crate::study_config::{GuessSpec, Study};
use predgait_formats::personalization::PersonalizationFile;
use predgait_formats::ParticipantFile;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;

/// A variant whose solves are another's.
#[derive(Debug, Clone, PartialEq)]
pub struct Alias {
    pub model: String,
    /// The representative: the model whose solves stand for this one.
    pub same_as: String,
    /// Why they are the same, e.g. "no geometry model".
    pub reason: String,
}

impl Alias {
    /// E.g. "G: same model as GEN (no geometry model)".
    pub fn describe(&self) -> String {
        format!("{}: same model as {} ({})", self.model, self.same_as, self.reason)
    }
}

/// A participant's variants by content.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Variants {
    /// Model → SHA-256 (hex) of what simulate receives for it; empty before personalization.
    pub digests: BTreeMap<String, String>,
    /// The models that are aliases (model → alias), in no particular order.
    pub aliases: BTreeMap<String, Alias>,
}

impl Variants {
    pub fn alias(&self, model: &str) -> Option<&Alias> {
        self.aliases.get(model)
    }

    /// The model whose solves stand for `model`'s: its representative, or itself.
    pub fn representative<'a>(&'a self, model: &'a str) -> &'a str {
        self.alias(model).map_or(model, |a| a.same_as.as_str())
    }

    /// The solve whose result stands for `s`: `s` itself, or its representative's solve from the
    /// same guess; `None` for an alias of GEN from the gen-solution guess (GEN is not continued
    /// from its own solution, so its other solves stand for the alias). GEN's solve from a
    /// model's solution is GEN's solve from its representative's, `None` where that is GEN.
    pub fn solve_for(&self, study: &Study, s: &SolveSpec) -> Option<SolveSpec> {
        if let GuessSpec::VariantSolution(m) = &study.guesses[s.guess] {
            let from = self.representative(m);
            if from == "GEN" {
                return None;
            }
            let guess = study.guesses.iter().position(|g| matches!(g, GuessSpec::VariantSolution(x) if x == from))?;
            return Some(SolveSpec { guess, ..s.clone() });
        }
        match self.alias(&s.model) {
            None => Some(s.clone()),
            Some(a) if a.same_as == "GEN" && study.guesses[s.guess] == GuessSpec::GenSolution => None,
            Some(a) => Some(SolveSpec { model: a.same_as.clone(), ..s.clone() }),
        }
    }

    /// The aliases in the study's model order.
    pub fn in_order<'a>(&'a self, study: &'a Study) -> impl Iterator<Item = &'a Alias> + 'a {
        study.models.iter().filter_map(|m| self.alias(m))
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The digest of variant `model` of a personalized participant (module doc): its `.osim` bytes, its
/// personalization entry with the cost scale factors (`personalization` given when the study passes
/// it) and the participant's solve settings.
fn model_digest(
    study: &Study,
    store: &Store,
    participant: &str,
    model: &str,
    personalization: Option<&PersonalizationFile>,
) -> Result<String, String> {
    let p = study.participants.iter().find(|p| p.id == participant).ok_or_else(|| format!("unknown participant {participant}"))?;
    let dir = store.personalized_dir(participant);
    let osim = dir.join(format!("{model}.osim"));
    let bytes = std::fs::read(&osim).map_err(|e| format!("{}: {e}", osim.display()))?;
    let mut h = Sha256::new();
    h.update(b"osim\0");
    h.update(Sha256::digest(&bytes));
    if let Some(file) = personalization {
        let json = dir.join("personalization.json").display().to_string();
        let entry = file.variant(model, &json).map_err(|e| e.to_string())?;
        let text = serde_json::to_string(&(entry, &file.cost_scale_factors)).map_err(|e| format!("{json}: models.{model}: {e}"))?;
        h.update(b"\0personalization\0");
        h.update(text.as_bytes());
    }
    let settings = format!(
        "speed={:?} mesh={} config={:?} max_iter={:?} pass_personalization={}",
        p.speed, study.mesh, study.config, study.max_iter, study.pass_personalization
    );
    h.update(b"\0settings\0");
    h.update(settings.as_bytes());
    Ok(hex(&h.finalize()))
}

/// The variant letters of a model name (GEN has none).
fn letters(model: &str) -> Vec<char> {
    if model == "GEN" {
        return Vec::new();
    }
    model.chars().filter(|c| "WCG".contains(*c)).collect()
}

/// Why `model` is the same as `same_as`: when `same_as`'s letters are a subset of `model`'s, the
/// extra personalizations changed nothing (and why, where known); otherwise the contents are equal.
fn reason(model: &str, same_as: &str, has_geo_model: bool) -> String {
    let (a, b) = (letters(model), letters(same_as));
    if !b.iter().all(|c| a.contains(c)) {
        return "identical model file and personalization".into();
    }
    let why: Vec<&str> = a
        .iter()
        .filter(|c| !b.contains(c))
        .map(|c| match c {
            'W' => "the exam gives no weakness",
            'C' => "the exam gives no contracture",
            _ if has_geo_model => "the geometry model changes nothing",
            _ => "no geometry model",
        })
        .collect();
    why.join(", ")
}

/// The variants of a participant from its personalized models; every model its own (no aliases)
/// while the participant is not personalized. Errors name the file that cannot be read.
pub fn variants(study: &Study, store: &Store, participant: &str) -> Result<Variants, String> {
    let dir = store.personalized_dir(participant);
    if !dir.join(PERSONALIZED_MARK).is_file() {
        return Ok(Variants::default());
    }
    let p = study.participants.iter().find(|p| p.id == participant).ok_or_else(|| format!("unknown participant {participant}"))?;
    let personalization = if study.pass_personalization {
        let path = dir.join("personalization.json");
        Some(PersonalizationFile::read(&path).map_err(|e| format!("{e} (the study passes the personalization: pass_personalization)"))?)
    } else {
        None
    };
    let has_geo_model = ParticipantFile::read(&p.file).map_err(|e| e.to_string())?.geo_model().is_some();
    let mut v = Variants::default();
    for m in &study.models {
        v.digests.insert(m.clone(), model_digest(study, store, participant, m, personalization.as_ref())?);
    }
    // Each group's representative: GEN if in it, else its first model in the study's order.
    let mut representative: BTreeMap<&str, &str> = BTreeMap::new();
    for m in study.models.iter().filter(|m| *m == "GEN").chain(study.models.iter().filter(|m| *m != "GEN")) {
        representative.entry(v.digests[m].as_str()).or_insert(m.as_str());
    }
    for m in &study.models {
        let rep = representative[v.digests[m].as_str()];
        if rep != m {
            let alias = Alias { model: m.clone(), same_as: rep.to_string(), reason: reason(m, rep, has_geo_model) };
            v.aliases.insert(m.clone(), alias);
        }
    }
    Ok(v)
}

/// [`variants`] of every participant, by id.
pub fn all_variants(study: &Study, store: &Store) -> Result<BTreeMap<String, Variants>, String> {
    study.participants.iter().map(|p| Ok((p.id.clone(), variants(study, store, &p.id)?))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reasons_name_what_changed_nothing() {
        assert_eq!(reason("G", "GEN", false), "no geometry model");
        assert_eq!(reason("WCG", "WC", false), "no geometry model");
        assert_eq!(reason("WCG", "WC", true), "the geometry model changes nothing");
        assert_eq!(reason("W", "GEN", false), "the exam gives no weakness");
        assert_eq!(reason("WG", "GEN", false), "the exam gives no weakness, no geometry model");
        assert_eq!(reason("C", "W", false), "identical model file and personalization");
    }
}
