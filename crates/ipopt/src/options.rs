//! Solver options passed to IPOPT.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Value of an IPOPT option (string, number or integer option).
#[derive(Debug, Clone, PartialEq)]
pub enum OptionValue {
    Str(String),
    Num(f64),
    Int(i32),
}

impl From<&str> for OptionValue {
    fn from(v: &str) -> Self {
        OptionValue::Str(v.to_owned())
    }
}
impl From<String> for OptionValue {
    fn from(v: String) -> Self {
        OptionValue::Str(v)
    }
}
impl From<f64> for OptionValue {
    fn from(v: f64) -> Self {
        OptionValue::Num(v)
    }
}
impl From<i32> for OptionValue {
    fn from(v: i32) -> Self {
        OptionValue::Int(v)
    }
}
impl From<bool> for OptionValue {
    /// IPOPT's yes/no string options.
    fn from(v: bool) -> Self {
        OptionValue::Str(if v { "yes" } else { "no" }.to_owned())
    }
}

impl std::fmt::Display for OptionValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OptionValue::Str(s) => f.write_str(s),
            OptionValue::Num(v) => write!(f, "{v:e}"),
            OptionValue::Int(v) => write!(f, "{v}"),
        }
    }
}

/// IPOPT's own log written to a file (`OpenIpoptOutputFile`), independent of `print_level`.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputFile {
    pub path: PathBuf,
    /// Verbosity of the file (0–12; 5 is IPOPT's usual iteration table).
    pub print_level: i32,
}

/// User scaling (`SetIpoptProblemScaling`); enables `nlp_scaling_method user-scaling`
/// unless `extra` sets `nlp_scaling_method` itself.
#[derive(Debug, Clone, PartialEq)]
pub struct Scaling {
    /// Factor for the objective (negative = maximise).
    pub objective: f64,
    /// Per-variable factors (length n), or `None` for no x scaling.
    pub x: Option<Vec<f64>>,
    /// Per-constraint factors (length m), or `None` for no g scaling.
    pub g: Option<Vec<f64>>,
}

/// Initial multipliers for a warm start; sets `warm_start_init_point yes`.
#[derive(Debug, Clone, PartialEq)]
pub struct WarmStart {
    /// Constraint multipliers (length m), e.g. [`crate::SolveResult::lambda`] of a previous solve.
    pub lambda: Vec<f64>,
    /// Lower-bound multipliers (length n).
    pub z_lower: Vec<f64>,
    /// Upper-bound multipliers (length n).
    pub z_upper: Vec<f64>,
}

/// Options for [`crate::solve`]. Named fields are set first, then `extra` in order
/// (so `extra` can override anything, e.g. `hessian_approximation`).
#[derive(Debug, Clone)]
pub struct SolverOptions {
    /// `tol` (default 1e-4).
    pub tol: f64,
    /// `max_iter` (default 3000).
    pub max_iter: i32,
    /// `mu_strategy` (default "adaptive").
    pub mu_strategy: String,
    /// IPOPT's console verbosity `print_level` (default 0 = silent; 5 = IPOPT's iteration table).
    /// Print your own progress from the `on_iteration` callback instead.
    pub print_level: i32,
    /// `linear_solver` (default "mumps", the only one in Debian's build).
    pub linear_solver: String,
    /// `max_cpu_time` in seconds, if any.
    pub max_cpu_time: Option<f64>,
    /// Skip IPOPT's "This program contains Ipopt" banner (`sb yes`; default true).
    pub suppress_banner: bool,
    /// IPOPT options file. `None` (default) reads none: IPOPT would otherwise pick up
    /// a stray `ipopt.opt` from the current directory.
    pub option_file: Option<PathBuf>,
    /// IPOPT's log into a file.
    pub output_file: Option<OutputFile>,
    pub scaling: Option<Scaling>,
    pub warm_start: Option<WarmStart>,
    /// Per-solve stop flag, checked at every iteration in addition to the global
    /// [`crate::interrupt_flag`].
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Iterates with primal infeasibility `inf_pr` at or below this count as feasible when
    /// choosing [`crate::SolveResult::best_x`] (then the lowest objective wins). Default 1e-4.
    pub best_x_inf_pr_tol: f64,
    /// With an exact Hessian: start each iteration's inertia correction from
    /// the previous one ([`crate::InertiaCarry`]) instead of from zero.
    /// Default false (IPOPT's own rule).
    pub carry_inertia_correction: bool,
    /// Any other IPOPT options, applied last. Never `nlp_scaling_method equilibration-based`
    /// (aborts IPOPT 3.11.9; rejected with [`crate::IpoptError::ForbiddenOption`]).
    pub extra: Vec<(String, OptionValue)>,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            tol: 1e-4,
            max_iter: 3000,
            mu_strategy: "adaptive".into(),
            print_level: 0,
            linear_solver: "mumps".into(),
            max_cpu_time: None,
            suppress_banner: true,
            option_file: None,
            output_file: None,
            scaling: None,
            warm_start: None,
            interrupt: None,
            best_x_inf_pr_tol: 1e-4,
            carry_inertia_correction: false,
            extra: Vec::new(),
        }
    }
}

impl SolverOptions {
    /// Appends an extra IPOPT option (builder style).
    pub fn with(mut self, name: &str, value: impl Into<OptionValue>) -> Self {
        self.set(name, value);
        self
    }

    /// Appends an extra IPOPT option.
    pub fn set(&mut self, name: &str, value: impl Into<OptionValue>) -> &mut Self {
        self.extra.push((name.to_owned(), value.into()));
        self
    }

    /// The full option list in the order it is handed to IPOPT.
    pub(crate) fn ipopt_options(&self, exact_hessian: bool) -> Vec<(String, OptionValue)> {
        let mut o: Vec<(String, OptionValue)> = vec![
            ("tol".into(), self.tol.into()),
            ("max_iter".into(), self.max_iter.into()),
            ("mu_strategy".into(), self.mu_strategy.clone().into()),
            ("print_level".into(), self.print_level.into()),
            ("linear_solver".into(), self.linear_solver.clone().into()),
            ("option_file_name".into(), self.option_file.as_ref().map(|p| p.display().to_string()).unwrap_or_default().into()),
        ];
        if self.suppress_banner {
            o.push(("sb".into(), "yes".into()));
        }
        if let Some(t) = self.max_cpu_time {
            o.push(("max_cpu_time".into(), t.into()));
        }
        if !exact_hessian {
            o.push(("hessian_approximation".into(), "limited-memory".into()));
        }
        if self.scaling.is_some() && !self.extra.iter().any(|(k, _)| k == "nlp_scaling_method") {
            o.push(("nlp_scaling_method".into(), "user-scaling".into()));
        }
        if self.warm_start.is_some() {
            o.push(("warm_start_init_point".into(), "yes".into()));
        }
        o.extend(self.extra.iter().cloned());
        o
    }
}
