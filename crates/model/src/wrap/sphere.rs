//! Wrapping over a sphere: OpenSim's `WrapSphere.cpp` (centred at the
//! wrap-frame origin).

use super::wrap_math::{closest_point_on_line, dist_sq, dsign, unit, PI};
use super::{WrapAction, WrapSegment};
use crate::math::{c, Scalar, Vec3};

/// Tangent-point candidates from `p` onto the sphere within the plane with
/// normal `n`: rotate the direction to the centre by ±asin(R/|p|).
/// Part of `WrapSphere::wrapLine`.
fn sphere_tangent_candidates<T: Scalar>(p: &Vec3<T>, n: &Vec3<T>, radius: f64) -> (Vec3<T>, Vec3<T>) {
    let y = unit(&(-*p));
    let z = n.cross(&y);
    let pm = p.norm();
    let a = (c::<T>(radius) / pm).asin();
    let (sa, ca) = a.sin_cos();
    let dir_a = y.scale(ca) - z.scale(sa);
    let dir_b = y.scale(ca) + z.scale(sa);
    (*p + dir_a.scale(pm).scale(ca), *p + dir_b.scale(pm).scale(ca))
}

/// `WrapSphere::wrapLine`.
pub(super) fn sphere_wrap<T: Scalar>(
    radius: f64,
    constraint: Option<(usize, i32)>,
    p1: &Vec3<T>,
    p2: &Vec3<T>,
) -> (WrapAction, Option<WrapSegment<T>>) {
    let mut action = WrapAction::Wrapped;
    let mut far_side_wrap = false;

    if p1.norm().re() < radius || p2.norm().re() < radius {
        return (WrapAction::InsideRadius, None);
    }
    let ri = *p1 - *p2;
    let mp = -*p2;
    let a = ri.dot(&ri);
    let b = mp.dot(&ri) * (-2.0);
    let cc = mp.dot(&mp) - radius * radius;
    let disc = b * b - a * cc * 4.0;
    if disc.re() < 0.0 {
        return (WrapAction::NoWrap, None);
    }
    let sq = disc.sqrt();
    let l1 = ((-b + sq) / (a * 2.0)).re();
    let l2 = ((-b - sq) / (a * 2.0)).re();
    if !(0.0 < l1 && l1 < 1.0 && 0.0 < l2 && l2 < 1.0) || l1 < l2 {
        return (WrapAction::NoWrap, None);
    }

    let p1p2 = unit(&ri);
    let np2 = unit(p2);
    let hp2 = p1p2.cross(&np2);
    let (r1, r2);
    if hp2.norm().re() < 0.00001 {
        // Line through (almost) the centre: OpenSim falls back to r1/r2 of
        // the previous wrap multiplied by `factor`, which is always NaN
        // (WrapResult's copy assignment resets it), so the result is NaN.
        r1 = Vec3([c(f64::NAN); 3]);
        r2 = r1;
    } else {
        let n = unit(&hp2);
        let (r1a, r1b) = sphere_tangent_candidates(p1, &n, radius);
        let (r2a, r2b) = sphere_tangent_candidates(p2, &n, radius);
        let r1am = unit(&r1a);
        let r1bm = unit(&r1b);
        let r2am = unit(&r2a);
        let r2bm = unit(&r2b);
        let j1 = r1am.dot(&r2am).re();
        let j2 = r1am.dot(&r2bm).re();
        let j3 = r1bm.dot(&r2am).re();
        let j4 = r1bm.dot(&r2bm).re();
        // (r1, r2, r11, r22): chosen pair and the alternatives.
        let (mut t1, mut t2) = if j1 > j2 && j1 > j3 && j1 > j4 {
            (r1a, r2a)
        } else if j2 > j3 && j2 > j4 {
            (r1a, r2b)
        } else if j3 > j4 {
            (r1b, r2a)
        } else {
            (r1b, r2b)
        };

        if let Some((axis, sign)) = constraint {
            let s1 = dsign(p1.0[axis]);
            let s2 = dsign(p2.0[axis]);
            if s1 == sign || s2 == sign {
                let origin = Vec3::<T>::zero();
                let (mm, tt) = closest_point_on_line(&origin, p1, &p1p2);
                let tt = -tt.re();
                if dist_sq(&origin, &mm).re() < radius * radius && tt > 0.0 && tt < 1.0 {
                    action = WrapAction::MandatoryWrap;
                } else if s1 != s2 && dsign(mm.0[axis]) != sign {
                    action = WrapAction::Wrapped;
                } else {
                    return (WrapAction::NoWrap, None);
                }
            }
            if s1 != sign || s2 != sign {
                let mut wrapaxis = Vec3::<T>::zero();
                wrapaxis.0[axis] = c(sign as f64);
                let sum_musc = unit(&((-*p1) + (-*p2)));
                let (mut r11, mut r22);
                if r1am.dot(&sum_musc).re() > r1bm.dot(&sum_musc).re() {
                    t1 = r1a;
                    r11 = r1b;
                } else {
                    t1 = r1b;
                    r11 = r1a;
                }
                if r2am.dot(&sum_musc).re() > r2bm.dot(&sum_musc).re() {
                    t2 = r2a;
                    r22 = r2b;
                } else {
                    t2 = r2b;
                    r22 = r2a;
                }
                let sum_musc = unit(&((t1 - *p1) + (t2 - *p2)));
                if sum_musc.dot(&wrapaxis).re() < 0.0 {
                    std::mem::swap(&mut t1, &mut r11);
                    std::mem::swap(&mut t2, &mut r22);
                }
                let sum_musc = (t1 - *p1) + (t2 - *p2);
                let sum_r = t1 + t2;
                if sum_r.dot(&sum_musc).re() < 0.0 {
                    far_side_wrap = true;
                }
            }
        }
        r1 = t1;
        r2 = t2;
    }

    let r1n = unit(&r1);
    let r2n = unit(&r2);
    let mut angle = r1n.dot(&r2n).acos();
    if far_side_wrap {
        // Reproduces OpenSim: the far-side angle is negative.
        angle = -(c::<T>(2.0 * PI) - angle);
    }
    let len = angle * radius;
    (action, Some(WrapSegment { tangent1: r1, tangent2: r2, surface_length: len, mandatory: action == WrapAction::MandatoryWrap }))
}
