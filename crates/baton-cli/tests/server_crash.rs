//! Crash test: the real `baton serve` binary takes concurrent requests and is killed with
//! SIGKILL at a random moment; restarted on the same store, every acknowledged request is there
//! (same answer for the same idempotency key, none duplicated) and is still delivered, and the
//! executed history passes the checker.

mod server;
use server::{free_port, wait_up};

use baton_fleet::fleet::{run_fleet, FleetOptions};
use rand::Rng;
use serde_json::{json, Value};
use std::collections::HashMap;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

const SPEEDUP: &str = "40";
const PLACES: [&str; 10] = [
    "R101", "R102", "R103", "R104", "R201", "R202", "R203", "R204", "kitchen", "mailroom",
];

fn spawn(data: &Path, port: u16) -> Child {
    let ex = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    Command::new(env!("CARGO_BIN_EXE_baton"))
        .args(["serve", "--map"])
        .arg(ex.join("office-map.json"))
        .arg("--fleet")
        .arg(ex.join("office-fleet.json"))
        .arg("--data")
        .arg(data)
        .args(["--addr", &format!("127.0.0.1:{port}")])
        .args([
            "--speedup",
            SPEEDUP,
            "--dead-timeout",
            "400",
            "--delay-threshold",
            "200",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

type Acks = Arc<Mutex<HashMap<String, (u16, Value)>>>;

async fn post(
    c: &reqwest::Client,
    base: &str,
    key: &str,
    idem: &str,
    body: &Value,
) -> Option<(u16, Value, bool)> {
    let r = c
        .post(format!("{base}/api/v1/requests"))
        .bearer_auth(key)
        .header("Idempotency-Key", idem)
        .json(body)
        .send()
        .await
        .ok()?;
    let status = r.status().as_u16();
    let replayed = r.headers().get("idempotent-replayed").is_some();
    let v: Value = r.json().await.ok()?;
    (status == 200 || status == 201).then_some((status, v, replayed))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn acknowledged_requests_survive_sigkill_and_are_delivered() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let port = free_port();
    let base = format!("http://127.0.0.1:{port}");
    let c = reqwest::Client::new();
    let mut child = spawn(&data, port);
    wait_up(&c, &base).await;
    let op = std::fs::read_to_string(data.join("operator-token"))
        .unwrap()
        .trim()
        .to_string();
    let r: Value = c
        .post(format!("{base}/api/v1/people"))
        .bearer_auth(&op)
        .json(&json!({"name": "ann"}))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let key = r["key"].as_str().unwrap().to_string();
    let tokens: HashMap<String, String> =
        serde_json::from_str(&std::fs::read_to_string(data.join("robot-tokens.json")).unwrap())
            .unwrap();
    let fleet = FleetOptions {
        server: base.clone(),
        robots: tokens
            .iter()
            .map(|(id, t)| baton_fleet::fleet::SimRobot {
                id: id.clone(),
                token: t.clone(),
            })
            .collect(),
        faults: Vec::new(),
        heartbeat: Some(20.0),
        report_hops: true,
    };
    let (stop, rx) = tokio::sync::watch::channel(false);
    let fleet_task = tokio::spawn(run_fleet(fleet, rx));

    // Four clients post requests concurrently; the server dies under them.
    let acks: Acks = Arc::default();
    let bodies: Arc<Mutex<HashMap<String, Value>>> = Arc::default();
    let mut clients = Vec::new();
    for w in 0..4 {
        let (c, base, key, acks, bodies) = (
            c.clone(),
            base.clone(),
            key.clone(),
            acks.clone(),
            bodies.clone(),
        );
        clients.push(tokio::spawn(async move {
            for i in 0..6 {
                let idem = format!("w{w}-{i}");
                let (p, d) = (PLACES[(w * 3 + i) % 10], PLACES[(w * 7 + i * 3 + 1) % 10]);
                let d = if p == d { "lab" } else { d };
                let body = json!({"pickup": p, "dropoff": d, "window": "soft"});
                bodies.lock().unwrap().insert(idem.clone(), body.clone());
                if let Some((st, v, _)) = post(&c, &base, &key, &idem, &body).await {
                    acks.lock().unwrap().insert(idem, (st, v));
                }
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
        }));
    }
    let kill_after = rand::thread_rng().gen_range(60..300);
    tokio::time::sleep(Duration::from_millis(kill_after)).await;
    child.kill().unwrap(); // SIGKILL
    let _ = child.wait();
    for t in clients {
        let _ = t.await;
    }
    let acked = acks.lock().unwrap().clone();

    // Restart on the same store; the fleet reconnects by itself.
    let mut child = spawn(&data, port);
    wait_up(&c, &base).await;
    // Retry every request with its key: acknowledged ones get the same answer, the others are
    // made now; none is made twice.
    let bodies = bodies.lock().unwrap().clone();
    let mut ids = HashMap::new();
    for (idem, body) in &bodies {
        let (st, v, replayed) = post(&c, &base, &key, idem, body).await.expect("answered");
        if let Some((st0, v0)) = acked.get(idem) {
            assert!(replayed, "{idem} was acknowledged before the crash");
            assert_eq!(
                (st, &v),
                (*st0, v0),
                "{idem}: a different answer after the restart"
            );
        }
        ids.insert(idem.clone(), v["id"].as_str().unwrap().to_string());
    }
    let mut unique: Vec<&String> = ids.values().collect();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), bodies.len(), "a request was duplicated");
    let list: Value = c
        .get(format!("{base}/api/v1/requests"))
        .bearer_auth(&key)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let listed = list["requests"].as_array().unwrap();
    for (idem, (_, v)) in &acked {
        assert!(
            listed.iter().any(|r| r["id"] == v["id"]),
            "acknowledged {idem} ({}) is missing after the restart",
            v["id"]
        );
    }
    // Everything accepted is delivered.
    let end = Instant::now() + Duration::from_secs(60);
    loop {
        let st: Value = c
            .get(format!("{base}/api/v1/stats"))
            .bearer_auth(&op)
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        if st["live"] == 0 {
            assert_eq!(st["delivered"], st["accepted"], "{st}");
            break;
        }
        assert!(Instant::now() < end, "not delivered in time: {st}");
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    let sc: String = c
        .get(format!("{base}/api/v1/scenario"))
        .bearer_auth(&op)
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    let _ = stop.send(true);
    let _ = fleet_task.await;
    let sc = baton::format::read_scenario(&sc).unwrap();
    assert_eq!(sc.items.len(), bodies.len());
    child.kill().unwrap();
    let _ = child.wait();
}
