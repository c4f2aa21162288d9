//! Reading `map`: the map itself, then `transfer_points`, and the node-name resolver every other
//! section uses.

use super::bounds::{MAX_COORD, MAX_EDGES, MAX_LENGTH, MAX_NODES, MIN_LENGTH};
use super::decode::{idx, show, Obj, Sink};
use super::error::code;
use super::read_building;
use super::wire::MapKindWire;
use crate::map::{EuclideanMap, GraphEdge, GraphMap, GridMap, Map, NodeId};
use serde_json::Value;
use std::collections::HashMap;
use std::sync::Arc;

/// The map section as read: the map when it is valid, and a resolver for node names.
pub(super) struct MapRead {
    /// `None` when the map section had errors; names are then not checked (every one would be
    /// reported unknown, burying the real problem).
    pub map: Option<Arc<dyn Map>>,
    pub transfer_points: Option<Vec<NodeId>>,
    /// Stations (sorted, deduplicated).
    pub stations: Vec<NodeId>,
    /// What valid node names look like, for `unknown_node` hints.
    hint: String,
}

impl MapRead {
    /// The node named by string field `k` of `o`.
    pub fn field(&self, o: &Obj<'_>, k: &str, required: bool, sink: &mut Sink) -> Option<NodeId> {
        let name = o.str(k, required, sink)?;
        self.resolve(name, &o.at(k), sink)
    }

    /// The node named `name`, found at `path`.
    pub fn resolve(&self, name: &str, path: &str, sink: &mut Sink) -> Option<NodeId> {
        let map = self.map.as_deref()?;
        let n = map.node(name);
        if n.is_none() {
            let reason = format!("\"{name}\" is not a node of the map");
            sink.push(code::UNKNOWN_NODE, path, reason, self.hint.clone());
        }
        n
    }

    /// The node named by array element `v` at `path`.
    pub fn element(&self, v: &Value, path: &str, sink: &mut Sink) -> Option<NodeId> {
        match v {
            Value::String(s) => self.resolve(s, path, sink),
            other => {
                let reason = format!(
                    "a node id must be a string, found {}",
                    super::decode::type_name(other)
                );
                sink.push(
                    code::WRONG_TYPE,
                    path,
                    reason,
                    "write the node id in quotes",
                );
                None
            }
        }
    }
}

/// Reads `map` from the root object.
pub(super) fn read_map(root: &Obj<'_>, sink: &mut Sink) -> MapRead {
    let before = sink.len();
    let mut out = MapRead {
        map: None,
        transfer_points: None,
        stations: Vec::new(),
        hint: String::new(),
    };
    let Some(o) = root.object("map", true, "the map", sink) else {
        return out;
    };
    let kind = o.word::<MapKindWire>("kind", true, "\"grid\", \"euclidean\", \"graph\"", sink);
    let map: Option<Arc<dyn Map>> = match kind {
        Some(MapKindWire::Grid) => {
            read_building::refuse_on(&o, "grid", sink);
            grid(&o, sink).map(|g| {
                out.hint = format!(
                    "grid nodes are named \"x,y\" with whole x from 0 to {} and y from 0 to {}",
                    g.width(),
                    g.height()
                );
                Arc::new(g) as Arc<dyn Map>
            })
        }
        Some(MapKindWire::Euclidean) => {
            read_building::refuse_on(&o, "euclidean", sink);
            out.hint = "use the id of one of map.nodes".into();
            euclidean(&o, sink).map(|m| Arc::new(m) as Arc<dyn Map>)
        }
        Some(MapKindWire::Graph) => {
            out.hint = "use the id of one of map.nodes".into();
            graph(&o, sink).map(|g| Arc::new(g) as Arc<dyn Map>)
        }
        None => None,
    };
    // A map with errors is not used at all: a half-read map would make every name look unknown.
    out.map = map.filter(|_| sink.len() == before);
    if let Some(list) = o.array("transfer_points", false, sink) {
        let path = o.at("transfer_points");
        if list.is_empty() {
            let reason = "`transfer_points` is present but empty, so no transfer could ever happen";
            let hint = "list at least one node, or leave `transfer_points` out to allow transfers anywhere";
            sink.push(code::INVALID_VALUE, &path, reason, hint);
        }
        let points: Vec<Option<NodeId>> = list
            .iter()
            .enumerate()
            .map(|(i, v)| out.element(v, &idx(&path, i), sink))
            .collect();
        out.transfer_points = points.into_iter().collect();
    }
    if let Some(list) = o.array("stations", false, sink) {
        let path = o.at("stations");
        let mut stations = Vec::new();
        for (i, v) in list.iter().enumerate() {
            let at = idx(&path, i);
            let Some(n) = out.element(v, &at, sink) else {
                continue;
            };
            // A station is where a hand-over may wait; where no hand-over may happen it would
            // mean nothing, which is surely a mistake.
            if let Some(tp) = &out.transfer_points {
                if !tp.contains(&n) {
                    let name = out.map.as_deref().map_or(String::new(), |m| m.name(n));
                    let reason =
                        format!("station \"{name}\" is not one of `transfer_points`, so no hand-over can happen there");
                    let hint = "add it to `transfer_points`, or remove it from `stations`";
                    sink.push(code::INVALID_VALUE, &at, reason, hint);
                }
            }
            stations.push(n);
        }
        stations.sort_unstable();
        stations.dedup();
        out.stations = stations;
    }
    out
}

