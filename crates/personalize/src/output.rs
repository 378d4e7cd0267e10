//! Output of a personalization: the eight .osim files, `personalization.json`
//! (issue #6 contract) and a readable change table.

use crate::contracture::{FitStatus, TARGET_TORQUE};
use crate::error::PersonalizeError;
use crate::pipeline::Personalization;
use predgait_formats::participant::valid_id;
use predgait_formats::personalization::{
    Change as FileChange, LimitTorqueOnsets, MuscleParameters, PersonalizationFile, VariantParameters,
};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

impl Personalization {
    /// `personalization.json`: every muscle and every limit-torque coordinate
    /// of every model, and the list of changes.
    pub fn to_file(&self) -> PersonalizationFile {
        let mut models = BTreeMap::new();
        for v in &self.variants {
            let model = if v.geo { self.geo.as_ref().expect("geo variant has a GEO model") } else { &self.gen };
            let muscles = model
                .muscles
                .iter()
                .zip(&v.params.muscles)
                .map(|(mu, p)| {
                    (
                        mu.name.clone(),
                        MuscleParameters {
                            active_force_scale: Some(p.active_force_scale),
                            max_isometric_force: Some(p.max_isometric_force),
                            optimal_fiber_length: Some(p.optimal_fiber_length),
                            tendon_slack_length: Some(p.tendon_slack_length),
                        },
                    )
                })
                .collect();
            let coordinates = model
                .coordinates
                .iter()
                .zip(&v.params.limits)
                .filter_map(|(co, l)| {
                    l.map(|l| (co.name.clone(), LimitTorqueOnsets { limit_torque_lower_onset: l.lower, limit_torque_upper_onset: l.upper }))
                })
                .collect();
            models.insert(v.name.to_string(), VariantParameters { muscles, coordinates });
        }
        let changes = self
            .changes
            .iter()
            .map(|c| FileChange {
                exam_field: c.exam_field.clone(),
                exam_value: c.exam_value,
                model: c.model.clone(),
                new: c.new,
                old: c.old,
                parameter: c.parameter.clone(),
                target: c.target.clone(),
            })
            .collect();
        PersonalizationFile { models, changes, cost_scale_factors: Some(self.cost_scale_factors) }
    }

    /// The readable table: notes, contracture fits, then every change.
    pub fn change_table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# Personalization of {} ({})", self.participant.id, self.participant.source.display());
        let _ = writeln!(s, "\n## Notes");
        for w in &self.warnings {
            let _ = writeln!(s, "- warning: {w}");
        }
        for n in &self.notes {
            let _ = writeln!(s, "- {n}");
        }
        for (title, c) in [("GEN", &self.contractures_gen), ("GEO", &self.contractures_geo)] {
            if title == "GEO" && self.geo.is_none() {
                continue;
            }
            let _ = writeln!(s, "\n## Contracture fits on {title} (net joint torque {TARGET_TORQUE} N·m at 1 % activation)");
            for f in &c.fits {
                let posture: Vec<String> = f.posture.iter().map(|(n, v)| format!("{n}={:.1}°", v.to_degrees())).collect();
                let status = match f.status {
                    FitStatus::Fitted => "fitted",
                    FitStatus::AlreadyAtTarget => "already ≥ target at nominal l_opt: unchanged",
                    FitStatus::BoundReached => "TARGET NOT REACHED at the smallest scale",
                };
                let _ = writeln!(
                    s,
                    "- {}: {} = {} → l_opt × {:.4} ({}); {} torque {:.3} → {:.3} N·m (target {:.1}) at {}",
                    f.rule,
                    f.exam_field,
                    f.exam_value,
                    f.scale,
                    status,
                    f.coordinate,
                    f.torque_nominal,
                    f.torque,
                    f.target,
                    posture.join(", ")
                );
            }
        }
        let _ = writeln!(s, "\n## Changes relative to GEN (GEN: relative to the input model)");
        let _ = writeln!(s, "{:<5} {:<28} {:<26} {:>14} {:>14}  source", "model", "target", "parameter", "old", "new");
        for c in &self.changes {
            let src = match (&c.exam_field, c.exam_value) {
                (Some(f), Some(v)) => format!("{f} = {v}"),
                (Some(f), None) => f.clone(),
                _ => "-".into(),
            };
            let _ = writeln!(s, "{:<5} {:<28} {:<26} {:>14.6} {:>14.6}  {src}", c.model, c.target, c.parameter, c.old, c.new);
        }
        s
    }

    /// File name of a variant's model.
    pub fn model_file(&self, variant: &str) -> String {
        format!("{}_{variant}.osim", self.participant.id)
    }

    /// Write the eight models, `personalization.json` and `changes.md` into `dir`. The file names
    /// start with the participant id, which is checked to be a plain name (letters, digits, `_`,
    /// `-`, `.`; see [`valid_id`]) so no file lands outside `dir`.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, PersonalizeError> {
        let id = &self.participant.id;
        if !valid_id(id) {
            return Err(PersonalizeError::new(
                self.participant.source.display().to_string(),
                "participant.id",
                format!("'{id}' may contain only letters, digits, '_', '-', '.' (not first): it names the output files"),
            ));
        }
        let fail = |p: &Path, e: std::io::Error| PersonalizeError::new(p.display().to_string(), "", format!("cannot write: {e}"));
        std::fs::create_dir_all(dir).map_err(|e| fail(dir, e))?;
        let mut written = Vec::new();
        for v in &self.variants {
            let p = dir.join(self.model_file(v.name));
            std::fs::write(&p, v.osim.render()).map_err(|e| fail(&p, e))?;
            written.push(p);
        }
        let p = dir.join("personalization.json");
        std::fs::write(&p, self.to_file().to_json()).map_err(|e| fail(&p, e))?;
        written.push(p);
        let p = dir.join("changes.md");
        std::fs::write(&p, self.change_table()).map_err(|e| fail(&p, e))?;
        written.push(p);
        Ok(written)
    }
}
