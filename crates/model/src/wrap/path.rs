//! The path level of wrapping: OpenSim's `GeometryPath::applyWrapObjects`
//! and `calcLengthAfterPathComputation`, which wrap a path's straight
//! segments over its `PathWrap`s in turn and assemble the wrapped path.

use super::{wrap_line, WrapAction, WrapMethod, WrapObject};
use crate::math::{Scalar, Transform, Vec3};

/// One `PathWrap` of a `GeometryPath`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PathWrapSpec {
    /// Index into the wrap-object slice.
    pub object: usize,
    /// OpenSim `method` (only used by ellipsoids).
    pub method: WrapMethod,
    /// OpenSim `range`: 1-based indices into the `PathPointSet` (active or
    /// not) of the first and last point considered; values < 1 mean
    /// unbounded (OpenSim's default is `-1 -1`).
    pub range: (i32, i32),
}

/// An element of the wrapped path (OpenSim's "current path").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathNode {
    /// An active path point, by index into the `points` slice.
    Point(usize),
    /// First tangent point (`PathWrapPoint` 1) of the given `PathWrap`.
    WrapStart(usize),
    /// Second tangent point (`PathWrapPoint` 2) of the given `PathWrap`.
    WrapEnd(usize),
}

/// Tangent points (in ground) and surface length of a wrap in use, as last
/// computed (OpenSim's `PathWrapPoint` locations and `wrap_path_length`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AppliedWrap<T> {
    pub tangent1: Vec3<T>,
    pub tangent2: Vec3<T>,
    pub surface_length: T,
}

/// Wrapped path: node sequence plus per-`PathWrap` results. Reusable
/// workspace for [`compute_wrapped_path`] (no allocation once warmed up).
#[derive(Clone, Debug, Default)]
pub struct WrappedPath<T> {
    /// The current path (points and inserted tangent points, in order).
    pub nodes: Vec<PathNode>,
    /// Per `PathWrap`: the wrap in use, if any (last computed values).
    pub wraps: Vec<Option<AppliedWrap<T>>>,
    /// Per `PathWrap`: ground positions of its two `PathWrapPoint`s as
    /// OpenSim uses them for straight-segment lengths (see
    /// [`compute_wrapped_path`]); `None` if never queried.
    pub wrap_point_ground: Vec<[Option<Vec3<T>>; 2]>,
    /// Total length.
    pub length: T,
    order: Vec<usize>,
    results: Vec<WrapAction>,
}

impl<T: Scalar> WrappedPath<T> {
    pub fn new() -> Self {
        WrappedPath {
            nodes: Vec::new(),
            wraps: Vec::new(),
            wrap_point_ground: Vec::new(),
            length: T::zero(),
            order: Vec::new(),
            results: Vec::new(),
        }
    }

    /// Ground position of a node of the computed path as OpenSim reports it
    /// (`AbstractPathPoint::getLocationInGround`).
    pub fn position(&self, node: PathNode, points: &[Vec3<T>]) -> Vec3<T> {
        match node {
            PathNode::Point(i) => points[i],
            PathNode::WrapStart(w) => {
                self.wrap_point_ground[w][0].or_else(|| self.wraps[w].map(|a| a.tangent1)).expect("wrap point in use")
            }
            PathNode::WrapEnd(w) => self.wrap_point_ground[w][1].or_else(|| self.wraps[w].map(|a| a.tangent2)).expect("wrap point in use"),
        }
    }

    /// Current location of a node (`AbstractPathPoint::getLocation` mapped
    /// to ground): what the wrap computations see.
    fn fresh_position(&self, node: PathNode, points: &[Vec3<T>]) -> Vec3<T> {
        match node {
            PathNode::Point(i) => points[i],
            PathNode::WrapStart(w) => self.wraps[w].expect("wrap in use").tangent1,
            PathNode::WrapEnd(w) => self.wraps[w].expect("wrap in use").tangent2,
        }
    }

    /// `Point::getLocationInGround`: cached at the first query within a
    /// position-stage realization; `PathWrapPoint::setLocation` does not
    /// invalidate that cache.
    fn ground_query(&mut self, node: PathNode, points: &[Vec3<T>]) -> Vec3<T> {
        let (w, k) = match node {
            PathNode::Point(i) => return points[i],
            PathNode::WrapStart(w) => (w, 0),
            PathNode::WrapEnd(w) => (w, 1),
        };
        if let Some(g) = self.wrap_point_ground[w][k] {
            return g;
        }
        let g = self.fresh_position(node, points);
        self.wrap_point_ground[w][k] = Some(g);
        g
    }

