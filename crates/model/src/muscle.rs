//! De Groote et al. (2016) Hill-type muscle–tendon unit with a compliant
//! tendon in implicit form, as OpenSim's DeGrooteFregly2016Muscle
//! (tendon_compliance_dynamics_mode = implicit): the states are activation a
//! and normalized tendon force F̃ᵀ, the input dF̃ᵀ/dt, and the Hill
//! equilibrium F̃ᵀ − F̃ᴹ cos α = 0 is a residual for the optimizer.
//!
//! De Groote F, Kinney AL, Rao AV, Fregly BJ (2016). Evaluation of direct
//! collocation optimal control problem formulations for solving the muscle
//! redundancy problem. Ann Biomed Eng 44:2922–2936. Curve constants as in
//! OpenSim 4.6 (OpenSim/Actuators/DeGrooteFregly2016Muscle.h).
//!
//! Thelen and Millard muscles are simulated as De Groote muscles with the
//! same MTU parameters, mapped as `DeGrooteFregly2016Muscle::replaceMuscles`
//! does ([`MuscleParams::from_muscle`]).

use crate::math::Scalar;
use crate::model::Muscle;
use predgait_osim::MuscleClass;

// Active force–length: three Gaussian-like curves.
const B1: [f64; 3] = [0.8150671134243542, 0.433004984392647, 0.1];
const B2: [f64; 3] = [1.055033428970575, 0.716775413397760, 1.0];
const B3: [f64; 3] = [0.162384573599574, -0.029947116970696, 0.353553390593274];
const B4: [f64; 3] = [0.063303448465465, 0.200356847296188, 0.0];
// Passive force–length shape factor.
const K_PE: f64 = 4.0;
// Tendon force–length of OpenSim 4's DeGrooteFregly2016Muscle (f_T(1) = 0).
const C1: f64 = 0.2;
const C2: f64 = 1.0;
const C3: f64 = 0.2;
// Force–velocity.
const D1: f64 = -0.3211346127989808;
const D2: f64 = -8.149;
const D3: f64 = -0.374;
const D4: f64 = 0.8825327733249912;
/// Normalized fiber length at which the passive curve is zero.
pub const MIN_NORM_FIBER_LENGTH: f64 = 0.2;

/// The tendon force–length curve f_T(l̃ᵀ) = c1 exp(kT (l̃ᵀ − c2)) − c3 + shift.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TendonCurve {
    pub c1: f64,
    pub c2: f64,
    pub c3: f64,
    pub shift: f64,
}

/// The constants of De Groote et al.'s (2016, Ann Biomed Eng 44:2922)
/// curves. OpenSim 4's DeGrooteFregly2016Muscle adjusted the published ones
/// so that f_L(1) = 1, f_V(0) = 1 and f_T(1) = 0; PredSim uses the
/// published ones (its Faparam.mat, Fvparam.mat, Fpparam.mat).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuscleCurves {
    pub tendon: TendonCurve,
    /// Amplitude b11 of the active force–length curve's first Gaussian.
    pub active_b11: f64,
    /// d1..d4 of f_V(ṽ) = d1 ln(d2 ṽ + d3 + √((d2 ṽ + d3)² + 1)) + d4.
    pub force_velocity: [f64; 4],
    /// The passive curve's denominator: exp(k_PE) − 1 (PredSim) rather than
    /// exp(k_PE) − exp(k_PE (0.2 − 1)/e0) (OpenSim, f_PE(1) = 1).
    pub passive_denominator_minus_one: bool,
}

impl MuscleCurves {
    /// OpenSim 4's DeGrooteFregly2016Muscle.
    pub const OPENSIM: MuscleCurves = MuscleCurves {
        tendon: TendonCurve { c1: C1, c2: C2, c3: C3, shift: 0.0 },
        active_b11: B1[0],
        force_velocity: [D1, D2, D3, D4],
        passive_denominator_minus_one: false,
    };

    /// The published constants as PredSim uses them, with the tendon curve
    /// c1 = 0.2, c2 = 0.995, c3 = 0.25 shifted so that at l̃ᵀ = 1 every kT
    /// gives the force of kT = 35 (PredSim's getShift.m):
    /// shift = 0.2 (exp(35 · 0.005) − exp(kT · 0.005)).
    pub fn predsim(tendon_stiffness: f64) -> MuscleCurves {
        let (c1, c2, c3): (f64, f64, f64) = (0.2, 0.995, 0.25);
        let shift = c1 * ((35.0 * (1.0 - c2)).exp() - (tendon_stiffness * (1.0 - c2)).exp());
        MuscleCurves {
            tendon: TendonCurve { c1, c2, c3, shift },
            active_b11: 0.8144834783430084,
            force_velocity: [-0.31832343689912745, -8.14915604347525, -0.3741215086478631, 0.8856440599150038],
            passive_denominator_minus_one: true,
        }
    }
}