fn grid(o: &Obj<'_>, sink: &mut Sink) -> Option<GridMap> {
    let width = o.whole("width", true, 1, MAX_NODES - 1, sink);
    let height = o.whole("height", true, 0, MAX_NODES - 1, sink);
    let block = o.positive("block", false, MIN_LENGTH, MAX_LENGTH, sink);
    let (width, height) = (width?, height?);
    // The grid keeps a table of its intersections: their number is bounded, not only their ids.
    let nodes = (width + 1).saturating_mul(height + 1);
    if nodes > MAX_NODES {
        let reason = format!(
            "a {width}×{height} grid has {nodes} intersections, more than the {MAX_NODES} a map may have"
        );
        let hint = "use a smaller grid, or a larger `block` (docs/formats.md, Bounds)";
        sink.push(code::OUT_OF_RANGE, &o.at("width"), reason, hint);
        return None;
    }
    let block = match o.value("block") {
        None => 1.0,
        Some(_) => block?,
    };
    // Node coordinates are `x · block`: the extent is bounded like a Euclidean map's.
    let extent = width.max(height) as f64 * block;
    if extent > MAX_COORD {
        let reason = format!(
            "a grid {} blocks of {} across is {} long, more than the {} a coordinate may reach",
            width.max(height),
            show(block),
            show(extent),
            show(MAX_COORD)
        );
        let hint = "use a shorter `block` or a smaller grid (docs/formats.md, Bounds)";
        sink.push(code::OUT_OF_RANGE, &o.at("block"), reason, hint);
        return None;
    }
    Some(GridMap::new(width as u32, height as u32, block))
}

/// `nodes` of a Euclidean or graph map as read: every decoded id (so edges can be checked even
/// when some node is broken) and the points, complete only when `ok`.
struct Nodes {
    points: Vec<(String, f64, f64)>,
    index: HashMap<String, NodeId>,
    ok: bool,
}

fn nodes(o: &Obj<'_>, sink: &mut Sink) -> Option<Nodes> {
    let list = o
        .objects("nodes", true, "a node", sink)
        .filter(|l| o.count("nodes", l.len(), MAX_NODES as usize, "nodes", sink))?;
    let mut out = Nodes {
        points: Vec::with_capacity(list.len()),
        index: HashMap::new(),
        ok: true,
    };
    if list.is_empty() {
        sink.push(
            code::INVALID_VALUE,
            &o.at("nodes"),
            "the map has no nodes",
            "add at least one node",
        );
        out.ok = false;
    }
    for (i, n) in list.iter().enumerate() {
        let Some(n) = n else {
            out.ok = false;
            continue;
        };
        let id = n.id("id", true, sink);
        if let Some(id) = id {
            if let Some(first) = out.index.get(id) {
                let reason = format!("node id \"{id}\" is already used by map.nodes[{first}]");
                sink.push(
                    code::DUPLICATE_ID,
                    &n.at("id"),
                    reason,
                    "give every node its own id",
                );
                out.ok = false;
            } else {
                out.index.insert(id.to_string(), i as NodeId);
            }
        }
        let x = n.within("x", true, MAX_COORD, "the coordinate bound", sink);
        let y = n.within("y", true, MAX_COORD, "the coordinate bound", sink);
        match (id, x, y) {
            (Some(id), Some(x), Some(y)) => out.points.push((id.to_string(), x, y)),
            _ => out.ok = false,
        }
    }
    Some(out)
}

