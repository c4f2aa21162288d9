//! Fixtures of the interoperability tests: a real Mosquitto broker on a free loopback port,
//! virtual AGVs written by others (npm `vda-5050-lib` 1.4.0, `tests/vda5050/agvs.mjs`), a
//! Baton server with the bridge, and an observer that validates every message Baton publishes
//! against the official schemas.
//!
//! `scripts/test` installs Mosquitto (Debian) and the npm package; a missing one fails the
//! test with what to install rather than skipping it.
#![allow(dead_code)]

use baton_server::{Options, Server};
use baton_vda5050::bridge::{self, Handle};
use baton_vda5050::config::{self, Broker};
use baton_vda5050::messages::{parse_topic, Topic};
use baton_vda5050::schema::Schemas;
use serde_json::{json, Value};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

/// A Mosquitto broker, stopped when dropped.
pub struct Mosquitto {
    pub port: u16,
    child: Option<Child>,
    conf: tempfile::NamedTempFile,
}

fn mosquitto_bin() -> PathBuf {
    for p in ["/usr/sbin/mosquitto", "/usr/bin/mosquitto"] {
        if Path::new(p).exists() {
            return PathBuf::from(p);
        }
    }
    panic!("mosquitto is not installed: run scripts/deps.sh (apt-get install mosquitto)");
}

impl Mosquitto {
    /// Starts a broker on a free port.
    pub fn start() -> Mosquitto {
        let port = free_port();
        let conf = tempfile::NamedTempFile::new().unwrap();
        std::fs::write(
            conf.path(),
            format!("listener {port} 127.0.0.1\nallow_anonymous true\npersistence false\n"),
        )
        .unwrap();
        let mut m = Mosquitto {
            port,
            child: None,
            conf,
        };
        m.restart();
        m
    }

