//! Points in the plane joined by straight lines (the Li & Lim and PDPT benchmarks).

use super::{Map, MapKind, NodeId};
use crate::units::Dist;
use std::collections::HashMap;

/// Named points; the distance between two is the straight-line distance, and the shortest path
/// is the two endpoints. Transfers on such a map need the scenario's `transfer_points`.
#[derive(Clone, Debug)]
pub struct EuclideanMap {
    names: Vec<String>,
    xy: Vec<(f64, f64)>,
    index: HashMap<String, NodeId>,
}

impl EuclideanMap {
    /// A map of named points. Names must be unique (the format reader checks this first).
    pub fn new(points: Vec<(String, f64, f64)>) -> Self {
        let mut names = Vec::with_capacity(points.len());
        let mut xy = Vec::with_capacity(points.len());
        let mut index = HashMap::with_capacity(points.len());
        for (i, (name, x, y)) in points.into_iter().enumerate() {
            index.insert(name.clone(), i as NodeId);
            names.push(name);
            xy.push((x, y));
        }
        EuclideanMap { names, xy, index }
    }
}

impl Map for EuclideanMap {
    fn kind(&self) -> MapKind {
        MapKind::Euclidean
    }
    fn len(&self) -> usize {
        self.names.len()
    }
    fn name(&self, n: NodeId) -> String {
        self.names[n as usize].clone()
    }
    fn node(&self, name: &str) -> Option<NodeId> {
        self.index.get(name).copied()
    }
    fn coords(&self, n: NodeId) -> (f64, f64) {
        self.xy[n as usize]
    }
    #[inline]
    fn dist(&self, a: NodeId, b: NodeId) -> Dist {
        let (ax, ay) = self.xy[a as usize];
        let (bx, by) = self.xy[b as usize];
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
