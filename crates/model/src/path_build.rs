//! Muscle paths and the wrap objects they wrap over, from their `.osim`
//! description; [`crate::Model::from_osim`] calls these once the bodies and
//! coordinates they refer to are known.

use crate::error::{merr, ModelError};
use crate::function::Function;
use crate::geometry_path::{MusclePath, PathPoint, PointKind};
use crate::math::{Transform, Vec3};
use crate::wrap::{PathWrapSpec as Wrap, Quadrant, WrapMethod, WrapObject, WrapShape};
use predgait_osim::{GeometryPathSpec, PathPointKind, WrapObjectSpec, WrapShape as S};
use std::collections::HashMap;

/// Name → index maps of the model being built, which paths refer to.
pub(crate) struct NameIndex<'a> {
    pub bodies: &'a HashMap<String, usize>,
    pub coordinates: &'a HashMap<String, usize>,
    pub wrap_objects: &'a HashMap<String, usize>,
}

/// A wrap object from its file description, fixed to body `body`.
pub(crate) fn build_wrap_object(w: &WrapObjectSpec, body: usize) -> Result<WrapObject, ModelError> {
    let what = format!("wrap object '{}'", w.name);
    let shape = match w.shape {
        S::Cylinder { radius, length } => WrapShape::Cylinder { radius, length },
        S::Sphere { radius } => WrapShape::Sphere { radius },
        S::Ellipsoid { dimensions } => WrapShape::Ellipsoid { radii: dimensions },
        S::Torus { .. } => return Err(merr(what, "WrapTorus is not supported")),
    };
    let quadrant = Quadrant::from_opensim(&w.quadrant)
        .or_else(|| Quadrant::from_opensim(&w.quadrant.to_ascii_lowercase()))
        .ok_or_else(|| merr(&what, format!("unknown quadrant '{}'", w.quadrant)))?;
    Ok(WrapObject {
        name: w.name.clone(),
        shape,
        quadrant,
        active: w.active,
        body,
        x_body_wrap: Transform::from_f64(w.translation, w.xyz_body_rotation),
    })
}

/// Build a path from its file description.
pub(crate) fn build_path(spec: &GeometryPathSpec, names: &NameIndex, what: &str) -> Result<MusclePath, ModelError> {
    let coord =
        |name: &str| names.coordinates.get(name).copied().ok_or_else(|| merr(what, format!("path refers to unknown coordinate '{name}'")));
    let mut points = Vec::new();
    for p in &spec.points {
        let body = names
            .bodies
            .get(&p.frame.body)
            .copied()
            .ok_or_else(|| merr(what, format!("path point '{}' on unknown body '{}'", p.name, p.frame.body)))?;
        // Offsets of the point's frame are folded into the location.
        let x = p
            .frame
            .offsets
            .iter()
            .fold(Transform::<f64>::identity(), |acc, o| acc.compose(&Transform::from_f64(o.translation, o.orientation)));
        let fold = |l: [f64; 3]| x.apply(&Vec3::from_f64(l)).0;
        let kind = match &p.kind {
            PathPointKind::Fixed { location } => PointKind::Fixed(fold(*location)),
            PathPointKind::Conditional { location, coordinate, range } => {
                PointKind::Conditional { location: fold(*location), coordinate: coord(coordinate)?, range: *range }
            }
            PathPointKind::Moving { location, x: fx, y, z } => {
                if !p.frame.offsets.is_empty() {
                    return Err(merr(what, format!("moving path point '{}' on an offset frame is not supported", p.name)));
                }
                let mut comps: [Option<(usize, Function)>; 3] = [None, None, None];
                for (k, c) in [fx, y, z].into_iter().enumerate() {
                    if let Some((cn, f)) = c {
                        comps[k] = Some((coord(cn)?, Function::from_spec(f).map_err(|m| merr(what, m))?));
                    }
                }
                PointKind::Moving { location: *location, components: Box::new(comps) }
            }
        };
        points.push(PathPoint { name: p.name.clone(), body, kind });
    }
    let mut wraps = Vec::new();
    for w in &spec.wraps {
        let object =
            *names.wrap_objects.get(&w.wrap_object).ok_or_else(|| merr(what, format!("unknown wrap object '{}'", w.wrap_object)))?;
        let method = match w.method {
            predgait_osim::WrapMethod::Hybrid => WrapMethod::Hybrid,
            predgait_osim::WrapMethod::Midpoint => WrapMethod::Midpoint,
            predgait_osim::WrapMethod::Axial => WrapMethod::Axial,
        };
        wraps.push(Wrap { object, method, range: (w.range[0] as i32, w.range[1] as i32) });
    }
    Ok(MusclePath { points, wraps })
}
