//! The online planner (Section V): requests arrive while robots move; each is answered at once
//! by running the auction on the current schedule, and the schedule absorbs what the world does.
//!
//! One [`Planner`] serves library users, the simulator and the server. It owns a [`Scenario`]
//! (whose `items` grow as requests arrive; indices are stable) and the [`Schedule`]. Times are
//! absolute: replanning pins each robot's Start at the time it is next free instead of rebasing
//! the clock to 0, which is the same network and keeps times comparable across replans.
//!
//! What the planner is told and what it does:
//! - [`Planner::request`]: validate, insert by auction; accepted (with robots and planned times)
//!   or rejected with the reason (hard windows, or an item no robot can carry).
//! - [`Planner::advance`]: robots report where they are (the node they are at, or, when moving,
//!   the node they are committed to and when they reach it), what they hold and which actions
//!   they have begun. Begun actions leave the plans; held items become `carried` Retrieves at
//!   the new Start; times are recomputed. Robots late on their next action by more than
//!   [`PlannerConfig::delay_threshold`] are handled as delayed, robots silent for more than
//!   [`PlannerConfig::dead_timeout`] as dead.
//! - [`Planner::cancel`]: every action of the item leaves the schedule; an item already aboard is
//!   taken back to its pickup (a `Return` action), since the requester no longer wants it
//!   delivered and its pickup is where it belongs.
//! - [`Planner::robot_delayed`]: the items the robot is scheduled to carry but does not hold are
//!   taken out (with every transfer they involve) and re-auctioned.
//! - [`Planner::robot_dead`]: the items it holds are lost; every other item it was to carry is
//!   re-auctioned, and transfers that depended on it are undone on its partners.
//! - [`Planner::map_changed`]: new distances; every plan is re-timed, and items whose hard
//!   windows can no longer be met are re-auctioned.
//!
//! Every change returns the robots whose plans changed (plan revisions to push).
//!
//! A [`Replanner`] (set with [`Planner::set_replanner`]) answers requests instead of the auction,
//! e.g. the exact MIP of `baton-mip` re-solving all unheld items at every request as the paper's
//! earlier scheduler did. Deaths, delays, cancellations and map changes still use the auction.

use crate::auction::{Auction, AuctionOptions, TransferScope};
use crate::insert::fixed_prefix;
use crate::map::{Map, NodeId};
use crate::model::{Item, ItemIdx, RobotIdx, Scenario};
use crate::moves::{apply, Evaluator, Move};
use crate::schedule::{Action, ActionId, ActionKind, Schedule};
use crate::stn::{component, refresh, refresh_all, StnError};
use crate::units::Time;
use lateness::Lateness;
use std::sync::Arc;

mod lateness;
pub mod validate;

pub use validate::{PastWindows, RequestError};

/// Thresholds of the online planner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannerConfig {
    /// Auction switches.
    pub auction: AuctionOptions,
    /// Which planned items receive transfer bids at each request.
    pub transfer_scope: TransferScope,
    /// Most transfer bids (item, holder, joining robot) one request, report or re-plan may
    /// look at, over all its rounds; `None`: no limit (see [`crate::auction::Auction::transfer_budget`]).
    pub transfer_budget: Option<u64>,
    /// Most robots a group of plans tied by hand-overs may grow to through a transfer bid;
    /// `None`: no limit (see [`crate::auction::Auction::max_tied`]).
    pub max_tied: Option<usize>,
    /// Longest a robot may be planned to wait for its partner at a hand-over a transfer bid
    /// creates; `None`: no limit (see [`crate::auction::Auction::max_handover_wait`]).
    pub max_handover_wait: Option<Time>,
    /// A robot whose next action will start this much later than planned is delayed.
    pub delay_threshold: Time,
    /// A robot not heard from for this long is dead.
    pub dead_timeout: Time,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            auction: AuctionOptions::default(),
            transfer_scope: TransferScope::All,
            transfer_budget: None,
            max_tied: None,
            max_handover_wait: None,
            delay_threshold: Time(5.0),
            dead_timeout: Time(10.0),
        }
    }
}

/// Where an item is in its life.
#[derive(Clone, Debug, PartialEq)]
pub enum ItemState {
    /// Accepted, not yet picked up.
    Planned,
    /// Aboard this robot.
    Held(RobotIdx),
    /// Delivered at this time.
    Delivered(Time),
    /// Not accepted.
    Rejected(String),
    /// Cancelled while aboard this robot, which is taking it back to its pickup.
    Returning(RobotIdx),
    /// Cancelled by its requester (and returned to its pickup if it was aboard).
    Cancelled,
    /// Aboard this robot when it died.
    Lost(RobotIdx),
}

