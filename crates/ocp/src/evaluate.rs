//! The problem at a given trajectory, without optimizing: predgait's
//! objective and its terms at someone else's solution (PredSim's), the
//! constraint violations there, and what predgait's model computes at each
//! mesh point (MTU geometry and state, Bhargava 2004 heat and work rates,
//! joint torques, ground reaction forces).
//!
//! A trajectory is given at the mesh points only, as PredSim and predgait
//! export them; the cost integrates over the Radau collocation points
//! inside each interval (seed eq. 1, Σ_k Σ_j B_j L(X_kj, U_kj) h / d). The
//! values there are rebuilt per interval [t_k, t_k+1] (h = T/N, τ ∈ [0, 1]):
//! - a: linear, a_k + ȧ_k h τ, exact where ȧ is constant over the interval
//!   (PredSim's control vA, predgait's ȧ);
//! - q̇: the cubic through q̇_k and q̇_k+1 whose slope at t_k+1 is q̈_k+1 and
//!   whose integral over the interval is q_k+1 − q_k. With q̈ a control at
//!   the collocation points (PredSim's A, predgait's q̈) and q̈_k+1 the value
//!   at the interval's last collocation point (t_k+1), this is the
//!   collocation polynomial itself: exact. q̈ at the collocation points is
//!   its derivative, and q = q_k + h ∫ P₂, P₂ the quadratic through q̇ at the
//!   three collocation points (the collocation conditions of q);
//! - F̃ᵀ: the cubic Hermite polynomial through F̃ᵀ_k, F̃ᵀ_k+1 with slopes
//!   dF̃ᵀ/dt at both ends (not exact: the export lacks one condition per
//!   interval); dF̃ᵀ/dt at the collocation points is its derivative;
//! - actuator activations: Hermite with the slopes of their dynamics
//!   (e_k − a)/τ at both ends; excitations constant over the interval.
//!
//! Where the source's controls live at collocation points (PredSim's q̈ and
//! dF̃ᵀ/dt), this is an approximation of its values there; the size of its
//! effect shows in the collocation defects reported beside the cost.

use crate::point::{PointDynamics, Workspace};
use crate::transcription::GaitNlp;
use predgait_model::kinematics::{forward_kinematics, Stage};
use predgait_model::passive::SpringGeneralizedForce;
use serde::Serialize;
use std::collections::BTreeMap;

/// One full gait cycle at the problem's N mesh points t_k = k T / N,
/// k = 0..N−1; its end is its start by periodicity (the forward
/// translation advanced by speed · T). Coordinates and muscles in the
/// model's order, activation actuators in the problem's state order.
#[derive(Debug, Clone, Default)]
pub struct MeshTrajectory {
    /// Cycle duration T (s).
    pub duration: f64,
    /// `q[k][i]` (rad, m), q̇, q̈ at t_k.
    pub q: Vec<Vec<f64>>,
    pub qd: Vec<Vec<f64>>,
    pub qdd: Vec<Vec<f64>>,
    /// Activation at t_k and ȧ over interval k.
    pub a: Vec<Vec<f64>>,
    pub da: Vec<Vec<f64>>,
    /// Normalized tendon force F̃ᵀ and dF̃ᵀ/dt at t_k.
    pub ft: Vec<Vec<f64>>,
    pub dft: Vec<Vec<f64>>,
    /// Actuator activation at t_k and excitation over interval k.
    pub aa: Vec<Vec<f64>>,
    pub ea: Vec<Vec<f64>>,
}

