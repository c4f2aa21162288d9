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
//!   or rejected with the reason (hard windows, an item no robot can carry, or, at once and
//!   without planning, the admission limit [`PlannerConfig::max_waiting_per_robot`]).
//! - [`Planner::advance`]: robots report where they are (the node they are at, or, when moving,
//!   the node they are committed to and when they reach it), what they hold and which actions
//!   they have begun. Begun actions leave the plans; held items become `carried` Retrieves at
//!   the new Start; times are recomputed. Robots late on their next action by more than
//!   [`PlannerConfig::delay_threshold`] are handled as delayed, robots silent for more than
//!   [`PlannerConfig::dead_timeout`] as dead.
//! - [`Planner::set_unreachable`]: the planner cannot hear a robot through no fault of the
//!   robot's (a broker outage): while marked so, its silence and lateness are not judged; once
//!   heard again it is judged only on time from then on (with some slack), as after
//!   [`Planner::resume`].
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
//!
//! ## Layout
//! - this file: the planner's types ([`PlannerConfig`], [`ItemState`], [`Decision`],
//!   [`RobotState`], [`Event`], [`Replanner`], [`Planner`]), its construction, accessors and
//!   [`Planner::request`]. Start reading here.
//! - [`validate`]: the rules a request must meet and [`RequestError`], every refusal.
//! - `reports`: [`Planner::advance`] (reports, delays, deaths), [`Planner::resume`] and
//!   [`Planner::set_unreachable`].
//! - `changes`: [`Planner::cancel`], [`Planner::robot_delayed`], [`Planner::robot_dead`],
//!   [`Planner::add_robot`], [`Planner::decommission`], [`Planner::map_changed`],
//!   [`Planner::improve`], and taking items out of plans to re-auction them.
//! - `lateness`: how far each robot is behind its plan, for delay detection.
//! - `states`: every item's [`ItemState`], with the count of items waiting for pickup that the
//!   admission limit reads.

use crate::auction::{Auction, AuctionOptions, TransferScope};
use crate::map::NodeId;
use crate::model::{Item, ItemIdx, RobotIdx, Scenario};
use crate::moves::Evaluator;
use crate::schedule::{ActionId, ActionKind, Schedule};
use crate::stn::refresh_all;
use crate::units::Time;
use lateness::Lateness;
use states::ItemStates;
use std::sync::Arc;

mod changes;
mod lateness;
mod reports;
mod states;
pub mod validate;

pub use validate::{Judge, RequestError};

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
    /// Most transfer-search work (bids weighed by their plans' lengths) one request, report or
    /// re-plan may look at; `None`: no limit (see
    /// [`crate::auction::Auction::transfer_work_budget`]).
    pub transfer_work_budget: Option<u64>,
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
    /// Admission limit: a request is rejected at once, without planning, while the items
    /// accepted and not yet picked up number this many per working robot or more; `None`: no
    /// limit. It bounds the backlog and with it the work of every re-plan: a delayed robot's
    /// unheld items are all re-auctioned (the paper's rule), and each re-insertion searches
    /// plans as long as the backlog, so a fleet with hundreds of items queued per robot spends
    /// minutes on one delay.
    pub max_waiting_per_robot: Option<usize>,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            auction: AuctionOptions::default(),
            transfer_scope: TransferScope::All,
            transfer_budget: None,
            transfer_work_budget: None,
            max_tied: None,
            max_handover_wait: None,
            delay_threshold: Time(5.0),
            dead_timeout: Time(10.0),
            max_waiting_per_robot: None,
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

