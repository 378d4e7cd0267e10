//! Muscle activation dynamics of De Groote et al. (2016) (after Raasch et al.
//! 1997), as OpenSim's DeGrooteFregly2016Muscle:
//!
//! f = ½ tanh(b (e − a)),  z = 0.5 + 1.5 a,
//! da/dt = [ (f + ½)/(τ_act z) + (½ − f) z/τ_deact ] (e − a).
//!
//! In collocation the time derivative of activation is a control bounded by
//! the extreme rates (e = 1 and e = 0) of an [`ActivationModel`];
//! [`ActivationDynamics::excitation_from_activation`] recovers e from (a, ȧ).

use crate::math::Scalar;

/// The activation dynamics that bound ȧ in a collocation problem and give
/// the excitation back from (a, ȧ).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActivationModel {
    /// De Groote et al. (2009) after Raasch et al. (1997), PredSim's
    /// (Falisse et al. 2019): ȧ = (e − a)(c₁e + c₂) for e ≥ a, with
    /// c₁ = 1/τ_act − 1/τ_deact and c₂ = 1/τ_deact, and ȧ = (e − a)/τ_deact
    /// for e < a; bounds −a/τ_deact ≤ ȧ ≤ (1 − a)/τ_act.
    DeGroote2009,
    /// De Groote et al. (2016), OpenSim's DeGrooteFregly2016Muscle without
    /// its tanh switch: ȧ = (e − a)/(τ_act z) for e ≥ a and (e − a) z/τ_deact
    /// for e < a, z = 0.5 + 1.5a; bounds −a z/τ_deact ≤ ȧ ≤ (1 − a)/(τ_act z).
    DeGroote2016,
}

/// Activation dynamics parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActivationDynamics {
    /// τ_act (s); De Groote 2016: 0.015.
    pub activation_time_constant: f64,
    /// τ_deact (s); De Groote 2016: 0.060.
    pub deactivation_time_constant: f64,
    /// Smoothing b of the tanh switch (OpenSim default 0.1; PredSim uses 10).
    pub smoothing: f64,
    /// The model of the rate bounds and of the excitation recovered from ȧ.
    pub model: ActivationModel,
}

