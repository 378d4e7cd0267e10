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
    /// The mesh the file holds when it differs from the problem's: the
    /// solution was interpolated onto the problem's mesh ([`interpolate`]).
    pub interpolated_from: Option<usize>,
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
/// and what differs (dimensions, cycle, a coordinate or muscle). A solution
/// of the same problem on another mesh is interpolated onto `nlp`'s.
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
    let mesh = head["mesh_intervals"]
        .as_u64()
        .filter(|&m| m > 0)
        .ok_or_else(|| format!("{file}: header: mesh_intervals must be a positive integer"))? as usize;
    // Dimensions of the problem on the file's mesh.
    let (ns, nu, nc) = (nlp.layout.n_states(), nlp.layout.n_controls(), nlp.layout.n_constraints());
    let (n, m) = ((3 * mesh + 1) * ns + 3 * mesh * nu + 1, 3 * mesh * (nc + ns) + ns);
    let same = serde_json::json!({"n_variables": n, "n_constraints": m});
    for key in ["half_cycle", "coordinates", "muscles", "n_variables", "n_constraints"] {
        let expected = if key.starts_with("n_") { &same[key] } else { &want[key] };
        if &head[key] != expected {
            let what = match key {
                "coordinates" | "muscles" => {
                    let (a, b) = (head[key].as_array().cloned().unwrap_or_default(), want[key].as_array().cloned().unwrap_or_default());
                    match a.iter().zip(&b).position(|(x, y)| x != y) {
                        Some(i) => format!("{key}[{i}] is {} in the file, {} in the problem", a[i], b[i]),
                        None => format!("{} {key} in the file, {} in the problem", a.len(), b.len()),
                    }
                }
                _ => format!("{key} is {} in the file, {expected} in the problem on the file's {mesh} intervals", head[key]),
            };
            return Err(format!("{file}: solution of another problem: {what}"));
        }
    }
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
    let sol = Solution { x, multipliers: Multipliers { lambda, z_lower, z_upper }, objective_scaling, interpolated_from: None };
    Ok(if mesh == nlp.settings.mesh_intervals { sol } else { interpolate(&sol, mesh, nlp) })
}

/// Value at `s` of the polynomial through (`nodes[i]`, `values[i]`).
fn lagrange(nodes: &[f64], values: &[f64], s: f64) -> f64 {
    let mut sum = 0.0;
    for (i, (&ti, &vi)) in nodes.iter().zip(values).enumerate() {
        let mut w = 1.0;
        for (j, &tj) in nodes.iter().enumerate() {
            if j != i {
                w *= (s - tj) / (ti - tj);
            }
        }
        sum += w * vi;
    }
    sum
}

/// A solution of the same problem on `n_old` mesh intervals, on `nlp`'s
/// mesh (mesh refinement or coarsening).
///
/// In normalized time, the states follow each old interval's collocation
/// polynomial (through its mesh point and its three Radau points), the
/// controls and the multipliers of each collocation point's rows the
/// polynomial through the interval's three Radau points; controls constant
/// over an interval (ȧ, actuator excitations) take the old interval's value
/// at the new interval's midpoint. Multipliers of collocation-point rows
/// and bound multipliers of point variables scale with the interval length
/// (the Lagrangian weighs each point by h), so they are multiplied by
/// n_old / n_new; those of the periodicity and speed rows and of the
/// duration are kept. Bound multipliers stay ≥ 0.
pub fn interpolate(sol: &Solution, n_old: usize, nlp: &GaitNlp) -> Solution {
    let l = nlp.layout;
    let (ns, nu, nc) = (l.n_states(), l.n_controls(), l.n_constraints());
    let n_new = nlp.settings.mesh_intervals;
    let tau = nlp.radau.tau;
    let ratio = n_old as f64 / n_new as f64;
    // Old interval and local coordinate of normalized time t.
    let locate = |t: f64| {
        let k = ((t * n_old as f64).floor() as usize).min(n_old - 1);
        (k, t * n_old as f64 - k as f64)
    };
    // Normalized time of state point p (collocation point p − 1) on n intervals.
    let point_time = |p: usize, n: usize| if p == 0 { 0.0 } else { (((p - 1) / 3) as f64 + tau[(p - 1) % 3 + 1]) / n as f64 };
    let old_control = |c: usize, i: usize| (3 * n_old + 1) * ns + c * nu + i;
    let (n, m) = (nlp.n_variables(), nlp.n_constraints());
    let mut x = vec![0.0; n];
    let mut zl = vec![0.0; n];
    let mut zu = vec![0.0; n];
    let old = &sol.multipliers;
    for p in 0..nlp.n_state_points() {
        let (k, s) = locate(point_time(p, n_new));
        for i in 0..ns {
            let at = |v: &[f64]| lagrange(&tau, &[0, 1, 2, 3].map(|j| v[(3 * k + j) * ns + i]), s);
            let var = nlp.state(p, i);
            x[var] = at(&sol.x);
            zl[var] = (at(&old.z_lower) * ratio).max(0.0);
            zu[var] = (at(&old.z_upper) * ratio).max(0.0);
        }
    }
    for c in 0..nlp.n_collocation() {
        let (k, s) = locate(point_time(c + 1, n_new));
        for i in 0..nu {
            let var = nlp.control(c, i);
            if nlp.per_interval_control(i) {
                if c % 3 == 0 {
                    let (km, _) = locate(((c / 3) as f64 + 0.5) / n_new as f64);
                    let o = old_control(3 * km, i);
                    (x[var], zl[var], zu[var]) = (sol.x[o], old.z_lower[o] * ratio, old.z_upper[o] * ratio);
                }
                continue;
            }
            let at = |v: &[f64]| lagrange(&tau[1..], &[0, 1, 2].map(|j| v[old_control(3 * k + j, i)]), s);
            x[var] = at(&sol.x);
            zl[var] = (at(&old.z_lower) * ratio).max(0.0);
            zu[var] = (at(&old.z_upper) * ratio).max(0.0);
        }
    }
    let tf = nlp.final_time();
    let tf_old = sol.x.len() - 1;
    (x[tf], zl[tf], zu[tf]) = (sol.x[tf_old], old.z_lower[tf_old], old.z_upper[tf_old]);
    let per = nc + ns;
    let mut lambda = vec![0.0; m];
    for c in 0..nlp.n_collocation() {
        let (k, s) = locate(point_time(c + 1, n_new));
        for r in 0..per {
            lambda[c * per + r] = lagrange(&tau[1..], &[0, 1, 2].map(|j| old.lambda[(3 * k + j) * per + r]), s) * ratio;
        }
    }
    // Periodicity and average speed.
    let tail = old.lambda.len() - ns;
    lambda[m - ns..].copy_from_slice(&old.lambda[tail..]);
    Solution {
        x,
        multipliers: Multipliers { lambda, z_lower: zl, z_upper: zu },
        objective_scaling: sol.objective_scaling,
        interpolated_from: Some(n_old),
    }
}
