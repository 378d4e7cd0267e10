//! The transcribed problem handed to IPOPT with variables and constraints
//! scaled to O(1): IPOPT sees y = x / s_x and g / s_g.

use crate::solution_file::Multipliers;
use crate::transcription::GaitNlp;
use predgait_ipopt::{IterationInfo, Nlp, OptionValue, SolveResult, SolverOptions, WarmStart};

/// [`GaitNlp`] as IPOPT's [`Nlp`], scaled.
///
/// Constraints that depend on fixed variables only (equal bounds: a locked
/// coordinate's defects and periodicity) are constant; IPOPT removes fixed
/// variables, so they would be zero rows that make the constraint Jacobian
/// rank-deficient. They are checked once and not handed to IPOPT.
pub struct ScaledNlp<'a> {
    pub nlp: &'a mut GaitNlp,
    sg: Vec<f64>,
    x: Vec<f64>,
    /// Jacobian structure in IPOPT's row numbering.
    structure: Vec<(usize, usize)>,
    /// Index into the GaitNlp's Jacobian values of each `structure` entry.
    entries: Vec<usize>,
    /// GaitNlp row of each IPOPT row.
    rows: Vec<usize>,
    g_full: Vec<f64>,
    vals_full: Vec<f64>,
    /// Exact-Hessian structure when the GaitNlp has it enabled.
    hess_structure: Option<Vec<(usize, usize)>>,
    lambda_full: Vec<f64>,
    /// Initial guess (unscaled).
    pub start: Vec<f64>,
}

impl<'a> ScaledNlp<'a> {
    pub fn new(nlp: &'a mut GaitNlp, start: Vec<f64>) -> Self {
        let sg = nlp.constraint_scales();
        let full = nlp.jacobian_structure();
        let (n, m) = (nlp.n_variables(), nlp.n_constraints());
        let (lo, hi) = nlp.variable_bounds();
        // A row is constant if its derivatives with respect to every free
        // variable vanish at two points: the start and a perturbed start
        // (free variables moved by ~1e-3 of their scale). Structure alone is
        // not enough: a locked coordinate's defects enter the duration times
        // its (fixed, zero) speed.
        let mut free_row = vec![false; m];
        let mut vals = vec![0.0; full.len()];
        for trial in 0..2 {
            let x: Vec<f64> = (0..n)
                .map(|i| {
                    let bump = if trial == 0 { 0.0 } else { 1e-3 * nlp.scale[i] * (((i * 7919) % 13) as f64 / 6.0 - 1.0) };
                    (start[i] + bump).clamp(lo[i], hi[i])
                })
                .collect();
            nlp.jacobian_values(&x, &mut vals);
            for (k, &(r, c)) in full.iter().enumerate() {
                if lo[c] < hi[c] && vals[k] != 0.0 {
                    free_row[r] = true;
                }
            }
        }
        let rows: Vec<usize> = (0..m).filter(|&r| free_row[r]).collect();
        let mut ipopt_row = vec![usize::MAX; m];
        for (k, &r) in rows.iter().enumerate() {
            ipopt_row[r] = k;
        }
        let entries: Vec<usize> = (0..full.len()).filter(|&k| free_row[full[k].0]).collect();
        let structure = entries.iter().map(|&k| (ipopt_row[full[k].0], full[k].1)).collect();
        let vals_full = vec![0.0; full.len()];
        let hess_structure = nlp.hessian_structure();
        ScaledNlp {
            nlp,
            sg,
            x: vec![0.0; n],
            structure,
            entries,
            rows,
            g_full: vec![0.0; m],
            vals_full,
            hess_structure,
            lambda_full: vec![0.0; m],
            start,
        }
    }

    /// GaitNlp rows left out as constant (see [`ScaledNlp`]).
    pub fn constant_rows(&self) -> Vec<usize> {
        let mut kept = vec![false; self.nlp.n_constraints()];
        for &r in &self.rows {
            kept[r] = true;
        }
        (0..kept.len()).filter(|&r| !kept[r]).collect()
    }

    /// Constraint rows that depend on fixed variables only and whose constant
    /// value lies outside their bounds, at the fixed values (unscaled), as
    /// (row description, value): such a problem is infeasible as posed.
    pub fn violated_constant_rows(&mut self) -> Vec<(String, f64)> {
        let (lo, hi) = self.nlp.variable_bounds();
        let x: Vec<f64> = self.start.iter().enumerate().map(|(i, v)| v.clamp(lo[i], hi[i])).collect();
        let mut g = vec![0.0; self.nlp.n_constraints()];
        self.nlp.constraints(&x, &mut g);
        let (glo, ghi) = self.nlp.constraint_bounds();
        let mut kept = vec![false; g.len()];
        for &r in &self.rows {
            kept[r] = true;
        }
        (0..g.len())
            .filter(|&r| {
                let holds = glo[r] - 1e-9 * self.sg[r] <= g[r] && g[r] <= ghi[r] + 1e-9 * self.sg[r];
                !kept[r] && !holds
            })
            .map(|r| (self.nlp.describe_row(r), g[r]))
            .collect()
    }

