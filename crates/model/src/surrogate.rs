//! Polynomial surrogates of muscle–tendon-unit (MTU) length and moment arms.
//!
//! Evaluating a muscle path (via points, wrapping surfaces, conditional and
//! moving path points) and its moment arms is far too slow for a collocation
//! NLP that needs them at every point and every iteration. Following the
//! approach of PredSim (Falisse et al. 2019, "Rapid predictive simulations with
//! complex musculoskeletal models suggest that diverse healthy and pathological
//! human gaits can emerge from similar control strategies", J R Soc Interface
//! 16: 20190402), each muscle's MTU length is approximated by a polynomial in
//! the coordinates the muscle spans, and its moment arms are taken as
//! `r_i = −∂l/∂q_i` of the *same* polynomial, whose coefficients are fitted
//! jointly to sampled lengths and moment arms. Lengths and moment arms are
//! therefore consistent by construction (virtual work holds exactly), smooth
//! everywhere, and cost a few hundred flops per muscle. This module is an
//! independent implementation of that idea.
//!
//! # Basis and conditioning
//! The basis is the full set of monomials of total degree ≤ `order` in the
//! *scaled* coordinates `x_i = (q_i − c_i)/h_i`, where `[c_i − h_i, c_i + h_i]`
//! is the range of coordinate `i` over the training samples, so the training
//! box maps onto `[−1, 1]^n`. The number of terms is `C(n + order, n)`
//! (see [`n_terms`]): e.g. 715 for 4 coordinates at order 9.
//!
//! # Evaluation
//! The polynomial is evaluated by a nested (multivariate) Horner scheme: the
//! coefficients are stored in the order the scheme consumes them, so one
//! evaluation costs about one multiplication and one addition per term and
//! needs no heap allocation. [`PolySurrogate::length`] is generic over
//! [`Scalar`] (`f64` or `num-dual` dual numbers, using only `+`, `×` and
//! lifting of `f64` constants), so derivatives of any order come for free;
//! [`PolySurrogate::length_and_moment_arms`] propagates the gradient
//! analytically through the same scheme in `f64`.
//!
//! # Fitting
//! [`fit`] solves the linear least-squares problem with `1 + n` rows per sample
//! (the length row and the rows `−∂φ_t/∂q_i` against the moment arms `r_i`)
//! by Householder QR, streamed over blocks of rows (memory `O(p²)` for `p`
//! terms, never the whole design matrix). Lengths and moment arms are both in
//! metres, so the rows are weighted equally by default; [`fit_weighted`] lets a
//! caller weight the moment-arm rows differently. [`fit_auto`] picks the lowest
//! order meeting a validation tolerance. [`sample_box`] provides deterministic
//! low-discrepancy (Halton) samples of the coordinate box.
//!
//! # Limits
//! At most [`MAX_COORDINATES`] coordinates, order ≤ [`MAX_ORDER`] and at most
//! [`MAX_TERMS`] terms per fit; [`fit`] needs at least as many samples as
//! terms, and [`fit_auto`] only tries orders with at most [`AUTO_MAX_TERMS`]
//! terms and at least [`AUTO_SAMPLES_PER_TERM`] training samples per term
//! (so with 6 coordinates it stops at order 6, with 5 at order 7).
//! Outside the training box the polynomial extrapolates and quickly becomes
//! meaningless: sample the whole range the optimizer may visit.

use crate::math::{c, Scalar};
use std::fmt;
use std::ops::RangeInclusive;

/// Largest number of coordinates one surrogate may span.
pub const MAX_COORDINATES: usize = 12;
/// Largest polynomial order accepted.
pub const MAX_ORDER: usize = 24;
/// Largest number of terms [`fit`] accepts (the QR works on `p × p` and
/// `256 × p` blocks, so memory stays below ~40 MB at this size).
pub const MAX_TERMS: usize = 2000;
/// [`fit_auto`] skips orders with more terms than this.
pub const AUTO_MAX_TERMS: usize = 1000;
/// [`fit_auto`] skips orders with fewer than this many training samples per term.
pub const AUTO_SAMPLES_PER_TERM: usize = 3;

/// Relative threshold of the rank test: term `k` is considered undetermined
/// when the part of its design column orthogonal to the previous columns has a
/// norm below this fraction of the column's norm.
const RANK_TOLERANCE: f64 = 1e-10;
/// Rows per block of the streamed QR.
const BLOCK_ROWS: usize = 256;

/// Data about one muscle at one sample.
#[derive(Clone, Debug, PartialEq)]
pub struct MtuSample {
    /// Values of the coordinates the muscle spans, in the surrogate's order (rad or m).
    pub q: Vec<f64>,
    /// MTU length (m).
    pub length: f64,
    /// Moment arms `r_i = −∂l/∂q_i` (m, or dimensionless for translational coordinates).
    pub moment_arms: Vec<f64>,
}

