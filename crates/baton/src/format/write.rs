//! The `baton-scenario/1` writer: a [`Scenario`] as pretty JSON that [`super::read_scenario`]
//! reads back to the same scenario.

use super::wire::{
    ChooserWire, EdgeWire, ItemWire, MapShape, MapWire, NodeWire, Num, ParamsWire, RobotWire,
    ScenarioWire, WindowsWire, SCENARIO_FORMAT,
};
use crate::map::{Map, MapKind, NodeId};
use crate::model::{Scenario, TransferChooser, WindowKind};

/// Writes a scenario as pretty-printed `baton-scenario/1` JSON.
///
/// Every parameter is written, defaults included, so the file keeps its meaning if the defaults
/// change. Graph maps are written through the [`Map`] trait, which does not expose edges: the
/// edges written are the single-hop shortest paths, which keep every distance but drop edges
/// that are never a shortest path (see docs/formats.md).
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

/// The edges of a graph map, recovered through the [`Map`] trait: every pair whose shortest path
/// is a single hop becomes an edge of that length, one undirected edge when both directions
/// match. This keeps every shortest-path distance exactly (by induction on distance: a longer
/// shortest path is a chain of shorter ones), but drops edges that are never a shortest path
/// (which matter once a door closes), and it computes every distance row of the map.
///
/// Exact edges need the trait to expose them; until then this is the best the writer can do.
fn graph_edges(map: &dyn Map) -> Vec<EdgeWire> {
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
