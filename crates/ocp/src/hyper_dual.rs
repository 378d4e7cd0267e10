//! A vector hyper-dual number with plain arrays, for the exact Hessian's
//! passes ([`crate::transcription`]'s `hessian` module).
//!
//! x = re + Σᵢ e1ᵢ ε₁ᵢ + Σⱼ e2ⱼ ε₂ⱼ + Σᵢⱼ e12ᵢⱼ ε₁ᵢ ε₂ⱼ with ε₁ᵢ² = ε₂ⱼ² = 0
//! (Fike & Alonso 2011, "The development of hyper-dual numbers for exact
//! second-derivative calculations"): seeding ε₁ on K inputs and ε₂ on K
//! others yields the K × K block of second derivatives in e12.
//!
//! The same algebra as num-dual's `HyperDualSVec64<K, K>`, stored and
//! computed differently: num-dual keeps each part as an `Option` of a
//! matrix and builds every term of a product as a temporary (the 648-byte
//! moves were 22 % of a 3D Hessian's profile); here each part is an array,
//! a product or chain rule is one fused loop per part, and a flag per part
//! says whether it may be nonzero, so that the parts known to be zero are
//! skipped as num-dual's `None` are (a value that depends on the ε₁ inputs
//! only has no ε₂ or ε₁ε₂ part). Parts whose flag is off hold zeros.
//!
//! Every operation is the chain rule for f(x): re = f(x₀), e1 = f′ e1ₓ,
//! e2 = f′ e2ₓ, e12 = f′ e12ₓ + f″ e1ₓ e2ₓᵀ, or its two-argument form.

use num_dual::{DualNum, DualStruct, Mappable};
use num_traits::{FromPrimitive, Inv, Num, One, Signed, Zero};
use std::fmt;
use std::iter::{Product, Sum};
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign};

const E1: u8 = 1;
const E2: u8 = 2;
const E12: u8 = 4;

/// A hyper-dual number with K1 first-direction and K2 second-direction
/// derivatives (see the module documentation).
#[derive(Clone, Copy)]
pub struct HyperDual<const K1: usize, const K2: usize = K1> {
    /// Value.
    pub re: f64,
    eps1: [f64; K1],
    eps2: [f64; K2],
    eps12: [[f64; K2]; K1],
    /// Which of e1, e2, e12 may be nonzero (E1 | E2 | E12).
    parts: u8,
}

impl<const K1: usize, const K2: usize> HyperDual<K1, K2> {
    /// A constant: all derivative parts zero.
    #[inline]
    pub fn constant(re: f64) -> Self {
        HyperDual { re, eps1: [0.0; K1], eps2: [0.0; K2], eps12: [[0.0; K2]; K1], parts: 0 }
    }

    /// Seed ∂/∂ε₁ᵢ = 1 (the value is the i-th input of the first chunk).
    #[inline]
    pub fn seed1(&mut self, i: usize) {
        self.eps1[i] = 1.0;
        self.parts |= E1;
    }

    /// Seed ∂/∂ε₂ⱼ = 1 (the value is the j-th input of the second chunk).
    #[inline]
    pub fn seed2(&mut self, j: usize) {
        self.eps2[j] = 1.0;
        self.parts |= E2;
    }

    /// ∂²/∂ε₁ᵢ∂ε₂ⱼ.
    #[inline]
    pub fn eps12(&self, i: usize, j: usize) -> f64 {
        self.eps12[i][j]
    }

    /// ∂/∂ε₁ᵢ.
    #[inline]
    pub fn eps1(&self, i: usize) -> f64 {
        self.eps1[i]
    }

    /// ∂/∂ε₂ⱼ.
    #[inline]
    pub fn eps2(&self, j: usize) -> f64 {
        self.eps2[j]
    }

    /// f(self) from f(re), f′(re), f″(re).
    #[inline]
    fn chain(&self, f0: f64, f1: f64, f2: f64) -> Self {
        let mut r = Self::constant(f0);
        let p = self.parts;
        if p & E1 != 0 {
            for i in 0..K1 {
                r.eps1[i] = f1 * self.eps1[i];
            }
        }
        if p & E2 != 0 {
            for j in 0..K2 {
                r.eps2[j] = f1 * self.eps2[j];
            }
        }
        let cross = p & E1 != 0 && p & E2 != 0;
        if p & E12 != 0 || cross {
            for i in 0..K1 {
                let a = f2 * self.eps1[i];
                for j in 0..K2 {
                    r.eps12[i][j] = f1 * self.eps12[i][j] + a * self.eps2[j];
                }
            }
        }
        r.parts = p | if cross { E12 } else { 0 };
        r
    }

    /// g(self, y) from g and its first and second partial derivatives at
    /// (self.re, y.re): (gx, gy) and (gxx, gxy, gyy).
    #[inline]
    fn chain2(&self, y: &Self, g: f64, d: (f64, f64), h: (f64, f64, f64)) -> Self {
        let x = self;
        let (gx, gy) = d;
        let (gxx, gxy, gyy) = h;
        let mut r = Self::constant(g);
        let p = x.parts | y.parts;
        if p & E1 != 0 {
            for i in 0..K1 {
                r.eps1[i] = gx * x.eps1[i] + gy * y.eps1[i];
            }
        }
        if p & E2 != 0 {
            for j in 0..K2 {
                r.eps2[j] = gx * x.eps2[j] + gy * y.eps2[j];
            }
        }
        if p & E12 != 0 || (p & E1 != 0 && p & E2 != 0) {
            for i in 0..K1 {
                let (ax, ay) = (gxx * x.eps1[i] + gxy * y.eps1[i], gxy * x.eps1[i] + gyy * y.eps1[i]);
                for j in 0..K2 {
                    r.eps12[i][j] = gx * x.eps12[i][j] + gy * y.eps12[i][j] + ax * x.eps2[j] + ay * y.eps2[j];
                }
            }
            r.parts = p | E12;
        } else {
            r.parts = p;
        }
        r
    }

