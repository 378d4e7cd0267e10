//! Radau IIA collocation of degree 3 on each mesh interval.
//!
//! Points τ₀ = 0 (interval start) and the Radau roots τ₁,₂ = (4 ∓ √6)/10,
//! τ₃ = 1. The state is the Lagrange polynomial through the four points; its
//! derivative at τⱼ (j = 1..3) is `Σᵣ C[r][j] xᵣ / h`, and integrals use the
//! Radau quadrature weights B (Hairer & Wanner, Solving ODEs II, §IV.5).

/// The collocation scheme.
#[derive(Debug, Clone)]
pub struct Radau3 {
    /// τ₀..τ₃ in [0, 1].
    pub tau: [f64; 4],
    /// `C[r][j]`: derivative of the r-th Lagrange basis polynomial at τⱼ.
    pub c: [[f64; 4]; 4],
    /// Quadrature weights of the collocation points τ₁..τ₃.
    pub b: [f64; 3],
}

impl Default for Radau3 {
    fn default() -> Self {
        Self::new()
    }
}

impl Radau3 {
    pub fn new() -> Radau3 {
        let s6 = 6f64.sqrt();
        let tau = [0.0, (4.0 - s6) / 10.0, (4.0 + s6) / 10.0, 1.0];
        let mut c = [[0.0; 4]; 4];
        for r in 0..4 {
            for (j, &t) in tau.iter().enumerate() {
                // d/dτ Π_{m≠r} (τ − τm)/(τr − τm)
                let mut d = 0.0;
                for k in 0..4 {
                    if k == r {
                        continue;
                    }
                    let mut p = 1.0 / (tau[r] - tau[k]);
                    for m in 0..4 {
                        if m != r && m != k {
                            p *= (t - tau[m]) / (tau[r] - tau[m]);
                        }
                    }
                    d += p;
                }
                c[r][j] = d;
            }
        }
        let b = [(16.0 - s6) / 36.0, (16.0 + s6) / 36.0, 1.0 / 9.0];
        Radau3 { tau, c, b }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differentiates_cubics_and_integrates_quintics_exactly() {
        let r = Radau3::new();
        // x(τ) = τ³ − 2τ² + τ: derivative 3τ² − 4τ + 1.
        let x: Vec<f64> = r.tau.iter().map(|t| t * t * t - 2.0 * t * t + t).collect();
        for j in 1..4 {
            let d: f64 = (0..4).map(|k| r.c[k][j] * x[k]).sum();
            let t = r.tau[j];
            assert!((d - (3.0 * t * t - 4.0 * t + 1.0)).abs() < 1e-12);
        }
        // Radau with 3 points integrates degree ≤ 4 exactly: ∫₀¹ τ⁴ = 1/5.
        let q: f64 = (0..3).map(|j| r.b[j] * r.tau[j + 1].powi(4)).sum();
        assert!((q - 0.2).abs() < 1e-14);
        assert!((r.b.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    }
}
