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
    /// A half-cycle solution mirrored into this full cycle
    /// ([`mirror_to_full_cycle`]): `objective_scaling` is the half cycle's.
    pub mirrored: bool,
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
    // A half-cycle solution starts a full-cycle problem mirrored ([`mirror_to_full_cycle`]).
    let mirrored = head["half_cycle"] == true && want["half_cycle"] == false;
    for key in ["half_cycle", "coordinates", "muscles", "n_variables", "n_constraints"] {
        if key == "half_cycle" && mirrored {
            continue;
        }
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
    let sol =
        Solution { x, multipliers: Multipliers { lambda, z_lower, z_upper }, objective_scaling, interpolated_from: None, mirrored: false };
    let (sol, mesh) = if mirrored { (mirror_to_full_cycle(&sol, mesh, nlp)?, 2 * mesh) } else { (sol, mesh) };
    Ok(if mesh == nlp.settings.mesh_intervals { sol } else { interpolate(&sol, mesh, nlp) })
}

/// A half-cycle solution on `n_half` intervals as a full cycle of the same
/// model on 2·`n_half` intervals, for the full-cycle problem `nlp`: the first
/// half as solved, the second its mirror image (left and right swapped,
/// out-of-plane coordinates negated: the half-cycle problem's own
/// periodicity map, [`crate::setup::half_cycle_periodicity`]) shifted by the
/// half cycle's duration and distance; the duration doubles.
///
/// Multipliers: the full cycle's objective (per distance) weighs each point
/// half as much as the half cycle's, so the multipliers of the point rows and
/// of the variable bounds are the mirrored ones halved; those of the
/// periodicity and speed rows, whose form differs between the two problems,
/// start at 0. The result counts as interpolated (a warm start from a nearby
/// point, not the problem's own solution).
pub fn mirror_to_full_cycle(sol: &Solution, n_half: usize, nlp: &GaitNlp) -> Result<Solution, String> {
    let l = nlp.layout;
    let map = crate::setup::half_cycle_periodicity(&nlp.dynamics)?.map;
    let (ns, nu, nc) = (l.n_states(), l.n_controls(), l.n_constraints());
    // Per control: its mirror image's component and sign, from those of the
    // state of its kind (q̈ ↔ q, ȧ ↔ a, dF̃ᵀ/dt ↔ F̃ᵀ, actuator excitation ↔
    // its activation), given as the kinds' first indices.
    let kinds = [(l.qdd(0), l.q(0)), (l.da(0), l.a(0)), (l.dft(0), l.ft(0)), (l.ea(0), l.aa(0))];
    let control_map: Vec<(usize, f64)> = (ns..ns + nu)
        .map(|u| {
            let (control0, state0) = kinds[kinds.iter().rposition(|&(c0, _)| u >= c0).expect("u ≥ q̈'s first index")];
            let (src, sign) = map[state0 + (u - control0)];
            (control0 + (src - state0) - ns, sign)
        })
        .collect();
    // Per point row: the dynamics residuals follow their coordinates, the
    // muscle rows their muscles, the defects their states; distance
    // constraints keep their place.
    let row_map: Vec<(usize, f64)> = (0..nc + ns)
        .map(|r| {
            if r < l.out_hill(0) {
                let (src, sign) = map[l.q(r)];
                (l.out_dyn(src - l.q(0)), sign)
            } else if r < l.out_dist(0) {
                let k = (r - l.out_hill(0)) % l.nm;
                let first = r - k;
                (first + map[l.a(k)].0 - l.a(0), 1.0)
            } else if r < nc {
                (r, 1.0)
            } else {
                let (src, sign) = map[r - nc];
                (nc + src, sign)
            }
        })
        .collect();
    let (points_half, colloc_half) = (3 * n_half + 1, 3 * n_half);
    let fx = l.q(nlp.settings.forward_coordinate);
    // Variable indices: state i at point p, control i at collocation point c
    // (on a mesh with `points` state points).
    let state = |p: usize, i: usize| p * ns + i;
    let control = |points: usize, c: usize, i: usize| points * ns + c * nu + i;
    let n_full = 2 * n_half;
    let n = (3 * n_full + 1) * ns + 3 * n_full * nu + 1;
    let half_distance = sol.x[state(points_half - 1, fx)] - sol.x[state(0, fx)];
    let (mut x, mut zl, mut zu) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let old = &sol.multipliers;
    // New variable `v` is old variable `from` times `sign`, plus `shift`; a
    // negated variable's lower and upper bound multipliers swap.
    let mut copy = |v: usize, from: usize, sign: f64, shift: f64| {
        x[v] = sign * sol.x[from] + shift;
        let (lo, hi) = if sign < 0.0 { (old.z_upper[from], old.z_lower[from]) } else { (old.z_lower[from], old.z_upper[from]) };
        (zl[v], zu[v]) = (0.5 * lo, 0.5 * hi);
    };
    for p in 0..=2 * colloc_half {
        for i in 0..ns {
            if p < points_half {
                copy(state(p, i), state(p, i), 1.0, 0.0);
            } else {
                let (src, sign) = map[i];
                copy(state(p, i), state(p - colloc_half, src), sign, if i == fx { half_distance } else { 0.0 });
            }
        }
    }
    for c in 0..2 * colloc_half {
        for i in 0..nu {
            let v = control(3 * n_full + 1, c, i);
            if c < colloc_half {
                copy(v, control(points_half, c, i), 1.0, 0.0);
            } else {
                let (src, sign) = control_map[i];
                copy(v, control(points_half, c - colloc_half, src), sign, 0.0);
            }
        }
    }
    let (tf_old, tf) = (sol.x.len() - 1, n - 1);
    (x[tf], zl[tf], zu[tf]) = (2.0 * sol.x[tf_old], 0.5 * old.z_lower[tf_old], 0.5 * old.z_upper[tf_old]);
    let per = nc + ns;
    let mut lambda = vec![0.0; 3 * n_full * per + ns];
    for c in 0..2 * colloc_half {
        for r in 0..per {
            let (from, sign) = if c < colloc_half { (c * per + r, 1.0) } else { ((c - colloc_half) * per + row_map[r].0, row_map[r].1) };
            lambda[c * per + r] = 0.5 * sign * old.lambda[from];
        }
    }
    Ok(Solution {
        x,
        multipliers: Multipliers { lambda, z_lower: zl, z_upper: zu },
        objective_scaling: sol.objective_scaling,
        interpolated_from: Some(n_half),
        mirrored: true,
    })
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
        mirrored: sol.mirrored,
    }
}
