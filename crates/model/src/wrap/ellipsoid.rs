//! Wrapping over an ellipsoid: OpenSim's `WrapEllipsoid.cpp` (semi-axes
//! along the wrap-frame axes), including its iterative tangent-point and
//! closest-point solvers.

use super::wrap_math::{dsign, unit, v3, PI, ROUNDOFF_ERROR};
use super::{WrapAction, WrapMethod, WrapSegment};
use crate::math::{c, Scalar, Vec3};

const MU_BLEND_MIN: f64 = 0.7073; // 100% fan (must be greater than cos(45)!)
const MU_BLEND_MAX: f64 = 0.9; // 100% Frans
const NUM_FAN_SAMPLES: usize = 300;
const SV_BOUNDARY_BLEND: f64 = 0.3;
const ELLIPSOID_TINY: f64 = 0.00000001;

#[inline]
fn sqr<T: Scalar>(x: T) -> T {
    x * x
}

/// `WrapEllipsoid::wrapLine`. Internally works in coordinates scaled by
/// `factor = 3 / (sum of radii)` like OpenSim.
pub(super) fn ellipsoid_wrap<T: Scalar>(
    dims: [f64; 3],
    constraint: Option<(usize, i32)>,
    method: WrapMethod,
    ap1: &Vec3<T>,
    ap2: &Vec3<T>,
) -> (WrapAction, Option<WrapSegment<T>>) {
    let factor = 3.0 / (dims[0] + dims[1] + dims[2]);
    let p1 = ap1.scale_f64(factor);
    let p2 = ap2.scale_f64(factor);
    let a = [dims[0] * factor, dims[1] * factor, dims[2] * factor];

    let mut p1e = c::<T>(-1.0);
    let mut p2e = c::<T>(-1.0);
    for i in 0..3 {
        p1e += sqr(p1.0[i] / a[i]);
        p2e += sqr(p2.0[i] / a[i]);
    }
    if p1e.re() < -0.0001 || p2e.re() < -0.0001 {
        return (WrapAction::InsideRadius, None);
    }

    let p1p2 = p1 - p2;
    let p1m = unit(&p1);
    let p2m = unit(&p2);
    let ppm = p1m.dot(&p2m).re() - 1.0;
    if ppm.abs() < 0.0001 {
        return (WrapAction::NoWrap, None);
    }

    // Intersection of the line p1p2 with the ellipsoid.
    let mut f1 = Vec3::<T>::zero();
    let mut f2 = Vec3::<T>::zero();
    for i in 0..3 {
        f1.0[i] = p1p2.0[i] / a[i];
        f2.0[i] = p2.0[i] / a[i];
    }
    let aa = f1.dot(&f1);
    let bb = f1.dot(&f2) * 2.0;
    let cc = f2.dot(&f2) - 1.0;
    let disc = sqr(bb) - aa * cc * 4.0;
    if disc.re() < 0.0 {
        return (WrapAction::NoWrap, None);
    }
    let l1 = (-bb + disc.sqrt()) / (aa * 2.0);
    let l2 = (-bb - disc.sqrt()) / (aa * 2.0);
    if !(0.0 < l1.re() && l1.re() < 1.0 && 0.0 < l2.re() && l2.re() < 1.0) {
        return (WrapAction::NoWrap, None);
    }
    let mut r1 = p2 + p1p2.scale(l1);
    let mut r2 = p2 + p1p2.scale(l2);

    // ==== wrapping plane: c1 (point on the surface) and sv ====
    let r1r2 = r2 - r1;
    let mut mu = unit(&p1p2);
    let mut t = [T::zero(); 3];
    let mut t_sv = [Vec3::<T>::zero(); 3];
    let mut t_c1 = [Vec3::<T>::zero(); 3];
    for i in 0..3 {
        mu.0[i] = mu.0[i].abs();
        t[i] = (-r1.0[i]) / r1r2.0[i];
        t_sv[i] = r1 + r1r2.scale(t[i]);
        t_c1[i] = find_closest_point(a, dims, &t_sv[i], Some(i), &t_c1[i]);
    }
    let mut best = 0;
    for i in 1..3 {
        if mu.0[i].re() > mu.0[best].re() {
            best = i;
        }
    }
    let nan3 = Vec3([c::<T>(f64::NAN); 3]);
    // c1/sv would start from the previous wrap's values; they are always
    // overwritten below except on non-convergence of find_closest_point.
    let mut c1 = nan3;
    // OpenSim's `fanWeight`; None stands for its initial -infinity.
    let mut fan_weight: Option<T> = None;

    if method == WrapMethod::Hybrid || method == WrapMethod::Axial {
        let mut mu_b = mu.0[best];
        if method == WrapMethod::Hybrid && mu_b.re() > MU_BLEND_MIN {
            // Fade out Frans' solution when sv nears the ends of r1->r2.
            let tb = t[best];
            let s = if tb.re() < 0.0 || tb.re() > 1.0 {
                T::zero()
            } else if tb.re() < SV_BOUNDARY_BLEND {
                tb / SV_BOUNDARY_BLEND
            } else if tb.re() > 1.0 - SV_BOUNDARY_BLEND {
                (T::one() - tb) / SV_BOUNDARY_BLEND
            } else {
                T::one()
            };
            if s.re() < 1.0 {
                mu_b = s * (mu_b - MU_BLEND_MIN) + MU_BLEND_MIN;
            }
        }
        if method == WrapMethod::Axial || mu_b.re() > MU_BLEND_MIN {
            // Frans technique: plane of the most parallel axis.
            c1 = t_c1[best];
        }
        if method == WrapMethod::Hybrid && mu_b.re() < MU_BLEND_MAX {
            // Fan technique: average the sv->c1 "fan blade" directions.
            let sv_mid = r1 + r1r2.scale_f64(0.5);
            let mut v_sum = Vec3::<T>::zero();
            let mut fan_c1 = t_c1[0];
            for i in 1..NUM_FAN_SAMPLES - 1 {
                let tt = i as f64 / NUM_FAN_SAMPLES as f64;
                let sv0 = r1 + r1r2.scale_f64(tt);
                fan_c1 = find_closest_point(a, dims, &sv0, None, &fan_c1);
                v_sum = v_sum + unit(&(fan_c1 - sv0));
            }
            let v_sum = unit(&v_sum);
            let fan_target = sv_mid + v_sum;
            if mu_b.re() <= MU_BLEND_MIN {
                c1 = find_closest_point(a, dims, &fan_target, None, &c1);
                fan_weight = Some(T::one());
            } else {
                let tt = (mu_b - MU_BLEND_MIN) / (MU_BLEND_MAX - MU_BLEND_MIN);
                let one_minus_t = T::one() - tt;
                let fan_c1 = find_closest_point(a, dims, &fan_target, None, &t_c1[1]);
                let blend = c1.scale(tt) + fan_c1.scale(one_minus_t);
                c1 = find_closest_point(a, dims, &blend, None, &c1);
                fan_weight = Some(one_minus_t);
            }
        }
    } else {
        let sv = r1 + (r2 - r1).scale_f64(0.5);
        c1 = find_closest_point(a, dims, &sv, None, &c1);
    }

    // Start the tangent-point search at c1 (keeps the path on c1's side).
    let use_c1 = method != WrapMethod::Axial || (t[best].re() > 0.0 && t[best].re() < 1.0);
    if use_c1 {
        r1 = c1;
        r2 = c1;
    }

    // Constrained: flip c1 to the active side if necessary.
    if let Some((axis, sign)) = constraint {
        if dsign(c1.0[axis]) != sign {
            let orig_c1 = c1;
            c1.0[axis] = -c1.0[axis];
            r1 = c1;
            r2 = c1;
            // OpenSim's `EQUAL_WITHIN_ERROR(fanWeight, -Infinity)` is never
            // true (inf - inf = NaN), so fanWeight stays -inf when unset.
            if let Some(fw) = fan_weight.as_mut() {
                if fw.re() > 1.0 {
                    *fw = T::one();
                }
            }
            if let Some(fw) = fan_weight.filter(|fw| fw.re() > 0.0) {
                let bisection = (orig_c1.0[axis] + c1.0[axis]) / 2.0;
                c1.0[axis] = c1.0[axis] + (bisection - c1.0[axis]) * fw;
                let tc1 = c1;
                c1 = find_closest_point(a, dims, &tc1, None, &c1);
            }
        }
    }

    // Wrapping plane through p1, p2 and c1.
    let p1c1 = p1 - c1;
    let vs = unit(&p1p2.cross(&p1c1));
    let vs4 = -vs.dot(&c1);

    calc_tangent_point(p1e, &mut r1, &p1, a, &vs, vs4);
    calc_tangent_point(p2e, &mut r2, &p2, a, &vs, vs4);

    let mut far_side_wrap = false;
    let mut len;
    loop {
        let (l, inner) = ellipsoid_surface_distance(&r1, &r2, a, &vs, vs4, far_side_wrap, factor);
        len = l;
        if let (Some(_), Some((w1, w2)), false) = (constraint, inner, far_side_wrap) {
            // Wrong-way wrap? Test the angles of the first and last segments.
            let r1p1 = unit(&(p1 - r1));
            let r1w1 = unit(&(w1 - r1));
            let r2p2 = unit(&(p2 - r2));
            let r2w2 = unit(&(w2 - r2));
            if r1p1.dot(&r1w1).re() > 0.0 || r2p2.dot(&r2w2).re() > 0.0 {
                far_side_wrap = true;
                continue;
            }
        }
        break;
    }

    let len = len / factor;
    let unscale = |v: &Vec3<T>| v3(v.0[0] / factor, v.0[1] / factor, v.0[2] / factor);
    (WrapAction::MandatoryWrap, Some(WrapSegment { tangent1: unscale(&r1), tangent2: unscale(&r2), surface_length: len, mandatory: true }))
}

