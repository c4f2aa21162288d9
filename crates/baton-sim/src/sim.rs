//! The execution simulator: robots drive the planner's schedule on the map in simulated time,
//! with faults, and the planner only learns what they report.
//!
//! - Requests reach the planner at their `release` time, one at a time (the planner never sees
//!   a request before it is released, so the history up to `t` does not depend on later ones).
//! - A robot drives its next action's location hop by hop along shortest paths, committing to
//!   each edge once on it; it waits there until the action's scheduled time (a transfer waits
//!   for its partner too) and then acts. Delays from the fault spec lengthen edges.
//! - Robots report to [`baton::online::Planner::advance`] every `report_interval` and whenever
//!   they begin an action. A dead robot stops reporting; the planner's own timeout finds it, and
//!   its own delay threshold finds late robots: the simulator never calls those handlers.
//! - The output is the executed history in `baton-plan/1` form: each action once, at the time it
//!   happened, with a `visit` where a robot changed course, `died_at` and `lost` for dead robots,
//!   `cancelled`, and a `return` for a cancelled item that was aboard.
//!
//! Everything random comes from one seed, so a run replays exactly.

use crate::faults::FaultSpec;
use baton::format::plan::{ActionEntry, ActionKindWire, PlanFile, RobotPlan, Summary, PLAN_FORMAT};
/// Totals of an executed history (moved next to the plan format; kept here for its users).
pub use baton::format::summary::summarize;
use baton::map::{leg, without_edges, Map, NodeId};
use baton::model::{ItemIdx, RobotIdx, Scenario};
use baton::online::{Event, ItemState, Planner, PlannerConfig, Replanner, RobotState};
use baton::schedule::{ActionId, ActionKind};
use baton::units::Time;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;
use std::time::Instant;

/// Settings of one simulated run.
#[derive(Clone, Debug)]
pub struct SimConfig {
    /// The planner's thresholds and auction switches.
    pub planner: PlannerConfig,
    /// How often every live robot reports.
    pub report_interval: Time,
    /// Seed of the fault draws.
    pub seed: u64,
    /// Faults to inject.
    pub faults: FaultSpec,
    /// Idle-time schedule improvement ([`baton::online::Planner::improve`]): ruin-and-recreate
    /// iterations per simulated minute (60 time units), run at each report tick for the time
    /// since the last; 0 turns it off. Counted in iterations, not seconds, so a run replays
    /// exactly from its seed.
    pub improve_per_minute: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            planner: PlannerConfig::default(),
            report_interval: Time(1.0),
            seed: 0,
            faults: FaultSpec::default(),
            improve_per_minute: 0.0,
        }
    }
}

impl SimConfig {
    /// This configuration for one run of an experiment: seeded with `seed`, and planning with
    /// transfers (and the joint bids that go with them) or without.
    pub fn for_run(&self, seed: u64, transfers: bool) -> SimConfig {
        let mut cfg = self.clone();
        cfg.seed = seed;
        cfg.planner.auction.transfers = transfers;
        cfg.planner.auction.joint = transfers;
        cfg
    }
}

/// What one run produced.
#[derive(Clone, Debug)]
pub struct SimOutcome {
    /// The executed history (`baton-plan/1` with history additions).
    pub history: PlanFile,
    /// Wall-clock seconds the planner took to answer each request.
    pub latencies: Vec<f64>,
    /// What happened, with simulated times.
    pub events: Vec<(Time, Event)>,
    /// Requests accepted.
    pub accepted: usize,
    /// Simulated time at which the run ended.
    pub end_time: Time,
    /// True when the run stopped at its time limit with work left (a bug or an impossible plan).
    pub timed_out: bool,
    /// Auction counters of the planner.
    pub auction: baton::auction::AuctionStats,
}

#[derive(Clone, Debug)]
struct Bot {
    node: NodeId,
    moving: Option<(NodeId, Time)>,
    busy_until: Time,
    alive: bool,
    died_at: Option<Time>,
    hist: Vec<ActionEntry>,
    holding: Vec<String>,
    unreported: Vec<ActionId>,
    wake: Time,
    /// Location of the last history entry, and where the robot was heading since.
    leg_from: NodeId,
    leg_target: Option<Option<NodeId>>,
    finished: Option<Time>,
    waiting_for: Option<RobotIdx>,
}

