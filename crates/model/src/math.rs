//! Small fixed-size linear algebra generic over the scalar type.
//!
//! Everything physical in predgait is written once over [`Scalar`], which is
//! implemented by `f64` and by the forward-mode dual numbers of `num-dual`
//! (`Dual64`, `DualSVec64<N>`, …), so the same code yields values and exact
//! derivatives.

use num_dual::DualNum;
use std::ops::{Add, Index, Mul, Neg, Sub};

/// A real scalar: `f64` or a dual number over `f64`.
pub trait Scalar:
    DualNum<Primitive = f64>
    + std::ops::Add<f64, Output = Self>
    + std::ops::Sub<f64, Output = Self>
    + std::ops::Mul<f64, Output = Self>
    + std::ops::Div<f64, Output = Self>
    + Copy
    + Send
    + Sync
    + 'static
{
}
impl<
        T: DualNum<Primitive = f64>
            + std::ops::Add<f64, Output = T>
            + std::ops::Sub<f64, Output = T>
            + std::ops::Mul<f64, Output = T>
            + std::ops::Div<f64, Output = T>
            + Copy
            + Send
            + Sync
            + 'static,
    > Scalar for T
{
}

/// Lift an `f64` constant into the scalar type.
#[inline(always)]
pub fn c<T: Scalar>(x: f64) -> T {
    T::from(x)
}

/// tanh that stays finite for dual numbers (num-dual evaluates sinh/cosh,
/// which overflow to inf/inf = NaN beyond |x| ≈ 710). Native tanh where it
/// is safe (so f64 values equal libm's, and OpenSim's, bit for bit); beyond
/// |x| = 20: sign(x) (1 − e^{−2|x|}) / (1 + e^{−2|x|}).
#[inline]
pub fn tanh<T: Scalar>(x: T) -> T {
    let r = x.re();
    if r.abs() < 20.0 {
        x.tanh()
    } else {
        let s = r.signum();
        let t = (x * (-2.0 * s)).exp();
        (-t + 1.0) / (t + 1.0) * s
    }
}

/// 3-vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vec3<T>(pub [T; 3]);

