//! The non-muscle force elements of a model, resolved against its bodies and
//! coordinates: foot–ground contact, passive joint torques and coordinate
//! actuators, evaluated at a state for any [`Scalar`].
//!
//! HuntCrossleyForce (e.g. gait9dof18musc) is converted to the smooth
//! SmoothSphereHalfSpaceForce by [`HuntCrossleySphereHalfSpace::to_smooth`]:
//! the same Hertz stiffness (plane-strain moduli combined as Simbody does),
//! dissipation and friction, with OpenSim's default smoothing
//! (constant contact force 1e-5 N, Hertz smoothing 300, Hunt–Crossley
//! smoothing 50). With these defaults the smooth normal force differs from
//! the original by up to ~20 % at forces above 100 N (measured on
//! gait9dof18musc, fixtures/contact); tighter smoothing (1e-8, 1000, 200)
//! brings it to 0.02 %.

use crate::actuator::{ActivationCoordinateActuator, CoordinateActuator};
use crate::contact::{
    ContactForce, HalfSpaceKinematics, HuntCrossleyMaterial, HuntCrossleySphereHalfSpace, SmoothSphereHalfSpace, SphereKinematics,
};
use crate::error::{merr, ModelError};
use crate::kinematics::KinematicsData;
use crate::math::{Scalar, Transform, Vec3};
use crate::model::Model;
use crate::passive::{CoordinateLimitForce, ExponentialLimitTorque, SpringGeneralizedForce};
use predgait_osim::{ContactShape, ForceSpec, FrameRef, MotionType};

/// A sphere on a body against a half-space fixed in ground.
#[derive(Debug, Clone)]
pub struct ContactElement {
    pub name: String,
    pub sphere_body: usize,
    /// Sphere centre in the body frame.
    pub location_in_body: [f64; 3],
    pub half_space: Transform<f64>,
    pub params: SmoothSphereHalfSpace,
    /// True when converted from a HuntCrossleyForce.
    pub converted_from_hunt_crossley: bool,
}

/// A passive generalized force on one coordinate.
#[derive(Debug, Clone)]
pub enum PassiveElement {
    CoordinateLimit(CoordinateLimitForce),
    Spring(SpringGeneralizedForce),
    /// PredSim-style exponential limit torque with damping.
    ExponentialLimit(ExponentialLimitTorque),
}

#[derive(Debug, Clone)]
pub struct Passive {
    pub name: String,
    pub coordinate: usize,
    pub element: PassiveElement,
}

#[derive(Debug, Clone)]
pub enum ActuatorKind {
    Coordinate(CoordinateActuator),
    Activation(ActivationCoordinateActuator),
}

#[derive(Debug, Clone)]
pub struct Actuator {
    pub name: String,
    pub coordinate: usize,
    pub kind: ActuatorKind,
    pub min_control: f64,
    pub max_control: f64,
}

/// All non-muscle force elements of a model.
#[derive(Debug, Clone, Default)]
pub struct ForceElements {
    /// Smooth the friction law's `min(v/vt, 1)` with this ε (None: OpenSim's
    /// exact kinked law). Optimization sets it.
    pub smooth_friction: Option<f64>,
    pub contacts: Vec<ContactElement>,
    pub passive: Vec<Passive>,
    pub actuators: Vec<Actuator>,
}

/// PredSim's default exponential limit-torque coefficients (facts of
/// PredSim's default coordinate-limit table: τ = K1 e^{K2(q−θ2)} +
/// K3 e^{K4(q−θ1)}), as (name, K1, K2, K3, K4, θ1 = lower, θ2 = upper).
pub const PREDSIM_LIMIT_TORQUES: &[(&str, f64, f64, f64, f64, f64, f64)] = &[
    ("hip_flexion", -2.44, 5.05, 1.51, -21.88, -0.6981, 1.81),
    ("hip_adduction", -0.03, 14.94, 0.03, -14.94, -0.5, 0.5),
    ("hip_rotation", -0.03, 14.94, 0.03, -14.94, -0.92, 0.92),
    ("knee_angle", -6.09, 33.94, 11.03, -11.33, -2.4, 0.13),
    ("ankle_angle", -2.03, 38.11, 0.18, -12.12, -0.74, 0.52),
    ("subtalar_angle", -60.21, 16.32, 60.21, -16.32, -0.65, 0.65),
    ("mtp_angle", -0.9, 14.87, 0.18, -70.08, 0.0, 1.13446401379631),
    ("lumbar_extension", -0.35, 30.72, 0.25, -20.36, -std::f64::consts::FRAC_PI_6, 0.17),
    ("lumbar_bending", -0.25, 20.36, 0.25, -20.36, -0.349065850398866, 0.349065850398866),
    ("lumbar_rotation", -0.25, 20.36, 0.25, -20.36, -0.349065850398866, 0.349065850398866),
];

