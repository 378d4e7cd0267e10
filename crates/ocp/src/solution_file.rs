//! A solve's complete primal–dual point in a file (`solution.bin`), to start
//! another solve of the same transcription from it (IPOPT's warm start).
//!
//! Layout: one line of JSON (the header: format, dimensions, the names of
//! the coordinates and muscles, mesh, cycle and the objective scaling), then
//! little-endian f64 arrays: the variables x (unscaled, `n_variables`), the
//! constraint multipliers λ (one per transcription row, for the unscaled
//! rows), and the bound multipliers z_L, z_U (for the unscaled variables).
//! Unscaled values stay meaningful when the variable and row scales change,
//! e.g. for an impairment variant with other bounds.

use crate::transcription::GaitNlp;
use std::path::Path;

const FORMAT: &str = "predgait-solution-1";

/// Multipliers of the unscaled transcription (λ per row, z per variable).
#[derive(Debug, Clone, PartialEq)]
pub struct Multipliers {
    pub lambda: Vec<f64>,
    pub z_lower: Vec<f64>,
    pub z_upper: Vec<f64>,
}

/// A primal–dual point of one transcription.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    pub x: Vec<f64>,
    pub multipliers: Multipliers,
    /// The objective factor the solve handed IPOPT (1: none).
    pub objective_scaling: f64,
}

/// What must agree between the problem that wrote a solution and the one
/// that reads it.
fn header(nlp: &GaitNlp, objective_scaling: f64) -> serde_json::Value {
    let model = &nlp.dynamics.model;
    serde_json::json!({
        "format": FORMAT,
        "n_variables": nlp.n_variables(),
        "n_constraints": nlp.n_constraints(),
        "mesh_intervals": nlp.settings.mesh_intervals,
        "half_cycle": nlp.settings.periodicity.half_cycle,
        "coordinates": model.coordinates.iter().map(|c| c.name.clone()).collect::<Vec<_>>(),
        "muscles": model.muscles.iter().map(|m| m.name.clone()).collect::<Vec<_>>(),
        "objective_scaling": objective_scaling,
    })
}

/// Write `solution` of `nlp` to `path`.
pub fn write(path: &Path, nlp: &GaitNlp, solution: &Solution) -> Result<(), String> {
    let mut bytes = serde_json::to_string(&header(nlp, solution.objective_scaling)).map_err(|e| e.to_string())?.into_bytes();
    bytes.push(b'\n');
    let m = &solution.multipliers;
    for v in [&solution.x, &m.lambda, &m.z_lower, &m.z_upper] {
        for x in v.iter() {
            bytes.extend_from_slice(&x.to_le_bytes());
        }
    }
    std::fs::write(path, bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// Read a solution written for a problem like `nlp`; an error names the file
/// and what differs (dimensions, mesh, cycle, a coordinate or muscle).
pub fn read(path: &Path, nlp: &GaitNlp) -> Result<Solution, String> {
    let file = path.display();
    let bytes = std::fs::read(path).map_err(|e| format!("{file}: {e}"))?;
    let nl = bytes.iter().position(|&b| b == b'\n').ok_or_else(|| format!("{file}: not a predgait solution file (no header line)"))?;
    let head: serde_json::Value =
        serde_json::from_slice(&bytes[..nl]).map_err(|e| format!("{file}: not a predgait solution file (header: {e})"))?;
    if head["format"] != FORMAT {
        return Err(format!("{file}: not a predgait solution file (format {}, expected {FORMAT})", head["format"]));
    }
    let want = header(nlp, 0.0);
    for key in ["mesh_intervals", "half_cycle", "coordinates", "muscles", "n_variables", "n_constraints"] {
        if head[key] != want[key] {
            let what = match key {
                "coordinates" | "muscles" => {
                    let (a, b) = (head[key].as_array().cloned().unwrap_or_default(), want[key].as_array().cloned().unwrap_or_default());
                    match a.iter().zip(&b).position(|(x, y)| x != y) {
                        Some(i) => format!("{key}[{i}] is {} in the file, {} in the problem", a[i], b[i]),
                        None => format!("{} {key} in the file, {} in the problem", a.len(), b.len()),
                    }
                }
                _ => format!("{key} is {} in the file, {} in the problem", head[key], want[key]),
            };
            return Err(format!("{file}: solution of another problem: {what}"));
        }
    }
    let (n, m) = (nlp.n_variables(), nlp.n_constraints());
    let data = &bytes[nl + 1..];
    let expected = 8 * (3 * n + m);
    if data.len() != expected {
        return Err(format!("{file}: truncated or padded: {} bytes of values, expected {expected}", data.len()));
    }
    let mut values = data.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")));
    let mut take = |k: usize, what: &str| -> Result<Vec<f64>, String> {
        let v: Vec<f64> = values.by_ref().take(k).collect();
        match v.iter().position(|x| !x.is_finite()) {
            Some(i) => Err(format!("{file}: {what}[{i}] is not finite")),
            None => Ok(v),
        }
    };
    let x = take(n, "x")?;
    let lambda = take(m, "lambda")?;
    let z_lower = take(n, "z_lower")?;
    let z_upper = take(n, "z_upper")?;
    let objective_scaling = head["objective_scaling"]
        .as_f64()
        .filter(|s| s.is_finite() && *s > 0.0)
        .ok_or_else(|| format!("{file}: header: objective_scaling must be a positive number"))?;
    Ok(Solution { x, multipliers: Multipliers { lambda, z_lower, z_upper }, objective_scaling })
}