    /// The product rule, self · other.
    #[inline]
    fn product(&self, o: &Self) -> Self {
        let (a, b) = (self, o);
        let mut r = Self::constant(a.re * b.re);
        let p = a.parts | b.parts;
        if p & E1 != 0 {
            for i in 0..K1 {
                r.eps1[i] = a.re * b.eps1[i] + b.re * a.eps1[i];
            }
        }
        if p & E2 != 0 {
            for j in 0..K2 {
                r.eps2[j] = a.re * b.eps2[j] + b.re * a.eps2[j];
            }
        }
        let cross = (a.parts & E1 != 0 && b.parts & E2 != 0) || (b.parts & E1 != 0 && a.parts & E2 != 0);
        if p & E12 != 0 || cross {
            for i in 0..K1 {
                let (a1, b1) = (a.eps1[i], b.eps1[i]);
                for j in 0..K2 {
                    r.eps12[i][j] = a.re * b.eps12[i][j] + b.re * a.eps12[i][j] + a1 * b.eps2[j] + b1 * a.eps2[j];
                }
            }
        }
        r.parts = p | if cross { E12 } else { 0 };
        r
    }

    /// self += s · other.
    #[inline]
    fn add_scaled_assign(&mut self, o: &Self, s: f64) {
        self.re += s * o.re;
        if o.parts & E1 != 0 {
            for i in 0..K1 {
                self.eps1[i] += s * o.eps1[i];
            }
        }
        if o.parts & E2 != 0 {
            for j in 0..K2 {
                self.eps2[j] += s * o.eps2[j];
            }
        }
        if o.parts & E12 != 0 {
            for i in 0..K1 {
                for j in 0..K2 {
                    self.eps12[i][j] += s * o.eps12[i][j];
                }
            }
        }
        self.parts |= o.parts;
    }

    /// Every part times s.
    #[inline]
    fn scale_assign(&mut self, s: f64) {
        self.re *= s;
        if self.parts & E1 != 0 {
            self.eps1.iter_mut().for_each(|v| *v *= s);
        }
        if self.parts & E2 != 0 {
            self.eps2.iter_mut().for_each(|v| *v *= s);
        }
        if self.parts & E12 != 0 {
            self.eps12.iter_mut().flatten().for_each(|v| *v *= s);
        }
    }
}

impl<const K1: usize, const K2: usize> fmt::Debug for HyperDual<K1, K2> {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.debug_struct("HyperDual")
            .field("re", &self.re)
            .field("eps1", &self.eps1)
            .field("eps2", &self.eps2)
            .field("eps12", &self.eps12)
            .finish()
    }
}

impl<const K1: usize, const K2: usize> fmt::Display for HyperDual<K1, K2> {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{} + {:?}ε1 + {:?}ε2 + {:?}ε1ε2", self.re, self.eps1, self.eps2, self.eps12)
    }
}

/// A hyper-dual number for a block of the Hessian on the diagonal, where
/// ε₁ and ε₂ are seeded on the same K inputs: then the ε₂ part equals the
/// ε₁ part and the ε₁ε₂ part is symmetric, so only ε₁ and the upper
/// triangle of ε₁ε₂ are kept (P = K(K+1)/2 entries, row by row) and
/// computed, against HyperDual<K>'s 2K + K² (Fike & Alonso 2011's algebra
/// with ε₁ = ε₂).
#[derive(Clone, Copy)]
pub struct SymHyperDual<const K: usize, const P: usize> {
    /// Value.
    pub re: f64,
    eps: [f64; K],
    /// ∂²/∂εᵢ∂εⱼ for i ≤ j, row i from i·K − i(i−1)/2.
    eps12: [f64; P],
    /// Which of ε, ε₁ε₂ may be nonzero (E1 | E12).
    parts: u8,
}

impl<const K: usize, const P: usize> SymHyperDual<K, P> {
    /// P is the size of K × K's upper triangle.
    const TRIANGLE: () = assert!(P == K * (K + 1) / 2, "SymHyperDual<K, P> needs P = K(K+1)/2");

