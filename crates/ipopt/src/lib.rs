//! Safe Rust binding of IPOPT's C interface (`IpStdCInterface.h`) for predgait.
//!
//! Links the system IPOPT via pkg-config (Debian bookworm: `coinor-libipopt-dev`, IPOPT 3.11.9
//! with MUMPS). Implement [`Nlp`] and call [`solve`].
//!
//! * Console output: IPOPT is silent by default (`print_level 0`, banner suppressed); print your
//!   own progress from the `on_iteration` callback (see [`IterationInfo::header`] /
//!   [`IterationInfo::line`]) or send IPOPT's log to a file with [`SolverOptions::output_file`].
//! * Interruption: set [`interrupt_flag`] (e.g. from a Ctrl-C handler) or
//!   [`SolverOptions::interrupt`]; the next iteration then stops with
//!   [`SolveStatus::UserRequestedStop`] and the result carries the last accepted iterate.
//! * Callback panics are caught (never unwind into C++); the solve then stops and returns
//!   [`IpoptError::CallbackPanic`].
//! * Solves are serialised by a process-wide lock (IPOPT 3.11 + sequential MUMPS is not
//!   known to be thread-safe); run independent solves in separate processes for parallelism.
//!
//! ```
//! use predgait_ipopt::{solve, IterationInfo, Nlp, SolveStatus, SolverOptions};
//!
//! /// min (x - 2)² s.t. x ≤ 1.
//! struct P;
//! impl Nlp for P {
//!     fn n(&self) -> usize { 1 }
//!     fn m(&self) -> usize { 0 }
//!     fn bounds(&self, _lo: &mut [f64], hi: &mut [f64], _: &mut [f64], _: &mut [f64]) { hi[0] = 1.0; }
//!     fn initial_point(&self, x: &mut [f64]) { x[0] = 0.0; }
//!     fn objective(&mut self, x: &[f64]) -> Option<f64> { Some((x[0] - 2.0).powi(2)) }
//!     fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> bool { g[0] = 2.0 * (x[0] - 2.0); true }
//!     fn constraints(&mut self, _: &[f64], _: &mut [f64]) -> bool { true }
//!     fn jacobian_structure(&self) -> Vec<(usize, usize)> { vec![] }
//!     fn jacobian_values(&mut self, _: &[f64], _: &mut [f64]) -> bool { true }
//! }
//!
//! // A Ctrl-C handler installed by the caller would do:
//! //   let flag = predgait_ipopt::interrupt_flag();
//! //   ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::SeqCst));
//! let opts = SolverOptions { tol: 1e-8, ..Default::default() };
//! let r = solve(&mut P, &opts, |it: &IterationInfo| {
//!     if it.iter % 10 == 0 { eprintln!("{}", it.line()); }
//!     true // false = stop (UserRequestedStop)
//! })
//! .unwrap();
//! assert_eq!(r.status, SolveStatus::SolveSucceeded);
//! assert!((r.x[0] - 1.0).abs() < 1e-6);
//! ```

pub mod allocator;
mod ffi;
mod options;
mod status;

pub use options::{OptionValue, OutputFile, Scaling, SolverOptions, WarmStart};
pub use status::SolveStatus;

use std::ffi::CString;
use std::fmt;
use std::os::raw::c_void;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

pub mod reproducible;
use ffi::{Bool, Index, Number, FALSE, TRUE};
pub use reproducible::single_threaded_blas;
// The IPOPT 3.14 static library compiled by ipopt-src.
#[cfg(feature = "ipopt-src")]
extern crate ipopt_src as _;

/// IPOPT version found by pkg-config at build time (e.g. "3.11.9").
pub const IPOPT_VERSION: &str = env!("PREDGAIT_IPOPT_VERSION");

/// A nonlinear program `min f(x) s.t. g_lo <= g(x) <= g_hi, x_lo <= x <= x_hi`.
///
/// Bounds of ±∞ (or beyond ±1e19) mean "unbounded"; the bound slices arrive filled with ±∞.
/// Returning `None`/`false` from an evaluation tells IPOPT the point is not evaluable: in a
/// line search it cuts the step back; at an accepted point it fails.
pub trait Nlp {
    fn n(&self) -> usize;
    fn m(&self) -> usize;
    fn bounds(&self, x_lo: &mut [f64], x_hi: &mut [f64], g_lo: &mut [f64], g_hi: &mut [f64]);
    /// Starting point (slice arrives zeroed).
    fn initial_point(&self, x: &mut [f64]);
    /// Objective; `None` (or a non-finite value) = evaluation error.
    fn objective(&mut self, x: &[f64]) -> Option<f64>;
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> bool;
    /// Constraint values; `false` (or a non-finite entry) = evaluation error.
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> bool;
    /// Jacobian sparsity as (row, col) pairs, fixed for the whole solve; duplicates are summed.
    fn jacobian_structure(&self) -> Vec<(usize, usize)>;
    /// Jacobian values in the order of [`Nlp::jacobian_structure`].
    fn jacobian_values(&mut self, x: &[f64], vals: &mut [f64]) -> bool;
    /// Optional exact Hessian of the Lagrangian `obj_factor ∇²f + Σ λᵢ ∇²gᵢ`, lower triangle
    /// (row >= col). Default: none → `hessian_approximation limited-memory`.
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        None
    }
    /// Hessian values in the order of [`Nlp::hessian_structure`].
    fn hessian_values(&mut self, _x: &[f64], _obj_factor: f64, _lambda: &[f64], _vals: &mut [f64]) -> bool {
        false
    }
}

