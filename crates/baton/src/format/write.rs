//! The `baton-scenario/1` writer: a [`Scenario`] as pretty JSON that [`super::read_scenario`]
//! reads back to the same scenario.

use super::wire::{
    ChooserWire, EdgeWire, ItemWire, MapShape, MapWire, NodeWire, Num, ParamsWire, RobotWire,
    ScenarioWire, WindowsWire, ZoneRefWire, SCENARIO_FORMAT,
};
use crate::map::{Map, MapKind, NodeId};
use crate::model::{Scenario, TransferChooser, WindowKind};

/// Writes a scenario as pretty-printed `baton-scenario/1` JSON.
///
/// Every parameter is written, defaults included, so the file keeps its meaning if the defaults
/// change. Graph maps are written edge for edge from [`Map::graph_edges`] (a map that does not
/// expose its edges falls back to its single-hop shortest paths; see docs/formats.md).
pub fn write_scenario(sc: &Scenario) -> String {
    let map = &*sc.map;
    let name = |n: NodeId| map.name(n);
    let wire = ScenarioWire {
        format: SCENARIO_FORMAT,
        map: MapWire {
            shape: shape(map),
            transfer_points: sc
                .transfer_points
                .as_ref()
                .map(|ps| ps.iter().map(|&n| name(n)).collect()),
            stations: sc.stations.iter().map(|&n| name(n)).collect(),
            building: super::write_building::building(map),
        },
        params: ParamsWire {
            windows: windows(sc.params.windows),
            k_late: Num(sc.params.k_late),
            distance_cost: Num(sc.params.distance_cost),
            transfer_cost: Num(sc.params.transfer_cost),
            robot_fixed_cost: Num(sc.params.robot_fixed_cost),
            retrieve_duration: Num(sc.params.retrieve_duration.0),
            deliver_duration: Num(sc.params.deliver_duration.0),
            transfer_duration: Num(sc.params.transfer_duration.0),
            transfer_chooser: match sc.params.chooser {
                TransferChooser::Paper => ChooserWire::Paper,
                TransferChooser::Meeting => ChooserWire::Meeting,
            },
        },
        robots: sc
            .robots
            .iter()
            .map(|r| RobotWire {
                id: r.id.clone(),
                start: name(r.start),
                end: r.end.map(name),
                capacity: r.capacity,
                speed: Num(r.speed),
                budget: Num(r.budget.0),
                available_from: Num(r.available_from.0),
                end_latest: r.end_latest.map(|t| Num(t.0)),
                carrying: r
                    .carrying
                    .iter()
                    .filter_map(|&m| sc.items.get(m))
                    .map(|m| m.id.clone())
                    .collect(),
                zone: r.zone.as_deref().map(|z| match z.zone_name() {
                    Some(n) => ZoneRefWire::Name(n.to_string()),
                    None => ZoneRefWire::Nodes(z.nodes().iter().map(|&n| name(n)).collect()),
                }),
            })
            .collect(),
        items: sc
            .items
            .iter()
            .map(|m| ItemWire {
                id: m.id.clone(),
                pickup: name(m.pickup),
                dropoff: name(m.dropoff),
                earliest: Num(m.earliest.0),
                latest: Num(m.latest.0),
                release: Num(m.release.0),
                size: m.size,
                pickup_latest: m.pickup_latest.map(|t| Num(t.0)),
                dropoff_earliest: m.dropoff_earliest.map(|t| Num(t.0)),
                pickup_duration: m.pickup_duration.map(|t| Num(t.0)),
                dropoff_duration: m.dropoff_duration.map(|t| Num(t.0)),
                windows: m.windows.map(windows),
            })
            .collect(),
    };
    // Plain structs with string keys: serializing cannot fail.
    serde_json::to_string_pretty(&wire).unwrap_or_default()
}

fn windows(w: WindowKind) -> WindowsWire {
    match w {
        WindowKind::Hard => WindowsWire::Hard,
        WindowKind::Soft => WindowsWire::Soft,
    }
}

fn shape(map: &dyn Map) -> MapShape {
    match map.kind() {
        MapKind::Grid => {
            // The last intersection is named "width,height"; node 1 is one block from node 0.
            let last = map.name(map.len().saturating_sub(1) as NodeId);
            let (w, h) = last
                .split_once(',')
                .and_then(|(x, y)| Some((x.parse::<u32>().ok()?, y.parse::<u32>().ok()?)))
                .unwrap_or((0, 0));
            let block = match map.coords(1.min(map.len().saturating_sub(1)) as NodeId) {
                (x, _) if w > 0 => x,
                (_, y) if h > 0 => y,
                _ => 1.0,
            };
            MapShape::Grid {
                width: w,
                height: h,
                block: Num(block),
            }
        }
        MapKind::Euclidean => MapShape::Euclidean { nodes: nodes(map) },
        MapKind::Graph => MapShape::Graph {
            nodes: nodes(map),
            edges: graph_edges(map),
        },
    }
}

fn nodes(map: &dyn Map) -> Vec<NodeWire> {
    (0..map.len() as NodeId)
        .map(|n| {
            let (x, y) = map.coords(n);
            NodeWire {
                id: map.name(n),
                x: Num(x),
                y: Num(y),
            }
        })
        .collect()
}

