//! A robot's report is a claim, checked against the plan and the map (core/reports.rs): each
//! impossible report is refused with its code and changes nothing; and delay detection
//! compares progress with what the plan promised, so a robot that stands still while it
//! heartbeats is found late, and a hard window that can no longer be met is said at once.
//! All on a manual clock, on the office floor (robots at the dock, 0.7 m/s) or on a grid
//! where two robots' routes cross.

mod common;

use common::{serve, start, TestServer};
use serde_json::{json, Value};
use std::time::Duration;

async fn events(s: &TestServer) -> Vec<Value> {
    s.engine
        .call(|ctx| ctx.core.events_after(0))
        .await
        .unwrap()
        .into_iter()
        .map(|e| serde_json::to_value(e).unwrap())
        .collect()
}

fn count(evs: &[Value], kind: &str) -> usize {
    evs.iter().filter(|e| e["kind"] == kind).count()
}

async fn at(s: &TestServer, t: f64) {
    s.engine.clock.set(t);
}

async fn put_state(s: &TestServer, robot: &str, body: Value) -> common::Resp {
    s.put(
        &format!("/api/v1/robots/{robot}/state"),
        &s.robot_token(robot),
        body,
    )
    .await
}

async fn ok_state(s: &TestServer, robot: &str, body: Value) -> Value {
    let r = put_state(s, robot, body).await;
    assert_eq!(r.status, 200, "{robot}: {:?}", r.body);
    r.body
}

/// Everything a refused report must leave as it was.
async fn snapshot(s: &TestServer) -> Value {
    json!({
        "schedule": s.get("/api/v1/schedule", &s.operator).await.body["plans"],
        "requests": s.get("/api/v1/requests", &s.operator).await.body,
        "robots": s.get("/api/v1/robots", &s.operator).await.body,
        "events": events(s).await.len(),
        "history": s.get("/api/v1/history", &s.operator).await.body,
    })
}