/// Per-iteration information from IPOPT's intermediate callback.
///
/// IPOPT 3.11's callback does not expose the iterate itself; it is tracked from the
/// evaluation callbacks (see [`SolveResult::last_iterate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationInfo {
    pub iter: i32,
    /// In the restoration phase (IPOPT prints an `r` after the iteration number).
    pub restoration: bool,
    pub objective: f64,
    pub inf_pr: f64,
    pub inf_du: f64,
    pub mu: f64,
    pub d_norm: f64,
    pub regularization: f64,
    pub alpha_du: f64,
    pub alpha_pr: f64,
    pub ls_trials: i32,
    /// Wall time since [`solve`] started.
    pub elapsed: f64,
    /// Wall time spent in user evaluation callbacks so far.
    pub eval_seconds: f64,
}

impl IterationInfo {
    /// Column header matching [`IterationInfo::line`].
    pub fn header() -> &'static str {
        "iter    objective    inf_pr   inf_du lg(mu)  ||d||  lg(rg) alpha_du alpha_pr  ls    time"
    }

    /// One progress line in the style of IPOPT's iteration table.
    pub fn line(&self) -> String {
        let lg = |v: f64| if v > 0.0 { format!("{:5.1}", v.log10()) } else { "    -".to_owned() };
        format!(
            "{:4}{} {:>14} {:>8} {:>8} {} {:>8} {} {:>8} {:>8} {:3} {:7.2}s",
            self.iter,
            if self.restoration { 'r' } else { ' ' },
            sci(self.objective, 7),
            sci(self.inf_pr, 2),
            sci(self.inf_du, 2),
            lg(self.mu),
            sci(self.d_norm, 2),
            lg(self.regularization),
            sci(self.alpha_du, 2),
            sci(self.alpha_pr, 2),
            self.ls_trials,
            self.elapsed
        )
    }
}

/// C-style scientific notation (`1.23e+04`).
fn sci(v: f64, prec: usize) -> String {
    let s = format!("{v:.prec$e}");
    match s.split_once('e') {
        Some((mant, exp)) => match exp.parse::<i32>() {
            Ok(e) => format!("{mant}e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs()),
            Err(_) => s,
        },
        None => s, // inf / NaN
    }
}

/// Calls, failures (returned `false`/`None`/non-finite) and time of one evaluation callback.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CallStats {
    pub calls: usize,
    pub failures: usize,
    pub seconds: f64,
}

/// Statistics of all user callbacks (structure queries not counted).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EvalStats {
    pub objective: CallStats,
    pub gradient: CallStats,
    pub constraints: CallStats,
    pub jacobian: CallStats,
    pub hessian: CallStats,
}

impl EvalStats {
    pub fn total_seconds(&self) -> f64 {
        self.objective.seconds + self.gradient.seconds + self.constraints.seconds + self.jacobian.seconds + self.hessian.seconds
    }
}

/// Result of a solve that reached `IpoptSolve` (whatever its status).
#[derive(Debug, Clone)]
pub struct SolveResult {
    pub status: SolveStatus,
    /// Final point as returned by IPOPT (the solution on success; the current iterate on
    /// early stops; the starting point if IPOPT failed before iterating).
    pub x: Vec<f64>,
    pub objective: f64,
    /// Constraint values g(x) at `x`.
    pub g: Vec<f64>,
    /// Number of the last iteration reported by the intermediate callback.
    pub iterations: i32,
    /// Constraint multipliers.
    pub lambda: Vec<f64>,
    /// Bound multipliers.
    pub z_lower: Vec<f64>,
    pub z_upper: Vec<f64>,
    /// Best iterate seen at the intermediate callbacks: among iterates with
    /// `inf_pr <= best_x_inf_pr_tol`, the lowest objective (regular-mode iterates preferred);
    /// otherwise the lowest `inf_pr`. `None` if no iteration was reported.
    pub best_x: Option<Vec<f64>>,
    /// Iteration number of `best_x`.
    pub best_iter: Option<i32>,
    /// Last accepted iterate: the point evaluated most recently before the last
    /// intermediate callback. Like `best_x` it is projected onto the original variable
    /// bounds (IPOPT iterates may exceed them by `bound_relax_factor`, 1e-8 relative).
    pub last_iterate: Option<Vec<f64>>,
    /// Total wall time of [`solve`].
    pub seconds: f64,
    /// Wall time inside user evaluation callbacks.
    pub eval_seconds: f64,
    pub evals: EvalStats,
}

