//! Named solve strategies: the IPOPT settings that a class of problems
//! needs, kept in code so that a SIM.toml names a strategy and holds the
//! model's physics. A config refines a strategy key by key (`[ipopt]` keys,
//! `[ipopt.options]` and `[ipopt.mesh_continuation_options]` replace the
//! strategy's value of the same name). The measurements behind each choice
//! are in docs/benchmarks.md.

use crate::solve_settings::SolveSettings;
use predgait_formats::sim_config::StrategyName;
use predgait_ipopt::OptionValue;

/// MUMPS's fill-reducing ordering in every stage of predgait's strategies
/// (but a quasi-random guess's half cycle, [`SolveSettings::half_cycle_stage`]):
/// SCOTCH's nested dissection (`mumps_pivot_order` 3). MUMPS's automatic
/// choice (7) is SCOTCH already on the 25- and 100-interval 2D stages (the
/// same solution to the last bit) and approximate minimum fill (AMF, 2;
/// again the same solution) on the 10-interval ones (2797 variables), whose
/// iterations then take about twice as long (BCN_CP1 from its IK: 11.6 s against 6.2 s for the
/// stage; docs/benchmarks.md). AMD, AMF, QAMD and PORD were slower on the
/// 100 intervals.
pub const ORDERING: (&str, i32) = ("mumps_pivot_order", 3);

fn ordering() -> (String, OptionValue) {
    (ORDERING.0.into(), OptionValue::Int(ORDERING.1))
}

/// The 2D fine stage's constraint regularization δ_c (IPOPT's
/// `jacobian_regularization_value`, added as −δ_c·I to the KKT matrix's
/// constraint block in every iteration, `perturb_always_cd`) and MUMPS's
/// pivot threshold (`mumps_pivtol`).
///
/// SCOTCH's ordering, blind to values, puts constraint rows into fronts
/// where their zero diagonal can be neither a 1 × 1 pivot nor part of a
/// 2 × 2 one, and MUMPS delays them to the parent front: BCN_CP1's
/// 100-interval stage from its IK delayed 17,000 pivots per factorization
/// and did 6.5e8 flops where the analysis estimated 3.6e8. With −δ_c on that
/// diagonal and the threshold δ_c / 10, a constraint row whose largest entry
/// in its front is at most 10 pivots on its own diagonal: 700 delayed
/// pivots, 3.7e8 flops. The step solves the KKT system with δ_c·Δλ in the
/// constraints' rows; IPOPT's optimality test is the unperturbed one.
///
/// The 3D fine stage's 1e-5 (with IPOPT's threshold 1e-6) slowed the 2D
/// fine stage near its optimum (BCN_CP1's W from GEN's solution: 200
/// iterations instead of 48; 1e-7 took 45). On the 25-interval stage the
/// same regularization led BCN_CP1's IK to another optimum (+0.44 %), so
/// the coarse stages keep IPOPT's (docs/benchmarks.md).
pub const FINE_2D_REGULARIZATION: (f64, f64) = (1e-7, 1e-8);

/// A strategy: the settings it changes from [`SolveSettings::default`].
#[derive(Debug, Clone, PartialEq)]
pub struct Strategy {
    pub name: StrategyName,
    pub exact_hessian: bool,
    pub predsim_objective_scaling: bool,
    pub carry_inertia_correction: bool,
    pub mesh_continuation: Vec<usize>,
    pub quasi_random_half_cycle: bool,
    pub coarse_exact_hessian: Vec<bool>,
    /// The problem's mesh's options (in name order, as a written
    /// settings.toml has them).
    pub options: Vec<(String, OptionValue)>,
    /// The coarse stages' options (over `options`): one value for every
    /// stage, or one per stage.
    pub coarse_options: Vec<(String, Vec<OptionValue>)>,
}

impl Strategy {
    pub fn named(name: StrategyName) -> Strategy {
        match name {
            StrategyName::Predsim => Strategy::predsim(),
            StrategyName::ThreeD => Strategy::three_d(),
            StrategyName::TwoD => Strategy::two_d(),
        }
    }

    /// PredSim's own: IPOPT's limited-memory Hessian on the problem's mesh,
    /// IPOPT's gradient-based scaling, its default options (the 2D models).
    pub fn predsim() -> Strategy {
        Strategy {
            name: StrategyName::Predsim,
            exact_hessian: false,
            predsim_objective_scaling: false,
            carry_inertia_correction: false,
            mesh_continuation: Vec::new(),
            quasi_random_half_cycle: false,
            coarse_exact_hessian: Vec::new(),
            options: Vec::new(),
            coarse_options: Vec::new(),
        }
    }