/// Why a surrogate could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum SurrogateError {
    /// The sample set (training or validation) is empty.
    NoSamples,
    /// More coordinates than [`MAX_COORDINATES`].
    TooManyCoordinates { coordinates: usize },
    /// A sample's `q` or `moment_arms` does not have the expected length.
    DimensionMismatch { sample: usize, field: &'static str, expected: usize, found: usize },
    /// A sample holds NaN or ±∞.
    NonFinite { sample: usize, field: &'static str },
    /// All samples have (nearly) the same value of this coordinate, so its
    /// dependence cannot be fitted.
    DegenerateCoordinate { coordinate: usize, value: f64 },
    /// Order above [`MAX_ORDER`].
    OrderTooHigh { order: usize },
    /// More terms than allowed.
    TooManyTerms { order: usize, terms: usize, max: usize },
    /// Fewer samples than terms.
    TooFewSamples { order: usize, samples: usize, terms: usize },
    /// The samples do not determine all coefficients (e.g. they lie on a
    /// lower-dimensional set); `term` holds the exponents of the first
    /// undetermined monomial.
    RankDeficient { order: usize, term: Vec<u8> },
    /// The least-squares solution overflowed (data of absurd magnitude).
    NonFiniteFit { order: usize },
    /// An argument other than the samples is invalid.
    InvalidArgument(String),
    /// [`fit_auto`] found no order in the range that could be fitted.
    NoOrderFitted { reasons: Vec<(usize, SurrogateError)> },
}

impl fmt::Display for SurrogateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use SurrogateError::*;
        match self {
            NoSamples => write!(f, "no samples given"),
            TooManyCoordinates { coordinates } => write!(f, "a surrogate spans at most {MAX_COORDINATES} coordinates, got {coordinates}"),
            DimensionMismatch { sample, field, expected, found } => {
                write!(f, "sample {sample}: `{field}` has {found} entries, expected {expected}")
            }
            NonFinite { sample, field } => {
                write!(f, "sample {sample}: `{field}` contains NaN or infinity")
            }
            DegenerateCoordinate { coordinate, value } => write!(
                f,
                "coordinate {coordinate} takes (nearly) the single value {value} over all samples; \
                 its range cannot be fitted"
            ),
            OrderTooHigh { order } => write!(f, "order {order} exceeds the maximum {MAX_ORDER}"),
            TooManyTerms { order, terms, max } => {
                write!(f, "order {order} needs {terms} terms, more than the limit {max}")
            }
            TooFewSamples { order, samples, terms } => write!(
                f,
                "order {order} has {terms} terms but only {samples} samples were given \
                 (need at least one sample per term)"
            ),
            RankDeficient { order, term } => write!(
                f,
                "order {order}: the samples do not determine the coefficient of the monomial with \
                 exponents {term:?} (rank-deficient design; sample the box more fully or lower the order)"
            ),
            NonFiniteFit { order } => write!(f, "order {order}: the fit produced non-finite coefficients (data out of range?)"),
            InvalidArgument(s) => write!(f, "invalid argument: {s}"),
            NoOrderFitted { reasons } => {
                write!(f, "no order could be fitted:")?;
                for (order, e) in reasons {
                    write!(f, " [order {order}: {e}]")?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for SurrogateError {}

/// Number of monomials of total degree ≤ `order` in `n` variables, `C(n + order, n)`
/// (saturating at `usize::MAX`).
pub fn n_terms(n: usize, order: usize) -> usize {
    let mut t: u128 = 1;
    for i in 1..=n as u128 {
        t = t * (order as u128 + i) / i; // exact: t is C(order + i, i) after each step
        if t > usize::MAX as u128 {
            return usize::MAX;
        }
    }
    t as usize
}

/// Exponent table (`n_terms × n`, row-major) in the order the Horner scheme
/// consumes coefficients: descending lexicographic order of the exponent tuples
/// `(e_0, …, e_{n−1})`, from `x_0^order` down to the constant term.
fn exponent_table(n: usize, order: usize) -> Vec<u8> {
    fn rec(n: usize, level: usize, budget: usize, cur: &mut [u8], out: &mut Vec<u8>) {
        if level == n {
            out.extend_from_slice(cur);
            return;
        }
        for k in (0..=budget).rev() {
            cur[level] = k as u8;
            rec(n, level + 1, budget - k, cur, out);
        }
        cur[level] = 0;
    }
    let mut out = Vec::with_capacity(n_terms(n, order) * n);
    let mut cur = vec![0u8; n];
    rec(n, 0, order, &mut cur, &mut out);
    out
}

/// Polynomial MTU-length surrogate of one muscle.
#[derive(Clone, Debug, PartialEq)]
pub struct PolySurrogate {
    n: usize,
    order: usize,
    /// `n_terms × n` exponents, in Horner (descending lexicographic) order.
    exponents: Vec<u8>,
    /// Coefficients of the monomials of the scaled coordinates, same order.
    coefficients: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Box centre `c_i`.
    center: Vec<f64>,
    /// `1 / h_i`, the inverse half-width of the box.
    inv_half_width: Vec<f64>,
}

/// Scaled coordinate box: centre and inverse half-width. A zero-width
/// coordinate gets scale 1 (only allowed where it cannot matter, order 0).
fn box_scaling(lo: &[f64], hi: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let center = lo.iter().zip(hi).map(|(l, h)| 0.5 * (l + h)).collect();
    let inv = lo.iter().zip(hi).map(|(l, h)| if h > l { 2.0 / (h - l) } else { 1.0 }).collect();
    (center, inv)
}

impl PolySurrogate {
    /// Rebuild a surrogate from stored parts (e.g. a cache of fits): the
    /// training box `lo`/`hi`, the order and the coefficients in the order of
    /// [`PolySurrogate::coefficients`].
    pub fn from_parts(lo: Vec<f64>, hi: Vec<f64>, order: usize, coefficients: Vec<f64>) -> Result<Self, SurrogateError> {
        let n = lo.len();
        if n > MAX_COORDINATES {
            return Err(SurrogateError::TooManyCoordinates { coordinates: n });
        }
        if hi.len() != n {
            return Err(SurrogateError::InvalidArgument(format!("box has {n} lower but {} upper bounds", hi.len())));
        }
        if order > MAX_ORDER {
            return Err(SurrogateError::OrderTooHigh { order });
        }
        let p = n_terms(n, order);
        if coefficients.len() != p {
            return Err(SurrogateError::InvalidArgument(format!(
                "{} coefficients given, order {order} in {n} coordinates has {p} terms",
                coefficients.len()
            )));
        }
        if lo.iter().chain(&hi).chain(&coefficients).any(|v| !v.is_finite()) {
            return Err(SurrogateError::InvalidArgument("box bounds and coefficients must be finite".into()));
        }
        if let Some(i) = (0..n).find(|&i| hi[i] <= lo[i] && order > 0) {
            return Err(SurrogateError::DegenerateCoordinate { coordinate: i, value: lo[i] });
        }
        let (center, inv_half_width) = box_scaling(&lo, &hi);
        Ok(PolySurrogate { n, order, exponents: exponent_table(n, order), coefficients, lo, hi, center, inv_half_width })
    }

    /// Number of coordinates the surrogate takes.
    pub fn n_coordinates(&self) -> usize {
        self.n
    }

    /// Total degree of the polynomial.
    pub fn order(&self) -> usize {
        self.order
    }

    /// Number of monomials, `C(n + order, n)`.
    pub fn n_terms(&self) -> usize {
        self.coefficients.len()
    }

    /// Coefficients of the monomials of the scaled coordinates `x_i = (q_i − c_i)/h_i`,
    /// in descending lexicographic order of the exponents (see [`PolySurrogate::exponents`]).
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients
    }

    /// Exponents `(e_0, …, e_{n−1})` of term `t`.
    pub fn exponents(&self, t: usize) -> &[u8] {
        &self.exponents[t * self.n..(t + 1) * self.n]
    }

    /// Lower corner of the training box (mapped to `x = −1`).
    pub fn box_lo(&self) -> &[f64] {
        &self.lo
    }

    /// Upper corner of the training box (mapped to `x = +1`).
    pub fn box_hi(&self) -> &[f64] {
        &self.hi
    }

    /// MTU length at `q` for any [`Scalar`] (`f64` or dual numbers, so
    /// derivatives come for free; note moment arm = −derivative).
    ///
    /// # Panics
    /// If `q.len() != self.n_coordinates()`.
    pub fn length<T: Scalar>(&self, q: &[T]) -> T {
        assert_eq!(q.len(), self.n, "PolySurrogate::length: wrong number of coordinates");
        let mut x = [c::<T>(0.0); MAX_COORDINATES];
        for i in 0..self.n {
            x[i] = (q[i] - self.center[i]) * self.inv_half_width[i];
        }
        let mut pos = 0;
        let v = horner(&self.coefficients, &mut pos, &x[..self.n], self.order);
        debug_assert_eq!(pos, self.coefficients.len());
        v
    }

    /// MTU length and moment arms `r_i = −∂l/∂q_i` at `q`, in one pass, for
    /// any [`Scalar`] (dual numbers give the moment arms' derivatives).
    ///
    /// # Panics
    /// If `q.len()` or `moment_arms.len()` differs from `self.n_coordinates()`.
    pub fn length_and_moment_arms<T: Scalar>(&self, q: &[T], moment_arms: &mut [T]) -> T {
        let n = self.n;
        assert_eq!(q.len(), n, "PolySurrogate::length_and_moment_arms: wrong number of coordinates");
        assert_eq!(moment_arms.len(), n, "PolySurrogate::length_and_moment_arms: wrong number of moment arms");
        let mut x = [T::zero(); MAX_COORDINATES];
        for i in 0..n {
            x[i] = (q[i] - self.center[i]) * self.inv_half_width[i];
        }
        let mut pos = 0;
        let mut grad = [T::zero(); MAX_COORDINATES];
        let v = horner_grad(&self.coefficients, &mut pos, &x[..n], self.order, &mut grad[..n]);
        debug_assert_eq!(pos, self.coefficients.len());
        for i in 0..n {
            moment_arms[i] = -grad[i] * self.inv_half_width[i];
        }
        v
    }

    /// Accuracy of the surrogate on a sample set (e.g. a validation set).
    pub fn quality(&self, samples: &[MtuSample]) -> Result<FitQuality, SurrogateError> {
        if samples.is_empty() {
            return Err(SurrogateError::NoSamples);
        }
        check_samples(samples, self.n)?;
        let mut ma = vec![0.0; self.n];
        let (mut l2, mut lmax, mut r2, mut rmax) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for s in samples {
            let l = self.length_and_moment_arms(&s.q, &mut ma);
            let e = l - s.length;
            l2 += e * e;
            lmax = lmax.max(e.abs());
            for (a, b) in ma.iter().zip(&s.moment_arms) {
                let e = a - b;
                r2 += e * e;
                rmax = rmax.max(e.abs());
            }
        }
        let ns = samples.len() as f64;
        Ok(FitQuality {
            order: self.order,
            length_rms: (l2 / ns).sqrt(),
            length_max: lmax,
            moment_arm_rms: if self.n > 0 { (r2 / (ns * self.n as f64)).sqrt() } else { 0.0 },
            moment_arm_max: rmax,
        })
    }
}

/// Univariate Horner: coefficients of `x^k` for `k = deg, deg−1, …, 0`.
#[inline(always)]
fn horner1<T: Scalar>(cs: &[f64], x: T) -> T {
    let mut acc = c::<T>(cs[0]);
    for &ck in &cs[1..] {
        acc = acc * x + ck;
    }
    acc
}

/// Nested Horner over the variables `x` with total-degree budget `deg`,
/// consuming coefficients from `cs[*pos..]`:
/// `p(x_0, x') = Σ_{k=0}^{deg} x_0^k p_k(x')`, evaluated as
/// `(…(p_deg·x_0 + p_{deg−1})·x_0 + …)·x_0 + p_0`, with `p_k` of budget `deg − k`.
fn horner<T: Scalar>(cs: &[f64], pos: &mut usize, x: &[T], deg: usize) -> T {
    match x.len() {
        0 => {
            let v = c(cs[*pos]);
            *pos += 1;
            v
        }
        1 => {
            let v = horner1(&cs[*pos..*pos + deg + 1], x[0]);
            *pos += deg + 1;
            v
        }
        2 => {
            // Inline the two innermost levels: p_k(x_1) has degree deg − k.
            let (x0, x1) = (x[0], x[1]);
            let mut acc = c::<T>(cs[*pos]);
            *pos += 1;
            for b in 1..=deg {
                acc = acc * x0 + horner1(&cs[*pos..*pos + b + 1], x1);
                *pos += b + 1;
            }
            acc
        }
        _ => {
            let (x0, rest) = (x[0], &x[1..]);
            let mut acc = horner(cs, pos, rest, 0);
            for b in 1..=deg {
                acc = acc * x0 + horner(cs, pos, rest, b);
            }
            acc
        }
    }
}

/// [`horner1`] with the derivative.
#[inline(always)]
fn horner1_grad<T: Scalar>(cs: &[f64], x: T) -> (T, T) {
    let (mut acc, mut d) = (c::<T>(cs[0]), T::zero());
    for &ck in &cs[1..] {
        d = d * x + acc;
        acc = acc * x + ck;
    }
    (acc, d)
}

/// [`horner`] with the gradient with respect to `x` (written to `g`, `g.len() == x.len()`).
fn horner_grad<T: Scalar>(cs: &[f64], pos: &mut usize, x: &[T], deg: usize, g: &mut [T]) -> T {
    match x.len() {
        0 => {
            let v = c(cs[*pos]);
            *pos += 1;
            v
        }
        1 => {
            let (v, d) = horner1_grad(&cs[*pos..*pos + deg + 1], x[0]);
            *pos += deg + 1;
            g[0] = d;
            v
        }
        2 => {
            // Inline the two innermost levels, as in `horner`.
            let (x0, x1) = (x[0], x[1]);
            let (mut acc, mut g0, mut g1) = (c::<T>(cs[*pos]), T::zero(), T::zero());
            *pos += 1;
            for b in 1..=deg {
                let (cv, cd) = horner1_grad(&cs[*pos..*pos + b + 1], x1);
                *pos += b + 1;
                g0 = g0 * x0 + acc;
                g1 = g1 * x0 + cd;
                acc = acc * x0 + cv;
            }
            g[0] = g0;
            g[1] = g1;
            acc
        }
        len => {
            let x0 = x[0];
            let rest = &x[1..];
            let (g0, grest) = g.split_first_mut().expect("len >= 2");
            let mut cg = [T::zero(); MAX_COORDINATES];
            let cg = &mut cg[..len - 1];
            let mut acc = horner_grad(cs, pos, rest, 0, grest);
            *g0 = T::zero();
            for b in 1..=deg {
                let cv = horner_grad(cs, pos, rest, b, cg);
                *g0 = *g0 * x0 + acc;
                for (gj, cj) in grest.iter_mut().zip(cg.iter()) {
                    *gj = *gj * x0 + *cj;
                }
                acc = acc * x0 + cv;
            }
            acc
        }
    }
}

/// Validate dimensions and finiteness of a sample set spanning `n` coordinates.
fn check_samples(samples: &[MtuSample], n: usize) -> Result<(), SurrogateError> {
    for (k, s) in samples.iter().enumerate() {
        if s.q.len() != n {
            return Err(SurrogateError::DimensionMismatch { sample: k, field: "q", expected: n, found: s.q.len() });
        }
        if s.moment_arms.len() != n {
            return Err(SurrogateError::DimensionMismatch { sample: k, field: "moment_arms", expected: n, found: s.moment_arms.len() });
        }
        if !s.q.iter().all(|v| v.is_finite()) {
            return Err(SurrogateError::NonFinite { sample: k, field: "q" });
        }
        if !s.length.is_finite() {
            return Err(SurrogateError::NonFinite { sample: k, field: "length" });
        }
        if !s.moment_arms.iter().all(|v| v.is_finite()) {
            return Err(SurrogateError::NonFinite { sample: k, field: "moment_arms" });
        }
    }
    Ok(())
}

/// Dot product with four accumulators (vectorizes; the plain fold does not).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (u, v) in (&mut ca).zip(&mut cb) {
        for i in 0..4 {
            s[i] += u[i] * v[i];
        }
    }
    let mut t = (s[0] + s[1]) + (s[2] + s[3]);
    for (u, v) in ca.remainder().iter().zip(cb.remainder()) {
        t += u * v;
    }
    t
}

/// `y += a·x`.
#[inline]
fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// Linear least squares `min ‖A c − b‖` by Householder QR, fed row by row and
/// processed in blocks: the upper-triangular `R` (p × p, row-major) and `Qᵀb`
/// are updated with each block of rows stacked below them.
struct StreamingQr {
    p: usize,
    r: Vec<f64>,
    qtb: Vec<f64>,
    col_norm2: Vec<f64>,
    /// Current block, column-major `BLOCK_ROWS × p`.
    w: Vec<f64>,
    wb: Vec<f64>,
    rows: usize,
}

impl StreamingQr {
    fn new(p: usize) -> Self {
        StreamingQr {
            p,
            r: vec![0.0; p * p],
            qtb: vec![0.0; p],
            col_norm2: vec![0.0; p],
            w: vec![0.0; BLOCK_ROWS * p],
            wb: vec![0.0; BLOCK_ROWS],
            rows: 0,
        }
    }

    fn push_row(&mut self, row: &[f64], rhs: f64) {
        let i = self.rows;
        for (j, &a) in row.iter().enumerate() {
            self.w[j * BLOCK_ROWS + i] = a;
            self.col_norm2[j] += a * a;
        }
        self.wb[i] = rhs;
        self.rows += 1;
        if self.rows == BLOCK_ROWS {
            self.flush();
        }
    }

    /// Annihilate the current block against `R` (one Householder reflector per
    /// column, acting on row `k` of `R` and the block's rows).
    fn flush(&mut self) {
        let (p, nb) = (self.p, self.rows);
        if nb == 0 {
            return;
        }
        for k in 0..p {
            let (wl, wr) = self.w.split_at_mut((k + 1) * BLOCK_ROWS);
            let v = &mut wl[k * BLOCK_ROWS..k * BLOCK_ROWS + nb];
            let xnorm2 = dot(v, v);
            if xnorm2 == 0.0 {
                continue; // already zero below R: reflector is the identity
            }
            let alpha = self.r[k * p + k];
            let norm = (alpha * alpha + xnorm2).sqrt();
            let beta = if alpha >= 0.0 { -norm } else { norm };
            let tau = (beta - alpha) / beta;
            let scale = 1.0 / (alpha - beta);
            v.iter_mut().for_each(|e| *e *= scale);
            self.r[k * p + k] = beta;
            let rrow = &mut self.r[k * p..(k + 1) * p];
            for (jj, wj) in wr.chunks_exact_mut(BLOCK_ROWS).enumerate() {
                let j = k + 1 + jj;
                let wj = &mut wj[..nb];
                let s = tau * (rrow[j] + dot(v, wj));
                rrow[j] -= s;
                axpy(wj, -s, v);
            }
            let wb = &mut self.wb[..nb];
            let s = tau * (self.qtb[k] + dot(v, wb));
            self.qtb[k] -= s;
            axpy(wb, -s, v);
        }
        self.rows = 0;
    }

    /// Finish and back-substitute; `Err(k)` if column `k` is (numerically)
    /// linearly dependent on the previous ones.
    fn solve(mut self) -> Result<Vec<f64>, usize> {
        self.flush();
        let p = self.p;
        for k in 0..p {
            let cn = self.col_norm2[k].sqrt();
            let rkk = self.r[k * p + k].abs();
            if cn == 0.0 || rkk.is_nan() || rkk <= RANK_TOLERANCE * cn {
                return Err(k);
            }
        }
        let mut x = vec![0.0; p];
        for k in (0..p).rev() {
            let row = &self.r[k * p..(k + 1) * p];
            let s = self.qtb[k] - dot(&row[k + 1..], &x[k + 1..]);
            x[k] = s / row[k];
        }
        Ok(x)
    }
}

/// Least-squares fit of a polynomial of total degree `order` to the lengths
/// and moment arms of `samples`, jointly, with equal weights.
///
/// Each sample contributes `1 + n` rows: `Σ_t c_t φ_t(q) = l` and, for each
/// coordinate `i`, `Σ_t c_t (−∂φ_t/∂q_i)(q) = r_i`. Lengths and moment arms
/// are both in metres (for rotational coordinates in radians), so an error of
/// 1 mm counts the same in either; see [`fit_weighted`] to change that. The
/// coordinate box is the range of `q` over the samples. Requires at least as
/// many samples as terms ([`n_terms`]`(n, order)`), finite data, consistent
/// dimensions and a non-degenerate range of every coordinate.
pub fn fit(samples: &[MtuSample], order: usize) -> Result<PolySurrogate, SurrogateError> {
    fit_weighted(samples, order, 1.0)
}

/// [`fit`] with the moment-arm rows weighted by `moment_arm_weight` relative to
/// the length rows (1 = equal weights; 0 = fit lengths only).
pub fn fit_weighted(samples: &[MtuSample], order: usize, moment_arm_weight: f64) -> Result<PolySurrogate, SurrogateError> {
    if !(moment_arm_weight.is_finite() && moment_arm_weight >= 0.0) {
        return Err(SurrogateError::InvalidArgument(format!("moment_arm_weight must be finite and ≥ 0, got {moment_arm_weight}")));
    }
    let first = samples.first().ok_or(SurrogateError::NoSamples)?;
    let n = first.q.len();
    if n > MAX_COORDINATES {
        return Err(SurrogateError::TooManyCoordinates { coordinates: n });
    }
    check_samples(samples, n)?;
    if order > MAX_ORDER {
        return Err(SurrogateError::OrderTooHigh { order });
    }
    let p = n_terms(n, order);
    if p > MAX_TERMS {
        return Err(SurrogateError::TooManyTerms { order, terms: p, max: MAX_TERMS });
    }
    if samples.len() < p {
        return Err(SurrogateError::TooFewSamples { order, samples: samples.len(), terms: p });
    }

    // Training box.
    let mut lo = first.q.clone();
    let mut hi = first.q.clone();
    for s in samples {
        for i in 0..n {
            lo[i] = lo[i].min(s.q[i]);
            hi[i] = hi[i].max(s.q[i]);
        }
    }
    if order > 0 {
        for i in 0..n {
            let scale = lo[i].abs().max(hi[i].abs()).max(1.0);
            if hi[i] - lo[i] <= 1e-12 * scale {
                return Err(SurrogateError::DegenerateCoordinate { coordinate: i, value: lo[i] });
            }
        }
    }
    let (center, inv_half_width) = box_scaling(&lo, &hi);
    let exponents = exponent_table(n, order);

    let d1 = order + 1;
    let mut pw = vec![0.0; n * d1];
    let mut row = vec![0.0; p];
    let mut qr = StreamingQr::new(p);
    for s in samples {
        for i in 0..n {
            let x = (s.q[i] - center[i]) * inv_half_width[i];
            let mut v = 1.0;
            for k in 0..d1 {
                pw[i * d1 + k] = v;
                v *= x;
            }
        }
        // Length row.
        for (t, r) in row.iter_mut().enumerate() {
            let e = &exponents[t * n..(t + 1) * n];
            *r = (0..n).map(|i| pw[i * d1 + e[i] as usize]).product();
        }
        qr.push_row(&row, s.length);
        if moment_arm_weight == 0.0 {
            continue;
        }
        // Moment-arm rows: −w ∂φ/∂q_j = −w (1/h_j) ∂φ/∂x_j.
        for j in 0..n {
            let f = -moment_arm_weight * inv_half_width[j];
            for (t, r) in row.iter_mut().enumerate() {
                let e = &exponents[t * n..(t + 1) * n];
                let ej = e[j] as usize;
                *r = if ej == 0 {
                    0.0
                } else {
                    let mut d = f * ej as f64 * pw[j * d1 + ej - 1];
                    for i in (0..n).filter(|&i| i != j) {
                        d *= pw[i * d1 + e[i] as usize];
                    }
                    d
                };
            }
            qr.push_row(&row, moment_arm_weight * s.moment_arms[j]);
        }
    }
    let coefficients = qr.solve().map_err(|k| SurrogateError::RankDeficient { order, term: exponents[k * n..(k + 1) * n].to_vec() })?;
    if !coefficients.iter().all(|v| v.is_finite()) {
        return Err(SurrogateError::NonFiniteFit { order });
    }
    Ok(PolySurrogate { n, order, exponents, coefficients, lo, hi, center, inv_half_width })
}

/// Accuracy of a surrogate on a sample set (validation set for [`fit_auto`]).
/// Moment-arm figures are taken over all samples and coordinates (0 when the
/// muscle spans no coordinate).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FitQuality {
    pub order: usize,
    /// RMS length error (m).
    pub length_rms: f64,
    /// Largest absolute length error (m).
    pub length_max: f64,
    /// RMS moment-arm error (m).
    pub moment_arm_rms: f64,
    /// Largest absolute moment-arm error (m).
    pub moment_arm_max: f64,
}