/// Errors that prevent a solve or make its result unusable. Unsuccessful IPOPT
/// statuses are not errors: they come back in [`SolveResult::status`].
#[derive(Debug, Clone, PartialEq)]
pub enum IpoptError {
    /// Problem dimensions or structure too large for IPOPT's 32-bit indices.
    TooLarge(String),
    /// Sparsity structure with out-of-range indices, or wrong scaling/warm-start lengths.
    InvalidProblem(String),
    /// An option known to break IPOPT 3.11 (`nlp_scaling_method equilibration-based`).
    ForbiddenOption(String),
    /// IPOPT rejected an option (unknown name or invalid value).
    InvalidOption { name: String, value: String },
    /// A string option contained a NUL byte.
    NulInString(String),
    /// `CreateIpoptProblem` returned NULL.
    CreateFailed,
    /// `OpenIpoptOutputFile` failed.
    OutputFile(PathBuf),
    /// `SetIpoptProblemScaling` failed.
    ScalingFailed,
    /// A user callback panicked; the solve was stopped.
    CallbackPanic(String),
}

impl fmt::Display for IpoptError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IpoptError::TooLarge(s) => write!(f, "problem too large for IPOPT: {s}"),
            IpoptError::InvalidProblem(s) => write!(f, "invalid problem: {s}"),
            IpoptError::ForbiddenOption(s) => write!(f, "forbidden IPOPT option: {s}"),
            IpoptError::InvalidOption { name, value } => write!(f, "IPOPT rejected option {name} = {value}"),
            IpoptError::NulInString(s) => write!(f, "NUL byte in option string {s:?}"),
            IpoptError::CreateFailed => write!(f, "CreateIpoptProblem failed"),
            IpoptError::OutputFile(p) => write!(f, "IPOPT could not open output file {}", p.display()),
            IpoptError::ScalingFailed => write!(f, "SetIpoptProblemScaling failed"),
            IpoptError::CallbackPanic(s) => write!(f, "NLP callback panicked: {s}"),
        }
    }
}

impl std::error::Error for IpoptError {}

static INTERRUPT: OnceLock<Arc<AtomicBool>> = OnceLock::new();
static SOLVE_LOCK: Mutex<()> = Mutex::new(());

/// Process-wide stop flag checked at every IPOPT iteration. Set it (e.g. from a Ctrl-C
/// handler; `store` is async-signal-safe) to stop the running solve with
/// [`SolveStatus::UserRequestedStop`]. It is *not* reset by [`solve`], so a pipeline of
/// solves stops as a whole; call [`clear_interrupt`] to go on.
pub fn interrupt_flag() -> Arc<AtomicBool> {
    INTERRUPT.get_or_init(|| Arc::new(AtomicBool::new(false))).clone()
}

/// Sets the global [`interrupt_flag`].
pub fn request_interrupt() {
    interrupt_flag().store(true, Ordering::SeqCst);
}

/// Clears the global [`interrupt_flag`].
pub fn clear_interrupt() {
    interrupt_flag().store(false, Ordering::SeqCst);
}

/// Whether the global [`interrupt_flag`] is set.
pub fn interrupt_requested() -> bool {
    INTERRUPT.get().is_some_and(|f| f.load(Ordering::SeqCst))
}

/// [`solve`] without an iteration callback.
pub fn solve_quiet<P: Nlp>(problem: &mut P, opts: &SolverOptions) -> Result<SolveResult, IpoptError> {
    solve(problem, opts, |_| true)
}

