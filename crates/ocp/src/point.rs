//! The musculoskeletal dynamics at one collocation point, written once over
//! the scalar type: implicit skeletal dynamics (inverse dynamics = muscle +
//! passive + actuator + contact generalized forces), implicit muscle
//! dynamics (Hill equilibrium residual), activation-rate bounds, and the
//! per-point quantities the cost needs (metabolic rates, passive torques).
//!
//! PredSim formulation: Falisse A et al. (2019) J R Soc Interface 16:20190402.

use predgait_model::activation::ActivationDynamics;
use predgait_model::dynamics::{inverse_dynamics_subset, DynamicsData, ExternalForce};
use predgait_model::force_elements::{ActuatorKind, ForceElements};
use predgait_model::function::Function;
use predgait_model::kinematics::{forward_kinematics_subset, BodySubset, KinematicsData, Stage};
use predgait_model::math::{Scalar, Vec3};
use predgait_model::metabolics::{muscle_rates, MetabolicRates};
use predgait_model::muscle::{mtu, MtuOutputs};
use predgait_model::muscle_set::MuscleSet;
use predgait_model::muscle_surrogate::SurrogateSet;
use predgait_model::passive::SpringGeneralizedForce;
use predgait_model::Model;

/// Index layout of a point's inputs (states then controls) and outputs.
#[derive(Debug, Clone, Copy)]
pub struct PointLayout {
    pub nq: usize,
    pub nm: usize,
    /// Actuators with activation dynamics (ActivationCoordinateActuator).
    pub na: usize,
    /// Distance constraints between body points.
    pub nd: usize,
}

impl PointLayout {
    pub fn n_states(&self) -> usize {
        2 * self.nq + 2 * self.nm + self.na
    }
    pub fn n_controls(&self) -> usize {
        self.nq + 2 * self.nm + self.na
    }
    pub fn n_inputs(&self) -> usize {
        self.n_states() + self.n_controls()
    }
    // States.
    pub fn q(&self, i: usize) -> usize {
        i
    }
    pub fn qd(&self, i: usize) -> usize {
        self.nq + i
    }
    pub fn a(&self, m: usize) -> usize {
        2 * self.nq + m
    }
    pub fn ft(&self, m: usize) -> usize {
        2 * self.nq + self.nm + m
    }
    pub fn aa(&self, k: usize) -> usize {
        2 * self.nq + 2 * self.nm + k
    }
    // Controls.
    pub fn qdd(&self, i: usize) -> usize {
        self.n_states() + i
    }
    pub fn da(&self, m: usize) -> usize {
        self.n_states() + self.nq + m
    }
    pub fn dft(&self, m: usize) -> usize {
        self.n_states() + self.nq + self.nm + m
    }
    pub fn ea(&self, k: usize) -> usize {
        self.n_states() + self.nq + 2 * self.nm + k
    }
    /// Constraint outputs: dynamics (nq), Hill (nm), activation lower/upper (2 nm).
    pub fn n_constraints(&self) -> usize {
        self.nq + 3 * self.nm + self.nd
    }
    /// Cost helper outputs after the constraints: metabolic rate per muscle
    /// (nm) and passive (limit) torque per coordinate (nq).
    pub fn n_outputs(&self) -> usize {
        self.n_constraints() + self.nm + self.nq
    }
    pub fn out_dyn(&self, i: usize) -> usize {
        i
    }
    pub fn out_hill(&self, m: usize) -> usize {
        self.nq + m
    }
    pub fn out_act_lo(&self, m: usize) -> usize {
        self.nq + self.nm + m
    }
    pub fn out_act_hi(&self, m: usize) -> usize {
        self.nq + 2 * self.nm + m
    }
    /// Squared transverse-plane distance of distance constraint k.
    pub fn out_dist(&self, k: usize) -> usize {
        self.nq + 3 * self.nm + k
    }
    pub fn out_edot(&self, m: usize) -> usize {
        self.n_constraints() + m
    }
    pub fn out_tp(&self, i: usize) -> usize {
        self.n_constraints() + self.nm + i
    }
}

/// Most coordinates one muscle may span (its surrogate's inputs).
pub const MAX_SPANNED: usize = 12;

