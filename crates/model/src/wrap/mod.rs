//! Muscle-path wrapping over cylinders, spheres and ellipsoids, reproducing
//! OpenSim 4.6 (`OpenSim/Simulation/Wrap/*`, `GeometryPath::applyWrapObjects`).
//!
//! Everything is generic over [`Scalar`] so the same code gives values and
//! forward-mode derivatives. Branches are taken on real parts exactly where
//! OpenSim branches, so values agree with OpenSim to rounding; derivatives
//! are the exact derivatives of that (piecewise-smooth) function, including
//! the fixed-iteration maps of OpenSim's iterative ellipsoid solvers.
//! Index loops mirror OpenSim's component-wise code and its summation
//! order, on which the rounding of the values depends.
//!
//! Frames: a wrap object's own frame ("wrap frame") is its parent body frame
//! shifted by `translation` and rotated by body-fixed XYZ
//! `xyz_body_rotation`. Cylinders have their axis along the wrap frame's z
//! axis and are centred at its origin.
//!
//! One file per wrap shape, as OpenSim has one class per shape: `cylinder`
//! (`WrapCylinder`), `sphere` (`WrapSphere`), `ellipsoid` (`WrapEllipsoid`);
//! `WrapTorus` is not supported. `wrap_math` holds the geometric helpers
//! they share (`WrapMath`, `SimmMacros.h`) and `path` the path level
//! (`GeometryPath::applyWrapObjects`). This file holds the wrap-object
//! description and the `wrapLine` dispatch.

mod cylinder;
mod ellipsoid;
mod path;
mod sphere;
mod wrap_math;

pub use path::{compute_wrapped_path, wrapped_path_length, AppliedWrap, PathNode, PathWrapSpec, PointSetMap, WrappedPath};

use crate::math::{Scalar, Transform, Vec3};
use cylinder::cylinder_wrap;
use ellipsoid::ellipsoid_wrap;
use sphere::sphere_wrap;

/// Geometry of a wrap object (dimensions in metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WrapShape {
    /// `WrapCylinder`: axis = wrap-frame z, centred at the origin.
    Cylinder { radius: f64, length: f64 },
    /// `WrapSphere`: centred at the wrap-frame origin.
    Sphere { radius: f64 },
    /// `WrapEllipsoid`: semi-axes (`dimensions`) along the wrap-frame axes.
    Ellipsoid { radii: [f64; 3] },
}

/// OpenSim `quadrant` property: restricts wrapping to one half space of the
/// wrap frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quadrant {
    All,
    PosX,
    NegX,
    PosY,
    NegY,
    PosZ,
    NegZ,
}

impl Quadrant {
    /// Parse OpenSim's strings (`WrapObject::extendFinalizeFromProperties`):
    /// "all"/"All"/"ALL"/"Unassigned", "x"/"+x"/"X"/"+X", "-x"/"-X", etc.
    pub fn from_opensim(s: &str) -> Option<Self> {
        Some(match s {
            "all" | "All" | "ALL" | "Unassigned" => Quadrant::All,
            "x" | "+x" | "X" | "+X" => Quadrant::PosX,
            "-x" | "-X" => Quadrant::NegX,
            "y" | "+y" | "Y" | "+Y" => Quadrant::PosY,
            "-y" | "-Y" => Quadrant::NegY,
            "z" | "+z" | "Z" | "+Z" => Quadrant::PosZ,
            "-z" | "-Z" => Quadrant::NegZ,
            _ => return None,
        })
    }

    /// `(_wrapAxis, _wrapSign)`; `None` for unconstrained (`_wrapSign == 0`).
    fn constraint(self) -> Option<(usize, i32)> {
        match self {
            Quadrant::All => None,
            Quadrant::PosX => Some((0, 1)),
            Quadrant::NegX => Some((0, -1)),
            Quadrant::PosY => Some((1, 1)),
            Quadrant::NegY => Some((1, -1)),
            Quadrant::PosZ => Some((2, 1)),
            Quadrant::NegZ => Some((2, -1)),
        }
    }
}

/// `PathWrap` `method` property; only used by ellipsoids.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WrapMethod {
    Hybrid,
    Midpoint,
    Axial,
}

