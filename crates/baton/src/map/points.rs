//! Named points with coordinates: the nodes of a Euclidean or a graph map, and the [`Map`]
//! methods that only read them ([`named_points_methods`]).
//!
//! [`Map`]: super::Map

use super::NodeId;
use std::collections::HashMap;

/// Nodes by index, with their names both ways and their coordinates.
#[derive(Clone, Debug)]
pub(super) struct NamedPoints {
    pub(super) names: Vec<String>,
    pub(super) xy: Vec<(f64, f64)>,
    index: HashMap<String, NodeId>,
}

impl NamedPoints {
    /// The points in the given order (node `i` is the `i`-th). Names must be unique (the
    /// format reader checks this first).
    pub(super) fn new(points: Vec<(String, f64, f64)>) -> Self {
        let mut names = Vec::with_capacity(points.len());
        let mut xy = Vec::with_capacity(points.len());
        let mut index = HashMap::with_capacity(points.len());
        for (i, (name, x, y)) in points.into_iter().enumerate() {
            index.insert(name.clone(), i as NodeId);
            names.push(name);
            xy.push((x, y));
        }
        NamedPoints { names, xy, index }
    }

    /// The node called `name`.
    pub(super) fn node(&self, name: &str) -> Option<NodeId> {
        self.index.get(name).copied()
    }
}

/// The [`Map`](super::Map) methods `len`, `name`, `node` and `coords` of a map whose nodes are
/// the [`NamedPoints`] in its field `points`.
macro_rules! named_points_methods {
    () => {
        fn len(&self) -> usize {
            self.points.names.len()
        }
        fn name(&self, n: NodeId) -> String {
            self.points.names[n as usize].clone()
        }
        fn node(&self, name: &str) -> Option<NodeId> {
            self.points.node(name)
        }
        fn coords(&self, n: NodeId) -> (f64, f64) {
            self.points.xy[n as usize]
        }
    };
}
pub(super) use named_points_methods;
