//! The server's state machine: the online [`Planner`] plus what the API needs around it (who
//! made which request, each robot's last report and plan revision, the executed history, the
//! event log). No I/O and no clock: every change is an [`Op`] applied at a given time by
//! [`Core::apply`], so replaying the stored log through a fresh `Core` rebuilds the same state.
//!
//! `apply` first validates the op against the current state and returns an [`ApiError`] without
//! changing anything when it is refused; an op it accepts is one the caller must log.

mod check;
mod clock_text;
mod doors;
mod fate;
pub mod places;
mod reports;
mod story;
mod views;

pub use views::Scope;

use crate::error::{code, ApiError};
use crate::history::History;
use crate::ops::{ItemSpec, Op, ReportSpec, RobotSpec};
use crate::wire::{EventView, RequestStatus, RequestView, Window};
use baton::map::{Map, NodeId};
use baton::model::{Item, ItemIdx, Robot, RobotIdx, Scenario, WindowKind};
use baton::online::{Event, ItemState, Planner, PlannerConfig, RobotState};
use baton::schedule::{Action, ActionId, ActionKind};
use baton::units::{Dist, Time};
use std::collections::{HashMap, VecDeque};
use std::sync::Arc;

/// How many recent events are kept for `Last-Event-ID` resumption.
const EVENT_MEMORY: usize = 4096;

/// Longest detail of an observation's event, in characters (a longer one is cut short).
const OBSERVATION_DETAIL: usize = 1000;

/// `s` cut to at most `max` characters (the last one `…` when cut).
fn clipped(s: &str, max: usize) -> String {
    match s.char_indices().nth(max.saturating_sub(1)) {
        Some((i, _)) if s[i..].chars().nth(1).is_some() => format!("{}…", &s[..i]),
        _ => s.to_string(),
    }
}

/// Default window length when a request gives no `latest`.
pub const DEFAULT_WINDOW: f64 = 600.0;

/// A request's bookkeeping beside the planner's item.
#[derive(Clone, Debug)]
struct ReqRec {
    person: String,
    spec: ItemSpec,
    body_hash: String,
    created: f64,
    picked_at: Option<f64>,
    /// When its delivery began, as the robot reported it (the history's time).
    delivered_at: Option<f64>,
    /// Hand-overs done so far.
    handovers: u32,
    /// The answer given when it was made.
    answer: RequestView,
    /// The events that named it, in words ([`story`]).
    story: Vec<crate::wire::StoryStep>,
}

/// A robot's bookkeeping beside the planner's plan.
#[derive(Clone, Debug, Default)]
struct BotRec {
    /// Last reported node (or the node it drives to) and whether it was driving.
    at: Option<(NodeId, bool)>,
    last_heard: Option<f64>,
    /// Standing at this node since this time (cleared while driving).
    standing_since: Option<(NodeId, f64)>,
    /// Driving: the node it left, when it left, when it reaches `at` (for drawing only).
    drive: Option<(NodeId, f64, f64)>,
    /// Where the robot was last known to be and the earliest it can have been there: the node
    /// it stands at, or the node a drive left and when it left, carried forward from report to
    /// report at the robot's speed with the clock tolerance never added in (see
    /// `Core::anchor_after` in `reports.rs`).
    anchor: Option<(NodeId, f64)>,
    revision: u64,
    sig: Vec<(ActionId, bool)>,
    decommissioned: bool,
    /// Paused by an operator ([`Op::Pause`]): its plan says so; the planner is not told.
    paused: bool,
}

impl BotRec {
    /// Whether its last report had it driving the edge from `from` to `to` (a report of the
    /// same drive is a heartbeat on a long edge).
    fn drives(&self, from: NodeId, to: NodeId) -> bool {
        self.at == Some((to, true)) && self.drive.is_some_and(|(f0, _, _)| f0 == from)
    }
}

