//! Muscle-geometry surrogates kept on disk, one file per geometry.
//!
//! The polynomial fits of [`fit_model_surrogates`] depend only on the
//! model's geometry (its bodies, joints, coordinates with their ranges,
//! defaults and locks, wrap objects, and each muscle's path and spanned
//! coordinates) and on the fit's options; not on muscle forces, fibre or
//! tendon lengths. So the solves of one model (each stage of a mesh
//! continuation, each guess) and of the variants that share its geometry
//! (a study's W, C and WC share GEN's; G has its own) need to fit them
//! once: the first solve stores them under the geometry's fingerprint, the
//! others read them. The numbers are those of the fit to the bit (JSON
//! with round-trip floats), so a solve takes the same path either way.

use predgait_model::muscle_surrogate::{fit_model_surrogates, surrogate_inputs, MuscleSurrogate, SurrogateOptions, SurrogateSet};
use predgait_model::surrogate::{FitQuality, PolySurrogate};
use predgait_model::Model;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The cache file's layout version; a file of another is fitted again. (A
/// change to the fit's code changes the fingerprint:
/// [`predgait_model::SOURCE_DIGEST`] is part of it.)
pub const FORMAT: u32 = 1;

/// One cache file: `<fingerprint>.json`.
#[derive(Debug, Serialize, Deserialize)]
struct CacheFile {
    format: u32,
    /// The predgait version that fitted it (a file of another version is
    /// fitted again: the fit itself may have changed).
    predgait: String,
    fingerprint: String,
    tolerance: f64,
    sampling_description: String,
    muscles: Vec<CachedMuscle>,
}

/// One muscle's surrogate: [`MuscleSurrogate`] with its polynomial as the
/// parts [`PolySurrogate::from_parts`] rebuilds it from.
#[derive(Debug, Serialize, Deserialize)]
struct CachedMuscle {
    muscle: String,
    coordinates: Vec<String>,
    coordinate_indices: Vec<usize>,
    order: usize,
    box_lo: Vec<f64>,
    box_hi: Vec<f64>,
    coefficients: Vec<f64>,
    quality: FitQuality,
    tolerance_reached: bool,
    discontinuities: Vec<String>,
}

/// Where a solve's surrogates came from.
#[derive(Debug, Clone, PartialEq)]
pub enum SurrogateOrigin {
    /// Fitted, no cache.
    Fitted,
    /// Read from the cache file.
    Read(PathBuf),
    /// Fitted and stored in the cache file (none was there).
    Stored(PathBuf),
    /// The cache file could not be used (why); fitted and stored again.
    Replaced(PathBuf, String),
    /// Fitted, but the file could not be written (why): the solve goes on,
    /// the next one fits again.
    NotStored(PathBuf, String),
}

impl SurrogateOrigin {
    /// A line for the solve's progress output, or None when there was no cache.
    pub fn note(&self) -> Option<String> {
        match self {
            SurrogateOrigin::Fitted => None,
            SurrogateOrigin::Read(f) => Some(format!("muscle-geometry surrogates read from {}", f.display())),
            SurrogateOrigin::Stored(f) => Some(format!("muscle-geometry surrogates fitted and stored in {}", f.display())),
            SurrogateOrigin::Replaced(f, why) => {
                Some(format!("muscle-geometry surrogates fitted again and stored in {} ({why})", f.display()))
            }
            SurrogateOrigin::NotStored(f, why) => {
                Some(format!("warning: muscle-geometry surrogates fitted but not stored in {}: {why}", f.display()))
            }
        }
    }
}

/// A folder of cached surrogates.
#[derive(Debug, Clone, PartialEq)]
pub struct SurrogateCache {
    pub dir: PathBuf,
}

impl SurrogateCache {
    pub fn new(dir: impl Into<PathBuf>) -> SurrogateCache {
        SurrogateCache { dir: dir.into() }
    }

    /// The file of the geometry with this fingerprint.
    pub fn file(&self, fingerprint: &str) -> PathBuf {
        self.dir.join(format!("{fingerprint}.json"))
    }

    /// The surrogates of `model` fitted with `opts`: read from the cache
    /// when it holds them, else fitted and stored (written to a temporary
    /// file and renamed, so that a solve running beside this one reads a
    /// whole file or none; two solves that start together may both fit).
    /// A cache that cannot be written is no error: the surrogates are used
    /// as fitted ([`SurrogateOrigin::NotStored`]).
    pub fn surrogates(&self, model: &Model, opts: &SurrogateOptions) -> Result<(SurrogateSet, SurrogateOrigin), String> {
        let fingerprint = geometry_fingerprint(model, opts);
        let file = self.file(&fingerprint);
        let why = match std::fs::read_to_string(&file) {
            Ok(text) => match read(&text, model, &fingerprint) {
                Ok(set) => return Ok((set, SurrogateOrigin::Read(file))),
                Err(why) => Some(why),
            },
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
            Err(e) => Some(format!("unreadable: {e}")),
        };
        let set = fit_model_surrogates(model, opts).map_err(|e| e.to_string())?;
        let origin = match (self.store(&file, &fingerprint, &set), why) {
            (Err(e), _) => SurrogateOrigin::NotStored(file, e),
            (Ok(()), None) => SurrogateOrigin::Stored(file),
            (Ok(()), Some(why)) => SurrogateOrigin::Replaced(file, why),
        };
        Ok((set, origin))
    }

