//! Muscle metabolic energy rate of Bhargava et al. (2004), with the
//! conditional statements smoothed by tanh, as OpenSim 4.6's
//! Bhargava2004SmoothedMuscleMetabolics (use_smoothing = true,
//! smoothing_type = tanh).
//!
//! Bhargava LJ, Pandy MG, Anderson FC (2004). A phenomenological model for
//! estimating metabolic energy consumption in muscle contraction. J Biomech
//! 37:81–88.

use crate::function::Function;
use crate::math::Scalar;

/// Model-wide settings (OpenSim property names and defaults, except
/// `use_smoothing`, which predictive simulation needs on).
#[derive(Debug, Clone, PartialEq)]
pub struct MetabolicsSettings {
    pub use_smoothing: bool,
    /// Smoothing of the velocity conditionals (PredSim: 10; 100 for its
    /// 3-segment-foot model).
    pub velocity_smoothing: f64,
    pub power_smoothing: f64,
    pub heat_rate_smoothing: f64,
    pub use_force_dependent_shortening_prop_constant: bool,
    pub include_negative_mechanical_work: bool,
    pub forbid_negative_total_power: bool,
    pub enforce_minimum_heat_rate_per_muscle: bool,
    /// Smooth the 1 W/kg heat-rate floor on the mass-specific rate (W/kg), as
    /// Falisse et al. (2019) / PredSim do, instead of on the rate in W
    /// (OpenSim): the transition then has the same relative width for every
    /// muscle.
    pub heat_rate_floor_per_kg: bool,
    /// Count the fiber damping force as active fiber force (in the work and
    /// shortening terms) rather than as passive, as PredSim's De Groote
    /// muscle does (its F_ce = F_max (a f_L f_V + d ṽ)).
    pub damping_in_active_force: bool,
    /// Scale the muscle mass and the isometric active force by the muscle's
    /// strength (its active-force scale), as PredSim does for weakness.
    pub strength_scales_mass: bool,
    /// Basal rate B = coefficient · mass^exponent (W).
    pub basal_coefficient: f64,
    pub basal_exponent: f64,
    pub muscle_effort_scaling_factor: f64,
}

impl MetabolicsSettings {
    /// The smooth Bhargava 2004 model as Falisse et al. (2019, J R Soc
    /// Interface 16:20190402) use it in predictive simulation (PredSim):
    /// force-dependent shortening-heat constant, no negative mechanical work,
    /// total power ≥ 0 and heat rate ≥ 1 W/kg (floor smoothed in W/kg), all
    /// conditionals tanh-smoothed with steepness `smoothing`. Pair with
    /// [`linear_fiber_length_dependence`] (maintenance heat ∝ l̃ᴹ).
    pub fn predsim(smoothing: f64) -> Self {
        MetabolicsSettings {
            use_smoothing: true,
            velocity_smoothing: smoothing,
            power_smoothing: smoothing,
            heat_rate_smoothing: smoothing,
            use_force_dependent_shortening_prop_constant: true,
            include_negative_mechanical_work: false,
            forbid_negative_total_power: true,
            enforce_minimum_heat_rate_per_muscle: true,
            heat_rate_floor_per_kg: true,
            damping_in_active_force: true,
            strength_scales_mass: true,
            ..Default::default()
        }
    }
}

impl Default for MetabolicsSettings {
    fn default() -> Self {
        MetabolicsSettings {
            use_smoothing: true,
            velocity_smoothing: 10.0,
            power_smoothing: 10.0,
            heat_rate_smoothing: 10.0,
            use_force_dependent_shortening_prop_constant: false,
            include_negative_mechanical_work: true,
            forbid_negative_total_power: true,
            enforce_minimum_heat_rate_per_muscle: true,
            heat_rate_floor_per_kg: false,
            damping_in_active_force: false,
            strength_scales_mass: false,
            basal_coefficient: 1.2,
            basal_exponent: 1.0,
            muscle_effort_scaling_factor: 1.0,
        }
    }
}

/// Per-muscle parameters (OpenSim defaults: specific tension 0.25 MPa,
/// density 1059.7 kg/m³, 50 % slow-twitch fibers, heat constants 40/133 and
/// 74/111 W/kg).
#[derive(Debug, Clone, PartialEq)]
pub struct MuscleMetabolicParams {
    pub specific_tension: f64,
    pub density: f64,
    pub ratio_slow_twitch_fibers: f64,
    /// Muscle mass (kg); None: F_max / specific tension · density · l_opt.
    pub provided_muscle_mass: Option<f64>,
    pub activation_constant_slow_twitch: f64,
    pub activation_constant_fast_twitch: f64,
    pub maintenance_constant_slow_twitch: f64,
    pub maintenance_constant_fast_twitch: f64,
}

impl Default for MuscleMetabolicParams {
    fn default() -> Self {
        MuscleMetabolicParams {
            specific_tension: 0.25e6,
            density: 1059.7,
            ratio_slow_twitch_fibers: 0.5,
            provided_muscle_mass: None,
            activation_constant_slow_twitch: 40.0,
            activation_constant_fast_twitch: 133.0,
            maintenance_constant_slow_twitch: 74.0,
            maintenance_constant_fast_twitch: 111.0,
        }
    }
}

impl MuscleMetabolicParams {
    /// Muscle mass from F_max and l_opt (OpenSim's rule) unless provided.
    pub fn muscle_mass(&self, max_isometric_force: f64, optimal_fiber_length: f64) -> f64 {
        self.provided_muscle_mass.unwrap_or(max_isometric_force / self.specific_tension * self.density * optimal_fiber_length)
    }
}