/// What an accepted op did.
#[derive(Clone, Debug, Default)]
pub struct Applied {
    /// False only for a tick that changed nothing (such ticks are not logged).
    pub changed: bool,
    /// The new request's item, for `Request`.
    pub item: Option<ItemIdx>,
    /// The robot concerned, for robot ops.
    pub robot: Option<RobotIdx>,
    /// Robots whose plan revision grew, with the new revision.
    pub revisions: Vec<(RobotIdx, u64)>,
    /// Events, already numbered.
    pub events: Vec<EventView>,
}

/// The server's state (see the module docs).
#[derive(Debug)]
pub struct Core {
    planner: Planner,
    base: Arc<dyn Map>,
    /// Edges closed one by one by operators.
    blocked: Vec<(NodeId, NodeId)>,
    /// Doors closed by name (their edges are closed too; see `doors`).
    closed_doors: Vec<String>,
    map_rev: u64,
    reqs: Vec<ReqRec>,
    bots: Vec<BotRec>,
    history: History,
    /// Actions recorded as begun, with the time the robot reported (`None` for a hand-over
    /// half recorded with its partner's report).
    done_ids: HashMap<ActionId, Option<f64>>,
    idem: HashMap<(String, String), ItemIdx>,
    events: VecDeque<EventView>,
    event_seq: u64,
    last_t: f64,
    ops: u64,
    /// Wall-clock epoch and request horizon (settings, not logged; see `clock_text`).
    clock: clock_text::ClockSettings,
    /// What each accepted request's owner was last told of its fate ([`fate`]).
    fates: fate::Fates,
    /// Replaying the stored log: reports were checked when they were first made, and are
    /// trusted now (the report rules may have changed since; the log must replay as it ran).
    replaying: bool,
    /// How reports are judged ([`ReportRules`]).
    rules: ReportRules,
    /// The item actions the op being applied recorded as begun, with their places and times
    /// (the robot's report of several actions arrives at one time, from one place); read by
    /// [`Core::action_behind`], cleared with each op.
    acted: Vec<Acted>,
}

/// An item action a report recorded as begun: where and when it happened, which the event it
/// causes tells (not the place the robot reports from, nor the time the report arrives).
#[derive(Clone, Copy, Debug)]
struct Acted {
    item: ItemIdx,
    kind: ActionKind,
    place: Option<NodeId>,
    time: f64,
}

/// How robot reports are judged (core/reports.rs). Times are server seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReportRules {
    /// Clock skew allowed between a robot and the server: a reported time may lie this much
    /// after the server's clock, or before the robot's previous report.
    pub clock_tolerance: f64,
    /// A robot may seem this much faster than its speed (0.1: 10%) before a move is refused
    /// as impossible (odometry, rounding, a shorter path than the map's).
    pub speed_tolerance: f64,
    /// Latest a reported future time (`busy_until`, an arrival) may lie after now.
    pub horizon: f64,
}

impl Default for ReportRules {
    fn default() -> Self {
        ReportRules {
            clock_tolerance: 2.0,
            speed_tolerance: 0.1,
            horizon: 86_400.0,
        }
    }
}

fn item_id(m: ItemIdx) -> String {
    format!("m{}", m + 1)
}

/// Parses a request id (`m17`) into an item index.
pub fn parse_item_id(id: &str) -> Option<ItemIdx> {
    let n: usize = id.strip_prefix('m')?.parse().ok()?;
    n.checked_sub(1)
}

fn kind_word(k: ActionKind) -> &'static str {
    match k {
        ActionKind::Start => "start",
        ActionKind::Retrieve => "retrieve",
        ActionKind::Deliver => "deliver",
        ActionKind::TransferSend => "transfer_send",
        ActionKind::TransferReceive => "transfer_receive",
        ActionKind::End => "end",
        ActionKind::Return => "return",
    }
}

