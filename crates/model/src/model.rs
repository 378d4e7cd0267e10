//! The computable multibody model: bodies in a tree, joints as sequences of
//! rotations and translations driven by coordinates, markers and muscle paths.
//!
//! Like Pinocchio's `Model`, it is immutable after construction; algorithms
//! are free functions over (model, workspace, state) in other modules.

use crate::error::merr;
pub use crate::error::ModelError;
use crate::function::Function;
use crate::geometry_path::MusclePath;
use crate::math::{Mat3, Transform};
use crate::path_build::{build_path, build_wrap_object, NameIndex};
use crate::wrap::WrapObject;
use predgait_osim::{FrameRef, JointKind, MotionType, MuscleClass, OsimModel};
use std::collections::HashMap;

/// A rigid body. Body 0 is ground.
#[derive(Debug, Clone)]
pub struct Body {
    pub name: String,
    pub mass: f64,
    /// Mass center in the body frame.
    pub mass_center: [f64; 3],
    /// Inertia about the mass center, body axes.
    pub inertia: [[f64; 3]; 3],
    /// The joint whose child this body is (None for ground).
    pub joint: Option<usize>,
}

/// One rotation or translation of a joint: angle/displacement = f(q_coordinate).
#[derive(Debug, Clone)]
pub struct JointAxis {
    /// Unit axis; rotations: in the frame after the preceding rotations
    /// (body-fixed sequence); translations: in the joint's parent frame F.
    pub axis: [f64; 3],
    /// Driving coordinate (None: constant `function(0)`).
    pub coordinate: Option<usize>,
    pub function: Function,
    /// Position in the joint's SpatialTransform (rotation1..3 → 0..2,
    /// translation1..3 → 0..2).
    pub slot: usize,
}

/// A joint: X_FM(q) between frame F fixed in the parent and frame M fixed in the child.
#[derive(Debug, Clone)]
pub struct Joint {
    pub name: String,
    pub class: &'static str,
    pub parent: usize,
    pub child: usize,
    /// F in the parent body frame.
    pub x_parent_f: Transform<f64>,
    /// The child body frame in M (inverse of M in the child body frame).
    pub x_m_child: Transform<f64>,
    /// Rotations applied in order (body-fixed).
    pub rotations: Vec<JointAxis>,
    /// Translations along axes of F.
    pub translations: Vec<JointAxis>,
    /// Coordinates of this joint.
    pub coordinates: Vec<usize>,
    /// CustomJoint: Simbody's function-based mobilizer, whose velocity-
    /// dependent acceleration term we reproduce (see kinematics.rs).
    pub function_based: bool,
    /// BallJoint/FreeJoint: the rotational coordinates are body-fixed XYZ
    /// Euler angles, but their speeds are the components (in F) of the
    /// angular velocity of M in F, as Simbody's Ball/Free mobilizers define
    /// generalized speeds u. Generalized forces are then conjugate to u.
    pub angular_velocity_speeds: bool,
}

/// A generalized coordinate.
#[derive(Debug, Clone)]
pub struct Coordinate {
    pub name: String,
    pub joint: usize,
    pub motion_type: MotionType,
    pub default_value: f64,
    pub default_speed: f64,
    pub range: [f64; 2],
    pub clamped: bool,
    pub locked: bool,
}

/// A point fixed on a body.
#[derive(Debug, Clone)]
pub struct Marker {
    pub name: String,
    pub body: usize,
    pub location: [f64; 3],
}

/// A muscle–tendon unit: MTU parameters (from the file) and its path.
#[derive(Debug, Clone)]
pub struct Muscle {
    pub name: String,
    pub class: MuscleClass,
    pub max_isometric_force: f64,
    pub optimal_fiber_length: f64,
    pub tendon_slack_length: f64,
    pub pennation_angle_at_optimal: f64,
    pub max_contraction_velocity: f64,
    pub path: MusclePath,
    /// Coordinates whose change can change this muscle's length (sorted).
    pub spanned_coordinates: Vec<usize>,
    /// The file's description (class-specific parameters).
    pub spec: predgait_osim::MuscleSpec,
}