/// The online planner. `Clone`, so a state can be kept (for benchmarks, or to try a what-if).
#[derive(Clone, Debug)]
pub struct Planner {
    sc: Scenario,
    sched: Schedule,
    auction: Auction,
    ev: Evaluator,
    cfg: PlannerConfig,
    now: Time,
    items: ItemStates,
    alive: Vec<bool>,
    last_heard: Vec<Time>,
    /// Robots the planner cannot hear through no fault of their own (a broker outage):
    /// their silence and lateness are not judged ([`Planner::set_unreachable`]).
    unreachable: Vec<bool>,
    /// How far each robot is behind its plan ([`lateness`]).
    lateness: Lateness,
    /// Plans requests instead of the auction when set.
    replanner: Option<Arc<dyn Replanner>>,
    /// The schedule improver for idle time ([`Planner::improve`]), made on first use.
    improver: Option<Box<crate::improve::Improver>>,
    /// Every item's id (items are only ever added): a request's id is checked against it
    /// instead of against every item.
    ids: std::collections::HashSet<String>,
    /// The plan versions a request starts from, kept for its allocation.
    versions_buf: Vec<u64>,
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
        auction.transfer_work_budget = cfg.transfer_work_budget;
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
        let ids = sc.items.iter().map(|it| it.id.clone()).collect();
        Planner {
            ids,
            versions_buf: Vec::new(),
            sc,
            sched,
            auction,
            ev: Evaluator::default(),
            cfg,
            now,
            items: ItemStates::new(items),
            alive: vec![true; nr],
            last_heard: vec![now; nr],
            unreachable: vec![false; nr],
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
    /// Whether a robot is marked unreachable ([`Planner::set_unreachable`]).
    pub fn is_unreachable(&self, r: RobotIdx) -> bool {
        self.unreachable[r]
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
        validate::request_fields(&self.sc, self.now, &item, Judge::Planner)?;
        if !self.ids.insert(item.id.clone()) {
            return Err(RequestError::DuplicateItem { id: item.id });
        }
        let at_once = self.refused_at_once(item.size);
        let m = self.sc.items.len();
        self.sc.items.push(item);
        self.items.push(ItemState::Planned);
        // Kept between requests: a fleet-sized allocation per request costs more than filling it.
        let mut before = std::mem::take(&mut self.versions_buf);
        before.clear();
        before.extend(self.sched.plans.iter().map(|p| p.version));
        let rejected = if let Some(reason) = at_once {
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
        self.versions_buf = before;
        self.note_new_ids();
        if let Some(reason) = rejected {
            self.items.set(m, ItemState::Rejected(reason.clone()));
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
        // A new item's actions are only in the plans this request revised.
        let (robots, pickup, delivery) = self.route_among(m, &revised);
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
        self.route_in(m, self.sched.plans.iter())
    }

    /// [`Planner::route_of`] for an item whose actions are all in the plans of `robots` (in
    /// robot order), as a new item's are in the plans its request revised; every plan is read
    /// when none of those retrieves it.
    fn route_among(
        &self,
        m: ItemIdx,
        robots: &[RobotIdx],
    ) -> (Vec<RobotIdx>, Option<Time>, Option<Time>) {
        let found = self.route_in(m, robots.iter().map(|&r| &self.sched.plans[r]));
        if found.0.is_empty() {
            return self.route_of(m);
        }
        found
    }

    /// [`Planner::route_of`] over the plans `plans` (in robot order).
    fn route_in<'a>(
        &'a self,
        m: ItemIdx,
        plans: impl Iterator<Item = &'a crate::schedule::Plan>,
    ) -> (Vec<RobotIdx>, Option<Time>, Option<Time>) {
        let mut pickup = None;
        let mut delivery = None;
        let mut first = None;
        let mut next_of: Vec<(RobotIdx, RobotIdx)> = Vec::new();
        for p in plans {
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

    /// Why a new request of `size` is rejected at once, without planning: the admission limit
    /// ([`Planner::saturated`]), or a size no working robot can carry. `None`: it is planned.
    fn refused_at_once(&self, size: u32) -> Option<String> {
        self.saturated().or_else(|| {
            let max_cap = self
                .active_robots()
                .map(|r| self.sc.robots[r].capacity)
                .max()
                .unwrap_or(0);
            (size > max_cap).then(|| {
                format!(
                    "size {size} exceeds the capacity of every working robot (largest {max_cap})"
                )
            })
        })
    }

    /// Why a new request is turned away before planning: the backlog has reached
    /// [`PlannerConfig::max_waiting_per_robot`] per working robot. `None`: it may be planned.
    fn saturated(&self) -> Option<String> {
        let limit = self.cfg.max_waiting_per_robot?;
        let working = self.active_robots().count();
        let waiting = self.items.waiting();
        (working > 0 && waiting >= limit.saturating_mul(working)).then(|| {
            let s = if working == 1 { "" } else { "s" };
            format!(
                "the fleet is saturated: {waiting} accepted requests are waiting for pickup, \
                 the limit for {working} working robot{s} ({limit} each); ask again once some \
                 are picked up"
            )
        })
    }

    /// Items accepted and not yet picked up (what [`PlannerConfig::max_waiting_per_robot`]
    /// limits).
    pub fn waiting(&self) -> usize {
        self.items.waiting()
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
}
