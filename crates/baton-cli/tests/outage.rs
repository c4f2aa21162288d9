//! Outages of the real `baton serve` (SIGKILL, down longer than the dead timeout, restarted on
//! the same store) count against no robot: the fleet resumes, nobody is declared dead, nothing
//! is lost and no accepted request is rejected. And a first start killed at any moment leaves
//! a data folder the next start can use (its credentials files there and working).

mod server;
use server::{free_port, wait_up};

use baton_fleet::fleet::{run_fleet, FleetOptions, SimRobot};
use rand::{Rng, SeedableRng};
use serde_json::{json, Value};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const PLACES: [&str; 12] = [
    "R101", "R102", "R103", "R104", "R201", "R202", "R203", "R204", "kitchen", "mailroom", "lab",
    "printer",
];

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

/// `baton serve` on the office map with `fleet`, at `speedup`, dead after `dead` server
/// seconds of silence.
fn spawn(data: &Path, fleet: &Path, port: u16, speedup: f64, dead: f64) -> Child {
    Command::new(env!("CARGO_BIN_EXE_baton"))
        .args(["serve", "--map"])
        .arg(examples().join("office-map.json"))
        .arg("--fleet")
        .arg(fleet)
        .arg("--data")
        .arg(data)
        .args(["--addr", &format!("127.0.0.1:{port}")])
        .args(["--speedup", &speedup.to_string()])
        .args(["--dead-timeout", &dead.to_string()])
        .args(["--sync", "normal"])
        // Clients here post faster than a person would.
        .args(["--rate-person", "off"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

async fn get(c: &reqwest::Client, url: String, token: &str) -> Value {
    c.get(url)
        .bearer_auth(token)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap()
}

fn tokens(data: &Path) -> Vec<SimRobot> {
    let text = std::fs::read_to_string(data.join("robot-tokens.json")).unwrap();
    let map: HashMap<String, String> = serde_json::from_str(&text).unwrap();
    map.into_iter()
        .map(|(id, token)| SimRobot { id, token })
        .collect()
}

/// Counts of what must never happen, from the server's own event log and request list.
async fn damage(c: &reqwest::Client, base: &str, op: &str) -> (Vec<String>, Vec<String>) {
    let robots = get(c, format!("{base}/api/v1/robots"), op).await;
    let dead: Vec<String> = robots["robots"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["status"] != "working")
        .map(|r| format!("{} {}", r["id"], r["status"]))
        .collect();
    let reqs = get(c, format!("{base}/api/v1/requests"), op).await;
    let bad: Vec<String> = reqs["requests"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| {
            r["accepted"] == true
                && ["lost", "rejected"].contains(&r["status"].as_str().unwrap_or(""))
        })
        .map(|r| format!("{} {} {}", r["id"], r["status"], r["reason"]))
        .collect();
    (dead, bad)
}

async fn person(c: &reqwest::Client, base: &str, op: &str) -> String {
    let r: Value = c
        .post(format!("{base}/api/v1/people"))
        .bearer_auth(op)
        .json(&json!({"name": "ann"}))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    r["key"].as_str().unwrap().to_string()
}

/// Posts `n` soft-window requests with idempotency keys `prefix-i`; returns how many were
/// accepted.
async fn post_requests(
    c: &reqwest::Client,
    base: &str,
    key: &str,
    prefix: &str,
    n: usize,
    rng: &mut rand::rngs::StdRng,
) -> usize {
    let mut accepted = 0;
    for i in 0..n {
        let p = PLACES[rng.gen_range(0..PLACES.len())];
        let mut d = PLACES[rng.gen_range(0..PLACES.len())];
        if d == p {
            d = "meeting";
        }
        let r = c
            .post(format!("{base}/api/v1/requests"))
            .bearer_auth(key)
            .header("Idempotency-Key", format!("{prefix}-{i}"))
            .json(&json!({"pickup": p, "dropoff": d, "window": "soft"}))
            .send()
            .await
            .unwrap();
        if r.status().as_u16() == 201 {
            accepted += 1;
        }
    }
    accepted
}

/// One run: `outages` kills, each followed by `down` of wall time before the restart.
#[allow(clippy::too_many_arguments)]
async fn outages(
    fleet_file: &Path,
    speedup: f64,
    dead: f64,
    outages: usize,
    down: Duration,
    up: Duration,
    per_round: usize,
    need_aboard: bool,
) -> usize {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let port = free_port();
    let base = format!("http://127.0.0.1:{port}");
    let c = reqwest::Client::new();
    let mut child = spawn(&data, fleet_file, port, speedup, dead);
    wait_up(&c, &base).await;
    let op = std::fs::read_to_string(data.join("operator-token"))
        .unwrap()
        .trim()
        .to_string();
    let key = person(&c, &base, &op).await;
    let fleet = FleetOptions {
        server: base.clone(),
        robots: tokens(&data),
        faults: Vec::new(),
        heartbeat: None,
        report_hops: true,
    };
    let (stop, rx) = tokio::sync::watch::channel(false);
    let fleet_task = tokio::spawn(run_fleet(fleet, rx));
    let mut rng = rand::rngs::StdRng::seed_from_u64(18);
    let mut accepted = 0;
    for k in 0..outages {
        accepted += post_requests(&c, &base, &key, &format!("r{k}"), per_round, &mut rng).await;
        tokio::time::sleep(up).await;
        if need_aboard {
            // Wait until an item is aboard a robot, so that the kill catches one there.
            let end = Instant::now() + Duration::from_secs(60);
            loop {
                let v = get(&c, format!("{base}/api/v1/requests?status=picked_up"), &op).await;
                if !v["requests"].as_array().unwrap().is_empty() {
                    break;
                }
                assert!(Instant::now() < end, "nothing was ever picked up");
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
        }
        child.kill().unwrap(); // SIGKILL
        let _ = child.wait();
        tokio::time::sleep(down).await;
        child = spawn(&data, fleet_file, port, speedup, dead);
        wait_up(&c, &base).await;
        // Robots report within a heartbeat (a quarter of the dead timeout) of the restart;
        // give them twice the dead timeout, which would have killed every one of them.
        tokio::time::sleep(Duration::from_secs_f64(2.0 * dead / speedup)).await;
        let (dead_robots, bad) = damage(&c, &base, &op).await;
        if !(dead_robots.is_empty() && bad.is_empty()) {
            let robots = get(&c, format!("{base}/api/v1/robots"), &op).await;
            let clock = get(&c, format!("{base}/api/v1/clock"), &op).await;
            panic!("outage {k}: {dead_robots:?} {bad:?}\nrobots {robots}\nclock {clock}");
        }
    }
    // After the last restart the fleet goes on delivering.
    let delivered_before = get(&c, format!("{base}/api/v1/stats"), &op).await;
    let end = Instant::now() + Duration::from_secs(60);
    loop {
        let now = get(&c, format!("{base}/api/v1/stats"), &op).await;
        if now != delivered_before && now.to_string().contains("delivered") {
            break;
        }
        assert!(
            Instant::now() < end,
            "nothing moved after the last restart: {now}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let evs = c
        .get(format!("{base}/api/v1/requests"))
        .bearer_auth(&op)
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(!evs.contains("\"lost\""), "{evs}");
    let _ = stop.send(true);
    let _ = fleet_task.await;
    child.kill().unwrap();
    let _ = child.wait();
    accepted
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_kill_with_an_item_aboard_and_a_long_outage_loses_nothing() {
    // Five times real time, dead after 6 server seconds of silence, down 10 s of wall time
    // (50 server seconds) with an item aboard.
    let fleet = examples().join("office-fleet.json");
    let n = outages(
        &fleet,
        5.0,
        6.0,
        1,
        Duration::from_secs(10),
        Duration::from_millis(500),
        3,
        true,
    )
    .await;
    assert_eq!(n, 3);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn ten_outages_of_a_busy_fleet_at_ten_times_real_time_lose_nothing() {
    // Twelve robots, 300 requests in ten rounds, each round ended by a SIGKILL and an outage
    // of 2 s of wall time (20 server seconds, twice the dead timeout).
    let dir = tempfile::tempdir().unwrap();
    let robots: Vec<Value> = (1..=12)
        .map(|i| {
            json!({"id": format!("bot-{i}"), "start": "dock", "end": "dock",
                   "capacity": 2, "speed": 0.7, "budget": 10})
        })
        .collect();
    let fleet = dir.path().join("fleet.json");
    let base: Value = serde_json::from_str(
        &std::fs::read_to_string(examples().join("office-fleet.json")).unwrap(),
    )
    .unwrap();
    let doc = json!({"params": base["params"], "robots": robots});
    std::fs::write(&fleet, doc.to_string()).unwrap();
    let n = outages(
        &fleet,
        10.0,
        10.0,
        10,
        Duration::from_secs(2),
        Duration::from_millis(300),
        30,
        false,
    )
    .await;
    assert_eq!(n, 300, "every request accepted (soft windows)");
}

#[test]
fn a_first_start_killed_at_any_moment_leaves_a_usable_data_folder() {
    let rt = tokio::runtime::Runtime::new().unwrap();
    let c = reqwest::Client::new();
    let fleet = examples().join("office-fleet.json");
    let mut rng = rand::rngs::StdRng::seed_from_u64(30);
    for k in 0..30 {
        let dir = tempfile::tempdir().unwrap();
        let data = dir.path().join("data");
        let port = free_port();
        let mut child = spawn(&data, &fleet, port, 1.0, 60.0);
        std::thread::sleep(Duration::from_millis(rng.gen_range(2..60)));
        child.kill().unwrap();
        let _ = child.wait();
        let mut child = spawn(&data, &fleet, port, 1.0, 60.0);
        let base = format!("http://127.0.0.1:{port}");
        rt.block_on(async {
            wait_up(&c, &base).await;
            let op = std::fs::read_to_string(data.join("operator-token"))
                .unwrap_or_else(|e| panic!("kill {k}: no operator token: {e}"));
            let me = c
                .get(format!("{base}/api/v1/me"))
                .bearer_auth(op.trim())
                .send()
                .await
                .unwrap();
            assert_eq!(
                me.status().as_u16(),
                200,
                "kill {k}: the operator token works"
            );
            let robots = tokens(&data);
            assert_eq!(robots.len(), 4, "kill {k}");
            #[cfg(unix)]
            for f in [
                "baton.db",
                "baton.db-wal",
                "operator-token",
                "robot-tokens.json",
            ] {
                use std::os::unix::fs::PermissionsExt;
                let mode = std::fs::metadata(data.join(f))
                    .unwrap_or_else(|e| panic!("kill {k}: {f}: {e}"))
                    .permissions()
                    .mode();
                assert_eq!(mode & 0o777, 0o600, "kill {k}: {f} is {:o}", mode & 0o777);
            }
            for r in robots {
                let plan = c
                    .get(format!("{base}/api/v1/robots/{}/plan", r.id))
                    .bearer_auth(&r.token)
                    .send()
                    .await
                    .unwrap();
                assert_eq!(
                    plan.status().as_u16(),
                    200,
                    "kill {k}: {}'s token works",
                    r.id
                );
            }
        });
        child.kill().unwrap();
        let _ = child.wait();
    }
}
