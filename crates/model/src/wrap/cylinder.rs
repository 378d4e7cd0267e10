//! Wrapping over a cylinder: OpenSim's `WrapCylinder.cpp` (axis along the
//! wrap-frame z axis, centred at its origin).

use super::wrap_math::{
    closest_point_on_line, dist_sq, dsign, intersect_line_seg_plane, intersect_lines, normalize_or_zero, unit, unit_vec, v3, PI,
};
use super::{WrapAction, WrapSegment};
use crate::math::{c, Scalar, Vec3};

/// Tangent-point pair candidates for a point outside an infinite cylinder
/// about z: (foot point on the axis, distance to the axis, candidate a,
/// candidate b). Part of `WrapCylinder::wrapLine`.
fn cylinder_tangent_candidates<T: Scalar>(p: &Vec3<T>, radius: f64) -> (Vec3<T>, T, Vec3<T>, Vec3<T>) {
    let p0 = Vec3::from_f64([0.0, 0.0, -1.0]);
    let dn = Vec3::from_f64([0.0, 0.0, 1.0]);
    let (foot, _) = closest_point_on_line(p, &p0, &dn);
    let (vv, dist_axis) = normalize_or_zero(&(*p - foot));
    let sin_theta = c::<T>(radius) / dist_axis;
    let d = sin_theta * radius;
    let pp = foot + vv.scale(d);
    let h = (c::<T>(radius * radius) - d * d).sqrt();
    let uu = dn.cross(&vv);
    (foot, dist_axis, pp + uu.scale(h), pp - uu.scale(h))
}

