//! The bridge under load: 100 virtual AGVs of `vda-5050-lib` (one process) on a 30 × 30 grid
//! publishing state at 1 Hz through a real Mosquitto broker, with requests arriving so they
//! drive, pick and drop. Prints the bridge's processing time per state message (from arrival
//! to the report applied and committed and the answering orders published): p50, p99, max.
//!
//! `cargo bench -p baton-vda5050 --bench load` (needs mosquitto and `npm ci --prefix
//! tests/vda5050`, which scripts/test installs). `BATON_LOAD_SECONDS` sets the run (default 60).

#[path = "../tests/common/mod.rs"]
mod common;

use rand::{Rng, SeedableRng};
use serde_json::{json, Value};
use std::time::{Duration, Instant};

const ROBOTS: usize = 100;
const SIDE: u32 = 30;

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let seconds: f64 = std::env::var("BATON_LOAD_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0);
    let broker = common::Mosquitto::start();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut list = Vec::new();
    let mut robots = Vec::new();
    let p = json!([{"key": "stationType", "value": "floor"}, {"key": "loadType", "value": "EPAL"},
                   {"key": "duration", "value": 1}]);
    for i in 0..ROBOTS {
        let (x, y) = (rng.gen_range(0..=SIDE), rng.gen_range(0..=SIDE));
        let id = format!("v{i:03}");
        let node = format!("{x},{y}");
        list.push(
            json!({"serialNumber": id, "x": x, "y": y, "theta": 0, "speed": 1, "lastNodeId": node}),
        );
        robots.push(
            json!({"id": id, "start": node, "capacity": 1, "speed": 1, "budget": 5,
                           "vda5050": {"serialNumber": id, "pick": p, "drop": p}}),
        );
    }
    let fleet = json!({"vda5050": {"mapId": "test", "manufacturer": "baton-test"},
        "params": {"windows": "soft", "k_late": 1, "distance_cost": 1, "transfer_cost": 5,
                   "robot_fixed_cost": 0, "retrieve_duration": 2, "deliver_duration": 2, "transfer_duration": 4},
        "robots": robots});
    let _agvs = common::agvs(&broker, &Value::Array(list), 1.0, "fleet");
    let map = format!(r#"{{"kind": "grid", "width": {SIDE}, "height": {SIDE}, "block": 1}}"#);
    let b = common::baton(&map, &fleet, 1.0, &broker).await;
    let start = Instant::now();
    let mut posted = 0;
    while start.elapsed().as_secs_f64() < seconds {
        let node = |rng: &mut rand_chacha::ChaCha8Rng| {
            format!("{},{}", rng.gen_range(0..=SIDE), rng.gen_range(0..=SIDE))
        };
        let (pu, dr) = (node(&mut rng), node(&mut rng));
        let (code, _) = b
            .post(
                "/api/v1/requests",
                json!({"pickup": pu, "dropoff": dr, "window": "soft"}),
            )
            .await;
        posted += usize::from(code == 201);
        tokio::time::sleep(Duration::from_millis(500)).await;
    }
    let st = common::status(&b).await;
    let p = &st["processing"];
    println!(
        "bridge load: {ROBOTS} virtual AGVs at 1 Hz for {seconds:.0} s, {posted} requests: {} state messages, processing p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms",
        p["count"], p["p50_ms"].as_f64().unwrap_or(0.0), p["p99_ms"].as_f64().unwrap_or(0.0), p["max_ms"].as_f64().unwrap_or(0.0)
    );
    println!("counts: {}", st["counts"]);
    let t = b.engine.times();
    let show = |name: &str, o: &baton_server::engine::OpTime| {
        println!(
            "engine {name}: {} × mean {:.2} ms, max {:.2} ms",
            o.count,
            1e3 * o.seconds / o.count.max(1) as f64,
            1e3 * o.max
        )
    };
    for (k, o) in &t.ops {
        show(k, o);
    }
    show("commits", &t.commits);
    show("batches", &t.batches);
    b.shutdown().await;
}
