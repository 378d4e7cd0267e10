//! Direct collocation of the gait-cycle problem (Radau IIA, 3 points per
//! interval): variable layout, bounds and scaling, constraints, cost, and
//! their exact sparse derivatives.
//!
//! Variables: states X at the 3N + 1 state points (mesh points and
//! collocation points; the last collocation point of an interval is the next
//! interval's start), controls U at the 3N collocation points, and the final
//! time t_f. IPOPT sees them divided by per-variable scales.
//!
//! Constraints, per collocation point: skeletal dynamics, Hill equilibrium,
//! activation-rate bounds (from the point function) and the collocation
//! defects `Σᵣ C[r][j] Xᵣ − h f(Xⱼ, Uⱼ) = 0`; then full-cycle periodicity of
//! every state but the forward pelvis translation, and the average speed
//! (x_N − x_0) = v t_f.
//!
//! Cost (seed eq. 1): (1/d) ∫ L dt with d = v t_f; with the Radau
//! quadrature (h = t_f/N) this is Σ_k Σ_j B_j L(X_kj, U_kj) / (v N).

mod hessian;

use crate::collocation::Radau3;
use crate::point::{PointDynamics, PointLayout, Workspace};
use crate::sparsity::PointSparsity;
use num_dual::Dual64;
use rayon::prelude::*;

/// Scale of ȧ in the cost (PredSim's).
pub const ACTIVATION_RATE_SCALE: f64 = 100.0;
/// Scale of dF̃ᵀ/dt in the cost and its bound ± this (PredSim's
/// getScaleFactor.m `scaling.dFTtilde = 100` with getBounds.m's scaled
/// bounds ±1).
pub const TENDON_FORCE_RATE_SCALE: f64 = 100.0;

/// Weights of the cost terms (PredSim's names).
#[derive(Debug, Clone, PartialEq)]
pub struct CostWeights {
    /// w₁ on the metabolic energy rate term (see [`CostWeights::metabolic_term`]).
    pub metabolic: f64,
    pub metabolic_exponent: i32,
    /// PredSim's form Σₘ Ėₘ^exponent / (n_muscles · body mass) (true), or
    /// (Σₘ Ėₘ / body mass)^exponent (false).
    pub metabolic_per_muscle: bool,
    /// w₂ on Σ a² / n_muscles.
    pub activation: f64,
    /// w₃ on Σ q̈² / n over the coordinates outside the arms (PredSim's
    /// `J_not_arms_dof`); the arms' q̈ are weighted by `slack` instead.
    pub joint_acceleration: f64,
    /// w₄ on Σ T_p² / n over the coordinates with passive elements (limit
    /// torques, damping excluded; PredSim's `J_lim_torq`).
    pub passive_torque: f64,
    /// On Σ e_act² / n_actuators.
    pub actuator_excitation: f64,
    /// On (Σ ȧ² + Σ dF̃ᵀ/dt²) / n_muscles, and on the arms' Σ q̈² / n_arm
    /// (PredSim's `J_arms_dof`).
    pub slack: f64,
    /// Subject scale factors s₁ (on the metabolic term) and s₄ (on the
    /// passive-torque term), seed eq. 2–3; 1 for the generic model.
    pub s1: f64,
    pub s4: f64,
}

impl CostWeights {
    /// The metabolic integrand s₁ w₁ J_E(Ė) and its derivative with respect
    /// to each muscle's rate Ėₘ (written into `d`). PredSim (Falisse et al.
    /// 2019) uses J_E = Σₘ Ėₘ^p / (n_m M); the alternative is (Σₘ Ėₘ / M)^p.
    pub fn metabolic_term(&self, edot: &[f64], body_mass: f64, d: &mut [f64]) -> f64 {
        let p = self.metabolic_exponent;
        let w = self.s1 * self.metabolic;
        let pw = |v: f64, e: i32| if e == 0 { 1.0 } else { v.powi(e) };
        if self.metabolic_per_muscle {
            let k = w / (edot.len().max(1) as f64 * body_mass);
            for (dm, &e) in d.iter_mut().zip(edot) {
                *dm = k * p as f64 * pw(e, p - 1);
            }
            k * edot.iter().map(|&e| pw(e, p)).sum::<f64>()
        } else {
            let total: f64 = edot.iter().sum::<f64>() / body_mass;
            let de = if p == 0 { 0.0 } else { w * p as f64 * pw(total, p - 1) / body_mass };
            d.iter_mut().for_each(|v| *v = de);
            w * pw(total, p)
        }
    }
}

