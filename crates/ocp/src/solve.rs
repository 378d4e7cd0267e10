//! The transcribed problem handed to IPOPT with variables and constraints
//! scaled to O(1): IPOPT sees y = x / s_x and g / s_g.

use crate::transcription::GaitNlp;
use predgait_ipopt::{IterationInfo, Nlp, SolveResult, SolverOptions};

/// [`GaitNlp`] as IPOPT's [`Nlp`], scaled.
pub struct ScaledNlp<'a> {
    pub nlp: &'a mut GaitNlp,
    sg: Vec<f64>,
    x: Vec<f64>,
    structure: Vec<(usize, usize)>,
    /// Initial guess (unscaled).
    pub start: Vec<f64>,
}

impl<'a> ScaledNlp<'a> {
    pub fn new(nlp: &'a mut GaitNlp, start: Vec<f64>) -> Self {
        let sg = nlp.constraint_scales();
        let structure = nlp.jacobian_structure();
        let n = nlp.n_variables();
        ScaledNlp { nlp, sg, x: vec![0.0; n], structure, start }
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
        self.nlp.n_constraints()
    }
    fn bounds(&self, x_lo: &mut [f64], x_hi: &mut [f64], g_lo: &mut [f64], g_hi: &mut [f64]) {
        let (lo, hi) = self.nlp.variable_bounds();
        for i in 0..lo.len() {
            x_lo[i] = lo[i] / self.nlp.scale[i];
            x_hi[i] = hi[i] / self.nlp.scale[i];
        }
        let (glo, ghi) = self.nlp.constraint_bounds();
        for r in 0..glo.len() {
            g_lo[r] = glo[r] / self.sg[r];
            g_hi[r] = ghi[r] / self.sg[r];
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
        self.nlp.constraints(&x, g);
        self.x = x;
        for (v, s) in g.iter_mut().zip(&self.sg) {
            *v /= s;
        }
        g.iter().all(|v| v.is_finite())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.structure.clone()
    }
    fn jacobian_values(&mut self, y: &[f64], vals: &mut [f64]) -> bool {
        self.unscale(y);
        let x = std::mem::take(&mut self.x);
        self.nlp.jacobian_values(&x, vals);
        self.x = x;
        for (k, &(r, c)) in self.structure.iter().enumerate() {
            vals[k] *= self.nlp.scale[c] / self.sg[r];
        }
        vals.iter().all(|v| v.is_finite())
    }
}

/// Solve from `start` (unscaled); returns IPOPT's result with `x` unscaled.
pub fn solve(
    nlp: &mut GaitNlp,
    start: Vec<f64>,
    opts: &SolverOptions,
    on_iteration: impl FnMut(&IterationInfo) -> bool,
) -> Result<SolveResult, String> {
    let mut p = ScaledNlp::new(nlp, start);
    let mut r = predgait_ipopt::solve(&mut p, opts, on_iteration).map_err(|e| e.to_string())?;
    r.x = p.to_unscaled(&r.x);
    r.best_x = r.best_x.map(|y| p.to_unscaled(&y));
    r.last_iterate = r.last_iterate.map(|y| p.to_unscaled(&y));
    Ok(r)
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
