//! End to end over loopback: a server, the simulated fleet driving against its HTTP API, a stream
//! of requests; every accepted item delivered and the executed history valid for the checker.
//! Then the same with a robot killed mid-run.

mod common;

use baton_fleet::fleet::{run_fleet, Fault, FleetOptions};
use common::{fleet_idle, start, TestServer};
use serde_json::json;
use std::time::Duration;

const SPEEDUP: f64 = 40.0;

const TRIPS: [(&str, &str); 10] = [
    ("mailroom", "R204"),
    ("kitchen", "R101"),
    ("R103", "reception"),
    ("printer", "R102"),
    ("lab", "R201"),
    ("meeting", "mailroom"),
    ("R202", "kitchen"),
    ("R104", "R203"),
    ("reception", "lab"),
    ("R201", "printer"),
];

fn fleet(s: &TestServer, faults: Vec<Fault>) -> FleetOptions {
    FleetOptions {
        server: s.base.clone(),
        robots: s.robots.clone(),
        faults,
        heartbeat: None,
        report_hops: true,
    }
}

async fn post_stream(s: &TestServer, key: &str) -> Vec<String> {
    let mut ids = Vec::new();
    for (i, (p, d)) in TRIPS.iter().enumerate() {
        let r = s
            .post(
                "/api/v1/requests",
                key,
                json!({"pickup": p, "dropoff": d, "window": "soft"}),
            )
            .await;
        assert!(r.status == 201 || r.status == 200, "{r:?}");
        if r.status == 201 {
            ids.push(r.body["id"].as_str().unwrap().to_string());
        }
        // A request every 10 server seconds.
        tokio::time::sleep(Duration::from_secs_f64(10.0 / SPEEDUP)).await;
        let _ = i;
    }
    ids
}

async fn settle(s: &TestServer) -> serde_json::Value {
    let end = std::time::Instant::now() + Duration::from_secs(60);
    loop {
        let st = s.stats().await;
        if st["live"] == 0 && fleet_idle(s).await {
            return st;
        }
        assert!(std::time::Instant::now() < end, "not settled: {st}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_accepted_item_is_delivered_and_the_history_checks() {
    let s = start(SPEEDUP).await;
    let key = s.person("ann").await;
    let (stop, rx) = tokio::sync::watch::channel(false);
    let f = tokio::spawn(run_fleet(fleet(&s, Vec::new()), rx));
    let ids = post_stream(&s, &key).await;
    assert_eq!(ids.len(), TRIPS.len(), "soft windows: everything accepted");
    let st = settle(&s).await;
    // Give robots a moment to report standing at their dock.
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(st["delivered"], TRIPS.len());
    for id in &ids {
        let r = s.get(&format!("/api/v1/requests/{id}"), &key).await;
        assert_eq!(r.body["status"], "delivered", "{id}: {:?}", r.body);
    }
    let report = s.check_history().await;
    assert!(report.is_valid(), "{report}");
    assert_eq!(report.summary.delivered, TRIPS.len());
    let _ = stop.send(true);
    let outs = f.await.unwrap().unwrap();
    assert!(outs.iter().map(|o| o.actions).sum::<usize>() >= 2 * TRIPS.len());
    s.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_robot_killed_mid_run_loses_what_it_holds_and_the_rest_is_replanned() {
    let s = start(SPEEDUP).await;
    let key = s.person("ann").await;
    // bot-1 dies 90 server seconds in, usually with an item aboard.
    let faults = vec![Fault::Dead {
        robot: "bot-1".into(),
        at: 90.0,
    }];
    let (stop, rx) = tokio::sync::watch::channel(false);
    let f = tokio::spawn(run_fleet(fleet(&s, faults), rx));
    let ids = post_stream(&s, &key).await;
    let st = settle(&s).await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    let bot1 = s.robot_view("bot-1").await;
    assert_eq!(bot1["status"], "dead", "{bot1}");
    let lost = st["lost"].as_u64().unwrap() as usize;
    let delivered = st["delivered"].as_u64().unwrap() as usize;
    assert_eq!(lost + delivered, ids.len(), "{st}");
    let report = s.check_history().await;
    assert!(report.is_valid(), "{report}");
    let h = s.get("/api/v1/history", &s.operator).await.body;
    assert_eq!(h["lost"].as_array().map_or(0, Vec::len), lost);
    let dead = h["robots"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["id"] == "bot-1")
        .unwrap();
    assert!(dead["died_at"].as_f64().is_some());
    let _ = stop.send(true);
    let _ = f.await;
    s.shutdown().await;
}