    fn store(&self, file: &Path, fingerprint: &str, set: &SurrogateSet) -> Result<(), String> {
        let io = |p: &Path, e: std::io::Error| format!("{}: {e}", p.display());
        // JSON has no NaN or infinity: such a file would never read back.
        if let Some(m) = set.muscles.iter().find(|m| {
            let q = &m.quality;
            ![q.length_rms, q.length_max, q.moment_arm_rms, q.moment_arm_max].iter().chain(m.poly.coefficients()).all(|v| v.is_finite())
        }) {
            return Err(format!("muscle {}: a fit or its quality is not finite", m.muscle));
        }
        std::fs::create_dir_all(&self.dir).map_err(|e| io(&self.dir, e))?;
        let contents = CacheFile {
            format: FORMAT,
            predgait: env!("CARGO_PKG_VERSION").into(),
            fingerprint: fingerprint.into(),
            tolerance: set.tolerance,
            sampling_description: set.sampling_description.clone(),
            muscles: set.muscles.iter().map(cached).collect(),
        };
        let text = serde_json::to_string(&contents).map_err(|e| format!("{}: {e}", file.display()))?;
        // Unique to this writer, also among hosts sharing the folder (a cluster's).
        let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
        let tmp = self.dir.join(format!(".{fingerprint}.{}.{nanos}.tmp", std::process::id()));
        std::fs::write(&tmp, text).map_err(|e| io(&tmp, e))?;
        std::fs::rename(&tmp, file).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            io(file, e)
        })
    }
}

fn cached(m: &MuscleSurrogate) -> CachedMuscle {
    CachedMuscle {
        muscle: m.muscle.clone(),
        coordinates: m.coordinates.clone(),
        coordinate_indices: m.coordinate_indices.clone(),
        order: m.poly.order(),
        box_lo: m.poly.box_lo().to_vec(),
        box_hi: m.poly.box_hi().to_vec(),
        coefficients: m.poly.coefficients().to_vec(),
        quality: m.quality,
        tolerance_reached: m.tolerance_reached,
        discontinuities: m.discontinuities.clone(),
    }
}

/// The cache file's surrogates, checked against the model they are for.
fn read(text: &str, model: &Model, fingerprint: &str) -> Result<SurrogateSet, String> {
    let f: CacheFile = serde_json::from_str(text).map_err(|e| format!("not a surrogate cache file: {e}"))?;
    if f.format != FORMAT || f.predgait != env!("CARGO_PKG_VERSION") {
        return Err(format!("written by predgait {} in format {}", f.predgait, f.format));
    }
    if f.fingerprint != fingerprint {
        return Err(format!("holds the geometry {}", f.fingerprint));
    }
    if f.muscles.len() != model.muscles.len() {
        return Err(format!("{} muscles, the model has {}", f.muscles.len(), model.muscles.len()));
    }
    let mut muscles = Vec::with_capacity(f.muscles.len());
    for (k, (c, m)) in f.muscles.into_iter().zip(&model.muscles).enumerate() {
        let inputs = surrogate_inputs(model, k);
        let names: Vec<&str> = inputs.iter().map(|&i| model.coordinates[i].name.as_str()).collect();
        if c.muscle != m.name || c.coordinate_indices != inputs || c.coordinates != names {
            return Err(format!("muscle {} does not match the model's {}", c.muscle, m.name));
        }
        if c.box_lo.len() != inputs.len() {
            return Err(format!("muscle {}: a box of {} coordinates for {} inputs", c.muscle, c.box_lo.len(), inputs.len()));
        }
        let poly =
            PolySurrogate::from_parts(c.box_lo, c.box_hi, c.order, c.coefficients).map_err(|e| format!("muscle {}: {e}", c.muscle))?;
        muscles.push(MuscleSurrogate {
            muscle: c.muscle,
            coordinates: c.coordinates,
            coordinate_indices: c.coordinate_indices,
            n_terms: poly.n_terms(),
            poly,
            quality: c.quality,
            tolerance_reached: c.tolerance_reached,
            discontinuities: c.discontinuities,
        });
    }
    Ok(SurrogateSet { muscles, sampling_description: f.sampling_description, tolerance: f.tolerance })
}

/// SHA-256 (hex) of what the fit depends on: the code that fits (the model
/// crate's source digest), the fit's options and the model's geometry, each
/// written out in full (Rust's `Debug` form, whose floats round-trip).
/// Muscle parameters are left out, so models that differ only in them share
/// the fingerprint.
pub fn geometry_fingerprint(model: &Model, opts: &SurrogateOptions) -> String {
    let mut d = String::new();
    let _ = writeln!(d, "predgait muscle-geometry surrogates, format {FORMAT}, code {}", predgait_model::SOURCE_DIGEST);
    let _ = writeln!(d, "{opts:?}");
    for b in &model.bodies {
        let _ = writeln!(d, "body {:?}", b.name);
    }
    let _ = writeln!(d, "{:?}", model.joints);
    let _ = writeln!(d, "{:?}", model.coordinates);
    let _ = writeln!(d, "{:?}", model.wrap_objects);
    for m in &model.muscles {
        let _ = writeln!(d, "muscle {:?} {:?} {:?}", m.name, m.spanned_coordinates, m.path);
    }
    let digest = Sha256::digest(d.as_bytes());
    digest.iter().fold(String::with_capacity(64), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}