/// The answer to a request.
#[derive(Clone, Debug, PartialEq)]
pub struct Decision {
    /// Index of the new item.
    pub item: ItemIdx,
    /// Accepted or not.
    pub accepted: bool,
    /// Why not, when rejected.
    pub reason: Option<String>,
    /// Robots that will move it, in order (more than one when transfers are planned).
    pub robots: Vec<RobotIdx>,
    /// Planned pickup time.
    pub pickup_time: Option<Time>,
    /// Planned delivery time.
    pub delivery_time: Option<Time>,
    /// Robots whose plans changed.
    pub revised: Vec<RobotIdx>,
}

/// What a robot reports.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotState {
    /// The robot.
    pub robot: RobotIdx,
    /// The node it is at or, when moving, the next node of its path (it commits to its edge).
    pub at: NodeId,
    /// When it is at `at` and free: its arrival there, or the end of the action it is doing.
    pub ready_at: Time,
    /// Actions begun since its last report (ids from its plan).
    pub done: Vec<ActionId>,
}

/// Something that happened, for logs and the event stream.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// A robot picked an item up.
    PickedUp {
        /// Item.
        item: ItemIdx,
        /// Robot.
        robot: RobotIdx,
    },
    /// An item changed hands.
    Transferred {
        /// Item.
        item: ItemIdx,
        /// Giver.
        from: RobotIdx,
        /// Taker.
        to: RobotIdx,
    },
    /// An item reached its dropoff.
    Delivered {
        /// Item.
        item: ItemIdx,
        /// Robot.
        robot: RobotIdx,
        /// Time past its window (0 when on time).
        lateness: Time,
    },
    /// A cancelled item was taken back to its pickup.
    Returned {
        /// Item.
        item: ItemIdx,
        /// Robot.
        robot: RobotIdx,
    },
    /// A robot fell behind its plan; its unheld items were re-planned.
    Delayed {
        /// Robot.
        robot: RobotIdx,
    },
    /// A robot stopped reporting; its items were re-planned or lost.
    Dead {
        /// Robot.
        robot: RobotIdx,
    },
    /// An item aboard a dead robot.
    Lost {
        /// Item.
        item: ItemIdx,
        /// Robot.
        robot: RobotIdx,
    },
    /// A dead robot reported again and rejoined.
    Back {
        /// Robot.
        robot: RobotIdx,
    },
    /// Plans changed.
    Revised {
        /// Robots whose plans changed.
        robots: Vec<RobotIdx>,
    },
}

/// Plans a request in place of the auction. It is handed the schedule with the new item `m`
/// already in the scenario but in no plan, and may rebuild every active plan's actions after the
/// Start and the carried Retrieves (items aboard must stay with their robot). It must leave the
/// schedule refreshed ([`crate::stn::refresh_all`]), every accepted item with one Retrieve and
/// one Deliver, and return the items it rejected (also appended to `sched.rejected`). An `Err`
/// means it could not plan (say, the schedule holds a transfer it cannot model); it must then
/// have left the schedule unchanged, and the auction plans the request instead.
pub trait Replanner: Send + Sync + std::fmt::Debug {
    /// Plans item `m` into `sched` (see the trait docs).
    fn replan(
        &self,
        sc: &Scenario,
        sched: &mut Schedule,
        m: ItemIdx,
    ) -> Result<Vec<crate::schedule::Rejection>, String>;
}

/// A robot's next action as delay detection sees it ([`Planner::next_leg`]).
struct NextLeg {
    id: ActionId,
    /// Its planned time now.
    planned: Time,
    /// The earliest the robot can begin it on its own.
    own: Time,
    /// From the robot being free to beginning it: the last fixed action's duration and the drive.
    drive: Time,
    /// A hand-over the robot stands ready for: it waits for its partner, it is not late.
    waits_for_partner: bool,
}

/// The online planner. `Clone`, so a state can be kept (for benchmarks, or to try a what-if).
#[derive(Clone, Debug)]
pub struct Planner {
    sc: Scenario,
    sched: Schedule,
    auction: Auction,
    ev: Evaluator,
    cfg: PlannerConfig,
    now: Time,
    items: Vec<ItemState>,
    alive: Vec<bool>,
    last_heard: Vec<Time>,
    /// How far each robot is behind its plan ([`lateness`]).
    lateness: Lateness,
    /// Plans requests instead of the auction when set.
    replanner: Option<Arc<dyn Replanner>>,
    /// The schedule improver for idle time ([`Planner::improve`]), made on first use.
    improver: Option<Box<crate::improve::Improver>>,
}