fn euclidean(o: &Obj<'_>, sink: &mut Sink) -> Option<EuclideanMap> {
    let nodes = nodes(o, sink)?;
    nodes.ok.then(|| EuclideanMap::new(nodes.points))
}

fn graph(o: &Obj<'_>, sink: &mut Sink) -> Option<GraphMap> {
    let nodes = nodes(o, sink);
    let list = o
        .objects("edges", true, "an edge", sink)
        .filter(|l| o.count("edges", l.len(), MAX_EDGES, "edges", sink))?;
    let mut edges = Vec::with_capacity(list.len());
    let mut ok = true;
    for e in list.iter() {
        let Some(e) = e else {
            ok = false;
            continue;
        };
        let end = |k: &str, sink: &mut Sink| {
            let name = e.str(k, true, sink)?;
            // Without a node list there is nothing to check names against.
            let n = nodes.as_ref()?.index.get(name).copied();
            if n.is_none() {
                let reason = format!("edge end \"{name}\" is not one of map.nodes");
                sink.push(
                    code::UNKNOWN_NODE,
                    &e.at(k),
                    reason,
                    "use the id of one of map.nodes",
                );
            }
            n
        };
        let from = end("from", sink);
        let to = end("to", sink);
        let length = e.positive("length", true, MIN_LENGTH, MAX_LENGTH, sink);
        let directed = e.bool("directed", false, sink);
        let directed_ok = directed.is_some() || e.value("directed").is_none();
        match (from, to, length) {
            (Some(from), Some(to), Some(length)) if directed_ok => edges.push(GraphEdge {
                from,
                to,
                length,
                directed: directed.unwrap_or(false),
            }),
            _ => ok = false,
        }
    }
    let nodes = nodes?;
    if !(ok && nodes.ok) {
        return None;
    }
    let layout = read_building::read_layout(o, &nodes.index, &edges, sink)?;
    let rides: usize = layout
        .lifts
        .iter()
        .map(|l| l.stops.len() * (l.stops.len() - 1) / 2)
        .sum();
    if edges.len().saturating_add(rides) > MAX_EDGES {
        let reason = format!(
            "the lifts' {rides} rides (one per two stops of a lift) and the {} edges are more than the {MAX_EDGES} a map may have",
            edges.len()
        );
        let hint = "use fewer stops per lift (docs/formats.md, Bounds)";
        sink.push(code::OUT_OF_RANGE, &o.at("lifts"), reason, hint);
        return None;
    }
    edges.extend(layout.lift_edges(&layout.level_of(nodes.points.len())));
    Some(GraphMap::new(nodes.points, edges).with_layout(Arc::new(layout)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn read(v: Value) -> (MapRead, Sink) {
        let mut sink = Sink::default();
        let root = json!({ "map": v });
        let o = Obj::new(&root, String::new(), "a scenario", &mut sink).unwrap();
        let m = read_map(&o, &mut sink);
        (m, sink)
    }

    #[test]
    fn grid_defaults_block_and_checks_width() {
        let (m, sink) = read(json!({ "kind": "grid", "width": 3, "height": 0 }));
        assert!(sink.errors.is_empty(), "{:?}", sink.errors);
        let map = m.map.unwrap();
        assert_eq!(map.len(), 4);
        assert_eq!(map.dist(0, 3).0, 3.0);
        let (m, sink) = read(json!({ "kind": "grid", "width": 0, "height": 2, "block": -1 }));
        assert!(m.map.is_none());
        let paths: Vec<_> = sink.errors.iter().map(|e| e.path.as_str()).collect();
        assert_eq!(paths, ["map.width", "map.block"]);
    }

    #[test]
    fn graph_reports_every_bad_edge_and_node() {
        let (m, sink) = read(json!({
            "kind": "graph",
            "nodes": [{ "id": "a", "x": 0, "y": 0 }, { "id": "a", "x": 1, "y": 0 }, { "id": "b", "x": 2 }],
            "edges": [{ "from": "a", "to": "zz", "length": 0 }, 7],
            "transfer_points": []
        }));
        assert!(m.map.is_none());
        let got = sink.codes_and_paths();
        assert_eq!(
            got,
            [
                (code::DUPLICATE_ID, "map.nodes[1].id"),
                (code::MISSING_FIELD, "map.nodes[2].y"),
                (code::WRONG_TYPE, "map.edges[1]"),
                (code::UNKNOWN_NODE, "map.edges[0].to"),
                (code::INVALID_VALUE, "map.edges[0].length"),
                (code::INVALID_VALUE, "map.transfer_points"),
            ]
        );
    }
}