impl WrapMethod {
    /// Parse OpenSim's strings (`PathWrap::extendConnectToModel`); "Unassigned"
    /// means hybrid.
    pub fn from_opensim(s: &str) -> Option<Self> {
        Some(match s {
            "hybrid" | "Hybrid" | "HYBRID" | "Unassigned" => WrapMethod::Hybrid,
            "midpoint" | "Midpoint" | "MIDPOINT" => WrapMethod::Midpoint,
            "axial" | "Axial" | "AXIAL" => WrapMethod::Axial,
            _ => return None,
        })
    }
}

/// A wrap object fixed to a body.
#[derive(Clone, Debug, PartialEq)]
pub struct WrapObject {
    pub name: String,
    pub shape: WrapShape,
    pub quadrant: Quadrant,
    /// OpenSim `active`; inactive objects never wrap.
    pub active: bool,
    /// Index of the body it is fixed to (opaque here).
    pub body: usize,
    /// Wrap frame in the body frame (`translation` + `xyz_body_rotation`, use
    /// [`Transform::from_f64`]).
    pub x_body_wrap: Transform<f64>,
}

/// `WrapObject::WrapAction`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WrapAction {
    /// The segment does not touch the object.
    NoWrap,
    /// One of the end points is inside the object.
    InsideRadius,
    /// Wrapped, but other segments of the path may wrap with a smaller
    /// length change.
    Wrapped,
    /// Wrapped and must be used (the straight segment intersects the object).
    MandatoryWrap,
}

/// Result of wrapping one straight segment (everything in the wrap frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrapSegment<T> {
    /// Tangent point on the side of the first end point (OpenSim `r1`).
    pub tangent1: Vec3<T>,
    /// Tangent point on the side of the second end point (OpenSim `r2`).
    pub tangent2: Vec3<T>,
    /// Length of the path over the surface from `tangent1` to `tangent2`
    /// (OpenSim `wrap_path_length`; may be negative for far-side sphere
    /// wraps, exactly like OpenSim).
    pub surface_length: T,
    /// `true` for [`WrapAction::MandatoryWrap`], `false` for
    /// [`WrapAction::Wrapped`].
    pub mandatory: bool,
}

/// Wrap the straight segment p1→p2 (both in the wrap object's frame) as a
/// path with a single `PathWrap` does. `None` = no wrap (also when a point is
/// inside the object).
pub fn wrap_segment<T: Scalar>(obj: &WrapObject, method: WrapMethod, p1: &Vec3<T>, p2: &Vec3<T>) -> Option<WrapSegment<T>> {
    wrap_line(obj, method, true, p1, p2).1
}