/// Solves `problem` with IPOPT. `on_iteration` is called once per iteration; returning
/// `false` stops the solve with [`SolveStatus::UserRequestedStop`].
pub fn solve<P: Nlp>(
    problem: &mut P,
    opts: &SolverOptions,
    mut on_iteration: impl FnMut(&IterationInfo) -> bool,
) -> Result<SolveResult, IpoptError> {
    let start = Instant::now();
    reproducible::prepare();
    allocator::keep_freed_memory();
    let n = problem.n();
    let m = problem.m();
    let n_i = to_index(n, "n")?;
    let m_i = to_index(m, "m")?;

    let (jac_rows, jac_cols) = structure(&problem.jacobian_structure(), m, n, "Jacobian")?;
    let hess = problem.hessian_structure();
    let exact_hessian = hess.is_some();
    let (mut hess_rows, mut hess_cols) = match &hess {
        Some(h) => structure(h, n, n, "Hessian")?,
        None => (Vec::new(), Vec::new()),
    };
    let hess_user_nnz = hess_rows.len();
    let carry = (exact_hessian && opts.carry_inertia_correction).then(|| InertiaCarry::new(n, &mut hess_rows, &mut hess_cols));
    let nele_jac = to_index(jac_rows.len(), "Jacobian nonzeros")?;
    let nele_hess = to_index(hess_rows.len(), "Hessian nonzeros")?;

    let mut x_lo = vec![f64::NEG_INFINITY; n];
    let mut x_hi = vec![f64::INFINITY; n];
    let mut g_lo = vec![f64::NEG_INFINITY; m];
    let mut g_hi = vec![f64::INFINITY; m];
    problem.bounds(&mut x_lo, &mut x_hi, &mut g_lo, &mut g_hi);
    let mut x = vec![0.0; n];
    problem.initial_point(&mut x);

    let mut lambda = vec![0.0; m];
    let mut z_lower = vec![0.0; n];
    let mut z_upper = vec![0.0; n];
    if let Some(ws) = &opts.warm_start {
        check_len(ws.lambda.len(), m, "warm start lambda")?;
        check_len(ws.z_lower.len(), n, "warm start z_lower")?;
        check_len(ws.z_upper.len(), n, "warm start z_upper")?;
        lambda.copy_from_slice(&ws.lambda);
        z_lower.copy_from_slice(&ws.z_lower);
        z_upper.copy_from_slice(&ws.z_upper);
    }

    // Validate and convert all options before touching IPOPT.
    let mut c_opts = Vec::new();
    for (name, value) in opts.ipopt_options(exact_hessian) {
        if name == "nlp_scaling_method" && matches!(&value, OptionValue::Str(s) if s == "equilibration-based") {
            return Err(IpoptError::ForbiddenOption("nlp_scaling_method equilibration-based aborts IPOPT 3.11.9".into()));
        }
        let key = c_string(&name)?;
        let val = match &value {
            OptionValue::Str(s) => CValue::Str(c_string(s)?),
            OptionValue::Num(v) => CValue::Num(*v),
            OptionValue::Int(v) => CValue::Int(*v),
        };
        c_opts.push((name, value, key, val));
    }
    let mut scaling = None;
    if let Some(s) = &opts.scaling {
        let mut xs = s.x.clone();
        let mut gs = s.g.clone();
        if let Some(v) = &xs {
            check_len(v.len(), n, "x scaling")?;
        }
        if let Some(v) = &gs {
            check_len(v.len(), m, "g scaling")?;
        }
        let xp = xs.as_mut().map_or(std::ptr::null_mut(), |v| v.as_mut_ptr());
        let gp = gs.as_mut().map_or(std::ptr::null_mut(), |v| v.as_mut_ptr());
        scaling = Some((s.objective, xs, gs, xp, gp));
    }
    let output_file = match &opts.output_file {
        Some(of) => Some((of, c_string(&of.path.display().to_string())?)),
        None => None,
    };

    let _guard = SOLVE_LOCK.lock().unwrap_or_else(|e| e.into_inner());

    // SAFETY: all arrays have the advertised lengths; IPOPT copies the bounds.
    let raw = unsafe {
        ffi::CreateIpoptProblem(
            n_i,
            x_lo.as_mut_ptr(),
            x_hi.as_mut_ptr(),
            m_i,
            g_lo.as_mut_ptr(),
            g_hi.as_mut_ptr(),
            nele_jac,
            nele_hess,
            0,
            eval_f::<P>,
            eval_g::<P>,
            eval_grad_f::<P>,
            eval_jac_g::<P>,
            eval_h::<P>,
        )
    };
    if raw.is_null() {
        return Err(IpoptError::CreateFailed);
    }
    let handle = Handle(raw);

    for (name, value, key, val) in &c_opts {
        // SAFETY: valid problem handle and NUL-terminated strings (IPOPT copies them).
        let ok = unsafe {
            match val {
                CValue::Str(s) => ffi::AddIpoptStrOption(handle.0, key.as_ptr() as *mut _, s.as_ptr() as *mut _),
                CValue::Num(v) => ffi::AddIpoptNumOption(handle.0, key.as_ptr() as *mut _, *v),
                CValue::Int(v) => ffi::AddIpoptIntOption(handle.0, key.as_ptr() as *mut _, *v),
            }
        };
        if ok == FALSE {
            return Err(IpoptError::InvalidOption { name: name.clone(), value: value.to_string() });
        }
    }
    if let Some((of, path)) = &output_file {
        // SAFETY: valid handle and path string.
        if unsafe { ffi::OpenIpoptOutputFile(handle.0, path.as_ptr() as *mut _, of.print_level) } == FALSE {
            return Err(IpoptError::OutputFile(of.path.clone()));
        }
    }
    if let Some((obj, _, _, xp, gp)) = &scaling {
        // SAFETY: pointers are null or point to arrays of length n / m that outlive the solve.
        if unsafe { ffi::SetIpoptProblemScaling(handle.0, *obj, *xp, *gp) } == FALSE {
            return Err(IpoptError::ScalingFailed);
        }
    }

    let mut state = State {
        problem,
        on_iteration: &mut on_iteration,
        n,
        m,
        jac_rows,
        jac_cols,
        hess_rows,
        hess_cols,
        hess_user_nnz,
        carry,
        last_x: vec![0.0; n],
        have_x: false,
        last_iterate: None,
        best: None,
        best_tol: opts.best_x_inf_pr_tol,
        iterations: 0,
        stats: EvalStats::default(),
        start,
        panic: None,
        interrupt: opts.interrupt.clone(),
        global_interrupt: interrupt_flag(),
    };
    // SAFETY: valid handle; the callback is a plain extern "C" fn.
    unsafe { ffi::SetIntermediateCallback(handle.0, Some(intermediate::<P>)) };

    let mut g = vec![0.0; m];
    let mut obj = f64::NAN;
    // SAFETY: arrays have lengths n / m as declared; `state` outlives the call and is only
    // accessed through the user-data pointer while IPOPT runs.
    let code = unsafe {
        ffi::IpoptSolve(
            handle.0,
            x.as_mut_ptr(),
            g.as_mut_ptr(),
            &mut obj,
            lambda.as_mut_ptr(),
            z_lower.as_mut_ptr(),
            z_upper.as_mut_ptr(),
            &mut state as *mut State<'_, P> as *mut c_void,
        )
    };
    drop(handle);
    drop(scaling);

    if let Some(msg) = state.panic.take() {
        return Err(IpoptError::CallbackPanic(msg));
    }
    let eval_seconds = state.stats.total_seconds();
    // IPOPT iterates live in bounds relaxed by `bound_relax_factor`; like IPOPT's own
    // `honor_original_bounds` for the final x, project the tracked iterates back.
    let clamp = |mut v: Vec<f64>| {
        for ((xi, lo), hi) in v.iter_mut().zip(&x_lo).zip(&x_hi) {
            *xi = xi.max(*lo).min(*hi);
        }
        v
    };
    let (best_x, best_iter) = match state.best.take() {
        Some(b) => (Some(clamp(b.x)), Some(b.iter)),
        None => (None, None),
    };
    let last_iterate = state.last_iterate.take().map(clamp);
    Ok(SolveResult {
        status: SolveStatus::from_code(code),
        x,
        objective: obj,
        g,
        iterations: state.iterations,
        lambda,
        z_lower,
        z_upper,
        best_x,
        best_iter,
        last_iterate,
        seconds: start.elapsed().as_secs_f64(),
        eval_seconds,
        evals: state.stats,
    })
}

