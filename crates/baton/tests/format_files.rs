//! The scenario and plan files: examples round-trip, every bad-file case names every problem, and
//! no input makes a reader panic.

use baton::format::{
    code, plan_file, read_plan, read_scenario, write_plan, write_scenario, ActionEntry,
    ActionKindWire, FormatError, PlanFile, RobotPlan, Summary, PLAN_FORMAT,
};
use baton::map::MapKind;
use baton::model::{Scenario, WindowKind};
use baton::schedule::{ActionKind, Rejection, Schedule};
use baton::units::{Cost, Dist, Time};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

const EXAMPLES: [&str; 3] = ["tiny-grid.json", "office.json", "euclid-hard.json"];

fn example(name: &str) -> String {
    let path = format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A small valid scenario to break one field at a time.
fn base() -> Value {
    json!({
        "format": "baton-scenario/1",
        "map": { "kind": "grid", "width": 5, "height": 5 },
        "robots": [
            { "id": "r1", "start": "0,0", "capacity": 2, "speed": 1 },
            { "id": "r2", "start": "5,5", "end": "5,5", "capacity": 1, "speed": 2, "budget": 3 }
        ],
        "items": [
            { "id": "m1", "pickup": "1,1", "dropoff": "4,4", "earliest": 0, "latest": 20 },
            { "id": "m2", "pickup": "2,0", "dropoff": "0,2", "earliest": 5, "latest": 30, "release": 2 }
        ]
    })
}

fn errors(v: &Value) -> FormatError {
    match read_scenario(&v.to_string()) {
        Ok(_) => panic!("expected errors for {v}"),
        Err(e) => e,
    }
}

/// (code, path) of every error, in order.
fn pairs(e: &FormatError) -> Vec<(String, String)> {
    e.errors
        .iter()
        .map(|e| (e.code.clone(), e.path.clone()))
        .collect()
}

fn assert_has(e: &FormatError, code: &str, path: &str) {
    let err = e
        .find(code, path)
        .unwrap_or_else(|| panic!("no {code} at {path} in\n{e}"));
    assert!(!err.reason.is_empty() && !err.hint.is_empty(), "{err:?}");
}

fn assert_same(a: &Scenario, b: &Scenario) {
    assert_eq!(a.params, b.params);
    assert_eq!(a.robots, b.robots);
    assert_eq!(a.items, b.items);
    assert_eq!(a.transfer_points, b.transfer_points);
    assert_eq!(a.stations, b.stations);
    assert_eq!(a.map.kind(), b.map.kind());
    assert_eq!(a.map.len(), b.map.len());
    let n = a.map.len() as u32;
    for i in 0..n {
        assert_eq!(a.map.name(i), b.map.name(i));
        assert_eq!(a.map.coords(i), b.map.coords(i));
        for j in 0..n {
            assert_eq!(
                a.map.dist(i, j),
                b.map.dist(i, j),
                "{} → {}",
                a.map.name(i),
                a.map.name(j)
            );
        }
    }
}

#[test]
fn examples_round_trip() {
    for name in EXAMPLES {
        let sc = read_scenario(&example(name)).unwrap_or_else(|e| panic!("{name}:\n{e}"));
        let text = write_scenario(&sc);
        let again =
            read_scenario(&text).unwrap_or_else(|e| panic!("{name} rewritten:\n{e}\n{text}"));
        assert_same(&sc, &again);
        assert_eq!(
            write_scenario(&again),
            text,
            "{name}: writing is not a fixpoint"
        );
    }
}

#[test]
fn examples_read_as_described() {
    let grid = read_scenario(&example("tiny-grid.json")).unwrap();
    assert_eq!(grid.map.kind(), MapKind::Grid);
    assert_eq!(grid.map.len(), 121);
    assert_eq!((grid.robots.len(), grid.items.len()), (3, 6));
    assert_eq!(grid.params.windows, WindowKind::Soft);
    assert_eq!(grid.robots[1].end, None);
    assert_eq!(grid.robots[2].carrying, vec![5]);

    let office = read_scenario(&example("office.json")).unwrap();
    assert_eq!(office.map.kind(), MapKind::Graph);
    assert_eq!(office.map.len(), 15);
    assert_eq!((office.robots.len(), office.items.len()), (2, 4));
    assert!(office.robots.iter().all(|r| r.speed == 0.7));
    assert_eq!(office.params.windows, WindowKind::Hard);
    let (k, r) = (
        office.map.node("kitchen").unwrap(),
        office.map.node("room-102").unwrap(),
    );
    assert_eq!(office.map.dist(k, r), Dist(10.5));
    assert_eq!(
        office.map.dist(r, k),
        Dist(21.0),
        "the kitchen door is one-way"
    );
    // The writer writes the office's fifteen edges as given.
    let written: Value = serde_json::from_str(&write_scenario(&office)).unwrap();
    assert_eq!(written["map"]["edges"].as_array().unwrap().len(), 15);

    let euclid = read_scenario(&example("euclid-hard.json")).unwrap();
    assert_eq!(euclid.map.kind(), MapKind::Euclidean);
    let hubs = ["hub", "hub-north"].map(|h| euclid.map.node(h).unwrap());
    assert_eq!(euclid.transfer_points.as_deref(), Some(&hubs[..]));
    assert_eq!(euclid.params.windows, WindowKind::Hard);
}

#[test]
fn defaults_fill_absent_optional_fields() {
    let sc = read_scenario(&base().to_string()).unwrap();
    assert_eq!(sc.params, baton::model::Params::default());
    let (r, m) = (&sc.robots[0], &sc.items[0]);
    assert_eq!(
        (r.end, r.budget, r.available_from, r.end_latest),
        (None, Dist::ZERO, Time::ZERO, None)
    );
    assert!(r.carrying.is_empty());
    assert_eq!((m.release, m.size, m.windows), (Time::ZERO, 1, None));
    assert_eq!(sc.items[1].release, Time(2.0));
    assert!(sc.transfer_points.is_none());
}

#[test]
fn stations_are_read_sorted_written_back_and_checked() {
    let mut v = base();
    v["map"]["transfer_points"] = json!(["2,2", "3,3", "1,4"]);
    v["map"]["stations"] = json!(["3,3", "2,2", "3,3"]);
    let sc = read_scenario(&v.to_string()).unwrap();
    let n = |s: &str| sc.map.node(s).unwrap();
    let mut want = vec![n("2,2"), n("3,3")];
    want.sort_unstable();
    assert_eq!(sc.stations, want);
    assert!(sc.is_station(Some(n("3,3"))) && !sc.is_station(Some(n("1,4"))));
    assert!(!sc.is_station(None));
    let again = read_scenario(&write_scenario(&sc)).unwrap();
    assert_same(&sc, &again);
    assert!(!write_scenario(&read_scenario(&base().to_string()).unwrap()).contains("stations"));

    // A station where no hand-over may happen, and one that is not a node.
    v["map"]["stations"] = json!(["4,4", "9,9"]);
    let e = errors(&v);
    assert_has(&e, "invalid_value", "map.stations[0]");
    assert_has(&e, "unknown_node", "map.stations[1]");
}

#[test]
fn nulls_count_as_absent_and_unknown_fields_are_ignored() {
    let mut v = base();
    v["name"] = json!("a scenario with a name");
    v["comment"] = json!({ "anything": [1, 2, 3] });
    v["robots"][0]["colour"] = json!("red");
    v["robots"][0]["end"] = Value::Null;
    v["items"][0]["release"] = Value::Null;
    v["items"][0]["notes"] = json!("fragile");
    v["map"]["theme"] = json!("dark");
    let sc = read_scenario(&v.to_string()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(sc.robots[0].end, None);
    assert_eq!(sc.items[0].release, Time::ZERO);
}

#[test]
fn missing_fields_are_each_named() {
    let mut v = base();
    v.as_object_mut().unwrap().remove("format");
    v["robots"][0].as_object_mut().unwrap().remove("capacity");
    v["robots"][1].as_object_mut().unwrap().remove("start");
    v["items"][1].as_object_mut().unwrap().remove("latest");
    v["items"][1].as_object_mut().unwrap().remove("pickup");
    let e = errors(&v);
    for path in [
        "format",
        "robots[0].capacity",
        "robots[1].start",
        "items[1].latest",
        "items[1].pickup",
    ] {
        assert_has(&e, code::MISSING_FIELD, path);
    }
    assert_eq!(e.errors.len(), 5, "{e}");
    assert!(e.to_string().lines().count() == 5);
}

#[test]
fn unknown_nodes_are_reported_everywhere() {
    let mut v = base();
    v["robots"][0]["start"] = json!("6,0");
    v["robots"][1]["end"] = json!("home");
    v["items"][0]["dropoff"] = json!("4;4");
    v["map"]["transfer_points"] = json!(["2,2", "9,9"]);
    let e = errors(&v);
    let want = [
        "map.transfer_points[1]",
        "items[0].dropoff",
        "robots[0].start",
        "robots[1].end",
    ];
    assert_eq!(
        pairs(&e),
        want.map(|p| (code::UNKNOWN_NODE.to_string(), p.to_string()))
    );
    assert!(e.errors[0].hint.contains("\"x,y\""), "{}", e.errors[0].hint);

    let graph = json!({
        "kind": "graph",
        "nodes": [{ "id": "a", "x": 0, "y": 0 }, { "id": "b", "x": 1, "y": 0 }],
        "edges": [{ "from": "a", "to": "c", "length": 1 }, { "from": "b", "to": "a", "length": 0 }]
    });
    let mut v = base();
    v["map"] = graph;
    v["robots"] = json!([{ "id": "r1", "start": "a", "capacity": 1, "speed": 1 }]);
    v["items"] = json!([]);
    let e = errors(&v);
    assert_eq!(pairs(&e).len(), 2, "{e}");
    assert_has(&e, code::UNKNOWN_NODE, "map.edges[0].to");
    assert_has(&e, code::INVALID_VALUE, "map.edges[1].length");
}

#[test]
fn inverted_windows_are_reported() {
    let mut v = base();
    v["items"][0]["earliest"] = json!(30);
    v["items"][1]["pickup_latest"] = json!(1);
    v["items"][1]["dropoff_earliest"] = json!(31);
    v["robots"][1]["available_from"] = json!(10);
    v["robots"][1]["end_latest"] = json!(5);
    let e = errors(&v);
    let want = [
        "items[0].latest",
        "items[1].pickup_latest",
        "items[1].dropoff_earliest",
        "robots[1].end_latest",
    ];
    assert_eq!(
        pairs(&e),
        want.map(|p| (code::INVERTED_WINDOW.to_string(), p.to_string()))
    );
}

#[test]
fn bad_capacities_and_speeds() {
    let mut v = base();
    v["robots"][0]["capacity"] = json!(0);
    v["robots"][1]["capacity"] = json!(1.5);
    v["robots"][1]["speed"] = json!(0);
    let e = errors(&v);
    assert_has(&e, code::INVALID_VALUE, "robots[0].capacity");
    assert_has(&e, code::INVALID_VALUE, "robots[1].capacity");
    assert_has(&e, code::INVALID_VALUE, "robots[1].speed");
    assert_eq!(e.errors.len(), 3, "{e}");
}

#[test]
fn duplicate_ids_point_at_the_second_use() {
    let mut v = base();
    v["robots"][1]["id"] = json!("r1");
    v["items"][1]["id"] = json!("m1");
    v["map"] = json!({
        "kind": "euclidean",
        "nodes": [{ "id": "p", "x": 0, "y": 0 }, { "id": "q", "x": 3, "y": 4 }, { "id": "p", "x": 1, "y": 1 }]
    });
    let e = errors(&v);
    assert_has(&e, code::DUPLICATE_ID, "map.nodes[2].id");
    assert_has(&e, code::DUPLICATE_ID, "items[1].id");
    assert_has(&e, code::DUPLICATE_ID, "robots[1].id");
    assert!(e
        .find(code::DUPLICATE_ID, "robots[1].id")
        .unwrap()
        .reason
        .contains("robots[0]"));
    // Names are not checked against a broken map: the duplicate is the problem, not every name.
    assert_eq!(e.errors.len(), 3, "{e}");
}

#[test]
fn not_json_gives_line_and_column() {
    let e = read_scenario("{\n  \"format\": \"baton-scenario/1\",\n  \"map\": {\n}").unwrap_err();
    assert_eq!(pairs(&e), [(code::NOT_JSON.to_string(), String::new())]);
    assert!(
        e.errors[0].reason.contains("line 4"),
        "{}",
        e.errors[0].reason
    );
    for text in ["", "   ", "nul", "[1, 2", "{\"a\": }", "\u{feff}{}"] {
        assert_eq!(
            read_scenario(text).unwrap_err().errors[0].code,
            code::NOT_JSON,
            "{text:?}"
        );
    }
    let e = read_scenario("[1, 2]").unwrap_err();
    assert_eq!(pairs(&e), [(code::WRONG_TYPE.to_string(), String::new())]);
}

#[test]
fn three_distinct_problems_are_all_reported() {
    let mut v = base();
    v["robots"][0]["capacity"] = json!(0);
    v["items"][0]["pickup"] = json!("7,7");
    v["items"][1]["latest"] = json!(1);
    let e = errors(&v);
    assert_eq!(
        pairs(&e),
        [
            (
                code::UNKNOWN_NODE.to_string(),
                "items[0].pickup".to_string()
            ),
            (
                code::INVERTED_WINDOW.to_string(),
                "items[1].latest".to_string()
            ),
            (
                code::INVALID_VALUE.to_string(),
                "robots[0].capacity".to_string()
            ),
        ]
    );
}

#[test]
fn wrong_format_types_and_values() {
    let mut v = base();
    v["format"] = json!(1);
    v["params"] = json!({ "windows": "firm", "k_late": -1, "deliver_duration": "10", "transfer_chooser": "best" });
    v["robots"][0]["budget"] = json!(-2);
    v["robots"][1]["speed"] = json!("fast");
    v["items"][0]["size"] = json!(0);
    v["items"][1]["windows"] = json!(true);
    v["items"][1]["pickup_duration"] = json!(-1);
    let e = errors(&v);
    assert_has(&e, code::WRONG_FORMAT, "format");
    assert_has(&e, code::INVALID_VALUE, "params.windows");
    assert_has(&e, code::INVALID_VALUE, "params.k_late");
    assert_has(&e, code::WRONG_TYPE, "params.deliver_duration");
    assert_has(&e, code::INVALID_VALUE, "params.transfer_chooser");
    assert_has(&e, code::INVALID_VALUE, "robots[0].budget");
    assert_has(&e, code::WRONG_TYPE, "robots[1].speed");
    assert_has(&e, code::INVALID_VALUE, "items[0].size");
    assert_has(&e, code::WRONG_TYPE, "items[1].windows");
    assert_has(&e, code::INVALID_VALUE, "items[1].pickup_duration");
    assert_eq!(e.errors.len(), 10, "{e}");
}

#[test]
fn another_baton_format_is_the_only_error() {
    let scenario = example("tiny-grid.json");
    let e = read_plan(&scenario).unwrap_err();
    assert_eq!(
        pairs(&e),
        [(code::WRONG_FORMAT.to_string(), "format".to_string())]
    );
    let mut plan = serde_json::from_str::<Value>(&write_plan(&PlanFile::default())).unwrap();
    plan["format"] = json!(PLAN_FORMAT);
    assert!(read_plan(&plan.to_string()).is_ok());
    let e = read_scenario(&plan.to_string()).unwrap_err();
    assert_eq!(
        pairs(&e),
        [(code::WRONG_FORMAT.to_string(), "format".to_string())]
    );
    assert!(e.errors[0].hint.contains("baton-scenario/1"));
}

#[test]
fn maps_are_checked() {
    let cases = [
        (
            json!({ "kind": "grid", "width": 0, "height": 3 }),
            code::INVALID_VALUE,
            "map.width",
        ),
        (
            json!({ "kind": "grid", "width": 70000, "height": 70000 }),
            code::OUT_OF_RANGE,
            "map.width",
        ),
        (
            json!({ "kind": "hex", "width": 3, "height": 3 }),
            code::INVALID_VALUE,
            "map.kind",
        ),
        (
            json!({ "width": 3, "height": 3 }),
            code::MISSING_FIELD,
            "map.kind",
        ),
        (
            json!({ "kind": "euclidean", "nodes": [] }),
            code::INVALID_VALUE,
            "map.nodes",
        ),
        (
            json!({ "kind": "euclidean", "nodes": [{ "id": 3, "x": 0, "y": 0 }] }),
            code::WRONG_TYPE,
            "map.nodes[0].id",
        ),
        (
            json!({ "kind": "graph", "nodes": [{ "id": "a", "x": 0, "y": 0 }] }),
            code::MISSING_FIELD,
            "map.edges",
        ),
        (
            json!({ "kind": "grid", "width": 5, "height": 5, "transfer_points": [] }),
            code::INVALID_VALUE,
            "map.transfer_points",
        ),
        (json!([]), code::WRONG_TYPE, "map"),
    ];
    for (map, want, path) in cases {
        let mut v = base();
        v["map"] = map;
        let e = errors(&v);
        assert_has(&e, want, path);
        if path != "map.transfer_points" {
            assert_eq!(
                e.errors.len(),
                1,
                "a broken map must not make every name unknown:\n{e}"
            );
        }
    }
    let mut v = base();
    v["map"] = json!({ "kind": "grid", "width": 5, "height": 0 });
    v["robots"][1]["start"] = json!("5,0");
    v["robots"][1]["end"] = json!("5,0");
    v["items"] =
        json!([{ "id": "m1", "pickup": "1,0", "dropoff": "4,0", "earliest": 0, "latest": 9 }]);
    let line = read_scenario(&v.to_string())
        .unwrap_or_else(|e| panic!("a grid of height 0 is a line:\n{e}"));
    assert_eq!(line.map.len(), 6);
}

#[test]
fn carried_items_are_checked() {
    let mut v = base();
    v["items"][0]["size"] = json!(2);
    v["robots"][0]["carrying"] = json!(["m1", "m9", 4]);
    v["robots"][1]["carrying"] = json!(["m1", "m2"]);
    let e = errors(&v);
    assert_eq!(
        pairs(&e),
        [
            (
                code::UNKNOWN_ITEM.to_string(),
                "robots[0].carrying[1]".to_string()
            ),
            (
                code::WRONG_TYPE.to_string(),
                "robots[0].carrying[2]".to_string()
            ),
            (
                code::CARRIED_TWICE.to_string(),
                "robots[1].carrying[0]".to_string()
            ),
        ]
    );
    let mut v = base();
    v["robots"][1]["carrying"] = json!(["m1", "m2"]);
    let e = errors(&v);
    assert_eq!(
        pairs(&e),
        [(
            code::OVER_CAPACITY.to_string(),
            "robots[1].carrying".to_string()
        )]
    );
}

#[test]
fn items_no_robot_can_carry() {
    let mut v = base();
    v["items"][1]["size"] = json!(3);
    let e = errors(&v);
    assert_eq!(
        pairs(&e),
        [(code::CANNOT_CARRY.to_string(), "items[1].size".to_string())]
    );
}

#[test]
fn garbage_never_panics() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let junk = [
        "", "{", "}", "[", "]", ",", ":", "\"", "null", "1e999", "-", "0", "\"0,0\"", "{}", "[]",
        "true",
    ];
    for name in EXAMPLES {
        let text = example(name);
        // Every truncation is invalid JSON (or a lone value) and must be rejected.
        let whole = text.trim_end().len();
        for cut in (0..whole).filter(|&i| text.is_char_boundary(i)) {
            assert!(read_scenario(&text[..cut]).is_err(), "{name} cut at {cut}");
            assert!(read_plan(&text[..cut]).is_err());
        }
        // Random edits: anything may come out, but never a panic.
        for _ in 0..400 {
            let mut t = text.clone();
            for _ in 0..rng.gen_range(1..4) {
                let mut at = rng.gen_range(0..t.len());
                while !t.is_char_boundary(at) {
                    at -= 1;
                }
                let end = (at + rng.gen_range(0..8)).min(t.len());
                let end = (end..=t.len())
                    .find(|&i| t.is_char_boundary(i))
                    .unwrap_or(t.len());
                t.replace_range(at..end, junk[rng.gen_range(0..junk.len())]);
            }
            let _ = read_scenario(&t);
            let _ = read_plan(&t);
        }
    }
    for _ in 0..2000 {
        let bytes: Vec<u8> = (0..rng.gen_range(0..64))
            .map(|_| b"{}[]\":,0123456789.-eE nultrasf\\"[rng.gen_range(0..31)])
            .collect();
        let t = String::from_utf8_lossy(&bytes);
        assert!(read_scenario(&t).is_err());
        let _ = read_plan(&t);
    }
    let deep = "[".repeat(100_000);
    assert!(read_scenario(&deep).is_err());
    // Every field of the base scenario replaced by each junk value.
    let v = base();
    for path in ["format", "map", "robots", "items", "params"] {
        for j in junk
            .iter()
            .filter_map(|j| serde_json::from_str::<Value>(j).ok())
        {
            let mut w = v.clone();
            w[path] = j.clone();
            let _ = read_scenario(&w.to_string());
            w = v.clone();
            w["robots"][0][path] = j.clone();
            w["items"][0]["pickup"] = j;
            let _ = read_scenario(&w.to_string());
        }
    }
}

fn entry(
    kind: ActionKindWire,
    item: Option<&str>,
    location: Option<&str>,
    time: f64,
) -> ActionEntry {
    ActionEntry {
        id: None,
        kind,
        item: item.map(str::to_string),
        partner: None,
        location: location.map(str::to_string),
        time,
        duration: 0.0,
        carried: false,
    }
}

#[test]
fn plans_and_histories_round_trip() {
    let plan = PlanFile {
        format: PLAN_FORMAT.to_string(),
        robots: vec![
            RobotPlan {
                id: "r1".into(),
                actions: vec![
                    entry(ActionKindWire::Start, None, Some("0,0"), 0.0),
                    entry(ActionKindWire::Retrieve, Some("m1"), Some("1,1"), 2.0),
                    entry(ActionKindWire::Visit, None, Some("2,1"), 3.0),
                    entry(ActionKindWire::Return, Some("m1"), Some("1,1"), 4.0),
                ],
                died_at: Some(4.5),
            },
            RobotPlan {
                id: "r2".into(),
                actions: vec![entry(ActionKindWire::End, None, None, 0.0)],
                died_at: None,
            },
        ],
        rejected: vec!["m3".into()],
        lost: vec!["m2".into()],
        cancelled: vec!["m1".into()],
        summary: Summary {
            cost: 4.0,
            distance: 4.0,
            rejected: 1,
            robots_used: 1,
            ..Summary::default()
        },
    };
    let text = write_plan(&plan);
    assert_eq!(
        read_plan(&text).unwrap_or_else(|e| panic!("{e}\n{text}")),
        plan
    );
    // Histories-only fields are left out of plain plans.
    let plain = PlanFile {
        lost: vec![],
        cancelled: vec![],
        ..plan.clone()
    };
    assert!(!write_plan(&plain).contains("\"lost\""));
}

#[test]
fn bad_plan_files_name_every_problem() {
    let v = json!({
        "format": "plan",
        "robots": [
            { "id": "r1", "actions": [
                { "kind": "start", "location": "0,0", "time": 0 },
                { "kind": "deliver", "location": "1,1", "time": 1 },
                { "kind": "transfer_send", "item": "m1", "location": "1,1" },
                { "kind": "teleport", "location": "1,1", "time": 1, "duration": -1 },
                { "kind": "end", "location": null, "time": 2 }
            ] },
            { "id": "r1", "actions": [] }
        ],
        "rejected": ["m2", 3],
        "summary": { "cost": 1, "distance": 1, "lateness": 0, "late_items": 0, "transfers": 0, "delivered": 0, "rejected": 0 }
    });
    let e = read_plan(&v.to_string()).unwrap_err();
    for (c, path) in [
        (code::WRONG_FORMAT, "format"),
        (code::MISSING_FIELD, "robots[0].actions[1].item"),
        (code::MISSING_FIELD, "robots[0].actions[2].partner"),
        (code::MISSING_FIELD, "robots[0].actions[2].time"),
        (code::INVALID_VALUE, "robots[0].actions[3].kind"),
        (code::INVALID_VALUE, "robots[0].actions[3].duration"),
        (code::DUPLICATE_ID, "robots[1].id"),
        (code::WRONG_TYPE, "rejected[1]"),
        (code::MISSING_FIELD, "summary.robots_used"),
    ] {
        assert_has(&e, c, path);
    }
    assert_eq!(e.errors.len(), 9, "{e}");
}

#[test]
fn plan_file_from_a_schedule() {
    let sc = read_scenario(&example("tiny-grid.json")).unwrap();
    let mut sched = Schedule::empty(&sc);
    let node = |n: &str| sc.map.node(n);
    // r1 picks up m1 and m2, hands m2 over to r2 (which delivers it on time) and delivers m1
    // (soft, latest 25) late at 30. r3 delivers the item it started with, on time.
    let (m1, m2, m6) = (0, 1, 5);
    let mut add =
        |robot: usize, kind: ActionKind, item: usize, loc: &str, partner: Option<usize>| {
            let mut a = sched.action(kind, Some(item), node(loc), Time(1.0));
            a.partner = partner;
            let plan = &mut sched.plans[robot];
            let at = plan.actions.len() - 1;
            plan.actions.insert(at, a);
        };
    add(0, ActionKind::Retrieve, m1, "1,2", None);
    add(0, ActionKind::Retrieve, m2, "8,9", None);
    add(0, ActionKind::TransferSend, m2, "5,5", Some(1));
    add(0, ActionKind::Deliver, m1, "9,8", None);
    add(1, ActionKind::TransferReceive, m2, "5,5", Some(0));
    add(1, ActionKind::Deliver, m2, "2,1", None);
    add(2, ActionKind::Deliver, m6, "7,6", None);
    let times: [&[f64]; 3] = [
        &[0.0, 3.0, 12.0, 18.0, 30.0, 40.0],
        &[0.0, 18.0, 26.0, 36.0],
        &[0.0, 0.0, 8.0, 16.0],
    ];
    for (plan, t) in sched.plans.iter_mut().zip(times) {
        assert_eq!(plan.actions.len(), t.len());
        plan.times = t.iter().map(|&x| Time(x)).collect();
        plan.dist = Dist(t[t.len() - 1]);
        plan.lateness = Time(if plan.robot == 0 { 5.0 } else { 0.0 });
        plan.cost = Cost(plan.dist.0 + 50.0 * plan.lateness.0);
    }
    sched.rejected.push(Rejection {
        item: 3,
        reason: "too late".into(),
    });
    let p = plan_file(&sc, &sched);
    assert_eq!(p.format, PLAN_FORMAT);
    assert_eq!(
        p.robots.iter().map(|r| r.id.as_str()).collect::<Vec<_>>(),
        ["r1", "r2", "r3"]
    );
    let r1 = &p.robots[0].actions;
    assert_eq!(r1[0].kind, ActionKindWire::Start);
    assert_eq!(r1[0].location.as_deref(), Some("0,0"));
    assert_eq!(r1[3].kind, ActionKindWire::TransferSend);
    assert_eq!(
        (r1[3].item.as_deref(), r1[3].partner.as_deref()),
        (Some("m2"), Some("r2"))
    );
    assert_eq!((r1[3].time, r1[3].duration), (18.0, 1.0));
    assert_eq!(
        (r1[4].kind, r1[4].location.as_deref()),
        (ActionKindWire::Deliver, Some("9,8"))
    );
    assert_eq!(r1[0].id, Some(sched.plans[0].actions[0].id));
    assert_eq!(
        p.robots[1].actions.last().unwrap().location,
        None,
        "r2 has no station"
    );
    assert!(p.robots[2].actions[1].carried);
    assert_eq!(p.rejected, ["m4"]);
    let s = &p.summary;
    assert_eq!(
        (s.cost, s.distance, s.lateness),
        (40.0 + 250.0 + 36.0 + 16.0, 92.0, 5.0)
    );
    assert_eq!(
        (
            s.late_items,
            s.transfers,
            s.delivered,
            s.rejected,
            s.robots_used
        ),
        (1, 1, 3, 1, 3)
    );
    let back = read_plan(&write_plan(&p)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(back, p);
}

/// The JSON blocks of docs/formats.md that are whole files read without error, and the printed
/// errors shown there are the ones the reader prints.
#[test]
fn documented_examples_read() {
    let doc = std::fs::read_to_string(format!(
        "{}/../../docs/formats.md",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let blocks = |lang: &str| -> Vec<String> {
        let fence = format!("```{lang}\n");
        doc.split(&fence)
            .skip(1)
            .map(|b| b.split("```").next().unwrap_or_default().to_string())
            .collect()
    };
    let (mut scenarios, mut plans) = (0, 0);
    for b in blocks("json") {
        if b.contains("\"baton-scenario/1\"") {
            read_scenario(&b).unwrap_or_else(|e| panic!("{e}\n{b}"));
            scenarios += 1;
        } else if b.contains("\"baton-plan/1\"") {
            read_plan(&b).unwrap_or_else(|e| panic!("{e}\n{b}"));
            plans += 1;
        }
    }
    assert_eq!((scenarios, plans), (1, 2));
    let mut v = base();
    v["robots"][0]["capacity"] = json!(0);
    v["items"][0]["pickup"] = json!("7,7");
    v["items"][1]["latest"] = json!(1);
    assert_eq!(format!("{}\n", errors(&v)), blocks("text")[0]);
}

#[test]
fn times_read_back_bit_for_bit() {
    let mut v = base();
    v["items"][0]["latest"] = json!(120.85407794480753);
    v["items"][0]["earliest"] = json!(0.1 + 0.2);
    let sc = read_scenario(&v.to_string()).unwrap();
    let again = read_scenario(&write_scenario(&sc)).unwrap();
    assert_eq!(
        again.items[0].latest.0.to_bits(),
        120.85407794480753f64.to_bits()
    );
    assert_eq!(
        again.items[0].earliest.0.to_bits(),
        (0.1f64 + 0.2).to_bits()
    );
}