impl Default for CostWeights {
    /// PredSim's default weights (as in the BCN_CP1 run).
    fn default() -> Self {
        CostWeights {
            metabolic: 500.0,
            metabolic_exponent: 2,
            metabolic_per_muscle: true,
            activation: 2000.0,
            joint_acceleration: 50000.0,
            passive_torque: 1000.0,
            actuator_excitation: 1e6,
            slack: 0.001,
            s1: 1.0,
            s4: 1.0,
        }
    }
}

/// Problem settings the transcription needs.
#[derive(Debug, Clone)]
pub struct TranscriptionSettings {
    pub mesh_intervals: usize,
    pub speed: f64,
    pub weights: CostWeights,
    /// Index of the forward pelvis translation (excluded from periodicity).
    pub forward_coordinate: usize,
    /// End state in terms of the start state (full cycle: identity; half
    /// cycle: left/right mirrored).
    pub periodicity: Periodicity,
    /// Coordinates of the arms (PredSim: the joints from `acromial` on),
    /// whose accelerations the cost weights as slack controls.
    pub arm_coordinates: Vec<usize>,
}

/// Periodicity of the states: `x_end[i] = sign_i · x_start[source_i]`. For a
/// full gait cycle the identity; for a half cycle with left/right symmetry
/// (PredSim's `HalfGaitCycle`) `_r` and `_l` states swap and the
/// out-of-plane pelvis/trunk coordinates change sign.
#[derive(Debug, Clone, PartialEq)]
pub struct Periodicity {
    pub half_cycle: bool,
    /// Per state component: (source component, sign).
    pub map: Vec<(usize, f64)>,
}

impl Periodicity {
    pub fn full_cycle(n_states: usize) -> Self {
        Periodicity { half_cycle: false, map: (0..n_states).map(|i| (i, 1.0)).collect() }
    }
}

/// Lower/upper bounds of one point's states and controls.
#[derive(Debug, Clone)]
pub struct PointBounds {
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

/// The transcribed problem.
pub struct GaitNlp {
    pub dynamics: PointDynamics,
    pub settings: TranscriptionSettings,
    pub radau: Radau3,
    pub sparsity: PointSparsity,
    pub layout: PointLayout,
    /// Bounds of states (first n_states) and controls (rest) at every point.
    pub point_bounds: PointBounds,
    pub final_time_bounds: [f64; 2],
    /// Scale of every variable (x = y · scale).
    pub scale: Vec<f64>,
    /// Initial guess (unscaled).
    pub guess: Vec<f64>,
    jac_rows: Vec<usize>,
    jac_cols: Vec<usize>,
    /// The point where `point_out` (values) and, if `jac_valid`,
    /// `point_jac` were evaluated.
    cache_x: Vec<f64>,
    cache_valid: bool,
    jac_valid: bool,
    /// Per color of the point Jacobian, the parts its pass evaluates.
    masks: Vec<crate::point::EvalMask>,
    point_out: Vec<Vec<f64>>,
    point_jac: Vec<Vec<f64>>,
    /// Seconds spent evaluating (point functions and assembly).
    pub eval_seconds: f64,
    /// Pelvis height of the initial guess (sets its bounds).
    pub pelvis_height: Option<f64>,
    /// Exact-Hessian pattern ([`GaitNlp::enable_exact_hessian`]).
    hessian: Option<hessian::HessianPattern>,
    /// Per coordinate: an arm coordinate ([`TranscriptionSettings::arm_coordinates`]).
    is_arm: Vec<bool>,
    /// Per coordinate: has a passive element (its T_p enters the cost).
    has_passive: Vec<bool>,
    /// How many coordinates are arm coordinates and have passive elements.
    n_arm: usize,
    n_passive: usize,
}

impl GaitNlp {
    pub fn new(
        dynamics: PointDynamics,
        settings: TranscriptionSettings,
        point_bounds: PointBounds,
        final_time_bounds: [f64; 2],
        guess: Vec<f64>,
    ) -> GaitNlp {
        let layout = dynamics.layout;
        let n_in = layout.n_inputs();
        // Sparsity of the point function at a few points inside the bounds.
        let samples: Vec<Vec<f64>> = [0.3, 0.55, 0.8]
            .iter()
            .map(|&t| {
                (0..n_in).map(|i| point_bounds.lo[i] + (point_bounds.hi[i] - point_bounds.lo[i]) * ((t + 0.137 * i as f64) % 1.0)).collect()
            })
            .collect();
        let mut ws = Workspace::<Dual64>::new(&dynamics.model);
        let known = dynamics.structural_pattern();
        let sparsity = PointSparsity::detect(n_in, layout.n_outputs(), &samples, &known, |x, out| dynamics.eval(x, out, &mut ws));
        let n_colloc = 3 * settings.mesh_intervals;
        let mut nlp = GaitNlp {
            dynamics,
            settings,
            radau: Radau3::new(),
            sparsity,
            layout,
            point_bounds,
            final_time_bounds,
            scale: Vec::new(),
            guess,
            jac_rows: Vec::new(),
            jac_cols: Vec::new(),
            cache_x: Vec::new(),
            cache_valid: false,
            jac_valid: false,
            masks: Vec::new(),
            point_out: vec![vec![0.0; layout.n_outputs()]; n_colloc],
            point_jac: Vec::new(),
            eval_seconds: 0.0,
            pelvis_height: None,
            hessian: None,
            is_arm: Vec::new(),
            has_passive: Vec::new(),
            n_arm: 0,
            n_passive: 0,
        };
        let nq = layout.nq;
        nlp.is_arm = (0..nq).map(|i| nlp.settings.arm_coordinates.contains(&i)).collect();
        nlp.has_passive = (0..nq).map(|i| nlp.dynamics.forces.passive.iter().any(|p| p.coordinate == i)).collect();
        nlp.n_arm = nlp.is_arm.iter().filter(|&&a| a).count();
        nlp.n_passive = nlp.has_passive.iter().filter(|&&p| p).count();
        nlp.use_part_masks(true);
        let nnz = nlp.sparsity.nonzeros.len();
        nlp.point_jac = vec![vec![0.0; nnz]; n_colloc];
        nlp.scale = nlp.variable_scales();
        nlp.build_jacobian_structure();
        nlp
    }