    /// `GeometryPath::calcLengthAfterPathComputation`: straight segments
    /// plus the surface length between the two tangent points of a wrap.
    fn calc_length(&mut self, points: &[Vec3<T>], wraps: &[PathWrapSpec]) -> T {
        let mut length = T::zero();
        if self.nodes.is_empty() {
            return length;
        }
        let mut n1 = self.nodes[0];
        let mut x1 = self.ground_query(n1, points);
        for j in 1..self.nodes.len() {
            let n2 = self.nodes[j];
            let x2 = self.ground_query(n2, points);
            match (wrap_object_of(n1, wraps), wrap_object_of(n2, wraps), n2) {
                (Some(o1), Some(o2), PathNode::WrapEnd(w)) if o1 == o2 => {
                    length += self.wraps[w].expect("wrap in use").surface_length;
                }
                (Some(o1), Some(o2), PathNode::WrapStart(_)) if o1 == o2 => {
                    // PathWrapPoint 1 carries a wrap length of 0.
                }
                _ => length += (x1 - x2).norm(),
            }
            n1 = n2;
            x1 = x2;
        }
        length
    }

    fn remove_wrap_nodes(&mut self, w: usize) {
        if let Some(j) = self.nodes.iter().position(|&n| n == PathNode::WrapStart(w)) {
            self.nodes.remove(j);
            if j < self.nodes.len() {
                self.nodes.remove(j);
            }
        }
    }
}

/// Wrap object of a node (`AbstractPathPoint::getWrapObject`).
#[inline]
fn wrap_object_of(n: PathNode, wraps: &[PathWrapSpec]) -> Option<usize> {
    match n {
        PathNode::Point(_) => None,
        PathNode::WrapStart(w) | PathNode::WrapEnd(w) => Some(wraps[w].object),
    }
}

/// Total length of a path over wrap objects, all path points active.
///
/// `points`: the path points in ground, in order; `objects_in_ground`: the
/// wrap frame of each object in ground (body pose ∘ `x_body_wrap`).
pub fn wrapped_path_length<T: Scalar>(
    points: &[Vec3<T>],
    wraps: &[PathWrapSpec],
    objects: &[WrapObject],
    objects_in_ground: &[Transform<T>],
) -> T {
    let mut out = WrappedPath::new();
    compute_wrapped_path(points, None, wraps, objects, objects_in_ground, &mut out)
}

/// Which entries of the `PathPointSet` the active points are.
#[derive(Clone, Copy, Debug)]
pub struct PointSetMap<'a> {
    /// 0-based `PathPointSet` index of each active point (ascending).
    pub set_index: &'a [usize],
    /// Size of the `PathPointSet` (active or not).
    pub set_len: usize,
}

/// `GeometryPath::computePath`: `applyWrapObjects` +
/// `calcLengthAfterPathComputation`.
///
/// `points` are the *active* path points in ground. `point_set` maps them to
/// `PathPointSet` indices (needed for `range` when some points, e.g.
/// `ConditionalPathPoint`s, are inactive); `None` = all points active.
/// Fills `out` (node list, tangent points, length) and returns the length.
///
/// Reproduces OpenSim: each `PathWrap` in turn removes its tangent points,
/// tries every segment of its range (tangent points of other wraps
/// included), takes the first `MandatoryWrap` or else the `Wrapped` segment
/// with the smallest length increase, and inserts its two tangent points.
/// With two or more `PathWrap`s this is repeated (at most 8 times) until the
/// length changes by less than 0.5 mm; if after the first pass wrap 0 did not
/// wrap and wrap 1 had a point inside its object, the first two swap order.
///
/// One OpenSim quirk matters for multi-wrap paths: the ground position of a
/// `PathWrapPoint` is cached at its first query in an evaluation and not
/// updated when later passes move the tangent point, so straight segments
/// (and the length-change test) use those first positions while wrap
/// computations and surface lengths use the current ones. This is
/// reproduced (`out.wrap_point_ground`). Single-wrap paths are unaffected.
pub fn compute_wrapped_path<T: Scalar>(
    points: &[Vec3<T>],
    point_set: Option<PointSetMap<'_>>,
    wraps: &[PathWrapSpec],
    objects: &[WrapObject],
    objects_in_ground: &[Transform<T>],
    out: &mut WrappedPath<T>,
) -> T {
    out.nodes.clear();
    out.nodes.extend((0..points.len()).map(PathNode::Point));
    out.wraps.clear();
    out.wraps.resize(wraps.len(), None);
    out.wrap_point_ground.clear();
    out.wrap_point_ground.resize(wraps.len(), [None, None]);
    out.order.clear();
    out.order.extend(0..wraps.len());
    out.results.clear();
    out.results.resize(wraps.len(), WrapAction::NoWrap);

    if !wraps.is_empty() {
        apply_wrap_objects(points, point_set, wraps, objects, objects_in_ground, out);
    }
    out.length = out.calc_length(points, wraps);
    out.length
}

