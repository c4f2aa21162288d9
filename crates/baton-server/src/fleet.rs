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

use crate::wire::{
    ClockView, DoneAction, MapView, PlanAction, PlanView, Position, RobotList, StateReport,
};
use baton::map::Map;
use reqwest::StatusCode;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::{watch, Notify};

/// A fault to inject into one robot, at a server time.
#[derive(Clone, Debug, PartialEq)]
pub enum Fault {
    /// The robot stops for good at `at` (it keeps what it holds).
    Dead {
        /// Robot id.
        robot: String,
        /// Server time.
        at: f64,
    },
    /// The robot stops moving at `at` for `secs`, still reporting.
    Stall {
        /// Robot id.
        robot: String,
        /// Server time.
        at: f64,
        /// Server seconds.
        secs: f64,
    },
    /// The robot neither moves nor reports from `at` for `secs`.
    Silent {
        /// Robot id.
        robot: String,
        /// Server time.
        at: f64,
        /// Server seconds.
        secs: f64,
    },
}

impl Fault {
    fn robot(&self) -> &str {
        match self {
            Fault::Dead { robot, .. }
            | Fault::Stall { robot, .. }
            | Fault::Silent { robot, .. } => robot,
        }
    }
}

/// Parses `dead:ROBOT@T`, `stall:ROBOT@T+SECS`, `silent:ROBOT@T+SECS`, comma-separated (times in
/// server seconds).
///
/// # Errors
/// The entry that could not be read, and why.
pub fn parse_faults(spec: &str) -> Result<Vec<Fault>, String> {
    let mut out = Vec::new();
    for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (kind, rest) = part
            .split_once(':')
            .ok_or_else(|| format!("{part:?}: expected KIND:ROBOT@TIME"))?;
        let (robot, when) = rest
            .rsplit_once('@')
            .ok_or_else(|| format!("{part:?}: expected ROBOT@TIME"))?;
        let num = |s: &str| -> Result<f64, String> {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| format!("{part:?}: {s:?} is not a time ≥ 0"))
        };
        let robot = robot.to_string();
        let f = match kind {
            "dead" => Fault::Dead {
                robot,
                at: num(when)?,
            },
            "stall" | "silent" => {
                let (at, secs) = when
                    .split_once('+')
                    .ok_or_else(|| format!("{part:?}: expected ROBOT@TIME+SECONDS"))?;
                let (at, secs) = (num(at)?, num(secs)?);
                if kind == "stall" {
                    Fault::Stall { robot, at, secs }
                } else {
                    Fault::Silent { robot, at, secs }
                }
            }
            other => {
                return Err(format!(
                    "{part:?}: unknown fault {other:?} (dead, stall, silent)"
                ))
            }
        };
        out.push(f);
    }
    Ok(out)
}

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

struct Bot {
    id: String,
    token: String,
    speed: f64,
    node: String,
    /// Logical time at which the robot is next free (after its last arrival or action).
    free: f64,
    /// True while it has nothing to do (or waits on the server): its next move starts no
    /// earlier than when it learns of it. False while working through its plan: it goes on at
    /// once, without waiting in logical time for the server's answer.
    idle: bool,
    held: Vec<String>,
    pending: Vec<DoneAction>,
    client: reqwest::Client,
    server: String,
    clock: SyncedClock,
    map: Arc<dyn Map>,
    map_rev: u64,
    heartbeat: f64,
    report_hops: bool,
    last_report: f64,
    /// The node where the server last heard the robot standing (not driving), if it is still
    /// there: a robot that reaches a meeting point before its partner says so at once, so the
    /// partner learns it can hand over without waiting for a heartbeat.
    stood_at: Option<String>,
    faults: Vec<Fault>,
    out: RobotOutcome,
    stop: watch::Receiver<bool>,
}

enum Sent {
    Ok(Box<PlanView>),
    Refused,
}

impl Bot {
    fn stopped(&self) -> bool {
        *self.stop.borrow()
    }

    /// Sleeps until server time `t` (or `stop`, or a plan change when `shared` is given).
    async fn sleep_until(&mut self, t: f64, shared: Option<&Shared>) {
        let wall = ((t - self.clock.now()) / self.clock.speedup).max(0.0);
        let sleep = tokio::time::sleep(Duration::from_secs_f64(wall.min(3600.0)));
        let mut stop = self.stop.clone();
        match shared {
            Some(s) => tokio::select! {
                _ = sleep => {}
                _ = s.changed.notified() => {}
                _ = stop.changed() => {}
            },
            None => tokio::select! {
                _ = sleep => {}
                _ = stop.changed() => {}
            },
        }
    }