/// Residuals of the tangent-point conditions used by
/// `WrapEllipsoid::calcTangentPoint`: in plane, on surface, tangent plane
/// through r1 (with offset d1) containing r1 and p1.
#[inline]
fn tangent_residuals<T: Scalar>(r1: &Vec3<T>, d1: T, p1: &Vec3<T>, a: [f64; 3], vs: &Vec3<T>, vs4: T) -> ([T; 4], T) {
    let mut nr1 = Vec3::<T>::zero();
    for i in 0..3 {
        nr1.0[i] = r1.0[i] * 2.0 / (a[i] * a[i]);
    }
    let e0 = vs.dot(r1) + vs4;
    let mut e1 = c::<T>(-1.0);
    for i in 0..3 {
        e1 += sqr(r1.0[i] / a[i]);
    }
    let e2 = nr1.dot(r1) + d1;
    let e3 = nr1.dot(p1) + d1;
    let ssq = sqr(e0) + sqr(e1) + sqr(e2) + sqr(e3);
    ([e0, e1, e2, e3], ssq)
}

/// `WrapEllipsoid::calcTangentPoint`: damped Gauss-Newton (Levenberg-
/// Marquardt style, OpenSim's exact step/acceptance logic) moving r1 to the
/// tangent point from p1 within the plane (vs, vs4). Normalised coordinates.
fn calc_tangent_point<T: Scalar>(p1e: T, r1: &mut Vec3<T>, p1: &Vec3<T>, a: [f64; 3], vs: &Vec3<T>, vs4: T) {
    const MAXIT: usize = 50;
    const MAXIT2: usize = 1000;
    if p1e.re().abs() < 0.0001 {
        *r1 = *p1;
        return;
    }
    let mut nr1 = Vec3::<T>::zero();
    for i in 0..3 {
        nr1.0[i] = r1.0[i] * 2.0 / (a[i] * a[i]);
    }
    let mut d1 = -nr1.dot(r1);
    let (mut ee, mut ssq) = tangent_residuals(r1, d1, p1, a, vs, vs4);
    let mut ssqo = ssq;
    let mut alpha = 0.01;
    let p1m = unit(p1);
    let mut nit = 0;
    while ssq.re() > ELLIPSOID_TINY && nit < MAXIT {
        nit += 1;
        let mut dedth = [[T::zero(); 4]; 4];
        for i in 0..3 {
            let a2 = a[i] * a[i];
            dedth[i][0] = vs.0[i];
            dedth[i][1] = r1.0[i] * 2.0 / a2;
            dedth[i][2] = r1.0[i] * 2.0 * 2.0 / a2;
            dedth[i][3] = p1.0[i] * 2.0 / a2;
        }
        dedth[3] = [T::zero(), T::zero(), T::one(), T::one()];

        let p1r1 = unit(&(*p1 - *r1));
        let pcos = p1r1.dot(&p1m);
        let dd = if pcos.re() > 0.1 { T::one() - pcos.powi(100) } else { T::one() };

        let mut v = [T::zero(); 4];
        for i in 0..4 {
            for j in 0..4 {
                v[i] -= dedth[i][j] * ee[j];
            }
        }
        let mut jjt = [[T::zero(); 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                for k in 0..4 {
                    jjt[i][j] += dedth[i][k] * dedth[j][k];
                }
            }
        }
        let diag = [jjt[0][0], jjt[1][1], jjt[2][2], jjt[3][3]];

        let mut vt = [T::zero(); 4];
        let mut nit2 = 0;
        while ssq.re() >= ssqo.re() && nit2 < MAXIT2 {
            for i in 0..4 {
                jjt[i][i] = diag[i] * (1.0 + alpha);
            }
            let inv = invert4(&jjt);
            for i in 0..4 {
                vt[i] = T::zero();
                for j in 0..4 {
                    vt[i] += dd * inv[i][j] * v[j] / 16.0;
                }
            }
            for i in 0..3 {
                r1.0[i] += vt[i];
            }
            d1 += vt[3];
            let (_, s) = tangent_residuals(r1, d1, p1, a, vs, vs4);
            ssqo = ssq;
            ssq = s;
            alpha *= 4.0;
            nit2 += 1;
        }
        alpha /= 8.0;

        let mut fakt = 0.5;
        nit2 = 0;
        while ssq.re() <= ssqo.re() && nit2 < MAXIT2 {
            fakt *= 2.0;
            for i in 0..3 {
                r1.0[i] += vt[i] * fakt;
            }
            d1 += vt[3] * fakt;
            let (_, s) = tangent_residuals(r1, d1, p1, a, vs, vs4);
            ssqo = ssq;
            ssq = s;
            nit2 += 1;
        }
        for i in 0..3 {
            r1.0[i] -= vt[i] * fakt;
        }
        d1 -= vt[3] * fakt;
        let (e, s) = tangent_residuals(r1, d1, p1, a, vs, vs4);
        ee = e;
        ssq = s;
        ssqo = ssq;
    }
}

