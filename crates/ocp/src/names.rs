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
