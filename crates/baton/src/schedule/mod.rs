//! Schedules: one [`Plan`] (a list of [`Action`]s) per robot, with the times, latest times and
//! loads that the temporal network ([`crate::stn`]) computes for them.
//!
//! Invariants every [`Schedule`] keeps between planner calls:
//! - each plan starts with `Start` and ends with `End`; carried Retrieves come right after Start;
//! - every accepted item has exactly one Retrieve, one Deliver, and between them a chain of
//!   TransferSend/TransferReceive pairs sharing a `link` id, each pair on two different robots;
//! - `times`, `latest`, `load` and the cost fields are those of the current actions (refreshed by
//!   [`crate::stn::refresh`] after every change), and `version` grows whenever any of them changes.

use crate::map::NodeId;
use crate::model::{ItemIdx, RobotIdx, Scenario, WindowKind};
use crate::units::{Cost, Dist, Time};

/// Stable id of an action across replans.
pub type ActionId = u64;

/// The six actions of the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ActionKind {
    /// First action, at the robot's start.
    Start,
    /// Pick the item up at its pickup (or, `carried`, note it is already aboard).
    Retrieve,
    /// Drop the item off at its dropoff.
    Deliver,
    /// Hand the item to `partner` at `loc`.
    TransferSend,
    /// Take the item from `partner` at `loc`.
    TransferReceive,
    /// Last action, at the station or the wildcard location.
    End,
    /// Take a cancelled item that is aboard back to its pickup (online planning only).
    Return,
}

impl ActionKind {
    /// True for the two halves of a transfer.
    #[inline]
    pub fn is_transfer(self) -> bool {
        matches!(self, ActionKind::TransferSend | ActionKind::TransferReceive)
    }
    /// How the action changes the load: +1 picks up, −1 puts down, 0 neither.
    #[inline]
    pub fn load_sign(self) -> i32 {
        match self {
            ActionKind::Retrieve | ActionKind::TransferReceive => 1,
            ActionKind::Deliver | ActionKind::TransferSend | ActionKind::Return => -1,
            ActionKind::Start | ActionKind::End => 0,
        }
    }
}

/// One action of a robot's plan. `Copy`, so candidate plans are cheap to build in scratch space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Action {
    /// Stable id.
    pub id: ActionId,
    /// What it does.
    pub kind: ActionKind,
    /// The item moved (`None` for Start and End).
    pub item: Option<ItemIdx>,
    /// The other robot of a transfer.
    pub partner: Option<RobotIdx>,
    /// For transfers: the id shared by the send and its receive (0 otherwise).
    pub link: u64,
    /// Where it happens (`None`: the wildcard location of a station-less End).
    pub loc: Option<NodeId>,
    /// How long it takes.
    pub dur: Time,
    /// A zero-duration Retrieve for an item already aboard at Start.
    pub carried: bool,
}

/// One robot's plan and what the temporal network computed for it.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The robot.
    pub robot: RobotIdx,
    /// When the Start happens (the robot's `available_from`, or the replanning time online).
    pub start_time: Time,
    /// Start, …, End.
    pub actions: Vec<Action>,
    /// Earliest start time of each action (the time it is executed).
    pub times: Vec<Time>,
    /// Latest start time of each action that keeps every hard constraint downstream, across
    /// transfer ties. An insertion that keeps each action at or before its latest is feasible.
    pub latest: Vec<Time>,
    /// Sum of item sizes aboard after each action.
    pub load: Vec<u32>,
    /// For each action: how many late soft deliveries a small delay of its arrival pushes back
    /// one for one — itself if late, and those after it up to the first action that waits
    /// (for its window or a partner); 0 when the action itself waits. Lower-bounds the lateness
    /// an insertion before it adds.
    pub late_run: Vec<u32>,
    /// Distance of the plan.
    pub dist: Dist,
    /// Lateness of the soft-window deliveries in this plan.
    pub lateness: Time,
    /// Total cost attributed to this plan (distance, its deliveries' lateness, its sends, fixed).
    pub cost: Cost,
    /// True when the plan has any transfer action (its times depend on other robots).
    pub linked: bool,
    /// Grows on every change of actions or computed values; keys the bid cache.
    pub version: u64,
    /// Grows on every change except to the Start action and its time (a robot moving on
    /// schedule): keys the bids that never read the Start (see [`crate::transfer`]).
    pub tail_version: u64,
    /// Grows whenever `actions` are replaced (a dirty plan refreshed): the same route version
    /// means the same actions after the Start, but for the places of the items carried,
    /// which ride along with the Start. Keys what depends only on where a plan goes.
    pub route_version: u64,
    /// When the robot's second action could start at the earliest straight from Start (its
    /// arrival there, or its window's opening if later): with the times after Start, all that a
    /// tail-only bid can learn of the Start.
    pub first_arrival: Time,
    /// Set by whoever replaces `actions`; cleared by [`crate::stn::refresh`].
    pub dirty: bool,
    /// Set when only the Start moved (place or time); cleared by [`crate::stn::refresh`].
    pub start_dirty: bool,
    /// False for a robot that is dead or decommissioned: it takes no bids.
    pub active: bool,
}

impl Plan {
    /// True when the plan moves any item (Retrieve, Deliver or transfer).
    pub fn is_used(&self) -> bool {
        self.actions.iter().any(|a| a.item.is_some())
    }
    /// Position of the action with this id.
    pub fn position(&self, id: ActionId) -> Option<usize> {
        self.actions.iter().position(|a| a.id == id)
    }
    /// Position of the transfer half with this link id.
    pub fn link_position(&self, link: u64) -> Option<usize> {
        self.actions
            .iter()
            .position(|a| a.link == link && a.kind.is_transfer())
    }
}