/// One muscle's outputs at a collocation point ([`PointDynamics::eval_muscle`]).
#[derive(Debug, Clone, Copy)]
pub struct MuscleOutputs<T> {
    pub hill_residual: T,
    pub activation_rate_upper: T,
    pub activation_rate_lower: T,
    pub metabolic_rate: T,
    pub tendon_force: T,
    /// Moment arms about the spanned coordinates (first `coordinate_indices.len()`).
    pub moment_arms: [T; MAX_SPANNED],
}

/// One muscle's geometry, MTU state and metabolic rates at a point
/// ([`PointDynamics::muscle_state`]).
#[derive(Debug, Clone, Copy)]
pub struct MuscleState<T> {
    /// MTU length (m) and lengthening speed (m/s).
    pub length: T,
    pub speed: T,
    /// Moment arms about the spanned coordinates (first `coordinate_indices.len()`).
    pub moment_arms: [T; MAX_SPANNED],
    pub mtu: MtuOutputs<T>,
    pub metabolic: MetabolicRates<T>,
}

/// Everything needed to evaluate the point dynamics.
pub struct PointDynamics {
    pub model: Model,
    pub muscles: MuscleSet,
    pub surrogates: SurrogateSet,
    pub forces: ForceElements,
    pub layout: PointLayout,
    /// Indices (into `forces.actuators`) of activation actuators, in state order.
    pub activation_actuators: Vec<usize>,
    /// Linear damping d (N·m·s/rad) per coordinate, τ = −d q̇ (PredSim: 0.1
    /// on every non-root coordinate, 2 on the MTP joints of Falisse et al.
    /// 2022); not in the passive-torque cost term.
    pub damping: Vec<f64>,
    /// Linear stiffness k (N·m/rad) per coordinate about q = 0, τ = −k q
    /// (PredSim's MTP spring, 25 N·m/rad in Falisse et al. 2022); not in the
    /// passive-torque cost term.
    pub stiffness: Vec<f64>,
    /// Divisor of the dynamics residuals (N·m), so IPOPT sees O(1) numbers.
    pub dynamics_scale: f64,
    /// Fiber-length dependence of maintenance heat.
    pub length_dependence: Function,
    /// Minimum/maximum distances between body points (set with
    /// [`PointDynamics::with_distance_constraints`]).
    pub distances: Vec<DistanceConstraint>,
}

/// A bound on the distance between two body points in the transverse
/// (ground x–z) plane, as PredSim's constraints that keep segments of the
/// two legs (and arms) apart: min ≤ ‖(pₐ − p_b)ₓ𝓏‖ ≤ max, imposed on the
/// squared distance (smooth).
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceConstraint {
    pub body_a: usize,
    pub point_a: [f64; 3],
    pub body_b: usize,
    pub point_b: [f64; 3],
    /// [min, max] in metres.
    pub bounds: [f64; 2],
}

impl PointDynamics {
    pub fn new(model: Model, muscles: MuscleSet, surrogates: SurrogateSet, forces: ForceElements, joint_damping: f64) -> PointDynamics {
        let activation_actuators: Vec<usize> =
            forces.actuators.iter().enumerate().filter(|(_, a)| matches!(a.kind, ActuatorKind::Activation(_))).map(|(i, _)| i).collect();
        let layout = PointLayout { nq: model.n_coordinates(), nm: model.muscles.len(), na: activation_actuators.len(), nd: 0 };
        // Joint damping on every coordinate but those of the ground joint.
        let damping = model.coordinates.iter().map(|c| if model.joints[c.joint].parent == 0 { 0.0 } else { joint_damping }).collect();
        let stiffness = vec![0.0; model.n_coordinates()];
        let dynamics_scale = (model.mass() * 9.81 * 0.1).max(1.0);
        PointDynamics {
            model,
            muscles,
            surrogates,
            forces,
            layout,
            activation_actuators,
            damping,
            stiffness,
            dynamics_scale,
            length_dependence: smooth_fiber_length_dependence(),
            distances: Vec::new(),
        }
    }

    /// The same dynamics with distance constraints as extra point outputs.
    pub fn with_distance_constraints(mut self, distances: Vec<DistanceConstraint>) -> Self {
        self.layout.nd = distances.len();
        self.distances = distances;
        self
    }

