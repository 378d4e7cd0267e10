//! How a predictive simulation is solved: IPOPT's settings, the Hessian, the
//! objective's scaling and the mesh continuation's coarse stages.

use predgait_ipopt::OptionValue;

#[derive(Debug, Clone, PartialEq)]
pub struct SolveSettings {
    pub tol: f64,
    /// IPOPT's constr_viol_tol (its default 1e-4; PredSim sets 1e-6).
    pub constr_viol_tol: Option<f64>,
    pub max_iter: i32,
    pub mu_strategy: String,
    /// Any other IPOPT option by name, set after predgait's own.
    pub options: Vec<(String, OptionValue)>,
    /// Exact Hessian of the Lagrangian (true) or IPOPT's limited-memory
    /// approximation (false, as PredSim).
    pub exact_hessian: bool,
    /// IPOPT's own log (print level 5) to DIR/ipopt.log.
    pub log: bool,
    /// With the exact Hessian, start each iteration's inertia correction
    /// from the previous one (`SolverOptions::carry_inertia_correction`).
    pub carry_inertia_correction: bool,
    /// Scale the objective as IPOPT's gradient-based scaling would scale
    /// PredSim's form of it ([`predgait_ocp::solve::predsim_objective_scaling`])
    /// instead of leaving IPOPT to scale predgait's form.
    pub predsim_objective_scaling: bool,
    /// Coarser meshes solved first, each from the previous solution (the
    /// first from the guess), the problem's mesh last from the finest.
    pub mesh_continuation: Vec<usize>,
    /// A quasi-random guess's first coarse stage is a half gait cycle
    /// ([`SolveSettings::half_cycle_stage`]), whose solution mirrored into a
    /// full cycle starts the next stage (a full-cycle problem only).
    pub quasi_random_half_cycle: bool,
    /// The coarse stages' Hessian: one for all, or one per stage (empty: as
    /// `exact_hessian`).
    pub coarse_exact_hessian: Vec<bool>,
    /// The coarse stages' tolerance (None: `tol`).
    pub coarse_tol: Option<f64>,
    /// IPOPT options of the coarse stages only, over `options`: one value
    /// for every stage, or one per stage.
    pub coarse_options: Vec<(String, Vec<OptionValue>)>,
    /// A solve whose dual infeasibility stays above `.0` for `.1`
    /// iterations in a row is stopped and reported as diverged.
    pub divergence: (f64, i32),
    /// Wall-time limit (s) of one IPOPT solve; stopped and reported as not
    /// converged when reached.
    pub time_limit: Option<f64>,
    /// When a solve run by a child process counts as stalled (one iteration
    /// that does not return) and is killed; [`crate::stall`].
    pub stall: StallRule,
}

/// A solve run by a child process is stalled when no IPOPT iteration has
/// ended for longer than max(`min_seconds`, `factor` × its longest
/// iteration so far), or, before its first iteration, for longer than
/// `startup_seconds` (model, problem and IPOPT set-up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StallRule {
    pub factor: f64,
    pub min_seconds: f64,
    pub startup_seconds: f64,
}

/// The default stall rule: factor 50, at least 120 s, 600 s to start. An
/// exact-Hessian iteration of the 100-interval 2D problem takes ~0.5 s (up
/// to ~1 s on a shared machine), a 3D one a few seconds, a limited-memory
/// one 0.05–0.1 s; iteration times within one solve vary by a factor of
/// ~10 (restoration, inertia corrections). So 50 × the longest leaves a
/// slow iteration of a healthy solve room (2D exact: 25–50 s allowed, 3D:
/// minutes), and 120 s keeps limited-memory solves, whose longest
/// iteration is well under a second, from being killed by a brief pause
/// of a loaded machine. Before the first iteration the child loads the
/// model, builds the problem (sparsity, colouring, the exact Hessian's
/// structure) and starts IPOPT: seconds for 2D, up to a minute or two for
/// the 3D models; 600 s leaves room for a machine shared with others.
pub const STALL: StallRule = StallRule { factor: 50.0, min_seconds: 120.0, startup_seconds: 600.0 };

/// The default divergence rule: inf_du above 1e10 for 100 iterations. A
/// converging PredSim-type solve has inf_du below ~1e4 after its first
/// iterations (its scaled problem); a diverging one climbs past 1e12.
pub const DIVERGENCE: (f64, i32) = (1e10, 100);

impl Default for SolveSettings {
    /// PredSim's: tol 1e-4, adaptive mu, limited-memory Hessian, one mesh.
    fn default() -> Self {
        SolveSettings {
            tol: 1e-4,
            constr_viol_tol: None,
            max_iter: 3000,
            mu_strategy: "adaptive".into(),
            options: Vec::new(),
            exact_hessian: false,
            log: false,
            carry_inertia_correction: false,
            predsim_objective_scaling: false,
            mesh_continuation: Vec::new(),
            quasi_random_half_cycle: false,
            coarse_exact_hessian: Vec::new(),
            coarse_tol: None,
            coarse_options: Vec::new(),
            divergence: DIVERGENCE,
            time_limit: None,
            stall: STALL,
        }
    }
}

impl SolveSettings {
    /// The settings of the problem's own mesh: no coarse stages.
    pub fn fine_stage(&self) -> SolveSettings {
        SolveSettings {
            mesh_continuation: Vec::new(),
            coarse_exact_hessian: Vec::new(),
            coarse_tol: None,
            coarse_options: Vec::new(),
            quasi_random_half_cycle: false,
            ..self.clone()
        }
    }

    /// The settings of a quasi-random guess's half-cycle first stage:
    /// PredSim's (IPOPT's limited-memory Hessian, its gradient-based
    /// objective scaling, no other options). From BCN_CP1's quasi-random
    /// guess this stage walks (cycle 1.12 s) where the coarse stages'
    /// options make it shuffle (cycle 0.78 s); docs/benchmarks.md. It keeps
    /// MUMPS's automatic ordering too: with SCOTCH's its iterations took a
    /// quarter of the time, but the other rounding led gait1018 to an
    /// optimum of 17,690 instead of 1722 and BCN_CP1's next stage to 319
    /// iterations instead of 102.
    pub fn half_cycle_stage(&self) -> SolveSettings {
        SolveSettings {
            exact_hessian: false,
            predsim_objective_scaling: false,
            carry_inertia_correction: false,
            options: Vec::new(),
            ..self.fine_stage()
        }
    }

    /// The settings of coarse stage `stage` (0 = the first): its Hessian,
    /// tolerance and options (its own replace those of the same name).
    pub fn coarse_stage(&self, stage: usize) -> SolveSettings {
        let exact = if self.coarse_exact_hessian.is_empty() { self.exact_hessian } else { *for_stage(&self.coarse_exact_hessian, stage) };
        let mut options: Vec<_> = self.options.iter().filter(|(k, _)| !self.coarse_options.iter().any(|(c, _)| c == k)).cloned().collect();
        options.extend(self.coarse_options.iter().map(|(k, v)| (k.clone(), for_stage(v, stage).clone())));
        SolveSettings { exact_hessian: exact, tol: self.coarse_tol.unwrap_or(self.tol), options, ..self.fine_stage() }
    }
}

/// One value for every stage, or one per stage (the count is checked where
/// the settings are read).
fn for_stage<T>(values: &[T], stage: usize) -> &T {
    if values.len() == 1 {
        &values[0]
    } else {
        &values[stage]
    }
}