    fn unscale(&mut self, y: &[f64]) {
        for (i, v) in y.iter().enumerate() {
            self.x[i] = v * self.nlp.scale[i];
        }
    }

    /// Unscaled variables of a scaled IPOPT vector.
    pub fn to_unscaled(&self, y: &[f64]) -> Vec<f64> {
        y.iter().zip(&self.nlp.scale).map(|(v, s)| v * s).collect()
    }
}

impl Nlp for ScaledNlp<'_> {
    fn n(&self) -> usize {
        self.nlp.n_variables()
    }
    fn m(&self) -> usize {
        self.rows.len()
    }
    fn bounds(&self, x_lo: &mut [f64], x_hi: &mut [f64], g_lo: &mut [f64], g_hi: &mut [f64]) {
        let (lo, hi) = self.nlp.variable_bounds();
        for i in 0..lo.len() {
            x_lo[i] = lo[i] / self.nlp.scale[i];
            x_hi[i] = hi[i] / self.nlp.scale[i];
        }
        let (glo, ghi) = self.nlp.constraint_bounds();
        for (k, &r) in self.rows.iter().enumerate() {
            g_lo[k] = glo[r] / self.sg[r];
            g_hi[k] = ghi[r] / self.sg[r];
        }
    }
    fn initial_point(&self, y: &mut [f64]) {
        let (lo, hi) = self.nlp.variable_bounds();
        for i in 0..y.len() {
            y[i] = self.start[i].clamp(lo[i], hi[i]) / self.nlp.scale[i];
        }
    }
    fn objective(&mut self, y: &[f64]) -> Option<f64> {
        self.unscale(y);
        let x = std::mem::take(&mut self.x);
        let f = self.nlp.objective(&x);
        self.x = x;
        f.is_finite().then_some(f)
    }
    fn gradient(&mut self, y: &[f64], grad: &mut [f64]) -> bool {
        self.unscale(y);
        let x = std::mem::take(&mut self.x);
        self.nlp.gradient(&x, grad);
        self.x = x;
        for (g, s) in grad.iter_mut().zip(&self.nlp.scale) {
            *g *= s;
        }
        grad.iter().all(|v| v.is_finite())
    }
    fn constraints(&mut self, y: &[f64], g: &mut [f64]) -> bool {
        self.unscale(y);
        let x = std::mem::take(&mut self.x);
        self.nlp.constraints(&x, &mut self.g_full);
        self.x = x;
        for (v, &r) in g.iter_mut().zip(&self.rows) {
            *v = self.g_full[r] / self.sg[r];
        }
        g.iter().all(|v| v.is_finite())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.structure.clone()
    }
    fn jacobian_values(&mut self, y: &[f64], vals: &mut [f64]) -> bool {
        self.unscale(y);
        let x = std::mem::take(&mut self.x);
        self.nlp.jacobian_values(&x, &mut self.vals_full);
        self.x = x;
        for (k, (&e, &(r, c))) in self.entries.iter().zip(&self.structure).enumerate() {
            vals[k] = self.vals_full[e] * self.nlp.scale[c] / self.sg[self.rows[r]];
        }
        vals.iter().all(|v| v.is_finite())
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        self.hess_structure.clone()
    }
    /// In IPOPT's variables y = x / s_x and rows g / s_g: H_y = S_x H_x S_x
    /// with the unscaled multipliers λ_x = λ_y / s_g (left-out rows: 0).
    fn hessian_values(&mut self, y: &[f64], obj_factor: f64, lambda: &[f64], vals: &mut [f64]) -> bool {
        let Some(hs) = self.hess_structure.take() else { return false };
        self.unscale(y);
        self.lambda_full.iter_mut().for_each(|v| *v = 0.0);
        for (k, &r) in self.rows.iter().enumerate() {
            self.lambda_full[r] = lambda[k] / self.sg[r];
        }
        let x = std::mem::take(&mut self.x);
        let lam = std::mem::take(&mut self.lambda_full);
        self.nlp.hessian_values(&x, obj_factor, &lam, vals);
        self.x = x;
        self.lambda_full = lam;
        for (v, &(r, c)) in vals.iter_mut().zip(&hs) {
            *v *= self.nlp.scale[r] * self.nlp.scale[c];
        }
        self.hess_structure = Some(hs);
        vals.iter().all(|v| v.is_finite())
    }
}