/// Body of `GeometryPath::applyWrapObjects` (see [`compute_wrapped_path`]).
fn apply_wrap_objects<T: Scalar>(
    points: &[Vec3<T>],
    point_set: Option<PointSetMap<'_>>,
    wraps: &[PathWrapSpec],
    objects: &[WrapObject],
    objects_in_ground: &[Transform<T>],
    out: &mut WrappedPath<T>,
) {
    let n_wraps = wraps.len();
    let single_wrap = n_wraps == 1;
    let max_iterations = if n_wraps < 2 { 1 } else { 8 };
    let (set_len, set_index) = match point_set {
        Some(m) => (m.set_len, Some(m.set_index)),
        None => (points.len(), None),
    };
    // Active point index of PathPointSet entry `j`, if active.
    let active_of = |j: usize| -> Option<usize> {
        match set_index {
            None => (j < points.len()).then_some(j),
            Some(s) => s.iter().position(|&k| k == j),
        }
    };

    let mut last_length = f64::INFINITY;
    for kk in 0..max_iterations {
        for i in 0..n_wraps {
            out.results[i] = WrapAction::NoWrap;
            let w = out.order[i];
            let spec = &wraps[w];
            let obj = &objects[spec.object];
            out.remove_wrap_nodes(w);
            out.wraps[w] = None;
            if !obj.active {
                continue;
            }

            // User range (1-based PathPointSet indices) -> first/last active
            // point -> their positions in the current path.
            let wrap_start = if spec.range.0 < 1 { 0 } else { (spec.range.0 - 1) as usize };
            let wrap_end = if spec.range.1 < 1 { set_len as i64 - 1 } else { spec.range.1 as i64 - 1 };
            let wrap_end = wrap_end.min(set_len as i64 - 1);
            if wrap_end < wrap_start as i64 {
                return;
            }
            let wrap_end = wrap_end as usize;
            let Some(smp) = (wrap_start..=wrap_end).find_map(active_of) else {
                return;
            };
            let Some(emp) = (wrap_start..=wrap_end).rev().find_map(active_of) else {
                return;
            };
            let start = out.nodes.iter().position(|&n| n == PathNode::Point(smp));
            let end = out.nodes.iter().position(|&n| n == PathNode::Point(emp));
            let (Some(start), Some(end)) = (start, end) else {
                return;
            };

            let x_gw = &objects_in_ground[spec.object];
            let x_wg = x_gw.inverse();
            let mut best: Option<(usize, AppliedWrap<T>)> = None;
            let mut min_length_change = f64::INFINITY;
            for pt1 in start..end {
                let pt2 = pt1 + 1;
                let (n1, n2) = (out.nodes[pt1], out.nodes[pt2]);
                if let (Some(o1), Some(o2)) = (wrap_object_of(n1, wraps), wrap_object_of(n2, wraps)) {
                    if o1 == o2 {
                        continue;
                    }
                }
                let l1 = x_wg.apply(&out.fresh_position(n1, points));
                let l2 = x_wg.apply(&out.fresh_position(n2, points));
                let (action, seg) = wrap_line(obj, spec.method, single_wrap, &l1, &l2);
                out.results[i] = action;
                let Some(seg) = seg else { continue };
                let applied = AppliedWrap {
                    tangent1: x_gw.apply(&seg.tangent1),
                    tangent2: x_gw.apply(&seg.tangent2),
                    surface_length: seg.surface_length,
                };
                if action == WrapAction::MandatoryWrap {
                    best = Some((pt2, applied));
                    break;
                }
                // calcPathLengthChange (with cached ground positions).
                let g1 = out.ground_query(n1, points);
                let g2 = out.ground_query(n2, points);
                let straight = (g1 - g2).norm();
                let wrapped = (g1 - applied.tangent1).norm() + applied.surface_length + (g2 - applied.tangent2).norm();
                let change = (wrapped - straight).re();
                if change < min_length_change {
                    best = Some((pt2, applied));
                    min_length_change = change;
                }
            }
            if let Some((at, applied)) = best {
                out.wraps[w] = Some(applied);
                out.nodes.insert(at, PathNode::WrapStart(w));
                out.nodes.insert(at + 1, PathNode::WrapEnd(w));
            }
        }

        let length = out.calc_length(points, wraps).re();
        if (length - last_length).abs() < 0.0005 {
            break;
        }
        last_length = length;

        if kk == 0 && n_wraps > 1 && out.results[0] == WrapAction::NoWrap && out.results[1] == WrapAction::InsideRadius {
            out.order[0] = 1;
            out.order[1] = 0;
            out.remove_wrap_nodes(0);
            out.wraps[0] = None;
        }
    }
}