    /// The 3D models' (31 coordinates, 92 muscles): a 10-interval stage with
    /// the limited-memory Hessian from the guess, stopped once its objective
    /// settles, then the problem's mesh with predgait's exact Hessian from
    /// that solution.
    ///
    /// - The objective is scaled as IPOPT would scale PredSim's form of it
    ///   (distance and duration as variables, ~1/300 at PredSim's guesses);
    ///   predgait's form otherwise keeps tol 1e-4 that much stricter.
    /// - Each iteration's inertia correction starts from the last one that
    ///   worked (`carry_inertia_correction`).
    /// - Every stage: SCOTCH's ordering ([`ORDERING`]).
    /// - Fine stage: no MUMPS scaling; the adaptive mu falls back to its
    ///   monotone mode on IPOPT's KKT-error test; the KKT systems carry a
    ///   fixed constraint regularization −δ_c·I, δ_c = 1e-5, in every
    ///   iteration (IPOPT's `perturb_always_cd`), which spares MUMPS most of
    ///   the delayed pivots the equality constraints' zero diagonal causes.
    /// - Coarse stage: IPOPT's own regularization and filter, the probing mu
    ///   oracle (Mehrotra's affine-scaling step), 2 limited-memory updates,
    ///   and an early stop at IPOPT's "acceptable" level once the objective
    ///   changes by less than 1e-4 over 10 iterations.
    pub fn three_d() -> Strategy {
        let s = |v: &str| OptionValue::Str(v.into());
        Strategy {
            name: StrategyName::ThreeD,
            exact_hessian: true,
            predsim_objective_scaling: true,
            carry_inertia_correction: true,
            mesh_continuation: vec![10],
            quasi_random_half_cycle: false,
            coarse_exact_hessian: vec![false],
            options: vec![
                ("adaptive_mu_globalization".into(), s("kkt-error")),
                ("jacobian_regularization_exponent".into(), OptionValue::Num(0.0)),
                ("jacobian_regularization_value".into(), OptionValue::Num(1e-5)),
                ordering(),
                ("mumps_scaling".into(), OptionValue::Int(0)),
                ("perturb_always_cd".into(), s("yes")),
            ],
            coarse_options: vec![
                ("acceptable_compl_inf_tol".into(), vec![OptionValue::Num(1e-2)]),
                ("acceptable_constr_viol_tol".into(), vec![OptionValue::Num(1e-3)]),
                ("acceptable_iter".into(), vec![OptionValue::Int(10)]),
                ("acceptable_obj_change_tol".into(), vec![OptionValue::Num(1e-4)]),
                ("acceptable_tol".into(), vec![OptionValue::Num(1.0)]),
                ("adaptive_mu_globalization".into(), vec![s("obj-constr-filter")]),
                ("jacobian_regularization_exponent".into(), vec![OptionValue::Num(0.25)]),
                ("jacobian_regularization_value".into(), vec![OptionValue::Num(1e-8)]),
                ("limited_memory_max_history".into(), vec![OptionValue::Int(2)]),
                ("mu_oracle".into(), vec![s("probing")]),
                ("perturb_always_cd".into(), vec![s("no")]),
            ],
        }
    }

