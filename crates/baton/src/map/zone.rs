//! A robot's zone: the part of the map a zone-bound robot may drive, and distances inside it.
//!
//! A [`ZoneMap`] is a [`Map`] over the same node ids as the map it restricts, whose distances
//! are shortest paths in the zone's *induced subgraph*: only edges with both ends in the zone
//! (a lift ride counts when both its stops are in the zone). A node outside the zone is
//! infinitely far from every other node, so the planner's timing treats a leg that leaves the
//! zone as unreachable, exactly as it treats a disconnected graph.
//!
//! **Lower bounds stay sound.** The induced subgraph has fewer edges than the map, so for every
//! pair `map.dist(a, b) <= zone.dist(a, b)`: the map's distance stays a lower bound on any
//! robot's travel, zoned or not, and every bound the planner derives from `Map::dist` alone
//! (e.g. `d(pickup, dropoff) / top speed`) still holds. Bounds built from *differences* of
//! distances (detours) do not carry over; the transfer search switches those off for zoned
//! robots (`transfer::search_transfer`).
//!
//! On a Euclidean map, which has no edges, a zone only restricts the nodes: travel between two
//! of its nodes is the straight line.

use super::{GraphEdge, GraphMap, Layout, Map, MapKind, NodeId};
use crate::units::Dist;
use std::fmt;
use std::sync::Arc;

/// The map as seen by a robot bound to a zone (see the module doc). Built once per distinct
/// zone and shared by the robots bound to it.
pub struct ZoneMap {
    /// The zone's name in the map's layout, `None` for an explicit node list.
    name: Option<String>,
    /// The zone's nodes, sorted and without repeats.
    nodes: Vec<NodeId>,
    /// Whether each node of the map is in the zone.
    member: Vec<bool>,
    /// The map the zone restricts (names, coordinates, straight lines on Euclidean maps).
    base: Arc<dyn Map>,
    /// The induced subgraph over all the map's node ids (grids and graphs); `None` on a
    /// Euclidean map.
    sub: Option<GraphMap>,
}

impl ZoneMap {
    /// The zone of `nodes` (any order, repeats allowed; every id `< base.len()`) on `base`,
    /// called `name` when it is a named zone of the map's layout.
    pub fn new(base: Arc<dyn Map>, name: Option<String>, mut nodes: Vec<NodeId>) -> ZoneMap {
        nodes.sort_unstable();
        nodes.dedup();
        let mut member = vec![false; base.len()];
        for &n in &nodes {
            member[n as usize] = true;
        }
        let inside = |e: &GraphEdge| member[e.from as usize] && member[e.to as usize];
        let edges: Option<Vec<GraphEdge>> = match base.kind() {
            MapKind::Euclidean => None,
            MapKind::Graph => base
                .graph_edges()
                .map(|es| es.iter().filter(|e| inside(e)).cloned().collect()),
            MapKind::Grid => Some(
                base.lattice_edges()
                    .into_iter()
                    .filter(|e| inside(e))
                    .collect(),
            ),
        };
        // The subgraph's own names are never read (names come from `base`).
        let sub = edges.map(|es| {
            let points = (0..base.len()).map(|_| (String::new(), 0.0, 0.0)).collect();
            GraphMap::new(points, es)
        });
        ZoneMap {
            name,
            nodes,
            member,
            base,
            sub,
        }
    }

    /// The same zone on another map of the same nodes (after a door closed).
    pub fn on(&self, base: Arc<dyn Map>) -> ZoneMap {
        ZoneMap::new(base, self.name.clone(), self.nodes.clone())
    }

    /// The zone's name in the map's layout (`None`: an explicit node list).
    pub fn zone_name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    /// The zone's nodes, sorted.
    pub fn nodes(&self) -> &[NodeId] {
        &self.nodes
    }

    /// Whether `n` is in the zone.
    #[inline]
    pub fn contains(&self, n: NodeId) -> bool {
        self.member.get(n as usize).copied().unwrap_or(false)
    }

    /// How people call it: its name, or its node list.
    pub fn label(&self) -> String {
        match &self.name {
            Some(n) => format!("zone \"{n}\""),
            None => {
                let names: Vec<String> = self.nodes.iter().map(|&n| self.base.name(n)).collect();
                format!("zone [{}]", names.join(", "))
            }
        }
    }
}

impl PartialEq for ZoneMap {
    fn eq(&self, o: &Self) -> bool {
        self.name == o.name && self.nodes == o.nodes
    }
}

impl fmt::Debug for ZoneMap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ZoneMap")
            .field("name", &self.name)
            .field("nodes", &self.nodes)
            .finish()
    }
}

impl Map for ZoneMap {
    fn kind(&self) -> MapKind {
        self.base.kind()
    }
    fn len(&self) -> usize {
        self.base.len()
    }
    fn name(&self, n: NodeId) -> String {
        self.base.name(n)
    }
    fn node(&self, name: &str) -> Option<NodeId> {
        self.base.node(name)
    }
    fn coords(&self, n: NodeId) -> (f64, f64) {
        self.base.coords(n)
    }
    #[inline]
    fn dist(&self, a: NodeId, b: NodeId) -> Dist {
        if a == b {
            return Dist::ZERO;
        }
        if !self.contains(a) || !self.contains(b) {
            return Dist::INFINITY;
        }
        match &self.sub {
            Some(g) => g.dist(a, b),
            None => self.base.dist(a, b),
        }
    }
    fn path(&self, a: NodeId, b: NodeId) -> Vec<NodeId> {
        if a == b {
            return vec![a];
        }
        if !self.contains(a) || !self.contains(b) {
            return Vec::new();
        }
        match &self.sub {
            Some(g) => g.path(a, b),
            None => vec![a, b],
        }
    }
    fn layout(&self) -> Option<&Arc<Layout>> {
        self.base.layout()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::GridMap;

    #[test]
    fn distances_stay_inside_the_zone() {
        // A 3×2 grid; the zone is the bottom row and the right column's top: an L.
        let g: Arc<dyn Map> = Arc::new(GridMap::new(3, 2, 1.0));
        let at = |x, y| g.node(&format!("{x},{y}")).unwrap();
        let z = ZoneMap::new(
            g.clone(),
            None,
            vec![at(0, 0), at(1, 0), at(2, 0), at(2, 1), at(0, 1)],
        );
        // (0,1) is in the zone but cut off from the rest: its only edges lead to (0,0)…
        assert_eq!(z.dist(at(0, 1), at(0, 0)), Dist(1.0));
        // …and (0,1)→(2,1) must go round by the bottom row, not through (1,1).
        assert_eq!(g.dist(at(0, 1), at(2, 1)), Dist(2.0));
        assert_eq!(z.dist(at(0, 1), at(2, 1)), Dist(4.0));
        assert!(!z.dist(at(1, 1), at(0, 0)).is_finite());
        assert_eq!(z.path(at(0, 1), at(2, 1)).len(), 5);
        // The map's distance is a lower bound everywhere.
        for a in 0..6 {
            for b in 0..6 {
                assert!(g.dist(a, b) <= z.dist(a, b));
            }
        }
        assert_eq!(z.label(), "zone [0,0, 1,0, 2,0, 0,1, 2,1]");
    }
}
