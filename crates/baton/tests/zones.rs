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
    let e = errors(&corridor(robots.clone(), items));
    assert_has(&e, code::UNREACHABLE, "robots[0].end");
    assert_has(&e, code::UNREACHABLE, "items[0].dropoff");
    assert!(
        e.find(code::UNREACHABLE, "items[1].dropoff").is_none(),
        "{e}"
    );
}

mod common;

use baton::auction::{solve, AuctionOptions};
use baton::model::Scenario;
use baton::schedule::{ActionKind, Schedule};
use common::{assert_valid, no_transfers};

fn scenario(v: &Value) -> Scenario {
    read_scenario(&v.to_string()).unwrap_or_else(|e| panic!("{e}"))
}

/// Every action of every zoned robot's plan lies in its zone.
fn assert_in_zones(sc: &Scenario, sched: &Schedule) {
    for (r, p) in sched.plans.iter().enumerate() {
        for a in &p.actions {
            assert!(
                sc.may_visit(r, a.loc),
                "robot {} acts at {:?} outside its zone",
                sc.robots[r].id,
                a.loc.map(|n| sc.map.name(n))
            );
        }
    }
}

fn two_zone_fleet(windows: &str, latest: f64) -> Value {
    let robots = json!([
        { "id": "w", "start": "a", "capacity": 1, "speed": 1, "zone": "west" },
        { "id": "e", "start": "f", "capacity": 1, "speed": 1, "zone": "east" }
    ]);
    let items = json!([
        { "id": "m", "pickup": "b", "dropoff": "e", "earliest": 0, "latest": latest, "windows": windows }
    ]);
    corridor(robots, items)
}

#[test]
fn a_cross_zone_item_is_handed_over_at_a_shared_node() {
    for windows in ["hard", "soft"] {
        let sc = scenario(&two_zone_fleet(windows, 50.0));
        let (sched, _) = solve(&sc, AuctionOptions::default());
        assert!(sched.rejected.is_empty(), "{windows}: {:?}", sched.rejected);
        assert_valid(&sc, &sched);
        assert_in_zones(&sc, &sched);
        let handovers: Vec<_> = sched
            .plans
            .iter()
            .flat_map(|p| &p.actions)
            .filter(|a| a.kind == ActionKind::TransferSend)
            .collect();
        assert_eq!(handovers.len(), 1, "{windows}");
        let at = sc.map.name(handovers[0].loc.unwrap());
        assert!(at == "c" || at == "d", "{windows}: handed over at {at}");
        // Without transfers nobody may carry it: rejected (hard) — a soft one is refused by the
        // reader only when no chain of zones joins its ends, which is not the case here.
        if windows == "hard" {
            let (plain, _) = solve(&sc, no_transfers());
            assert_eq!(plain.rejected.len(), 1);
        }
    }
}

#[test]
fn a_hard_window_no_hand_over_can_make_names_the_zones() {
    // w reaches b at 1 and d at 3, e reaches d at 2: handed over at d at 3, delivered at e at
    // 4 (at c: met at 3, delivered at 5).
    let sc = scenario(&two_zone_fleet("hard", 3.5));
    let (sched, _) = solve(&sc, AuctionOptions::default());
    assert_eq!(sched.rejected.len(), 1);
    let why = &sched.rejected[0].reason;
    assert!(
        why.contains("zone \"west\"") && why.contains("zone \"east\""),
        "{why}"
    );
    assert!(why.contains("could not be bridged in time"), "{why}");
    assert!(why.contains("4.000"), "{why}");
    // Zones that share no node at all cannot be bridged.
    let robots = json!([
        { "id": "w", "start": "a", "capacity": 1, "speed": 1, "zone": ["a", "b"] },
        { "id": "e", "start": "f", "capacity": 1, "speed": 1, "zone": ["e", "f"] }
    ]);
    let items = json!([
        { "id": "m", "pickup": "b", "dropoff": "e", "earliest": 0, "latest": 100, "windows": "hard" }
    ]);
    let sc = scenario(&corridor(robots, items));
    let (sched, _) = solve(&sc, AuctionOptions::default());
    let why = &sched.rejected[0].reason;
    assert!(why.contains("no hand-over can bridge them"), "{why}");
}

