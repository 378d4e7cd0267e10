//! Wrap objects from their file description.
use crate::error::{merr, ModelError};
use crate::math::Transform;
use crate::wrap::{Quadrant, WrapObject, WrapShape};
use predgait_osim::{WrapObjectSpec, WrapShape as S};

impl WrapObject {
    pub(crate) fn from_spec(w: &WrapObjectSpec, body: usize) -> Result<WrapObject, ModelError> {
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
}
