//! The participant file (TOML): read by `predgait personalize` (the model(s), anthropometry, imposed
//! speed, clinical exam, measured gait trials) and by `predgait study` (id, speed, gait trials and
//! their heel-strike events). One definition, [`ParticipantFile`], serves both; each reader adds the
//! checks only it needs (personalize: the files exist; study: the gait trials and their events are
//! given).
//!
//! ```toml
//! [participant]
//! id = "BCN_CP1"                  # letters, digits, '_', '-', '.' (names folders and files)
//! model = "BCN_CP1_PredSim.osim"  # scaled (or generic) model: the GEN source
//! geo_model = "BCN_CP1_GEO.osim"  # optional MRI-informed model
//! mass = 31.0                     # kg (optional: the model's mass)
//! height = 1.40                   # m (optional)
//! model_height = 1.70             # m (optional: the generic model's height;
//!                                 #  with `height`, lengths scale by their ratio)
//! speed = 1.124                   # m/s (optional for the study: measured from the markers)
//! exam = "CE_BCN_CP1.xlsx"        # .xlsx, .csv or .toml
//! gait = ["CP4_T0_10_L_IK.mot", "walk01_IK.mot"]   # measured IK trials
//!
//! [gait_events."CP4_T0_10_L_IK.mot"]   # heel-strike times (s) per side in that trial
//! left = [1.59, 2.86]
//! right = []
//!
//! [gait_events."right_2D/T10_IK.mot"] # or heel strikes and toe offs from marker trajectories
//! markers = "markers/T10.trc"          # (Zeni et al. 2008; walking speed from the PSIS markers)
//! sides = ["right"]                    # the legs this IK serves (default both)
//! heel_markers = ["LHEE", "RHEE"]      # marker names [left, right], Plug-in Gait's by default;
//! toe_markers = ["LTOE", "RTOE"]       # likewise the toe and PSIS markers
//! psis_markers = ["LPSI", "RPSI"]
//!
//! [gait_events."walk01_IK.mot"]        # or heel strikes from the vertical GRF onset
//! grf = "walk01_grf.mot"
//! grf_left = "2_ground_force_vy"       # the column under the left foot
//! grf_right = "1_ground_force_vy"
//! grf_threshold = 20.0                 # N (default 20)
//! ```
//!
//! The types hold the paths as written; [`ParticipantFile::resolve`] and the accessors
//! ([`ParticipantFile::model`], …) resolve them relative to the file's folder. Unknown keys, wrong
//! types, non-positive numbers and inconsistent events are [`FormatError`]s naming the file and the
//! field (`participant.mass`, `gait_events."walk01_IK.mot".grf_left`, …).

use crate::error::FormatError;
use crate::toml_read::{from_toml, toml_key, Context};
use serde::{Deserialize, Deserializer, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Default contact threshold on the vertical GRF, N (the 20 N the predicted gait uses as well).
pub const DEFAULT_GRF_THRESHOLD_N: f64 = 20.0;

/// The whole participant file.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ParticipantFile {
    pub participant: Participant,
    /// Heel-strike events per gait trial, keyed by the trial as written in `participant.gait`
    /// (the study's part; `predgait personalize` ignores it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gait_events: Option<BTreeMap<String, GaitEvents>>,
    /// Folder of the file, against which relative paths are resolved (not part of the file).
    #[serde(skip)]
    pub dir: PathBuf,
}

/// `[participant]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Participant {
    /// Letters, digits, `_`, `-`, `.`, not starting with `.` (see [`valid_id`]).
    pub id: String,
    /// The scaled (or generic) model, source of GEN. Required by `predgait personalize`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<PathBuf>,
    /// MRI-informed model (same muscles and coordinates), source of the G variants.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geo_model: Option<PathBuf>,
    /// Subject mass, kg, in [1, 300]; `None`: the model's mass.
    #[serde(default, deserialize_with = "some_number", skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// Subject height, m, in [0.3, 2.5].
    #[serde(default, deserialize_with = "some_number", skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
    /// Height of the (generic) model, m, in [0.3, 2.5]; with `height`, segment lengths are scaled
    /// by height / model_height.
    #[serde(default, deserialize_with = "some_number", skip_serializing_if = "Option::is_none")]
    pub model_height: Option<f64>,
    /// Imposed walking speed, m/s, in (0, 5]. `predgait personalize` does not use it; the study
    /// measures it from the marker trials when it is not given.
    #[serde(default, deserialize_with = "some_number", skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// Clinical exam (.xlsx, .csv or .toml). Required by `predgait personalize`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exam: Option<PathBuf>,
    /// Measured IK trials (.mot). Required and non-empty for `predgait study`.
    #[serde(default, deserialize_with = "some_file_names", skip_serializing_if = "Option::is_none")]
    pub gait: Option<Vec<PathBuf>>,
}