    /// The skeleton's terms whose second derivative in a coordinate of `a`
    /// and one of `b` can be nonzero, or None if no term's can. With
    /// λᵀτ = Σ_b V_b(λ)ᵀ w_b (each body's virtual power, its contact
    /// spheres' forces in w_b), a body's term depends only on the
    /// coordinates between it and ground; a distance on those of its two
    /// bodies; passive, spring–damper and actuator torques on their own
    /// coordinate.
    pub fn skeleton_part(&self, a: &[usize], b: &[usize]) -> Option<SkeletonPart> {
        let model = &self.model;
        let both = |coords: &[usize]| coords.iter().any(|c| a.contains(c)) && coords.iter().any(|c| b.contains(c));
        let term: Vec<usize> = (1..model.bodies.len()).filter(|&k| both(&model.path_coordinates(k))).collect();
        let distances: Vec<bool> = self
            .distances
            .iter()
            .map(|d| {
                let mut coords = self.model.path_coordinates(d.body_a);
                coords.extend(self.model.path_coordinates(d.body_b));
                both(&coords)
            })
            .collect();
        let coordinates: Vec<bool> = (0..self.layout.nq).map(|c| a.contains(&c) && b.contains(&c)).collect();
        if term.is_empty() && !distances.contains(&true) && !coordinates.contains(&true) {
            return None;
        }
        let kinematic: Vec<usize> =
            self.distances.iter().zip(&distances).filter(|(_, &on)| on).flat_map(|(d, _)| [d.body_a, d.body_b]).collect();
        let bodies = BodySubset::new(model, &term, &kinematic);
        let contacts = self.forces.contacts.iter().map(|c| bodies.term[c.sphere_body]).collect();
        Some(SkeletonPart { bodies, contacts, distances, coordinates })
    }

    /// Entries of ∂out/∂in that the physics makes nonzero in general, whatever
    /// the values: muscle rows on the muscle's own states/controls and the
    /// coordinates it spans; dynamics rows on the tendon forces of the
    /// muscles spanning them, on contact kinematics, passive and actuator
    /// terms; limit-torque rows on their coordinate.
    pub fn structural_pattern(&self) -> Vec<(usize, usize)> {
        let l = self.layout;
        let mut out = Vec::new();
        for m in 0..l.nm {
            let coords = &self.surrogates.muscles[m].coordinate_indices;
            for row in [l.out_hill(m), l.out_edot(m)] {
                for col in [l.a(m), l.ft(m), l.dft(m), l.da(m)] {
                    out.push((row, col));
                }
                for &c in coords {
                    out.push((row, l.q(c)));
                    out.push((row, l.qd(c)));
                }
            }
            for row in [l.out_act_lo(m), l.out_act_hi(m)] {
                out.push((row, l.a(m)));
                out.push((row, l.da(m)));
            }
            for &c in coords {
                out.push((l.out_dyn(c), l.ft(m)));
                for &c2 in coords {
                    out.push((l.out_dyn(c), l.q(c2)));
                }
            }
        }
        // Distances: the coordinates of both bodies' chains.
        for (k, d) in self.distances.iter().enumerate() {
            for c in self.model.path_coordinates(d.body_a).into_iter().chain(self.model.path_coordinates(d.body_b)) {
                out.push((l.out_dist(k), l.q(c)));
            }
        }
        // Contact: every coordinate between the sphere's body and ground.
        for ce in &self.forces.contacts {
            let chain = self.model.path_coordinates(ce.sphere_body);
            for &r in &chain {
                for &c in &chain {
                    out.push((l.out_dyn(r), l.q(c)));
                    out.push((l.out_dyn(r), l.qd(c)));
                }
            }
        }
        for p in &self.forces.passive {
            out.push((l.out_dyn(p.coordinate), l.q(p.coordinate)));
            out.push((l.out_dyn(p.coordinate), l.qd(p.coordinate)));
            out.push((l.out_tp(p.coordinate), l.q(p.coordinate)));
            out.push((l.out_tp(p.coordinate), l.qd(p.coordinate)));
        }
        for (k, &ai) in self.activation_actuators.iter().enumerate() {
            out.push((l.out_dyn(self.forces.actuators[ai].coordinate), l.aa(k)));
        }
        for i in 0..l.nq {
            out.push((l.out_dyn(i), l.qdd(i)));
            if self.damping[i] != 0.0 {
                out.push((l.out_dyn(i), l.qd(i)));
            }
            if self.stiffness[i] != 0.0 {
                out.push((l.out_dyn(i), l.q(i)));
            }
        }
        out
    }

