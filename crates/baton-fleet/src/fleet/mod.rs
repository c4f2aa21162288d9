//! Simulated robots that drive against a server over its real HTTP API: `baton fleet-sim`, the
//! `--demo` fleet, the tests and the load benchmark all use this one implementation.
//!
//! Each robot is two tasks. A poller long-polls `GET /robots/{id}/plan?after=REV` and keeps the
//! newest plan in a shared slot. The driver follows the plan hop by hop along the map's
//! shortest paths at the robot's speed (committing to an edge once on it, and telling the server
//! so), waits at a pickup until the window opens and at a meeting point until the partner is
//! there, begins each action and reports it with `PUT /robots/{id}/state`, whose answer is the
//! revised plan. It also reports every `heartbeat` while idle or waiting.
//!
//! Robots run on the server clock (synchronised once from `GET /api/v1/clock`, and kept a few
//! milliseconds behind it so a reported time is never in the server's future). Each robot keeps
//! its own *logical* time: an action begins at the robot's arrival (or when the window opens, or
//! when the partner arrived), not when the task happened to wake up, so the times it reports are
//! exactly what a robot driving at its speed would report, and the executed history passes the
//! checker. A report the server refuses (`409 action_not_in_plan`, `partner_not_ready`) undoes
//! the action: the robot did not do it. Failed requests (a server restarting) are retried with
//! the same content.
//!
//! Faults on demand ([`Fault`]): a robot dies (stops for good, keeping what it holds), stalls
//! (stops moving for a while but keeps reporting, so it falls behind its plan), or goes silent
//! (neither moves nor reports for a while, then carries on).
//!
//! Layout: this file holds the options, the outcome and [`run_fleet`]; [`bot`] one robot's
//! driver and poller; [`fault`] the faults and their parser.

mod bot;
mod fault;

pub use fault::{parse_faults, Fault};

use baton::map::Map;
use baton_server::wire::{ClockView, MapView, PlanView, RobotList};
use bot::Bot;
use std::sync::{Arc, Mutex};
use std::time::Instant;
use tokio::sync::{watch, Notify};

/// A robot to simulate.
#[derive(Clone, Debug)]
pub struct SimRobot {
    /// Robot id.
    pub id: String,
    /// Its token.
    pub token: String,
}

/// How to run a simulated fleet.
#[derive(Clone, Debug)]
pub struct FleetOptions {
    /// Server base URL, e.g. `http://127.0.0.1:8080`.
    pub server: String,
    /// The robots.
    pub robots: Vec<SimRobot>,
    /// Faults to inject.
    pub faults: Vec<Fault>,
    /// Report at least this often (server seconds); default a quarter of the dead timeout.
    pub heartbeat: Option<f64>,
    /// Report each hop's departure (the planner then knows the edge a robot is on); off, robots
    /// report only when they act and on heartbeats (less traffic, for load tests).
    pub report_hops: bool,
}

/// What a robot did, when the fleet stops.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RobotOutcome {
    /// Robot id.
    pub id: String,
    /// Actions begun and accepted by the server.
    pub actions: usize,
    /// State reports sent (accepted).
    pub reports: usize,
    /// Reports refused (the action undone).
    pub refused: usize,
    /// Requests that failed and were retried.
    pub retries: usize,
    /// It died by a fault.
    pub died: bool,
    /// Transfer halves it did.
    pub handovers: usize,
    /// Server seconds it stood at meeting points past its own readiness (its arrival, or the
    /// earliest the action may begin) before the transfer began: waiting for the partner.
    pub handover_wait: f64,
}

/// The server clock as the fleet sees it.
#[derive(Clone, Copy, Debug)]
struct SyncedClock {
    base: f64,
    at: Instant,
    speedup: f64,
}

impl SyncedClock {
    fn now(&self) -> f64 {
        self.base + self.at.elapsed().as_secs_f64() * self.speedup
    }
}

/// The newest plan of one robot, shared by its poller and its driver.
struct Shared {
    plan: Mutex<PlanView>,
    changed: Notify,
}

/// A fleet client error (setting up; robots retry on their own).
#[derive(Debug, thiserror::Error)]
pub enum FleetError {
    /// HTTP failed.
    #[error("{0}")]
    Http(String),
    /// The server's answer made no sense.
    #[error("{0}")]
    Protocol(String),
}