    /// A constant: all derivative parts zero.
    #[inline]
    pub fn constant(re: f64) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::TRIANGLE;
        SymHyperDual { re, eps: [0.0; K], eps12: [0.0; P], parts: 0 }
    }

    /// Seed ∂/∂εᵢ = 1 (the value is the i-th input of the block).
    #[inline]
    pub fn seed(&mut self, i: usize) {
        self.eps[i] = 1.0;
        self.parts |= E1;
    }

    /// ∂²/∂εᵢ∂εⱼ (either order).
    #[inline]
    pub fn eps12(&self, i: usize, j: usize) -> f64 {
        let (i, j) = (i.min(j), i.max(j));
        self.eps12[i * K - i * (i + 1) / 2 + j]
    }

    /// ∂/∂εᵢ.
    #[inline]
    pub fn eps1(&self, i: usize) -> f64 {
        self.eps[i]
    }

    /// f(self) from f(re), f′(re), f″(re): e = f′ e, e12 = f′ e12 + f″ e eᵀ.
    #[inline]
    fn chain(&self, f0: f64, f1: f64, f2: f64) -> Self {
        let mut r = Self::constant(f0);
        let p = self.parts;
        if p & E1 != 0 {
            for i in 0..K {
                r.eps[i] = f1 * self.eps[i];
            }
        }
        if p & (E1 | E12) != 0 {
            let mut k = 0;
            for i in 0..K {
                let a = f2 * self.eps[i];
                for j in i..K {
                    r.eps12[k] = f1 * self.eps12[k] + a * self.eps[j];
                    k += 1;
                }
            }
        }
        r.parts = p | if p & E1 != 0 { E12 } else { 0 };
        r
    }

    /// g(self, y) from g and its first and second partial derivatives at
    /// (self.re, y.re): (gx, gy) and (gxx, gxy, gyy).
    #[inline]
    fn chain2(&self, y: &Self, g: f64, d: (f64, f64), h: (f64, f64, f64)) -> Self {
        let x = self;
        let (gx, gy) = d;
        let (gxx, gxy, gyy) = h;
        let mut r = Self::constant(g);
        let p = x.parts | y.parts;
        if p & E1 != 0 {
            for i in 0..K {
                r.eps[i] = gx * x.eps[i] + gy * y.eps[i];
            }
        }
        if p != 0 {
            let mut k = 0;
            for i in 0..K {
                let (ax, ay) = (gxx * x.eps[i] + gxy * y.eps[i], gxy * x.eps[i] + gyy * y.eps[i]);
                for j in i..K {
                    r.eps12[k] = gx * x.eps12[k] + gy * y.eps12[k] + ax * x.eps[j] + ay * y.eps[j];
                    k += 1;
                }
            }
        }
        r.parts = p | if p & E1 != 0 { E12 } else { 0 };
        r
    }

    /// The product rule, self · other.
    #[inline]
    fn product(&self, o: &Self) -> Self {
        let (a, b) = (self, o);
        let mut r = Self::constant(a.re * b.re);
        let p = a.parts | b.parts;
        if p & E1 != 0 {
            for i in 0..K {
                r.eps[i] = a.re * b.eps[i] + b.re * a.eps[i];
            }
        }
        let cross = a.parts & E1 != 0 && b.parts & E1 != 0;
        if p & E12 != 0 || cross {
            let mut k = 0;
            for i in 0..K {
                let (a1, b1) = (a.eps[i], b.eps[i]);
                for j in i..K {
                    r.eps12[k] = a.re * b.eps12[k] + b.re * a.eps12[k] + a1 * b.eps[j] + b1 * a.eps[j];
                    k += 1;
                }
            }
        }
        r.parts = p | if cross { E12 } else { 0 };
        r
    }

    /// self += s · other.
    #[inline]
    fn add_scaled_assign(&mut self, o: &Self, s: f64) {
        self.re += s * o.re;
        if o.parts & E1 != 0 {
            for i in 0..K {
                self.eps[i] += s * o.eps[i];
            }
        }
        if o.parts & E12 != 0 {
            for k in 0..P {
                self.eps12[k] += s * o.eps12[k];
            }
        }
        self.parts |= o.parts;
    }

    /// Every part times s.
    #[inline]
    fn scale_assign(&mut self, s: f64) {
        self.re *= s;
        if self.parts & E1 != 0 {
            self.eps.iter_mut().for_each(|v| *v *= s);
        }
        if self.parts & E12 != 0 {
            self.eps12.iter_mut().for_each(|v| *v *= s);
        }
    }
}

impl<const K: usize, const P: usize> fmt::Debug for SymHyperDual<K, P> {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.debug_struct("SymHyperDual").field("re", &self.re).field("eps", &self.eps).field("eps12", &self.eps12).finish()
    }
}

impl<const K: usize, const P: usize> fmt::Display for SymHyperDual<K, P> {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{} + {:?}ε + {:?}ε²", self.re, self.eps, self.eps12)
    }
}

/* One operator with another hyper-dual number, by value and by reference
 * (`[generics] Type`). */
macro_rules! binop {
    ([$($g:tt)*] $t:ty, $tr:ident, $f:ident, $body:expr) => {
        impl<$($g)*> $tr<&$t> for &$t {
            type Output = $t;
            #[inline]
            fn $f(self, o: &$t) -> $t {
                let op: fn(&$t, &$t) -> $t = $body;
                op(self, o)
            }
        }
        impl<$($g)*> $tr<&$t> for $t {
            type Output = $t;
            #[inline]
            fn $f(self, o: &$t) -> $t {
                (&self).$f(o)
            }
        }
        impl<$($g)*> $tr<$t> for &$t {
            type Output = $t;
            #[inline]
            fn $f(self, o: $t) -> $t {
                self.$f(&o)
            }
        }
        impl<$($g)*> $tr for $t {
            type Output = $t;
            #[inline]
            fn $f(self, o: $t) -> $t {
                (&self).$f(&o)
            }
        }
    };
}