    /// Stops the broker (its clients lose their connection).
    pub fn stop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }

    /// Starts it again on the same port.
    pub fn restart(&mut self) {
        self.stop();
        let child = Command::new(mosquitto_bin())
            .arg("-c")
            .arg(self.conf.path())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("mosquitto starts");
        self.child = Some(child);
        let end = Instant::now() + Duration::from_secs(10);
        while std::net::TcpStream::connect(("127.0.0.1", self.port)).is_err() {
            assert!(
                Instant::now() < end,
                "mosquitto did not listen on {}",
                self.port
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    pub fn url(&self) -> String {
        format!("mqtt://127.0.0.1:{}", self.port)
    }
}

impl Drop for Mosquitto {
    fn drop(&mut self) {
        self.stop();
    }
}

/// One virtual AGV process, killed when dropped.
pub struct Agv {
    pub serial: String,
    child: Child,
}

impl Agv {
    /// Kills the process (the broker then publishes its last will, CONNECTIONBROKEN).
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Agv {
    fn drop(&mut self) {
        self.kill();
    }
}

/// Starts a virtual AGV at map position (`x`, `y`) on node `node`.
pub fn agv(
    broker: &Mosquitto,
    serial: &str,
    x: f64,
    y: f64,
    node: &str,
    speed: f64,
    lapse: f64,
) -> Agv {
    let one = json!([{"serialNumber": serial, "x": x, "y": y, "theta": 0, "speed": speed, "lastNodeId": node}]);
    agvs(broker, &one, lapse, serial)
}

/// Starts the AGVs of `list` (`agvs.mjs` entries) in one process; `name` names the process.
pub fn agvs(broker: &Mosquitto, list: &Value, lapse: f64, name: &str) -> Agv {
    let script = repo().join("tests/vda5050/agvs.mjs");
    assert!(
        repo()
            .join("tests/vda5050/node_modules/vda-5050-lib")
            .exists(),
        "vda-5050-lib is not installed: run `npm ci --prefix tests/vda5050` (scripts/test does)"
    );
    let cfg = json!({
        "broker": broker.url(), "interfaceName": "uagv", "manufacturer": "baton-test",
        "timeLapse": lapse, "stateInterval": 1000, "mapId": "test",
        "agvs": list
    });
    let mut child = Command::new("node")
        .arg(script)
        .arg(cfg.to_string())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("node runs (install Node.js)");
    let out = child.stdout.take().unwrap();
    let mut lines = BufReader::new(out).lines();
    let mut waiting: Vec<String> = list
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|a| a["serialNumber"].as_str().map(|s| format!("READY {s}")))
        .collect();
    while !waiting.is_empty() {
        match lines.next() {
            Some(Ok(l)) => waiting.retain(|w| w != l.trim()),
            _ => panic!("AGVs {name} did not start"),
        }
    }
    // Keep draining its stdout so it never blocks.
    std::thread::spawn(move || for _ in lines {});
    Agv {
        serial: name.to_string(),
        child,
    }
}

/// Every message Baton published, as the observer saw them, with the schema failures.
#[derive(Default)]
pub struct Seen {
    pub messages: Vec<(String, Value)>,
    pub invalid: Vec<String>,
}

/// Subscribes to everything on the broker and validates each `order` and `instantActions`
/// message (the topics Baton publishes) against the official schema.
pub async fn observe(broker: &Mosquitto) -> Arc<Mutex<Seen>> {
    let seen = Arc::new(Mutex::new(Seen::default()));
    let mut mo = rumqttc::MqttOptions::new(
        format!("observer-{}", broker.port),
        "127.0.0.1",
        broker.port,
    );
    mo.set_keep_alive(Duration::from_secs(5));
    mo.set_max_packet_size(1 << 20, 1 << 20);
    let (client, mut el) = rumqttc::AsyncClient::new(mo, 100);
    let s = seen.clone();
    tokio::spawn(async move {
        let schemas = Schemas::new();
        let mut subscribed = false;
        loop {
            match el.poll().await {
                Ok(rumqttc::Event::Incoming(rumqttc::Packet::ConnAck(_))) => {
                    let _ = client.subscribe("#", rumqttc::QoS::AtMostOnce).await;
                    subscribed = true;
                }
                Ok(rumqttc::Event::Incoming(rumqttc::Packet::Publish(p))) => {
                    let Some((_, _, _, t)) = parse_topic(&p.topic) else {
                        continue;
                    };
                    if !t.published_by_master_control() {
                        continue;
                    }
                    let v: Value = serde_json::from_slice(&p.payload).unwrap_or(Value::Null);
                    let mut g = s.lock().unwrap();
                    if let Err(why) = schemas.validate(t, &v) {
                        g.invalid.push(format!("{}: {}", p.topic, why.join("; ")));
                    }
                    g.messages.push((p.topic.clone(), v));
                }
                Ok(_) => {}
                Err(_) => tokio::time::sleep(Duration::from_millis(100)).await,
            }
            let _ = subscribed;
        }
    });
    // Let the subscription take effect.
    tokio::time::sleep(Duration::from_millis(300)).await;
    seen
}

/// A Baton server (HTTP on a loopback port) with the bridge.
pub struct Baton {
    pub base: String,
    pub operator: String,
    pub engine: baton_server::Engine,
    pub bridge: Option<Handle>,
    pub client: reqwest::Client,
    pub dir: tempfile::TempDir,
    stop: tokio::sync::watch::Sender<bool>,
}

/// Starts Baton on `scenario` (a `baton-scenario/1` text whose robots carry `vda5050`
/// objects, read by the same code as `baton serve`) at `speedup`, bridged to `broker`.
pub async fn baton(scenario_map: &str, fleet: &Value, speedup: f64, broker: &Mosquitto) -> Baton {
    // RUST_LOG=baton_vda5050=debug shows what the bridge sends and why.
    let _ = tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_test_writer()
        .try_init();
    let dir = tempfile::tempdir().unwrap();
    let sc =
        baton_server::setup::scenario(scenario_map, &fleet.to_string()).expect("a valid scenario");
    let mut o = Options::new(dir.path(), sc);
    o.durability = baton_server::Durability::Normal;
    o.settings.speedup = speedup;
    o.tick = Duration::from_millis(50);
    let server = Server::open(o).unwrap();
    let engine = server.engine.clone();
    let fc = config::read(&fleet.to_string()).expect("a valid vda5050 config");
    let b = config::broker(&broker.url()).unwrap();
    let handle = bridge::start(
        engine.clone(),
        fc,
        Broker { ..b },
        bridge::Options::default(),
    )
    .await
    .unwrap();
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let base = format!("http://{}", listener.local_addr().unwrap());
    let app = baton_vda5050::http::routes(&engine, handle.stats.clone())
        .merge(baton_server::app(engine.clone()));
    let (stop, mut rx) = tokio::sync::watch::channel(false);
    tokio::spawn(baton_server::run(listener, app, async move {
        let _ = rx.changed().await;
    }));
    Baton {
        base,
        operator: server.secrets.operator.clone().unwrap_or_default(),
        engine,
        bridge: Some(handle),
        client: reqwest::Client::new(),
        dir,
        stop,
    }
}

impl Baton {
    pub async fn get(&self, path: &str) -> Value {
        let r = self
            .client
            .get(format!("{}{path}", self.base))
            .bearer_auth(&self.operator)
            .send()
            .await
            .unwrap();
        r.json().await.unwrap_or(Value::Null)
    }

    pub async fn post(&self, path: &str, body: Value) -> (u16, Value) {
        let r = self
            .client
            .post(format!("{}{path}", self.base))
            .bearer_auth(&self.operator)
            .json(&body)
            .send()
            .await
            .unwrap();
        let status = r.status().as_u16();
        (status, r.json().await.unwrap_or(Value::Null))
    }

    /// The executed history checked against the server's scenario (`baton check --history`).
    pub async fn check_history(&self) -> baton::check::Report {
        let sc = self.get("/api/v1/scenario").await;
        let h = self.get("/api/v1/history").await;
        let sc = baton::format::read_scenario(&sc.to_string()).unwrap();
        let h = baton::format::read_plan(&h.to_string()).unwrap();
        baton::check::check_history(&sc, &h)
    }

    /// Waits (wall clock, at most `secs`) until `f(value of GET path)` holds; returns the last.
    pub async fn wait_for(&self, path: &str, secs: f64, f: impl Fn(&Value) -> bool) -> Value {
        let end = Instant::now() + Duration::from_secs_f64(secs);
        loop {
            let v = self.get(path).await;
            if f(&v) || Instant::now() > end {
                return v;
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    pub async fn shutdown(mut self) {
        if let Some(b) = self.bridge.take() {
            b.stop().await;
        }
        let _ = self.stop.send(true);
        self.engine.stop();
    }
}

/// The requests `ids`, once each has one of the statuses `settled` (or `secs` wall seconds
/// have passed: the caller asserts on what it gets).
pub async fn requests_settled(
    b: &Baton,
    ids: &[String],
    secs: f64,
    settled: &[&str],
) -> Vec<Value> {
    let end = Instant::now() + Duration::from_secs_f64(secs);
    loop {
        let mut all = Vec::new();
        for id in ids {
            all.push(b.get(&format!("/api/v1/requests/{id}")).await);
        }
        let done = all
            .iter()
            .all(|v| v["status"].as_str().is_some_and(|s| settled.contains(&s)));
        if done || Instant::now() > end {
            return all;
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

/// The bridge's status.
pub async fn status(b: &Baton) -> Value {
    b.get("/api/v1/vda5050").await
}

/// The order messages Baton published to `serial`.
pub fn orders_to(seen: &Arc<Mutex<Seen>>, serial: &str) -> Vec<Value> {
    let g = seen.lock().unwrap();
    g.messages
        .iter()
        .filter(|(t, _)| t.ends_with(&format!("/{serial}/order")))
        .map(|(_, v)| v.clone())
        .collect()
}

/// The instant actions Baton published to `serial`.
pub fn instants_to(seen: &Arc<Mutex<Seen>>, serial: &str) -> Vec<Value> {
    let g = seen.lock().unwrap();
    g.messages
        .iter()
        .filter(|(t, _)| t.ends_with(&format!("/{serial}/{}", Topic::InstantActions.name())))
        .map(|(_, v)| v.clone())
        .collect()
}