const EPS: f64 = 1e-9;

struct Sim<'a> {
    sc: &'a Scenario,
    cfg: &'a SimConfig,
    planner: Planner,
    bots: Vec<Bot>,
    rng: ChaCha8Rng,
    /// Scenario item → planner item.
    pmap: Vec<Option<ItemIdx>>,
    cancelled: Vec<String>,
    lost: Vec<String>,
    events: Vec<(Time, Event)>,
    latencies: Vec<f64>,
    accepted: usize,
    blocked: Vec<(NodeId, NodeId)>,
    /// Stop just before this many requests have been made, keeping the planner and the request.
    stop_before: Option<usize>,
    snapshot: Option<(Planner, baton::model::Item)>,
    /// Improvement iterations earned and not yet spent, and the time they were counted to.
    improve_credit: f64,
    improved_until: Time,
}

/// The planner's state just before the `k`-th request (0-based) of an online run, with that
/// request: for measuring one request in context. `None` when the run makes fewer requests.
pub fn snapshot_before(
    sc: &Scenario,
    cfg: &SimConfig,
    k: usize,
) -> Option<(Planner, baton::model::Item)> {
    let mut sim = Sim::new(sc, cfg);
    sim.stop_before = Some(k);
    sim.run();
    sim.snapshot
}

/// What an online planner knows of `sc` at time 0: the map, the robots and only the items aboard
/// them at the start (every other item is requested at its release). Also the planner's index of
/// each scenario item known so far (`None` for items still to be requested). The simulator and
/// the Python package's online planner start from this.
pub fn known_at_start(sc: &Scenario) -> (Scenario, Vec<Option<ItemIdx>>) {
    let carried: Vec<ItemIdx> = sc
        .robots
        .iter()
        .flat_map(|r| r.carrying.iter().copied())
        .collect();
    let mut known = sc.clone();
    known.items = carried.iter().map(|&m| sc.items[m].clone()).collect();
    for r in &mut known.robots {
        r.carrying = r
            .carrying
            .iter()
            .map(|m| carried.iter().position(|c| c == m).unwrap_or(0))
            .collect();
    }
    let mut pmap = vec![None; sc.items.len()];
    for (k, &m) in carried.iter().enumerate() {
        pmap[m] = Some(k);
    }
    (known, pmap)
}

/// Runs a scenario online from time 0 to the last delivery (see the module docs).
pub fn simulate(sc: &Scenario, cfg: &SimConfig) -> SimOutcome {
    simulate_with(sc, cfg, None)
}

/// [`simulate`] with requests answered by `replanner` instead of the auction (see
/// [`baton::online::Replanner`]); faults are still handled by the planner's auction.
pub fn simulate_with(
    sc: &Scenario,
    cfg: &SimConfig,
    replanner: Option<Arc<dyn Replanner>>,
) -> SimOutcome {
    let mut sim = Sim::new(sc, cfg);
    sim.planner.set_replanner(replanner);
    let (end_time, timed_out) = sim.run();
    let history = sim.history();
    SimOutcome {
        history,
        latencies: sim.latencies,
        events: sim.events,
        accepted: sim.accepted,
        end_time,
        timed_out,
        auction: sim.planner.auction_stats(),
    }
}

fn entry(
    kind: ActionKindWire,
    item: Option<String>,
    partner: Option<String>,
    location: Option<String>,
    time: Time,
    dur: Time,
) -> ActionEntry {
    ActionEntry {
        id: None,
        kind,
        item,
        partner,
        location,
        time: time.0,
        duration: dur.0,
        carried: false,
    }
}