    /// Which parts of the point function depend on a set of inputs (one
    /// color's columns): the skeleton (kinematics, contact, inverse
    /// dynamics, passive and actuator torques, distances) on q, q̇, q̈ and
    /// actuator states; muscle m on its own states and controls and the
    /// coordinates it spans.
    pub fn parts_depending_on(&self, columns: &[usize]) -> EvalMask {
        let l = self.layout;
        let mut seeded = vec![false; l.n_inputs()];
        for &j in columns {
            seeded[j] = true;
        }
        let skeleton = (0..l.nq).any(|i| seeded[l.q(i)] || seeded[l.qd(i)] || seeded[l.qdd(i)])
            || (0..l.na).any(|k| seeded[l.aa(k)] || seeded[l.ea(k)]);
        let muscles = (0..l.nm)
            .map(|m| {
                [l.a(m), l.ft(m), l.da(m), l.dft(m)].iter().any(|&j| seeded[j])
                    || self.surrogates.muscles[m].coordinate_indices.iter().any(|&c| seeded[l.q(c)] || seeded[l.qd(c)])
            })
            .collect();
        EvalMask { skeleton, muscles }
    }

    /// Evaluate all outputs at inputs `x` (see [`PointLayout`]).
    pub fn eval<T: Scalar>(&self, x: &[T], out: &mut [T], ws: &mut Workspace<T>) {
        self.eval_parts(x, out, ws, None)
    }

    /// Evaluate the parts of the point function in `mask` (all when None).
    /// Outputs of skipped parts are left at zero: exact for derivatives in
    /// directions those parts do not depend on (one color's pass), wrong
    /// as values.
    pub fn eval_parts<T: Scalar>(&self, x: &[T], out: &mut [T], ws: &mut Workspace<T>, mask: Option<&EvalMask>) {
        let l = &self.layout;
        let (nq, nm) = (l.nq, l.nm);
        let q = &x[0..nq];
        let qd = &x[nq..2 * nq];
        let skeleton = mask.map(|m| m.skeleton).unwrap_or(true);
        for v in out.iter_mut() {
            *v = T::zero();
        }
        if skeleton {
            self.eval_skeleton(x, out, ws, None);
        } else {
            ws.tau.iter_mut().for_each(|v| *v = T::zero());
        }
        let tau = &mut ws.tau;
        // Muscles.
        for m in 0..nm {
            if let Some(mask) = mask {
                if !mask.muscles[m] {
                    continue;
                }
            }
            let s = &self.surrogates.muscles[m];
            let nc = s.coordinate_indices.len();
            let (mut qm, mut qdm) = ([T::zero(); MAX_SPANNED], [T::zero(); MAX_SPANNED]);
            for (j, &c) in s.coordinate_indices.iter().enumerate() {
                qm[j] = q[c];
                qdm[j] = qd[c];
            }
            let o = self.eval_muscle(m, &qm[..nc], &qdm[..nc], [x[l.a(m)], x[l.ft(m)], x[l.da(m)], x[l.dft(m)]]);
            for (j, &c) in s.coordinate_indices.iter().enumerate() {
                tau[c] -= o.moment_arms[j] * o.tendon_force;
            }
            out[l.out_hill(m)] = o.hill_residual;
            out[l.out_act_hi(m)] = o.activation_rate_upper;
            out[l.out_act_lo(m)] = o.activation_rate_lower;
            out[l.out_edot(m)] = o.metabolic_rate;
        }
        for i in 0..nq {
            out[l.out_dyn(i)] = tau[i] / self.dynamics_scale;
        }
    }

    /// Muscle `m` at a point from the coordinates it spans (`q`, `q̇` in the
    /// order of its surrogate's `coordinate_indices`) and its own states and
    /// controls `[a, F̃ᵀ, ȧ, dF̃ᵀ/dt]`: MTU length, speed and moment arms
    /// from the surrogate, the De Groote 2016 MTU, the activation-rate
    /// bounds and the metabolic rate. Its generalized forces are
    /// `−moment_arms[j] · tendon_force` on the spanned coordinates.
    pub fn eval_muscle<T: Scalar>(&self, m: usize, q: &[T], qd: &[T], [a, ft, da, dft]: [T; 4]) -> MuscleOutputs<T> {
        let st = self.muscle_state(m, q, qd, [a, ft, dft]);
        // Activation-rate bounds of the activation model (PredSim's De
        // Groote 2009 or De Groote 2016): upper ≤ 0, lower ≥ 0.
        let ad: &ActivationDynamics = &self.muscles.activation[m];
        let (activation_rate_upper, activation_rate_lower) = ad.bound_rows(a, da);
        MuscleOutputs {
            hill_residual: st.mtu.equilibrium_residual,
            activation_rate_upper,
            activation_rate_lower,
            metabolic_rate: st.metabolic.total,
            tendon_force: st.mtu.tendon_force,
            moment_arms: st.moment_arms,
        }
    }

