//! Net joint torques of a model at a static posture (zero speeds), the
//! quantity the seed's contracture and weakness rules are stated in: each
//! muscle's tendon force at muscle–tendon equilibrium (predgait's De Groote
//! 2016 MTU, [`equilibrium_tendon_force`]) times its moment arm
//! ([`muscle_geometry`]), plus the coordinate's PredSim exponential limit
//! torque (elastic part). Gravity is not included (the exam is passive, the
//! limb supported).

use crate::error::PersonalizeError;
use predgait_model::force_elements::predsim_limit_torque;
use predgait_model::muscle::{equilibrium_tendon_force, MuscleParams};
use predgait_model::passive::ExponentialLimitTorque;
use predgait_model::path::{muscle_geometry, MuscleGeometry};
use predgait_model::Model;

/// The parameters a personalization changes: per muscle (model order) the
/// De Groote parameters incl. the active-force scale, per coordinate (model
/// order) the PredSim limit torque (None when PredSim's table has none).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSet {
    pub muscles: Vec<MuscleParams>,
    pub limits: Vec<Option<ExponentialLimitTorque>>,
}

impl ParamSet {
    /// The model's own muscle parameters and PredSim's default limit torques.
    pub fn of_model(model: &Model) -> ParamSet {
        ParamSet {
            muscles: model.muscles.iter().map(MuscleParams::from_muscle).collect(),
            limits: model.coordinates.iter().map(|c| predsim_limit_torque(&c.name, 0.0)).collect(),
        }
    }
}

/// Coordinates of a posture: the named ones set (rad), all others 0.
pub fn posture_q(model: &Model, set: &[(String, f64)]) -> Result<Vec<f64>, PersonalizeError> {
    let mut q = vec![0.0; model.n_coordinates()];
    for (name, v) in set {
        let c = model
            .coordinate(name)
            .ok_or_else(|| PersonalizeError::new(model.name.clone(), name.clone(), "no such coordinate in the model"))?;
        q[c] = *v;
    }
    Ok(q)
}

/// A posture with its muscle geometry (computed once; parameters vary).
pub struct PostureGeometry {
    pub q: Vec<f64>,
    pub geometry: MuscleGeometry,
}

impl PostureGeometry {
    pub fn new(model: &Model, q: Vec<f64>) -> PostureGeometry {
        let geometry = muscle_geometry(model, &q, &vec![0.0; q.len()]);
        PostureGeometry { q, geometry }
    }

    /// Moment arm of muscle `m` about coordinate `c` (0 when not spanned).
    pub fn moment_arm(&self, m: usize, c: usize) -> f64 {
        self.geometry.moment_arms[m].iter().find(|(k, _)| *k == c).map(|(_, r)| *r).unwrap_or(0.0)
    }

    /// Equilibrium tendon force (N) of muscle `m` at activation `a`.
    pub fn tendon_force(&self, model: &Model, p: &MuscleParams, m: usize, a: f64) -> Result<f64, PersonalizeError> {
        let f = equilibrium_tendon_force(p, a, self.geometry.length[m], 0.0).ok_or_else(|| {
            PersonalizeError::new(
                model.name.clone(),
                model.muscles[m].name.clone(),
                format!("no muscle–tendon equilibrium at MTU length {:.4} m (activation {a})", self.geometry.length[m]),
            )
        })?;
        Ok(f * p.max_isometric_force)
    }

    /// Torque of the muscles `which` about coordinate `c` at activation `a`.
    pub fn muscle_torque(&self, model: &Model, params: &ParamSet, which: &[usize], c: usize, a: f64) -> Result<f64, PersonalizeError> {
        let mut t = 0.0;
        for &m in which {
            let r = self.moment_arm(m, c);
            if r != 0.0 {
                t += self.tendon_force(model, &params.muscles[m], m, a)? * r;
            }
        }
        Ok(t)
    }

    /// Net torque about coordinate `c`: all muscles at activation `a` plus the
    /// coordinate's limit torque.
    pub fn net_torque(&self, model: &Model, params: &ParamSet, c: usize, a: f64) -> Result<f64, PersonalizeError> {
        let all: Vec<usize> = (0..model.muscles.len()).collect();
        let limit = params.limits[c].map(|l| l.elastic(self.q[c])).unwrap_or(0.0);
        Ok(self.muscle_torque(model, params, &all, c, a)? + limit)
    }
}