macro_rules! assignop {
    ([$($g:tt)*] $t:ty, $tr:ident, $f:ident, $op:ident) => {
        impl<$($g)*> $tr for $t {
            #[inline]
            fn $f(&mut self, o: $t) {
                *self = (&*self).$op(&o);
            }
        }
        impl<$($g)*> $tr<&$t> for $t {
            #[inline]
            fn $f(&mut self, o: &$t) {
                *self = (&*self).$op(o);
            }
        }
    };
}

/* Everything but the representation, written once for both hyper-dual
 * types in terms of their `constant`, `chain`, `chain2`, `product`,
 * `add_scaled_assign` and `scale_assign` (`[generics] Type`): operators,
 * num-traits, and num-dual's `DualNum` (the elementary functions by their
 * first and second derivatives). */
macro_rules! hyper_dual_impls {
    ([$($g:tt)*] $t:ty) => {
        impl<$($g)*> $t {
            /// self + s · other.
            #[inline]
            fn add_scaled(&self, o: &Self, s: f64) -> Self {
                let mut r = *self;
                r.add_scaled_assign(o, s);
                r
            }
        }

        /* Comparisons on the value only, so that the code takes the branches the
         * f64 code takes. */
        impl<$($g)*> PartialEq for $t {
            #[inline]
            fn eq(&self, o: &Self) -> bool {
                self.re == o.re
            }
        }
        impl<$($g)*> PartialEq<f64> for $t {
            #[inline]
            fn eq(&self, o: &f64) -> bool {
                self.re == *o
            }
        }
        impl<$($g)*> PartialOrd for $t {
            #[inline]
            fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
                self.re.partial_cmp(&o.re)
            }
        }
        impl<$($g)*> PartialOrd<f64> for $t {
            #[inline]
            fn partial_cmp(&self, o: &f64) -> Option<std::cmp::Ordering> {
                self.re.partial_cmp(o)
            }
        }

        impl<$($g)*> From<f64> for $t {
            #[inline]
            fn from(x: f64) -> Self {
                Self::constant(x)
            }
        }

        /* Arithmetic with another hyper-dual number, by value and by reference. */
                binop!([$($g)*] $t, Add, add, |a, b| a.add_scaled(b, 1.0));
                binop!([$($g)*] $t, Sub, sub, |a, b| a.add_scaled(b, -1.0));
                binop!([$($g)*] $t, Mul, mul, |a, b| a.product(b));
                binop!([$($g)*] $t, Div, div, |a, b| a.product(&b.recip()));
                // x mod y = x − y·trunc(x/y); trunc is piecewise constant.
                binop!([$($g)*] $t, Rem, rem, |a, b| a.add_scaled(b, -(a.re / b.re).trunc()));
                assignop!([$($g)*] $t, MulAssign, mul_assign, mul);
                assignop!([$($g)*] $t, DivAssign, div_assign, div);
                assignop!([$($g)*] $t, RemAssign, rem_assign, rem);

        impl<$($g)*> AddAssign for $t {
            #[inline]
            fn add_assign(&mut self, o: $t) {
                self.add_scaled_assign(&o, 1.0);
            }
        }
        impl<$($g)*> AddAssign<&$t> for $t {
            #[inline]
            fn add_assign(&mut self, o: &$t) {
                self.add_scaled_assign(o, 1.0);
            }
        }
        impl<$($g)*> SubAssign for $t {
            #[inline]
            fn sub_assign(&mut self, o: $t) {
                self.add_scaled_assign(&o, -1.0);
            }
        }
        impl<$($g)*> SubAssign<&$t> for $t {
            #[inline]
            fn sub_assign(&mut self, o: &$t) {
                self.add_scaled_assign(o, -1.0);
            }
        }

        /* Arithmetic with an f64. */
        impl<$($g)*> Add<f64> for $t {
            type Output = Self;
            #[inline]
            fn add(mut self, o: f64) -> Self {
                self.re += o;
                self
            }
        }
        impl<$($g)*> Sub<f64> for $t {
            type Output = Self;
            #[inline]
            fn sub(mut self, o: f64) -> Self {
                self.re -= o;
                self
            }
        }
        impl<$($g)*> Mul<f64> for $t {
            type Output = Self;
            #[inline]
            fn mul(mut self, o: f64) -> Self {
                self.scale_assign(o);
                self
            }
        }
        impl<$($g)*> Div<f64> for $t {
            type Output = Self;
            #[inline]
            fn div(mut self, o: f64) -> Self {
                self.scale_assign(1.0 / o);
                self
            }
        }
        impl<$($g)*> Rem<f64> for $t {
            type Output = Self;
            #[inline]
            fn rem(mut self, o: f64) -> Self {
                self.re %= o;
                self
            }
        }
        impl<$($g)*> AddAssign<f64> for $t {
            #[inline]
            fn add_assign(&mut self, o: f64) {
                self.re += o;
            }
        }
        impl<$($g)*> SubAssign<f64> for $t {
            #[inline]
            fn sub_assign(&mut self, o: f64) {
                self.re -= o;
            }
        }
        impl<$($g)*> MulAssign<f64> for $t {
            #[inline]
            fn mul_assign(&mut self, o: f64) {
                self.scale_assign(o);
            }
        }
        impl<$($g)*> DivAssign<f64> for $t {
            #[inline]
            fn div_assign(&mut self, o: f64) {
                self.scale_assign(1.0 / o);
            }
        }
        impl<$($g)*> RemAssign<f64> for $t {
            #[inline]
            fn rem_assign(&mut self, o: f64) {
                self.re %= o;
            }
        }

        impl<$($g)*> Neg for $t {
            type Output = Self;
            #[inline]
            fn neg(mut self) -> Self {
                self.scale_assign(-1.0);
                self
            }
        }
        impl<$($g)*> Neg for &$t {
            type Output = $t;
            #[inline]
            fn neg(self) -> $t {
                -*self
            }
        }

        impl<$($g)*> Zero for $t {
            #[inline]
            fn zero() -> Self {
                Self::constant(0.0)
            }
            #[inline]
            fn is_zero(&self) -> bool {
                self.re == 0.0
            }
        }
        impl<$($g)*> One for $t {
            #[inline]
            fn one() -> Self {
                Self::constant(1.0)
            }
        }

        impl<$($g)*> Num for $t {
            type FromStrRadixErr = <f64 as Num>::FromStrRadixErr;
            /// A constant parsed from its value.
            fn from_str_radix(s: &str, radix: u32) -> Result<Self, Self::FromStrRadixErr> {
                f64::from_str_radix(s, radix).map(Self::constant)
            }
        }

        impl<$($g)*> Signed for $t {
            #[inline]
            fn abs(&self) -> Self {
                if self.re.is_sign_negative() {
                    -*self
                } else {
                    *self
                }
            }
            #[inline]
            fn abs_sub(&self, o: &Self) -> Self {
                if self.re > o.re {
                    self - o
                } else {
                    Self::zero()
                }
            }
            #[inline]
            fn signum(&self) -> Self {
                Self::constant(if self.re > 0.0 {
                    1.0
                } else if self.re == 0.0 {
                    0.0
                } else {
                    -1.0
                })
            }
            #[inline]
            fn is_positive(&self) -> bool {
                self.re > 0.0
            }
            #[inline]
            fn is_negative(&self) -> bool {
                self.re < 0.0
            }
        }

        impl<$($g)*> Inv for $t {
            type Output = Self;
            #[inline]
            fn inv(self) -> Self {
                self.recip()
            }
        }

        impl<$($g)*> Sum for $t {
            fn sum<I: Iterator<Item = Self>>(iter: I) -> Self {
                iter.fold(Self::zero(), |acc, x| acc + x)
            }
        }
        impl<'a, $($g)*> Sum<&'a $t> for $t {
            fn sum<I: Iterator<Item = &'a $t>>(iter: I) -> Self {
                iter.fold(Self::zero(), |acc, x| acc + x)
            }
        }
        impl<$($g)*> Product for $t {
            fn product<I: Iterator<Item = Self>>(iter: I) -> Self {
                iter.fold(Self::one(), |acc, x| acc * x)
            }
        }
        impl<'a, $($g)*> Product<&'a $t> for $t {
            fn product<I: Iterator<Item = &'a $t>>(iter: I) -> Self {
                iter.fold(Self::one(), |acc, x| acc * x)
            }
        }

        impl<$($g)*> FromPrimitive for $t {
            fn from_i64(n: i64) -> Option<Self> {
                f64::from_i64(n).map(Self::constant)
            }
            fn from_u64(n: u64) -> Option<Self> {
                f64::from_u64(n).map(Self::constant)
            }
            fn from_f64(n: f64) -> Option<Self> {
                Some(Self::constant(n))
            }
        }

        impl<$($g)*> DualStruct for $t {
            type Real = f64;
            type Inner = f64;
            #[inline]
            fn re(&self) -> f64 {
                self.re
            }
            #[inline]
            fn from_inner(inner: &f64) -> Self {
                Self::constant(*inner)
            }
        }

        impl<$($g)*> Mappable<Self> for $t {
            type Output<O> = O;
            #[inline]
            fn map_dual<G: Fn(Self) -> O, O>(self, g: G) -> O {
                g(self)
            }
        }

        impl<$($g)*> DualNum for $t {
            type Primitive = f64;
            const NDERIV: usize = 2;
            type InnerDual = f64;

            #[inline]
            fn from_re(re: f64) -> Self {
                Self::constant(re)
            }
            #[inline]
            fn scale(mut self, factor: &f64) -> Self {
                self.scale_assign(*factor);
                self
            }
            #[inline]
            fn recip(&self) -> Self {
                let f0 = 1.0 / self.re;
                self.chain(f0, -f0 * f0, 2.0 * f0 * f0 * f0)
            }
            #[inline]
            fn powi(&self, n: i32) -> Self {
                match n {
                    0 => Self::one(),
                    1 => *self,
                    2 => self.product(self),
                    _ => {
                        let x = self.re;
                        let p = x.powi(n - 2);
                        let nf = n as f64;
                        self.chain(p * x * x, nf * p * x, nf * (nf - 1.0) * p)
                    }
                }
            }
            #[inline]
            fn powf(&self, n: f64) -> Self {
                if n == 0.0 {
                    return Self::one();
                }
                if n == 1.0 {
                    return *self;
                }
                let x = self.re;
                self.chain(x.powf(n), n * x.powf(n - 1.0), n * (n - 1.0) * x.powf(n - 2.0))
            }
            #[inline]
            fn sqrt(&self) -> Self {
                let f0 = self.re.sqrt();
                let f1 = 0.5 / f0;
                self.chain(f0, f1, -0.5 * f1 / self.re)
            }
            #[inline]
            fn cbrt(&self) -> Self {
                let f0 = self.re.cbrt();
                let f1 = f0 / (3.0 * self.re);
                self.chain(f0, f1, -2.0 * f1 / (3.0 * self.re))
            }
            #[inline]
            fn exp(&self) -> Self {
                let f = self.re.exp();
                self.chain(f, f, f)
            }
            #[inline]
            fn exp2(&self) -> Self {
                let f = self.re.exp2();
                let l = std::f64::consts::LN_2;
                self.chain(f, l * f, l * l * f)
            }
            #[inline]
            fn exp_m1(&self) -> Self {
                let f = self.re.exp();
                self.chain(self.re.exp_m1(), f, f)
            }
            #[inline]
            fn ln(&self) -> Self {
                let f1 = 1.0 / self.re;
                self.chain(self.re.ln(), f1, -f1 * f1)
            }
            #[inline]
            fn log(&self, base: f64) -> Self {
                let f1 = 1.0 / (self.re * base.ln());
                self.chain(self.re.log(base), f1, -f1 / self.re)
            }
            #[inline]
            fn log2(&self) -> Self {
                let f1 = 1.0 / (self.re * std::f64::consts::LN_2);
                self.chain(self.re.log2(), f1, -f1 / self.re)
            }
            #[inline]
            fn log10(&self) -> Self {
                let f1 = 1.0 / (self.re * std::f64::consts::LN_10);
                self.chain(self.re.log10(), f1, -f1 / self.re)
            }
            #[inline]
            fn ln_1p(&self) -> Self {
                let f1 = 1.0 / (1.0 + self.re);
                self.chain(self.re.ln_1p(), f1, -f1 * f1)
            }
            #[inline]
            fn sin(&self) -> Self {
                let (s, c) = self.re.sin_cos();
                self.chain(s, c, -s)
            }
            #[inline]
            fn cos(&self) -> Self {
                let (s, c) = self.re.sin_cos();
                self.chain(c, -s, -c)
            }
            #[inline]
            fn tan(&self) -> Self {
                let t = self.re.tan();
                let f1 = 1.0 + t * t;
                self.chain(t, f1, 2.0 * t * f1)
            }
            #[inline]
            fn sin_cos(&self) -> (Self, Self) {
                let (s, c) = self.re.sin_cos();
                (self.chain(s, c, -s), self.chain(c, -s, -c))
            }
            #[inline]
            fn asin(&self) -> Self {
                let x = self.re;
                let f1 = 1.0 / (1.0 - x * x).sqrt();
                self.chain(x.asin(), f1, x * f1 * f1 * f1)
            }
            #[inline]
            fn acos(&self) -> Self {
                let x = self.re;
                let f1 = 1.0 / (1.0 - x * x).sqrt();
                self.chain(x.acos(), -f1, -x * f1 * f1 * f1)
            }
            #[inline]
            fn atan(&self) -> Self {
                let x = self.re;
                let f1 = 1.0 / (1.0 + x * x);
                self.chain(x.atan(), f1, -2.0 * x * f1 * f1)
            }
            /// atan2(self, x): ∂/∂y = x/r², ∂/∂x = −y/r², ∂²/∂y² = −2xy/r⁴,
            /// ∂²/∂y∂x = (y² − x²)/r⁴, ∂²/∂x² = 2xy/r⁴ (r² = x² + y²).
            #[inline]
            fn atan2(&self, other: Self) -> Self {
                let (y, x) = (self.re, other.re);
                let r2 = x * x + y * y;
                let r4 = r2 * r2;
                self.chain2(&other, y.atan2(x), (x / r2, -y / r2), (-2.0 * x * y / r4, (y * y - x * x) / r4, 2.0 * x * y / r4))
            }
            #[inline]
            fn sinh(&self) -> Self {
                let (s, c) = (self.re.sinh(), self.re.cosh());
                self.chain(s, c, s)
            }
            #[inline]
            fn cosh(&self) -> Self {
                let (s, c) = (self.re.sinh(), self.re.cosh());
                self.chain(c, s, c)
            }
            #[inline]
            fn tanh(&self) -> Self {
                let t = self.re.tanh();
                let f1 = 1.0 - t * t;
                self.chain(t, f1, -2.0 * t * f1)
            }
            #[inline]
            fn asinh(&self) -> Self {
                let x = self.re;
                let f1 = 1.0 / (x * x + 1.0).sqrt();
                self.chain(x.asinh(), f1, -x * f1 * f1 * f1)
            }
            #[inline]
            fn acosh(&self) -> Self {
                let x = self.re;
                let f1 = 1.0 / (x * x - 1.0).sqrt();
                self.chain(x.acosh(), f1, -x * f1 * f1 * f1)
            }
            #[inline]
            fn atanh(&self) -> Self {
                let x = self.re;
                let f1 = 1.0 / (1.0 - x * x);
                self.chain(x.atanh(), f1, 2.0 * x * f1 * f1)
            }
            /// sin x / x (its Taylor series 1 − x²/6 near 0).
            fn sph_j0(&self) -> Self {
                if self.re.abs() < f64::EPSILON {
                    Self::one() - self * self / 6.0
                } else {
                    self.sin() / self
                }
            }
            /// (sin x − x cos x) / x² (x/3 near 0).
            fn sph_j1(&self) -> Self {
                if self.re.abs() < f64::EPSILON {
                    *self / 3.0
                } else {
                    let (s, c) = self.sin_cos();
                    (s - self * c) / (self * self)
                }
            }
            /// ((3 − x²) sin x − 3x cos x) / x³ (x²/15 near 0).
            fn sph_j2(&self) -> Self {
                if self.re.abs() < f64::EPSILON {
                    self * self / 15.0
                } else {
                    let (s, c) = self.sin_cos();
                    let x2 = self * self;
                    ((-x2 + 3.0) * s - self * c * 3.0) / (x2 * self)
                }
            }
        }
    };
}