impl Core {
    /// A core for the scenario's map, parameters and robots (its items are ignored: requests
    /// arrive through the API), at time 0.
    pub fn new(mut sc: Scenario, cfg: PlannerConfig) -> Core {
        sc.items.clear();
        for r in &mut sc.robots {
            r.carrying.clear();
        }
        let base = Arc::clone(&sc.map);
        let n = sc.robots.len();
        let planner = Planner::new(sc, cfg, Time::ZERO);
        let mut history = History::default();
        for r in 0..n {
            history.add_robot(planner.scenario(), r);
        }
        let mut core = Core {
            planner,
            base,
            blocked: Vec::new(),
            closed_doors: Vec::new(),
            map_rev: 0,
            reqs: Vec::new(),
            bots: vec![BotRec::default(); n],
            history,
            done_ids: HashMap::new(),
            idem: HashMap::new(),
            events: VecDeque::new(),
            event_seq: 0,
            last_t: 0.0,
            ops: 0,
            clock: clock_text::ClockSettings::default(),
            fates: fate::Fates::default(),
            replaying: false,
            rules: ReportRules::default(),
            acted: Vec::new(),
        };
        for r in 0..n {
            core.bots[r].sig = core.signature(r).collect();
        }
        core
    }

    /// Sets how robot reports are judged.
    pub fn set_report_rules(&mut self, rules: ReportRules) {
        self.rules = rules;
    }
    /// How robot reports are judged.
    pub fn report_rules(&self) -> ReportRules {
        self.rules
    }
    /// While `true`, logged reports are trusted (see the field's docs); set around a replay.
    pub fn set_replaying(&mut self, on: bool) {
        self.replaying = on;
    }
    /// The planner.
    pub fn planner(&self) -> &Planner {
        &self.planner
    }
    /// Time of the last applied op.
    pub fn last_time(&self) -> f64 {
        self.last_t
    }
    /// Ops applied so far.
    pub fn ops_applied(&self) -> u64 {
        self.ops
    }
    fn sc(&self) -> &Scenario {
        self.planner.scenario()
    }
    /// Robot index of an id.
    pub fn robot_index(&self, id: &str) -> Option<RobotIdx> {
        self.sc().robot_index(id)
    }
    /// Robot id of an index.
    pub fn robot_id(&self, r: RobotIdx) -> &str {
        &self.sc().robots[r].id
    }
    /// Number of robots.
    pub fn robot_count(&self) -> usize {
        self.bots.len()
    }
    /// Item index of a request id, if it exists.
    pub fn item_index(&self, id: &str) -> Option<ItemIdx> {
        parse_item_id(id).filter(|&m| m < self.reqs.len())
    }
    /// Who made a request.
    pub fn owner(&self, m: ItemIdx) -> &str {
        &self.reqs[m].person
    }
    /// The request an idempotency key was used for.
    pub fn idempotent(&self, person: &str, key: &str) -> Option<ItemIdx> {
        self.idem
            .get(&(person.to_string(), key.to_string()))
            .copied()
    }
    /// The body hash stored with a request.
    pub fn body_hash(&self, m: ItemIdx) -> &str {
        &self.reqs[m].body_hash
    }
    /// The answer given when request `m` was made.
    pub fn answer(&self, m: ItemIdx) -> &RequestView {
        &self.reqs[m].answer
    }
    /// Whether an operator paused robot `r` ([`Op::Pause`]).
    pub fn is_paused(&self, r: RobotIdx) -> bool {
        self.bots[r].paused
    }
    /// A robot's current plan revision.
    pub fn revision(&self, r: RobotIdx) -> u64 {
        self.bots[r].revision
    }
    /// Every robot's revision.
    pub fn revisions(&self) -> Vec<u64> {
        self.bots.iter().map(|b| b.revision).collect()
    }
    /// Map revision.
    pub fn map_revision(&self) -> u64 {
        self.map_rev
    }
    /// The scope a caller sees views in.
    pub fn scope_of(&self, caller: &crate::auth::Caller) -> Scope {
        use crate::auth::Caller;
        match caller {
            Caller::Operator => Scope::All,
            Caller::Person(p) => Scope::Person(p.clone()),
            // A robot the core does not know sees nothing of the fleet's plans.
            Caller::Robot(id) => Scope::Robot(self.robot_index(id).unwrap_or(usize::MAX)),
        }
    }
    /// Recent events with `seq > after`, oldest first.
    pub fn events_after(&self, after: u64) -> Vec<EventView> {
        self.events
            .iter()
            .filter(|e| e.seq > after)
            .cloned()
            .collect()
    }
    /// Sequence number of the last event.
    pub fn event_seq(&self) -> u64 {
        self.event_seq
    }

