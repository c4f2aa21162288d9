//! Connection limits and rate limits on a real socket (127.0.0.1, port 0): half a header, an idle
//! keep-alive connection, a slow body, connections over the cap, a key over its rate, a
//! wrong-key flood, a shutdown with streams that never end; and ordinary traffic (a fleet, a
//! person with a dashboard, an operator) never limited at the defaults.
//!
//! Timeouts are set small here; every bound asserted is generous (a few seconds) and named.

mod common;

use baton_fleet::fleet::{run_fleet, FleetOptions, SimRobot};
use baton_server::ratelimit::{Rate, RateLimiter};
use baton_server::{NetLimits, RateLimits, Server};
use serde_json::{json, Value};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
use tokio::sync::oneshot;

/// Longest any single expectation below may take to come true (the timeouts set are ≤ 0.5 s).
const PATIENCE: Duration = Duration::from_secs(5);

struct Srv {
    addr: std::net::SocketAddr,
    operator: String,
    robots: Vec<SimRobot>,
    limiter: Arc<RateLimiter>,
    client: reqwest::Client,
    stop: Option<oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<std::io::Result<()>>,
    _dir: tempfile::TempDir,
}

/// A server on the office floor (speed-up as given; 0: manual clock) with these limits.
async fn start(speedup: f64, net: NetLimits, rates: RateLimits) -> Srv {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::open(common::office(dir.path(), speedup)).unwrap();
    let limiter = RateLimiter::new(rates, server.engine.creds.clone());
    let app = baton_server::api::app_with(server.engine.clone(), Arc::clone(&limiter));
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (stop, stopped) = oneshot::channel::<()>();
    let task = tokio::spawn(baton_server::net::serve(listener, app, net, async move {
        let _ = stopped.await;
    }));
    Srv {
        addr,
        operator: server.secrets.operator.clone().unwrap(),
        robots: server
            .secrets
            .robots
            .iter()
            .map(|(id, token)| SimRobot {
                id: id.clone(),
                token: token.clone(),
            })
            .collect(),
        limiter,
        client: reqwest::Client::new(),
        stop: Some(stop),
        task,
        _dir: dir,
    }
}

impl Srv {
    fn url(&self, path: &str) -> String {
        format!("http://{}{path}", self.addr)
    }
    async fn get(&self, path: &str, token: &str) -> (u16, Value) {
        let r = self
            .client
            .get(self.url(path))
            .bearer_auth(token)
            .send()
            .await
            .unwrap();
        let st = r.status().as_u16();
        (st, r.json().await.unwrap_or(Value::Null))
    }
    async fn person(&self, name: &str) -> String {
        let r = self
            .client
            .post(self.url("/api/v1/people"))
            .bearer_auth(&self.operator)
            .json(&json!({ "name": name }))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 201);
        let v: Value = r.json().await.unwrap();
        v["key"].as_str().unwrap().to_string()
    }
    async fn stop(mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        let _ = tokio::time::timeout(PATIENCE, self.task).await;
    }
}

/// Reads one HTTP response (head and a `content-length` body) from `s`; `None` when the
/// connection closes (or resets) first.
async fn read_response(s: &mut TcpStream) -> Option<(u16, String, String)> {
    let mut buf = Vec::new();
    let mut chunk = [0u8; 4096];
    let head_end = loop {
        if let Some(i) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            break i + 4;
        }
        match s.read(&mut chunk).await {
            Ok(0) | Err(_) => return None,
            Ok(n) => buf.extend_from_slice(&chunk[..n]),
        }
    };
    let head = String::from_utf8_lossy(&buf[..head_end]).to_lowercase();
    let status = head.split(' ').nth(1)?.parse().ok()?;
    let len: usize = head
        .lines()
        .find_map(|l| l.strip_prefix("content-length:"))
        .map_or(0, |v| v.trim().parse().unwrap_or(0));
    while buf.len() < head_end + len {
        match s.read(&mut chunk).await {
            Ok(0) | Err(_) => return None,
            Ok(n) => buf.extend_from_slice(&chunk[..n]),
        }
    }
    let body = String::from_utf8_lossy(&buf[head_end..head_end + len]).to_string();
    Some((status, head, body))
}

