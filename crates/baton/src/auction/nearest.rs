//! Insertion bids cheapest floor first, for the one request of an online run.
//!
//! Without transfer bids and with one item pending, a round's only bids are the robots'
//! insertions of that item, and the cheapest one wins (the award takes bids cheapest first,
//! ties in robot order, and every later bid for the item conflicts with it). So only the
//! cheapest matters, and a robot that provably cannot beat the cheapest found so far need not
//! be asked. The proof is [`insertion_floor`], a lower bound on what robot r's insertion of the
//! item can cost, read in O(1) from a summary of r's plan ([`PlanSummary`]; the part past
//! the Start kept by tail version in [`Summaries`]): the distance it must add to reach the pickup and the dropoff from
//! its plan's bounding box, and the item's own lateness when r drives straight from its Start
//! to the pickup and on to the dropoff. [`Auction::nearest_insertions`] asks the robots in
//! increasing order of floor and stops at the first whose floor exceeds the cheapest bid found:
//! every robot not asked has a floor, and so a bid, above it. The winner, the round and the
//! schedule are those of asking every robot; the bids not asked are simply not cached (later
//! runs compute them when they need them). `tests/properties.rs` compares the two
//! (`the_plan_index_changes_no_bid`) and checks the floor against every robot's bid
//! (`insertion_floor_bounds_every_bid`).
//!
//! **With transfers.** The round's transfer bids are made first, and the cheapest insertion
//! found no longer settles the item by itself: the award applies winning transfer bids before
//! (they lower the cost, insertions never do), and one of them may change the plan an
//! insertion bid read, which then loses as a conflict and lets a dearer bid for the item win.
//! So only a robot no transfer bid of the round can change may stop the scan: a robot is
//! *exposed* ([`Auction::expose_to_transfers`]) when it is tied by hand-overs to a plan one of
//! the round's transfer bids read (applying a move refreshes the robots tied to the ones it
//! changes, and nothing else; `moves::apply`). An exposed robot is asked when its floor comes
//! up, but its bid does not lower the cost the scan compares floors with. The scan stops at
//! the first floor above the cheapest bid of an unexposed robot w. Then the item is placed by
//! a bid no dearer than w's in the full round too: w holds no transfer bid, nothing applied
//! before it can change a plan it read, so it applies unless the item was placed by an earlier
//! (cheaper or tied, lower-numbered) bid; every such bid is among those asked, the same as in
//! the full round, and every bid not asked would have lost to the item being placed. A robot
//! holding a transfer bid keeps an insertion bid in its place only when the insertion is
//! cheaper, so it is also asked whenever its floor is below its transfer bid (never seen: a
//! floor is never negative and a transfer bid always is). The winners and the schedule are
//! those of asking every robot; `the_plan_index_changes_no_bid` runs with transfers on and off,
//! and `transfers::the_plan_index_changes_no_bid_on_the_paper_grid` on the paper's grid. The
//! rule matters: letting exposed robots stop the scan makes
//! `transfers::the_plan_index_changes_no_bid_when_many_robots_changed` fail (its plans differ
//! from asking every robot; tried by disabling the rule, which the property tests' small
//! scenarios did not catch in 3,000 cases).

use super::bids::RobotInsertion;
use super::{Auction, Round};
use crate::insert::fixed_prefix;
use crate::map::MapKind;
use crate::model::{ItemIdx, RobotIdx, Scenario, WindowKind};
use crate::schedule::{Plan, Schedule};
use crate::tol;

/// Robots asked before the floors are compared with the cheapest bid: enough that the cheapest
/// is usually among them, few enough to cost nothing next to the floors of the fleet.
const FIRST_ASKED: usize = 4;

/// What [`insertion_floor`] reads of one plan: its Start read afresh, the rest kept by tail
/// version (a robot moving on schedule moves only its Start).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanSummary {
    /// The bounding box `(x0, x1, y0, y1)` of the plan's places; `None` when it has none.
    bbox: Option<(f64, f64, f64, f64)>,
    /// Whether every action has a place: each inserted action then lies between two known
    /// places (a detour of twice its distance to their box), and the robot reaches the pickup
    /// from its Start by driving.
    closed: bool,
    /// The Start's place (`None` when unknown).
    start: Option<(f64, f64)>,
    /// When the Start happens.
    start_time: f64,
    /// The robot's speed, and whether it is bound to a zone (read here so that the floors of
    /// a fleet read one summary per robot).
    speed: f64,
    zoned: bool,
}

/// The part of a [`PlanSummary`] past the Start, with the tail version it was made from.
#[derive(Clone, Copy, Debug, PartialEq)]
struct TailSummary {
    tail_version: u64,
    bbox: Option<(f64, f64, f64, f64)>,
    closed: bool,
}