    fn node(&self, field: &str, name: &str) -> Result<NodeId, ApiError> {
        self.base
            .node(name)
            .ok_or_else(|| self.no_place(field, name))
    }

    fn robot(&self, id: &str) -> Result<RobotIdx, ApiError> {
        self.robot_index(id)
            .ok_or_else(|| ApiError::not_found("robot", format!("no robot {id:?}")))
    }

    /// Validates and applies one op at time `t` (clamped so time never runs backwards).
    ///
    /// # Errors
    /// The op is refused and nothing changed.
    pub fn apply(&mut self, t: f64, op: &Op) -> Result<Applied, ApiError> {
        let t = t.max(self.last_t);
        self.check(t, op)?;
        self.last_t = t;
        self.acted.clear();
        let before: Vec<u64> = self.versions();
        let mut out = Applied {
            changed: true,
            ..Applied::default()
        };
        let mut raw: Vec<Event> = Vec::new();
        let now = Time(t);
        match op {
            Op::Request {
                person,
                key,
                body_hash,
                spec,
            } => {
                raw.extend(self.planner.advance(now, &[]));
                let Some(m) = self.request(t, person, spec, body_hash) else {
                    // The planner refused what `check` accepted (a bug); the advance stands.
                    self.absorb(t, raw, &mut out);
                    self.update_revisions(t, &mut out);
                    self.ops += 1;
                    return Ok(out);
                };
                if let Some(k) = key {
                    self.idem.insert((person.clone(), k.clone()), m);
                }
                out.item = Some(m);
                let a = &self.reqs[m].answer;
                let kind = if a.accepted {
                    "request_accepted"
                } else {
                    "request_rejected"
                };
                let detail = a.reason.clone();
                self.push_event(&mut out, t, kind, None, Some(m), detail);
            }
            Op::Cancel { item } => {
                raw.extend(self.planner.advance(now, &[]));
                let m = parse_item_id(item).unwrap_or(usize::MAX);
                // Checked cancellable above; the planner agrees by construction.
                let _ = self.planner.cancel(m);
                out.item = Some(m);
                self.push_event(&mut out, t, "request_cancelled", None, Some(m), None);
            }
            Op::Report { reports } => {
                let states: Vec<RobotState> = reports
                    .iter()
                    .map(|rep| self.record_report(t, rep))
                    .collect();
                raw.extend(self.planner.advance(now, &states));
                out.robot = states.first().map(|s| s.robot);
            }
            Op::Tick => {
                raw.extend(self.planner.advance(now, &[]));
            }
            Op::Resume => {
                // Not advanced first: the advance would judge the downtime. Robots get the
                // clock tolerance on top of their dead timeout to reconnect.
                self.planner.resume(now, Time(self.rules.clock_tolerance));
            }
            Op::Register { robot } => {
                raw.extend(self.planner.advance(now, &[]));
                let r = self.register(robot)?;
                out.robot = Some(r);
                self.push_event(&mut out, t, "robot_registered", Some(r), None, None);
            }
            Op::Decommission { robot } => {
                raw.extend(self.planner.advance(now, &[]));
                let r = self.robot(robot)?;
                self.bots[r].decommissioned = true;
                self.planner.decommission(r);
                out.robot = Some(r);
                self.push_event(&mut out, t, "robot_decommissioned", Some(r), None, None);
            }
            Op::Recommission { robot } => {
                raw.extend(self.planner.advance(now, &[]));
                let r = self.robot(robot)?;
                self.bots[r].decommissioned = false;
                self.planner.recommission(r);
                out.robot = Some(r);
                self.push_event(&mut out, t, "robot_recommissioned", Some(r), None, None);
            }
            Op::Dead { robot } => {
                raw.extend(self.planner.advance(now, &[]));
                let r = self.robot(robot)?;
                if self.planner.is_alive(r) {
                    raw.extend(self.planner.robot_dead(r));
                }
                out.robot = Some(r);
            }
            Op::Unreachable { robots } | Op::Reachable { robots } => {
                // Advanced first, judging the time up to now as a tick would; then the marks.
                raw.extend(self.planner.advance(now, &[]));
                let on = matches!(op, Op::Unreachable { .. });
                // Robots get the clock tolerance on top of their dead timeout to reconnect,
                // as after a restart.
                let slack = Time(self.rules.clock_tolerance);
                for id in robots {
                    if let Some(r) = self.robot_index(id) {
                        self.planner.set_unreachable(r, on, slack);
                    }
                }
                let kind = if on {
                    "robots_unreachable"
                } else {
                    "robots_reachable"
                };
                self.push_event(&mut out, t, kind, None, None, Some(robots.join(", ")));
            }
            Op::Observe {
                robot,
                kind,
                detail,
            } => {
                // The event log only: the planner is neither advanced nor told.
                let r = self.robot(robot)?;
                out.robot = Some(r);
                let detail = (!detail.is_empty()).then(|| clipped(detail, OBSERVATION_DETAIL));
                self.push_event(&mut out, t, kind, Some(r), None, detail);
            }
            Op::Pause { robot } | Op::Unpause { robot } => {
                raw.extend(self.planner.advance(now, &[]));
                let r = self.robot(robot)?;
                let on = matches!(op, Op::Pause { .. });
                self.bots[r].paused = on;
                out.robot = Some(r);
                let kind = if on { "robot_paused" } else { "robot_resumed" };
                self.push_event(&mut out, t, kind, Some(r), None, None);
            }
            Op::Block { from, to } | Op::Reopen { from, to } => {
                raw.extend(self.planner.advance(now, &[]));
                let e = (self.node("from", from)?, self.node("to", to)?);
                let block = matches!(op, Op::Block { .. });
                if block {
                    self.blocked.push(e);
                } else {
                    self.blocked.retain(|&(a, b)| (a, b) != e && (b, a) != e);
                }
                self.map_changed();
                let kind = if block {
                    "edge_blocked"
                } else {
                    "edge_reopened"
                };
                self.push_event(
                    &mut out,
                    t,
                    kind,
                    None,
                    None,
                    Some(format!("{from} – {to}")),
                );
            }
            Op::CloseDoor { door } | Op::OpenDoor { door } => {
                raw.extend(self.planner.advance(now, &[]));
                let close = matches!(op, Op::CloseDoor { .. });
                self.set_door(door, close);
                self.map_changed();
                let kind = if close { "door_closed" } else { "door_opened" };
                self.push_event(&mut out, t, kind, None, None, Some(door.clone()));
            }
        }
        self.absorb(t, raw, &mut out);
        self.update_revisions(t, &mut out);
        self.note_fates(t, &mut out);
        self.note_stories(&out);
        if matches!(op, Op::Tick) {
            out.changed = !out.events.is_empty() || self.versions() != before;
        }
        if out.changed {
            self.ops += 1;
        }
        Ok(out)
    }

