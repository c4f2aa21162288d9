//! Reading a graph map's building fields: `levels`, `lifts`, `doors`, `zones` and `places`
//! (docs/formats.md, Buildings). Each is optional; together they make the map's
//! [`Layout`], and the lifts' rides become edges ([`Layout::lift_edges`]).

use super::bounds::{MAX_DURATION, MAX_LENGTH, MAX_SPEED, MIN_LENGTH, MIN_SPEED};
use super::decode::{idx, show, type_name, Obj, Sink};
use super::error::code;
use crate::map::NodeId;
use crate::map::{Door, GraphEdge, Layout, Level, Lift, Place, PlaceKind, Zone};
use serde_json::Value;
use std::collections::HashMap;

/// The fields this file reads; other map kinds must not have them.
pub(super) const FIELDS: [&str; 5] = ["levels", "lifts", "doors", "zones", "places"];

const PLACE_KINDS: &str =
    "\"dispenser\", \"ingestor\", \"workcell\", \"charger\", \"parking\", \"mail_room\"";

/// Node names of the map being read.
pub(super) type Index = HashMap<String, NodeId>;

/// The layout of the graph map `o`, whose nodes are `index` and ordinary edges `edges`; `None`
/// when any building field had a problem (each one recorded).
pub(super) fn read_layout(
    o: &Obj<'_>,
    index: &Index,
    edges: &[GraphEdge],
    sink: &mut Sink,
) -> Option<Layout> {
    let before = sink.len();
    let levels = levels(o, index, sink);
    let level_of = level_index(&levels, index.len());
    let layout = Layout {
        lifts: lifts(o, index, &level_of, sink),
        doors: doors(o, index, edges, sink),
        zones: zones(o, index, sink),
        places: places(o, index, sink),
        levels,
    };
    for (i, e) in edges.iter().enumerate() {
        if layout.is_ride(e.from, e.to) {
            let path = idx(&o.at("edges"), i);
            let reason = "this edge joins two stops of one lift, which the lift already joins";
            let hint =
                "remove the edge: a lift's rides are made from `lifts` (boarding and floor times)";
            sink.push(code::INVALID_VALUE, &path, reason, hint);
        }
    }
    (sink.len() == before).then_some(layout)
}

/// Reports any building field on a map that is not a graph.
pub(super) fn refuse_on(o: &Obj<'_>, kind: &str, sink: &mut Sink) {
    for k in FIELDS {
        if o.value(k).is_some() {
            let reason =
                format!("a {kind} map cannot have `{k}`: only graph maps describe buildings");
            let hint = "use `\"kind\": \"graph\"`, or remove the field";
            sink.push(code::INVALID_VALUE, &o.at(k), reason, hint);
        }
    }
}

/// The node named by `v`, found at `path`.
fn node(v: &Value, path: &str, index: &Index, sink: &mut Sink) -> Option<NodeId> {
    let Some(name) = v.as_str() else {
        let reason = format!("a node id must be a string, found {}", type_name(v));
        sink.push(
            code::WRONG_TYPE,
            path,
            reason,
            "write the node id in quotes",
        );
        return None;
    };
    let n = index.get(name).copied();
    if n.is_none() {
        let reason = format!("\"{name}\" is not one of map.nodes");
        sink.push(
            code::UNKNOWN_NODE,
            path,
            reason,
            "use the id of one of map.nodes",
        );
    }
    n
}

/// Array field `k` of `o` as nodes (`None` when any element is wrong, or the field is absent).
fn node_list(o: &Obj<'_>, k: &str, index: &Index, sink: &mut Sink) -> Option<Vec<NodeId>> {
    let list = o.array(k, true, sink)?;
    let base = o.at(k);
    let got: Vec<Option<NodeId>> = list
        .iter()
        .enumerate()
        .map(|(i, v)| node(v, &idx(&base, i), index, sink))
        .collect();
    got.into_iter().collect()
}

