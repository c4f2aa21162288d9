//! Robots bound to zones (issue 22): `robots[].zone` in files, the planner keeping every zoned
//! robot inside its zone, hand-overs at shared nodes for cross-zone items, and the checker's
//! zone rule.

use baton::format::{code, read_scenario, write_scenario, FormatError};
use serde_json::{json, Value};

/// A 6×1 corridor of a graph map with two overlapping zones: `west` = a..d, `east` = c..f.
fn corridor(robots: Value, items: Value) -> Value {
    let names = ["a", "b", "c", "d", "e", "f"];
    let nodes: Vec<Value> = names
        .iter()
        .enumerate()
        .map(|(i, n)| json!({ "id": n, "x": i, "y": 0 }))
        .collect();
    let edges: Vec<Value> = names
        .windows(2)
        .map(|w| json!({ "from": w[0], "to": w[1], "length": 1 }))
        .collect();
    json!({
        "format": "baton-scenario/1",
        "map": {
            "kind": "graph", "nodes": nodes, "edges": edges,
            "zones": [
                { "name": "west", "nodes": ["a", "b", "c", "d"] },
                { "name": "east", "nodes": ["c", "d", "e", "f"] }
            ]
        },
        "robots": robots,
        "items": items
    })
}

fn errors(v: &Value) -> FormatError {
    match read_scenario(&v.to_string()) {
        Ok(_) => panic!("expected errors for {v}"),
        Err(e) => e,
    }
}

fn assert_has(e: &FormatError, code: &str, path: &str) {
    let err = e
        .find(code, path)
        .unwrap_or_else(|| panic!("no {code} at {path} in\n{e}"));
    assert!(!err.reason.is_empty() && !err.hint.is_empty(), "{err:?}");
}

#[test]
fn zones_are_read_by_name_or_node_list_and_shared() {
    let robots = json!([
        { "id": "w", "start": "a", "capacity": 1, "speed": 1, "zone": "west" },
        { "id": "w2", "start": "b", "end": "d", "capacity": 1, "speed": 1, "zone": "west" },
        { "id": "e", "start": "f", "capacity": 1, "speed": 1, "zone": ["f", "e", "d", "e"] },
        { "id": "free", "start": "c", "capacity": 1, "speed": 1 }
    ]);
    let sc = read_scenario(&corridor(robots, json!([])).to_string()).unwrap();
    let z = |r: usize| sc.robots[r].zone.clone();
    assert_eq!(z(0).unwrap().zone_name(), Some("west"));
    assert!(std::sync::Arc::ptr_eq(&z(0).unwrap(), &z(1).unwrap()));
    let e = z(2).unwrap();
    assert_eq!(e.zone_name(), None);
    let names: Vec<String> = e.nodes().iter().map(|&n| sc.map.name(n)).collect();
    assert_eq!(names, ["d", "e", "f"]);
    assert!(z(3).is_none());
    // Distances inside a zone; outside it a robot cannot go.
    let n = |s: &str| sc.map.node(s).unwrap();
    assert_eq!(sc.robot_map(0).dist(n("a"), n("d")).0, 3.0);
    assert!(!sc.robot_map(0).dist(n("a"), n("e")).is_finite());
    assert_eq!(sc.robot_map(3).dist(n("a"), n("f")).0, 5.0);
    assert!(sc.may_visit(2, Some(n("d"))) && !sc.may_visit(2, Some(n("c"))));
    // The writer keeps both spellings; reading its output gives the same robots.
    let text = write_scenario(&sc);
    let back = read_scenario(&text).unwrap();
    assert_eq!(back.robots, sc.robots);
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["robots"][0]["zone"], json!("west"));
    assert_eq!(v["robots"][2]["zone"], json!(["d", "e", "f"]));
    assert!(v["robots"][3].get("zone").is_none());
}

#[test]
fn bad_zones_name_the_field() {
    let robots = json!([
        { "id": "r0", "start": "a", "capacity": 1, "speed": 1, "zone": "north" },
        { "id": "r1", "start": "a", "capacity": 1, "speed": 1, "zone": ["a", "zz"] },
        { "id": "r2", "start": "a", "end": "b", "capacity": 1, "speed": 1, "zone": "east" },
        { "id": "r3", "start": "c", "end": "a", "capacity": 1, "speed": 1, "zone": ["c", "d"] },
        { "id": "r4", "start": "a", "capacity": 1, "speed": 1, "zone": [] },
        { "id": "r5", "start": "a", "capacity": 1, "speed": 1, "zone": 7 }
    ]);
    let e = errors(&corridor(robots, json!([])));
    assert_has(&e, code::UNKNOWN_ZONE, "robots[0].zone");
    assert!(e
        .find(code::UNKNOWN_ZONE, "robots[0].zone")
        .unwrap()
        .hint
        .contains("west"));
    assert_has(&e, code::UNKNOWN_NODE, "robots[1].zone[1]");
    assert_has(&e, code::OUTSIDE_ZONE, "robots[2].start");
    assert_has(&e, code::OUTSIDE_ZONE, "robots[2].end");
    assert_has(&e, code::OUTSIDE_ZONE, "robots[3].end");
    assert!(e.find(code::OUTSIDE_ZONE, "robots[3].start").is_none());
    assert_has(&e, code::INVALID_VALUE, "robots[4].zone");
    assert_has(&e, code::WRONG_TYPE, "robots[5].zone");
    assert_eq!(e.errors.len(), 7, "{e}");
}

#[test]
fn a_zone_the_robot_cannot_cross_and_an_unbridgeable_soft_item_are_refused() {
    // r0's zone {a, c} has no edge between its nodes: its end cannot be reached inside it.
    let robots = json!([
        { "id": "r0", "start": "a", "end": "c", "capacity": 1, "speed": 1, "zone": ["a", "c"] },
        { "id": "r1", "start": "e", "capacity": 1, "speed": 1, "zone": ["e", "f"] }
    ]);
    let items = json!([
        { "id": "m0", "pickup": "a", "dropoff": "f", "earliest": 0, "latest": 100, "windows": "soft" },
        { "id": "m1", "pickup": "e", "dropoff": "f", "earliest": 0, "latest": 100, "windows": "soft" }
    ]);
    let e = errors(&corridor(robots, items));
    assert_has(&e, code::UNREACHABLE, "robots[0].end");
    assert_has(&e, code::UNREACHABLE, "items[0].dropoff");
    assert!(
        e.find(code::UNREACHABLE, "items[1].dropoff").is_none(),
        "{e}"
    );
}
