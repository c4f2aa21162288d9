//! One simulated robot ([`Bot`]): it follows its plan hop by hop at its speed on its own logical
//! clock, begins and reports actions, obeys its faults, and keeps the newest plan by
//! long-polling ([`poll`]). Start reading at `Bot::run`.

use super::{fetch_map, get_json, Fault, RobotOutcome, Shared, SyncedClock};
use baton::map::Map;
use baton_server::wire::{DoneAction, PlanAction, PlanView, Position, StateReport};
use reqwest::StatusCode;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::sync::{watch, Notify};

/// A simulated robot: what it knows, where it is in its plan and what it did.
pub(super) struct Bot {
    pub(super) id: String,
    pub(super) token: String,
    pub(super) speed: f64,
    pub(super) node: String,
    /// Logical time at which the robot is next free (after its last arrival or action).
    pub(super) free: f64,
    /// True while it has nothing to do (or waits on the server): its next move starts no
    /// earlier than when it learns of it. False while working through its plan: it goes on at
    /// once, without waiting in logical time for the server's answer.
    pub(super) idle: bool,
    pub(super) held: Vec<String>,
    pub(super) pending: Vec<DoneAction>,
    pub(super) client: reqwest::Client,
    pub(super) server: String,
    pub(super) clock: SyncedClock,
    pub(super) map: Arc<dyn Map>,
    pub(super) map_rev: u64,
    pub(super) heartbeat: f64,
    pub(super) report_hops: bool,
    pub(super) last_report: f64,
    /// The node where the server last heard the robot standing (not driving), if it is still
    /// there: a robot that reaches a meeting point before its partner says so at once, so the
    /// partner learns it can hand over without waiting for a heartbeat.
    pub(super) stood_at: Option<String>,
    pub(super) faults: Vec<Fault>,
    pub(super) out: RobotOutcome,
    pub(super) stop: watch::Receiver<bool>,
}

enum Sent {
    Ok(Box<PlanView>),
    Refused,
}

/// What a robot standing (or arriving) at `here` does next with `plan`.
#[derive(Debug, PartialEq)]
enum Step {
    /// Nothing now: idle (heartbeating), with nothing left but End, at End, or paused.
    Wait,
    /// Drive one hop towards this node.
    Drive(String),
    /// Begin this action here (once its time and partner allow).
    Act(PlanAction),
}

/// The decision of [`Bot::step`]: the next action after Start, driven to and then begun. While
/// the plan says `paused` the robot begins no new action and starts no new drive: it waits
/// (and keeps heartbeating) until the plan no longer says so.
fn next_step(plan: &PlanView, here: &str) -> Step {
    if plan.paused {
        return Step::Wait;
    }
    let Some(a) = plan.actions.iter().skip(1).find(|a| a.kind != "start") else {
        return Step::Wait;
    };
    match a.location.as_deref() {
        Some(loc) if loc != here => Step::Drive(loc.to_string()),
        _ if a.kind == "end" => Step::Wait,
        _ => Step::Act(a.clone()),
    }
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

    pub(super) async fn run(mut self) -> RobotOutcome {
        let shared = Arc::new(Shared {
            plan: Mutex::new(PlanView {
                robot: self.id.clone(),
                revision: 0,
                now: 0.0,
                map_revision: self.map_rev,
                active: true,
                alive: true,
                paused: false,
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
        let now = self.clock.now();
        let wake_by = (now + self.heartbeat).min(self.next_fault_time());
        match next_step(&plan, &self.node) {
            Step::Wait => self.idle(shared, wake_by).await,
            Step::Drive(loc) => self.drive_hop(shared, &loc, wake_by).await,
            Step::Act(a) => self.act(shared, &a, &plan, wake_by).await,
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

    fn action(id: u64, kind: &str, at: &str) -> PlanAction {
        PlanAction {
            id,
            kind: kind.into(),
            item: Some("m1".into()).filter(|_| kind == "retrieve"),
            partner: None,
            location: Some(at.into()),
            time: 0.0,
            not_before: 0.0,
            duration: 0.0,
            partner_ready: false,
        }
    }

    fn plan(paused: bool, actions: Vec<PlanAction>) -> PlanView {
        PlanView {
            robot: "bot-1".into(),
            revision: 3,
            now: 0.0,
            map_revision: 0,
            active: true,
            alive: true,
            paused,
            held: Vec::new(),
            actions,
        }
    }

    #[test]
    fn a_paused_robot_neither_drives_nor_acts_and_carries_on_once_resumed() {
        let acts = vec![
            action(1, "start", "dock"),
            action(7, "retrieve", "kitchen"),
            action(2, "end", "dock"),
        ];
        // Away from the pickup: drives there, unless paused.
        assert_eq!(
            next_step(&plan(false, acts.clone()), "dock"),
            Step::Drive("kitchen".into())
        );
        assert_eq!(next_step(&plan(true, acts.clone()), "dock"), Step::Wait);
        // At the pickup: begins the retrieve, unless paused.
        assert_eq!(
            next_step(&plan(false, acts.clone()), "kitchen"),
            Step::Act(acts[1].clone())
        );
        assert_eq!(next_step(&plan(true, acts.clone()), "kitchen"), Step::Wait);
        // Nothing left but End, at the station: waits either way.
        let idle = vec![action(1, "start", "dock"), action(2, "end", "dock")];
        assert_eq!(next_step(&plan(false, idle), "dock"), Step::Wait);
    }
}
