//! The muscle-geometry surrogate cache: what is read back is what was
//! fitted, to the bit; models that differ only in muscle parameters share a
//! file, a changed geometry does not; a damaged file is fitted again; a
//! folder that cannot be written leaves the fit in use.

use predgait_model::muscle_surrogate::{fit_model_surrogates, SurrogateOptions, SurrogateSet};
use predgait_model::Model;
use predgait_ocp::surrogate_cache::{geometry_fingerprint, SurrogateCache, SurrogateOrigin};
use std::path::PathBuf;

fn model() -> Model {
    predgait_model::load_model(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim")).unwrap()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("predgait-surrogate-cache-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn assert_same(a: &SurrogateSet, b: &SurrogateSet) {
    assert_eq!(a.muscles.len(), b.muscles.len());
    assert_eq!(a.tolerance, b.tolerance);
    assert_eq!(a.sampling_description, b.sampling_description);
    for (x, y) in a.muscles.iter().zip(&b.muscles) {
        assert_eq!(x.muscle, y.muscle);
        assert_eq!(x.coordinates, y.coordinates);
        assert_eq!(x.coordinate_indices, y.coordinate_indices);
        // The polynomial's every field (box, exponents, coefficients), exactly.
        assert_eq!(x.poly, y.poly, "{}", x.muscle);
        assert_eq!(x.quality, y.quality, "{}", x.muscle);
        assert_eq!((x.n_terms, x.tolerance_reached), (y.n_terms, y.tolerance_reached));
        assert_eq!(x.discontinuities, y.discontinuities);
    }
}

#[test]
fn a_stored_fit_is_read_back_to_the_bit() {
    let (m, opts) = (model(), SurrogateOptions::default());
    let cache = SurrogateCache::new(temp_dir("round-trip"));
    let fitted = fit_model_surrogates(&m, &opts).unwrap();
    let (first, origin) = cache.surrogates(&m, &opts).unwrap();
    let file = cache.file(&geometry_fingerprint(&m, &opts));
    assert_eq!(origin, SurrogateOrigin::Stored(file.clone()));
    assert_same(&first, &fitted);
    let (second, origin) = cache.surrogates(&m, &opts).unwrap();
    assert_eq!(origin, SurrogateOrigin::Read(file));
    assert_same(&second, &fitted);
    // Nothing but the one file (no temporary left).
    assert_eq!(std::fs::read_dir(&cache.dir).unwrap().count(), 1);
    std::fs::remove_dir_all(&cache.dir).unwrap();
}

#[test]
fn muscle_parameters_share_a_fingerprint_geometry_and_options_do_not() {
    let (m, opts) = (model(), SurrogateOptions::default());
    let base = geometry_fingerprint(&m, &opts);
    assert_eq!(base.len(), 64);
    assert_eq!(base, geometry_fingerprint(&model(), &opts), "the same model, loaded again");

    // Weakness and contracture variants change forces and lengths, not paths.
    let mut weak = model();
    weak.muscles[0].max_isometric_force *= 0.5;
    weak.muscles[1].optimal_fiber_length *= 0.9;
    weak.muscles[2].tendon_slack_length *= 1.1;
    assert_eq!(geometry_fingerprint(&weak, &opts), base);

    // A coordinate's range is a sampling range; a moved path point is geometry.
    let mut range = model();
    let knee = range.coordinates.iter().position(|c| c.name == "knee_angle_r").unwrap();
    range.coordinates[knee].range[0] -= 0.1;
    assert_ne!(geometry_fingerprint(&range, &opts), base);
    let mut path = model();
    let point = &mut path.muscles[3].path.points[0];
    let before = format!("{point:?}");
    bump_first_number(point);
    assert_ne!(format!("{:?}", path.muscles[3].path.points[0]), before, "the test moved the point");
    assert_ne!(geometry_fingerprint(&path, &opts), base);

    let tighter = SurrogateOptions { tolerance: 1e-4, ..SurrogateOptions::default() };
    assert_ne!(geometry_fingerprint(&m, &tighter), base);
}

/// Move a path point 1 mm along x.
fn bump_first_number(p: &mut predgait_model::geometry_path::PathPoint) {
    use predgait_model::geometry_path::PointKind;
    match &mut p.kind {
        PointKind::Fixed(location) | PointKind::Conditional { location, .. } | PointKind::Moving { location, .. } => location[0] += 1e-3,
    }
}

#[test]
fn a_damaged_or_foreign_file_is_fitted_again() {
    let (m, opts) = (model(), SurrogateOptions::default());
    let cache = SurrogateCache::new(temp_dir("damaged"));
    let fitted = fit_model_surrogates(&m, &opts).unwrap();
    let file = cache.file(&geometry_fingerprint(&m, &opts));
    std::fs::create_dir_all(&cache.dir).unwrap();

    std::fs::write(&file, "{\"format\": 1, \"predg").unwrap();
    let (set, origin) = cache.surrogates(&m, &opts).unwrap();
    assert_same(&set, &fitted);
    match origin {
        SurrogateOrigin::Replaced(f, why) => assert!(f == file && why.contains("not a surrogate cache file"), "{why}"),
        o => panic!("{o:?}"),
    }

    // Another muscle's name in the file (a file copied under the wrong name).
    let text = std::fs::read_to_string(&file).unwrap();
    let first = &m.muscles[0].name;
    std::fs::write(&file, text.replacen(&format!("\"muscle\":\"{first}\""), "\"muscle\":\"not_a_muscle\"", 1)).unwrap();
    let (set, origin) = cache.surrogates(&m, &opts).unwrap();
    assert_same(&set, &fitted);
    match origin {
        SurrogateOrigin::Replaced(_, why) => assert!(why.contains("not_a_muscle"), "{why}"),
        o => panic!("{o:?}"),
    }
    // A box of the wrong size, and another coordinate than the muscle spans (each would
    // fail later, in the solve): fitted again.
    type Tamper = fn(&mut serde_json::Value);
    let tampers: [(Tamper, &str); 2] = [
        (|v| drop(v["muscles"][0]["box_lo"].as_array_mut().unwrap().pop()), "a box of"),
        (|v| v["muscles"][0]["coordinate_indices"][0] = serde_json::json!(0), "does not match"),
    ];
    for (tamper, said) in tampers {
        let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
        tamper(&mut v);
        std::fs::write(&file, v.to_string()).unwrap();
        let (set, origin) = cache.surrogates(&m, &opts).unwrap();
        assert_same(&set, &fitted);
        match origin {
            SurrogateOrigin::Replaced(_, why) => assert!(why.contains(said), "{why}"),
            o => panic!("{o:?}"),
        }
    }
    // Mended: read again.
    assert!(matches!(cache.surrogates(&m, &opts).unwrap().1, SurrogateOrigin::Read(_)));
    std::fs::remove_dir_all(&cache.dir).unwrap();
}

#[test]
fn a_cache_that_cannot_be_written_leaves_the_fit_in_use() {
    let (m, opts) = (model(), SurrogateOptions::default());
    let dir = temp_dir("not-a-folder");
    std::fs::create_dir_all(dir.parent().unwrap()).unwrap();
    // A file where the folder should be.
    std::fs::write(&dir, "not a folder").unwrap();
    let cache = SurrogateCache::new(dir.join("sub"));
    let (set, origin) = cache.surrogates(&m, &opts).unwrap();
    assert_same(&set, &fit_model_surrogates(&m, &opts).unwrap());
    match &origin {
        SurrogateOrigin::NotStored(f, why) => assert!(f.starts_with(&dir) && why.contains("sub"), "{why}"),
        o => panic!("{o:?}"),
    }
    assert!(origin.note().unwrap().starts_with("warning:"));
    std::fs::remove_file(&dir).unwrap();
}