impl Planner {
    /// A planner for the scenario's map, parameters and robots, at time `now`. Items already in
    /// the scenario are planned at once as if requested together (all known offline).
    pub fn new(mut sc: Scenario, cfg: PlannerConfig, now: Time) -> Planner {
        // Not built yet online: an item waiting at a station between two robots (a state of
        // its own, and a receive once the send is done). Hand-overs stay simultaneous.
        sc.stations.clear();
        let mut sched = Schedule::empty(&sc);
        for p in &mut sched.plans {
            p.start_time = p.start_time.max(now);
        }
        let mut auction = Auction::new(cfg.auction);
        auction.scope = cfg.transfer_scope;
        auction.transfer_budget = cfg.transfer_budget;
        auction.max_tied = cfg.max_tied;
        auction.max_handover_wait = cfg.max_handover_wait;
        refresh_all(&sc, &mut sched, auction.stn()).expect("empty plans have no cycles");
        let n = sc.items.len();
        let mut items = vec![ItemState::Planned; n];
        for (r, robot) in sc.robots.iter().enumerate() {
            for &m in &robot.carrying {
                items[m] = ItemState::Held(r);
            }
        }
        let mut pending: Vec<ItemIdx> = (0..n).collect();
        let rejected = auction.run(&sc, &mut sched, &mut pending);
        for rej in rejected {
            items[rej.item] = ItemState::Rejected(rej.reason);
        }
        let nr = sc.robots.len();
        Planner {
            sc,
            sched,
            auction,
            ev: Evaluator::default(),
            cfg,
            now,
            items,
            alive: vec![true; nr],
            last_heard: vec![now; nr],
            lateness: Lateness::new(nr, now, 0),
            replanner: None,
            improver: None,
        }
        .remembered()
    }

    fn remembered(mut self) -> Self {
        self.note_new_ids();
        self
    }

    /// The scenario (map, parameters, robots, every item requested so far).
    pub fn scenario(&self) -> &Scenario {
        &self.sc
    }
    /// The current schedule.
    pub fn schedule(&self) -> &Schedule {
        &self.sched
    }
    /// The time of the last update.
    pub fn now(&self) -> Time {
        self.now
    }
    /// The state of an item.
    pub fn item_state(&self, m: ItemIdx) -> &ItemState {
        &self.items[m]
    }
    /// Whether a robot is alive (not declared dead).
    pub fn is_alive(&self, r: RobotIdx) -> bool {
        self.alive[r]
    }
    /// Auction counters.
    pub fn auction_stats(&self) -> crate::auction::AuctionStats {
        self.auction.stats
    }
    /// Answers later requests with `replanner` instead of the auction (`None`: the auction).
    pub fn set_replanner(&mut self, replanner: Option<Arc<dyn Replanner>>) {
        self.replanner = replanner;
    }
    /// Switches parallel bid computation on or off (results are the same).
    pub fn set_parallel(&mut self, on: bool) {
        self.auction.opts.parallel = on;
    }
    /// Switches the bid cache on or off (results are the same; only the work differs). Turning
    /// it off forgets every cached bid.
    pub fn set_cache(&mut self, on: bool) {
        self.auction.opts.cache = on;
        if !on {
            self.auction.clear_cache();
        }
    }

    /// A new request: validated, then inserted by the auction (which may also re-split planned
    /// items with transfers). Invalid requests change nothing.
    pub fn request(&mut self, item: Item) -> Result<Decision, RequestError> {
        validate::request(&self.sc, self.now, &item, PastWindows::HardOnly)?;
        let m = self.sc.items.len();
        self.sc.items.push(item);
        self.items.push(ItemState::Planned);
        let before = self.versions();
        let max_cap = self
            .active_robots()
            .map(|r| self.sc.robots[r].capacity)
            .max()
            .unwrap_or(0);
        let rejected = if self.sc.items[m].size > max_cap {
            let reason = format!(
                "size {} exceeds the capacity of every working robot (largest {max_cap})",
                self.sc.items[m].size
            );
            self.sched.rejected.push(crate::schedule::Rejection {
                item: m,
                reason: reason.clone(),
            });
            Some(reason)
        } else {
            let by_replanner = self
                .replanner
                .as_ref()
                .and_then(|rp| rp.replan(&self.sc, &mut self.sched, m).ok());
            let rej = match by_replanner {
                Some(rej) => rej,
                None => {
                    let mut pending = vec![m];
                    self.auction.run(&self.sc, &mut self.sched, &mut pending)
                }
            };
            rej.into_iter().find(|r| r.item == m).map(|r| r.reason)
        };
        let revised = self.changed_since(&before);
        self.note_new_ids();
        if let Some(reason) = rejected {
            self.items[m] = ItemState::Rejected(reason.clone());
            return Ok(Decision {
                item: m,
                accepted: false,
                reason: Some(reason),
                robots: Vec::new(),
                pickup_time: None,
                delivery_time: None,
                revised,
            });
        }
        let (robots, pickup, delivery) = self.route_of(m);
        Ok(Decision {
            item: m,
            accepted: true,
            reason: None,
            robots,
            pickup_time: pickup,
            delivery_time: delivery,
            revised,
        })
    }