/// Inverse of a 4×4 matrix by LU with partial pivoting (stands in for
/// SimTK's LAPACK `getrf`/`getri`; pivots chosen on real parts).
fn invert4<T: Scalar>(m: &[[T; 4]; 4]) -> [[T; 4]; 4] {
    let mut lu = *m;
    let mut perm = [0usize, 1, 2, 3];
    for k in 0..4 {
        let mut p = k;
        for i in k + 1..4 {
            if lu[i][k].re().abs() > lu[p][k].re().abs() {
                p = i;
            }
        }
        lu.swap(k, p);
        perm.swap(k, p);
        let rinv = lu[k][k].recip();
        for i in k + 1..4 {
            lu[i][k] *= rinv;
            let lik = lu[i][k];
            for j in k + 1..4 {
                let ukj = lu[k][j];
                lu[i][j] -= lik * ukj;
            }
        }
    }
    let mut inv = [[T::zero(); 4]; 4];
    for col in 0..4 {
        // Solve L U x = P e_col.
        let mut x = [T::zero(); 4];
        for i in 0..4 {
            let mut s = if perm[i] == col { T::one() } else { T::zero() };
            for j in 0..i {
                s -= lu[i][j] * x[j];
            }
            x[i] = s;
        }
        for i in (0..4).rev() {
            let mut s = x[i];
            for j in i + 1..4 {
                s -= lu[i][j] * x[j];
            }
            x[i] = s / lu[i][i];
        }
        for i in 0..4 {
            inv[i][col] = x[i];
        }
    }
    inv
}