#[test]
fn a_zoned_robot_drives_round_inside_its_zone() {
    // A ring a-b-c-d-a where the short way a→c (via b) leaves r's zone {a, d, c}: r must go
    // round by d, so its distance is 2 + 3 = 5 rather than 2.
    let v = json!({
        "format": "baton-scenario/1",
        "map": {
            "kind": "graph",
            "nodes": [
                { "id": "a", "x": 0, "y": 0 }, { "id": "b", "x": 1, "y": 0 },
                { "id": "c", "x": 1, "y": 1 }, { "id": "d", "x": 0, "y": 1 }
            ],
            "edges": [
                { "from": "a", "to": "b", "length": 1 }, { "from": "b", "to": "c", "length": 1 },
                { "from": "c", "to": "d", "length": 3 }, { "from": "d", "to": "a", "length": 2 }
            ]
        },
        "robots": [{ "id": "r", "start": "a", "end": "a", "capacity": 1, "speed": 1, "zone": ["a", "c", "d"] }],
        "items": [{ "id": "m", "pickup": "a", "dropoff": "c", "earliest": 0, "latest": 100 }]
    });
    let sc = scenario(&v);
    let (sched, _) = solve(&sc, AuctionOptions::default());
    let rep = assert_valid(&sc, &sched);
    assert_in_zones(&sc, &sched);
    // There and back inside the zone: 5 + 5, and the file's totals measure it so too (not
    // 2 + 2 on the map).
    assert_eq!(sched.plans[0].dist.0, 10.0);
    let file = baton::format::plan_file(&sc, &sched);
    let totals = baton::format::summary::summarize(&sc, &file);
    assert_eq!(totals.distance, 10.0);
    assert!(rep.is_valid());
}

#[test]
fn the_checker_rejects_a_plan_that_leaves_a_zone() {
    use baton::check::{check, Rule};
    use baton::format::{plan_file, ActionKindWire};
    let sc = scenario(&two_zone_fleet("soft", 50.0));
    let (sched, _) = solve(&sc, AuctionOptions::default());
    let good = plan_file(&sc, &sched);
    assert!(check(&sc, &good).is_valid());
    // Move the hand-over to "e", outside w's zone, both halves (so only the zone is wrong…
    // and the travel times, which now read w's zone distances: "e" is unreachable for w).
    let mut bad = good.clone();
    for rp in &mut bad.robots {
        for a in &mut rp.actions {
            if matches!(
                a.kind,
                ActionKindWire::TransferSend | ActionKindWire::TransferReceive
            ) {
                a.location = Some("e".into());
            }
        }
    }
    let rep = check(&sc, &bad);
    let zone: Vec<_> = rep.of_rule(Rule::Zone).collect();
    assert_eq!(zone.len(), 1, "{rep}");
    assert_eq!(zone[0].robot.as_deref(), Some("w"));
    assert!(
        zone[0]
            .message
            .contains("outside the robot's zone \"west\""),
        "{rep}"
    );
    // The same plan is fine for the scenario without zones but for its (now wrong) summary.
    let mut free = sc.clone();
    for r in &mut free.robots {
        r.zone = None;
    }
    assert_eq!(check(&free, &bad).of_rule(Rule::Zone).count(), 0);
}

#[test]
fn the_checker_rejects_a_leg_the_zone_cannot_drive() {
    use baton::check::{check, Rule};
    use baton::format::plan_file;
    // w's zone is {a, b, d}: d is in it but no zone edge reaches it from b (c is missing).
    let robots = json!([
        { "id": "w", "start": "a", "capacity": 1, "speed": 1, "zone": ["a", "b", "d"] },
        { "id": "x", "start": "a", "capacity": 1, "speed": 1 }
    ]);
    let items = json!([
        { "id": "m", "pickup": "b", "dropoff": "d", "earliest": 0, "latest": 50 }
    ]);
    let sc = scenario(&corridor(robots, items));
    let (sched, _) = solve(&sc, AuctionOptions::default());
    assert_in_zones(&sc, &sched);
    let good = plan_file(&sc, &sched);
    assert!(check(&sc, &good).is_valid());
    // The unzoned robot x carries it; give its plan to w instead.
    let mut bad = good.clone();
    let (wi, xi) = (
        bad.robots.iter().position(|p| p.id == "w").unwrap(),
        bad.robots.iter().position(|p| p.id == "x").unwrap(),
    );
    assert!(bad.robots[xi].actions.len() > 2, "x serves the item");
    bad.robots[wi].actions = bad.robots[xi].actions.clone();
    bad.robots[xi].actions = good.robots[wi].actions.clone();
    let rep = check(&sc, &bad);
    let zone: Vec<_> = rep.of_rule(Rule::Zone).collect();
    assert_eq!(zone.len(), 1, "{rep}");
    assert!(zone[0].message.contains("no path inside"), "{rep}");
}