impl TailSummary {
    /// The box and closedness of the actions of `plan` after its Start and the Retrieves of
    /// what is aboard (which sit at the Start and move with it).
    fn of(sc: &Scenario, plan: &Plan) -> Self {
        let mut bbox = None;
        let mut closed = true;
        for a in plan.actions.iter().skip(fixed_prefix(&plan.actions) + 1) {
            match a.loc {
                Some(n) => bbox = grow(bbox, sc.map.coords(n)),
                None => closed = false,
            }
        }
        TailSummary {
            tail_version: plan.tail_version,
            bbox,
            closed,
        }
    }

    /// The whole plan's summary: this tail with `plan`'s Start as it is now.
    fn with_start(&self, sc: &Scenario, plan: &Plan) -> PlanSummary {
        let start = plan
            .actions
            .first()
            .and_then(|a| a.loc)
            .map(|n| sc.map.coords(n));
        let start_time = plan
            .times
            .first()
            .map_or(plan.start_time.0, |t| t.0.min(plan.start_time.0));
        let robot = &sc.robots[plan.robot];
        PlanSummary {
            bbox: start.map_or(self.bbox, |p| grow(self.bbox, p)),
            closed: self.closed && start.is_some(),
            start,
            start_time,
            speed: robot.speed,
            zoned: robot.zone.is_some(),
        }
    }
}

impl PlanSummary {
    /// The summary of `plan`, coordinates from the scenario's map.
    pub fn of(sc: &Scenario, plan: &Plan) -> Self {
        TailSummary::of(sc, plan).with_start(sc, plan)
    }
}

/// `b` grown to hold `(x, y)`.
fn grow(b: Option<(f64, f64, f64, f64)>, (x, y): (f64, f64)) -> Option<(f64, f64, f64, f64)> {
    Some(match b {
        None => (x, x, y, y),
        Some((x0, x1, y0, y1)) => (x0.min(x), x1.max(x), y0.min(y), y1.max(y)),
    })
}

/// Every robot's summary, each with the plan versions it was made from: the part past the
/// Start kept while the tail version holds, the whole while the version holds.
///
/// A summary is read afresh when its plan's version moved, so keeping them is never wrong;
/// [`Summaries::update`] brings them up to date when robots report (the online planner calls
/// it after each batch of reports, while their plans are still in cache), so the floors of a
/// request read one compact entry per robot and not three parts of every plan.
#[derive(Clone, Debug, Default)]
pub(super) struct Summaries {
    entries: Vec<Option<Entry>>,
}

/// One robot's summaries and the versions they hold for.
#[derive(Clone, Copy, Debug)]
struct Entry {
    /// The plan version `whole` was made from.
    version: u64,
    tail: TailSummary,
    whole: PlanSummary,
}

impl Summaries {
    /// Robot `r`'s summary for `sched` as it is now (recomputed where its plan changed).
    fn get(&mut self, sc: &Scenario, sched: &Schedule, r: RobotIdx) -> PlanSummary {
        if self.entries.len() < sched.plans.len() {
            self.entries.resize(sched.plans.len(), None);
        }
        let plan = &sched.plans[r];
        let slot = &mut self.entries[r];
        match slot {
            Some(e) if e.version == plan.version && e.tail.tail_version == plan.tail_version => {
                e.whole
            }
            _ => {
                let tail = match slot {
                    Some(e) if e.tail.tail_version == plan.tail_version => e.tail,
                    _ => TailSummary::of(sc, plan),
                };
                let whole = tail.with_start(sc, plan);
                *slot = Some(Entry {
                    version: plan.version,
                    tail,
                    whole,
                });
                whole
            }
        }
    }

    /// Brings the summaries of `robots` (those whose plans changed) up to date with `sched`.
    pub(super) fn update(&mut self, sc: &Scenario, sched: &Schedule, robots: &[RobotIdx]) {
        for &r in robots {
            if sched.plans.get(r).is_some_and(|p| p.active) {
                self.get(sc, sched, r);
            }
        }
    }
}

/// The L1 distance from `(x, y)` to the box `(x0, x1, y0, y1)`.
fn l1_to_box((x, y): (f64, f64), (x0, x1, y0, y1): (f64, f64, f64, f64)) -> f64 {
    (x0 - x).max(x - x1).max(0.0) + (y0 - y).max(y - y1).max(0.0)
}

