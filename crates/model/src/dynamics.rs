//! Inverse dynamics of the multibody alone (no muscles or other forces):
//! τ(q, q̇, q̈) = M(q)q̈ + C(q, q̇) − G(q), as OpenSim's InverseDynamicsSolver
//! gives with every force disabled and constraints ignored.
//!
//! Recursive Newton–Euler in ground coordinates (Featherstone 2008, ch. 5):
//! the forward kinematics pass gives body accelerations; each body's
//! inertial-minus-gravity wrench is accumulated from the leaves to the root
//! and projected on each coordinate's partial velocities.

use crate::kinematics::{forward_kinematics, KinematicsData, Stage};
use crate::math::{Mat3, Scalar, Vec3};
use crate::model::Model;

/// Workspace for [`inverse_dynamics`].
#[derive(Debug, Clone)]
pub struct DynamicsData<T> {
    pub kin: KinematicsData<T>,
    /// Subtree force (ground frame) per body.
    force: Vec<Vec3<T>>,
    /// Subtree moment about the ground origin per body.
    moment: Vec<Vec3<T>>,
}

impl<T: Scalar> DynamicsData<T> {
    pub fn new(model: &Model) -> Self {
        let nb = model.bodies.len();
        DynamicsData { kin: KinematicsData::new(model), force: vec![Vec3::zero(); nb], moment: vec![Vec3::zero(); nb] }
    }
}

/// A force applied to a body at a point (both in ground).
#[derive(Debug, Clone, Copy)]
pub struct ExternalForce<T> {
    pub body: usize,
    pub force: Vec3<T>,
    pub point: Vec3<T>,
}

/// Generalized forces τ (one per coordinate, CoordinateSet order) needed to
/// produce accelerations `qddot` at (q, qdot) under gravity.
pub fn inverse_dynamics<T: Scalar>(model: &Model, q: &[T], qdot: &[T], qddot: &[T], data: &mut DynamicsData<T>, tau: &mut [T]) {
    inverse_dynamics_with_external(model, q, qdot, qddot, &[], data, tau)
}

/// Inverse dynamics with external forces (e.g. foot–ground contact): the
/// generalized forces still needed from actuators and passive elements, i.e.
/// τ = M q̈ + C − G − Σ Jᵀ F_ext.
pub fn inverse_dynamics_with_external<T: Scalar>(
    model: &Model,
    q: &[T],
    qdot: &[T],
    qddot: &[T],
    external: &[ExternalForce<T>],
    data: &mut DynamicsData<T>,
    tau: &mut [T],
) {
    forward_kinematics(model, q, qdot, qddot, Stage::Acceleration, &mut data.kin);
    inverse_dynamics_after_kinematics(model, external, data, tau);
}

/// The Newton–Euler pass of [`inverse_dynamics_with_external`] on
/// kinematics already computed to the acceleration stage in `data.kin`
/// (callers that need the kinematics first, e.g. for contact forces, avoid
/// computing them twice).
pub fn inverse_dynamics_after_kinematics<T: Scalar>(
    model: &Model,
    external: &[ExternalForce<T>],
    data: &mut DynamicsData<T>,
    tau: &mut [T],
) {
    inverse_dynamics_subset(model, external, data, tau, None)
}

/// [`inverse_dynamics_after_kinematics`] with only the wrenches of the
/// bodies `subset.term` marks (kinematics computed for `subset`, see
/// [`crate::kinematics::forward_kinematics_subset`]): τ = Σ_b J_bᵀ w_b over
/// those bodies, so that λᵀτ is the sum of their virtual powers
/// V_b(λ)ᵀ w_b. Coordinates of joints outside `subset.joint` get τ = 0;
/// `external` must act on term bodies only.
pub fn inverse_dynamics_subset<T: Scalar>(
    model: &Model,
    external: &[ExternalForce<T>],
    data: &mut DynamicsData<T>,
    tau: &mut [T],
    subset: Option<&crate::kinematics::BodySubset>,
) {
    assert_eq!(tau.len(), model.n_coordinates(), "tau has the wrong length");
    let g = Vec3::<T>::from_f64(model.gravity);
    let kin = &data.kin;
    for (b, body) in model.bodies.iter().enumerate() {
        if b == 0 || subset.is_some_and(|s| !s.term[b]) {
            data.force[b] = Vec3::zero();
            data.moment[b] = Vec3::zero();
            continue;
        }
        let x = &kin.x_ground[b];
        let r = x.rotation.mul_vec_f64(&body.mass_center);
        let com = x.translation + r;
        let w = kin.angular_velocity[b];
        let al = kin.angular_acceleration[b];
        let a_com = kin.linear_acceleration[b] + al.cross(&r) + w.cross(&w.cross(&r));
        let f = (a_com - g).scale_f64(body.mass);
        // Euler's equations in the body frame, n = R (I ω̇_B + ω_B × I ω_B)
        // with ω_B = Rᵀω (the same as with the inertia rotated into ground,
        // R I Rᵀ, in fewer products).
        let (w_b, al_b) = (x.rotation.tr_mul_vec(&w), x.rotation.tr_mul_vec(&al));
        let i_w = Mat3::<T>::const_mul_vec(&body.inertia, &w_b);
        let n_com = x.rotation.mul_vec(&(Mat3::<T>::const_mul_vec(&body.inertia, &al_b) + w_b.cross(&i_w)));
        data.force[b] = f;
        data.moment[b] = n_com + com.cross(&f);
    }
    for e in external {
        data.force[e.body] = data.force[e.body] - e.force;
        data.moment[e.body] = data.moment[e.body] - e.point.cross(&e.force);
    }
    // Leaves to root: add each subtree's wrench to its parent's.
    for (ji, joint) in model.joints.iter().enumerate().rev() {
        if subset.is_some_and(|s| !s.joint[ji]) {
            // No term body below: nothing to carry, and no kinematics here.
            for &ci in &joint.coordinates {
                tau[ci] = T::zero();
            }
            continue;
        }
        let b = joint.child;
        let (f, m) = (data.force[b], data.moment[b]);
        let o = kin.joint_origin[ji];
        let m_o = m - o.cross(&f);
        for &ci in &joint.coordinates {
            tau[ci] = kin.partial_angular[ci].dot(&m_o) + kin.partial_linear[ci].dot(&f);
        }
        let p = joint.parent;
        data.force[p] = data.force[p] + f;
        data.moment[p] = data.moment[p] + m;
    }
}