/// `WrapEllipsoid::CalcDistanceOnEllipsoid`: length of the polyline (1 mm
/// segments, at most 499) obtained by intersecting rays in the wrapping
/// plane with the ellipsoid. Normalised coordinates; returns the
/// (normalised) length and, when the polyline has interior points, its
/// second and second-to-last points.
#[allow(clippy::type_complexity)]
fn ellipsoid_surface_distance<T: Scalar>(
    r1: &Vec3<T>,
    r2: &Vec3<T>,
    a: [f64; 3],
    vs: &Vec3<T>,
    vs4: T,
    far_side_wrap: bool,
    factor: f64,
) -> (T, Option<(Vec3<T>, Vec3<T>)>) {
    const DESIRED_SEG_LENGTH: f64 = 0.001;
    let dr = *r1 - *r2;
    let len = dr.norm() / factor;
    if len.re() < DESIRED_SEG_LENGTH {
        return (len * factor, None);
    }
    let mut num_segments = (len.re() / DESIRED_SEG_LENGTH) as i64;
    if num_segments <= 0 {
        // Unreachable (len >= desired length); OpenSim returns len unscaled.
        return (len, None);
    }
    num_segments = num_segments.min(499);
    let num_interior = (num_segments - 1) as usize;

    let mut imax = 0;
    for i in 1..3 {
        if vs.0[i].re().abs() > vs.0[imax].re().abs() {
            imax = i;
        }
    }
    // a0: where the plane crosses axis imax.
    let mu = (-vs4) / vs.0[imax];
    let mut a0 = Vec3::<T>::zero();
    a0.0[imax] = mu;

    let ar1 = unit(&(*r1 - a0));
    let ar2 = unit(&(*r2 - a0));
    let phi0 = ar1.dot(&ar2).acos();
    let dphi = if far_side_wrap { -(c::<T>(2.0 * PI) - phi0) / (num_segments as f64) } else { phi0 / (num_segments as f64) };
    let vsz = unit(&ar1.cross(&ar2));
    let vsy = vsz.cross(&ar1);

    let mut f2 = Vec3::<T>::zero();
    for j in 0..3 {
        f2.0[j] = a0.0[j] / a[j];
    }
    let cc = f2.dot(&f2) - 1.0;

    let mut total = T::zero();
    let mut prev = *r1;
    let mut first = None;
    let mut last = *r1;
    for i in 0..num_interior {
        let phi = dphi * ((i + 1) as f64);
        let (sn, cs) = phi.sin_cos();
        let r = ar1.scale(cs) + vsy.scale(sn);
        let mut f1 = Vec3::<T>::zero();
        for j in 0..3 {
            f1.0[j] = r.0[j] / a[j];
        }
        let aa = f1.dot(&f1);
        let bb = f1.dot(&f2) * 2.0;
        let mu3 = (-bb + (sqr(bb) - aa * cc * 4.0).sqrt()) / (aa * 2.0);
        let s = a0 + r.scale(mu3);
        total += (s - prev).norm();
        if first.is_none() {
            first = Some(s);
        }
        last = s;
        prev = s;
    }
    total += (*r2 - prev).norm();
    (total, first.map(|f| (f, last)))
}

