//! Baton as the master control of virtual AGVs written by others (`vda-5050-lib` 1.4.0) over a
//! real Mosquitto broker: requests posted over the REST API are delivered, hand-overs
//! included; a killed AGV is declared dead and its work re-planned; every message Baton
//! publishes validates against the official schemas; the executed history passes the
//! independent checker.

mod common;

use common::{agv, baton, instants_to, orders_to, status, Mosquitto};
use serde_json::{json, Value};
use std::time::Duration;

/// Server seconds per wall second, and the AGVs' `timeLapse` (the same: their clocks agree).
const LAPSE: f64 = 10.0;

/// A 10 × 10 grid of 1 m blocks: A drives row 5 west to east, B column 5 south to north (their
/// routes cross at 5,5), C and D wait in two corners.
const MAP: &str = r#"{"kind": "grid", "width": 10, "height": 10, "block": 1}"#;

fn fleet(robots: &[(&str, &str, &str)]) -> Value {
    let params = json!({"windows": "soft", "k_late": 50, "distance_cost": 1, "transfer_cost": 4,
        "robot_fixed_cost": 0, "retrieve_duration": 2, "deliver_duration": 2, "transfer_duration": 4});
    // The library's pick and drop take 1 s to initialise plus `duration`, at its time lapse.
    let p = json!([{"key": "stationType", "value": "floor"}, {"key": "loadType", "value": "EPAL"},
                   {"key": "duration", "value": 1}]);
    let robots: Vec<Value> = robots
        .iter()
        .map(|(id, start, end)| {
            json!({"id": id, "start": start, "end": end, "capacity": 1, "speed": 1, "budget": 100,
                   "vda5050": {"serialNumber": id, "pick": p, "drop": p}})
        })
        .collect();
    json!({"vda5050": {"mapId": "test", "manufacturer": "baton-test"}, "params": params, "robots": robots})
}

fn xy(node: &str) -> (f64, f64) {
    let (x, y) = node.split_once(',').unwrap();
    (x.parse().unwrap(), y.parse().unwrap())
}

/// The requests: the first is picked up on A's row and dropped on B's column, so the planner
/// hands it over at 5,5 (as in the server's own hand-over test); the rest spread over the grid.
const REQUESTS: [(&str, &str); 12] = [
    ("2,5", "5,8"),
    ("1,1", "1,8"),
    ("8,8", "8,2"),
    ("9,0", "0,9"),
    ("3,3", "6,6"),
    ("0,7", "7,0"),
    ("4,9", "4,1"),
    ("9,9", "2,2"),
    ("6,1", "9,4"),
    ("2,0", "2,9"),
    ("7,7", "0,3"),
    ("5,2", "8,9"),
];

