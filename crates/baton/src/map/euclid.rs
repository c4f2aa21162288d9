//! Points in the plane joined by straight lines (the Li & Lim and PDPT benchmarks).

use super::points::{named_points_methods, NamedPoints};
use super::{Map, MapKind, NodeId};
use crate::units::Dist;

/// Named points; the distance between two is the straight-line distance, and the shortest path
/// is the two endpoints. Transfers on such a map need the scenario's `transfer_points`.
#[derive(Clone, Debug)]
pub struct EuclideanMap {
    points: NamedPoints,
}

impl EuclideanMap {
    /// A map of named points. Names must be unique (the format reader checks this first).
    pub fn new(points: Vec<(String, f64, f64)>) -> Self {
        EuclideanMap {
            points: NamedPoints::new(points),
        }
    }
}

impl Map for EuclideanMap {
    fn kind(&self) -> MapKind {
        MapKind::Euclidean
    }
    named_points_methods!();
    #[inline]
    fn dist(&self, a: NodeId, b: NodeId) -> Dist {
        let (ax, ay) = self.points.xy[a as usize];
        let (bx, by) = self.points.xy[b as usize];
        Dist((ax - bx).hypot(ay - by))
    }
    fn path(&self, a: NodeId, b: NodeId) -> Vec<NodeId> {
        if a == b {
            vec![a]
        } else {
            vec![a, b]
        }
    }
}