/// PredSim's coefficients for a coordinate (by name, `_r`/`_l` stripped),
/// converted to [`ExponentialLimitTorque`]'s positive form.
pub fn predsim_limit_torque(name: &str, damping: f64) -> Option<ExponentialLimitTorque> {
    let base = name.strip_suffix("_r").or_else(|| name.strip_suffix("_l")).unwrap_or(name);
    PREDSIM_LIMIT_TORQUES.iter().find(|r| r.0 == base).map(|&(_, k1, k2, k3, k4, lower, upper)| ExponentialLimitTorque {
        k1: -k1,
        k2,
        k3,
        k4: -k4,
        upper,
        lower,
        damping,
    })
}

fn frame_in_body(model: &Model, fr: &FrameRef, what: &str) -> Result<(usize, Transform<f64>), ModelError> {
    let b = model.body(&fr.body).ok_or_else(|| merr(what, format!("unknown body '{}'", fr.body)))?;
    let mut x = Transform::identity();
    for o in &fr.offsets {
        x = x.compose(&Transform::from_f64(o.translation, o.orientation));
    }
    Ok((b, x))
}

impl ForceElements {
    /// Resolve the model's contact, passive and actuator components.
    pub fn from_model(model: &Model) -> Result<ForceElements, ModelError> {
        let src = &model.source;
        let geometry = |name: &str, what: &str| {
            src.contact_geometry.iter().find(|g| g.name == name).ok_or_else(|| merr(what, format!("unknown contact geometry '{name}'")))
        };
        let coord = |name: &str, what: &str| model.coordinate(name).ok_or_else(|| merr(what, format!("unknown coordinate '{name}'")));
        let sphere_in_body = |g: &predgait_osim::ContactGeometrySpec, what: &str| -> Result<(usize, [f64; 3], f64), ModelError> {
            let ContactShape::Sphere { radius } = g.shape else {
                return Err(merr(what, format!("'{}' is not a ContactSphere", g.name)));
            };
            let (b, x) = frame_in_body(model, &g.frame, what)?;
            Ok((b, x.apply(&Vec3::from_f64(g.location)).0, radius))
        };
        let half_space_in_ground = |g: &predgait_osim::ContactGeometrySpec, what: &str| -> Result<Transform<f64>, ModelError> {
            if g.shape != ContactShape::HalfSpace {
                return Err(merr(what, format!("'{}' is not a ContactHalfSpace", g.name)));
            }
            let (b, x) = frame_in_body(model, &g.frame, what)?;
            if b != 0 {
                return Err(merr(
                    what,
                    format!(
                        "half-space '{}' is on body '{}'; only half-spaces fixed in ground are supported",
                        g.name, model.bodies[b].name
                    ),
                ));
            }
            Ok(x.compose(&Transform::from_f64(g.location, g.orientation)))
        };
        let mut out = ForceElements::default();
        // Disabled forces (appliesForce false) take no part.
        for f in src.forces.iter().filter(|f| f.applies_force()) {
            let what = format!("{} '{}'", f.class_name(), f.name());
            match f {
                ForceSpec::SmoothSphereHalfSpaceForce {
                    name,
                    sphere,
                    half_space,
                    stiffness,
                    dissipation,
                    static_friction,
                    dynamic_friction,
                    viscous_friction,
                    transition_velocity,
                    constant_contact_force,
                    hertz_smoothing,
                    hunt_crossley_smoothing,
                    ..
                } => {
                    let (body, loc, radius) = sphere_in_body(geometry(sphere, &what)?, &what)?;
                    out.contacts.push(ContactElement {
                        name: name.clone(),
                        sphere_body: body,
                        location_in_body: loc,
                        half_space: half_space_in_ground(geometry(half_space, &what)?, &what)?,
                        params: SmoothSphereHalfSpace {
                            stiffness: *stiffness,
                            dissipation: *dissipation,
                            static_friction: *static_friction,
                            dynamic_friction: *dynamic_friction,
                            viscous_friction: *viscous_friction,
                            transition_velocity: *transition_velocity,
                            constant_contact_force: *constant_contact_force,
                            hertz_smoothing: *hertz_smoothing,
                            hunt_crossley_smoothing: *hunt_crossley_smoothing,
                            radius,
                        },
                        converted_from_hunt_crossley: false,
                    });
                }
                ForceSpec::HuntCrossleyForce { name, params, transition_velocity, .. } => {
                    for p in params {
                        let material = HuntCrossleyMaterial {
                            stiffness: p.stiffness,
                            dissipation: p.dissipation,
                            static_friction: p.static_friction,
                            dynamic_friction: p.dynamic_friction,
                            viscous_friction: p.viscous_friction,
                        };
                        let geoms: Vec<_> = p.geometry.iter().map(|g| geometry(g, &what)).collect::<Result<_, _>>()?;
                        let planes: Vec<_> = geoms.iter().filter(|g| g.shape == ContactShape::HalfSpace).collect();
                        let spheres: Vec<_> = geoms.iter().filter(|g| g.shape != ContactShape::HalfSpace).collect();
                        if planes.len() != 1 {
                            return Err(merr(&what, "each contact parameter set needs exactly one ContactHalfSpace"));
                        }
                        let plane = half_space_in_ground(planes[0], &what)?;
                        for s in spheres {
                            let (body, loc, radius) = sphere_in_body(s, &what)?;
                            let hc = HuntCrossleySphereHalfSpace {
                                half_space: material,
                                sphere: material,
                                transition_velocity: *transition_velocity,
                                radius,
                            };
                            out.contacts.push(ContactElement {
                                name: format!("{name}.{}", s.name),
                                sphere_body: body,
                                location_in_body: loc,
                                half_space: plane,
                                params: hc.to_smooth(1e-5, 300.0, 50.0),
                                converted_from_hunt_crossley: true,
                            });
                        }
                    }
                }
                ForceSpec::CoordinateLimitForce {
                    name,
                    coordinate,
                    upper_stiffness,
                    upper_limit,
                    lower_stiffness,
                    lower_limit,
                    damping,
                    transition,
                    ..
                } => {
                    let c = coord(coordinate, &what)?;
                    out.passive.push(Passive {
                        name: name.clone(),
                        coordinate: c,
                        element: PassiveElement::CoordinateLimit(CoordinateLimitForce {
                            upper_stiffness: *upper_stiffness,
                            upper_limit: *upper_limit,
                            lower_stiffness: *lower_stiffness,
                            lower_limit: *lower_limit,
                            damping: *damping,
                            transition: *transition,
                            rotational: model.coordinates[c].motion_type != MotionType::Translational,
                        }),
                    });
                }
                ForceSpec::SpringGeneralizedForce { name, coordinate, stiffness, rest_length, viscosity, .. } => {
                    out.passive.push(Passive {
                        name: name.clone(),
                        coordinate: coord(coordinate, &what)?,
                        element: PassiveElement::Spring(SpringGeneralizedForce {
                            stiffness: *stiffness,
                            rest_length: *rest_length,
                            viscosity: *viscosity,
                        }),
                    });
                }
                ForceSpec::CoordinateActuator { name, coordinate, optimal_force, min_control, max_control, .. } => {
                    out.actuators.push(Actuator {
                        name: name.clone(),
                        coordinate: coord(coordinate, &what)?,
                        kind: ActuatorKind::Coordinate(CoordinateActuator { optimal_force: *optimal_force }),
                        min_control: *min_control,
                        max_control: *max_control,
                    });
                }
                ForceSpec::ActivationCoordinateActuator {
                    name,
                    coordinate,
                    optimal_force,
                    min_control,
                    max_control,
                    activation_time_constant,
                    default_activation,
                    ..
                } => {
                    out.actuators.push(Actuator {
                        name: name.clone(),
                        coordinate: coord(coordinate, &what)?,
                        kind: ActuatorKind::Activation(ActivationCoordinateActuator {
                            optimal_force: *optimal_force,
                            activation_time_constant: *activation_time_constant,
                            default_activation: *default_activation,
                        }),
                        min_control: *min_control,
                        max_control: *max_control,
                    });
                }
                // Muscles are handled by `MuscleSet`; the remaining classes are
                // parsed but have no physics here yet (see docs/architecture.md).
                ForceSpec::Muscle(_) => {}
                ForceSpec::PointActuator { .. } | ForceSpec::TorqueActuator { .. } | ForceSpec::Ligament { .. } => {
                    return Err(merr(
                        &what,
                        "this force class is parsed but not modelled yet; disable it (appliesForce false) or remove it",
                    ));
                }
            }
        }
        Ok(out)
    }