fn action(plan: &Value, kind: &str, item: &str) -> Value {
    plan["actions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["kind"] == kind && a["item"] == item)
        .unwrap_or_else(|| panic!("no {kind} of {item} in {plan}"))["id"]
        .clone()
}

async fn refused(s: &TestServer, robot: &str, body: Value, status: u16, code: &str, field: &str) {
    let before = snapshot(s).await;
    let r = put_state(s, robot, body.clone()).await;
    assert_eq!(
        (r.status, r.body["code"].as_str(), r.body["field"].as_str()),
        (status, Some(code), Some(field)),
        "{body}: {:?}",
        r.body
    );
    assert!(
        !r.body["message"].as_str().unwrap_or("").is_empty(),
        "a message for the integrator"
    );
    assert_eq!(
        snapshot(s).await,
        before,
        "refused {body} changed the state"
    );
}

/// Two requests from the kitchen to R204 for one robot, with the other robots out of service.
async fn two_jobs(s: &TestServer) -> (String, Value, String, String) {
    let ann = s.person("ann").await;
    let r = s
        .post(
            "/api/v1/requests",
            &ann,
            json!({"pickup": "kitchen", "dropoff": "R204", "window": "soft"}),
        )
        .await;
    assert_eq!(r.status, 201, "{r:?}");
    let first = r.body["id"].as_str().unwrap().to_string();
    let bot = r.body["robots"][0].as_str().unwrap().to_string();
    s.decommission_all_but(Some(&bot)).await;
    let r = s
        .post(
            "/api/v1/requests",
            &ann,
            json!({"pickup": "kitchen", "dropoff": "R204", "window": "soft"}),
        )
        .await;
    assert_eq!(r.status, 201, "{r:?}");
    let second = r.body["id"].as_str().unwrap().to_string();
    let plan = s
        .get(&format!("/api/v1/robots/{bot}/plan"), &s.robot_token(&bot))
        .await
        .body;
    (bot, plan, first, second)
}

#[tokio::test]
async fn impossible_reports_are_refused_with_their_code_and_change_nothing() {
    let s = start(0.0).await;
    let (bot, plan, first, second) = two_jobs(&s).await;
    let next = plan["actions"][1].clone();
    let (item_a, item_b) = if next["item"] == first.as_str() {
        (first.clone(), second.clone())
    } else {
        (second.clone(), first.clone())
    };
    let get_a = action(&plan, "retrieve", &item_a);
    let drop_a = action(&plan, "deliver", &item_a);
    let get_b = action(&plan, "retrieve", &item_b);
    // The kitchen is 26 m from the dock: 37 s at 0.7 m/s.
    at(&s, 40.0).await;
    // A delivery without its pickup.
    refused(
        &s,
        &bot,
        json!({"node": "kitchen", "done": [{"action": drop_a, "time": 40.0}]}),
        409,
        "not_next_action",
        "done[0].action",
    )
    .await;
    // An action out of plan order.
    if get_b != get_a {
        refused(
            &s,
            &bot,
            json!({"node": "kitchen", "done": [{"action": get_b, "time": 40.0}, {"action": get_a, "time": 40.0}]}),
            409,
            "not_next_action",
            "done[0].action",
        )
        .await;
    }
    // A retrieve claimed from somewhere else: standing in the lab (52 m from the kitchen)
    // the moment it picked the item up in the kitchen.
    refused(
        &s,
        &bot,
        json!({"node": "lab", "done": [{"action": get_a, "time": 40.0}]}),
        409,
        "unreachable",
        "node",
    )
    .await;
    // A retrieve at the kitchen 10 s after leaving the dock, 26 m away.
    refused(
        &s,
        &bot,
        json!({"node": "kitchen", "done": [{"action": get_a, "time": 10.0}]}),
        409,
        "unreachable",
        "done[0].time",
    )
    .await;
    // A drive between two nodes with no edge between them.
    refused(
        &s,
        &bot,
        json!({"position": {"node": "dock", "next": "R101", "arrival": 60.0}}),
        422,
        "no_such_edge",
        "position.next",
    )
    .await;
    // A drive along an edge faster than the robot goes (dock – cx is 4 m: 5.7 s).
    refused(
        &s,
        &bot,
        json!({"position": {"node": "dock", "next": "cx", "arrival": 40.5}}),
        422,
        "time_out_of_range",
        "position.arrival",
    )
    .await;
    // Times far in the past, or absurd.
    refused(
        &s,
        &bot,
        json!({"node": "kitchen", "done": [{"action": get_a, "time": -960.0}]}),
        422,
        "time_out_of_range",
        "done[0].time",
    )
    .await;
    refused(
        &s,
        &bot,
        json!({"node": "dock", "busy_until": -5000.0}),
        422,
        "time_out_of_range",
        "busy_until",
    )
    .await;
    refused(
        &s,
        &bot,
        json!({"node": "dock", "busy_until": -1e12}),
        422,
        "time_out_of_range",
        "busy_until",
    )
    .await;
    refused(
        &s,
        &bot,
        json!({"node": "dock", "busy_until": 1e12}),
        422,
        "time_out_of_range",
        "busy_until",
    )
    .await;
    // An action reported with a time after now.
    refused(
        &s,
        &bot,
        json!({"node": "kitchen", "done": [{"action": get_a, "time": 400.0}]}),
        422,
        "time_out_of_range",
        "done[0].time",
    )
    .await;
    // The true story is accepted: both picked up at 38 in plan order, the first delivered
    // at R204 (54 m on) at 120.
    ok_state(
        &s,
        &bot,
        json!({"node": "kitchen", "done": [{"action": get_a, "time": 38.0}, {"action": get_b, "time": 38.0}]}),
    )
    .await;
    at(&s, 120.0).await;
    let plan = ok_state(&s, &bot, json!({"node": "R204", "busy_until": 120.0})).await;
    let drop = plan["actions"][1].clone();
    assert_eq!(drop["kind"], "deliver", "{plan}");
    let delivered = drop["item"].as_str().unwrap().to_string();
    let drop = drop["id"].clone();
    ok_state(
        &s,
        &bot,
        json!({"node": "R204", "done": [{"action": drop, "time": 120.0}]}),
    )
    .await;
    // A retry of the same report is answered as before, and delivers nothing twice.
    ok_state(
        &s,
        &bot,
        json!({"node": "R204", "done": [{"action": drop, "time": 120.0}]}),
    )
    .await;
    // A second delivery of it, at another time, is refused.
    at(&s, 130.0).await;
    refused(
        &s,
        &bot,
        json!({"node": "R204", "done": [{"action": drop, "time": 130.0}]}),
        409,
        "already_done",
        "done[0].action",
    )
    .await;
    let _ = drop_a;
    let item_a = delivered;
    // The other one, so that the history is complete.
    let plan = ok_state(&s, &bot, json!({"node": "R204", "busy_until": 130.0})).await;
    let last = plan["actions"][1]["id"].clone();
    ok_state(
        &s,
        &bot,
        json!({"node": "R204", "done": [{"action": last, "time": 130.0}]}),
    )
    .await;
    let evs = events(&s).await;
    assert_eq!(count(&evs, "item_delivered"), 2, "{evs:?}");
    let ann_view = s
        .get(&format!("/api/v1/requests/{item_a}"), &s.operator)
        .await
        .body;
    assert_eq!(ann_view["status"], "delivered");
    assert!(ann_view["delivery_time"].as_f64() >= ann_view["pickup_time"].as_f64());
    let report = s.check_history().await;
    assert!(report.is_valid(), "{report}");
    s.shutdown().await;
}

/// Two robots whose routes cross at (5,5); an item from (2,5) to (5,8) is handed over there.
const CROSSING: &str = r#"{
  "format": "baton-scenario/1",
  "map": {"kind": "grid", "width": 10, "height": 10, "block": 1},
  "params": {"windows": "soft", "k_late": 50, "distance_cost": 1, "transfer_cost": 4,
             "robot_fixed_cost": 0, "retrieve_duration": 0, "deliver_duration": 0,
             "transfer_duration": 0},
  "robots": [
    {"id": "A", "start": "0,5", "end": "10,5", "capacity": 1, "speed": 1, "budget": 100},
    {"id": "B", "start": "5,0", "end": "5,10", "capacity": 1, "speed": 1, "budget": 100}
  ],
  "items": []
}"#;