    fn versions(&self) -> Vec<u64> {
        self.planner
            .schedule()
            .plans
            .iter()
            .map(|p| p.version)
            .collect()
    }

    /// The planner's item for request `s` at time `t` (the next item index's id; an unknown
    /// node name, which [`Core::check_request`] refuses first, becomes node 0).
    fn item_of(&self, t: f64, s: &ItemSpec) -> Item {
        let sc = self.planner.scenario();
        let m = sc.items.len();
        Item {
            release: Time(t),
            size: s.size,
            windows: Some(if s.hard {
                WindowKind::Hard
            } else {
                WindowKind::Soft
            }),
            ..Item::new(
                item_id(m),
                sc.map.node(&s.pickup).unwrap_or(0),
                sc.map.node(&s.dropoff).unwrap_or(0),
                Time(s.earliest),
                Time(s.latest),
            )
        }
    }

    fn request(&mut self, t: f64, person: &str, s: &ItemSpec, body_hash: &str) -> Option<ItemIdx> {
        let m = self.planner.scenario().items.len();
        let item = self.item_of(t, s);
        if self.planner.request(item).is_err() {
            return None;
        }
        self.reqs.push(ReqRec {
            person: person.to_string(),
            spec: s.clone(),
            body_hash: body_hash.to_string(),
            created: t,
            picked_at: None,
            delivered_at: None,
            handovers: 0,
            answer: placeholder_view(m, s, t, person),
            story: Vec::new(),
        });
        let view = self.request_view(m);
        self.reqs[m].answer = view;
        Some(m)
    }