impl MeshTrajectory {
    fn check(&self, nlp: &GaitNlp) -> Result<(), String> {
        let l = nlp.layout;
        let n = nlp.settings.mesh_intervals;
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(format!("cycle duration {} s is not positive", self.duration));
        }
        let fields: [(&str, &Vec<Vec<f64>>, usize); 9] = [
            ("q", &self.q, l.nq),
            ("qdot", &self.qd, l.nq),
            ("qdotdot", &self.qdd, l.nq),
            ("a", &self.a, l.nm),
            ("da/dt", &self.da, l.nm),
            ("FTtilde", &self.ft, l.nm),
            ("dFTtilde/dt", &self.dft, l.nm),
            ("actuator activation", &self.aa, l.na),
            ("actuator excitation", &self.ea, l.na),
        ];
        for (name, v, width) in fields {
            if v.len() != n {
                return Err(format!("{name}: {} mesh points, but the problem has {n} mesh intervals", v.len()));
            }
            if let Some((k, row)) = v.iter().enumerate().find(|(_, r)| r.len() != width) {
                return Err(format!("{name}: mesh point {k} has {} values for {width}", row.len()));
            }
            if let Some(k) = v.iter().position(|r| r.iter().any(|x| !x.is_finite())) {
                return Err(format!("{name}: mesh point {k} has a value that is not finite"));
            }
        }
        Ok(())
    }

    /// Mesh point k + 1 of interval k's end (k = N − 1: the cycle's start,
    /// the forward translation advanced by speed · T).
    fn next_q(&self, nlp: &GaitNlp, k: usize) -> Vec<f64> {
        let n = self.q.len();
        let mut q = self.q[(k + 1) % n].clone();
        if k + 1 == n {
            q[nlp.settings.forward_coordinate] += nlp.settings.speed * self.duration;
        }
        q
    }
}

/// Cubic Hermite basis on τ ∈ [0, 1]: value and d/dτ of
/// p0 h00 + m0 h10 + p1 h01 + m1 h11 (m: slopes per unit τ).
fn hermite(p0: f64, p1: f64, m0: f64, m1: f64, t: f64) -> (f64, f64) {
    let (t2, t3) = (t * t, t * t * t);
    let v = p0 * (2.0 * t3 - 3.0 * t2 + 1.0) + m0 * (t3 - 2.0 * t2 + t) + p1 * (-2.0 * t3 + 3.0 * t2) + m1 * (t3 - t2);
    let d = p0 * (6.0 * t2 - 6.0 * t) + m0 * (3.0 * t2 - 4.0 * t + 1.0) + p1 * (-6.0 * t2 + 6.0 * t) + m1 * (3.0 * t2 - 2.0 * t);
    (v, d)
}

/// q̇ over one interval, p(τ) = c₀ + c₁τ + c₂τ² + c₃τ³, from p(0) = v₀,
/// p(1) = v₁, p'(1) = s₁ and ∫₀¹ p = m: c₃ = 12(m − v₀) − 8(v₁ − v₀) + 2s₁,
/// c₁ = 2(v₁ − v₀) − s₁ + c₃, c₂ = s₁ − (v₁ − v₀) − 2c₃.
struct VelocityPolynomial {
    c: [f64; 4],
}

impl VelocityPolynomial {
    fn new(v0: f64, v1: f64, s1: f64, mean: f64) -> Self {
        let d = v1 - v0;
        let c3 = 12.0 * (mean - v0) - 8.0 * d + 2.0 * s1;
        VelocityPolynomial { c: [v0, 2.0 * d - s1 + c3, s1 - d - 2.0 * c3, c3] }
    }
    fn value(&self, t: f64) -> f64 {
        self.c[0] + t * (self.c[1] + t * (self.c[2] + t * self.c[3]))
    }
    fn slope(&self, t: f64) -> f64 {
        self.c[1] + t * (2.0 * self.c[2] + t * 3.0 * self.c[3])
    }
    /// ∫₀^τ P₂, P₂ the quadratic through p at the collocation points τ₁..τ₃.
    fn collocated_integral(&self, tau: &[f64; 4], t: f64) -> f64 {
        let (x, y) = ([tau[1], tau[2], tau[3]], [self.value(tau[1]), self.value(tau[2]), self.value(tau[3])]);
        // Lagrange basis ℓᵢ(s) = Π (s − xⱼ)/(xᵢ − xⱼ), integrated term by term.
        (0..3)
            .map(|i| {
                let (a, b) = (x[(i + 1) % 3], x[(i + 2) % 3]);
                let integral = t * t * t / 3.0 - (a + b) * t * t / 2.0 + a * b * t;
                y[i] * integral / ((x[i] - a) * (x[i] - b))
            })
            .sum()
    }
}