/// A server on the scenario `text` whose clock moves only when the test says (no ticks).
async fn manual_server(text: &str) -> TestServer {
    let dir = tempfile::tempdir().unwrap();
    let sc = baton::format::read_scenario(text).unwrap();
    let mut o = baton_server::Options::new(dir.path(), sc);
    o.durability = baton_server::Durability::Normal;
    o.manual_clock = true;
    o.tick = Duration::from_secs(3600);
    serve(dir, o).await
}

#[tokio::test]
async fn a_hand_over_half_without_its_partner_is_refused() {
    let s = manual_server(CROSSING).await;
    let key = s.person("ann").await;
    let r = s
        .post(
            "/api/v1/requests",
            &key,
            json!({"pickup": "2,5", "dropoff": "5,8", "window": "soft"}),
        )
        .await;
    assert_eq!(r.body["robots"], json!(["A", "B"]), "{r:?}");
    let id = r.body["id"].as_str().unwrap().to_string();
    let plan = s
        .get("/api/v1/robots/A/plan", &s.robot_token("A"))
        .await
        .body;
    let get = action(&plan, "retrieve", &id);
    let send = action(&plan, "transfer_send", &id);
    at(&s, 2.0).await;
    ok_state(
        &s,
        "A",
        json!({"node": "2,5", "done": [{"action": get, "time": 2.0}]}),
    )
    .await;
    at(&s, 5.0).await;
    // B has not said it stands at (5,5): A cannot have handed the item to it.
    refused(
        &s,
        "A",
        json!({"node": "5,5", "done": [{"action": send, "time": 5.0}]}),
        409,
        "partner_not_ready",
        "done[0].action",
    )
    .await;
    // Once B says it is there, the hand-over is accepted.
    ok_state(&s, "B", json!({"node": "5,5"})).await;
    ok_state(
        &s,
        "A",
        json!({"node": "5,5", "done": [{"action": send, "time": 5.0}]}),
    )
    .await;
    let v = s.get(&format!("/api/v1/requests/{id}"), &key).await.body;
    assert_eq!(v["status"], "picked_up");
    assert_eq!(v["robots"][0], "B", "{v}");
    s.shutdown().await;
}

/// Edge lengths of the office floor on the routes these tests drive.
fn length(a: &str, b: &str) -> f64 {
    let edges = [
        ("dock", "cx", 4.0),
        ("cx", "cs3", 6.0),
        ("cs3", "cs2", 10.0),
        ("cs2", "kitchen", 6.0),
        ("cx", "cn3", 6.0),
        ("cn3", "cn4", 10.0),
        ("cn4", "cn5", 10.0),
        ("cn5", "R204", 6.0),
    ];
    edges
        .iter()
        .find(|(x, y, _)| (*x, *y) == (a, b) || (*x, *y) == (b, a))
        .map(|e| e.2)
        .unwrap_or_else(|| panic!("no edge {a} – {b} in the table"))
}