/// Parameters of one De Groote MTU.
#[derive(Debug, Clone, PartialEq)]
pub struct MuscleParams {
    pub max_isometric_force: f64,
    pub optimal_fiber_length: f64,
    pub tendon_slack_length: f64,
    pub pennation_angle_at_optimal: f64,
    /// Optimal fiber lengths per second.
    pub max_contraction_velocity: f64,
    /// Tendon stiffness kT; OpenSim derives it from the tendon strain at one
    /// normalized force ε: kT = ln((1 + c3)/c1)/(1 + ε − c2) (ε = 0.049 → 36.57).
    pub tendon_stiffness: f64,
    /// The curves' constants (OpenSim's by default; PredSim's tendon curve
    /// depends on kT, so set them after kT).
    pub curves: MuscleCurves,
    /// Passive fiber strain at one normalized force (e0).
    pub passive_fiber_strain: f64,
    /// Fiber damping coefficient (normalized force per normalized velocity).
    pub fiber_damping: f64,
    pub active_force_width_scale: f64,
    pub ignore_passive_fiber_force: bool,
    /// Weakness (seed eq. 5): scale factor on the active fiber force only.
    pub active_force_scale: f64,
    pub activation_time_constant: f64,
    pub deactivation_time_constant: f64,
}

/// kT from the tendon strain at one normalized force (OpenSim's rule).
pub fn tendon_stiffness_from_strain(strain: f64) -> f64 {
    ((1.0 + C3) / C1).ln() / (1.0 + strain - C2)
}

impl MuscleParams {
    /// Parameters of a model muscle as OpenSim's `replaceMuscles` maps them:
    /// Thelen: tendon strain = FmaxTendonStrain, passive strain =
    /// FmaxMuscleStrain, no damping; Millard: the curves' strains at one
    /// normalized force and its fiber damping; De Groote: its own properties.
    pub fn from_muscle(m: &Muscle) -> MuscleParams {
        let spec = &m.spec;
        let (damping, width) = match spec.class {
            MuscleClass::Thelen2003 => (0.0, 1.0),
            MuscleClass::Millard2012Equilibrium => (spec.fiber_damping.unwrap_or(0.1), 1.0),
            MuscleClass::DeGrooteFregly2016 => (spec.fiber_damping.unwrap_or(0.0), spec.active_force_width_scale.unwrap_or(1.0)),
        };
        MuscleParams {
            max_isometric_force: m.max_isometric_force,
            optimal_fiber_length: m.optimal_fiber_length,
            tendon_slack_length: m.tendon_slack_length,
            pennation_angle_at_optimal: m.pennation_angle_at_optimal,
            max_contraction_velocity: m.max_contraction_velocity,
            tendon_stiffness: tendon_stiffness_from_strain(spec.tendon_strain_at_one_norm_force.unwrap_or(0.049)),
            curves: MuscleCurves::OPENSIM,
            passive_fiber_strain: spec.passive_fiber_strain_at_one_norm_force.unwrap_or(0.6),
            fiber_damping: damping,
            active_force_width_scale: width,
            ignore_passive_fiber_force: false,
            active_force_scale: 1.0,
            activation_time_constant: spec.activation_time_constant,
            deactivation_time_constant: spec.deactivation_time_constant,
        }
    }

    /// Constant fiber width w = l_opt sin α_opt (constant-width pennation).
    pub fn fiber_width(&self) -> f64 {
        self.optimal_fiber_length * self.pennation_angle_at_optimal.sin()
    }

    /// Active force–length multiplier f_L(l̃ᴹ).
    pub fn active_force_length<T: Scalar>(&self, norm_fiber_length: T) -> T {
        let x = (norm_fiber_length - 1.0) / self.active_force_width_scale + 1.0;
        let mut f = T::zero();
        for i in 0..3 {
            let den = x * B4[i] + B3[i];
            let num = x - B2[i];
            let amplitude = if i == 0 { self.curves.active_b11 } else { B1[i] };
            f += ((num * num) / (den * den) * -0.5).exp() * amplitude;
        }
        f
    }