    /// Add PredSim's exponential limit torques (with damping `damping`,
    /// N·m·s/rad) on every coordinate its table covers.
    pub fn add_predsim_limit_torques(&mut self, model: &Model, damping: f64) {
        for (c, co) in model.coordinates.iter().enumerate() {
            if let Some(t) = predsim_limit_torque(&co.name, damping) {
                self.passive.push(Passive {
                    name: format!("limit_torque_{}", co.name),
                    coordinate: c,
                    element: PassiveElement::ExponentialLimit(t),
                });
            }
        }
    }

    /// Contact force of element `i` at the kinematics of `kin` (velocity stage).
    pub fn contact_force<T: Scalar>(&self, i: usize, kin: &KinematicsData<T>) -> ContactForce<T> {
        let c = &self.contacts[i];
        let b = c.sphere_body;
        let sphere = SphereKinematics::from_body(
            &kin.x_ground[b],
            &kin.linear_velocity[b],
            &kin.angular_velocity[b],
            &Vec3::from_f64(c.location_in_body),
        );
        c.params.compute_with(&sphere, &HalfSpaceKinematics::fixed(Transform::lift(&c.half_space)), self.smooth_friction)
    }

    /// Generalized force of passive element `i` at (q, q̇).
    pub fn passive_torque<T: Scalar>(&self, i: usize, q: &[T], qdot: &[T]) -> T {
        let p = &self.passive[i];
        let (x, v) = (q[p.coordinate], qdot[p.coordinate]);
        match &p.element {
            PassiveElement::CoordinateLimit(f) => f.generalized_force(x, v),
            PassiveElement::Spring(f) => f.generalized_force(x, v),
            PassiveElement::ExponentialLimit(f) => f.generalized_force(x, v),
        }
    }
}
