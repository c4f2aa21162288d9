//! Shared fixtures: a server on a loopback port with a fresh store, and HTTP helpers.
#![allow(dead_code)]

use baton_fleet::fleet::SimRobot;
use baton_server::{Options, Server};
use serde_json::Value;
use std::time::Duration;
use tokio::sync::watch;

/// A running test server.
pub struct TestServer {
    pub base: String,
    pub operator: String,
    pub robots: Vec<SimRobot>,
    pub engine: baton_server::Engine,
    pub client: reqwest::Client,
    pub stop: watch::Sender<bool>,
    pub dir: tempfile::TempDir,
    pub task: tokio::task::JoinHandle<std::io::Result<()>>,
}

/// Options for the office demo scenario in `dir`, at `speedup` (manual clock when 0).
pub fn office(dir: &std::path::Path, speedup: f64) -> Options {
    let mut o = Options::demo(dir);
    o.durability = baton_server::Durability::Normal;
    if speedup == 0.0 {
        o.manual_clock = true;
        o.tick = Duration::from_secs(3600);
    } else {
        o.settings.speedup = speedup;
        o.tick = Duration::from_millis(50);
    }
    o
}

/// Starts a server with `f` applied to the office options (speed-up as given; 0: manual clock).
pub async fn start_with(speedup: f64, f: impl FnOnce(&mut Options)) -> TestServer {
    let dir = tempfile::tempdir().unwrap();
    let mut o = office(dir.path(), speedup);
    f(&mut o);
    serve(dir, o).await
}

/// Starts a server on the office floor.
pub async fn start(speedup: f64) -> TestServer {
    start_with(speedup, |_| {}).await
}

/// Serves `o` (whose data folder is `dir`).
pub async fn serve(dir: tempfile::TempDir, o: Options) -> TestServer {
    let server = Server::open(o).unwrap();
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let base = format!("http://{}", listener.local_addr().unwrap());
    let (stop, mut rx) = watch::channel(false);
    let app = baton_server::app(server.engine.clone());
    let task = tokio::spawn(baton_server::run(listener, app, async move {
        let _ = rx.changed().await;
    }));
    let robots = server
        .secrets
        .robots
        .iter()
        .map(|(id, token)| SimRobot {
            id: id.clone(),
            token: token.clone(),
        })
        .collect();
    TestServer {
        base,
        operator: server.secrets.operator.clone().unwrap_or_default(),
        robots,
        engine: server.engine.clone(),
        client: reqwest::Client::new(),
        stop,
        dir,
        task,
    }
}

/// A response: status and JSON body (Null when not JSON).
#[derive(Debug)]
pub struct Resp {
    pub status: u16,
    pub body: Value,
    pub replayed: bool,
}

impl TestServer {
    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    pub async fn send(&self, req: reqwest::RequestBuilder) -> Resp {
        let r = req.send().await.unwrap();
        let status = r.status().as_u16();
        let replayed = r.headers().get("idempotent-replayed").is_some();
        let text = r.text().await.unwrap();
        Resp {
            status,
            body: serde_json::from_str(&text).unwrap_or(Value::Null),
            replayed,
        }
    }

    pub async fn get(&self, path: &str, token: &str) -> Resp {
        self.send(self.client.get(self.url(path)).bearer_auth(token))
            .await
    }

    pub async fn post(&self, path: &str, token: &str, body: Value) -> Resp {
        self.send(
            self.client
                .post(self.url(path))
                .bearer_auth(token)
                .json(&body),
        )
        .await
    }

    pub async fn put(&self, path: &str, token: &str, body: Value) -> Resp {
        self.send(
            self.client
                .put(self.url(path))
                .bearer_auth(token)
                .json(&body),
        )
        .await
    }

    pub async fn delete(&self, path: &str, token: &str) -> Resp {
        self.send(self.client.delete(self.url(path)).bearer_auth(token))
            .await
    }

    /// A new person's API key.
    pub async fn person(&self, name: &str) -> String {
        let r = self
            .post(
                "/api/v1/people",
                &self.operator,
                serde_json::json!({ "name": name }),
            )
            .await;
        assert_eq!(r.status, 201, "{:?}", r.body);
        r.body["key"].as_str().unwrap().to_string()
    }

    /// Takes the office robots other than `keep` out of service (the operator's decommission).
    pub async fn decommission_all_but(&self, keep: Option<&str>) {
        for b in ["bot-1", "bot-2", "bot-3", "bot-4"] {
            if Some(b) != keep {
                let path = format!("/api/v1/robots/{b}/decommission");
                let r = self
                    .post(&path, &self.operator, serde_json::json!({}))
                    .await;
                assert_eq!(r.status, 200, "{b}: {:?}", r.body);
            }
        }
    }

    pub fn robot_token(&self, id: &str) -> String {
        self.robots
            .iter()
            .find(|r| r.id == id)
            .unwrap()
            .token
            .clone()
    }

    pub async fn stats(&self) -> Value {
        self.get("/api/v1/stats", &self.operator).await.body
    }

    /// Robot `id` as the operator's robot list shows it.
    pub async fn robot_view(&self, id: &str) -> Value {
        let list = self.get("/api/v1/robots", &self.operator).await.body;
        list["robots"]
            .as_array()
            .and_then(|robots| robots.iter().find(|r| r["id"] == id))
            .unwrap_or_else(|| panic!("no robot {id} in {list}"))
            .clone()
    }

    /// The executed history checked against the server's scenario.
    pub async fn check_history(&self) -> baton::check::Report {
        let sc = self.get("/api/v1/scenario", &self.operator).await.body;
        let h = self.get("/api/v1/history", &self.operator).await.body;
        let sc = baton::format::read_scenario(&sc.to_string()).unwrap();
        let h = baton::format::read_plan(&h.to_string()).unwrap();
        baton::check::check_history(&sc, &h)
    }

    /// Waits (wall clock, at most `secs`) until `f(stats)` holds.
    pub async fn wait_for(&self, secs: f64, f: impl Fn(&Value) -> bool) -> Value {
        let end = std::time::Instant::now() + Duration::from_secs_f64(secs);
        loop {
            let s = self.stats().await;
            if f(&s) || std::time::Instant::now() > end {
                return s;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    pub async fn shutdown(self) {
        let _ = self.stop.send(true);
        let _ = self.task.await;
        self.engine.stop();
    }
    /// Stops the server and hands back its data folder for a restart on the same store
    /// (after a moment for the engine thread to let go of it).
    pub async fn stop_keeping_dir(self) -> tempfile::TempDir {
        let _ = self.stop.send(true);
        let _ = self.task.await;
        self.engine.stop();
        tokio::time::sleep(Duration::from_millis(100)).await;
        self.dir
    }
}

/// Every robot stands still at its node and is idle (no work left but End at its station).
pub async fn fleet_idle(s: &TestServer) -> bool {
    let sched = s.get("/api/v1/schedule", &s.operator).await.body;
    sched["plans"].as_array().unwrap().iter().all(|p| {
        let acts = p["actions"].as_array().unwrap();
        !p["alive"].as_bool().unwrap_or(true)
            || acts
                .iter()
                .all(|a| a["kind"] == "start" || a["kind"] == "end")
    })
}