/// The model.
#[derive(Debug, Clone)]
pub struct Model {
    pub name: String,
    pub gravity: [f64; 3],
    pub bodies: Vec<Body>,
    /// Joints in topological order: a joint's parent body is ground or the
    /// child of an earlier joint.
    pub joints: Vec<Joint>,
    /// Coordinates in OpenSim's CoordinateSet order.
    pub coordinates: Vec<Coordinate>,
    pub markers: Vec<Marker>,
    pub muscles: Vec<Muscle>,
    pub wrap_objects: Vec<WrapObject>,
    /// The file contents this model was built from (forces, contact, …).
    pub source: OsimModel,
    body_index: HashMap<String, usize>,
    coordinate_index: HashMap<String, usize>,
}

impl Model {
    /// Build a computable model from a parsed `.osim`.
    pub fn from_osim(spec: &OsimModel) -> Result<Model, ModelError> {
        let mut bodies = vec![Body { name: "ground".into(), mass: 0.0, mass_center: [0.0; 3], inertia: [[0.0; 3]; 3], joint: None }];
        let mut body_index = HashMap::new();
        body_index.insert("ground".to_string(), 0);
        for b in &spec.bodies {
            let [ixx, iyy, izz, ixy, ixz, iyz] = b.inertia;
            body_index.insert(b.name.clone(), bodies.len());
            bodies.push(Body {
                name: b.name.clone(),
                mass: b.mass,
                mass_center: b.mass_center,
                inertia: [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]],
                joint: None,
            });
        }
        let frame = |fr: &FrameRef, what: &str| -> Result<(usize, Transform<f64>), ModelError> {
            let b = *body_index.get(&fr.body).ok_or_else(|| merr(what, format!("unknown body '{}'", fr.body)))?;
            let mut x = Transform::identity();
            for o in &fr.offsets {
                x = x.compose(&Transform::from_f64(o.translation, o.orientation));
            }
            Ok((b, x))
        };

        // Coordinates in file order (OpenSim's CoordinateSet order is joint order, then coordinate order).
        let mut coordinates = Vec::new();
        let mut coordinate_index = HashMap::new();
        for (ji, j) in spec.joints.iter().enumerate() {
            for c in &j.coordinates {
                coordinate_index.insert(c.name.clone(), coordinates.len());
                coordinates.push(Coordinate {
                    name: c.name.clone(),
                    joint: ji,
                    motion_type: c.motion_type.unwrap_or(MotionType::Rotational),
                    default_value: c.default_value,
                    default_speed: c.default_speed,
                    range: c.range,
                    clamped: c.clamped,
                    locked: c.locked,
                });
            }
        }