    /// The 2D models' (10 coordinates, 18 muscles; a full cycle on 100
    /// intervals, 31,258 variables): the 3D strategy's two kinds of stage
    /// with one more between them — 10 intervals with the limited-memory
    /// Hessian from the guess, then 25
    /// intervals with predgait's exact Hessian, then the problem's mesh from
    /// the 25-interval solution. The 25-interval stage is what saves: from
    /// the 10-interval solution the 100 intervals take 138 exact iterations,
    /// from the 25-interval one 31 (BCN_CP1 from its IK). Solving it only to
    /// tol 1e-2 leaves more to the fine mesh (gait1018: 99 iterations there
    /// instead of 41); docs/benchmarks.md.
    ///
    /// The fine stage keeps IPOPT's own filter globalization of the adaptive
    /// mu (no MUMPS scaling): with the 3D fine stage's KKT-error test and
    /// fixed −δ_c·I the 100 intervals cycled without converging from a
    /// solution of a neighbouring model (BCN_CP1's W from GEN's optimum:
    /// objective ~1330 ↔ ~1010 for 1680 iterations), and the 50 half-cycle
    /// intervals of Moco's 2D model ran 723 iterations unconverged where
    /// IPOPT's own settings converge in 72. Its KKT systems carry a fixed
    /// constraint regularization too ([`FINE_2D_REGULARIZATION`]), a
    /// hundredth of the 3D one's, with MUMPS's pivot threshold a tenth of
    /// it.
    ///
    /// The 10-interval stage from a guess from data or a solution takes
    /// IPOPT's own mu oracle, limited-memory history and acceptable level
    /// (the 25-interval stage keeps the 3D coarse stage's other options):
    /// BCN_CP1 from its IK then reaches 1697.204 instead of 1708.596, 0.36 %
    /// above the quasi-random guess's 1691.104 (docs/benchmarks.md).
    ///
    /// The 25-interval stage takes IPOPT's own mu oracle too (the quality
    /// function; from a mirrored half cycle the 3D coarse stage's probing
    /// oracle took mu to 1e-6 with the objective 6 % above its end, and the
    /// stage crept on at steps of 1e-2 to 1e-4). Over ten
    /// starts of the quasi-random guess (`scripts/bench/qr_draws.sh`, its
    /// duration × 1 + ε), every optimum was the same or lower and every
    /// 25-interval stage shorter; from BCN_CP1's IK 26 iterations instead
    /// of 44, the same optimum (docs/benchmarks.md).
    pub fn two_d() -> Strategy {
        let mut three_d = Strategy::three_d();
        // IPOPT's own values: on the 10-interval stage only (the 25-interval
        // one keeps the 3D coarse stage's), and on both coarse stages.
        let first_stage = [
            ("acceptable_compl_inf_tol", OptionValue::Num(1e-2)),
            ("acceptable_constr_viol_tol", OptionValue::Num(1e-2)),
            ("acceptable_iter", OptionValue::Int(15)),
            ("acceptable_obj_change_tol", OptionValue::Num(1e20)),
            ("acceptable_tol", OptionValue::Num(1e-6)),
            ("limited_memory_max_history", OptionValue::Int(6)),
        ];
        let every_stage = [("mu_oracle", OptionValue::Str("quality-function".into()))];
        for (k, values) in three_d.coarse_options.iter_mut() {
            if let Some((_, v)) = every_stage.iter().find(|(name, _)| name == k) {
                *values = vec![v.clone()];
            } else if let Some((_, first)) = first_stage.iter().find(|(name, _)| name == k) {
                values.insert(0, first.clone());
            }
        }
        // The coarse stages keep IPOPT's default pivot threshold for MUMPS
        // (in name order, as the other options).
        let coarse = &mut three_d.coarse_options;
        let at = coarse.iter().position(|(k, _)| k.as_str() > "mumps_pivtol").unwrap_or(coarse.len());
        coarse.insert(at, ("mumps_pivtol".into(), vec![OptionValue::Num(1e-6)]));
        Strategy {
            name: StrategyName::TwoD,
            mesh_continuation: vec![10, 25],
            quasi_random_half_cycle: true,
            coarse_exact_hessian: vec![false, true],
            options: vec![
                ("jacobian_regularization_exponent".into(), OptionValue::Num(0.0)),
                ("jacobian_regularization_value".into(), OptionValue::Num(FINE_2D_REGULARIZATION.0)),
                ordering(),
                ("mumps_pivtol".into(), OptionValue::Num(FINE_2D_REGULARIZATION.1)),
                ("mumps_scaling".into(), OptionValue::Int(0)),
                ("perturb_always_cd".into(), OptionValue::Str("yes".into())),
            ],
            ..three_d
        }
    }

    /// Set this strategy's values on `ip`.
    pub fn apply(&self, ip: &mut SolveSettings) {
        ip.exact_hessian = self.exact_hessian;
        ip.predsim_objective_scaling = self.predsim_objective_scaling;
        ip.carry_inertia_correction = self.carry_inertia_correction;
        ip.mesh_continuation = self.mesh_continuation.clone();
        ip.quasi_random_half_cycle = self.quasi_random_half_cycle;
        ip.coarse_exact_hessian = self.coarse_exact_hessian.clone();
        ip.options = self.options.clone();
        ip.coarse_options = self.coarse_options.clone();
    }
}
