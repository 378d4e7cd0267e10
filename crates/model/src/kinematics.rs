//! Forward kinematics: body poses, velocities and accelerations in ground,
//! and station (point) kinematics, for any [`Scalar`].
//!
//! Joint motion follows Simbody's function-based mobilizer, which OpenSim's
//! CustomJoint uses: R_FM = R(a₁,θ₁)·R(a₂,θ₂)·R(a₃,θ₃) (body-fixed sequence),
//! p_FM = Σ tᵢ τᵢ along axes of F, with θ = f(q).

use crate::math::{c, Mat3, Scalar, Transform, Vec3};
use crate::model::Model;

/// Workspace of the kinematics pass (like Pinocchio's `Data`): allocate once
/// per model and reuse.
#[derive(Debug, Clone)]
pub struct KinematicsData<T> {
    /// Body frame in ground, per body (0 = ground).
    pub x_ground: Vec<Transform<T>>,
    /// Angular velocity of each body in ground.
    pub angular_velocity: Vec<Vec3<T>>,
    /// Velocity of each body's origin in ground.
    pub linear_velocity: Vec<Vec3<T>>,
    /// Angular acceleration of each body in ground.
    pub angular_acceleration: Vec<Vec3<T>>,
    /// Acceleration of each body's origin in ground.
    pub linear_acceleration: Vec<Vec3<T>>,
    /// Per joint: origin of M in ground.
    pub joint_origin: Vec<Vec3<T>>,
    /// Per coordinate: partial angular velocity (in ground) of its joint's
    /// child w.r.t. the coordinate speed.
    pub partial_angular: Vec<Vec3<T>>,
    /// Per coordinate: partial velocity of the joint origin o_M w.r.t. the coordinate speed.
    pub partial_linear: Vec<Vec3<T>>,
}

impl<T: Scalar> KinematicsData<T> {
    pub fn new(model: &Model) -> Self {
        let nb = model.bodies.len();
        let nc = model.n_coordinates();
        KinematicsData {
            x_ground: vec![Transform::identity(); nb],
            angular_velocity: vec![Vec3::zero(); nb],
            linear_velocity: vec![Vec3::zero(); nb],
            angular_acceleration: vec![Vec3::zero(); nb],
            linear_acceleration: vec![Vec3::zero(); nb],
            joint_origin: vec![Vec3::zero(); model.joints.len()],
            partial_angular: vec![Vec3::zero(); nc],
            partial_linear: vec![Vec3::zero(); nc],
        }
    }

    /// Position of a station `p` (body frame) in ground.
    pub fn station_position(&self, body: usize, p: &Vec3<T>) -> Vec3<T> {
        self.x_ground[body].apply(p)
    }

    /// Velocity in ground of a station fixed on a body.
    pub fn station_velocity(&self, body: usize, p: &Vec3<T>) -> Vec3<T> {
        let r = self.x_ground[body].rotation.mul_vec(p);
        self.linear_velocity[body] + self.angular_velocity[body].cross(&r)
    }

    /// Acceleration in ground of a station fixed on a body.
    pub fn station_acceleration(&self, body: usize, p: &Vec3<T>) -> Vec3<T> {
        let r = self.x_ground[body].rotation.mul_vec(p);
        let w = self.angular_velocity[body];
        self.linear_acceleration[body] + self.angular_acceleration[body].cross(&r) + w.cross(&w.cross(&r))
    }
}

/// Which stages to compute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Stage {
    Position,
    Velocity,
    Acceleration,
}

/// Part of the tree for evaluations that need only some bodies (one block
/// of a Hessian): `term[b]` marks the bodies whose inertial wrench and
/// applied forces count in inverse dynamics, `joint[j]` the joints whose
/// kinematics are computed (those between ground and a term body or a body
/// whose kinematics are needed otherwise, e.g. for a distance).
#[derive(Debug, Clone, PartialEq)]
pub struct BodySubset {
    pub term: Vec<bool>,
    pub joint: Vec<bool>,
}

impl BodySubset {
    pub fn new(model: &Model, term_bodies: &[usize], kinematic_bodies: &[usize]) -> BodySubset {
        let mut term = vec![false; model.bodies.len()];
        let mut joint = vec![false; model.joints.len()];
        for &b in term_bodies {
            term[b] = true;
        }
        for &b in term_bodies.iter().chain(kinematic_bodies) {
            for j in model.joint_path(b) {
                joint[j] = true;
            }
        }
        BodySubset { term, joint }
    }
}

/// Forward kinematics. `qdot`/`qddot` are read only up to `stage`
/// (pass empty slices when not needed).
pub fn forward_kinematics<T: Scalar>(model: &Model, q: &[T], qdot: &[T], qddot: &[T], stage: Stage, data: &mut KinematicsData<T>) {
    forward_kinematics_subset(model, q, qdot, qddot, stage, data, None)
}