    // ---- layout ----
    pub fn n_state_points(&self) -> usize {
        3 * self.settings.mesh_intervals + 1
    }
    pub fn n_collocation(&self) -> usize {
        3 * self.settings.mesh_intervals
    }
    /// Global index of state component `i` at state point `p`.
    pub fn state(&self, p: usize, i: usize) -> usize {
        p * self.layout.n_states() + i
    }
    /// Global index of control component `i` at collocation point `c`.
    pub fn control(&self, c: usize, i: usize) -> usize {
        // ȧ and actuator excitations are constant over a mesh interval (as in
        // PredSim): the interval's first collocation point holds them.
        let c = if self.per_interval_control(i) { c - c % 3 } else { c };
        self.n_state_points() * self.layout.n_states() + c * self.layout.n_controls() + i
    }

    /// Controls held constant over each mesh interval: ȧ and actuator excitations.
    pub fn per_interval_control(&self, i: usize) -> bool {
        let l = &self.layout;
        let ns = l.n_states();
        let (da0, ea0) = (l.da(0) - ns, l.ea(0) - ns);
        (i >= da0 && i < da0 + l.nm) || (i >= ea0 && i < ea0 + l.na)
    }

    /// Variables not used by the formulation (the unused slots of
    /// per-interval controls): fixed at 0.
    fn is_unused(&self, var: usize) -> bool {
        let base = self.n_state_points() * self.layout.n_states();
        let nu = self.layout.n_controls();
        if var < base || var >= base + self.n_collocation() * nu {
            return false;
        }
        let (c, i) = ((var - base) / nu, (var - base) % nu);
        c % 3 != 0 && self.per_interval_control(i)
    }
    pub fn final_time(&self) -> usize {
        self.n_variables() - 1
    }
    pub fn n_variables(&self) -> usize {
        self.n_state_points() * self.layout.n_states() + self.n_collocation() * self.layout.n_controls() + 1
    }
    /// Global variable of point input `j` at collocation point `c` (state point c + 1).
    fn input_var(&self, c: usize, j: usize) -> usize {
        let ns = self.layout.n_states();
        if j < ns {
            self.state(c + 1, j)
        } else {
            self.control(c, j - ns)
        }
    }
    pub fn n_constraints(&self) -> usize {
        let l = &self.layout;
        self.n_collocation() * (l.n_constraints() + l.n_states()) + (l.n_states() - 1) + 1
    }
    fn row_point(&self, c: usize) -> usize {
        c * (self.layout.n_constraints() + self.layout.n_states())
    }
    fn row_defect(&self, c: usize) -> usize {
        self.row_point(c) + self.layout.n_constraints()
    }
    fn row_periodic(&self) -> usize {
        self.n_collocation() * (self.layout.n_constraints() + self.layout.n_states())
    }

