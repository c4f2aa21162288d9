//! What the bridge does with messages it must not believe, a broker that goes away, and the
//! operator's pause, resume and decommission.

mod common;

use common::{agv, baton, instants_to, status, Mosquitto};
use serde_json::{json, Value};
use std::time::Duration;

const MAP: &str = r#"{"kind": "grid", "width": 10, "height": 10, "block": 1}"#;

fn fleet(robots: &[(&str, &str)]) -> Value {
    let p = json!([{"key": "stationType", "value": "floor"}, {"key": "loadType", "value": "EPAL"},
                   {"key": "duration", "value": 1}]);
    let robots: Vec<Value> = robots
        .iter()
        .map(|(id, start)| {
            json!({"id": id, "start": start, "end": start, "capacity": 1, "speed": 1, "budget": 0,
                   "vda5050": {"serialNumber": id, "pick": p, "drop": p}})
        })
        .collect();
    json!({"vda5050": {"mapId": "test", "manufacturer": "baton-test"},
           "params": {"windows": "soft", "k_late": 1, "distance_cost": 1, "transfer_cost": 5,
                      "robot_fixed_cost": 0, "retrieve_duration": 2, "deliver_duration": 2,
                      "transfer_duration": 4},
           "robots": robots})
}

/// A state of vehicle `serial` standing at `node` (map position `x`, `y`).
fn state(mf: &str, serial: &str, header_id: u32, node: &str, x: f64, y: f64) -> Value {
    json!({
        "headerId": header_id, "timestamp": baton_vda5050::timestamp::now(), "version": "2.0.0",
        "manufacturer": mf, "serialNumber": serial, "orderId": "", "orderUpdateId": 0,
        "lastNodeId": node, "lastNodeSequenceId": 0, "driving": false,
        "operatingMode": "AUTOMATIC", "nodeStates": [], "edgeStates": [],
        "agvPosition": {"x": x, "y": y, "theta": 0.0, "mapId": "test", "positionInitialized": true},
        "actionStates": [], "batteryState": {"batteryCharge": 90.0, "charging": false},
        "errors": [], "safetyState": {"eStop": "NONE", "fieldViolation": false}
    })
}

async fn publisher(broker: &Mosquitto) -> rumqttc::AsyncClient {
    let mo = rumqttc::MqttOptions::new(format!("fake-{}", broker.port), "127.0.0.1", broker.port);
    let (client, mut el) = rumqttc::AsyncClient::new(mo, 100);
    tokio::spawn(async move {
        loop {
            if el.poll().await.is_err() {
                tokio::time::sleep(Duration::from_millis(100)).await;
            }
        }
    });
    client
}

async fn publish(c: &rumqttc::AsyncClient, topic: &str, payload: impl Into<Vec<u8>>) {
    c.publish(topic, rumqttc::QoS::AtMostOnce, false, payload.into())
        .await
        .unwrap();
    tokio::time::sleep(Duration::from_millis(150)).await;
}