/// Drives `robot` (0.7 m/s) along `route` from time `t`, reporting each departure as robots
/// do (and the others' heartbeats every 10 s), and returns the time it arrives.
async fn drive(s: &TestServer, robot: &str, route: &[&str], mut t: f64) -> f64 {
    let mut beat = t;
    for w in route.windows(2) {
        at(s, t).await;
        let arrival = t + length(w[0], w[1]) / 0.7;
        ok_state(
            s,
            robot,
            json!({"position": {"node": w[0], "next": w[1], "arrival": arrival}}),
        )
        .await;
        if t - beat >= 10.0 {
            heartbeat_all(s, t, robot).await;
            beat = t;
        }
        t = arrival;
    }
    t
}

/// Heartbeats from every robot at `t` (the parked ones at the dock).
async fn heartbeat_all(s: &TestServer, t: f64, except: &str) {
    for b in ["bot-1", "bot-2", "bot-3", "bot-4"] {
        if b != except {
            ok_state(s, b, json!({"node": "dock", "busy_until": t})).await;
        }
    }
}

#[tokio::test]
async fn a_robot_that_heartbeats_standing_still_is_delayed_and_its_items_replanned() {
    let s = start(0.0).await;
    let ann = s.person("ann").await;
    let r = s
        .post(
            "/api/v1/requests",
            &ann,
            json!({"pickup": "kitchen", "dropoff": "R204", "window": "soft"}),
        )
        .await;
    let id = r.body["id"].as_str().unwrap().to_string();
    let bot = r.body["robots"][0].as_str().unwrap().to_string();
    // It stands at the dock and says so every second, while the others go to cs3, 16 m
    // nearer the kitchen than the dock (10 m from the dock: 13 s). The delay threshold is
    // 30 s, counted from the start's grace (the clock tolerance, 2 s): it must be found late
    // by 32 s, give or take a heartbeat.
    let mut delayed_at = None;
    for k in 1..=45 {
        let t = f64::from(k);
        at(&s, t).await;
        ok_state(&s, &bot, json!({"node": "dock", "busy_until": t})).await;
        if k == 10 || k == 30 || k == 40 {
            for b in ["bot-1", "bot-2", "bot-3", "bot-4"] {
                if b != bot {
                    let at = if k >= 30 { "cs3" } else { "dock" };
                    ok_state(&s, b, json!({"node": at, "busy_until": t})).await;
                }
            }
        }
        let evs = events(&s).await;
        if evs
            .iter()
            .any(|e| e["kind"] == "robot_delayed" && e["robot"] == bot.as_str())
        {
            delayed_at = Some(t);
            break;
        }
    }
    let t = delayed_at.expect("a robot standing still for 45 s was never delayed");
    assert!(t <= 33.0, "delayed only at {t}");
    let v = s.get(&format!("/api/v1/requests/{id}"), &ann).await.body;
    assert_eq!(v["status"], "planned");
    assert_ne!(
        v["robots"][0],
        bot.as_str(),
        "re-planned on another robot: {v}"
    );
    s.shutdown().await;
}

#[tokio::test]
async fn a_robot_busy_for_ten_minutes_on_its_first_report_after_new_work_is_delayed() {
    let s = start(0.0).await;
    let ann = s.person("ann").await;
    at(&s, 5.0).await;
    heartbeat_all(&s, 5.0, "").await;
    let r = s
        .post(
            "/api/v1/requests",
            &ann,
            json!({"pickup": "kitchen", "dropoff": "R204", "window": "soft"}),
        )
        .await;
    let id = r.body["id"].as_str().unwrap().to_string();
    let bot = r.body["robots"][0].as_str().unwrap().to_string();
    at(&s, 6.0).await;
    ok_state(&s, &bot, json!({"node": "dock", "busy_until": 606.0})).await;
    let evs = events(&s).await;
    assert!(
        evs.iter()
            .any(|e| e["kind"] == "robot_delayed" && e["robot"] == bot.as_str()),
        "{evs:?}"
    );
    let v = s.get(&format!("/api/v1/requests/{id}"), &ann).await.body;
    assert_ne!(
        v["robots"][0],
        bot.as_str(),
        "re-planned on an idle robot: {v}"
    );
    s.shutdown().await;
}