    fn variable_scales(&self) -> Vec<f64> {
        let ns = self.layout.n_states();
        let n_in = self.layout.n_inputs();
        let s: Vec<f64> = (0..n_in).map(|i| self.point_bounds.lo[i].abs().max(self.point_bounds.hi[i].abs()).clamp(1e-3, 1e3)).collect();
        let mut out = vec![1.0; self.n_variables()];
        for p in 0..self.n_state_points() {
            for i in 0..ns {
                out[self.state(p, i)] = s[i];
            }
        }
        for c in 0..self.n_collocation() {
            for i in 0..self.layout.n_controls() {
                out[self.control(c, i)] = s[ns + i];
            }
        }
        let tf = self.final_time();
        out[tf] = self.final_time_bounds[1].abs().max(1e-3);
        out
    }

    /// Variable bounds (unscaled).
    pub fn variable_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let ns = self.layout.n_states();
        let n = self.n_variables();
        let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
        for p in 0..self.n_state_points() {
            for i in 0..ns {
                lo[self.state(p, i)] = self.point_bounds.lo[i];
                hi[self.state(p, i)] = self.point_bounds.hi[i];
            }
        }
        for c in 0..self.n_collocation() {
            for i in 0..self.layout.n_controls() {
                lo[self.control(c, i)] = self.point_bounds.lo[ns + i];
                hi[self.control(c, i)] = self.point_bounds.hi[ns + i];
            }
        }
        for v in 0..n {
            if self.is_unused(v) {
                lo[v] = 0.0;
                hi[v] = 0.0;
            }
        }
        // The cycle starts at forward position 0 (removes the translation
        // invariance of the problem, as PredSim does).
        let fx0 = self.state(0, self.layout.q(self.settings.forward_coordinate));
        lo[fx0] = 0.0;
        hi[fx0] = 0.0;
        let tf = self.final_time();
        lo[tf] = self.final_time_bounds[0];
        hi[tf] = self.final_time_bounds[1];
        (lo, hi)
    }