/// [`forward_kinematics`] of the joints `subset.joint` marks only (all when
/// None); the other bodies' entries in `data` are left as they were.
pub fn forward_kinematics_subset<T: Scalar>(
    model: &Model,
    q: &[T],
    qdot: &[T],
    qddot: &[T],
    stage: Stage,
    data: &mut KinematicsData<T>,
    subset: Option<&BodySubset>,
) {
    assert_eq!(q.len(), model.n_coordinates(), "q has the wrong length");
    if stage >= Stage::Velocity {
        assert_eq!(qdot.len(), q.len(), "qdot has the wrong length");
    }
    if stage >= Stage::Acceleration {
        assert_eq!(qddot.len(), q.len(), "qddot has the wrong length");
    }
    let zero = Vec3::<T>::zero();
    for (ji, joint) in model.joints.iter().enumerate() {
        if subset.is_some_and(|s| !s.joint[ji]) {
            continue;
        }
        let p = joint.parent;
        let x_gp = data.x_ground[p];
        let x_gf = if joint.x_parent_f == Transform::identity() { x_gp } else { x_gp.compose_f64(&joint.x_parent_f) };
        let r_gf = x_gf.rotation;

        // Relative motion of M in F (expressed in F).
        let mut r_fm = Mat3::<T>::identity();
        let (mut w_fm, mut al_fm) = (zero, zero);
        // Simbody's function-based mobilizer (OpenSim CustomJoint) forms the
        // velocity-dependent part of the angular acceleration as
        // V₁ × w₂ θ̇₂ + V₂ × w₃ θ̇₃, where V₁ is the angular velocity due to the
        // joint's first mobility alone and V₂ that with the third mobility's
        // speed zeroed (simbody MobilizedBodyImpl.h, FunctionBasedImpl::
        // buildHdot). This equals the exact (ω₁ × w₂) θ̇₂ + ((ω₁+ω₂) × w₃) θ̇₃
        // when rotation k is driven by the joint's k-th coordinate (the usual
        // case) and differs when one coordinate drives several rotations
        // (e.g. Rajagopal's walker knee). We reproduce OpenSim's numbers.
        let simbody = joint.function_based;
        let mut ws = [zero; 3];
        let mut thds = [T::zero(); 3];
        let omega_speeds = joint.angular_velocity_speeds;
        for (k, rot) in joint.rotations.iter().enumerate() {
            let (th, mut thd, mut thdd) = axis_motion(rot, q, qdot, qddot, stage);
            // Ball/Free: u is ω_FM in F, so each speed drives a fixed F axis
            // (as does the first rotation of any joint: r_fm is still 1).
            let w_axis = if omega_speeds || k == 0 { Vec3::from_f64(rot.axis) } else { r_fm.mul_vec_f64(&rot.axis) };
            if omega_speeds {
                let ci = rot.coordinate.expect("ball/free rotations have coordinates");
                if stage >= Stage::Velocity {
                    thd = qdot[ci];
                }
                if stage >= Stage::Acceleration {
                    thdd = qddot[ci];
                }
            }
            if stage >= Stage::Velocity {
                if stage >= Stage::Acceleration {
                    al_fm = al_fm + w_axis.scale(thdd);
                    if !simbody && !omega_speeds && k > 0 {
                        // d/dt w_axis = ω_FM(preceding rotations) × w_axis
                        al_fm = al_fm + w_fm.cross(&w_axis).scale(thd);
                    }
                }
                w_fm = w_fm + w_axis.scale(thd);
            }
            ws[k] = w_axis;
            thds[k] = thd;
            let r_k = Mat3::axis_angle(rot.axis, th);
            r_fm = if k == 0 { r_k } else { r_fm.mul_mat(&r_k) };
        }
        if simbody && stage >= Stage::Acceleration {
            let first = joint.coordinates.first().copied();
            let third = joint.coordinates.get(2).copied();
            let (mut v1, mut v2) = (zero, zero);
            for (k, rot) in joint.rotations.iter().enumerate() {
                let contrib = ws[k].scale(thds[k]);
                if rot.coordinate.is_some() && rot.coordinate == first {
                    v1 = v1 + contrib;
                }
                if third.is_none() || rot.coordinate != third {
                    v2 = v2 + contrib;
                }
            }
            for (k, rot) in joint.rotations.iter().enumerate() {
                match rot.slot {
                    1 => al_fm = al_fm + v1.cross(&ws[k]).scale(thds[k]),
                    2 => al_fm = al_fm + v2.cross(&ws[k]).scale(thds[k]),
                    _ => {}
                }
            }
        }
        let (mut p_fm, mut v_fm, mut a_fm) = (zero, zero, zero);
        for tr in &joint.translations {
            let (s, sd, sdd) = axis_motion(tr, q, qdot, qddot, stage);
            // The constant axis times the scalar (not a lifted vector product).
            let along = |x: T| Vec3(tr.axis.map(|a| x * a));
            p_fm = p_fm + along(s);
            if stage >= Stage::Velocity {
                v_fm = v_fm + along(sd);
            }
            if stage >= Stage::Acceleration {
                a_fm = a_fm + along(sdd);
            }
        }

        // Most joints only rotate: their M origin is F's (the products with
        // p_fm, v_fm and a_fm below are then exact zeros and skipped).
        let translates = !joint.translations.is_empty();
        let x_gm = if translates {
            x_gf.compose(&Transform { rotation: r_fm, translation: p_fm })
        } else {
            Transform { rotation: r_gf.mul_mat(&r_fm), translation: x_gf.translation }
        };
        let x_gb = if joint.x_m_child == Transform::identity() { x_gm } else { x_gm.compose_f64(&joint.x_m_child) };
        let b = joint.child;
        data.x_ground[b] = x_gb;
        let o_m = x_gm.translation;
        data.joint_origin[ji] = o_m;

        if stage >= Stage::Velocity {
            // Partial velocities of the joint's coordinates (for inverse dynamics).
            for &ci in &joint.coordinates {
                data.partial_angular[ci] = zero;
                data.partial_linear[ci] = zero;
            }
            // Each rotation's axis in F as the motion loop above found it
            // (after the preceding rotations; fixed in F for ball/free joints).
            for (k, rot) in joint.rotations.iter().enumerate() {
                if let Some(ci) = rot.coordinate {
                    let fp = rot.function.eval(q[ci])[1];
                    let w_axis_g = r_gf.mul_vec(&ws[k]);
                    data.partial_angular[ci] = data.partial_angular[ci] + w_axis_g.scale(fp);
                }
            }
            for tr in &joint.translations {
                if let Some(ci) = tr.coordinate {
                    let fp = tr.function.eval(q[ci])[1];
                    data.partial_linear[ci] = data.partial_linear[ci] + r_gf.mul_vec_f64(&tr.axis).scale(fp);
                }
            }

            let w_p = data.angular_velocity[p];
            let o_p = x_gp.translation;
            let o_f = x_gf.translation;
            let d = o_f - o_p;
            let (pr, v_rel) = if translates { (r_gf.mul_vec(&p_fm), r_gf.mul_vec(&v_fm)) } else { (zero, zero) };
            let w_rel = r_gf.mul_vec(&w_fm);
            let w_b = w_p + w_rel;
            let v_of = data.linear_velocity[p] + w_p.cross(&d);
            let v_om = if translates { v_of + w_p.cross(&pr) + v_rel } else { v_of };
            // The body origin's offset from M (zero, and skipped, for most joints).
            let offset = joint.x_m_child.translation.0 != [0.0; 3];
            let e = if offset { x_gb.translation - o_m } else { zero };
            data.angular_velocity[b] = w_b;
            data.linear_velocity[b] = if offset { v_om + w_b.cross(&e) } else { v_om };

            if stage >= Stage::Acceleration {
                let al_p = data.angular_acceleration[p];
                let al_b = al_p + r_gf.mul_vec(&al_fm) + w_p.cross(&w_rel);
                let a_of = data.linear_acceleration[p] + al_p.cross(&d) + w_p.cross(&w_p.cross(&d));
                let a_om = if translates {
                    a_of + al_p.cross(&pr) + w_p.cross(&w_p.cross(&pr)) + w_p.cross(&v_rel).scale_f64(2.0) + r_gf.mul_vec(&a_fm)
                } else {
                    a_of
                };
                data.angular_acceleration[b] = al_b;
                data.linear_acceleration[b] = if offset { a_om + al_b.cross(&e) + w_b.cross(&w_b.cross(&e)) } else { a_om };
            }
        }
    }
}

/// Angle (or displacement) of one joint axis and its first two time derivatives:
/// θ = f(q), θ̇ = f′ q̇, θ̈ = f′ q̈ + f″ q̇².
#[inline]
fn axis_motion<T: Scalar>(ax: &crate::model::JointAxis, q: &[T], qdot: &[T], qddot: &[T], stage: Stage) -> (T, T, T) {
    match ax.coordinate {
        None => (ax.function.value(c::<T>(0.0)), T::zero(), T::zero()),
        Some(ci) => {
            if stage == Stage::Position {
                return (ax.function.value(q[ci]), T::zero(), T::zero());
            }
            let [f, f1, f2] = ax.function.eval(q[ci]);
            let qd = qdot[ci];
            let thd = f1 * qd;
            let thdd = if stage >= Stage::Acceleration { f1 * qddot[ci] + f2 * qd * qd } else { T::zero() };
            (f, thd, thdd)
        }
    }
}