impl Default for ActivationDynamics {
    fn default() -> Self {
        ActivationDynamics {
            activation_time_constant: 0.015,
            deactivation_time_constant: 0.060,
            smoothing: 10.0,
            model: ActivationModel::DeGroote2016,
        }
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

    /// Bounds (lower, upper) of da/dt at activation a used as collocation
    /// constraints: the rates of the [`ActivationModel`] with full
    /// excitation (e = 1) and none (e = 0).
    pub fn derivative_bounds<T: Scalar>(&self, a: T) -> (T, T) {
        let (ta, td) = (self.activation_time_constant, self.deactivation_time_constant);
        match self.model {
            ActivationModel::DeGroote2009 => (-a / td, (-a + 1.0) / ta),
            ActivationModel::DeGroote2016 => {
                let z = a * 1.5 + 0.5;
                (-a * z / td, (-a + 1.0) / (z * ta))
            }
        }
    }

    /// The collocation rows of the bounds at (a, ȧ), in units of
    /// activation: (upper, lower) with upper ≤ 0 and lower ≥ 0.
    /// De Groote 2009: ȧ τ_act + a − 1 ≤ 0 and ȧ τ_deact + a ≥ 0 (PredSim's
    /// rows times τ); De Groote 2016: ȧ τ_act z + a − 1 ≤ 0 and
    /// ȧ τ_deact / z + a ≥ 0.
    pub fn bound_rows<T: Scalar>(&self, a: T, adot: T) -> (T, T) {
        let (ta, td) = (self.activation_time_constant, self.deactivation_time_constant);
        match self.model {
            ActivationModel::DeGroote2009 => (adot * ta + a - 1.0, adot * td + a),
            ActivationModel::DeGroote2016 => {
                let z = a * 1.5 + 0.5;
                (adot * z * ta + a - 1.0, adot * td / z + a)
            }
        }
    }

    /// The excitation e that gives activation rate `adot` at activation `a`
    /// in the [`ActivationModel`] (without the tanh switch). De Groote 2009:
    /// e = a + ȧ τ_deact for ȧ ≤ 0, else the root of (e − a)(c₁e + c₂) = ȧ,
    /// e = (c₁a − c₂ + √((c₂ + c₁a)² + 4c₁ȧ)) / (2c₁). De Groote 2016:
    /// e = a + ȧ τ_act z for ȧ ≥ 0, e = a + ȧ τ_deact / z for ȧ < 0.
    pub fn excitation_from_activation(&self, a: f64, adot: f64) -> f64 {
        let (ta, td) = (self.activation_time_constant, self.deactivation_time_constant);
        match self.model {
            ActivationModel::DeGroote2009 => {
                if adot <= 0.0 {
                    a + adot * td
                } else {
                    let (c1, c2) = (1.0 / ta - 1.0 / td, 1.0 / td);
                    (c1 * a - c2 + ((c2 + c1 * a).powi(2) + 4.0 * c1 * adot).sqrt()) / (2.0 * c1)
                }
            }
            ActivationModel::DeGroote2016 => {
                let z = 0.5 + 1.5 * a;
                if adot >= 0.0 {
                    a + adot * ta * z
                } else {
                    a + adot * td / z
                }
            }
        }
    }

    /// The activation rate whose excitation is `e` at activation `a`: the
    /// inverse of [`Self::excitation_from_activation`], the
    /// [`ActivationModel`]'s ȧ(e, a).
    pub fn activation_rate_from_excitation(&self, a: f64, e: f64) -> f64 {
        let (ta, td) = (self.activation_time_constant, self.deactivation_time_constant);
        match self.model {
            ActivationModel::DeGroote2009 => {
                if e >= a {
                    (e - a) * ((1.0 / ta - 1.0 / td) * e + 1.0 / td)
                } else {
                    (e - a) / td
                }
            }
            ActivationModel::DeGroote2016 => {
                let z = 0.5 + 1.5 * a;
                if e >= a {
                    (e - a) / (ta * z)
                } else {
                    (e - a) * z / td
                }
            }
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
        for model in [ActivationModel::DeGroote2009, ActivationModel::DeGroote2016] {
            let ad = ActivationDynamics { model, ..ad };
            for (a, adot) in [(0.3, hi), (0.3, lo), (0.05, 0.0), (0.7, 2.5), (0.7, -4.0)] {
                let e = ad.excitation_from_activation(a, adot);
                assert!((ad.activation_rate_from_excitation(a, e) - adot).abs() < 1e-12 * (1.0 + adot.abs()), "{model:?} {a} {adot}");
            }
            // The bounds are the rates of e = 1 and e = 0, and the rows
            // vanish there.
            for a in [0.05, 0.3, 1.0] {
                let (lo, hi) = ad.derivative_bounds(a);
                assert!((ad.excitation_from_activation(a, hi) - 1.0).abs() < 1e-12, "{model:?} {a}");
                assert!(ad.excitation_from_activation(a, lo).abs() < 1e-12, "{model:?} {a}");
                assert!(ad.bound_rows(a, hi).0.abs() < 1e-12 && ad.bound_rows(a, lo).1.abs() < 1e-12, "{model:?} {a}");
            }
        }
        // PredSim's bounds (Falisse et al. 2019) at a = 0.05: −0.05/0.06 and 0.95/0.015.
        let predsim = ActivationDynamics { model: ActivationModel::DeGroote2009, ..ad };
        let (lo, hi) = predsim.derivative_bounds(0.05);
        assert!((lo + 0.05 / 0.06).abs() < 1e-12 && (hi - 0.95 / 0.015).abs() < 1e-12);
    }
}