/// The corridor with three robots in a row of zones: `w` on a..c, `m` on c..d, `e` on d..f.
/// No two of w and e share a node, so an item from a to f needs w → m → e.
fn three_zone_fleet(windows: &str, latest: f64) -> Value {
    let robots = json!([
        { "id": "w", "start": "a", "capacity": 1, "speed": 1, "zone": ["a", "b", "c"] },
        { "id": "m", "start": "d", "capacity": 1, "speed": 1, "zone": ["c", "d"] },
        { "id": "e", "start": "f", "capacity": 1, "speed": 1, "zone": ["d", "e", "f"] }
    ]);
    let items = json!([
        { "id": "x", "pickup": "a", "dropoff": "f", "earliest": 0, "latest": latest, "windows": windows }
    ]);
    corridor(robots, items)
}

#[test]
fn an_item_across_three_zones_goes_through_a_chain_of_two_hand_overs() {
    for windows in ["hard", "soft"] {
        let sc = scenario(&three_zone_fleet(windows, 50.0));
        let (sched, _) = solve(&sc, AuctionOptions::default());
        assert!(sched.rejected.is_empty(), "{windows}: {:?}", sched.rejected);
        assert_valid(&sc, &sched);
        assert_in_zones(&sc, &sched);
        // w hands to m at c, m to e at d; e delivers.
        let sends: Vec<(String, String)> = sched
            .plans
            .iter()
            .flat_map(|p| p.actions.iter().map(move |a| (p.robot, a)))
            .filter(|(_, a)| a.kind == ActionKind::TransferSend)
            .map(|(r, a)| (sc.robots[r].id.clone(), sc.map.name(a.loc.unwrap())))
            .collect();
        assert_eq!(
            sends,
            [("w".to_string(), "c".to_string()), ("m".into(), "d".into())],
            "{windows}"
        );
        let deliverer = sched
            .plans
            .iter()
            .find(|p| p.actions.iter().any(|a| a.kind == ActionKind::Deliver))
            .map(|p| sc.robots[p.robot].id.as_str());
        assert_eq!(deliverer, Some("e"), "{windows}");
        // a → c (2), c → d (m is there: 1), d → f (2) plus the waits: delivered at 5.
        let e = &sched.plans[2];
        let k = e
            .actions
            .iter()
            .position(|a| a.kind == ActionKind::Deliver)
            .unwrap();
        assert_eq!(e.times[k].0, 5.0, "{windows}");
    }
}

#[test]
fn a_chain_that_cannot_make_a_hard_deadline_is_rejected_with_the_zones_named() {
    // Delivered at 5 at the earliest, due by 4.
    let sc = scenario(&three_zone_fleet("hard", 4.0));
    let (sched, _) = solve(&sc, AuctionOptions::default());
    assert_eq!(sched.rejected.len(), 1, "{:?}", sched.rejected);
    assert_valid(&sc, &sched);
    let why = &sched.rejected[0].reason;
    assert!(why.contains("no chain of hand-overs"), "{why}");
    assert!(why.contains("\"a\"") && why.contains("\"f\""), "{why}");
}