#[tokio::test]
async fn a_hard_window_that_can_no_longer_be_met_is_said_at_once() {
    let s = start(0.0).await;
    let ann = s.person("ann").await;
    // Kitchen → R204: 37 s to the kitchen, 77 s on to R204; due by 200.
    let r = s
        .post(
            "/api/v1/requests",
            &ann,
            json!({"pickup": "kitchen", "dropoff": "R204", "window": "hard", "latest": 200.0}),
        )
        .await;
    assert_eq!(r.status, 201, "{r:?}");
    let id = r.body["id"].as_str().unwrap().to_string();
    let bot = r.body["robots"][0].as_str().unwrap().to_string();
    let plan = s
        .get(&format!("/api/v1/robots/{bot}/plan"), &s.robot_token(&bot))
        .await
        .body;
    let get = action(&plan, "retrieve", &id);
    let there = drive(&s, &bot, &["dock", "cx", "cs3", "cs2", "kitchen"], 0.0).await;
    at(&s, 38.0).await;
    heartbeat_all(&s, 38.0, &bot).await;
    ok_state(
        &s,
        &bot,
        json!({"node": "kitchen", "done": [{"action": get, "time": there}]}),
    )
    .await;
    // Then it stands in the kitchen with the item, heartbeating.
    let mut told = None;
    for k in 39..=190 {
        let t = f64::from(k);
        at(&s, t).await;
        ok_state(&s, &bot, json!({"node": "kitchen", "busy_until": t})).await;
        if k % 20 == 0 {
            heartbeat_all(&s, t, &bot).await;
        }
        let evs = events(&s).await;
        if let Some(e) = evs
            .iter()
            .find(|e| e["kind"] == "request_late" && e["item"] == id.as_str())
        {
            told = Some((t, e.clone()));
            break;
        }
    }
    let (t, e) = told.expect("never told the hard window was lost");
    // 200 − 80 s of driving and delivering: lost from about 120 on, said then, not at 200.
    assert!(t <= 125.0, "told only at {t}: {e}");
    assert!(
        e["detail"]
            .as_str()
            .unwrap_or("")
            .contains("hard window can no longer be met"),
        "{e}"
    );
    // The owner sees it on their own event stream's backlog too.
    let mine = s.get("/api/v1/requests", &ann).await.body;
    assert!(mine.to_string().contains(&id));
    s.shutdown().await;
}

#[tokio::test]
async fn an_accepted_request_dropped_by_replanning_is_an_event_with_a_reason() {
    let s = start(0.0).await;
    let ann = s.person("ann").await;
    // Hard window; then every robot but its own is taken out of service, and its own dies.
    let r = s
        .post(
            "/api/v1/requests",
            &ann,
            json!({"pickup": "kitchen", "dropoff": "R204", "window": "hard", "latest": 300.0}),
        )
        .await;
    let id = r.body["id"].as_str().unwrap().to_string();
    let bot = r.body["robots"][0].as_str().unwrap().to_string();
    for other in ["bot-1", "bot-2", "bot-3", "bot-4"] {
        if other != bot {
            s.post(
                &format!("/api/v1/robots/{other}/decommission"),
                &s.operator,
                json!({}),
            )
            .await;
        }
    }
    let r = s
        .post(
            &format!("/api/v1/robots/{bot}/dead"),
            &s.operator,
            json!({}),
        )
        .await;
    assert_eq!(r.status, 200, "{r:?}");
    let v = s.get(&format!("/api/v1/requests/{id}"), &ann).await.body;
    assert_eq!(v["status"], "rejected", "{v}");
    let evs = events(&s).await;
    let e = evs
        .iter()
        .find(|e| e["kind"] == "request_dropped" && e["item"] == id.as_str())
        .unwrap_or_else(|| panic!("no request_dropped: {evs:?}"));
    assert!(
        e["detail"]
            .as_str()
            .unwrap_or("")
            .starts_with("re-planning could no longer place it"),
        "{e}"
    );
    s.shutdown().await;
}