impl ScaledNlp<'_> {
    /// The objective scaling IPOPT would give PredSim's form of this
    /// problem, relative to the one it computes for predgait's.
    ///
    /// IPOPT's gradient-based scaling multiplies the objective by
    /// 100/‖∇f(y₀)‖∞ when that norm exceeds 100. PredSim's objective is
    /// J_P = Σ L h / d with the distance d = x_end − x₀ and h = t_f/N
    /// variables (OCP_formulation.m), so its gradient also holds
    /// ∂J_P/∂x_end = −J/d and ∂J_P/∂t_f = J/t_f; predgait's J = Σ L/(v N)
    /// equals it wherever the speed constraint d = v t_f holds, but lacks
    /// those two entries. At PredSim's guesses they dominate (Falisse_et_al_2022:
    /// IPOPT scaled its objective by 1/301, BCN_CP1's by 1/201), which makes
    /// tol 1e-4 that much looser on the unscaled dual infeasibility.
    pub fn predsim_objective_scaling(&mut self) -> f64 {
        let (lo, hi) = self.nlp.variable_bounds();
        let y: Vec<f64> = (0..self.n()).map(|i| self.start[i].clamp(lo[i], hi[i]) / self.nlp.scale[i]).collect();
        let mut g = vec![0.0; y.len()];
        let ok = self.gradient(&y, &mut g);
        let Some(j) = self.objective(&y) else { return 1.0 };
        if !ok {
            return 1.0;
        }
        let gmax = (0..g.len()).filter(|&i| lo[i] < hi[i]).map(|i| g[i].abs()).fold(0.0, f64::max);
        let fx = self.nlp.layout.q(self.nlp.settings.forward_coordinate);
        let (x_end, tf) = (self.nlp.state(self.nlp.n_state_points() - 1, fx), self.nlp.final_time());
        let x_start = self.nlp.state(0, fx);
        let t0 = self.start[tf].clamp(lo[tf], hi[tf]);
        let mut d0 = self.start[x_end].clamp(lo[x_end], hi[x_end]) - self.start[x_start].clamp(lo[x_start], hi[x_start]);
        if d0 <= 0.0 {
            d0 = self.nlp.settings.speed * t0;
        }
        let predsim = gmax.max(j.abs() * self.nlp.scale[x_end] / d0).max(j.abs() * self.nlp.scale[tf] / t0);
        let factor = |m: f64| if m > 100.0 { 100.0 / m } else { 1.0 };
        factor(predsim) / factor(gmax)
    }
}

/// [`ScaledNlp::predsim_objective_scaling`] at `start` (unscaled).
pub fn predsim_objective_scaling(nlp: &mut GaitNlp, start: &[f64]) -> f64 {
    ScaledNlp::new(nlp, start.to_vec()).predsim_objective_scaling()
}

/// Solve from `start` (unscaled); returns IPOPT's result with `x` unscaled.
pub fn solve(
    nlp: &mut GaitNlp,
    start: Vec<f64>,
    opts: &SolverOptions,
    on_iteration: impl FnMut(&IterationInfo) -> bool,
) -> Result<SolveResult, String> {
    solve_from(nlp, start, None, opts, on_iteration).map(|(r, _)| r)
}

/// [`solve`], starting IPOPT also from the multipliers `warm` (a warm start,
/// `warm_start_init_point yes`) when given; returns the final multipliers
/// of the unscaled transcription too (λ per transcription row, rows left out
/// as constant get 0).
pub fn solve_from(
    nlp: &mut GaitNlp,
    start: Vec<f64>,
    warm: Option<&Multipliers>,
    opts: &SolverOptions,
    on_iteration: impl FnMut(&IterationInfo) -> bool,
) -> Result<(SolveResult, Multipliers), String> {
    let mut p = ScaledNlp::new(nlp, start);
    if let Some((row, g)) = p.violated_constant_rows().into_iter().next() {
        return Err(format!(
            "constraint {row} depends on fixed variables only and is violated there (value {g:e}); the problem is infeasible as posed"
        ));
    }
    let mut opts = opts.clone();
    if let Some(w) = warm {
        opts.warm_start = Some(p.scaled_multipliers(w));
    }
    let mut r = predgait_ipopt::solve(&mut p, &opts, on_iteration).map_err(|e| e.to_string())?;
    let multipliers = p.unscaled_multipliers(&r.lambda, &r.z_lower, &r.z_upper);
    r.x = p.to_unscaled(&r.x);
    r.best_x = r.best_x.map(|y| p.to_unscaled(&y));
    r.last_iterate = r.last_iterate.map(|y| p.to_unscaled(&y));
    Ok((r, multipliers))
}