/// What the rate model needs from the muscle at one instant.
#[derive(Debug, Clone, Copy)]
pub struct MetabolicInputs<T> {
    pub excitation: T,
    pub activation: T,
    pub max_isometric_force: f64,
    pub optimal_fiber_length: f64,
    pub active_fiber_force: T,
    pub passive_fiber_force: T,
    /// The fiber damping force (N), part of `passive_fiber_force`.
    pub damping_force: T,
    /// Active-force scale of the muscle (weakness; 1 for full strength).
    pub strength: f64,
    pub normalized_fiber_length: T,
    /// Fiber velocity (m/s), negative when shortening.
    pub fiber_velocity: T,
    pub active_force_length_multiplier: T,
}

/// Heat and work rates of one muscle (W).
#[derive(Debug, Clone, Copy)]
pub struct MetabolicRates<T> {
    pub total: T,
    pub activation: T,
    pub maintenance: T,
    pub shortening: T,
    pub mechanical_work: T,
}

/// The fiber-length dependence of maintenance heat (OpenSim's default
/// piecewise-linear curve through (0, .5), (.5, .5), (1, 1), (1.5, 0), (10, 0)).
pub fn fiber_length_dependence() -> Function {
    Function::PiecewiseLinear { x: vec![0.0, 0.5, 1.0, 1.5, 10.0], y: vec![0.5, 0.5, 1.0, 0.0, 0.0] }
}

/// Maintenance heat proportional to the normalized fiber length (Falisse et
/// al. 2019), smooth where OpenSim's curve has kinks.
pub fn linear_fiber_length_dependence() -> Function {
    Function::Linear { slope: 1.0, intercept: 0.0 }
}

/// `left` if cond ≤ 0 else `right`, smoothed by ½ + ½ tanh(s · cond).
fn conditional<T: Scalar>(smooth: bool, cond: T, left: T, right: T, s: f64) -> T {
    if smooth {
        let b = crate::math::tanh(cond * s) * 0.5 + 0.5;
        left + (right - left) * b
    } else if cond.re() <= 0.0 {
        left
    } else {
        right
    }
}

/// Metabolic rates of one muscle (Bhargava 2004; OpenSim's smoothed form).
pub fn muscle_rates<T: Scalar>(
    set: &MetabolicsSettings,
    p: &MuscleMetabolicParams,
    length_dependence: &Function,
    x: &MetabolicInputs<T>,
) -> MetabolicRates<T> {
    let sm = set.use_smoothing;
    let strength = if set.strength_scales_mass { x.strength } else { 1.0 };
    let mass = p.muscle_mass(x.max_isometric_force, x.optimal_fiber_length) * strength;
    let act = x.activation * set.muscle_effort_scaling_factor;
    let exc = x.excitation * set.muscle_effort_scaling_factor;
    let (active, passive) = if set.damping_in_active_force {
        (x.active_fiber_force + x.damping_force, x.passive_fiber_force - x.damping_force)
    } else {
        (x.active_fiber_force, x.passive_fiber_force)
    };
    let f_active = active * set.muscle_effort_scaling_factor;
    let f_total = f_active + passive;
    let half_pi = std::f64::consts::FRAC_PI_2;
    let slow = (exc * half_pi).sin() * p.ratio_slow_twitch_fibers;
    let fast = (-(exc * half_pi).cos() + 1.0) * (1.0 - p.ratio_slow_twitch_fibers);
    let eps = 1e-16;
    let v = x.fiber_velocity + eps;
    let isometric_active = act * x.active_force_length_multiplier * (x.max_isometric_force * strength);

    let activation = (slow * p.activation_constant_slow_twitch + fast * p.activation_constant_fast_twitch) * mass;
    let maintenance = length_dependence.value(x.normalized_fiber_length)
        * (slow * p.maintenance_constant_slow_twitch + fast * p.maintenance_constant_fast_twitch)
        * mass;
    let alpha = if set.use_force_dependent_shortening_prop_constant {
        // Always tanh-smoothed in OpenSim when smoothing is on.
        conditional(sm, v, isometric_active * 0.16 + f_total * 0.18, f_total * 0.157, set.velocity_smoothing)
    } else {
        conditional(sm, v, f_total * 0.25, T::zero(), set.velocity_smoothing)
    };
    let mut shortening = -alpha * v;
    let work = if set.include_negative_mechanical_work {
        -f_active * x.fiber_velocity
    } else {
        conditional(sm, v, -f_active * x.fiber_velocity, T::zero(), set.velocity_smoothing)
    };
    if set.forbid_negative_total_power {
        let before = activation + maintenance + shortening + work;
        if sm {
            shortening -= conditional(true, -before, T::zero(), before, set.power_smoothing);
        } else if before.re() < 0.0 {
            shortening -= before;
        }
    }
    let mut heat = activation + maintenance + shortening;
    if set.enforce_minimum_heat_rate_per_muscle {
        let min = T::from(mass);
        heat = if sm {
            // Smoothed on the rate per kg, h/m + (1 − h/m)·step(b(1 − h/m)),
            // is the same switch on the rate in W with steepness b/m.
            let b = if set.heat_rate_floor_per_kg { set.heat_rate_smoothing / mass } else { set.heat_rate_smoothing };
            conditional(true, -heat + mass, heat, min, b)
        } else if heat.re() < mass {
            min
        } else {
            heat
        };
    }
    MetabolicRates { total: heat + work, activation, maintenance, shortening, mechanical_work: work }
}

/// Basal metabolic rate (W) of a body of `mass` kg.
pub fn basal_rate(set: &MetabolicsSettings, mass: f64) -> f64 {
    set.basal_coefficient * mass.powf(set.basal_exponent)
}