#[test]
fn an_online_request_across_three_zones_is_accepted_through_a_chain() {
    let mut v = three_zone_fleet("soft", 50.0);
    let item = scenario(&v).items.remove(0);
    v["items"] = json!([]);
    let mut planner = baton::online::Planner::new(
        scenario(&v),
        baton::online::PlannerConfig::default(),
        baton::units::Time::ZERO,
    );
    let d = planner.request(item).expect("a valid request");
    assert!(d.accepted, "{d:?}");
    assert_eq!(d.robots, [0, 1, 2], "w, then m, then e");
    let sched = planner.schedule();
    assert_valid(planner.scenario(), sched);
    assert_in_zones(planner.scenario(), sched);
}

#[test]
fn without_transfers_a_soft_cross_zone_item_may_be_rejected_and_nothing_else() {
    use baton::check::{check, check_with, CheckOptions, Rule};
    use baton::format::plan_file;
    let off = CheckOptions {
        transfers: false,
        ..CheckOptions::default()
    };
    // b → e: no single robot's zone holds both ends; w and e share c and d.
    let sc = scenario(&two_zone_fleet("soft", 50.0));
    let (plain, _) = solve(&sc, no_transfers());
    assert_eq!(
        plain.rejected.len(),
        1,
        "the planner refuses it without transfers"
    );
    let plan = plan_file(&sc, &plain);
    assert!(
        check_with(&sc, &plan, off).is_valid(),
        "{}",
        check_with(&sc, &plan, off)
    );
    // Checked as a plan that could have used transfers, the rejection is the planner's fault.
    let rep = check(&sc, &plan);
    assert_eq!(rep.of_rule(Rule::Accounting).count(), 1, "{rep}");
    // A plan with a hand-over is not a plan without transfers.
    let (with, _) = solve(&sc, AuctionOptions::default());
    let rep = check_with(&sc, &plan_file(&sc, &with), off);
    assert_eq!(rep.of_rule(Rule::TransferMatch).count(), 2, "{rep}");
    // An item the west robot serves alone (b → c) may not be rejected, even without transfers:
    // drop its actions and list it as rejected.
    let robots = json!([
        { "id": "w", "start": "a", "capacity": 1, "speed": 1, "zone": "west" },
        { "id": "e", "start": "f", "capacity": 1, "speed": 1, "zone": "east" }
    ]);
    let items = json!([
        { "id": "m", "pickup": "b", "dropoff": "c", "earliest": 0, "latest": 50, "windows": "soft" }
    ]);
    let sc = scenario(&corridor(robots, items));
    let (sched, _) = solve(&sc, no_transfers());
    let mut bad = plan_file(&sc, &sched);
    for rp in &mut bad.robots {
        rp.actions.retain(|a| a.item.is_none());
    }
    bad.rejected.push("m".into());
    let rep = check_with(&sc, &bad, off);
    let acc: Vec<_> = rep.of_rule(Rule::Accounting).collect();
    assert_eq!(acc.len(), 1, "{rep}");
    assert!(acc[0].message.contains("without transfers"), "{rep}");
}

#[test]
fn an_item_no_chain_of_zones_can_carry_may_be_rejected_by_any_plan() {
    use baton::check::check;
    use baton::format::plan_file;
    // Built in memory (the reader refuses it): w's zone {a, b}, e's {e, f}, a soft item b → e.
    let robots = json!([
        { "id": "w", "start": "a", "capacity": 1, "speed": 1, "zone": "west" },
        { "id": "e", "start": "f", "capacity": 1, "speed": 1, "zone": "east" }
    ]);
    let mut sc = scenario(&corridor(robots, json!([])));
    let west = baton::map::ZoneMap::new(sc.map.clone(), None, vec![0, 1]);
    let east = baton::map::ZoneMap::new(sc.map.clone(), None, vec![4, 5]);
    sc.robots[0].zone = Some(std::sync::Arc::new(west));
    sc.robots[1].zone = Some(std::sync::Arc::new(east));
    sc.items.push(baton::model::Item::new(
        "m",
        1,
        4,
        baton::units::Time(0.0),
        baton::units::Time(50.0),
    ));
    let (sched, _) = solve(&sc, AuctionOptions::default());
    assert_eq!(sched.rejected.len(), 1);
    let rep = check(&sc, &plan_file(&sc, &sched));
    assert!(rep.is_valid(), "{rep}");
}