    /// Muscle `m`'s MTU geometry (surrogate length, lengthening speed and
    /// moment arms), De Groote 2016 MTU state and Bhargava 2004 rates at
    /// the spanned coordinates' `q`, `q̇` and its `[a, F̃ᵀ, dF̃ᵀ/dt]`.
    pub fn muscle_state<T: Scalar>(&self, m: usize, q: &[T], qd: &[T], [a, ft, dft]: [T; 3]) -> MuscleState<T> {
        let s = &self.surrogates.muscles[m];
        let nc = s.coordinate_indices.len();
        let mut moment_arms = [T::zero(); MAX_SPANNED];
        let length = s.poly.length_and_moment_arms(&q[..nc], &mut moment_arms[..nc]);
        let mut speed = T::zero();
        for j in 0..nc {
            speed -= moment_arms[j] * qd[j];
        }
        let (mtu, metabolic) = self.muscle_at_length(m, length, speed, [a, ft, dft]);
        MuscleState { length, speed, moment_arms, mtu, metabolic }
    }

    /// Muscle `m`'s De Groote 2016 MTU state and Bhargava 2004 rates at MTU
    /// length `length` and lengthening speed `speed`.
    pub fn muscle_at_length<T: Scalar>(&self, m: usize, length: T, speed: T, [a, ft, dft]: [T; 3]) -> (MtuOutputs<T>, MetabolicRates<T>) {
        let p = &self.muscles.params[m];
        let mtu = mtu(p, a, ft, dft, length, speed);
        // Metabolic rate with activation standing in for excitation, as
        // PredSim does in its cost (smooth; the excitation recovered from
        // (a, ȧ) has a kink at ȧ = 0).
        let metabolic =
            muscle_rates(&self.muscles.metabolics, &self.muscles.metabolic[m], &self.length_dependence, &mtu.metabolic_inputs(p, a, a));
        (mtu, metabolic)
    }

    /// The terms of `part` of the skeleton's outputs alone (no muscles; all
    /// other outputs zero): right for the second derivatives `part` was made
    /// for ([`PointDynamics::skeleton_part`]), not as values.
    pub fn eval_skeleton_part<T: Scalar>(&self, x: &[T], out: &mut [T], ws: &mut Workspace<T>, part: &SkeletonPart) {
        for v in out.iter_mut() {
            *v = T::zero();
        }
        self.eval_skeleton(x, out, ws, Some(part));
        for i in 0..self.layout.nq {
            out[self.layout.out_dyn(i)] = ws.tau[i] / self.dynamics_scale;
        }
    }

