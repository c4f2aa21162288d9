//! Doors closed and opened by name: all of a door's edges leave the map in one op, plans are
//! re-routed around it, names are matched as place names are, bad calls change nothing, and a
//! restart replays the closed door.

mod common;

use common::{serve, TestServer};
use serde_json::{json, Value};
use std::time::Duration;

/// A mail room behind a door with two leaves (two edges), and a long way round through the
/// store. Robot `bot` at the charger; unit speed, no service times.
///
/// ```text
///   mail ──door──  hall ── lab          mail–hall 5 m (door, leaf a)
///     │   ──door──  │                   mail–side 5 m (door, leaf b) , side–hall 1 m
///   store ─────── corner               mail–store 10, store–corner 10, corner–hall 10
/// ```
const BUILDING: &str = r#"{
  "format": "baton-scenario/1",
  "map": {
    "kind": "graph",
    "nodes": [
      {"id": "mail", "x": 0, "y": 0}, {"id": "side", "x": 5, "y": 1},
      {"id": "hall", "x": 5, "y": 0}, {"id": "lab", "x": 10, "y": 0},
      {"id": "store", "x": 0, "y": 10}, {"id": "corner", "x": 5, "y": 10},
      {"id": "charger", "x": 10, "y": 1}
    ],
    "edges": [
      {"from": "mail", "to": "hall", "length": 5}, {"from": "mail", "to": "side", "length": 5},
      {"from": "side", "to": "hall", "length": 1}, {"from": "hall", "to": "lab", "length": 5},
      {"from": "mail", "to": "store", "length": 10}, {"from": "store", "to": "corner", "length": 10},
      {"from": "corner", "to": "hall", "length": 10}, {"from": "lab", "to": "charger", "length": 1}
    ],
    "doors": [
      {"name": "Mail_Door", "edges": [["mail", "hall"], ["side", "mail"]]},
      {"name": "lab_door", "edges": [["hall", "lab"]]}
    ]
  },
  "params": {"windows": "soft", "k_late": 1, "distance_cost": 1, "transfer_cost": 4,
             "robot_fixed_cost": 0, "retrieve_duration": 0, "deliver_duration": 0,
             "transfer_duration": 0},
  "robots": [{"id": "bot", "start": "charger", "capacity": 1, "speed": 1}],
  "items": []
}"#;

fn options(dir: &std::path::Path) -> baton_server::Options {
    let sc = baton::format::read_scenario(BUILDING).unwrap();
    let mut o = baton_server::Options::new(dir, sc);
    o.durability = baton_server::Durability::Normal;
    o.manual_clock = true;
    o.tick = Duration::from_secs(3600);
    o
}

/// When the robot's plan delivers `item`.
async fn delivery(s: &TestServer, item: &str) -> f64 {
    let plan = s
        .get("/api/v1/robots/bot/plan", &s.robot_token("bot"))
        .await
        .body;
    plan["actions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["kind"] == "deliver" && a["item"] == item)
        .unwrap_or_else(|| panic!("no delivery of {item} in {plan}"))["time"]
        .as_f64()
        .unwrap()
}

fn door<'a>(map: &'a Value, name: &str) -> &'a Value {
    map["doors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["name"] == name)
        .unwrap_or_else(|| panic!("no door {name} in {map}"))
}

/// The map's edges as (from, to) name pairs.
fn edges(map: &Value) -> Vec<(String, String)> {
    map["map"]["edges"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["from"].as_str().unwrap().into(),
                e["to"].as_str().unwrap().into(),
            )
        })
        .collect()
}