impl<'a> Sim<'a> {
    fn new(sc: &'a Scenario, cfg: &'a SimConfig) -> Sim<'a> {
        let (known, pmap) = known_at_start(sc);
        let planner = Planner::new(known, cfg.planner, Time::ZERO);
        let bots = sc
            .robots
            .iter()
            .map(|r| Bot {
                node: r.start,
                moving: None,
                busy_until: r.available_from,
                alive: true,
                died_at: None,
                hist: vec![entry(
                    ActionKindWire::Start,
                    None,
                    None,
                    Some(sc.map.name(r.start)),
                    r.available_from,
                    Time::ZERO,
                )],
                holding: r.carrying.iter().map(|&m| sc.items[m].id.clone()).collect(),
                unreported: Vec::new(),
                wake: r.available_from,
                leg_from: r.start,
                leg_target: None,
                finished: None,
                waiting_for: None,
            })
            .collect();
        let mut sim = Sim {
            sc,
            cfg,
            planner,
            bots,
            rng: ChaCha8Rng::seed_from_u64(cfg.seed),
            pmap,
            cancelled: Vec::new(),
            lost: Vec::new(),
            events: Vec::new(),
            latencies: Vec::new(),
            accepted: 0,
            blocked: Vec::new(),
            stop_before: None,
            snapshot: None,
            improve_credit: 0.0,
            improved_until: Time::ZERO,
        };
        // Carried items appear in the history as carried retrieves.
        for (r, robot) in sc.robots.iter().enumerate() {
            for &m in &robot.carrying {
                let mut e = entry(
                    ActionKindWire::Retrieve,
                    Some(sc.items[m].id.clone()),
                    None,
                    Some(sc.map.name(robot.start)),
                    robot.available_from,
                    Time::ZERO,
                );
                e.carried = true;
                sim.bots[r].hist.push(e);
            }
        }
        sim
    }
}

/// External happenings, in the order they are applied at equal times.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Ext {
    Death(RobotIdx),
    Block(usize, bool),
    Cancel(ItemIdx),
    Release(ItemIdx),
}

