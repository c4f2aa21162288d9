//! Maps: where robots can go and how far apart places are.
//!
//! Every map implements [`Map`]: node ids are dense `u32` indices, names are the strings the file
//! formats use (`"x,y"` on a grid). Three kinds ship: [`GridMap`] (city blocks, Manhattan),
//! [`EuclideanMap`] (straight lines between points) and [`GraphMap`] (weighted, possibly directed
//! graphs such as a building's corridors).
//!
//! A graph map may carry a building's [`Layout`] (levels, lifts, doors, zones, named places;
//! `building.rs`): lifts become edges when the map is built, the rest are names for people and
//! tools ([`Map::layout`]).
//!
//! A robot bound to a zone drives on a [`ZoneMap`] (`zone.rs`): the same node ids, distances
//! in the zone's induced subgraph, never shorter than the map's ([`crate::model::Scenario::metric`]).
//!
//! A location may also be the *wildcard* (`None`): zero distance from everywhere, used for the End
//! action of a robot without a station. [`leg`] handles it.

mod building;
mod euclid;
mod graph;
mod grid;
mod points;
mod zone;

pub use building::{Door, Layout, Level, Lift, Place, PlaceKind, Zone};
pub use euclid::EuclideanMap;
pub use graph::{GraphEdge, GraphMap};
pub use grid::GridMap;
pub use zone::ZoneMap;

use crate::units::Dist;
use std::fmt::Debug;
use std::sync::Arc;

/// Dense node index into a map.
pub type NodeId = u32;

/// Relative tolerance used when deciding whether a node lies on a shortest path
/// ([`crate::tol::REL`]).
pub const PATH_EPS: f64 = crate::tol::REL;

/// Which kind of map this is (formats and choosers dispatch on it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapKind {
    /// [`GridMap`].
    Grid,
    /// [`EuclideanMap`].
    Euclidean,
    /// [`GraphMap`].
    Graph,
}

/// Distances, shortest paths and node names of one map.
///
/// Implementations must be metric on reachable pairs (`dist(a, c) <= dist(a, b) + dist(b, c)`);
/// the planner's incremental checks rely on it. Unreachable pairs have infinite distance.
pub trait Map: Send + Sync + Debug {
    /// Which kind of map.
    fn kind(&self) -> MapKind;
    /// Number of nodes; ids are `0..len()`.
    fn len(&self) -> usize;
    /// True when the map has no nodes.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The node's name as written in files.
    fn name(&self, n: NodeId) -> String;
    /// Looks a node up by name.
    fn node(&self, name: &str) -> Option<NodeId>;
    /// The node's coordinates, for drawing and for Euclidean distances.
    fn coords(&self, n: NodeId) -> (f64, f64);
    /// Shortest-path distance from `a` to `b` (infinite when unreachable).
    fn dist(&self, a: NodeId, b: NodeId) -> Dist;
    /// For grids: every node's `(x, y)` and the block length, so [`Metric`] can compute
    /// distances without a virtual call.
    fn grid_table(&self) -> Option<(&[(u32, u32)], f64)> {
        None
    }
    /// One shortest path from `a` to `b` as a node sequence, both ends included
    /// (`[a]` when `a == b`, empty when unreachable). Always the same path for the same pair.
    fn path(&self, a: NodeId, b: NodeId) -> Vec<NodeId>;

    /// The edge list of a graph map (`None` for grids and point sets), so writers can save it.
    fn graph_edges(&self) -> Option<&[GraphEdge]> {
        None
    }

    /// A building's levels, lifts, doors, zones and places (`None` for maps that are no
    /// building). Distances never read it: lifts are edges already.
    fn layout(&self) -> Option<&Arc<Layout>> {
        None
    }

    /// The street segments of a grid (empty for other maps).
    fn lattice_edges(&self) -> Vec<GraphEdge> {
        Vec::new()
    }