    /// Constraint bounds.
    pub fn constraint_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let m = self.n_constraints();
        let (mut lo, mut hi) = (vec![0.0; m], vec![0.0; m]);
        let l = self.layout;
        // A locked coordinate's lock supplies whatever torque it needs: no
        // dynamics equation for it.
        let locked: Vec<usize> = (0..l.nq).filter(|&i| self.dynamics.model.coordinates[i].locked).collect();
        for c in 0..self.n_collocation() {
            let r = self.row_point(c);
            for &i in &locked {
                lo[r + l.out_dyn(i)] = f64::NEG_INFINITY;
                hi[r + l.out_dyn(i)] = f64::INFINITY;
            }
            for (k, d) in self.dynamics.distances.iter().enumerate() {
                lo[r + l.out_dist(k)] = d.bounds[0] * d.bounds[0];
                hi[r + l.out_dist(k)] = d.bounds[1] * d.bounds[1];
            }
            for k in 0..l.nm {
                lo[r + l.out_act_lo(k)] = 0.0;
                hi[r + l.out_act_lo(k)] = f64::INFINITY;
                lo[r + l.out_act_hi(k)] = f64::NEG_INFINITY;
                hi[r + l.out_act_hi(k)] = 0.0;
            }
        }
        (lo, hi)
    }

    fn build_jacobian_structure(&mut self) {
        let (mut rows, mut cols) = (Vec::new(), Vec::new());
        let l = self.layout;
        let ns = l.n_states();
        let nc = l.n_constraints();
        let tf = self.final_time();
        for c in 0..self.n_collocation() {
            let r0 = self.row_point(c);
            for &(r, j) in &self.sparsity.nonzeros {
                if r < nc {
                    rows.push(r0 + r);
                    cols.push(self.input_var(c, j));
                }
            }
            // Defects of interval k = c / 3 (collocation point c % 3 + 1);
            // an activation actuator's decay term on its own state is merged
            // into the C[j][j] entry at assembly.
            let k = c / 3;
            let d0 = self.row_defect(c);
            for i in 0..ns {
                for rr in 0..4 {
                    rows.push(d0 + i);
                    cols.push(self.state(3 * k + rr, i));
                }
                // −h ∂f/∂(·) entries (not duplicating the C entries above).
                let (var, _) = self.defect_rhs_variable(c, i);
                rows.push(d0 + i);
                cols.push(var);
                rows.push(d0 + i);
                cols.push(tf);
            }
        }
        let rp = self.row_periodic();
        let mut row = rp;
        for i in 0..ns {
            if i == l.q(self.settings.forward_coordinate) {
                continue;
            }
            rows.push(row);
            cols.push(self.state(self.n_state_points() - 1, i));
            rows.push(row);
            cols.push(self.state(0, self.settings.periodicity.map[i].0));
            row += 1;
        }
        let fx = l.q(self.settings.forward_coordinate);
        rows.extend([row, row, row]);
        cols.extend([self.state(self.n_state_points() - 1, fx), self.state(0, fx), tf]);
        self.jac_rows = rows;
        self.jac_cols = cols;
    }

    /// The variable that f_i (right-hand side of state i's ODE) depends on
    /// linearly, and the coefficient of h in the defect.
    fn defect_rhs_variable(&self, c: usize, i: usize) -> (usize, f64) {
        let l = self.layout;
        let (nq, nm) = (l.nq, l.nm);
        let state_point = c + 1;
        if i < nq {
            (self.state(state_point, l.qd(i)), 1.0)
        } else if i < 2 * nq {
            (self.control(c, i - nq), 1.0)
        } else if i < 2 * nq + nm {
            (self.control(c, nq + (i - 2 * nq)), 1.0)
        } else if i < 2 * nq + 2 * nm {
            (self.control(c, nq + nm + (i - 2 * nq - nm)), 1.0)
        } else {
            let k = i - 2 * nq - 2 * nm;
            (self.control(c, nq + 2 * nm + k), 1.0 / self.actuator_time_constant(k))
        }
    }

    fn defect_rhs_extra(&self, _c: usize, i: usize) -> Option<f64> {
        let l = self.layout;
        (i >= 2 * l.nq + 2 * l.nm).then(|| 1.0 / self.actuator_time_constant(i - 2 * l.nq - 2 * l.nm))
    }

    /// Time constant τ (s) of activation actuator k (state order).
    pub fn actuator_time_constant(&self, k: usize) -> f64 {
        let a = &self.dynamics.forces.actuators[self.dynamics.activation_actuators[k]];
        match &a.kind {
            predgait_model::force_elements::ActuatorKind::Activation(x) => x.activation_time_constant,
            _ => unreachable!("activation actuators only"),
        }
    }

    /// Divisor of every constraint row for IPOPT: collocation defects and
    /// periodicity in units of their state's scale, the rest as they are
    /// (dynamics residuals are already divided by `dynamics_scale`).
    pub fn constraint_scales(&self) -> Vec<f64> {
        let l = self.layout;
        let ns = l.n_states();
        let mut s = vec![1.0; self.n_constraints()];
        for c in 0..self.n_collocation() {
            let d0 = self.row_defect(c);
            for i in 0..ns {
                s[d0 + i] = self.scale[self.state(0, i)];
            }
        }
        let mut row = self.row_periodic();
        for i in 0..ns {
            if i == l.q(self.settings.forward_coordinate) {
                continue;
            }
            s[row] = self.scale[self.state(0, i)];
            row += 1;
        }
        s
    }

    /// What constraint row `r` is, for diagnostics (e.g. "collocation point
    /// 12: Hill equilibrium of soleus_r").
    pub fn describe_row(&self, r: usize) -> String {
        let l = self.layout;
        let model = &self.dynamics.model;
        let per = l.n_constraints() + l.n_states();
        if r >= self.row_periodic() {
            let k = r - self.row_periodic();
            // Periodicity rows skip the forward translation's position.
            let fx = l.q(self.settings.forward_coordinate);
            let state = if k < fx { k } else { k + 1 };
            return if k + 1 == l.n_states() { "average speed".into() } else { format!("periodicity of {}", self.input_name(state)) };
        }
        let (c, k) = (r / per, r % per);
        let what = if k < l.out_hill(0) {
            format!("skeletal dynamics of {}", model.coordinates[k - l.out_dyn(0)].name)
        } else if k < l.out_act_lo(0) {
            format!("Hill equilibrium of {}", model.muscles[k - l.out_hill(0)].name)
        } else if k < l.out_act_hi(0) {
            format!("activation-rate lower bound of {}", model.muscles[k - l.out_act_lo(0)].name)
        } else if k < l.out_dist(0) {
            format!("activation-rate upper bound of {}", model.muscles[k - l.out_act_hi(0)].name)
        } else if k < l.n_constraints() {
            let d = &self.dynamics.distances[k - l.out_dist(0)];
            format!("distance between {} and {}", model.bodies[d.body_a].name, model.bodies[d.body_b].name)
        } else {
            format!("collocation defect of {}", self.input_name(k - l.n_constraints()))
        };
        format!("collocation point {c}: {what}")
    }

    /// Name of point input i (states, then controls), by the layout's offsets.
    fn input_name(&self, i: usize) -> String {
        let l = self.layout;
        let model = &self.dynamics.model;
        if i < l.qd(0) {
            format!("q {}", model.coordinates[i - l.q(0)].name)
        } else if i < l.a(0) {
            format!("qdot {}", model.coordinates[i - l.qd(0)].name)
        } else if i < l.ft(0) {
            format!("a {}", model.muscles[i - l.a(0)].name)
        } else if i < l.aa(0) {
            format!("FT {}", model.muscles[i - l.ft(0)].name)
        } else if i < l.qdd(0) {
            format!("actuator activation {}", i - l.aa(0))
        } else if i < l.da(0) {
            format!("qddot {}", model.coordinates[i - l.qdd(0)].name)
        } else if i < l.dft(0) {
            format!("da/dt {}", model.muscles[i - l.da(0)].name)
        } else if i < l.ea(0) {
            format!("dFT/dt {}", model.muscles[i - l.dft(0)].name)
        } else {
            format!("actuator excitation {}", i - l.ea(0))
        }
    }

    /// What variable `v` is, for diagnostics.
    pub fn describe_variable(&self, v: usize) -> String {
        let l = self.layout;
        if v == self.final_time() {
            return "final time".into();
        }
        let base = self.n_state_points() * l.n_states();
        if v < base {
            format!("state point {}: {}", v / l.n_states(), self.input_name(v % l.n_states()))
        } else {
            let c = (v - base) / l.n_controls();
            format!("collocation point {c}: {}", self.input_name(l.n_states() + (v - base) % l.n_controls()))
        }
    }

    /// Jacobian sparsity (row, col) pairs.
    pub fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.jac_rows.iter().copied().zip(self.jac_cols.iter().copied()).collect()
    }

    /// Point inputs of collocation point `c` from the (unscaled) variables.
    fn point_inputs(&self, x: &[f64], c: usize, buf: &mut Vec<f64>) {
        buf.clear();
        for j in 0..self.layout.n_inputs() {
            buf.push(x[self.input_var(c, j)]);
        }
    }

    /// Evaluate the point functions at unscaled x (cached; a trial point of
    /// IPOPT's line search needs values only).
    fn update(&mut self, x: &[f64]) {
        if self.cache_valid && self.cache_x == x {
            return;
        }
        let t0 = std::time::Instant::now();
        // Collocation points are independent: evaluate them in parallel,
        // each thread with its own workspace (deterministic: every point's
        // result depends only on its inputs).
        let inputs = self.all_point_inputs(x);
        let dynamics = &self.dynamics;
        self.point_out
            .par_iter_mut()
            .zip(inputs.par_iter())
            .for_each_init(|| Workspace::<f64>::new(&dynamics.model), |ws, (out, inp)| dynamics.eval(inp, out, ws));
        self.cache_x = x.to_vec();
        self.cache_valid = true;
        self.jac_valid = false;
        self.eval_seconds += t0.elapsed().as_secs_f64();
    }

    /// Values and point Jacobians at unscaled x (cached): one dual pass per
    /// color, each evaluating only the parts that depend on its columns.
    fn update_jacobian(&mut self, x: &[f64]) {
        self.update(x);
        if self.jac_valid {
            return;
        }
        let t0 = std::time::Instant::now();
        let inputs = self.all_point_inputs(x);
        let dynamics = &self.dynamics;
        let sparsity = &self.sparsity;
        let masks = &self.masks;
        self.point_jac.par_iter_mut().zip(inputs.par_iter()).for_each_init(
            || Workspace::<Dual64>::new(&dynamics.model),
            |ws, (jac, inp)| sparsity.jacobian(inp, jac, |c, xd, od| dynamics.eval_parts(xd, od, ws, Some(&masks[c]))),
        );
        self.jac_valid = true;
        self.eval_seconds += t0.elapsed().as_secs_f64();
    }

    /// Evaluate only the parts of the point function each color reaches
    /// (true, the default) or every part in every pass (false: the
    /// baseline for benchmarks; same values).
    pub fn use_part_masks(&mut self, on: bool) {
        let n = self.sparsity.n_colors;
        self.masks = if on {
            (0..n).map(|c| self.dynamics.parts_depending_on(&self.sparsity.columns_of_color(c))).collect()
        } else {
            (0..n).map(|_| crate::point::EvalMask { skeleton: true, muscles: vec![true; self.layout.nm] }).collect()
        };
        self.jac_valid = false;
    }

    fn all_point_inputs(&self, x: &[f64]) -> Vec<Vec<f64>> {
        (0..self.n_collocation())
            .map(|c| {
                let mut inp = Vec::new();
                self.point_inputs(x, c, &mut inp);
                inp
            })
            .collect()
    }

    /// Scale of coordinate i's acceleration in the cost: its bound.
    pub fn acceleration_scale(&self, i: usize) -> f64 {
        let j = self.layout.qdd(i);
        self.point_bounds.hi[j].abs().max(self.point_bounds.lo[j].abs()).max(1e-6)
    }

    /// Weight of coordinate i's squared scaled acceleration (q̈ᵢ/sᵢ)² in the
    /// cost integrand. PredSim (OCP_formulation.m): w₃ / n_non-arm outside
    /// the arms, w_slack / n_arm for the arms' coordinates.
    pub fn acceleration_weight(&self, i: usize) -> f64 {
        let w = &self.settings.weights;
        if self.is_arm[i] {
            w.slack / self.n_arm as f64
        } else {
            w.joint_acceleration / (self.layout.nq - self.n_arm) as f64
        }
    }

    /// Whether coordinate i belongs to the arms ([`TranscriptionSettings::arm_coordinates`]).
    pub fn is_arm_coordinate(&self, i: usize) -> bool {
        self.is_arm[i]
    }

    /// Weight of coordinate i's squared passive torque T_pᵢ² in the cost
    /// integrand: s₄ w₄ / n over the coordinates with passive elements
    /// (PredSim's `J_lim_torq` over its limit-torque coordinates), 0 for
    /// the others.
    pub fn passive_torque_weight(&self, i: usize) -> f64 {
        let w = &self.settings.weights;
        if !self.has_passive[i] {
            return 0.0;
        }
        w.s4 * w.passive_torque / self.n_passive as f64
    }

    /// Cost integrand L and its gradient w.r.t. the point inputs.
    fn integrand(&self, c: usize, x: &[f64], grad: Option<&mut [f64]>) -> f64 {
        let l = self.layout;
        let w = &self.settings.weights;
        let out = &self.point_out[c];
        let mass = self.dynamics.model.mass();
        let (nm, na) = (l.nm as f64, l.na.max(1) as f64);
        let edot = &out[l.out_edot(0)..l.out_edot(0) + l.nm];
        let mut de = vec![0.0; l.nm];
        let mut v = w.metabolic_term(edot, mass, &mut de);
        let input = |j: usize| x[self.input_var(c, j)];
        let mut dl = vec![0.0; l.n_inputs()];
        // Direct terms.
        // PredSim's convention: accelerations and slack controls enter the
        // cost divided by their scales (q̈ by its bound, ȧ by 100, dF̃ᵀ/dt by 10).
        let (sa, sf) = (ACTIVATION_RATE_SCALE, TENDON_FORCE_RATE_SCALE);
        for m in 0..l.nm {
            let (a, da, dft) = (input(l.a(m)), input(l.da(m)), input(l.dft(m)));
            v += w.activation * a * a / nm + w.slack * ((da / sa).powi(2) + (dft / sf).powi(2)) / nm;
            dl[l.a(m)] += 2.0 * w.activation * a / nm;
            dl[l.da(m)] += 2.0 * w.slack * da / (sa * sa) / nm;
            dl[l.dft(m)] += 2.0 * w.slack * dft / (sf * sf) / nm;
        }
        for i in 0..l.nq {
            let sq = self.acceleration_scale(i);
            let qdd = input(l.qdd(i)) / sq;
            let wq = self.acceleration_weight(i);
            v += wq * qdd * qdd;
            dl[l.qdd(i)] += 2.0 * wq * qdd / sq;
            let tp = out[l.out_tp(i)];
            v += self.passive_torque_weight(i) * tp * tp;
        }
        for k in 0..l.na {
            let e = input(l.ea(k));
            v += w.actuator_excitation * e * e / na;
            dl[l.ea(k)] += 2.0 * w.actuator_excitation * e / na;
        }
        if let Some(g) = grad {
            // Chain rule through the point outputs (metabolic rates, limit torques).
            for (k, &(r, j)) in self.sparsity.nonzeros.iter().enumerate() {
                let jv = self.point_jac[c][k];
                if r >= l.out_edot(0) && r < l.out_edot(0) + l.nm {
                    dl[j] += de[r - l.out_edot(0)] * jv;
                } else if r >= l.out_tp(0) && r < l.out_tp(0) + l.nq {
                    let tp = out[r];
                    dl[j] += 2.0 * self.passive_torque_weight(r - l.out_tp(0)) * tp * jv;
                }
            }
            g[..dl.len()].copy_from_slice(&dl);
        }
        v
    }

    // ---- NLP functions on unscaled x ----
    pub fn objective(&mut self, x: &[f64]) -> f64 {
        self.update(x);
        let scale = 1.0 / (self.settings.speed * self.settings.mesh_intervals as f64);
        (0..self.n_collocation()).map(|c| self.radau.b[c % 3] * self.integrand(c, x, None)).sum::<f64>() * scale
    }

    pub fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        self.update_jacobian(x);
        for v in g.iter_mut() {
            *v = 0.0;
        }
        let scale = 1.0 / (self.settings.speed * self.settings.mesh_intervals as f64);
        let mut dl = vec![0.0; self.layout.n_inputs()];
        for c in 0..self.n_collocation() {
            self.integrand(c, x, Some(&mut dl));
            let b = self.radau.b[c % 3] * scale;
            for (j, d) in dl.iter().enumerate() {
                g[self.input_var(c, j)] += b * d;
            }
        }
    }

    /// Right-hand side f_i of state i's ODE at collocation point c.
    fn rhs(&self, x: &[f64], c: usize, i: usize) -> f64 {
        let (var, coef) = self.defect_rhs_variable(c, i);
        match self.defect_rhs_extra(c, i) {
            Some(decay) => coef * x[var] - decay * x[self.state(c + 1, i)],
            None => coef * x[var],
        }
    }

    pub fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        self.update(x);
        let l = self.layout;
        let (ns, nc) = (l.n_states(), l.n_constraints());
        let n = self.settings.mesh_intervals as f64;
        let h = x[self.final_time()] / n;
        for c in 0..self.n_collocation() {
            let r0 = self.row_point(c);
            g[r0..r0 + nc].copy_from_slice(&self.point_out[c][..nc]);
            let (k, j) = (c / 3, c % 3 + 1);
            let d0 = self.row_defect(c);
            for i in 0..ns {
                let mut d = 0.0;
                for rr in 0..4 {
                    d += self.radau.c[rr][j] * x[self.state(3 * k + rr, i)];
                }
                g[d0 + i] = d - h * self.rhs(x, c, i);
            }
        }
        let last = self.n_state_points() - 1;
        let mut row = self.row_periodic();
        for i in 0..ns {
            if i == l.q(self.settings.forward_coordinate) {
                continue;
            }
            let (src, sign) = self.settings.periodicity.map[i];
            g[row] = x[self.state(last, i)] - sign * x[self.state(0, src)];
            row += 1;
        }
        let fx = l.q(self.settings.forward_coordinate);
        g[row] = x[self.state(last, fx)] - x[self.state(0, fx)] - self.settings.speed * x[self.final_time()];
    }

    pub fn jacobian_values(&mut self, x: &[f64], vals: &mut [f64]) {
        self.update_jacobian(x);
        let l = self.layout;
        let (ns, nc) = (l.n_states(), l.n_constraints());
        let n = self.settings.mesh_intervals as f64;
        let h = x[self.final_time()] / n;
        let mut k_out = 0;
        for c in 0..self.n_collocation() {
            for (k, &(r, _)) in self.sparsity.nonzeros.iter().enumerate() {
                if r < nc {
                    vals[k_out] = self.point_jac[c][k];
                    k_out += 1;
                }
            }
            let j = c % 3 + 1;
            for i in 0..ns {
                for rr in 0..4 {
                    let mut v = self.radau.c[rr][j];
                    if rr == j {
                        if let Some(decay) = self.defect_rhs_extra(c, i) {
                            v += h * decay;
                        }
                    }
                    vals[k_out] = v;
                    k_out += 1;
                }
                let (_, coef) = self.defect_rhs_variable(c, i);
                vals[k_out] = -h * coef;
                k_out += 1;
                vals[k_out] = -self.rhs(x, c, i) / n;
                k_out += 1;
            }
        }
        for i in 0..ns {
            if i == l.q(self.settings.forward_coordinate) {
                continue;
            }
            vals[k_out] = 1.0;
            vals[k_out + 1] = -self.settings.periodicity.map[i].1;
            k_out += 2;
        }
        vals[k_out] = 1.0;
        vals[k_out + 1] = -1.0;
        vals[k_out + 2] = -self.settings.speed;
        debug_assert_eq!(k_out + 3, vals.len());
    }
}