impl FitQuality {
    /// The larger of the length and moment-arm RMS errors.
    pub fn worst_rms(&self) -> f64 {
        self.length_rms.max(self.moment_arm_rms)
    }
}

/// Everything [`fit_auto_report`] tried.
#[derive(Clone, Debug)]
pub struct AutoFit {
    /// The chosen surrogate: the lowest order meeting the tolerance, or else
    /// the one with the smallest [`FitQuality::worst_rms`].
    pub surrogate: PolySurrogate,
    pub quality: FitQuality,
    /// Whether `quality` meets the tolerance (both RMS errors ≤ tolerance).
    pub tolerance_reached: bool,
    /// Validation quality of every order fitted, in increasing order.
    pub tried: Vec<FitQuality>,
    /// Orders not fitted and why (too many terms, too few samples, rank deficiency).
    pub skipped: Vec<(usize, SurrogateError)>,
}

/// Choose the lowest order in `orders` whose validation RMS errors of lengths
/// and of moment arms are both ≤ `tolerance` (m). If no order reaches it,
/// return the order with the smallest worst RMS and `false` as the third value.
///
/// Orders with more than [`AUTO_MAX_TERMS`] terms, or with fewer than
/// [`AUTO_SAMPLES_PER_TERM`] training samples per term, are skipped, as are
/// orders whose fit fails (e.g. rank deficiency). Errors on invalid input
/// (validated as in [`fit`]; the validation set must span the same
/// coordinates), an empty range, or when no order could be fitted.
pub fn fit_auto(
    training: &[MtuSample],
    validation: &[MtuSample],
    orders: RangeInclusive<usize>,
    tolerance: f64,
) -> Result<(PolySurrogate, FitQuality, bool), SurrogateError> {
    let a = fit_auto_report(training, validation, orders, tolerance)?;
    Ok((a.surrogate, a.quality, a.tolerance_reached))
}