    /// True when `x` lies on *some* shortest path from `a` to `b`.
    fn on_shortest_path(&self, a: NodeId, b: NodeId, x: NodeId) -> bool {
        let direct = self.dist(a, b).0;
        let via = self.dist(a, x).0 + self.dist(x, b).0;
        // Distances are never negative, so `slack(direct)` is `PATH_EPS · max(1, direct)`.
        direct.is_finite() && via <= direct + crate::tol::slack(direct)
    }

    /// Least distance from `x` to a node of the shortest path from `a` to `b`
    /// (used by the transfer budget r_B). The default walks [`Map::path`].
    fn dist_to_leg(&self, x: NodeId, a: NodeId, b: NodeId) -> Dist {
        self.path(a, b)
            .into_iter()
            .map(|n| self.dist(n, x).min(self.dist(x, n)))
            .fold(Dist::INFINITY, Dist::min)
    }

    /// The paper's transfer point: the first node of the shortest path `a → b` that also lies on
    /// a shortest path `c → d`, restricted to `allowed` nodes when given. `None` when the paths do
    /// not meet. The default walks [`Map::path`]`(a, b)` in order.
    fn first_shared(&self, legs: Legs, allowed: Option<&[NodeId]>) -> Option<NodeId> {
        let Legs { a, b, c, d } = legs;
        match allowed {
            None => self
                .path(a, b)
                .into_iter()
                .find(|&x| self.on_shortest_path(c, d, x)),
            Some(list) => nearest_to(
                self,
                a,
                list.iter()
                    .copied()
                    .filter(|&x| self.on_shortest_path(a, b, x) && self.on_shortest_path(c, d, x)),
            ),
        }
    }

    /// Candidate meeting nodes for a hand-over between legs `a → b` and `c → d`, each the point
    /// of least combined detour for its region; at most `k` nodes, best first, all in `allowed`
    /// when given. The default scans `allowed` (or every node on small maps).
    fn meeting_candidates(
        &self,
        legs: Legs,
        allowed: Option<&[NodeId]>,
        k: usize,
        out: &mut Vec<NodeId>,
    ) {
        scan_meeting_candidates(self, legs, allowed, k, out)
    }
}

/// Distances with the grid case inlined: hot loops take one of these instead of calling
/// [`Map::dist`] through the trait object for every leg.
#[derive(Clone, Copy)]
pub struct Metric<'a> {
    grid: Option<(&'a [(u32, u32)], f64)>,
    map: &'a dyn Map,
}

impl<'a> Metric<'a> {
    /// The metric of `map`.
    pub fn of(map: &'a dyn Map) -> Self {
        Metric {
            grid: map.grid_table(),
            map,
        }
    }

    /// Shortest-path distance from `a` to `b` (exactly [`Map::dist`]).
    #[inline]
    pub fn dist(&self, a: NodeId, b: NodeId) -> Dist {
        match self.grid {
            Some((xy, block)) => grid::manhattan(xy[a as usize], xy[b as usize], block),
            None => self.map.dist(a, b),
        }
    }

    /// Least distance from `x` to a shortest path from `a` to `b` (exactly
    /// [`Map::dist_to_leg`]).
    #[inline]
    pub fn dist_to_leg(&self, x: NodeId, a: NodeId, b: NodeId) -> Dist {
        match self.grid {
            Some((xy, block)) => {
                grid::to_box(xy[x as usize], xy[a as usize], xy[b as usize], block)
            }
            None => self.map.dist_to_leg(x, a, b),
        }
    }

    /// Distance of a leg (see [`leg`]).
    #[inline]
    pub fn leg(&self, a: Option<NodeId>, b: Option<NodeId>) -> Dist {
        match (a, b) {
            (Some(a), Some(b)) => self.dist(a, b),
            _ => Dist::ZERO,
        }
    }
}

/// Distance of a leg between two locations, either of which may be the wildcard (`None`).
#[inline]
pub fn leg(map: &dyn Map, a: Option<NodeId>, b: Option<NodeId>) -> Dist {
    match (a, b) {
        (Some(a), Some(b)) => map.dist(a, b),
        _ => Dist::ZERO,
    }
}