/// **InsertionFloor**: the least robot r (plan summary `s`) can add to the cost by inserting
/// item `m`, on a grid map (distances are L1 in the nodes' coordinates).
///
/// **Why it is sound.** The cost an insertion adds is `distance_cost · Δdistance` plus the
/// lateness it adds, plus the robot's fixed cost when the robot was unused; each part is
/// bounded below on its own:
///
/// - *Distance* (robots without a zone). Inserting the pickup p between consecutive actions x
///   and y adds `d(x, p) + d(p, y) − d(x, y)`: on a grid, with both places known, twice the L1
///   distance from p to the box of x and y, so at least twice p's distance to the plan's box B
///   (which holds every leg's box). With the dropoff q right after p in the same leg the added
///   distance `d(x, p) + d(p, q) + d(q, y) − d(x, y)` is at least that of p alone (triangle
///   inequality `d(p, q) + d(q, y) ≥ d(p, y)`), and, the same way, of q alone; in two legs the
///   two detours add up. So Δdistance ≥ `2·max(D_p, D_q)`, D the L1 distance to B. When some
///   action has no place (a leg to or from it has length 0) each inserted action still adds at
///   least its distance to a known place of the plan: Δdistance ≥ `max(D_p, D_q)`. A zone-bound
///   robot measures its legs in its zone, where differences of distances bound nothing (see
///   ARCHITECTURE, Zones): its distance part is 0.
/// - *Lateness*. Adding actions never makes an action of the schedule earlier (times are
///   max-plus in their predecessors; a robot's actions only wait longer), so no item's lateness
///   falls, and the item's own lateness is added. The robot leaves its Start no sooner than
///   the Start's time t₀ and, every action having a place, drives at least `d(start, p)` to
///   reach p (triangle inequality along its route; a zone's distances are never shorter than
///   the map's); it retrieves no sooner than `m_S`, spends the retrieve duration, and drives at
///   least `d(p, q)` to the dropoff at its speed v, delivering no sooner than `dropoff_earliest`
///   either. Past `m_E` a soft window pays `k_late` per unit of time. Hard windows add nothing
///   here (a late delivery is infeasible, not dearer).
/// - The fixed cost is never negative.
///
/// The result is shaded down ([`tol::shade_down`]) so rounding never lifts it over the bid.
/// Guarded by `properties::insertion_floor_bounds_every_bid` (the floor of every robot against
/// its bid) and `properties::the_plan_index_changes_no_bid` (the same plans as asking every
/// robot).
pub fn insertion_floor(sc: &Scenario, s: &PlanSummary, m: ItemIdx) -> f64 {
    insertion_floor_at(s, &ItemEnds::of(sc, m))
}

/// What every robot's floor reads of the item and the prices, read once per item.
#[derive(Clone, Copy, Debug)]
struct ItemEnds {
    /// Pickup and dropoff coordinates.
    p: (f64, f64),
    q: (f64, f64),
    /// L1 distance from pickup to dropoff.
    trip: f64,
    /// Whether a late delivery is priced (soft window).
    soft: bool,
    /// `m_S`, `m_E`, the retrieve duration and the earliest delivery.
    earliest: f64,
    latest: f64,
    retrieve: f64,
    dropoff_earliest: f64,
    /// The prices.
    distance_cost: f64,
    k_late: f64,
}

impl ItemEnds {
    fn of(sc: &Scenario, m: ItemIdx) -> Self {
        let item = &sc.items[m];
        let (p, q) = (sc.map.coords(item.pickup), sc.map.coords(item.dropoff));
        ItemEnds {
            p,
            q,
            trip: (p.0 - q.0).abs() + (p.1 - q.1).abs(),
            soft: sc.window_kind(m) == WindowKind::Soft,
            earliest: item.earliest.0,
            latest: item.latest.0,
            retrieve: sc.retrieve_duration(m).0,
            dropoff_earliest: item.dropoff_earliest.map_or(f64::NEG_INFINITY, |t| t.0),
            distance_cost: sc.params.distance_cost,
            k_late: sc.params.k_late,
        }
    }
}

/// [`insertion_floor`] with the item's part already read.
fn insertion_floor_at(s: &PlanSummary, it: &ItemEnds) -> f64 {
    let (p, q) = (it.p, it.q);
    let detour = match s.bbox {
        Some(b) if !s.zoned => {
            let far = l1_to_box(p, b).max(l1_to_box(q, b));
            if s.closed {
                2.0 * far
            } else {
                far
            }
        }
        _ => 0.0,
    };
    let mut late = 0.0;
    if it.soft && s.speed > 0.0 {
        let approach = match (s.start, s.closed) {
            (Some(st), true) => (st.0 - p.0).abs() + (st.1 - p.1).abs(),
            _ => 0.0,
        };
        let retrieved = (s.start_time + approach / s.speed).max(it.earliest);
        let delivered = (retrieved + it.retrieve + it.trip / s.speed).max(it.dropoff_earliest);
        late = (delivered - it.latest).max(0.0);
    }
    let floor = it.distance_cost * detour + it.k_late * late;
    // An infinite price times a zero term bounds nothing (NaN): no floor then.
    if floor.is_nan() {
        return 0.0;
    }
    tol::shade_down(floor.max(0.0)) - tol::TIGHT
}