impl<T: Scalar> Vec3<T> {
    #[inline]
    pub fn new(x: T, y: T, z: T) -> Self {
        Vec3([x, y, z])
    }
    #[inline]
    pub fn zero() -> Self {
        Vec3([T::zero(); 3])
    }
    /// Lift an `f64` vector.
    #[inline]
    pub fn from_f64(v: [f64; 3]) -> Self {
        Vec3([c(v[0]), c(v[1]), c(v[2])])
    }
    #[inline]
    pub fn x(&self) -> T {
        self.0[0]
    }
    #[inline]
    pub fn y(&self) -> T {
        self.0[1]
    }
    #[inline]
    pub fn z(&self) -> T {
        self.0[2]
    }
    #[inline]
    pub fn dot(&self, o: &Self) -> T {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }
    #[inline]
    pub fn cross(&self, o: &Self) -> Self {
        let [a1, a2, a3] = self.0;
        let [b1, b2, b3] = o.0;
        Vec3([a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1])
    }
    #[inline]
    pub fn norm_squared(&self) -> T {
        self.dot(self)
    }
    #[inline]
    pub fn norm(&self) -> T {
        self.norm_squared().sqrt()
    }
    #[inline]
    pub fn scale(&self, s: T) -> Self {
        Vec3([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
    #[inline]
    pub fn scale_f64(&self, s: f64) -> Self {
        Vec3([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
    /// Unit vector in the same direction.
    #[inline]
    pub fn normalized(&self) -> Self {
        let n = self.norm();
        Vec3([self.0[0] / n, self.0[1] / n, self.0[2] / n])
    }
    /// Real parts (values without derivatives).
    #[inline]
    pub fn re(&self) -> [f64; 3] {
        [self.0[0].re(), self.0[1].re(), self.0[2].re()]
    }
}

impl<T: Scalar> Add for Vec3<T> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Vec3([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}
impl<T: Scalar> Sub for Vec3<T> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Vec3([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
}
impl<T: Scalar> Neg for Vec3<T> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Vec3([-self.0[0], -self.0[1], -self.0[2]])
    }
}
impl<T> Index<usize> for Vec3<T> {
    type Output = T;
    #[inline]
    fn index(&self, i: usize) -> &T {
        &self.0[i]
    }
}

/// 3×3 matrix, row-major (`m.0[row][col]`). Used for rotations and inertias.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mat3<T>(pub [[T; 3]; 3]);

impl<T: Scalar> Mat3<T> {
    #[inline]
    pub fn identity() -> Self {
        let (o, z) = (T::one(), T::zero());
        Mat3([[o, z, z], [z, o, z], [z, z, o]])
    }
    #[inline]
    pub fn zero() -> Self {
        Mat3([[T::zero(); 3]; 3])
    }
    pub fn from_f64(m: [[f64; 3]; 3]) -> Self {
        let mut r = Self::zero();
        for i in 0..3 {
            for j in 0..3 {
                r.0[i][j] = c(m[i][j]);
            }
        }
        r
    }
    /// Rotation by `angle` about the unit vector `axis` (Rodrigues' formula).
    pub fn axis_angle(axis: [f64; 3], angle: T) -> Self {
        let (s, co) = angle.sin_cos();
        let t = T::one() - co;
        let [x, y, z] = axis;
        Mat3([
            [co + t * (x * x), t * (x * y) - s * z, t * (x * z) + s * y],
            [t * (x * y) + s * z, co + t * (y * y), t * (y * z) - s * x],
            [t * (x * z) - s * y, t * (y * z) + s * x, co + t * (z * z)],
        ])
    }
    /// Body-fixed X-Y-Z Euler sequence, the convention of OpenSim's
    /// `orientation` / `xyz_body_rotation` properties: R = Rx(a)·Ry(b)·Rz(c).
    pub fn body_xyz(angles: [f64; 3]) -> Self {
        let rx = Mat3::<T>::axis_angle([1.0, 0.0, 0.0], c(angles[0]));
        let ry = Mat3::<T>::axis_angle([0.0, 1.0, 0.0], c(angles[1]));
        let rz = Mat3::<T>::axis_angle([0.0, 0.0, 1.0], c(angles[2]));
        rx.mul_mat(&ry).mul_mat(&rz)
    }
    #[inline]
    pub fn transpose(&self) -> Self {
        let m = &self.0;
        Mat3([[m[0][0], m[1][0], m[2][0]], [m[0][1], m[1][1], m[2][1]], [m[0][2], m[1][2], m[2][2]]])
    }
    #[inline]
    pub fn mul_vec(&self, v: &Vec3<T>) -> Vec3<T> {
        let m = &self.0;
        Vec3([
            m[0][0] * v.0[0] + m[0][1] * v.0[1] + m[0][2] * v.0[2],
            m[1][0] * v.0[0] + m[1][1] * v.0[1] + m[1][2] * v.0[2],
            m[2][0] * v.0[0] + m[2][1] * v.0[1] + m[2][2] * v.0[2],
        ])
    }
    /// `selfᵀ · v` without forming the transpose.
    #[inline]
    pub fn tr_mul_vec(&self, v: &Vec3<T>) -> Vec3<T> {
        let m = &self.0;
        Vec3([
            m[0][0] * v.0[0] + m[1][0] * v.0[1] + m[2][0] * v.0[2],
            m[0][1] * v.0[0] + m[1][1] * v.0[1] + m[2][1] * v.0[2],
            m[0][2] * v.0[0] + m[1][2] * v.0[1] + m[2][2] * v.0[2],
        ])
    }
    #[inline]
    pub fn mul_mat(&self, o: &Self) -> Self {
        let mut r = Self::zero();
        for i in 0..3 {
            for j in 0..3 {
                r.0[i][j] = self.0[i][0] * o.0[0][j] + self.0[i][1] * o.0[1][j] + self.0[i][2] * o.0[2][j];
            }
        }
        r
    }
    /// `self · o` with a constant `o` (scalar × f64 products: for dual
    /// numbers far cheaper than lifting `o`).
    #[inline]
    pub fn mul_mat_f64(&self, o: &[[f64; 3]; 3]) -> Self {
        let mut r = Self::zero();
        for i in 0..3 {
            for j in 0..3 {
                r.0[i][j] = self.0[i][0] * o[0][j] + self.0[i][1] * o[1][j] + self.0[i][2] * o[2][j];
            }
        }
        r
    }
    /// `m · v` with a constant `m` (e.g. a body's inertia).
    #[inline]
    pub fn const_mul_vec(m: &[[f64; 3]; 3], v: &Vec3<T>) -> Vec3<T> {
        Vec3([
            v.0[0] * m[0][0] + v.0[1] * m[0][1] + v.0[2] * m[0][2],
            v.0[0] * m[1][0] + v.0[1] * m[1][1] + v.0[2] * m[1][2],
            v.0[0] * m[2][0] + v.0[1] * m[2][1] + v.0[2] * m[2][2],
        ])
    }
    /// `self · v` with a constant `v`.
    #[inline]
    pub fn mul_vec_f64(&self, v: &[f64; 3]) -> Vec3<T> {
        let m = &self.0;
        Vec3([
            m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
        ])
    }
    pub fn re(&self) -> [[f64; 3]; 3] {
        let mut r = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] = self.0[i][j].re();
            }
        }
        r
    }
}

impl<T: Scalar> Mul<Vec3<T>> for Mat3<T> {
    type Output = Vec3<T>;
    #[inline]
    fn mul(self, v: Vec3<T>) -> Vec3<T> {
        self.mul_vec(&v)
    }
}

/// Rigid transform X = [R, p]: maps a point expressed in frame B to frame A
/// (`x_A = R·x_B + p`), where R is the orientation of B in A and p the
/// position of B's origin in A.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform<T> {
    pub rotation: Mat3<T>,
    pub translation: Vec3<T>,
}

impl<T: Scalar> Transform<T> {
    pub fn identity() -> Self {
        Transform { rotation: Mat3::identity(), translation: Vec3::zero() }
    }
    /// From OpenSim's `translation` + body-fixed XYZ `orientation` properties.
    pub fn from_f64(translation: [f64; 3], orientation_xyz: [f64; 3]) -> Self {
        Transform { rotation: Mat3::body_xyz(orientation_xyz), translation: Vec3::from_f64(translation) }
    }
    /// Composition `self ∘ o`: if self = X_AB and o = X_BC, returns X_AC.
    #[inline]
    pub fn compose(&self, o: &Self) -> Self {
        Transform { rotation: self.rotation.mul_mat(&o.rotation), translation: self.rotation.mul_vec(&o.translation) + self.translation }
    }
    /// `self ∘ o` with a constant `o` ([`Mat3::mul_mat_f64`]).
    #[inline]
    pub fn compose_f64(&self, o: &Transform<f64>) -> Self {
        Transform {
            rotation: self.rotation.mul_mat_f64(&o.rotation.0),
            translation: self.rotation.mul_vec_f64(&o.translation.0) + self.translation,
        }
    }
    /// Inverse X_BA of X_AB.
    #[inline]
    pub fn inverse(&self) -> Self {
        let rt = self.rotation.transpose();
        Transform { rotation: rt, translation: -rt.mul_vec(&self.translation) }
    }
    /// Map a point from B to A.
    #[inline]
    pub fn apply(&self, p: &Vec3<T>) -> Vec3<T> {
        self.rotation.mul_vec(p) + self.translation
    }
    /// Lift an `f64` transform into the scalar type.
    pub fn lift(x: &Transform<f64>) -> Self {
        Transform { rotation: Mat3::from_f64(x.rotation.re()), translation: Vec3::from_f64(x.translation.re()) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn body_xyz_matches_successive_axis_rotations() {
        let r: Mat3<f64> = Mat3::body_xyz([0.3, -0.2, 0.5]);
        // A body-fixed sequence maps the local z axis to Rx·Ry·ez.
        let ez = r.mul_vec(&Vec3([0.0, 0.0, 1.0]));
        let ry = Mat3::axis_angle([0.0, 1.0, 0.0], -0.2f64);
        let rx = Mat3::axis_angle([1.0, 0.0, 0.0], 0.3f64);
        let expect = rx.mul_vec(&ry.mul_vec(&Vec3([0.0, 0.0, 1.0])));
        for i in 0..3 {
            assert!((ez[i] - expect[i]).abs() < 1e-15);
        }
        let rrt = r.mul_mat(&r.transpose());
        for i in 0..3 {
            for j in 0..3 {
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((rrt.0[i][j] - e).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn transform_inverse_composes_to_identity() {
        let x: Transform<f64> = Transform::from_f64([0.1, -0.4, 2.0], [0.7, 0.1, -1.2]);
        let p = Vec3([0.3, 0.2, -0.1]);
        let back = x.inverse().apply(&x.apply(&p));
        for i in 0..3 {
            assert!((back[i] - p[i]).abs() < 1e-14);
        }
    }
}