/// The problem's variable vector (unscaled) for a trajectory given at the
/// mesh points, rebuilt at the collocation points as the module says.
pub fn collocation_vector(nlp: &GaitNlp, tr: &MeshTrajectory) -> Result<Vec<f64>, String> {
    if nlp.settings.periodicity.half_cycle {
        return Err("a trajectory given at mesh points is evaluated on a full-cycle problem (gait_cycle = \"full\")".into());
    }
    tr.check(nlp)?;
    let l = nlp.layout;
    let n = nlp.settings.mesh_intervals;
    let h = tr.duration / n as f64;
    let mut x = vec![0.0; nlp.n_variables()];
    for k in 0..n {
        let k1 = (k + 1) % n;
        let q1 = tr.next_q(nlp, k);
        for (j, &tau) in nlp.radau.tau.iter().enumerate() {
            // j = 3 is the next interval's start (the same values).
            let p = 3 * k + j;
            for i in 0..l.nq {
                let v = VelocityPolynomial::new(tr.qd[k][i], tr.qd[k1][i], h * tr.qdd[k1][i], (q1[i] - tr.q[k][i]) / h);
                x[nlp.state(p, l.q(i))] = tr.q[k][i] + h * v.collocated_integral(&nlp.radau.tau, tau);
                x[nlp.state(p, l.qd(i))] = v.value(tau);
                if j > 0 {
                    x[nlp.control(p - 1, i)] = v.slope(tau) / h;
                }
            }
            for m in 0..l.nm {
                let (ft, dft) = hermite(tr.ft[k][m], tr.ft[k1][m], h * tr.dft[k][m], h * tr.dft[k1][m], tau);
                x[nlp.state(p, l.a(m))] = if j == 3 { tr.a[k1][m] } else { tr.a[k][m] + tr.da[k][m] * h * tau };
                x[nlp.state(p, l.ft(m))] = ft;
                if j > 0 {
                    x[nlp.control(p - 1, l.da(m) - l.n_states())] = tr.da[k][m];
                    x[nlp.control(p - 1, l.dft(m) - l.n_states())] = dft / h;
                }
            }
            for a in 0..l.na {
                let time_constant = nlp.actuator_time_constant(a);
                let e = tr.ea[k][a];
                let slope = |act: f64| h * (e - act) / time_constant;
                let (act, _) = hermite(tr.aa[k][a], tr.aa[k1][a], slope(tr.aa[k][a]), slope(tr.aa[k1][a]), tau);
                x[nlp.state(p, l.aa(a))] = act;
                if j > 0 {
                    x[nlp.control(p - 1, l.ea(a) - l.n_states())] = e;
                }
            }
        }
    }
    let tf = nlp.final_time();
    x[tf] = tr.duration;
    Ok(x)
}

/// One muscle at one mesh point.
#[derive(Debug, Clone, Serialize)]
pub struct MusclePoint {
    /// MTU length (m) and lengthening speed (m/s) from the geometry surrogate.
    pub mtu_length: f64,
    pub mtu_speed: f64,
    pub fiber_length: f64,
    pub normalized_fiber_length: f64,
    /// m/s, negative when shortening.
    pub fiber_velocity: f64,
    pub normalized_fiber_velocity: f64,
    pub tendon_length: f64,
    /// N.
    pub tendon_force: f64,
    pub active_fiber_force: f64,
    /// Elastic plus damping (OpenSim's convention).
    pub passive_fiber_force: f64,
    pub damping_force: f64,
    /// Bhargava 2004 rates (W): total = heat (activation + maintenance +
    /// shortening, floored) + work.
    pub metabolic_rate: f64,
    pub activation_heat: f64,
    pub maintenance_heat: f64,
    pub shortening_heat: f64,
    pub mechanical_work: f64,
}

/// Generalized forces on one coordinate at one mesh point (N·m or N).
#[derive(Debug, Clone, Serialize)]
pub struct CoordinateTorques {
    /// Σ of the muscles' moment arm × tendon force.
    pub muscles: f64,
    /// Limit torques (the cost's passive torques).
    pub limit: f64,
    /// Linear spring and damping −k q − d q̇.
    pub spring_damper: f64,
    pub actuators: f64,
    /// Inverse dynamics: the generalized force the motion needs with the
    /// contact forces applied (mass matrix, Coriolis, gravity).
    pub inverse_dynamics: f64,
}