/// [`fit_auto`] returning the validation quality of every order tried and the
/// reasons for skipped orders.
pub fn fit_auto_report(
    training: &[MtuSample],
    validation: &[MtuSample],
    orders: RangeInclusive<usize>,
    tolerance: f64,
) -> Result<AutoFit, SurrogateError> {
    if tolerance.is_nan() || tolerance < 0.0 {
        return Err(SurrogateError::InvalidArgument(format!("tolerance must be ≥ 0, got {tolerance}")));
    }
    if orders.is_empty() {
        return Err(SurrogateError::InvalidArgument(format!("empty order range {orders:?}")));
    }
    let first = training.first().ok_or(SurrogateError::NoSamples)?;
    let n = first.q.len();
    if n > MAX_COORDINATES {
        return Err(SurrogateError::TooManyCoordinates { coordinates: n });
    }
    check_samples(training, n)?;
    if validation.is_empty() {
        return Err(SurrogateError::NoSamples);
    }
    check_samples(validation, n)?;

    let mut tried = Vec::new();
    let mut skipped = Vec::new();
    let mut best: Option<(PolySurrogate, FitQuality)> = None;
    for order in orders {
        let p = n_terms(n, order);
        if p > AUTO_MAX_TERMS {
            skipped.push((order, SurrogateError::TooManyTerms { order, terms: p, max: AUTO_MAX_TERMS }));
            continue;
        }
        if training.len() < AUTO_SAMPLES_PER_TERM * p {
            skipped.push((order, SurrogateError::TooFewSamples { order, samples: training.len(), terms: p }));
            continue;
        }
        let s = match fit(training, order) {
            Ok(s) => s,
            Err(e) => {
                skipped.push((order, e));
                continue;
            }
        };
        let q = s.quality(validation)?;
        tried.push(q);
        if q.length_rms <= tolerance && q.moment_arm_rms <= tolerance {
            return Ok(AutoFit { surrogate: s, quality: q, tolerance_reached: true, tried, skipped });
        }
        if best.as_ref().is_none_or(|(_, b)| q.worst_rms() < b.worst_rms()) {
            best = Some((s, q));
        }
    }
    match best {
        Some((surrogate, quality)) => Ok(AutoFit { surrogate, quality, tolerance_reached: false, tried, skipped }),
        None => Err(SurrogateError::NoOrderFitted { reasons: skipped }),
    }
}