async fn count(b: &common::Baton, name: &str) -> u64 {
    status(b).await["counts"][name].as_u64().unwrap_or(0)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_messages_are_counted_and_ignored() {
    let broker = Mosquitto::start();
    let b = baton(MAP, &fleet(&[("A", "0,0")]), 1.0, &broker).await;
    let c = publisher(&broker).await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let t = "uagv/v2/baton-test/A/state";
    publish(
        &c,
        t,
        state("baton-test", "A", 5, "0,0", 0.0, 0.0).to_string(),
    )
    .await;
    b.wait_for("/api/v1/vda5050", 5.0, |s| {
        s["counts"]["states_applied"] == 1
    })
    .await;
    let before = b.get("/api/v1/robots/A").await;
    let ops_before = b.engine.call(|ctx| ctx.core.ops_applied()).await.unwrap();

    publish(&c, t, "this is not JSON").await;
    let mut no_driving = state("baton-test", "A", 6, "1,0", 1.0, 0.0);
    no_driving.as_object_mut().unwrap().remove("driving");
    publish(&c, t, no_driving.to_string()).await;
    let mut wrong_enum = state("baton-test", "A", 7, "1,0", 1.0, 0.0);
    wrong_enum["operatingMode"] = json!("TURBO");
    publish(&c, t, wrong_enum.to_string()).await;
    publish(
        &c,
        "uagv/v2/baton-test/ZZZ/state",
        state("baton-test", "ZZZ", 1, "1,0", 1.0, 0.0).to_string(),
    )
    .await;
    publish(
        &c,
        "uagv/v2/other/A/state",
        state("other", "A", 8, "1,0", 1.0, 0.0).to_string(),
    )
    .await;
    publish(&c, t, state("other", "A", 9, "1,0", 1.0, 0.0).to_string()).await;
    // Not above the last headerId seen (5).
    publish(
        &c,
        t,
        state("baton-test", "A", 5, "1,0", 1.0, 0.0).to_string(),
    )
    .await;
    // A claim that does not hold: at 9,9 a moment after standing at 0,0.
    publish(
        &c,
        t,
        state("baton-test", "A", 10, "9,9", 9.0, 9.0).to_string(),
    )
    .await;
    let st = b
        .wait_for("/api/v1/vda5050", 5.0, |s| {
            s["counts"]["report_refused"] == 1
        })
        .await;
    let counts = &st["counts"];
    assert_eq!(counts["not_json"], 1, "{st}");
    assert_eq!(counts["schema"], 2, "{st}");
    assert_eq!(counts["unknown_vehicle"], 1, "{st}");
    assert_eq!(counts["wrong_manufacturer"], 2, "{st}");
    assert_eq!(counts["stale_header"], 1, "{st}");
    assert_eq!(counts["report_refused"], 1, "{st}");
    assert_eq!(
        counts["states_applied"], 2,
        "only the first state and the refused claim reached the server: {st}"
    );
    let after = b.get("/api/v1/robots/A").await;
    assert_eq!(after["node"], before["node"], "{after}");
    assert_eq!(after["node"], "0,0");
    assert_eq!(
        after["last_heard"], before["last_heard"],
        "a refused claim is not a heartbeat: {after}"
    );
    let ops_after = b.engine.call(|ctx| ctx.core.ops_applied()).await.unwrap();
    assert_eq!(ops_after, ops_before, "nothing was applied");
    // The bridge still works: a good state is taken.
    publish(
        &c,
        t,
        state("baton-test", "A", 11, "0,0", 0.0, 0.0).to_string(),
    )
    .await;
    b.wait_for("/api/v1/vda5050", 5.0, |s| {
        s["counts"]["states_applied"] == 3
    })
    .await;
    assert_eq!(count(&b, "states_applied").await, 3);
    b.shutdown().await;
}

/// The broker goes away for longer than the dead timeout and comes back: nobody is declared
/// dead, the robots are unreachable and then reachable, the orders are sent again, and every
/// item is delivered (the re-plans after the outage cancel orders, the case of
/// `crate::strays`: a pick the vehicle runs after its order was cancelled is put back).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_broker_restart_declares_nobody_dead_and_orders_are_sent_again() {
    let mut broker = Mosquitto::start();
    let seen = common::observe(&broker).await;
    let lapse = 10.0;
    let _a = agv(&broker, "A", 0.0, 0.0, "0,0", 1.0, lapse);
    let _b = agv(&broker, "B", 9.0, 9.0, "9,9", 1.0, lapse);
    let b = baton(MAP, &fleet(&[("A", "0,0"), ("B", "9,9")]), lapse, &broker).await;
    let mut ids = Vec::new();
    for (p, d) in [
        ("0,9", "9,0"),
        ("9,0", "0,9"),
        ("5,5", "0,0"),
        ("2,7", "7,2"),
    ] {
        let (code, r) = b
            .post(
                "/api/v1/requests",
                json!({"pickup": p, "dropoff": d, "window": "soft"}),
            )
            .await;
        assert_eq!(code, 201, "{r}");
        ids.push(r["id"].as_str().unwrap().to_string());
    }
    tokio::time::sleep(Duration::from_millis(800)).await;
    let published_before = count(&b, "published").await;
    // Down for 8 wall seconds: 80 server seconds, past the 60 s dead timeout.
    broker.stop();
    tokio::time::sleep(Duration::from_secs(8)).await;
    broker.restart();
    tokio::time::sleep(Duration::from_secs(5)).await;
    let events = b.engine.call(|ctx| ctx.core.events_after(0)).await.unwrap();
    let kinds: Vec<&str> = events.iter().map(|e| e.kind.as_str()).collect();
    assert!(
        !kinds.contains(&"robot_dead"),
        "nobody declared dead: {kinds:?}"
    );
    assert!(
        kinds.contains(&"robots_unreachable") && kinds.contains(&"robots_reachable"),
        "{kinds:?}"
    );
    let st = status(&b).await;
    assert!(st["counts"]["broker_lost"].as_u64() >= Some(1), "{st}");
    assert!(
        count(&b, "published").await > published_before,
        "orders sent again: {st}"
    );
    let all = loop_until_delivered(&b, &ids, 120.0).await;
    for v in &all {
        assert_eq!(v["status"], "delivered", "{v}\n{}", status(&b).await);
    }
    let report = b.check_history().await;
    assert!(report.is_valid(), "{report:?}");
    assert!(seen.lock().unwrap().invalid.is_empty());
    b.shutdown().await;
}

