//! Overriding the muscle-name tables from a TOML file (`predgait personalize
//! --tables FILE`), for models whose muscles the seed's tables do not name:
//!
//! ```toml
//! # replaces the whole weakness table (list every group that should apply)
//! [[muscle_group]]
//! name = "knee flexors"            # one of the seed's ten group names
//! exam_fields = ["strength_Knfl"]  # side suffix added; first measured wins
//! muscles = ["semimem", "semiten", "bifemsh", "grac", "sar"]
//! plantar_flexor = false           # optional (default false)
//!
//! # replaces only the lists given
//! [contracture_muscles]
//! soleus = ["soleus"]
//! gastrocnemii = ["med_gas", "lat_gas"]
//! knee_flexors = ["bifemlh", "semimem", "semiten", "grac", "sar"]
//! rectus_femoris = ["rect_fem"]
//! iliopsoas = ["iliacus", "psoas"]
//! ```

use crate::contracture::ContractureMuscles;
use crate::error::PersonalizeError;
use crate::exam::canonical;
use crate::weakness::{MuscleGroup, SEED_GROUPS};
use std::path::Path;

/// Read a tables file into (weakness groups, contracture muscles), starting
/// from the given defaults.
pub fn read_tables(
    path: &Path,
    groups: Vec<MuscleGroup>,
    contracture: ContractureMuscles,
) -> Result<(Vec<MuscleGroup>, ContractureMuscles), PersonalizeError> {
    let file = path.display().to_string();
    let err = |field: String, m: String| PersonalizeError::new(file.clone(), field, m);
    let text = std::fs::read_to_string(path).map_err(|e| err(String::new(), format!("cannot read file: {e}")))?;
    let doc: toml::Table = text.parse().map_err(|e| err(String::new(), format!("invalid TOML: {e}")))?;
    let strings = |v: Option<&toml::Value>, at: String| -> Result<Vec<String>, PersonalizeError> {
        let a = v.and_then(|v| v.as_array()).ok_or_else(|| err(at.clone(), "expected an array of strings".into()))?;
        let out: Vec<String> = a
            .iter()
            .map(|x| x.as_str().map(str::to_string))
            .collect::<Option<_>>()
            .ok_or_else(|| err(at.clone(), "expected an array of strings".into()))?;
        if out.is_empty() {
            return Err(err(at, "empty list".into()));
        }
        Ok(out)
    };
    let (mut groups, mut contracture) = (groups, contracture);
    for (k, v) in &doc {
        match k.as_str() {
            "muscle_group" => {
                let list = v.as_array().ok_or_else(|| err(k.clone(), "expected [[muscle_group]] tables".into()))?;
                groups = Vec::new();
                for (i, g) in list.iter().enumerate() {
                    let at = |f: &str| format!("muscle_group[{i}].{f}");
                    let t = g.as_table().ok_or_else(|| err(format!("muscle_group[{i}]"), "expected a table".into()))?;
                    for key in t.keys() {
                        if !["name", "exam_fields", "muscles", "plantar_flexor"].contains(&key.as_str()) {
                            return Err(err(at(key), "unknown key (name, exam_fields, muscles, plantar_flexor)".into()));
                        }
                    }
                    let name = t.get("name").and_then(|v| v.as_str()).ok_or_else(|| err(at("name"), "missing group name".into()))?;
                    if !SEED_GROUPS.iter().any(|g| g.0 == name) {
                        let known: Vec<&str> = SEED_GROUPS.iter().map(|g| g.0).collect();
                        return Err(err(at("name"), format!("unknown group '{name}' (known: {})", known.join(", "))));
                    }
                    let plantar_flexor = match t.get("plantar_flexor") {
                        None => false,
                        Some(toml::Value::Boolean(b)) => *b,
                        Some(other) => return Err(err(at("plantar_flexor"), format!("expected true or false, found {other}"))),
                    };
                    groups.push(MuscleGroup {
                        name: name.to_string(),
                        exam_fields: strings(t.get("exam_fields"), at("exam_fields"))?.iter().map(|f| canonical(f)).collect(),
                        muscles: strings(t.get("muscles"), at("muscles"))?,
                        plantar_flexor,
                    });
                }
            }
            "contracture_muscles" => {
                let t = v.as_table().ok_or_else(|| err(k.clone(), "expected a table".into()))?;
                for (key, list) in t {
                    let at = format!("contracture_muscles.{key}");
                    let slot = match key.as_str() {
                        "soleus" => &mut contracture.soleus,
                        "gastrocnemii" => &mut contracture.gastrocnemii,
                        "knee_flexors" => &mut contracture.knee_flexors,
                        "rectus_femoris" => &mut contracture.rectus_femoris,
                        "iliopsoas" => &mut contracture.iliopsoas,
                        _ => return Err(err(at, "unknown key (soleus, gastrocnemii, knee_flexors, rectus_femoris, iliopsoas)".into())),
                    };
                    *slot = strings(Some(list), at)?;
                }
            }
            _ => return Err(err(k.clone(), "unknown table (muscle_group, contracture_muscles)".into())),
        }
    }
    Ok((groups, contracture))
}