/// First `k` primes.
fn primes(k: usize) -> Vec<u64> {
    let mut ps: Vec<u64> = Vec::with_capacity(k);
    let mut c = 2u64;
    while ps.len() < k {
        if ps.iter().take_while(|&&p| p * p <= c).all(|&p| !c.is_multiple_of(p)) {
            ps.push(c);
        }
        c += 1;
    }
    ps
}

/// Radical inverse of `i` in base `b` with the digit permutation `d ↦ (b − d) mod b`
/// ("reverse Halton", Vandewoestyne & Cools 2006), which removes the
/// correlations of the plain Halton sequence between large prime bases.
fn reverse_radical_inverse(mut i: u64, b: u64) -> f64 {
    let inv_b = 1.0 / b as f64;
    let (mut f, mut r) = (inv_b, 0.0);
    while i > 0 {
        let d = i % b;
        if d != 0 {
            r += (b - d) as f64 * f;
        }
        i /= b;
        f *= inv_b;
    }
    r
}

/// `n` deterministic quasi-random points in the box `[lo_i, hi_i]`: points
/// `offset + 1, …, offset + n` of the (reverse-permuted) Halton sequence with
/// the first `lo.len()` primes as bases. Consecutive calls with `offset`
/// advanced by `n` continue the same sequence, so e.g. a training set
/// `sample_box(lo, hi, n, 0)` and a validation set `sample_box(lo, hi, m, n)`
/// are disjoint and together as uniform as one set of `n + m` points.
///
/// # Panics
/// If `lo.len() != hi.len()`.
pub fn sample_box(lo: &[f64], hi: &[f64], n: usize, offset: usize) -> Vec<Vec<f64>> {
    assert_eq!(lo.len(), hi.len(), "sample_box: lo and hi differ in length");
    let bases = primes(lo.len());
    (0..n)
        .map(|k| {
            let idx = (offset + k + 1) as u64;
            bases.iter().enumerate().map(|(d, &b)| lo[d] + (hi[d] - lo[d]) * reverse_radical_inverse(idx, b)).collect()
        })
        .collect()
}

