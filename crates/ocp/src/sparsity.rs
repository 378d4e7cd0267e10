//! Sparsity pattern and column coloring of the point Jacobian, and its
//! evaluation by forward-mode dual numbers with one pass per color
//! (Curtis–Powell–Reid column compression; greedy distance-2 coloring,
//! Gebremedhin, Manne & Pothen 2005, SIAM Review 47:629).

use num_dual::Dual64;

/// Structurally nonzero entries of ∂out/∂in and a coloring of the inputs.
#[derive(Debug, Clone)]
pub struct PointSparsity {
    pub n_in: usize,
    pub n_out: usize,
    /// Nonzero (row, col) pairs, sorted by column then row.
    pub nonzeros: Vec<(usize, usize)>,
    /// Color of every input column; columns of one color share no row.
    pub color: Vec<usize>,
    pub n_colors: usize,
    /// Per color: (row, col, index into `nonzeros`) recovered by that pass.
    pub by_color: Vec<Vec<(usize, usize, usize)>>,
}

impl PointSparsity {
    /// Detect the pattern by evaluating each column's derivative at the
    /// sample inputs (a union over samples guards against accidental zeros),
    /// then color.
    /// `known` adds entries that are structurally nonzero even where every
    /// sample happens to give a zero derivative (e.g. contact forces of a
    /// foot off the ground, saturated tanh switches) or a non-finite value.
    pub fn detect(
        n_in: usize,
        n_out: usize,
        samples: &[Vec<f64>],
        known: &[(usize, usize)],
        mut f: impl FnMut(&[Dual64], &mut [Dual64]),
    ) -> PointSparsity {
        let mut nz = vec![vec![false; n_out]; n_in];
        for &(r, j) in known {
            nz[j][r] = true;
        }
        let mut x = vec![Dual64::from(0.0); n_in];
        let mut out = vec![Dual64::from(0.0); n_out];
        for s in samples {
            for j in 0..n_in {
                for i in 0..n_in {
                    x[i] = Dual64::new(s[i], if i == j { 1.0 } else { 0.0 });
                }
                f(&x, &mut out);
                for r in 0..n_out {
                    // An output that is not finite at a sample (e.g. a muscle
                    // outside its valid length range) says nothing about
                    // its pattern there: its NaN derivative would mark every
                    // column (and force one color per column). Such rows rely
                    // on the other samples and on `known`.
                    if !out[r].re.is_finite() {
                        continue;
                    }
                    if out[r].eps != 0.0 || !out[r].eps.is_finite() {
                        nz[j][r] = true;
                    }
                }
            }
        }
        let mut nonzeros = Vec::new();
        for (j, col) in nz.iter().enumerate() {
            for (r, &b) in col.iter().enumerate() {
                if b {
                    nonzeros.push((r, j));
                }
            }
        }
        // Greedy coloring: a column takes the smallest color none of whose
        // columns shares a row with it.
        let mut color = vec![usize::MAX; n_in];
        let mut rows_of_color: Vec<Vec<bool>> = Vec::new();
        for j in 0..n_in {
            let rows: Vec<usize> = (0..n_out).filter(|&r| nz[j][r]).collect();
            let c = (0..rows_of_color.len()).find(|&c| rows.iter().all(|&r| !rows_of_color[c][r])).unwrap_or_else(|| {
                rows_of_color.push(vec![false; n_out]);
                rows_of_color.len() - 1
            });
            for &r in &rows {
                rows_of_color[c][r] = true;
            }
            color[j] = c;
        }
        let n_colors = rows_of_color.len();
        let mut by_color = vec![Vec::new(); n_colors];
        for (k, &(r, j)) in nonzeros.iter().enumerate() {
            by_color[color[j]].push((r, j, k));
        }
        PointSparsity { n_in, n_out, nonzeros, color, n_colors, by_color }
    }

    /// The input columns of color `c`.
    pub fn columns_of_color(&self, c: usize) -> Vec<usize> {
        (0..self.n_in).filter(|&j| self.color[j] == c).collect()
    }

    /// Values of the nonzeros at `x` (in `nonzeros` order): one dual pass
    /// per color, `f(color, inputs, outputs)` (a pass need only evaluate
    /// the outputs that depend on the color's columns).
    pub fn jacobian(&self, x: &[f64], vals: &mut [f64], mut f: impl FnMut(usize, &[Dual64], &mut [Dual64])) {
        let mut xd = vec![Dual64::from(0.0); self.n_in];
        let mut out = vec![Dual64::from(0.0); self.n_out];
        for c in 0..self.n_colors {
            for i in 0..self.n_in {
                xd[i] = Dual64::new(x[i], if self.color[i] == c { 1.0 } else { 0.0 });
            }
            f(c, &xd, &mut out);
            for &(r, _, k) in &self.by_color[c] {
                vals[k] = out[r].eps;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coloring_recovers_a_banded_jacobian() {
        // f_r = x_r² + x_{r+1} (tridiagonal-ish): 2 colors suffice.
        let n = 7;
        let f = |x: &[Dual64], out: &mut [Dual64]| {
            for r in 0..n - 1 {
                out[r] = x[r] * x[r] + x[r + 1];
            }
        };
        let sp = PointSparsity::detect(n, n - 1, &[vec![0.3; n], (0..n).map(|i| i as f64 * 0.1 - 0.2).collect()], &[], f);
        assert_eq!(sp.n_colors, 2);
        let x: Vec<f64> = (0..n).map(|i| 0.5 + i as f64).collect();
        let mut vals = vec![0.0; sp.nonzeros.len()];
        sp.jacobian(&x, &mut vals, |_, xd, od| f(xd, od));
        for (k, &(r, j)) in sp.nonzeros.iter().enumerate() {
            let want = if j == r { 2.0 * x[r] } else { 1.0 };
            assert_eq!(vals[k], want, "({r},{j})");
        }
    }
}