    /// Robots that move item `m` (in custody order) with its planned pickup and delivery times.
    pub fn route_of(&self, m: ItemIdx) -> (Vec<RobotIdx>, Option<Time>, Option<Time>) {
        let mut pickup = None;
        let mut delivery = None;
        let mut first = None;
        let mut next_of: Vec<(RobotIdx, RobotIdx)> = Vec::new();
        for p in &self.sched.plans {
            for (i, a) in p.actions.iter().enumerate() {
                if a.item != Some(m) {
                    continue;
                }
                match a.kind {
                    ActionKind::Retrieve => {
                        pickup = Some(p.times[i]);
                        first = Some(p.robot);
                    }
                    ActionKind::Deliver => delivery = Some(p.times[i]),
                    ActionKind::TransferSend => {
                        next_of.push((p.robot, a.partner.unwrap_or(p.robot)))
                    }
                    _ => {}
                }
            }
        }
        let mut robots = Vec::new();
        let mut cur = first;
        while let Some(r) = cur {
            if robots.contains(&r) {
                break;
            }
            robots.push(r);
            cur = next_of.iter().find(|(a, _)| *a == r).map(|(_, b)| *b);
        }
        (robots, pickup, delivery)
    }

    fn active_robots(&self) -> impl Iterator<Item = RobotIdx> + '_ {
        (0..self.sc.robots.len()).filter(|&r| self.alive[r] && self.sched.plans[r].active)
    }

    fn versions(&self) -> Vec<u64> {
        self.sched.plans.iter().map(|p| p.version).collect()
    }

    fn changed_since(&self, before: &[u64]) -> Vec<RobotIdx> {
        self.sched
            .plans
            .iter()
            .filter(|p| before.get(p.robot) != Some(&p.version))
            .map(|p| p.robot)
            .collect()
    }

    /// Takes robots' reports at time `now` (see the module docs); returns what happened,
    /// including the revisions that delays and deaths caused.
    pub fn advance(&mut self, now: Time, states: &[RobotState]) -> Vec<Event> {
        let mut events = Vec::new();
        if now > self.now {
            self.now = now;
        }
        let now = self.now;
        let before = self.versions();
        let nr = self.sc.robots.len();
        // Planned times of each reporting robot's actions before its report, for delay detection.
        let prev_times: Vec<(RobotIdx, Vec<(ActionId, Time)>)> = states
            .iter()
            .filter(|st| st.robot < nr)
            .map(|st| {
                let p = &self.sched.plans[st.robot];
                let ts = p.actions.iter().map(|a| a.id).zip(p.times.iter().copied());
                (st.robot, ts.collect())
            })
            .collect();
        let mut touched = Vec::new();
        for st in states {
            let r = st.robot;
            if r >= nr {
                continue;
            }
            self.last_heard[r] = now;
            if !self.alive[r] {
                self.alive[r] = true;
                self.sched.plans[r].active = true;
                events.push(Event::Back { robot: r });
            }
            for &id in &st.done {
                self.complete(r, id, &mut events);
            }
            let plan = &mut self.sched.plans[r];
            // Only the Start moves: refresh compares times and costs, so a robot on schedule
            // keeps its tail version (and the bids that depend only on it).
            let start_time = st.ready_at.max(now);
            if plan.actions[0].loc != Some(st.at) || plan.start_time != start_time {
                plan.actions[0].loc = Some(st.at);
                plan.start_time = start_time;
                plan.start_dirty = true;
            }
            touched.push(r);
        }
        self.rebuild_carried();
        let _ = refresh_all(&self.sc, &mut self.sched, self.auction.stn());
        // A held item whose release is not in its holder's plan gets one.
        let orphans: Vec<ItemIdx> = (0..self.items.len())
            .filter(|&m| match self.items[m] {
                ItemState::Held(h) => !self.sched.plans[h]
                    .actions
                    .iter()
                    .any(|a| a.item == Some(m) && !a.carried && a.kind.load_sign() < 0),
                _ => false,
            })
            .collect();
        if !orphans.is_empty() {
            self.replan(orphans);
        }
        // Delays: how far each robot is behind what its plan promised (see [`lateness`]).
        let mut delayed = Vec::new();
        for r in 0..nr {
            if !self.alive[r] || !self.sched.plans[r].active {
                continue;
            }
            let reported = touched.contains(&r);
            let Some(next) = self.next_leg(r, if reported { Time::ZERO } else { now }) else {
                continue;
            };
            if next.waits_for_partner {
                continue;
            }
            let planned = prev_times
                .iter()
                .find(|(q, _)| *q == r)
                .and_then(|(_, ts)| ts.iter().find(|(id, _)| *id == next.id))
                .map_or(next.planned, |&(_, t)| t);
            let fair = self.lateness.fair(r, next.id, planned, next.drive);
            let late = if reported {
                self.lateness.report(r, next.own, fair)
            } else {
                self.lateness.estimate(r, next.own, fair)
            };
            if late > self.cfg.delay_threshold {
                delayed.push(r);
            }
        }
        for r in delayed {
            events.push(Event::Delayed { robot: r });
            self.lateness.excuse(r, now);
            self.robot_delayed(r);
        }
        // Deaths: robots silent for too long.
        for r in 0..nr {
            if self.alive[r]
                && self.sched.plans[r].active
                && now - self.last_heard[r] > self.cfg.dead_timeout
            {
                events.extend(self.robot_dead(r));
            }
        }
        self.note_new_ids();
        let revised = self.changed_since(&before);
        if !revised.is_empty() {
            events.push(Event::Revised { robots: revised });
        }
        events
    }

    /// Robot `r`'s next action to begin (the first after its Start and carried Retrieves, not
    /// its End), with the earliest it can begin it on its own when it can begin nothing before
    /// `floor` (see [`lateness`]).
    fn next_leg(&self, r: RobotIdx, floor: Time) -> Option<NextLeg> {
        let plan = &self.sched.plans[r];
        let first = fixed_prefix(&plan.actions) + 1;
        if first + 1 >= plan.actions.len() {
            return None; // nothing left but End
        }
        let (a, prev) = (&plan.actions[first], &plan.actions[first - 1]);
        let drive = prev.dur.0
            + crate::map::leg(&*self.sc.map, prev.loc, a.loc).0 / self.sc.robots[r].speed;
        let free = plan.times[first - 1].max(floor);
        let here_and_free = prev.loc == a.loc && free.0 + prev.dur.0 <= self.now.0;
        Some(NextLeg {
            id: a.id,
            planned: plan.times[first],
            own: Time(free.0 + drive),
            drive: Time(drive),
            waits_for_partner: a.kind.is_transfer() && here_and_free,
        })
    }

    /// The planner resumes at `now` after an outage (the server was down, or could not hear
    /// the robots): every robot's silence and lateness are judged only on time from `now` on,
    /// with `slack` more for robots to notice and reconnect (a client retrying with back-off),
    /// so the outage itself declares nobody dead or delayed. Plans are unchanged.
    pub fn resume(&mut self, now: Time, slack: Time) {
        if now > self.now {
            self.now = now;
        }
        let from = self.now + slack.max(Time::ZERO);
        for r in 0..self.sc.robots.len() {
            self.last_heard[r] = self.last_heard[r].max(from);
            self.lateness.excuse(r, from);
        }
    }

    /// Notes when the action ids made since the last call were made (for delay detection:
    /// a robot is not late on work it was given only now).
    fn note_new_ids(&mut self) {
        self.lateness.note_ids(self.sched.next_id, self.now);
    }

    /// Marks action `id` of robot `r` as begun: it leaves the plan and the item changes state.
    fn complete(&mut self, r: RobotIdx, id: ActionId, events: &mut Vec<Event>) {
        let Some(i) = self.sched.plans[r].position(id) else {
            return; // already handled (e.g. the other half of a transfer)
        };
        let a = self.sched.plans[r].actions[i];
        if matches!(a.kind, ActionKind::Start | ActionKind::End) || a.carried {
            return;
        }
        self.sched.plans[r].actions.remove(i);
        self.sched.plans[r].dirty = true;
        let Some(m) = a.item else { return };
        match a.kind {
            ActionKind::Retrieve => {
                self.items[m] = ItemState::Held(r);
                events.push(Event::PickedUp { item: m, robot: r });
            }
            ActionKind::TransferSend | ActionKind::TransferReceive => {
                let p = a.partner.unwrap_or(r);
                // Both halves happen together: the partner's half is done too.
                if let Some(j) = self.sched.plans[p].link_position(a.link) {
                    self.sched.plans[p].actions.remove(j);
                    self.sched.plans[p].dirty = true;
                }
                let (from, to) = if a.kind == ActionKind::TransferSend {
                    (r, p)
                } else {
                    (p, r)
                };
                self.items[m] = ItemState::Held(to);
                events.push(Event::Transferred { item: m, from, to });
            }
            ActionKind::Deliver => {
                let late = (self.now - self.sc.items[m].latest).max(Time::ZERO);
                self.items[m] = ItemState::Delivered(self.now);
                events.push(Event::Delivered {
                    item: m,
                    robot: r,
                    lateness: late,
                });
            }
            ActionKind::Return => {
                self.items[m] = ItemState::Cancelled;
                events.push(Event::Returned { item: m, robot: r });
            }
            _ => {}
        }
    }

    /// Puts a carried Retrieve right after each robot's Start for every item it holds (and only
    /// those), keeping ids stable.
    fn rebuild_carried(&mut self) {
        let mut aboard: Vec<Vec<ItemIdx>> = vec![Vec::new(); self.sched.plans.len()];
        for (m, st) in self.items.iter().enumerate() {
            if let ItemState::Held(h) | ItemState::Returning(h) = *st {
                aboard[h].push(m);
            }
        }
        for (r, held) in aboard.into_iter().enumerate() {
            let plan = &mut self.sched.plans[r];
            let start_loc = plan.actions[0].loc;
            let mut carried = plan.actions.iter().filter(|a| a.carried);
            let same_items = held
                .iter()
                .all(|&m| carried.next().is_some_and(|a| a.item == Some(m)))
                && carried.next().is_none();
            if same_items {
                // The same items aboard, carried along with the Start: only the Start changed.
                for a in plan
                    .actions
                    .iter_mut()
                    .filter(|a| a.carried && a.loc != start_loc)
                {
                    a.loc = start_loc;
                    plan.start_dirty = true;
                }
                continue;
            }
            let old: Vec<Action> = plan.actions.iter().filter(|a| a.carried).copied().collect();
            plan.actions.retain(|a| !a.carried);
            let mut fresh = Vec::with_capacity(held.len());
            for &m in &held {
                let id = match old.iter().find(|a| a.item == Some(m)) {
                    Some(a) => a.id,
                    None => {
                        self.sched.next_id += 1;
                        self.sched.next_id - 1
                    }
                };
                fresh.push(Action {
                    id,
                    kind: ActionKind::Retrieve,
                    item: Some(m),
                    partner: None,
                    link: 0,
                    loc: start_loc,
                    dur: Time::ZERO,
                    carried: true,
                });
            }
            let plan = &mut self.sched.plans[r];
            plan.actions.splice(1..1, fresh);
            plan.dirty = true;
        }
    }

    /// Removes every action of item `m` except the carried Retrieve of robot `keep`.
    fn strip(&mut self, m: ItemIdx, keep: Option<RobotIdx>) -> Vec<RobotIdx> {
        let mut set = Vec::new();
        for r in 0..self.sched.plans.len() {
            if self.sched.plans[r]
                .actions
                .iter()
                .any(|a| a.item == Some(m))
            {
                component(&self.sched, r, &mut set);
            }
        }
        for &r in &set {
            let plan = &mut self.sched.plans[r];
            let n = plan.actions.len();
            plan.actions
                .retain(|a| a.item != Some(m) || (keep == Some(plan.robot) && a.carried));
            if plan.actions.len() != n {
                plan.dirty = true;
            }
        }
        let _ = refresh(&self.sc, &mut self.sched, &set, self.auction.stn());
        set
    }

    /// Takes item `m` out of the schedule for re-planning from where it is now.
    fn unplan(&mut self, m: ItemIdx, pending: &mut Vec<ItemIdx>) {
        match self.items[m] {
            ItemState::Planned => {
                self.strip(m, None);
                pending.push(m);
            }
            ItemState::Held(h) if self.alive[h] => {
                self.strip(m, Some(h));
                pending.push(m);
            }
            _ => {
                self.strip(m, None);
            }
        }
    }

    fn replan(&mut self, mut pending: Vec<ItemIdx>) {
        let rejected = self.auction.run(&self.sc, &mut self.sched, &mut pending);
        for rej in rejected {
            self.items[rej.item] =
                ItemState::Rejected(format!("no longer feasible: {}", rej.reason));
        }
        self.note_new_ids();
    }

    /// Cancels an item: every action of it leaves the schedule; if it is aboard a robot, that
    /// robot takes it back to its pickup. Returns the robots whose plans changed.
    pub fn cancel(&mut self, m: ItemIdx) -> Result<Vec<RobotIdx>, RequestError> {
        if m >= self.items.len() {
            return Err(RequestError::NoSuchItem);
        }
        let before = self.versions();
        match self.items[m].clone() {
            ItemState::Planned => {
                self.strip(m, None);
            }
            ItemState::Held(h) => {
                self.strip(m, Some(h));
                let mv = self.return_move(h, m);
                let _ = apply(&self.sc, &mut self.sched, &mv, self.auction.stn());
                self.items[m] = ItemState::Returning(h);
                self.note_new_ids();
                return Ok(self.changed_since(&before));
            }
            other => {
                return Err(RequestError::NotCancellable {
                    state: state_word(&other),
                })
            }
        }
        self.items[m] = ItemState::Cancelled;
        self.note_new_ids();
        Ok(self.changed_since(&before))
    }

    /// The cheapest place in robot `h`'s plan to take item `m` back to its pickup.
    fn return_move(&mut self, h: RobotIdx, m: ItemIdx) -> Move {
        let ret = Action {
            id: 0,
            kind: ActionKind::Return,
            item: Some(m),
            partner: None,
            link: 0,
            loc: Some(self.sc.items[m].pickup),
            dur: self.sc.deliver_duration(m),
            carried: false,
        };
        crate::insert::release_move(&self.sc, &self.sched, h, m, ret, &mut self.ev)
    }

    /// The items robot `r`'s plan acts on, each once.
    fn items_of(&self, r: RobotIdx) -> Vec<ItemIdx> {
        let mut items: Vec<ItemIdx> = self.sched.plans[r]
            .actions
            .iter()
            .filter_map(|a| a.item)
            .collect();
        items.sort_unstable();
        items.dedup();
        items
    }

    /// Items robot `r` is scheduled to carry but does not hold are taken out, with every
    /// transfer they involve, and re-auctioned. Returns the robots whose plans changed.
    pub fn robot_delayed(&mut self, r: RobotIdx) -> Vec<RobotIdx> {
        let before = self.versions();
        let items = self.items_of(r);
        let mut pending = Vec::new();
        for m in items {
            let aboard =
                matches!(self.items[m], ItemState::Held(h) | ItemState::Returning(h) if h == r);
            if !aboard
                && !matches!(
                    self.items[m],
                    ItemState::Cancelled | ItemState::Returning(_)
                )
            {
                self.unplan(m, &mut pending);
            }
        }
        self.replan(pending);
        self.changed_since(&before)
    }

    /// Adds a robot to the fleet at run time (it must carry nothing). Returns its index.
    pub fn add_robot(&mut self, mut robot: crate::model::Robot) -> Result<RobotIdx, RequestError> {
        let n = self.sc.map.len() as NodeId;
        if robot.start >= n {
            return Err(RequestError::NotANode { field: "start" });
        }
        if robot.end.is_some_and(|e| e >= n) {
            return Err(RequestError::NotANode { field: "end" });
        }
        if robot.capacity == 0 {
            return Err(RequestError::ZeroCapacity);
        }
        if !(robot.speed.is_finite() && robot.speed > 0.0) {
            return Err(RequestError::BadSpeed);
        }
        if !robot.carrying.is_empty() {
            return Err(RequestError::NotEmpty);
        }
        if self.sc.robot_index(&robot.id).is_some() {
            return Err(RequestError::DuplicateRobot {
                id: robot.id.clone(),
            });
        }
        robot.available_from = robot.available_from.max(self.now);
        let r = self.sc.robots.len();
        self.sc.robots.push(robot);
        self.sched.push_robot(&self.sc, r);
        self.alive.push(true);
        self.last_heard.push(self.now);
        self.lateness.add_robot(self.now);
        let _ = refresh(&self.sc, &mut self.sched, &[r], self.auction.stn());
        self.note_new_ids();
        Ok(r)
    }

    /// Takes robot `r` out of service: it finishes delivering what it holds but takes no new
    /// work, and the items it was still to fetch are re-auctioned. Returns the robots whose plans
    /// changed.
    pub fn decommission(&mut self, r: RobotIdx) -> Vec<RobotIdx> {
        let before = self.versions();
        self.sched.plans[r].active = false;
        let changed = self.robot_delayed(r);
        let mut all = self.changed_since(&before);
        for c in changed {
            if !all.contains(&c) {
                all.push(c);
            }
        }
        all
    }

    /// Robot `r` is dead: the items it holds are lost, every other item it was to carry is
    /// re-auctioned (undoing the transfers that depended on it), and it takes no more work.
    pub fn robot_dead(&mut self, r: RobotIdx) -> Vec<Event> {
        let mut events = vec![Event::Dead { robot: r }];
        let before = self.versions();
        self.alive[r] = false;
        self.sched.plans[r].active = false;
        let items = self.items_of(r);
        let mut pending = Vec::new();
        for m in items {
            if matches!(self.items[m], ItemState::Held(h) | ItemState::Returning(h) if h == r) {
                self.strip(m, None);
                self.items[m] = ItemState::Lost(r);
                events.push(Event::Lost { item: m, robot: r });
            } else {
                self.unplan(m, &mut pending);
            }
        }
        self.replan(pending);
        let revised = self.changed_since(&before);
        if !revised.is_empty() {
            events.push(Event::Revised { robots: revised });
        }
        events
    }

    /// The map changed (a door closed, a hallway reopened): plans are re-timed on the new
    /// distances and items whose hard windows no longer hold are re-auctioned. The new map must
    /// have the same nodes. Returns the robots whose plans changed.
    pub fn map_changed(&mut self, map: Arc<dyn Map>) -> Result<Vec<RobotIdx>, RequestError> {
        if map.len() != self.sc.map.len() {
            return Err(RequestError::OtherNodes);
        }
        let before = self.versions();
        self.sc.map = map;
        self.auction.clear_cache();
        for p in &mut self.sched.plans {
            p.dirty = true;
        }
        let _ = refresh_all(&self.sc, &mut self.sched, self.auction.stn());
        let mut broken: Vec<ItemIdx> = Vec::new();
        for p in &self.sched.plans {
            for (i, a) in p.actions.iter().enumerate() {
                let (_, hi) = crate::schedule::bounds(&self.sc, p.robot, a, p.start_time);
                let late =
                    p.times[i].0 > hi.0 + 1e-9 * hi.0.abs().max(1.0) || !p.times[i].is_finite();
                if late {
                    broken.extend(a.item);
                }
            }
        }
        broken.sort_unstable();
        broken.dedup();
        let mut pending = Vec::new();
        for m in broken {
            self.unplan(m, &mut pending);
        }
        self.replan(pending);
        Ok(self.changed_since(&before))
    }

    /// Improves the schedule in idle time (between requests, never while one waits for its
    /// answer): ruin and recreate ([`crate::improve`]) over the items no robot has begun to
    /// move, within `budget`. The schedule changes only if it gets cheaper. `seed` seeds the
    /// improver's generator on first use; later calls continue its sequence, so a run is
    /// reproducible. Returns the robots whose plans changed.
    pub fn improve(&mut self, budget: crate::improve::Budget, seed: u64) -> Vec<RobotIdx> {
        let transfers = self.cfg.auction.transfers;
        let imp = self.improver.get_or_insert_with(|| {
            Box::new(crate::improve::Improver::new(
                crate::improve::ImproveOptions { transfers, seed },
            ))
        });
        let items = &self.items;
        let movable = |m: ItemIdx| matches!(items[m], ItemState::Planned);
        let changed = imp.improve(&self.sc, &mut self.sched, budget, &movable, &[]);
        if !changed.is_empty() {
            self.note_new_ids();
        }
        changed
    }

    /// Checks the schedule's internal consistency (every link paired, no deadlock).
    pub fn verify(&mut self) -> Result<(), StnError> {
        refresh_all(&self.sc, &mut self.sched, self.auction.stn())
    }
}

fn state_word(s: &ItemState) -> &'static str {
    match s {
        ItemState::Planned => "planned",
        ItemState::Held(_) => "aboard a robot",
        ItemState::Delivered(_) => "delivered",
        ItemState::Rejected(_) => "rejected",
        ItemState::Returning(_) => "being returned",
        ItemState::Cancelled => "cancelled",
        ItemState::Lost(_) => "lost",
    }
}