#[cfg(test)]
#[allow(clippy::needless_range_loop, clippy::reversed_empty_ranges)]
mod tests {
    use super::*;
    use num_dual::Dual64;

    /// Reference polynomial in *raw* coordinates: Σ a_t Π q_i^{e_i}, with its gradient.
    struct RawPoly {
        n: usize,
        exps: Vec<Vec<u8>>,
        coef: Vec<f64>,
    }

    impl RawPoly {
        fn eval(&self, q: &[f64]) -> (f64, Vec<f64>) {
            let mut l = 0.0;
            let mut g = vec![0.0; self.n];
            for (e, a) in self.exps.iter().zip(&self.coef) {
                let m: f64 = (0..self.n).map(|i| q[i].powi(e[i] as i32)).product();
                l += a * m;
                for j in 0..self.n {
                    if e[j] > 0 {
                        let mut d = a * e[j] as f64 * q[j].powi(e[j] as i32 - 1);
                        for i in (0..self.n).filter(|&i| i != j) {
                            d *= q[i].powi(e[i] as i32);
                        }
                        g[j] += d;
                    }
                }
            }
            (l, g)
        }

        fn sample(&self, q: Vec<f64>) -> MtuSample {
            let (length, g) = self.eval(&q);
            MtuSample { q, length, moment_arms: g.iter().map(|d| -d).collect() }
        }
    }