/// Two robots bound to the two halves of the bottom row of a grid, sharing its middle node.
const ZONED: &str = r#"{
  "format": "baton-scenario/1",
  "map": {"kind": "grid", "width": 4, "height": 1, "block": 1},
  "params": {"windows": "soft", "k_late": 50, "distance_cost": 1, "transfer_cost": 4,
             "robot_fixed_cost": 0, "retrieve_duration": 0, "deliver_duration": 0,
             "transfer_duration": 0},
  "robots": [
    {"id": "W", "start": "0,0", "capacity": 1, "speed": 1, "zone": ["0,0", "1,0", "2,0"]},
    {"id": "E", "start": "4,0", "capacity": 1, "speed": 1, "zone": ["2,0", "3,0", "4,0"]}
  ],
  "items": []
}"#;

#[tokio::test]
async fn a_zoned_robot_reporting_outside_its_zone_is_refused() {
    let s = manual_server(ZONED).await;
    let key = s.person("ann").await;
    // Across both zones: handed over at the shared node.
    let r = s
        .post(
            "/api/v1/requests",
            &key,
            json!({"pickup": "1,0", "dropoff": "3,0", "window": "soft"}),
        )
        .await;
    let mut who: Vec<&str> = r.body["robots"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_str)
        .collect();
    who.sort_unstable();
    assert_eq!(who, ["E", "W"], "{r:?}");
    at(&s, 3.0).await;
    // W standing at 3,0 (E's side), or driving there, is refused; at 1,0 it is fine.
    refused(&s, "W", json!({"node": "3,0"}), 409, "outside_zone", "node").await;
    refused(
        &s,
        "W",
        json!({"position": {"node": "2,0", "next": "3,0", "arrival": 4.0}}),
        409,
        "outside_zone",
        "position.next",
    )
    .await;
    ok_state(&s, "W", json!({"node": "1,0"})).await;
    s.shutdown().await;
}

/// Sends `body` as `robot`'s report on its own task, so it can wait in the engine's queue.
fn report_later(s: &TestServer, robot: &str, body: Value) -> tokio::task::JoinHandle<u16> {
    let req = s
        .client
        .put(s.url(&format!("/api/v1/robots/{robot}/state")))
        .bearer_auth(s.robot_token(robot))
        .json(&body);
    tokio::spawn(async move { req.send().await.map_or(0, |r| r.status().as_u16()) })
}

#[tokio::test]
async fn a_report_held_up_behind_slow_planning_is_judged_as_of_its_arrival() {
    // Ticks as often as the engine can (the clock still moves only by hand).
    let s = common::start_with(0.0, |o| o.tick = Duration::from_millis(1)).await;
    heartbeat_all(&s, 0.0, "").await;
    // The engine is held up by one job while the robots report at 30: bot-1 leaves the dock
    // for cx (4 m at 0.7 m/s), the others stand at the dock. Behind the held job, a second one
    // takes longer than a batch's slice, so the reports wait for the next batch after it.
    let (release, wait) = std::sync::mpsc::channel::<()>();
    let engine = s.engine.clone();
    let held = tokio::spawn(async move {
        engine
            .call(move |_| {
                let _ = wait.recv();
            })
            .await
    });
    tokio::time::sleep(Duration::from_millis(50)).await;
    let engine = s.engine.clone();
    let slow = tokio::spawn(async move {
        engine
            .call(|_| std::thread::sleep(Duration::from_millis(20)))
            .await
    });
    tokio::time::sleep(Duration::from_millis(20)).await;
    at(&s, 30.0).await;
    let arrival = 30.0 + length("dock", "cx") / 0.7;
    let mut sent = vec![report_later(
        &s,
        "bot-1",
        json!({"position": {"node": "dock", "next": "cx", "arrival": arrival}}),
    )];
    for b in ["bot-2", "bot-3", "bot-4"] {
        sent.push(report_later(
            &s,
            b,
            json!({"node": "dock", "busy_until": 30.0}),
        ));
    }
    tokio::time::sleep(Duration::from_millis(50)).await;
    // The engine gets to them at 80: a drive that began at 80 could not reach cx by 35.7,
    // and nobody heard since 0 would be past the 60 s dead timeout (heard at 30, nobody is).
    at(&s, 80.0).await;
    release.send(()).unwrap();
    held.await.unwrap().unwrap();
    slow.await.unwrap().unwrap();
    for (b, h) in ["bot-1", "bot-2", "bot-3", "bot-4"].iter().zip(sent) {
        assert_eq!(
            h.await.unwrap(),
            200,
            "{b}'s report, true when sent, is taken"
        );
    }
    tokio::time::sleep(Duration::from_millis(100)).await;
    let evs = events(&s).await;
    assert_eq!(
        count(&evs, "robot_dead"),
        0,
        "nobody whose report waited is dead: {evs:?}"
    );
    let bot1 = s.robot_view("bot-1").await;
    assert_eq!(
        bot1["last_heard"],
        json!(30.0),
        "heard when its report arrived: {bot1}"
    );
    // The ticks were only put off: silent from then on, the robots are found dead.
    at(&s, 200.0).await;
    let st = s.wait_for(5.0, |st| st["robots_dead"] == 4).await;
    assert_eq!(st["robots_dead"], 4, "{st}");
    s.shutdown().await;
}