/// `WrapEllipsoid::findClosestPoint` (Graphics Gems IV, Eberly): closest
/// point on the ellipsoid with semi-axes `a` to `p`. Points within
/// `ROUNDOFF_ERROR` of a coordinate plane (or forced by `special_axis`) use
/// the 2-d ellipse solution. `dims` are the unscaled radii (OpenSim uses
/// them to choose the plane). Returns `prev` unchanged if Newton fails to
/// converge in 64 iterations (OpenSim leaves its output untouched).
fn find_closest_point<T: Scalar>(a: [f64; 3], dims: [f64; 3], p: &Vec3<T>, special_axis: Option<usize>, prev: &Vec3<T>) -> Vec3<T> {
    let [u, v, w] = p.0;
    let special = special_axis.or_else(|| {
        let mut axis = None;
        let mut min_sum = f64::INFINITY;
        for i in 0..3 {
            if p.0[i].re().abs() <= ROUNDOFF_ERROR {
                let s: f64 = (0..3).filter(|&j| j != i).map(|j| dims[j]).sum();
                if min_sum > s {
                    axis = Some(i);
                    min_sum = s;
                }
            }
        }
        axis
    });
    match special {
        Some(0) => {
            let (y, z) = closest_point_to_ellipse(a[1], a[2], v, w);
            return v3(u, y, z);
        }
        Some(1) => {
            let (z, x) = closest_point_to_ellipse(a[2], a[0], w, u);
            return v3(x, v, z);
        }
        Some(_) => {
            let (x, y) = closest_point_to_ellipse(a[0], a[1], u, v);
            return v3(x, y, w);
        }
        None => {}
    }
    let [a, b, cz] = a;
    let (a2, b2, c2) = (a * a, b * b, cz * cz);
    let a2u2 = u * u * a2;
    let b2v2 = v * v * b2;
    let c2w2 = w * w * c2;
    let mut t =
        if (sqr(u / a) + sqr(v / b) + sqr(w / cz)).re() < 1.0 { T::zero() } else { (u * u + v * v + w * w).sqrt() * a.max(b).max(cz) };
    for _ in 0..64 {
        let pp = t + a2;
        let qq = t + b2;
        let rr = t + c2;
        let (p2, q2, r2) = (pp * pp, qq * qq, rr * rr);
        let f = p2 * q2 * r2 - a2u2 * q2 * r2 - b2v2 * p2 * r2 - c2w2 * p2 * q2;
        if f.re().abs() < 1e-09 {
            return v3(u * a2 / pp, v * b2 / qq, w * c2 / rr);
        }
        let (pq, pr, qr) = (pp * qq, pp * rr, qq * rr);
        let pqr = pp * qq * rr;
        let fp = (pqr * (qr + pr + pq) - a2u2 * qr * (qq + rr) - b2v2 * pr * (pp + rr) - c2w2 * pq * (pp + qq)) * 2.0;
        t -= f / fp;
    }
    *prev
}

