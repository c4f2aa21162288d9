//! [`Rule::Zone`]: a zone-bound robot acts only at nodes of its zone, and each of its legs can
//! be driven inside the zone. The checker recomputes distances in each zone's induced subgraph
//! itself (its own Dijkstra over the map's edges with both ends in the zone), sharing nothing
//! with the planner's [`crate::map::ZoneMap`]; [`ZoneDists::leg`] is also what the travel rule
//! and the recomputed distance read for a zoned robot.

use super::resolve::{Loc, Run};
use super::{Ctx, Rule};
use crate::map::{GraphEdge, Map, MapKind, NodeId};
use crate::model::{RobotIdx, Scenario};
use crate::units::Dist;
use std::collections::HashMap;
use std::sync::OnceLock;

/// One zone's distances, a Dijkstra row per source on first use.
struct ZoneDist {
    member: Vec<bool>,
    /// Adjacency inside the zone; `None` on a Euclidean map (straight lines).
    adj: Option<Vec<Vec<(NodeId, f64)>>>,
    rows: Vec<OnceLock<Vec<f64>>>,
}

impl ZoneDist {
    fn new(map: &dyn Map, nodes: &[NodeId]) -> ZoneDist {
        let n = map.len();
        let mut member = vec![false; n];
        for &x in nodes {
            member[x as usize] = true;
        }
        let edges: Option<Vec<GraphEdge>> = match map.kind() {
            MapKind::Euclidean => None,
            MapKind::Graph => map.graph_edges().map(<[GraphEdge]>::to_vec),
            MapKind::Grid => Some(map.lattice_edges()),
        };
        let adj = edges.map(|es| {
            let mut adj = vec![Vec::new(); n];
            for e in es
                .iter()
                .filter(|e| member[e.from as usize] && member[e.to as usize])
            {
                adj[e.from as usize].push((e.to, e.length));
                if !e.directed {
                    adj[e.to as usize].push((e.from, e.length));
                }
            }
            adj
        });
        ZoneDist {
            member,
            adj,
            rows: (0..n).map(|_| OnceLock::new()).collect(),
        }
    }

    fn dist(&self, map: &dyn Map, a: NodeId, b: NodeId) -> f64 {
        if a == b {
            return 0.0;
        }
        if !self.member[a as usize] || !self.member[b as usize] {
            return f64::INFINITY;
        }
        let Some(adj) = &self.adj else {
            return map.dist(a, b).0;
        };
        self.rows[a as usize].get_or_init(|| dijkstra(adj, a))[b as usize]
    }
}

/// Plain Dijkstra from `src` over the zone's edges (ties need no rule: only lengths are read).
fn dijkstra(adj: &[Vec<(NodeId, f64)>], src: NodeId) -> Vec<f64> {
    let n = adj.len();
    let mut d = vec![f64::INFINITY; n];
    let mut done = vec![false; n];
    d[src as usize] = 0.0;
    let mut heap = std::collections::BinaryHeap::new();
    heap.push((std::cmp::Reverse(OrdF(0.0)), src));
    while let Some((std::cmp::Reverse(OrdF(du)), u)) = heap.pop() {
        if done[u as usize] {
            continue;
        }
        done[u as usize] = true;
        for &(v, w) in &adj[u as usize] {
            if du + w < d[v as usize] {
                d[v as usize] = du + w;
                heap.push((std::cmp::Reverse(OrdF(du + w)), v));
            }
        }
    }
    d
}

/// A distance ordered by `total_cmp`, for the heap.
#[derive(PartialEq)]
struct OrdF(f64);
impl Eq for OrdF {}
impl PartialOrd for OrdF {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for OrdF {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}

/// Every zoned robot's zone distances, one table per distinct node set.
pub(super) struct ZoneDists {
    tables: Vec<ZoneDist>,
    /// Per robot, its table (`None`: unzoned).
    of: Vec<Option<usize>>,
}

impl ZoneDists {
    pub(super) fn new(sc: &Scenario) -> ZoneDists {
        let mut index: HashMap<&[NodeId], usize> = HashMap::new();
        let mut tables = Vec::new();
        let of = sc
            .robots
            .iter()
            .map(|r| {
                let z = r.zone.as_ref()?;
                let nodes = z.nodes();
                Some(*index.entry(nodes).or_insert_with(|| {
                    tables.push(ZoneDist::new(&*sc.map, nodes));
                    tables.len() - 1
                }))
            })
            .collect();
        ZoneDists { tables, of }
    }

    /// The distance robot `r` drives from `a` to `b`: in its zone when it has one.
    pub(super) fn leg(&self, sc: &Scenario, r: RobotIdx, a: NodeId, b: NodeId) -> Dist {
        match self.of.get(r).copied().flatten() {
            None => sc.map.dist(a, b),
            Some(t) => Dist(self.tables[t].dist(&*sc.map, a, b)),
        }
    }

    /// Whether robot `r` may be at `n`.
    fn inside(&self, r: RobotIdx, n: NodeId) -> bool {
        match self.of.get(r).copied().flatten() {
            None => true,
            Some(t) => self.tables[t].member[n as usize],
        }
    }
}

/// [`Rule::Zone`] on one run: no action outside the zone, no leg between two zone nodes that
/// the zone's own edges do not join.
pub(super) fn check_run(ctx: &mut Ctx<'_>, run: &Run<'_>) {
    let Some(zone) = ctx.sc.robots[run.robot].zone.clone() else {
        return;
    };
    let label = zone.label();
    for a in &run.acts {
        if let Loc::Node(n) = a.loc {
            if !ctx.zones.inside(run.robot, n) {
                let why = format!("at \"{}\", outside the robot's {label}", ctx.sc.map.name(n));
                ctx.at(Rule::Zone, run, a, why);
            }
        }
    }
    for w in run.acts.windows(2) {
        let (Loc::Node(x), Loc::Node(y)) = (w[0].loc, w[1].loc) else {
            continue;
        };
        let inside = ctx.zones.inside(run.robot, x) && ctx.zones.inside(run.robot, y);
        if inside && !ctx.zones.leg(ctx.sc, run.robot, x, y).is_finite() {
            let why = format!(
                "no path inside the robot's {label} leads from \"{}\" (action {}) to \"{}\"",
                ctx.sc.map.name(x),
                w[0].pos,
                ctx.sc.map.name(y)
            );
            ctx.at(Rule::Zone, run, &w[1], why);
        }
    }
}