    /// Passive force–length multiplier f_PE(l̃ᴹ), zero at l̃ᴹ = 0.2.
    pub fn passive_force_length<T: Scalar>(&self, norm_fiber_length: T) -> T {
        if self.ignore_passive_fiber_force {
            return T::zero();
        }
        let e0 = self.passive_fiber_strain;
        let offset = (K_PE * (MIN_NORM_FIBER_LENGTH - 1.0) / e0).exp();
        let denom = K_PE.exp() - if self.curves.passive_denominator_minus_one { 1.0 } else { offset };
        (((norm_fiber_length - 1.0) * (K_PE / e0)).exp() - offset) / denom
    }

    /// Force–velocity multiplier f_V(ṽᴹ) with these curves' constants.
    pub fn force_velocity<T: Scalar>(&self, norm_fiber_velocity: T) -> T {
        let [d1, d2, d3, d4] = self.curves.force_velocity;
        let v = norm_fiber_velocity * d2 + d3;
        (v + (v * v + 1.0).sqrt()).ln() * d1 + d4
    }

    /// Normalized tendon force f_T(l̃ᵀ) = c1 exp(kT (l̃ᵀ − c2)) − c3 + shift.
    pub fn tendon_force_length<T: Scalar>(&self, norm_tendon_length: T) -> T {
        let c = &self.curves.tendon;
        ((norm_tendon_length - c.c2) * self.tendon_stiffness).exp() * c.c1 - (c.c3 - c.shift)
    }

    /// Inverse tendon curve: l̃ᵀ(F̃ᵀ).
    pub fn tendon_length_from_force<T: Scalar>(&self, norm_tendon_force: T) -> T {
        let c = &self.curves.tendon;
        ((norm_tendon_force + (c.c3 - c.shift)) / c.c1).ln() / self.tendon_stiffness + c.c2
    }

    /// Slope of the tendon curve d f_T / d l̃ᵀ at l̃ᵀ.
    pub fn tendon_stiffness_at<T: Scalar>(&self, norm_tendon_length: T) -> T {
        let c = &self.curves.tendon;
        ((norm_tendon_length - c.c2) * self.tendon_stiffness).exp() * (c.c1 * self.tendon_stiffness)
    }
}

/// Force–velocity multiplier f_V(ṽᴹ) (ṽ in [−1, 1]; negative = shortening).
pub fn force_velocity<T: Scalar>(norm_fiber_velocity: T) -> T {
    let v = norm_fiber_velocity * D2 + D3;
    (v + (v * v + 1.0).sqrt()).ln() * D1 + D4
}

/// Inverse force–velocity curve ṽᴹ(f_V).
pub fn force_velocity_inverse<T: Scalar>(fv: T) -> T {
    (((fv - D4) / D1).sinh() - D3) / D2
}

/// Everything the implicit MTU computes at one instant.
#[derive(Debug, Clone, Copy)]
pub struct MtuOutputs<T> {
    pub tendon_force: T,
    pub normalized_tendon_force: T,
    pub tendon_length: T,
    pub normalized_tendon_length: T,
    pub tendon_velocity: T,
    pub fiber_length: T,
    pub normalized_fiber_length: T,
    pub fiber_length_along_tendon: T,
    pub fiber_velocity: T,
    pub normalized_fiber_velocity: T,
    pub cos_pennation: T,
    pub pennation_angle: T,
    pub active_force_length_multiplier: T,
    pub force_velocity_multiplier: T,
    pub passive_force_multiplier: T,
    /// F_max · sf · a · f_L · f_V (N).
    pub active_fiber_force: T,
    /// Elastic passive plus damping force (N), as OpenSim's getPassiveFiberForce.
    pub passive_fiber_force: T,
    pub passive_elastic_force: T,
    pub damping_force: T,
    pub fiber_force: T,
    /// Hill equilibrium residual F̃ᵀ − F̃ᴹ cos α (normalized force).
    pub equilibrium_residual: T,
}

impl<T: Scalar> MtuOutputs<T> {
    /// What the metabolic model needs from this MTU state.
    pub fn metabolic_inputs(&self, p: &MuscleParams, excitation: T, activation: T) -> crate::metabolics::MetabolicInputs<T> {
        crate::metabolics::MetabolicInputs {
            excitation,
            activation,
            max_isometric_force: p.max_isometric_force,
            optimal_fiber_length: p.optimal_fiber_length,
            active_fiber_force: self.active_fiber_force,
            passive_fiber_force: self.passive_fiber_force,
            damping_force: self.damping_force,
            strength: p.active_force_scale,
            normalized_fiber_length: self.normalized_fiber_length,
            fiber_velocity: self.fiber_velocity,
            active_force_length_multiplier: self.active_force_length_multiplier,
        }
    }
}