/// The edges of a graph map, exactly as the map holds them ([`Map::graph_edges`]): every edge,
/// in the map's order, with its length and `directed` flag, so reading the file back gives the
/// same graph — including edges that are never a shortest path (a long way round that matters
/// once a door closes).
///
/// A lift's rides are left out: the reader makes them again from `lifts`.
///
/// A graph map that does not expose its edges falls back to [`shortest_hop_edges`].
fn graph_edges(map: &dyn Map) -> Vec<EdgeWire> {
    let Some(edges) = map.graph_edges() else {
        return shortest_hop_edges(map);
    };
    let ride = |a, b| map.layout().is_some_and(|l| l.is_ride(a, b));
    edges
        .iter()
        .filter(|e| !ride(e.from, e.to))
        .map(|e| EdgeWire {
            from: map.name(e.from),
            to: map.name(e.to),
            length: Num(e.length),
            directed: e.directed,
        })
        .collect()
}

/// The edges of a graph map recovered through distances alone: every pair whose shortest path is
/// a single hop becomes an edge of that length, one undirected edge when both directions match.
/// This keeps every shortest-path distance (by induction on distance: a longer shortest path is a
/// chain of shorter ones) but drops edges that are never a shortest path, and it computes every
/// distance row of the map. Only for graph maps that do not implement [`Map::graph_edges`].
fn shortest_hop_edges(map: &dyn Map) -> Vec<EdgeWire> {
    let n = map.len() as NodeId;
    let hop = |a: NodeId, b: NodeId| {
        let p = map.path(a, b);
        (p.len() == 2).then(|| map.dist(a, b).0)
    };
    let mut out = Vec::new();
    for a in 0..n {
        for b in 0..n {
            if a == b {
                continue;
            }
            let Some(len) = hop(a, b) else {
                continue;
            };
            let back = hop(b, a);
            if back == Some(len) {
                // Written once, from the smaller id.
                if a < b {
                    out.push(EdgeWire {
                        from: map.name(a),
                        to: map.name(b),
                        length: Num(len),
                        directed: false,
                    });
                }
            } else {
                out.push(EdgeWire {
                    from: map.name(a),
                    to: map.name(b),
                    length: Num(len),
                    directed: true,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::read_scenario;
    use crate::map::{GraphEdge, GraphMap};
    use crate::units::Dist;
    use serde_json::{json, Value};

    /// A corridor a–b–c–d with a long way round a→d that is never a shortest path, a one-way
    /// shortcut c→a, and a second, longer a–b edge.
    fn corridor() -> Value {
        json!({
            "format": "baton-scenario/1",
            "map": {
                "kind": "graph",
                "nodes": [
                    { "id": "a", "x": 0, "y": 0 }, { "id": "b", "x": 1, "y": 0 },
                    { "id": "c", "x": 2, "y": 0 }, { "id": "d", "x": 3, "y": 0 }
                ],
                "edges": [
                    { "from": "a", "to": "b", "length": 1 },
                    { "from": "b", "to": "c", "length": 2 },
                    { "from": "c", "to": "d", "length": 1.5 },
                    { "from": "a", "to": "d", "length": 10 },
                    { "from": "c", "to": "a", "length": 2.5, "directed": true },
                    { "from": "a", "to": "b", "length": 4 }
                ]
            },
            "robots": [{ "id": "r", "start": "a", "capacity": 1, "speed": 1 }],
            "items": [{ "id": "m", "pickup": "b", "dropoff": "d", "earliest": 0, "latest": 9 }]
        })
    }

    #[test]
    fn graph_maps_are_written_edge_for_edge() {
        let input = corridor();
        let sc = read_scenario(&input.to_string()).unwrap();
        let written: Value = serde_json::from_str(&write_scenario(&sc)).unwrap();
        assert_eq!(written["map"]["edges"], input["map"]["edges"]);
        let again = read_scenario(&written.to_string()).unwrap();
        assert_eq!(again.map.graph_edges(), sc.map.graph_edges());
        assert_eq!(again.map.dist(0, 3), Dist(4.5));
        assert_eq!(again.map.dist(2, 0), Dist(2.5));
    }

    /// A graph map that hides its edges, as a third-party [`Map`] might.
    #[derive(Debug)]
    struct Opaque(GraphMap);

    impl Map for Opaque {
        fn kind(&self) -> MapKind {
            MapKind::Graph
        }
        fn len(&self) -> usize {
            self.0.len()
        }
        fn name(&self, n: NodeId) -> String {
            self.0.name(n)
        }
        fn node(&self, name: &str) -> Option<NodeId> {
            self.0.node(name)
        }
        fn coords(&self, n: NodeId) -> (f64, f64) {
            self.0.coords(n)
        }
        fn dist(&self, a: NodeId, b: NodeId) -> Dist {
            self.0.dist(a, b)
        }
        fn path(&self, a: NodeId, b: NodeId) -> Vec<NodeId> {
            self.0.path(a, b)
        }
    }

    #[test]
    fn hidden_edges_fall_back_to_shortest_hops() {
        let nodes = ["a", "b", "c"]
            .iter()
            .enumerate()
            .map(|(i, n)| (n.to_string(), i as f64, 0.0))
            .collect();
        let e = |from, to, length, directed| GraphEdge {
            from,
            to,
            length,
            directed,
        };
        let g = GraphMap::new(
            nodes,
            vec![e(0, 1, 1.0, false), e(1, 2, 1.0, true), e(0, 2, 5.0, false)],
        );
        let hops: Vec<_> = graph_edges(&Opaque(g))
            .into_iter()
            .map(|w| (w.from, w.to, w.length.0, w.directed))
            .collect();
        let s = |x: &str| x.to_string();
        // a–c (5) is never a shortest path a→c, but it is c→a's only way back.
        assert_eq!(
            hops,
            vec![
                (s("a"), s("b"), 1.0, false),
                (s("b"), s("c"), 1.0, true),
                (s("c"), s("a"), 5.0, true),
            ]
        );
    }
}