fn http<E: std::fmt::Display>(e: E) -> FleetError {
    FleetError::Http(e.to_string())
}

/// `GET url` (with a bearer token when given) decoded from JSON; a non-2xx status is an error.
pub(crate) async fn get_json<T: serde::de::DeserializeOwned>(
    client: &reqwest::Client,
    url: &str,
    token: Option<&str>,
) -> Result<T, FleetError> {
    let mut req = client.get(url);
    if let Some(t) = token {
        req = req.bearer_auth(t);
    }
    let resp = req.send().await.map_err(http)?;
    if !resp.status().is_success() {
        return Err(FleetError::Protocol(format!(
            "GET {url}: {}",
            resp.status()
        )));
    }
    resp.json().await.map_err(http)
}

/// The map robots drive, built from `GET /api/v1/map`.
async fn fetch_map(
    client: &reqwest::Client,
    server: &str,
) -> Result<(u64, Arc<dyn Map>), FleetError> {
    let view: MapView = get_json(client, &format!("{server}/api/v1/map"), None).await?;
    let doc = serde_json::json!({
        "format": baton::format::SCENARIO_FORMAT, "map": view.map, "robots": [], "items": [],
    });
    let sc = baton::format::read_scenario(&doc.to_string())
        .map_err(|e| FleetError::Protocol(format!("the server's map: {e}")))?;
    Ok((view.revision, sc.map))
}

/// Runs the fleet until `stop` turns true (or every robot died). Returns what each robot did.
///
/// # Errors
/// The server could not be reached to start.
pub async fn run_fleet(
    opts: FleetOptions,
    stop: watch::Receiver<bool>,
) -> Result<Vec<RobotOutcome>, FleetError> {
    let client = reqwest::Client::builder()
        .pool_max_idle_per_host(opts.robots.len().max(1) * 2)
        .build()
        .map_err(http)?;
    let server = opts.server.trim_end_matches('/').to_string();
    let t0 = Instant::now();
    let clock: ClockView = get_json(&client, &format!("{server}/api/v1/clock"), None).await?;
    let rtt = t0.elapsed().as_secs_f64();
    // Midpoint of the round trip, then a few milliseconds behind: never ahead of the server.
    let margin = (0.005 + rtt) * clock.speedup;
    let synced = SyncedClock {
        base: clock.now + rtt / 2.0 * clock.speedup - margin,
        at: Instant::now(),
        speedup: clock.speedup,
    };
    let heartbeat = opts
        .heartbeat
        .unwrap_or(clock.dead_timeout / 4.0)
        .max(0.001);
    let first = opts.robots.first().map(|r| r.token.clone());
    let list: RobotList = get_json(
        &client,
        &format!("{server}/api/v1/robots"),
        first.as_deref(),
    )
    .await?;
    let (map_rev, map) = fetch_map(&client, &server).await?;
    let mut tasks = Vec::new();
    for r in &opts.robots {
        let view =
            list.robots.iter().find(|v| v.id == r.id).ok_or_else(|| {
                FleetError::Protocol(format!("the server has no robot {:?}", r.id))
            })?;
        let bot = Bot {
            id: r.id.clone(),
            token: r.token.clone(),
            speed: view.speed,
            node: view.node.clone(),
            free: synced.now(),
            idle: true,
            held: view.held.clone(),
            pending: Vec::new(),
            client: client.clone(),
            server: server.clone(),
            clock: synced,
            map: Arc::clone(&map),
            map_rev,
            heartbeat,
            report_hops: opts.report_hops,
            last_report: f64::NEG_INFINITY,
            stood_at: None,
            faults: opts
                .faults
                .iter()
                .filter(|f| f.robot() == r.id)
                .cloned()
                .collect(),
            out: RobotOutcome {
                id: r.id.clone(),
                ..RobotOutcome::default()
            },
            stop: stop.clone(),
        };
        tasks.push(tokio::spawn(bot.run()));
    }
    let mut outs = Vec::new();
    for t in tasks {
        if let Ok(o) = t.await {
            outs.push(o);
        }
    }
    Ok(outs)
}