/// Why an item was not accepted.
#[derive(Clone, Debug, PartialEq)]
pub struct Rejection {
    /// The item.
    pub item: ItemIdx,
    /// A sentence for the requester.
    pub reason: String,
}

/// All plans, one per robot, in robot order.
#[derive(Clone, Debug)]
pub struct Schedule {
    /// Plans indexed by robot.
    pub plans: Vec<Plan>,
    /// Items rejected so far.
    pub rejected: Vec<Rejection>,
    /// Next fresh action id.
    pub next_id: ActionId,
    /// Next fresh plan version.
    pub next_version: u64,
}

/// An action's time bounds from its item and robot: `lo ≤ t ≤ hi`. Soft deliveries have `hi = ∞`
/// (their lateness is priced instead); Start is pinned to the robot's `available_from`.
#[inline]
pub fn bounds(sc: &Scenario, robot: RobotIdx, a: &Action, start: Time) -> (Time, Time) {
    match a.kind {
        ActionKind::Start => (start, start),
        ActionKind::End => (
            Time(f64::NEG_INFINITY),
            sc.robots[robot].end_latest.unwrap_or(Time::INFINITY),
        ),
        _ => {
            let m = a.item.expect("item action without item");
            let it = &sc.items[m];
            let hard = sc.window_kind(m) == WindowKind::Hard;
            let hi_item = if hard { it.latest } else { Time::INFINITY };
            match a.kind {
                ActionKind::Retrieve if a.carried => (Time(f64::NEG_INFINITY), Time::INFINITY),
                ActionKind::Return => (Time(f64::NEG_INFINITY), Time::INFINITY),
                ActionKind::Retrieve => {
                    let hi = match (hard, it.pickup_latest) {
                        (true, Some(p)) => p.min(hi_item),
                        _ => hi_item,
                    };
                    (it.earliest, hi)
                }
                ActionKind::Deliver => (
                    it.dropoff_earliest
                        .map_or(it.earliest, |d| d.max(it.earliest)),
                    hi_item,
                ),
                _ => (it.earliest, hi_item),
            }
        }
    }
}

/// When an action starts being late: its item's `latest` for a soft-window Deliver, ∞ for
/// every other action (see [`lateness`]).
#[inline]
pub fn due(sc: &Scenario, a: &Action) -> Time {
    match (a.kind, a.item) {
        (ActionKind::Deliver, Some(m)) if sc.window_kind(m) == WindowKind::Soft => {
            sc.items[m].latest
        }
        _ => Time::INFINITY,
    }
}

/// Lateness of an action: time past the item's `latest` for a soft-window Deliver, else zero.
#[inline]
pub fn lateness(sc: &Scenario, a: &Action, t: Time) -> Time {
    (t - due(sc, a)).max(Time::ZERO)
}

impl Schedule {
    /// Plans of Start and End only, with carried items' Retrieves, times not yet computed.
    pub fn empty(sc: &Scenario) -> Schedule {
        let mut s = Schedule {
            plans: Vec::new(),
            rejected: Vec::new(),
            next_id: 1,
            next_version: 1,
        };
        for ri in 0..sc.robots.len() {
            s.push_robot(sc, ri);
        }
        s
    }

    /// Appends the initial plan (Start, carried Retrieves, End) of robot `ri` of the scenario.
    pub fn push_robot(&mut self, sc: &Scenario, ri: RobotIdx) {
        let r = &sc.robots[ri];
        let mut actions = vec![self.action(ActionKind::Start, None, Some(r.start), Time::ZERO)];
        for &m in &r.carrying {
            let mut a = self.action(ActionKind::Retrieve, Some(m), Some(r.start), Time::ZERO);
            a.carried = true;
            actions.push(a);
        }
        actions.push(self.action(ActionKind::End, None, r.end, Time::ZERO));
        self.plans.push(Plan {
            robot: ri,
            start_time: r.available_from,
            actions,
            times: Vec::new(),
            latest: Vec::new(),
            load: Vec::new(),
            late_run: Vec::new(),
            dist: Dist::ZERO,
            lateness: Time::ZERO,
            cost: Cost::ZERO,
            linked: false,
            version: 0,
            tail_version: 0,
            route_version: 0,
            first_arrival: Time(f64::NAN),
            dirty: true,
            start_dirty: true,
            active: true,
        });
    }

    /// A fresh action with a new id.
    pub fn action(
        &mut self,
        kind: ActionKind,
        item: Option<ItemIdx>,
        loc: Option<NodeId>,
        dur: Time,
    ) -> Action {
        let id = self.next_id;
        self.next_id += 1;
        Action {
            id,
            kind,
            item,
            partner: None,
            link: 0,
            loc,
            dur,
            carried: false,
        }
    }

    /// Total cost over all plans.
    pub fn cost(&self) -> Cost {
        self.plans.iter().map(|p| p.cost).sum()
    }

    /// Robots whose plans hold an action on item `m`, in plan order of the item's route.
    pub fn transporters(&self, m: ItemIdx) -> Vec<RobotIdx> {
        self.plans
            .iter()
            .filter(|p| p.actions.iter().any(|a| a.item == Some(m)))
            .map(|p| p.robot)
            .collect()
    }

    /// True when item `m` is in some plan.
    pub fn is_planned(&self, m: ItemIdx) -> bool {
        self.plans
            .iter()
            .any(|p| p.actions.iter().any(|a| a.item == Some(m)))
    }
}