#[tokio::test]
async fn closing_a_door_by_name_re_plans_around_it_and_a_restart_keeps_it_closed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().to_path_buf();
    let s = serve(dir, options(&path)).await;
    let ann = s.person("ann").await;
    let r = s
        .post(
            "/api/v1/requests",
            &ann,
            json!({"pickup": "mail", "dropoff": "lab", "window": "soft"}),
        )
        .await;
    assert_eq!(r.status, 201, "{r:?}");
    let id = r.body["id"].as_str().unwrap().to_string();
    // Charger → lab → hall → mail (1 + 5 + 5 = 11), then mail → hall → lab (10).
    assert_eq!(delivery(&s, &id).await, 21.0);
    let map = s.get("/api/v1/map", "").await.body;
    assert_eq!(door(&map, "Mail_Door")["closed"], false);
    assert_eq!(
        door(&map, "Mail_Door")["edges"].as_array().unwrap().len(),
        2
    );

    // Typed in another case; both leaves close in one op.
    let before = s.stats().await["log_entries"].as_u64().unwrap();
    let r = s
        .post("/api/v1/map/doors/mail_door/close", &s.operator, json!({}))
        .await;
    assert_eq!(r.status, 200, "{r:?}");
    assert_eq!(door(&r.body, "Mail_Door")["closed"], true);
    assert_eq!(r.body["blocked"], json!([]), "a door is not a blocked edge");
    let es = edges(&r.body);
    assert!(
        !es.iter().any(|(a, b)| [a, b].contains(&&"mail".to_string())
            && [a, b].iter().any(|n| *n == "hall" || *n == "side")),
        "{es:?}"
    );
    assert_eq!(s.stats().await["log_entries"].as_u64().unwrap(), before + 1);
    // The long way round: charger → lab → hall → corner → store → mail (1 + 5 + 10 + 10 + 10 =
    // 36), and back through the hall to the lab (35).
    assert_eq!(delivery(&s, &id).await, 71.0);
    let evs = s.engine.call(|ctx| ctx.core.events_after(0)).await.unwrap();
    assert!(
        evs.iter()
            .any(|e| e.kind == "door_closed" && e.detail.as_deref() == Some("Mail_Door")),
        "{evs:?}"
    );

    // A restart replays the closed door: same map, same plan.
    let operator = s.operator.clone();
    let tokens = s.robots.clone();
    let map_before = s.get("/api/v1/map", "").await.body;
    let dir = {
        let _ = s.stop.send(true);
        let _ = s.task.await;
        s.engine.stop();
        s.dir
    };
    let mut s2 = serve(dir, options(&path)).await;
    s2.operator = operator;
    s2.robots = tokens;
    assert_eq!(s2.get("/api/v1/map", "").await.body, map_before);
    assert_eq!(delivery(&s2, &id).await, 71.0);

    // Opening it restores the short way.
    let r = s2
        .post("/api/v1/map/doors/Mail_Door/open", &s2.operator, json!({}))
        .await;
    assert_eq!(r.status, 200, "{r:?}");
    assert_eq!(door(&r.body, "Mail_Door")["closed"], false);
    assert_eq!(delivery(&s2, &id).await, 21.0);
    s2.shutdown().await;
}

#[tokio::test]
async fn bad_door_calls_are_refused_and_change_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().to_path_buf();
    let s = serve(dir, options(&path)).await;
    let map = s.get("/api/v1/map", "").await.body;
    let stats = s.stats().await["log_entries"].clone();
    let refuse = |path: &'static str, token: String| {
        let s = &s;
        async move { s.post(path, &token, json!({})).await }
    };
    // No such door: 404 with the nearest name.
    let r = refuse("/api/v1/map/doors/mail_dor/close", s.operator.clone()).await;
    assert_eq!(
        (r.status, r.body["code"].as_str()),
        (404, Some("not_found")),
        "{r:?}"
    );
    assert!(
        r.body["message"].as_str().unwrap().contains("Mail_Door"),
        "{r:?}"
    );
    // Opening an open door: 409.
    let r = refuse("/api/v1/map/doors/lab_door/open", s.operator.clone()).await;
    assert_eq!(
        (r.status, r.body["code"].as_str()),
        (409, Some("conflict")),
        "{r:?}"
    );
    // Not an operator: 401 without credentials, 403 for a person.
    let ann = s.person("ann").await;
    let r = refuse("/api/v1/map/doors/lab_door/close", String::new()).await;
    assert_eq!(r.status, 401);
    let r = refuse("/api/v1/map/doors/lab_door/close", ann).await;
    assert_eq!(r.status, 403);
    assert_eq!(s.get("/api/v1/map", "").await.body, map);
    assert_eq!(s.stats().await["log_entries"], stats);

    // Closed twice: 409. A door's edge cannot be reopened on its own (409 naming the door),
    // and opening the door leaves an edge blocked on its own blocked.
    let r = refuse("/api/v1/map/doors/lab_door/close", s.operator.clone()).await;
    assert_eq!(r.status, 200, "{r:?}");
    let r = refuse("/api/v1/map/doors/LAB_DOOR/close", s.operator.clone()).await;
    assert_eq!(
        (r.status, r.body["code"].as_str()),
        (409, Some("conflict")),
        "{r:?}"
    );
    let r = s
        .post(
            "/api/v1/map/edges/reopen",
            &s.operator,
            json!({"from": "lab", "to": "hall"}),
        )
        .await;
    assert_eq!(r.status, 409, "{r:?}");
    assert!(
        r.body["message"].as_str().unwrap().contains("lab_door"),
        "{r:?}"
    );
    let r = s
        .post(
            "/api/v1/map/edges/block",
            &s.operator,
            json!({"from": "side", "to": "hall"}),
        )
        .await;
    assert_eq!(r.status, 200, "{r:?}");
    let r = refuse("/api/v1/map/doors/lab_door/open", s.operator.clone()).await;
    assert_eq!(r.status, 200, "{r:?}");
    assert_eq!(r.body["blocked"], json!([{"from": "side", "to": "hall"}]));
    let es = edges(&r.body);
    assert!(es.contains(&("hall".into(), "lab".into())), "{es:?}");
    assert!(!es.contains(&("side".into(), "hall".into())), "{es:?}");
    s.shutdown().await;
}
