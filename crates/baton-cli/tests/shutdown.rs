//! Graceful shutdown of the real `baton serve`: with two event streams and a robot's long-poll
//! open and robots at work, SIGINT (and SIGTERM) end the process within 5 s with status 0; the
//! shutdown declares nobody dead, and a restart on the same data folder finds every robot alive
//! and no request lost or rejected. Once with `--demo` (its own fleet and requests in the
//! process), once with a map and fleet file and the fleet driving from this test.

mod server;
use server::{free_port, wait_up};

use baton_fleet::fleet::{run_fleet, FleetOptions, SimRobot};
use serde_json::{json, Value};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// The bound: a signalled server is gone within 5 s.
const EXIT_BOUND: Duration = Duration::from_secs(5);

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

/// `--map` and `--fleet` of the office floor's example files, then `extra`.
fn office_args(extra: &[&str]) -> Vec<String> {
    let ex = examples();
    let mut args = vec![
        "--map".to_string(),
        ex.join("office-map.json").display().to_string(),
        "--fleet".to_string(),
        ex.join("office-fleet.json").display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

/// `baton serve` on `port` with `args`, its stderr appended to DIR/../serve.log.
fn spawn(data: &Path, port: u16, args: &[String]) -> Child {
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(data.with_extension("log"))
        .unwrap();
    Command::new(env!("CARGO_BIN_EXE_baton"))
        .arg("serve")
        .args(args)
        .arg("--data")
        .arg(data)
        .args(["--addr", &format!("127.0.0.1:{port}")])
        .stdout(Stdio::null())
        .stderr(Stdio::from(log))
        .spawn()
        .unwrap()
}

fn log_of(data: &Path) -> String {
    std::fs::read_to_string(data.with_extension("log")).unwrap_or_default()
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .arg(format!("-{name}"))
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(ok.success(), "kill -{name} failed");
}

/// Waits for the child to exit, at most a little past `EXIT_BOUND` (then kills it).
async fn wait_exit(child: &mut Child) -> (Option<ExitStatus>, Duration) {
    let t0 = Instant::now();
    while t0.elapsed() < EXIT_BOUND + Duration::from_secs(5) {
        if let Some(st) = child.try_wait().unwrap() {
            return (Some(st), t0.elapsed());
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let _ = child.kill();
    let _ = child.wait();
    (None, t0.elapsed())
}

fn read_trim(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap().trim().to_string()
}

/// Two event streams (the operator's and a person's) and a long-poll on a robot's plan that
/// would wait a minute: each task ends when its response does.
async fn open_long_lived(
    c: &reqwest::Client,
    base: &str,
    op: &str,
    person: &str,
    robot: &SimRobot,
) -> Vec<tokio::task::JoinHandle<()>> {
    let mut open = Vec::new();
    for token in [op, person] {
        let mut r = c
            .get(format!("{base}/api/v1/events"))
            .bearer_auth(token)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
        open.push(tokio::spawn(async move {
            while let Ok(Some(_)) = r.chunk().await {}
        }));
    }
    let poll = c
        .get(format!(
            "{base}/api/v1/robots/{}/plan?after=1000000&wait=60",
            robot.id
        ))
        .bearer_auth(&robot.token)
        .send();
    open.push(tokio::spawn(async move {
        let _ = poll.await;
    }));
    // Let the long-poll reach the server.
    tokio::time::sleep(Duration::from_millis(200)).await;
    for t in &open {
        assert!(
            !t.is_finished(),
            "a long-lived response ended before the signal"
        );
    }
    open
}

async fn get(c: &reqwest::Client, base: &str, path: &str, token: &str) -> Value {
    let r = c
        .get(format!("{base}{path}"))
        .bearer_auth(token)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200, "GET {path}");
    r.json().await.unwrap()
}

async fn post_requests(c: &reqwest::Client, base: &str, key: &str, n: usize) {
    let places = [
        "mailroom", "R204", "kitchen", "lab", "R101", "R202", "printer",
    ];
    for i in 0..n {
        let body = json!({"pickup": places[i % 7], "dropoff": places[(i + 2) % 7],
                          "window": "soft"});
        let r = c
            .post(format!("{base}/api/v1/requests"))
            .bearer_auth(key)
            .json(&body)
            .send()
            .await
            .unwrap();
        let status = r.status();
        assert_eq!(status, 201, "{}", r.text().await.unwrap_or_default());
    }
}

/// Signals the server, checks it exits in time with status 0 and that the long-lived responses
/// ended with it.
async fn stop_and_check(
    child: &mut Child,
    data: &Path,
    sig: &str,
    open: Vec<tokio::task::JoinHandle<()>>,
) {
    signal(child, sig);
    let (status, took) = wait_exit(child).await;
    let log = log_of(data);
    assert!(took <= EXIT_BOUND, "SIG{sig}: exited after {took:?}\n{log}");
    let status = status.expect("still running");
    assert_eq!(status.code(), Some(0), "SIG{sig}: {status}\n{log}");
    assert!(log.contains(&format!("SIG{sig}: shutting down")), "{log}");
    for t in open {
        tokio::time::timeout(Duration::from_secs(2), t)
            .await
            .expect("a response still open after the server exited")
            .unwrap();
    }
}

/// After a restart: every robot alive, and no request lost or rejected.
async fn check_after_restart(c: &reqwest::Client, base: &str, op: &str, data: &Path) {
    // A few heartbeats' time for the robots to come back.
    tokio::time::sleep(Duration::from_secs(2)).await;
    let robots = get(c, base, "/api/v1/robots", op).await;
    let robots = robots["robots"].as_array().unwrap();
    assert!(!robots.is_empty());
    for r in robots {
        assert_ne!(r["status"], "dead", "{r}\n{}", log_of(data));
    }
    let list = get(c, base, "/api/v1/requests", op).await;
    let list = list["requests"].as_array().unwrap();
    assert!(list.len() >= 3, "too few requests to tell: {list:?}");
    for r in list {
        let st = r["status"].as_str().unwrap();
        assert!(st != "lost" && st != "rejected", "{r}\n{}", log_of(data));
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn demo_exits_on_sigint_within_5_s_and_nobody_is_dead_after_a_restart() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let port = free_port();
    let base = format!("http://127.0.0.1:{port}");
    // ×5: robots heartbeat every 0.75 s of wall time and are dead after 3 s of silence.
    let args: Vec<String> = ["--demo", "--dead-timeout", "15", "--demo-every", "5"]
        .map(String::from)
        .to_vec();
    let c = reqwest::Client::new();
    let mut child = spawn(&data, port, &args);
    wait_up(&c, &base).await;
    let op = read_trim(&data.join("operator-token"));
    let person = read_trim(&data.join("demo-person-key"));
    let tokens: HashMap<String, String> =
        serde_json::from_str(&std::fs::read_to_string(data.join("robot-tokens.json")).unwrap())
            .unwrap();
    let (id, token) = tokens.iter().next().unwrap();
    let robot = SimRobot {
        id: id.clone(),
        token: token.clone(),
    };
    post_requests(&c, &base, &person, 3).await;
    // Robots at work: items planned, some aboard.
    tokio::time::sleep(Duration::from_secs(2)).await;
    let open = open_long_lived(&c, &base, &op, &person, &robot).await;
    stop_and_check(&mut child, &data, "INT", open).await;

    let mut child = spawn(&data, port, &args);
    wait_up(&c, &base).await;
    check_after_restart(&c, &base, &op, &data).await;
    signal(&child, "INT");
    let (status, _) = wait_exit(&mut child).await;
    assert_eq!(status.and_then(|s| s.code()), Some(0));

    // Restarted with only the data folder, a demo store runs its simulated fleet again: well
    // past the silence that would make its robots dead (15 server s at ×5), nobody is.
    let mut child = spawn(&data, port, &[]);
    wait_up(&c, &base).await;
    assert!(
        log_of(&data).contains("is a demo store"),
        "{}",
        log_of(&data)
    );
    tokio::time::sleep(Duration::from_secs(6)).await;
    check_after_restart(&c, &base, &op, &data).await;
    signal(&child, "INT");
    let (status, _) = wait_exit(&mut child).await;
    assert_eq!(status.and_then(|s| s.code()), Some(0));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_map_and_fleet_server_exits_on_sigterm_within_5_s_and_nobody_is_dead_after_a_restart() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let port = free_port();
    let base = format!("http://127.0.0.1:{port}");
    // ×20: dead after 3 s of wall-clock silence.
    let args = office_args(&[
        "--speedup",
        "20",
        "--dead-timeout",
        "60",
        "--delay-threshold",
        "30",
    ]);
    let c = reqwest::Client::new();
    let mut child = spawn(&data, port, &args);
    wait_up(&c, &base).await;
    let op = read_trim(&data.join("operator-token"));
    let tokens: HashMap<String, String> =
        serde_json::from_str(&std::fs::read_to_string(data.join("robot-tokens.json")).unwrap())
            .unwrap();
    let robots: Vec<SimRobot> = tokens
        .iter()
        .map(|(id, t)| SimRobot {
            id: id.clone(),
            token: t.clone(),
        })
        .collect();
    let r = c
        .post(format!("{base}/api/v1/people"))
        .bearer_auth(&op)
        .json(&json!({"name": "ann"}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let key = r.json::<Value>().await.unwrap()["key"]
        .as_str()
        .unwrap()
        .to_string();
    // The fleet drives from here and keeps trying while the server is down.
    let (stop, rx) = tokio::sync::watch::channel(false);
    let fleet = tokio::spawn(run_fleet(
        FleetOptions {
            server: base.clone(),
            robots: robots.clone(),
            faults: Vec::new(),
            heartbeat: None,
            report_hops: true,
        },
        rx,
    ));
    post_requests(&c, &base, &key, 4).await;
    tokio::time::sleep(Duration::from_secs(2)).await;
    let open = open_long_lived(&c, &base, &op, &key, &robots[0]).await;
    stop_and_check(&mut child, &data, "TERM", open).await;

    let mut child = spawn(&data, port, &args);
    wait_up(&c, &base).await;
    check_after_restart(&c, &base, &op, &data).await;
    let _ = stop.send(true);
    let _ = fleet.await;
    signal(&child, "TERM");
    let (status, _) = wait_exit(&mut child).await;
    assert_eq!(status.and_then(|s| s.code()), Some(0));
}

/// A restart with other settings than the store was made with says which it does not use (the
/// store keeps its own, so replayed ops keep their meaning).
#[tokio::test]
async fn a_restart_with_other_settings_says_the_store_keeps_its_own() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let c = reqwest::Client::new();
    let files = |speedup: &str, dead: &str| -> Vec<String> {
        office_args(&["--speedup", speedup, "--dead-timeout", dead])
    };
    // Made with a dead timeout other than the default (60), so a restart that gives none
    // would show a default mistaken for a setting.
    for (speedup, dead) in [("10", "90"), ("50", "30")] {
        let port = free_port();
        let mut child = spawn(&data, port, &files(speedup, dead));
        wait_up(&c, &format!("http://127.0.0.1:{port}")).await;
        signal(&child, "TERM");
        let (status, _) = wait_exit(&mut child).await;
        assert!(status.is_some_and(|s| s.success()), "{}", log_of(&data));
    }
    // A restart with only the data folder gives no flag, so it draws no note (a flag's
    // default is not a setting given).
    let port = free_port();
    let mut child = spawn(&data, port, &[]);
    wait_up(&c, &format!("http://127.0.0.1:{port}")).await;
    signal(&child, "TERM");
    let (status, _) = wait_exit(&mut child).await;
    assert!(status.is_some_and(|s| s.success()), "{}", log_of(&data));
    let log = log_of(&data);
    let notes: Vec<&str> = log.lines().filter(|l| l.contains("note:")).collect();
    assert_eq!(notes.len(), 3, "{log}");
    assert!(
        notes[0].contains("--speedup it was made with (10); 50 is not used"),
        "{log}"
    );
    assert!(
        notes[1].contains("--dead-timeout it was made with (90); 30 is not used"),
        "{log}"
    );
    assert!(notes[2].contains("map and fleet it was made with"), "{log}");
}

/// Waits until `data`'s log has `needle` (at most 60 s).
async fn wait_log(data: &Path, needle: &str) {
    let end = Instant::now() + Duration::from_secs(60);
    while !log_of(data).contains(needle) {
        assert!(Instant::now() < end, "no {needle:?} in\n{}", log_of(data));
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
}

/// A restart needs only the data folder (the store keeps its map and fleet). From the moment it
/// says it is opening the store, the port answers: `503 starting` with `Retry-After` while the
/// log replays, then the app. A SIGTERM while the store opens ends the process with status 0
/// and the store as it was. A folder with no store says what to give.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_restart_needs_only_the_data_folder_and_answers_while_it_replays() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let c = reqwest::Client::new();
    // No admission limit: four robots and 400 waiting requests.
    let files = office_args(&["--max-waiting", "none"]);
    let port = free_port();
    let base = format!("http://127.0.0.1:{port}");
    let mut child = spawn(&data, port, &files);
    wait_up(&c, &base).await;
    let op = read_trim(&data.join("operator-token"));
    // A log long enough that its replay takes a moment.
    post_requests(&c, &base, &op, 400).await;
    signal(&child, "TERM");
    assert_eq!(
        wait_exit(&mut child).await.0.and_then(|s| s.code()),
        Some(0)
    );

    for round in 0..2 {
        let port = free_port();
        let base = format!("http://127.0.0.1:{port}");
        let _ = std::fs::remove_file(data.with_extension("log"));
        let mut child = spawn(&data, port, &[]);
        wait_log(&data, "opening the store").await;
        if round == 0 {
            // Signalled while (most likely) still replaying.
            signal(&child, "TERM");
            let (status, took) = wait_exit(&mut child).await;
            assert!(took <= EXIT_BOUND, "{}", log_of(&data));
            assert_eq!(status.and_then(|s| s.code()), Some(0), "{}", log_of(&data));
            continue;
        }
        let r = c.get(format!("{base}/healthz")).send().await;
        let r = r.expect("the port answers once the server says it is opening the store");
        if r.status() == 503 {
            assert_eq!(r.headers()["retry-after"], "1");
            let b: Value = r.json().await.unwrap();
            assert_eq!(b["code"], "starting", "{b}");
        } else {
            assert_eq!(r.status(), 200);
        }
        wait_up(&c, &base).await;
        let list = get(&c, &base, "/api/v1/requests", &op).await;
        assert_eq!(list["requests"].as_array().unwrap().len(), 400);
        signal(&child, "TERM");
        assert_eq!(
            wait_exit(&mut child).await.0.and_then(|s| s.code()),
            Some(0)
        );
    }

    let empty = dir.path().join("empty");
    let out = Command::new(env!("CARGO_BIN_EXE_baton"))
        .args(["serve", "--data", empty.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("no store in") && err.contains("--map"),
        "{err}"
    );
    assert!(
        !empty.join("baton.db").exists(),
        "a refused start made a store"
    );
}

/// A second server on a data folder another server is using refuses to start: it exits with
/// status 2 and a message naming the first one's process, appends nothing to the shared log,
/// and the first serves on as before. Once the first has stopped, the same command starts.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_second_server_on_a_store_in_use_refuses_to_start() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let c = reqwest::Client::new();
    let files = office_args(&[]);
    let port = free_port();
    let base = format!("http://127.0.0.1:{port}");
    let mut first = spawn(&data, port, &files);
    wait_up(&c, &base).await;
    let op = read_trim(&data.join("operator-token"));
    post_requests(&c, &base, &op, 3).await;
    let ops = || {
        let db = data.join("baton.db");
        let store = baton_server::store::Store::open(&db, baton_server::Durability::Normal);
        store.unwrap().ops().unwrap().len()
    };
    let before = ops();

    let second_port = free_port();
    let second = || {
        Command::new(env!("CARGO_BIN_EXE_baton"))
            .args(["serve", "--data", data.to_str().unwrap()])
            .args(["--addr", &format!("127.0.0.1:{second_port}")])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let out = second().wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "is in use by another baton server (pid {})",
            first.id()
        )),
        "{err}"
    );
    assert_eq!(ops(), before, "the refused server wrote to the log");
    let list = get(&c, &base, "/api/v1/requests", &op).await;
    assert_eq!(list["requests"].as_array().unwrap().len(), 3);

    signal(&first, "TERM");
    assert_eq!(
        wait_exit(&mut first).await.0.and_then(|s| s.code()),
        Some(0)
    );
    let mut again = second();
    let second_base = format!("http://127.0.0.1:{second_port}");
    wait_up(&c, &second_base).await;
    let list = get(&c, &second_base, "/api/v1/requests", &op).await;
    assert_eq!(list["requests"].as_array().unwrap().len(), 3);
    signal(&again, "TERM");
    assert_eq!(
        wait_exit(&mut again).await.0.and_then(|s| s.code()),
        Some(0)
    );
}
