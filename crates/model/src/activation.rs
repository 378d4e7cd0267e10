//! Muscle activation dynamics of De Groote et al. (2016) (after Raasch et al.
//! 1997), as OpenSim's DeGrooteFregly2016Muscle:
//!
//! f = ½ tanh(b (e − a)),  z = 0.5 + 1.5 a,
//! da/dt = [ (f + ½)/(τ_act z) + (½ − f) z/τ_deact ] (e − a).
//!
//! In collocation the time derivative of activation is a control bounded by
//! the extreme rates; [`excitation_from_activation`] recovers e from (a, ȧ).

use crate::math::Scalar;

/// Activation dynamics parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActivationDynamics {
    /// τ_act (s); De Groote 2016: 0.015.
    pub activation_time_constant: f64,
    /// τ_deact (s); De Groote 2016: 0.060.
    pub deactivation_time_constant: f64,
    /// Smoothing b of the tanh switch (OpenSim default 0.1; PredSim uses 10).
    pub smoothing: f64,
}

impl Default for ActivationDynamics {
    fn default() -> Self {
        ActivationDynamics { activation_time_constant: 0.015, deactivation_time_constant: 0.060, smoothing: 10.0 }
    }
}

impl ActivationDynamics {
    /// da/dt for excitation e and activation a.
    pub fn derivative<T: Scalar>(&self, e: T, a: T) -> T {
        let z = a * 1.5 + 0.5;
        let f = crate::math::tanh((e - a) * self.smoothing) * 0.5;
        let act = (f + 0.5) / (z * self.activation_time_constant);
        let deact = (-f + 0.5) * z / self.deactivation_time_constant;
        (act + deact) * (e - a)
    }

    /// Bounds of da/dt at activation a used as collocation constraints:
    /// the rates with full excitation (e = 1) and none (e = 0), without the
    /// tanh smoothing: ((1 − a)/(τ_act z), −a z/τ_deact).
    pub fn derivative_bounds<T: Scalar>(&self, a: T) -> (T, T) {
        let z = a * 1.5 + 0.5;
        let upper = (-a + 1.0) / (z * self.activation_time_constant);
        let lower = -a * z / self.deactivation_time_constant;
        (lower, upper)
    }

    /// The excitation e that gives activation rate `adot` at activation `a`
    /// in the non-smoothed model (the tanh switch at its limits): e = a +
    /// ȧ τ_act z for ȧ ≥ 0, e = a + ȧ τ_deact / z for ȧ < 0 (De Groote 2016).
    pub fn excitation_from_activation(&self, a: f64, adot: f64) -> f64 {
        let z = 0.5 + 1.5 * a;
        if adot >= 0.0 {
            a + adot * self.activation_time_constant * z
        } else {
            a + adot * self.deactivation_time_constant / z
        }
    }

    /// The activation rate whose excitation is `e` at activation `a`: the
    /// inverse of [`Self::excitation_from_activation`], ȧ = (e − a)/(τ_act z)
    /// for e ≥ a, ȧ = (e − a) z/τ_deact for e < a.
    pub fn activation_rate_from_excitation(&self, a: f64, e: f64) -> f64 {
        let z = 0.5 + 1.5 * a;
        if e >= a {
            (e - a) / (self.activation_time_constant * z)
        } else {
            (e - a) * z / self.deactivation_time_constant
        }
    }

    /// The excitation giving `adot` at `a` in the smoothed model (solves
    /// derivative(e, a) = adot by Newton on e, bracketed in [a − 1, a + 1]).
    pub fn excitation_from_activation_smoothed(&self, a: f64, adot: f64) -> f64 {
        let mut e = self.excitation_from_activation(a, adot);
        for _ in 0..50 {
            let d = self.derivative(num_dual::Dual64::new(e, 1.0), num_dual::Dual64::from(a));
            let r = d.re - adot;
            if r.abs() < 1e-14 * (1.0 + adot.abs()) || d.eps == 0.0 {
                break;
            }
            e -= r / d.eps;
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn excitation_recovery_inverts_the_dynamics() {
        let ad = ActivationDynamics::default();
        for &(e, a) in &[(0.9, 0.2), (0.05, 0.7), (0.5, 0.5), (1.0, 0.01)] {
            let adot = ad.derivative(e, a);
            let back = ad.excitation_from_activation_smoothed(a, adot);
            assert!((back - e).abs() < 1e-10, "{e} {a} {back}");
        }
        // Non-smoothed inverse is exact against the non-smoothed rate.
        let (lo, hi) = ad.derivative_bounds(0.3f64);
        assert!((ad.excitation_from_activation(0.3, hi) - 1.0).abs() < 1e-12);
        for (a, adot) in [(0.3, hi), (0.3, lo), (0.05, 0.0), (0.7, 2.5), (0.7, -4.0)] {
            let e = ad.excitation_from_activation(a, adot);
            assert!((ad.activation_rate_from_excitation(a, e) - adot).abs() < 1e-12 * (1.0 + adot.abs()), "{a} {adot}");
        }
        assert!(ad.excitation_from_activation(0.3, lo).abs() < 1e-12);
    }
}