    async fn run(mut self) -> RobotOutcome {
        let shared = Arc::new(Shared {
            plan: Mutex::new(PlanView {
                robot: self.id.clone(),
                revision: 0,
                now: 0.0,
                map_revision: self.map_rev,
                active: true,
                alive: true,
                held: Vec::new(),
                actions: Vec::new(),
            }),
            changed: Notify::new(),
        });
        let (poll_stop_tx, poll_stop) = watch::channel(false);
        let poller = tokio::spawn(poll(
            self.client.clone(),
            format!("{}/api/v1/robots/{}/plan", self.server, self.id),
            self.token.clone(),
            Arc::clone(&shared),
            poll_stop,
        ));
        // Announce ourselves where we are.
        self.report_standing(&shared).await;
        while !self.stopped() {
            if self.faults_due(&shared).await {
                break;
            }
            self.step(&shared).await;
        }
        let _ = poll_stop_tx.send(true);
        poller.abort();
        self.out
    }

    /// Applies faults whose time has come; true when the robot died.
    async fn faults_due(&mut self, shared: &Shared) -> bool {
        let now = self.clock.now();
        let mut i = 0;
        while i < self.faults.len() {
            let at = match &self.faults[i] {
                Fault::Dead { at, .. } | Fault::Stall { at, .. } | Fault::Silent { at, .. } => *at,
            };
            if at > now {
                i += 1;
                continue;
            }
            match self.faults.remove(i) {
                Fault::Dead { .. } => {
                    self.out.died = true;
                    return true;
                }
                Fault::Stall { secs, .. } => {
                    self.free = self.free.max(now) + secs;
                }
                Fault::Silent { secs, .. } => {
                    self.sleep_until(now + secs, None).await;
                    self.free = self.free.max(self.clock.now());
                    let _ = shared;
                }
            }
        }
        false
    }

    fn next_fault_time(&self) -> f64 {
        self.faults
            .iter()
            .map(|f| match f {
                Fault::Dead { at, .. } | Fault::Stall { at, .. } | Fault::Silent { at, .. } => *at,
            })
            .fold(f64::INFINITY, f64::min)
    }

    fn current_plan(&self, shared: &Shared) -> PlanView {
        shared
            .plan
            .lock()
            .map(|p| p.clone())
            .unwrap_or_else(|e| e.into_inner().clone())
    }

    fn adopt(&mut self, shared: &Shared, plan: PlanView) {
        if let Ok(mut p) = shared.plan.lock() {
            if plan.revision >= p.revision {
                *p = plan;
            }
        }
    }

    /// One decision: drive a hop, wait, act, or idle.
    async fn step(&mut self, shared: &Shared) {
        let plan = self.current_plan(shared);
        if plan.map_revision > self.map_rev {
            if let Ok((rev, map)) = fetch_map(&self.client, &self.server).await {
                self.map_rev = rev;
                self.map = map;
            }
        }
        self.held.clone_from(&plan.held);
        let next = plan
            .actions
            .iter()
            .skip(1)
            .find(|a| a.kind != "start")
            .cloned();
        let now = self.clock.now();
        let wake_by = (now + self.heartbeat).min(self.next_fault_time());
        let Some(a) = next else {
            return self.idle(shared, wake_by).await;
        };
        let here = self.node.clone();
        match a.location.as_deref() {
            Some(loc) if loc != here => self.drive_hop(shared, loc, wake_by).await,
            _ if a.kind == "end" => self.idle(shared, wake_by).await,
            _ => self.act(shared, &a, &plan, wake_by).await,
        }
    }

    async fn idle(&mut self, shared: &Shared, wake_by: f64) {
        self.idle = true;
        if self.clock.now() - self.last_report >= self.heartbeat {
            self.report_standing(shared).await;
            return;
        }
        self.sleep_until(wake_by.min(self.last_report + self.heartbeat), Some(shared))
            .await;
    }

