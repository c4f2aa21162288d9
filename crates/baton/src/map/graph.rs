//! Weighted graphs: a building's corridors and rooms, doors that can close.

use super::building::Layout;
use super::points::{named_points_methods, NamedPoints};
use super::{Map, MapKind, NodeId};
use crate::units::Dist;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::sync::{Arc, OnceLock};

/// One edge of a [`GraphMap`].
#[derive(Clone, Debug, PartialEq)]
pub struct GraphEdge {
    /// Tail node.
    pub from: NodeId,
    /// Head node.
    pub to: NodeId,
    /// Length (> 0).
    pub length: f64,
    /// One-way when true.
    pub directed: bool,
}

/// A weighted graph with shortest paths computed by Dijkstra, one source row at a time, on first
/// use, then kept. On building-sized maps (hundreds to a few thousand nodes) this fills into the
/// full all-pairs table after a few requests: a row costs `O(E log V)` once and `8·V + 4·V` bytes,
/// so 3,000 nodes use about 108 MB when every row is in use. Larger maps keep only the rows of
/// nodes robots actually start legs from.
#[derive(Debug)]
pub struct GraphMap {
    points: NamedPoints,
    edges: Vec<GraphEdge>,
    /// Outgoing adjacency: (head, length).
    adj: Vec<Vec<(NodeId, f64)>>,
    rows: Vec<OnceLock<Row>>,
    /// Levels, lifts, doors, zones and places, when the graph is a building. Its lifts' rides
    /// are already among `edges`; it only names things.
    layout: Option<Arc<Layout>>,
}

#[derive(Debug)]
struct Row {
    dist: Box<[f64]>,
    /// Predecessor of each node on the shortest path from the row's source (`u32::MAX`: none).
    pred: Box<[NodeId]>,
}

#[derive(PartialEq)]
struct Entry(f64, NodeId);
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

impl GraphMap {
    /// A graph from named nodes with coordinates and edges between node ids.
    pub fn new(nodes: Vec<(String, f64, f64)>, edges: Vec<GraphEdge>) -> Self {
        let n = nodes.len();
        let points = NamedPoints::new(nodes);
        let mut adj = vec![Vec::new(); n];
        for e in &edges {
            adj[e.from as usize].push((e.to, e.length));
            if !e.directed {
                adj[e.to as usize].push((e.from, e.length));
            }
        }
        let rows = (0..n).map(|_| OnceLock::new()).collect();
        GraphMap {
            points,
            edges,
            adj,
            rows,
            layout: None,
        }
    }

    /// The same graph with a building's layout attached (the caller has added the lift rides to
    /// the edges, see [`Layout::lift_edges`]). An empty layout is dropped.
    pub fn with_layout(mut self, layout: Arc<Layout>) -> Self {
        self.layout = (!layout.is_empty()).then_some(layout);
        self
    }

    /// The edges as given.
    pub fn edges(&self) -> &[GraphEdge] {
        &self.edges
    }

    /// The same graph without the edges for which `blocked` is true (a closed door).
    pub fn without_edges(&self, blocked: impl Fn(&GraphEdge) -> bool) -> GraphMap {
        let nodes = self
            .points
            .names
            .iter()
            .zip(&self.points.xy)
            .map(|(n, &(x, y))| (n.clone(), x, y))
            .collect();
        let edges = self.edges.iter().filter(|e| !blocked(e)).cloned().collect();
        let out = GraphMap::new(nodes, edges);
        match &self.layout {
            Some(l) => out.with_layout(l.clone()),
            None => out,
        }
    }

    fn row(&self, src: NodeId) -> &Row {
        self.rows[src as usize].get_or_init(|| self.dijkstra(src))
    }

    fn dijkstra(&self, src: NodeId) -> Row {
        let n = self.points.names.len();
        let mut dist = vec![f64::INFINITY; n].into_boxed_slice();
        let mut pred = vec![NodeId::MAX; n].into_boxed_slice();
        let mut heap = BinaryHeap::new();
        dist[src as usize] = 0.0;
        heap.push(Entry(0.0, src));
        while let Some(Entry(d, u)) = heap.pop() {
            if d > dist[u as usize] {
                continue;
            }
            for &(v, w) in &self.adj[u as usize] {
                let nd = d + w;
                // Ties go to the smaller predecessor id so paths are deterministic.
                let better = nd < dist[v as usize]
                    || (nd == dist[v as usize] && u < pred[v as usize] && v != src);
                if better {
                    let improved = nd < dist[v as usize];
                    dist[v as usize] = nd;
                    pred[v as usize] = u;
                    if improved {
                        heap.push(Entry(nd, v));
                    }
                }
            }
        }
        Row { dist, pred }
    }
}

impl Map for GraphMap {
    fn kind(&self) -> MapKind {
        MapKind::Graph
    }
    named_points_methods!();
    fn graph_edges(&self) -> Option<&[GraphEdge]> {
        Some(&self.edges)
    }
    fn layout(&self) -> Option<&Arc<Layout>> {
        self.layout.as_ref()
    }
    #[inline]
    fn dist(&self, a: NodeId, b: NodeId) -> Dist {
        Dist(self.row(a).dist[b as usize])
    }
    fn path(&self, a: NodeId, b: NodeId) -> Vec<NodeId> {
        let row = self.row(a);
        if !row.dist[b as usize].is_finite() {
            return Vec::new();
        }
        let mut out = vec![b];
        let mut cur = b;
        while cur != a {
            cur = row.pred[cur as usize];
            out.push(cur);
        }
        out.reverse();
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corridor() -> GraphMap {
        let nodes = ["a", "b", "c", "d"]
            .iter()
            .enumerate()
            .map(|(i, n)| (n.to_string(), i as f64, 0.0))
            .collect();
        let e = |from, to, length| GraphEdge {
            from,
            to,
            length,
            directed: false,
        };
        GraphMap::new(
            nodes,
            vec![e(0, 1, 1.0), e(1, 2, 2.0), e(2, 3, 1.5), e(0, 3, 10.0)],
        )
    }

    #[test]
    fn shortest_paths() {
        let g = corridor();
        assert_eq!(g.dist(0, 3), Dist(4.5));
        assert_eq!(g.path(0, 3), vec![0, 1, 2, 3]);
        assert_eq!(g.path(2, 2), vec![2]);
        assert!(g.on_shortest_path(0, 3, 1));
        let cut = g.without_edges(|e| e.from == 1 && e.to == 2);
        assert_eq!(cut.dist(0, 3), Dist(10.0));
        assert_eq!(cut.path(0, 2), vec![0, 3, 2]);
    }

    #[test]
    fn directed_edges_are_one_way() {
        let nodes = vec![("a".into(), 0.0, 0.0), ("b".into(), 1.0, 0.0)];
        let g = GraphMap::new(
            nodes,
            vec![GraphEdge {
                from: 0,
                to: 1,
                length: 1.0,
                directed: true,
            }],
        );
        assert_eq!(g.dist(0, 1), Dist(1.0));
        assert!(!g.dist(1, 0).is_finite());
        assert!(g.path(1, 0).is_empty());
    }
}