/// The requests once each is delivered.
async fn loop_until_delivered(b: &common::Baton, ids: &[String], secs: f64) -> Vec<Value> {
    common::requests_settled(b, ids, secs, &["delivered"]).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pause_resume_and_decommission_become_instant_actions() {
    let broker = Mosquitto::start();
    let seen = common::observe(&broker).await;
    let lapse = 4.0;
    let _a = agv(&broker, "A", 0.0, 0.0, "0,0", 1.0, lapse);
    let b = baton(MAP, &fleet(&[("A", "0,0")]), lapse, &broker).await;
    let (code, r) = b
        .post(
            "/api/v1/requests",
            json!({"pickup": "9,0", "dropoff": "9,9", "window": "soft"}),
        )
        .await;
    assert_eq!(code, 201, "{r}");
    let id = r["id"].as_str().unwrap().to_string();
    b.wait_for("/api/v1/robots/A", 20.0, |r| r["moving"] == true)
        .await;
    let (code, v) = b.post("/api/v1/robots/A/pause", json!({})).await;
    assert_eq!(code, 200, "{v}");
    tokio::time::sleep(Duration::from_millis(800)).await;
    let (code, v) = b.post("/api/v1/robots/A/resume", json!({})).await;
    assert_eq!(code, 200, "{v}");
    let v = loop_until_delivered(&b, std::slice::from_ref(&id), 60.0).await;
    assert_eq!(v[0]["status"], "delivered", "{v:?}");
    let (code, v) = b.post("/api/v1/robots/A/decommission", json!({})).await;
    assert_eq!(code, 200, "{v}");
    tokio::time::sleep(Duration::from_millis(800)).await;
    let kinds: Vec<String> = instants_to(&seen, "A")
        .iter()
        .map(|m| {
            m["instantActions"][0]["actionType"]
                .as_str()
                .unwrap_or("")
                .to_string()
        })
        .collect();
    let pos = |k: &str| kinds.iter().position(|x| x == k);
    let (p, s) = (pos("startPause"), pos("stopPause"));
    assert!(
        p.is_some() && s.is_some() && p < s,
        "startPause then stopPause: {kinds:?}"
    );
    assert!(
        kinds.last().map(String::as_str) == Some("cancelOrder"),
        "decommission cancels: {kinds:?}"
    );
    let report = b.check_history().await;
    assert!(report.is_valid(), "{report:?}");
    b.shutdown().await;
}

/// A FATAL error in a vehicle's state puts the robot out of service: declared dead, its work
/// re-planned onto another robot; once its states carry no FATAL error it works again.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_fatal_error_takes_the_robot_out_of_service_until_it_clears() {
    let broker = Mosquitto::start();
    let b = baton(MAP, &fleet(&[("A", "0,0"), ("B", "9,9")]), 1.0, &broker).await;
    let c = publisher(&broker).await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let (ta, tb) = ("uagv/v2/baton-test/A/state", "uagv/v2/baton-test/B/state");
    publish(
        &c,
        ta,
        state("baton-test", "A", 1, "0,0", 0.0, 0.0).to_string(),
    )
    .await;
    publish(
        &c,
        tb,
        state("baton-test", "B", 1, "9,9", 9.0, 9.0).to_string(),
    )
    .await;
    b.wait_for("/api/v1/vda5050", 5.0, |s| {
        s["counts"]["states_applied"] == 2
    })
    .await;
    let (code, r) = b
        .post(
            "/api/v1/requests",
            json!({"pickup": "1,0", "dropoff": "2,0", "window": "soft"}),
        )
        .await;
    assert_eq!(code, 201, "{r}");
    let id = r["id"].as_str().unwrap().to_string();
    let path = format!("/api/v1/requests/{id}");
    let before = b.get(&path).await;
    assert_eq!(
        before["robots"],
        json!(["A"]),
        "the nearby robot takes it: {before}"
    );

    let mut fatal = state("baton-test", "A", 2, "0,0", 0.0, 0.0);
    fatal["errors"] = json!([{"errorType": "driveFault", "errorLevel": "FATAL",
                              "errorDescription": "motor controller", "errorReferences": []}]);
    publish(&c, ta, fatal.to_string()).await;
    let dead = b
        .wait_for("/api/v1/robots/A", 5.0, |r| r["status"] == "dead")
        .await;
    assert_eq!(dead["status"], "dead", "{dead}");
    let moved = b
        .wait_for(&path, 5.0, |r| r["robots"] == json!(["B"]))
        .await;
    assert_eq!(moved["robots"], json!(["B"]), "re-planned onto B: {moved}");

    publish(
        &c,
        ta,
        state("baton-test", "A", 3, "0,0", 0.0, 0.0).to_string(),
    )
    .await;
    let back = b
        .wait_for("/api/v1/robots/A", 5.0, |r| r["status"] == "working")
        .await;
    assert_eq!(back["status"], "working", "the error cleared: {back}");
    b.shutdown().await;
}
