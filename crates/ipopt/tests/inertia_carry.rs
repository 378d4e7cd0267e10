//! `carry_inertia_correction`: the same optimum as IPOPT's own rule, with
//! fewer iterations in which IPOPT has to correct the inertia itself.
use predgait_ipopt::{solve, Nlp, SolveStatus, SolverOptions};

/// Chained double wells, nonconvex near the start:
/// min Σᵢ (xᵢ² − 1)² + c Σᵢ (xᵢ₊₁ − xᵢ)²  s.t.  x₀ + x₁ = 2,
/// from xᵢ = 0.05 (f'' = 12x² − 4 < 0 there, so the first iterations need
/// an inertia correction). Optimum: every xᵢ = 1.
struct DoubleWells {
    n: usize,
    c: f64,
    hessian_calls: usize,
}

impl Nlp for DoubleWells {
    fn n(&self) -> usize {
        self.n
    }
    fn m(&self) -> usize {
        1
    }
    fn bounds(&self, _: &mut [f64], _: &mut [f64], g_lo: &mut [f64], g_hi: &mut [f64]) {
        g_lo[0] = 2.0;
        g_hi[0] = 2.0;
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.fill(0.05);
    }
    fn objective(&mut self, x: &[f64]) -> Option<f64> {
        let wells: f64 = x.iter().map(|v| (v * v - 1.0).powi(2)).sum();
        let chain: f64 = x.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum();
        Some(wells + self.c * chain)
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> bool {
        for (g, v) in g.iter_mut().zip(x) {
            *g = 4.0 * v * (v * v - 1.0);
        }
        for i in 0..self.n - 1 {
            let d = 2.0 * self.c * (x[i + 1] - x[i]);
            g[i + 1] += d;
            g[i] -= d;
        }
        true
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> bool {
        g[0] = x[0] + x[1];
        true
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1)]
    }
    fn jacobian_values(&mut self, _: &[f64], v: &mut [f64]) -> bool {
        v.fill(1.0);
        true
    }
    /// Lower triangle: the diagonal of the even variables only, then the
    /// chain's off-diagonal entries, then the odd diagonal (so that the
    /// carry has to append no entry and find the diagonal out of order).
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        let mut s: Vec<(usize, usize)> = (0..self.n).step_by(2).map(|i| (i, i)).collect();
        s.extend((1..self.n).map(|i| (i, i - 1)));
        s.extend((1..self.n).step_by(2).map(|i| (i, i)));
        Some(s)
    }
    fn hessian_values(&mut self, x: &[f64], s: f64, _: &[f64], v: &mut [f64]) -> bool {
        self.hessian_calls += 1;
        let diag = |i: usize| {
            let ends = if i == 0 || i == self.n - 1 { 1.0 } else { 2.0 };
            s * (12.0 * x[i] * x[i] - 4.0 + 2.0 * self.c * ends)
        };
        let mut k = 0;
        for i in (0..self.n).step_by(2) {
            v[k] = diag(i);
            k += 1;
        }
        for _ in 1..self.n {
            v[k] = -2.0 * self.c * s;
            k += 1;
        }
        for i in (1..self.n).step_by(2) {
            v[k] = diag(i);
            k += 1;
        }
        true
    }
}

/// Solve, counting the iterations in which IPOPT reported its own inertia
/// correction.
fn run(carry: bool) -> (predgait_ipopt::SolveResult, usize) {
    let mut p = DoubleWells { n: 40, c: 0.05, hessian_calls: 0 };
    let opts = SolverOptions { tol: 1e-10, carry_inertia_correction: carry, ..Default::default() };
    let mut corrected = 0;
    let r = solve(&mut p, &opts, |it| {
        if it.regularization > 0.0 {
            corrected += 1;
        }
        true
    })
    .unwrap();
    assert!(p.hessian_calls > 0);
    (r, corrected)
}

#[test]
fn carried_inertia_correction_reaches_the_same_optimum_with_fewer_corrections() {
    let (plain, plain_corrected) = run(false);
    let (carried, carried_corrected) = run(true);
    for r in [&plain, &carried] {
        assert_eq!(r.status, SolveStatus::SolveSucceeded);
        for (i, v) in r.x.iter().enumerate() {
            assert!((v - 1.0).abs() < 1e-8, "x[{i}] = {v}, expected 1");
        }
    }
    assert!(plain_corrected >= 3, "the test problem needs IPOPT's inertia correction ({plain_corrected} iterations)");
    assert!(
        carried_corrected < plain_corrected,
        "IPOPT corrected the inertia in {carried_corrected} iterations with the carry, {plain_corrected} without"
    );
}
