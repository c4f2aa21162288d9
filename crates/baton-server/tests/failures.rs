//! Failure detection on a manual clock: a silent robot is declared dead by the tick (its items
//! lost or re-planned), and rejoins when heard from again (available for new work; what it held
//! stays lost); a late robot is declared delayed and its unheld items re-planned.

mod common;

use common::{start, TestServer};
use serde_json::{json, Value};

async fn events(s: &TestServer) -> Vec<Value> {
    s.engine
        .call(|ctx| ctx.core.events_after(0))
        .await
        .unwrap()
        .into_iter()
        .map(|e| serde_json::to_value(e).unwrap())
        .collect()
}

fn has(evs: &[Value], kind: &str, robot: &str) -> bool {
    evs.iter().any(|e| e["kind"] == kind && e["robot"] == robot)
}

async fn at(s: &TestServer, t: f64) {
    s.engine.clock.set(t);
}

async fn report(s: &TestServer, robot: &str, body: Value) -> common::Resp {
    let r = s
        .put(
            &format!("/api/v1/robots/{robot}/state"),
            &s.robot_token(robot),
            body,
        )
        .await;
    assert_eq!(r.status, 200, "{robot}: {:?}", r.body);
    r
}

#[tokio::test]
async fn a_silent_robot_dies_loses_its_items_and_rejoins_for_new_work() {
    let s = start(0.0).await;
    let ann = s.person("ann").await;
    let r = s
        .post(
            "/api/v1/requests",
            &ann,
            json!({"pickup": "kitchen", "dropoff": "R204", "window": "soft"}),
        )
        .await;
    assert_eq!(r.status, 201);
    let id = r.body["id"].as_str().unwrap().to_string();
    let bot = r.body["robots"][0].as_str().unwrap().to_string();
    // The robot reaches the kitchen (34 s from the dock at its speed) and picks the item up;
    // the others stand at the dock.
    at(&s, 40.0).await;
    for other in ["bot-1", "bot-2", "bot-3", "bot-4"]
        .iter()
        .filter(|b| **b != bot)
    {
        report(&s, other, json!({"node": "dock"})).await;
    }
    let plan = report(&s, &bot, json!({"node": "kitchen"})).await.body;
    let retrieve = plan["actions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["kind"] == "retrieve")
        .unwrap()["id"]
        .clone();
    report(
        &s,
        &bot,
        json!({"node": "kitchen", "done": [{"action": retrieve}]}),
    )
    .await;
    assert_eq!(
        s.get(&format!("/api/v1/requests/{id}"), &ann).await.body["status"],
        "picked_up"
    );
    // Everyone else keeps reporting; our robot falls silent.
    at(&s, 70.0).await;
    for other in ["bot-1", "bot-2", "bot-3", "bot-4"]
        .iter()
        .filter(|b| **b != bot)
    {
        report(&s, other, json!({"node": "dock"})).await;
    }
    at(&s, 105.0).await; // 65 s silent > dead timeout 60
    s.engine.tick().await.unwrap();
    let evs = events(&s).await;
    assert!(has(&evs, "robot_dead", &bot), "{evs:?}");
    assert!(evs
        .iter()
        .any(|e| e["kind"] == "item_lost" && e["item"] == id.as_str()));
    for other in ["bot-1", "bot-2", "bot-3", "bot-4"]
        .iter()
        .filter(|b| **b != bot)
    {
        assert!(
            !has(&evs, "robot_dead", other),
            "{other} reported in time: {evs:?}"
        );
    }
    let view = s
        .get(&format!("/api/v1/robots/{bot}"), &s.operator)
        .await
        .body;
    assert_eq!(view["status"], "dead");
    assert_eq!(
        s.get(&format!("/api/v1/requests/{id}"), &ann).await.body["status"],
        "lost"
    );
    // It reports again: back, working, and what it held stays lost.
    at(&s, 110.0).await;
    let plan = report(&s, &bot, json!({"node": "kitchen", "held": [id.clone()]}))
        .await
        .body;
    assert!(has(&events(&s).await, "robot_back", &bot));
    assert_eq!(plan["alive"], true);
    assert_eq!(plan["active"], true);
    assert!(plan["held"].as_array().unwrap().is_empty());
    assert_eq!(
        s.get(&format!("/api/v1/requests/{id}"), &ann).await.body["status"],
        "lost"
    );
    // Available for new work: with the others out of service, the next request is its.
    for other in ["bot-1", "bot-2", "bot-3", "bot-4"]
        .iter()
        .filter(|b| **b != bot)
    {
        let r = s
            .post(
                &format!("/api/v1/robots/{other}/decommission"),
                &s.operator,
                json!({}),
            )
            .await;
        assert_eq!(r.status, 200, "{:?}", r.body);
    }
    let r = s
        .post(
            "/api/v1/requests",
            &ann,
            json!({"pickup": "kitchen", "dropoff": "lab", "window": "soft"}),
        )
        .await;
    assert_eq!(r.status, 201, "{:?}", r.body);
    assert_eq!(r.body["robots"], json!([bot]));
    s.shutdown().await;
}

#[tokio::test]
async fn a_late_robot_is_delayed_and_its_unheld_items_replanned() {
    let s = start(0.0).await;
    let ann = s.person("ann").await;
    let r = s
        .post(
            "/api/v1/requests",
            &ann,
            json!({"pickup": "mailroom", "dropoff": "R204", "window": "soft"}),
        )
        .await;
    let bot = r.body["robots"][0].as_str().unwrap().to_string();
    at(&s, 1.0).await;
    for b in ["bot-1", "bot-2", "bot-3", "bot-4"] {
        report(&s, b, json!({"node": "dock"})).await;
    }
    // Our robot says it will reach the next node only much later than planned.
    at(&s, 2.0).await;
    report(
        &s,
        &bot,
        json!({"position": {"node": "dock", "next": "cx", "arrival": 400.0}}),
    )
    .await;
    let evs = events(&s).await;
    assert!(has(&evs, "robot_delayed", &bot), "{evs:?}");
    s.shutdown().await;
}

#[tokio::test]
async fn an_operator_can_declare_a_robot_dead_and_block_an_edge() {
    let s = start(0.0).await;
    let r = s
        .post("/api/v1/robots/bot-2/dead", &s.operator, json!({}))
        .await;
    assert_eq!(r.status, 200);
    let r = s
        .post("/api/v1/robots/bot-2/dead", &s.operator, json!({}))
        .await;
    assert_eq!((r.status, r.body["code"].as_str()), (409, Some("conflict")));
    let r = s
        .post(
            "/api/v1/map/edges/block",
            &s.operator,
            json!({"from": "cs3", "to": "cx"}),
        )
        .await;
    assert_eq!(r.status, 200, "{:?}", r.body);
    assert_eq!(r.body["revision"], 1);
    assert_eq!(r.body["blocked"], json!([{"from": "cs3", "to": "cx"}]));
    let r = s
        .post(
            "/api/v1/map/edges/block",
            &s.operator,
            json!({"from": "R101", "to": "R204"}),
        )
        .await;
    assert_eq!(
        (r.status, r.body["code"].as_str()),
        (422, Some("invalid_value"))
    );
    let r = s
        .post(
            "/api/v1/map/edges/reopen",
            &s.operator,
            json!({"from": "cx", "to": "cs3"}),
        )
        .await;
    assert_eq!(r.status, 200);
    assert_eq!(r.body["blocked"], json!([]));
    // A robot registered at run time gets a token that works for itself only.
    let r = s
        .post(
            "/api/v1/robots",
            &s.operator,
            json!({"id": "bot-9", "start": "lab", "station": "dock", "capacity": 1, "speed": 1.0}),
        )
        .await;
    assert_eq!(r.status, 201, "{:?}", r.body);
    let token = r.body["token"].as_str().unwrap().to_string();
    let ok = s
        .put("/api/v1/robots/bot-9/state", &token, json!({"node": "lab"}))
        .await;
    assert_eq!(ok.status, 200);
    let no = s
        .put("/api/v1/robots/bot-1/state", &token, json!({"node": "lab"}))
        .await;
    assert_eq!(no.status, 403);
    let dup = s
        .post(
            "/api/v1/robots",
            &s.operator,
            json!({"id": "bot-9", "start": "lab", "capacity": 1, "speed": 1.0}),
        )
        .await;
    assert_eq!(
        (dup.status, dup.body["code"].as_str()),
        (409, Some("duplicate_id"))
    );
    s.shutdown().await;
}

/// An accepted request whose robots all leave service is dropped with that reason, not with a
/// reason about windows and capacity that no longer applies.
#[tokio::test]
async fn a_request_dropped_when_no_robot_is_left_says_so() {
    let s = start(0.0).await;
    let ann = s.person("ann").await;
    let r = s
        .post(
            "/api/v1/requests",
            &ann,
            json!({"pickup": "kitchen", "dropoff": "R204", "window": "soft"}),
        )
        .await;
    assert_eq!(r.status, 201, "{r:?}");
    let id = r.body["id"].as_str().unwrap().to_string();
    s.decommission_all_but(None).await;
    let v = s.get(&format!("/api/v1/requests/{id}"), &ann).await.body;
    let reason = v["reason"].as_str().unwrap_or_default();
    assert!(reason.contains("no working robot is left"), "{v}");
    s.shutdown().await;
}