/// Two legs that might meet for a hand-over: the holder's `a → b` and the joining robot's
/// `c → d` (the arguments of [`Map::first_shared`] and [`Map::meeting_candidates`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Legs {
    /// The holder's leg starts here…
    pub a: NodeId,
    /// …and ends here.
    pub b: NodeId,
    /// The joining robot's leg starts here…
    pub c: NodeId,
    /// …and ends here.
    pub d: NodeId,
}

/// Of `nodes`, the one nearest to `a`, ties by node id (the order every transfer-point rule
/// breaks ties in, so a choice never depends on the order nodes are listed in).
pub fn nearest_to<M: Map + ?Sized>(
    map: &M,
    a: NodeId,
    nodes: impl Iterator<Item = NodeId>,
) -> Option<NodeId> {
    nodes.min_by(|&x, &y| {
        map.dist(a, x)
            .0
            .total_cmp(&map.dist(a, y).0)
            .then(x.cmp(&y))
    })
}

/// The generic meeting-point scan behind [`Map::meeting_candidates`]: scores each allowed node
/// (every node when `allowed` is `None`) by the combined detour of both legs and keeps the `k`
/// best, ties by node id.
pub fn scan_meeting_candidates<M: Map + ?Sized>(
    map: &M,
    legs: Legs,
    allowed: Option<&[NodeId]>,
    k: usize,
    out: &mut Vec<NodeId>,
) {
    let Legs { a, b, c, d } = legs;
    out.clear();
    let base_r = map.dist(a, b).0;
    let base_s = map.dist(c, d).0;
    let score = |x: NodeId| {
        (map.dist(a, x).0 + map.dist(x, b).0 - base_r)
            + (map.dist(c, x).0 + map.dist(x, d).0 - base_s)
    };
    let mut best: Vec<(f64, NodeId)> = Vec::with_capacity(k + 1);
    let mut consider = |x: NodeId| {
        let s = score(x);
        if !s.is_finite() {
            return;
        }
        let pos = best.partition_point(|&(bs, bx)| bs < s || (bs == s && bx < x));
        if pos < k {
            best.insert(pos, (s, x));
            best.truncate(k);
        }
    };
    match allowed {
        Some(list) => list.iter().copied().for_each(&mut consider),
        None => (0..map.len() as NodeId).for_each(&mut consider),
    }
    out.extend(best.into_iter().map(|(_, x)| x));
}

/// The map with the undirected connections between the given node pairs removed (a closed door,
/// a blocked hallway), as a graph. Grids become their lattice graph; graphs lose the matching
/// edges (in both directions). `None` for Euclidean maps, which have no edges to block.
pub fn without_edges(map: &dyn Map, blocked: &[(NodeId, NodeId)]) -> Option<GraphMap> {
    let is_blocked = |a: NodeId, b: NodeId| {
        blocked
            .iter()
            .any(|&(x, y)| (x, y) == (a, b) || (y, x) == (a, b))
    };
    let nodes: Vec<(String, f64, f64)> = (0..map.len() as NodeId)
        .map(|n| {
            let (x, y) = map.coords(n);
            (map.name(n), x, y)
        })
        .collect();
    let edges: Vec<GraphEdge> = match map.kind() {
        MapKind::Euclidean => return None,
        MapKind::Graph => map
            .graph_edges()?
            .iter()
            .filter(|e| !is_blocked(e.from, e.to))
            .cloned()
            .collect(),
        MapKind::Grid => map
            .lattice_edges()
            .into_iter()
            .filter(|e| !is_blocked(e.from, e.to))
            .collect(),
    };
    let out = GraphMap::new(nodes, edges);
    Some(match map.layout() {
        Some(l) => out.with_layout(l.clone()),
        None => out,
    })
}

/// The node pairs of the doors named in `doors` (for [`without_edges`]), or the first name that
/// is no door of the map's layout.
pub fn door_edges(map: &dyn Map, doors: &[&str]) -> Result<Vec<(NodeId, NodeId)>, String> {
    let mut out = Vec::new();
    for &d in doors {
        let pairs = map
            .layout()
            .and_then(|l| l.door(d))
            .ok_or_else(|| d.to_string())?;
        out.extend_from_slice(pairs);
    }
    Ok(out)
}
