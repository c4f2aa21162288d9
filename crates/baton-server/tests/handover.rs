//! A hand-over over the real API: two simulated robots whose routes cross, an item whose pickup
//! lies on one route and dropoff on the other, and heartbeats so rare that only the robots'
//! own reports can tell the server where they stand. The first robot at the meeting point must
//! say it is there, or its partner never learns it can hand over (before the fix the robot
//! waited for its next heartbeat, which the load benchmark showed as ten server minutes at
//! every hand-over).

mod common;

use baton_fleet::fleet::{run_fleet, FleetOptions};
use common::{serve, TestServer};
use serde_json::json;
use std::time::{Duration, Instant};

const SPEEDUP: f64 = 20.0;

/// A on row 5 from (0,5) to (10,5), B on column 5 from (5,0) to (5,10), one block a second;
/// the item from (2,5) to (5,8). A alone: 16 + 10 blocks; a hand-over at (5,5), where both
/// arrive at 5 s: 10 + 10 blocks and one transfer (price 4).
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

async fn crossing() -> TestServer {
    let dir = tempfile::tempdir().unwrap();
    let sc = baton::format::read_scenario(CROSSING).unwrap();
    let mut o = baton_server::Options::new(dir.path(), sc);
    o.durability = baton_server::Durability::Normal;
    o.settings.speedup = SPEEDUP;
    o.tick = Duration::from_millis(50);
    serve(dir, o).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_first_robot_at_a_meeting_point_says_so_and_the_hand_over_happens() {
    let s = crossing().await;
    let key = s.person("ann").await;
    let r = s
        .post(
            "/api/v1/requests",
            &key,
            json!({"pickup": "2,5", "dropoff": "5,8", "window": "soft"}),
        )
        .await;
    assert_eq!(r.status, 201, "{r:?}");
    assert_eq!(
        r.body["robots"],
        json!(["A", "B"]),
        "a hand-over is planned: {r:?}"
    );
    let id = r.body["id"].as_str().unwrap().to_string();
    let (stop, rx) = tokio::sync::watch::channel(false);
    let fleet = FleetOptions {
        server: s.base.clone(),
        robots: s.robots.clone(),
        faults: Vec::new(),
        // A heartbeat every 10⁶ server seconds: never, in this test.
        heartbeat: Some(1e6),
        report_hops: false,
    };
    let f = tokio::spawn(run_fleet(fleet, rx));
    // Both robots reach (5,5) about 5 server seconds (0.25 s of wall time) after they start,
    // and the item is at (5,8) 3 s later: allow ten times that.
    let end = Instant::now() + Duration::from_secs_f64(10.0 * 8.0 / SPEEDUP + 2.0);
    loop {
        let v = s.get(&format!("/api/v1/requests/{id}"), &key).await.body;
        if v["status"] == "delivered" {
            assert_eq!(v["handovers"], 1, "{v}");
            break;
        }
        assert!(Instant::now() < end, "not delivered in time: {v}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let report = s.check_history().await;
    assert!(report.is_valid(), "{report}");
    assert_eq!(report.summary.transfers, 1);
    let _ = stop.send(true);
    let _ = f.await;
    s.shutdown().await;
}