        // Joints, then topological order.
        let mut joints: Vec<Joint> = Vec::new();
        for j in &spec.joints {
            let what = format!("joint '{}'", j.name);
            let (parent, x_parent_f) = frame(&j.parent, &what)?;
            let (child, x_child_m) = frame(&j.child, &what)?;
            if child == 0 {
                return Err(merr(&what, "ground cannot be the child of a joint"));
            }
            if parent == child {
                return Err(merr(&what, "parent and child are the same body"));
            }
            let coords: Vec<usize> = j.coordinates.iter().map(|c| coordinate_index[&c.name]).collect();
            let lin = || Function::Linear { slope: 1.0, intercept: 0.0 };
            let ax = |axis: [f64; 3], k: usize, slot: usize| JointAxis { axis, coordinate: Some(coords[k]), function: lin(), slot };
            let (ex, ey, ez) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
            let (rotations, translations) = match &j.kind {
                JointKind::Custom { axes } => {
                    let mut rs = Vec::new();
                    let mut ts = Vec::new();
                    for (i, a) in axes.iter().enumerate() {
                        let function = Function::from_spec(&a.function).map_err(|m| merr(&what, format!("{}: {m}", a.name)))?;
                        let coordinate = a.coordinates.first().map(|cn| coordinate_index[cn]);
                        // Axes that never move and are zero are dropped.
                        if coordinate.is_none() && function.value(0.0f64) == 0.0 {
                            continue;
                        }
                        let jaxis = JointAxis { axis: a.axis, coordinate, function, slot: i % 3 };
                        if i < 3 {
                            rs.push(jaxis);
                        } else {
                            ts.push(jaxis);
                        }
                    }
                    (rs, ts)
                }
                JointKind::Pin => (vec![ax(ez, 0, 0)], vec![]),
                JointKind::Slider => (vec![], vec![ax(ex, 0, 0)]),
                JointKind::Weld => (vec![], vec![]),
                JointKind::Planar => (vec![ax(ez, 0, 0)], vec![ax(ex, 1, 0), ax(ey, 2, 1)]),
                JointKind::Universal => (vec![ax(ex, 0, 0), ax(ey, 1, 1)], vec![]),
                JointKind::Ball => (vec![ax(ex, 0, 0), ax(ey, 1, 1), ax(ez, 2, 2)], vec![]),
                JointKind::Free => (vec![ax(ex, 0, 0), ax(ey, 1, 1), ax(ez, 2, 2)], vec![ax(ex, 3, 0), ax(ey, 4, 1), ax(ez, 5, 2)]),
            };
            // 4.x files leave the motion type to the joint (OpenSim's rule:
            // rotation by identity function → rotational, translation only →
            // translational, anything else → coupled).
            for (k, &ci) in coords.iter().enumerate() {
                if j.coordinates[k].motion_type.is_some() {
                    continue;
                }
                let identity = |f: &Function| matches!(f, Function::Linear { slope, intercept } if *slope == 1.0 && *intercept == 0.0);
                let rot: Vec<&JointAxis> = rotations.iter().filter(|r| r.coordinate == Some(ci)).collect();
                let tr: Vec<&JointAxis> = translations.iter().filter(|t| t.coordinate == Some(ci)).collect();
                coordinates[ci].motion_type = match (rot.len(), tr.len()) {
                    (1, 0) if identity(&rot[0].function) => MotionType::Rotational,
                    (0, 1) if identity(&tr[0].function) => MotionType::Translational,
                    (0, 0) => MotionType::Rotational,
                    _ => MotionType::Coupled,
                };
            }
            joints.push(Joint {
                name: j.name.clone(),
                class: j.kind.class_name(),
                parent,
                child,
                x_parent_f,
                x_m_child: x_child_m.inverse(),
                rotations,
                translations,
                coordinates: coords,
                function_based: matches!(j.kind, JointKind::Custom { .. }),
                angular_velocity_speeds: matches!(j.kind, JointKind::Ball | JointKind::Free),
            });
        }
        // Every body needs exactly one joint; order joints parent-first.
        for (ji, j) in joints.iter().enumerate() {
            if let Some(prev) = bodies[j.child].joint {
                return Err(merr(
                    format!("body '{}'", bodies[j.child].name),
                    format!("is the child of two joints ('{}' and '{}'); closed loops need constraints", joints[prev].name, j.name),
                ));
            }
            bodies[j.child].joint = Some(ji);
        }
        for b in bodies.iter().skip(1) {
            if b.joint.is_none() {
                return Err(merr(format!("body '{}'", b.name), "is not connected to the model by any joint"));
            }
        }
        let mut order = Vec::with_capacity(joints.len());
        let mut placed = vec![false; bodies.len()];
        placed[0] = true;
        while order.len() < joints.len() {
            let before = order.len();
            for (ji, j) in joints.iter().enumerate() {
                if !placed[j.child] && placed[j.parent] {
                    placed[j.child] = true;
                    order.push(ji);
                }
            }
            if order.len() == before {
                let stuck = joints.iter().find(|j| !placed[j.child]).expect("an unplaced joint");
                return Err(merr(format!("joint '{}'", stuck.name), "is part of a kinematic loop or not connected to ground"));
            }
        }
        let mut new_index = vec![0; joints.len()];
        for (new, &old) in order.iter().enumerate() {
            new_index[old] = new;
        }
        let joints: Vec<Joint> = order.iter().map(|&i| joints[i].clone()).collect();
        for b in bodies.iter_mut() {
            b.joint = b.joint.map(|j| new_index[j]);
        }
        for c in coordinates.iter_mut() {
            c.joint = new_index[c.joint];
        }