/// `[gait_events."TRIAL"]`: heel strikes per side, detected from the marker trajectories in
/// `markers` (for the legs in `sides`, default both), detected from the vertical ground reaction
/// force in `grf` (columns `grf_left`, `grf_right`), or typed in (`left`, `right`) — in that
/// order of preference; each side has one source (two for one side are an error). A side with
/// none has no heel strikes.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GaitEvents {
    /// Left heel-strike times, s.
    #[serde(default, deserialize_with = "some_numbers", skip_serializing_if = "Option::is_none")]
    pub left: Option<Vec<f64>>,
    /// Right heel-strike times, s.
    #[serde(default, deserialize_with = "some_numbers", skip_serializing_if = "Option::is_none")]
    pub right: Option<Vec<f64>>,
    /// GRF .mot/.sto file recorded with the trial.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grf: Option<PathBuf>,
    /// Vertical-force column under the left foot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grf_left: Option<String>,
    /// Vertical-force column under the right foot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grf_right: Option<String>,
    /// Contact threshold, N (default [`DEFAULT_GRF_THRESHOLD_N`]).
    #[serde(default, deserialize_with = "some_number", skip_serializing_if = "Option::is_none")]
    pub grf_threshold: Option<f64>,
    /// Marker trajectories (.trc) recorded with the trial.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub markers: Option<PathBuf>,
    /// The legs whose events come from `markers` (`"left"`, `"right"`; default both): the legs
    /// this IK trial serves (a 2D IK per side holds one valid leg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sides: Option<Vec<String>>,
    /// Left and right heel marker names in `markers` (default Plug-in Gait's `["LHEE", "RHEE"]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heel_markers: Option<Vec<String>>,
    /// Left and right toe markers (default `["LTOE", "RTOE"]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub toe_markers: Option<Vec<String>>,
    /// Left and right posterior superior iliac spine markers (default `["LPSI", "RPSI"]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub psis_markers: Option<Vec<String>>,
}

impl GaitEvents {
    /// The contact threshold, N.
    pub fn threshold(&self) -> f64 {
        self.grf_threshold.unwrap_or(DEFAULT_GRF_THRESHOLD_N)
    }

    /// Whether the events of `side` (`"left"` or `"right"`) come from the markers.
    pub fn from_markers(&self, side: &str) -> bool {
        self.markers.is_some() && self.sides.as_ref().is_none_or(|s| s.iter().any(|x| x == side))
    }
}

/// Longest id: file names made of it (`<id>__<model>__g<k>.json`, …) stay within the 255 bytes
/// file systems allow.
pub const MAX_ID_LEN: usize = 64;

/// Ids name folders of the study's result store and personalized files: letters, digits, `_`,
/// `-`, `.` only, not empty, not starting with `.` (so never `..` or a hidden file), at most
/// [`MAX_ID_LEN`] characters. Without `/` or `\` an id is one path component: joined to an output
/// folder it stays inside it.
pub fn valid_id(id: &str) -> bool {
    !id.is_empty() && id.len() <= MAX_ID_LEN && !id.starts_with('.') && id.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
}

/// `p` relative to the folder `dir` unless absolute.
pub fn relative_to(dir: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        dir.join(p)
    }
}

