//! Geometric helpers shared by the wrap shapes, after OpenSim's `WrapMath.cpp`
//! and `SimmMacros.h`.

use crate::math::{Scalar, Vec3};

pub(super) const PI: f64 = std::f64::consts::PI;

#[inline]
pub(super) fn v3<T: Scalar>(x: T, y: T, z: T) -> Vec3<T> {
    Vec3([x, y, z])
}

/// SimmMacros `DSIGN`: `a >= 0 ? 1 : -1` (NaN gives -1).
#[inline]
pub(super) fn dsign<T: Scalar>(a: T) -> i32 {
    if a.re() >= 0.0 {
        1
    } else {
        -1
    }
}

/// `WrapMath::NormalizeOrZero`: unit vector (via multiplication by the
/// reciprocal norm) or zero when the norm is below machine epsilon; also
/// returns the norm.
#[inline]
pub(super) fn normalize_or_zero<T: Scalar>(v: &Vec3<T>) -> (Vec3<T>, T) {
    let mag = v.norm();
    if mag.re() >= f64::EPSILON {
        (v.scale(mag.recip()), mag)
    } else {
        (Vec3::zero(), mag)
    }
}

#[inline]
pub(super) fn unit<T: Scalar>(v: &Vec3<T>) -> Vec3<T> {
    normalize_or_zero(v).0
}

/// SimTK `UnitVec3(v)`: plain normalisation (no zero guard).
#[inline]
pub(super) fn unit_vec<T: Scalar>(v: &Vec3<T>) -> Vec3<T> {
    let n = v.norm();
    Vec3([v.0[0] / n, v.0[1] / n, v.0[2] / n])
}

#[inline]
pub(super) fn dist_sq<T: Scalar>(a: &Vec3<T>, b: &Vec3<T>) -> T {
    (*a - *b).norm_squared()
}

/// `WrapMath::GetClosestPointOnLineToPoint`: closest point to `pt` on the
/// line through `line_pt` with direction `line` (need not be unit), and its
/// parameter along `line`.
pub(super) fn closest_point_on_line<T: Scalar>(pt: &Vec3<T>, line_pt: &Vec3<T>, line: &Vec3<T>) -> (Vec3<T>, T) {
    let (v1, mag) = normalize_or_zero(&(*pt - *line_pt));
    let (v2, mag2) = normalize_or_zero(line);
    let t = v1.dot(&v2) * mag;
    (*line_pt + v2.scale(t), t / mag2)
}

#[inline]
fn det3<T: Scalar>(m: &[[T; 3]; 3]) -> T {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// `WrapMath::IntersectLines`: closest points between lines p1p2 and p3p4
/// with their parameters; `None` if (nearly) parallel.
#[allow(clippy::type_complexity)]
pub(super) fn intersect_lines<T: Scalar>(p1: &Vec3<T>, p2: &Vec3<T>, p3: &Vec3<T>, p4: &Vec3<T>) -> Option<(Vec3<T>, T, Vec3<T>, T)> {
    let (vec1, mag1) = normalize_or_zero(&(*p2 - *p1));
    let (vec2, mag2) = normalize_or_zero(&(*p4 - *p3));
    let cross = vec1.cross(&vec2);
    let denom = cross.norm_squared();
    if denom.re().abs() <= ROUNDOFF_ERROR {
        return None;
    }
    let d = *p3 - *p1;
    let mut m = [d.0, vec1.0, cross.0];
    let t = det3(&m) / denom;
    let p_int2 = *p3 + vec2.scale(t);
    m[1] = vec2.0;
    let s = det3(&m) / denom;
    let p_int1 = *p1 + vec1.scale(s);
    Some((p_int1, s / mag1, p_int2, t / mag2))
}

/// `WrapMath::IntersectLineSegPlane` with plane `n·x + d = 0`.
pub(super) fn intersect_line_seg_plane<T: Scalar>(pt1: &Vec3<T>, pt2: &Vec3<T>, n: &Vec3<T>, d: T) -> Option<Vec3<T>> {
    const LINE_EPSILON: f64 = 0.00001;
    let vec = *pt2 - *pt1;
    let dotprod = vec.dot(n);
    if dotprod.re().abs() < LINE_EPSILON {
        return None;
    }
    let t = (-d - n.0[0] * pt1.0[0] - n.0[1] * pt1.0[1] - n.0[2] * pt1.0[2]) / dotprod;
    if t.re() < -LINE_EPSILON || t.re() > 1.0 + LINE_EPSILON {
        return None;
    }
    Some(*pt1 + vec.scale(t))
}

/// SimmMacros `ROUNDOFF_ERROR` (used by `EQUAL_WITHIN_ERROR`).
pub(super) const ROUNDOFF_ERROR: f64 = 0.0000000000002;