/// The objects of optional array `k`, each with its unique `key` (reported when used twice).
fn named<'a>(
    o: &Obj<'a>,
    k: &str,
    key: &str,
    what: &str,
    sink: &mut Sink,
) -> Vec<(Obj<'a>, String)> {
    let mut seen: HashMap<String, usize> = HashMap::new();
    let mut out = Vec::new();
    for (i, e) in o
        .objects(k, false, what, sink)
        .unwrap_or_default()
        .into_iter()
        .enumerate()
    {
        let Some(e) = e else { continue };
        let Some(name) = e.id(key, true, sink) else {
            continue;
        };
        if let Some(first) = seen.get(name) {
            let reason = format!("{key} \"{name}\" is already used by map.{k}[{first}]");
            sink.push(
                code::DUPLICATE_ID,
                &e.at(key),
                reason,
                format!("give every one of `{k}` its own {key}"),
            );
            continue;
        }
        seen.insert(name.to_string(), i);
        out.push((e, name.to_string()));
    }
    out
}

fn levels(o: &Obj<'_>, index: &Index, sink: &mut Sink) -> Vec<Level> {
    let mut on: HashMap<NodeId, String> = HashMap::new();
    let mut out = Vec::new();
    for (e, name) in named(o, "levels", "name", "a level", sink) {
        let Some(nodes) = node_list(&e, "nodes", index, sink) else {
            continue;
        };
        for (i, &n) in nodes.iter().enumerate() {
            if let Some(other) = on.insert(n, name.clone()) {
                let reason = format!("this node is already on level \"{other}\"");
                let hint = "put every node on one level at most";
                sink.push(code::INVALID_VALUE, &idx(&e.at("nodes"), i), reason, hint);
            }
        }
        out.push(Level { name, nodes });
    }
    out
}

fn level_index(levels: &[Level], len: usize) -> Vec<Option<usize>> {
    Layout {
        levels: levels.to_vec(),
        ..Layout::default()
    }
    .level_of(len)
}

fn lifts(o: &Obj<'_>, index: &Index, level_of: &[Option<usize>], sink: &mut Sink) -> Vec<Lift> {
    let mut served: HashMap<NodeId, String> = HashMap::new();
    let mut out = Vec::new();
    for (e, id) in named(o, "lifts", "id", "a lift", sink) {
        let stops = node_list(&e, "stops", index, sink);
        let boarding = e.positive("boarding_time", true, MIN_LENGTH, MAX_DURATION, sink);
        let floor = e.non_negative("floor_time", true, MAX_DURATION, sink);
        let speed = e.positive("reference_speed", true, MIN_SPEED, MAX_SPEED, sink);
        let Some(stops) = stops else { continue };
        if !stops_ok(&e, &id, &stops, level_of, &mut served, sink) {
            continue;
        }
        let (Some(boarding_time), Some(floor_time), Some(reference_speed)) =
            (boarding, floor, speed)
        else {
            continue;
        };
        let span = floor_span(&stops, level_of);
        let lift = Lift {
            id,
            stops,
            boarding_time,
            floor_time,
            reference_speed,
        };
        let longest = lift.ride_length(span);
        if longest > MAX_LENGTH {
            let reason = format!(
                "a ride may be {} long (reference_speed × the ride's time), more than an edge may be ({})",
                show(longest),
                show(MAX_LENGTH)
            );
            let hint = "use shorter times or a slower `reference_speed` (docs/formats.md, Bounds)";
            sink.push(code::OUT_OF_RANGE, &e.at("boarding_time"), reason, hint);
            continue;
        }
        out.push(lift);
    }
    out
}

/// The most floors one ride of a lift with these stops crosses.
fn floor_span(stops: &[NodeId], level_of: &[Option<usize>]) -> usize {
    let floors: Vec<usize> = stops
        .iter()
        .filter_map(|&n| level_of.get(n as usize).copied().flatten())
        .collect();
    match (floors.iter().min(), floors.iter().max()) {
        (Some(lo), Some(hi)) => hi - lo,
        _ => stops.len().saturating_sub(1),
    }
}