    /// Deterministic pseudo-random numbers in [-1, 1] (xorshift).
    fn rng(seed: &mut u64) -> f64 {
        *seed ^= *seed << 13;
        *seed ^= *seed >> 7;
        *seed ^= *seed << 17;
        (*seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    fn random_poly(n: usize, order: usize, seed: u64) -> RawPoly {
        let mut s = seed;
        let table = exponent_table(n, order);
        let exps: Vec<Vec<u8>> = table.chunks(n.max(1)).take(n_terms(n, order)).map(|c| c.to_vec()).collect();
        let exps = if n == 0 { vec![vec![]] } else { exps };
        let coef = exps.iter().map(|_| 0.05 * rng(&mut s)).collect();
        RawPoly { n, exps, coef }
    }

    fn samples_of(f: impl Fn(&[f64]) -> (f64, Vec<f64>), lo: &[f64], hi: &[f64], n: usize, off: usize) -> Vec<MtuSample> {
        sample_box(lo, hi, n, off)
            .into_iter()
            .map(|q| {
                let (length, moment_arms) = f(&q);
                MtuSample { q, length, moment_arms }
            })
            .collect()
    }

    /// Naive evaluation from the exponent table, to check the Horner scheme.
    fn naive(s: &PolySurrogate, q: &[f64]) -> f64 {
        let x: Vec<f64> = (0..s.n).map(|i| (q[i] - s.center[i]) * s.inv_half_width[i]).collect();
        (0..s.n_terms())
            .map(|t| {
                let e = s.exponents(t);
                s.coefficients[t] * (0..s.n).map(|i| x[i].powi(e[i] as i32)).product::<f64>()
            })
            .sum()
    }

    #[test]
    fn term_counts_and_table() {
        assert_eq!(n_terms(0, 5), 1);
        assert_eq!(n_terms(1, 9), 10);
        assert_eq!(n_terms(4, 9), 715);
        assert_eq!(n_terms(4, 7), 330);
        assert_eq!(n_terms(6, 6), 924);
        for (n, d) in [(0, 3), (1, 4), (2, 3), (3, 5), (5, 2)] {
            let t = exponent_table(n, d);
            assert_eq!(t.len(), n * n_terms(n, d));
            if n > 0 {
                let rows: Vec<&[u8]> = t.chunks(n).collect();
                assert_eq!(rows[0][0] as usize, d);
                assert!(rows.last().unwrap().iter().all(|&e| e == 0));
                assert!(rows.windows(2).all(|w| w[0] > w[1]), "strictly descending lex");
                assert!(rows.iter().all(|r| r.iter().map(|&e| e as usize).sum::<usize>() <= d));
            }
        }
    }

    #[test]
    fn horner_matches_naive_evaluation() {
        for (n, d) in [(1, 6), (2, 5), (3, 4), (4, 3), (5, 2)] {
            let p = n_terms(n, d);
            let mut seed = 7 + n as u64;
            let coef = (0..p).map(|_| rng(&mut seed)).collect();
            let lo: Vec<f64> = (0..n).map(|i| -1.0 - 0.1 * i as f64).collect();
            let hi: Vec<f64> = (0..n).map(|i| 0.5 + 0.3 * i as f64).collect();
            let s = PolySurrogate::from_parts(lo.clone(), hi.clone(), d, coef).unwrap();
            for q in sample_box(&lo, &hi, 20, 3) {
                let a = s.length(&q);
                assert!((a - naive(&s, &q)).abs() < 1e-12, "n={n} d={d}");
                let mut ma = vec![0.0; n];
                assert!((s.length_and_moment_arms(&q, &mut ma) - a).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn exact_recovery_of_a_polynomial() {
        for (n, d, lo, hi) in [
            (1, 5, vec![-2.0], vec![0.5]),
            (2, 6, vec![-1.0, 0.0], vec![1.2, 2.0]),
            (3, 4, vec![-0.5, -1.0, 0.2], vec![0.5, 1.5, 0.9]),
            (4, 3, vec![-1.0, -0.3, 0.0, -0.7], vec![0.6, 1.0, 2.0, 0.7]),
        ] {
            let poly = random_poly(n, d, 42 + n as u64);
            let mut train: Vec<MtuSample> = sample_box(&lo, &hi, 2 * n_terms(n, d), 0).into_iter().map(|q| poly.sample(q)).collect();
            train.iter_mut().for_each(|s| s.length += 0.3);
            let s = fit(&train, d).unwrap();
            assert_eq!((s.n_coordinates(), s.order(), s.n_terms()), (n, d, n_terms(n, d)));
            let mut ma = vec![0.0; n];
            for q in sample_box(&lo, &hi, 50, 1000) {
                let want = poly.sample(q.clone());
                let l = s.length_and_moment_arms(&q, &mut ma);
                assert!((l - want.length - 0.3).abs() < 1e-12, "n={n}: {l} vs {}", want.length + 0.3);
                for j in 0..n {
                    assert!((ma[j] - want.moment_arms[j]).abs() < 1e-12, "n={n} j={j}");
                }
            }
            // Fitting with the lengths only recovers it as well.
            let s0 = fit_weighted(&train, d, 0.0).unwrap();
            let q = &train[3].q;
            assert!((s0.length(q) - train[3].length).abs() < 1e-11);
        }
    }

    fn smooth(q: &[f64]) -> (f64, Vec<f64>) {
        let (q0, q1) = (q[0], q[1]);
        let l = 0.3 + 0.02 * q0.sin() * (0.5 * q1).cos() + 0.01 * q0 * q1;
        let dl0 = 0.02 * q0.cos() * (0.5 * q1).cos() + 0.01 * q1;
        let dl1 = -0.01 * q0.sin() * (0.5 * q1).sin() + 0.01 * q0;
        (l, vec![-dl0, -dl1])
    }

    #[test]
    fn smooth_function_and_auto_order() {
        let (lo, hi) = ([-1.5, -1.0], [1.5, 2.0]);
        let train = samples_of(smooth, &lo, &hi, 200, 0);
        let val = samples_of(smooth, &lo, &hi, 100, 200);
        // Accuracy improves with the order and reaches well below 1 mm.
        let errs: Vec<f64> = (1..=9).map(|d| fit(&train, d).unwrap().quality(&val).unwrap().worst_rms()).collect();
        assert!(errs[8] < 1e-6, "order 9: {errs:?}");
        assert!(errs[1] > 1e-3, "order 2 should not reach 1 mm: {errs:?}");
        for tol in [1e-3, 1e-4, 1e-5] {
            let (s, q, ok) = fit_auto(&train, &val, 1..=9, tol).unwrap();
            assert!(ok);
            assert!(q.length_rms <= tol && q.moment_arm_rms <= tol);
            let want = errs.iter().position(|&e| e <= tol).unwrap() + 1;
            assert_eq!(s.order(), want, "tol {tol}: {errs:?}");
            assert_eq!(q.order, want);
            assert!(q.length_max >= q.length_rms && q.moment_arm_max >= q.moment_arm_rms);
        }
        // Unreachable tolerance: the best order is returned and flagged.
        let a = fit_auto_report(&train, &val, 1..=9, 1e-15).unwrap();
        assert!(!a.tolerance_reached);
        let best = a.tried.iter().map(|q| q.worst_rms()).fold(f64::INFINITY, f64::min);
        assert_eq!(a.quality.worst_rms(), best);
        // 200 samples / 3 per term: order 9 (55 terms) is skipped with 150 samples.
        let a = fit_auto_report(&train[..150], &val, 8..=9, 1e-15).unwrap();
        assert_eq!(a.tried.len(), 1);
        assert!(matches!(a.skipped[..], [(9, SurrogateError::TooFewSamples { .. })]));
        assert!(matches!(fit_auto(&train[..20], &val, 5..=9, 1e-3), Err(SurrogateError::NoOrderFitted { .. })));
    }

    #[test]
    fn dual_number_derivative_is_minus_moment_arm() {
        for (n, d) in [(1, 7), (2, 6), (3, 5), (4, 4)] {
            let p = n_terms(n, d);
            let mut seed = 99 + n as u64;
            let coef = (0..p).map(|_| 0.1 * rng(&mut seed)).collect();
            let lo: Vec<f64> = (0..n).map(|i| -1.2 + 0.2 * i as f64).collect();
            let hi: Vec<f64> = (0..n).map(|i| 0.3 + 0.5 * i as f64).collect();
            let s = PolySurrogate::from_parts(lo.clone(), hi.clone(), d, coef).unwrap();
            let mut ma = vec![0.0; n];
            for q in sample_box(&lo, &hi, 10, 0) {
                let l = s.length_and_moment_arms(&q, &mut ma);
                for j in 0..n {
                    let qd: Vec<Dual64> = (0..n).map(|i| Dual64::new(q[i], if i == j { 1.0 } else { 0.0 })).collect();
                    let ld = s.length(&qd);
                    assert!((ld.re - l).abs() < 1e-14);
                    assert!((ld.eps + ma[j]).abs() < 1e-12, "n={n} j={j}: {} vs {}", ld.eps, -ma[j]);
                }
                // And the analytic moment arms agree with central differences.
                for j in 0..n {
                    let h = 1e-6;
                    let (mut qp, mut qm) = (q.clone(), q.clone());
                    qp[j] += h;
                    qm[j] -= h;
                    let fd = (s.length(&qp) - s.length(&qm)) / (2.0 * h);
                    assert!((fd + ma[j]).abs() < 1e-7);
                }
            }
        }
    }

    #[test]
    fn zero_coordinates_is_a_constant() {
        let samples: Vec<MtuSample> = [0.30, 0.31, 0.29].iter().map(|&l| MtuSample { q: vec![], length: l, moment_arms: vec![] }).collect();
        let s = fit(&samples, 4).unwrap();
        assert_eq!((s.n_coordinates(), s.n_terms()), (0, 1));
        assert!((s.length::<f64>(&[]) - 0.30).abs() < 1e-15);
        assert!((s.length_and_moment_arms::<f64>(&[], &mut []) - 0.30).abs() < 1e-15);
        assert!((s.length::<Dual64>(&[]).re - 0.30).abs() < 1e-15);
        let (s, q, ok) = fit_auto(&samples, &samples, 3..=9, 0.01).unwrap();
        assert!(ok && s.order() == 3 && q.moment_arm_rms == 0.0);
        // One coordinate held fixed at order 0 is allowed too.
        let fixed = vec![MtuSample { q: vec![0.2], length: 0.3, moment_arms: vec![0.0] }];
        let s = fit(&fixed, 0).unwrap();
        assert!((s.length::<f64>(&[0.7]) - 0.3).abs() < 1e-15);
    }

    #[test]
    fn bad_input_is_rejected() {
        use SurrogateError::*;
        let poly = random_poly(2, 2, 5);
        let good: Vec<MtuSample> = sample_box(&[-1.0, -1.0], &[1.0, 1.0], 30, 0).into_iter().map(|q| poly.sample(q)).collect();
        assert!(fit(&good, 2).is_ok());
        assert_eq!(fit(&[], 2), Err(NoSamples));

        let mut bad = good.clone();
        bad[4].q[1] = f64::NAN;
        assert_eq!(fit(&bad, 2), Err(NonFinite { sample: 4, field: "q" }));
        let mut bad = good.clone();
        bad[2].length = f64::INFINITY;
        assert_eq!(fit(&bad, 2), Err(NonFinite { sample: 2, field: "length" }));
        let mut bad = good.clone();
        bad[7].moment_arms[0] = f64::NAN;
        assert_eq!(fit(&bad, 2), Err(NonFinite { sample: 7, field: "moment_arms" }));
        let mut bad = good.clone();
        bad[3].q.push(0.0);
        assert_eq!(fit(&bad, 2), Err(DimensionMismatch { sample: 3, field: "q", expected: 2, found: 3 }));
        let mut bad = good.clone();
        bad[5].moment_arms.pop();
        assert!(matches!(fit(&bad, 2), Err(DimensionMismatch { sample: 5, field: "moment_arms", .. })));

        assert_eq!(fit(&good[..20], 6).unwrap_err(), TooFewSamples { order: 6, samples: 20, terms: 28 });
        assert_eq!(fit(&good, MAX_ORDER + 1).unwrap_err(), OrderTooHigh { order: MAX_ORDER + 1 });
        assert!(matches!(fit(&good, 2 * MAX_ORDER), Err(OrderTooHigh { .. })));
        let big = vec![MtuSample { q: vec![0.0; 13], length: 0.3, moment_arms: vec![0.0; 13] }];
        assert_eq!(fit(&big, 1).unwrap_err(), TooManyCoordinates { coordinates: 13 });
        assert!(matches!(fit_weighted(&good, 2, -1.0), Err(InvalidArgument(_))));
        assert!(matches!(fit_weighted(&good, 2, f64::NAN), Err(InvalidArgument(_))));

        // A coordinate that never moves.
        let mut flat = good.clone();
        flat.iter_mut().for_each(|s| s.q[1] = 0.4);
        assert_eq!(fit(&flat, 2).unwrap_err(), DegenerateCoordinate { coordinate: 1, value: 0.4 });
        // Samples on the line q0 = q1: (q0 − q1)² is invisible to lengths and moment arms.
        let line: Vec<MtuSample> = (0..30)
            .map(|k| {
                let t = -1.0 + k as f64 / 15.0;
                poly.sample(vec![t, t])
            })
            .collect();
        assert!(fit(&line, 1).is_ok());
        assert!(matches!(fit(&line, 2), Err(RankDeficient { order: 2, .. })));

        // Absurd magnitudes fail cleanly.
        let mut huge = good.clone();
        huge[0].length = f64::MAX;
        huge[1].length = -f64::MAX;
        assert_eq!(fit(&huge, 2).unwrap_err(), NonFiniteFit { order: 2 });

        // fit_auto argument checks.
        assert!(matches!(fit_auto(&good, &good, 3..=2, 1e-3), Err(InvalidArgument(_))));
        assert!(matches!(fit_auto(&good, &good, 1..=2, f64::NAN), Err(InvalidArgument(_))));
        assert_eq!(fit_auto(&good, &[], 1..=2, 1e-3).unwrap_err(), NoSamples);
        let wrong = vec![MtuSample { q: vec![0.0], length: 0.3, moment_arms: vec![0.0] }];
        assert!(matches!(fit_auto(&good, &wrong, 1..=2, 1e-3), Err(DimensionMismatch { .. })));

        // from_parts checks.
        assert!(PolySurrogate::from_parts(vec![0.0], vec![1.0], 2, vec![1.0; 3]).is_ok());
        assert!(PolySurrogate::from_parts(vec![0.0], vec![1.0], 2, vec![1.0; 4]).is_err());
        assert!(PolySurrogate::from_parts(vec![0.0], vec![0.0], 2, vec![1.0; 3]).is_err());
        assert!(PolySurrogate::from_parts(vec![0.0], vec![1.0, 2.0], 2, vec![1.0; 3]).is_err());
        // Messages are readable.
        let msg = fit(&good[..20], 6).unwrap_err().to_string();
        assert!(msg.contains("28 terms") && msg.contains("20 samples"), "{msg}");
    }

    #[test]
    fn sample_box_is_deterministic_and_covers_the_box() {
        let (lo, hi) = ([-1.0, 0.0, 2.0], [1.0, 0.5, 3.0]);
        let a = sample_box(&lo, &hi, 400, 0);
        assert_eq!(a, sample_box(&lo, &hi, 400, 0));
        assert_eq!(a[100..], sample_box(&lo, &hi, 300, 100)[..]);
        for d in 0..3 {
            let v: Vec<f64> = a.iter().map(|p| p[d]).collect();
            assert!(v.iter().all(|&x| x >= lo[d] && x <= hi[d]));
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            assert!((mean - 0.5 * (lo[d] + hi[d])).abs() < 0.01 * (hi[d] - lo[d]));
            // Each tenth of the range holds close to a tenth of the points.
            for b in 0..10 {
                let (l, h) = (lo[d] + (hi[d] - lo[d]) * b as f64 / 10.0, lo[d] + (hi[d] - lo[d]) * (b + 1) as f64 / 10.0);
                let count = v.iter().filter(|&&x| x >= l && x < h).count();
                assert!((35..=45).contains(&count), "dim {d} bin {b}: {count}");
            }
        }
        assert!(sample_box(&[], &[], 3, 0).iter().all(|p| p.is_empty()));
        assert_eq!(primes(6), vec![2, 3, 5, 7, 11, 13]);
    }
}