    fn register(&mut self, s: &RobotSpec) -> Result<RobotIdx, ApiError> {
        let sc = self.planner.scenario();
        let robot = Robot {
            id: s.id.clone(),
            start: sc.map.node(&s.start).unwrap_or(0),
            end: s.station.as_deref().and_then(|n| sc.map.node(n)),
            capacity: s.capacity,
            speed: s.speed,
            budget: Dist(s.budget),
            available_from: Time(self.last_t),
            end_latest: None,
            carrying: Vec::new(),
            zone: None,
        };
        let r = self
            .planner
            .add_robot(robot)
            .map_err(|e| ApiError::invalid(code::INVALID_VALUE, e.field(), e.reason()))?;
        self.bots.push(BotRec::default());
        self.history.add_robot(self.planner.scenario(), r);
        Ok(r)
    }

    /// Records a report's begun actions in the history and returns the planner's state.
    fn record_report(&mut self, t: f64, rep: &ReportSpec) -> RobotState {
        let r = self.robot_index(&rep.robot).unwrap_or(0);
        let at = self.base.node(&rep.at).unwrap_or(0);
        let mut w = self.last_known(r);
        let mut done = Vec::new();
        for &(id, time) in &rep.done {
            if self.done_ids.contains_key(&id) {
                continue;
            }
            self.done_ids.insert(id, Some(time));
            let plan = &self.planner.schedule().plans[r];
            let Some(a) = plan.actions.iter().find(|a| a.id == id).copied() else {
                continue;
            };
            let sc = self.planner.scenario();
            let mut when = time
                .min(t)
                .max(self.history.ready_at(sc, &*self.base, r, a.loc));
            let partner_half = if a.kind.is_transfer() {
                let p = a.partner.unwrap_or(r);
                let half = self.planner.schedule().plans[p]
                    .actions
                    .iter()
                    .find(|b| b.link == a.link && b.kind.is_transfer())
                    .copied();
                if let Some(h) = half {
                    when = when.max(self.history.ready_at(sc, &*self.base, p, h.loc));
                }
                half.map(|h| (p, h))
            } else {
                None
            };
            self.history.record(self.planner.scenario(), r, &a, when);
            if let Some(n) = a.loc {
                w = self.advance(r, w, n, when);
            }
            if let Some((p, h)) = partner_half {
                self.done_ids.insert(h.id, None);
                self.history.record(self.planner.scenario(), p, &h, when);
            }
            if let Some(m) = a.item {
                match a.kind {
                    ActionKind::Retrieve => self.reqs[m].picked_at = Some(when),
                    ActionKind::Deliver => self.reqs[m].delivered_at = Some(when),
                    _ => {}
                }
                self.acted.push(Acted {
                    item: m,
                    kind: a.kind,
                    place: a.loc,
                    time: when,
                });
            }
            done.push(id);
        }
        let from = rep.from.as_deref().and_then(|f| self.base.node(f));
        let anchor = self.anchor_after(r, w, t, (at, rep.moving), from);
        let bot = &mut self.bots[r];
        bot.anchor = Some(anchor);
        bot.drive = match (rep.moving, from) {
            // The same edge as before (a heartbeat on a long edge) keeps its departure.
            (true, Some(f)) if bot.drives(f, at) => bot.drive,
            (true, Some(f)) => Some((f, t, rep.ready_at)),
            _ => None,
        };
        bot.at = Some((at, rep.moving));
        bot.last_heard = Some(t);
        if rep.moving {
            bot.standing_since = None;
        } else if bot.standing_since.is_none_or(|(n, _)| n != at) {
            bot.standing_since = Some((at, rep.ready_at.min(t)));
        }
        let ready_at = if rep.ready_at.is_finite() {
            rep.ready_at.max(t)
        } else {
            t
        };
        RobotState {
            robot: r,
            at,
            ready_at: Time(ready_at),
            done,
        }
    }