/// `WrapCylinder::wrapLine` (+ `_make_spiral_path`, `_adjust_tangent_point`).
pub(super) fn cylinder_wrap<T: Scalar>(
    radius: f64,
    length: f64,
    constraint: Option<(usize, i32)>,
    single_wrap: bool,
    p1: &Vec3<T>,
    p2: &Vec3<T>,
) -> (WrapAction, Option<WrapSegment<T>>) {
    let r_sq = radius * radius;
    let dn = Vec3::<T>::from_f64([0.0, 0.0, 1.0]);

    // Abort if a point is inside the (infinite) cylinder.
    let d1 = p1.0[0] * p1.0[0] + p1.0[1] * p1.0[1];
    let d2 = p2.0[0] * p2.0[0] + p2.0[1] * p2.0[1];
    if d1.re() < r_sq || d2.re() < r_sq {
        return (WrapAction::InsideRadius, None);
    }

    // Closest approach of the muscle line and the finite cylinder axis.
    let cyl_start = Vec3::<T>::from_f64([0.0, 0.0, -0.5 * length]);
    let cyl_end = Vec3::<T>::from_f64([0.0, 0.0, 0.5 * length]);
    let nan = c::<T>(f64::NAN);
    let (near12, t12, near00) = match intersect_lines(p1, p2, &cyl_start, &cyl_end) {
        Some((a, s, b, _)) => (a, s, b),
        None => (Vec3([nan; 3]), nan, Vec3([nan; 3])),
    };
    let line_hits = dist_sq(&near12, &near00).re() < r_sq && t12.re() > 0.0 && t12.re() < 1.0;

    let mut action = WrapAction::Wrapped;
    if constraint.is_none() {
        if line_hits {
            action = WrapAction::MandatoryWrap;
        } else {
            return (WrapAction::NoWrap, None);
        }
    }

    let (p11, p11_dist, r1a, r1b) = cylinder_tangent_candidates(p1, radius);
    let (p22, p22_dist, r2a, r2b) = cylinder_tangent_candidates(p2, radius);

    let (mut r1, mut r2);
    let mut far_side_wrap = false;
    let mut long_wrap = false;
    if let Some((axis, sign)) = constraint {
        let s1 = dsign(p1.0[axis]);
        let s2 = dsign(p2.0[axis]);
        if s1 == sign || s2 == sign {
            if line_hits {
                action = WrapAction::MandatoryWrap;
            } else if s1 != s2 && dsign(near12.0[axis]) != sign {
                action = WrapAction::Wrapped;
            } else {
                return (WrapAction::NoWrap, None);
            }
        }
        let r1am = r1a - p11;
        let r1bm = r1b - p11;
        let r2am = r2a - p22;
        let r2bm = r2b - p22;
        let alpha = (r1am.dot(&r2bm) / (r1am.norm() * r2bm.norm())).acos().re();
        let beta = (r1bm.dot(&r2am) / (r1bm.norm() * r2am.norm())).acos().re();
        let on = |p: &Vec3<T>| dsign(p.0[axis]) == sign;
        // (r1, r2, far_side_wrap) for the two possible pairings.
        let pair_ab = |far_if_alpha_gt: bool| (r1a, r2b, if alpha > beta { far_if_alpha_gt } else { !far_if_alpha_gt });
        let pair_ba = |far_if_alpha_gt: bool| (r1b, r2a, if alpha > beta { far_if_alpha_gt } else { !far_if_alpha_gt });
        let chosen = match (on(&r1a), on(&r1b)) {
            (true, true) => {
                if on(&r2a) {
                    pair_ba(false)
                } else {
                    pair_ab(true)
                }
            }
            (true, false) => pair_ab(true),
            (false, true) => pair_ba(false),
            (false, false) => {
                if on(&r2a) {
                    pair_ba(false)
                } else if on(&r2b) {
                    pair_ab(true)
                } else if alpha > beta {
                    (r1a, r2b, true)
                } else {
                    (r1b, r2a, true)
                }
            }
        };
        r1 = chosen.0;
        r2 = chosen.1;
        far_side_wrap = chosen.2;
        // Short (less than half the cylinder) or long wrap?
        let sum_musc = (r1 - *p1) + (r2 - *p2);
        let sum_r = (r1 - p11) + (r2 - p22);
        if sum_r.dot(&sum_musc).re() < 0.0 {
            long_wrap = true;
        }
    } else {
        let r1am = unit(&(r1a - p11));
        let r1bm = unit(&(r1b - p11));
        let r2am = unit(&(r2a - p22));
        let r2bm = unit(&(r2b - p22));
        let dot1 = r1am.dot(&r2am).re();
        let dot2 = r1am.dot(&r2bm).re();
        let dot3 = r1bm.dot(&r2am).re();
        let dot4 = r1bm.dot(&r2bm).re();
        if dot1 > dot2 && dot1 > dot3 && dot1 > dot4 {
            r1 = r1a;
            r2 = r2a;
        } else if dot2 > dot3 && dot2 > dot4 {
            r1 = r1a;
            r2 = r2b;
        } else if dot3 > dot4 {
            r1 = r1b;
            r2 = r2a;
        } else {
            r1 = r1b;
            r2 = r2b;
        }
    }

    // Apex point on the cylinder in the plane (p1, p2, axis point).
    let t = p11_dist / (p11_dist + p22_dist);
    let mpt = *p1 + (*p2 - *p1).scale(t);
    let p0 = Vec3::<T>::from_f64([0.0, 0.0, -1.0]);
    let (axispt, _) = closest_point_on_line(&mpt, &p0, &dn);
    let l1 = unit(&(*p1 - axispt));
    let l2 = unit(&(*p2 - axispt));
    let plane_normal = unit(&unit_vec(&l1.cross(&l2)));
    let vert1 = unit(&dn.cross(&plane_normal));
    let vert2 = unit(&plane_normal.cross(&dn));
    let apex1 = axispt + vert1.scale_f64(radius);
    let apex2 = axispt + vert2.scale_f64(radius);
    let dist1 = dist_sq(&mpt, &apex1).re();
    let dist2 = dist_sq(&mpt, &apex2).re();
    let apex = if (dist1 < dist2) != far_side_wrap { apex1 } else { apex2 };

    // Slide r1/r2 along their lines of tangency to the plane (p1, p2, apex).
    let uu = unit(&(*p1 - apex));
    let vv = unit(&(*p2 - apex));
    let n = unit_vec(&uu.cross(&vv));
    let d = -p1.0[0] * n.0[0] - p1.0[1] * n.0[1] - p1.0[2] * n.0[2];
    let ten_dn = dn.scale_f64(10.0);
    if let Some(r1p) = intersect_line_seg_plane(&(r1 - ten_dn), &(r1 + ten_dn), &n, d) {
        // OpenSim passes p22 as the line *direction* here; reproduced.
        let (r1a2, _) = closest_point_on_line(&r1p, &p11, &p22);
        if dist_sq(&r1a2, &p22).re() < dist_sq(&p11, &p22).re() {
            r1 = r1p;
        }
    }
    if let Some(r2p) = intersect_line_seg_plane(&(r2 - ten_dn), &(r2 + ten_dn), &n, d) {
        let (r2a2, _) = closest_point_on_line(&r2p, &p11, &p22);
        if dist_sq(&r2a2, &p11).re() < dist_sq(&p22, &p11).re() {
            r2 = r2p;
        }
    }

    // Both tangent points beyond the cylinder's length: no wrap.
    let half_l = length / 2.0;
    let out = |z: f64| z < -half_l || z > half_l;
    if out(r1.0[2].re()) && out(r2.0[2].re()) {
        return (WrapAction::NoWrap, None);
    }

    let len = cylinder_spiral(radius, p1, p2, long_wrap, single_wrap, &mut r1, &mut r2);
    (action, Some(WrapSegment { tangent1: r1, tangent2: r2, surface_length: len, mandatory: action == WrapAction::MandatoryWrap }))
}