/// The implicit De Groote MTU at activation `a`, normalized tendon force
/// `norm_tendon_force`, its time derivative, MTU length and lengthening speed.
pub fn mtu<T: Scalar>(
    p: &MuscleParams,
    a: T,
    norm_tendon_force: T,
    norm_tendon_force_dot: T,
    mtu_length: T,
    mtu_speed: T,
) -> MtuOutputs<T> {
    // Tendon from the force state (inverse tendon curve).
    let lt_norm = p.tendon_length_from_force(norm_tendon_force);
    let lt = lt_norm * p.tendon_slack_length;
    // Fiber by constant-width pennation.
    let w = p.fiber_width();
    let lm_along = mtu_length - lt;
    let lm = (lm_along * lm_along + w * w).sqrt();
    let lm_norm = lm / p.optimal_fiber_length;
    let cos_a = lm_along / lm;
    let pennation = (T::from(w) / lm).asin();
    // Tendon velocity from dF̃ᵀ/dt: d l̃ᵀ/dt = (dF̃ᵀ/dt) / f_T'(l̃ᵀ).
    let dft_dlt = p.tendon_stiffness_at(lt_norm);
    let vt_norm = norm_tendon_force_dot / dft_dlt;
    let vt = vt_norm * p.tendon_slack_length;
    let vm_along = mtu_speed - vt;
    let vm = vm_along * cos_a;
    let vm_norm = vm / (p.max_contraction_velocity * p.optimal_fiber_length);
    // Multipliers and forces (seed eq. 5: weakness scales the active part).
    let fl = p.active_force_length(lm_norm);
    let fv = p.force_velocity(vm_norm);
    let fpe = p.passive_force_length(lm_norm);
    let fmax = p.max_isometric_force;
    let active = a * fl * fv * (fmax * p.active_force_scale);
    let elastic = fpe * fmax;
    let damping = vm_norm * (fmax * p.fiber_damping);
    let fiber = active + elastic + damping;
    let residual = norm_tendon_force - fiber * cos_a / fmax;
    MtuOutputs {
        tendon_force: norm_tendon_force * fmax,
        normalized_tendon_force: norm_tendon_force,
        tendon_length: lt,
        normalized_tendon_length: lt_norm,
        tendon_velocity: vt,
        fiber_length: lm,
        normalized_fiber_length: lm_norm,
        fiber_length_along_tendon: lm_along,
        fiber_velocity: vm,
        normalized_fiber_velocity: vm_norm,
        cos_pennation: cos_a,
        pennation_angle: pennation,
        active_force_length_multiplier: fl,
        force_velocity_multiplier: fv,
        passive_force_multiplier: fpe,
        active_fiber_force: active,
        passive_fiber_force: elastic + damping,
        passive_elastic_force: elastic,
        damping_force: damping,
        fiber_force: fiber,
        equilibrium_residual: residual,
    }
}

/// Normalized tendon force at muscle–tendon equilibrium with dF̃ᵀ/dt = 0
/// (all MTU lengthening in the fiber), as OpenSim's
/// DeGrooteFregly2016Muscle::computeInitialFiberEquilibrium: the root of the
/// residual in F̃ᵀ ∈ [0, 5], here by bracketed Newton (bisection fallback).
/// None when the residual has no sign change in that interval.
pub fn equilibrium_tendon_force(p: &MuscleParams, a: f64, mtu_length: f64, mtu_speed: f64) -> Option<f64> {
    use num_dual::Dual64;
    let eval = |f: f64| {
        let d = mtu(p, Dual64::from(a), Dual64::new(f, 1.0), Dual64::from(0.0), Dual64::from(mtu_length), Dual64::from(mtu_speed));
        (d.equilibrium_residual.re, d.equilibrium_residual.eps)
    };
    let (mut lo, mut hi) = (0.0f64, 5.0f64);
    let (rl, _) = eval(lo);
    let (rh, _) = eval(hi);
    if !(rl.is_finite() && rh.is_finite()) || rl.signum() == rh.signum() {
        return None;
    }
    let mut x = 0.5 * (lo + hi);
    for _ in 0..200 {
        let (rx, dx) = eval(x);
        if !rx.is_finite() {
            return None;
        }
        if rx == 0.0 || hi - lo < 1e-15 {
            return Some(x);
        }
        if rx.signum() == rl.signum() {
            lo = x;
        } else {
            hi = x;
        }
        let step = x - rx / dx;
        let next = if step > lo && step < hi && step.is_finite() { step } else { 0.5 * (lo + hi) };
        if (next - x).abs() < 1e-15 {
            return Some(next);
        }
        x = next;
    }
    Some(x)
}