hyper_dual_impls!([const K1: usize, const K2: usize] HyperDual<K1, K2>);
hyper_dual_impls!([const K: usize, const P: usize] SymHyperDual<K, P>);

/// A hyper-dual number type the Hessian's passes can run on: ε₁ and ε₂
/// seeded per input, the ε₁ε₂ block read back. [`HyperDual`],
/// [`SymHyperDual`] on diagonal blocks, and num-dual's `HyperDualSVec64`
/// as the benchmark's baseline.
pub trait HessianDual: predgait_model::math::Scalar {
    /// Seed ∂/∂ε₁ᵢ = 1.
    fn seed1(&mut self, i: usize);
    /// Seed ∂/∂ε₂ⱼ = 1.
    fn seed2(&mut self, j: usize);
    /// ∂²/∂ε₁ᵢ∂ε₂ⱼ.
    fn eps12(&self, i: usize, j: usize) -> f64;
}

impl<const K1: usize, const K2: usize> HessianDual for HyperDual<K1, K2> {
    #[inline]
    fn seed1(&mut self, i: usize) {
        HyperDual::seed1(self, i)
    }
    #[inline]
    fn seed2(&mut self, j: usize) {
        HyperDual::seed2(self, j)
    }
    #[inline]
    fn eps12(&self, i: usize, j: usize) -> f64 {
        HyperDual::eps12(self, i, j)
    }
}

