//! Side-suffix conventions of OpenSim names (`_r`, `_l`): settings and
//! bound tables name a coordinate or muscle with or without its side, and
//! the half-cycle symmetry maps each sided name to its counterpart.

/// True when `name` is `key` or `key` with a side suffix (`_r`, `_l`).
pub fn matches_unsided(name: &str, key: &str) -> bool {
    name == key || name.strip_suffix("_r").or_else(|| name.strip_suffix("_l")) == Some(key)
}

/// The other side's name of a sided OpenSim name (`_r` and `_l` suffixes).
pub fn mirror_name(name: &str) -> Option<String> {
    if let Some(base) = name.strip_suffix("_r") {
        Some(format!("{base}_l"))
    } else {
        name.strip_suffix("_l").map(|base| format!("{base}_r"))
    }
}

/// Unsided coordinates that change sign in the mirror image: out-of-plane
/// pelvis and trunk rotations and the lateral translation (pelvis_list,
/// pelvis_rotation, pelvis_tz, lumbar_bending, lumbar_rotation).
pub(crate) fn flips_sign_in_mirror(name: &str) -> bool {
    ["list", "rotation", "bending"].iter().any(|k| name.contains(k)) || name.ends_with("_tz")
}

/// Levenshtein edit distance (insertions, deletions, substitutions).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let next = (row[j + 1] + 1).min(row[j] + 1).min(diag + usize::from(ca != cb));
            diag = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

/// Up to `n` of `candidates` closest to `key` (edit distance to the name or
/// to its unsided form, ties in the candidates' order), for "did you mean"
/// hints; a candidate that contains `key` or is contained in it counts as
/// close. Candidates further than a third of the key's length (at least 2
/// edits) are left out.
pub fn close_names<'a>(key: &str, candidates: impl IntoIterator<Item = &'a str>, n: usize) -> Vec<&'a str> {
    let max = (key.chars().count() / 3).max(2);
    let mut scored: Vec<(usize, &str)> = Vec::new();
    for c in candidates {
        if scored.iter().any(|(_, s)| *s == c) {
            continue;
        }
        let unsided = c.strip_suffix("_r").or_else(|| c.strip_suffix("_l")).unwrap_or(c);
        let mut d = edit_distance(key, c).min(edit_distance(key, unsided));
        if !key.is_empty() && (c.contains(key) || key.contains(unsided)) {
            d = d.min(1);
        }
        if d <= max {
            scored.push((d, c));
        }
    }
    scored.sort_by_key(|&(d, _)| d);
    scored.into_iter().take(n).map(|(_, c)| c).collect()
}

/// The error of a setting naming something the model lacks: the setting,
/// the unknown name, what was looked for, and a few close names (or a few of
/// the model's names when none is close).
pub fn unknown_name(setting: &str, what: &str, key: &str, looked_for: &str, names: &[&str]) -> String {
    let close = close_names(key, names.iter().copied(), 3);
    let hint = if close.is_empty() {
        let some: Vec<&str> = names.iter().copied().take(5).collect();
        let more = if names.len() > some.len() { ", …" } else { "" };
        format!("the model's {what}s: {}{more}", some.join(", "))
    } else {
        format!("close names: {}", close.join(", "))
    };
    format!("{setting}: the model has no {what} '{key}' ({looked_for}); {hint}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_names_rank_by_edit_distance() {
        let coords = ["hip_flexion_r", "hip_flexion_l", "knee_angle_r", "knee_angle_l", "ankle_angle_r"];
        assert_eq!(close_names("knee_angel", coords, 3), vec!["knee_angle_r", "knee_angle_l"]);
        assert_eq!(close_names("hip_flex", coords, 3), vec!["hip_flexion_r", "hip_flexion_l"]);
        assert!(close_names("elbow", coords, 3).is_empty());
        let e = unknown_name("coordinate_stiffness", "coordinate", "elbow", "nor 'elbow_r'/'elbow_l'", &coords);
        assert!(
            e.contains("coordinate_stiffness") && e.contains("'elbow'") && e.contains("hip_flexion_r, hip_flexion_l, knee_angle_r"),
            "{e}"
        );
    }
}