/// A lift's stops: at least two, each in no other lift, on distinct levels when levels are given.
fn stops_ok(
    e: &Obj<'_>,
    id: &str,
    stops: &[NodeId],
    level_of: &[Option<usize>],
    served: &mut HashMap<NodeId, String>,
    sink: &mut Sink,
) -> bool {
    let base = e.at("stops");
    let before = sink.len();
    if stops.len() < 2 {
        let reason = format!(
            "lift \"{id}\" has {} stop(s), so it goes nowhere",
            stops.len()
        );
        sink.push(
            code::INVALID_VALUE,
            &base,
            reason,
            "list one stop node per level the lift serves, at least two",
        );
    }
    let has_levels = level_of.iter().any(Option::is_some);
    let mut floors: HashMap<usize, usize> = HashMap::new();
    for (i, &n) in stops.iter().enumerate() {
        let at = idx(&base, i);
        if let Some(other) = served.insert(n, id.to_string()) {
            let reason = format!("this node is already a stop of lift \"{other}\"");
            sink.push(
                code::INVALID_VALUE,
                &at,
                reason,
                "give every lift its own stop nodes",
            );
        }
        match level_of.get(n as usize).copied().flatten() {
            None if has_levels => {
                let reason =
                    "this stop is on none of `levels`, so the floors of a ride are unknown";
                sink.push(
                    code::INVALID_VALUE,
                    &at,
                    reason,
                    "add the stop to the nodes of its level",
                );
            }
            Some(l) => {
                if let Some(j) = floors.insert(l, i) {
                    let reason = format!("this stop is on the same level as stops[{j}]");
                    sink.push(
                        code::INVALID_VALUE,
                        &at,
                        reason,
                        "a lift has one stop per level",
                    );
                }
            }
            None => {}
        }
    }
    sink.len() == before
}

fn doors(o: &Obj<'_>, index: &Index, edges: &[GraphEdge], sink: &mut Sink) -> Vec<Door> {
    let mut out = Vec::new();
    for (e, name) in named(o, "doors", "name", "a door", sink) {
        let Some(list) = e.array("edges", true, sink) else {
            continue;
        };
        let base = e.at("edges");
        let mut pairs = Vec::new();
        let mut ok = true;
        for (i, v) in list.iter().enumerate() {
            match door_pair(v, &idx(&base, i), index, edges, sink) {
                Some(p) => pairs.push(p),
                None => ok = false,
            }
        }
        if ok {
            out.push(Door { name, edges: pairs });
        }
    }
    out
}

/// One `["from", "to"]` pair of a door, which must be an edge of the map (either way round).
fn door_pair(
    v: &Value,
    path: &str,
    index: &Index,
    edges: &[GraphEdge],
    sink: &mut Sink,
) -> Option<(NodeId, NodeId)> {
    let pair = v.as_array().filter(|a| a.len() == 2);
    let Some(pair) = pair else {
        let reason = format!(
            "a door's edge must be a pair of node ids, found {}",
            type_name(v)
        );
        sink.push(
            code::WRONG_TYPE,
            path,
            reason,
            "write it as [\"from\", \"to\"]",
        );
        return None;
    };
    let a = node(&pair[0], &idx(path, 0), index, sink);
    let b = node(&pair[1], &idx(path, 1), index, sink);
    let (a, b) = (a?, b?);
    let found = edges
        .iter()
        .any(|e| (e.from, e.to) == (a, b) || (e.from, e.to) == (b, a));
    if !found {
        let reason = "no edge of the map joins these two nodes";
        sink.push(
            code::INVALID_VALUE,
            path,
            reason,
            "list only node pairs that `edges` joins",
        );
        return None;
    }
    Some((a, b))
}