/// Waits for the server to close `s`: true when it did within `PATIENCE`.
async fn closed(s: &mut TcpStream) -> bool {
    let mut chunk = [0u8; 1024];
    let end = tokio::time::Instant::now() + PATIENCE;
    loop {
        match tokio::time::timeout_at(end, s.read(&mut chunk)).await {
            Ok(Ok(0)) | Ok(Err(_)) => return true,
            Ok(Ok(_)) => continue,
            Err(_) => return false,
        }
    }
}

const HEALTH: &[u8] = b"GET /healthz HTTP/1.1\r\nhost: x\r\n\r\n";

fn quick(header: u64, body: u64, idle: u64) -> NetLimits {
    NetLimits {
        header_timeout: Duration::from_millis(header),
        body_timeout: Duration::from_millis(body),
        idle_timeout: Duration::from_millis(idle),
        ..NetLimits::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn half_a_header_or_nothing_at_all_is_disconnected_after_the_header_timeout() {
    let s = start(0.0, quick(300, 30_000, 30_000), RateLimits::default()).await;
    // A prompt request on the same server is served.
    let mut ok = TcpStream::connect(s.addr).await.unwrap();
    ok.write_all(HEALTH).await.unwrap();
    assert_eq!(read_response(&mut ok).await.map(|r| r.0), Some(200));

    let t0 = Instant::now();
    let mut half = TcpStream::connect(s.addr).await.unwrap();
    half.write_all(b"GET /healthz HTTP/1.1\r\nhost: x\r\n")
        .await
        .unwrap();
    let mut silent = TcpStream::connect(s.addr).await.unwrap();
    assert!(closed(&mut half).await, "half a header held open");
    assert!(closed(&mut silent).await, "a silent connection held open");
    assert!(
        t0.elapsed() >= Duration::from_millis(280),
        "closed before the header timeout: {:?}",
        t0.elapsed()
    );

    // On a kept-alive connection the clock starts with the next request's first byte.
    ok.write_all(b"GET /healthz HTTP/1.1\r\n").await.unwrap();
    assert!(closed(&mut ok).await, "a second half header held open");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_idle_keep_alive_connection_is_closed_after_the_idle_timeout() {
    let s = start(0.0, quick(5_000, 30_000, 400), RateLimits::default()).await;
    let mut idle = TcpStream::connect(s.addr).await.unwrap();
    idle.write_all(HEALTH).await.unwrap();
    assert_eq!(read_response(&mut idle).await.map(|r| r.0), Some(200));
    let t0 = Instant::now();

    // A connection used more often than the idle timeout stays open meanwhile.
    let mut busy = TcpStream::connect(s.addr).await.unwrap();
    for i in 0..6 {
        busy.write_all(HEALTH).await.unwrap();
        let r = read_response(&mut busy).await;
        assert_eq!(
            r.map(|r| r.0),
            Some(200),
            "request {i} on a busy connection"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    assert!(closed(&mut idle).await, "idle connection held open");
    assert!(
        t0.elapsed() >= Duration::from_millis(380),
        "closed before the idle timeout: {:?}",
        t0.elapsed()
    );
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn event_streams_and_long_polls_outlive_the_idle_and_header_timeouts() {
    let s = start(0.0, quick(300, 300, 300), RateLimits::default()).await;
    let mut events = s
        .client
        .get(s.url("/api/v1/events"))
        .bearer_auth(&s.operator)
        .send()
        .await
        .unwrap();
    assert_eq!(events.status(), 200);
    let robot = &s.robots[0];
    let (st, plan) = s
        .get(&format!("/api/v1/robots/{}/plan", robot.id), &robot.token)
        .await;
    assert_eq!(st, 200);
    let rev = plan["revision"].as_u64().unwrap();
    let t0 = Instant::now();
    let (st, _) = s
        .get(
            &format!("/api/v1/robots/{}/plan?after={rev}&wait=1.5", robot.id),
            &robot.token,
        )
        .await;
    assert_eq!(st, 200, "the long-poll was cut");
    assert!(
        t0.elapsed() >= Duration::from_millis(1200),
        "{:?}",
        t0.elapsed()
    );
    // The stream, silent all this time (manual clock: no events), is still open.
    let more = tokio::time::timeout(Duration::from_millis(500), events.chunk()).await;
    assert!(more.is_err(), "the event stream ended: {more:?}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_slow_body_gets_408_and_changes_nothing() {
    let s = start(0.0, quick(5_000, 300, 30_000), RateLimits::default()).await;
    let key = s.person("ann").await;
    let mut c = TcpStream::connect(s.addr).await.unwrap();
    let head = format!(
        "POST /api/v1/requests HTTP/1.1\r\nhost: x\r\nauthorization: Bearer {key}\r\n\
         content-type: application/json\r\ncontent-length: 100\r\n\r\n{{\"pickup\":"
    );
    c.write_all(head.as_bytes()).await.unwrap();
    let (status, head, body) = tokio::time::timeout(PATIENCE, read_response(&mut c))
        .await
        .expect("no answer within the patience")
        .expect("closed without an answer");
    assert_eq!(status, 408, "{head}{body}");
    let v: Value = serde_json::from_str(&body).unwrap();
    assert_eq!(v["code"], "body_timeout", "{v}");
    assert!(v["message"].as_str().unwrap().contains("0.3 s"), "{v}");
    assert!(v.get("field").is_some(), "{v}");
    assert!(closed(&mut c).await, "connection kept after a 408");
    let (st, list) = s.get("/api/v1/requests", &s.operator).await;
    assert_eq!(st, 200);
    assert_eq!(list["requests"].as_array().unwrap().len(), 0, "{list}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn connections_over_the_cap_are_not_served_while_the_cap_is_held() {
    let net = NetLimits {
        max_connections: 2,
        queue_wait: Duration::from_secs(1),
        ..NetLimits::default()
    };
    let s = start(0.0, net, RateLimits::default()).await;
    let mut held = Vec::new();
    for _ in 0..2 {
        let mut c = TcpStream::connect(s.addr).await.unwrap();
        c.write_all(HEALTH).await.unwrap();
        assert_eq!(read_response(&mut c).await.map(|r| r.0), Some(200));
        held.push(c);
    }
    // Over the cap: after the wait, refused with a 503 and closed, never served.
    let mut over = Vec::new();
    for _ in 0..3 {
        let mut c = TcpStream::connect(s.addr).await.unwrap();
        c.write_all(HEALTH).await.unwrap();
        over.push(tokio::spawn(async move {
            let r = tokio::time::timeout(PATIENCE, read_response(&mut c)).await;
            (r, closed(&mut c).await)
        }));
    }
    for (i, t) in over.into_iter().enumerate() {
        let (r, closed) = t.await.unwrap();
        let (status, _, body) = r
            .expect("an over-the-cap connection left hanging")
            .expect("closed without the 503");
        assert_eq!(status, 503, "connection {i} over the cap: {body}");
        let v: Value = serde_json::from_str(&body).unwrap();
        assert_eq!(v["code"], "too_many_connections");
        assert!(closed, "connection {i} kept open after the 503");
    }
    // A connection waiting when a slot frees is served.
    let mut waiting = TcpStream::connect(s.addr).await.unwrap();
    waiting.write_all(HEALTH).await.unwrap();
    tokio::time::sleep(Duration::from_millis(50)).await;
    drop(held.pop());
    let r = tokio::time::timeout(PATIENCE, read_response(&mut waiting)).await;
    assert_eq!(
        r.ok().flatten().map(|r| r.0),
        Some(200),
        "not served once a slot freed"
    );
    // The held ones still work.
    held[0].write_all(HEALTH).await.unwrap();
    assert_eq!(read_response(&mut held[0]).await.map(|r| r.0), Some(200));
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_key_over_its_rate_gets_429_with_retry_after_and_nothing_is_done() {
    let rates = RateLimits {
        person: Some(Rate::new(0.2, 3.0)),
        ..RateLimits::default()
    };
    let s = start(0.0, NetLimits::default(), rates).await;
    let ann = s.person("ann").await;
    let bob = s.person("bob").await;
    for i in 0..3 {
        assert_eq!(s.get("/api/v1/requests", &ann).await.0, 200, "call {i}");
    }
    let r = s
        .client
        .post(s.url("/api/v1/requests"))
        .bearer_auth(&ann)
        .json(&json!({"pickup": "mailroom", "dropoff": "R204", "window": "soft"}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 429);
    let retry: u64 = r.headers()["retry-after"]
        .to_str()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (1..=5).contains(&retry),
        "Retry-After {retry}: one call refills in 5 s"
    );
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["code"], "rate_limited", "{v}");
    assert_eq!(v["field"], "Authorization", "{v}");
    assert!(
        v["message"].as_str().unwrap().contains("0.2 per second"),
        "{v}"
    );
    // Another person, and the operator, are not held back by ann's calls.
    assert_eq!(s.get("/api/v1/requests", &bob).await.0, 200);
    let (st, all) = s.get("/api/v1/requests", &s.operator).await;
    assert_eq!(st, 200);
    assert_eq!(
        all["requests"].as_array().unwrap().len(),
        0,
        "the 429 made a request"
    );
    assert_eq!(s.limiter.refused(), 1);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_wrong_key_flood_gets_429() {
    // One call refills in 2 s: the flood below gets its burst and hardly more.
    let rates = RateLimits {
        anonymous: Some(Rate::new(0.5, 10.0)),
        ..RateLimits::default()
    };
    let s = start(0.0, NetLimits::default(), rates).await;
    let (mut unauthorized, mut limited) = (0, 0);
    let t0 = Instant::now();
    for i in 0..60 {
        let key = format!("pk_guess{i}");
        match s.get("/api/v1/requests", &key).await {
            (401, _) => unauthorized += 1,
            (429, v) => {
                assert_eq!(v["code"], "rate_limited", "{v}");
                assert_eq!(v["field"], "Authorization", "{v}");
                limited += 1;
            }
            other => panic!("a wrong key answered {other:?}"),
        }
    }
    // What the bucket could have let through: its burst and what refilled meanwhile.
    let let_through = 10 + (0.5 * t0.elapsed().as_secs_f64()).ceil() as usize;
    assert!(
        unauthorized >= 10,
        "the burst is let through to be refused: {unauthorized}"
    );
    assert!(
        unauthorized <= let_through && limited == 60 - unauthorized,
        "{unauthorized} wrong keys answered 401, {limited} rate limited"
    );
    // The same address without credentials shares the bucket (at most one call refilled in
    // the moment these take); the operator has its own.
    let mut health = Vec::new();
    for _ in 0..3 {
        let r = s.client.get(s.url("/healthz")).send().await.unwrap();
        health.push(r.status().as_u16());
    }
    assert!(health.contains(&429), "{health:?}");
    assert_eq!(s.get("/api/v1/stats", &s.operator).await.0, 200);
    assert!(s.limiter.refused() >= 41);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_drops_streams_that_never_end_within_the_grace() {
    use axum::routing::get;
    let app = axum::Router::new()
        .route(
            "/forever",
            get(|| async {
                axum::body::Body::from_stream(tokio_stream::pending::<
                    Result<axum::body::Bytes, std::convert::Infallible>,
                >())
            }),
        )
        .route("/hang", get(std::future::pending::<()>))
        .route(
            "/slow",
            get(|| async {
                tokio::time::sleep(Duration::from_millis(300)).await;
                "done"
            }),
        );
    let net = NetLimits {
        shutdown_grace: Duration::from_millis(800),
        ..NetLimits::default()
    };
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (stop, stopped) = oneshot::channel::<()>();
    let task = tokio::spawn(baton_server::net::serve(listener, app, net, async move {
        let _ = stopped.await;
    }));
    let mut forever = TcpStream::connect(addr).await.unwrap();
    forever
        .write_all(b"GET /forever HTTP/1.1\r\nhost: x\r\n\r\n")
        .await
        .unwrap();
    let mut hang = TcpStream::connect(addr).await.unwrap();
    hang.write_all(b"GET /hang HTTP/1.1\r\nhost: x\r\n\r\n")
        .await
        .unwrap();
    let client = reqwest::Client::new();
    let slow = tokio::spawn(client.get(format!("http://{addr}/slow")).send());
    tokio::time::sleep(Duration::from_millis(100)).await;
    let t0 = Instant::now();
    stop.send(()).unwrap();
    let done = tokio::time::timeout(PATIENCE, task).await;
    assert!(
        done.is_ok(),
        "serve still running {PATIENCE:?} after the shutdown"
    );
    assert!(
        t0.elapsed() >= Duration::from_millis(700),
        "{:?}",
        t0.elapsed()
    );
    // The request in flight was answered; the endless ones were closed.
    let r = slow.await.unwrap().unwrap();
    assert_eq!(r.text().await.unwrap(), "done");
    assert!(closed(&mut forever).await);
    assert!(closed(&mut hang).await);
    // Nothing listens any more.
    assert!(TcpStream::connect(addr).await.is_err());
}

/// A dashboard's reads: the schedule and robots every 400 ms, the requests every 700 ms (as
/// `dashboard/app.js` refreshes them), for `secs`; every status seen.
async fn dashboard(s: &Srv, key: &str, secs: f64) -> Vec<u16> {
    let end = Instant::now() + Duration::from_secs_f64(secs);
    let mut seen = Vec::new();
    let mut tick = 0u32;
    while Instant::now() < end {
        for path in ["/api/v1/schedule", "/api/v1/robots"] {
            seen.push(s.get(path, key).await.0);
        }
        if tick.is_multiple_of(2) {
            seen.push(s.get("/api/v1/requests", key).await.0);
        }
        tick += 1;
        tokio::time::sleep(Duration::from_millis(400)).await;
    }
    seen
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn ordinary_traffic_at_the_default_limits_is_never_limited() {
    let s = start(20.0, NetLimits::default(), RateLimits::default()).await;
    let key = s.person("ann").await;
    let (stop, rx) = tokio::sync::watch::channel(false);
    let fleet = tokio::spawn(run_fleet(
        FleetOptions {
            server: format!("http://{}", s.addr),
            robots: s.robots.clone(),
            faults: Vec::new(),
            heartbeat: None,
            report_hops: true,
        },
        rx,
    ));
    let places = [
        "mailroom", "R204", "kitchen", "lab", "R101", "R202", "printer",
    ];
    let posts = async {
        let mut seen = Vec::new();
        for i in 0..12 {
            let body = json!({"pickup": places[i % 7], "dropoff": places[(i + 3) % 7],
                              "window": "soft"});
            let r = s
                .client
                .post(s.url("/api/v1/requests"))
                .bearer_auth(&key)
                .json(&body)
                .send()
                .await
                .unwrap();
            seen.push(r.status().as_u16());
            tokio::time::sleep(Duration::from_millis(500)).await;
        }
        seen
    };
    let operator = async {
        let mut seen = Vec::new();
        for _ in 0..60 {
            seen.push(s.get("/api/v1/stats", &s.operator).await.0);
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        seen
    };
    let (posted, read, op) = tokio::join!(posts, dashboard(&s, &key, 6.0), operator);
    assert!(posted.iter().all(|&c| c == 201 || c == 200), "{posted:?}");
    assert!(read.iter().all(|&c| c == 200), "{read:?}");
    assert!(op.iter().all(|&c| c == 200), "{op:?}");
    let _ = stop.send(true);
    let outs = fleet.await.unwrap().expect("the fleet ran");
    assert!(
        outs.iter().map(|o| o.actions).sum::<usize>() > 0,
        "the fleet did nothing"
    );
    assert_eq!(s.limiter.refused(), 0, "calls were rate limited");
    s.stop().await;
}