    /// The skeleton's part: contact, distances, inverse dynamics minus
    /// passive, damping and actuator torques, into `ws.tau` (muscles are
    /// subtracted by the caller); limit torques and distances into `out`.
    /// With `part`, only its terms (the other outputs are left as they are).
    fn eval_skeleton<T: Scalar>(&self, x: &[T], out: &mut [T], ws: &mut Workspace<T>, part: Option<&SkeletonPart>) {
        let l = &self.layout;
        let nq = l.nq;
        let q = &x[0..nq];
        let qd = &x[nq..2 * nq];
        let qdd = &x[l.qdd(0)..l.qdd(0) + nq];
        let bodies = part.map(|p| &p.bodies);
        let coordinate_on = |c: usize| part.is_none_or(|p| p.coordinates[c]);
        // Kinematics once: contact forces from them, then the Newton–Euler pass.
        forward_kinematics_subset(&self.model, q, qd, qdd, Stage::Acceleration, &mut ws.dynamics.kin, bodies);
        ws.external.clear();
        for i in 0..self.forces.contacts.len() {
            if part.is_some_and(|p| !p.contacts[i]) {
                continue;
            }
            let cf = self.forces.contact_force(i, &ws.dynamics.kin);
            ws.external.push(ExternalForce { body: self.forces.contacts[i].sphere_body, force: cf.force_on_sphere, point: cf.point });
        }
        for (k, d) in self.distances.iter().enumerate() {
            if part.is_some_and(|p| !p.distances[k]) {
                continue;
            }
            let kin = &ws.dynamics.kin;
            let pa = kin.station_position(d.body_a, &Vec3::from_f64(d.point_a));
            let pb = kin.station_position(d.body_b, &Vec3::from_f64(d.point_b));
            let (dx, dz) = (pa.0[0] - pb.0[0], pa.0[2] - pb.0[2]);
            out[l.out_dist(k)] = dx * dx + dz * dz;
        }
        let tau = &mut ws.tau;
        inverse_dynamics_subset(&self.model, &ws.external, &mut ws.dynamics, tau, bodies);
        // Passive torques: limit forces (cost) and damping.
        for v in ws.passive.iter_mut() {
            *v = T::zero();
        }
        for (i, p) in self.forces.passive.iter().enumerate() {
            if coordinate_on(p.coordinate) {
                let t = self.forces.passive_torque(i, q, qd);
                ws.passive[p.coordinate] += t;
            }
        }
        for i in 0..nq {
            if !coordinate_on(i) {
                continue;
            }
            let mut applied = ws.passive[i];
            if self.damping[i] != 0.0 || self.stiffness[i] != 0.0 {
                // τ = −k q − d q̇, OpenSim's SpringGeneralizedForce about 0.
                applied += SpringGeneralizedForce::spring_damper(self.stiffness[i], self.damping[i]).generalized_force(q[i], qd[i]);
            }
            tau[i] -= applied;
            out[l.out_tp(i)] = ws.passive[i];
        }
        // Actuators.
        let mut k_act = 0;
        for a in &self.forces.actuators {
            let t = match &a.kind {
                ActuatorKind::Activation(c) => {
                    let t = c.generalized_force(x[l.aa(k_act)]);
                    k_act += 1;
                    t
                }
                ActuatorKind::Coordinate(c) => c.generalized_force(T::zero()),
            };
            if coordinate_on(a.coordinate) {
                tau[a.coordinate] -= t;
            }
        }
    }
}

/// OpenSim's piecewise-linear fiber-length dependence of maintenance heat
/// with its kinks (l̃ = 0.5, 1, 1.5) rounded over ~±0.02 (tanh steepness
/// 50): smooth, as gradient-based optimization needs.
pub fn smooth_fiber_length_dependence() -> Function {
    Function::SmoothPiecewiseLinear { x: vec![0.0, 0.5, 1.0, 1.5, 10.0], y: vec![0.5, 0.5, 1.0, 0.0, 0.0], smoothing: 50.0 }
}

/// The terms of the skeleton's part that one block of the Hessian needs
/// ([`PointDynamics::skeleton_part`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SkeletonPart {
    pub bodies: BodySubset,
    /// Contact spheres on the term bodies.
    pub contacts: Vec<bool>,
    pub distances: Vec<bool>,
    /// Coordinates whose passive, spring–damper and actuator torques count.
    pub coordinates: Vec<bool>,
}

/// The parts of the point function one derivative pass evaluates (see
/// [`PointDynamics::parts_depending_on`]).
#[derive(Debug, Clone, PartialEq)]
pub struct EvalMask {
    pub skeleton: bool,
    pub muscles: Vec<bool>,
}

/// Reusable buffers of one evaluation (one per thread).
pub struct Workspace<T> {
    /// Kinematics for callers outside the point function (results, plots).
    pub kin: KinematicsData<T>,
    pub dynamics: DynamicsData<T>,
    pub external: Vec<ExternalForce<T>>,
    pub tau: Vec<T>,
    pub passive: Vec<T>,
}

impl<T: Scalar> Workspace<T> {
    pub fn new(model: &Model) -> Self {
        let n = model.n_coordinates();
        Workspace {
            kin: KinematicsData::new(model),
            dynamics: DynamicsData::new(model),
            external: Vec::new(),
            tau: vec![T::zero(); n],
            passive: vec![T::zero(); n],
        }
    }
}