/// The requests once each is delivered or lost.
async fn delivered(b: &common::Baton, ids: &[String], secs: f64) -> Vec<Value> {
    common::requests_settled(b, ids, secs, &["delivered", "lost"]).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn four_agvs_deliver_twelve_requests_with_a_hand_over_and_survive_a_killed_agv() {
    let broker = Mosquitto::start();
    let seen = common::observe(&broker).await;
    let robots = [
        ("A", "0,5", "10,5"),
        ("B", "5,0", "5,10"),
        ("C", "0,0", "0,0"),
        ("D", "10,10", "10,10"),
    ];
    let mut agvs = Vec::new();
    for (id, start, _) in robots {
        let (x, y) = xy(start);
        agvs.push(agv(&broker, id, x, y, start, 1.0, LAPSE));
    }
    let b = baton(MAP, &fleet(&robots), LAPSE, &broker).await;
    let mut ids = Vec::new();
    for (i, (p, d)) in REQUESTS.iter().enumerate() {
        let (code, r) = b
            .post(
                "/api/v1/requests",
                json!({"pickup": p, "dropoff": d, "window": "soft"}),
            )
            .await;
        assert_eq!(code, 201, "{r}");
        assert_eq!(r["accepted"], true, "{r}");
        if i == 0 {
            assert_eq!(
                r["robots"],
                json!(["A", "B"]),
                "a hand-over is planned: {r}"
            );
        }
        ids.push(r["id"].as_str().unwrap().to_string());
        if i == 0 {
            // The hand-over first, before other work can make it not worth planning.
            let v = delivered(&b, &ids, 60.0).await;
            assert_eq!(v[0]["handovers"], 1, "delivered by a hand-over: {v:?}");
        }
        tokio::time::sleep(Duration::from_millis(300)).await;
    }
    let all = delivered(&b, &ids, 180.0).await;
    for v in &all {
        assert_eq!(
            v["status"],
            "delivered",
            "{v}\nbridge: {}",
            status(&b).await
        );
    }
    assert!(
        all.iter()
            .any(|v| v["handovers"].as_u64().unwrap_or(0) >= 1),
        "at least one delivery by a hand-over: {all:?}"
    );
    let report = b.check_history().await;
    assert!(
        report.is_valid(),
        "the executed history is valid: {report:?}"
    );
    let st = status(&b).await;
    assert_eq!(st["counts"]["outgoing_invalid"], Value::Null, "{st}");

    // Phase two: new work, then C's process is killed while it has an order.
    let mut more = Vec::new();
    for (p, d) in [("0,1", "9,1"), ("1,9", "9,8"), ("8,0", "1,3")] {
        let (code, r) = b
            .post(
                "/api/v1/requests",
                json!({"pickup": p, "dropoff": d, "window": "soft"}),
            )
            .await;
        assert_eq!(code, 201, "{r}");
        more.push(r["id"].as_str().unwrap().to_string());
    }
    let victim = b
        .wait_for("/api/v1/schedule", 30.0, |s| busy_robot(s).is_some())
        .await;
    let victim = busy_robot(&victim).expect("some AGV has work");
    let k = robots.iter().position(|r| r.0 == victim).unwrap();
    agvs[k].kill();
    let dead = b
        .wait_for(&format!("/api/v1/robots/{victim}"), 60.0, |r| {
            r["status"] == "dead"
        })
        .await;
    assert_eq!(dead["status"], "dead", "{victim} declared dead: {dead}");
    let after = delivered(&b, &more, 180.0).await;
    for v in &after {
        let s = v["status"].as_str().unwrap_or("");
        assert!(s == "delivered" || s == "lost", "{v}");
        if s == "delivered" {
            let carriers = v["robots"].as_array().cloned().unwrap_or_default();
            assert!(
                carriers.last() != Some(&json!(victim)),
                "delivered by a live robot: {v}"
            );
        }
    }
    assert!(
        after.iter().any(|v| v["status"] == "delivered"),
        "the victim's work went to the others: {after:?}"
    );
    let report = b.check_history().await;
    assert!(report.is_valid(), "still valid after the death: {report:?}");
    let (invalid, published) = {
        let g = seen.lock().unwrap();
        (g.invalid.clone(), g.messages.len())
    };
    assert!(invalid.is_empty(), "every message validates: {invalid:?}");
    assert!(published >= 8, "orders were published: {published}");
    b.shutdown().await;
}

/// A robot (not dead) whose plan has an item action still to do.
fn busy_robot(schedule: &Value) -> Option<String> {
    schedule["plans"].as_array()?.iter().find_map(|p| {
        let acts = p["actions"].as_array()?;
        let busy = acts
            .iter()
            .any(|a| matches!(a["kind"].as_str(), Some("retrieve") | Some("deliver")));
        (busy && p["alive"] != false).then(|| p["robot"].as_str().map(str::to_string))?
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_base_ends_at_the_meeting_node_until_the_partner_is_there() {
    let broker = Mosquitto::start();
    let seen = common::observe(&broker).await;
    let robots = [("A", "0,5", "10,5"), ("B", "5,0", "5,10")];
    let _agvs: Vec<_> = robots
        .iter()
        .map(|(id, s, _)| {
            let (x, y) = xy(s);
            agv(&broker, id, x, y, s, 1.0, LAPSE)
        })
        .collect();
    let b = baton(MAP, &fleet(&robots), LAPSE, &broker).await;
    let (code, r) = b
        .post(
            "/api/v1/requests",
            json!({"pickup": "2,5", "dropoff": "5,8", "window": "soft"}),
        )
        .await;
    assert_eq!(code, 201, "{r}");
    assert_eq!(r["robots"], json!(["A", "B"]), "{r}");
    let id = r["id"].as_str().unwrap().to_string();
    let v = delivered(&b, &[id], 60.0).await;
    assert_eq!(v[0]["status"], "delivered", "{v:?}");
    assert_eq!(v[0]["handovers"], 1, "{v:?}");
    for (robot, kind) in [("A", "drop"), ("B", "pick")] {
        let orders = orders_to(&seen, robot);
        // Some order's base ends at the meeting node's arrival (released, no actions), with
        // the hand-over action on the same node next, held in the horizon.
        let held = orders.iter().find_map(|o| {
            let nodes = o["nodes"].as_array()?;
            let k = (0..nodes.len().saturating_sub(1)).find(|&k| {
                let (a, s) = (&nodes[k], &nodes[k + 1]);
                a["nodeId"] == "5,5"
                    && a["released"] == true
                    && a["actions"].as_array().is_some_and(|x| x.is_empty())
                    && s["nodeId"] == "5,5"
                    && s["released"] == false
                    && has_action(s, kind)
            })?;
            Some((o.clone(), nodes[k].clone()))
        });
        let (first, arrival) = held
            .unwrap_or_else(|| panic!("{robot}: the base ends at the meeting node: {orders:?}"));
        // An update of that order, stitched at the arrival node, releases the action.
        let upd = orders
            .iter()
            .find(|o| {
                o["orderId"] == first["orderId"]
                    && o["orderUpdateId"].as_u64() > first["orderUpdateId"].as_u64()
                    && o["nodes"][0]["sequenceId"] == arrival["sequenceId"]
                    && o["nodes"].as_array().unwrap().iter().any(|n| {
                        n["nodeId"] == "5,5" && has_action(n, kind) && n["released"] == true
                    })
            })
            .unwrap_or_else(|| panic!("{robot}: an update releases the {kind}: {orders:?}"));
        assert_eq!(upd["nodes"][0]["nodeId"], "5,5", "{upd}");
    }
    let report = b.check_history().await;
    assert!(report.is_valid(), "{report:?}");
    assert!(seen.lock().unwrap().invalid.is_empty());
    b.shutdown().await;
}

fn has_action(node: &Value, kind: &str) -> bool {
    node["actions"]
        .as_array()
        .is_some_and(|a| a.iter().any(|a| a["actionType"] == kind))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_replan_that_changes_the_base_cancels_and_sends_a_new_order() {
    let broker = Mosquitto::start();
    let seen = common::observe(&broker).await;
    let robots = [("A", "0,0", "0,0")];
    // A slower clock, so the second request arrives while A is on its way.
    let lapse = 2.0;
    let _a = agv(&broker, "A", 0.0, 0.0, "0,0", 1.0, lapse);
    let b = baton(MAP, &fleet(&robots), lapse, &broker).await;
    let (_, r1) = b
        .post(
            "/api/v1/requests",
            json!({"pickup": "9,0", "dropoff": "9,9", "window": "soft"}),
        )
        .await;
    let first = r1["id"].as_str().unwrap().to_string();
    // Wait for A to start driving east, then ask for something on its way.
    b.wait_for("/api/v1/robots/A", 20.0, |r| r["moving"] == true)
        .await;
    let (_, r2) = b
        .post(
            "/api/v1/requests",
            json!({"pickup": "5,0", "dropoff": "6,0", "window": "soft"}),
        )
        .await;
    let second = r2["id"].as_str().unwrap().to_string();
    let v = delivered(&b, &[first, second], 120.0).await;
    for x in &v {
        assert_eq!(
            x["status"],
            "delivered",
            "{x}\nbridge: {}\norders: {:?}\ninstant: {:?}\nrobot: {}",
            status(&b).await,
            orders_to(&seen, "A"),
            instants_to(&seen, "A"),
            b.get("/api/v1/robots/A").await
        );
    }
    let cancels: Vec<Value> = instants_to(&seen, "A")
        .into_iter()
        .filter(|m| m["instantActions"][0]["actionType"] == "cancelOrder")
        .collect();
    assert!(
        !cancels.is_empty(),
        "a cancelOrder was sent: {:?}",
        orders_to(&seen, "A")
    );
    let orders = orders_to(&seen, "A");
    let order_ids: std::collections::BTreeSet<String> = orders
        .iter()
        .map(|o| o["orderId"].as_str().unwrap().to_string())
        .collect();
    assert!(
        order_ids.len() >= 2,
        "a new orderId after the cancel: {order_ids:?}"
    );
    let report = b.check_history().await;
    assert!(report.is_valid(), "{report:?}");
    assert!(seen.lock().unwrap().invalid.is_empty());
    b.shutdown().await;
}