    fn push_event(
        &mut self,
        out: &mut Applied,
        t: f64,
        kind: &str,
        robot: Option<RobotIdx>,
        item: Option<ItemIdx>,
        detail: Option<String>,
    ) {
        self.event_seq += 1;
        let ev = EventView {
            seq: self.event_seq,
            time: t,
            kind: kind.to_string(),
            robot: robot.map(|r| self.robot_id(r).to_string()),
            to_robot: None,
            item: item.map(item_id),
            revision: None,
            detail,
            owner: item
                .and_then(|m| self.reqs.get(m))
                .map(|q| q.person.clone()),
        };
        self.events.push_back(ev.clone());
        if self.events.len() > EVENT_MEMORY {
            self.events.pop_front();
        }
        out.events.push(ev);
    }

    /// Where and when the action behind an item event of `kind` about `item` happened, if a
    /// report of the op being applied began it ([`Acted`]).
    fn action_behind(&self, kind: &str, item: ItemIdx) -> Option<(Option<NodeId>, f64)> {
        let of_kind: fn(ActionKind) -> bool = match kind {
            "item_picked_up" => |k| k == ActionKind::Retrieve,
            "item_transferred" => ActionKind::is_transfer,
            "item_delivered" => |k| k == ActionKind::Deliver,
            "item_returned" => |k| k == ActionKind::Return,
            _ => return None,
        };
        self.acted
            .iter()
            .rev()
            .find(|a| a.item == item && of_kind(a.kind))
            .map(|a| (a.place, a.time))
    }

    /// Turns planner events into API events and keeps the history's deaths.
    fn absorb(&mut self, t: f64, raw: Vec<Event>, out: &mut Applied) {
        for e in raw {
            match e {
                Event::PickedUp { item, robot } => {
                    self.push_event(out, t, "item_picked_up", Some(robot), Some(item), None)
                }
                Event::Transferred { item, from, to } => {
                    if let Some(q) = self.reqs.get_mut(item) {
                        q.handovers += 1;
                    }
                    self.push_event(out, t, "item_transferred", Some(from), Some(item), None);
                    if let Some(ev) = out.events.last_mut() {
                        ev.to_robot = Some(self.robot_id(to).to_string());
                    }
                    let to_id = self.robot_id(to).to_string();
                    if let Some(ev) = self.events.back_mut() {
                        ev.to_robot = Some(to_id);
                    }
                }
                Event::Delivered {
                    item,
                    robot,
                    lateness,
                } => {
                    // Late by when the delivery began, not by when the report came.
                    let lateness = match self.action_behind("item_delivered", item) {
                        Some((_, time)) => {
                            Time((time - self.planner.scenario().items[item].latest.0).max(0.0))
                        }
                        None => lateness,
                    };
                    let detail =
                        (lateness.0 > 0.0).then(|| format!("{} late", self.span_text(lateness.0)));
                    self.push_event(out, t, "item_delivered", Some(robot), Some(item), detail)
                }
                Event::Returned { item, robot } => {
                    self.push_event(out, t, "item_returned", Some(robot), Some(item), None)
                }
                Event::Delayed { robot } => {
                    self.push_event(out, t, "robot_delayed", Some(robot), None, None)
                }
                Event::Dead { robot } => {
                    self.history.died(robot, t);
                    self.push_event(out, t, "robot_dead", Some(robot), None, None)
                }
                Event::Lost { item, robot } => {
                    let why = format!(
                        "it was aboard robot {} when the robot was declared dead",
                        self.robot_id(robot)
                    );
                    self.push_event(out, t, "item_lost", Some(robot), Some(item), Some(why))
                }
                Event::Back { robot } => {
                    self.history.back(robot);
                    self.push_event(out, t, "robot_back", Some(robot), None, None)
                }
                Event::Revised { .. } => {}
            }
        }
    }

