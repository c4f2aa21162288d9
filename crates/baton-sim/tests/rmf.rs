//! Open-RMF navigation graphs: the real office graph of Open-RMF's fleet adapter tests and a
//! hand-written two-level fixture (bench/data/rmf/), imported, planned, simulated and
//! re-checked by the independent checker; doors closed by name; malformed files.

use baton::auction::{solve, AuctionOptions};
use baton::check::{check, check_history};
use baton::format::plan::{ActionKindWire, PlanFile};
use baton::format::{plan_file, read_scenario, write_scenario};
use baton::map::PlaceKind;
use baton::model::Scenario;
use baton::units::Time;
use baton_sim::bench::code;
use baton_sim::faults::parse_faults;
use baton_sim::rmf::{import, import_default, lane_length, RmfOptions};
use baton_sim::sim::{simulate, SimConfig, SimOutcome};
use serde_json::{json, Value};

fn data(name: &str) -> String {
    let path = format!("{}/../../bench/data/rmf/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The imported scenario with these items (and only these robots, when given), through the
/// scenario format, so what `baton import` writes is what is tested.
fn with_items(sc: &Scenario, robots: Option<&[&str]>, items: Value) -> Scenario {
    let mut doc: Value = serde_json::from_str(&write_scenario(sc)).unwrap();
    doc["items"] = items;
    if let Some(keep) = robots {
        let list = doc["robots"].as_array_mut().unwrap();
        list.retain(|r| keep.contains(&r["id"].as_str().unwrap()));
    }
    read_scenario(&doc.to_string()).expect("imported scenario with items reads back")
}

fn item(id: &str, pickup: &str, dropoff: &str, latest: f64) -> Value {
    json!({ "id": id, "pickup": pickup, "dropoff": dropoff, "earliest": 0, "latest": latest })
}

fn node(sc: &Scenario, name: &str) -> u32 {
    sc.map
        .node(name)
        .unwrap_or_else(|| panic!("no node {name}"))
}

/// Simulates with these faults; the history must pass the checker.
fn run(sc: &Scenario, faults: &str) -> SimOutcome {
    let cfg = SimConfig {
        faults: parse_faults(faults, sc).expect("faults"),
        report_interval: Time(0.5),
        ..SimConfig::default()
    };
    let out = simulate(sc, &cfg);
    assert!(!out.timed_out, "the simulation did not finish");
    let report = check_history(sc, &out.history);
    assert!(report.violations.is_empty(), "{:#?}", report.violations);
    out
}

fn deliver_time(h: &PlanFile, item: &str) -> Option<f64> {
    h.robots.iter().flat_map(|r| &r.actions).find_map(|a| {
        (a.kind == ActionKindWire::Deliver && a.item.as_deref() == Some(item)).then_some(a.time)
    })
}

#[test]
fn office_graph_keeps_names_lanes_doors_places_and_robots() {
    let sc = import_default(&data("office_nav.yaml")).expect("the office graph imports");
    assert_eq!(sc.map.len(), 24);
    let edges = sc.map.graph_edges().unwrap();
    // 54 lanes, every one with its opposite: 27 undirected edges.
    assert_eq!(edges.len(), 27);
    assert!(edges.iter().all(|e| !e.directed));
    // Unnamed vertices are v{index}; named ones keep their names and coordinates.
    assert_eq!(sc.map.name(0), "v0");
    let pantry = node(&sc, "pantry");
    assert_eq!(
        sc.map.coords(pantry),
        (16.84633487483844, -5.404067193990636)
    );
    // pantry is vertex 6, joined to vertex 4 only: the edge is the straight line.
    let v4 = node(&sc, "v4");
    let straight = lane_length(sc.map.coords(v4), sc.map.coords(pantry));
    assert!((sc.map.dist(pantry, v4).0 - straight).abs() < 1e-12);
    let layout = sc.map.layout().expect("a layout");
    let hw = layout.door("hardware_door").expect("hardware_door");
    let names: Vec<_> = hw
        .iter()
        .map(|&(a, b)| (sc.map.name(a), sc.map.name(b)))
        .collect();
    assert_eq!(names, [("v9".to_string(), "hardware_1".to_string())]);
    assert!(layout.door("coe_door").is_some());
    let place = |n: &str| {
        layout
            .places
            .iter()
            .find(|p| p.name == n)
            .map(|p| (sc.map.name(p.node), p.kind))
    };
    assert_eq!(
        place("coke_dispenser"),
        Some(("pantry".into(), PlaceKind::Workcell))
    );
    assert_eq!(
        place("coke_ingestor"),
        Some(("hardware_2".into(), PlaceKind::Workcell))
    );
    assert_eq!(
        place("magni1_charger").map(|p| p.1),
        Some(PlaceKind::Charger)
    );
    let robots: Vec<_> = sc
        .robots
        .iter()
        .map(|r| (r.id.as_str(), sc.map.name(r.start)))
        .collect();
    assert_eq!(
        robots,
        [
            ("magni1", "magni1_charger".into()),
            ("magni2", "magni2_charger".into())
        ]
    );
    // No holding points: hand-overs anywhere. One level, one zone of all its nodes.
    assert!(sc.transfer_points.is_none());
    assert_eq!(layout.zones.len(), 1);
    assert_eq!(layout.zones[0].nodes.len(), 24);
    // The written file reads back to the same map.
    let back = read_scenario(&write_scenario(&sc)).unwrap();
    assert_eq!(back.map.graph_edges(), sc.map.graph_edges());
    assert_eq!(back.map.layout(), sc.map.layout());
}

#[test]
fn office_delivery_from_pantry_to_hardware_2_plans_and_simulates() {
    let base = import_default(&data("office_nav.yaml")).unwrap();
    let sc = with_items(
        &base,
        None,
        json!([item("coke", "pantry", "hardware_2", 600.0)]),
    );
    let (sched, _) = solve(&sc, AuctionOptions::default());
    let plan = plan_file(&sc, &sched);
    let report = check(&sc, &plan);
    assert!(report.violations.is_empty(), "{:#?}", report.violations);
    assert_eq!(plan.summary.delivered, 1);
    // The route from pantry to hardware_2 passes the hardware door.
    let (p, h) = (node(&sc, "pantry"), node(&sc, "hardware_2"));
    let route: Vec<String> = sc
        .map
        .path(p, h)
        .into_iter()
        .map(|n| sc.map.name(n))
        .collect();
    assert!(
        route.windows(2).any(|w| w == ["v9", "hardware_1"]),
        "{route:?}"
    );

    let out = run(&sc, "{}");
    assert_eq!(out.history.summary.delivered, 1);
    let t = deliver_time(&out.history, "coke").unwrap();
    assert!(
        t >= sc.map.dist(p, h).0 / 0.5,
        "delivered at {t}, before it could get there"
    );
}

#[test]
fn closing_the_hardware_door_by_name_re_plans_without_the_rooms_behind_it() {
    let base = import_default(&data("office_nav.yaml")).unwrap();
    let items = json!([
        item("coke", "pantry", "hardware_2", 600.0),
        item("snack", "pantry", "lounge", 600.0)
    ]);
    let sc = with_items(&base, None, items);
    let open = run(&sc, "{}");
    assert_eq!(open.history.summary.delivered, 2);
    // hardware_2 lies behind the door and no way leads round it: once the door is shut the
    // planner drops that delivery (rejected, in the history) and keeps the other.
    let shut = run(
        &sc,
        r#"{ "doors": [{ "door": "hardware_door", "at": 1 }] }"#,
    );
    assert_eq!(shut.history.rejected, ["coke"]);
    assert!(deliver_time(&shut.history, "snack").is_some());
    let behind = ["hardware_1", "hardware_2"];
    for a in shut.history.robots.iter().flat_map(|r| &r.actions) {
        let at = a.location.as_deref().unwrap_or("");
        assert!(
            a.time <= 1.0 || !behind.contains(&at),
            "a robot at {at} at {} behind the shut door",
            a.time
        );
    }
    // A door no route passes changes nothing.
    let coe = run(&sc, r#"{ "doors": [{ "door": "coe_door", "at": 1 }] }"#);
    assert_eq!(
        deliver_time(&coe.history, "coke"),
        deliver_time(&open.history, "coke")
    );
    let err = parse_faults(r#"{ "doors": [{ "door": "front_door", "at": 1 }] }"#, &sc).unwrap_err();
    assert!(
        err.0.contains("doors[0].door") && err.0.contains("front_door"),
        "{err}"
    );
}

fn two_levels() -> Scenario {
    import_default(&data("two_levels.yaml")).expect("the fixture imports")
}

#[test]
fn two_levels_have_a_lift_lobbies_zones_and_three_robots() {
    let sc = two_levels();
    let layout = sc.map.layout().unwrap();
    let level = |n: &str| {
        layout
            .levels
            .iter()
            .position(|l| l.nodes.contains(&node(&sc, n)))
    };
    assert_eq!((level("mailroom_1"), level("office_2")), (Some(0), Some(1)));
    let lift = &layout.lifts[0];
    assert_eq!(lift.id, "LIFT_A");
    assert_eq!(lift.stops, [node(&sc, "lift_a_1"), node(&sc, "lift_a_2")]);
    // One floor: 20 s boarding + 5 s, at the reference speed 0.5 m/s.
    let (a1, a2) = (node(&sc, "lift_a_1"), node(&sc, "lift_a_2"));
    assert_eq!(sc.map.dist(a1, a2).0, 12.5);
    // Zones per level for floor-bound robots: the lobbies are in them, the lift cabins not.
    let zone = |z: &str, n: &str| layout.zone(z).unwrap().nodes.contains(&node(&sc, n));
    assert!(zone("L1", "lobby_1") && zone("L2", "lobby_2") && zone("L1", "mailroom_1"));
    assert!(!zone("L1", "lift_a_1") && !zone("L2", "lift_a_2") && !zone("L1", "office_2"));
    let tp: Vec<String> = sc
        .transfer_points
        .clone()
        .unwrap()
        .into_iter()
        .map(|n| sc.map.name(n))
        .collect();
    assert_eq!(tp, ["lobby_1", "lobby_2"]);
    let ids: Vec<&str> = sc.robots.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(ids, ["floor1_bot", "lift_bot", "floor2_bot"]);
    // One level alone: no lift, no other floor.
    let one = import(
        &data("two_levels.yaml"),
        &RmfOptions {
            level: Some("L2".into()),
            ..RmfOptions::default()
        },
    )
    .unwrap();
    assert_eq!(one.map.len(), 5);
    assert!(one.map.layout().unwrap().lifts.is_empty());
}

#[test]
fn a_lift_robot_delivers_across_floors() {
    let base = two_levels();
    let sc = with_items(
        &base,
        Some(&["lift_bot"]),
        json!([item("parcel", "mailroom_1", "office_2", 900.0)]),
    );
    let (m, o) = (node(&sc, "mailroom_1"), node(&sc, "office_2"));
    let route: Vec<String> = sc
        .map
        .path(m, o)
        .into_iter()
        .map(|n| sc.map.name(n))
        .collect();
    assert_eq!(
        route,
        [
            "mailroom_1",
            "v1",
            "lobby_1",
            "lift_a_1",
            "lift_a_2",
            "lobby_2",
            "v10",
            "office_2"
        ]
    );
    // 5 + 3 + 2 m, the ride (12.5 m at 0.5 m/s: 25 s), 2 + 5 + 3 m.
    assert_eq!(sc.map.dist(m, o).0, 32.5);
    let (sched, _) = solve(&sc, AuctionOptions::default());
    let plan = plan_file(&sc, &sched);
    let report = check(&sc, &plan);
    assert!(report.violations.is_empty(), "{:#?}", report.violations);
    assert_eq!(plan.summary.delivered, 1);
    let out = run(&sc, "{}");
    assert_eq!(out.history.summary.delivered, 1);
    // From park_1 to the mail room (3 + 3 + 5 m) and on to office_2, at 0.5 m/s.
    let t = deliver_time(&out.history, "parcel").unwrap();
    assert!(t >= (11.0 + 32.5) / 0.5 - 1e-9, "delivered at {t}");
}

#[test]
fn floor_bound_robots_hand_over_at_the_lift_lobbies_through_a_lift_shuttle() {
    // The lift robot bound to the lift and its lobbies (a shuttle: it never enters a floor), so
    // a parcel from the L1 mail room to the L2 office needs both floor-bound robots: floor1_bot
    // hands it to lift_bot at lobby_1, lift_bot rides up and hands it to floor2_bot at lobby_2.
    let base = two_levels();
    let mut doc: Value = serde_json::from_str(&write_scenario(&base)).unwrap();
    doc["items"] = json!([item("parcel", "mailroom_1", "office_2", 900.0)]);
    for r in doc["robots"].as_array_mut().unwrap() {
        // The importer binds no robot (Open-RMF robots may ride lifts): bind them here.
        if r["id"] == "floor1_bot" {
            r["zone"] = json!("L1");
        }
        if r["id"] == "floor2_bot" {
            r["zone"] = json!("L2");
        }
        if r["id"] == "lift_bot" {
            r["zone"] = json!(["lobby_1", "lift_a_1", "lift_a_2", "lobby_2"]);
            r["start"] = json!("lobby_1");
            r.as_object_mut().unwrap().remove("end");
        }
    }
    let sc = read_scenario(&doc.to_string()).expect("the shuttle scenario reads");
    let (sched, _) = solve(&sc, AuctionOptions::default());
    let plan = plan_file(&sc, &sched);
    let report = check(&sc, &plan);
    assert!(report.violations.is_empty(), "{:#?}", report.violations);
    assert_eq!(plan.summary.delivered, 1, "{:?}", sched.rejected);
    let sends: Vec<(String, String, String)> = plan
        .robots
        .iter()
        .flat_map(|r| r.actions.iter().map(move |a| (r, a)))
        .filter(|(_, a)| a.kind == ActionKindWire::TransferSend)
        .map(|(r, a)| {
            let to = a.partner.clone().unwrap_or_default();
            (r.id.clone(), to, a.location.clone().unwrap_or_default())
        })
        .collect();
    assert_eq!(
        sends,
        [
            (
                "floor1_bot".to_string(),
                "lift_bot".to_string(),
                "lobby_1".to_string()
            ),
            ("lift_bot".into(), "floor2_bot".into(), "lobby_2".into())
        ]
    );
    // Executed by the simulator too, and delivered by floor2_bot.
    let out = run(&sc, "{}");
    assert_eq!(out.history.summary.delivered, 1);
    let by = out.history.robots.iter().find(|r| {
        r.actions
            .iter()
            .any(|a| a.kind == ActionKindWire::Deliver && a.item.as_deref() == Some("parcel"))
    });
    assert_eq!(by.map(|r| r.id.as_str()), Some("floor2_bot"));
}

#[test]
fn closing_the_mail_door_re_plans_the_long_way_round() {
    let base = two_levels();
    let sc = with_items(
        &base,
        Some(&["floor1_bot"]),
        json!([item("letter", "mailroom_1", "lobby_1", 900.0)]),
    );
    let open = run(&sc, "{}");
    let shut = run(&sc, r#"{ "doors": [{ "door": "mail_door", "at": 0.5 }] }"#);
    assert_eq!(shut.history.summary.delivered, 1);
    let pick = |h: &PlanFile| {
        h.robots[0]
            .actions
            .iter()
            .find(|a| a.kind == ActionKindWire::Retrieve)
            .map(|a| a.time)
    };
    // At 0.5 m/s. Open: charger → v1 → mail room, 4 + 5 m: 18 s; on to the lobby, 5 + 3 m:
    // 34 s. Shut while the robot is on its first edge: round through the store, 4 + 6 + 5 + 6 m:
    // 42 s; and back, 6 + 5 + 6 + 3 m more: 82 s.
    assert_eq!(
        (pick(&open.history), deliver_time(&open.history, "letter")),
        (Some(18.0), Some(34.0))
    );
    assert_eq!(
        (pick(&shut.history), deliver_time(&shut.history, "letter")),
        (Some(42.0), Some(82.0))
    );
}

fn problems(text: &str) -> Vec<(usize, &'static str)> {
    let e = import_default(text).expect_err("a malformed file");
    e.problems.iter().map(|p| (p.line, p.code)).collect()
}

#[test]
fn malformed_files_list_every_problem_with_line_path_and_hint() {
    let text = "levels:\n  L1:\n    vertices:\n    - [0, 0, {name: a}]\n    - [x, 1, {name: a}]\n    - [2, 2, {is_charger: maybe}]\n    lanes:\n    - [0, 7, {}]\n    - [1, 1, {}]\n    - {from: 0}\n";
    let got = problems(text);
    assert_eq!(
        got,
        [
            (5, code::NOT_A_NUMBER),
            (6, code::WRONG_TYPE),
            (8, code::UNKNOWN_TASK),
            (9, code::INVALID_VALUE),
            (10, code::WRONG_TYPE),
        ]
    );
    let e = import_default(text).unwrap_err();
    let shown = e.to_string();
    assert!(
        shown.contains("line 5: [not_a_number] levels.L1.vertices[1][0]"),
        "{shown}"
    );
    assert!(shown.contains("hint:"), "{shown}");
    // Duplicate names are found once every vertex reads.
    let text = "levels:\n  L1:\n    vertices:\n    - [0, 0, {name: a}]\n    - [1, 1, {name: a}]\n";
    assert_eq!(problems(text), [(5, code::DUPLICATE_ID)]);
    assert_eq!(problems("levels: [1, 2\n").len(), 1);
    assert_eq!(problems("levels: [1, 2\n")[0].1, code::NOT_YAML);
    assert_eq!(problems("building_name: x\n"), [(1, code::MISSING_FIELD)]);
    assert_eq!(problems(""), [(0, code::BAD_HEADER)]);
    let lift = "lifts: {}\nlevels:\n  L1:\n    vertices:\n    - [0, 0, {name: a, lift: B}]\n";
    assert_eq!(problems(lift), [(5, code::UNKNOWN_TASK)]);
}