enum CValue {
    Str(CString),
    Num(f64),
    Int(i32),
}

/// Owns an `IpoptProblem`; frees it on drop (also on early error returns).
struct Handle(ffi::IpoptProblem);
impl Drop for Handle {
    fn drop(&mut self) {
        // SAFETY: created by CreateIpoptProblem, freed exactly once.
        unsafe { ffi::FreeIpoptProblem(self.0) }
    }
}

fn to_index(v: usize, what: &str) -> Result<Index, IpoptError> {
    Index::try_from(v).map_err(|_| IpoptError::TooLarge(format!("{what} = {v} exceeds {}", Index::MAX)))
}

fn check_len(got: usize, expected: usize, what: &str) -> Result<(), IpoptError> {
    if got == expected {
        Ok(())
    } else {
        Err(IpoptError::InvalidProblem(format!("{what}: length {got}, expected {expected}")))
    }
}

fn c_string(s: &str) -> Result<CString, IpoptError> {
    CString::new(s).map_err(|_| IpoptError::NulInString(s.to_owned()))
}

fn structure(entries: &[(usize, usize)], rows: usize, cols: usize, what: &str) -> Result<(Vec<Index>, Vec<Index>), IpoptError> {
    let mut r = Vec::with_capacity(entries.len());
    let mut c = Vec::with_capacity(entries.len());
    for (k, &(i, j)) in entries.iter().enumerate() {
        if i >= rows || j >= cols {
            return Err(IpoptError::InvalidProblem(format!("{what} entry {k} = ({i}, {j}) outside {rows}x{cols}")));
        }
        r.push(i as Index);
        c.push(j as Index);
    }
    Ok((r, c))
}