/// `WrapCylinder::_make_spiral_path`: helix length between r1 and r2; for
/// multi-wrap paths the tangent points are first slid along the axis until
/// the path is tangent to the helix to within 0.1 degree.
fn cylinder_spiral<T: Scalar>(
    radius: f64,
    p1: &Vec3<T>,
    p2: &Vec3<T>,
    long_wrap: bool,
    single_wrap: bool,
    r1: &mut Vec3<T>,
    r2: &mut Vec3<T>,
) -> T {
    const MAX_ITERATIONS: usize = 100;
    let p0 = Vec3::<T>::from_f64([0.0, 0.0, -1.0]);
    let dn = Vec3::<T>::from_f64([0.0, 0.0, 1.0]);
    let sense = if long_wrap { -1.0 } else { 1.0 };
    let mut iterations = 0;
    loop {
        let (r1a, _) = closest_point_on_line(r1, &p0, &dn);
        let (r2a, _) = closest_point_on_line(r2, &p0, &dn);
        let axial_dist = (r2a - r1a).dot(&dn);
        let uu = *r1 - r1a;
        let vv = *r2 - r2a;
        let mut theta = uu.cross(&vv).dot(&dn).atan2(uu.dot(&vv));
        if long_wrap {
            theta = c::<T>(2.0 * PI) - theta;
        }
        let x = theta * radius;
        let len = (x * x + axial_dist * axial_dist).sqrt();
        if single_wrap {
            return len;
        }
        let num_segments = ((len.re() / 0.002) as i64).max(1);
        if num_segments < 2 || iterations >= MAX_ITERATIONS {
            return len;
        }
        // Point on the helix at parameter s (rotation of r1 about z).
        let spiral = |s: f64, r1: &Vec3<T>| -> Vec3<T> {
            let ang = theta * (sense * s);
            let (sn, cs) = ang.sin_cos();
            v3(cs * r1.0[0] - sn * r1.0[1], sn * r1.0[0] + cs * r1.0[1], r1.0[2] + axial_dist * s)
        };
        let s = 1.0 / num_segments as f64;
        let w1 = spiral(s, r1);
        let adj1 = adjust_tangent_point(p1, r1, &w1);
        // OpenSim's helix lambda captures r1 by reference: the point near r2
        // is generated from the *adjusted* r1 (with the old theta/axial).
        let w2 = spiral(1.0 - s, r1);
        let adj2 = adjust_tangent_point(p2, r2, &w2);
        if !(adj1 || adj2) {
            return len;
        }
        iterations += 1;
    }
}

/// `WrapCylinder::_adjust_tangent_point`: if the line pt→r is not tangent to
/// the helix direction r→w (to 0.1°), move r along the axis (over-relaxed by
/// 1.5) towards where line pt→w crosses r's axial line.
fn adjust_tangent_point<T: Scalar>(pt: &Vec3<T>, r: &mut Vec3<T>, w: &Vec3<T>) -> bool {
    let threshold = 0.1 * PI / 180.0;
    let dn = Vec3::<T>::from_f64([0.0, 0.0, 1.0]);
    let pr = unit(&(*r - *pt));
    let rw = unit(&(*w - *r));
    let alpha = pr.dot(&dn).acos();
    let omega = rw.dot(&dn).acos();
    if (alpha.re() - omega.re()).abs() > threshold {
        let (p1a, _) = closest_point_on_line(pt, r, &dn);
        let (w1a, _) = closest_point_on_line(w, r, &dn);
        if let Some((_, _, int2, _)) = intersect_lines(pt, w, &p1a, &w1a) {
            *r = *r + (int2 - *r).scale_f64(1.5);
        } else {
            // OpenSim would use an uninitialised point here; poison instead.
            *r = Vec3([c(f64::NAN); 3]);
        }
        true
    } else {
        false
    }
}
