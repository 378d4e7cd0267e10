//! Muscle and coordinate names: side suffixes and name-stem tables.

use predgait_model::Model;

/// (stem, side) of a name with a `_r`/`_l` suffix; side "" when it has none.
pub fn split_side(name: &str) -> (&str, &str) {
    match (name.strip_suffix("_r"), name.strip_suffix("_l")) {
        (Some(s), _) => (s, "r"),
        (_, Some(s)) => (s, "l"),
        _ => (name, ""),
    }
}

/// The other side.
pub fn other_side(side: &str) -> &'static str {
    if side == "r" {
        "l"
    } else {
        "r"
    }
}

/// Indices of the model's muscles of side `side` whose stem is in `stems`.
pub fn muscles_of<S: AsRef<str>>(model: &Model, stems: &[S], side: &str) -> Vec<usize> {
    (0..model.muscles.len())
        .filter(|&m| {
            let (stem, s) = split_side(&model.muscles[m].name);
            s == side && stems.iter().any(|x| x.as_ref() == stem)
        })
        .collect()
}

/// Coordinate `stem_side` if the model has it.
pub fn coordinate_of(model: &Model, stem: &str, side: &str) -> Option<usize> {
    model.coordinate(&format!("{stem}_{side}"))
}