impl ParticipantFile {
    /// Read, parse and validate a participant file.
    pub fn read(path: &Path) -> Result<ParticipantFile, FormatError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| FormatError::new(&file, "", format!("cannot read file: {e}")))?;
        let mut p = ParticipantFile::parse(&text, &file)?;
        p.dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        Ok(p)
    }

    /// Parse and validate the text of a participant file; `file` names it in errors. Relative
    /// paths resolve against the current folder until `dir` is set.
    pub fn parse(text: &str, file: &str) -> Result<ParticipantFile, FormatError> {
        let p: ParticipantFile = from_toml(text, file, Context::Participant)?;
        p.validate(file)?;
        Ok(p)
    }

    /// A path written in the file, resolved against the file's folder.
    pub fn resolve(&self, p: &Path) -> PathBuf {
        relative_to(&self.dir, p)
    }

    pub fn model(&self) -> Option<PathBuf> {
        self.participant.model.as_deref().map(|p| self.resolve(p))
    }

    pub fn geo_model(&self) -> Option<PathBuf> {
        self.participant.geo_model.as_deref().map(|p| self.resolve(p))
    }

    pub fn exam(&self) -> Option<PathBuf> {
        self.participant.exam.as_deref().map(|p| self.resolve(p))
    }

    /// The gait trials, resolved (empty when `gait` is absent).
    pub fn gait(&self) -> Vec<PathBuf> {
        self.participant.gait.iter().flatten().map(|p| self.resolve(p)).collect()
    }

    /// The events of gait trial `trial` (as written in `participant.gait`).
    pub fn events(&self, trial: &Path) -> Option<&GaitEvents> {
        self.gait_events.as_ref()?.iter().find(|(k, _)| Path::new(k.as_str()) == trial).map(|(_, e)| e)
    }

    /// The checks every reader needs; the serde types have already checked keys and types.
    fn validate(&self, file: &str) -> Result<(), FormatError> {
        let err = |field: String, m: String| Err(FormatError::new(file, field, m));
        let p = &self.participant;
        let field = |k: &str| format!("participant.{k}");
        if !valid_id(&p.id) {
            return err(
                field("id"),
                format!("'{}' may contain only letters, digits, '_', '-', '.' (not first), at most {MAX_ID_LEN} characters", p.id),
            );
        }
        for (k, v) in [("model", &p.model), ("geo_model", &p.geo_model), ("exam", &p.exam)] {
            if v.as_ref().is_some_and(|v| v.as_os_str().is_empty()) {
                return err(field(k), "expected a non-empty string, found \"\"".into());
            }
        }
        for (i, g) in p.gait.iter().flatten().enumerate() {
            if g.as_os_str().is_empty() {
                return err(field(&format!("gait[{i}]")), "expected a file name, found \"\"".into());
            }
        }
        for (k, v) in [("mass", p.mass), ("height", p.height), ("model_height", p.model_height), ("speed", p.speed)] {
            if let Some(v) = v.filter(|v| !(v.is_finite() && *v > 0.0)) {
                return err(field(k), format!("must be positive, found {v}"));
            }
        }
        if let Some(m) = p.mass.filter(|m| !(1.0..=300.0).contains(m)) {
            return err(field("mass"), format!("mass must be in [1, 300] kg, found {m}"));
        }
        for (k, v) in [("height", p.height), ("model_height", p.model_height)] {
            if let Some(h) = v.filter(|h| !(0.3..=2.5).contains(h)) {
                return err(field(k), format!("height must be in [0.3, 2.5] m, found {h}"));
            }
        }
        if p.model_height.is_some() && p.height.is_none() {
            return err(field("model_height"), "given without the participant's height".into());
        }
        if let Some(v) = p.speed.filter(|v| *v > 5.0) {
            return err(field("speed"), format!("walking speed must be at most 5 m/s, found {v}"));
        }
        let gait = p.gait.as_deref().unwrap_or_default();
        for (trial, e) in self.gait_events.iter().flatten() {
            let sec = format!("gait_events.{}", toml_key(trial));
            if !gait.iter().any(|g| g == Path::new(trial)) {
                return err(sec, "not one of participant.gait".into());
            }
            for (side, list) in [("left", &e.left), ("right", &e.right)] {
                if let Some(v) = list.iter().flatten().find(|v| !v.is_finite()) {
                    return err(format!("{sec}.{side}"), format!("heel-strike times must be finite, found {v}"));
                }
            }
            for (k, v) in [("grf", &e.grf), ("markers", &e.markers)] {
                if v.as_ref().is_some_and(|g| g.as_os_str().is_empty()) {
                    return err(format!("{sec}.{k}"), "expected a non-empty string, found \"\"".into());
                }
            }
            for (k, v) in [("heel_markers", &e.heel_markers), ("toe_markers", &e.toe_markers), ("psis_markers", &e.psis_markers)] {
                let Some(names) = v else { continue };
                if e.markers.is_none() {
                    return err(format!("{sec}.{k}"), "given without markers = \"FILE.trc\"".into());
                }
                if names.len() != 2 || names.iter().any(|n| n.trim().is_empty()) {
                    return err(format!("{sec}.{k}"), format!("expected two marker names [left, right], found {names:?}"));
                }
            }
            match (&e.markers, &e.sides) {
                (None, Some(_)) => return err(format!("{sec}.sides"), "given without markers = \"FILE.trc\"".into()),
                (_, Some(sides)) => {
                    if sides.is_empty() {
                        return err(format!("{sec}.sides"), "no legs (give \"left\", \"right\" or both)".into());
                    }
                    for (i, s) in sides.iter().enumerate() {
                        if s != "left" && s != "right" || sides[..i].contains(s) {
                            return err(format!("{sec}.sides[{i}]"), format!("expected \"left\" or \"right\", once each, found \"{s}\""));
                        }
                    }
                }
                _ => {}
            }
            for (side, list, col) in [("left", &e.left, &e.grf_left), ("right", &e.right, &e.grf_right)] {
                if e.from_markers(side) && (list.is_some() || col.is_some()) {
                    let key = if list.is_some() { side.to_string() } else { format!("grf_{side}") };
                    return err(
                        format!("{sec}.{key}"),
                        format!(
                            "the {side} events come from markers (one source per side): remove {key}, or leave \"{side}\" out of sides"
                        ),
                    );
                }
            }
            match &e.grf {
                None => {
                    if e.grf_left.is_some() || e.grf_right.is_some() || e.grf_threshold.is_some() {
                        return err(sec, "grf_left / grf_right / grf_threshold need grf = \"FILE.mot\"".into());
                    }
                }
                Some(_) => {
                    for (side, list, col) in [("left", &e.left, &e.grf_left), ("right", &e.right, &e.grf_right)] {
                        if list.is_none() && col.is_none() && !e.from_markers(side) {
                            return err(
                                format!("{sec}.grf_{side}"),
                                format!("missing (the GRF column under the {side} foot), or give {side} = [...]"),
                            );
                        }
                    }
                    if let Some(t) = e.grf_threshold.filter(|t| !(t.is_finite() && *t > 0.0)) {
                        return err(format!("{sec}.grf_threshold"), format!("must be positive, found {t}"));
                    }
                }
            }
        }
        Ok(())
    }
}