#[tokio::test]
async fn a_pickup_reported_before_its_item_is_ready_is_refused() {
    let s = common::start(0.0).await;
    let ann = s.person("ann").await;
    let r = s
        .post(
            "/api/v1/requests",
            &ann,
            json!({"pickup": "kitchen", "dropoff": "R204", "window": "soft",
                   "earliest": 1000.0, "latest": 1600.0}),
        )
        .await;
    assert_eq!(r.status, 201, "{r:?}");
    let bot = r.body["robots"][0].as_str().unwrap().to_string();
    let plan = s
        .get(&format!("/api/v1/robots/{bot}/plan"), &s.robot_token(&bot))
        .await
        .body;
    let pick = action(&plan, "retrieve", "m1");
    // At the pickup long before the item is ready, claiming to have picked it up.
    at(&s, 900.0).await;
    let early = json!({"node": "kitchen", "done": [{"action": pick, "time": 900.0}]});
    refused(&s, &bot, early, 422, "time_out_of_range", "done[0].time").await;
    // Once it is ready, the same pickup is taken.
    at(&s, 1000.0).await;
    let body = ok_state(
        &s,
        &bot,
        json!({"node": "kitchen", "done": [{"action": pick, "time": 1000.0}]}),
    )
    .await;
    assert_eq!(body["held"], json!(["m1"]), "{body}");
    s.shutdown().await;
}

/// A robot that reports each departure at the first moment the checks allow, and claims each
/// arrival as early as they allow, still takes as long as its speed (with its tolerance) needs
/// over the whole route, less the clock tolerance once: the tolerance is not granted again at
/// every report. (Before, each edge gained it anew: a lying robot crossed the office floor
/// several times faster than it can drive.)
#[tokio::test]
async fn a_robot_cannot_gain_the_clock_tolerance_once_per_edge() {
    let s = start(0.0).await;
    let route = ["dock", "cx", "cs3", "cs2", "kitchen"];
    // 0.7 m/s with the speed tolerance of 10 %; 2 s of clock tolerance.
    let (speed, tol) = (0.7 * 1.1, 2.0);
    let total: f64 = route.windows(2).map(|w| length(w[0], w[1])).sum();
    let mut t = 0.0;
    let mut refused = 0;
    // Sends `body(t)` at the first quarter second from `t` on that the server accepts.
    async fn first_accepted(
        s: &TestServer,
        t: &mut f64,
        refused: &mut usize,
        body: impl Fn(f64) -> Value,
    ) {
        loop {
            at(s, *t).await;
            let r = put_state(s, "bot-1", body(*t)).await;
            if r.status == 200 {
                return;
            }
            assert!(
                matches!(
                    r.body["code"].as_str(),
                    Some("unreachable") | Some("time_out_of_range")
                ),
                "{:?}",
                r.body
            );
            *refused += 1;
            *t += 0.25;
            assert!(*t < 200.0, "never accepted");
        }
    }
    for w in route.windows(2) {
        let d = length(w[0], w[1]);
        let (from, to) = (w[0], w[1]);
        first_accepted(
            &s,
            &mut t,
            &mut refused,
            |now| json!({"position": {"node": from, "next": to, "arrival": now + d / speed - tol}}),
        )
        .await;
        // It claims to be there as early as the arrival check allows.
        t += d / speed - tol;
    }
    first_accepted(&s, &mut t, &mut refused, |_| json!({"node": "kitchen"})).await;
    assert!(
        t >= total / speed - tol - 0.25,
        "at the kitchen at {t:.2}; the drive takes at least {:.2} s less {tol} s",
        total / speed
    );
    assert!(refused > 0, "the lying robot was never held back");
    s.shutdown().await;
}

