//! A muscle–tendon path as data (OpenSim's GeometryPath): its path points,
//! fixed, conditional or moving on bodies, and the wrap objects it wraps
//! over (`PathWrap`s). Building it from the file is `path_build`'s
//! job; its length and moment arms are computed in [`crate::path`].

use crate::function::Function;
use crate::math::Scalar;
use crate::wrap::{PathWrapSpec as Wrap, WrapObject};

/// Where a path point is, in its body's frame.
#[derive(Debug, Clone)]
pub enum PointKind {
    Fixed([f64; 3]),
    /// Active while `range[0] ≤ q[coordinate] ≤ range[1]`.
    Conditional {
        location: [f64; 3],
        coordinate: usize,
        range: [f64; 2],
    },
    /// Each component either a function of a coordinate or constant.
    Moving {
        location: [f64; 3],
        components: Box<[Option<(usize, Function)>; 3]>,
    },
}

#[derive(Debug, Clone)]
pub struct PathPoint {
    pub name: String,
    pub body: usize,
    pub kind: PointKind,
}

#[derive(Debug, Clone)]
pub struct MusclePath {
    pub points: Vec<PathPoint>,
    pub wraps: Vec<Wrap>,
}

impl MusclePath {
    /// Bodies the path touches (points and wrap objects; `wrap_objects` are
    /// the model's, which the `PathWrap`s index).
    pub fn bodies(&self, wrap_objects: &[WrapObject]) -> Vec<usize> {
        let mut b: Vec<usize> = self.points.iter().map(|p| p.body).collect();
        b.extend(self.wraps.iter().map(|w| wrap_objects[w.object].body));
        b.sort_unstable();
        b.dedup();
        b
    }

    /// Coordinates driving conditional or moving points.
    pub fn driving_coordinates(&self) -> Vec<usize> {
        let mut out = Vec::new();
        for p in &self.points {
            match &p.kind {
                PointKind::Fixed(_) => {}
                PointKind::Conditional { coordinate, .. } => out.push(*coordinate),
                PointKind::Moving { components, .. } => out.extend(components.iter().flatten().map(|(c, _)| *c)),
            }
        }
        out
    }

    /// PathPointSet indices of the active points at `q`.
    pub(crate) fn active_indices<T: Scalar>(&self, q: &[T]) -> Vec<usize> {
        (0..self.points.len())
            .filter(|&i| match &self.points[i].kind {
                PointKind::Conditional { coordinate, range, .. } => {
                    let v = q[*coordinate].re();
                    v >= range[0] && v <= range[1]
                }
                _ => true,
            })
            .collect()
    }
}