/// The inertia correction carried from one iteration to the next
/// ([`SolverOptions::carry_inertia_correction`]).
///
/// IPOPT factors each iteration's KKT matrix first with the Hessian as it
/// is and, if the inertia is wrong (negative curvature), again with
/// δ_x = δ_last / 3, ×8 until the inertia is right (Wächter & Biegler 2006,
/// Algorithm IC, with `perturb_dec_fact` 1/3): in a stretch of iterations
/// that each need a correction, each costs at least two factorizations.
/// Here the Hessian handed to IPOPT already holds δ_x on its diagonal,
/// from the correction last known to have worked, so that the first
/// factorization usually has the right inertia; IPOPT still corrects on
/// top where it does not. The correction of a step is reported at the
/// intermediate callback after the next Hessian evaluation, so the
/// correction known to have worked is that of the step before the last:
/// δ_next = max(δ added then + IPOPT's δ_x then, δ added last) / 3 (a
/// decay by 1/3 per iteration where none was needed); none in the
/// restoration phase.
pub struct InertiaCarry {
    /// Position of each variable's diagonal entry in the Hessian values.
    diagonal: Vec<usize>,
    /// δ added at the latest and the previous Hessian evaluation.
    added: [f64; 2],
    /// δ to add at the next evaluation.
    next: f64,
}

impl InertiaCarry {
    /// Decrease per iteration (IPOPT's `perturb_dec_fact`).
    const DECREASE: f64 = 1.0 / 3.0;

    /// Appends the diagonal entries missing from the structure (their values
    /// stay zero but for δ).
    fn new(n: usize, rows: &mut Vec<Index>, cols: &mut Vec<Index>) -> Self {
        let mut diagonal = vec![usize::MAX; n];
        for (k, (&r, &c)) in rows.iter().zip(cols.iter()).enumerate() {
            if r == c && diagonal[r as usize] == usize::MAX {
                diagonal[r as usize] = k;
            }
        }
        for (i, d) in diagonal.iter_mut().enumerate() {
            if *d == usize::MAX {
                *d = rows.len();
                rows.push(i as Index);
                cols.push(i as Index);
            }
        }
        InertiaCarry { diagonal, added: [0.0; 2], next: 0.0 }
    }

    /// Add δ to the diagonal of a Hessian evaluation.
    fn add_to(&mut self, vals: &mut [f64]) {
        let d = self.next;
        self.added = [d, self.added[0]];
        if d > 0.0 {
            for &k in &self.diagonal {
                vals[k] += d;
            }
        }
    }

    /// IPOPT's δ_x of the step reported at this intermediate callback (the
    /// step from the evaluation before the latest).
    fn observe(&mut self, regularization: f64, restoration: bool) {
        let total = self.added[1] + regularization.max(0.0);
        self.next = if restoration { 0.0 } else { total.max(self.added[0]) * Self::DECREASE };
        if self.next < 1e-20 {
            self.next = 0.0;
        }
    }
}

struct Best {
    x: Vec<f64>,
    iter: i32,
    inf_pr: f64,
    objective: f64,
    restoration: bool,
}

struct State<'a, P> {
    problem: &'a mut P,
    on_iteration: &'a mut dyn FnMut(&IterationInfo) -> bool,
    n: usize,
    m: usize,
    jac_rows: Vec<Index>,
    jac_cols: Vec<Index>,
    hess_rows: Vec<Index>,
    hess_cols: Vec<Index>,
    /// Entries of the problem's own Hessian structure (the first ones).
    hess_user_nnz: usize,
    carry: Option<InertiaCarry>,
    /// x of the most recent evaluation callback.
    last_x: Vec<f64>,
    have_x: bool,
    last_iterate: Option<Vec<f64>>,
    best: Option<Best>,
    best_tol: f64,
    iterations: i32,
    stats: EvalStats,
    start: Instant,
    panic: Option<String>,
    interrupt: Option<Arc<AtomicBool>>,
    global_interrupt: Arc<AtomicBool>,
}

#[derive(Clone, Copy)]
enum Kind {
    Objective,
    Gradient,
    Constraints,
    Jacobian,
    Hessian,
}