    async fn drive_hop(&mut self, shared: &Shared, target: &str, wake_by: f64) {
        let (Some(a), Some(b)) = (self.map.node(&self.node), self.map.node(target)) else {
            return self.idle(shared, wake_by).await;
        };
        let path = self.map.path(a, b);
        let Some(&hop) = path.get(1) else {
            // Unreachable on the map we have: wait for a replan or a new map.
            return self.idle(shared, wake_by).await;
        };
        let dist = baton::map::leg(&*self.map, Some(a), Some(hop)).0;
        let depart = if self.idle {
            self.free.max(self.clock.now())
        } else {
            self.free
        };
        self.idle = false;
        self.stood_at = None;
        let arrival = depart + dist / self.speed;
        let next = self.map.name(hop);
        if self.report_hops || self.clock.now() - self.last_report >= self.heartbeat {
            let st = StateReport {
                position: Some(Position {
                    node: self.node.clone(),
                    next: next.clone(),
                    arrival,
                }),
                held: self.held.clone(),
                ..StateReport::default()
            };
            let retries = self.out.retries;
            if let Some(Sent::Ok(p)) = self.send(st).await {
                self.adopt(shared, *p);
            }
            if self.out.retries > retries {
                // The server could not be reached: the robot stood here meanwhile, so the
                // hop starts again from now (and is reported again).
                self.idle = true;
                return;
            }
        }
        // Drive, with heartbeats on long edges.
        while self.clock.now() < arrival && !self.stopped() {
            let until = arrival.min(self.clock.now() + self.heartbeat);
            self.sleep_until(until, None).await;
            if self.clock.now() < arrival && self.clock.now() - self.last_report >= self.heartbeat {
                let st = StateReport {
                    position: Some(Position {
                        node: self.node.clone(),
                        next: next.clone(),
                        arrival,
                    }),
                    held: self.held.clone(),
                    ..StateReport::default()
                };
                if let Some(Sent::Ok(p)) = self.send(st).await {
                    self.adopt(shared, *p);
                }
            }
            if self.next_fault_time() <= self.clock.now() {
                break; // handled (in logical time) at the next step; the hop is done by then
            }
        }
        self.node = next;
        self.free = arrival;
    }

    async fn act(&mut self, shared: &Shared, a: &PlanAction, plan: &PlanView, wake_by: f64) {
        let mut t = self.free.max(a.not_before);
        if self.idle {
            t = t.max(self.clock.now()); // it learnt of this action only now
        }
        // Never before a report the server has answered: that report said it was not begun
        // (after an outage the robot's logical time may lie before it).
        t = t.max(self.last_report);
        if a.kind.starts_with("transfer") && !a.partner_ready {
            // Say it is here (once), then wait for the partner (its arrival revises our plan)
            // or the heartbeat.
            self.idle = true;
            let announced = self.stood_at.as_deref() == Some(self.node.as_str());
            if !announced || self.clock.now() - self.last_report >= self.heartbeat {
                self.report_standing(shared).await;
            } else {
                let rev = plan.revision;
                self.sleep_until(wake_by, Some(shared)).await;
                let _ = rev;
            }
            return;
        }
        // A transfer begins no earlier than now: the partner's readiness was learnt now.
        let t = if a.kind.starts_with("transfer") {
            t.max(self.clock.now())
        } else {
            t
        };
        if t > self.clock.now() {
            self.sleep_until(t.min(wake_by), Some(shared)).await;
            if self.clock.now() - self.last_report >= self.heartbeat {
                self.report_standing(shared).await;
            }
            return; // re-decide: the plan may have changed while waiting
        }
        let (free0, held0) = (self.free, self.held.clone());
        if a.kind.starts_with("transfer") {
            self.out.handovers += 1;
            self.out.handover_wait += t - self.free.max(a.not_before);
        }
        self.free = t + a.duration;
        self.idle = false;
        if let Some(item) = &a.item {
            match a.kind.as_str() {
                "retrieve" | "transfer_receive" => self.held.push(item.clone()),
                _ => self.held.retain(|h| h != item),
            }
        }
        self.pending.push(DoneAction {
            action: a.id,
            time: Some(t),
        });
        let st = StateReport {
            node: Some(self.node.clone()),
            busy_until: Some(self.free),
            done: self.pending.clone(),
            held: self.held.clone(),
            ..StateReport::default()
        };
        match self.send(st).await {
            Some(Sent::Ok(p)) => {
                self.out.actions += 1;
                self.pending.clear();
                self.stood_at = Some(self.node.clone());
                self.adopt(shared, *p);
            }
            Some(Sent::Refused) => {
                self.pending.clear();
                self.free = free0;
                self.held = held0;
                self.refetch(shared).await;
            }
            None => {} // stopping
        }
    }