/// The model at one mesh point, from that point's own values.
#[derive(Debug, Clone, Serialize)]
pub struct MeshPointReport {
    pub time: f64,
    pub muscles: Vec<MusclePoint>,
    pub coordinates: Vec<CoordinateTorques>,
    /// Ground reaction force on each foot (r, l) in ground, [x, y, z] (N).
    pub ground_reaction: [[f64; 3]; 2],
}

/// A violated constraint row.
#[derive(Debug, Clone, Serialize)]
pub struct Violation {
    pub row: String,
    /// By how much the row leaves its bounds, in IPOPT's (scaled) units.
    pub amount: f64,
}

/// The problem evaluated at a trajectory.
#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    pub objective: f64,
    pub cost_terms: BTreeMap<String, f64>,
    /// Largest violation per kind of constraint row (skeletal dynamics,
    /// Hill equilibrium, collocation defect of q, …), scaled units.
    pub largest_violation_by_kind: BTreeMap<String, f64>,
    /// The most violated rows.
    pub worst_rows: Vec<Violation>,
    /// Largest violation of the variable bounds per variable (state or
    /// control, e.g. "q pelvis_ty", "qddot knee_angle_r"), in its units; only
    /// variables out of bounds are listed.
    pub bound_violations: BTreeMap<String, f64>,
    pub mesh_points: Vec<MeshPointReport>,
}

/// The mesh points of a solution vector (unscaled): states at t_k; q̈ and
/// dF̃ᵀ/dt of the collocation point ending at t_k (the first takes the
/// last's, by periodicity); ȧ and excitations of interval k.
pub fn mesh_trajectory_of(nlp: &GaitNlp, x: &[f64]) -> MeshTrajectory {
    let l = nlp.layout;
    let n = nlp.settings.mesh_intervals;
    let ns = l.n_states();
    let mut tr = MeshTrajectory { duration: x[nlp.final_time()], ..Default::default() };
    for k in 0..n {
        let p = 3 * k;
        let end = if k == 0 { nlp.n_collocation() - 1 } else { p - 1 };
        let state = |i: usize| x[nlp.state(p, i)];
        tr.q.push((0..l.nq).map(|i| state(l.q(i))).collect());
        tr.qd.push((0..l.nq).map(|i| state(l.qd(i))).collect());
        tr.a.push((0..l.nm).map(|m| state(l.a(m))).collect());
        tr.ft.push((0..l.nm).map(|m| state(l.ft(m))).collect());
        tr.aa.push((0..l.na).map(|a| state(l.aa(a))).collect());
        tr.qdd.push((0..l.nq).map(|i| x[nlp.control(end, l.qdd(i) - ns)]).collect());
        tr.dft.push((0..l.nm).map(|m| x[nlp.control(end, l.dft(m) - ns)]).collect());
        tr.da.push((0..l.nm).map(|m| x[nlp.control(p, l.da(m) - ns)]).collect());
        tr.ea.push((0..l.na).map(|a| x[nlp.control(p, l.ea(a) - ns)]).collect());
    }
    tr
}

/// Objective, terms, constraint violations and per-point physics at `tr`
/// (rebuilt at the collocation points, [`collocation_vector`]).
pub fn evaluate(nlp: &mut GaitNlp, tr: &MeshTrajectory) -> Result<Evaluation, String> {
    let x = collocation_vector(nlp, tr)?;
    Ok(evaluate_at(nlp, &x, tr))
}