impl<P: Nlp> State<'_, P> {
    fn note_x(&mut self, x: *const Number) {
        if !x.is_null() {
            // SAFETY: IPOPT passes x of length n.
            self.last_x.copy_from_slice(unsafe { std::slice::from_raw_parts(x, self.n) });
            self.have_x = true;
        }
    }

    /// Runs a user evaluation with panic catching and timing. `f` returns success.
    fn eval(&mut self, kind: Kind, f: impl FnOnce(&mut P, &[f64]) -> bool) -> Bool {
        if self.panic.is_some() {
            return FALSE;
        }
        let t = Instant::now();
        let problem = &mut *self.problem;
        let x = &self.last_x;
        let r = catch_unwind(AssertUnwindSafe(|| f(problem, x)));
        let dt = t.elapsed().as_secs_f64();
        let ok = match r {
            Ok(ok) => ok,
            Err(e) => {
                self.panic = Some(panic_message(&*e));
                false
            }
        };
        let s = match kind {
            Kind::Objective => &mut self.stats.objective,
            Kind::Gradient => &mut self.stats.gradient,
            Kind::Constraints => &mut self.stats.constraints,
            Kind::Jacobian => &mut self.stats.jacobian,
            Kind::Hessian => &mut self.stats.hessian,
        };
        s.calls += 1;
        s.seconds += dt;
        if !ok {
            s.failures += 1;
        }
        if ok {
            TRUE
        } else {
            FALSE
        }
    }

    fn update_best(&mut self, info: &IterationInfo) {
        let feasible = |inf: f64| inf <= self.best_tol;
        let better = match &self.best {
            None => true,
            Some(b) => {
                if info.inf_pr.is_nan() {
                    false
                } else {
                    match (feasible(info.inf_pr), feasible(b.inf_pr)) {
                        (true, false) => true,
                        (false, true) => false,
                        (false, false) => info.inf_pr < b.inf_pr || b.inf_pr.is_nan(),
                        (true, true) => match (info.restoration, b.restoration) {
                            (false, false) => info.objective <= b.objective || b.objective.is_nan(),
                            (false, true) => true,
                            (true, false) => false,
                            (true, true) => info.inf_pr < b.inf_pr,
                        },
                    }
                }
            }
        };
        if better {
            match &mut self.best {
                Some(b) => {
                    b.x.copy_from_slice(&self.last_x);
                    b.iter = info.iter;
                    b.inf_pr = info.inf_pr;
                    b.objective = info.objective;
                    b.restoration = info.restoration;
                }
                None => {
                    self.best = Some(Best {
                        x: self.last_x.clone(),
                        iter: info.iter,
                        inf_pr: info.inf_pr,
                        objective: info.objective,
                        restoration: info.restoration,
                    })
                }
            }
        }
    }
}

fn panic_message(e: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = e.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = e.downcast_ref::<String>() {
        s.clone()
    } else {
        "non-string panic payload".to_owned()
    }
}