/// `WrapEllipsoid::closestPointToEllipse`: closest point on the ellipse
/// (x/a)² + (y/b)² = 1 to (u, v), with OpenSim's special cases near the axes.
fn closest_point_to_ellipse<T: Scalar>(a: f64, b: f64, u: T, v: T) -> (T, T) {
    let (a2, b2) = (a * a, b * b);
    let near_x = u.re().abs() <= ROUNDOFF_ERROR;
    let near_y = v.re().abs() <= ROUNDOFF_ERROR;
    if near_x && near_y {
        return if a < b { (c(if u.re() < 0.0 { -a } else { a }), v) } else { (u, c(if v.re() < 0.0 { -b } else { b })) };
    }
    if near_x {
        if a >= b || v.re().abs() >= b - a2 / b {
            return (u, c(if v.re() >= 0.0 { b } else { -b }));
        }
        let y = v * b2 / (b2 - a2);
        let ydb = y / b;
        return (((T::one() - ydb * ydb).abs()).sqrt() * a, y);
    }
    if near_y {
        if b >= a || u.re().abs() >= a - b2 / a {
            return (c(if u.re() >= 0.0 { a } else { -a }), v);
        }
        let x = u * a2 / (a2 - b2);
        let xda = x / a;
        return (x, ((T::one() - xda * xda).abs()).sqrt() * b);
    }
    let a2u2 = u * u * a2;
    let b2v2 = v * v * b2;
    let mut t = if (sqr(u / a) + sqr(v / b)).re() < 1.0 { T::zero() } else { (u * u + v * v).sqrt() * a.max(b) };
    let (mut pp, mut qq) = (t + a2, t + b2);
    for _ in 0..64 {
        pp = t + a2;
        qq = t + b2;
        let (p2, q2) = (pp * pp, qq * qq);
        let f = p2 * q2 - a2u2 * q2 - b2v2 * p2;
        if f.re().abs() < 1e-09 {
            break;
        }
        let fp = (pp * qq * (pp + qq) - a2u2 * qq - b2v2 * pp) * 2.0;
        t -= f / fp;
    }
    (u * a2 / pp, v * b2 / qq)
}