/// The same at a full variable vector `x` (unscaled), with the per-point
/// physics at `mesh` (its mesh points, [`mesh_trajectory_of`]).
pub fn evaluate_at(nlp: &mut GaitNlp, x: &[f64], mesh: &MeshTrajectory) -> Evaluation {
    let tr = mesh;
    let x = x.to_vec();
    let objective = nlp.objective(&x);
    let cost_terms = crate::results::cost_terms(nlp, &x);
    let mut g = vec![0.0; nlp.n_constraints()];
    nlp.constraints(&x, &mut g);
    let (lo, hi) = nlp.constraint_bounds();
    let scales = nlp.constraint_scales();
    let mut rows: Vec<Violation> = Vec::new();
    let mut by_kind: BTreeMap<String, f64> = BTreeMap::new();
    for r in 0..g.len() {
        let v = (lo[r] - g[r]).max(g[r] - hi[r]).max(0.0) / scales[r];
        let row = nlp.describe_row(r);
        let kind = row_kind(&row, nlp);
        let e = by_kind.entry(kind).or_insert(0.0);
        *e = e.max(v);
        if v > 0.0 {
            rows.push(Violation { row, amount: v });
        }
    }
    rows.sort_by(|a, b| b.amount.total_cmp(&a.amount));
    rows.truncate(10);
    let (xl, xu) = nlp.variable_bounds();
    let mut bound_violations: BTreeMap<String, f64> = BTreeMap::new();
    for v in 0..x.len() {
        let amount = (xl[v] - x[v]).max(x[v] - xu[v]);
        if amount > 0.0 {
            let what = nlp.describe_variable(v);
            let name = what.split_once(": ").map_or(what.as_str(), |(_, n)| n).to_string();
            let e = bound_violations.entry(name).or_insert(0.0);
            *e = e.max(amount);
        }
    }
    let h = tr.duration / nlp.settings.mesh_intervals as f64;
    let mesh_points = (0..tr.q.len()).map(|k| mesh_point(&nlp.dynamics, tr, k, k as f64 * h)).collect();
    Evaluation { objective, cost_terms, largest_violation_by_kind: by_kind, worst_rows: rows, bound_violations, mesh_points }
}

/// A row's kind: its description without the point and the muscle or
/// coordinate ("Hill equilibrium", "collocation defect of FT", …).
fn row_kind(row: &str, nlp: &GaitNlp) -> String {
    let what = row.split_once(": ").map_or(row, |(_, w)| w);
    let model = &nlp.dynamics.model;
    let mut kind = what.to_string();
    for name in model.muscles.iter().map(|m| &m.name).chain(model.coordinates.iter().map(|c| &c.name)) {
        if let Some(stripped) = what.strip_suffix(name.as_str()) {
            kind = stripped.trim_end().to_string();
            break;
        }
    }
    if let Some(rest) = kind.strip_prefix("periodicity of ") {
        kind = format!("periodicity of {}", rest.split_whitespace().next().unwrap_or(rest));
    }
    kind
}

