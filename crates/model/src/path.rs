//! Muscle–tendon path geometry (OpenSim's GeometryPath): path points in
//! ground, wrapping over wrap objects; MTU length, lengthening speed and
//! moment arms (OpenSim's sign: r = −∂l/∂q).

pub use crate::geometry_path::{MusclePath, PathPoint, PointKind};
use crate::kinematics::{forward_kinematics, KinematicsData, Stage};
use crate::math::{Scalar, Transform, Vec3};
use crate::model::Model;
use crate::wrap::{compute_wrapped_path, PointSetMap, WrappedPath};
use num_dual::Dual64;

// The geometry methods of [`MusclePath`] live here rather than with the type:
// they need the model's wrap objects and the kinematics, which depend on
// `Model`, and `Model` holds the paths.
impl MusclePath {
    /// Active path points in ground, in order.
    pub fn points_in_ground<T: Scalar>(&self, q: &[T], kin: &KinematicsData<T>, out: &mut Vec<Vec3<T>>) {
        out.clear();
        for p in &self.points {
            let local: Vec3<T> = match &p.kind {
                PointKind::Fixed(l) => Vec3::from_f64(*l),
                PointKind::Conditional { location, coordinate, range } => {
                    let v = q[*coordinate].re();
                    if v < range[0] || v > range[1] {
                        continue;
                    }
                    Vec3::from_f64(*location)
                }
                PointKind::Moving { location, components } => {
                    let mut l = Vec3::<T>::from_f64(*location);
                    for (k, comp) in components.iter().enumerate() {
                        if let Some((ci, f)) = comp {
                            l.0[k] = f.value(q[*ci]);
                        }
                    }
                    l
                }
            };
            out.push(kin.x_ground[p.body].apply(&local));
        }
    }

    /// MTU length at the configuration of `kin` (position stage computed for `q`).
    pub fn length<T: Scalar>(&self, model: &Model, q: &[T], kin: &KinematicsData<T>, buf: &mut Vec<Vec3<T>>) -> T {
        self.points_in_ground(q, kin, buf);
        if self.wraps.is_empty() {
            let mut l = T::zero();
            for w in buf.windows(2) {
                l += (w[1] - w[0]).norm();
            }
            return l;
        }
        // Wrapping: PathWrap ranges index the whole PathPointSet, so map the
        // active points back to their set indices.
        let set_index: Vec<usize> = self.active_indices(q);
        // Frames in ground of the wrap objects this path uses (others unused).
        let mut frames = vec![Transform::<T>::identity(); model.wrap_objects.len()];
        for w in &self.wraps {
            let o = &model.wrap_objects[w.object];
            frames[w.object] = kin.x_ground[o.body].compose(&Transform::lift(&o.x_body_wrap));
        }
        let mut out = WrappedPath::new();
        let map = PointSetMap { set_index: &set_index, set_len: self.points.len() };
        compute_wrapped_path(buf, Some(map), &self.wraps, &model.wrap_objects, &frames, &mut out)
    }
}

/// MTU lengths of all muscles at `q`.
pub fn muscle_lengths<T: Scalar>(model: &Model, q: &[T], kin: &mut KinematicsData<T>) -> Vec<T> {
    forward_kinematics(model, q, &[], &[], Stage::Position, kin);
    let mut buf = Vec::new();
    model.muscles.iter().map(|m| m.path.length(model, q, kin, &mut buf)).collect()
}

/// Lengths, lengthening speeds and moment arms of all muscles at (q, u),
/// computed with forward-mode dual numbers (exact derivatives). Moment arms
/// are −∂l/∂q, except for Ball/Free rotational coordinates, where (as
/// OpenSim) they are conjugate to the angular-velocity speeds.
#[derive(Debug, Clone)]
pub struct MuscleGeometry {
    pub length: Vec<f64>,
    pub lengthening_speed: Vec<f64>,
    /// Per muscle: (coordinate, moment arm) for each spanned coordinate.
    pub moment_arms: Vec<Vec<(usize, f64)>>,
}

pub fn muscle_geometry(model: &Model, q: &[f64], qdot: &[f64]) -> MuscleGeometry {
    let n = model.n_coordinates();
    let mut kin = KinematicsData::<Dual64>::new(model);
    let mut buf = Vec::new();
    // Lengths and speeds: one directional derivative along q̇ (`qdot` holds
    // generalized speeds; Ball/Free rotations are converted to Euler rates).
    let rates = model.qdot_from_speeds(q, qdot);
    let qd: Vec<Dual64> = (0..n).map(|i| Dual64::new(q[i], rates[i])).collect();
    forward_kinematics(model, &qd, &[], &[], Stage::Position, &mut kin);
    let mut length = Vec::with_capacity(model.muscles.len());
    let mut speed = Vec::with_capacity(model.muscles.len());
    for m in &model.muscles {
        let l = m.path.length(model, &qd, &kin, &mut buf);
        length.push(l.re);
        speed.push(l.eps);
    }
    // Moment arms: one pass per coordinate that some muscle spans.
    let mut moment_arms: Vec<Vec<(usize, f64)>> = vec![Vec::new(); model.muscles.len()];
    for ci in 0..n {
        let users: Vec<usize> = (0..model.muscles.len()).filter(|&k| model.muscles[k].spanned_coordinates.contains(&ci)).collect();
        if users.is_empty() {
            continue;
        }
        let qd: Vec<Dual64> = (0..n).map(|i| Dual64::new(q[i], if i == ci { 1.0 } else { 0.0 })).collect();
        forward_kinematics(model, &qd, &[], &[], Stage::Position, &mut kin);
        for k in users {
            let l = model.muscles[k].path.length(model, &qd, &kin, &mut buf);
            moment_arms[k].push((ci, -l.eps));
        }
    }
    for arms in moment_arms.iter_mut() {
        model.moment_arms_to_speed_space(q, arms);
    }
    MuscleGeometry { length, lengthening_speed: speed, moment_arms }
}