/// Recovers the state from IPOPT's user data. Each trampoline body is additionally wrapped in
/// `catch_unwind` so nothing can unwind into C++.
///
/// # Safety
/// `user_data` must be the `State<P>` pointer handed to `IpoptSolve`, and no other reference
/// to it may be live (IPOPT calls the callbacks one at a time from the solving thread).
unsafe fn state<'s, P: Nlp>(user_data: *mut c_void) -> &'s mut State<'s, P> {
    unsafe { &mut *(user_data as *mut State<'s, P>) }
}

fn guard(f: impl FnOnce() -> Bool) -> Bool {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(FALSE)
}

extern "C" fn eval_f<P: Nlp>(_n: Index, x: *mut Number, _new_x: Bool, obj_value: *mut Number, user_data: *mut c_void) -> Bool {
    guard(|| {
        // SAFETY: see `state`.
        let st = unsafe { state::<P>(user_data) };
        st.note_x(x);
        let mut value = f64::NAN;
        let ok = st.eval(Kind::Objective, |p, x| match p.objective(x) {
            Some(v) if v.is_finite() => {
                value = v;
                true
            }
            _ => false,
        });
        if ok == TRUE {
            // SAFETY: IPOPT passes a valid out pointer.
            unsafe { *obj_value = value };
        }
        ok
    })
}

extern "C" fn eval_grad_f<P: Nlp>(n: Index, x: *mut Number, _new_x: Bool, grad_f: *mut Number, user_data: *mut c_void) -> Bool {
    guard(|| {
        // SAFETY: see `state`; grad_f has length n.
        let st = unsafe { state::<P>(user_data) };
        st.note_x(x);
        let grad = unsafe { std::slice::from_raw_parts_mut(grad_f, n as usize) };
        st.eval(Kind::Gradient, |p, x| p.gradient(x, grad))
    })
}

extern "C" fn eval_g<P: Nlp>(_n: Index, x: *mut Number, _new_x: Bool, m: Index, g: *mut Number, user_data: *mut c_void) -> Bool {
    guard(|| {
        // SAFETY: see `state`; g has length m.
        let st = unsafe { state::<P>(user_data) };
        st.note_x(x);
        let g: &mut [f64] = if m == 0 { &mut [] } else { unsafe { std::slice::from_raw_parts_mut(g, m as usize) } };
        st.eval(Kind::Constraints, |p, x| p.constraints(x, g) && g.iter().all(|v| v.is_finite()))
    })
}

extern "C" fn eval_jac_g<P: Nlp>(
    _n: Index,
    x: *mut Number,
    _new_x: Bool,
    _m: Index,
    nele_jac: Index,
    i_row: *mut Index,
    j_col: *mut Index,
    values: *mut Number,
    user_data: *mut c_void,
) -> Bool {
    guard(|| {
        // SAFETY: see `state`; arrays have length nele_jac.
        let st = unsafe { state::<P>(user_data) };
        let nnz = st.jac_rows.len();
        if nele_jac as usize != nnz {
            return FALSE;
        }
        if values.is_null() {
            // SAFETY: IPOPT passes arrays of length nele_jac == nnz.
            unsafe { write_structure(&st.jac_rows, &st.jac_cols, i_row, j_col) };
            return TRUE;
        }
        st.note_x(x);
        let vals: &mut [f64] = if nnz == 0 { &mut [] } else { unsafe { std::slice::from_raw_parts_mut(values, nnz) } };
        st.eval(Kind::Jacobian, |p, x| p.jacobian_values(x, vals))
    })
}

/// Copy a sparsity structure into IPOPT's index arrays (IPOPT's first call
/// of eval_jac_g / eval_h, with `values` null).
///
/// # Safety
/// `i_row` and `j_col` must point to arrays of at least `rows.len()` entries.
unsafe fn write_structure(rows: &[Index], cols: &[Index], i_row: *mut Index, j_col: *mut Index) {
    if !rows.is_empty() {
        unsafe {
            std::slice::from_raw_parts_mut(i_row, rows.len()).copy_from_slice(rows);
            std::slice::from_raw_parts_mut(j_col, cols.len()).copy_from_slice(cols);
        }
    }
}

extern "C" fn eval_h<P: Nlp>(
    _n: Index,
    x: *mut Number,
    _new_x: Bool,
    obj_factor: Number,
    m: Index,
    lambda: *mut Number,
    _new_lambda: Bool,
    nele_hess: Index,
    i_row: *mut Index,
    j_col: *mut Index,
    values: *mut Number,
    user_data: *mut c_void,
) -> Bool {
    guard(|| {
        // SAFETY: see `state`; arrays have length nele_hess, lambda length m.
        let st = unsafe { state::<P>(user_data) };
        let nnz = st.hess_rows.len();
        if nele_hess as usize != nnz {
            return FALSE;
        }
        if values.is_null() {
            // SAFETY: IPOPT passes arrays of length nele_hess == nnz.
            unsafe { write_structure(&st.hess_rows, &st.hess_cols, i_row, j_col) };
            return TRUE;
        }
        st.note_x(x);
        let lam: &[f64] = if m == 0 || lambda.is_null() { &[] } else { unsafe { std::slice::from_raw_parts(lambda, m as usize) } };
        debug_assert_eq!(lam.len(), st.m);
        let vals: &mut [f64] = if nnz == 0 { &mut [] } else { unsafe { std::slice::from_raw_parts_mut(values, nnz) } };
        let (own, added) = vals.split_at_mut(st.hess_user_nnz);
        added.iter_mut().for_each(|v| *v = 0.0);
        let ok = st.eval(Kind::Hessian, |p, x| p.hessian_values(x, obj_factor, lam, own));
        if let Some(c) = st.carry.as_mut() {
            c.add_to(vals);
        }
        ok
    })
}

#[allow(clippy::too_many_arguments)]
extern "C" fn intermediate<P: Nlp>(
    alg_mod: Index,
    iter_count: Index,
    obj_value: Number,
    inf_pr: Number,
    inf_du: Number,
    mu: Number,
    d_norm: Number,
    regularization_size: Number,
    alpha_du: Number,
    alpha_pr: Number,
    ls_trials: Index,
    user_data: *mut c_void,
) -> Bool {
    guard(|| {
        // SAFETY: see `state`.
        let st = unsafe { state::<P>(user_data) };
        if st.panic.is_some() {
            return FALSE;
        }
        st.iterations = iter_count;
        if let Some(c) = st.carry.as_mut() {
            c.observe(regularization_size, alg_mod == 1);
        }
        let info = IterationInfo {
            iter: iter_count,
            restoration: alg_mod == 1,
            objective: obj_value,
            inf_pr,
            inf_du,
            mu,
            d_norm,
            regularization: regularization_size,
            alpha_du,
            alpha_pr,
            ls_trials,
            elapsed: st.start.elapsed().as_secs_f64(),
            eval_seconds: st.stats.total_seconds(),
        };
        if st.have_x {
            match &mut st.last_iterate {
                Some(v) => v.copy_from_slice(&st.last_x),
                None => st.last_iterate = Some(st.last_x.clone()),
            }
            st.update_best(&info);
        }
        let go_on = match catch_unwind(AssertUnwindSafe(|| (st.on_iteration)(&info))) {
            Ok(b) => b,
            Err(e) => {
                st.panic = Some(format!("iteration callback: {}", panic_message(&*e)));
                false
            }
        };
        let interrupted = st.global_interrupt.load(Ordering::SeqCst) || st.interrupt.as_ref().is_some_and(|f| f.load(Ordering::SeqCst));
        if go_on && !interrupted {
            TRUE
        } else {
            FALSE
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sci_matches_c() {
        assert_eq!(sci(1234.5, 2), "1.23e+03");
        assert_eq!(sci(1.0e-14, 2), "1.00e-14");
        assert_eq!(sci(-17.0140173, 7), "-1.7014017e+01");
        assert_eq!(sci(f64::INFINITY, 2), "inf");
    }
}