/// The model at mesh point k from that point's values (its controls: q̈_k,
/// ȧ_k, dF̃ᵀ/dt_k, e_k).
fn mesh_point(d: &PointDynamics, tr: &MeshTrajectory, k: usize, time: f64) -> MeshPointReport {
    let model = &d.model;
    let (q, qd, qdd) = (&tr.q[k], &tr.qd[k], &tr.qdd[k]);
    let mut muscles = Vec::with_capacity(model.muscles.len());
    let mut muscle_torque = vec![0.0; model.n_coordinates()];
    for m in 0..model.muscles.len() {
        let s = &d.surrogates.muscles[m];
        let qm: Vec<f64> = s.coordinate_indices.iter().map(|&c| q[c]).collect();
        let qdm: Vec<f64> = s.coordinate_indices.iter().map(|&c| qd[c]).collect();
        let st = d.muscle_state(m, &qm, &qdm, [tr.a[k][m], tr.ft[k][m], tr.dft[k][m]]);
        for (j, &c) in s.coordinate_indices.iter().enumerate() {
            muscle_torque[c] += st.moment_arms[j] * st.mtu.tendon_force;
        }
        let (o, r) = (&st.mtu, &st.metabolic);
        muscles.push(MusclePoint {
            mtu_length: st.length,
            mtu_speed: st.speed,
            fiber_length: o.fiber_length,
            normalized_fiber_length: o.normalized_fiber_length,
            fiber_velocity: o.fiber_velocity,
            normalized_fiber_velocity: o.normalized_fiber_velocity,
            tendon_length: o.tendon_length,
            tendon_force: o.tendon_force,
            active_fiber_force: o.active_fiber_force,
            passive_fiber_force: o.passive_fiber_force,
            damping_force: o.damping_force,
            metabolic_rate: r.total,
            activation_heat: r.activation,
            maintenance_heat: r.maintenance,
            shortening_heat: r.shortening,
            mechanical_work: r.mechanical_work,
        });
    }
    // The skeleton's residual τ_ID − τ_applied from the point function, with
    // the muscles left out (zero tendon forces): τ_ID = residual + applied.
    let l = d.layout;
    let mut inp = vec![0.0; l.n_inputs()];
    for i in 0..l.nq {
        inp[l.q(i)] = q[i];
        inp[l.qd(i)] = qd[i];
        inp[l.qdd(i)] = qdd[i];
    }
    for a in 0..l.na {
        inp[l.aa(a)] = tr.aa[k][a];
        inp[l.ea(a)] = tr.ea[k][a];
    }
    let mut out = vec![0.0; l.n_outputs()];
    let mut ws = Workspace::<f64>::new(model);
    let mask = crate::point::EvalMask { skeleton: true, muscles: vec![false; l.nm] };
    d.eval_parts(&inp, &mut out, &mut ws, Some(&mask));
    let mut actuators = vec![0.0; l.nq];
    let mut k_act = 0;
    for a in &d.forces.actuators {
        actuators[a.coordinate] += match &a.kind {
            predgait_model::force_elements::ActuatorKind::Activation(c) => {
                let t = c.generalized_force(tr.aa[k][k_act]);
                k_act += 1;
                t
            }
            predgait_model::force_elements::ActuatorKind::Coordinate(c) => c.generalized_force(0.0),
        };
    }
    let coordinates = (0..l.nq)
        .map(|i| {
            let limit = out[l.out_tp(i)];
            let spring_damper = SpringGeneralizedForce::spring_damper(d.stiffness[i], d.damping[i]).generalized_force(q[i], qd[i]);
            let residual = out[l.out_dyn(i)] * d.dynamics_scale;
            CoordinateTorques {
                muscles: muscle_torque[i],
                limit,
                spring_damper,
                actuators: actuators[i],
                inverse_dynamics: residual + limit + spring_damper + actuators[i],
            }
        })
        .collect();
    forward_kinematics(model, q, qd, &[], Stage::Velocity, &mut ws.kin);
    let mut ground_reaction = [[0.0; 3]; 2];
    for (i, ce) in d.forces.contacts.iter().enumerate() {
        let f = d.forces.contact_force(i, &ws.kin).force_on_sphere;
        let side = usize::from(model.bodies[ce.sphere_body].name.ends_with("_l"));
        for (axis, g) in ground_reaction[side].iter_mut().enumerate() {
            *g += f[axis];
        }
    }
    MeshPointReport { time, muscles, coordinates, ground_reaction }
}

#[cfg(test)]
mod tests {
    use super::hermite;

    #[test]
    fn velocity_polynomial_meets_its_conditions() {
        // p(τ) = 1 + 2τ − τ² + 4τ³: p(0) = 1, p(1) = 6, p'(1) = 12, ∫ = 1 + 1 − 1/3 + 1 = 8/3.
        let v = super::VelocityPolynomial::new(1.0, 6.0, 12.0, 8.0 / 3.0);
        for t in [0.0, 0.2, 0.7, 1.0] {
            assert!((v.value(t) - (1.0 + 2.0 * t - t * t + 4.0 * t * t * t)).abs() < 1e-12);
            assert!((v.slope(t) - (2.0 - 2.0 * t + 12.0 * t * t)).abs() < 1e-12);
        }
        // The integral of the collocated quadratic at τ = 1 is ∫ p (Radau is
        // exact for cubics).
        let r = crate::collocation::Radau3::new();
        assert!((v.collocated_integral(&r.tau, 1.0) - 8.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn hermite_reproduces_cubics() {
        // p(τ) = τ³ − τ + 2: p(0) = 2, p(1) = 2, p'(0) = −1, p'(1) = 2.
        for t in [0.0, 0.155, 0.645, 1.0, 0.3] {
            let (v, d) = hermite(2.0, 2.0, -1.0, 2.0, t);
            assert!((v - (t * t * t - t + 2.0)).abs() < 1e-14);
            assert!((d - (3.0 * t * t - 1.0)).abs() < 1e-14);
        }
    }
}