/// On a diagonal block only: ε₂ is seeded on the inputs ε₁ was.
impl<const K: usize, const P: usize> HessianDual for SymHyperDual<K, P> {
    #[inline]
    fn seed1(&mut self, i: usize) {
        self.seed(i)
    }
    #[inline]
    fn seed2(&mut self, j: usize) {
        debug_assert!(self.eps[j] == 1.0, "SymHyperDual: ε₂ seeded where ε₁ was not");
    }
    #[inline]
    fn eps12(&self, i: usize, j: usize) -> f64 {
        SymHyperDual::eps12(self, i, j)
    }
}

impl<const K: usize> HessianDual for num_dual::HyperDualSVec64<K, K> {
    #[inline]
    fn seed1(&mut self, i: usize) {
        self.eps1 = num_dual::Derivative::derivative_generic(nalgebra::Const::<K>, nalgebra::Const::<1>, i);
    }
    #[inline]
    fn seed2(&mut self, j: usize) {
        self.eps2 = num_dual::Derivative::derivative_generic(nalgebra::Const::<1>, nalgebra::Const::<K>, j);
    }
    #[inline]
    fn eps12(&self, i: usize, j: usize) -> f64 {
        self.eps1eps2.0.as_ref().map_or(0.0, |m| m[(i, j)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::{Derivative, HyperDualSVec64};

    type Ours = HyperDual<3>;
    type Theirs = HyperDualSVec64<3, 3>;

    /// A function through every operation the physics uses, generic over
    /// the scalar so that both hyper-dual types evaluate the same code.
    fn f<T: DualNum<Primitive = f64> + Copy + std::ops::Mul<f64, Output = T> + std::ops::Add<f64, Output = T>>(x: [T; 4]) -> T {
        let [a, b, c, d] = x;
        let mut s = a * b + c / d - (a * 0.3).exp() * b.sin() + c.cos() * d.sqrt();
        s += (b * b + 1.0).ln() * a.tanh() + d.powi(3) * c.atan() - a.powf(1.7) * b.cosh();
        s += b.atan2(c) * d.recip() + (a * 0.5).asin() * (c * 0.2).acos() + d.cbrt() * a.sinh() + (b * 0.3).atanh();
        s -= (c * c + 2.0).asinh() * (a * a + 1.5).acosh() + (d * 0.1).tan() + b.abs() * a.exp_m1() + c.ln_1p() * d.log10();
        s * d.exp2() + a.log2() * d.log(3.0) + d.sph_j0() * c.sph_j1() + b.sph_j2()
    }

    /// Against num-dual's hyper-dual numbers on the same function: ε₁ on
    /// inputs (0, 1, 2), ε₂ on (1, 2, 3), every part to 1e-13 relative.
    #[test]
    fn matches_num_dual_hyper_duals() {
        let x0 = [0.7, -0.4, 1.3, 2.1];
        let mut ours = x0.map(Ours::constant);
        let mut theirs = x0.map(Theirs::from_re);
        for i in 0..3 {
            ours[i].seed1(i);
            theirs[i].eps1 = Derivative::derivative_generic(nalgebra::Const::<3>, nalgebra::Const::<1>, i);
            ours[i + 1].seed2(i);
            theirs[i + 1].eps2 = Derivative::derivative_generic(nalgebra::Const::<1>, nalgebra::Const::<3>, i);
        }
        let (o, t) = (f(ours), f(theirs));
        let close = |a: f64, b: f64, what: &str| {
            assert!((a - b).abs() <= 1e-13 * (1.0 + b.abs()), "{what}: ours {a:e}, num-dual {b:e}");
        };
        close(o.re, t.re, "value");
        let (t1, t2, t12) = (
            t.eps1.unwrap_generic(nalgebra::Const::<3>, nalgebra::Const::<1>),
            t.eps2.unwrap_generic(nalgebra::Const::<1>, nalgebra::Const::<3>),
            t.eps1eps2.unwrap_generic(nalgebra::Const::<3>, nalgebra::Const::<3>),
        );
        assert!(t12.iter().any(|v| v.abs() > 1e-3), "the test function has second derivatives");
        for i in 0..3 {
            close(o.eps1(i), t1[i], "eps1");
            close(o.eps2(i), t2[i], "eps2");
            for j in 0..3 {
                close(o.eps12(i, j), t12[(i, j)], "eps12");
            }
        }
    }

    /// The symmetric type against HyperDual with ε₁ and ε₂ both seeded on
    /// inputs (0, 1, 3): value, first derivatives and the whole ε₁ε₂ block
    /// (both triangles) to 1e-13 relative.
    #[test]
    fn symmetric_matches_general_on_a_diagonal_block() {
        let x0 = [0.7, -0.4, 1.3, 2.1];
        let mut general = x0.map(Ours::constant);
        let mut sym = x0.map(SymHyperDual::<3, 6>::constant);
        for (k, &i) in [0, 1, 3].iter().enumerate() {
            general[i].seed1(k);
            general[i].seed2(k);
            sym[i].seed(k);
        }
        let (g, s) = (f(general), f(sym));
        let close = |a: f64, b: f64, what: &str| {
            assert!((a - b).abs() <= 1e-13 * (1.0 + b.abs()), "{what}: symmetric {a:e}, general {b:e}");
        };
        close(s.re, g.re, "value");
        assert!((0..3).all(|i| g.eps12(i, i).abs() > 1e-3), "the test function has second derivatives");
        for i in 0..3 {
            close(s.eps1(i), g.eps1(i), "eps1");
            for j in 0..3 {
                close(s.eps12(i, j), g.eps12(i, j), "eps12");
            }
        }
    }

    /// Different counts of ε₁ and ε₂ directions (3 and 2) against the
    /// square type with the same seeds.
    #[test]
    fn rectangular_matches_square() {
        let x0 = [0.7, -0.4, 1.3, 2.1];
        let mut square = x0.map(Ours::constant);
        let mut rect = x0.map(HyperDual::<3, 2>::constant);
        for i in 0..3 {
            square[i].seed1(i);
            rect[i].seed1(i);
        }
        for (k, &j) in [1, 3].iter().enumerate() {
            square[j].seed2(k);
            rect[j].seed2(k);
        }
        let (sq, r) = (f(square), f(rect));
        assert_eq!(r.re, sq.re);
        for i in 0..3 {
            assert_eq!(r.eps1(i), sq.eps1(i));
            for j in 0..2 {
                assert_eq!(r.eps12(i, j), sq.eps12(i, j), "eps12 ({i}, {j})");
            }
        }
        for j in 0..2 {
            assert_eq!(r.eps2(j), sq.eps2(j));
        }
    }

    /// Against central differences of the first derivatives (exact ones,
    /// from the same type with ε₂ unseeded): ∂/∂x_j (∂f/∂x_i).
    #[test]
    fn second_derivatives_match_differences_of_first() {
        let x0 = [0.7, -0.4, 1.3, 2.1];
        let grad = |x: [f64; 4], i: usize| {
            let mut v = x.map(Ours::constant);
            v[i].seed1(0);
            f(v).eps1(0)
        };
        let mut v = x0.map(Ours::constant);
        v[0].seed1(0);
        v[3].seed2(0);
        let h = f(v).eps12(0, 0);
        let step = 1e-5;
        let (mut xp, mut xm) = (x0, x0);
        xp[3] += step;
        xm[3] -= step;
        let fd = (grad(xp, 0) - grad(xm, 0)) / (2.0 * step);
        assert!((h - fd).abs() < 1e-7 * (1.0 + h.abs()), "∂²f/∂a∂d = {h}, differences {fd}");
    }

    /// The parts a value does not depend on stay off: a product of values
    /// seeded on ε₁ only has no ε₁ε₂ part, and one that meets ε₂ has.
    #[test]
    fn parts_known_to_be_zero_are_skipped() {
        let mut a = Ours::constant(2.0);
        a.seed1(0);
        let b = a * a;
        assert_eq!(b.parts, E1);
        let mut c = Ours::constant(3.0);
        c.seed2(1);
        let d = b * c;
        assert_eq!(d.parts, E1 | E2 | E12);
        assert_eq!(d.eps12(0, 1), 4.0); // ∂²(a²c)/∂a∂c = 2a
        assert_eq!(Ours::constant(1.0).exp().parts, 0);
    }

    /// x mod y = x − y·trunc(x/y), with trunc's derivative zero.
    #[test]
    fn remainder() {
        let mut x = Ours::constant(7.5);
        x.seed1(0);
        let mut y = Ours::constant(2.0);
        y.seed2(0);
        let r = x % y;
        assert_eq!((r.re, r.eps1(0), r.eps2(0), r.eps12(0, 0)), (1.5, 1.0, -3.0, 0.0));
    }
}