/// IPOPT options for continuing from a solution (added where not set).
///
/// From a solution of the same problem (`interpolated = false`): IPOPT's
/// warm-start pushes (1e-3) would move a converged point off its active
/// bounds, and its mu_init (0.1) off the central path. Measured on BCN_CP1
/// (100 intervals, limited-memory Hessian) restarted from its own optimum:
/// 84 iterations with IPOPT's defaults, 63 with pushes 1e-9 and mu_init 1e-6.
///
/// From a solution interpolated from another mesh (`true`): the point is
/// infeasible (at the new collocation points), and at pushes 1e-9 with
/// mu 1e-6 the fraction-to-the-boundary rule cut the first ~20 steps to
/// 0.1–10 %. Pushes 1e-3 and mu_init 1e-2 keep the start interior.
/// Measured on Falisse_et_al_2022 (50 intervals from the same 10-interval
/// solution, exact Hessian): 50 iterations with 1e-9/1e-6, 35 with
/// 1e-6/1e-3, 41 with 1e-3/1e-2 (feasible to 5e-3 after 10 instead of 20);
/// from a coarse solution stopped at IPOPT's acceptable level, 45 with
/// 1e-6/1e-3 and 30 with 1e-3/1e-2.
pub fn warm_start_options(interpolated: bool) -> Vec<(String, OptionValue)> {
    let (push, mu) = if interpolated { (1e-3, 1e-2) } else { (1e-9, 1e-6) };
    vec![
        ("warm_start_bound_push".into(), OptionValue::Num(push)),
        ("warm_start_mult_bound_push".into(), OptionValue::Num(push)),
        ("mu_init".into(), OptionValue::Num(mu)),
    ]
}

impl ScaledNlp<'_> {
    /// IPOPT's multipliers (rows g / s_g, variables y = x / s_x) for those of
    /// the unscaled transcription: λ_y = s_g λ_x, z_y = s_x z_x.
    fn scaled_multipliers(&self, w: &Multipliers) -> WarmStart {
        let s = &self.nlp.scale;
        WarmStart {
            lambda: self.rows.iter().map(|&r| w.lambda[r] * self.sg[r]).collect(),
            z_lower: w.z_lower.iter().zip(s).map(|(z, s)| z * s).collect(),
            z_upper: w.z_upper.iter().zip(s).map(|(z, s)| z * s).collect(),
        }
    }

    /// The inverse of [`ScaledNlp::scaled_multipliers`]; left-out rows get 0.
    fn unscaled_multipliers(&self, lambda: &[f64], z_lower: &[f64], z_upper: &[f64]) -> Multipliers {
        let s = &self.nlp.scale;
        let mut full = vec![0.0; self.nlp.n_constraints()];
        for (k, &r) in self.rows.iter().enumerate() {
            full[r] = lambda[k] / self.sg[r];
        }
        Multipliers {
            lambda: full,
            z_lower: z_lower.iter().zip(s).map(|(z, s)| z / s).collect(),
            z_upper: z_upper.iter().zip(s).map(|(z, s)| z / s).collect(),
        }
    }
}

/// Where a solve is not stationary: the `k` largest entries of the gradient of
/// the Lagrangian ∇f + Jᵀλ − z_L + z_U (IPOPT's dual infeasibility before its
/// own scaling; fixed variables left out) of the scaled problem at the final
/// point and multipliers of
/// `r` (as returned by [`solve`], `x` unscaled), as (variable, value).
pub fn largest_dual_residuals(nlp: &mut GaitNlp, r: &SolveResult, k: usize) -> Vec<(String, f64)> {
    let y: Vec<f64> = r.x.iter().zip(&nlp.scale).map(|(x, s)| x / s).collect();
    let mut p = ScaledNlp::new(nlp, r.x.clone());
    let mut grad = vec![0.0; y.len()];
    p.gradient(&y, &mut grad);
    let mut vals = vec![0.0; p.structure.len()];
    p.jacobian_values(&y, &mut vals);
    for (&(row, col), v) in p.structure.iter().zip(&vals) {
        grad[col] += v * r.lambda[row];
    }
    for (i, g) in grad.iter_mut().enumerate() {
        *g += r.z_upper[i] - r.z_lower[i];
    }
    // IPOPT takes fixed variables (equal bounds) out of the problem.
    let (lo, hi) = p.nlp.variable_bounds();
    let mut order: Vec<usize> = (0..grad.len()).filter(|&i| grad[i].is_finite() && lo[i] < hi[i]).collect();
    order.sort_by(|&a, &b| grad[b].abs().total_cmp(&grad[a].abs()));
    order.into_iter().take(k).map(|i| (p.nlp.describe_variable(i), grad[i])).collect()
}