struct NumberVisitor;

impl serde::de::Visitor<'_> for NumberVisitor {
    type Value = f64;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a number")
    }
    fn visit_f64<E>(self, v: f64) -> Result<f64, E> {
        Ok(v)
    }
    fn visit_i64<E>(self, v: i64) -> Result<f64, E> {
        Ok(v as f64)
    }
    fn visit_u64<E>(self, v: u64) -> Result<f64, E> {
        Ok(v as f64)
    }
}

/// A TOML float or integer as `f64`, with "expected a number" in type errors.
fn number<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    d.deserialize_any(NumberVisitor)
}

pub(crate) fn some_number<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    number(d).map(Some)
}

struct Number(f64);

impl<'de> Deserialize<'de> for Number {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        number(d).map(Number)
    }
}

/// An array of numbers, with "expected an array of numbers" in type errors.
fn some_numbers<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<f64>>, D::Error> {
    struct V;
    impl<'de> serde::de::Visitor<'de> for V {
        type Value = Vec<f64>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("an array of numbers")
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut s: A) -> Result<Vec<f64>, A::Error> {
            let mut v = Vec::new();
            while let Some(Number(x)) = s.next_element()? {
                v.push(x);
            }
            Ok(v)
        }
    }
    d.deserialize_seq(V).map(Some)
}