impl Sim<'_> {
    fn externals(&self) -> Vec<(Time, Ext)> {
        let f = &self.cfg.faults;
        let mut v: Vec<(Time, Ext)> = Vec::new();
        v.extend(f.deaths.iter().map(|&(r, t)| (t, Ext::Death(r))));
        for (i, b) in f.blocks.iter().enumerate() {
            v.push((b.at, Ext::Block(i, true)));
            if let Some(t) = b.reopen_at {
                v.push((t, Ext::Block(i, false)));
            }
        }
        v.extend(f.cancellations.iter().map(|&(m, t)| (t, Ext::Cancel(m))));
        for (m, it) in self.sc.items.iter().enumerate() {
            if self.pmap[m].is_none() {
                v.push((it.release.max(Time::ZERO), Ext::Release(m)));
            }
        }
        let rank = |e: &Ext| match e {
            Ext::Death(_) => 0,
            Ext::Block(..) => 1,
            Ext::Cancel(_) => 3,
            Ext::Release(_) => 2,
        };
        v.sort_by(|a, b| a.0 .0.total_cmp(&b.0 .0).then(rank(&a.1).cmp(&rank(&b.1))));
        v
    }

    fn run(&mut self) -> (Time, bool) {
        let ext = self.externals();
        let last_ext = ext.iter().map(|e| e.0).fold(Time::ZERO, Time::max);
        let diameter = self.diameter();
        let limit =
            last_ext + Time(50.0 * diameter + 1000.0) + self.cfg.planner.dead_timeout * 10.0;
        let mut next_ext = 0;
        let mut next_tick = self.cfg.report_interval;
        let mut now = Time::ZERO;
        loop {
            let t_bot = self
                .bots
                .iter()
                .filter(|b| b.alive)
                .map(|b| b.wake)
                .fold(Time::INFINITY, Time::min);
            let t_ext = ext.get(next_ext).map_or(Time::INFINITY, |e| e.0);
            let work_left = next_ext < ext.len() || !self.all_done();
            if !work_left {
                break;
            }
            let t = t_bot.min(t_ext).min(next_tick);
            if t > limit {
                return (now, true);
            }
            now = t.max(now);
            while next_ext < ext.len() && ext[next_ext].0 <= now {
                let e = ext[next_ext].1;
                next_ext += 1;
                self.external(now, e);
                if self.snapshot.is_some() {
                    return (now, false);
                }
            }
            if next_tick <= now {
                next_tick = now + self.cfg.report_interval;
                self.report_all(now);
                self.idle_improve(now);
            }
            self.step_bots(now);
        }
        (now, false)
    }

    /// Spends the improvement iterations earned since the last tick (see
    /// [`SimConfig::improve_per_minute`]).
    fn idle_improve(&mut self, now: Time) {
        if self.cfg.improve_per_minute <= 0.0 {
            return;
        }
        let earned = self.cfg.improve_per_minute * (now.0 - self.improved_until.0) / 60.0;
        self.improved_until = now;
        self.improve_credit += earned;
        let n = self.improve_credit.floor();
        if n < 1.0 {
            return;
        }
        self.improve_credit -= n;
        let budget = baton::improve::Budget::Iterations(n as u64);
        let changed = self.planner.improve(budget, self.cfg.seed ^ 0x1a2b_3c4d);
        if !changed.is_empty() {
            self.events.push((now, Event::Revised { robots: changed }));
            self.wake_all(now);
        }
    }

    fn diameter(&self) -> f64 {
        let map = &*self.sc.map;
        let vmin = self
            .sc
            .robots
            .iter()
            .map(|r| r.speed)
            .fold(f64::INFINITY, f64::min);
        let n = map.len() as NodeId;
        let far = (0..n.min(64))
            .map(|a| map.dist(0, a).0 + map.dist(a, 0).0)
            .filter(|d| d.is_finite())
            .fold(0.0, f64::max);
        (far * 2.0 + 1.0) / vmin.max(1e-9)
    }

    /// True when every item is settled and every live robot has nothing left.
    fn all_done(&self) -> bool {
        let settled = (0..self.sc.items.len()).all(|m| match self.pmap[m] {
            None => self.cancelled.contains(&self.sc.items[m].id),
            Some(p) => !matches!(
                self.planner.item_state(p),
                ItemState::Planned | ItemState::Held(_)
            ),
        });
        settled
            && self.bots.iter().enumerate().all(|(r, b)| {
                !b.alive
                    || (b.finished.is_some() && b.moving.is_none() && self.next_action(r).is_none())
            })
    }

    fn state(&mut self, r: RobotIdx, now: Time) -> RobotState {
        let b = &mut self.bots[r];
        let (at, ready) = match b.moving {
            Some((n, t)) => (n, t),
            None => (b.node, b.busy_until),
        };
        RobotState {
            robot: r,
            at,
            ready_at: ready.max(now),
            done: std::mem::take(&mut b.unreported),
        }
    }

    fn report(&mut self, now: Time, robots: &[RobotIdx]) {
        let live: Vec<RobotIdx> = robots
            .iter()
            .copied()
            .filter(|&r| self.bots[r].alive)
            .collect();
        let states: Vec<RobotState> = live.into_iter().map(|r| self.state(r, now)).collect();
        let events = self.planner.advance(now, &states);
        self.absorb(now, events);
    }

    fn report_all(&mut self, now: Time) {
        let all: Vec<RobotIdx> = (0..self.bots.len()).collect();
        self.report(now, &all);
    }

    fn absorb(&mut self, now: Time, events: Vec<Event>) {
        let replanned = events.iter().any(|e| matches!(e, Event::Revised { .. }));
        self.events.extend(events.into_iter().map(|e| (now, e)));
        if replanned {
            self.wake_all(now);
        }
    }

    fn wake_all(&mut self, now: Time) {
        for b in &mut self.bots {
            if b.alive && b.moving.is_none() {
                b.wake = b.wake.min(now.max(b.busy_until));
            }
        }
    }

    fn external(&mut self, now: Time, e: Ext) {
        match e {
            Ext::Death(r) => {
                let b = &mut self.bots[r];
                if b.alive {
                    b.alive = false;
                    b.died_at = Some(now);
                    // An item aboard is lost with its robot, even if its request was cancelled
                    // and it was on its way back.
                    let held = std::mem::take(&mut b.holding);
                    self.cancelled.retain(|c| !held.contains(c));
                    self.lost.extend(held);
                }
            }
            Ext::Block(i, close) => {
                let blk = self.cfg.faults.blocks[i];
                if close {
                    self.blocked.push((blk.from, blk.to));
                } else {
                    self.blocked.retain(|&p| p != (blk.from, blk.to));
                }
                if let Some(g) = without_edges(&*self.sc.map, &self.blocked) {
                    self.report_all(now);
                    if let Ok(revised) = self.planner.map_changed(Arc::new(g)) {
                        self.events.push((now, Event::Revised { robots: revised }));
                    }
                    self.wake_all(now);
                }
            }
            Ext::Cancel(m) => {
                let id = self.sc.items[m].id.clone();
                if self.lost.contains(&id) {
                    return; // it went down with its robot
                }
                match self.pmap[m] {
                    None => {
                        if !self.cancelled.contains(&id) {
                            self.cancelled.push(id);
                        }
                    }
                    Some(p) => {
                        self.report_all(now);
                        if self.planner.cancel(p).is_ok() {
                            self.cancelled.push(id);
                            self.wake_all(now);
                        }
                    }
                }
            }
            Ext::Release(m) => {
                let id = &self.sc.items[m].id;
                if self.cancelled.contains(id) {
                    return;
                }
                self.report_all(now);
                if self.stop_before == Some(self.latencies.len()) {
                    self.snapshot = Some((self.planner.clone(), self.sc.items[m].clone()));
                    return;
                }
                let t0 = Instant::now();
                let res = self.planner.request(self.sc.items[m].clone());
                self.latencies.push(t0.elapsed().as_secs_f64());
                if let Ok(d) = res {
                    self.pmap[m] = Some(d.item);
                    if d.accepted {
                        self.accepted += 1;
                    }
                    self.wake_all(now);
                }
            }
        }
    }

    /// Position of robot r's next action in its plan (skipping carried Retrieves and actions it
    /// has done but not yet reported); `None` when only End is left and it is there.
    fn next_action(&self, r: RobotIdx) -> Option<usize> {
        let plan = &self.planner.schedule().plans[r];
        let b = &self.bots[r];
        let i = (1..plan.actions.len()).find(|&i| {
            let a = &plan.actions[i];
            !a.carried && !b.unreported.contains(&a.id)
        })?;
        let a = &plan.actions[i];
        if a.kind == ActionKind::End && (a.loc.is_none() || a.loc == Some(b.node)) {
            return None;
        }
        Some(i)
    }

    fn step_bots(&mut self, now: Time) {
        for _ in 0..10_000 {
            let due: Vec<RobotIdx> = (0..self.bots.len())
                .filter(|&r| self.bots[r].alive && self.bots[r].wake <= now + Time(EPS))
                .collect();
            if due.is_empty() {
                return;
            }
            for r in due {
                self.step(r, now);
            }
        }
    }

    fn step(&mut self, r: RobotIdx, now: Time) {
        // The planner's current map (doors closed), or the robot's zone of it: a zone-bound
        // robot drives only inside its zone.
        let psc = self.planner.scenario();
        let map: Arc<dyn Map> = match &psc.robots[r].zone {
            Some(z) => z.clone(),
            None => Arc::clone(&psc.map),
        };
        let speed = self.sc.robots[r].speed;
        let b = &mut self.bots[r];
        b.wake = Time::INFINITY;
        if let Some((next, arr)) = b.moving {
            if arr.0 > now.0 + EPS {
                b.wake = arr;
                return;
            }
            b.node = next;
            b.moving = None;
        }
        if b.busy_until.0 > now.0 + EPS {
            b.wake = b.busy_until;
            return;
        }
        let Some(i) = self.next_action(r) else {
            let b = &mut self.bots[r];
            if b.finished.is_none() {
                b.finished = Some(now);
            }
            return;
        };
        self.bots[r].finished = None;
        let plan = &self.planner.schedule().plans[r];
        let a = plan.actions[i];
        let t_plan = plan.times[i];
        let node = self.bots[r].node;
        if let Some(loc) = a.loc.filter(|&l| l != node) {
            let path = map.path(node, loc);
            let Some(&hop) = path.get(1) else {
                return; // unreachable now: wait for a replan
            };
            let b = &mut self.bots[r];
            if b.leg_target != Some(a.loc) && b.leg_from != node {
                b.hist.push(entry(
                    ActionKindWire::Visit,
                    None,
                    None,
                    Some(map.name(node)),
                    now,
                    Time::ZERO,
                ));
                b.leg_from = node;
            }
            b.leg_target = Some(a.loc);
            let mut dt = leg(&*map, Some(node), Some(hop)).over(speed);
            if let Some(d) = &self.cfg.faults.delay {
                let applies = d.robots.as_ref().is_none_or(|rs| rs.contains(&r));
                if applies && self.rng.gen_bool(d.probability) {
                    dt += Time(self.rng.gen_range(d.min.0..=d.max.0));
                }
            }
            let b = &mut self.bots[r];
            b.moving = Some((hop, now + dt));
            b.wake = now + dt;
            return;
        }
        if a.kind == ActionKind::End {
            // Wildcard End: nothing to drive to.
            self.bots[r].finished = Some(now);
            return;
        }
        if now.0 + EPS < t_plan.0 {
            self.bots[r].wake = t_plan;
            return;
        }
        if a.kind.is_transfer() {
            let p = a.partner.expect("transfer without partner");
            if !self.partner_ready(p, a.link, node, now) {
                self.bots[r].waiting_for = Some(p);
                return;
            }
            let pi = self.planner.schedule().plans[p]
                .link_position(a.link)
                .expect("partner half");
            let pa = self.planner.schedule().plans[p].actions[pi];
            self.perform(r, &a, now);
            self.perform(p, &pa, now);
            self.bots[r].waiting_for = None;
            self.bots[p].waiting_for = None;
            self.report(now, &[r, p]);
        } else {
            self.perform(r, &a, now);
            self.report(now, &[r]);
        }
        // Anyone waiting on this robot looks again.
        for q in 0..self.bots.len() {
            if self.bots[q].waiting_for == Some(r) {
                self.bots[q].waiting_for = None;
                self.bots[q].wake = now;
            }
        }
        self.bots[r].wake = self.bots[r].busy_until.max(now);
    }

    fn partner_ready(&self, p: RobotIdx, link: u64, node: NodeId, now: Time) -> bool {
        let b = &self.bots[p];
        if !b.alive || b.node != node || b.busy_until.0 > now.0 + EPS {
            return false;
        }
        if let Some((_, arr)) = b.moving {
            if arr.0 > now.0 + EPS {
                return false;
            }
        }
        match self.next_action(p) {
            Some(i) => {
                let pa = &self.planner.schedule().plans[p].actions[i];
                pa.link == link && pa.kind.is_transfer()
            }
            None => false,
        }
    }

    fn perform(&mut self, r: RobotIdx, a: &baton::schedule::Action, now: Time) {
        let psc = self.planner.scenario();
        let item = a.item.map(|m| psc.items[m].id.clone());
        let partner = a.partner.map(|p| psc.robots[p].id.clone());
        let kind = match a.kind {
            ActionKind::Retrieve => ActionKindWire::Retrieve,
            ActionKind::Deliver => ActionKindWire::Deliver,
            ActionKind::TransferSend => ActionKindWire::TransferSend,
            ActionKind::TransferReceive => ActionKindWire::TransferReceive,
            ActionKind::Return => ActionKindWire::Return,
            ActionKind::Start | ActionKind::End => return,
        };
        let loc = a.loc.map(|l| psc.map.name(l));
        let b = &mut self.bots[r];
        let mut e = entry(kind, item.clone(), partner, loc, now, a.dur);
        e.id = Some(a.id);
        b.hist.push(e);
        b.busy_until = now + a.dur;
        b.leg_from = b.node;
        b.leg_target = None;
        b.unreported.push(a.id);
        if let Some(id) = item {
            if a.kind.load_sign() > 0 {
                b.holding.push(id);
            } else {
                b.holding.retain(|h| *h != id);
            }
        }
    }

    fn history(&self) -> PlanFile {
        let sc = self.sc;
        let map = &*sc.map;
        let mut robots = Vec::new();
        for (r, b) in self.bots.iter().enumerate() {
            let mut actions = b.hist.clone();
            if b.alive {
                let robot = &sc.robots[r];
                let last = actions.last().map_or(0.0, |e| e.time + e.duration);
                let t = b.finished.map_or(last, |t| t.0.max(last));
                actions.push(entry(
                    ActionKindWire::End,
                    None,
                    None,
                    robot.end.map(|e| map.name(e)),
                    Time(t),
                    Time::ZERO,
                ));
            }
            robots.push(RobotPlan {
                id: sc.robots[r].id.clone(),
                actions,
                died_at: b.died_at.map(|t| t.0),
            });
        }
        let rejected: Vec<String> = (0..sc.items.len())
            .filter(|&m| {
                self.pmap[m]
                    .is_some_and(|p| matches!(self.planner.item_state(p), ItemState::Rejected(_)))
            })
            .map(|m| sc.items[m].id.clone())
            .collect();
        let mut plan = PlanFile {
            format: PLAN_FORMAT.to_string(),
            robots,
            rejected,
            lost: self.lost.clone(),
            cancelled: self.cancelled.clone(),
            summary: Summary::default(),
        };
        plan.summary = summarize(sc, &plan);
        plan
    }
}