    async fn refetch(&mut self, shared: &Shared) {
        let url = format!("{}/api/v1/robots/{}/plan", self.server, self.id);
        if let Ok(p) = get_json::<PlanView>(&self.client, &url, Some(&self.token)).await {
            self.adopt(shared, p);
        }
    }

    async fn report_standing(&mut self, shared: &Shared) {
        let st = StateReport {
            node: Some(self.node.clone()),
            busy_until: Some(self.free.max(self.clock.now())),
            done: self.pending.clone(),
            held: self.held.clone(),
            ..StateReport::default()
        };
        match self.send(st).await {
            Some(Sent::Ok(p)) => {
                self.pending.clear();
                self.stood_at = Some(self.node.clone());
                self.adopt(shared, *p);
            }
            Some(Sent::Refused) => {
                self.pending.clear();
                self.refetch(shared).await;
            }
            None => {}
        }
    }

    /// Sends a report, retrying transport failures and 5xx until it gets an answer (or stops).
    async fn send(&mut self, st: StateReport) -> Option<Sent> {
        let url = format!("{}/api/v1/robots/{}/state", self.server, self.id);
        let mut backoff = 0.05;
        loop {
            if self.stopped() {
                return None;
            }
            let res = self
                .client
                .put(&url)
                .bearer_auth(&self.token)
                .json(&st)
                .send()
                .await;
            match res {
                Ok(resp) if resp.status().is_success() => {
                    if let Ok(plan) = resp.json::<PlanView>().await {
                        self.out.reports += 1;
                        self.last_report = self.clock.now();
                        return Some(Sent::Ok(Box::new(plan)));
                    }
                }
                Ok(resp) if resp.status() == StatusCode::CONFLICT => {
                    let why = resp.text().await.unwrap_or_default();
                    tracing::info!("robot {}: report refused: 409 {why}", self.id);
                    self.out.refused += 1;
                    self.last_report = self.clock.now();
                    return Some(Sent::Refused);
                }
                Ok(resp) if resp.status().is_client_error() => {
                    let status = resp.status();
                    let why = resp.text().await.unwrap_or_default();
                    tracing::warn!("robot {}: report refused: {status} {why}", self.id);
                    self.out.refused += 1;
                    return Some(Sent::Refused);
                }
                _ => {}
            }
            self.out.retries += 1;
            tokio::time::sleep(Duration::from_secs_f64(backoff)).await;
            backoff = (backoff * 2.0).min(1.0);
            // Time spent waiting for the server is time the robot stood still: it is free no
            // sooner than now (its logical time must not run behind the clock it reports on).
            self.free = self.free.max(self.clock.now());
        }
    }
}

/// Keeps `shared` at the newest plan by long-polling.
async fn poll(
    client: reqwest::Client,
    url: String,
    token: String,
    shared: Arc<Shared>,
    mut stop: watch::Receiver<bool>,
) {
    loop {
        if *stop.borrow() {
            return;
        }
        let after = shared.plan.lock().map(|p| p.revision).unwrap_or(0);
        let req = client
            .get(format!("{url}?after={after}&wait=20"))
            .bearer_auth(&token)
            .send();
        let res = tokio::select! {
            r = req => r,
            _ = stop.changed() => return,
        };
        match res {
            Ok(resp) if resp.status().is_success() => {
                if let Ok(plan) = resp.json::<PlanView>().await {
                    let newer = shared
                        .plan
                        .lock()
                        .map(|mut p| {
                            let newer = plan.revision > p.revision;
                            if newer {
                                *p = plan;
                            }
                            newer
                        })
                        .unwrap_or(false);
                    if newer {
                        shared.changed.notify_one();
                    }
                }
            }
            _ => tokio::time::sleep(Duration::from_millis(200)).await,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse() {
        let f = parse_faults("dead:bot-2@120, stall:bot-1@60+30,silent:r@5+200").unwrap();
        assert_eq!(
            f,
            vec![
                Fault::Dead {
                    robot: "bot-2".into(),
                    at: 120.0
                },
                Fault::Stall {
                    robot: "bot-1".into(),
                    at: 60.0,
                    secs: 30.0
                },
                Fault::Silent {
                    robot: "r".into(),
                    at: 5.0,
                    secs: 200.0
                },
            ]
        );
        assert!(parse_faults("explode:r@1").is_err());
        assert!(parse_faults("stall:r@1").is_err());
        assert!(parse_faults("dead:r@-1").is_err());
        assert!(parse_faults("").unwrap().is_empty());
    }
}
