//! All muscles of a model as De Groote MTUs with activation dynamics and
//! metabolics: parameters gathered once, evaluated at a state.

use crate::activation::ActivationDynamics;
use crate::function::Function;
use crate::metabolics::{fiber_length_dependence, muscle_rates, MetabolicRates, MetabolicsSettings, MuscleMetabolicParams};
use crate::model::Model;
use crate::muscle::{mtu, MtuOutputs, MuscleParams};

/// Muscle parameters of a model (one entry per `model.muscles`).
#[derive(Debug, Clone)]
pub struct MuscleSet {
    pub params: Vec<MuscleParams>,
    pub activation: Vec<ActivationDynamics>,
    pub metabolic: Vec<MuscleMetabolicParams>,
    pub metabolics: MetabolicsSettings,
    /// Activation and normalized tendon force of OpenSim's default state.
    pub default_activation: Vec<f64>,
    pub default_normalized_tendon_force: Vec<f64>,
    length_dependence: Function,
}

/// One muscle evaluated at one instant.
#[derive(Debug, Clone, Copy)]
pub struct MuscleEvaluation {
    pub mtu: MtuOutputs<f64>,
    pub metabolic: MetabolicRates<f64>,
    pub activation_derivative: f64,
}

impl MuscleSet {
    /// OpenSim's conversion of every muscle to a De Groote muscle, with
    /// OpenSim's default metabolic parameters (smoothing on).
    pub fn new(model: &Model) -> MuscleSet {
        let params: Vec<MuscleParams> = model.muscles.iter().map(MuscleParams::from_muscle).collect();
        let activation = model
            .muscles
            .iter()
            .map(|m| ActivationDynamics {
                activation_time_constant: m.spec.activation_time_constant,
                deactivation_time_constant: m.spec.deactivation_time_constant,
                smoothing: m.spec.activation_dynamics_smoothing.unwrap_or(0.1),
                model: crate::activation::ActivationModel::DeGroote2016,
            })
            .collect();
        MuscleSet {
            params,
            activation,
            metabolic: vec![MuscleMetabolicParams::default(); model.muscles.len()],
            metabolics: MetabolicsSettings::default(),
            default_activation: model.muscles.iter().map(|m| m.spec.default_activation).collect(),
            default_normalized_tendon_force: model.muscles.iter().map(|m| m.spec.default_normalized_tendon_force.unwrap_or(0.5)).collect(),
            length_dependence: fiber_length_dependence(),
        }
    }

    /// Evaluate muscle `k` (f64; the generic pieces are in `muscle`, `activation`, `metabolics`).
    pub fn evaluate(
        &self,
        k: usize,
        a: f64,
        norm_tendon_force: f64,
        norm_tendon_force_dot: f64,
        excitation: f64,
        mtu_length: f64,
        mtu_speed: f64,
    ) -> MuscleEvaluation {
        let p = &self.params[k];
        let out = mtu(p, a, norm_tendon_force, norm_tendon_force_dot, mtu_length, mtu_speed);
        let inputs = out.metabolic_inputs(p, excitation, a);
        MuscleEvaluation {
            mtu: out,
            metabolic: muscle_rates(&self.metabolics, &self.metabolic[k], &self.length_dependence, &inputs),
            activation_derivative: self.activation[k].derivative(excitation, a),
        }
    }
}