/// `WrapObject::wrapLine` dispatch (points in the wrap frame).
///
/// `single_wrap` is OpenSim's `WrapResult::singleWrap`: true iff the path has
/// exactly one `PathWrap` (active or not). Cylinders only refine their
/// tangent points (`_adjust_tangent_point`) when it is false.
///
/// Returns OpenSim's action code and, for `Wrapped`/`MandatoryWrap`, the
/// segment. Activity (`obj.active`) is *not* checked here (OpenSim checks it
/// in `GeometryPath::applyWrapObjects`).
pub fn wrap_line<T: Scalar>(
    obj: &WrapObject,
    method: WrapMethod,
    single_wrap: bool,
    p1: &Vec3<T>,
    p2: &Vec3<T>,
) -> (WrapAction, Option<WrapSegment<T>>) {
    let q = obj.quadrant.constraint();
    match obj.shape {
        WrapShape::Cylinder { radius, length } => cylinder_wrap(radius, length, q, single_wrap, p1, p2),
        WrapShape::Sphere { radius } => sphere_wrap(radius, q, p1, p2),
        WrapShape::Ellipsoid { radii } => ellipsoid_wrap(radii, q, method, p1, p2),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn object(shape: WrapShape, quadrant: Quadrant) -> WrapObject {
        WrapObject { name: "w".into(), shape, quadrant, active: true, body: 0, x_body_wrap: Transform::identity() }
    }

    #[test]
    fn parses_opensim_strings() {
        assert_eq!(Quadrant::from_opensim("-y"), Some(Quadrant::NegY));
        assert_eq!(Quadrant::from_opensim("X"), Some(Quadrant::PosX));
        assert_eq!(Quadrant::from_opensim("Unassigned"), Some(Quadrant::All));
        assert_eq!(Quadrant::from_opensim("xy"), None);
        assert_eq!(WrapMethod::from_opensim("AXIAL"), Some(WrapMethod::Axial));
        assert_eq!(WrapMethod::from_opensim("fast"), None);
    }

    #[test]
    fn cylinder_single_wrap_is_tangent_arc() {
        // Symmetric path across a cylinder about z: no axial travel, so the
        // surface length is radius × angle between the tangent points.
        let r = 0.05;
        let obj = object(WrapShape::Cylinder { radius: r, length: 1.0 }, Quadrant::All);
        let p1 = Vec3([-0.2, 0.02, 0.0]);
        let p2 = Vec3([0.2, 0.02, 0.0]);
        let seg = wrap_segment(&obj, WrapMethod::Hybrid, &p1, &p2).expect("wraps");
        assert!(seg.mandatory);
        for (t, p) in [(seg.tangent1, p1), (seg.tangent2, p2)] {
            assert!((t.0[0].hypot(t.0[1]) - r).abs() < 1e-12, "on surface");
            let radial = Vec3([t.0[0], t.0[1], 0.0]);
            assert!((t - p).dot(&radial).abs() < 1e-12, "tangent");
        }
        let ang = (seg.tangent1.dot(&seg.tangent2) / (r * r)).acos();
        assert!((seg.surface_length - r * ang).abs() < 1e-12);
        // The wrap goes round the +y side (the line passes at y = 0.02 > 0).
        assert!(seg.tangent1.0[1] > 0.0 && seg.tangent2.0[1] > 0.0);
        // Missing the cylinder: no wrap.
        assert!(wrap_segment(&obj, WrapMethod::Hybrid, &Vec3([-0.2, 0.2, 0.0]), &Vec3([0.2, 0.2, 0.0])).is_none());
        // A point inside the cylinder.
        let (action, _) = wrap_line(&obj, WrapMethod::Hybrid, true, &Vec3([0.0, 0.01, 0.0]), &p2);
        assert_eq!(action, WrapAction::InsideRadius);
    }

    #[test]
    fn far_side_sphere_wrap_has_negative_length_like_opensim() {
        // Both points below a "+y" sphere, close to it: OpenSim wraps over
        // the far side and reports angle -(2π - angle).
        let obj = object(WrapShape::Sphere { radius: 0.05 }, Quadrant::PosY);
        let p1 = Vec3([0.04914778, -0.01085405, -0.008718]);
        let p2 = Vec3([-0.00806424, -0.04367921, -0.06371871]);
        let seg = wrap_segment(&obj, WrapMethod::Hybrid, &p1, &p2).expect("wraps");
        assert!(seg.surface_length < 0.0);
        let wraps = [PathWrapSpec { object: 0, method: WrapMethod::Hybrid, range: (-1, -1) }];
        let len = wrapped_path_length(&[p1, p2], &wraps, &[obj], &[Transform::identity()]);
        let expect = (p1 - seg.tangent1).norm() + seg.surface_length + (p2 - seg.tangent2).norm();
        assert!((len - expect).abs() < 1e-15);
        assert!(len < 0.0);
    }

    #[test]
    fn no_wraps_is_polyline_length() {
        let pts = [Vec3([0.0, 0.0, 0.0]), Vec3([0.0, 3.0, 0.0]), Vec3([4.0, 3.0, 0.0])];
        assert_eq!(wrapped_path_length::<f64>(&pts, &[], &[], &[]), 7.0);
    }

    #[test]
    fn inactive_object_and_range_outside_segment_do_not_wrap() {
        let mut obj = object(WrapShape::Sphere { radius: 0.05 }, Quadrant::All);
        let pts = [Vec3([0.0, 0.3, 0.01]), Vec3([0.0, -0.3, 0.0]), Vec3([0.2, -0.3, 0.0])];
        let straight = 0.6000833275470999 + 0.2;
        let x = [Transform::identity()];
        let mut wraps = [PathWrapSpec { object: 0, method: WrapMethod::Hybrid, range: (-1, -1) }];
        let wrapped = wrapped_path_length(&pts, &wraps, std::slice::from_ref(&obj), &x);
        assert!(wrapped > straight + 1e-4);
        wraps[0].range = (2, 3);
        assert!((wrapped_path_length(&pts, &wraps, std::slice::from_ref(&obj), &x) - straight).abs() < 1e-12);
        wraps[0].range = (-1, -1);
        obj.active = false;
        assert!((wrapped_path_length(&pts, &wraps, &[obj], &x) - straight).abs() < 1e-12);
    }
}