struct FileName(PathBuf);

impl<'de> Deserialize<'de> for FileName {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = PathBuf;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a file name")
            }
            fn visit_str<E>(self, s: &str) -> Result<PathBuf, E> {
                Ok(PathBuf::from(s))
            }
        }
        d.deserialize_str(V).map(FileName)
    }
}

/// An array of file names, with "expected an array of file names" in type errors.
fn some_file_names<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<PathBuf>>, D::Error> {
    struct V;
    impl<'de> serde::de::Visitor<'de> for V {
        type Value = Vec<PathBuf>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("an array of file names")
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut s: A) -> Result<Vec<PathBuf>, A::Error> {
            let mut v = Vec::new();
            while let Some(FileName(x)) = s.next_element()? {
                v.push(x);
            }
            Ok(v)
        }
    }
    d.deserialize_seq(V).map(Some)
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "[participant]\nid = \"BCN_CP1\"\nmodel = \"m.osim\"\nspeed = 1.124\nexam = \"e.xlsx\"\n";

    fn parse(text: &str) -> Result<ParticipantFile, FormatError> {
        ParticipantFile::parse(text, "P.toml")
    }

    /// The error's Display, checked to name the file.
    fn error(text: &str) -> FormatError {
        let e = parse(text).expect_err(text);
        assert!(e.to_string().starts_with("P.toml: "), "{e}");
        e
    }

    #[test]
    fn valid_file_with_all_keys() {
        let text = format!(
            "{BASE}geo_model = \"g.osim\"\nmass = 31\nheight = 1.4\nmodel_height = 1.7\ngait = [\"a.mot\", \"sub/b.mot\"]\n\n\
             [gait_events.\"a.mot\"]\nleft = [1.59, 2.86]\nright = []\n\n[gait_events.\"sub/b.mot\"]\ngrf = \"b_grf.mot\"\n\
             grf_left = \"2_vy\"\ngrf_right = \"1_vy\"\ngrf_threshold = 30\n"
        );
        let mut p = parse(&text).unwrap();
        let q = &p.participant;
        assert_eq!((q.id.as_str(), q.speed, q.mass, q.height, q.model_height), ("BCN_CP1", Some(1.124), Some(31.0), Some(1.4), Some(1.7)));
        assert_eq!(q.model.as_deref(), Some(Path::new("m.osim")));
        let a = p.events(Path::new("a.mot")).unwrap();
        assert_eq!((a.left.as_deref(), a.right.as_deref(), a.threshold()), (Some(&[1.59, 2.86][..]), Some(&[][..]), 20.0));
        let b = p.events(Path::new("sub/b.mot")).unwrap();
        assert_eq!((b.grf_left.as_deref(), b.grf_right.as_deref(), b.threshold()), (Some("2_vy"), Some("1_vy"), 30.0));
        assert_eq!(b.left, None);
        // paths resolve against the file's folder unless absolute
        p.dir = PathBuf::from("/data/p1");
        assert_eq!(p.model(), Some(PathBuf::from("/data/p1/m.osim")));
        assert_eq!(p.gait(), vec![PathBuf::from("/data/p1/a.mot"), PathBuf::from("/data/p1/sub/b.mot")]);
        assert_eq!(p.resolve(Path::new("/abs/x.mot")), PathBuf::from("/abs/x.mot"));
        // the serde types round-trip
        let back: ParticipantFile = toml::from_str(&toml::to_string(&p).unwrap()).unwrap();
        assert_eq!((back.participant, back.gait_events), (p.participant, p.gait_events));
    }

    #[test]
    fn minimal_file_for_the_study_and_for_personalize() {
        let p = parse("[participant]\nid = \"X\"\n").unwrap();
        assert_eq!(p.participant.speed, None, "the study may measure the speed");
        assert!(p.gait().is_empty());
        assert_eq!((p.participant.model, p.participant.gait, p.gait_events), (None, None, None));
        parse(BASE).unwrap();
    }

    #[test]
    fn unknown_keys_are_named() {
        let e = error(&format!("{BASE}colour = 3\n"));
        assert_eq!(e.field, "participant.colour");
        assert!(e.message.starts_with("unknown key (known: id, model, geo_model"), "{e}");
        let e = error(&format!("{BASE}gait = [\"a.mot\"]\n[gait_events.\"a.mot\"]\nleft = [1.0]\nlefft = [2.0]\n"));
        assert_eq!(e.field, "gait_events.\"a.mot\".lefft");
        assert!(e.message.contains("unknown key (known: left, right, grf"), "{e}");
        let e = error(&format!("{BASE}[extra]\nx = 1\n"));
        assert_eq!(e.field, "extra");
        assert!(e.message.contains("unknown table or key (expected [participant]"), "{e}");
        let e = error("id = \"X\"\nspeed = 1\n");
        assert!(e.message.contains("unknown table or key"), "{e}");
    }

    #[test]
    fn missing_and_mistyped_values_are_named() {
        for (text, field, words) in [
            (BASE.replace("id = \"BCN_CP1\"\n", ""), "participant.id", "missing (required)"),
            ("[gait_events]\n".to_string(), "participant", "missing [participant] table"),
            (format!("{BASE}height = \"tall\"\n"), "participant.height", "expected a number, found string \"tall\""),
            (BASE.replace("id = \"BCN_CP1\"", "id = 4"), "participant.id", "expected a string"),
            (format!("{BASE}gait = [\"a.mot\", 3]\n"), "participant.gait[1]", "expected a file name"),
            (format!("{BASE}gait = \"a.mot\"\n"), "participant.gait", "expected an array of file names"),
            (
                format!("{BASE}gait = [\"a.mot\"]\n[gait_events.\"a.mot\"]\nleft = [1, \"x\"]\n"),
                "gait_events.\"a.mot\".left[1]",
                "expected a number",
            ),
            (
                format!("{BASE}gait = [\"a.mot\"]\n[gait_events.\"a.mot\"]\nright = 2.0\n"),
                "gait_events.\"a.mot\".right",
                "expected an array of numbers",
            ),
            (BASE.replace("model = \"m.osim\"", "model = \"\""), "participant.model", "non-empty"),
        ] {
            let e = error(&text);
            assert_eq!(e.field, field, "{e}");
            assert!(e.message.contains(words), "'{words}' not in: {e}");
            assert!(e.to_string().contains(&format!("P.toml: {field}: ")), "{e}");
        }
        let e = error("[participant\n");
        assert!(e.field.is_empty() && e.message.starts_with("invalid TOML"), "{e}");
    }

    #[test]
    fn numbers_must_be_positive_and_plausible() {
        for (text, field, words) in [
            (BASE.replace("speed = 1.124", "speed = 0"), "participant.speed", "must be positive, found 0"),
            (BASE.replace("speed = 1.124", "speed = -1.1"), "participant.speed", "must be positive, found -1.1"),
            (BASE.replace("speed = 1.124", "speed = nan"), "participant.speed", "must be positive"),
            (BASE.replace("speed = 1.124", "speed = 7"), "participant.speed", "at most 5 m/s"),
            (format!("{BASE}mass = -3\n"), "participant.mass", "must be positive"),
            (format!("{BASE}mass = 900\n"), "participant.mass", "[1, 300]"),
            (format!("{BASE}height = 0\n"), "participant.height", "must be positive"),
            (format!("{BASE}model_height = 1.7\n"), "participant.model_height", "without the participant's height"),
            (format!("{BASE}height = 1.2\nmodel_height = 17\n"), "participant.model_height", "[0.3, 2.5]"),
        ] {
            let e = error(&text);
            assert_eq!(e.field, field, "{e}");
            assert!(e.message.contains(words), "'{words}' not in: {e}");
        }
    }

    #[test]
    fn ids_name_folders() {
        for id in ["BCN_CP1", "p-1.v2", "X"] {
            assert!(valid_id(id), "{id}");
            parse(&BASE.replace("BCN_CP1", id)).unwrap();
        }
        let long = "x".repeat(MAX_ID_LEN + 1);
        for id in ["", ".hidden", "P 1", "a/b", "é", "..", "../../x/pwn", "/abs/pwn", "a\\b", &long] {
            assert!(!valid_id(id), "{id}");
            let e = error(&BASE.replace("BCN_CP1", id));
            assert_eq!(e.field, "participant.id", "{e}");
            assert!(e.message.contains("letters, digits"), "{e}");
        }
    }

    #[test]
    fn gait_events_forms() {
        let with = |events: &str| format!("{BASE}gait = [\"walk.mot\"]\n\n[gait_events.\"walk.mot\"]\n{events}");
        // typed-in, GRF-detected, and mixed (a typed-in side keeps its list)
        for events in [
            "left = [0.65]\nright = [0.1, 1.2]\n",
            "grf = \"g.mot\"\ngrf_left = \"l\"\ngrf_right = \"r\"\n",
            "grf = \"g.mot\"\nleft = [0.65]\ngrf_right = \"r\"\n",
            "markers = \"w.trc\"\n",
            "markers = \"w.trc\"\nheel_markers = [\"L.Heel\", \"R.Heel\"]\npsis_markers = [\"LPSIS\", \"RPSIS\"]\n",
            "markers = \"w.trc\"\nsides = [\"left\"]\nright = [0.1, 1.2]\n",
            "markers = \"w.trc\"\nsides = [\"right\"]\ngrf = \"g.mot\"\ngrf_left = \"l\"\n",
            "",
        ] {
            parse(&with(events)).unwrap_or_else(|e| panic!("{events}: {e}"));
        }
        for (events, field, words) in [
            ("grf = \"g.mot\"\ngrf_right = \"r\"\n", "gait_events.\"walk.mot\".grf_left", "missing (the GRF column under the left foot)"),
            ("left = [1.0]\ngrf_left = \"l\"\n", "gait_events.\"walk.mot\"", "need grf = \"FILE.mot\""),
            (
                "grf = \"g.mot\"\ngrf_left = \"l\"\ngrf_right = \"r\"\ngrf_threshold = -5\n",
                "gait_events.\"walk.mot\".grf_threshold",
                "must be positive",
            ),
            ("grf = 3\n", "gait_events.\"walk.mot\".grf", "expected"),
            ("left = [inf]\n", "gait_events.\"walk.mot\".left", "finite"),
            ("markers = \"w.trc\"\nleft = [1.0]\n", "gait_events.\"walk.mot\".left", "come from markers (one source per side)"),
            (
                "markers = \"w.trc\"\nsides = [\"left\"]\ngrf = \"g.mot\"\ngrf_left = \"l\"\ngrf_right = \"r\"\n",
                "gait_events.\"walk.mot\".grf_left",
                "come from markers",
            ),
            ("sides = [\"left\"]\n", "gait_events.\"walk.mot\".sides", "without markers"),
            ("markers = \"w.trc\"\nsides = []\n", "gait_events.\"walk.mot\".sides", "no legs"),
            ("markers = \"w.trc\"\nsides = [\"left\", \"left\"]\n", "gait_events.\"walk.mot\".sides[1]", "once each"),
            ("markers = \"w.trc\"\nsides = [\"up\"]\n", "gait_events.\"walk.mot\".sides[0]", "\"left\" or \"right\""),
            ("markers = \"\"\n", "gait_events.\"walk.mot\".markers", "non-empty"),
            ("heel_markers = [\"a\", \"b\"]\n", "gait_events.\"walk.mot\".heel_markers", "without markers"),
            ("markers = \"w.trc\"\ntoe_markers = [\"LTOE\"]\n", "gait_events.\"walk.mot\".toe_markers", "two marker names [left, right]"),
            ("markers = \"w.trc\"\npsis_markers = [\"a\", \" \"]\n", "gait_events.\"walk.mot\".psis_markers", "two marker names"),
        ] {
            let e = error(&with(events));
            assert_eq!(e.field, field, "{e}");
            assert!(e.message.contains(words), "'{words}' not in: {e}");
        }
        let e = error(&with("left = [1.0]\n").replace("[gait_events.\"walk.mot\"]", "[gait_events.\"other.mot\"]"));
        assert_eq!((e.field.as_str(), e.message.as_str()), ("gait_events.\"other.mot\"", "not one of participant.gait"));
    }
}