    /// The robot's next action to do: the first after Start and carried Retrieves.
    fn next_action(&self, r: RobotIdx) -> Option<&Action> {
        self.planner.schedule().plans[r]
            .actions
            .iter()
            .skip(1)
            .find(|a| !a.carried)
    }

    /// Whether robot `r`'s transfer `a` can happen now: its partner stands at the meeting point
    /// with the other half as its next action.
    fn partner_ready(&self, r: RobotIdx, a: &Action) -> bool {
        let Some(p) = a.partner.filter(|&p| p != r && p < self.bots.len()) else {
            return false;
        };
        if !self.planner.is_alive(p) {
            return false;
        }
        let standing = matches!(self.bots[p].at, Some((n, false)) if Some(n) == a.loc);
        standing
            && self
                .next_action(p)
                .is_some_and(|b| b.link == a.link && b.kind.is_transfer())
    }

    /// What a robot's revision stands for: its next actions (with, for hand-overs, whether the
    /// partner is ready), whether it is active and alive, and (only while paused, so the
    /// signatures of robots never paused are what they were before pausing existed and
    /// replayed revisions stay those stored) that it is paused.
    fn signature(&self, r: RobotIdx) -> impl Iterator<Item = (ActionId, bool)> + '_ {
        let plan = &self.planner.schedule().plans[r];
        let paused = self.bots.get(r).is_some_and(|b| b.paused);
        plan.actions
            .iter()
            .skip(1)
            .filter(|a| !a.carried)
            .map(move |a| (a.id, a.kind.is_transfer() && self.partner_ready(r, a)))
            .chain(std::iter::once((
                u64::from(plan.active),
                self.planner.is_alive(r),
            )))
            .chain(paused.then_some((ActionId::MAX, true)))
    }

    fn update_revisions(&mut self, t: f64, out: &mut Applied) {
        for r in 0..self.bots.len() {
            // Compared without building it: after most ops most robots' plans are as they were.
            if self.signature(r).eq(self.bots[r].sig.iter().copied()) {
                continue;
            }
            self.bots[r].sig = self.signature(r).collect();
            self.bots[r].revision += 1;
            let rev = self.bots[r].revision;
            out.revisions.push((r, rev));
            self.push_event(out, t, "plan_revised", Some(r), None, None);
            if let Some(ev) = out.events.last_mut() {
                ev.revision = Some(rev);
            }
            if let Some(ev) = self.events.back_mut() {
                ev.revision = Some(rev);
            }
        }
    }
}

fn placeholder_view(m: ItemIdx, s: &ItemSpec, t: f64, person: &str) -> RequestView {
    RequestView {
        id: item_id(m),
        accepted: false,
        status: RequestStatus::Rejected,
        reason: None,
        robots: Vec::new(),
        pickup_time: None,
        delivery_time: None,
        pickup: s.pickup.clone(),
        dropoff: s.dropoff.clone(),
        earliest: s.earliest,
        latest: s.latest,
        window: if s.hard { Window::Hard } else { Window::Soft },
        size: s.size,
        created: t,
        handovers: 0,
        by: person.to_string(),
    }
}

/// The API status of a planner item state.
pub fn status_of(s: &ItemState) -> RequestStatus {
    match s {
        ItemState::Planned => RequestStatus::Planned,
        ItemState::Held(_) => RequestStatus::PickedUp,
        ItemState::Delivered(_) => RequestStatus::Delivered,
        ItemState::Rejected(_) => RequestStatus::Rejected,
        ItemState::Returning(_) => RequestStatus::Returning,
        ItemState::Cancelled => RequestStatus::Cancelled,
        ItemState::Lost(_) => RequestStatus::Lost,
    }
}