impl Auction {
    /// Whether this round's insertion bids are asked cheapest floor first (see the module
    /// docs): one item pending, no fleet rule, a grid map.
    pub(super) fn insertions_nearest_first(
        &self,
        sc: &Scenario,
        pending: &[ItemIdx],
        round: &Round,
    ) -> bool {
        pending.len() == 1 && !round.fleet && !self.scan_all_pairs && sc.map.kind() == MapKind::Grid
    }

    /// Marks in `self.exposed` the robots this round's transfer bids may change (see the
    /// module docs, *With transfers*): every robot tied to a plan one of them read. Returns
    /// the robots holding a transfer bid, with its cost.
    fn expose_to_transfers(&mut self, sched: &Schedule, round: &Round) -> Vec<(RobotIdx, f64)> {
        let nr = sched.plans.len();
        self.exposed.clear();
        self.exposed.resize(nr, false);
        let mut owners = Vec::new();
        let mut seeds = Vec::new();
        for (r, cost, deps) in round.best.transfers() {
            owners.push((r, cost.0));
            seeds.extend(deps.iter().map(|d| d.robot));
        }
        if !seeds.is_empty() {
            for x in crate::stn::components(sched, &seeds) {
                self.exposed[x] = true;
            }
        }
        owners
    }

    /// The insertion bids for `m` of the robots whose [`insertion_floor`] does not exceed the
    /// cheapest bid (see the module docs), into `out` in robot order: the first
    /// [`FIRST_ASKED`] floors in any case, then the rest in increasing floor until one
    /// exceeds the cheapest bid found.
    pub(super) fn nearest_insertions(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        m: ItemIdx,
        round: &Round,
        out: &mut Vec<RobotInsertion>,
    ) {
        out.clear();
        let mut floors = std::mem::take(&mut self.floors);
        floors.clear();
        let ends = ItemEnds::of(sc, m);
        for r in (0..sched.plans.len()).filter(|&r| sched.plans[r].active) {
            let s = self.summaries.get(sc, sched, r);
            floors.push((insertion_floor_at(&s, &ends), r));
        }
        let order =
            |a: &(f64, RobotIdx), b: &(f64, RobotIdx)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        let first = FIRST_ASKED.min(floors.len());
        if first < floors.len() {
            floors.select_nth_unstable_by(first, order);
        }
        // A robot holding a transfer bid keeps an insertion bid cheaper than it in its place:
        // asked whenever its floor allows that (in practice never: transfer bids lower the
        // cost, insertions do not).
        let owners = self.expose_to_transfers(sched, round);
        let mut asked = Vec::new();
        for (r, cost) in owners {
            if sched.plans[r].active
                && insertion_floor_at(&self.summaries.get(sc, sched, r), &ends) < cost
            {
                asked.push(r);
                self.ask_insertion(sc, sched, r, m, out);
            }
        }
        let mut best = f64::INFINITY;
        for &(_, r) in &floors[..first] {
            best = best.min(self.ask_unless(sc, sched, r, m, &asked, out));
        }
        let rest = &mut floors[first..];
        let mut kept = 0;
        for i in 0..rest.len() {
            // A robot whose floor is above the cheapest bid so far cannot win: dropped now.
            if rest[i].0 <= best {
                rest.swap(kept, i);
                kept += 1;
            }
        }
        let rest = &mut rest[..kept];
        rest.sort_unstable_by(order);
        for &(floor, r) in rest.iter() {
            if floor > best {
                break;
            }
            best = best.min(self.ask_unless(sc, sched, r, m, &asked, out));
        }
        self.floors = floors;
        out.sort_by_key(|b| b.robot());
    }

    /// [`Auction::ask_insertion`] for a robot not in `asked`; the cost it may stop the scan
    /// on: ∞ for a robot a transfer bid of this round may change, whose bid may be dropped.
    fn ask_unless(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        r: RobotIdx,
        m: ItemIdx,
        asked: &[RobotIdx],
        out: &mut Vec<RobotInsertion>,
    ) -> f64 {
        if asked.contains(&r) {
            return f64::INFINITY;
        }
        let cost = self.ask_insertion(sc, sched, r, m, out);
        if self.exposed.get(r).copied().unwrap_or(false) {
            f64::INFINITY
        } else {
            cost
        }
    }

    /// Robot `r`'s insertion bid for `m` pushed onto `out`; its cost (∞ when it has none).
    fn ask_insertion(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        r: RobotIdx,
        m: ItemIdx,
        out: &mut Vec<RobotInsertion>,
    ) -> f64 {
        let (bid, deps) = self.insertion_bid(sc, sched, r, m);
        let cost = bid.as_ref().map_or(f64::INFINITY, |b| b.delta.0);
        out.push(RobotInsertion::new(r, bid, deps));
        cost
    }
}