        let mut markers = Vec::new();
        for m in &spec.markers {
            let (b, x) = frame(&m.frame, &format!("marker '{}'", m.name))?;
            let p = x.apply(&crate::math::Vec3::from_f64(m.location));
            markers.push(Marker { name: m.name.clone(), body: b, location: p.0 });
        }

        // Wrap objects.
        let mut wrap_objects = Vec::new();
        let mut wrap_index = HashMap::new();
        let ground_wraps = spec.ground_wrap_objects.iter().map(|w| (0usize, w));
        let bi = &body_index;
        let body_wraps = spec.bodies.iter().flat_map(|b| b.wrap_objects.iter().map(move |w| (bi[&b.name], w)));
        for (b, w) in ground_wraps.chain(body_wraps) {
            wrap_index.insert(w.name.clone(), wrap_objects.len());
            wrap_objects.push(build_wrap_object(w, b)?);
        }

        let mut model = Model {
            name: spec.name.clone(),
            gravity: spec.gravity,
            bodies,
            joints,
            coordinates,
            markers,
            muscles: Vec::new(),
            wrap_objects,
            source: spec.clone(),
            body_index,
            coordinate_index,
        };

        for f in &spec.forces {
            if let predgait_osim::ForceSpec::Muscle(m) = f {
                let what = format!("muscle '{}'", m.name);
                let names = NameIndex { bodies: &model.body_index, coordinates: &model.coordinate_index, wrap_objects: &wrap_index };
                let path = build_path(&m.path, &names, &what)?;
                let spanned = model.coordinates_spanned(&path);
                model.muscles.push(Muscle {
                    name: m.name.clone(),
                    class: m.class,
                    max_isometric_force: m.max_isometric_force,
                    optimal_fiber_length: m.optimal_fiber_length,
                    tendon_slack_length: m.tendon_slack_length,
                    pennation_angle_at_optimal: m.pennation_angle_at_optimal,
                    max_contraction_velocity: m.max_contraction_velocity,
                    path,
                    spanned_coordinates: spanned,
                    spec: m.clone(),
                });
            }
        }
        Ok(model)
    }

    pub fn n_coordinates(&self) -> usize {
        self.coordinates.len()
    }
    pub fn body(&self, name: &str) -> Option<usize> {
        self.body_index.get(name).copied()
    }
    pub fn coordinate(&self, name: &str) -> Option<usize> {
        self.coordinate_index.get(name).copied()
    }
    pub fn muscle(&self, name: &str) -> Option<usize> {
        self.muscles.iter().position(|m| m.name == name)
    }
    /// The joints between a body and ground, from the body up (ground: none).
    pub fn joint_path(&self, body: usize) -> Vec<usize> {
        let mut path = Vec::new();
        let mut b = body;
        while let Some(j) = self.bodies[b].joint {
            path.push(j);
            b = self.joints[j].parent;
        }
        path
    }
    /// The coordinates a body's pose and motion depend on: those of the
    /// joints between it and ground, and any their axis functions read.
    pub fn path_coordinates(&self, body: usize) -> Vec<usize> {
        let mut out = Vec::new();
        for j in self.joint_path(body) {
            let joint = &self.joints[j];
            let axes = joint.rotations.iter().chain(&joint.translations).filter_map(|a| a.coordinate);
            for c in joint.coordinates.iter().copied().chain(axes) {
                if !out.contains(&c) {
                    out.push(c);
                }
            }
        }
        out
    }
    /// Default coordinate values.
    pub fn default_q(&self) -> Vec<f64> {
        self.coordinates.iter().map(|c| c.default_value).collect()
    }
    /// Total mass.
    pub fn mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum()
    }

    /// Time derivatives of the coordinates from the generalized speeds:
    /// q̇ = u except for Ball/Free rotations, whose u is ω_FM in F and
    /// q̇ = E(q)⁻¹ u with E = [x, Rx(q₀) y, Rx(q₀) Ry(q₁) z].
    pub fn qdot_from_speeds(&self, q: &[f64], u: &[f64]) -> Vec<f64> {
        let mut qd = u.to_vec();
        for j in self.joints.iter().filter(|j| j.angular_velocity_speeds) {
            let c: Vec<usize> = j.rotations.iter().filter_map(|r| r.coordinate).collect();
            let e = euler_rate_matrix(q[c[0]], q[c[1]]);
            let x = solve3(&e, [u[c[0]], u[c[1]], u[c[2]]]);
            for k in 0..3 {
                qd[c[k]] = x[k];
            }
        }
        qd
    }

    /// Convert moment arms −∂l/∂q (sparse, per coordinate) to the
    /// generalized-speed convention OpenSim reports: for Ball/Free rotations
    /// r_u = E(q)⁻ᵀ r_q (conjugate to the angular-velocity speeds).
    pub fn moment_arms_to_speed_space(&self, q: &[f64], arms: &mut [(usize, f64)]) {
        for j in self.joints.iter().filter(|j| j.angular_velocity_speeds) {
            let c: Vec<usize> = j.rotations.iter().filter_map(|r| r.coordinate).collect();
            if !arms.iter().any(|(k, _)| c.contains(k)) {
                continue;
            }
            let get = |k: usize| arms.iter().find(|(i, _)| *i == c[k]).map(|x| x.1).unwrap_or(0.0);
            let rq = [get(0), get(1), get(2)];
            let et = euler_rate_matrix(q[c[0]], q[c[1]]).transpose();
            let ru = solve3(&et, rq);
            for (i, r) in arms.iter_mut() {
                if let Some(k) = c.iter().position(|x| x == i) {
                    *r = ru[k];
                }
            }
        }
    }

    /// Coordinates of the joints between `body` and its ancestor `ancestor`.
    fn chain_coordinates(&self, body: usize, ancestor: usize, out: &mut Vec<usize>) {
        for j in self.joint_path(body).into_iter().take_while(|&j| self.joints[j].child != ancestor) {
            out.extend(self.joints[j].coordinates.iter().copied());
        }
    }

    /// The body and its ancestors up to ground.
    fn ancestors(&self, body: usize) -> Vec<usize> {
        std::iter::once(body).chain(self.joint_path(body).into_iter().map(|j| self.joints[j].parent)).collect()
    }

    /// Coordinates whose change can move a path: joints between the bodies it
    /// touches (up to their common ancestor) plus those driving its
    /// conditional/moving points.
    fn coordinates_spanned(&self, path: &MusclePath) -> Vec<usize> {
        let bodies = path.bodies(&self.wrap_objects);
        let mut common: Option<Vec<usize>> = None;
        for &b in &bodies {
            let anc = self.ancestors(b);
            common = Some(match common {
                None => anc,
                Some(c) => c.into_iter().filter(|x| anc.contains(x)).collect(),
            });
        }
        let lca = common.and_then(|c| c.first().copied()).unwrap_or(0);
        let mut out = Vec::new();
        for &b in &bodies {
            self.chain_coordinates(b, lca, &mut out);
        }
        out.extend(path.driving_coordinates());
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// E(q) of body-fixed XYZ Euler angles: ω (in F) = E q̇, columns
/// x, Rx(q₀) y, Rx(q₀) Ry(q₁) z.
pub fn euler_rate_matrix(q0: f64, q1: f64) -> Mat3<f64> {
    let rx = Mat3::<f64>::axis_angle([1.0, 0.0, 0.0], q0);
    let rxy = rx.mul_mat(&Mat3::axis_angle([0.0, 1.0, 0.0], q1));
    let c1 = [1.0, 0.0, 0.0];
    let c2 = rx.mul_vec(&crate::math::Vec3([0.0, 1.0, 0.0])).0;
    let c3 = rxy.mul_vec(&crate::math::Vec3([0.0, 0.0, 1.0])).0;
    Mat3([[c1[0], c2[0], c3[0]], [c1[1], c2[1], c3[1]], [c1[2], c2[2], c3[2]]])
}

/// Solve the 3×3 system A x = b (Cramer's rule; A well conditioned away from
/// the Euler-angle singularity q₁ = ±π/2).
fn solve3(a: &Mat3<f64>, b: [f64; 3]) -> [f64; 3] {
    let m = &a.0;
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(m);
    let mut x = [0.0; 3];
    for k in 0..3 {
        let mut mk = *m;
        for i in 0..3 {
            mk[i][k] = b[i];
        }
        x[k] = det(&mk) / d;
    }
    x
}