fn zones(o: &Obj<'_>, index: &Index, sink: &mut Sink) -> Vec<Zone> {
    let mut out = Vec::new();
    for (e, name) in named(o, "zones", "name", "a zone", sink) {
        let Some(mut nodes) = node_list(&e, "nodes", index, sink) else {
            continue;
        };
        if nodes.is_empty() {
            let reason =
                format!("zone \"{name}\" has no nodes, so a robot bound to it could go nowhere");
            sink.push(
                code::INVALID_VALUE,
                &e.at("nodes"),
                reason,
                "list the zone's nodes",
            );
            continue;
        }
        nodes.sort_unstable();
        nodes.dedup();
        out.push(Zone { name, nodes });
    }
    out
}

fn places(o: &Obj<'_>, index: &Index, sink: &mut Sink) -> Vec<Place> {
    let mut out = Vec::new();
    let list = o
        .objects("places", false, "a place", sink)
        .unwrap_or_default();
    for e in list.into_iter().flatten() {
        let name = e.id("name", true, sink);
        let at = e.value("node").map(|v| node(v, &e.at("node"), index, sink));
        if e.value("node").is_none() {
            e.str("node", true, sink);
        }
        let kind = e.str("kind", true, sink).and_then(|w| {
            let k = PlaceKind::from_word(w);
            if k.is_none() {
                let reason = format!("`kind` is \"{w}\", which is not one of {PLACE_KINDS}");
                sink.push(
                    code::INVALID_VALUE,
                    &e.at("kind"),
                    reason,
                    format!("use one of {PLACE_KINDS}"),
                );
            }
            k
        });
        if let (Some(name), Some(Some(node)), Some(kind)) = (name, at, kind) {
            out.push(Place {
                name: name.to_string(),
                node,
                kind,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use crate::format::{code, read_scenario, write_scenario};
    use crate::map::{Map, PlaceKind};
    use serde_json::{json, Value};

    fn scenario(map: Value) -> String {
        json!({ "format": "baton-scenario/1", "map": map, "robots": [], "items": [] }).to_string()
    }

    /// The two-floor example of docs/formats.md, Buildings.
    fn two_floors() -> Value {
        json!({
            "kind": "graph",
            "nodes": [{ "id": "lobby_1", "x": 8, "y": 0 }, { "id": "lift_1", "x": 10, "y": 0 },
                      { "id": "lift_2", "x": 10, "y": 0 }, { "id": "lobby_2", "x": 8, "y": 0 }],
            "edges": [{ "from": "lobby_1", "to": "lift_1", "length": 2 },
                      { "from": "lift_2", "to": "lobby_2", "length": 2 }],
            "levels": [{ "name": "L1", "nodes": ["lobby_1", "lift_1"] },
                       { "name": "L2", "nodes": ["lift_2", "lobby_2"] }],
            "lifts": [{ "id": "A", "stops": ["lift_1", "lift_2"], "boarding_time": 20,
                        "floor_time": 5, "reference_speed": 0.5 }],
            "doors": [{ "name": "d1", "edges": [["lift_1", "lobby_1"]] }],
            "zones": [{ "name": "L1", "nodes": ["lobby_1"] }, { "name": "L2", "nodes": ["lobby_2"] }],
            "places": [{ "name": "front", "node": "lobby_1", "kind": "mail_room" }],
            "transfer_points": ["lobby_1", "lobby_2"]
        })
    }

    #[test]
    fn lifts_become_rides_and_the_layout_reads_back() {
        let sc = read_scenario(&scenario(two_floors())).unwrap();
        let m = &*sc.map;
        let (a, b) = (m.node("lobby_1").unwrap(), m.node("lobby_2").unwrap());
        assert_eq!(m.dist(a, b).0, 16.5);
        let l = m.layout().unwrap();
        assert_eq!(l.door("d1"), Some(&[(1, 0)][..]));
        assert_eq!(l.places[0].kind, PlaceKind::MailRoom);
        // The ride is an edge of the map but not of the file.
        assert_eq!(m.graph_edges().unwrap().len(), 3);
        let text = write_scenario(&sc);
        let written: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(written["map"]["edges"].as_array().unwrap().len(), 2);
        let back = read_scenario(&text).unwrap();
        assert_eq!(back.map.layout(), sc.map.layout());
        assert_eq!(back.map.graph_edges(), sc.map.graph_edges());
        // Closing the door by name keeps the layout.
        let pairs = crate::map::door_edges(m, &["d1"]).unwrap();
        let cut = crate::map::without_edges(m, &pairs).unwrap();
        assert!(!cut.dist(a, b).is_finite());
        assert_eq!(cut.layout(), sc.map.layout());
        assert_eq!(crate::map::door_edges(m, &["d2"]), Err("d2".to_string()));
    }

    #[test]
    fn every_building_problem_is_reported_with_its_path() {
        let mut map = two_floors();
        map["edges"]
            .as_array_mut()
            .unwrap()
            .push(json!({ "from": "lift_1", "to": "lift_2", "length": 1 }));
        map["levels"][1]["nodes"] = json!(["lift_2", "lobby_2", "lobby_1"]);
        map["lifts"].as_array_mut().unwrap().push(json!({ "id": "A", "stops": ["lobby_2"], "boarding_time": 0, "floor_time": 1, "reference_speed": 1 }));
        map["doors"][0]["edges"] = json!([["lobby_1", "lobby_2"], "x"]);
        map["zones"] = json!([{ "name": "Z", "nodes": [] }]);
        map["places"][0]["kind"] = json!("office");
        let err = read_scenario(&scenario(map)).unwrap_err();
        let got: Vec<(&str, &str)> = err
            .errors
            .iter()
            .map(|e| (e.code.as_str(), e.path.as_str()))
            .collect();
        assert_eq!(
            got,
            [
                (code::INVALID_VALUE, "map.levels[1].nodes[2]"),
                (code::DUPLICATE_ID, "map.lifts[1].id"),
                (code::INVALID_VALUE, "map.doors[0].edges[0]"),
                (code::WRONG_TYPE, "map.doors[0].edges[1]"),
                (code::INVALID_VALUE, "map.zones[0].nodes"),
                (code::INVALID_VALUE, "map.places[0].kind"),
                (code::INVALID_VALUE, "map.edges[2]"),
            ]
        );
        let lone = json!({ "kind": "graph", "nodes": [{ "id": "a", "x": 0, "y": 0 }, { "id": "b", "x": 0, "y": 0 }],
            "edges": [], "levels": [{ "name": "L", "nodes": ["a", "b"] }],
            "lifts": [{ "id": "A", "stops": ["a", "b", "zz"], "boarding_time": -1, "floor_time": 1, "reference_speed": 1 }] });
        let err = read_scenario(&scenario(lone)).unwrap_err();
        assert!(
            err.has(code::UNKNOWN_NODE, "map.lifts[0].stops[2]"),
            "{err}"
        );
        assert!(
            err.has(code::INVALID_VALUE, "map.lifts[0].boarding_time"),
            "{err}"
        );
        let one_level = json!({ "kind": "graph", "nodes": [{ "id": "a", "x": 0, "y": 0 }, { "id": "b", "x": 0, "y": 0 }],
            "edges": [], "levels": [{ "name": "L", "nodes": ["a", "b"] }],
            "lifts": [{ "id": "A", "stops": ["a", "b"], "boarding_time": 1, "floor_time": 1, "reference_speed": 1 }] });
        let err = read_scenario(&scenario(one_level)).unwrap_err();
        assert!(
            err.has(code::INVALID_VALUE, "map.lifts[0].stops[1]"),
            "{err}"
        );
        let grid = json!({ "kind": "grid", "width": 2, "height": 2, "zones": [] });
        assert!(read_scenario(&scenario(grid))
            .unwrap_err()
            .has(code::INVALID_VALUE, "map.zones"));
    }
}