/// A report that says several actions were begun, sent late and from the last action's place,
/// is told as it happened: each item event at its action's place and time, the delivery's
/// time and lateness by when it began (not by when the report came).
#[tokio::test]
async fn a_late_report_of_several_actions_is_told_at_their_places_and_times() {
    let s = common::start_with(0.0, |o| {
        o.settings.planner.delay_threshold = baton::units::Time(1000.0);
        o.settings.planner.dead_timeout = baton::units::Time(1000.0);
    })
    .await;
    let ann = s.person("ann").await;
    // m1 due by 150; m2 with the default window.
    let ask = |extra: Value| {
        let mut body = json!({"pickup": "kitchen", "dropoff": "R204", "window": "soft"});
        if let (Some(b), Some(e)) = (body.as_object_mut(), extra.as_object()) {
            b.extend(e.clone());
        }
        body
    };
    let r = s
        .post("/api/v1/requests", &ann, ask(json!({"latest": 150.0})))
        .await;
    assert_eq!(r.status, 201, "{r:?}");
    let bot = r.body["robots"][0].as_str().unwrap().to_string();
    s.decommission_all_but(Some(&bot)).await;
    let r = s.post("/api/v1/requests", &ann, ask(json!({}))).await;
    assert_eq!(r.status, 201, "{r:?}");
    let arrived = drive(&s, &bot, &["dock", "cx", "cs3", "cs2", "kitchen"], 0.0).await;
    assert!(arrived < 38.0);
    at(&s, 38.0).await;
    ok_state(&s, &bot, json!({"node": "kitchen"})).await;
    // Both picked up at the kitchen, both delivered at R204 (54 m on, 77 s at 0.7 m/s), and
    // all of it said in one report from R204 at 170: m1's delivery began at 140, on time.
    let plan = s
        .get(&format!("/api/v1/robots/{bot}/plan"), &s.robot_token(&bot))
        .await
        .body;
    let mut picks = [40.0, 45.0].into_iter();
    let mut drops = [140.0, 145.0].into_iter();
    let mut done = Vec::new();
    let mut m1_delivered = None;
    for a in plan["actions"].as_array().unwrap() {
        let time = match a["kind"].as_str() {
            Some("retrieve") => picks.next().unwrap(),
            Some("deliver") => drops.next().unwrap(),
            _ => continue,
        };
        if a["kind"] == "deliver" && a["item"] == "m1" {
            m1_delivered = Some(time);
        }
        done.push(json!({"action": a["id"], "time": time}));
    }
    assert_eq!(done.len(), 4, "{plan}");
    let m1_delivered = m1_delivered.unwrap();
    assert!(m1_delivered <= 150.0);
    at(&s, 170.0).await;
    ok_state(&s, &bot, json!({"node": "R204", "done": done})).await;

    let v = s.get("/api/v1/requests/m1", &ann).await.body;
    assert_eq!(v["status"], "delivered", "{v}");
    let picked_at = v["pickup_time"].as_f64().unwrap();
    assert!(picked_at == 40.0 || picked_at == 45.0, "{v}");
    assert_eq!(v["delivery_time"].as_f64(), Some(m1_delivered), "{v}");
    let story = s.get("/api/v1/requests/m1/story", &ann).await.body;
    let steps = story["steps"].as_array().unwrap();
    let step = |kind: &str| {
        steps
            .iter()
            .find(|st| st["kind"] == kind)
            .unwrap_or_else(|| panic!("no {kind} in {story}"))
    };
    let picked = step("item_picked_up");
    assert_eq!(picked["place"], "kitchen", "{story}");
    assert!(picked["time"].as_f64().unwrap() <= 45.0, "{story}");
    let delivered = step("item_delivered");
    assert_eq!(delivered["place"], "R204", "{story}");
    assert_eq!(delivered["time"].as_f64(), Some(m1_delivered), "{story}");
    assert!(
        delivered["text"].as_str().unwrap().contains("on time"),
        "{story}"
    );
    let evs = events(&s).await;
    let ev = evs
        .iter()
        .find(|e| e["kind"] == "item_delivered" && e["item"] == "m1")
        .unwrap();
    assert!(ev["detail"].is_null(), "{ev}");
    s.shutdown().await;
}
